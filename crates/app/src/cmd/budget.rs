//! The budget flags of every command that solves (`learn`, `objective`, `evaluate`,
//! `export-drn`): the time limit of one solve and the iteration limits of the Q fixed
//! point and of the iterative linear solves. A solve that exceeds one stops with an error
//! naming it, its residual and the flag (exit 1).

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
    /// sweeps get 100 times as many.
    #[arg(long, value_name = "N", default_value_t = EvalOptions::default().max_iters)]
    pub newton_max_iters: usize,
    /// Iterations allowed to one Krylov (or Jacobi) solve of a block of a linear system.
    #[arg(long, value_name = "N", default_value_t = SolverOptions::default().max_iters)]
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

/// A positive number of seconds, or `inf`.
fn parse_time_limit(s: &str) -> Result<f64, String> {
    let limit: f64 = s.trim().parse().map_err(|_| format!("`{s}` is not a number of seconds"))?;
    solvers::check_time_limit(limit)?;
    Ok(limit)
}
