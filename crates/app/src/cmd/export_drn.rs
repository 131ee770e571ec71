//! `ltl-irl export-drn TASK [--policy uniform|optimal|pessimal | --case N --theta a,b,… |
//! --product-mdp] --output FILE.drn`: the Markov chain a policy induces on the task's
//! product, or with `--product-mdp` the product itself as an MDP (every action kept, the
//! accepting states labelled `accept`, for Storm's `Pmax=? [F "accept"]`), in Storm's
//! explicit DRN format (`mdp::drn`), streamed to the output as it is made. The policy
//! flags are [`super::policy::PolicyArgs`], shared with `evaluate`.

use anyhow::Context;
use std::path::PathBuf;

/// Arguments of `ltl-irl export-drn`.
#[derive(clap::Args, Debug)]
#[command(after_help = example!(
    "export-drn fixtures/paper/task.ron --policy uniform --output uniform.drn",
    "export-drn fixtures/paper/task.ron --case 3 --theta 25,1.8,1,1.4,27.6 --output case3.drn",
    "export-drn fixtures/import/maze-task.ron --product-mdp --output product.drn"
))]
pub struct Args {
    /// The task file (RON).
    pub task: PathBuf,
    #[command(flatten)]
    pub policy: super::policy::PolicyArgs,
    /// Write the product M × A_φ as an MDP (all actions, `accept` on the accepting states)
    /// instead of a policy's chain.
    #[arg(long, conflicts_with_all = ["policy", "case"])]
    pub product_mdp: bool,
    /// Where to write the DRN file (`-`: stdout).
    #[arg(long)]
    pub output: PathBuf,
    #[command(flatten)]
    pub dfa: super::budget::DfaBudgetArgs,
}

/// Run `ltl-irl export-drn`.
pub fn run(args: Args, verbosity: super::Verbosity) -> anyhow::Result<()> {
    super::check_output(&args.output, "--output")?;
    let task = super::load_task(&args.task, &args.dfa)?;
    super::check_not_input(&args.output, "--output", &task.input_files())?;
    if args.product_mdp {
        let product = super::task_product(&task)?;
        super::write_output_with(&args.output, |out| mdp::drn::write_product_drn(&product, out))?;
        if !verbosity.is_quiet() && !super::is_stdout(&args.output) {
            note!(
                "wrote {} (the product as an MDP: {} states, {} choices, {} initial)",
                args.output.display(),
                product.n_states(),
                product.mdp().n_rows(),
                product.mdp().n_initial()
            );
        }
        return Ok(());
    }
    let policy = args.policy.on_product(&task)?;
    let product = policy.product();
    let chain =
        mdp::drn::InducedChain::new(product, &policy.pi).context("exporting the induced chain")?;
    super::write_output_with(&args.output, |out| chain.write_drn(out))?;
    if !verbosity.is_quiet() && !super::is_stdout(&args.output) {
        note!(
            "wrote {} ({} states, {} initial)",
            args.output.display(),
            product.n_states(),
            product.mdp().n_initial()
        );
    }
    Ok(())
}
