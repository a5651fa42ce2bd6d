//! Criterion benchmark of the design-map sweep: the classical map of the paper model on a
//! 64×64 grid × 512 frequencies and of the 96-state model (`assets/models/elastic_transport_96.toml`)
//! on 128×128 × 512 (issue #15's size; ≈ 10 s per run here, so `cargo bench --bench map --
//! map_64` skips it), CPU path (f64, rayon) and GPU path (f32 WGSL compute) when an adapter
//! exists.

use aeroservo::core::design::map::{sweep_cpu_with_plant, MapAxis, MapDesign, MapSpec};
use aeroservo::core::design::model::Model;
use aeroservo::core::design::plant::PlantAnalysis;
use aeroservo::gpu::device::GpuContext;
use aeroservo::gpu::map::GpuMapper;
use criterion::{criterion_group, criterion_main, Criterion};

fn bench_map(c: &mut Criterion) {
    let big = Model::load(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/assets/models/elastic_transport_96.toml"
    )))
    .expect("96-state model");
    for (name, model, n) in [
        ("map_64x64x512", Model::elastic_transport(), 64),
        ("map96_128x128x512", big, 128),
    ] {
        bench_case(c, name, &model, n);
    }
}

fn bench_case(c: &mut Criterion, name: &str, model: &Model, n: usize) {
    let model = model.clone();
    let plant = PlantAnalysis::new(&model).expect("plant analysis");
    let spec = MapSpec::new(
        MapDesign::Classical,
        MapAxis::parse(&format!("k22:0.003:0.2:{n}")).expect("axis"),
        MapAxis::parse(&format!("k11:-0.2:-0.004:{n}")).expect("axis"),
    );
    let mut g = c.benchmark_group(name);
    g.sample_size(10);
    g.bench_function("cpu", |b| {
        b.iter(|| sweep_cpu_with_plant(&plant, &model, &spec, None).expect("cpu map"))
    });
    match GpuContext::new_blocking() {
        // A software rasteriser takes ≈ 45 s per 96-state map (lavapipe is no measure of a
        // GPU; `tests/map.rs` checks its answers): only the paper model's case runs there.
        Ok(gpu) if gpu.is_software() && n > 64 => {
            println!(
                "{name}: GPU case skipped on the software adapter {}",
                gpu.describe()
            )
        }
        Ok(gpu) => {
            let mapper = GpuMapper::new(&gpu).expect("pipelines");
            let name = format!("gpu ({})", gpu.describe());
            g.bench_function(name, |b| {
                b.iter(|| mapper.sweep(&gpu, &plant, &model, &spec).expect("gpu map"))
            });
        }
        Err(e) => println!("no GPU adapter ({e}): GPU bench skipped"),
    }
    g.finish();
}

criterion_group!(benches, bench_map);
criterion_main!(benches);
