//! Not in the paper: Cases 2 and 3 under finite-trace semantics (LTLf, `docs/ltlf.md`),
//! `ltlf.{md,json}` and a heat map per run.
//!
//! * `fixtures/paper/task-ltlf.ron`, the paper's map with `G !r & F g1 & F g2` read on
//!   episodes that end at yellow: Case 2 and Case 3 at the task's μ and at each other μ of
//!   [`MUS`], converged (L-BFGS, exact gradient, θ₀ = 0, λ = 0), beside the same runs on
//!   the co-safe `fixtures/paper/task.ron` (Figure 3's converged runs, Case 3 at each μ);
//! * `fixtures/small/response-task.ron`, a response requirement `G (key -> F door)` that
//!   no co-safe formula says: Case 2 and Case 3 at its task's μ.

use super::readme::prob;
use super::tables::*;
use super::*;

/// The μ of Case 3's runs on the paper's map besides the task's.
pub(super) const MUS: [f64; 3] = [0.01, 0.1, 1.0];

/// The LTLf variant of the paper's task, in the paper's fixture folder.
pub(super) const LTLF_TASK: &str = "task-ltlf.ron";

/// The response task, relative to the paper's fixture folder.
pub(super) const RESPONSE_TASK: &str = "../small/response-task.ron";

/// The tasks of the page, loaded.
pub(crate) struct Tasks {
    /// `fixtures/paper/task-ltlf.ron`.
    pub(crate) ltlf: Paper,
    /// `fixtures/small/response-task.ron`.
    pub(crate) response: Paper,
}

/// Loads a grid task read under LTLf (its `no_safe` is unused and empty).
fn load_one(path: &Path) -> anyhow::Result<Paper> {
    let task = irl::Task::load(path)
        .with_context(|| format!("loading the LTLf task {}", path.display()))?;
    let grid = task
        .grid
        .clone()
        .with_context(|| format!("{}: the task must be a grid", path.display()))?;
    if task.semantics() != ltl::Semantics::Finite {
        bail!("{}: the task must read its formula under `semantics: Ltlf`", path.display());
    }
    Ok(Paper { task, grid, no_safe: String::new() })
}

/// Loads [`LTLF_TASK`] and [`RESPONSE_TASK`] next to the paper's fixtures.
pub(crate) fn load(fixtures: &Path) -> anyhow::Result<Tasks> {
    Ok(Tasks {
        ltlf: load_one(&fixtures.join(LTLF_TASK))?,
        response: load_one(&fixtures.join(RESPONSE_TASK))?,
    })
}

/// (case, μ) of the runs on the paper's map: Case 2 and Case 3 at the task's μ (`None`),
/// then Case 3 at each μ of [`MUS`] that is not the task's.
fn runs_of(task_mu: f64) -> Vec<(Case, Option<f64>)> {
    let mut v = vec![(Case::Two, None), (Case::Three, None)];
    v.extend(MUS.iter().filter(|&&m| m != task_mu).map(|&m| (Case::Three, Some(m))));
    v
}

/// A converged run.
fn spec(id: String, case: Case, mu: Option<f64>) -> Spec {
    Spec { mu, ..Spec::new(id, case, Procedure::Converged) }
}

/// The runs on the LTLf task (`ltlf-…`).
pub(super) fn ltlf_specs(tasks: &Tasks) -> Vec<Spec> {
    runs_of(tasks.ltlf.task.settings.mu)
        .into_iter()
        .map(|(case, mu)| spec(run_id("ltlf", case, mu), case, mu))
        .collect()
}

/// The same runs on the co-safe task (`cosafe-…`), at the LTLf runs' μ.
pub(super) fn co_safe_specs(tasks: &Tasks) -> Vec<Spec> {
    let task_mu = tasks.ltlf.task.settings.mu;
    runs_of(task_mu)
        .into_iter()
        .map(|(case, mu)| {
            let at = (case == Case::Three).then_some(mu.unwrap_or(task_mu));
            spec(run_id("cosafe", case, mu), case, at)
        })
        .collect()
}

/// The runs on the response task (`ltlf-response-…`), at its μ.
pub(super) fn response_specs() -> Vec<Spec> {
    [Case::Two, Case::Three]
        .into_iter()
        .map(|case| spec(run_id("ltlf-response", case, None), case, None))
        .collect()
}

/// The files written, in the order written: a heat map per LTLf run (the paper's map,
/// then the response task), the Markdown, the JSON.
pub(crate) fn names(tasks: &Tasks) -> Vec<String> {
    let mut v: Vec<String> = ltlf_specs(tasks)
        .into_iter()
        .chain(response_specs())
        .map(|s| format!("{}.svg", s.id))
        .collect();
    v.extend(["ltlf.md".to_string(), "ltlf.json".to_string()]);
    v
}

/// A run's name in titles and headings.
pub(super) fn title(r: &RunRecord, task: &str) -> String {
    let mu = if r.fit.case == 3 { format!(" μ = {}", r.fit.mu) } else { String::new() };
    format!("{task}, Case {}{mu}, L-BFGS converged, LTLf", r.fit.case)
}

/// What every page and JSON says the runs are.
const NOT_IN_THE_PAPER: &str = "Cases 2 and 3 converged under finite-trace semantics (LTLf, \
    docs/ltlf.md): the paper's map with G !r & F g1 & F g2, an episode ending at yellow, \
    beside the co-safe runs of the paper's task, and a response task G (key -> F door) that \
    no co-safe formula says; the paper reads its formula co-safe";

/// The page `ltlf.md`.
pub(super) fn markdown(
    paper: &Paper,
    tasks: &Tasks,
    runs: &[RunRecord],
    co_safe: &[RunRecord],
    response: &[RunRecord],
    cfg: &Config,
) -> String {
    let mut s = String::from(
        "# Not in the paper: Cases 2 and 3 under finite-trace semantics (LTLf)\n\n\
         Generated by `cargo xtask reproduce-paper`; do not edit.\n\n",
    );
    let (t, rt) = (&tasks.ltlf.task, &tasks.response.task);
    let _ = writeln!(
        s,
        "**This page is not a result of the paper.** The paper reads its specification as a \
         co-safe formula on infinite words, the reading of every other figure here. This page \
         reads formulas on finite traces instead (LTLf, [docs/ltlf.md](../ltlf.md); a task \
         file's `semantics: Ltlf`): an episode ends when it enters a terminal state of the \
         model, and it satisfies φ when the DFA, having read the labels of every state \
         visited, the last included, accepts. ȳ is the probability of ending accepted. \
         No number of the paper applies to it.{}\n",
        if cfg.quick { " **Reduced configuration (`--quick`).**" } else { "" }
    );
    let _ = writeln!(
        s,
        "- `fixtures/paper/task-ltlf.ron`: the paper's map, demonstrations, S_I ({} cells), \
         features and γ = {}, with φ = `{}` under LTLf (yellow is terminal: \"never red, both \
         greens before the episode ends\"). The co-safe columns are this project's runs of the \
         same configuration on `fixtures/paper/task.ron` (φ_cs = `{}`; for Cases 2 and 3 at \
         μ = {}, Figure 3's converged runs).",
        t.mdp.initial().count(),
        t.settings.gamma,
        t.formula,
        paper.task.formula,
        t.settings.mu,
    );
    let _ = writeln!(
        s,
        "- `fixtures/small/response-task.ron`: a {}×{} grid (`response-map.txt`: exit `E` \
         terminal, door `D`, a row of keys `K`; slip {}), {} initial cells, {} \
         demonstrations, φ = `{}` (every key picked up is used at a door before the episode \
         ends), features {}, γ = {}, μ = {}. φ is not co-safe (`ltl-irl dfa` refuses it \
         without `--semantics ltlf`), so it has no co-safe columns.\n",
        tasks.response.grid.n_rows(),
        tasks.response.grid.n_cols(),
        slip_of(rt),
        rt.mdp.initial().count(),
        rt.demonstrations.len(),
        rt.formula,
        response.first().map_or(String::new(), |r| r.fit.features.join(", ")),
        rt.settings.gamma,
        rt.settings.mu,
    );
    let ts = &t.settings;
    let _ = writeln!(
        s,
        "Every run: L-BFGS with the exact gradient, from θ = 0, λ = 0, g = sum, to the task's \
         tolerances (‖∇J‖ ≤ {:e} or |ΔJ| ≤ {:e}·max(1, |J|), ≤ {} iterations); on the paper's \
         map Case 2, and Case 3 at μ = {} (the task's μ is {}).\n",
        ts.grad_tol,
        ts.rel_tol,
        cfg.budget.converged_iters.unwrap_or(ts.max_iters),
        runs.iter()
            .filter(|r| r.fit.case == 3)
            .map(|r| r.fit.mu.to_string())
            .collect::<Vec<_>>()
            .join(", "),
        ts.mu,
    );
    summary_table(&mut s, runs, co_safe, response);
    against_co_safe(&mut s, runs, co_safe);
    response_section(&mut s, response);
    theta_table(&mut s, runs, co_safe, response);
    s.push_str("\n## Tables and heatmaps\n\n");
    s.push_str(
        "ȳ per initial cell under the policy learned under LTLf (rows and columns from 1 at \
         the top left); marked cells (**R**, **Y** on the paper's map, the exit **E** of the \
         response task) are not in S_I.\n\n",
    );
    for r in runs {
        s.push_str(&run_block(r, &title(r, "Paper's map"), &format!("{}.svg", r.fit.id)));
    }
    for r in response {
        s.push_str(&run_block(r, &title(r, "Response task"), &format!("{}.svg", r.fit.id)));
    }
    s
}

/// The slip probability of a grid task (0 for any other model).
fn slip_of(task: &irl::LoadedTask) -> f64 {
    match task.task.model {
        mdp::ModelSpec::Grid { slip, .. } => slip,
        _ => 0.0,
    }
}

/// A probability of never ending: `prob`, or "< 1e-12" for rounding noise.
fn never(v: f64) -> String {
    if v < 1e-12 { "< 1e-12".into() } else { prob(v) }
}

/// The summary: Figure 3's columns for each LTLf run, the co-safe run beside it.
fn summary_table(s: &mut String, runs: &[RunRecord], co_safe: &[RunRecord], resp: &[RunRecord]) {
    s.push_str("## Summary, with the co-safe runs beside it\n\n");
    s.push_str(
        "| task | case | μ | min over S_I | (cell) | mean over S_I | P_max: min | worst ȳ/P_max | J_mle | J | ‖∇J‖ | iterations | stop | never ends: max | co-safe min | co-safe mean | co-safe J_mle |\n\
         |---|---|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---|---:|---:|---:|---:|\n",
    );
    let rows = runs.iter().map(|r| ("paper's map", r)).chain(resp.iter().map(|r| ("response", r)));
    for (task, r) in rows {
        let b = if task == "response" { None } else { partner(r, co_safe) };
        let mut cells = vec![task.to_string()];
        cells.extend(summary_cells(r));
        cells.push(r.never_ends_max.map_or("–".to_string(), never));
        cells.extend(partner_cells(b));
        let _ = writeln!(s, "{}", row(&cells));
    }
    s.push_str(
        "\nJ is the objective minimised: J_mle for Case 2, J_side = J_mle − μ·Σ_{S_I} ȳ for \
         Case 3. P_max is the best achievable ȳ (interval iteration on the judging product, \
         ε = 1e-9; under LTLf the best probability of ending accepted, `ltl-irl evaluate \
         --policy optimal`). \"never ends: max\" is the largest probability over S_I that an \
         episode under the learned policy never enters a terminal state (so is never \
         accepted; `ltl-irl evaluate` prints it for LTLf tasks). The co-safe columns: the \
         same case and μ on `fixtures/paper/task.ron`; the response task has none.\n",
    );
}

/// The LTLf runs on the paper's map against the co-safe ones.
fn against_co_safe(s: &mut String, runs: &[RunRecord], co_safe: &[RunRecord]) {
    s.push_str("\n## LTLf against co-safe on the paper's map\n\n");
    s.push_str(
        "On this map the two readings judge a policy alike: yellow is terminal, so an \
         episode ends at yellow in both, and `G !r & F g1 & F g2` at the end of the episode \
         says what φ_cs says on the same episode. The product the policy is learned on \
         differs: the LTLf automaton is accepting once both greens are visited without red \
         (the episode must still end at yellow to count), φ_cs's only at yellow, so Table \
         1's f2_accept and f3_progress reward different steps and θ differs (table below). \
         The satisfaction of the learned policies, LTLf − co-safe:\n\n",
    );
    for r in runs {
        let Some(b) = partner(r, co_safe) else { continue };
        let mu = if r.fit.case == 3 { format!(" μ = {}", r.fit.mu) } else { String::new() };
        let _ = writeln!(
            s,
            "- Case {}{mu}: min {} − {} = {}, mean {} − {} = {}, J_mle {} − {} \
             = {}.",
            r.fit.case,
            prob(r.fit.min),
            prob(b.fit.min),
            sig(r.fit.min - b.fit.min, 2),
            prob(r.fit.mean),
            prob(b.fit.mean),
            sig(r.fit.mean - b.fit.mean, 2),
            sig(r.fit.j_mle, 6),
            sig(b.fit.j_mle, 6),
            sig(r.fit.j_mle - b.fit.j_mle, 2),
        );
    }
    let gap = |f: fn(&RunRecord) -> f64| {
        runs.iter()
            .filter_map(|r| partner(r, co_safe).map(|b| (f(r) - f(b)).abs()))
            .fold(0.0, f64::max)
    };
    let _ = writeln!(
        s,
        "\nThe largest differences: {} in the min over S_I, {} in the mean, {} in J_mle.",
        sig(gap(|r| r.fit.min), 2),
        sig(gap(|r| r.fit.mean), 2),
        sig(gap(|r| r.fit.j_mle), 2),
    );
}

/// The response task's runs in words.
fn response_section(s: &mut String, resp: &[RunRecord]) {
    s.push_str("\n## The response task\n\n");
    let (Some(c2), Some(c3)) =
        (resp.iter().find(|r| r.fit.case == 2), resp.iter().find(|r| r.fit.case == 3))
    else {
        return;
    };
    let _ = writeln!(
        s,
        "Case 2 reaches ȳ min {} (at {}) and mean {}; Case 3 (μ = {}) min {} (at {}) and mean \
         {}, against P_max min {} and mean {}: Case 3 − Case 2 = {} (min), {} (mean), at \
         J_mle {} against {}; {}. What the \
         two policies do differently, and why ȳ stays below P_max, is in \
         [docs/ltlf.md](../ltlf.md), \"What co-safe formulas cannot say\".",
        prob(c2.fit.min),
        c2.fit.argmin,
        prob(c2.fit.mean),
        c3.fit.mu,
        prob(c3.fit.min),
        c3.fit.argmin,
        prob(c3.fit.mean),
        prob(c3.p_max_min),
        prob(c3.p_max_mean),
        sig(c3.fit.min - c2.fit.min, 2),
        sig(c3.fit.mean - c2.fit.mean, 2),
        sig(c3.fit.j_mle, 6),
        sig(c2.fit.j_mle, 6),
        match resp.iter().filter_map(|r| r.never_ends_max).fold(0.0, f64::max) {
            v if v < 1e-9 => "under both, every episode ends (never ends: max < 1e-9)".to_string(),
            v => format!("an episode never ends with probability up to {}", prob(v)),
        },
    );
}

/// θ of each LTLf run and of its co-safe partner.
fn theta_table(s: &mut String, runs: &[RunRecord], co_safe: &[RunRecord], resp: &[RunRecord]) {
    s.push_str("\n## Learned θ\n\n| task | case | μ | reading | θ |\n|---|---|---:|---|---|\n");
    let mu = |r: &RunRecord| if r.fit.case == 3 { r.fit.mu.to_string() } else { "–".into() };
    for r in runs {
        let _ =
            writeln!(s, "| paper's map | {} | {} | LTLf | {} |", r.fit.case, mu(r), theta_list(r));
        if let Some(b) = partner(r, co_safe) {
            let _ = writeln!(
                s,
                "| paper's map | {} | {} | co-safe | {} |",
                r.fit.case,
                mu(r),
                theta_list(b)
            );
        }
    }
    for r in resp {
        let _ = writeln!(s, "| response | {} | {} | LTLf | {} |", r.fit.case, mu(r), theta_list(r));
    }
}

/// The JSON file `ltlf.json`: the LTLf runs (records as in the figures' JSON, with
/// `semantics: "ltlf"`), the co-safe runs beside them and the response task's runs.
pub(super) fn json(
    tasks: &Tasks,
    cfg: &Config,
    runs: &[RunRecord],
    co_safe: &[RunRecord],
    response: &[RunRecord],
    seconds: f64,
) -> anyhow::Result<String> {
    let t = &tasks.ltlf.task.settings;
    let v = serde_json::json!({
        "figure": "ltlf",
        "not_in_the_paper": NOT_IN_THE_PAPER,
        "generated_by": "cargo xtask reproduce-paper",
        "quick": cfg.quick,
        "task": "fixtures/paper/task-ltlf.ron",
        "formula": tasks.ltlf.task.formula,
        "co_safe_task": "fixtures/paper/task.ron",
        "response_task": "fixtures/small/response-task.ron",
        "response_formula": tasks.response.task.formula,
        "semantics": ltl::Semantics::Finite,
        "gamma": t.gamma,
        "converged": { "optimizer": "lbfgs", "max_iters": cfg.budget.converged_iters.unwrap_or(t.max_iters),
                       "grad_tol": t.grad_tol, "rel_tol": t.rel_tol },
        "mus": MUS,
        "response_mu": tasks.response.task.settings.mu,
        "total_seconds": seconds,
        "runs": runs,
        "co_safe_runs": co_safe,
        "response_runs": response,
    });
    let mut s = serde_json::to_string_pretty(&v)?;
    s.push('\n');
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_response_formula_is_not_co_safe_and_the_tasks_read_ltlf() {
        let tasks = load(&crate::workspace_root().join("fixtures/paper")).unwrap();
        let f = &tasks.response.task.formula;
        let opts = ltl::BuildOptions::default();
        assert!(ltl::Dfa::build_as(f, ltl::Semantics::CoSafe, &opts).is_err(), "{f}");
        assert!(ltl::Dfa::build_as(f, ltl::Semantics::Finite, &opts).is_ok(), "{f}");
        assert_eq!(tasks.ltlf.task.semantics(), ltl::Semantics::Finite);
        assert_eq!(
            names(&tasks)[..2],
            ["ltlf-case2.svg".to_string(), "ltlf-case3.svg".to_string()]
        );
    }
}
