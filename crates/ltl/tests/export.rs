//! Exported guards: out of every state, the guards (read back with the crate's parser as
//! propositional formulas) are disjoint, cover every valuation and agree with δ; the HOA,
//! DOT and JSON texts carry the automaton. The guards read from a built automaton's
//! decision diagrams are byte for byte those of ISOP on its dense table (the same
//! automaton handed to `Dfa::from_parts`, whose table is kept and exported by truth
//! table); streamed exports are the texts; the export budget counts edges and literals.

mod common;

use ltl::{BuildOptions, Dfa, DfaState, ExportFormat, GuardForm, Letter, LtlError, parse};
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
        check_edges(&dfa, &json_edges(&j));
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
    streamed_as(dfa, format, GuardForm::Sop)
}

/// `format` with guards in `form`, streamed through `Dfa::write_to_as`.
fn streamed_as(dfa: &Dfa, format: ExportFormat, form: GuardForm) -> String {
    let mut out = Vec::new();
    dfa.write_to_as(format, form, &mut out).unwrap();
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
    // Factored guards test the APs in the formula's order of appearance where the
    // automaton was built from one, and in the AP order where it was handed its table:
    // both are the functions of δ.
    check_factored(dfa, what);
    check_factored(reference, what);
}

#[test]
fn factored_guards_from_the_diagrams_are_those_of_the_dense_table_in_the_same_order() {
    // The APs appear in name order, the AP order that a hand-built automaton's factored
    // guards use: each guard is then the same BDD made from the diagrams or from the
    // table, and the same expression.
    for f in ["(a U b) | F c", "(a | F b) & (X c | F d)", "F (a & X (b | X c))", "(a & !b) U b"] {
        let dfa = build(f, &BuildOptions::default());
        let dense = dense_copy(&dfa);
        let form = GuardForm::Factored;
        for format in [ExportFormat::Hoa, ExportFormat::Dot, ExportFormat::Json] {
            let (a, b) = (streamed_as(&dfa, format, form), streamed_as(&dense, format, form));
            assert_eq!(a, b, "{f} {format:?}");
        }
        assert_eq!(dfa.edges_as(form), dense.edges_as(form), "{f}");
    }
    // In the formula's order of appearance (pairs together) they differ from the AP
    // order's (all `p`s before all `q`s), and are shorter.
    let f = "(F p0 | F q0) & (F p1 | F q1) & (F p2 | F q2) & (F p3 | F q3)";
    let dfa = build(f, &BuildOptions::default());
    let form = GuardForm::Factored;
    let (ours, table) = (
        dfa.export_size_as(ExportFormat::Hoa, form),
        dense_copy(&dfa).export_size_as(ExportFormat::Hoa, form),
    );
    assert_eq!(ours.edges, table.edges);
    assert!(ours.literals < table.literals, "{ours:?} against {table:?}");
}

/// The edges of a JSON export: (from, to, guard).
fn json_edges(j: &serde_json::Value) -> Vec<(DfaState, DfaState, String)> {
    j["edges"]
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
        .collect()
}

/// Factored guards in every format are disjoint, complete and agree with δ; JSON says
/// its form; guards that are single cubes are the covers' own text.
fn check_factored(dfa: &Dfa, what: &str) {
    let form = GuardForm::Factored;
    let edges = dfa.edges_as(form);
    check_edges(dfa, &edges);
    for ((f, t, g), (f2, t2, c)) in edges.iter().zip(dfa.edges()) {
        assert_eq!((f, t), (&f2, &t2), "{what}: the same edges in the same order");
        if !c.contains('|') {
            assert_eq!(g, &c, "{what}: a cube is written as its cover");
        }
    }
    check_edges(dfa, &hoa_edges(dfa, &streamed_as(dfa, ExportFormat::Hoa, form)));
    let j: serde_json::Value =
        serde_json::from_str(&streamed_as(dfa, ExportFormat::Json, form)).unwrap();
    assert_eq!(j["guards"], "factored", "{what}");
    assert_eq!(j["states"], dfa.n_states());
    assert_eq!(json_edges(&j), edges, "{what}: JSON");
    let dot = streamed_as(dfa, ExportFormat::Dot, form);
    for (f, t, g) in &edges {
        let line = format!("  {} -> {} [label=\"{}\"];", f.0, t.0, g.replace('"', "\\\""));
        assert!(dot.contains(&line), "{what}: {line} in {dot}");
    }
    let size = dfa.export_size_as(ExportFormat::Hoa, form);
    assert_eq!(size.edges as usize, edges.len(), "{what}");
}

#[test]
fn factored_guards_are_disjoint_complete_and_agree_with_delta() {
    let pairs = |n: usize, name: &dyn Fn(usize, char) -> String| -> String {
        (0..n)
            .map(|i| format!("(F {} | F {})", name(i, 'a'), name(i, 'b')))
            .collect::<Vec<_>>()
            .join(" & ")
    };
    let adjacent = pairs(3, &|i, c| format!("p{i}{c}"));
    let apart = pairs(3, &|i, c| format!("{c}{i}"));
    for f in
        FORMULAS.iter().copied().chain([adjacent.as_str(), apart.as_str(), "F (a xor b xor c)"])
    {
        check_factored(&build(f, &BuildOptions::default()), f);
        let finite = Dfa::build_as(f, ltl::Semantics::Finite, &BuildOptions::default()).unwrap();
        check_factored(&finite, f);
    }
    let sets = vec![vec![], vec!["a".to_string()], vec!["a".to_string(), "b".to_string()]];
    let restricted =
        build("a U (b & X c)", &BuildOptions { alphabet: Some(sets), ..Default::default() });
    check_factored(&restricted, "restricted");
}

#[test]
fn factored_guards_keep_the_ap_order_where_the_order_of_appearance_is_worse() {
    // A multiplexer whose data bits appear before its selects: in the order of appearance
    // a state's diagram tests 2^k − 1 data bits before the k selects and needs about
    // 2^(2^k) nodes; in the AP order (`s…` after `a…`, so the selects first) it is small.
    // The conversion gives up and the guards are the AP order's.
    let mux = |k: usize| -> String {
        let clause = |i: usize| {
            let sel: Vec<String> = (0..k)
                .map(|j| if i >> j & 1 == 1 { format!("s{j}") } else { format!("!s{j}") })
                .collect();
            format!("(a{i:02} & {})", sel.join(" & "))
        };
        format!("F({})", (0..1 << k).map(clause).collect::<Vec<_>>().join(" | "))
    };
    let dfa = build(&mux(3), &BuildOptions::default());
    check_factored(&dfa, "3-select multiplexer");
    for k in [3, 5] {
        let dfa = build(&mux(k), &BuildOptions::default());
        let sop = dfa.export_size(ExportFormat::Hoa);
        let factored = dfa.export_size_as(ExportFormat::Hoa, GuardForm::Factored);
        assert!(factored.literals <= 2 * sop.literals, "k = {k}: {factored:?} against {sop:?}");
    }
}

#[test]
fn a_factored_export_over_its_budget_is_whole_only_where_it_was_counted_whole() {
    // The count may stop within a factored guard, the last one included: the figures are
    // then a lower bound (`whole: false`), else the export's own.
    for f in ["G F ((a | b) & (c | d))", "(F p0 | F q0) & (F p1 | F q1) & (F p2 | F q2)"] {
        let dfa = Dfa::build_as(f, ltl::Semantics::Finite, &BuildOptions::default()).unwrap();
        let size = dfa.export_size_as(ExportFormat::Hoa, GuardForm::Factored);
        for limit in 1..size.entries() {
            let err = dfa.check_export_as(ExportFormat::Hoa, GuardForm::Factored, limit);
            let Err(LtlError::OutputTooLarge { edges, literals, whole, .. }) = err else {
                panic!("{f}, budget {limit}: {err:?}")
            };
            assert!(edges + literals > limit, "{f}, budget {limit}");
            if whole {
                assert_eq!((edges, literals), (size.edges, size.literals), "{f}, budget {limit}");
            } else {
                assert!(edges + literals <= size.entries(), "{f}, budget {limit}");
            }
        }
    }
}

#[test]
fn factored_guards_of_independent_pairs_are_linear_where_covers_are_exponential() {
    // (F p0a | F p0b) & … & (F p5a | F p5b), each pair's APs adjacent in the AP order:
    // from a state with k pairs unseen, 2^k edges, each guard a conjunction of k
    // factors of 2 literals ((pia | pib) or !pia & !pib): Σ C(6, k) 2^k 2k = 24 · 3^5
    // literals. A sum of products needs 2^j cubes for an edge that sees j pairs.
    let n = 6;
    let f = (0..n).map(|i| format!("(F p{i}a | F p{i}b)")).collect::<Vec<_>>().join(" & ");
    let dfa = build(&f, &BuildOptions::default());
    let size = dfa.export_size_as(ExportFormat::Hoa, GuardForm::Factored);
    assert_eq!((size.edges, size.literals), (3u64.pow(6), 24 * 3u64.pow(5)));
    // So with each pair's APs apart in the AP order (all `p`s before all `q`s), the
    // order of appearance putting them together again, and with more pairs.
    for n in [6, 9] {
        let apart = (0..n).map(|i| format!("(F p{i} | F q{i})")).collect::<Vec<_>>().join(" & ");
        let dfa = build(&apart, &BuildOptions::default());
        let size = dfa.export_size_as(ExportFormat::Hoa, GuardForm::Factored);
        let lits = 4 * n as u64 * 3u64.pow(n - 1);
        assert_eq!((size.edges, size.literals), (3u64.pow(n), lits), "{n} pairs apart");
    }
    // The covers: an edge seeing j of k unseen pairs has 2^j cubes of 2k − j literals
    // (one AP of each pair seen, both negated of each other pair).
    let c = |n: u64, k: u64| (1..=k).fold(1, |a, i| a * (n + 1 - i) / i);
    let sop: u64 = (0..=n as u64)
        .map(|k| c(n as u64, k) * (0..=k).map(|j| c(k, j) * (1 << j) * (2 * k - j)).sum::<u64>())
        .sum();
    assert_eq!(dfa.export_size(ExportFormat::Hoa).literals, sop);
    assert_eq!(sop, 24576);
    let all_seen = (0..n).map(|i| format!("(p{i}a | p{i}b)")).collect::<Vec<_>>().join(" & ");
    assert!(dfa.edges_as(GuardForm::Factored).iter().any(|e| e.2 == all_seen), "{all_seen}");
    // Its budget error names the flag that raises it, and not the form it already is;
    // the count stops within the first state's row.
    let err = dfa.check_export_as(ExportFormat::Hoa, GuardForm::Factored, 100).unwrap_err();
    let LtlError::OutputTooLarge { edges, literals, measured: 1, whole: false, form, .. } = err
    else {
        panic!("{err:?}")
    };
    assert_eq!(form, GuardForm::Factored);
    assert!(edges < 64 && edges + literals > 100, "{err:?}");
    let msg = err.to_string();
    assert!(msg.contains("--max-output") && !msg.contains("--guards"), "{msg}");
    for limit in [size.entries() - 1, size.entries() / 2, 1] {
        let err = dfa.check_export_as(ExportFormat::Json, GuardForm::Factored, limit);
        assert!(err.is_err(), "budget {limit}");
    }
    let fits = dfa.check_export_as(ExportFormat::Json, GuardForm::Factored, size.entries());
    assert_eq!(fits, Ok(size));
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
        LtlError::OutputTooLarge {
            edges,
            literals,
            limit,
            measured: states,
            states,
            whole: true,
            form: GuardForm::Sop
        }
    );
    assert!(err.is_budget());
    let msg = err.to_string();
    assert!(
        msg.contains("59049 edges with 393660 guard literals, 452709 entries, more")
            && msg.contains("--max-output")
            && msg.contains("--guards factored"),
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
                whole: false,
                form: GuardForm::Sop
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
