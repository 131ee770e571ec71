//! The product on small hand-checked examples, h(τ) against hand-computed runs, and the
//! DRN export parsed back.

use ltl::{Dfa, DfaState};
use mdp::{ActionId, Mdp, MdpBuilder, Product, ProductTrajectory, StateId, Trajectory};

/// s0 {a} --go--> ½ s1 {b}, ½ s2 {};  s1 --go--> s0;  s2 --go--> s2, --stay--> s3;
/// s3 {} terminal. `initial` lists the initial states.
fn chain(initial: &[u32]) -> Mdp {
    let mut b = MdpBuilder::new(vec!["go".into(), "stay".into()]);
    let s: Vec<StateId> = [("s0", &["a"][..]), ("s1", &["b"]), ("s2", &[]), ("s3", &[])]
        .iter()
        .map(|(n, l)| b.add_state(n, l))
        .collect();
    for &i in initial {
        b.set_initial(StateId(i));
    }
    b.set_terminal(s[3]);
    b.add_row(s[0], ActionId(0), &[(s[1], 0.5), (s[2], 0.5)]);
    b.add_row(s[1], ActionId(0), &[(s[0], 1.0)]);
    b.add_row(s[2], ActionId(0), &[(s[2], 1.0)]);
    b.add_row(s[2], ActionId(1), &[(s[3], 1.0)]);
    b.build().expect("valid chain")
}

/// The DFA of F b written by hand: q0 waits for b, q1 accepts.
fn eventually_b() -> Dfa {
    Dfa::from_parts(
        vec!["b".into()],
        None,
        vec![0, 1, 1, 1],
        0,
        vec![false, true],
        vec!["F b".into(), "true".into()],
    )
    .expect("valid dfa")
}

fn traj(name: &str, states: &[u32], actions: &[u32]) -> Trajectory {
    Trajectory {
        name: name.into(),
        states: states.iter().map(|&s| StateId(s)).collect(),
        actions: actions.iter().map(|&a| ActionId(a)).collect(),
    }
}

#[test]
fn product_of_chain_with_eventually_b_by_hand() {
    let p = Product::with_dfa(&chain(&[0]), eventually_b()).expect("product");
    // 0 = (s0,q0); 1 = (s1,q1) accepting; 2 = (s2,q0); 3 = (s3,q0) base-terminal.
    let origin: Vec<(u32, u32)> =
        (0..p.n_states()).map(|i| (p.origin(i).0.0, p.origin(i).1.0)).collect();
    assert_eq!(origin, [(0, 0), (1, 1), (2, 0), (3, 0)]);
    let m = p.mdp();
    assert_eq!((m.n_rows(), m.n_transitions()), (3, 4));
    assert_eq!(p.accepting(), &[false, true, false, false]);
    assert!(m.is_terminal(1) && m.is_terminal(3) && !m.is_terminal(2));
    assert_eq!(p.reach(), &[true, true, false, false]);
    assert_eq!((0..3).map(|r| p.row_base(r)).collect::<Vec<_>>(), [Some(0), Some(2), Some(3)]);
    assert_eq!(m.transitions(0), (&[1u32, 2][..], &[0.5, 0.5][..]));
    assert_eq!(p.state_of(StateId(2), DfaState(0)), Some(2));
    assert_eq!(p.state_of(StateId(2), DfaState(1)), None);
    // Labels carry over with the base's APs, so a second DFA can be multiplied in.
    assert!(m.has_label(0, "a") && m.has_label(1, "b"));
    assert_eq!(m.aps(), &["a".to_string(), "b".to_string()]);
}

#[test]
fn built_dfa_gives_the_same_product_as_the_hand_written_one() {
    let base = chain(&[0]);
    let hand = Product::with_dfa(&base, eventually_b()).expect("hand");
    let built = Product::build(&base, "F b", &ltl::BuildOptions::default()).expect("built");
    assert_eq!(built.n_states(), hand.n_states());
    assert_eq!(built.mdp().cols(), hand.mdp().cols());
    assert_eq!(built.accepting(), hand.accepting());
}

#[test]
fn first_label_is_read_and_numbering_follows_initial_order() {
    // Initial order s2, s0; s1 is initial too and its first label b is read at once.
    let p = Product::with_dfa(&chain(&[2, 0, 1]), eventually_b()).expect("product");
    let origin: Vec<(u32, u32)> =
        (0..p.n_states()).map(|i| (p.origin(i).0.0, p.origin(i).1.0)).collect();
    // Initial: (s2,q0)=0, (s0,q0)=1, (s1,q1)=2; then BFS: from 0: (s2,q0) old, (s3,q0)=3.
    assert_eq!(origin, [(2, 0), (0, 0), (1, 1), (3, 0)]);
    assert_eq!(p.mdp().initial().collect::<Vec<_>>(), [0, 1, 2]);
    assert_eq!(p.initial_of(StateId(1)), Some(2));
    assert!(p.is_accepting(2));
}

#[test]
fn trap_is_not_terminal() {
    // !a U b on the chain, starting at s0 and s2.
    let base = chain(&[0, 2]);
    let p = Product::build(&base, "!a U b", &ltl::BuildOptions::default()).expect("product");
    // From s0 (label a): a breaks !a before b → trap; the trap keeps its rows.
    let i0 = p.initial_of(StateId(0)).expect("initial");
    assert!(p.dfa().is_trap(p.origin(i0).1));
    assert!(!p.mdp().is_terminal(i0));
    assert_eq!(p.mdp().rows(i0).len(), 1);
    assert!(!p.can_reach_accepting(i0));
}

#[test]
fn lift_follows_the_dfa_and_cuts_at_acceptance() {
    let p = Product::with_dfa(&chain(&[0]), eventually_b()).expect("product");
    let demos = [
        traj("t1", &[0, 2, 2, 3], &[0, 0, 1]),
        traj("t2", &[0, 1, 0, 2], &[0, 0, 0]),
        traj("t3", &[0, 2], &[0, 1]),
    ];
    let h = p.lift(&demos).expect("lift");
    // t1: (s0,q0) go (s2,q0) go (s2,q0) stay (s3,q0): rows 0, 1, 2.
    assert_eq!(h[0], ProductTrajectory { states: vec![0, 2, 2, 3], rows: vec![0, 1, 2] });
    // t2 reaches (s1,q1), accepting, after one step: cut there.
    assert_eq!(h[1], ProductTrajectory { states: vec![0, 1], rows: vec![0] });
    // t3 gives an action at its last state.
    assert_eq!(h[2], ProductTrajectory { states: vec![0, 2], rows: vec![0, 2] });
}

#[test]
fn bad_demonstrations_name_trajectory_and_step() {
    let base = chain(&[0]);
    let p = Product::with_dfa(&base, eventually_b()).expect("product");
    let cases = [
        (traj("zero", &[0, 2, 0], &[0, 0]), "trajectory zero, step 1: T(s2, go, s0) = 0"),
        (
            traj("off", &[0, 1], &[1]),
            "trajectory off, step 0: action stay is not enabled at state s0",
        ),
        (
            traj("term", &[0, 2, 3, 3], &[0, 1, 0]),
            "trajectory term, step 2: action go at terminal state s3",
        ),
        (traj("len", &[0], &[0, 0]), "trajectory len, step 1: 1 states and 2 actions"),
    ];
    for (d, expect) in cases {
        let lifted = p.lift(std::slice::from_ref(&d)).expect_err(expect).to_string();
        assert!(lifted.starts_with(expect), "{lifted}");
        let checked = d.validate(&base).expect_err(expect).to_string();
        assert!(checked.starts_with(expect), "{checked}");
    }
}

/// A DRN state as read back: its labels and its (target, probability) row.
type DrnState = (Vec<String>, Vec<(usize, f64)>);

/// A small reader of the DRN subset we write: (labels, row) per state.
fn read_drn(text: &str) -> Vec<DrnState> {
    let mut lines = text.lines().filter(|l| !l.starts_with("//"));
    assert_eq!(lines.next(), Some("@type: DTMC"));
    let mut n_states = None;
    let mut states: Vec<DrnState> = Vec::new();
    let mut in_model = false;
    while let Some(line) = lines.next() {
        if !in_model {
            match line {
                "@nr_states" => n_states = lines.next().and_then(|l| l.parse::<usize>().ok()),
                "@nr_choices" => assert_eq!(lines.next().and_then(|l| l.parse().ok()), n_states),
                "@model" => in_model = true,
                _ => {}
            }
            continue;
        }
        if let Some(rest) = line.strip_prefix("state ") {
            let mut parts = rest.split(' ');
            let id: usize = parts.next().and_then(|p| p.parse().ok()).expect("state id");
            assert_eq!(id, states.len(), "dense ids");
            states.push((parts.map(String::from).collect(), Vec::new()));
        } else if line == "\taction 0" {
        } else if let Some(t) = line.strip_prefix("\t\t") {
            let (to, p) = t.split_once(" : ").expect("one space each side of the colon");
            let row = &mut states.last_mut().expect("a state").1;
            let to: usize = to.parse().expect("target");
            assert!(row.last().is_none_or(|&(prev, _)| prev < to), "ascending targets");
            row.push((to, p.parse().expect("probability")));
        } else {
            panic!("unexpected line {line:?}");
        }
    }
    assert_eq!(Some(states.len()), n_states);
    states
}

#[test]
fn drn_of_uniform_policy_parses_back() {
    let p = Product::with_dfa(&chain(&[0]), eventually_b()).expect("product");
    let pi = mdp::drn::uniform_policy(&p);
    assert_eq!(pi, [1.0, 0.5, 0.5]);
    let text = mdp::drn::to_drn(&p, &pi).expect("drn");
    let states = read_drn(&text);
    let labels: Vec<Vec<String>> = states.iter().map(|s| s.0.clone()).collect();
    assert_eq!(labels, [vec!["init".to_string()], vec!["accept".into()], vec![], vec![]]);
    let rows: Vec<Vec<(usize, f64)>> = states.into_iter().map(|s| s.1).collect();
    assert_eq!(
        rows,
        [vec![(1, 0.5), (2, 0.5)], vec![(1, 1.0)], vec![(2, 0.5), (3, 0.5)], vec![(3, 1.0)]]
    );
    assert!(mdp::drn::to_drn(&p, &[1.0]).is_err());
}

/// Probabilities are written in the shortest form that reads back as the same number:
/// `1e-300`, not `0.` and 299 zeros (Storm's DRN parser reads the exponent form), in the
/// chain of a policy and in the product as an MDP alike.
#[test]
fn drn_probabilities_are_short_and_read_back_exactly() {
    for (p, text) in [(1e-300, "1e-300"), (3.25e-7, "3.25e-7"), (1e-4, "0.0001"), (0.5, "0.5")] {
        // s0 --go--> p s1 {b}, 1 − p s2;  s2 --go--> s2.
        let mut b = MdpBuilder::new(vec!["go".into()]);
        let s0 = b.add_state("s0", &[]);
        let s1 = b.add_state("s1", &["b"]);
        let s2 = b.add_state("s2", &[]);
        b.set_initial(s0);
        b.set_terminal(s1);
        b.add_row(s0, ActionId(0), &[(s1, p), (s2, 1.0 - p)]);
        b.add_row(s2, ActionId(0), &[(s2, 1.0)]);
        let p_ = Product::with_dfa(&b.build().unwrap(), eventually_b()).expect("product");
        let chain = mdp::drn::to_drn(&p_, &mdp::drn::uniform_policy(&p_)).expect("drn");
        let mut mdp_text = Vec::new();
        mdp::drn::write_product_drn(&p_, &mut mdp_text).unwrap();
        let mdp_text = String::from_utf8(mdp_text).unwrap();
        for drn in [&chain, &mdp_text] {
            assert!(drn.contains(&format!("\t\t1 : {text}\n")), "{p}: {drn}");
            assert!(!drn.contains("0.0000"), "{p}: {drn}");
        }
        let states = read_drn(&chain);
        assert_eq!(states[0].1, [(1, p), (2, 1.0 - p)], "{p}: read back exactly");
    }
}

#[test]
fn a_policy_that_is_not_a_distribution_is_named_where_it_fails() {
    let p = Product::with_dfa(&chain(&[0]), eventually_b()).expect("product");
    let s = p.mdp().row_state(1);
    assert_eq!(p.mdp().rows(s), 1..3, "rows 1 and 2 are the actions of one state");
    let cases: [(&[f64], Option<String>); 6] = [
        (&[1.0, 0.5, 0.5], None),
        (&[1.0, 0.5, 0.5 + 1e-7], None),
        (&[1.0], Some("1 probabilities for 3 rows; give one probability per row".into())),
        (&[1.0, -0.5, 1.5], Some(format!("π = -0.5 at row 1 (state {s})"))),
        (&[1.0, 0.5, f64::NAN], Some(format!("π = NaN at row 2 (state {s})"))),
        (&[1.0, 0.5, 0.6], Some(format!("π sums to 1.1 at state {s}, not 1"))),
    ];
    for (pi, want) in cases {
        let got = p.mdp().check_policy(pi);
        let chain = mdp::drn::InducedChain::new(&p, pi);
        match want {
            None => assert!(got.is_ok() && chain.is_ok(), "{pi:?}: {got:?}"),
            Some(want) => {
                let message = got.expect_err("not a policy").to_string();
                assert!(message.starts_with(&format!("policy: {want}")), "{pi:?}: {message}");
                assert_eq!(chain.err().map(|e| e.to_string()), Some(message));
            }
        }
    }
}

#[test]
fn drn_of_paper_task_has_one_distribution_per_state() {
    let path =
        std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/paper/task.ron");
    let task = mdp::Task::load(path).expect("task");
    let p = task.product(&ltl::BuildOptions::default()).expect("product");
    let text = mdp::drn::to_drn(&p, &mdp::drn::uniform_policy(&p)).expect("drn");
    let states = read_drn(&text);
    assert_eq!(states.len(), 441);
    assert_eq!(states.iter().filter(|s| s.0.contains(&"init".to_string())).count(), 86);
    for (_, row) in &states {
        let sum: f64 = row.iter().map(|r| r.1).sum();
        assert!((sum - 1.0).abs() < 1e-12);
    }
}

#[test]
fn a_terminal_state_is_absorbing_and_its_label_keeps_being_read() {
    // s0 (w) → s1 (y, terminal). Under `F (y & X y)` the run needs a second y, which the
    // absorbing yellow cell supplies; under `F (y & X w)` it never comes.
    let mut b = MdpBuilder::new(vec!["go".into()]);
    let s0 = b.add_state("s0", &["w"]);
    let s1 = b.add_state("s1", &["y"]);
    b.add_row(s0, ActionId(0), &[(s1, 1.0)]);
    b.set_terminal(s1);
    b.set_initial(s0);
    let m = b.build().unwrap();
    let twice = Product::build(&m, "F (y & X y)", &ltl::BuildOptions::default()).unwrap();
    let end = twice.state_of(s1, twice.origin(1).1).unwrap();
    assert_eq!(twice.n_states(), 2);
    assert!(twice.is_accepting(end) && twice.can_reach_accepting(0));
    let never = Product::build(&m, "F (y & X w)", &ltl::BuildOptions::default()).unwrap();
    assert!(!never.accepting().iter().any(|&a| a));
    assert!(!never.can_reach_accepting(0));
}
