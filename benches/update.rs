//! Criterion benchmark of one interactive update (the python-control comparison workload of
//! `aeroservo::bench`): `cargo bench --bench update`.

use std::hint::black_box;

use aeroservo::bench::Workload;
use criterion::{criterion_group, criterion_main, Criterion};

fn update(c: &mut Criterion) {
    let w = Workload::paper();
    c.bench_function("update", |b| {
        b.iter(|| black_box(w.update()).is_ok());
    });
}

criterion_group!(benches, update);
criterion_main!(benches);
