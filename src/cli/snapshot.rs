//! `aeroservo snapshot --view rlocus|bode|robustness|tables|steps|all --out PATH`: renders the
//! app's views headlessly (offscreen egui-wgpu; works on lavapipe with no GPU) into PNG.

use std::path::PathBuf;

use anyhow::{bail, Context as _};
use clap::Args;

use super::design_flags::DesignFlags;
use crate::app::views::ViewKind;
use crate::app::worker::compute;
use crate::snapshot::render::OffscreenRenderer;
use crate::snapshot::views::{render_view, SnapshotOptions};

/// Arguments of `aeroservo snapshot`.
#[derive(Args, Debug, Default)]
pub struct SnapshotArgs {
    /// View: rlocus, bode, robustness, tables, steps, or all (one PNG per view into --out).
    #[arg(long)]
    pub view: String,
    /// Output PNG file (or folder with --view all).
    #[arg(long)]
    pub out: PathBuf,
    /// Width in pixels.
    #[arg(long, default_value_t = 1280)]
    pub width: u32,
    /// Height in pixels.
    #[arg(long, default_value_t = 800)]
    pub height: u32,
    /// Physical pixels per egui point.
    #[arg(long, default_value_t = 1.0)]
    pub scale: f32,
    /// Phase-loss delay τ of the robustness envelope (s).
    #[arg(long, default_value_t = 0.05)]
    pub tau: f64,
    /// Presentation mode (light background, large fonts, thick lines).
    #[arg(long)]
    pub presentation: bool,
    /// Model and design parameters.
    #[command(flatten)]
    pub design: DesignFlags,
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
                "unknown --view {:?}: expected rlocus, bode, robustness, tables, steps or all",
                a.view
            ),
        }
    };
    if a.width == 0 || a.height == 0 || a.width > 8192 || a.height > 8192 {
        bail!(
            "invalid size {}×{}: --width and --height must be 1..=8192 pixels",
            a.width,
            a.height
        );
    }
    if !(a.scale.is_finite() && a.scale > 0.0 && a.scale <= 8.0) {
        bail!("invalid --scale {}: must be in (0, 8]", a.scale);
    }
    if !(a.tau.is_finite() && a.tau >= 0.0) {
        bail!(
            "invalid --tau {}: must be a non-negative number of seconds",
            a.tau
        );
    }
    let (model, inputs) = a.design.load()?;
    let t0 = std::time::Instant::now();
    let computed = compute(&model, &inputs).map_err(|e| anyhow::anyhow!("design failed: {e}"))?;
    let compute_ms = t0.elapsed().as_secs_f64() * 1e3;
    let opts = SnapshotOptions {
        width: a.width,
        height: a.height,
        pixels_per_point: a.scale,
        tau_s: a.tau,
        presentation: a.presentation,
    };
    let targets: Vec<(ViewKind, PathBuf)> = if a.view == "all" {
        std::fs::create_dir_all(&a.out)
            .with_context(|| format!("creating folder {}", a.out.display()))?;
        views
            .iter()
            .map(|v| (*v, a.out.join(format!("{}.png", v.name()))))
            .collect()
    } else {
        if let Some(dir) = a.out.parent().filter(|d| !d.as_os_str().is_empty()) {
            if !dir.is_dir() {
                bail!("output folder {} does not exist", dir.display());
            }
        }
        vec![(views[0], a.out.clone())]
    };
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
