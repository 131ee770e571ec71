//! `ltl-irl`: the command line. Thin glue over the library crates: it parses flags, reads
//! files, prints summaries and writes results; every computation lives in a library.

use clap::{Parser, Subcommand};
use std::process::ExitCode;

mod cmd;

/// Learn policies from demonstrations with co-safe LTL side information.
#[derive(Parser, Debug)]
#[command(name = "ltl-irl", version, about, long_about = None)]
struct Cli {
    /// Print nothing but errors on stderr.
    #[arg(long, global = true)]
    quiet: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Build the minimal complete DFA of a co-safe LTL formula and print it.
    Dfa(cmd::dfa::Args),
    /// Print the sizes of a task's product M × A_φ (and its DFA with --format json).
    Product(cmd::product::Args),
    /// Export the Markov chain a policy induces on a task's product as Storm DRN.
    ExportDrn(cmd::export_drn::Args),
    /// Write a random N×N grid task with the paper's kinds of cells.
    GenGrid(cmd::gen_grid::Args),
    /// Print ȳ, the probability of satisfying the formula, for every product state under
    /// a policy, with its min and mean over the initial states.
    Evaluate(cmd::evaluate::Args),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Dfa(args) => cmd::dfa::run(args, cli.quiet),
        Command::Product(args) => cmd::product::run(args, cli.quiet),
        Command::ExportDrn(args) => cmd::export_drn::run(args, cli.quiet),
        Command::GenGrid(args) => cmd::gen_grid::run(args, cli.quiet),
        Command::Evaluate(args) => cmd::evaluate::run(args, cli.quiet),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {err:#}");
            ExitCode::from(cmd::exit_code(&err))
        }
    }
}
