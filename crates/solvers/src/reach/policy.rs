//! Policies on the quotient: the attaining policy (greedy for the values, an attractor
//! inside each MEC), policy iteration with each policy's value solved, and the
//! certificate that rounding hides no improvement worth more than ε.

use super::{
    Extremum, NONE, POLICY_ITERATION_MAX_STEPS, PiFailure, Preds, Quotient, ReachOptions, TIE,
    VERIFY_SLACK,
};
use crate::linalg::kernels::{max_abs_diff, nan_max};
use mdp::Mdp;

impl Quotient {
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
    pub(super) fn policy_iteration(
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
        let mut settled = None;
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
                settled = Some((x, pi));
                break;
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
            moved = max_abs_diff(&next, &x);
            x = next;
            let size = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            if moved <= VERIFY_SLACK * size && last.is_some() {
                // Only rounding moved: the greedy choice between rows of one value.
                settled = Some((x, pi));
                break;
            }
            last = Some(pi);
        }
        if let Some(found) = settled {
            return self.certify(
                mdp,
                (preds, &mut ev, extremum),
                sets,
                found,
                (opts.precision, certified),
            );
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
    pub(super) fn certify(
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
            let tau = moves.iter().copied().fold(0.0, nan_max);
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

    /// The attaining policy (see the module docs), one row per non-terminal state; the
    /// rows of `keep` where no other is better beyond rounding, and at a node only rows
    /// that `allowed` lets through, where given.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn policy(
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
    pub(super) fn attract(
        &self,
        mdp: &Mdp,
        preds: &Preds,
        members: &[u32],
        exit: u32,
        choice: &mut [u32],
    ) {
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
