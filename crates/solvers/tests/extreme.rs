//! Answers on chains that are nearly closed: self-loops that round to 1 beside exits of
//! 10⁻²⁰, cycles left with probability 10⁻²⁰, chains slower than any number of sweeps.
//! Each case has a value known in closed form (or a refusal is the right answer), and is
//! checked for ȳ (every linear method), P_max and P_min. The hostile run of issue 27 found
//! ȳ = −1, "a closed class of one state", P_max = 0 and a failed interval iteration on
//! the first three.

use mdp::{ActionId, Mdp, MdpBuilder, Product, StateId};
use solvers::reach::{Extremum, ReachError, ReachOptions, reach_probability};
use solvers::{EvalOptions, LinearMethod, SolverError, SolverOptions, Target, YBarSolver};

/// A model of `inner` states (0 initial) plus `goal` and `sink` (terminal), the rows of
/// each inner state as (state, [(target, probability)]), targets `inner` = goal and
/// `inner + 1` = sink; and its product with `F goal`.
fn model(inner: usize, rows: &[(usize, &[(usize, f64)])]) -> Product {
    let names: Vec<String> = (0..rows.len()).map(|a| format!("a{a}")).collect();
    let mut b = MdpBuilder::new(names).with_aps(vec!["goal".into()]);
    let states: Vec<StateId> = (0..inner).map(|s| b.add_state(&format!("s{s}"), &[])).collect();
    let goal = b.add_state("goal", &["goal"]);
    let sink = b.add_state("sink", &[]);
    b.set_initial(states[0]);
    b.set_terminal(goal);
    b.set_terminal(sink);
    let id = |t: usize| {
        if t < inner {
            states[t]
        } else if t == inner {
            goal
        } else {
            sink
        }
    };
    for (a, (s, targets)) in rows.iter().enumerate() {
        let targets: Vec<(StateId, f64)> = targets.iter().map(|&(t, p)| (id(t), p)).collect();
        b.add_row(states[*s], ActionId(a as u32), &targets);
    }
    let m: Mdp = b.build().unwrap();
    Product::build(&m, "F goal", &ltl::BuildOptions::default()).unwrap()
}

/// ȳ at the initial state under `pi` with `method`, printed-answer path (checked).
fn y0(product: &Product, pi: &[f64], method: LinearMethod) -> Result<f64, SolverError> {
    let target = Target::new(product.accepting(), product.reach());
    let opts = EvalOptions {
        linear: SolverOptions { method, ..Default::default() },
        ..Default::default()
    };
    let mut ev = YBarSolver::new(product.mdp(), target, &opts)?;
    let y = ev.y_bar_checked(pi)?;
    Ok(y.y[product.initial_of(StateId(0)).unwrap()])
}

fn p0(product: &Product, extremum: Extremum) -> Result<(f64, f64, f64), ReachError> {
    let r =
        reach_probability(product.mdp(), product.accepting(), extremum, &ReachOptions::default())?;
    let i = product.initial_of(StateId(0)).unwrap();
    Ok((r.value[i], r.lower[i], r.upper[i]))
}

fn uniform(product: &Product) -> Vec<f64> {
    let m = product.mdp();
    (0..m.n_rows()).map(|r| 1.0 / m.rows(m.row_state(r)).len() as f64).collect()
}

/// A state's choice: (state, [(target, probability)]).
type Row = (usize, Vec<(usize, f64)>);

/// Cases with one action per state (a chain): ȳ = P_max = P_min = `want`.
#[test]
fn nearly_closed_chains_have_their_exact_values_by_every_method() {
    let cases: [(&str, usize, Vec<Row>, f64); 4] = [
        // A self-loop written 1 − 3·10⁻²⁰ (1 in double precision), exits 1e-20 and 2e-20.
        (
            "self-loop beside tiny exits",
            1,
            vec![(0, vec![(0, 1.0), (1, 1e-20), (2, 2e-20)])],
            1.0 / 3.0,
        ),
        // The DTMC: a self-loop of 1 beside an exit of 1e-30 to a state that
        // reaches the goal with probability 1 in the end: ȳ = 1 (it printed −1).
        (
            "exit of 1e-30 into a sure state",
            3,
            vec![
                (0, vec![(1, 1.0)]),
                (1, vec![(1, 1.0), (2, 1e-30)]),
                (2, vec![(1, 0.5), (3, 0.5)]),
            ],
            1.0,
        ),
        // A slow self-loop: 1 − 2·10⁻⁹ beside 1e-9 to each side.
        ("slow self-loop", 1, vec![(0, vec![(0, 0.999999998), (1, 1e-9), (2, 1e-9)])], 0.5),
        // A cycle of two states, each left with probability near 1e-20 (goal from s0,
        // sink from s1 three times as likely): 1/4.
        (
            "cycle left with probability 1e-20",
            2,
            vec![(0, vec![(1, 1.0), (2, 1e-20)]), (1, vec![(0, 1.0), (3, 3e-20)])],
            0.25,
        ),
    ];
    for (name, inner, rows, want) in cases {
        let rows: Vec<(usize, &[(usize, f64)])> = rows.iter().map(|(s, t)| (*s, &t[..])).collect();
        let product = model(inner, &rows);
        let pi = uniform(&product);
        for method in [LinearMethod::Auto, LinearMethod::Direct] {
            let y = y0(&product, &pi, method).unwrap_or_else(|e| panic!("{name}, {method:?}: {e}"));
            assert!((y - want).abs() < 1e-14, "{name}, {method:?}: ȳ = {y:e}, want {want}");
        }
        // Iterative: the exact value, or a refusal that says why (never a wrong number).
        match y0(&product, &pi, LinearMethod::Iterative) {
            Ok(y) => assert!((y - want).abs() < 1e-6, "{name}, iterative: ȳ = {y:e}"),
            Err(e) => assert!(
                matches!(
                    e,
                    SolverError::Inaccurate { .. }
                        | SolverError::Singular { .. }
                        | SolverError::NotConverged { .. }
                ),
                "{name}: {e}"
            ),
        }
        for extremum in [Extremum::Max, Extremum::Min] {
            let (v, lo, hi) = p0(&product, extremum).unwrap();
            assert!((v - want).abs() <= 1e-9, "{name} {extremum:?}: {v:e}, want {want}");
            assert!(lo <= want + 1e-12 && want - 1e-12 <= hi, "{name} {extremum:?}: [{lo}, {hi}]");
        }
    }
}

/// A choice between a cycle that leaks to the goal with probability 3e-26 a round and a
/// direct move that reaches it with probability 1 − 7e-8 (the fuzzer's input 32 of seed
/// 1): P_min is near 1; the optimistic step of interval iteration had passed an upper
/// bound of 1e-9.
#[test]
fn an_upper_bound_passed_below_the_value_is_replaced_or_the_answer_refused() {
    let product = model(
        2,
        &[
            (0, &[(1, 1e-15), (0, 7e-8), (2, 1.0 - 7e-8 - 1e-15)]),
            (0, &[(1, 5e-24), (0, 1.0)]),
            (1, &[(2, 3e-26), (0, 1.0)]),
            (1, &[(1, 8e-29), (0, 9e-25), (3, 7e-11), (2, 1.0 - 7e-11)]),
        ],
    );
    // P_min: s0 takes a1 (→ s1 with 5e-24), s1 takes a0 (back with 1, to the goal with
    // 3e-26): the goal surely in the end (1), or s1 takes a1: 1 − 7e-11 (to within 1e-20).
    let want = 1.0 - 7e-11;
    match p0(&product, Extremum::Min) {
        Ok((v, lo, hi)) => {
            assert!((v - want).abs() <= 1e-9, "P_min = {v:e}, want {want}");
            assert!(lo <= want + 1e-12 && want - 1e-12 <= hi, "[{lo:e}, {hi:e}]");
        }
        Err(e) => assert!(matches!(e, ReachError::IllConditioned { .. }), "{e}"),
    }
}
