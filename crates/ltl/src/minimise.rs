//! From the raw progression automaton to the minimal one: the acceptance attractor (a
//! state from which every path meets acceptance becomes accepting, and accepting states
//! become absorbing), Moore partition refinement, and the quotient numbered breadth-first.
//! On finite traces ([`Semantics::Finite`]) acceptance is read at the end of the trace:
//! no attractor, no absorbing states, and the initial state, which only the empty word
//! (no trace) ends in, may take the acceptance of a state it is then merged with.
//!
//! The raw transitions come in one of two forms behind [`Rows`]: dense rows over an
//! explicit letter list ([`DenseRows`], the restricted alphabets) or one decision diagram
//! per state ([`DiagramRows`], the full alphabet 2^AP). Every pass reads only distinct
//! successors or canonical keys of rows, so with diagrams the cost follows the number of
//! distinct edges, not the alphabet; the dense table of the result is written once, at
//! the end, after its size has been checked against the budget.
//!
//! ## Reference
//! E. F. Moore, "Gedanken-experiments on sequential machines", Automata Studies (1956).

use crate::dfa::Semantics;
use crate::diagram::{Diagrams, Ref, leaf};
use rustc_hash::FxHashMap as FxMap;
use std::collections::VecDeque;

/// The transitions of the raw automaton, as the minimiser needs them.
pub(crate) trait Rows {
    /// Number of raw states.
    fn n_states(&self) -> usize;
    /// The distinct successors of `q`, in order of the first letter leading to each.
    fn successors(&self, q: usize) -> &[u32];
    /// Makes `q` loop on itself under every letter.
    fn make_absorbing(&mut self, q: usize);
    /// One key per state such that `keys[q] == keys[r]` iff every letter leads from `q`
    /// and from `r` to states of the same `class`.
    fn keys(&mut self, class: &[u32]) -> Vec<u32>;
}

/// The minimal automaton as a partition of the raw states.
pub(crate) struct Quotient {
    /// Moore class of each raw state.
    class: Vec<u32>,
    /// The new number of each class.
    new_of_class: Vec<u32>,
    /// One raw state per new state, in the new (breadth-first) order.
    pub reps: Vec<usize>,
    /// Whether each raw state is accepting after the attractor.
    pub accepting: Vec<bool>,
}

impl Quotient {
    /// The new state of raw state `q`.
    pub fn state_of(&self, q: u32) -> u32 {
        self.new_of_class[self.class[q as usize] as usize]
    }

    /// The distinct successors of each new state, in order of first letter.
    pub fn successors(&self, rows: &impl Rows) -> Vec<Vec<u32>> {
        let mut mark = vec![u32::MAX; self.reps.len()];
        self.reps
            .iter()
            .enumerate()
            .map(|(i, &q)| {
                let mut out = Vec::new();
                for &s in rows.successors(q) {
                    let t = self.state_of(s);
                    if std::mem::replace(&mut mark[t as usize], i as u32) != i as u32 {
                        out.push(t);
                    }
                }
                out
            })
            .collect()
    }
}

/// Attractor and absorbing acceptance (co-safe only), Moore refinement, the initial
/// state's don't-care (finite only) and the quotient; raw state 0 is initial.
pub(crate) fn minimise(
    rows: &mut impl Rows,
    accepting: Vec<bool>,
    semantics: Semantics,
) -> Quotient {
    minimise_as(rows, accepting, semantics, true)
}

/// [`minimise`], with the initial state's don't-care taken only if `merge_initial`: an
/// automaton that is to be composed further keeps the acceptance of the empty word
/// exact, so that its products have the exact acceptance of theirs
/// ([`crate::compose`]).
pub(crate) fn minimise_as(
    rows: &mut impl Rows,
    mut accepting: Vec<bool>,
    semantics: Semantics,
    merge_initial_state: bool,
) -> Quotient {
    let n = rows.n_states();
    if semantics == Semantics::CoSafe {
        attract(rows, &mut accepting);
    }
    let (mut class, n_classes) = refine(rows, &accepting);
    if semantics == Semantics::Finite && merge_initial_state {
        merge_initial(rows, &mut class, &mut accepting);
    }
    // Quotient, numbered breadth-first from the initial state over letters in order.
    let mut new_of_class = vec![u32::MAX; n_classes];
    let mut reps: Vec<usize> = vec![0];
    new_of_class[class[0] as usize] = 0;
    let mut i = 0;
    while i < reps.len() {
        for &s in rows.successors(reps[i]) {
            let c = class[s as usize] as usize;
            if new_of_class[c] == u32::MAX {
                new_of_class[c] = reps.len() as u32;
                reps.push(s as usize);
            }
        }
        i += 1;
    }
    debug_assert!(n == 0 || reps[0] == 0);
    Quotient { class, new_of_class, reps, accepting }
}

/// The attractor of acceptance: q joins when every successor is in; then every accepting
/// state is made absorbing.
fn attract(rows: &mut impl Rows, accepting: &mut [bool]) {
    let n = rows.n_states();
    let mut preds: Vec<Vec<u32>> = vec![Vec::new(); n];
    let mut out_deg = vec![0usize; n];
    for q in 0..n {
        let succ = rows.successors(q);
        out_deg[q] = succ.len();
        for &s in succ {
            preds[s as usize].push(q as u32);
        }
    }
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
    drop(preds);
    for q in 0..n {
        if accepting[q] {
            rows.make_absorbing(q);
        }
    }
}

/// Moore refinement from the partition by acceptance: the class of q in the next round
/// is `(class[q], key of its row)`. Returns the classes and their number.
fn refine(rows: &mut impl Rows, accepting: &[bool]) -> (Vec<u32>, usize) {
    let n = rows.n_states();
    let mut class: Vec<u32> = accepting.iter().map(|&a| u32::from(!a)).collect();
    let mut n_classes =
        usize::from(accepting.iter().any(|&a| a)) + usize::from(accepting.iter().any(|&a| !a));
    loop {
        let keys = rows.keys(&class);
        let mut index: FxMap<(u32, u32), u32> = FxMap::default();
        let next: Vec<u32> = (0..n)
            .map(|q| {
                let k = index.len() as u32;
                *index.entry((class[q], keys[q])).or_insert(k)
            })
            .collect();
        class = next;
        if index.len() == n_classes {
            break;
        }
        n_classes = index.len();
    }
    (class, n_classes)
}

/// On finite traces, the acceptance of the initial state is read only on the empty word,
/// which is no trace: when no state leads back to it and it is alone in its class, it
/// joins the class of a state with the same successors (necessarily of the other
/// acceptance, the classes being Moore's), and takes that state's acceptance. The
/// automaton then has one state fewer and accepts the same non-empty traces; without such
/// a state it is already the smallest (every other state is reached by a trace).
fn merge_initial(rows: &mut impl Rows, class: &mut [u32], accepting: &mut [bool]) {
    let n = class.len();
    let reentered = (0..n).any(|q| rows.successors(q).contains(&0));
    if reentered || (1..n).any(|q| class[q] == class[0]) {
        return;
    }
    let keys = rows.keys(class);
    if let Some(q) = (1..n).find(|&q| keys[q] == keys[0]) {
        class[0] = class[q];
        accepting[0] = accepting[q];
    }
}

/// Raw transitions as a dense table over an explicit letter list.
pub(crate) struct DenseRows {
    delta: Vec<u32>,
    m: usize,
    succ: Vec<Vec<u32>>,
}

impl DenseRows {
    /// Rows of `m` entries, row-major.
    pub fn new(delta: Vec<u32>, m: usize) -> DenseRows {
        let n = delta.len() / m.max(1);
        let succ = crate::dfa::distinct_successors(&delta, n, m);
        DenseRows { delta, m, succ }
    }
}

impl Rows for DenseRows {
    fn n_states(&self) -> usize {
        self.succ.len()
    }

    fn successors(&self, q: usize) -> &[u32] {
        &self.succ[q]
    }

    fn make_absorbing(&mut self, q: usize) {
        self.delta[q * self.m..(q + 1) * self.m].fill(q as u32);
        self.succ[q] = vec![q as u32];
    }

    fn keys(&mut self, class: &[u32]) -> Vec<u32> {
        let mut index: FxMap<Vec<u32>, u32> = FxMap::default();
        self.delta
            .chunks(self.m)
            .map(|row| {
                let k = index.len() as u32;
                *index.entry(row.iter().map(|&s| class[s as usize]).collect()).or_insert(k)
            })
            .collect()
    }
}

impl DenseRows {
    /// Number of letters of a row.
    pub fn n_letters(&self) -> usize {
        self.m
    }

    /// The dense table of the minimal automaton, `reps.len() × n_letters`; the caller has
    /// checked its size against the budget.
    pub fn table(&self, quot: &Quotient) -> Vec<u32> {
        let m = self.m;
        let mut delta = vec![0u32; quot.reps.len() * m];
        for (i, &q) in quot.reps.iter().enumerate() {
            let row = &self.delta[q * m..(q + 1) * m];
            for (out, &s) in delta[i * m..(i + 1) * m].iter_mut().zip(row) {
                *out = quot.state_of(s);
            }
        }
        delta
    }
}

/// Raw transitions as one decision diagram per state over the full alphabet; leaves hold leaf values that `state_of_leaf` maps to raw states.
pub(crate) struct DiagramRows<'a> {
    diagrams: &'a Diagrams,
    roots: Vec<Ref>,
    state_of_leaf: Vec<u32>,
    leaf_of_state: Vec<u32>,
    succ: Vec<Vec<u32>>,
    round: Diagrams,
    memo: Vec<Ref>,
}

impl<'a> DiagramRows<'a> {
    /// `roots[q]` is δ(q, ·); `leaf_of_state[q]` the leaf value standing for q, and
    /// `state_of_leaf` its inverse on the leaves that occur; `succ[q]` the distinct
    /// successors in order of first letter.
    pub fn new(
        diagrams: &'a Diagrams,
        roots: Vec<Ref>,
        state_of_leaf: Vec<u32>,
        leaf_of_state: Vec<u32>,
        succ: Vec<Vec<u32>>,
    ) -> DiagramRows<'a> {
        DiagramRows {
            diagrams,
            roots,
            state_of_leaf,
            leaf_of_state,
            succ,
            round: Diagrams::default(),
            memo: Vec::new(),
        }
    }
}

impl Rows for DiagramRows<'_> {
    fn n_states(&self) -> usize {
        self.roots.len()
    }

    fn successors(&self, q: usize) -> &[u32] {
        &self.succ[q]
    }

    fn make_absorbing(&mut self, q: usize) {
        self.roots[q] = leaf(self.leaf_of_state[q]);
        self.succ[q] = vec![q as u32];
    }

    fn keys(&mut self, class: &[u32]) -> Vec<u32> {
        self.round.clear();
        self.memo.clear();
        let state_of_leaf = &self.state_of_leaf;
        let map = |v: u32| class[state_of_leaf[v as usize] as usize];
        let mut keys = Vec::with_capacity(self.roots.len());
        for &r in &self.roots {
            keys.push(self.diagrams.relabel(r, &map, &mut self.round, &mut self.memo));
        }
        keys
    }
}

impl DiagramRows<'_> {
    /// The diagrams of the minimal automaton, one root per new state, their leaves the
    /// new states: each representative's diagram relabelled (and so reduced) in a fresh
    /// arena, which has at most the nodes of the raw one.
    pub fn table(&self, quot: &Quotient) -> (Diagrams, Vec<Ref>) {
        let mut nodes = Diagrams::default();
        let mut memo = Vec::new();
        let map = |v: u32| quot.state_of(self.state_of_leaf[v as usize]);
        let roots = quot
            .reps
            .iter()
            .map(|&q| self.diagrams.relabel(self.roots[q], &map, &mut nodes, &mut memo))
            .collect();
        nodes.freeze();
        (nodes, roots)
    }
}
