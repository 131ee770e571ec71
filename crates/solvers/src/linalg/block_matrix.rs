//! One iterative diagonal block of a system matrix A = I − αP: its own compressed-row
//! copy in level order (which the products read), its ILU(k) factors with the
//! fixed-width views of them that the triangular sweeps read ([`super::ilu`]), refreshed from the system's current P.
//!
//! ```text
//!   block-local CSR (columns sorted, diagonal explicit)
//!   row i: col[row_ptr[i]..row_ptr[i+1]]   a = A values   lu = L̃ (below diag) + Ũ (rest)
//! ```

use super::ellpack::{EntryRows, Rows};
use super::ilu::{self, FILL};
use super::kernels::{Stop, norm_inf};
use std::ops::Range;

/// What of a [`BlockMatrix`] no longer matches the current P.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
enum Stale {
    Nothing,
    /// A, but not the ILU(0) factors, which serve as the preconditioner of a nearby matrix.
    Matrix,
    All,
}

/// A diagonal block of A = I − αP as its own compressed-row matrix, with its ILU(0)
/// factors. The pattern is made once; [`BlockMatrix::refresh`] copies the current values
/// of P and refactorises.
///
/// The unknowns are held in *level order*, not in the block's own order: level(i) is
/// one more than the largest level of the neighbours j < i of i in the symmetrised
/// pattern, and the rows are sorted by (level, index). Every pair of coupled unknowns
/// keeps its relative order, so L̃ and Ũ are those of the block's own order (the same
/// elimination, up to the order of independent additions), but the rows of one level
/// do not depend on each other in the triangular sweeps: the processor overlaps them,
/// where in grid order each row waited for the one before (on a grid the levels are
/// anti-diagonals). With the fixed-width [`Rows`] this made the triangular solves on the
/// generated grids' large blocks much faster and the products a little (the product's
/// numbering keeps less locality than a grid's). Vectors given to
/// [`BlockMatrix::apply`], [`BlockMatrix::precondition`] and the solvers are in level
/// order: [`BlockMatrix::to_level_order`] and [`BlockMatrix::to_block_order`] convert.
pub(crate) struct BlockMatrix {
    pub(super) n: usize,
    /// Level position → block-local index.
    order: Vec<u32>,
    row_ptr: Vec<usize>,
    col: Vec<u32>,
    /// For each entry, its slot in the global CSR of P.
    src: Vec<u32>,
    pub(super) diag: Vec<usize>,
    /// The updates of the ILU(0) elimination: those of entry e are
    /// `upd[upd_ptr[e]..upd_ptr[e + 1]]`, as (slot updated, slot of row k used).
    upd_ptr: Vec<u32>,
    upd: Vec<(u32, u32)>,
    /// Values of A, and a last slot that stays 0 (copied into `lu`'s).
    pub(super) a: Vec<f64>,
    /// ILU(0) factors: L̃ strictly below the diagonal (unit diagonal implied), Ũ on and
    /// above; the last slot stays 0.
    lu: Vec<f64>,
    /// 1 / Ũ_ii: the triangular solves multiply (a division on their dependency chain
    /// costs several times a multiplication).
    inv_diag: Vec<f64>,
    /// The fixed-width views of the factors L̃ and Ũ by rows, for the sweeps with A and
    /// with Aᵀ, made by the first [`BlockMatrix::prepare`].
    pub(super) views: Option<Views>,
    /// What no longer matches the current P ([`BlockMatrix::mark_stale`],
    /// [`BlockMatrix::update`]).
    stale: Stale,
    /// Whether the views of the factors match `lu` ([`BlockMatrix::prepare`]).
    lu_loaded: bool,
    /// ‖A‖∞ and ‖Aᵀ‖∞ (largest absolute row and column sums), for [`Stop::Backward`],
    /// once computed.
    norm: [Option<f64>; 2],
}

impl BlockMatrix {
    /// The pattern of the block `range` of the global CSR (`row_ptr`, `col`; diagonal
    /// entries explicit, columns sorted), with the fill of ILU(`fill`): 0 keeps the
    /// pattern of A; k > 0 adds the entries of level of fill at most k (Saad §10.3.3: an
    /// entry of A has level 0, and eliminating with row k gives entry (i, j) the level
    /// lev(i, k) + lev(k, j) + 1), computed in the level order below. A holds explicit
    /// zeros there (its products and norms are unchanged, at the cost of the zeros).
    pub(crate) fn new(range: Range<usize>, row_ptr: &[usize], col: &[u32], fill: usize) -> Self {
        let n = range.len();
        let (order, inv) = level_order(&range, row_ptr, col);
        let pattern = ilu::Pattern::new(&range, row_ptr, col, &order, &inv, fill);
        let (upd_ptr, upd) = pattern.updates();
        let ilu::Pattern { row_ptr: lrp, col: lcol, src, diag } = pattern;
        let nnz = lcol.len();
        Self {
            n,
            order,
            row_ptr: lrp,
            col: lcol,
            src,
            diag,
            upd_ptr,
            upd,
            a: vec![0.0; nnz + 1],
            lu: vec![0.0; nnz + 1],
            inv_diag: vec![0.0; n],
            views: None,
            stale: Stale::All,
            lu_loaded: false,
            norm: [None; 2],
        }
    }

    /// `internal` = `local` (block order) in level order.
    pub(crate) fn to_level_order(&self, local: &[f64], internal: &mut [f64]) {
        internal.iter_mut().zip(&self.order).for_each(|(x, &i)| *x = local[i as usize]);
    }

    /// `local` (block order) = `internal` (level order).
    pub(crate) fn to_block_order(&self, internal: &[f64], local: &mut [f64]) {
        internal.iter().zip(&self.order).for_each(|(x, &i)| local[i as usize] = *x);
    }

    /// The denominator of the relative residual of a solve with A (or Aᵀ) at x.
    pub(super) fn scale(&self, b_norm: f64, x: &[f64], transpose: bool, stop: Stop) -> f64 {
        match stop {
            Stop::Rhs => b_norm,
            Stop::Backward => {
                let norm = self.norm[usize::from(transpose)];
                debug_assert!(norm.is_some(), "prepare(transpose, Stop::Backward) first");
                b_norm + norm.unwrap_or(0.0) * norm_inf(x)
            }
        }
    }

    /// Copies A = I − αP from the global values `p` and computes the ILU(0) factors
    /// (Saad, Algorithm 10.4) of A, or of I − αP' when `p_prec` gives other values P' of
    /// the same pattern (a signed Newton matrix preconditioned by a nearby M-matrix, whose
    /// ILU(0) is stable where that of the signed matrix is not). A zero pivot is replaced
    /// by a tiny one: the preconditioner stays usable and the Krylov methods still check
    /// the true residual.
    pub(crate) fn refresh(&mut self, p: &[f64], p_prec: Option<&[f64]>, alpha: f64) {
        self.refresh_keeping_preconditioner(p, alpha);
        match p_prec {
            Some(pp) => {
                let mut lu = std::mem::take(&mut self.lu);
                self.fill(&mut lu, pp, alpha);
                self.lu = lu;
            }
            None => self.lu.copy_from_slice(&self.a),
        }
        ilu::factorize(
            &mut self.lu,
            &mut self.inv_diag,
            (&self.row_ptr, &self.col, &self.diag),
            (&self.upd_ptr, &self.upd),
        );
        self.lu_loaded = false;
    }

    /// As [`BlockMatrix::refresh`] for A alone: the ILU(0) factors stay those of the
    /// last full refresh, a preconditioner for a nearby matrix.
    pub(crate) fn refresh_keeping_preconditioner(&mut self, p: &[f64], alpha: f64) {
        let mut a = std::mem::take(&mut self.a);
        self.fill(&mut a, p, alpha);
        self.a = a;
        self.norm = [None; 2];
        self.stale = Stale::Nothing;
    }

    /// P has changed: the next [`BlockMatrix::update`] refreshes A, and the ILU(0) factors
    /// too unless `keep_preconditioner` (which cannot keep factors that are already due
    /// for a refresh, such as those of a matrix never factorised).
    pub(crate) fn mark_stale(&mut self, keep_preconditioner: bool) {
        self.stale = match self.stale {
            Stale::All => Stale::All,
            _ if keep_preconditioner => Stale::Matrix,
            _ => Stale::All,
        };
    }

    /// Brings A, and its factors where they are due, up to date with the global values
    /// `p` (and `p_prec` for the factors, as in [`BlockMatrix::refresh`]); whether it
    /// refactorised.
    pub(crate) fn update(&mut self, p: &[f64], p_prec: Option<&[f64]>, alpha: f64) -> bool {
        match self.stale {
            Stale::Nothing => false,
            Stale::Matrix => {
                self.refresh_keeping_preconditioner(p, alpha);
                false
            }
            Stale::All => {
                self.refresh(p, p_prec, alpha);
                true
            }
        }
    }

    /// `out` = the entries of I − α·`vals` in the block's pattern (the last slot, the
    /// padding's zero, untouched).
    fn fill(&self, out: &mut [f64], vals: &[f64], alpha: f64) {
        out.iter_mut()
            .zip(&self.src)
            .for_each(|(o, &s)| *o = if s == FILL { 0.0 } else { -alpha * vals[s as usize] });
        self.diag.iter().for_each(|&d| out[d] += 1.0);
    }

    /// Makes the views that solves with A (or Aᵀ) read match the values of the last
    /// [`BlockMatrix::refresh`], and with [`Stop::Backward`] the norm that it needs:
    /// done on demand, since the Newton steps solve only forward and the adjoints only
    /// transposed (making both views at every refresh had become a large share of the Q
    /// solve on the generated grids).
    pub(crate) fn prepare(&mut self, transpose: bool, stop: Stop) {
        if self.views.is_none() {
            // Fresh views hold zeros until loaded.
            self.lu_loaded = false;
        }
        let (n, row_ptr, col) = (self.n, &self.row_ptr, &self.col);
        let Views { l, u } = self.views.get_or_insert_with(|| Views::new(n, row_ptr, col));
        if !self.lu_loaded {
            l.load(&self.lu);
            u.load(&self.lu);
            self.lu_loaded = true;
        }
        let t = usize::from(transpose);
        if stop == Stop::Backward && self.norm[t].is_none() {
            self.norm[t] = Some(self.norm_inf_of(transpose));
        }
    }

    /// The views made by [`BlockMatrix::prepare`].
    fn view(&self) -> &Views {
        debug_assert!(self.lu_loaded, "prepare first");
        self.views.as_ref().expect("BlockMatrix::prepare makes the views before a solve")
    }

    /// ‖A‖∞ (largest absolute row sum), or ‖Aᵀ‖∞ (largest absolute column sum).
    fn norm_inf_of(&self, transpose: bool) -> f64 {
        let (n, rp, a) = (self.n, &self.row_ptr, &self.a);
        if transpose {
            let mut sums = vec![0.0; n];
            for e in 0..rp[n] {
                sums[self.col[e] as usize] += a[e].abs();
            }
            sums.into_iter().fold(0.0, f64::max)
        } else {
            (0..n).map(|i| a[rp[i]..rp[i + 1]].iter().map(|v| v.abs()).sum()).fold(0.0, f64::max)
        }
    }

    /// y = A x, or Aᵀ x (level order), from the compressed rows: a gather by rows for A, a
    /// scatter by rows for Aᵀ. Each y_j sums its terms in increasing order of the other
    /// index either way, as a gather by columns would. (Fixed-width copies of A for the
    /// two products were as large as the rest of the block and gained little: a product
    /// is a small part of an iteration beside the two triangular sweeps.)
    pub(crate) fn apply(&self, x: &[f64], y: &mut [f64], transpose: bool) {
        let (n, rp, col, a) = (self.n, &self.row_ptr, &self.col, &self.a);
        if transpose {
            y[..n].iter_mut().for_each(|v| *v = 0.0);
            for i in 0..n {
                let xi = x[i];
                for e in rp[i]..rp[i + 1] {
                    y[col[e] as usize] += a[e] * xi;
                }
            }
        } else {
            for (i, yi) in y.iter_mut().enumerate().take(n) {
                let mut acc = 0.0;
                for e in rp[i]..rp[i + 1] {
                    acc += a[e] * x[col[e] as usize];
                }
                *yi = acc;
            }
        }
    }

    /// z = (L̃Ũ)⁻¹ r, or (L̃Ũ)⁻ᵀ r (level order); `z` may not alias `r`.
    pub(crate) fn precondition(&self, r: &[f64], z: &mut [f64], transpose: bool) {
        let n = self.n;
        if n == 0 {
            return;
        }
        let Views { l, u } = self.view();
        if transpose {
            // Ũᵀ w = r forward, then L̃ᵀ z = w backward, each by the rows of the factor: an
            // unknown, once final, is scattered into the later ones (a gather by columns
            // needed a second, transposed copy of the factors). Ũᵀ's subtractions come in
            // the gather's order; L̃ᵀ's in the reverse.
            z[..n].copy_from_slice(&r[..n]);
            for i in 0..n {
                let wi = z[i] * self.inv_diag[i];
                z[i] = wi;
                u.scatter_row(i, wi, z);
            }
            for p in (1..n).rev() {
                l.scatter_row(p, z[p], z);
            }
        } else {
            z[0] = r[0];
            for i in 1..n {
                z[i] = l.sub_row(i, r[i], z);
            }
            z[n - 1] *= self.inv_diag[n - 1];
            for i in (0..n - 1).rev() {
                z[i] = u.sub_row(i, z[i], z) * self.inv_diag[i];
            }
        }
    }

    /// ‖b − Ax‖∞ (or with Aᵀ), with `work` (of the block's size) for A x.
    pub(crate) fn residual_inf(
        &self,
        b: &[f64],
        x: &[f64],
        transpose: bool,
        work: &mut [f64],
    ) -> f64 {
        self.residual(b, x, transpose, work, 1.0)
    }

    /// ‖b − Ax‖∞ (or with Aᵀ), relative to `scale`.
    pub(super) fn residual(
        &self,
        b: &[f64],
        x: &[f64],
        transpose: bool,
        work: &mut [f64],
        scale: f64,
    ) -> f64 {
        self.apply(x, work, transpose);
        b.iter().zip(work.iter()).map(|(bi, ai)| (bi - ai).abs()).fold(0.0, f64::max) / scale
    }
}

/// The level order of the block `range` of the global CSR (see [`BlockMatrix`]):
/// level position → block-local index, and its inverse.
fn level_order(range: &Range<usize>, row_ptr: &[usize], col: &[u32]) -> (Vec<u32>, Vec<u32>) {
    let b0 = range.start;
    let n = range.len();
    let in_block = |e: &usize| range.contains(&(col[*e] as usize));
    // Levels in the block's own order: a row's level is final once the rows before
    // it are done (each raises the levels of its later neighbours as it goes).
    let mut level = vec![0u32; n];
    for i in 0..n {
        let entries = (row_ptr[b0 + i]..row_ptr[b0 + i + 1]).filter(in_block);
        let lower = entries.clone().map(|e| col[e] as usize - b0).filter(|&j| j < i);
        let l = lower.fold(level[i], |l, j| l.max(level[j] + 1));
        level[i] = l;
        for j in entries.map(|e| col[e] as usize - b0).filter(|&j| j > i) {
            level[j] = level[j].max(l + 1);
        }
    }
    // Rows sorted by (level, index): a counting sort.
    let n_levels = level.iter().max().map_or(0, |&l| l as usize + 1);
    let mut start = vec![0usize; n_levels + 1];
    level.iter().for_each(|&l| start[l as usize + 1] += 1);
    for l in 0..n_levels {
        start[l + 1] += start[l];
    }
    let mut order = vec![0u32; n];
    let mut inv = vec![0u32; n];
    for (i, &l) in level.iter().enumerate() {
        let p = &mut start[l as usize];
        order[*p] = i as u32;
        inv[i] = *p as u32;
        *p += 1;
    }
    (order, inv)
}

/// The fixed-width views of a block's factors in level order (see
/// [`BlockMatrix::views`]): L̃ and Ũ (without its diagonal) by rows, their slots pointing
/// into `lu`.
pub(super) struct Views {
    pub(super) l: Rows,
    pub(super) u: Rows,
}

impl Views {
    /// The views of the pattern (`lrp`, `lcol`; `n` rows, columns sorted).
    fn new(n: usize, lrp: &[usize], lcol: &[u32]) -> Self {
        let each_of = |keep: fn(usize, usize) -> bool| {
            move |f: &mut dyn FnMut(usize, u32, u32)| {
                for p in 0..n {
                    for e in lrp[p]..lrp[p + 1] {
                        let c = lcol[e] as usize;
                        if keep(p, c) {
                            f(p, c as u32, e as u32);
                        }
                    }
                }
            }
        };
        let lower = EntryRows::collect(n, each_of(|p, c| c < p));
        let upper = EntryRows::collect(n, each_of(|p, c| c > p));
        // Padding reads (in the sweeps with A) a finite value computed before the row:
        // the first (last) unknown in the forward (backward) sweep, whose own row is
        // computed apart; in the sweeps with Aᵀ it subtracts 0 from that unknown.
        let last = n.saturating_sub(1) as u32;
        let zero = lcol.len() as u32;
        Self { l: Rows::new(&lower, |_| 0, zero), u: Rows::new(&upper, |_| last, zero) }
    }
}

#[cfg(test)]
mod tests;
