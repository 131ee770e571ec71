//! Subformulas in negation normal form, hash-consed in an arena: simplification while
//! building (constants, flattening, sorting and deduplication of `&` and `|`,
//! complementary literals, `F F φ = F φ`, …), the translation of a parsed tree into it
//! ([`Nnf`]), and the syntactic co-safety check.
//!
//! The arena knows which [`Semantics`] its formula is read in, for the two places where
//! they differ: `X true` is `true` on infinite words but "there is a next position" on
//! finite traces, and `WX φ` (weak next) is `X φ` on infinite words but its own operator
//! on finite traces, the dual of `X` (`!X φ = WX !φ`).

use crate::dfa::Semantics;
use crate::error::LtlError;
use crate::formula::write_ap;
use crate::parse::{Kind, Spanned};
use rustc_hash::FxHashMap as FxMap;
use std::ops::Range;

/// A subformula: its index in the [`Arena`].
pub(crate) type Id = u32;
/// The subformula `true`.
pub(crate) const TRUE: Id = 0;
/// The subformula `false`.
pub(crate) const FALSE: Id = 1;

/// One operator over subformulas; `And`/`Or` are n-ary, sorted and flat.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub(crate) enum Node {
    True,
    False,
    Lit(u32, bool),
    And(Vec<Id>),
    Or(Vec<Id>),
    X(Id),
    /// Weak next, only in an arena of [`Semantics::Finite`].
    WX(Id),
    F(Id),
    G(Id),
    U(Id, Id),
    R(Id, Id),
    W(Id, Id),
    M(Id, Id),
}

/// Hash-consed subformulas in negation normal form.
#[derive(Clone)]
pub(crate) struct Arena {
    pub aps: Vec<String>,
    /// Whether formulas are read on finite traces ([`Semantics::Finite`]).
    pub finite: bool,
    pub nodes: Vec<Node>,
    index: FxMap<Node, Id>,
    spans: Vec<Option<Range<usize>>>,
}

impl Arena {
    pub fn new(aps: Vec<String>, semantics: Semantics) -> Arena {
        let finite = semantics == Semantics::Finite;
        let mut a =
            Arena { aps, finite, nodes: Vec::new(), index: FxMap::default(), spans: Vec::new() };
        a.mk(Node::True, None);
        a.mk(Node::False, None);
        if finite {
            crate::finite::add_end_atoms(&mut a);
        }
        a
    }

    /// The node `n` as it is, without simplification.
    pub(crate) fn mk(&mut self, n: Node, span: Option<Range<usize>>) -> Id {
        if let Some(&id) = self.index.get(&n) {
            return id;
        }
        let id = self.nodes.len() as Id;
        self.nodes.push(n.clone());
        self.index.insert(n, id);
        self.spans.push(span);
        id
    }

    pub fn lit_neg(&self, id: Id) -> Option<Id> {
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
            // On finite traces `X true` says that there is a next position.
            TRUE if self.finite => self.mk(Node::X(a), s),
            TRUE | FALSE => a,
            _ => self.mk(Node::X(a), s),
        }
    }

    /// Weak next: `X` on infinite words; on finite traces `WX false` says that this is
    /// the last position.
    fn wx(&mut self, a: Id, s: Option<Range<usize>>) -> Id {
        match a {
            _ if !self.finite => self.x(a, s),
            TRUE => TRUE,
            _ => self.mk(Node::WX(a), s),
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
                Node::True
                    | Node::False
                    | Node::Lit(..)
                    | Node::X(_)
                    | Node::WX(_)
                    | Node::F(_)
                    | Node::G(_)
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
            Node::X(a) | Node::WX(a) | Node::F(a) | Node::G(a) => {
                out.push_str(match self.nodes[id as usize] {
                    Node::X(_) => "X ",
                    Node::WX(_) => "WX ",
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

    pub fn show(&self, id: Id) -> String {
        let mut s = String::new();
        self.write(id, &mut s);
        s
    }
}

/// Negation normal form with simplification, memoised per (tree node, polarity) so that
/// nested `<->` and `xor` stay linear.
pub(crate) struct Nnf<'a> {
    pub arena: &'a mut Arena,
    pub memo: FxMap<(*const Spanned, bool), Id>,
}

impl Nnf<'_> {
    pub fn go(&mut self, t: &Spanned, neg: bool, outer: Option<&Range<usize>>) -> Id {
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
            // !X a = WX !a and !WX a = X !a (both X on infinite words)
            Kind::Next | Kind::WeakNext => {
                let a = self.go(&t.kids[0], neg, None);
                if (t.kind == Kind::Next) != neg { self.arena.x(a, s) } else { self.arena.wx(a, s) }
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
pub(crate) fn check_co_safe(arena: &Arena, root: Id) -> Result<(), LtlError> {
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
            Node::X(a) | Node::WX(a) | Node::F(a) => {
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
            formula: crate::error::shorten(arena.show(id)),
            why: why.to_string(),
            span: arena.spans[id as usize].clone(),
        });
    }
    Ok(())
}
