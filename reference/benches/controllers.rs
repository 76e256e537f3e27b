//! Criterion: the full controller from state to command, generated (f64, f32) against
//! hand-written against num-dual, each on the same 64 varied inputs; groups `*_all` time every
//! output, the Lyapunov diagnostics V and V̇ included.

use criterion::{criterion_group, criterion_main, Criterion};
use slung_reference::bench::{Case, Prepared, Timed};
use std::hint::black_box;

fn controllers(c: &mut Criterion) {
    for timed in [Timed::Command, Timed::AllOutputs] {
        for case in Case::ALL {
            let p =
                Prepared::new(case, timed, 64).expect("the benchmark cases use the thesis's sets");
            let name = match timed {
                Timed::Command => case.name().to_string(),
                Timed::AllOutputs => format!("{}_all", case.name()),
            };
            let mut group = c.benchmark_group(name);
            let n = p.len();
            group.bench_function("generated_f64", |b| {
                b.iter(|| (0..n).map(|i| p.generated_f64(black_box(i))).sum::<f64>())
            });
            group.bench_function("generated_f32", |b| {
                b.iter(|| (0..n).map(|i| p.generated_f32(black_box(i))).sum::<f64>())
            });
            group.bench_function("hand", |b| {
                b.iter(|| (0..n).map(|i| p.hand(black_box(i))).sum::<f64>())
            });
            group.bench_function("num_dual", |b| {
                b.iter(|| (0..n).map(|i| p.num_dual(black_box(i))).sum::<f64>())
            });
            group.finish();
        }
    }
}

criterion_group!(benches, controllers);
criterion_main!(benches);
