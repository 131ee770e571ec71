//! Storm DRN and PRISM explicit import: the fixtures in `fixtures/import/` (generated from
//! Storm's example models by `fixtures/import/generate.py`) read with the expected sizes,
//! labels, initial states and rows, and every malformed-input class gets its message with
//! the file and line.

use mdp::import::{ImportOptions, drn, prism};
use mdp::{ActionId, Mdp, Product};
use std::path::{Path, PathBuf};

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/import").join(name)
}

fn drn_mdp(name: &str) -> Mdp {
    drn::load_drn(&fixture(name)).unwrap().to_mdp(&ImportOptions::default()).unwrap()
}

fn prism_mdp(name: &str) -> Mdp {
    prism::load_prism(
        &fixture(&format!("{name}.tra")),
        &fixture(&format!("{name}.lab")),
        Some(&fixture(&format!("{name}.sta"))),
    )
    .unwrap()
    .to_mdp(&ImportOptions::default())
    .unwrap()
}

/// The row of `action` at the state named `state`, as (target name, probability) sorted.
fn row(m: &Mdp, state: &str, action: &str) -> Vec<(String, f64)> {
    let s = m.state_index()[state].idx();
    let a = m.action_by_name(action).unwrap_or(ActionId(u32::MAX));
    let r = m.row_of(s, a).unwrap_or_else(|| panic!("no action {action} at {state}"));
    let (t, p) = m.transitions(r);
    let mut v: Vec<(String, f64)> =
        t.iter().zip(p).map(|(&t, &p)| (m.state_name(t as usize).to_string(), p)).collect();
    v.sort_by(|a, b| a.0.cmp(&b.0));
    v
}

#[test]
fn die_dtmc_reads_the_same_from_drn_and_prism_files() {
    for m in [drn_mdp("die.drn"), prism_mdp("die")] {
        assert_eq!(m.n_states(), 13);
        assert_eq!(m.n_rows(), 13);
        assert_eq!(m.n_transitions(), 20);
        assert_eq!(m.action_names(), ["0"]);
        assert_eq!(m.aps(), ["done", "five", "four", "one", "six", "three", "two"]);
        assert_eq!(m.initial().collect::<Vec<_>>(), vec![0]);
        assert_eq!(m.state_name(0), "s=0,d=0");
        assert_eq!(m.state_name(7), "s=7,d=1");
        let one: Vec<&str> = m.label_names(7).collect();
        assert_eq!(one, ["done", "one"]);
        assert_eq!(row(&m, "s=3,d=0", "0"), [("s=1,d=0".into(), 0.5), ("s=7,d=1".into(), 0.5)]);
        assert_eq!(row(&m, "s=7,d=1", "0"), [("s=7,d=1".into(), 1.0)]);
    }
}

#[test]
fn maze_mdp_names_actions_by_label_and_unlabelled_choices_by_index() {
    for m in [drn_mdp("maze.drn"), prism_mdp("maze")] {
        assert_eq!(m.n_states(), 15);
        assert_eq!(m.n_rows(), 54);
        assert_eq!(m.aps(), ["goal"]);
        assert_eq!(m.initial().collect::<Vec<_>>(), vec![0]);
        assert_eq!(m.state_name(0), "s=-1");
        // The initial choice is unlabelled: named by its index.
        let r = m.rows(0);
        assert_eq!(r.len(), 1);
        assert_eq!(m.action_names()[m.row_action(r.start).idx()], "0");
        assert_eq!(m.transitions(r.start).0.len(), 13);
        assert_eq!(row(&m, "s=0", "south"), [("s=5".into(), 1.0)]);
        assert_eq!(row(&m, "s=13", "done"), [("s=13".into(), 1.0)]);
        assert!(m.has_label(m.state_index()["s=13"].idx(), "goal"));
    }
}

#[test]
fn slipgrid_rows_carry_the_slip_probability() {
    for m in [drn_mdp("slipgrid.drn"), prism_mdp("slipgrid")] {
        assert_eq!((m.n_states(), m.n_rows()), (16, 48));
        assert_eq!(m.aps(), ["goal", "pickup", "target"]);
        let r = row(&m, "x=1,y=1", "south");
        assert_eq!(r.len(), 2);
        assert!((r[0].1 - 0.4).abs() < 1e-12 && (r[1].1 - 0.6).abs() < 1e-12, "{r:?}");
    }
}

#[test]
fn init_is_kept_as_a_proposition_only_when_asked() {
    let m = drn::load_drn(&fixture("die.drn")).unwrap();
    let kept = m.to_mdp(&ImportOptions { keep_init: true, ..Default::default() }).unwrap();
    assert!(kept.aps().contains(&"init".to_string()));
    assert!(kept.has_label(0, "init"));
    assert!(!drn_mdp("die.drn").aps().contains(&"init".to_string()));
}

#[test]
fn the_drn_writer_output_reads_back_as_the_induced_chain() {
    // Our own DRN writer (mdp::drn) on the product of the chain fixture, read back.
    let base = mdp::general::load_mdp_file(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/small/chain.ron"),
    )
    .unwrap();
    let product = Product::build(&base, "F b", &ltl::BuildOptions::default()).unwrap();
    let pi = mdp::drn::uniform_policy(&product);
    let text = mdp::drn::to_drn(&product, &pi).unwrap();
    let m = drn::parse_drn(&text, Path::new("chain.drn")).unwrap();
    let back = m.to_mdp(&ImportOptions::default()).unwrap();
    let pm = product.mdp();
    assert_eq!(back.n_states(), pm.n_states());
    assert_eq!(back.initial().collect::<Vec<_>>(), pm.initial().collect::<Vec<_>>());
    for s in 0..pm.n_states() {
        assert_eq!(back.has_label(s, "accept"), product.is_accepting(s));
        // P_π(s, ·) from the product against the single row read back.
        let mut expect = vec![0.0; pm.n_states()];
        if pm.rows(s).is_empty() {
            expect[s] = 1.0;
        }
        for r in pm.rows(s) {
            let (t, p) = pm.transitions(r);
            for (&t, &p) in t.iter().zip(p) {
                expect[t as usize] += pi[r] * p;
            }
        }
        let r = back.rows(s).start;
        let (t, p) = back.transitions(r);
        let mut got = vec![0.0; pm.n_states()];
        for (&t, &p) in t.iter().zip(p) {
            got[t as usize] += p;
        }
        for (g, e) in got.iter().zip(&expect) {
            assert!((g - e).abs() < 1e-12, "state {s}: {got:?} vs {expect:?}");
        }
    }
}

const DRN_HEAD: &str =
    "@type: MDP\n@parameters\n\n@reward_models\n\n@nr_states\n2\n@nr_choices\n2\n@model\n";

/// Malformed DRN inputs: (what, text, expected line, message fragment).
const BAD_DRN: &[(&str, &str, usize, &str)] = &[
    (
        "probability above 1",
        "state 0 init\n\taction a\n\t\t1 : 1.5\nstate 1\n\taction a\n\t\t1 : 1\n",
        13,
        "is not in [0, 1]",
    ),
    (
        "negative probability",
        "state 0 init\n\taction a\n\t\t1 : -0.5\nstate 1\n\taction a\n\t\t1 : 1\n",
        13,
        "is not in [0, 1]",
    ),
    (
        "row summing to 1.2",
        "state 0 init\n\taction a\n\t\t1 : 0.6\n\t\t0 : 0.6\nstate 1\n\taction a\n\t\t1 : 1\n",
        12,
        "sum to 1.2",
    ),
    (
        "row summing to 0.9",
        "state 0 init\n\taction a\n\t\t1 : 0.9\nstate 1\n\taction a\n\t\t1 : 1\n",
        12,
        "not 1",
    ),
    (
        "target out of range",
        "state 0 init\n\taction a\n\t\t7 : 1\nstate 1\n\taction a\n\t\t1 : 1\n",
        13,
        "target 7 is out of range",
    ),
    (
        "bad state id",
        "state 0 init\n\taction a\n\t\t1 : 1\nstate 5\n\taction a\n\t\t1 : 1\n",
        14,
        "state id `5` where 1 was expected",
    ),
    ("truncated file", "state 0 init\n\taction a\n\t\t1 : 1\n", 13, "truncated"),
    (
        "transition outside an action",
        "state 0 init\n\t\t1 : 1\nstate 1\n\taction a\n\t\t1 : 1\n",
        12,
        "outside an action",
    ),
    ("garbage line", "state 0 init\n\taction a\n\t\t1 : 1\nhello\n", 14, "unexpected line `hello`"),
    (
        "not a number",
        "state 0 init\n\taction a\n\t\t1 : x\nstate 1\n\taction a\n\t\t1 : 1\n",
        13,
        "`x` is not a number",
    ),
];

#[test]
fn malformed_drn_inputs_name_the_line_and_the_fix() {
    for (what, body, line, fragment) in BAD_DRN {
        let text = format!("{DRN_HEAD}{body}");
        let r = drn::parse_drn(&text, Path::new("m.drn"))
            .and_then(|m| m.to_mdp(&ImportOptions::default()));
        let msg = match r {
            Ok(_) => panic!("{what}: accepted"),
            Err(e) => e.to_string(),
        };
        assert!(msg.starts_with(&format!("m.drn:{line}: ")), "{what}: {msg}");
        assert!(msg.contains(fragment), "{what}: {msg}");
    }
}

/// Malformed DRN headers: (what, text, expected line, message fragment).
const BAD_DRN_HEADER: &[(&str, &str, usize, &str)] = &[
    ("unsupported type", "@type: CTMC\n@model\n", 1, "model type `CTMC` is not supported"),
    (
        "a count beyond any integer",
        "@type: MDP\n@nr_states\n99999999999999999999\n",
        3,
        "`99999999999999999999` is too large a count for an integer; @nr_states takes a count",
    ),
    (
        "unknown section",
        "@type: MDP\n@observations\n",
        2,
        "section `@observations` is not supported",
    ),
    (
        "placeholders",
        "@type: MDP\n@placeholders\n$0 : 1\n",
        2,
        "section `@placeholders` is not supported",
    ),
    ("parameters", "@type: MDP\n@parameters\np q\n", 3, "parametric models are not supported"),
    ("no @model", "@type: MDP\n@nr_states\n2\n", 3, "ends before @model"),
    (
        "choices miscounted",
        "@type: DTMC\n@nr_states\n1\n@nr_choices\n3\n@model\nstate 0\n\taction 0\n\t\t0 : 1\n",
        4,
        "@nr_choices declares 3",
    ),
    (
        "state without choices",
        "@type: MDP\n@nr_states\n2\n@model\nstate 0 init\nstate 1\n\taction a\n\t\t1 : 1\n",
        5,
        "has no choices",
    ),
    (
        "two actions in a DTMC",
        "@type: DTMC\n@nr_states\n1\n@model\nstate 0\n\taction 0\n\t\t0 : 1\n\taction 1\n\t\t0 : 1\n",
        8,
        "a DTMC has one choice",
    ),
];

#[test]
fn malformed_drn_headers_name_the_line_and_the_fix() {
    for (what, text, line, fragment) in BAD_DRN_HEADER {
        let r = drn::parse_drn(text, Path::new("m.drn"))
            .and_then(|m| m.to_mdp(&ImportOptions::default()));
        let msg = match r {
            Ok(_) => panic!("{what}: accepted"),
            Err(e) => e.to_string(),
        };
        assert!(msg.starts_with(&format!("m.drn:{line}: ")), "{what}: {msg}");
        assert!(msg.contains(fragment), "{what}: {msg}");
    }
}

const LAB: &str = "0=\"init\" 1=\"goal\"\n0: 0\n1: 1\n";

/// Malformed PRISM inputs: (what, .tra text, .lab text, file, line, message fragment).
const BAD_PRISM: &[(&str, &str, &str, &str, usize, &str)] = &[
    ("probability above 1", "2 2 2\n0 0 1 1.5 a\n1 0 1 1 a\n", LAB, "m.tra", 2, "is not in [0, 1]"),
    (
        "row summing to 1.2",
        "2 2 3\n0 0 1 0.6 a\n0 0 0 0.6 a\n1 0 1 1\n",
        LAB,
        "m.tra",
        2,
        "sum to 1.2",
    ),
    ("bad source id", "2 2 2\n9 0 1 1\n1 0 1 1\n", LAB, "m.tra", 2, "source 9 is out of range"),
    ("bad target id", "2 1 1\n0 1\n", LAB, "m.tra", 2, "is not a transition"),
    ("truncated .tra", "2 2 3\n0 0 1 1 a\n1 0 1 1\n", LAB, "m.tra", 3, "it is truncated"),
    ("choice gap", "2 2 2\n0 1 1 1 a\n1 0 1 1\n", LAB, "m.tra", 2, "no choice 0"),
    ("state without choices", "2 1 1\n0 0 1 1 a\n", LAB, "m.lab", 3, "has no choices"),
    (
        "undeclared label",
        "2 2 2\n0 0 1 1 a\n1 0 1 1\n",
        "0=\"init\"\n0: 0\n1: 4\n",
        "m.lab",
        3,
        "label index `4` is not declared",
    ),
    (
        "bad label declaration",
        "2 2 2\n0 0 1 1 a\n1 0 1 1\n",
        "0=init\n",
        "m.lab",
        1,
        "is not a label declaration",
    ),
    ("bad header", "2 x 2\n", LAB, "m.tra", 1, "is not `states [choices] transitions`"),
    ("no states", "0 0 0\n", LAB, "m.tra", 1, "`0 0 0` declares no states"),
    (
        "a label index declared twice",
        "2 2 2\n0 0 1 1 a\n1 0 1 1\n",
        "0=\"init\" 1=\"a\" 1=\"b\"\n0: 0\n1: 1\n",
        "m.lab",
        1,
        "label index 1 is declared twice (`1=\"a\"` and `1=\"b\"`)",
    ),
    (
        "a state listed twice",
        "2 2 2\n0 0 1 1 a\n1 0 1 1\n",
        "0=\"init\" 1=\"goal\"\n0: 0\n1: 1\n0: 1\n",
        "m.lab",
        4,
        "state 0 is listed twice (first on line 2)",
    ),
];

#[test]
fn malformed_prism_inputs_name_the_file_line_and_fix() {
    for (what, tra, lab, file, line, fragment) in BAD_PRISM {
        let r = prism::parse_prism((tra, Path::new("m.tra")), (lab, Path::new("m.lab")), None)
            .and_then(|m| m.to_mdp(&ImportOptions::default()));
        let msg = match r {
            Ok(_) => panic!("{what}: accepted"),
            Err(e) => e.to_string(),
        };
        assert!(msg.starts_with(&format!("{file}:{line}: ")), "{what}: {msg}");
        assert!(msg.contains(fragment), "{what}: {msg}");
    }
}

#[test]
fn terminal_states_may_only_loop_on_themselves() {
    let m = drn::load_drn(&fixture("maze.drn")).unwrap();
    let goal = |l: &[String]| l.iter().any(|l| l == "goal");
    let ok = m
        .to_mdp(&ImportOptions {
            terminal: Some(&goal),
            terminal_source: "goal".into(),
            ..Default::default()
        })
        .unwrap();
    let s13 = ok.state_index()["s=13"].idx();
    assert!(ok.is_terminal(s13));
    assert_eq!(ok.n_rows(), 53);
    // Making a state terminal whose actions leave it is an error naming the action's line.
    let bad = |l: &[String]| l.iter().any(|l| l == "init");
    let msg = m
        .to_mdp(&ImportOptions {
            terminal: Some(&bad),
            terminal_source: "x".into(),
            ..Default::default()
        })
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("maze.drn:16: ")
            && msg.contains("is terminal (x) but its action `0` leaves it"),
        "{msg}"
    );
}
