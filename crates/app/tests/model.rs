//! The model-side commands on the real binary: `dfa` in its three formats and on bad
//! formulas, `product` (sizes of the paper's product), `gen-grid` (deterministic per seed,
//! and the task it writes loads), and `export-drn` with the uniform policy.

mod common;
use common::*;

fn json(args: &[&str]) -> serde_json::Value {
    serde_json::from_str(&stdout(args)).expect("valid JSON")
}

const PAPER_FORMULA: &str = "(r | y) | ((!r U y) & (!y U g1) & (!y U g2))";

#[test]
fn dfa_prints_json_hoa_and_dot_of_the_papers_formula() {
    let d = json(&["dfa", PAPER_FORMULA, "--format", "json"]);
    assert_eq!(d["states"], 7);
    assert_eq!(d["initial"], 0);
    assert_eq!(d["aps"], serde_json::json!(["g1", "g2", "r", "y"]));
    assert_eq!(d["accepting"].as_array().unwrap().len(), 1);
    assert_eq!(d["rejecting"].as_array().unwrap().len(), 1);
    let hoa = stdout(&["dfa", PAPER_FORMULA, "--format", "hoa"]);
    for needle in ["HOA: v1", "States: 7", "Acceptance: 1 Inf(0)", "deterministic", "--END--"] {
        assert!(hoa.contains(needle), "{needle}: {hoa}");
    }
    let dot = stdout(&["dfa", PAPER_FORMULA, "--format", "dot"]);
    assert!(dot.starts_with("digraph") && dot.trim_end().ends_with('}'), "{dot}");
}

#[test]
fn dfa_rejects_bad_and_non_co_safe_formulas_with_a_caret() {
    for (formula, needle) in
        [("a U", "expected a formula after 'U'"), ("G a", "not co-safe"), ("(a", "")]
    {
        let out = run(&["dfa", formula]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{formula}: {err}");
        assert!(err.contains(needle) && err.contains('^'), "{formula}: {err}");
        assert!(out.stdout.is_empty());
    }
}

#[test]
fn product_reports_the_papers_sizes() {
    let p = json(&["product", &paper_task(), "--format", "json"]);
    assert_eq!(p["mdp_states"], 100);
    assert_eq!(p["dfa_states"], 7);
    assert_eq!(p["initial_states"], 86);
    assert_eq!(p["product_states"], 441);
    assert_eq!(p["product_rows"], 1756);
    let per: u64 = p["per_dfa_state"]
        .as_array()
        .unwrap()
        .iter()
        .map(|q| q["product_states"].as_u64().unwrap())
        .sum();
    assert_eq!(per, 441);
    let text = stdout(&["product", &paper_task()]);
    assert!(text.contains("441"), "{text}");
}

#[test]
fn gen_grid_is_deterministic_per_seed_and_writes_a_loadable_task() {
    let dir = scratch("gen-grid");
    let a = dir.join("a.ron");
    let b = dir.join("b.ron");
    let c = dir.join("c.ron");
    for (path, seed) in [(&a, "3"), (&b, "3"), (&c, "4")] {
        stdout(&["gen-grid", "--size", "12", "--seed", seed, "--output", path.to_str().unwrap()]);
    }
    let (ta, tb, tc) = (
        std::fs::read_to_string(&a).unwrap(),
        std::fs::read_to_string(&b).unwrap(),
        std::fs::read_to_string(&c).unwrap(),
    );
    assert_eq!(ta, tb);
    assert_ne!(ta, tc);
    let p = json(&["product", a.to_str().unwrap(), "--format", "json"]);
    assert_eq!(p["mdp_states"], 144);
    assert!(p["reach_accepting_states"].as_u64().unwrap() > 0);
}

/// `gen-grid` never writes a task its loader refuses (issue 27, item 9): arguments that
/// cannot give one are refused before the work, naming the flag (exit 2, no file); every
/// task it writes, down to the smallest size and obstacle fraction, loads.
#[test]
fn gen_grid_refuses_what_its_loader_would_and_every_task_it_writes_loads() {
    let dir = scratch("gen-grid-loads");
    let out = dir.join("g.ron");
    let out = out.to_str().unwrap();
    let refused: &[(&[&str], &[&str])] = &[
        (&["--size", "2"], &["--size 2", "too small", "use N ≥ 3"]),
        (&["--size", "1"], &["--size 1", "use N ≥ 3"]),
        (&["--size", "10", "--obstacles", "0"], &["--obstacles 0", "no red cell", "at least 0.01"]),
        (&["--size", "3", "--obstacles", "0.05"], &["--obstacles 0.05", "no red cell"]),
        (&["--size", "5", "--obstacles", "1"], &["--obstacles 1", "not in [0, 1)"]),
        (&["--size", "5", "--slip", "1"], &["--slip 1", "[0, 1)"]),
    ];
    for (args, needles) in refused {
        let line = [&["gen-grid", "--output", out][..], args].concat();
        let r = run(&line);
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{line:?}: {err}");
        for n in *needles {
            assert!(err.contains(n), "{line:?}: no {n:?} in {err}");
        }
        assert!(files_in(&dir).is_empty(), "{line:?}: {:?}", files_in(&dir));
    }
    for args in [
        &["--size", "3"][..],
        &["--size", "3", "--obstacles", "0.9"],
        &["--size", "4", "--seed", "5"],
        &["--size", "10", "--obstacles", "0.01"],
        &["--size", "10", "--obstacles", "0.005", "--slip", "0.1"],
    ] {
        let line = [&["gen-grid", "--output", out][..], args].concat();
        stdout(&line);
        let loaded = run(&["product", out]);
        assert!(loaded.status.success(), "{line:?}: {}", String::from_utf8_lossy(&loaded.stderr));
        std::fs::remove_file(out).unwrap();
    }
}

#[test]
fn export_drn_of_the_uniform_policy_has_one_distribution_per_product_state() {
    let dir = scratch("drn");
    let out = dir.join("uniform.drn");
    stdout(&[
        "export-drn",
        &paper_task(),
        "--policy",
        "uniform",
        "--output",
        out.to_str().unwrap(),
    ]);
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.contains("@type: DTMC"));
    let states = text.lines().filter(|l| l.starts_with("state ")).count();
    assert_eq!(states, 441);
    assert_eq!(text.lines().filter(|l| l.starts_with("state ") && l.contains("init")).count(), 86);
    assert_eq!(text.lines().filter(|l| l.starts_with("state ") && l.contains("accept")).count(), 1);
    // No output into a directory that does not exist, and no partial file.
    let bad = dir.join("no/such/dir/x.drn");
    let r = run(&[
        "export-drn",
        &paper_task(),
        "--policy",
        "uniform",
        "--output",
        bad.to_str().unwrap(),
    ]);
    assert_eq!(r.status.code(), Some(2));
    assert!(!bad.exists());
}

#[test]
fn dfa_over_its_budget_fails_with_code_1_naming_the_option_and_prints_nothing() {
    // Over the full alphabet the construction's entries are its diagram nodes (no table
    // of 1024 states × 1024 letters is made): far more than 1,000 for F p1 & … & F p10.
    let f = (1..=10).map(|i| format!("F p{i}")).collect::<Vec<_>>().join(" & ");
    let out = run(&["dfa", &f, "--max-table-entries", "1000"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("decision-diagram nodes") && err.contains("--max-table-entries"), "{err}");
    assert!(out.stdout.is_empty());
    // Its output: 3^10 edges, a cube of the k propositions left on each edge out of a
    // state with k left, 20 · 3^9 literals; one entry short of both is refused before a
    // byte is written, to stdout or to a file.
    let dir = scratch("dfa-output-budget");
    let file = dir.join("dfa.hoa");
    for output in ["-", file.to_str().unwrap()] {
        let out =
            run(&["dfa", &f, "--max-output", "452708", "--format", "json", "--output", output]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{err}");
        assert!(err.contains("59049 edges with 393660 guard literals, 452709 entries"), "{err}");
        assert!(err.contains("max_output = 452708") && err.contains("--max-output"), "{err}");
        assert!(out.stdout.is_empty());
        assert!(!file.exists());
    }
    let out = run(&["dfa", &f, "--max-output", "452709", "--format", "hoa"]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let hoa = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(hoa.contains("States: 1024"));
    let out = run(&["dfa", &f, "--format", "hoa", "--output", file.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(out.stdout.is_empty());
    assert_eq!(std::fs::read_to_string(&file).unwrap(), hoa, "the file is what stdout gets");
}

#[test]
fn dfa_writes_factored_guards_where_sums_of_products_pass_the_budget() {
    // (F p0a | F p0b) & … & (F p5a | F p5b): the covers have 24 576 literals (the count
    // stops in the second state), the factored guards 5 832 (24 · 3^5) over 729 edges.
    let f = (0..6).map(|i| format!("(F p{i}a | F p{i}b)")).collect::<Vec<_>>().join(" & ");
    let budget = (729 + 5832).to_string();
    let out = run(&["dfa", &f, "--format", "hoa", "--max-output", &budget]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("output has at least") && err.contains("--guards factored"), "{err}");
    let args = ["dfa", &f, "--guards", "factored", "--max-output", &budget];
    let hoa = stdout(&[&args[..], &["--format", "hoa"]].concat());
    assert!(hoa.contains("States: 64\n"), "{hoa}");
    let all = (0..6).map(|i| format!("({} | {})", 2 * i, 2 * i + 1)).collect::<Vec<_>>();
    assert!(hoa.contains(&format!("\n[{}] 63\n", all.join("&"))), "{hoa}");
    let json: serde_json::Value =
        serde_json::from_str(&stdout(&[&args[..], &["--format", "json"]].concat())).unwrap();
    assert_eq!(json["guards"], "factored");
    assert_eq!(json["edges"].as_array().unwrap().len(), 729);
    let shorter = (729 + 5831).to_string();
    let out = run(&["dfa", &f, "--guards", "factored", "--max-output", &shorter]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("5832 guard literals") && !err.contains("--guards"), "{err}");
    let out = run(&["dfa", "a", "--guards", "bdd"]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn dfa_points_at_propositions_that_read_like_operators() {
    let help = stdout(&["dfa", "--help"]);
    assert!(help.contains("`GF a` and `Fa` are read as propositions"), "{help}");
    let out = run(&["dfa", "Fa & GFa & a"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
    assert!(err.contains("note: `Fa` is one proposition; for the operator write `F a`"), "{err}");
    assert!(err.contains("note: `GFa` is one proposition; for the operators write `G F a`"));
    // No note when the rest is not a proposition of the formula.
    let out = run(&["dfa", "Foo & a"]);
    assert!(!String::from_utf8_lossy(&out.stderr).contains("note:"));
}
