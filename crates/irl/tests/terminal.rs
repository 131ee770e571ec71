//! Terminal modelling (`learning.terminal`, issue 31): on the paper's task, `Absorb`
//! gives the failed end (yellow, trap) a self-loop whose step cost keeps being paid, so
//! V there is r / (1 − γ); ȳ is the Stop product's for the same policy; the learner and
//! the fit must agree on the choice; Case 1 ignores it; LTLf with another judging formula
//! is refused.

use irl::{Case, FitOptions, IrlError, Learner, LoadedTask, Task, Terminal, Wanted};

fn fixture(name: &str) -> LoadedTask {
    Task::load(format!("{}/../../fixtures/paper/{name}", env!("CARGO_MANIFEST_DIR")))
        .expect("fixture loads")
}

fn opts(task: &LoadedTask, terminal: Terminal) -> FitOptions {
    let mut o = FitOptions::new(task.settings.clone());
    o.settings.terminal = terminal;
    o.eval.q_tol = 1e-14;
    o
}

#[test]
fn a_failed_end_that_absorbs_pays_its_step_cost_forever_and_keeps_the_satisfaction() {
    let task = fixture("task.ron");
    let stop = Learner::new_as(&task, Case::Two, None, None, None, Terminal::Stop).unwrap();
    let absorb = Learner::new_as(&task, Case::Two, None, None, None, Terminal::Absorb).unwrap();
    assert_eq!(absorb.terminal(), Terminal::Absorb);
    let (ps, pa) = (stop.learning_product().unwrap(), absorb.learning_product().unwrap());
    let absorbing: Vec<usize> = (0..pa.n_states()).filter(|&i| pa.is_absorbing(i)).collect();
    assert!(!absorbing.is_empty());
    for &i in &absorbing {
        assert!(ps.mdp().is_terminal(i) && !ps.is_accepting(i), "state {i} is a failed end");
        let (s, _) = pa.origin(i);
        assert!(task.mdp.is_terminal(s.idx()), "{}", task.mdp.state_name(s.idx()));
    }
    let theta = [0.3, 0.2, 0.1, 0.4, 0.7];
    let gamma = task.settings.gamma;
    let (os, oa) = (opts(&task, Terminal::Stop), opts(&task, Terminal::Absorb));
    let e = absorb.problem(&oa).unwrap().evaluate(&theta, Wanted::ALL).unwrap();
    let q = &e.q.as_ref().unwrap().q;
    let r = absorb.features().reward(&theta);
    for &i in &absorbing {
        let row = pa.mdp().rows(i).start;
        // Q = r + γ V and V = Q (one action): Q = r / (1 − γ), θ₅ · (−1) / (1 − γ) here.
        let want = r[row] / (1.0 - gamma);
        assert!((q[row] - want).abs() <= 1e-9 * want.abs().max(1.0), "{} vs {want}", q[row]);
        assert!((want + 0.7 / (1.0 - gamma)).abs() < 1e-12, "f5_step is −1 on the loop");
    }
    let es = stop.problem(&os).unwrap().evaluate(&theta, Wanted::ALL).unwrap();
    assert!((es.j_mle - e.j_mle).abs() > 1e-6, "J_mle {} vs {}", es.j_mle, e.j_mle);
    // The same policy on the states both have: ȳ agrees (the loop reaches nothing).
    let pi_a = absorb.policy(&theta, &oa).unwrap();
    let pi_as_stop: Vec<f64> =
        (0..pa.mdp().n_rows()).filter(|&r| pa.row_base(r).is_some()).map(|r| pi_a[r]).collect();
    assert_eq!(pi_as_stop.len(), ps.mdp().n_rows());
    let (ya, _) = absorb.satisfaction(&pi_a, &oa).unwrap();
    let (ys, _) = stop.satisfaction(&pi_as_stop, &os).unwrap();
    for (a, b) in ya.iter().zip(&ys) {
        assert!((a - b).abs() < 1e-12, "ȳ {a} vs {b}");
    }
}

#[test]
fn the_fit_and_the_learner_must_agree_and_case_one_ignores_the_choice() {
    let task = fixture("task.ron");
    let stop = Learner::new(&task, Case::Three, None, None, None).unwrap();
    let e = stop.problem(&opts(&task, Terminal::Absorb)).err().expect("a mismatch");
    assert!(matches!(e, IrlError::Setting(_)) && e.to_string().contains("new_as"), "{e}");
    let one = Learner::new_as(&task, Case::One, None, None, None, Terminal::Absorb).unwrap();
    assert_eq!(one.terminal(), Terminal::Stop);
    assert!(one.problem(&opts(&task, Terminal::Absorb)).is_ok());
}

#[test]
fn absorb_under_ltlf_with_another_judging_formula_is_refused() {
    let task = fixture("task-ltlf.ron");
    let other = "F y";
    let e = Learner::new_as(&task, Case::Two, None, Some(other), None, Terminal::Absorb)
        .err()
        .expect("refused");
    assert!(e.to_string().contains("LTLf"), "{e}");
    assert!(Learner::new_as(&task, Case::Two, None, Some(other), None, Terminal::Stop).is_ok());
    assert!(Learner::new_as(&task, Case::Two, None, None, None, Terminal::Absorb).is_ok());
}
