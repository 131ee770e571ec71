//! Criterion benchmarks of the solvers: one full objective-and-gradient evaluation (Q, ȳ
//! and the adjoint gradient of J = −Σ_D log π − μ Σ_{S̄_I} ȳ) on the paper's task, and
//! Q + dQ/dθ, ȳ + dȳ/dθ and the full evaluation on generated grids (N = 10, 50).
//! `cargo xtask bench-solvers` covers the large sizes and peak memory.

use criterion::{Criterion, criterion_group, criterion_main};
use solvers::{
    Assembly, DjDy, EvalOptions, Evaluator, Features, GradientMode, GradientRequest, Target,
};
use std::hint::black_box;
use std::path::Path;

const THETA: [f64; 5] = [2.0, 1.0, 0.5, 1.5, 0.3];

/// k = 5 features: −1 (time), P(enter accepting), −P(enter red), two fixed hashes.
fn features(product: &mdp::Product) -> Features {
    let pm = product.mdp();
    let names = ["time", "accept", "red", "rand1", "rand2"].map(String::from).to_vec();
    let rows = (0..pm.n_rows()).map(|r| {
        let (t, p) = pm.transitions(r);
        let hit = |f: &dyn Fn(usize) -> bool| -> f64 {
            t.iter().zip(p).filter(|(s, _)| f(**s as usize)).map(|x| x.1).sum()
        };
        let acc = hit(&|s| product.is_accepting(s));
        let red = hit(&|s| pm.has_label(s, "r"));
        let h = (r as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        let mut e = vec![(0, -1.0), (1, acc), (2, -red)];
        if h % 3 == 0 {
            e.push((3, (h >> 40) as f64 / (1u64 << 24) as f64));
        }
        if (h >> 8) % 3 == 0 {
            e.push((4, ((h >> 16) & 0xFFFF) as f64 / 65536.0));
        }
        e
    });
    Features::from_rows(names, rows).expect("valid features")
}

fn grid_product(n: usize) -> mdp::Product {
    let g = mdp::GridTaskGen { n, seed: 1, obstacle_fraction: 0.1 }.generate().expect("a task");
    let m = g.grid.to_mdp().expect("an MDP");
    let init: Vec<mdp::StateId> = (0..m.n_states())
        .filter(|&s| !m.has_label(s, "r") && !m.has_label(s, "y"))
        .map(|s| mdp::StateId(s as u32))
        .collect();
    let m = m.with_initial(&init).expect("initial states");
    mdp::Product::build(&m, mdp::generator::PAPER_FORMULA, &ltl::BuildOptions::default())
        .expect("a product")
}

fn paper_product() -> mdp::Product {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/paper/task.ron");
    let task = mdp::Task::load(&path).expect("the paper task loads");
    task.product(&ltl::BuildOptions::default()).expect("its product")
}

/// J and ∇J at θ: Q, ȳ, one adjoint solve per system (ȳ, then ψ, then φ).
fn full(ev: &mut Evaluator<'_>, f: &Features, theta: &[f64], demo: &[usize], mu: f64) -> Vec<f64> {
    let pm = ev.mdp();
    let sol = ev.solve_q(&f.reward(theta)).expect("Q converges");
    let mut dj_dq = vec![0.0; pm.n_rows()];
    for &row in demo {
        dj_dq[row] -= 1.0;
        for a in pm.rows(pm.row_state(row)) {
            dj_dq[a] += sol.pi[a];
        }
    }
    let mut dj_dy = vec![0.0; pm.n_states()];
    for s in pm.initial() {
        dj_dy[s] = -mu;
    }
    let request = GradientRequest {
        features: f,
        mode: GradientMode::Exact,
        dj_dq: &dj_dq,
        dj_dy: DjDy::Constant(&dj_dy),
        assembly: Assembly::AdjointSequential,
    };
    ev.gradient(&sol, &request).expect("the adjoint solves").1
}

fn bench(c: &mut Criterion) {
    faer::set_global_parallelism(faer::Par::Seq);
    let mut cases = vec![("paper".to_string(), paper_product())];
    for n in [10, 50] {
        cases.push((format!("grid{n}"), grid_product(n)));
    }
    for (name, product) in &cases {
        let pm = product.mdp();
        let f = features(product);
        let demo: Vec<usize> =
            (0..pm.n_states()).step_by(37).filter_map(|s| pm.rows(s).next()).collect();
        let mut ev = Evaluator::new(
            pm,
            0.9,
            Some(Target::new(product.accepting(), product.reach())),
            EvalOptions::default(),
        )
        .expect("an evaluator");
        let mut step = 0.0;
        c.bench_function(&format!("full_eval/{name}"), |b| {
            b.iter(|| {
                // A new θ each time, as in an optimiser: no factorisation is reused.
                step += 1e-9;
                let mut theta = THETA;
                theta[4] += step;
                black_box(full(&mut ev, &f, &theta, &demo, 0.01))
            })
        });
        if name == "paper" {
            continue;
        }
        let r = f.reward(&THETA);
        c.bench_function(&format!("q_dq/{name}"), |b| {
            b.iter(|| {
                let sol = ev.solve_q(&r).expect("Q converges");
                black_box(ev.dq_dtheta(&sol, &f, GradientMode::Exact).expect("dQ solves"))
            })
        });
        let sol = ev.solve_q(&r).expect("Q converges");
        let dq = ev.dq_dtheta(&sol, &f, GradientMode::Exact).expect("dQ solves");
        let (pi_a, mut pi_b) = (sol.pi.clone(), sol.pi.clone());
        pi_b[0] = f64::from_bits(pi_b[0].to_bits() + 1);
        let mut flip = false;
        c.bench_function(&format!("y_dy/{name}"), |b| {
            b.iter(|| {
                // Alternate two policies so that every iteration refactorises.
                flip = !flip;
                let pi = if flip { &pi_b } else { &pi_a };
                let y = ev.y_bar(pi).expect("ȳ solves");
                black_box(ev.dy_dtheta(pi, &y, &dq).expect("dȳ solves"))
            })
        });
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = bench
}
criterion_main!(benches);
