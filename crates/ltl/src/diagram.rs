//! Multi-terminal decision diagrams over the atomic propositions: the symbolic transition
//! function of one state, δ(q, ·): 2^AP → leaf, with one path per *distinct* cofactor
//! instead of one entry per letter.
//!
//! A diagram is reduced and ordered (Bryant's ROBDD, with arbitrary `u32` leaves instead
//! of 0/1): every internal node tests one AP, the AP with the highest index is tested
//! first, a node never has equal children and equal nodes are one node (a unique table).
//! So a function has exactly one diagram, and two states have the same transitions iff
//! their roots are equal — which is what Moore refinement compares.
//!
//! ```text
//!   F p0 & F p1 from {F p0, F p1}:     p1
//!                                    0/  \1
//!                                   p0    p0
//!                                 0/ \1  0/ \1
//!                              {F p0, F p1} {F p1} {F p0} true
//! ```
//!
//! Testing the highest AP first makes a depth-first walk that takes the 0-branch first
//! visit letters in increasing index order (the letter's bit pattern), so leaves come out
//! in order of the first letter that reaches them: the order of a state's edges in every
//! export.
//!
//! ## Reference
//! R. E. Bryant, "Graph-based algorithms for Boolean function manipulation", IEEE Trans.
//! Computers C-35 (1986); R. I. Bahar et al., "Algebraic decision diagrams and their
//! applications", ICCAD 1993 (multi-terminal leaves).

use rustc_hash::FxHashMap as FxMap;

/// A diagram: a leaf (bit 31 set, the value in the low bits) or an internal node's index.
pub(crate) type Ref = u32;

const LEAF: Ref = 1 << 31;

/// The leaf holding `value` (below 2^31).
pub(crate) fn leaf(value: u32) -> Ref {
    debug_assert!(value < LEAF);
    LEAF | value
}

/// The value of `r` when it is a leaf.
pub(crate) fn leaf_value(r: Ref) -> Option<u32> {
    (r & LEAF != 0).then_some(r & !LEAF)
}

/// An internal node: if AP `var` holds, `hi`, else `lo`.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub(crate) struct Node {
    pub var: u32,
    pub lo: Ref,
    pub hi: Ref,
}

/// Visit marks for [`Diagrams::leaves`], kept between calls.
#[derive(Default)]
pub(crate) struct Marks {
    nodes: Vec<u32>,
    leaves: Vec<u32>,
}

/// Hash-consed diagram nodes.
#[derive(Clone, Debug, Default)]
pub(crate) struct Diagrams {
    nodes: Vec<Node>,
    unique: FxMap<Node, Ref>,
}

impl Diagrams {
    /// Number of internal nodes.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// The node `if var then hi else lo`, reduced and shared.
    pub fn mk(&mut self, var: u32, lo: Ref, hi: Ref) -> Ref {
        if lo == hi {
            return lo;
        }
        let n = Node { var, lo, hi };
        if let Some(&r) = self.unique.get(&n) {
            return r;
        }
        let r = self.nodes.len() as Ref;
        self.nodes.push(n);
        self.unique.insert(n, r);
        r
    }

    /// The AP `r` tests first, `None` for a leaf.
    pub fn var(&self, r: Ref) -> Option<u32> {
        match leaf_value(r) {
            Some(_) => None,
            None => Some(self.nodes[r as usize].var),
        }
    }

    /// The cofactors of `r` for AP `v` false and true, when `v` is at least the AP `r`
    /// tests first: both are `r` unless its root tests `v`.
    pub fn cofactors(&self, r: Ref, v: u32) -> (Ref, Ref) {
        match self.var(r) {
            Some(w) if w == v => {
                let n = self.nodes[r as usize];
                (n.lo, n.hi)
            }
            _ => (r, r),
        }
    }

    /// The first AP tested by `a` or `b` (the higher one), `None` if both are leaves.
    pub fn top(&self, a: Ref, b: Ref) -> Option<u32> {
        match (self.var(a), self.var(b)) {
            (Some(x), Some(y)) => Some(x.max(y)),
            (x, y) => x.or(y),
        }
    }

    /// Drops the unique table: no node can be made afterwards, the nodes stay readable.
    pub fn freeze(&mut self) {
        self.unique = FxMap::default();
    }

    /// The distinct leaf values of `root` in order of the first letter reaching them.
    /// `marks` records visited nodes and collected leaves with `epoch`, which must differ
    /// from every earlier call's.
    pub fn leaves(&self, root: Ref, marks: &mut Marks, epoch: u32, out: &mut Vec<u32>) {
        out.clear();
        if marks.nodes.len() < self.nodes.len() {
            marks.nodes.resize(self.nodes.len(), u32::MAX);
        }
        let mut stack = vec![root];
        while let Some(r) = stack.pop() {
            match leaf_value(r) {
                Some(v) => {
                    let v_idx = v as usize;
                    if marks.leaves.len() <= v_idx {
                        marks.leaves.resize(v_idx + 1, u32::MAX);
                    }
                    if std::mem::replace(&mut marks.leaves[v_idx], epoch) != epoch {
                        out.push(v);
                    }
                }
                None => {
                    if std::mem::replace(&mut marks.nodes[r as usize], epoch) != epoch {
                        let n = self.nodes[r as usize];
                        stack.push(n.hi);
                        stack.push(n.lo);
                    }
                }
            }
        }
    }

    /// Writes δ(letter) for every letter of `row` (the tests' dense reference) (indices 0..2^level, bit `i` of the
    /// index is AP `i`; `root` reads only APs below `level`), leaf values through `map`.
    #[cfg(test)]
    pub fn fill_row(&self, root: Ref, row: &mut [u32], level: u32, map: &dyn Fn(u32) -> u32) {
        debug_assert_eq!(row.len(), 1usize << level);
        if let Some(v) = leaf_value(root) {
            row.fill(map(v));
            return;
        }
        let half = row.len() / 2;
        let v = level - 1;
        let n = self.nodes[root as usize];
        if n.var == v {
            let (lo, hi) = row.split_at_mut(half);
            self.fill_row(n.lo, lo, v, map);
            self.fill_row(n.hi, hi, v, map);
        } else {
            self.fill_row(root, &mut row[..half], v, map);
            row.copy_within(..half, half);
        }
    }

    /// The internal node `r` (not a leaf).
    pub fn node(&self, r: Ref) -> Node {
        self.nodes[r as usize]
    }

    /// Whether `a` (in this arena) and `b` (in `other`) are the same function: the
    /// diagrams are canonical, so the same function is the same shape in any arena.
    pub fn same_function(&self, a: Ref, other: &Diagrams, b: Ref) -> bool {
        let mut seen: FxMap<(Ref, Ref), ()> = FxMap::default();
        let mut stack = vec![(a, b)];
        while let Some((x, y)) = stack.pop() {
            match (leaf_value(x), leaf_value(y)) {
                (Some(u), Some(v)) if u == v => {}
                (None, None) => {
                    if seen.insert((x, y), ()).is_none() {
                        let (m, n) = (self.nodes[x as usize], other.nodes[y as usize]);
                        if m.var != n.var {
                            return false;
                        }
                        stack.push((m.lo, n.lo));
                        stack.push((m.hi, n.hi));
                    }
                }
                _ => return false,
            }
        }
        true
    }

    /// The leaf value `root` gives the letter with bit pattern `letter`.
    pub fn eval(&self, mut root: Ref, letter: u64) -> u32 {
        loop {
            match leaf_value(root) {
                Some(v) => return v,
                None => {
                    let n = self.nodes[root as usize];
                    root = if (letter >> n.var) & 1 == 1 { n.hi } else { n.lo };
                }
            }
        }
    }

    /// `root` with every leaf value replaced through `map`, built in `into` (reduced
    /// there, so equal relabelled functions get equal roots); `memo` is indexed by this
    /// arena's nodes and must be cleared (`u32::MAX`) between different `map`s.
    pub fn relabel(
        &self,
        root: Ref,
        map: &dyn Fn(u32) -> u32,
        into: &mut Diagrams,
        memo: &mut Vec<Ref>,
    ) -> Ref {
        if let Some(v) = leaf_value(root) {
            return leaf(map(v));
        }
        if memo.len() < self.nodes.len() {
            memo.resize(self.nodes.len(), u32::MAX);
        }
        if memo[root as usize] != u32::MAX {
            return memo[root as usize];
        }
        let n = self.nodes[root as usize];
        let lo = self.relabel(n.lo, map, into, memo);
        let hi = self.relabel(n.hi, map, into, memo);
        let r = into.mk(n.var, lo, hi);
        memo[root as usize] = r;
        r
    }

    /// Clears the nodes and the unique table, keeping their allocations.
    pub fn clear(&mut self) {
        self.nodes.clear();
        self.unique.clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The diagram of `f` over `n` APs by Shannon expansion, highest AP first.
    fn build(d: &mut Diagrams, n: u32, f: &dyn Fn(u64) -> u32) -> Ref {
        fn go(d: &mut Diagrams, level: u32, fixed: u64, f: &dyn Fn(u64) -> u32) -> Ref {
            if level == 0 {
                return leaf(f(fixed));
            }
            let v = level - 1;
            let lo = go(d, v, fixed, f);
            let hi = go(d, v, fixed | 1 << v, f);
            d.mk(v, lo, hi)
        }
        go(d, n, 0, f)
    }

    #[test]
    fn diagrams_are_canonical_and_fill_rows_in_letter_order() {
        let mut d = Diagrams::default();
        // f(l) = popcount of bits 0 and 2: reads AP 0 and 2, not AP 1.
        let f = |l: u64| ((l & 1) + ((l >> 2) & 1)) as u32;
        let r = build(&mut d, 3, &f);
        assert_eq!(d.len(), 3, "p2 at the root, two p0 nodes below, nothing for p1");
        assert_eq!(build(&mut d, 3, &f), r, "the same function gives the same root");
        let mut row = vec![0u32; 8];
        d.fill_row(r, &mut row, 3, &|v| v * 10);
        assert_eq!(row, (0..8).map(|l| f(l) * 10).collect::<Vec<_>>());
        for l in 0..8 {
            assert_eq!(d.eval(r, l), f(l));
        }
        let mut out = Vec::new();
        d.leaves(r, &mut Marks::default(), 0, &mut out);
        assert_eq!(out, vec![0, 1, 2], "leaves in order of their first letter");
        let mut into = Diagrams::default();
        let merged = d.relabel(r, &|v| u32::from(v > 0), &mut into, &mut Vec::new());
        let direct = build(&mut into, 3, &|l| u32::from(f(l) > 0));
        assert_eq!(merged, direct, "relabelling reduces to the canonical diagram");
    }
}
