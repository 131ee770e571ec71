//! One iterative diagonal block of a system matrix A = I − αP: its own compressed-row
//! copy in level order (which the products read), and its ILU(k) factors
//! ([`super::ilu`]) stored once, at the fixed width that the triangular sweeps read,
//! refreshed from the system's current P.
//!
//! ```text
//!   block-local CSR (columns sorted, diagonal explicit)
//!   row i: col[row_ptr[i]..row_ptr[i+1]]   a = A values   entry e of the factors: fv[slot(i, e)]
//!   fv = [ L̃ by rows (fixed width, overflow) | Ũ by rows (the same) | 1/Ũ_ii ]
//! ```

use super::band::rcm_order_of_rows;
use super::ellpack::Rows;
use super::ilu::{self, FILL, FactorValue};
use super::kernels::{Stop, max_abs_diff, norm_inf};
use crate::IluOrder;
use std::cell::Cell;
use std::ops::Range;

/// The system's current values that A is made from: P (by the global CSR's slots) and
/// A's diagonal (by the system's index).
#[derive(Copy, Clone)]
pub(crate) struct Values<'v> {
    pub p: &'v [f64],
    pub a_diag: &'v [f64],
}

/// Where each entry of a block's pattern takes its value in the global CSR of P: the
/// offset into its row there, one byte an entry, where every row is shorter than 255
/// entries (a grid's have at most 9), and the slot itself otherwise; none for the fill of
/// ILU(k). (At four bytes an entry, the two systems' had been 176 MB at N = 1000.)
enum Sources {
    /// The global slot where each row (in level order) starts, and the offsets into it;
    /// [`Sources::NO_OFFSET`] for fill. (The row starts are held, not looked up: in
    /// level order the global rows are read out of order.)
    Offset(Vec<u32>, Vec<u8>),
    /// Slots; [`FILL`] for fill.
    Slot(Vec<u32>),
}

impl Sources {
    const NO_OFFSET: u8 = u8::MAX;

    /// The sources of the entries `src` (slots in the global CSR `row_ptr`, [`FILL`] for
    /// fill) of the rows `lrp` in level order (`order`, of the block from global row
    /// `start`).
    fn new(src: Vec<u32>, lrp: &[u32], order: &[u32], start: usize, row_ptr: &[usize]) -> Self {
        let mut off = vec![Self::NO_OFFSET; src.len()];
        let mut bases = Vec::with_capacity(order.len());
        for (p, &i) in order.iter().enumerate() {
            let base = row_ptr[start + i as usize];
            bases.push(base as u32);
            for e in lrp[p] as usize..lrp[p + 1] as usize {
                if src[e] == FILL {
                    continue;
                }
                match u8::try_from(src[e] as usize - base) {
                    Ok(o) if o != Self::NO_OFFSET => off[e] = o,
                    _ => return Sources::Slot(src),
                }
            }
        }
        Sources::Offset(bases, off)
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
/// The ILU is made in the *base order* ([`IluOrder`]): the block's own, or reverse
/// Cuthill–McKee on its pattern ([`base_order`]), which does not depend on the model's
/// numbering. That numbering can scatter a block: at N = 300 the Q system's first
/// large block (89 999 states) had 17 levels (below) where the others had 345–598, and
/// there the ILU(0) was a weaker preconditioner and its sweeps and products lost
/// locality (its quasi-Newton solves took three times those of the other blocks, at as
/// many iterations).
///
/// The unknowns are held in *level order*: level(i) is one more than the largest level
/// of the neighbours of i placed before it in the base order, in the symmetrised
/// pattern, and the rows are sorted by (level, place in the base order). Every pair of
/// coupled unknowns keeps its relative order, so L̃ and Ũ are those of the base order
/// (the same elimination, up to the order of independent additions), but the rows of
/// one level do not depend on each other in the triangular sweeps: the processor
/// overlaps them, where in grid order each row waited for the one before (on a grid the
/// levels are anti-diagonals). With the fixed-width [`Rows`] this made the triangular
/// solves on the generated grids' large blocks much faster and the products a little
/// (the product's numbering keeps less locality than a grid's). Vectors given to
/// [`BlockMatrix::apply`], [`BlockMatrix::precondition`] and the solvers are in level
/// order: [`BlockMatrix::to_level_order`] and [`BlockMatrix::to_block_order`] convert.
pub(crate) struct BlockMatrix {
    pub(super) n: usize,
    /// The system's index of the block's first unknown (block-local index 0).
    start: usize,
    /// Level position → block-local index.
    order: Vec<u32>,
    row_ptr: Vec<u32>,
    col: Vec<u32>,
    /// For each entry, where its value is in the global CSR of P.
    src: Sources,
    pub(super) diag: Vec<u32>,
    /// The entry of each column of the row being eliminated, and the row's values in
    /// `f64` ([`ilu::factorize`]; kept, so that a factorisation allocates nothing).
    pos: Vec<u32>,
    row: Vec<f64>,
    /// Values of A.
    pub(super) a: Vec<f64>,
    /// The layout of the factors by rows in `fv`, L̃ strictly below the diagonal (unit
    /// diagonal implied) and Ũ strictly above, for the sweeps with A and with Aᵀ; made by
    /// the first [`BlockMatrix::refresh`] (a block that is never solved never holds them)
    /// and given back with the values.
    pub(super) views: Option<Views>,
    /// The factors' values, in the slots of `views`, and 1 / Ũ_ii after them, in `f32`
    /// ([`FactorValue`]); empty until the first refresh, and after
    /// [`BlockMatrix::release_values`].
    fv: Vec<FactorValue>,
    /// What no longer matches the current P ([`BlockMatrix::mark_stale`],
    /// [`BlockMatrix::update`]).
    stale: Stale,
    /// ‖A‖∞ and ‖Aᵀ‖∞ (largest absolute row and column sums), for [`Stop::Backward`],
    /// once computed.
    norm: [Option<f64>; 2],
}

/// Products ([`BlockMatrix::apply`]) and preconditioner applications
/// ([`BlockMatrix::precondition`]) made on one thread, of any block, since it started
/// ([`calls`]).
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq)]
pub(crate) struct Calls {
    pub products: u64,
    pub preconditions: u64,
}

thread_local! {
    /// This thread's [`Calls`]. Per thread, not per block: ȳ and ψ are solved side by
    /// side on one system, on two threads reading the same blocks. A Krylov solve runs on
    /// one thread from start to end and calls into no thread pool (where a pool thread
    /// waits, it may run another task, another test's too, but not inside such a solve),
    /// so the difference of two readings around it is its own.
    static CALLS: Cell<Calls> = const { Cell::new(Calls { products: 0, preconditions: 0 }) };
}

/// The products and preconditioner applications made on this thread so far, for the
/// systems' work counts ([`crate::SystemStats::product_rows`]).
pub(crate) fn calls() -> Calls {
    CALLS.with(Cell::get)
}

impl BlockMatrix {
    /// The pattern of the block `range` of the global CSR (`row_ptr`, `col`; diagonal
    /// entries explicit, columns sorted), with the fill of ILU(`fill`): 0 keeps the
    /// pattern of A; k > 0 adds the entries of level of fill at most k (Saad §10.3.3: an
    /// entry of A has level 0, and eliminating with row k gives entry (i, j) the level
    /// lev(i, k) + lev(k, j) + 1), computed in the level order below. A holds explicit
    /// zeros there (its products and norms are unchanged, at the cost of the zeros).
    pub(crate) fn new(
        range: Range<usize>,
        row_ptr: &[usize],
        col: &[u32],
        fill: usize,
        ilu_order: IluOrder,
    ) -> Self {
        let n = range.len();
        let (order, inv) = level_order(&range, row_ptr, col, ilu_order);
        let pattern = ilu::Pattern::new(&range, row_ptr, col, &order, &inv, fill);
        let ilu::Pattern { row_ptr: lrp, col: lcol, src, diag } = pattern;
        let nnz = lcol.len();
        let src = Sources::new(src, &lrp, &order, range.start, row_ptr);
        Self {
            n,
            start: range.start,
            order,
            row_ptr: lrp,
            col: lcol,
            src,
            diag,
            pos: Vec::new(),
            row: Vec::new(),
            a: vec![0.0; nnz],
            views: None,
            fv: Vec::new(),
            stale: Stale::All,
            norm: [None; 2],
        }
    }

    /// Makes the storage of A's values, of the factors' layout and of their values,
    /// where not made yet or given back: called where P_x is set, on the thread that
    /// sets it, so that a solve on another thread allocates nothing (what a thread frees
    /// stays with its own arena of the allocator).
    pub(crate) fn make_storage(&mut self) {
        if self.views.is_none() {
            self.views = Some(Views::new(self.n, &self.row_ptr, &self.col, &self.diag));
            self.pos = vec![ilu::NO_SLOT; self.n];
        }
        if self.a.is_empty() {
            self.a = vec![0.0; self.col.len()];
        }
        if self.fv.is_empty() {
            // Zeros: the padding slots are never written. The factors' slots, then the
            // inverted diagonal's.
            let d0 = self.views.as_ref().map_or(0, |v| v.d0);
            self.fv = vec![0.0; d0 + self.n];
        }
    }

    /// Gives back the values of A and of its factors, and the factors' fixed-width layout,
    /// which the next [`BlockMatrix::update`] makes again (the block is marked stale): for
    /// a system that is idle while the other's solves run. The pattern stays. (At N = 1000
    /// the ȳ system's layouts, kept, were 240 MB of the Q solves' peak; made again, they
    /// cost two passes over the pattern per ȳ solve.)
    pub(crate) fn release_values(&mut self) {
        self.a = Vec::new();
        self.fv = Vec::new();
        self.views = None;
        self.pos = Vec::new();
        self.norm = [None; 2];
        self.stale = Stale::All;
    }

    /// Bytes of values held: those of A and of the factors.
    #[cfg(test)]
    pub(crate) fn values_held(&self) -> usize {
        self.a.capacity() * size_of::<f64>() + self.fv.capacity() * size_of::<FactorValue>()
    }

    /// The stored factors widened to `f64`, by entries of the pattern in level order:
    /// (row, column, value), L̃ strictly below the diagonal and Ũ on and above it (Ũ_ii as
    /// 1 / the stored 1 / Ũ_ii).
    #[cfg(test)]
    pub(crate) fn factors(&self) -> Vec<(usize, usize, f64)> {
        let views = self.views.as_ref().expect("refreshed");
        let mut out = Vec::with_capacity(self.col.len());
        for p in 0..self.n {
            for e in self.row_ptr[p] as usize..self.row_ptr[p + 1] as usize {
                let c = self.col[e] as usize;
                let v = if c == p {
                    1.0 / f64::from(self.fv[views.d0 + p])
                } else {
                    f64::from(self.fv[views.slot(&self.row_ptr, &self.diag, p, e)])
                };
                out.push((p, c, v));
            }
        }
        out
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

    /// Copies A = I − αP from the global values `p` and computes the ILU(k) factors
    /// (Saad, Algorithm 10.4) of A, or of I − αP' when `p_prec` gives other values P' of
    /// the same pattern (a signed Newton matrix preconditioned by a nearby M-matrix, whose
    /// ILU(0) is stable where that of the signed matrix is not), in `f64` and stored in
    /// `f32` ([`ilu::factorize`]). A zero pivot is replaced by a tiny one: the
    /// preconditioner stays usable and the Krylov methods still check the true residual.
    pub(crate) fn refresh(&mut self, p: Values, p_prec: Option<&[f64]>, alpha: f64) {
        // Makes the storage too.
        self.refresh_keeping_preconditioner(p, alpha);
        let (mut fv, mut pos, mut row) = (
            std::mem::take(&mut self.fv),
            std::mem::take(&mut self.pos),
            std::mem::take(&mut self.row),
        );
        if let Some(views) = self.views.as_ref() {
            let pattern = (&self.row_ptr[..], &self.col[..], &self.diag[..]);
            let slots = (|i, k| views.l.slot(i, k), |i, k| views.u.slot(i, k));
            let work = (&mut pos[..], &mut row);
            match p_prec {
                // The entries of I − αP' (the diagonal's too from P').
                Some(pp) => {
                    let value = |i: usize, e: usize| {
                        let v = self.source(i, e).map_or(0.0, |s| -alpha * pp[s]);
                        if self.diag[i] as usize == e { v + 1.0 } else { v }
                    };
                    ilu::factorize(&mut fv, pattern, slots, views.d0, value, work);
                }
                None => {
                    let a = &self.a;
                    ilu::factorize(&mut fv, pattern, slots, views.d0, |_, e| a[e], work);
                }
            }
        }
        (self.fv, self.pos, self.row) = (fv, pos, row);
    }

    /// As [`BlockMatrix::refresh`] for A alone: the ILU(0) factors stay those of the
    /// last full refresh, a preconditioner for a nearby matrix.
    pub(crate) fn refresh_keeping_preconditioner(&mut self, p: Values, alpha: f64) {
        self.make_storage();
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
    pub(crate) fn update(&mut self, p: Values, p_prec: Option<&[f64]>, alpha: f64) -> bool {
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

    /// The entries of A = I − α·`p` in the block's pattern into `out`, the diagonal ones
    /// from `a_diag` (the system's diagonal of A, by the system's index).
    fn fill(&self, out: &mut [f64], p: Values, alpha: f64) {
        match &self.src {
            Sources::Offset(bases, off) => {
                for (i, &base) in bases.iter().enumerate() {
                    let row = &p.p[base as usize..];
                    let entries = self.row_ptr[i] as usize..self.row_ptr[i + 1] as usize;
                    for (o, &k) in out[entries.clone()].iter_mut().zip(&off[entries]) {
                        *o = if k == Sources::NO_OFFSET { 0.0 } else { -alpha * row[k as usize] };
                    }
                }
            }
            Sources::Slot(slot) => {
                for (o, &s) in out.iter_mut().zip(slot) {
                    *o = if s == FILL { 0.0 } else { -alpha * p.p[s as usize] };
                }
            }
        }
        self.diag.iter().zip(&self.order).for_each(|(&d, &i)| {
            out[d as usize] = p.a_diag[self.start + i as usize];
        });
    }

    /// The slot in the global CSR of entry e, in row i, of the pattern; none for fill.
    #[inline(always)]
    fn source(&self, i: usize, e: usize) -> Option<usize> {
        match &self.src {
            Sources::Offset(bases, off) => {
                (off[e] != Sources::NO_OFFSET).then(|| bases[i] as usize + off[e] as usize)
            }
            Sources::Slot(slot) => (slot[e] != FILL).then_some(slot[e] as usize),
        }
    }

    /// Makes ready what a solve with A (or Aᵀ) reads beyond the factors: with
    /// [`Stop::Backward`] the norm that it needs, computed on demand.
    pub(crate) fn prepare(&mut self, transpose: bool, stop: Stop) {
        let t = usize::from(transpose);
        if stop == Stop::Backward && self.norm[t].is_none() {
            self.norm[t] = Some(self.norm_inf_of(transpose));
        }
    }

    /// ‖A‖∞ (largest absolute row sum), or ‖Aᵀ‖∞ (largest absolute column sum).
    fn norm_inf_of(&self, transpose: bool) -> f64 {
        let (n, rp, a) = (self.n, &self.row_ptr, &self.a);
        if transpose {
            let mut sums = vec![0.0; n];
            for (&c, v) in self.col.iter().zip(a) {
                sums[c as usize] += v.abs();
            }
            sums.into_iter().fold(0.0, f64::max)
        } else {
            let row = |i: usize| &a[rp[i] as usize..rp[i + 1] as usize];
            (0..n).map(|i| row(i).iter().map(|v| v.abs()).sum()).fold(0.0, f64::max)
        }
    }

    /// y = A x, or Aᵀ x (level order), from the compressed rows: a gather by rows for A, a
    /// scatter by rows for Aᵀ. Each y_j sums its terms in increasing order of the other
    /// index either way, as a gather by columns would. (Fixed-width copies of A for the
    /// two products were as large as the rest of the block and gained little: a product
    /// is a small part of an iteration beside the two triangular sweeps.)
    pub(crate) fn apply(&self, x: &[f64], y: &mut [f64], transpose: bool) {
        CALLS.with(|c| c.set(Calls { products: c.get().products + 1, ..c.get() }));
        let (n, rp, col, a) = (self.n, &self.row_ptr, &self.col, &self.a);
        if transpose {
            y[..n].iter_mut().for_each(|v| *v = 0.0);
            for i in 0..n {
                let xi = x[i];
                for e in rp[i] as usize..rp[i + 1] as usize {
                    y[col[e] as usize] += a[e] * xi;
                }
            }
        } else {
            for (i, yi) in y.iter_mut().enumerate().take(n) {
                let mut acc = 0.0;
                for e in rp[i] as usize..rp[i + 1] as usize {
                    acc += a[e] * x[col[e] as usize];
                }
                *yi = acc;
            }
        }
    }

    /// z = (L̃Ũ)⁻¹ r, or (L̃Ũ)⁻ᵀ r (level order); `z` may not alias `r`.
    pub(crate) fn precondition(&self, r: &[f64], z: &mut [f64], transpose: bool) {
        CALLS.with(|c| c.set(Calls { preconditions: c.get().preconditions + 1, ..c.get() }));
        let n = self.n;
        if n == 0 {
            return;
        }
        let views = self.views.as_ref().expect("BlockMatrix::refresh makes the factors first");
        let (l, u) = (views.l.of(&self.fv), views.u.of(&self.fv));
        let inv_diag = &self.fv[views.d0..views.d0 + n];
        let inv_diag = |i: usize| f64::from(inv_diag[i]);
        if transpose {
            // Ũᵀ w = r forward, then L̃ᵀ z = w backward, each by the rows of the factor: an
            // unknown, once final, is scattered into the later ones (a gather by columns
            // needed a second, transposed copy of the factors). Ũᵀ's subtractions come in
            // the gather's order; L̃ᵀ's in the reverse.
            z[..n].copy_from_slice(&r[..n]);
            for i in 0..n {
                let wi = z[i] * inv_diag(i);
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
            z[n - 1] *= inv_diag(n - 1);
            for i in (0..n - 1).rev() {
                z[i] = u.sub_row(i, z[i], z) * inv_diag(i);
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
        max_abs_diff(b, work) / scale
    }
}

/// The order the block's ILU is made in: reverse Cuthill–McKee on the block's pattern
/// ([`rcm_order_of_rows`]), block-local indices, `order[k]` the k-th.
pub(super) fn base_order(range: &Range<usize>, row_ptr: &[usize], col: &[u32]) -> Vec<u32> {
    let b0 = range.start;
    let row = |i: usize| {
        col[row_ptr[b0 + i]..row_ptr[b0 + i + 1]]
            .iter()
            .filter(|&&c| range.contains(&(c as usize)))
            .map(move |&c| c - b0 as u32)
    };
    rcm_order_of_rows(range.len(), row).into_iter().map(|i| i as u32).collect()
}

/// The level order of the block `range` of the global CSR (see [`BlockMatrix`]):
/// level position → block-local index, and its inverse.
fn level_order(
    range: &Range<usize>,
    row_ptr: &[usize],
    col: &[u32],
    ilu_order: IluOrder,
) -> (Vec<u32>, Vec<u32>) {
    let b0 = range.start;
    let n = range.len();
    let in_block = |e: &usize| range.contains(&(col[*e] as usize));
    let base = match ilu_order {
        IluOrder::Own => (0..n as u32).collect(),
        IluOrder::ReverseCuthillMckee => base_order(range, row_ptr, col),
    };
    let mut rank = vec![0u32; n];
    for (k, &i) in base.iter().enumerate() {
        rank[i as usize] = k as u32;
    }
    // Levels in the base order: a row's level is final once the rows before it are done
    // (each raises the levels of its later neighbours as it goes).
    let mut level = vec![0u32; n];
    for &i in &base {
        let i = i as usize;
        let neighbours =
            (row_ptr[b0 + i]..row_ptr[b0 + i + 1]).filter(in_block).map(|e| col[e] as usize - b0);
        let l = neighbours
            .clone()
            .filter(|&j| rank[j] < rank[i])
            .fold(level[i], |l, j| l.max(level[j] + 1));
        level[i] = l;
        for j in neighbours.filter(|&j| rank[j] > rank[i]) {
            level[j] = level[j].max(l + 1);
        }
    }
    // Rows sorted by (level, place in the base order): a counting sort.
    let n_levels = level.iter().max().map_or(0, |&l| l as usize + 1);
    let mut start = vec![0usize; n_levels + 1];
    level.iter().for_each(|&l| start[l as usize + 1] += 1);
    for l in 0..n_levels {
        start[l + 1] += start[l];
    }
    let mut order = vec![0u32; n];
    let mut inv = vec![0u32; n];
    for &i in &base {
        let p = &mut start[level[i as usize] as usize];
        order[*p] = i;
        inv[i as usize] = *p as u32;
        *p += 1;
    }
    (order, inv)
}

/// The fixed-width layout of a block's factors in level order (see
/// [`BlockMatrix::views`]): L̃ and Ũ (without the diagonal) by rows, then 1 / Ũ_ii; each
/// entry's slot follows from its place in its row (`Views::slot`, a test helper).
pub(super) struct Views {
    pub(super) l: Rows,
    pub(super) u: Rows,
    /// The slot of 1 / Ũ_00; the last slot is that of 1 / Ũ_(n−1)(n−1).
    d0: usize,
}

impl Views {
    /// The layout of the pattern (`lrp`, `lcol`, `diag`; `n` rows, columns sorted, the
    /// diagonal explicit): row p's entries left of `diag[p]` are L̃'s, right of it Ũ's.
    fn new(n: usize, lrp: &[u32], lcol: &[u32], diag: &[u32]) -> Self {
        // Padding reads (in the sweeps with A) a finite value computed before the row:
        // the first (last) unknown in the forward (backward) sweep, whose own row is
        // computed apart; in the sweeps with Aᵀ it subtracts 0 from that unknown.
        let last = n.saturating_sub(1) as u32;
        let l = Rows::new(n, |p| &lcol[lrp[p] as usize..diag[p] as usize], |_| 0, 0);
        let u =
            Rows::new(n, |p| &lcol[diag[p] as usize + 1..lrp[p + 1] as usize], |_| last, l.end());
        let d0 = u.end();
        Self { l, u, d0 }
    }

    /// The slot of entry e, in row p, of the pattern (`lrp`, `diag`) the layout was made
    /// from.
    #[cfg(test)]
    fn slot(&self, lrp: &[u32], diag: &[u32], p: usize, e: usize) -> usize {
        let d = diag[p] as usize;
        match e.cmp(&d) {
            std::cmp::Ordering::Less => self.l.slot(p, e - lrp[p] as usize),
            std::cmp::Ordering::Equal => self.d0 + p,
            std::cmp::Ordering::Greater => self.u.slot(p, e - d - 1),
        }
    }
}

#[cfg(test)]
mod tests;
