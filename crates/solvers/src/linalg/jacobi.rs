//! Jacobi iteration, the last fallback of an iterative block where the Krylov methods
//! fail and no sparse LU is allowed.

use super::block_matrix::BlockMatrix;
use super::kernels::{Goal, IterStats, Workspace, max_abs_diff, norm_inf};
use crate::SolverError;
use crate::budget::LINEAR_ADVICE;

/// Jacobi iteration x ← x + D⁻¹(b − Ax) for A x = b (or Aᵀ x = b), D = diag(A), starting
/// from `x`. The last fallback when the Krylov methods fail: for A = I − γP_w at a
/// stable softmax fixed point, ρ(γP_w) < 1 is the very condition under which the
/// fixed-point iteration of Eq. (3) converges, and Jacobi then converges at about its rate.
pub(crate) fn jacobi(
    a: &BlockMatrix,
    b: &[f64],
    x: &mut [f64],
    goal: Goal,
    work: &mut Workspace,
) -> Result<IterStats, SolverError> {
    let Goal { transpose, tol, max_iters, stop, deadline } = goal;
    let n = a.n;
    let what = || format!("Jacobi (after the Krylov methods) on a block of {n} states");
    let b_norm = norm_inf(b).max(1e-300);
    let (inv_d, ax) = work.get(2 * n).split_at_mut(n);
    for (v, &d) in inv_d.iter_mut().zip(&a.diag) {
        let d = a.a[d as usize];
        *v = if d.abs() > 1e-300 { 1.0 / d } else { 1.0 };
    }
    let mut res = f64::INFINITY;
    for it in 0..=max_iters {
        a.apply(x, ax, transpose);
        res = max_abs_diff(b, ax) / a.scale(b_norm, x, transpose, stop);
        if res <= tol {
            return Ok(IterStats { iterations: it, residual: res });
        }
        if !res.is_finite() {
            break;
        }
        deadline.check(what, it, res)?;
        for i in 0..n {
            x[i] += inv_d[i] * (b[i] - ax[i]);
        }
    }
    Err(SolverError::NotConverged {
        what: what(),
        iterations: max_iters,
        residual: res,
        advice: LINEAR_ADVICE,
    })
}
