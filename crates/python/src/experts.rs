//! The robustness study's experts, for Python (`ltl_irl.experts`): demonstrations drawn
//! with a seed, so that a worker process builds its own demonstration set
//! (`task.with_demonstrations(ltl_irl.experts.shortest_path(task, n=4, seed=3))`).
//! Both are `cargo xtask robustness`'s, bit for bit: `mdp::expert::Expert::randomised`
//! (shortest paths through the waypoints) and `irl::Boltzmann::demonstrations` (the
//! maximum-entropy policy of a reward on the DFA's transitions).

use crate::errors::{irl_error, mdp_error};
use crate::task::PyTask;
use pyo3::prelude::*;

/// A demonstration as `Task(...)` and `Task.demonstrations` spell it.
type Demo = (String, Vec<u32>, Vec<u32>);

fn demos(ts: Vec<mdp::Trajectory>) -> Vec<Demo> {
    ts.into_iter()
        .map(|t| {
            (
                t.name,
                t.states.iter().map(|s| s.0).collect(),
                t.actions.iter().map(|a| a.0).collect(),
            )
        })
        .collect()
}

/// `n` demonstrations of the randomised shortest-path expert on a grid task, drawn with
/// `seed` (the first `m` of the `n` are the draws with `n = m`).
#[pyfunction]
#[pyo3(signature = (task, n, seed, start, goal, avoid, waypoints, forbidden))]
pub(crate) fn _shortest_path(
    py: Python<'_>,
    task: &PyTask,
    n: usize,
    seed: u64,
    start: String,
    goal: String,
    avoid: Vec<String>,
    waypoints: Vec<String>,
    forbidden: Vec<(usize, usize)>,
) -> PyResult<Vec<Demo>> {
    let expert = mdp::expert::Expert {
        start,
        goal,
        avoid,
        forbidden,
        variants: vec![(waypoints, mdp::expert::VERTICAL_FIRST)],
    };
    py.detach(|| expert.randomised(&task.task, n, seed))
        .map(demos)
        .map_err(|e| mdp_error("the shortest-path expert", e))
}

/// `n` demonstrations of the Boltzmann (maximum-entropy) expert, drawn with `seed`.
#[pyfunction]
#[pyo3(signature = (task, n, seed, r_progress, r_trap, gamma, max_steps, max_draws))]
pub(crate) fn _boltzmann(
    py: Python<'_>,
    task: &PyTask,
    n: usize,
    seed: u64,
    r_progress: f64,
    r_trap: f64,
    gamma: f64,
    max_steps: usize,
    max_draws: usize,
) -> PyResult<Vec<Demo>> {
    let expert = irl::Boltzmann { r_progress, r_trap, gamma, max_steps, max_draws };
    py.detach(|| expert.demonstrations(&task.task, n, seed))
        .map(demos)
        .map_err(|e| irl_error("the Boltzmann expert", e))
}
