//! Every stop of the optimiser says whether its θ is a stationary point (‖∇J‖₂ ≤
//! grad_tol), for every stop reason, and carries the warning a front end shows when it
//! is not: one table over the stop reasons on plain functions, and the paper's task with
//! `g: SoftMin(tau: 1e20)` (issue 27: one iteration, stopped by relative-change at
//! ‖∇J‖ = 51, with no warning).

use irl::{
    Aggregate, Case, Evaluation, FitOptions, IrlError, Learner, LoadedTask, Optimizer, StopReason,
    StopRule, Task, TraceEntry, minimize_until,
};
use std::ops::ControlFlow;

/// An evaluation of a plain function with the given "gradient".
fn point(theta: &[f64], j: f64, gradient: Vec<f64>) -> Evaluation {
    Evaluation {
        theta: theta.to_vec(),
        j_mle: j,
        g: f64::NAN,
        j,
        gradient: Some(gradient),
        q: None,
        y: None,
        q_iterations: 0,
        seconds: 0.0,
    }
}

type Function = fn(&[f64]) -> Result<Evaluation, IrlError>;

/// x² + 3y².
fn quadratic(t: &[f64]) -> Result<Evaluation, IrlError> {
    Ok(point(t, t[0] * t[0] + 3.0 * t[1] * t[1], vec![2.0 * t[0], 6.0 * t[1]]))
}

/// 10⁸ + x² + 3y²: the offset makes rel_tol·|J| larger than any decrease, as μ·g(ȳ) of a
/// SoftMin with a large τ does on the paper's task (and no gradient step lands on the
/// minimum, so two small changes in a row come before it).
fn offset_quadratic(t: &[f64]) -> Result<Evaluation, IrlError> {
    Ok(point(t, 1e8 + t[0] * t[0] + 3.0 * t[1] * t[1], vec![2.0 * t[0], 6.0 * t[1]]))
}

/// Rosenbrock's function.
fn rosenbrock(t: &[f64]) -> Result<Evaluation, IrlError> {
    let (x, y) = (t[0], t[1]);
    let f = (1.0 - x).powi(2) + 100.0 * (y - x * x).powi(2);
    Ok(point(t, f, vec![-2.0 * (1.0 - x) - 400.0 * x * (y - x * x), 200.0 * (y - x * x)]))
}

/// x² + y² with the gradient's sign flipped: no step against it decreases J.
fn wrong_sign(t: &[f64]) -> Result<Evaluation, IrlError> {
    Ok(point(t, t[0] * t[0] + t[1] * t[1], vec![-2.0 * t[0], -2.0 * t[1]]))
}

struct StopCase {
    name: &'static str,
    f: Function,
    theta0: [f64; 2],
    optimizer: Optimizer,
    stop: StopRule,
    /// The iteration after which the callback stops the run.
    break_at: Option<usize>,
    reason: StopReason,
    stationary: bool,
    /// What the warning says beside the reason, ‖∇J‖ and grad_tol.
    advice: &'static str,
}

fn rule(grad_tol: f64, rel_tol: f64, max_iters: usize) -> StopRule {
    StopRule { grad_tol, rel_tol, max_iters }
}

#[test]
fn every_stop_reason_says_whether_theta_is_stationary_and_warns_when_not() {
    let cases = [
        StopCase {
            name: "gradient norm",
            f: quadratic,
            theta0: [1.0, -2.0],
            optimizer: Optimizer::GdBacktracking,
            stop: rule(1e-8, 0.0, 2000),
            break_at: None,
            reason: StopReason::GradientNorm,
            stationary: true,
            advice: "",
        },
        StopCase {
            name: "relative change above the tolerance",
            f: offset_quadratic,
            theta0: [3.0, 4.0],
            optimizer: Optimizer::GdBacktracking,
            stop: rule(1e-6, 1e-6, 500),
            break_at: None,
            reason: StopReason::RelativeChange,
            stationary: false,
            advice: "lower rel_tol",
        },
        StopCase {
            name: "relative change at a minimum is the gradient norm",
            f: quadratic,
            theta0: [1.0, 0.0],
            optimizer: Optimizer::GdBacktracking,
            stop: rule(1e-8, 0.5, 500),
            break_at: None,
            reason: StopReason::GradientNorm,
            stationary: true,
            advice: "",
        },
        StopCase {
            name: "iteration limit",
            f: rosenbrock,
            theta0: [0.0, 0.0],
            optimizer: Optimizer::Lbfgs,
            stop: rule(1e-8, 0.0, 5),
            break_at: None,
            reason: StopReason::IterationLimit,
            stationary: false,
            advice: "after max_iters = 5 iterations: raise max_iters",
        },
        StopCase {
            name: "no descent, gradient descent",
            f: wrong_sign,
            theta0: [1.0, 2.0],
            optimizer: Optimizer::GdBacktracking,
            stop: rule(1e-8, 0.0, 50),
            break_at: None,
            reason: StopReason::NoDescent,
            stationary: false,
            advice: "no step along the search direction or −∇J decreased J",
        },
        StopCase {
            name: "no descent, L-BFGS",
            f: wrong_sign,
            theta0: [1.0, 2.0],
            optimizer: Optimizer::Lbfgs,
            stop: rule(1e-8, 0.0, 50),
            break_at: None,
            reason: StopReason::NoDescent,
            stationary: false,
            advice: "try the exact one",
        },
        StopCase {
            name: "stopped by the caller",
            f: rosenbrock,
            theta0: [-1.2, 1.0],
            optimizer: Optimizer::Lbfgs,
            stop: rule(1e-8, 0.0, 200),
            break_at: Some(2),
            reason: StopReason::Stopped,
            stationary: false,
            advice: "",
        },
        StopCase {
            name: "stopped by the caller at a minimum",
            f: quadratic,
            theta0: [0.0, 0.0],
            optimizer: Optimizer::Lbfgs,
            stop: rule(1e-8, 0.0, 200),
            break_at: Some(0),
            reason: StopReason::Stopped,
            stationary: true,
            advice: "",
        },
    ];
    for c in cases {
        let mut f = c.f;
        let mut on_iter = |e: &TraceEntry| {
            if Some(e.iter) == c.break_at {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        };
        let r = minimize_until(&mut f, &c.theta0, c.optimizer, &c.stop, &mut on_iter)
            .unwrap_or_else(|e| panic!("{}: {e}", c.name));
        assert_eq!((r.reason, r.stationary), (c.reason, c.stationary), "{}", c.name);
        let grad_norm = r.trace.last().map_or(f64::NAN, |e| e.grad_norm);
        assert_eq!(r.stationary, grad_norm <= c.stop.grad_tol, "{}: ‖∇J‖ = {grad_norm}", c.name);
        match &r.warning {
            None => assert!(r.stationary, "{}: not stationary, no warning", c.name),
            Some(w) => {
                assert!(!r.stationary, "{}: stationary, warning {w}", c.name);
                let stopped_by = match c.reason {
                    StopReason::Stopped => "stopped by the caller".to_string(),
                    reason => format!("stopped by {}", reason.name()),
                };
                let head = format!(
                    "{stopped_by} with ‖∇J‖ = {grad_norm:.3e} above grad_tol = {:.1e}: θ is not \
                     a stationary point",
                    c.stop.grad_tol
                );
                assert!(w.starts_with(&head), "{}: {w}\nexpected it to start with {head}", c.name);
                assert!(w.contains(c.advice), "{}: {w} lacks {}", c.name, c.advice);
                assert!(!w.ends_with('.') && !w.starts_with(char::is_uppercase), "{w}");
            }
        }
    }
}

#[test]
fn stop_reason_names_are_their_json_spelling() {
    for reason in [
        StopReason::GradientNorm,
        StopReason::RelativeChange,
        StopReason::IterationLimit,
        StopReason::NoDescent,
        StopReason::Stopped,
    ] {
        assert_eq!(serde_json::to_value(reason).unwrap(), reason.name(), "{reason:?}");
    }
}

fn paper_task() -> LoadedTask {
    Task::load(format!("{}/../../fixtures/paper/task.ron", env!("CARGO_MANIFEST_DIR")))
        .expect("fixture loads")
}

/// The hostile run of issue 27: the SoftMin's −τ·log Σ exp(−ȳ/τ) ≈ −τ·log 86 puts J near
/// 4.5e18, so rel_tol·|J| ≈ 4.5e4 and the first steps pass the relative-change test far
/// from a stationary point: the run stops after `SMALL_CHANGES` of them, and the result
/// says that θ is not stationary.
#[test]
fn the_paper_task_with_a_huge_softmin_tau_is_flagged_as_not_stationary() {
    let task = paper_task();
    let mut settings = task.settings.clone();
    settings.g = Aggregate::SoftMin { tau: 1e20 };
    let learner = Learner::new(&task, Case::Three, None, None, None).unwrap();
    let fit = learner.fit(&FitOptions::new(settings.clone()), &mut |_| {}).unwrap();
    assert_eq!((fit.reason, fit.iterations), (StopReason::RelativeChange, irl::SMALL_CHANGES));
    assert!(fit.grad_norm > settings.grad_tol, "‖∇J‖ = {}", fit.grad_norm);
    assert!(!fit.stationary);
    let w = fit.warning.as_deref().expect("a warning");
    assert!(w.starts_with("stopped by relative-change with ‖∇J‖ = "), "{w}");
    assert!(w.contains("θ is not a stationary point") && w.contains("lower rel_tol"), "{w}");
    // The task as written converges: stationary, no warning.
    let fit = learner.fit(&FitOptions::new(task.settings.clone()), &mut |_| {}).unwrap();
    assert_eq!(fit.reason, StopReason::GradientNorm);
    assert!(fit.stationary && fit.warning.is_none(), "{:?}", fit.warning);
}
