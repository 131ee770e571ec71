//! From a formula to its minimal complete DFA: negation normal form over hash-consed
//! subformulas ([`crate::arena`]), the syntactic co-safety check, exploration of the
//! states reachable by progression ([`crate::progress`]), then the attractor, Moore
//! minimisation and the quotient ([`crate::minimise`]). On finite traces
//! ([`Semantics::Finite`]) there is no co-safety check and no attractor: a state is
//! accepting when its obligation holds at the end of the trace ([`crate::finite`]).
//!
//! Over the full alphabet 2^AP the exploration is symbolic: each state's transitions are
//! one decision diagram ([`crate::diagram`]) whose leaves are its distinct successors,
//! and nothing is ever stored per letter: the minimal automaton keeps one relabelled
//! diagram per state.
//! Over an explicit alphabet (the label sets of an MDP) each state is progressed once per
//! distinct letter projected on the state's support, and only those letters are read.
//!
//! The budget ([`BuildOptions`]): at most `max_states` raw states (checked as each is
//! found, before its transitions are computed), and at most `max_table_entries` entries
//! of 4 bytes for an explicit alphabet's transition table and for the symbolic
//! construction's diagram nodes (checked before the table is allocated and as nodes are
//! made). `max_states`
//! also bounds the bytes of the states' formulas ([`crate::STORE_BYTES_PER_STATE`] per
//! state) and the steps of work on them ([`crate::STEPS_PER_STATE`] per state), both
//! counted inside the progression as the formulas are made (from the initial state's
//! DNF on) and checked after each state's successors: every loop of the progression
//! stops once a budget is spent, and the error names it.

use crate::arena::{Arena, Nnf, Node, check_co_safe};
use crate::dfa::{BuildOptions, Dfa, Letter, Semantics, Table};
use crate::diagram::Marks;
use crate::error::LtlError;
use crate::minimise::{DenseRows, DiagramRows, Quotient, Rows, minimise, minimise_as};
use crate::parse::{Kind, Spanned};
use crate::progress::{Dnf, Exceeded, Progression};
use rustc_hash::FxHashMap as FxMap;
use std::collections::BTreeSet;

/// Most APs of a letter (a `u64` bit set).
const MAX_APS: usize = 64;

fn collect_aps(t: &Spanned, set: &mut BTreeSet<String>) {
    if let Kind::Ap(a) = &t.kind {
        set.insert(a.clone());
    }
    for k in &t.kids {
        collect_aps(k, set);
    }
}

/// The error for a transition table (or construction) over the entry budget.
pub(crate) fn over_budget(what: String, needed: u128, opts: &BuildOptions) -> LtlError {
    LtlError::TooManyEntries { what, needed, limit: opts.max_table_entries }
}

/// Checks that a table of `states × letters` entries fits the budget.
fn check_table(states: usize, letters: u128, opts: &BuildOptions) -> Result<(), LtlError> {
    let needed = states as u128 * letters;
    if needed > opts.max_table_entries as u128 {
        return Err(over_budget(
            format!("the transition table of {states} states × {letters} letters"),
            needed,
            opts,
        ));
    }
    Ok(())
}

/// Appends to `out` the indices (in the sorted `aps`) of the APs of `t` not `seen` yet,
/// in order of first appearance, left to right.
fn appearance(t: &Spanned, aps: &[String], seen: &mut [bool], out: &mut Vec<u32>) {
    if let Kind::Ap(a) = &t.kind {
        if let Ok(i) = aps.binary_search(a) {
            if !seen[i] {
                seen[i] = true;
                out.push(i as u32);
            }
        }
    }
    for k in &t.kids {
        appearance(k, aps, seen, out);
    }
}

/// The whole construction from a spanned tree, with the APs' order of first appearance
/// for factored guards ([`Dfa::guard_order`]).
pub(crate) fn build_spanned(
    t: &Spanned,
    semantics: Semantics,
    opts: &BuildOptions,
) -> Result<Dfa, LtlError> {
    let mut dfa = build_unordered(t, semantics, opts)?;
    let mut seen = vec![false; dfa.aps.len()];
    appearance(t, &dfa.aps, &mut seen, &mut dfa.guard_order.0);
    Ok(dfa)
}

/// The construction from a spanned tree.
fn build_unordered(
    t: &Spanned,
    semantics: Semantics,
    opts: &BuildOptions,
) -> Result<Dfa, LtlError> {
    let mut set = BTreeSet::new();
    collect_aps(t, &mut set);
    let aps: Vec<String> = set.into_iter().collect();
    if aps.len() > MAX_APS {
        return Err(LtlError::TooManyAps {
            n_aps: aps.len(),
            limit: MAX_APS,
            what: "a letter".to_string(),
            fix: "split the formula".to_string(),
        });
    }
    let letters: Option<Vec<Letter>> = match &opts.alphabet {
        // No table over the full alphabet: its transitions stay diagrams.
        None => None,
        Some(sets) => {
            let mut ls: Vec<Letter> = sets
                .iter()
                .map(|names| {
                    let mut bits = 0u64;
                    for n in names {
                        if let Ok(i) = aps.binary_search(n) {
                            bits |= 1 << i;
                        }
                    }
                    Letter(bits)
                })
                .collect();
            ls.sort_unstable();
            ls.dedup();
            if ls.is_empty() {
                return Err(LtlError::EmptyAlphabet);
            }
            Some(ls)
        }
    };

    let mut arena = Arena::new(aps.clone(), semantics);
    let root = Nnf { arena: &mut arena, memo: FxMap::default() }.go(t, false, None);
    if semantics == Semantics::CoSafe {
        check_co_safe(&arena, root)?;
    }
    if letters.is_none() {
        if let Node::And(kids) = &arena.nodes[root as usize] {
            let kids = kids.clone();
            return crate::compose::build_conjunction(arena, &kids, aps, semantics, opts);
        }
    }
    let mut pg = Progression::new(arena);
    // The successor formulas get STORE_BYTES_PER_STATE bytes per state of the budget: one
    // state's diagram can have 2^|AP| leaves (`F p1 & … & F p20` from its initial state),
    // and the leaves are counted as states only once it is built. The work on the states'
    // formulas gets STEPS_PER_STATE steps per state: a state can be a DNF of 2^k cubes
    // (`F(X a) & … & F(X^k a)`), made (and minimised) before it is a state.
    pg.store_limit = store_limit(opts);
    pg.steps.limit = steps_limit(opts);
    let init = pg.dnf_of(root);
    if let Some(e) = pg.exceeded() {
        return Err(exceeded(e, 0, &pg, opts));
    }
    match letters {
        None => build_symbolic(&mut pg, aps, init, semantics, opts, true),
        Some(ls) => build_per_letter(pg, aps, ls, init, semantics, opts),
    }
}

/// The bytes of successor formulas the budget allows ([`crate::STORE_BYTES_PER_STATE`]
/// per state of `max_states`).
pub(crate) fn store_limit(opts: &BuildOptions) -> usize {
    opts.max_states.saturating_mul(crate::STORE_BYTES_PER_STATE)
}

/// The steps of work the budget allows ([`crate::STEPS_PER_STATE`] per state of
/// `max_states`).
pub(crate) fn steps_limit(opts: &BuildOptions) -> u64 {
    (opts.max_states as u64).saturating_mul(crate::STEPS_PER_STATE)
}

/// Whether the raw state `d` is accepting: it is `true` (co-safe; the attractor adds the
/// states that cannot avoid acceptance), or it holds at the end of the trace (finite).
fn accepts(pg: &Progression, d: &Dnf, semantics: Semantics) -> bool {
    match semantics {
        Semantics::CoSafe => is_true(d),
        Semantics::Finite => crate::finite::dnf_holds_at_end(&pg.arena, d),
    }
}

/// The name of a state of the minimal automaton whose representative is the raw state
/// `d`: its obligation, or `true` for a co-safe accepting state.
pub(crate) fn state_name(
    pg: &Progression,
    d: &Dnf,
    accepting: bool,
    semantics: Semantics,
) -> String {
    if accepting && semantics == Semantics::CoSafe { "true".to_string() } else { pg.name(d) }
}

/// The error for the `max_states + 1`-th raw state.
pub(crate) fn too_many_states(opts: &BuildOptions) -> LtlError {
    LtlError::TooManyStates { limit: opts.max_states }
}

/// The error for a budget of the progression exceeded while state `state`'s successors
/// (or the initial state, 0) were computed.
pub(crate) fn exceeded(
    e: Exceeded,
    state: usize,
    pg: &Progression,
    opts: &BuildOptions,
) -> LtlError {
    match e {
        Exceeded::Store => LtlError::TooManySuccessors { state, limit: opts.max_states },
        Exceeded::Steps => {
            LtlError::TooMuchWork { state, steps: pg.steps.limit, limit: opts.max_states }
        }
    }
}

/// Full alphabet: one decision diagram of successors per raw state; on finite traces
/// the initial state's don't-care is taken only if `merge_initial` ([`minimise_as`]).
pub(crate) fn build_symbolic(
    pg: &mut Progression,
    aps: Vec<String>,
    init: Dnf,
    semantics: Semantics,
    opts: &BuildOptions,
    merge_initial: bool,
) -> Result<Dfa, LtlError> {
    // Raw states are the DNFs (leaf values) reached; `state_of_leaf` is their inverse.
    let mut leaf_of_state: Vec<u32> = vec![pg.intern(init)];
    let mut state_of_leaf: Vec<u32> = Vec::new();
    let mut roots = Vec::new();
    let mut succ: Vec<Vec<u32>> = Vec::new();
    let (mut marks, mut leaves) = (Marks::default(), Vec::new());
    let mut q = 0;
    while q < leaf_of_state.len() {
        let d = pg.dnfs[leaf_of_state[q] as usize].clone();
        let root = pg.state_diagram(&d);
        if let Some(e) = pg.exceeded() {
            return Err(exceeded(e, q, pg, opts));
        }
        if pg.diagrams.len() > opts.max_table_entries {
            return Err(over_budget(
                "the symbolic construction's store of decision-diagram nodes".to_string(),
                pg.diagrams.len() as u128,
                opts,
            ));
        }
        if state_of_leaf.len() < pg.dnfs.len() {
            state_of_leaf.resize(pg.dnfs.len(), u32::MAX);
        }
        state_of_leaf[leaf_of_state[q] as usize] = q as u32;
        pg.diagrams.leaves(root, &mut marks, q as u32, &mut leaves);
        let mut row = Vec::with_capacity(leaves.len());
        for &v in &leaves {
            if state_of_leaf[v as usize] == u32::MAX {
                if leaf_of_state.len() >= opts.max_states {
                    return Err(too_many_states(opts));
                }
                state_of_leaf[v as usize] = leaf_of_state.len() as u32;
                leaf_of_state.push(v);
            }
            row.push(state_of_leaf[v as usize]);
        }
        roots.push(root);
        succ.push(row);
        q += 1;
    }
    let accepting: Vec<bool> =
        leaf_of_state.iter().map(|&v| accepts(pg, &pg.dnfs[v as usize], semantics)).collect();
    pg.drop_caches();
    let diagrams = std::mem::take(&mut pg.diagrams);
    let names_of = |quot: &Quotient| -> Vec<String> {
        quot.reps
            .iter()
            .map(|&q| {
                state_name(pg, &pg.dnfs[leaf_of_state[q] as usize], quot.accepting[q], semantics)
            })
            .collect()
    };
    let mut rows = DiagramRows::new(&diagrams, roots, state_of_leaf, leaf_of_state.clone(), succ);
    let quot = minimise_as(&mut rows, accepting, semantics, merge_initial);
    let names = names_of(&quot);
    let (nodes, roots) = rows.table(&quot);
    let table = Table::Diagrams { nodes, roots };
    Ok(finish(aps, None, &rows, table, quot, names, semantics))
}

/// Explicit alphabet: each state progressed once per distinct letter on its support.
fn build_per_letter(
    mut pg: Progression,
    aps: Vec<String>,
    ls: Vec<Letter>,
    init: Dnf,
    semantics: Semantics,
    opts: &BuildOptions,
) -> Result<Dfa, LtlError> {
    let m = ls.len();
    pg.charge_store(&init);
    let mut states: Vec<Dnf> = vec![init.clone()];
    let mut index: FxMap<Dnf, u32> = FxMap::default();
    index.insert(init, 0);
    let mut delta: Vec<u32> = Vec::new();
    let mut q = 0;
    while q < states.len() {
        check_table(q + 1, m as u128, opts)?;
        let d = states[q].clone();
        let support = pg.state_support(&d);
        let mut seen: FxMap<u64, u32> = FxMap::default();
        for l in &ls {
            let key = l.0 & support;
            let s = match seen.get(&key) {
                Some(&s) => s,
                None => {
                    let succ = pg.progress_state(&d, key);
                    if let Some(e) = pg.exceeded() {
                        return Err(exceeded(e, q, &pg, opts));
                    }
                    let s = match index.get(&succ) {
                        Some(&s) => s,
                        None => {
                            if states.len() >= opts.max_states {
                                return Err(too_many_states(opts));
                            }
                            pg.charge_store(&succ);
                            if let Some(e) = pg.exceeded() {
                                return Err(exceeded(e, q, &pg, opts));
                            }
                            let s = states.len() as u32;
                            states.push(succ.clone());
                            index.insert(succ, s);
                            s
                        }
                    };
                    seen.insert(key, s);
                    s
                }
            };
            delta.push(s);
        }
        q += 1;
    }
    let accepting: Vec<bool> = states.iter().map(|d| accepts(&pg, d, semantics)).collect();
    let mut rows = DenseRows::new(delta, m);
    let quot = minimise(&mut rows, accepting, semantics);
    let names = quot
        .reps
        .iter()
        .map(|&q| state_name(&pg, &states[q], quot.accepting[q], semantics))
        .collect();
    check_table(quot.reps.len(), rows.n_letters() as u128, opts)?;
    let table = Table::Dense(rows.table(&quot));
    Ok(finish(aps, Some(ls), &rows, table, quot, names, semantics))
}

fn is_true(d: &Dnf) -> bool {
    d.len() == 1 && d[0].is_empty()
}

/// Assembles the minimal automaton from its transitions `table`.
fn finish(
    aps: Vec<String>,
    letters: Option<Vec<Letter>>,
    rows: &impl Rows,
    table: Table,
    quot: Quotient,
    names: Vec<String>,
    semantics: Semantics,
) -> Dfa {
    let succ = quot.successors(rows);
    let accepting: Vec<bool> = quot.reps.iter().map(|&q| quot.accepting[q]).collect();
    let mut dfa = Dfa::assemble_with(aps, letters, table, 0, accepting, names, &succ);
    dfa.semantics = semantics;
    dfa
}
