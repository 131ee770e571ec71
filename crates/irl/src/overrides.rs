//! Learning settings given over a task's: the command line's flags (`--mu`, `--optimizer`,
//! `--step`, …) and the Python package's keyword arguments (`mu=`, `optimizer=`, `step=`,
//! …) are one [`SettingsOverrides`], applied and checked here ([`SettingsOverrides::apply`]),
//! so both front ends change the settings by the same rules: `step` only with the fixed-step
//! gradient descent, `tau` only with the soft minimum, and the ranges of
//! [`LearningSettings`]'s check. The errors ([`OverrideError`]) name each setting as the
//! front end spells it ([`Spelling`]).

use crate::cases::Case;
use crate::objective::Aggregate;
use crate::optim::Optimizer;
use crate::settings::{InitTheta, LearningSettings};
use mdp::{FieldError, LearningSection as _, Short, Terminal};
use solvers::{GradientMode, PolicyModel};

/// How a front end spells a setting in messages.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Spelling {
    /// Command-line flags: `--step`, `` `--optimizer gd` ``.
    Flags,
    /// Keyword arguments: `step`, `optimizer="gd"`.
    Keywords,
}

impl Spelling {
    /// The setting's name: `--max-iters` or `max_iters`.
    pub fn name(self, setting: &str) -> String {
        match self {
            Spelling::Flags => format!("--{}", setting.replace('_', "-")),
            Spelling::Keywords => setting.to_string(),
        }
    }

    /// The setting with one of its named values: `` `--optimizer gd` `` or
    /// `optimizer="gd"`.
    fn choice(self, setting: &str, value: &str) -> String {
        match self {
            Spelling::Flags => format!("`--{setting} {value}`"),
            Spelling::Keywords => format!("{setting}=\"{value}\""),
        }
    }

    /// The setting with a number: `--mu 0.1` or `mu=0.1`.
    fn given(self, setting: &str, value: impl std::fmt::Display) -> String {
        match self {
            Spelling::Flags => format!("{} {value}", self.name(setting)),
            Spelling::Keywords => format!("{setting}={value}"),
        }
    }
}

/// Why settings given over a task's cannot be applied.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum OverrideError {
    /// A name that is not one of the setting's values (`optimizer="adam"`).
    #[error("{setting}: `{value}` is not {what}: use {allowed}")]
    UnknownName {
        /// The setting, as spelt.
        setting: String,
        /// The name given.
        value: String,
        /// What it should be (`an optimizer`).
        what: &'static str,
        /// The names allowed.
        allowed: &'static str,
    },
    /// A step for an optimiser other than the fixed-step gradient descent.
    #[error("{step}: only {gd} takes a fixed step; add {gd} or drop {step}")]
    StepWithoutGd {
        /// The step setting, as spelt.
        step: String,
        /// The optimiser that takes one, as spelt.
        gd: String,
    },
    /// A floor ε for an aggregate other than the log-sum.
    #[error("{eps}: only {log_sum} takes a floor ε")]
    EpsWithoutLogSum {
        /// The floor setting, as spelt.
        eps: String,
        /// The aggregate that takes one, as spelt.
        log_sum: String,
    },
    /// A temperature for an aggregate other than the soft minimum.
    #[error("{tau}: only {soft_min} takes a temperature")]
    TauWithoutSoftMin {
        /// The temperature setting, as spelt.
        tau: String,
        /// The aggregate that takes one, as spelt.
        soft_min: String,
    },
    /// A formula to learn with given for Case 1, which learns in M without one.
    #[error(
        "{formula}: Case 1 learns in M without a formula; use {formula_with} with {case} 2 or 3"
    )]
    FormulaWithCaseOne {
        /// The formula setting, as spelt.
        formula: String,
        /// How to give it, as spelt (`--formula`, `formula=`).
        formula_with: String,
        /// The case setting, as spelt.
        case: String,
    },
    /// A value out of its range ([`LearningSettings`]'s check); `given` names the settings
    /// given (or says `the learning settings`).
    #[error("{given}: setting {error}")]
    Setting {
        /// The settings given, as spelt.
        given: String,
        /// The field out of range.
        error: FieldError,
    },
}

/// The optimisers by name (`lbfgs`, `gd`, `gd-backtracking`), before a step is chosen.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum OptimizerName {
    /// [`Optimizer::Lbfgs`].
    Lbfgs,
    /// [`Optimizer::Gd`], with the given step, the task's, or 0.01.
    Gd,
    /// [`Optimizer::GdBacktracking`].
    GdBacktracking,
}

/// The aggregates by name (`sum`, `mean`, `soft-min`), before a temperature is chosen.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum AggregateName {
    /// [`Aggregate::Sum`].
    Sum,
    /// [`Aggregate::Mean`].
    Mean,
    /// [`Aggregate::SoftMin`], with the given τ, the task's, or 0.1.
    SoftMin,
    /// [`Aggregate::LogSum`], with the given ε, the task's, or 10⁻³.
    LogSum,
}

/// `name` among `table`, or [`OverrideError::UnknownName`].
fn by_name<T: Copy>(
    setting: &str,
    name: &str,
    table: &[(&str, T)],
    what: &'static str,
    allowed: &'static str,
    spelling: Spelling,
) -> Result<T, OverrideError> {
    table.iter().find(|(n, _)| *n == name).map(|(_, v)| *v).ok_or_else(|| {
        OverrideError::UnknownName {
            setting: spelling.name(setting),
            value: name.to_string(),
            what,
            allowed,
        }
    })
}

impl OptimizerName {
    /// From `lbfgs`, `gd` or `gd-backtracking`.
    pub fn from_name(name: &str, spelling: Spelling) -> Result<Self, OverrideError> {
        use OptimizerName::*;
        let table = [("lbfgs", Lbfgs), ("gd", Gd), ("gd-backtracking", GdBacktracking)];
        let allowed = "\"lbfgs\", \"gd\" or \"gd-backtracking\"";
        by_name("optimizer", name, &table, "an optimizer", allowed, spelling)
    }
}

impl AggregateName {
    /// From `sum`, `mean` or `soft-min`.
    pub fn from_name(name: &str, spelling: Spelling) -> Result<Self, OverrideError> {
        use AggregateName::*;
        let table = [("sum", Sum), ("mean", Mean), ("soft-min", SoftMin), ("log-sum", LogSum)];
        let allowed = "\"sum\", \"mean\", \"soft-min\" or \"log-sum\"";
        by_name("g", name, &table, "an aggregate", allowed, spelling)
    }
}

/// The gradient mode named `exact` or `paper`.
pub fn gradient_from_name(name: &str, spelling: Spelling) -> Result<GradientMode, OverrideError> {
    let table = [("exact", GradientMode::Exact), ("paper", GradientMode::Paper)];
    by_name("gradient", name, &table, "a mode", "\"exact\" or \"paper\"", spelling)
}

/// The policy model named `boltzmann` or `maxent`.
pub fn policy_model_from_name(
    name: &str,
    spelling: Spelling,
) -> Result<PolicyModel, OverrideError> {
    let table = [("boltzmann", PolicyModel::Boltzmann), ("maxent", PolicyModel::MaxEnt)];
    by_name("policy_model", name, &table, "a policy model", "\"boltzmann\" or \"maxent\"", spelling)
}

/// The choice of failed ends named `stop` or `absorb`.
pub fn terminal_from_name(name: &str, spelling: Spelling) -> Result<Terminal, OverrideError> {
    let table = [("stop", Terminal::Stop), ("absorb", Terminal::Absorb)];
    by_name("terminal", name, &table, "a terminal model", "\"stop\" or \"absorb\"", spelling)
}

/// The Case 1 check: a formula to learn with (over the task's) is for Cases 2 and 3, since
/// Case 1 learns in M, without a formula.
pub fn check_case_formula(
    case: Case,
    formula: Option<&str>,
    spelling: Spelling,
) -> Result<(), OverrideError> {
    if formula.is_none() || case != Case::One {
        return Ok(());
    }
    Err(OverrideError::FormulaWithCaseOne {
        formula: spelling.name("formula"),
        formula_with: match spelling {
            Spelling::Flags => spelling.name("formula"),
            Spelling::Keywords => "formula=".into(),
        },
        case: spelling.name("case"),
    })
}

/// Settings given over a task's; `None` (or empty `features`) keeps the task's.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SettingsOverrides {
    /// γ.
    pub gamma: Option<f64>,
    /// μ.
    pub mu: Option<f64>,
    /// The aggregate g.
    pub g: Option<AggregateName>,
    /// τ of the soft minimum (with `g` soft-min, or over a task's soft minimum).
    pub tau: Option<f64>,
    /// ε of the log-sum (with `g` log-sum, or over a task's log-sum).
    pub eps: Option<f64>,
    /// The gradient.
    pub gradient: Option<GradientMode>,
    /// The policy model.
    pub policy_model: Option<PolicyModel>,
    /// What a failed terminal state is.
    pub terminal: Option<Terminal>,
    /// The optimiser.
    pub optimizer: Option<OptimizerName>,
    /// The step of gradient descent (with `optimizer` gd, or over a task's gd).
    pub step: Option<f64>,
    /// Start from a random θ₀ drawn with this seed.
    pub seed: Option<u64>,
    /// Iteration limit.
    pub max_iters: Option<usize>,
    /// Gradient-norm tolerance.
    pub grad_tol: Option<f64>,
    /// Relative-change tolerance.
    pub rel_tol: Option<f64>,
    /// λ.
    pub lambda: Option<f64>,
    /// Feature names.
    pub features: Option<Vec<String>>,
}

impl SettingsOverrides {
    /// `base` with these settings over it, checked ([`LearningSettings`]'s check): the
    /// front ends' one way to change a task's settings.
    pub fn apply(
        &self,
        base: &LearningSettings,
        spelling: Spelling,
    ) -> Result<LearningSettings, OverrideError> {
        let mut s = base.clone();
        let set = |field: &mut f64, v: Option<f64>| *field = v.unwrap_or(*field);
        set(&mut s.gamma, self.gamma);
        set(&mut s.mu, self.mu);
        s.g = self.aggregate(s.g, spelling)?;
        s.gradient = self.gradient.unwrap_or(s.gradient);
        s.policy_model = self.policy_model.unwrap_or(s.policy_model);
        s.terminal = self.terminal.unwrap_or(s.terminal);
        s.optimizer = self.optimizer(s.optimizer, spelling)?;
        if let Some(seed) = self.seed {
            s.init = InitTheta::Random { seed };
        }
        s.max_iters = self.max_iters.unwrap_or(s.max_iters);
        set(&mut s.grad_tol, self.grad_tol);
        set(&mut s.rel_tol, self.rel_tol);
        set(&mut s.lambda, self.lambda);
        if let Some(f) = &self.features {
            s.features = f.clone();
        }
        s.check()
            .map_err(|error| OverrideError::Setting { given: self.context(spelling), error })?;
        Ok(s)
    }

    /// The aggregate from `g`, `tau` and `eps` over the task's `old`.
    fn aggregate(&self, old: Aggregate, spelling: Spelling) -> Result<Aggregate, OverrideError> {
        let old_eps = match old {
            Aggregate::LogSum { eps } => Some(eps),
            _ => None,
        };
        let log_sum = matches!(self.g, Some(AggregateName::LogSum))
            || (self.g.is_none() && old_eps.is_some());
        if let (Some(_), false) = (self.eps, log_sum) {
            return Err(OverrideError::EpsWithoutLogSum {
                eps: spelling.name("eps"),
                log_sum: spelling.choice("g", "log-sum"),
            });
        }
        if log_sum {
            if self.tau.is_some() {
                return Err(OverrideError::TauWithoutSoftMin {
                    tau: spelling.name("tau"),
                    soft_min: spelling.choice("g", "soft-min"),
                });
            }
            return Ok(Aggregate::LogSum { eps: self.eps.or(old_eps).unwrap_or(1e-3) });
        }
        let tau_error = || OverrideError::TauWithoutSoftMin {
            tau: spelling.name("tau"),
            soft_min: spelling.choice("g", "soft-min"),
        };
        let old_tau = match old {
            Aggregate::SoftMin { tau } => Some(tau),
            _ => None,
        };
        Ok(match (self.g, self.tau) {
            (None, None) => old,
            (Some(AggregateName::Sum), None) => Aggregate::Sum,
            (Some(AggregateName::Mean), None) => Aggregate::Mean,
            (Some(AggregateName::Sum | AggregateName::Mean), Some(_)) => return Err(tau_error()),
            (None, Some(_)) if old_tau.is_none() => return Err(tau_error()),
            (Some(AggregateName::SoftMin) | None, tau) => {
                Aggregate::SoftMin { tau: tau.or(old_tau).unwrap_or(0.1) }
            }
            // Returned above; spelt out so that the match needs no wildcard.
            (Some(AggregateName::LogSum), _) => {
                Aggregate::LogSum { eps: self.eps.or(old_eps).unwrap_or(1e-3) }
            }
        })
    }

    /// The optimiser from `optimizer` and `step` over the task's `old`.
    fn optimizer(&self, old: Optimizer, spelling: Spelling) -> Result<Optimizer, OverrideError> {
        let old_step = match old {
            Optimizer::Gd { step } => Some(step),
            _ => None,
        };
        let opt = match self.optimizer {
            None => match (old_step, self.step) {
                (Some(_), Some(step)) => Optimizer::Gd { step },
                _ => old,
            },
            Some(OptimizerName::Lbfgs) => Optimizer::Lbfgs,
            Some(OptimizerName::GdBacktracking) => Optimizer::GdBacktracking,
            Some(OptimizerName::Gd) => {
                Optimizer::Gd { step: self.step.or(old_step).unwrap_or(0.01) }
            }
        };
        if self.step.is_some() && !matches!(opt, Optimizer::Gd { .. }) {
            return Err(OverrideError::StepWithoutGd {
                step: spelling.name("step"),
                gd: spelling.choice("optimizer", "gd"),
            });
        }
        Ok(opt)
    }

    /// What a range error names: with flags, the numbers given among `--gradient`, `--mu`
    /// and `--step` (the settings the command line changes that have a range), else `the
    /// learning settings`.
    fn context(&self, spelling: Spelling) -> String {
        let mut given = Vec::new();
        if spelling == Spelling::Flags {
            let gradient = self.gradient.map(|g| match g {
                GradientMode::Exact => "exact",
                GradientMode::Paper => "paper",
            });
            given.extend(gradient.map(|g| spelling.given("gradient", g)));
            given.extend(self.mu.map(|mu| spelling.given("mu", Short(mu))));
            given.extend(self.step.map(|step| spelling.given("step", Short(step))));
            given.extend(self.grad_tol.map(|t| spelling.given("grad_tol", Short(t))));
            given.extend(self.rel_tol.map(|t| spelling.given("rel_tol", Short(t))));
        }
        if given.is_empty() { "the learning settings".to_string() } else { given.join(" ") }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `o` over `base`: the optimiser, g, μ and θ₀ it gives, or the message.
    fn apply(
        base: &LearningSettings,
        o: SettingsOverrides,
        sp: Spelling,
    ) -> Result<String, String> {
        o.apply(base, sp)
            .map(|s| format!("{:?} {:?} mu {} init {:?}", s.optimizer, s.g, s.mu, s.init))
            .map_err(|e| e.to_string())
    }

    #[test]
    fn overrides_follow_one_rule_for_both_spellings() {
        use Spelling::{Flags, Keywords};
        let task = LearningSettings::default();
        let gd = LearningSettings { optimizer: Optimizer::Gd { step: 0.5 }, ..task.clone() };
        let soft = LearningSettings { g: Aggregate::SoftMin { tau: 0.3 }, ..task.clone() };
        let o = SettingsOverrides::default;
        let cases: Vec<(&LearningSettings, SettingsOverrides, Spelling, Result<&str, &str>)> = vec![
            (&task, o(), Flags, Ok("Lbfgs Sum mu 0.01 init Zeros")),
            (&gd, SettingsOverrides { step: Some(0.1), ..o() }, Flags, Ok("Gd { step: 0.1 } Sum")),
            (
                &gd,
                SettingsOverrides { optimizer: Some(OptimizerName::Gd), ..o() },
                Flags,
                Ok("Gd { step: 0.5 }"),
            ),
            (
                &task,
                SettingsOverrides { optimizer: Some(OptimizerName::Gd), ..o() },
                Keywords,
                Ok("Gd { step: 0.01 }"),
            ),
            (
                &task,
                SettingsOverrides { step: Some(0.1), ..o() },
                Flags,
                Err("--step: only `--optimizer gd` takes a fixed step; add `--optimizer gd` or \
                     drop --step"),
            ),
            (
                &gd,
                SettingsOverrides {
                    optimizer: Some(OptimizerName::GdBacktracking),
                    step: Some(0.1),
                    ..o()
                },
                Keywords,
                Err(
                    "step: only optimizer=\"gd\" takes a fixed step; add optimizer=\"gd\" or drop \
                     step",
                ),
            ),
            (
                &soft,
                SettingsOverrides { tau: Some(0.2), ..o() },
                Keywords,
                Ok("SoftMin { tau: 0.2 }"),
            ),
            (
                &soft,
                SettingsOverrides { g: Some(AggregateName::SoftMin), ..o() },
                Keywords,
                Ok("SoftMin { tau: 0.3 }"),
            ),
            (
                &task,
                SettingsOverrides { g: Some(AggregateName::SoftMin), ..o() },
                Keywords,
                Ok("SoftMin { tau: 0.1 }"),
            ),
            (
                &task,
                SettingsOverrides { tau: Some(0.2), ..o() },
                Keywords,
                Err("tau: only g=\"soft-min\" takes a temperature"),
            ),
            (
                &soft,
                SettingsOverrides { g: Some(AggregateName::Mean), tau: Some(0.2), ..o() },
                Keywords,
                Err("tau: only g=\"soft-min\" takes a temperature"),
            ),
            (
                &task,
                SettingsOverrides { seed: Some(7), ..o() },
                Flags,
                Ok("init Random { seed: 7 }"),
            ),
            (
                &task,
                SettingsOverrides { mu: Some(-1.0), ..o() },
                Flags,
                Err("--mu -1: setting mu: μ = -1 is not ≥ 0 (and finite)"),
            ),
            (
                &gd,
                SettingsOverrides { gradient: Some(GradientMode::Paper), step: Some(0.0), ..o() },
                Flags,
                Err("--gradient paper --step 0: setting optimizer.step: step = 0 is not > 0"),
            ),
            (
                &task,
                SettingsOverrides { g: Some(AggregateName::LogSum), ..o() },
                Flags,
                Ok("Lbfgs LogSum { eps: 0.001 } mu 0.01 init Zeros"),
            ),
            (
                &task,
                SettingsOverrides { g: Some(AggregateName::LogSum), eps: Some(0.1), ..o() },
                Keywords,
                Ok("Lbfgs LogSum { eps: 0.1 } mu 0.01 init Zeros"),
            ),
            (
                &task,
                SettingsOverrides { eps: Some(0.1), ..o() },
                Keywords,
                Err("eps: only g=\"log-sum\" takes a floor ε"),
            ),
            (
                &task,
                SettingsOverrides { g: Some(AggregateName::LogSum), tau: Some(0.1), ..o() },
                Keywords,
                Err("tau: only g=\"soft-min\" takes a temperature"),
            ),
            (
                &task,
                SettingsOverrides { g: Some(AggregateName::LogSum), eps: Some(0.0), ..o() },
                Keywords,
                Err("the learning settings: setting g.eps: ε = 0 is not > 0 (and finite)"),
            ),
            (
                &task,
                SettingsOverrides { grad_tol: Some(f64::INFINITY), ..o() },
                Flags,
                Err("--grad-tol inf: setting grad_tol: inf is not ≥ 0 (and finite)"),
            ),
            (
                &task,
                SettingsOverrides { rel_tol: Some(f64::NAN), ..o() },
                Keywords,
                Err("the learning settings: setting rel_tol: NaN is not ≥ 0 (and finite)"),
            ),
            (
                &task,
                SettingsOverrides { mu: Some(-1.0), ..o() },
                Keywords,
                Err("the learning settings: setting mu: μ = -1 is not ≥ 0 (and finite)"),
            ),
            (
                &task,
                SettingsOverrides { gamma: Some(1.0), ..o() },
                Flags,
                Err("the learning settings: setting gamma: γ = 1 is not in (0, 1)"),
            ),
        ];
        for (base, overrides, spelling, want) in cases {
            let got = apply(base, overrides.clone(), spelling);
            let ok = match (&got, want) {
                (Ok(g), Ok(w)) => g.contains(w),
                (Err(g), Err(w)) => g == w,
                _ => false,
            };
            assert!(ok, "{overrides:?} ({spelling:?}): {got:?}, want {want:?}");
        }
    }

    #[test]
    fn a_formula_to_learn_with_is_for_cases_two_and_three() {
        use Spelling::{Flags, Keywords};
        let cases = [
            (Case::One, None, Flags, None),
            (Case::Two, Some("F y"), Flags, None),
            (Case::Three, Some("F y"), Keywords, None),
            (
                Case::One,
                Some("F y"),
                Flags,
                Some(
                    "--formula: Case 1 learns in M without a formula; use --formula with --case 2 or 3",
                ),
            ),
            (
                Case::One,
                Some("F y"),
                Keywords,
                Some(
                    "formula: Case 1 learns in M without a formula; use formula= with case 2 or 3",
                ),
            ),
        ];
        for (case, formula, spelling, want) in cases {
            let got = check_case_formula(case, formula, spelling).err().map(|e| e.to_string());
            assert_eq!(got.as_deref(), want, "{case:?} {formula:?} {spelling:?}");
        }
    }

    #[test]
    fn names_parse_or_say_what_to_use() {
        let sp = Spelling::Keywords;
        assert_eq!(
            OptimizerName::from_name("gd-backtracking", sp),
            Ok(OptimizerName::GdBacktracking)
        );
        assert_eq!(AggregateName::from_name("soft-min", sp), Ok(AggregateName::SoftMin));
        assert_eq!(gradient_from_name("paper", sp), Ok(GradientMode::Paper));
        assert_eq!(policy_model_from_name("maxent", sp), Ok(PolicyModel::MaxEnt));
        assert_eq!(policy_model_from_name("boltzmann", sp), Ok(PolicyModel::Boltzmann));
        let errors = [
            (
                policy_model_from_name("soft", Spelling::Flags).err(),
                "--policy-model: `soft` is not a policy model: use \"boltzmann\" or \"maxent\"",
            ),
            (
                OptimizerName::from_name("adam", sp).err(),
                "optimizer: `adam` is not an optimizer: use \"lbfgs\", \"gd\" or \"gd-backtracking\"",
            ),
            (
                AggregateName::from_name("max", sp).err(),
                "g: `max` is not an aggregate: use \"sum\", \"mean\", \"soft-min\" or \"log-sum\"",
            ),
            (
                gradient_from_name("fd", sp).err(),
                "gradient: `fd` is not a mode: use \"exact\" or \"paper\"",
            ),
        ];
        for (got, want) in errors {
            assert_eq!(got.map(|e| e.to_string()).as_deref(), Some(want));
        }
    }
}
