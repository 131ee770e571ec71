//! The best and the worst achievable satisfaction: P_max(◇ F) and P_min(◇ F), the
//! maximal and minimal probability over all policies of reaching the target states F
//! (on the product M × A_φ: the accepting states, so that P_max(s̄) = max_π ȳ_π(s̄) of
//! paper Eq. 5), with a policy that attains it.
//!
//! Value iteration alone has no sound stopping rule (it can stall far from the fixed
//! point), so this is **interval iteration**: a lower bound from 0 and an upper bound from
//! 1, both Gauss–Seidel sweeps of the Bellman operator
//!
//! ```text
//!   x(s) = opt_a Σ_s' T(s, a, s') x(s'),   x = 1 on F,   x = 0 where P_opt = 0,
//! ```
//!
//! with each row's stay in its own node solved for (self-loop elimination,
//! `Quotient::row_values`: a self-loop of 1 − 2·10⁻⁹ costs one sweep, not billions, and
//! one that rounds to 1 beside exits of 10⁻²⁰ keeps its exits), stopped when the bounds
//! are within 2ε of each other at every state; the reported
//! value is their midpoint, within ε of P_opt. Where the upper bound creeps down (a
//! region a policy can dwell in for a long time without being an end component, as on a
//! slippery grid), an optimistic step (Hartmanns & Kaminski, CAV 2020) guesses
//! u = min(upper, lower + ε) once the lower bound has settled and keeps it as the upper
//! bound when one Bellman step does not raise it anywhere (B(u) ≤ u, up to 4 units of
//! rounding), which makes u an upper bound of the least fixed point. The upper iteration converges to the
//! least fixed point only when the states left undecided hold no end component, so:
//!
//! * **P_min**: the states with P_min = 0 are found by graph analysis (those from which
//!   some policy avoids F forever: the complement of the least fixed point R = F ∪ {s :
//!   every action of s has a successor in R}); the rest holds no end component (one would
//!   let a policy avoid F), and on them the fixed point is unique.
//! * **P_max**: the states with P_max = 0 cannot reach F at all (backward search); the
//!   maximal end components (MECs) of the rest are collapsed, each into one node whose
//!   actions are its states' actions that leave it (the MEC quotient). The quotient holds
//!   no end component.
//!
//! Both also find the states of value 1 by graph analysis (P_max = 1: the greatest set
//! from which some policy reaches F inside it; P_min = 1: the states from which no path
//! avoiding F reaches a state of P_min = 0), fixed at 1 like F.
//!
//! **Policy iteration** follows (`Quotient::policy_iteration`): from the policy greedy
//! for the midpoint values, each policy's value solved as a linear system
//! ([`crate::YBarSolver`], the elimination of Grassmann, Taksar and Heyman on band
//! blocks), improved until it settles. It gives the attaining policy (the greedy policy
//! of values within ε can be far from attaining them: two states whose tied actions send
//! each other round a cycle that leaks to a sink), checks the bounds a posteriori (a
//! policy's value is a lower bound of P_max and an upper bound of P_min; an upper bound
//! the optimistic step passed below it is replaced), and gives the values where the
//! bounds have not met after [`ReachOptions::max_iters`] sweeps (at most 1 000: a chain
//! slower than the sweeps, such as a cycle left with probability 10⁻²⁰;
//! [`ReachMethod::PolicyIteration`]). There, and where an undecided state has a
//! probability below 1e-9, the optimum is certified (`Quotient::certify`): where rounding
//! could hide an improvement worth more than ε (rows tied within rounding, times the
//! longest expected number of moves of a policy switched among them, above ε), the
//! answer is refused ([`ReachError::IllConditioned`]): double precision cannot tell it.
//!
//! The policy: at a node, the action that is best for the values; inside a collapsed MEC,
//! the state owning the best leaving action takes it and the others move towards that
//! state with actions that stay in the MEC (an attractor strategy, which reaches it with
//! probability 1); where P_min = 0, an action that avoids F for ever; where P_max = 1, an
//! action of the graph analysis that moves towards F inside the set. Terminal states have
//! no actions and value 0, unless they are targets (value 1).
//!
//! ## Reference
//!
//! C. Baier, J. Klein, L. Leuschner, D. Parker, S. Wunderlich, "Ensuring the reliability
//! of your model checker: interval iteration for Markov decision processes", CAV 2017;
//! S. Haddad, B. Monmege, "Interval iteration algorithm for MDPs and IMDPs", TCS 2018;
//! M. L. Puterman, *Markov Decision Processes*, 1994, §7.2 (policy iteration);
//! W. K. Grassmann, M. I. Taksar, D. P. Heyman, Operations Research 33, 1985;
//! A. Hartmanns, B. L. Kaminski, "Optimistic value iteration", CAV 2020;
//! C. Baier, J.-P. Katoen, *Principles of Model Checking*, Sec. 10.6 (MECs, Alg. 47).

mod graph;
mod interval;
mod policy;
mod quotient;

pub use graph::surely_reached;

use graph::{Preds, can_avoid, cannot_reach, predecessors, surely_reach_every, surely_reach_some};
use mdp::Mdp;

/// Which extremum.
#[derive(Copy, Clone, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Extremum {
    /// P_max: the best policy.
    Max,
    /// P_min: the worst policy.
    Min,
}

impl Extremum {
    /// `P_max` or `P_min`.
    pub fn symbol(self) -> &'static str {
        match self {
            Extremum::Max => "P_max",
            Extremum::Min => "P_min",
        }
    }
}

/// Stopping rule and budget of the interval iteration.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct ReachOptions {
    /// ε: stop when upper − lower ≤ 2ε at every state; the midpoint is within ε.
    pub precision: f64,
    /// Sweeps of interval iteration allowed before policy iteration takes over (it does
    /// after at most 1 000 in any case, where the bounds have not met by then).
    pub max_iters: usize,
    /// Seconds allowed before giving up (`--solve-time-limit`; `f64::INFINITY` for
    /// none). Default [`crate::DEFAULT_TIME_LIMIT`].
    pub time_limit: f64,
}

impl Default for ReachOptions {
    fn default() -> Self {
        ReachOptions { precision: 1e-9, max_iters: 100_000, time_limit: crate::DEFAULT_TIME_LIMIT }
    }
}

/// Why P_max / P_min could not be computed.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum ReachError {
    /// The bounds did not meet within the budget.
    #[error(
        "interval iteration for {what} did not converge: the bounds are {gap:.3e} apart after \
         {iterations} sweeps (the stopping rule wants {want:.1e}), and policy iteration \
         failed ({policy_iteration}); loosen the precision (`--reach-precision`)"
    )]
    NotConverged {
        /// `P_max` or `P_min`.
        what: &'static str,
        /// Sweeps made.
        iterations: usize,
        /// Largest upper − lower left.
        gap: f64,
        /// 2ε.
        want: f64,
        /// Why policy iteration, tried after the sweeps, failed too.
        policy_iteration: String,
    },
    /// The attaining policy's value, solved, falls outside the bounds of interval iteration
    /// (one of the two is wrong: the model is too ill-conditioned for double precision).
    #[error(
        "{what}: the attaining policy's value {attained:.6e} is outside the bounds \
         [{lower:.6e}, {upper:.6e}] of interval iteration (the model is too ill-conditioned \
         for double precision); loosen the precision (`--reach-precision`) or make the \
         smallest probabilities larger"
    )]
    Inconsistent {
        /// `P_max` or `P_min`.
        what: &'static str,
        /// The lower bound.
        lower: f64,
        /// The upper bound.
        upper: f64,
        /// The value the policy attains.
        attained: f64,
    },
    /// Double precision cannot tell the optimum to the precision asked for: the attaining
    /// policy's chain stays so long in the undecided states that rounding in one step's
    /// values can hide an improvement worth more than ε.
    #[error(
        "{what} cannot be found to ε = {} in double precision: some policy's chain makes up \
         to {tau:.1e} moves from states with a choice before it leaves the undecided states, \
         so rounding can hide an improvement worth up to {bound:.1e} (a cycle left with a \
         probability near 1e-16 or below); make the smallest probabilities of the model \
         larger{}",
        mdp::Short(*.precision),
        if *.bound < 1.0 {
            format!(", or loosen the precision above {} (`--reach-precision`)", mdp::Short(*.bound))
        } else {
            String::new()
        }
    )]
    IllConditioned {
        /// `P_max` or `P_min`.
        what: &'static str,
        /// The longest expected stay in the undecided states.
        tau: f64,
        /// τ times the rounding of one step's values.
        bound: f64,
        /// ε.
        precision: f64,
    },
    /// The bounds did not meet within the time limit.
    #[error(
        "interval iteration for {what} stopped at its time limit of {} s: the bounds \
         are {gap:.3e} apart after {iterations} sweeps (the stopping rule wants {want:.1e}); \
         raise it with {option} or loosen the precision (`--reach-precision`)",
        mdp::Short(*.limit),
        option = crate::TIME_LIMIT_OPTION
    )]
    OverTime {
        /// `P_max` or `P_min`.
        what: &'static str,
        /// The limit, in seconds.
        limit: f64,
        /// Sweeps made.
        iterations: usize,
        /// Largest upper − lower left.
        gap: f64,
        /// 2ε.
        want: f64,
    },
    /// Inputs that do not fit the MDP.
    #[error("{0}")]
    Input(String),
}

/// How [`reach_probability`] found its values.
#[derive(Copy, Clone, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ReachMethod {
    /// The bounds met: the value is their midpoint, within ε of the true one.
    IntervalIteration,
    /// The bounds had not met after `max_iters` sweeps (at most 1 000): the value is that
    /// of the policy policy iteration ended with, each policy's ȳ solved directly (with
    /// the elimination of Grassmann, Taksar and Heyman on band blocks); one bound is that
    /// value, the other the iteration's.
    PolicyIteration,
}

/// P_max or P_min at every state, with the bounds and an attaining policy.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Reachability {
    /// How the values were found.
    pub method: ReachMethod,
    /// Which extremum.
    pub extremum: Extremum,
    /// The value at every state: the midpoint of the bounds, within ε of the true one
    /// ([`ReachMethod::IntervalIteration`]), or the value of the attaining policy
    /// ([`ReachMethod::PolicyIteration`]).
    pub value: Vec<f64>,
    /// Lower bound at every state.
    pub lower: Vec<f64>,
    /// Upper bound at every state.
    pub upper: Vec<f64>,
    /// A deterministic policy attaining the value: π(s, a) = 1 on one row of each
    /// non-terminal state, per row of the MDP.
    pub policy: Vec<f64>,
    /// Gauss–Seidel sweeps made.
    pub iterations: usize,
    /// States whose value 0 was found by graph analysis.
    pub n_zero: usize,
    /// States outside the target whose value 1 was found by graph analysis.
    pub n_one: usize,
    /// States in collapsed maximal end components (P_max only).
    pub n_mec_states: usize,
    /// Number of collapsed maximal end components (P_max only).
    pub n_mecs: usize,
    /// Largest upper − lower at the end.
    pub gap: f64,
}

const NONE: u32 = u32::MAX;

/// Rounding allowed for in the optimistic check B(u) ≤ u (a few units in the last place
/// of a probability).
const VERIFY_SLACK: f64 = 4.0 * f64::EPSILON;

/// How close two rows' values (self-loops eliminated) may be, relative to the values they
/// read, for rounding to hide which is better ([`Quotient::certify`]): a few dozen units
/// of rounding, for the row sums and the solved values they read.
const TIE: f64 = 8.0 * f64::EPSILON;

/// Below this, a transition's probability can be lost in a row's rounding next to others
/// of order 1 over the long stays that such exits allow: where an undecided state has one,
/// policy iteration's optimum is certified ([`Quotient::certify`]). Above it (the grids'
/// slips of 1/30, the imports' 1/13), interval iteration's bounds stand, checked by the
/// attaining policy's solved value; there the certificate, which bounds every tie by the
/// longest stay of any policy, refused slippery grids from N = 150 whose answers it
/// could not fault.
const TINY_PROBABILITY: f64 = 1e-9;

/// How far above an upper bound a policy's solved value may be by the solve's rounding
/// before the bound is taken to be wrong.
const SOLVED_SLACK: f64 = 1e-12;

/// Sweeps of interval iteration after which policy iteration takes over where the bounds
/// have not met ([`Quotient::policy_iteration`]): the generated grids' slippery products
/// need up to about 600.
const POLICY_ITERATION_AFTER: usize = 1_000;

/// Improvement steps of policy iteration before it gives up.
const POLICY_ITERATION_MAX_STEPS: usize = 100;

/// P_max(◇ target) or P_min(◇ target) on `mdp` by interval iteration (see the module
/// docs). `target[s]` marks F; a target state should be terminal (the product's accepting
/// states are); if it is not, its actions are ignored.
pub fn reach_probability(
    mdp: &Mdp,
    target: &[bool],
    extremum: Extremum,
    opts: &ReachOptions,
) -> Result<Reachability, ReachError> {
    let n = mdp.n_states();
    if target.len() != n {
        return Err(ReachError::Input(format!(
            "{} target flags for {n} states; give one per state",
            target.len()
        )));
    }
    if !(opts.precision > 0.0 && opts.precision < 1.0) {
        return Err(ReachError::Input(format!(
            "precision {} is not in (0, 1); use e.g. 1e-9",
            mdp::Short(opts.precision)
        )));
    }
    let preds = predecessors(mdp);
    // Value 0 by graph analysis, and for P_min the actions that avoid F for ever.
    let (zero, avoid_row) = match extremum {
        Extremum::Max => (cannot_reach(mdp, target, &preds), Vec::new()),
        Extremum::Min => can_avoid(mdp, target, &preds),
    };
    // Value 1 by graph analysis, and for P_max the rows that reach F with probability 1.
    let (one, one_row) = match extremum {
        Extremum::Max => surely_reach_some(mdp, target, &zero, &preds),
        Extremum::Min => (surely_reach_every(mdp, target, &zero, &preds), Vec::new()),
    };
    let maybe: Vec<bool> = (0..n).map(|s| !target[s] && !zero[s] && !one[s]).collect();
    // The targets and the states of value 1 alike: fixed at 1 in the iteration.
    let sure: Vec<bool> = (0..n).map(|s| target[s] || one[s]).collect();
    let q = match extremum {
        Extremum::Max => Quotient::collapse_mecs(mdp, &preds, &maybe),
        Extremum::Min => Quotient::identity(mdp, &maybe),
    };
    let want = 2.0 * opts.precision;
    let fixed = (&sure[..], &zero[..]);
    let sweeps = opts.max_iters.min(POLICY_ITERATION_AFTER);
    let mut bounds = q.interval_iteration(mdp, fixed, extremum, opts, sweeps)?;
    let (iterations, gap) = (bounds.iterations, bounds.gap);
    let mid: Vec<f64> = (0..q.n_nodes).map(|k| 0.5 * (bounds.lo[k] + bounds.hi[k])).collect();
    // The attaining policy by policy iteration from the bounds' midpoint: the policy
    // greedy for values within ε of the optimum can still be far from it (two states
    // whose tied rows send each other round a cycle that leaks to a sink), where
    // improving it on its own solved values cannot; and where the bounds have not met (a
    // chain slower than the sweeps, such as a cycle left with probability 10⁻²⁰), the
    // value too.
    let sets = (&maybe[..], &zero[..], &avoid_row[..], &one_row[..]);
    // The certificate of policy iteration's optimum (`Quotient::certify`) where the values
    // are its own, and where a row of an undecided state has a probability so small that
    // the optimistic step's slack, or a comparison of two rows, can lose it.
    let tiny = (0..n).any(|s| {
        maybe[s] && mdp.rows(s).any(|r| mdp.transitions(r).1.iter().any(|&p| p < TINY_PROBABILITY))
    });
    let certified = gap > want || tiny;
    let (x, policy) = q
        .policy_iteration(mdp, (&preds, &sure), sets, extremum, (opts, certified), &mid)
        .map_err(|why| match why {
            PiFailure::Solver(why) => ReachError::NotConverged {
                what: extremum.symbol(),
                iterations,
                gap,
                want,
                policy_iteration: why.to_string(),
            },
            PiFailure::IllConditioned { tau, bound } => ReachError::IllConditioned {
                what: extremum.symbol(),
                tau,
                bound,
                precision: opts.precision,
            },
        })?;
    let (mid, method) = reconcile(extremum, &mut bounds, (mid, x), want)?;
    let Bounds { lo, hi, .. } = bounds;
    let gap = (0..q.n_nodes).map(|k| hi[k] - lo[k]).fold(0.0, crate::linalg::kernels::nan_max);
    let lower: Vec<f64> = (0..n).map(|s| lo[q.node_of[s] as usize]).collect();
    let upper: Vec<f64> = (0..n).map(|s| hi[q.node_of[s] as usize]).collect();
    let value: Vec<f64> = (0..n).map(|s| mid[q.node_of[s] as usize]).collect();
    Ok(Reachability {
        method,
        extremum,
        value,
        lower,
        upper,
        policy,
        iterations,
        n_zero: zero.iter().filter(|&&z| z).count(),
        n_one: one.iter().filter(|&&o| o).count(),
        n_mec_states: q.n_mec_states,
        n_mecs: q.n_mecs,
        gap,
    })
}

/// Interval iteration's bounds (midpoint `mid`) and policy iteration's values `x` per
/// node, reconciled a posteriori: the values to report, and how they were found. The
/// lower bound, iterated up from 0, is sound; the upper bound is sound but for the
/// optimistic step's slack; `x` is the value of a policy that no improvement step
/// changes, a lower bound of P_max and an upper bound of P_min (up to the solve's
/// rounding). Below the lower bound, something is wrong ([`ReachError::Inconsistent`]);
/// where the bounds had not met, or `x` is above an upper bound that the optimistic step
/// passed, the values are `x`, with the bounds that stay sound.
fn reconcile(
    extremum: Extremum,
    bounds: &mut Bounds,
    (mid, x): (Vec<f64>, Vec<f64>),
    want: f64,
) -> Result<(Vec<f64>, ReachMethod), ReachError> {
    let Bounds { lo, hi, gap, .. } = bounds;
    if let Some(k) = (0..x.len()).find(|&k| x[k].is_nan() || x[k] < lo[k] - want) {
        return Err(ReachError::Inconsistent {
            what: extremum.symbol(),
            lower: lo[k],
            upper: hi[k],
            attained: x[k],
        });
    }
    let above = (0..x.len()).any(|k| x[k] > hi[k] + SOLVED_SLACK);
    if *gap <= want && !above {
        return Ok((mid, ReachMethod::IntervalIteration));
    }
    for k in 0..x.len() {
        match extremum {
            Extremum::Max if x[k] > hi[k] + SOLVED_SLACK => (lo[k], hi[k]) = (lo[k].max(x[k]), 1.0),
            Extremum::Max => lo[k] = lo[k].max(x[k]),
            Extremum::Min => hi[k] = x[k].max(lo[k]),
        }
    }
    Ok((x, ReachMethod::PolicyIteration))
}

/// Why policy iteration gave no answer.
enum PiFailure {
    /// A solve failed, or the policies did not settle.
    Solver(crate::SolverError),
    /// Rounding can hide improvements worth more than the precision ([`Quotient::certify`]).
    IllConditioned { tau: f64, bound: f64 },
}

impl From<crate::SolverError> for PiFailure {
    fn from(e: crate::SolverError) -> Self {
        PiFailure::Solver(e)
    }
}

/// The bounds of interval iteration per node, the sweeps made and the largest gap left.
struct Bounds {
    lo: Vec<f64>,
    hi: Vec<f64>,
    iterations: usize,
    gap: f64,
}

/// The nodes the iteration runs on: states, or collapsed MECs.
struct Quotient {
    /// Node of every state.
    node_of: Vec<u32>,
    n_nodes: usize,
    /// Rows of each node that take part in the Bellman operator (CSR).
    node_ptr: Vec<usize>,
    node_rows: Vec<u32>,
    /// For each MEC node, its member states (CSR over MEC index) and the rows that stay in
    /// it; for the policy.
    mec_of_node: Vec<u32>,
    mec_ptr: Vec<usize>,
    mec_states: Vec<u32>,
    internal: Vec<bool>,
    n_mecs: usize,
    n_mec_states: usize,
}

impl Quotient {
    pub(super) fn rows_of(&self, k: usize) -> &[u32] {
        &self.node_rows[self.node_ptr[k]..self.node_ptr[k + 1]]
    }

    /// The value of row `r` of node `k` for the bounds `xs` (one vector or two at once),
    /// its stay in the node solved for (self-loop elimination):
    ///
    /// ```text
    ///   Σ_{s' ∉ k} T(r, s') x(node(s')) / Σ_{s' ∉ k} T(r, s'),
    /// ```
    ///
    /// the value that x(k) = (1 − e) x(k) + Σ_{s' ∉ k} T(r, s') x(node(s')) solves, with e
    /// the row's exit probability summed from its exits. It has the fixed points of the
    /// plain Bellman row Σ_s' T(r, s') x(node(s')) and is monotone in x like it, but it
    /// moves a node with a self-loop of 1 − 2·10⁻⁹ to its value in one sweep where the
    /// plain row needs billions, and it never reads a self-loop that rounds to 1 beside
    /// exits of 10⁻²⁰ as a closed state (its exits keep every digit). A row that never
    /// leaves the node (e = 0; none of the undecided nodes has one, since none holds an
    /// end component) keeps the node's values.
    pub(super) fn row_values<const K: usize>(
        &self,
        mdp: &Mdp,
        r: usize,
        k: usize,
        xs: [&[f64]; K],
    ) -> [f64; K] {
        let (t, p) = mdp.transitions(r);
        let (mut acc, mut exit) = ([0.0; K], 0.0);
        for (&t, &p) in t.iter().zip(p) {
            let j = self.node_of[t as usize] as usize;
            if j != k {
                exit += p;
                for (a, x) in acc.iter_mut().zip(&xs) {
                    *a += p * x[j];
                }
            }
        }
        if exit > 0.0 { acc.map(|a| a / exit) } else { xs.map(|x| x[k]) }
    }

    /// [`Quotient::row_values`] for one vector: row `r`'s value with the stay in its node
    /// `node(state of r)` solved for.
    pub(super) fn row_value(&self, mdp: &Mdp, r: usize, x: &[f64]) -> f64 {
        let k = self.node_of[mdp.row_state(r)] as usize;
        self.row_values(mdp, r, k, [x])[0]
    }
}
