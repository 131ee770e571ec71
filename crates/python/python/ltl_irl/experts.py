"""The experts of ``cargo xtask robustness``, with their seeds: demonstrations a worker
process can draw itself (the same ones, bit for bit, as the study's).

>>> task = ltl_irl.Task.load("fixtures/paper/task.ron")
>>> task4 = task.with_demonstrations(ltl_irl.experts.shortest_path(task, n=4, seed=3))

Each function returns a list of ``(name, states, actions)`` (state and action indices of
the task's MDP), as :attr:`Task.demonstrations` gives them and
:meth:`Task.with_demonstrations` takes them. Sets drawn from one seed are nested: the
first ``m`` of ``n`` are the draws with ``n = m``.
"""

from typing import Optional, Sequence

from ltl_irl import _native

# The paper's grid: its blue start, yellow goal, red cells, the two greens, and the
# upper-right block (rows 1–3, columns 8–10) the paper's expert never enters.
_PAPER_FORBIDDEN = [(r, c) for r in range(1, 4) for c in range(8, 11)]


def shortest_path(
    task: "_native.Task",
    n: int,
    seed: int,
    *,
    start: str = "b",
    goal: str = "y",
    avoid: Sequence[str] = ("r",),
    waypoints: Sequence[str] = ("g1", "g2"),
    forbidden: Optional[Sequence[tuple[int, int]]] = None,
) -> list[tuple[str, list[int], list[int]]]:
    """``n`` demonstrations of the randomised shortest-path expert on a grid task.

    Each visits the ``waypoints`` in a uniform random order by shortest paths that never
    enter a cell labelled in ``avoid`` or a ``forbidden`` (row, column) cell (1-based),
    then the ``goal``; it starts at the ``start`` cell with probability ½, otherwise at a
    uniform free cell of S_I, and breaks ties by a uniform order of the four moves. The
    defaults are the paper's task. Named ``s{seed}-{k}``.
    """
    cells = _PAPER_FORBIDDEN if forbidden is None else [tuple(c) for c in forbidden]
    return _native._shortest_path(task, n, seed, start, goal, list(avoid), list(waypoints), cells)


def boltzmann(
    task: "_native.Task",
    n: int,
    seed: int,
    *,
    r_progress: float = 8.0,
    r_trap: float = 8.0,
    gamma: float = 0.9,
    max_steps: int = 200,
    max_draws: int = 1000,
) -> list[tuple[str, list[int], list[int]]]:
    """``n`` demonstrations of the Boltzmann expert: the maximum-entropy policy of a
    reward on the DFA's transitions (``r_progress`` for entering an accepting state or
    one closer to acceptance, ``-r_trap`` for entering the trap). Each demonstration
    starts at a uniform cell of S_I and is drawn from it, at most ``max_steps`` actions,
    until a draw satisfies the formula (at most ``max_draws`` draws), so that the kept
    starts stay uniform over S_I. The defaults are the study's. Named ``b{seed}-{k}``.
    """
    return _native._boltzmann(task, n, seed, r_progress, r_trap, gamma, max_steps, max_draws)
