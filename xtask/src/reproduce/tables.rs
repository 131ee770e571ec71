//! The Markdown tables and JSON of the results: number formats, the satisfaction grid of
//! a run, and the pages of Figures 3, 4 and 5.

use super::*;
pub(super) use crate::study::sig;

/// A satisfaction value in a table cell.
pub(super) fn cell(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if v >= 1e-3 {
        format!("{v:.3}")
    } else {
        format!("{v:.1e}")
    }
}

pub(super) fn theta_list(r: &RunRecord) -> String {
    r.fit
        .features
        .iter()
        .zip(&r.fit.theta)
        .map(|(n, t)| format!("{n} = {t:.4}"))
        .collect::<Vec<_>>()
        .join(", ")
}

pub(super) fn stop(r: &RunRecord) -> String {
    serde_json::to_value(r.fit.stop_reason)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_default()
}

/// The 10×10 table of one run.
pub(super) fn grid_table(r: &RunRecord) -> String {
    let n_cols = r.grid.first().map_or(0, Vec::len);
    let mut s = String::from("|   |");
    for c in 1..=n_cols {
        let _ = write!(s, " {c} |");
    }
    s.push_str("\n|---|");
    s.push_str(&"---:|".repeat(n_cols));
    s.push('\n');
    for (i, row) in r.grid.iter().enumerate() {
        let _ = write!(s, "| **{}** |", i + 1);
        for c in row {
            match c {
                CellValue::Value(v) => {
                    let _ = write!(s, " {} |", cell(*v));
                }
                CellValue::Mark(m) => {
                    let _ = write!(s, " **{m}** |");
                }
            }
        }
        s.push('\n');
    }
    s
}

/// The block of one run: numbers, table and picture.
pub(super) fn run_block(r: &RunRecord, heading: &str, svg: &str) -> String {
    let mut s = format!("### {heading}\n\n");
    let _ = writeln!(
        s,
        "min over S_I **{}** at {}, mean **{}**; J_mle = {}; {} iterations ({} evaluations), \
         stopped by {}; ‖∇J‖ = {} (exact gradient: {}); {:.2} s.\n",
        sig(r.fit.min, 4),
        r.fit.argmin,
        sig(r.fit.mean, 4),
        sig(r.fit.j_mle, 6),
        r.fit.iterations,
        r.evaluations,
        stop(r),
        sig(r.fit.grad_norm, 3),
        sig(r.fit.exact_grad_norm, 3),
        r.fit.seconds
    );
    let _ = writeln!(s, "θ: {}.\n", theta_list(r));
    s.push_str(&grid_table(r));
    let _ = writeln!(s, "\n![{heading}]({svg})\n");
    s
}

/// The id of a converged run of a table beside Figure 3: `{prefix}-case2`,
/// `{prefix}-case3-mu0.1`, ….
pub(super) fn run_id(prefix: &str, case: irl::Case, mu: Option<f64>) -> String {
    match mu {
        None => format!("{prefix}-case{}", case.number()),
        Some(m) => format!("{prefix}-case{}-mu{m}", case.number()),
    }
}

/// The run among `others` with `r`'s case and, for Case 3, its μ.
pub(super) fn partner<'a>(r: &RunRecord, others: &'a [RunRecord]) -> Option<&'a RunRecord> {
    others.iter().find(|b| b.fit.case == r.fit.case && (r.fit.case < 3 || b.fit.mu == r.fit.mu))
}

/// The cells of a converged run in a table beside Figure 3's: case, μ, min over S_I, its
/// cell, mean, P_max's min, worst ȳ/P_max, J_mle, J, ‖∇J‖, iterations, stop.
pub(super) fn summary_cells(r: &RunRecord) -> Vec<String> {
    vec![
        r.fit.case.to_string(),
        if r.fit.case == 3 { r.fit.mu.to_string() } else { "–".into() },
        prob(r.fit.min),
        r.fit.argmin.clone(),
        prob(r.fit.mean),
        prob(r.p_max_min),
        prob(r.worst_ratio),
        sig(r.fit.j_mle, 5),
        sig(r.fit.j, 5),
        sig(r.fit.grad_norm, 3),
        r.fit.iterations.to_string(),
        stop(r),
    ]
}

/// The min, mean and J_mle of the run a row is compared with, or `–` without one.
pub(super) fn partner_cells(b: Option<&RunRecord>) -> [String; 3] {
    match b {
        Some(b) => [prob(b.fit.min), prob(b.fit.mean), sig(b.fit.j_mle, 5)],
        None => ["–".into(), "–".into(), "–".into()],
    }
}

/// `| a | b | … |`.
pub(super) fn row(cells: &[String]) -> String {
    format!("| {} |", cells.join(" | "))
}

pub(super) fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

pub(super) fn find(runs: &[RunRecord], case: u8, p: Procedure) -> Option<&RunRecord> {
    runs.iter().find(|r| r.fit.case == case && r.fit.procedure == p.key())
}

/// The paper-gradient vs exact-gradient comparison, one line per case.
pub(super) fn paper_vs_exact(runs: &[RunRecord], cases: &[u8]) -> String {
    let mut s = String::new();
    for &c in cases {
        let (Some(p), Some(e)) = (find(runs, c, Procedure::Paper), find(runs, c, Procedure::Exact))
        else {
            continue;
        };
        let dtheta = max_abs_diff(&p.fit.theta, &e.fit.theta);
        let same = (p.fit.min - e.fit.min).abs() < 5e-4 && (p.fit.mean - e.fit.mean).abs() < 5e-4;
        let _ = writeln!(
            s,
            "- Case {c}: min {} (paper gradient) vs {} (exact), mean {} vs {}, J_mle {} vs {}, \
             |Δθ|∞ = {}, iterations {} vs {}{}.",
            prob(p.fit.min),
            prob(e.fit.min),
            prob(p.fit.mean),
            prob(e.fit.mean),
            sig(p.fit.j_mle, 5),
            sig(e.fit.j_mle, 5),
            sig(dtheta, 3),
            p.fit.iterations,
            e.fit.iterations,
            if same { "; min and mean agree to 5e-4" } else { "" }
        );
    }
    s
}

/// One expert's own satisfaction over S_I (`study::experts`): name, min, its cell, mean,
/// the cells judged and those left out.
pub(super) type ExpertRow = (&'static str, f64, String, f64, usize, Vec<String>);

/// The experts' rows of Figure 3: the paper's planner (its 48 plans) and the Boltzmann
/// expert's soft policy, on the paper's task.
pub(super) fn expert_rows(task: &irl::LoadedTask) -> anyhow::Result<Vec<ExpertRow>> {
    use crate::study::experts;
    let (planner, left) = experts::planner(task)?;
    let soft = experts::boltzmann(task)?;
    let row = |name: &'static str, per: &[(String, f64)], left: Vec<String>| {
        let (min, mean, argmin) = experts::over(per);
        (name, min, argmin, mean, per.len(), left)
    };
    Ok(vec![
        row("shortest-path planner (2 × 24 plans per cell)", &planner, left),
        row("Boltzmann expert's soft policy", &soft, Vec::new()),
    ])
}

pub(super) fn figure3_md(
    paper: &Paper,
    runs: &[RunRecord],
    experts: &[ExpertRow],
    cfg: &Config,
    seconds: f64,
) -> String {
    let mut s = String::from(
        "# Figure 3: the probability of satisfying φ_cs from every initial cell\n\n\
         Generated by `cargo xtask reproduce-paper`; do not edit.\n\n",
    );
    let _ = writeln!(
        s,
        "Task `fixtures/paper/task.ron` ({} demonstrations, S_I = {} cells where `{}` holds), \
         φ_cs = `{}`, γ = {}.{}\n",
        paper.task.demonstrations.len(),
        paper.task.initial.len(),
        paper.task.task.initial.as_deref().unwrap_or("(all)"),
        paper.task.formula,
        paper.task.settings.gamma,
        if cfg.quick {
            " **Reduced configuration (`--quick`): not the committed results.**"
        } else {
            ""
        }
    );
    s.push_str(&configurations_md(paper, cfg));
    s.push_str("## Summary, with the paper's numbers\n\n");
    s.push_str(
        "| case | configuration | min over S_I | (cell) | mean over S_I | P_max: min | worst ȳ/P_max | J_mle | iterations | stop | paper min | paper mean |\n\
         |---|---|---:|---|---:|---:|---:|---:|---:|---|---:|---:|\n",
    );
    for r in runs {
        let (_, pmin, pmean, _) = PAPER[(r.fit.case - 1) as usize];
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            r.fit.case,
            Procedure::of(&r.fit.procedure).short(),
            prob(r.fit.min),
            r.fit.argmin,
            prob(r.fit.mean),
            prob(r.p_max_min),
            prob(r.worst_ratio),
            sig(r.fit.j_mle, 5),
            r.fit.iterations,
            stop(r),
            sig(pmin, 3),
            sig(pmean, 3)
        );
    }
    s.push_str(
        "\nP_max is the best satisfaction any policy achieves from the cell (interval \
         iteration on the judging product, `ltl-irl evaluate --policy optimal`; ε = 1e-9): \
         1 from every initial cell, since the task is always achievable. \"worst ȳ/P_max\" \
         is the least ratio over S_I.\n",
    );
    s.push_str(
        "\nThe experts' own satisfaction, for scale (`xtask/src/study/experts.rs`; the \
         robustness study's experts): the planner that made the fixture's demonstrations, \
         with every order of the greens and every tie-break (its moves are deterministic; \
         cells inside the forbidden corner have no plan and are left out), and the Boltzmann \
         expert's soft policy (Eq. 5).\n\n| expert | min over S_I | (cell) | mean over S_I | \
         cells judged | left out |\n|---|---:|---|---:|---:|---|\n",
    );
    for (name, min, argmin, mean, cells, left) in experts {
        let _ = writeln!(
            s,
            "| {name} | {} | {argmin} | {} | {cells} | {} |",
            prob(*min),
            prob(*mean),
            if left.is_empty() { "–".to_string() } else { left.join(", ") }
        );
    }
    s.push_str("\n## Learned θ, with the paper's\n\n");
    s.push_str("| case | configuration | θ₁ | θ₂ | θ₃ | θ₄ | θ₅ | features |\n|---|---|---:|---:|---:|---:|---:|---|\n");
    for case in 1..=3u8 {
        for r in runs.iter().filter(|r| r.fit.case == case) {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} |",
                case,
                Procedure::of(&r.fit.procedure).short(),
                r.fit.theta.iter().map(|t| format!("{t:.4}")).collect::<Vec<_>>().join(" | "),
                r.fit.features.join(", ")
            );
        }
        let (_, _, _, th) = PAPER[(case - 1) as usize];
        let _ = writeln!(
            s,
            "| {case} | *paper (Fig. 3)* | {} | |",
            th.iter().map(|t| format!("{t:.4}")).collect::<Vec<_>>().join(" | ")
        );
    }
    s.push_str("\n## Paper gradient (Eq. 7) vs exact gradient, same procedure\n\n");
    s.push_str(&paper_vs_exact(runs, &[1, 2, 3]));
    let _ = writeln!(s, "\nFigure 3's nine runs took {seconds:.1} s (in parallel).\n");
    s.push_str("## Tables and heatmaps\n\n");
    s.push_str(
        "ȳ per initial cell under the learned policy (rows and columns from 1 at the top \
         left); **R** (red) and **Y** (yellow) cells are not in S_I and not counted. In the \
         pictures the demonstrations are drawn as paths.\n\n",
    );
    for r in runs {
        let heading = format!("Case {}, {}", r.fit.case, r.fit.description);
        s.push_str(&run_block(r, &heading, &format!("figure3-{}.svg", r.fit.id)));
    }
    s
}

pub(super) fn configurations_md(paper: &Paper, cfg: &Config) -> String {
    let t = &paper.task.settings;
    format!(
        "## Configurations\n\n\
         All runs start from θ = 0, with λ = 0 and Case 3's μ = {mu}, g = sum.\n\n\
         - **paper procedure**: the paper's gradient descent θ ← θ − {step}·∇J, at most {it} \
         iterations, stopping early when ‖∇J‖ ≤ {gt:e} or |ΔJ| ≤ {rt:e}·max(1, |J|) (the \
         task's tolerances). *The paper states neither its step size nor its stopping rule; \
         step {step} and {it} iterations are this project's choice.* Run with the paper's \
         gradient (Eq. 7, π held fixed: not the gradient of J) and with the exact gradient \
         (paper notes, \"Eq. (7) is an approximation\").\n\
         - **converged**: the tool's default, L-BFGS with the exact gradient, run to the \
         task's tolerances (≤ {lit} iterations): a stationary point of J.\n\n",
        mu = t.mu,
        step = cfg.budget.gd_step,
        it = cfg.budget.gd_iters,
        gt = t.grad_tol,
        rt = t.rel_tol,
        lit = cfg.budget.converged_iters.unwrap_or(t.max_iters),
    )
}

pub(super) fn figure4_md(
    paper: &Paper,
    runs: &[RunRecord],
    fig3: &[RunRecord],
    cfg: &Config,
    seconds: f64,
) -> String {
    let mut s = String::from(
        "# Figure 4: Case 3 learned without φ_safe, judged by the full φ_cs\n\n\
         Generated by `cargo xtask reproduce-paper`; do not edit.\n\n",
    );
    let _ = writeln!(
        s,
        "Learned with the formula of `fixtures/paper/task-no-safe.ron`, `{}`; the learned \
         policy is judged by the task's φ_cs, `{}`.{}\n",
        paper.no_safe,
        paper.task.formula,
        if cfg.quick { " **Reduced configuration (`--quick`).**" } else { "" }
    );
    s.push_str(&configurations_md(paper, cfg));
    s.push_str("## Summary, with Figure 3's Case 3 (learned with φ_safe)\n\n");
    s.push_str(
        "| configuration | min over S_I | (cell) | mean over S_I | P_max: min | ȳ at row 7, column 5 | J_mle | iterations | with φ_safe: min | mean | ȳ at r7c5 |\n\
         |---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for r in runs {
        let p = Procedure::of(&r.fit.procedure);
        let with = find(fig3, 3, p);
        let opt = |v: Option<f64>| v.map_or("–".to_string(), prob);
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            p.short(),
            prob(r.fit.min),
            r.fit.argmin,
            prob(r.fit.mean),
            prob(r.p_max_min),
            opt(r.at(7, 5)),
            sig(r.fit.j_mle, 5),
            r.fit.iterations,
            opt(with.map(|w| w.fit.min)),
            opt(with.map(|w| w.fit.mean)),
            opt(with.and_then(|w| w.at(7, 5)))
        );
    }
    s.push_str(
        "\nThe paper remarks on the cell in row 7, column 5, next to the obstacles at (7,4) \
         and (8,6): without φ_safe the learner is not told to avoid red, so a policy from \
         there may cross a red cell, which φ_cs counts as a failure. The column \"ȳ at row 7, \
         column 5\" gives its value here.\n",
    );
    s.push_str("\n## Paper gradient (Eq. 7) vs exact gradient, same procedure\n\n");
    s.push_str(&paper_vs_exact(runs, &[3]));
    let _ = writeln!(s, "\nFigure 4's three runs took {seconds:.1} s.\n");
    s.push_str("## Tables and heatmaps\n\n");
    for r in runs {
        let heading = format!("Case 3 without φ_safe, {}", r.fit.description);
        s.push_str(&run_block(r, &heading, &format!("figure4-{}.svg", r.fit.procedure)));
    }
    s
}

pub(super) fn figure5_md(runs: &[RunRecord], cfg: &Config, seconds: f64) -> String {
    let mut s = String::from(
        "# Figure 5: Case 3 against μ\n\nGenerated by `cargo xtask reproduce-paper`; do not edit.\n\n",
    );
    let _ = writeln!(
        s,
        "J_side = J_mle − μ·Σ_{{S_I}} ȳ minimised by L-BFGS with the exact gradient to the \
         task's tolerances, from {} seeded random θ₀ (uniform in [−1, 1]⁵, seeds {}), for μ = 0 \
         and {} values log-spaced from {} to {}. The runs ran in parallel (rayon).{}\n",
        cfg.seeds.len(),
        cfg.seeds.iter().map(|s| s.to_string()).collect::<Vec<_>>().join(", "),
        cfg.mus.iter().filter(|m| **m > 0.0).count(),
        sig(cfg.mus.iter().copied().filter(|m| *m > 0.0).fold(f64::INFINITY, f64::min), 2),
        sig(cfg.mus.iter().copied().fold(0.0, f64::max), 2),
        if cfg.quick { " **Reduced configuration (`--quick`).**" } else { "" }
    );
    s.push_str("![Figure 5](figure5.svg)\n\n");
    s.push_str("## Over the runs (min … max)\n\n| μ | min over S_I | mean over S_I | J_mle |\n|---:|---|---|---|\n");
    let range = |v: Vec<f64>, f: &dyn Fn(f64) -> String| {
        let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if f(lo) == f(hi) { f(lo) } else { format!("{} … {}", f(lo), f(hi)) }
    };
    for &mu in &cfg.mus {
        let rs: Vec<&RunRecord> = runs.iter().filter(|r| r.fit.mu == mu).collect();
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} |",
            sig(mu, 3),
            range(rs.iter().map(|r| r.fit.min).collect(), &prob),
            range(rs.iter().map(|r| r.fit.mean).collect(), &prob),
            range(rs.iter().map(|r| r.fit.j_mle).collect(), &|v| sig(v, 5))
        );
    }
    s.push_str("\n## Every run\n\n| μ | seed | min over S_I | (cell) | mean over S_I | J_mle | J_side | iterations | stop | θ |\n|---:|---:|---:|---|---:|---:|---:|---:|---|---|\n");
    for r in runs {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            sig(r.fit.mu, 3),
            r.seed.unwrap_or(0),
            prob(r.fit.min),
            r.fit.argmin,
            prob(r.fit.mean),
            sig(r.fit.j_mle, 5),
            sig(r.fit.j, 5),
            r.fit.iterations,
            stop(r),
            r.fit.theta.iter().map(|t| format!("{t:.3}")).collect::<Vec<_>>().join(", ")
        );
    }
    let _ = writeln!(s, "\nFigure 5's {} runs took {seconds:.1} s.", runs.len());
    s
}

/// The JSON file of one figure.
pub(super) fn json(
    paper: &Paper,
    cfg: &Config,
    figure: &str,
    runs: &[RunRecord],
    seconds: f64,
) -> anyhow::Result<String> {
    let v = serde_json::json!({
        "figure": figure,
        "generated_by": "cargo xtask reproduce-paper",
        "quick": cfg.quick,
        "task": "fixtures/paper/task.ron",
        "formula": paper.task.formula,
        "gamma": paper.task.settings.gamma,
        "paper_procedure": { "optimizer": "gd", "step": cfg.budget.gd_step, "max_iters": cfg.budget.gd_iters },
        "paper_figure3": PAPER.iter().map(|(c, min, mean, th)| serde_json::json!({
            "case": c, "min": min, "mean": mean, "theta": th,
        })).collect::<Vec<_>>(),
        "total_seconds": seconds,
        "runs": runs,
    });
    let mut s = serde_json::to_string_pretty(&v)?;
    s.push('\n');
    Ok(s)
}
