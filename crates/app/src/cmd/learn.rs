//! `ltl-irl learn TASK --case 1|2|3 [...] [--output FILE.json|-]`: fit θ for one of the
//! paper's cases (`irl::Learner::fit`), with a progress bar on stderr (J and ‖∇J‖ live),
//! a summary table on stdout and the whole `irl::FitResult` as JSON. Both report the
//! learned policy's satisfaction ȳ next to P_max, the best achievable one, on the initial
//! states: min, mean and the worst ratio ȳ / P_max (`irl::FitResult::p_max`, which the fit
//! computes with the `--reach-*` flags; JSON: the key `p_max`).

use super::{LearnerArgs, SettingsArgs, check_output, fit_options, irl_error};
use anyhow::Context;
use std::fmt::Write as _;
use std::path::PathBuf;

/// The optimiser (`irl::Optimizer`).
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum OptimizerChoice {
    /// L-BFGS with a strong Wolfe line search.
    Lbfgs,
    /// Gradient descent with a fixed step (`--step`, the paper's).
    Gd,
    /// Gradient descent with Armijo backtracking.
    GdBacktracking,
}

/// Arguments of `ltl-irl learn`.
#[derive(clap::Args, Debug)]
#[command(
    long_about = "Learn θ for one of the paper's cases from the task's demonstrations.\n\n\
        Settings not given on the command line come from the task's `learning` block. \
        Progress (J and ‖∇J‖ per iteration) goes to stderr, a summary table (θ by feature \
        name, J_mle, J, iterations, stop reason, satisfaction over the initial states) to \
        stdout, and with --output the whole result (θ, J values, satisfaction per initial \
        state, the trace) as JSON; `--output -` prints the JSON on stdout instead of the \
        table.",
    after_help = example!(
        "learn fixtures/paper/task.ron --case 3 --output case3.json",
        "learn fixtures/paper/task.ron --case 2 --gradient paper --optimizer gd --step 0.05",
        "learn fixtures/paper/task.ron --case 3 --mu 0.1 --seed 7 --output - | jq .theta"
    )
)]
pub struct Args {
    /// The task file (RON).
    pub task: PathBuf,
    #[command(flatten)]
    pub learner: LearnerArgs,
    #[command(flatten)]
    pub settings: SettingsArgs,
    /// The optimiser (default: the task's `learning.optimizer`).
    #[arg(long, value_enum)]
    pub optimizer: Option<OptimizerChoice>,
    /// Step of `--optimizer gd` (default: the task's, else 0.01).
    #[arg(long, value_name = "S")]
    pub step: Option<f64>,
    /// Start from a random θ₀ in [−1, 1]^k drawn with this seed (default: the task's
    /// `learning.init`).
    #[arg(long, value_name = "S")]
    pub seed: Option<u64>,
    /// Iteration limit (default: the task's `learning.max_iters`).
    #[arg(long, value_name = "N")]
    pub max_iters: Option<usize>,
    /// Stop when ‖∇J‖₂ is at most this (default: the task's `learning.grad_tol`).
    #[arg(long, value_name = "TOL")]
    pub grad_tol: Option<f64>,
    /// Stop when an iteration changes J by at most this times max(1, |J|) (default: the
    /// task's `learning.rel_tol`; 0: never on the change alone, as on a flat ridge where
    /// J creeps towards its infimum).
    #[arg(long, value_name = "TOL")]
    pub rel_tol: Option<f64>,
    /// Where to write the result as JSON (`-`: stdout, then no table).
    #[arg(long, value_name = "FILE.json")]
    pub output: Option<PathBuf>,
    #[command(flatten)]
    pub reach: super::best::ReachArgs,
    #[command(flatten)]
    pub budget: super::budget::BudgetArgs,
    #[command(flatten)]
    pub dfa: super::budget::DfaBudgetArgs,
}

impl From<OptimizerChoice> for irl::OptimizerName {
    fn from(o: OptimizerChoice) -> Self {
        match o {
            OptimizerChoice::Lbfgs => irl::OptimizerName::Lbfgs,
            OptimizerChoice::Gd => irl::OptimizerName::Gd,
            OptimizerChoice::GdBacktracking => irl::OptimizerName::GdBacktracking,
        }
    }
}

impl Args {
    /// The learning flags as settings over the task's.
    fn overrides(&self) -> irl::SettingsOverrides {
        irl::SettingsOverrides {
            optimizer: self.optimizer.map(Into::into),
            step: self.step,
            seed: self.seed,
            max_iters: self.max_iters,
            grad_tol: self.grad_tol,
            rel_tol: self.rel_tol,
            ..self.settings.overrides()
        }
    }
}

/// The progress bar: hidden with `--quiet`; indicatif hides it when stderr is not a
/// terminal.
fn progress(verbosity: super::Verbosity, max_iters: usize) -> indicatif::ProgressBar {
    if verbosity.is_quiet() {
        return indicatif::ProgressBar::hidden();
    }
    let pb = indicatif::ProgressBar::new(max_iters as u64);
    pb.set_style(
        indicatif::ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] iteration {pos}/{len} {msg}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_spinner()),
    );
    pb
}

/// The summary table of a fit.
fn summary(task: &irl::LoadedTask, r: &irl::FitResult) -> String {
    let best = &r.p_max;
    let mut o = String::new();
    let width = r.features.iter().map(|f| f.chars().count()).max().unwrap_or(0).max(12);
    let _ = writeln!(
        o,
        "task {} · Case {} · policy model {} · gradient {} · optimizer {}",
        task.task.name,
        r.case,
        r.policy_model,
        serde_plain(&r.gradient),
        serde_plain(&r.optimizer)
    );
    let _ = writeln!(o, "{:<width$}  θ", "feature");
    for (name, t) in r.features.iter().zip(&r.theta) {
        let _ = writeln!(o, "{name:<width$}  {:+}", mdp::Fixed(*t, 6));
    }
    let s = &r.satisfaction;
    let rows = [
        ("J_mle", mdp::Fixed(r.j_mle, 6).to_string()),
        (
            "J",
            format!(
                "{}{}",
                mdp::Fixed(r.j, 6),
                if r.case == 3 { format!(" (μ = {})", mdp::Short(r.mu)) } else { String::new() }
            ),
        ),
        ("‖∇J‖", format!("{:.3e}", r.grad_norm)),
        ("iterations", format!("{} ({} evaluations)", r.iterations, r.evaluations)),
        ("stop reason", serde_plain(&r.reason)),
        (
            "satisfaction",
            format!(
                "min {:.6} at {}, mean {:.6} over {} initial states",
                s.min,
                s.argmin,
                s.mean,
                s.per_initial.len()
            ),
        ),
        (
            "P_max",
            format!(
                "min {:.6}, mean {:.6} (the best achievable); worst ȳ / P_max {:.6}{}",
                best.p_max_min,
                best.p_max_mean,
                best.worst_ratio,
                if best.worst_ratio_at.is_empty() {
                    String::new()
                } else {
                    format!(" at {}", best.worst_ratio_at)
                }
            ),
        ),
        ("seconds", format!("{:.3}", r.seconds)),
    ];
    for (k, v) in rows {
        let _ = writeln!(o, "{k:<width$}  {v}");
    }
    o
}

/// A serde enum as its plain name (`gradient-norm`, `lbfgs`, `{"gd":{"step":0.1}}`).
fn serde_plain<T: serde::Serialize>(v: &T) -> String {
    match serde_json::to_value(v) {
        Ok(serde_json::Value::String(s)) => s,
        Ok(other) => other.to_string(),
        Err(_) => "?".into(),
    }
}

/// Run `ltl-irl learn`.
pub fn run(args: Args, verbosity: super::Verbosity) -> anyhow::Result<()> {
    if let Some(out) = &args.output {
        check_output(out, "--output")?;
    }
    let task = super::load_task(&args.task, &args.dfa)?;
    if let Some(out) = &args.output {
        super::check_not_input(out, "--output", &task.input_files())?;
    }
    let mut opts = fit_options(&task, &args.overrides())?;
    let learner = args.learner.learner(&task, opts.settings.terminal)?;
    args.budget.apply(&mut opts.eval);
    opts.reach = args.reach.options(&args.budget);
    let pb = progress(verbosity, opts.settings.max_iters);
    let mut n_notes = 0usize;
    let mut on_iter = |e: &irl::TraceEntry| {
        pb.set_position(e.iter as u64);
        pb.set_message(format!("J {}  ‖∇J‖ {:.3e}", mdp::Fixed(e.j, 6), e.grad_norm));
        if let Some(note) = &e.note {
            if n_notes == 0 && !verbosity.is_quiet() {
                pb.suspend(|| note!("note (iteration {}): {note}", e.iter));
            }
            n_notes += 1;
        }
    };
    let result = learner.fit(&opts, &mut on_iter);
    pb.finish_and_clear();
    let result = result.map_err(|e| {
        irl_error(format!("learning Case {} on {}", args.learner.case, task.path.display()), e)
    })?;
    if !verbosity.is_quiet() {
        if n_notes > 1 {
            note!("note: the line-search fallback happened {n_notes} times");
        }
        // Every stop away from a stationary point, whatever its reason.
        if let Some(warning) = &result.warning {
            note!("warning: {warning}");
        }
    }
    let to_stdout = args.output.as_deref().is_some_and(super::is_stdout);
    if let Some(out) = &args.output {
        // Through a `serde_json::Value`: its keys sorted, as every `learn` result has them.
        let value = serde_json::to_value(&result).context("serialising the result")?;
        let mut json = serde_json::to_string_pretty(&value).context("serialising the result")?;
        json.push('\n');
        super::write_output(out, &json)?;
        if !to_stdout && !verbosity.is_quiet() {
            note!("wrote {}", out.display());
        }
    }
    if !to_stdout {
        super::print_text(&summary(&task, &result))?;
    }
    Ok(())
}
