//! Building the product M × A_φ for generated N×N grid tasks (N = 10, 100, 300) with the
//! paper's specification; the aim is under a second at N = 300.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use mdp::{GridTaskGen, Product};
use std::hint::black_box;

fn bench_product(c: &mut Criterion) {
    let mut group = c.benchmark_group("product");
    group.sample_size(10);
    for n in [10usize, 100, 300] {
        let generated =
            GridTaskGen { n, seed: 1, obstacle_fraction: 0.1 }.generate().expect("generated task");
        let base = generated.grid.to_mdp().expect("grid mdp");
        let formula = generated.task.formula.clone();
        let opts = ltl::BuildOptions::default();
        let p = Product::build(&base, &formula, &opts).expect("product");
        eprintln!(
            "N = {n}: {} base states, {} product states, {} rows, {} transitions",
            base.n_states(),
            p.n_states(),
            p.mdp().n_rows(),
            p.mdp().n_transitions()
        );
        group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| Product::build(black_box(&base), &formula, &opts).expect("product"))
        });
    }
    group.finish();
}

criterion_group!(benches, bench_product);
criterion_main!(benches);
