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
pub mod draws;
pub mod evaluate;
pub mod expert;
pub mod features;
pub mod objective;
pub mod optim;
pub mod overrides;
pub mod policy_spec;
pub mod settings;
pub mod shortest_path;
pub mod wire;

pub use cases::{Case, FitOptions, FitResult, Learner, Satisfaction, SolverStats};
pub use draws::Draws;
pub use evaluate::{
    AgainstBest, OverInitial, PolicyEvaluation, against_best, evaluate_policy, reachability,
};
pub use expert::{Boltzmann, SoftPolicy};
pub use mdp::ErrorKind;
pub use mdp::Terminal;
pub use objective::{Aggregate, Evaluation, GradientAssembly, Problem, Wanted};
pub use optim::{
    OptimResult, Optimizer, SMALL_CHANGES, StopReason, StopRule, TraceEntry, minimize,
    minimize_until,
};
pub use overrides::{
    AggregateName, OptimizerName, OverrideError, SettingsOverrides, Spelling, check_case_formula,
    gradient_from_name, policy_model_from_name, terminal_from_name,
};
pub use policy_spec::{ExtremumEvaluation, PolicySpec, evaluate_extremum};
pub use settings::{InitTheta, LearningSettings, LoadedTask, Task};
pub use shortest_path::ShortestPath;
pub use solvers::{GradientMode, PolicyModel};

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
    /// P_max or P_min could not be computed (`solvers::reach`): a precision out of range
    /// is bad input, any other failure (the bounds did not meet, a time limit) a failed
    /// run.
    #[error("computing {what}: {error}")]
    Reach {
        /// `P_max` or `P_min`.
        what: &'static str,
        /// Why.
        error: solvers::reach::ReachError,
    },
    /// A byte form ([`wire`]) that cannot be read: of another version, or corrupted.
    #[error("{0}")]
    Bytes(String),
}

impl IrlError {
    /// Whose fault the error is, what both front ends read (the command line's exit code,
    /// the Python package's exception class): any solver failure, whatever its kind (did
    /// not converge, singular, a budget exceeded, …), a θ where the objective cannot be
    /// evaluated, parts of a problem that do not fit (a bug), P_max that could not be
    /// computed and a model's budget reached are failed runs; a formula is a bad formula
    /// ([`mdp::MdpError::kind`]); everything else is bad input.
    pub fn kind(&self) -> ErrorKind {
        match self {
            IrlError::Solver(_) | IrlError::Numerical(_) | IrlError::Dimension(_) => {
                ErrorKind::FailedRun
            }
            IrlError::Reach { error: solvers::reach::ReachError::Input(_), .. } => {
                ErrorKind::BadInput
            }
            IrlError::Reach { .. } => ErrorKind::FailedRun,
            IrlError::Mdp(m) => m.kind(),
            _ => ErrorKind::BadInput,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{ErrorKind, IrlError};
    use solvers::SolverError as S;
    use solvers::reach::ReachError as R;

    #[test]
    fn every_solver_failure_and_budget_is_a_failed_run_and_input_errors_are_bad_input() {
        use ErrorKind::{BadFormula, BadInput, FailedRun};
        let budget = || mdp::MdpError::Budget { what: "formula".into(), message: "m".into() };
        let formula = || mdp::MdpError::Formula { what: "formula".into(), message: "m".into() };
        let cases: Vec<(IrlError, ErrorKind)> = vec![
            (
                S::NotConverged { what: "Q".into(), iterations: 3, residual: 1.0, advice: "" }
                    .into(),
                FailedRun,
            ),
            (S::Singular { what: "block".into() }.into(), FailedRun),
            (S::Dimension("d".into()).into(), FailedRun),
            (S::NonFinite("x".into()).into(), FailedRun),
            (S::Internal("i".into()).into(), FailedRun),
            (
                S::OverTime { what: "Q".into(), limit: 1.0, iterations: 3, residual: 1.0 }.into(),
                FailedRun,
            ),
            (IrlError::Numerical("n".into()), FailedRun),
            (IrlError::Dimension("d".into()), FailedRun),
            (IrlError::Mdp(budget()), FailedRun),
            (IrlError::Reach { what: "P_max", error: R::Input("i".into()) }, BadInput),
            (
                IrlError::Reach {
                    what: "P_max",
                    error: R::Inconsistent { what: "P_max", lower: 0.0, upper: 0.1, attained: 1.0 },
                },
                FailedRun,
            ),
            (IrlError::Mdp(formula()), BadFormula),
            (IrlError::Mdp(mdp::MdpError::NoInitial), BadInput),
            (IrlError::Theta("t".into()), BadInput),
            (IrlError::Demonstrations("d".into()), BadInput),
            (IrlError::Feature { name: "f".into(), message: "m".into() }, BadInput),
        ];
        for (e, want) in cases {
            assert_eq!(e.kind(), want, "{e}");
        }
        assert_eq!(budget().kind(), FailedRun);
        let ltl_budget = ltl::Dfa::build(
            "F a & F b",
            &ltl::BuildOptions { max_states: 1, ..Default::default() },
        );
        assert_eq!(ltl_budget.map(|_| ()).unwrap_err().kind(), FailedRun);
        assert_eq!(ltl::parse("a U").map(|_| ()).unwrap_err().kind(), BadFormula);
    }
}
