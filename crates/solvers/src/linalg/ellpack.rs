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

/// Rows of (column, entry) pairs, compressed: row i's are
/// `entries[ptr[i]..ptr[i + 1]]`, in column order. The input of [`Rows::new`], made in one
/// allocation per array (a vector per row cost more in allocation and freeing than the
/// rest of a block's set-up).
#[derive(Default)]
pub(crate) struct EntryRows {
    pub(crate) ptr: Vec<u32>,
    pub(crate) entries: Vec<(u32, u32)>,
}

impl EntryRows {
    /// The rows of `n` rows from (row, column, entry) triples given twice by `each` (a
    /// count, then a fill: a counting sort), each row's in the order given.
    pub(crate) fn collect(n: usize, each: impl Fn(&mut dyn FnMut(usize, u32, u32))) -> Self {
        let mut ptr = vec![0u32; n + 1];
        each(&mut |i, _, _| ptr[i + 1] += 1);
        for i in 0..n {
            ptr[i + 1] += ptr[i];
        }
        let mut next: Vec<u32> = ptr[..n].to_vec();
        let mut entries = vec![(0u32, 0u32); ptr[n] as usize];
        each(&mut |i, c, entry| {
            entries[next[i] as usize] = (c, entry);
            next[i] += 1;
        });
        Self { ptr, entries }
    }

    /// Number of rows.
    pub(crate) fn n(&self) -> usize {
        self.ptr.len().saturating_sub(1)
    }

    /// Row i's (column, entry) pairs.
    pub(crate) fn row(&self, i: usize) -> &[(u32, u32)] {
        &self.entries[self.ptr[i] as usize..self.ptr[i + 1] as usize]
    }
}

impl Rows {
    /// The layout of `entries` (row i's (column, entry) pairs in column order) from slot
    /// `off` of the value array: `slot[entry]` is set to each entry's slot. Padding reads
    /// column `pad(i)`, which must hold a finite value when row i is computed; its slots
    /// are never written, so they keep the array's initial 0. The slots used end at
    /// [`Rows::end`].
    pub(crate) fn new(
        entries: &EntryRows,
        pad: impl Fn(usize) -> u32,
        off: usize,
        slot: &mut [u32],
    ) -> Self {
        let n = entries.n();
        let len = |i: usize| entries.row(i).len();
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
            let e = entries.row(i);
            for k in 0..w {
                rows.col[i * w + k] = match e.get(k) {
                    Some(&(c, entry)) => {
                        slot[entry as usize] = (off + i * w + k) as u32;
                        c
                    }
                    None => pad(i),
                };
            }
            for &(c, entry) in e.iter().skip(w) {
                slot[entry as usize] = (rows.ov_off + rows.ov_col.len()) as u32;
                rows.ov_col.push(c);
            }
            rows.ov_ptr.push(rows.ov_col.len() as u32);
        }
        rows.ov_col.shrink_to_fit();
        rows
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
