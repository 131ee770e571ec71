//! The robustness study's pictures: satisfaction against the number of demonstrations,
//! box plots per case, heat maps of the worst cells and the worst runs' policies.

use super::report::{PROCS, Quartiles, Summary, case_columns, policy_svg_name, worst_svg_name};
use super::*;
use plotters::coord::Shift;
use plotters::prelude::*;

type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;

fn err<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow::anyhow!("drawing: {e:?}")
}

/// Colours of the case columns (Case 1, Case 2, Case 3 at each μ).
const COLOURS: [RGBColor; 5] = [
    RGBColor(127, 127, 127),
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
];

/// Every picture of the study: (file name, SVG).
pub(crate) fn all(s: &Study, sm: &Summary) -> anyhow::Result<Vec<(String, String)>> {
    let mut out = vec![("robustness-counts.svg".to_string(), counts_svg(s, sm)?)];
    if s.cfg.variants {
        for &w in &s.cfg.worlds {
            for e in w.experts(&s.cfg) {
                out.push((primary_svg_name(w, e), primary_svg(s, sm, w, e)?));
            }
        }
    }
    for (which, name) in [(true, "min"), (false, "mean")] {
        out.push((format!("robustness-box-{name}.svg"), box_svg(s, which)?));
    }
    let grid = &s.paper.grid;
    for (p, pname) in PROCS {
        for (case, mu) in [(1u8, 0.0), (2, 0.0), (3, 0.01)] {
            let Some(w) =
                sm.worst.iter().find(|w| w.case == case && w.procedure == p && w.mu == mu)
            else {
                continue;
            };
            // The fraction of runs whose worst cell each cell is.
            let names = s.paper.task.mdp.state_names();
            let values: Vec<Option<f64>> = (0..grid.n_states())
                .map(|c| {
                    s.paper.task.initial.iter().any(|i| i.idx() == c).then(|| {
                        let n = w.cells.iter().find(|(n, _)| *n == names[c]).map_or(0, |x| x.1);
                        n as f64 / w.runs.max(1) as f64
                    })
                })
                .collect();
            let title = format!(
                "How often each cell is the worst — Case {case}{}, {pname}, {} runs",
                if case == 3 { format!(" μ = {mu}") } else { String::new() },
                w.runs
            );
            out.push((
                worst_svg_name(case, p),
                app::render::task_svg(grid, &[], Some(&values), &title),
            ));
            out.push((policy_svg_name(case, p), policy_of(s, &w.lowest_run)?));
        }
    }
    Ok(out)
}

/// The learned policy of the run `id`, per DFA layer, with its set's demonstrations.
fn policy_of(s: &Study, id: &str) -> anyhow::Result<String> {
    let r = s.runs.iter().find(|r| r.fit.id == id).context("the lowest run is among the runs")?;
    let set = DemoSet { world: World::Paper, expert: r.expert, seed: r.seed, count: r.count };
    let paper = s.paper_for(&set);
    let case = Case::from_number(r.fit.case)?;
    let learner = Learner::new(&paper.task, case, None, None, None)?;
    let opts = Procedure::Converged.options(&paper.task, &s.cfg.budget);
    let pi = learner.policy(&r.fit.theta, &opts)?;
    let layers = app::render::policy_layers(&learner, &pi, &opts, &paper.grid)?;
    let title = format!(
        "{id}: min ȳ {} at {}, mean {}",
        crate::study::sig(r.fit.min, 3),
        r.fit.argmin,
        crate::study::sig(r.fit.mean, 3)
    );
    Ok(app::render::policy_svg(&paper.grid, &layers, &title))
}

/// The label of a log₂-count axis at `x`: the count at whole powers of two, else none.
fn count_label(x: &f64) -> String {
    if (x - x.round()).abs() < 1e-6 {
        format!("{}", 2f64.powf(x.round()) as u64)
    } else {
        String::new()
    }
}

fn with_svg(
    size: (u32, u32),
    draw: impl FnOnce(&Area<'_>) -> anyhow::Result<()>,
) -> anyhow::Result<String> {
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, size).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        draw(&root)?;
        root.present().map_err(err)?;
    }
    Ok(out)
}

/// Median (line) and quartiles (bars) of min and mean ȳ against log₂ of the count, one
/// panel per (expert, statistic), one series per (case, procedure).
fn counts_svg(s: &Study, sm: &Summary) -> anyhow::Result<String> {
    let cfg = &s.cfg;
    let hi = cfg.max_count().max(2) as f64;
    with_svg((1100, 420 * cfg.experts.len() as u32 + 40), |root| {
        let (title, body) = root.split_vertically(40);
        title
            .draw(&Text::new(
                "ȳ over S_I against the number of demonstrations: median and quartiles over seeds \
                 (solid: paper procedure, thin with dots: converged)",
                (12, 12),
                ("sans-serif", 15).into_font(),
            ))
            .map_err(err)?;
        let panels = body.split_evenly((cfg.experts.len(), 2));
        for (k, panel) in panels.iter().enumerate() {
            let e = cfg.experts[k / 2];
            let min = k % 2 == 0;
            let mut chart = ChartBuilder::on(panel)
                .margin(12)
                .caption(
                    format!("{} — {} ȳ", e.key(), if min { "min" } else { "mean" }),
                    ("sans-serif", 14),
                )
                .x_label_area_size(36)
                .y_label_area_size(48)
                .build_cartesian_2d(-0.2..hi.log2() + 0.2, 0.0..1.02)
                .map_err(err)?;
            chart
                .configure_mesh()
                .x_labels(cfg.counts.len() + 1)
                .x_label_formatter(&count_label)
                .x_desc("demonstrations (log scale)")
                .y_desc("ȳ")
                .draw()
                .map_err(err)?;
            for (j, (case, mu, cname)) in case_columns(cfg).into_iter().enumerate() {
                let colour = COLOURS[j % COLOURS.len()];
                for (p, _) in PROCS {
                    let pts: Vec<(f64, Quartiles)> = cfg
                        .counts
                        .iter()
                        .filter_map(|&n| {
                            let r = sm.get(e, n, case, p, mu)?;
                            Some(((n as f64).log2(), if min { r.min } else { r.mean }))
                        })
                        .collect();
                    let conv = p == "converged";
                    let style =
                        if conv { colour.mix(0.8).stroke_width(1) } else { colour.stroke_width(2) };
                    let series = chart
                        .draw_series(LineSeries::new(
                            pts.iter().map(|(x, q)| (*x, q.median)),
                            style,
                        ))
                        .map_err(err)?;
                    if !conv && k == 0 {
                        series.label(cname.clone()).legend(move |(x, y)| {
                            PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(2))
                        });
                    }
                    let dx = if conv { 0.04 } else { -0.04 };
                    chart
                        .draw_series(pts.iter().map(|(x, q)| {
                            PathElement::new(
                                vec![(x + dx, q.q1), (x + dx, q.q3)],
                                colour.mix(0.6).stroke_width(1),
                            )
                        }))
                        .map_err(err)?;
                    if conv {
                        chart
                            .draw_series(
                                pts.iter()
                                    .map(|(x, q)| Circle::new((*x, q.median), 3, colour.filled())),
                            )
                            .map_err(err)?;
                    }
                }
            }
            if k == 0 {
                chart
                    .configure_series_labels()
                    .position(SeriesLabelPosition::LowerRight)
                    .background_style(WHITE.mix(0.85))
                    .border_style(BLACK)
                    .draw()
                    .map_err(err)?;
            }
        }
        Ok(())
    })
}

/// Box plots (quartiles, whiskers to the extremes, median line) of min or mean ȳ per case
/// column, over every seed and count, one panel per (expert, procedure).
fn box_svg(s: &Study, min: bool) -> anyhow::Result<String> {
    let cfg = &s.cfg;
    let cols = case_columns(cfg);
    let what = if min { "min" } else { "mean" };
    with_svg((1100, 380 * cfg.experts.len() as u32 + 40), |root| {
        let (title, body) = root.split_vertically(40);
        title
            .draw(&Text::new(
                format!(
                    "{what} ȳ over S_I per case, over every seed and count ({} sets per box): box = \
                     quartiles, line = median, whiskers = extremes",
                    cfg.seeds.len() * cfg.counts.len()
                ),
                (12, 12),
                ("sans-serif", 15).into_font(),
            ))
            .map_err(err)?;
        let panels = body.split_evenly((cfg.experts.len(), PROCS.len()));
        for (k, panel) in panels.iter().enumerate() {
            let e = cfg.experts[k / PROCS.len()];
            let (p, pname) = PROCS[k % PROCS.len()];
            let mut chart = ChartBuilder::on(panel)
                .margin(12)
                .caption(format!("{} — {pname}", e.key()), ("sans-serif", 14))
                .x_label_area_size(30)
                .y_label_area_size(48)
                .build_cartesian_2d(-0.5..cols.len() as f64 - 0.5, 0.0..1.02)
                .map_err(err)?;
            let names: Vec<String> = cols.iter().map(|c| c.2.clone()).collect();
            chart
                .configure_mesh()
                .disable_x_mesh()
                .x_labels(cols.len())
                .x_label_formatter(&|x: &f64| {
                    let i = x.round();
                    if (x - i).abs() < 1e-6 && i >= 0.0 {
                        names.get(i as usize).cloned().unwrap_or_default()
                    } else {
                        String::new()
                    }
                })
                .y_desc(format!("{what} ȳ"))
                .draw()
                .map_err(err)?;
            for (j, (case, mu, _)) in cols.iter().enumerate() {
                let v: Vec<f64> = s
                    .runs
                    .iter()
                    .filter(|r| {
                        r.expert == e
                            && r.fit.case == *case
                            && r.fit.procedure == p
                            && (*case < 3 || r.fit.mu == *mu)
                    })
                    .map(|r| if min { r.fit.min } else { r.fit.mean })
                    .filter(|x| x.is_finite())
                    .collect();
                if v.is_empty() {
                    continue;
                }
                let q = Quartiles::of(&v);
                let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
                let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                let x = j as f64;
                let colour = COLOURS[j % COLOURS.len()];
                chart
                    .draw_series([
                        Rectangle::new(
                            [(x - 0.3, q.q1), (x + 0.3, q.q3)],
                            colour.mix(0.3).filled(),
                        ),
                        Rectangle::new([(x - 0.3, q.q1), (x + 0.3, q.q3)], colour.stroke_width(1)),
                    ])
                    .map_err(err)?;
                chart
                    .draw_series([
                        PathElement::new(
                            vec![(x - 0.3, q.median), (x + 0.3, q.median)],
                            colour.stroke_width(3),
                        ),
                        PathElement::new(vec![(x, lo), (x, q.q1)], colour.stroke_width(1)),
                        PathElement::new(vec![(x, q.q3), (x, hi)], colour.stroke_width(1)),
                        PathElement::new(
                            vec![(x - 0.12, lo), (x + 0.12, lo)],
                            colour.stroke_width(1),
                        ),
                        PathElement::new(
                            vec![(x - 0.12, hi), (x + 0.12, hi)],
                            colour.stroke_width(1),
                        ),
                    ])
                    .map_err(err)?;
            }
        }
        Ok(())
    })
}

/// The file of [`primary_svg`] for world `w` and expert `e`.
pub(crate) fn primary_svg_name(w: World, e: ExpertKind) -> String {
    format!("robustness-v2-{}-{}.svg", w.key(), e.key())
}

/// The variants drawn by [`primary_svg`], at the first μ.
fn primary_variants(mu: f64) -> Vec<String> {
    let m = crate::study::sig(mu, 2);
    vec![
        "Case 2 · stop".into(),
        "Case 2 · absorb".into(),
        format!("Case 3 · Σ ȳ · stop · μ {m}"),
        format!("Case 3 · Σ ȳ · absorb · μ {m}"),
        format!("Case 3 · Σ log(ε+ȳ) · stop · μ {m}"),
        format!("Case 3 · Σ log(ε+ȳ) · absorb · μ {m}"),
        format!("MaxEnt Case 3 · μ {m}"),
        super::variants::BC.into(),
    ]
}

/// The primary metric (fraction of seeds with min ȳ ≥ 0.9) against log₂ of the count,
/// with its 95% bootstrap interval, one series per variant at the first μ, one panel per
/// procedure.
fn primary_svg(s: &Study, sm: &Summary, w: World, e: ExpertKind) -> anyhow::Result<String> {
    let cfg = &s.cfg;
    let counts = w.counts(cfg);
    let hi = counts.iter().copied().max().unwrap_or(2).max(2) as f64;
    let mu = cfg.mus.first().copied().unwrap_or(0.01);
    let colours: [RGBColor; 8] = [
        RGBColor(31, 119, 180),
        RGBColor(23, 190, 207),
        RGBColor(214, 39, 40),
        RGBColor(255, 127, 14),
        RGBColor(148, 103, 189),
        RGBColor(227, 119, 194),
        RGBColor(44, 160, 44),
        RGBColor(127, 127, 127),
    ];
    let procs = w.procedures(cfg);
    with_svg((1100, 460), |root| {
        let (title, body) = root.split_vertically(40);
        title
            .draw(&Text::new(
                format!(
                    "{}, {} expert: fraction of seeds with min ȳ / P_max ≥ 0.9 against the \
                     number of demonstrations, 95% bootstrap intervals (μ = {mu})",
                    w.key(),
                    e.key()
                ),
                (12, 12),
                ("sans-serif", 15).into_font(),
            ))
            .map_err(err)?;
        let panels = body.split_evenly((1, procs.len()));
        for (k, panel) in panels.iter().enumerate() {
            let p = procs[k];
            let mut chart = ChartBuilder::on(panel)
                .margin(12)
                .caption(p.short(), ("sans-serif", 14))
                .x_label_area_size(36)
                .y_label_area_size(48)
                .build_cartesian_2d(-0.3..hi.log2() + 0.3, -0.02..1.02)
                .map_err(err)?;
            chart
                .configure_mesh()
                .x_labels(hi.log2() as usize + 1)
                .x_label_formatter(&count_label)
                .x_desc("demonstrations (log scale)")
                .y_desc("fraction of seeds")
                .draw()
                .map_err(err)?;
            let variants = primary_variants(mu);
            let width = variants.len() as f64;
            for (j, v) in variants.iter().enumerate() {
                let colour = colours[j % colours.len()];
                let dx = (j as f64 - (width - 1.0) / 2.0) * 0.03;
                let pts: Vec<(f64, super::stats::Fraction)> = counts
                    .iter()
                    .filter_map(|&n| {
                        let g = sm.variants.groups.iter().find(|g| {
                            g.world == w
                                && g.expert == e
                                && g.count == n
                                && &g.variant == v
                                && (g.procedure == p.key() || g.procedure == "none")
                        })?;
                        Some(((n as f64).log2() + dx, g.min_at_least_09))
                    })
                    .filter(|(_, f)| f.n > 0)
                    .collect();
                if pts.is_empty() {
                    continue;
                }
                let series = chart
                    .draw_series(LineSeries::new(
                        pts.iter().map(|(x, f)| (*x, f.value)),
                        colour.stroke_width(2),
                    ))
                    .map_err(err)?;
                if k == 0 {
                    series.label(v.clone()).legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(2))
                    });
                }
                chart
                    .draw_series(pts.iter().map(|(x, f)| {
                        PathElement::new(vec![(*x, f.low), (*x, f.high)], colour.stroke_width(1))
                    }))
                    .map_err(err)?;
                chart
                    .draw_series(
                        pts.iter().map(|(x, f)| Circle::new((*x, f.value), 3, colour.filled())),
                    )
                    .map_err(err)?;
            }
            if k == 0 {
                chart
                    .configure_series_labels()
                    .position(SeriesLabelPosition::UpperLeft)
                    .background_style(WHITE.mix(0.85))
                    .border_style(BLACK)
                    .draw()
                    .map_err(err)?;
            }
        }
        Ok(())
    })
}
