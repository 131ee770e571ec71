//! One learning run: what to learn ([`Spec`]), the fit ([`fit`]) and the record of it that
//! both studies write ([`FitRecord`]).

use super::{Budget, Paper, Procedure};
use anyhow::Context;
use irl::{Case, FitResult, GradientMode, InitTheta, Learner, Optimizer, PolicyModel, StopReason};
use serde::{Deserialize, Serialize};

/// What to learn in one run.
pub(crate) struct Spec {
    /// The run's id (`case2-paper`, `mu1.000e-2-seed1`, …).
    pub(crate) id: String,
    pub(crate) case: Case,
    /// The formula to learn with instead of the task's (Figure 4).
    pub(crate) learn_formula: Option<String>,
    pub(crate) procedure: Procedure,
    /// μ instead of the task's.
    pub(crate) mu: Option<f64>,
    /// A seeded random θ₀ instead of θ₀ = 0.
    pub(crate) seed: Option<u64>,
    /// The policy model instead of the task's (the paper's Boltzmann model, Eq. 3).
    pub(crate) policy_model: Option<PolicyModel>,
}

/// One run as both studies write it: its id and procedure, what it keeps of the
/// `irl::FitResult` (built in one place, [`FitRecord::new`]; the fields a result gains are
/// not written unless added here) and the exact gradient's norm at the final θ. The
/// studies' rows flatten it (`#[serde(flatten)]`) beside their own fields.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct FitRecord {
    /// `case2-paper`, `mu0.01-seed1`, `shortest-path-s1-n4-case3-exact-mu0.01`, ….
    pub(crate) id: String,
    /// `paper` (GD, paper gradient), `exact` (GD, exact gradient), `converged` (L-BFGS).
    pub(crate) procedure: String,
    pub(crate) description: String,
    pub(crate) case: u8,
    pub(crate) optimizer: Optimizer,
    pub(crate) gradient: GradientMode,
    /// `maxent` for the maximum causal entropy model; absent for the paper's Boltzmann
    /// model (Eq. 3), so that the records of the paper's model keep their bytes.
    #[serde(default, skip_serializing_if = "is_boltzmann")]
    pub(crate) policy_model: PolicyModel,
    /// `ltlf` for a task read on finite traces (`semantics: Ltlf`, docs/ltlf.md); absent for
    /// the paper's co-safe reading, so that the records of co-safe tasks keep their bytes.
    #[serde(default, skip_serializing_if = "is_co_safe")]
    pub(crate) semantics: ltl::Semantics,
    pub(crate) mu: f64,
    pub(crate) features: Vec<String>,
    pub(crate) theta: Vec<f64>,
    pub(crate) j_mle: f64,
    /// The objective minimised (J_side for Case 3).
    pub(crate) j: f64,
    /// ‖∇J‖₂ of the gradient the optimiser used.
    pub(crate) grad_norm: f64,
    /// ‖∇J‖₂ of the exact gradient at the final θ.
    pub(crate) exact_grad_norm: f64,
    pub(crate) iterations: usize,
    pub(crate) stop_reason: StopReason,
    /// min, mean and argmin of ȳ over S_I under the learned policy.
    pub(crate) min: f64,
    pub(crate) mean: f64,
    pub(crate) argmin: String,
    pub(crate) seconds: f64,
}

/// Whether `s` is the paper's co-safe reading (whose records do not name it).
fn is_co_safe(s: &ltl::Semantics) -> bool {
    *s == ltl::Semantics::CoSafe
}

/// Whether `m` is the paper's model (whose records do not name it).
fn is_boltzmann(m: &PolicyModel) -> bool {
    *m == PolicyModel::Boltzmann
}

impl FitRecord {
    /// The record of `spec` learned for `budget` with the result `r` on a task read under
    /// `semantics`.
    pub(crate) fn new(
        spec: &Spec,
        budget: &Budget,
        r: &FitResult,
        semantics: ltl::Semantics,
        exact_grad_norm: f64,
    ) -> Self {
        let mut description = spec.procedure.describe(budget);
        if !is_boltzmann(&r.policy_model) {
            description +=
                &format!(", policy model {} (not the paper's Eq. 3)", r.policy_model.name());
        }
        if !is_co_safe(&semantics) {
            description += ", finite-trace semantics (LTLf; the paper reads φ co-safe)";
        }
        Self {
            id: spec.id.clone(),
            procedure: spec.procedure.key().into(),
            description,
            case: r.case,
            optimizer: r.optimizer,
            gradient: r.gradient,
            policy_model: r.policy_model,
            semantics,
            mu: r.mu,
            features: r.features.clone(),
            theta: r.theta.clone(),
            j_mle: r.j_mle,
            j: r.j,
            grad_norm: r.grad_norm,
            exact_grad_norm,
            iterations: r.iterations,
            stop_reason: r.reason,
            min: r.satisfaction.min,
            mean: r.satisfaction.mean,
            argmin: r.satisfaction.argmin.clone(),
            seconds: r.seconds,
        }
    }
}

/// A run learned: its record, the whole result, and the learner (for what a study judges
/// beyond the record).
pub(crate) struct Fitted<'t> {
    pub(crate) record: FitRecord,
    pub(crate) result: FitResult,
    pub(crate) learner: Learner<'t>,
}

/// Learns `spec` on `paper` for `budget`.
pub(crate) fn fit<'t>(
    paper: &'t Paper,
    spec: &Spec,
    budget: &Budget,
) -> anyhow::Result<Fitted<'t>> {
    let task = &paper.task;
    let learner = Learner::new(task, spec.case, None, spec.learn_formula.as_deref(), None)
        .with_context(|| format!("{}: preparing the learner", spec.id))?;
    let mut opts = spec.procedure.options(task, budget);
    if let Some(mu) = spec.mu {
        opts.settings.mu = mu;
    }
    if let Some(seed) = spec.seed {
        opts.settings.init = InitTheta::Random { seed };
    }
    if let Some(model) = spec.policy_model {
        opts.settings.policy_model = model;
    }
    let result: FitResult =
        learner.fit(&opts, &mut |_| {}).with_context(|| format!("{}: learning", spec.id))?;
    // The exact gradient's norm at the final θ (for the paper-gradient runs it differs
    // from the norm the optimiser saw).
    let mut exact = opts.clone();
    exact.settings.gradient = GradientMode::Exact;
    let e = learner.problem(&exact)?.evaluate(&result.theta, irl::Wanted::GRADIENT)?;
    let exact_grad_norm =
        e.gradient.as_deref().map_or(f64::NAN, |g| g.iter().map(|x| x * x).sum::<f64>().sqrt());
    let record = FitRecord::new(spec, budget, &result, task.semantics(), exact_grad_norm);
    Ok(Fitted { record, result, learner })
}
