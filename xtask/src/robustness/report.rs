//! The robustness study's summary (quartiles over seeds, the Case 1 < 2 < 3 ordering,
//! where the worst cells are) and its Markdown report with the claims.

use super::*;
use crate::study::{TIE, sig};
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// Quartiles of a sample (linear interpolation between order statistics).
#[derive(Copy, Clone, Debug, Serialize)]
pub(crate) struct Quartiles {
    pub(crate) q1: f64,
    pub(crate) median: f64,
    pub(crate) q3: f64,
}

impl Quartiles {
    /// Of the finite values of `v` (NaN when there are none).
    pub(crate) fn of(v: &[f64]) -> Self {
        let mut f: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
        f.sort_by(f64::total_cmp);
        let at = |p: f64| -> f64 {
            if f.is_empty() {
                return f64::NAN;
            }
            let x = p * (f.len() - 1) as f64;
            let (lo, hi) = (x.floor() as usize, x.ceil() as usize);
            f[lo] + (x - lo as f64) * (f[hi] - f[lo])
        };
        Self { q1: at(0.25), median: at(0.5), q3: at(0.75) }
    }
}

/// One (expert, count, case, procedure, μ) over seeds.
#[derive(Clone, Debug, Serialize)]
pub(crate) struct SummaryRow {
    pub(crate) expert: ExpertKind,
    pub(crate) count: usize,
    pub(crate) case: u8,
    pub(crate) procedure: String,
    pub(crate) mu: f64,
    pub(crate) seeds: usize,
    pub(crate) min: Quartiles,
    pub(crate) mean: Quartiles,
    pub(crate) j_mle: Quartiles,
}

/// The fraction of seeds where Case 1 < Case 2 < Case 3 (gaps above `TIE`), Case 3 at μ.
#[derive(Clone, Debug, Serialize)]
pub(crate) struct OrderingRow {
    pub(crate) expert: ExpertKind,
    pub(crate) count: usize,
    pub(crate) procedure: String,
    pub(crate) mu: f64,
    pub(crate) seeds: usize,
    pub(crate) holds_in_min: f64,
    pub(crate) holds_in_mean: f64,
}

/// How often each cell is the worst (argmin of ȳ over S_I) of a (case, procedure, μ).
#[derive(Clone, Debug, Serialize)]
pub(crate) struct WorstRow {
    pub(crate) case: u8,
    pub(crate) procedure: String,
    pub(crate) mu: f64,
    pub(crate) runs: usize,
    /// (cell, number of runs where it is the worst), most frequent first.
    pub(crate) cells: Vec<(String, usize)>,
    /// The run with the lowest min (the first in run order on ties).
    pub(crate) lowest_run: String,
}

/// Everything derived from the runs.
pub(crate) struct Summary {
    pub(crate) rows: Vec<SummaryRow>,
    pub(crate) ordering: Vec<OrderingRow>,
    pub(crate) worst: Vec<WorstRow>,
    /// The MaxEnt runs' groups and Case 3 against Case 2 under both models.
    pub(crate) maxent: super::maxent::MaxEntSummary,
    /// The verdicts of issue 31: fractions of seeds at a level, paired tests.
    pub(crate) variants: super::variants::VariantSummary,
}

impl Summary {
    /// The row of (expert, count, case, procedure, μ) (μ ignored for Cases 1 and 2).
    pub(crate) fn get(
        &self,
        e: ExpertKind,
        n: usize,
        case: u8,
        p: &str,
        mu: f64,
    ) -> Option<&SummaryRow> {
        self.rows.iter().find(|r| {
            r.expert == e
                && r.count == n
                && r.case == case
                && r.procedure == p
                && (case < 3 || r.mu == mu)
        })
    }
}

/// μ of a run's group: its μ for Case 3, 0 otherwise.
fn group_mu(r: &RunRow) -> f64 {
    if r.fit.case == 3 { r.fit.mu } else { 0.0 }
}

/// (expert, count, case, procedure, μ of the group) of a summary row.
type GroupKey = (ExpertKind, usize, u8, String, f64);

/// The distinct values of `keys`, in the order they first come.
fn distinct<K: PartialEq>(keys: impl Iterator<Item = K>) -> Vec<K> {
    let mut out = Vec::new();
    for k in keys {
        if !out.contains(&k) {
            out.push(k);
        }
    }
    out
}

/// The (expert, count, case, procedure, μ) groups of `runs`, in the order they first come.
fn group_keys(runs: &[RunRow]) -> Vec<GroupKey> {
    distinct(
        runs.iter().map(|r| (r.expert, r.count, r.fit.case, r.fit.procedure.clone(), group_mu(r))),
    )
}

/// The summary of a study.
pub(crate) fn summarise(s: &Study) -> Summary {
    let keys = group_keys(&s.runs);
    Summary {
        rows: summary_rows(&s.runs, &keys),
        ordering: ordering_rows(s, &keys),
        worst: worst_rows(s),
        maxent: super::maxent::summarise(s),
        variants: super::variants::summarise(s),
    }
}

/// The quartiles over seeds of every group of `runs`.
pub(crate) fn groups(runs: &[RunRow]) -> Vec<SummaryRow> {
    summary_rows(runs, &group_keys(runs))
}

/// The quartiles over seeds of each group.
fn summary_rows(runs: &[RunRow], keys: &[GroupKey]) -> Vec<SummaryRow> {
    keys.iter()
        .map(|(e, n, c, p, mu)| {
            let g: Vec<&RunRow> = runs
                .iter()
                .filter(|r| {
                    r.expert == *e
                        && r.count == *n
                        && r.fit.case == *c
                        && &r.fit.procedure == p
                        && group_mu(r) == *mu
                })
                .collect();
            let q =
                |f: fn(&RunRow) -> f64| Quartiles::of(&g.iter().map(|r| f(r)).collect::<Vec<_>>());
            SummaryRow {
                expert: *e,
                count: *n,
                case: *c,
                procedure: p.clone(),
                mu: *mu,
                seeds: g.len(),
                min: q(|r| r.fit.min),
                mean: q(|r| r.fit.mean),
                j_mle: q(|r| r.fit.j_mle),
            }
        })
        .collect()
}

/// The fraction of seeds where Case 1 < Case 2 < Case 3 holds, per (expert, count,
/// procedure) of a Case 1 group and Case 3's μ.
fn ordering_rows(s: &Study, keys: &[GroupKey]) -> Vec<OrderingRow> {
    let mut ordering = Vec::new();
    let find = |e, seed, n, case, p: &str, mu: f64| {
        s.runs.iter().find(|r| {
            r.expert == e
                && r.seed == seed
                && r.count == n
                && r.fit.case == case
                && r.fit.procedure == p
                && group_mu(r) == mu
        })
    };
    for (e, n, _, p, _) in keys.iter().filter(|k| k.2 == 1) {
        for &mu in &s.cfg.mus {
            let (mut k, mut min_ok, mut mean_ok) = (0, 0, 0);
            for &seed in &s.cfg.seeds {
                let (Some(a), Some(b), Some(c)) = (
                    find(*e, seed, *n, 1, p, 0.0),
                    find(*e, seed, *n, 2, p, 0.0),
                    find(*e, seed, *n, 3, p, mu),
                ) else {
                    continue;
                };
                k += 1;
                min_ok += usize::from(b.fit.min - a.fit.min > TIE && c.fit.min - b.fit.min > TIE);
                mean_ok +=
                    usize::from(b.fit.mean - a.fit.mean > TIE && c.fit.mean - b.fit.mean > TIE);
            }
            let frac = |x: usize| if k == 0 { f64::NAN } else { x as f64 / k as f64 };
            ordering.push(OrderingRow {
                expert: *e,
                count: *n,
                procedure: p.clone(),
                mu,
                seeds: k,
                holds_in_min: frac(min_ok),
                holds_in_mean: frac(mean_ok),
            });
        }
    }
    ordering
}

/// How often each cell is the worst, per (case, procedure, μ) over every set.
fn worst_rows(s: &Study) -> Vec<WorstRow> {
    let groups: Vec<(u8, String, f64)> =
        distinct(s.runs.iter().map(|r| (r.fit.case, r.fit.procedure.clone(), group_mu(r))));
    groups
        .into_iter()
        .map(|(case, p, mu)| {
            let g: Vec<&RunRow> = s
                .runs
                .iter()
                .filter(|r| r.fit.case == case && r.fit.procedure == p && group_mu(r) == mu)
                .collect();
            let mut counts: BTreeMap<&str, usize> = BTreeMap::new();
            for r in &g {
                *counts.entry(r.fit.argmin.as_str()).or_default() += 1;
            }
            let mut cells: Vec<(String, usize)> =
                counts.into_iter().map(|(c, n)| (c.to_string(), n)).collect();
            cells.sort_by(|a, b| b.1.cmp(&a.1).then_with(|| a.0.cmp(&b.0)));
            let lowest = g.iter().copied().reduce(|a, b| if b.fit.min < a.fit.min { b } else { a });
            WorstRow {
                case,
                procedure: p,
                mu,
                runs: g.len(),
                cells,
                lowest_run: lowest.map(|r| r.fit.id.clone()).unwrap_or_default(),
            }
        })
        .collect()
}

/// A probability for a table.
pub(super) fn p3(v: f64) -> String {
    if !v.is_finite() {
        "–".into()
    } else if v == 0.0 {
        "0".into()
    } else if v >= 1e-3 {
        format!("{v:.3}")
    } else {
        format!("{v:.1e}")
    }
}

pub(super) fn quart(q: &Quartiles) -> String {
    format!("{} [{}, {}]", p3(q.median), p3(q.q1), p3(q.q3))
}

pub(super) fn pct(v: f64) -> String {
    if v.is_finite() { format!("{:.0}%", 100.0 * v) } else { "–".into() }
}

/// The procedures of the report, in order, with their names.
pub(crate) const PROCS: [(&str, &str); 2] =
    [("exact", "paper procedure (GD 2000 × 0.01)"), ("converged", "converged (L-BFGS)")];

/// (case, μ) columns: Cases 1, 2, and Case 3 at each μ.
pub(crate) fn case_columns(cfg: &Config) -> Vec<(u8, f64, String)> {
    let mut v = vec![(1, 0.0, "Case 1".to_string()), (2, 0.0, "Case 2".to_string())];
    v.extend(cfg.mus.iter().map(|&mu| (3, mu, format!("Case 3 μ={mu}"))));
    v
}

/// The rows-of-cells of a worst-cell policy picture: the file name of (case, procedure).
pub(crate) fn policy_svg_name(case: u8, p: &str) -> String {
    format!("robustness-policy-case{case}-{p}.svg")
}

/// The heat map of the worst cells of (case, procedure).
pub(crate) fn worst_svg_name(case: u8, p: &str) -> String {
    format!("robustness-worst-case{case}-{p}.svg")
}

/// The Markdown report.
pub(crate) fn markdown(s: &Study, sm: &Summary) -> String {
    let cfg = &s.cfg;
    let mut o = String::new();
    let cmd = if cfg.quick { "cargo xtask robustness --quick" } else { "cargo xtask robustness" };
    let _ = writeln!(o, "# Robustness: the paper's three cases across demonstration sets\n");
    let _ = writeln!(
        o,
        "Generated by `{cmd}` (xtask/src/robustness.rs); do not edit. `cargo xtask robustness \
         --check` regenerates and compares (numbers to 1e-6 relative, timings excluded); CI runs \
         `cargo xtask robustness --check --quick`, which recomputes the runs of seeds {:?} at \
         counts {:?} and compares them with their rows in robustness.json.\n",
        Config::quick().seeds,
        Config::quick().counts
    );
    let n_sets = cfg.experts.len() * cfg.seeds.len() * cfg.counts.len();
    let _ = writeln!(
        o,
        "Task `fixtures/paper/task.ron` (φ_cs, γ = {}). {} experts × {} seeds × counts {:?} = {n_sets} \
         demonstration sets; per set Cases 1 and 2 and Case 3 at μ ∈ {:?}, each under the paper \
         procedure (gradient descent, step {}, {} iterations, exact gradient) and converged \
         (L-BFGS, exact gradient, the task's tolerances); at count {} also the paper procedure \
         with the paper's gradient (Eq. 7). θ₀ = 0, λ = 0. {} runs in all{}.\n",
        s.paper.task.settings.gamma,
        cfg.experts.len(),
        cfg.seeds.len(),
        cfg.counts,
        cfg.mus,
        cfg.budget.gd_step,
        cfg.budget.gd_iters,
        cfg.paper_gradient_count,
        s.runs.len(),
        if s.maxent_runs.is_empty() {
            String::new()
        } else {
            format!(
                " under the paper's Boltzmann policy model (Eq. 3), and {} converged runs of \
                 Cases 2 and 3 under the maximum causal entropy model, which is not the \
                 paper's (section \"Not the paper's model: MaxEnt\")",
                s.maxent_runs.len()
            )
        }
    );
    if !s.variant_runs.is_empty() {
        let _ = writeln!(
            o,
            "Beyond these, {} runs of the modelling variants, the λ baselines and Figure 4's \
             task (section \"Which model, side term and specification?\"), and behavioural \
             cloning on every set.\n",
            s.variant_runs.len()
        );
    }
    let _ = writeln!(
        o,
        "The study took {:.0} s on {} cores <!-- volatile: wall time of this run -->\n",
        s.seconds,
        study::cores()
    );
    o.push_str("## Experts\n\n");
    for e in &cfg.experts {
        let _ = writeln!(o, "- `{}`: {}.", e.key(), e.describe());
    }
    o.push_str(
        "\nThe set of count n is the first n demonstrations of the (expert, seed) stream, so \
         the sets of one seed are nested; every stream is in robustness.json \
         (`demonstrations`), and every run's row names its expert, seed, count, \
         demonstrations, procedure, optimiser, gradient, μ, γ and θ₀.\n\n",
    );
    super::verdicts::section(&mut o, s, &sm.variants);
    headline(&mut o, s, sm);
    super::claims::claims(&mut o, s, sm);
    ordering_table(&mut o, s, sm);
    paper_gradient(&mut o, s, sm);
    worst_cells(&mut o, s, sm);
    published(&mut o, s, sm);
    super::maxent::section(&mut o, s, sm);
    full_table(&mut o, s, sm);
    budget(&mut o, s);
    o
}

/// The headline: median (quartiles) of mean and min ȳ per (expert, procedure, case) and count.
fn headline(o: &mut String, s: &Study, sm: &Summary) {
    let cfg = &s.cfg;
    o.push_str("## Headline\n\n");
    o.push_str(
        "Median over seeds of the **mean** ȳ over S_I, and below it of the **min** ȳ over S_I, \
         per number of demonstrations. Plots: [against the count](robustness-counts.svg), \
         [box plots of min](robustness-box-min.svg) and [of mean](robustness-box-mean.svg).\n\n",
    );
    let _ = write!(o, "| expert | procedure | case |");
    for n in &cfg.counts {
        let _ = write!(o, " n = {n} |");
    }
    o.push_str("\n|---|---|---|");
    o.push_str(&"---:|".repeat(cfg.counts.len()));
    o.push('\n');
    for e in &cfg.experts {
        for (p, pname) in PROCS {
            for (case, mu, cname) in case_columns(cfg) {
                let _ = write!(o, "| {} | {pname} | {cname} |", e.key());
                for &n in &cfg.counts {
                    o.push_str(&median_cell(sm.get(*e, n, case, p, mu)));
                }
                o.push('\n');
            }
        }
    }
    o.push_str("\n(cells: median mean ȳ / median min ȳ)\n\n");
}

/// A table cell ` mean / min |` of a group's median mean ȳ and median min ȳ, or ` – |`
/// for a group that was not run.
pub(crate) fn median_cell(row: Option<&SummaryRow>) -> String {
    match row {
        Some(r) => format!(" {} / {} |", p3(r.mean.median), p3(r.min.median)),
        None => " – |".to_string(),
    }
}

fn ordering_table(o: &mut String, s: &Study, sm: &Summary) {
    let cfg = &s.cfg;
    let _ = writeln!(
        o,
        "## Case 1 < Case 2 < Case 3\n\nFraction of seeds where the ordering holds with gaps \
         above {TIE:e}, in the min over S_I / in the mean over S_I.\n"
    );
    let _ = write!(o, "| expert | procedure | Case 3 μ |");
    for n in &cfg.counts {
        let _ = write!(o, " n = {n} |");
    }
    o.push_str("\n|---|---|---:|");
    o.push_str(&"---:|".repeat(cfg.counts.len()));
    o.push('\n');
    for e in &cfg.experts {
        for (p, pname) in PROCS {
            for &mu in &cfg.mus {
                let _ = write!(o, "| {} | {pname} | {mu} |", e.key());
                for &n in &cfg.counts {
                    match sm
                        .ordering
                        .iter()
                        .find(|r| r.expert == *e && r.count == n && r.procedure == p && r.mu == mu)
                    {
                        Some(r) => {
                            let _ =
                                write!(o, " {} / {} |", pct(r.holds_in_min), pct(r.holds_in_mean));
                        }
                        None => o.push_str(" – |"),
                    }
                }
                o.push('\n');
            }
        }
    }
    o.push('\n');
}

fn paper_gradient(o: &mut String, s: &Study, sm: &Summary) {
    let cfg = &s.cfg;
    let n = cfg.paper_gradient_count;
    let _ = writeln!(
        o,
        "## The paper's gradient against the exact one (paper procedure, n = {n})\n\nMedian \
         [quartiles] over seeds of the min / mean ȳ over S_I.\n\n| expert | case | paper gradient \
         min | exact min | paper gradient mean | exact mean |\n|---|---|---:|---:|---:|---:|"
    );
    for e in &cfg.experts {
        for (case, mu, cname) in case_columns(cfg) {
            let (Some(a), Some(b)) =
                (sm.get(*e, n, case, "paper", mu), sm.get(*e, n, case, "exact", mu))
            else {
                continue;
            };
            let _ = writeln!(
                o,
                "| {} | {cname} | {} | {} | {} | {} |",
                e.key(),
                quart(&a.min),
                quart(&b.min),
                quart(&a.mean),
                quart(&b.mean)
            );
        }
    }
    o.push('\n');
}

fn worst_cells(o: &mut String, s: &Study, sm: &Summary) {
    let _ = s;
    o.push_str(
        "## Where the worst cells are\n\nHow often each cell is the argmin of ȳ over S_I, over \
         all sets (both experts, every seed and count). Heat maps for Case 3 at μ = 0.01; the \
         policy picture is the learned policy of the run with the lowest min, per DFA layer \
         (`ltl-irl show … --result … --svg`: arrow = most likely move, opacity = its \
         probability, colour = ȳ of that product state).\n\n| case | procedure | μ | runs | most \
         frequent worst cells (runs) | in rows 1–3 × cols 8–10 | pictures |\n|---|---|---:|---:|---|---:|---|\n",
    );
    for w in &sm.worst {
        let top: Vec<String> = w.cells.iter().take(4).map(|(c, n)| format!("{c} ({n})")).collect();
        let corner: usize = w.cells.iter().filter(|(c, _)| upper_right(c)).map(|(_, n)| n).sum();
        let pics = if (w.case < 3 || w.mu == 0.01) && w.procedure != "paper" {
            format!(
                "[heat map]({}), [policy of {}]({})",
                worst_svg_name(w.case, &w.procedure),
                w.lowest_run,
                policy_svg_name(w.case, &w.procedure)
            )
        } else {
            String::new()
        };
        let _ = writeln!(
            o,
            "| {} | {} | {} | {} | {} | {} | {pics} |",
            w.case,
            w.procedure,
            w.mu,
            w.runs,
            top.join(", "),
            pct(corner as f64 / w.runs.max(1) as f64)
        );
    }
    o.push('\n');
}

/// Whether `r{row}c{col}` is in the undemonstrated upper right (rows 1–3 × cols 8–10).
pub(crate) fn upper_right(name: &str) -> bool {
    crate::study::upper_right(name)
}

fn published(o: &mut String, s: &Study, sm: &Summary) {
    let _ = sm;
    o.push_str(
        "## The paper's published θ on each set\n\nThe θ of the paper's Figure 3 (Cases 1, 2, \
         3) evaluated on the fixture with each set's demonstrations: its satisfaction does not \
         depend on the set; its J_mle does. Median [quartiles] over seeds of J_mle(published θ) \
         − J_mle(converged Case k, μ = 0.01 for Case 3) (positive: the learned θ fits the \
         demonstrations better).\n\n| case | min ȳ | mean ȳ | expert | per count: J_mle gap |\n|---|---:|---:|---|---|\n",
    );
    for case in 1..=3u8 {
        let rows: Vec<&PaperThetaRow> = s.paper_theta.iter().filter(|r| r.case == case).collect();
        let Some(first) = rows.first() else { continue };
        for e in &s.cfg.experts {
            let gaps: Vec<String> = s
                .cfg
                .counts
                .iter()
                .map(|&n| {
                    let d: Vec<f64> = rows
                        .iter()
                        .filter(|r| r.expert == *e && r.count == n)
                        .filter_map(|r| {
                            let learned = s.runs.iter().find(|x| {
                                x.expert == *e
                                    && x.seed == r.seed
                                    && x.count == n
                                    && x.fit.case == case
                                    && x.fit.procedure == "converged"
                                    && (case < 3 || x.fit.mu == 0.01)
                            })?;
                            Some(r.j_mle - learned.fit.j_mle)
                        })
                        .collect();
                    format!("n={n}: {}", sig(Quartiles::of(&d).median, 3))
                })
                .collect();
            let _ = writeln!(
                o,
                "| {case} | {} | {} | {} | {} |",
                p3(first.min),
                p3(first.mean),
                e.key(),
                gaps.join(", ")
            );
        }
    }
    o.push('\n');
}

fn full_table(o: &mut String, s: &Study, sm: &Summary) {
    let _ = s;
    o.push_str(
        "## Every group\n\nMedian [first quartile, third quartile] over seeds.\n\n| expert | n | \
         case | procedure | μ | seeds | min ȳ | mean ȳ | J_mle |\n|---|---:|---:|---|---:|---:|---|---|---|\n",
    );
    for r in &sm.rows {
        let _ = writeln!(
            o,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} [{}, {}] |",
            r.expert.key(),
            r.count,
            r.case,
            r.procedure,
            r.mu,
            r.seeds,
            quart(&r.min),
            quart(&r.mean),
            sig(r.j_mle.median, 4),
            sig(r.j_mle.q1, 4),
            sig(r.j_mle.q3, 4)
        );
    }
    o.push('\n');
}

/// The run-time budget: median seconds of one run of each kind, measured in this study.
fn budget(o: &mut String, s: &Study) {
    o.push_str("## Budget\n\n");
    let med = |case: u8, p: &str| {
        let v: Vec<f64> = s
            .runs
            .iter()
            .filter(|r| r.fit.case == case && r.fit.procedure == p)
            .map(|r| r.fit.seconds)
            .collect();
        Quartiles::of(&v).median
    };
    let mut cells = Vec::new();
    for (p, name) in
        [("exact", "GD exact"), ("paper", "GD paper gradient"), ("converged", "L-BFGS")]
    {
        for case in 1..=3u8 {
            cells.push(format!("Case {case} {name} {:.3} s", med(case, p)));
        }
    }
    let _ = writeln!(
        o,
        "Median wall time of one run in this study (runs side by side on rayon's threads, \
         on a machine shared with other builds, so wall time, not CPU time): {}. \
         <!-- volatile: timings -->\n",
        cells.join(", ")
    );
    let _ = writeln!(
        o,
        "The paper procedure's 2000 steps dominate: five of them per set against a fraction \
         of a second for the five L-BFGS runs.\n"
    );
    if s.cfg.seeds.len() >= 20 {
        let _ = writeln!(
            o,
            "This is the issue's full grid: 20 seeds per expert, both experts, every count, \
             every case, both procedures, every μ, and the paper gradient at n = {}.\n",
            s.cfg.paper_gradient_count
        );
    } else {
        let _ = writeln!(
            o,
            "The issue asks for 20 seeds per expert; this study runs {}, keeping every axis: \
             both experts, every count, every case, both procedures, every μ, and the paper \
             gradient at n = {}.\n",
            s.cfg.seeds.len(),
            s.cfg.paper_gradient_count
        );
    }
}
