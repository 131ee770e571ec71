//! Tests of the systems: block kinds against faer's LU, forward and transposed, two
//! threads against one, scaling, start guesses and the block sweeps.

use super::*;
use crate::{LinearMethod, SolverOptions};
use mdp::Mdp;
use mdp::{ActionId, MdpBuilder, StateId};

/// A chain 0 → 1 → 2 → 0 (one block) plus 3 → 0 (a block of its own) and a terminal 4.
fn small() -> Mdp {
    let mut b = MdpBuilder::new(vec!["a".into(), "b".into()]);
    for i in 0..5 {
        b.add_state(&format!("s{i}"), &[]);
    }
    let s = |i: u32| StateId(i);
    b.add_row(s(0), ActionId(0), &[(s(1), 0.5), (s(4), 0.5)]);
    b.add_row(s(0), ActionId(1), &[(s(0), 1.0)]);
    b.add_row(s(1), ActionId(0), &[(s(2), 1.0)]);
    b.add_row(s(2), ActionId(0), &[(s(0), 0.3), (s(2), 0.7)]);
    b.add_row(s(3), ActionId(0), &[(s(0), 0.2), (s(3), 0.8)]);
    b.set_terminal(s(4));
    b.set_initial(s(3));
    b.build().unwrap()
}

/// Which states of `mdp` are not terminal: the active set of the grid tests.
fn non_terminal(mdp: &Mdp) -> Vec<bool> {
    (0..mdp.n_states()).map(|s| !mdp.is_terminal(s)).collect()
}

/// Policy-like weights on `mdp`'s rows (0.4, 0.3, 0.2, 0.1 in a scrambled order;
/// on the grids the rows of a state sum to 1).
fn policy_like(mdp: &Mdp) -> Vec<f64> {
    (0..mdp.n_rows()).map(|r| [0.4, 0.3, 0.2, 0.1][(r * 7 + r / 4) % 4]).collect()
}

#[test]
fn block_solves_have_small_residuals_for_signed_weights() {
    let mdp = small();
    let active = vec![true, true, true, true, false];
    let x = vec![1.7, -0.7, 1.0, 1.0, 1.0];
    for method in [LinearMethod::Direct, LinearMethod::Iterative] {
        let opts = SolverOptions { method, ..Default::default() };
        let mut sys = StateSystem::new(&mdp, &active, 0.9, &opts).unwrap();
        assert_eq!(sys.stats().n_blocks, 2);
        sys.set_weights(&mdp, &x).unwrap();
        let b = vec![1.0, -2.0, 0.5, 3.0];
        let mut z = b.clone();
        sys.solve(&mut z, Solve::ONE).unwrap();
        assert!(sys.residual(&z, &b) < 1e-12, "{method:?}: {}", sys.residual(&z, &b));
        // Transposed: check bᵀ z_forward = z_tᵀ b' identities via explicit Aᵀ.
        let mut zt = b.clone();
        sys.solve_transpose(&mut zt, Solve::ONE, &mut NoHooks).unwrap();
        let n = sys.n();
        let mut atz = zt.clone();
        for i in 0..n {
            for e in sys.row_ptr[i]..sys.row_ptr[i + 1] {
                atz[sys.col[e] as usize] -= 0.9 * sys.p[e] * zt[i];
            }
        }
        for i in 0..n {
            assert!((atz[i] - b[i]).abs() < 1e-12, "{method:?} transposed row {i}");
        }
    }
}

/// An m×m grid, four deterministic moves (off the grid stays put), the last cell
/// terminal: one strongly connected block of m² − 1 states.
fn grid(m: usize) -> Mdp {
    crate::test_grid::grid_mdp(m, 0.0)
}

/// m×m grid layers: in the first, each of four moves reaches its neighbour (off the
/// grid: stays) with 0.85 and the same cell of each of `lower` other layers with
/// 0.15/`lower`; in those, the moves reach the neighbour with 0.95 and a terminal
/// state with 0.05. Strongly connected blocks of m² states: the `lower` layers
/// (independent, one level of the condensation) and the first above them.
fn layers(m: usize, lower: usize) -> Mdp {
    let mut b = MdpBuilder::new(vec!["u".into(), "r".into(), "d".into(), "l".into()]);
    let cells = m * m;
    let stop = (1 + lower) * cells;
    for i in 0..=stop {
        b.add_state(&format!("s{i}"), &[]);
    }
    let moves = |i: usize| {
        let (r, c) = (i / m, i % m);
        [
            if r > 0 { i - m } else { i },
            if c + 1 < m { i + 1 } else { i },
            if r + 1 < m { i + m } else { i },
            if c > 0 { i - 1 } else { i },
        ]
    };
    let st = |i: usize| StateId(i as u32);
    for i in 0..cells {
        for (a, &t) in moves(i).iter().enumerate() {
            let mut row = vec![(st(t), 0.85)];
            row.extend((1..=lower).map(|l| (st(l * cells + i), 0.15 / lower as f64)));
            b.add_row(st(i), ActionId(a as u32), &row);
        }
    }
    for l in 1..=lower {
        for i in 0..cells {
            for (a, &t) in moves(i).iter().enumerate() {
                let row = [(st(l * cells + t), 0.95), (st(stop), 0.05)];
                b.add_row(st(l * cells + i), ActionId(a as u32), &row);
            }
        }
    }
    b.set_terminal(st(stop));
    b.set_initial(st(0));
    b.build().unwrap()
}

/// Shared out between two threads (`parallel_min_states` 1, a two-thread pool), the
/// solves give the results and statistics of one thread, bit for bit: `solve_both_then`
/// against a forward and a transposed solve one after the other, and sweeps whose
/// level of two independent blocks is split, with one and three columns; undiscounted
/// and discounted, from the right-hand side and from guesses, and where every
/// iterative block falls back to its LU (an iteration limit of 1). The residuals of
/// both directions are checked too.
#[test]
fn two_threads_solve_as_one() {
    let two = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    two.install(|| {
        for lower in [1, 2] {
            two_threads_case(lower);
        }
    });
}

fn two_threads_case(lower: usize) {
    let m = 40;
    let mdp = layers(m, lower);
    let active = non_terminal(&mdp);
    let mut u = crate::test_grid::uniform(7);
    let pi: Vec<f64> = (0..mdp.n_rows() / 4)
        .flat_map(|_| {
            let w: Vec<f64> = (0..4).map(|_| 0.05 + u()).collect();
            let z: f64 = w.iter().sum();
            w.into_iter().map(move |x| x / z)
        })
        .collect();
    let same = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits());
    let seq = SolverOptions {
        method: LinearMethod::Iterative,
        parallel_min_states: usize::MAX,
        ..Default::default()
    };
    let starved = SolverOptions { max_iters: 1, ..seq.clone() };
    for (alpha, opts) in [(1.0, seq.clone()), (0.9, seq), (1.0, starved)] {
        let make = |opts: &SolverOptions| {
            let mut sys = StateSystem::new(&mdp, &active, alpha, opts).unwrap();
            sys.set_weights(&mdp, &pi).unwrap();
            sys
        };
        let mut one = make(&opts);
        let mut both = make(&SolverOptions { parallel_min_states: 1, ..opts.clone() });
        let n = one.n();
        assert_eq!(one.stats().n_iterative, 1 + lower, "{:?}", one.stats());
        let what = format!("{lower} lower layers, α = {alpha}, max_iters {}", opts.max_iters);
        let b: Vec<f64> = (0..3 * n).map(|_| u()).collect();
        let bt: Vec<f64> = (0..n).map(|_| u() - 0.5).collect();
        let guess: Vec<f64> = b[..n].iter().map(|x| 3.0 * x).collect();
        for g in [None, Some(guess.as_slice())] {
            let (mut z1, mut zt1) = (b[..n].to_vec(), bt.clone());
            one.solve(&mut z1, Solve::from(g)).unwrap();
            one.solve_transpose(&mut zt1, Solve::from(g), &mut NoHooks).unwrap();
            let (mut z2, mut zt2) = (b[..n].to_vec(), bt.clone());
            let (fwd, tr, _) = both.solve_both_then(
                (&mut z2, g),
                (&mut zt2, g),
                |_: &StateSystem, _: &[usize], _: &[f64]| {},
                |_: &StateSystem, _: &[f64]| {},
            );
            fwd.and(tr).unwrap();
            assert!(same(&z1, &z2), "{what}, guess {}: forward", g.is_some());
            assert!(same(&zt1, &zt2), "{what}, guess {}: transposed", g.is_some());
            assert_eq!(one.stats(), both.stats(), "{what}");
            // And right: ‖b − Az‖∞ and ‖bᵗ − Aᵀzᵗ‖∞ relative to the right-hand side.
            assert!(one.residual(&z1, &b[..n]) < 1e-8, "{what}");
            let mut atz = zt2.clone();
            for i in 0..n {
                for e in both.row_ptr[i]..both.row_ptr[i + 1] {
                    atz[both.col[e] as usize] -= alpha * both.p[e] * zt2[i];
                }
            }
            let worst = atz.iter().zip(&bt).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            assert!(worst < 1e-8, "{what}, guess {}: transposed residual {worst}", g.is_some());
        }
        // Three columns each way.
        let (mut fwd, mut z2) = (b.clone(), b.clone());
        one.solve(&mut fwd, Solve::columns(3)).unwrap();
        both.solve(&mut z2, Solve::columns(3)).unwrap();
        assert!(same(&fwd, &z2), "{what}: three columns");
        let (mut z1, mut z2) = (b.clone(), b.clone());
        one.solve_transpose(&mut z1, Solve::columns(3), &mut NoHooks).unwrap();
        both.solve_transpose(&mut z2, Solve::columns(3), &mut NoHooks).unwrap();
        assert!(same(&z1, &z2), "{what}: three columns transposed");
        assert_eq!(one.stats(), both.stats(), "{what}");
        // A column of a three-column solve (gathered per block) is that column solved
        // alone (in place), where no LU solves several at once.
        for c in 0..3 {
            let mut zc = b[c * n..(c + 1) * n].to_vec();
            one.solve(&mut zc, Solve::ONE).unwrap();
            assert!(same(&zc, &fwd[c * n..(c + 1) * n]) || opts.max_iters == 1, "{what}");
        }
        if opts.max_iters == 1 {
            assert!(both.stats().n_fallbacks >= 2 * (1 + lower), "{:?}", both.stats());
        }
    }
}

#[test]
fn iterative_solves_are_invariant_to_the_scale_of_the_right_hand_side() {
    // ‖b‖₂² of the smallest right-hand side underflows; the solves must neither fail
    // nor fall back, forward or transposed, discounted or not.
    let m = 15;
    let mdp = grid(m);
    let active = non_terminal(&mdp);
    let pi = policy_like(&mdp);
    for alpha in [0.9, 1.0] {
        for transpose in [false, true] {
            let solve = |scale: f64| {
                let opts = SolverOptions { method: LinearMethod::Iterative, ..Default::default() };
                let mut sys = StateSystem::new(&mdp, &active, alpha, &opts).unwrap();
                sys.set_weights(&mdp, &pi).unwrap();
                let mut z: Vec<f64> =
                    (0..sys.n()).map(|i| ((i * 31) % 7) as f64 * 0.1 * scale).collect();
                if transpose {
                    sys.solve_transpose(&mut z, Solve::ONE, &mut NoHooks).unwrap();
                } else {
                    sys.solve(&mut z, Solve::ONE).unwrap();
                }
                assert_eq!(sys.stats().n_fallbacks, 0, "α {alpha} T {transpose} ×{scale}");
                z
            };
            let unit = solve(1.0);
            for scale in [1e-170, 1e150] {
                for (a, b) in unit.iter().zip(solve(scale)) {
                    assert!(
                        (a * scale - b).abs() <= 1e-12 * (a * scale).abs().max(1e-300),
                        "α {alpha} T {transpose} ×{scale}: {a} vs {b}"
                    );
                }
            }
        }
    }
}

#[test]
fn a_start_guess_changes_nothing_but_the_path() {
    // The iterative solves from the solution of a nearby system, and from garbage
    // (which the residual test rejects), agree with the LU, with ILU(0) and ILU(1).
    // With ILU(0) the nearby start saves iterations; ILU(1) solves this small grid so
    // quickly (forward: 13 iterations with the start and without, when this case was
    // added) that it need not, and must only not cost more.
    for fill in [0, 1] {
        start_guess_case(fill);
    }
}

fn start_guess_case(fill: usize) {
    let m = 15;
    let mdp = grid(m);
    let active = non_terminal(&mdp);
    let pi = policy_like(&mdp);
    let nearby: Vec<f64> =
        pi.iter().enumerate().map(|(r, p)| p + [1e-4, -1e-4, 0.0, 0.0][r % 4]).collect();
    for transpose in [false, true] {
        let solve = |method: LinearMethod, x: &[f64], guess: Option<&[f64]>| {
            let opts = SolverOptions { method, ilu_fill_undiscounted: fill, ..Default::default() };
            let mut sys = StateSystem::new(&mdp, &active, 1.0, &opts).unwrap();
            sys.set_weights(&mdp, x).unwrap();
            let mut z: Vec<f64> = (0..sys.n()).map(|i| ((i * 31) % 7) as f64 * 0.1).collect();
            if transpose {
                sys.solve_transpose(&mut z, Solve::from(guess), &mut NoHooks).unwrap();
            } else {
                sys.solve(&mut z, Solve::from(guess)).unwrap();
            }
            (z, sys.stats().iterations)
        };
        let (exact, _) = solve(LinearMethod::Direct, &pi, None);
        let (near, _) = solve(LinearMethod::Direct, &nearby, None);
        let (_, its_cold) = solve(LinearMethod::Iterative, &pi, None);
        let garbage: Vec<f64> = (0..exact.len()).map(|i| 1e6 * (i as f64).cos()).collect();
        for (guess, name) in [(&near, "nearby"), (&garbage, "garbage")] {
            let (z, its) = solve(LinearMethod::Iterative, &pi, Some(guess));
            // The solves stop at a residual (forward) or backward error (transposed)
            // of 1e-10; ‖(I − P)⁻¹‖ here is a few hundred, hence 1e-7 on the values.
            for (a, b) in exact.iter().zip(&z) {
                assert!(
                    (a - b).abs() < 1e-7 * (1.0 + a.abs()),
                    "ILU({fill}) T {transpose} {name}: {a} vs {b}"
                );
            }
            if name == "nearby" {
                let fewer = if fill == 0 { its < its_cold } else { its <= its_cold };
                assert!(fewer, "ILU({fill}) T {transpose}: {its} iterations, {its_cold} cold");
            }
        }
    }
}

#[test]
fn ilu_krylov_and_band_blocks_agree_with_lu_forward_and_transposed_on_a_grid() {
    let m = 15;
    let mdp = grid(m);
    let active = non_terminal(&mdp);
    // Policy-like weights (rows of a state sum to 1), and signed w-like ones.
    let pi = policy_like(&mdp);
    let w: Vec<f64> =
        pi.iter().enumerate().map(|(r, p)| p * (1.0 + [0.6, -0.2, 0.1, -1.0][r % 4])).collect();
    for (alpha, x) in [(1.0, &pi), (0.9, &pi), (0.9, &w)] {
        let solve = |method: LinearMethod, transpose: bool| {
            let mut opts = SolverOptions { method, ..Default::default() };
            if method == LinearMethod::Direct {
                // `Direct` makes bands of the ȳ system's narrow blocks too: band_max 0
                // keeps the sparse LU that this test compares.
                opts.band_max = 0;
            }
            let mut sys = StateSystem::new(&mdp, &active, alpha, &opts).unwrap();
            assert_eq!(sys.stats().largest_block, m * m - 1);
            sys.set_weights(&mdp, x).unwrap();
            let mut z: Vec<f64> = (0..sys.n()).map(|i| ((i * 31) % 7) as f64 * 0.1).collect();
            if transpose {
                sys.solve_transpose(&mut z, Solve::ONE, &mut NoHooks).unwrap();
            } else {
                sys.solve(&mut z, Solve::ONE).unwrap();
            }
            let st = sys.stats();
            (z, (st.n_direct, st.n_iterative, st.n_band))
        };
        for transpose in [false, true] {
            let (direct, kinds_direct) = solve(LinearMethod::Direct, transpose);
            let (iter, kinds_iter) = solve(LinearMethod::Iterative, transpose);
            // Auto makes the 224-state grid block a band LU (with pivoting for w).
            let (band, kinds_band) = solve(LinearMethod::Auto, transpose);
            assert_eq!((kinds_direct, kinds_iter, kinds_band), ((1, 0, 0), (0, 1, 0), (0, 0, 1)));
            for (other, name) in [(&iter, "iterative"), (&band, "band")] {
                for (a, b) in direct.iter().zip(other) {
                    assert!(
                        (a - b).abs() < 1e-9 * (1.0 + a.abs()),
                        "α {alpha} T {transpose} {name}: {a} vs {b}"
                    );
                }
            }
        }
    }
}

/// The Gauss–Seidel sweeps of the quasi-Newton steps on a band block: with a tight
/// tolerance they reach the band LU's solution; with too few sweeps they report it
/// and leave the right-hand side in place; a divergent system (γ·P_x with row sums
/// 1.8) is not reported as settled.
#[test]
fn block_sweeps_reach_the_lu_solution_or_say_they_did_not() {
    let m = 12;
    let mdp = grid(m);
    let active = non_terminal(&mdp);
    let pi = policy_like(&mdp);
    let mut sys = StateSystem::new(&mdp, &active, 0.9, &SolverOptions::default()).unwrap();
    let bi = (0..sys.blocks.len()).max_by_key(|&b| sys.blocks[b].range.len()).unwrap();
    assert!(sys.block_is_exact(bi), "a band block");
    let range = sys.block_range(bi);
    let b: Vec<f64> = (0..sys.n()).map(|i| ((i * 31) % 7) as f64 * 0.1 - 0.2).collect();
    let mut exact = b.clone();
    // The weights of the block's rows alone.
    let pi: Vec<f64> = range.clone().flat_map(|p| mdp.rows(sys.state(p))).map(|r| pi[r]).collect();
    sys.set_block_weights(bi, &mdp, &pi, None).unwrap();
    sys.solve_diagonal_block(bi, &mut exact).unwrap();
    let mut z = b.clone();
    assert!(sys.sweep_diagonal_block(bi, &mdp, &pi, &mut z, 1e-13, 2000));
    for i in range.clone() {
        assert!((z[i] - exact[i]).abs() < 1e-10, "entry {i}: {} vs {}", z[i], exact[i]);
    }
    let mut z = b.clone();
    assert!(!sys.sweep_diagonal_block(bi, &mdp, &pi, &mut z, 1e-13, 3));
    assert_eq!(z, b, "the right-hand side is left in place");
    let doubled: Vec<f64> = pi.iter().map(|p| 2.0 * p).collect();
    let mut z = b.clone();
    assert!(!sys.sweep_diagonal_block(bi, &mdp, &doubled, &mut z, 0.03, 30));
    assert_eq!(z, b);
}

#[test]
fn auto_rule_picks_band_direct_or_iterative_by_cost_size_and_discount() {
    let mdp = grid(10);
    let active = non_terminal(&mdp);
    let opts = SolverOptions {
        direct_max: 100,
        direct_max_undiscounted: 50,
        band_max: 0,
        ..Default::default()
    };
    let kinds = |alpha: f64, opts: &SolverOptions| {
        let st = StateSystem::new(&mdp, &active, alpha, opts).unwrap().stats().clone();
        (st.largest_block, st.n_direct, st.n_iterative, st.n_band)
    };
    // One block of 99 states: direct under the discounted limit, iterative over the
    // undiscounted one.
    assert_eq!(kinds(0.9, &opts), (99, 1, 0, 0));
    assert_eq!(kinds(1.0, &opts), (99, 0, 1, 0));
    let opts = SolverOptions { direct_max: 98, direct_max_undiscounted: 99, ..opts };
    assert_eq!(kinds(0.9, &opts), (99, 0, 1, 0));
    assert_eq!(kinds(1.0, &opts), (99, 1, 0, 0));
    // With the default band limit the grid block (band about 10) is a band LU first;
    // a limit under its cost (at least its 99 states) turns that off.
    let banded = SolverOptions { band_max: SolverOptions::default().band_max, ..opts.clone() };
    assert_eq!(kinds(0.9, &banded), (99, 0, 0, 1));
    assert_eq!(kinds(1.0, &banded), (99, 0, 0, 1));
    let narrow = SolverOptions { band_max: 98, ..opts };
    assert_eq!(kinds(1.0, &narrow), (99, 1, 0, 0));
}

/// The blocks are the strongly connected components of the active subgraph (as petgraph's
/// Kosaraju finds them), on random MDPs with random active sets, in an order where every
/// transition leads to the same or an earlier block.
#[test]
fn blocks_are_the_strongly_connected_components_of_the_active_states() {
    use petgraph::graph::{DiGraph, NodeIndex};
    let mut rnd = crate::test_grid::uniform(23);
    for trial in 0..50 {
        let n = 1 + trial * 3;
        let mut b = MdpBuilder::new(vec!["a".into(), "b".into()]);
        for i in 0..n {
            b.add_state(&format!("s{i}"), &[]);
        }
        let pick = |rnd: &mut dyn FnMut() -> f64| StateId((rnd() * n as f64) as u32);
        for i in 0..n {
            for a in 0..2 {
                let (t1, t2) = (pick(&mut rnd), pick(&mut rnd));
                b.add_row(StateId(i as u32), ActionId(a), &[(t1, 0.5), (t2, 0.5)]);
            }
        }
        b.set_initial(StateId(0));
        let mdp = b.build().unwrap();
        let active: Vec<bool> = (0..n).map(|_| rnd() < 0.8).collect();
        let sys = StateSystem::new(&mdp, &active, 1.0, &SolverOptions::default()).unwrap();
        // Blocks as sets of MDP states.
        let mut ours: Vec<Vec<usize>> = (0..sys.n_blocks())
            .map(|bi| {
                let mut v: Vec<usize> = sys.block_range(bi).map(|p| sys.state(p)).collect();
                v.sort_unstable();
                v
            })
            .collect();
        let mut g: DiGraph<(), ()> = DiGraph::new();
        let nodes: Vec<NodeIndex> = (0..n).map(|_| g.add_node(())).collect();
        for s in (0..n).filter(|&s| active[s]) {
            for r in mdp.rows(s) {
                for &t in mdp.transitions(r).0 {
                    if active[t as usize] {
                        g.add_edge(nodes[s], nodes[t as usize], ());
                    }
                }
            }
        }
        let mut theirs: Vec<Vec<usize>> = petgraph::algo::kosaraju_scc(&g)
            .into_iter()
            .map(|c| {
                let mut v: Vec<usize> = c.iter().map(|x| x.index()).collect();
                v.sort_unstable();
                v
            })
            .filter(|c| active[c[0]])
            .collect();
        ours.sort();
        theirs.sort();
        assert_eq!(ours, theirs, "trial {trial}");
        // Sinks first: a transition never leads to a later block.
        let mut block = vec![usize::MAX; n];
        for bi in 0..sys.n_blocks() {
            for p in sys.block_range(bi) {
                block[sys.state(p)] = bi;
            }
        }
        for s in (0..n).filter(|&s| active[s]) {
            for r in mdp.rows(s) {
                for &t in mdp.transitions(r).0 {
                    let bt = block[t as usize];
                    assert!(bt == usize::MAX || bt <= block[s], "trial {trial}: {s} → {t}");
                }
            }
        }
    }
}

/// I − P_π over the non-terminal states of `mdp` with `opts`, its weights set, and a
/// right-hand side.
fn weighted_system(mdp: &Mdp, opts: &SolverOptions) -> (StateSystem, Vec<f64>) {
    let mut sys = StateSystem::new(mdp, &non_terminal(mdp), 1.0, opts).unwrap();
    sys.set_weights(mdp, &policy_like(mdp)).unwrap();
    let b = (0..sys.n()).map(|i| ((i * 31) % 7) as f64 * 0.1).collect();
    (sys, b)
}

/// `b` solved forward and transposed.
fn both_ways(sys: &mut StateSystem, b: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let (mut z, mut w) = (b.to_vec(), b.to_vec());
    sys.solve(&mut z, Solve::ONE).unwrap();
    sys.solve_transpose(&mut w, Solve::ONE, &mut NoHooks).unwrap();
    (z, w)
}

/// Giving the scratch vectors back between solves changes nothing but the memory: the
/// same iterative solves, forward and transposed, give the same values bit for bit, and
/// the vectors are gone after a trim below their size.
#[test]
fn solves_after_the_scratch_is_given_back_are_the_same() {
    let mdp = grid(15);
    let opts = SolverOptions { method: LinearMethod::Iterative, ..Default::default() };
    let (mut sys, b) = weighted_system(&mdp, &opts);
    let run = |sys: &mut StateSystem| both_ways(sys, &b);
    let first = run(&mut sys);
    let held = |sys: &StateSystem| {
        [&sys.scratch, &sys.scratch_t]
            .iter()
            .map(|s| s.work.capacity() + s.vecs.capacity())
            .sum::<usize>()
    };
    assert!(held(&sys) > 0);
    sys.scratch.trim(0);
    sys.scratch_t.trim(0);
    assert_eq!(held(&sys), 0);
    assert_eq!(run(&mut sys), first);
    // The system's own trim keeps vectors of this size.
    let kept = sys.scratch.work.capacity();
    sys.trim_scratch();
    assert_eq!(sys.scratch.work.capacity(), kept);
}

/// Giving back the iterative blocks' values (A and the ILU factors) changes nothing but
/// the memory: the next solves make them again from P_x and give the same values bit for
/// bit, with ILU(0) and ILU(1). The system's own release keeps those of a small system.
#[test]
fn solves_after_the_values_are_given_back_are_the_same() {
    let mdp = grid(15);
    let pi = policy_like(&mdp);
    for fill in [0, 1] {
        let opts = SolverOptions {
            method: LinearMethod::Iterative,
            ilu_fill: fill,
            ilu_fill_undiscounted: fill,
            ..Default::default()
        };
        let (mut sys, b) = weighted_system(&mdp, &opts);
        let run = |sys: &mut StateSystem| both_ways(sys, &b);
        let held =
            |sys: &StateSystem| sys.blocks.iter().map(|b| b.solver.values_held()).sum::<usize>();
        let first = run(&mut sys);
        let before = held(&sys);
        assert!(before > 0, "ILU({fill}): no iterative block");
        sys.release_values();
        assert_eq!(held(&sys), before, "ILU({fill}): a small system keeps its values");
        sys.release_values_over(0);
        assert_eq!(held(&sys), 0, "ILU({fill})");
        assert!(sys.p.is_empty(), "ILU({fill}): P_x given back");
        // As the ȳ system does before every solve.
        sys.set_weights(&mdp, &pi).unwrap();
        assert_eq!(held(&sys), before, "ILU({fill}): made when the weights are set");
        assert_eq!(run(&mut sys), first, "ILU({fill})");
        assert_eq!(held(&sys), before, "ILU({fill})");
    }
}

/// P_x as the system assembles it, densely: (row, column) → value over active indices.
fn assembled(sys: &StateSystem) -> std::collections::BTreeMap<(usize, usize), f64> {
    let mut out = std::collections::BTreeMap::new();
    for i in 0..sys.n() {
        for (e, &j) in (sys.row_ptr[i]..sys.row_ptr[i + 1]).zip(sys.row_cols(i)) {
            out.insert((i, j as usize), sys.p[e]);
        }
    }
    out
}

/// The slots of the MDP's transitions, kept as offsets into the rows (rows of fewer than
/// 255 columns) or as slots (a longer row): both give P_x(s, s') = Σ_a x(s, a) T(s, a, s')
/// over the active states, summed in the transitions' order, and the active target of
/// each transition; and so do the weights given by the rows of the active states in
/// order ([`RowIndex::Range`]), for the whole system and for one block.
#[test]
fn transition_slots_as_offsets_or_slots_give_p_x() {
    // A hub that leads to 300 states, each leading back, and a state (inactive) that
    // leads to all: the hub's row has 301 columns.
    let hub_mdp = |n: usize| {
        let mut b = MdpBuilder::new(vec!["a".into(), "b".into()]);
        for i in 0..n + 2 {
            b.add_state(&format!("s{i}"), &[]);
        }
        let succ: Vec<(StateId, f64)> =
            (1..=n).map(|i| (StateId(i as u32), 1.0 / n as f64)).collect();
        b.add_row(StateId(0), ActionId(0), &succ);
        b.add_row(StateId(0), ActionId(1), &[(StateId(0), 0.5), (StateId(n as u32 + 1), 0.5)]);
        for i in 1..=n {
            let back = [(StateId(0), 0.6), (StateId(((i % n) + 1) as u32), 0.4)];
            b.add_row(StateId(i as u32), ActionId(0), &back);
        }
        b.set_terminal(StateId(n as u32 + 1));
        b.set_initial(StateId(0));
        b.build().unwrap()
    };
    for (mdp, long) in [(grid(6), false), (hub_mdp(20), false), (hub_mdp(300), true)] {
        let active = non_terminal(&mdp);
        let mut sys = StateSystem::new(&mdp, &active, 0.9, &SolverOptions::default()).unwrap();
        assert_eq!(matches!(*sys.trans_slot, TransSlots::Slot(_)), long);
        let x: Vec<f64> = (0..mdp.n_rows()).map(|r| 0.1 + ((r * 13) % 9) as f64 / 10.0).collect();
        sys.set_weights(&mdp, &x).unwrap();
        let pos = |s: usize| (0..sys.n()).find(|&p| sys.state(p) == s);
        let mut want = std::collections::BTreeMap::new();
        for p in 0..sys.n() {
            want.insert((p, p), 0.0);
            for r in mdp.rows(sys.state(p)) {
                let (ts, ps) = mdp.transitions(r);
                for (k, (&t, &pr)) in ts.iter().zip(ps).enumerate() {
                    let target = pos(t as usize);
                    let index = mdp.row_ptr()[r] + k;
                    assert_eq!(sys.transition_target(p, index), target);
                    if let Some(q) = target {
                        *want.entry((p, q)).or_insert(0.0) += x[r] * pr;
                    }
                }
            }
        }
        assert_eq!(assembled(&sys), want, "long rows: {long}");
        let local = |range: Range<usize>| -> Vec<f64> {
            range.flat_map(|p| mdp.rows(sys.state(p))).map(|r| x[r]).collect()
        };
        let (all, last) = (local(0..sys.n()), sys.blocks.len() - 1);
        let block = local(sys.block_range(last));
        let mut other = StateSystem::new(&mdp, &active, 0.9, &SolverOptions::default()).unwrap();
        other.set_weights_indexed(&mdp, &all, None, RowIndex::Range).unwrap();
        assert_eq!(assembled(&other), want, "long rows: {long}, by the active rows");
        let mut one = StateSystem::new(&mdp, &active, 0.9, &SolverOptions::default()).unwrap();
        one.set_block_weights(last, &mdp, &block, None).unwrap();
        let in_last = |&(i, _): &(usize, usize)| one.block_range(last).contains(&i);
        let got: Vec<_> = assembled(&one).into_iter().filter(|(k, _)| in_last(k)).collect();
        let want: Vec<_> = want.into_iter().filter(|(k, _)| in_last(k)).collect();
        assert_eq!(got, want, "long rows: {long}, one block");
    }
}

#[test]
fn adjoint_blocks_from_the_bicgstab_size_agree_with_lu_and_go_on_from_bicgstab() {
    // The transposed ȳ system (α = 1) of a grid: GMRES first (the default below
    // `adjoint_bicgstab_min`), BiCGSTAB first (the minimum at 0), and BiCGSTAB stopped
    // after two iterations with GMRES going on from its iterate. All agree with the LU,
    // and GMRES from BiCGSTAB's iterate needs fewer iterations than GMRES from the
    // right-hand side (it would need as many, had it started over).
    let mdp = grid(15);
    let active = non_terminal(&mdp);
    let pi = policy_like(&mdp);
    let solve = |opts: SolverOptions| {
        let mut sys = StateSystem::new(&mdp, &active, 1.0, &opts).unwrap();
        sys.set_weights(&mdp, &pi).unwrap();
        let mut z: Vec<f64> = (0..sys.n()).map(|i| ((i * 31) % 7) as f64 * 0.1).collect();
        sys.solve_transpose(&mut z, Solve::ONE, &mut NoHooks).unwrap();
        (z, sys.stats().iterations, sys.stats().n_fallbacks)
    };
    let iterative = SolverOptions { method: LinearMethod::Iterative, ..Default::default() };
    let (exact, _, _) =
        solve(SolverOptions { method: LinearMethod::Direct, band_max: 0, ..Default::default() });
    let (gmres, its_gmres, fb_gmres) = solve(iterative.clone());
    let (bicg, _, fb_bicg) = solve(SolverOptions { adjoint_bicgstab_min: 0, ..iterative.clone() });
    let (cont, its_cont, fb_cont) = solve(SolverOptions {
        adjoint_bicgstab_min: 0,
        adjoint_bicgstab_iters: 2,
        ..iterative.clone()
    });
    for (z, name) in [(&gmres, "GMRES"), (&bicg, "BiCGSTAB"), (&cont, "BiCGSTAB then GMRES")] {
        for (a, b) in exact.iter().zip(z) {
            assert!((a - b).abs() < 1e-7 * (1.0 + a.abs()), "{name}: {a} vs {b}");
        }
    }
    assert_eq!((fb_gmres, fb_bicg), (0, 0));
    assert_eq!(fb_cont, 1, "BiCGSTAB stopped at its limit, GMRES after it");
    assert!(its_gmres > 2, "GMRES took {its_gmres} iterations");
    assert!(
        its_cont - 2 < its_gmres,
        "GMRES after BiCGSTAB: {} iterations, alone {its_gmres}",
        its_cont - 2
    );
}

#[test]
fn work_counts_are_the_krylov_methods_products_and_preconditioner_applications() {
    // One iterative block of n = 224 states: GMRES(30) on the transposed ȳ system (one
    // cycle: a product for its residual, then a preconditioner application and a product
    // an iteration, the update's application and the final residual's product), and
    // BiCGSTAB forward on the discounted one (two of each an iteration, the last maybe
    // half, beside the first residual and the confirmations). The counts are rows, the
    // same in a second identical solve; a direct block counts none.
    let mdp = grid(15);
    let active = non_terminal(&mdp);
    let pi = policy_like(&mdp);
    let solve = |method: LinearMethod, alpha: f64, transpose: bool| {
        let opts = SolverOptions { method, band_max: 0, ..Default::default() };
        let mut sys = StateSystem::new(&mdp, &active, alpha, &opts).unwrap();
        sys.set_weights(&mdp, &pi).unwrap();
        let mut z: Vec<f64> = (0..sys.n()).map(|i| ((i * 31) % 7) as f64 * 0.1).collect();
        if transpose {
            sys.solve_transpose(&mut z, Solve::ONE, &mut NoHooks).unwrap();
        } else {
            sys.solve(&mut z, Solve::ONE).unwrap();
        }
        let st = sys.stats().clone();
        (st.n_iterative, st.largest_block as u64, st.iterations as u64, st)
    };
    let (blocks, n, its, st) = solve(LinearMethod::Iterative, 1.0, true);
    assert_eq!((blocks, n), (1, 224));
    assert!((1..30).contains(&its), "GMRES took {its} iterations, not one cycle");
    assert_eq!(st.product_rows, (its + 2) * n, "GMRES products after {its} iterations");
    assert_eq!(st.precondition_rows, (its + 1) * n, "GMRES applications after {its} iterations");
    let again = solve(LinearMethod::Iterative, 1.0, true).3;
    assert_eq!(
        (again.product_rows, again.precondition_rows),
        (st.product_rows, st.precondition_rows)
    );

    let (blocks, n, its, st) = solve(LinearMethod::Iterative, 0.9, false);
    assert_eq!((blocks, n), (1, 224));
    assert!(its >= 1, "BiCGSTAB took {its} iterations");
    let (products, applications) = (st.product_rows / n, st.precondition_rows / n);
    assert_eq!(st.product_rows % n, 0);
    assert!((2 * its..=2 * its + 2).contains(&products), "{products} products in {its} iterations");
    assert!(
        (2 * its - 1..=2 * its).contains(&applications),
        "{applications} applications in {its} iterations"
    );

    let direct = solve(LinearMethod::Direct, 0.9, false).3;
    assert_eq!((direct.n_iterative, direct.product_rows, direct.precondition_rows), (0, 0, 0));
}
