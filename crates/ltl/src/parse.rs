//! The parser for Spot's LTL syntax: a lexer and a precedence-climbing parser producing a
//! spanned tree (spans feed error messages of later stages) that converts to [`Formula`].
//!
//! Syntax: constants `true`, `false`, `1`, `0`; unary `!`, `X`, `WX`, `F` (`<>`), `G` (`[]`);
//! binary, loosest first: `->` (`=>`) and `<->` (`<=>`), right-associative; `|` (`||`);
//! `xor` (`^`); `&` (`&&`); `U`, `R`, `W`, `M`, right-associative; parentheses. Atomic
//! propositions are identifiers (`[A-Za-z_][A-Za-z0-9_]*`, not a keyword) or
//! double-quoted strings without escapes.
//!
//! Departure from Spot: a word is one token, so `Fa` and `GFa` are propositions named
//! `Fa` and `GFa`, not `F a` and `G F a`; write the operators as separate words. And
//! `WX`, weak next, is this project's keyword (Spot has none; on finite traces Spot's `X`
//! is weak and `X[!]` strong, where here `X` is always strong next, as in co-safe mode):
//! `WX φ` is read as its definition `!X !φ`, which is `X φ` on infinite words, so a
//! proposition named `WX` must be quoted.

use crate::error::LtlError;
use crate::formula::{Formula, PREC_AND, PREC_IMP, PREC_OR, PREC_TEMPORAL, PREC_XOR};
use std::ops::Range;

/// Maximum nesting depth (parentheses, unary operators and operator trees): protects the
/// stack of the recursive parser and of every later pass.
pub const MAX_DEPTH: usize = 1000;

/// The operator of a [`Spanned`] node.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) enum Kind {
    True,
    False,
    Ap(String),
    Not,
    And,
    Or,
    Xor,
    Implies,
    Equiv,
    Next,
    /// `WX`: read as `!X !φ` by [`Spanned::to_formula`].
    WeakNext,
    Finally,
    Globally,
    Until,
    Release,
    WeakUntil,
    StrongRelease,
}

/// A formula tree with the byte span each node was written at (`None` when the formula
/// did not come from text).
#[derive(Clone, Debug)]
pub(crate) struct Spanned {
    pub kind: Kind,
    pub kids: Vec<Spanned>,
    pub span: Option<Range<usize>>,
    height: usize,
}

impl Spanned {
    fn new(kind: Kind, kids: Vec<Spanned>, span: Option<Range<usize>>) -> Spanned {
        let height = 1 + kids.iter().map(|k| k.height).max().unwrap_or(0);
        Spanned { kind, kids, span, height }
    }

    /// The tree of a [`Formula`], without spans.
    pub fn from_formula(f: &Formula) -> Spanned {
        use Formula as F;
        let (kind, kids): (Kind, Vec<&Formula>) = match f {
            F::True => (Kind::True, vec![]),
            F::False => (Kind::False, vec![]),
            F::Ap(a) => (Kind::Ap(a.clone()), vec![]),
            F::Not(x) => (Kind::Not, vec![x]),
            F::Next(x) => (Kind::Next, vec![x]),
            F::Finally(x) => (Kind::Finally, vec![x]),
            F::Globally(x) => (Kind::Globally, vec![x]),
            F::And(a, b) => (Kind::And, vec![a, b]),
            F::Or(a, b) => (Kind::Or, vec![a, b]),
            F::Xor(a, b) => (Kind::Xor, vec![a, b]),
            F::Implies(a, b) => (Kind::Implies, vec![a, b]),
            F::Equiv(a, b) => (Kind::Equiv, vec![a, b]),
            F::Until(a, b) => (Kind::Until, vec![a, b]),
            F::Release(a, b) => (Kind::Release, vec![a, b]),
            F::WeakUntil(a, b) => (Kind::WeakUntil, vec![a, b]),
            F::StrongRelease(a, b) => (Kind::StrongRelease, vec![a, b]),
        };
        Spanned::new(kind, kids.into_iter().map(Spanned::from_formula).collect(), None)
    }

    /// The [`Formula`] of this tree.
    pub fn to_formula(&self) -> Formula {
        let k = |i: usize| Box::new(self.kids[i].to_formula());
        match &self.kind {
            Kind::True => Formula::True,
            Kind::False => Formula::False,
            Kind::Ap(a) => Formula::Ap(a.clone()),
            Kind::Not => Formula::Not(k(0)),
            Kind::Next => Formula::Next(k(0)),
            Kind::WeakNext => Formula::Not(Box::new(Formula::Next(Box::new(Formula::Not(k(0)))))),
            Kind::Finally => Formula::Finally(k(0)),
            Kind::Globally => Formula::Globally(k(0)),
            Kind::And => Formula::And(k(0), k(1)),
            Kind::Or => Formula::Or(k(0), k(1)),
            Kind::Xor => Formula::Xor(k(0), k(1)),
            Kind::Implies => Formula::Implies(k(0), k(1)),
            Kind::Equiv => Formula::Equiv(k(0), k(1)),
            Kind::Until => Formula::Until(k(0), k(1)),
            Kind::Release => Formula::Release(k(0), k(1)),
            Kind::WeakUntil => Formula::WeakUntil(k(0), k(1)),
            Kind::StrongRelease => Formula::StrongRelease(k(0), k(1)),
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
enum Tok {
    LParen,
    RParen,
    Unary(Kind),
    Binary(Kind),
    Atom(Kind),
    End,
}

#[derive(Clone, Debug)]
struct Token {
    tok: Tok,
    span: Range<usize>,
}

fn lex(input: &str) -> Result<Vec<Token>, LtlError> {
    let bytes = input.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        let c = bytes[i];
        if c.is_ascii_whitespace() {
            i += 1;
            continue;
        }
        let rest = &input[i..];
        let sym: Option<(usize, Tok)> = [
            ("<-->", Tok::Binary(Kind::Equiv)),
            ("<->", Tok::Binary(Kind::Equiv)),
            ("<=>", Tok::Binary(Kind::Equiv)),
            ("-->", Tok::Binary(Kind::Implies)),
            ("->", Tok::Binary(Kind::Implies)),
            ("=>", Tok::Binary(Kind::Implies)),
            ("<>", Tok::Unary(Kind::Finally)),
            ("[]", Tok::Unary(Kind::Globally)),
            ("&&", Tok::Binary(Kind::And)),
            ("||", Tok::Binary(Kind::Or)),
            ("&", Tok::Binary(Kind::And)),
            ("|", Tok::Binary(Kind::Or)),
            ("^", Tok::Binary(Kind::Xor)),
            ("!", Tok::Unary(Kind::Not)),
            ("(", Tok::LParen),
            (")", Tok::RParen),
        ]
        .into_iter()
        .find(|(s, _)| rest.starts_with(s))
        .map(|(s, t)| (s.len(), t));
        if let Some((len, tok)) = sym {
            out.push(Token { tok, span: i..i + len });
            i += len;
            continue;
        }
        if c == b'"' {
            match rest[1..].find('"') {
                Some(j) => {
                    out.push(Token {
                        tok: Tok::Atom(Kind::Ap(rest[1..1 + j].to_string())),
                        span: i..i + j + 2,
                    });
                    i += j + 2;
                }
                None => {
                    return Err(LtlError::UnterminatedString { span: i..input.len() });
                }
            }
            continue;
        }
        if c.is_ascii_alphabetic() || c == b'_' {
            let len = rest.bytes().take_while(|b| b.is_ascii_alphanumeric() || *b == b'_').count();
            let word = &rest[..len];
            let tok = match word {
                "true" => Tok::Atom(Kind::True),
                "false" => Tok::Atom(Kind::False),
                "xor" => Tok::Binary(Kind::Xor),
                "X" => Tok::Unary(Kind::Next),
                "WX" => Tok::Unary(Kind::WeakNext),
                "F" => Tok::Unary(Kind::Finally),
                "G" => Tok::Unary(Kind::Globally),
                "U" => Tok::Binary(Kind::Until),
                "R" => Tok::Binary(Kind::Release),
                "W" => Tok::Binary(Kind::WeakUntil),
                "M" => Tok::Binary(Kind::StrongRelease),
                _ => Tok::Atom(Kind::Ap(word.to_string())),
            };
            out.push(Token { tok, span: i..i + len });
            i += len;
            continue;
        }
        if c.is_ascii_digit() {
            let len = rest.bytes().take_while(|b| b.is_ascii_alphanumeric()).count();
            let tok = match &rest[..len] {
                "1" => Tok::Atom(Kind::True),
                "0" => Tok::Atom(Kind::False),
                text => {
                    return Err(LtlError::BadConstant { text: text.to_string(), span: i..i + len });
                }
            };
            out.push(Token { tok, span: i..i + len });
            i += len;
            continue;
        }
        let ch = rest.chars().next().unwrap_or('?');
        return Err(LtlError::UnknownToken { text: ch.to_string(), span: i..i + ch.len_utf8() });
    }
    out.push(Token { tok: Tok::End, span: input.len()..input.len() });
    Ok(out)
}

/// (precedence, right-associative) of a binary operator.
fn binary_prec(k: &Kind) -> (u8, bool) {
    match k {
        Kind::Implies | Kind::Equiv => (PREC_IMP, true),
        Kind::Or => (PREC_OR, false),
        Kind::Xor => (PREC_XOR, false),
        Kind::And => (PREC_AND, false),
        _ => (PREC_TEMPORAL, true),
    }
}

/// The balanced tree of `kind` over `run` (at least one operand), the left half one
/// longer where the length is odd: ((a ∘ b) ∘ c) for three.
fn balanced(kind: &Kind, mut run: Vec<Spanned>) -> Spanned {
    if run.len() == 1 {
        return run.pop().expect("a run has an operand");
    }
    let right = run.split_off(run.len().div_ceil(2));
    let (l, r) = (balanced(kind, run), balanced(kind, right));
    let span = match (&l.span, &r.span) {
        (Some(a), Some(b)) => Some(a.start..b.end),
        _ => None,
    };
    Spanned::new(kind.clone(), vec![l, r], span)
}

struct Parser<'a> {
    input: &'a str,
    toks: Vec<Token>,
    pos: usize,
}

impl Parser<'_> {
    fn peek(&self) -> &Token {
        &self.toks[self.pos.min(self.toks.len() - 1)]
    }

    fn text(&self, t: &Token) -> String {
        match t.tok {
            Tok::End => "end of input".to_string(),
            _ => format!("'{}'", &self.input[t.span.clone()]),
        }
    }

    fn starts_formula(t: &Tok) -> bool {
        matches!(t, Tok::LParen | Tok::Unary(_) | Tok::Atom(_))
    }

    fn check_height(&self, node: &Spanned, at: &Range<usize>) -> Result<(), LtlError> {
        if node.height > MAX_DEPTH {
            return Err(LtlError::TooDeep { limit: MAX_DEPTH, span: at.clone() });
        }
        Ok(())
    }

    /// The operand of operator token `op`.
    fn operand(
        &mut self,
        op: &Token,
        depth: usize,
        min_prec: Option<u8>,
    ) -> Result<Spanned, LtlError> {
        let next = self.peek().clone();
        if !Self::starts_formula(&next.tok) {
            return Err(LtlError::MissingOperand {
                op: self.input[op.span.clone()].to_string(),
                span: next.span,
            });
        }
        match min_prec {
            Some(p) => self.expr(p, depth + 1),
            None => self.prefix(depth + 1),
        }
    }

    fn expr(&mut self, min_prec: u8, depth: usize) -> Result<Spanned, LtlError> {
        let mut lhs = self.prefix(depth)?;
        loop {
            let t = self.peek().clone();
            let Tok::Binary(kind) = &t.tok else {
                return Ok(lhs);
            };
            let (p, right) = binary_prec(kind);
            if p < min_prec {
                return Ok(lhs);
            }
            self.pos += 1;
            let rhs = self.operand(&t, depth, Some(if right { p } else { p + 1 }))?;
            if matches!(kind, Kind::And | Kind::Or | Kind::Xor) {
                // A run a ∘ b ∘ c ∘ … of one associative operator, as a balanced tree: its
                // height grows with the logarithm of its length, so that a long flat
                // conjunction is not "nested too deep" (the depth limit is about nesting).
                // Runs of up to three operands are the left-associated tree as before.
                let mut run = vec![lhs, rhs];
                while matches!(&self.peek().tok, Tok::Binary(k) if k == kind) {
                    let op = self.peek().clone();
                    self.pos += 1;
                    run.push(self.operand(&op, depth, Some(p + 1))?);
                }
                lhs = balanced(kind, run);
                self.check_height(&lhs, &t.span)?;
                continue;
            }
            let span = match (&lhs.span, &rhs.span) {
                (Some(a), Some(b)) => Some(a.start..b.end),
                _ => None,
            };
            lhs = Spanned::new(kind.clone(), vec![lhs, rhs], span);
            self.check_height(&lhs, &t.span)?;
        }
    }

    fn prefix(&mut self, depth: usize) -> Result<Spanned, LtlError> {
        let t = self.peek().clone();
        if depth > MAX_DEPTH {
            return Err(LtlError::TooDeep { limit: MAX_DEPTH, span: t.span });
        }
        match &t.tok {
            Tok::Atom(k) => {
                self.pos += 1;
                Ok(Spanned::new(k.clone(), vec![], Some(t.span)))
            }
            Tok::Unary(k) => {
                self.pos += 1;
                let x = self.operand(&t, depth, None)?;
                let end = x.span.as_ref().map_or(t.span.end, |s| s.end);
                let node = Spanned::new(k.clone(), vec![x], Some(t.span.start..end));
                self.check_height(&node, &t.span)?;
                Ok(node)
            }
            Tok::LParen => {
                self.pos += 1;
                let next = self.peek().clone();
                if !Self::starts_formula(&next.tok) {
                    return Err(match next.tok {
                        Tok::End => LtlError::UnclosedParen { span: t.span },
                        _ => LtlError::ExpectedFormula { found: self.text(&next), span: next.span },
                    });
                }
                let mut inner = self.expr(0, depth + 1)?;
                let close = self.peek().clone();
                match close.tok {
                    Tok::RParen => {
                        self.pos += 1;
                        inner.span = Some(t.span.start..close.span.end);
                        Ok(inner)
                    }
                    Tok::End => Err(LtlError::UnclosedParen { span: t.span }),
                    _ => Err(LtlError::UnexpectedToken {
                        found: self.text(&close),
                        span: close.span,
                    }),
                }
            }
            Tok::RParen | Tok::Binary(_) | Tok::End => {
                Err(LtlError::ExpectedFormula { found: self.text(&t), span: t.span })
            }
        }
    }
}

/// Parses `input` into a spanned tree.
pub(crate) fn parse_spanned(input: &str) -> Result<Spanned, LtlError> {
    let toks = lex(input)?;
    let mut p = Parser { input, toks, pos: 0 };
    let f = p.expr(0, 0)?;
    let t = p.peek().clone();
    match t.tok {
        Tok::End => Ok(f),
        Tok::RParen => Err(LtlError::UnmatchedParen { span: t.span }),
        _ => Err(LtlError::UnexpectedToken { found: p.text(&t), span: t.span }),
    }
}

/// Parses a formula in Spot's syntax.
///
/// Constants `true`, `false`, `1`, `0`; unary `!`, `X`, `WX`, `F` (also `<>`), `G` (also `[]`),
/// binding tightest; binary operators from loosest to tightest: `->` (`=>`, `-->`) and
/// `<->` (`<=>`, `<-->`), right-associative; `|` (`||`); `xor` (`^`); `&` (`&&`); `U`,
/// `R`, `W`, `M`, right-associative. Atomic propositions are identifiers
/// (`[A-Za-z_][A-Za-z0-9_]*` other than the keywords `true false xor X WX F G U R W M`) or
/// double-quoted strings without escapes. Nesting is limited to [`MAX_DEPTH`] levels.
///
/// Departure from Spot: a word is one token, so `Fa` and `GFa` are propositions named
/// `Fa` and `GFa`, not `F a` and `G F a`; write operators as separate words. `WX φ`,
/// weak next (true at the last position of a finite trace, where the strong `X φ` is
/// false), is not Spot's: it is parsed as its definition `!X !φ`.
///
/// ```
/// let f = ltl::parse("a & b U c").unwrap();
/// assert_eq!(f.to_string(), "a & b U c");
/// assert_eq!(f, ltl::parse("a & (b U c)").unwrap());
/// let err = ltl::parse("a U").unwrap_err();
/// assert_eq!(err.to_string(), "expected a formula after 'U' at 3");
/// assert_eq!(ltl::parse("WX a").unwrap(), ltl::parse("!X !a").unwrap());
/// ```
pub fn parse(input: &str) -> Result<Formula, LtlError> {
    Ok(parse_spanned(input)?.to_formula())
}
