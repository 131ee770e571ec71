//! `ltl-irl export-problem TASK --case N --output FILE.json`: the whole optimisation
//! problem of one case as JSON (states, transitions, terminal/accepting/initial states,
//! the sparse feature matrix, the demonstrated pairs, γ, μ, g), so that anyone can check
//! the numbers or reuse the problem elsewhere. The schema is `docs/problem-format.md`.

use super::{LearnerArgs, SettingsArgs, check_output, fit_options};
use anyhow::Context;
use serde_json::json;
use std::path::PathBuf;

/// Version of the format in `docs/problem-format.md`.
pub const FORMAT_VERSION: u32 = 1;

/// Arguments of `ltl-irl export-problem`.
#[derive(clap::Args, Debug)]
#[command(
    long_about = "Write the optimisation problem of one case as JSON: the MDP it is learned \
        in (the plain MDP for Case 1, the product M × A_φ for Cases 2/3) with every state, \
        nonzero transition, terminal, accepting and initial state, the sparse feature \
        matrix with feature names, the demonstrated (state, action) pairs with counts, γ, \
        μ, λ and g. The schema is documented in docs/problem-format.md.",
    after_help = example!(
        "export-problem fixtures/paper/task.ron --case 3 --output problem.json",
        "export-problem fixtures/paper/task.ron --case 1 --output - | jq .sizes"
    )
)]
pub struct Args {
    /// The task file (RON).
    pub task: PathBuf,
    #[command(flatten)]
    pub learner: LearnerArgs,
    /// Weight μ ≥ 0 of the side objective to record (Case 3; default: the task's).
    #[arg(long, value_name = "M", allow_hyphen_values = true)]
    pub mu: Option<f64>,
    /// Where to write the JSON (`-`: stdout).
    #[arg(long, value_name = "FILE.json")]
    pub output: PathBuf,
}

/// Run `ltl-irl export-problem`.
pub fn run(args: Args, verbosity: super::Verbosity) -> anyhow::Result<()> {
    check_output(&args.output, "--output")?;
    let task = super::load_task(&args.task)?;
    super::check_not_input(&args.output, "--output", &task.input_files())?;
    let learner = args.learner.learner(&task)?;
    let opts = fit_options(&task, &SettingsArgs { gradient: None, mu: args.mu })?;
    let case = learner.case();
    let m = learner.learning_mdp();
    let product = learner.learning_product();
    let actions = m.action_names();
    let states: Vec<serde_json::Value> = (0..m.n_states())
        .map(|i| {
            let (base, q) = match product {
                Some(p) => {
                    let (s, q) = p.origin(i);
                    (task.mdp.state_name(s.idx()), Some(q.0))
                }
                None => (m.state_name(i), None),
            };
            json!({"index": i, "name": m.state_name(i), "mdp_state": base, "dfa_state": q})
        })
        .collect();
    let rows: Vec<serde_json::Value> = (0..m.n_rows())
        .map(|r| {
            json!({"row": r, "state": m.row_state(r), "action": actions[m.row_action(r).idx()]})
        })
        .collect();
    let mut transitions = Vec::with_capacity(m.n_transitions());
    for r in 0..m.n_rows() {
        let (cols, probs) = m.transitions(r);
        for (&next, &p) in cols.iter().zip(probs) {
            if p != 0.0 {
                transitions.push(json!({
                    "row": r,
                    "state": m.row_state(r),
                    "action": actions[m.row_action(r).idx()],
                    "next": next,
                    "probability": p,
                }));
            }
        }
    }
    let f = learner.features();
    let mut entries = Vec::new();
    for r in 0..f.n_rows() {
        let (js, vs) = f.row(r);
        for (&j, &v) in js.iter().zip(vs) {
            if v != 0.0 {
                entries.push(json!({"row": r, "feature": j, "value": v}));
            }
        }
    }
    let demonstrated: Vec<serde_json::Value> = learner
        .counts()
        .iter()
        .enumerate()
        .filter(|(_, c)| **c > 0.0)
        .map(|(r, c)| {
            json!({
                "row": r,
                "state": m.row_state(r),
                "action": actions[m.row_action(r).idx()],
                "count": c,
            })
        })
        .collect();
    let terminal: Vec<usize> = (0..m.n_states()).filter(|&s| m.is_terminal(s)).collect();
    let accepting: Vec<usize> = product
        .map(|p| (0..p.n_states()).filter(|&s| p.is_accepting(s)).collect())
        .unwrap_or_default();
    let reach: Vec<usize> = product
        .map(|p| (0..p.n_states()).filter(|&s| p.can_reach_accepting(s)).collect())
        .unwrap_or_default();
    let initial: Vec<usize> = m.initial().collect();
    let mu = opts.mu(case);
    let doc = json!({
        "format": "ltl-irl-problem",
        "version": FORMAT_VERSION,
        "task": task.task.name,
        "case": case.number(),
        "formula": product.map(|_| args.learner.formula.clone().unwrap_or(task.formula.clone())),
        "gamma": task.settings.gamma,
        "mu": mu,
        "lambda": opts.settings.lambda,
        "g": opts.settings.g,
        "sizes": {
            "states": m.n_states(),
            "rows": m.n_rows(),
            "transitions": transitions.len(),
            "features": f.n_features(),
            "initial": initial.len(),
            "terminal": terminal.len(),
            "accepting": accepting.len(),
            "demonstrated_pairs": demonstrated.len(),
        },
        "actions": actions,
        "states": states,
        "rows": rows,
        "transitions": transitions,
        "terminal": terminal,
        "accepting": accepting,
        "reach_accepting": reach,
        "initial": initial,
        "features": {"names": f.names(), "entries": entries},
        "demonstrated": demonstrated,
    });
    let mut text = serde_json::to_string_pretty(&doc).context("serialising the problem")?;
    text.push('\n');
    super::write_output(&args.output, &text)?;
    if !verbosity.is_quiet() && !super::is_stdout(&args.output) {
        note!(
            "wrote {} ({} states, {} rows, {} transitions, {} features)",
            args.output.display(),
            m.n_states(),
            m.n_rows(),
            m.n_transitions(),
            f.n_features()
        );
    }
    Ok(())
}
