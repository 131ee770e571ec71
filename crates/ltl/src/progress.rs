//! Bacchus–Kabanza progression over states in canonical minimal DNF, two ways: per
//! letter ([`Progression::progress_state`], for explicit alphabets), and symbolically
//! ([`Progression::state_diagram`]): the successor of a state as a decision diagram over
//! the APs whose leaves are the successor obligations, so that the work follows the
//! number of distinct successors (and of distinct partial cofactors), not 2^AP.
//!
//! A state is the obligation still to meet, a monotone Boolean function of *atoms*
//! (literals and the temporal subformulas `X φ`, `F φ`, `φ U ψ`, `φ M ψ`), kept as its
//! minimal DNF: a sorted antichain of sorted sets of atom ids. The empty DNF is `false`
//! (the trap), the DNF with one empty cube is `true` (accepting). Conjunction and
//! disjunction of such DNFs are set operations (minimal elements of the products or of
//! the union), so the result does not depend on the order in which they are applied and
//! both ways give the same successor states.
//!
//! Symbolic progression (Shannon expansion with a cofactor cache): the progression of an
//! atom is a diagram built from its operands' ([`Progression::prog_diagram`], memoised
//! per atom: `prog(F φ) = prog(φ) ∨ F φ`, …); a state's successor diagram is the
//! disjunction over its cubes of the conjunction of their atoms' diagrams, by the usual
//! recursive apply on the highest AP either side tests, with DNF conjunction or
//! disjunction at the leaves. Applies are cached across states, and the disjunction over
//! a state's cubes is taken over the canonical treap of the set of cube diagrams
//! (`Progression::or_of`), whose memoised subtrees are shared by states that differ in
//! a few cubes (the suffixes of a `U` chain, the states `N0 ∨ … ∨ Nk` of a nesting of
//! `F`), so the work per state is about what is new in it.
//!
//! Both ways count their work against one deterministic budget ([`Steps`], set from
//! [`crate::BuildOptions::max_states`]): a state is a DNF that can have exponentially
//! many cubes in the formula's size (`F(X a) & … & F(X^k a)`: 2^k), made and minimised
//! before it is a state, so neither the state nor the entry budget would see it in time.
//!
//! On finite traces ([`crate::Semantics::Finite`]) the same progression reads every
//! operator: `G`, `R` and `W` by their fixed points (`prog(G φ) = prog(φ) ∧ G φ`, …),
//! and `X φ` and `WX φ` leave `φ ∧ NOT_EMPTY` and `φ ∨ EMPTY`, which ask whether the
//! trace goes on ([`crate::finite`]).
//!
//! ## Reference
//! F. Bacchus and F. Kabanza, "Using temporal logics to express search control knowledge
//! for planning", Artificial Intelligence 116 (2000): the progression rules.

use crate::arena::{Arena, Id, Node};
use crate::diagram::{Diagrams, Ref, leaf, leaf_value};
use rustc_hash::FxHashMap as FxMap;
use std::cell::Cell;

/// A monotone Boolean function of atoms in canonical minimal DNF.
pub(crate) type Dnf = Vec<Vec<Id>>;

pub(crate) fn dnf_true() -> Dnf {
    vec![vec![]]
}

/// Whether the sorted cube `a` is a subset of the sorted cube `b`; adds the atoms of `b`
/// it read (plus one) to `cost`.
fn is_subset(a: &[Id], b: &[Id], cost: &mut u64) -> bool {
    let mut j = 0;
    let found = 'test: {
        for &x in a {
            while j < b.len() && b[j] < x {
                j += 1;
            }
            if j == b.len() || b[j] != x {
                break 'test false;
            }
            j += 1;
        }
        true
    };
    *cost += 1 + j as u64;
    found
}

/// A deterministic budget of work on the states' formulas, in steps: an atom of a cube
/// read, merged, copied or sorted is one step, a cube made or copied [`CUBE_STEPS`]
/// more (its allocation), a containment test of two cubes one plus the atoms it reads,
/// a non-trivial apply of two diagrams `CUBE_STEPS`. A product of two DNFs is paid for
/// before it is allocated, so the steps bound both the time of the construction (a step
/// is 1–5 ns of a release build, measured on the families of `docs/results/bench-ltl.md`
/// and on `F(X a) & … & F(X^k a)`) and the size of every intermediate DNF, which the
/// state and entry budgets only see once it is a state or a leaf. Once the budget is
/// spent every operation returns at once with a meaningless result, and the caller
/// reports the error ([`Progression::exceeded`]).
pub(crate) struct Steps {
    used: Cell<u64>,
    /// Most steps (`u64::MAX`: no limit).
    pub limit: u64,
}

impl Steps {
    /// No limit.
    pub fn unlimited() -> Steps {
        Steps::with_limit(u64::MAX)
    }

    /// At most `limit` steps.
    pub fn with_limit(limit: u64) -> Steps {
        Steps { used: Cell::new(0), limit }
    }

    /// Steps spent so far.
    pub fn used(&self) -> u64 {
        self.used.get()
    }

    /// Spends `n` steps; `false` when that goes past the limit (and from then on).
    pub fn spend(&self, n: u64) -> bool {
        let used = self.used.get().saturating_add(n);
        self.used.set(used);
        used <= self.limit
    }

    /// Whether the budget is spent.
    pub fn exhausted(&self) -> bool {
        self.used.get() > self.limit
    }
}

/// Steps of a cube made, copied or sorted, beside one per atom: an allocation and its
/// release cost about as much as reading 16 atoms.
pub(crate) const CUBE_STEPS: u64 = 16;

/// The size of a DNF in steps: its cubes and their atoms.
fn size(d: &Dnf) -> u64 {
    d.iter().map(|c| CUBE_STEPS + c.len() as u64).sum()
}

/// Sorts, deduplicates and removes cubes that contain another cube. A cube can only be
/// contained in a kept cube whose smallest atom it has, so kept cubes are indexed by
/// their smallest atom: disjunctions of many small cubes (a `U` chain's states) cost
/// about their size instead of its square. Every cube sorted and every containment test
/// is a step of `steps`; past the budget the result is `false`.
fn minimise(mut cubes: Dnf, steps: &Steps) -> Dnf {
    if !steps.spend(size(&cubes)) {
        return Vec::new();
    }
    cubes.sort_unstable_by(|a, b| a.len().cmp(&b.len()).then_with(|| a.cmp(b)));
    cubes.dedup();
    if cubes.first().is_some_and(|c| c.is_empty()) {
        return dnf_true();
    }
    let mut kept: Dnf = Vec::with_capacity(cubes.len());
    let mut tests = 0;
    if cubes.len() <= 8 {
        for c in cubes {
            if !kept.iter().any(|k| is_subset(k, &c, &mut tests)) {
                kept.push(c);
            }
        }
        if !steps.spend(tests) {
            return Vec::new();
        }
    } else {
        let mut by_first: FxMap<Id, Vec<u32>> = FxMap::default();
        for c in cubes {
            // The look-ups of this cube's atoms, and its containment tests.
            tests = c.len() as u64;
            let covered = c.iter().any(|x| {
                by_first.get(x).is_some_and(|ks| {
                    ks.iter().any(|&k| is_subset(&kept[k as usize], &c, &mut tests))
                })
            });
            if !steps.spend(tests) {
                return Vec::new();
            }
            if !covered {
                by_first.entry(c[0]).or_default().push(kept.len() as u32);
                kept.push(c);
            }
        }
    }
    kept.sort_unstable();
    kept
}

/// The leaf of the DNF `false` and of `true` (interned first, in this order).
pub(crate) const FALSE_LEAF: Ref = 1 << 31;
/// See [`FALSE_LEAF`].
pub(crate) const TRUE_LEAF: Ref = (1 << 31) | 1;

/// Longest state name in bytes before it is cut ([`Progression::name`]).
pub(crate) const MAX_NAME: usize = 256;

/// Most entries of the apply cache before it is emptied (it is a cache: results are
/// recomputed when needed), about 24 MB.
const MAX_APPLY_CACHE: usize = 1 << 20;

/// The progression of one formula: its arena, the atoms' supports and the memos of both
/// ways of progressing.
pub(crate) struct Progression {
    pub arena: Arena,
    lit_neg: FxMap<Id, Id>,
    /// `support[id]`: the propositions progression of `id` reads from the current letter.
    support: Vec<u64>,
    to_dnf_memo: FxMap<Id, Dnf>,
    prog_memo: FxMap<(Id, u64), Dnf>,
    /// The nodes of every diagram built; leaves are indices into `dnfs`.
    pub diagrams: Diagrams,
    /// Interned DNFs (successors and partial cofactors), `false` and `true` first.
    pub dnfs: Vec<Dnf>,
    dnf_index: FxMap<Dnf, u32>,
    /// `prog_diagrams[id]`: the diagram of prog(id), `u32::MAX` until built.
    prog_diagrams: Vec<Ref>,
    /// Cache of applies: (is conjunction, smaller operand, larger operand) → result.
    apply_cache: FxMap<(bool, Ref, Ref), Ref>,
    /// Cache of disjunctions of sets of diagrams (subtrees of [`Progression::or_of`]).
    or_memo: FxMap<Vec<Ref>, Ref>,
    /// Bytes of the interned DNFs (with their index), about.
    pub store_bytes: usize,
    /// Most `store_bytes` before the construction gives up (`usize::MAX`: no limit).
    pub store_limit: usize,
    /// Set once `store_bytes` passed `store_limit`: every apply then returns at once,
    /// and the caller reports the budget error (the diagram built meanwhile is garbage).
    pub over_budget: bool,
    /// The budget of work of both ways of progressing, and of the initial state's DNF.
    pub steps: Steps,
}

/// Which budget of the progression was exceeded ([`Progression::exceeded`]).
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub(crate) enum Exceeded {
    /// `store_bytes` passed `store_limit`.
    Store,
    /// The steps passed their limit.
    Steps,
}

impl Progression {
    pub fn new(arena: Arena) -> Progression {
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
                Node::True | Node::False | Node::X(_) | Node::WX(_) => 0,
                Node::Lit(p, _) => 1u64 << p,
                Node::And(ks) | Node::Or(ks) => ks.iter().fold(0, |m, &k| m | support[k as usize]),
                Node::F(a) | Node::G(a) => support[*a as usize],
                Node::U(a, b) | Node::R(a, b) | Node::W(a, b) | Node::M(a, b) => {
                    support[*a as usize] | support[*b as usize]
                }
            };
        }
        let n_nodes = arena.nodes.len();
        let mut pg = Progression {
            arena,
            lit_neg,
            support,
            to_dnf_memo: FxMap::default(),
            prog_memo: FxMap::default(),
            diagrams: Diagrams::default(),
            dnfs: Vec::new(),
            dnf_index: FxMap::default(),
            prog_diagrams: vec![u32::MAX; n_nodes],
            apply_cache: FxMap::default(),
            or_memo: FxMap::default(),
            store_bytes: 0,
            store_limit: usize::MAX,
            over_budget: false,
            steps: Steps::unlimited(),
        };
        let f = pg.intern(Vec::new());
        let t = pg.intern(dnf_true());
        debug_assert_eq!((leaf(f), leaf(t)), (FALSE_LEAF, TRUE_LEAF));
        pg
    }

    /// The leaf value (index into `dnfs`) of a canonical DNF.
    pub fn intern(&mut self, d: Dnf) -> u32 {
        if let Some(&i) = self.dnf_index.get(&d) {
            return i;
        }
        let i = self.dnfs.len() as u32;
        self.charge_store(&d);
        self.dnfs.push(d.clone());
        self.dnf_index.insert(d, i);
        i
    }

    /// Counts a DNF kept in a list and an index (the interned DNFs, the per-letter
    /// construction's states) against `store_limit`.
    pub fn charge_store(&mut self, d: &Dnf) {
        // Two copies (the list and the index) of the vector of cubes and of each cube,
        // each allocation with the allocator's overhead (about 16 bytes), and the index's
        // slot.
        let bytes = 2 * (40 + d.iter().map(|c| 40 + 4 * c.len()).sum::<usize>()) + 32;
        self.store_bytes = self.store_bytes.saturating_add(bytes);
        if self.store_bytes > self.store_limit {
            self.over_budget = true;
        }
    }

    /// The budget exceeded so far, if any: the results computed since are garbage.
    pub fn exceeded(&self) -> Option<Exceeded> {
        if self.over_budget {
            Some(Exceeded::Store)
        } else if self.steps.exhausted() {
            Some(Exceeded::Steps)
        } else {
            None
        }
    }

    /// Empties the caches of the symbolic construction (the diagrams and DNFs stay).
    pub fn drop_caches(&mut self) {
        self.apply_cache = FxMap::default();
        self.or_memo = FxMap::default();
        self.dnf_index = FxMap::default();
        self.prog_diagrams = Vec::new();
        self.to_dnf_memo = FxMap::default();
        self.prog_memo = FxMap::default();
        self.diagrams.freeze();
    }

    /// The conjunction (`is_and`) or disjunction of two diagrams: Shannon expansion on
    /// the highest AP either tests, DNF conjunction or disjunction at the leaves.
    fn apply(&mut self, is_and: bool, a: Ref, b: Ref) -> Ref {
        if self.over_budget || self.steps.exhausted() {
            return FALSE_LEAF;
        }
        let (zero, unit) = if is_and { (FALSE_LEAF, TRUE_LEAF) } else { (TRUE_LEAF, FALSE_LEAF) };
        if a == zero || b == zero {
            return zero;
        }
        if a == unit || a == b {
            return b;
        }
        if b == unit {
            return a;
        }
        let key = (is_and, a.min(b), a.max(b));
        if let Some(&r) = self.apply_cache.get(&key) {
            return r;
        }
        if !self.steps.spend(CUBE_STEPS) {
            return FALSE_LEAF;
        }
        let r = match (leaf_value(a), leaf_value(b)) {
            (Some(x), Some(y)) => {
                let (dx, dy) = (&self.dnfs[x as usize], &self.dnfs[y as usize]);
                let d = if is_and { self.and(dx, dy) } else { self.or(dx.clone(), dy.clone()) };
                leaf(self.intern(d))
            }
            _ => {
                let v = self.diagrams.top(a, b).unwrap_or(0);
                let (a0, a1) = self.diagrams.cofactors(a, v);
                let (b0, b1) = self.diagrams.cofactors(b, v);
                let lo = self.apply(is_and, a0, b0);
                let hi = self.apply(is_and, a1, b1);
                self.diagrams.mk(v, lo, hi)
            }
        };
        if self.apply_cache.len() >= MAX_APPLY_CACHE {
            self.apply_cache.clear();
        }
        self.apply_cache.insert(key, r);
        r
    }

    /// The diagram of prog(id) for any subformula (with `G`, `R`, `W` and `WX` on finite
    /// traces only): letter ↦ the obligation left.
    pub fn prog_diagram(&mut self, id: Id) -> Ref {
        let memo = self.prog_diagrams[id as usize];
        if memo != u32::MAX {
            return memo;
        }
        let me = |pg: &mut Progression| leaf(pg.intern(vec![vec![id]]));
        let r = match self.arena.nodes[id as usize].clone() {
            Node::True => TRUE_LEAF,
            Node::False => FALSE_LEAF,
            Node::Lit(p, pos) => {
                let (lo, hi) = if pos { (FALSE_LEAF, TRUE_LEAF) } else { (TRUE_LEAF, FALSE_LEAF) };
                self.diagrams.mk(p, lo, hi)
            }
            Node::And(ks) | Node::Or(ks) => {
                let is_and = matches!(self.arena.nodes[id as usize], Node::And(_));
                let (zero, unit) =
                    if is_and { (FALSE_LEAF, TRUE_LEAF) } else { (TRUE_LEAF, FALSE_LEAF) };
                let mut acc = unit;
                for k in ks {
                    let dk = self.prog_diagram(k);
                    acc = self.apply(is_and, acc, dk);
                    if acc == zero {
                        break;
                    }
                }
                acc
            }
            // prog(X φ) = φ, and on finite traces there must be a next position;
            // prog(WX φ) = φ, or the trace ends here (crate::finite).
            Node::X(a) | Node::WX(a) => {
                let d = self.next_obligation(id, a);
                leaf(self.intern(d))
            }
            // prog(F φ) = prog(φ) ∨ F φ
            Node::F(a) => {
                let pa = self.prog_diagram(a);
                let m = me(self);
                self.apply(false, pa, m)
            }
            // prog(φ U ψ) = prog(ψ) ∨ (prog(φ) ∧ φ U ψ)
            Node::U(a, b) => {
                let pb = self.prog_diagram(b);
                let pa = self.prog_diagram(a);
                let m = me(self);
                let keep = self.apply(true, pa, m);
                self.apply(false, pb, keep)
            }
            // φ M ψ = ψ U (φ ∧ ψ): prog = (prog(φ) ∧ prog(ψ)) ∨ (prog(ψ) ∧ φ M ψ)
            Node::M(a, b) => {
                let pa = self.prog_diagram(a);
                let pb = self.prog_diagram(b);
                let now = self.apply(true, pa, pb);
                let m = me(self);
                let keep = self.apply(true, pb, m);
                self.apply(false, now, keep)
            }
            // Finite traces only (the co-safety check refuses them otherwise):
            // prog(G φ) = prog(φ) ∧ G φ
            Node::G(a) => {
                let pa = self.prog_diagram(a);
                let m = me(self);
                self.apply(true, pa, m)
            }
            // prog(φ R ψ) = prog(ψ) ∧ (prog(φ) ∨ φ R ψ)
            Node::R(a, b) => {
                let pb = self.prog_diagram(b);
                let pa = self.prog_diagram(a);
                let m = me(self);
                let keep = self.apply(false, pa, m);
                self.apply(true, pb, keep)
            }
            // prog(φ W ψ) = prog(ψ) ∨ (prog(φ) ∧ φ W ψ)
            Node::W(a, b) => {
                let pb = self.prog_diagram(b);
                let pa = self.prog_diagram(a);
                let m = me(self);
                let keep = self.apply(true, pa, m);
                self.apply(false, pb, keep)
            }
        };
        self.prog_diagrams[id as usize] = r;
        r
    }

    /// δ(d, ·) as a diagram: the disjunction over the cubes of `d` of the conjunction
    /// of their atoms' progressions; its leaves are the successor states.
    pub fn state_diagram(&mut self, d: &Dnf) -> Ref {
        let mut cubes = Vec::with_capacity(d.len());
        for c in d {
            if !self.steps.spend(1 + c.len() as u64) {
                return FALSE_LEAF;
            }
            let mut cube = TRUE_LEAF;
            for &a in c {
                let pa = self.prog_diagram(a);
                cube = self.apply(true, cube, pa);
                if cube == FALSE_LEAF {
                    break;
                }
            }
            if cube == TRUE_LEAF {
                return TRUE_LEAF;
            }
            cubes.push(cube);
        }
        cubes.sort_unstable();
        cubes.dedup();
        self.or_of(&cubes)
    }

    /// The disjunction of a sorted set of diagrams, over the canonical treap of the set
    /// (the root is the element of highest priority, a hash of the element, and so on
    /// down each side): the shape depends on the set only, so sets that differ by a few
    /// elements (the states `N0 ∨ … ∨ Nk` of a nesting, the suffixes of a `U` chain)
    /// share all but O(log k) of its subtrees, which are memoised. A left-to-right fold
    /// would share only common prefixes, and it costs k applies of growing diagrams per
    /// state.
    fn or_of(&mut self, set: &[Ref]) -> Ref {
        if set.len() <= 2 {
            return set.iter().fold(FALSE_LEAF, |acc, &x| self.apply(false, acc, x));
        }
        if !self.steps.spend(set.len() as u64) {
            return FALSE_LEAF;
        }
        if let Some(&r) = self.or_memo.get(set) {
            return r;
        }
        let priority = |x: Ref| (u64::from(x).wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 32, x);
        let (root, _) =
            set.iter().enumerate().max_by_key(|&(_, &x)| priority(x)).unwrap_or((0, &0));
        let left = self.or_of(&set[..root]);
        let right = self.or_of(&set[root + 1..]);
        let mid = self.apply(false, left, set[root]);
        let r = self.apply(false, mid, right);
        if self.or_memo.len() >= MAX_APPLY_CACHE {
            self.or_memo.clear();
        }
        self.or_memo.insert(set.to_vec(), r);
        r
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
        // Each pair of cubes is merged: the steps of the product, spent before it is
        // allocated.
        let pairs = (a.len() as u64)
            .saturating_mul(size(b))
            .saturating_add((b.len() as u64).saturating_mul(size(a)));
        if !self.steps.spend(pairs) {
            return Vec::new();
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
        minimise(out, &self.steps)
    }

    fn or(&self, mut a: Dnf, b: Dnf) -> Dnf {
        if a.is_empty() {
            return b;
        }
        if b.is_empty() {
            return a;
        }
        a.extend(b);
        minimise(a, &self.steps)
    }

    pub fn dnf_of(&mut self, id: Id) -> Dnf {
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

    /// The obligation that `X φ` or `WX φ` (the atom `id`, `φ` its operand `a`) leaves
    /// the rest of the trace: `φ` on infinite words; on finite traces `φ ∧ NOT_EMPTY`
    /// for `X` (strong: the next position must exist) and `φ ∨ EMPTY` for `WX`
    /// ([`crate::finite`]).
    fn next_obligation(&mut self, id: Id, a: Id) -> Dnf {
        let d = self.dnf_of(a);
        if !self.arena.finite {
            return d;
        }
        match self.arena.nodes[id as usize] {
            Node::X(_) => self.and(&d, &vec![vec![crate::finite::NOT_EMPTY]]),
            _ => self.or(d, vec![vec![crate::finite::EMPTY]]),
        }
    }

    fn support(&self, id: Id) -> u64 {
        self.support[id as usize]
    }

    /// prog(id, letter) for any subformula (see [`Progression::prog_diagram`]).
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
            // prog(X φ) = φ (∧ NOT_EMPTY on finite traces), prog(WX φ) = φ ∨ EMPTY
            Node::X(a) | Node::WX(a) => self.next_obligation(id, a),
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
            // Finite traces only: prog(G φ) = prog(φ) ∧ G φ
            Node::G(a) => {
                let pa = self.prog(a, letter);
                self.and(&pa, &me)
            }
            // prog(φ R ψ) = prog(ψ) ∧ (prog(φ) ∨ φ R ψ)
            Node::R(a, b) => {
                let pb = self.prog(b, letter);
                let pa = self.prog(a, letter);
                let keep = self.or(pa, me);
                self.and(&pb, &keep)
            }
            // prog(φ W ψ) = prog(ψ) ∨ (prog(φ) ∧ φ W ψ)
            Node::W(a, b) => {
                let pb = self.prog(b, letter);
                let pa = self.prog(a, letter);
                let keep = self.and(&pa, &me);
                self.or(pb, keep)
            }
            // Not atoms: handled by `prog`.
            Node::True | Node::False | Node::And(_) | Node::Or(_) => Vec::new(),
        };
        self.prog_memo.insert(key, d.clone());
        d
    }

    pub fn state_support(&mut self, d: &Dnf) -> u64 {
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
    pub fn progress_state(&mut self, d: &Dnf, letter: u64) -> Dnf {
        for c in d {
            for &a in c {
                let _ = self.prog_atom_ref(a, letter);
            }
        }
        let mut acc: Dnf = Vec::new();
        'cubes: for c in d {
            if !self.steps.spend(1 + c.len() as u64) {
                return Vec::new();
            }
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

    /// The conjunction of `parts` in canonical minimal DNF, if it takes at most `limit`
    /// steps (counted apart from [`Progression::steps`]); `None` otherwise.
    pub fn and_within(&mut self, parts: &[Dnf], limit: u64) -> Option<Dnf> {
        let outer = std::mem::replace(&mut self.steps, Steps::with_limit(limit));
        let mut acc = dnf_true();
        for d in parts {
            acc = self.and(&acc, d);
            if acc.is_empty() {
                break;
            }
        }
        let within = !self.steps.exhausted();
        self.steps = outer;
        within.then_some(acc)
    }

    /// The conjunction of the obligations `parts` in Spot syntax without multiplying it
    /// out: the parts other than `true`, each parenthesised when it has several cubes,
    /// joined by `&`, cut after [`MAX_NAME`] bytes like [`Progression::name`].
    pub fn name_of_parts(&self, parts: &[Dnf]) -> String {
        if parts.iter().any(|d| d.is_empty()) {
            return "false".to_string();
        }
        let mut s = String::new();
        for d in parts.iter().filter(|d| !(d.len() == 1 && d[0].is_empty())) {
            if s.len() > MAX_NAME {
                break;
            }
            if !s.is_empty() {
                s.push_str(" & ");
            }
            if d.len() > 1 {
                s.push('(');
                s.push_str(&self.name(d));
                s.push(')');
            } else {
                s.push_str(&self.name(d));
            }
        }
        if s.is_empty() {
            return "true".to_string();
        }
        cut_name(&mut s);
        s
    }

    /// The obligation `d` in Spot syntax, cut after [`MAX_NAME`] bytes (with `…`), so
    /// that naming the states of a large formula costs at most its size per state.
    pub fn name(&self, d: &Dnf) -> String {
        if d.is_empty() {
            return "false".to_string();
        }
        let mut s = String::new();
        for (i, c) in d.iter().enumerate() {
            if s.len() > MAX_NAME {
                break;
            }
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
                if s.len() > MAX_NAME {
                    break;
                }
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
        cut_name(&mut s);
        s
    }
}

/// Cuts a name after [`MAX_NAME`] bytes (on a character boundary), marking the cut `…`.
fn cut_name(s: &mut String) {
    if s.len() > MAX_NAME {
        let mut cut = MAX_NAME;
        while !s.is_char_boundary(cut) {
            cut -= 1;
        }
        s.truncate(cut);
        s.push('…');
    }
}
