//! Property tests of the product on random grid worlds: T̄ copies T with the DFA run
//! alongside, terminal states are exactly the accepting and base-terminal ones, and
//! Reach(S̄_F) is the least fixed point of "accepting or some successor reaches".

use mdp::generator::paper_legend;
use mdp::{Grid, Product};
use proptest::prelude::*;

const FORMULAS: [&str; 4] = [
    "(r | y) | ((!r U y) & (!y U g1) & (!y U g2))",
    "F g1 & F g2",
    "!r U (g1 & F y)",
    "(!y U g2) & F y",
];

fn grid_strategy() -> impl Strategy<Value = (Vec<String>, f64, usize)> {
    (2usize..6, 2usize..6).prop_flat_map(|(rows, cols)| {
        let cell = prop::sample::select(vec!['.', '.', '.', 'R', 'Y', '1', '2', 'B']);
        (
            prop::collection::vec(prop::collection::vec(cell, cols), rows)
                .prop_map(|rs| rs.into_iter().map(|r| r.into_iter().collect()).collect()),
            prop::sample::select(vec![0.0, 0.2]),
            0usize..FORMULAS.len(),
        )
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn product_copies_t_and_runs_the_dfa((rows, slip, f) in grid_strategy()) {
        let grid = Grid::from_rows(&rows, paper_legend(), vec!["y".into()], slip).unwrap();
        let Ok(base) = grid.to_mdp() else { return Ok(()) }; // every cell yellow
        let p = Product::build(&base, FORMULAS[f], &ltl::BuildOptions::default()).unwrap();
        let m = p.mdp();
        let dfa = p.dfa();
        let letter = |s: usize| dfa.letter_of(base.label_names(s));
        for i in 0..p.n_states() {
            let (s, q) = p.origin(i);
            prop_assert_eq!(p.state_of(s, q), Some(i));
            let terminal = dfa.is_accepting(q) || base.is_terminal(s.idx());
            prop_assert_eq!(m.is_terminal(i), terminal);
            prop_assert_eq!(p.is_accepting(i), dfa.is_accepting(q));
            if terminal {
                prop_assert!(m.rows(i).is_empty());
                continue;
            }
            prop_assert_eq!(m.rows(i).len(), base.rows(s.idx()).len());
            for r in m.rows(i) {
                let b = p.row_base(r).unwrap();
                prop_assert_eq!(base.row_state(b), s.idx());
                prop_assert_eq!(base.row_action(b), m.row_action(r));
                let (cols, probs) = m.transitions(r);
                let (bcols, bprobs) = base.transitions(b);
                prop_assert_eq!(probs, bprobs);
                for (&j, &t) in cols.iter().zip(bcols) {
                    let q2 = dfa.delta(q, letter(t as usize)).unwrap();
                    prop_assert_eq!(p.origin(j as usize), (mdp::StateId(t), q2));
                }
            }
        }
        // Initial states: (s0, δ(q_I, L(s0))) in the order of S_I.
        for (k, s0) in base.initial().enumerate() {
            let q0 = dfa.delta(dfa.initial(), letter(s0)).unwrap();
            prop_assert_eq!(p.state_of(mdp::StateId(s0 as u32), q0), Some(k));
        }
        // Reach is the least fixed point.
        let mut reach = p.accepting().to_vec();
        loop {
            let mut changed = false;
            for r in 0..m.n_rows() {
                let i = m.row_state(r);
                if !reach[i] && m.transitions(r).0.iter().any(|&j| reach[j as usize]) {
                    reach[i] = true;
                    changed = true;
                }
            }
            if !changed { break; }
        }
        prop_assert_eq!(p.reach(), &reach[..]);
    }
}
