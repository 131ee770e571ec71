//! The package's exceptions and the mapping of library errors onto them, with the
//! messages of the `ltl-irl` CLI (`context: cause`, as `app::cmd::message` joins them):
//!
//! * `FormulaError(ValueError)`: a formula that does not parse, is not co-safe, or speaks
//!   of propositions the model does not carry (`ltl::LtlError`, `MdpError::Formula`);
//! * `TaskError(ValueError)`: any other bad input: a model, a task file, demonstrations,
//!   settings, θ, a policy (the CLI's exit code 2);
//! * `SolverError(RuntimeError)`: a failed run: a solve that did not converge, a budget
//!   reached (the CLI's exit code 1).

use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

create_exception!(
    ltl_irl,
    FormulaError,
    PyValueError,
    "A formula that does not parse, is not co-safe, or names propositions the model lacks."
);
create_exception!(
    ltl_irl,
    TaskError,
    PyValueError,
    "Bad input: a model, task file, demonstrations, settings, θ or policy that does not fit."
);
create_exception!(
    ltl_irl,
    SolverError,
    PyRuntimeError,
    "A failed run: a solve that did not converge, or a construction over its budget."
);

/// The exception of an error of this `kind` (`ltl::ErrorKind`, the library's own
/// classification, which the CLI's exit code reads too).
pub fn exception(kind: ltl::ErrorKind, message: String) -> PyErr {
    match kind {
        ltl::ErrorKind::BadFormula => FormulaError::new_err(message),
        ltl::ErrorKind::BadInput => TaskError::new_err(message),
        ltl::ErrorKind::FailedRun => SolverError::new_err(message),
    }
}

/// A formula error of `ltl` for `formula`: over the construction's budget is a failed
/// run, anything else bad input shown with a caret (`ltl-irl dfa`'s messages).
pub fn ltl_error(e: &ltl::LtlError, formula: &str) -> PyErr {
    let message = match e.kind() {
        ltl::ErrorKind::FailedRun => format!("the DFA construction stopped at its budget: {e}"),
        _ => format!("invalid formula: {}", e.render(formula)),
    };
    exception(e.kind(), message)
}

/// An `mdp` error after `context`, by `mdp::MdpError::kind`: formula errors are
/// [`FormulaError`], a construction over its budget (a run that failed, exit 1 in the CLI)
/// [`SolverError`], the rest [`TaskError`].
pub fn mdp_error(context: &str, e: mdp::MdpError) -> PyErr {
    exception(e.kind(), format!("{context}: {e}"))
}

/// An `irl` error after `context`, by `irl::IrlError::kind`, which the CLI's exit code
/// reads too: solver failures (and parts that do not fit, a bug) are [`SolverError`],
/// formula errors [`FormulaError`], other input errors [`TaskError`].
pub fn irl_error(context: &str, e: irl::IrlError) -> PyErr {
    exception(e.kind(), format!("{context}: {e}"))
}

/// A bad argument of a Python call: [`TaskError`] with `what: message`.
pub fn bad_input(what: &str, message: impl std::fmt::Display) -> PyErr {
    TaskError::new_err(format!("{what}: {message}"))
}
