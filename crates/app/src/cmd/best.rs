//! The flags of P_max and P_min, the best and worst achievable satisfaction on a task's
//! product (`irl::reachability`): for `evaluate --policy optimal|pessimal`, for `learn`'s
//! report of the learned ȳ against P_max (`irl::FitResult::p_max`), and for `export-drn
//! --policy optimal|pessimal`.

use super::bad_input;
use solvers::reach::{ReachError, ReachOptions};

/// The stopping rule of the interval iteration.
#[derive(clap::Args, Debug, Clone)]
pub struct ReachArgs {
    /// ε of P_max / P_min: the reported value is within ε of the true one; in (0, 1).
    #[arg(
        long,
        value_name = "EPS",
        default_value_t = ReachOptions::default().precision,
        value_parser = super::budget::parse_fraction,
        allow_hyphen_values = true
    )]
    pub reach_precision: f64,
    /// Sweeps of interval iteration for P_max / P_min before policy iteration takes over
    /// where the bounds have not met (it does after 1 000 in any case). At least 1.
    #[arg(
        long,
        value_name = "N",
        default_value_t = ReachOptions::default().max_iters,
        value_parser = super::budget::parse_limit,
        allow_hyphen_values = true
    )]
    pub reach_max_iters: usize,
}

impl Default for ReachArgs {
    fn default() -> Self {
        let o = ReachOptions::default();
        ReachArgs { reach_precision: o.precision, reach_max_iters: o.max_iters }
    }
}

impl ReachArgs {
    /// The stopping rule with the solves' time limit (`--solve-time-limit`).
    pub fn options(&self, budget: &super::budget::BudgetArgs) -> ReachOptions {
        ReachOptions {
            precision: self.reach_precision,
            max_iters: self.reach_max_iters,
            time_limit: budget.solve_time_limit,
        }
    }
}

/// A failure of P_max or P_min: a bad precision names `--reach-precision`.
pub(crate) fn reach_error(e: irl::IrlError, args: &ReachArgs) -> anyhow::Error {
    match e {
        irl::IrlError::Reach { error: error @ ReachError::Input(_), .. } => {
            bad_input(format!("--reach-precision {}", mdp::Short(args.reach_precision)), error)
        }
        other if other.kind().is_failed_run() => anyhow::Error::new(other),
        other => anyhow::Error::new(super::BadInput).context(other),
    }
}
