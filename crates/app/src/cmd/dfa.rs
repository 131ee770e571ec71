//! `ltl-irl dfa`: build the minimal complete DFA of a co-safe formula (or, with
//! `--semantics ltlf`, of any formula on finite traces) and print it as DOT, HOA v1 or
//! JSON.

use crate::cmd::BadInput;
use anyhow::Context;
use ltl::Dfa;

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
    ltl-irl dfa 'G (a -> WX b)' --semantics ltlf"
)]
pub struct Args {
    /// The co-safe LTL formula (any LTLf formula with `--semantics ltlf`), in Spot's
    /// syntax (quote it for the shell).
    pub formula: String,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Dot)]
    pub format: Format,
    /// Infinite words and good prefixes of a co-safe formula, or finite traces (LTLf:
    /// every operator, acceptance at the end of the trace, `docs/ltlf.md`).
    #[arg(long, value_enum, default_value_t = SemanticsArg::CoSafe)]
    pub semantics: SemanticsArg,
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

/// Run `ltl-irl dfa`: print the DFA on stdout; a bad formula is a [`BadInput`] error
/// whose message shows the formula with a caret under the problem.
pub fn run(args: Args, verbosity: super::Verbosity) -> anyhow::Result<()> {
    let opts = args.budget.options();
    let dfa = Dfa::build_as(&args.formula, args.semantics.semantics(), &opts)
        .map_err(|e| bad_formula(&e, &args.formula))?;
    let text = match args.format {
        Format::Dot => dfa.to_dot(),
        Format::Hoa => dfa.to_hoa(),
        Format::Json => {
            serde_json::to_string_pretty(&dfa.to_json()).context("serialising the DFA as JSON")?
                + "\n"
        }
    };
    super::print_stdout(&text)?;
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
        let opts = BuildOptions { max_table_entries: 31, ..BuildOptions::default() };
        let err = bad_formula(&Dfa::build(f, &opts).unwrap_err(), f);
        assert_eq!(crate::cmd::exit_code(&err), 1);
        let msg = crate::cmd::message(&err);
        assert!(msg.starts_with("the DFA construction stopped at its budget: "), "{msg}");
        assert!(msg.contains("max_table_entries = 31") && msg.contains("--max-table-entries"));
        let opts = BuildOptions { max_states: 7, ..BuildOptions::default() };
        let err = bad_formula(&Dfa::build(f, &opts).unwrap_err(), f);
        assert_eq!(crate::cmd::exit_code(&err), 1);
        assert!(crate::cmd::message(&err).contains("--max-states"));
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
