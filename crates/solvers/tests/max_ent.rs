//! The maximum causal entropy model (`PolicyModel::MaxEnt`) against independent
//! computations: a dense soft value iteration written here, the uniqueness of its fixed
//! point from different starts and methods, and its gradients against central
//! differences; on random small MDPs and on the paper's product.

mod common;

use common::*;
use proptest::prelude::*;
use solvers::{
    Assembly, DjDy, EvalOptions, Evaluator, Features, GradientMode, GradientRequest, PolicyModel,
    QMethod, Target,
};

const MAXENT: PolicyModel = PolicyModel::MaxEnt;

/// Soft value iteration, dense and plain, iterated until V stops moving:
/// V(s) = log Σ_a exp(r(s,a) + γ Σ_s' T(s,a,s') V(s')), V = 0 at terminal states.
fn soft_value_iteration(mdp: &mdp::Mdp, r: &[f64], gamma: f64) -> Vec<f64> {
    let q_of = |v: &[f64]| -> Vec<f64> {
        (0..mdp.n_rows())
            .map(|row| {
                let (t, p) = mdp.transitions(row);
                r[row] + gamma * t.iter().zip(p).map(|(&s, &pr)| pr * v[s as usize]).sum::<f64>()
            })
            .collect()
    };
    let mut v = vec![0.0; mdp.n_states()];
    for _ in 0..100_000 {
        let q = q_of(&v);
        let next: Vec<f64> = (0..mdp.n_states())
            .map(|s| {
                let rows = mdp.rows(s);
                if rows.is_empty() {
                    return 0.0;
                }
                let m = q[rows.clone()].iter().cloned().fold(f64::NEG_INFINITY, f64::max);
                m + q[rows].iter().map(|x| (x - m).exp()).sum::<f64>().ln()
            })
            .collect();
        let delta = next.iter().zip(&v).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        v = next;
        if delta < 1e-15 * v.iter().fold(1.0f64, |a, x| a.max(x.abs())) {
            break;
        }
    }
    q_of(&v)
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

fn scale(a: &[f64]) -> f64 {
    a.iter().fold(1.0f64, |m, x| m.max(x.abs()))
}

fn evaluator<'a>(mdp: &'a mdp::Mdp, target: Option<Target<'a>>, o: EvalOptions) -> Evaluator<'a> {
    Evaluator::new(mdp, 0.9, target, o).unwrap().with_policy_model(MAXENT)
}

/// J = ⟨cq, Q⟩ + ⟨cy, ȳ⟩ at θ.
fn objective(ev: &mut Evaluator<'_>, f: &Features, theta: &[f64], cq: &[f64], cy: &[f64]) -> f64 {
    let sol = ev.solve_q(&f.reward(theta)).expect("Q converges");
    let y = ev.y_bar(&sol.pi).expect("ȳ solves");
    let jq: f64 = sol.q.iter().zip(cq).map(|(a, b)| a * b).sum();
    jq + y.y.iter().zip(cy).map(|(a, b)| a * b).sum::<f64>()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// The fixed point is unique: Newton from V = 0, Newton warm-started from the fixed
    /// point of another θ, and the plain soft value iteration (`QMethod::FixedPoint`) give
    /// the same Q to 1e-12 (relative to max(1, ‖Q‖∞)), and the dense soft value iteration
    /// written here agrees; its Bellman residual is at the floor.
    #[test]
    fn the_fixed_point_is_unique_and_soft_value_iterations(seed in 0u64..10_000, size in 0.1f64..4.0) {
        let mdp = random_mdp(seed, 12, 2);
        let f = random_features(seed, &mdp, 3);
        let r = f.reward(&random_theta(seed, 3, size));
        let other = f.reward(&random_theta(seed + 1, 3, 3.0 * size));
        let tight = EvalOptions { q_tol: 1e-14, ..Default::default() };
        let cold = evaluator(&mdp, None, EvalOptions { warm_start: false, ..tight.clone() })
            .solve_q(&r).unwrap();
        let mut warm_ev = evaluator(&mdp, None, tight.clone());
        warm_ev.solve_q(&other).unwrap();
        let warm = warm_ev.solve_q(&r).unwrap();
        let fixed = EvalOptions { q_method: QMethod::FixedPoint, ..tight };
        let sweeps = evaluator(&mdp, None, fixed).solve_q(&r).unwrap();
        let dense = soft_value_iteration(&mdp, &r, 0.9);
        let s = scale(&dense);
        prop_assert!(max_diff(&cold.q, &dense) <= 1e-12 * s, "{} vs dense", max_diff(&cold.q, &dense));
        prop_assert!(max_diff(&warm.q, &cold.q) <= 1e-12 * s);
        prop_assert!(max_diff(&sweeps.q, &cold.q) <= 1e-12 * s);
        prop_assert!(MAXENT.bellman_residual(&mdp, &r, 0.9, &cold.q) <= 1e-12 * s);
        // π = exp(Q − V) and V = log Σ exp Q.
        for st in 0..mdp.n_states() {
            let rows = mdp.rows(st);
            if rows.is_empty() {
                continue;
            }
            let lse = cold.q[rows.clone()].iter().map(|q| q.exp()).sum::<f64>().ln();
            prop_assert!((cold.v[st] - lse).abs() <= 1e-12 * s);
            for a in rows {
                prop_assert!((cold.pi[a] - (cold.q[a] - cold.v[st]).exp()).abs() <= 1e-12);
            }
        }
    }

    /// dJ/dθ of J = ⟨cq, Q⟩ + ⟨cy, ȳ⟩ against Ridders' central differences of cold solves,
    /// forward and adjoint; and the two gradient modes are one (the weights are π).
    #[test]
    fn gradients_match_central_differences(seed in 0u64..10_000, size in 0.1f64..1.5) {
        let (mdp, acc, rch) = random_target_task(seed, 10, 2);
        let k = 3;
        let f = random_features(seed, &mdp, k);
        let theta = random_theta(seed, k, size);
        let cq = random_theta(seed, mdp.n_rows(), 1.0);
        let cy = random_theta(seed + 7, mdp.n_states(), 1.0);
        let target = Some(Target::new(&acc, &rch));
        let tight = EvalOptions { q_tol: 1e-15, ..Default::default() };
        let mut ev = evaluator(&mdp, target, tight.clone());
        let sol = ev.solve_q(&f.reward(&theta)).unwrap();
        prop_assume!(sol.pi.iter().all(|&p| p > 1e-4));
        let (_, a, _) = dense_y_bar_system(&mdp, &sol.pi, &acc, &rch);
        let steps = dense_solve(a.clone(), vec![1.0; a.len()]);
        prop_assume!(steps.iter().all(|&t| t <= 1e5));
        let mut grads = Vec::new();
        for (mode, assembly) in [
            (GradientMode::Exact, Assembly::Forward),
            (GradientMode::Exact, Assembly::Adjoint),
            (GradientMode::Paper, Assembly::Adjoint),
            (GradientMode::Paper, Assembly::Forward),
        ] {
            let request = GradientRequest {
                features: &f, mode, dj_dq: &cq, dj_dy: DjDy::Constant(&cy), assembly,
            };
            grads.push(ev.gradient(&sol, &request).unwrap().1);
        }
        prop_assert_eq!(&grads[1], &grads[2], "the modes differ under MaxEnt");
        prop_assert_eq!(&grads[0], &grads[3], "the modes differ under MaxEnt");
        let mut ev_fd = evaluator(&mdp, target, EvalOptions { warm_start: false, ..tight });
        for j in 0..k {
            let (fd, err) = ridders(|h| {
                let mut t = theta.clone();
                t[j] += h;
                objective(&mut ev_fd, &f, &t, &cq, &cy)
            }, 1e-3);
            prop_assume!(err < 1e-8 * fd.abs().max(1.0));
            for g in &grads {
                prop_assert!((g[j] - fd).abs() <= 1e-6 * fd.abs().max(1.0), "θ_{j}: {} vs {fd}", g[j]);
            }
        }
    }
}

/// On the paper's product (fixtures/paper/task.ron, 5 random features, θ of several
/// sizes), the Newton solve agrees with the dense soft value iteration, cold and warm,
/// and the forward and adjoint gradients of J = ⟨cq, Q⟩ − Σ_{S_I} ȳ agree.
#[test]
fn the_paper_product_solves_and_its_gradients_agree() {
    let product = paper_product();
    let m = product.mdp();
    let f = random_features(3, m, 5);
    let target = Some(target_of(&product));
    let mut ev = evaluator(m, target, EvalOptions::default());
    let dj_dy = dj_dy_initial(m, -1.0);
    let dj_dq = random_theta(11, m.n_rows(), 1.0);
    for (seed, size) in [(0, 0.5), (1, 2.0), (2, 8.0)] {
        let r = f.reward(&random_theta(seed, 5, size));
        let sol = ev.solve_q(&r).unwrap();
        let dense = soft_value_iteration(m, &r, 0.9);
        assert!(max_diff(&sol.q, &dense) <= 1e-10 * scale(&dense), "θ {seed}");
        let at = |assembly| GradientRequest {
            features: &f,
            mode: GradientMode::Exact,
            dj_dq: &dj_dq,
            dj_dy: DjDy::Constant(&dj_dy),
            assembly,
        };
        let (_, fwd) = ev.gradient(&sol, &at(Assembly::Forward)).unwrap();
        let (_, adj) = ev.gradient(&sol, &at(Assembly::Adjoint)).unwrap();
        assert!(max_diff(&fwd, &adj) <= 1e-9 * scale(&fwd), "θ {seed}: {fwd:?} vs {adj:?}");
    }
}
