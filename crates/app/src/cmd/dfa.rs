//! `ltl-irl dfa`: print the DFA of a formula.

/// Arguments of `ltl-irl dfa`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The co-safe LTL formula, in Spot's syntax.
    pub formula: String,
}

/// Run `ltl-irl dfa`.
pub fn run(_args: Args, _quiet: bool) -> anyhow::Result<()> {
    anyhow::bail!("not built yet")
}
