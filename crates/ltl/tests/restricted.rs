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

/// The states of `full` from which every infinite word over `letters` reaches
/// acceptance (least fixed point), computed independently of the crate.
fn attractor(full: &Dfa, letters: &[Letter]) -> Vec<bool> {
    let mut attr: Vec<bool> =
        (0..full.n_states()).map(|q| full.is_accepting(DfaState(q as u32))).collect();
    loop {
        let mut changed = false;
        for q in 0..full.n_states() {
            if !attr[q]
                && letters.iter().all(|&l| attr[full.delta(DfaState(q as u32), l).unwrap().idx()])
            {
                attr[q] = true;
                changed = true;
            }
        }
        if !changed {
            return attr;
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    /// Over a restricted alphabet a state accepts when acceptance is unavoidable with the
    /// given letters, so the restricted DFA is the full one read on those letters with that
    /// attractor: checked on every reachable pair of states.
    #[test]
    fn restricted_dfa_is_the_full_dfa_read_on_its_letters(
        f in co_safe(3),
        subset in proptest::collection::vec(proptest::collection::vec(any::<bool>(), 3), 1..6),
        words in proptest::collection::vec(common::lasso(3), 4),
    ) {
        let sets: Vec<Vec<String>> = subset
            .iter()
            .map(|bits| (0..3).filter(|&i| bits[i]).map(|i| POOL[i].to_string()).collect())
            .collect();
        let full = Dfa::from_formula(&f, &BuildOptions::default()).unwrap();
        let opts = BuildOptions { alphabet: Some(sets.clone()), ..Default::default() };
        let small = Dfa::from_formula(&f, &opts).unwrap();
        prop_assert!(small.n_states() <= full.n_states());
        let pairs: Vec<(Letter, Letter)> = sets
            .iter()
            .map(|s| (full.letter_of(s.iter().map(String::as_str)), small.letter_of(s.iter().map(String::as_str))))
            .collect();
        let full_letters: Vec<Letter> = pairs.iter().map(|p| p.0).collect();
        let attr = attractor(&full, &full_letters);
        let mut seen = std::collections::HashSet::new();
        let mut stack = vec![(full.initial(), small.initial())];
        while let Some((p, q)) = stack.pop() {
            if !seen.insert((p, q)) {
                continue;
            }
            prop_assert_eq!(attr[p.idx()], small.is_accepting(q), "{}", f);
            if full.is_trap(p) {
                prop_assert!(small.is_trap(q));
            }
            for &(lf, ls) in &pairs {
                stack.push((full.delta(p, lf).unwrap(), small.delta(q, ls).unwrap()));
            }
        }
        // Both decide satisfaction the same on lasso words over the given letters.
        for w in words {
            let pick = |l: &Vec<String>| sets[l.len() % sets.len()].clone();
            let w = common::Lasso { u: w.u.iter().map(pick).collect(), v: w.v.iter().map(pick).collect() };
            let s = common::satisfies(&f, &w);
            prop_assert_eq!(common::accepts_some_prefix(&small, &w), s);
            prop_assert_eq!(common::accepts_some_prefix(&full, &w), s);
        }
    }
}
