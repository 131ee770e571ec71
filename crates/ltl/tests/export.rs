//! Exported guards: out of every state, the guards (read back with the crate's parser as
//! propositional formulas) are disjoint, cover every valuation and agree with δ; the HOA,
//! DOT and JSON texts carry the automaton. The guards read from a built automaton's
//! decision diagrams are byte for byte those of ISOP on its dense table (the same
//! automaton handed to `Dfa::from_parts`, whose table is kept and exported by truth
//! table); streamed exports are the texts; the export budget counts edges and literals.

mod common;

use ltl::{BuildOptions, Dfa, DfaState, ExportFormat, Letter, LtlError, parse};
use proptest::prelude::*;

fn build(f: &str, opts: &BuildOptions) -> Dfa {
    Dfa::build(f, opts).unwrap_or_else(|e| panic!("{}", e.render(f)))
}

const FORMULAS: &[&str] = &[
    "(r | y) | ((!r U y) & (!y U g1) & (!y U g2))",
    "F a & F b & F c",
    "X X X p",
    "a U (b & X c)",
    "\"x y\" U \"U\"",
    "true",
    "false",
    "(a xor b) U (c & !d)",
];

/// The letters the DFA is defined on.
fn letters(dfa: &Dfa) -> Vec<Letter> {
    match dfa.restricted_letters() {
        Some(ls) => ls.to_vec(),
        None => (0..1u64 << dfa.aps().len()).map(Letter).collect(),
    }
}

fn holds(guard: &str, dfa: &Dfa, l: Letter) -> bool {
    let g = parse(guard).unwrap_or_else(|e| panic!("guard {guard}: {e}"));
    let aps = dfa.aps();
    g.eval_propositional(&|p| aps.iter().position(|a| a == p).is_some_and(|i| l.contains(i)))
        .unwrap_or_else(|| panic!("guard {guard} is temporal"))
}

fn check_edges(dfa: &Dfa, edges: &[(DfaState, DfaState, String)]) {
    for q in 0..dfa.n_states() {
        let q = DfaState(q as u32);
        let out: Vec<_> = edges.iter().filter(|e| e.0 == q).collect();
        for l in letters(dfa) {
            let hits: Vec<_> = out.iter().filter(|e| holds(&e.2, dfa, l)).collect();
            assert_eq!(hits.len(), 1, "state {} letter {:?}: {:?}", q.0, l, out);
            assert_eq!(Some(hits[0].1), dfa.delta(q, l));
        }
    }
}

#[test]
fn edge_guards_are_disjoint_complete_and_agree_with_delta() {
    for f in FORMULAS {
        let dfa = build(f, &BuildOptions::default());
        check_edges(&dfa, &dfa.edges());
    }
}

#[test]
fn json_guards_are_disjoint_complete_and_agree_with_delta() {
    for f in FORMULAS {
        let dfa = build(f, &BuildOptions::default());
        let j = dfa.to_json();
        assert_eq!(j["states"], dfa.n_states());
        assert_eq!(j["initial"], 0);
        assert_eq!(j["aps"].as_array().unwrap().len(), dfa.aps().len());
        let accepting: Vec<u64> =
            j["accepting"].as_array().unwrap().iter().map(|v| v.as_u64().unwrap()).collect();
        assert_eq!(
            accepting,
            (0..dfa.n_states() as u64)
                .filter(|&q| dfa.is_accepting(DfaState(q as u32)))
                .collect::<Vec<_>>()
        );
        let rejecting: Vec<u64> =
            j["rejecting"].as_array().unwrap().iter().map(|v| v.as_u64().unwrap()).collect();
        assert_eq!(rejecting, dfa.trap().map(|t| t.0 as u64).into_iter().collect::<Vec<_>>());
        let edges: Vec<(DfaState, DfaState, String)> = j["edges"]
            .as_array()
            .unwrap()
            .iter()
            .map(|e| {
                (
                    DfaState(e["from"].as_u64().unwrap() as u32),
                    DfaState(e["to"].as_u64().unwrap() as u32),
                    e["guard"].as_str().unwrap().to_string(),
                )
            })
            .collect();
        check_edges(&dfa, &edges);
    }
}

/// Reads the edges of a HOA body back, turning AP indices into quoted names.
fn hoa_edges(dfa: &Dfa, hoa: &str) -> Vec<(DfaState, DfaState, String)> {
    let mut out = Vec::new();
    let mut q = 0;
    for line in hoa.lines() {
        if let Some(rest) = line.strip_prefix("State: ") {
            q = rest.split(' ').next().unwrap().parse().unwrap();
        } else if let Some(rest) = line.strip_prefix('[') {
            let (label, to) = rest.split_once("] ").unwrap();
            let mut guard = String::new();
            let mut num = String::new();
            for c in label.chars().chain(std::iter::once(' ')) {
                if c.is_ascii_digit() {
                    num.push(c);
                    continue;
                }
                if !num.is_empty() {
                    guard.push_str(&format!("\"{}\"", dfa.aps()[num.parse::<usize>().unwrap()]));
                    num.clear();
                }
                match c {
                    't' => guard.push_str("true"),
                    'f' => guard.push_str("false"),
                    c => guard.push(c),
                }
            }
            out.push((DfaState(q), DfaState(to.trim().parse().unwrap()), guard));
        }
    }
    out
}

#[test]
fn hoa_has_the_header_and_exact_labels() {
    for f in FORMULAS {
        let dfa = build(f, &BuildOptions::default());
        let hoa = dfa.to_hoa();
        assert!(hoa.starts_with("HOA: v1\n"));
        assert!(hoa.contains(&format!("\nStates: {}\n", dfa.n_states())));
        assert!(hoa.contains("\nStart: 0\n"));
        assert!(hoa.contains("\nacc-name: Buchi\nAcceptance: 1 Inf(0)\n"));
        assert!(hoa.contains("deterministic complete terminal"));
        assert!(hoa.trim_end().ends_with("--END--"));
        assert_eq!(hoa.matches("\nState: ").count(), dfa.n_states());
        for q in (0..dfa.n_states()).filter(|&q| dfa.is_accepting(DfaState(q as u32))) {
            assert!(hoa.contains(&format!("{{0}}\n[t] {q}\n")), "{hoa}");
        }
        check_edges(&dfa, &hoa_edges(&dfa, &hoa));
    }
    let dfa = build("a U b", &BuildOptions::default());
    assert!(dfa.to_hoa().contains("\nAP: 2 \"a\" \"b\"\n"));
}

#[test]
fn dot_lists_every_state_and_edge() {
    let dfa = build("a U b", &BuildOptions::default());
    let dot = dfa.to_dot();
    assert!(dot.starts_with("digraph dfa {"));
    for (f, t, g) in dfa.edges() {
        assert!(dot.contains(&format!("  {} -> {} [label=\"{}\"];", f.0, t.0, g)), "{dot}");
    }
    assert!(dot.contains("doublecircle"));
    assert_eq!(dfa.edges().len(), 5);
}

#[test]
fn restricted_alphabet_exports_agree_on_the_given_letters() {
    let sets = vec![
        vec![],
        vec!["a".to_string()],
        vec!["a".to_string(), "b".to_string(), "other".to_string()],
    ];
    let opts = BuildOptions { alphabet: Some(sets), ..Default::default() };
    let dfa = build("a U (b & X c)", &opts);
    check_edges(&dfa, &dfa.edges());
    let hoa = dfa.to_hoa();
    assert!(!hoa.contains("complete"));
    check_edges(&dfa, &hoa_edges(&dfa, &hoa));
}

/// The same automaton as `dfa`, hand-built from its dense table over the full alphabet.
fn dense_copy(dfa: &Dfa) -> Dfa {
    let n = dfa.n_states();
    let m = dfa.n_letters();
    let delta: Vec<u32> = (0..n)
        .flat_map(|q| (0..m).map(move |l| (q, l)))
        .map(|(q, l)| dfa.delta_idx(DfaState(q as u32), l).0)
        .collect();
    let accepting = (0..n).map(|q| dfa.is_accepting(DfaState(q as u32))).collect();
    let names = (0..n).map(|q| dfa.state_name(DfaState(q as u32)).to_string()).collect();
    Dfa::from_parts(dfa.aps().to_vec(), None, delta, dfa.initial().0, accepting, names).unwrap()
}

/// `format` streamed through `Dfa::write_to`.
fn streamed(dfa: &Dfa, format: ExportFormat) -> String {
    let mut out = Vec::new();
    dfa.write_to(format, &mut out).unwrap();
    String::from_utf8(out).unwrap()
}

fn assert_same_exports(dfa: &Dfa, reference: &Dfa, what: &str) {
    assert_eq!(dfa.edges(), reference.edges(), "{what}: edges");
    assert_eq!(dfa.to_hoa(), reference.to_hoa(), "{what}: HOA");
    assert_eq!(dfa.to_dot(), reference.to_dot(), "{what}: DOT");
    assert_eq!(dfa.to_json(), reference.to_json(), "{what}: JSON");
    let json = serde_json::to_string_pretty(&reference.to_json()).unwrap() + "\n";
    assert_eq!(streamed(dfa, ExportFormat::Json), json, "{what}: streamed JSON");
    assert_eq!(streamed(dfa, ExportFormat::Hoa), reference.to_hoa(), "{what}: streamed HOA");
    assert_eq!(streamed(dfa, ExportFormat::Dot), reference.to_dot(), "{what}: streamed DOT");
    for format in [ExportFormat::Hoa, ExportFormat::Dot, ExportFormat::Json] {
        assert_eq!(dfa.export_size(format), reference.export_size(format), "{what}: size");
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn guards_from_the_diagrams_are_those_of_the_dense_table(
        f in (1usize..=4).prop_flat_map(common::co_safe)
    ) {
        let dfa = Dfa::from_formula(&f, &BuildOptions::default()).unwrap();
        assert_same_exports(&dfa, &dense_copy(&dfa), &f.to_string());
    }
}

#[test]
fn guards_from_the_diagrams_are_those_of_the_dense_table_on_the_fixed_formulas() {
    for f in FORMULAS
        .iter()
        .copied()
        .chain(["F p1 & F p2 & F p3 & F p4 & F p5 & F p6", "(a U b) | (c U (d & X e))"])
    {
        let dfa = build(f, &BuildOptions::default());
        assert_same_exports(&dfa, &dense_copy(&dfa), f);
    }
}

#[test]
fn streamed_exports_of_restricted_and_finite_automata_are_the_texts() {
    let sets = vec![vec![], vec!["a".to_string()], vec!["a".to_string(), "b".to_string()]];
    let restricted =
        build("a U (b & X c)", &BuildOptions { alphabet: Some(sets), ..Default::default() });
    let finite =
        Dfa::build_as("G (a -> X b)", ltl::Semantics::Finite, &BuildOptions::default()).unwrap();
    for dfa in [restricted, finite] {
        let json = serde_json::to_string_pretty(&dfa.to_json()).unwrap() + "\n";
        assert_eq!(streamed(&dfa, ExportFormat::Json), json);
        assert_eq!(streamed(&dfa, ExportFormat::Hoa), dfa.to_hoa());
        assert_eq!(streamed(&dfa, ExportFormat::Dot), dfa.to_dot());
    }
}

#[test]
fn the_export_budget_counts_edges_and_guard_literals() {
    // F p1 & … & F p10: a state with k of the propositions still to see has 2^k edges,
    // each guard a cube of those k literals: 3^10 edges, Σ C(10, k) k 2^k = 20 · 3^9
    // literals.
    let dfa = build(
        &(1..=10).map(|i| format!("F p{i}")).collect::<Vec<_>>().join(" & "),
        &BuildOptions::default(),
    );
    let (edges, literals) = (3u64.pow(10), 20 * 3u64.pow(9));
    for format in [ExportFormat::Hoa, ExportFormat::Dot, ExportFormat::Json] {
        let size = dfa.export_size(format);
        assert_eq!((size.edges, size.literals), (edges, literals), "{format:?}");
    }
    assert_eq!(
        dfa.check_export(ExportFormat::Hoa, edges + literals).unwrap().entries(),
        edges + literals
    );
    let err = dfa.check_export(ExportFormat::Json, edges + literals - 1).unwrap_err();
    let states = dfa.n_states();
    let limit = edges + literals - 1;
    assert_eq!(
        err,
        LtlError::OutputTooLarge { edges, literals, limit, measured: states, states, whole: true }
    );
    assert!(err.is_budget());
    let msg = err.to_string();
    assert!(
        msg.contains("59049 edges with 393660 guard literals, 452709 entries, more")
            && msg.contains("--max-output"),
        "{msg}"
    );
    // Far over the budget, the count stops at the first state that passes it: the initial
    // state alone has 2^10 edges, each of 10 literals (one path of the diagram each, made
    // whole).
    for limit in [5000, 1000] {
        let err = dfa.check_export(ExportFormat::Hoa, limit).unwrap_err();
        assert_eq!(
            err,
            LtlError::OutputTooLarge {
                edges: 1024,
                literals: 10 * 1024,
                limit,
                measured: 1,
                states,
                whole: false
            },
            "budget {limit}"
        );
        let msg = err.to_string();
        assert!(
            msg.contains("at least 1024 edges") && msg.contains("stopped in state 1 of 1024"),
            "{msg}"
        );
    }
    // A state whose guards are made by the general ISOP stops within its row: the
    // initial state of (F p0 | F q0) & … & (F p5 | F q5) has 64 edges, the one where j of
    // the six pairs are seen with a cover of 2^j cubes of 12 − j literals.
    let dfa = build(
        &(0..6).map(|i| format!("(F p{i} | F q{i})")).collect::<Vec<_>>().join(" & "),
        &BuildOptions::default(),
    );
    let first = dfa.check_export(ExportFormat::Hoa, 100).unwrap_err();
    let LtlError::OutputTooLarge { edges, literals, measured: 1, whole: false, .. } = first else {
        panic!("{first:?}")
    };
    assert!(edges < 64 && edges + literals > 100, "{first:?}");
}

#[test]
fn sixty_four_propositions_build_and_export_without_enumerating_letters() {
    // 2^64 letters: no table of them could exist; the diagrams have 64 nodes.
    let f = (0..64).map(|i| format!("p{i}")).collect::<Vec<_>>().join(" | ");
    let dfa = build(&f, &BuildOptions::default());
    assert_eq!(dfa.n_states(), 3);
    assert_eq!(dfa.n_letters(), usize::MAX);
    let q = dfa.delta(dfa.initial(), dfa.letter_of(["p63"])).unwrap();
    assert!(dfa.is_accepting(q));
    assert_eq!(dfa.delta(dfa.initial(), Letter(0)), dfa.trap());
    let edges = dfa.edges();
    assert_eq!(edges.len(), 4, "{edges:?}");
    let none: Vec<String> = (0..64).map(|i| format!("!p{i}")).collect();
    let mut sorted: Vec<&str> = none.iter().map(String::as_str).collect();
    sorted.sort_unstable_by_key(|l| dfa.aps().iter().position(|a| *a == l[1..]).unwrap());
    assert_eq!(edges[0].2, sorted.join(" & "), "to the trap");
    assert_eq!(edges[1].2.matches(" | ").count(), 63, "to acceptance");
    assert_eq!(dfa.export_size(ExportFormat::Hoa).literals, 128);
}
