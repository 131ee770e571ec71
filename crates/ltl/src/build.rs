//! From a formula to its minimal complete DFA: simplification and negation normal form
//! over hash-consed subformulas, the syntactic co-safety check, Bacchus–Kabanza
//! progression over canonical DNF states, the acceptance attractor, and Moore
//! minimisation.
//!
//! A state of the raw automaton is the obligation still to meet, a monotone Boolean
//! function of *atoms* (literals and the temporal subformulas `X φ`, `F φ`, `φ U ψ`,
//! `φ M ψ`), kept as its minimal DNF: a sorted antichain of sorted sets of atom ids. The
//! empty DNF is `false` (the trap), the DNF with one empty cube is `true` (accepting).
//!
//! Progression of an atom under a letter only depends on the propositions the atom reads
//! *now* (its "now-support"); successors of a state are computed once per valuation of
//! the state's support and copied to every letter that agrees on it, which is what keeps
//! `F p1 & … & F p10` (1024 states × 1024 letters) fast.
//!
//! ## Reference
//! F. Bacchus and F. Kabanza, "Using temporal logics to express search control knowledge
//! for planning", Artificial Intelligence 116 (2000): the progression rules.

use crate::dfa::{BuildOptions, Dfa, Letter};
use crate::error::LtlError;
use crate::formula::write_ap;
use crate::hash::{FxMap, predecessors};
use crate::parse::{Kind, Spanned};
use std::collections::{BTreeSet, VecDeque};
use std::ops::Range;

/// Most APs for which the full alphabet 2^AP is built.
pub const MAX_FULL_ALPHABET_APS: usize = 20;
/// Most entries of a transition table (states × letters).
const MAX_TABLE_ENTRIES: usize = 1 << 26;

type Id = u32;
const TRUE: Id = 0;
const FALSE: Id = 1;

#[derive(Clone, Debug, PartialEq, Eq, Hash)]
enum Node {
    True,
    False,
    Lit(u32, bool),
    And(Vec<Id>),
    Or(Vec<Id>),
    X(Id),
    F(Id),
    G(Id),
    U(Id, Id),
    R(Id, Id),
    W(Id, Id),
    M(Id, Id),
}

/// Hash-consed subformulas in negation normal form.
struct Arena {
    aps: Vec<String>,
    nodes: Vec<Node>,
    index: FxMap<Node, Id>,
    spans: Vec<Option<Range<usize>>>,
}

impl Arena {
    fn new(aps: Vec<String>) -> Arena {
        let mut a = Arena { aps, nodes: Vec::new(), index: FxMap::default(), spans: Vec::new() };
        a.mk(Node::True, None);
        a.mk(Node::False, None);
        a
    }

    fn mk(&mut self, n: Node, span: Option<Range<usize>>) -> Id {
        if let Some(&id) = self.index.get(&n) {
            return id;
        }
        let id = self.nodes.len() as Id;
        self.nodes.push(n.clone());
        self.index.insert(n, id);
        self.spans.push(span);
        id
    }

    fn lit_neg(&self, id: Id) -> Option<Id> {
        match self.nodes[id as usize] {
            Node::Lit(p, pos) => self.index.get(&Node::Lit(p, !pos)).copied(),
            _ => None,
        }
    }

    /// Conjunction (`is_and`) or disjunction with constant propagation, flattening,
    /// sorting, deduplication and complementary literals.
    fn junction(&mut self, is_and: bool, kids: Vec<Id>, span: Option<Range<usize>>) -> Id {
        let (unit, zero) = if is_and { (TRUE, FALSE) } else { (FALSE, TRUE) };
        let mut flat = Vec::new();
        for k in kids {
            match &self.nodes[k as usize] {
                Node::And(ks) if is_and => flat.extend_from_slice(ks),
                Node::Or(ks) if !is_and => flat.extend_from_slice(ks),
                _ => flat.push(k),
            }
        }
        if flat.contains(&zero) {
            return zero;
        }
        flat.retain(|&k| k != unit);
        flat.sort_unstable();
        flat.dedup();
        for &k in &flat {
            if let Some(n) = self.lit_neg(k) {
                if flat.binary_search(&n).is_ok() {
                    return zero;
                }
            }
        }
        match flat.len() {
            0 => unit,
            1 => flat[0],
            _ => self.mk(if is_and { Node::And(flat) } else { Node::Or(flat) }, span),
        }
    }

    fn and2(&mut self, a: Id, b: Id, s: Option<Range<usize>>) -> Id {
        self.junction(true, vec![a, b], s)
    }

    fn or2(&mut self, a: Id, b: Id, s: Option<Range<usize>>) -> Id {
        self.junction(false, vec![a, b], s)
    }

    fn x(&mut self, a: Id, s: Option<Range<usize>>) -> Id {
        match a {
            TRUE | FALSE => a,
            _ => self.mk(Node::X(a), s),
        }
    }

    fn f(&mut self, a: Id, s: Option<Range<usize>>) -> Id {
        match (a, &self.nodes[a as usize]) {
            (TRUE | FALSE, _) | (_, Node::F(_)) => a,
            _ => self.mk(Node::F(a), s),
        }
    }

    fn g(&mut self, a: Id, s: Option<Range<usize>>) -> Id {
        match (a, &self.nodes[a as usize]) {
            (TRUE | FALSE, _) | (_, Node::G(_)) => a,
            _ => self.mk(Node::G(a), s),
        }
    }

    fn u(&mut self, a: Id, b: Id, s: Option<Range<usize>>) -> Id {
        if b == TRUE || b == FALSE || a == FALSE || a == b {
            b
        } else if a == TRUE {
            self.f(b, s)
        } else {
            self.mk(Node::U(a, b), s)
        }
    }

    fn r(&mut self, a: Id, b: Id, s: Option<Range<usize>>) -> Id {
        if b == TRUE || b == FALSE || a == TRUE || a == b {
            b
        } else if a == FALSE {
            self.g(b, s)
        } else {
            self.mk(Node::R(a, b), s)
        }
    }

    fn w(&mut self, a: Id, b: Id, s: Option<Range<usize>>) -> Id {
        if b == TRUE || a == TRUE {
            TRUE
        } else if a == FALSE || a == b {
            b
        } else if b == FALSE {
            self.g(a, s)
        } else {
            self.mk(Node::W(a, b), s)
        }
    }

    fn m(&mut self, a: Id, b: Id, s: Option<Range<usize>>) -> Id {
        if a == FALSE || b == FALSE {
            FALSE
        } else if a == TRUE || a == b {
            b
        } else if b == TRUE {
            self.f(a, s)
        } else {
            self.mk(Node::M(a, b), s)
        }
    }

    /// Writes a subformula in Spot syntax (parenthesising every compound operand).
    fn write(&self, id: Id, out: &mut String) {
        let sub = |me: &Arena, k: Id, out: &mut String| {
            let atomic = matches!(
                me.nodes[k as usize],
                Node::True | Node::False | Node::Lit(..) | Node::X(_) | Node::F(_) | Node::G(_)
            );
            if atomic {
                me.write(k, out);
            } else {
                out.push('(');
                me.write(k, out);
                out.push(')');
            }
        };
        match &self.nodes[id as usize] {
            Node::True => out.push_str("true"),
            Node::False => out.push_str("false"),
            Node::Lit(p, pos) => {
                if !pos {
                    out.push('!');
                }
                let _ = write_ap(out, &self.aps[*p as usize]);
            }
            Node::And(ks) | Node::Or(ks) => {
                let op =
                    if matches!(self.nodes[id as usize], Node::And(_)) { " & " } else { " | " };
                for (i, &k) in ks.iter().enumerate() {
                    if i > 0 {
                        out.push_str(op);
                    }
                    sub(self, k, out);
                }
            }
            Node::X(a) | Node::F(a) | Node::G(a) => {
                out.push_str(match self.nodes[id as usize] {
                    Node::X(_) => "X ",
                    Node::F(_) => "F ",
                    _ => "G ",
                });
                sub(self, *a, out);
            }
            Node::U(a, b) | Node::R(a, b) | Node::W(a, b) | Node::M(a, b) => {
                let op = match self.nodes[id as usize] {
                    Node::U(..) => " U ",
                    Node::R(..) => " R ",
                    Node::W(..) => " W ",
                    _ => " M ",
                };
                sub(self, *a, out);
                out.push_str(op);
                sub(self, *b, out);
            }
        }
    }

    fn show(&self, id: Id) -> String {
        let mut s = String::new();
        self.write(id, &mut s);
        s
    }
}

/// Negation normal form with simplification, memoised per (tree node, polarity) so that
/// nested `<->` and `xor` stay linear.
struct Nnf<'a> {
    arena: &'a mut Arena,
    memo: FxMap<(*const Spanned, bool), Id>,
}

impl Nnf<'_> {
    fn go(&mut self, t: &Spanned, neg: bool, outer: Option<&Range<usize>>) -> Id {
        let key = (t as *const Spanned, neg);
        if outer.is_none() {
            if let Some(&id) = self.memo.get(&key) {
                return id;
            }
        }
        let s = outer.cloned().or_else(|| t.span.clone());
        let id = match &t.kind {
            Kind::True => {
                if neg {
                    FALSE
                } else {
                    TRUE
                }
            }
            Kind::False => {
                if neg {
                    TRUE
                } else {
                    FALSE
                }
            }
            Kind::Ap(name) => {
                let p = self.arena.aps.binary_search(name).unwrap_or(0) as u32;
                self.arena.mk(Node::Lit(p, !neg), s)
            }
            Kind::Not => self.go(&t.kids[0], !neg, t.span.as_ref()),
            Kind::And | Kind::Or => {
                let a = self.go(&t.kids[0], neg, None);
                let b = self.go(&t.kids[1], neg, None);
                let is_and = (t.kind == Kind::And) != neg;
                self.arena.junction(is_and, vec![a, b], s)
            }
            Kind::Implies => {
                // a -> b = !a | b;  !(a -> b) = a & !b
                let a = self.go(&t.kids[0], !neg, None);
                let b = self.go(&t.kids[1], neg, None);
                self.arena.junction(neg, vec![a, b], s)
            }
            Kind::Equiv | Kind::Xor => {
                // a <-> b = (a & b) | (!a & !b); a xor b = !(a <-> b)
                let same = (t.kind == Kind::Equiv) != neg;
                let pa = self.go(&t.kids[0], false, None);
                let na = self.go(&t.kids[0], true, None);
                let pb = self.go(&t.kids[1], false, None);
                let nb = self.go(&t.kids[1], true, None);
                let (l, r) = if same {
                    (self.arena.and2(pa, pb, None), self.arena.and2(na, nb, None))
                } else {
                    (self.arena.and2(pa, nb, None), self.arena.and2(na, pb, None))
                };
                self.arena.or2(l, r, s)
            }
            Kind::Next => {
                let a = self.go(&t.kids[0], neg, None);
                self.arena.x(a, s)
            }
            Kind::Finally | Kind::Globally => {
                let a = self.go(&t.kids[0], neg, None);
                if (t.kind == Kind::Finally) != neg {
                    self.arena.f(a, s)
                } else {
                    self.arena.g(a, s)
                }
            }
            Kind::Until | Kind::Release | Kind::WeakUntil | Kind::StrongRelease => {
                let a = self.go(&t.kids[0], neg, None);
                let b = self.go(&t.kids[1], neg, None);
                match (&t.kind, neg) {
                    (Kind::Until, false) | (Kind::Release, true) => self.arena.u(a, b, s),
                    (Kind::Until, true) | (Kind::Release, false) => self.arena.r(a, b, s),
                    (Kind::WeakUntil, false) | (Kind::StrongRelease, true) => self.arena.w(a, b, s),
                    _ => self.arena.m(a, b, s),
                }
            }
        };
        if outer.is_none() {
            self.memo.insert(key, id);
        }
        id
    }
}

/// The first (preorder) subformula outside the co-safe fragment.
fn check_co_safe(arena: &Arena, root: Id) -> Result<(), LtlError> {
    let mut seen = vec![false; arena.nodes.len()];
    let mut stack = vec![root];
    while let Some(id) = stack.pop() {
        if std::mem::replace(&mut seen[id as usize], true) {
            continue;
        }
        let (op, why) = match &arena.nodes[id as usize] {
            Node::G(_) => ("G", "is a safety obligation that no finite prefix can witness"),
            Node::R(..) => (
                "R",
                "also holds when its right operand holds forever, which no finite prefix can witness",
            ),
            Node::W(..) => (
                "W",
                "also holds when its left operand holds forever, which no finite prefix can witness",
            ),
            Node::True | Node::False | Node::Lit(..) => continue,
            Node::And(ks) | Node::Or(ks) => {
                stack.extend(ks.iter().rev());
                continue;
            }
            Node::X(a) | Node::F(a) => {
                stack.push(*a);
                continue;
            }
            Node::U(a, b) | Node::M(a, b) => {
                stack.push(*b);
                stack.push(*a);
                continue;
            }
        };
        return Err(LtlError::NotCoSafe {
            op: op.to_string(),
            formula: arena.show(id),
            why: why.to_string(),
            span: arena.spans[id as usize].clone(),
        });
    }
    Ok(())
}

/// A monotone Boolean function of atoms in canonical minimal DNF.
type Dnf = Vec<Vec<Id>>;

fn dnf_true() -> Dnf {
    vec![vec![]]
}

fn is_subset(a: &[Id], b: &[Id]) -> bool {
    // both sorted
    let mut j = 0;
    for &x in a {
        while j < b.len() && b[j] < x {
            j += 1;
        }
        if j == b.len() || b[j] != x {
            return false;
        }
        j += 1;
    }
    true
}

/// Sorts, deduplicates and removes cubes that contain another cube.
fn minimise(mut cubes: Dnf) -> Dnf {
    cubes.sort_unstable_by(|a, b| a.len().cmp(&b.len()).then_with(|| a.cmp(b)));
    cubes.dedup();
    let mut kept: Dnf = Vec::with_capacity(cubes.len());
    for c in cubes {
        if !kept.iter().any(|k| is_subset(k, &c)) {
            kept.push(c);
        }
    }
    kept.sort_unstable();
    kept
}

struct Progression {
    arena: Arena,
    lit_neg: FxMap<Id, Id>,
    /// `support[id]`: the propositions progression of `id` reads from the current letter.
    support: Vec<u64>,
    to_dnf_memo: FxMap<Id, Dnf>,
    prog_memo: FxMap<(Id, u64), Dnf>,
}

impl Progression {
    fn new(arena: Arena) -> Progression {
        let mut lit_neg = FxMap::default();
        for id in 0..arena.nodes.len() as Id {
            if let Some(n) = arena.lit_neg(id) {
                lit_neg.insert(id, n);
            }
        }
        // Children are created before their parents, so one pass in id order suffices.
        let mut support = vec![0u64; arena.nodes.len()];
        for (i, node) in arena.nodes.iter().enumerate() {
            support[i] = match node {
                Node::True | Node::False | Node::X(_) => 0,
                Node::Lit(p, _) => 1u64 << p,
                Node::And(ks) | Node::Or(ks) => ks.iter().fold(0, |m, &k| m | support[k as usize]),
                Node::F(a) | Node::G(a) => support[*a as usize],
                Node::U(a, b) | Node::R(a, b) | Node::W(a, b) | Node::M(a, b) => {
                    support[*a as usize] | support[*b as usize]
                }
            };
        }
        Progression {
            arena,
            lit_neg,
            support,
            to_dnf_memo: FxMap::default(),
            prog_memo: FxMap::default(),
        }
    }

    fn and(&self, a: &Dnf, b: &Dnf) -> Dnf {
        if a.is_empty() || b.is_empty() {
            return Vec::new();
        }
        if a.len() == 1 && a[0].is_empty() {
            return b.clone();
        }
        if b.len() == 1 && b[0].is_empty() {
            return a.clone();
        }
        let mut out = Vec::with_capacity(a.len() * b.len());
        for ca in a {
            'cube: for cb in b {
                let mut m: Vec<Id> = Vec::with_capacity(ca.len() + cb.len());
                let (mut i, mut j) = (0, 0);
                while i < ca.len() || j < cb.len() {
                    let x = if j == cb.len() || (i < ca.len() && ca[i] <= cb[j]) {
                        if j < cb.len() && ca[i] == cb[j] {
                            j += 1;
                        }
                        i += 1;
                        ca[i - 1]
                    } else {
                        j += 1;
                        cb[j - 1]
                    };
                    m.push(x);
                }
                for &x in &m {
                    if let Some(n) = self.lit_neg.get(&x) {
                        if m.binary_search(n).is_ok() {
                            continue 'cube;
                        }
                    }
                }
                out.push(m);
            }
        }
        minimise(out)
    }

    fn or(&self, mut a: Dnf, b: Dnf) -> Dnf {
        if a.is_empty() {
            return b;
        }
        if b.is_empty() {
            return a;
        }
        a.extend(b);
        minimise(a)
    }

    fn dnf_of(&mut self, id: Id) -> Dnf {
        if let Some(d) = self.to_dnf_memo.get(&id) {
            return d.clone();
        }
        let d = match self.arena.nodes[id as usize].clone() {
            Node::True => dnf_true(),
            Node::False => Vec::new(),
            Node::And(ks) => {
                let mut acc = dnf_true();
                for k in ks {
                    let dk = self.dnf_of(k);
                    acc = self.and(&acc, &dk);
                }
                acc
            }
            Node::Or(ks) => {
                let mut acc = Vec::new();
                for k in ks {
                    let dk = self.dnf_of(k);
                    acc = self.or(acc, dk);
                }
                acc
            }
            _ => vec![vec![id]],
        };
        self.to_dnf_memo.insert(id, d.clone());
        d
    }

    fn support(&self, id: Id) -> u64 {
        self.support[id as usize]
    }

    /// prog(id, letter) for any co-safe subformula.
    fn prog(&mut self, id: Id, letter: u64) -> Dnf {
        match self.arena.nodes[id as usize].clone() {
            Node::True => dnf_true(),
            Node::False => Vec::new(),
            Node::And(ks) => {
                let mut acc = dnf_true();
                for k in ks {
                    let dk = self.prog(k, letter);
                    acc = self.and(&acc, &dk);
                    if acc.is_empty() {
                        break;
                    }
                }
                acc
            }
            Node::Or(ks) => {
                let mut acc = Vec::new();
                for k in ks {
                    let dk = self.prog(k, letter);
                    acc = self.or(acc, dk);
                    if acc.len() == 1 && acc[0].is_empty() {
                        break;
                    }
                }
                acc
            }
            _ => self.prog_atom(id, letter),
        }
    }

    /// Bacchus–Kabanza progression of an atom, memoised per (atom, letter on its support).
    fn prog_atom(&mut self, id: Id, letter: u64) -> Dnf {
        let key = (id, letter & self.support(id));
        if let Some(d) = self.prog_memo.get(&key) {
            return d.clone();
        }
        let me = vec![vec![id]];
        let d = match self.arena.nodes[id as usize].clone() {
            Node::Lit(p, pos) => {
                if ((letter >> p) & 1 == 1) == pos {
                    dnf_true()
                } else {
                    Vec::new()
                }
            }
            // prog(X φ) = φ
            Node::X(a) => self.dnf_of(a),
            // prog(F φ) = prog(φ) ∨ F φ
            Node::F(a) => {
                let pa = self.prog(a, letter);
                self.or(pa, me)
            }
            // prog(φ U ψ) = prog(ψ) ∨ (prog(φ) ∧ φ U ψ)
            Node::U(a, b) => {
                let pb = self.prog(b, letter);
                let pa = self.prog(a, letter);
                let keep = self.and(&pa, &me);
                self.or(pb, keep)
            }
            // φ M ψ = ψ U (φ ∧ ψ): prog = (prog(φ) ∧ prog(ψ)) ∨ (prog(ψ) ∧ φ M ψ)
            Node::M(a, b) => {
                let pa = self.prog(a, letter);
                let pb = self.prog(b, letter);
                let now = self.and(&pa, &pb);
                let keep = self.and(&pb, &me);
                self.or(now, keep)
            }
            // Not reachable after the co-safety check; a conservative answer anyway.
            _ => Vec::new(),
        };
        self.prog_memo.insert(key, d.clone());
        d
    }

    fn state_support(&mut self, d: &Dnf) -> u64 {
        let mut m = 0;
        for c in d {
            for &a in c {
                m |= self.support(a);
            }
        }
        m
    }

    /// The successor of state `d` under `letter`. Fast path: atoms whose progression is a
    /// single cube are merged into one cube without the general product.
    fn progress_state(&mut self, d: &Dnf, letter: u64) -> Dnf {
        for c in d {
            for &a in c {
                let _ = self.prog_atom_ref(a, letter);
            }
        }
        let mut acc: Dnf = Vec::new();
        'cubes: for c in d {
            let mut single: Vec<Id> = Vec::new();
            let mut general: Option<Dnf> = None;
            for &a in c {
                let Some(pa) = self.prog_memo.get(&(a, letter & self.support(a))) else {
                    continue 'cubes; // unreachable: filled above
                };
                match pa.len() {
                    0 => continue 'cubes,
                    1 => single.extend_from_slice(&pa[0]),
                    _ => {
                        general = Some(match general {
                            None => pa.clone(),
                            Some(g) => self.and(&g, pa),
                        })
                    }
                }
            }
            single.sort_unstable();
            single.dedup();
            for &x in &single {
                if let Some(n) = self.lit_neg.get(&x) {
                    if single.binary_search(n).is_ok() {
                        continue 'cubes;
                    }
                }
            }
            let cube = match general {
                None => vec![single],
                Some(g) => self.and(&g, &vec![single]),
            };
            acc = self.or(acc, cube);
            if acc.len() == 1 && acc[0].is_empty() {
                break;
            }
        }
        acc
    }

    /// Fills the progression memo for (atom, letter) and returns the entry.
    fn prog_atom_ref(&mut self, id: Id, letter: u64) -> &Dnf {
        let key = (id, letter & self.support(id));
        if !self.prog_memo.contains_key(&key) {
            let _ = self.prog_atom(id, letter);
        }
        &self.prog_memo[&key]
    }

    fn name(&self, d: &Dnf) -> String {
        if d.is_empty() {
            return "false".to_string();
        }
        let mut s = String::new();
        for (i, c) in d.iter().enumerate() {
            if i > 0 {
                s.push_str(" | ");
            }
            if c.is_empty() {
                s.push_str("true");
            }
            let paren = d.len() > 1 && c.len() > 1;
            if paren {
                s.push('(');
            }
            for (j, &a) in c.iter().enumerate() {
                if j > 0 {
                    s.push_str(" & ");
                }
                let text = self.arena.show(a);
                let compound = matches!(self.arena.nodes[a as usize], Node::U(..) | Node::M(..));
                if compound && (c.len() > 1 || d.len() > 1) {
                    s.push('(');
                    s.push_str(&text);
                    s.push(')');
                } else {
                    s.push_str(&text);
                }
            }
            if paren {
                s.push(')');
            }
        }
        s
    }
}

/// Spreads the low bits of `c` over the set bits of `mask` (a software `pdep`).
fn deposit(mut c: u64, mut mask: u64) -> u64 {
    let mut out = 0;
    while mask != 0 {
        let low = mask & mask.wrapping_neg();
        if c & 1 == 1 {
            out |= low;
        }
        c >>= 1;
        mask &= mask - 1;
    }
    out
}

/// Gathers the bits of `x` selected by `mask` into the low bits (a software `pext`).
fn extract(x: u64, mut mask: u64) -> usize {
    let mut out = 0usize;
    let mut bit = 0;
    while mask != 0 {
        let low = mask & mask.wrapping_neg();
        if x & low != 0 {
            out |= 1 << bit;
        }
        bit += 1;
        mask &= mask - 1;
    }
    out
}

fn collect_aps(t: &Spanned, set: &mut BTreeSet<String>) {
    if let Kind::Ap(a) = &t.kind {
        set.insert(a.clone());
    }
    for k in &t.kids {
        collect_aps(k, set);
    }
}

/// The whole construction from a spanned tree.
pub(crate) fn build_spanned(t: &Spanned, opts: &BuildOptions) -> Result<Dfa, LtlError> {
    let mut set = BTreeSet::new();
    collect_aps(t, &mut set);
    let aps: Vec<String> = set.into_iter().collect();
    if aps.len() > 64 {
        return Err(LtlError::TooManyAps {
            n_aps: aps.len(),
            limit: 64,
            what: "a letter".to_string(),
            fix: "split the formula".to_string(),
        });
    }
    let letters: Option<Vec<Letter>> = match &opts.alphabet {
        None => {
            if aps.len() > MAX_FULL_ALPHABET_APS {
                return Err(LtlError::TooManyAps {
                    n_aps: aps.len(),
                    limit: MAX_FULL_ALPHABET_APS,
                    what: "the full alphabet".to_string(),
                    fix: "restrict the alphabet with BuildOptions::alphabet".to_string(),
                });
            }
            None
        }
        Some(sets) => {
            let mut ls: Vec<Letter> = sets
                .iter()
                .map(|names| {
                    let mut bits = 0u64;
                    for n in names {
                        if let Ok(i) = aps.binary_search(n) {
                            bits |= 1 << i;
                        }
                    }
                    Letter(bits)
                })
                .collect();
            ls.sort_unstable();
            ls.dedup();
            if ls.is_empty() {
                return Err(LtlError::EmptyAlphabet);
            }
            Some(ls)
        }
    };
    let n_letters = letters.as_ref().map_or(1usize << aps.len(), Vec::len);

    let mut arena = Arena::new(aps.clone());
    let root = Nnf { arena: &mut arena, memo: FxMap::default() }.go(t, false, None);
    check_co_safe(&arena, root)?;

    let mut pg = Progression::new(arena);
    let init = pg.dnf_of(root);
    let max_states = opts.max_states.min(MAX_TABLE_ENTRIES / n_letters.max(1)).max(1);
    let mut states: Vec<Dnf> = vec![init.clone()];
    let mut index: FxMap<Dnf, u32> = FxMap::default();
    index.insert(init, 0);
    let mut delta: Vec<u32> = Vec::new();
    let mut q = 0;
    while q < states.len() {
        let d = states[q].clone();
        let support = pg.state_support(&d);
        let mut intern = |succ: Dnf| -> Result<u32, LtlError> {
            if let Some(&s) = index.get(&succ) {
                return Ok(s);
            }
            if states.len() >= max_states {
                return Err(LtlError::TooManyStates { limit: max_states });
            }
            let s = states.len() as u32;
            states.push(succ.clone());
            index.insert(succ, s);
            Ok(s)
        };
        match &letters {
            None => {
                let k = support.count_ones();
                let mut by_support = Vec::with_capacity(1 << k);
                for c in 0..1u64 << k {
                    let succ = pg.progress_state(&d, deposit(c, support));
                    by_support.push(intern(succ)?);
                }
                delta.extend((0..n_letters as u64).map(|l| by_support[extract(l, support)]));
            }
            Some(ls) => {
                let mut seen: FxMap<u64, u32> = FxMap::default();
                for l in ls {
                    let key = l.0 & support;
                    let s = match seen.get(&key) {
                        Some(&s) => s,
                        None => {
                            let succ = pg.progress_state(&d, key);
                            let s = intern(succ)?;
                            seen.insert(key, s);
                            s
                        }
                    };
                    delta.push(s);
                }
            }
        }
        q += 1;
    }
    let names: Vec<String> = states.iter().map(|d| pg.name(d)).collect();
    let accepting: Vec<bool> = states.iter().map(|d| d.len() == 1 && d[0].is_empty()).collect();
    Ok(minimise_dfa(aps, letters, delta, accepting, names))
}

/// Makes states from which acceptance is unavoidable accepting (the attractor of the
/// accepting states), makes accepting states absorbing, merges equivalent states (Moore
/// partition refinement) and renumbers in breadth-first order from state 0.
fn minimise_dfa(
    aps: Vec<String>,
    letters: Option<Vec<Letter>>,
    mut delta: Vec<u32>,
    mut accepting: Vec<bool>,
    names: Vec<String>,
) -> Dfa {
    let n = accepting.len();
    let m = delta.len() / n.max(1);
    // Attractor: q joins when every successor is in.
    let (preds, mut out_deg) = predecessors(&delta, n, m);
    let mut queue: VecDeque<usize> = (0..n).filter(|&q| accepting[q]).collect();
    while let Some(s) = queue.pop_front() {
        for &p in &preds[s] {
            let p = p as usize;
            if !accepting[p] {
                out_deg[p] -= 1;
                if out_deg[p] == 0 {
                    accepting[p] = true;
                    queue.push_back(p);
                }
            }
        }
    }
    for q in 0..n {
        if accepting[q] {
            delta[q * m..(q + 1) * m].fill(q as u32);
        }
    }
    // Moore refinement.
    let mut class: Vec<u32> = accepting.iter().map(|&a| u32::from(!a)).collect();
    let mut n_classes = {
        let mut c = class.clone();
        c.sort_unstable();
        c.dedup();
        c.len()
    };
    let mut next = vec![0u32; n];
    loop {
        // Signature of q: (class[q], class of each successor); states are bucketed by the
        // signature's hash and compared with the bucket's representatives.
        let mut buckets: FxMap<u64, Vec<(usize, u32)>> = FxMap::default();
        let mut k = 0u32;
        for q in 0..n {
            let row = &delta[q * m..(q + 1) * m];
            let mut h = crate::hash::FxHasher::default();
            std::hash::Hasher::write_u32(&mut h, class[q]);
            for &s in row {
                std::hash::Hasher::write_u32(&mut h, class[s as usize]);
            }
            let bucket = buckets.entry(std::hash::Hasher::finish(&h)).or_default();
            let same = |r: usize| {
                class[r] == class[q]
                    && delta[r * m..(r + 1) * m]
                        .iter()
                        .zip(row)
                        .all(|(&a, &b)| class[a as usize] == class[b as usize])
            };
            match bucket.iter().find(|&&(r, _)| same(r)) {
                Some(&(_, c)) => next[q] = c,
                None => {
                    bucket.push((q, k));
                    next[q] = k;
                    k += 1;
                }
            }
        }
        std::mem::swap(&mut class, &mut next);
        if k as usize == n_classes {
            break;
        }
        n_classes = k as usize;
    }
    // Quotient, numbered breadth-first from the initial state over letters in index order.
    let mut new_of_class = vec![u32::MAX; n_classes];
    let mut rep: Vec<usize> = Vec::new();
    new_of_class[class[0] as usize] = 0;
    rep.push(0);
    let mut i = 0;
    while i < rep.len() {
        let q = rep[i];
        for l in 0..m {
            let c = class[delta[q * m + l] as usize] as usize;
            if new_of_class[c] == u32::MAX {
                new_of_class[c] = rep.len() as u32;
                rep.push(delta[q * m + l] as usize);
            }
        }
        i += 1;
    }
    let mut new_delta = Vec::with_capacity(rep.len() * m);
    for &q in &rep {
        new_delta.extend(
            delta[q * m..(q + 1) * m].iter().map(|&s| new_of_class[class[s as usize] as usize]),
        );
    }
    let new_acc: Vec<bool> = rep.iter().map(|&q| accepting[q]).collect();
    let new_names: Vec<String> = rep
        .iter()
        .map(|&q| if accepting[q] { "true".to_string() } else { names[q].clone() })
        .collect();
    Dfa::assemble(aps, letters, new_delta, 0, new_acc, new_names)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deposit_and_extract_are_inverse_on_the_mask() {
        let mask = 0b1011_0100;
        for c in 0..16 {
            assert_eq!(extract(deposit(c, mask), mask), c as usize);
        }
    }
}
