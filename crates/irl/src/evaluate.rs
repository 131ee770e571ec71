//! ȳ of paper Eq. (5) under a given policy on a product, the probability of satisfying
//! its formula from every state, and its summary over the initial states S̄_I: what
//! `ltl-irl evaluate` prints, and what judges a learned policy ([`crate::Learner`]).

use crate::IrlError;
use serde::{Deserialize, Serialize};
use solvers::reach::{Extremum, ReachOptions, Reachability, reach_probability};
use solvers::{EvalOptions, SystemStats, YBarSolver};
use std::time::Instant;

/// Seconds spent in each phase of [`evaluate_policy`].
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Timings {
    /// Building the evaluator (strongly connected components, patterns).
    pub setup_s: f64,
    /// Setting the weights of the ȳ system, factorising and solving it.
    pub solve_s: f64,
}

/// ȳ over the initial states: its minimum (and where), and its mean.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OverInitial {
    /// min over S̄_I (NaN when there are no initial states).
    pub min: f64,
    /// The first initial state where the minimum is reached.
    pub argmin: Option<usize>,
    /// The mean over S̄_I (NaN when there are none).
    pub mean: f64,
}

impl OverInitial {
    /// The summary of `y_bar` over `initial` (states in their order).
    pub fn of(y_bar: &[f64], initial: &[usize]) -> Self {
        if initial.is_empty() {
            return OverInitial { min: f64::NAN, argmin: None, mean: f64::NAN };
        }
        let (mut min, mut argmin) = (f64::INFINITY, None);
        for &s in initial {
            if y_bar[s] < min {
                (min, argmin) = (y_bar[s], Some(s));
            }
        }
        let mean = initial.iter().map(|&s| y_bar[s]).sum::<f64>() / initial.len() as f64;
        OverInitial { min, argmin, mean }
    }
}

/// ȳ under one policy, with what the solver did.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct PolicyEvaluation {
    /// ȳ(s̄) for every product state.
    pub y_bar: Vec<f64>,
    /// The product's initial states S̄_I.
    pub initial: Vec<usize>,
    /// ȳ over S̄_I.
    pub over_initial: OverInitial,
    /// Relative residual of the transient system.
    pub residual: f64,
    /// Statistics of the ȳ system.
    pub system: SystemStats,
    /// Seconds per phase.
    pub timings: Timings,
    /// Under finite-trace semantics, the probability of never ending (never entering a
    /// terminal state, so never accepted), per product state and over S̄_I; `None` for a
    /// co-safe product.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub never_ends: Option<(Vec<f64>, OverInitial)>,
}

/// ȳ of Eq. (5) for the policy `pi` (one probability per product row) on `product`:
/// (I − P_π) ȳ = P_π 1_{S̄_F} on the states that can reach S̄_F, solved with `opts`.
/// A policy of the wrong length, or one that is not a distribution at some state, is
/// [`mdp::MdpError::Policy`] ([`mdp::Mdp::check_policy`]).
pub fn evaluate_policy(
    product: &mdp::Product,
    pi: &[f64],
    opts: &EvalOptions,
) -> Result<PolicyEvaluation, IrlError> {
    let pm = product.mdp();
    pm.check_policy(pi)?;
    let t = Instant::now();
    // Only the ȳ system: the Q system of an `Evaluator` is as large and not needed.
    let mut ev =
        YBarSolver::new(pm, solvers::Target::new(product.accepting(), product.reach()), opts)?;
    let setup_s = t.elapsed().as_secs_f64();
    let t = Instant::now();
    // Checked: an answer to print ([`YBarSolver::y_bar_checked`]).
    let y = ev.y_bar_checked(pi)?;
    let solve_s = t.elapsed().as_secs_f64();
    // A posteriori, by graph analysis: where every policy reaches S̄_F surely (P_min = 1),
    // so must this one, and where none can (P_max = 0, off Reach(S̄_F)) the solve gave 0.
    let mut y = y;
    let sure = solvers::reach::surely_reached(pm, product.accepting());
    for s in 0..pm.n_states() {
        let wrong = (sure[s] && y.y[s] < 1.0 - solvers::PROBABILITY_TOL)
            || (!product.reach()[s] && y.y[s] != 0.0);
        if wrong {
            let (lower, upper) = if sure[s] { (1.0, 1.0) } else { (0.0, 0.0) };
            return Err(IrlError::Solver(solvers::SolverError::AgainstBounds {
                what: "ȳ",
                state: s,
                value: y.y[s],
                lower,
                upper,
                graph: true,
                advice: "try the other `--method`",
            }));
        }
        if sure[s] {
            y.y[s] = 1.0;
        }
    }
    let system = ev.stats().clone();
    let initial: Vec<usize> = pm.initial().collect();
    let never_ends = match product.dfa().semantics() {
        ltl::Semantics::CoSafe => None,
        ltl::Semantics::Finite => {
            let never = never_ends(product, pi, opts)?;
            let over = OverInitial::of(&never, &initial);
            Some((never, over))
        }
    };
    Ok(PolicyEvaluation {
        over_initial: OverInitial::of(&y.y, &initial),
        y_bar: y.y,
        initial,
        residual: y.residual,
        system,
        timings: Timings { setup_s, solve_s },
        never_ends,
    })
}

/// 1 − P(entering an end) under `pi`, per state of the product: the probability that an
/// episode never ends (solved as ȳ with the terminal and absorbing states as the target,
/// checked).
fn never_ends(
    product: &mdp::Product,
    pi: &[f64],
    opts: &EvalOptions,
) -> Result<Vec<f64>, IrlError> {
    let pm = product.mdp();
    let terminal: Vec<bool> = (0..pm.n_states()).map(|s| product.has_ended(s)).collect();
    let reach = mdp::product::reach_accepting(pm, &terminal);
    let ends =
        YBarSolver::new(pm, solvers::Target::new(&terminal, &reach), opts)?.y_bar_checked(pi)?;
    Ok(ends.y.iter().map(|e| (1.0 - e).clamp(0.0, 1.0)).collect())
}

/// A learned policy's ȳ against P_max, the best achievable satisfaction, over the initial
/// states (what `ltl-irl learn` reports under the key `p_max`, and `ltl_irl`'s
/// `satisfaction["p_max"]`).
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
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

/// P_max or P_min of reaching the accepting states of `product` (`solvers::reach`, interval
/// iteration with the stopping rule and budget `opts`), with the attaining deterministic
/// policy; a failure is [`IrlError::Reach`].
pub fn reachability(
    product: &mdp::Product,
    extremum: Extremum,
    opts: &ReachOptions,
) -> Result<Reachability, IrlError> {
    reach_probability(product.mdp(), product.accepting(), extremum, opts)
        .map_err(|error| IrlError::Reach { what: extremum.symbol(), error })
}

/// Compares ȳ at the initial states (`per_initial`, in the product's initial order) with
/// P_max there (`best`, from `solvers::reach::reach_probability` on `product`). Checked
/// a posteriori: a ȳ above P_max's upper bound (beyond [`solvers::PROBABILITY_TOL`]) means
/// one of the two is wrong, [`solvers::SolverError::AgainstBounds`].
pub fn against_best(
    product: &mdp::Product,
    per_initial: &[(String, f64)],
    best: &solvers::reach::Reachability,
) -> Result<AgainstBest, IrlError> {
    let init: Vec<usize> = product.mdp().initial().collect();
    for ((_, y), &i) in per_initial.iter().zip(&init) {
        if *y > best.upper[i] + solvers::PROBABILITY_TOL {
            return Err(IrlError::Solver(solvers::SolverError::AgainstBounds {
                what: "ȳ",
                state: i,
                value: *y,
                lower: 0.0,
                upper: best.upper[i],
                graph: false,
                advice: "try the other `--method`, or lower |θ|",
            }));
        }
    }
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
    Ok(AgainstBest { p_max, p_max_min, p_max_mean, worst_ratio, worst_ratio_at })
}

#[cfg(test)]
mod tests {
    use super::OverInitial;

    #[test]
    fn over_initial_takes_the_first_minimum_and_the_mean_of_the_initial_states_only() {
        let y = [0.9, 0.2, 0.5, 0.2, 0.0];
        let s = OverInitial::of(&y, &[0, 1, 2, 3]);
        assert_eq!((s.min, s.argmin), (0.2, Some(1)));
        assert_eq!(s.mean, (0.9 + 0.2 + 0.5 + 0.2) / 4.0);
        let none = OverInitial::of(&y, &[]);
        assert!(none.min.is_nan() && none.mean.is_nan() && none.argmin.is_none());
    }
}
