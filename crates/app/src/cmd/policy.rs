//! The policy flags of `evaluate` and `export-drn`: a fixed policy (`--policy uniform`)
//! or a learned one (`--case N --theta …`, with the `--features` and `--formula` it was
//! learned with), and the policy vector π over the rows of the product it is judged on.

use super::{LearnerArgs, bad_input, fit_options, irl_error, parse_theta};

/// A fixed policy.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum PolicyChoice {
    /// π(s̄, a) = 1 / |A(s̄)|.
    Uniform,
    /// A deterministic policy attaining P_max, the best achievable satisfaction
    /// (`solvers::reach`).
    Optimal,
    /// A deterministic policy attaining P_min, the worst.
    Pessimal,
}

impl From<PolicyChoice> for irl::PolicySpec {
    fn from(p: PolicyChoice) -> Self {
        match p {
            PolicyChoice::Uniform => irl::PolicySpec::Uniform,
            PolicyChoice::Optimal => irl::PolicySpec::Optimal,
            PolicyChoice::Pessimal => irl::PolicySpec::Pessimal,
        }
    }
}

impl PolicyChoice {
    /// The extremum the policy attains, if any.
    pub fn extremum(self) -> Option<solvers::reach::Extremum> {
        irl::PolicySpec::from(self).extremum()
    }

    /// π per row of `product` (`irl::PolicySpec::policy`), P_max and P_min with the
    /// default stopping rule within the solves' `budget`.
    pub fn on(
        self,
        product: &mdp::Product,
        budget: &super::budget::BudgetArgs,
    ) -> anyhow::Result<Vec<f64>> {
        let reach = super::best::ReachArgs::default();
        irl::PolicySpec::from(self)
            .policy(product, &reach.options(budget))
            .map_err(|e| super::best::reach_error(e, &reach))
    }
}

/// The flags that choose a policy.
#[derive(clap::Args, Debug, Clone)]
pub struct PolicyArgs {
    /// The fixed policy, when no learned one (`--case`, `--theta`) is given.
    #[arg(long, value_enum, default_value_t = PolicyChoice::Uniform)]
    pub policy: PolicyChoice,
    /// Use the policy learned for this case (1, 2 or 3) with weights --theta, judged on the
    /// case's judging product (Case 1's policy is lifted to the product).
    #[arg(long, value_name = "N", requires = "theta", conflicts_with = "policy")]
    pub case: Option<u8>,
    /// θ of the learned policy, one weight per feature (as `learn` prints them).
    #[arg(long, value_name = "A,B,…", allow_hyphen_values = true, requires = "case")]
    pub theta: Option<String>,
    /// Feature names θ refers to, comma separated (default: the task's, else the case's).
    #[arg(long, value_name = "A,B,…", value_delimiter = ',', requires = "case")]
    pub features: Vec<String>,
    /// The formula the policy was learned with (Cases 2/3; default: the task's).
    #[arg(long, value_name = "F", requires = "case")]
    pub formula: Option<String>,
    /// The policy model it was learned under (default: the task's
    /// `learning.policy_model`, else `boltzmann`).
    #[arg(long, value_enum, requires = "case")]
    pub policy_model: Option<super::PolicyModelChoice>,
    /// With --case: what a failed terminal state of the learning product is (default: the
    /// task's `learning.terminal`, else `stop`).
    #[arg(long, value_enum, requires = "case")]
    pub terminal: Option<super::TerminalChoice>,
    #[command(flatten)]
    pub budget: super::budget::BudgetArgs,
}

/// A policy vector π over the rows of the product it is judged on: a learned policy on
/// its learner's judging product, or a fixed policy on the task's product.
pub(crate) struct PolicyOnProduct<'t> {
    on: Judged<'t>,
    /// π per row of [`PolicyOnProduct::product`].
    pub pi: Vec<f64>,
    /// What the policy is, for messages: `uniform`, or `case 2, θ = …`.
    pub description: String,
}

/// Where a policy is judged.
enum Judged<'t> {
    /// On a learner's judging product.
    Learned(Box<irl::Learner<'t>>),
    /// On the task's product.
    Fixed(Box<mdp::Product>),
}

impl PolicyOnProduct<'_> {
    /// The product π is a policy of (numbered as in `ltl-irl product`).
    pub fn product(&self) -> &mdp::Product {
        match &self.on {
            Judged::Learned(l) => l.eval_product(),
            Judged::Fixed(p) => p,
        }
    }
}

impl PolicyArgs {
    /// The chosen policy on `task`'s product (or on the learner's judging product).
    pub(crate) fn on_product<'t>(
        &self,
        task: &'t irl::LoadedTask,
    ) -> anyhow::Result<PolicyOnProduct<'t>> {
        match (self.case, &self.theta) {
            (Some(case), Some(theta)) => {
                let la = LearnerArgs {
                    case,
                    features: self.features.clone(),
                    formula: self.formula.clone(),
                };
                let overrides = irl::SettingsOverrides {
                    policy_model: self.policy_model.map(Into::into),
                    terminal: self.terminal.map(Into::into),
                    ..Default::default()
                };
                let mut opts = fit_options(task, &overrides)?;
                let learner = la.learner(task, opts.settings.terminal)?;
                let theta_v = parse_theta(theta, &learner)?;
                self.budget.apply(&mut opts.eval);
                let pi = learned_policy(&learner, &theta_v, &opts)?;
                Ok(PolicyOnProduct {
                    on: Judged::Learned(Box::new(learner)),
                    pi,
                    description: format!("case {case}, θ = {theta}"),
                })
            }
            (None, None) => {
                let product = super::task_product(task)?;
                let pi = self.policy.on(&product, &self.budget)?;
                Ok(PolicyOnProduct {
                    on: Judged::Fixed(Box::new(product)),
                    pi,
                    description: irl::PolicySpec::from(self.policy).name().to_string(),
                })
            }
            _ => Err(bad_input(
                "--case and --theta".into(),
                "give both (a learned policy) or neither (--policy)",
            )),
        }
    }
}

/// The learned policy π_θ of `learner`, lifted to the rows of its judging product
/// (`irl::Learner::judged_policy`).
pub(crate) fn learned_policy(
    learner: &irl::Learner<'_>,
    theta: &[f64],
    opts: &irl::FitOptions,
) -> anyhow::Result<Vec<f64>> {
    learner
        .judged_policy(theta, opts)
        .map_err(|e| irl_error("solving for the policy of θ (Eq. 3)".into(), e))
}
