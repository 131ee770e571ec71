//! `ltl-irl learn`, `objective`, `export-problem`, `show`, and the learned-policy flags of
//! `evaluate` and `export-drn`, run on the paper's fixture: the learned θ is a stationary
//! point, the result file is complete, `objective` and `evaluate` agree on ȳ of the
//! learned θ, and `export-problem` counts what `product` counts.

mod common;
use common::*;

/// The stopping tolerance `learning.grad_tol` of the paper's task file.
fn grad_tol() -> f64 {
    let text = std::fs::read_to_string(fixture("task.ron")).unwrap();
    let line = text.lines().find(|l| l.trim_start().starts_with("grad_tol:")).expect("grad_tol");
    line.split(':').nth(1).unwrap().trim().trim_end_matches(',').parse().expect("a number")
}

/// Learns `case` into a file and returns the parsed result.
fn learn(case: &str, extra: &[&str]) -> serde_json::Value {
    let dir = scratch(&format!("learn-{case}"));
    let out = dir.join("result.json");
    let task = paper_task();
    let mut args = vec!["learn", task.as_str(), "--case", case, "--output"];
    let out_s = out.to_str().unwrap().to_string();
    args.push(&out_s);
    args.extend_from_slice(extra);
    let table = stdout(&args);
    assert!(table.contains("f1_demo") && table.contains("J_mle"), "{table}");
    assert_eq!(files_in(&dir), ["result.json"], "only the result, no temporary file");
    let result: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).expect("result JSON");
    let _ = std::fs::remove_dir_all(&dir);
    result
}

#[test]
fn learn_each_case_reaches_a_stationary_point_and_writes_the_result() {
    for case in ["1", "2", "3"] {
        let r = learn(case, &[]);
        let theta = floats(&r["theta"]);
        let names = strings(&r["features"]);
        assert_eq!(theta.len(), 5);
        assert_eq!(names.len(), 5);
        assert_eq!(names[0], "f1_demo");
        if case == "1" {
            assert!(names.contains(&"f2_yellow".to_string()), "{names:?}");
        } else {
            assert!(names.contains(&"f2_accept".to_string()), "{names:?}");
        }
        let grad_norm = r["grad_norm"].as_f64().unwrap();
        assert!(grad_norm < grad_tol(), "case {case}: ‖∇J‖ = {grad_norm}");
        assert_eq!(r["reason"], "gradient-norm", "case {case}");
        let s = &r["satisfaction"];
        let (min, mean) = (s["min"].as_f64().unwrap(), s["mean"].as_f64().unwrap());
        assert!((0.0..=1.0).contains(&min) && min <= mean && mean <= 1.0, "{min} {mean}");
        assert_eq!(s["per_initial"].as_array().unwrap().len(), 86);
        assert!(r["trace"].as_array().unwrap().len() >= 2);
        assert_eq!(r["case"].as_u64().unwrap().to_string(), case);
    }
}

#[test]
fn learn_output_dash_prints_only_json_and_flags_override_the_task() {
    let task = paper_task();
    let args = [
        "learn",
        &task,
        "--case",
        "3",
        "--mu",
        "0.1",
        "--seed",
        "7",
        "--max-iters",
        "3",
        "--optimizer",
        "gd",
        "--step",
        "0.001",
        "--output",
        "-",
    ];
    let r = json(&args);
    assert_eq!(r["mu"].as_f64(), Some(0.1));
    assert_eq!(r["optimizer"]["gd"]["step"].as_f64(), Some(0.001));
    assert_eq!(r["iterations"].as_u64(), Some(3));
    assert_eq!(r["reason"], "iteration-limit");
    // A seeded random start is not θ = 0.
    let theta0 = floats(&r["trace"][0]["theta"]);
    assert!(theta0.iter().any(|t| *t != 0.0), "{theta0:?}");
}

#[test]
fn learn_with_chosen_features_and_another_formula_names_them() {
    let task = paper_task();
    let r = json(&[
        "learn",
        &task,
        "--case",
        "2",
        "--features",
        "f1_demo,f4_red,f5_step",
        "--formula",
        "(r | y) | ((!y U g1) & (!y U g2))",
        "--output",
        "-",
    ]);
    assert_eq!(strings(&r["features"]), ["f1_demo", "f4_red", "f5_step"]);
    assert_eq!(r["learn_formula"], "(r | y) | ((!y U g1) & (!y U g2))");
    assert_eq!(r["eval_formula"], "(r | y) | ((!r U y) & (!y U g1) & (!y U g2))");
}

#[test]
fn objective_at_the_learned_theta_agrees_with_learn_and_evaluate() {
    let task = paper_task();
    let product = json(&["product", &task, "--format", "json"]);
    let n_product = product["product_states"].as_u64().unwrap() as usize;
    for case in ["1", "2", "3"] {
        let r = learn(case, &[]);
        let theta = theta_arg(&floats(&r["theta"]));
        let obj = json(&["objective", &task, "--case", case, "--theta", &theta]);
        assert_eq!(strings(&obj["features"]), strings(&r["features"]));
        assert_eq!(floats(&obj["theta"]).len(), 5);
        assert_eq!(floats(&obj["gradient"]).len(), 5);
        let j_mle = obj["j_mle"].as_f64().unwrap();
        assert!((j_mle - r["j_mle"].as_f64().unwrap()).abs() < 1e-9 * j_mle.abs().max(1.0));
        assert!(obj["grad_norm"].as_f64().unwrap() < grad_tol());
        if case == "1" {
            assert!(obj["g"].is_null(), "Case 1 has no side term");
        } else {
            assert!(obj["g"].as_f64().is_some());
        }
        let y = floats(&obj["y_bar"]);
        assert_eq!(y.len(), n_product, "case {case}: one ȳ per product state");
        assert!(y.iter().all(|v| (0.0..=1.0 + 1e-12).contains(v)));
        let ev = json(&["evaluate", &task, "--case", case, "--theta", &theta, "--format", "json"]);
        let ye = floats(&ev["y_bar"]);
        assert_eq!(ye.len(), y.len());
        for (s, (a, b)) in y.iter().zip(&ye).enumerate() {
            assert!((a - b).abs() < 1e-9, "case {case} state {s}: objective {a}, evaluate {b}");
        }
        let mean = r["satisfaction"]["mean"].as_f64().unwrap();
        assert!((ev["mean_initial"].as_f64().unwrap() - mean).abs() < 1e-9, "case {case}");
    }
}

#[test]
fn objective_paper_and_exact_gradients_differ_and_mu_scales_the_side_term() {
    let task = paper_task();
    let theta = "0.5,1,-0.5,2,0.3";
    let exact = json(&["objective", &task, "--case", "3", "--theta", theta]);
    let paper = json(&["objective", &task, "--case", "3", "--theta", theta, "--gradient", "paper"]);
    assert_eq!(exact["j_side"], paper["j_side"], "the mode changes the gradient only");
    assert_ne!(floats(&exact["gradient"]), floats(&paper["gradient"]));
    let big = json(&["objective", &task, "--case", "3", "--theta", theta, "--mu", "1"]);
    let (j, g) = (big["j_mle"].as_f64().unwrap(), big["g"].as_f64().unwrap());
    assert!((big["j_side"].as_f64().unwrap() - (j - g)).abs() < 1e-9);
}

#[test]
fn export_problem_counts_match_product() {
    let task = paper_task();
    let product = json(&["product", &task, "--format", "json"]);
    let dir = scratch("export-problem");
    // Steps of the demonstrations, as `show` counts them.
    let shown = stdout(&["show", &task]);
    let n_steps: f64 = shown
        .lines()
        .filter_map(|l| l.strip_prefix("demonstration "))
        .map(|l| {
            let rest = l.split("): ").nth(1).expect("demonstration line");
            rest.split(' ').next().unwrap().parse::<f64>().expect("a step count")
        })
        .sum();
    assert!(n_steps > 0.0);
    for case in ["1", "2", "3"] {
        let out = dir.join(format!("problem{case}.json"));
        let out_s = out.to_str().unwrap();
        let _ = stdout(&["export-problem", &task, "--case", case, "--output", out_s]);
        let p: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
        let n = |k: &str| p[k].as_array().unwrap().len() as u64;
        let (states, rows, trans) = if case == "1" {
            ("mdp_states", "mdp_rows", "mdp_transitions")
        } else {
            ("product_states", "product_rows", "product_transitions")
        };
        assert_eq!(n("states"), product[states].as_u64().unwrap(), "case {case}");
        assert_eq!(n("rows"), product[rows].as_u64().unwrap(), "case {case}");
        assert_eq!(n("transitions"), product[trans].as_u64().unwrap(), "case {case}");
        assert_eq!(n("initial"), product["initial_states"].as_u64().unwrap());
        assert_eq!(p["sizes"]["states"].as_u64(), Some(n("states")));
        if case == "1" {
            assert_eq!(n("accepting"), 0);
            assert!(p["states"][0]["dfa_state"].is_null());
        } else {
            assert_eq!(n("accepting"), product["accepting_states"].as_u64().unwrap());
            assert!(p["states"][0]["dfa_state"].as_u64().is_some());
        }
        assert_eq!(strings(&p["features"]["names"]).len(), 5);
        // Every row's probabilities sum to 1, and the demonstrated pairs count every step.
        let mut sums = vec![0.0; n("rows") as usize];
        for t in p["transitions"].as_array().unwrap() {
            sums[t["row"].as_u64().unwrap() as usize] += t["probability"].as_f64().unwrap();
        }
        assert!(sums.iter().all(|s| (s - 1.0).abs() < 1e-12));
        let steps: f64 = p["demonstrated"]
            .as_array()
            .unwrap()
            .iter()
            .map(|d| d["count"].as_f64().unwrap())
            .sum();
        assert_eq!(steps, n_steps, "case {case}: every demonstrated step is counted");
        assert_eq!(p["gamma"].as_f64(), Some(0.9));
        assert_eq!(p["mu"].as_f64(), Some(if case == "3" { 0.01 } else { 0.0 }));
        assert_eq!(p["g"], "sum");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn export_problem_at_theta_zero_gives_the_uniform_likelihood() {
    // At θ = 0 every Q is 0 and π is uniform, so J_mle = Σ n(s,a) log |A(s)|: a check of
    // the exported rows and counts against `objective`, without a solver.
    let task = paper_task();
    let p = json(&["export-problem", &task, "--case", "2", "--output", "-"]);
    let mut n_actions = vec![0usize; p["states"].as_array().unwrap().len()];
    for r in p["rows"].as_array().unwrap() {
        n_actions[r["state"].as_u64().unwrap() as usize] += 1;
    }
    let j: f64 = p["demonstrated"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| {
            d["count"].as_f64().unwrap()
                * (n_actions[d["state"].as_u64().unwrap() as usize] as f64).ln()
        })
        .sum();
    let obj = json(&["objective", &task, "--case", "2", "--theta", "0,0,0,0,0"]);
    assert!((obj["j_mle"].as_f64().unwrap() - j).abs() < 1e-9, "{j} vs {}", obj["j_mle"]);
}

#[test]
fn export_drn_of_a_learned_policy_has_one_state_per_product_state() {
    let task = paper_task();
    let dir = scratch("export-drn");
    let out = dir.join("case1.drn");
    let _ = stdout(&[
        "export-drn",
        &task,
        "--case",
        "1",
        "--theta",
        "1,2,3,4,5",
        "--output",
        out.to_str().unwrap(),
    ]);
    let text = std::fs::read_to_string(&out).unwrap();
    let n = json(&["product", &task, "--format", "json"])["product_states"].as_u64().unwrap();
    assert!(text.contains(&format!("@nr_states\n{n}\n")), "{}", &text[..300]);
    assert_eq!(files_in(&dir), ["case1.drn"]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn show_draws_the_grid_and_each_demonstration() {
    let task = paper_task();
    let text = stdout(&["show", &task]);
    let map = std::fs::read_to_string(fixture("map.txt")).unwrap();
    let first_row: String = map
        .lines()
        .next()
        .unwrap()
        .chars()
        .collect::<Vec<_>>()
        .iter()
        .map(|c| format!("  {c}"))
        .collect();
    assert!(text.contains(&first_row), "the map's first row {first_row:?} in\n{text}");
    assert_eq!(text.matches("demonstration ").count(), 4);
    assert!(text.contains('↓') && text.contains('◼'));
    assert!(text.contains("Y = y (terminal)"));
}

#[test]
fn show_svg_writes_a_picture_and_general_mdps_are_text_only() {
    let task = paper_task();
    let dir = scratch("show-svg");
    let svg = dir.join("paper.svg");
    let _ = stdout(&["show", &task, "--svg", svg.to_str().unwrap()]);
    let pic = std::fs::read_to_string(&svg).unwrap();
    assert!(pic.contains("<svg"), "{pic}");
    let chain = fixture("../small/chain-task.ron");
    let chain = chain.to_str().unwrap();
    let text = stdout(&["show", chain]);
    assert!(text.contains("s0 {a} [initial]") && text.contains("-go->"), "{text}");
    let out = run(&["show", chain, "--svg", dir.join("chain.svg").to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("not a grid"));
    assert_eq!(files_in(&dir), ["paper.svg"]);
    let _ = std::fs::remove_dir_all(&dir);
}
