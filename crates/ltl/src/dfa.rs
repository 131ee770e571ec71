//! The deterministic finite automaton of a co-safe formula's good prefixes.
//!
//! Storage: a dense transition table `delta[q * n_letters + letter_idx]`. The alphabet is
//! either every valuation of the formula's atomic propositions (`letters == None`, and a
//! letter's index is its bit pattern) or an explicit sorted list of letters (the label sets
//! an MDP actually has), which keeps the table small when the formula has many APs.
//!
//! ```text
//!             letter 0   letter 1   ...   letter m-1
//!   state 0 [  q'        q'               q'        ]
//!   state 1 [  ...                                  ]
//! ```

use serde::{Deserialize, Serialize};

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

/// A complete DFA whose accepting states are absorbing (paper Sec. 2.2).
#[derive(Clone, Debug, PartialEq)]
pub struct Dfa {
    /// Atomic propositions, in the order of the bits of a [`Letter`].
    pub(crate) aps: Vec<String>,
    /// `None`: the full alphabet 2^AP, letter index = bit pattern. `Some`: the sorted letters
    /// the automaton was restricted to.
    pub(crate) letters: Option<Vec<Letter>>,
    /// Row-major transition table, `n_states × n_letters`.
    pub(crate) delta: Vec<u32>,
    /// The initial state q_I.
    pub(crate) initial: u32,
    /// `accepting[q]`: q ∈ Q_F.
    pub(crate) accepting: Vec<bool>,
    /// The rejecting trap (the obligation `false`), if the automaton has one.
    pub(crate) trap: Option<u32>,
    /// A readable name of each state: the obligation it stands for.
    pub(crate) state_names: Vec<String>,
}

impl Dfa {
    /// The atomic propositions, in bit order.
    pub fn aps(&self) -> &[String] {
        &self.aps
    }

    /// Number of states |Q|.
    pub fn n_states(&self) -> usize {
        self.accepting.len()
    }

    /// Number of letters the transition table is defined on.
    pub fn n_letters(&self) -> usize {
        match &self.letters {
            None => 1usize << self.aps.len(),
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

    /// δ(q, ·) by letter index (see [`Dfa::letter_index`]): the fast path of the product.
    pub fn delta_idx(&self, q: DfaState, letter_idx: usize) -> DfaState {
        DfaState(self.delta[q.idx() * self.n_letters() + letter_idx])
    }
}
