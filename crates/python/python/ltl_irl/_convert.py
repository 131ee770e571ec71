"""Plain rows from the inputs ``Mdp.from_arrays`` and ``Task`` accept (the native module
calls these; they hold no modelling logic, only the shapes of Python inputs)."""

from __future__ import annotations

import numbers

import numpy as np


def _error(what: str, message: str) -> Exception:
    from ltl_irl._native import TaskError

    return TaskError(f"{what}: {message}")


def transition_rows(transitions):
    """``(n_states, n_actions, s, a, s2, p)`` from a dense ``(S, A, S)`` array or a
    sequence of ``(s, a, s2, p)`` rows; the index arrays are int64, ``p`` float64."""
    if isinstance(transitions, np.ndarray) and transitions.ndim == 3:
        t = np.asarray(transitions, dtype=np.float64)
        n_s, n_a, n_t = t.shape
        if n_t != n_s:
            raise _error("transitions", f"shape {t.shape} is not (S, A, S)")
        s, a, s2 = np.nonzero(t)
        p = t[s, a, s2]
        return n_s, n_a, s.astype(np.int64).tolist(), a.astype(np.int64).tolist(), s2.astype(np.int64).tolist(), p.tolist()
    try:
        rows = np.asarray(transitions, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise _error("transitions", f"give an (S, A, S) array or (s, a, s2, p) rows ({e})") from None
    if rows.size == 0:
        return 0, 0, [], [], [], []
    if rows.ndim == 3:
        return transition_rows(rows)
    if rows.ndim != 2 or rows.shape[1] != 4:
        raise _error("transitions", f"shape {rows.shape}: give an (S, A, S) array or (s, a, s2, p) rows")
    idx = rows[:, :3]
    if not np.all(np.isfinite(idx)) or np.any(idx != np.round(idx)):
        raise _error("transitions", "the s, a and s2 columns must be whole numbers")
    idx = idx.astype(np.int64)
    n_s = int(max(idx[:, 0].max(), idx[:, 2].max())) + 1
    n_a = int(idx[:, 1].max()) + 1
    return n_s, n_a, idx[:, 0].tolist(), idx[:, 1].tolist(), idx[:, 2].tolist(), rows[:, 3].tolist()


def label_sets(labels):
    """A list of lists of str, one per state."""
    out = []
    for s, ls in enumerate(labels):
        if isinstance(ls, str):
            ls = [ls] if ls else []
        try:
            out.append([str(x) for x in ls])
        except TypeError:
            raise _error("labels", f"state {s}: give an iterable of proposition names") from None
    return out


def state_indices(spec, n_states, what):
    """Indices from ``None``, a bool mask of length ``n_states`` or a sequence of ints."""
    if spec is None:
        return []
    arr = np.asarray(spec)
    if arr.dtype == bool:
        if arr.shape != (n_states,):
            raise _error(what, f"a mask of shape {arr.shape} for {n_states} states")
        return np.flatnonzero(arr).astype(np.int64).tolist()
    return [int(x) for x in arr.ravel()]


def indices(spec, names, what):
    """Indices from a sequence of ints or names (``names[i]`` is the name of index i)."""
    lookup = {n: i for i, n in enumerate(names)}
    out = []
    for x in spec:
        if isinstance(x, str):
            if x not in lookup:
                raise _error(what, f"unknown name `{x}`")
            out.append(lookup[x])
        elif isinstance(x, numbers.Integral):
            out.append(int(x))
        else:
            raise _error(what, f"`{x!r}` is neither an index nor a name")
    return out


def demonstrations(demos, state_names, action_names):
    """``(name, states, actions)`` with indices, from lists of ``(state, action)`` pairs,
    ``(states, actions)`` pairs of sequences, ``(name, states, actions)`` triples (as
    ``Task.demonstrations`` and ``ltl_irl.experts`` give them) or dicts, by index or by
    name."""
    states_by = {n: i for i, n in enumerate(state_names)}
    actions_by = {n: i for i, n in enumerate(action_names)}

    def one(x, lookup, kind, name):
        if isinstance(x, str):
            if x not in lookup:
                raise _error(f"demonstration {name}", f"unknown {kind} `{x}`")
            return lookup[x]
        if isinstance(x, numbers.Integral):
            return int(x)
        raise _error(f"demonstration {name}", f"{kind} `{x!r}` is neither an index nor a name")

    out = []
    for k, d in enumerate(demos):
        name = f"d{k + 1}"
        if isinstance(d, dict):
            name = str(d.get("name", name))
            states, actions = list(d["states"]), list(d["actions"])
        elif isinstance(d, tuple) and len(d) == 2:
            states, actions = list(d[0]), list(d[1])
        elif isinstance(d, tuple) and len(d) == 3 and isinstance(d[0], str):
            name, states, actions = d[0], list(d[1]), list(d[2])
        else:
            try:
                pairs = [tuple(p) for p in d]
            except TypeError:
                raise _error(f"demonstration {name}", "give (state, action) pairs") from None
            if any(len(p) != 2 for p in pairs):
                raise _error(
                    f"demonstration {name}",
                    "give a list of (state, action) pairs or a tuple (states, actions)",
                )
            states = [p[0] for p in pairs]
            actions = [p[1] for p in pairs]
        out.append((
            name,
            [one(s, states_by, "state", name) for s in states],
            [one(a, actions_by, "action", name) for a in actions],
        ))
    return out
