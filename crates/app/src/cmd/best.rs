//! The best and worst achievable satisfaction on a task's product, P_max and P_min
//! (`solvers::reach`), for `evaluate --policy optimal|pessimal`, for `learn`'s report of
//! the learned ȳ against P_max, and for `export-drn --policy optimal|pessimal`.

use super::bad_input;
pub use irl::{AgainstBest, against_best};
use solvers::reach::{Extremum, ReachError, ReachOptions, Reachability, reach_probability};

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

/// P_max or P_min of reaching the accepting states of `product`. A budget too small is a
/// failed run (exit 1); a bad precision is bad input.
pub fn reachability(
    product: &mdp::Product,
    extremum: Extremum,
    args: &ReachArgs,
    budget: &super::budget::BudgetArgs,
) -> anyhow::Result<Reachability> {
    let opts = ReachOptions {
        precision: args.reach_precision,
        max_iters: args.reach_max_iters,
        time_limit: budget.solve_time_limit,
    };
    reach_probability(product.mdp(), product.accepting(), extremum, &opts).map_err(|e| match e {
        ReachError::Input(_) => {
            bad_input(format!("--reach-precision {}", mdp::Short(args.reach_precision)), e)
        }
        other => anyhow::Error::new(other).context(format!("computing {}", extremum.symbol())),
    })
}
