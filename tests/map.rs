//! Design-map tests: shader validation (naga), CPU vs the `report` pipeline, CPU vs GPU
//! (lavapipe in CI), and the `aeroservo map` command.

use std::process::Command;

use aeroservo::core::design::classical::{
    design_classical, ClassicalGains, LocusRanges, SweepOptions,
};
use aeroservo::core::design::map::{
    sweep_cpu, ClassicalMapData, DesignMap, MapAxis, MapDesign, MapSpec,
};
use aeroservo::core::design::model::Model;
use aeroservo::core::design::plant::PlantAnalysis;
use aeroservo::gpu::device::GpuContext;
use aeroservo::gpu::map::{GpuMapper, MAP_COMMON_WGSL, MAP_MF_WGSL, SHADERS};

fn spec(x: &str, y: &str) -> MapSpec {
    MapSpec::new(
        MapDesign::Classical,
        MapAxis::parse(x).unwrap(),
        MapAxis::parse(y).unwrap(),
    )
}

/// The GPU context and the map pipelines, or `None` (the test says SKIPPED) without an adapter.
fn gpu_mapper() -> Option<(GpuContext, GpuMapper)> {
    match GpuContext::new_blocking() {
        Ok(gpu) => {
            let mapper = GpuMapper::new(&gpu).unwrap();
            Some((gpu, mapper))
        }
        Err(e) => {
            println!("SKIPPED: no GPU adapter ({e})");
            None
        }
    }
}

#[test]
fn shaders_parse_and_validate_with_naga() {
    // every shader module of the crate ...
    for &(name, src) in SHADERS {
        let module = naga::front::wgsl::parse_str(src)
            .unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(src)));
        naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::empty(),
        )
        .validate(&module)
        .unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(src)));
    }
    // ... and every file under shaders/ is part of one of them
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
    let mut files = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "wgsl") {
            let text = std::fs::read_to_string(&path).unwrap();
            assert!(
                SHADERS.iter().any(|(_, src)| src.contains(text.as_str())),
                "{} is in no validated shader module (gpu::map::SHADERS)",
                path.display()
            );
            files += 1;
        }
    }
    assert!(files >= SHADERS.len(), "{files} shader files");
    assert!(MAP_MF_WGSL.contains(MAP_COMMON_WGSL));
}

#[test]
fn cpu_map_matches_the_report_pipeline_at_sampled_points() {
    let model = Model::elastic_transport();
    let plant = PlantAnalysis::new(&model).unwrap();
    let s = spec("k22:0:0.2:21", "k11:-0.2:0:21");
    let map = sweep_cpu(&model, &s, None).unwrap();
    let mut checked = 0;
    for (ix, iy) in [(5, 15), (10, 10), (3, 18), (15, 5), (8, 12), (20, 0)] {
        let (x, y) = (map.x_values[ix], map.y_values[iy]);
        let gains = s.classical_gains_at(x, y);
        let d = design_classical(
            &plant,
            &model.outputs,
            &gains,
            &LocusRanges::default(),
            &SweepOptions::default(),
        )
        .unwrap();
        let p = map.at(ix, iy).unwrap();
        assert_eq!(
            p.stable, d.robustness.nominal_stable,
            "stability at {gains:?}"
        );
        match (p.tau_max_s, d.robustness.tau_max_s) {
            (Some(a), Some(b)) => {
                assert!(
                    (a - b).abs() <= 1e-3 * b,
                    "τ at {gains:?}: map {a}, report {b}"
                );
                checked += 1;
            }
            (None, None) => {}
            (a, b) => panic!("τ at {gains:?}: map {a:?}, report {b:?}"),
        }
    }
    assert!(checked >= 5, "only {checked} bounded points compared");
    // The paper's design itself.
    let paper = spec("k22:0.05:0.05:1", "k11:-0.05:-0.05:1");
    let p = sweep_cpu(&model, &paper, None).unwrap().points[0];
    assert!((p.tau_max_s.unwrap() - 0.27143).abs() < 1e-4, "{p:?}");
    assert_eq!(ClassicalGains::PAPER, paper.classical_gains_at(0.05, -0.05));
}

/// The map's exact common-delay margin against `core::lti::margins::loop_margins` on the same
/// design's loop from the report pipeline (its own frequency grid): the classical plane at
/// kcf = −0.5 through k22 = 0.12, k11 = −0.15 (bounded: ≈ 0.3038 s at 6.78 rad/s) and the
/// paper's gains (unbounded), and model-following points at q = 1000 (ρ = 70, the paper's,
/// unbounded; ρ = 0.01, bounded: ≈ 0.3351 s at 7.21 rad/s). Tolerance: 1e-6 relative in τ and ω (both bisect the same crossing
/// to 1e-12 in ω, from different grids); bounded/unbounded must agree.
#[test]
fn map_delay_margin_matches_loop_margins() {
    use aeroservo::core::design::classical::{classical_loop, loop_robustness};
    use aeroservo::core::design::model_following::{ltr, ltr_robustness, mf_loop, MfProblem};
    use aeroservo::core::design::pipeline::DesignInputs;
    use aeroservo::core::lti::margins::loop_margins;
    let model = Model::elastic_transport();
    let plant = PlantAnalysis::new(&model).unwrap();
    let sweep = DesignInputs::default().sweep;
    let same = |what: String, map: (Option<f64>, f64), want: (Option<f64>, Option<f64>)| match (
        map.0, want.0,
    ) {
        (None, None) => assert!(map.1.is_nan(), "{what}: a frequency without a margin"),
        (Some(t), Some(tw)) => {
            let w = want.1.unwrap();
            assert!(
                (t - tw).abs() <= 1e-6 * tw,
                "{what}: τ map {t}, margins {tw}"
            );
            assert!(
                (map.1 - w).abs() <= 1e-6 * w,
                "{what}: ω map {}, margins {w}",
                map.1
            );
        }
        (a, b) => panic!("{what}: map {a:?}, margins {b:?}"),
    };
    // Classical: k22 × k11 at kcf = −0.5, and the paper's point.
    let mut s = spec("k22:0.05:0.12:2", "k11:-0.15:-0.05:3");
    s.fixed_classical.kcf = -0.5;
    let mut cases = vec![(s, sweep_cpu(&model, &s, None).unwrap())];
    let paper = spec("k22:0.05:0.05:1", "k11:-0.05:-0.05:1");
    cases.push((paper, sweep_cpu(&model, &paper, None).unwrap()));
    let mut bounded = 0;
    let mut unbounded = 0;
    for (s, map) in &cases {
        assert!(map.has_delay_margin);
        for (iy, &y) in map.y_values.iter().enumerate() {
            for (ix, &x) in map.x_values.iter().enumerate() {
                let gains = s.classical_gains_at(x, y);
                let lp = classical_loop(&plant, &gains).unwrap();
                let rob =
                    loop_robustness(&plant, &lp.loop_ss, &lp.closed_loop_poles, &sweep).unwrap();
                let p = map.at(ix, iy).unwrap();
                assert_eq!(p.stable, rob.nominal_stable, "{gains:?}");
                let want = loop_margins(&lp.loop_ss, &rob.omega_rad_s, rob.nominal_stable)
                    .unwrap()
                    .map_or((None, None), |m| (m.delay.tau_s, m.delay.freq_rad_s));
                if want.0.is_some() {
                    bounded += 1;
                } else if p.stable {
                    unbounded += 1;
                }
                same(
                    format!("{gains:?}"),
                    (p.delay_margin_s, p.delay_margin_freq_rad_s),
                    want,
                );
            }
        }
    }
    // The point of issue 14: k22 = 0.12, kcf = −0.5, k11 = −0.15.
    let p = cases[0].1.at(1, 0).unwrap();
    assert!((p.delay_margin_s.unwrap() - 0.3038).abs() < 5e-4, "{p:?}");
    assert!((p.delay_margin_freq_rad_s - 6.78).abs() < 0.01, "{p:?}");
    // The paper's gains: no delay destabilizes.
    assert_eq!(cases[1].1.points[0].delay_margin_s, None);
    assert!(
        bounded >= 1 && unbounded >= 1,
        "{bounded} bounded, {unbounded} unbounded"
    );
    // Model following (the LTR loop at q = 1000).
    let mut mf = MapSpec::new(
        MapDesign::ModelFollowing,
        MapAxis::parse("rho:0.01:70:2").unwrap(),
        MapAxis::parse("ltr_q:1000:1000:1").unwrap(),
    );
    mf.n_freq = 512;
    let map = sweep_cpu(&model, &mf, None).unwrap();
    for (ix, &rho) in map.x_values.iter().enumerate() {
        let params = aeroservo::core::design::model_following::MfParams {
            rho,
            ltr_q: 1000.0,
            ..DesignInputs::default().mf
        };
        let pr = MfProblem::new(&plant, &model.followed_plant().c, &params).unwrap();
        let lqr = pr.solve(rho).unwrap();
        let lp = mf_loop(&plant, &model.outputs, &pr, &lqr).unwrap();
        let l = ltr(&plant, &lp.kx, params.ltr_q, params.cancel_tol).unwrap();
        let rob = ltr_robustness(&plant, &lp, &l, &sweep).unwrap();
        let ltr_loop = plant.g.series(&l.compensator.ss).unwrap();
        let want = loop_margins(&ltr_loop, &rob.omega_rad_s, rob.nominal_stable)
            .unwrap()
            .map_or((None, None), |m| (m.delay.tau_s, m.delay.freq_rad_s));
        let p = map.at(ix, 0).unwrap();
        println!("MF ρ = {rho}: map {:?}, margins {want:?}", p.delay_margin_s);
        same(
            format!("MF ρ = {rho}"),
            (p.delay_margin_s, p.delay_margin_freq_rad_s),
            want,
        );
    }
    assert!(
        map.at(0, 0).unwrap().delay_margin_s.is_some(),
        "ρ = 0.01: bounded"
    );
    assert_eq!(
        map.at(1, 0).unwrap().delay_margin_s,
        None,
        "ρ = 70: unbounded"
    );
}

/// Worst relative differences `(τ_max, σ_min)` and the number of bounded points; stability
/// flags and the τ bounded/unbounded status must be identical, ζ within 2e-3.
fn compare(cpu: &DesignMap, gpu: &DesignMap) -> (f64, f64, usize) {
    assert_eq!(cpu.points.len(), cpu.spec.n_points());
    assert_eq!(gpu.points.len(), cpu.points.len(), "GPU map size");
    let mut worst: f64 = 0.0;
    let mut worst_sigma: f64 = 0.0;
    let mut bounded = 0;
    for (k, (a, b)) in cpu.points.iter().zip(&gpu.points).enumerate() {
        assert_eq!(
            a.stable, b.stable,
            "stability at point {k}: cpu {a:?} gpu {b:?}"
        );
        match (a.tau_max_s, b.tau_max_s) {
            (Some(x), Some(y)) => {
                worst = worst.max((x - y).abs() / x);
                bounded += 1;
            }
            (None, None) => {}
            (x, y) => panic!("τ at point {k}: cpu {x:?}, gpu {y:?} ({a:?} / {b:?})"),
        }
        if a.sigma_min.is_finite() {
            worst_sigma = worst_sigma.max((a.sigma_min - b.sigma_min).abs() / a.sigma_min);
        }
        // The classical GPU map is completed on the CPU with the exact delay margin (f64, the
        // same computation): equal up to rounding.
        if gpu.has_delay_margin {
            match (a.delay_margin_s, b.delay_margin_s) {
                (Some(x), Some(y)) => assert!((x - y).abs() <= 1e-9 * x, "delay at {k}"),
                (None, None) => {}
                (x, y) => panic!("delay margin at point {k}: cpu {x:?}, gpu {y:?}"),
            }
        }
        for (u, v) in [(a.zeta_sp, b.zeta_sp), (a.zeta_f1, b.zeta_f1)] {
            if u.is_finite() && v.is_finite() {
                assert!((u - v).abs() < 2e-3, "ζ at point {k}: {a:?} / {b:?}");
            }
        }
    }
    (worst, worst_sigma, bounded)
}

#[test]
fn cpu_and_gpu_paths_agree_on_lavapipe() {
    let Some((gpu, mapper)) = gpu_mapper() else {
        return;
    };
    let model = Model::elastic_transport();
    let plant = PlantAnalysis::new(&model).unwrap();
    // Grids chosen off exactly marginal points (no gain exactly zero).
    for (x, y) in [
        ("k22:0.003:0.2:12", "k11:-0.2:-0.004:12"),
        ("kcf:-3:0.1:12", "k11:-0.15:-0.01:12"),
        ("k22:0.01:0.3:12", "kcf:-2.5:0.5:12"),
    ] {
        let s = spec(x, y);
        let cpu = sweep_cpu(&model, &s, None).unwrap();
        let g = mapper.sweep(&gpu, &plant, &model, &s).unwrap();
        let (worst, worst_sigma, bounded) = compare(&cpu, &g);
        println!(
            "{x} × {y} on {}: worst τ rel. diff {worst:.2e}, σ {worst_sigma:.2e} over \
             {bounded} bounded points",
            gpu.describe()
        );
        assert!(bounded > 20);
        assert!(worst < 1e-4, "f32 path drifted: {worst:.2e}");
        assert!(worst_sigma <= 1e-3, "σ drifted: {worst_sigma:.2e}");
    }
}

/// The classical map beyond the old 8-state shader limit and its polynomial roots: on
/// many-mode plants (24 and 96 states), with D ≠ 0 (one whose loop the gains destabilise),
/// with an unstable open-loop mode, an 850 rad/s mode, a lightly damped closed-loop mode, a
/// stiff plant, rank-deficient C·B, an imaginary-axis pole and an undetectable mode, the
/// CPU sweep's closed-loop poles (the Aberth iteration on the modal form, warm-started from
/// anchors) give the eigenvalue answer at every point — the same stability, ζ and ωn of both
/// modes to 1e-8, τ_max and σ_min to 1e-9 — and the GPU path (f32, the same iteration)
/// agrees with the CPU path as on the paper model (τ_max 1e-3 relative, identical stability).
#[test]
fn classical_maps_of_many_mode_plants_match_eigenvalues_and_the_gpu() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let gpu = gpu_mapper();
    for (file, x, y) in [
        (
            "tests/models/elastic_transport_24.toml",
            "k22:0.003:0.3:9",
            "k11:-0.3:-0.004:9",
        ),
        (
            "assets/models/elastic_transport_96.toml",
            "k22:0.003:0.2:10",
            "k11:-0.2:-0.004:7",
        ),
        (
            "tests/models/d_nonzero_stable.toml",
            "k22:0.003:0.2:9",
            "kcf:-3:0.1:9",
        ),
        (
            "tests/models/unstable_mode.toml",
            "k22:0.003:0.2:9",
            "k11:-0.2:0.05:9",
        ),
        (
            "tests/models/hf_mode_850.toml",
            "k22:0.003:0.2:9",
            "k11:-0.2:0.05:9",
        ),
        (
            "tests/models/light_cl_mode.toml",
            "k22:0.003:0.2:9",
            "k11:-0.2:0.05:9",
        ),
        (
            "tests/models/stiff.toml",
            "k22:0.003:0.2:9",
            "k11:-0.2:0.05:9",
        ),
        (
            "tests/models/cb_rank1.toml",
            "k22:0.003:0.2:9",
            "k11:-0.2:0.05:9",
        ),
        (
            "tests/models/imag_axis.toml",
            "k22:0.003:0.2:9",
            "k11:-0.2:0.05:9",
        ),
        (
            "tests/models/undetectable.toml",
            "k22:0.003:0.2:9",
            "k11:-0.2:0.05:9",
        ),
        (
            "tests/models/d_nonzero.toml",
            "k22:0.003:0.2:9",
            "kcf:-3:0.1:9",
        ),
    ] {
        let model = Model::load(&root.join(file)).unwrap();
        let plant = PlantAnalysis::new(&model).unwrap();
        let mut s = spec(x, y);
        s.n_freq = 256;
        let cpu = sweep_cpu(&model, &s, None).unwrap();
        let data = ClassicalMapData::new(&plant, &s).unwrap();
        assert!(data.modal.is_some(), "{file}: modal form");
        let (xs, ys) = (s.x.values(), s.y.values());
        let close = |a: f64, b: f64, tol: f64| {
            (a.is_nan() && b.is_nan()) || (a - b).abs() <= tol * (1.0 + b.abs())
        };
        let mut n_stable = 0;
        for (idx, got) in cpu.points.iter().enumerate() {
            let gains = s.classical_gains_at(xs[idx % xs.len()], ys[idx / xs.len()]);
            let want = data.point(&gains).unwrap();
            assert_eq!(got.stable, want.stable, "{file} point {idx}: stability");
            n_stable += usize::from(want.stable);
            for (a, b) in [
                (got.zeta_sp, want.zeta_sp),
                (got.wn_sp, want.wn_sp),
                (got.zeta_f1, want.zeta_f1),
                (got.wn_f1, want.wn_f1),
            ] {
                assert!(close(a, b, 1e-8), "{file} point {idx}: {got:?} vs {want:?}");
            }
            let tau = |p: &aeroservo::core::design::map::MapPoint| p.tau_max_s.unwrap_or(-1.0);
            assert!(close(tau(got), tau(&want), 1e-9), "{file} point {idx}: τ");
            assert!(close(got.sigma_min, want.sigma_min, 1e-9), "{file}: σ");
        }
        println!("{file}: {n_stable} of {} points stable", cpu.points.len());
        if let Some((gpu, mapper)) = &gpu {
            let g = mapper.sweep(gpu, &plant, &model, &s).unwrap();
            let (worst, worst_sigma, bounded) = compare(&cpu, &g);
            println!(
                "{file} on {}: worst τ rel. diff {worst:.2e}, σ {worst_sigma:.2e} over \
                 {bounded} bounded points",
                gpu.describe()
            );
            assert!(worst < 1e-3, "{file}: f32 path drifted: {worst:.2e}");
            assert!(worst_sigma <= 1e-3, "{file}: σ drifted: {worst_sigma:.2e}");
        }
    }
}

#[test]
fn cpu_and_gpu_model_following_maps_agree_on_lavapipe() {
    let Some((gpu, mapper)) = gpu_mapper() else {
        return;
    };
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    // The third grid spans the CLI's default ranges and beyond (large q is where a direct
    // f32 solve with jωI − A_k loses accuracy) on a frequency count that is no multiple of
    // the shader's chunk; the last two are many-mode plants (the shader's modal compensator
    // has no state limit of its own).
    for (file, x, y, n_freq) in [
        (None, "rho:1:1000:8", "ltr_q:10:10000:8", 512),
        (None, "ltr_q:10:1000:6", "rho:0.01:100:5", 512),
        (None, "rho:0.001:10000:9", "ltr_q:1:100000:7", 300),
        (
            Some("tests/models/elastic_transport_24.toml"),
            "rho:1:1000:4",
            "ltr_q:10:10000:4",
            256,
        ),
        (
            Some("assets/models/elastic_transport_96.toml"),
            "rho:1:1000:3",
            "ltr_q:10:10000:3",
            256,
        ),
    ] {
        let model = match file {
            None => Model::elastic_transport(),
            Some(f) => Model::load(&root.join(f)).unwrap(),
        };
        let plant = PlantAnalysis::new(&model).unwrap();
        let mut s = MapSpec::new(
            MapDesign::ModelFollowing,
            MapAxis::parse(x).unwrap(),
            MapAxis::parse(y).unwrap(),
        );
        s.n_freq = n_freq;
        let t = std::time::Instant::now();
        let cpu = sweep_cpu(&model, &s, None).unwrap();
        let t_cpu = t.elapsed().as_secs_f64();
        let t = std::time::Instant::now();
        let g = mapper.sweep(&gpu, &plant, &model, &s).unwrap();
        let t_gpu = t.elapsed().as_secs_f64();
        let (worst, worst_sigma, bounded) = compare(&cpu, &g);
        println!(
            "MF {file:?} {x} × {y} on {}: worst τ rel. diff {worst:.2e}, σ {worst_sigma:.2e} \
             over {bounded} bounded points (CPU {t_cpu:.3} s, GPU {t_gpu:.3} s)",
            gpu.describe()
        );
        assert!(bounded >= 5, "{file:?}: {bounded} bounded points");
        assert!(worst < 1e-4, "{file:?}: f32 MF path drifted: {worst:.2e}");
        assert!(worst_sigma <= 1e-3, "σ drifted: {worst_sigma:.2e}");
    }
}

fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_aeroservo"));
    c.env("XDG_RUNTIME_DIR", std::env::temp_dir());
    c
}

#[test]
fn cli_writes_png_and_csv() {
    let dir = std::env::temp_dir().join(format!("aeroservo-map-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let png = dir.join("map.png");
    let csv = dir.join("map.csv");
    let out = bin()
        .args([
            "map",
            "--design",
            "classical",
            "--x",
            "k22:0:0.2:9",
            "--y",
            "k11:-0.2:0:7",
        ])
        .arg("--out")
        .arg(&png)
        .arg("--csv")
        .arg(&csv)
        .arg("--cpu")
        .args(["--quantity", "delay_margin"])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    if !out.status.success() && stderr.contains("no GPU adapter") {
        println!("SKIPPED PNG: no GPU adapter for the renderer");
        return;
    }
    assert!(out.status.success(), "stdout: {stdout}\nstderr: {stderr}");
    assert!(stdout.contains("CPU"), "{stdout}");
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "k22,k11,tau_max_s,sigma_min,sigma_min_freq_rad_s,stable,zeta_sp,wn_sp,zeta_f1,wn_f1,delay_margin_s,delay_margin_freq_rad_s"
    );
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 9 * 7);
    // Some points have a bounded exact delay margin (column 11), and it is never below the
    // σ bound τ_max (column 3) where both are bounded.
    let mut bounded = 0;
    for r in &rows {
        let c: Vec<&str> = r.split(',').collect();
        if let (Ok(t), Ok(d)) = (c[2].parse::<f64>(), c[10].parse::<f64>()) {
            assert!(
                t <= d * (1.0 + 1e-9),
                "σ bound {t} above the exact margin {d}: {r}"
            );
            bounded += 1;
        }
    }
    assert!(bounded > 5, "{bounded} points with both margins bounded");
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[1..4], b"PNG");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A map that runs longer than the progress threshold (set to 0 ms here, 1 s by default)
/// reports its progress on stderr, on the CPU path and on the GPU path, for a many-mode model
/// of a small grid (the old rule only reported grids above 65 536 points).
#[test]
fn cli_map_reports_progress() {
    let model = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("assets/models/elastic_transport_96.toml");
    for path in ["--cpu", "--gpu"] {
        let out = bin()
            .env("AEROSERVO_PROGRESS_AFTER_MS", "0")
            .arg("map")
            .arg("--model")
            .arg(&model)
            .args([
                "--x",
                "k22:0.003:0.2:6",
                "--y",
                "k11:-0.2:-0.004:6",
                "--no-png",
                path,
            ])
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        if path == "--gpu" && !out.status.success() && stderr.contains("no GPU adapter") {
            println!("SKIPPED --gpu: no GPU adapter");
            continue;
        }
        assert!(out.status.success(), "{path}: {stderr}");
        assert!(
            stderr.contains("map: ") && stderr.contains(" of 36 points"),
            "{path}: no progress line in {stderr}"
        );
    }
}

#[test]
fn cli_model_following_csv() {
    let dir = std::env::temp_dir().join(format!("aeroservo-mfmap-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("mf.csv");
    let out = bin()
        .args([
            "map",
            "--design",
            "model-following",
            "--x",
            "rho:1:1000:3",
            "--y",
            "ltr_q:10:1000:3",
        ])
        .arg("--out")
        .arg(dir.join("mf.png"))
        .arg("--csv")
        .arg(&csv)
        .arg("--no-png")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(text.starts_with("rho,ltr_q,tau_max_s,"));
    assert_eq!(text.lines().count(), 1 + 9);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn cli_bad_input_exits_2() {
    for args in [
        vec![
            "map",
            "--x",
            "k22:0:0.2",
            "--y",
            "k11:-0.2:0:4",
            "--out",
            "/tmp/x.png",
        ],
        vec![
            "map",
            "--x",
            "k22:0:0.2:4",
            "--y",
            "k22:-0.2:0:4",
            "--out",
            "/tmp/x.png",
        ],
        vec![
            "map",
            "--x",
            "rho:0:1:4",
            "--y",
            "k11:-0.2:0:4",
            "--out",
            "/tmp/x.png",
        ],
        vec![
            "map",
            "--x",
            "k22:0:0.2:4",
            "--y",
            "k11:-0.2:0:4",
            "--kcf",
            "nan",
            "--out",
            "/tmp/x.png",
        ],
        vec![
            "map",
            "--design",
            "model-following",
            "--x",
            "rho:1:10:3",
            "--y",
            "k22:0:0.2:3",
            "--out",
            "/tmp/x.png",
        ],
    ] {
        let out = bin().args(&args).output().unwrap();
        assert_eq!(
            out.status.code(),
            Some(2),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("error"), "{err}");
    }
}

#[test]
fn cli_model_following_gpu_csv_matches_cpu() {
    let dir = std::env::temp_dir().join(format!("aeroservo-mfgpu-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let run = |path: &str, name: &str| {
        let csv = dir.join(name);
        let out = bin()
            .args([
                "map",
                "--design",
                "model-following",
                "--x",
                "rho:1:1000:4",
                "--y",
                "ltr_q:10:1000:3",
                "--no-png",
                path,
            ])
            .arg("--csv")
            .arg(&csv)
            .output()
            .unwrap();
        let text = std::fs::read_to_string(&csv).unwrap_or_default();
        (out, text)
    };
    let (out, cpu) = run("--cpu", "cpu.csv");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (out, gpu) = run("--gpu", "gpu.csv");
    let stderr = String::from_utf8_lossy(&out.stderr);
    if !out.status.success() && stderr.contains("no GPU adapter") {
        println!("SKIPPED: no GPU adapter");
        let _ = std::fs::remove_dir_all(&dir);
        return;
    }
    assert!(out.status.success(), "{stderr}");
    assert!(String::from_utf8_lossy(&out.stdout).contains("path: GPU"));
    let (cpu, gpu): (Vec<&str>, Vec<&str>) = (cpu.lines().collect(), gpu.lines().collect());
    assert_eq!(cpu.len(), 1 + 12);
    assert_eq!(cpu.len(), gpu.len());
    assert_eq!(cpu[0], gpu[0]);
    let mut bounded = 0;
    for (a, b) in cpu[1..].iter().zip(&gpu[1..]) {
        let (a, b): (Vec<&str>, Vec<&str>) = (a.split(',').collect(), b.split(',').collect());
        assert_eq!(a[..2], b[..2], "grid point");
        assert_eq!(a[5], b[5], "stability at {a:?} / {b:?}");
        match (a[2], b[2]) {
            ("", "") => {}
            (x, y) if x.is_empty() || y.is_empty() => {
                panic!("τ_max bounded on one path only: cpu {a:?}, gpu {b:?}")
            }
            (x, y) => {
                let (x, y): (f64, f64) = (x.parse().unwrap(), y.parse().unwrap());
                assert!((x - y).abs() <= 1e-3 * x, "τ_max: cpu {a:?}, gpu {b:?}");
                bounded += 1;
            }
        }
    }
    assert!(bounded > 0, "no bounded point compared");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Issue 11, finding 2: `tests/models/light_cl_mode.toml` has a closed-loop mode with
/// ζ ≈ 0.006 at ≈ 10 rad/s, whose dip falls between the points of any fixed 512-point grid.
/// The map must match `report` there (reference τ_max 0.126182 s, `tests/reference/
/// light_cl_mode.json`); CPU to 2e-5 relative (the report is a certified lower bound within
/// 1e-6), GPU (f32) to 1e-4.
#[test]
fn maps_catch_the_narrow_dip_of_light_cl_mode() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let model = Model::load(&root.join("tests/models/light_cl_mode.toml")).unwrap();
    let plant = PlantAnalysis::new(&model).unwrap();
    let report = design_classical(
        &plant,
        &model.outputs,
        &ClassicalGains::PAPER,
        &LocusRanges::default(),
        &SweepOptions::default(),
    )
    .unwrap();
    let want = report.robustness.tau_max_s.unwrap();
    assert!((want - 0.126182).abs() <= 1e-5, "report τ {want}");
    let s = spec("k22:0.04:0.06:3", "k11:-0.06:-0.04:3");
    let cpu = sweep_cpu(&model, &s, None).unwrap();
    let p = cpu.at(1, 1).unwrap();
    let got = p.tau_max_s.unwrap();
    assert!(
        got >= want * (1.0 - 1e-9) && got <= want * (1.0 + 2e-5),
        "CPU map τ {got} vs report {want}"
    );
    let Some((gpu, mapper)) = gpu_mapper() else {
        return;
    };
    let g = mapper.sweep(&gpu, &plant, &model, &s).unwrap();
    let gt = g.at(1, 1).unwrap().tau_max_s.unwrap();
    assert!((gt - want).abs() <= 1e-4 * want, "GPU map τ {gt} vs {want}");
}

/// Issue 11, finding 1 for the model-following map: `hf_mode_150` binds at the 148 rad/s
/// mode (reference LTR τ_max 13.313 ms), outside the old fixed 0.01–100 rad/s grid.
#[test]
fn model_following_map_sees_the_150_rad_s_mode() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let model = Model::load(&root.join("tests/models/hf_mode_150.toml")).unwrap();
    let mut s = MapSpec::new(
        MapDesign::ModelFollowing,
        MapAxis::parse("rho:70:70:1").unwrap(),
        MapAxis::parse("ltr_q:1000:1000:1").unwrap(),
    );
    s.n_freq = 512;
    let cpu = sweep_cpu(&model, &s, None).unwrap();
    let got = cpu.points[0].tau_max_s.unwrap();
    assert!(
        (got - 0.013313043).abs() <= 1e-4 * 0.013313,
        "MF map τ {got}"
    );
}
