"""A robustness sweep as Ray tasks: experts × seeds × demonstration counts × cases × μ on
the paper's task, each fit a Ray task that draws its own demonstrations
(`ltl_irl.experts`) and learns (L-BFGS to convergence, as `cargo xtask robustness`'s
"converged" procedure), the results collected into one JSON and one CSV whose rows have
the robustness study's fields.

    pip install ./crates/python ray
    python crates/python/examples/ray_sweep.py --quick            # a local Ray, 16 fits
    python crates/python/examples/ray_sweep.py                    # the full sweep, 240 fits
    RAY_ADDRESS=ray://head:10001 python crates/python/examples/ray_sweep.py   # a cluster

`--address` (or `RAY_ADDRESS`) joins an existing cluster; without either, `ray.init()`
starts a local one with `--num-cpus` workers (default: all cores). `--check` runs the same
fits in this process too and checks that θ, J and ȳ are equal bit for bit. The task is
sent to the workers once (`ray.put`), pickled in its versioned byte form
(`pickle.dumps(task)`: the model's arrays, formula, demonstrations and settings).
"""
import argparse
import csv
import json
import os
import pathlib
import pickle
import sys
import time

import ltl_irl

ROOT = pathlib.Path(__file__).resolve().parents[3]
TASK = ROOT / "fixtures" / "paper" / "task.ron"

FULL = {"experts": ["shortest-path", "boltzmann"], "seeds": list(range(1, 11)),
        "counts": [1, 4, 16], "mus": [0.01, 0.1, 1.0]}
QUICK = {"experts": ["shortest-path", "boltzmann"], "seeds": [1, 2], "counts": [1, 4],
         "mus": [0.01]}
FIELDS = ["id", "expert", "seed", "count", "case", "procedure", "mu", "policy_model",
          "stop_reason", "iterations", "grad_norm", "j", "j_mle", "min", "mean", "argmin",
          "seconds", "features", "theta", "demonstrations"]


def jobs(grid):
    """Every (expert, seed, count, case, μ): Case 2 once (μ = 0), Case 3 at each μ."""
    out = []
    for expert in grid["experts"]:
        for seed in grid["seeds"]:
            for count in grid["counts"]:
                out.append((expert, seed, count, 2, 0.0))
                out.extend((expert, seed, count, 3, mu) for mu in grid["mus"])
    return out


def fit(task, expert, seed, count, case, mu):
    """One row: the expert's demonstrations, a converged fit, its satisfaction."""
    draw = ltl_irl.experts.shortest_path if expert == "shortest-path" else ltl_irl.experts.boltzmann
    demos = draw(task, n=count, seed=seed)
    r = task.with_demonstrations(demos).learn(case=case, mu=mu, optimizer="lbfgs", gradient="exact")
    sat = r.satisfaction
    return {
        "id": f"{expert}/s{seed}/n{count}/case{case}/mu{mu:g}",
        "expert": expert, "seed": seed, "count": count, "case": case, "procedure": "converged",
        "mu": r.mu, "policy_model": r.policy_model, "stop_reason": r.reason,
        "iterations": r.iterations, "grad_norm": r.grad_norm, "j": r.j, "j_mle": r.j_mle,
        "min": sat["min"], "mean": sat["mean"], "argmin": sat["argmin"],
        "seconds": json.loads(r.to_json())["seconds"], "features": r.features,
        "theta": [float(t) for t in r.theta], "demonstrations": [d[0] for d in demos],
        "per_initial": sat["per_initial"],
    }


def ship_sizes(task):
    """Bytes of `pickle.dumps` for the paper's task and FrozenLake 8×8 (20 demonstrations
    of `frozenlake.py`'s optimal policy, seed 0), what each Ray task's argument costs."""
    print(f"paper task: {len(pickle.dumps(task))} bytes pickled")
    try:
        import gymnasium as gym
    except ImportError:
        print("FrozenLake 8×8: not measured (pip install gymnasium)")
        return
    sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
    import frozenlake

    env = gym.make("FrozenLake-v1", map_name="8x8", is_slippery=True)
    mdp = ltl_irl.Mdp.from_gymnasium(env)
    demos = frozenlake.sample_demos(env, frozenlake.optimal_policy(env.unwrapped), 20, 0)
    cells = [s for s, l in enumerate(mdp.labels) if l in (["f"], ["s"])]
    lake = ltl_irl.Task(mdp, "!h U g", demos, initial=cells, features=frozenlake.FEATURES)
    print(f"FrozenLake 8×8 task (20 demonstrations): {len(pickle.dumps(lake))} bytes pickled")


def run_on_ray(task, work, address, num_cpus):
    import ray

    if address:
        ray.init(address=address)
    else:
        ray.init(num_cpus=num_cpus)
    remote_fit = ray.remote(fit)
    task_ref = ray.put(task)
    pending = [remote_fit.remote(task_ref, *job) for job in work]
    done, t0 = {}, time.perf_counter()
    index = {ref: i for i, ref in enumerate(pending)}
    while pending:
        ready, pending = ray.wait(pending, num_returns=1)
        for ref in ready:
            done[index[ref]] = ray.get(ref)
        print(f"\r{len(done)}/{len(work)} fits done, {time.perf_counter() - t0:.1f} s",
              end="", file=sys.stderr, flush=True)
    print(file=sys.stderr)
    ray.shutdown()
    return [done[i] for i in range(len(work))]


def compare(task, work, num_cpus, repeats):
    """Seconds of the sweep in this process on one thread, on `num_cpus` threads
    (`ThreadPoolExecutor`: the fits release the GIL) and on a local Ray of `num_cpus`
    (its start included), run alternately `repeats` times; the results checked equal."""
    import concurrent.futures
    import platform

    def serial():
        return [fit(task, *job) for job in work]

    def threads():
        with concurrent.futures.ThreadPoolExecutor(max_workers=num_cpus) as pool:
            return list(pool.map(lambda job: fit(task, *job), work))

    def on_ray():
        return run_on_ray(task, work, None, num_cpus)

    runs = {"one thread": serial, f"{num_cpus} threads": threads, f"Ray, {num_cpus} CPUs": on_ray}
    times = {k: [] for k in runs}
    reference = serial()
    for _ in range(repeats):
        for name, f in runs.items():
            t = time.perf_counter()
            rows = f()
            times[name].append(time.perf_counter() - t)
            assert all(same(a, b) for a, b in zip(rows, reference)), name
    base = sorted(times["one thread"])[len(times["one thread"]) // 2]
    lines = [f"{len(work)} fits (`ray_sweep.py`'s grid), Python {platform.python_version()}, "
             f"{os.cpu_count()} cores; each way {repeats} times, alternating; results equal bit "
             "for bit. Speed-up = one thread's median / the row's median, in the same run.", "",
             "| run | median seconds | speed-up | runs |", "|---|---:|---:|---|"]
    for name, ts in times.items():
        med = sorted(ts)[len(ts) // 2]
        lines.append(f"| {name} | {med:.2f} | {base / med:.2f}× | {', '.join(f'{t:.2f}' for t in ts)} |")
    return "\n".join(lines)


def same(a, b):
    """θ, J and ȳ of two rows bit for bit (seconds differ)."""
    return a["theta"] == b["theta"] and a["j"] == b["j"] and a["per_initial"] == b["per_initial"]


def table(rows):
    """Mean over seeds of min ȳ and mean ȳ per expert × count × case × μ."""
    groups = {}
    for r in rows:
        groups.setdefault((r["expert"], r["count"], r["case"], r["mu"]), []).append(r)
    lines = ["| expert | n | case | μ | fits | min ȳ (mean over seeds) | mean ȳ | not stationary |",
             "|---|---:|---:|---:|---:|---:|---:|---:|"]
    for (expert, n, case, mu), g in sorted(groups.items()):
        lo = sum(r["min"] for r in g) / len(g)
        mean = sum(r["mean"] for r in g) / len(g)
        bad = sum(r["stop_reason"] != "gradient-norm" for r in g)
        lines.append(f"| {expert} | {n} | {case} | {mu:g} | {len(g)} | {lo:.4f} | {mean:.4f} | {bad} |")
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="2 seeds, counts 1 and 4, μ = 0.01")
    ap.add_argument("--address", default=os.environ.get("RAY_ADDRESS"),
                    help="an existing Ray cluster (default: $RAY_ADDRESS, else a local one)")
    ap.add_argument("--num-cpus", type=int, default=None, help="CPUs of a local Ray")
    ap.add_argument("--output", default="ray_sweep.json", help="the rows as JSON")
    ap.add_argument("--csv", default="ray_sweep.csv", help="the rows as CSV")
    ap.add_argument("--check", action="store_true",
                    help="also fit in this process and check the results are equal bit for bit")
    ap.add_argument("--compare", metavar="FILE.md",
                    help="time the sweep on one thread, on threads and on a local Ray; write the table")
    ap.add_argument("--repeats", type=int, default=3, help="runs of each way with --compare")
    ap.add_argument("--ship-sizes", action="store_true",
                    help="only print what the paper's task and FrozenLake 8×8 cost to ship")
    args = ap.parse_args()
    task = ltl_irl.Task.load(TASK)
    if args.ship_sizes:
        return ship_sizes(task)
    grid = QUICK if args.quick else FULL
    work = jobs(grid)
    if args.compare:
        text = compare(task, work, args.num_cpus or os.cpu_count(), args.repeats)
        cmd = "python crates/python/examples/ray_sweep.py" + (" --quick" if args.quick else "")
        doc = f"# A sweep on one thread, on threads and on Ray\n\n{text}\n\nCommand: `{cmd} --compare {args.compare}`.\n"
        pathlib.Path(args.compare).write_text(doc)
        return print(text)
    print(f"{len(work)} fits; the task ships as {len(pickle.dumps(task))} bytes", file=sys.stderr)
    t = time.perf_counter()
    rows = run_on_ray(task, work, args.address, args.num_cpus)
    seconds = time.perf_counter() - t
    if args.check:
        serial = [fit(task, *job) for job in work]
        bad = [a["id"] for a, b in zip(rows, serial) if not same(a, b)]
        if bad:
            sys.exit(f"Ray and in-process results differ: {bad}")
        print(f"the {len(rows)} Ray results equal the in-process ones bit for bit", file=sys.stderr)
    doc = {"generated_by": "python crates/python/examples/ray_sweep.py" + (" --quick" if args.quick else ""),
           "grid": grid, "seconds": seconds, "runs": rows}
    pathlib.Path(args.output).write_text(json.dumps(doc, indent=2) + "\n")
    with open(args.csv, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=FIELDS, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({k: (json.dumps(v) if isinstance(v, list) else v) for k, v in r.items()})
    print(table(rows))
    print(f"\n{len(rows)} fits in {seconds:.1f} s; wrote {args.output} and {args.csv}")


if __name__ == "__main__":
    main()
