//! `ltl-irl show TASK --result RESULT.json [--svg F]` on the paper's fixture: the learned
//! policy per DFA layer, as text and as a picture, and its input errors.

mod common;
use common::*;

/// Learns Case 2 (converged, the task's settings) into `dir/result.json`.
fn learn_case2(dir: &std::path::Path) -> std::path::PathBuf {
    let out = dir.join("result.json");
    let task = paper_task();
    stdout(&["learn", &task, "--case", "2", "--output", out.to_str().unwrap()]);
    out
}

/// The rows of the text map of the `k`-th layer shown (rows 1…10, cells by column).
fn layer_rows(text: &str, k: usize) -> Vec<Vec<char>> {
    let start = text.match_indices("\nlayer q").nth(k).expect("the layer is shown").0;
    text[start + 1..]
        .lines()
        .skip(2)
        .take(10)
        .map(|l| l.split_whitespace().skip(1).map(|c| c.chars().next().unwrap()).collect())
        .collect()
}

#[test]
fn case2_policy_steps_from_r1c1_into_yellow_before_any_green_in_text_and_svg() {
    let dir = scratch("show-policy");
    let result = learn_case2(&dir);
    let svg = dir.join("policy.svg");
    let task = paper_task();
    let text = stdout(&[
        "show",
        &task,
        "--result",
        result.to_str().unwrap(),
        "--svg",
        svg.to_str().unwrap(),
    ]);
    // The paper's DFA has four layers that are neither accepting nor the trap and hold
    // product states (q0 reads the first label and is left at once): before any green
    // (all three obligations), after g1, after g2, after both.
    assert!(text.contains("4 DFA layers"), "{text}");
    assert!(text.contains("layer q1: (!r U y) & (!y U g1) & (!y U g2)"), "{text}");
    let first = layer_rows(&text, 0);
    assert_eq!(first.len(), 10);
    // Row 1 is `.Y....R...`: r1c1's most likely move is right, into yellow — before any
    // green, that is the trap, which is why Case 2's min over S_I is ~1e-10 at r1c1.
    assert_eq!(first[0][0], '→', "{text}");
    assert_eq!(first[0][1], 'Y');
    assert!(text.contains("lowest ȳ in this layer"), "{text}");
    let picture = std::fs::read_to_string(&svg).expect("the SVG is written");
    assert!(picture.starts_with("<svg") && picture.trim_end().ends_with("</svg>"));
    // Every layer of the text is a titled panel of the picture (the last: only
    // `!r U y` left, after both greens).
    let titles: Vec<&str> = text.lines().filter_map(|l| l.strip_prefix("layer ")).collect();
    assert_eq!(titles.len(), 4);
    assert!(titles[3].ends_with(": !r U y"), "{titles:?}");
    for t in titles {
        assert!(picture.contains(&t.replace('&', "&amp;")), "{t} is a panel title");
    }
    // One arrowhead per cell with a move: 86 cells of S_I per layer, less the terminal
    // yellow; at least 4 × 80 arrowheads (polygons).
    assert!(picture.matches("<polygon").count() >= 4 * 80, "arrows are drawn");
}

#[test]
fn bad_result_files_are_input_errors_naming_the_place_and_write_nothing() {
    let dir = scratch("show-policy-bad");
    let task = paper_task();
    let svg = dir.join("policy.svg");
    let check = |content: &str, needles: &[&str]| {
        let bad = dir.join("bad.json");
        std::fs::write(&bad, content).unwrap();
        let out = run(&[
            "show",
            &task,
            "--result",
            bad.to_str().unwrap(),
            "--svg",
            svg.to_str().unwrap(),
        ]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{content}: {err}");
        for n in needles {
            assert!(err.contains(n), "{content}: {err} lacks {n}");
        }
        assert!(!svg.exists(), "no picture on bad input");
    };
    check("{\n  \"case\": 2,\n  \"theta\": [1, 2\n}", &["bad.json:4:1", "features"]);
    check(r#"{"case": 4, "features": [], "theta": []}"#, &["--result", "4 is not a case"]);
    check(
        r#"{"case": 2, "features": ["f1_demo", "f4_red"], "theta": [1.0]}"#,
        &["--result", "θ", "1 values for the 2 features"],
    );
    check(r#"{"case": 2, "features": ["no_such_feature"], "theta": [1.0]}"#, &["no_such_feature"]);
    // Its formulas go through the task file's checks (issue 27, item 4).
    let two = r#""case": 3, "features": ["f1_demo", "f5_step"], "theta": [1, 1]"#;
    check(
        &format!(r#"{{{two}, "learn_formula": "F zz"}}"#),
        &["bad.json: field `learn_formula`", "speaks of 'zz'"],
    );
    check(
        &format!(r#"{{{two}, "eval_formula": "G r"}}"#),
        &["bad.json: field `eval_formula`", "is not co-safe"],
    );
}

/// A result's γ is checked as the task file's `learning.gamma` is, with its message, and
/// both take every double in (0, 1) (issue 27, item 10: γ = 1.5 was exit 1 "dimension
/// mismatch", and 0.9999999999999999 was read as 1 and refused).
#[test]
fn a_result_gamma_is_checked_as_the_task_files_gamma() {
    let dir = scratch("show-policy-gamma");
    let task_text = std::fs::read_to_string(fixture("task.ron")).unwrap();
    for name in ["map.txt", "demos.ron"] {
        std::fs::copy(fixture(name), dir.join(name)).unwrap();
    }
    let result = dir.join("r.json");
    let theta = r#""case": 2, "features": ["f1_demo", "f5_step"], "theta": [1.0, 0.5]"#;
    for (gamma, refused) in [
        ("1.5", Some("γ = 1.5 is not in (0, 1)")),
        ("1", Some("γ = 1 is not in (0, 1)")),
        ("1.0000000000000002", Some("γ = 1.0000000000000002 is not in (0, 1)")),
        ("0", Some("γ = 0 is not in (0, 1)")),
        ("-1e-300", Some("γ = -1e-300 is not in (0, 1)")),
        ("0.9999999999999999", None),
        ("1e-300", None),
        ("0.5", None),
    ] {
        let task = dir.join("task.ron");
        std::fs::write(&task, task_text.replace("gamma: 0.9,", &format!("gamma: {gamma},")))
            .unwrap();
        let task = task.to_str().unwrap();
        std::fs::write(&result, format!("{{{theta}, \"gamma\": {gamma}}}")).unwrap();
        let in_task = run(&["product", task]);
        let show = run(&["show", &paper_task(), "--result", result.to_str().unwrap()]);
        let (task_err, show_err) =
            (String::from_utf8_lossy(&in_task.stderr), String::from_utf8_lossy(&show.stderr));
        match refused {
            Some(message) => {
                assert_eq!(in_task.status.code(), Some(2), "task γ = {gamma}: {task_err}");
                assert_eq!(show.status.code(), Some(2), "result γ = {gamma}: {show_err}");
                assert!(task_err.contains(&format!("`learning.gamma`: {message}")), "{task_err}");
                assert!(show_err.contains(&format!("--result {}", result.display())), "{show_err}");
                assert!(show_err.contains(message), "result γ = {gamma}: {show_err}");
                assert!(!show_err.contains("dimension"), "{show_err}");
            }
            None => {
                assert!(in_task.status.success(), "task γ = {gamma}: {task_err}");
                assert!(show.status.success(), "result γ = {gamma}: {show_err}");
            }
        }
    }
}
