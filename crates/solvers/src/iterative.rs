//! Iterative solvers for one diagonal block of a [`crate::system`] matrix A = I − αP:
//! Gauss–Seidel for discounted systems with nonnegative weights (where it is a
//! contraction), and Jacobi-preconditioned BiCGSTAB for the rest (undiscounted ȳ blocks,
//! Newton and exact-derivative systems whose weights w may be negative, transposed solves).
//! Every result carries its iteration count and relative residual; a solve that does not
//! reach the tolerance is an error, never a silent approximation.
//!
//! ## Reference
//! H. A. van der Vorst, "Bi-CGSTAB: a fast and smoothly converging variant of Bi-CG for
//! the solution of nonsymmetric linear systems", SIAM J. Sci. Stat. Comput. 13(2), 1992.

use crate::SolverError;
use crate::system::SolverOptions;
use std::ops::Range;

/// A diagonal block of a compressed-row matrix P: rows and columns in `range`.
pub(crate) struct BlockView<'a> {
    pub range: Range<usize>,
    pub row_ptr: &'a [usize],
    pub col: &'a [u32],
    pub p: &'a [f64],
    pub diag: &'a [usize],
    pub alpha: f64,
}

/// Iterations and final relative residual of an iterative solve.
#[derive(Copy, Clone, Debug)]
pub(crate) struct IterStats {
    pub iterations: usize,
    pub residual: f64,
}

impl BlockView<'_> {
    fn len(&self) -> usize {
        self.range.len()
    }

    /// y = A x (or Aᵀ x) restricted to the block, local indices.
    fn apply(&self, x: &[f64], y: &mut [f64], transpose: bool) {
        let b0 = self.range.start;
        let b1 = self.range.end;
        y.copy_from_slice(x);
        for i in self.range.clone() {
            for e in self.row_ptr[i]..self.row_ptr[i + 1] {
                let j = self.col[e] as usize;
                if j >= b0 && j < b1 {
                    let a = self.alpha * self.p[e];
                    if transpose {
                        y[j - b0] -= a * x[i - b0];
                    } else {
                        y[i - b0] -= a * x[j - b0];
                    }
                }
            }
        }
    }

    fn diag_of(&self, i: usize) -> f64 {
        1.0 - self.alpha * self.p[self.diag[i]]
    }

    fn residual(&self, b: &[f64], x: &[f64], transpose: bool) -> f64 {
        let mut ax = vec![0.0; self.len()];
        self.apply(x, &mut ax, transpose);
        let scale = norm_inf(b).max(1e-300);
        b.iter().zip(&ax).map(|(bi, ai)| (bi - ai).abs()).fold(0.0, f64::max) / scale
    }
}

fn norm_inf(x: &[f64]) -> f64 {
    x.iter().fold(0.0, |m, v| m.max(v.abs()))
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Gauss–Seidel sweeps x_i ← (b_i + α Σ_{j≠i} P_ij x_j) / (1 − α P_ii), starting from `x`.
pub(crate) fn gauss_seidel(
    a: &BlockView<'_>,
    b: &[f64],
    x: &mut [f64],
    opts: &SolverOptions,
) -> Result<IterStats, SolverError> {
    let b0 = a.range.start;
    let b1 = a.range.end;
    let mut residual = a.residual(b, x, false);
    let mut it = 0;
    while residual > opts.tol {
        if it >= opts.max_iters || !residual.is_finite() {
            return Err(SolverError::NotConverged {
                what: format!("Gauss–Seidel on a block of {} states", a.len()),
                iterations: it,
                residual,
            });
        }
        for _ in 0..8 {
            for i in a.range.clone() {
                let mut acc = b[i - b0];
                for e in a.row_ptr[i]..a.row_ptr[i + 1] {
                    let j = a.col[e] as usize;
                    if j >= b0 && j < b1 && j != i {
                        acc += a.alpha * a.p[e] * x[j - b0];
                    }
                }
                x[i - b0] = acc / a.diag_of(i);
            }
        }
        it += 8;
        residual = a.residual(b, x, false);
    }
    Ok(IterStats { iterations: it, residual })
}

/// Jacobi-preconditioned BiCGSTAB for A x = b (or Aᵀ x = b), starting from `x`.
pub(crate) fn bicgstab(
    a: &BlockView<'_>,
    b: &[f64],
    x: &mut [f64],
    transpose: bool,
    opts: &SolverOptions,
) -> Result<IterStats, SolverError> {
    let n = a.len();
    let inv_d: Vec<f64> = a
        .range
        .clone()
        .map(|i| {
            let d = a.diag_of(i);
            if d.abs() > 1e-300 { 1.0 / d } else { 1.0 }
        })
        .collect();
    let b_norm = norm_inf(b).max(1e-300);
    let mut r = vec![0.0; n];
    a.apply(x, &mut r, transpose);
    r.iter_mut().zip(b).for_each(|(ri, bi)| *ri = bi - *ri);
    let mut res = norm_inf(&r) / b_norm;
    if res <= opts.tol {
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
    for it in 1..=opts.max_iters {
        let rho_new = dot(&r_hat, &r);
        if rho_new.abs() < 1e-300 {
            // Breakdown: restart from the current residual.
            r_hat.copy_from_slice(&r);
            rho = 1.0;
            alpha = 1.0;
            omega = 1.0;
            v.iter_mut().for_each(|e| *e = 0.0);
            p.iter_mut().for_each(|e| *e = 0.0);
            continue;
        }
        let beta = (rho_new / rho) * (alpha / omega);
        rho = rho_new;
        for i in 0..n {
            p[i] = r[i] + beta * (p[i] - omega * v[i]);
            y[i] = inv_d[i] * p[i];
        }
        a.apply(&y, &mut v, transpose);
        let rv = dot(&r_hat, &v);
        if rv.abs() < 1e-300 {
            r_hat.copy_from_slice(&r);
            rho = 1.0;
            alpha = 1.0;
            omega = 1.0;
            v.iter_mut().for_each(|e| *e = 0.0);
            p.iter_mut().for_each(|e| *e = 0.0);
            continue;
        }
        alpha = rho / rv;
        for i in 0..n {
            x[i] += alpha * y[i];
            s[i] = r[i] - alpha * v[i];
        }
        if norm_inf(&s) / b_norm <= opts.tol {
            res = a.residual(b, x, transpose);
            if res <= opts.tol {
                return Ok(IterStats { iterations: it, residual: res });
            }
        }
        for i in 0..n {
            zv[i] = inv_d[i] * s[i];
        }
        a.apply(&zv, &mut t, transpose);
        let tt = dot(&t, &t);
        omega = if tt > 0.0 { dot(&t, &s) / tt } else { 0.0 };
        for i in 0..n {
            x[i] += omega * zv[i];
            r[i] = s[i] - omega * t[i];
        }
        res = norm_inf(&r) / b_norm;
        if !res.is_finite() {
            break;
        }
        if res <= opts.tol {
            // Confirm with the true residual (the recursive one drifts).
            res = a.residual(b, x, transpose);
            if res <= opts.tol {
                return Ok(IterStats { iterations: it, residual: res });
            }
            a.apply(x, &mut r, transpose);
            r.iter_mut().zip(b).for_each(|(ri, bi)| *ri = bi - *ri);
        }
        if omega == 0.0 {
            r_hat.copy_from_slice(&r);
            rho = 1.0;
            alpha = 1.0;
            omega = 1.0;
        }
    }
    Err(SolverError::NotConverged {
        what: format!("BiCGSTAB on a block of {n} states"),
        iterations: opts.max_iters,
        residual: res,
    })
}
