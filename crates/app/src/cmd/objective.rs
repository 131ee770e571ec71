//! `ltl-irl objective TASK --case N --theta a,b,…`: J_mle (Eq. 4), J_side (Eq. 6), g(ȳ),
//! the gradient and ȳ (Eq. 5) at one θ, as JSON on stdout.
//!
//! `y_bar` is indexed by the states of the learner's *judging* product, numbered as in
//! `ltl-irl product` and `ltl-irl export-drn` (the product M × A_φ of the task's formula).
//! For Cases 2/3 learned with the task's formula that is the learning product and `y_bar`
//! is the evaluation's own ȳ; for Case 1 (and `--formula`) the policy is lifted from the
//! learning MDP to the judging product first.

use super::{LearnerArgs, SettingsArgs, fit_options, irl_error, parse_theta};
use anyhow::Context;
use std::path::PathBuf;

/// Arguments of `ltl-irl objective`.
#[derive(clap::Args, Debug)]
#[command(
    long_about = "Evaluate the learning objective of one case at a given θ and print JSON: \
        features, theta, j_mle (Eq. 4), j_side (Eq. 6: J_mle − μ·g + λ‖θ‖²), g (g(ȳ) over the \
        learning product's initial states; null for Case 1), gradient (of J_side, in the \
        chosen mode), and y_bar: the satisfaction probability of every state of the judging \
        product, numbered as in `ltl-irl product` and `ltl-irl export-drn`.",
    after_help = example!(
        "objective fixtures/paper/task.ron --case 3 --theta 0,0,0,0,0",
        "objective fixtures/paper/task.ron --case 2 --theta=-0.5,1,2,3,0.1 --gradient paper"
    )
)]
pub struct Args {
    /// The task file (RON).
    pub task: PathBuf,
    #[command(flatten)]
    pub learner: LearnerArgs,
    /// θ, one weight per feature in the order of the features (as `learn` prints them).
    #[arg(long, value_name = "A,B,…", allow_hyphen_values = true)]
    pub theta: String,
    #[command(flatten)]
    pub settings: SettingsArgs,
    #[command(flatten)]
    pub budget: super::budget::BudgetArgs,
    #[command(flatten)]
    pub dfa: super::budget::DfaBudgetArgs,
}

/// Run `ltl-irl objective`.
pub fn run(args: Args, _verbosity: super::Verbosity) -> anyhow::Result<()> {
    let task = super::load_task(&args.task, &args.dfa)?;
    let mut opts = fit_options(&task, &args.settings.overrides())?;
    let learner = args.learner.learner(&task, opts.settings.terminal)?;
    let theta = parse_theta(&args.theta, &learner)?;
    args.budget.apply(&mut opts.eval);
    let case = learner.case();
    let mut problem =
        learner.problem(&opts).map_err(|e| irl_error("setting up the objective".into(), e))?;
    let with_y = case != irl::Case::One;
    let ev = problem
        .evaluate(&theta, irl::Wanted { y_bar: with_y, gradient: true })
        .map_err(|e| irl_error(format!("evaluating the objective at θ = {}", args.theta), e))?;
    let q = ev.q.as_ref().context("the evaluation kept no Q")?;
    let same_product =
        learner.learning_product().is_some_and(|p| std::ptr::eq(p, learner.eval_product()));
    let y_bar = match (&ev.y, same_product) {
        (Some(y), true) => y.y.clone(),
        _ => {
            let pi = solvers::softmax_policy(learner.learning_mdp(), &q.q);
            learner
                .satisfaction(&pi, &opts)
                .map_err(|e| irl_error("solving for ȳ on the judging product (Eq. 5)".into(), e))?
                .0
        }
    };
    let ep = learner.eval_product();
    let initial: Vec<usize> = ep.mdp().initial().collect();
    let json = serde_json::json!({
        "task": task.task.name,
        "case": case.number(),
        "gradient_mode": opts.settings.gradient,
        "policy_model": opts.settings.policy_model,
        "terminal": learner.terminal(),
        "mu": problem.mu,
        "features": learner.features().names(),
        "theta": theta,
        "j_mle": ev.j_mle,
        "j_side": ev.j,
        "g": ev.g,
        "gradient": ev.gradient,
        "grad_norm": ev.gradient.as_ref().map(|g| g.iter().map(|x| x * x).sum::<f64>().sqrt()),
        "y_bar_states": "the judging product's states, numbered as in `ltl-irl product` and `ltl-irl export-drn`",
        "product_states": ep.n_states(),
        "initial_states": initial,
        "y_bar": y_bar,
    });
    let mut text = serde_json::to_string_pretty(&json).context("serialising")?;
    text.push('\n');
    super::print_stdout(&text)
}
