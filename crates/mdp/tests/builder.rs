//! The checked builder: one case per kind of bad input, asserting on the error and the
//! state and action it names.

use mdp::{ActionId, MdpBuilder, MdpError, StateId};

/// Two states s0 (initial), s1 (terminal, label `goal`), actions go and stay.
fn base() -> (MdpBuilder, StateId, StateId) {
    let mut b = MdpBuilder::new(vec!["go".into(), "stay".into()]);
    let s0 = b.add_state("s0", &["a"]);
    let s1 = b.add_state("s1", &["goal"]);
    b.set_initial(s0);
    b.set_terminal(s1);
    (b, s0, s1)
}

fn check(edit: impl FnOnce(&mut MdpBuilder, StateId, StateId), expect: &str) {
    let (mut b, s0, s1) = base();
    edit(&mut b, s0, s1);
    match b.build() {
        Ok(_) => panic!("expected an error containing {expect:?}"),
        Err(e) => assert!(e.to_string().contains(expect), "{e} does not contain {expect:?}"),
    }
}

#[test]
fn builder_accepts_a_good_model_and_orders_rows_by_action() {
    let (mut b, s0, s1) = base();
    b.add_row(s0, ActionId(1), &[(s0, 1.0)]);
    b.add_row(s0, ActionId(0), &[(s1, 0.25), (s0, 0.0), (s1, 0.25), (s0, 0.5)]);
    let m = b.build().expect("valid");
    assert_eq!(m.n_rows(), 2);
    assert_eq!(m.row_action(0), ActionId(0));
    assert_eq!(m.row_action(1), ActionId(1));
    // Zero entry dropped, duplicate target merged.
    assert_eq!(m.transitions(0), (&[1u32, 0][..], &[0.5, 0.5][..]));
    assert_eq!(m.aps(), &["a".to_string(), "goal".to_string()]);
    assert!(m.has_label(1, "goal"));
    assert_eq!(m.row_of(0, ActionId(1)), Some(1));
}

#[test]
fn negative_probability_names_state_action_and_target() {
    check(
        |b, s0, s1| b.add_row(s0, ActionId(0), &[(s1, 1.5), (s0, -0.5)]),
        "state s0, action go: probability -0.5 of target s0 is negative",
    );
}

#[test]
fn nan_probability_is_an_error() {
    check(
        |b, s0, s1| b.add_row(s0, ActionId(1), &[(s1, f64::NAN)]),
        "state s0, action stay: probability NaN",
    );
}

#[test]
fn row_not_summing_to_one_names_the_sum() {
    check(
        |b, s0, s1| b.add_row(s0, ActionId(0), &[(s1, 0.5), (s0, 0.4)]),
        "state s0, action go: probabilities sum to 0.9, not 1",
    );
}

#[test]
fn row_sum_within_tolerance_is_accepted() {
    let (mut b, s0, s1) = base();
    b.add_row(s0, ActionId(0), &[(s1, 0.5), (s0, 0.5 + 1e-10)]);
    assert!(b.build().is_ok());
}

#[test]
fn target_out_of_range_is_an_error() {
    check(
        |b, s0, _| b.add_row(s0, ActionId(0), &[(StateId(7), 1.0)]),
        "state s0, action go: target 7 is out of range (the MDP has 2 states)",
    );
}

#[test]
fn unknown_label_with_declared_aps() {
    let mut b = MdpBuilder::new(vec!["go".into()]).with_aps(vec!["a".into()]);
    let s0 = b.add_state("s0", &["a"]);
    let s1 = b.add_state("s1", &["b"]);
    b.set_initial(s0);
    b.set_terminal(s1);
    b.add_row(s0, ActionId(0), &[(s1, 1.0)]);
    let e = b.build().expect_err("unknown label");
    assert!(
        matches!(&e, MdpError::UnknownLabel { state, label, .. } if state == "s1" && label == "b")
    );
    assert_eq!(
        e.to_string(),
        "state s1: unknown label `b`; declare it among the atomic propositions (a)"
    );
}

#[test]
fn duplicate_action_in_a_state() {
    check(
        |b, s0, s1| {
            b.add_row(s0, ActionId(0), &[(s1, 1.0)]);
            b.add_row(s0, ActionId(0), &[(s0, 1.0)]);
        },
        "state s0: action go has two rows",
    );
}

#[test]
fn terminal_state_with_rows() {
    check(
        |b, s0, s1| {
            b.add_row(s0, ActionId(0), &[(s1, 1.0)]);
            b.add_row(s1, ActionId(1), &[(s1, 1.0)]);
        },
        "state s1 is terminal but has a row for action stay",
    );
}

#[test]
fn non_terminal_state_without_rows() {
    check(|_, _, _| {}, "state s0 is not terminal and has no rows");
}

#[test]
fn no_initial_state() {
    let mut b = MdpBuilder::new(vec!["go".into()]);
    let s0 = b.add_state("s0", &[]);
    b.set_terminal(s0);
    assert!(matches!(b.build(), Err(MdpError::NoInitial)));
}

#[test]
fn unknown_action_and_duplicate_state_name() {
    check(|b, s0, s1| b.add_row(s0, ActionId(5), &[(s1, 1.0)]), "state s0: unknown action #5");
    check(
        |b, s0, s1| {
            b.add_row(s0, ActionId(0), &[(s1, 1.0)]);
            b.add_state("s0", &[]);
        },
        "state name `s0` is used twice",
    );
}

#[test]
fn initial_states_marked_twice_count_once_in_the_order_first_marked() {
    let mut b = MdpBuilder::new(vec!["go".into()]);
    let s: Vec<StateId> = (0..4).map(|i| b.add_state(&format!("s{i}"), &[])).collect();
    let a = ActionId(0);
    for &x in &s {
        b.add_row(x, a, &[(x, 1.0)]);
    }
    for i in [2, 0, 2, 3, 0, 2] {
        b.set_initial(s[i]);
    }
    let m = b.build().unwrap();
    assert_eq!(m.initial().collect::<Vec<_>>(), vec![2, 0, 3]);
    assert_eq!(m.n_initial(), 3);
}
