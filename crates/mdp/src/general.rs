//! General labelled MDPs from RON, so that a user's model is not limited to grids.
//!
//! ```ron
//! (
//!     actions: ["go", "stay"],
//!     states: [
//!         (name: "s0", labels: ["a"]),
//!         (name: "s1", labels: ["goal"], terminal: true),
//!     ],
//!     initial: ["s0"],
//!     transitions: [
//!         (from: "s0", action: "go", to: [("s1", 0.5), ("s0", 0.5)]),
//!         (from: "s0", action: "stay", to: [("s0", 1.0)]),
//!     ],
//! )
//! ```
//!
//! `aps: ["a", "goal"]` may declare the atomic propositions; then any other label is an
//! error. Everything goes through [`crate::MdpBuilder`], so the same checks apply.

use crate::{ActionId, Mdp, MdpBuilder, MdpError, StateId};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::path::Path;

/// A state of an MDP file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StateRecord {
    /// Unique name.
    pub name: String,
    /// L(s).
    #[serde(default)]
    pub labels: Vec<String>,
    /// No actions, value 0.
    #[serde(default)]
    pub terminal: bool,
}

/// One row T(from, action, ·) of an MDP file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TransitionRecord {
    /// Source state name.
    pub from: String,
    /// Action name.
    pub action: String,
    /// Targets and probabilities.
    pub to: Vec<(String, f64)>,
}

/// The contents of an MDP file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MdpFile {
    /// Declared atomic propositions (optional).
    #[serde(default)]
    pub aps: Option<Vec<String>>,
    /// Action names.
    pub actions: Vec<String>,
    /// States.
    pub states: Vec<StateRecord>,
    /// Initial state names.
    pub initial: Vec<String>,
    /// Rows.
    pub transitions: Vec<TransitionRecord>,
}

impl MdpFile {
    /// Build the MDP (`path` is used in messages).
    pub fn to_mdp(&self, path: &Path) -> Result<Mdp, MdpError> {
        let invalid = |field: &str, message: String| MdpError::Invalid {
            path: path.to_path_buf(),
            line: None,
            field: field.to_string(),
            message,
        };
        // An action named twice: a transition naming it would take the first, and the
        // second could never be used.
        let mut action_index: HashMap<&str, usize> = HashMap::with_capacity(self.actions.len());
        for (k, a) in self.actions.iter().enumerate() {
            if let Some(j) = action_index.insert(a.as_str(), k) {
                return Err(invalid(
                    &format!("actions[{k}]"),
                    format!("action `{a}` is listed twice (also actions[{j}]); name each once"),
                ));
            }
        }
        let mut b = MdpBuilder::new(self.actions.clone());
        if let Some(aps) = &self.aps {
            b = b.with_aps(aps.clone());
        }
        let mut index: HashMap<&str, StateId> = HashMap::with_capacity(self.states.len());
        for st in &self.states {
            let s = b.add_state_owned(st.name.clone(), st.labels.clone());
            if index.insert(st.name.as_str(), s).is_some() {
                return Err(MdpError::DuplicateState { state: st.name.clone() });
            }
            if st.terminal {
                b.set_terminal(s);
            }
        }
        let state = |name: &str, field: &str| {
            index.get(name).copied().ok_or_else(|| {
                invalid(field, format!("unknown state `{name}`; declare it in `states`"))
            })
        };
        for name in &self.initial {
            b.set_initial(state(name, "initial")?);
        }
        let mut targets = Vec::new();
        for (k, tr) in self.transitions.iter().enumerate() {
            let field = format!("transitions[{k}]");
            let s = state(&tr.from, &format!("{field}.from"))?;
            let a = action_index.get(tr.action.as_str()).copied().ok_or_else(|| {
                invalid(
                    &format!("{field}.action"),
                    format!(
                        "unknown action `{}`; the actions are {}",
                        tr.action,
                        self.actions.join(", ")
                    ),
                )
            })?;
            targets.clear();
            for (t, p) in &tr.to {
                targets.push((state(t, &format!("{field}.to"))?, *p));
            }
            b.add_row(s, ActionId(a as u32), &targets);
        }
        b.build()
    }
}

/// Read an MDP file.
pub fn load_mdp_file(path: &Path) -> Result<Mdp, MdpError> {
    let text = crate::input::read_text(path)?;
    parse_mdp(&text, path)
}

/// Parse an MDP file's text (`path` for messages).
pub fn parse_mdp(text: &str, path: &Path) -> Result<Mdp, MdpError> {
    let file: MdpFile = crate::task::ron_from_str(text, path)?;
    file.to_mdp(path)
}
