//! LTLf ([`Semantics::Finite`]) against its definition: a direct evaluator of LTLf on
//! finite non-empty traces (De Giacomo and Vardi 2013, by the positions of the trace,
//! independent of progression) decides every random trace the DFA reads; the DFAs are
//! minimal (no two equivalent states, and no state the initial one could be merged with);
//! on X-free co-safe formulas a finite trace is accepted exactly when its last letter
//! repeated forever is (and `X` is where they part); and known automata.

mod common;

use common::{POOL, co_safe, conjunction, equivalent_pair, isomorphic, letter, x_chain};
use ltl::{BuildOptions, Dfa, DfaState, Formula, LtlError, Semantics};
use proptest::prelude::*;

/// A finite trace: each letter the set of propositions that hold.
type Trace = Vec<Vec<String>>;

fn b(f: Formula) -> Box<Formula> {
    Box::new(f)
}

/// `WX x`, as the parser reads it.
fn wx(x: Formula) -> Formula {
    Formula::Not(b(Formula::Next(b(Formula::Not(b(x))))))
}

/// Random formulas over the first `n_aps` propositions of [`POOL`] with every operator:
/// `!`, `&`, `|`, `->`, `<->`, `X`, `WX`, `F`, `G`, `U`, `R`, `W`, `M`, constants.
fn any_formula(n_aps: usize) -> impl Strategy<Value = Formula> {
    let leaf = prop_oneof![
        8 => (0..n_aps).prop_map(|i| Formula::Ap(POOL[i].to_string())),
        1 => Just(Formula::True),
        1 => Just(Formula::False),
    ];
    leaf.prop_recursive(4, 24, 2, |inner| {
        let two = || (inner.clone(), inner.clone());
        prop_oneof![
            3 => inner.clone().prop_map(|x| Formula::Not(b(x))),
            3 => two().prop_map(|(x, y)| Formula::And(b(x), b(y))),
            3 => two().prop_map(|(x, y)| Formula::Or(b(x), b(y))),
            1 => two().prop_map(|(x, y)| Formula::Implies(b(x), b(y))),
            1 => two().prop_map(|(x, y)| Formula::Equiv(b(x), b(y))),
            2 => inner.clone().prop_map(|x| Formula::Next(b(x))),
            2 => inner.clone().prop_map(wx),
            2 => inner.clone().prop_map(|x| Formula::Finally(b(x))),
            2 => inner.clone().prop_map(|x| Formula::Globally(b(x))),
            2 => two().prop_map(|(x, y)| Formula::Until(b(x), b(y))),
            2 => two().prop_map(|(x, y)| Formula::Release(b(x), b(y))),
            1 => two().prop_map(|(x, y)| Formula::WeakUntil(b(x), b(y))),
            1 => two().prop_map(|(x, y)| Formula::StrongRelease(b(x), b(y))),
        ]
    })
}

/// Random non-empty traces of up to 8 letters over the first `n_aps` propositions.
fn trace(n_aps: usize) -> impl Strategy<Value = Trace> {
    proptest::collection::vec(letter(n_aps), 1..9)
}

/// Whether the trace `w` satisfies `f` at position `i` (`i < w.len()`), by the
/// definition of LTLf: `X` needs position i + 1, `U`, `F` a witness before the end, `G`,
/// `R`, `W` quantify over the positions that exist.
fn holds(f: &Formula, w: &Trace, i: usize) -> bool {
    let n = w.len();
    let at = |g: &Formula, j: usize| holds(g, w, j);
    match f {
        Formula::True => true,
        Formula::False => false,
        Formula::Ap(p) => w[i].contains(p),
        Formula::Not(x) => !at(x, i),
        Formula::And(x, y) => at(x, i) && at(y, i),
        Formula::Or(x, y) => at(x, i) || at(y, i),
        Formula::Xor(x, y) => at(x, i) != at(y, i),
        Formula::Implies(x, y) => !at(x, i) || at(y, i),
        Formula::Equiv(x, y) => at(x, i) == at(y, i),
        Formula::Next(x) => i + 1 < n && at(x, i + 1),
        Formula::Finally(x) => (i..n).any(|j| at(x, j)),
        Formula::Globally(x) => (i..n).all(|j| at(x, j)),
        Formula::Until(x, y) => (i..n).any(|j| at(y, j) && (i..j).all(|k| at(x, k))),
        Formula::Release(x, y) => (i..n).all(|j| at(y, j) || (i..j).any(|k| at(x, k))),
        Formula::WeakUntil(x, y) => {
            (i..n).any(|j| at(y, j) && (i..j).all(|k| at(x, k))) || (i..n).all(|j| at(x, j))
        }
        Formula::StrongRelease(x, y) => {
            (i..n).any(|j| at(x, j) && at(y, j) && (i..j).all(|k| at(y, k)))
        }
    }
}

/// The state the DFA is in after reading all of `w` from its initial state.
fn run(dfa: &Dfa, w: &[Vec<String>]) -> DfaState {
    w.iter().fold(dfa.initial(), |q, l| {
        dfa.delta(q, dfa.letter_of(l.iter().map(String::as_str))).expect("a letter of the DFA")
    })
}

fn finite(f: &Formula) -> Dfa {
    Dfa::from_formula_as(f, Semantics::Finite, &BuildOptions::default())
        .unwrap_or_else(|e| panic!("{f}: {e}"))
}

fn build(f: &str) -> Dfa {
    Dfa::build_as(f, Semantics::Finite, &BuildOptions::default())
        .unwrap_or_else(|e| panic!("{}", e.render(f)))
}

/// Whether the co-safe DFA accepts w·last(w)^ω: some prefix is good, so, accepting states
/// being absorbing, the run accepts once `w` is read and `last(w)` looped on until a
/// state repeats.
fn co_safe_accepts_with_last_repeated(dfa: &Dfa, w: &Trace) -> bool {
    let mut q = run(dfa, w);
    let last = dfa.letter_of(w[w.len() - 1].iter().map(String::as_str));
    let mut seen = vec![q];
    loop {
        q = dfa.delta(q, last).expect("full alphabet");
        if seen.contains(&q) {
            return dfa.is_accepting(q);
        }
        seen.push(q);
    }
}

/// `f` with every `X` dropped (`X x` becomes `x`).
fn without_next(f: &Formula) -> Formula {
    let u = |x: &Formula| b(without_next(x));
    match f {
        Formula::True | Formula::False | Formula::Ap(_) => f.clone(),
        Formula::Next(x) => without_next(x),
        Formula::Not(x) => Formula::Not(u(x)),
        Formula::Finally(x) => Formula::Finally(u(x)),
        Formula::Globally(x) => Formula::Globally(u(x)),
        Formula::And(x, y) => Formula::And(u(x), u(y)),
        Formula::Or(x, y) => Formula::Or(u(x), u(y)),
        Formula::Xor(x, y) => Formula::Xor(u(x), u(y)),
        Formula::Implies(x, y) => Formula::Implies(u(x), u(y)),
        Formula::Equiv(x, y) => Formula::Equiv(u(x), u(y)),
        Formula::Until(x, y) => Formula::Until(u(x), u(y)),
        Formula::Release(x, y) => Formula::Release(u(x), u(y)),
        Formula::WeakUntil(x, y) => Formula::WeakUntil(u(x), u(y)),
        Formula::StrongRelease(x, y) => Formula::StrongRelease(u(x), u(y)),
    }
}

/// A state other than the initial one with the same successors on every letter, which
/// the initial state could be merged with when nothing leads back to it.
fn initial_mergeable(dfa: &Dfa) -> Option<usize> {
    let q0 = dfa.initial();
    let m = dfa.n_letters();
    let n = dfa.n_states();
    let reentered = (0..n).any(|q| (0..m).any(|l| dfa.delta_idx(DfaState(q as u32), l) == q0));
    if reentered {
        return None;
    }
    (0..n)
        .filter(|&q| q != q0.idx())
        .find(|&q| (0..m).all(|l| dfa.delta_idx(DfaState(q as u32), l) == dfa.delta_idx(q0, l)))
}

fn case(n_aps: usize) -> impl Strategy<Value = (Formula, Vec<Trace>)> {
    (any_formula(n_aps), proptest::collection::vec(trace(n_aps), 16))
}

fn conjunction_case(n_aps: usize) -> impl Strategy<Value = (Formula, Vec<Trace>)> {
    (conjunction(any_formula(n_aps)), proptest::collection::vec(trace(n_aps), 16))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn the_finite_dfa_accepts_exactly_the_traces_that_satisfy_the_formula(
        (f, traces) in (2usize..=3).prop_flat_map(case)
    ) {
        let dfa = finite(&f);
        prop_assert_eq!(dfa.semantics(), Semantics::Finite);
        for w in &traces {
            prop_assert_eq!(dfa.is_accepting(run(&dfa, w)), holds(&f, w, 0), "{} on {:?}", f, w);
        }
        // The text route (which reads `!X !x` back) gives the same automaton.
        let text = f.to_string();
        prop_assert_eq!(&build(&text), &dfa, "{}", text);
    }

    #[test]
    fn finite_dfas_of_conjunctions_accept_exactly_the_traces_that_satisfy_them(
        (f, traces) in (2usize..=3).prop_flat_map(conjunction_case)
    ) {
        let dfa = finite(&f);
        for w in &traces {
            prop_assert_eq!(dfa.is_accepting(run(&dfa, w)), holds(&f, w, 0), "{} on {:?}", f, w);
        }
        prop_assert_eq!(equivalent_pair(&dfa), None, "{}", f);
        prop_assert_eq!(initial_mergeable(&dfa), None, "{}", f);
        // The per-letter construction (progression of the whole conjunction) agrees,
        // names included.
        let aps = dfa.aps();
        let sets: Vec<Vec<String>> = (0..1u64 << aps.len())
            .map(|l| (0..aps.len()).filter(|&i| l >> i & 1 == 1).map(|i| aps[i].clone()).collect())
            .collect();
        let opts = BuildOptions { alphabet: Some(sets), ..BuildOptions::default() };
        let per_letter = Dfa::from_formula_as(&f, Semantics::Finite, &opts).unwrap();
        prop_assert!(isomorphic(&dfa, &per_letter), "{}", f);
        for q in (0..dfa.n_states() as u32).map(DfaState) {
            prop_assert_eq!(dfa.state_name(q), per_letter.state_name(q), "{}", f);
        }
    }

    #[test]
    fn finite_x_chains_accept_exactly_the_traces_that_satisfy_them(
        n in 1usize..=6,
        traces in proptest::collection::vec(proptest::collection::vec(letter(2), 1..16), 16),
    ) {
        let f = ltl::parse(&x_chain(n)).unwrap();
        let dfa = finite(&f);
        for w in &traces {
            prop_assert_eq!(dfa.is_accepting(run(&dfa, w)), holds(&f, w, 0), "{} on {:?}", f, w);
        }
    }

    #[test]
    fn finite_dfas_are_minimal(f in (2usize..=3).prop_flat_map(any_formula)) {
        let dfa = finite(&f);
        prop_assert_eq!(equivalent_pair(&dfa), None, "{}", f);
        prop_assert_eq!(initial_mergeable(&dfa), None, "{}", f);
        let dead: Vec<usize> = (0..dfa.n_states())
            .filter(|&q| dfa.distance_to_accepting(DfaState(q as u32)).is_none())
            .collect();
        prop_assert!(dead.len() <= 1, "{}", f);
        prop_assert_eq!(dead.first().copied(), dfa.trap().map(|t| t.idx()));
    }

    #[test]
    fn without_x_finite_acceptance_is_co_safe_acceptance_with_the_last_letter_repeated(
        (f, traces) in (2usize..=3).prop_flat_map(|n| {
            (co_safe(n), proptest::collection::vec(trace(n), 16))
        })
    ) {
        let f = without_next(&f);
        let co = Dfa::from_formula(&f, &BuildOptions::default()).unwrap();
        let fin = finite(&f);
        for w in &traces {
            prop_assert_eq!(
                fin.is_accepting(run(&fin, w)),
                co_safe_accepts_with_last_repeated(&co, w),
                "{} on {:?}", f, w
            );
        }
    }

    #[test]
    fn the_per_letter_construction_equals_the_symbolic_one_on_finite_traces(
        f in (1usize..=3).prop_flat_map(any_formula)
    ) {
        let symbolic = finite(&f);
        let aps = symbolic.aps();
        let sets: Vec<Vec<String>> = (0..1u64 << aps.len())
            .map(|l| (0..aps.len()).filter(|&i| l >> i & 1 == 1).map(|i| aps[i].clone()).collect())
            .collect();
        let opts = BuildOptions { alphabet: Some(sets), ..BuildOptions::default() };
        let per_letter = Dfa::from_formula_as(&f, Semantics::Finite, &opts).unwrap();
        prop_assert!(isomorphic(&symbolic, &per_letter), "{}", f);
        for q in (0..symbolic.n_states() as u32).map(DfaState) {
            prop_assert_eq!(symbolic.state_name(q), per_letter.state_name(q));
        }
    }
}

#[test]
fn x_at_the_end_of_an_episode_is_where_finite_and_co_safe_part() {
    // `F (a & X a)` on the trace `a`: no next position on a finite trace, but `a a a …`
    // satisfies it.
    let w: Trace = vec![vec!["a".to_string()]];
    let f = ltl::parse("F (a & X a)").unwrap();
    let co = Dfa::from_formula(&f, &BuildOptions::default()).unwrap();
    assert!(co_safe_accepts_with_last_repeated(&co, &w));
    let fin = finite(&f);
    assert!(!fin.is_accepting(run(&fin, &w)));
    assert!(!holds(&f, &w, 0));
    // With `WX` the trace ends where it may: `F (a & WX a)` holds on it.
    let g = build("F (a & WX a)");
    assert!(g.is_accepting(run(&g, &w)));
}

/// (formula, states of its minimal finite-trace DFA).
const KNOWN: &[(&str, usize)] = &[
    ("true", 1),
    ("false", 1),
    ("a", 3),
    ("F a", 2),
    ("G a", 2),
    ("G F a", 2),    // the last letter has a
    ("X true", 3),   // at least two letters
    ("WX false", 3), // exactly one letter
    ("a U b", 3),
    ("a R b", 3),
    ("a W b", 3),
    ("G (a -> X b)", 3),
    ("F a & F b", 4),
];

#[test]
fn known_formulas_have_known_finite_dfas() {
    for &(f, n) in KNOWN {
        let dfa = build(f);
        assert_eq!(dfa.n_states(), n, "{f}: {:?}", dfa.to_json());
        assert_eq!(equivalent_pair(&dfa), None, "{f}");
    }
}

#[test]
fn accepting_states_need_not_be_absorbing() {
    // G a: accepting while a holds, the trap once it does not.
    let dfa = build("G a");
    let q = run(&dfa, &[vec!["a".to_string()]]);
    assert!(dfa.is_accepting(q));
    let t = dfa.delta(q, dfa.letter_of([])).unwrap();
    assert!(!dfa.is_accepting(t) && dfa.is_trap(t));
    assert_eq!(dfa.state_name(q), "G a");
}

#[test]
fn co_safe_mode_still_refuses_g_and_finite_mode_reads_it() {
    let err = Dfa::build("G a", &BuildOptions::default()).unwrap_err();
    assert!(matches!(err, LtlError::NotCoSafe { .. }), "{err:?}");
    assert_eq!(build("G a").semantics(), Semantics::Finite);
    assert_eq!(Dfa::build("F a", &BuildOptions::default()).unwrap().semantics(), Semantics::CoSafe);
}

#[test]
fn wx_is_weak_next_and_x_of_true_is_not_true_on_finite_traces() {
    assert_eq!(ltl::parse("WX a").unwrap(), ltl::parse("!X !a").unwrap());
    // On infinite words WX is X, and X true is true.
    let opts = BuildOptions::default();
    assert_eq!(Dfa::build("WX a", &opts).unwrap(), Dfa::build("X a", &opts).unwrap());
    assert_eq!(Dfa::build("X true", &opts).unwrap().n_states(), 1);
    // A proposition named WX is quoted.
    assert_eq!(ltl::parse("\"WX\" & a").unwrap().to_string(), "\"WX\" & a");
    let last = build("WX false");
    let one = [vec![]];
    assert!(last.is_accepting(run(&last, &one)));
    assert!(!last.is_accepting(run(&last, &[vec![], vec![]])));
}

#[test]
fn the_budget_applies_to_finite_traces_too() {
    let opts = BuildOptions { max_states: 3, ..BuildOptions::default() };
    let err = Dfa::build_as("F a & F b & G c", Semantics::Finite, &opts).unwrap_err();
    assert!(err.is_budget(), "{err:?}");
    assert!(matches!(err, LtlError::TooManyStates { limit: 3 }), "{err:?}");
}

#[test]
fn exports_say_the_semantics() {
    let dfa = build("G a");
    assert_eq!(dfa.to_json()["semantics"], "ltlf");
    let hoa = dfa.to_hoa();
    assert!(hoa.contains("ltl-irl-semantics: ltlf\n"), "{hoa}");
    assert!(!hoa.contains("terminal"), "{hoa}");
    assert!(dfa.to_dot().contains("finite traces (LTLf)"));
    let co = Dfa::build("F a", &BuildOptions::default()).unwrap();
    assert!(co.to_json().get("semantics").is_none());
    assert!(!co.to_hoa().contains("ltl-irl-semantics"));
}
