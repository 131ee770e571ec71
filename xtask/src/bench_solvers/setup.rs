//! What every phase measures on: the product of a size, its k = 5 features, the set D of
//! the J_mle-like term, and the timer.

use super::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use solvers::Features;
use std::time::Instant;

/// Fastest of `reps` runs of `f` and the peak memory while they ran, after an even number
/// of untimed calls over at least 0.3 s (the first may build caches).
pub(super) fn measure<T>(
    reps: usize,
    mut f: impl FnMut() -> anyhow::Result<T>,
) -> anyhow::Result<(f64, f64)> {
    crate::reset_peak();
    // Untimed calls for at least 0.3 s first: the first phase measured in a process (the
    // paper's Q with dQ/dθ) came out 1.2–1.3 ms in three table runs against 0.75–0.85 ms
    // alone, as if the machine took that long to come up to speed. An even number of
    // them, so that a closure alternating between two calls (phase (d)'s θ ± 0.005)
    // begins its timed calls with the same one on every run.
    let warm_up = Instant::now();
    f()?;
    let mut calls = 1;
    while warm_up.elapsed().as_secs_f64() < 0.3 || calls % 2 == 1 {
        f()?;
        calls += 1;
    }
    let mut best = f64::INFINITY;
    for _ in 0..reps {
        let t = Instant::now();
        std::hint::black_box(f()?);
        best = best.min(t.elapsed().as_secs_f64());
    }
    Ok((best, crate::peak_rss()))
}

/// k = 5 sparse features of a product row: −1 everywhere (time), the probability of
/// entering an accepting state, of entering a red cell (negated), and two pseudo-random
/// sparse features (uniform in [0, 1) on about a third of the rows each, drawn row by row
/// from `ChaCha8Rng::seed_from_u64(SEED)`).
pub(super) fn bench_features(product: &mdp::Product) -> anyhow::Result<Features> {
    let pm = product.mdp();
    let mut rng = ChaCha8Rng::seed_from_u64(SEED);
    let red: Vec<bool> = (0..pm.n_states()).map(|s| pm.has_label(s, "r")).collect();
    let names = ["time", "accept", "red", "rand1", "rand2"].map(String::from).to_vec();
    let rows = (0..pm.n_rows()).map(|r| {
        let (t, p) = pm.transitions(r);
        let acc: f64 =
            t.iter().zip(p).filter(|(s, _)| product.is_accepting(**s as usize)).map(|x| x.1).sum();
        let bad: f64 = t.iter().zip(p).filter(|(s, _)| red[**s as usize]).map(|x| x.1).sum();
        let mut e = vec![(0, -1.0), (1, acc), (2, -bad)];
        for j in [3, 4] {
            if rng.random_ratio(1, 3) {
                e.push((j, rng.random::<f64>()));
            }
        }
        e
    });
    // `from_rows` takes the rows in order: the draws are the same on every run.
    Ok(Features::from_rows(names, rows)?)
}

/// The pseudo-random set D of the benchmark's J_mle-like term: about one state in 50
/// that has rows, each with one of its rows, drawn from `ChaCha8Rng` on stream 1.
pub(super) fn demonstrated_rows(pm: &mdp::Mdp) -> Vec<usize> {
    let mut rng = ChaCha8Rng::seed_from_u64(SEED);
    rng.set_stream(1);
    let mut rows = Vec::new();
    for s in (0..pm.n_states()).filter(|&s| !pm.rows(s).is_empty()) {
        if rng.random_ratio(1, 50) {
            rows.push(rng.random_range(pm.rows(s)));
        }
    }
    rows
}

/// The product of size `n`: the paper's task for 0, else the generated N×N grid with the
/// paper's S_I (every cell neither red nor yellow) and φ_cs.
pub(super) fn bench_product(n: usize) -> anyhow::Result<mdp::Product> {
    if n == 0 {
        let path = crate::workspace_root().join("fixtures/paper/task.ron");
        let task = mdp::Task::load(&path).with_context(|| format!("loading {}", path.display()))?;
        return Ok(task.product(&ltl::BuildOptions::default())?);
    }
    let generated = mdp::GridTaskGen { n, seed: SEED, obstacle_fraction: OBSTACLES }.generate()?;
    let grid_mdp = generated.grid.to_mdp()?;
    let s_init: Vec<mdp::StateId> = (0..grid_mdp.n_states())
        .filter(|&s| !grid_mdp.has_label(s, "r") && !grid_mdp.has_label(s, "y"))
        .map(|s| mdp::StateId(s as u32))
        .collect();
    let grid_mdp = grid_mdp.with_initial(&s_init)?;
    Ok(mdp::Product::build(
        &grid_mdp,
        mdp::generator::PAPER_FORMULA,
        &ltl::BuildOptions::default(),
    )?)
}
