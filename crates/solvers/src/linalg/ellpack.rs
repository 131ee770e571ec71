//! Sparse rows at a fixed width (ELLPACK) with a compressed-row overflow: the storage of
//! the iterative blocks' ILU factors for the triangular sweeps.

use super::ilu::FactorValue;

/// The layout of the rows of a sparse matrix (or of one triangle of it) at a fixed
/// width w (ELLPACK), over a value array held elsewhere: row i's first w entries in the
/// slots `off + i·w .. off + (i+1)·w`, short rows padded with slots that stay 0, the
/// entries beyond w (rare: w is chosen so that at most 1/32 of the rows overflow) in a
/// compressed-row overflow from slot `ov_off`. A loop over a constant w is one the
/// branch predictor learns; the compressed-row loop over rows of 1 to 5 entries was not,
/// and the level-ordered ILU(0) sweeps on a grid were much faster at fixed width. The
/// values are not stored here: the factorisation writes into the slots directly, so the
/// factors exist once (a copy of them in compressed rows, loaded into fixed-width
/// copies before the sweeps, had been a seventh of a full evaluation's memory).
#[derive(Default)]
pub(crate) struct Rows {
    n: usize,
    w: usize,
    col: Vec<u32>,
    off: usize,
    ov_off: usize,
    ov_ptr: Vec<u32>,
    pub(crate) ov_col: Vec<u32>,
}

/// [`Rows`] with their value array: what the sweeps read.
pub(crate) struct RowsOf<'a> {
    rows: &'a Rows,
    val: &'a [FactorValue],
    ov_val: &'a [FactorValue],
}

impl Rows {
    /// The layout of `n` rows (row i's columns, in order, are `row(i)`) from slot `off` of
    /// the value array; [`Rows::slot`] gives each entry's slot. Padding reads column
    /// `pad(i)`, which must hold a finite value when row i is computed; its slots are never
    /// written, so they keep the array's initial 0. The slots used end at [`Rows::end`].
    pub(crate) fn new<'c>(
        n: usize,
        row: impl Fn(usize) -> &'c [u32],
        pad: impl Fn(usize) -> u32,
        off: usize,
    ) -> Self {
        let len = |i: usize| row(i).len();
        let mut count = vec![0usize; (0..n).map(len).max().unwrap_or(0) + 1];
        (0..n).for_each(|i| count[len(i)] += 1);
        // The smallest w with at most n/32 rows longer.
        let (mut w, mut longer) = (count.len() - 1, 0);
        while w > 0 && longer + count[w] <= n / 32 {
            longer += count[w];
            w -= 1;
        }
        let mut rows = Rows {
            n,
            w,
            col: vec![0; n * w],
            off,
            ov_off: off + n * w,
            ov_ptr: Vec::with_capacity(n + 1),
            ..Default::default()
        };
        rows.ov_ptr.push(0);
        for i in 0..n {
            let cols = row(i);
            for k in 0..w {
                rows.col[i * w + k] = cols.get(k).copied().unwrap_or_else(|| pad(i));
            }
            rows.ov_col.extend_from_slice(cols.get(w..).unwrap_or(&[]));
            rows.ov_ptr.push(rows.ov_col.len() as u32);
        }
        rows.ov_col.shrink_to_fit();
        rows
    }

    /// The slot of row i's k-th entry: in the fixed width, or in the overflow. (Computed,
    /// not stored: a slot per entry was as large as the factors' values.)
    #[inline(always)]
    pub(crate) fn slot(&self, i: usize, k: usize) -> usize {
        if k < self.w {
            self.off + i * self.w + k
        } else {
            self.ov_off + self.ov_ptr[i] as usize + (k - self.w)
        }
    }

    /// One past the last slot of the value array these rows use.
    pub(crate) fn end(&self) -> usize {
        self.ov_off + self.ov_col.len()
    }

    /// The rows with the value array `vals` their slots index.
    pub(crate) fn of<'a>(&'a self, vals: &'a [FactorValue]) -> RowsOf<'a> {
        RowsOf {
            rows: self,
            val: &vals[self.off..self.off + self.n * self.w],
            ov_val: &vals[self.ov_off..self.end()],
        }
    }
}

impl RowsOf<'_> {
    /// acc − Σ_j a_ij·x_j over row i, subtracting in column order (in `f64`).
    #[inline(always)]
    pub(crate) fn sub_row(&self, i: usize, mut acc: f64, x: &[f64]) -> f64 {
        let r = self.rows;
        let w = r.w;
        for (v, &c) in self.val[i * w..i * w + w].iter().zip(&r.col[i * w..i * w + w]) {
            acc -= f64::from(*v) * x[c as usize];
        }
        for e in r.ov_ptr[i] as usize..r.ov_ptr[i + 1] as usize {
            acc -= f64::from(self.ov_val[e]) * x[r.ov_col[e] as usize];
        }
        acc
    }

    /// z_j −= a_ij·x_i for the entries of row i, in column order (padding subtracts 0·x_i
    /// from the padding column: nothing, for a finite x_i).
    #[inline(always)]
    pub(crate) fn scatter_row(&self, i: usize, xi: f64, z: &mut [f64]) {
        let r = self.rows;
        let w = r.w;
        for (v, &c) in self.val[i * w..i * w + w].iter().zip(&r.col[i * w..i * w + w]) {
            z[c as usize] -= f64::from(*v) * xi;
        }
        for e in r.ov_ptr[i] as usize..r.ov_ptr[i + 1] as usize {
            z[r.ov_col[e] as usize] -= f64::from(self.ov_val[e]) * xi;
        }
    }
}
