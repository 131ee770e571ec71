//! The `learning` section of task files, read as `irl::LearningSettings` in the same parse
//! as the rest of the file: defaults, the task-file spelling of each setting, and errors
//! that name the file, line and field.

use irl::{Aggregate, GradientMode, InitTheta, LearningSettings, Optimizer, Task};
use std::path::Path;

fn fixture(rel: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures").join(rel)
}

const INLINE: &str = r#"(
    name: "small",
    model: Grid(rows: ["B.1", ".R2", "..Y"], legend: {'B': ["b"], 'Y': ["y"], 'R': ["r"], '1': ["g1"], '2': ["g2"], '.': ["w"]}, terminal: ["y"]),
    initial: "!r & !y",
    formula: "(r | y) | ((!r U y) & (!y U g1) & (!y U g2))",
    learning: (gamma: 0.9),
)
"#;

/// The error of `INLINE` with `from` replaced by `to`.
fn error_of(from: &str, to: &str) -> String {
    let bad = INLINE.replace(from, to);
    assert_ne!(bad, INLINE, "`{from}` is not in the task");
    Task::parse(&bad, Path::new("t.ron")).expect_err(to).to_string()
}

#[test]
fn unnamed_settings_take_their_defaults() {
    let task = Task::parse(INLINE, Path::new("small.ron")).expect("parse");
    assert_eq!(task.learning, LearningSettings { gamma: 0.9, ..LearningSettings::default() });
    assert_eq!(task.learning.mu, 0.01, "defaults fill the rest");
    assert_eq!(task.learning.optimizer, Optimizer::Lbfgs);
}

#[test]
fn the_paper_task_and_the_chain_task_read_their_settings() {
    let paper = Task::load(fixture("paper/task.ron")).expect("paper task");
    assert_eq!(paper.settings.gamma, 0.9);
    assert_eq!(paper.settings.g, Aggregate::Sum);
    assert_eq!(paper.settings.gradient, GradientMode::Exact);
    let chain = Task::load(fixture("small/chain-task.ron")).expect("chain task");
    assert_eq!(chain.settings.g, Aggregate::SoftMin { tau: 0.1 });
    assert_eq!(chain.settings.optimizer, Optimizer::Gd { step: 0.5 });
    assert_eq!(chain.settings.init, InitTheta::Random { seed: 3 });
    assert_eq!(chain.settings.max_iters, 500);
}

#[test]
fn every_spelling_of_the_enum_settings_reads_and_writes_back() {
    for (g, gradient, optimizer, init) in [
        ("Sum", "Exact", "Lbfgs", "Zeros"),
        ("Mean", "Paper", "GdBacktracking", "Random(seed: 7)"),
        ("SoftMin(tau: 0.1)", "Exact", "Gd(step: 0.01)", "Zeros"),
    ] {
        let text = INLINE.replace(
            "learning: (gamma: 0.9)",
            &format!(
                "learning: (g: {g}, gradient: {gradient}, optimizer: {optimizer}, init: {init})"
            ),
        );
        let task = Task::parse(&text, Path::new("t.ron")).expect(g);
        let again = Task::parse(&task.to_ron(), Path::new("again.ron")).expect("written back");
        assert_eq!(again, task);
    }
    let s = Task::parse(
        &INLINE.replace("(gamma: 0.9)", "(g: SoftMin(tau: 0.5), gradient: Paper)"),
        Path::new("t.ron"),
    )
    .expect("parse")
    .learning;
    assert_eq!((s.g, s.gradient), (Aggregate::SoftMin { tau: 0.5 }, GradientMode::Paper));
}

#[test]
fn a_task_written_by_mdp_reads_with_the_default_settings() {
    let generated = mdp::GridTaskGen { n: 6, seed: 1, obstacle_fraction: 0.1 }.generate().unwrap();
    let text = generated.task.with_learning(LearningSettings::default()).to_ron();
    let task = Task::parse(&text, Path::new("gen.ron")).expect("reparse");
    assert_eq!(task.learning, LearningSettings::default());
}

#[test]
fn setting_errors_name_file_line_and_field() {
    assert_eq!(
        error_of("gamma: 0.9", "gamma: 1.5"),
        "t.ron:6: field `learning.gamma`: γ = 1.5 is not in (0, 1)"
    );
    for (to, needle) in [
        ("gamma: 0.9, mu: -1.0", "t.ron:6: field `learning.mu`: μ = -1 is not ≥ 0"),
        ("gamma: 0.9, lambda: -1.0", "field `learning.lambda`: λ = -1 is not ≥ 0"),
        ("g: SoftMin(tau: 0.0)", "field `learning.g.tau`: τ = 0 is not > 0"),
        ("optimizer: Gd(step: 0.0)", "field `learning.optimizer.step`: step = 0 is not > 0"),
        ("grad_tol: -1.0", "field `learning.grad_tol`: -1 is not ≥ 0"),
        ("rel_tol: -1.0", "field `learning.rel_tol`: -1 is not ≥ 0"),
        // Numbers in short form.
        ("gamma: 0.9, mu: -1e-300", "field `learning.mu`: μ = -1e-300 is not ≥ 0"),
        ("gamma: 1e20", "field `learning.gamma`: γ = 1e20 is not in (0, 1)"),
        // Weights so large that the objective would overflow.
        ("gamma: 0.9, mu: 1e308", "field `learning.mu`: μ = 1e308 is above 1e150"),
        ("g: SoftMin(tau: 1e308)", "field `learning.g.tau`: τ = 1e308 is above 1e150"),
        ("gamma: 0.9, lambda: 1e200", "field `learning.lambda`: λ = 1e200 is above 1e150"),
    ] {
        let e = error_of("gamma: 0.9", to);
        assert!(e.contains(needle), "{to}: {e}");
    }
}

#[test]
fn spelling_errors_name_file_line_column_and_the_choices() {
    for (to, needle) in [
        (
            "g: Max",
            "t.ron:6:19: Unexpected variant named `Max` in enum `Aggregate`, expected one of \
             `Sum`, `Mean`, `SoftMin`, or `LogSum` instead",
        ),
        (
            "gradient: Approx",
            "Unexpected variant named `Approx` in enum `GradientMode`, expected either `Exact` \
             or `Paper` instead",
        ),
        (
            "optimizer: LBFGS",
            "Unexpected variant named `LBFGS` in enum `Optimizer`, expected one of `Lbfgs`, \
             `Gd`, or `GdBacktracking` instead",
        ),
        ("optimizer: Gd", "Expected opening `(`"),
        ("init: Random(seed: 7, extra: 1)", "Unexpected field named `extra` in `Random`"),
        ("g: SoftMin(tau: 1.0, t: 2.0)", "Unexpected field named `t` in `SoftMin`"),
        ("gama: 0.9", "Unexpected field named `gama` in `LearningSettings`"),
    ] {
        let e = error_of("gamma: 0.9", to);
        assert!(e.starts_with("t.ron:6:") && e.contains(needle), "{to}: {e}");
    }
}
