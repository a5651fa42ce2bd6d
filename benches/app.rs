//! Time from a slider change to updated views in the app: `cargo bench --bench app`.
//!
//! The app runs in an egui_kittest [`Harness`] (the same way `tests/app_interaction.rs` drives
//! it). Each iteration sets the k22 (or ρ) slider to a new value the way assistive technology
//! does (an AccessKit `SetValue`), then steps frames until the root-locus markers the views
//! draw equal the closed-loop poles the core computes for the new design. The clock covers
//! the event frame, the background computation (the worker's own `Pipeline::update`, which
//! recomputes only the stages the moved slider feeds) and the frame that draws the result.
//!
//! Variants:
//! - `norender`: frames are laid out and tessellated but not rasterised (the harness's lazy
//!   renderer never renders unless asked);
//! - `wgpu`: every frame is also rendered by the wgpu renderer (lavapipe on a machine without
//!   a GPU) with eframe's renderer options, as a window would be (and read back: the harness's
//!   cost, a window presents instead);
//! - `sync`: no background thread (the computation runs inside the frame, as on the web).
//!
//! The harness runs the app as eframe does (`eframe::App::ui`, no kittest panel frame around
//! it), so what is rasterised is what a window rasterises.
//!
//! Besides criterion's estimate, each benchmark prints the median latency and the median
//! number of frames it took.
//!
//! `drag_frame_rate` (issue #13 point 6): a scripted drag of the k22 slider handle across its
//! track at 1400×860, one pointer move per frame, every frame laid out, tessellated and
//! rasterised by the wgpu renderer (lavapipe here), the worker computing in the background as
//! in a window. It prints frames/s during the drag and how many frames after the release the
//! views took to show the final value.

use std::time::{Duration, Instant};

use aeroservo::app::{AppOptions, StudioApp};
use aeroservo::core::design::model::Model;
use aeroservo::core::design::pipeline::{run, DesignInputs};
use aeroservo::core::lti::linalg::C64;
use criterion::{criterion_group, criterion_main, Criterion, SamplingMode};
use egui_kittest::kittest::Queryable;
use egui_kittest::Harness;

/// Which slider is moved.
#[derive(Clone, Copy)]
enum Knob {
    K22,
    Rho,
}

impl Knob {
    fn label(self) -> &'static str {
        match self {
            Knob::K22 => "k22",
            Knob::Rho => "ρ",
        }
    }

    fn locus(self) -> &'static str {
        match self {
            Knob::K22 => "k22",
            Knob::Rho => "rho",
        }
    }

    /// Two values to alternate between (both inside the slider's range).
    fn values(self) -> [f64; 2] {
        match self {
            Knob::K22 => [0.12, 0.15],
            Knob::Rho => [2.0, 5.0],
        }
    }

    fn set(self, inputs: &mut DesignInputs, v: f64) {
        match self {
            Knob::K22 => inputs.classical.k22 = v,
            Knob::Rho => inputs.mf.rho = v,
        }
    }
}

#[derive(Clone, Copy)]
enum Mode {
    NoRender,
    Wgpu,
    Sync,
}

fn harness(mode: Mode) -> Harness<'static, StudioApp> {
    let app = StudioApp::with_design(
        Model::elastic_transport(),
        "elastic_transport.toml".into(),
        DesignInputs::default(),
        AppOptions {
            background: !matches!(mode, Mode::Sync),
            persist: false,
        },
        None,
    );
    let mut b = Harness::builder()
        .with_size(egui::vec2(1280.0, 800.0))
        .with_pixels_per_point(1.0)
        .with_max_steps(100_000);
    if matches!(mode, Mode::Wgpu) {
        b = rendered_as_in_a_window(b);
    }
    // As eframe runs it (`eframe::App::ui`, the window cleared with the panel colour), not
    // inside kittest's own central-panel frame, which would paint one more full-window layer.
    let mut h = b.build_eframe(|_| app);
    // The first computation.
    for _ in 0..10_000 {
        h.step();
        let st = h.state().state();
        if !st.is_busy() && st.computed.is_some() {
            h.step();
            return h;
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    panic!("the first computation did not finish");
}

/// Every frame rendered by egui-wgpu with what eframe's native painter uses
/// (`RendererOptions::default()` with the app's default `NativeOptions`: dithering, hardware
/// texture filtering), not kittest's `PREDICTABLE` (the manual 4-tap filter of snapshots).
/// The options are set before `wgpu()`, which builds the renderer.
fn rendered_as_in_a_window(
    b: egui_kittest::HarnessBuilder<StudioApp>,
) -> egui_kittest::HarnessBuilder<StudioApp> {
    b.with_render_options(egui_wgpu::RendererOptions::default())
        .wgpu()
        .with_render_every_step(true)
}

/// Every pole of `a` has a partner in `b` (same count).
fn same_poles(a: &[C64], b: &[C64]) -> bool {
    if a.len() != b.len() || a.is_empty() {
        return false;
    }
    let mut left: Vec<C64> = b.to_vec();
    for p in a {
        let Some((i, d)) = left
            .iter()
            .enumerate()
            .map(|(i, q)| (i, (p - q).norm()))
            .min_by(|x, y| x.1.total_cmp(&y.1))
        else {
            return false;
        };
        if d >= 1e-9 * (1.0 + p.norm()) {
            return false;
        }
        left.remove(i);
    }
    true
}

/// The markers the views draw are the core's closed-loop poles for `inputs`.
fn shows(h: &Harness<'static, StudioApp>, knob: Knob, inputs: &DesignInputs, want: &[C64]) -> bool {
    let st = h.state().state();
    st.computed
        .as_ref()
        .is_some_and(|c| c.studio.inputs == *inputs)
        && same_poles(&st.rlocus_markers(knob.locus()), want)
}

struct Stats {
    latency: Vec<Duration>,
    frames: Vec<u32>,
}

fn median<T: Copy + Ord>(v: &[T]) -> T {
    let mut s = v.to_vec();
    s.sort();
    s[s.len() / 2]
}

fn bench_knob(c: &mut Criterion, knob: Knob, mode: Mode, name: &str) {
    let mut h = harness(mode);
    // Expected poles for both values (computed outside the clock).
    let targets: Vec<(f64, DesignInputs, Vec<C64>)> = knob
        .values()
        .iter()
        .map(|&v| {
            let mut inputs = h.state().state().inputs;
            knob.set(&mut inputs, v);
            let core = run(&Model::elastic_transport(), &inputs).expect("core");
            let poles = match knob {
                Knob::K22 => core.classical.locus_k22.current_poles.clone(),
                Knob::Rho => core.model_following.rho_locus.current_poles.clone(),
            };
            (v, inputs, poles)
        })
        .collect();
    let mut stats = Stats {
        latency: Vec::new(),
        frames: Vec::new(),
    };
    let mut next = 0usize;
    let mut g = c.benchmark_group("slider_to_views");
    g.sampling_mode(SamplingMode::Flat);
    if matches!(mode, Mode::Wgpu) {
        g.sample_size(10)
            .warm_up_time(Duration::from_secs(1))
            .measurement_time(Duration::from_secs(10));
    } else {
        g.sample_size(20)
            .warm_up_time(Duration::from_secs(1))
            .measurement_time(Duration::from_secs(5));
    }
    g.bench_function(name, |b| {
        b.iter_custom(|iters| {
            let mut total = Duration::ZERO;
            for _ in 0..iters {
                let (v, inputs, want) = &targets[next % 2];
                next += 1;
                let t0 = Instant::now();
                h.get_by_role_and_label(egui::accesskit::Role::Slider, knob.label())
                    .set_value_accesskit(*v);
                let mut frames = 0u32;
                loop {
                    h.step();
                    frames += 1;
                    if shows(&h, knob, inputs, want) {
                        break;
                    }
                    assert!(frames < 100_000, "the views never showed the new design");
                    std::thread::yield_now();
                }
                let dt = t0.elapsed();
                total += dt;
                stats.latency.push(dt);
                stats.frames.push(frames);
            }
            total
        });
    });
    g.finish();
    if !stats.latency.is_empty() {
        let compute = h.state().state().last_compute_ms.unwrap_or(f64::NAN);
        eprintln!(
            "slider_to_views/{name}: median {:.2} ms, median {} frames, n = {}, \
             min {:.2} ms, max {:.2} ms (last background compute {compute:.2} ms)",
            median(&stats.latency).as_secs_f64() * 1e3,
            median(&stats.frames),
            stats.latency.len(),
            stats.latency.iter().min().unwrap().as_secs_f64() * 1e3,
            stats.latency.iter().max().unwrap().as_secs_f64() * 1e3,
        );
    }
}

fn slider_to_views(c: &mut Criterion) {
    bench_knob(c, Knob::K22, Mode::NoRender, "k22_norender");
    bench_knob(c, Knob::Rho, Mode::NoRender, "rho_norender");
    bench_knob(c, Knob::K22, Mode::Sync, "k22_sync_norender");
    bench_knob(c, Knob::Rho, Mode::Sync, "rho_sync_norender");
    bench_knob(c, Knob::K22, Mode::Wgpu, "k22_wgpu");
    bench_knob(c, Knob::Rho, Mode::Wgpu, "rho_wgpu");
}

/// Frames per second while the k22 handle is dragged, with real rendering (see the module docs).
fn drag_frame_rate(_c: &mut Criterion) {
    for (w, hgt) in [(1400.0, 860.0)] {
        let app = StudioApp::with_design(
            Model::elastic_transport(),
            "elastic_transport.toml".into(),
            aeroservo::app::state::with_studio_ranges(DesignInputs::default()),
            AppOptions {
                background: true,
                persist: false,
            },
            None,
        );
        let h = Harness::builder()
            .with_size(egui::vec2(w, hgt))
            .with_pixels_per_point(1.0)
            .with_max_steps(100_000);
        let mut h = rendered_as_in_a_window(h).build_eframe(|_| app);
        for _ in 0..10_000 {
            h.step();
            if !h.state().state().is_busy() && h.state().state().computed.is_some() {
                break;
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        let r = h
            .get_by_role_and_label(egui::accesskit::Role::Slider, "k22")
            .rect();
        let at = |f: f32| egui::pos2(r.left() + r.width() * f, r.center().y);
        let n = 60;
        h.hover_at(at(0.1));
        h.step();
        h.drag_at(at(0.1));
        h.step();
        let t0 = Instant::now();
        for k in 0..n {
            h.hover_at(at(0.1 + 0.8 * (k as f32 + 1.0) / n as f32));
            h.step();
        }
        let drag = t0.elapsed();
        h.drop_at(at(0.9));
        let want = h.state().state().inputs;
        let t1 = Instant::now();
        let mut after = 0u32;
        loop {
            h.step();
            after += 1;
            let st = h.state().state();
            if !st.is_busy()
                && st
                    .computed
                    .as_ref()
                    .is_some_and(|c| c.studio.inputs == want)
            {
                break;
            }
            assert!(after < 10_000, "the views never showed the final value");
        }
        eprintln!(
            "drag_frame_rate/{w}x{hgt}_wgpu: {:.1} frames/s during a {n}-frame drag \
             ({:.1} ms per frame); final value shown {after} frames ({:.0} ms) after the release",
            n as f64 / drag.as_secs_f64(),
            drag.as_secs_f64() * 1e3 / n as f64,
            t1.elapsed().as_secs_f64() * 1e3,
        );
    }
}

criterion_group!(benches, slider_to_views, drag_frame_rate);
criterion_main!(benches);
