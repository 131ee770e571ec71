//! Construction time of the minimal DFA: `F p1 & … & F pn` (2^n states, 2^n letters) for
//! n = 4…12, and the paper's specification.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use ltl::{BuildOptions, Dfa};
use std::hint::black_box;

fn conjunction(n: usize) -> String {
    (1..=n).map(|i| format!("F p{i}")).collect::<Vec<_>>().join(" & ")
}

fn bench(c: &mut Criterion) {
    let opts = BuildOptions::default();
    let mut g = c.benchmark_group("conjunction_of_eventualities");
    g.sample_size(10);
    for n in 4..=12 {
        let f = conjunction(n);
        g.bench_with_input(BenchmarkId::from_parameter(n), &f, |b, f| {
            b.iter(|| Dfa::build(black_box(f), &opts).map(|d| d.n_states()))
        });
    }
    g.finish();
    let paper = "(r | y) | ((!r U y) & (!y U g1) & (!y U g2))";
    c.bench_function("paper_specification", |b| {
        b.iter(|| Dfa::build(black_box(paper), &opts).map(|d| d.n_states()))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
