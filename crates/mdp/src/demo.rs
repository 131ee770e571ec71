//! Demonstrations: trajectories of (state, action) pairs in M, checked against T, and
//! their file format.
//!
//! File format (RON), with state and action names:
//!
//! ```ron
//! [
//!     (name: "d1", states: ["r2c1", "r3c1"], actions: ["down"]),
//! ]
//! ```
//!
//! `states.len()` is `actions.len() + 1` (the last state reached, which may be terminal)
//! or `actions.len()` (an action is also given at the last state).

use crate::{ActionId, Mdp, MdpError, StateId};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// One demonstration in M.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Trajectory {
    /// A name for messages (`d1`, …).
    pub name: String,
    /// s_0, s_1, ….
    pub states: Vec<StateId>,
    /// a_0, a_1, … (a_t taken at s_t).
    pub actions: Vec<ActionId>,
}

/// A trajectory as written in a file (names, not indices).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrajectoryRecord {
    /// Name of the trajectory.
    pub name: String,
    /// State names.
    pub states: Vec<String>,
    /// Action names.
    pub actions: Vec<String>,
}

impl Trajectory {
    /// Check `states.len() ∈ {actions.len(), actions.len() + 1}` and non-emptiness.
    pub fn check_lengths(&self) -> Result<(), MdpError> {
        let (n_s, n_a) = (self.states.len(), self.actions.len());
        if n_s == 0 {
            return Err(MdpError::Trajectory {
                name: self.name.clone(),
                step: 0,
                message: "the trajectory has no states".into(),
            });
        }
        if n_s != n_a && n_s != n_a + 1 {
            return Err(MdpError::Trajectory {
                name: self.name.clone(),
                step: n_s.min(n_a),
                message: format!(
                    "{n_s} states and {n_a} actions; give one state more than actions, or as many"
                ),
            });
        }
        Ok(())
    }

    /// Check the trajectory against T: every state exists, no action at a terminal state,
    /// every action enabled, every step with positive probability.
    pub fn validate(&self, mdp: &Mdp) -> Result<(), MdpError> {
        self.check_lengths()?;
        let err = |step: usize, message: String| MdpError::Trajectory {
            name: self.name.clone(),
            step,
            message,
        };
        for (t, s) in self.states.iter().enumerate() {
            if s.idx() >= mdp.n_states() {
                return Err(err(t, format!("state index {} is out of range", s.0)));
            }
        }
        for (t, &a) in self.actions.iter().enumerate() {
            let s = self.states[t].idx();
            let a_name =
                mdp.action_names().get(a.idx()).cloned().unwrap_or_else(|| format!("#{}", a.0));
            if mdp.is_terminal(s) {
                return Err(err(
                    t,
                    format!(
                        "action {a_name} at terminal state {}; end the trajectory there",
                        mdp.state_name(s)
                    ),
                ));
            }
            let Some(r) = mdp.row_of(s, a) else {
                return Err(err(
                    t,
                    format!("action {a_name} is not enabled at state {}", mdp.state_name(s)),
                ));
            };
            if let Some(&s_next) = self.states.get(t + 1) {
                let (cols, _) = mdp.transitions(r);
                if !cols.contains(&s_next.0) {
                    return Err(err(
                        t,
                        format!(
                            "T({}, {a_name}, {}) = 0: the step has zero probability",
                            mdp.state_name(s),
                            mdp.state_name(s_next.idx())
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// Resolve a file record against `mdp` (names to indices) and validate it.
    pub fn from_record(rec: &TrajectoryRecord, mdp: &Mdp) -> Result<Trajectory, MdpError> {
        let index = mdp.state_index();
        Trajectory::from_record_with(rec, mdp, &index)
    }

    fn from_record_with(
        rec: &TrajectoryRecord,
        mdp: &Mdp,
        index: &std::collections::HashMap<&str, StateId>,
    ) -> Result<Trajectory, MdpError> {
        let err = |step: usize, message: String| MdpError::Trajectory {
            name: rec.name.clone(),
            step,
            message,
        };
        let mut states = Vec::with_capacity(rec.states.len());
        for (t, name) in rec.states.iter().enumerate() {
            match index.get(name.as_str()) {
                Some(&s) => states.push(s),
                None => return Err(err(t, format!("unknown state `{name}`"))),
            }
        }
        let mut actions = Vec::with_capacity(rec.actions.len());
        for (t, name) in rec.actions.iter().enumerate() {
            match mdp.action_by_name(name) {
                Some(a) => actions.push(a),
                None => {
                    return Err(err(
                        t,
                        format!(
                            "unknown action `{name}`; the actions are {}",
                            mdp.action_names().join(", ")
                        ),
                    ));
                }
            }
        }
        let traj = Trajectory { name: rec.name.clone(), states, actions };
        traj.validate(mdp)?;
        Ok(traj)
    }

    /// The file record of this trajectory (names from `mdp`).
    pub fn to_record(&self, mdp: &Mdp) -> TrajectoryRecord {
        TrajectoryRecord {
            name: self.name.clone(),
            states: self.states.iter().map(|s| mdp.state_name(s.idx()).to_string()).collect(),
            actions: self
                .actions
                .iter()
                .map(|a| mdp.action_names().get(a.idx()).cloned().unwrap_or_default())
                .collect(),
        }
    }
}

/// Parse a demonstrations file (`text` read from `path`) and validate every trajectory
/// against `mdp`.
pub fn parse_demonstrations(
    text: &str,
    path: &Path,
    mdp: &Mdp,
) -> Result<Vec<Trajectory>, MdpError> {
    let records: Vec<TrajectoryRecord> = crate::task::ron_from_str(text, path)?;
    let index = mdp.state_index();
    records.iter().map(|r| Trajectory::from_record_with(r, mdp, &index)).collect()
}

/// Read and validate a demonstrations file.
pub fn load_demonstrations(path: &Path, mdp: &Mdp) -> Result<Vec<Trajectory>, MdpError> {
    let text = crate::input::read_text(path)?;
    parse_demonstrations(&text, path, mdp)
}

/// The demonstrations file text of `demos`: one trajectory per entry, one line per field.
pub fn demonstrations_to_ron(demos: &[Trajectory], mdp: &Mdp) -> String {
    let quote = |v: &[String]| v.iter().map(|s| format!("{s:?}")).collect::<Vec<_>>().join(", ");
    let mut out = String::from("[\n");
    for d in demos {
        let rec = d.to_record(mdp);
        out.push_str("    (\n");
        out.push_str(&format!("        name: {:?},\n", rec.name));
        out.push_str(&format!("        states: [{}],\n", quote(&rec.states)));
        out.push_str(&format!("        actions: [{}],\n", quote(&rec.actions)));
        out.push_str("    ),\n");
    }
    out.push_str("]\n");
    out
}
