//! Grid worlds, general MDP files, task files (errors name file, line and field) and the
//! random grid task generator.

use mdp::generator::{GridTaskGen, paper_legend};
use mdp::{ActionId, Demonstrations, Grid, MdpError, Task};
use std::path::Path;

#[test]
fn grid_moves_stay_put_off_the_grid_and_slip_merges_targets() {
    let g = Grid::parse("..\n.Y\n", paper_legend(), vec!["y".into()], 0.3).expect("grid");
    assert_eq!((g.n_rows(), g.n_cols()), (2, 2));
    let m = g.to_mdp().expect("mdp");
    assert_eq!(m.state_name(g.state_idx(2, 1)), "r2c1");
    assert_eq!(m.n_initial(), 3);
    assert!(m.is_terminal(3));
    // r1c1, up: intended stays (0.7); slips right → r1c2 (0.1), down → r2c1 (0.1),
    // left → stays (0.1): merged to 0.8 on r1c1.
    let r = m.row_of(0, ActionId(0)).expect("up");
    let (cols, probs) = m.transitions(r);
    assert_eq!(cols, &[0, 1, 2]);
    assert!((probs[0] - 0.8).abs() < 1e-12 && (probs[1] - 0.1).abs() < 1e-12);
}

#[test]
fn grid_map_errors_name_line_and_column() {
    let e = Grid::parse("..\n.X\n", paper_legend(), vec![], 0.0).expect_err("X");
    assert_eq!(
        e.to_string(),
        "grid map, line 2, column 2: character `X` is not in the legend; add it"
    );
    let e = Grid::parse("...\n..\n", paper_legend(), vec![], 0.0).expect_err("ragged");
    assert!(e.to_string().starts_with("grid map, line 2, column 1: row has 2 cells"));
}

#[test]
fn general_mdp_file_round_trip_and_errors() {
    let text = r#"(
        actions: ["go"],
        states: [(name: "s0", labels: ["a"]), (name: "s1", terminal: true)],
        initial: ["s0"],
        transitions: [(from: "s0", action: "go", to: [("s1", 0.5), ("s0", 0.5)])],
    )"#;
    let m = mdp::general::parse_mdp(text, Path::new("m.ron")).expect("mdp");
    assert_eq!((m.n_states(), m.n_rows(), m.n_transitions()), (2, 1, 2));
    let bad = text.replace("(\"s0\", 0.5)", "(\"s0\", 0.4)");
    let e = mdp::general::parse_mdp(&bad, Path::new("m.ron")).expect_err("sum");
    assert!(e.to_string().starts_with("state s0, action go: probabilities sum to 0.9"));
    let bad = text.replace("(\"s1\", 0.5)", "(\"s9\", 0.5)");
    let e = mdp::general::parse_mdp(&bad, Path::new("m.ron")).expect_err("unknown");
    assert!(e.to_string().contains("field `transitions[0].to`: unknown state `s9`"), "{e}");
    let bad = text.replace("actions: [\"go\"]", "actions: [\"go\", \"stay\", \"go\"]");
    let e = mdp::general::parse_mdp(&bad, Path::new("m.ron")).expect_err("twice");
    assert!(
        e.to_string().contains(
            "field `actions[2]`: action `go` is listed twice (also actions[0]); name each once"
        ),
        "{e}"
    );
    let bad = text.replace("labels: [\"a\"]", "lables: [\"a\"]");
    let e = mdp::general::parse_mdp(&bad, Path::new("m.ron")).expect_err("field");
    assert!(matches!(&e, MdpError::Parse { line: 3, .. }), "{e}");
    assert!(e.to_string().contains("lables"), "{e}");
}

const INLINE: &str = r#"(
    name: "small",
    model: Grid(rows: ["B.1", ".R2", "..Y"], legend: {'B': ["b"], 'Y': ["y"], 'R': ["r"], '1': ["g1"], '2': ["g2"], '.': ["w"]}, terminal: ["y"]),
    initial: "!r & !y",
    formula: "(r | y) | ((!r U y) & (!y U g1) & (!y U g2))",
    learning: (gamma: 0.9),
)
"#;

#[test]
fn task_with_inline_grid_resolves() {
    let task = Task::parse(INLINE, Path::new("small.ron")).expect("parse");
    let loaded = task
        .resolve(Path::new("small.ron"), Path::new("."), INLINE, Demonstrations::Read)
        .expect("resolve");
    assert_eq!(loaded.initial.len(), 7);
    assert!(loaded.demonstrations.is_empty());
}

#[test]
fn task_errors_name_file_line_and_field() {
    // The learning section is irl's to read and check (crates/irl/tests/settings.rs):
    // `mdp::Task` reads past any value there, but not past a malformed file.
    for learning in ["(gamma: 1.5, g: Max, whatever: [1, 2])", "()", "Anything(x: 1)"] {
        let text = INLINE.replace("(gamma: 0.9)", learning);
        assert!(Task::parse(&text, Path::new("t.ron")).is_ok(), "{learning}");
    }
    let e = Task::parse(&INLINE.replace("(gamma: 0.9)", "(gamma: 0.9"), Path::new("t.ron"))
        .expect_err("unclosed");
    assert!(matches!(&e, MdpError::Parse { .. }), "{e:?}");
    let bad = INLINE.replace("    formula:", "    fromula:");
    let e = Task::parse(&bad, Path::new("t.ron")).expect_err("unknown field");
    assert!(matches!(&e, MdpError::Parse { line: 5, .. }), "{e:?}");
    assert!(e.to_string().starts_with("t.ron:5:") && e.to_string().contains("fromula"), "{e}");
    let bad = INLINE.replace("!r & !y", "!r & F y");
    let task = Task::parse(&bad, Path::new("t.ron")).expect("parses");
    let e = task
        .resolve(Path::new("t.ron"), Path::new("."), &bad, Demonstrations::Read)
        .expect_err("not propositional");
    assert!(e.to_string().starts_with("t.ron:4: field `initial`"), "{e}");
    let bad = INLINE.replace("(!y U g2))\"", "(!y U ))\"");
    let task = Task::parse(&bad, Path::new("t.ron")).expect("parses");
    let e = task
        .resolve(Path::new("t.ron"), Path::new("."), &bad, Demonstrations::Read)
        .expect_err("formula");
    assert!(e.to_string().starts_with("t.ron:5: field `formula`: "), "{e}");
    // Checked at load, not later: co-safety, and propositions the model does not carry.
    for (formula, needle) in [("G r", "not co-safe"), ("F zz & F g1", "'zz', which no state")] {
        let bad = INLINE.replace("(r | y) | ((!r U y) & (!y U g1) & (!y U g2))", formula);
        let task = Task::parse(&bad, Path::new("t.ron")).expect("parses");
        let e = task
            .resolve(Path::new("t.ron"), Path::new("."), &bad, Demonstrations::Read)
            .expect_err(formula);
        assert!(e.to_string().starts_with("t.ron:5: field `formula`: "), "{e}");
        assert!(e.to_string().contains(needle), "{e}");
    }
}

#[test]
fn file_and_slip_errors_name_the_task_field() {
    let dir = std::env::temp_dir().join(format!("mdp-files-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let task = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/paper/task.ron"
    ))
    .unwrap();
    let cases = [
        (task.replace("\"map.txt\"", "\"nowhere.txt\""), "field `model.map`: cannot read"),
        (
            task.replace("slip: 0.0", "slip: 1.0"),
            "field `model.slip`: slip probability 1 is not in [0, 1)",
        ),
        (task.replace("\"demos.ron\"", "\"nowhere.ron\""), "field `demonstrations`"),
        (" \n\n".to_string(), ":1:1: the file is empty: write its RON value"),
        (
            task.replace("terminal: [\"y\"]", "terminal: [\"Y\"]"),
            "field `model.terminal`: terminal label `Y` is not a label of the legend (b, g1, \
             g2, r, w, y)",
        ),
    ];
    for (text, needle) in cases {
        let p = dir.join("task.ron");
        std::fs::write(&p, &text).unwrap();
        std::fs::copy(
            concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/paper/map.txt"),
            dir.join("map.txt"),
        )
        .unwrap();
        let e = Task::load(&p).expect_err(needle);
        assert!(e.to_string().contains(needle), "{e}");
        assert!(e.to_string().starts_with(&p.display().to_string()), "{e}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn generator_is_deterministic_per_seed_and_satisfiable() {
    let make =
        |seed| GridTaskGen { n: 12, seed, obstacle_fraction: 0.25 }.generate().expect("task");
    let a = make(7);
    let b = make(7);
    let c = make(8);
    assert_eq!(a.grid, b.grid);
    assert_eq!(a.task.to_ron(), b.task.to_ron());
    assert_ne!(a.grid, c.grid);
    let cells = a.grid.cells();
    for (ch, n) in [('B', 1), ('1', 1), ('2', 1), ('Y', 1), ('R', 36)] {
        assert_eq!(cells.iter().filter(|&&x| x == ch).count(), n, "{ch}");
    }
    // The written task reads back and is satisfiable from the start.
    let text = a.task.to_ron();
    let task = Task::parse(&text, Path::new("gen.ron")).expect("reparse");
    let loaded = task
        .resolve(Path::new("gen.ron"), Path::new("."), &text, Demonstrations::Read)
        .expect("resolve");
    let p = loaded.product(&ltl::BuildOptions::default()).expect("product");
    let start = (0..loaded.mdp.n_states()).find(|&s| loaded.mdp.has_label(s, "b")).expect("start");
    let i = p.initial_of(mdp::StateId(start as u32)).expect("initial");
    assert!(p.can_reach_accepting(i));
}

/// Parameters that cannot give a task the loader accepts are refused by `check` (and by
/// `generate`), naming the parameter; every accepted one, down to the smallest size and
/// fraction, gives a task that the loader reads back.
#[test]
fn generator_refuses_what_the_loader_would_and_makes_only_loadable_tasks() {
    use mdp::generator::GenParam::{Obstacles, Size};
    let refused: &[(usize, f64, mdp::generator::GenParam, &str)] = &[
        (1, 0.1, Size, "size 1 is too small"),
        (2, 0.2, Size, "use N ≥ 3"),
        (2000, 0.2, Size, "use a size of at most 1024"),
        (5, 1.0, Obstacles, "obstacle fraction 1 is not in [0, 1)"),
        (5, -1e-300, Obstacles, "obstacle fraction -1e-300 is not in [0, 1)"),
        (5, f64::NAN, Obstacles, "not in [0, 1)"),
        (10, 0.0, Obstacles, "obstacle fraction 0 gives no red cell on the 10×10 grid"),
        (10, 0.004, Obstacles, "use at least 0.01 (one cell)"),
        (3, 0.05, Obstacles, "gives no red cell on the 3×3 grid"),
    ];
    for &(n, obstacle_fraction, param, needle) in refused {
        let g = GridTaskGen { n, seed: 0, obstacle_fraction };
        let e = g.check().expect_err(needle);
        assert_eq!(e.param, param, "{n}, {obstacle_fraction}: {e}");
        assert!(e.message.contains(needle), "{n}, {obstacle_fraction}: {e}");
        let e = g.generate().expect_err(needle).to_string();
        assert!(e.contains(needle), "{n}, {obstacle_fraction}: {e}");
    }
    for (n, obstacle_fraction) in [(3, 0.12), (3, 0.9), (4, 0.05), (10, 0.005), (10, 0.01)] {
        let g = GridTaskGen { n, seed: 3, obstacle_fraction };
        g.check().unwrap_or_else(|e| panic!("{n}, {obstacle_fraction}: {e}"));
        let generated = g.generate().unwrap_or_else(|e| panic!("{n}, {obstacle_fraction}: {e}"));
        let text = generated.task.to_ron();
        Task::parse(&text, Path::new("gen.ron"))
            .and_then(|t| {
                t.resolve(Path::new("gen.ron"), Path::new("."), &text, Demonstrations::Skip)
            })
            .unwrap_or_else(|e| panic!("{n}, {obstacle_fraction}: the loader refuses it: {e}"));
    }
}

#[test]
fn task_over_a_general_mdp_file_loads_with_its_demonstrations() {
    let path = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/small/chain-task.ron");
    let task = Task::load(&path).expect("chain task");
    assert!(task.grid.is_none());
    assert_eq!((task.mdp.n_states(), task.mdp.n_rows()), (4, 4));
    assert_eq!(task.initial, [mdp::StateId(0)]);
    let p = task.product(&ltl::BuildOptions::default()).expect("product");
    // (s0,q0), (s1,acc), (s2,q0), (s3,q0).
    assert_eq!(p.n_states(), 4);
    let h = p.lift(&task.demonstrations).expect("lift");
    assert_eq!(h[0].states, [0, 1]);
    assert_eq!(h[1].states, [0, 2, 2, 3]);
    assert_eq!(h[1].rows.len(), 3);
}

/// A task is read within the DFA budget it is given (the command line's `--max-states`):
/// its formula is checked within it, and the loaded task keeps it for every later
/// construction.
#[test]
fn the_formula_is_checked_within_the_budget_the_task_is_loaded_with() {
    let path =
        std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/paper/task.ron");
    let small = ltl::BuildOptions { max_states: 3, ..ltl::BuildOptions::default() };
    match Task::load_within(&path, Demonstrations::Skip, &small) {
        Err(MdpError::Budget { what, message }) => {
            assert!(what.ends_with("task.ron:11: field `formula`"), "{what}");
            assert!(message.contains("the budget max_states = 3"), "{message}");
        }
        other => panic!("{other:?}"),
    }
    let large = ltl::BuildOptions { max_states: 7, ..ltl::BuildOptions::default() };
    let task = Task::load_within(&path, Demonstrations::Skip, &large).expect("7 states are enough");
    assert_eq!(task.dfa_budget, large);
    assert_eq!(Task::load(&path).expect("task").dfa_budget, ltl::BuildOptions::default());
}
