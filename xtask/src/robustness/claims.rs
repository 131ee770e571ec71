//! The claims section of the robustness report: the paper's claims as a table
//! ([`CLAIMS`]), each checked on the study by its own function, written by one loop.

use super::report::{OrderingRow, PROCS, Summary, p3, pct, policy_svg_name, quart};
use super::*;
use crate::study::{TIE, sig};
use std::fmt::Write as _;

/// One of the paper's claims: what it says, and how the study checks it.
pub(super) struct Claim {
    /// The claim, as the report states it (in italics).
    pub(super) says: &'static str,
    /// What follows the statement in each of its lines (one per procedure or group it is
    /// checked on): the conditions, the verdict, the numbers and the table they are in.
    check: fn(&Study, &Summary) -> Vec<String>,
}

/// The claims, in the order of the report.
pub(super) const CLAIMS: [Claim; 7] = [
    Claim {
        says: "Case 1 < Case 2 < Case 3 in the min over S_I (Fig. 3, μ = 0.01)",
        check: |_, sm| vec![ordering(sm, |r| r.holds_in_min)],
    },
    Claim {
        says: "Case 1 < Case 2 < Case 3 in the mean over S_I (Fig. 3, μ = 0.01)",
        check: |_, sm| vec![ordering(sm, |r| r.holds_in_mean)],
    },
    Claim { says: "Side information matters most when the examples are scarce", check: scarce },
    Claim {
        says: "Case 3 (μ = 0.01) reaches min 0.962 / mean 0.999 with four demonstrations",
        check: level,
    },
    Claim {
        says: "Run to convergence, the side term needs a larger μ than the paper's 0.01",
        check: larger_mu,
    },
    Claim {
        says: "Case 2's unsatisfied cells are in the undemonstrated upper right",
        check: corner,
    },
    Claim {
        says: "The paper's published Case 2 θ leaves some cells unsatisfied (its min 0.430)",
        check: published,
    },
];

/// The claims, each with its number and the command that shows it.
pub(super) fn claims(o: &mut String, s: &Study, sm: &Summary) {
    let cmd = "`cargo xtask robustness` (docs/results/robustness.json)";
    o.push_str("## Claims\n\n");
    let _ = writeln!(
        o,
        "Each line: the paper's claim, what this study finds, the numbers, and where they \
         come from ({cmd}). A claim *holds across sets* when it holds in at least 90% of the \
         (expert, seed, count) sets under both procedures, *only under early stopping* when \
         it does under the paper procedure but not converged, and *does not hold* otherwise.\n"
    );
    for claim in &CLAIMS {
        for finding in (claim.check)(s, sm) {
            let _ = writeln!(o, "- *{}*{finding}", claim.says);
        }
    }
    o.push('\n');
}

/// The fraction of sets where the ordering holds at μ = 0.01 under procedure `p`, by
/// `which` (in the min or in the mean), and the number of sets.
fn ordering_fraction(sm: &Summary, p: &str, which: fn(&OrderingRow) -> f64) -> (f64, usize) {
    let rows: Vec<&OrderingRow> =
        sm.ordering.iter().filter(|r| r.procedure == p && r.mu == 0.01).collect();
    let n: usize = rows.iter().map(|r| r.seeds).sum();
    let ok: f64 = rows.iter().map(|r| which(r) * r.seeds as f64).sum();
    (if n == 0 { f64::NAN } else { ok / n as f64 }, n)
}

/// The ordering at μ = 0.01, in the min or the mean (`which`).
fn ordering(sm: &Summary, which: fn(&OrderingRow) -> f64) -> String {
    let (gd, n) = ordering_fraction(sm, "exact", which);
    let (cv, _) = ordering_fraction(sm, "converged", which);
    let verdict = if gd >= 0.9 && cv >= 0.9 {
        "**holds across sets**"
    } else if gd >= 0.9 {
        "**holds only under early stopping**"
    } else {
        "**does not hold**"
    };
    format!(
        ": {verdict} — in {} of {n} sets under the paper procedure, {} converged (table \
         \"Case 1 < Case 2 < Case 3\").",
        pct(gd),
        pct(cv)
    )
}

/// Side information matters most when examples are scarce: the gain of Case 3 over
/// Case 2 in median min and mean at the smallest and the largest count.
fn scarce(s: &Study, sm: &Summary) -> Vec<String> {
    let cfg = &s.cfg;
    let (lo, hi) =
        (cfg.counts.first().copied().unwrap_or(1), cfg.counts.last().copied().unwrap_or(1));
    let mut lines = Vec::new();
    for (p, pname) in PROCS {
        let mut parts = Vec::new();
        let mut scarce_more = 0;
        let mut total = 0;
        for e in &cfg.experts {
            let gain = |n: usize| -> Option<(f64, f64)> {
                let a = sm.get(*e, n, 2, p, 0.0)?;
                let b = sm.get(*e, n, 3, p, 0.01)?;
                Some((b.min.median - a.min.median, b.mean.median - a.mean.median))
            };
            if let (Some(g1), Some(g2)) = (gain(lo), gain(hi)) {
                for (a, b) in [(g1.0, g2.0), (g1.1, g2.1)] {
                    if a.abs().max(b.abs()) <= TIE {
                        continue;
                    }
                    total += 1;
                    scarce_more += usize::from(a > b + TIE);
                }
                parts.push(format!(
                    "{}: min {} at n = {lo} vs {} at n = {hi}, mean {} vs {}",
                    e.key(),
                    sig(g1.0, 2),
                    sig(g2.0, 2),
                    sig(g1.1, 2),
                    sig(g2.1, 2)
                ));
            }
        }
        let v = if total == 0 {
            "not testable (no gain above the tie)"
        } else if scarce_more == total {
            "holds"
        } else if scarce_more == 0 {
            "does not hold"
        } else {
            "holds in part"
        };
        lines.push(format!(
            " ({pname}): **{v}** \
             (in {scarce_more} of {total} comparisons the gain at n = {lo} exceeds the gain at \
             n = {hi} by more than {TIE:e}; pairs where both gains are within {TIE:e} are not \
             counted) — gain of Case 3 (μ = 0.01) over Case 2 in median ȳ, {} (table \
             \"Headline\").",
            parts.join("; ")
        ));
    }
    lines
}

/// Case 3's level: the paper's 0.962 / 0.999 at four demonstrations.
fn level(s: &Study, sm: &Summary) -> Vec<String> {
    PROCS
        .iter()
        .map(|&(p, pname)| {
            let parts: Vec<String> = s
                .cfg
                .experts
                .iter()
                .filter_map(|e| {
                    let r = sm.get(*e, 4, 3, p, 0.01)?;
                    let ok = r.min.median >= 0.9 && r.mean.median >= 0.99;
                    Some(format!(
                        "{} **{}**: {} / {}",
                        e.key(),
                        if ok { "holds" } else { "does not hold" },
                        quart(&r.min),
                        quart(&r.mean)
                    ))
                })
                .collect();
            format!(
                " ({pname}; holds when the median min ≥ 0.9 and the median mean ≥ 0.99) — median \
                 [quartiles] min / mean at n = 4: {} (table \"Every group\").",
                parts.join("; ")
            )
        })
        .collect()
}

/// Larger μ: Case 3 converged median min at each μ, n = 4.
fn larger_mu(s: &Study, sm: &Summary) -> Vec<String> {
    let cfg = &s.cfg;
    let parts: Vec<String> = cfg
        .experts
        .iter()
        .map(|e| {
            let v: Vec<String> = cfg
                .mus
                .iter()
                .map(|&mu| {
                    sm.get(*e, 4, 3, "converged", mu)
                        .map_or("–".into(), |r| format!("μ={mu}: {}", p3(r.min.median)))
                })
                .collect();
            let low = sm.get(*e, 4, 3, "converged", 0.01).is_some_and(|r| r.min.median < 0.5);
            let high = cfg
                .mus
                .last()
                .and_then(|&mu| sm.get(*e, 4, 3, "converged", mu))
                .is_some_and(|r| r.min.median >= 0.9);
            let verdict = if low && high { "holds" } else { "does not hold" };
            format!("{} **{verdict}** ({})", e.key(), v.join(", "))
        })
        .collect();
    vec![format!(
        " (holds when the median min ȳ of Case 3 converged at n = 4 is below 0.5 at μ = 0.01 and at \
         least 0.9 at the largest μ): {} (table \"Every group\").",
        parts.join("; ")
    )]
}

/// Where Case 2 fails: the regions of its cells below 0.5, counted over every run (not
/// the argmin alone, which names one cell per run).
fn corner(s: &Study, _: &Summary) -> Vec<String> {
    let mut out = Vec::new();
    for p in ["exact", "converged"] {
        let runs: Vec<&RunRow> =
            s.runs.iter().filter(|r| r.fit.case == 2 && r.fit.procedure == p).collect();
        if runs.is_empty() {
            continue;
        }
        let with = |region: &str| {
            runs.iter().filter(|r| r.below_half.get(region).copied().unwrap_or(0) > 0).count()
        };
        let cells = |region: &str| -> usize {
            runs.iter().map(|r| r.below_half.get(region).copied().unwrap_or(0)).sum()
        };
        let (ur, ul, el) = (with("upper-right"), with("upper-left"), with("elsewhere"));
        let failing = runs.iter().filter(|r| r.below_half.values().any(|&n| n > 0)).count();
        let holds = ur * 2 > failing && ur >= ul && ur >= el;
        out.push(format!(
            " ({p}): **{}** — of {} runs, {failing} leave a cell below 0.5; {ur} of them in rows \
             1–3 × columns 8–10 ({} cells in all), {ul} in rows 1–4 × columns 1–6 ({} cells), \
             {el} elsewhere ({} cells) (holds when most failing runs fail in the upper right and \
             no region fails more often; table \"Where the cells below 0.5 are\", [policy]({})).",
            if holds { "holds" } else { "does not hold" },
            runs.len(),
            cells("upper-right"),
            cells("upper-left"),
            cells("elsewhere"),
            policy_svg_name(2, p)
        ));
    }
    out
}

/// The published θ of Case 2.
fn published(s: &Study, _: &Summary) -> Vec<String> {
    s.paper_theta
        .iter()
        .find(|r| r.case == 2)
        .map(|r| {
            format!(
                ": **{}** (holds when its min ȳ on the fixture is below 0.9) — on every set it gives \
                 min {} at {} / mean {} (its ȳ does not depend on the demonstrations; table \"The \
                 paper's published θ\").",
                if r.min < 0.9 { "holds" } else { "does not hold on this fixture" },
                p3(r.min),
                r.argmin,
                p3(r.mean)
            )
        })
        .into_iter()
        .collect()
}
