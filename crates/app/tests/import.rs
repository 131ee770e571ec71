//! Imported models on the real binary: `evaluate` on the hand-built MDP of
//! `fixtures/import/hand.drn` (and its PRISM twin) against values computed by hand, P_max
//! and P_min, `learn`'s P_max report, `export-drn --product-mdp` read back, and every
//! malformed-input class with exit code 2, the file and line in the message, and nothing
//! on stdout.

mod common;
use common::*;

fn import(name: &str) -> String {
    std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/import")
        .join(name)
        .to_str()
        .unwrap()
        .to_string()
}

/// min_initial of `evaluate TASK --policy P --format json`.
fn at_s0(task: &str, policy: &str) -> f64 {
    let v = json(&["evaluate", &import(task), "--policy", policy, "--format", "json"]);
    v["min_initial"].as_f64().unwrap()
}

#[test]
fn evaluate_on_the_hand_built_mdp_gives_the_values_computed_by_hand() {
    // (task, uniform ȳ, P_max, P_min) at s0, from the linear equations in hand.drn.
    let cases = [
        ("hand-fb-drn.ron", 11.0 / 13.0, 1.0, 0.6),
        ("hand-fb-prism.ron", 11.0 / 13.0, 1.0, 0.6),
        ("hand-until-drn.ron", 0.6, 1.0, 1.0 / 7.0),
        ("hand-until-prism.ron", 0.6, 1.0, 1.0 / 7.0),
    ];
    for (task, uniform, p_max, p_min) in cases {
        for (policy, want) in [("uniform", uniform), ("optimal", p_max), ("pessimal", p_min)] {
            let got = at_s0(task, policy);
            assert!((got - want).abs() < 1e-9, "{task} --policy {policy}: {got}, want {want}");
        }
    }
}

#[test]
fn evaluate_optimal_reports_bounds_and_an_attaining_action() {
    let v =
        json(&["evaluate", &import("hand-fb-drn.ron"), "--policy", "optimal", "--format", "json"]);
    let init = v["initial_states"][0].as_u64().unwrap() as usize;
    assert_eq!(v["action"][init], "y");
    let (lo, hi) = (floats(&v["lower"]), floats(&v["upper"]));
    assert!(lo.iter().zip(&hi).all(|(l, h)| l <= h && h - l <= 2e-9));
}

#[test]
fn learn_reports_y_bar_next_to_p_max() {
    let dir = scratch("learn-pmax");
    let out = dir.join("r.json");
    let text = stdout(&[
        "learn",
        &import("maze-task.ron"),
        "--case",
        "3",
        "--max-iters",
        "5",
        "--output",
        out.to_str().unwrap(),
    ]);
    assert!(text.contains("P_max") && text.contains("worst ȳ / P_max"), "{text}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let p = &v["p_max"];
    assert!((p["p_max_min"].as_f64().unwrap() - 1.0).abs() < 1e-9, "{p}");
    let ratio = p["worst_ratio"].as_f64().unwrap();
    let y_min = v["satisfaction"]["min"].as_f64().unwrap();
    assert!((ratio - y_min).abs() < 1e-8, "P_max is 1, so the ratio is ȳ: {ratio} vs {y_min}");
}

#[test]
fn the_product_mdp_export_reads_back_with_the_same_p_max() {
    let dir = scratch("product-mdp");
    let drn = dir.join("product.drn");
    stdout(&[
        "export-drn",
        &import("hand-until-drn.ron"),
        "--product-mdp",
        "--output",
        drn.to_str().unwrap(),
    ]);
    let task = dir.join("task.ron");
    std::fs::write(
        &task,
        "(name: \"back\", model: Drn(file: \"product.drn\"), terminal: \"terminal\", formula: \"F accept\")",
    )
    .unwrap();
    let t = task.to_str().unwrap();
    for (policy, want) in [("optimal", 1.0), ("pessimal", 1.0 / 7.0), ("uniform", 0.6)] {
        let v = json(&["evaluate", t, "--policy", policy, "--format", "json"]);
        let got = v["min_initial"].as_f64().unwrap();
        assert!((got - want).abs() < 1e-9, "{policy}: {got}, want {want}");
    }
}

#[test]
fn sweeps_spent_before_the_bounds_meet_hand_p_max_over_to_policy_iteration() {
    let dir = scratch("reach-sweeps");
    let grid = slippery_grid(&dir);
    let p_max = |extra: &[&str]| {
        let args = [&["evaluate", &grid, "--policy", "optimal", "--format", "json"][..], extra];
        json(&args.concat())
    };
    let (full, short) = (p_max(&[]), p_max(&["--reach-max-iters", "1"]));
    assert_eq!(full["stats"]["method"], "interval-iteration");
    assert_eq!(short["stats"]["method"], "policy-iteration");
    assert_eq!(short["stats"]["sweeps"], 1);
    for (a, b) in floats(&full["value"]).iter().zip(floats(&short["value"])) {
        assert!((a - b).abs() <= 2e-9, "{a} against {b}");
    }
    // The text says which.
    let text = stdout(&["evaluate", &grid, "--policy", "optimal", "--reach-max-iters", "1"]);
    assert!(text.contains("policy iteration (the bounds had not met): 1 sweeps"), "{text}");
}

/// (what, model file name, its text, task `terminal` option, message fragments).
const BAD: &[(&str, &str, &str, &str, &[&str])] = &[
    ("missing file", "absent.drn", "", "", &["absent.drn", "No such file"]),
    (
        "probability above 1",
        "m.drn",
        "@type: MDP\n@nr_states\n1\n@model\nstate 0 init\n\taction a\n\t\t0 : 1.5\n",
        "",
        &["m.drn:7:", "not in [0, 1]"],
    ),
    (
        "row summing to 1.2",
        "m.drn",
        "@type: MDP\n@nr_states\n1\n@model\nstate 0 init\n\taction a\n\t\t0 : 0.6\n\t\t0 : 0.6\n",
        "",
        &["m.drn:6:", "sum to 1.2"],
    ),
    (
        "action at a terminal state",
        "m.drn",
        "@type: MDP\n@nr_states\n2\n@model\nstate 0 init\n\taction a\n\t\t1 : 1\nstate 1 goal\n\taction a\n\t\t0 : 1\n",
        "goal",
        &["m.drn:9:", "is terminal", "leaves it"],
    ),
    (
        "unsupported section",
        "m.drn",
        "@type: MDP\n@observations\n",
        "",
        &["m.drn:2:", "`@observations` is not supported"],
    ),
    (
        "bad state id",
        "m.drn",
        "@type: MDP\n@nr_states\n2\n@model\nstate 1 init\n",
        "",
        &["m.drn:5:", "state id `1` where 0 was expected"],
    ),
    (
        "truncated file",
        "m.drn",
        "@type: MDP\n@nr_states\n2\n@model\nstate 0 init\n\taction a\n\t\t0 : 1\n",
        "",
        &["m.drn:7:", "truncated"],
    ),
    ("truncated .tra", "m.tra", "2 2 3\n0 0 1 1 a\n1 0 1 1\n", "", &["m.tra:3:", "truncated"]),
];

#[test]
fn malformed_imported_models_are_bad_input_naming_file_and_line() {
    for (what, file, text, terminal, needles) in BAD {
        let dir = scratch("bad-import");
        if *file != "absent.drn" {
            std::fs::write(dir.join(file), text).unwrap();
        }
        let model = if file.ends_with(".tra") {
            std::fs::write(dir.join("m.lab"), "0=\"init\"\n0: 0\n").unwrap();
            format!("PrismExplicit(tra: {file:?}, lab: \"m.lab\")")
        } else {
            format!("Drn(file: {file:?})")
        };
        let terminal =
            if terminal.is_empty() { String::new() } else { format!("terminal: {terminal:?}, ") };
        let task = dir.join("task.ron");
        std::fs::write(
            &task,
            format!("(name: \"bad\", model: {model}, {terminal}formula: \"F goal | F a\")"),
        )
        .unwrap();
        let out = run(&["evaluate", task.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{what}: {err}");
        assert!(out.stdout.is_empty(), "{what}");
        for n in *needles {
            assert!(err.contains(n), "{what}: stderr lacks {n:?}: {err}");
        }
    }
}
