//! Iterative solvers for one diagonal block of a [`crate::system`] matrix A = I − αP,
//! right-preconditioned with an incomplete LU factorisation without fill, ILU(0):
//! BiCGSTAB for M-matrices (nonnegative weights, discounted or not, forward or
//! transposed), GMRES for the signed Newton and exact-derivative systems (and where
//! BiCGSTAB fails), Jacobi as the last resort.
//! Every result carries its iteration count and relative residual; a solve that does not
//! reach the tolerance is an error, never a silent approximation.
//!
//! ILU(0) keeps the pattern of the block, A ≈ L̃Ũ with L̃ unit lower and Ũ upper
//! triangular and (L̃Ũ)_ij = A_ij wherever A_ij is in the pattern; the transposed
//! system Aᵀx = b is preconditioned with (L̃Ũ)ᵀ = ŨᵀL̃ᵀ from the same factors.
//!
//! ```text
//!   block-local CSR (columns sorted, diagonal explicit)
//!   row i: col[row_ptr[i]..row_ptr[i+1]]   a = A values   lu = L̃ (below diag) + Ũ (rest)
//! ```
//!
//! ## Reference
//! Y. Saad, "Iterative Methods for Sparse Linear Systems", 2nd ed., SIAM 2003, §10.3
//! (ILU(0), Algorithm 10.4). H. A. van der Vorst, "Bi-CGSTAB: a fast and smoothly converging variant of Bi-CG for
//! the solution of nonsymmetric linear systems", SIAM J. Sci. Stat. Comput. 13(2), 1992.

use crate::SolverError;
use std::ops::Range;

/// The source slot (in the global P) of an entry that ILU(k) fill added to a block's
/// pattern: its value in A is 0.
const FILL: usize = usize::MAX;

/// Iterations and final relative residual of an iterative solve.
#[derive(Copy, Clone, Debug)]
pub(crate) struct IterStats {
    pub iterations: usize,
    pub residual: f64,
}

/// Independent accumulators of the reductions below: a single running sum is a chain of
/// dependent additions (about 4 cycles each) that the compiler may not reorder; eight
/// partial sums let it use vector registers. The summation order, and so the last bits,
/// differ from a left-to-right sum.
const LANES: usize = 8;

/// max |x_i|, NaN if any x_i is NaN.
fn norm_inf(x: &[f64]) -> f64 {
    // Not f64::max, whose NaN rule blocks vectorisation: `v > m` is false for a NaN, so
    // NaNs are caught by the explicit test.
    let pick = |m: f64, v: f64| if v > m || v.is_nan() { v } else { m };
    let mut m = [0.0f64; LANES];
    let chunks = x.chunks_exact(LANES);
    let tail = chunks.remainder().iter().fold(0.0, |a, v| pick(a, v.abs()));
    for c in chunks {
        for l in 0..LANES {
            m[l] = pick(m[l], c[l].abs());
        }
    }
    m.iter().fold(tail, |a, &v| pick(a, v))
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0f64; LANES];
    let (ca, cb) = (a.chunks_exact(LANES), b.chunks_exact(LANES));
    let tail: f64 = ca.remainder().iter().zip(cb.remainder()).map(|(x, y)| x * y).sum();
    for (x, y) in ca.zip(cb) {
        for l in 0..LANES {
            acc[l] += x[l] * y[l];
        }
    }
    acc.iter().sum::<f64>() + tail
}

/// w ← w − h·v, returning w·u of the updated w (w·w where `u` is `None`): one pass for
/// two steps of modified Gram–Schmidt (the update by one basis vector and the projection
/// on the next, or the norm after the last).
fn axpy_dot(w: &mut [f64], h: f64, v: &[f64], u: Option<&[f64]>) -> f64 {
    let mut acc = [0.0f64; LANES];
    let head = w.len() - w.len() % LANES;
    let (wh, wt) = w.split_at_mut(head);
    let (vh, vt) = v.split_at(head);
    let mut tail = 0.0;
    match u {
        Some(u) => {
            let (uh, ut) = u.split_at(head);
            let chunks = wh.chunks_exact_mut(LANES).zip(vh.chunks_exact(LANES));
            for ((wc, vc), uc) in chunks.zip(uh.chunks_exact(LANES)) {
                for l in 0..LANES {
                    wc[l] -= h * vc[l];
                    acc[l] += wc[l] * uc[l];
                }
            }
            for ((wv, &vv), &uv) in wt.iter_mut().zip(vt).zip(ut) {
                *wv -= h * vv;
                tail += *wv * uv;
            }
        }
        None => {
            for (wc, vc) in wh.chunks_exact_mut(LANES).zip(vh.chunks_exact(LANES)) {
                for l in 0..LANES {
                    wc[l] -= h * vc[l];
                    acc[l] += wc[l] * wc[l];
                }
            }
            for (wv, &vv) in wt.iter_mut().zip(vt) {
                *wv -= h * vv;
                tail += *wv * *wv;
            }
        }
    }
    acc.iter().sum::<f64>() + tail
}

/// What an iterative solve's relative residual is relative to.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub(crate) enum Stop {
    /// ‖b − Ax‖∞ ≤ tol·‖b‖∞: for the inexact Newton steps, whose forcing terms are
    /// relative to the right-hand side.
    Rhs,
    /// ‖b − Ax‖∞ ≤ tol·(‖b‖∞ + ‖A‖∞‖x‖∞), the normwise backward error (Rigal & Gaches
    /// 1967; Higham, "Accuracy and Stability of Numerical Algorithms", §7.1): x solves
    /// exactly a system within relative distance tol of A x = b. It differs from `Rhs`
    /// where x is much larger than b, as for the adjoint of ȳ (expected numbers of visits
    /// from the initial states): on its four 81 000-state blocks at N = 300, GMRES took
    /// 924 iterations to 1e-10 relative to b, 508 on the backward error.
    Backward,
}

/// The rows of a sparse matrix (or of one triangle of it) at a fixed width w
/// (ELLPACK): row i's first w entries in slots i·w..(i+1)·w, short rows padded with
/// zeros, the entries beyond w (rare: w is chosen so that at most 1/32 of the rows
/// overflow) in a compressed-row overflow. A loop over a constant w is one the branch
/// predictor learns; the compressed-row loop over rows of 1 to 5 entries was not: on a
/// standalone 285×285 grid the level-ordered ILU(0) sweeps took 0.89 ms in compressed
/// rows and 0.29–0.40 ms at fixed width.
#[derive(Default)]
struct Rows {
    w: usize,
    col: Vec<u32>,
    val: Vec<f64>,
    /// Where each slot's value comes from in the value array given to [`Rows::load`]
    /// (padding: a slot of that array that holds 0).
    src: Vec<u32>,
    ov_ptr: Vec<u32>,
    ov_col: Vec<u32>,
    ov_val: Vec<f64>,
    ov_src: Vec<u32>,
}

impl Rows {
    /// `entries[i]` are row i's (column, source slot) pairs in column order; padding
    /// reads column `pad(i)`, which must hold a finite value when row i is computed, and
    /// takes its value from slot `zero`.
    fn new(entries: &[Vec<(u32, u32)>], pad: impl Fn(usize) -> u32, zero: u32) -> Self {
        let n = entries.len();
        let mut count = vec![0usize; entries.iter().map(Vec::len).max().unwrap_or(0) + 1];
        entries.iter().for_each(|e| count[e.len()] += 1);
        // The smallest w with at most n/32 rows longer.
        let (mut w, mut longer) = (count.len() - 1, 0);
        while w > 0 && longer + count[w] <= n / 32 {
            longer += count[w];
            w -= 1;
        }
        let mut rows = Rows {
            w,
            col: vec![0; n * w],
            val: vec![0.0; n * w],
            src: vec![zero; n * w],
            ov_ptr: Vec::with_capacity(n + 1),
            ..Default::default()
        };
        rows.ov_ptr.push(0);
        for (i, e) in entries.iter().enumerate() {
            for k in 0..w {
                (rows.col[i * w + k], rows.src[i * w + k]) =
                    e.get(k).copied().unwrap_or((pad(i), zero));
            }
            for &(c, src) in e.iter().skip(w) {
                rows.ov_col.push(c);
                rows.ov_src.push(src);
            }
            rows.ov_ptr.push(rows.ov_col.len() as u32);
        }
        rows.ov_val = vec![0.0; rows.ov_col.len()];
        rows
    }

    /// Slot values from `vals` (by [`Rows::src`]).
    fn load(&mut self, vals: &[f64]) {
        self.val.iter_mut().zip(&self.src).for_each(|(v, &s)| *v = vals[s as usize]);
        self.ov_val.iter_mut().zip(&self.ov_src).for_each(|(v, &s)| *v = vals[s as usize]);
    }

    /// acc − Σ_j a_ij·x_j over row i, subtracting in column order.
    #[inline(always)]
    fn sub_row(&self, i: usize, mut acc: f64, x: &[f64]) -> f64 {
        let w = self.w;
        for (v, &c) in self.val[i * w..i * w + w].iter().zip(&self.col[i * w..i * w + w]) {
            acc -= v * x[c as usize];
        }
        for e in self.ov_ptr[i] as usize..self.ov_ptr[i + 1] as usize {
            acc -= self.ov_val[e] * x[self.ov_col[e] as usize];
        }
        acc
    }

    /// Σ_j |a_ij| over row i.
    fn row_abs_sum(&self, i: usize) -> f64 {
        let w = self.w;
        let ell: f64 = self.val[i * w..i * w + w].iter().map(|v| v.abs()).sum();
        let ov = self.ov_ptr[i] as usize..self.ov_ptr[i + 1] as usize;
        ell + self.ov_val[ov].iter().map(|v| v.abs()).sum::<f64>()
    }

    /// Σ_j a_ij·x_j over row i, adding in column order.
    #[inline(always)]
    fn row_dot(&self, i: usize, x: &[f64]) -> f64 {
        let w = self.w;
        let mut acc = 0.0;
        for (v, &c) in self.val[i * w..i * w + w].iter().zip(&self.col[i * w..i * w + w]) {
            acc += v * x[c as usize];
        }
        for e in self.ov_ptr[i] as usize..self.ov_ptr[i + 1] as usize {
            acc += self.ov_val[e] * x[self.ov_col[e] as usize];
        }
        acc
    }
}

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
/// anti-diagonals). With the fixed-width [`Rows`], on an 81 000-state block at N = 300 a
/// pair of triangular solves went from 1.0 to about 0.6 ms and a product from 0.6 to
/// 0.54 ms (the product's numbering keeps less locality than a grid's). Vectors given to
/// [`BlockMatrix::apply`], [`BlockMatrix::precondition`] and the solvers are in level
/// order: [`BlockMatrix::to_level_order`] and [`BlockMatrix::to_block_order`] convert.
pub(crate) struct BlockMatrix {
    n: usize,
    /// Level position → block-local index.
    order: Vec<u32>,
    row_ptr: Vec<usize>,
    col: Vec<u32>,
    /// For each entry, its slot in the global CSR of P.
    src: Vec<usize>,
    diag: Vec<usize>,
    /// The updates of the ILU(0) elimination: those of entry e are
    /// `upd[upd_ptr[e]..upd_ptr[e + 1]]`, as (slot updated, slot of row k used).
    upd_ptr: Vec<u32>,
    upd: Vec<(u32, u32)>,
    /// Values of A, and a last slot that stays 0 (the padding of [`Rows`]).
    a: Vec<f64>,
    /// ILU(0) factors: L̃ strictly below the diagonal (unit diagonal implied), Ũ on and
    /// above; the last slot stays 0.
    lu: Vec<f64>,
    /// 1 / Ũ_ii: the triangular solves multiply (a division on their dependency chain
    /// costs several times a multiplication).
    inv_diag: Vec<f64>,
    /// A by rows and by columns (for Aᵀx as a gather), from `a`.
    a_rows: Rows,
    a_cols: Rows,
    /// L̃ and Ũ (without its diagonal) by rows, and by columns for the transposed sweeps,
    /// from `lu`.
    l_rows: Rows,
    u_rows: Rows,
    l_cols: Rows,
    u_cols: Rows,
    /// What no longer matches the current P ([`BlockMatrix::mark_stale`],
    /// [`BlockMatrix::update`]).
    stale: Stale,
    /// Whether the views of A for A (`a_rows`) and for Aᵀ (`a_cols`) match `a`, and
    /// those of the factors for either (`l_rows`, `u_rows`; `l_cols`, `u_cols`) match `lu`
    /// ([`BlockMatrix::prepare`]).
    loaded: [bool; 2],
    lu_loaded: [bool; 2],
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
        let mut lrp = Vec::with_capacity(n + 1);
        lrp.push(0);
        let mut lcol = Vec::new();
        let mut src = Vec::new();
        let mut diag = Vec::with_capacity(n);
        let mut row: Vec<(u32, usize)> = Vec::new();
        // For ILU(k): each placed row's entries right of the diagonal with their levels.
        let (mut u_lev, mut u_lev_ptr): (Vec<(u32, usize)>, Vec<usize>) = (Vec::new(), vec![0]);
        let mut with_fill = std::collections::BTreeMap::new();
        for (p, &i) in order.iter().enumerate() {
            let g = b0 + i as usize;
            row.clear();
            row.extend(
                (row_ptr[g]..row_ptr[g + 1])
                    .filter(in_block)
                    .map(|e| (inv[col[e] as usize - b0], e)),
            );
            row.sort_unstable_by_key(|x| x.0);
            if fill > 0 {
                // Row p's pattern and levels: column → (source entry, level).
                with_fill.clear();
                with_fill.extend(row.iter().map(|&(c, e)| (c, (e, 0usize))));
                let mut from = 0u32;
                while let Some((&k, &(_, lev_ik))) = with_fill.range(from..).next() {
                    if k as usize >= p {
                        break;
                    }
                    from = k + 1;
                    for &(j, lev_kj) in &u_lev[u_lev_ptr[k as usize]..u_lev_ptr[k as usize + 1]] {
                        let lev = lev_ik + lev_kj + 1;
                        if lev <= fill {
                            let entry = with_fill.entry(j).or_insert((FILL, lev));
                            entry.1 = entry.1.min(lev);
                        }
                    }
                }
                row.clear();
                row.extend(with_fill.iter().map(|(&c, &(e, _))| (c, e)));
                u_lev.extend(with_fill.range(p as u32 + 1..).map(|(&c, &(_, lev))| (c, lev)));
                u_lev_ptr.push(u_lev.len());
            }
            for &(c, e) in &row {
                if c as usize == p {
                    diag.push(lcol.len());
                }
                lcol.push(c);
                src.push(e);
            }
            lrp.push(lcol.len());
        }
        let nnz = lcol.len();
        // The updates of ILU(0) (Saad, Algorithm 10.4): for each entry (i, k) below the
        // diagonal, the entries (i, j) of the pattern with j > k that row k's entry
        // (k, j) updates, as (slot of (i, j), slot of (k, j)), made once with the pattern
        // instead of by a column lookup at every refresh.
        let mut upd_ptr = Vec::with_capacity(nnz + 1);
        upd_ptr.push(0u32);
        let mut upd = Vec::new();
        let mut pos = vec![u32::MAX; n];
        for i in 0..n {
            let (r0, r1) = (lrp[i], lrp[i + 1]);
            for e in r0..r1 {
                pos[lcol[e] as usize] = e as u32;
            }
            for e in r0..r1 {
                if e < diag[i] {
                    let k = lcol[e] as usize;
                    for f in diag[k] + 1..lrp[k + 1] {
                        let slot = pos[lcol[f] as usize];
                        if slot != u32::MAX {
                            upd.push((slot, f as u32));
                        }
                    }
                }
                upd_ptr.push(upd.len() as u32);
            }
            for e in r0..r1 {
                pos[lcol[e] as usize] = u32::MAX;
            }
        }
        // The fixed-width views, their slots pointing into `a` or `lu`.
        let mut by_rows = vec![Vec::new(); n];
        let mut lower = vec![Vec::new(); n];
        let mut upper = vec![Vec::new(); n];
        let mut by_cols = vec![Vec::new(); n];
        let mut lower_t = vec![Vec::new(); n];
        let mut upper_t = vec![Vec::new(); n];
        for p in 0..n {
            for e in lrp[p]..lrp[p + 1] {
                let (c, slot) = (lcol[e] as usize, e as u32);
                by_rows[p].push((c as u32, slot));
                by_cols[c].push((p as u32, slot));
                if c < p {
                    lower[p].push((c as u32, slot));
                    lower_t[c].push((p as u32, slot));
                } else if c > p {
                    upper[p].push((c as u32, slot));
                    upper_t[c].push((p as u32, slot));
                }
            }
        }
        // Padding reads a finite value computed before the row: the row itself in the
        // products, the first (last) unknown in the forward (backward) sweeps, whose own
        // row is computed apart.
        let last = n.saturating_sub(1) as u32;
        let zero = nnz as u32;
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
            a_rows: Rows::new(&by_rows, |i| i as u32, zero),
            a_cols: Rows::new(&by_cols, |i| i as u32, zero),
            l_rows: Rows::new(&lower, |_| 0, zero),
            u_rows: Rows::new(&upper, |_| last, zero),
            l_cols: Rows::new(&lower_t, |_| last, zero),
            u_cols: Rows::new(&upper_t, |_| 0, zero),
            stale: Stale::All,
            loaded: [false; 2],
            lu_loaded: [false; 2],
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
    fn scale(&self, b_norm: f64, x: &[f64], transpose: bool, stop: Stop) -> f64 {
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
        // Row by row: the multipliers of the row, each followed by its updates of the
        // row's later entries (the list made with the pattern).
        for i in 0..self.n {
            for e in self.row_ptr[i]..self.diag[i] {
                let l_ik = self.lu[e] * self.inv_diag[self.col[e] as usize];
                self.lu[e] = l_ik;
                let updates = self.upd_ptr[e] as usize..self.upd_ptr[e + 1] as usize;
                for &(target, f) in &self.upd[updates] {
                    self.lu[target as usize] -= l_ik * self.lu[f as usize];
                }
            }
            let d = &mut self.lu[self.diag[i]];
            if d.abs() < 1e-14 || !d.is_finite() {
                *d = if *d < 0.0 { -1e-14 } else { 1e-14 };
            }
            self.inv_diag[i] = 1.0 / *d;
        }
        self.lu_loaded = [false; 2];
    }

    /// As [`BlockMatrix::refresh`] for A alone: the ILU(0) factors stay those of the
    /// last full refresh, a preconditioner for a nearby matrix.
    pub(crate) fn refresh_keeping_preconditioner(&mut self, p: &[f64], alpha: f64) {
        let mut a = std::mem::take(&mut self.a);
        self.fill(&mut a, p, alpha);
        self.a = a;
        self.loaded = [false; 2];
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
            .for_each(|(o, &s)| *o = if s == FILL { 0.0 } else { -alpha * vals[s] });
        self.diag.iter().for_each(|&d| out[d] += 1.0);
    }

    /// Makes the views that solves with A (or Aᵀ) read match the values of the last
    /// [`BlockMatrix::refresh`], and with [`Stop::Backward`] the norm that it needs:
    /// done on demand, since the Newton steps solve only forward and the adjoints only
    /// transposed (at N = 300 the refresh had become a fifth of the Q solve).
    pub(crate) fn prepare(&mut self, transpose: bool, stop: Stop) {
        let t = usize::from(transpose);
        let (a, l, u) = if transpose {
            (&mut self.a_cols, &mut self.l_cols, &mut self.u_cols)
        } else {
            (&mut self.a_rows, &mut self.l_rows, &mut self.u_rows)
        };
        if !self.loaded[t] {
            a.load(&self.a);
            self.loaded[t] = true;
        }
        if !self.lu_loaded[t] {
            l.load(&self.lu);
            u.load(&self.lu);
            self.lu_loaded[t] = true;
        }
        if stop == Stop::Backward && self.norm[t].is_none() {
            let view = if transpose { &self.a_cols } else { &self.a_rows };
            self.norm[t] = Some((0..self.n).map(|i| view.row_abs_sum(i)).fold(0.0, f64::max));
        }
    }

    /// y = A x, or Aᵀ x (level order).
    pub(crate) fn apply(&self, x: &[f64], y: &mut [f64], transpose: bool) {
        debug_assert!(self.loaded[usize::from(transpose)], "prepare({transpose}) first");
        let rows = if transpose { &self.a_cols } else { &self.a_rows };
        for (i, yi) in y.iter_mut().enumerate().take(self.n) {
            *yi = rows.row_dot(i, x);
        }
    }

    /// z = (L̃Ũ)⁻¹ r, or (L̃Ũ)⁻ᵀ r (level order); `z` may not alias `r`.
    pub(crate) fn precondition(&self, r: &[f64], z: &mut [f64], transpose: bool) {
        debug_assert!(self.lu_loaded[usize::from(transpose)], "prepare({transpose}) first");
        let n = self.n;
        if n == 0 {
            return;
        }
        if transpose {
            // Ũᵀ w = r, forward by the columns of Ũ; then L̃ᵀ z = w, backward by those of L̃.
            z[0] = r[0] * self.inv_diag[0];
            for i in 1..n {
                z[i] = self.u_cols.sub_row(i, r[i], z) * self.inv_diag[i];
            }
            for i in (0..n - 1).rev() {
                z[i] = self.l_cols.sub_row(i, z[i], z);
            }
        } else {
            z[0] = r[0];
            for i in 1..n {
                z[i] = self.l_rows.sub_row(i, r[i], z);
            }
            z[n - 1] *= self.inv_diag[n - 1];
            for i in (0..n - 1).rev() {
                z[i] = self.u_rows.sub_row(i, z[i], z) * self.inv_diag[i];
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
    fn residual(&self, b: &[f64], x: &[f64], transpose: bool, work: &mut [f64], scale: f64) -> f64 {
        self.apply(x, work, transpose);
        b.iter().zip(work.iter()).map(|(bi, ai)| (bi - ai).abs()).fold(0.0, f64::max) / scale
    }
}

/// Scratch vectors of the solvers, kept from one solve to the next (contents
/// unspecified between solves): a GMRES basis is 31 vectors of the block size, 20 MB for
/// an 81 000-state block, and allocating it for every solve cost page faults and zeroing.
#[derive(Default)]
pub(crate) struct Workspace {
    buf: Vec<f64>,
}

impl Workspace {
    /// `len` values, of whatever the last solve left there.
    pub(crate) fn get(&mut self, len: usize) -> &mut [f64] {
        if self.buf.len() < len {
            self.buf.resize(len, 0.0);
        }
        &mut self.buf[..len]
    }
}

/// The shared signature of [`jacobi`], [`bicgstab`] and [`gmres`]: A x = b (or Aᵀ x = b)
/// from the start in `x`, to `tol` measured by `stop`, in at most `max_iters` iterations.
pub(crate) type Solver = fn(
    &BlockMatrix,
    &[f64],
    &mut [f64],
    bool,
    f64,
    usize,
    Stop,
    &mut Workspace,
) -> Result<IterStats, SolverError>;

/// Jacobi iteration x ← x + D⁻¹(b − Ax) for A x = b (or Aᵀ x = b), D = diag(A), starting
/// from `x`. The last fallback when the Krylov methods fail: for A = I − γP_w at a
/// stable softmax fixed point, ρ(γP_w) < 1 is the very condition under which the
/// fixed-point iteration of Eq. (3) converges, and Jacobi then converges at about its rate.
pub(crate) fn jacobi(
    a: &BlockMatrix,
    b: &[f64],
    x: &mut [f64],
    transpose: bool,
    tol: f64,
    max_iters: usize,
    stop: Stop,
    work: &mut Workspace,
) -> Result<IterStats, SolverError> {
    let n = a.n;
    let b_norm = norm_inf(b).max(1e-300);
    let (inv_d, ax) = work.get(2 * n).split_at_mut(n);
    for (v, &d) in inv_d.iter_mut().zip(&a.diag) {
        let d = a.a[d];
        *v = if d.abs() > 1e-300 { 1.0 / d } else { 1.0 };
    }
    let mut res = f64::INFINITY;
    for it in 0..=max_iters {
        a.apply(x, ax, transpose);
        res = b.iter().zip(ax.iter()).map(|(bi, ai)| (bi - ai).abs()).fold(0.0, f64::max)
            / a.scale(b_norm, x, transpose, stop);
        if res <= tol {
            return Ok(IterStats { iterations: it, residual: res });
        }
        if !res.is_finite() {
            break;
        }
        for i in 0..n {
            x[i] += inv_d[i] * (b[i] - ax[i]);
        }
    }
    Err(SolverError::NotConverged {
        what: format!("Jacobi (after the Krylov methods) on a block of {n} states"),
        iterations: max_iters,
        residual: res,
    })
}

/// ILU(0)-preconditioned BiCGSTAB for A x = b (or Aᵀ x = b), starting from `x`, to the
/// relative residual `tol` (‖b − Ax‖∞ ≤ tol·‖b‖∞, confirmed with the true residual).
pub(crate) fn bicgstab(
    a: &BlockMatrix,
    b: &[f64],
    x: &mut [f64],
    transpose: bool,
    tol: f64,
    max_iters: usize,
    stop: Stop,
    work: &mut Workspace,
) -> Result<IterStats, SolverError> {
    let n = a.n;
    let b_norm = norm_inf(b).max(1e-300);
    let mut vectors = work.get(8 * n).chunks_exact_mut(n.max(1));
    let mut next = || vectors.next().unwrap_or_default();
    let (r, r_hat, v, p) = (next(), next(), next(), next());
    let (y, s, zv, t) = (next(), next(), next(), next());
    a.apply(x, r, transpose);
    r.iter_mut().zip(b).for_each(|(ri, bi)| *ri = bi - *ri);
    let mut res = norm_inf(r) / a.scale(b_norm, x, transpose, stop);
    if res <= tol {
        return Ok(IterStats { iterations: 0, residual: res });
    }
    r_hat.copy_from_slice(r);
    let (mut rho, mut alpha, mut omega) = (1.0, 1.0, 1.0);
    v.fill(0.0);
    p.fill(0.0);
    let mut restarts = 0;
    let mut it = 0;
    while it < max_iters {
        it += 1;
        let rho_new = dot(r_hat, r);
        let mut breakdown = rho_new.abs() < 1e-300 * norm_inf(r_hat).max(1e-300);
        if !breakdown {
            let beta = (rho_new / rho) * (alpha / omega);
            rho = rho_new;
            for i in 0..n {
                p[i] = r[i] + beta * (p[i] - omega * v[i]);
            }
            a.precondition(p, y, transpose);
            a.apply(y, v, transpose);
            let rv = dot(r_hat, v);
            breakdown = rv.abs() < 1e-300 || !rv.is_finite();
            if !breakdown {
                alpha = rho / rv;
                for i in 0..n {
                    x[i] += alpha * y[i];
                    s[i] = r[i] - alpha * v[i];
                }
                let scale = a.scale(b_norm, x, transpose, stop);
                if norm_inf(s) / scale <= tol {
                    res = a.residual(b, x, transpose, t, scale);
                    if res <= tol {
                        return Ok(IterStats { iterations: it, residual: res });
                    }
                }
                a.precondition(s, zv, transpose);
                a.apply(zv, t, transpose);
                let tt = dot(t, t);
                omega = if tt > 0.0 { dot(t, s) / tt } else { 0.0 };
                for i in 0..n {
                    x[i] += omega * zv[i];
                    r[i] = s[i] - omega * t[i];
                }
                let scale = a.scale(b_norm, x, transpose, stop);
                res = norm_inf(r) / scale;
                if !res.is_finite() {
                    break;
                }
                if res <= tol {
                    // Confirm with the true residual (the recursive one drifts).
                    res = a.residual(b, x, transpose, t, scale);
                    if res <= tol {
                        return Ok(IterStats { iterations: it, residual: res });
                    }
                    breakdown = true;
                }
                breakdown |= omega == 0.0;
            }
        }
        if breakdown {
            // Restart from the true residual.
            restarts += 1;
            if restarts > 50 {
                break;
            }
            a.apply(x, r, transpose);
            r.iter_mut().zip(b).for_each(|(ri, bi)| *ri = bi - *ri);
            r_hat.copy_from_slice(r);
            rho = 1.0;
            alpha = 1.0;
            omega = 1.0;
            v.iter_mut().for_each(|e| *e = 0.0);
            p.iter_mut().for_each(|e| *e = 0.0);
        }
    }
    Err(SolverError::NotConverged {
        what: format!("ILU(0)-BiCGSTAB on a block of {n} states"),
        iterations: it,
        residual: res,
    })
}

/// Restarted GMRES(m) for A x = b (or Aᵀ x = b), right-preconditioned with the block's
/// ILU(0) factors (A M⁻¹ u = b, x = M⁻¹ u), starting from `x`, to the relative residual
/// `tol` in the ∞-norm like [`bicgstab`] (the Arnoldi estimate of ‖b − Ax‖₂ bounds the
/// ∞-norm, and the true residual confirms it at every restart). Unlike BiCGSTAB it never
/// breaks down and its residual never grows, which is what the signed Newton and
/// exact-derivative systems need (Saad, Algorithm 9.5, with Givens rotations).
pub(crate) fn gmres(
    a: &BlockMatrix,
    b: &[f64],
    x: &mut [f64],
    transpose: bool,
    tol: f64,
    max_iters: usize,
    stop: Stop,
    work: &mut Workspace,
) -> Result<IterStats, SolverError> {
    const RESTART: usize = 30;
    let n = a.n;
    let b_norm = norm_inf(b).max(1e-300);
    // r, w, z and the Krylov basis of RESTART + 1 vectors.
    let (r, rest) = work.get((RESTART + 4) * n).split_at_mut(n);
    let (w, rest) = rest.split_at_mut(n);
    let (z, basis) = rest.split_at_mut(n);
    let mut h = vec![0.0; (RESTART + 1) * RESTART];
    let (mut cs, mut sn, mut g) = (vec![0.0; RESTART], vec![0.0; RESTART], vec![0.0; RESTART + 1]);
    let mut it = 0;
    let mut res;
    loop {
        a.apply(x, r, transpose);
        r.iter_mut().zip(b).for_each(|(ri, bi)| *ri = bi - *ri);
        let scale = a.scale(b_norm, x, transpose, stop);
        res = norm_inf(r) / scale;
        if res <= tol {
            return Ok(IterStats { iterations: it, residual: res });
        }
        if it >= max_iters || !res.is_finite() {
            break;
        }
        let beta = dot(r, r).sqrt();
        // Stop the cycle when its 2-norm estimate, scaled by ‖r‖∞/‖r‖₂ of its start,
        // reaches the target; the true residual above decides.
        let target = tol * scale * beta / norm_inf(r).max(1e-300);
        for (v, ri) in basis[..n].iter_mut().zip(r.iter()) {
            *v = ri / beta;
        }
        g.iter_mut().for_each(|e| *e = 0.0);
        g[0] = beta;
        let mut k = 0;
        while k < RESTART && it < max_iters {
            let (done, rest) = basis.split_at_mut((k + 1) * n);
            let vk = &done[k * n..];
            a.precondition(vk, z, transpose);
            a.apply(z, w, transpose);
            // Modified Gram–Schmidt: h_ik = w·v_i, then w −= h_ik v_i, in that order
            // for i = 0..=k; each update is fused with the next projection, the last
            // with the norm.
            let mut hij = dot(w, &done[..n]);
            for i in 0..=k {
                h[i * RESTART + k] = hij;
                let vi = &done[i * n..(i + 1) * n];
                let next = (i < k).then(|| &done[(i + 1) * n..(i + 2) * n]);
                hij = axpy_dot(w, hij, vi, next);
            }
            let hn = hij.sqrt();
            for i in 0..k {
                let (h1, h2) = (h[i * RESTART + k], h[(i + 1) * RESTART + k]);
                h[i * RESTART + k] = cs[i] * h1 + sn[i] * h2;
                h[(i + 1) * RESTART + k] = -sn[i] * h1 + cs[i] * h2;
            }
            let hkk = h[k * RESTART + k];
            let d = hkk.hypot(hn);
            (cs[k], sn[k]) = if d > 0.0 { (hkk / d, hn / d) } else { (1.0, 0.0) };
            h[k * RESTART + k] = d;
            g[k + 1] = -sn[k] * g[k];
            g[k] *= cs[k];
            let next = &mut rest[..n];
            let inv = if hn > 0.0 { 1.0 / hn } else { 0.0 };
            next.iter_mut().zip(w.iter()).for_each(|(v, wv)| *v = wv * inv);
            it += 1;
            k += 1;
            if g[k].abs() <= target || hn == 0.0 || !g[k].is_finite() {
                break;
            }
        }
        // x += M⁻¹ V y with H y = g (upper triangular after the rotations).
        let mut y = vec![0.0; k];
        for i in (0..k).rev() {
            let mut acc = g[i];
            for l in i + 1..k {
                acc -= h[i * RESTART + l] * y[l];
            }
            let d = h[i * RESTART + i];
            y[i] = if d != 0.0 { acc / d } else { 0.0 };
        }
        w.iter_mut().for_each(|e| *e = 0.0);
        for (l, yl) in y.iter().enumerate() {
            w.iter_mut().zip(&basis[l * n..(l + 1) * n]).for_each(|(wv, v)| *wv += yl * v);
        }
        a.precondition(w, z, transpose);
        x.iter_mut().zip(z.iter()).for_each(|(xv, zv)| *xv += zv);
    }
    Err(SolverError::NotConverged {
        what: format!("ILU(0)-GMRES({RESTART}) on a block of {n} states"),
        iterations: it,
        residual: res,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The chunked reductions agree with left-to-right loops on lengths around the lane
    /// count, and `norm_inf` keeps a NaN anywhere (the solvers' finiteness checks rely on
    /// it).
    #[test]
    fn chunked_reductions_match_plain_loops_and_propagate_nan() {
        for n in [0usize, 1, 7, 8, 9, 16, 23, 100] {
            let a: Vec<f64> = (0..n).map(|i| ((i * 37 % 11) as f64 - 5.0) * 0.3).collect();
            let b: Vec<f64> = (0..n).map(|i| ((i * 13 % 7) as f64 - 3.0) * 0.7).collect();
            let u: Vec<f64> = (0..n).map(|i| (i as f64).sin()).collect();
            let plain_dot: f64 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
            assert!((dot(&a, &b) - plain_dot).abs() < 1e-12, "dot, n = {n}");
            let plain_max = a.iter().fold(0.0, |m: f64, v| m.max(v.abs()));
            assert_eq!(norm_inf(&a), plain_max, "norm, n = {n}");
            let h = 0.37;
            let updated: Vec<f64> = a.iter().zip(&b).map(|(w, v)| w - h * v).collect();
            for with in [Some(&u[..]), None] {
                let mut w = a.clone();
                let got = axpy_dot(&mut w, h, &b, with);
                assert_eq!(w, updated, "axpy, n = {n}");
                let other = with.unwrap_or(&updated);
                let want: f64 = updated.iter().zip(other).map(|(x, y)| x * y).sum();
                assert!((got - want).abs() < 1e-12, "axpy_dot, n = {n}");
            }
            for at in [0, n / 2, n.saturating_sub(1)] {
                if n > 0 {
                    let mut c = a.clone();
                    c[at] = f64::NAN;
                    assert!(norm_inf(&c).is_nan(), "NaN at {at} of {n}");
                }
            }
        }
    }

    /// A random sparse CSR P on an m×m grid (5-point pattern, diagonal explicit), rows
    /// summing to 1; some entries negative when `signed`.
    fn grid_p(m: usize, signed: bool, seed: u64) -> (Vec<usize>, Vec<u32>, Vec<f64>, Vec<usize>) {
        let n = m * m;
        let mut rnd = crate::test_grid::uniform(
            seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407),
        );
        let (mut row_ptr, mut col, mut p, mut diag) = (vec![0], Vec::new(), Vec::new(), Vec::new());
        for i in 0..n {
            let mut cols = crate::test_grid::neighbours(m, i);
            cols.sort_unstable();
            // Positive weights π; with `signed`, w = π(1 + c) with Σπc = 0, like the
            // weights w = π(1 + Q − V) of the exact derivative: rows still sum to 1.
            let pi: Vec<f64> = cols.iter().map(|_| 0.1 + rnd()).collect();
            let z: f64 = pi.iter().sum();
            let pi: Vec<f64> = pi.iter().map(|x| x / z).collect();
            let u: Vec<f64> = cols.iter().map(|_| rnd()).collect();
            let mean: f64 = pi.iter().zip(&u).map(|(a, b)| a * b).sum();
            let w: Vec<f64> = pi
                .iter()
                .zip(&u)
                .map(|(p, x)| if signed { p * (1.0 + 1.5 * (x - mean)) } else { *p })
                .collect();
            let total = 1.0;
            for (&j, &x) in cols.iter().zip(&w) {
                if j == i {
                    diag.push(col.len());
                }
                col.push(j as u32);
                p.push(x / total);
            }
            row_ptr.push(col.len());
        }
        (row_ptr, col, p, diag)
    }

    /// The block matrix of the whole pattern with values `p` (and preconditioner values
    /// `prec`), refreshed and prepared both ways.
    fn ready(
        n: usize,
        (row_ptr, col): (&[usize], &[u32]),
        p: &[f64],
        prec: Option<&[f64]>,
        alpha: f64,
    ) -> BlockMatrix {
        ready_filled(n, (row_ptr, col), p, prec, alpha, 0)
    }

    /// [`ready`] with the preconditioner ILU(`fill`).
    fn ready_filled(
        n: usize,
        (row_ptr, col): (&[usize], &[u32]),
        p: &[f64],
        prec: Option<&[f64]>,
        alpha: f64,
        fill: usize,
    ) -> BlockMatrix {
        let mut m = BlockMatrix::new(0..n, row_ptr, col, fill);
        m.refresh(p, prec, alpha);
        m.prepare(false, Stop::Rhs);
        m.prepare(true, Stop::Backward);
        m
    }

    fn dense_residual(m: &BlockMatrix, x: &[f64], b: &[f64], transpose: bool) -> f64 {
        let mut ax = vec![0.0; b.len()];
        m.apply(x, &mut ax, transpose);
        ax.iter().zip(b).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max)
    }

    /// ILU(0) in the block's own order, written out densely: the reference for the
    /// level-ordered, fixed-width factors.
    fn reference_ilu0(n: usize, pattern: &[Vec<usize>], a: &[Vec<f64>]) -> Vec<Vec<f64>> {
        let mut lu = a.to_vec();
        for i in 0..n {
            for k in 0..i {
                if !pattern[i].contains(&k) {
                    continue;
                }
                lu[i][k] /= lu[k][k];
                for j in k + 1..n {
                    if pattern[i].contains(&j) && pattern[k].contains(&j) {
                        lu[i][j] -= lu[i][k] * lu[k][j];
                    }
                }
            }
        }
        lu
    }

    /// The level order and the fixed-width rows change nothing but the speed: A x and
    /// the ILU(0) solves, forward and transposed, agree with a dense ILU(0) in the
    /// block's own order, on a signed matrix of the given pattern.
    fn check_level_order_against_reference(mut pattern: Vec<Vec<usize>>, overflow: bool) {
        let n = pattern.len();
        let mut rnd = crate::test_grid::uniform(5);
        let (mut row_ptr, mut col, mut p) = (vec![0], Vec::new(), Vec::new());
        let mut dense = vec![vec![0.0; n]; n];
        for (i, cols) in pattern.iter_mut().enumerate() {
            cols.sort_unstable();
            let w: Vec<f64> = cols.iter().map(|_| rnd() - 0.25).collect();
            let total: f64 = w.iter().map(|x| x.abs()).sum();
            for (&j, x) in cols.iter().zip(&w) {
                col.push(j as u32);
                p.push(x / total);
                dense[i][j] = f64::from(u8::from(i == j)) - 0.9 * x / total;
            }
            row_ptr.push(col.len());
        }
        let mut m = BlockMatrix::new(0..n, &row_ptr, &col, 0);
        assert!(m.order.iter().enumerate().any(|(p, &i)| p != i as usize), "order unchanged");
        assert_eq!(!m.l_rows.ov_col.is_empty() && !m.u_cols.ov_col.is_empty(), overflow);
        m.refresh(&p, None, 0.9);
        m.prepare(false, Stop::Rhs);
        m.prepare(true, Stop::Backward);
        let lu = reference_ilu0(n, &pattern, &dense);
        let b: Vec<f64> = (0..n).map(|i| ((i * 7919) % 13) as f64 - 6.0).collect();
        for transpose in [false, true] {
            // The reference: A x, and (L̃Ũ)⁻¹ b or (L̃Ũ)⁻ᵀ b by dense substitution.
            let at = |i: usize, j: usize| if transpose { dense[j][i] } else { dense[i][j] };
            let want_ax: Vec<f64> = (0..n).map(|i| (0..n).map(|j| at(i, j) * b[j]).sum()).collect();
            let (l, u) = (
                |i: usize, j: usize| {
                    if i == j {
                        1.0
                    } else if j < i {
                        lu[i][j]
                    } else {
                        0.0
                    }
                },
                |i: usize, j: usize| if j >= i { lu[i][j] } else { 0.0 },
            );
            let mut want = b.clone();
            if transpose {
                // Ũᵀ y = b, then L̃ᵀ x = y.
                for i in 0..n {
                    want[i] = (want[i] - (0..i).map(|k| u(k, i) * want[k]).sum::<f64>()) / u(i, i);
                }
                for i in (0..n).rev() {
                    want[i] -= (i + 1..n).map(|k| l(k, i) * want[k]).sum::<f64>();
                }
            } else {
                for i in 0..n {
                    want[i] -= (0..i).map(|k| l(i, k) * want[k]).sum::<f64>();
                }
                for i in (0..n).rev() {
                    want[i] =
                        (want[i] - (i + 1..n).map(|k| u(i, k) * want[k]).sum::<f64>()) / u(i, i);
                }
            }
            let mut b_int = vec![0.0; n];
            m.to_level_order(&b, &mut b_int);
            let (mut out, mut got) = (vec![0.0; n], vec![0.0; n]);
            m.apply(&b_int, &mut out, transpose);
            m.to_block_order(&out, &mut got);
            let err = got.iter().zip(&want_ax).map(|(g, w)| (g - w).abs()).fold(0.0, f64::max);
            assert!(err < 1e-13, "A x, transpose {transpose}: {err}");
            m.precondition(&b_int, &mut out, transpose);
            m.to_block_order(&out, &mut got);
            let scale = want.iter().fold(1.0, |s: f64, w| s.max(w.abs()));
            let err = got.iter().zip(&want).map(|(g, w)| (g - w).abs()).fold(0.0, f64::max);
            assert!(err < 1e-12 * scale, "ILU solve, transpose {transpose}: {err}");
        }
    }

    /// A signed grid numbered column by column in two interleaved halves (so that the
    /// levels are not the block's order), with a hub state that every tenth state leads
    /// to and that leads to every seventh (its row and column overflow the fixed width);
    /// and a random digraph, whose pattern is not symmetric (a state that another leads
    /// to but not back must stay after it, though its own row may put it on an earlier
    /// level).
    #[test]
    fn level_ordered_fixed_width_ilu_matches_the_ilu_of_the_block_order() {
        let m_side = 9;
        let cells = m_side * m_side;
        // Cell g gets index perm[g]: odd columns first, then even ones.
        let mut by_col: Vec<usize> = (0..cells).collect();
        by_col.sort_by_key(|&g| ((g % m_side) % 2 == 0, g % m_side, g / m_side));
        let mut perm = vec![0; cells];
        for (idx, &g) in by_col.iter().enumerate() {
            perm[g] = idx;
        }
        let hub = cells;
        let mut pattern: Vec<Vec<usize>> = vec![vec![hub]; cells + 1];
        for g in 0..cells {
            pattern[perm[g]] =
                crate::test_grid::neighbours(m_side, g).iter().map(|&h| perm[h]).collect();
            if g % 10 == 0 {
                pattern[perm[g]].push(hub);
            }
            if g % 7 == 0 {
                pattern[hub].push(perm[g]);
            }
        }
        check_level_order_against_reference(pattern, true);
        let mut rnd = crate::test_grid::uniform(17);
        let random: Vec<Vec<usize>> = (0..60)
            .map(|i| {
                let mut cols = vec![i];
                cols.extend((0..3).map(|_| (rnd() * 60.0) as usize).filter(|&j| j != i));
                cols.sort_unstable();
                cols.dedup();
                cols
            })
            .collect();
        check_level_order_against_reference(random, false);
    }

    #[test]
    fn ilu0_of_a_tridiagonal_matrix_is_its_exact_lu() {
        // No fill for a tridiagonal pattern, so ILU(0) = LU and one preconditioner
        // application solves the system, forward and transposed.
        let n: usize = 6;
        let (mut row_ptr, mut col, mut p) = (vec![0], Vec::new(), Vec::new());
        for i in 0..n {
            for j in i.saturating_sub(1)..(i + 2).min(n) {
                col.push(j as u32);
                p.push(if j == i { 0.2 } else { 0.3 + 0.05 * i as f64 });
            }
            row_ptr.push(col.len());
        }
        let m = ready(n, (&row_ptr, &col), &p, None, 0.9);
        let b: Vec<f64> = (0..n).map(|i| 1.0 + i as f64).collect();
        for transpose in [false, true] {
            let mut x = vec![0.0; n];
            m.precondition(&b, &mut x, transpose);
            assert!(dense_residual(&m, &x, &b, transpose) < 1e-12, "transpose {transpose}");
        }
    }

    /// GMRES on signed grids, preconditioned by the ILU(0) of the signed matrix itself
    /// and by that of the nonnegative matrix with the same π (the Newton set-up), forward
    /// and transposed, from a zero and from a nonzero start.
    #[test]
    fn ilu_gmres_solves_signed_grids_with_either_preconditioner_both_ways() {
        let mut work = Workspace::default();
        let m_side = 30;
        let n = m_side * m_side;
        let (row_ptr, col, p_signed, _) = grid_p(m_side, true, 11);
        let (_, _, p_pi, _) = grid_p(m_side, false, 11);
        assert_ne!(p_signed, p_pi);
        for prec in [None, Some(p_pi.as_slice())] {
            let m = ready(n, (&row_ptr, &col), &p_signed, prec, 0.95);
            let b: Vec<f64> = (0..n).map(|i| ((i * 7919) % 13) as f64 - 6.0).collect();
            for transpose in [false, true] {
                for start in [0.0, 3.0] {
                    let mut x = vec![start; n];
                    let st = gmres(&m, &b, &mut x, transpose, 1e-11, 2000, Stop::Rhs, &mut work)
                        .unwrap();
                    let res = dense_residual(&m, &x, &b, transpose) / 6.0;
                    assert!(res <= 1e-11, "prec {} transpose {transpose}: {res}", prec.is_some());
                    assert!(st.residual <= 1e-11 && st.iterations < 300, "{st:?}");
                }
            }
        }
        // An iteration limit that cannot be met is an error with the residual reached.
        let m = ready(n, (&row_ptr, &col), &p_signed, Some(&p_pi), 0.95);
        let b = vec![1.0; n];
        let mut x = vec![0.0; n];
        match gmres(&m, &b, &mut x, false, 1e-14, 2, Stop::Rhs, &mut work) {
            Err(SolverError::NotConverged { iterations, residual, .. }) => {
                assert_eq!(iterations, 2);
                assert!(residual > 1e-14 && residual.is_finite(), "{residual}");
            }
            other => panic!("expected NotConverged, got {other:?}"),
        }
    }

    /// After `refresh_keeping_preconditioner`, A is the new matrix and the ILU(0)
    /// factors are the old one's, both ways; GMRES then solves the new system.
    #[test]
    fn a_kept_preconditioner_is_the_old_matrix_s_and_the_operator_the_new() {
        let m_side = 20;
        let n = m_side * m_side;
        let (row_ptr, col, p_old, _) = grid_p(m_side, false, 1);
        let (_, _, p_new, _) = grid_p(m_side, true, 2);
        let old = ready(n, (&row_ptr, &col), &p_old, None, 0.9);
        let new = ready(n, (&row_ptr, &col), &p_new, None, 0.9);
        let mut kept = ready(n, (&row_ptr, &col), &p_old, None, 0.9);
        kept.refresh_keeping_preconditioner(&p_new, 0.9);
        kept.prepare(false, Stop::Rhs);
        kept.prepare(true, Stop::Backward);
        let b: Vec<f64> = (0..n).map(|i| ((i * 7919) % 13) as f64 - 6.0).collect();
        let mut work = Workspace::default();
        for transpose in [false, true] {
            let (mut got, mut want) = (vec![0.0; n], vec![0.0; n]);
            kept.apply(&b, &mut got, transpose);
            new.apply(&b, &mut want, transpose);
            assert_eq!(got, want, "A, transpose {transpose}");
            kept.precondition(&b, &mut got, transpose);
            old.precondition(&b, &mut want, transpose);
            assert_eq!(got, want, "factors, transpose {transpose}");
            let mut x = vec![0.0; n];
            gmres(&kept, &b, &mut x, transpose, 1e-11, 2000, Stop::Rhs, &mut work).unwrap();
            let res = dense_residual(&new, &x, &b, transpose) / 6.0;
            assert!(res <= 1e-11, "transpose {transpose}: {res}");
        }
    }

    #[test]
    fn ilu_bicgstab_solves_discounted_undiscounted_and_signed_grids_both_ways() {
        let mut work = Workspace::default();
        let m_side = 30;
        let n = m_side * m_side;
        for (alpha, signed) in [(0.9, false), (0.9, true), (0.999, false)] {
            let (row_ptr, col, p, _) = grid_p(m_side, signed, 7);
            let m = ready(n, (&row_ptr, &col), &p, None, alpha);
            let b: Vec<f64> = (0..n).map(|i| ((i * 7919) % 13) as f64 - 6.0).collect();
            for transpose in [false, true] {
                let mut x = b.clone();
                let st =
                    bicgstab(&m, &b, &mut x, transpose, 1e-11, 2000, Stop::Rhs, &mut work).unwrap();
                let res = dense_residual(&m, &x, &b, transpose) / 6.0;
                assert!(res <= 1e-11, "α {alpha} signed {signed} transpose {transpose}: {res}");
                assert!(st.iterations < 200, "ILU(0) should make this quick: {}", st.iterations);
            }
        }
    }

    /// ILU(k): with k ≥ n the fill is complete and the factors are A's exact LU (these
    /// rows are diagonally dominant, so no pivoting is needed): the preconditioner inverts
    /// A, both ways. With k = 1 the pattern grows, A x is the same bit for bit (the fill
    /// holds explicit zeros of A), and on a grid whose chain escapes slowly (α = 0.999)
    /// BiCGSTAB and GMRES need fewer iterations than with ILU(0).
    #[test]
    fn ilu_k_tends_to_the_exact_lu_and_ilu1_needs_fewer_iterations_than_ilu0() {
        let m_side = 16;
        let n = m_side * m_side;
        let (row_ptr, col, p, _) = grid_p(m_side, false, 5);
        let make =
            |fill: usize, alpha: f64| ready_filled(n, (&row_ptr, &col), &p, None, alpha, fill);
        let b: Vec<f64> = (0..n).map(|i| ((i * 7919) % 13) as f64 - 6.0).collect();
        let full = make(n, 0.95);
        for transpose in [false, true] {
            let (mut ab, mut back) = (vec![0.0; n], vec![0.0; n]);
            full.apply(&b, &mut ab, transpose);
            full.precondition(&ab, &mut back, transpose);
            for (x, y) in back.iter().zip(&b) {
                assert!((x - y).abs() < 1e-10, "complete fill, transpose {transpose}: {x} vs {y}");
            }
        }
        let (zero, one) = (make(0, 0.999), make(1, 0.999));
        assert!(one.col.len() > zero.col.len() && full.col.len() > one.col.len());
        let mut work = Workspace::default();
        for transpose in [false, true] {
            let (mut a0, mut a1) = (vec![0.0; n], vec![0.0; n]);
            zero.apply(&b, &mut a0, transpose);
            one.apply(&b, &mut a1, transpose);
            assert_eq!(a0, a1, "A x, transpose {transpose}");
            let mut iterations = |m: &BlockMatrix, krylov: Solver| {
                let mut x = b.clone();
                let st = krylov(m, &b, &mut x, transpose, 1e-10, 5000, Stop::Rhs, &mut work);
                assert!(dense_residual(m, &x, &b, transpose) / 6.0 <= 1e-10);
                st.unwrap().iterations
            };
            for (krylov, name) in [(bicgstab as Solver, "BiCGSTAB"), (gmres as Solver, "GMRES")] {
                let (i0, i1) = (iterations(&zero, krylov), iterations(&one, krylov));
                assert!(i1 < i0, "{name}, transpose {transpose}: ILU(1) {i1} against ILU(0) {i0}");
            }
        }
    }

    #[test]
    fn jacobi_solves_discounted_and_signed_grids_both_ways() {
        let mut work = Workspace::default();
        let m_side = 20;
        let n = m_side * m_side;
        for (alpha, signed) in [(0.9, false), (0.9, true)] {
            let (row_ptr, col, p, _) = grid_p(m_side, signed, 3);
            let m = ready(n, (&row_ptr, &col), &p, None, alpha);
            let b: Vec<f64> = (0..n).map(|i| ((i * 7919) % 13) as f64 - 6.0).collect();
            for transpose in [false, true] {
                let mut x = b.clone();
                jacobi(&m, &b, &mut x, transpose, 1e-11, 5000, Stop::Rhs, &mut work).unwrap();
                let res = dense_residual(&m, &x, &b, transpose) / 6.0;
                assert!(res <= 1e-11, "α {alpha} signed {signed} transpose {transpose}: {res}");
            }
        }
        // Undiscounted with no escape is singular: Jacobi must say it did not converge.
        let (row_ptr, col, p, _) = grid_p(m_side, false, 3);
        let m = ready(n, (&row_ptr, &col), &p, None, 1.0);
        let b = vec![1.0; n];
        let mut x = b.clone();
        assert!(matches!(
            jacobi(&m, &b, &mut x, false, 1e-11, 50, Stop::Rhs, &mut work),
            Err(SolverError::NotConverged { .. })
        ));
    }
}
