//! A probability-one homotopy for small nonlinear systems G(x) = 0: the fallback of the
//! Q solve for a strongly connected block on which Newton's and the sweeps' iterates get
//! stuck (near a "ghost" of a fixed point, where ‖G‖ has a positive local minimum, the
//! sweeps crawl and Newton's steps cycle).
//!
//! The zero curve of the convex homotopy
//!
//! ```text
//! H(x, λ) = (1 − λ)(x − a) + λ G(x)
//! ```
//!
//! starts at (a, 0) and, for almost every start a, is a smooth curve without bifurcations
//! that reaches λ = 1 at a zero of G as long as the zeros of H stay bounded for λ < 1.
//! For the softmax fixed point G(x) = x − Φ(x) they do: H = 0 says
//! x = λΦ(x) + (1 − λ)a, and Φ maps the box ‖x‖∞ ≤ max(‖a‖∞, ‖r‖∞/(1 − γ)) into itself.
//! The curve may turn back in λ (where I − J_Φ is singular, which is what stalls Newton),
//! so it is followed in arclength, not in λ: pseudo-arclength predictor–corrector steps
//! with dense LU, the step length adapted to the corrector's progress.
//!
//! ## Reference
//! S.-N. Chow, J. Mallet-Paret and J. A. Yorke, "Finding zeroes of maps: homotopy
//! methods that are constructive with probability one", Math. Comp. 32(143), 1978;
//! L. T. Watson, "Globally convergent homotopy methods: a tutorial", Appl. Math. Comput.
//! 31, 1989.

use crate::linalg::dense::lu_solve;
use crate::linalg::kernels::norm_inf;

/// Largest number of predictor–corrector steps along the curve (the curves seen took
/// 26–80).
const MAX_STEPS: usize = 1_000;

/// Corrector iterations before a step is retried with half the length.
const MAX_CORRECTOR: usize = 6;

/// Smallest cosine between the tangents at the two ends of an accepted step.
const MIN_COS: f64 = 0.9;

/// Newton iterations at λ = 1 once the curve has crossed it.
const MAX_END_GAME: usize = 50;

fn norm(x: &[f64]) -> f64 {
    x.iter().map(|v| v * v).sum::<f64>().sqrt()
}

/// The outcome of [`track`]: the point reached, and how far along the curve it went.
#[derive(Debug)]
pub(crate) struct Tracked {
    /// A zero of G to `tol` when `converged`, else the last point on the curve.
    pub x: Vec<f64>,
    /// Whether ‖G(x)‖∞ ≤ tol.
    pub converged: bool,
    /// Predictor–corrector steps made (the work, for the caller's iteration count).
    pub steps: usize,
    /// How often the curve turned back in λ (read by the tests).
    #[cfg_attr(not(test), allow(dead_code))]
    pub turns: usize,
}

/// Follows the zero curve of H(x, λ) = (1 − λ)(x − a) + λ G(x) from (a, 0) to λ = 1 and
/// finishes with Newton's method on G there, to ‖G(x)‖∞ ≤ `tol`.
///
/// `g(x, gx, jac)` writes G(x) into `gx` and its Jacobian, row-major n × n, into `jac`.
pub(crate) fn track(
    a: &[f64],
    tol: f64,
    mut g: impl FnMut(&[f64], &mut [f64], &mut [f64]),
) -> Tracked {
    let n = a.len();
    let m = n + 1;
    let mut gx = vec![0.0; n];
    let mut jac = vec![0.0; n * n];
    let mut aug = vec![0.0; m * m];
    let mut rhs = vec![0.0; m];
    // y = (x, λ) on the curve and its unit tangent t.
    let mut y: Vec<f64> = a.iter().copied().chain([0.0]).collect();
    let mut t = vec![0.0; m];
    // The augmented Jacobian [H_x H_λ; tᵀ] at y into `aug`, and H(y) into `rhs[..n]`.
    let mut augmented = |y: &[f64], t: &[f64], aug: &mut [f64], rhs: &mut [f64]| {
        let (x, lam) = (&y[..n], y[n]);
        g(x, &mut gx, &mut jac);
        for i in 0..n {
            for j in 0..n {
                aug[i * m + j] = lam * jac[i * n + j];
            }
            aug[i * m + i] += 1.0 - lam;
            aug[i * m + n] = gx[i] - (x[i] - a[i]);
            rhs[i] = (1.0 - lam) * (x[i] - a[i]) + lam * gx[i];
        }
        aug[n * m..].copy_from_slice(t);
        norm_inf(&gx)
    };
    // The tangent at y, oriented along `prev`: [H_x H_λ; prevᵀ] t = (0, 1).
    let tangent = |aug: &mut [f64], rhs: &mut [f64]| -> Option<Vec<f64>> {
        rhs.iter_mut().for_each(|v| *v = 0.0);
        rhs[n] = 1.0;
        lu_solve(m, aug, rhs)?;
        let s = norm(rhs);
        Some(rhs.iter().map(|v| v / s).collect())
    };
    // At λ = 0, H_x = I: start along λ.
    t[n] = 1.0;
    augmented(&y, &t, &mut aug, &mut rhs);
    match tangent(&mut aug, &mut rhs) {
        Some(t0) => t = t0,
        None => return Tracked { x: a.to_vec(), converged: false, steps: 0, turns: 0 },
    }
    let scale = 1.0 + norm_inf(a);
    let (h_min, h_max) = (1e-10 * scale, scale);
    let mut h = 0.05 * scale;
    let mut steps = 0;
    let mut z = vec![0.0; m];
    let mut y_pred = vec![0.0; m];
    let mut crossed = false;
    let mut turns = 0;
    while steps < MAX_STEPS {
        steps += 1;
        for k in 0..m {
            y_pred[k] = y[k] + h * t[k];
        }
        let (ok, iters) =
            correct(&mut augmented, (&mut z, &y_pred, &t), (&mut aug, &mut rhs), h, scale);
        if !ok {
            h *= 0.5;
            if h < h_min {
                break;
            }
            continue;
        }
        augmented(&z, &t, &mut aug, &mut rhs);
        let Some(t_new) = tangent(&mut aug, &mut rhs) else { break };
        // A step over which the tangent turned by more than about 25° is too long to be
        // sure it stayed on the curve: a sharp turn can sit between two nearby branches.
        let cos: f64 = t.iter().zip(&t_new).map(|(p, q)| p * q).sum();
        if cos < MIN_COS {
            h *= 0.5;
            if h < h_min {
                break;
            }
            continue;
        }
        if z[n] >= 1.0 {
            // Between y and z the curve crosses λ = 1. A step that overshoots by more
            // than a tenth of what was left may have jumped over a sharp turn onto
            // another branch (near a ghost, (1 − λ)I + λ J_G has a pole just past
            // λ = 1): λ = 1 is approached in shrinking steps.
            if z[n] - 1.0 > 0.1 * (1.0 - y[n]) && h > h_min {
                h *= 0.5;
                continue;
            }
            // Start the end game from the secant's point at λ = 1.
            let s = (1.0 - y[n]) / (z[n] - y[n]);
            for k in 0..n {
                y[k] += s * (z[k] - y[k]);
            }
            y[n] = 1.0;
            crossed = true;
            break;
        }
        y.copy_from_slice(&z);
        if (t_new[n] < 0.0) != (t[n] < 0.0) {
            turns += 1;
        }
        t = t_new;
        if iters <= 3 && cos > 0.99 {
            h = (1.5 * h).min(h_max);
        }
    }
    let x = y[..n].to_vec();
    if !crossed {
        return Tracked { x, converged: false, steps, turns };
    }
    end_game(&mut g, x, &mut jac, tol, (steps, turns))
}

/// The corrector of one step: Newton on H(z) = 0 within the hyperplane
/// tᵀ(z − y_pred) = 0, from z = y_pred, with `augmented` the augmented Jacobian and H at
/// z. The corrections must shrink (by half at least, and the first is at most half the
/// step `h`): a corrector that wanders may be converging to another branch. Returns
/// whether it converged (a correction below 10⁻⁹·`scale`) and the iterations made.
fn correct(
    augmented: &mut impl FnMut(&[f64], &[f64], &mut [f64], &mut [f64]) -> f64,
    (z, y_pred, t): (&mut [f64], &[f64], &[f64]),
    (aug, rhs): (&mut [f64], &mut [f64]),
    h: f64,
    scale: f64,
) -> (bool, usize) {
    let m = z.len();
    let n = m - 1;
    z.copy_from_slice(y_pred);
    let mut iters = 0;
    let mut last_dz = f64::INFINITY;
    for _ in 0..MAX_CORRECTOR {
        iters += 1;
        augmented(z, t, aug, rhs);
        for v in rhs[..n].iter_mut() {
            *v = -*v;
        }
        rhs[n] = -(0..m).map(|k| t[k] * (z[k] - y_pred[k])).sum::<f64>();
        if lu_solve(m, aug, rhs).is_none() {
            break;
        }
        let dz = norm(rhs);
        if !dz.is_finite() || dz > 0.5 * h.min(last_dz) {
            break;
        }
        for k in 0..m {
            z[k] += rhs[k];
        }
        last_dz = dz;
        if dz <= 1e-9 * scale {
            return (true, iters);
        }
    }
    (false, iters)
}

/// The end game once the curve has crossed λ = 1 at `x`: Newton on G there, to
/// ‖G(x)‖∞ ≤ `tol`, in at most [`MAX_END_GAME`] steps (added to `steps`).
fn end_game(
    g: &mut impl FnMut(&[f64], &mut [f64], &mut [f64]),
    mut x: Vec<f64>,
    jac: &mut [f64],
    tol: f64,
    (mut steps, turns): (usize, usize),
) -> Tracked {
    let n = x.len();
    let mut b = vec![0.0; n];
    for _ in 0..MAX_END_GAME {
        g(&x, &mut b, jac);
        let res = norm_inf(&b);
        if res <= tol {
            return Tracked { x, converged: true, steps, turns };
        }
        steps += 1;
        if lu_solve(n, jac, &mut b).is_none() {
            break;
        }
        for (xi, d) in x.iter_mut().zip(&b) {
            *xi -= d;
        }
    }
    g(&x, &mut b, jac);
    let converged = norm_inf(&b) <= tol;
    Tracked { x, converged, steps, turns }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Newton's method on x³ − 2x + 2 from 0 cycles 0 → 1 → 0; the homotopy from the
    /// same start reaches the real root.
    #[test]
    fn finds_the_root_where_newton_cycles() {
        let g = |x: &[f64], gx: &mut [f64], j: &mut [f64]| {
            gx[0] = x[0].powi(3) - 2.0 * x[0] + 2.0;
            j[0] = 3.0 * x[0] * x[0] - 2.0;
        };
        let mut x = 0.0f64;
        for _ in 0..2 {
            x -= (x.powi(3) - 2.0 * x + 2.0) / (3.0 * x * x - 2.0);
        }
        assert_eq!(x, 0.0, "Newton's 2-cycle");
        let out = track(&[0.0], 1e-14, g);
        assert!(out.converged, "{out:?}");
        assert!((out.x[0] - -1.769_292_354_238_631_4).abs() < 1e-12, "{out:?}");
    }

    /// G(x) = x − 2 tanh(2x) − 1.2 has one root, x ≈ 3.2, and a ghost at x ≈ −0.66
    /// where |G| has a local minimum of 0.126. Newton with backtracking from −3 stalls at
    /// the ghost; the homotopy's curve from −3 turns back in λ twice around it and
    /// reaches the root.
    #[test]
    fn follows_turning_points_past_a_ghost() {
        let gs = |x: f64| x - 2.0 * (2.0 * x).tanh() - 1.2;
        let dg = |x: f64| 1.0 - 4.0 / (2.0 * x).cosh().powi(2);
        let mut x = -3.0f64;
        for _ in 0..200 {
            let d = -gs(x) / dg(x);
            let mut t = 1.0;
            while gs(x + t * d).abs() >= gs(x).abs() && t > 1e-12 {
                t *= 0.5;
            }
            if t <= 1e-12 {
                break;
            }
            x += t * d;
        }
        assert!(gs(x).abs() > 0.1 && (x + 0.66).abs() < 0.01, "backtracking Newton: {x}");
        let out = track(&[-3.0], 1e-14, |x, gx, j| {
            gx[0] = gs(x[0]);
            j[0] = dg(x[0]);
        });
        assert!(out.converged, "{out:?}");
        assert_eq!(out.turns, 2, "{out:?}");
        assert!((out.x[0] - 3.199_988_956_452_372).abs() < 1e-12, "{out:?}");
    }
}
