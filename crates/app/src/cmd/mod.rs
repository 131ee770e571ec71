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

/// `eprintln!` that cannot panic: a closed or full stderr loses the line, not the run.
/// Control characters of the user text in the line are escaped
/// ([`output::escape_controls`]).
macro_rules! note {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let line = format!($($arg)*);
        let _ = writeln!(std::io::stderr(), "{}", $crate::cmd::output::escape_controls(&line));
    }};
}

pub mod best;
pub mod budget;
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

use std::path::Path;

pub(crate) use output::{
    check_not_input, check_output, is_stdout, print_stdout, print_text, write_output,
    write_output_with,
};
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

/// The exit-code policy, printed by `ltl-irl --help` and kept in README ("Exit codes").
pub const EXIT_CODES: &str = "Exit codes:\n  \
    0  success (also when stdout is a pipe closed early, as in `| head`)\n  \
    1  the run failed: a solve did not converge or met a singular system, an answer \
    failed its checks (a probability outside [0, 1], a ȳ outside [P_min, P_max], an error \
    bound beyond what double precision can tell), the optimiser reached a θ where the \
    objective cannot be evaluated, a budget was exceeded (DFA states or table entries, \
    iterations, time), or writing an output failed\n  \
    2  bad usage or input: an unknown flag or value, a task, map, model or demonstrations \
    file that cannot be read or is wrong, a size over its limit, an output path that \
    cannot be written or is one of the inputs";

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
/// (which only selects the exit code), with the control characters of the user text it
/// echoes (a name, a path, a flag's value) escaped ([`output::escape_controls`]).
pub fn message(err: &anyhow::Error) -> String {
    let text = err
        .chain()
        .filter(|e| !e.is::<BadInput>())
        .map(|e| e.to_string())
        .collect::<Vec<_>>()
        .join(": ");
    output::escape_controls(&text).into_owned()
}

/// Exit code for an error: 2 for bad input or usage, 1 for a failed run.
pub fn exit_code(err: &anyhow::Error) -> u8 {
    if err.chain().any(|e| e.is::<BadInput>()) { 2 } else { 1 }
}

/// Loads a task file with its learning settings, its formula's DFA built within the
/// budget `dfa` (`--max-states`, `--max-table-entries`, kept in the task for every later
/// construction); a failure names the file, and is [`BadInput`] unless the task's DFA is
/// over its budget ([`mdp_error`]).
pub(crate) fn load_task(
    path: &Path,
    dfa: &budget::DfaBudgetArgs,
) -> anyhow::Result<irl::LoadedTask> {
    irl::Task::load_within(path, mdp::Demonstrations::Read, &dfa.options())
        .map_err(|e| mdp_error(format!("loading task {}", path.display()), e))
}

/// The product of `task`'s MDP with the DFA of its formula, within the task's budget.
pub(crate) fn task_product(task: &irl::LoadedTask) -> anyhow::Result<mdp::Product> {
    task.product(&task.dfa_budget)
        .map_err(|e| mdp_error(format!("building the product of {}", task.path.display()), e))
}

/// Checks a formula given over the task's (`--formula`, a result file's `learn_formula`
/// or `eval_formula`; `what` names it) exactly as the task file's `formula` is checked
/// when the task is read (`mdp::task::check_formula_within`, within the task's DFA
/// budget): it parses, is co-safe, speaks only of labels the model carries and has a DFA
/// within the budget. The error is `context: what: …`.
pub(crate) fn check_formula(
    task: &irl::LoadedTask,
    formula: &str,
    what: &str,
    context: impl FnOnce() -> String,
) -> anyhow::Result<()> {
    mdp::task::check_formula_within(&task.mdp, formula, what, &task.dfa_budget)
        .map_err(|e| mdp_error(context(), e))
}

/// An error of a library with context: bad input (exit 2) or a failed run (exit 1), as
/// the library classifies it (`ltl::ErrorKind`, the `kind` of every library error).
pub(crate) fn classified(
    context: String,
    kind: mdp::ErrorKind,
    e: impl std::error::Error + Send + Sync + 'static,
) -> anyhow::Error {
    if kind.is_failed_run() {
        anyhow::Error::new(e).context(context)
    } else {
        bad_input(context, e)
    }
}

/// An `mdp` error with context, classified by `mdp::MdpError::kind`.
pub(crate) fn mdp_error(context: String, e: mdp::MdpError) -> anyhow::Error {
    classified(context, e.kind(), e)
}

/// An `irl` error with context, classified by `irl::IrlError::kind`.
pub(crate) fn irl_error(context: String, e: irl::IrlError) -> anyhow::Error {
    classified(context, e.kind(), e)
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

/// Which policy model links Q, V and π (`solvers::PolicyModel`).
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum PolicyModelChoice {
    /// Paper Eq. (3): V = Σ_a π Q, π = softmax(Q).
    Boltzmann,
    /// Maximum causal entropy: V = log Σ_a exp Q, π = exp(Q − V).
    Maxent,
}

/// What a failed terminal state of the learning product is (`mdp::Terminal`).
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum TerminalChoice {
    /// The episode ends there: no actions, value 0.
    Stop,
    /// Absorbing: a self-loop whose features keep counting (a step cost keeps being paid).
    Absorb,
}

impl From<TerminalChoice> for mdp::Terminal {
    fn from(t: TerminalChoice) -> Self {
        match t {
            TerminalChoice::Stop => mdp::Terminal::Stop,
            TerminalChoice::Absorb => mdp::Terminal::Absorb,
        }
    }
}

impl From<PolicyModelChoice> for solvers::PolicyModel {
    fn from(m: PolicyModelChoice) -> Self {
        match m {
            PolicyModelChoice::Boltzmann => solvers::PolicyModel::Boltzmann,
            PolicyModelChoice::Maxent => solvers::PolicyModel::MaxEnt,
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

    /// The learner for `task`, the failed ends of its product `terminal` (the fit's
    /// settings' `terminal`, which the command line may have changed).
    pub fn learner<'t>(
        &self,
        task: &'t irl::LoadedTask,
        terminal: mdp::Terminal,
    ) -> anyhow::Result<irl::Learner<'t>> {
        let case = self.case()?;
        irl::check_case_formula(case, self.formula.as_deref(), irl::Spelling::Flags)
            .map_err(|e| anyhow::Error::new(BadInput).context(e))?;
        if let Some(formula) = &self.formula {
            check_formula(task, formula, "--formula", || {
                format!("preparing Case {} of {}", self.case, task.path.display())
            })?;
        }
        let features: Vec<String> = self.features.iter().map(|f| f.trim().to_string()).collect();
        // `--features ,` or `--features a,,b` is a slip, not a request for the defaults.
        if let Some(k) = features.iter().position(String::is_empty) {
            return Err(bad_input(
                format!("--features {}", self.features.join(",")),
                format!(
                    "feature {} of the list is empty: give names separated by commas, such \
                     as f2_accept,f5_step (or leave out --features for the task's or the \
                     case's)",
                    k + 1
                ),
            ));
        }
        let features = (!features.is_empty()).then_some(features);
        let formula = self.formula.as_deref();
        irl::Learner::new_as(task, case, features.as_deref(), formula, None, terminal).map_err(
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
    /// The policy model (default: the task's `learning.policy_model`, else `boltzmann`).
    #[arg(long, value_enum)]
    pub policy_model: Option<PolicyModelChoice>,
    /// What a failed terminal state is (Cases 2/3; default: the task's
    /// `learning.terminal`, else `stop`).
    #[arg(long, value_enum)]
    pub terminal: Option<TerminalChoice>,
}

impl SettingsArgs {
    /// The flags as settings over the task's.
    pub fn overrides(&self) -> irl::SettingsOverrides {
        irl::SettingsOverrides {
            gradient: self.gradient.map(Into::into),
            mu: self.mu,
            policy_model: self.policy_model.map(Into::into),
            terminal: self.terminal.map(Into::into),
            ..Default::default()
        }
    }
}

/// The task's learning settings with the command line's `overrides`, checked
/// (`irl::SettingsOverrides::apply`); the error names the flags given.
pub(crate) fn fit_options(
    task: &irl::LoadedTask,
    overrides: &irl::SettingsOverrides,
) -> anyhow::Result<irl::FitOptions> {
    let settings = overrides
        .apply(&task.settings, irl::Spelling::Flags)
        .map_err(|e| anyhow::Error::new(BadInput).context(e))?;
    Ok(irl::FitOptions::new(settings))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_solver_failure_and_budget_is_a_failed_run_and_input_errors_are_bad_input() {
        use solvers::SolverError as S;
        let solver = [
            S::NotConverged { what: "Q".into(), iterations: 3, residual: 1.0, advice: "" },
            S::Singular { what: "block".into() },
            S::Dimension("d".into()),
            S::NonFinite("x".into()),
            S::Internal("i".into()),
            S::OverTime { what: "Q".into(), limit: 1.0, iterations: 3, residual: 1.0 },
        ];
        for e in solver {
            assert_eq!(exit_code(&irl_error("c".into(), irl::IrlError::Solver(e))), 1);
        }
        let budget = mdp::MdpError::Budget { what: "formula".into(), message: "m".into() };
        assert_eq!(exit_code(&mdp_error("c".into(), budget)), 1);
        let budget = mdp::MdpError::Budget { what: "formula".into(), message: "m".into() };
        assert_eq!(exit_code(&irl_error("c".into(), irl::IrlError::Mdp(budget))), 1);
        assert_eq!(exit_code(&irl_error("c".into(), irl::IrlError::Numerical("n".into()))), 1);
        assert_eq!(exit_code(&irl_error("c".into(), irl::IrlError::Theta("t".into()))), 2);
        assert_eq!(exit_code(&mdp_error("c".into(), mdp::MdpError::NoInitial)), 2);
    }
}
