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
mod model;
mod options;
mod policy;
mod q;
pub mod reach;
mod scc;
mod system;
#[cfg(test)]
mod test_grid;
mod y_bar;

pub use adjoint::{Assembly, DjDy, GradientRequest};
pub use budget::{DEFAULT_TIME_LIMIT, TIME_LIMIT_OPTION, check_time_limit};
pub use derivative::DQ;
pub use evaluator::Evaluator;
pub use features::{Features, MAX_FEATURE_ENTRIES};
pub use model::PolicyModel;
pub use options::{
    EvalOptions, GradientMode, IluOrder, LU_FALLBACK_KRYLOV_ITERS, LinearMethod, QMethod,
    SolverOptions,
};
pub use policy::{log_softmax_policy, softmax_policy};
pub use q::QSolution;
pub use system::{Passes, SystemStats};
pub use y_bar::{FORWARD_TOL, Target, YBar, YBarSolver};

/// How far outside [0, 1] a computed probability may fall by round-off: it is then
/// clamped into [0, 1]; beyond, the answer is refused ([`SolverError::NotAProbability`]).
pub const PROBABILITY_TOL: f64 = 1e-9;

/// `values` as probabilities: each finite and within [`PROBABILITY_TOL`] of [0, 1],
/// clamped into it (round-off, such as −6·10⁻¹⁰⁵ for 0, is never printed); the first
/// value that is not is [`SolverError::NotAProbability`] (`what` at index `state_of(i)`,
/// with the residual of the system it came from and `advice`).
pub fn check_probabilities(
    values: &mut [f64],
    (what, advice): (&'static str, &'static str),
    residual: f64,
    state_of: impl Fn(usize) -> usize,
) -> Result<(), SolverError> {
    for (i, v) in values.iter_mut().enumerate() {
        if !(*v >= -PROBABILITY_TOL && *v <= 1.0 + PROBABILITY_TOL) {
            return Err(SolverError::NotAProbability {
                what,
                state: state_of(i),
                value: *v,
                residual,
                advice,
            });
        }
        *v = v.clamp(0.0, 1.0);
    }
    Ok(())
}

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
    /// A probability computed outside [0, 1] beyond round-off
    /// ([`PROBABILITY_TOL`]): the system is too ill-conditioned in floating point for
    /// its answer to be trusted (an exit 1 beats a wrong number).
    #[error(
        "{what} is {value:.6e} at state {state}, not a probability (outside [0, 1] by more \
         than {tol:.0e}; relative residual of its system {residual:.2e}): the system is too \
         ill-conditioned in double precision at this policy (typically a policy so close to \
         deterministic that a cycle is left with probability below 1e-16); {advice}",
        tol = PROBABILITY_TOL
    )]
    NotAProbability {
        /// What was computed (`ȳ`, `P_max`, …).
        what: &'static str,
        /// The state where it is out of range.
        state: usize,
        /// Its value.
        value: f64,
        /// The relative residual of the system it solves.
        residual: f64,
        /// What to change.
        advice: &'static str,
    },
    /// A policy's ȳ outside [P_min, P_max] at a state (beyond round-off): one of the two
    /// computations is wrong, and neither is printed.
    #[error(
        "{what} is {value:.9} at state {state}, outside [P_min, P_max] = [{lower:.9}, \
         {upper:.9}]{by}: one of the two solves is wrong (the model is too ill-conditioned \
         for double precision at this policy); {advice}",
        by = if *.graph { " (found by graph analysis)" } else { "" }
    )]
    AgainstBounds {
        /// What was computed.
        what: &'static str,
        /// The state.
        state: usize,
        /// Its value.
        value: f64,
        /// P_min there.
        lower: f64,
        /// P_max there.
        upper: f64,
        /// Whether the bounds come from graph analysis (exact) rather than iteration.
        graph: bool,
        /// What to change.
        advice: &'static str,
    },
    /// A solution whose forward error bound is too large to print
    /// ([`FORWARD_TOL`]): the residual is small, but the chain stays so long in the
    /// transient states that it does not bound the error.
    #[error(
        "{what} cannot be trusted: its error may reach {bound:.1e} (the residual {residual:.1e} \
         times {tau:.1e}, the longest expected stay of the chain in the transient states); \
         solve with `--method direct` (exact, with the elimination of Grassmann, Taksar and \
         Heyman on band blocks), or lower |θ| so that the policy is less close to \
         deterministic"
    )]
    Inaccurate {
        /// What was computed.
        what: &'static str,
        /// The bound on its error, ∞-norm.
        bound: f64,
        /// ‖(I − P_π)⁻¹ 1‖∞.
        tau: f64,
        /// ‖b − A z‖∞.
        residual: f64,
    },
    /// A broken internal invariant (a bug: please report it).
    #[error("internal error: {0}")]
    Internal(String),
}

#[cfg(test)]
mod tests {
    use super::{PROBABILITY_TOL, SolverError, check_probabilities};

    /// Round-off within [`PROBABILITY_TOL`] is clamped; anything further, a NaN or an
    /// infinity is refused at the first such state.
    #[test]
    fn probabilities_are_clamped_within_round_off_and_refused_beyond() {
        type Case<'a> = (&'a [f64], Result<&'a [f64], usize>);
        let cases: &[Case] = &[
            (&[0.0, 0.5, 1.0], Ok(&[0.0, 0.5, 1.0])),
            (&[-5.9e-105, 1.0 + 1e-15, 0.25], Ok(&[0.0, 1.0, 0.25])),
            (&[-0.5 * PROBABILITY_TOL, 1.0 + 0.5 * PROBABILITY_TOL], Ok(&[0.0, 1.0])),
            (&[0.5, -1.0, 0.5], Err(1)),
            (&[1.0 + 2.0 * PROBABILITY_TOL], Err(0)),
            (&[0.1, 1.95e10], Err(1)),
            (&[f64::NAN], Err(0)),
            (&[0.0, f64::INFINITY], Err(1)),
        ];
        for (values, want) in cases {
            let mut v = values.to_vec();
            let got = check_probabilities(&mut v, ("ȳ", "advice"), 1e-16, |i| i + 10);
            match (got, want) {
                (Ok(()), Ok(w)) => assert_eq!(&v[..], *w, "{values:?}"),
                (Err(SolverError::NotAProbability { state, .. }), Err(i)) => {
                    assert_eq!(state, i + 10, "{values:?}")
                }
                (got, want) => panic!("{values:?}: {got:?}, want {want:?}"),
            }
        }
    }
}
