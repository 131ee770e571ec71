"""``Mdp.from_gymnasium``: the tabular model ``env.unwrapped.P`` of gymnasium's toy-text
environments (FrozenLake, CliffWalking, Taxi) as rows for ``Mdp.from_arrays``."""

from __future__ import annotations

import numpy as np

# Action names of the toy-text environments, by the class of ``env.unwrapped``.
ACTION_NAMES = {
    "FrozenLakeEnv": ["left", "down", "right", "up"],
    "CliffWalkingEnv": ["up", "right", "down", "left"],
    "TaxiEnv": ["south", "north", "east", "west", "pickup", "dropoff"],
}


def _grid_shape(u, n_states):
    """(rows, cols) of a grid environment whose states are row * cols + col, if known."""
    desc = getattr(u, "desc", None)
    if desc is not None and np.asarray(desc).size == n_states:
        return np.asarray(desc).shape
    shape = getattr(u, "shape", None)
    if shape is not None and len(shape) == 2 and shape[0] * shape[1] == n_states:
        return tuple(shape)
    return None


def _desc_labels(u, n_states):
    """Labels from ``desc`` (one letter per state, lower-cased), or None."""
    desc = getattr(u, "desc", None)
    if desc is None or np.asarray(desc).size != n_states:
        return None
    out = []
    for c in np.asarray(desc).ravel():
        c = c.decode() if isinstance(c, (bytes, np.bytes_)) else str(c)
        out.append([c.lower()] if c.strip() else [])
    return out


def from_gymnasium(env, labels=None):
    from ltl_irl._native import Mdp, TaskError

    u = getattr(env, "unwrapped", env)
    table = getattr(u, "P", None)
    if not isinstance(table, dict):
        raise TaskError(
            f"from_gymnasium: {type(u).__name__} has no tabular model `P` "
            "(a dict state -> action -> [(p, s2, reward, done)]); use a toy-text environment"
        )
    n_states = int(getattr(getattr(u, "observation_space", None), "n", len(table)))
    n_actions = int(getattr(getattr(u, "action_space", None), "n", 0)) or max(
        (len(v) for v in table.values()), default=0
    )
    merged = {}
    terminal = set()
    for s, by_action in table.items():
        for a, outcomes in by_action.items():
            for outcome in outcomes:
                p, s2, done = float(outcome[0]), int(outcome[1]), bool(outcome[3])
                if p <= 0.0:
                    continue
                merged[(int(s), int(a), s2)] = merged.get((int(s), int(a), s2), 0.0) + p
                if done:
                    terminal.add(s2)
    rows = [(s, a, s2, p) for (s, a, s2), p in sorted(merged.items())]
    if labels is not None:
        label_sets = [list(labels(s)) for s in range(n_states)]
    else:
        label_sets = _desc_labels(u, n_states) or [[] for _ in range(n_states)]
    shape = _grid_shape(u, n_states)
    if shape is not None:
        names = [f"r{s // shape[1]}c{s % shape[1]}" for s in range(n_states)]
    else:
        names = [f"s{s}" for s in range(n_states)]
    isd = getattr(u, "initial_state_distrib", None)
    if isd is not None:
        initial = [int(s) for s in np.flatnonzero(np.asarray(isd) > 0) if int(s) not in terminal]
    else:
        initial = [0]
    actions = ACTION_NAMES.get(type(u).__name__)
    if actions is None or len(actions) != n_actions:
        actions = [f"a{a}" for a in range(n_actions)]
    return Mdp.from_arrays(
        rows if rows else np.zeros((n_states, n_actions, n_states)),
        label_sets,
        actions=actions,
        terminal=sorted(terminal),
        initial=initial,
        state_names=names,
    )
