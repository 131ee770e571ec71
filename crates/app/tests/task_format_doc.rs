//! The error tables of docs/task-format.md are generated from this file, so that they stay
//! true: each row is a mistake made in the paper's task (or its map), and its message is
//! what the real binary prints for it. The test regenerates every table between the
//! markers `<!-- errors: NAME -->` and `<!-- /errors -->` and fails where the document
//! differs; `UPDATE_DOCS=1 cargo test -p app --test task_format_doc` rewrites it.

mod common;
use common::*;

/// A change to the paper's fixture.
enum Edit {
    /// Replace the last occurrence of `.0` in task.ron by `.1`.
    Task(&'static str, &'static str),
    /// The same in map.txt.
    Map(&'static str, &'static str),
    /// map.txt's whole text.
    MapText(&'static str),
}
use Edit::{Map, MapText, Task};

/// (table, what the row shows, the edits).
const ROWS: &[(&str, &str, &[Edit])] = &[
    (
        "top",
        "unknown field `colour: \"red\"`",
        &[Task("    model:", "    colour: \"red\",\n    model:")],
    ),
    (
        "top",
        "`formula` left out",
        &[Task("    formula: \"(r | y) | ((!r U y) & (!y U g1) & (!y U g2))\",\n", "")],
    ),
    ("top", "`name` left out", &[Task("    name: \"paper\",\n", "")]),
    ("top", "`model: Grid2(…)`", &[Task("model: Grid(", "model: Grid2(")]),
    ("ron", "`gamma: 0.9,,`", &[Task("gamma: 0.9,", "gamma: 0.9,,")]),
    ("ron", "`name: paper` (string not quoted)", &[Task("name: \"paper\"", "name: paper")]),
    (
        "ron",
        "no comma after `demonstrations: \"demos.ron\"`",
        &[Task("\"demos.ron\",", "\"demos.ron\"")],
    ),
    ("ron", "last `)` missing", &[Task("    ),\n)\n", "    ),\n")]),
    ("ron", "`gamma: \"high\"`", &[Task("gamma: 0.9,", "gamma: \"high\",")]),
    ("ron", "`slip: none`", &[Task("slip: 0.0,", "slip: none,")]),
    ("ron", "`terminal: \"y\"` (not a list)", &[Task("terminal: [\"y\"],", "terminal: \"y\",")]),
    (
        "grid",
        "character `X` not in the legend (map file)",
        &[Map("\n......R...\n", "\n.X....R...\n")],
    ),
    ("grid", "a row longer than the first", &[Map("\n.R...R....\n", "\n.R...R.....\n")]),
    ("grid", "empty map file", &[MapText("")]),
    (
        "grid",
        "character `x` not in the legend (`rows`)",
        &[Task("map: \"map.txt\"", "rows: [\"B.1\", \".x2\", \"..Y\"]")],
    ),
    (
        "grid",
        "a row shorter than the first (`rows`)",
        &[Task("map: \"map.txt\"", "rows: [\"B.1\", \".2\", \"..Y\"]")],
    ),
    ("grid", "`rows: []`", &[Task("map: \"map.txt\"", "rows: []")]),
    (
        "grid",
        "every cell terminal (`rows: [\"YY\"]`)",
        &[Task("map: \"map.txt\"", "rows: [\"YY\"]")],
    ),
    (
        "grid",
        "`legend` left out",
        &[Task(
            "        legend: {'B': [\"b\"], 'Y': [\"y\"], 'R': [\"r\"], '1': [\"g1\"], '2': [\"g2\"], '.': [\"w\"]},\n",
            "",
        )],
    ),
    ("grid", "map file missing", &[Task("map: \"map.txt\"", "map: \"absent.txt\"")]),
    (
        "grid",
        "both `map` and `rows`",
        &[Task("map: \"map.txt\",", "map: \"map.txt\", rows: [\"B.\"],")],
    ),
    ("grid", "`slip: 1.0`", &[Task("slip: 0.0,", "slip: 1.0,")]),
    ("grid", "`slip: -1e-300`", &[Task("slip: 0.0,", "slip: -1e-300,")]),
    ("grid", "a legend key given twice", &[Task("'Y': [\"y\"],", "'Y': [\"y\"], 'Y': [\"g1\"],")]),
    (
        "grid",
        "a legend key that is not one character (`'BB'`)",
        &[Task("'B': [\"b\"]", "'BB': [\"b\"]")],
    ),
    ("initial", "`\"F r\"` (temporal)", &[Task("initial: \"!r & !y\"", "initial: \"F r\"")]),
    (
        "initial",
        "`\"r & !r\"` (no state satisfies it)",
        &[Task("initial: \"!r & !y\"", "initial: \"r & !r\"")],
    ),
    (
        "initial",
        "`\"zz\"` (a label no state carries)",
        &[Task("initial: \"!r & !y\"", "initial: \"zz\"")],
    ),
    (
        "initial",
        "`\"!Fr\"` (an operator stuck to a label)",
        &[Task("initial: \"!r & !y\"", "initial: \"!Fr\"")],
    ),
    (
        "initial",
        "`\"r && (\"` (does not parse)",
        &[Task("initial: \"!r & !y\"", "initial: \"r && (\"")],
    ),
    (
        "formula",
        "`\"F (r &\"` (does not parse)",
        &[Task("formula: \"(r | y) | ((!r U y) & (!y U g1) & (!y U g2))\"", "formula: \"F (r &\"")],
    ),
    (
        "formula",
        "`\"G r\"` (not co-safe)",
        &[Task("formula: \"(r | y) | ((!r U y) & (!y U g1) & (!y U g2))\"", "formula: \"G r\"")],
    ),
    (
        "formula",
        "`\"F zz\"` (a label no state carries)",
        &[Task("formula: \"(r | y) | ((!r U y) & (!y U g1) & (!y U g2))\"", "formula: \"F zz\"")],
    ),
    (
        "formula",
        "`\"F g1 & Fg2\"`",
        &[Task(
            "formula: \"(r | y) | ((!r U y) & (!y U g1) & (!y U g2))\"",
            "formula: \"F g1 & Fg2\"",
        )],
    ),
    ("learning", "`gamma: 1.5`", &[Task("gamma: 0.9,", "gamma: 1.5,")]),
    ("learning", "`gamma: 1`", &[Task("gamma: 0.9,", "gamma: 1,")]),
    ("learning", "`gamma: 0`", &[Task("gamma: 0.9,", "gamma: 0,")]),
    ("learning", "`mu: -1.0`", &[Task("mu: 0.01,", "mu: -1.0,")]),
    ("learning", "`mu: 1e308`", &[Task("mu: 0.01,", "mu: 1e308,")]),
    ("learning", "`lambda: -1.0`", &[Task("lambda: 0.0,", "lambda: -1.0,")]),
    ("learning", "`g: SoftMin(tau: 0.0)`", &[Task("g: Sum,", "g: SoftMin(tau: 0.0),")]),
    (
        "learning",
        "`optimizer: Gd(step: 0.0)`",
        &[Task("optimizer: Lbfgs,", "optimizer: Gd(step: 0.0),")],
    ),
    ("learning", "`grad_tol: -1.0`", &[Task("grad_tol: 1e-6,", "grad_tol: -1.0,")]),
    ("learning", "`rel_tol: -1.0`", &[Task("rel_tol: 1e-14,", "rel_tol: -1.0,")]),
    ("learning", "`max_iters: -1`", &[Task("max_iters: 500,", "max_iters: -1,")]),
    ("learning", "`init: Random(seed: -7)`", &[Task("init: Zeros,", "init: Random(seed: -7),")]),
    ("learning", "unknown field `gama`", &[Task("gamma: 0.9,", "gama: 0.9,")]),
    ("learning", "`g: Max`", &[Task("g: Sum,", "g: Max,")]),
    ("learning", "`gradient: Approx`", &[Task("gradient: Exact,", "gradient: Approx,")]),
    ("learning", "`optimizer: LBFGS`", &[Task("optimizer: Lbfgs,", "optimizer: LBFGS,")]),
    ("learning", "`optimizer: Gd`", &[Task("optimizer: Lbfgs,", "optimizer: Gd,")]),
    ("learning", "`init: Random`", &[Task("init: Zeros,", "init: Random,")]),
    (
        "learning",
        "`init: Random(seed: 7, extra: 1)`",
        &[Task("init: Zeros,", "init: Random(seed: 7, extra: 1),")],
    ),
    ("learning", "`init: zeros`", &[Task("init: Zeros,", "init: zeros,")]),
];

/// Replaces the last occurrence of `from` in `text` (which must have one).
fn replace_last(text: &str, from: &str, to: &str, row: &str) -> String {
    let at = text.rfind(from).unwrap_or_else(|| panic!("{row}: the fixture has no {from:?}"));
    format!("{}{to}{}", &text[..at], &text[at + from.len()..])
}

/// The message of one row: stderr's first line without `error: ` and the command's
/// context, paths relative to the row's directory; the run must be bad input (exit 2).
fn message(i: usize, what: &str, edits: &[Edit]) -> String {
    let dir = scratch(&format!("doc{i}"));
    let mut task = std::fs::read_to_string(fixture("task.ron")).unwrap();
    let mut map = std::fs::read_to_string(fixture("map.txt")).unwrap();
    for e in edits {
        match e {
            Task(a, b) => task = replace_last(&task, a, b, what),
            Map(a, b) => map = replace_last(&map, a, b, what),
            MapText(t) => map = t.to_string(),
        }
    }
    std::fs::write(dir.join("task.ron"), task).unwrap();
    std::fs::write(dir.join("map.txt"), map).unwrap();
    std::fs::copy(fixture("demos.ron"), dir.join("demos.ron")).unwrap();
    let path = dir.join("task.ron");
    let out = run(&["learn", path.to_str().unwrap(), "--case", "3", "--max-iters", "0"]);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(2), "{what}: {err}");
    let prefix = format!("{}/", dir.display());
    let first = err.lines().next().unwrap_or("").replace(&prefix, "");
    let first = first.strip_prefix("error: ").unwrap_or(&first);
    let first = ["loading task task.ron: ", "building the product of task.ron: "]
        .iter()
        .find_map(|c| first.strip_prefix(c))
        .unwrap_or(first);
    let more = if err.lines().count() > 1 { " (then the formula and a caret)" } else { "" };
    format!("{}{more}", first)
}

/// A markdown table cell of code.
fn code_cell(s: &str) -> String {
    let s = s.replace('|', "\\|");
    if s.contains('`') { format!("`` {s} ``") } else { format!("`{s}`") }
}

#[test]
fn the_error_tables_of_the_task_format_are_what_the_binary_prints() {
    let doc_path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/task-format.md");
    let doc = std::fs::read_to_string(&doc_path).unwrap();
    let mut out = String::new();
    let mut rest = doc.as_str();
    let mut seen = Vec::new();
    while let Some(at) = rest.find("<!-- errors: ") {
        let open_end = at + rest[at..].find("-->").expect("a closed marker") + 3;
        let name = rest[at + 13..open_end - 3].trim().to_string();
        let close = open_end + rest[open_end..].find("<!-- /errors -->").expect("an end marker");
        out.push_str(&rest[..open_end]);
        out.push_str("\n| bad value | message |\n|---|---|\n");
        for (i, (table, what, edits)) in ROWS.iter().enumerate() {
            if *table == name {
                let m = message(i, what, edits);
                out.push_str(&format!("| {what} | {} |\n", code_cell(&m)));
            }
        }
        rest = &rest[close..];
        seen.push(name);
    }
    out.push_str(rest);
    for (table, what, _) in ROWS {
        assert!(seen.iter().any(|s| s == table), "row {what:?}: no table `{table}` in the doc");
    }
    if std::env::var_os("UPDATE_DOCS").is_some() {
        std::fs::write(&doc_path, &out).unwrap();
    } else if out != doc {
        let (a, b) = (doc.lines(), out.lines());
        let diff: Vec<String> = a
            .zip(b)
            .filter(|(x, y)| x != y)
            .take(5)
            .map(|(x, y)| format!("doc:  {x}\nnow:  {y}"))
            .collect();
        panic!(
            "docs/task-format.md's error tables differ from what the binary prints; run \
             `UPDATE_DOCS=1 cargo test -p app --test task_format_doc` and review the diff:\n{}",
            diff.join("\n")
        );
    }
}
