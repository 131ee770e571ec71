//! Interval iteration on the quotient (`reach`'s module docs): Gauss–Seidel sweeps of
//! both bounds, nearest the targets first, with the optimistic upper-bound step.

use super::{Bounds, Extremum, Quotient, ReachError, ReachOptions, VERIFY_SLACK};
use crate::budget::Deadline;
use crate::linalg::kernels::nan_max;
use mdp::Mdp;

impl Quotient {
    /// Gauss–Seidel interval iteration on the undecided nodes, in order of their backward
    /// distance from the targets, for at most `max_sweeps` sweeps; the bounds per node
    /// when they have met or the sweeps are spent, an error past the time limit.
    pub(super) fn interval_iteration(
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
        let mut gap = order.iter().map(|&k| hi[k as usize] - lo[k as usize]).fold(0.0, nan_max);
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
                    gap = order.iter().map(|&k| hi[k as usize] - lo[k as usize]).fold(0.0, nan_max);
                } else {
                    verify_below *= 0.5;
                }
            }
        }
        Ok(Bounds { lo, hi, iterations, gap })
    }

    /// The undecided nodes, nearest the targets first (backward breadth-first search over
    /// the nodes' rows), then any the search did not reach.
    pub(super) fn sweep_order(&self, mdp: &Mdp, target: &[bool], fixed: &[bool]) -> Vec<u32> {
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
}
