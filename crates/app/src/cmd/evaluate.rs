//! `ltl-irl evaluate TASK [--policy uniform | --case N --theta a,b,…] [--format json]`:
//! ȳ of paper Eq. (5), the probability of satisfying the task's formula, for every product
//! state under a policy, with the minimum and mean over the product's initial states and
//! the solver's statistics. States are numbered as in `export-drn` (the product's own
//! numbering); a learned policy (`--case`) is judged on its learner's judging product,
//! which for the task's formula is that same product. The computation is
//! `irl::evaluate_policy`; this module parses the flags and prints.
//!
//! With `--policy optimal` (or `pessimal`) it prints P_max (P_min) instead, the best
//! (worst) probability of satisfying the formula over all policies, per product state
//! with its interval-iteration bounds and the action of a policy that attains it
//! (`solvers::reach`).

use super::irl_error;
use super::product::Format;
use super::{print_stdout, print_text};
use anyhow::Context;
use solvers::{EvalOptions, LinearMethod, SolverOptions};
use std::path::PathBuf;
use std::time::Instant;

/// How the ȳ system is solved (`solvers::LinearMethod`).
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum MethodChoice {
    /// Direct for small blocks, iterative for large ones.
    #[default]
    Auto,
    /// faer sparse LU for every block.
    Direct,
    /// Iterative for every block.
    Iterative,
}

impl From<MethodChoice> for LinearMethod {
    fn from(m: MethodChoice) -> Self {
        match m {
            MethodChoice::Auto => LinearMethod::Auto,
            MethodChoice::Direct => LinearMethod::Direct,
            MethodChoice::Iterative => LinearMethod::Iterative,
        }
    }
}

/// Arguments of `ltl-irl evaluate`.
#[derive(clap::Args, Debug)]
#[command(after_help = example!(
    "evaluate fixtures/paper/task.ron --policy uniform",
    "evaluate fixtures/paper/task.ron --case 3 --theta 25,1.8,1,1.4,27.6 --format json",
    "evaluate fixtures/import/maze-task.ron --policy optimal"
))]
pub struct Args {
    /// The task file (RON).
    pub task: PathBuf,
    #[command(flatten)]
    pub policy: super::policy::PolicyArgs,
    /// How the linear systems are solved.
    #[arg(long, value_enum, default_value_t = MethodChoice::Auto)]
    pub method: MethodChoice,
    #[command(flatten)]
    pub reach: super::best::ReachArgs,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
    #[command(flatten)]
    pub dfa: super::budget::DfaBudgetArgs,
}

/// Run `ltl-irl evaluate`.
pub fn run(args: Args, _verbosity: super::Verbosity) -> anyhow::Result<()> {
    let t = Instant::now();
    let task = super::load_task(&args.task, &args.dfa)?;
    if let (None, Some(extremum)) = (args.policy.case, args.policy.policy.extremum()) {
        return run_extremum(&args, &task, extremum);
    }
    let policy = args.policy.on_product(&task)?;
    let product = policy.product();
    let product_s = t.elapsed().as_secs_f64();
    let method = LinearMethod::from(args.method);
    let mut opts = EvalOptions {
        linear: SolverOptions { method, ..Default::default() },
        ..Default::default()
    };
    args.policy.budget.apply(&mut opts);
    let eval = irl::evaluate_policy(product, &policy.pi, &opts)
        .map_err(|e| irl_error("solving for ȳ (Eq. 5)".into(), e))?;
    let over = &eval.over_initial;
    let s = &eval.system;
    let mut out = match args.format {
        Format::Json => {
            let json = serde_json::json!({
                "task": task.task.name,
                "policy": policy.description,
                "product_states": product.n_states(),
                "initial_states": eval.initial,
                "accepting": product.accepting(),
                "y_bar": eval.y_bar,
                "min_initial": over.min,
                "mean_initial": over.mean,

                "stats": {
                    "method": method,
                    "unknowns": s.n,
                    "nonzeros": s.nnz,
                    "blocks": s.n_blocks,
                    "largest_block": s.largest_block,
                    "direct_blocks": s.n_direct,
                    "iterative_blocks": s.n_iterative,
                    "factorizations": s.n_factorizations,
                    "iterations": s.iterations,
                    "max_block_residual": s.max_residual,
                    "residual": eval.residual,
                    "seconds": {
                        "product": product_s,
                        "setup": eval.timings.setup_s,
                        "solve": eval.timings.solve_s,
                    },
                },
            });
            let mut json = json;
            // Only under LTLf, so that the co-safe documents keep their keys.
            if let (Some((never, _)), Some(obj)) = (&eval.never_ends, json.as_object_mut()) {
                let max = eval.initial.iter().map(|&s| never[s]).fold(0.0, f64::max);
                obj.insert("semantics".into(), "ltlf".into());
                obj.insert("never_ends".into(), serde_json::json!(never));
                obj.insert("never_ends_max_initial".into(), max.into());
            }
            serde_json::to_string_pretty(&json).context("serialising")?
        }
        Format::Text => {
            use std::fmt::Write as _;
            let mut o = String::new();
            let _ = writeln!(o, "task: {} (policy {})", task.task.name, policy.description);
            let _ = writeln!(
                o,
                "ȳ over {} initial states: min {:.6}, mean {:.6}",
                eval.initial.len(),
                over.min,
                over.mean
            );
            if let Some((never, over_never)) = &eval.never_ends {
                let max = eval.initial.iter().map(|&s| never[s]).fold(0.0, f64::max);
                let _ = writeln!(
                    o,
                    "never ending (LTLf: not accepted): max {max:.6}, mean {:.6} over the initial states",
                    over_never.mean
                );
            }
            let _ = writeln!(
                o,
                "solver: {:?}, {} unknowns, {} blocks (largest {}, {} direct, {} iterative), {} iterations, residual {:.2e}",
                method,
                s.n,
                s.n_blocks,
                s.largest_block,
                s.n_direct,
                s.n_iterative,
                s.iterations,
                eval.residual
            );
            let _ = writeln!(
                o,
                "seconds: product {:.4}, setup {:.4}, solve {:.4}",
                product_s, eval.timings.setup_s, eval.timings.solve_s
            );
            let _ = writeln!(o, "state ȳ");
            for (i, y) in eval.y_bar.iter().enumerate() {
                let _ = writeln!(o, "{i} {y:.12}");
            }
            o
        }
    };
    if !out.ends_with('\n') {
        out.push('\n');
    }
    match args.format {
        Format::Json => print_stdout(&out),
        Format::Text => print_text(&out),
    }
}

/// `evaluate --policy optimal|pessimal`: P_max or P_min per product state.
fn run_extremum(
    args: &Args,
    task: &irl::LoadedTask,
    extremum: solvers::reach::Extremum,
) -> anyhow::Result<()> {
    let t = Instant::now();
    let product = super::task_product(task)?;
    let product_s = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let irl::ExtremumEvaluation { best, initial, over_initial } =
        irl::evaluate_extremum(&product, extremum, &args.reach.options(&args.policy.budget))
            .map_err(|e| super::best::reach_error(e, &args.reach))?;
    let solve_s = t.elapsed().as_secs_f64();
    let pm = product.mdp();
    let irl::OverInitial { min, mean, .. } = over_initial;
    let action: Vec<Option<&str>> = (0..pm.n_states())
        .map(|s| {
            pm.rows(s)
                .find(|&r| best.policy[r] > 0.0)
                .map(|r| pm.action_names()[pm.row_action(r).idx()].as_str())
        })
        .collect();
    let sym = extremum.symbol();
    let mut out = match args.format {
        Format::Json => {
            let json = serde_json::json!({
                "task": task.task.name,
                "policy": format!("{:?}", args.policy.policy).to_lowercase(),
                "extremum": extremum,
                "product_states": product.n_states(),
                "initial_states": initial,
                "accepting": product.accepting(),
                "value": best.value,
                "lower": best.lower,
                "upper": best.upper,
                "action": action,
                "min_initial": min,
                "mean_initial": mean,
                "stats": {
                    "method": best.method,
                    "precision": args.reach.reach_precision,
                    "sweeps": best.iterations,
                    "gap": best.gap,
                    "zero_by_graph": best.n_zero,
                    "one_by_graph": best.n_one,
                    "mecs": best.n_mecs,
                    "mec_states": best.n_mec_states,
                    "seconds": { "product": product_s, "solve": solve_s },
                },
            });
            serde_json::to_string_pretty(&json).context("serialising")?
        }
        Format::Text => {
            use std::fmt::Write as _;
            let mut o = String::new();
            let _ = writeln!(
                o,
                "task: {} ({sym}, the {} over all policies)",
                task.task.name,
                if extremum == solvers::reach::Extremum::Max { "best" } else { "worst" }
            );
            let _ = writeln!(
                o,
                "{sym} over {} initial states: min {min:.6}, mean {mean:.6}",
                initial.len()
            );
            let method = match best.method {
                solvers::reach::ReachMethod::IntervalIteration => "interval iteration",
                solvers::reach::ReachMethod::PolicyIteration => {
                    "policy iteration (the bounds had not met)"
                }
            };
            let _ = writeln!(
                o,
                "{method}: {} sweeps, bounds within {:.1e} (ε = {:.1e}), {} states 0 and {} states 1 by graph analysis, {} end components collapsed ({} states)",
                best.iterations,
                best.gap,
                args.reach.reach_precision,
                best.n_zero,
                best.n_one,
                best.n_mecs,
                best.n_mec_states
            );
            let _ = writeln!(o, "seconds: product {product_s:.4}, solve {solve_s:.4}");
            let _ = writeln!(o, "state {sym} lower upper action");
            for s in 0..pm.n_states() {
                let _ = writeln!(
                    o,
                    "{s} {:.12} {:.12} {:.12} {}",
                    best.value[s],
                    best.lower[s],
                    best.upper[s],
                    action[s].unwrap_or("-")
                );
            }
            o
        }
    };
    if !out.ends_with('\n') {
        out.push('\n');
    }
    match args.format {
        Format::Json => print_stdout(&out),
        Format::Text => print_text(&out),
    }
}
