//! Project chores: `cargo xtask reproduce-paper`, `gen-demos`, `bench-solvers`.

fn main() -> anyhow::Result<()> {
    anyhow::bail!("no subcommands yet")
}
