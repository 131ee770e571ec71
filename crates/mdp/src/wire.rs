//! The byte form of an [`Mdp`]: its arrays as they are (serde), so that an MDP sent to
//! another process (Python's `pickle`, a Ray worker) is the same MDP bit for bit, and
//! every solve on it gives the same numbers. Reading one back checks every invariant the
//! builder guarantees ([`MdpParts::check`]), so a corrupted or hand-made form is an error,
//! never an MDP that breaks a solver.

use crate::builder::ROW_SUM_TOL;
use crate::{Mdp, MdpError};
use serde::{Deserialize, Serialize};
use std::collections::HashSet;

/// [`Mdp`]'s fields, in the order of the struct.
#[derive(Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct MdpParts {
    state_row_ptr: Vec<usize>,
    row_state: Vec<u32>,
    row_action: Vec<u32>,
    row_ptr: Vec<usize>,
    col: Vec<u32>,
    prob: Vec<f64>,
    action_names: Vec<String>,
    state_names: Vec<String>,
    aps: Vec<String>,
    label_sets: Vec<Vec<u32>>,
    state_label: Vec<u32>,
    initial: Vec<u32>,
    terminal: Vec<bool>,
}

impl From<Mdp> for MdpParts {
    fn from(m: Mdp) -> Self {
        MdpParts {
            state_row_ptr: m.state_row_ptr,
            row_state: m.row_state,
            row_action: m.row_action,
            row_ptr: m.row_ptr,
            col: m.col,
            prob: m.prob,
            action_names: m.action_names,
            state_names: m.state_names.to_vec(),
            aps: m.aps,
            label_sets: m.label_sets,
            state_label: m.state_label,
            initial: m.initial,
            terminal: m.terminal,
        }
    }
}

impl TryFrom<MdpParts> for Mdp {
    type Error = MdpError;

    fn try_from(p: MdpParts) -> Result<Mdp, MdpError> {
        p.check().map_err(|m| MdpError::Model(format!("the byte form of an MDP: {m}")))?;
        Ok(Mdp {
            state_row_ptr: p.state_row_ptr,
            row_state: p.row_state,
            row_action: p.row_action,
            row_ptr: p.row_ptr,
            col: p.col,
            prob: p.prob,
            action_names: p.action_names,
            state_names: p.state_names.into(),
            aps: p.aps,
            label_sets: p.label_sets,
            state_label: p.state_label,
            initial: p.initial,
            terminal: p.terminal,
        })
    }
}

/// `v` starts at 0, never decreases (strictly increases with `strict`) and ends at `end`.
fn offsets(v: &[usize], end: usize, strict: bool, what: &str) -> Result<(), String> {
    let ok = v.first() == Some(&0)
        && v.last() == Some(&end)
        && v.windows(2).all(|w| if strict { w[0] < w[1] } else { w[0] <= w[1] });
    if ok { Ok(()) } else { Err(format!("{what} are not offsets from 0 to {end}")) }
}

impl MdpParts {
    /// What [`crate::MdpBuilder::build`] guarantees: consistent offsets, rows of a state
    /// in increasing action order, targets and labels in range, rows that are
    /// distributions (positive, summing to 1 within [`ROW_SUM_TOL`]), terminal states
    /// exactly those without rows, unique state names, at least one initial state.
    fn check(&self) -> Result<(), String> {
        let n = self.state_names.len();
        let nr = self.row_state.len();
        if self.state_label.len() != n || self.terminal.len() != n {
            return Err(format!(
                "{n} states but {} label sets and {} terminal marks",
                self.state_label.len(),
                self.terminal.len()
            ));
        }
        if self.state_row_ptr.len() != n + 1
            || self.row_action.len() != nr
            || self.row_ptr.len() != nr + 1
            || self.col.len() != self.prob.len()
        {
            return Err("the arrays' lengths disagree".into());
        }
        offsets(&self.state_row_ptr, nr, false, "the rows of the states")?;
        offsets(&self.row_ptr, self.col.len(), true, "the transitions of the rows")?;
        for s in 0..n {
            let rows = self.state_row_ptr[s]..self.state_row_ptr[s + 1];
            if rows.is_empty() != self.terminal[s] {
                return Err(format!(
                    "state {s} is terminal exactly when it has no rows, and it is not"
                ));
            }
            if rows.clone().any(|r| self.row_state[r] as usize != s) {
                return Err(format!("a row of state {s} names another state"));
            }
            let acts = &self.row_action[rows];
            if acts.windows(2).any(|w| w[0] >= w[1])
                || acts.iter().any(|&a| a as usize >= self.action_names.len())
            {
                return Err(format!(
                    "the actions of state {s} are out of range or not in increasing order"
                ));
            }
        }
        for r in 0..nr {
            let t = self.row_ptr[r]..self.row_ptr[r + 1];
            if self.col[t.clone()].iter().any(|&c| c as usize >= n) {
                return Err(format!("row {r} has a target out of range"));
            }
            let p = &self.prob[t];
            let sum: f64 = p.iter().sum();
            let distribution = (sum - 1.0).abs() <= ROW_SUM_TOL; // false for NaN
            if p.iter().any(|&x| !(x > 0.0 && x <= 1.0)) || !distribution {
                return Err(format!("row {r} is not a probability distribution"));
            }
        }
        let n_aps = self.aps.len();
        if self.label_sets.iter().flatten().any(|&a| a as usize >= n_aps)
            || self.state_label.iter().any(|&l| l as usize >= self.label_sets.len())
        {
            return Err("a label is out of range".into());
        }
        if self.initial.is_empty() || self.initial.iter().any(|&s| s as usize >= n) {
            return Err("the initial states are empty or out of range".into());
        }
        let mut names = HashSet::with_capacity(n);
        if !self.state_names.iter().all(|s| names.insert(s.as_str())) {
            return Err("two states have one name".into());
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{ActionId, MdpBuilder, StateId};

    fn two_states() -> Mdp {
        let mut b = MdpBuilder::new(vec!["a".into(), "b".into()]).with_aps(vec!["p".into()]);
        let s0 = b.add_state("s0", &[]);
        let s1 = b.add_state("s1", &["p"]);
        b.add_row(s0, ActionId(0), &[(s0, 0.3), (s1, 0.7)]);
        b.add_row(s0, ActionId(1), &[(s1, 1.0)]);
        b.set_terminal(s1);
        b.set_initial(StateId(0));
        b.build().unwrap()
    }

    /// An MDP comes back equal (bit for bit: `PartialEq` on the f64 arrays) through JSON,
    /// and each broken invariant of a hand-made form is refused with what is wrong.
    #[test]
    fn the_byte_form_round_trips_and_is_checked() {
        let m = two_states();
        let text = serde_json::to_string(&m).unwrap();
        assert_eq!(serde_json::from_str::<Mdp>(&text).unwrap(), m);
        let parts = || MdpParts::from(m.clone());
        type Breaking = fn(&mut MdpParts);
        let broken: &[(Breaking, &str)] = &[
            (|p| p.prob[0] = 0.5, "row 0 is not a probability distribution"),
            (|p| p.prob[0] = -0.3, "row 0 is not a probability distribution"),
            (|p| p.col[1] = 9, "row 0 has a target out of range"),
            (|p| p.row_action.swap(0, 1), "not in increasing order"),
            (|p| p.terminal[1] = false, "state 1 is terminal exactly when"),
            (|p| p.initial.clear(), "the initial states are empty"),
            (|p| p.state_names[1] = "s0".into(), "two states have one name"),
            (|p| p.state_label[0] = 7, "a label is out of range"),
            (|p| p.row_ptr[1] = 0, "the transitions of the rows are not offsets"),
            (|p| p.terminal.push(true), "2 states but 2 label sets and 3 terminal marks"),
        ];
        for (breaks, want) in broken {
            let mut p = parts();
            breaks(&mut p);
            let text = serde_json::to_string(&p).unwrap();
            let err = serde_json::from_str::<Mdp>(&text).unwrap_err().to_string();
            assert!(err.contains(want), "{err} (want {want})");
        }
    }
}
