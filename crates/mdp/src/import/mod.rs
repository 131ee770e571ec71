//! Models from the probabilistic model-checking world: Storm's explicit DRN format
//! ([`drn`]) and PRISM's explicit `.tra`/`.lab`/`.sta` files ([`prism`]).
//!
//! Both readers produce an [`ImportedModel`], a line-annotated list of states and choices,
//! and [`ImportedModel::to_mdp`] turns it into a checked [`Mdp`]. Every check of the RON
//! format applies, and every message names the file and line:
//!
//! * every probability is in [0, 1] and every choice sums to 1 within
//!   [`crate::ROW_SUM_TOL`] (Storm accepts a row summing to 1.2; this reader does not);
//! * a state made terminal by the task's `terminal` formula may only have choices that
//!   loop on itself with probability 1 (they are dropped: a terminal state has no
//!   actions); a choice that leaves it is an error (model checkers have no terminal
//!   states, so the option says which states end a run);
//! * a state without choices must be made terminal.
//!
//! Conventions shared by both formats:
//!
//! * **Labels** become atomic propositions. The label `init` marks the initial states and
//!   is dropped from the labels unless [`ImportOptions::keep_init`] (the task's formulas
//!   name it). `deadlock` is an ordinary label.
//! * **Actions**: a choice is named by its action label where it has one and no other
//!   choice of its state has the same label, otherwise by its index at the state (`"0"`,
//!   `"1"`, …). A DTMC imports as an MDP with the single action `"0"` at every state.
//! * **States** are named by their index (`"17"`), or by their variable valuation where
//!   the files carry one (`"s=3,d=0"`; see each format).
//! * Rewards are read past and ignored (learning does not use them).

pub mod drn;
mod load;
pub mod prism;

pub use load::{LoadOptions, ModelFile, imported_to_mdp, load};

use crate::{ActionId, Mdp, MdpBuilder, MdpError, ROW_SUM_TOL, StateId};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// A state of an imported model.
#[derive(Clone, Debug, PartialEq)]
pub struct ImportedState {
    /// The state's name (index or valuation).
    pub name: String,
    /// Its labels, `init` included.
    pub labels: Vec<String>,
    /// Where the state is declared (file and 1-based line), for messages.
    pub at: (PathBuf, usize),
}

/// A choice (one row T(s, a, ·)) of an imported model.
#[derive(Clone, Debug, PartialEq)]
pub struct ImportedChoice {
    /// The state it belongs to (index into [`ImportedModel::states`]).
    pub state: usize,
    /// Its action label, if the file gives one.
    pub label: Option<String>,
    /// Its index among the choices of its state.
    pub index: usize,
    /// Targets and probabilities, each with the 1-based line it is written on.
    pub targets: Vec<(usize, f64, usize)>,
    /// Where the choice starts (file and 1-based line).
    pub at: (PathBuf, usize),
}

/// A model read from a model checker's files, before the checks of [`MdpBuilder`].
#[derive(Clone, Debug, PartialEq, Default)]
pub struct ImportedModel {
    /// The states, in the file's order.
    pub states: Vec<ImportedState>,
    /// The choices, grouped by state in the file's order.
    pub choices: Vec<ImportedChoice>,
}

/// Whether a state with these labels is terminal.
pub type TerminalFn<'a> = dyn Fn(&[String]) -> bool + 'a;

/// How an [`ImportedModel`] becomes an [`Mdp`].
#[derive(Default)]
pub struct ImportOptions<'a> {
    /// Keep `init` as an atomic proposition (when a formula of the task names it).
    pub keep_init: bool,
    /// Which states are terminal, given their labels (`init` included); the task's
    /// `terminal` formula. `None`: no state is.
    pub terminal: Option<&'a TerminalFn<'a>>,
    /// What `terminal` is, for messages (the task field and formula).
    pub terminal_source: String,
}

/// An error at `path:line`.
pub(crate) fn at_line(path: &Path, line: usize, message: impl Into<String>) -> MdpError {
    MdpError::Import { path: path.to_path_buf(), line, message: message.into() }
}

/// A probability as written by Storm or PRISM: a decimal or a fraction `a/b`.
pub(crate) fn parse_probability(text: &str, path: &Path, line: usize) -> Result<f64, MdpError> {
    let t = text.trim();
    let value = match t.split_once('/') {
        Some((a, b)) => match (a.trim().parse::<f64>(), b.trim().parse::<f64>()) {
            (Ok(a), Ok(b)) if b != 0.0 => Some(a / b),
            _ => None,
        },
        None => t.parse::<f64>().ok(),
    };
    match value {
        Some(p) if (0.0..=1.0).contains(&p) => Ok(p),
        Some(p) => Err(at_line(
            path,
            line,
            format!(
                "probability {} (`{t}`) is not in [0, 1]; write a probability between 0 and 1",
                crate::Short(p)
            ),
        )),
        None => Err(at_line(
            path,
            line,
            format!("`{t}` is not a number; write a probability such as 0.25 or 1/4"),
        )),
    }
}

/// A state index as written: a non-negative integer below `n_states`.
pub(crate) fn parse_state(
    text: &str,
    n_states: usize,
    what: &str,
    path: &Path,
    line: usize,
) -> Result<usize, MdpError> {
    let t = text.trim();
    match t.parse::<usize>() {
        Ok(s) if s < n_states => Ok(s),
        Ok(s) => Err(at_line(
            path,
            line,
            format!(
                "{what} {s} is out of range: the model has {n_states} states (0 to {}); fix the \
                 index or the declared number of states",
                n_states.saturating_sub(1)
            ),
        )),
        Err(_) => Err(at_line(
            path,
            line,
            format!("{what} `{t}` is not a state index; write a non-negative integer"),
        )),
    }
}

impl ImportedModel {
    /// The action name of each choice (see the module docs).
    fn action_names(&self) -> Vec<String> {
        let mut count: HashMap<(usize, &str), usize> = HashMap::new();
        for c in &self.choices {
            if let Some(l) = &c.label {
                *count.entry((c.state, l.as_str())).or_default() += 1;
            }
        }
        self.choices
            .iter()
            .map(|c| match &c.label {
                Some(l) if count[&(c.state, l.as_str())] == 1 => l.clone(),
                _ => c.index.to_string(),
            })
            .collect()
    }

    /// Checks choice `c` (named `name`) of a state that is `terminal` or not: it has
    /// transitions, they sum to 1, and a terminal state's choice only loops on the state;
    /// whether the choice is kept as a row (a terminal state's loop is not).
    fn check_choice(
        &self,
        c: &ImportedChoice,
        name: &str,
        terminal: bool,
        opts: &ImportOptions<'_>,
    ) -> Result<bool, MdpError> {
        let (path, line) = (&c.at.0, c.at.1);
        let state = &self.states[c.state];
        let mut sum = 0.0;
        for &(_, p, _) in &c.targets {
            sum += p;
        }
        if c.targets.is_empty() {
            return Err(at_line(
                path,
                line,
                format!(
                    "state {}, action `{name}` has no transitions; the file may be \
                     truncated, or the choice needs its `target : probability` lines",
                    state.name
                ),
            ));
        }
        if (sum - 1.0).abs() > ROW_SUM_TOL || sum.is_nan() {
            return Err(at_line(
                path,
                line,
                format!(
                    "state {}, action `{name}`: the probabilities sum to {}, not 1 \
                     (tolerance {ROW_SUM_TOL:e}); make the choice a distribution",
                    state.name,
                    crate::Short(sum)
                ),
            ));
        }
        if terminal {
            let leaves = c.targets.iter().any(|&(t, p, _)| t != c.state && p > 0.0);
            if leaves {
                return Err(at_line(
                    path,
                    line,
                    format!(
                        "state {} is terminal ({}) but its action `{name}` leaves it; a \
                         terminal state may only loop on itself: make the state absorbing \
                         in the model, or change the `terminal` formula",
                        state.name, opts.terminal_source
                    ),
                ));
            }
            return Ok(false);
        }
        Ok(true)
    }

    /// Check the model and build the [`Mdp`] (see the module docs for the rules).
    pub fn to_mdp(&self, opts: &ImportOptions<'_>) -> Result<Mdp, MdpError> {
        let names = self.action_names();
        let mut action_index: HashMap<&str, u32> = HashMap::new();
        let mut actions: Vec<String> = Vec::new();
        for n in &names {
            if !action_index.contains_key(n.as_str()) {
                action_index.insert(n.as_str(), actions.len() as u32);
                actions.push(n.clone());
            }
        }
        let terminal: Vec<bool> =
            self.states.iter().map(|s| opts.terminal.is_some_and(|f| f(&s.labels))).collect();
        let mut b = MdpBuilder::new(actions.clone());
        b.reserve(self.states.len(), self.choices.len(), self.choices.len() * 2);
        let mut n_choices = vec![0usize; self.states.len()];
        let mut initial = Vec::new();
        for (s, st) in self.states.iter().enumerate() {
            let labels: Vec<String> = st
                .labels
                .iter()
                .filter(|l| opts.keep_init || l.as_str() != "init")
                .cloned()
                .collect();
            let id = b.add_state_owned(st.name.clone(), labels);
            if st.labels.iter().any(|l| l == "init") {
                initial.push(id);
            }
            if terminal[s] {
                b.set_terminal(id);
            }
        }
        let mut seen: HashMap<(usize, u32), usize> = HashMap::new();
        let mut targets: Vec<(StateId, f64)> = Vec::new();
        for (c, name) in self.choices.iter().zip(&names) {
            let (path, line) = (&c.at.0, c.at.1);
            let state = &self.states[c.state];
            let a = action_index[name.as_str()];
            if let Some(first) = seen.insert((c.state, a), line) {
                return Err(at_line(
                    path,
                    line,
                    format!(
                        "state {} has a second choice named `{name}` (the first is at line \
                         {first}); give the choices distinct action labels",
                        state.name
                    ),
                ));
            }
            if !self.check_choice(c, name, terminal[c.state], opts)? {
                continue;
            }
            targets.clear();
            targets.extend(c.targets.iter().map(|&(t, p, _)| (StateId(t as u32), p)));
            b.add_row(StateId(c.state as u32), ActionId(a), &targets);
            n_choices[c.state] += 1;
        }
        for (s, st) in self.states.iter().enumerate() {
            if !terminal[s] && n_choices[s] == 0 {
                return Err(at_line(
                    &st.at.0,
                    st.at.1,
                    format!(
                        "state {} has no choices; give it one (a self-loop), or make it \
                         terminal with the task's `terminal` formula",
                        st.name
                    ),
                ));
            }
        }
        if initial.is_empty() {
            // PRISM's convention without an `init` label: state 0.
            if let Some(st) = self.states.first() {
                if terminal[0] {
                    return Err(at_line(
                        &st.at.0,
                        st.at.1,
                        "no state is labelled `init` and state 0 is terminal; label the \
                         initial states `init` or give the task an `initial` formula",
                    ));
                }
                initial.push(StateId(0));
            }
        }
        for s in initial {
            b.set_initial(s);
        }
        b.build()
    }
}

/// The lines of a file with their 1-based numbers, `\r` stripped.
pub(crate) fn numbered_lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    text.lines().enumerate().map(|(i, l)| (i + 1, l.strip_suffix('\r').unwrap_or(l)))
}

/// Read a whole file ([`crate::input::read_text`]).
pub(crate) fn read(path: &Path) -> Result<String, MdpError> {
    crate::input::read_text(path)
}
