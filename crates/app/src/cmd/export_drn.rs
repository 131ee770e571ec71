//! `ltl-irl export-drn TASK [--policy uniform | --case N --theta a,b,…] --output FILE.drn`:
//! the Markov chain a policy induces on the task's product, in Storm's explicit DRN format
//! (`mdp::drn`). Policies are vectors π over product rows: [`policy_vector`] for the fixed
//! ones, `irl::Learner::policy` lifted to the judging product for learned ones.

use anyhow::Context;
use std::path::PathBuf;

/// Which policy to export.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum PolicyChoice {
    /// π(s̄, a) = 1 / |A(s̄)|.
    Uniform,
}

/// Arguments of `ltl-irl export-drn`.
#[derive(clap::Args, Debug)]
#[command(after_help = example!(
    "export-drn fixtures/paper/task.ron --policy uniform --output uniform.drn",
    "export-drn fixtures/paper/task.ron --case 3 --theta 25,1.8,1,1.4,27.6 --output case3.drn"
))]
pub struct Args {
    /// The task file (RON).
    pub task: PathBuf,
    /// The policy.
    #[arg(long, value_enum, default_value_t = PolicyChoice::Uniform)]
    pub policy: PolicyChoice,
    #[command(flatten)]
    pub learned: super::LearnedArgs,
    /// Where to write the DRN file.
    #[arg(long)]
    pub output: PathBuf,
}

/// π per product row for `choice`.
pub fn policy_vector(product: &mdp::Product, choice: PolicyChoice) -> anyhow::Result<Vec<f64>> {
    match choice {
        PolicyChoice::Uniform => Ok(mdp::drn::uniform_policy(product)),
    }
}

/// Kept for the callers that import it from here; the helper lives in `cmd`.
pub(crate) use super::write_atomic;

/// Run `ltl-irl export-drn`.
pub fn run(args: Args, quiet: bool) -> anyhow::Result<()> {
    super::check_output(&args.output, "--output")?;
    let task = super::load_task(&args.task)?;
    let policy = super::policy_on_product(&task, &args.learned, args.policy)?;
    let product = policy.product();
    let text = mdp::drn::to_drn(product, &policy.pi).context("exporting the induced chain")?;
    super::write_output(&args.output, &text)?;
    if !quiet {
        eprintln!(
            "wrote {} ({} states, {} initial)",
            args.output.display(),
            product.n_states(),
            product.mdp().n_initial()
        );
    }
    Ok(())
}
