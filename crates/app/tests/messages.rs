//! Messages a user can act on (issue 17, item 14), one row per mistake: a change to the
//! paper's task file, and what the error must say. Every row is bad input (exit 2) with
//! nothing on stdout; the message names the file and line, the field, and the fix.

mod common;
use common::*;

/// Each row: the text to replace in the paper's task file, its replacement, and the
/// pieces the error message must contain.
const ROWS: &[(&str, &str, &[&str])] = &[
    // A weight so large that the objective overflows: which quantity, and what to do.
    (
        "mu: 0.01,",
        "mu: 1e308,",
        &[":15: field `learning.mu`", "μ = 1e308 is above 1e150", "overflow", "use a smaller μ"],
    ),
    // Numbers in short form.
    ("mu: 0.01,", "mu: -1e-300,", &["μ = -1e-300 is not ≥ 0"]),
    // An unknown label in the initial formula is named, with the model's labels.
    (
        "initial: \"!r & !y\"",
        "initial: \"zz\"",
        &[":10: field `initial`", "speaks of 'zz'", "the labels are: b, g1, g2, r, w, y"],
    ),
    ("initial: \"!r & !y\"", "initial: \"!r & !zz\"", &["speaks of 'zz'"]),
    // `Fr` reads as one proposition: say so, and what to write.
    (
        "initial: \"!r & !y\"",
        "initial: \"!Fr\"",
        &["`Fr` is one proposition, for the operator write `F r`"],
    ),
    ("(!y U g1)", "(!y U Fg1)", &["field `formula`", "'Fg1'", "write `F g1`"]),
    ("(!y U g1)", "(!y U GXg1)", &["`GXg1` is one proposition, for the operators write `G X g1`"]),
    // A legend key given twice loses a label silently in a plain map: an error.
    (
        "legend: {'B': [\"b\"],",
        "legend: {'B': [\"b\"], 'B': [\"g1\"],",
        &[":6:", "the key 'B' is given twice"],
    ),
    // RON's bare "Expected …" messages gain the field being read and a hint.
    (
        "gamma: 0.9,",
        "gamma: \"x\",",
        &[":14:", "Expected float (reading `learning.gamma`)", "such as 0.9"],
    ),
    ("slip: 0.0,", "slip: none,", &["(reading `model.slip`)", "write a number"]),
    ("terminal: [\"y\"],", "terminal: \"y\",", &["(reading `model.terminal`)", "square brackets"]),
    ("mu: 0.01,", "mu: 0.01", &["Expected comma", "put a comma after the previous value"]),
    ("max_iters: 500,", "max_iters: -5,", &["(reading `learning.max_iters`)", "whole number"]),
];

#[test]
fn every_mistake_gets_a_message_naming_the_place_and_the_fix() {
    let dir = scratch("messages");
    let text = std::fs::read_to_string(fixture("task.ron")).unwrap();
    for name in ["map.txt", "demos.ron"] {
        std::fs::copy(fixture(name), dir.join(name)).unwrap();
    }
    for (i, (from, to, needles)) in ROWS.iter().enumerate() {
        assert!(text.contains(from), "row {i}: the task has no {from:?}");
        let path = dir.join(format!("task{i}.ron"));
        std::fs::write(&path, text.replacen(from, to, 1)).unwrap();
        let p = path.to_str().unwrap();
        let out = run(&["learn", p, "--case", "3"]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "row {i} ({to}): {err}");
        assert!(out.stdout.is_empty(), "row {i}");
        assert!(err.contains(&format!("{p}:")), "row {i}: no file:line in {err}");
        for n in needles.iter() {
            assert!(err.contains(n), "row {i} ({to}): stderr lacks {n:?}:\n{err}");
        }
    }
}

/// Depth counts nesting, not length: a flat 1 000-term conjunction is a formula, and
/// an error in an 84 KB formula echoes one line of it, not the whole.
#[test]
fn long_flat_formulas_build_and_their_errors_echo_one_line() {
    let flat = vec!["a"; 1000].join(" & ");
    let out = run(&["dfa", &flat]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let long = format!("{} & (", vec!["a"; 20_000].join(" & "));
    assert!(long.len() > 80_000);
    let out = run(&["dfa", &long]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.len() < 2_000, "{} bytes of stderr", err.len());
    assert!(err.lines().all(|l| l.chars().count() < 300), "{err}");
}

/// Flags' numbers are shown in short form too.
#[test]
fn flag_values_are_echoed_in_short_form() {
    let out = run(&["learn", &paper_task(), "--case", "3", "--mu", "1e200"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("--mu 1e200") && !err.contains("00000000"), "{err}");
}
