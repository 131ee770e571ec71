//! The product M_φ = M × A_φ of a labelled MDP with the DFA of a co-safe formula (paper
//! Sec. 4.1), with the standard convention for the first label.
//!
//! * Initial product states: (s0, δ(q_I, L(s0))) for every s0 ∈ S_I, in the order of S_I
//!   (paper notes, "Which label the DFA reads first").
//! * T̄((s,q), a, (s', δ(q, L(s')))) = T(s, a, s'); every non-terminal product state has
//!   the rows (actions) of its base state, in the same order.
//! * Terminal product states (no rows, value 0): the accepting ones (q ∈ Q_F) and those
//!   whose base state is terminal (paper notes, "Terminal states"). The DFA's rejecting
//!   trap is *not* terminal: the agent keeps moving there, and ȳ = 0.
//! * Under finite-trace semantics (a DFA of [`ltl::Semantics::Finite`], docs/ltlf.md) an
//!   episode ends exactly at a terminal state of M, and S̄_F is the terminal product
//!   states (s, q) whose q ∈ Q_F (the DFA having read L(s)): ȳ is the probability of
//!   ending accepted. An accepting q at a non-terminal s ends nothing (a longer trace may
//!   leave acceptance again).
//! * A terminal state of M is absorbing (the paper's yellow cell): its label repeats
//!   forever, so (s, q) with s terminal is accepting when reading L(s) again and again
//!   from q reaches Q_F (for the paper's formula this never changes anything, since
//!   δ(q, L(yellow)) is already accepting or the trap; for `F (y & X y)` it does).
//! * What a failed end is, [`Terminal`] ([`Product::with_terminal`], `absorb.rs`): a
//!   terminal state outside S̄_F either stops (value 0, the default) or absorbs, keeping
//!   a self-loop whose features count.
//! * Only states reachable from the initial ones are kept, numbered by breadth-first
//!   search from the initial states, successors in row order then transition order.
//!   That numbering is the product's state order in every export of the project.
//!
//! ```text
//!   product state i ──origin──▶ (s, q)        product row r ──row_base──▶ base row
//!   (s, q) ──state_of──▶ i  (dense |S|·|Q| table, or a hash map when that is large)
//! ```
//!
//! Reach(S̄_F), the states from which acceptance is reachable with positive probability,
//! comes from a backward breadth-first search on the transition graph (petgraph).

mod absorb;

pub use absorb::{ABSORB_ACTION, Terminal};

use crate::{ActionId, Mdp, MdpError, StateId, Trajectory};
use ltl::{Dfa, DfaState};
use petgraph::graph::{DiGraph, NodeIndex};
use petgraph::visit::{Bfs, Reversed};
use std::collections::HashMap;

/// Above this many (s, q) pairs the index from pairs to product states is a hash map.
const DENSE_INDEX_LIMIT: usize = 1 << 24;

#[derive(Clone, Debug)]
enum PairIndex {
    Dense { n_q: usize, table: Vec<u32> },
    Sparse(HashMap<(u32, u32), u32>),
}

impl PairIndex {
    fn new(n_s: usize, n_q: usize) -> PairIndex {
        match n_s.checked_mul(n_q) {
            Some(n) if n <= DENSE_INDEX_LIMIT => PairIndex::Dense { n_q, table: vec![u32::MAX; n] },
            _ => PairIndex::Sparse(HashMap::new()),
        }
    }

    fn get(&self, s: u32, q: u32) -> Option<u32> {
        match self {
            PairIndex::Dense { n_q, table } => {
                if q as usize >= *n_q {
                    return None;
                }
                let v = *table.get(s as usize * n_q + q as usize)?;
                (v != u32::MAX).then_some(v)
            }
            PairIndex::Sparse(map) => map.get(&(s, q)).copied(),
        }
    }

    /// The index of (s, q), inserting `next` if absent; returns (index, inserted).
    fn get_or_insert(&mut self, s: u32, q: u32, next: u32) -> (u32, bool) {
        match self {
            PairIndex::Dense { n_q, table } => {
                let slot = &mut table[s as usize * *n_q + q as usize];
                if *slot == u32::MAX {
                    *slot = next;
                    (next, true)
                } else {
                    (*slot, false)
                }
            }
            PairIndex::Sparse(map) => {
                let mut inserted = false;
                let v = *map.entry((s, q)).or_insert_with(|| {
                    inserted = true;
                    next
                });
                (v, inserted)
            }
        }
    }
}

/// A demonstration's image h(τ) in the product: the product states visited and the
/// product rows (state–action pairs) taken, `rows[t]` at `states[t]`.
///
/// `states.len()` is `rows.len() + 1` (the last state reached, possibly terminal) or
/// `rows.len()` (the demonstration gives an action at its last state).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ProductTrajectory {
    /// Product states s̄_0, s̄_1, ….
    pub states: Vec<usize>,
    /// Product rows (s̄_t, a_t).
    pub rows: Vec<usize>,
}

impl ProductTrajectory {
    /// The demonstrated (state, row) pairs.
    pub fn pairs(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        self.states.iter().copied().zip(self.rows.iter().copied())
    }
}

/// The product M × A_φ (see the module docs).
#[derive(Clone, Debug)]
pub struct Product {
    /// The product as a labelled MDP: label of (s, q) = L(s) with the base's APs (so it
    /// can be multiplied with a second DFA).
    mdp: Mdp,
    /// (s, q) of each product state.
    origin: Vec<(StateId, DfaState)>,
    /// Product row → base row ([`absorb::NO_BASE_ROW`] for the self-loop of an
    /// absorbing state).
    row_base: Vec<u32>,
    /// The failed terminal states made absorbing ([`Terminal::Absorb`]); empty under
    /// [`Terminal::Stop`].
    absorbing: Vec<bool>,
    /// q ∈ Q_F for each product state.
    accepting: Vec<bool>,
    /// Reach(S̄_F).
    reach: Vec<bool>,
    /// The DFA.
    dfa: Dfa,
    /// Letter index of each base label set (index into the base's label-set table).
    letter_of_label: Vec<usize>,
    /// (s, q) → product state.
    index: PairIndex,
    /// L(s) of every base state (index into the base's label-set table).
    base_state_label: Vec<u32>,
    /// Names of the base states (for messages).
    base_state_names: crate::Names,
}

impl Product {
    /// Build A_φ over the label sets that occur in `base` (`opts.alphabet` is overridden)
    /// and the product with it.
    pub fn build(base: &Mdp, formula: &str, opts: &ltl::BuildOptions) -> Result<Product, MdpError> {
        let dfa = build_dfa(base, formula, opts)?;
        Product::with_dfa(base, dfa)
    }

    /// The product of `base` with an already built DFA. Every label set of `base` must be
    /// a letter of the DFA's alphabet.
    pub fn with_dfa(base: &Mdp, dfa: Dfa) -> Result<Product, MdpError> {
        let letter_of_label = letters_of_label_sets(base, &dfa)?;
        let (label_sets, _) = base.label_sets();
        let n_base = base.n_states();
        let n_q = dfa.n_states();
        let (_, state_label) = base.label_sets();
        let letter = |s: usize| letter_of_label[state_label[s] as usize];
        let q_init = dfa.initial();

        let mut index = PairIndex::new(n_base, n_q);
        let mut origin: Vec<(StateId, DfaState)> = Vec::new();
        let mut initial: Vec<u32> = Vec::with_capacity(base.n_initial());
        for s0 in base.initial() {
            let q0 = dfa.delta_idx(q_init, letter(s0));
            let next = origin.len() as u32;
            let (i, inserted) = index.get_or_insert(s0 as u32, q0.0, next);
            if inserted {
                origin.push((StateId(s0 as u32), q0));
                initial.push(i);
            }
        }

        let mut state_row_ptr = Vec::with_capacity(origin.len() + 1);
        let mut row_state = Vec::new();
        let mut row_action = Vec::new();
        let mut row_ptr = vec![0usize];
        let mut col = Vec::new();
        let mut prob = Vec::new();
        let mut row_base = Vec::new();
        let mut accepting = Vec::new();
        let mut terminal = Vec::new();

        let mut i = 0;
        while i < origin.len() {
            let (s, q) = origin[i];
            state_row_ptr.push(row_state.len());
            let ends = base.is_terminal(s.idx());
            let acc = match dfa.semantics() {
                ltl::Semantics::CoSafe => {
                    dfa.is_accepting(q) || (ends && absorbing_accepts(&dfa, q, letter(s.idx())))
                }
                // The episode ends here, and the DFA has read this state's label.
                ltl::Semantics::Finite => ends && dfa.is_accepting(q),
            };
            accepting.push(acc);
            let term = acc || ends;
            terminal.push(term);
            if !term {
                for r in base.rows(s.idx()) {
                    row_state.push(i as u32);
                    row_action.push(base.row_action(r).0);
                    row_base.push(r as u32);
                    let (targets, probs) = base.transitions(r);
                    for (&t, &p) in targets.iter().zip(probs) {
                        let q2 = dfa.delta_idx(q, letter(t as usize));
                        let next = origin.len() as u32;
                        let (j, inserted) = index.get_or_insert(t, q2.0, next);
                        if inserted {
                            origin.push((StateId(t), q2));
                        }
                        col.push(j);
                        prob.push(p);
                    }
                    row_ptr.push(col.len());
                }
            }
            i += 1;
        }
        let n_states = origin.len();
        state_row_ptr.push(row_state.len());
        // Grown state by state: give back what the doublings left over (up to half of
        // each array, tens of megabytes on large products).
        for v in [&mut row_state, &mut row_action, &mut col, &mut row_base] {
            v.shrink_to_fit();
        }
        prob.shrink_to_fit();
        row_ptr.shrink_to_fit();
        state_row_ptr.shrink_to_fit();
        origin.shrink_to_fit();
        accepting.shrink_to_fit();
        terminal.shrink_to_fit();
        if n_states > u32::MAX as usize - 1 {
            return Err(MdpError::Product(format!("{n_states} product states do not fit in u32")));
        }

        let (new_sets, new_state_label) = product_labels(&origin, label_sets, state_label);
        let state_names = product_state_names(base, &origin);
        let mdp = Mdp {
            state_row_ptr,
            row_state,
            row_action,
            row_ptr,
            col,
            prob,
            action_names: base.action_names().to_vec(),
            state_names,
            aps: base.aps().to_vec(),
            label_sets: new_sets,
            state_label: new_state_label,
            initial,
            terminal,
        };
        let reach = reach_accepting(&mdp, &accepting);
        Ok(Product {
            mdp,
            origin,
            row_base,
            absorbing: Vec::new(),
            accepting,
            reach,
            dfa,
            letter_of_label,
            index,
            base_state_label: state_label.to_vec(),
            base_state_names: base.state_names().clone(),
        })
    }

    /// The product as a labelled MDP.
    pub fn mdp(&self) -> &Mdp {
        &self.mdp
    }

    /// The DFA A_φ.
    pub fn dfa(&self) -> &Dfa {
        &self.dfa
    }

    /// Number of (reachable) product states |S̄|.
    pub fn n_states(&self) -> usize {
        self.origin.len()
    }

    /// (s, q) of product state `i`.
    pub fn origin(&self, i: usize) -> (StateId, DfaState) {
        self.origin[i]
    }

    /// The base row of product row `r` (same state of M, same action); `None` for the
    /// self-loop of an absorbing state ([`Terminal::Absorb`]), which M does not have.
    pub fn row_base(&self, r: usize) -> Option<usize> {
        let b = *self.row_base.get(r)?;
        (b != absorb::NO_BASE_ROW).then_some(b as usize)
    }

    /// Whether product state `i` is accepting (q ∈ Q_F).
    pub fn is_accepting(&self, i: usize) -> bool {
        self.accepting[i]
    }

    /// Whether product state `i` ∈ Reach(S̄_F).
    pub fn can_reach_accepting(&self, i: usize) -> bool {
        self.reach[i]
    }

    /// S̄_F as a mask.
    pub fn accepting(&self) -> &[bool] {
        &self.accepting
    }

    /// Reach(S̄_F) as a mask (accepting states included).
    pub fn reach(&self) -> &[bool] {
        &self.reach
    }

    /// The product state (s, q), if it is reachable.
    pub fn state_of(&self, s: StateId, q: DfaState) -> Option<usize> {
        self.index.get(s.0, q.0).map(|i| i as usize)
    }

    /// The product initial state (s0, δ(q_I, L(s0))) of base state `s` (whether or not
    /// `s` is initial in M, provided that product state is reachable).
    pub fn initial_of(&self, s: StateId) -> Option<usize> {
        let q0 = self.first_dfa_state(s)?;
        self.state_of(s, q0)
    }

    /// δ(q_I, L(s)): the DFA state after reading the first label.
    fn first_dfa_state(&self, s: StateId) -> Option<DfaState> {
        let li = *self.letter_of_label.get(*self.base_label(s)? as usize)?;
        Some(self.dfa.delta_idx(self.dfa.initial(), li))
    }

    fn base_label(&self, s: StateId) -> Option<&u32> {
        self.base_state_label.get(s.idx())
    }

    /// h(τ) for each demonstration: the run of the DFA alongside the demonstration,
    /// starting at (s_0, δ(q_I, L(s_0))) and following
    /// (s_{t+1}, δ(q_t, L(s_{t+1}))).
    ///
    /// A demonstration that goes on after the product reaches an accepting (terminal)
    /// state is cut there: the accepting state is its last state and the later steps are
    /// not demonstrated pairs of the product. Steps are checked against T (through
    /// T̄ = T): an action that is not enabled, a step with zero probability, or an action
    /// at a terminal base state is an error naming the trajectory and the step.
    pub fn lift(&self, demos: &[Trajectory]) -> Result<Vec<ProductTrajectory>, MdpError> {
        demos.iter().map(|d| self.lift_one(d)).collect()
    }

    fn lift_one(&self, d: &Trajectory) -> Result<ProductTrajectory, MdpError> {
        let err = |step: usize, message: String| MdpError::Trajectory {
            name: d.name.clone(),
            step,
            message,
        };
        d.check_lengths()?;
        let n_base = self.base_state_label.len();
        let base_name = |s: StateId| -> String {
            self.base_state_names.get(s.idx()).map_or_else(|| format!("#{}", s.0), str::to_owned)
        };
        let action_name = |a: ActionId| -> String {
            self.mdp.action_names.get(a.idx()).cloned().unwrap_or_else(|| format!("#{}", a.0))
        };
        let s0 = d.states[0];
        if s0.idx() >= n_base {
            return Err(err(0, format!("state index {} is out of range", s0.0)));
        }
        let Some(mut i) = self.initial_of(s0) else {
            return Err(err(
                0,
                format!(
                    "the product state of the first state {} is not reachable from the initial states; start at an initial state",
                    base_name(s0)
                ),
            ));
        };
        let mut out = ProductTrajectory { states: vec![i], rows: Vec::new() };
        for (t, &a) in d.actions.iter().enumerate() {
            if self.accepting[i] {
                break;
            }
            let s = d.states[t];
            if self.mdp.is_terminal(i) {
                return Err(err(
                    t,
                    format!(
                        "action {} at terminal state {}; end the trajectory there",
                        action_name(a),
                        base_name(s)
                    ),
                ));
            }
            let Some(r) = self.mdp.row_of(i, a) else {
                return Err(err(
                    t,
                    format!("action {} is not enabled at state {}", action_name(a), base_name(s)),
                ));
            };
            out.rows.push(r);
            let Some(&s_next) = d.states.get(t + 1) else {
                break;
            };
            let (targets, _) = self.mdp.transitions(r);
            let Some(&j) = targets.iter().find(|&&j| self.origin[j as usize].0 == s_next) else {
                return Err(err(
                    t,
                    format!(
                        "T({}, {}, {}) = 0: the step has zero probability",
                        base_name(s),
                        action_name(a),
                        base_name(s_next)
                    ),
                ));
            };
            i = j as usize;
            out.states.push(i);
        }
        Ok(out)
    }
}

/// `opts` with the alphabet of `base`: its label sets, each as the names of its
/// propositions (what [`build_dfa`] builds the DFA over).
pub fn dfa_options(base: &Mdp, opts: &ltl::BuildOptions) -> ltl::BuildOptions {
    let (label_sets, _) = base.label_sets();
    let alphabet: Vec<Vec<String>> = label_sets
        .iter()
        .map(|set| set.iter().map(|&p| base.aps()[p as usize].clone()).collect())
        .collect();
    ltl::BuildOptions { alphabet: Some(alphabet), ..opts.clone() }
}

/// The DFA of `formula` over the label sets that occur in `base` (`opts.alphabet` is
/// replaced by them).
pub fn build_dfa(base: &Mdp, formula: &str, opts: &ltl::BuildOptions) -> Result<Dfa, MdpError> {
    Dfa::build(formula, &dfa_options(base, opts)).map_err(|e| match e {
        e if e.is_budget() => MdpError::Budget { what: "formula".into(), message: e.to_string() },
        // A task file may read it on finite traces instead.
        ltl::LtlError::NotCoSafe { .. } => MdpError::Formula {
            what: "formula".into(),
            message: format!(
                "{}\n`semantics: Ltlf` (a task file's) reads it on finite traces (LTLf; \
                 docs/ltlf.md), where an episode ends at a terminal state",
                e.render(formula)
            ),
        },
        _ => MdpError::Formula { what: "formula".into(), message: e.render(formula) },
    })
}

/// Whether reading the letter `li` forever from `q` reaches Q_F (the sequence
/// q, δ(q, l), δ(δ(q, l), l), … either enters Q_F, which is absorbing, or cycles).
fn absorbing_accepts(dfa: &Dfa, mut q: DfaState, li: usize) -> bool {
    for _ in 0..=dfa.n_states() {
        if dfa.is_accepting(q) {
            return true;
        }
        let next = dfa.delta_idx(q, li);
        if next == q {
            return false;
        }
        q = next;
    }
    false
}

/// Reach(S̄_F): breadth-first search from the accepting states on the reversed transition
/// graph (petgraph's [`Bfs`] over [`Reversed`]); iterative, so it handles any size.
pub fn reach_accepting(mdp: &Mdp, accepting: &[bool]) -> Vec<bool> {
    let n = mdp.n_states();
    let mut g: DiGraph<(), (), u32> = DiGraph::with_capacity(n, mdp.n_transitions());
    for _ in 0..n {
        g.add_node(());
    }
    for r in 0..mdp.n_rows() {
        let from = NodeIndex::new(mdp.row_state(r));
        for &t in mdp.transitions(r).0 {
            g.add_edge(from, NodeIndex::new(t as usize), ());
        }
    }
    let rev = Reversed(&g);
    let mut reach = vec![false; n];
    let mut bfs = Bfs::new(rev, NodeIndex::new(0));
    bfs.stack.clear();
    bfs.discovered.clear();
    for (i, &acc) in accepting.iter().enumerate() {
        if acc {
            bfs.discovered.insert(i);
            bfs.stack.push_back(NodeIndex::new(i));
        }
    }
    while let Some(v) = bfs.next(rev) {
        reach[v.index()] = true;
    }
    reach
}

/// The names of the product states, `"<base name>,q<k>"` for (s, q), packed; their length
/// is counted first, so that the text is made once at its size (not grown by doubling
/// and shrunk: 64 MB of text at N = 1000).
fn product_state_names(base: &Mdp, origin: &[(StateId, DfaState)]) -> crate::Names {
    let bytes: usize = origin
        .iter()
        .map(|&(s, q)| {
            base.state_name(s.idx()).len() + 2 + q.0.checked_ilog10().map_or(1, |d| d as usize + 1)
        })
        .sum();
    let mut names = crate::Names::with_capacity(origin.len(), bytes);
    for &(s, q) in origin {
        names.push_fmt(format_args!("{},q{}", base.state_name(s.idx()), q.0));
    }
    names
}

/// The DFA's letter index of each label set of `base`; a label set that is not a letter
/// of the DFA's alphabet is an error.
fn letters_of_label_sets(base: &Mdp, dfa: &Dfa) -> Result<Vec<usize>, MdpError> {
    let (label_sets, _) = base.label_sets();
    let mut letter_of_label = Vec::with_capacity(label_sets.len());
    for set in label_sets {
        let names = set.iter().map(|&p| base.aps()[p as usize].as_str());
        let letter = dfa.letter_of(names.clone());
        match dfa.letter_index(letter) {
            Some(li) => letter_of_label.push(li),
            None => {
                let shown: Vec<&str> = names.collect();
                return Err(MdpError::Product(format!(
                    "the label set {{{}}} of the MDP is not in the DFA's alphabet; build the DFA over the MDP's label sets",
                    shown.join(", ")
                )));
            }
        }
    }
    Ok(letter_of_label)
}

/// The labels of the product's states, L̄(s, q) = L(s), keeping only the label sets that
/// occur (in the order they first occur): the sets and each state's index into them.
fn product_labels(
    origin: &[(StateId, DfaState)],
    label_sets: &[Vec<u32>],
    state_label: &[u32],
) -> (Vec<Vec<u32>>, Vec<u32>) {
    let mut remap = vec![u32::MAX; label_sets.len()];
    let mut new_sets: Vec<Vec<u32>> = Vec::new();
    let mut new_state_label = Vec::with_capacity(origin.len());
    for &(s, _) in origin {
        let l = state_label[s.idx()] as usize;
        if remap[l] == u32::MAX {
            remap[l] = new_sets.len() as u32;
            new_sets.push(label_sets[l].clone());
        }
        new_state_label.push(remap[l]);
    }
    (new_sets, new_state_label)
}
