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
use crate::linalg::kernels::nan_max;
use crate::system::StateSystem;
use mdp::Mdp;
use std::ops::Range;

/// How a nonlinear elimination solved its set ([`Newton::eliminate`]).
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub(crate) enum LocalSolve {
    /// By its local Newton steps.
    Newton,
    /// By the homotopy, where those ended short (stalled or crawled).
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
    /// `row_off[i]..row_off[i + 1]` of `q` and `pi`). Where those Newton steps end short
    /// of that (they stall, or crawl to their [`ELIM_MAX_ITERS`]) on a B of at most
    /// [`HOMOTOPY_MAX_STATES`] states, in a block larger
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
    /// (docs/results/solver-notes.md). Local Newton steps can also crawl into a ghost
    /// rather than stop at it: each accepted at a tiny step length, max_B |G| unchanged
    /// to three digits after all [`ELIM_MAX_ITERS`] of them (at N = 300, on 20 states
    /// of the fourth large block, 7.90·10⁻³ throughout). That is the same ghost, and the
    /// homotopy takes it too: that block's solve went from 31 steps to 17.
    pub(crate) fn eliminate(
        &self,
        bi: usize,
        r: &[f64],
        delta: &[f64],
        target: f64,
        v: &mut [f64],
        (row_off, q, pi): (&[usize], &mut [f64], &mut [f64]),
    ) -> Option<LocalSolve> {
        let set = Set::new(self.sys, bi, elimination_set(self.sys, bi, delta)?, row_off);
        let nb = set.len();
        let (row_ptr, col) = set.pattern(self.bell.mdp);
        let order = rcm_order(nb, &row_ptr, &col);
        if BandLu::cost(nb, &row_ptr, &col, &order) > ELIM_MAX_FLOPS {
            return None;
        }
        let mut lu = BandLu::new(nb, &row_ptr, &col, &order);
        let mut g = vec![0.0; nb];
        let first = self.set_residual(&set, r, v, (q, pi), &mut g);
        let pattern = (&row_ptr[..], &col[..]);
        let res = self.local_newton(&set, pattern, &mut lu, r, target, first, v, (q, pi), &mut g);
        // Only a solved B helps: a local solve that stalled leaves B's neighbours with
        // the residual and nothing gained (seen at larger θ, where it made things worse).
        let solved = |res: f64| res <= target.max(ELIM_ACCEPT * first);
        if solved(res) {
            return Some(LocalSolve::Newton);
        }
        // A block of at most HOMOTOPY_MAX_STATES states has the homotopy of the whole
        // block as its last resort (`Newton::run_block`), and keeps the path it had.
        let large = set.n_block > HOMOTOPY_MAX_STATES;
        let by_homotopy = large
            && res.is_finite()
            && nb <= HOMOTOPY_MAX_STATES
            && self.set_by_homotopy(&set, r, target, v, (q, pi), &mut g, solved);
        by_homotopy.then_some(LocalSolve::Homotopy)
    }

    /// G = Φ − V on B at `v` into `g` (Q and π of B's rows updated); max |G|.
    fn set_residual(
        &self,
        set: &Set<'_>,
        r: &[f64],
        v: &[f64],
        (q, pi): (&mut [f64], &mut [f64]),
        g: &mut [f64],
    ) -> f64 {
        let mut m: f64 = 0.0;
        for (k, gk) in g.iter_mut().enumerate() {
            let s = set.state(k);
            let rows = set.rows(k);
            *gk = self.bell.state_update_rows(r, v, s, &mut q[rows.clone()], &mut pi[rows]) - v[s];
            m = nan_max(m, gk.abs());
        }
        m
    }

    /// The local Newton steps of [`Newton::eliminate`] on B, from max_B |G| = `first`
    /// (G in `g`): the exact Jacobian (I − γP_w)_BB of the `pattern` (rows sorted, with
    /// their diagonals) factorised by `lu`, backtracking on max_B |G|, until it is at most
    /// `target` or [`ELIM_MAX_ITERS`] steps, or until there is no direction (the Jacobian
    /// singular, or no step length decreasing max_B |G|). Returns the residual reached.
    #[allow(clippy::too_many_arguments)]
    fn local_newton(
        &self,
        set: &Set<'_>,
        (row_ptr, col): (&[usize], &[u32]),
        lu: &mut BandLu,
        r: &[f64],
        target: f64,
        first: f64,
        v: &mut [f64],
        (q, pi): (&mut [f64], &mut [f64]),
        g: &mut [f64],
    ) -> f64 {
        let nb = set.len();
        let mut res = first;
        let (mut x, mut vb, mut vals) = (vec![0.0; nb], vec![0.0; nb], vec![0.0; col.len()]);
        for _ in 0..ELIM_MAX_ITERS {
            if res <= target || !res.is_finite() {
                break;
            }
            // (I − γP_w)_BB with w = π(1 + Q − Φ), Φ = G + V.
            vals.iter_mut().for_each(|e| *e = 0.0);
            for k in 0..nb {
                let s = set.state(k);
                let cols = &col[row_ptr[k]..row_ptr[k + 1]];
                let at = |l: u32| row_ptr[k] + cols.binary_search(&l).unwrap_or(0);
                vals[at(k as u32)] += 1.0;
                let phi = g[k] + v[s];
                let rows = set.rows(k);
                let (q, pi) = (&q[rows.clone()], &pi[rows]);
                let target = |t| set.target(k, t);
                self.bell.jacobian_row(s, (q, pi), phi, target, |l, a| vals[at(l)] -= a);
            }
            lu.clear();
            for (e, &a) in vals.iter().enumerate() {
                lu.add(e, a);
            }
            if lu.factorize().is_err() {
                return res;
            }
            for (k, &gk) in g.iter().enumerate() {
                x[lu.pos[k] as usize] = gk;
            }
            lu.solve(&mut x, false);
            for (k, b) in vb.iter_mut().enumerate() {
                *b = v[set.state(k)];
            }
            let mut moved = false;
            for t in halvings() {
                for (k, &b) in vb.iter().enumerate() {
                    v[set.state(k)] = b + t * x[lu.pos[k] as usize];
                }
                let res2 = self.set_residual(set, r, v, (q, pi), g);
                if sufficient_decrease(res, res2, t) {
                    res = res2;
                    moved = true;
                    break;
                }
            }
            if !moved {
                for (k, &b) in vb.iter().enumerate() {
                    v[set.state(k)] = b;
                }
                self.set_residual(set, r, v, (q, pi), g);
                return res;
            }
        }
        res
    }

    /// B's equations solved by the probability-one homotopy, from B's current V
    /// ([`Newton::homotopy_on`]), where the local Newton steps stalled or crawled at a
    /// positive minimum of max_B |G|: a ghost of a fixed point of B's equations, the rest held.
    /// The curve passes it, to a zero of G_B in the box Φ maps into itself. Whether that
    /// zero counts as `solved`; otherwise V on B is as it was. Q and π of B's rows are
    /// those at V either way (the curve leaves them at its last point).
    #[allow(clippy::too_many_arguments)]
    fn set_by_homotopy(
        &self,
        set: &Set<'_>,
        r: &[f64],
        target: f64,
        v: &mut [f64],
        (q, pi): (&mut [f64], &mut [f64]),
        g: &mut [f64],
        solved: impl Fn(f64) -> bool,
    ) -> bool {
        let states: Vec<usize> = (0..set.len()).map(|k| set.state(k)).collect();
        let before: Vec<f64> = states.iter().map(|&s| v[s]).collect();
        let in_b = |k: usize, t: usize| set.target(k, t);
        let rows = |k: usize| set.rows(k);
        let (zero, _) = self.homotopy_on(
            r,
            &states,
            in_b,
            (rows, &mut *q, &mut *pi),
            v,
            target,
            Start::Current,
        );
        if let Some(x) = &zero {
            for (k, &s) in states.iter().enumerate() {
                v[s] = x[k];
            }
        }
        let res = self.set_residual(set, r, v, (&mut *q, &mut *pi), g);
        if zero.is_none() {
            return false;
        }
        if solved(res) {
            return true;
        }
        for (k, &s) in states.iter().enumerate() {
            v[s] = before[k];
        }
        self.set_residual(set, r, v, (q, pi), g);
        false
    }
}

/// The set B of an elimination on one block: its states (block-local, sorted), the index
/// in B of each of the block's states, and where the rows' Q and π of each block state
/// are (`row_off`: the i-th state's at `row_off[i]..row_off[i + 1]`).
struct Set<'s> {
    sys: &'s StateSystem,
    start: usize,
    n_block: usize,
    members: Vec<usize>,
    /// Per block-local state, its index in B, or [`Set::OUT`].
    local: Vec<u32>,
    row_off: &'s [usize],
}

impl<'s> Set<'s> {
    const OUT: u32 = u32::MAX;

    fn new(sys: &'s StateSystem, bi: usize, members: Vec<usize>, row_off: &'s [usize]) -> Self {
        let range = sys.block_range(bi);
        let mut local = vec![Self::OUT; range.len()];
        for (k, &i) in members.iter().enumerate() {
            local[i] = k as u32;
        }
        Set { sys, start: range.start, n_block: range.len(), members, local, row_off }
    }

    fn len(&self) -> usize {
        self.members.len()
    }

    /// The MDP state of B's k-th member.
    fn state(&self, k: usize) -> usize {
        self.sys.state(self.start + self.members[k])
    }

    /// The rows of B's k-th member in the block's Q and π.
    fn rows(&self, k: usize) -> Range<usize> {
        let i = self.members[k];
        self.row_off[i]..self.row_off[i + 1]
    }

    /// B's index of the target of MDP transition `t` out of the k-th member's rows, where
    /// it is in B.
    fn target(&self, k: usize, t: usize) -> Option<u32> {
        let in_block = |c: usize| c.checked_sub(self.start).filter(|&i| i < self.n_block);
        self.sys
            .transition_target(self.start + self.members[k], t)
            .and_then(in_block)
            .map(|j| self.local[j])
            .filter(|&l| l != Self::OUT)
    }

    /// The pattern of (I − γP)_BB: compressed rows, each sorted, with its diagonal.
    fn pattern(&self, mdp: &Mdp) -> (Vec<usize>, Vec<u32>) {
        let trans_ptr = mdp.row_ptr();
        let (mut row_ptr, mut col, mut cols) = (vec![0usize], Vec::<u32>::new(), Vec::new());
        for k in 0..self.len() {
            cols.clear();
            cols.push(k as u32);
            for row in mdp.rows(self.state(k)) {
                cols.extend((trans_ptr[row]..trans_ptr[row + 1]).filter_map(|t| self.target(k, t)));
            }
            cols.sort_unstable();
            cols.dedup();
            col.extend_from_slice(&cols);
            row_ptr.push(col.len());
        }
        (row_ptr, col)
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
    let dmax = crate::linalg::kernels::norm_inf(delta);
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
