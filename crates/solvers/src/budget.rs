//! The wall-clock budget of a solve: every iterative loop (Krylov and Jacobi iterations,
//! (quasi-)Newton steps, fixed-point and accelerated sweeps, interval-iteration sweeps)
//! has an iteration limit and, through a [`Deadline`], a time limit
//! ([`crate::SolverOptions::time_limit`], [`crate::reach::ReachOptions::time_limit`]).
//! Iteration limits alone do not bound the time: their product over nested loops (Newton
//! steps × block solves × Krylov iterations × fallbacks) can be hours where γ is close
//! to one. A loop that passes its deadline stops with [`crate::SolverError::OverTime`]
//! (or [`crate::reach::ReachError::OverTime`]), naming the solve, its residual and the
//! option.

use crate::SolverError;
use std::time::{Duration, Instant};

/// The option (CLI flag and field) that sets the time limit, for messages.
pub const TIME_LIMIT_OPTION: &str = "`--solve-time-limit SECONDS` (SolverOptions::time_limit)";

/// Advice of a Krylov or Jacobi solve that stopped at its iteration limit.
pub(crate) const LINEAR_ADVICE: &str =
    "raise the limit with `--linear-max-iters N` (SolverOptions::max_iters)";

/// Advice of a Q solve that stopped at its iteration limit.
pub(crate) const Q_ADVICE: &str = "raise the limit with `--newton-max-iters N` \
     (EvalOptions::max_iters), or lower |θ|: the softmax fixed point may not be unique";

/// Default time limit of one solve, in seconds: 600. Far above any one solve of the
/// problems the benchmarks measure (a cold full evaluation of the 414 000-state N = 300
/// grid takes about 3 s, `cargo xtask bench-solvers`), and short enough that a run that
/// would not end is reported within minutes.
pub const DEFAULT_TIME_LIMIT: f64 = 600.0;

/// When a solve must stop: `limit` seconds after it started (no deadline for an infinite
/// limit).
#[derive(Copy, Clone, Debug, PartialEq)]
pub(crate) struct Deadline {
    at: Option<Instant>,
    /// The limit in seconds, for messages.
    limit: f64,
}

impl Default for Deadline {
    fn default() -> Self {
        Deadline::NONE
    }
}

impl Deadline {
    /// No deadline.
    pub(crate) const NONE: Deadline = Deadline { at: None, limit: f64::INFINITY };

    /// `limit` seconds from now; none where `limit` is infinite (or too large for an
    /// `Instant`). A limit of 0 (or a negative or NaN one, which the options reject)
    /// has passed at once.
    pub(crate) fn after(limit: f64) -> Deadline {
        let now = Instant::now();
        if limit.is_nan() || limit <= 0.0 {
            return Deadline { at: Some(now), limit };
        }
        let at = Duration::try_from_secs_f64(limit).ok().and_then(|d| now.checked_add(d));
        Deadline { at, limit }
    }

    /// True once the deadline has passed.
    pub(crate) fn passed(self) -> bool {
        self.at.is_some_and(|at| Instant::now() >= at)
    }

    /// [`SolverError::OverTime`] for `what` (built only then) once the deadline has
    /// passed, with the iterations made and the residual reached.
    pub(crate) fn check(
        self,
        what: impl FnOnce() -> String,
        iterations: usize,
        residual: f64,
    ) -> Result<(), SolverError> {
        if self.passed() { Err(self.error(what(), iterations, residual)) } else { Ok(()) }
    }

    /// The [`SolverError::OverTime`] of this deadline.
    pub(crate) fn error(self, what: String, iterations: usize, residual: f64) -> SolverError {
        SolverError::OverTime { what, limit: self.limit, iterations, residual }
    }
}

/// Checks a time limit given by a user: a positive number of seconds (`inf` for none).
pub fn check_time_limit(limit: f64) -> Result<(), String> {
    if limit > 0.0 {
        Ok(())
    } else {
        Err(format!(
            "the time limit of a solve must be a positive number of seconds (or inf), not {}",
            mdp::Short(limit)
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::Deadline;

    #[test]
    fn a_zero_limit_has_passed_at_once_and_an_infinite_one_never_passes() {
        assert!(Deadline::after(0.0).passed());
        assert!(Deadline::after(f64::NAN).passed());
        assert!(!Deadline::after(f64::INFINITY).passed());
        assert!(!Deadline::after(1e300).passed());
        assert!(!Deadline::after(3600.0).passed());
        assert!(!Deadline::NONE.passed());
    }
}
