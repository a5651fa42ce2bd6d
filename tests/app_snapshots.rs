//! egui_kittest snapshots of every view, at 1024×768, 1280×720, 1920×1080 and 3840×2160
//! points, with and without Presentation mode, and of the whole app window; each frame is also
//! checked for legible text from egui's own layout (the shapes of the frame's output):
//!
//! - no text shape overlaps another (their rectangles, shrunk by half a point, are disjoint);
//! - every text shape lies inside its clip rectangle and the screen (nothing is cut off), and
//!   none is a label truncated with an ellipsis;
//! - every character drawn is in the bundled DejaVu Sans (`app::fonts::SANS_ONLY`), so no
//!   glyph falls back to egui's fonts or to a replacement box, and no text uses an ASCII
//!   stand-in for notation (`^`, Greek letters spelt out);
//! - every axis of every plot (the frames the views report, `app::views::drawn_plots`) shows
//!   at least two numeric tick labels: below the frame for x, left of it for y.
//!
//! The PNGs (of the 1024-point layouts; the other sizes are checked but not stored) are
//! (and not of the presentation-mode tall views, Tables 2 600 points tall) rendered at half a pixel per point to keep them small (the layout is the one at full
//! scale; text is rasterised smaller). Refresh with
//! `UPDATE_SNAPSHOTS=1 cargo test --test app_snapshots`.

use aeroservo::app::export::{snapshot_ui, SnapshotOptions};
use aeroservo::app::fonts::SANS_ONLY;
use aeroservo::app::map_view::{snapshot_figure, MapFigure, MapQuantity};
use aeroservo::app::state::with_studio_ranges;
use aeroservo::app::views::{
    drawn_plots, report_plot, x_grid, x_ticks, y_grid, y_ticks, PlotId, ViewKind,
};
use aeroservo::app::worker::{compute, Computed};
use aeroservo::app::{AppOptions, StudioApp};
use aeroservo::core::design::model::Model;
use aeroservo::core::design::pipeline::DesignInputs;
use egui::epaint::{ClippedShape, Shape};
use egui::{FontFamily, FontId, Pos2, Rect};
use egui_kittest::kittest::Queryable;
use egui_kittest::{Harness, SnapshotResults};

const SIZES: [(f32, f32); 4] = [
    (1024.0, 768.0),
    (1280.0, 720.0),
    (1920.0, 1080.0),
    (3840.0, 2160.0),
];

fn paper() -> Computed {
    compute(
        &Model::elastic_transport(),
        &with_studio_ranges(DesignInputs::default()),
    )
    .expect("paper design")
}

/// A text shape as laid out: its text, screen rectangle and clip rectangle.
#[derive(Debug)]
struct TextBox {
    text: String,
    rect: Rect,
    clip: Rect,
    /// Opacity of its colour (egui_plot fades tick labels that are close together).
    alpha: u8,
    /// Laid out shorter than its text, ending in "…" (a truncated label).
    elided: bool,
}

fn collect(shape: &Shape, clip: Rect, out: &mut Vec<TextBox>) {
    match shape {
        Shape::Vec(v) => {
            for s in v {
                collect(s, clip, out);
            }
        }
        Shape::Text(t) => {
            let text = t.galley.job.text.clone();
            if text.trim().is_empty() {
                return;
            }
            // The rows' own rectangles: a label in a wrapping row starts its galley at the
            // row's left edge (its "leading space"), which is not text.
            let r = t
                .galley
                .rows
                .iter()
                .filter(|r| !r.row.glyphs.is_empty())
                .map(|r| r.rect_without_leading_space())
                .reduce(|a, b| a.union(b))
                .unwrap_or(t.galley.rect)
                .translate(t.pos.to_vec2());
            // Rotated text (egui_plot's y-axis label): the rotated rectangle's bounds.
            let rect = if t.angle == 0.0 {
                r
            } else {
                let rot = egui::emath::Rot2::from_angle(t.angle);
                let pts: Vec<Pos2> = [
                    r.left_top(),
                    r.right_top(),
                    r.left_bottom(),
                    r.right_bottom(),
                ]
                .iter()
                .map(|p| t.pos + rot * (*p - t.pos))
                .collect();
                Rect::from_points(&pts)
            };
            let color = t
                .galley
                .job
                .sections
                .first()
                .map(|s| s.format.color)
                .filter(|c| *c != egui::Color32::PLACEHOLDER)
                .unwrap_or(t.fallback_color);
            let alpha = (f32::from(color.a()) * t.opacity_factor) as u8;
            out.push(TextBox {
                text,
                rect,
                clip,
                alpha,
                elided: t.galley.elided,
            });
        }
        _ => {}
    }
}

fn text_boxes(shapes: &[ClippedShape]) -> Vec<TextBox> {
    let mut out = Vec::new();
    for s in shapes {
        collect(&s.shape, s.clip_rect, &mut out);
    }
    out
}

/// Greek letters spelt out in ASCII, which the views print as glyphs instead.
const STAND_INS: [&str; 10] = [
    "alpha", "tau", "omega", "sigma", "zeta", "rho", "delta", "psi", "theta", "lambda",
];

/// The layout checks with no scrolled area.
fn layout_problems(harness: &Harness<'_, impl Sized>, screen: Rect) -> Vec<String> {
    layout_problems_scrolled(harness, screen, &[])
}

/// The viewports of the window's vertical scroll areas (the design panel's, a tall view's)
/// that the app reported in the last pass (`app::views::scroll_viewports`).
fn window_viewports(harness: &Harness<'_, impl Sized>) -> Vec<Rect> {
    aeroservo::app::views::scroll_viewports(&harness.ctx)
}

/// The area within which text with clip rectangle `clip` must lie: `clip` within `screen`, but
/// open at the top or bottom where that edge is the edge of a vertical scroll area's viewport
/// (one of `scrolled`): what runs past it scrolls into view.
fn text_bounds(clip: Rect, screen: Rect, scrolled: &[Rect]) -> Rect {
    let mut bounds = clip.intersect(screen);
    for v in scrolled {
        // The content's clip spans the panel's width, the viewport stops at the scroll bar.
        if !v.x_range().contains(clip.center().x) {
            continue;
        }
        if (clip.top() - v.top()).abs() < 0.5 {
            bounds.min.y = f32::NEG_INFINITY;
        }
        if (clip.bottom() - v.bottom()).abs() < 0.5 {
            bounds.max.y = f32::INFINITY;
        }
    }
    bounds
}

/// Whether plot frame `f` is wholly in view: within the screen, and within the viewport of
/// the scroll area it lies in, if any (a plot scrolled partly out of view cannot show its
/// tick labels; the views' own tests check them at full height).
fn in_view(f: Rect, screen: Rect, scrolled: &[Rect]) -> bool {
    let expand = |r: Rect| r.expand(1.0);
    expand(screen).contains_rect(f)
        && scrolled
            .iter()
            .filter(|v| v.x_range().contains(f.center().x))
            .all(|v| expand(*v).contains_rect(f))
}

/// A tick label: a number as the views print them (digits, sign, decimal point, superscript
/// exponents, `×`, a unit sign such as `°`, `≥`).
fn is_tick_label(t: &str) -> bool {
    let t = t.trim();
    !t.is_empty()
        && t.chars()
            .any(|c| c.is_ascii_digit() || "⁰¹²³⁴⁵⁶⁷⁸⁹".contains(c))
        && t.chars()
            .all(|c| c.is_ascii_digit() || "⁰¹²³⁴⁵⁶⁷⁸⁹⁻.−-+×e°%≥ ".contains(c))
}

/// The distinct tick labels of each axis of the plot with frame `f`: `(x, y)`, counting only
/// labels painted at least half opaque. An x label
/// is centred within the frame's width and starts just below it; a y label is centred within
/// its height and ends just left of it.
fn axis_ticks(boxes: &[TextBox], f: Rect) -> (Vec<String>, Vec<String>) {
    let (mut xs, mut ys) = (Vec::new(), Vec::new());
    for b in boxes
        .iter()
        .filter(|b| is_tick_label(&b.text) && b.alpha >= 128)
    {
        let c = b.rect.center();
        let h = b.rect.height();
        if c.x >= f.left() - 1.0
            && c.x <= f.right() + 1.0
            && b.rect.top() >= f.bottom() - 1.0
            && b.rect.top() <= f.bottom() + 0.8 * h + 4.0
            && !xs.contains(&b.text)
        {
            xs.push(b.text.clone());
        }
        if c.y >= f.top() - 1.0
            && c.y <= f.bottom() + 1.0
            && b.rect.right() <= f.left() + 1.0
            && b.rect.right() >= f.left() - 0.8 * h - 8.0
            && !ys.contains(&b.text)
        {
            ys.push(b.text.clone());
        }
    }
    (xs, ys)
}

/// Every plot the views reported in the last pass, where wholly in view ([`in_view`]), has at
/// least two tick labels on each axis.
fn tick_problems(
    harness: &Harness<'_, impl Sized>,
    screen: Rect,
    scrolled: &[Rect],
) -> Vec<String> {
    let boxes = text_boxes(&harness.output().shapes);
    let mut problems = Vec::new();
    for p in drawn_plots(&harness.ctx)
        .into_iter()
        .filter(|p| in_view(p.frame, screen, scrolled))
    {
        let (xs, ys) = axis_ticks(&boxes, p.frame);
        if xs.len() < 2 {
            problems.push(format!("{}: x axis ticks {xs:?} (fewer than 2)", p.name));
        }
        if ys.len() < 2 {
            problems.push(format!("{}: y axis ticks {ys:?} (fewer than 2)", p.name));
        }
    }
    problems
}

/// The layout checks of the module documentation; returns the problems found. Text in one of
/// the `scrolled` viewports (of a vertical scroll area, such as the design panel's) may run
/// past the viewport's top and bottom ([`text_bounds`]): it scrolls into view.
fn layout_problems_scrolled(
    harness: &Harness<'_, impl Sized>,
    screen: Rect,
    scrolled: &[Rect],
) -> Vec<String> {
    let boxes = text_boxes(&harness.output().shapes);
    let mut problems = tick_problems(harness, screen, scrolled);
    assert!(boxes.len() > 10, "too few text shapes: {}", boxes.len());
    for b in &boxes {
        let inner = b.rect.shrink(0.5);
        if !text_bounds(b.clip, screen, scrolled).contains_rect(inner) {
            problems.push(format!(
                "clipped: {:?} at {:?} (clip {:?})",
                b.text, b.rect, b.clip
            ));
        }
    }
    // A label truncated to its row ends in an ellipsis: the text is cut off too.
    for b in &boxes {
        if b.elided {
            problems.push(format!("elided: {:?} at {:?}", b.text, b.rect));
        }
    }
    // What shows of each text: its rectangle within its clip.
    let shown = |b: &TextBox| b.rect.intersect(b.clip).shrink(0.5);
    for (i, a) in boxes.iter().enumerate() {
        for b in &boxes[i + 1..] {
            if shown(a).is_positive() && shown(b).is_positive() && shown(a).intersects(shown(b)) {
                problems.push(format!(
                    "overlap: {:?} at {:?} and {:?} at {:?}",
                    a.text, a.rect, b.text, b.rect
                ));
            }
        }
    }
    // No ASCII stand-ins for mathematical notation ("^" for a superscript, Greek letters
    // spelt out).
    for b in &boxes {
        let spelt = b
            .text
            .split(|c: char| !c.is_ascii_alphanumeric())
            .find(|w| STAND_INS.contains(&w.to_ascii_lowercase().as_str()));
        if b.text.contains('^') || spelt.is_some() {
            problems.push(format!("ASCII stand-in: {:?}", b.text));
        }
    }
    let font = FontId::new(14.0, FontFamily::Name(SANS_ONLY.into()));
    let mut missing: Vec<char> = Vec::new();
    harness.ctx.fonts_mut(|f| {
        for b in &boxes {
            for c in b.text.chars() {
                if !c.is_whitespace() && !missing.contains(&c) && !f.has_glyph(&font, c) {
                    missing.push(c);
                }
            }
        }
    });
    if !missing.is_empty() {
        problems.push(format!("not in DejaVu Sans: {missing:?}"));
    }
    problems
}

fn view_snapshots(kind: ViewKind) {
    let mut c = paper();
    if kind == ViewKind::Map {
        // A small grid keeps the debug-build test short (the snapshot command uses 40²).
        let fig = snapshot_figure(
            &Model::elastic_transport(),
            &c.studio.inputs,
            MapQuantity::TauMax,
            16,
        )
        .expect("design map");
        c.map = Some(std::sync::Arc::new(fig));
    }
    view_snapshots_of(kind, std::sync::Arc::new(c), "", true);
}

/// The snapshots of one view of `c` at every size, with and without Presentation mode;
/// `suffix` names the PNGs, stored (1024-point layouts only) when `store`.
fn view_snapshots_of(kind: ViewKind, c: std::sync::Arc<Computed>, suffix: &str, store: bool) {
    let mut all = Vec::new();
    let mut results = SnapshotResults::new();
    for (w, h) in SIZES {
        for presentation in [false, true] {
            let opts = SnapshotOptions {
                presentation,
                ..SnapshotOptions::default()
            };
            let c = c.clone();
            let bottom = std::sync::Arc::new(std::sync::Mutex::new(0.0f32));
            let seen = bottom.clone();
            let mut harness = Harness::builder()
                .with_size(egui::vec2(w, h))
                .with_pixels_per_point(0.5)
                .wgpu()
                .build_ui(move |ui| {
                    aeroservo::app::state::apply_theme(ui.ctx(), presentation);
                    egui::CentralPanel::default().show(ui, |ui| {
                        snapshot_ui(ui, kind, &c, &opts);
                        *seen.lock().expect("lock") = ui.min_rect().bottom();
                    });
                });
            harness.run_steps(3);
            // Tall views are exported as tall as their content (as `snapshot` does).
            let content = *bottom.lock().expect("lock") + 12.0;
            let h_shown = if kind.is_tall() && content > h {
                harness.set_size(egui::vec2(w, content.ceil()));
                harness.run_steps(3);
                content.ceil()
            } else {
                h
            };
            let screen = Rect::from_min_size(Pos2::ZERO, egui::vec2(w, h_shown));
            let name = format!(
                "view_{}{suffix}_{}x{}{}",
                kind.name(),
                w as u32,
                h as u32,
                if presentation { "_presentation" } else { "" }
            );
            for p in layout_problems(&harness, screen) {
                all.push(format!("{name}: {p}"));
            }
            // PNGs of the 1024-point layouts only (the others are checked, not stored), and
            // not of the long presentation-mode tall views (Tables, Margins).
            if store && w < 1100.0 && !(kind.is_tall() && presentation) {
                harness.snapshot(&name);
                results.extend(harness.take_snapshot_results());
            }
        }
    }
    assert_no_problems(&all, results);
}

#[test]
fn snapshot_rlocus() {
    view_snapshots(ViewKind::RootLoci);
}

#[test]
fn snapshot_bode() {
    view_snapshots(ViewKind::Bode);
}

#[test]
fn snapshot_robustness() {
    view_snapshots(ViewKind::Robustness);
}

#[test]
fn snapshot_tables() {
    view_snapshots(ViewKind::Tables);
}

#[test]
fn snapshot_steps() {
    view_snapshots(ViewKind::Steps);
}

#[test]
fn snapshot_margins() {
    view_snapshots(ViewKind::Margins);
}

#[test]
fn snapshot_delay() {
    view_snapshots(ViewKind::Delay);
}

#[test]
fn snapshot_map() {
    view_snapshots(ViewKind::Map);
}

/// Every other map quantity (its colour bar, ticks and legend entries) passes the layout
/// checks too (PNG stored for the exact delay margin only).
#[test]
fn map_quantities_pass_the_layout_checks() {
    let base = paper();
    let model = Model::elastic_transport();
    let fig =
        snapshot_figure(&model, &base.studio.inputs, MapQuantity::TauMax, 12).expect("design map");
    for q in MapQuantity::ALL {
        if q == MapQuantity::TauMax {
            continue;
        }
        let mut c = base.clone();
        c.map = Some(std::sync::Arc::new(MapFigure::new(fig.map.clone(), q)));
        let store = q == MapQuantity::DelayMargin;
        view_snapshots_of(
            ViewKind::Map,
            std::sync::Arc::new(c),
            &format!("_{}", q.name()),
            store,
        );
    }
}

#[test]
fn layout_check_catches_overlap_and_clipping() {
    // The check itself can fail: two labels painted on top of each other, and a label
    // wider than its clip rectangle.
    let mut harness = Harness::builder()
        .with_size(egui::vec2(300.0, 200.0))
        .build_ui(|ui| {
            aeroservo::app::state::apply_theme(ui.ctx(), false);
            let p = ui.painter();
            for _ in 0..2 {
                p.text(
                    egui::pos2(20.0, 20.0),
                    egui::Align2::LEFT_TOP,
                    "ρ = 70",
                    FontId::proportional(14.0),
                    egui::Color32::WHITE,
                );
            }
            ui.label("|e^(-j omega tau) - 1|");
            for k in 0..12 {
                ui.label(format!("label {k} ζ ω σ τ δ ψ ′ ⁻¹ → ○"));
            }
        });
    harness.run_steps(2);
    let problems = layout_problems(
        &harness,
        Rect::from_min_size(Pos2::ZERO, egui::vec2(300.0, 200.0)),
    );
    assert!(
        problems.iter().any(|p| p.starts_with("overlap")),
        "{problems:?}"
    );
    assert!(
        problems.iter().any(|p| p.starts_with("clipped")),
        "{problems:?}"
    );
    assert!(
        !problems.iter().any(|p| p.starts_with("not in")),
        "{problems:?}"
    );
    assert!(
        problems
            .iter()
            .any(|p| p.starts_with("ASCII stand-in") && p.contains("omega")),
        "{problems:?}"
    );
}

#[test]
fn tick_check_catches_an_axis_without_labels() {
    // Two plots reported to the check: one with the views' ticks, one whose tick
    // formatters print nothing on either axis (what Presentation mode once did to the Im axis).
    let mut harness = Harness::builder()
        .with_size(egui::vec2(800.0, 400.0))
        .build_ui(|ui| {
            aeroservo::app::state::apply_theme(ui.ctx(), false);
            ui.horizontal(|ui| {
                for (k, blank) in [(0usize, false), (1, true)] {
                    let mut plot = egui_plot::Plot::new(("tick-check", k))
                        .width(380.0)
                        .height(300.0)
                        .default_x_bounds(-0.8, 10.8)
                        .default_y_bounds(0.0, 5.0)
                        .x_grid_spacer(x_grid(ui))
                        .y_grid_spacer(y_grid(ui, false))
                        .x_axis_formatter(x_ticks)
                        .y_axis_formatter(y_ticks);
                    if blank {
                        plot = plot
                            .x_axis_formatter(|_, _| String::new())
                            .y_axis_formatter(|_, _| String::new());
                    }
                    let r = plot.show(ui, |pu| {
                        pu.line(egui_plot::Line::new("", vec![[0.0, 0.0], [10.0, 5.0]]));
                    });
                    report_plot(
                        ui.ctx(),
                        PlotId::new(ViewKind::Bode, k),
                        &format!("plot{k}"),
                        r.response.rect,
                    );
                }
            });
        });
    harness.run_steps(3);
    let screen = Rect::from_min_size(Pos2::ZERO, egui::vec2(800.0, 400.0));
    let problems = tick_problems(&harness, screen, &[]);
    assert!(
        !problems.iter().any(|p| p.starts_with("plot0")),
        "{problems:?}"
    );
    assert!(
        problems.iter().any(|p| p.starts_with("plot1: x axis")),
        "{problems:?}"
    );
    assert!(
        problems.iter().any(|p| p.starts_with("plot1: y axis")),
        "{problems:?}"
    );
}

#[test]
fn snapshot_app_window() {
    app_window_snapshots(false);
}

/// The window on the Map tab (its controls row, the map computed in the background).
#[test]
fn snapshot_app_window_map() {
    app_window_snapshots(true);
}

/// The app on the paper's model, computed in the foreground, without the timing readout.
/// The app's whole window at `w × h` points (half a pixel per point), rendered by wgpu.
fn window_harness(app: StudioApp, w: f32, h: f32) -> Harness<'static, StudioApp> {
    Harness::builder()
        .with_size(egui::vec2(w, h))
        .with_pixels_per_point(0.5)
        .wgpu()
        .build_ui_state(|ui, app: &mut StudioApp| app.show(ui), app)
}

/// Fails with every layout problem found (one per line), then with any snapshot mismatch.
fn assert_no_problems(all: &[String], results: SnapshotResults) {
    assert!(
        all.is_empty(),
        "{} problems:\n{}",
        all.len(),
        all.join("\n")
    );
    results.unwrap();
}

fn paper_app(presentation: bool) -> StudioApp {
    let mut app = StudioApp::with_design(
        Model::elastic_transport(),
        "elastic_transport.toml".into(),
        with_studio_ranges(DesignInputs::default()),
        AppOptions {
            background: false,
            persist: false,
        },
        None,
    );
    app.state_mut().view.show_timing = false;
    app.state_mut().view.presentation = presentation;
    app
}

/// The window with a maximised plot (the ρ locus): the layout checks at every size, and
/// the PNG at 1024×768 in Presentation mode.
#[test]
fn snapshot_app_window_maximised() {
    let mut all = Vec::new();
    let mut results = SnapshotResults::new();
    for (w, h) in SIZES {
        for presentation in [false, true] {
            let mut app = paper_app(presentation);
            app.state_mut().view.maximised = Some(PlotId::new(ViewKind::RootLoci, 3));
            let mut harness = window_harness(app, w, h);
            harness.run_steps(8);
            assert_eq!(
                drawn_plots(&harness.ctx).len(),
                1,
                "only the maximised plot"
            );
            let name = format!(
                "app_window_maximised_{}x{}{}",
                w as u32,
                h as u32,
                if presentation { "_presentation" } else { "" }
            );
            let screen = Rect::from_min_size(Pos2::ZERO, egui::vec2(w, h));
            let scrolled = window_viewports(&harness);
            for p in layout_problems_scrolled(&harness, screen, &scrolled) {
                all.push(format!("{name}: {p}"));
            }
            if w < 1100.0 && presentation {
                harness.snapshot(&name);
                results.extend(harness.take_snapshot_results());
            }
        }
    }
    assert_no_problems(&all, results);
}

/// Presentation mode switched on (and off again) in a running window, as a user does —
/// the other tests start in their mode: the layout checks after each switch, at every size,
/// on every tab of the window (the Map tab has its own test, which waits for its map).
#[test]
fn presentation_toggled_at_run_time_keeps_the_layout() {
    use aeroservo::app::state::Tab;
    let mut all = Vec::new();
    for (w, h) in SIZES {
        // One pixel per point, as the window under Xvfb (text is laid out per physical pixel).
        let mut harness = Harness::builder()
            .with_size(egui::vec2(w, h))
            .with_pixels_per_point(1.0)
            .build_ui_state(|ui, app: &mut StudioApp| app.show(ui), paper_app(false));
        harness.run_steps(8);
        for (tab, presentation) in Tab::ALL
            .into_iter()
            .filter(|t| *t != Tab::Map)
            .flat_map(|t| [(t, true), (t, false)])
        {
            harness.state_mut().state_mut().view.tab = tab;
            harness.state_mut().state_mut().view.presentation = presentation;
            // Only the frames the window would paint: until egui asks for no more.
            harness.run();
            let name = format!("toggled_{}x{}_{tab:?}_{presentation}", w as u32, h as u32);
            let screen = Rect::from_min_size(Pos2::ZERO, egui::vec2(w, h));
            let scrolled = window_viewports(&harness);
            for p in layout_problems_scrolled(&harness, screen, &scrolled) {
                all.push(format!("{name}: {p}"));
            }
        }
    }
    assert_no_problems(&all, SnapshotResults::new());
}

fn app_window_snapshots(map_tab: bool) {
    let mut all = Vec::new();
    let mut results = SnapshotResults::new();
    for (w, h) in SIZES {
        for presentation in [false, true] {
            let mut app = paper_app(presentation);
            if map_tab {
                app.state_mut().view.tab = aeroservo::app::state::Tab::Map;
            }
            let mut harness = window_harness(app, w, h);
            harness.run_steps(8);
            for _ in 0..3000 {
                if !map_tab || harness.state().map_view().figure().is_some() {
                    break;
                }
                std::thread::sleep(std::time::Duration::from_millis(5));
                harness.step();
            }
            harness.run_steps(2);
            assert!(harness.state().state().computed.is_some());
            assert!(harness.state().state().error.is_none());
            let name = format!(
                "app_window{}_{}x{}{}",
                if map_tab { "_map" } else { "" },
                w as u32,
                h as u32,
                if presentation { "_presentation" } else { "" }
            );
            let screen = Rect::from_min_size(Pos2::ZERO, egui::vec2(w, h));
            let scrolled = window_viewports(&harness);
            assert!(!scrolled.is_empty(), "the design panel's viewport");
            for p in layout_problems_scrolled(&harness, screen, &scrolled) {
                all.push(format!("{name}: {p}"));
            }
            // PNGs of the 1024-point layouts only (the others are checked, not stored).
            if w < 1100.0 {
                harness.snapshot(&name);
                results.extend(harness.take_snapshot_results());
            }
        }
    }
    assert_no_problems(&all, results);
}

/// The keyboard-shortcut list (F1) over the window at every size, with and without
/// Presentation mode: on screen whole, every line of it present; the PNG at 1024×768 with
/// Presentation mode is kept.
#[test]
fn snapshot_app_window_help() {
    let mut results = SnapshotResults::new();
    for (w, h) in SIZES {
        for presentation in [false, true] {
            let app = paper_app(presentation);
            let mut harness = window_harness(app, w, h);
            harness.run_steps(4);
            harness.key_press(egui::Key::F1);
            harness.run_steps(4);
            let screen = Rect::from_min_size(Pos2::ZERO, egui::vec2(w, h));
            let title = harness.get_by_label("Keyboard shortcuts");
            let r = title.rect();
            assert!(
                screen.contains_rect(r),
                "{w}×{h}: the list's title {r:?} is off screen"
            );
            for (keys, what) in aeroservo::app::SHORTCUTS {
                for label in [keys, what] {
                    let n = harness.get_by_label(label);
                    assert!(
                        screen.contains_rect(n.rect()),
                        "{w}×{h} presentation {presentation}: '{label}' at {:?} is off screen",
                        n.rect()
                    );
                }
            }
            if w < 1100.0 && presentation {
                harness.snapshot("app_window_help_1024x768_presentation");
                results.extend(harness.take_snapshot_results());
            }
        }
    }
    results.unwrap();
}
