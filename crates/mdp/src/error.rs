//! The errors of the `mdp` crate: every variant carries what a user needs to find and fix
//! the bad input (the state and action of a bad row, the trajectory and step of a bad
//! demonstration, the file, line and field of a bad task file).

use std::path::PathBuf;

/// An error building, reading or combining MDPs.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MdpError {
    /// A probability in a row is negative or NaN.
    #[error(
        "state {state}, action {action}: probability {} of target {target} is negative or not a number; use a probability in [0, 1]",
        crate::Short(*.prob)
    )]
    BadProbability {
        /// Name of the state.
        state: String,
        /// Name of the action.
        action: String,
        /// Name (or index) of the target.
        target: String,
        /// The offending value.
        prob: f64,
    },
    /// A row does not sum to 1 (tolerance 1e-9).
    #[error(
        "state {state}, action {action}: probabilities sum to {}, not 1; make the row a distribution",
        crate::Short(*.sum)
    )]
    RowSum {
        /// Name of the state.
        state: String,
        /// Name of the action.
        action: String,
        /// The sum found.
        sum: f64,
    },
    /// A target (or a state given to the builder) is not a state of the MDP.
    #[error(
        "state {state}, action {action}: target {target} is out of range (the MDP has {n_states} states); add the state first"
    )]
    TargetOutOfRange {
        /// Name of the state.
        state: String,
        /// Name of the action.
        action: String,
        /// The bad index.
        target: usize,
        /// Number of states.
        n_states: usize,
    },
    /// A state index handed to the builder does not exist.
    #[error("state index {state} is out of range (the MDP has {n_states} states)")]
    StateOutOfRange {
        /// The bad index.
        state: usize,
        /// Number of states.
        n_states: usize,
    },
    /// An action index or name that is not declared.
    #[error("state {state}: unknown action {action}; declare it among the actions ({known})")]
    UnknownAction {
        /// Name of the state.
        state: String,
        /// The action (index or name).
        action: String,
        /// The declared actions, comma separated.
        known: String,
    },
    /// A label that is not among the declared atomic propositions.
    #[error(
        "state {state}: unknown label `{label}`; declare it among the atomic propositions ({known})"
    )]
    UnknownLabel {
        /// Name of the state.
        state: String,
        /// The label.
        label: String,
        /// The declared propositions, comma separated.
        known: String,
    },
    /// Two states with one name.
    #[error("state name `{state}` is used twice; give every state its own name")]
    DuplicateState {
        /// The name.
        state: String,
    },
    /// Two rows for one action at one state.
    #[error("state {state}: action {action} has two rows; give each action at most one row")]
    DuplicateAction {
        /// Name of the state.
        state: String,
        /// Name of the action.
        action: String,
    },
    /// A terminal state has an action.
    #[error(
        "state {state} is terminal but has a row for action {action}; remove the row or the terminal mark"
    )]
    TerminalWithRows {
        /// Name of the state.
        state: String,
        /// Name of the action.
        action: String,
    },
    /// A non-terminal state without actions.
    #[error("state {state} is not terminal and has no rows; give it an action or mark it terminal")]
    NoRows {
        /// Name of the state.
        state: String,
    },
    /// No initial state.
    #[error("no initial state; mark at least one state initial")]
    NoInitial,
    /// A bad ASCII map of a grid world.
    #[error("grid map, line {line}, column {col}: {message}")]
    GridMap {
        /// 1-based line of the map.
        line: usize,
        /// 1-based column (character) of the map.
        col: usize,
        /// What is wrong.
        message: String,
    },
    /// A formula that does not parse or whose DFA cannot be built.
    #[error("{what}: {message}")]
    Formula {
        /// Which formula (for instance "formula" or "initial").
        what: String,
        /// The rendered error, with a caret under the bad token.
        message: String,
    },
    /// A construction stopped at its budget (the DFA's states or table entries,
    /// `ltl::BuildOptions`): a failed run, not bad input.
    #[error("{what}: the DFA construction stopped at its budget: {message}")]
    Budget {
        /// Which formula (as in [`MdpError::Formula`]).
        what: String,
        /// The budget's error, naming the limit and how to raise it.
        message: String,
    },
    /// The DFA and the MDP do not fit together.
    #[error("product: {0}")]
    Product(String),
    /// A demonstration that is not a run of the MDP.
    #[error("trajectory {name}, step {step}: {message}")]
    Trajectory {
        /// Name of the trajectory.
        name: String,
        /// 0-based step (index into its states).
        step: usize,
        /// What is wrong.
        message: String,
    },
    /// A policy vector that does not fit the product.
    #[error("policy: {0}")]
    Policy(String),
    /// A file could not be read.
    #[error("reading {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// An input file that is a FIFO, a device or a directory, refused before reading.
    #[error("reading {}: it is {kind}, not a regular file; give the path of a file", path.display())]
    NotRegularFile {
        /// The file.
        path: PathBuf,
        /// What it is instead (`a character device`).
        kind: String,
    },
    /// An input file over [`crate::input::MAX_INPUT_BYTES`], refused before reading.
    #[error(
        "reading {}: the file has {bytes} bytes, over the limit of {limit} bytes ({} MiB) for an input file; use a smaller file",
        path.display(),
        limit >> 20
    )]
    FileTooLarge {
        /// The file.
        path: PathBuf,
        /// Its size.
        bytes: u64,
        /// The limit.
        limit: u64,
    },
    /// A file that is not valid RON for what it should hold.
    #[error("{}:{line}:{col}: {message}", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        col: usize,
        /// The parser's message (names the field).
        message: String,
    },
    /// A field with a value out of its range, or inconsistent with the rest of the file.
    #[error("{}{}: field `{field}`: {message}", path.display(), line.map(|l| format!(":{l}")).unwrap_or_default())]
    Invalid {
        /// The file.
        path: PathBuf,
        /// 1-based line of the field, when it can be found.
        line: Option<usize>,
        /// The field (dotted path, e.g. `learning.gamma`).
        field: String,
        /// What is wrong and what is allowed.
        message: String,
    },
    /// A bad line in an imported model file (Storm DRN, PRISM explicit).
    #[error("{}:{line}: {message}", path.display())]
    Import {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// What is wrong and how to fix it.
        message: String,
    },
    /// A model file that its format cannot read as given (a grid map without its legend,
    /// a slip probability out of range).
    #[error("{0}")]
    Model(String),
    /// The random task generator found no satisfiable task.
    #[error("generator: {0}")]
    Generator(String),
}

impl MdpError {
    /// Whose fault the error is ([`crate::ErrorKind`]): a construction stopped at its
    /// budget ([`MdpError::Budget`]) is a failed run, a formula that does not parse, is
    /// not co-safe or names labels the model lacks ([`MdpError::Formula`]) a bad formula,
    /// and every other variant is about the input.
    pub fn kind(&self) -> crate::ErrorKind {
        match self {
            MdpError::Budget { .. } => crate::ErrorKind::FailedRun,
            MdpError::Formula { .. } => crate::ErrorKind::BadFormula,
            _ => crate::ErrorKind::BadInput,
        }
    }
}
