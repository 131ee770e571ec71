//! The study v2's section of the report (issue 31): the experts' own satisfaction, the
//! headline, per world and expert the primary metric by variant and count and the paired
//! tests, stop reasons, Figure 4 over the seeds and where the cells below 0.5 are; every
//! number from [`VariantSummary`] or the study's rows ([`super::variants`]).

use super::stats::{self, SignTest};
use super::variants::{
    BC, PairedRow, STATIONARY, VariantSummary, VerdictGroup, comparisons, label,
};
use super::*;
use crate::study::{TIE, sig};
use irl::StopReason;
use std::fmt::Write as _;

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
            let expert = super::baselines::expert_row(s, w, e)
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
            let expert = super::baselines::expert_row(s, w, e)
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
    let expert_min = super::baselines::expert_row(s, world, e).map_or(f64::NAN, |b| b.min);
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
