//! `cargo xtask robustness [--check] [--quick] [--out DIR]`: does side information help
//! beyond the fixture's four demonstrations? The paper's three cases learned on many
//! seeded demonstration sets, written to `docs/results/robustness.{md,json}` and SVG
//! plots (issue 20).
//!
//! * **Demonstration sets.** Two experts, each drawn from a seed: `shortest-path`
//!   ([`mdp::expert::Expert::randomised`]: the fixture's expert with the green order, the
//!   tie-break preference and the start cell drawn) and `boltzmann`
//!   ([`irl::expert::Boltzmann`]: the softmax policy of ±8 on DFA transitions, γ = 0.9,
//!   ≤ 40-step draws kept when they satisfy φ). One stream of demonstrations per (expert,
//!   seed); the set of count n is its first n, so the sets of one seed are nested.
//! * **Runs** per set: Cases 1 and 2, and Case 3 at each μ, under the paper procedure
//!   (gradient descent, step 0.01, 2000 iterations, exact gradient) and converged
//!   (L-BFGS, exact gradient); at one count also the paper procedure with the paper's
//!   gradient (Eq. 7). θ₀ = 0 and λ = 0 throughout (`study::Procedure::options`).
//! * **Reported**: per (expert, count, case, procedure, μ) the quartiles over seeds of
//!   min and mean ȳ over S_I and of J_mle; the fraction of seeds where Case 1 < Case 2 <
//!   Case 3 (gaps above `TIE`); how often each cell is the worst; the paper's published θ
//!   on each set; the claims section; plots.
//!
//! `--check` regenerates and compares with the committed files as `reproduce-paper
//! --check` does (numbers to 1e-6 relative, timings excluded). `--check --quick` runs the
//! quick subset (two seeds, counts 1 and 4) and compares each of its runs, demonstrations
//! and published-θ rows with the row of the same id in the committed full
//! `robustness.json`: the quick set is a subset of the full study, so CI re-derives part
//! of the committed numbers rather than a separate toy output. `--quick` without
//! `--check` writes the quick study to `--out` (default `target/robustness-quick`).

mod baselines;
mod claims;
mod maxent;
mod plots;
mod report;
mod specs;
pub(crate) mod stats;
mod variants;
mod verdicts;
mod world;

pub(crate) use specs::{base_specs, maxent_specs, run_id};
pub use world::World;
pub(crate) use world::{Stream, load_worlds};

use crate::study::{self, Budget, FitRecord, Paper, Procedure, Progress, Spec, compare};
use anyhow::{Context, bail};
use irl::{Case, FitOptions, Learner, PolicyModel, Wanted};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The message of a failed `--check`.
pub const NOT_UP_TO_DATE: &str = "not up to date: run `cargo xtask robustness` and commit";

/// Arguments of `robustness`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Regenerate and fail when the committed results differ (numbers beyond
    /// |a − b| ≤ 1e-6·max(1, |a|); timings are not compared).
    #[arg(long)]
    pub check: bool,
    /// The quick subset (2 seeds, counts 1 and 4); with --check, compared with the
    /// matching rows of the committed full JSON.
    #[arg(long)]
    pub quick: bool,
    /// Write to (or compare with) DIR instead of docs/results.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Rewrite the Markdown and the SVGs from the committed robustness.json without
    /// learning (after a change to the report's code); the runs are not recomputed.
    #[arg(long, conflicts_with_all = ["check", "quick"])]
    pub report_only: bool,
}

/// One of the two experts.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ExpertKind {
    /// [`mdp::expert::Expert::randomised`] on [`mdp::expert::Expert::paper`].
    ShortestPath,
    /// [`irl::expert::Boltzmann::default`].
    Boltzmann,
}

impl ExpertKind {
    /// The name in ids and tables.
    pub fn key(self) -> &'static str {
        match self {
            ExpertKind::ShortestPath => "shortest-path",
            ExpertKind::Boltzmann => "boltzmann",
        }
    }

    /// How the expert draws, for the JSON and the report.
    pub fn describe(self) -> &'static str {
        match self {
            ExpertKind::ShortestPath => {
                "mdp::expert::Expert::paper().randomised(task, n, seed): shortest paths leg by \
                 leg through both greens to yellow avoiding red and rows 1-3 x columns 8-10; per \
                 demonstration a uniform green order, a uniform tie-break permutation of the \
                 four moves, and the start cell blue with probability 1/2, else a uniform free \
                 cell of S_I (ChaCha8 from the seed)"
            }
            ExpertKind::Boltzmann => {
                "irl::expert::Boltzmann::default().demonstrations(task, n, seed): softmax policy \
                 of soft value iteration on the product with reward +8 entering an accepting or \
                 progress DFA state and -8 entering the trap, gamma 0.9 (final states absorbing \
                 at log|A|/(1-gamma)); per demonstration a start cell uniform over S_I, then \
                 draws of at most 200 steps from it until one satisfies phi, so that starts stay \
                 uniform (irl::draws; ChaCha8 from the seed). In the other worlds the same \
                 soft expert; the shortest-path expert there is irl::ShortestPath (shortest \
                 paths on the most likely transitions of the product, a tie-break preference \
                 drawn per demonstration)"
            }
        }
    }

    /// `n` demonstrations from `seed` in `world`, and how many trajectories were drawn to
    /// keep them (the paper's planner draws no trajectory it rejects).
    fn draw(
        self,
        world: World,
        task: &irl::LoadedTask,
        n: usize,
        seed: u64,
    ) -> anyhow::Result<(Vec<mdp::Trajectory>, usize)> {
        Ok(match (self, world) {
            (ExpertKind::ShortestPath, World::Paper) => {
                (mdp::expert::Expert::paper().randomised(task, n, seed)?, n)
            }
            (ExpertKind::ShortestPath, _) => {
                let d = irl::ShortestPath::default().draws(task, n, seed)?;
                (d.demonstrations, d.drawn)
            }
            (ExpertKind::Boltzmann, _) => {
                let d = irl::Boltzmann::default().draws(task, n, seed)?;
                (d.demonstrations, d.drawn)
            }
        })
    }
}

/// How much to run.
#[derive(Clone, Debug)]
pub struct Config {
    /// The worlds: the paper's first, with every section of the report; the others with
    /// the variants' section ([`variants`]).
    pub worlds: Vec<World>,
    /// The experts.
    pub experts: Vec<ExpertKind>,
    /// The seeds of each expert.
    pub seeds: Vec<u64>,
    /// The demonstration counts.
    pub counts: Vec<usize>,
    /// The μ of Case 3.
    pub mus: Vec<f64>,
    /// The count at which the paper procedure also runs with the paper's gradient.
    pub paper_gradient_count: usize,
    /// The paper procedure's step and iterations (reproduce-paper's full budget).
    pub budget: Budget,
    /// Whether every set also learns Cases 2 and 3 (at each μ), converged, under the
    /// maximum causal entropy model (not the paper's; [`maxent`]).
    pub maxent: bool,
    /// Whether every set also learns the modelling variants of issue 31 ([`variants`]):
    /// Case 2 with absorbing failed ends, Case 3 at each μ with each of (Stop, Absorb) ×
    /// (Σ ȳ, Σ log(ε + ȳ)) but the paper's (Stop, Σ ȳ), under the paper procedure (exact
    /// gradient) and converged; Case 2 with λ > 0; Figure 4's task at one count.
    pub variants: bool,
    /// The λ of the Case 2 baselines (converged).
    pub lambdas: Vec<f64>,
    /// ε of the worst-case side term Σ log(ε + ȳ).
    pub eps: f64,
    /// Whether this is the quick subset.
    pub quick: bool,
}

/// Seeds of the full study: the 20 (about 800 s of learning, under 7 minutes on 2
/// free cores; measurements in robustness.md).
pub const FULL_SEEDS: u64 = 20;

impl Config {
    /// The committed study.
    pub fn full() -> Self {
        Self {
            worlds: vec![World::Paper, World::Frozenlake, World::Grid20],
            experts: vec![ExpertKind::ShortestPath, ExpertKind::Boltzmann],
            seeds: (1..=FULL_SEEDS).collect(),
            counts: vec![1, 2, 4, 8, 16],
            mus: vec![0.01, 0.1, 1.0],
            paper_gradient_count: 4,
            budget: Budget::full(),
            maxent: true,
            variants: true,
            lambdas: vec![0.01, 0.1, 1.0],
            eps: 1e-3,
            quick: false,
        }
    }

    /// The quick subset of [`Config::full`] (seeds 1 and 2, counts 1 and 4).
    pub fn quick() -> Self {
        Self { seeds: vec![1, 2], counts: vec![1, 4], quick: true, ..Self::full() }
    }

    /// The largest count (the length of each stream).
    pub(crate) fn max_count(&self) -> usize {
        self.counts.iter().copied().max().unwrap_or(0)
    }
}

/// One demonstration set: the first `count` of an (expert, seed) stream.
#[derive(Clone, Debug)]
pub(crate) struct DemoSet {
    pub(crate) world: World,
    pub(crate) expert: ExpertKind,
    pub(crate) seed: u64,
    pub(crate) count: usize,
}

impl DemoSet {
    /// `shortest-path-s1-n4` in the paper's world (the first version's ids),
    /// `frozenlake-shortest-path-s1-n4` in the others.
    pub(crate) fn id(&self) -> String {
        let world = match self.world {
            World::Paper => String::new(),
            w => format!("{}-", w.key()),
        };
        format!("{world}{}-s{}-n{}", self.expert.key(), self.seed, self.count)
    }
}

/// One stream of demonstrations as written to JSON.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct StreamRecord {
    pub(crate) id: String,
    pub(crate) world: World,
    /// Trajectories drawn to keep these (the Boltzmann expert rejects those that fail φ).
    pub(crate) drawn: usize,
    pub(crate) expert: ExpertKind,
    pub(crate) seed: u64,
    pub(crate) trajectories: Vec<mdp::TrajectoryRecord>,
}

/// One learning run as written to JSON: everything needed to rerun it, the studies'
/// record of the fit and the demonstration set it learned from.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct RunRow {
    #[serde(flatten)]
    pub(crate) fit: FitRecord,
    pub(crate) expert: ExpertKind,
    /// The seed of the demonstration stream.
    pub(crate) seed: u64,
    pub(crate) count: usize,
    /// The names of the demonstrations (the stream's first `count`).
    pub(crate) demonstrations: Vec<String>,
    pub(crate) gamma: f64,
    pub(crate) theta0: String,
    /// The world (`paper`: fixtures/paper).
    pub(crate) world: World,
    /// min over S_I of ȳ / P_max (the primary metric's quantity: min ȳ where P_max is 1).
    #[serde(deserialize_with = "crate::study::nan_if_null")]
    pub(crate) worst_ratio: f64,
    /// What a failed end of the learning product was (`stop` for Case 1).
    pub(crate) terminal: irl::Terminal,
    /// The aggregate g of the side term (`sum`, `log-sum`; used by Case 3 only).
    pub(crate) g: String,
    /// ε of `log-sum`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) eps: Option<f64>,
    pub(crate) lambda: f64,
    /// `fig4` for the runs learned without φ_safe (judged with it), else absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) task: Option<String>,
    /// Initial cells with ȳ < 0.5 under the learned policy, per region
    /// ([`baselines::regions`]).
    pub(crate) below_half: BTreeMap<String, usize>,
}

/// The paper's published θ of one case on one set.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct PaperThetaRow {
    pub(crate) id: String,
    pub(crate) expert: ExpertKind,
    pub(crate) seed: u64,
    pub(crate) count: usize,
    pub(crate) case: u8,
    pub(crate) theta: Vec<f64>,
    /// J_mle of the published θ on this set.
    pub(crate) j_mle: f64,
    pub(crate) min: f64,
    pub(crate) mean: f64,
    pub(crate) argmin: String,
}

/// What a study produced, before the files are written.
pub(crate) struct Study {
    pub(crate) paper: Paper,
    pub(crate) cfg: Config,
    /// The tasks of the worlds but the paper's (without demonstrations).
    pub(crate) worlds: Vec<(World, irl::LoadedTask)>,
    pub(crate) streams: Vec<Stream>,
    /// The runs under the paper's model (Eq. 3), which every section but MaxEnt's reads.
    pub(crate) runs: Vec<RunRow>,
    /// The runs under the maximum causal entropy model ([`maxent`]); in the JSON after
    /// `runs` in the same array, told apart by their `policy_model`.
    pub(crate) maxent_runs: Vec<RunRow>,
    /// The runs of the modelling variants, the λ baselines and Figure 4's task
    /// ([`variants`]); in the JSON after the MaxEnt runs.
    pub(crate) variant_runs: Vec<RunRow>,
    /// Behavioural cloning on every set and each expert's own satisfaction
    /// ([`baselines`]).
    pub(crate) baselines: Vec<baselines::BaselineRow>,
    pub(crate) paper_theta: Vec<PaperThetaRow>,
    pub(crate) seconds: f64,
}

impl Study {
    /// The demonstrations of `set`.
    fn demos_of(&self, set: &DemoSet) -> Vec<mdp::Trajectory> {
        self.streams
            .iter()
            .find(|st| st.world == set.world && st.expert == set.expert && st.seed == set.seed)
            .map(|st| st.demos[..set.count.min(st.demos.len())].to_vec())
            .unwrap_or_default()
    }

    /// The paper's task with the demonstrations of `set` (a set of the paper's world).
    pub(crate) fn paper_for(&self, set: &DemoSet) -> Paper {
        self.paper.with_demos(self.demos_of(set))
    }

    /// The task of `world` (without demonstrations).
    pub(crate) fn world_task(&self, world: World) -> &irl::LoadedTask {
        match world {
            World::Paper => &self.paper.task,
            w => self.worlds.iter().find(|(x, _)| *x == w).map_or(&self.paper.task, |(_, t)| t),
        }
    }

    /// The task of `set`'s world with its demonstrations.
    pub(crate) fn task_for(&self, set: &DemoSet) -> irl::LoadedTask {
        let mut task = self.world_task(set.world).clone();
        task.demonstrations = self.demos_of(set);
        task
    }
}

/// Runs the study.
pub(crate) fn study(fixtures: &Path, cfg: &Config, progress: Progress) -> anyhow::Result<Study> {
    let start = Instant::now();
    let paper = study::load(fixtures)?;
    let worlds = load_worlds(fixtures, cfg)?;
    let mut partial = Study {
        paper,
        cfg: cfg.clone(),
        worlds,
        streams: vec![],
        runs: vec![],
        maxent_runs: vec![],
        variant_runs: vec![],
        baselines: vec![],
        paper_theta: vec![],
        seconds: 0.0,
    };
    let mut streams = Vec::new();
    for &world in &cfg.worlds {
        for expert in world.experts(cfg) {
            for &seed in &cfg.seeds {
                let n = world.counts(cfg).into_iter().max().unwrap_or(0);
                let task = partial.world_task(world);
                let (demos, drawn) = expert.draw(world, task, n, seed).with_context(|| {
                    format!("{} {} seed {seed}: drawing demonstrations", world.key(), expert.key())
                })?;
                streams.push(Stream { world, expert, seed, demos, drawn });
            }
        }
    }
    partial.streams = streams;
    let mut sets = Vec::new();
    for &world in &cfg.worlds {
        for expert in world.experts(cfg) {
            for &seed in &cfg.seeds {
                for count in world.counts(cfg) {
                    sets.push(DemoSet { world, expert, seed, count });
                }
            }
        }
    }
    let paper_sets = || sets.iter().enumerate().filter(|(_, s)| s.world == World::Paper);
    // The paper's world's first-version runs, then its MaxEnt runs, then everything else,
    // so that the first two keep their order.
    let mut jobs: Vec<(usize, Spec)> = Vec::new();
    for (k, set) in paper_sets() {
        jobs.extend(base_specs(set, cfg).into_iter().map(|s| (k, s)));
    }
    let n_boltzmann = jobs.len();
    for (k, set) in paper_sets() {
        jobs.extend(maxent_specs(set, cfg).into_iter().map(|s| (k, s)));
    }
    let n_maxent = jobs.len();
    for (k, set) in sets.iter().enumerate() {
        if set.world != World::Paper {
            jobs.extend(base_specs(set, cfg).into_iter().map(|s| (k, s)));
            jobs.extend(maxent_specs(set, cfg).into_iter().map(|s| (k, s)));
        }
        jobs.extend(variants::specs(set, cfg, &partial.paper.no_safe).into_iter().map(|s| (k, s)));
    }
    let tasks: Vec<irl::LoadedTask> = sets.iter().map(|s| partial.task_for(s)).collect();
    let mut runs = study::fit_in_parallel(
        &jobs,
        "runs",
        progress,
        |(_, spec)| &spec.id,
        |(k, spec)| {
            Ok(match study::fit_or_failure(&tasks[*k], spec, &cfg.budget)? {
                Ok(f) => row(&sets[*k], &tasks[*k], spec, Ok(&f)),
                Err(failed) => row(&sets[*k], &tasks[*k], spec, Err(failed)),
            })
        },
    )?;
    let paper_theta: Vec<PaperThetaRow> = paper_sets()
        .collect::<Vec<_>>()
        .par_iter()
        .map(|(k, set)| published_theta(set, &tasks[*k], cfg))
        .collect::<anyhow::Result<Vec<Vec<_>>>>()?
        .into_iter()
        .flatten()
        .collect();
    // P_max depends on the world alone: once per world, not once per set.
    let p_max: Vec<(World, baselines::PMax)> = cfg
        .worlds
        .iter()
        .map(|&w| Ok((w, baselines::p_max_by_cell(partial.world_task(w))?)))
        .collect::<anyhow::Result<_>>()?;
    let p_max_of = |w: World| p_max.iter().find(|(x, _)| *x == w).map(|(_, p)| p);
    let mut baselines = baselines::experts(&partial, &p_max)?;
    baselines.extend(
        sets.par_iter()
            .zip(&tasks)
            .map(|(set, t)| {
                let p = p_max_of(set.world).context("every world's P_max is computed")?;
                baselines::cloning(set, t, p)
            })
            .collect::<anyhow::Result<Vec<_>>>()?,
    );
    let variant_runs = runs.split_off(n_maxent);
    let maxent_runs = runs.split_off(n_boltzmann);
    Ok(Study {
        seconds: start.elapsed().as_secs_f64(),
        runs,
        maxent_runs,
        variant_runs,
        baselines,
        paper_theta,
        ..partial
    })
}

/// The row of the run `spec` on `set`: learned as `f`, or the record of its failure.
fn row(
    set: &DemoSet,
    task: &irl::LoadedTask,
    spec: &Spec,
    f: Result<&study::Fitted<'_>, FitRecord>,
) -> RunRow {
    let (g, eps) = variants::g_name(spec.variant.g.unwrap_or(task.settings.g));
    let (fit, terminal, below_half, worst_ratio) = match f {
        Ok(f) => (
            f.record.clone(),
            f.result.terminal,
            baselines::below_half(set.world, &f.result.satisfaction.per_initial),
            f.result.p_max.worst_ratio,
        ),
        Err(record) => (record, spec.variant.terminal, BTreeMap::new(), f64::NAN),
    };
    RunRow {
        fit,
        expert: set.expert,
        seed: set.seed,
        count: set.count,
        demonstrations: task.demonstrations.iter().map(|d| d.name.clone()).collect(),
        gamma: task.settings.gamma,
        theta0: "zeros".into(),
        world: set.world,
        worst_ratio,
        terminal,
        g,
        eps,
        lambda: spec.variant.lambda.unwrap_or(0.0),
        task: spec.learn_formula.as_ref().map(|_| "fig4".to_string()),
        below_half,
    }
}

/// The paper's published θ of each case (paper notes, "What the paper reports") judged on
/// one set: its J_mle there and its satisfaction.
fn published_theta(
    set: &DemoSet,
    task: &irl::LoadedTask,
    cfg: &Config,
) -> anyhow::Result<Vec<PaperThetaRow>> {
    let mut out = Vec::new();
    for (case_n, _, _, theta) in study::PAPER {
        let case = Case::from_number(case_n)?;
        let learner = Learner::new(task, case, None, None, None)
            .with_context(|| format!("{}: the published θ of Case {case_n}", set.id()))?;
        let opts: FitOptions = Procedure::Converged.options(task, &cfg.budget);
        let e = learner.problem(&opts)?.evaluate(&theta, Wanted::J)?;
        let pi = learner.policy(&theta, &opts)?;
        let (_, s) = learner.satisfaction(&pi, &opts)?;
        out.push(PaperThetaRow {
            id: format!("{}-case{case_n}-published", set.id()),
            expert: set.expert,
            seed: set.seed,
            count: set.count,
            case: case_n,
            theta: theta.to_vec(),
            j_mle: e.j_mle,
            min: s.min,
            mean: s.mean,
            argmin: s.argmin,
        });
    }
    Ok(out)
}

/// Runs `robustness`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let root = crate::workspace_root();
    let fixtures = root.join("fixtures/paper");
    let committed = args.out.clone().unwrap_or_else(|| root.join("docs/results"));
    let cfg = if args.quick { Config::quick() } else { Config::full() };
    if args.report_only {
        let path = committed.join("robustness.json");
        let s = from_json(&fixtures, &path, &cfg)?;
        let files = write(&s, &committed)?;
        eprintln!(
            "rewrote {} files in {} from {}",
            files.len(),
            committed.display(),
            path.display()
        );
        return Ok(());
    }
    let t = Instant::now();
    let s = study(&fixtures, &cfg, Progress::Shown)?;
    eprintln!(
        "robustness: {} runs (and {} under MaxEnt, {} of the variants) on {} sets in {:.1} s on \
         {} cores",
        s.runs.len(),
        s.maxent_runs.len(),
        s.variant_runs.len(),
        cfg.worlds
            .iter()
            .map(|w| w.experts(&cfg).len() * cfg.seeds.len() * w.counts(&cfg).len())
            .sum::<usize>(),
        t.elapsed().as_secs_f64(),
        study::cores()
    );
    match (args.check, args.quick) {
        (true, true) => {
            let path = committed.join("robustness.json");
            let text = std::fs::read_to_string(&path)
                .with_context(|| format!("reading {}", path.display()))?;
            check_subset(&text, &s)
                .map_err(|e| anyhow::anyhow!("{} {NOT_UP_TO_DATE} ({e})", path.display()))?;
            eprintln!(
                "{}: the quick subset's {} runs ({} under MaxEnt, {} of the variants) and {} \
                 baselines agree",
                path.display(),
                s.runs.len() + s.maxent_runs.len() + s.variant_runs.len(),
                s.maxent_runs.len(),
                s.variant_runs.len(),
                s.baselines.len()
            );
        }
        (true, false) => {
            let tmp = tempfile::tempdir().context("creating a temporary folder")?;
            let files = write(&s, tmp.path())?;
            compare::check_dir(&committed, tmp.path(), &files, NOT_UP_TO_DATE)?;
            eprintln!("{} is up to date ({} files)", committed.display(), files.len());
        }
        (false, quick) => {
            let out = match (&args.out, quick) {
                (Some(o), _) => o.clone(),
                (None, true) => root.join("target/robustness-quick"),
                (None, false) => root.join("docs/results"),
            };
            std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
            let files = write(&s, &out)?;
            eprintln!("wrote {} files to {}", files.len(), out.display());
        }
    }
    Ok(())
}

/// Writes the JSON, the Markdown report and the SVGs into `out`; returns their names.
pub(crate) fn write(s: &Study, out: &Path) -> anyhow::Result<Vec<String>> {
    let mut files = Vec::new();
    let mut emit = |name: String, text: String| -> anyhow::Result<()> {
        app::files::write_atomic(&out.join(&name), &text)?;
        files.push(name);
        Ok(())
    };
    let summary = report::summarise(s);
    for (name, svg) in plots::all(s, &summary)? {
        emit(name, svg)?;
    }
    emit("robustness.json".into(), json(s, &summary)?)?;
    emit("robustness.md".into(), report::markdown(s, &summary))?;
    Ok(files)
}

/// The study recorded in a robustness.json written with `cfg` (the seeds, counts, μ and
/// experts must agree).
fn from_json(fixtures: &Path, path: &Path, cfg: &Config) -> anyhow::Result<Study> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let v: serde_json::Value =
        serde_json::from_str(&text).with_context(|| format!("parsing {}", path.display()))?;
    let c = &v["config"];
    let same = c["seeds"] == serde_json::json!(cfg.seeds)
        && c["counts"] == serde_json::json!(cfg.counts)
        && c["mus"] == serde_json::json!(cfg.mus)
        && c["experts"] == serde_json::to_value(&cfg.experts)?
        && c["worlds"] == serde_json::to_value(&cfg.worlds)?
        && c["maxent"] == maxent::config_json(cfg)
        && c["variants"] == variants::config_json(cfg);
    if !same {
        bail!(
            "{}: written with another configuration; run `cargo xtask robustness`",
            path.display()
        );
    }
    let paper = study::load(fixtures)?;
    let worlds = load_worlds(fixtures, cfg)?;
    let field =
        |k: &str| v.get(k).cloned().with_context(|| format!("{}: no `{k}`", path.display()));
    let records: Vec<StreamRecord> = serde_json::from_value(field("demonstrations")?)?;
    let mdp_of = |w: World| match w {
        World::Paper => &paper.task.mdp,
        w => worlds.iter().find(|(x, _)| *x == w).map_or(&paper.task.mdp, |(_, t)| &t.mdp),
    };
    let streams = records
        .iter()
        .map(|st| {
            let demos = st
                .trajectories
                .iter()
                .map(|t| mdp::Trajectory::from_record(t, mdp_of(st.world)))
                .collect::<Result<Vec<_>, _>>()?;
            Ok(Stream { world: st.world, expert: st.expert, seed: st.seed, demos, drawn: st.drawn })
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    let all: Vec<RunRow> = serde_json::from_value(field("runs")?)?;
    let (variant_runs, all): (Vec<RunRow>, Vec<RunRow>) =
        all.into_iter().partition(variants::is_variant);
    let (maxent_runs, runs): (Vec<RunRow>, Vec<RunRow>) =
        all.into_iter().partition(|r| r.fit.policy_model == PolicyModel::MaxEnt);
    Ok(Study {
        paper,
        cfg: cfg.clone(),
        worlds,
        streams,
        runs,
        maxent_runs,
        variant_runs,
        baselines: serde_json::from_value(field("baselines")?)?,
        paper_theta: serde_json::from_value(field("paper_theta")?)?,
        seconds: v["total_seconds"].as_f64().unwrap_or(f64::NAN),
    })
}

/// The JSON document.
fn json(s: &Study, summary: &report::Summary) -> anyhow::Result<String> {
    let cfg = &s.cfg;
    let streams: Vec<StreamRecord> = s
        .streams
        .iter()
        .map(|st| StreamRecord {
            id: st.id(),
            world: st.world,
            drawn: st.drawn,
            expert: st.expert,
            seed: st.seed,
            trajectories: st
                .demos
                .iter()
                .map(|t| t.to_record(&s.world_task(st.world).mdp))
                .collect(),
        })
        .collect();
    let v = serde_json::json!({
        "generated_by": if cfg.quick { "cargo xtask robustness --quick" } else { "cargo xtask robustness" },
        "quick": cfg.quick,
        "task": "fixtures/paper/task.ron",
        "formula": s.paper.task.formula,
        "gamma": s.paper.task.settings.gamma,
        "config": {
            "worlds": cfg.worlds,
            "world_counts": cfg.worlds.iter().map(|w| (w.key(), w.counts(cfg))).collect::<BTreeMap<_, _>>(),
            "world_procedures": cfg.worlds.iter().map(|w| (w.key(), w.procedures(cfg).iter().map(|p| p.key()).collect::<Vec<_>>())).collect::<BTreeMap<_, _>>(),
            "experts": cfg.experts,
            "seeds": cfg.seeds,
            "counts": cfg.counts,
            "mus": cfg.mus,
            "paper_gradient_count": cfg.paper_gradient_count,
            "paper_procedure": { "optimizer": "gd", "step": cfg.budget.gd_step, "max_iters": cfg.budget.gd_iters },
            "converged": { "optimizer": "lbfgs", "max_iters": s.paper.task.settings.max_iters,
                           "grad_tol": s.paper.task.settings.grad_tol, "rel_tol": s.paper.task.settings.rel_tol },
            "theta0": "zeros",
            "lambda": 0.0,
            "ordering_tie": study::TIE,
            "maxent": maxent::config_json(cfg),
            "variants": variants::config_json(cfg),
        },
        "experts": cfg.experts.iter().map(|e| serde_json::json!({"name": e.key(), "description": e.describe()})).collect::<Vec<_>>(),
        "demonstrations": LINES_OF_STREAMS,
        "total_seconds": s.seconds,
        "summary": summary.rows,
        "ordering": summary.ordering,
        "worst_cells": summary.worst,
        "paper_theta": s.paper_theta,
        "maxent_summary": summary.maxent.rows,
        "side_information": summary.maxent.side,
        "verdicts": summary.variants.groups,
        "paired": summary.variants.paired,
        "baselines": s.baselines,
        "runs": LINES_OF_RUNS,
    });
    // The two long arrays one element per line, the rest indented: a row is a line of
    // the file (16,000 runs pretty-printed were 29 MB, one field or number per line).
    let text = serde_json::to_string_pretty(&v)?;
    let runs: Vec<&RunRow> = s.runs.iter().chain(&s.maxent_runs).chain(&s.variant_runs).collect();
    let text = text
        .replacen(&format!("\"{LINES_OF_STREAMS}\""), &one_per_line(&streams)?, 1)
        .replacen(&format!("\"{LINES_OF_RUNS}\""), &one_per_line(&runs)?, 1);
    Ok(text + "\n")
}

/// Placeholders of [`json`]'s long arrays in the indented document.
const LINES_OF_STREAMS: &str = "@streams@";
const LINES_OF_RUNS: &str = "@runs@";

/// A JSON array at the document's second level with one compact element per line.
fn one_per_line<T: Serialize>(items: &[T]) -> anyhow::Result<String> {
    let lines = items
        .iter()
        .map(|x| Ok(format!("    {}", serde_json::to_string(x)?)))
        .collect::<anyhow::Result<Vec<_>>>()?;
    Ok(if lines.is_empty() { "[]".into() } else { format!("[\n{}\n  ]", lines.join(",\n")) })
}

/// Compares the quick study's runs, published-θ rows and demonstration streams with the
/// rows of the same id in the committed full JSON `text`.
fn check_subset(text: &str, s: &Study) -> Result<(), String> {
    let committed: serde_json::Value = serde_json::from_str(text)
        .map_err(|e| format!("the committed JSON does not parse: {e}"))?;
    let all: Vec<&RunRow> = s.runs.iter().chain(&s.maxent_runs).chain(&s.variant_runs).collect();
    let fresh_runs = serde_json::to_value(&all).map_err(|e| e.to_string())?;
    let fresh_theta = serde_json::to_value(&s.paper_theta).map_err(|e| e.to_string())?;
    let fresh_baselines = serde_json::to_value(&s.baselines).map_err(|e| e.to_string())?;
    let mut compared = 0;
    let keyed =
        [("runs", &fresh_runs), ("paper_theta", &fresh_theta), ("baselines", &fresh_baselines)];
    for (key, fresh) in keyed {
        let old = committed[key].as_array().ok_or(format!("no `{key}` in the committed JSON"))?;
        for row in fresh.as_array().into_iter().flatten() {
            let id = row["id"].as_str().unwrap_or_default();
            let Some(old_row) = old.iter().find(|r| r["id"].as_str() == Some(id)) else {
                return Err(format!("{key}: no row `{id}` in the committed JSON"));
            };
            let a = serde_json::to_string_pretty(old_row).map_err(|e| e.to_string())?;
            let b = serde_json::to_string_pretty(row).map_err(|e| e.to_string())?;
            compare::compare_json(&a, &b).map_err(|e| format!("{key} row `{id}`: {e}"))?;
            compared += 1;
        }
    }
    let old = committed["demonstrations"].as_array().ok_or("no `demonstrations`")?;
    for st in &s.streams {
        let (id, d) = (st.id(), &st.demos);
        let old_stream = old
            .iter()
            .find(|r| r["id"].as_str() == Some(id.as_str()))
            .ok_or(format!("demonstrations: no stream `{id}`"))?;
        let fresh: Vec<mdp::TrajectoryRecord> =
            d.iter().map(|t| t.to_record(&s.world_task(st.world).mdp)).collect();
        let fresh = serde_json::to_value(&fresh).map_err(|e| e.to_string())?;
        let old_prefix: Vec<&serde_json::Value> =
            old_stream["trajectories"].as_array().into_iter().flatten().take(d.len()).collect();
        if serde_json::to_value(&old_prefix).map_err(|e| e.to_string())? != fresh {
            return Err(format!("demonstrations of `{id}` differ"));
        }
    }
    if compared == 0 {
        return Err("nothing compared".into());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A tiny study: one seed of each expert, counts 1 and 2, one μ, a few iterations.
    fn tiny() -> Config {
        // Not the quick subset's reductions: the full study's runs on fewer sets.
        let mut cfg = Config::quick();
        cfg.quick = false;
        cfg.worlds = vec![World::Paper, World::Frozenlake];
        cfg.seeds = vec![1];
        cfg.counts = vec![1, 2];
        cfg.mus = vec![0.01];
        cfg.paper_gradient_count = 2;
        cfg.budget = Budget::quick();
        cfg
    }

    #[test]
    fn a_study_regenerates_identically_and_the_subset_check_catches_a_perturbed_run() {
        let fixtures = crate::workspace_root().join("fixtures/paper");
        let cfg = tiny();
        let s = study(&fixtures, &cfg, Progress::Hidden).unwrap();
        // 2 experts × 2 counts × (2 + 1) (case, μ) × 2 procedures, + 2 × 3 paper-gradient.
        assert_eq!(s.runs.len(), 2 * 2 * 3 * 2 + 2 * 3);
        // MaxEnt: 2 experts × 2 counts × (Case 2 + Case 3 at one μ), converged.
        assert_eq!(s.maxent_runs.len(), 2 * 2 * 2);
        // Variants on the paper's sets: 2 procedures × (Case 2 absorbing + Case 3 at one μ
        // in 3 variants) + 3 λ, and Figure 4's task (2 procedures) at count 2; FrozenLake's
        // 2 sets per expert: its base runs (Cases 2, 3 × 2 procedures), MaxEnt's 2 and the
        // same 11 variants.
        let paper_variants = 2 * (11 + 13);
        assert_eq!(s.variant_runs.len(), paper_variants + 4 * (4 + 2 + 11));
        assert!(
            s.variant_runs
                .iter()
                .filter(|r| r.world == World::Frozenlake)
                .all(|r| r.fit.id.starts_with("frozenlake-"))
        );
        // Baselines: each expert in each world, cloning on each of the 8 sets.
        assert_eq!(s.baselines.len(), 2 * 2 + 8);
        assert!(s.maxent_runs.iter().all(|r| r.fit.id.ends_with("-maxent")));
        assert_eq!(s.paper_theta.len(), 2 * 2 * 3);
        let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
        let files = write(&s, a.path()).unwrap();
        assert!(files.contains(&"robustness.json".to_string()));
        assert!(files.iter().any(|f| f.starts_with("robustness-policy-case2")));
        // Every claim of the table is checked, each on at least one line.
        let md = std::fs::read_to_string(a.path().join("robustness.md")).unwrap();
        for claim in &claims::CLAIMS {
            assert!(md.contains(&format!("- *{}*", claim.says)), "{}", claim.says);
        }
        let again = study(&fixtures, &cfg, Progress::Hidden).unwrap();
        let files_b = write(&again, b.path()).unwrap();
        assert_eq!(files, files_b);
        for f in &files {
            compare::compare_file(a.path(), b.path(), f).unwrap();
        }
        // The report rebuilt from the JSON alone is the same report.
        let c = tempfile::tempdir().unwrap();
        let back = from_json(&fixtures, &a.path().join("robustness.json"), &cfg).unwrap();
        assert_eq!(write(&back, c.path()).unwrap(), files);
        for f in &files {
            compare::compare_file(a.path(), c.path(), f).unwrap();
        }
        assert!(from_json(&fixtures, &a.path().join("robustness.json"), &Config::quick()).is_err());
        // The subset check on a smaller study (count 1 only) passes against the larger.
        let text = std::fs::read_to_string(a.path().join("robustness.json")).unwrap();
        let mut small_cfg = cfg.clone();
        small_cfg.counts = vec![1];
        let small = study(&fixtures, &small_cfg, Progress::Hidden).unwrap();
        check_subset(&text, &small).unwrap();
        // A perturbed min in the committed copy is caught, with the row's id.
        let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
        let k = v["runs"].as_array().unwrap().iter().position(|r| r["count"] == 1).unwrap();
        let m = v["runs"][k]["mean"].as_f64().unwrap();
        v["runs"][k]["mean"] = serde_json::json!(m + 1e-3);
        let e = check_subset(&serde_json::to_string(&v).unwrap(), &small).unwrap_err();
        assert!(e.contains(v["runs"][k]["id"].as_str().unwrap()) && e.contains("mean"), "{e}");
        // A missing row is an error too.
        v["runs"].as_array_mut().unwrap().remove(k);
        let e = check_subset(&serde_json::to_string(&v).unwrap(), &small).unwrap_err();
        assert!(e.contains("no row"), "{e}");
    }

    #[test]
    fn the_quick_set_is_a_subset_of_the_full_study() {
        let (q, f) = (Config::quick(), Config::full());
        assert!(q.seeds.iter().all(|s| f.seeds.contains(s)));
        assert!(q.counts.iter().all(|c| f.counts.contains(c)));
        assert!(q.counts.contains(&f.paper_gradient_count));
        // The MaxEnt rows are recomputed by --check --quick too.
        assert!(q.maxent && f.maxent);
        assert_eq!((q.mus.clone(), q.experts.clone()), (f.mus.clone(), f.experts.clone()));
        assert_eq!(f.counts, [1, 2, 4, 8, 16]);
        // Every world's quick sets and procedures are among the full study's.
        assert_eq!(q.worlds, f.worlds);
        for w in &f.worlds {
            assert!(w.counts(&q).iter().all(|n| w.counts(&f).contains(n)), "{w:?}");
            assert!(w.procedures(&q).iter().all(|p| w.procedures(&f).contains(p)), "{w:?}");
            assert!(!w.counts(&q).is_empty());
        }
    }
}
