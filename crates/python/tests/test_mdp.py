import numpy as np
import pytest

import ltl_irl
from conftest import FIXTURES

# s0 --go--> s1 (goal) or s2 (1/2 each); s2 --stay--> s2, --quit--> s3 (terminal)
DENSE = np.zeros((4, 3, 4))
DENSE[0, 0, 1] = DENSE[0, 0, 2] = 0.5
DENSE[1, 0, 0] = 1.0
DENSE[2, 1, 2] = 1.0
DENSE[2, 2, 3] = 1.0
LABELS = [["a"], ["b"], [], []]


def chain(**kw):
    return ltl_irl.Mdp.from_arrays(
        DENSE, LABELS, actions=["go", "stay", "quit"], terminal=[3], initial=[0], **kw
    )


def test_dense_arrays_give_the_sparse_rows():
    m = chain()
    assert (m.n_states, m.n_actions, m.n_rows, m.n_transitions) == (4, 3, 4, 5)
    assert m.actions == ["go", "stay", "quit"]
    assert m.state_names == ["s0", "s1", "s2", "s3"]
    assert m.aps == ["a", "b"]
    assert m.labels == LABELS
    s, a, t, p = m.rows()
    for arr, dt in zip((s, a, t, p), (np.int64, np.int64, np.int64, np.float64)):
        assert arr.dtype == dt and arr.shape == (5,)
    dense = np.zeros_like(DENSE)
    dense[s, a, t] = p
    np.testing.assert_array_equal(dense, DENSE)
    assert m.initial.tolist() == [0] and m.initial.dtype == np.int64
    assert m.terminal.tolist() == [False, False, False, True] and m.terminal.dtype == np.bool_


def test_sparse_rows_with_duplicates_are_merged_and_equal_the_dense_form():
    rows = [(0, 0, 1, 0.25), (0, 0, 1, 0.25), (0, 0, 2, 0.5), (1, 0, 0, 1.0), (2, 1, 2, 1.0), (2, 2, 3, 1.0)]
    m = ltl_irl.Mdp.from_arrays(rows, LABELS, actions=["go", "stay", "quit"], terminal=[3], initial=[0])
    assert [x.tolist() for x in m.rows()] == [x.tolist() for x in chain().rows()]


def test_defaults_names_actions_and_initial_states_and_a_terminal_mask():
    m = ltl_irl.Mdp.from_arrays(DENSE, LABELS, terminal=np.array([False, False, False, True]))
    assert m.actions == ["a0", "a1", "a2"]
    assert m.initial.tolist() == [0, 1, 2]
    named = chain(state_names=["start", "goal", "sink", "end"])
    assert named.state_names[1] == "goal"


@pytest.mark.parametrize(
    "change, message",
    [
        (lambda d: d.__setitem__((0, 0, 1), 0.4), "probabilities sum to 0.9"),
        (lambda d: d.__setitem__((0, 0, 1), -0.5), "negative"),
        (lambda d: d.__setitem__((2, slice(None), slice(None)), 0.0), "s2 is not terminal and has no rows"),
    ],
)
def test_bad_rows_are_task_errors_with_the_builders_message(change, message):
    d = DENSE.copy()
    change(d)
    with pytest.raises(ltl_irl.TaskError, match=message) as e:
        ltl_irl.Mdp.from_arrays(d, LABELS, terminal=[3], initial=[0])
    assert str(e.value).startswith("building the MDP: ")


def test_sizes_that_do_not_fit_are_task_errors():
    with pytest.raises(ltl_irl.TaskError, match="3 label sets for 4 states"):
        ltl_irl.Mdp.from_arrays(DENSE, LABELS[:3], terminal=[3])
    with pytest.raises(ltl_irl.TaskError, match="initial: index 9 is out of range"):
        ltl_irl.Mdp.from_arrays(DENSE, LABELS, terminal=[3], initial=[9])
    with pytest.raises(ltl_irl.TaskError, match="2 names for 3 actions"):
        ltl_irl.Mdp.from_arrays(DENSE, LABELS, terminal=[3], actions=["x", "y"])
    with pytest.raises(ltl_irl.TaskError, match="not \\(S, A, S\\)"):
        ltl_irl.Mdp.from_arrays(np.zeros((2, 1, 3)), [[], []])


def test_load_reads_every_model_kind_of_a_task_file():
    ron = ltl_irl.Mdp.load(FIXTURES / "small" / "chain.ron")
    assert [x.tolist() for x in ron.rows()] == [x.tolist() for x in chain().rows()]
    drn = ltl_irl.Mdp.load(FIXTURES / "import" / "die.drn")
    prism = ltl_irl.Mdp.load(FIXTURES / "import" / "die.tra")
    assert drn.n_states == prism.n_states == 13
    assert "six" in drn.aps and "six" in prism.aps
    np.testing.assert_allclose(drn.rows()[3], prism.rows()[3])
    grid = ltl_irl.Mdp.load(
        FIXTURES / "paper" / "map.txt",
        legend={"B": ["b"], "Y": ["y"], "R": ["r"], "1": ["g1"], "2": ["g2"], ".": ["w"]},
        terminal=["y"],
    )
    assert grid.n_states == 100 and grid.n_actions == 4


def test_load_errors_name_the_file():
    with pytest.raises(ltl_irl.TaskError, match="nope.ron"):
        ltl_irl.Mdp.load("nope.ron")
    with pytest.raises(ltl_irl.TaskError, match="needs `legend`"):
        ltl_irl.Mdp.load(FIXTURES / "paper" / "map.txt")
    with pytest.raises(ltl_irl.TaskError, match="slip probability 1.5"):
        ltl_irl.Mdp.load(FIXTURES / "paper" / "map.txt", legend={".": ["w"]}, slip=1.5)


def test_a_map_is_read_as_every_input_is(tmp_path):
    # Through the shared reader (size, FIFO and UTF-8 checks): a directory is refused
    # with the reader's message, not an OS error.
    folder = tmp_path / "map.txt"
    folder.mkdir()
    with pytest.raises(ltl_irl.TaskError, match="directory"):
        ltl_irl.Mdp.load(folder, legend={".": ["w"]})
