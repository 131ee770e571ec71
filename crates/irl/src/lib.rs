//! Inverse reinforcement learning with side information (paper Secs. 3–5): reward
//! features (Table 1 and the automatic ones), the objectives J_mle (Eq. 4) and J_side
//! (Eq. 6) with exact or paper-mode gradients, optimisers (gradient descent as in the
//! paper, L-BFGS), the paper's three cases, the task file's learning settings, and ȳ under
//! a given policy.
//!
//! Architecture invariants: no I/O and no printing (progress is reported through a
//! callback); numerics live in `solvers`, structure in `mdp`; every result carries the
//! names of its features next to their weights.

pub mod cases;
pub mod evaluate;
pub mod expert;
pub mod features;
pub mod objective;
pub mod optim;
pub mod settings;

pub use cases::{Case, FitOptions, FitResult, Learner, Satisfaction, SolverStats};
pub use evaluate::{AgainstBest, OverInitial, PolicyEvaluation, against_best, evaluate_policy};
pub use expert::{Boltzmann, SoftPolicy};
pub use objective::{Aggregate, Evaluation, GradientAssembly, Problem, Wanted};
pub use optim::{
    OptimResult, Optimizer, StopReason, StopRule, TraceEntry, minimize, minimize_until,
};
pub use settings::{InitTheta, LearningSettings, LoadedTask, Task};
pub use solvers::GradientMode;

/// Errors of the `irl` crate; each names the setting, feature or input to fix.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum IrlError {
    /// A feature name that is unknown or does not fit the model.
    #[error("feature '{name}': {message}")]
    Feature {
        /// The name as written.
        name: String,
        /// What is wrong.
        message: String,
    },
    /// A learning setting out of range (the field within the settings, e.g. `mu`).
    #[error("setting {0}")]
    Setting(#[from] mdp::FieldError),
    /// A θ that does not fit.
    #[error("θ: {0}")]
    Theta(String),
    /// The demonstrations do not fit the model.
    #[error("demonstrations: {0}")]
    Demonstrations(String),
    /// A model or task error.
    #[error(transparent)]
    Mdp(#[from] mdp::MdpError),
    /// A solver failure: the one variant a caller matches to tell a failed run from bad
    /// input.
    #[error(transparent)]
    Solver(#[from] solvers::SolverError),
    /// The optimiser reached a θ where the objective cannot be evaluated (a solve failed
    /// or gave a value that is not finite): a failed run, not bad input.
    #[error("θ: {0}")]
    Numerical(String),
    /// Parts of a problem assembled in code that do not fit together (features, counts
    /// and the MDP of different sizes): a bug in the caller.
    #[error("problem: {0}")]
    Dimension(String),
}
