//! `cargo xtask bench-solvers [--sizes 10,50,…] [--write]`: seconds and peak memory of the
//! solvers on the paper's task (row `paper`) and on generated N×N grid tasks
//! (`mdp::GridTaskGen`, product with the paper's formula, k = 5 features, a fixed θ),
//! printed as a markdown table with the issue's targets checked and, with `--write`,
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
//!   between calls (a gradient step of 0.01 with gradient entries of order 1).
//!
//! The baseline column is one plain sparse product z ← P_π x over the transient states of
//! the ȳ system (the same chain), so the other columns can be read as multiples of it.

use anyhow::{Context, bail};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use solvers::{EvalOptions, Evaluator, Features, GradientMode};
use std::path::PathBuf;
use std::time::Instant;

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
    /// In (c) and (d), solve the adjoint φ of Q after ȳ and ψ
    /// (`Assembly::AdjointSideBySide`) instead of trailing
    /// ψ level by level (`Assembly::Adjoint`), to compare in one build.
    #[arg(long)]
    pub no_trail: bool,
    /// Precondition the undiscounted systems (ȳ, dȳ/dθ, ψ) by ILU(0) instead of ILU(1)
    /// (`SolverOptions::ilu_fill_undiscounted` = 0), to compare in one build.
    #[arg(long)]
    pub no_ilu_fill: bool,
}

/// What a child process measures.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// Phases (a)–(d) and the baseline, one evaluator built once.
    Main,
    /// The peak of (c) alone: the product, the features and one evaluator, nothing else.
    Full,
    /// ȳ under the uniform policy as a one-off query (`ltl-irl evaluate --policy uniform`):
    /// the product, then only the ȳ system (`solvers::YBarSolver`), solved once.
    Query,
}

impl Phase {
    fn flag(self) -> &'static str {
        match self {
            Phase::Main => "main",
            Phase::Full => "full",
            Phase::Query => "query",
        }
    }
}

/// What the measured evaluation switches off, from the flags.
#[derive(Clone, Copy)]
struct Variant {
    eliminate: bool,
    trail: bool,
    ilu_fill: bool,
}

impl Variant {
    fn of(args: &Args) -> Self {
        Self { eliminate: !args.no_eliminate, trail: !args.no_trail, ilu_fill: !args.no_ilu_fill }
    }

    /// The flags that give this variant.
    fn flags(self) -> Vec<&'static str> {
        let mut f = Vec::new();
        if !self.eliminate {
            f.push("--no-eliminate");
        }
        if !self.trail {
            f.push("--no-trail");
        }
        if !self.ilu_fill {
            f.push("--no-ilu-fill");
        }
        f
    }

    /// The evaluator's options for this variant (`warm_start` as given).
    fn options(self, warm_start: bool) -> EvalOptions {
        let mut opts = EvalOptions { warm_start, eliminate: self.eliminate, ..Default::default() };
        if !self.ilu_fill {
            opts.linear.ilu_fill_undiscounted = 0;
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
            Phase::Main => serde_json::to_string(&one(n, mode, theta, variant)?)?,
            Phase::Full => serde_json::to_string(&full_peak(n, mode, theta, variant)?)?,
            Phase::Query => serde_json::to_string(&query(n)?)?,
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
        storm_version(&args.python)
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
        let line = child(n, Phase::Full)?;
        (_, row.full_mem) = serde_json::from_str::<(f64, f64)>(&line)
            .with_context(|| format!("reading the (c) peak of N = {n}: {line:?}"))?;
        let line = child(n, Phase::Query)?;
        let mut q: Query = serde_json::from_str(&line)
            .with_context(|| format!("reading the ȳ query of N = {n}: {line:?}"))?;
        if storm.is_ok() && n > 0 {
            eprintln!("bench-solvers: N = {n}: Storm");
            row.storm = Some(run_storm(&args.python, n, &q.y)?);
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
    let table = table(&rows) + "\n" + &query_table(&rows) + "\n" + &storm_line + &targets(&rows);
    print!("{table}");
    if args.write {
        let sizes: Vec<String> = args.sizes.iter().map(|n| n.to_string()).collect();
        let doc = document(&table, &sizes.join(","), args.gradient, theta, Variant::of(&args));
        let path: PathBuf = crate::workspace_root().join("docs/results/bench-solvers.md");
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        }
        crate::ensure_file_contents(&path, &doc, crate::Ensure::Write, "bench-solvers --write")?;
    }
    Ok(())
}

fn table(rows: &[Row]) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "| N | product states | transitions | largest ȳ block | (a) Q + dQ/dθ | (b) ȳ + dȳ/dθ | ȳ alone | (c) full J + ∇J | (c) on one thread | (d) full, warm start | mat-vec P_π x | (a) peak | (b) peak | (c) peak |"
    );
    let _ = writeln!(s, "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for r in rows {
        let name = if r.n == 0 { "paper".to_string() } else { r.n.to_string() };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            name,
            r.states,
            r.transitions,
            r.largest_block,
            secs(r.q_s, r.matvec_s),
            secs(r.y_s, r.matvec_s),
            secs(r.y_only_s, r.matvec_s),
            secs(r.full_s, r.matvec_s),
            secs(r.full_seq_s, r.matvec_s),
            secs(r.warm_s, r.matvec_s),
            fmt_s(r.matvec_s),
            mib(r.q_mem),
            mib(r.y_mem),
            mib(r.full_mem),
        );
    }
    s
}

/// Issue 4's targets, checked against the rows: at the largest N, ȳ alone under 3.4 s,
/// the full evaluation under 4 s, peak memory under 2 GB; on the paper's task one full
/// evaluation well under a millisecond.
fn targets(rows: &[Row]) -> String {
    let verdict = |ok: bool| if ok { "met" } else { "not met" };
    let mut s = String::from("\nIssue 4 targets:\n\n");
    // The grid targets are the issue's at N = 300; a run without it checks none.
    if !rows.iter().any(|r| r.n == 300) {
        s += "* N = 300 (the size the grid targets are set for) was not run.\n";
    }
    if let Some(r) = rows.iter().find(|r| r.n == 300) {
        let peak = r.q_mem.max(r.y_mem).max(r.full_mem);
        s += &format!(
            "* N = {}: ȳ alone {} (< 3.4 s: {}); full evaluation {} from a cold start (< 4 s: {}; {} on one thread), {} warm-started as in an optimiser (< 4 s: {}); peak {} (< 2 GB: {}).\n",
            r.n,
            fmt_s(r.y_only_s),
            verdict(r.y_only_s < 3.4),
            fmt_s(r.full_s),
            verdict(r.full_s < 4.0),
            fmt_s(r.full_seq_s),
            fmt_s(r.warm_s),
            verdict(r.warm_s < 4.0),
            mib(peak),
            verdict(peak < 2e9),
        );
    }
    if let Some(r) = rows.iter().find(|r| r.n == 0) {
        s += &format!(
            "* paper's task ({} product states): full evaluation {} from a cold start (< 1 ms: {}), {} warm-started (< 1 ms: {}).\n",
            r.states,
            fmt_s(r.full_s),
            verdict(r.full_s < 1e-3),
            fmt_s(r.warm_s),
            verdict(r.warm_s < 1e-3)
        );
    }
    s += "\nIssue 21 targets:\n\n";
    for n in [200, 300] {
        let Some(r) = rows.iter().find(|r| r.n == n) else {
            s += &format!("* N = {n} was not run.\n");
            continue;
        };
        let Some(q) = &r.query else { continue };
        let ours = q.setup_s + q.solve_s;
        s += &format!(
            "* N = {n}: one-off ȳ set-up {} against solve {} (set-up ≤ solve: {});",
            fmt_s(q.setup_s),
            fmt_s(q.solve_s),
            verdict(q.setup_s <= q.solve_s)
        );
        match &r.storm {
            Some(st) => {
                s += &format!(
                    " set-up + solve {} = {:.2} × Storm's check {} (≤ 0.5: {}); {:.0} bytes per state against Storm's {:.0} (< 2×: {}).\n",
                    fmt_s(ours),
                    ours / st.check_s,
                    fmt_s(st.check_s),
                    verdict(ours <= 0.5 * st.check_s),
                    q.mem / r.states as f64,
                    st.mem / r.states as f64,
                    verdict(q.mem < 2.0 * st.mem),
                );
            }
            None => s += " Storm was not run, so the comparisons with it are not checked.\n",
        }
    }
    match rows.iter().find(|r| r.n == 300) {
        Some(r) => {
            s += &format!(
                "* N = 300: full evaluation (c) peak {} (< 600 MiB: {}).\n",
                mib(r.full_mem),
                verdict(r.full_mem < 600.0 * 1024.0 * 1024.0)
            )
        }
        None => s += "* N = 300 was not run: the full evaluation's peak is not checked.\n",
    }
    match rows.iter().find(|r| r.n == 500) {
        Some(r) => {
            let q = r.query.as_ref();
            s += &format!(
                "* N = 500 ({} product states): ȳ alone {} (set-up + solve, peak {}), full evaluation {} cold and {} warm (peak {}).\n",
                r.states,
                q.map_or("–".into(), |q| fmt_s(q.setup_s + q.solve_s)),
                q.map_or("–".into(), |q| mib(q.mem)),
                fmt_s(r.full_s),
                fmt_s(r.warm_s),
                mib(r.full_mem),
            )
        }
        None => {
            s += "* N = 500 is not in this table: its ȳ query and one full evaluation, with their peaks, are in [bench-scale.md](bench-scale.md) (`--peaks-only`).\n"
        }
    }
    s
}

/// `--peaks-only`: per size, the one-off ȳ query and one full evaluation, each in its own
/// child process, with the peaks per product state.
fn peaks_only(
    args: &Args,
    child: impl Fn(usize, Phase) -> anyhow::Result<String>,
) -> anyhow::Result<()> {
    use std::fmt::Write;
    let mut t = String::from(
        "| N | product states | ȳ query: product + set-up + solve | ȳ query peak | bytes / state | full J + ∇J | full peak | bytes / state |\n|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for &n in &args.sizes {
        eprintln!("bench-solvers: N = {n} (peaks only)");
        let line = child(n, Phase::Query)?;
        let q: Query = serde_json::from_str(&line)
            .with_context(|| format!("reading the ȳ query of N = {n}"))?;
        let states = q.y.len();
        let line = child(n, Phase::Full)?;
        let (full_s, full_mem): (f64, f64) = serde_json::from_str(&line)
            .with_context(|| format!("reading the (c) peak of N = {n}"))?;
        let per = |b: f64| format!("{:.0}", b / states as f64);
        let _ = writeln!(
            t,
            "| {n} | {states} | {} | {} | {} | {} | {} | {} |",
            fmt_s(q.product_s + q.setup_s + q.solve_s),
            mib(q.mem),
            per(q.mem),
            fmt_s(full_s),
            mib(full_mem),
            per(full_mem),
        );
    }
    print!("{t}");
    if args.write {
        let sizes: Vec<String> = args.sizes.iter().map(|n| n.to_string()).collect();
        let doc = format!(
            "# How large a task fits\n\n\
             Produced by `cargo xtask bench-solvers --peaks-only --sizes {} --write` (release \
             build, on the project's 2-core machine). Grids from `GridTaskGen {{ seed: {SEED}, \
             obstacle_fraction: {OBSTACLES} }}` with the paper's φ_cs, as in \
             [bench-solvers.md](bench-solvers.md). Each column pair is one child process and \
             its peak resident memory: the ȳ query under the uniform policy as `ltl-irl \
             evaluate --policy uniform` computes it (product, then only the ȳ system; the \
             fastest of three), and one full evaluation of J and ∇J as an optimiser makes it \
             (γ = {GAMMA}, k = 5 features, from a cold Q start; the fastest of two after a \
             first), with the product and the features it needs. The largest grid the tool \
             accepts is 1024×1024 (`mdp::limits::MAX_STATES`, 2^20 cells).\n\n{t}",
            sizes.join(",")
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

/// The one-off query table: ȳ under the uniform policy from a task's product, as
/// `ltl-irl evaluate --policy uniform` computes it, beside Storm on the same chain.
fn query_table(rows: &[Row]) -> String {
    use std::fmt::Write;
    let mut s = String::from(
        "ȳ under the uniform policy as a one-off query (`ltl-irl evaluate --policy uniform`: only the ȳ system is built, `solvers::YBarSolver`), each phase the fastest of three fresh runs in one process; its peak is that process's (task, product and all). Storm on the same chain: loading the DRN, the model check (fastest of three), and the peak of its process, with in brackets the part above the interpreter and stormpy after import; bytes per state are whole-process peaks over product states; \"max |Δȳ|\" is the largest difference between the two ȳ over all states.\n\n",
    );
    let _ = writeln!(
        s,
        "| N | product states | product | ȳ set-up | ȳ solve | set-up + solve | peak | bytes / state | Storm load | Storm check | Storm peak | Storm bytes / state | (set-up + solve) / Storm check | max abs Δȳ |"
    );
    let _ = writeln!(s, "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for r in rows.iter().filter(|r| r.n > 0) {
        let Some(q) = &r.query else { continue };
        let ours = q.setup_s + q.solve_s;
        let per_state = |b: f64| format!("{:.0}", b / r.states as f64);
        let (load, check, peak, bps, ratio, diff) = match &r.storm {
            Some(st) => (
                fmt_s(st.build_s),
                fmt_s(st.check_s),
                format!("{} ({})", mib(st.mem), mib(st.mem - st.base_mem)),
                per_state(st.mem),
                format!("{:.2}", ours / st.check_s),
                format!("{:.1e}", st.max_diff),
            ),
            None => Default::default(),
        };
        let dash = |x: String| if x.is_empty() { "–".to_string() } else { x };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            r.n,
            r.states,
            fmt_s(q.product_s),
            fmt_s(q.setup_s),
            fmt_s(q.solve_s),
            fmt_s(ours),
            mib(q.mem),
            per_state(q.mem),
            dash(load),
            dash(check),
            dash(peak),
            dash(bps),
            dash(ratio),
            dash(diff),
        );
    }
    s
}

/// stormpy's version through `python`, or why it does not run.
fn storm_version(python: &str) -> Result<String, String> {
    let out = std::process::Command::new(python)
        .args(["-c", "import stormpy; print(stormpy.__version__)"])
        .output()
        .map_err(|e| format!("{python} does not run ({e})"))?;
    if !out.status.success() {
        return Err(format!(
            "stormpy is not installed for {python} (`pip install stormpy==2.0.0`, then `--python` the interpreter)"
        ));
    }
    Ok(String::from_utf8_lossy(&out.stdout).trim().to_string())
}

/// How long Storm may take on one size.
const STORM_LIMIT: std::time::Duration = std::time::Duration::from_secs(1200);

/// Storm on the uniform policy's chain of size `n` (written as DRN to a temporary
/// directory), against our ȳ `y` of the same states.
fn run_storm(python: &str, n: usize, y: &[f64]) -> anyhow::Result<Storm> {
    let product = bench_product(n)?;
    let pi = mdp::drn::uniform_policy(&product);
    let dir = tempfile::tempdir().context("making a temporary directory")?;
    let drn = dir.path().join("chain.drn");
    let chain = mdp::drn::InducedChain::new(&product, &pi)?;
    app::files::write_with(&drn, |out| chain.write_drn(out))?;
    drop(product);
    let out = dir.path().join("storm.json");
    let script = crate::workspace_root().join("xtask/storm_bench.py");
    let mut child = std::process::Command::new(python)
        .arg(&script)
        .arg(&drn)
        .arg("3")
        .arg(&out)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .with_context(|| format!("running {python} {}", script.display()))?;
    let t = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait()? {
            break status;
        }
        if t.elapsed() > STORM_LIMIT {
            let _ = child.kill();
            let _ = child.wait();
            bail!("Storm took over {} s on N = {n}", STORM_LIMIT.as_secs());
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    };
    if !status.success() {
        let mut err = String::new();
        if let Some(mut e) = child.stderr.take() {
            let _ = std::io::Read::read_to_string(&mut e, &mut err);
        }
        bail!("Storm failed on N = {n} ({status}): {err}");
    }
    #[derive(serde::Deserialize)]
    struct Out {
        states: usize,
        build_s: f64,
        check_s: f64,
        peak_bytes: f64,
        base_bytes: f64,
        y: Vec<f64>,
    }
    let text =
        std::fs::read_to_string(&out).with_context(|| format!("reading {}", out.display()))?;
    let o: Out = serde_json::from_str(&text).context("reading Storm's output")?;
    if o.states != y.len() {
        bail!("Storm has {} states for N = {n}, we have {}", o.states, y.len());
    }
    let max_diff = o.y.iter().zip(y).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    Ok(Storm {
        build_s: o.build_s,
        check_s: o.check_s,
        mem: o.peak_bytes,
        base_mem: o.base_bytes,
        max_diff,
    })
}

fn fmt_s(t: f64) -> String {
    if t < 1e-3 {
        format!("{:.1} µs", t * 1e6)
    } else if t < 1.0 {
        format!("{:.2} ms", t * 1e3)
    } else {
        format!("{t:.2} s")
    }
}

fn secs(t: f64, base: f64) -> String {
    format!("{} ({:.0}×)", fmt_s(t), t / base)
}

fn mib(bytes: f64) -> String {
    format!("{:.0} MiB", bytes / (1024.0 * 1024.0))
}

/// θ as the `--theta` argument spells it.
fn theta_flag(theta: [f64; 5]) -> String {
    theta.iter().map(|t| t.to_string()).collect::<Vec<_>>().join(",")
}

fn document(
    table: &str,
    sizes: &str,
    gradient: Gradient,
    theta: [f64; 5],
    variant: Variant,
) -> String {
    let flag = gradient.flag();
    let mut flags =
        if theta == THETA { String::new() } else { format!(" --theta {}", theta_flag(theta)) };
    for f in variant.flags() {
        flags += " ";
        flags += f;
    }
    format!(
        "# Solver benchmark\n\n\
         Produced by `cargo xtask bench-solvers --sizes {sizes} --gradient {flag}{flags} --write` \
         (derivatives in `{flag}` mode; release build, \
         faer sequential; the solvers share the independent large blocks of a level, and \
         in (c) and (d) ȳ and the adjoints ψ and φ (φ trailing ψ), between two threads, and the one-thread column \
         repeats (c) in a one-thread pool, the same arithmetic; on the project's 2-core \
         machine); see `xtask/src/bench_solvers.rs` \
         for what each column measures. Grids from `GridTaskGen {{ seed: {SEED}, \
         obstacle_fraction: {OBSTACLES} }}`, product with the paper's φ_cs, γ = {GAMMA}, \
         k = 5 features, θ = {theta:?}, μ = {MU}.\n\n\
         Times are the fastest of several repetitions after a first call that makes the \
         θ-independent structures; in brackets, the multiple of one sparse mat-vec \
         P_π x over the transient states of the same chain. Peaks are the process's \
         resident high-water mark while the phase ran (task and product included), one \
         process per size and phase; (c)'s in a process that holds only the product, the \
         features and one evaluator. The Q solve's cost depends much on θ (how often its \
         quasi-Newton steps stall on a block); `--theta` measures at another, `--no-eliminate` \
         without the Q solve's nonlinear elimination, `--no-trail` with φ solved after \
         ψ instead of trailing it, and `--no-ilu-fill` with ILU(0) for the undiscounted \
         systems.\n\n{table}"
    )
}

/// Fastest of `reps` runs of `f` and the peak memory while they ran; the first call is
/// made before (it may build caches) and not counted.
fn measure<T>(reps: usize, mut f: impl FnMut() -> anyhow::Result<T>) -> anyhow::Result<(f64, f64)> {
    crate::reset_peak();
    // Untimed calls for at least 0.3 s first: the first phase measured in a process (the
    // paper's Q with dQ/dθ) came out 1.2–1.3 ms in three table runs against 0.75–0.85 ms
    // alone, as if the machine took that long to come up to speed.
    let warm_up = Instant::now();
    f()?;
    while warm_up.elapsed().as_secs_f64() < 0.3 {
        f()?;
    }
    let mut best = f64::INFINITY;
    for _ in 0..reps {
        let t = Instant::now();
        std::hint::black_box(f()?);
        best = best.min(t.elapsed().as_secs_f64());
    }
    Ok((best, crate::peak_rss()))
}

/// k = 5 sparse features of a product row: −1 everywhere (time), the probability of
/// entering an accepting state, of entering a red cell (negated), and two pseudo-random
/// sparse features (uniform in [0, 1) on about a third of the rows each, drawn row by row
/// from `ChaCha8Rng::seed_from_u64(SEED)`).
pub fn bench_features(product: &mdp::Product) -> anyhow::Result<Features> {
    let pm = product.mdp();
    let mut rng = ChaCha8Rng::seed_from_u64(SEED);
    let red: Vec<bool> = (0..pm.n_states()).map(|s| pm.has_label(s, "r")).collect();
    let names = ["time", "accept", "red", "rand1", "rand2"].map(String::from).to_vec();
    let rows = (0..pm.n_rows()).map(|r| {
        let (t, p) = pm.transitions(r);
        let acc: f64 =
            t.iter().zip(p).filter(|(s, _)| product.is_accepting(**s as usize)).map(|x| x.1).sum();
        let bad: f64 = t.iter().zip(p).filter(|(s, _)| red[**s as usize]).map(|x| x.1).sum();
        let mut e = vec![(0, -1.0), (1, acc), (2, -bad)];
        for j in [3, 4] {
            if rng.random_ratio(1, 3) {
                e.push((j, rng.random::<f64>()));
            }
        }
        e
    });
    // `from_rows` takes the rows in order: the draws are the same on every run.
    Ok(Features::from_rows(names, rows)?)
}

/// The pseudo-random set D of the benchmark's J_mle-like term: about one state in 50
/// that has rows, each with one of its rows, drawn from `ChaCha8Rng` on stream 1.
fn demonstrated_rows(pm: &mdp::Mdp) -> Vec<usize> {
    let mut rng = ChaCha8Rng::seed_from_u64(SEED);
    rng.set_stream(1);
    let mut rows = Vec::new();
    for s in (0..pm.n_states()).filter(|&s| !pm.rows(s).is_empty()) {
        if rng.random_ratio(1, 50) {
            rows.push(rng.random_range(pm.rows(s)));
        }
    }
    rows
}

/// The product of size `n`: the paper's task for 0, else the generated N×N grid with the
/// paper's S_I (every cell neither red nor yellow) and φ_cs.
fn bench_product(n: usize) -> anyhow::Result<mdp::Product> {
    if n == 0 {
        let path = crate::workspace_root().join("fixtures/paper/task.ron");
        let task = mdp::Task::load(&path).with_context(|| format!("loading {}", path.display()))?;
        return Ok(task.product(&ltl::BuildOptions::default())?);
    }
    let generated = mdp::GridTaskGen { n, seed: SEED, obstacle_fraction: OBSTACLES }.generate()?;
    let grid_mdp = generated.grid.to_mdp()?;
    let s_init: Vec<mdp::StateId> = (0..grid_mdp.n_states())
        .filter(|&s| !grid_mdp.has_label(s, "r") && !grid_mdp.has_label(s, "y"))
        .map(|s| mdp::StateId(s as u32))
        .collect();
    let grid_mdp = grid_mdp.with_initial(&s_init)?;
    Ok(mdp::Product::build(
        &grid_mdp,
        mdp::generator::PAPER_FORMULA,
        &ltl::BuildOptions::default(),
    )?)
}

/// The J of phases (c) and (d), −Σ_{(s̄,a)∈D} log π(s̄,a) − μ Σ_{s̄∈S̄_I} ȳ(s̄), and its
/// gradient.
struct BenchObjective<'a> {
    features: &'a Features,
    mode: GradientMode,
    variant: Variant,
    /// The pairs of D.
    demo_rows: Vec<usize>,
    /// S̄_I.
    initial: Vec<usize>,
    /// ∂J/∂ȳ = −μ on S̄_I, whatever ȳ is (g = sum).
    dj_dy: Vec<f64>,
}

impl<'a> BenchObjective<'a> {
    fn new(pm: &mdp::Mdp, features: &'a Features, mode: GradientMode, variant: Variant) -> Self {
        let initial: Vec<usize> = pm.initial().collect();
        let mut dj_dy = vec![0.0; pm.n_states()];
        for &s in &initial {
            dj_dy[s] = -MU;
        }
        Self { features, mode, variant, demo_rows: demonstrated_rows(pm), initial, dj_dy }
    }

    /// One J and ∇J at θ: Q, then ȳ beside its adjoint ψ, and the adjoint φ of Q trailing
    /// ψ (as `irl` evaluates J_mle + μ·sum ȳ).
    fn full(&self, ev: &mut Evaluator<'_>, theta: &[f64]) -> anyhow::Result<(f64, Vec<f64>)> {
        let (features, mode, dj_dy) = (self.features, self.mode, &self.dj_dy);
        let pm = ev.mdp();
        let sol = ev.solve_q(&features.reward(theta))?;
        let mut dj_dq = vec![0.0; pm.n_rows()];
        let mut j = 0.0;
        for &row in &self.demo_rows {
            j -= sol.pi[row].ln();
            dj_dq[row] -= 1.0;
            for a in pm.rows(pm.row_state(row)) {
                dj_dq[a] += sol.pi[a];
            }
        }
        let assembly = if self.variant.trail {
            solvers::Assembly::Adjoint
        } else {
            solvers::Assembly::AdjointSideBySide
        };
        let dj_dy = solvers::DjDy::Constant(dj_dy);
        let request = solvers::GradientRequest { features, mode, dj_dq: &dj_dq, dj_dy, assembly };
        let (y, grad) = ev.gradient(&sol, &request)?;
        let y = y.ok_or_else(|| anyhow::anyhow!("the gradient of J_side came without ȳ"))?;
        for &s in &self.initial {
            j -= MU * y.y[s];
        }
        Ok((j, grad))
    }
}

/// The baseline, z ← P_π x over the transient states of the ȳ system: its time, and the
/// number of transient states.
fn matvec_baseline(product: &mdp::Product, pi: &[f64]) -> anyhow::Result<(f64, usize)> {
    let pm = product.mdp();
    let transient: Vec<usize> = (0..pm.n_states())
        .filter(|&s| {
            product.can_reach_accepting(s) && !product.is_accepting(s) && !pm.is_terminal(s)
        })
        .collect();
    let x: Vec<f64> = (0..pm.n_states()).map(|s| (s % 7) as f64 / 7.0).collect();
    let mut z = vec![0.0; pm.n_states()];
    let mat_reps = (20_000_000 / pm.n_transitions().max(1)).clamp(5, 2000);
    let (matvec_s, _) = measure(mat_reps, || {
        for &s in &transient {
            let mut acc = 0.0;
            for row in pm.rows(s) {
                let (t, p) = pm.transitions(row);
                let ev: f64 = t.iter().zip(p).map(|(&s2, &pr)| pr * x[s2 as usize]).sum();
                acc += pi[row] * ev;
            }
            z[s] = acc;
        }
        Ok(z[transient.first().copied().unwrap_or(0)])
    })?;
    Ok((matvec_s, transient.len()))
}

/// [`Phase::Query`]: the product, then ȳ under the uniform policy by a fresh
/// [`solvers::YBarSolver`], three times; each phase's fastest, and the process's peak.
fn query(n: usize) -> anyhow::Result<Query> {
    faer::set_global_parallelism(faer::Par::Seq);
    let mut best = Query {
        product_s: f64::INFINITY,
        setup_s: f64::INFINITY,
        solve_s: f64::INFINITY,
        mem: 0.0,
        y: Vec::new(),
    };
    for _ in 0..3 {
        let t = Instant::now();
        let product = bench_product(n)?;
        let product_s = t.elapsed().as_secs_f64();
        let pi = mdp::drn::uniform_policy(&product);
        let t = Instant::now();
        let target = solvers::Target::new(product.accepting(), product.reach());
        let mut y_solver =
            solvers::YBarSolver::new(product.mdp(), target, &EvalOptions::default())?;
        let setup_s = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let y = y_solver.y_bar(&pi)?;
        let solve_s = t.elapsed().as_secs_f64();
        best.product_s = best.product_s.min(product_s);
        best.setup_s = best.setup_s.min(setup_s);
        best.solve_s = best.solve_s.min(solve_s);
        best.y = y.y;
    }
    best.mem = crate::peak_rss();
    Ok(best)
}

/// [`Phase::Full`]: phase (c) in a process that holds only what it needs (product,
/// features, one evaluator): the fastest of two evaluations after a first, and the peak
/// while they ran, the memory of one full evaluation.
fn full_peak(
    n: usize,
    mode: GradientMode,
    theta: [f64; 5],
    variant: Variant,
) -> anyhow::Result<(f64, f64)> {
    faer::set_global_parallelism(faer::Par::Seq);
    let product = bench_product(n)?;
    let features = bench_features(&product)?;
    let pm = product.mdp();
    let target = solvers::Target::new(product.accepting(), product.reach());
    let mut ev = Evaluator::new(pm, GAMMA, Some(target), variant.options(false))?;
    let objective = BenchObjective::new(pm, &features, mode, variant);
    let mut step = 0.0;
    measure(2, || {
        step += 1e-9;
        let mut th = theta;
        th[4] += step;
        objective.full(&mut ev, &th)
    })
}

fn one(n: usize, mode: GradientMode, theta: [f64; 5], variant: Variant) -> anyhow::Result<Row> {
    faer::set_global_parallelism(faer::Par::Seq);
    let t0 = Instant::now();
    let product = bench_product(n)?;
    let features = bench_features(&product)?;
    let build_s = t0.elapsed().as_secs_f64();
    let pm = product.mdp();
    let t1 = Instant::now();
    let mut ev = Evaluator::new(
        pm,
        GAMMA,
        Some(solvers::Target::new(product.accepting(), product.reach())),
        // Cold starts: every Q solve from V = 0, whatever was solved before.
        variant.options(false),
    )?;
    let setup_s = t1.elapsed().as_secs_f64();
    let r = features.reward(&theta);
    let reps = match n {
        // 400: a slow phase of the shared machine can last longer than 50 evaluations
        // of under a millisecond, and then spoiled a whole column of the paper's row.
        0..=10 => 400,
        11..=100 => 5,
        // Four: the fastest of two was often a slow phase of the shared machine.
        _ => 4,
    };

    // (a) Q and dQ/dθ.
    let (mut q_iterations, mut q_eliminations) = (0, 0);
    let (q_s, q_mem) = measure(reps, || {
        let sol = ev.solve_q(&r)?;
        (q_iterations, q_eliminations) = (sol.iterations, sol.eliminations);
        let dq = ev.dq_dtheta(&sol, &features, mode)?;
        Ok((sol, dq))
    })?;
    let sol = ev.solve_q(&r)?;
    let dq = ev.dq_dtheta(&sol, &features, mode)?;

    // (b) ȳ and dȳ/dθ for the π and dQ/dθ of (a). A fresh copy of π every time, so the
    // factorisation is redone (a new θ gives a new π).
    let pi_a = sol.pi.clone();
    let mut pi_b = sol.pi.clone();
    if let Some(p0) = pi_b.first_mut() {
        *p0 = f64::from_bits(p0.to_bits() + 1);
    }
    let mut flip = false;
    let mut next_pi = || {
        flip = !flip;
        if flip { pi_b.clone() } else { pi_a.clone() }
    };
    let (y_s, y_mem) = measure(reps, || {
        let pi = next_pi();
        let y = ev.y_bar(&pi)?;
        let dy = ev.dy_dtheta(&pi, &y, &dq)?;
        Ok((y, dy))
    })?;
    let (y_only_s, _) = measure(reps, || Ok(ev.y_bar(&next_pi())?))?;
    // (c) and (d) do not use dQ/dθ (k columns over the rows).
    drop(dq);

    // (c) J and ∇J by the adjoint method.
    let objective = BenchObjective::new(pm, &features, mode, variant);
    // (c) θ moves a little every call, so no factorisation is reused; cold Q starts.
    let mut step = 0.0;
    // Its peak is measured apart ([`Phase::Full`]).
    let (full_s, _) = measure(reps, || {
        step += 1e-9;
        let mut th = theta;
        th[4] += step;
        objective.full(&mut ev, &th)
    })?;
    // (c) on one thread: rayon's join inside a one-thread pool runs ȳ and ψ one after the
    // other, the same arithmetic.
    let one_thread = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .context("making a one-thread pool")?;
    let (full_seq_s, _) = one_thread.install(|| {
        measure(reps, || {
            step += 1e-9;
            let mut th = theta;
            th[4] += step;
            objective.full(&mut ev, &th)
        })
    })?;
    let (matvec_s, n_transient) = matvec_baseline(&product, &sol.pi)?;
    let (_, y_stats) = ev.stats();
    let largest_block = y_stats.map_or(0, |s| s.largest_block);
    // (d) As in an optimiser: warm Q starts (the default), θ moving by ±0.01 in every
    // component between calls (a gradient step of 0.01 with gradient entries of order 1).
    // A fresh evaluator, the first dropped.
    drop(ev);
    let mut ev_warm = Evaluator::new(
        pm,
        GAMMA,
        Some(solvers::Target::new(product.accepting(), product.reach())),
        variant.options(true),
    )?;
    let mut sign = 1.0;
    let (warm_s, _) = measure(reps, || {
        sign = -sign;
        let th: Vec<f64> = theta.iter().map(|t| t + 0.005 * sign).collect();
        objective.full(&mut ev_warm, &th)
    })?;

    Ok(Row {
        n,
        states: product.n_states(),
        transitions: pm.n_transitions(),
        transient: n_transient,
        largest_block,
        build_s,
        setup_s,
        q_s,
        q_mem,
        y_only_s,
        y_s,
        y_mem,
        full_s,
        full_seq_s,
        full_mem: 0.0,
        warm_s,
        matvec_s,
        q_iterations,
        q_eliminations,
        query: None,
        storm: None,
    })
}
