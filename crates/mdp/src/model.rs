//! The sparse labelled MDP: compressed rows, one row per enabled state–action pair.
//!
//! ```text
//!  state s ──state_row_ptr──▶ rows r0..r1 (one per enabled action, row_action[r])
//!  row r   ──row_ptr────────▶ transitions t0..t1: (col[t], prob[t]) = (s', T(s,a,s'))
//! ```
//!
//! A terminal state has no rows (its value is 0 and it has no actions). Labels are stored
//! as an index into a table of the distinct label sets, so "the label sets that occur in
//! the MDP" (what the DFA of the product is built over) is just that table.

use serde::{Deserialize, Serialize};
use std::ops::Range;

/// A state of an [`Mdp`].
#[derive(Copy, Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct StateId(pub u32);

impl StateId {
    /// The state as an index into per-state tables.
    pub fn idx(self) -> usize {
        self.0 as usize
    }
}

/// An action of an [`Mdp`] (an index into [`Mdp::action_names`]).
#[derive(Copy, Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct ActionId(pub u32);

impl ActionId {
    /// The action as an index.
    pub fn idx(self) -> usize {
        self.0 as usize
    }
}

/// A labelled MDP ⟨S, S_I, A, T, L⟩ stored as compressed rows. Build one with
/// [`crate::MdpBuilder`]; every row is a probability distribution (checked there). Its
/// serde form is its arrays, checked when read back (`wire.rs`): the same MDP bit for bit.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(into = "crate::wire::MdpParts", try_from = "crate::wire::MdpParts")]
pub struct Mdp {
    /// `rows(s) = state_row_ptr[s]..state_row_ptr[s+1]`; length |S| + 1.
    pub(crate) state_row_ptr: Vec<usize>,
    /// The state each row belongs to; length = number of rows.
    pub(crate) row_state: Vec<u32>,
    /// The action of each row.
    pub(crate) row_action: Vec<u32>,
    /// `transitions(r) = row_ptr[r]..row_ptr[r+1]`; length = rows + 1.
    pub(crate) row_ptr: Vec<usize>,
    /// Target state of each transition.
    pub(crate) col: Vec<u32>,
    /// Probability of each transition (> 0).
    pub(crate) prob: Vec<f64>,
    /// Names of the actions, indexed by [`ActionId`].
    pub(crate) action_names: Vec<String>,
    /// Names of the states (for messages and exports).
    pub(crate) state_names: crate::Names,
    /// Atomic propositions, indexed by the entries of `label_sets`.
    pub(crate) aps: Vec<String>,
    /// Distinct label sets (sorted AP indices), indexed by `state_label`.
    pub(crate) label_sets: Vec<Vec<u32>>,
    /// Label set of each state (index into `label_sets`).
    pub(crate) state_label: Vec<u32>,
    /// Initial states S_I.
    pub(crate) initial: Vec<u32>,
    /// `terminal[s]`: s has no actions and value 0.
    pub(crate) terminal: Vec<bool>,
}

impl Mdp {
    /// Number of states |S|.
    #[inline]
    pub fn n_states(&self) -> usize {
        self.state_row_ptr.len() - 1
    }

    /// Number of rows (enabled state–action pairs).
    #[inline]
    pub fn n_rows(&self) -> usize {
        self.row_state.len()
    }

    /// Number of transitions (nonzeros of T).
    #[inline]
    pub fn n_transitions(&self) -> usize {
        self.col.len()
    }

    /// The rows of state `s` (empty for a terminal state).
    #[inline]
    pub fn rows(&self, s: usize) -> Range<usize> {
        self.state_row_ptr[s]..self.state_row_ptr[s + 1]
    }

    /// The row pointer array, `|S| + 1` entries (for kernels that walk all states).
    #[inline]
    pub fn state_row_ptr(&self) -> &[usize] {
        &self.state_row_ptr
    }

    /// The state of row `r`.
    #[inline]
    pub fn row_state(&self, r: usize) -> usize {
        self.row_state[r] as usize
    }

    /// The action of row `r`.
    pub fn row_action(&self, r: usize) -> ActionId {
        ActionId(self.row_action[r])
    }

    /// The row of action `a` at state `s`, if `a` is enabled there.
    pub fn row_of(&self, s: usize, a: ActionId) -> Option<usize> {
        self.rows(s).find(|&r| self.row_action[r] == a.0)
    }

    /// Targets and probabilities of row `r`: T(s, a, ·).
    #[inline]
    pub fn transitions(&self, r: usize) -> (&[u32], &[f64]) {
        let t = self.row_ptr[r]..self.row_ptr[r + 1];
        (&self.col[t.clone()], &self.prob[t])
    }

    /// Row pointer into the transition arrays, rows + 1 entries.
    #[inline]
    pub fn row_ptr(&self) -> &[usize] {
        &self.row_ptr
    }

    /// Target states of all transitions (CSR column indices).
    #[inline]
    pub fn cols(&self) -> &[u32] {
        &self.col
    }

    /// Probabilities of all transitions (CSR values).
    #[inline]
    pub fn probs(&self) -> &[f64] {
        &self.prob
    }

    /// Names of the actions.
    pub fn action_names(&self) -> &[String] {
        &self.action_names
    }

    /// Name of state `s`.
    pub fn state_name(&self, s: usize) -> &str {
        &self.state_names[s]
    }

    /// Atomic propositions of the labelling.
    pub fn aps(&self) -> &[String] {
        &self.aps
    }

    /// L(s) as AP indices (sorted).
    pub fn label(&self, s: usize) -> &[u32] {
        &self.label_sets[self.state_label[s] as usize]
    }

    /// L(s) as AP names.
    pub fn label_names(&self, s: usize) -> impl Iterator<Item = &str> {
        self.label(s).iter().map(|&p| self.aps[p as usize].as_str())
    }

    /// Whether AP `name` holds at `s`.
    pub fn has_label(&self, s: usize, name: &str) -> bool {
        self.label_names(s).any(|p| p == name)
    }

    /// The distinct label sets that occur, and each state's index into them.
    pub fn label_sets(&self) -> (&[Vec<u32>], &[u32]) {
        (&self.label_sets, &self.state_label)
    }

    /// Initial states S_I.
    pub fn initial(&self) -> impl Iterator<Item = usize> + '_ {
        self.initial.iter().map(|&s| s as usize)
    }

    /// Number of initial states.
    pub fn n_initial(&self) -> usize {
        self.initial.len()
    }

    /// Whether `s` is terminal (no actions, value 0).
    #[inline]
    pub fn is_terminal(&self, s: usize) -> bool {
        self.terminal[s]
    }

    /// Number of actions |A| (declared; a state may enable fewer).
    pub fn n_actions(&self) -> usize {
        self.action_names.len()
    }

    /// The action called `name`.
    pub fn action_by_name(&self, name: &str) -> Option<ActionId> {
        self.action_names.iter().position(|a| a == name).map(|a| ActionId(a as u32))
    }

    /// Names of all states, indexed by [`StateId`].
    pub fn state_names(&self) -> &crate::Names {
        &self.state_names
    }

    /// A map from state name to state (build once when looking up many names).
    pub fn state_index(&self) -> std::collections::HashMap<&str, StateId> {
        self.state_names.iter().enumerate().map(|(s, n)| (n, StateId(s as u32))).collect()
    }

    /// Initial states S_I as [`StateId`]s.
    pub fn initial_ids(&self) -> Vec<StateId> {
        self.initial.iter().map(|&s| StateId(s)).collect()
    }

    /// Whether `s` ∈ S_I.
    pub fn is_initial(&self, s: usize) -> bool {
        self.initial.contains(&(s as u32))
    }

    /// The same MDP with initial states `initial` (in the given order, duplicates dropped).
    /// Errors on an empty set or a state out of range.
    pub fn with_initial(mut self, initial: &[StateId]) -> Result<Mdp, crate::MdpError> {
        if initial.is_empty() {
            return Err(crate::MdpError::NoInitial);
        }
        let n_states = self.n_states();
        let mut seen = vec![false; n_states];
        let mut out = Vec::with_capacity(initial.len());
        for &s in initial {
            if s.idx() >= n_states {
                return Err(crate::MdpError::StateOutOfRange { state: s.idx(), n_states });
            }
            if !std::mem::replace(&mut seen[s.idx()], true) {
                out.push(s.0);
            }
        }
        self.initial = out;
        Ok(self)
    }

    /// The successor of row `r` when the row is deterministic (one target).
    pub fn deterministic_target(&self, r: usize) -> Option<usize> {
        let (cols, _) = self.transitions(r);
        (cols.len() == 1).then(|| cols[0] as usize)
    }

    /// Checks that `pi` is a policy of this MDP: one probability per row, none negative or
    /// NaN, summing to 1 within [`POLICY_SUM_TOL`] at every state with rows. The error
    /// ([`crate::MdpError::Policy`]) names the first row or state, in state order, where
    /// that fails.
    pub fn check_policy(&self, pi: &[f64]) -> Result<(), crate::MdpError> {
        let policy_error = |m: String| Err(crate::MdpError::Policy(m));
        if pi.len() != self.n_rows() {
            return policy_error(format!(
                "{} probabilities for {} rows; give one probability per row",
                pi.len(),
                self.n_rows()
            ));
        }
        for s in 0..self.n_states() {
            let rows = self.rows(s);
            if rows.is_empty() {
                continue;
            }
            let mut total = 0.0;
            for r in rows {
                if pi[r].is_nan() || pi[r] < 0.0 {
                    return policy_error(format!(
                        "π = {} at row {r} (state {s}); give a probability in [0, 1]",
                        crate::Short(pi[r])
                    ));
                }
                total += pi[r];
            }
            if (total - 1.0).abs() > POLICY_SUM_TOL {
                return policy_error(format!(
                    "π sums to {} at state {s}, not 1: not a distribution over its actions",
                    crate::Short(total)
                ));
            }
        }
        Ok(())
    }
}

/// How far a policy's probabilities at one state may sum from 1 ([`Mdp::check_policy`]).
pub const POLICY_SUM_TOL: f64 = 1e-6;
