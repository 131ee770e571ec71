//! Exported guards: out of every state, the guards (read back with the crate's parser as
//! propositional formulas) are disjoint, cover every valuation and agree with δ; the HOA,
//! DOT and JSON texts carry the automaton.

use ltl::{BuildOptions, Dfa, DfaState, Letter, parse};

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
