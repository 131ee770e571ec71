//! The study's second version (issue 31): the modelling variants beside the paper's, the
//! baselines, and verdicts with their uncertainty.
//!
//! * **Runs** ([`specs()`]): per set, Case 2 with absorbing failed ends
//!   (`terminal: Absorb`, [`irl::Terminal`]) and Case 3 at each μ with each of
//!   (Stop, Absorb) × (g = Σ ȳ, g = Σ log(ε + ȳ)) but the paper's (Stop, Σ ȳ), which the
//!   first version runs, under the paper procedure (exact gradient) and converged; Case 2
//!   converged with λ > 0; and at the paper's count (four) Figure 4's task, Case 3
//!   learned without φ_safe and judged with it, under both procedures.
//! * **Primary metric**: per (world, expert, count, procedure, variant), the fraction of
//!   seeds whose min ȳ over S_I is ≥ 0.9 (and ≥ 0.5), with a 95% percentile-bootstrap
//!   interval over seeds ([`stats::fraction`]). Converged runs that did not converge
//!   ([`converged`]) are excluded from it and counted.
//! * **Paired tests**: per seed, the difference of min ȳ between two variants on the same
//!   demonstrations (Case 3 − Case 2, Absorb − Stop, log-sum − sum, Case 2 − cloning),
//!   with the two-sided sign test ([`stats::sign_test`], ties within `TIE`).
//! * **Stop reasons** and the final ‖∇J‖ per group.

use super::baselines::BaselineRow;
use super::stats::{self, Fraction, SignTest};
use super::*;
use crate::study::{TIE, Variant, sig};
use irl::{Aggregate, StopReason, Terminal};
use std::fmt::Write as _;

/// The levels of the primary metric.
pub(crate) const LEVELS: [f64; 2] = [0.9, 0.5];

/// A converged run's exact ‖∇J‖ above this is not a stationary point, whatever its stop.
pub(crate) const STATIONARY: f64 = 1e-3;

/// The `config.variants` of robustness.json (null without the variants).
pub(crate) fn config_json(cfg: &Config) -> serde_json::Value {
    if !cfg.variants {
        return serde_json::Value::Null;
    }
    serde_json::json!({
        "terminal": ["stop", "absorb"],
        "g": ["sum", format!("log-sum(eps={})", cfg.eps)],
        "mus": cfg.mus,
        "procedures": "each world's (world_procedures)",
        "lambdas": cfg.lambdas,
        "lambda_procedure": Procedure::Converged.key(),
        "figure4_count": cfg.paper_gradient_count,
        "levels": LEVELS,
        "bootstrap_resamples": stats::RESAMPLES,
        "tie": TIE,
        "stationary_grad_norm": STATIONARY,
    })
}

/// The name and ε of an aggregate in the rows: `sum`, `mean`, `soft-min`, `log-sum`.
pub(crate) fn g_name(g: Aggregate) -> (String, Option<f64>) {
    match g {
        Aggregate::Sum => ("sum".into(), None),
        Aggregate::Mean => ("mean".into(), None),
        Aggregate::SoftMin { .. } => ("soft-min".into(), None),
        Aggregate::LogSum { eps } => ("log-sum".into(), Some(eps)),
    }
}

/// Whether a row of the JSON is one of this module's runs or of a world other than the
/// paper's (not the paper's world's first-version or MaxEnt runs).
pub(crate) fn is_variant(r: &RunRow) -> bool {
    r.world != World::Paper
        || r.terminal != Terminal::Stop
        || r.g != "sum"
        || r.lambda != 0.0
        || r.task.is_some()
}

/// The runs of `set` (module docs), in a fixed order.
pub(crate) fn specs(set: &DemoSet, cfg: &Config, no_safe: &str) -> Vec<Spec> {
    if !cfg.variants {
        return Vec::new();
    }
    let log_sum = Aggregate::LogSum { eps: cfg.eps };
    let mut out = Vec::new();
    let spec = |id: String, case: Case, p: Procedure, mu: Option<f64>, variant: Variant| Spec {
        id,
        case,
        learn_formula: None,
        procedure: p,
        mu,
        seed: None,
        policy_model: None,
        variant,
    };
    // The quick subset learns the variants converged only (the paper procedure's 2,000
    // steps are most of a run's time); its rows are still rows of the full study.
    let procedures = if cfg.quick { vec![Procedure::Converged] } else { set.world.procedures(cfg) };
    for &p in &procedures {
        let absorb = Variant { terminal: Terminal::Absorb, ..Default::default() };
        out.push(spec(
            format!("{}-absorb", run_id(set, 2, p.key(), 0.0)),
            Case::Two,
            p,
            None,
            absorb,
        ));
        for &mu in &cfg.mus {
            for (terminal, g, suffix) in [
                (Terminal::Absorb, None, "absorb"),
                (Terminal::Stop, Some(log_sum), "logsum"),
                (Terminal::Absorb, Some(log_sum), "absorb-logsum"),
            ] {
                let v = Variant { terminal, g, lambda: None };
                let id = format!("{}-{suffix}", run_id(set, 3, p.key(), mu));
                out.push(spec(id, Case::Three, p, Some(mu), v));
            }
        }
    }
    for &lambda in &cfg.lambdas {
        let p = Procedure::Converged;
        let v = Variant { lambda: Some(lambda), ..Default::default() };
        out.push(spec(
            format!("{}-lambda{lambda}", run_id(set, 2, p.key(), 0.0)),
            Case::Two,
            p,
            None,
            v,
        ));
    }
    // Figure 4's task (φ_cs without φ_safe) is the paper's.
    if set.world == World::Paper && set.count == cfg.paper_gradient_count {
        for &p in &procedures {
            let mut s = spec(
                format!("{}-fig4-case3-{}", set.id(), p.key()),
                Case::Three,
                p,
                None,
                Variant::default(),
            );
            s.learn_formula = Some(no_safe.to_string());
            out.push(s);
        }
    }
    out
}

/// Whether a run counts in the verdicts: a run that did not fail, and then any run of the
/// paper procedure (its budget is its definition), and a converged run at a stationary
/// point, exact ‖∇J‖ ≤ [`STATIONARY`], whatever its stop (L-BFGS stops with no descent at
/// ‖∇J‖ ~ 1e-5 where J is in the hundreds: a stationary point to the precision of J).
pub(crate) fn converged(r: &RunRow) -> bool {
    if r.fit.failure.is_some() {
        return false;
    }
    r.fit.procedure != Procedure::Converged.key() || r.fit.exact_grad_norm <= STATIONARY
}

/// The variant of a run as the tables name it.
pub(crate) fn label(r: &RunRow) -> String {
    let mu = || sig(r.fit.mu, 2);
    let g = if r.g == "log-sum" { "Σ log(ε+ȳ)" } else { "Σ ȳ" };
    if r.fit.policy_model == PolicyModel::MaxEnt {
        return match r.fit.case {
            3 => format!("MaxEnt Case 3 · μ {}", mu()),
            c => format!("MaxEnt Case {c}"),
        };
    }
    if r.task.is_some() {
        return format!("Fig. 4: Case 3 without φ_safe · μ {}", mu());
    }
    match r.fit.case {
        1 => "Case 1".into(),
        2 if r.lambda > 0.0 => format!("Case 2 · λ {}", sig(r.lambda, 2)),
        2 => format!("Case 2 · {}", r.terminal.name()),
        _ => format!("Case 3 · {g} · {} · μ {}", r.terminal.name(), mu()),
    }
}

/// The label of behavioural cloning.
pub(crate) const BC: &str = "behavioural cloning";

/// One (world, expert, count, procedure, variant) over seeds.
#[derive(Clone, Debug, Serialize)]
pub(crate) struct VerdictGroup {
    pub(crate) world: World,
    pub(crate) expert: ExpertKind,
    pub(crate) count: usize,
    /// `exact`, `converged`, `paper`, or `none` (cloning).
    pub(crate) procedure: String,
    pub(crate) variant: String,
    /// Runs in the group, and those left out of the fractions (not converged).
    pub(crate) runs: usize,
    pub(crate) unconverged: usize,
    /// Fractions of the counted seeds with min over S_I of ȳ / P_max ≥ 0.9 and ≥ 0.5 (min
    /// ȳ where P_max is 1, as on every initial cell of the paper's task).
    pub(crate) min_at_least_09: Fraction,
    pub(crate) min_at_least_05: Fraction,
    /// Medians of min and mean ȳ (clamped to [0, 1]) over the counted seeds.
    pub(crate) median_min: f64,
    pub(crate) median_mean: f64,
    /// The quartiles of min ȳ over the counted seeds.
    pub(crate) min_quartiles: super::report::Quartiles,
    /// Stop reasons (kebab-case) and their counts; ‖∇J‖ median and largest.
    pub(crate) stop_reasons: BTreeMap<String, usize>,
    pub(crate) grad_norm_median: f64,
    pub(crate) grad_norm_max: f64,
    /// Runs whose cells below 0.5 are in each region, summed over the counted runs.
    pub(crate) below_half: BTreeMap<String, usize>,
}

/// A paired comparison of two variants on the same sets.
#[derive(Clone, Debug, Serialize)]
pub(crate) struct PairedRow {
    pub(crate) world: World,
    pub(crate) expert: ExpertKind,
    pub(crate) count: usize,
    pub(crate) procedure: String,
    /// b − a: `b` and `a` are variant labels.
    pub(crate) b: String,
    pub(crate) a: String,
    /// Pairs left out because a run of it did not converge.
    pub(crate) excluded: usize,
    /// On min ȳ / P_max (the primary metric's quantity) and on mean ȳ.
    pub(crate) min: SignTest,
    pub(crate) mean: SignTest,
}

/// The second version's summary.
#[derive(Clone, Debug, Default)]
pub(crate) struct VariantSummary {
    pub(crate) groups: Vec<VerdictGroup>,
    pub(crate) paired: Vec<PairedRow>,
}

/// One judged outcome: a run, or cloning on a set.
struct Outcome<'a> {
    world: World,
    expert: ExpertKind,
    seed: u64,
    count: usize,
    procedure: &'a str,
    variant: String,
    min: f64,
    mean: f64,
    /// min over S_I of ȳ / P_max, clamped to [0, 1].
    ratio: f64,
    counted: bool,
    run: Option<&'a RunRow>,
    below_half: &'a BTreeMap<String, usize>,
}

/// Every outcome of the study: all runs and the cloning rows.
fn outcomes(s: &Study) -> Vec<Outcome<'_>> {
    let runs = s.runs.iter().chain(&s.maxent_runs).chain(&s.variant_runs);
    let mut out: Vec<Outcome<'_>> = runs
        .map(|r| Outcome {
            world: r.world,
            expert: r.expert,
            seed: r.seed,
            count: r.count,
            procedure: &r.fit.procedure,
            variant: label(r),
            min: r.fit.min.clamp(0.0, 1.0),
            mean: r.fit.mean.clamp(0.0, 1.0),
            ratio: r.worst_ratio.clamp(0.0, 1.0),
            counted: converged(r),
            run: Some(r),
            below_half: &r.below_half,
        })
        .collect();
    out.extend(s.baselines.iter().filter(|b| b.method == "bc").map(|b: &BaselineRow| Outcome {
        world: b.world,
        expert: b.expert,
        seed: b.seed.unwrap_or(0),
        count: b.count.unwrap_or(0),
        procedure: "none",
        variant: BC.into(),
        min: b.min.clamp(0.0, 1.0),
        mean: b.mean.clamp(0.0, 1.0),
        ratio: b.worst_ratio.clamp(0.0, 1.0),
        counted: true,
        run: None,
        below_half: &b.below_half,
    }));
    out
}

/// The summary of a study.
pub(crate) fn summarise(s: &Study) -> VariantSummary {
    let all = outcomes(s);
    let mut keys: Vec<(World, ExpertKind, usize, &str, &str)> = Vec::new();
    for o in &all {
        let k = (o.world, o.expert, o.count, o.procedure, o.variant.as_str());
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    let groups = keys
        .iter()
        .map(|&(world, expert, count, procedure, variant)| {
            let members: Vec<&Outcome<'_>> = all
                .iter()
                .filter(|o| {
                    (o.world, o.expert, o.count, o.procedure, o.variant.as_str())
                        == (world, expert, count, procedure, variant)
                })
                .collect();
            group(world, expert, count, procedure, variant, &members)
        })
        .collect();
    VariantSummary { groups, paired: paired(&all) }
}

fn group(
    world: World,
    expert: ExpertKind,
    count: usize,
    procedure: &str,
    variant: &str,
    members: &[&Outcome<'_>],
) -> VerdictGroup {
    let counted: Vec<&&Outcome<'_>> = members.iter().filter(|o| o.counted).collect();
    let at =
        |level: f64| stats::fraction(&counted.iter().map(|o| o.ratio >= level).collect::<Vec<_>>());
    let mut stop_reasons = BTreeMap::new();
    let mut norms = Vec::new();
    for r in members.iter().filter_map(|o| o.run) {
        let reason = serde_json::to_value(r.fit.stop_reason)
            .ok()
            .and_then(|v| v.as_str().map(str::to_string))
            .unwrap_or_else(|| "failed".into());
        *stop_reasons.entry(reason).or_insert(0) += 1;
        if r.fit.exact_grad_norm.is_finite() {
            norms.push(r.fit.exact_grad_norm);
        }
    }
    let mut below_half = BTreeMap::new();
    for o in &counted {
        for (region, &n) in o.below_half {
            *below_half.entry(region.clone()).or_insert(0) += usize::from(n > 0);
        }
    }
    VerdictGroup {
        world,
        expert,
        count,
        procedure: procedure.into(),
        variant: variant.into(),
        runs: members.len(),
        unconverged: members.len() - counted.len(),
        min_at_least_09: at(LEVELS[0]),
        min_at_least_05: at(LEVELS[1]),
        median_min: stats::median(&counted.iter().map(|o| o.min).collect::<Vec<_>>()),
        median_mean: stats::median(&counted.iter().map(|o| o.mean).collect::<Vec<_>>()),
        min_quartiles: super::report::Quartiles::of(
            &counted.iter().map(|o| o.min).collect::<Vec<_>>(),
        ),
        stop_reasons,
        grad_norm_median: stats::median(&norms),
        grad_norm_max: norms.iter().copied().fold(f64::NAN, f64::max),
        below_half,
    }
}

/// The comparisons (b, a) of one (world, expert, count, procedure) whose variants exist.
fn comparisons(cfg_mus: &[f64]) -> Vec<(String, String)> {
    let mut out = Vec::new();
    let mu = |m: f64| sig(m, 2);
    for t in ["stop", "absorb"] {
        for g in ["Σ ȳ", "Σ log(ε+ȳ)"] {
            for &m in cfg_mus {
                out.push((format!("Case 3 · {g} · {t} · μ {}", mu(m)), format!("Case 2 · {t}")));
            }
        }
    }
    out.push(("Case 2 · absorb".into(), "Case 2 · stop".into()));
    for g in ["Σ ȳ", "Σ log(ε+ȳ)"] {
        for &m in cfg_mus {
            out.push((
                format!("Case 3 · {g} · absorb · μ {}", mu(m)),
                format!("Case 3 · {g} · stop · μ {}", mu(m)),
            ));
        }
    }
    for t in ["stop", "absorb"] {
        for &m in cfg_mus {
            out.push((
                format!("Case 3 · Σ log(ε+ȳ) · {t} · μ {}", mu(m)),
                format!("Case 3 · Σ ȳ · {t} · μ {}", mu(m)),
            ));
        }
    }
    for &m in cfg_mus {
        out.push((format!("MaxEnt Case 3 · μ {}", mu(m)), "MaxEnt Case 2".into()));
    }
    out.push(("Case 2 · stop".into(), BC.into()));
    out.push(("Case 1".into(), BC.into()));
    out
}

/// Every paired comparison with at least one pair.
fn paired(all: &[Outcome<'_>]) -> Vec<PairedRow> {
    let mut mus: Vec<f64> = Vec::new();
    for o in all {
        if let Some(r) = o.run.filter(|r| r.fit.case == 3) {
            if !mus.contains(&r.fit.mu) {
                mus.push(r.fit.mu);
            }
        }
    }
    let mut keys: Vec<(World, ExpertKind, usize, &str)> = Vec::new();
    for o in all.iter().filter(|o| o.procedure != "none") {
        let k = (o.world, o.expert, o.count, o.procedure);
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    let mut out = Vec::new();
    for (world, expert, count, procedure) in keys {
        let find = |variant: &str, seed: u64| {
            all.iter().find(|o| {
                o.world == world
                    && o.expert == expert
                    && o.count == count
                    && o.seed == seed
                    && o.variant == variant
                    && (o.procedure == procedure || o.procedure == "none")
            })
        };
        let seeds: Vec<u64> = {
            let mut v: Vec<u64> = all
                .iter()
                .filter(|o| o.world == world && o.expert == expert && o.count == count)
                .map(|o| o.seed)
                .collect();
            v.sort_unstable();
            v.dedup();
            v
        };
        for (b, a) in comparisons(&mus) {
            let mut pairs = Vec::new();
            let mut excluded = 0;
            for &seed in &seeds {
                if let (Some(ob), Some(oa)) = (find(&b, seed), find(&a, seed)) {
                    if ob.counted && oa.counted {
                        pairs.push((oa, ob));
                    } else {
                        excluded += 1;
                    }
                }
            }
            if pairs.is_empty() && excluded == 0 {
                continue;
            }
            let on = |f: fn(&Outcome<'_>) -> f64| {
                let p: Vec<(f64, f64)> = pairs.iter().map(|(a, b)| (f(a), f(b))).collect();
                stats::sign_test(&p, TIE)
            };
            out.push(PairedRow {
                world,
                expert,
                count,
                procedure: procedure.into(),
                b,
                a,
                excluded,
                min: on(|o| o.ratio),
                mean: on(|o| o.mean),
            });
        }
    }
    out
}

/// The variants of the primary-metric tables, in order (those present are shown).
fn table_variants(mus: &[f64]) -> Vec<String> {
    let mut v = vec!["Case 1".to_string(), "Case 2 · stop".into(), "Case 2 · absorb".into()];
    for t in ["stop", "absorb"] {
        for g in ["Σ ȳ", "Σ log(ε+ȳ)"] {
            for &m in mus {
                v.push(format!("Case 3 · {g} · {t} · μ {}", sig(m, 2)));
            }
        }
    }
    for l in [0.01, 0.1, 1.0] {
        v.push(format!("Case 2 · λ {}", sig(l, 2)));
    }
    v.push("MaxEnt Case 2".into());
    for &m in mus {
        v.push(format!("MaxEnt Case 3 · μ {}", sig(m, 2)));
    }
    v.push(BC.into());
    v
}

/// The group of a cell of the tables.
fn find_group<'a>(
    sm: &'a VariantSummary,
    world: World,
    e: ExpertKind,
    n: usize,
    p: &str,
    variant: &str,
) -> Option<&'a VerdictGroup> {
    sm.groups.iter().find(|g| {
        g.world == world
            && g.expert == e
            && g.count == n
            && g.variant == variant
            && (g.procedure == p || g.procedure == "none")
    })
}

/// The paired row of a cell.
fn find_pair<'a>(
    sm: &'a VariantSummary,
    world: World,
    e: ExpertKind,
    n: usize,
    p: &str,
    b: &str,
    a: &str,
) -> Option<&'a PairedRow> {
    sm.paired.iter().find(|r| {
        r.world == world
            && r.expert == e
            && r.count == n
            && r.procedure == p
            && r.b == b
            && r.a == a
    })
}

/// `+5 −0 (p 0.06)`.
fn show_test(t: &SignTest) -> String {
    format!("+{} −{} (p {})", t.better, t.worse, sig(t.p, 2))
}

/// The section of the report.
pub(crate) fn section(o: &mut String, s: &Study, sm: &VariantSummary) {
    if !s.cfg.variants {
        return;
    }
    let cfg = &s.cfg;
    o.push_str("## Which model, side term and specification? (study v2)\n\n");
    let worlds: Vec<String> = cfg
        .worlds
        .iter()
        .map(|w| {
            let sets = w.experts(cfg).len() * cfg.seeds.len() * w.counts(cfg).len();
            format!("`{}` ({sets} sets, counts {:?})", w.key(), w.counts(cfg))
        })
        .collect();
    let _ = writeln!(
        o,
        "Primary metric: the fraction of seeds whose **min over S_I of ȳ / P_max is ≥ 0.9** \
         (min ȳ ≥ 0.9 on the paper's task, where P_max = 1 on every initial cell), with a 95% \
         percentile-bootstrap interval over seeds ({} resamples). Converged runs that did not \
         converge (an exact ‖∇J‖ above {} at the final θ, whatever the stop) and runs that \
         failed (the optimiser left the region where Q can be \
         solved) are left out and counted in *unconverged*; the paper procedure's other runs \
         all count (its budget defines it). ȳ is clamped to [0, 1]. Paired tests: per seed, \
         the difference in min ȳ / P_max of two variants on the same demonstrations, \
         `+better −worse` beyond {} and the two-sided sign test's p. Sets of one seed are \
         nested (the first n of one stream), so counts are not independent samples; seeds \
         are. Worlds: {}.\n",
        stats::RESAMPLES,
        sig(STATIONARY, 1),
        sig(TIE, 1),
        worlds.join(", ")
    );
    experts_table(o, s);
    headline(o, s, sm);
    for &w in &cfg.worlds {
        for e in w.experts(cfg) {
            let _ = writeln!(
                o,
                "Plot: [{} — {}]({}).\n",
                w.key(),
                e.key(),
                super::plots::primary_svg_name(w, e)
            );
            for p in [Procedure::Converged, Procedure::Exact] {
                if w.procedures(cfg).contains(&p) {
                    primary_table(o, s, sm, w, e, p);
                }
            }
            paired_table(o, cfg, sm, w, e);
        }
    }
    stop_table(o, s, sm);
    figure4_table(o, s);
    regions_table(o, s, sm);
}

/// The (expert, count) rows of the headline in world `w`: each expert at the paper's four
/// demonstrations and at the largest count.
fn headline_rows(cfg: &Config, w: World) -> Vec<(ExpertKind, usize)> {
    let counts = w.counts(cfg);
    let max = counts.iter().copied().max().unwrap_or(0);
    let ns: Vec<usize> = [4, max].into_iter().filter(|n| counts.contains(n)).collect();
    let mut ns = ns;
    ns.dedup();
    w.experts(cfg).into_iter().flat_map(|e| ns.iter().map(move |&n| (e, n))).collect()
}

/// The columns of the headline, at the first μ.
fn headline_columns(mu: f64) -> Vec<String> {
    let mu = sig(mu, 2);
    vec![
        BC.into(),
        "Case 2 · stop".into(),
        "Case 2 · absorb".into(),
        format!("Case 3 · Σ ȳ · stop · μ {mu}"),
        format!("Case 3 · Σ log(ε+ȳ) · stop · μ {mu}"),
        format!("Case 3 · Σ ȳ · absorb · μ {mu}"),
        format!("Case 3 · Σ log(ε+ȳ) · absorb · μ {mu}"),
        "MaxEnt Case 2".into(),
        format!("MaxEnt Case 3 · μ {mu}"),
    ]
}

/// The claims in numbers: per world and expert, at the largest count, converged, the
/// primary metric of the expert, cloning, Case 2 and Case 3 (both g, both ends, the first
/// μ) and MaxEnt, and the paired test of Case 3 against Case 2.
fn headline(o: &mut String, s: &Study, sm: &VariantSummary) {
    let cfg = &s.cfg;
    let cols = headline_columns(cfg.mus.first().copied().unwrap_or(0.01));
    o.push_str(
        "### Headline: fraction of seeds with min ȳ / P_max ≥ 0.9, converged, at four \
         demonstrations and at the largest count\n\nThe expert's column is its own policy (one value, not over seeds); \
         *unconv.* counts the runs left out. From `cargo xtask robustness` (robustness.json, \
         `verdicts` and `paired`).\n\n| world | expert | n | expert's min ȳ / P_max |",
    );
    for c in &cols {
        let _ = write!(o, " {c} |");
    }
    o.push_str(" Case 3 (Σ ȳ, stop) − Case 2 (stop) |\n|---|---|---:|---:|");
    for _ in &cols {
        o.push_str("---:|");
    }
    o.push_str("---:|\n");
    let p = Procedure::Converged.key();
    for &w in &cfg.worlds {
        for (e, n) in headline_rows(cfg, w) {
            let expert = s
                .baselines
                .iter()
                .find(|b| b.method == "expert" && b.world == w && b.expert == e)
                .map_or("–".into(), |b| stats::show_y(b.worst_ratio));
            let _ = write!(o, "| {} | {} | {n} | {expert} |", w.key(), e.key());
            for c in &cols {
                let cell = find_group(sm, w, e, n, p, c).map_or("–".into(), |g| {
                    let u = if g.unconverged > 0 {
                        format!(" ({} unconv.)", g.unconverged)
                    } else {
                        String::new()
                    };
                    format!("{}{u}", g.min_at_least_09.show())
                });
                let _ = write!(o, " {cell} |");
            }
            let pair = find_pair(sm, w, e, n, p, &cols[3], &cols[1])
                .map_or("–".into(), |r| show_test(&r.min));
            let _ = writeln!(o, " {pair} |");
        }
    }
    o.push_str(
        "\nThe same groups by the median [quartiles] over seeds of min ȳ itself, beside the \
         expert's own min ȳ (informative where no policy comes near P_max, as from \
         FrozenLake's start):\n\n| world | expert | n | expert's min ȳ |",
    );
    for c in &cols {
        let _ = write!(o, " {c} |");
    }
    o.push_str("\n|---|---|---:|---:|");
    for _ in &cols {
        o.push_str("---:|");
    }
    o.push('\n');
    for &w in &cfg.worlds {
        for (e, n) in headline_rows(cfg, w) {
            let expert = s
                .baselines
                .iter()
                .find(|b| b.method == "expert" && b.world == w && b.expert == e)
                .map_or("–".into(), |b| stats::show_y(b.min));
            let _ = write!(o, "| {} | {} | {n} | {expert} |", w.key(), e.key());
            for c in &cols {
                let cell = find_group(sm, w, e, n, p, c).map_or("–".into(), |g| {
                    let q = g.min_quartiles;
                    format!(
                        "{} [{}, {}]",
                        stats::show_y(q.median),
                        stats::show_y(q.q1),
                        stats::show_y(q.q3)
                    )
                });
                let _ = write!(o, " {cell} |");
            }
            o.push('\n');
        }
    }
    o.push('\n');
}

fn experts_table(o: &mut String, s: &Study) {
    o.push_str(
        "### The experts' own satisfaction\n\nEach expert judged on its world's product \
         (`robustness/baselines.rs`): the paper's shortest-path planner by the fraction of its \
         2 × 24 (order, tie-break) plans from each cell that satisfy φ (its moves are \
         deterministic); `irl::ShortestPath` in the other worlds by the mean over its 24 \
         tie-break preferences of each stationary policy's ȳ; the Boltzmann expert by ȳ of its \
         soft policy (Eq. 5). *Draws kept*: the fraction of the trajectories an expert drew \
         that satisfied φ and were kept (of 200 demonstrations drawn from seed 0; each demonstration's \
         start is drawn once, uniformly over S_I, and redrawn from until one satisfies φ).\n\n\
         | world | expert | min ȳ | mean ȳ | argmin | min ȳ / P_max | P_max min / mean | cells \
         judged | left out | draws kept |\n|---|---|---:|---:|---|---:|---|---:|---|---:|\n",
    );
    for b in s.baselines.iter().filter(|b| b.method == "expert") {
        let _ = writeln!(
            o,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            b.world.key(),
            b.expert.key(),
            stats::show_y(b.min),
            stats::show_y(b.mean),
            b.argmin,
            stats::show_y(b.worst_ratio),
            b.p_max.map_or("–".into(), |(lo, m)| format!("{} / {}", sig(lo, 3), sig(m, 3))),
            b.cells,
            if b.left_out.is_empty() { "–".to_string() } else { b.left_out.join(", ") },
            b.acceptance.map_or("–".to_string(), |a| format!("{:.1}%", 100.0 * a)),
        );
    }
    o.push('\n');
}

fn primary_table(
    o: &mut String,
    s: &Study,
    sm: &VariantSummary,
    world: World,
    e: ExpertKind,
    p: Procedure,
) {
    let cfg = &s.cfg;
    let counts = world.counts(cfg);
    let expert_min = s
        .baselines
        .iter()
        .find(|b| b.method == "expert" && b.expert == e && b.world == world)
        .map_or(f64::NAN, |b| b.min);
    let _ = writeln!(
        o,
        "### {}, {} expert, {}: fraction of seeds with min ȳ / P_max ≥ 0.9\n",
        world.key(),
        e.key(),
        p.short()
    );
    header(o, &["variant"], &counts, &["median min ȳ ÷ expert's (n = max)", "unconverged"]);
    let n_max = counts.iter().copied().max().unwrap_or(0);
    for v in table_variants(&cfg.mus) {
        let cells: Vec<Option<&VerdictGroup>> =
            counts.iter().map(|&n| find_group(sm, world, e, n, p.key(), &v)).collect();
        if cells.iter().all(Option::is_none) {
            continue;
        }
        let _ = write!(o, "| {v} |");
        for c in &cells {
            let _ = write!(o, " {} |", c.map_or("–".into(), |g| g.min_at_least_09.show()));
        }
        let ratio = find_group(sm, world, e, n_max, p.key(), &v)
            .map_or("–".into(), |g| stats::show_ratio(g.median_min / expert_min));
        let unconverged: usize = cells.iter().flatten().map(|g| g.unconverged).sum();
        let _ = writeln!(o, " {ratio} | {unconverged} |");
    }
    o.push('\n');
}

/// A table's header: `left` columns, one `n = …` column per count, `right` columns
/// (numbers right-aligned).
fn header(o: &mut String, left: &[&str], counts: &[usize], right: &[&str]) {
    let names: Vec<String> = left
        .iter()
        .map(|c| c.to_string())
        .chain(counts.iter().map(|n| format!("n = {n}")))
        .chain(right.iter().map(|c| c.to_string()))
        .collect();
    let _ = writeln!(o, "| {} |", names.join(" | "));
    let rules: Vec<&str> =
        (0..names.len()).map(|i| if i < left.len() { "---" } else { "---:" }).collect();
    let _ = writeln!(o, "|{}|", rules.join("|"));
}

fn paired_table(o: &mut String, cfg: &Config, sm: &VariantSummary, world: World, e: ExpertKind) {
    let counts = world.counts(cfg);
    let p = Procedure::Converged.key();
    let _ = writeln!(
        o,
        "### {}, {} expert, converged: paired differences in min ȳ / P_max (b − a per seed)\n",
        world.key(),
        e.key()
    );
    header(o, &["b", "a"], &counts, &[]);
    for (b, a) in comparisons(&cfg.mus) {
        let cells: Vec<Option<&PairedRow>> =
            counts.iter().map(|&n| find_pair(sm, world, e, n, p, &b, &a)).collect();
        if cells.iter().all(Option::is_none) {
            continue;
        }
        let _ = write!(o, "| {b} | {a} |");
        for c in cells {
            let _ = write!(o, " {} |", c.map_or("–".into(), |r| show_test(&r.min)));
        }
        o.push('\n');
    }
    o.push('\n');
}

fn stop_table(o: &mut String, s: &Study, sm: &VariantSummary) {
    o.push_str(
        "### Stop reasons and final ‖∇J‖ (exact) per procedure and variant, over every world, \
         count and expert\n\n| procedure | variant | runs | gradient-norm | relative-change | \
         no-descent | iteration-limit | failed | unconverged | median ‖∇J‖ | largest ‖∇J‖ | \
         ‖∇J‖ > 1 |\n|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    let runs: Vec<&RunRow> = s.runs.iter().chain(&s.maxent_runs).chain(&s.variant_runs).collect();
    for p in ["paper", "exact", "converged"] {
        for v in table_variants(&s.cfg.mus)
            .into_iter()
            .chain([format!("Fig. 4: Case 3 without φ_safe · μ {}", sig(0.01, 2))])
        {
            let rs: Vec<&&RunRow> =
                runs.iter().filter(|r| r.fit.procedure == p && label(r) == v).collect();
            if rs.is_empty() {
                continue;
            }
            let reason =
                |want: Option<StopReason>| rs.iter().filter(|r| r.fit.stop_reason == want).count();
            let norms: Vec<f64> = rs.iter().map(|r| r.fit.exact_grad_norm).collect();
            let unconverged: usize = sm
                .groups
                .iter()
                .filter(|g| g.procedure == p && g.variant == v)
                .map(|g| g.unconverged)
                .sum();
            let _ = writeln!(
                o,
                "| {p} | {v} | {} | {} | {} | {} | {} | {} | {unconverged} | {} | {} | {} |",
                rs.len(),
                reason(Some(StopReason::GradientNorm)),
                reason(Some(StopReason::RelativeChange)),
                reason(Some(StopReason::NoDescent)),
                reason(Some(StopReason::IterationLimit)),
                reason(None),
                sig(stats::median(&norms), 2),
                sig(norms.iter().copied().fold(f64::NAN, f64::max), 2),
                norms.iter().filter(|&&x| x > 1.0).count(),
            );
        }
    }
    o.push('\n');
}

fn figure4_table(o: &mut String, s: &Study) {
    let fig4: Vec<&RunRow> = s.variant_runs.iter().filter(|r| r.task.is_some()).collect();
    if fig4.is_empty() {
        return;
    }
    o.push_str(
        "### Figure 4 over the seeds: Case 3 learned without φ_safe, judged with it\n\n\
         Against Case 3 with φ_safe on the same set (μ = the task's, four demonstrations): \
         the change of mean and min ȳ per seed.\n\n| expert | procedure | seeds | median Δ mean \
         | seeds with Δ mean < −0.001 | median Δ min | seeds with min ≥ 0.9 (without → with) \
         |\n|---|---|---:|---:|---:|---:|---:|\n",
    );
    for e in &s.cfg.experts {
        for p in [Procedure::Exact, Procedure::Converged] {
            let mut dm = Vec::new();
            let mut dmin = Vec::new();
            let (mut hit_without, mut hit_with) = (0, 0);
            for r in fig4.iter().filter(|r| r.expert == *e && r.fit.procedure == p.key()) {
                let with = s.runs.iter().find(|w| {
                    w.expert == r.expert
                        && w.seed == r.seed
                        && w.count == r.count
                        && w.fit.case == 3
                        && w.fit.procedure == r.fit.procedure
                        && w.fit.mu == r.fit.mu
                });
                if let Some(w) = with {
                    dm.push(r.fit.mean.clamp(0.0, 1.0) - w.fit.mean.clamp(0.0, 1.0));
                    dmin.push(r.fit.min.clamp(0.0, 1.0) - w.fit.min.clamp(0.0, 1.0));
                    hit_without += usize::from(r.fit.min >= 0.9);
                    hit_with += usize::from(w.fit.min >= 0.9);
                }
            }
            if dm.is_empty() {
                continue;
            }
            let _ = writeln!(
                o,
                "| {} | {} | {} | {} | {} | {} | {hit_without} → {hit_with} |",
                e.key(),
                p.short(),
                dm.len(),
                sig(stats::median(&dm), 3),
                dm.iter().filter(|&&d| d < -TIE).count(),
                sig(stats::median(&dmin), 3),
            );
        }
    }
    o.push('\n');
}

fn regions_table(o: &mut String, s: &Study, sm: &VariantSummary) {
    o.push_str(
        "### Where the cells below 0.5 are\n\nOf the counted converged runs of each variant \
         on the paper's grid (every expert and count), the fraction with at least one initial cell of ȳ < 0.5 in \
         each region (`robustness/baselines.rs`: upper left = rows 1–4 × columns 1–6, next to \
         yellow; upper right = rows 1–3 × columns 8–10, never demonstrated; elsewhere).\n\n\
         | variant | runs | upper left | upper right | elsewhere |\n|---|---:|---:|---:|---:|\n",
    );
    for v in table_variants(&s.cfg.mus) {
        let gs: Vec<&VerdictGroup> = sm
            .groups
            .iter()
            .filter(|g| g.world == World::Paper && g.variant == v)
            .filter(|g| g.procedure == "converged" || g.procedure == "none")
            .collect();
        let runs: usize = gs.iter().map(|g| g.runs - g.unconverged).sum();
        if runs == 0 {
            continue;
        }
        let region = |name: &str| -> String {
            let k: usize = gs.iter().map(|g| g.below_half.get(name).copied().unwrap_or(0)).sum();
            format!("{:.0}%", 100.0 * k as f64 / runs as f64)
        };
        let _ = writeln!(
            o,
            "| {v} | {runs} | {} | {} | {} |",
            region("upper-left"),
            region("upper-right"),
            region("elsewhere")
        );
    }
    o.push('\n');
}
