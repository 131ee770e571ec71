//! Hand-built automata: `Dfa::from_parts` accepts valid parts, computes the trap and the
//! distances, and rejects malformed parts with a reason.

use ltl::{Dfa, DfaState, Letter, LtlError};

fn names(n: usize) -> Vec<String> {
    (0..n).map(|q| format!("q{q}")).collect()
}

/// `a U b` by hand: 0 = waiting, 1 = trap, 2 = accepting; letter index = bits (a = 1, b = 2).
fn a_until_b() -> Dfa {
    let delta = vec![1, 0, 2, 2, 1, 1, 1, 1, 2, 2, 2, 2];
    Dfa::from_parts(
        vec!["a".into(), "b".into()],
        None,
        delta,
        0,
        vec![false, false, true],
        names(3),
    )
    .unwrap()
}

#[test]
fn valid_parts_give_a_dfa_with_its_trap_and_distances() {
    let dfa = a_until_b();
    assert_eq!(dfa.trap(), Some(DfaState(1)));
    assert_eq!(dfa.state_name(DfaState(1)), "false");
    assert_eq!(dfa.distance_to_accepting(DfaState(0)), Some(1));
    assert_eq!(dfa.distance_to_accepting(DfaState(1)), None);
    assert_eq!(dfa.distance_to_accepting(DfaState(2)), Some(0));
    let built = Dfa::build("a U b", &Default::default()).unwrap();
    assert_eq!(built.delta(built.initial(), Letter(1)), Some(built.initial()));
    assert_eq!(dfa.delta(dfa.initial(), Letter(1)), Some(dfa.initial()));
}

#[test]
fn restricted_parts_are_checked_too() {
    let letters = Some(vec![Letter(0), Letter(2)]);
    let dfa = Dfa::from_parts(
        vec!["a".into(), "b".into()],
        letters,
        vec![0, 1, 1, 1],
        0,
        vec![false, true],
        names(2),
    )
    .unwrap();
    assert_eq!(dfa.trap(), None);
    assert_eq!(dfa.letter_index(Letter(1)), None);
}

#[test]
fn malformed_parts_are_rejected_with_a_reason() {
    let ab = || vec!["a".to_string(), "b".to_string()];
    let cases: Vec<(Result<Dfa, LtlError>, &str)> = vec![
        (
            Dfa::from_parts(ab(), None, vec![0; 7], 0, vec![false, false], names(2)),
            "delta has 7 entries",
        ),
        (Dfa::from_parts(ab(), None, vec![0; 4], 1, vec![false], names(1)), "initial state 1"),
        (
            Dfa::from_parts(ab(), None, vec![0, 0, 0, 5], 0, vec![false], names(1)),
            "not a state below 1",
        ),
        (
            Dfa::from_parts(
                ab(),
                None,
                vec![0, 0, 0, 0, 0, 1, 1, 1],
                0,
                vec![false, true],
                names(2),
            ),
            "accepting state 1 is not absorbing",
        ),
        (
            Dfa::from_parts(ab(), None, vec![0; 4], 0, vec![false], names(3)),
            "3 state names for 1 states",
        ),
        (
            Dfa::from_parts(
                ab(),
                Some(vec![Letter(2), Letter(1)]),
                vec![0, 0],
                0,
                vec![false],
                names(1),
            ),
            "sorted and distinct",
        ),
        (
            Dfa::from_parts(ab(), Some(vec![Letter(4)]), vec![0], 0, vec![false], names(1)),
            "beyond the 2 APs",
        ),
        (Dfa::from_parts(ab(), None, vec![], 0, vec![], vec![]), "no states"),
    ];
    for (res, needle) in cases {
        match res {
            Err(LtlError::InvalidDfa { reason }) => {
                assert!(reason.contains(needle), "{reason} lacks {needle}")
            }
            other => panic!("expected InvalidDfa containing {needle}, got {other:?}"),
        }
    }
}
