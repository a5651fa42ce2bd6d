//! Criterion benchmarks of the interactive update through `Pipeline::update` (the
//! python-control comparison workload of `aeroservo::bench`): `cargo bench --bench update`.
//!
//! * `update` — the full update, a fresh pipeline (everything recomputed, as the python script);
//! * `slider_update` — one pipeline, one slider moved per update (k22, kcf, k11, p, ρ, q_ltr in
//!   turn), only the stages it feeds recomputed;
//! * `app_slider_update` — the same with the app's own grids and step responses.

use std::hint::black_box;

use aeroservo::bench::{slider_inputs, Workload};
use criterion::{criterion_group, criterion_main, Criterion};

fn update(c: &mut Criterion) {
    let w = Workload::paper();
    c.bench_function("update", |b| {
        b.iter(|| black_box(w.update()).is_ok());
    });
    for (name, w) in [("slider_update", w), ("app_slider_update", Workload::app())] {
        let mut p = w.pipeline();
        let mut i = 0usize;
        c.bench_function(name, |b| {
            b.iter(|| {
                i += 1;
                black_box(p.update(&w.model, &slider_inputs(&w.inputs, i))).is_ok()
            });
        });
    }
}

criterion_group!(benches, update);
criterion_main!(benches);
