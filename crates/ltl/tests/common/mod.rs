//! Helpers shared by the integration tests: random co-safe formulas, an independent
//! evaluator of LTL on lasso words u·v^ω, running a DFA on a lasso, and DFA checks
//! (minimality, isomorphism).

#![allow(dead_code)]

use ltl::{Dfa, DfaState, Formula};
use proptest::prelude::*;

/// Propositions the random formulas draw from.
pub const POOL: [&str; 4] = ["a", "b", "c", "d"];

fn b(f: Formula) -> Box<Formula> {
    Box::new(f)
}

/// Random formulas over the first `n_aps` propositions of [`POOL`] that are co-safe after
/// negation normal form: negations only over propositions or over `G`/`R`/`W` (which then
/// become `F`/`U`/`M`), plus `&`, `|`, `->` with a propositional left side, `X`, `F`,
/// `U`, `M` and constants.
pub fn co_safe(n_aps: usize) -> impl Strategy<Value = Formula> {
    let leaf = prop_oneof![
        8 => (0..n_aps).prop_map(|i| Formula::Ap(POOL[i].to_string())),
        3 => (0..n_aps).prop_map(|i| Formula::Not(b(Formula::Ap(POOL[i].to_string())))),
        1 => Just(Formula::True),
        1 => Just(Formula::False),
    ];
    let prop_leaf = leaf.clone();
    leaf.prop_recursive(4, 24, 2, move |inner| {
        prop_oneof![
            3 => (inner.clone(), inner.clone()).prop_map(|(x, y)| Formula::And(b(x), b(y))),
            3 => (inner.clone(), inner.clone()).prop_map(|(x, y)| Formula::Or(b(x), b(y))),
            2 => inner.clone().prop_map(|x| Formula::Next(b(x))),
            3 => inner.clone().prop_map(|x| Formula::Finally(b(x))),
            3 => (inner.clone(), inner.clone()).prop_map(|(x, y)| Formula::Until(b(x), b(y))),
            1 => (inner.clone(), inner.clone()).prop_map(|(x, y)| Formula::StrongRelease(b(x), b(y))),
            1 => inner.clone().prop_map(|x| Formula::Not(b(Formula::Globally(b(Formula::Not(b(x))))))),
            1 => (inner.clone(), inner.clone()).prop_map(|(x, y)| Formula::Not(b(Formula::Release(
                b(Formula::Not(b(x))), b(Formula::Not(b(y))))))),
            1 => (prop_leaf.clone(), inner.clone()).prop_map(|(x, y)| Formula::Implies(b(x), b(y))),
        ]
    })
}

/// Conjunctions of 2 to 4 formulas drawn from `inner`: the shape that the construction
/// builds by composition (each conjunct's automaton, then their product).
pub fn conjunction(inner: impl Strategy<Value = Formula>) -> impl Strategy<Value = Formula> {
    proptest::collection::vec(inner, 2..=4)
        .prop_map(|fs| fs.into_iter().reduce(|x, y| Formula::And(b(x), b(y))).unwrap())
}

/// The X-chain `(X a | X X b) & (X³ a | X⁴ b) & …` of `n` conjuncts (conjunct k is
/// `X^(2k-1) a | X^(2k) b`): a minimal DFA of 3n + 2 states, progressed states of up to
/// 2^n cubes.
pub fn x_chain(n: usize) -> String {
    let x = |k: usize| "X ".repeat(k);
    (1..=n).map(|i| format!("({}a | {}b)", x(2 * i - 1), x(2 * i))).collect::<Vec<_>>().join(" & ")
}

/// A lasso word u·v^ω, each letter the set of propositions that hold.
#[derive(Clone, Debug)]
pub struct Lasso {
    /// The finite stem u.
    pub u: Vec<Vec<String>>,
    /// The loop v (non-empty).
    pub v: Vec<Vec<String>>,
}

impl Lasso {
    pub fn len(&self) -> usize {
        self.u.len() + self.v.len()
    }

    fn succ(&self, i: usize) -> usize {
        if i + 1 < self.len() { i + 1 } else { self.u.len() }
    }

    fn letter(&self, i: usize) -> &[String] {
        if i < self.u.len() { &self.u[i] } else { &self.v[i - self.u.len()] }
    }
}

/// A random letter over the first `n_aps` propositions of [`POOL`]: the names true in it.
pub fn letter(n_aps: usize) -> impl Strategy<Value = Vec<String>> + Clone {
    proptest::collection::vec(any::<bool>(), n_aps).prop_map(|bits| {
        bits.iter()
            .enumerate()
            .filter(|(_, b)| **b)
            .map(|(i, _)| POOL[i].to_string())
            .collect::<Vec<_>>()
    })
}

/// Random lassos over the first `n_aps` propositions of [`POOL`].
pub fn lasso(n_aps: usize) -> impl Strategy<Value = Lasso> {
    let letter = letter(n_aps);
    (proptest::collection::vec(letter.clone(), 0..6), proptest::collection::vec(letter, 1..5))
        .prop_map(|(u, v)| Lasso { u, v })
}

fn until(w: &Lasso, a: &[bool], b: &[bool]) -> Vec<bool> {
    // least fixed point of X = b | (a & X(next))
    let n = w.len();
    let mut x = vec![false; n];
    loop {
        let mut changed = false;
        for i in (0..n).rev() {
            let v = b[i] || (a[i] && x[w.succ(i)]);
            if v != x[i] {
                x[i] = v;
                changed = true;
            }
        }
        if !changed {
            return x;
        }
    }
}

fn release(w: &Lasso, a: &[bool], b: &[bool]) -> Vec<bool> {
    // greatest fixed point of X = b & (a | X(next))
    let n = w.len();
    let mut x = vec![true; n];
    loop {
        let mut changed = false;
        for i in (0..n).rev() {
            let v = b[i] && (a[i] || x[w.succ(i)]);
            if v != x[i] {
                x[i] = v;
                changed = true;
            }
        }
        if !changed {
            return x;
        }
    }
}

/// Truth value of `f` at every position of the lasso, by the fixed-point semantics of
/// U and R on the finite graph of positions (independent of progression).
pub fn eval(f: &Formula, w: &Lasso) -> Vec<bool> {
    let n = w.len();
    let map2 = |x: &Formula, y: &Formula, op: fn(bool, bool) -> bool| {
        let (a, b) = (eval(x, w), eval(y, w));
        (0..n).map(|i| op(a[i], b[i])).collect::<Vec<bool>>()
    };
    match f {
        Formula::True => vec![true; n],
        Formula::False => vec![false; n],
        Formula::Ap(p) => (0..n).map(|i| w.letter(i).contains(p)).collect(),
        Formula::Not(x) => eval(x, w).into_iter().map(|v| !v).collect(),
        Formula::And(x, y) => map2(x, y, |a, b| a && b),
        Formula::Or(x, y) => map2(x, y, |a, b| a || b),
        Formula::Xor(x, y) => map2(x, y, |a, b| a != b),
        Formula::Implies(x, y) => map2(x, y, |a, b| !a || b),
        Formula::Equiv(x, y) => map2(x, y, |a, b| a == b),
        Formula::Next(x) => {
            let a = eval(x, w);
            (0..n).map(|i| a[w.succ(i)]).collect()
        }
        Formula::Finally(x) => until(w, &vec![true; n], &eval(x, w)),
        Formula::Globally(x) => release(w, &vec![false; n], &eval(x, w)),
        Formula::Until(x, y) => until(w, &eval(x, w), &eval(y, w)),
        Formula::Release(x, y) => release(w, &eval(x, w), &eval(y, w)),
        Formula::WeakUntil(x, y) => {
            let u = until(w, &eval(x, w), &eval(y, w));
            let g = release(w, &vec![false; n], &eval(x, w));
            (0..n).map(|i| u[i] || g[i]).collect()
        }
        Formula::StrongRelease(x, y) => {
            let (a, b) = (eval(x, w), eval(y, w));
            let ab: Vec<bool> = (0..n).map(|i| a[i] && b[i]).collect();
            until(w, &b, &ab)
        }
    }
}

/// Whether u·v^ω satisfies `f` (at position 0).
pub fn satisfies(f: &Formula, w: &Lasso) -> bool {
    eval(f, w)[0]
}

/// Whether the DFA accepts some prefix of the lasso (accepting states are absorbing, so
/// running |u| + |v|·(|Q| + 1) letters decides it).
pub fn accepts_some_prefix(dfa: &Dfa, w: &Lasso) -> bool {
    let mut q = dfa.initial();
    let steps = w.u.len() + w.v.len() * (dfa.n_states() + 1);
    for i in 0..=steps {
        if dfa.is_accepting(q) {
            return true;
        }
        let pos = if i < w.u.len() { i } else { w.u.len() + (i - w.u.len()) % w.v.len() };
        let l = dfa.letter_of(w.letter(pos).iter().map(String::as_str));
        q = dfa.delta(q, l).expect("full alphabet");
    }
    false
}

/// A pair of distinct equivalent states, if any (BFS over pairs of states looking for a
/// word that one accepts and the other rejects).
pub fn equivalent_pair(dfa: &Dfa) -> Option<(usize, usize)> {
    let n = dfa.n_states();
    let m = dfa.n_letters();
    for p in 0..n {
        for q in p + 1..n {
            let mut seen = std::collections::HashSet::new();
            let mut stack = vec![(p, q)];
            let mut distinguished = false;
            while let Some((x, y)) = stack.pop() {
                if !seen.insert((x, y)) {
                    continue;
                }
                if dfa.is_accepting(DfaState(x as u32)) != dfa.is_accepting(DfaState(y as u32)) {
                    distinguished = true;
                    break;
                }
                for l in 0..m {
                    stack.push((
                        dfa.delta_idx(DfaState(x as u32), l).idx(),
                        dfa.delta_idx(DfaState(y as u32), l).idx(),
                    ));
                }
            }
            if !distinguished {
                return Some((p, q));
            }
        }
    }
    None
}

/// Whether two DFAs over the same APs are isomorphic (a bijection of states that maps
/// initial to initial, preserves acceptance and commutes with δ on every letter).
pub fn isomorphic(a: &Dfa, b: &Dfa) -> bool {
    if a.aps() != b.aps() || a.n_states() != b.n_states() || a.n_letters() != b.n_letters() {
        return false;
    }
    let n = a.n_states();
    let mut map = vec![usize::MAX; n];
    let mut inv = vec![usize::MAX; n];
    let mut stack = vec![(a.initial().idx(), b.initial().idx())];
    while let Some((x, y)) = stack.pop() {
        if map[x] == y && inv[y] == x {
            continue;
        }
        if map[x] != usize::MAX || inv[y] != usize::MAX {
            return false;
        }
        map[x] = y;
        inv[y] = x;
        if a.is_accepting(DfaState(x as u32)) != b.is_accepting(DfaState(y as u32)) {
            return false;
        }
        for l in 0..a.n_letters() {
            stack.push((
                a.delta_idx(DfaState(x as u32), l).idx(),
                b.delta_idx(DfaState(y as u32), l).idx(),
            ));
        }
    }
    map.iter().all(|&y| y != usize::MAX)
}
