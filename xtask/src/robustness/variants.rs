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
//!
//! The report's section on them is [`super::verdicts`].

use super::baselines::BaselineRow;
use super::stats::{self, Fraction, SignTest};
use super::*;
use crate::study::{TIE, Variant, sig};
use irl::{Aggregate, Terminal};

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
        mu,
        variant,
        ..Spec::new(id, case, p)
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
            let id = format!("{}-fig4-case3-{}", set.id(), p.key());
            out.push(Spec {
                learn_formula: Some(no_safe.to_string()),
                ..Spec::new(id, Case::Three, p)
            });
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
pub(crate) fn comparisons(cfg_mus: &[f64]) -> Vec<(String, String)> {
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
