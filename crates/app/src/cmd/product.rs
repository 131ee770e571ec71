//! `ltl-irl product TASK [--format json]`: sizes of the product M × A_φ of a task (MDP
//! states, DFA states, reachable product states, rows, transitions, product states per
//! DFA state) and, in JSON mode, the DFA.

use super::BadInput;
use anyhow::Context;
use std::path::{Path, PathBuf};

/// `println!` into a `String`.
macro_rules! outln {
    ($out:expr, $($arg:tt)*) => {{
        use std::fmt::Write as _;
        let _ = writeln!($out, $($arg)*);
    }};
}

/// Output format.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Format {
    /// Human-readable lines.
    #[default]
    Text,
    /// One JSON object.
    Json,
}

/// Arguments of `ltl-irl product`.
#[derive(clap::Args, Debug)]
#[command(
    long_about = "Build the product M × A_φ of a task's MDP with the DFA of its formula and \
        print its sizes: MDP states, DFA states, reachable product states, rows and \
        transitions, and how many product states each DFA state has. With --format json \
        the DFA itself is included. Product states are numbered as in every other export.",
    after_help = example!(
        "product fixtures/paper/task.ron",
        "product fixtures/paper/task.ron --format json | jq .dfa.states"
    )
)]
pub struct Args {
    /// The task file (RON).
    pub task: PathBuf,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
    #[command(flatten)]
    pub dfa: super::budget::DfaBudgetArgs,
}

/// An error caused by the user's input: exit code 2, with `context` and the cause.
pub(crate) fn bad_input(context: String, cause: impl std::fmt::Display) -> anyhow::Error {
    anyhow::Error::new(BadInput).context(format!("{cause}")).context(context)
}

/// Load a task and build its product within the budget `dfa`; input errors are
/// [`BadInput`].
pub(crate) fn load_product(
    path: &Path,
    dfa: &super::budget::DfaBudgetArgs,
) -> anyhow::Result<(irl::LoadedTask, mdp::Product)> {
    let task = super::load_task(path, dfa)?;
    let product = super::task_product(&task)?;
    Ok((task, product))
}

/// Run `ltl-irl product`.
pub fn run(args: Args, _verbosity: super::Verbosity) -> anyhow::Result<()> {
    let (task, product) = load_product(&args.task, &args.dfa)?;
    let dfa = product.dfa();
    let mut per_q = vec![0usize; dfa.n_states()];
    for i in 0..product.n_states() {
        per_q[product.origin(i).1.idx()] += 1;
    }
    let pm = product.mdp();
    let n_accepting = product.accepting().iter().filter(|&&a| a).count();
    let n_reach = product.reach().iter().filter(|&&r| r).count();
    let mut out = String::new();
    let json = args.format == Format::Json;
    match args.format {
        Format::Json => {
            let per: Vec<serde_json::Value> = (0..dfa.n_states())
                .map(|q| {
                    let q = ltl::DfaState(q as u32);
                    serde_json::json!({
                        "q": q.0,
                        "name": dfa.state_name(q),
                        "accepting": dfa.is_accepting(q),
                        "trap": dfa.is_trap(q),
                        "product_states": per_q[q.idx()],
                    })
                })
                .collect();
            let json = serde_json::json!({
                "task": task.task.name,
                "mdp_states": task.mdp.n_states(),
                "mdp_rows": task.mdp.n_rows(),
                "mdp_transitions": task.mdp.n_transitions(),
                "initial_states": task.mdp.n_initial(),
                "dfa_states": dfa.n_states(),
                "product_states": product.n_states(),
                "product_rows": pm.n_rows(),
                "product_transitions": pm.n_transitions(),
                "accepting_states": n_accepting,
                "reach_accepting_states": n_reach,
                "per_dfa_state": per,
                "dfa": dfa.to_json(),
            });
            out = serde_json::to_string_pretty(&json).context("serialising")?;
            out.push('\n');
        }
        Format::Text => {
            outln!(out, "task: {}", task.task.name);
            outln!(
                out,
                "mdp: {} states ({} initial), {} rows, {} transitions",
                task.mdp.n_states(),
                task.mdp.n_initial(),
                task.mdp.n_rows(),
                task.mdp.n_transitions()
            );
            outln!(out, "dfa: {} states", dfa.n_states());
            outln!(
                out,
                "product: {} reachable states, {} rows, {} transitions, {} accepting, {} can reach acceptance",
                product.n_states(),
                pm.n_rows(),
                pm.n_transitions(),
                n_accepting,
                n_reach
            );
            for q in 0..dfa.n_states() {
                let qs = ltl::DfaState(q as u32);
                let kind = if dfa.is_accepting(qs) {
                    " (accepting)"
                } else if dfa.is_trap(qs) {
                    " (trap)"
                } else {
                    ""
                };
                outln!(out, "  q{q}{kind}: {} product states  [{}]", per_q[q], dfa.state_name(qs));
            }
        }
    }
    if json { super::print_stdout(&out) } else { super::print_text(&out) }
}
