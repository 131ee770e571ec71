//! Nonlinear elimination for the Newton stepper: after a rejected full Newton step on a
//! block, the states that step moves most (and a ring of neighbours) are solved for
//! alone, the rest of the block held.
//!
//! ## Reference
//! J. Lanzkron, D. J. Rose and J. T. Wilkes, "An analysis of approximate nonlinear
//! elimination", SIAM J. Sci. Comput. 17(2), 1996; X.-C. Cai and D. E. Keyes,
//! "Nonlinearly preconditioned inexact Newton algorithms", SIAM J. Sci. Comput. 24(1),
//! 2002.

use super::homotopy::Start;
use super::line_search::{halvings, sufficient_decrease};
use super::newton::Newton;
use super::tuning::*;
use crate::linalg::band::{BandLu, rcm_order};
use crate::system::StateSystem;

/// How a nonlinear elimination solved its set ([`Newton::eliminate`]).
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub(crate) enum LocalSolve {
    /// By its local Newton steps.
    Newton,
    /// By the homotopy, where those stalled.
    Homotopy,
}

impl Newton<'_, '_> {
    /// Nonlinear elimination (Lanzkron, Rose and Wilkes 1996; Cai and Keyes 2002) after a
    /// rejected full Newton step δ (block-local) on block `bi`: the set B of the block's
    /// states where |δ| > [`ELIM_FRACTION`]·‖δ‖∞, with one ring of neighbours (the
    /// states of the block that B's rows reach, and those whose rows reach B), is solved
    /// for alone, G_B(V_B; V elsewhere held) = 0, by Newton steps with the exact Jacobian
    /// (I − γP_w) restricted to B (a band LU after reverse Cuthill–McKee) and
    /// backtracking on max_B |G|, until max_B |G| ≤ `target`. V, Q and π change on B
    /// only; Q and π are those of the block's rows (`rows`: the rows of its i-th state at
    /// `row_off[i]..row_off[i + 1]` of `q` and `pi`). Where those Newton steps stall
    /// short of that on a B of at most [`HOMOTOPY_MAX_STATES`] states, in a block larger
    /// than that (a smaller block has the homotopy of the whole block as its last
    /// resort), B's equations are solved by the probability-one homotopy instead
    /// ([`Newton::homotopy_on`]). Returns how B was solved (to `target`, or to
    /// [`ELIM_ACCEPT`] times its starting residual), `None` where it was not.
    ///
    /// Why: on the generated grids a rejected Newton step is local. At N = 300 the step
    /// that failed at ‖G‖∞ ≈ 6.7·10⁻⁴·‖V‖∞ moved about a hundred neighbouring states by
    /// up to 0.65 against a mean of 5·10⁻⁴: a near-singular mode of the Jacobian, where
    /// a small residual hides a large error. Quasi-Newton steps then contract at only
    /// about 0.85 per step (15 to 25 of them a block). Solved for alone, B moves to about
    /// where Newton pointed; the block's residual rises on B's neighbours, and a quasi-
    /// Newton step or two and undamped Newton steps finish it (30 → 15 steps on the
    /// first such block). The ring matters: without it the local solves of two of the
    /// three blocks stalled.
    ///
    /// Why the homotopy: a stalled local solve is a ghost of a fixed point of B's
    /// equations, a positive local minimum of max_B |G| where the Jacobian is singular,
    /// and the block's Newton steps pointed into it. At N = 500 the last 225 000-state
    /// block met one on 15 states (local Newton 2.0·10⁻³ → 1.96·10⁻³); its Newton steps
    /// were damped from 10⁻⁴ on, its quasi-Newton steps circled between 2·10⁻⁵ and
    /// 7·10⁻⁵ without converging, and the Q solve needed 68 steps on the whole system
    /// (17 s). The homotopy on those 15 states (89 steps) solves the block in 19 steps
    /// (docs/results/solver-notes.md).
    pub(crate) fn eliminate(
        &self,
        bi: usize,
        r: &[f64],
        delta: &[f64],
        target: f64,
        v: &mut [f64],
        (row_off, q, pi): (&[usize], &mut [f64], &mut [f64]),
    ) -> Option<LocalSolve> {
        const OUT: u32 = u32::MAX;
        let (mdp, sys) = (self.bell.mdp, &*self.sys);
        let trans_ptr = mdp.row_ptr();
        let range = sys.block_range(bi);
        let (start, n_block) = (range.start, range.len());
        let members = elimination_set(sys, bi, delta)?;
        let nb = members.len();
        let in_block = |c: usize| c.checked_sub(start).filter(|&i| i < n_block);
        let mut local = vec![OUT; n_block];
        for (k, &i) in members.iter().enumerate() {
            local[i] = k as u32;
        }
        // The local index of the target of MDP transition t from active index p, where
        // it is in B.
        let target_in_b = |p: usize, t: usize| {
            sys.transition_target(p, t).and_then(in_block).map(|j| local[j]).filter(|&l| l != OUT)
        };
        // The pattern of (I − γP)_BB, each row sorted, with its diagonal.
        let (mut row_ptr, mut col, mut cols) = (vec![0usize], Vec::<u32>::new(), Vec::new());
        for (k, &i) in members.iter().enumerate() {
            cols.clear();
            cols.push(k as u32);
            for row in mdp.rows(sys.state(start + i)) {
                cols.extend(
                    (trans_ptr[row]..trans_ptr[row + 1]).filter_map(|t| target_in_b(start + i, t)),
                );
            }
            cols.sort_unstable();
            cols.dedup();
            col.extend_from_slice(&cols);
            row_ptr.push(col.len());
        }
        let order = rcm_order(nb, &row_ptr, &col);
        if BandLu::cost(nb, &row_ptr, &col, &order) > ELIM_MAX_FLOPS {
            return None;
        }
        let mut lu = BandLu::new(nb, &row_ptr, &col, &order);
        // G = Φ − V on B at the current V (Q and π of B's rows updated); max |G|.
        let local_residual = |v: &[f64], q: &mut [f64], pi: &mut [f64], g: &mut [f64]| {
            let mut m: f64 = 0.0;
            for (k, &i) in members.iter().enumerate() {
                let s = sys.state(start + i);
                let rows = row_off[i]..row_off[i + 1];
                g[k] = self.bell.state_update_rows(r, v, s, &mut q[rows.clone()], &mut pi[rows])
                    - v[s];
                m = m.max(g[k].abs());
            }
            m
        };
        let mut g = vec![0.0; nb];
        let first = local_residual(v, q, pi, &mut g);
        let mut res = first;
        let (mut x, mut vb, mut vals) = (vec![0.0; nb], vec![0.0; nb], vec![0.0; col.len()]);
        // Whether the local Newton steps stopped for want of a direction (the Jacobian
        // singular, or no step length decreasing max_B |G|) rather than at the limit.
        let mut stalled = false;
        for _ in 0..ELIM_MAX_ITERS {
            if res <= target || !res.is_finite() {
                break;
            }
            // (I − γP_w)_BB with w = π(1 + Q − Φ), Φ = G + V.
            vals.iter_mut().for_each(|e| *e = 0.0);
            for (k, &i) in members.iter().enumerate() {
                let s = sys.state(start + i);
                let cols = &col[row_ptr[k]..row_ptr[k + 1]];
                let at = |l: u32| row_ptr[k] + cols.binary_search(&l).unwrap_or(0);
                vals[at(k as u32)] += 1.0;
                let phi = g[k] + v[s];
                let target = |t| target_in_b(start + i, t);
                let rows = row_off[i]..row_off[i + 1];
                let (q, pi) = (&q[rows.clone()], &pi[rows]);
                self.bell.jacobian_row(s, (q, pi), phi, target, |l, a| vals[at(l)] -= a);
            }
            lu.clear();
            for (e, &a) in vals.iter().enumerate() {
                lu.add(e, a);
            }
            if lu.factorize().is_err() {
                stalled = true;
                break;
            }
            for (k, &gk) in g.iter().enumerate() {
                x[lu.pos[k] as usize] = gk;
            }
            lu.solve(&mut x, false);
            for (k, &i) in members.iter().enumerate() {
                vb[k] = v[sys.state(start + i)];
            }
            let mut moved = false;
            for t in halvings() {
                for (k, &i) in members.iter().enumerate() {
                    v[sys.state(start + i)] = vb[k] + t * x[lu.pos[k] as usize];
                }
                let res2 = local_residual(v, q, pi, &mut g);
                if sufficient_decrease(res, res2, t) {
                    res = res2;
                    moved = true;
                    break;
                }
            }
            if !moved {
                for (k, &i) in members.iter().enumerate() {
                    v[sys.state(start + i)] = vb[k];
                }
                local_residual(v, q, pi, &mut g);
                stalled = true;
                break;
            }
        }
        // Only a solved B helps: a local solve that stalled leaves B's neighbours with
        // the residual and nothing gained (seen at larger θ, where it made things worse).
        let solved = |res: f64| res <= target.max(ELIM_ACCEPT * first);
        // A block of at most HOMOTOPY_MAX_STATES states has the homotopy of the whole
        // block as its last resort (`Newton::run_block`), and keeps the path it had.
        let large = n_block > HOMOTOPY_MAX_STATES;
        if stalled && large && !solved(res) && res.is_finite() && nb <= HOMOTOPY_MAX_STATES {
            // The local Newton steps stalled at a positive minimum of max_B |G|: a ghost
            // of a fixed point of B's equations, the rest held. The probability-one
            // homotopy passes it, to a zero of G_B in the box Φ maps into itself.
            let states: Vec<usize> = members.iter().map(|&i| sys.state(start + i)).collect();
            let in_b = |k: usize, t: usize| target_in_b(start + members[k], t);
            let rows = |k: usize| row_off[members[k]]..row_off[members[k] + 1];
            let before: Vec<f64> = states.iter().map(|&s| v[s]).collect();
            let (zero, _) =
                self.homotopy_on(r, &states, in_b, (rows, q, pi), v, target, Start::Current);
            if let Some(x) = &zero {
                for (k, &s) in states.iter().enumerate() {
                    v[s] = x[k];
                }
            }
            // Q and π of B's rows at V again (the curve left them at its last point).
            res = local_residual(v, q, pi, &mut g);
            if zero.is_some() {
                if solved(res) {
                    return Some(LocalSolve::Homotopy);
                }
                for (k, &s) in states.iter().enumerate() {
                    v[s] = before[k];
                }
                res = local_residual(v, q, pi, &mut g);
            }
        }
        solved(res).then_some(LocalSolve::Newton)
    }
}

/// The set B of a nonlinear elimination on block `bi` after the rejected step δ
/// (block-local): the states where |δ| > [`ELIM_FRACTION`]·‖δ‖∞ and one ring of
/// neighbours (the states of the block that their rows reach, and those whose rows reach
/// them), block-local and sorted; `None` where δ is zero or not finite, or B has more than
/// [`ELIM_MAX_STATES`] states or a quarter of the block (a step spread over the block is
/// not local, and quasi-Newton steps deal with it).
fn elimination_set(sys: &StateSystem, bi: usize, delta: &[f64]) -> Option<Vec<usize>> {
    let range = sys.block_range(bi);
    let (start, n_block) = (range.start, range.len());
    let dmax = delta.iter().fold(0.0f64, |m, d| m.max(d.abs()));
    if !dmax.is_finite() || dmax == 0.0 {
        return None;
    }
    // 1 for the core of B, 2 for its ring, 0 elsewhere (block-local).
    let mut mark = vec![0u8; n_block];
    for (m, d) in mark.iter_mut().zip(delta) {
        if d.abs() > ELIM_FRACTION * dmax {
            *m = 1;
        }
    }
    let in_block = |c: usize| c.checked_sub(start).filter(|&i| i < n_block);
    for i in 0..n_block {
        if mark[i] == 0
            && sys
                .row_cols(start + i)
                .iter()
                .any(|&c| in_block(c as usize).is_some_and(|j| mark[j] == 1))
        {
            mark[i] = 2;
        }
    }
    for i in 0..n_block {
        if mark[i] == 1 {
            for &c in sys.row_cols(start + i) {
                if let Some(j) = in_block(c as usize).filter(|&j| mark[j] == 0) {
                    mark[j] = 2;
                }
            }
        }
    }
    let members: Vec<usize> = (0..n_block).filter(|&i| mark[i] != 0).collect();
    let nb = members.len();
    (nb <= ELIM_MAX_STATES && 4 * nb <= n_block).then_some(members)
}
