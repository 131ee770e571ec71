//! `ltl-irl export-drn TASK --policy uniform --output FILE.drn`: the Markov chain a policy
//! induces on the task's product, in Storm's explicit DRN format (`mdp::drn`). Policies
//! are vectors π over product rows; [`policy_vector`] is where learned policies plug in.

use anyhow::Context;
use std::path::{Path, PathBuf};

/// Which policy to export.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum PolicyChoice {
    /// π(s̄, a) = 1 / |A(s̄)|.
    Uniform,
}

/// Arguments of `ltl-irl export-drn`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The task file (RON).
    pub task: PathBuf,
    /// The policy.
    #[arg(long, value_enum, default_value_t = PolicyChoice::Uniform)]
    pub policy: PolicyChoice,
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

/// Write `contents` to a temporary file next to `path` and rename it, so a failed run
/// never leaves a partial file.
pub(crate) fn write_atomic(path: &Path, contents: &str) -> anyhow::Result<()> {
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let tmp = dir.join(format!(".{name}.{}.tmp", std::process::id()));
    std::fs::write(&tmp, contents).with_context(|| format!("writing {}", tmp.display()))?;
    if let Err(e) = std::fs::rename(&tmp, path) {
        let _ = std::fs::remove_file(&tmp);
        return Err(e).with_context(|| format!("renaming {} to {}", tmp.display(), path.display()));
    }
    Ok(())
}

/// Run `ltl-irl export-drn`.
pub fn run(args: Args, quiet: bool) -> anyhow::Result<()> {
    let (_task, product) = super::product::load_product(&args.task)?;
    let pi = policy_vector(&product, args.policy)?;
    let text = mdp::drn::to_drn(&product, &pi).context("exporting the induced chain")?;
    write_atomic(&args.output, &text)?;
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
