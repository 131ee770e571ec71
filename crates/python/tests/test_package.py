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
