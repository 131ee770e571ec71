//! The parser and the builder never panic: arbitrary strings, mutations of valid formulas
//! and deep nesting give `Ok` or `Err`.

mod common;

use common::isomorphic;
use ltl::{BuildOptions, Dfa, LtlError, parse};
use proptest::prelude::*;

fn small() -> BuildOptions {
    BuildOptions { max_states: 500, max_table_entries: 1 << 20, ..BuildOptions::default() }
}

const VALID: &[&str] = &[
    "(r | y) | ((!r U y) & (!y U g1) & (!y U g2))",
    "F a & F b & X (c U d)",
    "a M (b -> X c) | \"q r\" U !d",
    "X X X p",
];

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn arbitrary_strings_never_panic(s in any::<String>()) {
        let _ = parse(&s);
        let _ = Dfa::build(&s, &small());
    }

    #[test]
    fn formula_like_strings_never_panic(s in "[abcFGXURWM!&|()<>\\[\\]x^=10 \"-]{0,40}") {
        let _ = Dfa::build(&s, &small()).map_err(|e| e.render(&s));
    }

    #[test]
    fn mutations_of_valid_formulas_never_panic(
        which in 0..VALID.len(),
        edits in proptest::collection::vec((any::<prop::sample::Index>(), 0..3u8, "[ab()!&|UXF\"-]"), 1..4),
    ) {
        let mut s: Vec<char> = VALID[which].chars().collect();
        for (at, kind, text) in edits {
            let i = at.index(s.len() + 1);
            let c = text.chars().next().unwrap_or('a');
            match kind {
                0 => s.insert(i, c),
                1 if i < s.len() => { s.remove(i); }
                _ if i < s.len() => s[i] = c,
                _ => s.push(c),
            }
        }
        let s: String = s.into_iter().collect();
        if let Err(e) = Dfa::build(&s, &small()) {
            let _ = e.render(&s);
        }
    }
}

#[test]
fn ten_thousand_nested_parentheses_are_an_error() {
    let s = format!("{}a{}", "(".repeat(10_000), ")".repeat(10_000));
    assert!(matches!(parse(&s), Err(LtlError::TooDeep { .. })));
    assert!(matches!(Dfa::build(&s, &small()), Err(LtlError::TooDeep { .. })));
    let s = format!("{}a", "!".repeat(10_000));
    assert!(matches!(parse(&s), Err(LtlError::TooDeep { .. })));
    // Nesting through an associative operator's explicit parentheses is still nesting.
    let s = format!("{}a{}", "a & (".repeat(2_000), ")".repeat(2_000));
    assert!(matches!(parse(&s), Err(LtlError::TooDeep { .. })));
    let s = vec!["a"; 10_000].join(" U ");
    assert!(matches!(parse(&s), Err(LtlError::TooDeep { .. })));
}

/// Depth counts nesting, not length: a long run of one associative operator (`&`, `|`,
/// `^`) is a balanced tree, and its DFA is that of the formula it means.
#[test]
fn long_flat_runs_of_an_associative_operator_are_not_too_deep() {
    for (op, n) in [(" & ", 10_000), (" | ", 1_000), (" ^ ", 1_001)] {
        let s = vec!["a"; n].join(op);
        let f = parse(&s).unwrap_or_else(|e| panic!("{op:?} × {n}: {e}"));
        assert!(f.to_string().len() >= s.len(), "{op:?}");
    }
    let opts = BuildOptions::default();
    let run = |op: &str, n: usize| Dfa::build(&vec!["a"; n].join(op), &opts).unwrap();
    let a = Dfa::build("a", &opts).unwrap();
    assert!(isomorphic(&run(" & ", 1_000), &a));
    assert!(isomorphic(&run(" | ", 1_000), &a));
    // a ^ a ^ … is a for an odd count and false for an even one.
    assert!(isomorphic(&run(" ^ ", 1_001), &a));
    let never = Dfa::build("a & !a", &opts).unwrap();
    assert!(isomorphic(&run(" ^ ", 1_000), &never));
    // Distinct propositions inside a formula: the run means the same as its nested form.
    let props: Vec<String> = (0..12).map(|i| format!("p{i}")).collect();
    let flat = format!("F ({}) | X q", props.join(" & "));
    let nested = props.iter().rev().fold(String::new(), |acc, p| {
        if acc.is_empty() { p.clone() } else { format!("{p} & ({acc})") }
    });
    let nested = format!("F ({nested}) | X q");
    let (f, g) = (Dfa::build(&flat, &opts).unwrap(), Dfa::build(&nested, &opts).unwrap());
    assert!(isomorphic(&f, &g), "{flat} vs {nested}");
}

#[test]
fn nesting_below_the_limit_builds() {
    let depth = 300;
    let s = format!("{}F a{}", "X (".repeat(depth), ")".repeat(depth));
    let dfa = Dfa::build(&s, &BuildOptions::default()).unwrap();
    assert_eq!(dfa.n_states(), depth + 2);
    let s = format!("{}a{}", "(".repeat(900), ")".repeat(900));
    assert!(parse(&s).is_ok());
}

#[test]
fn the_state_limit_is_an_error() {
    let f = (1..=10).map(|i| format!("F p{i}")).collect::<Vec<_>>().join(" & ");
    let err = Dfa::build(&f, &small()).unwrap_err();
    assert_eq!(err, LtlError::TooManyStates { limit: 500 });
    // 2^21 letters: no row of them is stored (the transitions are diagrams), so a budget
    // of 2^20 entries builds its three states.
    let many = (0..21).map(|i| format!("p{i}")).collect::<Vec<_>>().join(" | ");
    assert_eq!(Dfa::build(&many, &small()).map(|d| d.n_states()), Ok(3));
    let many = (0..65).map(|i| format!("p{i}")).collect::<Vec<_>>().join(" | ");
    assert!(matches!(Dfa::build(&many, &small()), Err(LtlError::TooManyAps { .. })));
}

/// One state's successors can be 2^|AP| (`(F p0 & … & F p19) | q` from its initial
/// state): the successor formulas count against the state budget (4 KiB per state) while
/// that state's diagram is built, not only once its successors are states (the fuzzer
/// found this: 2^20 successor formulas and 370 MB before the budget of 2 000 states was
/// checked; 2^24 would have been gigabytes). The bare conjunction is built by
/// composition, whose product counts each pair of states as it is met.
#[test]
fn a_state_with_too_many_successors_stops_at_the_entry_budget() {
    let f = (0..20).map(|i| format!("F p{i}")).collect::<Vec<_>>().join(" & ");
    let e = Dfa::build(&format!("({f}) | q"), &small()).unwrap_err();
    assert!(matches!(&e, LtlError::TooManySuccessors { state: 0, limit: 500 }), "{e}");
    assert!(e.to_string().contains("--max-states"), "{e}");
    assert!(e.is_budget());
    assert_eq!(Dfa::build(&f, &small()).unwrap_err(), LtlError::TooManyStates { limit: 500 });
}

#[test]
fn formulas_just_below_the_depth_limit_build_on_a_test_thread() {
    let n = ltl::MAX_DEPTH - 10;
    let cases = [
        format!("{}F a{}", "(".repeat(n), ")".repeat(n)),
        format!("{}a", "!".repeat(n)),
        format!("{}a", "F ".repeat(n)),
        vec!["a"; n / 2].join(" & "),
        vec!["a"; n / 2].join(" U "),
        format!("{}G a", "X ".repeat(n - 2)),
    ];
    for s in &cases {
        match Dfa::build(s, &BuildOptions::default()) {
            Ok(d) => assert!(d.n_states() >= 1),
            Err(e) => assert!(matches!(e, LtlError::NotCoSafe { .. }), "{e}"),
        }
        let f = parse(s).unwrap();
        assert_eq!(parse(&f.to_string()).unwrap(), f);
    }
}
