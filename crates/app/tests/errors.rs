//! Every error path of the learning commands, on the real binary: the exit code (2 for bad
//! input, 1 for a failed run), a message naming the file, flag or field, and no output
//! file (not even a temporary one) left behind.

mod common;
use common::*;
use std::path::Path;

/// Runs `args`, expects exit code `code` and every piece of `needles` in stderr, and
/// returns stderr.
fn fails(args: &[&str], code: i32, needles: &[&str]) -> String {
    let out = run(args);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(code), "{args:?}: {err}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: stderr lacks {n:?}:\n{err}");
    }
    assert!(out.stdout.is_empty(), "{args:?}: stdout {:?}", String::from_utf8_lossy(&out.stdout));
    // The marker that selects exit code 2 is not part of the message.
    assert!(!err.contains("bad input"), "{args:?}: {err}");
    err
}

/// A task file in `dir` like the paper's, reading the fixture's map and `demos` (RON).
fn task_with_demos(dir: &Path, demos: &str) -> String {
    let map = fixture("map.txt");
    let text = std::fs::read_to_string(fixture("task.ron"))
        .unwrap()
        .replace("\"map.txt\"", &format!("{:?}", map.to_str().unwrap()));
    std::fs::write(dir.join("demos.ron"), demos).unwrap();
    let path = dir.join("task.ron");
    std::fs::write(&path, text).unwrap();
    path.to_str().unwrap().to_string()
}

#[test]
fn missing_task_file_is_bad_input_naming_the_file() {
    let dir = scratch("missing");
    let out = dir.join("r.json");
    let out = out.to_str().unwrap();
    for cmd in ["learn", "objective", "export-problem"] {
        let mut args = vec![cmd, "no/such/task.ron", "--case", "2", "--output", out];
        if cmd == "objective" {
            args.truncate(4);
            args.extend(["--theta", "0,0,0,0,0"]);
        }
        fails(&args, 2, &["no/such/task.ron"]);
    }
    fails(&["show", "no/such/task.ron"], 2, &["no/such/task.ron"]);
    assert!(files_in(&dir).is_empty());
}

#[test]
fn malformed_ron_is_bad_input_with_file_and_line() {
    let dir = scratch("malformed");
    let path = dir.join("task.ron");
    std::fs::write(&path, "(\n    name: \"broken\",\n    model: Grid(\n").unwrap();
    let p = path.to_str().unwrap();
    let out = dir.join("r.json");
    fails(&["learn", p, "--case", "2", "--output", out.to_str().unwrap()], 2, &[&format!("{p}:")]);
    assert_eq!(files_in(&dir), ["task.ron"]);
}

#[test]
fn theta_of_the_wrong_length_or_not_a_number_is_bad_input() {
    let task = paper_task();
    fails(
        &["objective", &task, "--case", "2", "--theta", "1,2,3,4"],
        2,
        &["--theta", "4 values for the 5 features", "f1_demo"],
    );
    fails(&["objective", &task, "--case", "2", "--theta", "1,2,x,4,5"], 2, &["entry 3 `x`"]);
    fails(
        &["evaluate", &task, "--case", "1", "--theta", "1,2,3,4,5,6"],
        2,
        &["6 values for the 5 features"],
    );
    // --case and --theta go together.
    fails(&["evaluate", &task, "--case", "1"], 2, &["--theta"]);
}

#[test]
fn unknown_feature_name_is_bad_input_naming_it() {
    let dir = scratch("feature");
    let out = dir.join("r.json");
    fails(
        &[
            "learn",
            &paper_task(),
            "--case",
            "2",
            "--features",
            "f1_demo,f9_nope",
            "--output",
            out.to_str().unwrap(),
        ],
        2,
        &["f9_nope"],
    );
    assert!(files_in(&dir).is_empty());
}

#[test]
fn negative_mu_is_bad_input_naming_mu() {
    let task = paper_task();
    fails(&["learn", &task, "--case", "3", "--mu", "-1"], 2, &["--mu", "μ = -1"]);
    fails(&["objective", &task, "--case", "3", "--mu", "-0.5", "--theta", "0,0,0,0,0"], 2, &["μ"]);
}

#[test]
fn case_four_is_bad_input_listing_the_cases() {
    let task = paper_task();
    fails(&["learn", &task, "--case", "4"], 2, &["--case 4", "use 1", "2", "3"]);
    fails(&["export-problem", &task, "--case", "4", "--output", "-"], 2, &["--case 4"]);
}

#[test]
fn demonstration_outside_the_task_is_bad_input_naming_the_trajectory() {
    let dir = scratch("bad-demo");
    // r2c1 → up is r1c1, not r2c2: not a run of the grid.
    let task =
        task_with_demos(&dir, r#"[(name: "wrong", states: ["r2c1", "r2c2"], actions: ["up"])]"#);
    let out = dir.join("r.json");
    fails(&["learn", &task, "--case", "2", "--output", out.to_str().unwrap()], 2, &["wrong"]);
    // A state the grid does not have.
    let task =
        task_with_demos(&dir, r#"[(name: "far", states: ["r2c1", "r99c1"], actions: ["down"])]"#);
    fails(&["learn", &task, "--case", "1", "--output", out.to_str().unwrap()], 2, &["far"]);
    assert_eq!(files_in(&dir), ["demos.ron", "task.ron"]);
}

#[test]
fn missing_output_directory_is_bad_input_and_nothing_is_written() {
    let dir = scratch("no-dir");
    let out = dir.join("missing/r.json");
    let out = out.to_str().unwrap();
    let task = paper_task();
    fails(&["learn", &task, "--case", "2", "--output", out], 2, &["--output", "does not exist"]);
    fails(&["export-problem", &task, "--case", "2", "--output", out], 2, &["does not exist"]);
    fails(&["export-drn", &task, "--output", out], 2, &["does not exist"]);
    fails(&["show", &task, "--svg", out], 2, &["--svg", "does not exist"]);
    assert!(files_in(&dir).is_empty());
}

#[test]
fn a_solve_that_fails_is_a_failed_run_not_bad_input() {
    // θ = 1e300 puts rewards of 1e300 into Eq. (3). The quasi-Newton steps of the Q solve
    // still reach its fixed point, but there π underflows to exact zeros and the ȳ system
    // of Eq. (5) is singular: a failed run (exit 1) that says where and why, and what to
    // change, not bad input.
    fails(
        &["objective", &paper_task(), "--case", "2", "--theta", "1e300,0,0,0,0"],
        1,
        &[
            "evaluating the objective at θ = 1e300,0,0,0,0",
            "singular system",
            "probability of exactly 0",
            "lower |θ|",
        ],
    );
}

/// One exit-code policy (`ltl-irl --help`, README "Exit codes"): 0 success, 1 a failed
/// run (a solve, the optimiser, a budget, writing), 2 bad usage or input. One row per
/// kind of error, with a piece of its message.
#[test]
fn every_kind_of_error_exits_by_one_policy() {
    let dir = scratch("exit-codes");
    let task = paper_task();
    // A formula whose DFA has 2^17 states, over the default budget of 100000.
    let xs = "X ".repeat(17);
    let text = std::fs::read_to_string(fixture("task.ron"))
        .unwrap()
        .replace("(r | y) | ((!r U y) & (!y U g1) & (!y U g2))", &format!("F (g1 & {xs}g2)"));
    let map = fixture("map.txt");
    let text = text.replace("\"map.txt\"", &format!("{:?}", map.to_str().unwrap()));
    let text =
        text.replace("\"demos.ron\"", &format!("{:?}", fixture("demos.ron").to_str().unwrap()));
    let over_budget = dir.join("budget.ron");
    std::fs::write(&over_budget, text).unwrap();
    let over_budget = over_budget.to_str().unwrap();
    // A cycle of two states left with probability 1e-20 or 3e-20 beside a choice of 1/2:
    // double precision cannot tell P_max (rounding could hide an improvement).
    let drn = "@type: MDP\n@parameters\n\n@reward_models\n\n@nr_states\n4\n@nr_choices\n5\n\
               @model\nstate 0 init\n\taction 0\n\t\t1 : 1\n\t\t2 : 1e-20\n\taction 1\n\
               \t\t2 : 0.5\n\t\t3 : 0.5\nstate 1\n\taction 0\n\t\t0 : 1\n\t\t3 : 3e-20\n\
               state 2 goal\n\taction 0\n\t\t2 : 1\nstate 3 sink\n\taction 0\n\t\t3 : 1\n";
    std::fs::write(dir.join("cycle.drn"), drn).unwrap();
    let cycle = dir.join("cycle.ron");
    let task_text = r#"(name: "cycle", model: Drn(file: "cycle.drn"), terminal: "goal | sink", formula: "F goal")"#;
    std::fs::write(&cycle, task_text).unwrap();
    let cycle = cycle.to_str().unwrap();
    let ok: &[&[&str]] = &[&["--help"], &["dfa", "F a"], &["product", &task]];
    for args in ok {
        let out = run(args);
        assert_eq!(
            out.status.code(),
            Some(0),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let rows: &[(&[&str], i32, &str)] = &[
        // 1: the run failed.
        (&["learn", &task, "--case", "3", "--solve-time-limit", "1e-9"], 1, "time limit"),
        (
            &[
                "learn",
                &task,
                "--case",
                "3",
                "--optimizer",
                "gd",
                "--step",
                "1e300",
                "--max-iters",
                "3",
            ],
            1,
            "left the region",
        ),
        (&["objective", &task, "--case", "2", "--theta", "1e300,0,0,0,0"], 1, "singular system"),
        // A step or a θ beyond double precision: the values overflow, not bad input.
        (
            &["learn", &task, "--case", "2", "--optimizer", "gd", "--step", "1.7e308"],
            1,
            "left the region",
        ),
        (
            &["learn", &task, "--case", "1", "--optimizer", "gd", "--step", "1e200"],
            1,
            "left the region",
        ),
        (&["evaluate", &task, "--case", "2", "--theta=5e307,0,0,0,0"], 1, "lower |θ|"),
        (&["objective", &task, "--case", "2", "--theta=1e308,0,0,0,0"], 1, "lower |θ|"),
        (&["dfa", "F a & F b & F c", "--max-states", "2"], 1, "stopped at its budget"),
        (&["product", over_budget], 1, "stopped at its budget"),
        (&["evaluate", over_budget], 1, "stopped at its budget"),
        (&["learn", &task, "--case", "2", "--formula", &format!("F (g1 & {xs}g2)")], 1, "budget"),
        (&["evaluate", cycle, "--policy", "optimal"], 1, "cannot be found to ε = 1e-9"),
        // 2: bad usage or input.
        (&["dfa"], 2, "FORMULA"),
        (&["learn", &task, "--case", "2", "--no-such-flag"], 2, "--no-such-flag"),
        (&["dfa", "a U"], 2, "invalid formula"),
        (&["product", "no/such/task.ron"], 2, "no/such/task.ron"),
        (&["gen-grid", "--size", "5000", "--output", "-"], 2, "over the limit"),
        (&["learn", &task, "--case", "3", "--mu", "-1"], 2, "--mu"),
        (&["learn", &task, "--case", "3", "--mu", "1e308"], 2, "above 1e150"),
        (&["learn", &task, "--case", "2", "--features", ","], 2, "feature 1 of the list is empty"),
        (
            &["objective", &task, "--case", "2", "--features", "f5_step,", "--theta", "1"],
            2,
            "empty",
        ),
    ];
    for (args, code, needle) in rows {
        let out = run(args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(*code), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: no {needle:?} in {err}");
        assert!(!err.contains("panicked") && !err.contains("bad input"), "{args:?}: {err}");
    }
}

/// A formula given on the command line goes through the task file's checks (issue 27,
/// item 4: `--formula 'F zz'` learned and reported P_max 1 for a formula no state can
/// satisfy): for every command that takes `--formula` and with or without `--features`,
/// the same refusal (exit 2) as the formula in the task file, naming `--formula`.
#[test]
fn a_formula_on_the_command_line_is_checked_as_the_task_files_is() {
    let dir = scratch("formula-flag");
    let drn = dir.join("x.drn");
    let drn = drn.to_str().unwrap();
    let task = paper_task();
    let formulas: &[(&str, &str)] = &[
        ("F zz", "the formula speaks of 'zz', which no state of the model carries"),
        ("F r & F Fg1", "`Fg1` is one proposition, for the operator write `F g1`"),
        ("G r", "is not co-safe"),
        ("F (r", "unbalanced parenthesis"),
    ];
    for (formula, needle) in formulas {
        // The task file with this formula: the reference refusal.
        let text = std::fs::read_to_string(fixture("task.ron")).unwrap().replace(
            "formula: \"(r | y) | ((!r U y) & (!y U g1) & (!y U g2))\"",
            &format!("formula: {formula:?}"),
        );
        let text = text
            .replace("\"map.txt\"", &format!("{:?}", fixture("map.txt").to_str().unwrap()))
            .replace("\"demos.ron\"", &format!("{:?}", fixture("demos.ron").to_str().unwrap()));
        let in_file = dir.join("task.ron");
        std::fs::write(&in_file, text).unwrap();
        fails(&["learn", in_file.to_str().unwrap(), "--case", "3"], 2, &["`formula`", needle]);
        std::fs::remove_file(&in_file).unwrap();
        for (features, theta) in [(None, "1,1,1,1,1"), (Some("f1_demo,f5_step"), "1,1")] {
            let learner = |cmd: &'static str| -> Vec<String> {
                let mut line: Vec<String> =
                    [cmd, &task, "--case", "3", "--formula", formula].map(String::from).to_vec();
                if let Some(f) = features {
                    line.extend(["--features".into(), f.into()]);
                }
                line
            };
            let lines: Vec<Vec<String>> = vec![
                learner("learn"),
                [learner("objective"), vec!["--theta".into(), theta.into()]].concat(),
                [learner("export-problem"), vec!["--output".into(), "-".into()]].concat(),
                [learner("evaluate"), vec!["--theta".into(), theta.into()]].concat(),
                [
                    learner("export-drn"),
                    vec!["--theta".into(), theta.into(), "--output".into(), drn.into()],
                ]
                .concat(),
            ];
            for line in lines {
                let line: Vec<&str> = line.iter().map(String::as_str).collect();
                fails(&line, 2, &["--formula: ", needle]);
            }
        }
    }
    assert!(files_in(&dir).is_empty(), "{:?}", files_in(&dir));
}
