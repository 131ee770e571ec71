//! The best and worst achievable satisfaction on a task's product, P_max and P_min
//! (`solvers::reach`), for `evaluate --policy optimal|pessimal`, for `learn`'s report of
//! the learned ȳ against P_max, and for `export-drn --policy optimal|pessimal`.

use super::bad_input;
use serde::Serialize;
use solvers::reach::{Extremum, ReachError, ReachOptions, Reachability, reach_probability};

/// The stopping rule of the interval iteration.
#[derive(clap::Args, Debug, Clone)]
pub struct ReachArgs {
    /// ε of P_max / P_min: the reported value is within ε of the true one.
    #[arg(long, value_name = "EPS", default_value_t = ReachOptions::default().precision)]
    pub reach_precision: f64,
    /// Sweeps allowed to the interval iteration of P_max / P_min.
    #[arg(long, value_name = "N", default_value_t = ReachOptions::default().max_iters)]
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
        ReachError::Input(_) => bad_input(format!("--reach-precision {}", args.reach_precision), e),
        other => anyhow::Error::new(other).context(format!("computing {}", extremum.symbol())),
    })
}

/// A learned policy's ȳ against P_max over the initial states.
#[derive(Clone, Debug, Serialize)]
pub struct AgainstBest {
    /// P_max at each initial state, in the order of the satisfaction table.
    pub p_max: Vec<(String, f64)>,
    /// min of P_max over S_I.
    pub p_max_min: f64,
    /// Mean of P_max over S_I.
    pub p_max_mean: f64,
    /// min over S_I of ȳ / P_max (initial states with P_max = 0 left out; 1 when all are).
    pub worst_ratio: f64,
    /// The initial state of the worst ratio.
    pub worst_ratio_at: String,
}

/// Compare ȳ at the initial states (`per_initial`, in the product's initial order) with
/// P_max there.
pub fn against_best(
    product: &mdp::Product,
    per_initial: &[(String, f64)],
    best: &Reachability,
) -> AgainstBest {
    let init: Vec<usize> = product.mdp().initial().collect();
    let p_max: Vec<(String, f64)> =
        per_initial.iter().zip(&init).map(|((n, _), &i)| (n.clone(), best.value[i])).collect();
    let n = p_max.len().max(1) as f64;
    let p_max_min = p_max.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
    let p_max_mean = p_max.iter().map(|p| p.1).sum::<f64>() / n;
    let (mut worst_ratio, mut worst_ratio_at) = (1.0, String::new());
    for ((name, y), (_, p)) in per_initial.iter().zip(&p_max) {
        if *p > 0.0 && y / p < worst_ratio {
            worst_ratio = y / p;
            worst_ratio_at = name.clone();
        }
    }
    AgainstBest { p_max, p_max_min, p_max_mean, worst_ratio, worst_ratio_at }
}
