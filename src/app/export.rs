//! The app's exports of a view (or of one plot of it, [`SnapshotOptions::focus`]): drawn by
//! the same `*_ui` function as in the window, with a one-line caption. PNG (native only) is
//! rendered offscreen through `OffscreenRenderer`; `aeroservo snapshot` loops over the views
//! with `render_view` (the browser crops a screenshot of the window instead, `view_png.rs`).
//! SVG ([`render_svg`]) needs no renderer, so the browser build has it too.

use super::format::num;
use super::state::{apply_theme, ViewStyle};
use super::views::{view_ui, PlotId, ViewKind};
use super::worker::Computed;
#[cfg(not(target_arch = "wasm32"))]
use crate::snapshot::render::{OffscreenRenderer, RenderError, RgbaImage};

/// Size, scale and view settings of a snapshot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SnapshotOptions {
    /// Width (px).
    pub width: u32,
    /// Height (px).
    pub height: u32,
    /// Physical pixels per egui point.
    pub pixels_per_point: f32,
    /// Phase-loss delay τ for the robustness envelope (s).
    pub tau_s: f64,
    /// Presentation mode (light, large, thick).
    pub presentation: bool,
    /// One plot of the view alone, filling the image (`None`: the whole view).
    pub focus: Option<PlotId>,
}

impl Default for SnapshotOptions {
    fn default() -> Self {
        SnapshotOptions {
            width: 1280,
            height: 800,
            pixels_per_point: 1.0,
            tau_s: 0.05,
            presentation: false,
            focus: None,
        }
    }
}

impl SnapshotOptions {
    /// Whether the export is as tall as its content ([`ViewKind::is_tall`], unless one plot
    /// alone is exported).
    pub fn tall(&self, kind: ViewKind) -> bool {
        kind.is_tall() && self.focus.is_none()
    }
}

/// Draws a view (or its plot `opts.focus` alone) with a one-line caption (what the snapshot
/// and the app's PNG export show).
pub fn snapshot_ui(ui: &mut egui::Ui, kind: ViewKind, c: &Computed, opts: &SnapshotOptions) {
    let s = &c.studio;
    let g = &s.inputs.classical;
    let what = match opts.focus {
        Some(f) if f.view == kind => format!("{} plot {}", kind.name(), f.index + 1),
        _ => kind.name().to_string(),
    };
    ui.label(
        egui::RichText::new(format!(
            "aeroservo · {what} · {} · k22 = {}, kcf = {}, k11 = {}, p = {} · ρ = {}",
            s.model.name,
            num(g.k22),
            num(g.kcf),
            num(g.k11),
            num(g.p),
            num(s.inputs.mf.rho)
        ))
        .small(),
    );
    let mut tau_s = opts.tau_s;
    let style = ViewStyle {
        focus: opts.focus,
        ..ViewStyle::new(opts.presentation)
    };
    view_ui(ui, kind, c, &mut tau_s, &style);
}

/// Renders one view with an existing renderer (native) (tall views, [`ViewKind::is_tall`]: as tall as
/// their content, at least `opts.height`).
///
/// # Errors
/// The renderer's errors (bad size, GPU failure).
#[cfg(not(target_arch = "wasm32"))]
pub fn render_view(
    renderer: &mut OffscreenRenderer,
    kind: ViewKind,
    c: &Computed,
    opts: &SnapshotOptions,
) -> Result<RgbaImage, RenderError> {
    apply_theme(renderer.context(), opts.presentation);
    if !opts.tall(kind) {
        return renderer.render(opts.width, opts.height, opts.pixels_per_point, |ui| {
            snapshot_ui(ui, kind, c, opts)
        });
    }
    // As tall as the content (at least the requested height), so every row shows.
    let mut bottom = 0.0f32;
    let first = renderer.render(opts.width, opts.height, opts.pixels_per_point, |ui| {
        snapshot_ui(ui, kind, c, opts);
        bottom = ui.min_rect().bottom();
    })?;
    let needed = ((bottom + 12.0) * opts.pixels_per_point).ceil() as u32;
    if needed <= opts.height {
        return Ok(first);
    }
    renderer.render(opts.width, needed, opts.pixels_per_point, |ui| {
        snapshot_ui(ui, kind, c, opts)
    })
}

/// Renders one view with a fresh renderer and encodes it as PNG (native).
///
/// # Errors
/// No GPU adapter, a bad size, or an encoding failure.
#[cfg(not(target_arch = "wasm32"))]
pub fn render_png(
    kind: ViewKind,
    c: &Computed,
    opts: &SnapshotOptions,
) -> Result<Vec<u8>, RenderError> {
    let mut r = OffscreenRenderer::new()?;
    render_view(&mut r, kind, c, opts)?.encode_png()
}

/// The view as an SVG document (the same drawing as [`render_png`], laid out by egui without
/// a GPU, see [`crate::snapshot::svg`]); tall views are as tall as their content.
pub fn render_svg(kind: ViewKind, c: &Computed, opts: &SnapshotOptions) -> String {
    let ctx = egui::Context::default();
    apply_theme(&ctx, opts.presentation);
    let ppp = if opts.pixels_per_point > 0.0 {
        opts.pixels_per_point
    } else {
        1.0
    };
    let w = opts.width as f32 / ppp;
    let mut h = opts.height as f32 / ppp;
    if opts.tall(kind) {
        let mut bottom = 0.0f32;
        let _ = crate::snapshot::svg::layout_shapes(&ctx, w, h, |ui| {
            snapshot_ui(ui, kind, c, opts);
            bottom = ui.min_rect().bottom();
        });
        h = h.max((bottom + 12.0).ceil());
    }
    let shapes =
        crate::snapshot::svg::layout_shapes(&ctx, w, h, |ui| snapshot_ui(ui, kind, c, opts));
    let bg = ctx.global_style().visuals.panel_fill;
    // The map's cells (drawn as sharp rectangles).
    let mut images = std::collections::HashMap::new();
    if let (ViewKind::Map, Some(fig)) = (kind, &c.map) {
        let tex = super::map_view::figure_texture(&ctx, fig);
        images.insert(tex.id(), super::map_view::map_image(fig));
    }
    crate::snapshot::svg::to_svg(&shapes, w, h, bg, Some(super::fonts::SANS_TTF), &images)
}
