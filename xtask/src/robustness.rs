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

mod claims;
mod maxent;
mod plots;
mod report;

use crate::study::{self, Budget, FitRecord, Paper, Procedure, Progress, Spec, compare};
use anyhow::{Context, bail};
use irl::{Case, FitOptions, Learner, PolicyModel, Wanted};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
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
                 at log|A|/(1-gamma)); draws of at most 40 steps from uniform cells of S_I, \
                 kept when they satisfy phi (ChaCha8 from the seed)"
            }
        }
    }

    /// `n` demonstrations from `seed`.
    fn draw(
        self,
        task: &irl::LoadedTask,
        n: usize,
        seed: u64,
    ) -> anyhow::Result<Vec<mdp::Trajectory>> {
        Ok(match self {
            ExpertKind::ShortestPath => mdp::expert::Expert::paper().randomised(task, n, seed)?,
            ExpertKind::Boltzmann => irl::Boltzmann::default().demonstrations(task, n, seed)?,
        })
    }
}

/// How much to run.
#[derive(Clone, Debug)]
pub struct Config {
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
            experts: vec![ExpertKind::ShortestPath, ExpertKind::Boltzmann],
            seeds: (1..=FULL_SEEDS).collect(),
            counts: vec![1, 2, 4, 8, 16],
            mus: vec![0.01, 0.1, 1.0],
            paper_gradient_count: 4,
            budget: Budget::full(),
            maxent: true,
            quick: false,
        }
    }

    /// The quick subset of [`Config::full`] (seeds 1 and 2, counts 1 and 4).
    pub fn quick() -> Self {
        Self { seeds: vec![1, 2], counts: vec![1, 4], quick: true, ..Self::full() }
    }

    /// The largest count (the length of each stream).
    fn max_count(&self) -> usize {
        self.counts.iter().copied().max().unwrap_or(0)
    }
}

/// One demonstration set: the first `count` of an (expert, seed) stream.
#[derive(Clone, Debug)]
pub(crate) struct DemoSet {
    pub(crate) expert: ExpertKind,
    pub(crate) seed: u64,
    pub(crate) count: usize,
}

impl DemoSet {
    fn id(&self) -> String {
        format!("{}-s{}-n{}", self.expert.key(), self.seed, self.count)
    }
}

/// One stream of demonstrations as written to JSON.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct StreamRecord {
    pub(crate) id: String,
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
    pub(crate) streams: Vec<(ExpertKind, u64, Vec<mdp::Trajectory>)>,
    /// The runs under the paper's model (Eq. 3), which every section but MaxEnt's reads.
    pub(crate) runs: Vec<RunRow>,
    /// The runs under the maximum causal entropy model ([`maxent`]); in the JSON after
    /// `runs` in the same array, told apart by their `policy_model`.
    pub(crate) maxent_runs: Vec<RunRow>,
    pub(crate) paper_theta: Vec<PaperThetaRow>,
    pub(crate) seconds: f64,
}

impl Study {
    /// The task with the demonstrations of `set`.
    pub(crate) fn paper_for(&self, set: &DemoSet) -> Paper {
        let demos = self
            .streams
            .iter()
            .find(|(e, s, _)| *e == set.expert && *s == set.seed)
            .map(|(_, _, d)| d[..set.count.min(d.len())].to_vec())
            .unwrap_or_default();
        self.paper.with_demos(demos)
    }
}

/// (case, μ) of the runs of one set: Cases 1 and 2 (μ unused), Case 3 at each μ.
fn cases(cfg: &Config) -> Vec<(Case, Option<f64>)> {
    let mut v = vec![(Case::One, None), (Case::Two, None)];
    v.extend(cfg.mus.iter().map(|&mu| (Case::Three, Some(mu))));
    v
}

/// (case, μ) of the MaxEnt runs of one set: Case 2, and Case 3 at each μ (none without
/// `cfg.maxent`).
fn maxent_cases(cfg: &Config) -> Vec<(Case, Option<f64>)> {
    if !cfg.maxent {
        return Vec::new();
    }
    let mut v = vec![(Case::Two, None)];
    v.extend(cfg.mus.iter().map(|&mu| (Case::Three, Some(mu))));
    v
}

/// The id of a run under the MaxEnt model: [`run_id`]'s with `-maxent`.
pub(crate) fn maxent_run_id(set: &DemoSet, case: u8, procedure: &str, mu: f64) -> String {
    format!("{}-maxent", run_id(set, case, procedure, mu))
}

/// The id of a run.
pub(crate) fn run_id(set: &DemoSet, case: u8, procedure: &str, mu: f64) -> String {
    if case == 3 {
        format!("{}-case3-{procedure}-mu{mu}", set.id())
    } else {
        format!("{}-case{case}-{procedure}", set.id())
    }
}

/// Runs the study.
pub(crate) fn study(fixtures: &Path, cfg: &Config, progress: Progress) -> anyhow::Result<Study> {
    let start = Instant::now();
    let paper = study::load(fixtures)?;
    let mut streams = Vec::new();
    for &e in &cfg.experts {
        for &seed in &cfg.seeds {
            let d = e
                .draw(&paper.task, cfg.max_count(), seed)
                .with_context(|| format!("{} seed {seed}: drawing demonstrations", e.key()))?;
            streams.push((e, seed, d));
        }
    }
    let mut sets = Vec::new();
    for &expert in &cfg.experts {
        for &seed in &cfg.seeds {
            for &count in &cfg.counts {
                sets.push(DemoSet { expert, seed, count });
            }
        }
    }
    let mut jobs: Vec<(usize, Spec)> = Vec::new();
    for (k, set) in sets.iter().enumerate() {
        for (case, mu) in cases(cfg) {
            let mut procedures = vec![Procedure::Exact, Procedure::Converged];
            if set.count == cfg.paper_gradient_count {
                procedures.insert(0, Procedure::Paper);
            }
            for p in procedures {
                let id = run_id(set, case.number(), p.key(), mu.unwrap_or(0.0));
                jobs.push((
                    k,
                    Spec {
                        id,
                        case,
                        learn_formula: None,
                        procedure: p,
                        mu,
                        seed: None,
                        policy_model: None,
                    },
                ));
            }
        }
    }
    // The MaxEnt runs after all of the paper's model, so that those keep their order.
    let n_boltzmann = jobs.len();
    for (k, set) in sets.iter().enumerate() {
        for (case, mu) in maxent_cases(cfg) {
            let p = Procedure::Converged;
            let id = maxent_run_id(set, case.number(), p.key(), mu.unwrap_or(0.0));
            let policy_model = Some(PolicyModel::MaxEnt);
            let spec =
                Spec { id, case, learn_formula: None, procedure: p, mu, seed: None, policy_model };
            jobs.push((k, spec));
        }
    }
    let partial = Study {
        paper,
        cfg: cfg.clone(),
        streams,
        runs: vec![],
        maxent_runs: vec![],
        paper_theta: vec![],
        seconds: 0.0,
    };
    let papers: Vec<Paper> = sets.iter().map(|s| partial.paper_for(s)).collect();
    let mut runs = study::fit_in_parallel(
        &jobs,
        "runs",
        progress,
        |(_, spec)| &spec.id,
        |(k, spec)| {
            let f = study::fit(&papers[*k], spec, &cfg.budget)?;
            Ok(row(&sets[*k], &papers[*k], f.record))
        },
    )?;
    let paper_theta: Vec<PaperThetaRow> = sets
        .par_iter()
        .zip(&papers)
        .map(|(set, p)| published_theta(set, p, cfg))
        .collect::<anyhow::Result<Vec<Vec<_>>>>()?
        .into_iter()
        .flatten()
        .collect();
    let maxent_runs = runs.split_off(n_boltzmann);
    Ok(Study { seconds: start.elapsed().as_secs_f64(), runs, maxent_runs, paper_theta, ..partial })
}

/// The row of the run `fit` on `set`.
fn row(set: &DemoSet, paper: &Paper, fit: FitRecord) -> RunRow {
    RunRow {
        fit,
        expert: set.expert,
        seed: set.seed,
        count: set.count,
        demonstrations: paper.task.demonstrations.iter().map(|d| d.name.clone()).collect(),
        gamma: paper.task.settings.gamma,
        theta0: "zeros".into(),
    }
}

/// The paper's published θ of each case (paper notes, "What the paper reports") judged on
/// one set: its J_mle there and its satisfaction.
fn published_theta(
    set: &DemoSet,
    paper: &Paper,
    cfg: &Config,
) -> anyhow::Result<Vec<PaperThetaRow>> {
    let mut out = Vec::new();
    for (case_n, _, _, theta) in study::PAPER {
        let case = Case::from_number(case_n)?;
        let learner = Learner::new(&paper.task, case, None, None, None)
            .with_context(|| format!("{}: the published θ of Case {case_n}", set.id()))?;
        let opts: FitOptions = Procedure::Converged.options(&paper.task, &cfg.budget);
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
        "robustness: {} runs (and {} under MaxEnt) on {} sets in {:.1} s on {} cores",
        s.runs.len(),
        s.maxent_runs.len(),
        cfg.experts.len() * cfg.seeds.len() * cfg.counts.len(),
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
                "{}: the quick subset's {} runs ({} under MaxEnt) agree",
                path.display(),
                s.runs.len() + s.maxent_runs.len(),
                s.maxent_runs.len()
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
        && c["maxent"] == maxent::config_json(cfg);
    if !same {
        bail!(
            "{}: written with another configuration; run `cargo xtask robustness`",
            path.display()
        );
    }
    let paper = study::load(fixtures)?;
    let field =
        |k: &str| v.get(k).cloned().with_context(|| format!("{}: no `{k}`", path.display()));
    let streams: Vec<StreamRecord> = serde_json::from_value(field("demonstrations")?)?;
    let streams = streams
        .iter()
        .map(|st| {
            let d = st
                .trajectories
                .iter()
                .map(|t| mdp::Trajectory::from_record(t, &paper.task.mdp))
                .collect::<Result<Vec<_>, _>>()?;
            Ok((st.expert, st.seed, d))
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    let all: Vec<RunRow> = serde_json::from_value(field("runs")?)?;
    let (maxent_runs, runs): (Vec<RunRow>, Vec<RunRow>) =
        all.into_iter().partition(|r| r.fit.policy_model == PolicyModel::MaxEnt);
    Ok(Study {
        paper,
        cfg: cfg.clone(),
        streams,
        runs,
        maxent_runs,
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
        .map(|(e, seed, d)| StreamRecord {
            id: format!("{}-s{seed}", e.key()),
            expert: *e,
            seed: *seed,
            trajectories: d.iter().map(|t| t.to_record(&s.paper.task.mdp)).collect(),
        })
        .collect();
    let v = serde_json::json!({
        "generated_by": if cfg.quick { "cargo xtask robustness --quick" } else { "cargo xtask robustness" },
        "quick": cfg.quick,
        "task": "fixtures/paper/task.ron",
        "formula": s.paper.task.formula,
        "gamma": s.paper.task.settings.gamma,
        "config": {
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
        },
        "experts": cfg.experts.iter().map(|e| serde_json::json!({"name": e.key(), "description": e.describe()})).collect::<Vec<_>>(),
        "demonstrations": streams,
        "total_seconds": s.seconds,
        "summary": summary.rows,
        "ordering": summary.ordering,
        "worst_cells": summary.worst,
        "paper_theta": s.paper_theta,
        "maxent_summary": summary.maxent.rows,
        "side_information": summary.maxent.side,
        "runs": s.runs.iter().chain(&s.maxent_runs).collect::<Vec<_>>(),
    });
    let mut text = serde_json::to_string_pretty(&v)?;
    text.push('\n');
    Ok(text)
}

/// Compares the quick study's runs, published-θ rows and demonstration streams with the
/// rows of the same id in the committed full JSON `text`.
fn check_subset(text: &str, s: &Study) -> Result<(), String> {
    let committed: serde_json::Value = serde_json::from_str(text)
        .map_err(|e| format!("the committed JSON does not parse: {e}"))?;
    let all: Vec<&RunRow> = s.runs.iter().chain(&s.maxent_runs).collect();
    let fresh_runs = serde_json::to_value(&all).map_err(|e| e.to_string())?;
    let fresh_theta = serde_json::to_value(&s.paper_theta).map_err(|e| e.to_string())?;
    let mut compared = 0;
    for (key, fresh) in [("runs", &fresh_runs), ("paper_theta", &fresh_theta)] {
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
    for (e, seed, d) in &s.streams {
        let id = format!("{}-s{seed}", e.key());
        let old_stream = old
            .iter()
            .find(|r| r["id"].as_str() == Some(id.as_str()))
            .ok_or(format!("demonstrations: no stream `{id}`"))?;
        let fresh: Vec<mdp::TrajectoryRecord> =
            d.iter().map(|t| t.to_record(&s.paper.task.mdp)).collect();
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
        let mut cfg = Config::quick();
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
    }
}
