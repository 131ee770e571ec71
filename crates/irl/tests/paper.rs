//! The `irl` crate on the paper's task (fixtures/paper): the automatic features against
//! an independent reading of Table 1 and Table 2, J_side's exact gradient against central
//! differences, stationarity of each case's learned θ, and the errors of bad settings.

use irl::features::{self, FeatureContext};
use irl::{
    Aggregate, Case, FitOptions, GradientAssembly, GradientMode, IrlError, Learner, LoadedTask,
    Task, Wanted,
};
use ltl::{Dfa, DfaState};
use mdp::Product;
use rand::{Rng, SeedableRng};
use std::collections::BTreeSet;

fn fixture(name: &str) -> LoadedTask {
    Task::load(format!("{}/../../fixtures/paper/{name}", env!("CARGO_MANIFEST_DIR")))
        .expect("fixture loads")
}

fn names(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

/// δ*(q_I, word) for a word of label sets.
fn run(dfa: &Dfa, word: &[&[&str]]) -> DfaState {
    let mut q = dfa.initial();
    for letter in word {
        q = dfa.delta(q, dfa.letter_of(letter.iter().copied())).expect("letter in the alphabet");
    }
    q
}

#[test]
fn automatic_features_reproduce_table_1_f2_f3_and_f4_up_to_premature_yellow() {
    let task = fixture("task.ron");
    let product = task.product(&ltl::BuildOptions::default()).unwrap();
    let mdp = product.mdp();
    let dfa = product.dfa();
    // Table 2's states, found by running the DFA on words (not by the feature code).
    let w: &[&str] = &["w"];
    let q0 = run(dfa, &[w]);
    let q1 = run(dfa, &[w, &["g1"]]);
    let q2 = run(dfa, &[w, &["g2"]]);
    let q3 = run(dfa, &[w, &["g1"], &["g2"]]);
    let qf = run(dfa, &[w, &["r"]]);
    assert_eq!(q3, run(dfa, &[w, &["g2"], &["g1"]]));
    assert_eq!(qf, run(dfa, &[w, &["y"]]), "premature yellow is failure (Table 2)");
    assert!(dfa.is_accepting(run(dfa, &[w, &["g1"], &["g2"], &["y"]])));
    let none = BTreeSet::new();
    let ctx = FeatureContext { mdp, product: Some(&product), demonstrated: &none };
    // Built separately: the two sets share columns, which one feature list refuses.
    let table1 = features::build(&names(&["f2_accept", "f3_progress", "f4_red"]), &ctx).unwrap();
    let auto =
        features::build(&names(&["auto_accept", "auto_progress", "auto_trap"]), &ctx).unwrap();
    struct Both<'a>(&'a solvers::Features, &'a solvers::Features);
    impl Both<'_> {
        fn get(&self, r: usize, j: usize) -> f64 {
            if j < 3 { self.0.get(r, j) } else { self.1.get(r, j - 3) }
        }
    }
    let f = Both(&table1, &auto);
    let mut exceptions = 0;
    for r in 0..mdp.n_rows() {
        let q = product.origin(mdp.row_state(r)).1;
        let (t, p) = mdp.transitions(r);
        let mut f2 = 0.0;
        let mut f3 = 0.0;
        let mut red = 0.0;
        let mut trap = 0.0;
        for (&s2, &pr) in t.iter().zip(p) {
            let has = |ap: &str| mdp.has_label(s2 as usize, ap);
            if has("y") && q == q3 {
                f2 += pr;
            }
            let progress = (q == q0 && (has("g1") || has("g2")))
                || (q == q1 && has("g2"))
                || (q == q2 && has("g1"));
            if progress && !has("r") && !has("y") {
                f3 += pr;
            }
            if has("r") {
                red += pr;
            }
            if q != qf && (has("r") || (has("y") && q != q3)) {
                trap += pr;
            }
        }
        assert_eq!(f.get(r, 0), f2, "f2 row {r}");
        assert_eq!(f.get(r, 1), f3, "f3 row {r}");
        assert_eq!(f.get(r, 2), -red, "f4 row {r}");
        assert_eq!(f.get(r, 3), f2, "auto_accept = f2, row {r}");
        assert_eq!(f.get(r, 4), f3, "auto_progress = f3, row {r}");
        assert_eq!(f.get(r, 5), -trap, "auto_trap row {r}");
        // f4 (red) and the rule's trap class differ exactly on the rows that start in the
        // trap (no transition into it) and on the rows that enter yellow too early.
        if f.get(r, 2) != f.get(r, 5) {
            let premature = t.iter().any(|&s2| mdp.has_label(s2 as usize, "y")) && q != q3;
            assert!(q == qf || premature, "row {r} differs for another reason");
            exceptions += 1;
        }
    }
    assert!(exceptions > 0);
}

#[test]
fn both_forms_of_phi_goal_give_the_same_satisfaction_probabilities() {
    let intended = fixture("task.ron");
    let literal = fixture("task-literal.ron");
    let opts = FitOptions::new(intended.settings.clone());
    // Case 1 judges a policy of M on the product, so the same policy meets both DFAs.
    let a = Learner::new(&intended, Case::One, None, None, None).unwrap();
    let b = Learner::new(&literal, Case::One, None, None, None).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    for _ in 0..3 {
        let theta: Vec<f64> = (0..5).map(|_| rng.random_range(-2.0..2.0)).collect();
        let pi = a.policy(&theta, &opts).unwrap();
        let (_, sa) = a.satisfaction(&pi, &opts).unwrap();
        let (_, sb) = b.satisfaction(&pi, &opts).unwrap();
        assert_eq!(sa.per_initial.len(), 86);
        for ((na, ya), (nb, yb)) in sa.per_initial.iter().zip(&sb.per_initial) {
            assert_eq!(na, nb);
            assert!((ya - yb).abs() < 1e-12, "{na}: {ya} vs {yb}");
        }
    }
}

#[test]
fn exact_gradient_of_j_side_matches_central_differences_on_the_paper_task() {
    let task = fixture("task.ron");
    let learner = Learner::new(&task, Case::Three, None, None, None).unwrap();
    let mut opts = FitOptions::new(task.settings.clone());
    opts.settings.mu = 0.5;
    opts.eval.q_tol = 1e-15;
    let mut problem = learner.problem(&opts).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    for _ in 0..3 {
        let theta: Vec<f64> = (0..5).map(|_| rng.random_range(-1.0..1.0)).collect();
        let e = problem.evaluate(&theta, Wanted::ALL).unwrap();
        let grad = e.gradient.unwrap();
        let h = 1e-4;
        let mut central = |j: usize, h: f64| {
            let mut tp = theta.clone();
            tp[j] += h;
            let mut tm = theta.clone();
            tm[j] -= h;
            (problem.evaluate(&tp, Wanted::J).unwrap().j
                - problem.evaluate(&tm, Wanted::J).unwrap().j)
                / (2.0 * h)
        };
        let fd: Vec<f64> =
            (0..5).map(|j| (4.0 * central(j, h / 2.0) - central(j, h)) / 3.0).collect();
        let num: f64 = grad.iter().zip(&fd).map(|(a, b)| (a - b).powi(2)).sum::<f64>().sqrt();
        let den: f64 = fd.iter().map(|b| b * b).sum::<f64>().sqrt();
        assert!(num / den < 1e-6, "θ {theta:?}: gradient {grad:?} vs differences {fd:?}");
        // The paper's Eq. (7)–(9) gradient is an approximation: close, not equal.
        problem.mode = GradientMode::Paper;
        let paper = problem.evaluate(&theta, Wanted::ALL).unwrap().gradient.unwrap();
        problem.mode = GradientMode::Exact;
        let dp: f64 = paper.iter().zip(&fd).map(|(a, b)| (a - b).powi(2)).sum::<f64>().sqrt();
        assert!(dp / den > 1e-4, "the paper gradient should differ measurably: {}", dp / den);
    }
}

/// For each aggregate g (the sum and the mean, whose ∂g/∂ȳ is constant, so that ȳ's
/// adjoint is solved beside ȳ, and the soft minimum, whose is not), the adjoint gradient
/// of J_side equals the forward one and central differences of J.
#[test]
fn adjoint_gradient_matches_forward_and_differences_for_every_aggregate() {
    let task = fixture("task.ron");
    let learner = Learner::new(&task, Case::Three, None, None, None).unwrap();
    let mut opts = FitOptions::new(task.settings.clone());
    opts.settings.mu = 0.5;
    opts.eval.q_tol = 1e-15;
    let mut problem = learner.problem(&opts).unwrap();
    problem.mode = GradientMode::Exact;
    let theta = [0.4, -0.3, 0.8, -0.6, 0.2];
    let aggregates = [
        Aggregate::Sum,
        Aggregate::Mean,
        Aggregate::SoftMin { tau: 0.05 },
        Aggregate::LogSum { eps: 1e-3 },
    ];
    for g in aggregates {
        problem.g = g;
        problem.assembly = GradientAssembly::Adjoint;
        let adjoint = problem.evaluate(&theta, Wanted::ALL).unwrap().gradient.unwrap();
        problem.assembly = GradientAssembly::Forward;
        let forward = problem.evaluate(&theta, Wanted::ALL).unwrap().gradient.unwrap();
        let h = 1e-4;
        let mut central = |j: usize, h: f64| {
            let (mut tp, mut tm) = (theta.to_vec(), theta.to_vec());
            tp[j] += h;
            tm[j] -= h;
            (problem.evaluate(&tp, Wanted::J).unwrap().j
                - problem.evaluate(&tm, Wanted::J).unwrap().j)
                / (2.0 * h)
        };
        let fd: Vec<f64> =
            (0..5).map(|j| (4.0 * central(j, h / 2.0) - central(j, h)) / 3.0).collect();
        let norm = |a: &[f64], b: &[f64]| {
            let num: f64 = a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>().sqrt();
            num / b.iter().map(|y| y * y).sum::<f64>().sqrt()
        };
        assert!(norm(&adjoint, &forward) < 1e-9, "{g:?}: {adjoint:?} vs forward {forward:?}");
        assert!(norm(&adjoint, &fd) < 1e-6, "{g:?}: {adjoint:?} vs differences {fd:?}");
    }
}

/// ȳ by plain value iteration on the product: the least fixed point of Γ (paper Sec. 4.2),
/// independent of the solver's block decomposition.
fn y_by_iteration(product: &Product, pi: &[f64]) -> Vec<f64> {
    let mdp = product.mdp();
    let mut y: Vec<f64> = product.accepting().iter().map(|&a| f64::from(u8::from(a))).collect();
    for _ in 0..200_000 {
        let mut delta: f64 = 0.0;
        for s in 0..mdp.n_states() {
            if product.is_accepting(s) || !product.can_reach_accepting(s) {
                continue;
            }
            let v: f64 = mdp
                .rows(s)
                .map(|r| {
                    let (t, p) = mdp.transitions(r);
                    pi[r] * t.iter().zip(p).map(|(&s2, &pr)| pr * y[s2 as usize]).sum::<f64>()
                })
                .sum();
            delta = delta.max((v - y[s]).abs());
            y[s] = v;
        }
        if delta < 1e-15 {
            break;
        }
    }
    y
}

#[test]
fn each_case_learns_a_stationary_point_whose_satisfaction_is_the_policys() {
    let task = fixture("task.ron");
    for case in [Case::One, Case::Two, Case::Three] {
        let learner = Learner::new(&task, case, None, None, None).unwrap();
        let opts = FitOptions::new(task.settings.clone());
        let fit = learner.fit(&opts, &mut |_| {}).unwrap();
        assert!(
            fit.grad_norm <= task.settings.grad_tol,
            "case {case:?}: ‖∇J‖ = {} after {} iterations ({:?})",
            fit.grad_norm,
            fit.iterations,
            fit.reason
        );
        assert!(fit.stationary && fit.warning.is_none(), "case {case:?}: {:?}", fit.warning);
        assert_eq!(fit.features.len(), 5);
        assert!(fit.solver_stats.q.n_factorizations > 0, "{:?}", fit.solver_stats);
        assert_eq!(fit.solver_stats.y.is_some(), case != Case::One);
        assert_eq!(fit.satisfaction.per_initial.len(), 86);
        // The reported ȳ is that of the learned policy, recomputed independently.
        let pi = learner.lift_policy(&learner.policy(&fit.theta, &opts).unwrap());
        let y = y_by_iteration(learner.eval_product(), &pi);
        for (i, (name, v)) in
            learner.eval_product().mdp().initial().zip(&fit.satisfaction.per_initial)
        {
            assert!((y[i] - v).abs() < 1e-8, "case {case:?} {name}: {} vs {v}", y[i]);
        }
        let min = fit.satisfaction.per_initial.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
        assert_eq!(min, fit.satisfaction.min);
    }
}

#[test]
fn bad_settings_name_the_field() {
    let task = fixture("task.ron");
    // The settings are checked again when a fit starts (the command line may change them).
    let learner = Learner::new(&task, Case::Three, None, None, None).unwrap();
    for (field, set) in [
        ("mu", (|s| s.mu = -1.0) as fn(&mut irl::LearningSettings)),
        ("mu", |s| s.mu = f64::NAN),
        ("optimizer.step", |s| s.optimizer = irl::Optimizer::Gd { step: 0.0 }),
        ("grad_tol", |s| s.grad_tol = f64::NAN),
    ] {
        let mut opts = FitOptions::new(task.settings.clone());
        set(&mut opts.settings);
        match learner.problem(&opts) {
            Err(IrlError::Setting(e)) => assert_eq!(e.field, field),
            other => panic!("expected a setting error for {field}, got {:?}", other.err()),
        }
        assert!(matches!(learner.fit(&opts, &mut |_| {}), Err(IrlError::Setting(_))));
    }
    match Learner::new(&task, Case::Two, Some(&names(&["f1_demo", "f9_magic"])), None, None) {
        Err(IrlError::Feature { name, message }) => {
            assert_eq!(name, "f9_magic");
            assert!(message.contains("unknown feature"), "{message}");
        }
        other => panic!("expected a feature error, got {:?}", other.err()),
    }
    match Learner::new(&task, Case::One, Some(&names(&["f2_accept"])), None, None) {
        Err(IrlError::Feature { name, message }) => {
            assert_eq!(name, "f2_accept");
            assert!(message.contains("product"), "{message}");
        }
        other => panic!("expected a feature error, got {:?}", other.err()),
    }
    assert!(matches!(
        Learner::new(&task, Case::One, Some(&names(&["enter:purple"])), None, None),
        Err(IrlError::Feature { .. })
    ));
    assert!(matches!(Case::from_number(4), Err(IrlError::Setting(e)) if e.field == "case"));
}

#[test]
fn a_demonstration_outside_the_task_is_an_error_naming_it() {
    let mut task = fixture("task.ron");
    // An action at the terminal yellow cell.
    let mut tau = task.demonstrations[0].clone();
    tau.name = "bad".into();
    let last = *tau.states.last().unwrap();
    tau.actions.push(mdp::ActionId(0));
    tau.states.push(last);
    task.demonstrations.push(tau);
    for case in [Case::One, Case::Two] {
        let err = Learner::new(&task, case, None, None, None).err().expect("an error");
        let msg = err.to_string();
        assert!(msg.contains("bad"), "case {case:?}: {msg}");
    }
}
