//! Krylov methods for one iterative block, right-preconditioned with its ILU factors:
//! BiCGSTAB for M-matrices (nonnegative weights, forward or transposed), restarted GMRES
//! for the signed Newton and exact-derivative systems and where BiCGSTAB fails. Each
//! confirms its result with the true residual; one that does not reach the tolerance is
//! an error, never a silent approximation.
//!
//! ## Reference
//! Y. Saad, "Iterative Methods for Sparse Linear Systems", 2nd ed., SIAM 2003, Algorithm
//! 9.5 (GMRES). H. A. van der Vorst, "Bi-CGSTAB: a fast and smoothly converging variant
//! of Bi-CG for the solution of nonsymmetric linear systems", SIAM J. Sci. Stat. Comput.
//! 13(2), 1992.

use super::block_matrix::BlockMatrix;
use super::kernels::{Goal, IterStats, Workspace, axpy_dot, dot, norm_inf};
use crate::SolverError;
use crate::budget::LINEAR_ADVICE;

/// The shared signature of [`jacobi`], [`bicgstab`] and [`gmres`]: A x = b (or Aᵀ x = b)
/// from the start in `x`, to `tol` measured by `stop`, in at most `max_iters` iterations.
///
/// [`jacobi`]: super::jacobi::jacobi
pub(crate) type Solver =
    fn(&BlockMatrix, &[f64], &mut [f64], Goal, &mut Workspace) -> Result<IterStats, SolverError>;

/// ILU(0)-preconditioned BiCGSTAB for A x = b (or Aᵀ x = b), starting from `x`, to the
/// relative residual `tol` (‖b − Ax‖∞ ≤ tol·‖b‖∞, confirmed with the true residual).
pub(crate) fn bicgstab(
    a: &BlockMatrix,
    b: &[f64],
    x: &mut [f64],
    goal: Goal,
    work: &mut Workspace,
) -> Result<IterStats, SolverError> {
    let Goal { transpose, tol, max_iters, stop, deadline } = goal;
    let n = a.n;
    let b_norm = norm_inf(b).max(1e-300);
    let what = || format!("ILU(0)-BiCGSTAB on a block of {n} states");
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
        deadline.check(what, it, res)?;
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
        what: what(),
        iterations: it,
        residual: res,
        advice: LINEAR_ADVICE,
    })
}

/// The restart length m of [`gmres`]: a cycle's Krylov basis holds m + 1 vectors.
pub(crate) const GMRES_RESTART: usize = 30;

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
    goal: Goal,
    work: &mut Workspace,
) -> Result<IterStats, SolverError> {
    let Goal { transpose, tol, max_iters, stop, deadline } = goal;
    const RESTART: usize = GMRES_RESTART;
    let n = a.n;
    let what = || format!("ILU(0)-GMRES({RESTART}) on a block of {n} states");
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
        deadline.check(what, it, res)?;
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
        what: what(),
        iterations: it,
        residual: res,
        advice: LINEAR_ADVICE,
    })
}
