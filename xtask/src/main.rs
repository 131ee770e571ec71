//! Project chores: `cargo xtask gen-demos`, `gen-sequence-grid`, `reproduce-paper`, `bench-solvers`,
//! `bench-ltl`, `bench-guards`, `bench-pmax`, `bench-exports`, `robustness`.
//! One module per subcommand; each exposes `Args` (clap) and `run`.

use clap::{Parser, Subcommand};
use std::path::{Path, PathBuf};

mod bench_exports;
mod bench_guards;
mod bench_ltl;
mod bench_pmax;
mod bench_solvers;
mod fuzz;
mod gen_demos;
mod gen_sequence_grid;
mod reproduce;
mod robustness;
mod study;

/// Project chores for ltl-irl.
#[derive(Parser, Debug)]
#[command(name = "xtask", about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Generate the paper task's demonstrations (fixtures/paper/demos.ron) with the
    /// documented expert.
    GenDemos(gen_demos::Args),
    /// Generate fixtures/grid20/ (a 20×20 map with three goals in sequence, and its task).
    GenSequenceGrid(gen_sequence_grid::Args),
    /// Time the solvers on generated grid tasks and print (or write) the table of
    /// docs/results/bench-solvers.md.
    BenchSolvers(bench_solvers::Args),
    /// Time the DFA construction (and peak memory) on three formula families beside MONA
    /// and print (or write) the table of docs/results/bench-ltl.md.
    BenchLtl(bench_ltl::Args),
    /// Time `ltl-irl dfa --format hoa` with sums of products and with factored guards on
    /// formula families and print (or write) docs/results/bench-guards.md.
    BenchGuards(bench_guards::Args),
    /// Time P_max and P_min (interval iteration) next to ȳ on generated grids and print
    /// (or write) docs/results/bench-pmax.md.
    BenchPmax(bench_pmax::Args),
    /// Reproduce the paper's Figures 3, 4 and 5 on fixtures/paper/ into docs/results/
    /// (Markdown tables, JSON, SVG); `--check` fails when the committed files are stale.
    ReproducePaper(reproduce::Args),
    /// Peak memory, seconds and output size of export-problem and export-drn on a
    /// generated grid, against an older binary with `--baseline`, and print (or write)
    /// docs/results/exports.md.
    BenchExports(bench_exports::Args),
    /// Fuzz the library on seeded generated inputs (formulas, task files, demonstrations,
    /// model files), each under a time budget; panics and inputs over the budget are
    /// written to fuzz/findings/ and fail the run.
    Fuzz(fuzz::Args),
    /// The paper's cases across seeded demonstration sets of two experts (issue 20):
    /// docs/results/robustness.{md,json} and SVG plots; `--check [--quick]` fails when the
    /// committed results are stale.
    Robustness(robustness::Args),
}

fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::GenDemos(args) => gen_demos::run(args),
        Command::GenSequenceGrid(args) => gen_sequence_grid::run(args),
        Command::BenchSolvers(args) => bench_solvers::run(args),
        Command::BenchLtl(args) => bench_ltl::run(args),
        Command::BenchGuards(args) => bench_guards::run(args),
        Command::BenchPmax(args) => bench_pmax::run(args),
        Command::ReproducePaper(args) => reproduce::run(args),
        Command::BenchExports(args) => bench_exports::run(args),
        Command::Fuzz(args) => fuzz::run(args),
        Command::Robustness(args) => robustness::run(args),
    }
}

/// The workspace root (the parent of this crate's directory).
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().map(Path::to_path_buf).unwrap_or_default()
}

/// What [`ensure_file_contents`] does with a file that differs.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Ensure {
    /// Write the new contents.
    Write,
    /// Fail with "not up to date: run `cargo xtask …` and commit".
    Check,
}

impl Ensure {
    /// [`Ensure::Check`] when `--check` was given.
    pub fn checking(check: bool) -> Self {
        if check { Ensure::Check } else { Ensure::Write }
    }
}

/// Write `contents` to `path`, or with [`Ensure::Check`] compare and fail when they differ
/// (matklad's `ensure_file_contents`). Writes go through `app::files::write_atomic`, so no
/// partial file is ever left.
pub fn ensure_file_contents(
    path: &Path,
    contents: &str,
    mode: Ensure,
    cmd: &str,
) -> anyhow::Result<()> {
    let old = std::fs::read_to_string(path).ok();
    if old.as_deref() == Some(contents) {
        return Ok(());
    }
    if mode == Ensure::Check {
        anyhow::bail!("{} is not up to date: run `cargo xtask {cmd}` and commit", path.display());
    }
    app::files::write_atomic(path, contents)?;
    eprintln!("updated {}", path.display());
    Ok(())
}

/// The peak resident set size in bytes (VmHWM), or 0 where /proc is missing.
pub(crate) fn peak_rss() -> f64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<f64>().ok())
        .map_or(0.0, |kb| kb * 1024.0)
}

/// Reset the peak to the current resident size (Linux ≥ 4.0; ignored elsewhere), so that
/// [`peak_rss`] measures what comes after.
pub(crate) fn reset_peak() {
    let _ = std::fs::write("/proc/self/clear_refs", "5");
}
