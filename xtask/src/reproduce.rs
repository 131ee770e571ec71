//! `cargo xtask reproduce-paper [--check] [--quick] [--out DIR]`: the paper's Figures 3,
//! 4 and 5 on `fixtures/paper/`, written to `docs/results/` as Markdown tables, JSON and
//! SVG pictures (see `docs/results/README.md` for the index).
//!
//! Configurations, all from θ = 0 unless stated:
//! * *paper procedure*: the paper's gradient descent, fixed step 0.01, at most 2000
//!   iterations, the task's tolerances, λ = 0; with the `paper` (Eq. 7) or the `exact`
//!   gradient (paper notes, "Eq. (7) is an approximation"). The paper states neither its
//!   step nor its stopping rule: both are this project's choice.
//! * *converged*: the tool's default, L-BFGS with the exact gradient, run to the task's
//!   tolerances (a stationary point).
//!
//! `--check` regenerates into a temporary folder and compares with the committed files
//! ([`compare`]: numbers with |a − b| ≤ 1e-6·max(1, |a|), timings excluded). Every file
//! is written to a temporary name and renamed.

pub(crate) mod compare;
pub(crate) mod readme;
pub(crate) mod tables;

use anyhow::{Context, bail};
use app::files::write_atomic;
use app::render::{self, SweepPoint};
use indicatif::{ProgressBar, ProgressStyle};
use irl::{Case, FitOptions, FitResult, GradientMode, InitTheta, Learner, Optimizer};
use rayon::prelude::*;
use readme::*;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;
use tables::*;

/// The message of a failed `--check`.
pub const NOT_UP_TO_DATE: &str = "not up to date: run `cargo xtask reproduce-paper` and commit";

/// Arguments of `reproduce-paper`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Regenerate into a temporary folder and fail when the committed results differ
    /// (numbers beyond |a − b| ≤ 1e-6·max(1, |a|); timings are not compared).
    #[arg(long)]
    pub check: bool,
    /// Write to (or, with --check, compare with) DIR instead of docs/results.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// A reduced configuration that runs in seconds (few iterations, 3 values of μ, one
    /// run each); for tests, not for the committed results.
    #[arg(long)]
    pub quick: bool,
}

/// How much to run.
#[derive(Clone, Debug)]
pub struct Config {
    /// Iterations of the paper procedure.
    pub gd_iters: usize,
    /// Step of the paper procedure.
    pub gd_step: f64,
    /// Iteration limit of the converged runs (None: the task's).
    pub converged_iters: Option<usize>,
    /// The μ of Figure 5.
    pub mus: Vec<f64>,
    /// The seeds of Figure 5's runs.
    pub seeds: Vec<u64>,
    /// Whether this is the reduced configuration.
    pub quick: bool,
}

impl Config {
    /// The configuration of the committed results.
    pub fn full() -> Self {
        let mut mus = vec![0.0];
        mus.extend((0..13).map(|i| 10f64.powf(-4.0 + 5.0 * i as f64 / 12.0)));
        Self {
            gd_iters: 2000,
            gd_step: 0.01,
            converged_iters: None,
            mus,
            seeds: vec![1, 2, 3],
            quick: false,
        }
    }

    /// The reduced configuration (`--quick`).
    pub fn quick() -> Self {
        Self {
            gd_iters: 20,
            gd_step: 0.01,
            converged_iters: Some(20),
            mus: vec![0.0, 0.01, 1.0],
            seeds: vec![1],
            quick: true,
        }
    }
}

/// Runs `reproduce-paper`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let root = crate::workspace_root();
    let fixtures = root.join("fixtures/paper");
    let readme_target = args.out.is_none() && !args.quick;
    let out = args.out.unwrap_or_else(|| root.join("docs/results"));
    let cfg = if args.quick { Config::quick() } else { Config::full() };
    // The top-level README carries Figure 3's summary table when the committed results
    // are the target (not with --out or --quick).
    let readme = readme_target.then(|| root.join("README.md"));
    if args.check {
        let tmp = tempfile::tempdir().context("creating a temporary folder")?;
        let files = generate(&fixtures, tmp.path(), &cfg, Progress::Shown)?;
        check_dir(&out, tmp.path(), &files)?;
        if let Some(readme) = &readme {
            let fresh = readme_block(tmp.path())?;
            let text = std::fs::read_to_string(readme)
                .with_context(|| format!("reading {}", readme.display()))?;
            let committed = between_markers(&text).unwrap_or_default();
            if let Err(e) = compare::compare_text(committed, &fresh) {
                bail!(
                    "{NOT_UP_TO_DATE} (README.md's Figure 3 table; numbers compared with \
                     |a − b| ≤ {:e}·max(1, |a|); first difference: {e})",
                    compare::REL_TOL
                );
            }
        }
        eprintln!("{} is up to date ({} files)", out.display(), files.len());
    } else {
        std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
        let files = generate(&fixtures, &out, &cfg, Progress::Shown)?;
        if let Some(readme) = &readme {
            let block = readme_block(&out)?;
            let text = std::fs::read_to_string(readme)
                .with_context(|| format!("reading {}", readme.display()))?;
            let Some(range) = marker_range(&text) else {
                bail!("{} has no `{README_BEGIN}` … `{README_END}` markers", readme.display());
            };
            let new_text = format!("{}{block}{}", &text[..range.start], &text[range.end..]);
            write_atomic(readme, &new_text)?;
        }
        eprintln!("wrote {} files to {}", files.len(), out.display());
    }
    Ok(())
}

/// The markers around the Figure 3 table in the top-level README.
const README_BEGIN: &str = "<!-- reproduce-paper: figure 3 begin -->";
/// See [`README_BEGIN`].
const README_END: &str = "<!-- reproduce-paper: figure 3 end -->";

/// The byte range between the README markers (exclusive), if both are there.
fn marker_range(text: &str) -> Option<std::ops::Range<usize>> {
    let start = text.find(README_BEGIN)? + README_BEGIN.len();
    let end = start + text[start..].find(README_END)?;
    Some(start..end)
}

/// The text between the README markers, if both are there.
fn between_markers(text: &str) -> Option<&str> {
    marker_range(text).map(|r| &text[r])
}

/// The Figure 3 summary of the generated results README, as the top-level README's block.
fn readme_block(results: &Path) -> anyhow::Result<String> {
    let p = results.join("README.md");
    let text = std::fs::read_to_string(&p).with_context(|| format!("reading {}", p.display()))?;
    let heading = "## Figure 3 with the paper's numbers\n";
    let start =
        text.find(heading).context("the results README has no Figure 3 summary")? + heading.len();
    let end = text[start..].find("\n## ").map_or(text.len(), |e| start + e);
    // The table only: the prose around it speaks of the results README's own sections.
    let table: Vec<&str> = text[start..end].lines().filter(|l| l.starts_with('|')).collect();
    Ok(format!("\n{}\n", table.join("\n")))
}

/// Compares the files `names` of `committed` with those of `fresh`; the error starts
/// with [`NOT_UP_TO_DATE`] and names the first difference.
pub fn check_dir(committed: &Path, fresh: &Path, names: &[String]) -> anyhow::Result<()> {
    for name in names {
        if let Err(e) = compare::compare_file(committed, fresh, name) {
            bail!(
                "{NOT_UP_TO_DATE} (numbers compared with |a − b| ≤ {:e}·max(1, |a|), timings \
                 excluded; first difference: {e})",
                compare::REL_TOL
            );
        }
    }
    Ok(())
}

/// The paper's Figure 3 numbers (paper notes, "What the paper reports").
pub(crate) const PAPER: [(u8, f64, f64, [f64; 5]); 3] = [
    (1, 6.90e-9, 0.304, [8.5176, 4.2678, -0.0442, -0.8208, 3.7336]),
    (2, 0.430, 0.954, [9.6090, 2.3128, 2.7393, -0.0121, 2.3221]),
    (3, 0.962, 0.999, [10.2010, 1.8908, 3.9550, 8.1854, 1.8855]),
];

/// One of the three configurations of Figures 3 and 4.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub(crate) enum Procedure {
    /// Gradient descent, paper gradient.
    Paper,
    /// Gradient descent, exact gradient.
    Exact,
    /// L-BFGS, exact gradient, to the task's tolerances.
    Converged,
}

const PROCEDURES: [Procedure; 3] = [Procedure::Paper, Procedure::Exact, Procedure::Converged];

impl Procedure {
    pub(crate) fn key(self) -> &'static str {
        match self {
            Procedure::Paper => "paper",
            Procedure::Exact => "exact",
            Procedure::Converged => "converged",
        }
    }

    pub(crate) fn describe(self, cfg: &Config) -> String {
        match self {
            Procedure::Paper => format!(
                "paper procedure, paper gradient (GD, step {}, ≤ {} iterations, Eq. 7)",
                cfg.gd_step, cfg.gd_iters
            ),
            Procedure::Exact => format!(
                "paper procedure, exact gradient (GD, step {}, ≤ {} iterations)",
                cfg.gd_step, cfg.gd_iters
            ),
            Procedure::Converged => "converged (L-BFGS, exact gradient)".into(),
        }
    }

    fn short(self) -> &'static str {
        match self {
            Procedure::Paper => "GD, paper gradient",
            Procedure::Exact => "GD, exact gradient",
            Procedure::Converged => "L-BFGS, converged",
        }
    }

    /// The fit options of this procedure from the task's settings.
    pub(crate) fn options(self, task: &irl::LoadedTask, cfg: &Config) -> FitOptions {
        let mut o = FitOptions::new(task.settings.clone());
        let s = &mut o.settings;
        s.lambda = 0.0;
        s.init = InitTheta::Zeros;
        match self {
            Procedure::Paper | Procedure::Exact => {
                s.optimizer = Optimizer::Gd { step: cfg.gd_step };
                s.max_iters = cfg.gd_iters;
                s.gradient = if self == Procedure::Paper {
                    GradientMode::Paper
                } else {
                    GradientMode::Exact
                };
            }
            Procedure::Converged => {
                s.optimizer = Optimizer::Lbfgs;
                s.gradient = GradientMode::Exact;
                if let Some(n) = cfg.converged_iters {
                    s.max_iters = n;
                }
            }
        }
        o
    }
}

/// A cell of a satisfaction table: ȳ for a cell of S_I, or the map's mark for the others.
#[derive(Clone, Debug, Serialize)]
#[serde(untagged)]
pub(crate) enum CellValue {
    Value(f64),
    Mark(String),
}

/// One learning run as written to JSON.
#[derive(Clone, Debug, Serialize)]
pub(crate) struct RunRecord {
    /// `case2-paper`, `mu0.01-seed1`, ….
    pub(crate) id: String,
    pub(crate) case: u8,
    pub(crate) procedure: String,
    pub(crate) description: String,
    pub(crate) optimizer: Optimizer,
    pub(crate) gradient: GradientMode,
    pub(crate) mu: f64,
    pub(crate) seed: Option<u64>,
    pub(crate) learn_formula: Option<String>,
    pub(crate) eval_formula: String,
    pub(crate) features: Vec<String>,
    pub(crate) theta: Vec<f64>,
    pub(crate) j_mle: f64,
    /// The objective minimised (J_side for Case 3).
    pub(crate) j: f64,
    /// ‖∇J‖₂ of the gradient the optimiser used.
    pub(crate) grad_norm: f64,
    /// ‖∇J‖₂ of the exact gradient at the final θ.
    pub(crate) exact_grad_norm: f64,
    pub(crate) iterations: usize,
    pub(crate) evaluations: usize,
    pub(crate) stop_reason: irl::StopReason,
    pub(crate) min: f64,
    pub(crate) mean: f64,
    pub(crate) argmin: String,
    /// P_max, the best achievable satisfaction (`solvers::reach`, ε = 1e-9), min and
    /// mean over S_I, and min over S_I of ȳ / P_max.
    pub(crate) p_max_min: f64,
    pub(crate) p_max_mean: f64,
    pub(crate) worst_ratio: f64,
    /// Rows of the grid, top first: ȳ per cell, `R`/`Y` for cells outside S_I.
    pub(crate) grid: Vec<Vec<CellValue>>,
    pub(crate) seconds: f64,
}

impl RunRecord {
    /// ȳ per cell, `None` outside S_I (for the heatmap).
    pub(crate) fn values(&self) -> Vec<Option<f64>> {
        self.grid
            .iter()
            .flatten()
            .map(|c| match c {
                CellValue::Value(v) => Some(*v),
                CellValue::Mark(_) => None,
            })
            .collect()
    }

    /// ȳ at 1-based (row, col), if the cell is in S_I.
    fn at(&self, row: usize, col: usize) -> Option<f64> {
        match self.grid.get(row - 1)?.get(col - 1)? {
            CellValue::Value(v) => Some(*v),
            CellValue::Mark(_) => None,
        }
    }
}

/// The paper's task, loaded, with its grid.
pub(crate) struct Paper {
    pub(crate) task: irl::LoadedTask,
    pub(crate) grid: mdp::Grid,
    pub(crate) no_safe: String,
}

pub(crate) fn load(fixtures: &Path) -> anyhow::Result<Paper> {
    let task_path = fixtures.join("task.ron");
    let task = irl::Task::load(&task_path)
        .with_context(|| format!("loading the paper's task {}", task_path.display()))?;
    let grid = task
        .grid
        .clone()
        .with_context(|| format!("{}: the paper's task must be a grid", task_path.display()))?;
    let ns_path = fixtures.join("task-no-safe.ron");
    let text = std::fs::read_to_string(&ns_path)
        .with_context(|| format!("reading Figure 4's task {}", ns_path.display()))?;
    let no_safe = irl::Task::parse(&text, &ns_path)
        .with_context(|| format!("parsing {}", ns_path.display()))?
        .formula;
    Ok(Paper { task, grid, no_safe })
}

/// What to learn in one run.
pub(crate) struct Spec {
    pub(crate) id: String,
    pub(crate) case: Case,
    pub(crate) learn_formula: Option<String>,
    pub(crate) procedure: Procedure,
    pub(crate) mu: Option<f64>,
    pub(crate) seed: Option<u64>,
}

/// Learns one run and tabulates its satisfaction over the grid.
pub(crate) fn fit(paper: &Paper, spec: &Spec, cfg: &Config) -> anyhow::Result<RunRecord> {
    let task = &paper.task;
    let learner = Learner::new(task, spec.case, None, spec.learn_formula.as_deref(), None)
        .with_context(|| format!("{}: preparing the learner", spec.id))?;
    let mut opts = spec.procedure.options(task, cfg);
    if let Some(mu) = spec.mu {
        opts.settings.mu = mu;
    }
    if let Some(seed) = spec.seed {
        opts.settings.init = InitTheta::Random { seed };
    }
    let r: FitResult =
        learner.fit(&opts, &mut |_| {}).with_context(|| format!("{}: learning", spec.id))?;
    // The exact gradient's norm at the final θ (for the paper-gradient runs it differs
    // from the norm the optimiser saw).
    let mut exact = opts.clone();
    exact.settings.gradient = GradientMode::Exact;
    let e = learner.problem(&exact)?.evaluate(&r.theta, irl::Wanted::GRADIENT)?;
    let exact_grad_norm =
        e.gradient.as_deref().map_or(f64::NAN, |g| g.iter().map(|x| x * x).sum::<f64>().sqrt());
    let ep = learner.eval_product();
    let best = solvers::reach::reach_probability(
        ep.mdp(),
        ep.accepting(),
        solvers::reach::Extremum::Max,
        &Default::default(),
    )
    .with_context(|| format!("{}: P_max", spec.id))?;
    let p_max: Vec<f64> = ep.mdp().initial().map(|i| best.value[i]).collect();
    let p_max_min = p_max.iter().copied().fold(f64::INFINITY, f64::min);
    let p_max_mean = p_max.iter().sum::<f64>() / p_max.len().max(1) as f64;
    let worst_ratio = r
        .satisfaction
        .per_initial
        .iter()
        .zip(&p_max)
        .filter(|(_, p)| **p > 0.0)
        .map(|((_, y), p)| y / p)
        .fold(1.0, f64::min);
    let index = task.mdp.state_index();
    let mut cells: Vec<Option<f64>> = vec![None; paper.grid.n_states()];
    for (name, y) in &r.satisfaction.per_initial {
        if let Some(s) = index.get(name.as_str()) {
            cells[s.idx()] = Some(*y);
        }
    }
    let grid = (0..paper.grid.n_rows())
        .map(|row| {
            (0..paper.grid.n_cols())
                .map(|col| {
                    let s = row * paper.grid.n_cols() + col;
                    match cells[s] {
                        Some(v) => CellValue::Value(v),
                        None => CellValue::Mark(paper.grid.cells()[s].to_string()),
                    }
                })
                .collect()
        })
        .collect();
    Ok(RunRecord {
        id: spec.id.clone(),
        case: r.case,
        procedure: spec.procedure.key().into(),
        description: spec.procedure.describe(cfg),
        optimizer: r.optimizer,
        gradient: r.gradient,
        mu: r.mu,
        seed: spec.seed,
        learn_formula: r.learn_formula,
        eval_formula: r.eval_formula,
        features: r.features,
        theta: r.theta,
        j_mle: r.j_mle,
        j: r.j,
        grad_norm: r.grad_norm,
        exact_grad_norm,
        iterations: r.iterations,
        evaluations: r.evaluations,
        stop_reason: r.reason,
        min: r.satisfaction.min,
        mean: r.satisfaction.mean,
        argmin: r.satisfaction.argmin,
        p_max_min,
        p_max_mean,
        worst_ratio,
        grid,
        seconds: r.seconds,
    })
}

/// Whether [`generate`] shows progress bars on stderr.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Progress {
    /// One bar per figure.
    Shown,
    /// None (tests).
    Hidden,
}

pub(crate) fn bar(n: usize, prefix: &str, progress: Progress) -> ProgressBar {
    if progress == Progress::Hidden {
        return ProgressBar::hidden();
    }
    let pb = ProgressBar::new(n as u64);
    pb.set_style(
        ProgressStyle::with_template("{prefix:>9} [{bar:30}] {pos}/{len} runs {elapsed} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    pb.set_prefix(prefix.to_string());
    pb.enable_steady_tick(std::time::Duration::from_millis(250));
    pb
}

/// Runs the specs in parallel, in order, with a progress bar.
fn fit_all(
    paper: &Paper,
    specs: &[Spec],
    cfg: &Config,
    stage: &str,
    progress: Progress,
) -> anyhow::Result<Vec<RunRecord>> {
    let pb = bar(specs.len(), stage, progress);
    let out: Vec<anyhow::Result<RunRecord>> = specs
        .par_iter()
        .map(|s| {
            let r = fit(paper, s, cfg);
            pb.set_message(s.id.clone());
            pb.inc(1);
            r
        })
        .collect();
    pb.finish_and_clear();
    out.into_iter().collect()
}

/// Generates every result file into `out` (which must exist) and returns their names.
pub fn generate(
    fixtures: &Path,
    out: &Path,
    cfg: &Config,
    progress: Progress,
) -> anyhow::Result<Vec<String>> {
    let start = Instant::now();
    let paper = load(fixtures)?;
    let mut files = Vec::new();
    let mut emit = |name: String, text: String| -> anyhow::Result<()> {
        write_atomic(&out.join(&name), &text)?;
        files.push(name);
        Ok(())
    };

    // Figure 3.
    let t = Instant::now();
    let specs: Vec<Spec> = [Case::One, Case::Two, Case::Three]
        .into_iter()
        .flat_map(|case| {
            PROCEDURES.map(|p| Spec {
                id: format!("case{}-{}", case.number(), p.key()),
                case,
                learn_formula: None,
                procedure: p,
                mu: None,
                seed: None,
            })
        })
        .collect();
    let fig3 = fit_all(&paper, &specs, cfg, "Figure 3", progress)?;
    let fig3_seconds = t.elapsed().as_secs_f64();
    for r in &fig3 {
        let title = format!("Figure 3 — Case {}, {}", r.case, Procedure::of(&r.procedure).short());
        let svg =
            render::task_svg(&paper.grid, &paper.task.demonstrations, Some(&r.values()), &title);
        emit(format!("figure3-{}.svg", r.id), svg)?;
    }
    emit("figure3.md".into(), figure3_md(&paper, &fig3, cfg, fig3_seconds))?;
    emit("figure3.json".into(), json(&paper, cfg, "figure3", &fig3, fig3_seconds)?)?;

    // Figure 4.
    let t = Instant::now();
    let specs: Vec<Spec> = PROCEDURES
        .map(|p| Spec {
            id: format!("case3-{}", p.key()),
            case: Case::Three,
            learn_formula: Some(paper.no_safe.clone()),
            procedure: p,
            mu: None,
            seed: None,
        })
        .into_iter()
        .collect();
    let fig4 = fit_all(&paper, &specs, cfg, "Figure 4", progress)?;
    let fig4_seconds = t.elapsed().as_secs_f64();
    for r in &fig4 {
        let title = format!(
            "Figure 4 — Case 3 without φ_safe, judged by φ_cs, {}",
            Procedure::of(&r.procedure).short()
        );
        let svg =
            render::task_svg(&paper.grid, &paper.task.demonstrations, Some(&r.values()), &title);
        emit(format!("figure4-{}.svg", r.procedure), svg)?;
    }
    emit("figure4.md".into(), figure4_md(&paper, &fig4, &fig3, cfg, fig4_seconds))?;
    emit("figure4.json".into(), json(&paper, cfg, "figure4", &fig4, fig4_seconds)?)?;

    // Figure 5.
    let t = Instant::now();
    let specs: Vec<Spec> = cfg
        .mus
        .iter()
        .flat_map(|&mu| {
            cfg.seeds.iter().map(move |&seed| Spec {
                id: format!("mu{mu:.3e}-seed{seed}"),
                case: Case::Three,
                learn_formula: None,
                procedure: Procedure::Converged,
                mu: Some(mu),
                seed: Some(seed),
            })
        })
        .collect();
    let fig5 = fit_all(&paper, &specs, cfg, "Figure 5", progress)?;
    let fig5_seconds = t.elapsed().as_secs_f64();
    let points: Vec<SweepPoint> = cfg
        .mus
        .iter()
        .map(|&mu| {
            let runs: Vec<&RunRecord> = fig5.iter().filter(|r| r.mu == mu).collect();
            SweepPoint {
                mu,
                min: runs.iter().map(|r| r.min).collect(),
                mean: runs.iter().map(|r| r.mean).collect(),
                j_mle: runs.iter().map(|r| r.j_mle).collect(),
            }
        })
        .collect();
    let title = format!(
        "Figure 5 — Case 3 against μ, {} seeded runs each (L-BFGS, exact gradient)",
        cfg.seeds.len()
    );
    emit("figure5.svg".into(), render::line_plot_svg(&points, &title))?;
    emit("figure5.md".into(), figure5_md(&fig5, cfg, fig5_seconds))?;
    emit("figure5.json".into(), json(&paper, cfg, "figure5", &fig5, fig5_seconds)?)?;

    let total = start.elapsed().as_secs_f64();
    let mut names: Vec<String> = figure_names();
    names.push("README.md".into());
    emit("README.md".into(), readme_md(&paper, &fig3, &fig4, &fig5, cfg, &names, total))?;
    eprintln!(
        "reproduce-paper: Figure 3 {fig3_seconds:.1} s, Figure 4 {fig4_seconds:.1} s, Figure 5 \
         {fig5_seconds:.1} s, total {total:.1} s on {} cores",
        cores()
    );
    Ok(files)
}

impl Procedure {
    fn of(key: &str) -> Procedure {
        match key {
            "paper" => Procedure::Paper,
            "exact" => Procedure::Exact,
            _ => Procedure::Converged,
        }
    }
}

/// The names of the files generated, README.md excepted, in the order written.
fn figure_names() -> Vec<String> {
    let mut v: Vec<String> = ["1", "2", "3"]
        .iter()
        .flat_map(|c| PROCEDURES.map(|p| format!("figure3-case{c}-{}.svg", p.key())))
        .collect();
    v.extend(["figure3.md".to_string(), "figure3.json".to_string()]);
    v.extend(PROCEDURES.map(|p| format!("figure4-{}.svg", p.key())));
    v.extend(
        ["figure4.md", "figure4.json", "figure5.svg", "figure5.md", "figure5.json"]
            .map(String::from),
    );
    v
}

pub(crate) fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fixtures() -> PathBuf {
        crate::workspace_root().join("fixtures/paper")
    }

    #[test]
    fn quick_run_regenerates_identically_and_check_catches_a_perturbed_number() {
        let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
        let cfg = Config::quick();
        let files = generate(&fixtures(), a.path(), &cfg, Progress::Hidden).unwrap();
        assert!(files.contains(&"figure3.json".to_string()));
        assert!(files.contains(&"figure3-case2-exact.svg".to_string()));
        assert!(files.contains(&"figure5.svg".to_string()));
        // 9 + 3 heatmaps, figure5.svg, three .md, three .json, README.md.
        assert_eq!(files.len(), 9 + 3 + 1 + 3 + 3 + 1);
        let mut listed = figure_names();
        listed.push("README.md".into());
        assert_eq!(files, listed, "the README's index lists what is written");
        let again = generate(&fixtures(), b.path(), &cfg, Progress::Hidden).unwrap();
        assert_eq!(files, again);
        check_dir(a.path(), b.path(), &files).unwrap();
        // No temporary file is left behind.
        let leftovers: Vec<_> = std::fs::read_dir(a.path())
            .unwrap()
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
            .collect();
        assert!(leftovers.is_empty());
        // Perturb J_mle of the first run in the committed copy.
        let path = a.path().join("figure3.json");
        let text = std::fs::read_to_string(&path).unwrap();
        let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
        let j = v["runs"][0]["j_mle"].as_f64().unwrap();
        v["runs"][0]["j_mle"] = serde_json::json!(j * (1.0 + 1e-4));
        std::fs::write(&path, serde_json::to_string_pretty(&v).unwrap()).unwrap();
        let e = check_dir(a.path(), b.path(), &files).unwrap_err().to_string();
        assert!(e.starts_with(NOT_UP_TO_DATE), "{e}");
        assert!(e.contains("figure3.json") && e.contains("$.runs[0].j_mle"), "{e}");
        // Within the tolerance it passes again.
        v["runs"][0]["j_mle"] = serde_json::json!(j * (1.0 + 1e-9));
        std::fs::write(&path, serde_json::to_string_pretty(&v).unwrap()).unwrap();
        check_dir(a.path(), b.path(), &files).unwrap();
    }

    #[test]
    fn a_missing_fixture_is_a_clear_error() {
        let out = tempfile::tempdir().unwrap();
        let e = generate(
            Path::new("/nonexistent/fixtures"),
            out.path(),
            &Config::quick(),
            Progress::Hidden,
        )
        .unwrap_err();
        let msg = format!("{e:#}");
        assert!(msg.contains("/nonexistent/fixtures/task.ron"), "{msg}");
    }

    #[test]
    fn full_configuration_has_the_issue_s_sweep() {
        let c = Config::full();
        assert_eq!(c.mus.len(), 14);
        assert_eq!(c.mus[0], 0.0);
        assert!((c.mus[1] - 1e-4).abs() < 1e-18 && (c.mus[13] - 10.0).abs() < 1e-12);
        assert_eq!(c.seeds, [1, 2, 3]);
        assert_eq!(sig(0.0123456, 3), "0.0123");
        assert_eq!(sig(6.9e-9, 3), "6.90e-9");
        assert_eq!(rc("r10c5"), Some((10, 5)));
        assert!(upper_right("r3c8") && !upper_right("r4c8"));
    }
}
