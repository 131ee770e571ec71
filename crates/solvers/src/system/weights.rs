//! The values of a system: P_x from per-row weights x, P_x' for the preconditioners,
//! the factorisation of the blocks, and the Gauss–Seidel sweeps of one block.

use super::{StateSystem, TransSlots};
use crate::SolverError;
use crate::linalg::kernels::nan_max;
use mdp::Mdp;
use std::ops::Range;

/// How per-row weights x are indexed.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub(crate) enum RowIndex {
    /// By MDP row.
    Mdp,
    /// By the rows of the active indices worked on, in order: `x[k]` for the k-th row of
    /// their states (the Newton steps of the Q solve on one block hold the weights of its
    /// rows alone, not a vector over all rows).
    Range,
}

impl StateSystem {
    /// P_x for per-row weights `x` (indexed by `index`) into `out` (same pattern as
    /// `self.p`) on the rows of the active indices `range`; whether x ≥ 0 there.
    fn assemble(
        &self,
        mdp: &Mdp,
        (x, index): (&[f64], RowIndex),
        out: &mut [f64],
        range: Range<usize>,
    ) -> bool {
        out[self.row_ptr[range.start]..self.row_ptr[range.end]].iter_mut().for_each(|v| *v = 0.0);
        // The representation chosen once, outside the loop over transitions.
        match &*self.trans_slot {
            TransSlots::Offset(off) => self.assemble_by(mdp, (x, index), out, range, |row, t| {
                TransSlots::by_offset(off, row, t)
            }),
            TransSlots::Slot(slot) => {
                self.assemble_by(mdp, (x, index), out, range, |_, t| TransSlots::by_slot(slot, t))
            }
        }
    }

    /// [`StateSystem::assemble`] with `slot_of(start of the source's row, transition)`.
    fn assemble_by(
        &self,
        mdp: &Mdp,
        (x, index): (&[f64], RowIndex),
        out: &mut [f64],
        range: Range<usize>,
        slot_of: impl Fn(usize, usize) -> Option<usize>,
    ) -> bool {
        let mut nonneg = true;
        let row_ptr = mdp.row_ptr();
        let probs = mdp.probs();
        let mut k = 0;
        for p in range {
            let (s, start) = (self.state_of[p] as usize, self.row_ptr[p]);
            for r in mdp.rows(s) {
                let xr = match index {
                    RowIndex::Mdp => x[r],
                    RowIndex::Range => x[k],
                };
                k += 1;
                if xr < 0.0 {
                    nonneg = false;
                }
                for t in row_ptr[r]..row_ptr[r + 1] {
                    if let Some(slot) = slot_of(start, t) {
                        out[slot] += xr * probs[t];
                    }
                }
            }
        }
        nonneg
    }

    /// Sets P_x from per-row weights `x` and factorises the direct blocks.
    pub(crate) fn set_weights(&mut self, mdp: &Mdp, x: &[f64]) -> Result<(), SolverError> {
        self.set_weights_preconditioned(mdp, x, None)
    }

    /// As [`StateSystem::set_weights`], with the ILU(0) preconditioners of the iterative
    /// blocks made from other weights `x_prec` when given: for a signed x (Newton's
    /// Jacobian, the exact derivative) a nonnegative x_prec close to it makes I − αP_x'
    /// an M-matrix, whose ILU(0) is stable and makes a good preconditioner for GMRES on
    /// I − αP_x (the ILU(0) of the signed matrix itself was seen to be useless on the
    /// generated grids from N = 100). Direct blocks are factorised exactly from x.
    pub(crate) fn set_weights_preconditioned(
        &mut self,
        mdp: &Mdp,
        x: &[f64],
        x_prec: Option<&[f64]>,
    ) -> Result<(), SolverError> {
        self.set_weights_indexed(mdp, x, x_prec, RowIndex::Mdp)
    }

    /// As [`StateSystem::set_weights_preconditioned`], the weights indexed by `index`
    /// (with [`RowIndex::Range`]: by the rows of all active states in order).
    pub(crate) fn set_weights_indexed(
        &mut self,
        mdp: &Mdp,
        x: &[f64],
        x_prec: Option<&[f64]>,
        index: RowIndex,
    ) -> Result<(), SolverError> {
        let prec_wanted = !self.all_exact();
        self.load_weights(mdp, (x, x_prec.filter(|_| prec_wanted)), index, 0..self.n());
        for bi in 0..self.blocks.len() {
            self.factor_block(bi, false)?;
        }
        Ok(())
    }

    /// As [`StateSystem::set_weights_preconditioned`] for the rows of block `bi` only, which
    /// is factorised; for a nonlinear solve block by block (Q, where the blocks below are
    /// already final). The weights are those of the block's rows alone
    /// ([`RowIndex::Range`]). The other blocks keep their values, so a whole-system solve
    /// needs [`StateSystem::set_weights`] again.
    pub(crate) fn set_block_weights(
        &mut self,
        bi: usize,
        mdp: &Mdp,
        x: &[f64],
        x_prec: Option<&[f64]>,
    ) -> Result<(), SolverError> {
        let iterative = !self.blocks[bi].solver.is_exact();
        let range = self.blocks[bi].range.clone();
        self.load_weights(mdp, (x, x_prec.filter(|_| iterative)), RowIndex::Range, range);
        self.factor_block(bi, false)
    }

    /// As [`StateSystem::set_block_weights`], but an iterative block keeps the ILU(0)
    /// factors of its last refresh as its preconditioner (a direct block is factorised as
    /// usual): for a Newton step after an undamped one, where the iterate, and with it
    /// the M-matrix the factors come from, moved little. The ILU(0), the preconditioner's
    /// weights and their copy are a noticeable part of a step on a large block; keeping
    /// them made the warm Q solve on the generated grids faster and the cold one no
    /// slower.
    pub(crate) fn set_block_weights_keeping_preconditioner(
        &mut self,
        bi: usize,
        mdp: &Mdp,
        x: &[f64],
    ) -> Result<(), SolverError> {
        self.load_p(mdp, (x, RowIndex::Range), self.blocks[bi].range.clone());
        self.factor_block(bi, true)
    }

    /// P_x (and P_x' for the preconditioners, when `x_prec` is given) on the rows of the
    /// active indices `range`, the weights indexed by `index`; records whether x ≥ 0
    /// there.
    fn load_weights(
        &mut self,
        mdp: &Mdp,
        (x, x_prec): (&[f64], Option<&[f64]>),
        index: RowIndex,
        range: Range<usize>,
    ) {
        self.load_p(mdp, (x, index), range.clone());
        self.prec_set = false;
        if let Some(xp) = x_prec {
            let mut pp = std::mem::take(&mut self.p_prec);
            pp.resize(self.p.len(), 0.0);
            self.assemble(mdp, (xp, index), &mut pp, range);
            self.p_prec = pp;
            self.prec_set = true;
        }
    }

    /// P_x on the rows of the active indices `range` (P_x' left as it is); records whether
    /// x ≥ 0 there.
    fn load_p(&mut self, mdp: &Mdp, x: (&[f64], RowIndex), range: Range<usize>) {
        let mut p = std::mem::take(&mut self.p);
        if p.is_empty() {
            // Given back by [`StateSystem::release_values`]: only a load of every row
            // makes the values whole again.
            debug_assert_eq!(range, 0..self.n(), "P_x given back: set the weights of all rows");
            p.resize(self.col.len(), 0.0);
        }
        self.nonneg = self.assemble(mdp, x, &mut p, range.clone());
        self.p = p;
        self.load_diagonal(mdp, x, range);
    }

    /// The diagonal of I − αP_x on the rows of the active indices `range`, from P_x and
    /// the weights `x` (indexed by `index`): 1 − αP_x(s, s), except where α = 1 and the
    /// weights of s are nonnegative (a policy: the ȳ system and its derivatives), where it
    /// is the probability of leaving s,
    ///
    /// ```text
    ///   1 − P_x(s, s) = Σ_a x(s, a) Σ_{s' ≠ s} T(s, a, s'),
    /// ```
    ///
    /// summed from the exits (the device of Grassmann, Taksar and Heyman, 1985): with a
    /// self-loop that rounds to 1 beside exits of 1e-20, the subtraction gives 0 (or the
    /// rounding of the row's sum) and makes a regular system singular in floating point,
    /// where the sum of positive exits keeps every digit. There the probability of
    /// leaving the state's block (for a lower block or a state outside the system) is
    /// kept too, for the band blocks' elimination ([`crate::linalg::band::BandLu::factorize_gth`]);
    /// NaN elsewhere (a discounted system holds none). The rows are read as summing to 1
    /// (the model's rows do within [`mdp::ROW_SUM_TOL`], a policy's within
    /// [`mdp::POLICY_SUM_TOL`]).
    fn load_diagonal(&mut self, mdp: &Mdp, (x, index): (&[f64], RowIndex), range: Range<usize>) {
        if self.alpha != 1.0 {
            // A discounted system (Q, dQ/dθ): no policy's chain, no exits to sum.
            for i in range {
                self.a_diag[i] = 1.0 - self.alpha * self.p[self.diag[i]];
            }
            return;
        }
        let (row_ptr, cols, probs) = (mdp.row_ptr(), mdp.cols(), mdp.probs());
        let mut k = 0;
        let mut bi = self.blocks.partition_point(|b| b.range.end <= range.start);
        for i in range {
            while bi < self.blocks.len() && self.blocks[bi].range.end <= i {
                bi += 1;
            }
            // Before the blocks are made (never solved with), the whole system is one.
            let block = self.blocks.get(bi).map_or(0..self.n(), |b| b.range.clone());
            let s = self.state_of[i] as usize;
            let rows = mdp.rows(s);
            let first = k;
            k += rows.len();
            let xs = |j: usize, r: usize| match index {
                RowIndex::Mdp => x[r],
                RowIndex::Range => x[first + j],
            };
            let policy = rows.clone().enumerate().all(|(j, r)| xs(j, r) >= 0.0);
            if !policy {
                self.a_diag[i] = 1.0 - self.alpha * self.p[self.diag[i]];
                self.a_out[i] = f64::NAN;
                continue;
            }
            let (mut exits, mut out) = (0.0, 0.0);
            let start = self.row_ptr[i];
            for (j, r) in rows.enumerate() {
                let (mut e, mut o) = (0.0, 0.0);
                for t in row_ptr[r]..row_ptr[r + 1] {
                    if cols[t] as usize == s {
                        continue;
                    }
                    e += probs[t];
                    let inside = self
                        .trans_slot
                        .slot(start, t)
                        .is_some_and(|slot| block.contains(&(self.col[slot] as usize)));
                    if !inside {
                        o += probs[t];
                    }
                }
                exits += xs(j, r) * e;
                out += xs(j, r) * o;
            }
            self.a_diag[i] = exits;
            self.a_out[i] = out;
        }
    }

    /// Sets P_x on the rows of block `bi` from the weights `x` of its rows alone
    /// ([`RowIndex::Range`]; no factorisation) and
    /// approximates the solution of the diagonal block alone, (I − αP_x)_bb z_b = b_b, by
    /// Gauss–Seidel sweeps in the block's order, in place on the block's entries of `z`,
    /// from z_b = b_b; stops once a sweep changes no entry by more than `tol`·‖z_b‖∞.
    /// Returns whether that happened within `max_sweeps` sweeps; where not, `z` holds
    /// the right-hand side again. The block's factors (if any) are left as they were,
    /// and no longer match P_x.
    pub(crate) fn sweep_diagonal_block(
        &mut self,
        bi: usize,
        mdp: &Mdp,
        x: &[f64],
        z: &mut [f64],
        tol: f64,
        max_sweeps: usize,
    ) -> bool {
        let range = self.blocks[bi].range.clone();
        self.load_p(mdp, (x, RowIndex::Range), range.clone());
        let b0 = range.start;
        let alpha = self.alpha;
        let (row_ptr, col, p) = (&self.row_ptr, &self.col, &self.p);
        let b = z[range.clone()].to_vec();
        let inv_diag: Vec<f64> = range.clone().map(|i| 1.0 / self.a_diag[i]).collect();
        let zb = &mut z[range.clone()];
        for _ in 0..max_sweeps {
            let (mut change, mut size): (f64, f64) = (0.0, 0.0);
            for i in range.clone() {
                let mut acc = b[i - b0];
                for e in row_ptr[i]..row_ptr[i + 1] {
                    let j = col[e] as usize;
                    if j >= b0 && j != i {
                        acc += alpha * p[e] * zb[j - b0];
                    }
                }
                let new = acc * inv_diag[i - b0];
                change = nan_max(change, (new - zb[i - b0]).abs());
                size = nan_max(size, new.abs());
                zb[i - b0] = new;
            }
            if !(change.is_finite() && size.is_finite()) {
                break;
            }
            if change <= tol * size {
                return true;
            }
        }
        zb.copy_from_slice(&b);
        false
    }

    /// Factorises block `bi` from the current values (an iterative block is refreshed on
    /// its next solve; with `keep`, it keeps its ILU factors).
    fn factor_block(&mut self, bi: usize, keep: bool) -> Result<(), SolverError> {
        let mut blocks = std::mem::take(&mut self.blocks);
        let ctx = self.context(blocks[bi].range.clone());
        let out = blocks[bi].solver.factor(&ctx, keep);
        self.blocks = blocks;
        if out? {
            self.stats.n_factorizations += 1;
        }
        Ok(())
    }
}
