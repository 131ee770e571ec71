//! The learning settings of a task file (its `learning` section) and the task type that
//! reads them: [`Task`] is `mdp`'s task file with this crate's [`LearningSettings`], so
//! one parse reads the model, S_I, φ, D and the settings, and every error names the file,
//! line and field.
//!
//! Each setting is the type the learning code uses: [`Aggregate`] (g, paper Eq. 6),
//! [`GradientMode`] (paper notes, "Eq. (7) is an approximation"), [`Optimizer`],
//! [`InitTheta`]. The task file spells their variants as RON enum variants (`Sum`,
//! `SoftMin(tau: 0.1)`, `Gd(step: 0.5)`); results written as JSON keep the kebab-case
//! names of the types themselves (`sum`, `soft-min`), so the task-file spelling of the
//! three shared enums is declared here with serde's `remote` derive, which checks at
//! compile time that it lists exactly the type's variants.

use crate::objective::Aggregate;
use crate::optim::{Optimizer, StopRule};
use mdp::{FieldError, LearningSection, Short, Terminal};
use serde::{Deserialize, Serialize};
use solvers::{GradientMode, PolicyModel};

/// A task file with its learning settings.
pub type Task = mdp::TaskFile<LearningSettings>;

/// A loaded task with its learning settings.
pub type LoadedTask = mdp::LoadedTask<LearningSettings>;

/// The starting θ.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum InitTheta {
    /// θ = 0.
    Zeros,
    /// θ uniform in [−1, 1]^k, drawn from `ChaCha8Rng::seed_from_u64(seed)`.
    Random {
        /// The seed.
        seed: u64,
    },
}

/// The learning settings of a task; every field has a default.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LearningSettings {
    /// Discount γ ∈ (0, 1).
    pub gamma: f64,
    /// Weight μ ≥ 0 of the side objective (paper Eq. 6); Cases 1 and 2 use μ = 0.
    pub mu: f64,
    /// The aggregate g.
    #[serde(with = "AggregateInTask")]
    pub g: Aggregate,
    /// Which derivative of Q (for [`PolicyModel::Boltzmann`]; the maximum-entropy model
    /// has one exact derivative, and both modes give it).
    #[serde(with = "GradientModeInTask")]
    pub gradient: GradientMode,
    /// The policy model: `Boltzmann` (paper Eq. 3) or `MaxEnt` (maximum causal entropy).
    #[serde(with = "PolicyModelInTask")]
    pub policy_model: PolicyModel,
    /// What a failed terminal state of the learning product is: `Stop` (value 0, the
    /// default) or `Absorb` (a self-loop whose features keep counting; the paper's word
    /// "absorbing", [`mdp::product::Terminal`]). Cases 2 and 3; Case 1 learns in M,
    /// where no end is known to fail.
    #[serde(with = "TerminalInTask")]
    pub terminal: Terminal,
    /// The optimiser.
    #[serde(with = "OptimizerInTask")]
    pub optimizer: Optimizer,
    /// The starting θ.
    pub init: InitTheta,
    /// Iteration limit.
    pub max_iters: usize,
    /// Stop when the gradient norm is below this.
    pub grad_tol: f64,
    /// Stop when the relative change of the objective is below this.
    pub rel_tol: f64,
    /// Weight λ ≥ 0 of the L2 regularisation λ‖θ‖².
    pub lambda: f64,
    /// Feature names (empty: the case's default; see [`crate::features`]).
    pub features: Vec<String>,
}

impl Default for LearningSettings {
    fn default() -> Self {
        LearningSettings {
            gamma: 0.9,
            mu: 0.01,
            g: Aggregate::Sum,
            gradient: GradientMode::Exact,
            policy_model: PolicyModel::Boltzmann,
            terminal: Terminal::Stop,
            optimizer: Optimizer::Lbfgs,
            init: InitTheta::Zeros,
            max_iters: 500,
            grad_tol: 1e-6,
            rel_tol: 1e-12,
            lambda: 0.0,
            features: Vec::new(),
        }
    }
}

impl LearningSettings {
    /// The optimiser's stopping rules.
    pub fn stop_rule(&self) -> StopRule {
        StopRule { grad_tol: self.grad_tol, rel_tol: self.rel_tol, max_iters: self.max_iters }
    }
}

/// Largest μ, λ and soft-min τ: 1e150, so that μ·g(ȳ), λ‖θ‖² (τ·log |S_I| in g) and the
/// adjoint of ȳ (μ times expected numbers of visits) stay far from overflow (μ = 1e308
/// made the adjoint's band LU give non-finite values). Far above any useful weight: the
/// side term dominates J_mle on the paper's task from μ of order one.
pub const MAX_WEIGHT: f64 = 1e150;

impl LearningSection for LearningSettings {
    /// The one check of the settings' ranges, when a task is read and again when a fit
    /// starts (the command line may have changed μ, the optimiser or the tolerances).
    fn check(&self) -> Result<(), FieldError> {
        let bad = |field: &str, message: String| Err(FieldError { field: field.into(), message });
        if !(self.gamma > 0.0 && self.gamma < 1.0) {
            return bad("gamma", format!("γ = {} is not in (0, 1)", Short(self.gamma)));
        }
        for (field, symbol, x) in [("mu", "μ", self.mu), ("lambda", "λ", self.lambda)] {
            if x.is_nan() || x < 0.0 || x.is_infinite() {
                return bad(field, format!("{symbol} = {} is not ≥ 0 (and finite)", Short(x)));
            }
            if x > MAX_WEIGHT {
                return bad(
                    field,
                    format!(
                        "{symbol} = {} is above {}: μ·g(ȳ), λ‖θ‖² and their gradients (μ times \
                         expected numbers of visits, in the adjoint of ȳ) would overflow; \
                         use a smaller {symbol} (the paper's μ is 0.01 to 1)",
                        Short(x),
                        Short(MAX_WEIGHT)
                    ),
                );
            }
        }
        if let Aggregate::SoftMin { tau } = self.g {
            if !(tau > 0.0 && tau.is_finite()) {
                return bad("g.tau", format!("τ = {} is not > 0", Short(tau)));
            }
            if tau > MAX_WEIGHT {
                return bad(
                    "g.tau",
                    format!(
                        "τ = {} is above {}: the soft minimum −τ·log Σ exp(−ȳ/τ) is about \
                         −τ·log |S_I| and would overflow; use a smaller τ (a τ well below 1 \
                         weighs the worst initial states most)",
                        Short(tau),
                        Short(MAX_WEIGHT)
                    ),
                );
            }
        }
        if let Aggregate::LogSum { eps } = self.g {
            if !(eps > 0.0 && eps.is_finite()) {
                return bad("g.eps", format!("ε = {} is not > 0 (and finite)", Short(eps)));
            }
        }
        if let Optimizer::Gd { step } = self.optimizer {
            if !(step > 0.0 && step.is_finite()) {
                return bad("optimizer.step", format!("step = {} is not > 0", Short(step)));
            }
        }
        // An infinite tolerance would call θ₀ stationary, whatever ∇J.
        for (field, tol) in [("grad_tol", self.grad_tol), ("rel_tol", self.rel_tol)] {
            if !(tol >= 0.0 && tol.is_finite()) {
                return bad(field, format!("{} is not ≥ 0 (and finite)", Short(tol)));
            }
        }
        Ok(())
    }
}

/// The task-file spelling of [`Aggregate`]: `Sum`, `Mean`, `SoftMin(tau: τ)`,
/// `LogSum(eps: ε)`.
#[derive(Serialize, Deserialize)]
#[serde(remote = "Aggregate", rename = "Aggregate", deny_unknown_fields)]
enum AggregateInTask {
    Sum,
    Mean,
    SoftMin { tau: f64 },
    LogSum { eps: f64 },
}

/// The task-file spelling of [`GradientMode`]: `Exact`, `Paper`.
#[derive(Serialize, Deserialize)]
#[serde(remote = "GradientMode", rename = "GradientMode")]
enum GradientModeInTask {
    Exact,
    Paper,
}

/// The task-file spelling of [`PolicyModel`]: `Boltzmann`, `MaxEnt`.
#[derive(Serialize, Deserialize)]
#[serde(remote = "PolicyModel", rename = "PolicyModel")]
#[non_exhaustive]
enum PolicyModelInTask {
    Boltzmann,
    MaxEnt,
}

/// The task-file spelling of [`Terminal`]: `Stop`, `Absorb`.
#[derive(Serialize, Deserialize)]
#[serde(remote = "Terminal", rename = "Terminal")]
enum TerminalInTask {
    Stop,
    Absorb,
}

/// The task-file spelling of [`Optimizer`]: `Lbfgs`, `Gd(step: s)`, `GdBacktracking`.
#[derive(Serialize, Deserialize)]
#[serde(remote = "Optimizer", rename = "Optimizer", deny_unknown_fields)]
enum OptimizerInTask {
    Lbfgs,
    Gd { step: f64 },
    GdBacktracking,
}
