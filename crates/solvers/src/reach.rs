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
//! stopped when the bounds are within 2ε of each other at every state; the reported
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
//! The policy: at a node, the action that is best for the midpoint values; inside a
//! collapsed MEC, the state owning the best leaving action takes it and the others move
//! towards that state with actions that stay in the MEC (an attractor strategy, which
//! reaches it with probability 1); where P_min = 0, an action that avoids F for ever.
//! Terminal states have no actions and value 0, unless they are targets (value 1).
//!
//! ## Reference
//!
//! C. Baier, J. Klein, L. Leuschner, D. Parker, S. Wunderlich, "Ensuring the reliability
//! of your model checker: interval iteration for Markov decision processes", CAV 2017;
//! S. Haddad, B. Monmege, "Interval iteration algorithm for MDPs and IMDPs", TCS 2018;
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
    /// Sweeps allowed before giving up.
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
         {iterations} sweeps (the stopping rule wants {want:.1e}); raise the sweep limit \
         (`--reach-max-iters`, ReachOptions::max_iters) or loosen the precision \
         (`--reach-precision`)"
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

/// P_max or P_min at every state, with the bounds and an attaining policy.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Reachability {
    /// Which extremum.
    pub extremum: Extremum,
    /// The value (midpoint of the bounds) at every state; within ε of the true one.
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
            opts.precision
        )));
    }
    let preds = predecessors(mdp);
    // Value 0 by graph analysis, and for P_min the actions that avoid F for ever.
    let (zero, avoid_row) = match extremum {
        Extremum::Max => (cannot_reach(mdp, target, &preds), Vec::new()),
        Extremum::Min => can_avoid(mdp, target, &preds),
    };
    let maybe: Vec<bool> = (0..n).map(|s| !target[s] && !zero[s]).collect();
    let q = match extremum {
        Extremum::Max => Quotient::collapse_mecs(mdp, &preds, &maybe),
        Extremum::Min => Quotient::identity(mdp, &maybe),
    };
    let (lo, hi, iterations, gap) = q.interval_iteration(mdp, target, &zero, extremum, opts)?;
    let lower: Vec<f64> = (0..n).map(|s| lo[q.node_of[s] as usize]).collect();
    let upper: Vec<f64> = (0..n).map(|s| hi[q.node_of[s] as usize]).collect();
    let mid: Vec<f64> = (0..q.n_nodes).map(|k| 0.5 * (lo[k] + hi[k])).collect();
    let value: Vec<f64> = (0..n).map(|s| mid[q.node_of[s] as usize]).collect();
    let policy = q.policy(mdp, &preds, &mid, &maybe, &zero, &avoid_row, extremum);
    Ok(Reachability {
        extremum,
        value,
        lower,
        upper,
        policy,
        iterations,
        n_zero: zero.iter().filter(|&&z| z).count(),
        n_mec_states: q.n_mec_states,
        n_mecs: q.n_mecs,
        gap,
    })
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
    let n = mdp.n_states();
    let mut reach = target.to_vec();
    let mut stack: Vec<usize> = (0..n).filter(|&s| target[s]).collect();
    while let Some(t) = stack.pop() {
        for &r in &preds.rows[preds.ptr[t]..preds.ptr[t + 1]] {
            let s = mdp.row_state(r as usize);
            if !reach[s] {
                reach[s] = true;
                stack.push(s);
            }
        }
    }
    reach.iter().map(|&r| !r).collect()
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

    /// Σ_s' T(r, s') x(node(s')).
    fn row_value(&self, mdp: &Mdp, r: usize, x: &[f64]) -> f64 {
        let (t, p) = mdp.transitions(r);
        t.iter().zip(p).map(|(&t, &p)| p * x[self.node_of[t as usize] as usize]).sum()
    }

    /// Gauss–Seidel interval iteration on the undecided nodes, in order of their backward
    /// distance from the targets; returns (lower, upper, sweeps, final gap) per node.
    #[allow(clippy::type_complexity)]
    fn interval_iteration(
        &self,
        mdp: &Mdp,
        target: &[bool],
        zero: &[bool],
        extremum: Extremum,
        opts: &ReachOptions,
    ) -> Result<(Vec<f64>, Vec<f64>, usize, f64), ReachError> {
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
        let bellman = |k: usize, x: &[f64]| {
            let mut v = start;
            for &r in self.rows_of(k) {
                v = opt(v, self.row_value(mdp, r as usize, x));
            }
            v
        };
        let mut gap = order.iter().map(|&k| hi[k as usize] - lo[k as usize]).fold(0.0, f64::max);
        let mut iterations = 0;
        // Optimistic verification: tried when a sweep moves the lower bound by less than
        // this; halved after each failed attempt.
        let mut verify_below = 0.1 * opts.precision;
        let mut candidate = vec![0.0; self.n_nodes];
        let deadline = Deadline::after(opts.time_limit);
        while gap > want {
            if iterations >= opts.max_iters {
                return Err(ReachError::NotConverged {
                    what: extremum.symbol(),
                    iterations,
                    gap,
                    want,
                });
            }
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
                    let (t, p) = mdp.transitions(r as usize);
                    let (mut sl, mut sh) = (0.0, 0.0);
                    for (&t, &p) in t.iter().zip(p) {
                        let j = self.node_of[t as usize] as usize;
                        sl += p * lo[j];
                        sh += p * hi[j];
                    }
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
                // unique fixed point. Rounding in B(u) is allowed for (VERIFY_SLACK).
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
        Ok((lo, hi, iterations, gap))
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

    /// The attaining policy (see the module docs), one row per non-terminal state.
    #[allow(clippy::too_many_arguments)]
    fn policy(
        &self,
        mdp: &Mdp,
        preds: &Preds,
        mid: &[f64],
        maybe: &[bool],
        zero: &[bool],
        avoid_row: &[u32],
        extremum: Extremum,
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
                let v = self.row_value(mdp, r as usize, mid);
                if best == NONE || better(v, best_v) {
                    best = r;
                    best_v = v;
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
