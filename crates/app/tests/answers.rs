//! The answers of the hostile run's reproducers (issue 27): models whose probabilities a
//! subtraction or a sweep gets wrong, and θ far from any fit. Each gives its value, known
//! in closed form, or an error with exit 1; never a number outside [0, 1], a `null`, or a
//! wrong value with exit 0.

mod common;
use common::*;

/// A DRN model and its task (`F goal`, goal and sink terminal) written into `dir`; the
/// task's path.
fn drn_task(dir: &std::path::Path, name: &str, states: &str) -> String {
    let n = states.matches("state ").count();
    let choices = states.matches("action ").count();
    let drn = format!(
        "@type: MDP\n@parameters\n\n@reward_models\n\n@nr_states\n{n}\n@nr_choices\n{choices}\n\
         @model\n{states}"
    );
    std::fs::write(dir.join(format!("{name}.drn")), drn).unwrap();
    let task = format!(
        "(name: {name:?}, model: Drn(file: \"{name}.drn\"), terminal: \"goal | sink\", \
         formula: \"F goal\")"
    );
    let path = dir.join(format!("{name}.ron"));
    std::fs::write(&path, task).unwrap();
    path.to_str().unwrap().to_string()
}

/// (name, states of the DRN, the value at state 0 of ȳ under the uniform policy, of
/// P_max and of P_min).
const MODELS: &[(&str, &str, [f64; 3])] = &[
    (
        // ȳ(0) was −1.000000 with residual 0 (the self-loop 1 beside 1e-30 made I − P
        // singular in floating point); P_max and P_min 0 "within 1e-9".
        "exit-1e-30",
        "state 0 init\n\taction 0\n\t\t1 : 1\nstate 1\n\taction 0\n\t\t1 : 1\n\t\t2 : 1e-30\n\
         state 2\n\taction 0\n\t\t1 : 0.5\n\t\t3 : 0.5\nstate 3 goal\n\taction 0\n\t\t3 : 1\n\
         state 4 sink\n\taction 0\n\t\t4 : 1\n",
        [1.0, 1.0, 1.0],
    ),
    (
        // "A closed class of one state" (exit 1), and P_max = 0 "within 1e-9".
        "self-loop-1",
        "state 0 init\n\taction 0\n\t\t0 : 0.99999999999999999997\n\t\t1 : 1e-20\n\t\t2 : 2e-20\n\
         state 1 goal\n\taction 0\n\t\t1 : 1\nstate 2 sink\n\taction 0\n\t\t2 : 1\n",
        [1.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0],
    ),
    (
        // P_max: "bounds 9.998e-1 apart after 100000 sweeps".
        "slow-self-loop",
        "state 0 init\n\taction 0\n\t\t0 : 0.999999998\n\t\t1 : 1e-9\n\t\t2 : 1e-9\n\
         state 1 goal\n\taction 0\n\t\t1 : 1\nstate 2 sink\n\taction 0\n\t\t2 : 1\n",
        [0.5, 0.5, 0.5],
    ),
];

#[test]
fn nearly_closed_models_have_their_exact_values() {
    let dir = scratch("answers-models");
    for (name, states, [y, p_max, p_min]) in MODELS {
        let task = drn_task(&dir, name, states);
        let uniform = json(&["evaluate", &task, "--format", "json"]);
        let got = floats(&uniform["y_bar"])[0];
        assert!((got - y).abs() < 1e-14, "{name}: ȳ(0) = {got:e}, want {y}");
        for (policy, want) in [("optimal", p_max), ("pessimal", p_min)] {
            let v = json(&["evaluate", &task, "--policy", policy, "--format", "json"]);
            let got = floats(&v["value"])[0];
            assert!((got - want).abs() <= 1e-9, "{name} {policy}: {got:e}, want {want}");
            let (lo, hi) = (floats(&v["lower"])[0], floats(&v["upper"])[0]);
            assert!(lo <= want + 1e-12 && want - 1e-12 <= hi, "{name} {policy}: [{lo}, {hi}]");
        }
    }
}

/// Every probability a command prints (its JSON and its text table), in [0, 1].
fn assert_probabilities(args: &[&str], key: &str) {
    let out = run(args);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    match out.status.code() {
        Some(0) => {
            let v: serde_json::Value = serde_json::from_str(&stdout).expect("JSON");
            let y = floats(&v[key]);
            assert!(!y.is_empty(), "{args:?}: no {key}");
            assert!(y.iter().all(|p| (0.0..=1.0).contains(p)), "{args:?}: {key} {y:?}");
            assert!(!stdout.contains("null"), "{args:?}: a null in\n{stdout}");
        }
        Some(1) => assert!(stderr.starts_with("error: "), "{args:?}: {stderr}"),
        other => panic!("{args:?}: exit {other:?}: {stderr}"),
    }
}

#[test]
fn theta_far_from_any_fit_gives_probabilities_or_a_failed_run() {
    let task = paper_task();
    // ȳ was 1.95e10 ("mean 19507158761.83") with exit 0.
    let case1 =
        ["evaluate", &task, "--case", "1", "--theta=-30.9505,34.02,38.8614,29.2781,18.0791"];
    assert_probabilities(&[&case1[..], &["--format", "json"]].concat(), "y_bar");
    for method in ["direct", "iterative"] {
        let args = [&case1[..], &["--format", "json", "--method", method]].concat();
        assert_probabilities(&args, "y_bar");
    }
    // `"j_side": null` with exit 0: λ‖θ‖² was 0·∞.
    let huge = "--theta=1.13e153,3.82e153,-9.95e153,-9.87e153,6.01e153";
    let out = run(&["objective", &task, "--case", "2", huge]);
    let text = String::from_utf8_lossy(&out.stdout);
    match out.status.code() {
        Some(0) => {
            assert!(!text.contains("null"), "{text}");
            let v: serde_json::Value = serde_json::from_str(&text).unwrap();
            assert!(v["j_side"].as_f64().is_some_and(f64::is_finite), "{text}");
        }
        Some(1) => {}
        other => panic!("exit {other:?}: {}", String::from_utf8_lossy(&out.stderr)),
    }
}
