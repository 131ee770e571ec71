//! The symbolic construction (one decision diagram of successors per state, used for the
//! full alphabet) against the per-letter one (used for explicit alphabets): given every
//! letter of 2^AP as the explicit alphabet, the per-letter construction is the reference,
//! and both must give the same automaton, state for state, letter for letter, name for
//! name. Also the construction's budget: counted in states and table entries, checked
//! before the memory is spent, not timed.

mod common;

use common::{co_safe, conjunction, x_chain};
use ltl::{BuildOptions, Dfa, DfaState, Formula, LtlError};
use proptest::prelude::*;

/// The DFA of `f` built per letter over the explicit alphabet of all 2^AP letters.
fn per_letter_reference(f: &Formula, aps: &[String]) -> Dfa {
    let sets: Vec<Vec<String>> = (0..1u64 << aps.len())
        .map(|l| (0..aps.len()).filter(|&i| l >> i & 1 == 1).map(|i| aps[i].clone()).collect())
        .collect();
    let opts = BuildOptions { alphabet: Some(sets), ..BuildOptions::default() };
    Dfa::from_formula(f, &opts).unwrap()
}

fn assert_same(symbolic: &Dfa, reference: &Dfa, what: &str) {
    assert_eq!(symbolic.n_states(), reference.n_states(), "{what}: states");
    assert_eq!(symbolic.n_letters(), reference.n_letters(), "{what}: letters");
    assert_eq!(symbolic.initial(), reference.initial(), "{what}: initial");
    assert_eq!(symbolic.trap(), reference.trap(), "{what}: trap");
    for q in (0..symbolic.n_states() as u32).map(DfaState) {
        assert_eq!(symbolic.is_accepting(q), reference.is_accepting(q), "{what}: accepting {q:?}");
        assert_eq!(symbolic.state_name(q), reference.state_name(q), "{what}: name of {q:?}");
        for l in 0..symbolic.n_letters() {
            assert_eq!(
                symbolic.delta_idx(q, l),
                reference.delta_idx(q, l),
                "{what}: δ({q:?}, letter {l})"
            );
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn the_symbolic_construction_equals_the_per_letter_one(
        f in (1usize..=4).prop_flat_map(co_safe)
    ) {
        let symbolic = Dfa::from_formula(&f, &BuildOptions::default()).unwrap();
        prop_assert!(symbolic.restricted_letters().is_none());
        let reference = per_letter_reference(&f, symbolic.aps());
        assert_same(&symbolic, &reference, &f.to_string());
    }

    /// A top-level conjunction is built by composition over the full alphabet and by
    /// progression over an explicit one: the same automaton, names included.
    #[test]
    fn the_composed_construction_equals_the_per_letter_one(
        f in (1usize..=4).prop_flat_map(|n| conjunction(co_safe(n)))
    ) {
        let symbolic = Dfa::from_formula(&f, &BuildOptions::default()).unwrap();
        let reference = per_letter_reference(&f, symbolic.aps());
        assert_same(&symbolic, &reference, &f.to_string());
    }
}

/// Up to n = 4 every state's obligation multiplies out within its naming budget; beyond,
/// the first states are named by the conjunction of their conjuncts' obligations.
#[test]
fn x_chains_equal_the_per_letter_construction() {
    for n in 1..=4 {
        let f = x_chain(n);
        let symbolic = Dfa::build(&f, &BuildOptions::default()).unwrap();
        assert_eq!(symbolic.n_states(), 3 * n + 2, "{f}");
        let reference = per_letter_reference(&ltl::parse(&f).unwrap(), symbolic.aps());
        assert_same(&symbolic, &reference, &f);
    }
    let f = x_chain(6);
    let dfa = Dfa::build(&f, &BuildOptions::default()).unwrap();
    assert_eq!(dfa.state_name(DfaState(0)), f, "the conjunction as written");
}

fn conj(n: usize) -> String {
    (1..=n).map(|i| format!("F p{i}")).collect::<Vec<_>>().join(" & ")
}

/// `a0 U a1 U … ` over four propositions `a(i mod 4)`, `n` operands.
fn until_chain(n: usize) -> String {
    (0..n).map(|i| format!("a{}", i % 4)).collect::<Vec<_>>().join(" U ")
}

/// `F(a0 & F(a1 & … F a(d-1 mod 4)))`, depth `d`.
fn nested_eventually(d: usize) -> String {
    let mut f = format!("a{}", (d - 1) % 4);
    for i in (0..d - 1).rev() {
        f = format!("a{} & F({f})", i % 4);
    }
    format!("F({f})")
}

#[test]
fn families_of_the_benchmark_equal_the_per_letter_construction() {
    for f in
        [conj(6), until_chain(13), until_chain(40), nested_eventually(9), nested_eventually(30)]
    {
        let parsed = ltl::parse(&f).unwrap();
        let symbolic = Dfa::build(&f, &BuildOptions::default()).unwrap();
        assert_same(&symbolic, &per_letter_reference(&parsed, symbolic.aps()), &f);
    }
}

#[test]
fn the_table_budget_is_checked_before_the_table_is_allocated() {
    // Over an explicit alphabet the table is dense: F p1 & … & F p8 over all 256 letters
    // has 256 states × 256 letters = 2^16 entries. A budget one entry short is refused
    // with the size it would need, before the row that passes it is allocated.
    let aps: Vec<String> = (1..=8).map(|i| format!("p{i}")).collect();
    let sets: Vec<Vec<String>> = (0..256u32)
        .map(|l| (0..8).filter(|&i| l >> i & 1 == 1).map(|i| aps[i].clone()).collect())
        .collect();
    let opts = |max_table_entries| BuildOptions {
        max_table_entries,
        alphabet: Some(sets.clone()),
        ..BuildOptions::default()
    };
    let err = Dfa::build(&conj(8), &opts((1 << 16) - 1)).unwrap_err();
    assert_eq!(
        err,
        LtlError::TooManyEntries {
            what: "the transition table of 256 states × 256 letters".to_string(),
            needed: 1 << 16,
            limit: (1 << 16) - 1,
        }
    );
    assert!(err.to_string().contains("--max-table-entries"), "{err}");
    assert!(err.to_string().contains("(256 KiB)"), "{err}");
    // Exactly the budget builds.
    assert_eq!(Dfa::build(&conj(8), &opts(1 << 16)).unwrap().n_states(), 256);
}

#[test]
fn over_the_full_alphabet_no_table_of_letters_is_stored() {
    // F p1 & … & F p12: its table would be 4096 states × 4096 letters = 2^24 entries; its
    // diagrams need far fewer, and the budget counts those.
    let opts = BuildOptions { max_table_entries: 1 << 21, ..BuildOptions::default() };
    let dfa = Dfa::build(&conj(12), &opts).unwrap();
    assert_eq!(dfa.n_states(), 4096);
    let all = dfa.letter_of(
        (1..=12).map(|i| format!("p{i}")).collect::<Vec<_>>().iter().map(String::as_str),
    );
    assert!(dfa.is_accepting(dfa.delta(dfa.initial(), all).unwrap()));
}

#[test]
fn the_state_budget_is_the_only_limit_on_states_and_says_how_to_raise_it() {
    // 2^14 states: the old hidden limit (2^26 entries / 2^14 letters = 4096 states)
    // refused it whatever max_states was. The state budget is counted on raw states.
    let f = conj(14);
    let opts = BuildOptions { max_states: (1 << 14) - 1, ..BuildOptions::default() };
    let err = Dfa::build(&f, &opts).unwrap_err();
    assert_eq!(err, LtlError::TooManyStates { limit: (1 << 14) - 1 });
    assert!(err.to_string().contains("--max-states"), "{err}");
    // With the states allowed it builds within the default entry budget: its table of
    // 2^28 entries (1 GiB), which stopped it before, is not stored.
    let opts = BuildOptions { max_states: 1 << 14, ..BuildOptions::default() };
    let dfa = Dfa::build(&f, &opts).unwrap();
    assert_eq!(dfa.n_states(), 1 << 14);
    let p7 = dfa.delta(dfa.initial(), dfa.letter_of(["p7"])).unwrap();
    assert!(!dfa.is_accepting(p7) && dfa.distance_to_accepting(p7) == Some(1));
    assert_ne!(p7, dfa.initial());
}

#[test]
fn the_symbolic_construction_counts_its_diagram_nodes_against_the_budget() {
    // Few states, a budget too small for the diagrams of F p1 & … & F p8 (the table of
    // 256 × 256 entries would fit in 2^16 + 1).
    let opts = BuildOptions { max_table_entries: 300, ..BuildOptions::default() };
    match Dfa::build(&conj(8), &opts).unwrap_err() {
        LtlError::TooManyEntries { what, needed, limit: 300 } => {
            assert!(what.contains("decision-diagram nodes"), "{what}");
            assert!(needed > 300);
        }
        e => panic!("{e}"),
    }
}

#[test]
fn chains_and_nestings_of_the_benchmark_build_within_a_budget_linear_in_their_length() {
    // The work of the symbolic construction is its decision-diagram nodes (each made by
    // one apply) and its states' names; both stay linear in the formula's length here,
    // where the per-letter construction's DNFs grew with length × states.
    for f in [until_chain(400), nested_eventually(300)] {
        let len = f.len();
        let opts = BuildOptions { max_table_entries: 8 * len, ..BuildOptions::default() };
        let dfa = Dfa::build(&f, &opts).unwrap_or_else(|e| panic!("{}: {e}", &f[..40]));
        assert!(dfa.n_states() > 300, "{}", dfa.n_states());
        for q in 0..dfa.n_states() as u32 {
            let name = dfa.state_name(DfaState(q));
            assert!(name.len() <= 256 + '…'.len_utf8(), "{} bytes", name.len());
        }
    }
}
