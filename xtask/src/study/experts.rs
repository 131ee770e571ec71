//! The experts' own satisfaction over S_I, which both studies report beside the learners'
//! (issue 31): the paper's shortest-path planner and the Boltzmann expert's soft policy.
//!
//! * **The planner** ([`mdp::expert::Expert::randomised`]) is not a stationary policy:
//!   each demonstration draws an order of the greens and a tie-break preference. On a grid
//!   whose moves are deterministic its satisfaction from a start cell is the fraction of
//!   its 2 × 24 (order, preference) plans whose path the product accepts
//!   ([`mdp::expert::Expert::paths_from`]); cells it has no plan from (inside the
//!   forbidden upper-right corner) are left out and named.
//! * **The Boltzmann expert** ([`irl::Boltzmann`]): ȳ (Eq. 5) of its soft policy.

use anyhow::{Context, bail};
use irl::{Case, FitOptions, Learner};

/// ȳ per initial cell (by name), and the cells left out.
pub(crate) type PerCell = (Vec<(String, f64)>, Vec<String>);

/// A Case 2 learner of `task` that only judges: the task's product, with the one feature
/// that needs no demonstrations (an expert is judged on a task without any).
pub(crate) fn judge(task: &irl::LoadedTask) -> anyhow::Result<Learner<'_>> {
    let step = ["f5_step".to_string()];
    Learner::new_as(task, Case::Two, Some(&step[..]), None, None, irl::Terminal::Stop)
        .context("preparing the product")
}

/// The paper's planner's ȳ from every initial cell it plans from, and the cells it has no
/// plan from (module docs).
pub(crate) fn planner(task: &irl::LoadedTask) -> anyhow::Result<PerCell> {
    let deterministic = (0..task.mdp.n_rows()).all(|r| task.mdp.deterministic_target(r).is_some());
    if !deterministic {
        bail!("the shortest-path planner's satisfaction needs deterministic moves (slip 0)");
    }
    let product = task.product(&task.dfa_budget)?;
    let expert = mdp::expert::Expert::paper();
    let (mut per, mut left) = (Vec::new(), Vec::new());
    for s0 in task.initial.iter().map(|s| s.idx()) {
        let name = task.mdp.state_name(s0).to_string();
        let paths: Vec<mdp::Trajectory> =
            expert.paths_from(task, s0)?.into_iter().flatten().collect();
        if paths.is_empty() {
            left.push(name);
            continue;
        }
        let lifted = product.lift(&paths)?;
        let accepted =
            lifted.iter().filter(|h| h.states.last().is_some_and(|&i| product.is_accepting(i)));
        per.push((name, accepted.count() as f64 / paths.len() as f64));
    }
    Ok((per, left))
}

/// ȳ of the Boltzmann expert's soft policy from every initial cell of `task`.
pub(crate) fn boltzmann(task: &irl::LoadedTask) -> anyhow::Result<Vec<(String, f64)>> {
    let learner = judge(task)?;
    let product = learner.learning_product().context("Case 2 has a product")?;
    let soft = irl::Boltzmann::default().policy(product)?;
    let opts = FitOptions::new(task.settings.clone());
    Ok(learner.satisfaction(&soft.pi, &opts)?.1.per_initial)
}

/// min, mean and argmin of `per` (NaN and "" when empty).
pub(crate) fn over(per: &[(String, f64)]) -> (f64, f64, String) {
    let mut best: Option<&(String, f64)> = None;
    for p in per {
        if best.is_none_or(|b| p.1 < b.1) {
            best = Some(p);
        }
    }
    let mean = per.iter().map(|p| p.1).sum::<f64>() / per.len() as f64;
    best.map_or((f64::NAN, f64::NAN, String::new()), |b| (b.1, mean, b.0.clone()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_planner_satisfies_phi_from_every_cell_it_plans_from() {
        let paper = super::super::load(&crate::workspace_root().join("fixtures/paper")).unwrap();
        let (per, left) = planner(&paper.task).unwrap();
        assert!(per.iter().all(|(_, y)| *y == 1.0), "{per:?}");
        // It has no path out of the forbidden corner only.
        assert!(left.iter().all(|c| super::super::upper_right(c)), "{left:?}");
        assert_eq!(per.len() + left.len(), paper.task.initial.len());
        let (min, mean, _) = over(&boltzmann(&paper.task).unwrap());
        assert!(min > 0.9 && min <= mean && mean < 1.0, "{min} {mean}");
    }
}
