//! The incomplete LU factorisation ILU(k) of an iterative block, A ≈ L̃Ũ with L̃ unit
//! lower and Ũ upper triangular and (L̃Ũ)_ij = A_ij wherever (i, j) is in the pattern:
//! the pattern with the fill of level at most k ([`Pattern::new`]) and the numeric
//! elimination ([`factorize`]). The transposed system is preconditioned with ŨᵀL̃ᵀ from
//! the same factors.
//!
//! ## Reference
//! Y. Saad, "Iterative Methods for Sparse Linear Systems", 2nd ed., SIAM 2003, §10.3
//! (ILU(0), Algorithm 10.4; ILU(k), §10.3.3).

use std::ops::Range;

/// The source slot (in the global P) of an entry that ILU(k) fill added to a block's
/// pattern: its value in A is 0.
pub(crate) const FILL: u32 = u32::MAX;

/// A block's pattern in level order, compressed rows with sorted columns and explicit
/// diagonal, with the fill of ILU(k).
pub(crate) struct Pattern {
    /// Row pointers.
    pub row_ptr: Vec<u32>,
    /// Columns (level positions).
    pub col: Vec<u32>,
    /// For each entry, its slot in the global CSR of P ([`FILL`] for fill; slots fit in
    /// u32 as the system's own do).
    pub src: Vec<u32>,
    /// The entry of each row's diagonal.
    pub diag: Vec<u32>,
}

impl Pattern {
    /// The pattern of the block `range` of the global CSR (`row_ptr`, `col`; diagonal
    /// entries explicit, columns sorted) in the level order `order` (`inv` its inverse),
    /// with the fill of ILU(`fill`): 0 keeps the pattern of A; k > 0 adds the entries of
    /// level of fill at most k (Saad §10.3.3: an entry of A has level 0, and eliminating
    /// with row k gives entry (i, j) the level lev(i, k) + lev(k, j) + 1).
    pub(crate) fn new(
        range: &Range<usize>,
        row_ptr: &[usize],
        col: &[u32],
        order: &[u32],
        inv: &[u32],
        fill: usize,
    ) -> Self {
        let b0 = range.start;
        let n = range.len();
        let in_block = |e: &usize| range.contains(&(col[*e] as usize));
        let mut lrp = Vec::with_capacity(n + 1);
        lrp.push(0);
        let mut lcol = Vec::new();
        let mut src = Vec::new();
        let mut diag = Vec::with_capacity(n);
        let mut row: Vec<(u32, u32)> = Vec::new();
        // For ILU(k): each placed row's entries right of the diagonal with their levels.
        let (mut u_lev, mut u_lev_ptr): (Vec<(u32, usize)>, Vec<usize>) = (Vec::new(), vec![0]);
        // Row p's pattern while its fill is found, dense: level and source entry per
        // column (`ABSENT` off the pattern), the columns present, and the columns left of
        // the diagonal still to eliminate with, smallest first. (A sorted map per row
        // allocated and freed a node per entry, much of a block's set-up.)
        const ABSENT: usize = usize::MAX;
        let (mut lev, mut src_at) =
            if fill > 0 { (vec![ABSENT; n], vec![0u32; n]) } else { (Vec::new(), Vec::new()) };
        let mut present: Vec<u32> = Vec::new();
        let mut pending = std::collections::BinaryHeap::new();
        for (p, &i) in order.iter().enumerate() {
            let g = b0 + i as usize;
            row.clear();
            row.extend(
                (row_ptr[g]..row_ptr[g + 1])
                    .filter(in_block)
                    .map(|e| (inv[col[e] as usize - b0], e as u32)),
            );
            row.sort_unstable_by_key(|x| x.0);
            if fill > 0 {
                // Row p's pattern and levels: column → (source entry, level).
                present.clear();
                for &(c, e) in &row {
                    (lev[c as usize], src_at[c as usize]) = (0, e);
                    present.push(c);
                    if (c as usize) < p {
                        pending.push(std::cmp::Reverse(c));
                    }
                }
                // Each k is final when it is taken: only rows k' < k change its level.
                while let Some(std::cmp::Reverse(k)) = pending.pop() {
                    let lev_ik = lev[k as usize];
                    for &(j, lev_kj) in &u_lev[u_lev_ptr[k as usize]..u_lev_ptr[k as usize + 1]] {
                        let l = lev_ik + lev_kj + 1;
                        let ju = j as usize;
                        if l <= fill && l < lev[ju] {
                            if lev[ju] == ABSENT {
                                src_at[ju] = FILL;
                                present.push(j);
                                if ju < p {
                                    pending.push(std::cmp::Reverse(j));
                                }
                            }
                            lev[ju] = l;
                        }
                    }
                }
                present.sort_unstable();
                row.clear();
                row.extend(present.iter().map(|&c| (c, src_at[c as usize])));
                u_lev.extend(
                    present.iter().filter(|&&c| c as usize > p).map(|&c| (c, lev[c as usize])),
                );
                u_lev_ptr.push(u_lev.len());
                present.iter().for_each(|&c| lev[c as usize] = ABSENT);
            }
            for &(c, e) in &row {
                if c as usize == p {
                    diag.push(lcol.len() as u32);
                }
                lcol.push(c);
                src.push(e);
            }
            lrp.push(lcol.len() as u32);
        }
        // Grown row by row: give back what the doublings left over.
        lcol.shrink_to_fit();
        src.shrink_to_fit();
        Self { row_ptr: lrp, col: lcol, src, diag }
    }
}

/// The numeric ILU elimination (Saad, Algorithm 10.4) into `fv`, which becomes L̃
/// strictly below the diagonal and Ũ above it (the k-th entry of row i's L̃ at slot
/// `slot.0(i, k)`, of its Ũ at `slot.1(i, k)`), with 1 / Ũ_ii at slot `d0 + i` (the
/// sweeps multiply: a division on their dependency chain costs several times a
/// multiplication). `init(i, e)` is the matrix's value at entry e, in row i, of the
/// pattern (`row_ptr`, `col`, `diag`). Row by row, in `f64` in `row` (kept by the caller,
/// so that a factorisation allocates nothing): the multipliers of the row, each followed
/// by its updates of the row's later entries, found through `pos` (one value per row of
/// the block, [`NO_SLOT`] on entry and on return: the entry of each column of the row
/// being eliminated); the finished row is then stored in [`FactorValue`]. A list of the
/// updates made once with the pattern was as large as the factors and saved little time
/// (the factorisation is a few per cent of a Q solve). A zero pivot is replaced by a tiny
/// one: the preconditioner stays usable, and the Krylov methods check the true residual
/// with A in `f64` whatever the factors.
pub(crate) fn factorize(
    fv: &mut [FactorValue],
    (row_ptr, col, diag): (&[u32], &[u32], &[u32]),
    (slot_l, slot_u): (impl Fn(usize, usize) -> usize, impl Fn(usize, usize) -> usize),
    d0: usize,
    init: impl Fn(usize, usize) -> f64,
    (pos, row): (&mut [u32], &mut Vec<f64>),
) {
    for i in 0..diag.len() {
        let (r0, r1) = (row_ptr[i] as usize, row_ptr[i + 1] as usize);
        row.clear();
        row.extend((r0..r1).map(|e| init(i, e)));
        for e in r0..r1 {
            pos[col[e] as usize] = (e - r0) as u32;
        }
        for e in r0..diag[i] as usize {
            let k = col[e] as usize;
            let l_ik = row[e - r0] * f64::from(fv[d0 + k]);
            row[e - r0] = l_ik;
            let dk = diag[k] as usize + 1;
            for f in dk..row_ptr[k + 1] as usize {
                let target = pos[col[f] as usize];
                if target != NO_SLOT {
                    row[target as usize] -= l_ik * f64::from(fv[slot_u(k, f - dk)]);
                }
            }
        }
        let di = diag[i] as usize;
        let mut d = row[di - r0];
        if d.abs() < 1e-14 || !d.is_finite() {
            d = if d < 0.0 { -1e-14 } else { 1e-14 };
        }
        for e in r0..r1 {
            pos[col[e] as usize] = NO_SLOT;
        }
        for e in r0..di {
            fv[slot_l(i, e - r0)] = row[e - r0] as FactorValue;
        }
        for e in di + 1..r1 {
            fv[slot_u(i, e - di - 1)] = row[e - r0] as FactorValue;
        }
        fv[d0 + i] = (1.0 / d) as FactorValue;
    }
}

/// The type the ILU factors are stored in: `f32`, for a preconditioner. The sweeps are
/// bound by memory traffic (8 bytes an entry with its column, not 12), and the factors
/// were the largest values of a system (in `f64`, about 480 MB of the two systems' at
/// N = 1000's peak, with their fixed-width padding); the elimination itself runs in `f64`
/// ([`factorize`]), and so do the sweeps, which widen each value as they read it.
pub(crate) type FactorValue = f32;

/// No slot: a column outside the row being eliminated ([`factorize`]).
pub(crate) const NO_SLOT: u32 = u32::MAX;

#[cfg(test)]
mod tests {
    use super::{FILL, Pattern};

    /// The levels of fill of ILU(k) by the definition (Saad §10.3.3), on a dense level
    /// matrix: an entry of A has level 0, and eliminating row i with row k < i (in
    /// order, where lev(i, k) ≤ k) gives (i, j), j > k, the level lev(i, k) + lev(k, j) + 1
    /// wherever lev(k, j) ≤ `fill`. The pattern is every (i, j) of level ≤ `fill`.
    fn reference(n: usize, a: &[Vec<bool>], fill: usize) -> Vec<Vec<(usize, usize)>> {
        let inf = usize::MAX / 4;
        let mut lev: Vec<Vec<usize>> =
            a.iter().map(|r| r.iter().map(|&x| if x { 0 } else { inf }).collect()).collect();
        for i in 0..n {
            for k in 0..i {
                if lev[i][k] > fill {
                    continue;
                }
                for j in k + 1..n {
                    if lev[k][j] <= fill {
                        lev[i][j] = lev[i][j].min(lev[i][k] + lev[k][j] + 1);
                    }
                }
            }
        }
        lev.iter().map(|r| (0..n).filter(|&j| r[j] <= fill).map(|j| (j, r[j])).collect()).collect()
    }

    #[test]
    fn ilu_k_pattern_is_the_definitions_on_random_patterns() {
        let mut rnd = crate::test_grid::uniform(11);
        for trial in 0..60 {
            let n = 2 + trial % 23;
            let density = 0.05 + 0.3 * rnd();
            let a: Vec<Vec<bool>> =
                (0..n).map(|i| (0..n).map(|j| i == j || rnd() < density).collect()).collect();
            let (mut row_ptr, mut col) = (vec![0usize], Vec::new());
            for r in &a {
                col.extend((0..n).filter(|&j| r[j]).map(|j| j as u32));
                row_ptr.push(col.len());
            }
            let ident: Vec<u32> = (0..n as u32).collect();
            for fill in 0..4 {
                let p = Pattern::new(&(0..n), &row_ptr, &col, &ident, &ident, fill);
                let want = reference(n, &a, fill);
                for i in 0..n {
                    let (r0, r1) = (p.row_ptr[i] as usize, p.row_ptr[i + 1] as usize);
                    let got: Vec<usize> = p.col[r0..r1].iter().map(|&c| c as usize).collect();
                    let cols: Vec<usize> = want[i].iter().map(|x| x.0).collect();
                    assert_eq!(got, cols, "trial {trial}, ILU({fill}), row {i}");
                    // Entries of A keep their slot; fill has none.
                    for (e, &j) in (r0..r1).zip(&got) {
                        let from_a = a[i][j];
                        assert_eq!(p.src[e] != FILL, from_a, "trial {trial}, ({i}, {j})");
                        if from_a {
                            assert_eq!(col[p.src[e] as usize] as usize, j);
                        }
                    }
                    assert_eq!(p.col[p.diag[i] as usize] as usize, i);
                }
            }
        }
    }
}
