//! Known sizes of complete minimal DFAs, and the trap and naming conventions.

use ltl::{BuildOptions, Dfa};

fn n_states(formula: &str) -> usize {
    match Dfa::build(formula, &BuildOptions::default()) {
        Ok(d) => d.n_states(),
        Err(e) => panic!("{formula}: {}", e.render(formula)),
    }
}

fn conj_of_eventualities(n: usize) -> String {
    (1..=n).map(|i| format!("F p{i}")).collect::<Vec<_>>().join(" & ")
}

fn nested_eventualities(n: usize) -> String {
    let mut f = format!("p{n}");
    for i in (1..n).rev() {
        f = format!("p{i} & F({f})");
    }
    format!("F({f})")
}

#[test]
fn conjunction_of_n_eventualities_has_2_to_the_n_states() {
    for n in 1..=8 {
        assert_eq!(n_states(&conj_of_eventualities(n)), 1 << n, "n = {n}");
    }
}

#[test]
fn nested_eventualities_have_n_plus_one_states() {
    for n in 1..=8 {
        assert_eq!(n_states(&nested_eventualities(n)), n + 1, "n = {n}");
    }
}

#[test]
fn small_formulas_have_known_sizes() {
    let cases = [
        ("X X X p", 6),
        ("(r | y) | ((!r U y) & (!y U g1) & (!y U g2))", 7),
        ("true", 1),
        ("false", 1),
        ("a", 3),
        ("F a", 2),
        ("a U b", 3),
        ("X a", 4),
        ("a | !a", 1),
        ("G true & F a", 2),
        ("F a | F !a", 1),
        ("X a | X !a", 1),
        ("b M a", 3),
        ("F G true", 1),
    ];
    for (f, n) in cases {
        assert_eq!(n_states(f), n, "{f}");
    }
}

#[test]
fn trap_is_the_only_state_that_cannot_accept() {
    for f in ["X X X p", "a U b", "(r | y) | ((!r U y) & (!y U g1) & (!y U g2))", "false"] {
        let dfa = Dfa::build(f, &BuildOptions::default()).unwrap();
        let dead: Vec<usize> = (0..dfa.n_states())
            .filter(|&q| dfa.distance_to_accepting(ltl::DfaState(q as u32)).is_none())
            .collect();
        assert_eq!(dead.len(), 1, "{f}");
        assert_eq!(dfa.trap().map(|t| t.idx()), Some(dead[0]), "{f}");
        assert_eq!(dfa.state_name(dfa.trap().unwrap()), "false");
    }
    let dfa = Dfa::build("F a", &BuildOptions::default()).unwrap();
    assert_eq!(dfa.trap(), None);
}

#[test]
fn distances_count_letters_to_acceptance() {
    let dfa = Dfa::build("X X X p", &BuildOptions::default()).unwrap();
    assert_eq!(dfa.distance_to_accepting(dfa.initial()), Some(4));
    let dfa = Dfa::build("F p1 & F p2 & F p3", &BuildOptions::default()).unwrap();
    assert_eq!(dfa.distance_to_accepting(dfa.initial()), Some(1));
}

#[test]
fn states_are_numbered_breadth_first_from_the_initial_state() {
    let dfa = Dfa::build("X X X p", &BuildOptions::default()).unwrap();
    assert_eq!(dfa.initial().idx(), 0);
    // 0 -(any)-> 1 -(any)-> 2 -(any)-> 3 -(p)-> accepting, -(!p)-> trap
    assert_eq!(dfa.delta_idx(dfa.initial(), 0).idx(), 1);
    assert_eq!(dfa.delta_idx(ltl::DfaState(1), 1).idx(), 2);
    assert_eq!(dfa.state_name(ltl::DfaState(3)), "p");
    assert_eq!(dfa.delta_idx(ltl::DfaState(3), 0).idx(), 4);
    assert!(dfa.is_trap(ltl::DfaState(4)));
    assert!(dfa.is_accepting(ltl::DfaState(5)));
}
