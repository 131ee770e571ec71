//! Helpers of the `app` integration tests: run the real `ltl-irl` binary on the fixtures,
//! parse its JSON, and make scratch directories.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// A file of `fixtures/paper/`.
pub fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/paper").join(name)
}

/// The paper's task file as a string argument.
pub fn paper_task() -> String {
    fixture("task.ron").to_str().expect("utf-8 path").to_string()
}

/// Runs `ltl-irl args…` (help is rendered without wrapping).
/// A generated 12×12 grid task with slip 0.1 written into `dir` (`gen-grid`): P_max is
/// below 1 at some cells and not found by graph analysis, so interval iteration runs.
#[allow(dead_code)]
pub fn slippery_grid(dir: &Path) -> String {
    let path = dir.join("slippery.ron");
    let path = path.to_str().unwrap().to_string();
    let args = ["gen-grid", "--size", "12", "--seed", "3", "--obstacles", "0.05", "--slip", "0.1"];
    let out = run(&[&args[..], &["--output", &path]].concat());
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    path
}

pub fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ltl-irl"))
        .args(args)
        .env("COLUMNS", "10000")
        .output()
        .expect("the binary runs")
}

/// stdout of a successful run.
pub fn stdout(args: &[&str]) -> String {
    let out = run(args);
    assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).expect("utf-8 stdout")
}

/// stdout of a successful run, as JSON.
pub fn json(args: &[&str]) -> serde_json::Value {
    serde_json::from_str(&stdout(args)).expect("valid JSON on stdout")
}

/// A JSON array of numbers.
pub fn floats(v: &serde_json::Value) -> Vec<f64> {
    v.as_array().expect("an array").iter().map(|x| x.as_f64().expect("a number")).collect()
}

/// A JSON array of strings.
pub fn strings(v: &serde_json::Value) -> Vec<String> {
    v.as_array().expect("an array").iter().map(|x| x.as_str().expect("a string").into()).collect()
}

/// An empty scratch directory unique to this call (tests run in parallel threads),
/// removed when the guard drops unless the test is panicking (then it is kept for
/// inspection).
pub fn scratch(name: &str) -> Scratch {
    static NEXT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let k = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let dir = std::env::temp_dir().join(format!("ltl-irl-test-{}-{k}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("create a scratch directory");
    Scratch(dir)
}

/// A scratch directory that removes itself; derefs to its path.
pub struct Scratch(PathBuf);

impl std::ops::Deref for Scratch {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<Path> for Scratch {
    fn as_ref(&self) -> &Path {
        &self.0
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        if !std::thread::panicking() {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

/// The names of the files in `dir`.
pub fn files_in(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .expect("read the scratch directory")
        .map(|e| e.expect("an entry").file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// θ as a `--theta` value.
pub fn theta_arg(theta: &[f64]) -> String {
    theta.iter().map(|t| format!("{t:?}")).collect::<Vec<_>>().join(",")
}
