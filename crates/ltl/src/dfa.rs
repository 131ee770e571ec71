//! The deterministic finite automaton of a co-safe formula's good prefixes.
//!
//! Storage ([`Table`]): over an explicit sorted list of letters (the label sets an MDP
//! actually has, `letters == Some`), a dense transition table `delta[q * n_letters +
//! letter_idx]`; over every valuation of the formula's atomic propositions (`letters ==
//! None`, a letter's index is its bit pattern), one decision diagram per state whose
//! leaves are its successors ([`crate::diagram`]), so that memory follows the distinct
//! edges and not the 2^|AP| letters, and the guards of the exports are read from the
//! diagrams ([`crate::export`]). A hand-built automaton ([`Dfa::from_parts`]) keeps the
//! dense table it was given.
//!
//! ```text
//!             letter 0   letter 1   ...   letter m-1
//!   state 0 [  q'        q'               q'        ]      dense
//!   state 1 [  ...                                  ]
//!
//!   state 0 ─▶ root ─▶ p1 ─▶ p0 ─▶ leaves q', q'', …       diagrams
//! ```

use crate::diagram::{Diagrams, Ref};
use crate::error::LtlError;
use crate::formula::Formula;
use crate::parse::{Spanned, parse_spanned};
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// A state of a [`Dfa`].
#[derive(Copy, Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct DfaState(pub u32);

impl DfaState {
    /// The state as an index into per-state tables.
    pub fn idx(self) -> usize {
        self.0 as usize
    }
}

/// A letter of the alphabet 2^AP: the set of atomic propositions that hold, as a bit set
/// over the DFA's [`Dfa::aps`] (bit `i` is `aps[i]`). At most 64 APs.
#[derive(Copy, Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct Letter(pub u64);

impl Letter {
    /// Whether AP number `i` holds in this letter.
    pub fn contains(self, i: usize) -> bool {
        i < 64 && (self.0 >> i) & 1 == 1
    }
}

/// Which words a formula is read on, and so which DFA [`Dfa::build_as`] makes.
///
/// Both DFAs read the label of every visited state, the first state's included: a run
/// starts at [`Dfa::initial`] before anything is read, and the state after reading the
/// labels `L(s₀) L(s₁) … L(sₙ)` is δ*(q_I, L(s₀)…L(sₙ)) (the product of `mdp` starts at
/// (s₀, δ(q_I, L(s₀)))).
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Semantics {
    /// Infinite words and their good prefixes (paper Sec. 2.2): the formula must be
    /// syntactically co-safe, a state is accepting once every continuation satisfies
    /// the formula, and accepting states are absorbing.
    #[default]
    #[serde(rename = "co-safe")]
    CoSafe,
    /// LTLf, finite non-empty traces (De Giacomo and Vardi 2013): every operator, `X`
    /// strong next (false at the last position), `WX` weak next (true there), and a
    /// trace satisfies the formula when the state reached after reading all of it is
    /// accepting. Accepting states are not absorbing in general, and the acceptance of the
    /// initial state, which only the empty word (not a trace) ends in, is a don't-care.
    #[serde(rename = "ltlf")]
    Finite,
}

impl Semantics {
    /// The name the command line and the JSON export give it: `co-safe` or `ltlf`.
    pub fn name(self) -> &'static str {
        match self {
            Semantics::CoSafe => "co-safe",
            Semantics::Finite => "ltlf",
        }
    }

    /// The semantics named `co-safe` or `ltlf` ([`Semantics::name`]).
    pub fn from_name(name: &str) -> Option<Semantics> {
        [Semantics::CoSafe, Semantics::Finite].into_iter().find(|s| s.name() == name)
    }
}

/// The transition function of a [`Dfa`].
#[derive(Clone, Debug)]
pub(crate) enum Table {
    /// Row-major, `n_states × n_letters`.
    Dense(Vec<u32>),
    /// Full alphabet: `roots[q]` is δ(q, ·), its leaves the successor states, in `nodes`
    /// (frozen: no node is made after the construction).
    Diagrams { nodes: Diagrams, roots: Vec<Ref> },
}

impl PartialEq for Table {
    fn eq(&self, other: &Table) -> bool {
        match (self, other) {
            (Table::Dense(a), Table::Dense(b)) => a == b,
            (Table::Diagrams { nodes: a, roots: ra }, Table::Diagrams { nodes: b, roots: rb }) => {
                ra.len() == rb.len() && ra.iter().zip(rb).all(|(&x, &y)| a.same_function(x, b, y))
            }
            _ => false,
        }
    }
}

/// A complete DFA: under [`Semantics::CoSafe`] (every automaton but those of
/// [`Dfa::build_as`] with [`Semantics::Finite`]) its accepting states are absorbing
/// (paper Sec. 2.2); under [`Semantics::Finite`] a trace is accepted when it ends in an
/// accepting state.
#[derive(Clone, Debug, PartialEq)]
pub struct Dfa {
    /// Atomic propositions, in the order of the bits of a [`Letter`].
    pub(crate) aps: Vec<String>,
    /// `None`: the full alphabet 2^AP, letter index = bit pattern. `Some`: the sorted letters
    /// the automaton was restricted to.
    pub(crate) letters: Option<Vec<Letter>>,
    /// The transitions: a dense table over a restricted alphabet (or a hand-built
    /// automaton's), diagrams over the full one.
    pub(crate) table: Table,
    /// The initial state q_I.
    pub(crate) initial: u32,
    /// `accepting[q]`: q ∈ Q_F.
    pub(crate) accepting: Vec<bool>,
    /// The rejecting trap (the obligation `false`), if the automaton has one.
    pub(crate) trap: Option<u32>,
    /// A readable name of each state: the obligation it stands for.
    pub(crate) state_names: Vec<String>,
    /// `dist[q]`: length of the shortest word from q to an accepting state, `u32::MAX`
    /// when there is none.
    pub(crate) dist: Vec<u32>,
    /// How acceptance is read.
    pub(crate) semantics: Semantics,
    /// The variable order of factored guards' BDDs ([`crate::GuardForm::Factored`]): AP
    /// indices in their order of first appearance in the formula, a classic BDD order
    /// that keeps the APs of one subformula together where the AP order (sorted by name)
    /// may not. The first is tested last, as the diagrams test the highest AP index
    /// first: where the names sort in the order they appear (`a`, `b`, …; `p1`, `p2`,
    /// …), it is the AP order and no diagram is converted. Empty for the AP order (a
    /// hand-built automaton).
    pub(crate) guard_order: GuardOrder,
}

/// [`Dfa::guard_order`]: how factored guards are written, not part of the automaton, so
/// two automata that differ only in it are equal (the same formula with its APs named
/// in another order, say).
#[derive(Clone, Debug, Default)]
pub(crate) struct GuardOrder(pub Vec<u32>);

impl PartialEq for GuardOrder {
    fn eq(&self, _: &GuardOrder) -> bool {
        true
    }
}

/// Options of [`Dfa::build`], with its budget.
///
/// The budget bounds the construction's work and memory before they are spent: at most
/// `max_states` states of the raw (unminimised) automaton, each counted when first
/// reached and before its transitions are computed, and at most `max_table_entries`
/// entries (4 bytes each) for the dense transition table of an explicit alphabet
/// (states × letters, of the raw automaton as it grows and of the minimal one before it
/// is allocated) and for the nodes of the symbolic construction's decision diagrams
/// (the full alphabet 2^AP, where no table of letters is ever made, so the number of APs
/// is limited only by the 64 bits of a [`Letter`]). `max_states` also gives the
/// states' formulas their memory ([`STORE_BYTES_PER_STATE`]) and the work on them
/// ([`STEPS_PER_STATE`]), counted as the formulas are made, so that a state whose
/// formula is huge stops the construction before it is a state; there is no other
/// limit. Exceeding one is [`LtlError::TooManyStates`], [`LtlError::TooManySuccessors`],
/// [`LtlError::TooMuchWork`] or [`LtlError::TooManyEntries`] ([`LtlError::is_budget`]),
/// whose message names the option to raise.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct BuildOptions {
    /// Most states the raw (unminimised) automaton may have before the construction stops
    /// with [`LtlError::TooManyStates`]; it also bounds the successor formulas the
    /// construction holds ([`STORE_BYTES_PER_STATE`] bytes per state, else
    /// [`LtlError::TooManySuccessors`]) and the work on them ([`STEPS_PER_STATE`] steps
    /// per state, else [`LtlError::TooMuchWork`]). Default 100 000.
    pub max_states: usize,
    /// Most entries of the transition table of an explicit alphabet (states × letters)
    /// and of the symbolic construction's diagram nodes before the construction stops
    /// with [`LtlError::TooManyEntries`]. Default 2^27 (512 MiB of table).
    pub max_table_entries: usize,
    /// `None`: build over the full alphabet 2^AP. `Some(label sets)`:
    /// each entry is the set of AP names true in one letter; names the formula does not
    /// mention are ignored, and the DFA is built and minimised over exactly the distinct
    /// projected letters ([`Dfa::restricted_letters`] returns them sorted). The
    /// construction then only ever reads these letters.
    ///
    /// Acceptance is then relative to the given letters: a state is accepting when every
    /// infinite word *over these letters* eventually meets the obligation, so the
    /// restricted DFA may accept a prefix earlier than the full one (for `F a | !b` over
    /// the single letter `{a}`, already the empty prefix). Which words over the letters
    /// satisfy the formula is unchanged, and so is every probability computed on a
    /// product whose labels are among the letters; the trap of the full DFA stays a trap.
    pub alphabet: Option<Vec<Vec<String>>>,
    /// How the formula is read: [`Semantics::CoSafe`] (the default; infinite words, the
    /// formula syntactically co-safe) or [`Semantics::Finite`] (LTLf). [`Dfa::build`]
    /// builds under it; [`Dfa::build_as`] names it instead.
    pub semantics: Semantics,
}

/// Bytes of successor formulas the symbolic construction may hold per state of the
/// budget [`BuildOptions::max_states`]: 4 KiB (400 MiB at the default 100 000 states).
/// The DFAs of the benchmarks and tests need far less (the `U` chain of 400 operands,
/// the largest, a few MiB for its 302 states).
pub const STORE_BYTES_PER_STATE: usize = 4096;

/// Steps of work on the states' formulas (their DNFs) that the construction may take per
/// state of the budget [`BuildOptions::max_states`], else [`LtlError::TooMuchWork`]:
/// 10⁹ steps at the default 100 000 states. A step is an atom of a cube read, merged or
/// copied (a cube made costs 16 more, a containment test one more, an apply of two
/// decision diagrams 16), 1–5 ns of a release build, so the default budget stops a
/// construction within about 5 s (8 s in the dev profile). The largest formulas measured
/// that build take less: `F(X a) & … & F(X¹² a)` 7.5·10⁸ steps (1 s), the `U` chain of
/// 400 operands over 7 propositions 5.9·10⁸ (2.8 s), that of the benchmarks over 4
/// propositions 3·10⁷; `F(X a) & … & F(X¹⁹ a)` (the language of `F X¹⁹ a`, but states of
/// up to 2^19 cubes) is stopped at its initial state in under a second.
pub const STEPS_PER_STATE: u64 = 10_000;

impl Default for BuildOptions {
    fn default() -> Self {
        BuildOptions {
            max_states: 100_000,
            max_table_entries: 1 << 27,
            alphabet: None,
            semantics: Semantics::CoSafe,
        }
    }
}

impl Dfa {
    /// The atomic propositions, in bit order; for a built automaton, the formula's
    /// propositions sorted by name.
    pub fn aps(&self) -> &[String] {
        &self.aps
    }

    /// How the automaton's acceptance is read: [`Semantics::CoSafe`] (good prefixes,
    /// accepting states absorbing) or [`Semantics::Finite`] (end of the trace).
    pub fn semantics(&self) -> Semantics {
        self.semantics
    }

    /// Number of states |Q|.
    pub fn n_states(&self) -> usize {
        self.accepting.len()
    }

    /// Number of letters the automaton is defined on: 2^|AP| over the full alphabet
    /// (`usize::MAX` at 64 APs, where 2^64 does not fit), else the restricted letters.
    pub fn n_letters(&self) -> usize {
        match &self.letters {
            None => 1usize.checked_shl(self.aps.len() as u32).unwrap_or(usize::MAX),
            Some(ls) => ls.len(),
        }
    }

    /// The restricted alphabet, or `None` when the automaton is defined on all of 2^AP.
    pub fn restricted_letters(&self) -> Option<&[Letter]> {
        self.letters.as_deref()
    }

    /// The initial state q_I.
    pub fn initial(&self) -> DfaState {
        DfaState(self.initial)
    }

    /// Whether `q` ∈ Q_F.
    pub fn is_accepting(&self, q: DfaState) -> bool {
        self.accepting[q.idx()]
    }

    /// The rejecting trap state, if any (a state from which acceptance is unreachable).
    pub fn trap(&self) -> Option<DfaState> {
        self.trap.map(DfaState)
    }

    /// Whether `q` is the rejecting trap.
    pub fn is_trap(&self, q: DfaState) -> bool {
        self.trap == Some(q.0)
    }

    /// A readable name of `q` (the obligation it stands for).
    pub fn state_name(&self, q: DfaState) -> &str {
        &self.state_names[q.idx()]
    }

    /// The letter in which exactly the APs named by `true_aps` hold; names that are not
    /// APs of the formula are ignored (an MDP label may carry more propositions than the
    /// formula mentions).
    pub fn letter_of<'a>(&self, true_aps: impl IntoIterator<Item = &'a str>) -> Letter {
        let mut bits = 0u64;
        for name in true_aps {
            if let Some(i) = self.aps.iter().position(|a| a == name) {
                bits |= 1 << i;
            }
        }
        Letter(bits)
    }

    /// Index of `letter` in the transition table, or `None` if the automaton was restricted
    /// to an alphabet that does not contain it.
    pub fn letter_index(&self, letter: Letter) -> Option<usize> {
        match &self.letters {
            None => {
                let n = self.aps.len();
                (n >= 64 || letter.0 >> n == 0).then_some(letter.0 as usize)
            }
            Some(ls) => ls.binary_search(&letter).ok(),
        }
    }

    /// δ(q, letter); `None` only when `letter` is outside a restricted alphabet.
    pub fn delta(&self, q: DfaState, letter: Letter) -> Option<DfaState> {
        let li = self.letter_index(letter)?;
        Some(self.delta_idx(q, li))
    }

    /// δ(q, ·) by letter index (see [`Dfa::letter_index`]): the fast path of the product
    /// (a table look-up over a restricted alphabet, a walk of at most |AP| diagram nodes
    /// over the full one).
    pub fn delta_idx(&self, q: DfaState, letter_idx: usize) -> DfaState {
        match &self.table {
            Table::Dense(delta) => DfaState(delta[q.idx() * self.n_letters() + letter_idx]),
            Table::Diagrams { nodes, roots } => {
                DfaState(nodes.eval(roots[q.idx()], letter_idx as u64))
            }
        }
    }

    /// Length of the shortest word leading from `q` to an accepting state (0 for an
    /// accepting state); `None` when no accepting state is reachable (the trap).
    pub fn distance_to_accepting(&self, q: DfaState) -> Option<usize> {
        match self.dist.get(q.idx()) {
            Some(&d) if d != u32::MAX => Some(d as usize),
            _ => None,
        }
    }

    /// Parses `formula`, simplifies it, converts it to negation normal form, checks that
    /// it is syntactically co-safe, builds the automaton of its good prefixes by
    /// progression, makes every state from which acceptance is unavoidable accepting and
    /// minimises: the result is the minimal complete DFA of the good prefixes.
    ///
    /// [`Dfa::aps`] are the formula's propositions sorted by name (also those that
    /// simplification removes). States are numbered breadth-first: the initial state is 0,
    /// and successors are numbered in the order first met, reading states in order and
    /// letters in index order. Accepting states are absorbing; the trap (the obligation
    /// `false`), if any, is the only state from which acceptance is unreachable.
    ///
    /// ```
    /// use ltl::{BuildOptions, Dfa};
    /// let dfa = Dfa::build("F a & F b", &BuildOptions::default()).unwrap();
    /// assert_eq!(dfa.n_states(), 4);
    /// let q = dfa.delta(dfa.initial(), dfa.letter_of(["a", "b"])).unwrap();
    /// assert!(dfa.is_accepting(q));
    /// ```
    pub fn build(formula: &str, opts: &BuildOptions) -> Result<Dfa, LtlError> {
        Dfa::build_as(formula, opts.semantics, opts)
    }

    /// [`Dfa::build`] under either [`Semantics`], with the same budget and errors.
    ///
    /// Under [`Semantics::Finite`] every formula is accepted (no co-safety check), and
    /// the result is the minimal complete DFA of the formula's finite non-empty traces:
    /// progression as in co-safe mode, with `G`, `R`, `W` and `WX` progressed too, and a
    /// state accepting when its obligation holds on the empty remainder of the trace
    /// (`X φ`, `F φ`, `φ U ψ`, `φ M ψ` and propositions false there, `WX φ`, `G φ`,
    /// `φ R ψ`, `φ W ψ` true). States are numbered breadth-first as in co-safe mode and
    /// named by their obligations; the trap, if any, is named `false`. Since no trace is
    /// empty, the initial state's acceptance is chosen to make the automaton smallest
    /// (that of a state it is merged with, else whether the formula holds on the empty
    /// remainder): it says nothing about the formula. See `docs/ltlf.md`.
    ///
    /// ```
    /// use ltl::{BuildOptions, Dfa, Semantics};
    /// let dfa = Dfa::build_as("G a", Semantics::Finite, &BuildOptions::default())?;
    /// assert_eq!(dfa.n_states(), 2);
    /// let a = dfa.letter_of(["a"]);
    /// let q = dfa.delta(dfa.initial(), a).unwrap();
    /// assert!(dfa.is_accepting(q)); // the trace `a` satisfies `G a`
    /// // `X a` needs a next position: the one-letter trace `a` does not satisfy it.
    /// let x = Dfa::build_as("X a", Semantics::Finite, &BuildOptions::default())?;
    /// assert!(!x.is_accepting(x.delta(x.initial(), a).unwrap()));
    /// # Ok::<(), ltl::LtlError>(())
    /// ```
    pub fn build_as(
        formula: &str,
        semantics: Semantics,
        opts: &BuildOptions,
    ) -> Result<Dfa, LtlError> {
        let t = parse_spanned(formula)?;
        crate::build::build_spanned(&t, semantics, opts)
    }

    /// [`Dfa::build`] from a parsed formula (errors then carry no spans).
    pub fn from_formula(f: &Formula, opts: &BuildOptions) -> Result<Dfa, LtlError> {
        Dfa::from_formula_as(f, opts.semantics, opts)
    }

    /// [`Dfa::build_as`] from a parsed formula (errors then carry no spans).
    pub fn from_formula_as(
        f: &Formula,
        semantics: Semantics,
        opts: &BuildOptions,
    ) -> Result<Dfa, LtlError> {
        crate::build::build_spanned(&Spanned::from_formula(f), semantics, opts)
    }

    /// A hand-built automaton of [`Semantics::CoSafe`], for tests of other crates. `delta` is the row-major table
    /// `n_states × n_letters` (with `letters == None`, `n_letters = 2^aps.len()` and a
    /// letter's index is its bit pattern; otherwise `letters` must be sorted and distinct,
    /// over bits of `aps`). Checks the sizes, that every entry and `initial` is a state, and
    /// that accepting states are absorbing. The trap is computed: the lowest-numbered
    /// absorbing state from which no accepting state is reachable.
    pub fn from_parts(
        aps: Vec<String>,
        letters: Option<Vec<Letter>>,
        delta: Vec<u32>,
        initial: u32,
        accepting: Vec<bool>,
        state_names: Vec<String>,
    ) -> Result<Dfa, LtlError> {
        let bad = |reason: String| Err(LtlError::InvalidDfa { reason });
        let n = accepting.len();
        if n == 0 {
            return bad("no states: give at least one entry of accepting".to_string());
        }
        if aps.len() > 64 {
            return bad(format!("{} APs, at most 64 fit a letter", aps.len()));
        }
        let m = match &letters {
            None => {
                if aps.len() >= usize::BITS as usize {
                    return bad(format!(
                        "{} APs is too many for the full alphabet: give letters",
                        aps.len()
                    ));
                }
                1usize << aps.len()
            }
            Some(ls) => {
                if ls.is_empty() {
                    return bad("the letter list is empty".to_string());
                }
                if ls.windows(2).any(|w| w[0] >= w[1]) {
                    return bad("letters must be sorted and distinct".to_string());
                }
                if let Some(l) = ls.iter().find(|l| aps.len() < 64 && l.0 >> aps.len() != 0) {
                    return bad(format!(
                        "letter {:#b} sets a bit beyond the {} APs",
                        l.0,
                        aps.len()
                    ));
                }
                ls.len()
            }
        };
        if delta.len() != n * m {
            return bad(format!(
                "delta has {} entries, expected {n} states × {m} letters = {}",
                delta.len(),
                n * m
            ));
        }
        if state_names.len() != n {
            return bad(format!("{} state names for {n} states", state_names.len()));
        }
        if initial as usize >= n {
            return bad(format!("initial state {initial} is not below {n}"));
        }
        if let Some(i) = delta.iter().position(|&s| s as usize >= n) {
            return bad(format!(
                "delta of state {} letter {} is {}, not a state below {n}",
                i / m,
                i % m,
                delta[i]
            ));
        }
        for q in 0..n {
            if accepting[q] && delta[q * m..(q + 1) * m].iter().any(|&s| s as usize != q) {
                return bad(format!(
                    "accepting state {q} is not absorbing: every letter must loop on it"
                ));
            }
        }
        Ok(Dfa::assemble(aps, letters, Table::Dense(delta), initial, accepting, state_names))
    }

    /// Computes the distances to acceptance and the trap of valid parts, and names the
    /// trap `false`.
    pub(crate) fn assemble(
        aps: Vec<String>,
        letters: Option<Vec<Letter>>,
        table: Table,
        initial: u32,
        accepting: Vec<bool>,
        state_names: Vec<String>,
    ) -> Dfa {
        let n = accepting.len();
        let succ = match &table {
            Table::Dense(delta) => distinct_successors(delta, n, delta.len() / n.max(1)),
            Table::Diagrams { nodes, roots } => {
                let (mut marks, mut out) = (crate::diagram::Marks::default(), Vec::new());
                (0..n)
                    .map(|q| {
                        nodes.leaves(roots[q], &mut marks, q as u32, &mut out);
                        out.clone()
                    })
                    .collect()
            }
        };
        Dfa::assemble_with(aps, letters, table, initial, accepting, state_names, &succ)
    }

    /// [`Dfa::assemble`] given the distinct successors of each state (`succ[q]`), which
    /// spares a pass over the table.
    pub(crate) fn assemble_with(
        aps: Vec<String>,
        letters: Option<Vec<Letter>>,
        table: Table,
        initial: u32,
        accepting: Vec<bool>,
        mut state_names: Vec<String>,
        succ: &[Vec<u32>],
    ) -> Dfa {
        let n = accepting.len();
        let mut preds: Vec<Vec<u32>> = vec![Vec::new(); n];
        for (q, row) in succ.iter().enumerate() {
            for &s in row {
                preds[s as usize].push(q as u32);
            }
        }
        let mut dist = vec![u32::MAX; n];
        let mut queue = VecDeque::new();
        for q in 0..n {
            if accepting[q] {
                dist[q] = 0;
                queue.push_back(q);
            }
        }
        while let Some(s) = queue.pop_front() {
            for &p in &preds[s] {
                if dist[p as usize] == u32::MAX {
                    dist[p as usize] = dist[s] + 1;
                    queue.push_back(p as usize);
                }
            }
        }
        let trap = (0..n)
            .find(|&q| dist[q] == u32::MAX && succ[q].iter().all(|&s| s as usize == q))
            .map(|q| q as u32);
        if let Some(t) = trap {
            state_names[t as usize] = "false".to_string();
        }
        Dfa {
            aps,
            letters,
            table,
            initial,
            accepting,
            trap,
            state_names,
            dist,
            semantics: Semantics::CoSafe,
            guard_order: GuardOrder::default(),
        }
    }
}

/// The distinct successors of each row of a row-major table `n × m`, in order of first
/// letter.
pub(crate) fn distinct_successors(delta: &[u32], n: usize, m: usize) -> Vec<Vec<u32>> {
    let mut mark = vec![u32::MAX; n];
    (0..n)
        .map(|q| {
            let mut out = Vec::new();
            for &s in &delta[q * m..(q + 1) * m] {
                if mark[s as usize] != q as u32 {
                    mark[s as usize] = q as u32;
                    out.push(s);
                }
            }
            out
        })
        .collect()
}
