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

use crate::budget::Deadline;
use mdp::Mdp;
use petgraph::graph::{DiGraph, NodeIndex};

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
    let Bounds { mut lo, mut hi, iterations, gap } =
        q.interval_iteration(mdp, fixed, extremum, opts, sweeps)?;
    let mut mid: Vec<f64> = (0..q.n_nodes).map(|k| 0.5 * (lo[k] + hi[k])).collect();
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
    // A posteriori. The lower bound, iterated up from 0, is sound; the upper bound is
    // sound but for the optimistic step's slack; the policy's value x is a lower bound of
    // P_max and an upper bound of P_min (up to the solve's rounding), and the value of a
    // policy that no improvement step changes. Below the lower bound, something is wrong.
    if let Some(k) = (0..q.n_nodes).find(|&k| x[k].is_nan() || x[k] < lo[k] - want) {
        return Err(ReachError::Inconsistent {
            what: extremum.symbol(),
            lower: lo[k],
            upper: hi[k],
            attained: x[k],
        });
    }
    let above = (0..q.n_nodes).any(|k| x[k] > hi[k] + SOLVED_SLACK);
    let method = if gap > want || above {
        // The bounds had not met, or the optimistic upper bound passed a chain slower
        // than its slack: the policy's value, with the bounds that stay sound.
        for k in 0..q.n_nodes {
            match extremum {
                Extremum::Max if x[k] > hi[k] + SOLVED_SLACK => {
                    (lo[k], hi[k]) = (lo[k].max(x[k]), 1.0)
                }
                Extremum::Max => lo[k] = lo[k].max(x[k]),
                Extremum::Min => hi[k] = x[k].max(lo[k]),
            }
        }
        mid.clone_from(&x);
        ReachMethod::PolicyIteration
    } else {
        ReachMethod::IntervalIteration
    };
    let gap = (0..q.n_nodes).map(|k| hi[k] - lo[k]).fold(0.0, f64::max);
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

/// The states from which every policy reaches `target` with probability 1 (P_min = 1, the
/// targets included), by graph analysis alone: where every policy's ȳ must be 1.
pub fn surely_reached(mdp: &Mdp, target: &[bool]) -> Vec<bool> {
    let preds = predecessors(mdp);
    let (zero, _) = can_avoid(mdp, target, &preds);
    let one = surely_reach_every(mdp, target, &zero, &preds);
    (0..mdp.n_states()).map(|s| target[s] || one[s]).collect()
}

/// For every state, the rows that have it as a successor (CSR: `ptr`, `rows`).
struct Preds {
    ptr: Vec<usize>,
    rows: Vec<u32>,
}

fn predecessors(mdp: &Mdp) -> Preds {
    let n = mdp.n_states();
    let mut ptr = vec![0usize; n + 1];
    for r in 0..mdp.n_rows() {
        for &t in mdp.transitions(r).0 {
            ptr[t as usize + 1] += 1;
        }
    }
    for s in 0..n {
        ptr[s + 1] += ptr[s];
    }
    let mut fill = ptr.clone();
    let mut rows = vec![0u32; ptr[n]];
    for r in 0..mdp.n_rows() {
        for &t in mdp.transitions(r).0 {
            rows[fill[t as usize]] = r as u32;
            fill[t as usize] += 1;
        }
    }
    Preds { ptr, rows }
}

/// States from which no path reaches `target` (P_max = 0).
fn cannot_reach(mdp: &Mdp, target: &[bool], preds: &Preds) -> Vec<bool> {
    backward(mdp, preds, target, |_| true).iter().map(|&r| !r).collect()
}

/// The states with a path to a state of `from` through states that `enter` lets in (a
/// backward search over `preds`; the states of `from` included).
fn backward(mdp: &Mdp, preds: &Preds, from: &[bool], enter: impl Fn(usize) -> bool) -> Vec<bool> {
    let mut reach = from.to_vec();
    let mut stack: Vec<usize> = (0..mdp.n_states()).filter(|&s| from[s]).collect();
    while let Some(t) = stack.pop() {
        for &r in &preds.rows[preds.ptr[t]..preds.ptr[t + 1]] {
            let s = mdp.row_state(r as usize);
            if !reach[s] && enter(s) {
                reach[s] = true;
                stack.push(s);
            }
        }
    }
    reach
}

/// States where some policy avoids `target` for ever (P_min = 0), and for each of them
/// a row all of whose successors are such states (`NONE` elsewhere).
fn can_avoid(mdp: &Mdp, target: &[bool], preds: &Preds) -> (Vec<bool>, Vec<u32>) {
    let n = mdp.n_states();
    // R: least fixed point of F ∪ {s with rows, every row having a successor in R}.
    let mut in_r = target.to_vec();
    let mut row_hits = vec![false; mdp.n_rows()];
    let mut open: Vec<usize> = (0..n).map(|s| mdp.rows(s).len()).collect();
    let mut stack: Vec<usize> = (0..n).filter(|&s| target[s]).collect();
    while let Some(t) = stack.pop() {
        for &r in &preds.rows[preds.ptr[t]..preds.ptr[t + 1]] {
            let r = r as usize;
            if row_hits[r] {
                continue;
            }
            row_hits[r] = true;
            let s = mdp.row_state(r);
            open[s] -= 1;
            if open[s] == 0 && !in_r[s] {
                in_r[s] = true;
                stack.push(s);
            }
        }
    }
    let zero: Vec<bool> = in_r.iter().map(|&r| !r).collect();
    let avoid = (0..n)
        .map(|s| {
            if !zero[s] {
                return NONE;
            }
            mdp.rows(s).find(|&r| !row_hits[r]).map_or(NONE, |r| r as u32)
        })
        .collect();
    (zero, avoid)
}

/// States outside `target` with P_max = 1 (Baier & Katoen, Alg. 46 in effect): the
/// greatest U ⊆ ¬`zero` such that every state of U reaches `target` inside U, i.e. the
/// least R = target ∪ {s ∈ U : some row of s has all its successors in U and one in R}
/// equals U; and for each of them the row that put it into R in the last round (a
/// policy that follows these rows moves towards `target` with every step and never
/// leaves U, so reaches it with probability 1).
fn surely_reach_some(
    mdp: &Mdp,
    target: &[bool],
    zero: &[bool],
    preds: &Preds,
) -> (Vec<bool>, Vec<u32>) {
    let n = mdp.n_states();
    let mut in_u: Vec<bool> = (0..n).map(|s| !zero[s]).collect();
    loop {
        let row_in_u: Vec<bool> = (0..mdp.n_rows())
            .map(|r| mdp.transitions(r).0.iter().all(|&t| in_u[t as usize]))
            .collect();
        let mut in_r = target.to_vec();
        let mut via = vec![NONE; n];
        let mut stack: Vec<usize> = (0..n).filter(|&s| target[s]).collect();
        while let Some(t) = stack.pop() {
            for &r in &preds.rows[preds.ptr[t]..preds.ptr[t + 1]] {
                let s = mdp.row_state(r as usize);
                if in_u[s] && !in_r[s] && row_in_u[r as usize] {
                    in_r[s] = true;
                    via[s] = r;
                    stack.push(s);
                }
            }
        }
        if in_r == in_u {
            let one = (0..n).map(|s| in_u[s] && !target[s]).collect();
            return (one, via);
        }
        in_u = in_r;
    }
}

/// States outside `target` with P_min = 1: those from which no path avoiding `target`
/// reaches a state of `zero` (P_min = 0: a policy avoids `target` for ever there), the
/// complement of a backward search from `zero` that does not pass through `target`
/// (avoiding `target` with positive probability means ending in an end component, or a
/// terminal state, outside it, and such states are in `zero`).
fn surely_reach_every(mdp: &Mdp, target: &[bool], zero: &[bool], preds: &Preds) -> Vec<bool> {
    let can_miss = backward(mdp, preds, zero, |s| !target[s]);
    (0..mdp.n_states()).map(|s| !can_miss[s] && !target[s]).collect()
}

/// Why policy iteration gave no answer.
enum PiFailure {
    /// A solve failed, or the policies did not settle.
    Solver(crate::SolverError),
    /// Rounding can hide improvements worth more than the precision ([`certify`]).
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
    /// Every state its own node, with all its rows.
    fn identity(mdp: &Mdp, _maybe: &[bool]) -> Quotient {
        let n = mdp.n_states();
        let node_ptr = mdp.state_row_ptr().to_vec();
        Quotient {
            node_of: (0..n as u32).collect(),
            n_nodes: n,
            node_ptr,
            node_rows: (0..mdp.n_rows() as u32).collect(),
            mec_of_node: vec![NONE; n],
            mec_ptr: vec![0],
            mec_states: Vec::new(),
            internal: vec![false; mdp.n_rows()],
            n_mecs: 0,
            n_mec_states: 0,
        }
    }

    /// Collapse the maximal end components inside `region` (Baier–Katoen Alg. 47: strongly
    /// connected components of the graph of the rows that stay in the region, removing
    /// rows that leave their component, until nothing changes).
    fn collapse_mecs(mdp: &Mdp, preds: &Preds, region: &[bool]) -> Quotient {
        let (alive, comp, allowed) = Self::end_components(mdp, preds, region);
        Self::by_end_components(mdp, &alive, comp, allowed)
    }

    /// The maximal end components inside `region`: which states are in one (`alive`),
    /// the component of each (`comp`, meaningful where alive) and the rows that stay
    /// inside their component (`allowed`).
    fn end_components(
        mdp: &Mdp,
        preds: &Preds,
        region: &[bool],
    ) -> (Vec<bool>, Vec<u32>, Vec<bool>) {
        let n = mdp.n_states();
        let mut alive = region.to_vec();
        let mut allowed: Vec<bool> = (0..mdp.n_rows())
            .map(|r| {
                alive[mdp.row_state(r)] && mdp.transitions(r).0.iter().all(|&t| region[t as usize])
            })
            .collect();
        let mut n_allowed: Vec<usize> =
            (0..n).map(|s| mdp.rows(s).filter(|&r| allowed[r]).count()).collect();
        let mut comp = vec![NONE; n];
        let mut dead: Vec<usize> = Vec::new();
        for s in 0..n {
            if alive[s] && n_allowed[s] == 0 {
                alive[s] = false;
                dead.push(s);
            }
        }
        loop {
            // A state without allowed rows leaves the candidates, and with it every row
            // that can enter it (a worklist, so a cascade costs one pass, not one round).
            while let Some(t) = dead.pop() {
                for &r in &preds.rows[preds.ptr[t]..preds.ptr[t + 1]] {
                    let r = r as usize;
                    if allowed[r] {
                        allowed[r] = false;
                        let s = mdp.row_state(r);
                        n_allowed[s] -= 1;
                        if n_allowed[s] == 0 && alive[s] {
                            alive[s] = false;
                            dead.push(s);
                        }
                    }
                }
            }
            let (comp_now, states_of_id) = Self::components(mdp, &alive, &allowed);
            comp = comp_now;
            // Rows that leave their component go; then the cascade above, and again.
            let mut changed = false;
            for &s in &states_of_id {
                for r in mdp.rows(s) {
                    if allowed[r]
                        && !mdp.transitions(r).0.iter().all(|&t| comp[t as usize] == comp[s])
                    {
                        allowed[r] = false;
                        n_allowed[s] -= 1;
                        changed = true;
                    }
                }
                if n_allowed[s] == 0 && alive[s] {
                    alive[s] = false;
                    dead.push(s);
                }
            }
            if !changed {
                break;
            }
        }
        (alive, comp, allowed)
    }

    /// The strongly connected components of the alive states over the allowed rows: the
    /// component of each alive state, and the alive states in order.
    fn components(mdp: &Mdp, alive: &[bool], allowed: &[bool]) -> (Vec<u32>, Vec<usize>) {
        let n = mdp.n_states();
        let mut comp = vec![NONE; n];
        // SCCs of the alive states over the allowed rows.
        let mut ids = vec![NONE; n];
        let mut states_of_id = Vec::new();
        for s in 0..n {
            if alive[s] {
                ids[s] = states_of_id.len() as u32;
                states_of_id.push(s);
            }
        }
        let mut g: DiGraph<(), (), u32> = DiGraph::with_capacity(states_of_id.len(), 0);
        for _ in 0..states_of_id.len() {
            g.add_node(());
        }
        for &s in &states_of_id {
            for r in mdp.rows(s) {
                if !allowed[r] {
                    continue;
                }
                for &t in mdp.transitions(r).0 {
                    let j = ids[t as usize];
                    if j != NONE {
                        g.add_edge(NodeIndex::new(ids[s] as usize), NodeIndex::new(j as usize), ());
                    }
                }
            }
        }
        for (c, scc) in petgraph::algo::kosaraju_scc(&g).into_iter().enumerate() {
            for v in scc {
                comp[states_of_id[v.index()]] = c as u32;
            }
        }
        drop(g);
        (comp, states_of_id)
    }

    /// The quotient of the MDP by the end components (`alive`, `comp`, `allowed` of
    /// [`Quotient::end_components`]): one node per component, the other states their own.
    fn by_end_components(
        mdp: &Mdp,
        alive: &[bool],
        mut comp: Vec<u32>,
        allowed: Vec<bool>,
    ) -> Quotient {
        let n = mdp.n_states();
        for s in 0..n {
            if !alive[s] {
                comp[s] = NONE;
            }
        }
        // Every component of alive states is a MEC: one node each; other states their own.
        let mut node_of = vec![NONE; n];
        let mut mec_node: std::collections::HashMap<u32, u32> = std::collections::HashMap::new();
        let mut n_nodes = 0u32;
        let mut mec_members: Vec<Vec<u32>> = Vec::new();
        let mut mec_of_node = Vec::new();
        for s in 0..n {
            if alive[s] {
                let k = *mec_node.entry(comp[s]).or_insert_with(|| {
                    mec_members.push(Vec::new());
                    mec_of_node.push((mec_members.len() - 1) as u32);
                    n_nodes += 1;
                    n_nodes - 1
                });
                node_of[s] = k;
                mec_members[mec_of_node[k as usize] as usize].push(s as u32);
            } else {
                node_of[s] = n_nodes;
                mec_of_node.push(NONE);
                n_nodes += 1;
            }
        }
        let n_nodes = n_nodes as usize;
        // Rows of each node: all rows of a plain state, the leaving rows of a MEC.
        let mut count = vec![0usize; n_nodes + 1];
        for r in 0..mdp.n_rows() {
            if !allowed[r] {
                count[node_of[mdp.row_state(r)] as usize + 1] += 1;
            }
        }
        for k in 0..n_nodes {
            count[k + 1] += count[k];
        }
        let node_ptr = count.clone();
        let mut node_rows = vec![0u32; node_ptr[n_nodes]];
        for r in 0..mdp.n_rows() {
            if !allowed[r] {
                let k = node_of[mdp.row_state(r)] as usize;
                node_rows[count[k]] = r as u32;
                count[k] += 1;
            }
        }
        let mut mec_ptr = vec![0usize];
        let mut mec_states = Vec::new();
        for m in &mec_members {
            mec_states.extend_from_slice(m);
            mec_ptr.push(mec_states.len());
        }
        Quotient {
            node_of,
            n_nodes,
            node_ptr,
            node_rows,
            mec_of_node,
            n_mecs: mec_members.len(),
            n_mec_states: mec_states.len(),
            mec_ptr,
            mec_states,
            internal: allowed,
        }
    }

    fn rows_of(&self, k: usize) -> &[u32] {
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
    fn row_values<const K: usize>(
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
    fn row_value(&self, mdp: &Mdp, r: usize, x: &[f64]) -> f64 {
        let k = self.node_of[mdp.row_state(r)] as usize;
        self.row_values(mdp, r, k, [x])[0]
    }

    /// Gauss–Seidel interval iteration on the undecided nodes, in order of their backward
    /// distance from the targets, for at most `max_sweeps` sweeps; the bounds per node
    /// when they have met or the sweeps are spent, an error past the time limit.
    fn interval_iteration(
        &self,
        mdp: &Mdp,
        (target, zero): (&[bool], &[bool]),
        extremum: Extremum,
        opts: &ReachOptions,
        max_sweeps: usize,
    ) -> Result<Bounds, ReachError> {
        let n = mdp.n_states();
        let mut lo = vec![0.0; self.n_nodes];
        let mut hi = vec![1.0; self.n_nodes];
        let mut fixed = vec![false; self.n_nodes];
        for s in 0..n {
            let k = self.node_of[s] as usize;
            if target[s] {
                lo[k] = 1.0;
                fixed[k] = true;
            } else if zero[s] {
                hi[k] = 0.0;
                fixed[k] = true;
            }
        }
        let order = self.sweep_order(mdp, target, &fixed);
        let want = 2.0 * opts.precision;
        let opt = |a: f64, b: f64| match extremum {
            Extremum::Max => a.max(b),
            Extremum::Min => a.min(b),
        };
        let start = match extremum {
            Extremum::Max => f64::NEG_INFINITY,
            Extremum::Min => f64::INFINITY,
        };
        let mut gap = order.iter().map(|&k| hi[k as usize] - lo[k as usize]).fold(0.0, f64::max);
        let mut iterations = 0;
        // Optimistic verification: tried when a sweep moves the lower bound by less than
        // this; halved after each failed attempt.
        let mut verify_below = 0.1 * opts.precision;
        let mut candidate = vec![0.0; self.n_nodes];
        let bellman = |k: usize, x: &[f64]| {
            let mut v = start;
            for &r in self.rows_of(k) {
                v = opt(v, self.row_value(mdp, r as usize, x));
            }
            v
        };
        let deadline = Deadline::after(opts.time_limit);
        while gap > want && iterations < max_sweeps {
            if deadline.passed() {
                return Err(ReachError::OverTime {
                    what: extremum.symbol(),
                    limit: opts.time_limit,
                    iterations,
                    gap,
                    want,
                });
            }
            iterations += 1;
            gap = 0.0;
            let mut moved = 0.0f64;
            for &k in &order {
                let k = k as usize;
                // Both bounds in one pass over the node's rows.
                let (mut l, mut h) = (start, start);
                for &r in self.rows_of(k) {
                    let [sl, sh] = self.row_values(mdp, r as usize, k, [&lo, &hi]);
                    l = opt(l, sl);
                    h = opt(h, sh);
                }
                // Monotone: the bounds only move inwards (guards against rounding).
                let l = lo[k].max(l.min(1.0));
                moved = moved.max(l - lo[k]);
                lo[k] = l;
                hi[k] = hi[k].min(h.max(0.0));
                gap = f64::max(gap, hi[k] - lo[k]);
            }
            if gap > want && moved < verify_below {
                // u = min(hi, lo + ε) is an upper bound if B(u) ≤ u: B is monotone and
                // the undecided part holds no end component, so B^k(u) decreases to the
                // unique fixed point. Rounding in B(u) is allowed for (VERIFY_SLACK): an
                // absolute slack, without which the states still creeping up would never
                // pass, and which passes a chain whose exits below it are its whole value
                // (a cycle left with probability 10⁻²⁶): the policy iteration that
                // follows catches that.
                candidate.copy_from_slice(&hi);
                for &k in &order {
                    let k = k as usize;
                    candidate[k] = hi[k].min(lo[k] + opts.precision);
                }
                let holds = order.iter().all(|&k| {
                    bellman(k as usize, &candidate) <= candidate[k as usize] + VERIFY_SLACK
                });
                if holds {
                    std::mem::swap(&mut hi, &mut candidate);
                    gap =
                        order.iter().map(|&k| hi[k as usize] - lo[k as usize]).fold(0.0, f64::max);
                } else {
                    verify_below *= 0.5;
                }
            }
        }
        Ok(Bounds { lo, hi, iterations, gap })
    }

    /// Policy iteration from the values `start` per node: the policy greedy for the current
    /// values ([`Quotient::policy`]), its probability of reaching `sure` solved as a linear
    /// system over the undecided states ([`crate::YBarSolver`], whose band blocks use the
    /// elimination of Grassmann, Taksar and Heyman: an exit of 10⁻²⁶ from a cycle, which
    /// sweeps would need 10²⁶ rounds to carry, is kept to full precision), improved until
    /// the policy, or its values, no longer change; the values per node. No policy closes a
    /// chain among the undecided states (they hold no end component once the MECs are
    /// collapsed, and inside a MEC the attractor policy leaves it), so every system is
    /// regular; each improvement raises (P_max) or lowers (P_min) the values, and a policy
    /// that no step improves is optimal (Puterman, *Markov Decision Processes*, §7.2).
    /// Returns the values per node and the last policy (per row), whose values they are.
    #[allow(clippy::type_complexity)]
    fn policy_iteration(
        &self,
        mdp: &Mdp,
        (preds, sure): (&Preds, &[bool]),
        (maybe, zero, avoid_row, one_row): (&[bool], &[bool], &[u32], &[u32]),
        extremum: Extremum,
        (opts, certified): (&ReachOptions, bool),
        start: &[f64],
    ) -> Result<(Vec<f64>, Vec<f64>), PiFailure> {
        let n = mdp.n_states();
        let sets = (maybe, zero, avoid_row, one_row);
        let reach: Vec<bool> = (0..n).map(|s| !zero[s]).collect();
        let mut eval = crate::EvalOptions::default();
        eval.linear.time_limit = opts.time_limit;
        let mut ev = crate::YBarSolver::new(mdp, crate::Target::new(sure, &reach), &eval)?;
        let mut x = start.to_vec();
        let mut last: Option<Vec<f64>> = None;
        let mut moved = f64::INFINITY;
        for _ in 0..POLICY_ITERATION_MAX_STEPS {
            let pi = self.policy(
                mdp,
                preds,
                &x,
                (maybe, zero),
                (avoid_row, one_row),
                extremum,
                last.as_deref(),
                None,
            );
            if last.as_ref() == Some(&pi) {
                return self.certify(
                    mdp,
                    (preds, &mut ev, extremum),
                    sets,
                    (x, pi),
                    (opts.precision, certified),
                );
            }
            let y = ev.y_bar(&pi)?.y;
            // A MEC's states share one value (the attractor reaches its exit surely).
            let mut next = vec![f64::NAN; self.n_nodes];
            for s in 0..n {
                let k = self.node_of[s] as usize;
                if next[k].is_nan() {
                    next[k] = y[s];
                }
            }
            moved = next.iter().zip(&x).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            x = next;
            let size = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            if moved <= VERIFY_SLACK * size && last.is_some() {
                // Only rounding moved: the greedy choice between rows of one value.
                return self.certify(
                    mdp,
                    (preds, &mut ev, extremum),
                    sets,
                    (x, pi),
                    (opts.precision, certified),
                );
            }
            last = Some(pi);
        }
        Err(PiFailure::Solver(crate::SolverError::NotConverged {
            what: "policy iteration".into(),
            iterations: POLICY_ITERATION_MAX_STEPS,
            residual: moved,
            advice: "the values still change between policies",
        }))
    }

    /// The values `x` of the policy `pi` that policy iteration ended with, if rounding
    /// cannot hide an improvement worth more than `precision`. Rows are compared with
    /// their self-loops eliminated; a row whose value is within [`TIE`] (relative to the
    /// values the rows read) of the chosen row's, or better, is undecided: rounding could
    /// hide a gain of up to that band there,
    /// and a gain δ at a state is worth up to δ times the expected number of moves the
    /// optimal policy's chain makes from such states. The optimal policy is `pi` with some
    /// undecided rows switched to rows tied with them, so that number is bounded by τ, the
    /// largest expected number of those moves over such policies
    /// ([`crate::YBarSolver::expected_moves`], maximised by policy iteration from `pi` over
    /// the tied rows, which stops as soon as a policy breaks the bound): where τ times the
    /// band exceeds the
    /// precision (a cycle of two states left with probability 10⁻²⁰, whose two rows tie,
    /// has τ ≈ 10²⁰), double precision cannot tell the optimum, and
    /// [`PiFailure::IllConditioned`] says so. Where no row is undecided, nothing is hidden.
    #[allow(clippy::type_complexity)]
    fn certify(
        &self,
        mdp: &Mdp,
        (preds, ev, extremum): (&Preds, &mut crate::YBarSolver, Extremum),
        (maybe, zero, avoid_row, one_row): (&[bool], &[bool], &[u32], &[u32]),
        (x, pi): (Vec<f64>, Vec<f64>),
        (precision, needed): (f64, bool),
    ) -> Result<(Vec<f64>, Vec<f64>), PiFailure> {
        if !needed {
            return Ok((x, pi));
        }
        // The scale of node k's values: rounding in its rows' values is relative to it.
        let scale = |k: usize| {
            let mut m = x[k].abs();
            for &r in self.rows_of(k) {
                for &t in mdp.transitions(r as usize).0 {
                    m = m.max(x[self.node_of[t as usize] as usize].abs());
                }
            }
            m
        };
        let mut tie_scale = 0.0f64;
        // The rows a hidden improvement could switch to: the chosen ones, and those tied
        // with them (or better) within rounding.
        let mut tied = vec![false; mdp.n_rows()];
        let undecided: Vec<bool> = (0..self.n_nodes)
            .map(|k| {
                let rows = self.rows_of(k);
                let Some(&chosen) = rows.iter().find(|&&r| pi[r as usize] > 0.0) else {
                    return false;
                };
                tied[chosen as usize] = true;
                let v = self.row_value(mdp, chosen as usize, &x);
                let band = TIE * scale(k);
                let mut open = false;
                for &r in rows {
                    let w = self.row_value(mdp, r as usize, &x);
                    let better = match extremum {
                        Extremum::Max => w > v,
                        Extremum::Min => w < v,
                    };
                    if r != chosen && (better || (w - v).abs() <= band) {
                        tied[r as usize] = true;
                        open = true;
                    }
                }
                if open {
                    tie_scale = tie_scale.max(band);
                }
                open
            })
            .collect();
        let counted: Vec<bool> =
            (0..mdp.n_states()).map(|s| maybe[s] && undecided[self.node_of[s] as usize]).collect();
        if !counted.contains(&true) || tie_scale == 0.0 {
            return Ok((x, pi));
        }
        let mut longest = pi.clone();
        for _ in 0..POLICY_ITERATION_MAX_STEPS {
            let moves = ev.expected_moves(&longest, &counted)?;
            let tau = moves.iter().copied().fold(0.0, f64::max);
            let bound = tau * tie_scale;
            if bound.is_nan() || bound > precision {
                return Err(PiFailure::IllConditioned { tau, bound });
            }
            // One move more than the successor's (the transform keeps the greedy rows).
            let mut per_node = vec![0.0f64; self.n_nodes];
            for (s, m) in moves.iter().enumerate() {
                let k = self.node_of[s] as usize;
                per_node[k] = per_node[k].max(*m);
            }
            let next = self.policy(
                mdp,
                preds,
                &per_node,
                (maybe, zero),
                (avoid_row, one_row),
                Extremum::Max,
                Some(&longest),
                Some(&tied),
            );
            if next == longest {
                break;
            }
            longest = next;
        }
        Ok((x, pi))
    }

    /// The undecided nodes, nearest the targets first (backward breadth-first search over
    /// the nodes' rows), then any the search did not reach.
    fn sweep_order(&self, mdp: &Mdp, target: &[bool], fixed: &[bool]) -> Vec<u32> {
        let n = mdp.n_states();
        // Node-level predecessors through node rows.
        let mut pred_ptr = vec![0usize; self.n_nodes + 1];
        for k in 0..self.n_nodes {
            for &r in self.rows_of(k) {
                for &t in mdp.transitions(r as usize).0 {
                    pred_ptr[self.node_of[t as usize] as usize + 1] += 1;
                }
            }
        }
        for k in 0..self.n_nodes {
            pred_ptr[k + 1] += pred_ptr[k];
        }
        let mut fill = pred_ptr.clone();
        let mut preds = vec![0u32; pred_ptr[self.n_nodes]];
        for k in 0..self.n_nodes {
            for &r in self.rows_of(k) {
                for &t in mdp.transitions(r as usize).0 {
                    let j = self.node_of[t as usize] as usize;
                    preds[fill[j]] = k as u32;
                    fill[j] += 1;
                }
            }
        }
        let mut seen = vec![false; self.n_nodes];
        let mut queue = std::collections::VecDeque::new();
        for s in 0..n {
            let k = self.node_of[s] as usize;
            if target[s] && !seen[k] {
                seen[k] = true;
                queue.push_back(k);
            }
        }
        let mut order = Vec::new();
        while let Some(k) = queue.pop_front() {
            if !fixed[k] {
                order.push(k as u32);
            }
            for &j in &preds[pred_ptr[k]..pred_ptr[k + 1]] {
                if !seen[j as usize] {
                    seen[j as usize] = true;
                    queue.push_back(j as usize);
                }
            }
        }
        for k in 0..self.n_nodes {
            if !seen[k] && !fixed[k] {
                order.push(k as u32);
            }
        }
        order
    }

    /// The attaining policy (see the module docs), one row per non-terminal state; the
    /// rows of `keep` where no other is better beyond rounding, and at a node only rows
    /// that `allowed` lets through, where given.
    #[allow(clippy::too_many_arguments)]
    fn policy(
        &self,
        mdp: &Mdp,
        preds: &Preds,
        mid: &[f64],
        (maybe, zero): (&[bool], &[bool]),
        (avoid_row, one_row): (&[u32], &[u32]),
        extremum: Extremum,
        keep: Option<&[f64]>,
        allowed: Option<&[bool]>,
    ) -> Vec<f64> {
        let n = mdp.n_states();
        let mut choice = vec![NONE; n];
        let better = |a: f64, b: f64| match extremum {
            Extremum::Max => a > b,
            Extremum::Min => a < b,
        };
        let best_row = |rows: &[u32]| -> u32 {
            let mut best = NONE;
            let mut best_v = 0.0;
            for &r in rows {
                if allowed.is_some_and(|a| !a[r as usize]) {
                    continue;
                }
                let v = self.row_value(mdp, r as usize, mid);
                if best == NONE || better(v, best_v) {
                    best = r;
                    best_v = v;
                }
            }
            // The row of the policy `keep` stays unless another is better beyond
            // rounding (relative to the values: P_min can be 10⁻⁸ and its improvements
            // 10⁻²⁰): policy iteration then never cycles between rows of one value.
            let kept = keep.and_then(|pi| rows.iter().copied().find(|&r| pi[r as usize] > 0.0));
            if let Some(r) = kept {
                let v = self.row_value(mdp, r as usize, mid);
                let rounding = VERIFY_SLACK * v.abs().max(best_v.abs());
                if (best_v - v).abs() <= rounding || !better(best_v, v) {
                    return r;
                }
            }
            best
        };
        for k in 0..self.n_nodes {
            let m = self.mec_of_node[k];
            let rows = self.rows_of(k);
            if m == NONE {
                continue;
            }
            // A MEC: its best leaving row, then an attractor towards the row's state.
            let members = &self.mec_states[self.mec_ptr[m as usize]..self.mec_ptr[m as usize + 1]];
            let exit = best_row(rows);
            self.attract(mdp, preds, members, exit, &mut choice);
        }
        for s in 0..n {
            if choice[s] != NONE || mdp.rows(s).is_empty() {
                continue;
            }
            choice[s] = if maybe[s] {
                let k = self.node_of[s] as usize;
                best_row(self.rows_of(k))
            } else if zero[s] && extremum == Extremum::Min && avoid_row[s] != NONE {
                avoid_row[s]
            } else if extremum == Extremum::Max && one_row.get(s).is_some_and(|&r| r != NONE) {
                one_row[s]
            } else {
                mdp.rows(s).start as u32
            };
        }
        let mut pi = vec![0.0; mdp.n_rows()];
        for &c in &choice {
            if c != NONE {
                pi[c as usize] = 1.0;
            }
        }
        pi
    }

    /// Inside the MEC `members`: the state of row `exit` takes it, every other member an
    /// internal row with a successor nearer to that state (backward breadth-first search
    /// over the internal rows).
    fn attract(&self, mdp: &Mdp, preds: &Preds, members: &[u32], exit: u32, choice: &mut [u32]) {
        let internal_row =
            |s: usize| mdp.rows(s).find(|&r| self.internal[r]).map_or(NONE, |r| r as u32);
        if exit == NONE {
            // No leaving row (the MEC cannot reach F, so its value is 0): stay inside.
            for &s in members {
                choice[s as usize] = internal_row(s as usize);
            }
            return;
        }
        let goal = mdp.row_state(exit as usize);
        let node = self.node_of[goal];
        choice[goal] = exit;
        let mut queue = std::collections::VecDeque::from([goal]);
        while let Some(t) = queue.pop_front() {
            for &r in &preds.rows[preds.ptr[t]..preds.ptr[t + 1]] {
                let r = r as usize;
                let s = mdp.row_state(r);
                if self.node_of[s] == node && self.internal[r] && choice[s] == NONE {
                    choice[s] = r as u32;
                    queue.push_back(s);
                }
            }
        }
        for &s in members {
            if choice[s as usize] == NONE {
                // Unreachable for a strongly connected MEC; stay inside.
                choice[s as usize] = internal_row(s as usize);
            }
        }
    }
}
