//! Minimality: formulas known to be equivalent give isomorphic DFAs; built DFAs have no
//! two equivalent states.

mod common;

use common::{equivalent_pair, isomorphic};
use ltl::{BuildOptions, Dfa};

fn build(f: &str) -> Dfa {
    Dfa::build(f, &BuildOptions::default()).unwrap_or_else(|e| panic!("{}", e.render(f)))
}

const EQUIVALENT: &[(&str, &str)] = &[
    ("F a & F b", "F(a & F b) | F(b & F a)"),
    ("a U (b U c)", "(b U c) | (a & X(a U (b U c)))"),
    ("a U (b U c)", "(a U (b U c)) | (b U c)"),
    ("F F a", "F a"),
    ("X F a", "F X a"),
    ("!G !a", "F a"),
    ("a M b", "b U (a & b)"),
    ("a -> F b", "!a | F b"),
    ("F (a | b)", "F a | F b"),
    ("X (a & b)", "X a & X b"),
    ("!(!a R !b)", "a U b"),
    ("a & F a", "a"),
    ("a U b", "b | (a & X (a U b))"),
    ("(r | y) | ((!r U y) & (!y U g1) & (!y U g2))", "y | r | ((!r U y) & (!y U g2) & (!y U g1))"),
    ("F a | F !a", "a | !a"),
    ("a xor b", "(a & !b) | (!a & b)"),
    ("a <-> X b", "(a & X b) | (!a & X !b)"),
];

#[test]
fn equivalent_formulas_give_isomorphic_dfas() {
    for (f, g) in EQUIVALENT {
        let (a, b) = (build(f), build(g));
        assert!(isomorphic(&a, &b), "{f} vs {g}: {} vs {} states", a.n_states(), b.n_states());
    }
}

#[test]
fn inequivalent_formulas_give_non_isomorphic_dfas() {
    for (f, g) in [("F a & F b", "F (a & b)"), ("a U b", "b U a"), ("X a", "X X a")] {
        assert!(!isomorphic(&build(f), &build(g)), "{f} vs {g}");
    }
}

#[test]
fn known_formulas_have_no_two_equivalent_states() {
    for (f, g) in EQUIVALENT {
        for h in [f, g] {
            assert_eq!(equivalent_pair(&build(h)), None, "{h}");
        }
    }
}
