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

/// A diagonal block of A = I − αP as its own compressed-row matrix (local indices), with
/// room for its ILU(0) factors. The pattern is made once; [`BlockMatrix::refresh`] copies
/// the current values of P and refactorises.
pub(crate) struct BlockMatrix {
    n: usize,
    row_ptr: Vec<usize>,
    col: Vec<u32>,
    /// For each local entry, its slot in the global CSR of P.
    src: Vec<usize>,
    diag: Vec<usize>,
    /// Values of A.
    a: Vec<f64>,
    /// ILU(0) factors: L̃ strictly below the diagonal (unit diagonal implied), Ũ on and above.
    lu: Vec<f64>,
    /// 1 / Ũ_ii: the triangular solves multiply (a division on their dependency chain
    /// costs several times a multiplication).
    inv_diag: Vec<f64>,
    /// Whether `a` and `lu` match the current P.
    pub fresh: bool,
    /// ‖A‖∞ and ‖Aᵀ‖∞ (largest absolute row and column sums), for [`Stop::Backward`].
    norm: [f64; 2],
}

impl BlockMatrix {
    /// The pattern of the block `range` of the global CSR (`row_ptr`, `col`; diagonal
    /// entries explicit, columns sorted).
    pub(crate) fn new(range: Range<usize>, row_ptr: &[usize], col: &[u32]) -> Self {
        let b0 = range.start;
        let b1 = range.end;
        let n = range.len();
        let mut lrp = Vec::with_capacity(n + 1);
        lrp.push(0);
        let mut lcol = Vec::new();
        let mut src = Vec::new();
        let mut diag = Vec::with_capacity(n);
        for i in range.clone() {
            for e in row_ptr[i]..row_ptr[i + 1] {
                let j = col[e] as usize;
                if j >= b0 && j < b1 {
                    if j == i {
                        diag.push(lcol.len());
                    }
                    lcol.push((j - b0) as u32);
                    src.push(e);
                }
            }
            lrp.push(lcol.len());
        }
        let nnz = lcol.len();
        Self {
            n,
            row_ptr: lrp,
            col: lcol,
            src,
            diag,
            a: vec![0.0; nnz],
            lu: vec![0.0; nnz],
            inv_diag: vec![0.0; n],
            fresh: false,
            norm: [0.0; 2],
        }
    }

    /// The denominator of the relative residual of a solve with A (or Aᵀ) at x.
    fn scale(&self, b_norm: f64, x: &[f64], transpose: bool, stop: Stop) -> f64 {
        match stop {
            Stop::Rhs => b_norm,
            Stop::Backward => b_norm + self.norm[usize::from(transpose)] * norm_inf(x),
        }
    }

    /// Copies A = I − αP from the global values `p` and computes the ILU(0) factors
    /// (Saad, Algorithm 10.4) of A, or of I − αP' when `p_prec` gives other values P' of
    /// the same pattern (a signed Newton matrix preconditioned by a nearby M-matrix, whose
    /// ILU(0) is stable where that of the signed matrix is not). A zero pivot is replaced
    /// by a tiny one: the preconditioner stays usable and the Krylov methods still check
    /// the true residual.
    pub(crate) fn refresh(&mut self, p: &[f64], p_prec: Option<&[f64]>, alpha: f64) {
        let fill = |out: &mut [f64], vals: &[f64]| {
            for i in 0..self.n {
                for e in self.row_ptr[i]..self.row_ptr[i + 1] {
                    let d = if self.col[e] as usize == i { 1.0 } else { 0.0 };
                    out[e] = d - alpha * vals[self.src[e]];
                }
            }
        };
        let mut a = std::mem::take(&mut self.a);
        fill(&mut a, p);
        self.a = a;
        let mut cols = vec![0.0; self.n];
        let mut rows: f64 = 0.0;
        for i in 0..self.n {
            let mut sum = 0.0;
            for e in self.row_ptr[i]..self.row_ptr[i + 1] {
                sum += self.a[e].abs();
                cols[self.col[e] as usize] += self.a[e].abs();
            }
            rows = rows.max(sum);
        }
        self.norm = [rows, cols.iter().fold(0.0, |m: f64, &c| m.max(c))];
        match p_prec {
            Some(pp) => {
                let mut lu = std::mem::take(&mut self.lu);
                fill(&mut lu, pp);
                self.lu = lu;
            }
            None => self.lu.copy_from_slice(&self.a),
        }
        // Position of each column of the current row, for the row updates.
        let mut pos = vec![usize::MAX; self.n];
        for i in 0..self.n {
            let (r0, r1) = (self.row_ptr[i], self.row_ptr[i + 1]);
            for e in r0..r1 {
                pos[self.col[e] as usize] = e;
            }
            for e in r0..self.diag[i] {
                let k = self.col[e] as usize;
                let l_ik = self.lu[e] / self.lu[self.diag[k]];
                self.lu[e] = l_ik;
                for f in self.diag[k] + 1..self.row_ptr[k + 1] {
                    let slot = pos[self.col[f] as usize];
                    if slot != usize::MAX {
                        self.lu[slot] -= l_ik * self.lu[f];
                    }
                }
            }
            let d = &mut self.lu[self.diag[i]];
            if d.abs() < 1e-14 || !d.is_finite() {
                *d = if *d < 0.0 { -1e-14 } else { 1e-14 };
            }
            self.inv_diag[i] = 1.0 / *d;
            for e in r0..r1 {
                pos[self.col[e] as usize] = usize::MAX;
            }
        }
        self.fresh = true;
    }

    /// y = A x, or Aᵀ x.
    pub(crate) fn apply(&self, x: &[f64], y: &mut [f64], transpose: bool) {
        if transpose {
            y.iter_mut().for_each(|v| *v = 0.0);
            for i in 0..self.n {
                let xi = x[i];
                for e in self.row_ptr[i]..self.row_ptr[i + 1] {
                    y[self.col[e] as usize] += self.a[e] * xi;
                }
            }
        } else {
            for i in 0..self.n {
                let mut acc = 0.0;
                for e in self.row_ptr[i]..self.row_ptr[i + 1] {
                    acc += self.a[e] * x[self.col[e] as usize];
                }
                y[i] = acc;
            }
        }
    }

    /// z = (L̃Ũ)⁻¹ r, or (L̃Ũ)⁻ᵀ r; `z` may not alias `r`.
    pub(crate) fn precondition(&self, r: &[f64], z: &mut [f64], transpose: bool) {
        let n = self.n;
        if transpose {
            // Ũᵀ w = r: forward, column-oriented over the rows of Ũ.
            z.copy_from_slice(r);
            for i in 0..n {
                let zi = z[i] * self.inv_diag[i];
                z[i] = zi;
                for e in self.diag[i] + 1..self.row_ptr[i + 1] {
                    z[self.col[e] as usize] -= self.lu[e] * zi;
                }
            }
            // L̃ᵀ z = w: backward.
            for i in (0..n).rev() {
                let zi = z[i];
                for e in self.row_ptr[i]..self.diag[i] {
                    z[self.col[e] as usize] -= self.lu[e] * zi;
                }
            }
        } else {
            for i in 0..n {
                let mut acc = r[i];
                for e in self.row_ptr[i]..self.diag[i] {
                    acc -= self.lu[e] * z[self.col[e] as usize];
                }
                z[i] = acc;
            }
            for i in (0..n).rev() {
                let mut acc = z[i];
                for e in self.diag[i] + 1..self.row_ptr[i + 1] {
                    acc -= self.lu[e] * z[self.col[e] as usize];
                }
                z[i] = acc * self.inv_diag[i];
            }
        }
    }

    /// ‖b − Ax‖∞ (or with Aᵀ).
    pub(crate) fn residual_inf(&self, b: &[f64], x: &[f64], transpose: bool) -> f64 {
        let mut work = vec![0.0; self.n];
        self.residual(b, x, transpose, &mut work, 1.0)
    }

    /// ‖b − Ax‖∞ (or with Aᵀ), relative to `scale`.
    fn residual(&self, b: &[f64], x: &[f64], transpose: bool, work: &mut [f64], scale: f64) -> f64 {
        self.apply(x, work, transpose);
        b.iter().zip(work.iter()).map(|(bi, ai)| (bi - ai).abs()).fold(0.0, f64::max) / scale
    }
}

/// The shared signature of [`jacobi`], [`bicgstab`] and [`gmres`]: A x = b (or Aᵀ x = b)
/// from the start in `x`, to `tol` measured by `stop`, in at most `max_iters` iterations.
pub(crate) type Solver =
    fn(&BlockMatrix, &[f64], &mut [f64], bool, f64, usize, Stop) -> Result<IterStats, SolverError>;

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
) -> Result<IterStats, SolverError> {
    let n = a.n;
    let b_norm = norm_inf(b).max(1e-300);
    let inv_d: Vec<f64> = (0..n)
        .map(|i| {
            let d = a.a[a.diag[i]];
            if d.abs() > 1e-300 { 1.0 / d } else { 1.0 }
        })
        .collect();
    let mut ax = vec![0.0; n];
    let mut res = f64::INFINITY;
    for it in 0..=max_iters {
        a.apply(x, &mut ax, transpose);
        res = b.iter().zip(&ax).map(|(bi, ai)| (bi - ai).abs()).fold(0.0, f64::max)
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
) -> Result<IterStats, SolverError> {
    let n = a.n;
    let b_norm = norm_inf(b).max(1e-300);
    let mut r = vec![0.0; n];
    a.apply(x, &mut r, transpose);
    r.iter_mut().zip(b).for_each(|(ri, bi)| *ri = bi - *ri);
    let mut res = norm_inf(&r) / a.scale(b_norm, x, transpose, stop);
    if res <= tol {
        return Ok(IterStats { iterations: 0, residual: res });
    }
    let mut r_hat = r.clone();
    let (mut rho, mut alpha, mut omega) = (1.0, 1.0, 1.0);
    let mut v = vec![0.0; n];
    let mut p = vec![0.0; n];
    let mut y = vec![0.0; n];
    let mut s = vec![0.0; n];
    let mut zv = vec![0.0; n];
    let mut t = vec![0.0; n];
    let mut restarts = 0;
    let mut it = 0;
    while it < max_iters {
        it += 1;
        let rho_new = dot(&r_hat, &r);
        let mut breakdown = rho_new.abs() < 1e-300 * norm_inf(&r_hat).max(1e-300);
        if !breakdown {
            let beta = (rho_new / rho) * (alpha / omega);
            rho = rho_new;
            for i in 0..n {
                p[i] = r[i] + beta * (p[i] - omega * v[i]);
            }
            a.precondition(&p, &mut y, transpose);
            a.apply(&y, &mut v, transpose);
            let rv = dot(&r_hat, &v);
            breakdown = rv.abs() < 1e-300 || !rv.is_finite();
            if !breakdown {
                alpha = rho / rv;
                for i in 0..n {
                    x[i] += alpha * y[i];
                    s[i] = r[i] - alpha * v[i];
                }
                let scale = a.scale(b_norm, x, transpose, stop);
                if norm_inf(&s) / scale <= tol {
                    res = a.residual(b, x, transpose, &mut t, scale);
                    if res <= tol {
                        return Ok(IterStats { iterations: it, residual: res });
                    }
                }
                a.precondition(&s, &mut zv, transpose);
                a.apply(&zv, &mut t, transpose);
                let tt = dot(&t, &t);
                omega = if tt > 0.0 { dot(&t, &s) / tt } else { 0.0 };
                for i in 0..n {
                    x[i] += omega * zv[i];
                    r[i] = s[i] - omega * t[i];
                }
                let scale = a.scale(b_norm, x, transpose, stop);
                res = norm_inf(&r) / scale;
                if !res.is_finite() {
                    break;
                }
                if res <= tol {
                    // Confirm with the true residual (the recursive one drifts).
                    res = a.residual(b, x, transpose, &mut t, scale);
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
            a.apply(x, &mut r, transpose);
            r.iter_mut().zip(b).for_each(|(ri, bi)| *ri = bi - *ri);
            r_hat.copy_from_slice(&r);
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
) -> Result<IterStats, SolverError> {
    const RESTART: usize = 30;
    let n = a.n;
    let b_norm = norm_inf(b).max(1e-300);
    let mut r = vec![0.0; n];
    let mut w = vec![0.0; n];
    let mut z = vec![0.0; n];
    // Krylov basis, RESTART + 1 vectors of n, allocated once.
    let mut basis = vec![0.0; (RESTART + 1) * n];
    let mut h = vec![0.0; (RESTART + 1) * RESTART];
    let (mut cs, mut sn, mut g) = (vec![0.0; RESTART], vec![0.0; RESTART], vec![0.0; RESTART + 1]);
    let mut it = 0;
    let mut res;
    loop {
        a.apply(x, &mut r, transpose);
        r.iter_mut().zip(b).for_each(|(ri, bi)| *ri = bi - *ri);
        let scale = a.scale(b_norm, x, transpose, stop);
        res = norm_inf(&r) / scale;
        if res <= tol {
            return Ok(IterStats { iterations: it, residual: res });
        }
        if it >= max_iters || !res.is_finite() {
            break;
        }
        let beta = dot(&r, &r).sqrt();
        // Stop the cycle when its 2-norm estimate, scaled by ‖r‖∞/‖r‖₂ of its start,
        // reaches the target; the true residual above decides.
        let target = tol * scale * beta / norm_inf(&r).max(1e-300);
        for (v, ri) in basis[..n].iter_mut().zip(&r) {
            *v = ri / beta;
        }
        g.iter_mut().for_each(|e| *e = 0.0);
        g[0] = beta;
        let mut k = 0;
        while k < RESTART && it < max_iters {
            let (done, rest) = basis.split_at_mut((k + 1) * n);
            let vk = &done[k * n..];
            a.precondition(vk, &mut z, transpose);
            a.apply(&z, &mut w, transpose);
            // Modified Gram–Schmidt: h_ik = w·v_i, then w −= h_ik v_i, in that order
            // for i = 0..=k; each update is fused with the next projection, the last
            // with the norm.
            let mut hij = dot(&w, &done[..n]);
            for i in 0..=k {
                h[i * RESTART + k] = hij;
                let vi = &done[i * n..(i + 1) * n];
                let next = (i < k).then(|| &done[(i + 1) * n..(i + 2) * n]);
                hij = axpy_dot(&mut w, hij, vi, next);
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
            next.iter_mut().zip(&w).for_each(|(v, wv)| *v = wv * inv);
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
        a.precondition(&w, &mut z, transpose);
        x.iter_mut().zip(&z).for_each(|(xv, zv)| *xv += zv);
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

    fn dense_residual(m: &BlockMatrix, x: &[f64], b: &[f64], transpose: bool) -> f64 {
        let mut ax = vec![0.0; b.len()];
        m.apply(x, &mut ax, transpose);
        ax.iter().zip(b).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max)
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
        let mut m = BlockMatrix::new(0..n, &row_ptr, &col);
        m.refresh(&p, None, 0.9);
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
        let m_side = 30;
        let n = m_side * m_side;
        let (row_ptr, col, p_signed, _) = grid_p(m_side, true, 11);
        let (_, _, p_pi, _) = grid_p(m_side, false, 11);
        assert_ne!(p_signed, p_pi);
        for prec in [None, Some(p_pi.as_slice())] {
            let mut m = BlockMatrix::new(0..n, &row_ptr, &col);
            m.refresh(&p_signed, prec, 0.95);
            let b: Vec<f64> = (0..n).map(|i| ((i * 7919) % 13) as f64 - 6.0).collect();
            for transpose in [false, true] {
                for start in [0.0, 3.0] {
                    let mut x = vec![start; n];
                    let st = gmres(&m, &b, &mut x, transpose, 1e-11, 2000, Stop::Rhs).unwrap();
                    let res = dense_residual(&m, &x, &b, transpose) / 6.0;
                    assert!(res <= 1e-11, "prec {} transpose {transpose}: {res}", prec.is_some());
                    assert!(st.residual <= 1e-11 && st.iterations < 300, "{st:?}");
                }
            }
        }
        // An iteration limit that cannot be met is an error with the residual reached.
        let mut m = BlockMatrix::new(0..n, &row_ptr, &col);
        m.refresh(&p_signed, Some(&p_pi), 0.95);
        let b = vec![1.0; n];
        let mut x = vec![0.0; n];
        match gmres(&m, &b, &mut x, false, 1e-14, 2, Stop::Rhs) {
            Err(SolverError::NotConverged { iterations, residual, .. }) => {
                assert_eq!(iterations, 2);
                assert!(residual > 1e-14 && residual.is_finite(), "{residual}");
            }
            other => panic!("expected NotConverged, got {other:?}"),
        }
    }

    #[test]
    fn ilu_bicgstab_solves_discounted_undiscounted_and_signed_grids_both_ways() {
        let m_side = 30;
        let n = m_side * m_side;
        for (alpha, signed) in [(0.9, false), (0.9, true), (0.999, false)] {
            let (row_ptr, col, p, _) = grid_p(m_side, signed, 7);
            let mut m = BlockMatrix::new(0..n, &row_ptr, &col);
            m.refresh(&p, None, alpha);
            let b: Vec<f64> = (0..n).map(|i| ((i * 7919) % 13) as f64 - 6.0).collect();
            for transpose in [false, true] {
                let mut x = b.clone();
                let st = bicgstab(&m, &b, &mut x, transpose, 1e-11, 2000, Stop::Rhs).unwrap();
                let res = dense_residual(&m, &x, &b, transpose) / 6.0;
                assert!(res <= 1e-11, "α {alpha} signed {signed} transpose {transpose}: {res}");
                assert!(st.iterations < 200, "ILU(0) should make this quick: {}", st.iterations);
            }
        }
    }

    #[test]
    fn jacobi_solves_discounted_and_signed_grids_both_ways() {
        let m_side = 20;
        let n = m_side * m_side;
        for (alpha, signed) in [(0.9, false), (0.9, true)] {
            let (row_ptr, col, p, _) = grid_p(m_side, signed, 3);
            let mut m = BlockMatrix::new(0..n, &row_ptr, &col);
            m.refresh(&p, None, alpha);
            let b: Vec<f64> = (0..n).map(|i| ((i * 7919) % 13) as f64 - 6.0).collect();
            for transpose in [false, true] {
                let mut x = b.clone();
                jacobi(&m, &b, &mut x, transpose, 1e-11, 5000, Stop::Rhs).unwrap();
                let res = dense_residual(&m, &x, &b, transpose) / 6.0;
                assert!(res <= 1e-11, "α {alpha} signed {signed} transpose {transpose}: {res}");
            }
        }
        // Undiscounted with no escape is singular: Jacobi must say it did not converge.
        let (row_ptr, col, p, _) = grid_p(m_side, false, 3);
        let mut m = BlockMatrix::new(0..n, &row_ptr, &col);
        m.refresh(&p, None, 1.0);
        let b = vec![1.0; n];
        let mut x = b.clone();
        assert!(matches!(
            jacobi(&m, &b, &mut x, false, 1e-11, 50, Stop::Rhs),
            Err(SolverError::NotConverged { .. })
        ));
    }
}
