//! Banded LU with partial pivoting for small diagonal blocks of a [`crate::system`]
//! matrix, after a reverse Cuthill–McKee ordering that makes the band narrow.
//!
//! On grid-like blocks of a hundred states (the paper's task) the band is about 10 wide,
//! so a factorisation costs n·kl·(kl+ku) ≈ 20 000 flops: far less than an ILU(0) refresh
//! followed by a Krylov solve, or than a general sparse LU with its set-up per call, and
//! the solve is exact. Partial pivoting keeps it stable for the signed Newton matrices
//! too; the upper band grows from ku to kl + ku, as in LAPACK's `dgbtrf`. Within the
//! band, each row's elimination and back substitution stop at the row's profile (its last
//! column that can be nonzero, tracked through the interchanges and the updates), so the
//! exact zeros of the band beyond it cost nothing: the same values as the full band in
//! fewer operations (the Newton matrices rarely interchange rows, so the profiles stay
//! short).
//!
//! Storage is by rows: row i keeps columns i − kl ..= i + kl + ku at
//! `a[i·w + (j − i + kl)]`, w = 2kl + ku + 1. Row interchanges are applied to the columns
//! from the pivot on (LAPACK's convention), so the multipliers of L stay where they were
//! computed and the solves replay the interchanges in order.
//!
//! ## Reference
//! E. Cuthill and J. McKee, "Reducing the bandwidth of sparse symmetric matrices", 1969;
//! A. George, "Computer implementation of the finite element method", 1971 (the reversal);
//! G. H. Golub and C. F. Van Loan, "Matrix Computations", 4th ed., §4.3 (band LU with
//! partial pivoting).

/// A block-local reverse Cuthill–McKee ordering of the pattern `row_ptr`/`col` (local
/// indices, `n` rows), symmetrised: `order[k]` is the row placed k-th. Each component
/// starts at a vertex of least degree (the first such), and each vertex's unplaced
/// neighbours are queued by degree (ties by index).
pub(crate) fn rcm_order(n: usize, row_ptr: &[usize], col: &[u32]) -> Vec<usize> {
    rcm_order_of_rows(n, |i| col[row_ptr[i]..row_ptr[i + 1]].iter().copied())
}

/// [`rcm_order`] of the pattern whose row i has the columns `row(i)` (local indices).
pub(crate) fn rcm_order_of_rows<I: Iterator<Item = u32>>(
    n: usize,
    row: impl Fn(usize) -> I,
) -> Vec<usize> {
    let (adj_ptr, adj) = symmetrised(n, row);
    let degree = |v: usize| adj_ptr[v + 1] - adj_ptr[v];
    let mut seen = vec![false; n];
    // The breadth-first queue is the order itself: vertices are placed as they are queued.
    let mut order = Vec::with_capacity(n);
    let mut next = Vec::new();
    let mut head = 0;
    while order.len() < n {
        let start = (0..n).filter(|&v| !seen[v]).min_by_key(|&v| degree(v)).unwrap_or(0);
        seen[start] = true;
        order.push(start);
        while head < order.len() {
            let v = order[head];
            head += 1;
            next.clear();
            next.extend(
                adj[adj_ptr[v]..adj_ptr[v + 1]].iter().map(|&u| u as usize).filter(|&u| !seen[u]),
            );
            next.sort_by_key(|&u| degree(u));
            for &u in &next {
                seen[u] = true;
                order.push(u);
            }
        }
    }
    order.reverse();
    order
}

/// The pattern with rows `row(i)` (`n` rows, local indices) made symmetric, without the
/// diagonal, as compressed rows with each row's columns sorted and distinct: the rows
/// (each sorted, where it is not already) merged with their transpose, whose rows come
/// out sorted.
fn symmetrised<I: Iterator<Item = u32>>(
    n: usize,
    row: impl Fn(usize) -> I,
) -> (Vec<usize>, Vec<u32>) {
    let (mut f_ptr, mut f) = (Vec::with_capacity(n + 1), Vec::new());
    f_ptr.push(0);
    for i in 0..n {
        let start = f.len();
        f.extend(row(i).filter(|&j| j as usize != i));
        if !f[start..].is_sorted() {
            f[start..].sort_unstable();
        }
        f_ptr.push(f.len());
    }
    let (t_ptr, t) = super::transpose_pattern(n, &f_ptr, &f);
    let (mut ptr, mut adj) = (Vec::with_capacity(n + 1), Vec::with_capacity(2 * f.len()));
    ptr.push(0);
    for i in 0..n {
        let (a, b) = (&f[f_ptr[i]..f_ptr[i + 1]], &t[t_ptr[i]..t_ptr[i + 1]]);
        let row_start = adj.len();
        let (mut x, mut y) = (0, 0);
        while x < a.len() || y < b.len() {
            let c = if y == b.len() || (x < a.len() && a[x] <= b[y]) {
                x += 1;
                a[x - 1]
            } else {
                y += 1;
                b[y - 1]
            };
            if adj.len() == row_start || adj[adj.len() - 1] != c {
                adj.push(c);
            }
        }
        ptr.push(adj.len());
    }
    (ptr, adj)
}

/// A block as a band matrix in a fixed ordering, with room for its LU factors.
pub(crate) struct BandLu {
    n: usize,
    kl: usize,
    ku: usize,
    /// Band position of each block-local index.
    pub pos: Vec<u32>,
    /// For each entry of the block's pattern (in the order the caller fills them), its slot
    /// in `a`.
    pub slot: Vec<u32>,
    a: Vec<f64>,
    piv: Vec<u32>,
    /// The last column of each band row's pattern (at least the row itself): the rows'
    /// upper profile before elimination.
    ext0: Vec<u32>,
    /// The last column of each row that can be nonzero, during and after the
    /// factorisation (U's row profile): the elimination and the solves skip the band
    /// entries right of it, which are exact zeros.
    ext: Vec<u32>,
    /// The last row of each column of L with a nonzero multiplier (the column itself
    /// where none): the solves' column loops stop there.
    low: Vec<u32>,
}

impl BandLu {
    /// The band structure of the block-local pattern `row_ptr`/`col` in the ordering
    /// `order` (from [`rcm_order`]).
    pub(crate) fn new(n: usize, row_ptr: &[usize], col: &[u32], order: &[usize]) -> Self {
        let mut pos = vec![0u32; n];
        for (k, &v) in order.iter().enumerate() {
            pos[v] = k as u32;
        }
        let (kl, ku) = Self::bandwidths(n, row_ptr, col, order);
        let w = 2 * kl + ku + 1;
        let mut slot = Vec::with_capacity(row_ptr[n]);
        let mut ext0: Vec<u32> = (0..n as u32).collect();
        for i in 0..n {
            let pi = pos[i] as usize;
            for &j in &col[row_ptr[i]..row_ptr[i + 1]] {
                let pj = pos[j as usize] as usize;
                slot.push((pi * w + pj + kl - pi) as u32);
                ext0[pi] = ext0[pi].max(pj as u32);
            }
        }
        let ext = ext0.clone();
        let (a, piv, low) = (vec![0.0; n * w], vec![0; n], vec![0; n]);
        Self { n, kl, ku, pos, slot, a, piv, ext0, ext, low }
    }

    /// Flops of one factorisation, about n·kl·(kl + ku).
    pub(crate) fn cost(n: usize, row_ptr: &[usize], col: &[u32], order: &[usize]) -> usize {
        let (kl, ku) = Self::bandwidths(n, row_ptr, col, order);
        n * kl.max(1) * (kl + ku).max(1)
    }

    /// Lower and upper bandwidths (kl, ku) of the pattern in the ordering `order`.
    fn bandwidths(n: usize, row_ptr: &[usize], col: &[u32], order: &[usize]) -> (usize, usize) {
        let mut pos = vec![0usize; n];
        for (k, &v) in order.iter().enumerate() {
            pos[v] = k;
        }
        let (mut kl, mut ku) = (0usize, 0usize);
        for i in 0..n {
            for &j in &col[row_ptr[i]..row_ptr[i + 1]] {
                let (pi, pj) = (pos[i], pos[j as usize]);
                if pj < pi {
                    kl = kl.max(pi - pj);
                } else {
                    ku = ku.max(pj - pi);
                }
            }
        }
        (kl, ku)
    }

    fn width(&self) -> usize {
        2 * self.kl + self.ku + 1
    }

    /// Zeroes the matrix before the caller adds its entries with [`BandLu::add`].
    pub(crate) fn clear(&mut self) {
        self.a.iter_mut().for_each(|v| *v = 0.0);
    }

    /// Adds `v` to the entry of pattern slot `k`.
    #[inline]
    pub(crate) fn add(&mut self, k: usize, v: f64) {
        self.a[self.slot[k] as usize] += v;
    }

    /// Whether every row has |a_ii| ≥ Σ_{j≠i} |a_ij|. Then Gaussian elimination without
    /// interchanges is stable (the Schur complements stay row diagonally dominant, and
    /// entries grow at most twofold: Wilkinson 1961; Higham, "Accuracy and Stability of
    /// Numerical Algorithms", §9.5): every system I − αP_x with x ≥ 0 and α·Σx ≤ 1.
    fn row_dominant(&self) -> bool {
        let (w, kl) = (self.width(), self.kl);
        // Row i's entries lie in columns i − kl ..= ext0(i) (band slots 0 ..= ext0(i) − i + kl).
        self.a.chunks_exact(w).zip(&self.ext0).enumerate().all(|(i, (row, &e))| {
            let row = &row[..=e as usize + kl - i];
            let off: f64 = row.iter().map(|v| v.abs()).sum::<f64>() - row[kl].abs();
            row[kl].abs() >= off
        })
    }

    /// Factorises in place; `Err(position)` on an exactly singular (or non-finite) pivot.
    /// Without interchanges where the rows are diagonally dominant (the M-matrices of the
    /// quasi-Newton steps and of ȳ): U then keeps the upper bandwidth ku and the
    /// elimination costs about n·kl·ku instead of n·kl·(kl + ku); with partial pivoting
    /// otherwise (Newton's signed systems, where P_w has entries above 1 and a threshold
    /// test of 0.1 on the pivots failed for half of the paper task's Newton matrices).
    pub(crate) fn factorize(&mut self) -> Result<(), usize> {
        self.ext.copy_from_slice(&self.ext0);
        if self.row_dominant() { self.factorize_unpivoted() } else { self.factorize_pivoted() }
    }

    /// Factorises in place a block of I − P_π for a policy π (an M-matrix whose
    /// off-diagonal entries are −P_π ≤ 0), given `out`, the probability of leaving the
    /// block from each row (in band order, overwritten), by the elimination of Grassmann,
    /// Taksar and Heyman: without interchanges, each pivot taken as the sum of what its
    /// reduced row sends elsewhere,
    ///
    /// ```text
    ///   u_kk = out_k + Σ_{j > k} (−a_kj),   out_i += (−a_ik / u_kk)·out_k  (i > k),
    /// ```
    ///
    /// never as a difference: every quantity is a sum of nonnegative terms, so the
    /// factors keep a small relative error however close the chain is to closing (a cycle
    /// left with probability 10⁻²⁰ is solved to full precision, where the subtraction
    /// 1 − P_kk in the plain elimination loses everything). `Err(position)` where a
    /// pivot is 0 (a closed class: the system is singular) or not finite.
    ///
    /// ## Reference
    /// W. K. Grassmann, M. I. Taksar, D. P. Heyman, "Regenerative analysis and steady
    /// state distributions for Markov chains", Operations Research 33, 1985;
    /// C. A. O'Cinneide, "Entrywise perturbation theory and error analysis for Markov
    /// chains", Numer. Math. 65, 1993.
    pub(crate) fn factorize_gth(&mut self, out: &mut [f64]) -> Result<(), usize> {
        self.ext.copy_from_slice(&self.ext0);
        let (n, kl, w) = (self.n, self.kl, self.width());
        for k in 0..n {
            self.piv[k] = k as u32;
            let right = self.ext[k] as usize;
            let row = &self.a[k * w + kl + 1..=k * w + kl + right - k];
            let d = out[k] + row.iter().map(|&v| -v).sum::<f64>();
            if d == 0.0 || !d.is_finite() {
                return Err(k);
            }
            self.a[k * w + kl] = d;
            self.eliminate(k);
            let ok = out[k];
            for i in k + 1..=self.low[k] as usize {
                // The multiplier a_ik / u_kk ≤ 0, stored where a_ik was.
                out[i] -= self.a[i * w + k + kl - i] * ok;
            }
        }
        Ok(())
    }

    /// Elimination without interchanges.
    fn factorize_unpivoted(&mut self) -> Result<(), usize> {
        let (n, kl, ku, w) = (self.n, self.kl, self.ku, self.width());
        let idx = |i: usize, j: usize| i * w + j + kl - i;
        for k in 0..n {
            self.piv[k] = k as u32;
            let d = self.a[idx(k, k)];
            if d == 0.0 || !d.is_finite() {
                return Err(k);
            }
            self.eliminate(k);
        }
        debug_assert!(self.ext.iter().enumerate().all(|(i, &e)| e as usize <= (i + ku).min(n - 1)));
        Ok(())
    }

    /// Step k of the elimination (pivot in place): the multipliers of rows k+1..=k+kl,
    /// and those rows minus multiplier times row k over columns k+1..=ext(k), the last
    /// column of row k that can be nonzero (further right the band holds exact zeros, so
    /// skipping them changes no value); a row so updated can be nonzero up to ext(k).
    fn eliminate(&mut self, k: usize) {
        let (n, kl, w) = (self.n, self.kl, self.width());
        let d = self.a[k * w + kl];
        let right = self.ext[k] as usize;
        let len = right - k;
        self.low[k] = k as u32;
        for i in k + 1..=(k + kl).min(n - 1) {
            let at = i * w + k + kl - i;
            if self.a[at] == 0.0 {
                continue;
            }
            let l = self.a[at] / d;
            self.a[at] = l;
            if l != 0.0 {
                self.low[k] = i as u32;
                self.ext[i] = self.ext[i].max(right as u32);
                // Row i, columns k+1..=right, minus l times the same columns of row k:
                // two contiguous runs of the row-wise storage.
                let (top, bottom) = self.a.split_at_mut(i * w);
                let row_k = &top[k * w + kl + 1..k * w + kl + 1 + len];
                let start = k + 1 + kl - i;
                for (x, &y) in bottom[start..start + len].iter_mut().zip(row_k) {
                    *x -= l * y;
                }
            }
        }
    }

    fn factorize_pivoted(&mut self) -> Result<(), usize> {
        let (n, kl, ku, w) = (self.n, self.kl, self.ku, self.width());
        let idx = |i: usize, j: usize| i * w + j + kl - i;
        for k in 0..n {
            let last = (k + kl).min(n - 1);
            let mut p = k;
            let mut best = self.a[idx(k, k)].abs();
            for i in k + 1..=last {
                let v = self.a[idx(i, k)].abs();
                if v > best {
                    (p, best) = (i, v);
                }
            }
            if best == 0.0 || !best.is_finite() {
                return Err(k);
            }
            self.piv[k] = p as u32;
            if p != k {
                // Rows k and p hold nonzeros up to their profiles only.
                let right = self.ext[k].max(self.ext[p]) as usize;
                for j in k..=right {
                    self.a.swap(idx(k, j), idx(p, j));
                }
                self.ext.swap(k, p);
            }
            self.eliminate(k);
        }
        debug_assert!(
            self.ext.iter().enumerate().all(|(i, &e)| e as usize <= (i + kl + ku).min(n - 1))
        );
        Ok(())
    }

    /// Solves A x = b (or Aᵀ x = b) in place; `x` in band order. The loops run over the
    /// factors' profiles (`ext`, `low`): the band entries outside them are exact zeros,
    /// so the result is that of the full band, in the same order of operations.
    pub(crate) fn solve(&self, x: &mut [f64], transpose: bool) {
        let (n, kl, w) = (self.n, self.kl, self.width());
        // Row i of U right of the diagonal, up to its profile; column k of L below the
        // diagonal, down to its last nonzero (stride w − 1 in the row-wise storage).
        let u_row = |i: usize| &self.a[i * w + kl + 1..=i * w + kl + self.ext[i] as usize - i];
        let l_at = |k: usize, t: usize| (k + 1 + t) * (w - 1) + k + kl;
        let diag = |i: usize| self.a[i * w + kl];
        if !transpose {
            // L with the interchanges, then U.
            for k in 0..n {
                let p = self.piv[k] as usize;
                x.swap(k, p);
                let xk = x[k];
                let m = self.low[k] as usize - k;
                for (t, xi) in x[k + 1..=k + m].iter_mut().enumerate() {
                    *xi -= self.a[l_at(k, t)] * xk;
                }
            }
            for i in (0..n).rev() {
                let mut acc = x[i];
                for (&u, &xj) in u_row(i).iter().zip(&x[i + 1..]) {
                    acc -= u * xj;
                }
                x[i] = acc / diag(i);
            }
        } else {
            // Uᵀ, then Lᵀ with the interchanges in reverse.
            for i in 0..n {
                let xi = x[i] / diag(i);
                x[i] = xi;
                for (xj, &u) in x[i + 1..].iter_mut().zip(u_row(i)) {
                    *xj -= u * xi;
                }
            }
            for k in (0..n).rev() {
                let mut acc = x[k];
                let m = self.low[k] as usize - k;
                for (t, &xi) in x[k + 1..=k + m].iter().enumerate() {
                    acc -= self.a[l_at(k, t)] * xi;
                }
                x[k] = acc;
                let p = self.piv[k] as usize;
                x.swap(k, p);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reverse Cuthill–McKee as first written (a vector of neighbours per vertex and a
    /// queue): the reference for [`rcm_order`] on compressed rows.
    fn rcm_reference(n: usize, row_ptr: &[usize], col: &[u32]) -> Vec<usize> {
        let mut adj: Vec<Vec<u32>> = vec![Vec::new(); n];
        for i in 0..n {
            for &j in &col[row_ptr[i]..row_ptr[i + 1]] {
                let j = j as usize;
                if j != i {
                    adj[i].push(j as u32);
                    adj[j].push(i as u32);
                }
            }
        }
        for a in &mut adj {
            a.sort_unstable();
            a.dedup();
        }
        let mut seen = vec![false; n];
        let mut order = Vec::with_capacity(n);
        let mut queue = std::collections::VecDeque::new();
        while order.len() < n {
            let start = (0..n).filter(|&v| !seen[v]).min_by_key(|&v| adj[v].len()).unwrap_or(0);
            seen[start] = true;
            queue.push_back(start);
            while let Some(v) = queue.pop_front() {
                order.push(v);
                let mut next: Vec<usize> =
                    adj[v].iter().map(|&u| u as usize).filter(|&u| !seen[u]).collect();
                next.sort_by_key(|&u| adj[u].len());
                for u in next {
                    seen[u] = true;
                    queue.push_back(u);
                }
            }
        }
        order.reverse();
        order
    }

    /// [`rcm_order`] on compressed rows places every vertex as the reference does, on
    /// random patterns that are not symmetric, repeat entries, hold their diagonals or
    /// not, and fall into several components (isolated vertices among them).
    #[test]
    fn rcm_order_on_compressed_rows_matches_the_reference() {
        let mut uniform = crate::test_grid::uniform(77);
        for (n, per_row) in [(1, 1), (7, 0), (30, 1), (60, 2), (200, 3), (500, 5)] {
            let (mut row_ptr, mut col) = (vec![0], Vec::new());
            for i in 0..n {
                col.push(i as u32);
                for _ in 0..per_row {
                    // Mostly near neighbours (a band), some far, some repeated.
                    let j = if uniform() < 0.8 {
                        (i + 1 + (uniform() * 4.0) as usize).min(n - 1)
                    } else {
                        (uniform() * n as f64) as usize % n
                    };
                    col.push(j as u32);
                }
                row_ptr.push(col.len());
            }
            // Drop a third of the rows' entries: several components.
            let keep: Vec<bool> = (0..col.len()).map(|_| uniform() > 0.33).collect();
            let (mut rp, mut cl) = (vec![0], Vec::new());
            for i in 0..n {
                for e in row_ptr[i]..row_ptr[i + 1] {
                    if keep[e] {
                        cl.push(col[e]);
                    }
                }
                rp.push(cl.len());
            }
            assert_eq!(rcm_order(n, &rp, &cl), rcm_reference(n, &rp, &cl), "n = {n}");
        }
    }

    /// A dense random matrix's band part on a scrambled grid pattern, solves checked
    /// against the matrix, both ways: with a weak diagonal (0.05 against off-diagonals up
    /// to 0.5), which needs pivoting, and with a dominant one (4 × 0.5), which is
    /// factorised without interchanges and keeps U within the upper bandwidth.
    #[test]
    fn band_lu_solves_a_scrambled_grid_both_ways_with_and_without_pivoting() {
        for (diagonal, pivots) in [(0.05, true), (2.0, false)] {
            band_lu_case(diagonal, pivots);
        }
    }

    fn band_lu_case(diagonal: f64, pivots: bool) {
        let m = 7;
        let n = m * m;
        // A scrambled numbering of an m×m grid, so the natural band is wide.
        let scramble: Vec<usize> = (0..n).map(|i| (i * 17 + 5) % n).collect();
        let mut uniform = crate::test_grid::uniform(12345);
        let mut rnd = move || uniform() - 0.5;
        let mut dense = vec![0.0; n * n];
        let (mut row_ptr, mut col) = (vec![0usize], Vec::new());
        let mut rows: Vec<Vec<usize>> = vec![Vec::new(); n];
        for g in 0..n {
            let nb = crate::test_grid::neighbours(m, g);
            rows[scramble[g]] = nb.iter().map(|&h| scramble[h]).collect();
        }
        for (i, r) in rows.iter_mut().enumerate() {
            r.sort_unstable();
            for &j in r.iter() {
                col.push(j as u32);
                dense[i * n + j] = if j == i { diagonal } else { rnd() };
            }
            row_ptr.push(col.len());
        }
        let order = rcm_order(n, &row_ptr, &col);
        let natural: Vec<usize> = (0..n).collect();
        assert!(
            BandLu::cost(n, &row_ptr, &col, &order) * 4 < BandLu::cost(n, &row_ptr, &col, &natural),
            "RCM narrows the band of a scrambled grid"
        );
        let mut lu = BandLu::new(n, &row_ptr, &col, &order);
        lu.clear();
        for i in 0..n {
            for e in row_ptr[i]..row_ptr[i + 1] {
                lu.add(e, dense[i * n + col[e] as usize]);
            }
        }
        lu.factorize().unwrap();
        let interchanged = lu.piv.iter().enumerate().any(|(k, &p)| p as usize != k);
        assert_eq!(interchanged, pivots, "diagonal {diagonal}: interchanges");
        // U's profile: within ku of the diagonal without interchanges (kl + ku with them),
        // and narrower than the band on some rows (what the profile saves).
        let width = if pivots { lu.kl + lu.ku } else { lu.ku };
        assert!(lu.ext.iter().enumerate().all(|(i, &e)| e as usize <= (i + width).min(n - 1)));
        assert!(lu.ext.iter().enumerate().any(|(i, &e)| (e as usize) < (i + width).min(n - 1)));
        let b: Vec<f64> = (0..n).map(|i| (i % 5) as f64 - 2.0).collect();
        for transpose in [false, true] {
            let mut x = vec![0.0; n];
            for i in 0..n {
                x[lu.pos[i] as usize] = b[i];
            }
            lu.solve(&mut x, transpose);
            let x: Vec<f64> = (0..n).map(|i| x[lu.pos[i] as usize]).collect();
            for i in 0..n {
                let ax: f64 = (0..n)
                    .map(|j| if transpose { dense[j * n + i] } else { dense[i * n + j] } * x[j])
                    .sum();
                assert!(
                    (ax - b[i]).abs() < 1e-10,
                    "diagonal {diagonal} transpose {transpose} row {i}: {ax} vs {}",
                    b[i]
                );
            }
        }
    }

    #[test]
    fn an_exactly_singular_band_is_reported_with_its_position() {
        // [[1, 1], [1, 1]]
        let (row_ptr, col) = (vec![0, 2, 4], vec![0u32, 1, 0, 1]);
        let mut lu = BandLu::new(2, &row_ptr, &col, &[0, 1]);
        lu.clear();
        for e in 0..4 {
            lu.add(e, 1.0);
        }
        assert_eq!(lu.factorize(), Err(1));
    }
}

#[cfg(test)]
mod gth_tests {
    use super::*;

    /// The elimination of Grassmann, Taksar and Heyman on I − P for a substochastic P on a
    /// ring of n states (each moves to its two neighbours and leaves with probability
    /// `leave`): the same solutions as the plain elimination where the chain is far from
    /// closed, and the exact one (by symmetry, ȳ = 1/2 from the state between the two
    /// exits) where it leaves with probability 1e-20, which the plain elimination loses.
    #[test]
    fn gth_elimination_keeps_exits_the_plain_one_loses() {
        let n = 9;
        let (mut row_ptr, mut col) = (vec![0usize], Vec::new());
        for i in 0..n {
            let mut r = [(i + n - 1) % n, i, (i + 1) % n];
            r.sort_unstable();
            col.extend(r.iter().map(|&j| j as u32));
            row_ptr.push(col.len());
        }
        // Exits at states 0 (the "goal" side, b = leave) and 4 (the other side, b = 0);
        // every other state keeps its mass on the ring.
        for (leave, exact) in [(0.3, None), (1e-20, Some(0.5))] {
            let out: Vec<f64> =
                (0..n).map(|i| if i == 0 || i == 4 { leave } else { 0.0 }).collect();
            let b: Vec<f64> = (0..n).map(|i| if i == 0 { leave } else { 0.0 }).collect();
            let order = rcm_order(n, &row_ptr, &col);
            let factor = |gth: bool| {
                let mut lu = BandLu::new(n, &row_ptr, &col, &order);
                lu.clear();
                for i in 0..n {
                    let stay = 1.0 - out[i];
                    for e in row_ptr[i]..row_ptr[i + 1] {
                        let j = col[e] as usize;
                        // Half of what stays to each neighbour; the diagonal: what leaves i.
                        lu.add(e, if j == i { out[i] + stay } else { -0.5 * stay });
                    }
                }
                let mut by_pos = vec![0.0; n];
                for i in 0..n {
                    by_pos[lu.pos[i] as usize] = out[i];
                }
                let ok = if gth { lu.factorize_gth(&mut by_pos) } else { lu.factorize() };
                (lu, ok)
            };
            let solve = |lu: &BandLu| {
                let mut x = vec![0.0; n];
                for i in 0..n {
                    x[lu.pos[i] as usize] = b[i];
                }
                lu.solve(&mut x, false);
                (0..n).map(|i| x[lu.pos[i] as usize]).collect::<Vec<f64>>()
            };
            let (gth, ok) = factor(true);
            ok.unwrap();
            let y = solve(&gth);
            match exact {
                None => {
                    let (plain, ok) = factor(false);
                    ok.unwrap();
                    let z = solve(&plain);
                    for i in 0..n {
                        assert!((y[i] - z[i]).abs() < 1e-14, "state {i}: {} vs {}", y[i], z[i]);
                    }
                }
                Some(half) => {
                    // States 2 and 6 are as far from one exit as from the other.
                    assert!((y[2] - half).abs() < 1e-12, "{y:?}");
                    assert!(y.iter().all(|v| (0.0..=1.0).contains(v)), "{y:?}");
                    let (plain, ok) = factor(false);
                    let lost = ok.is_err() || {
                        let z = solve(&plain);
                        z.iter().any(|v| !v.is_finite()) || (z[2] - half).abs() > 1e-3
                    };
                    assert!(lost, "the plain elimination was expected to lose the exits");
                }
            }
        }
    }
}
