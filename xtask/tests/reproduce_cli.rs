//! Runs the real `xtask reproduce-paper` binary in its reduced configuration: write into a
//! temporary folder, `--check` it (passes), perturb a number beyond the tolerance and
//! `--check` again (fails with the "not up to date" message and exit code 1).

use std::path::Path;
use std::process::{Command, Output};

fn xtask(args: &[&str], out: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_xtask"))
        .arg("reproduce-paper")
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .expect("the xtask binary runs")
}

#[test]
fn quick_check_passes_on_fresh_output_and_fails_on_a_perturbed_number() {
    let dir = tempfile::tempdir().unwrap();
    let w = xtask(&["--quick"], dir.path());
    assert!(w.status.success(), "{}", String::from_utf8_lossy(&w.stderr));
    for f in ["README.md", "figure3.md", "figure4.json", "figure5.svg", "figure3-case3-paper.svg"] {
        assert!(dir.path().join(f).is_file(), "{f} not written");
    }
    let c = xtask(&["--quick", "--check"], dir.path());
    let stderr = String::from_utf8_lossy(&c.stderr);
    assert!(c.status.success(), "{stderr}");
    assert!(stderr.contains("is up to date"), "{stderr}");

    // figure5.md's first μ row: change the J_mle column by 1e-3 (relative ~1e-4).
    let md = dir.path().join("figure5.md");
    let text = std::fs::read_to_string(&md).unwrap();
    let row = text.lines().find(|l| l.starts_with("| 0 |")).expect("the μ = 0 row").to_string();
    let j = row.trim_end_matches(" |").rsplit(" | ").next().unwrap().to_string();
    let bumped: f64 = j.parse::<f64>().unwrap() + 1e-3;
    let new_row = format!("{}{bumped:.5} |", &row[..row.len() - j.len() - 2]);
    std::fs::write(&md, text.replacen(&row, &new_row, 1)).unwrap();
    let c = xtask(&["--quick", "--check"], dir.path());
    let stderr = String::from_utf8_lossy(&c.stderr);
    assert_eq!(c.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("not up to date: run `cargo xtask reproduce-paper` and commit"),
        "{stderr}"
    );
    assert!(stderr.contains("figure5.md"), "{stderr}");
}

#[test]
fn a_missing_output_folder_for_check_is_an_error_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("nowhere");
    let c = xtask(&["--quick", "--check"], &missing);
    let stderr = String::from_utf8_lossy(&c.stderr);
    assert_eq!(c.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("not up to date") && stderr.contains("nowhere"), "{stderr}");
}
