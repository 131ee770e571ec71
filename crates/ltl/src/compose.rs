//! A conjunction's DFA by composition, as MONA builds its automata: each top-level
//! conjunct's minimal DFA by progression ([`crate::build`]), then their synchronous
//! product, minimised after each pairwise product, so that the intermediate automata are
//! the minimal DFAs of the partial conjunctions, not the raw states of a progression
//! whose obligations multiply out (the X-chain `(X a | X X b) & (X³ a | X⁴ b) & …` of n
//! conjuncts: 3n + 2 states, where one progressed state has 2^n cubes).
//!
//! ```text
//!   φ₁ ∧ φ₂ ∧ φ₃:   A₁ ─┐
//!                 A₂ ─┴─ min(A₁ × A₂) ─┐
//!                 A₃ ──────────────────┴─ min(· × A₃) = the minimal DFA of the conjunction
//! ```
//!
//! Over the full alphabet each state's transitions are a decision diagram, so a product
//! state's diagram is the product of its two components' diagrams (one apply with pairs of
//! successors at the leaves, memoised per pair of nodes). Both semantics compose the same
//! way: a product state accepts when both components do (co-safe: both have met their
//! obligation, and stay there; LTLf: both hold at the end of the trace); `minimise`
//! then applies the semantics' attractor or initial-state rule as for a progression.
//!
//! The minimal DFA is unique and numbered breadth-first by letter, so the result is the
//! progression's automaton state for state. Its names are too: a state of the
//! progression's minimal automaton is named by its representative, the obligation left
//! after the first word (in breadth-first, letter order) that reaches it, which is the
//! conjunction of each conjunct's progression along that word; it is multiplied out into
//! minimal DNF within [`NAME_STEPS`] steps, else written as the conjunction of the
//! conjuncts' obligations.

use crate::arena::{Arena, Id};
use crate::build::{
    build_symbolic, exceeded, over_budget, state_name, steps_limit, store_limit, too_many_states,
};
use crate::dfa::{BuildOptions, Dfa, Semantics, Table};
use crate::diagram::{Diagrams, Marks, Ref, leaf, leaf_value};
use crate::error::LtlError;
use crate::minimise::{DiagramRows, minimise_as};
use crate::progress::{CUBE_STEPS, Dnf, Progression, Steps};
use rustc_hash::FxHashMap as FxMap;

/// Most steps a state's name may take to multiply out its conjuncts' obligations
/// ([`Progression::and_within`]) before it is written as their conjunction: the work
/// budget's share of a state, so that the names take at most the budget again.
const NAME_STEPS: u64 = crate::STEPS_PER_STATE;

/// Most pairs of states whose numbers a product keeps in a dense table (4 MiB).
const DENSE_PAIRS: usize = 1 << 20;

/// A minimal automaton over the full alphabet: `roots[q]` is δ(q, ·) in `nodes`, its
/// leaves the states; state 0 is initial; `succ[q]` the distinct successors in order of
/// first letter.
struct Automaton {
    nodes: Diagrams,
    roots: Vec<Ref>,
    accepting: Vec<bool>,
    succ: Vec<Vec<u32>>,
}

/// The budget left to the rest of the construction: work and formula bytes are shared by
/// the conjuncts' progressions, the products and the names.
struct Budget<'a> {
    opts: &'a BuildOptions,
    steps_left: u64,
    store_left: usize,
}

impl Budget<'_> {
    fn too_much_work(&self, state: usize) -> LtlError {
        LtlError::TooMuchWork { state, steps: steps_limit(self.opts), limit: self.opts.max_states }
    }
}

/// The minimal DFA of `∧ kids` (the top-level conjuncts of the formula in `arena`) over
/// the full alphabet.
pub(crate) fn build_conjunction(
    arena: Arena,
    kids: &[Id],
    aps: Vec<String>,
    semantics: Semantics,
    opts: &BuildOptions,
) -> Result<Dfa, LtlError> {
    let mut budget = Budget { opts, steps_left: steps_limit(opts), store_left: store_limit(opts) };
    let mut acc: Option<Automaton> = None;
    for (i, &k) in kids.iter().enumerate() {
        let a = conjunct(&arena, k, &aps, semantics, &mut budget)?;
        let last = i + 1 == kids.len();
        acc = Some(match acc {
            None => a,
            Some(p) => product(&p, &a, semantics, last, &mut budget)?,
        });
    }
    let Some(auto) = acc else {
        return Err(LtlError::EmptyAlphabet); // unreachable: a conjunction has operands
    };
    let names = names(arena, kids, &auto, semantics, &mut budget)?;
    let Automaton { nodes, roots, accepting, succ } = auto;
    let table = Table::Diagrams { nodes, roots };
    let mut dfa = Dfa::assemble_with(aps, None, table, 0, accepting, names, &succ);
    dfa.semantics = semantics;
    Ok(dfa)
}

/// The minimal DFA of one conjunct, by progression within the budget left.
fn conjunct(
    arena: &Arena,
    k: Id,
    aps: &[String],
    semantics: Semantics,
    budget: &mut Budget,
) -> Result<Automaton, LtlError> {
    let mut pg = Progression::new(arena.clone());
    pg.steps.limit = budget.steps_left;
    pg.store_limit = budget.store_left;
    let init = pg.dnf_of(k);
    if let Some(e) = pg.exceeded() {
        return Err(exceeded(e, 0, &pg, budget.opts));
    }
    let dfa = build_symbolic(&mut pg, aps.to_vec(), init, semantics, budget.opts, false);
    // The errors name the whole budget, not what was left of it.
    let dfa = dfa.map_err(|e| match e {
        LtlError::TooMuchWork { state, .. } => budget.too_much_work(state),
        e => e,
    })?;
    budget.steps_left = budget.steps_left.saturating_sub(pg.steps.used());
    budget.store_left = budget.store_left.saturating_sub(pg.store_bytes);
    let succ = (0..dfa.n_states())
        .map(|q| {
            let mut out = Vec::new();
            if let Table::Diagrams { nodes, roots } = &dfa.table {
                nodes.leaves(roots[q], &mut Marks::default(), 0, &mut out);
            }
            out
        })
        .collect();
    match dfa.table {
        Table::Diagrams { nodes, roots } => {
            Ok(Automaton { nodes, roots, accepting: dfa.accepting, succ })
        }
        // A full-alphabet construction keeps diagrams.
        Table::Dense(_) => Err(LtlError::EmptyAlphabet),
    }
}

/// The product construction's state: the pairs reached and the product diagrams.
struct Pairs<'a> {
    a: &'a Automaton,
    b: &'a Automaton,
    nodes: Diagrams,
    pairs: Vec<(u32, u32)>,
    /// The number of each pair reached: dense (`u32::MAX` for none, row `u` of `b`'s
    /// states) when `a`'s and `b`'s states make at most [`DENSE_PAIRS`] pairs.
    dense: Vec<u32>,
    index: FxMap<(u32, u32), u32>,
    memo: FxMap<(Ref, Ref), Ref>,
    steps: Steps,
    /// Set once a budget is exceeded; the diagrams built meanwhile are garbage.
    error: Option<LtlError>,
    opts: &'a BuildOptions,
}

impl Pairs<'_> {
    /// The product of the diagram `x` of `a` and `y` of `b`: Shannon expansion on the
    /// highest AP either tests, the pair of their leaves at the leaves.
    fn apply(&mut self, x: Ref, y: Ref) -> Ref {
        if self.error.is_some() {
            return leaf(0);
        }
        if let (Some(u), Some(v)) = (leaf_value(x), leaf_value(y)) {
            let slot = u as usize * self.b.roots.len() + v as usize;
            let known = match self.dense.get(slot) {
                Some(&s) => (s != u32::MAX).then_some(s),
                None => self.index.get(&(u, v)).copied(),
            };
            if let Some(s) = known {
                return leaf(s);
            }
            if self.pairs.len() >= self.opts.max_states {
                self.error = Some(too_many_states(self.opts));
                return leaf(0);
            }
            let s = self.pairs.len() as u32;
            self.pairs.push((u, v));
            match self.dense.get_mut(slot) {
                Some(d) => *d = s,
                None => {
                    self.index.insert((u, v), s);
                }
            }
            return leaf(s);
        }
        if let Some(&r) = self.memo.get(&(x, y)) {
            return r;
        }
        if !self.steps.spend(CUBE_STEPS) {
            return leaf(0);
        }
        let var = match (self.a.nodes.var(x), self.b.nodes.var(y)) {
            (Some(p), Some(q)) => p.max(q),
            (p, q) => p.or(q).unwrap_or(0),
        };
        let (x0, x1) = self.a.nodes.cofactors(x, var);
        let (y0, y1) = self.b.nodes.cofactors(y, var);
        let lo = self.apply(x0, y0);
        let hi = self.apply(x1, y1);
        let r = self.nodes.mk(var, lo, hi);
        self.memo.insert((x, y), r);
        r
    }
}

/// The minimal automaton of the synchronous product of `a` and `b` (accepting where both
/// are), explored from the pair of initial states under the budget; on finite traces the
/// initial state's don't-care is taken in the `last` product only (before, the acceptance
/// of the empty word stays exact, as the conjunction's is the conjunction of theirs).
fn product(
    a: &Automaton,
    b: &Automaton,
    semantics: Semantics,
    last: bool,
    budget: &mut Budget,
) -> Result<Automaton, LtlError> {
    let opts = budget.opts;
    let mut pp = Pairs {
        a,
        b,
        nodes: Diagrams::default(),
        pairs: vec![(0, 0)],
        dense: Vec::new(),
        index: FxMap::default(),
        memo: FxMap::default(),
        steps: Steps::with_limit(budget.steps_left),
        error: None,
        opts,
    };
    let n_pairs = a.roots.len().saturating_mul(b.roots.len());
    if n_pairs <= DENSE_PAIRS {
        pp.dense = vec![u32::MAX; n_pairs];
        pp.dense[0] = 0;
    } else {
        pp.index.insert((0, 0), 0);
    }
    let (mut roots, mut succ) = (Vec::new(), Vec::new());
    let (mut marks, mut leaves) = (Marks::default(), Vec::new());
    let mut q = 0;
    while q < pp.pairs.len() {
        let (u, v) = pp.pairs[q];
        let root = pp.apply(a.roots[u as usize], b.roots[v as usize]);
        if let Some(e) = pp.error.take() {
            return Err(e);
        }
        if pp.steps.exhausted() {
            return Err(budget.too_much_work(q));
        }
        // The nodes held: the product's and its two operands'.
        let held = pp.nodes.len() + a.nodes.len() + b.nodes.len();
        if held > opts.max_table_entries {
            return Err(over_budget(
                "the symbolic construction's store of decision-diagram nodes".to_string(),
                held as u128,
                opts,
            ));
        }
        pp.nodes.leaves(root, &mut marks, q as u32, &mut leaves);
        roots.push(root);
        succ.push(leaves.clone());
        q += 1;
    }
    budget.steps_left = budget.steps_left.saturating_sub(pp.steps.used());
    let accepting: Vec<bool> =
        pp.pairs.iter().map(|&(u, v)| a.accepting[u as usize] && b.accepting[v as usize]).collect();
    let n = pp.pairs.len() as u32;
    let identity: Vec<u32> = (0..n).collect();
    drop(pp.memo);
    drop(pp.index);
    drop(pp.dense);
    let mut rows = DiagramRows::new(&pp.nodes, roots, identity.clone(), identity, succ);
    let quot = minimise_as(&mut rows, accepting, semantics, last);
    let succ = quot.successors(&rows);
    let accepting = quot.reps.iter().map(|&q| quot.accepting[q]).collect();
    let (nodes, roots) = rows.table(&quot);
    Ok(Automaton { nodes, roots, accepting, succ })
}

/// The first letter from each state to each of its successors, in letter order: a walk of
/// the diagram taking the 0-branch first (the highest AP is tested first, so the walk
/// meets letters in increasing order, and a node met again has only later letters).
/// `marks` (one per node, then one per leaf value) must hold no `epoch` yet.
fn first_letters(
    nodes: &Diagrams,
    root: Ref,
    epoch: u32,
    marks: &mut LetterMarks,
    out: &mut Vec<(u32, u64)>,
) {
    out.clear();
    let mut stack = vec![(root, 0u64)];
    while let Some((r, bits)) = stack.pop() {
        let (slot, is_leaf) = match leaf_value(r) {
            Some(v) => (v as usize, true),
            None => (r as usize, false),
        };
        let seen = if is_leaf { &mut marks.leaves } else { &mut marks.nodes };
        if seen.len() <= slot {
            seen.resize(slot + 1, u32::MAX);
        }
        if std::mem::replace(&mut seen[slot], epoch) == epoch {
            continue;
        }
        if is_leaf {
            out.push((slot as u32, bits));
        } else {
            let n = nodes.node(r);
            stack.push((n.hi, bits | 1 << n.var));
            stack.push((n.lo, bits));
        }
    }
}

/// Visit marks of [`first_letters`].
#[derive(Default)]
struct LetterMarks {
    nodes: Vec<u32>,
    leaves: Vec<u32>,
}

/// The names of the states of `auto`: each state's conjunction of the conjuncts' DNFs
/// progressed along its breadth-first word (see the module's doc).
fn names(
    arena: Arena,
    kids: &[Id],
    auto: &Automaton,
    semantics: Semantics,
    budget: &mut Budget,
) -> Result<Vec<String>, LtlError> {
    let n = auto.roots.len();
    let mut pg = Progression::new(arena);
    pg.steps.limit = budget.steps_left;
    pg.store_limit = usize::MAX;
    // parts[q]: the conjuncts' obligations at q, for the states found so far.
    let mut parts: Vec<Vec<Dnf>> = Vec::with_capacity(n);
    parts.push(kids.iter().map(|&k| pg.dnf_of(k)).collect());
    let (mut firsts, mut marks) = (Vec::new(), LetterMarks::default());
    for p in 0..n {
        if pg.steps.exhausted() {
            return Err(budget.too_much_work(p));
        }
        first_letters(&auto.nodes, auto.roots[p], p as u32, &mut marks, &mut firsts);
        for &(t, letter) in &firsts {
            if t as usize == parts.len() {
                let next = parts[p].iter().map(|d| pg.progress_state(d, letter)).collect();
                parts.push(next);
            }
        }
    }
    if pg.steps.exhausted() || parts.len() != n {
        return Err(budget.too_much_work(n.saturating_sub(1)));
    }
    budget.steps_left = budget.steps_left.saturating_sub(pg.steps.used());
    Ok(parts
        .iter()
        .zip(&auto.accepting)
        .map(|(ds, &accepting)| match pg.and_within(ds, NAME_STEPS) {
            Some(d) => state_name(&pg, &d, accepting, semantics),
            None if accepting && semantics == Semantics::CoSafe => "true".to_string(),
            None => pg.name_of_parts(ds),
        })
        .collect())
}
