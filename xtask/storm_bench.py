"""Storm's side of `cargo xtask bench-solvers`: ȳ of a DRN chain by Storm.

Usage: python storm_bench.py CHAIN.drn REPS OUT.json

Loads the chain (`stormpy.build_model_from_drn`, timed) and checks `P=? [F "accept"]`
REPS times (`stormpy.model_checking`, Storm's default environment and sparse engine; the
fastest time kept), then writes to OUT.json the times, the process's peak resident memory
(`ru_maxrss`) and its resident size after `import stormpy` (what the interpreter and the
library take before any model), and the probability of every state, for the caller to
compare with its own ȳ. Needs stormpy (`pip install stormpy==2.0.0`).
"""

import json
import resource
import sys
import time


def rss_bytes():
    """Resident size now, from /proc/self/status (VmRSS)."""
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) * 1024
    return 0


def main():
    drn, reps, out = sys.argv[1], int(sys.argv[2]), sys.argv[3]
    import stormpy

    base_rss = rss_bytes()
    t = time.perf_counter()
    model = stormpy.build_model_from_drn(drn)
    build_s = time.perf_counter() - t
    prop = stormpy.parse_properties('P=? [F "accept"]')[0]
    check_s = float("inf")
    result = None
    for _ in range(max(reps, 1)):
        t = time.perf_counter()
        result = stormpy.model_checking(model, prop)
        check_s = min(check_s, time.perf_counter() - t)
    y = [result.get_value(s) for s in range(model.nr_states)]
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    with open(out, "w") as f:
        json.dump(
            {
                "version": stormpy.__version__,
                "states": model.nr_states,
                "transitions": model.nr_transitions,
                "build_s": build_s,
                "check_s": check_s,
                "peak_bytes": peak,
                "base_bytes": base_rss,
                "y": y,
            },
            f,
        )


if __name__ == "__main__":
    main()
