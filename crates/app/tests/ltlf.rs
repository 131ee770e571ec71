//! Tasks read under finite-trace semantics (`semantics: Ltlf`, docs/ltlf.md), on the
//! paper's map: the LTLf task of the paper's intent (`G !r & F g1 & F g2`, yellow ends
//! the episode) has the co-safe task's uniform-policy ȳ, learns to a stationary point,
//! says how likely an episode never ends, and a model without terminal states is
//! refused with the fix.

mod common;
use common::*;

fn ltlf_task() -> String {
    fixture("task-ltlf.ron").to_str().unwrap().to_string()
}

/// The paper's LTLf task, edited by `edit` (its map and demonstrations by absolute
/// path), in `dir`.
fn edited(dir: &std::path::Path, edit: impl Fn(String) -> String) -> String {
    let text = std::fs::read_to_string(fixture("task-ltlf.ron")).unwrap();
    let text = text
        .replace("\"map.txt\"", &format!("{:?}", fixture("map.txt")))
        .replace("\"demos.ron\"", &format!("{:?}", fixture("demos.ron")));
    let path = dir.join("task.ron");
    std::fs::write(&path, edit(text)).unwrap();
    path.to_str().unwrap().to_string()
}

#[test]
fn the_ltlf_task_has_the_co_safe_tasks_uniform_satisfaction() {
    let y = |task: &str| {
        let e = json(&["evaluate", task, "--policy", "uniform", "--format", "json"]);
        let y = floats(&e["y_bar"]);
        let init: Vec<usize> = e["initial_states"]
            .as_array()
            .unwrap()
            .iter()
            .map(|s| s.as_u64().unwrap() as usize)
            .collect();
        (init.iter().map(|&s| y[s]).collect::<Vec<f64>>(), e)
    };
    let (finite, e) = y(&ltlf_task());
    let (co_safe, c) = y(&paper_task());
    assert_eq!(finite.len(), 86);
    for (a, b) in finite.iter().zip(&co_safe) {
        assert!((a - b).abs() <= 1e-12, "{a} vs {b}");
    }
    assert_eq!(e["semantics"], "ltlf");
    assert!(c.get("semantics").is_none(), "co-safe documents keep their keys");
    // Every uniform walk on the map ends in yellow eventually.
    assert!(e["never_ends_max_initial"].as_f64().unwrap() <= 1e-12);
    let text = stdout(&["evaluate", &ltlf_task(), "--policy", "uniform"]);
    assert!(text.contains("never ending (LTLf: not accepted): max"), "{text}");
}

#[test]
fn learning_under_ltlf_reaches_a_stationary_point() {
    for case in ["2", "3"] {
        let r = json(&["learn", &ltlf_task(), "--case", case, "--quiet", "--output", "-"]);
        assert_eq!(r["reason"], "gradient-norm", "case {case}");
        assert!(r["grad_norm"].as_f64().unwrap() <= 1e-6, "case {case}");
        assert_eq!(r["learn_formula"], "G !r & F g1 & F g2");
    }
}

#[test]
fn an_ltlf_task_without_terminal_states_and_g_under_co_safe_are_refused_with_the_fix() {
    let dir = scratch("ltlf");
    let no_end = edited(&dir, |t| t.replace("terminal: [\"y\"],", "terminal: [],"));
    let out = run(&["learn", &no_end, "--case", "2"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("field `semantics`") && err.contains("no state of the model is terminal"),
        "{err}"
    );
    assert!(err.contains("or use `semantics: CoSafe`"), "{err}");
    let co_safe = edited(&dir, |t| t.replace("    semantics: Ltlf,\n", ""));
    let out = run(&["learn", &co_safe, "--case", "2"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("is not co-safe") && err.contains("`semantics: Ltlf`"), "{err}");
}
