//! `cargo xtask bench-solvers [--sizes 10,50,…] [--write]`: seconds and peak memory of the
//! solvers on the paper's task (row `paper`) and on generated N×N grid tasks
//! (`mdp::GridTaskGen`, product with the paper's formula, k = 5 features, a fixed θ),
//! printed as a markdown table with the targets checked and, with `--write`,
//! committed to `docs/results/bench-solvers.md`.
//!
//! Every size runs in a child process (this binary re-invoked with the hidden `--one N`),
//! so the peak resident memory (VmHWM of /proc/self/status) of one size is not that of an
//! earlier, larger one. Inside the child the peak is reset before each phase (writing `5`
//! to /proc/self/clear_refs), so each phase's column is the peak of the process while
//! that phase ran: the task and product it needs included.
//!
//! The solvers use two threads (rayon's global pool) where the work is large
//! (`SolverOptions::parallel_min_states`): for the independent blocks of a level of the
//! condensation in every phase, and for ȳ beside its adjoint in (c) and (d).
//!
//! Phases, each timed as the fastest of a few repetitions after a first (setup) call:
//! * (a) Q of Eq. (3) and dQ/dθ (Eq. 7 by default; `--gradient exact` for the exact one);
//! * (b) ȳ of Eq. (5) and dȳ/dθ of Eq. (9) (π and dQ/dθ given), and ȳ alone;
//! * (c) one objective-and-gradient evaluation, every Q solve from V = 0 (cold): Q, ȳ and
//!   the adjoint gradient (same mode; `Assembly::Adjoint`: ȳ on one
//!   thread beside its adjoint ψ and the adjoint φ of Q trailing ψ level by level on the
//!   other, and again on one thread in the next column; `--no-trail`: φ after both) of
//!   J = −Σ_{(s̄,a)∈D} log π(s̄,a) − μ Σ_{s̄∈S̄_I} ȳ(s̄) (a J_mle-like term over a fixed
//!   pseudo-random set D of pairs, and the paper's g = sum, μ = 0.01);
//! * (d) the same evaluation as an optimiser makes it: each Q solve warm-started from the
//!   last (`EvalOptions::warm_start`, the default), θ moving by 0.01 in every component
//!   between calls (a gradient step of 0.01 with gradient entries of order 1);
//! * (c) and (d) again under the maximum causal entropy model (not the paper's;
//!   `Evaluator::with_policy_model(PolicyModel::MaxEnt)`, V = log Σ exp Q), each on a
//!   fresh evaluator, in the same process as the paper model's (c) and (d), for their
//!   ratio (`--no-maxent` skips them).
//!
//! The baseline column is one plain sparse product z ← P_π x over the transient states of
//! the ȳ system (the same chain), so the other columns can be read as multiples of it.

//!
//! Files: this one (flags, the rows, the parent that runs one child per size and phase),
//! `setup.rs` (the grids, their features and D, the timer), `objective.rs` (the J of (c)
//! and (d) and its gradient), `phases.rs` (what a child measures), `storm.rs` (Storm beside
//! the ȳ query) and `report.rs` (the tables, the targets and the document).

mod objective;
mod phases;
mod report;
mod setup;
mod storm;

use anyhow::{Context, bail};
use report::{
    document, fmt_s, maxent_table, mib, query_table, table, targets, theta_flag, work_table,
};
use solvers::{EvalOptions, GradientMode};
use std::path::PathBuf;

/// Arguments of `bench-solvers`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Grid sizes N.
    #[arg(long, value_delimiter = ',', default_values_t = vec![10, 50, 100, 200, 300])]
    pub sizes: Vec<usize>,
    /// Also write docs/results/bench-solvers.md.
    #[arg(long)]
    pub write: bool,
    /// Run one size in this process and print its row as JSON (used by the parent).
    #[arg(long, hide = true)]
    pub one: Option<usize>,
    /// With `--one`: which measurement the child makes (each in its own process, so that
    /// its peak memory is its own).
    #[arg(long, hide = true, value_enum, default_value_t = Phase::Main)]
    pub phase: Phase,
    /// The Python interpreter with stormpy for the Storm column (`pip install
    /// stormpy==2.0.0`); without stormpy the column says so.
    #[arg(long, default_value = "python3")]
    pub python: String,
    /// Skip Storm even where stormpy is installed.
    #[arg(long)]
    pub no_storm: bool,
    /// Only the one-off ȳ query and one full evaluation per size, each in its own
    /// process, with their peaks: what fits in memory, for sizes where the whole table
    /// would take long (`--write` writes docs/results/bench-scale.md).
    #[arg(long)]
    pub peaks_only: bool,
    /// With `--peaks-only`: the full evaluation's child runs this many times per size,
    /// each timing its own mat-vec beside its evaluations, and the table gives the median
    /// and every run (this shared machine's speed moves by up to 2× within an hour).
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..=20))]
    pub runs: u32,
    /// Which derivative: `paper` (Eq. 7, nonnegative weights) or `exact` (signed weights w).
    #[arg(long, value_enum, default_value_t = Gradient::Paper)]
    pub gradient: Gradient,
    /// The θ of the evaluations, five comma-separated weights (time, accept, red, rand1,
    /// rand2). The Q solve's cost depends much on it: see docs/results/bench-solvers.md.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true, default_values_t = THETA.to_vec())]
    pub theta: Vec<f64>,
    /// Switch off the Q solve's nonlinear elimination (`EvalOptions::eliminate`), to
    /// compare against it in one build.
    #[arg(long)]
    pub no_eliminate: bool,
    /// Let a block's Newton step with a loose forcing term take more than one GMRES cycle
    /// (`EvalOptions::newton_one_cycle` off), to compare against it in one build.
    #[arg(long)]
    pub no_one_cycle: bool,
    /// In (c) and (d), solve the adjoint φ of Q after ȳ and ψ
    /// (`Assembly::AdjointSideBySide`) instead of trailing ψ level by level
    /// (`Assembly::Adjoint`), to compare in one build.
    #[arg(long)]
    pub no_trail: bool,
    /// Precondition the undiscounted systems (ȳ, dȳ/dθ, ψ) by ILU(0) instead of ILU(1)
    /// (`SolverOptions::ilu_fill_undiscounted` = 0), to compare in one build.
    #[arg(long)]
    pub no_ilu_fill: bool,
    /// Make the ILU of the discounted systems' iterative blocks (Q, dQ/dθ, φ) in the
    /// blocks' own order instead of reverse Cuthill–McKee (`SolverOptions::ilu_order` =
    /// `IluOrder::Own`), to compare in one build.
    #[arg(long)]
    pub own_ilu_order: bool,
    /// The size from which the transposed ȳ blocks (ψ) try BiCGSTAB before GMRES
    /// (`SolverOptions::adjoint_bicgstab_min`, default 2¹⁹), to compare in one build.
    #[arg(long)]
    pub adjoint_bicgstab_min: Option<usize>,
    /// The largest iterative block that falls back to a sparse LU where its Krylov solves
    /// fail (`SolverOptions::lu_fallback_max`, default 2¹⁸), to compare in one build.
    #[arg(long)]
    pub lu_fallback_max: Option<usize>,
    /// Skip (c) and (d) under the maximum causal entropy policy model (measured by
    /// default beside the paper model's, in the same child).
    #[arg(long)]
    pub no_maxent: bool,
}

/// What a child process measures.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// Phases (a)–(d) and the baseline, one evaluator built once.
    Main,
    /// (c) alone, in a process with the product, the features and one evaluator, nothing
    /// else: its peak, then its seconds beside the mat-vec baseline (`--peaks-only`).
    Full,
    /// The peak of (c) alone, as in [`Phase::Full`], without the seconds: the main
    /// table's (c) peak column.
    Peak,
    /// ȳ under the uniform policy as a one-off query (`ltl-irl evaluate --policy uniform`):
    /// the product, then only the ȳ system (`solvers::YBarSolver`), solved once.
    Query,
}

impl Phase {
    fn flag(self) -> &'static str {
        match self {
            Phase::Main => "main",
            Phase::Full => "full",
            Phase::Peak => "peak",
            Phase::Query => "query",
        }
    }
}

/// What the measured evaluation switches off, from the flags.
#[derive(Clone, Copy)]
struct Variant {
    eliminate: bool,
    one_cycle: bool,
    trail: bool,
    ilu_fill: bool,
    rcm: bool,
    adjoint_bicgstab_min: Option<usize>,
    lu_fallback_max: Option<usize>,
}

impl Variant {
    fn of(args: &Args) -> Self {
        Self {
            eliminate: !args.no_eliminate,
            one_cycle: !args.no_one_cycle,
            trail: !args.no_trail,
            ilu_fill: !args.no_ilu_fill,
            rcm: !args.own_ilu_order,
            adjoint_bicgstab_min: args.adjoint_bicgstab_min,
            lu_fallback_max: args.lu_fallback_max,
        }
    }

    /// The flags that give this variant.
    fn flags(self) -> Vec<String> {
        let mut f = Vec::new();
        if !self.eliminate {
            f.push("--no-eliminate".to_string());
        }
        if !self.one_cycle {
            f.push("--no-one-cycle".to_string());
        }
        if !self.trail {
            f.push("--no-trail".to_string());
        }
        if !self.ilu_fill {
            f.push("--no-ilu-fill".to_string());
        }
        if !self.rcm {
            f.push("--own-ilu-order".to_string());
        }
        if let Some(n) = self.adjoint_bicgstab_min {
            f.push(format!("--adjoint-bicgstab-min={n}"));
        }
        if let Some(n) = self.lu_fallback_max {
            f.push(format!("--lu-fallback-max={n}"));
        }
        f
    }

    /// The evaluator's options for this variant (`warm_start` as given).
    fn options(self, warm_start: bool) -> EvalOptions {
        let mut opts = EvalOptions {
            warm_start,
            eliminate: self.eliminate,
            newton_one_cycle: self.one_cycle,
            ..Default::default()
        };
        if !self.ilu_fill {
            opts.linear.ilu_fill_undiscounted = 0;
        }
        if !self.rcm {
            opts.linear.ilu_order = solvers::IluOrder::Own;
        }
        if let Some(n) = self.adjoint_bicgstab_min {
            opts.linear.adjoint_bicgstab_min = n;
        }
        if let Some(n) = self.lu_fallback_max {
            opts.linear.lu_fallback_max = n;
        }
        opts
    }
}

/// The derivative the benchmark differentiates with.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Gradient {
    /// Paper Eq. (7).
    Paper,
    /// The exact derivative of the fixed point.
    Exact,
}

impl Gradient {
    fn mode(self) -> GradientMode {
        match self {
            Gradient::Paper => GradientMode::Paper,
            Gradient::Exact => GradientMode::Exact,
        }
    }

    fn flag(self) -> &'static str {
        match self {
            Gradient::Paper => "paper",
            Gradient::Exact => "exact",
        }
    }
}

/// Seed of the generated grids.
const SEED: u64 = 1;
/// Fraction of red cells.
const OBSTACLES: f64 = 0.1;
/// Discount.
const GAMMA: f64 = 0.9;
/// Weight of the satisfaction term.
const MU: f64 = 0.01;
/// The default θ.
const THETA: [f64; 5] = [2.0, 1.0, 0.5, 1.5, 0.3];

/// The measured row of one size.
#[derive(serde::Serialize, serde::Deserialize, Debug)]
struct Row {
    n: usize,
    states: usize,
    transitions: usize,
    transient: usize,
    largest_block: usize,
    build_s: f64,
    setup_s: f64,
    q_s: f64,
    q_mem: f64,
    y_only_s: f64,
    y_s: f64,
    y_mem: f64,
    full_s: f64,
    #[serde(default)]
    full_seq_s: f64,
    full_mem: f64,
    #[serde(default)]
    warm_s: f64,
    matvec_s: f64,
    q_iterations: usize,
    /// Nonlinear eliminations of that Q solve.
    q_eliminations: usize,
    /// The one-off ȳ query under the uniform policy ([`Phase::Query`]).
    #[serde(default)]
    query: Option<Query>,
    /// Storm on the same chain, where stormpy is installed.
    #[serde(default)]
    storm: Option<Storm>,
    /// (c) and (d) under the maximum causal entropy model, unless `--no-maxent`.
    #[serde(default)]
    maxent: Option<ModelTimes>,
    /// The products and ILU applications of one cold (c) and one warm (d) evaluation, by
    /// the systems' counts (`phases::warm_counts` for the warm one).
    #[serde(default)]
    cold_work: Option<Work>,
    #[serde(default)]
    warm_work: Option<Work>,
}

impl Row {
    /// The row's name in the tables: the paper's task (n = 0) or its grid size.
    fn name(&self) -> String {
        if self.n == 0 { "paper".to_string() } else { self.n.to_string() }
    }
}

/// What one evaluation's iterative block solves did, from the systems' counts
/// ([`solvers::SystemStats::product_rows`], `precondition_rows`, `iterations`): the
/// products with the blocks' A or Aᵀ and the ILU applications (a pair of triangular
/// sweeps each) of the Q system (the Q solve's (quasi-)Newton steps and φ) and of the ȳ
/// system (ȳ and ψ), each in products of the size of the mat-vec baseline (rows over its
/// transient states), and the Krylov iterations of both. The same on every run and
/// machine, unlike the seconds; the Bellman map, the assembly and factorisations, the
/// orthogonalisation and the direct and band blocks are not in it.
#[derive(serde::Serialize, serde::Deserialize, Debug, Clone, Copy, Default, PartialEq)]
struct Work {
    q_products: f64,
    q_preconditions: f64,
    y_products: f64,
    y_preconditions: f64,
    iterations: usize,
    /// Of the Q system's products and applications, the Q solve's quasi-Newton steps'
    /// (the others not the Newton steps' are φ's, [`Work::phi`]).
    #[serde(default)]
    quasi_newton: f64,
    /// Of the Q system's products and applications, the Q solve's Newton steps'.
    #[serde(default)]
    newton: f64,
}

impl Work {
    /// Products and ILU applications together, in mat-vecs.
    fn total(&self) -> f64 {
        self.q_products + self.q_preconditions + self.y_products + self.y_preconditions
    }

    /// The Q system's products and applications other than the Q solve's: φ's.
    fn phi(&self) -> f64 {
        self.q_products + self.q_preconditions - self.quasi_newton - self.newton
    }
}

/// (c) and (d) under one policy model, each on a fresh evaluator, and the steps of a
/// cold Q solve at θ.
#[derive(serde::Serialize, serde::Deserialize, Debug, Clone)]
struct ModelTimes {
    full_s: f64,
    warm_s: f64,
    q_iterations: usize,
}

/// The one-off ȳ query of a [`Phase::Query`] child: product, set-up and solve (each the
/// fastest of three fresh ones), the peak of the process and ȳ itself (for Storm's
/// comparison; not serialised into the table).
#[derive(serde::Serialize, serde::Deserialize, Debug, Clone)]
struct Query {
    product_s: f64,
    setup_s: f64,
    solve_s: f64,
    mem: f64,
    #[serde(default)]
    y: Vec<f64>,
}

/// Storm's ȳ of the same chain (`xtask/storm_bench.py`): loading the DRN, the model
/// check, the peak of its process, that process's size before the model, and the largest
/// difference from our ȳ over the states.
#[derive(serde::Serialize, serde::Deserialize, Debug, Clone)]
struct Storm {
    build_s: f64,
    check_s: f64,
    mem: f64,
    base_mem: f64,
    max_diff: f64,
}

/// Run `bench-solvers`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let theta: [f64; 5] = args.theta.as_slice().try_into().map_err(|_| {
        anyhow::anyhow!(
            "--theta needs 5 weights (time, accept, red, rand1, rand2), got {}",
            args.theta.len()
        )
    })?;
    if let Some(bad) = theta.iter().find(|t| !t.is_finite()) {
        bail!("--theta: {bad} is not a finite number");
    }
    let theta_flag = theta_flag(theta);
    if let Some(n) = args.one {
        let (mode, variant) = (args.gradient.mode(), Variant::of(&args));
        let json = match args.phase {
            Phase::Main => {
                serde_json::to_string(&phases::one(n, mode, theta, variant, !args.no_maxent)?)?
            }
            Phase::Full => {
                let (peak, timed) = phases::full_timed(n, mode, theta, variant)?;
                let phases::Timed { full_s, matvec_s, work } = timed;
                serde_json::to_string(&(full_s, peak, matvec_s, work))?
            }
            Phase::Peak => serde_json::to_string(&phases::full_peak(n, mode, theta, variant)?)?,
            Phase::Query => serde_json::to_string(&phases::query(n)?)?,
        };
        println!("{json}");
        return Ok(());
    }
    let exe = std::env::current_exe().context("finding the xtask binary")?;
    let child = |n: usize, phase: Phase| -> anyhow::Result<String> {
        let out = std::process::Command::new(&exe)
            .args(["bench-solvers", "--one", &n.to_string(), "--gradient", args.gradient.flag()])
            .args(["--phase", phase.flag(), "--theta", &theta_flag])
            .args(Variant::of(&args).flags())
            .args(args.no_maxent.then_some("--no-maxent"))
            .output()
            .with_context(|| format!("running {} for N = {n}", exe.display()))?;
        if !out.status.success() {
            bail!("N = {n} ({phase:?}) failed: {}", String::from_utf8_lossy(&out.stderr));
        }
        let text = String::from_utf8_lossy(&out.stdout);
        Ok(text.lines().last().unwrap_or_default().to_string())
    };
    if args.peaks_only {
        return peaks_only(&args, child);
    }
    let storm = if args.no_storm {
        Err("skipped (--no-storm)".into())
    } else {
        storm::storm_version(&args.python)
    };
    match &storm {
        Ok(v) => eprintln!("bench-solvers: Storm: stormpy {v} ({})", args.python),
        Err(why) => eprintln!("bench-solvers: Storm not run: {why}"),
    }
    let mut rows = Vec::new();
    // 0 stands for the paper's task (fixtures/paper/task.ron).
    for &n in std::iter::once(&0).chain(&args.sizes) {
        eprintln!("bench-solvers: N = {n}");
        let line = child(n, Phase::Main)?;
        let mut row: Row = serde_json::from_str(&line)
            .with_context(|| format!("reading the row of N = {n}: {line:?}"))?;
        eprintln!(
            "bench-solvers: N = {n}: a cold Q solve takes {} steps ({} nonlinear eliminations)",
            row.q_iterations, row.q_eliminations
        );
        let line = child(n, Phase::Peak)?;
        row.full_mem = serde_json::from_str(&line)
            .with_context(|| format!("reading the (c) peak of N = {n}: {line:?}"))?;
        let line = child(n, Phase::Query)?;
        let mut q: Query = serde_json::from_str(&line)
            .with_context(|| format!("reading the ȳ query of N = {n}: {line:?}"))?;
        if storm.is_ok() && n > 0 {
            eprintln!("bench-solvers: N = {n}: Storm");
            row.storm = Some(storm::run_storm(&args.python, n, &q.y)?);
        }
        q.y = Vec::new();
        row.query = Some(q);
        rows.push(row);
    }
    let storm_line = match &storm {
        Ok(v) => format!(
            "Storm: stormpy {v} from PyPI, run by `{} xtask/storm_bench.py` on the DRN of the uniform policy's chain (written by `mdp::drn::InducedChain::write_drn`, as `ltl-irl export-drn --policy uniform` writes it); its default settings (sparse engine, default equation solver), `P=? [F \"accept\"]`.\n",
            args.python
        ),
        Err(why) => format!("Storm was not run: {why}.\n"),
    };
    let table = table(&rows)
        + "\n"
        + &work_table(&rows)
        + &maxent_table(&rows)
        + &query_table(&rows)
        + "\n"
        + &storm_line
        + &targets(&rows);
    print!("{table}");
    if args.write {
        let sizes: Vec<String> = args.sizes.iter().map(|n| n.to_string()).collect();
        let mut flags = Variant::of(&args).flags();
        if args.no_maxent {
            flags.push("--no-maxent".to_string());
        }
        let doc = document(&table, &sizes.join(","), args.gradient, theta, &flags);
        let path: PathBuf = crate::workspace_root().join("docs/results/bench-solvers.md");
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        }
        crate::ensure_file_contents(&path, &doc, crate::Ensure::Write, "bench-solvers --write")?;
    }
    Ok(())
}

/// `--peaks-only`: per size, the one-off ȳ query and one full evaluation, each in its own
/// child process, with the peaks per product state.
fn peaks_only(
    args: &Args,
    child: impl Fn(usize, Phase) -> anyhow::Result<String>,
) -> anyhow::Result<()> {
    use std::fmt::Write;
    let mut t = String::from(
        "| N | product states | ȳ query: product + set-up + solve | ȳ query peak | bytes / state | full J + ∇J, median | each run (mat-vecs) | mat-vec P_π x, median | by count (passes) | full peak, highest | bytes / state |\n|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    let mut full = Vec::new();
    for &n in &args.sizes {
        eprintln!("bench-solvers: N = {n} (peaks only)");
        let line = child(n, Phase::Query)?;
        let q: Query = serde_json::from_str(&line)
            .with_context(|| format!("reading the ȳ query of N = {n}"))?;
        let states = q.y.len();
        let mut runs = Vec::new();
        for r in 0..args.runs {
            eprintln!("bench-solvers: N = {n}, full evaluation, run {} of {}", r + 1, args.runs);
            let line = child(n, Phase::Full)?;
            let (full_s, full_mem, matvec_s, work): (f64, f64, f64, Work) =
                serde_json::from_str(&line)
                    .with_context(|| format!("reading the (c) peak of N = {n}"))?;
            runs.push(report::FullRun { full_s, full_mem, matvec_s, work });
        }
        let row = report::ScaleRow::new(n, states, runs);
        let per = |b: f64| format!("{:.0}", b / states as f64);
        let _ = writeln!(
            t,
            "| {n} | {states} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            fmt_s(q.product_s + q.setup_s + q.solve_s),
            mib(q.mem),
            per(q.mem),
            report::with_multiple(row.full_s, row.multiple),
            row.each_run(),
            fmt_s(row.matvec_s),
            row.by_count(),
            mib(row.full_mem),
            per(row.full_mem),
        );
        full.push(row);
    }
    t += &report::scale_targets(&full);
    print!("{t}");
    if args.write {
        let sizes: Vec<String> = args.sizes.iter().map(|n| n.to_string()).collect();
        let doc = format!(
            "# How large a task fits\n\n\
             Produced by `cargo xtask bench-solvers --peaks-only --sizes {} --runs {} \
             --write` (release build, on the project's 2-core machine). Grids from `GridTaskGen {{ seed: {SEED}, \
             obstacle_fraction: {OBSTACLES} }}` with the paper's φ_cs, as in \
             [bench-solvers.md](bench-solvers.md). Each measurement runs in child processes of \
             its own, with their peak resident memory: the ȳ query under the uniform policy \
             as `ltl-irl evaluate --policy uniform` computes it (product, then only the ȳ \
             system; one process, the fastest of three), and one full evaluation of J and ∇J \
             as an optimiser makes it (γ = {GAMMA}, k = 5 features, from a cold Q start, with \
             the product and the features it needs; in each process the peak over a first \
             evaluation and a second, then the faster of two more), in {} processes one after \
             the other. The table gives the median of their seconds and each run's seconds \
             with, in brackets, its multiple of one sparse mat-vec P_π x over the transient \
             states of the same chain, timed in the same process just before and just after \
             each of the two timed evaluations (the faster of the two timings beside the \
             faster evaluation), the median of those multiples, and the highest of their \
             peaks. The seconds of this shared machine move by up to 2× within an hour; a \
             multiple compares an evaluation with the mat-vec of the same minute, but the two \
             need not slow alike (the evaluation runs on two threads, the mat-vec on one). The \
             largest grid the tool accepts is 1024×1024 (`mdp::limits::MAX_STATES`, 2^20 \
             cells).\n\n{t}",
            sizes.join(","),
            args.runs,
            args.runs,
        );
        let path = crate::workspace_root().join("docs/results/bench-scale.md");
        crate::ensure_file_contents(
            &path,
            &doc,
            crate::Ensure::Write,
            "bench-solvers --peaks-only --write",
        )?;
    }
    Ok(())
}
