//! `ltl-irl evaluate` on the paper's fixture: ȳ is a probability, 1 on accepting states,
//! one value per product state (as many as `ltl-irl product` counts), the summary agrees
//! with the values, the direct and iterative solvers agree, and bad input exits with 2.

use std::path::PathBuf;
use std::process::{Command, Output};

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/paper").join(name)
}

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ltl-irl")).args(args).output().expect("the binary runs")
}

fn json(args: &[&str]) -> serde_json::Value {
    let out = run(args);
    assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("valid JSON")
}

fn floats(v: &serde_json::Value) -> Vec<f64> {
    v.as_array().expect("an array").iter().map(|x| x.as_f64().expect("a number")).collect()
}

#[test]
fn evaluate_uniform_on_the_paper_task_gives_probabilities_for_every_product_state() {
    let task = fixture("task.ron");
    let task = task.to_str().expect("utf-8 path");
    let ev = json(&["evaluate", task, "--policy", "uniform", "--format", "json"]);
    let product = json(&["product", task, "--format", "json"]);
    let y = floats(&ev["y_bar"]);
    assert_eq!(y.len() as u64, product["product_states"].as_u64().unwrap());
    assert_eq!(ev["product_states"], product["product_states"]);
    assert!(y.iter().all(|v| (0.0..=1.0 + 1e-12).contains(v)), "ȳ outside [0, 1]");
    let accepting: Vec<bool> =
        ev["accepting"].as_array().unwrap().iter().map(|a| a.as_bool().unwrap()).collect();
    assert!(accepting.iter().any(|&a| a));
    for (s, &a) in accepting.iter().enumerate() {
        if a {
            assert_eq!(y[s], 1.0, "accepting state {s}");
        }
    }
    // Under the uniform policy some initial cells satisfy φ with a probability strictly
    // between 0 and 1, and the summary is the min and mean of their values.
    let initial: Vec<usize> = ev["initial_states"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap() as usize)
        .collect();
    assert_eq!(initial.len() as u64, product["initial_states"].as_u64().unwrap());
    let vals: Vec<f64> = initial.iter().map(|&s| y[s]).collect();
    let min = vals.iter().copied().fold(f64::INFINITY, f64::min);
    let mean = vals.iter().sum::<f64>() / vals.len() as f64;
    assert!((ev["min_initial"].as_f64().unwrap() - min).abs() < 1e-15);
    assert!((ev["mean_initial"].as_f64().unwrap() - mean).abs() < 1e-12);
    assert!(mean > 0.0 && mean < 1.0, "mean {mean}");
    let stats = &ev["stats"];
    assert!(stats["residual"].as_f64().unwrap() < 1e-10);
    assert!(stats["blocks"].as_u64().unwrap() >= 1);
    assert!(stats["seconds"]["solve"].as_f64().is_some());
    // The iterative path gives the same ȳ.
    let it = json(&["evaluate", task, "--method", "iterative", "--format", "json"]);
    for (a, b) in y.iter().zip(floats(&it["y_bar"])) {
        assert!((a - b).abs() < 1e-9, "direct {a} vs iterative {b}");
    }
}

#[test]
fn evaluate_text_output_lists_every_state() {
    let task = fixture("task.ron");
    let out = run(&["evaluate", task.to_str().unwrap()]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("min") && text.contains("mean"), "{text}");
    let n = json(&["product", task.to_str().unwrap(), "--format", "json"])["product_states"]
        .as_u64()
        .unwrap() as usize;
    let last = text.lines().last().unwrap();
    assert!(last.starts_with(&format!("{} ", n - 1)), "last line {last:?}");
}

#[test]
fn evaluate_missing_task_is_bad_input() {
    let out = run(&["evaluate", "no/such/task.ron", "--format", "json"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no/such/task.ron"));
}
