//! Criterion benchmark of the design-map sweep: the classical map on a 64×64 grid × 512
//! frequencies, CPU path (f64, rayon) and GPU path (f32 WGSL compute) when an adapter exists.

use aeroservo::core::design::map::{sweep_cpu_with_plant, MapAxis, MapDesign, MapSpec};
use aeroservo::core::design::model::Model;
use aeroservo::core::design::plant::PlantAnalysis;
use aeroservo::gpu::device::GpuContext;
use aeroservo::gpu::map::GpuMapper;
use criterion::{criterion_group, criterion_main, Criterion};

fn bench_map(c: &mut Criterion) {
    let model = Model::elastic_transport();
    let plant = PlantAnalysis::new(&model).expect("plant analysis");
    let spec = MapSpec::new(
        MapDesign::Classical,
        MapAxis::parse("k22:0.003:0.2:64").expect("axis"),
        MapAxis::parse("k11:-0.2:-0.004:64").expect("axis"),
    );
    let mut g = c.benchmark_group("map_64x64x512");
    g.sample_size(10);
    g.bench_function("cpu", |b| {
        b.iter(|| sweep_cpu_with_plant(&plant, &model, &spec, None).expect("cpu map"))
    });
    match GpuContext::new_blocking() {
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
