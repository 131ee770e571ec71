//! Factored guards: a guard's BDD written as nested `&` and `|` by its dominators. A
//! node g through which every path to `true` passes splits f into f[g := true] & g, a
//! node through which every path to `false` passes into f[g := false] | g, and a node
//! with neither is expanded by Shannon, (v & f_v) | (!v & f_!v). For (p1 | q1) & … &
//! (pn | qn) that is 2n literals where the sum of products has 2^n cubes. The BDDs
//! may test the APs in another order than the automaton's diagrams
//! ([`Guards::targets_in_order`]).
//!
//! ## Reference
//! C. Yang and M. Ciesielski, "BDS: a BDD-based logic optimization system", IEEE Trans.
//! CAD 21 (2002), for the decomposition by dominators.

use super::{FALSE, Guards, Row, TRUE};
use crate::diagram::{Diagrams, Ref, leaf_value};
use rustc_hash::FxHashMap as FxMap;

/// A factored guard ([`Guards::factor`]): literals (AP index, polarity) under `&` and
/// `|`, in negation normal form.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) enum Expr {
    Const(bool),
    Lit(u32, bool),
    And(Vec<Expr>),
    Or(Vec<Expr>),
}

impl Expr {
    /// `a & b` (`is_and`) or `a | b`, flat: an operand under the same operator gives its
    /// operands.
    fn join(is_and: bool, a: Expr, b: Expr) -> Expr {
        let mut items = Vec::new();
        for e in [a, b] {
            match (is_and, e) {
                (true, Expr::And(xs)) | (false, Expr::Or(xs)) => items.extend(xs),
                (_, e) => items.push(e),
            }
        }
        if is_and { Expr::And(items) } else { Expr::Or(items) }
    }

    /// Renames variable v to `to[v]` throughout.
    pub(super) fn map_vars(&mut self, to: &[u32]) {
        match self {
            Expr::Const(_) => {}
            Expr::Lit(v, _) => *v = to[*v as usize],
            Expr::And(xs) | Expr::Or(xs) => xs.iter_mut().for_each(|x| x.map_vars(to)),
        }
    }

    /// The lowest AP the expression reads (`u32::MAX` for a constant).
    pub(super) fn min_ap(&self) -> u32 {
        match self {
            Expr::Const(_) => u32::MAX,
            Expr::Lit(v, _) => *v,
            Expr::And(xs) | Expr::Or(xs) => xs.iter().map(Expr::min_ap).min().unwrap_or(u32::MAX),
        }
    }
}

impl Guards {
    /// For each target of `root` (a state's diagram in `nodes`), the BDD of its letters
    /// ([`Guards::targets_below`]), and whether those BDDs test the APs in the reverse
    /// of `var_order` rather than in the AP order (then variable ℓ of a BDD is AP
    /// `var_order[ℓ]`). Only a `factored` row converts (the covers are the AP order's).
    pub(super) fn targets_in_order(
        &mut self,
        nodes: &Diagrams,
        root: Ref,
        factored: bool,
        var_order: &[u32],
    ) -> (Vec<(u32, Ref)>, bool) {
        // Level ℓ of the converted diagram tests AP var_order[ℓ] (the highest level
        // first); the AP order is level = AP.
        if factored && var_order.iter().enumerate().any(|(l, &a)| a != l as u32) {
            let mut level_of = vec![0; var_order.len()];
            for (l, &a) in var_order.iter().enumerate() {
                level_of[a as usize] = l as u32;
            }
            self.re.clear();
            self.re_nodes.clear();
            self.re_mux.clear();
            // The order of appearance is a heuristic: where the state's diagram is
            // larger in it than in the AP order, or converting it takes more than about
            // twice the diagram's nodes per AP, the AP order is kept (a multiplexer whose
            // data bits appear before its selects is exponential the other way round).
            // The conversion makes each node's function anew: for the pairs, a diagram
            // of up to one node per AP.
            let size = reachable(nodes, root);
            self.re_cap = 2 * (size + 1) * (var_order.len() + 1) + 1024;
            self.re_over = false;
            let r = self.reorder(nodes, root, &level_of);
            if !self.re_over && reachable(&self.re, r) <= size {
                let re = std::mem::take(&mut self.re);
                let all = self.targets_below(&re, r);
                self.re = re;
                return (all, true);
            }
        }
        (self.targets_below(nodes, root), false)
    }

    /// The factored guards of a dense row over every letter of `n` APs (`targets[l]` for
    /// letter l, whose bit i is AP i): each target's BDD, made from the table by Shannon
    /// expansion (highest AP first, as the diagrams are), then [`Guards::factor`]ed: in
    /// the AP order (a table comes with no formula to take another order from), where a
    /// dense table and the decision diagrams of the same automaton give the same
    /// guards.
    pub fn factor_table(&mut self, n: usize, targets: &[u32], order: &[u32], row: &mut Row) {
        self.bdd.clear();
        self.ops.clear();
        for &t in order {
            let f = self.table_bdd(targets, t, n as u32);
            let mut left = u64::MAX;
            let e = self.factor(f, &mut left);
            row.push_expr(t, &e);
        }
    }

    /// The diagram `r` of `nodes` (ordered by AP index) rebuilt in `self.re` with AP a
    /// at level `level_of[a]` (highest level tested first): each node becomes
    /// `if level(a) then hi' else lo'` of its converted children, made by
    /// [`Guards::mux`]. Memoised per node, so the cost follows the diagram and the
    /// converted diagram's size.
    ///
    /// Once the nodes and memo entries made pass `self.re_cap`, it gives up
    /// (`self.re_over`; the result is then meaningless).
    fn reorder(&mut self, nodes: &Diagrams, r: Ref, level_of: &[u32]) -> Ref {
        if leaf_value(r).is_some() || self.re_over {
            return r;
        }
        if let Some(&c) = self.re_nodes.get(&r) {
            return c;
        }
        let n = nodes.node(r);
        let lo = self.reorder(nodes, n.lo, level_of);
        let hi = self.reorder(nodes, n.hi, level_of);
        let c = self.mux(level_of[n.var as usize], lo, hi);
        self.re_nodes.insert(r, c);
        c
    }

    /// `if x then hi else lo` in `self.re`, where neither `lo` nor `hi` tests level `x`
    /// (the children of a node of an ordered diagram never test its AP): the levels
    /// above `x` that either tests are split on first.
    fn mux(&mut self, x: u32, lo: Ref, hi: Ref) -> Ref {
        if self.re.len() + self.re_mux.len() > self.re_cap {
            self.re_over = true;
        }
        if lo == hi || self.re_over {
            return lo;
        }
        match self.re.top(lo, hi) {
            Some(v) if v > x => {
                if let Some(&c) = self.re_mux.get(&(x, lo, hi)) {
                    return c;
                }
                let (l0, l1) = self.re.cofactors(lo, v);
                let (h0, h1) = self.re.cofactors(hi, v);
                let a = self.mux(x, l0, h0);
                let b = self.mux(x, l1, h1);
                let c = self.re.mk(v, a, b);
                self.re_mux.insert((x, lo, hi), c);
                c
            }
            _ => self.re.mk(x, lo, hi),
        }
    }

    /// The BDD of the letters of `table` (2^`level` entries) whose entry is `t`.
    fn table_bdd(&mut self, table: &[u32], t: u32, level: u32) -> Ref {
        if level == 0 {
            return if table[0] == t { TRUE } else { FALSE };
        }
        let (lo, hi) = table.split_at(table.len() / 2);
        let lo = self.table_bdd(lo, t, level - 1);
        let hi = self.table_bdd(hi, t, level - 1);
        self.bdd.mk(level - 1, lo, hi)
    }

    /// The guard `f` (a BDD of this arena) as a factored expression: a literal where `f`
    /// tests one AP; f[g := true] & g where a node g ≠ f lies on every path to `true`
    /// (the one nearest the root, [`Guards::dominator`]); f[g := false] | g where one
    /// lies on every path to `false`; else (v & f_v) | (!v & f_!v) for its first AP v.
    /// Each literal made is taken from `left`; once it is used up, the rest of the
    /// expression is left out (`false` in its place) and `left` reads zero, for a
    /// measurement that has passed its budget.
    pub fn factor(&mut self, f: Ref, left: &mut u64) -> Expr {
        if f == TRUE || f == FALSE {
            return Expr::Const(f == TRUE);
        }
        if *left == 0 {
            self.cut = true;
            return Expr::Const(false);
        }
        let n = self.bdd.node(f);
        if (n.lo, n.hi) == (FALSE, TRUE) || (n.lo, n.hi) == (TRUE, FALSE) {
            *left -= 1;
            return Expr::Lit(n.var, n.hi == TRUE);
        }
        for (sink, is_and) in [(TRUE, true), (FALSE, false)] {
            if let Some(g) = self.dominator(f, sink) {
                let top = self.replace(f, g, sink, &mut FxMap::default());
                let a = self.factor(top, left);
                let b = self.factor(g, left);
                return Expr::join(is_and, a, b);
            }
        }
        let hi = self.factor(n.hi, left);
        let lo = self.factor(n.lo, left);
        let v = Expr::Lit(n.var, true);
        let not_v = Expr::Lit(n.var, false);
        *left = left.saturating_sub(2);
        Expr::join(false, Expr::join(true, v, hi), Expr::join(true, not_v, lo))
    }

    /// The node of `f`'s diagram, other than `f`, that lies on every path from `f` to the
    /// leaf `sink` and is nearest `f`; `None` when there is none. A node g is such a
    /// node exactly when, cutting the diagram just above g's AP, every edge across the
    /// cut that does not go to the other leaf goes to g (any other node there reaches
    /// `sink` without g, since a path only goes down). So the nodes are visited a level
    /// at a time, highest AP first, and the search stops at the first level where the
    /// edges crossing into it all meet in one node, or where `sink` is reached.
    fn dominator(&self, f: Ref, sink: Ref) -> Option<Ref> {
        let mut heap: std::collections::BinaryHeap<(u32, Ref)> = Default::default();
        let mut seen: rustc_hash::FxHashSet<Ref> = Default::default();
        heap.push((self.bdd.node(f).var, f));
        seen.insert(f);
        while let Some(&(v, r)) = heap.peek() {
            if r != f && heap.len() == 1 {
                return Some(r);
            }
            while let Some(&(w, r)) = heap.peek() {
                if w != v {
                    break;
                }
                heap.pop();
                let n = self.bdd.node(r);
                for c in [n.lo, n.hi] {
                    if c == sink {
                        return None;
                    }
                    if leaf_value(c).is_none() && seen.insert(c) {
                        heap.push((self.bdd.node(c).var, c));
                    }
                }
            }
        }
        None
    }

    /// `f` with the node `g` replaced by the leaf `by`.
    fn replace(&mut self, f: Ref, g: Ref, by: Ref, memo: &mut FxMap<Ref, Ref>) -> Ref {
        if f == g {
            return by;
        }
        if leaf_value(f).is_some() {
            return f;
        }
        if let Some(&r) = memo.get(&f) {
            return r;
        }
        let n = self.bdd.node(f);
        let lo = self.replace(n.lo, g, by, memo);
        let hi = self.replace(n.hi, g, by, memo);
        let r = self.bdd.mk(n.var, lo, hi);
        memo.insert(f, r);
        r
    }
}

/// The internal nodes reachable from `root`.
fn reachable(nodes: &Diagrams, root: Ref) -> usize {
    let mut seen: rustc_hash::FxHashSet<Ref> = Default::default();
    let mut stack = vec![root];
    while let Some(r) = stack.pop() {
        if leaf_value(r).is_none() && seen.insert(r) {
            let n = nodes.node(r);
            stack.extend([n.lo, n.hi]);
        }
    }
    seen.len()
}

#[cfg(test)]
mod tests {
    use super::super::show;
    use super::*;

    /// The factored guard of the letters of `n` APs for which `f` holds (bit i of a
    /// letter is AP i), written with APs `p0`, `p1`, ….
    fn factored(n: usize, f: &dyn Fn(usize) -> bool) -> String {
        let aps: Vec<String> = (0..n).map(|i| format!("p{i}")).collect();
        let table: Vec<u32> = (0..1usize << n).map(|l| u32::from(f(l))).collect();
        let mut row = Row::default();
        row.reset(true);
        Guards::default().factor_table(n, &table, &[1], &mut row);
        let mut out = String::new();
        show(&mut out, &row.iter().next().unwrap().1, &aps);
        out
    }

    #[test]
    fn factored_guards_split_at_dominators_and_expand_elsewhere() {
        let bit = |l: usize, i: usize| l >> i & 1 == 1;
        // A node on every path to true: a conjunction.
        let f = |l| (bit(l, 0) || bit(l, 1)) && (bit(l, 2) || bit(l, 3));
        assert_eq!(factored(4, &f), "(p0 | p1) & (p2 | p3)");
        // A node on every path to false: a disjunction.
        let f = |l| (bit(l, 0) && bit(l, 1)) || (bit(l, 2) && bit(l, 3));
        assert_eq!(factored(4, &f), "(p0 & p1) | (p2 & p3)");
        // Neither: Shannon expansion, the sum of products here.
        assert_eq!(factored(2, &|l| bit(l, 0) != bit(l, 1)), "(!p0 & p1) | (p0 & !p1)");
        // A cube is its literals in AP order; constants and literals as they are.
        assert_eq!(factored(3, &|l| !bit(l, 0) && bit(l, 2)), "!p0 & p2");
        assert_eq!(factored(2, &|l| bit(l, 1)), "p1");
        assert_eq!(factored(2, &|_| true), "true");
        // Nested: (p0 | p1) & !p2 & (p3 | (p4 & p5)).
        let f = |l| (bit(l, 0) || bit(l, 1)) && !bit(l, 2) && (bit(l, 3) || bit(l, 4) && bit(l, 5));
        assert_eq!(factored(6, &f), "!p2 & (p0 | p1) & (p3 | (p4 & p5))");
        // Every factored guard of three APs is its function.
        for bits in 0u32..256 {
            let f = |l: usize| bits >> l & 1 == 1;
            let g = crate::parse(&factored(3, &f)).unwrap();
            for l in 0..8 {
                let holds = g.eval_propositional(&|p| bit(l, p[1..].parse().unwrap()));
                assert_eq!(holds, Some(f(l)), "function {bits:08b} letter {l}");
            }
        }
    }
}
