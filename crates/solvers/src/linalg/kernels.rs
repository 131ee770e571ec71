//! The vector kernels and the small types every iterative method here shares: chunked
//! reductions (∞-norm, dot product, the fused update of modified Gram–Schmidt), the stop
//! rule of a solve, its statistics, and the scratch vectors kept between solves.

use crate::budget::Deadline;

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

/// The larger of `m` and `v`, NaN once either is: a NaN, once picked, stays (`v > NaN`
/// is false). Not `f64::max`, which drops a NaN (max(0, NaN) = 0: a residual of NaN
/// would read as converged) and whose NaN rule blocks vectorisation.
#[inline]
pub(crate) fn nan_max(m: f64, v: f64) -> f64 {
    if v > m || v.is_nan() { v } else { m }
}

/// max |a_i − b_i| (‖a − b‖∞ of a residual or a change), NaN if any difference is NaN.
pub(crate) fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).fold(0.0, |m, (x, y)| nan_max(m, (x - y).abs()))
}

/// max |x_i|, NaN if any x_i is NaN.
pub(crate) fn norm_inf(x: &[f64]) -> f64 {
    let pick = nan_max;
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

pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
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
pub(crate) fn axpy_dot(w: &mut [f64], h: f64, v: &[f64], u: Option<&[f64]>) -> f64 {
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

/// What an iterative method is asked: A x = b, or Aᵀ x = b with `transpose`, from the
/// start in x, to the relative residual `tol` measured by `stop`, in at most `max_iters`
/// iterations.
#[derive(Copy, Clone, Debug)]
pub(crate) struct Goal {
    pub transpose: bool,
    pub tol: f64,
    pub max_iters: usize,
    pub stop: Stop,
    /// When to stop whatever the residual ([`crate::SolverError::OverTime`]).
    pub deadline: Deadline,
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

/// Scratch vectors of the solvers, kept from one solve to the next (contents
/// unspecified between solves): a GMRES basis is 31 vectors of the block size, 20 MB for
/// an 81 000-state block, and allocating it for every solve cost page faults and zeroing.
#[derive(Default)]
pub(crate) struct Workspace {
    buf: Vec<f64>,
}

impl Workspace {
    /// Values the vectors can hold without growing.
    #[cfg(test)]
    pub(crate) fn capacity(&self) -> usize {
        self.buf.capacity()
    }

    /// Gives the vectors' memory back when they hold more than `max_len` values.
    pub(crate) fn trim(&mut self, max_len: usize) {
        if self.buf.capacity() > max_len {
            self.buf = Vec::new();
        }
    }

    /// `len` values, of whatever the last solve left there.
    pub(crate) fn get(&mut self, len: usize) -> &mut [f64] {
        if self.buf.len() < len {
            // Exactly: a doubling would keep up to twice the largest request (tens of
            // megabytes for a GMRES basis at N = 300) for the life of the system.
            self.buf.reserve_exact(len - self.buf.len());
            self.buf.resize(len, 0.0);
        }
        &mut self.buf[..len]
    }
}

/// The power of two nearest to `x` > 0 (1 for 0 or a non-finite `x`), within the normal
/// range: dividing by it is exact.
pub(crate) fn pow2_near(x: f64) -> f64 {
    if x > 0.0 && x.is_finite() {
        2f64.powi((x.log2().round() as i32).clamp(-1000, 1000))
    } else {
        1.0
    }
}
