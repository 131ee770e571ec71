//! Task files (RON): a model (grid or general MDP), the initial states, the co-safe
//! specification, the demonstrations and the learning settings.
//!
//! `mdp` reads every part but interprets only the first four: the `learning` section is
//! a type parameter ([`TaskFile<L>`], `L:` [`LearningSection`]) that a later layer names
//! (`irl::Task` reads `irl::LearningSettings`), parsed in the same pass so that its errors
//! name the file, line and column too. [`Task`] reads past it ([`Unread`]).
//!
//! ```ron
//! (
//!     name: "paper",
//!     model: Grid(map: "map.txt", legend: {'B': ["b"], '.': ["w"]}, terminal: ["y"], slip: 0.0),
//!     // or Grid(rows: ["B..", "..Y"], ...), or Mdp(file: "model.ron")
//!     initial: "!r & !y",
//!     formula: "(r | y) | ((!r U y) & (!y U g1) & (!y U g2))",
//!     demonstrations: "demos.ron",
//!     learning: (gamma: 0.9, mu: 0.01),
//! )
//! ```
//!
//! Paths are relative to the task file. `initial` is a propositional formula over the
//! labels: S_I is the set of states where it holds (paper notes, "Initial states"); when
//! it is left out, the model's own initial states are used (for a grid: every
//! non-terminal cell). Unknown fields are errors; errors name the file, line and field.

use crate::{Grid, Mdp, MdpError, StateId, Trajectory};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Deserialize RON with the `implicit_some` extension, mapping errors to
/// [`MdpError::Parse`] with the file, line and column.
pub(crate) fn ron_from_str<T: DeserializeOwned>(text: &str, path: &Path) -> Result<T, MdpError> {
    if text.trim().is_empty() {
        // RON's own message ("Expected opening `(`…") would not say that nothing is there.
        return Err(MdpError::Parse {
            path: path.to_path_buf(),
            line: 1,
            col: 1,
            message: "the file is empty: write its RON value (docs/task-format.md gives the \
                      task, MDP and demonstration files)"
                .into(),
        });
    }
    ron::Options::default()
        .with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
        .from_str(text)
        .map_err(|e: ron::error::SpannedError| MdpError::Parse {
            path: path.to_path_buf(),
            line: e.span.start.line,
            col: e.span.start.col,
            message: crate::ron_hint::explain(text, e.span.start.line, e.span.start.col, &e.code),
        })
}

/// The model of a task.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum ModelSpec {
    /// A grid world (see [`crate::grid`]); give exactly one of `map` (a file) and `rows`.
    Grid {
        /// Map file, relative to the task file.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        map: Option<String>,
        /// The map inline, one string per row.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        rows: Option<Vec<String>>,
        /// Character → labels; a character given twice is an error.
        #[serde(deserialize_with = "unique_keys")]
        legend: BTreeMap<char, Vec<String>>,
        /// Labels that make a cell terminal.
        #[serde(default)]
        terminal: Vec<String>,
        /// Slip probability, spread evenly over the other three moves.
        #[serde(default)]
        slip: f64,
    },
    /// A general MDP file (see [`crate::general`]).
    Mdp {
        /// The file, relative to the task file.
        file: String,
    },
    /// A model in Storm's explicit DRN format (see [`crate::import::drn`]).
    Drn {
        /// The file, relative to the task file.
        file: String,
    },
    /// A model in PRISM's explicit format (see [`crate::import::prism`]).
    PrismExplicit {
        /// The transitions file (`.tra`), relative to the task file.
        tra: String,
        /// The labels file (`.lab`).
        lab: String,
        /// The states file (`.sta`), for state names (optional).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        sta: Option<String>,
    },
}

/// A task file's `learning` section, read with the rest of the file (so that a syntax or
/// type error names the file, line and column) but interpreted by a later layer: `irl`
/// names the learning settings (`irl::LearningSettings`); [`Unread`] takes any section.
pub trait LearningSection:
    DeserializeOwned + Serialize + Default + Clone + std::fmt::Debug
{
    /// Checks the values; the error names the field within the section (`gamma`, `g.tau`).
    fn check(&self) -> Result<(), FieldError>;
}

/// A value out of range in a section of a task file.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{field}: {message}")]
pub struct FieldError {
    /// The field, a dotted path within its section (`gamma`, `g.tau`).
    pub field: String,
    /// What is wrong and what is allowed.
    pub message: String,
}

/// A `learning` section that `mdp` reads past without interpreting it (any RON value
/// parses; none is checked), for the callers that need the model, S_I, φ and D only.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Unread;

impl<'de> Deserialize<'de> for Unread {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        serde::de::IgnoredAny::deserialize(deserializer)?;
        Ok(Unread)
    }
}

impl Serialize for Unread {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_unit()
    }
}

impl LearningSection for Unread {
    fn check(&self) -> Result<(), FieldError> {
        Ok(())
    }
}

/// A task file read by `mdp` alone: its `learning` section is [`Unread`].
pub type Task = TaskFile<Unread>;

/// A task file as written, with its `learning` section read as `L`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, bound(deserialize = "L: LearningSection"))]
pub struct TaskFile<L> {
    /// Name of the task.
    pub name: String,
    /// The model.
    pub model: ModelSpec,
    /// Propositional formula over labels defining S_I (optional).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial: Option<String>,
    /// Propositional formula over labels making states terminal, for imported models
    /// (Drn, PrismExplicit), which have no terminal states of their own (optional).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub terminal: Option<String>,
    /// The specification φ: co-safe, or any LTLf formula with `semantics: Ltlf`.
    pub formula: String,
    /// How φ is read: `CoSafe` (the default; infinite words, φ syntactically co-safe) or
    /// `Ltlf` (finite traces: an episode ends at a terminal state, and it satisfies φ when
    /// the DFA accepts there; docs/ltlf.md).
    #[serde(default, with = "SemanticsInTask", skip_serializing_if = "is_co_safe")]
    pub semantics: ltl::Semantics,
    /// Demonstrations file, relative to the task file (optional).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub demonstrations: Option<String>,
    /// The learning settings.
    #[serde(default)]
    pub learning: L,
}

/// The task-file spelling of [`ltl::Semantics`]: `CoSafe`, `Ltlf`.
#[derive(Serialize, Deserialize)]
#[serde(remote = "ltl::Semantics", rename = "Semantics")]
enum SemanticsInTask {
    CoSafe,
    #[serde(rename = "Ltlf")]
    Finite,
}

fn is_co_safe(s: &ltl::Semantics) -> bool {
    *s == ltl::Semantics::CoSafe
}

/// A task with its files read and checked.
#[derive(Clone, Debug)]
pub struct LoadedTask<L = Unread> {
    /// The task file as written.
    pub task: TaskFile<L>,
    /// The base MDP M, with S_I from the task's `initial`.
    pub mdp: Mdp,
    /// The grid, for grid tasks (for rendering).
    pub grid: Option<Grid>,
    /// The specification φ.
    pub formula: String,
    /// S_I, in state order.
    pub initial: Vec<StateId>,
    /// The demonstrations, validated against M (empty when the task has none).
    pub demonstrations: Vec<Trajectory>,
    /// The learning settings (checked).
    pub settings: L,
    /// The task file.
    pub path: PathBuf,
    /// The directory relative paths are resolved against.
    pub dir: PathBuf,
    /// The budget of the DFA construction (`max_states`, `max_table_entries`; the
    /// alphabet is the model's) that the formula was checked within, for every later
    /// construction on the task too (`irl::Learner` builds its products within it).
    pub dfa_budget: ltl::BuildOptions,
}

/// 1-based line of the first occurrence of `field:` in `text`, if any.
pub(crate) fn field_line(text: &str, field: &str) -> Option<usize> {
    let key = field.rsplit('.').next().unwrap_or(field);
    text.lines()
        .position(|l| {
            let l = l.trim_start();
            l.strip_prefix(key).is_some_and(|rest| rest.trim_start().starts_with(':'))
                || l.contains(&format!("{key}:"))
                || l.contains(&format!("{key} :"))
        })
        .map(|i| i + 1)
}

/// Which files [`TaskFile::load_with`] reads.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Demonstrations {
    /// Read and check the demonstrations file, if the task names one.
    Read,
    /// Leave it unread (for generating it): the loaded task has no demonstrations.
    Skip,
}

impl<L: LearningSection> TaskFile<L> {
    /// Parse a task file's text (`path` for messages) and check its learning section.
    pub fn parse(text: &str, path: &Path) -> Result<Self, MdpError> {
        let task: Self = ron_from_str(text, path)?;
        if let Err(FieldError { field, message }) = task.learning.check() {
            let field = format!("learning.{field}");
            return Err(MdpError::Invalid {
                path: path.to_path_buf(),
                line: field_line(text, &field),
                field,
                message,
            });
        }
        Ok(task)
    }

    /// The same task with another learning section (for writing a generated task with
    /// the settings of a later layer).
    pub fn with_learning<M>(self, learning: M) -> TaskFile<M> {
        TaskFile {
            name: self.name,
            model: self.model,
            initial: self.initial,
            terminal: self.terminal,
            formula: self.formula,
            semantics: self.semantics,
            demonstrations: self.demonstrations,
            learning,
        }
    }

    /// The task file text (pretty RON).
    pub fn to_ron(&self) -> String {
        let cfg = ron::ser::PrettyConfig::new()
            .struct_names(false)
            .extensions(ron::extensions::Extensions::IMPLICIT_SOME);
        let mut s = ron::ser::to_string_pretty(self, cfg).unwrap_or_default();
        s.push('\n');
        s
    }

    /// Read, parse and check a task file and everything it refers to.
    pub fn load(path: impl AsRef<Path>) -> Result<LoadedTask<L>, MdpError> {
        Self::load_with(path.as_ref(), Demonstrations::Read)
    }

    /// [`TaskFile::load`], reading the demonstrations or not.
    pub fn load_with(path: &Path, demos: Demonstrations) -> Result<LoadedTask<L>, MdpError> {
        Self::load_within(path, demos, &ltl::BuildOptions::default())
    }

    /// [`TaskFile::load_with`], with the formula's DFA built within `budget` (the
    /// command line's `--max-states`, `--max-table-entries`) rather than the default.
    pub fn load_within(
        path: &Path,
        demos: Demonstrations,
        budget: &ltl::BuildOptions,
    ) -> Result<LoadedTask<L>, MdpError> {
        let text = crate::input::read_text(path)?;
        let task = Self::parse(&text, path)?;
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        task.resolve_within(path, &dir, &text, demos, budget)
    }

    /// Resolve the model, initial states and demonstrations of a parsed task; relative
    /// paths are taken from `dir`, and `text` (the file's text) locates fields in messages.
    pub fn resolve(
        self,
        path: &Path,
        dir: &Path,
        text: &str,
        demos: Demonstrations,
    ) -> Result<LoadedTask<L>, MdpError> {
        self.resolve_within(path, dir, text, demos, &ltl::BuildOptions::default())
    }

    /// [`TaskFile::resolve`], with the formula's DFA built within `budget`.
    pub fn resolve_within(
        self,
        path: &Path,
        dir: &Path,
        text: &str,
        demos: Demonstrations,
        budget: &ltl::BuildOptions,
    ) -> Result<LoadedTask<L>, MdpError> {
        // Every construction on the task reads φ as the task says.
        let budget = &ltl::BuildOptions { semantics: self.semantics, ..budget.clone() };
        let invalid = |field: &str, message: String| MdpError::Invalid {
            path: path.to_path_buf(),
            line: field_line(text, field),
            field: field.to_string(),
            message,
        };
        let (mdp, grid) = match &self.model {
            ModelSpec::Grid { map, rows, legend, terminal, slip } => {
                let spec = GridSpec { map, rows, legend, terminal, slip: *slip };
                let grid = load_grid(spec, dir, &invalid)?;
                let mdp = grid.to_mdp().map_err(|e| invalid("model", e.to_string()))?;
                (mdp, Some(grid))
            }
            ModelSpec::Mdp { file } => {
                let p = dir.join(file);
                let ron = crate::import::ModelFile::Ron(p.clone());
                let mdp = crate::import::load(&ron, &Default::default()).map_err(|e| match e {
                    // Parse errors already name the MDP file, line and column.
                    MdpError::Parse { .. } => e,
                    // These name the file already.
                    e @ (MdpError::Io { .. }
                    | MdpError::NotRegularFile { .. }
                    | MdpError::FileTooLarge { .. }) => invalid("model.file", e.to_string()),
                    other => invalid("model.file", format!("{}: {other}", p.display())),
                })?;
                (mdp, None)
            }
            ModelSpec::Drn { .. } | ModelSpec::PrismExplicit { .. } => {
                (self.load_imported(path, dir, text)?, None)
            }
        };
        if self.terminal.is_some()
            && matches!(self.model, ModelSpec::Grid { .. } | ModelSpec::Mdp { .. })
        {
            return Err(invalid(
                "terminal",
                "`terminal` is for imported models (Drn, PrismExplicit); a grid lists its \
                 terminal labels in `model.terminal`, a RON MDP marks states `terminal: true`"
                    .into(),
            ));
        }
        if let Err(message) = check_episodes_end(&mdp, self.semantics) {
            return Err(invalid("semantics", message));
        }
        // The formula must parse, be co-safe, and speak of propositions the model has.
        let formula_what = format!(
            "{}{}: field `formula`",
            path.display(),
            field_line(text, "formula").map(|l| format!(":{l}")).unwrap_or_default()
        );
        check_formula_within(&mdp, &self.formula, &formula_what, budget)?;
        // A proposition of the initial formula that no state carries is a typo, not
        // "false": it would silently change S_I.
        if let Some(f) = self.initial.as_deref().and_then(|f| ltl::parse(f).ok()) {
            if let Some(message) = unknown_labels(&mdp, &f, "initial formula") {
                return Err(invalid("initial", message));
            }
        }
        let initial = initial_states(&mdp, self.initial.as_deref(), path, &invalid)?;
        if initial.is_empty() {
            return Err(invalid(
                "initial",
                "no state satisfies the initial formula; check it against the model's labels"
                    .into(),
            ));
        }
        let mdp = mdp.with_initial(&initial)?;
        let demonstrations = match (&self.demonstrations, demos) {
            (Some(file), Demonstrations::Read) => {
                let p = dir.join(file);
                crate::demo::load_demonstrations(&p, &mdp).map_err(|e| match e {
                    MdpError::Parse { .. } => e,
                    // These name the file already.
                    e @ (MdpError::Io { .. }
                    | MdpError::NotRegularFile { .. }
                    | MdpError::FileTooLarge { .. }) => invalid("demonstrations", e.to_string()),
                    other => invalid("demonstrations", format!("{}: {other}", p.display())),
                })?
            }
            _ => Vec::new(),
        };
        Ok(LoadedTask {
            formula: self.formula.clone(),
            settings: self.learning.clone(),
            task: self,
            mdp,
            grid,
            initial,
            demonstrations,
            path: path.to_path_buf(),
            dir: dir.to_path_buf(),
            dfa_budget: budget.clone(),
        })
    }
}

impl<L> TaskFile<L> {
    /// The MDP of a `Drn` or `PrismExplicit` model, with the task's `terminal` formula
    /// applied (see [`crate::import`]).
    fn load_imported(&self, path: &Path, dir: &Path, text: &str) -> Result<Mdp, MdpError> {
        let file = crate::import::ModelFile::of_spec(&self.model, dir)
            .filter(crate::import::ModelFile::is_imported)
            .expect("load_imported is called for imported models");
        let names_init = |f: &Option<String>| {
            f.as_deref()
                .and_then(|f| ltl::parse(f).ok())
                .is_some_and(|f| f.aps().iter().any(|a| a == "init"))
        };
        let keep_init = names_init(&Some(self.formula.clone()))
            || names_init(&self.initial)
            || names_init(&self.terminal);
        let opts = crate::import::LoadOptions {
            terminal: self.terminal.as_deref(),
            keep_init,
            terminal_in: Some((path, text)),
            ..Default::default()
        };
        crate::import::load(&file, &opts)
    }
}

/// Checks that `formula` parses, is co-safe, speaks only of propositions that `mdp`
/// carries, and has a DFA within the default budget. The error is `MdpError::Formula`
/// (with a caret under a bad token) or `MdpError::Budget`, with `what` (which formula it
/// was: `task.ron:11: field `formula``) as its `what`.
///
/// The one check of a formula: a task file's `formula`, a task made in memory, and a
/// formula given on the command line over a task's (`--formula`, a result's
/// `learn_formula`) all go through it.
pub fn check_formula(mdp: &Mdp, formula: &str, what: &str) -> Result<(), MdpError> {
    check_formula_within(mdp, formula, what, &ltl::BuildOptions::default())
}

/// [`check_formula`] with the DFA built within `budget` instead of the default.
pub fn check_formula_within(
    mdp: &Mdp,
    formula: &str,
    what: &str,
    budget: &ltl::BuildOptions,
) -> Result<(), MdpError> {
    let bad = |message: String| MdpError::Formula { what: what.into(), message };
    let parsed = ltl::parse(formula).map_err(|e| bad(e.render(formula)))?;
    if let Some(message) = unknown_labels(mdp, &parsed, "formula") {
        return Err(bad(message));
    }
    crate::product::build_dfa(mdp, formula, budget).map_err(|e| match e {
        MdpError::Budget { message, .. } => MdpError::Budget { what: what.into(), message },
        MdpError::Formula { message, .. } => bad(message),
        other => bad(other.to_string()),
    })?;
    Ok(())
}

impl<L: LearningSection> LoadedTask<L> {
    /// A task assembled in code rather than read from a file (the Python package's
    /// `ltl_irl.Task`), with a task file's checks: the formula ([`check_formula`]), S_I
    /// (`initial`, else the model's own initial states) not empty, every demonstration a
    /// run of the model, the settings in range. `origin` names the task in messages
    /// (`ltl_irl.Task: field `learning.mu`: …`) and stands for its path; the task's
    /// `model` is `Mdp { file: origin }`, since no file holds it.
    pub fn from_parts(
        origin: &str,
        mdp: Mdp,
        formula: &str,
        semantics: ltl::Semantics,
        initial: Option<Vec<StateId>>,
        demonstrations: Vec<Trajectory>,
        settings: L,
    ) -> Result<Self, MdpError> {
        let path = PathBuf::from(origin);
        let invalid = |field: &str, message: String| MdpError::Invalid {
            path: path.clone(),
            line: None,
            field: field.to_string(),
            message,
        };
        if let Err(FieldError { field, message }) = settings.check() {
            return Err(invalid(&format!("learning.{field}"), message));
        }
        check_episodes_end(&mdp, semantics).map_err(|m| invalid("semantics", m))?;
        let dfa_budget = ltl::BuildOptions { semantics, ..Default::default() };
        check_formula_within(&mdp, formula, &format!("{origin}: formula"), &dfa_budget)?;
        let initial = initial.unwrap_or_else(|| mdp.initial_ids());
        if initial.is_empty() {
            return Err(invalid("initial", "no initial state; give at least one".into()));
        }
        let mdp = mdp.with_initial(&initial)?;
        for tau in &demonstrations {
            tau.validate(&mdp)?;
        }
        let task = TaskFile {
            name: origin.to_string(),
            model: ModelSpec::Mdp { file: origin.to_string() },
            initial: None,
            terminal: None,
            formula: formula.to_string(),
            semantics,
            demonstrations: None,
            learning: settings.clone(),
        };
        Ok(LoadedTask {
            task,
            mdp,
            grid: None,
            formula: formula.to_string(),
            initial,
            demonstrations,
            settings,
            dir: PathBuf::new(),
            path,
            dfa_budget,
        })
    }
}

/// Under finite-trace semantics an episode ends at a terminal state, so a model without
/// one has no episode that satisfies φ: the message says what to give.
fn check_episodes_end(mdp: &Mdp, semantics: ltl::Semantics) -> Result<(), String> {
    if semantics != ltl::Semantics::Finite || (0..mdp.n_states()).any(|s| mdp.is_terminal(s)) {
        return Ok(());
    }
    Err("`Ltlf` reads φ on episodes that end, and no state of the model is terminal: mark the \
         states where an episode ends (a grid's `model.terminal` labels, an imported model's \
         `terminal` formula, `terminal: true` in a RON MDP), or use `semantics: CoSafe`"
        .into())
}

impl<L> LoadedTask<L> {
    /// The product of the task's MDP with the DFA of its formula, read under the task's
    /// semantics (`task.semantics`) within `opts`' budget and alphabet.
    pub fn product(&self, opts: &ltl::BuildOptions) -> Result<crate::Product, MdpError> {
        let opts = ltl::BuildOptions { semantics: self.task.semantics, ..opts.clone() };
        crate::Product::build(&self.mdp, &self.formula, &opts)
    }

    /// How the task reads its formula.
    pub fn semantics(&self) -> ltl::Semantics {
        self.task.semantics
    }

    /// Every file the task reads: the task file, then the map or model files and the
    /// demonstrations file it names (resolved against [`LoadedTask::dir`]), so that a
    /// caller can refuse to write over one of them.
    pub fn input_files(&self) -> Vec<PathBuf> {
        let mut files = vec![self.path.clone()];
        match &self.task.model {
            ModelSpec::Grid { map, .. } => files.extend(map.iter().map(|m| self.dir.join(m))),
            ModelSpec::Mdp { file } | ModelSpec::Drn { file } => files.push(self.dir.join(file)),
            ModelSpec::PrismExplicit { tra, lab, sta } => {
                files.extend([tra, lab].into_iter().chain(sta).map(|f| self.dir.join(f)))
            }
        }
        files.extend(self.task.demonstrations.iter().map(|d| self.dir.join(d)));
        files
    }
}

/// S_I: the model's own initial states, or the states where the propositional formula
/// `initial` holds (paper notes, "Initial states"); `invalid` makes the error of a field.
fn initial_states(
    mdp: &Mdp,
    initial: Option<&str>,
    path: &Path,
    invalid: &dyn Fn(&str, String) -> MdpError,
) -> Result<Vec<StateId>, MdpError> {
    Ok(match initial {
        None => mdp.initial_ids(),
        Some(init) => {
            let f = ltl::parse(init).map_err(|e| MdpError::Formula {
                what: format!("{}: field `initial`", path.display()),
                message: e.render(init),
            })?;
            let (label_sets, state_label) = mdp.label_sets();
            let mut holds_on_set = Vec::with_capacity(label_sets.len());
            for set in label_sets {
                let names: Vec<&str> =
                    set.iter().map(|&p| mdp.aps()[p as usize].as_str()).collect();
                match f.eval_propositional(&|ap| names.contains(&ap)) {
                    Some(v) => holds_on_set.push(v),
                    None => {
                        return Err(invalid(
                            "initial",
                            format!("`{init}` is not propositional; use only &, |, ! and labels"),
                        ));
                    }
                }
            }
            (0..mdp.n_states())
                .filter(|&s| holds_on_set[state_label[s] as usize])
                .map(|s| StateId(s as u32))
                .collect()
        }
    })
}

/// Why `formula` (the task's `what`) speaks of propositions that no state of `mdp` carries:
/// their names, the model's labels, and a note for a name like `Fa` that reads as an
/// operator stuck to a label the model has (`F a`); `None` where every proposition is a
/// label of the model.
fn unknown_labels(mdp: &Mdp, formula: &ltl::Formula, what: &str) -> Option<String> {
    let known = |ap: &str| mdp.aps().iter().any(|a| a == ap);
    let unknown: Vec<String> = formula.aps().into_iter().filter(|ap| !known(ap)).collect();
    if unknown.is_empty() {
        return None;
    }
    let mut message = format!(
        "the {what} speaks of {}, which no state of the model carries (the labels are: {}); \
         check the spelling or the legend",
        unknown.iter().map(|a| format!("'{a}'")).collect::<Vec<_>>().join(", "),
        mdp.aps().join(", ")
    );
    for (name, meant) in ltl::operator_lookalikes(&unknown, &known) {
        message.push_str(&format!(
            "; note: `{name}` is one proposition, for the operator{} write `{meant}`",
            if meant.matches(' ').count() > 1 { "s" } else { "" }
        ));
    }
    Some(message)
}

/// A map whose keys are each given once: a RON map with a repeated key is an error (serde's
/// `BTreeMap` keeps the last value silently, and a legend `{'G': ["g1"], 'G': ["g2"]}` would
/// lose a goal).
fn unique_keys<'de, D, K, V>(de: D) -> Result<BTreeMap<K, V>, D::Error>
where
    D: serde::Deserializer<'de>,
    K: Deserialize<'de> + Ord + std::fmt::Debug,
    V: Deserialize<'de>,
{
    struct Unique<K, V>(std::marker::PhantomData<(K, V)>);
    impl<'de, K, V> serde::de::Visitor<'de> for Unique<K, V>
    where
        K: Deserialize<'de> + Ord + std::fmt::Debug,
        V: Deserialize<'de>,
    {
        type Value = BTreeMap<K, V>;
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("a map such as {'.': [\"w\"], 'R': [\"r\"]}")
        }
        fn visit_map<A: serde::de::MapAccess<'de>>(
            self,
            mut map: A,
        ) -> Result<Self::Value, A::Error> {
            let mut out = BTreeMap::new();
            while let Some((k, v)) = map.next_entry::<K, V>()? {
                if out.contains_key(&k) {
                    return Err(serde::de::Error::custom(format!(
                        "the key {k:?} is given twice; give each key once, with all its labels"
                    )));
                }
                out.insert(k, v);
            }
            Ok(out)
        }
    }
    de.deserialize_map(Unique(std::marker::PhantomData))
}

/// The fields of a `Grid` model.
struct GridSpec<'s> {
    map: &'s Option<String>,
    rows: &'s Option<Vec<String>>,
    legend: &'s BTreeMap<char, Vec<String>>,
    terminal: &'s [String],
    slip: f64,
}

/// The grid of a `Grid` model: its map file (relative to `dir`) or its inline rows, with
/// the slip probability checked; `invalid(field, message)` makes the errors.
fn load_grid(
    spec: GridSpec,
    dir: &Path,
    invalid: &dyn Fn(&str, String) -> MdpError,
) -> Result<Grid, MdpError> {
    let GridSpec { map, rows, legend, terminal, slip } = spec;
    crate::grid::check_slip(slip).map_err(|message| invalid("model.slip", message))?;
    // A terminal label no legend entry gives (a typo, `Y` for `y`) would leave every cell
    // non-terminal without a word.
    let known: std::collections::BTreeSet<&str> =
        legend.values().flatten().map(String::as_str).collect();
    if let Some(label) = terminal.iter().find(|l| !known.contains(l.as_str())) {
        let known: Vec<&str> = known.into_iter().collect();
        return Err(invalid(
            "model.terminal",
            format!(
                "terminal label `{label}` is not a label of the legend ({}): use one of those",
                known.join(", ")
            ),
        ));
    }
    let grid = match (map, rows) {
        (Some(file), None) => {
            let p = dir.join(file);
            let map_text = crate::input::read_text(&p).map_err(|e| {
                let e = e.to_string();
                let why = e.strip_prefix("reading ").map(|rest| format!("cannot read {rest}"));
                invalid("model.map", why.unwrap_or(e))
            })?;
            Grid::parse(&map_text, legend.clone(), terminal.to_vec(), slip)
                .map_err(|e| invalid("model.map", format!("{}: {e}", p.display())))?
        }
        (None, Some(rows)) => Grid::from_rows(rows, legend.clone(), terminal.to_vec(), slip)
            .map_err(|e| invalid("model.rows", e.to_string()))?,
        _ => {
            return Err(invalid(
                "model",
                "give exactly one of `map` (a file) and `rows` (inline)".into(),
            ));
        }
    };

    Ok(grid)
}
