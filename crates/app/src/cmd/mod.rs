//! One module per subcommand; each exposes `Args` (clap) and `run`. This module holds what
//! several subcommands share: the exit-code marker, output files, the flags that pick a
//! learner (`--case`, `--features`, `--formula`), a θ (`--theta`) and the learning
//! settings (`--gradient`, `--mu`); [`policy`] holds the flags that pick a policy.

/// The `Example:` block of a help text: each line is a command after `ltl-irl`.
macro_rules! example {
    ($($line:literal),+ $(,)?) => {
        concat!("Example:", $("\n  ltl-irl ", $line),+)
    };
}

pub mod best;
pub mod dfa;
pub mod evaluate;
pub mod export_drn;
pub mod export_problem;
pub mod gen_grid;
pub mod learn;
pub mod objective;
pub mod output;
pub mod policy;
pub mod product;
pub mod show;

use mdp::LearningSection as _;
use std::path::Path;

pub(crate) use output::{check_not_input, check_output, is_stdout, print_stdout, write_output};
pub(crate) use product::bad_input;

/// Whether a subcommand prints anything but errors (`--quiet`).
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Verbosity {
    /// Summaries, progress and "wrote …" lines.
    Normal,
    /// Errors only.
    Quiet,
}

impl Verbosity {
    /// [`Verbosity::Quiet`] when `--quiet` was given.
    pub fn from_quiet_flag(quiet: bool) -> Self {
        if quiet { Verbosity::Quiet } else { Verbosity::Normal }
    }

    /// True for [`Verbosity::Quiet`].
    pub fn is_quiet(self) -> bool {
        self == Verbosity::Quiet
    }
}

/// Marker for errors caused by bad input (exit code 2); anything else is a failed run (1).
#[derive(Debug)]
pub struct BadInput;

impl std::fmt::Display for BadInput {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("bad input")
    }
}

impl std::error::Error for BadInput {}

/// The message of an error: its chain joined by ": ", without the [`BadInput`] marker
/// (which only selects the exit code).
pub fn message(err: &anyhow::Error) -> String {
    err.chain()
        .filter(|e| !e.is::<BadInput>())
        .map(|e| e.to_string())
        .collect::<Vec<_>>()
        .join(": ")
}

/// Exit code for an error: 2 for bad input or usage, 1 for a failed run.
pub fn exit_code(err: &anyhow::Error) -> u8 {
    if err.chain().any(|e| e.is::<BadInput>()) { 2 } else { 1 }
}

/// Loads a task file with its learning settings; every failure is [`BadInput`] naming the
/// file.
pub(crate) fn load_task(path: &Path) -> anyhow::Result<irl::LoadedTask> {
    irl::Task::load(path).map_err(|e| bad_input(format!("loading task {}", path.display()), e))
}

/// An `irl` error with context: input errors (settings, features, θ, demonstrations, the
/// model, a policy) are [`BadInput`]; solver failures (and parts of a problem that do not
/// fit, a bug) are failed runs.
pub(crate) fn irl_error(context: String, e: irl::IrlError) -> anyhow::Error {
    match e {
        irl::IrlError::Solver(_) | irl::IrlError::Dimension(_) => {
            anyhow::Error::new(e).context(context)
        }
        other => bad_input(context, other),
    }
}

/// Which gradient of J (`irl::GradientMode`).
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum GradientChoice {
    /// The exact derivative of the Q fixed point.
    Exact,
    /// Paper Eqs. (7)–(9) (Eq. 7 holds π fixed; Eq. 9 corrected).
    Paper,
}

impl From<GradientChoice> for irl::GradientMode {
    fn from(g: GradientChoice) -> Self {
        match g {
            GradientChoice::Exact => irl::GradientMode::Exact,
            GradientChoice::Paper => irl::GradientMode::Paper,
        }
    }
}

/// The flags that prepare an `irl::Learner`: the case, the features and the formula
/// learned with.
#[derive(clap::Args, Debug, Clone)]
pub struct LearnerArgs {
    /// The paper's case: 1 (MLIRL in M), 2 (MLIRL in the product), 3 (J_side in the
    /// product).
    #[arg(long, value_name = "N")]
    pub case: u8,
    /// Feature names, comma separated (default: the task's `learning.features`, else the
    /// case's: Table 1 for Cases 2/3, Case 1's for Case 1).
    #[arg(long, value_name = "A,B,…", value_delimiter = ',')]
    pub features: Vec<String>,
    /// Learn with this formula instead of the task's (Cases 2/3); the learned policy is
    /// still judged by the task's formula.
    #[arg(long, value_name = "F")]
    pub formula: Option<String>,
}

impl LearnerArgs {
    /// The case, checked.
    pub fn case(&self) -> anyhow::Result<irl::Case> {
        irl::Case::from_number(self.case).map_err(|e| bad_input(format!("--case {}", self.case), e))
    }

    /// The learner for `task`.
    pub fn learner<'t>(&self, task: &'t irl::LoadedTask) -> anyhow::Result<irl::Learner<'t>> {
        let case = self.case()?;
        if self.formula.is_some() && case == irl::Case::One {
            return Err(bad_input(
                "--formula".into(),
                "Case 1 learns in M without a formula; use --formula with --case 2 or 3",
            ));
        }
        let features: Vec<String> =
            self.features.iter().map(|f| f.trim().to_string()).filter(|f| !f.is_empty()).collect();
        let features = (!features.is_empty()).then_some(features);
        irl::Learner::new(task, case, features.as_deref(), self.formula.as_deref(), None).map_err(
            |e| irl_error(format!("preparing Case {} of {}", self.case, task.path.display()), e),
        )
    }
}

/// Parses `--theta a,b,…` for `learner`: one finite number per feature, in the order of
/// `learner.features().names()`.
pub(crate) fn parse_theta(text: &str, learner: &irl::Learner<'_>) -> anyhow::Result<Vec<f64>> {
    let names = learner.features().names();
    let theta = text
        .split(',')
        .enumerate()
        .map(|(i, v)| {
            let v = v.trim();
            v.parse::<f64>().ok().filter(|x| x.is_finite()).ok_or_else(|| {
                bad_input(
                    format!("--theta {text}"),
                    format!("entry {} `{v}` is not a finite number", i + 1),
                )
            })
        })
        .collect::<anyhow::Result<Vec<f64>>>()?;
    if theta.len() != names.len() {
        return Err(bad_input(
            format!("--theta {text}"),
            format!(
                "{} values for the {} features {}; give one weight per feature, in that order",
                theta.len(),
                names.len(),
                names.join(", ")
            ),
        ));
    }
    Ok(theta)
}

/// The learning settings that `learn` and `objective` take from the command line over
/// the task's.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct SettingsArgs {
    /// Which gradient (default: the task's `learning.gradient`).
    #[arg(long, value_enum)]
    pub gradient: Option<GradientChoice>,
    /// Weight μ ≥ 0 of the side objective (Case 3; default: the task's `learning.mu`).
    #[arg(long, value_name = "M", allow_hyphen_values = true)]
    pub mu: Option<f64>,
}

impl SettingsArgs {
    /// The flags that were given, as typed (for messages).
    pub fn given(&self) -> Vec<String> {
        let gradient = self.gradient.map(|g| format!("--gradient {g:?}").to_lowercase());
        gradient.into_iter().chain(self.mu.map(|mu| format!("--mu {mu}"))).collect()
    }
}

/// The task's learning settings with the command line's `--gradient` and `--mu`, checked.
pub(crate) fn fit_options(
    task: &irl::LoadedTask,
    flags: &SettingsArgs,
) -> anyhow::Result<irl::FitOptions> {
    let mut opts = irl::FitOptions::new(task.settings.clone());
    if let Some(g) = flags.gradient {
        opts.settings.gradient = g.into();
    }
    if let Some(mu) = flags.mu {
        opts.settings.mu = mu;
    }
    check_settings(&opts.settings, &flags.given())?;
    Ok(opts)
}

/// Checks settings that the command line changed; the error names the flags `given`.
pub(crate) fn check_settings(
    settings: &irl::LearningSettings,
    given: &[String],
) -> anyhow::Result<()> {
    let context =
        if given.is_empty() { "the learning settings".to_string() } else { given.join(" ") };
    settings.check().map_err(|e| bad_input(context, irl::IrlError::Setting(e)))
}
