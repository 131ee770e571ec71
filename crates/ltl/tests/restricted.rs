//! Restricted alphabets: the DFA built over a subset of the letters accepts exactly the
//! words over that subset the full DFA accepts, and only ever holds the given letters.

mod common;

use common::{POOL, co_safe};
use ltl::{BuildOptions, Dfa, DfaState, Letter};
use proptest::prelude::*;

#[test]
fn letters_are_projected_deduplicated_and_sorted() {
    let sets = vec![
        vec!["b".to_string(), "zzz".to_string()],
        vec!["a".to_string()],
        vec!["b".to_string()],
        vec![],
    ];
    let opts = BuildOptions { alphabet: Some(sets), ..Default::default() };
    let dfa = Dfa::build("a U b", &opts).unwrap();
    assert_eq!(dfa.restricted_letters(), Some(&[Letter(0), Letter(1), Letter(2)][..]));
    assert_eq!(dfa.letter_index(Letter(3)), None);
    assert_eq!(dfa.delta(dfa.initial(), Letter(3)), None);
    let empty = BuildOptions { alphabet: Some(vec![]), ..Default::default() };
    assert_eq!(Dfa::build("a", &empty).unwrap_err(), ltl::LtlError::EmptyAlphabet);
}

#[test]
fn many_aps_are_fine_with_a_restricted_alphabet() {
    let f = (0..30).map(|i| format!("F p{i}")).collect::<Vec<_>>().join(" | ");
    let sets: Vec<Vec<String>> =
        (0..5).map(|i| vec![format!("p{}", i * 7)]).chain([vec![]]).collect();
    let dfa = Dfa::build(&f, &BuildOptions { alphabet: Some(sets), ..Default::default() }).unwrap();
    assert_eq!(dfa.n_states(), 2);
    assert_eq!(dfa.n_letters(), 6);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    #[test]
    fn restricted_dfa_agrees_with_the_full_dfa_on_its_letters(
        f in co_safe(3),
        subset in proptest::collection::vec(proptest::collection::vec(any::<bool>(), 3), 1..6),
        walks in proptest::collection::vec(proptest::collection::vec(any::<prop::sample::Index>(), 0..12), 4),
    ) {
        let sets: Vec<Vec<String>> = subset
            .iter()
            .map(|bits| (0..3).filter(|&i| bits[i]).map(|i| POOL[i].to_string()).collect())
            .collect();
        let full = Dfa::from_formula(&f, &BuildOptions::default()).unwrap();
        let opts = BuildOptions { alphabet: Some(sets.clone()), ..Default::default() };
        let small = Dfa::from_formula(&f, &opts).unwrap();
        prop_assert!(small.n_states() <= full.n_states());
        for walk in walks {
            let (mut p, mut q) = (full.initial(), small.initial());
            prop_assert_eq!(full.is_accepting(p), small.is_accepting(q));
            for i in walk {
                let set = &sets[i.index(sets.len())];
                let l = full.letter_of(set.iter().map(String::as_str));
                let ls = small.letter_of(set.iter().map(String::as_str));
                p = full.delta(p, l).unwrap();
                q = small.delta(q, ls).unwrap();
                prop_assert_eq!(full.is_accepting(p), small.is_accepting(q), "{}", f);
                if full.is_trap(p) {
                    prop_assert!(small.distance_to_accepting(q).is_none());
                }
            }
        }
        let _ = DfaState(0);
    }
}
