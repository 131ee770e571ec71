import numpy as np
import pytest

import ltl_irl

gym = pytest.importorskip("gymnasium")


def dense_from_P(u):
    n_s, n_a = u.observation_space.n, u.action_space.n
    t = np.zeros((n_s, n_a, n_s))
    done = set()
    for s in range(n_s):
        for a in range(n_a):
            for p, s2, _, d in u.P[s][a]:
                t[s, a, s2] += p
                if d and p > 0:
                    done.add(s2)
    return t, done


@pytest.mark.parametrize("map_name, n", [("4x4", 16), ("8x8", 64)])
@pytest.mark.parametrize("slippery", [True, False])
def test_frozen_lake_model_labels_and_terminals(map_name, n, slippery):
    env = gym.make("FrozenLake-v1", map_name=map_name, is_slippery=slippery)
    m = ltl_irl.Mdp.from_gymnasium(env)
    u = env.unwrapped
    assert m.n_states == n and m.n_actions == 4
    assert m.actions == ["left", "down", "right", "up"]
    desc = np.asarray(u.desc).ravel()
    assert m.labels == [[c.decode().lower()] for c in desc]
    t, done = dense_from_P(u)
    assert set(np.flatnonzero(m.terminal)) == done
    assert done == {s for s, c in enumerate(desc) if c in (b"H", b"G")}
    s, a, s2, p = m.rows()
    mine = np.zeros_like(t)
    mine[s, a, s2] = p
    keep = ~m.terminal
    np.testing.assert_allclose(mine[keep], t[keep], atol=1e-12)
    assert m.initial.tolist() == [0]
    assert m.state_names[n - 1] == ("r3c3" if n == 16 else "r7c7")


def test_frozen_lake_learns_with_the_avoid_holes_formula():
    env = gym.make("FrozenLake-v1", map_name="4x4", is_slippery=True)
    m = ltl_irl.Mdp.from_gymnasium(env)
    demos = [([0, 4, 8, 9, 13, 14, 15], ["down", "down", "right", "down", "right", "right"])]
    task = ltl_irl.Task(m, "!h U g", demos, features=["f1_demo", "auto_accept", "auto_trap", "f5_step"])
    r = task.learn(case=3, max_iters=50)
    assert 0.0 < r.satisfaction["mean"] <= r.satisfaction["p_max"]["p_max_mean"] + 1e-9
    assert r.satisfaction["p_max"]["p_max_mean"] > 0.7  # the slippery 4×4 lake: P_max ≈ 0.82


def test_cliff_walking_with_a_label_function():
    env = gym.make("CliffWalking-v1") if "CliffWalking-v1" in gym.registry else gym.make("CliffWalking-v0")
    u = env.unwrapped
    cliff = set(np.flatnonzero(np.asarray(u._cliff).ravel()))
    m = ltl_irl.Mdp.from_gymnasium(env, labels=lambda s: ["cliff"] if s in cliff else (["goal"] if s == 47 else []))
    assert m.n_states == 48 and m.n_actions == 4
    assert m.actions == ["up", "right", "down", "left"]
    assert np.flatnonzero(m.terminal).tolist() == [47]
    assert m.initial.tolist() == [36]
    t, _ = dense_from_P(u)
    s, a, s2, p = m.rows()
    mine = np.zeros_like(t)
    mine[s, a, s2] = p
    np.testing.assert_allclose(mine[:47], t[:47], atol=1e-12)
    path = [36, 24, 25, 26, 27, 28, 29, 30, 31, 32, 33, 34, 35, 47]
    acts = ["up"] + ["right"] * 11 + ["down"]
    task = ltl_irl.Task(m, "!cliff U goal", [(path, acts)])
    assert task.product().n_states > 0
    assert task.evaluate(policy="optimal").min == pytest.approx(1.0)


def test_an_environment_without_a_model_is_a_task_error():
    with pytest.raises(ltl_irl.TaskError, match="no tabular model"):
        ltl_irl.Mdp.from_gymnasium(object())


def test_a_pickled_frozen_lake_task_learns_the_same_numbers():
    import pickle

    env = gym.make("FrozenLake-v1", map_name="8x8", is_slippery=True)
    m = ltl_irl.Mdp.from_gymnasium(env)
    path = [0, 1, 2, 3, 4, 5, 6, 7, 15, 23, 31, 39, 47, 55, 63]
    acts = ["right"] * 7 + ["down"] * 7
    task = ltl_irl.Task(m, "!h U g", [(path, acts)], features=["f1_demo", "auto_accept", "auto_trap", "f5_step"])
    back = pickle.loads(pickle.dumps(task))
    a, b = task.learn(case=3), back.learn(case=3)
    assert a.theta.tobytes() == b.theta.tobytes() and a.j == b.j
    assert a.satisfaction == b.satisfaction and a.policy.tobytes() == b.policy.tobytes()
