"""The package's surface: docstrings for help(), stubs for editors, exception classes."""

import ast
import pathlib

import pytest

import ltl_irl

STUB = pathlib.Path(ltl_irl.__file__).with_name("_native.pyi")
CLASSES = [ltl_irl.Dfa, ltl_irl.Mdp, ltl_irl.Task, ltl_irl.LearnResult, ltl_irl.Evaluation, ltl_irl.ProductInfo]


def public(cls):
    return {n for n in dir(cls) if not n.startswith("_")}


def test_the_stubs_name_every_public_member_of_every_class():
    tree = ast.parse(STUB.read_text())
    stubbed = {
        node.name: {b.name for b in node.body if isinstance(b, ast.FunctionDef)}
        for node in tree.body
        if isinstance(node, ast.ClassDef)
    }
    for cls in CLASSES:
        assert cls.__name__ in stubbed, cls
        assert public(cls) <= stubbed[cls.__name__], (cls, public(cls) - stubbed[cls.__name__])
    assert (pathlib.Path(ltl_irl.__file__).with_name("py.typed")).exists()


@pytest.mark.parametrize("cls", CLASSES)
def test_every_public_member_has_a_docstring(cls):
    assert cls.__doc__
    for name in public(cls):
        assert getattr(cls, name).__doc__, f"{cls.__name__}.{name}"


def test_help_explains_the_learn_arguments():
    doc = ltl_irl.Task.learn.__doc__
    for word in ("case", "mu", "callback", "Returns", "Raises", "SolverError"):
        assert word in doc


@pytest.mark.parametrize(
    "exc, base",
    [(ltl_irl.FormulaError, ValueError), (ltl_irl.TaskError, ValueError), (ltl_irl.SolverError, RuntimeError)],
)
def test_exceptions_subclass_the_builtin_ones(exc, base):
    assert issubclass(exc, base) and exc.__module__ == "ltl_irl"


def test_every_object_pickles_and_deepcopies_to_the_same_results(paper_task, tmp_path):
    import copy
    import pickle

    back = pickle.loads(pickle.dumps(paper_task))
    a, b = paper_task.learn(case=3), back.learn(case=3)
    assert a.theta.tobytes() == b.theta.tobytes() and a.j == b.j
    assert a.satisfaction == b.satisfaction and a.policy.tobytes() == b.policy.tobytes()
    assert copy.deepcopy(paper_task).learn(case=2).theta.tobytes() == paper_task.learn(case=2).theta.tobytes()
    r = pickle.loads(pickle.dumps(a))
    assert r.theta.tobytes() == a.theta.tobytes() and r.trace == a.trace and r.policy_model == "boltzmann"
    assert r.policy.tobytes() == a.policy.tobytes() and r.product_states == a.product_states
    m = pickle.loads(pickle.dumps(paper_task.mdp))
    rows, rows_back = paper_task.mdp.rows(), m.rows()
    assert all(x.tobytes() == y.tobytes() for x, y in zip(rows, rows_back))
    d = ltl_irl.Dfa("F a & (!b U c)")
    e = pickle.loads(pickle.dumps(d))
    assert e.to_json() == d.to_json()
    pd = paper_task.product().dfa
    assert pickle.loads(pickle.dumps(pd)).to_json() == pd.to_json()


def test_a_byte_form_of_another_version_is_refused(paper_task):
    import pickle

    data = pickle.dumps(paper_task)
    fn, (raw,) = paper_task.__reduce__()
    other = raw.replace(b'"version":1', b'"version":99', 1)
    with pytest.raises(ltl_irl.TaskError, match="version 99; this ltl_irl"):
        fn(other)
    with pytest.raises(ltl_irl.TaskError, match="not the byte form of ltl-irl-task"):
        fn(b"garbage")
    assert pickle.loads(data).name == paper_task.name
