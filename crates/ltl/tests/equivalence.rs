//! DFA/LTL equivalence: on random co-safe formulas and random lasso words, the DFA accepts
//! some prefix of u·v^ω exactly when u·v^ω satisfies the formula, satisfaction being
//! computed by the independent lasso evaluator of `common`.

mod common;

use common::{
    Lasso, accepts_some_prefix, co_safe, conjunction, equivalent_pair, lasso, satisfies, x_chain,
};
use ltl::{BuildOptions, Dfa, Formula};
use proptest::prelude::*;

fn case(n_aps: usize) -> impl Strategy<Value = (Formula, Vec<Lasso>)> {
    (co_safe(n_aps), proptest::collection::vec(lasso(n_aps), 8))
}

fn conjunction_case(n_aps: usize) -> impl Strategy<Value = (Formula, Vec<Lasso>)> {
    (conjunction(co_safe(n_aps)), proptest::collection::vec(lasso(n_aps), 8))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn dfa_accepts_a_prefix_iff_the_lasso_satisfies_the_formula(
        (f, words) in (2usize..=4).prop_flat_map(case)
    ) {
        let dfa = Dfa::from_formula(&f, &BuildOptions::default()).unwrap();
        for w in &words {
            prop_assert_eq!(accepts_some_prefix(&dfa, w), satisfies(&f, w), "{} on {:?}", f, w);
        }
        // The text route gives the same automaton.
        let from_text = Dfa::build(&f.to_string(), &BuildOptions::default()).unwrap();
        prop_assert_eq!(&from_text, &dfa);
    }

    #[test]
    fn built_dfas_have_no_two_equivalent_states(f in (2usize..=3).prop_flat_map(co_safe)) {
        let dfa = Dfa::from_formula(&f, &BuildOptions::default()).unwrap();
        prop_assert_eq!(equivalent_pair(&dfa), None, "{}", f);
        // at most one state cannot reach acceptance, and it is the trap
        let dead: Vec<usize> = (0..dfa.n_states())
            .filter(|&q| dfa.distance_to_accepting(ltl::DfaState(q as u32)).is_none())
            .collect();
        prop_assert!(dead.len() <= 1);
        prop_assert_eq!(dead.first().copied(), dfa.trap().map(|t| t.idx()));
    }

    #[test]
    fn conjunctions_accept_a_prefix_iff_the_lasso_satisfies_them(
        (f, words) in (2usize..=4).prop_flat_map(conjunction_case)
    ) {
        let dfa = Dfa::from_formula(&f, &BuildOptions::default()).unwrap();
        for w in &words {
            prop_assert_eq!(accepts_some_prefix(&dfa, w), satisfies(&f, w), "{} on {:?}", f, w);
        }
        prop_assert_eq!(equivalent_pair(&dfa), None, "{}", f);
    }

    #[test]
    fn x_chains_accept_a_prefix_iff_the_lasso_satisfies_them(
        n in 1usize..=7,
        words in proptest::collection::vec(lasso(2), 16),
    ) {
        let f = ltl::parse(&x_chain(n)).unwrap();
        let dfa = Dfa::from_formula(&f, &BuildOptions::default()).unwrap();
        prop_assert_eq!(dfa.n_states(), 3 * n + 2);
        for w in &words {
            prop_assert_eq!(accepts_some_prefix(&dfa, w), satisfies(&f, w), "{} on {:?}", f, w);
        }
    }
}
