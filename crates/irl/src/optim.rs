//! Optimisers of J(θ): gradient descent as in the paper (fixed step, and a backtracking
//! variant) and L-BFGS with a line search that satisfies the strong Wolfe conditions.
//!
//! With the `paper` gradient (Eqs. 7–9), which is not the gradient of J, the Wolfe line
//! search may fail: L-BFGS then resets its memory and takes a backtracking gradient step,
//! and says so in the trace.
//!
//! Only the gradient-norm test guarantees a stationary point; the relative change of J,
//! the iteration limit, a failed descent and a caller's stop can end anywhere. Every
//! result says whether its θ is stationary and, when it is not, carries the warning a
//! front end shows ([`stationarity`]), for every stop reason alike.
//!
//! ## Reference
//! J. Nocedal and S. J. Wright, *Numerical Optimization*, 2nd ed., Springer 2006:
//! Algorithm 7.4 (L-BFGS two-loop recursion), Algorithms 3.5–3.6 (strong Wolfe line search).

use crate::IrlError;
use crate::objective::Evaluation;
use mdp::Short;
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;
use std::ops::ControlFlow;
use std::time::Instant;

/// Which optimiser.
#[derive(Copy, Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Optimizer {
    /// L-BFGS with memory 10 and a strong Wolfe line search.
    Lbfgs,
    /// θ ← θ − step·∇J (the paper's gradient descent).
    Gd {
        /// The fixed step.
        step: f64,
    },
    /// Gradient descent with Armijo backtracking.
    GdBacktracking,
}

/// Iterations in a row whose |ΔJ| is within `rel_tol` before the relative-change stop: one
/// short step of a line search (a Wolfe step of 4·10⁻² on a flat ridge, where ∇J was still
/// 1.9·10⁻⁵) is not convergence; two in a row is the usual safeguard.
pub const SMALL_CHANGES: usize = 2;

/// Stopping rules.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StopRule {
    /// Stop when ‖∇J‖₂ ≤ grad_tol.
    pub grad_tol: f64,
    /// Stop when |ΔJ| ≤ rel_tol · max(1, |J|) in [`SMALL_CHANGES`] iterations in a row.
    pub rel_tol: f64,
    /// Iteration limit.
    pub max_iters: usize,
}

/// Why the optimiser stopped. Only [`StopReason::GradientNorm`] means θ is a stationary
/// point (‖∇J‖₂ ≤ grad_tol); every other reason can end above the tolerance, and then the
/// result says so ([`OptimResult::stationary`], [`OptimResult::warning`]).
#[derive(Copy, Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StopReason {
    /// The gradient norm fell below the tolerance.
    GradientNorm,
    /// The relative change of J fell below the tolerance.
    RelativeChange,
    /// The iteration limit was reached.
    IterationLimit,
    /// No step along the search direction or the negative gradient decreased J.
    NoDescent,
    /// The progress callback asked to stop ([`minimize_until`]).
    Stopped,
}

impl StopReason {
    /// The name the JSON output and the messages use (`relative-change`).
    pub fn name(self) -> &'static str {
        match self {
            StopReason::GradientNorm => "gradient-norm",
            StopReason::RelativeChange => "relative-change",
            StopReason::IterationLimit => "iteration-limit",
            StopReason::NoDescent => "no-descent",
            StopReason::Stopped => "stopped",
        }
    }
}

/// Whether the optimiser's last point is stationary, ‖∇J‖₂ = `grad_norm` ≤ grad_tol (a
/// NaN norm is not), and if it is not, the warning that says so, whatever the stop
/// reason: the reason, ‖∇J‖, grad_tol and what to change, e.g. `stopped by
/// relative-change with ‖∇J‖ = 5.123e1 above grad_tol = 1.0e-6: θ is not a stationary
/// point (|ΔJ| of the last two iterations was at most rel_tol·max(1, |J|) ≈ 4.5e4 …)`. `j` is
/// J at that point.
pub fn stationarity(
    reason: StopReason,
    grad_norm: f64,
    j: f64,
    stop: &StopRule,
) -> (bool, Option<String>) {
    if grad_norm <= stop.grad_tol {
        return (true, None);
    }
    let stopped_by = match reason {
        StopReason::Stopped => "stopped by the caller".to_string(),
        r => format!("stopped by {}", r.name()),
    };
    let advice = match reason {
        StopReason::RelativeChange => format!(
            " (|ΔJ| of the last two iterations was at most rel_tol·max(1, |J|) ≈ {:.1e}, J = \
             {:.3e}: lower rel_tol, or make |J| smaller; a large μ·g(ȳ), such as a SoftMin's \
             with a large τ, makes the test loose)",
            stop.rel_tol * j.abs().max(1.0),
            j
        ),
        StopReason::IterationLimit => {
            format!(" (after max_iters = {} iterations: raise max_iters)", stop.max_iters)
        }
        StopReason::NoDescent => " (no step along the search direction or −∇J decreased J: \
                                  with the paper gradient, which is not ∇J, try the exact one)"
            .to_string(),
        StopReason::Stopped | StopReason::GradientNorm => String::new(),
    };
    let warning = format!(
        "{stopped_by} with ‖∇J‖ = {grad_norm:.3e} above grad_tol = {:.1e}: θ is not a \
         stationary point{advice}",
        stop.grad_tol
    );
    (false, Some(warning))
}

/// One iteration of the optimiser.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct TraceEntry {
    /// Iteration (0 = the starting point).
    pub iter: usize,
    /// J_mle.
    pub j_mle: f64,
    /// J_side (the objective minimised).
    pub j: f64,
    /// g(ȳ) (NaN when not computed).
    pub g: f64,
    /// ‖∇J‖₂.
    pub grad_norm: f64,
    /// θ.
    pub theta: Vec<f64>,
    /// Step length taken to get here.
    pub step: f64,
    /// Seconds since the start.
    pub seconds: f64,
    /// Objective evaluations so far.
    pub evaluations: usize,
    /// What happened (line-search fallback and the like).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
}

/// The optimiser's result.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct OptimResult {
    /// The final evaluation (at the returned θ).
    pub last: Evaluation,
    /// Why it stopped.
    pub reason: StopReason,
    /// Whether the returned θ is a stationary point, ‖∇J‖₂ ≤ grad_tol: always for
    /// [`StopReason::GradientNorm`], and for no other reason but a [`StopReason::Stopped`]
    /// that happened to be there.
    pub stationary: bool,
    /// When θ is not a stationary point, the warning to show ([`stationarity`]): the stop
    /// reason, ‖∇J‖, grad_tol and what to change.
    pub warning: Option<String>,
    /// Every iteration.
    pub trace: Vec<TraceEntry>,
}

fn norm(x: &[f64]) -> f64 {
    x.iter().map(|v| v * v).sum::<f64>().sqrt()
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn axpy(x: &[f64], a: f64, d: &[f64]) -> Vec<f64> {
    x.iter().zip(d).map(|(xi, di)| xi + a * di).collect()
}

/// The objective as the optimiser sees it: value and gradient at θ.
pub trait Objective {
    /// Evaluates J and ∇J at θ.
    fn eval(&mut self, theta: &[f64]) -> Result<Evaluation, IrlError>;
}

impl<F: FnMut(&[f64]) -> Result<Evaluation, IrlError>> Objective for F {
    fn eval(&mut self, theta: &[f64]) -> Result<Evaluation, IrlError> {
        self(theta)
    }
}

struct Run<'o, O: Objective> {
    obj: &'o mut O,
    evals: usize,
    start: Instant,
    /// Called after each iteration (progress bars); `Break` stops the run.
    on_iter: &'o mut dyn FnMut(&TraceEntry) -> ControlFlow<()>,
    /// Whether `on_iter` asked to stop.
    stop_requested: bool,
    trace: Vec<TraceEntry>,
}

impl<O: Objective> Run<'_, O> {
    /// Evaluates; a failed solve (e.g. a θ so large that Eq. 3 has no unique fixed point)
    /// is an infinitely bad point for the line search, not an abort. A solve that ran out
    /// of time is an abort: the budget is the user's, and a line search that went on
    /// trying points would spend it again at each. A step that overflowed θ itself (a
    /// huge step or gradient) is such a point too, and is not evaluated: a θ that is not
    /// finite is bad input only where the caller gave it.
    fn try_eval(&mut self, theta: &[f64]) -> Result<Option<Evaluation>, IrlError> {
        if theta.iter().any(|t| !t.is_finite()) {
            return Ok(None);
        }
        self.evals += 1;
        match self.obj.eval(theta) {
            Ok(e)
                if e.j.is_finite()
                    && e.gradient.as_ref().is_some_and(|g| g.iter().all(|x| x.is_finite())) =>
            {
                Ok(Some(e))
            }
            Ok(_) => Ok(None),
            Err(e @ IrlError::Solver(solvers::SolverError::OverTime { .. })) => Err(e),
            Err(IrlError::Solver(_)) => Ok(None),
            Err(e) => Err(e),
        }
    }

    fn record(&mut self, iter: usize, e: &Evaluation, step: f64, note: Option<String>) {
        let entry = TraceEntry {
            iter,
            j_mle: e.j_mle,
            j: e.j,
            g: e.g,
            grad_norm: norm(e.gradient.as_deref().unwrap_or(&[])),
            theta: e.theta.clone(),
            step,
            seconds: self.start.elapsed().as_secs_f64(),
            evaluations: self.evals,
            note,
        };
        self.stop_requested |= (self.on_iter)(&entry).is_break();
        self.trace.push(entry);
    }

    /// Armijo backtracking along `d` from `x` (value `f`, slope `slope` < 0).
    fn backtrack(
        &mut self,
        x: &[f64],
        f: f64,
        d: &[f64],
        slope: f64,
        mut step: f64,
    ) -> Result<Option<(Evaluation, f64)>, IrlError> {
        for _ in 0..40 {
            let xn = axpy(x, step, d);
            if let Some(e) = self.try_eval(&xn)? {
                if e.j <= f + 1e-4 * step * slope {
                    return Ok(Some((e, step)));
                }
            }
            step *= 0.5;
        }
        Ok(None)
    }

    /// Strong Wolfe line search (Nocedal & Wright Alg. 3.5 with the zoom of Alg. 3.6).
    fn wolfe(
        &mut self,
        x: &[f64],
        e0: &Evaluation,
        d: &[f64],
        step0: f64,
    ) -> Result<Option<(Evaluation, f64)>, IrlError> {
        let (c1, c2) = (1e-4, 0.9);
        let f0 = e0.j;
        let g0 = e0.gradient.as_deref().unwrap_or(&[]);
        let dphi0 = dot(g0, d);
        if dphi0 >= 0.0 {
            return Ok(None);
        }
        let phi = |e: &Evaluation| e.j;
        let dphi = |e: &Evaluation| dot(e.gradient.as_deref().unwrap_or(&[]), d);
        let mut a_prev = 0.0;
        let mut e_prev: Option<Evaluation> = None;
        let mut a = step0;
        let mut zoom: Option<(f64, Option<Evaluation>, f64)> = None;
        for i in 0..30 {
            let Some(e) = self.try_eval(&axpy(x, a, d))? else {
                // Failed solve: treat as too far.
                zoom = Some((a_prev, e_prev.clone(), a));
                break;
            };
            let f_prev = e_prev.as_ref().map_or(f0, phi);
            if phi(&e) > f0 + c1 * a * dphi0 || (i > 0 && phi(&e) >= f_prev) {
                zoom = Some((a_prev, e_prev.clone(), a));
                break;
            }
            let de = dphi(&e);
            if de.abs() <= -c2 * dphi0 {
                return Ok(Some((e, a)));
            }
            if de >= 0.0 {
                zoom = Some((a, Some(e), a_prev));
                break;
            }
            a_prev = a;
            e_prev = Some(e);
            a *= 2.0;
        }
        let Some((mut lo, mut e_lo, mut hi)) = zoom else {
            return Ok(e_prev.map(|e| (e, a_prev)));
        };
        for _ in 0..40 {
            let a = 0.5 * (lo + hi);
            let f_lo = e_lo.as_ref().map_or(f0, phi);
            let Some(e) = self.try_eval(&axpy(x, a, d))? else {
                hi = a;
                continue;
            };
            if phi(&e) > f0 + c1 * a * dphi0 || phi(&e) >= f_lo {
                hi = a;
            } else {
                let de = dphi(&e);
                if de.abs() <= -c2 * dphi0 {
                    return Ok(Some((e, a)));
                }
                if de * (hi - lo) >= 0.0 {
                    hi = lo;
                }
                lo = a;
                e_lo = Some(e);
            }
            if (hi - lo).abs() < 1e-14 * lo.abs().max(1e-14) {
                break;
            }
        }
        Ok(None)
    }
}

/// The evaluation at θ₀, or why the run cannot start there: the solve that failed (a
/// failed run, as the solver said), or the quantity that is not finite and what to change
/// (a failed run too: `IrlError::Numerical`).
fn start_point(
    first: Result<Evaluation, IrlError>,
    theta0: &[f64],
) -> Result<Evaluation, IrlError> {
    let at = || {
        let shown: Vec<String> = theta0.iter().map(|&x| Short(x).to_string()).collect();
        format!("the objective cannot be evaluated at the starting θ [{}]", shown.join(", "))
    };
    let e = first?;
    let why = if !e.j_mle.is_finite() {
        format!(
            "J_mle (Eq. 4) is {}: a demonstrated action has probability 0 under π_θ₀; start \
             from a smaller θ (`init: Zeros`)",
            Short(e.j_mle)
        )
    } else if !e.j.is_finite() {
        format!(
            "J = J_mle − μ·g(ȳ) + λ‖θ‖² overflows to {} (J_mle = {}, g(ȳ) = {}): μ or λ is too \
             large; use a μ and a λ of at most about 1e300 / |g| (the paper's μ is 0.01 to 1)",
            Short(e.j),
            Short(e.j_mle),
            Short(e.g)
        )
    } else {
        match e.gradient.as_ref().and_then(|g| g.iter().position(|x| !x.is_finite())) {
            Some(i) => format!(
                "entry {i} of ∇J is {} (J = {}): μ·∂g/∂θ or λθ overflows; use a smaller μ or λ",
                Short(e.gradient.as_ref().map_or(f64::NAN, |g| g[i])),
                Short(e.j)
            ),
            None if e.gradient.is_none() => "no gradient was computed".to_string(),
            None => return Ok(e),
        }
    };
    Err(IrlError::Numerical(format!("{}: {why}", at())))
}

/// Minimises the objective from θ₀. `on_iter` sees every trace entry as it is made.
pub fn minimize(
    obj: &mut impl Objective,
    theta0: &[f64],
    optimizer: Optimizer,
    stop: &StopRule,
    on_iter: &mut dyn FnMut(&TraceEntry),
) -> Result<OptimResult, IrlError> {
    minimize_until(obj, theta0, optimizer, stop, &mut |e| {
        on_iter(e);
        ControlFlow::Continue(())
    })
}

/// [`minimize`], where `on_iter` may also stop the run: after an entry for which it
/// returns `ControlFlow::Break(())`, the optimiser ends at that entry's θ with
/// [`StopReason::Stopped`] (a caller's interrupt, e.g. the Python package's callback).
pub fn minimize_until(
    obj: &mut impl Objective,
    theta0: &[f64],
    optimizer: Optimizer,
    stop: &StopRule,
    on_iter: &mut dyn FnMut(&TraceEntry) -> ControlFlow<()>,
) -> Result<OptimResult, IrlError> {
    let mut run = Run {
        obj,
        evals: 0,
        start: Instant::now(),
        on_iter,
        stop_requested: false,
        trace: Vec::new(),
    };
    run.evals += 1;
    let mut cur = start_point(run.obj.eval(theta0), theta0)?;
    run.record(0, &cur, 0.0, None);
    let mut memory: VecDeque<(Vec<f64>, Vec<f64>)> = VecDeque::new();
    let mut gd_step = match optimizer {
        Optimizer::Gd { step } => step,
        _ => 1.0,
    };
    let mut reason = StopReason::IterationLimit;
    // Iterations in a row whose change of J was within rel_tol.
    let mut small_changes = 0;
    for iter in 1..=stop.max_iters {
        if run.stop_requested {
            reason = StopReason::Stopped;
            break;
        }
        let g = cur.gradient.clone().unwrap_or_default();
        if norm(&g) <= stop.grad_tol {
            reason = StopReason::GradientNorm;
            break;
        }
        let x = cur.theta.clone();
        let mut note = None;
        let next = match optimizer {
            Optimizer::Gd { step } => {
                let xn = axpy(&x, -step, &g);
                match run.try_eval(&xn)? {
                    Some(e) => Some((e, step)),
                    None => return Err(left_the_region(step, &xn)),
                }
            }
            Optimizer::GdBacktracking => {
                let d: Vec<f64> = g.iter().map(|v| -v).collect();
                let r = run.backtrack(&x, cur.j, &d, -dot(&g, &g), gd_step * 2.0)?;
                if let Some((_, s)) = &r {
                    gd_step = *s;
                }
                r.map(|(e, s)| (e, s * norm(&g)))
            }
            Optimizer::Lbfgs => {
                let d = lbfgs_direction(&memory, &g);
                match run.wolfe(&x, &cur, &d, 1.0)? {
                    Some((e, a)) => Some((e, a * norm(&d))),
                    None => {
                        memory.clear();
                        note = Some(
                            "the Wolfe line search failed (no step along the L-BFGS \
                             direction met the Wolfe conditions: with the paper gradient it \
                             need not be a descent direction of J, and near a minimum or where \
                             J is ill-conditioned rounding can hide the decrease): took a \
                             backtracking gradient step and reset the L-BFGS memory"
                                .to_string(),
                        );
                        let dg: Vec<f64> = g.iter().map(|v| -v).collect();
                        let step0 = 1.0 / norm(&g).max(1e-300);
                        run.backtrack(&x, cur.j, &dg, -dot(&g, &g), step0)?
                            .map(|(e, s)| (e, s * norm(&g)))
                    }
                }
            }
        };
        let Some((e, step)) = next else {
            reason = StopReason::NoDescent;
            break;
        };
        let f_old = cur.j;
        if optimizer == Optimizer::Lbfgs {
            remember(&mut memory, &x, &g, &e);
        }
        cur = e;
        run.record(iter, &cur, step, note);
        if run.stop_requested {
            reason = StopReason::Stopped;
            break;
        }
        let small = (f_old - cur.j).abs() <= stop.rel_tol * f_old.abs().max(1.0);
        small_changes = if small { small_changes + 1 } else { 0 };
        if small_changes >= SMALL_CHANGES {
            reason = if norm(cur.gradient.as_deref().unwrap_or(&[])) <= stop.grad_tol {
                StopReason::GradientNorm
            } else {
                StopReason::RelativeChange
            };
            break;
        }
    }
    if reason == StopReason::IterationLimit
        && norm(cur.gradient.as_deref().unwrap_or(&[])) <= stop.grad_tol
    {
        reason = StopReason::GradientNorm;
    }
    let (stationary, warning) =
        stationarity(reason, norm(cur.gradient.as_deref().unwrap_or(&[])), cur.j, stop);
    Ok(OptimResult { last: cur, reason, stationary, warning, trace: run.trace })
}

/// The error of a fixed gradient step that reached a θ (`xn`) where the objective cannot
/// be evaluated: Eq. (3) not solved there, or θ or the values beyond double precision.
fn left_the_region(step: f64, xn: &[f64]) -> IrlError {
    IrlError::Numerical(format!(
        "gradient descent with step {} left the region where Eq. (3) can be solved in double \
         precision, at θ = [{}]: use a smaller step",
        mdp::Short(step),
        xn.iter().map(|t| mdp::Short(*t).to_string()).collect::<Vec<_>>().join(", ")
    ))
}

/// The L-BFGS direction d = −H∇J by the two-loop recursion over the pairs (s, y) of
/// `memory` (oldest first), with the initial scaling γ = sᵀy / yᵀy of the newest pair
/// (1 / ‖∇J‖ without one).
///
/// ## Reference
///
/// J. Nocedal, S. J. Wright, *Numerical Optimization*, 2nd ed., Alg. 7.4.
fn lbfgs_direction(memory: &VecDeque<(Vec<f64>, Vec<f64>)>, g: &[f64]) -> Vec<f64> {
    let mut q = g.to_vec();
    let mut alphas = Vec::with_capacity(memory.len());
    for (s, y) in memory.iter().rev() {
        let a = dot(s, &q) / dot(y, s);
        q = axpy(&q, -a, y);
        alphas.push(a);
    }
    let gamma = memory.back().map_or(1.0 / norm(g).max(1e-300), |(s, y)| dot(s, y) / dot(y, y));
    let mut r: Vec<f64> = q.iter().map(|v| v * gamma).collect();
    for ((s, y), a) in memory.iter().zip(alphas.iter().rev()) {
        let b = dot(y, &r) / dot(y, s);
        r = axpy(&r, a - b, s);
    }
    r.iter().map(|v| -v).collect()
}

/// Keeps the step s = θ' − θ and the gradient change y = ∇J' − ∇J of the step from `x`
/// (gradient `g`) to `e` in the L-BFGS `memory` (at most 10 pairs) when the curvature
/// condition sᵀy > 10⁻¹²‖s‖‖y‖ holds.
fn remember(memory: &mut VecDeque<(Vec<f64>, Vec<f64>)>, x: &[f64], g: &[f64], e: &Evaluation) {
    let s: Vec<f64> = e.theta.iter().zip(x).map(|(a, b)| a - b).collect();
    let gn = e.gradient.clone().unwrap_or_default();
    let y: Vec<f64> = gn.iter().zip(g).map(|(a, b)| a - b).collect();
    if dot(&s, &y) > 1e-12 * norm(&s) * norm(&y) {
        memory.push_back((s, y));
        if memory.len() > 10 {
            memory.pop_front();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An Evaluation of a plain function with a given "gradient".
    fn point(theta: &[f64], j: f64, g: Vec<f64>) -> Evaluation {
        Evaluation {
            theta: theta.to_vec(),
            j_mle: j,
            g: f64::NAN,
            j,
            gradient: Some(g),
            q: None,
            y: None,
            q_iterations: 0,
            seconds: 0.0,
        }
    }

    /// Rosenbrock's function, the classic test of a quasi-Newton method.
    fn rosenbrock(t: &[f64]) -> Result<Evaluation, IrlError> {
        let (x, y) = (t[0], t[1]);
        let f = (1.0 - x).powi(2) + 100.0 * (y - x * x).powi(2);
        let g = vec![-2.0 * (1.0 - x) - 400.0 * x * (y - x * x), 200.0 * (y - x * x)];
        Ok(point(t, f, g))
    }

    fn stop(max_iters: usize) -> StopRule {
        StopRule { grad_tol: 1e-8, rel_tol: 0.0, max_iters }
    }

    /// A start where J or ∇J is not finite is an error naming the quantity, its value and
    /// what to change, with θ₀ in short form; a failed solve stays the solver's error.
    #[test]
    fn a_start_that_cannot_be_evaluated_says_which_quantity_and_what_to_change() {
        let at = [1e-300, 0.5];
        let message = |j_mle: f64, j: f64, g: Vec<f64>| {
            let mut obj = |t: &[f64]| Ok(Evaluation { j_mle, g: 3.0, ..point(t, j, g.clone()) });
            let e = minimize(&mut obj, &at, Optimizer::Lbfgs, &stop(5), &mut |_| {});
            e.err().map(|e| e.to_string()).unwrap_or_default()
        };
        let start = "the objective cannot be evaluated at the starting θ [1e-300, 0.5]";
        let m = message(1.0, f64::INFINITY, vec![0.0, 0.0]);
        assert!(m.contains(start) && m.contains("overflows to inf") && m.contains("μ"), "{m}");
        assert!(m.contains("g(ȳ) = 3"), "{m}");
        let m = message(f64::INFINITY, f64::INFINITY, vec![0.0, 0.0]);
        assert!(m.contains("J_mle (Eq. 4) is inf"), "{m}");
        let m = message(1.0, 1.0, vec![0.0, f64::NEG_INFINITY]);
        assert!(m.contains("entry 1 of ∇J is -inf"), "{m}");
        let mut failing = |_: &[f64]| -> Result<Evaluation, IrlError> {
            Err(IrlError::Solver(solvers::SolverError::Singular { what: "a block".into() }))
        };
        let e = minimize(&mut failing, &at, Optimizer::Lbfgs, &stop(5), &mut |_| {});
        assert!(matches!(e, Err(IrlError::Solver(_))), "{:?}", e.err());
    }

    #[test]
    fn lbfgs_finds_the_rosenbrock_minimum() {
        let mut obj = rosenbrock;
        let r =
            minimize(&mut obj, &[-1.2, 1.0], Optimizer::Lbfgs, &stop(200), &mut |_| {}).unwrap();
        assert_eq!(r.reason, StopReason::GradientNorm);
        assert!((r.last.theta[0] - 1.0).abs() < 1e-6 && (r.last.theta[1] - 1.0).abs() < 1e-6);
        assert!(r.trace.len() < 100, "{} iterations", r.trace.len());
        assert!(r.trace.iter().all(|e| e.note.is_none()));
    }

    #[test]
    fn a_callback_that_breaks_stops_the_run_at_its_entry() {
        for (opt, at) in
            [(Optimizer::Lbfgs, 0), (Optimizer::Lbfgs, 4), (Optimizer::GdBacktracking, 2)]
        {
            let mut obj = rosenbrock;
            let mut on_iter = |e: &TraceEntry| {
                if e.iter == at { ControlFlow::Break(()) } else { ControlFlow::Continue(()) }
            };
            let r = minimize_until(&mut obj, &[-1.2, 1.0], opt, &stop(200), &mut on_iter).unwrap();
            assert_eq!(r.reason, StopReason::Stopped, "{opt:?} at {at}");
            assert_eq!(r.trace.len(), at + 1, "{opt:?} at {at}");
            assert_eq!(r.last.theta, r.trace[at].theta);
        }
    }

    #[test]
    fn gradient_descent_converges_on_a_quadratic() {
        let mut quad =
            |t: &[f64]| Ok(point(t, t[0] * t[0] + 3.0 * t[1] * t[1], vec![2.0 * t[0], 6.0 * t[1]]));
        for opt in [Optimizer::Gd { step: 0.1 }, Optimizer::GdBacktracking] {
            let r = minimize(&mut quad, &[1.0, -2.0], opt, &stop(2000), &mut |_| {}).unwrap();
            assert_eq!(r.reason, StopReason::GradientNorm, "{opt:?}");
            assert!(r.last.theta.iter().all(|x| x.abs() < 1e-8), "{opt:?}: {:?}", r.last.theta);
        }
    }

    #[test]
    fn a_wrong_gradient_makes_lbfgs_fall_back_and_say_so() {
        // The "gradient" is rotated by 80°: a descent direction, but not the gradient, so
        // the curvature condition fails and the Wolfe search gives up.
        let mut obj = |t: &[f64]| {
            let g = [2.0 * t[0], 2.0 * t[1]];
            let (c, s) = (80f64.to_radians().cos(), 80f64.to_radians().sin());
            Ok(point(t, t[0] * t[0] + t[1] * t[1], vec![c * g[0] - s * g[1], s * g[0] + c * g[1]]))
        };
        let r = minimize(&mut obj, &[3.0, 1.0], Optimizer::Lbfgs, &stop(50), &mut |_| {}).unwrap();
        assert!(
            r.trace
                .iter()
                .any(|e| e.note.as_deref().is_some_and(|n| n.contains("line search failed")))
        );
        assert!(r.last.j < 10.0);
    }

    #[test]
    fn every_iteration_is_traced_and_reported() {
        let mut seen = 0;
        let mut obj = rosenbrock;
        let r = minimize(&mut obj, &[0.0, 0.0], Optimizer::Lbfgs, &stop(5), &mut |_| seen += 1)
            .unwrap();
        assert_eq!(r.reason, StopReason::IterationLimit);
        assert_eq!(r.trace.len(), 6);
        assert_eq!(seen, 6);
        assert!(r.trace.windows(2).all(|w| w[1].j <= w[0].j));
    }
}
