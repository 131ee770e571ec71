//! Guards: the set of letters of one edge as a small sum of products over APs, by the
//! Minato–Morreale irredundant sum-of-products (ISOP): on truth tables with don't-cares
//! (the dense rows of a restricted alphabet, [`cover`]), and on binary decision diagrams
//! ([`Guards`], the full alphabet, whose transitions are diagrams): the same recursion
//! on the highest variable either bound depends on, so both give the same cubes.
//!
//! Or, where sums of products are too long, as *factored* guards: nested `&` and `|`
//! read off a guard's BDD ([`factor`]).
//!
//! ## Reference
//! S. Minato, "Fast generation of prime-irredundant covers from binary decision
//! diagrams", IEICE Trans. Fundamentals E76-A (1993); E. Morreale, "Recursive operators
//! for prime implicant and irredundant normal form determination", IEEE Trans. Computers
//! C-19 (1970).

mod factor;

use crate::diagram::{Diagrams, Ref, leaf, leaf_value};
use crate::formula::write_ap;
pub(crate) use factor::Expr;
use rustc_hash::FxHashMap as FxMap;
use std::ops::Range;

/// A product term: (AP index, polarity) pairs sorted by AP index; empty means `true`.
pub(crate) type Cube = Vec<(usize, bool)>;

/// One token of a factored guard in a [`Row`], in prefix form: `And` and `Or` open a
/// list of operands that `End` closes.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub(crate) enum Tok {
    Const(bool),
    Lit(u32, bool),
    And,
    Or,
    End,
}

/// Largest number of variables handed to ISOP; above it guards are sums of minterms.
pub(crate) const MAX_ISOP_VARS: usize = 16;

/// An irredundant cover of a function over `vars` (AP indices; truth-table index bit `i`
/// is `vars[i]`): every `on` entry is covered, nothing outside `upper` is.
pub(crate) fn cover(vars: &[usize], on: &[bool], upper: &[bool]) -> Vec<Cube> {
    if vars.len() > MAX_ISOP_VARS {
        return (0..on.len())
            .filter(|&c| on[c])
            .map(|c| vars.iter().enumerate().map(|(i, &v)| (v, (c >> i) & 1 == 1)).collect())
            .collect();
    }
    let (local, _) = isop(on, upper, vars.len());
    let mut cubes: Vec<Cube> = local
        .into_iter()
        .map(|c| {
            let mut c: Cube = c.into_iter().map(|(i, pol)| (vars[i], pol)).collect();
            c.sort_unstable();
            c
        })
        .collect();
    sort_cover(&mut cubes);
    cubes
}

/// ISOP of the interval [on, upper] over `n` variables: the cubes and their truth table.
fn isop(on: &[bool], upper: &[bool], n: usize) -> (Vec<Cube>, Vec<bool>) {
    if !on.iter().any(|&b| b) {
        return (Vec::new(), vec![false; on.len()]);
    }
    if upper.iter().all(|&b| b) {
        return (vec![Vec::new()], vec![true; on.len()]);
    }
    // n ≥ 1 here: with no variable, `on` is a single entry that is true, and then
    // `upper` (which contains it) is all true.
    let v = n - 1;
    let h = on.len() / 2;
    let (l0, l1) = on.split_at(h);
    let (u0, u1) = upper.split_at(h);
    let a0: Vec<bool> = (0..h).map(|i| l0[i] && !u1[i]).collect();
    let a1: Vec<bool> = (0..h).map(|i| l1[i] && !u0[i]).collect();
    let (c0, t0) = isop(&a0, u0, v);
    let (c1, t1) = isop(&a1, u1, v);
    let rest: Vec<bool> = (0..h).map(|i| (l0[i] && !t0[i]) || (l1[i] && !t1[i])).collect();
    let both: Vec<bool> = (0..h).map(|i| u0[i] && u1[i]).collect();
    let (cs, ts) = isop(&rest, &both, v);
    let mut cubes = Vec::with_capacity(c0.len() + c1.len() + cs.len());
    cubes.extend(c0.into_iter().map(|mut c| {
        c.push((v, false));
        c
    }));
    cubes.extend(c1.into_iter().map(|mut c| {
        c.push((v, true));
        c
    }));
    cubes.extend(cs);
    let mut tt = Vec::with_capacity(on.len());
    tt.extend((0..h).map(|i| t0[i] || ts[i]));
    tt.extend((0..h).map(|i| t1[i] || ts[i]));
    (cubes, tt)
}

/// Sorts a cover's cubes as [`cover`] returns them: by length, then lexicographically.
fn sort_cover(cubes: &mut [Cube]) {
    cubes.sort_unstable_by(|a, b| a.len().cmp(&b.len()).then_with(|| a.cmp(b)));
}

/// The Boolean function `false` in a [`Guards`] arena.
const FALSE: Ref = 1 << 31;
/// The Boolean function `true`.
const TRUE: Ref = (1 << 31) | 1;

/// A Boolean operation of [`Guards::apply`].
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
enum Op {
    And,
    AndNot,
    Or,
}

/// The guards of one state's edges from its multi-terminal diagram, by ISOP on binary
/// decision diagrams; a scratch arena of Boolean functions (leaves 0 and 1) reused from
/// state to state, so its size follows one state's diagram.
#[derive(Default)]
pub(crate) struct Guards {
    bdd: Diagrams,
    ops: FxMap<(Op, Ref, Ref), Ref>,
    /// Per node of the state's diagram: (target, the BDD of the letters leading from the
    /// node to it), sorted by target.
    below: FxMap<Ref, Vec<(u32, Ref)>>,
    /// The state's diagram in the order of factored guards ([`Guards::reorder`]), its
    /// variables levels of that order; and the memos of the conversion.
    re: Diagrams,
    re_nodes: FxMap<Ref, Ref>,
    re_mux: FxMap<(u32, Ref, Ref), Ref>,
    /// Most nodes plus memo entries the conversion may make ([`Guards::reorder`]), and
    /// whether it passed that and was given up.
    re_cap: usize,
    re_over: bool,
    /// Whether [`Guards::factor`] ran out of its literals and cut a guard short.
    cut: bool,
}

impl Guards {
    /// The targets of `root` (a state's diagram in `nodes`) in order of first letter
    /// (`order`), each with its irredundant cover (cubes sorted as [`cover`] sorts them),
    /// written to `row`; once the row's edges and literals pass `max_entries`, the rest
    /// of its edges (and, for a factored guard, the rest of that guard) are left out.
    /// Whether the row is whole: every edge with its whole guard.
    ///
    /// In a factored row ([`Row::reset`]) the guards are [`Guards::factor`]'s instead of
    /// covers, their BDDs testing the APs in the reverse of `var_order` (AP indices, the
    /// last tested first, as the diagrams test the highest AP index first; empty for
    /// the AP order): where it is not the AP order, the state's diagram is converted to
    /// that order first ([`Guards::reorder`]), unless it is larger there or the
    /// conversion takes more than about twice the diagram's nodes per AP.
    pub fn covers(
        &mut self,
        nodes: &Diagrams,
        root: Ref,
        order: &[u32],
        var_order: &[u32],
        row: &mut Row,
        max_entries: u64,
    ) -> bool {
        let factored = row.factored;
        if single_paths(nodes, root, order, row) {
            if factored {
                row.cubes_to_exprs();
            }
            return true;
        }
        self.bdd.clear();
        self.ops.clear();
        self.below.clear();
        let (all, converted) = self.targets_in_order(nodes, root, factored, var_order);
        for &t in order {
            let f = all.binary_search_by_key(&t, |e| e.0).map_or(FALSE, |i| all[i].1);
            if factored {
                let entries = (row.n_edges() + row.n_literals()) as u64;
                // One literal more than the budget leaves: a guard cut short has passed it.
                let mut left = max_entries.saturating_sub(entries).saturating_add(1);
                self.cut = false;
                let mut e = self.factor(f, &mut left);
                if converted {
                    e.map_vars(var_order);
                }
                row.push_expr(t, &e);
                if self.cut {
                    // Over the budget within this guard: the row is not whole.
                    return false;
                }
            } else {
                let (mut cubes, _) = self.isop(f, f);
                for c in &mut cubes {
                    c.sort_unstable();
                }
                sort_cover(&mut cubes);
                row.push(t, &cubes);
            }
            if (row.n_edges() + row.n_literals()) as u64 > max_entries {
                return row.n_edges() == order.len();
            }
        }
        true
    }

    /// For each leaf value under `r`, the BDD of the letters leading to it.
    fn targets_below(&mut self, nodes: &Diagrams, r: Ref) -> Vec<(u32, Ref)> {
        if let Some(t) = leaf_value(r) {
            return vec![(t, TRUE)];
        }
        if let Some(v) = self.below.get(&r) {
            return v.clone();
        }
        let n = nodes.node(r);
        let lo = self.targets_below(nodes, n.lo);
        let hi = self.targets_below(nodes, n.hi);
        let mut out = Vec::with_capacity(lo.len().max(hi.len()));
        let (mut i, mut j) = (0, 0);
        while i < lo.len() || j < hi.len() {
            let t = match (lo.get(i), hi.get(j)) {
                (Some(a), Some(b)) => a.0.min(b.0),
                (Some(a), None) => a.0,
                (None, Some(b)) => b.0,
                (None, None) => break,
            };
            let l = if lo.get(i).is_some_and(|a| a.0 == t) {
                i += 1;
                lo[i - 1].1
            } else {
                FALSE
            };
            let h = if hi.get(j).is_some_and(|b| b.0 == t) {
                j += 1;
                hi[j - 1].1
            } else {
                FALSE
            };
            out.push((t, self.bdd.mk(n.var, l, h)));
        }
        self.below.insert(r, out.clone());
        out
    }

    /// `a op b` on Boolean diagrams.
    fn apply(&mut self, op: Op, a: Ref, b: Ref) -> Ref {
        match (op, leaf_value(a), leaf_value(b)) {
            (_, Some(x), Some(y)) => {
                let (x, y) = (x == 1, y == 1);
                let z = match op {
                    Op::And => x && y,
                    Op::AndNot => x && !y,
                    Op::Or => x || y,
                };
                return leaf(u32::from(z));
            }
            (Op::And, _, _) if a == FALSE || b == FALSE => return FALSE,
            (Op::And, _, _) if a == TRUE || a == b => return b,
            (Op::And, _, _) if b == TRUE => return a,
            (Op::Or, _, _) if a == TRUE || b == TRUE => return TRUE,
            (Op::Or, _, _) if a == FALSE || a == b => return b,
            (Op::Or, _, _) if b == FALSE => return a,
            (Op::AndNot, _, _) if a == FALSE || b == TRUE || a == b => return FALSE,
            (Op::AndNot, _, _) if b == FALSE => return a,
            _ => {}
        }
        if let Some(&r) = self.ops.get(&(op, a, b)) {
            return r;
        }
        let v = self.bdd.top(a, b).unwrap_or(0);
        let (a0, a1) = self.bdd.cofactors(a, v);
        let (b0, b1) = self.bdd.cofactors(b, v);
        let lo = self.apply(op, a0, b0);
        let hi = self.apply(op, a1, b1);
        let r = self.bdd.mk(v, lo, hi);
        self.ops.insert((op, a, b), r);
        r
    }

    /// ISOP of the interval [lower, upper] (Minato): its cubes and their function; the
    /// recursion of [`isop`] on diagrams, skipping the variables neither bound reads
    /// (there [`isop`] only recurses on equal halves).
    fn isop(&mut self, lower: Ref, upper: Ref) -> (Vec<Cube>, Ref) {
        if lower == FALSE {
            return (Vec::new(), FALSE);
        }
        if upper == TRUE {
            return (vec![Vec::new()], TRUE);
        }
        // Neither is a leaf now: lower ≠ false, upper ≠ true and lower ⊆ upper.
        let v = self.bdd.top(lower, upper).unwrap_or(0);
        let (l0, l1) = self.bdd.cofactors(lower, v);
        let (u0, u1) = self.bdd.cofactors(upper, v);
        let a0 = self.apply(Op::AndNot, l0, u1);
        let (c0, t0) = self.isop(a0, u0);
        let a1 = self.apply(Op::AndNot, l1, u0);
        let (c1, t1) = self.isop(a1, u1);
        let r0 = self.apply(Op::AndNot, l0, t0);
        let r1 = self.apply(Op::AndNot, l1, t1);
        let rest = self.apply(Op::Or, r0, r1);
        let both = self.apply(Op::And, u0, u1);
        let (cs, ts) = self.isop(rest, both);
        let mut cubes = Vec::with_capacity(c0.len() + c1.len() + cs.len());
        let v = v as usize;
        cubes.extend(c0.into_iter().map(|mut c| {
            c.push((v, false));
            c
        }));
        cubes.extend(c1.into_iter().map(|mut c| {
            c.push((v, true));
            c
        }));
        cubes.extend(cs);
        let lo = self.apply(Op::Or, t0, ts);
        let hi = self.apply(Op::Or, t1, ts);
        (cubes, self.bdd.mk(v as u32, lo, hi))
    }
}

/// The covers of a state whose targets are each reached by one path of its diagram
/// (the common case: then a target's letters are that path's cube, its own ISOP), by
/// walking the paths into `row`; `false` when a target has two paths, for
/// [`Guards::covers`]' general ISOP (`row` is then cleared). The walk visits the leaves
/// in order of first letter, as [`Diagrams::leaves`] lists them in `order`, so a
/// target's cover is written as its path ends and the walk stops at the first leaf
/// that is not the next of `order` (a target met twice): its cost is the paths'.
fn single_paths(nodes: &Diagrams, root: Ref, order: &[u32], row: &mut Row) -> bool {
    row.clear();
    let path = &mut row.path;
    path.clear();
    let stack = &mut row.stack;
    stack.clear();
    stack.push((root, 0, None));
    let mut k = 0;
    while let Some((r, depth, lit)) = stack.pop() {
        path.truncate(depth);
        if let Some(l) = lit {
            path.push(l);
        }
        match leaf_value(r) {
            Some(t) => {
                if order.get(k) != Some(&t) {
                    row.clear();
                    return false;
                }
                k += 1;
                // The path runs from the highest variable down: reversed, the cube is
                // sorted by AP index.
                row.lits.extend(path.iter().rev());
                row.cubes.push(row.lits.len() as u32);
                row.edges.push((t, row.cubes.len() as u32));
            }
            None => {
                let n = nodes.node(r);
                let d = path.len();
                stack.push((n.hi, d, Some((n.var as usize, true))));
                stack.push((n.lo, d, Some((n.var as usize, false))));
            }
        }
    }
    if k != order.len() {
        row.clear();
        return false;
    }
    true
}

/// A node of [`single_paths`]' walk: the diagram, the length of the path to it, and the
/// literal of the path's cube that led to it (none at the root).
type PathStep = (Ref, usize, Option<(usize, bool)>);

/// One state's edges with their covers, flat (targets, cubes and literals in three
/// vectors) so that a row is made and written without an allocation per edge; reused
/// from state to state.
#[derive(Default)]
pub(crate) struct Row {
    /// (target, end of its cubes in `cubes`).
    edges: Vec<(u32, u32)>,
    /// Per cube, the end of its literals in `lits`.
    cubes: Vec<u32>,
    /// (AP index, polarity), each cube's sorted by AP index.
    lits: Vec<(usize, bool)>,
    /// Whether the guards are factored ([`Tok`]s in `toks`, where `edges` ends index)
    /// rather than covers.
    factored: bool,
    /// The factored guards' tokens, one edge's after another.
    toks: Vec<Tok>,
    /// The literals among `toks`.
    tok_lits: usize,
    /// [`single_paths`]' scratch.
    path: Vec<(usize, bool)>,
    stack: Vec<PathStep>,
}

impl Row {
    /// Empties the row, keeping its form.
    pub fn clear(&mut self) {
        self.edges.clear();
        self.cubes.clear();
        self.lits.clear();
        self.toks.clear();
        self.tok_lits = 0;
    }

    /// Empties the row and sets its form: factored guards, or covers.
    pub fn reset(&mut self, factored: bool) {
        self.clear();
        self.factored = factored;
    }

    /// Appends an edge to `t` with `cubes` as its cover (in a factored row, the cover as
    /// an expression: a `|` of `&`s).
    pub fn push(&mut self, t: u32, cubes: &[Cube]) {
        if self.factored {
            let ands = |c: &Cube| -> Expr {
                let mut lits = c.iter().map(|&(v, pol)| Expr::Lit(v as u32, pol));
                match c.len() {
                    0 => Expr::Const(true),
                    1 => lits.next().unwrap_or(Expr::Const(true)),
                    _ => Expr::And(lits.collect()),
                }
            };
            let e = match cubes {
                [] => Expr::Const(false),
                [c] => ands(c),
                cs => Expr::Or(cs.iter().map(ands).collect()),
            };
            self.push_expr(t, &e);
            return;
        }
        for c in cubes {
            self.lits.extend_from_slice(c);
            self.cubes.push(self.lits.len() as u32);
        }
        self.edges.push((t, self.cubes.len() as u32));
    }

    /// Appends an edge to `t` with the factored guard `e` (of a factored row), its
    /// operands ordered lowest AP first: literals by AP index, then the compound
    /// operands by the lowest AP each reads (so a conjunction of literals is written as
    /// its cube is).
    pub fn push_expr(&mut self, t: u32, e: &Expr) {
        debug_assert!(self.factored);
        fn emit(toks: &mut Vec<Tok>, lits: &mut usize, e: &Expr) {
            match e {
                Expr::Const(b) => toks.push(Tok::Const(*b)),
                Expr::Lit(v, pol) => {
                    *lits += 1;
                    toks.push(Tok::Lit(*v, *pol));
                }
                Expr::And(xs) | Expr::Or(xs) => {
                    toks.push(if matches!(e, Expr::And(_)) { Tok::And } else { Tok::Or });
                    let mut order: Vec<(bool, u32, bool, usize)> = xs
                        .iter()
                        .enumerate()
                        .map(|(i, x)| match x {
                            Expr::Lit(v, pol) => (false, *v, *pol, i),
                            x => (true, x.min_ap(), false, i),
                        })
                        .collect();
                    // Stable on the operands' own order where the keys tie (a Shannon
                    // expansion's two branches).
                    order.sort_by_key(|&(compound, v, pol, _)| (compound, v, pol));
                    for (_, _, _, i) in order {
                        emit(toks, lits, &xs[i]);
                    }
                    toks.push(Tok::End);
                }
            }
        }
        emit(&mut self.toks, &mut self.tok_lits, e);
        self.edges.push((t, self.toks.len() as u32));
    }

    /// Turns the covers of a row of covers into factored guards (a cube into its `&`),
    /// making it a factored row.
    pub fn cubes_to_exprs(&mut self) {
        let edges = std::mem::take(&mut self.edges);
        let (cubes, lits) = (std::mem::take(&mut self.cubes), std::mem::take(&mut self.lits));
        self.reset(true);
        let mut start = 0usize;
        let mut cover: Vec<Cube> = Vec::new();
        for &(t, end) in &edges {
            let cube =
                |c: usize| &lits[if c == 0 { 0 } else { cubes[c - 1] as usize }..cubes[c] as usize];
            if end as usize == start + 1 {
                // One cube (every edge of a state whose targets have one path each): its
                // `&`, written directly, as `push` would write it.
                match cube(start) {
                    [] => self.toks.push(Tok::Const(true)),
                    &[(v, pol)] => self.toks.push(Tok::Lit(v as u32, pol)),
                    c => {
                        self.toks.push(Tok::And);
                        self.toks.extend(c.iter().map(|&(v, pol)| Tok::Lit(v as u32, pol)));
                        self.toks.push(Tok::End);
                    }
                }
                self.tok_lits += cube(start).len();
                self.edges.push((t, self.toks.len() as u32));
            } else {
                cover.clear();
                cover.extend((start..end as usize).map(|c| cube(c).to_vec()));
                self.push(t, &cover);
            }
            start = end as usize;
        }
        self.cubes = cubes;
        self.lits = lits;
        self.cubes.clear();
        self.lits.clear();
    }

    /// The edges in order: (target, its guard).
    pub fn iter(&self) -> impl Iterator<Item = (u32, Guard<'_>)> + '_ {
        self.iter_edges(0..self.edges.len())
    }

    /// The edges `range` of [`Row::edges`] (a state's, in a [`Row`] that holds several
    /// states' rows one after another, [`Row::append`]).
    pub fn iter_edges(&self, range: Range<usize>) -> impl Iterator<Item = (u32, Guard<'_>)> + '_ {
        range.map(move |i| {
            let (t, end) = self.edges[i];
            let start = if i == 0 { 0 } else { self.edges[i - 1].1 as usize };
            let guard = if self.factored {
                Guard::Expr(&self.toks[start..end as usize])
            } else {
                Guard::Cover(Cover { row: self, cubes: start..end as usize })
            };
            (t, guard)
        })
    }

    /// Number of edges.
    pub fn n_edges(&self) -> usize {
        self.edges.len()
    }

    /// Number of literals over all edges.
    pub fn n_literals(&self) -> usize {
        if self.factored { self.tok_lits } else { self.lits.len() }
    }

    /// Appends `other`'s edges (of the same form) after this row's.
    pub fn append(&mut self, other: &Row) {
        if self.factored {
            let toks = self.toks.len() as u32;
            self.toks.extend_from_slice(&other.toks);
            self.tok_lits += other.tok_lits;
            self.edges.extend(other.edges.iter().map(|&(t, e)| (t, e + toks)));
            return;
        }
        let (cubes, lits) = (self.cubes.len() as u32, self.lits.len() as u32);
        self.lits.extend_from_slice(&other.lits);
        self.cubes.extend(other.cubes.iter().map(|&e| e + lits));
        self.edges.extend(other.edges.iter().map(|&(t, e)| (t, e + cubes)));
    }
}

/// The guard of one edge of a [`Row`]: a cover, or a factored guard's tokens.
#[derive(Clone)]
pub(crate) enum Guard<'a> {
    Cover(Cover<'a>),
    Expr(&'a [Tok]),
}

/// The cover of one edge of a [`Row`].
#[derive(Clone)]
pub(crate) struct Cover<'a> {
    row: &'a Row,
    cubes: Range<usize>,
}

impl<'a> Cover<'a> {
    /// Number of cubes (0 for `false`).
    pub fn len(&self) -> usize {
        self.cubes.len()
    }

    /// The `i`-th cube's literals (empty for `true`).
    pub fn cube(&self, i: usize) -> &'a [(usize, bool)] {
        let c = self.cubes.start + i;
        let start = if c == 0 { 0 } else { self.row.cubes[c - 1] as usize };
        &self.row.lits[start..self.row.cubes[c] as usize]
    }
}

/// AP names as guards write them (quoted where not identifiers), rendered once per
/// export rather than once per literal.
pub(crate) fn rendered_aps(aps: &[String]) -> Vec<String> {
    aps.iter()
        .map(|a| {
            let mut s = String::new();
            let _ = write_ap(&mut s, a);
            s
        })
        .collect()
}

/// Appends a guard in the crate's guard syntax to `out`: `!`, `&`, `|`, parentheses, AP
/// names from [`rendered_aps`], `true` (and `false` for an empty cover).
pub(crate) fn show(out: &mut String, guard: &Guard<'_>, aps: &[String]) {
    let syntax = Syntax { or: " | ", and: " & ", t: "true", f: "false" };
    syntax.show(out, guard, &|out, i| out.push_str(&aps[i]));
}

/// Appends a guard as an HOA label to `out`: AP indices, `!`, `&`, `|`, `t`, `f`.
pub(crate) fn show_hoa(out: &mut String, guard: &Guard<'_>) {
    let syntax = Syntax { or: " | ", and: "&", t: "t", f: "f" };
    syntax.show(out, guard, &|out, i| {
        use std::fmt::Write;
        let _ = write!(out, "{i}");
    });
}

/// How [`show`] and [`show_hoa`] write operators and constants.
struct Syntax {
    or: &'static str,
    and: &'static str,
    t: &'static str,
    f: &'static str,
}

/// Appends the name of AP `i` to the text.
type ShowAp<'a> = &'a dyn Fn(&mut String, usize);

impl Syntax {
    fn show(&self, out: &mut String, guard: &Guard<'_>, ap: ShowAp<'_>) {
        match guard {
            Guard::Cover(c) => show_with(out, c, self.or, self.and, self.t, self.f, ap),
            Guard::Expr(toks) => {
                let mut i = 0;
                self.show_expr(out, toks, &mut i, false, ap);
            }
        }
    }

    /// Appends the expression starting at token `*i` and moves `*i` past it; an operand
    /// of `&` or `|` that is itself one is parenthesised.
    fn show_expr(&self, out: &mut String, toks: &[Tok], i: &mut usize, nested: bool, ap: ShowAp) {
        let Some(&tok) = toks.get(*i) else { return };
        *i += 1;
        match tok {
            Tok::Const(b) => out.push_str(if b { self.t } else { self.f }),
            Tok::Lit(v, pol) => {
                if !pol {
                    out.push('!');
                }
                ap(out, v as usize);
            }
            Tok::And | Tok::Or => {
                let sep = if tok == Tok::And { self.and } else { self.or };
                if nested {
                    out.push('(');
                }
                let mut first = true;
                while toks.get(*i).is_some_and(|&t| t != Tok::End) {
                    if !first {
                        out.push_str(sep);
                    }
                    first = false;
                    self.show_expr(out, toks, i, true, ap);
                }
                *i += 1;
                if nested {
                    out.push(')');
                }
            }
            Tok::End => {}
        }
    }
}

fn show_with(
    out: &mut String,
    cover: &Cover<'_>,
    or: &str,
    and: &str,
    t: &str,
    f: &str,
    ap: ShowAp<'_>,
) {
    if cover.len() == 0 {
        out.push_str(f);
        return;
    }
    for k in 0..cover.len() {
        let c = cover.cube(k);
        if k > 0 {
            out.push_str(or);
        }
        if c.is_empty() {
            out.push_str(t);
            continue;
        }
        let paren = cover.len() > 1 && c.len() > 1;
        if paren {
            out.push('(');
        }
        for (j, &(i, pol)) in c.iter().enumerate() {
            if j > 0 {
                out.push_str(and);
            }
            if !pol {
                out.push('!');
            }
            ap(out, i);
        }
        if paren {
            out.push(')');
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(n: usize, on: &[usize], dc: &[usize], expect: &str) {
        let aps: Vec<String> = (0..n).map(|i| format!("p{i}")).collect();
        let vars: Vec<usize> = (0..n).collect();
        let mut on_t = vec![false; 1 << n];
        let mut up_t = vec![false; 1 << n];
        for &i in on {
            on_t[i] = true;
            up_t[i] = true;
        }
        for &i in dc {
            up_t[i] = true;
        }
        let mut row = Row::default();
        row.push(0, &cover(&vars, &on_t, &up_t));
        let mut out = String::new();
        show(&mut out, &row.iter().next().unwrap().1, &aps);
        assert_eq!(out, expect);
    }

    #[test]
    fn covers_are_small_and_use_dont_cares() {
        check(2, &[1, 3], &[], "p0");
        check(2, &[0, 1, 2, 3], &[], "true");
        check(2, &[1, 2], &[], "(!p0 & p1) | (p0 & !p1)");
        check(2, &[1, 2, 3], &[], "p0 | p1");
        check(3, &[7], &[3, 5, 1], "p0");
        check(2, &[0], &[], "!p0 & !p1");
    }
}
