"""FrozenLake 8×8, slippery, from gymnasium: demonstrations sampled with gymnasium's own
`env.step` under an optimal policy, the specification `!h U g` (stay off the holes until
the goal), and Case 2 (MLIRL in the product) against Case 3 (J_side, μ = 1).

    pip install gymnasium [matplotlib]
    python crates/python/examples/frozenlake.py [--demos 20] [--seed 0] [--figure frozenlake.png]

Prints, for both cases, the probability of satisfying the formula under the learned policy
(mean over the cells, and at the start) next to P_max, the best any policy achieves."""
import argparse

import gymnasium as gym
import numpy as np

import ltl_irl

FEATURES = ["f1_demo", "auto_accept", "auto_trap", "f5_step"]


def optimal_policy(u, sweeps=2000):
    """Greedy policy of the probability of reaching G without falling into a hole (value
    iteration on the tabular model `u.P`)."""
    n_s, n_a = u.observation_space.n, u.action_space.n
    desc = np.asarray(u.desc).ravel()
    v = (desc == b"G").astype(float)
    final = (desc == b"G") | (desc == b"H")
    for _ in range(sweeps):
        q = np.array([[sum(p * v[s2] for p, s2, _, _ in u.P[s][a]) for a in range(n_a)] for s in range(n_s)])
        v_new = np.where(final, v, q.max(axis=1))
        if np.max(np.abs(v_new - v)) < 1e-12:
            break
        v = v_new
    return q.argmax(axis=1)


def sample_demos(env, pi, n, seed):
    demos = []
    for k in range(n):
        s, _ = env.reset(seed=seed + k)
        states, actions = [int(s)], []
        while True:
            a = int(pi[s])
            s, _, terminated, truncated, _ = env.step(a)
            states.append(int(s))
            actions.append(a)
            if terminated or truncated:
                break
        demos.append((states, actions))
    return demos


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--demos", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--mu", type=float, default=1.0)
    ap.add_argument("--figure", default="frozenlake.png")
    args = ap.parse_args()
    env = gym.make("FrozenLake-v1", map_name="8x8", is_slippery=True)
    u = env.unwrapped
    mdp = ltl_irl.Mdp.from_gymnasium(env)
    demos = sample_demos(env, optimal_policy(u), args.demos, args.seed)
    reached = sum(mdp.labels[d[0][-1]] == ["g"] for d in demos)
    print(f"{len(demos)} demonstrations, {reached} reach the goal, {sum(len(d[1]) for d in demos)} steps")
    cells = [s for s, l in enumerate(mdp.labels) if l in (["f"], ["s"])]
    task = ltl_irl.Task(mdp, "!h U g", demos, initial=cells, features=FEATURES)
    results = {}
    for case, mu in ((2, None), (3, args.mu)):
        r = task.learn(case=case, mu=mu)
        sat = r.satisfaction
        at_start = dict(sat["per_initial"])["r0c0"]
        p_max = sat["p_max"]
        print(
            f"Case {case}{'' if mu is None else f' (μ = {mu})'}: θ = {np.round(r.theta, 3)}, "
            f"ȳ mean {sat['mean']:.4f} (P_max mean {p_max['p_max_mean']:.4f}), ȳ at the start "
            f"{at_start:.4f} (P_max {dict(p_max['p_max'])['r0c0']:.4f}), worst ȳ/P_max "
            f"{p_max['worst_ratio']:.3f} at {p_max['worst_ratio_at']}"
        )
        results[case] = sat
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no figure")
        return
    fig, axes = plt.subplots(1, 2, figsize=(9, 4.2))
    for ax, (case, sat) in zip(axes, results.items()):
        grid = np.full(64, np.nan)
        names = mdp.state_names
        for name, y in sat["per_initial"]:
            grid[names.index(name)] = y
        im = ax.imshow(grid.reshape(8, 8), vmin=0, vmax=1, cmap="viridis")
        for s, l in enumerate(mdp.labels):
            if l in (["h"], ["g"]):
                ax.text(s % 8, s // 8, l[0].upper(), ha="center", va="center", color="w")
        ax.set_title(f"Case {case}: ȳ mean {sat['mean']:.3f}")
        ax.set_xticks([])
        ax.set_yticks([])
    fig.colorbar(im, ax=axes, shrink=0.8, label="P(!h U g)")
    fig.savefig(args.figure, dpi=120)
    print(f"wrote {args.figure}")


if __name__ == "__main__":
    main()
