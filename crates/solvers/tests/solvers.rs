//! Correctness of the solvers against independent computations: Bellman residuals, a
//! dense solve of Eq. (5), central finite differences of the fixed point and of the
//! fixed-π system, forward against adjoint gradients, and the non-convergence error.

mod common;

use common::*;
use mdp::{ActionId, MdpBuilder, StateId};
use proptest::prelude::*;
use solvers::{
    Assembly, DjDy, EvalOptions, Evaluator, GradientMode, GradientRequest, LinearMethod, Passes,
    PolicyModel, QMethod, QSolution, SolverError, SolverOptions, Target, YBar, YBarSolver,
};

fn opts(method: LinearMethod) -> EvalOptions {
    EvalOptions { linear: SolverOptions { method, ..Default::default() }, ..Default::default() }
}

/// A scalar objective of Q and ȳ with fixed random weights, for the gradient checks.
struct Objective {
    cq: Vec<f64>,
    cy: Vec<f64>,
}

impl Objective {
    fn new(seed: u64, n_rows: usize, n_states: usize) -> Self {
        Self { cq: random_theta(seed, n_rows, 1.0), cy: random_theta(seed + 7, n_states, 1.0) }
    }
    fn value(&self, ev: &mut Evaluator<'_>, f: &solvers::Features, theta: &[f64]) -> f64 {
        let sol = ev.solve_q(&f.reward(theta)).expect("Q converges");
        let y = ev.y_bar(&sol.pi).expect("ȳ solves");
        let jq: f64 = sol.q.iter().zip(&self.cq).map(|(a, b)| a * b).sum();
        let jy: f64 = y.y.iter().zip(&self.cy).map(|(a, b)| a * b).sum();
        jq + jy
    }
}

/// dJ/dθ of J with ∂J/∂Q = `dj_dq` and ∂J/∂ȳ = `dj_dy` (`None`: J does not depend on ȳ)
/// through the one entry point, [`Evaluator::gradient`], assembled by `assembly`; and ȳ.
fn gradient_by(
    ev: &mut Evaluator<'_>,
    (sol, f, mode): (&QSolution, &solvers::Features, GradientMode),
    dj_dq: &[f64],
    dj_dy: Option<&[f64]>,
    assembly: Assembly,
) -> Result<(Option<YBar>, Vec<f64>), SolverError> {
    let dj_dy = dj_dy.map_or(DjDy::None, DjDy::Constant);
    ev.gradient(sol, &GradientRequest { features: f, mode, dj_dq, dj_dy, assembly })
}

fn rel_err(a: &[f64], b: &[f64]) -> f64 {
    let num = a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>().sqrt();
    let den = b.iter().map(|y| y * y).sum::<f64>().sqrt().max(1e-8);
    num / den
}

#[test]
fn q_fixed_point_has_small_bellman_residual_and_direct_equals_iterative() {
    for seed in 0..40 {
        let mdp = random_mdp(seed, 12, 2);
        let f = random_features(seed, &mdp, 3);
        let theta = random_theta(seed, 3, 3.0);
        let r = f.reward(&theta);
        let mut direct = Evaluator::new(&mdp, 0.9, None, opts(LinearMethod::Direct)).unwrap();
        let mut iter = Evaluator::new(&mdp, 0.9, None, opts(LinearMethod::Iterative)).unwrap();
        let a = direct.solve_q(&r).unwrap();
        let b = iter.solve_q(&r).unwrap();
        assert!(PolicyModel::Boltzmann.bellman_residual(&mdp, &r, 0.9, &a.q) < 1e-9, "seed {seed}");
        assert!(PolicyModel::Boltzmann.bellman_residual(&mdp, &r, 0.9, &b.q) < 1e-9, "seed {seed}");
        for (x, y) in a.q.iter().zip(&b.q) {
            assert!((x - y).abs() < 1e-9 * (1.0 + x.abs()), "seed {seed}: {x} vs {y}");
        }
    }
}

#[test]
fn anderson_sweeps_reach_the_same_fixed_point_as_newton() {
    for seed in 0..40 {
        let mdp = random_mdp(seed, 12, 2);
        let f = random_features(seed, &mdp, 3);
        let r = f.reward(&random_theta(seed, 3, 3.0));
        let newton =
            Evaluator::new(&mdp, 0.9, None, EvalOptions::default()).unwrap().solve_q(&r).unwrap();
        let o = EvalOptions { q_method: QMethod::Anderson, ..Default::default() };
        let anderson = Evaluator::new(&mdp, 0.9, None, o).unwrap().solve_q(&r).unwrap();
        assert!(
            PolicyModel::Boltzmann.bellman_residual(&mdp, &r, 0.9, &anderson.q) < 1e-9,
            "seed {seed}"
        );
        for (x, y) in newton.q.iter().zip(&anderson.q) {
            assert!((x - y).abs() < 1e-9 * (1.0 + x.abs()), "seed {seed}: {x} vs {y}");
        }
    }
}

/// Newton (with its fall-back to accelerated sweeps) converges on every draw of a wide
/// sweep of random MDPs and reward scales, including draws where damped Newton steps and
/// plain sweeps used to undo each other.
#[test]
fn newton_converges_on_random_mdps_across_reward_scales() {
    for seed in 0..200 {
        for scale in [1.0, 3.0, 6.0] {
            let mdp = random_mdp(seed, 14, 2);
            let f = random_features(seed, &mdp, 3);
            let r = f.reward(&random_theta(seed, 3, scale));
            let mut ev = Evaluator::new(&mdp, 0.9, None, EvalOptions::default()).unwrap();
            let sol = ev.solve_q(&r).unwrap_or_else(|e| panic!("seed {seed} scale {scale}: {e}"));
            let big = sol.q.iter().fold(1.0f64, |m, x| m.max(x.abs()));
            assert!(
                PolicyModel::Boltzmann.bellman_residual(&mdp, &r, 0.9, &sol.q) < 1e-9 * big,
                "seed {seed} scale {scale}"
            );
        }
    }
    // The draw that once failed: damped steps and sweeps cycling at a residual of 8e-3.
    let mdp = random_mdp(187, 10, 2);
    let f = random_features(187, &mdp, 3);
    let r = f.reward(&random_theta(187, 3, 1.0616203695001658));
    let o = EvalOptions { q_tol: 1e-15, ..Default::default() };
    Evaluator::new(&mdp, 0.9, None, o).unwrap().solve_q(&r).expect("converges");
}

#[test]
fn q_is_stable_for_rewards_in_the_thousands() {
    let mdp = random_mdp(3, 10, 1);
    let f = random_features(3, &mdp, 2);
    let r = f.reward(&[2000.0, -1500.0]);
    let mut ev = Evaluator::new(&mdp, 0.9, None, EvalOptions::default()).unwrap();
    let sol = ev.solve_q(&r).unwrap();
    assert!(sol.pi.iter().all(|p| p.is_finite() && *p >= 0.0));
    let scale = sol.q.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    assert!(PolicyModel::Boltzmann.bellman_residual(&mdp, &r, 0.9, &sol.q) < 1e-9 * scale);
}

/// ȳ against a dense solve of Eq. (5), within what the solve promises: an LU to
/// round-off; an iterative solve to its relative residual ρ = ‖b − Az‖∞ / ‖b‖∞ ≤ `tol`,
/// which bounds the error by ‖A⁻¹‖∞·ρ·‖b‖∞ (A = I − P_π on the transient states, an
/// M-matrix, so ‖A⁻¹‖∞ = max A⁻¹1, the longest expected time to absorption).
#[test]
fn y_bar_matches_a_dense_solve_of_eq_5() {
    // Round-off of both solves on these 14-state systems, relative to ‖A⁻¹‖∞.
    const ROUND_OFF: f64 = 1e-13;
    let tol = SolverOptions::default().tol;
    for seed in 0..40 {
        let n_acc = 2;
        let (mdp, acc, rch) = random_target_task(seed, 14, n_acc);
        let f = random_features(seed, &mdp, 2);
        for method in [LinearMethod::Direct, LinearMethod::Iterative] {
            let mut ev =
                Evaluator::new(&mdp, 0.9, Some(Target::new(&acc, &rch)), opts(method)).unwrap();
            let sol = ev.solve_q(&f.reward(&random_theta(seed, 2, 2.0))).unwrap();
            let y = ev.y_bar(&sol.pi).unwrap();
            assert!(y.residual <= tol, "seed {seed}, {method:?}: residual {}", y.residual);
            // Dense: unknowns are the transient states.
            let (tr, a, b) = dense_y_bar_system(&mdp, &sol.pi, &acc, &rch);
            let idx = |s: usize| tr.iter().position(|&t| t == s);
            let b_norm = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let inv_norm =
                dense_solve(a.clone(), vec![1.0; tr.len()]).into_iter().fold(1.0f64, f64::max);
            let x = dense_solve(a, b);
            let bound = match method {
                LinearMethod::Direct => ROUND_OFF * inv_norm,
                _ => inv_norm * (y.residual * b_norm + ROUND_OFF),
            };
            for s in 0..mdp.n_states() {
                let want = if acc[s] { 1.0 } else { idx(s).map_or(0.0, |i| x[i]) };
                assert!(
                    (y.y[s] - want).abs() <= bound,
                    "seed {seed} state {s}, {method:?}: {} vs {want} (bound {bound:.1e})",
                    y.y[s]
                );
            }
            // The closed class and the terminal non-accepting states are 0.
            assert_eq!(y.y[mdp.n_states() - n_acc - 1], 0.0);
            // ȳ alone, without the Q system, is the same bit for bit.
            let mut alone = YBarSolver::new(&mdp, Target::new(&acc, &rch), &opts(method)).unwrap();
            let y_alone = alone.y_bar(&sol.pi).unwrap();
            assert_eq!(y_alone, y, "seed {seed}, {method:?}");
            assert_eq!(alone.stats().n, ev.stats().1.unwrap().n);
            assert!(alone.y_bar(&sol.pi[1..]).is_err(), "π of the wrong length");
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// Exact dQ/dθ and dȳ/dθ against central differences of the true fixed point.
    #[test]
    fn exact_gradient_matches_central_differences(seed in 0u64..10_000, scale in 0.1f64..1.5) {
        let n_acc = 2;
        let (mdp, acc, rch) = random_target_task(seed, 10, n_acc);
        let k = 3;
        let f = random_features(seed, &mdp, k);
        let theta = random_theta(seed, k, scale);
        let obj = Objective::new(seed, mdp.n_rows(), mdp.n_states());
        // Solve to the floating-point floor so that the differences measure the derivative,
        // not the stopping rule.
        let tight = EvalOptions { q_tol: 1e-15, ..Default::default() };
        let mut ev = Evaluator::new(&mdp, 0.9, Some(Target::new(&acc, &rch)), tight.clone()).unwrap();
        let sol = ev.solve_q(&f.reward(&theta)).unwrap();
        // A nearly deterministic policy on a self-loop makes ȳ a ratio of tiny numbers, and
        // its differences measure rounding, not the derivative: such draws are not a check.
        prop_assume!(sol.pi.iter().all(|&p| p > 1e-4));
        // The same holds where the chain lingers: rounding in ȳ is about ε‖(I − P_π)⁻¹‖∞,
        // and since I − P_π is an M-matrix that norm is the longest expected time to
        // absorption, max (I − P_π)⁻¹ 1. Past 1e5 steps the central differences below
        // carry ε·1e5/h ≈ 2e-7 of noise, too close to the 1e-6 tolerance to check against
        // (seed 1643 lingers 5e6 steps and its differences wander at 1e-5).
        let (_, a, _) = dense_y_bar_system(&mdp, &sol.pi, &acc, &rch);
        let steps = dense_solve(a.clone(), vec![1.0; a.len()]);
        prop_assume!(steps.iter().all(|&t| t <= 1e5));
        let y = ev.y_bar(&sol.pi).unwrap();
        let dq = ev.dq_dtheta(&sol, &f, GradientMode::Exact).unwrap();
        let dy = ev.dy_dtheta(&sol.pi, &y, &dq).unwrap();
        let ns = mdp.n_states();
        let forward: Vec<f64> = (0..k).map(|j| {
            let a: f64 = dq.dq_col(j).iter().zip(&obj.cq).map(|(a, b)| a * b).sum();
            let b: f64 = dy[j * ns..(j + 1) * ns].iter().zip(&obj.cy).map(|(a, b)| a * b).sum();
            a + b
        }).collect();
        let exact = (&sol, &f, GradientMode::Exact);
        let (_, adjoint) = gradient_by(&mut ev, exact, &obj.cq, Some(&obj.cy), Assembly::AdjointSequential).unwrap();
        // Ridders' extrapolated central differences, each from cold Q solves as `sol` was,
        // so that a difference never follows a warm start onto another fixed point. Near a
        // fold of Eq. (3) the fixed point jumps within a step of 1e-3 and its higher
        // derivatives are large (seed 2990: a one-step Richardson pair at h = 1e-4 was off
        // by 1.5e-6); the tableau's own error estimate says when the reference is not good
        // enough to check a tolerance of 1e-6 against, and such draws are not a check.
        let cold = EvalOptions { warm_start: false, ..tight };
        let mut ev_fd = Evaluator::new(&mdp, 0.9, Some(Target::new(&acc, &rch)), cold).unwrap();
        let (fd, fd_err): (Vec<f64>, Vec<f64>) = (0..k)
            .map(|j| {
                ridders(|h| {
                    let mut t = theta.clone();
                    t[j] += h;
                    obj.value(&mut ev_fd, &f, &t)
                }, 1e-3)
            })
            .unzip();
        let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
        prop_assume!(norm(&fd_err) <= 1e-7 * norm(&fd).max(1e-8));
        prop_assert!(rel_err(&forward, &fd) < 1e-6, "forward {forward:?} fd {fd:?}");
        prop_assert!(rel_err(&adjoint, &forward) < 1e-9, "adjoint {adjoint:?} forward {forward:?}");
    }

    /// dπ/dθ of Eq. (8), from the exact dQ/dθ, against Ridders' central differences of a
    /// random functional u·π of the softmax policy at the fixed point (cold Q solves).
    #[test]
    fn dpi_dtheta_matches_differences_of_the_policy(seed in 0u64..10_000) {
        let mdp = random_mdp(seed, 10, 1);
        let k = 3;
        let f = random_features(seed, &mdp, k);
        let theta = random_theta(seed, k, 1.0);
        let tight = EvalOptions { q_tol: 1e-14, warm_start: false, ..EvalOptions::default() };
        let mut ev = Evaluator::new(&mdp, 0.9, None, tight.clone()).unwrap();
        let sol = ev.solve_q(&f.reward(&theta)).unwrap();
        let dq = ev.dq_dtheta(&sol, &f, GradientMode::Exact).unwrap();
        let dpi = ev.dpi_dtheta(&sol, &dq);
        let nr = mdp.n_rows();
        let u = random_theta(seed + 1, nr, 1.0);
        let analytic: Vec<f64> =
            (0..k).map(|j| dpi[j * nr..(j + 1) * nr].iter().zip(&u).map(|(a, b)| a * b).sum()).collect();
        let mut ev_fd = Evaluator::new(&mdp, 0.9, None, tight).unwrap();
        let (fd, fd_err): (Vec<f64>, Vec<f64>) = (0..k)
            .map(|j| {
                ridders(|h| {
                    let mut t = theta.clone();
                    t[j] += h;
                    let pi = ev_fd.solve_q(&f.reward(&t)).unwrap().pi;
                    pi.iter().zip(&u).map(|(a, b)| a * b).sum()
                }, 1e-3)
            })
            .unzip();
        let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
        prop_assume!(norm(&fd_err) <= 1e-7 * norm(&fd).max(1e-8));
        prop_assert!(rel_err(&analytic, &fd) < 1e-6, "dπ/dθ·u {analytic:?} fd {fd:?}");
    }

    /// The paper's Eq. (7) is the exact derivative of the fixed-π linear system.
    #[test]
    fn paper_gradient_matches_differences_of_the_fixed_pi_system(seed in 0u64..10_000) {
        let mdp = random_mdp(seed, 10, 1);
        let k = 3;
        let f = random_features(seed, &mdp, k);
        let theta = random_theta(seed, k, 1.5);
        let mut ev = Evaluator::new(&mdp, 0.9, None, EvalOptions::default()).unwrap();
        let sol = ev.solve_q(&f.reward(&theta)).unwrap();
        let dq = ev.dq_dtheta(&sol, &f, GradientMode::Paper).unwrap();
        // Q with π frozen at sol.pi: (I − γP_π) V = r_π, solved densely.
        let q_fixed = |th: &[f64]| -> Vec<f64> {
            let r = f.reward(th);
            let n = mdp.n_states();
            let mut a = vec![vec![0.0; n]; n];
            let mut b = vec![0.0; n];
            for s in 0..n {
                a[s][s] = 1.0;
                for row in mdp.rows(s) {
                    b[s] += sol.pi[row] * r[row];
                    let (t, p) = mdp.transitions(row);
                    for (&s2, &pr) in t.iter().zip(p) {
                        a[s][s2 as usize] -= 0.9 * sol.pi[row] * pr;
                    }
                }
            }
            let v = dense_solve(a, b);
            (0..mdp.n_rows()).map(|row| {
                let (t, p) = mdp.transitions(row);
                r[row] + 0.9 * t.iter().zip(p).map(|(&s2, &pr)| pr * v[s2 as usize]).sum::<f64>()
            }).collect()
        };
        let h = 1e-5;
        for j in 0..k {
            let mut tp = theta.clone();
            tp[j] += h;
            let mut tm = theta.clone();
            tm[j] -= h;
            let (qp, qm) = (q_fixed(&tp), q_fixed(&tm));
            let fd: Vec<f64> = qp.iter().zip(&qm).map(|(a, b)| (a - b) / (2.0 * h)).collect();
            prop_assert!(rel_err(dq.dq_col(j), &fd) < 1e-7);
        }
    }
}

#[test]
fn forward_and_adjoint_agree_in_paper_mode_too() {
    for seed in 0..20 {
        let (mdp, acc, rch) = random_target_task(seed, 12, 2);
        let f = random_features(seed, &mdp, 4);
        let obj = Objective::new(seed, mdp.n_rows(), mdp.n_states());
        let mut ev =
            Evaluator::new(&mdp, 0.9, Some(Target::new(&acc, &rch)), EvalOptions::default())
                .unwrap();
        let sol = ev.solve_q(&f.reward(&random_theta(seed, 4, 1.0))).unwrap();
        let y = ev.y_bar(&sol.pi).unwrap();
        let dq = ev.dq_dtheta(&sol, &f, GradientMode::Paper).unwrap();
        let dy = ev.dy_dtheta(&sol.pi, &y, &dq).unwrap();
        let ns = mdp.n_states();
        let forward: Vec<f64> = (0..4)
            .map(|j| {
                dq.dq_col(j).iter().zip(&obj.cq).map(|(a, b)| a * b).sum::<f64>()
                    + dy[j * ns..(j + 1) * ns].iter().zip(&obj.cy).map(|(a, b)| a * b).sum::<f64>()
            })
            .collect();
        let paper = (&sol, &f, GradientMode::Paper);
        let (_, adjoint) =
            gradient_by(&mut ev, paper, &obj.cq, Some(&obj.cy), Assembly::AdjointSequential)
                .unwrap();
        assert!(rel_err(&adjoint, &forward) < 1e-9, "seed {seed}");
    }
}

/// A three-state MDP (found by a random search) on which plain Boltzmann fixed-point
/// iteration settles into a period-2 orbit (Asadi & Littman, ICML 2017, show such
/// oscillations exist): the solver must say so, not return the last iterate. Newton's
/// method on the V-form finds a true fixed point of the same equations.
#[test]
fn oscillating_boltzmann_iteration_reports_non_convergence() {
    let mut b = MdpBuilder::new(vec!["a0".into(), "a1".into(), "a2".into()]);
    let s: Vec<StateId> = (0..4).map(|i| b.add_state(&format!("s{i}"), &[])).collect();
    let rows: [[&[(usize, f64)]; 3]; 3] = [
        [&[(1, 1.0)], &[(1, 0.587), (2, 0.413)], &[(2, 1.0)]],
        [&[(0, 1.0)], &[(2, 0.51), (1, 0.49)], &[(1, 1.0)]],
        [&[(2, 1.0)], &[(3, 0.777), (0, 0.223)], &[(2, 0.467), (0, 0.533)]],
    ];
    for (i, acts) in rows.iter().enumerate() {
        for (a, t) in acts.iter().enumerate() {
            let t: Vec<(StateId, f64)> = t.iter().map(|&(j, p)| (s[j], p)).collect();
            b.add_row(s[i], ActionId(a as u32), &t);
        }
    }
    b.set_terminal(s[3]);
    b.set_initial(s[0]);
    let mdp = b.build().unwrap();
    let r = vec![6.37, 0.29, -1.14, 0.96, 0.29, -3.46, -2.06, -8.85, -1.21];
    let fixed_point =
        EvalOptions { q_method: QMethod::FixedPoint, max_iters: 50, ..Default::default() };
    let mut ev = Evaluator::new(&mdp, 0.98, None, fixed_point).unwrap();
    match ev.solve_q(&r) {
        Err(e @ SolverError::NotConverged { iterations, residual, .. }) => {
            assert_eq!(iterations, 5000);
            assert!(residual > 1.0, "the orbit keeps a residual of about 7, got {residual}");
            // The message names the flag that raises the limit.
            assert!(e.to_string().contains("raise the limit with `--newton-max-iters N`"), "{e}");
        }
        other => panic!("expected non-convergence, got {other:?}"),
    }
    let mut newton = Evaluator::new(&mdp, 0.98, None, EvalOptions::default()).unwrap();
    let sol = newton.solve_q(&r).expect("Newton converges");
    assert!(PolicyModel::Boltzmann.bellman_residual(&mdp, &r, 0.98, &sol.q) < 1e-9);
}

/// ȳ and its adjoint solved side by side (`Assembly::AdjointSideBySide`) give the ȳ and
/// the gradient of the solves one after the other (`Assembly::AdjointSequential`), bit
/// for bit, in both modes and whatever the linear method; with φ trailing ψ
/// (`Assembly::Adjoint`) ȳ bit for bit and the gradient to rounding.
#[test]
fn y_bar_with_its_adjoint_equals_the_separate_solves() {
    for seed in 0..12 {
        let (mdp, acc, rch) = random_target_task(seed, 16, 2);
        let f = random_features(seed, &mdp, 3);
        let r = f.reward(&random_theta(seed, 3, 2.0));
        let obj = Objective::new(seed, mdp.n_rows(), mdp.n_states());
        let method =
            [LinearMethod::Auto, LinearMethod::Direct, LinearMethod::Iterative][seed as usize % 3];
        let mode = if seed % 2 == 0 { GradientMode::Exact } else { GradientMode::Paper };
        let new =
            || Evaluator::new(&mdp, 0.9, Some(Target::new(&acc, &rch)), opts(method)).unwrap();
        let run = |assembly: Assembly| {
            let mut ev = new();
            let sol = ev.solve_q(&r).unwrap();
            let (y, g) =
                gradient_by(&mut ev, (&sol, &f, mode), &obj.cq, Some(&obj.cy), assembly).unwrap();
            (y.unwrap(), g, ev.stats())
        };
        let (y, g, apart) = run(Assembly::AdjointSequential);
        let (y2, g2, together) = run(Assembly::AdjointSideBySide);
        assert_eq!(y, y2, "seed {seed}");
        assert_eq!(g, g2, "seed {seed}");
        assert_eq!(apart, together, "seed {seed}");
        // φ trailing ψ: ȳ bit for bit, the gradient to rounding (β summed in another
        // order).
        let (y3, g3, trailing) = run(Assembly::Adjoint);
        assert_eq!(y2, y3, "seed {seed}: ȳ");
        assert!(rel_err(&g3, &g2) < 1e-12, "seed {seed}: {g3:?} vs {g2:?}");
        assert_eq!(trailing.1, together.1, "seed {seed}: ȳ statistics");
    }
}

/// Sharing work between two threads changes nothing, bit for bit: on the paper's task
/// (whose DFA branches give levels of independent blocks) with every level split
/// (`parallel_min_states: 1`, a two-thread pool) against one thread, for each linear
/// method, cold and then warm: Q, V, π, ȳ, the gradient and the solvers' statistics.
#[test]
fn two_threads_give_the_results_of_one() {
    let product = paper_product();
    let m = product.mdp();
    let f = random_features(3, m, 5);
    let target = Some(target_of(&product));
    let two = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    let dj_dy = dj_dy_initial(m, -0.5);
    let dj_dq = random_theta(11, m.n_rows(), 1.0);
    for method in [LinearMethod::Auto, LinearMethod::Direct, LinearMethod::Iterative] {
        let run = |parallel_min_states: usize| {
            let linear = SolverOptions { method, parallel_min_states, ..Default::default() };
            let o = EvalOptions { linear, ..Default::default() };
            let mut ev = Evaluator::new(m, 0.9, target, o).unwrap();
            let mut out = Vec::new();
            for seed in 0..3 {
                let theta = random_theta(seed, 5, 2.0);
                let sol = ev.solve_q(&f.reward(&theta)).unwrap();
                let at = (&sol, &f, GradientMode::Exact);
                let side = Assembly::AdjointSideBySide;
                let (y, g) = gradient_by(&mut ev, at, &dj_dq, Some(&dj_dy), side).unwrap();
                // And with φ trailing ψ (on a second thread where two are used).
                let (y_t, g_t) =
                    gradient_by(&mut ev, at, &dj_dq, Some(&dj_dy), Assembly::Adjoint).unwrap();
                out.push((sol, y, g, ev.stats(), (y_t, g_t)));
            }
            out
        };
        let one = run(usize::MAX);
        let both = two.install(|| run(1));
        for (seed, (a, b)) in one.iter().zip(&both).enumerate() {
            assert_eq!(a.0, b.0, "{method:?}, θ {seed}: Q solution");
            assert_eq!(a.1, b.1, "{method:?}, θ {seed}: ȳ");
            assert_eq!(a.2, b.2, "{method:?}, θ {seed}: gradient");
            assert_eq!(a.3, b.3, "{method:?}, θ {seed}: statistics");
            assert_eq!(a.4, b.4, "{method:?}, θ {seed}: ȳ and gradient, φ trailing ψ");
            assert!(rel_err(&a.4.1, &a.2) < 1e-12, "{method:?}, θ {seed}: trailing gradient");
        }
    }
}

/// Where a solve of the trailing adjoint (`Assembly::Adjoint`) fails (Krylov starved: an iteration
/// limit of 1, no LU fallback), the error is the solve's non-convergence, on one thread
/// and on two (where φ waits on ψ: it must not be left waiting), never a hang or an
/// internal error.
#[test]
fn phi_trailing_psi_reports_a_failed_solve() {
    let product = paper_product();
    let m = product.mdp();
    let f = random_features(5, m, 5);
    let target = Some(target_of(&product));
    let sol = Evaluator::new(m, 0.9, target, EvalOptions::default())
        .unwrap()
        .solve_q(&f.reward(&random_theta(2, 5, 2.0)))
        .unwrap();
    let dj_dy = dj_dy_initial(m, -0.5);
    let dj_dq = random_theta(7, m.n_rows(), 1.0);
    let two = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    for parallel_min_states in [usize::MAX, 1] {
        let starved = SolverOptions {
            method: LinearMethod::Iterative,
            max_iters: 1,
            lu_fallback_max: 0,
            parallel_min_states,
            ..Default::default()
        };
        let o = EvalOptions { linear: starved, ..Default::default() };
        let mut ev = Evaluator::new(m, 0.9, target, o).unwrap();
        let at = (&sol, &f, GradientMode::Exact);
        let out = two.install(|| gradient_by(&mut ev, at, &dj_dq, Some(&dj_dy), Assembly::Adjoint));
        assert!(
            matches!(out, Err(SolverError::NotConverged { .. })),
            "parallel_min_states {parallel_min_states}: {:?}",
            out.map(|_| ())
        );
        let message = out.err().map(|e| e.to_string()).unwrap_or_default();
        assert!(message.contains("raise the limit with `--linear-max-iters N`"), "{message}");
    }
}

/// A NaN or infinite input is an error naming the entry, before any solve.
#[test]
fn non_finite_inputs_are_errors_naming_the_entry() {
    const DJ: &str = "give a finite derivative of J (from an objective of θ: lower |θ|, μ or λ)";
    let (mdp, acc, rch) = random_target_task(4, 12, 2);
    let f = random_features(4, &mdp, 2);
    let mut ev =
        Evaluator::new(&mdp, 0.9, Some(Target::new(&acc, &rch)), EvalOptions::default()).unwrap();
    let mut r = f.reward(&[0.5, -0.3]);
    let sol = ev.solve_q(&r).unwrap();
    let message = |e: SolverError| e.to_string();
    r[3] = f64::NAN;
    assert_eq!(
        ev.solve_q(&r).map(|_| ()).map_err(message),
        Err("not a finite number: the reward r = Fθ is NaN at row 3: θ or the features are not \
             finite, or too large for double precision; lower |θ| or rescale the features"
            .into())
    );
    let (mut dj_dq, mut dj_dy) = (vec![0.0; mdp.n_rows()], vec![0.0; mdp.n_states()]);
    dj_dy[5] = f64::INFINITY;
    let at = (&sol, &f, GradientMode::Exact);
    for assembly in [Assembly::Adjoint, Assembly::AdjointSequential, Assembly::Forward] {
        assert_eq!(
            gradient_by(&mut ev, at, &dj_dq, Some(&dj_dy), assembly).map(|_| ()).map_err(message),
            Err(format!("not a finite number: ∂J/∂ȳ is inf at state 5: {DJ}")),
            "{assembly:?}"
        );
    }
    dj_dy[5] = 0.0;
    dj_dq[1] = f64::NAN;
    for dj_dy in [Some(dj_dy.as_slice()), None] {
        for assembly in [Assembly::Adjoint, Assembly::AdjointSequential, Assembly::Forward] {
            assert_eq!(
                gradient_by(&mut ev, at, &dj_dq, dj_dy, assembly).map(|_| ()).map_err(message),
                Err(format!("not a finite number: ∂J/∂Q is NaN at row 1: {DJ}")),
                "{assembly:?}, ∂J/∂ȳ given: {}",
                dj_dy.is_some()
            );
        }
    }
}

/// A finite reward whose values overflow (max |r| / (1 − γ) beyond double precision, or a
/// softmax of infinities) is an error naming the first entry that is not finite and
/// `lower |θ|`, by every linear method, by Newton's method and by the plain fixed-point
/// iteration, cold or warm (after a solve within range), never a solution of NaNs (the
/// residual's maximum had dropped the NaN and read 0). Rewards just within range solve
/// to finite values.
#[test]
fn values_that_overflow_are_an_error_not_a_solution_of_nans() {
    let product = paper_product();
    let m = product.mdp();
    let methods = [
        (LinearMethod::Auto, QMethod::Newton),
        (LinearMethod::Direct, QMethod::Newton),
        (LinearMethod::Iterative, QMethod::Newton),
        (LinearMethod::Auto, QMethod::FixedPoint),
    ];
    for (method, q_method) in methods {
        for warm_start in [false, true] {
            let o = EvalOptions { warm_start, q_method, ..opts(method) };
            let mut ev = Evaluator::new(m, 0.9, Some(target_of(&product)), o).unwrap();
            for (big, rows) in [(1e300, m.n_rows()), (1e307, 1), (5e307, 1), (1e308, m.n_rows())] {
                let mut r = vec![0.0; m.n_rows()];
                r[..rows].fill(big);
                let at =
                    format!("{method:?}, {q_method:?}, warm {warm_start}, {big:e} on {rows} rows");
                match ev.solve_q(&r) {
                    Ok(sol) => {
                        assert!(big <= 1e307, "{at}: solved");
                        let finite = |x: &[f64]| x.iter().all(|v| v.is_finite());
                        assert!(finite(&sol.q) && finite(&sol.v) && finite(&sol.pi), "{at}");
                    }
                    Err(e) => {
                        assert!(big > 1e307, "{at}: {e}");
                        assert!(matches!(e, SolverError::NonFinite(_)), "{at}: {e:?}");
                        assert!(e.to_string().contains("lower |θ|"), "{at}: {e}");
                    }
                }
            }
        }
    }
}

/// Where the Krylov methods fail (here: an iteration limit of 1), an iterative block is
/// solved by a sparse LU instead, forward and transposed, and ȳ is still the dense
/// solution; with the LU fallback off the same solve is a non-convergence error.
#[test]
fn iterative_blocks_fall_back_to_an_lu_where_krylov_fails() {
    let mut fell_back = 0;
    for seed in 0..20 {
        let n_acc = 2;
        let (mdp, acc, rch) = random_target_task(seed, 14, n_acc);
        let f = random_features(seed, &mdp, 2);
        let r = f.reward(&random_theta(seed, 2, 2.0));
        let starved =
            SolverOptions { method: LinearMethod::Iterative, max_iters: 1, ..Default::default() };
        let o = EvalOptions { linear: starved.clone(), ..Default::default() };
        let mut ev = Evaluator::new(&mdp, 0.9, Some(Target::new(&acc, &rch)), o).unwrap();
        let sol = ev.solve_q(&r).unwrap();
        let y = ev.y_bar(&sol.pi).unwrap();
        let (tr, a, b) = dense_y_bar_system(&mdp, &sol.pi, &acc, &rch);
        let x = dense_solve(a.clone(), b);
        for (i, &s) in tr.iter().enumerate() {
            assert!((y.y[s] - x[i]).abs() < 1e-10, "seed {seed} state {s}: {} vs {}", y.y[s], x[i]);
        }
        // Transposed: the adjoint gradient of Σ ȳ against the forward one.
        let ones = vec![1.0; mdp.n_states()];
        let zero = vec![0.0; mdp.n_rows()];
        let seq = Assembly::AdjointSequential;
        let (_, adj) =
            gradient_by(&mut ev, (&sol, &f, GradientMode::Paper), &zero, Some(&ones), seq).unwrap();
        let mut reference =
            Evaluator::new(&mdp, 0.9, Some(Target::new(&acc, &rch)), EvalOptions::default())
                .unwrap();
        let sol_r = reference.solve_q(&r).unwrap();
        let paper = (&sol_r, &f, GradientMode::Paper);
        let (_, want) = gradient_by(&mut reference, paper, &zero, Some(&ones), seq).unwrap();
        assert!(rel_err(&adj, &want) < 1e-8, "seed {seed}: {adj:?} vs {want:?}");
        let (_, ys) = ev.stats();
        fell_back += ys.map_or(0, |st| st.n_fallbacks);
        // Off: the starved Krylov solve is an error, not a wrong ȳ.
        if tr.len() > 1 {
            let off = SolverOptions { lu_fallback_max: 0, ..starved };
            let o = EvalOptions { linear: off, ..Default::default() };
            let mut ev = Evaluator::new(&mdp, 0.9, Some(Target::new(&acc, &rch)), o).unwrap();
            let sol = ev.solve_q(&r).unwrap();
            match ev.y_bar(&sol.pi) {
                Err(SolverError::NotConverged { .. }) => {}
                Ok(y2) => assert!(
                    tr.iter().enumerate().all(|(i, &s)| (y2.y[s] - x[i]).abs() < 1e-10),
                    "seed {seed}: without the LU a returned ȳ must still be the solution"
                ),
                Err(e) => panic!("seed {seed}: {e}"),
            }
        }
    }
    assert!(fell_back > 0, "no draw needed the LU fallback");
}

/// `SolverOptions::lu_fallback_max` counts a block's states inclusively: with the Krylov
/// methods starved (an iteration limit of 1), ȳ's largest block of n states falls back to
/// the LU at `lu_fallback_max` = n, and ȳ is the dense solution; at n − 1 it does not,
/// and the solve is a non-convergence error (or, where a starved Krylov solve happened
/// to converge, still the solution).
#[test]
fn the_lu_fallback_takes_blocks_up_to_its_size_limit() {
    let mut refused = 0;
    for seed in 0..20 {
        let (mdp, acc, rch) = random_target_task(seed, 14, 2);
        let f = random_features(seed, &mdp, 2);
        let r = f.reward(&random_theta(seed, 2, 2.0));
        let starved =
            SolverOptions { method: LinearMethod::Iterative, max_iters: 1, ..Default::default() };
        let target = Some(Target::new(&acc, &rch));
        let evaluator = |lu_fallback_max: usize| {
            let linear = SolverOptions { lu_fallback_max, ..starved.clone() };
            Evaluator::new(&mdp, 0.9, target, EvalOptions { linear, ..Default::default() }).unwrap()
        };
        let mut ev = evaluator(usize::MAX);
        let sol = ev.solve_q(&r).unwrap();
        ev.y_bar(&sol.pi).unwrap();
        let (_, ys) = ev.stats();
        let ys = ys.expect("ȳ's system was built");
        if ys.n_fallbacks == 0 || ys.largest_block < 2 {
            continue;
        }
        let n = ys.largest_block;
        let (tr, a, b) = dense_y_bar_system(&mdp, &sol.pi, &acc, &rch);
        let x = dense_solve(a, b);
        let is_solution =
            |y: &[f64]| tr.iter().enumerate().all(|(i, &s)| (y[s] - x[i]).abs() < 1e-10);
        let y = evaluator(n).y_bar(&sol.pi).unwrap_or_else(|e| {
            panic!("seed {seed}: lu_fallback_max = {n}, the block's size: {e}")
        });
        assert!(is_solution(&y.y), "seed {seed}: ȳ with lu_fallback_max = {n}");
        match evaluator(n - 1).y_bar(&sol.pi) {
            Err(SolverError::NotConverged { .. }) => refused += 1,
            Ok(y) => assert!(is_solution(&y.y), "seed {seed}: lu_fallback_max = {}", n - 1),
            Err(e) => panic!("seed {seed}: {e}"),
        }
    }
    assert!(refused > 0, "no draw's largest block was refused the LU one state below its size");
}

/// A draw (proptest, seed 1900) on which a three-state block of Eq. (3) has one fixed
/// point and, nearby, a "ghost": a region where Φ(V) − V is small but never 0. From V = 0
/// the plain iteration, the Anderson-accelerated sweeps and Newton's steps all stall
/// there (residuals 1e-3, 1e-4 and 3e-3 after 10⁴ iterations). The block is finished by
/// the homotopy of `continuation.rs`; the fixed point is the one a damped iteration finds
/// from a random start (V = (−2.60477, 0.58871, 0.90976) on states 3, 4, 6, computed
/// independently in Python).
#[test]
fn newton_finishes_a_block_stalled_at_a_ghost_by_homotopy() {
    let mdp = random_mdp(1900, 10, 2);
    let f = random_features(1900, &mdp, 3);
    let r = f.reward(&random_theta(1900, 3, 1.2372423251336104));
    let fixed_point = EvalOptions { q_method: QMethod::FixedPoint, ..Default::default() };
    let stalled = Evaluator::new(&mdp, 0.9, None, fixed_point).unwrap().solve_q(&r);
    assert!(matches!(stalled, Err(SolverError::NotConverged { .. })), "{stalled:?}");
    let o = EvalOptions { q_tol: 1e-15, ..Default::default() };
    let sol = Evaluator::new(&mdp, 0.9, None, o).unwrap().solve_q(&r).expect("converges");
    assert!(PolicyModel::Boltzmann.bellman_residual(&mdp, &r, 0.9, &sol.q) < 1e-13);
    for (s, want) in [(3, -2.60477), (4, 0.58871), (6, 0.90976)] {
        assert!((sol.v[s] - want).abs() < 1e-5, "V({s}) = {} vs {want}", sol.v[s]);
    }
}

/// The paper's product (fixtures/paper): Bellman residual of Q below 1e-9 and the same Q
/// and ȳ from the direct and the iterative paths, at a few random θ.
#[test]
fn paper_task_q_and_y_bar_agree_across_methods_with_small_residuals() {
    let product = paper_product();
    let m = product.mdp();
    let f = random_features(42, m, 5);
    let target = Some(target_of(&product));
    for seed in 0..4 {
        let theta = random_theta(seed, 5, 3.0);
        let r = f.reward(&theta);
        let mut direct = Evaluator::new(m, 0.9, target, opts(LinearMethod::Direct)).unwrap();
        let mut iterative = Evaluator::new(m, 0.9, target, opts(LinearMethod::Iterative)).unwrap();
        let a = direct.solve_q(&r).unwrap();
        let b = iterative.solve_q(&r).unwrap();
        assert!(PolicyModel::Boltzmann.bellman_residual(m, &r, 0.9, &a.q) < 1e-9, "seed {seed}");
        assert!(PolicyModel::Boltzmann.bellman_residual(m, &r, 0.9, &b.q) < 1e-9, "seed {seed}");
        for (x, y) in a.q.iter().zip(&b.q) {
            assert!((x - y).abs() < 1e-8 * (1.0 + x.abs()), "seed {seed}: {x} vs {y}");
        }
        let (ya, yb) = (direct.y_bar(&a.pi).unwrap(), iterative.y_bar(&a.pi).unwrap());
        for (x, y) in ya.y.iter().zip(&yb.y) {
            assert!((x - y).abs() < 1e-8, "seed {seed}: ȳ {x} vs {y}");
        }
    }
}

/// The product of a generated n×n grid task (seed 1, a tenth obstacles) with the paper's
/// formula.
fn grid_product(n: usize) -> mdp::Product {
    let generated = mdp::GridTaskGen { n, seed: 1, obstacle_fraction: 0.1 }.generate().unwrap();
    let grid = generated.grid.to_mdp().unwrap();
    mdp::Product::build(&grid, mdp::generator::PAPER_FORMULA, &ltl::BuildOptions::default())
        .unwrap()
}

/// Cold Q solves with nonlinear elimination (the default) and without.
fn elimination_on_and_off() -> (EvalOptions, EvalOptions) {
    let on = EvalOptions { warm_start: false, ..Default::default() };
    let off = EvalOptions { eliminate: false, ..on.clone() };
    (on, off)
}

/// Nonlinear elimination on a generated 15×15 grid task (the paper's formula, random
/// features): on these draws a full Newton step on a block is rejected now and then, and
/// the states it moves most are solved for alone before the solve goes on. With and
/// without it the solve reaches the same fixed point; with it, no draw takes more steps,
/// and some take fewer (on these 48 draws, 2983 steps against 3018). Forty-eight: since
/// the quasi-Newton steps of band blocks are Gauss–Seidel sweeps, eliminations are rarer
/// (16 of these 48 draws; 3 of the first 12, where the LU steps had made 6).
#[test]
fn nonlinear_elimination_reaches_the_same_fixed_point_in_no_more_steps() {
    let product = grid_product(15);
    let m = product.mdp();
    let (on, off) = elimination_on_and_off();
    let (mut draws_with, mut fewer) = (0, 0);
    for seed in 0..48u64 {
        let f = random_features(seed, m, 5);
        let r = f.reward(&random_theta(seed, 5, 2.0));
        let a = Evaluator::new(m, 0.9, None, on.clone()).unwrap().solve_q(&r).unwrap();
        let b = Evaluator::new(m, 0.9, None, off.clone()).unwrap().solve_q(&r).unwrap();
        assert_eq!(b.eliminations, 0, "seed {seed}: eliminations while switched off");
        assert!(PolicyModel::Boltzmann.bellman_residual(m, &r, 0.9, &a.q) < 1e-9, "seed {seed}");
        let scale = a.v.iter().fold(1.0f64, |s, x| s.max(x.abs()));
        for (x, y) in a.v.iter().zip(&b.v) {
            assert!((x - y).abs() < 1e-9 * scale, "seed {seed}: V {x} vs {y}");
        }
        if a.eliminations > 0 {
            draws_with += 1;
            assert!(
                a.iterations <= b.iterations,
                "seed {seed}: {} steps against {}",
                a.iterations,
                b.iterations
            );
            fewer += usize::from(a.iterations < b.iterations);
        } else {
            assert_eq!(
                a.iterations, b.iterations,
                "seed {seed}: the same steps without eliminations"
            );
        }
    }
    assert!(draws_with >= 12, "only {draws_with} of 48 draws made an elimination");
    assert!(fewer >= 10, "only {fewer} draws took fewer steps");
}

/// A time limit that has passed stops the Q solve, the ȳ solve and a Krylov solve of
/// dQ/dθ with `OverTime`, whose message names the option that raises it; the same
/// solves converge without a limit.
#[test]
fn a_passed_time_limit_stops_each_solve_with_an_error_naming_the_option() {
    let product = paper_product();
    let m = product.mdp();
    let f = random_features(5, m, 5);
    let target = Some(target_of(&product));
    let r = f.reward(&random_theta(2, 5, 2.0));
    let opts = |time_limit| EvalOptions {
        linear: SolverOptions { method: LinearMethod::Iterative, time_limit, ..Default::default() },
        warm_start: false,
        ..Default::default()
    };
    let over = |e: SolverError| {
        assert!(matches!(e, SolverError::OverTime { .. }), "{e:?}");
        assert!(e.to_string().contains("--solve-time-limit"), "{e}");
    };
    let mut free = Evaluator::new(m, 0.9, target, opts(f64::INFINITY)).unwrap();
    let sol = free.solve_q(&r).unwrap();
    free.y_bar(&sol.pi).unwrap();
    free.dq_dtheta(&sol, &f, GradientMode::Exact).unwrap();
    let mut ev = Evaluator::new(m, 0.9, target, opts(1e-9)).unwrap();
    over(ev.solve_q(&r).unwrap_err());
    over(ev.y_bar(&sol.pi).unwrap_err());
    over(ev.dq_dtheta(&sol, &f, GradientMode::Exact).unwrap_err());
}

/// Nonlinear elimination whose local Newton steps stall (a ghost of a fixed point of the
/// eliminated states' equations, the rest held: a positive local minimum of their
/// residual where the local Jacobian is singular) solves the set by the probability-one
/// homotopy instead, from the set's current V. On 20×20 generated grids (the paper's
/// formula, random features) that happens on 18 of these 24 draws: 17 of them converge
/// in fewer steps than without elimination (908 against 1270 in all) and to the same
/// fixed point, and the 18th ends at another fixed point (below). (On 576 draws over 20×20 to 60×60 grids, 40,991 steps against
/// 67,766, none more, and on 2 draws another fixed point: Eq. 3 may have several.)
#[test]
fn stalled_eliminations_are_finished_by_the_homotopy_in_fewer_steps() {
    let product = grid_product(20);
    let m = product.mdp();
    let (on, off) = elimination_on_and_off();
    let (mut draws, mut steps_on, mut steps_off) = (0, 0, 0);
    for seed in 0..12u64 {
        let f = random_features(seed, m, 5);
        for scale in [2.0, 3.0] {
            let r = f.reward(&random_theta(seed, 5, scale));
            let a = Evaluator::new(m, 0.9, None, on.clone()).unwrap().solve_q(&r).unwrap();
            let b = Evaluator::new(m, 0.9, None, off.clone()).unwrap().solve_q(&r).unwrap();
            let what = format!("seed {seed}, scale {scale}");
            assert!(a.homotopy_eliminations <= a.eliminations, "{what}");
            assert!(PolicyModel::Boltzmann.bellman_residual(m, &r, 0.9, &a.q) < 1e-9, "{what}");
            // On one draw, seed 1 at scale 2, the solve with elimination ends at another
            // fixed point than the one without (up to 1.03 apart, on 237 states; both
            // with residual 10⁻¹²: Eq. 3 has several there), with or without the homotopy
            // for its crawling elimination (the same V to 10⁻¹³ both ways).
            if a.homotopy_eliminations > 0 && (seed, scale) != (1, 2.0) {
                // The fixed point the solve without elimination finds.
                let v_scale = a.v.iter().fold(1.0f64, |s, x| s.max(x.abs()));
                for (x, y) in a.v.iter().zip(&b.v) {
                    assert!((x - y).abs() < 1e-9 * v_scale, "{what}: V {x} vs {y}");
                }
                draws += 1;
                assert!(
                    a.iterations < b.iterations,
                    "{what}: {} against {}",
                    a.iterations,
                    b.iterations
                );
                (steps_on, steps_off) = (steps_on + a.iterations, steps_off + b.iterations);
            }
        }
    }
    assert!(draws >= 12, "only {draws} of 24 draws solved an elimination by the homotopy");
    assert!(10 * steps_on <= 8 * steps_off, "{steps_on} steps against {steps_off}");
}

/// Local Newton steps of an elimination can also crawl into a ghost instead of stopping
/// at it: every step accepted at a tiny length, max_B |G| all but unchanged after the
/// last of them. The homotopy takes those sets too. On these draws (generated grids, the
/// paper's formula, random features) such a set was given up before, and the solves took
/// 59, 54, 143 and 80 steps (three of them with no homotopy at all, the third with one,
/// elsewhere); now each solves at least one set by the homotopy, in fewer steps than
/// without elimination, to the same fixed point. (Over 192 draws on 20×20 to
/// 60×60 grids: 13 911 steps → 13 692, 24 draws faster, one slower by a step, the same
/// fixed point on all.)
#[test]
fn crawling_eliminations_are_finished_by_the_homotopy_too() {
    let (on, off) = elimination_on_and_off();
    for (n, draws) in [(20, &[(1u64, 3.0), (13, 3.0)][..]), (30, &[(5, 2.0), (18, 3.0)][..])] {
        let product = grid_product(n);
        let m = product.mdp();
        for &(seed, scale) in draws {
            let f = random_features(seed, m, 5);
            let r = f.reward(&random_theta(seed, 5, scale));
            let a = Evaluator::new(m, 0.9, None, on.clone()).unwrap().solve_q(&r).unwrap();
            let b = Evaluator::new(m, 0.9, None, off.clone()).unwrap().solve_q(&r).unwrap();
            let what = format!("{n}×{n}, seed {seed}, scale {scale}");
            assert!(a.homotopy_eliminations >= 1, "{what}: no set solved by the homotopy");
            assert!(
                a.iterations < b.iterations,
                "{what}: {} against {}",
                a.iterations,
                b.iterations
            );
            let v_scale = a.v.iter().fold(1.0f64, |s, x| s.max(x.abs()));
            for (x, y) in a.v.iter().zip(&b.v) {
                assert!((x - y).abs() < 1e-9 * v_scale, "{what}: V {x} vs {y}");
            }
        }
    }
}

/// A block's Newton step with a loose forcing term (η ≥ 10⁻²) whose Krylov solve does not
/// reach it in one GMRES(30) cycle takes that cycle's iterate as the step
/// (`EvalOptions::newton_one_cycle`): there the Jacobian is near-singular, and more cycles
/// bought a step that the line search then rejected. On these two draws (a generated
/// 100×100 grid, iterative blocks) the rule cuts a step, and the solve reaches the same
/// fixed point in fewer Krylov iterations (502 against 681, 427 against 463) than with
/// every step's solve taken to its forcing term. (Over 96 cold solves on 60×60, 100×100
/// and 150×150 grids, θ scales 2 and 3, 16 draws each, a temporary test: it cut steps on
/// 25 draws, none of them with more Krylov iterations; 43 960 iterations against 45 599
/// in all, 9 615 steps against 9 624, and the same fixed points to 2.3·10⁻¹¹ of max |V|.)
#[test]
fn newton_steps_cut_at_one_gmres_cycle_reach_the_same_fixed_point_in_fewer_iterations() {
    let product = grid_product(100);
    let m = product.mdp();
    let linear = SolverOptions { method: LinearMethod::Iterative, ..Default::default() };
    let on = EvalOptions { warm_start: false, linear, ..Default::default() };
    let off = EvalOptions { newton_one_cycle: false, ..on.clone() };
    for seed in [9u64, 11] {
        let f = random_features(seed, m, 5);
        let r = f.reward(&random_theta(seed, 5, 2.0));
        let (mut ev_on, mut ev_off) = (
            Evaluator::new(m, 0.9, None, on.clone()).unwrap(),
            Evaluator::new(m, 0.9, None, off.clone()).unwrap(),
        );
        let a = ev_on.solve_q(&r).unwrap();
        let b = ev_off.solve_q(&r).unwrap();
        assert!(a.one_cycle_steps >= 1, "seed {seed}: no Newton step was cut at one cycle");
        assert_eq!(b.one_cycle_steps, 0, "seed {seed}: a step cut while switched off");
        for sol in [&a, &b] {
            assert!(
                PolicyModel::Boltzmann.bellman_residual(m, &r, 0.9, &sol.q) < 1e-9,
                "seed {seed}"
            );
        }
        let scale = a.v.iter().fold(1.0f64, |s, x| s.max(x.abs()));
        for (x, y) in a.v.iter().zip(&b.v) {
            assert!((x - y).abs() < 1e-9 * scale, "seed {seed}: V {x} vs {y}");
        }
        let (krylov_on, krylov_off) = (ev_on.stats().0.iterations, ev_off.stats().0.iterations);
        assert!(
            krylov_on < krylov_off,
            "seed {seed}: {krylov_on} Krylov iterations against {krylov_off}"
        );
    }
}

/// With `warm_start`, φ (the Q system's adjoint) starts from the last gradient's φ:
/// on the paper's task with iterative blocks, two evaluators solve Q at θ₁ and then at
/// θ₂ = θ₁ + 0.005; the one that also took the gradient at θ₁ needs fewer Krylov
/// iterations for φ at θ₂ (the Q system's only solve in the gradient) than the one that
/// did not, and both gradients agree with a cold evaluator's, in both adjoint assemblies.
#[test]
fn phi_starts_from_the_last_gradients_phi() {
    let product = paper_product();
    let m = product.mdp();
    let f = random_features(4, m, 5);
    let target = Some(target_of(&product));
    let dj_dy = dj_dy_initial(m, -0.5);
    let dj_dq = random_theta(9, m.n_rows(), 1.0);
    let linear = SolverOptions { method: LinearMethod::Iterative, ..Default::default() };
    let warm = EvalOptions { linear: linear.clone(), ..Default::default() };
    let cold = EvalOptions { linear, warm_start: false, ..Default::default() };
    let theta_1 = random_theta(3, 5, 2.0);
    let theta_2: Vec<f64> = theta_1.iter().map(|t| t + 0.005).collect();
    for assembly in [Assembly::Adjoint, Assembly::AdjointSideBySide] {
        // The iterations of φ at θ₂, and the gradient, after the gradient at θ₁ or not.
        let at_theta_2 = |o: &EvalOptions, gradient_first: bool| {
            let mut ev = Evaluator::new(m, 0.9, target, o.clone()).unwrap();
            let sol_1 = ev.solve_q(&f.reward(&theta_1)).unwrap();
            if gradient_first {
                let at = (&sol_1, &f, GradientMode::Exact);
                gradient_by(&mut ev, at, &dj_dq, Some(&dj_dy), assembly).unwrap();
            }
            let sol_2 = ev.solve_q(&f.reward(&theta_2)).unwrap();
            let before = ev.stats().0.iterations;
            let at = (&sol_2, &f, GradientMode::Exact);
            let (_, g) = gradient_by(&mut ev, at, &dj_dq, Some(&dj_dy), assembly).unwrap();
            (ev.stats().0.iterations - before, g)
        };
        let (its_started, g_started) = at_theta_2(&warm, true);
        let (its_fresh, g_fresh) = at_theta_2(&warm, false);
        let (_, g_cold) = at_theta_2(&cold, true);
        assert!(
            its_started < its_fresh,
            "{assembly:?}: φ took {its_started} iterations from the last φ, {its_fresh} without"
        );
        for (g, name) in [(&g_started, "from the last φ"), (&g_fresh, "without")] {
            assert!(rel_err(g, &g_cold) < 1e-8, "{assembly:?}, {name}: {}", rel_err(g, &g_cold));
        }
    }
}

/// A Q solve's passes, split by the kind of step, are all of the Krylov passes its
/// solve made on the Q system: none escapes the tally, and none is counted twice.
#[test]
fn the_q_solves_passes_are_those_of_its_quasi_newton_and_newton_steps() {
    let product = paper_product();
    let m = product.mdp();
    let f = random_features(4, m, 5);
    let theta = random_theta(3, 5, 2.0);
    for method in [LinearMethod::Iterative, LinearMethod::Direct] {
        let linear = SolverOptions { method, ..Default::default() };
        let mut ev =
            Evaluator::new(m, 0.9, None, EvalOptions { linear, ..Default::default() }).unwrap();
        // A cold solve, then a warm one at a nearby θ: each tallies its own steps.
        for d in [0.0, 0.01] {
            let th: Vec<f64> = theta.iter().map(|t| t + d).collect();
            let before = Passes::of(&ev.stats().0);
            let sol = ev.solve_q(&f.reward(&th)).unwrap();
            let made = Passes::of(&ev.stats().0) - before;
            let mut tallied = sol.quasi_newton_passes;
            tallied += sol.newton_passes;
            assert_eq!(tallied, made, "{method:?}, θ + {d}");
            if method == LinearMethod::Direct {
                assert_eq!(made, Passes::default(), "direct blocks make no Krylov passes");
                continue;
            }
            for (kind, p) in
                [("quasi-Newton", sol.quasi_newton_passes), ("Newton", sol.newton_passes)]
            {
                // Each solve's products are its applications and more (the residuals).
                assert!(p.product_rows > p.precondition_rows, "{method:?}, θ + {d}, {kind}: {p:?}");
                assert!(p.precondition_rows > 0, "{method:?}, θ + {d}, {kind}: {p:?}");
            }
        }
    }
}
