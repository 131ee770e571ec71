//! Shared helpers of the solver tests: random small MDPs, an independent dense solver and
//! an independent reachability search.
#![allow(dead_code, missing_docs)]

use mdp::{ActionId, Mdp, MdpBuilder, StateId};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use solvers::Features;

/// A random MDP with `n` states, up to 3 actions a state, sparse rows, some terminal
/// states, some self-loops; the last `n_acc` states are terminal "accepting" states and
/// state `n - n_acc - 1` is a closed non-accepting class (it only loops on itself).
pub fn random_mdp(seed: u64, n: usize, n_acc: usize) -> Mdp {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut b = MdpBuilder::new(vec!["a".into(), "b".into(), "c".into()]);
    for i in 0..n {
        b.add_state(&format!("s{i}"), &[]);
    }
    let trap = n - n_acc - 1;
    for i in 0..n {
        let s = StateId(i as u32);
        if i >= n - n_acc {
            b.set_terminal(s);
            continue;
        }
        if i == trap {
            b.add_row(s, ActionId(0), &[(s, 1.0)]);
            b.add_row(s, ActionId(1), &[(s, 1.0)]);
            continue;
        }
        let n_act = rng.random_range(1..=3);
        for a in 0..n_act {
            let n_t = rng.random_range(1..=3);
            let mut ts: Vec<(StateId, f64)> = Vec::new();
            let mut total = 0.0;
            for _ in 0..n_t {
                let t = if rng.random_bool(0.3) { i } else { rng.random_range(0..n) };
                let w = rng.random_range(0.1..1.0);
                total += w;
                ts.push((StateId(t as u32), w));
            }
            let mut merged: Vec<(StateId, f64)> = Vec::new();
            for (t, w) in ts {
                match merged.iter_mut().find(|(u, _)| *u == t) {
                    Some(e) => e.1 += w / total,
                    None => merged.push((t, w / total)),
                }
            }
            // Renormalise exactly.
            let sum: f64 = merged.iter().map(|e| e.1).sum();
            let last = merged.len() - 1;
            let partial: f64 = merged[..last].iter().map(|e| e.1 / sum).sum();
            for e in merged.iter_mut().take(last) {
                e.1 /= sum;
            }
            merged[last].1 = 1.0 - partial;
            b.add_row(s, ActionId(a), &merged);
        }
    }
    b.set_initial(StateId(0));
    b.build().expect("a valid random MDP")
}

/// Accepting = the last `n_acc` states.
pub fn accepting(mdp: &Mdp, n_acc: usize) -> Vec<bool> {
    let n = mdp.n_states();
    (0..n).map(|s| s >= n - n_acc).collect()
}

/// Reach(target) by a plain fixed-point over the transition lists.
pub fn reach(mdp: &Mdp, target: &[bool]) -> Vec<bool> {
    let mut r = target.to_vec();
    loop {
        let mut changed = false;
        for s in 0..mdp.n_states() {
            if r[s] {
                continue;
            }
            if mdp.rows(s).any(|row| mdp.transitions(row).0.iter().any(|&t| r[t as usize])) {
                r[s] = true;
                changed = true;
            }
        }
        if !changed {
            return r;
        }
    }
}

/// A ȳ task: [`random_mdp`] with its last `n_acc` states accepting, the accepting
/// states and Reach of them.
pub fn random_target_task(seed: u64, n: usize, n_acc: usize) -> (Mdp, Vec<bool>, Vec<bool>) {
    let mdp = random_mdp(seed, n, n_acc);
    let acc = accepting(&mdp, n_acc);
    let rch = reach(&mdp, &acc);
    (mdp, acc, rch)
}

/// Eq. (5) written densely over the transient states (those that can reach acceptance,
/// are not accepting and are not terminal): returns those states, the matrix I − P_π
/// restricted to them and the one-step probability b of entering acceptance.
pub fn dense_y_bar_system(
    mdp: &Mdp,
    pi: &[f64],
    acc: &[bool],
    rch: &[bool],
) -> (Vec<usize>, Vec<Vec<f64>>, Vec<f64>) {
    let tr: Vec<usize> =
        (0..mdp.n_states()).filter(|&s| rch[s] && !acc[s] && !mdp.is_terminal(s)).collect();
    let idx = |s: usize| tr.iter().position(|&t| t == s);
    let mut a = vec![vec![0.0; tr.len()]; tr.len()];
    let mut b = vec![0.0; tr.len()];
    for (i, &s) in tr.iter().enumerate() {
        a[i][i] += 1.0;
        for row in mdp.rows(s) {
            let (t, p) = mdp.transitions(row);
            for (&s2, &pr) in t.iter().zip(p) {
                let w = pi[row] * pr;
                if acc[s2 as usize] {
                    b[i] += w;
                } else if let Some(j) = idx(s2 as usize) {
                    a[i][j] -= w;
                }
            }
        }
    }
    (tr, a, b)
}

/// Random features, k columns, about half the entries nonzero.
pub fn random_features(seed: u64, mdp: &Mdp, k: usize) -> Features {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0xfeed);
    let rows: Vec<Vec<(usize, f64)>> = (0..mdp.n_rows())
        .map(|_| {
            let mut row = Vec::new();
            for j in 0..k {
                if rng.random_bool(0.6) {
                    row.push((j, rng.random_range(-1.0..1.0)));
                }
            }
            row
        })
        .collect();
    Features::from_rows((0..k).map(|j| format!("f{j}")).collect(), rows).expect("valid features")
}

pub fn random_theta(seed: u64, k: usize, scale: f64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0xbeef);
    (0..k).map(|_| rng.random_range(-scale..scale)).collect()
}

/// The derivative of `f` at 0 by Ridders' method (Numerical Recipes' `dfridr`): central
/// differences from step `h0` down by factors of 1.4, extrapolated in a Neville tableau.
/// Returns the estimate and the method's own error estimate: the tableau's disagreement,
/// which grows where rounding noise or a nearby kink (a jump between fixed points) spoils
/// the differences.
pub fn ridders(mut f: impl FnMut(f64) -> f64, h0: f64) -> (f64, f64) {
    const CON: f64 = 1.4;
    const CON2: f64 = CON * CON;
    const NTAB: usize = 10;
    const SAFE: f64 = 2.0;
    let mut central = |h: f64| (f(h) - f(-h)) / (2.0 * h);
    let mut a = [[0.0f64; NTAB]; NTAB];
    let mut h = h0;
    a[0][0] = central(h);
    let (mut ans, mut err) = (a[0][0], f64::INFINITY);
    for i in 1..NTAB {
        h /= CON;
        a[0][i] = central(h);
        let mut fac = CON2;
        for j in 1..=i {
            a[j][i] = (a[j - 1][i] * fac - a[j - 1][i - 1]) / (fac - 1.0);
            fac *= CON2;
            let errt = (a[j][i] - a[j - 1][i]).abs().max((a[j][i] - a[j - 1][i - 1]).abs());
            if errt <= err {
                err = errt;
                ans = a[j][i];
            }
        }
        if (a[i][i] - a[i - 1][i - 1]).abs() >= SAFE * err {
            break;
        }
    }
    (ans, err)
}

/// Solves A x = b densely by Gaussian elimination with partial pivoting.
pub fn dense_solve(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Vec<f64> {
    let n = b.len();
    for c in 0..n {
        let p = (c..n).max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs())).unwrap();
        a.swap(c, p);
        b.swap(c, p);
        for i in c + 1..n {
            let f = a[i][c] / a[c][c];
            for j in c..n {
                a[i][j] -= f * a[c][j];
            }
            b[i] -= f * b[c];
        }
    }
    let mut x = vec![0.0; n];
    for i in (0..n).rev() {
        let s: f64 = (i + 1..n).map(|j| a[i][j] * x[j]).sum();
        x[i] = (b[i] - s) / a[i][i];
    }
    x
}

/// The product of a fixture task, `rel` from the repository's root (such as
/// `fixtures/paper/task.ron`), with the default DFA options.
pub fn task_product(rel: &str) -> mdp::Product {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(rel);
    let task = mdp::Task::load(&path).expect("the fixture loads");
    task.product(&ltl::BuildOptions::default()).expect("the product builds")
}

/// The product of the paper's task (fixtures/paper/task.ron).
pub fn paper_product() -> mdp::Product {
    task_product("fixtures/paper/task.ron")
}

/// The target of ȳ on a product: its accepting states, and the states that reach them.
pub fn target_of(product: &mdp::Product) -> solvers::Target<'_> {
    solvers::Target::new(product.accepting(), product.reach())
}

/// ∂J/∂ȳ of J = w·Σ_{s ∈ S_I} ȳ(s): `w` on the initial states of `mdp`, 0 elsewhere.
pub fn dj_dy_initial(mdp: &Mdp, w: f64) -> Vec<f64> {
    let mut dj_dy = vec![0.0; mdp.n_states()];
    mdp.initial().for_each(|s| dj_dy[s] = w);
    dj_dy
}
