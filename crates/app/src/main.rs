//! `ltl-irl`: the command line. Thin glue over the library crates: it parses flags, reads
//! files, prints summaries and writes results; every computation lives in a library.

use clap::{Parser, Subcommand};
use std::process::ExitCode;

mod cmd;

/// Learn policies from demonstrations with co-safe LTL side information.
#[derive(Parser, Debug)]
#[command(name = "ltl-irl", version, about, long_about = None, after_help = cmd::EXIT_CODES)]
struct Cli {
    /// Print nothing on stderr but errors: no progress, notes or warnings (the output
    /// asked for still goes to stdout or its file).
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
    /// Learn θ for one of the paper's cases and print the learned weights and satisfaction.
    Learn(cmd::learn::Args),
    /// Print J_mle, J_side, the gradient and ȳ at a given θ as JSON.
    Objective(cmd::objective::Args),
    /// Export a case's whole optimisation problem (states, transitions, features,
    /// demonstrations) as JSON.
    ExportProblem(cmd::export_problem::Args),
    /// Render a task: the grid with its labels and the demonstrations, as text or SVG.
    Show(cmd::show::Args),
}

/// Prints clap's help, version or usage error and picks the exit code: 0 for help and
/// version, 2 for bad usage, 1 when the help cannot be written to stdout (a closed pipe
/// is not a failure). A usage error echoes the arguments as typed: it is printed plain,
/// with their control characters escaped (`cmd::output::escape_controls`).
fn clap_exit(e: &clap::Error) -> ExitCode {
    if e.use_stderr() {
        use clap::CommandFactory as _;
        use std::io::Write as _;
        // The same error without clap's styles, whose escape sequences would be escaped
        // too (and `render().to_string()` strips any escape sequence, the user's too).
        let plain = Cli::command()
            .styles(clap::builder::Styles::plain())
            .try_get_matches_from(std::env::args_os())
            .err()
            .filter(|p| p.kind() == e.kind());
        let text = match plain {
            Some(p) => p.render().ansi().to_string(),
            None => e.render().to_string(),
        };
        let _ = write!(std::io::stderr(), "{}", cmd::output::escape_controls(&text));
        return ExitCode::from(e.exit_code().clamp(0, 255) as u8);
    }
    match e.print() {
        Err(io) if !e.use_stderr() && io.kind() != std::io::ErrorKind::BrokenPipe => {
            use std::io::Write as _;
            let _ = writeln!(std::io::stderr(), "error: writing to stdout: {io}");
            ExitCode::from(1)
        }
        _ => ExitCode::from(e.exit_code().clamp(0, 255) as u8),
    }
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return clap_exit(&e),
    };
    // Without the handler a signal still ends the run; only a temporary file could stay.
    let _ = app::files::remove_temporaries_on_signals();
    let verbosity = cmd::Verbosity::from_quiet_flag(cli.quiet);
    let result = match cli.command {
        Command::Dfa(args) => cmd::dfa::run(args, verbosity),
        Command::Product(args) => cmd::product::run(args, verbosity),
        Command::ExportDrn(args) => cmd::export_drn::run(args, verbosity),
        Command::GenGrid(args) => cmd::gen_grid::run(args, verbosity),
        Command::Evaluate(args) => cmd::evaluate::run(args, verbosity),
        Command::Learn(args) => cmd::learn::run(args, verbosity),
        Command::Objective(args) => cmd::objective::run(args, verbosity),
        Command::ExportProblem(args) => cmd::export_problem::run(args, verbosity),
        Command::Show(args) => cmd::show::run(args, verbosity),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            // Not `eprintln!`, which panics when stderr is closed.
            use std::io::Write as _;
            let _ = writeln!(std::io::stderr(), "error: {}", cmd::message(&err));
            ExitCode::from(cmd::exit_code(&err))
        }
    }
}
