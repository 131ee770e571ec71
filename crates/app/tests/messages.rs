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

/// The advice of an error can be followed on the command that gave it (issue 27, item
/// 12): a DFA budget names a flag of that command with the budget's number, and raising
/// it there works; `auto_edges`' repeated columns name feature spellings that are
/// accepted; a learned policy of features that use no demonstrations is evaluated on a
/// task without any.
#[test]
fn every_advice_names_what_the_command_accepts() {
    let task = paper_task();
    // The paper's formula has 7 DFA states.
    let small = ["--max-states", "3"];
    for cmd in [
        &["product", &task][..],
        &["learn", &task, "--case", "2"],
        &["evaluate", &task, "--policy", "uniform"],
        &["objective", &task, "--case", "2", "--theta", "0,0,0,0,0"],
        &["export-problem", &task, "--case", "3", "--output", "-"],
        &["export-drn", &task, "--output", "-"],
        &["show", &task],
    ] {
        let out = run(&[cmd, &small[..]].concat());
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{cmd:?}: {err}");
        assert!(err.contains("the budget max_states = 3: raise it (`--max-states`)"), "{err}");
        assert!(!err.contains("ltl-irl dfa"), "{cmd:?}: {err}");
        let help = stdout(&[cmd[0], "--help"]);
        assert!(help.contains("--max-states <N>"), "{} --help: {help}", cmd[0]);
        let raise: &[&str] = match cmd[0] {
            "learn" => &["--max-states", "7", "--max-iters", "1"],
            _ => &["--max-states", "7"],
        };
        let raised = run(&[cmd, raise].concat());
        assert!(raised.status.success(), "{cmd:?}: {}", String::from_utf8_lossy(&raised.stderr));
    }
    // Bytes in their unit: 5 entries of 4 bytes (the diagram nodes of the product of
    // `F a`'s and `F b`'s automata and of the two) are 20 bytes, not 1 MiB.
    let out = run(&["dfa", "F a & F b", "--max-table-entries", "4"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("entries of 4 bytes (20 bytes)") && !err.contains("MiB"), "{err}");
    // auto_edges: the advice lists the features to give instead, and they are accepted.
    let out = run(&["learn", &task, "--case", "3", "--features", "auto_edges"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    let list = err
        .split("without the repeats: ")
        .nth(1)
        .unwrap_or_else(|| panic!("no list of features in {err}"))
        .trim();
    let out = run(&["learn", &task, "--case", "3", "--features", list, "--max-iters", "1"]);
    assert!(out.status.success(), "--features {list}: {}", String::from_utf8_lossy(&out.stderr));
    let out = run(&["learn", &task, "--case", "3", "--features", "f1_demo,edge_q1_q9"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("'edge_q1_q9': the DFA has no edge q1 → q9"), "{err}");
    assert!(err.contains("its edges are edge_q0_q1, edge_q0_q2,"), "{err}");
    // A task without demonstrations: a policy of θ on features that use none is judged;
    // f1_demo and learning say what they need.
    let dir = scratch("advice-no-demos");
    let text = std::fs::read_to_string(fixture("task.ron")).unwrap();
    let text = text.replace("    demonstrations: \"demos.ron\",\n", "");
    std::fs::copy(fixture("map.txt"), dir.join("map.txt")).unwrap();
    let bare = dir.join("task.ron");
    std::fs::write(&bare, text).unwrap();
    let bare = bare.to_str().unwrap();
    let two = ["--case", "2", "--theta", "1,1", "--features"];
    for (args, code, needle) in [
        (&[&["evaluate", bare][..], &two, &["f2_accept,f5_step"]].concat(), 0, ""),
        (
            &[&["export-drn", bare][..], &two, &["f2_accept,f5_step", "--output", "-"]].concat(),
            0,
            "",
        ),
        (
            &[&["evaluate", bare][..], &two, &["f1_demo,f5_step"]].concat(),
            2,
            "feature 'f1_demo': is 1 on the demonstrated pairs, and the task has no demonstrations",
        ),
        (
            &["learn", bare, "--case", "2", "--features", "f2_accept,f5_step"][..].to_vec(),
            2,
            "has no demonstrations: learning needs at least one",
        ),
    ] {
        let out = run(args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(code), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
    }
}

/// Demonstrations that give no (state, action) pair in the MDP learned in (a trajectory
/// of one state; in the product, demonstrations that end at their first state, as every
/// one does under `--formula true`) are refused with exit 2 by every case: learning
/// without f1_demo says learning needs an action, and f1_demo (among the default
/// features) says it needs a pair, wherever it is used; instead of a "learned" θ = 0 from
/// J_mle = 0 with exit 0. A policy of a given θ on other features is still judged.
#[test]
fn demonstrations_without_a_step_are_refused_by_learning() {
    let dir = scratch("advice-no-steps");
    let text = std::fs::read_to_string(fixture("task.ron")).unwrap();
    std::fs::copy(fixture("map.txt"), dir.join("map.txt")).unwrap();
    let one_state = dir.join("task.ron");
    std::fs::write(&one_state, text.replace("\"demos.ron\"", "\"still.ron\"")).unwrap();
    std::fs::write(dir.join("still.ron"), "[(name: \"d\", states: [\"r2c1\"], actions: [])]")
        .unwrap();
    let one_state = one_state.to_str().unwrap();
    let paper = fixture("task.ron");
    let paper = paper.to_str().unwrap();
    let table1 = "f2_accept,f3_progress,f4_red,f5_step";
    let only = "the only demonstration of the task";
    let m = "has no step (it is a single state, with no action)";
    let product = "has no step in the product with φ";
    let learning = "learning needs at least one demonstrated action";
    let f1 = "feature 'f1_demo': is 1 on the demonstrated pairs, and";
    let (act, before) =
        ("give demonstrations with at least one action", "give demonstrations that act before φ");
    for (args, needles) in [
        (&["learn", one_state, "--case", "1", "--features", "f5_step"][..], [m, learning, act]),
        (&["learn", one_state, "--case", "1"], [f1, m, act]),
        (&["learn", one_state, "--case", "2", "--features", table1], [product, learning, before]),
        (&["learn", one_state, "--case", "3"], [f1, product, before]),
        (&["objective", one_state, "--case", "2", "--theta", "0,0,0,0,0"], [f1, product, before]),
        (&["evaluate", one_state, "--case", "2", "--theta", "0,0,0,0,0"], [f1, "drop it", before]),
        (
            &["learn", paper, "--case", "3", "--formula", "true"],
            [f1, "none of the 4 demonstrations of the task", "has a step in the product"],
        ),
        (
            &["learn", paper, "--case", "2", "--formula", "true", "--features", "f5_step"],
            [learning, "φ = 'true'", before],
        ),
    ] {
        let out = run(args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        for needle in needles {
            assert!(err.contains(needle), "{args:?}: no {needle:?} in {err}");
        }
        if args[1] == one_state {
            assert!(err.contains(only), "{args:?}: {err}");
        }
    }
    let out =
        run(&["evaluate", one_state, "--case", "2", "--features", table1, "--theta", "1,1,1,1"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
}

/// Numbers a user controls are printed in short form wherever they are echoed (issue
/// 27, item 13): no run of 20 digits in a summary, a note or a message.
#[test]
fn huge_and_tiny_numbers_are_printed_short() {
    let dir = scratch("short-numbers");
    let text = std::fs::read_to_string(fixture("task.ron")).unwrap();
    for name in ["map.txt", "demos.ron"] {
        std::fs::copy(fixture(name), dir.join(name)).unwrap();
    }
    let task = |name: &str, from: &str, to: &str| {
        let path = dir.join(name);
        assert!(text.contains(from), "{from}");
        std::fs::write(&path, text.replacen(from, to, 1)).unwrap();
        path.to_str().unwrap().to_string()
    };
    let tau = task("tau.ron", "g: Sum,", "g: SoftMin(tau: 1e150),");
    let slip = task("slip.ron", "slip: 0.0,", "slip: 1e-300,");
    let paper = paper_task();
    let out = dir.join("g.ron");
    let rows: &[(&[&str], &str)] = &[
        (&["learn", &tau, "--case", "3", "--max-iters", "2"], "J"),
        (&["learn", &paper, "--case", "3", "--max-iters", "2", "--mu", "1e150"], "μ = 1e150"),
        (&["show", &slip], "slip 1e-300"),
        (
            &["gen-grid", "--size", "50", "--obstacles", "1e-3", "--output", "-"],
            "--obstacles 0.001",
        ),
        (
            &["gen-grid", "--size", "5", "--slip", "1e-300", "--output", out.to_str().unwrap()],
            "wrote",
        ),
    ];
    for (args, needle) in rows {
        let r = run(args);
        let (o, e) = (String::from_utf8_lossy(&r.stdout), String::from_utf8_lossy(&r.stderr));
        assert!(o.contains(needle) || e.contains(needle), "{args:?}: no {needle:?} in {o}{e}");
        let digits =
            |t: &str| t.split(|c: char| !c.is_ascii_digit()).map(str::len).max().unwrap_or(0);
        assert!(digits(&o) < 20 && digits(&e) < 20, "{args:?}: a long number in\n{o}\n{e}");
    }
    let written = std::fs::read_to_string(&out).unwrap();
    assert!(
        written.starts_with(
            "// Generated by `ltl-irl gen-grid --size 5 --seed 0 --obstacles 0.2 --slip 1e-300`"
        ),
        "{written}"
    );
}

/// Control characters of user text (a task's name, a path, an argument) are escaped in
/// every message and summary that echoes it (issue 27, item 13), never sent raw to the
/// terminal; exports (JSON) keep their own escaping.
#[test]
fn control_characters_of_user_text_are_escaped() {
    let dir = scratch("controls");
    let text = std::fs::read_to_string(fixture("task.ron")).unwrap();
    for name in ["map.txt", "demos.ron"] {
        std::fs::copy(fixture(name), dir.join(name)).unwrap();
    }
    let named = dir.join("task.ron");
    std::fs::write(&named, text.replace("name: \"paper\"", "name: \"p\\u{1b}[31m\\u{7}\\r\""))
        .unwrap();
    let named = named.to_str().unwrap();
    let weird = dir.join("x\u{1b}[2J.ron");
    let weird = weird.to_str().unwrap();
    let svg = dir.join("out\u{1b}.svg");
    let rows: &[&[&str]] = &[
        &["product", named],
        &["show", named],
        &["evaluate", named, "--policy", "uniform"],
        &["learn", named, "--case", "2", "--max-iters", "1"],
        &["product", weird],
        &["learn", named, "--case", "2", "--features", "f1_demo,\u{1b}[1m"],
        &["learn", named, "--case", "\u{1b}[31m"],
        &["show", named, "--svg", svg.to_str().unwrap()],
    ];
    for args in rows {
        let r = run(args);
        for (what, bytes) in [("stdout", &r.stdout), ("stderr", &r.stderr)] {
            let shown = String::from_utf8_lossy(bytes);
            assert!(
                !shown.chars().any(|c| c.is_control() && c != '\n'),
                "{args:?}: a raw control character on {what}: {shown:?}"
            );
        }
        let all = [r.stdout, r.stderr].concat();
        assert!(String::from_utf8_lossy(&all).contains("\\u{1b}"), "{args:?}: nothing escaped");
    }
    // JSON keeps its own escapes.
    let json = stdout(&["product", named, "--format", "json"]);
    assert!(json.contains("\"task\": \"p\\u001b[31m\\u0007\\r\""), "{json}");
}
