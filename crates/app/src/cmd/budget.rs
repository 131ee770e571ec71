//! The budget flags: those of every command that solves (`learn`, `objective`,
//! `evaluate`, `export-drn`), the time limit of one solve and the iteration limits of the
//! Q fixed point and of the iterative linear solves ([`BudgetArgs`]); and those of every
//! command that builds a DFA (`dfa` and every command that reads a task), its states and
//! table entries ([`DfaBudgetArgs`]). A solve or a construction that exceeds one stops
//! with an error naming it and the flag (exit 1); a value out of its range is bad usage
//! (exit 2), naming the flag and the range.

use solvers::{EvalOptions, SolverOptions};

/// Iteration and time limits of the solves (`solvers::EvalOptions`,
/// `solvers::SolverOptions`, `solvers::reach::ReachOptions`).
#[derive(clap::Args, Debug, Clone)]
pub struct BudgetArgs {
    /// Time limit of one solve (a Q fixed point, a linear system, an interval iteration),
    /// in seconds; `inf` for none.
    #[arg(
        long,
        value_name = "SECONDS",
        default_value_t = solvers::DEFAULT_TIME_LIMIT,
        value_parser = parse_time_limit,
        allow_hyphen_values = true
    )]
    pub solve_time_limit: f64,
    /// (Quasi-)Newton steps allowed to one Q fixed-point solve (Eq. 3); its fallback
    /// sweeps get 100 times as many. At least 1.
    #[arg(
        long,
        value_name = "N",
        default_value_t = EvalOptions::default().max_iters,
        value_parser = parse_limit,
        allow_hyphen_values = true
    )]
    pub newton_max_iters: usize,
    /// Iterations allowed to one Krylov (or Jacobi) solve of a block of a linear system.
    /// At least 1.
    #[arg(
        long,
        value_name = "N",
        default_value_t = SolverOptions::default().max_iters,
        value_parser = parse_limit,
        allow_hyphen_values = true
    )]
    pub linear_max_iters: usize,
}

impl Default for BudgetArgs {
    fn default() -> Self {
        BudgetArgs {
            solve_time_limit: solvers::DEFAULT_TIME_LIMIT,
            newton_max_iters: EvalOptions::default().max_iters,
            linear_max_iters: SolverOptions::default().max_iters,
        }
    }
}

impl BudgetArgs {
    /// `opts` with these limits.
    pub fn apply(&self, opts: &mut EvalOptions) {
        opts.max_iters = self.newton_max_iters;
        opts.linear.max_iters = self.linear_max_iters;
        opts.linear.time_limit = self.solve_time_limit;
    }
}

/// The budget of a DFA construction (`ltl::BuildOptions`): of `ltl-irl dfa`, and of the
/// formula of a task (checked when it is read, and every product built on it).
#[derive(clap::Args, Debug, Clone)]
pub struct DfaBudgetArgs {
    /// Budget: most states of the unminimised automaton; the construction stops with
    /// exit code 1 when it finds one more, before computing its transitions. At least 1.
    #[arg(
        long,
        value_name = "N",
        default_value_t = ltl::BuildOptions::default().max_states,
        value_parser = parse_limit,
        allow_hyphen_values = true
    )]
    pub max_states: usize,
    /// Budget: most entries (4 bytes each) of the transition table over a task model's
    /// label sets (states × letters) and of the construction's decision-diagram nodes
    /// (over all 2^APs letters no table is made); checked before the memory is spent
    /// (exit code 1). The default is 512 MiB. At least 1.
    #[arg(
        long,
        value_name = "N",
        default_value_t = ltl::BuildOptions::default().max_table_entries,
        value_parser = parse_limit,
        allow_hyphen_values = true
    )]
    pub max_table_entries: usize,
}

impl DfaBudgetArgs {
    /// The construction's options with this budget.
    pub fn options(&self) -> ltl::BuildOptions {
        ltl::BuildOptions {
            max_states: self.max_states,
            max_table_entries: self.max_table_entries,
            ..ltl::BuildOptions::default()
        }
    }
}

/// A positive number of seconds, or `inf`.
fn parse_time_limit(s: &str) -> Result<f64, String> {
    let limit: f64 = s.trim().parse().map_err(|_| format!("`{s}` is not a number of seconds"))?;
    solvers::check_time_limit(limit)?;
    Ok(limit)
}

/// An iteration limit or a budget: a whole number ≥ 1 (0 would allow nothing, and an
/// iteration limit of 0 sends a solve to its slow fallbacks at once).
pub(crate) fn parse_limit(s: &str) -> Result<usize, String> {
    match s.trim().parse::<usize>() {
        Ok(0) => Err("0 allows nothing; use a whole number ≥ 1".into()),
        Ok(n) => Ok(n),
        Err(_) => Err(format!("`{}` is not a whole number ≥ 1", s.trim())),
    }
}

/// A tolerance or precision in (0, 1): finite, above 0 and below 1.
pub(crate) fn parse_fraction(s: &str) -> Result<f64, String> {
    let x: f64 = s.trim().parse().map_err(|_| format!("`{}` is not a number", s.trim()))?;
    if x > 0.0 && x < 1.0 {
        Ok(x)
    } else {
        Err(format!("{} is not in (0, 1); use e.g. 1e-9", mdp::Short(x)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn limits_are_whole_numbers_from_one_and_fractions_lie_in_zero_one() {
        for (text, ok) in [("1", Some(1)), ("500", Some(500)), (" 7 ", Some(7))] {
            assert_eq!(parse_limit(text).ok(), ok, "{text}");
        }
        for (text, why) in [
            ("0", "0 allows nothing; use a whole number ≥ 1"),
            ("-1", "`-1` is not a whole number ≥ 1"),
            ("1.5", "`1.5` is not a whole number ≥ 1"),
            ("many", "`many` is not a whole number ≥ 1"),
        ] {
            assert_eq!(parse_limit(text).unwrap_err(), why, "{text}");
        }
        assert_eq!(parse_fraction("1e-9"), Ok(1e-9));
        for (text, why) in [
            ("0", "0 is not in (0, 1); use e.g. 1e-9"),
            ("1", "1 is not in (0, 1); use e.g. 1e-9"),
            ("-1e300", "-1e300 is not in (0, 1); use e.g. 1e-9"),
            ("NaN", "NaN is not in (0, 1); use e.g. 1e-9"),
            ("inf", "inf is not in (0, 1); use e.g. 1e-9"),
            ("x", "`x` is not a number"),
        ] {
            assert_eq!(parse_fraction(text).unwrap_err(), why, "{text}");
        }
    }
}
