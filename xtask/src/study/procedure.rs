//! The three procedures of Figures 3 and 4 and how long they run:
//! * *paper procedure*: the paper's gradient descent, fixed step, at most a number of
//!   iterations, the task's tolerances, λ = 0; with the `paper` (Eq. 7) or the `exact`
//!   gradient (paper notes, "Eq. (7) is an approximation"). The paper states neither its
//!   step nor its stopping rule: both are this project's choice.
//! * *converged*: the tool's default, L-BFGS with the exact gradient, run to the task's
//!   tolerances (a stationary point).
//!
//! All from θ₀ = 0 with λ = 0 ([`Procedure::options`]).

use irl::{FitOptions, GradientMode, InitTheta, Optimizer};

/// How long the procedures run.
#[derive(Clone, Debug)]
pub struct Budget {
    /// Iterations of the paper procedure.
    pub gd_iters: usize,
    /// Step of the paper procedure.
    pub gd_step: f64,
    /// Iteration limit of the converged runs (None: the task's).
    pub converged_iters: Option<usize>,
}

impl Budget {
    /// The budget of the committed results: step 0.01, 2000 iterations, the task's limit
    /// for L-BFGS.
    pub fn full() -> Self {
        Self { gd_iters: 2000, gd_step: 0.01, converged_iters: None }
    }

    /// The reduced budget of `--quick`: 20 iterations of each.
    pub fn quick() -> Self {
        Self { gd_iters: 20, gd_step: 0.01, converged_iters: Some(20) }
    }
}

/// One of the three configurations of Figures 3 and 4.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub(crate) enum Procedure {
    /// Gradient descent, paper gradient.
    Paper,
    /// Gradient descent, exact gradient.
    Exact,
    /// L-BFGS, exact gradient, to the task's tolerances.
    Converged,
}

/// The procedures in the order of the figures.
pub(crate) const PROCEDURES: [Procedure; 3] =
    [Procedure::Paper, Procedure::Exact, Procedure::Converged];

impl Procedure {
    /// The name in ids, JSON and file names.
    pub(crate) fn key(self) -> &'static str {
        match self {
            Procedure::Paper => "paper",
            Procedure::Exact => "exact",
            Procedure::Converged => "converged",
        }
    }

    /// The procedure of [`Procedure::key`] `key` (any other key: converged).
    pub(crate) fn of(key: &str) -> Procedure {
        match key {
            "paper" => Procedure::Paper,
            "exact" => Procedure::Exact,
            _ => Procedure::Converged,
        }
    }

    /// What it runs, for a run's description.
    pub(crate) fn describe(self, budget: &Budget) -> String {
        match self {
            Procedure::Paper => format!(
                "paper procedure, paper gradient (GD, step {}, ≤ {} iterations, Eq. 7)",
                budget.gd_step, budget.gd_iters
            ),
            Procedure::Exact => format!(
                "paper procedure, exact gradient (GD, step {}, ≤ {} iterations)",
                budget.gd_step, budget.gd_iters
            ),
            Procedure::Converged => "converged (L-BFGS, exact gradient)".into(),
        }
    }

    /// The name in the figures' titles and tables.
    pub(crate) fn short(self) -> &'static str {
        match self {
            Procedure::Paper => "GD, paper gradient",
            Procedure::Exact => "GD, exact gradient",
            Procedure::Converged => "L-BFGS, converged",
        }
    }

    /// The fit options of this procedure from the task's settings.
    pub(crate) fn options(self, task: &irl::LoadedTask, budget: &Budget) -> FitOptions {
        let mut o = FitOptions::new(task.settings.clone());
        let s = &mut o.settings;
        s.lambda = 0.0;
        s.init = InitTheta::Zeros;
        match self {
            Procedure::Paper | Procedure::Exact => {
                s.optimizer = Optimizer::Gd { step: budget.gd_step };
                s.max_iters = budget.gd_iters;
                s.gradient = if self == Procedure::Paper {
                    GradientMode::Paper
                } else {
                    GradientMode::Exact
                };
            }
            Procedure::Converged => {
                s.optimizer = Optimizer::Lbfgs;
                s.gradient = GradientMode::Exact;
                if let Some(n) = budget.converged_iters {
                    s.max_iters = n;
                }
            }
        }
        o
    }
}
