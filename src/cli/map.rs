//! `aeroservo map`: a design-space map of τ_max and damping over two gains, on the GPU
//! (by default for the classical design when an adapter exists; with `--gpu` for the
//! model-following one) or the CPU, written as a PNG heat map
//! (rendered offscreen through egui) and optionally a CSV.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{bail, Context};
use clap::{Args, ValueEnum};

use super::design_flags::DesignFlags;
use crate::app::map_view::{heat_map, map_texture};
use crate::core::design::map::{sweep_cpu_with_plant, DesignMap, MapAxis, MapDesign, MapSpec};
use crate::core::design::plant::PlantAnalysis;
use crate::gpu::device::GpuContext;
use crate::gpu::map::GpuMapper;
use crate::snapshot::render::OffscreenRenderer;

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
    /// Horizontal axis NAME:FROM:TO:COUNT, both ends included [classical default
    /// k22:0:0.2:256; model following rho:0.001:10000:64].
    #[arg(long, allow_hyphen_values = true)]
    pub x: Option<String>,
    /// Vertical axis NAME:FROM:TO:COUNT [classical default k11:-0.2:0:256; model following
    /// ltr_q:1:10000:64].
    #[arg(long, allow_hyphen_values = true)]
    pub y: Option<String>,
    /// Number of log-spaced frequencies, 0.01–100 rad/s [512].
    #[arg(long)]
    pub freqs: Option<usize>,
    /// PNG heat map to write.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// CSV to write (one row per grid point).
    #[arg(long)]
    pub csv: Option<PathBuf>,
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

/// Runs `aeroservo map`.
pub fn run(a: &MapArgs) -> anyhow::Result<()> {
    let (model, inputs) = a.design.load()?;
    let design = match a.design_choice {
        MapDesignArg::Classical => MapDesign::Classical,
        MapDesignArg::ModelFollowing => MapDesign::ModelFollowing,
    };
    let (dx, dy) = match design {
        MapDesign::Classical => ("k22:0:0.2:256", "k11:-0.2:0:256"),
        MapDesign::ModelFollowing => ("rho:0.001:10000:64", "ltr_q:1:10000:64"),
    };
    let x = MapAxis::parse(a.x.as_deref().unwrap_or(dx)).context("--x")?;
    let y = MapAxis::parse(a.y.as_deref().unwrap_or(dy)).context("--y")?;
    let mut spec = MapSpec::new(design, x, y);
    spec.fixed_classical = inputs.classical;
    spec.fixed_mf = inputs.mf;
    if let Some(n) = a.freqs {
        spec.n_freq = n;
    }
    spec.validate()?;
    if a.out.is_none() && !a.no_png {
        bail!("--out FILE.png is required (or pass --no-png)");
    }
    let plant = PlantAnalysis::new(&model)?;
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
                println!(
                    "GPU adapter: {} (acquired in {:.3} s)",
                    g.describe(),
                    t.elapsed().as_secs_f64()
                );
                gpu_ctx = Some(g);
            }
            Err(e) if a.gpu => return Err(e).context("--gpu"),
            Err(e) => println!("no GPU adapter ({e}); running the CPU path"),
        }
    } else if design == MapDesign::ModelFollowing && !a.cpu {
        println!("model-following maps run on the CPU path unless --gpu is given");
    }

    let map: DesignMap = if let Some(g) = &gpu_ctx {
        let t = Instant::now();
        let mapper = GpuMapper::new(g)?;
        let compile = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let map = mapper.sweep(g, &plant, &model, &spec)?;
        println!(
            "path: GPU (f32, {}): {dims} in {:.3} s (pipeline compile {:.3} s, excluded)",
            g.describe(),
            t.elapsed().as_secs_f64(),
            compile
        );
        map
    } else {
        let t = Instant::now();
        let map = sweep_cpu_with_plant(&plant, &model, &spec, None)?;
        println!(
            "path: CPU (f64, {} threads): {dims} in {:.3} s",
            rayon::current_num_threads(),
            t.elapsed().as_secs_f64()
        );
        map
    };
    drop(gpu_ctx);

    let bounded = map.points.iter().filter(|p| p.tau_max_s.is_some()).count();
    let stable = map.points.iter().filter(|p| p.stable).count();
    match map.tau_range() {
        Some((lo, hi)) => println!(
            "τ_max {lo:.4}–{hi:.4} s over {bounded} bounded points; {stable} of {} stable",
            map.points.len()
        ),
        None => println!(
            "no bounded τ_max; {stable} of {} points stable",
            map.points.len()
        ),
    }
    if let Some(csv) = &a.csv {
        std::fs::write(csv, map.to_csv()).with_context(|| format!("writing {}", csv.display()))?;
        println!("wrote {}", csv.display());
    }
    if !a.no_png {
        if let Some(out) = &a.out {
            write_png(&map, out)?;
            println!("wrote {}", out.display());
        }
    }
    Ok(())
}

fn write_png(map: &DesignMap, out: &std::path::Path) -> anyhow::Result<()> {
    let mut r = OffscreenRenderer::new().context("rendering the PNG needs a GPU adapter")?;
    let texture = map_texture(r.context(), map);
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
                "Classical design: allowable delay τ_max ({})",
                fixed.join(", ")
            )
        }
        MapDesign::ModelFollowing => "Model following with LTR: allowable delay τ_max".to_string(),
    };
    let img = r.render(960, 700, 1.0, |ui| {
        ui.heading(title.as_str());
        ui.label(format!(
            "loop broken at the plant input; {} log frequencies {}–{} rad/s",
            s.n_freq, s.omega_range_rad_s.0, s.omega_range_rad_s.1
        ));
        let size = ui.available_size();
        heat_map(ui, map, &texture, None, size);
    })?;
    img.save_png(out)
        .with_context(|| format!("writing {}", out.display()))?;
    Ok(())
}
