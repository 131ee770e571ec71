//! One learning run: what to learn ([`Spec`]), the fit ([`fit`]) and the record of it that
//! both studies write ([`FitRecord`]).

use super::{Budget, Procedure};
use anyhow::Context;
use irl::{
    Aggregate, Case, FitResult, GradientMode, InitTheta, Learner, Optimizer, PolicyModel,
    StopReason, Terminal,
};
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
    /// Modelling choices beyond the paper's (issue 31).
    pub(crate) variant: Variant,
}

impl Spec {
    /// A run of `case` under `procedure` that otherwise learns as the task says: its
    /// formula, μ and policy model, from θ₀ = 0, under the paper's modelling. The other
    /// fields are set by struct update (`Spec { mu, ..Spec::new(id, case, p) }`).
    pub(crate) fn new(id: String, case: Case, procedure: Procedure) -> Self {
        Spec {
            id,
            case,
            learn_formula: None,
            procedure,
            mu: None,
            seed: None,
            policy_model: None,
            variant: Variant::default(),
        }
    }
}

/// The modelling choices a run may make beyond the paper's: what a failed end is, the
/// aggregate g of the side term and λ. The default is the paper's (Stop, the task's g,
/// λ = 0 as every procedure sets it).
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct Variant {
    /// What a failed terminal state of the learning product is.
    pub(crate) terminal: Terminal,
    /// g instead of the task's.
    pub(crate) g: Option<Aggregate>,
    /// λ instead of 0.
    pub(crate) lambda: Option<f64>,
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
    #[serde(deserialize_with = "nan_if_null")]
    pub(crate) j_mle: f64,
    /// The objective minimised (J_side for Case 3).
    #[serde(deserialize_with = "nan_if_null")]
    pub(crate) j: f64,
    /// ‖∇J‖₂ of the gradient the optimiser used.
    #[serde(deserialize_with = "nan_if_null")]
    pub(crate) grad_norm: f64,
    /// ‖∇J‖₂ of the exact gradient at the final θ.
    #[serde(deserialize_with = "nan_if_null")]
    pub(crate) exact_grad_norm: f64,
    pub(crate) iterations: usize,
    /// Why the optimiser stopped; null for a failed run.
    pub(crate) stop_reason: Option<StopReason>,
    /// min, mean and argmin of ȳ over S_I under the learned policy.
    #[serde(deserialize_with = "nan_if_null")]
    pub(crate) min: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub(crate) mean: f64,
    pub(crate) argmin: String,
    pub(crate) seconds: f64,
    /// Why the run failed (its numbers are then null), absent for a run that ended.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) failure: Option<String>,
}

/// A number of the JSON, where `null` (what serde_json writes for NaN: a failed run's
/// numbers) reads back as NaN.
pub(crate) fn nan_if_null<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// What a run learned: its procedure, and the model and semantics where not the paper's.
fn describe(spec: &Spec, budget: &Budget, model: PolicyModel, semantics: ltl::Semantics) -> String {
    let mut description = spec.procedure.describe(budget);
    if !is_boltzmann(&model) {
        description += &format!(", policy model {} (not the paper's Eq. 3)", model.name());
    }
    if !is_co_safe(&semantics) {
        description += ", finite-trace semantics (LTLf; the paper reads φ co-safe)";
    }
    description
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
        let description = describe(spec, budget, r.policy_model, semantics);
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
            stop_reason: Some(r.reason),
            min: r.satisfaction.min,
            mean: r.satisfaction.mean,
            argmin: r.satisfaction.argmin.clone(),
            seconds: r.seconds,
            failure: None,
        }
    }

    /// The record of a run that failed with `e` (module docs of `robustness::variants`):
    /// its settings, θ and every number null (NaN), the message in `failure`.
    pub(crate) fn failed(
        spec: &Spec,
        budget: &Budget,
        opts: &irl::FitOptions,
        learner: &Learner<'_>,
        semantics: ltl::Semantics,
        e: &irl::IrlError,
    ) -> Self {
        let s = &opts.settings;
        Self {
            id: spec.id.clone(),
            procedure: spec.procedure.key().into(),
            description: describe(spec, budget, s.policy_model, semantics),
            case: spec.case.number(),
            optimizer: s.optimizer,
            gradient: s.gradient,
            policy_model: s.policy_model,
            semantics,
            mu: opts.mu(spec.case),
            features: learner.features().names().to_vec(),
            theta: Vec::new(),
            j_mle: f64::NAN,
            j: f64::NAN,
            grad_norm: f64::NAN,
            exact_grad_norm: f64::NAN,
            iterations: 0,
            stop_reason: None,
            min: f64::NAN,
            mean: f64::NAN,
            argmin: String::new(),
            seconds: 0.0,
            failure: Some(e.to_string()),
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

/// Learns `spec` on `task` for `budget`; a run that fails (`irl::ErrorKind::FailedRun`:
/// the optimiser left the region where Q can be solved, a solve did not converge) is an
/// error naming it.
pub(crate) fn fit<'t>(
    task: &'t irl::LoadedTask,
    spec: &Spec,
    budget: &Budget,
) -> anyhow::Result<Fitted<'t>> {
    fit_or_failure(task, spec, budget)?
        .map_err(|r| anyhow::anyhow!("{}: learning: {}", spec.id, r.failure.unwrap_or_default()))
}

/// [`fit`], where a failed run is its record ([`FitRecord::failed`]) instead of an error
/// (bad input still is one): what a study that counts failures needs.
pub(crate) fn fit_or_failure<'t>(
    task: &'t irl::LoadedTask,
    spec: &Spec,
    budget: &Budget,
) -> anyhow::Result<Result<Fitted<'t>, FitRecord>> {
    let terminal = spec.variant.terminal;
    let formula = spec.learn_formula.as_deref();
    let learner = Learner::new_as(task, spec.case, None, formula, None, terminal)
        .with_context(|| format!("{}: preparing the learner", spec.id))?;
    let mut opts = spec.procedure.options(task, budget);
    opts.settings.terminal = terminal;
    if let Some(g) = spec.variant.g {
        opts.settings.g = g;
    }
    if let Some(lambda) = spec.variant.lambda {
        opts.settings.lambda = lambda;
    }
    if let Some(mu) = spec.mu {
        opts.settings.mu = mu;
    }
    if let Some(seed) = spec.seed {
        opts.settings.init = InitTheta::Random { seed };
    }
    if let Some(model) = spec.policy_model {
        opts.settings.policy_model = model;
    }
    let result: FitResult = match learner.fit(&opts, &mut |_| {}) {
        Ok(r) => r,
        Err(e) if e.kind().is_failed_run() => {
            let record = FitRecord::failed(spec, budget, &opts, &learner, task.semantics(), &e);
            return Ok(Err(record));
        }
        Err(e) => return Err(anyhow::Error::new(e).context(format!("{}: learning", spec.id))),
    };
    // The exact gradient's norm at the final θ (for the paper-gradient runs it differs
    // from the norm the optimiser saw).
    let mut exact = opts.clone();
    exact.settings.gradient = GradientMode::Exact;
    let e = learner.problem(&exact)?.evaluate(&result.theta, irl::Wanted::GRADIENT)?;
    let exact_grad_norm =
        e.gradient.as_deref().map_or(f64::NAN, |g| g.iter().map(|x| x * x).sum::<f64>().sqrt());
    let record = FitRecord::new(spec, budget, &result, task.semantics(), exact_grad_norm);
    Ok(Ok(Fitted { record, result, learner }))
}
