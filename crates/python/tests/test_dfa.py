import json

import pytest

import ltl_irl

PAPER_PHI = "(r | y) | ((!r U y) & (!y U g1) & (!y U g2))"


def test_dfa_of_until_has_three_states_accepting_and_trap():
    d = ltl_irl.Dfa("!h U g")
    assert d.aps == ["g", "h"]
    assert d.n_states == 3 and len(d.states) == 3
    assert d.initial == 0
    assert len(d.accepting) == 1 and len(d.rejecting) == 1
    assert d.accepting != d.rejecting
    edges = d.edges
    assert all(isinstance(f, int) and isinstance(t, int) and isinstance(g, str) for f, t, g in edges)
    assert {f for f, _, _ in edges} == set(range(3))


@pytest.mark.parametrize(
    "word, accepted",
    [
        ([["g"]], True),
        ([[], [], ["g"]], True),
        ([[], ["h"], ["g"]], False),
        ([["h", "g"]], True),
        ([[], []], False),
        ([], False),
    ],
)
def test_accepts_reads_label_sets(word, accepted):
    assert ltl_irl.Dfa("!h U g").accepts(word) is accepted


def test_exports_match_the_cli(tmp_path):
    from conftest import run_cli

    d = ltl_irl.Dfa(PAPER_PHI)
    assert d.to_hoa() == run_cli("dfa", PAPER_PHI, "--format", "hoa")
    assert d.to_dot() == run_cli("dfa", PAPER_PHI)
    assert json.loads(d.to_json()) == json.loads(run_cli("dfa", PAPER_PHI, "--format", "json"))
    assert d.to_hoa().startswith("HOA: v1")
    assert d.to_json() == run_cli("dfa", PAPER_PHI, "--format", "json")


def test_factored_guards_match_the_cli():
    from conftest import run_cli

    pairs = " & ".join(f"(F p{i}a | F p{i}b)" for i in range(3))
    d = ltl_irl.Dfa(pairs)
    for fmt in ["hoa", "dot", "json"]:
        cli = run_cli("dfa", pairs, "--format", fmt, "--guards", "factored")
        assert getattr(d, f"to_{fmt}")(guards="factored") == cli
    assert "[(0 | 1)&(2 | 3)&(4 | 5)] 7" in d.to_hoa(guards="factored")
    assert json.loads(d.to_json(guards="factored"))["guards"] == "factored"
    edges = d.edges_as(guards="factored")
    assert (0, 7, "(p0a | p0b) & (p1a | p1b) & (p2a | p2b)") in edges
    assert [e[:2] for e in edges] == [e[:2] for e in d.edges]
    assert d.edges_as() == d.edges
    with pytest.raises(ltl_irl.TaskError, match="not a guard form"):
        d.edges_as(guards="bdd")
    assert "guards" not in json.loads(d.to_json())
    with pytest.raises(ltl_irl.TaskError, match="not a guard form"):
        d.to_hoa(guards="bdd")


def test_restricted_alphabet_and_a_letter_outside_it():
    d = ltl_irl.Dfa("F a", aps=[["a"], []])
    assert d.accepts([[], ["a"]])
    with pytest.raises(ltl_irl.TaskError, match="not in the alphabet"):
        ltl_irl.Dfa("F a & F b", aps=[["a"], []]).accepts([["b"]])


def test_bad_formula_is_a_formula_error_with_the_cli_caret():
    with pytest.raises(ltl_irl.FormulaError) as e:
        ltl_irl.Dfa("a U")
    assert str(e.value) == "invalid formula: expected a formula after 'U' at 3\n  a U\n     ^"
    assert isinstance(e.value, ValueError)


def test_not_co_safe_is_a_formula_error():
    with pytest.raises(ltl_irl.FormulaError, match="co-safe"):
        ltl_irl.Dfa("G a")


def test_budget_is_a_solver_error_naming_the_option():
    # Over the full alphabet the budget bounds the construction's decision-diagram nodes
    # (17 for this formula; the states × letters table it used to bound is gone).
    with pytest.raises(ltl_irl.SolverError, match="max_table_entries = 16") as e:
        ltl_irl.Dfa("F a & F b & F c", max_table_entries=16)
    assert isinstance(e.value, RuntimeError)
    assert "budget" in str(e.value)


def test_an_ltlf_dfa_reads_any_formula_on_finite_traces_and_pickles():
    import json
    import pickle

    d = ltl_irl.Dfa("G !r & F g", semantics="ltlf")
    assert json.loads(d.to_json())["semantics"] == "ltlf"
    assert pickle.loads(pickle.dumps(d)).to_json() == d.to_json()
    with pytest.raises(ltl_irl.FormulaError, match="not co-safe"):
        ltl_irl.Dfa("G !r & F g")
    with pytest.raises(ltl_irl.TaskError, match="is not a semantics"):
        ltl_irl.Dfa("F g", semantics="infinite")
