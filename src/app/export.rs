//! The app's exports of a view (or of one plot of it, [`SnapshotOptions::focus`]): drawn by
//! the same `*_ui` function as in the window, with a one-line caption. PNG (native only) is
//! rendered offscreen through `OffscreenRenderer`; `aeroservo snapshot` loops over the views
//! with `render_view` (the browser crops a screenshot of the window instead, `view_png.rs`).
//! SVG ([`render_svg`]) needs no renderer, so the browser build has it too.

use super::format::num;
use super::state::{apply_theme, ViewStyle};
use super::views::{view_ui, PlotId, ViewKind};
use super::worker::Computed;
use crate::core::design::requirements::Requirements;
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
    /// The requirements shaded and checked ([`ViewStyle::requirements`]).
    pub requirements: Requirements,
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
            requirements: Requirements::default(),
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
        requirements: opts.requirements,
        ..ViewStyle::new(opts.presentation)
    };
    view_ui(ui, kind, c, &mut tau_s, &style);
}

/// Tallest offscreen render of a tall view; taller ones are rendered in tiles of this height
/// and stitched (a 96-state model's Tables are 13 633 px tall at 1280 px wide: one render
/// held the 70 MB image three times over — texture, read-back buffer, image — and peaked at
/// 381 MB).
#[cfg(not(target_arch = "wasm32"))]
pub const TILE_PX: u32 = 2048;

/// Rows each tile after the first renders above its own and drops (see
/// [`render_view_tiled`]).
#[cfg(not(target_arch = "wasm32"))]
const TILE_OVERLAP_PX: u32 = 32;

/// Renders one view with an existing renderer (native) (tall views, [`ViewKind::is_tall`]: as
/// tall as their content, at least `opts.height`, in tiles of [`TILE_PX`]).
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
    render_view_tiled(renderer, kind, c, opts, TILE_PX)
}

/// [`render_view`] with tiles of `tile_px` rows (the Tables view only, see the code): each
/// tile lays out the whole view at its full height, shifted up by the tile's offset (a whole
/// number of pixels) and clipped to the tile, so the stitched image is the one a single
/// render would give.
///
/// # Errors
/// The renderer's errors (bad size, GPU failure); a zero `tile_px`.
#[cfg(not(target_arch = "wasm32"))]
pub fn render_view_tiled(
    renderer: &mut OffscreenRenderer,
    kind: ViewKind,
    c: &Computed,
    opts: &SnapshotOptions,
    tile_px: u32,
) -> Result<RgbaImage, RenderError> {
    apply_theme(renderer.context(), opts.presentation);
    if !opts.tall(kind) {
        return renderer.render(opts.width, opts.height, opts.pixels_per_point, |ui| {
            snapshot_ui(ui, kind, c, opts)
        });
    }
    if tile_px == 0 {
        return Err(RenderError::InvalidSize {
            width: opts.width,
            height: 0,
            max: 0,
        });
    }
    // As tall as the content (at least the requested height), so every row shows.
    let mut bottom = 0.0f32;
    let first = renderer.render(opts.width, opts.height, opts.pixels_per_point, |ui| {
        snapshot_ui(ui, kind, c, opts);
        bottom = ui.min_rect().bottom();
    })?;
    let ppp = opts.pixels_per_point;
    let needed = ((bottom + 12.0) * ppp).ceil() as u32;
    if needed <= opts.height {
        return Ok(first);
    }
    drop(first);
    // Only text views are tiled: a plot keeps per-frame memory (bounds, axis widths) that a
    // tile where it is off screen disturbs, and the Margins view's plots shifted by 4 px
    // across a seam (tests::tiles_stitch_to_the_single_render).
    if needed <= tile_px || kind != ViewKind::Tables {
        return renderer.render(opts.width, needed, ppp, |ui| snapshot_ui(ui, kind, c, opts));
    }
    let full_h_pt = needed as f32 / ppp;
    let row_bytes = opts.width as usize * 4;
    let mut pixels = Vec::with_capacity(row_bytes * needed as usize);
    let mut y0 = 0u32;
    while y0 < needed {
        let h = tile_px.min(needed - y0);
        // Each tile after the first starts TILE_OVERLAP_PX higher and drops those rows: egui
        // leaves the top few rows of a frame unpainted where a text line crosses them.
        let overlap = TILE_OVERLAP_PX.min(y0);
        let start = y0 - overlap;
        let rows = h + overlap;
        let shift = start as f32 / ppp;
        let tile = renderer.render(opts.width, rows, ppp, |ui| {
            // The panel's rect in a full-height render, moved up by the tile's offset.
            let r = ui.max_rect();
            let bottom_margin = rows as f32 / ppp - r.max.y;
            let rect = egui::Rect::from_min_max(
                egui::pos2(r.min.x, r.min.y - shift),
                egui::pos2(r.max.x, full_h_pt - bottom_margin - shift),
            );
            ui.scope_builder(egui::UiBuilder::new().max_rect(rect), |ui| {
                snapshot_ui(ui, kind, c, opts)
            });
        })?;
        pixels.extend_from_slice(&tile.pixels[overlap as usize * row_bytes..]);
        y0 += h;
    }
    Ok(RgbaImage {
        width: opts.width,
        height: needed,
        pixels,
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

#[cfg(all(test, not(target_arch = "wasm32")))]
mod tests {
    use super::*;
    use crate::core::design::inputs::DesignInputs;
    use crate::core::design::model::Model;

    /// The Tables view rendered in 250-row tiles is the single render, stitched: same size,
    /// and no pixel differs by more than anti-aliasing rounding (the seams included). Margins
    /// (plots) is never tiled: it comes out as one render.
    #[test]
    fn tiles_stitch_to_the_single_render() {
        let c = crate::app::worker::compute(&Model::elastic_transport(), &DesignInputs::default())
            .expect("paper design");
        let mut r = OffscreenRenderer::new().expect("renderer");
        let opts = SnapshotOptions {
            height: 400,
            ..SnapshotOptions::default()
        };
        for kind in [ViewKind::Tables, ViewKind::Margins] {
            // Margins is rendered whole whatever the tile size (its plots are not tiled).
            let one = render_view_tiled(&mut r, kind, &c, &opts, u32::MAX).unwrap();
            let tiled = render_view_tiled(&mut r, kind, &c, &opts, 250).unwrap();
            assert!(
                one.height > 3 * 250,
                "{kind:?} is {} px tall: no seams tested",
                one.height
            );
            assert_eq!(
                (one.width, one.height),
                (tiled.width, tiled.height),
                "{kind:?}"
            );
            let mut off = 0usize;
            for (a, b) in one.pixels.chunks(4).zip(tiled.pixels.chunks(4)) {
                let d: i32 = a
                    .iter()
                    .zip(b)
                    .map(|(&x, &y)| (i32::from(x) - i32::from(y)).abs())
                    .sum();
                assert!(d <= 32, "{kind:?}: a pixel differs by {d}");
                off += usize::from(d > 0);
            }
            assert!(
                off * 1000 < one.pixels.len() / 4,
                "{kind:?}: {off} pixels differ"
            );
        }
        assert!(render_view_tiled(&mut r, ViewKind::Tables, &c, &opts, 0).is_err());
    }
}
