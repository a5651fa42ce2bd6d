//! `aeroservo map`: a design-space map of τ_max and damping over two gains, on the GPU
//! (by default for the classical design when an adapter exists; with `--gpu` for the
//! model-following one) or the CPU, written as a PNG heat map
//! (rendered offscreen through egui) and optionally a CSV.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{bail, Context};
use clap::{Args, ValueEnum};

use super::design_flags::DesignFlags;
use super::output::{check_output_file, terminal_safe};
use crate::app::map_view::{heat_map, MapFigure, MapQuantity};
use crate::core::design::map::{
    sweep_cpu_with_plant, DesignMap, MapAxis, MapDesign, MapError, MapProgress, MapSpec,
};
use crate::core::design::plant::PlantAnalysis;
use crate::fileio::write_atomic;
use crate::gpu::device::{GpuContext, GpuError};
use crate::gpu::map::{GpuMapError, GpuMapper};
use crate::snapshot::render::{OffscreenRenderer, RgbaImage};

/// Which design to map.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq, ValueEnum)]
pub enum MapDesignArg {
    /// Two of k22, kcf, k11 (the third and p fixed).
    #[default]
    Classical,
    /// ρ × q_ltr (log spaced).
    ModelFollowing,
}

/// Arguments of `aeroservo map`.
#[derive(Args, Debug, Default)]
pub struct MapArgs {
    #[command(flatten)]
    /// Model and fixed design flags.
    pub design: DesignFlags,
    /// Which design to map.
    #[arg(long = "design", value_enum, default_value = "classical")]
    pub design_choice: MapDesignArg,
    /// Horizontal axis NAME:FROM:TO:COUNT, both ends included, COUNT ≤ 4096 and at most
    /// 2048² grid points in all [classical default
    /// k22:0:0.2:256; model following rho:0.001:10000:64].
    #[arg(long, allow_hyphen_values = true)]
    pub x: Option<String>,
    /// Vertical axis NAME:FROM:TO:COUNT [classical default k11:-0.2:0:256; model following
    /// ltr_q:1:10000:64].
    #[arg(long, allow_hyphen_values = true)]
    pub y: Option<String>,
    /// Number of log-spaced frequencies, 2 to 65536 [512].
    #[arg(long, allow_negative_numbers = true)]
    pub freqs: Option<i64>,
    /// PNG heat map to write.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// CSV to write (one row per grid point).
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// What the PNG shows: tau_max, delay_margin, sigma_min, zeta_sp, zeta_f1 or stability
    /// (the CSV has every quantity).
    #[arg(long, default_value = "tau_max")]
    pub quantity: String,
    /// Skip the PNG (timing runs).
    #[arg(long)]
    pub no_png: bool,
    /// Force the CPU path (f64, all cores).
    #[arg(long, conflicts_with = "gpu")]
    pub cpu: bool,
    /// Force the GPU path (f32 compute shaders; the default for the classical design when
    /// an adapter exists, opt-in for the model-following one).
    #[arg(long)]
    pub gpu: bool,
}

/// Most grid points (`--x` COUNT × `--y` COUNT) a map accepts: 2048 × 2048. The CPU path's
/// time grows with points × frequencies (the README's Performance section has measured
/// times), so the largest map at 512 frequencies takes minutes; the GPU path falls back to the
/// CPU when its storage buffers cannot hold the grid.
pub const MAX_GRID_POINTS: usize = 2048 * 2048;

/// Maps still running after this long print their progress on stderr (then every 2 s);
/// `AEROSERVO_PROGRESS_AFTER_MS` overrides it (the tests set 0).
pub const PROGRESS_AFTER: Duration = Duration::from_secs(1);

fn progress_after() -> Duration {
    std::env::var("AEROSERVO_PROGRESS_AFTER_MS")
        .ok()
        .and_then(|v| v.parse().ok())
        .map_or(PROGRESS_AFTER, Duration::from_millis)
}

/// The user's flag for a map setting named by the core (`frequencies` → `--freqs`, …).
fn flag_of(what: &str, x: &MapAxis, y: &MapAxis) -> String {
    match what {
        "frequencies" => "--freqs".into(),
        "frequency range" => "frequency range".into(),
        "axes" => "--x/--y".into(),
        w if w == x.gain.name() => "--x".into(),
        w if w == y.gain.name() => "--y".into(),
        "k22" | "kcf" | "k11" | "p" => format!("--{what}"),
        w => w.to_string(),
    }
}

/// Runs `aeroservo map`.
pub fn run(a: &MapArgs) -> anyhow::Result<()> {
    // Output paths first: nothing is computed for a file that cannot be written.
    if a.out.is_none() && !a.no_png {
        bail!("--out FILE.png is required (or pass --no-png)");
    }
    if let (Some(out), false) = (&a.out, a.no_png) {
        check_output_file("--out", out, "png")?;
    }
    if let Some(csv) = &a.csv {
        check_output_file("--csv", csv, "csv")?;
    }
    let Some(quantity) = MapQuantity::from_name(&a.quantity) else {
        bail!(
            "unknown --quantity {}: expected one of {}",
            terminal_safe(&format!("{:?}", a.quantity)),
            MapQuantity::ALL.map(|q| q.name()).join(", ")
        );
    };
    let (model, inputs) = a.design.load()?;
    let design = match a.design_choice {
        MapDesignArg::Classical => MapDesign::Classical,
        MapDesignArg::ModelFollowing => MapDesign::ModelFollowing,
    };
    let (dx, dy) = match design {
        MapDesign::Classical => ("k22:0:0.2:256", "k11:-0.2:0:256"),
        MapDesign::ModelFollowing => ("rho:0.001:10000:64", "ltr_q:1:10000:64"),
    };
    let xs = a.x.as_deref().unwrap_or(dx);
    let ys = a.y.as_deref().unwrap_or(dy);
    let x = MapAxis::parse(xs).with_context(|| format!("--x {}", terminal_safe(xs)))?;
    let y = MapAxis::parse(ys).with_context(|| format!("--y {}", terminal_safe(ys)))?;
    let mut spec = MapSpec::new(design, x, y);
    // The exact delay margin (about half of a CPU point's time, and CPU work on the GPU path)
    // only where it is written: the CSV or a PNG of it.
    spec.delay_margin = a.csv.is_some() || (quantity == MapQuantity::DelayMargin && !a.no_png);
    spec.fixed_classical = inputs.classical;
    spec.fixed_mf = inputs.mf;
    if let Some(n) = a.freqs {
        spec.n_freq = usize::try_from(n)
            .ok()
            .filter(|n| (2..=65536).contains(n))
            .ok_or_else(|| anyhow::anyhow!("--freqs = {n} is out of range: give 2 to 65536"))?;
    }
    spec.validate().map_err(|e| match e {
        MapError::InvalidSpec { what, reason } => {
            anyhow::anyhow!("{}: {reason}", flag_of(&what, &x, &y))
        }
        e => e.into(),
    })?;
    let n_points = spec.n_points();
    if n_points > MAX_GRID_POINTS {
        bail!(
            "--x × --y = {} × {} = {n_points} grid points; the limit is {MAX_GRID_POINTS} \
             (2048 × 2048)",
            spec.x.count,
            spec.y.count
        );
    }
    let plant = PlantAnalysis::new(&model).map_err(|e| a.design.explain(e))?;
    let dims = format!(
        "{}×{} points × {} frequencies",
        spec.x.count, spec.y.count, spec.n_freq
    );

    // The model-following GPU path is slower than the CPU one on a software adapter, so it
    // runs only when asked for.
    let want_gpu = a.gpu || (!a.cpu && design == MapDesign::Classical);
    let mut gpu_ctx = None;
    if want_gpu {
        let t = Instant::now();
        match GpuContext::new_blocking() {
            Ok(g) => {
                crate::outln!(
                    "GPU adapter: {} (acquired in {:.3} s)",
                    g.describe(),
                    t.elapsed().as_secs_f64()
                )?;
                gpu_ctx = Some(g);
            }
            Err(e) if a.gpu => return Err(e).context("--gpu"),
            Err(e) => crate::outln!("no GPU adapter ({e}); running the CPU path")?,
        }
    } else if design == MapDesign::ModelFollowing && !a.cpu {
        crate::outln!("model-following maps run on the CPU path unless --gpu is given")?;
    }

    let mut map: Option<DesignMap> = None;
    if let Some(g) = &gpu_ctx {
        let t = Instant::now();
        let mapper = GpuMapper::new(g)?;
        let compile = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let total = spec.n_points();
        match with_progress(total, |p| {
            mapper.sweep_with_progress(g, &plant, &model, &spec, Some(p))
        }) {
            Ok(m) => {
                crate::outln!(
                    "path: GPU (f32, {}): {dims} in {:.3} s (pipeline compile {:.3} s, excluded)",
                    g.describe(),
                    t.elapsed().as_secs_f64(),
                    compile
                )?;
                map = Some(m);
            }
            Err(e @ (GpuMapError::Unsupported(_) | GpuMapError::Gpu(GpuError::Validation(_))))
                if !a.gpu =>
            {
                let why = e.to_string().replace('\n', " ");
                eprintln!("aeroservo: {why}; running the CPU path instead");
            }
            Err(e) => {
                return Err(e).context("--gpu (drop it to let the map fall back to the CPU path)")
            }
        }
    }
    drop(gpu_ctx);
    let map = match map {
        Some(m) => m,
        None => {
            let t = Instant::now();
            let m = with_progress(spec.n_points(), |p| {
                sweep_cpu_with_plant(&plant, &model, &spec, Some(p))
            })
            .with_context(|| format!("map for {}", a.design.given()))?;
            crate::outln!(
                "path: CPU (f64, {} threads): {dims} in {:.3} s",
                rayon::current_num_threads(),
                t.elapsed().as_secs_f64()
            )?;
            m
        }
    };

    let bounded = map.points.iter().filter(|p| p.tau_max_s.is_some()).count();
    let stable = map.points.iter().filter(|p| p.stable).count();
    match map.tau_range() {
        Some((lo, hi)) => crate::outln!(
            "τ_max {lo:.4}–{hi:.4} s over {bounded} bounded points; {stable} of {} stable",
            map.points.len()
        )?,
        None => crate::outln!(
            "no bounded τ_max; {stable} of {} points stable",
            map.points.len()
        )?,
    }
    // Render before writing anything, so that a rendering failure leaves no partial output.
    let png = match (&a.out, a.no_png) {
        (Some(out), false) => Some((out, render_png(&map, quantity)?)),
        _ => None,
    };
    if let Some(csv) = &a.csv {
        write_atomic(csv, map.to_csv().as_bytes())
            .with_context(|| format!("--csv: writing {}", csv.display()))?;
        crate::outln!("wrote {}", csv.display())?;
    }
    if let Some((out, img)) = png {
        img.save_png(out)
            .with_context(|| format!("--out: writing {}", out.display()))?;
        crate::outln!("wrote {}", out.display())?;
    }
    Ok(())
}

/// Runs `work` with a [`MapProgress`] and, once it has taken longer than
/// [`PROGRESS_AFTER`] (or the override), reports the points done on stderr every two seconds (so any map that
/// takes more than a second says how far it is, whatever its size, model or path).
fn with_progress<T>(total: usize, work: impl FnOnce(&MapProgress) -> T) -> T {
    let progress = MapProgress::default();
    let finished = AtomicBool::new(false);
    let t0 = Instant::now();
    std::thread::scope(|scope| {
        scope.spawn(|| {
            let mut next = progress_after();
            while !finished.load(Ordering::Relaxed) {
                if t0.elapsed() >= next {
                    next += Duration::from_secs(2);
                    let done = progress.done.load(Ordering::Relaxed);
                    eprintln!(
                        "map: {:.0} % ({done} of {total} points, {:.0} s)",
                        100.0 * done as f64 / total.max(1) as f64,
                        t0.elapsed().as_secs_f64()
                    );
                }
                std::thread::sleep(Duration::from_millis(50));
            }
        });
        let r = work(&progress);
        finished.store(true, Ordering::Relaxed);
        r
    })
}

fn render_png(map: &DesignMap, quantity: MapQuantity) -> anyhow::Result<RgbaImage> {
    let mut r = OffscreenRenderer::new().context("rendering the PNG needs a GPU adapter")?;
    let fig = MapFigure::new(std::sync::Arc::new(map.clone()), quantity);
    let style = crate::app::state::ViewStyle::new(false);
    let s = &map.spec;
    let title = match s.design {
        MapDesign::Classical => {
            let g = s.fixed_classical;
            let fixed: Vec<String> = [("k22", g.k22), ("kcf", g.kcf), ("k11", g.k11)]
                .into_iter()
                .filter(|(n, _)| *n != s.x.gain.name() && *n != s.y.gain.name())
                .map(|(n, v)| format!("{n} = {v}"))
                .chain([format!("p = {}", g.p)])
                .collect();
            format!(
                "Classical design: {} ({})",
                quantity.menu_label(),
                fixed.join(", ")
            )
        }
        MapDesign::ModelFollowing => {
            format!("Model following with LTR: {}", quantity.menu_label())
        }
    };
    let img = r.render(960, 700, 1.0, |ui| {
        ui.heading(title.as_str());
        ui.label(format!(
            "loop broken at the plant input; {} log frequencies {}–{} rad/s",
            s.n_freq, s.omega_range_rad_s.0, s.omega_range_rad_s.1
        ));
        let size = ui.available_size();
        heat_map(ui, &fig, None, size, &style);
    })?;
    Ok(img)
}
