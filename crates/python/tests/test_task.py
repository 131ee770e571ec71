import math

import numpy as np
import pytest

import ltl_irl
from conftest import FIXTURES, PAPER, cli_json


def test_case3_learn_equals_the_cli_json_on_the_paper_task(paper_task):
    cli = cli_json("learn", str(PAPER), "--case", "3", "--mu", "0.1", "--quiet", "--output", "-")
    r = paper_task.learn(case=3, mu=0.1)
    assert r.features == cli["features"]
    np.testing.assert_allclose(r.theta, cli["theta"], rtol=0, atol=1e-12)
    assert abs(r.j - cli["j"]) <= 1e-12 and abs(r.j_mle - cli["j_mle"]) <= 1e-12
    assert r.iterations == cli["iterations"] and r.reason == cli["reason"]
    sat = r.satisfaction
    for (n, y), (cn, cy) in zip(sat["per_initial"], cli["satisfaction"]["per_initial"]):
        assert n == cn and abs(y - cy) <= 1e-12
    assert sat["p_max"] == cli["p_max"]
    theta = ",".join(repr(float(t)) for t in r.theta)
    obj = cli_json("objective", str(PAPER), "--case", "3", "--mu", "0.1", "--theta", theta)
    ev = paper_task.evaluate(theta=r.theta, case=3)
    np.testing.assert_allclose(ev.y_bar, obj["y_bar"], rtol=0, atol=1e-12)
    j_mle, j_side, grad = paper_task.objective(r.theta, case=3, mu=0.1)
    assert abs(j_mle - obj["j_mle"]) <= 1e-12 and abs(j_side - obj["j_side"]) <= 1e-12
    np.testing.assert_allclose(grad, obj["gradient"], rtol=0, atol=1e-12)


def test_learn_result_shapes_dtypes_and_json(paper_task):
    r = paper_task.learn(case=2)
    assert r.theta.dtype == np.float64 and r.theta.shape == (5,)
    assert r.case == 2 and r.mu == 0.0
    p = r.policy
    assert p.dtype == np.float64 and p.shape == (len(r.product_states), 4)
    rows = p.sum(axis=1)
    assert np.all((np.abs(rows - 1) < 1e-9) | (rows == 0))
    assert isinstance(r.trace, list) and r.trace[0]["iter"] == 0
    assert len(r.trace) == r.iterations + 1
    import json

    j = json.loads(r.to_json())
    assert j["theta"] == r.theta.tolist() and "p_max" in j
    assert set(r.satisfaction) >= {"per_initial", "min", "mean", "argmin", "p_max"}


def test_callback_sees_every_iteration_and_false_stops_the_run(paper_task):
    seen = []
    r = paper_task.learn(case=3, callback=lambda i, j, g: seen.append((i, j, g)))
    assert [s[0] for s in seen] == list(range(r.iterations + 1))
    stopped = paper_task.learn(case=3, callback=lambda i, j, g: i < 3)
    assert stopped.reason == "stopped" and stopped.iterations == 3


def test_an_exception_in_the_callback_is_raised():
    task = ltl_irl.Task.load(PAPER)

    def boom(i, j, g):
        raise KeyError("from the callback")

    with pytest.raises(KeyError, match="from the callback"):
        task.learn(case=3, callback=boom)


def test_objective_and_its_gradient_against_central_differences(paper_task):
    theta = np.array([0.5, -0.2, 0.3, 0.1, 0.4])
    j_mle, j, grad = paper_task.objective(theta, case=3)
    assert grad.dtype == np.float64 and grad.shape == (5,)
    assert j_mle > 0 and j < j_mle  # μ g(ȳ) > 0 is subtracted
    h = 1e-6
    for k in range(5):
        e = np.zeros(5)
        e[k] = h
        fd = (paper_task.objective(theta + e)[1] - paper_task.objective(theta - e)[1]) / (2 * h)
        assert abs(fd - grad[k]) <= 1e-5 * max(1.0, abs(fd))


def test_evaluate_fixed_policies_bracket_each_other(paper_task):
    uni = paper_task.evaluate()
    best = paper_task.evaluate(policy="optimal")
    worst = paper_task.evaluate(policy="pessimal")
    n = paper_task.product().n_states
    for e in (uni, best, worst):
        assert e.y_bar.shape == (n,) and e.y_bar.dtype == np.float64
        assert len(e.state_names) == n and e.initial.dtype == np.int64
    assert np.all(worst.y_bar <= uni.y_bar + 1e-9) and np.all(uni.y_bar <= best.y_bar + 1e-9)
    assert best.min == pytest.approx(best.y_bar[best.initial].min())


def test_evaluate_an_array_policy_equals_the_uniform_one(paper_task):
    info = paper_task.product()
    uniform = np.full((info.n_states, 4), 0.25)
    a = paper_task.evaluate(policy=uniform)
    np.testing.assert_allclose(a.y_bar, paper_task.evaluate(policy="uniform").y_bar, atol=1e-12)
    with pytest.raises(ltl_irl.TaskError, match="shape"):
        paper_task.evaluate(policy=np.ones((3, 4)))
    not_a_distribution = r"π sums to \d+ at state \d+, not 1: not a distribution"
    with pytest.raises(ltl_irl.TaskError, match=not_a_distribution):
        paper_task.evaluate(policy=np.ones((info.n_states, 4)))
    with pytest.raises(ltl_irl.TaskError, match="`greedy` is not a policy"):
        paper_task.evaluate(policy="greedy")


def test_product_sizes_equal_the_cli(paper_task):
    cli = cli_json("product", str(PAPER), "--format", "json")
    p = paper_task.product()
    assert (p.n_states, p.n_rows, p.n_transitions) == (
        cli["product_states"], cli["product_rows"], cli["product_transitions"])
    assert p.dfa_states == cli["dfa_states"] and p.mdp_states == cli["mdp_states"]
    assert p.per_dfa_state == [q["product_states"] for q in cli["per_dfa_state"]]
    assert p.accepting.dtype == np.bool_ and int(p.accepting.sum()) == cli["accepting_states"]
    assert int(p.reach.sum()) == cli["reach_accepting_states"]
    assert p.origin.shape == (p.n_states, 2) and p.origin.dtype == np.int64
    assert p.dfa.n_states == p.dfa_states


def chain_mdp():
    return ltl_irl.Mdp.load(FIXTURES / "small" / "chain.ron")


def test_a_task_in_memory_equals_the_same_task_from_its_file():
    file_task = ltl_irl.Task.load(FIXTURES / "small" / "chain-task.ron")
    demos = [(states, actions) for _, states, actions in file_task.demonstrations]
    mem = ltl_irl.Task(chain_mdp(), "F b", demos, gamma=0.5, mu=0.1, g="soft-min", tau=0.1,
                       optimizer="gd", step=0.5, seed=3)
    assert mem.settings == file_task.settings
    features = ["f1_demo", "auto_accept", "f5_step"]
    a, b = mem.learn(case=3, features=features), file_task.learn(case=3, features=features)
    np.testing.assert_array_equal(a.theta, b.theta)
    assert a.j == b.j


def test_demonstrations_by_name_as_pairs_or_sequences_agree():
    m = chain_mdp()
    by_index = ltl_irl.Task(m, "F b", [([0, 1], [0])])
    pairs = ltl_irl.Task(m, "F b", [[("s0", "go"), ("s1", "go")]])
    seqs = ltl_irl.Task(m, "F b", [(["s0", "s1"], ["go"])], initial=["s0"])
    assert by_index.demonstrations == [("d1", [0, 1], [0])]
    assert pairs.demonstrations == [("d1", [0, 1], [0, 0])]
    assert seqs.demonstrations == by_index.demonstrations


@pytest.mark.parametrize(
    "kwargs, error, message",
    [
        (dict(formula="F nope"), ltl_irl.FormulaError, "speaks of 'nope'"),
        (dict(formula="G b"), ltl_irl.FormulaError, "co-safe"),
        (dict(demonstrations=[([0, 3], [0])]), ltl_irl.TaskError, "zero probability"),
        (dict(demonstrations=[(["s0"], ["fly"])]), ltl_irl.TaskError, "unknown action `fly`"),
        (dict(mu=-1.0), ltl_irl.TaskError, "setting mu: μ = -1 is not ≥ 0"),
        (dict(gamma=1.0), ltl_irl.TaskError, "γ = 1 is not in \\(0, 1\\)"),
        (dict(optimizer="adam"), ltl_irl.TaskError, "`adam` is not an optimizer"),
        (dict(step=0.1), ltl_irl.TaskError, "only optimizer=\"gd\" takes a fixed step"),
        (dict(initial=[7]), ltl_irl.TaskError, "out of range"),
    ],
)
def test_bad_tasks_raise_with_a_message_naming_the_part(kwargs, error, message):
    args = dict(formula="F b", demonstrations=[([0, 1], [0])])
    args.update(kwargs)
    formula, demos = args.pop("formula"), args.pop("demonstrations")
    with pytest.raises(error, match=message):
        ltl_irl.Task(chain_mdp(), formula, demos, **args)


def test_errors_of_calls_on_a_task(paper_task, tmp_path):
    with pytest.raises(ltl_irl.TaskError, match="4 is not a case"):
        paper_task.learn(case=4)
    with pytest.raises(ltl_irl.TaskError, match="3 values for the 5 features"):
        paper_task.objective([1.0, 2.0, 3.0])
    with pytest.raises(ltl_irl.TaskError, match="feature 'f9'"):
        paper_task.learn(case=3, features=["f9"])
    with pytest.raises(ltl_irl.TaskError, match="Case 1 learns in M without a formula"):
        paper_task.learn(case=1, formula="F y")
    bad = tmp_path / "task.ron"
    bad.write_text('(name: "x", model: Mdp(file: "chain.ron"), formula: "F b", learning: (mu: -1))')
    with pytest.raises(ltl_irl.TaskError, match=r"task.ron:1: field `learning.mu`"):
        ltl_irl.Task.load(bad)
    with pytest.raises(ltl_irl.TaskError, match="loading task"):
        ltl_irl.Task.load(tmp_path / "missing.ron")
    with pytest.raises(ltl_irl.FormulaError, match="formula"):
        (tmp_path / "f.ron").write_text(
            '(name: "x", model: Mdp(file: "%s"), formula: "F zz")' % (FIXTURES / "small" / "chain.ron"))
        ltl_irl.Task.load(tmp_path / "f.ron")


def test_a_solver_failure_is_a_runtime_error(paper_task):
    # θ = 1e300 leaves action probabilities of exactly 0 (e^-745 underflows) and the ȳ
    # system of Eq. (5) singular: a failed run, not bad input (app/tests/errors.rs).
    with pytest.raises(ltl_irl.SolverError, match="singular system") as e:
        paper_task.objective([1e300, 0, 0, 0, 0], case=3)
    assert isinstance(e.value, RuntimeError)
    assert "lower |θ|" in str(e.value)


def test_case1_and_the_judging_formula():
    t = ltl_irl.Task.load(FIXTURES / "paper" / "task-no-safe.ron")
    r = t.learn(case=1, max_iters=20)
    assert r.case == 1 and math.isfinite(r.j)
    assert r.policy.shape[0] == len(r.product_states)


def test_a_formula_given_to_learn_is_checked_as_the_task_files_is(paper_task):
    # A formula no state can satisfy is bad input (it reported ȳ = 0.308 from the CLI).
    with pytest.raises(ltl_irl.FormulaError, match="zz"):
        paper_task.learn(case=3, formula="F zz")


def test_the_maxent_model_equals_the_cli_and_is_named_in_the_result(paper_task):
    cli = cli_json("learn", str(PAPER), "--case", "3", "--policy-model", "maxent", "--quiet",
                   "--output", "-")
    assert cli["policy_model"] == "maxent"
    r = paper_task.learn(case=3, policy_model="maxent")
    assert r.policy_model == "maxent" and paper_task.learn(case=3).policy_model == "boltzmann"
    np.testing.assert_allclose(r.theta, cli["theta"], rtol=0, atol=1e-12)
    assert abs(r.j - cli["j"]) <= 1e-12 and r.grad_norm <= 1e-6
    theta = ",".join(repr(float(t)) for t in r.theta)
    obj = cli_json("objective", str(PAPER), "--case", "3", "--policy-model", "maxent", "--theta",
                   theta)
    j_mle, j_side, grad = paper_task.objective(r.theta, case=3, policy_model="maxent")
    assert abs(j_mle - obj["j_mle"]) <= 1e-12 and abs(j_side - obj["j_side"]) <= 1e-12
    np.testing.assert_allclose(grad, obj["gradient"], rtol=0, atol=1e-12)
    # The models differ: the same θ under Eq. (3) is another objective.
    assert abs(paper_task.objective(r.theta, case=3)[0] - j_mle) > 1e-3
    ev = paper_task.evaluate(theta=r.theta, case=3, policy_model="maxent")
    np.testing.assert_allclose(ev.y_bar, obj["y_bar"], rtol=0, atol=1e-12)
    with pytest.raises(ltl_irl.TaskError, match='policy_model: `soft` is not a policy model'):
        paper_task.learn(case=2, policy_model="soft")


def test_absorbing_failed_ends_equal_the_cli_and_are_named_in_the_result(paper_task):
    cli = cli_json("learn", str(PAPER), "--case", "2", "--terminal", "absorb", "--quiet",
                   "--output", "-")
    assert cli["terminal"] == "absorb"
    r = paper_task.learn(case=2, terminal="absorb")
    assert r.terminal == "absorb" and paper_task.learn(case=2).terminal == "stop"
    np.testing.assert_allclose(r.theta, cli["theta"], rtol=0, atol=1e-12)
    theta = ",".join(repr(float(t)) for t in r.theta)
    obj = cli_json("objective", str(PAPER), "--case", "2", "--terminal", "absorb", "--theta",
                   theta)
    assert obj["terminal"] == "absorb"
    j_mle, _, _ = paper_task.objective(r.theta, case=2, terminal="absorb")
    assert abs(j_mle - obj["j_mle"]) <= 1e-12
    # The failed ends keep paying the step cost: the same θ has another likelihood (at a
    # θ where moves into them are likely; at the learned θ they have π ~ 1e-15).
    generic = [0.3, 0.2, 0.1, 0.4, 0.1]
    stop_j, absorb_j = (paper_task.objective(generic, case=2, terminal=t)[0] for t in ("stop", "absorb"))
    assert abs(stop_j - absorb_j) > 1e-6
    ev = paper_task.evaluate(theta=r.theta, case=2, terminal="absorb")
    np.testing.assert_allclose(ev.y_bar, obj["y_bar"], rtol=0, atol=1e-12)
    # Case 1 learns in M, where no end is known to fail.
    assert paper_task.learn(case=1, terminal="absorb", max_iters=3).terminal == "stop"
    with pytest.raises(ltl_irl.TaskError, match='terminal: `halt` is not a terminal model'):
        paper_task.learn(case=2, terminal="halt")


def test_experts_draw_seeded_nested_demonstrations_a_task_takes(paper_task):
    sp = ltl_irl.experts.shortest_path(paper_task, n=4, seed=3)
    assert [d[0] for d in sp] == ["s3-1", "s3-2", "s3-3", "s3-4"]
    assert ltl_irl.experts.shortest_path(paper_task, n=3, seed=3) == sp[:3]
    assert ltl_irl.experts.shortest_path(paper_task, n=4, seed=4) != sp
    bz = ltl_irl.experts.boltzmann(paper_task, n=2, seed=1)
    assert [d[0] for d in bz] == ["b1-1", "b1-2"] and bz == ltl_irl.experts.boltzmann(paper_task, n=2, seed=1)
    task4 = paper_task.with_demonstrations(sp)
    assert task4.demonstrations == [(n, list(s), list(a)) for n, s, a in sp]
    assert paper_task.demonstrations != task4.demonstrations
    r = task4.learn(case=2, max_iters=5)
    assert r.iterations <= 5 and math.isfinite(r.j)
    with pytest.raises(ltl_irl.TaskError, match="with_demonstrations"):
        paper_task.with_demonstrations([("bad", [0, 55], [2])])
    with pytest.raises(ltl_irl.TaskError, match="the shortest-path expert"):
        ltl_irl.experts.shortest_path(paper_task, n=1, seed=0, start="nowhere")


def test_an_ltlf_task_in_memory_equals_the_ltlf_task_file():
    import pickle

    from_file = ltl_irl.Task.load(FIXTURES / "paper" / "task-ltlf.ron")
    assert from_file.semantics == "ltlf"
    m = from_file.mdp
    demos = from_file.demonstrations
    initial = [s for s, l in enumerate(m.labels) if "r" not in l and "y" not in l]
    mem = ltl_irl.Task(m, "G !r & F g1 & F g2", demos, initial=initial, semantics="ltlf")
    a, b = from_file.learn(case=3), mem.learn(case=3)
    assert a.theta.tobytes() == b.theta.tobytes() and a.satisfaction["min"] == b.satisfaction["min"]
    back = pickle.loads(pickle.dumps(mem))
    assert back.semantics == "ltlf" and back.learn(case=3).theta.tobytes() == b.theta.tobytes()
    with pytest.raises(ltl_irl.FormulaError, match="semantics: Ltlf"):
        ltl_irl.Task(m, "G !r & F g1", demos, initial=initial)


def test_the_log_sum_side_term_and_its_gradient(paper_task):
    m = paper_task.mdp
    initial = [s for s, l in enumerate(m.labels) if "r" not in l and "y" not in l]
    task = ltl_irl.Task(m, paper_task.formula, paper_task.demonstrations, initial=initial,
                        mu=0.01, g="log-sum", eps=0.01)
    assert task.settings["g"] == {"LogSum": {"eps": 0.01}}  # the task file's spelling
    theta = np.array([0.5, -0.2, 0.3, 0.1, 0.4])
    j_mle, j, grad = task.objective(theta, case=3)
    y = task.evaluate(theta=theta, case=3).y_bar
    init = task.product().initial
    assert abs(j - (j_mle - 0.01 * np.sum(np.log(0.01 + y[init])))) <= 1e-9 * abs(j)
    h = 1e-6
    for k in range(5):
        e = np.zeros(5)
        e[k] = h
        fd = (task.objective(theta + e)[1] - task.objective(theta - e)[1]) / (2 * h)
        assert abs(fd - grad[k]) <= 1e-5 * max(1.0, abs(fd))
    with pytest.raises(ltl_irl.TaskError, match='only g="log-sum" takes a floor'):
        ltl_irl.Task(m, paper_task.formula, paper_task.demonstrations, initial=initial, eps=0.1)


def test_a_task_built_in_code_pickles_to_the_same_fit():
    import pickle

    file_task = ltl_irl.Task.load(FIXTURES / "small" / "chain-task.ron")
    demos = [(states, actions) for _, states, actions in file_task.demonstrations]
    mem = ltl_irl.Task(chain_mdp(), "F b", demos, gamma=0.5, mu=0.1, g="soft-min", tau=0.1)
    features = ["f1_demo", "auto_accept", "f5_step"]
    back = pickle.loads(pickle.dumps(mem))
    a, b = mem.learn(case=3, features=features), back.learn(case=3, features=features)
    assert a.theta.tobytes() == b.theta.tobytes() and a.j == b.j and a.satisfaction == b.satisfaction
