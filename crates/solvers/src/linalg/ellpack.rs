//! Sparse rows at a fixed width (ELLPACK) with a compressed-row overflow: the storage of
//! the iterative blocks' ILU factors for the triangular sweeps.

/// The rows of a sparse matrix (or of one triangle of it) at a fixed width w
/// (ELLPACK): row i's first w entries in slots i·w..(i+1)·w, short rows padded with
/// zeros, the entries beyond w (rare: w is chosen so that at most 1/32 of the rows
/// overflow) in a compressed-row overflow. A loop over a constant w is one the branch
/// predictor learns; the compressed-row loop over rows of 1 to 5 entries was not, and the
/// level-ordered ILU(0) sweeps on a grid were much faster at fixed width.
#[derive(Default)]
pub(crate) struct Rows {
    w: usize,
    col: Vec<u32>,
    val: Vec<f64>,
    /// Where each slot's value comes from in the value array given to [`Rows::load`]
    /// (padding: a slot of that array that holds 0).
    src: Vec<u32>,
    ov_ptr: Vec<u32>,
    pub(crate) ov_col: Vec<u32>,
    ov_val: Vec<f64>,
    ov_src: Vec<u32>,
}

/// Rows of (column, source slot) pairs, compressed: row i's are
/// `entries[ptr[i]..ptr[i + 1]]`, in column order. The input of [`Rows::new`], made in one
/// allocation per array (a vector per row cost more in allocation and freeing than the
/// rest of a block's set-up).
#[derive(Default)]
pub(crate) struct EntryRows {
    pub(crate) ptr: Vec<u32>,
    pub(crate) entries: Vec<(u32, u32)>,
}

impl EntryRows {
    /// The rows of `n` rows from (row, column, slot) triples given twice by `each` (a
    /// count, then a fill: a counting sort), each row's in the order given.
    pub(crate) fn collect(n: usize, each: impl Fn(&mut dyn FnMut(usize, u32, u32))) -> Self {
        let mut ptr = vec![0u32; n + 1];
        each(&mut |i, _, _| ptr[i + 1] += 1);
        for i in 0..n {
            ptr[i + 1] += ptr[i];
        }
        let mut next: Vec<u32> = ptr[..n].to_vec();
        let mut entries = vec![(0u32, 0u32); ptr[n] as usize];
        each(&mut |i, c, slot| {
            entries[next[i] as usize] = (c, slot);
            next[i] += 1;
        });
        Self { ptr, entries }
    }

    /// Number of rows.
    pub(crate) fn n(&self) -> usize {
        self.ptr.len().saturating_sub(1)
    }

    /// Row i's (column, slot) pairs.
    pub(crate) fn row(&self, i: usize) -> &[(u32, u32)] {
        &self.entries[self.ptr[i] as usize..self.ptr[i + 1] as usize]
    }
}

impl Rows {
    /// `entries`' row i are row i's (column, source slot) pairs in column order; padding
    /// reads column `pad(i)`, which must hold a finite value when row i is computed, and
    /// takes its value from slot `zero`.
    pub(crate) fn new(entries: &EntryRows, pad: impl Fn(usize) -> u32, zero: u32) -> Self {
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
            w,
            col: vec![0; n * w],
            val: vec![0.0; n * w],
            src: vec![zero; n * w],
            ov_ptr: Vec::with_capacity(n + 1),
            ..Default::default()
        };
        rows.ov_ptr.push(0);
        for i in 0..n {
            let e = entries.row(i);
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
        rows.ov_col.shrink_to_fit();
        rows.ov_src.shrink_to_fit();
        rows.ov_val = vec![0.0; rows.ov_col.len()];
        rows
    }

    /// Slot values from `vals` (by [`Rows::src`]).
    pub(crate) fn load(&mut self, vals: &[f64]) {
        self.val.iter_mut().zip(&self.src).for_each(|(v, &s)| *v = vals[s as usize]);
        self.ov_val.iter_mut().zip(&self.ov_src).for_each(|(v, &s)| *v = vals[s as usize]);
    }

    /// acc − Σ_j a_ij·x_j over row i, subtracting in column order.
    #[inline(always)]
    pub(crate) fn sub_row(&self, i: usize, mut acc: f64, x: &[f64]) -> f64 {
        let w = self.w;
        for (v, &c) in self.val[i * w..i * w + w].iter().zip(&self.col[i * w..i * w + w]) {
            acc -= v * x[c as usize];
        }
        for e in self.ov_ptr[i] as usize..self.ov_ptr[i + 1] as usize {
            acc -= self.ov_val[e] * x[self.ov_col[e] as usize];
        }
        acc
    }

    /// z_j −= a_ij·x_i for the entries of row i, in column order (padding subtracts 0·x_i
    /// from the padding column: nothing, for a finite x_i).
    #[inline(always)]
    pub(crate) fn scatter_row(&self, i: usize, xi: f64, z: &mut [f64]) {
        let w = self.w;
        for (v, &c) in self.val[i * w..i * w + w].iter().zip(&self.col[i * w..i * w + w]) {
            z[c as usize] -= v * xi;
        }
        for e in self.ov_ptr[i] as usize..self.ov_ptr[i + 1] as usize {
            z[self.ov_col[e] as usize] -= self.ov_val[e] * xi;
        }
    }
}
