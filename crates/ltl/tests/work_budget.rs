//! The budget of work on the states' formulas (`ltl::STEPS_PER_STATE` steps per state of
//! `max_states`): formulas whose states are huge DNFs stop with `TooMuchWork` at a
//! deterministic point, over the full alphabet and over a restricted one, while the
//! formulas of the tests and benchmarks still build.

mod common;

use common::isomorphic;
use ltl::{BuildOptions, Dfa, LtlError, STEPS_PER_STATE};

/// `F(X a) & F(X X a) & … & F(X^n a)`: the language of `F X^n a` (n + 2 states), but
/// the progression's states are DNFs of up to 2^n cubes (issue 27: n = 19 ran past 60 s
/// before any budget was checked).
fn eventually_next(n: usize) -> String {
    (1..=n).map(|k| format!("F({}a)", "X ".repeat(k))).collect::<Vec<_>>().join(" & ")
}

/// `(X a | X X a) & (X³ a | X⁴ a) & …` with `n` factors: the initial state's DNF alone
/// has 2^n cubes.
fn product_of_choices(n: usize) -> String {
    (0..n)
        .map(|i| format!("({}a | {}a)", "X ".repeat(2 * i + 1), "X ".repeat(2 * i + 2)))
        .collect::<Vec<_>>()
        .join(" & ")
}

fn over(alphabet: bool, max_states: usize) -> BuildOptions {
    BuildOptions {
        max_states,
        alphabet: alphabet.then(|| vec![vec![], vec!["a".to_string()]]),
        ..BuildOptions::default()
    }
}

#[test]
fn formulas_of_huge_dnf_states_stop_at_the_work_budget_naming_it() {
    let default = BuildOptions::default().max_states;
    // (formula, restricted alphabet, max_states, the raw state being computed)
    // Over the full alphabet a top-level conjunction is built by composition (its
    // conjuncts' automata and their product), which these families no longer defeat
    // (below); under an `X` it is one obligation, progressed as a whole.
    let next = |f: String| format!("X({f})");
    let cases = [
        // The reproducer of issue 27, with the default budget: stopped while the initial
        // state's successor is made.
        (next(eventually_next(19)), false, default, 1),
        (eventually_next(19), true, default, 0),
        // Smaller budgets stop smaller cases of the family.
        (next(eventually_next(12)), false, 2_000, 2),
        (eventually_next(12), true, 2_000, 1),
        // Over the label sets fx8 has 38 raw states, fewer than the 1 000 allowed: the
        // work stops it, not the states.
        (eventually_next(8), true, 1_000, 22),
        // The initial state's own DNF, before any state is explored.
        (next(product_of_choices(30)), false, 2_000, 0),
        (product_of_choices(30), true, 2_000, 0),
    ];
    for (f, alphabet, max_states, state) in cases {
        let what = format!("{}… alphabet {alphabet}, max_states {max_states}", &f[..32]);
        let e = Dfa::build(&f, &over(alphabet, max_states)).unwrap_err();
        let steps = max_states as u64 * STEPS_PER_STATE;
        assert_eq!(e, LtlError::TooMuchWork { state, steps, limit: max_states }, "{what}");
        assert!(e.is_budget(), "{what}");
        let msg = e.to_string();
        for part in [
            format!("more than {steps} steps of work"),
            format!("max_states = {max_states}"),
            "`--max-states`".to_string(),
        ] {
            assert!(msg.contains(&part), "{what}: {msg} lacks {part}");
        }
        // Deterministic: the same point again (not repeated for the default budget's
        // second of work).
        if max_states < default {
            assert_eq!(Dfa::build(&f, &over(alphabet, max_states)).unwrap_err(), e, "{what}");
        }
    }
}

#[test]
fn formulas_of_the_family_within_the_budget_build_their_minimal_dfa() {
    for n in 1..=8 {
        let f = eventually_next(n);
        let plain = Dfa::build(&format!("F {}a", "X ".repeat(n)), &BuildOptions::default());
        let plain = plain.unwrap();
        for alphabet in [false, true] {
            let dfa = Dfa::build(&f, &over(alphabet, BuildOptions::default().max_states))
                .unwrap_or_else(|e| panic!("n = {n}, alphabet {alphabet}: {e}"));
            assert_eq!(dfa.n_states(), n + 2, "n = {n}, alphabet {alphabet}");
            if !alphabet {
                assert!(isomorphic(&dfa, &plain), "n = {n}: not the DFA of F X^n a");
            }
        }
    }
    // Raising max_states raises the work budget: fx8 over the label sets builds with
    // 2 000 states (and stops at 1 000, above).
    assert_eq!(Dfa::build(&eventually_next(8), &over(true, 2_000)).unwrap().n_states(), 10);
}

#[test]
fn the_formulas_of_the_tests_and_benchmarks_build_within_the_default_work_budget() {
    let conj = |n: usize| (1..=n).map(|i| format!("F p{i}")).collect::<Vec<_>>().join(" & ");
    let chain = |n: usize| (0..n).map(|i| format!("a{}", i % 4)).collect::<Vec<_>>().join(" U ");
    let nested = |d: usize| {
        let mut f = format!("a{}", (d - 1) % 4);
        for i in (0..d - 1).rev() {
            f = format!("a{} & F({f})", i % 4);
        }
        format!("F({f})")
    };
    // (formula, states of its minimal DFA)
    let cases = [
        ("(r | y) | ((!r U y) & (!y U g1) & (!y U g2))".to_string(), 7),
        (conj(10), 1 << 10),
        (chain(100), 77),
        (nested(100), 101),
        (format!("{}F a{}", "X (".repeat(300), ")".repeat(300)), 302),
    ];
    for (f, n) in cases {
        let dfa = Dfa::build(&f, &BuildOptions::default())
            .unwrap_or_else(|e| panic!("{}…: {e}", &f[..f.len().min(30)]));
        assert_eq!(dfa.n_states(), n, "{}…", &f[..f.len().min(30)]);
    }
}

#[test]
fn top_level_conjunctions_of_huge_dnf_states_build_by_composition() {
    // (formula, states of its minimal DFA): `F X^19 a`'s 21, and 3n + 2 for the choices
    // (the trap, and the three states of each factor).
    let cases =
        [(eventually_next(19), 21), (eventually_next(12), 14), (product_of_choices(30), 92)];
    for (f, n) in cases {
        let dfa =
            Dfa::build(&f, &over(false, 2_000)).unwrap_or_else(|e| panic!("{}…: {e}", &f[..30]));
        assert_eq!(dfa.n_states(), n, "{}…", &f[..30]);
    }
    let plain = Dfa::build(&format!("F {}a", "X ".repeat(19)), &BuildOptions::default()).unwrap();
    let dfa = Dfa::build(&eventually_next(19), &BuildOptions::default()).unwrap();
    assert!(isomorphic(&dfa, &plain), "not the DFA of F X^19 a");
}
