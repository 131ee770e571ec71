"""Figure 5's μ sweep (Case 3, μ ∈ {0} ∪ 13 values from 1e-4 to 10, seeds 1–3, L-BFGS to
convergence, as `cargo xtask reproduce-paper` runs it) on one thread and on two: the fits
release the GIL, so `concurrent.futures` threads run them side by side.

    python crates/python/examples/mu_sweep_threads.py [--output docs/results/python-threads.md]

Prints the seconds of each run and the speed-up, measured in this run; the results of
the two runs are checked to be equal. Writes a figure (ȳ mean against μ) with matplotlib
when it is installed."""
import argparse
import concurrent.futures
import os
import pathlib
import platform
import time

import numpy as np

import ltl_irl

ROOT = pathlib.Path(__file__).resolve().parents[3]
MUS = [0.0] + [10 ** (-4 + 5 * i / 12) for i in range(13)]
SEEDS = [1, 2, 3]


def fit(task, mu, seed):
    r = task.learn(case=3, mu=mu, seed=seed)
    return mu, seed, r.theta, r.j, r.satisfaction["mean"]


def sweep(task, threads):
    jobs = [(mu, seed) for mu in MUS for seed in SEEDS]
    t = time.perf_counter()
    if threads == 1:
        out = [fit(task, mu, seed) for mu, seed in jobs]
    else:
        with concurrent.futures.ThreadPoolExecutor(max_workers=threads) as pool:
            out = list(pool.map(lambda job: fit(task, *job), jobs))
    return time.perf_counter() - t, out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--output", help="write the table as Markdown here")
    ap.add_argument("--figure", default="mu_sweep.png")
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    task = ltl_irl.Task.load(ROOT / "fixtures" / "paper" / "task.ron")
    load_before = os.getloadavg()[0]
    sweep(task, 1)  # warm-up: page in the library, fill caches
    ones, twos = [], []
    for _ in range(args.repeats):  # alternated, so that a change of load hits both
        one, seq = sweep(task, 1)
        two, par = sweep(task, 2)
        for a, b in zip(seq, par):
            assert a[:2] == b[:2] and np.array_equal(a[2], b[2]) and a[3] == b[3], (a, b)
        ones.append(one)
        twos.append(two)
    one, two = float(np.median(ones)), float(np.median(twos))
    fits = len(seq)
    rows = [
        ("one thread", one, 1.0, ones),
        ("two threads", two, one / two, twos),
    ]
    lines = [
        "# The μ sweep of Figure 5 from Python, on one thread and on two",
        "",
        f"{fits} fits (Case 3, {len(MUS)} values of μ × seeds {SEEDS}, L-BFGS to convergence) "
        "on the paper's task, through `ltl_irl.Task.learn`, which releases the GIL; "
        "two threads by `concurrent.futures.ThreadPoolExecutor(max_workers=2)`. Both runs "
        "give bit-identical θ and J. Speed-up = one thread's seconds / two threads', "
        "measured in the same run.",
        "",
        f"Machine: {os.cpu_count()} cores, Python {platform.python_version()}; load average "
        f"(1 min) {load_before:.2f} before the run, {os.getloadavg()[0]:.2f} after: other "
        "processes on the machine take from the second core what they use, so the speed-up "
        "is bounded by the share of it they leave (that the GIL is released is tested "
        "apart, in crates/python/tests/test_threads.py).",
        "",
        f"Each configuration ran {args.repeats} times, alternating; the table gives the "
        "median seconds (every run in the last column).",
        "",
        "| run | median seconds | speed-up | runs |",
        "|---|---:|---:|---|",
    ] + [
        f"| {n} | {s:.3f} | {x:.2f}× | {', '.join(f'{r:.3f}' for r in runs)} |"
        for n, s, x, runs in rows
    ] + [
        "",
        "Command: `python crates/python/examples/mu_sweep_threads.py --output "
        "docs/results/python-threads.md` (after `pip install ./crates/python`).",
        "",
    ]
    text = "\n".join(lines)
    print(text)
    if args.output:
        pathlib.Path(args.output).write_text(text)
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no figure")
        return
    means = {mu: np.mean([r[4] for r in seq if r[0] == mu]) for mu in MUS}
    xs = [max(mu, 1e-5) for mu in MUS]
    plt.semilogx(xs, [means[mu] for mu in MUS], "o-")
    plt.xlabel("μ (0 drawn at 1e-5)")
    plt.ylabel("mean ȳ over S_I")
    plt.title("Figure 5 from Python")
    plt.savefig(args.figure, dpi=120)
    print(f"wrote {args.figure}")


if __name__ == "__main__":
    main()
