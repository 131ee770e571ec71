"""The long calls release the GIL. Checked without a timed assertion on speed: while a
fit runs in another thread, this thread keeps running Python code (it could not at all if
the fit held the GIL); the speed-up of two threads is a benchmark figure
(examples/mu_sweep_threads.py, docs/results/python-threads.md)."""

import concurrent.futures
import threading
import time

import numpy as np

import ltl_irl
from conftest import PAPER


def sweep(task, mus):
    return [task.learn(case=3, mu=mu, seed=1) for mu in mus]


def test_python_code_runs_while_a_fit_runs_in_another_thread():
    task = ltl_irl.Task.load(PAPER)
    # One long call: the paper's procedure, fixed gradient steps (about a second).
    kwargs = dict(case=3, optimizer="gd", step=0.01, max_iters=1000)
    done = threading.Event()
    span = []

    def work():
        t0 = time.perf_counter()
        task.learn(**kwargs)
        span.extend([t0, time.perf_counter()])
        done.set()

    ticks = []
    t = threading.Thread(target=work)
    t.start()
    while not done.is_set():
        ticks.append(time.perf_counter())
        time.sleep(0.001)
    t.join()
    t0, t1 = span
    inside = [x for x in ticks if t0 <= x <= t1]
    gaps = np.diff([t0] + inside + [t1])
    # Holding the GIL would stall this loop for the whole call (one gap as long as the
    # call); with the GIL released it ticks throughout. The bound is loose: half the call.
    assert len(inside) > 10, (len(inside), t1 - t0)
    assert gaps.max() < 0.5 * (t1 - t0), (gaps.max(), t1 - t0)


def test_two_threads_give_the_results_of_one():
    task = ltl_irl.Task.load(PAPER)
    mus = [0.0, 0.01, 0.1, 1.0]
    seq = sweep(task, mus)
    with concurrent.futures.ThreadPoolExecutor(max_workers=2) as pool:
        par = list(pool.map(lambda mu: task.learn(case=3, mu=mu, seed=1), mus))
    for a, b in zip(seq, par):
        np.testing.assert_array_equal(a.theta, b.theta)
        assert a.j == b.j and a.satisfaction == b.satisfaction
