//! Root loci versus k22 (Fig. 4), kcf (Fig. 5), k11 (Fig. 6) and ρ (Fig. 8): open-loop poles ×,
//! zeros ○, the branches, the closed-loop poles at the current value as large markers, and
//! damping-ratio rays and ωn circles; equal axis scale, hover readout of gain, pole, ζ, ωn.
//!
//! One legend above the four names the series (branches, poles, zeros, closed-loop poles); each
//! plot's own line gives its current value, and "Maximise" shows one locus alone.
//!
//! Each plot opens fitted ([`fit_bounds`]) to the region where the open-loop poles, the zeros
//! (for ρ: the branch ends, the stable mirror images of the followed zeros, Kalman's
//! asymptotic result for the LQR as ρ → 0) and the current closed-loop poles lie; dragging
//! pans, Ctrl + wheel (or a pinch) zooms about the pointer, the wheel alone does nothing (it
//! used to pan the data off screen), and "Fit" (or a double click) restores the fit.
//!
//! Direct manipulation (as in sisotool): pressing on a closed-loop pole marker and dragging
//! moves it along its branch ([`snap_to_branch`]: the nearest point of the drawn branches,
//! projected onto the segment between two computed points, the parameter interpolated
//! linearly — geometrically for ρ); the value is shown beside the pointer and handed to the
//! app ([`take_pole_drag`]), which sets k22, kcf, k11 or ρ so that every view follows while
//! the pole moves. Elsewhere a drag pans as before.

use egui_plot::{Line, LineStyle, MarkerShape, Plot, PlotPoint, Points, Text};

use super::legend::{legend_row, legend_ui, Dash, Entry, Swatch};
use super::{cell_size, csv_num, PlotId, ViewKind};
use crate::app::format::{complex, num};
use crate::app::state::ViewStyle;
use crate::core::design::pipeline::Studio;
use crate::core::lti::linalg::C64;

/// One locus, whatever its parameter.
pub struct LocusData<'a> {
    /// Plot id.
    pub id: &'static str,
    /// Title (parameter and figure).
    pub title: String,
    /// Parameter name.
    pub parameter: &'static str,
    /// Parameter values along the branches.
    pub values: &'a [f64],
    /// Branches (branch-major; NaN = at infinity).
    pub branches: &'a [Vec<C64>],
    /// Open-loop poles (×).
    pub poles: &'a [C64],
    /// Zeros (○).
    pub zeros: &'a [C64],
    /// The current parameter value.
    pub current_value: f64,
    /// Closed-loop poles at the current value.
    pub current: &'a [C64],
    /// Draw the zeros' stable mirror images `−|Re z| + j Im z` (the ρ locus ends there).
    pub mirror_zeros: bool,
    /// The parameter is log spaced (ρ): a dragged pole between two branch points takes the
    /// geometric, not the arithmetic, interpolation of their values.
    pub log_parameter: bool,
}

impl<'a> LocusData<'a> {
    /// The drawing data of a gain locus.
    fn gain_locus(
        id: &'static str,
        title: &str,
        parameter: &'static str,
        l: &'a crate::core::lti::rlocus::RootLocus,
    ) -> Self {
        LocusData {
            id,
            title: title.into(),
            parameter,
            values: &l.gains,
            branches: &l.branches,
            poles: &l.open_loop_poles,
            zeros: &l.open_loop_zeros,
            current_value: l.current_gain,
            current: &l.current_poles,
            mirror_zeros: false,
            log_parameter: false,
        }
    }
}

/// The four loci of a computed design.
pub fn loci(s: &Studio) -> [LocusData<'_>; 4] {
    let c = &s.classical;
    let mf = &s.model_following;
    [
        LocusData::gain_locus(
            LOCUS_IDS[0],
            "Locus vs k22 (Fig. 4), q′ → δC loop",
            "k22",
            &c.locus_k22,
        ),
        LocusData::gain_locus(
            LOCUS_IDS[1],
            "Locus vs kcf (Fig. 5), crossfeed",
            "kcf",
            &c.locus_kcf,
        ),
        LocusData::gain_locus(
            LOCUS_IDS[2],
            "Locus vs k11 (Fig. 6), q → δE loop",
            "k11",
            &c.locus_k11,
        ),
        LocusData {
            id: LOCUS_IDS[3],
            title: "Locus vs ρ (Fig. 8), model following".into(),
            parameter: "ρ",
            values: &mf.rho_locus.values,
            branches: &mf.rho_locus.branches,
            poles: &s.plant.poles,
            zeros: &s.plant.zeros_followed,
            current_value: mf.rho_locus.current_value,
            current: &mf.rho_locus.current_poles,
            mirror_zeros: true,
            log_parameter: true,
        },
    ]
}

impl LocusData<'_> {
    /// The zeros as drawn: the stable mirror images for the ρ locus.
    pub fn drawn_zeros(&self) -> Vec<C64> {
        self.zeros
            .iter()
            .filter(|z| z.re.is_finite() && z.im.is_finite())
            .map(|z| {
                if self.mirror_zeros {
                    C64::new(-z.re.abs(), z.im)
                } else {
                    *z
                }
            })
            .collect()
    }
}

/// How far (a multiple of the open-loop poles' and zeros' largest modulus) a current
/// closed-loop pole may lie and still be fitted; farther ones (the command pole at −100 of
/// the model-following loop) are named as off view instead of shrinking the picture.
pub const FIT_REACH: f64 = 3.0;

/// The fitted view of a locus: `(re_min, re_max, im_max)` of the box holding the open-loop
/// poles, the drawn zeros, the current closed-loop poles within [`FIT_REACH`] and the
/// origin, padded by 12 % of its size (at least 0.5); the imaginary axis is symmetric.
pub fn fit_bounds(l: &LocusData<'_>) -> (f64, f64, f64) {
    let reach = fit_reach(l);
    let mut lo = 0.0f64;
    let mut hi = 0.0f64;
    let mut im = 0.0f64;
    for p in l
        .poles
        .iter()
        .copied()
        .chain(l.drawn_zeros())
        .chain(l.current.iter().copied().filter(|p| p.norm() <= reach))
        .filter(|p| p.re.is_finite() && p.im.is_finite())
    {
        lo = lo.min(p.re);
        hi = hi.max(p.re);
        im = im.max(p.im.abs());
    }
    let size = (hi - lo).max(2.0 * im).max(1.0);
    let pad = (0.12 * size).max(0.5);
    (lo - pad, hi + pad, im + pad)
}

/// The modulus up to which current closed-loop poles are fitted.
fn fit_reach(l: &LocusData<'_>) -> f64 {
    let r = l
        .poles
        .iter()
        .copied()
        .chain(l.drawn_zeros())
        .filter(|p| p.re.is_finite() && p.im.is_finite())
        .map(|p| p.norm())
        .fold(0.0f64, f64::max);
    FIT_REACH * r.max(1.0)
}

/// The current closed-loop poles left out of the fit ([`FIT_REACH`]).
pub fn off_view(l: &LocusData<'_>) -> Vec<C64> {
    let reach = fit_reach(l);
    l.current
        .iter()
        .copied()
        .filter(|p| p.re.is_finite() && p.im.is_finite() && p.norm() > reach)
        .collect()
}

/// `fit_bounds` widened in x or y so that one unit spans the same length on both axes of
/// a `frame_w × frame_h` frame (points): `(x0, x1, y0, y1)`.
pub fn fit_equal_scale(l: &LocusData<'_>, frame_w: f32, frame_h: f32) -> (f64, f64, f64, f64) {
    let (x0, x1, ym) = fit_bounds(l);
    let aspect = f64::from(frame_w.max(1.0)) / f64::from(frame_h.max(1.0));
    let (w, h) = (x1 - x0, 2.0 * ym);
    if w / h < aspect {
        // Widen mostly to the left: the left half-plane is where the loci go.
        let extra = h * aspect - w;
        (x0 - 0.85 * extra, x1 + 0.15 * extra, -ym, ym)
    } else {
        let half = w / aspect / 2.0;
        (x0, x1, -half, half)
    }
}

/// The id of the "fit" request of a plot (set by the Fit button, read by the plot).
fn fit_id(id: &str) -> egui::Id {
    egui::Id::unique(("rlocus-fit", id))
}

/// Ids of the four loci's plots (as [`loci`] names them).
pub const LOCUS_IDS: [&str; 4] = ["rlocus_k22", "rlocus_kcf", "rlocus_k11", "rlocus_rho"];

/// Asks every locus to fit its view on the next frame (the F shortcut; each plot's Fit
/// button does it for one).
pub fn request_fit_all(ctx: &egui::Context) {
    ctx.data_mut(|d| {
        for id in LOCUS_IDS {
            d.insert_temp(fit_id(id), true);
        }
    });
}

/// Draws the four loci in a 2 × 2 grid under one shared legend of the series, each with its
/// title, Fit button and current value; with a maximised locus ([`ViewStyle::focus`]) that
/// one alone, filling the area.
pub fn rlocus_ui(ui: &mut egui::Ui, s: &Studio, style: &ViewStyle) {
    let all = loci(s);
    legend_ui(ui, &shared_legend(style));
    ui.add_space(0.3 * ui.text_style_height(&egui::TextStyle::Body));
    if let Some(i) = super::focused(style, ViewKind::RootLoci) {
        if let Some(l) = all.get(i) {
            let (w, h) = cell_size(ui, 1, 1);
            ui.vertical(|ui| locus_cell(ui, l, i, w, h, style));
            return;
        }
    }
    let (w, h) = cell_size(ui, 2, 2);
    let mut it = all.iter().enumerate();
    for _ in 0..2 {
        ui.horizontal_top(|ui| {
            for _ in 0..2 {
                if let Some((i, l)) = it.next() {
                    ui.allocate_ui(egui::vec2(w, h), |ui| {
                        ui.set_width(w);
                        ui.vertical(|ui| locus_cell(ui, l, i, w, h, style));
                    });
                }
            }
        });
    }
}

/// Shorter forms of a locus title, longest first: "Locus vs k22 (Fig. 4), q′ → δC loop",
/// "k22 (Fig. 4), q′ → δC loop", "k22 (Fig. 4)".
fn title_forms(title: &str) -> Vec<&str> {
    let mut out = vec![title];
    let short = title.strip_prefix("Locus vs ").unwrap_or(title);
    out.push(short);
    if let Some((head, _)) = short.split_once(", ") {
        out.push(head);
    }
    out.dedup();
    out
}

/// The locus title (strong text) on one line: the longest of [`title_forms`] that fits the
/// row ([`super::fitted_label`]); a narrow cell keeps its plot height.
fn title_label(ui: &mut egui::Ui, title: &str) {
    super::fitted_label(ui, &title_forms(title));
}

/// One locus (plot `index` of the view) in a `w × h` cell: its title, then a row with the
/// Maximise and Fit buttons (in the window only) and its current value, then the plot.
pub fn locus_cell(
    ui: &mut egui::Ui,
    l: &LocusData<'_>,
    index: usize,
    w: f32,
    h: f32,
    style: &ViewStyle,
) {
    let top = ui.cursor().min.y;
    title_label(ui, &l.title);
    legend_row(ui, &legend_entries(l, style), |ui| {
        super::maximise_button(ui, PlotId::new(ViewKind::RootLoci, index), style);
        if style.controls
            && ui
                .small_button("Fit")
                .on_hover_text(
                    "fit to the poles, zeros and current closed-loop poles \
                     (double click does the same; drag pans, Ctrl + wheel zooms)",
                )
                .clicked()
        {
            ui.ctx().data_mut(|d| d.insert_temp(fit_id(l.id), true));
        }
    });
    ui.add_space(0.4 * ui.text_style_height(&egui::TextStyle::Body));
    let used = ui.cursor().min.y - top;
    let frame = locus_plot(ui, l, w, (h - used).max(60.0), style);
    super::report_plot(
        ui.ctx(),
        PlotId::new(ViewKind::RootLoci, index),
        l.id,
        frame,
    );
}

/// The legend of the series every locus plot has, drawn once above the four: each with its
/// own marker or line.
pub fn shared_legend(style: &ViewStyle) -> Vec<Entry> {
    vec![
        Entry::new(
            Swatch::Line {
                color: style.classical_color(),
                width: style.line_width,
                dash: Dash::Solid,
            },
            "branches",
        ),
        Entry::new(Swatch::Cross(style.open_loop_color()), "open-loop poles"),
        Entry::new(
            Swatch::Circle(style.open_loop_color()),
            "zeros (for ρ mirrored: the branch ends)",
        ),
        Entry::new(
            Swatch::Square(style.mf_color()),
            "closed-loop poles at the current value",
        ),
    ]
    .into_iter()
    .chain(super::requirements::legend_entry(style))
    .collect()
}

/// The per-locus legend line: the current value (its closed-loop poles' marker). Its text
/// is all the row holds, so the row's height (and the plot below it) does not change while a
/// pole is dragged and the value's text grows; the poles off view are named inside the plot
/// ([`off_view_note`]).
pub fn legend_entries(l: &LocusData<'_>, style: &ViewStyle) -> Vec<Entry> {
    vec![Entry::new(
        Swatch::Square(style.mf_color()),
        format!("{} = {}", l.parameter, num(l.current_value)),
    )]
}

/// The note on the current closed-loop poles left out of the fit ([`off_view`]), e.g.
/// `off view: −100` (upper half-plane ones; `None` when all are in view).
pub fn off_view_note(l: &LocusData<'_>) -> Option<String> {
    let list: Vec<String> = off_view(l)
        .iter()
        .filter(|p| p.im >= 0.0)
        .map(|p| complex(p.re, p.im))
        .collect();
    (!list.is_empty()).then(|| format!("off view: {}", list.join(", ")))
}

/// Round ωn circle radii for a view reaching `r_max` from the origin: 1, 2, 5 × 10^k steps,
/// at most six circles.
pub fn wn_circles(r_max: f64) -> Vec<f64> {
    if !(r_max.is_finite() && r_max > 0.0) {
        return Vec::new();
    }
    let raw = r_max / 5.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    (1..=6)
        .map(|k| k as f64 * step)
        .filter(|r| *r <= r_max)
        .collect()
}

/// ζ of the guide rays.
const ZETAS: [f64; 5] = [0.1, 0.2, 0.4, 0.6, 0.8];

/// ζ and ωn of a pole.
fn zeta_wn(p: C64) -> (f64, f64) {
    let wn = p.norm();
    if wn > 0.0 {
        (-p.re / wn, wn)
    } else {
        (1.0, 0.0)
    }
}

/// The parameter value of the branch point nearest to `at`.
fn nearest_value(l: &LocusData<'_>, at: C64) -> Option<(f64, C64)> {
    let mut best: Option<(f64, f64, C64)> = None;
    for b in l.branches {
        for (k, p) in b.iter().enumerate() {
            if !(p.re.is_finite() && p.im.is_finite()) {
                continue;
            }
            let d = (p - at).norm();
            if best.is_none_or(|(bd, _, _)| d < bd) {
                if let Some(v) = l.values.get(k) {
                    best = Some((d, *v, *p));
                }
            }
        }
    }
    best.map(|(_, v, p)| (v, p))
}

/// The point of the branches nearest to `at` and the parameter value there: each segment
/// between two consecutive finite branch points is a candidate, `at` is projected onto it
/// and the value interpolated between its ends (geometrically when `l.log_parameter`).
/// `None` for a locus without segments or points.
pub fn snap_to_branch(l: &LocusData<'_>, at: C64) -> Option<(f64, C64)> {
    let finite = |p: &C64| p.re.is_finite() && p.im.is_finite();
    let interp = |a: f64, b: f64, t: f64| {
        if l.log_parameter && a > 0.0 && b > 0.0 {
            (a.ln() + t * (b.ln() - a.ln())).exp()
        } else {
            a + t * (b - a)
        }
    };
    let mut best: Option<(f64, f64, C64)> = None;
    let mut consider = |d: f64, v: f64, p: C64| {
        if v.is_finite() && best.is_none_or(|(bd, _, _)| d < bd) {
            best = Some((d, v, p));
        }
    };
    for b in l.branches {
        for (k, p) in b.iter().enumerate() {
            let Some(&v) = l.values.get(k) else {
                break;
            };
            if !finite(p) {
                continue;
            }
            consider((p - at).norm(), v, *p);
            let (Some(q), Some(&w)) = (b.get(k + 1), l.values.get(k + 1)) else {
                continue;
            };
            if !finite(q) {
                continue;
            }
            let d = q - p;
            let len2 = d.norm_sqr();
            if len2 > 0.0 {
                let t = ((at - p).re * d.re + (at - p).im * d.im) / len2;
                if t > 0.0 && t < 1.0 {
                    let on = p + d * t;
                    consider((on - at).norm(), interp(v, w, t), on);
                }
            }
        }
    }
    best.map(|(_, v, p)| (v, p))
}

/// A closed-loop pole dragged along its branch: which locus ([`LOCUS_IDS`]) and the
/// parameter value of the point under the pointer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoleDrag {
    /// The locus's plot id ([`LOCUS_IDS`]: k22, kcf, k11, ρ).
    pub locus: &'static str,
    /// The parameter value (k22, kcf, k11 or ρ).
    pub value: f64,
}

/// How close (points) a press must be to a closed-loop pole marker to grab it.
pub const GRAB_RADIUS_PT: f32 = 10.0;

/// Where a locus's markers and transform were drawn in the last frame (for grabbing and tests).
#[derive(Clone)]
struct Drawn {
    markers: Vec<egui::Pos2>,
    transform: egui_plot::PlotTransform,
}

fn drawn_id(id: &str) -> egui::Id {
    egui::Id::unique(("rlocus-drawn", id))
}

fn dragging_id(id: &str) -> egui::Id {
    egui::Id::unique(("rlocus-pole-drag", id))
}

fn request_id() -> egui::Id {
    egui::Id::unique("rlocus-pole-drag-request")
}

/// The pole drag of this frame, if any (the app applies it to the design inputs).
pub fn take_pole_drag(ctx: &egui::Context) -> Option<PoleDrag> {
    ctx.data_mut(|d| {
        let r = d.get_temp::<PoleDrag>(request_id());
        d.remove::<PoleDrag>(request_id());
        r
    })
}

/// Screen positions (points) of the closed-loop pole markers of locus `id` as last drawn.
pub fn drawn_markers(ctx: &egui::Context, id: &str) -> Vec<egui::Pos2> {
    ctx.data(|d| d.get_temp::<Drawn>(drawn_id(id)))
        .map(|d| d.markers)
        .unwrap_or_default()
}

/// The data area (screen rectangle, points) of locus `id` as last drawn.
pub fn drawn_frame(ctx: &egui::Context, id: &str) -> Option<egui::Rect> {
    ctx.data(|d| d.get_temp::<Drawn>(drawn_id(id)))
        .map(|d| *d.transform.frame())
}

/// The screen position (points) of `s` on locus `id` as last drawn; `None` before it was.
pub fn screen_position(ctx: &egui::Context, id: &str, s: C64) -> Option<egui::Pos2> {
    ctx.data(|d| d.get_temp::<Drawn>(drawn_id(id)))
        .map(|d| d.transform.position_from_point(&PlotPoint::new(s.re, s.im)))
}

/// Starts, continues or ends a pole drag on locus `id` from this frame's pointer: (a drag is
/// on — the plot then does not pan —, it started this frame).
fn pole_drag_state(ui: &egui::Ui, id: &str) -> (bool, bool) {
    let key = dragging_id(id);
    let (pressed, down, origin, hover) = ui.input(|i| {
        (
            i.pointer.primary_pressed(),
            i.pointer.primary_down(),
            i.pointer.press_origin(),
            i.pointer.hover_pos(),
        )
    });
    let markers = drawn_markers(ui.ctx(), id);
    let near = |p: egui::Pos2| markers.iter().any(|m| m.distance(p) <= GRAB_RADIUS_PT);
    let was = ui.ctx().data(|d| d.get_temp::<bool>(key)).unwrap_or(false);
    let mut on = was;
    if pressed {
        on = origin.is_some_and(near);
    } else if !down {
        on = false;
    }
    ui.ctx().data_mut(|d| d.insert_temp(key, on));
    if on {
        ui.ctx().set_cursor_icon(egui::CursorIcon::Grabbing);
    } else if hover.is_some_and(near) {
        ui.ctx().set_cursor_icon(egui::CursorIcon::Grab);
    }
    (on, on && !was)
}

/// One locus plot; returns its frame (screen rectangle of the data area).
pub fn locus_plot(
    ui: &mut egui::Ui,
    l: &LocusData<'_>,
    width: f32,
    height: f32,
    style: &ViewStyle,
) -> egui::Rect {
    let guide = style.guide_color();
    let label_color = style.guide_label_color();
    let lw = style.line_width;
    let branch_color = style.classical_color();
    let marker_color = style.mf_color();
    let param = l.parameter;
    // The frame is the plot less its axes (about 3.5 text heights left, 2.8 below).
    let th = ui.text_style_height(&egui::TextStyle::Body);
    let (x0, x1, y0, y1) = fit_equal_scale(l, width - 3.5 * th, height - 2.8 * th);
    let fit = ui
        .ctx()
        .data_mut(|d| d.remove_temp::<bool>(fit_id(l.id)))
        .unwrap_or(false);
    // Pole dragging only in the window (exports draw without controls).
    let (dragging, drag_started) = if style.controls {
        pole_drag_state(ui, l.id)
    } else {
        (false, false)
    };
    let pointer = ui.input(|i| i.pointer.interact_pos());
    let y_floor_px = super::tick_px(ui, 1.15).max(20.0);
    // egui_plot widens an axis to its tick labels a frame late (from the last frame's width):
    // start wide enough for labels like "−2.5" beside the rotated title, so a window that gets
    // no further frame does not keep them on the title.
    let y_axis_px =
        super::body_text_width(ui, "−0.25") + 1.4 * ui.text_style_height(&egui::TextStyle::Body);
    let mut plot = Plot::new(l.id)
        .allow_drag(!dragging)
        .width(width)
        .height(height)
        .data_aspect(1.0)
        .default_x_bounds(x0, x1)
        .default_y_bounds(y0, y1)
        .allow_scroll(false)
        .allow_boxed_zoom(false)
        .x_axis_label("Re s (1/s)")
        .x_grid_spacer(super::x_grid(ui))
        // The Im axis of an equal-scale locus is often short (a wide, low cell in Presentation
        // mode): its ticks may come as close as one text row and a bit, still fully opaque,
        // before it would keep a single label.
        .y_grid_spacer(super::round_grid_floor(
            super::tick_px(ui, 2.2),
            y_floor_px,
            false,
        ))
        .custom_y_axes(vec![egui_plot::AxisHints::new_y()
            .label("Im s (rad/s)")
            .min_thickness(y_axis_px)
            .formatter(super::y_ticks)
            .label_spacing(egui::Rangef::new(y_floor_px - 2.0, y_floor_px))])
        .x_axis_formatter(super::x_ticks)
        .label_formatter(move |pos| {
            let (p, near) = match pos {
                egui_plot::HoverPosition::NearDataPoint { position, .. } => {
                    (C64::new(position.x, position.y), true)
                }
                egui_plot::HoverPosition::Elsewhere { position } => {
                    (C64::new(position.x, position.y), false)
                }
            };
            let (z, wn) = zeta_wn(p);
            let mut text = format!(
                "s = {}\nζ = {}, ωn = {} rad/s",
                complex(p.re, p.im),
                num(z),
                num(wn)
            );
            if near {
                if let Some((v, _)) = nearest_value(l, p) {
                    text += &format!("\n{param} = {}", num(v));
                }
            }
            Some(text)
        });
    if fit {
        plot = plot.reset();
    }
    let font_h = ui.text_style_height(&egui::TextStyle::Body);
    let background = ui.visuals().extreme_bg_color;
    plot = plot.show_background(super::requirements::plot_background(style));
    let shown = plot.show(ui, |pu| {
        super::requirements::requirement_bands_ui(
            pu,
            style,
            background,
            egui::Id::unique(("rlocus-shading", l.id)),
        );
        let b = pu.plot_bounds();
        let (bx0, bx1) = (b.min()[0], b.max()[0]);
        let (by0, by1) = (b.min()[1], b.max()[1]);
        // The farthest corner of the view from the origin: rays and circles reach it.
        let r_max = [bx0, bx1]
            .iter()
            .flat_map(|x| [by0, by1].map(|y| (x * x + y * y).sqrt()))
            .fold(0.0f64, f64::max);
        // ζ rays, labelled where they leave the view at the top; a label that would
        // overlap its neighbour (in screen space) or leave the view is dropped.
        let mut last_label: Option<f32> = None;
        for zeta in ZETAS {
            let s = (1.0 - zeta * zeta).sqrt();
            for sign in [1.0, -1.0] {
                pu.line(
                    Line::new("", vec![[0.0, 0.0], [-zeta * r_max, sign * s * r_max]])
                        .color(guide)
                        .width(0.7)
                        .style(LineStyle::dashed_dense())
                        .allow_hover(false),
                );
            }
            // Just below the top of the frame (half a text height and a margin).
            let frame = *pu.transform().frame();
            let y = pu
                .plot_from_screen(egui::pos2(
                    frame.center().x,
                    frame.top() + 0.7 * font_h + 2.0,
                ))
                .y;
            if y <= 0.0 || y < by0 {
                continue;
            }
            let x = -zeta / s * y;
            if x < bx0 + 0.1 * (bx1 - bx0) {
                continue;
            }
            let sx = pu.screen_from_plot(PlotPoint::new(x, y)).x;
            let label = format!("ζ = {zeta}");
            let half = 0.32 * font_h * label.chars().count() as f32;
            if last_label.is_some_and(|lx| (lx - sx).abs() < 2.0 * half + 6.0)
                || sx - half < frame.left() + 2.0
                || sx + half > frame.right() - 2.0
            {
                continue;
            }
            last_label = Some(sx);
            pu.text(Text::new("", PlotPoint::new(x, y), label).color(label_color));
        }
        for wn in wn_circles(r_max) {
            let pts: Vec<[f64; 2]> = (0..=96)
                .map(|i| {
                    let t = std::f64::consts::FRAC_PI_2 + std::f64::consts::PI * i as f64 / 96.0;
                    [wn * t.cos(), wn * t.sin()]
                })
                .collect();
            pu.line(
                Line::new("", pts)
                    .color(guide)
                    .width(0.7)
                    .style(LineStyle::dashed_dense())
                    .allow_hover(false),
            );
        }
        // Branches, split where they go to infinity, decimated to a third of a point on
        // screen (a 96-state model's loci hold ≈ 800 000 points).
        let frame = *pu.transform().frame();
        let transform = *pu.transform();
        let to_screen = |p: [f64; 2]| transform.position_from_point(&PlotPoint::new(p[0], p[1]));
        for b in l.branches {
            let mut seg: Vec<[f64; 2]> = Vec::new();
            for p in b
                .iter()
                .chain(std::iter::once(&C64::new(f64::NAN, f64::NAN)))
            {
                if p.re.is_finite() && p.im.is_finite() {
                    seg.push([p.re, p.im]);
                } else if !seg.is_empty() {
                    let drawn = super::screen_decimated(&seg, to_screen, frame, 0.33);
                    seg.clear();
                    pu.line(Line::new("branches", drawn).color(branch_color).width(lw));
                }
            }
        }
        let pts = |v: &[C64]| -> Vec<[f64; 2]> {
            v.iter()
                .filter(|p| p.re.is_finite() && p.im.is_finite())
                .map(|p| [p.re, p.im])
                .collect()
        };
        pu.points(
            Points::new("open-loop poles", pts(l.poles))
                .shape(MarkerShape::Cross)
                .radius(style.marker_radius + 1.0)
                .color(style.open_loop_color()),
        );
        pu.points(
            Points::new("zeros", pts(&l.drawn_zeros()))
                .shape(MarkerShape::Circle)
                .filled(false)
                .radius(style.marker_radius + 1.0)
                .color(style.open_loop_color()),
        );
        pu.points(
            Points::new(
                format!("closed loop, {param} = {}", num(l.current_value)),
                pts(l.current),
            )
            .shape(MarkerShape::Square)
            .filled(true)
            .radius(style.marker_radius)
            .color(marker_color),
        );
        if let Some(note) = off_view_note(l) {
            // Bottom left inside the frame, where a locus rarely goes.
            let at = pu.plot_from_screen(frame.left_bottom() + egui::vec2(4.0, -4.0));
            pu.text(
                Text::new("", at, note)
                    .anchor(egui::Align2::LEFT_BOTTOM)
                    .color(marker_color),
            );
        }
        if drag_started {
            // The view stays put from here on (the fit would follow the moving poles and pull
            // the pole away from under the pointer); Fit or a double click refits.
            pu.set_plot_bounds(pu.plot_bounds());
        }
        if dragging {
            if let Some((v, p)) = pointer
                .map(|s| pu.plot_from_screen(s))
                .and_then(|at| snap_to_branch(l, C64::new(at.x, at.y)))
            {
                pu.points(
                    Points::new("", vec![[p.re, p.im]])
                        .shape(MarkerShape::Circle)
                        .filled(false)
                        .radius(style.marker_radius + 4.0)
                        .color(marker_color)
                        .allow_hover(false),
                );
                let sp = pu.screen_from_plot(PlotPoint::new(p.re, p.im));
                let label_at = pu.plot_from_screen(sp + egui::vec2(12.0, -14.0));
                pu.text(
                    Text::new("", label_at, format!("{param} = {}", num(v)))
                        .anchor(egui::Align2::LEFT_BOTTOM)
                        .color(marker_color),
                );
                let locus = l.id;
                pu.ctx().data_mut(|d| {
                    d.insert_temp(request_id(), PoleDrag { locus, value: v });
                });
            }
        }
        let transform = *pu.transform();
        let markers = l
            .current
            .iter()
            .filter(|p| p.re.is_finite() && p.im.is_finite())
            .map(|p| transform.position_from_point(&PlotPoint::new(p.re, p.im)))
            .filter(|p| frame.contains(*p))
            .collect();
        pu.ctx()
            .data_mut(|d| d.insert_temp(drawn_id(l.id), Drawn { markers, transform }));
    });
    if !super::requirements::plot_background(style) {
        // The frame egui_plot draws with its background.
        ui.painter().rect_stroke(
            shown.response.rect,
            2,
            ui.visuals().widgets.noninteractive.bg_stroke,
            egui::StrokeKind::Inside,
        );
    }
    shown.response.rect
}

/// CSV: `locus,value,branch,re,im` for every branch point, then the current poles.
pub fn rlocus_csv(s: &Studio) -> String {
    let mut o = String::from("locus,parameter_value,branch,re_1_per_s,im_rad_per_s\n");
    for l in loci(s) {
        for (bi, b) in l.branches.iter().enumerate() {
            for (k, p) in b.iter().enumerate() {
                let v = l.values.get(k).copied().unwrap_or(f64::NAN);
                o += &format!(
                    "{},{},{},{},{}\n",
                    l.parameter,
                    csv_num(v),
                    bi,
                    csv_num(p.re),
                    csv_num(p.im)
                );
            }
        }
        for p in l.current {
            o += &format!(
                "{},{},current,{},{}\n",
                l.parameter,
                csv_num(l.current_value),
                csv_num(p.re),
                csv_num(p.im)
            );
        }
    }
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn locus_titles_shorten_to_the_parameter_and_figure() {
        assert_eq!(
            title_forms("Locus vs k22 (Fig. 4), q′ → δC loop"),
            [
                "Locus vs k22 (Fig. 4), q′ → δC loop",
                "k22 (Fig. 4), q′ → δC loop",
                "k22 (Fig. 4)"
            ]
        );
        assert_eq!(title_forms("Other"), ["Other"]);
    }

    fn locus<'a>(
        values: &'a [f64],
        branches: &'a [Vec<C64>],
        log_parameter: bool,
    ) -> LocusData<'a> {
        LocusData {
            id: LOCUS_IDS[0],
            title: String::new(),
            parameter: "k",
            values,
            branches,
            poles: &[],
            zeros: &[],
            current_value: values[0],
            current: &[],
            mirror_zeros: false,
            log_parameter,
        }
    }

    /// A branch along the real axis from −1 (value 0) to −3 (value 2) and a second one up
    /// the imaginary direction at Re = −10: the snap projects onto the nearest segment and
    /// interpolates the value; geometric interpolation for a log parameter; gaps (NaN, a
    /// branch at infinity) are not bridged.
    #[test]
    fn snap_projects_onto_the_nearest_segment() {
        let values = [0.0, 1.0, 2.0];
        let branches = vec![
            vec![
                C64::new(-1.0, 0.0),
                C64::new(-2.0, 0.0),
                C64::new(-3.0, 0.0),
            ],
            vec![
                C64::new(-10.0, 0.0),
                C64::new(-10.0, 1.0),
                C64::new(-10.0, 2.0),
            ],
        ];
        let l = locus(&values, &branches, false);
        let (v, p) = snap_to_branch(&l, C64::new(-1.5, 0.3)).expect("snap");
        assert!((v - 0.5).abs() < 1e-12, "{v}");
        assert!((p - C64::new(-1.5, 0.0)).norm() < 1e-12);
        let (v, p) = snap_to_branch(&l, C64::new(-9.0, 1.25)).expect("snap");
        assert!((v - 1.25).abs() < 1e-12, "{v}");
        assert!((p - C64::new(-10.0, 1.25)).norm() < 1e-12);
        // Beyond the ends: the end point and its value.
        let (v, _) = snap_to_branch(&l, C64::new(-5.0, 0.0)).expect("snap");
        assert_eq!(v, 2.0);

        let rho = [1e-2, 1.0, 1e2];
        let lg = locus(&rho, &branches, true);
        let (v, _) = snap_to_branch(&lg, C64::new(-1.5, 0.0)).expect("snap");
        assert!(
            (v - 0.1).abs() < 1e-12,
            "geometric midpoint of 1e-2 and 1: {v}"
        );

        let gap = vec![vec![
            C64::new(-1.0, 0.0),
            C64::new(f64::NAN, f64::NAN),
            C64::new(-3.0, 0.0),
        ]];
        let lgap = locus(&values, &gap, false);
        let (v, _) = snap_to_branch(&lgap, C64::new(-1.9, 0.0)).expect("snap");
        assert_eq!(v, 0.0, "no segment across the gap: the nearer end");
        assert!(snap_to_branch(&locus(&values, &[], false), C64::new(0.0, 0.0)).is_none());
    }
}
