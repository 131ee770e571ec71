//! `ltl-irl dfa`: build the minimal complete DFA of a co-safe formula (or, with
//! `--semantics ltlf`, of any formula on finite traces) and write it as DOT, HOA v1 or
//! JSON, streamed to stdout or to a file (whole or not at all), after its size (edges
//! and guard literals) has been checked against `--max-output`.

use crate::cmd::BadInput;
use ltl::{Dfa, ExportFormat};
use std::path::PathBuf;

/// Output format of `ltl-irl dfa`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// Graphviz DOT (states named by their obligations, guards simplified).
    Dot,
    /// HOA v1, readable by Spot and other tools.
    Hoa,
    /// JSON: aps, states, initial, accepting, rejecting, edges with guards.
    Json,
}

/// How `ltl-irl dfa` writes guards (`--guards`).
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum GuardsArg {
    /// Irredundant sums of products: `(a & !b) | c`.
    Sop,
    /// Nested `&` and `|` read off each guard's decision diagram: `(a | b) & (c | d)`;
    /// far shorter where sums of products are exponential (JSON says `"guards":
    /// "factored"`).
    Factored,
}

impl GuardsArg {
    /// The library's guard form.
    fn form(self) -> ltl::GuardForm {
        match self {
            GuardsArg::Sop => ltl::GuardForm::Sop,
            GuardsArg::Factored => ltl::GuardForm::Factored,
        }
    }
}

/// How `ltl-irl dfa` reads the formula (`--semantics`).
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum SemanticsArg {
    /// Infinite words: the DFA of the good prefixes of a co-safe formula (accepting states
    /// absorbing).
    CoSafe,
    /// LTLf, finite non-empty traces: any formula; a trace is accepted when it ends in an
    /// accepting state (`X` strong next, `WX` weak next).
    Ltlf,
}

impl Format {
    /// The library's export format.
    fn export(self) -> ExportFormat {
        match self {
            Format::Dot => ExportFormat::Dot,
            Format::Hoa => ExportFormat::Hoa,
            Format::Json => ExportFormat::Json,
        }
    }
}

impl SemanticsArg {
    /// The library's semantics.
    fn semantics(self) -> ltl::Semantics {
        match self {
            SemanticsArg::CoSafe => ltl::Semantics::CoSafe,
            SemanticsArg::Ltlf => ltl::Semantics::Finite,
        }
    }
}

/// Arguments of `ltl-irl dfa`.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "Operators are words of their own: `GF a` and `Fa` are read as propositions \
    named `GF` and `Fa`; write `G F a` and `F a` (a note on stderr points at a proposition \
    such as `Fa` when `a` is also one).\n\n\
    Example:\n  \
    ltl-irl dfa '(r | y) | ((!r U y) & (!y U g1) & (!y U g2))'\n  \
    ltl-irl dfa 'F a & F b' --format hoa\n  \
    ltl-irl dfa 'a U (b & X c)' --format json | jq .edges\n  \
    ltl-irl dfa '(F p0 | F q0) & (F p1 | F q1)' --format hoa --guards factored\n  \
    ltl-irl dfa 'G (a -> WX b)' --semantics ltlf"
)]
pub struct Args {
    /// The co-safe LTL formula (any LTLf formula with `--semantics ltlf`), in Spot's
    /// syntax (quote it for the shell).
    pub formula: String,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Dot)]
    pub format: Format,
    /// How guards are written: sums of products, or factored expressions (a guard that
    /// is one cube is the same in both).
    #[arg(long, value_enum, default_value_t = GuardsArg::Sop)]
    pub guards: GuardsArg,
    /// Infinite words and good prefixes of a co-safe formula, or finite traces (LTLf:
    /// every operator, acceptance at the end of the trace, `docs/ltlf.md`).
    #[arg(long, value_enum, default_value_t = SemanticsArg::CoSafe)]
    pub semantics: SemanticsArg,
    /// Where to write the automaton (`-`: stdout); a file is written whole or not at all.
    #[arg(long, value_name = "FILE", default_value = "-")]
    pub output: PathBuf,
    /// Budget: most entries of the output, its edges plus the literals of their guards,
    /// checked before anything is written (exit code 1). The default (2^26) is about
    /// 0.5 GB of HOA or JSON. At least 1.
    #[arg(
        long,
        value_name = "N",
        default_value_t = ltl::DEFAULT_MAX_OUTPUT as usize,
        value_parser = super::budget::parse_limit,
        allow_hyphen_values = true
    )]
    pub max_output: usize,
    #[command(flatten)]
    pub budget: super::budget::DfaBudgetArgs,
}

/// The error for a formula that does not parse or is not co-safe: exit code 2 (the
/// [`BadInput`] marker is the source, since [`crate::cmd::exit_code`] walks the chain),
/// message: `invalid formula:`, the error, then the formula with a caret line. A formula
/// over the construction's budget is a failed run instead (exit code 1), and its message
/// names the budget and the option that raises it. A formula that is not co-safe gets a
/// last line saying that `--semantics ltlf` reads it (on finite traces).
fn bad_formula(e: &ltl::LtlError, formula: &str) -> anyhow::Error {
    match e.kind() {
        ltl::ErrorKind::FailedRun => {
            anyhow::anyhow!("the DFA construction stopped at its budget: {e}")
        }
        _ => {
            let mut msg = format!("invalid formula: {}", e.render(formula));
            if matches!(e, ltl::LtlError::NotCoSafe { .. }) {
                msg.push_str(
                    "\n`--semantics ltlf` accepts it: the formula read on finite traces (LTLf)",
                );
            }
            anyhow::Error::new(BadInput).context(msg)
        }
    }
}

/// The error for an export over `--max-output`: a failed run (exit code 1), like a
/// construction over its budget, whose message names the size and the flag.
fn too_large(e: &ltl::LtlError) -> anyhow::Error {
    anyhow::anyhow!("the DFA was built but not written: {e}")
}

/// Run `ltl-irl dfa`: write the DFA to `--output` (stdout by default), streamed; a bad
/// formula is a [`BadInput`] error whose message shows the formula with a caret under
/// the problem, and an output over `--max-output` is refused before a byte is written.
pub fn run(args: Args, verbosity: super::Verbosity) -> anyhow::Result<()> {
    super::output::check_output(&args.output, "--output")?;
    let opts = args.budget.options();
    let dfa = Dfa::build_as(&args.formula, args.semantics.semantics(), &opts)
        .map_err(|e| bad_formula(&e, &args.formula))?;
    let format = args.format.export();
    let export = dfa
        .prepare_export_as(format, args.guards.form(), args.max_output as u64)
        .map_err(|e| too_large(&e))?;
    super::output::write_output_with(&args.output, |out| export.write_to(out))?;
    if !verbosity.is_quiet() {
        let aps = dfa.aps();
        for (name, meant) in ltl::operator_lookalikes(aps, &|s| aps.iter().any(|a| a == s)) {
            note!(
                "note: `{name}` is one proposition; for the operator{} write `{meant}`",
                if meant.matches(' ').count() > 1 { "s" } else { "" }
            );
        }
        let trap = match dfa.trap() {
            Some(t) => format!(", trap {}", t.0),
            None => String::new(),
        };
        note!("{} states over {} APs{trap}", dfa.n_states(), dfa.aps().len());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use ltl::BuildOptions;

    #[test]
    fn bad_formulas_exit_with_code_2_and_show_the_caret() {
        let f = "a U";
        let e = Dfa::build(f, &BuildOptions::default()).unwrap_err();
        let err = bad_formula(&e, f);
        assert_eq!(crate::cmd::exit_code(&err), 2);
        assert_eq!(
            crate::cmd::message(&err),
            "invalid formula: expected a formula after 'U' at 3\n  a U\n     ^"
        );
    }

    #[test]
    fn a_formula_over_the_budget_is_a_failed_run_naming_the_option() {
        let f = "F a & F b & F c";
        // Its diagrams have more than 5 nodes.
        let opts = BuildOptions { max_table_entries: 5, ..BuildOptions::default() };
        let err = bad_formula(&Dfa::build(f, &opts).unwrap_err(), f);
        assert_eq!(crate::cmd::exit_code(&err), 1);
        let msg = crate::cmd::message(&err);
        assert!(msg.starts_with("the DFA construction stopped at its budget: "), "{msg}");
        assert!(msg.contains("decision-diagram nodes"), "{msg}");
        assert!(msg.contains("max_table_entries = 5") && msg.contains("--max-table-entries"));
        let opts = BuildOptions { max_states: 7, ..BuildOptions::default() };
        let err = bad_formula(&Dfa::build(f, &opts).unwrap_err(), f);
        assert_eq!(crate::cmd::exit_code(&err), 1);
        assert!(crate::cmd::message(&err).contains("--max-states"));
    }

    #[test]
    fn an_output_over_its_budget_is_a_failed_run_naming_the_size_and_the_flag() {
        let dfa = Dfa::build("F a & F b", &BuildOptions::default()).unwrap();
        // 9 edges: 4 from the initial state (2 literals each), 2 + 2 from the states
        // with one proposition left (1 literal each), the accepting loop (`true`).
        let size = dfa.export_size(ExportFormat::Hoa);
        assert_eq!((size.edges, size.literals), (9, 12));
        let err = too_large(&dfa.check_export(ExportFormat::Hoa, 20).unwrap_err());
        assert_eq!(crate::cmd::exit_code(&err), 1);
        let msg = crate::cmd::message(&err);
        assert!(msg.starts_with("the DFA was built but not written: "), "{msg}");
        assert!(msg.contains("9 edges with 12 guard literals, 21 entries"), "{msg}");
        assert!(msg.contains("max_output = 20") && msg.contains("--max-output"), "{msg}");
        assert!(dfa.check_export(ExportFormat::Hoa, 21).is_ok());
    }

    #[test]
    fn a_formula_that_is_not_co_safe_is_pointed_to_ltlf() {
        let f = "G a";
        let err = bad_formula(&Dfa::build(f, &BuildOptions::default()).unwrap_err(), f);
        assert_eq!(crate::cmd::exit_code(&err), 2);
        let msg = crate::cmd::message(&err);
        assert!(msg.contains("is not co-safe") && msg.contains("\n  G a\n  ^"), "{msg}");
        assert!(msg.ends_with(
            "\n`--semantics ltlf` accepts it: the formula read on finite traces (LTLf)"
        ));
    }
}
