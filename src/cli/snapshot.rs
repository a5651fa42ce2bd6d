//! `aeroservo snapshot --view rlocus|bode|robustness|tables|steps|map|all --out PATH`: renders
//! the app's views headlessly (offscreen egui-wgpu; works on lavapipe with no GPU) into PNG, or
//! into SVG ([`crate::snapshot::svg`], no GPU at all) when `--out` ends in `.svg` (`--format
//! svg` with `--view all`); any other extension is refused. The Map view's design map (k22 ×
//! k11 around the design, [`crate::app::map_view::SNAPSHOT_GRID`]² points) is computed
//! synchronously on the CPU path; `--quantity` picks what it shows. `--plot N` draws the
//! view's N-th plot alone (as the app's "Export this plot").

use std::path::PathBuf;

use anyhow::{bail, Context as _};
use clap::Args;

use super::design_flags::{DesignFlags, RequirementFlags};
use super::output::{check_output_file, check_output_folder, terminal_safe};
use crate::app::export::{render_svg, render_view, SnapshotOptions};
use crate::app::map_view::{snapshot_figure, MapQuantity, SNAPSHOT_GRID};
use crate::app::views::{plot_count, PlotId, ViewKind};
use crate::app::worker::compute;
use crate::snapshot::render::OffscreenRenderer;

/// Arguments of `aeroservo snapshot`.
#[derive(Args, Debug, Default)]
pub struct SnapshotArgs {
    /// View: rlocus, bode, robustness, tables, steps, margins, delay, map, or all (one PNG per
    /// view into --out).
    #[arg(long)]
    pub view: String,
    /// Output file, PNG or SVG by its extension (or the folder with --view all).
    #[arg(long)]
    pub out: PathBuf,
    /// Image format of --view all: png or svg (a single view takes it from --out).
    #[arg(long, default_value = "png")]
    pub format: String,
    /// Width in pixels.
    #[arg(long, default_value_t = 1280, allow_negative_numbers = true)]
    pub width: i64,
    /// Height in pixels.
    #[arg(long, default_value_t = 800, allow_negative_numbers = true)]
    pub height: i64,
    /// Physical pixels per egui point.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub scale: f32,
    /// Phase-loss delay τ of the robustness envelope (s).
    #[arg(long, default_value_t = 0.05, allow_negative_numbers = true)]
    pub tau: f64,
    /// Presentation mode (light background, large fonts, thick lines).
    #[arg(long)]
    pub presentation: bool,
    /// What the map view shows: tau_max, delay_margin, sigma_min, zeta_sp, zeta_f1 or
    /// stability.
    #[arg(long, default_value = "tau_max")]
    pub quantity: String,
    /// One plot of the view alone, filling the image (1 = the first: the k22, kcf, k11 and
    /// ρ loci; Bode's magnitudes, then its phases; one per output in steps; classical, then
    /// model following in robustness and delay; disk margin, then delay plane in margins).
    #[arg(long)]
    pub plot: Option<usize>,
    /// Model and design parameters.
    #[command(flatten)]
    pub design: DesignFlags,
    /// The requirements shaded on the loci and drawn on Robustness.
    #[command(flatten)]
    pub requirements: RequirementFlags,
}

/// Runs `aeroservo snapshot`.
///
/// # Errors
/// Bad arguments, a bad model, an unstabilizable design, no GPU adapter, or write failures.
pub fn run(a: &SnapshotArgs) -> anyhow::Result<()> {
    let views: Vec<ViewKind> = if a.view == "all" {
        ViewKind::ALL.to_vec()
    } else {
        match ViewKind::from_name(&a.view) {
            Some(v) => vec![v],
            None => bail!(
                "unknown --view {}: expected rlocus, bode, robustness, tables, steps, map or all",
                terminal_safe(&format!("{:?}", a.view))
            ),
        }
    };
    let Some(quantity) = MapQuantity::from_name(&a.quantity) else {
        bail!(
            "unknown --quantity {}: expected one of {}",
            terminal_safe(&format!("{:?}", a.quantity)),
            MapQuantity::ALL.map(|q| q.name()).join(", ")
        );
    };
    for (flag, v) in [("--width", a.width), ("--height", a.height)] {
        if !(1..=8192).contains(&v) {
            bail!("{flag} = {v} is out of range: give 1 to 8192 pixels");
        }
    }
    if !(a.scale.is_finite() && a.scale > 0.0 && a.scale <= 8.0) {
        bail!(
            "--scale = {} is out of range: give a number in (0, 8]",
            a.scale
        );
    }
    if !(a.tau.is_finite() && (0.0..=100.0).contains(&a.tau)) {
        bail!(
            "--tau = {} is out of range: give a delay of 0 to 100 seconds",
            a.tau
        );
    }
    let format = if a.view == "all" {
        match a.format.to_ascii_lowercase().as_str() {
            f @ ("png" | "svg") => f.to_string(),
            _ => bail!(
                "--format {}: unknown image format; give png or svg",
                terminal_safe(&format!("{:?}", a.format))
            ),
        }
    } else {
        match a
            .out
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase())
            .as_deref()
        {
            Some(f @ ("png" | "svg")) => f.to_string(),
            other => bail!(
                "--out {}: unknown image format {}; give a file name ending in .png or .svg",
                terminal_safe(&a.out.display().to_string()),
                other.map_or("(no extension)".to_string(), |e| format!(
                    ".{}",
                    terminal_safe(e)
                ))
            ),
        }
    };
    // Output paths before any work.
    let targets: Vec<(ViewKind, PathBuf)> = if a.view == "all" {
        if a.out
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("png") || e.eq_ignore_ascii_case("svg"))
        {
            bail!(
                "--out {}: with --view all this is the folder the images go into, not a file",
                terminal_safe(&a.out.display().to_string())
            );
        }
        if !a.out.is_dir() {
            if let Some(parent) = a.out.parent().filter(|d| !d.as_os_str().is_empty()) {
                check_output_folder("--out", parent)?;
            }
            std::fs::create_dir_all(&a.out).with_context(|| {
                format!(
                    "--out: creating folder {}",
                    terminal_safe(&a.out.display().to_string())
                )
            })?;
        }
        check_output_folder("--out", &a.out)?;
        views
            .iter()
            .map(|v| (*v, a.out.join(format!("{}.{format}", v.name()))))
            .collect()
    } else {
        check_output_file("--out", &a.out, &format)?;
        vec![(views[0], a.out.clone())]
    };
    let (model, inputs) = a.design.load()?;
    let requirements = a.requirements.requirements()?;
    let inputs = crate::app::state::with_studio_ranges(inputs);
    let t0 = std::time::Instant::now();
    let mut computed = compute(&model, &inputs)
        .map_err(|e| anyhow::anyhow!("design for {} failed: {e}", a.design.given()))?;
    if targets.iter().any(|(k, _)| *k == ViewKind::Map) {
        let fig = snapshot_figure(&model, &inputs, quantity, SNAPSHOT_GRID)
            .map_err(|e| anyhow::anyhow!("design map for {} failed: {e}", a.design.given()))?;
        computed.map = Some(std::sync::Arc::new(fig));
    }
    let compute_ms = t0.elapsed().as_secs_f64() * 1e3;
    let focus = match a.plot {
        None => None,
        Some(_) if a.view == "all" => {
            bail!("--plot picks one plot of one view: give --view too, not all")
        }
        Some(n) => {
            let kind = views[0];
            let count = plot_count(kind, &computed);
            if n == 0 || n > count {
                bail!(
                    "--plot {n}: the {} view has {}",
                    kind.name(),
                    match count {
                        0 => "no plots".to_string(),
                        1 => "one plot (--plot 1)".to_string(),
                        c => format!("plots 1 to {c}"),
                    }
                );
            }
            Some(PlotId::new(kind, n - 1))
        }
    };
    let opts = SnapshotOptions {
        width: a.width as u32,
        height: a.height as u32,
        pixels_per_point: a.scale,
        tau_s: a.tau,
        presentation: a.presentation,
        focus,
        requirements,
    };
    if format == "svg" {
        eprintln!("computed the design in {compute_ms:.1} ms; writing SVG (no GPU needed)");
        for (kind, path) in targets {
            let svg = render_svg(kind, &computed, &opts);
            crate::fileio::write_atomic(&path, svg.as_bytes())
                .with_context(|| format!("writing {}", path.display()))?;
            eprintln!("wrote {} ({} bytes)", path.display(), svg.len());
        }
        return Ok(());
    }
    let mut renderer = OffscreenRenderer::new().map_err(|e| {
        anyhow::anyhow!(
            "no GPU adapter for offscreen rendering ({e}); on a machine without a GPU install \
             lavapipe (Debian: apt-get install mesa-vulkan-drivers libvulkan1)"
        )
    })?;
    eprintln!(
        "computed the design in {compute_ms:.1} ms; rendering with {}",
        renderer.adapter()
    );
    for (kind, path) in targets {
        let t = std::time::Instant::now();
        let img = render_view(&mut renderer, kind, &computed, &opts)
            .with_context(|| format!("rendering {}", kind.name()))?;
        img.save_png(&path)
            .with_context(|| format!("writing {}", path.display()))?;
        eprintln!(
            "wrote {} ({}×{}, {:.0} ms)",
            path.display(),
            img.width,
            img.height,
            t.elapsed().as_secs_f64() * 1e3
        );
    }
    Ok(())
}
