//! `cargo xtask reproduce-paper [--check] [--quick] [--out DIR]`: the paper's Figures 3,
//! 4 and 5 on `fixtures/paper/`, written to `docs/results/` as Markdown tables, JSON and
//! SVG pictures (see `docs/results/README.md` for the index).
//!
//! Configurations, all from θ = 0 unless stated: the paper procedure (gradient descent,
//! fixed step 0.01, at most 2000 iterations, with the paper's or the exact gradient) and
//! converged (L-BFGS, exact gradient), as [`crate::study::Procedure`] describes them.
//!
//! `--check` regenerates into a temporary folder and compares with the committed files
//! ([`crate::study::compare`]: numbers with |a − b| ≤ 1e-6·max(1, |a|), timings excluded). Every file
//! is written to a temporary name and renamed.

pub(crate) mod ltlf;
pub(crate) mod maxent;
pub(crate) mod readme;
pub(crate) mod tables;

use crate::study::{
    self, Budget, FitRecord, Fitted, PAPER, PROCEDURES, Paper, Procedure, Progress, Spec, compare,
};
use anyhow::{Context, bail};
use app::files::write_atomic;
use app::render::{self, SweepPoint};
use irl::Case;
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
    /// How long the procedures run.
    pub budget: Budget,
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
        Self { budget: Budget::full(), mus, seeds: vec![1, 2, 3], quick: false }
    }

    /// The reduced configuration (`--quick`).
    pub fn quick() -> Self {
        Self { budget: Budget::quick(), mus: vec![0.0, 0.01, 1.0], seeds: vec![1], quick: true }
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
        compare::check_dir(&out, tmp.path(), &files, NOT_UP_TO_DATE)?;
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
/// A cell of a satisfaction table: ȳ for a cell of S_I, or the map's mark for the others.
#[derive(Clone, Debug, Serialize)]
#[serde(untagged)]
pub(crate) enum CellValue {
    Value(f64),
    Mark(String),
}

/// One run of a figure as written to its JSON: the studies' record of the fit and what
/// the figures add (θ₀'s seed, the formulas, P_max and the grid of ȳ).
#[derive(Clone, Debug, Serialize)]
pub(crate) struct RunRecord {
    #[serde(flatten)]
    pub(crate) fit: FitRecord,
    /// The seed of a random θ₀ (Figure 5), none for θ₀ = 0.
    pub(crate) seed: Option<u64>,
    pub(crate) learn_formula: Option<String>,
    pub(crate) eval_formula: String,
    pub(crate) evaluations: usize,
    /// P_max, the best achievable satisfaction (`solvers::reach`, ε = 1e-9), min and
    /// mean over S_I, and min over S_I of ȳ / P_max.
    pub(crate) p_max_min: f64,
    pub(crate) p_max_mean: f64,
    pub(crate) worst_ratio: f64,
    /// Under finite-trace semantics, the largest probability over S_I that the episode
    /// never ends (never enters a terminal state) under the learned policy; absent for a
    /// co-safe task, so that its records keep their bytes.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) never_ends_max: Option<f64>,
    /// Rows of the grid, top first: ȳ per cell, `R`/`Y` for cells outside S_I.
    pub(crate) grid: Vec<Vec<CellValue>>,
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
/// Learns one run of a figure and judges it: P_max over S_I and ȳ over the grid.
fn fit(paper: &Paper, spec: &Spec, cfg: &Config) -> anyhow::Result<RunRecord> {
    let Fitted { record, result: r, learner } = study::fit(&paper.task, spec, &cfg.budget)?;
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
    // Under LTLf only (a co-safe product has no such number): the probability of never
    // ending, from `ltl-irl evaluate`'s evaluation of the learned policy.
    let never_ends_max = match ep.dfa().semantics() {
        ltl::Semantics::CoSafe => None,
        ltl::Semantics::Finite => irl::evaluate_policy(ep, &r.policy, &Default::default())
            .with_context(|| format!("{}: evaluating the learned policy", spec.id))?
            .never_ends
            .map(|(never, _)| ep.mdp().initial().map(|i| never[i]).fold(0.0, f64::max)),
    };
    Ok(RunRecord {
        fit: record,
        seed: spec.seed,
        learn_formula: r.learn_formula,
        eval_formula: r.eval_formula,
        evaluations: r.evaluations,
        p_max_min,
        p_max_mean,
        worst_ratio,
        never_ends_max,
        grid: grid(paper, &r.satisfaction.per_initial),
    })
}

/// The rows of the grid, top first: ȳ of `per_initial` in the cells of S_I, the map's
/// mark in the others.
fn grid(paper: &Paper, per_initial: &[(String, f64)]) -> Vec<Vec<CellValue>> {
    let index = paper.task.mdp.state_index();
    let mut cells: Vec<Option<f64>> = vec![None; paper.grid.n_states()];
    for (name, y) in per_initial {
        if let Some(s) = index.get(name.as_str()) {
            cells[s.idx()] = Some(*y);
        }
    }
    (0..paper.grid.n_rows())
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
        .collect()
}

/// Generates every result file into `out` (which must exist) and returns their names.
pub fn generate(
    fixtures: &Path,
    out: &Path,
    cfg: &Config,
    progress: Progress,
) -> anyhow::Result<Vec<String>> {
    let start = Instant::now();
    let paper = study::load(fixtures)?;
    let ltlf_tasks = ltlf::load(fixtures)?;
    let mut g = Generation { paper: &paper, cfg, progress, out, files: Vec::new() };
    let (fig3, fig3_seconds) = g.figure3()?;
    let (fig4, fig4_seconds) = g.figure4(&fig3)?;
    let (fig5, fig5_seconds) = g.figure5()?;
    let maxent_seconds = g.maxent()?;
    let ltlf_seconds = g.ltlf(&ltlf_tasks)?;
    let total = start.elapsed().as_secs_f64();
    let mut names: Vec<String> = figure_names();
    names.extend(maxent::names(&paper));
    names.extend(ltlf::names(&ltlf_tasks));
    names.push("README.md".into());
    g.emit("README.md".into(), readme_md(&paper, &fig3, &fig4, &fig5, cfg, &names, total))?;
    eprintln!(
        "reproduce-paper: Figure 3 {fig3_seconds:.1} s, Figure 4 {fig4_seconds:.1} s, Figure 5 \
         {fig5_seconds:.1} s, MaxEnt (not in the paper) {maxent_seconds:.1} s, LTLf (not in the \
         paper) {ltlf_seconds:.1} s, total {total:.1} s on {} cores",
        study::cores()
    );
    Ok(g.files)
}

/// One generation of the results: what every figure reads, and the files written so far
/// (in the order written).
struct Generation<'a> {
    paper: &'a Paper,
    cfg: &'a Config,
    progress: Progress,
    out: &'a Path,
    files: Vec<String>,
}

impl Generation<'_> {
    /// Writes the file `name` into the folder.
    fn emit(&mut self, name: String, text: String) -> anyhow::Result<()> {
        write_atomic(&self.out.join(&name), &text)?;
        self.files.push(name);
        Ok(())
    }

    /// Runs the specs in parallel, in order, with a progress bar; their runs and the
    /// seconds they took together.
    fn fit_all(&self, specs: &[Spec], stage: &str) -> anyhow::Result<(Vec<RunRecord>, f64)> {
        self.fit_all_on(self.paper, specs, stage)
    }

    /// [`Generation::fit_all`] on another task than the paper's.
    fn fit_all_on(
        &self,
        paper: &Paper,
        specs: &[Spec],
        stage: &str,
    ) -> anyhow::Result<(Vec<RunRecord>, f64)> {
        let t = Instant::now();
        let cfg = self.cfg;
        let runs =
            study::fit_in_parallel(specs, stage, self.progress, |s| &s.id, |s| fit(paper, s, cfg))?;
        Ok((runs, t.elapsed().as_secs_f64()))
    }

    /// The heat map of a run with the task's demonstrations.
    fn heatmap(&self, r: &RunRecord, title: &str) -> String {
        heatmap_of(self.paper, r, title)
    }

    /// Figure 3: the three cases under the three procedures.
    fn figure3(&mut self) -> anyhow::Result<(Vec<RunRecord>, f64)> {
        let (paper, cfg) = (self.paper, self.cfg);
        let specs: Vec<Spec> = [Case::One, Case::Two, Case::Three]
            .into_iter()
            .flat_map(|case| {
                PROCEDURES.map(|p| Spec::new(format!("case{}-{}", case.number(), p.key()), case, p))
            })
            .collect();
        let (fig3, seconds) = self.fit_all(&specs, "Figure 3")?;
        for r in &fig3 {
            let title = format!(
                "Figure 3 — Case {}, {}",
                r.fit.case,
                Procedure::of(&r.fit.procedure).short()
            );
            self.emit(format!("figure3-{}.svg", r.fit.id), self.heatmap(r, &title))?;
        }
        let experts = tables::expert_rows(&paper.task)?;
        self.emit("figure3.md".into(), figure3_md(paper, &fig3, &experts, cfg, seconds))?;
        self.emit("figure3.json".into(), json(paper, cfg, "figure3", &fig3, seconds)?)?;
        Ok((fig3, seconds))
    }

    /// Figure 4: Case 3 learned without φ_safe, judged by φ_cs.
    fn figure4(&mut self, fig3: &[RunRecord]) -> anyhow::Result<(Vec<RunRecord>, f64)> {
        let (paper, cfg) = (self.paper, self.cfg);
        let specs: Vec<Spec> = PROCEDURES
            .map(|p| Spec {
                learn_formula: Some(paper.no_safe.clone()),
                ..Spec::new(format!("case3-{}", p.key()), Case::Three, p)
            })
            .into_iter()
            .collect();
        let (fig4, seconds) = self.fit_all(&specs, "Figure 4")?;
        for r in &fig4 {
            let title = format!(
                "Figure 4 — Case 3 without φ_safe, judged by φ_cs, {}",
                Procedure::of(&r.fit.procedure).short()
            );
            self.emit(format!("figure4-{}.svg", r.fit.procedure), self.heatmap(r, &title))?;
        }
        self.emit("figure4.md".into(), figure4_md(paper, &fig4, fig3, cfg, seconds))?;
        self.emit("figure4.json".into(), json(paper, cfg, "figure4", &fig4, seconds)?)?;
        Ok((fig4, seconds))
    }

    /// Figure 5: Case 3 converged against μ, from seeded random θ₀.
    fn figure5(&mut self) -> anyhow::Result<(Vec<RunRecord>, f64)> {
        let (paper, cfg) = (self.paper, self.cfg);
        let specs: Vec<Spec> = cfg
            .mus
            .iter()
            .flat_map(|&mu| {
                cfg.seeds.iter().map(move |&seed| Spec {
                    mu: Some(mu),
                    seed: Some(seed),
                    ..Spec::new(format!("mu{mu:.3e}-seed{seed}"), Case::Three, Procedure::Converged)
                })
            })
            .collect();
        let (fig5, seconds) = self.fit_all(&specs, "Figure 5")?;
        let points: Vec<SweepPoint> = cfg
            .mus
            .iter()
            .map(|&mu| {
                let runs: Vec<&FitRecord> =
                    fig5.iter().map(|r| &r.fit).filter(|r| r.mu == mu).collect();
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
        self.emit("figure5.svg".into(), render::line_plot_svg(&points, &title))?;
        self.emit("figure5.md".into(), figure5_md(&fig5, cfg, seconds))?;
        self.emit("figure5.json".into(), json(paper, cfg, "figure5", &fig5, seconds)?)?;
        Ok((fig5, seconds))
    }

    /// Not in the paper: Figure 3's converged runs and Case 3 at several μ under the
    /// maximum causal entropy model, beside the same runs under the paper's model
    /// (`maxent.{md,json}` and a heat map per run); the seconds they took.
    fn maxent(&mut self) -> anyhow::Result<f64> {
        let paper = self.paper;
        let (runs, seconds) = self.fit_all(&maxent::specs(paper, true), "MaxEnt")?;
        let (boltzmann, _) = self.fit_all(&maxent::specs(paper, false), "Boltzmann")?;
        for r in &runs {
            let title = format!("Not in the paper: {}", maxent::title(r));
            self.emit(format!("{}.svg", r.fit.id), self.heatmap(r, &title))?;
        }
        self.emit("maxent.md".into(), maxent::markdown(paper, &runs, &boltzmann, self.cfg))?;
        self.emit(
            "maxent.json".into(),
            maxent::json(paper, self.cfg, &runs, &boltzmann, seconds)?,
        )?;
        Ok(seconds)
    }

    /// Not in the paper: Cases 2 and 3 converged under finite-trace semantics on the
    /// paper's map (Case 3 at several μ) beside the same runs of the co-safe task, and the
    /// response task's (`ltlf.{md,json}` and a heat map per LTLf run); the seconds they took.
    fn ltlf(&mut self, tasks: &ltlf::Tasks) -> anyhow::Result<f64> {
        let (paper, cfg) = (self.paper, self.cfg);
        let (runs, s1) = self.fit_all_on(&tasks.ltlf, &ltlf::ltlf_specs(tasks), "LTLf")?;
        let (co_safe, _) = self.fit_all(&ltlf::co_safe_specs(tasks), "co-safe")?;
        let (response, s2) =
            self.fit_all_on(&tasks.response, &ltlf::response_specs(), "response")?;
        for r in &runs {
            let title = format!("Not in the paper: {}", ltlf::title(r, "paper's map"));
            self.emit(format!("{}.svg", r.fit.id), heatmap_of(&tasks.ltlf, r, &title))?;
        }
        for r in &response {
            let title = format!("Not in the paper: {}", ltlf::title(r, "response task"));
            self.emit(format!("{}.svg", r.fit.id), heatmap_of(&tasks.response, r, &title))?;
        }
        let md = ltlf::markdown(paper, tasks, &runs, &co_safe, &response, cfg);
        self.emit("ltlf.md".into(), md)?;
        let json = ltlf::json(tasks, cfg, &runs, &co_safe, &response, s1 + s2)?;
        self.emit("ltlf.json".into(), json)?;
        Ok(s1 + s2)
    }
}

/// The heat map of a run on `paper`'s grid with its demonstrations.
fn heatmap_of(paper: &Paper, r: &RunRecord, title: &str) -> String {
    render::task_svg(&paper.grid, &paper.task.demonstrations, Some(&r.values()), title)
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
        // 9 + 3 heatmaps, figure5.svg, three .md, three .json, then MaxEnt's five heat
        // maps, .md and .json, LTLf's four + two heat maps, .md and .json, README.md.
        assert_eq!(files.len(), 9 + 3 + 1 + 3 + 3 + 5 + 2 + 6 + 2 + 1);
        let mut listed = figure_names();
        listed.extend(maxent::names(&study::load(&fixtures()).unwrap()));
        listed.extend(ltlf::names(&ltlf::load(&fixtures()).unwrap()));
        listed.push("README.md".into());
        assert_eq!(files, listed, "the README's index lists what is written");
        // The paper's model is not named in its records (their bytes as before the
        // second model); the MaxEnt records name theirs.
        let runs = |f: &str, key: &str| -> Vec<serde_json::Value> {
            let text = std::fs::read_to_string(a.path().join(f)).unwrap();
            let v: serde_json::Value = serde_json::from_str(&text).unwrap();
            v[key].as_array().unwrap().clone()
        };
        assert!(runs("figure3.json", "runs").iter().all(|r| r.get("policy_model").is_none()));
        assert!(
            runs("maxent.json", "boltzmann_runs").iter().all(|r| r.get("policy_model").is_none())
        );
        let maxent = runs("maxent.json", "runs");
        assert_eq!(maxent.len(), 5);
        assert!(maxent.iter().all(|r| r["policy_model"] == "maxent"));
        // Co-safe records do not name their semantics (their bytes as before LTLf); the
        // LTLf records name theirs and give the probability of never ending.
        assert!(runs("figure3.json", "runs").iter().all(|r| r.get("semantics").is_none()));
        assert!(runs("figure3.json", "runs").iter().all(|r| r.get("never_ends_max").is_none()));
        let co_safe = runs("ltlf.json", "co_safe_runs");
        assert!(co_safe.iter().all(|r| r.get("semantics").is_none()));
        for key in ["runs", "response_runs"] {
            let ltlf = runs("ltlf.json", key);
            assert!(ltlf.iter().all(|r| r["semantics"] == "ltlf"), "{key}");
            assert!(ltlf.iter().all(|r| r["never_ends_max"].is_f64()), "{key}");
        }
        assert_eq!(runs("ltlf.json", "runs").len(), 4);
        assert_eq!(co_safe.len(), 4);
        assert_eq!(runs("ltlf.json", "response_runs").len(), 2);
        let again = generate(&fixtures(), b.path(), &cfg, Progress::Hidden).unwrap();
        assert_eq!(files, again);
        compare::check_dir(a.path(), b.path(), &files, NOT_UP_TO_DATE).unwrap();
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
        let e =
            compare::check_dir(a.path(), b.path(), &files, NOT_UP_TO_DATE).unwrap_err().to_string();
        assert!(e.starts_with(NOT_UP_TO_DATE), "{e}");
        assert!(e.contains("figure3.json") && e.contains("$.runs[0].j_mle"), "{e}");
        // Within the tolerance it passes again.
        v["runs"][0]["j_mle"] = serde_json::json!(j * (1.0 + 1e-9));
        std::fs::write(&path, serde_json::to_string_pretty(&v).unwrap()).unwrap();
        compare::check_dir(a.path(), b.path(), &files, NOT_UP_TO_DATE).unwrap();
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
    }
}
