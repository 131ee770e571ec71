//! The linear systems of the method: the softmax Q fixed point (paper Eq. 3) in V-form,
//! dQ/dθ (Eq. 7 and the exact derivative), the satisfaction probability ȳ (Eq. 5) and
//! dȳ/dθ (Eq. 9, corrected), and gradients of scalar objectives by the adjoint method,
//! with faer's sparse LU and with iterative methods.
//!
//! The entry point is [`Evaluator`]: built once per task (the structure of every system,
//! the strongly connected components and the symbolic LU analyses do not depend on θ),
//! then asked for Q, ȳ and their derivatives at each θ.
//!
//! Architecture invariants: this crate does no I/O and prints nothing; every iterative
//! result carries its residual; a solve that fails says so with an error, never with a
//! value that is not a solution.
#![allow(non_snake_case)]

mod adjoint;
mod bellman;
mod budget;
mod derivative;
mod evaluator;
mod features;
mod linalg;
mod options;
mod policy;
mod q;
pub mod reach;
mod system;
#[cfg(test)]
mod test_grid;
mod y_bar;

pub use adjoint::{Assembly, DjDy, GradientRequest, YAdjoint};
pub use budget::{DEFAULT_TIME_LIMIT, TIME_LIMIT_OPTION, check_time_limit};
pub use derivative::DQ;
pub use evaluator::Evaluator;
pub use features::Features;
pub use options::{
    EvalOptions, GradientMode, LU_FALLBACK_KRYLOV_ITERS, LinearMethod, QMethod, SolverOptions,
};
pub use policy::{bellman_residual, log_softmax_policy, softmax_policy};
pub use q::QSolution;
pub use system::SystemStats;
pub use y_bar::{Target, YBar, YBarSolver};

/// Errors of the solvers: each says which system failed and what the numbers were.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum SolverError {
    /// An iteration stopped at its limit or diverged.
    #[error(
        "{what} did not converge: residual {residual:.3e} after {iterations} iterations; {advice}"
    )]
    NotConverged {
        /// Which iteration.
        what: String,
        /// Iterations made.
        iterations: usize,
        /// Residual reached.
        residual: f64,
        /// What to change: the option that raises the limit (its CLI flag and field).
        advice: &'static str,
    },
    /// An iteration ran past its time budget ([`SolverOptions::time_limit`]).
    #[error(
        "{what} stopped at its time limit of {} s: residual {residual:.3e} after \
         {iterations} iterations; raise it with {option}",
        mdp::Short(*.limit),
        option = budget::TIME_LIMIT_OPTION
    )]
    OverTime {
        /// Which iteration.
        what: String,
        /// The limit, in seconds.
        limit: f64,
        /// Iterations made.
        iterations: usize,
        /// Residual reached.
        residual: f64,
    },
    /// A linear system was singular.
    #[error("singular system: {what}")]
    Singular {
        /// Which system or block.
        what: String,
    },
    /// Inputs of mismatched sizes.
    #[error("dimension mismatch: {0}")]
    Dimension(String),
    /// An input entry that is NaN or infinite.
    #[error("not a finite number: {0}")]
    NonFinite(String),
    /// A broken internal invariant (a bug: please report it).
    #[error("internal error: {0}")]
    Internal(String),
}
