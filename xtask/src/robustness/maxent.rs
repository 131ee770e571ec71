//! Not the paper's model: Cases 2 and 3 (at each μ) learned converged on every set under
//! the maximum causal entropy model (`solvers::PolicyModel::MaxEnt`, V = log Σ exp Q),
//! to see whether side information (Case 3 against Case 2) helps under it as under the
//! paper's Boltzmann model (Eq. 3). Its groups' quartiles over seeds, Case 3 against
//! Case 2 under both models, and the report's section.

use super::report::{Quartiles, Summary, SummaryRow, groups, median_cell, pct, quart};
use super::*;
use crate::study::{TIE, sig};
use std::fmt::Write as _;

/// Case 3 against Case 2 under one model, per (expert, count, μ), over seeds.
#[derive(Clone, Debug, Serialize)]
pub(crate) struct SideRow {
    pub(crate) policy_model: PolicyModel,
    pub(crate) expert: ExpertKind,
    pub(crate) count: usize,
    pub(crate) mu: f64,
    pub(crate) seeds: usize,
    /// Fractions of seeds where Case 3's min ȳ is above Case 2's by more than `TIE`, and
    /// below it by more than `TIE`; the same for the mean.
    pub(crate) above_in_min: f64,
    pub(crate) below_in_min: f64,
    pub(crate) above_in_mean: f64,
    pub(crate) below_in_mean: f64,
    /// Quartiles over seeds of Case 3 − Case 2 in min ȳ and in mean ȳ.
    pub(crate) gain_min: Quartiles,
    pub(crate) gain_mean: Quartiles,
}

/// The MaxEnt part of the summary.
#[derive(Clone, Debug, Default)]
pub(crate) struct MaxEntSummary {
    /// The MaxEnt runs' (expert, count, case, procedure, μ) groups.
    pub(crate) rows: Vec<SummaryRow>,
    /// Case 3 against Case 2, MaxEnt and the paper's model's converged runs.
    pub(crate) side: Vec<SideRow>,
}

/// The `config.maxent` of robustness.json (null without MaxEnt runs).
pub(crate) fn config_json(cfg: &Config) -> serde_json::Value {
    if !cfg.maxent {
        return serde_json::Value::Null;
    }
    serde_json::json!({
        "policy_model": PolicyModel::MaxEnt,
        "cases": [2, 3],
        "mus": cfg.mus,
        "procedure": Procedure::Converged.key(),
        "sets": "every set of the study",
    })
}

/// The models compared and the runs of each: MaxEnt's, and the converged runs of Eq. 3.
fn models(s: &Study) -> [(PolicyModel, Vec<&RunRow>); 2] {
    let converged = |r: &&RunRow| r.fit.procedure == Procedure::Converged.key();
    [
        (PolicyModel::MaxEnt, s.maxent_runs.iter().filter(converged).collect()),
        (PolicyModel::Boltzmann, s.runs.iter().filter(converged).collect()),
    ]
}

/// (Case 2, Case 3 at μ) of every seed of (expert, count) among `runs` (every count for
/// `None`).
fn pairs<'a>(
    runs: &[&'a RunRow],
    e: ExpertKind,
    count: Option<usize>,
    mu: f64,
) -> Vec<(&'a RunRow, &'a RunRow)> {
    let of = |r: &&&RunRow| r.expert == e && count.is_none_or(|n| r.count == n);
    runs.iter()
        .filter(of)
        .filter(|r| r.fit.case == 2)
        .filter_map(|c2| {
            let c3 = runs.iter().filter(of).find(|r| {
                r.fit.case == 3 && r.fit.mu == mu && r.seed == c2.seed && r.count == c2.count
            })?;
            Some((*c2, *c3))
        })
        .collect()
}

/// The side row of `pairs`.
fn side_row(
    model: PolicyModel,
    e: ExpertKind,
    count: usize,
    mu: f64,
    p: &[(&RunRow, &RunRow)],
) -> SideRow {
    let k = p.len();
    let frac = |f: &dyn Fn(&RunRow, &RunRow) -> bool| {
        if k == 0 { f64::NAN } else { p.iter().filter(|(a, b)| f(a, b)).count() as f64 / k as f64 }
    };
    let gain = |f: fn(&RunRow) -> f64| {
        Quartiles::of(&p.iter().map(|(a, b)| f(b) - f(a)).collect::<Vec<_>>())
    };
    SideRow {
        policy_model: model,
        expert: e,
        count,
        mu,
        seeds: k,
        above_in_min: frac(&|a, b| b.fit.min - a.fit.min > TIE),
        below_in_min: frac(&|a, b| a.fit.min - b.fit.min > TIE),
        above_in_mean: frac(&|a, b| b.fit.mean - a.fit.mean > TIE),
        below_in_mean: frac(&|a, b| a.fit.mean - b.fit.mean > TIE),
        gain_min: gain(|r| r.fit.min),
        gain_mean: gain(|r| r.fit.mean),
    }
}

/// The MaxEnt summary of a study (empty without MaxEnt runs).
pub(crate) fn summarise(s: &Study) -> MaxEntSummary {
    if s.maxent_runs.is_empty() {
        return MaxEntSummary::default();
    }
    let mut side = Vec::new();
    for (model, runs) in models(s) {
        for &e in &s.cfg.experts {
            for &n in &s.cfg.counts {
                for &mu in &s.cfg.mus {
                    side.push(side_row(model, e, n, mu, &pairs(&runs, e, Some(n), mu)));
                }
            }
        }
    }
    MaxEntSummary { rows: groups(&s.maxent_runs), side }
}

/// The model's name in tables.
fn model_name(m: PolicyModel) -> &'static str {
    if m == PolicyModel::MaxEnt { "MaxEnt" } else { "paper's (Eq. 3)" }
}

/// The report's section (nothing without MaxEnt runs).
pub(crate) fn section(o: &mut String, s: &Study, sm: &Summary) {
    if s.maxent_runs.is_empty() {
        return;
    }
    let cfg = &s.cfg;
    let _ = writeln!(
        o,
        "## Not the paper's model: MaxEnt\n\n**The maximum causal entropy model is not the \
         paper's**: the paper's policy is the Boltzmann policy of Eq. (3) (V = Σ π Q), the \
         model of every other section of this report. Here every set is also learned under \
         maximum causal entropy (Ziebart 2010; `solvers::PolicyModel::MaxEnt`: V(s) = \
         log Σ_a exp Q(s,a), π = exp(Q − V)): Case 2, and Case 3 at μ ∈ {:?}, converged \
         (L-BFGS, exact gradient, the task's tolerances, θ₀ = 0, λ = 0), {} runs (ids ending \
         in `-maxent`, `\"policy_model\": \"maxent\"` in robustness.json's `runs`; their \
         groups in `maxent_summary`, Case 3 against Case 2 in `side_information`). Does side \
         information help under MaxEnt as it does under Eq. 3? Beside each MaxEnt number, the \
         converged run of Eq. 3 on the same set (\"paper's (Eq. 3)\"). The column \"model\" is \
         the learner's; the expert `boltzmann` is one of the two demonstrators, whatever the \
         learner's model.\n",
        cfg.mus,
        s.maxent_runs.len()
    );
    verdict(o, s);
    medians(o, s, sm);
    side_table(o, s, sm);
    maxent_groups(o, sm);
    let med = |case: u8| {
        let v: Vec<f64> =
            s.maxent_runs.iter().filter(|r| r.fit.case == case).map(|r| r.fit.seconds).collect();
        Quartiles::of(&v).median
    };
    let _ = writeln!(
        o,
        "Median wall time of one MaxEnt run: Case 2 {:.3} s, Case 3 {:.3} s. <!-- volatile: \
         timings -->\n",
        med(2),
        med(3)
    );
}

/// Over every set: how often Case 3 is above and below Case 2 under each model.
fn verdict(o: &mut String, s: &Study) {
    let _ = writeln!(
        o,
        "Over every set (both experts, every seed and count), the fraction where Case 3's ȳ is \
         above Case 2's by more than {TIE:e} / below it by more than {TIE:e}, and the median \
         [quartiles] of Case 3 − Case 2:\n\n| model | Case 3 μ | sets | min: above / below | \
         min: Case 3 − Case 2 | mean: above / below | mean: Case 3 − Case 2 |\n\
         |---|---:|---:|---|---|---|---|"
    );
    for (model, runs) in models(s) {
        for &mu in &s.cfg.mus {
            let p: Vec<_> = s.cfg.experts.iter().flat_map(|&e| pairs(&runs, e, None, mu)).collect();
            let r = side_row(model, ExpertKind::ShortestPath, 0, mu, &p);
            let _ = writeln!(
                o,
                "| {} | {mu} | {} | {} / {} | {} | {} / {} | {} |",
                model_name(model),
                r.seeds,
                pct(r.above_in_min),
                pct(r.below_in_min),
                gain(&r.gain_min),
                pct(r.above_in_mean),
                pct(r.below_in_mean),
                gain(&r.gain_mean)
            );
        }
    }
    o.push('\n');
}

/// A quartile triple of differences (signed, three significant digits).
fn gain(q: &Quartiles) -> String {
    let f = |v: f64| if v.is_finite() { sig(v, 3) } else { "–".into() };
    format!("{} [{}, {}]", f(q.median), f(q.q1), f(q.q3))
}

/// Median mean ȳ / median min ȳ per count, MaxEnt beside Eq. 3's converged runs.
fn medians(o: &mut String, s: &Study, sm: &Summary) {
    let cfg = &s.cfg;
    o.push_str(
        "Median over seeds of the **mean** ȳ / of the **min** ȳ over S_I per number of \
         demonstrations, converged runs:\n\n| expert | model | case |",
    );
    for n in &cfg.counts {
        let _ = write!(o, " n = {n} |");
    }
    o.push_str("\n|---|---|---|");
    o.push_str(&"---:|".repeat(cfg.counts.len()));
    o.push('\n');
    let mut cases = vec![(2u8, 0.0, "Case 2".to_string())];
    cases.extend(cfg.mus.iter().map(|&mu| (3, mu, format!("Case 3 μ={mu}"))));
    for e in &cfg.experts {
        for (case, mu, cname) in &cases {
            for model in [PolicyModel::MaxEnt, PolicyModel::Boltzmann] {
                let _ = write!(o, "| {} | {} | {cname} |", e.key(), model_name(model));
                for &n in &cfg.counts {
                    let row = if model == PolicyModel::MaxEnt {
                        sm.maxent.rows.iter().find(|r| {
                            r.expert == *e
                                && r.count == n
                                && r.case == *case
                                && (*case < 3 || r.mu == *mu)
                        })
                    } else {
                        sm.get(*e, n, *case, Procedure::Converged.key(), *mu)
                    };
                    o.push_str(&median_cell(row));
                }
                o.push('\n');
            }
        }
    }
    o.push('\n');
}

/// Per count: the fraction of seeds where Case 3 is above Case 2 in min / in mean.
fn side_table(o: &mut String, s: &Study, sm: &Summary) {
    let cfg = &s.cfg;
    let _ = write!(
        o,
        "Per count, the fraction of seeds where Case 3 is above Case 2 by more than {TIE:e} \
         in the min over S_I / in the mean over S_I:\n\n| expert | model | Case 3 μ |"
    );
    for n in &cfg.counts {
        let _ = write!(o, " n = {n} |");
    }
    o.push_str("\n|---|---|---:|");
    o.push_str(&"---:|".repeat(cfg.counts.len()));
    o.push('\n');
    for e in &cfg.experts {
        for &mu in &cfg.mus {
            for model in [PolicyModel::MaxEnt, PolicyModel::Boltzmann] {
                let _ = write!(o, "| {} | {} | {mu} |", e.key(), model_name(model));
                for &n in &cfg.counts {
                    match sm.maxent.side.iter().find(|r| {
                        r.policy_model == model && r.expert == *e && r.count == n && r.mu == mu
                    }) {
                        Some(r) => {
                            let _ =
                                write!(o, " {} / {} |", pct(r.above_in_min), pct(r.above_in_mean));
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

/// Every MaxEnt group, as the report's "Every group" table.
fn maxent_groups(o: &mut String, sm: &Summary) {
    o.push_str(
        "Every MaxEnt group: median [first quartile, third quartile] over seeds.\n\n| expert | \
         n | case | procedure | μ | seeds | min ȳ | mean ȳ | J_mle |\n\
         |---|---:|---:|---|---:|---:|---|---|---|\n",
    );
    for r in &sm.maxent.rows {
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
    o.push_str(
        "\nJ_mle under MaxEnt is another likelihood than under Eq. 3: the two are not \
         comparable as numbers.\n\n",
    );
}
