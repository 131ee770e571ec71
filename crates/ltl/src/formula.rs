//! The LTL abstract syntax tree, its printer (Spot syntax that re-parses to the same tree)
//! and small queries (atomic propositions, propositional evaluation).

use std::collections::BTreeSet;
use std::fmt;

/// An LTL formula as written: one node per operator, binary operators kept binary. A run
/// `a & b & c & …` of one associative operator (`&`, `|`, `xor`) is a balanced tree, the
/// left half one longer where the length is odd (`(a & b) & c` for three, as Spot's left
/// association), so that its height grows with the logarithm of its length; `->`, `<->`
/// and the binary temporal operators associate to the right.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum Formula {
    /// `true` / `1`.
    True,
    /// `false` / `0`.
    False,
    /// An atomic proposition.
    Ap(String),
    /// `!φ`.
    Not(Box<Formula>),
    /// `φ & ψ` (also `&&`).
    And(Box<Formula>, Box<Formula>),
    /// `φ | ψ` (also `||`).
    Or(Box<Formula>, Box<Formula>),
    /// `φ xor ψ` (also `^`).
    Xor(Box<Formula>, Box<Formula>),
    /// `φ -> ψ` (also `=>`).
    Implies(Box<Formula>, Box<Formula>),
    /// `φ <-> ψ` (also `<=>`).
    Equiv(Box<Formula>, Box<Formula>),
    /// `X φ`: there is a next position and φ holds there (strong next; weak next `WX φ`
    /// is written `!X !φ` in the tree).
    Next(Box<Formula>),
    /// `F φ` (also `<>`): φ holds eventually.
    Finally(Box<Formula>),
    /// `G φ` (also `[]`): φ holds always.
    Globally(Box<Formula>),
    /// `φ U ψ`: ψ eventually holds and φ holds until then.
    Until(Box<Formula>, Box<Formula>),
    /// `φ R ψ`: ψ holds up to and including the first position where φ holds, or forever.
    Release(Box<Formula>, Box<Formula>),
    /// `φ W ψ`: weak until, `(φ U ψ) | G φ`.
    WeakUntil(Box<Formula>, Box<Formula>),
    /// `φ M ψ`: strong release, `ψ U (φ & ψ)`.
    StrongRelease(Box<Formula>, Box<Formula>),
}

/// Binding strength of an operator, loosest first (Spot's table: `->`/`<->` < `|` <
/// `xor` < `&` < `U R W M` < unary `! X F G`).
pub(crate) const PREC_IMP: u8 = 1;
pub(crate) const PREC_OR: u8 = 2;
pub(crate) const PREC_XOR: u8 = 3;
pub(crate) const PREC_AND: u8 = 4;
pub(crate) const PREC_TEMPORAL: u8 = 5;
const PREC_UNARY: u8 = 6;
const PREC_ATOM: u8 = 7;

impl Formula {
    /// The atomic propositions the formula mentions, sorted by name, without duplicates.
    pub fn aps(&self) -> Vec<String> {
        let mut set = BTreeSet::new();
        self.collect_aps(&mut set);
        set.into_iter().collect()
    }

    fn collect_aps(&self, set: &mut BTreeSet<String>) {
        match self {
            Formula::True | Formula::False => {}
            Formula::Ap(a) => {
                set.insert(a.clone());
            }
            Formula::Not(f) | Formula::Next(f) | Formula::Finally(f) | Formula::Globally(f) => {
                f.collect_aps(set)
            }
            Formula::And(a, b)
            | Formula::Or(a, b)
            | Formula::Xor(a, b)
            | Formula::Implies(a, b)
            | Formula::Equiv(a, b)
            | Formula::Until(a, b)
            | Formula::Release(a, b)
            | Formula::WeakUntil(a, b)
            | Formula::StrongRelease(a, b) => {
                a.collect_aps(set);
                b.collect_aps(set);
            }
        }
    }

    /// For a propositional formula (no temporal operators), its truth value when exactly
    /// the propositions for which `holds` returns true hold; `None` if the formula has a
    /// temporal operator.
    pub fn eval_propositional(&self, holds: &dyn Fn(&str) -> bool) -> Option<bool> {
        Some(match self {
            Formula::True => true,
            Formula::False => false,
            Formula::Ap(a) => holds(a),
            Formula::Not(f) => !f.eval_propositional(holds)?,
            Formula::And(a, b) => {
                let (x, y) = (a.eval_propositional(holds)?, b.eval_propositional(holds)?);
                x && y
            }
            Formula::Or(a, b) => {
                let (x, y) = (a.eval_propositional(holds)?, b.eval_propositional(holds)?);
                x || y
            }
            Formula::Xor(a, b) => a.eval_propositional(holds)? != b.eval_propositional(holds)?,
            Formula::Implies(a, b) => {
                let (x, y) = (a.eval_propositional(holds)?, b.eval_propositional(holds)?);
                !x || y
            }
            Formula::Equiv(a, b) => a.eval_propositional(holds)? == b.eval_propositional(holds)?,
            Formula::Next(_)
            | Formula::Finally(_)
            | Formula::Globally(_)
            | Formula::Until(..)
            | Formula::Release(..)
            | Formula::WeakUntil(..)
            | Formula::StrongRelease(..) => return None,
        })
    }

    fn prec(&self) -> u8 {
        match self {
            Formula::True | Formula::False | Formula::Ap(_) => PREC_ATOM,
            Formula::Not(_) | Formula::Next(_) | Formula::Finally(_) | Formula::Globally(_) => {
                PREC_UNARY
            }
            Formula::Implies(..) | Formula::Equiv(..) => PREC_IMP,
            Formula::Or(..) => PREC_OR,
            Formula::Xor(..) => PREC_XOR,
            Formula::And(..) => PREC_AND,
            Formula::Until(..)
            | Formula::Release(..)
            | Formula::WeakUntil(..)
            | Formula::StrongRelease(..) => PREC_TEMPORAL,
        }
    }
}

/// Propositions that read like operators glued to a proposition: among `aps`, the names
/// made of one or more of the letters `F`, `G`, `X` followed by a name that `known`
/// accepts (`Fa` when `a` is known, `GFa`), each with the formula probably meant
/// (`F a`, `G F a`). The parser reads a word as one token, so `Fa` is a proposition (see
/// [`crate::parse()`]); this is what a note to the user can point at.
///
/// ```
/// let aps = ["Fa", "GFa", "Foo", "a"].map(String::from);
/// let notes = ltl::operator_lookalikes(&aps, &|s| s == "a");
/// assert_eq!(notes, [("Fa".to_string(), "F a".to_string()), ("GFa".into(), "G F a".into())]);
/// ```
pub fn operator_lookalikes(aps: &[String], known: &dyn Fn(&str) -> bool) -> Vec<(String, String)> {
    let mut out = Vec::new();
    for name in aps {
        let ops = name.bytes().take_while(|b| matches!(b, b'F' | b'G' | b'X')).count();
        if let Some(k) = (1..=ops).rev().find(|&k| k < name.len() && known(&name[k..])) {
            let mut meant: Vec<String> = name[..k].chars().map(String::from).collect();
            meant.push(name[k..].to_string());
            out.push((name.clone(), meant.join(" ")));
        }
    }
    out
}

/// Whether `name` can be written without quotes: an identifier that is not a keyword.
pub(crate) fn is_plain_ap(name: &str) -> bool {
    let mut chars = name.chars();
    let Some(c0) = chars.next() else {
        return false;
    };
    (c0.is_ascii_alphabetic() || c0 == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
        && !is_keyword(name)
}

/// Words that are operators or constants, never propositions.
pub(crate) fn is_keyword(word: &str) -> bool {
    matches!(word, "true" | "false" | "xor" | "X" | "WX" | "F" | "G" | "U" | "R" | "W" | "M")
}

/// Writes an AP name, quoted with `"` when it is not a plain identifier. Names containing
/// `"` cannot be written (the parser has no escape), so the quote is dropped.
pub(crate) fn write_ap(f: &mut impl fmt::Write, name: &str) -> fmt::Result {
    if is_plain_ap(name) { f.write_str(name) } else { write!(f, "\"{}\"", name.replace('"', "")) }
}

impl Formula {
    /// The two operands of an `&`, `|` or `xor` node.
    fn run_operands(&self) -> Option<(&Formula, &Formula)> {
        match self {
            Formula::And(a, b) | Formula::Or(a, b) | Formula::Xor(a, b) => Some((a, b)),
            _ => None,
        }
    }

    /// Whether `x` is a node of the same associative operator as `self`.
    fn same_run(&self, x: &Formula) -> bool {
        self.run_operands().is_some() && std::mem::discriminant(self) == std::mem::discriminant(x)
    }

    /// The number of operands of the run of `self`'s operator at `self` where it is the
    /// balanced tree the parser makes of a flat run of that length (1 for a node of
    /// another operator), `None` where it is shaped otherwise.
    fn balanced_run_len(&self) -> Option<usize> {
        let count = |x: &Formula| if self.same_run(x) { x.balanced_run_len() } else { Some(1) };
        let (a, b) = self.run_operands()?;
        let (l, r) = (count(a)?, count(b)?);
        (l == (l + r).div_ceil(2)).then_some(l + r)
    }

    /// The operands of the run of `self`'s operator at `self`, left to right.
    fn run_leaves<'a>(&'a self, out: &mut Vec<&'a Formula>) {
        let (a, b) = self.run_operands().expect("a run node");
        for x in [a, b] {
            if self.same_run(x) { x.run_leaves(out) } else { out.push(x) }
        }
    }
}

impl fmt::Display for Formula {
    /// Spot syntax with the fewest parentheses that keep the tree: parsing the output gives
    /// back the same [`Formula`].
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let unary = |f: &mut fmt::Formatter<'_>, op: &str, x: &Formula| {
            f.write_str(op)?;
            if x.prec() < PREC_UNARY { write!(f, "({x})") } else { write!(f, "{x}") }
        };
        // `right`: right-associative operator.
        let binary =
            |f: &mut fmt::Formatter<'_>, op: &str, a: &Formula, b: &Formula, right: bool| {
                let p = self.prec();
                let paren_a = a.prec() < p || (a.prec() == p && right);
                let paren_b = b.prec() < p || (b.prec() == p && !right);
                if paren_a {
                    write!(f, "({a})")?;
                } else {
                    write!(f, "{a}")?;
                }
                write!(f, " {op} ")?;
                if paren_b { write!(f, "({b})") } else { write!(f, "{b}") }
            };
        // A run of an associative operator: flat where it is the balanced tree the parser
        // makes of a flat run; otherwise each operand of the same operator in parentheses,
        // so that it is parsed back as a unit.
        let run = |f: &mut fmt::Formatter<'_>, op: &str, a: &Formula, b: &Formula| {
            let p = self.prec();
            if self.balanced_run_len().is_some() {
                let mut leaves = Vec::new();
                self.run_leaves(&mut leaves);
                for (i, x) in leaves.iter().enumerate() {
                    if i > 0 {
                        write!(f, " {op} ")?;
                    }
                    if x.prec() < p { write!(f, "({x})")? } else { write!(f, "{x}")? }
                }
                return Ok(());
            }
            if a.prec() <= p {
                write!(f, "({a})")?
            } else {
                write!(f, "{a}")?
            }
            write!(f, " {op} ")?;
            if b.prec() <= p { write!(f, "({b})") } else { write!(f, "{b}") }
        };
        match self {
            Formula::True => f.write_str("true"),
            Formula::False => f.write_str("false"),
            Formula::Ap(a) => write_ap(f, a),
            Formula::Not(x) => unary(f, "!", x),
            Formula::Next(x) => unary(f, "X ", x),
            Formula::Finally(x) => unary(f, "F ", x),
            Formula::Globally(x) => unary(f, "G ", x),
            Formula::And(a, b) => run(f, "&", a, b),
            Formula::Or(a, b) => run(f, "|", a, b),
            Formula::Xor(a, b) => run(f, "xor", a, b),
            Formula::Implies(a, b) => binary(f, "->", a, b, true),
            Formula::Equiv(a, b) => binary(f, "<->", a, b, true),
            Formula::Until(a, b) => binary(f, "U", a, b, true),
            Formula::Release(a, b) => binary(f, "R", a, b, true),
            Formula::WeakUntil(a, b) => binary(f, "W", a, b, true),
            Formula::StrongRelease(a, b) => binary(f, "M", a, b, true),
        }
    }
}
