//! Criterion benchmarks of the interactive update (the python-control comparison workload of
//! `aeroservo::bench`): `cargo bench --bench update`.
//!
//! * `update` — the full update, everything recomputed (what the python script does);
//! * `slider_update` — one slider moved per update (k22, kcf, k11, p, ρ, q_ltr in turn), only
//!   what it changes recomputed (what the studio does).

use std::hint::black_box;

use aeroservo::bench::{slider_inputs, Cache, Workload};
use criterion::{criterion_group, criterion_main, Criterion};

fn update(c: &mut Criterion) {
    let w = Workload::paper();
    c.bench_function("update", |b| {
        b.iter(|| black_box(w.update_timed()).is_ok());
    });
    let mut cache = Cache::default();
    let mut i = 0usize;
    c.bench_function("slider_update", |b| {
        b.iter(|| {
            i += 1;
            black_box(w.update_cached(&slider_inputs(&w.inputs, i), &mut cache)).is_ok()
        });
    });
}

criterion_group!(benches, update);
criterion_main!(benches);
