//! P_max and P_min by interval iteration (`solvers::reach`), checked against independent
//! computations: the ȳ solver (`solvers::Evaluator`) on every deterministic policy of small
//! random MDPs (reachability has memoryless deterministic optimal policies), on random
//! policies of the imported fixtures, on the paper's task and on a slippery grid.

mod common;

use common::{target_of, task_product};
use mdp::{ActionId, Mdp, MdpBuilder, Product, StateId};
use proptest::prelude::*;
use solvers::reach::{
    Extremum, ReachError, ReachMethod, ReachOptions, Reachability, reach_probability,
};
use solvers::{EvalOptions, Evaluator};
use std::path::Path;

fn reach(product: &Product, e: Extremum) -> Reachability {
    reach_probability(product.mdp(), product.accepting(), e, &ReachOptions::default()).unwrap()
}

/// ȳ(π) on the product, by the linear solver.
fn y_bar(product: &Product, pi: &[f64]) -> Vec<f64> {
    let pm = product.mdp();
    let mut ev = Evaluator::new(pm, 0.9, Some(target_of(product)), EvalOptions::default()).unwrap();
    ev.y_bar(pi).unwrap().y
}

/// The probability of reaching the accepting states under π, computed densely and
/// independently of both solvers: states that cannot reach acceptance in π's graph get 0,
/// the others solve (I − P) x = b by Gaussian elimination with partial pivoting. For small
/// products, and for policies that may stay in an end component (which `y_bar` rejects).
fn chain_value(product: &Product, pi: &[f64]) -> Vec<f64> {
    chain_solve(product, pi, false)
}

/// The expected number of steps before π's chain leaves the states that can reach
/// acceptance (into acceptance or elsewhere), the largest over them: ‖(I − P)⁻¹‖∞ of ȳ's
/// system, which bounds how much rounding its solution carries (about ε times this).
fn absorption_time(product: &Product, pi: &[f64]) -> f64 {
    let acc = product.accepting();
    let t = chain_solve(product, pi, true);
    (0..t.len()).filter(|&s| !acc[s]).map(|s| t[s]).fold(0.0, f64::max)
}

/// (I − P) x = b densely over the states that can reach acceptance in π's graph (the
/// others 0, the accepting ones 1), with b the one-step probability of acceptance, or
/// with `steps` b = 1 (x the expected steps to leave them).
fn chain_solve(product: &Product, pi: &[f64], steps: bool) -> Vec<f64> {
    let pm = product.mdp();
    let n = pm.n_states();
    let acc = product.accepting();
    let mut p = vec![vec![0.0; n]; n];
    for s in 0..n {
        for r in pm.rows(s) {
            let (t, q) = pm.transitions(r);
            for (&t, &q) in t.iter().zip(q) {
                p[s][t as usize] += pi[r] * q;
            }
        }
    }
    // Backward reachability of acceptance over positive entries.
    let mut can = acc.to_vec();
    loop {
        let mut changed = false;
        for s in 0..n {
            if !can[s] && (0..n).any(|t| p[s][t] > 0.0 && can[t]) {
                can[s] = true;
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    let idx: Vec<usize> = (0..n).filter(|&s| can[s] && !acc[s]).collect();
    let k = idx.len();
    let mut a = vec![vec![0.0; k + 1]; k];
    for (i, &s) in idx.iter().enumerate() {
        a[i][i] = 1.0;
        for (j, &t) in idx.iter().enumerate() {
            a[i][j] -= p[s][t];
        }
        a[i][k] = if steps { 1.0 } else { (0..n).filter(|&t| acc[t]).map(|t| p[s][t]).sum() };
    }
    for c in 0..k {
        let piv = (c..k).max_by(|&x, &y| a[x][c].abs().total_cmp(&a[y][c].abs())).unwrap();
        a.swap(c, piv);
        for r in 0..k {
            if r != c {
                let f = a[r][c] / a[c][c];
                for j in c..=k {
                    a[r][j] -= f * a[c][j];
                }
            }
        }
    }
    let mut x: Vec<f64> = (0..n).map(|s| if acc[s] && !steps { 1.0 } else { 0.0 }).collect();
    for (i, &s) in idx.iter().enumerate() {
        x[s] = a[i][k] / a[i][i];
    }
    x
}

/// A policy from per-row weights in (0, 1]: normalised per state.
fn normalise(mdp: &Mdp, w: &[f64]) -> Vec<f64> {
    let mut pi = vec![0.0; mdp.n_rows()];
    for s in 0..mdp.n_states() {
        let rows = mdp.rows(s);
        let z: f64 = rows.clone().map(|r| w[r % w.len()]).sum();
        for r in rows {
            pi[r] = w[r % w.len()] / z;
        }
    }
    pi
}

/// P_min ≤ ȳ(π) ≤ P_max at every state, to 1e-9 plus the rounding ȳ's solve carries: a
/// policy that lingers has an ill-conditioned ȳ system, whose solution is only good to
/// about ε‖(I − P)⁻¹‖∞ (a draw on the imported maze, with one action at 1%, gave ȳ =
/// 1 + 1.7e-8 by the iterative and by the direct solves alike).
fn assert_between(product: &Product, pi: &[f64], lo: &Reachability, hi: &Reachability) {
    let y = y_bar(product, pi);
    let tol = 1e-9 + 64.0 * f64::EPSILON * absorption_time(product, pi);
    for s in 0..y.len() {
        assert!(
            lo.lower[s] - tol <= y[s] && y[s] <= hi.upper[s] + tol,
            "state {s}: P_min {} ȳ {} P_max {} (tolerance {tol:e})",
            lo.value[s],
            y[s],
            hi.value[s]
        );
    }
}

#[test]
fn a_hand_built_mdp_with_an_end_component_has_the_known_values() {
    // s0: `stay` loops, `try` reaches goal or fail with 1/2 each, `safe` goes to s1;
    // s1: `back` to s0 or `risk`: goal 0.9, fail 0.1. {s0, s1} is an end component, so
    // value iteration from above would stall at 1 without the MEC collapse.
    let mut b = MdpBuilder::new(vec![
        "stay".into(),
        "try".into(),
        "safe".into(),
        "back".into(),
        "risk".into(),
    ]);
    let s0 = b.add_state("s0", &[]);
    let s1 = b.add_state("s1", &[]);
    let g = b.add_state("goal", &["g"]);
    let f = b.add_state("fail", &[]);
    b.set_initial(s0);
    b.set_terminal(g);
    b.set_terminal(f);
    b.add_row(s0, ActionId(0), &[(s0, 1.0)]);
    b.add_row(s0, ActionId(1), &[(g, 0.5), (f, 0.5)]);
    b.add_row(s0, ActionId(2), &[(s1, 1.0)]);
    b.add_row(s1, ActionId(3), &[(s0, 1.0)]);
    b.add_row(s1, ActionId(4), &[(g, 0.9), (f, 0.1)]);
    let m = b.build().unwrap();
    let product = Product::build(&m, "F g", &ltl::BuildOptions::default()).unwrap();
    let hi = reach(&product, Extremum::Max);
    let lo = reach(&product, Extremum::Min);
    let i0 = product.initial_of(StateId(0)).unwrap();
    assert!((hi.value[i0] - 0.9).abs() < 1e-9, "{:?}", hi.value);
    assert_eq!(lo.value[i0], 0.0, "staying for ever avoids g");
    assert_eq!(hi.n_mecs, 1);
    assert_eq!(hi.n_mec_states, 2);
    // The policies attain their values.
    let y = y_bar(&product, &hi.policy);
    assert!((y[i0] - 0.9).abs() < 1e-9, "{y:?}");
    assert_eq!(chain_value(&product, &lo.policy)[i0], 0.0);
}

/// A generated 12×12 grid with slip 0.1 (P_max below 1 at some initial cells, and not 0
/// or 1 by graph analysis).
fn slippery_grid() -> Product {
    let generated =
        mdp::GridTaskGen { n: 12, seed: 3, obstacle_fraction: 0.05 }.generate().unwrap();
    let mut task = generated.task;
    if let mdp::ModelSpec::Grid { slip, .. } = &mut task.model {
        *slip = 0.1;
    }
    let text = task.to_ron();
    let loaded = task
        .resolve(Path::new("grid.ron"), Path::new("."), &text, mdp::Demonstrations::Skip)
        .unwrap();
    loaded.product(&ltl::BuildOptions::default()).unwrap()
}

#[test]
fn sweeps_spent_before_the_bounds_meet_hand_over_to_policy_iteration_with_the_same_values() {
    let product = slippery_grid();
    let (mdp, acc) = (product.mdp(), product.accepting());
    for extremum in [Extremum::Max, Extremum::Min] {
        let full = reach_probability(mdp, acc, extremum, &ReachOptions::default()).unwrap();
        assert_eq!(full.method, ReachMethod::IntervalIteration);
        assert!(full.iterations > 2, "{extremum:?}: {} sweeps", full.iterations);
        let opts = ReachOptions { max_iters: 2, ..Default::default() };
        let short = reach_probability(mdp, acc, extremum, &opts).unwrap();
        assert_eq!((short.method, short.iterations), (ReachMethod::PolicyIteration, 2));
        for s in 0..mdp.n_states() {
            let (v, w) = (full.value[s], short.value[s]);
            assert!((v - w).abs() <= 2e-9, "{extremum:?} state {s}: {v} against {w}");
            assert!(short.lower[s] <= v + 1e-9 && v - 1e-9 <= short.upper[s], "state {s}");
        }
        // The policy iteration's policy attains its value.
        let y = y_bar(&product, &short.policy);
        for s in 0..y.len() {
            assert!(
                (y[s] - short.value[s]).abs() < 1e-12,
                "state {s}: {} {}",
                y[s],
                short.value[s]
            );
        }
    }
}

#[test]
fn a_passed_time_limit_stops_the_interval_iteration_with_an_error_naming_the_option() {
    let product = slippery_grid();
    let opts = ReachOptions { precision: 1e-12, time_limit: 1e-9, ..Default::default() };
    let e =
        reach_probability(product.mdp(), product.accepting(), Extremum::Max, &opts).unwrap_err();
    assert!(matches!(e, ReachError::OverTime { iterations: 0, .. }), "{e:?}");
    assert!(e.to_string().contains("--solve-time-limit"), "{e}");
    // Without a limit the same iteration converges.
    let opts = ReachOptions { precision: 1e-12, time_limit: f64::INFINITY, ..Default::default() };
    reach_probability(product.mdp(), product.accepting(), Extremum::Max, &opts).unwrap();
}

#[test]
fn p_max_is_one_on_every_initial_cell_of_the_paper_task() {
    let product = task_product("fixtures/paper/task.ron");
    let hi = reach(&product, Extremum::Max);
    let init: Vec<usize> = product.mdp().initial().collect();
    assert!(init.len() > 50);
    for &s in &init {
        assert!(
            hi.lower[s] > 1.0 - 2e-9,
            "initial state {s}: P_max ∈ [{}, {}]",
            hi.lower[s],
            hi.upper[s]
        );
    }
    let y = y_bar(&product, &hi.policy);
    for &s in &init {
        assert!(y[s] > 1.0 - 1e-8, "initial state {s}: ȳ of the optimal policy {}", y[s]);
    }
}

#[test]
fn on_a_slippery_grid_p_max_is_below_one_somewhere_and_its_policy_attains_it() {
    let product = slippery_grid();
    let hi = reach(&product, Extremum::Max);
    let lo = reach(&product, Extremum::Min);
    let init: Vec<usize> = product.mdp().initial().collect();
    let worst = init.iter().map(|&s| hi.value[s]).fold(1.0, f64::min);
    let best = init.iter().map(|&s| hi.value[s]).fold(0.0, f64::max);
    assert!(worst < 0.99, "min P_max over S_I = {worst}");
    assert!(best > 0.5, "max P_max over S_I = {best}");
    let y = y_bar(&product, &hi.policy);
    for s in 0..y.len() {
        assert!(
            (y[s] - hi.value[s]).abs() < 1e-7,
            "state {s}: ȳ(π*) {} P_max {}",
            y[s],
            hi.value[s]
        );
    }
    let y = y_bar(&product, &lo.policy);
    for s in 0..y.len() {
        assert!(
            (y[s] - lo.value[s]).abs() < 1e-7,
            "state {s}: ȳ(π_min) {} P_min {}",
            y[s],
            lo.value[s]
        );
    }
}

/// A random MDP: `n` states (the last two terminal: goal `g` and a dead end), 1–3 actions
/// per state with 1–3 targets each; `draw` supplies the choices.
fn random_mdp(n: usize, draw: &[u32]) -> Mdp {
    let mut k = 0;
    let mut next = || {
        k += 1;
        draw[(k - 1) % draw.len()]
    };
    let mut b = MdpBuilder::new(vec!["a".into(), "b".into(), "c".into()]);
    for s in 0..n {
        let labels: &[&str] = if s == n - 2 { &["g"] } else { &[] };
        b.add_state(&format!("s{s}"), labels);
    }
    b.set_initial(StateId(0));
    b.set_terminal(StateId(n as u32 - 2));
    b.set_terminal(StateId(n as u32 - 1));
    for s in 0..n - 2 {
        let n_actions = 1 + next() as usize % 3;
        for a in 0..n_actions {
            let n_targets = 1 + next() as usize % 3;
            let mut targets = Vec::new();
            let mut total = 0.0;
            for _ in 0..n_targets {
                let w = 1.0 + (next() % 4) as f64;
                targets.push((StateId(next() % n as u32), w));
                total += w;
            }
            for t in &mut targets {
                t.1 /= total;
            }
            b.add_row(StateId(s as u32), ActionId(a as u32), &targets);
        }
    }
    b.build().unwrap()
}

/// Every deterministic policy of `mdp` (odometer over the states' rows).
fn deterministic_policies(mdp: &Mdp) -> Vec<Vec<f64>> {
    let states: Vec<usize> = (0..mdp.n_states()).filter(|&s| !mdp.rows(s).is_empty()).collect();
    let mut digits = vec![0usize; states.len()];
    let mut out = Vec::new();
    loop {
        let mut pi = vec![0.0; mdp.n_rows()];
        for (i, &s) in states.iter().enumerate() {
            pi[mdp.rows(s).start + digits[i]] = 1.0;
        }
        out.push(pi);
        let mut i = 0;
        loop {
            if i == states.len() {
                return out;
            }
            digits[i] += 1;
            if digits[i] < mdp.rows(states[i]).len() {
                break;
            }
            digits[i] = 0;
            i += 1;
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn on_small_random_mdps_p_max_and_p_min_are_the_best_and_worst_deterministic_policy(
        n in 3usize..7,
        draw in proptest::collection::vec(0u32..1000, 8..64),
    ) {
        let m = random_mdp(n, &draw);
        let product = Product::build(&m, "F g", &ltl::BuildOptions::default()).unwrap();
        let hi = reach(&product, Extremum::Max);
        let lo = reach(&product, Extremum::Min);
        let pm = product.mdp();
        let mut best = vec![0.0f64; pm.n_states()];
        let mut worst = vec![1.0f64; pm.n_states()];
        for pi in deterministic_policies(pm) {
            let y = chain_value(&product, &pi);
            for s in 0..y.len() {
                best[s] = best[s].max(y[s]);
                worst[s] = worst[s].min(y[s]);
            }
        }
        for s in 0..pm.n_states() {
            prop_assert!((hi.value[s] - best[s]).abs() < 1e-8, "state {}: P_max {} brute force {}", s, hi.value[s], best[s]);
            prop_assert!((lo.value[s] - worst[s]).abs() < 1e-8, "state {}: P_min {} brute force {}", s, lo.value[s], worst[s]);
        }
        for (name, pi, want) in [("π_max", &hi.policy, &best), ("π_min", &lo.policy, &worst)] {
            let y = chain_value(&product, pi);
            for s in 0..y.len() {
                prop_assert!((y[s] - want[s]).abs() < 1e-8, "state {}: value of {} {} want {}", s, name, y[s], want[s]);
            }
        }
    }

    #[test]
    fn on_small_random_mdps_random_policies_lie_between_p_min_and_p_max(
        n in 3usize..12,
        draw in proptest::collection::vec(0u32..1000, 8..96),
        w in proptest::collection::vec(0.01f64..1.0, 1..16),
    ) {
        let m = random_mdp(n, &draw);
        let product = Product::build(&m, "F g", &ltl::BuildOptions::default()).unwrap();
        let (hi, lo) = (reach(&product, Extremum::Max), reach(&product, Extremum::Min));
        assert_between(&product, &normalise(product.mdp(), &w), &lo, &hi);
    }

    #[test]
    fn on_the_imported_fixtures_random_policies_lie_between_p_min_and_p_max(
        which in 0usize..3,
        w in proptest::collection::vec(0.01f64..1.0, 1..32),
    ) {
        let task = ["fixtures/import/maze-task.ron", "fixtures/import/slipgrid-task.ron", "fixtures/import/die-task.ron"][which];
        let product = task_product(task);
        let (hi, lo) = (reach(&product, Extremum::Max), reach(&product, Extremum::Min));
        assert_between(&product, &normalise(product.mdp(), &w), &lo, &hi);
    }
}
