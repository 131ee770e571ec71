"""Fits as Ray tasks (the objects pickled to the workers) equal the same fits in process,
bit for bit; a worker's error reaches the driver as the library's exception class.
Skipped when Ray is not installed (`pip install ray`; CI installs it)."""

import pathlib
import sys

import pytest

import ltl_irl

ray = pytest.importorskip("ray", reason="ray is not installed: pip install ray")

EXAMPLES = pathlib.Path(__file__).resolve().parents[1] / "examples"
sys.path.insert(0, str(EXAMPLES))
import ray_sweep  # noqa: E402  (the example's fit, the one the sweep runs)


@pytest.fixture(scope="module")
def local_ray():
    # The workers import the example's module too.
    env = {"env_vars": {"PYTHONPATH": str(EXAMPLES)}}
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, runtime_env=env)
    yield
    ray.shutdown()


def test_twelve_fits_on_ray_equal_the_fits_in_process(paper_task, local_ray):
    jobs = [(e, s, n, c, mu) for e in ("shortest-path", "boltzmann") for s in (1, 2)
            for n, c, mu in ((1, 2, 0.0), (4, 2, 0.0), (4, 3, 0.1))]
    assert len(jobs) == 12
    task_ref = ray.put(paper_task)
    remote = ray.remote(ray_sweep.fit)
    on_ray = ray.get([remote.remote(task_ref, *job) for job in jobs])
    serial = [ray_sweep.fit(paper_task, *job) for job in jobs]
    for a, b in zip(on_ray, serial):
        assert a["theta"] == b["theta"] and a["j"] == b["j"], a["id"]
        assert a["per_initial"] == b["per_initial"], a["id"]


def test_a_worker_error_is_the_library_exception_on_the_driver(paper_task, local_ray):
    @ray.remote
    def bad(task):
        return task.learn(case=2, optimizer="adam")

    with pytest.raises(ltl_irl.TaskError, match="`adam` is not an optimizer"):
        ray.get(bad.remote(paper_task))
