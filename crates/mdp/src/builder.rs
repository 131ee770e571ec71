//! The checked builder of an [`Mdp`]: every row is checked to be a probability
//! distribution over existing states, every label to be a declared proposition, and the
//! structure (terminal states have no rows, other states have at least one, at least one
//! initial state) to be consistent.
//!
//! Rows may be added in any order; [`MdpBuilder::build`] stores the rows of a state in
//! action order, merges duplicate targets of a row and drops zero-probability entries.

use crate::{ActionId, Mdp, MdpError, StateId};
use std::collections::HashMap;

/// Tolerance on the sum of a row.
pub const ROW_SUM_TOL: f64 = 1e-9;

/// A row whose probabilities sum to 1 within [`ROW_SUM_TOL`] but further from it than
/// this (the rounding of summing a few decimals) is divided by its sum on building, so
/// that the model is a distribution in every row; closer rows are kept as written. (The
/// solvers read a self-loop as 1 minus the row's exits, `solvers` `load_diagonal`, so
/// the rounding of a self-loop next to exits of 10⁻²⁰ never decides an answer.)
pub const NORMALISE_ABOVE: f64 = 8.0 * f64::EPSILON;

#[derive(Clone, Debug)]
struct RowRec {
    state: u32,
    action: u32,
    start: usize,
    end: usize,
}

/// A checked builder of [`Mdp`]s.
///
/// ```
/// use mdp::{MdpBuilder, ActionId};
/// let mut b = MdpBuilder::new(vec!["go".into()]);
/// let s0 = b.add_state("s0", &[]);
/// let s1 = b.add_state("s1", &["goal"]);
/// b.set_initial(s0);
/// b.set_terminal(s1);
/// b.add_row(s0, ActionId(0), &[(s1, 1.0)]);
/// let mdp = b.build().unwrap();
/// assert_eq!(mdp.n_rows(), 1);
/// ```
#[derive(Clone, Debug)]
pub struct MdpBuilder {
    action_names: Vec<String>,
    declared_aps: Option<Vec<String>>,
    state_names: Vec<String>,
    state_labels: Vec<Vec<String>>,
    initial: Vec<u32>,
    terminal: Vec<bool>,
    rows: Vec<RowRec>,
    entries: Vec<(u32, f64)>,
}

impl MdpBuilder {
    /// A builder for an MDP with actions `action_names` (indexed by [`ActionId`]). The
    /// atomic propositions are the labels used, sorted, unless declared with
    /// [`MdpBuilder::with_aps`].
    pub fn new(action_names: Vec<String>) -> MdpBuilder {
        MdpBuilder {
            action_names,
            declared_aps: None,
            state_names: Vec::new(),
            state_labels: Vec::new(),
            initial: Vec::new(),
            terminal: Vec::new(),
            rows: Vec::new(),
            entries: Vec::new(),
        }
    }

    /// Declare the atomic propositions (in this order); a label outside them is an error.
    pub fn with_aps(mut self, aps: Vec<String>) -> MdpBuilder {
        self.declared_aps = Some(aps);
        self
    }

    /// Reserve room for `n_states` states and `n_entries` transitions.
    pub fn reserve(&mut self, n_states: usize, n_rows: usize, n_entries: usize) {
        self.state_names.reserve(n_states);
        self.state_labels.reserve(n_states);
        self.terminal.reserve(n_states);
        self.rows.reserve(n_rows);
        self.entries.reserve(n_entries);
    }

    /// Add a state with name `name` and label L(s) = `labels`.
    pub fn add_state(&mut self, name: &str, labels: &[&str]) -> StateId {
        self.add_state_owned(name.to_string(), labels.iter().map(|l| l.to_string()).collect())
    }

    /// [`MdpBuilder::add_state`] with owned strings.
    pub fn add_state_owned(&mut self, name: String, labels: Vec<String>) -> StateId {
        let s = StateId(self.state_names.len() as u32);
        self.state_names.push(name);
        self.state_labels.push(labels);
        self.terminal.push(false);
        s
    }

    /// Number of states added so far.
    pub fn n_states(&self) -> usize {
        self.state_names.len()
    }

    /// Mark `s` initial (an out-of-range state is reported by [`MdpBuilder::build`]).
    /// Marking a state twice is marking it once; the initial states keep the order of
    /// their first marking.
    pub fn set_initial(&mut self, s: StateId) {
        // Repeats are dropped in `build`: a search here made marking n states O(n²), most
        // of a large product's construction.
        self.initial.push(s.0);
    }

    /// Mark `s` terminal: no actions, value 0.
    pub fn set_terminal(&mut self, s: StateId) {
        if let Some(t) = self.terminal.get_mut(s.idx()) {
            *t = true;
        } else {
            // Recorded as a row-less marker; build() reports the bad index.
            self.rows.push(RowRec { state: s.0, action: u32::MAX, start: 0, end: 0 });
        }
    }

    /// Add the row T(s, a, ·) = `targets` (pairs of target and probability).
    pub fn add_row(&mut self, s: StateId, a: ActionId, targets: &[(StateId, f64)]) {
        let start = self.entries.len();
        self.entries.extend(targets.iter().map(|&(t, p)| (t.0, p)));
        self.rows.push(RowRec { state: s.0, action: a.0, start, end: self.entries.len() });
    }

    fn state_name(&self, s: u32) -> String {
        self.state_names.get(s as usize).cloned().unwrap_or_else(|| format!("#{s}"))
    }

    fn action_name(&self, a: u32) -> String {
        self.action_names.get(a as usize).cloned().unwrap_or_else(|| format!("#{a}"))
    }

    /// State names are unique.
    fn check_unique_names(&self) -> Result<(), MdpError> {
        let mut seen: HashMap<&str, ()> = HashMap::with_capacity(self.state_names.len());
        for name in &self.state_names {
            if seen.insert(name.as_str(), ()).is_some() {
                return Err(MdpError::DuplicateState { state: name.clone() });
            }
        }
        Ok(())
    }

    /// The atomic propositions (declared, or every label used, sorted), the distinct
    /// label sets, and each state's set; an undeclared label is an error.
    #[allow(clippy::type_complexity)]
    fn label_sets(&self) -> Result<(Vec<String>, Vec<Vec<u32>>, Vec<u32>), MdpError> {
        let n_states = self.state_names.len();
        let aps: Vec<String> = match &self.declared_aps {
            Some(aps) => aps.clone(),
            None => {
                let mut all: Vec<String> = self.state_labels.iter().flatten().cloned().collect();
                all.sort();
                all.dedup();
                all
            }
        };
        let ap_idx: HashMap<&str, u32> =
            aps.iter().enumerate().map(|(i, a)| (a.as_str(), i as u32)).collect();
        let mut label_sets: Vec<Vec<u32>> = Vec::new();
        let mut set_idx: HashMap<Vec<u32>, u32> = HashMap::new();
        let mut state_label = Vec::with_capacity(n_states);
        for (s, labels) in self.state_labels.iter().enumerate() {
            let mut set = Vec::with_capacity(labels.len());
            for l in labels {
                match ap_idx.get(l.as_str()) {
                    Some(&i) => set.push(i),
                    None => {
                        return Err(MdpError::UnknownLabel {
                            state: self.state_names[s].clone(),
                            label: l.clone(),
                            known: aps.join(", "),
                        });
                    }
                }
            }
            set.sort_unstable();
            set.dedup();
            let next = label_sets.len() as u32;
            let idx = *set_idx.entry(set.clone()).or_insert_with(|| {
                label_sets.push(set);
                next
            });
            state_label.push(idx);
        }
        Ok((aps, label_sets, state_label))
    }

    /// The entries of row `rec` (of `state`, `action`) appended to `col`/`prob`, a
    /// duplicate target merged and zeros dropped, after checking every target and
    /// probability; returns the row's sum.
    fn merge_entries(
        &self,
        rec: &RowRec,
        (state, action): (&str, &str),
        (col, prob): (&mut Vec<u32>, &mut Vec<f64>),
    ) -> Result<f64, MdpError> {
        let n_states = self.state_names.len();
        let (state, action) = (state.to_string(), action.to_string());
        let row_start = col.len();
        let mut sum = 0.0;
        for &(t, p) in &self.entries[rec.start..rec.end] {
            if t as usize >= n_states {
                return Err(MdpError::TargetOutOfRange {
                    state,
                    action,
                    target: t as usize,
                    n_states,
                });
            }
            if p.is_nan() || p < 0.0 {
                return Err(MdpError::BadProbability {
                    state,
                    action,
                    target: self.state_name(t),
                    prob: p,
                });
            }
            sum += p;
            if p == 0.0 {
                continue;
            }
            // Merge a duplicate target (rows are short: a linear scan is fine).
            if let Some(k) = col[row_start..].iter().position(|&c| c == t) {
                prob[row_start + k] += p;
            } else {
                col.push(t);
                prob.push(p);
            }
        }
        Ok(sum)
    }

    /// Check everything and build the MDP.
    pub fn build(self) -> Result<Mdp, MdpError> {
        let n_states = self.state_names.len();
        let n_actions = self.action_names.len();
        self.check_unique_names()?;
        let (aps, label_sets, state_label) = self.label_sets()?;
        // Rows, sorted by (state, action); stable so the error for a duplicate names the
        // second row.
        let mut order: Vec<usize> = (0..self.rows.len()).collect();
        order.sort_by_key(|&i| (self.rows[i].state, self.rows[i].action));
        let mut state_row_ptr = vec![0usize; n_states + 1];
        let mut row_state = Vec::with_capacity(self.rows.len());
        let mut row_action = Vec::with_capacity(self.rows.len());
        let mut row_ptr = Vec::with_capacity(self.rows.len() + 1);
        row_ptr.push(0);
        let mut col = Vec::with_capacity(self.entries.len());
        let mut prob = Vec::with_capacity(self.entries.len());
        let mut prev: Option<(u32, u32)> = None;
        for &i in &order {
            let rec = &self.rows[i];
            if rec.state as usize >= n_states {
                return Err(MdpError::StateOutOfRange { state: rec.state as usize, n_states });
            }
            let state = self.state_name(rec.state);
            if rec.action as usize >= n_actions {
                return Err(MdpError::UnknownAction {
                    state,
                    action: format!("#{}", rec.action),
                    known: self.action_names.join(", "),
                });
            }
            let action = self.action_name(rec.action);
            if prev == Some((rec.state, rec.action)) {
                return Err(MdpError::DuplicateAction { state, action });
            }
            prev = Some((rec.state, rec.action));
            if self.terminal[rec.state as usize] {
                return Err(MdpError::TerminalWithRows { state, action });
            }
            let row_start = col.len();
            let sum = self.merge_entries(rec, (&state, &action), (&mut col, &mut prob))?;
            if (sum - 1.0).abs() > ROW_SUM_TOL || !sum.is_finite() {
                return Err(MdpError::RowSum { state, action, sum });
            }
            if (sum - 1.0).abs() > NORMALISE_ABOVE {
                // Within the tolerance but beyond the rounding of its own sum: the row
                // made a distribution, so that every solver reads the same model.
                prob[row_start..].iter_mut().for_each(|p| *p /= sum);
            }
            row_state.push(rec.state);
            row_action.push(rec.action);
            row_ptr.push(col.len());
            state_row_ptr[rec.state as usize + 1] += 1;
        }
        for s in 0..n_states {
            state_row_ptr[s + 1] += state_row_ptr[s];
        }
        for s in 0..n_states {
            if !self.terminal[s] && state_row_ptr[s] == state_row_ptr[s + 1] {
                return Err(MdpError::NoRows { state: self.state_names[s].clone() });
            }
        }
        if self.initial.is_empty() {
            return Err(MdpError::NoInitial);
        }
        if let Some(&s) = self.initial.iter().find(|&&s| s as usize >= n_states) {
            return Err(MdpError::StateOutOfRange { state: s as usize, n_states });
        }
        let mut marked = vec![false; n_states];
        let mut initial = self.initial;
        initial.retain(|&s| !std::mem::replace(&mut marked[s as usize], true));
        Ok(Mdp {
            state_row_ptr,
            row_state,
            row_action,
            row_ptr,
            col,
            prob,
            action_names: self.action_names,
            state_names: self.state_names.into(),
            aps,
            label_sets,
            state_label,
            initial,
            terminal: self.terminal,
        })
    }
}
