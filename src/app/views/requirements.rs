//! The design requirements in the views ([`crate::core::design::requirements`]): the regions of
//! the s-plane a requirement rules out, shaded under each root locus (ζ < ζ_min: the wedge
//! about the imaginary axis beyond the ζ_min rays, and the right half-plane; ωn < ωn_min:
//! inside that circle; ωn > ωn_max: outside it; Re s > −4/T_s: right of the settling line),
//! the τ requirement on the Robustness plots (the phase-loss envelope at τ_min, shaded below:
//! σ_min must stay above it for τ_max ≥ τ_min), and the design panel's "Requirements" section:
//! the editable targets and a live pass/FAIL list per design.
//!
//! The shaded regions are [`band_pieces`]: each an area between a lower and an upper curve
//! over x (drawn as one [`egui_plot::FilledArea`] mesh, no seams), in the translucent
//! [`ViewStyle::requirement_fill_color`]; overlapping regions (a pole failing two requirements)
//! shade darker.

use egui_plot::{FilledArea, Line, LineStyle, PlotImage, PlotPoint, PlotUi};

use super::legend::{Dash, Entry, Swatch};
use crate::app::format::{field_text, num, parse_field};
use crate::app::state::{AppState, ViewStyle};
use crate::core::design::requirements::{
    check_design, evaluate, DelayBound, RequirementField, RequirementReport, Requirements,
};
use crate::core::lti::robustness::{phase_loss_envelope, Robustness};

/// One shaded region: `x`, and the lower and upper `y` at each `x`.
#[derive(Clone, Debug, PartialEq)]
pub struct BandPiece {
    /// Abscissae (ascending; a repeated one makes a vertical edge).
    pub x: Vec<f64>,
    /// Lower boundary at each x.
    pub lo: Vec<f64>,
    /// Upper boundary at each x.
    pub hi: Vec<f64>,
}

impl BandPiece {
    fn from_fn(x: Vec<f64>, lo: impl Fn(f64) -> f64, hi: impl Fn(f64) -> f64) -> Self {
        BandPiece {
            lo: x.iter().map(|&v| lo(v)).collect(),
            hi: x.iter().map(|&v| hi(v)).collect(),
            x,
        }
    }

    /// Whether `(x, y)` lies inside (between the boundaries, linearly interpolated).
    pub fn contains(&self, x: f64, y: f64) -> bool {
        self.x.windows(2).enumerate().any(|(i, w)| {
            if !(w[0] <= x && x <= w[1]) || w[1] <= w[0] {
                return false;
            }
            let t = (x - w[0]) / (w[1] - w[0]);
            let lo = self.lo[i] + t * (self.lo[i + 1] - self.lo[i]);
            let hi = self.hi[i] + t * (self.hi[i + 1] - self.hi[i]);
            lo < y && y < hi
        })
    }
}

/// `n` + 1 points from `a` to `b`.
fn samples(a: f64, b: f64, n: usize) -> Vec<f64> {
    (0..=n).map(|i| a + (b - a) * i as f64 / n as f64).collect()
}

/// The regions `req` rules out within the square |Re s|, |Im s| ≤ `r` (the view's reach):
/// see the module docs. Curved edges have 96 segments.
pub fn band_pieces(req: &Requirements, r: f64) -> Vec<BandPiece> {
    let mut out = Vec::new();
    if !(r.is_finite() && r > 0.0) || req.validate().is_err() {
        return out;
    }
    const N: usize = 96;
    if let Some(z) = req.zeta_min {
        if z > 0.0 {
            // ζ < z above the ray y = −x·√(1 − z²)/z (x < 0), and everywhere for x ≥ 0.
            let k = (1.0 - z * z).max(0.0).sqrt() / z;
            let x_clamp = if k > 0.0 { (-r / k).max(-r) } else { -r };
            let mut x = samples(x_clamp, 0.0, N);
            x.extend(samples(0.0, r, 1).into_iter().skip(1));
            let f = move |x: f64| if x >= 0.0 { 0.0 } else { (-x * k).min(r) };
            out.push(BandPiece::from_fn(x.clone(), f, |_| r));
            out.push(BandPiece::from_fn(x, |_| -r, move |x| -f(x)));
        } else {
            // ζ < 0: the right half-plane.
            out.push(BandPiece::from_fn(samples(0.0, r, 1), |_| -r, |_| r));
        }
    }
    if let Some(w) = req.wn_min_rad_s.filter(|w| *w > 0.0) {
        // A circle beyond the square still rules out the square's corners inside it.
        let arc = move |x: f64| (w * w - x * x).max(0.0).sqrt().min(r);
        let xr = w.min(r);
        out.push(BandPiece::from_fn(
            samples(-xr, xr, N),
            move |x| -arc(x),
            arc,
        ));
    }
    if let Some(w) = req
        .wn_max_rad_s
        .filter(|w| *w < r * std::f64::consts::SQRT_2)
    {
        let arc = move |x: f64| (w * w - x * x).max(0.0).sqrt().min(r);
        let mut x = Vec::new();
        if w < r {
            x.push(-r);
        }
        x.extend(samples(-w.min(r), w.min(r), N));
        if w < r {
            x.push(r);
        }
        out.push(BandPiece::from_fn(x.clone(), arc, |_| r));
        out.push(BandPiece::from_fn(x, |_| -r, move |x| -arc(x)));
    }
    if let Some(re_max) = req.settling_re_max().filter(|x| *x < r) {
        let a = re_max.max(-r);
        out.push(BandPiece::from_fn(samples(a, r, 1), |_| -r, |_| r));
    }
    out
}

/// Whether any requirement on the closed-loop poles is on (then the root loci are shaded).
pub fn any_pole_requirement(req: &Requirements) -> bool {
    req.zeta_min.is_some()
        || req.wn_min_rad_s.is_some()
        || req.wn_max_rad_s.is_some()
        || req.settling_s.is_some()
}

/// How many pole requirements a pole at `s = x + jy` fails (the same regions as
/// [`band_pieces`], without their sampled arcs): ζ < ζ_min (for ζ_min ≤ 0 the right
/// half-plane), ωn < ωn_min, ωn > ωn_max, Re s > −4/T_s.
pub fn failed_count(req: &Requirements, x: f64, y: f64) -> u8 {
    let wn = x.hypot(y);
    let mut n = 0;
    if let Some(z) = req.zeta_min {
        let fails = if z > 0.0 {
            // ζ = −x/ωn < z, without dividing at the origin.
            x >= 0.0 || -x < z * wn
        } else {
            x >= 0.0
        };
        n += u8::from(fails);
    }
    n += u8::from(req.wn_min_rad_s.is_some_and(|w| w > 0.0 && wn < w));
    n += u8::from(req.wn_max_rad_s.is_some_and(|w| wn > w));
    n += u8::from(req.settling_re_max().is_some_and(|a| x > a));
    n
}

/// The requirement shading of a plot showing `x0..x1` × `y0..y1` (plot units) as a
/// `width` × `height` image (row 0 at `y1`): each texel the average of 2 × 2 samples of
/// `background` with `fill` composited over it once per failed requirement
/// ([`failed_count`]; premultiplied, as egui blends), so overlapping regions shade darker
/// exactly as the vector regions do, and the edges are anti-aliased.
///
/// Each row of samples is cut at the x where a requirement's boundary crosses it
/// ([`row_crossings`]); between two cuts the count cannot change, so [`failed_count`] is
/// evaluated only within two samples of a cut (and once per stretch between cuts): the same
/// image as evaluating every sample (tested), at a small fraction of the cost. The image is
/// redrawn whenever the plot's view moves, e.g. each frame of a slider drag that moves the
/// other loci's fit (issue #13 point 6: ≈ 10 ms of a 1400×860 frame before).
pub fn shading_image(
    req: &Requirements,
    (x0, x1, y0, y1): (f64, f64, f64, f64),
    [width, height]: [usize; 2],
    fill: egui::Color32,
    background: egui::Color32,
) -> egui::ColorImage {
    let levels = composite_levels(fill, background);
    // The texel for each count of its four samples (at (¼, ¼), (¾, ¼), (¼, ¾), (¾, ¾) of
    // the texel), summed in that order.
    let texel = |counts: [u8; 4]| {
        let mut sum = [0.0f32; 4];
        for n in counts {
            let c = levels[usize::from(n)];
            for k in 0..4 {
                sum[k] += c[k];
            }
        }
        let [r, g, b, a] = sum.map(|v| (v / 4.0).round().clamp(0.0, 255.0) as u8);
        egui::Color32::from_rgba_premultiplied(r, g, b, a)
    };
    let mut table = [egui::Color32::TRANSPARENT; 625];
    for (k, t) in table.iter_mut().enumerate() {
        let d = |p: u32| (k / 5usize.pow(p) % 5) as u8;
        *t = texel([d(3), d(2), d(1), d(0)]);
    }
    let (dx, dy) = ((x1 - x0) / width as f64, (y1 - y0) / height as f64);
    let mut rows = [vec![0u8; 2 * width], vec![0u8; 2 * width]];
    let mut near = vec![false; 2 * width];
    let mut pixels = Vec::with_capacity(width * height);
    for j in 0..height {
        for (row, sj) in rows.iter_mut().zip([0.25, 0.75]) {
            sample_row(req, x0, dx, y1 - (j as f64 + sj) * dy, row, &mut near);
        }
        let [a, b] = &rows;
        pixels.extend((0..width).map(|i| {
            let k = ((usize::from(a[2 * i]) * 5 + usize::from(a[2 * i + 1])) * 5
                + usize::from(b[2 * i]))
                * 5
                + usize::from(b[2 * i + 1]);
            table[k]
        }));
    }
    egui::ColorImage::new([width, height], pixels)
}

/// `background` with `fill` composited over it n times (premultiplied RGBA, 0–255), for
/// n = 0…4 failed requirements.
fn composite_levels(fill: egui::Color32, background: egui::Color32) -> [[f32; 4]; 5] {
    let rgba = |c: egui::Color32| c.to_array().map(f32::from);
    let (f, bg) = (rgba(fill), rgba(background));
    let mut levels = [bg; 5];
    for n in 1..5 {
        levels[n] = std::array::from_fn(|k| f[k] + levels[n - 1][k] * (1.0 - f[3] / 255.0));
    }
    levels
}

/// The x (plot units) where a boundary of `req`'s regions crosses the line Im s = `y`
/// (see [`failed_count`]): the ζ_min ray and the imaginary axis, the ωn circles, the
/// settling line. Between two of them every requirement's verdict is constant.
fn row_crossings(req: &Requirements, y: f64) -> Vec<f64> {
    let mut out = Vec::with_capacity(6);
    if let Some(z) = req.zeta_min {
        out.push(0.0);
        if z > 0.0 && z < 1.0 {
            // −x = z·|s| ⇔ x = −z·|y|/√(1 − z²).
            out.push(-z * y.abs() / (1.0 - z * z).sqrt());
        }
    }
    for w in [req.wn_min_rad_s, req.wn_max_rad_s].into_iter().flatten() {
        if w.abs() > y.abs() {
            let x = (w * w - y * y).sqrt();
            out.extend([-x, x]);
        }
    }
    out.extend(req.settling_re_max());
    out.retain(|x| x.is_finite());
    out
}

/// [`failed_count`] (at most 4) at `x0 + (i/2 + 0.25)·dx`, Im s = `y`, for each sample `i` of
/// `row` (two per texel, at a quarter and three quarters of its width): exactly within two
/// samples of a [`row_crossings`] cut, once per stretch between cuts elsewhere. `near` (as
/// long as `row`) is scratch space, reused across rows.
fn sample_row(req: &Requirements, x0: f64, dx: f64, y: f64, row: &mut [u8], near: &mut [bool]) {
    let x_at =
        |i: usize| x0 + ((i / 2) as f64 + if i.is_multiple_of(2) { 0.25 } else { 0.75 }) * dx;
    let count = |i: usize| failed_count(req, x_at(i), y).min(4);
    let n = row.len();
    // Which samples lie near a cut (evaluated one by one).
    near.fill(false);
    for c in row_crossings(req, y) {
        // The sample index of x = c, in samples of dx/2 from x0 + dx/4.
        let s = 2.0 * (c - x0) / dx - 0.5;
        if !s.is_finite() || s < -3.0 || s > n as f64 + 2.0 {
            continue;
        }
        let lo = (s.floor() - 2.0).max(0.0) as usize;
        let hi = ((s.ceil() + 2.0) as usize).min(n.saturating_sub(1));
        for v in near.iter_mut().take(hi + 1).skip(lo) {
            *v = true;
        }
    }
    let mut stretch: Option<u8> = None;
    for (i, v) in row.iter_mut().enumerate() {
        *v = if near[i] {
            stretch = None;
            count(i)
        } else {
            *stretch.get_or_insert_with(|| count(i))
        };
    }
}

/// Shades the regions that [`ViewStyle::requirements`] rules out on a root-locus plot
/// (call it first in the plot's closure: it draws under everything else).
///
/// In the window ([`ViewStyle::shading_image`]) the shading and the background are one
/// image ([`shading_image`] over `background`, the plot's background colour: the plot is
/// drawn without its own, see [`plot_background`]; one texel per physical pixel, cached
/// under `id` until the view,
/// its size, the requirements or the colours change): a software rasteriser (lavapipe,
/// SwiftShader) spends far more on the thin strips of the vector regions, and on shading
/// every pixel twice, than on one textured rectangle (issue #13 point 6: the four loci's
/// background and shading went from ≈ 45 ms to ≈ 20 ms of a 1400×860 frame on lavapipe).
/// Exports draw the vector regions ([`band_pieces`]) over the plot's own background.
pub fn requirement_bands_ui(
    pu: &mut PlotUi<'_>,
    style: &ViewStyle,
    background: egui::Color32,
    id: egui::Id,
) {
    if !any_pole_requirement(&style.requirements) {
        return;
    }
    let b = pu.plot_bounds();
    let fill = style.requirement_fill_color();
    if style.shading_image {
        let frame = *pu.transform().frame();
        let ppp = pu.ctx().pixels_per_point();
        let px = |v: f32| ((v * ppp).round() as usize).clamp(1, 8192);
        let size = [px(frame.width()), px(frame.height())];
        let view = (b.min()[0], b.max()[0], b.min()[1], b.max()[1]);
        let key = egui::Id::unique((
            format!("{:?}", style.requirements),
            [view.0, view.1, view.2, view.3].map(f64::to_bits),
            size,
            fill,
            background,
        ));
        let ctx = pu.ctx().clone();
        let cached = ctx.data(|d| d.get_temp::<(egui::Id, egui::TextureHandle)>(id));
        let texture = match cached {
            Some((k, t)) if k == key => t,
            cached => {
                let image = shading_image(&style.requirements, view, size, fill, background);
                let options = egui::TextureOptions::LINEAR;
                let t = match cached {
                    Some((_, mut t)) => {
                        t.set(image, options);
                        t
                    }
                    None => ctx.load_texture(format!("{id:?} shading"), image, options),
                };
                ctx.data_mut(|d| d.insert_temp(id, (key, t.clone())));
                t
            }
        };
        let center = PlotPoint::new(0.5 * (view.0 + view.1), 0.5 * (view.2 + view.3));
        let extent = egui::vec2((view.1 - view.0) as f32, (view.3 - view.2) as f32);
        pu.image(PlotImage::new("", texture.id(), center, extent).allow_hover(false));
        return;
    }
    let r = [b.min()[0], b.max()[0], b.min()[1], b.max()[1]]
        .iter()
        .fold(0.0f64, |m, v| m.max(v.abs()));
    for p in band_pieces(&style.requirements, r) {
        pu.add(
            FilledArea::new("", &p.x, &p.lo, &p.hi)
                .fill_color(fill)
                .allow_hover(false),
        );
    }
}

/// Whether a root-locus plot draws egui_plot's background: not when the requirements are
/// shaded as an image ([`requirement_bands_ui`]: the image is the background too).
pub fn plot_background(style: &ViewStyle) -> bool {
    !(style.shading_image && any_pole_requirement(&style.requirements))
}

/// The shared-legend entry of the shading (none when no pole requirement is on).
pub fn legend_entry(style: &ViewStyle) -> Option<Entry> {
    any_pole_requirement(&style.requirements).then(|| {
        Entry::new(
            Swatch::Square(style.requirement_line_color()),
            "shaded: fails a requirement",
        )
    })
}

/// Draws the τ requirement on a σ_min plot over `omega_range_rad_s` (x is log₁₀ ω): the
/// envelope |exp(−jωτ_min) − 1| dashed, the region below it shaded (call it first in the
/// plot's closure). Nothing without a τ requirement.
pub fn tau_band_ui(pu: &mut PlotUi<'_>, omega_range_rad_s: (f64, f64), style: &ViewStyle) {
    let Some(tau) = style.requirements.tau_min_s else {
        return;
    };
    let (lo, hi) = omega_range_rad_s;
    if !(lo > 0.0 && hi > lo && hi.is_finite()) {
        return;
    }
    let x = samples(lo.log10(), hi.log10(), 300);
    let env: Vec<f64> = x
        .iter()
        .map(|x| phase_loss_envelope(10f64.powf(*x), tau))
        .collect();
    let zero = vec![0.0; x.len()];
    pu.add(
        FilledArea::new("", &x, &zero, &env)
            .fill_color(style.requirement_fill_color())
            .allow_hover(false),
    );
    let pts: Vec<[f64; 2]> = x.iter().zip(&env).map(|(x, y)| [*x, *y]).collect();
    pu.line(
        Line::new(format!("τ_min = {} s envelope", num(tau)), pts)
            .color(style.requirement_line_color())
            .width(style.line_width * 0.8)
            .style(LineStyle::dashed_loose())
            .allow_hover(false),
    );
}

/// The τ check of one loop as a line: `requirement τ_max ≥ 0.1 s: pass (0.271 s)`; nothing
/// without a τ requirement.
pub fn tau_check_ui(ui: &mut egui::Ui, rob: &Robustness, style: &ViewStyle) {
    let Some(tau) = style.requirements.tau_min_s else {
        return;
    };
    let req = Requirements {
        tau_min_s: Some(tau),
        ..Requirements::NONE
    };
    let r = evaluate(&req, &[], DelayBound::from(rob));
    let Some(c) = r.items.first() else { return };
    let text = format!(
        "requirement {}: {} ({})",
        c.target_text(),
        word(c.pass),
        c.measured_text()
    );
    let mut rt = egui::RichText::new(text);
    if !c.pass {
        rt = rt.color(style.error_color());
    }
    ui.label(rt);
}

/// The word of a verdict (the bundled fonts have no ✔/✘; the text report prints those).
fn word(pass: bool) -> &'static str {
    if pass {
        "pass"
    } else {
        "FAIL"
    }
}

/// The one-line verdict of a design: "pass" when every check passes, "FAIL" otherwise.
fn verdict(r: Option<&RequirementReport>) -> &'static str {
    r.map_or("…", |r| word(r.pass()))
}

/// The design panel's "Requirements" section: a collapsing header whose title gives each
/// design's verdict, a checkbox and a slider per target (edits apply live to the shading
/// and the checks), and the checks of both designs (pass/FAIL, the measured value with its unit,
/// the worst pole on hover).
pub fn requirements_ui(ui: &mut egui::Ui, state: &mut AppState) {
    let style = ViewStyle::new(state.view.presentation);
    let valid = state.requirements.validate();
    let checks = match (&valid, &state.computed) {
        (Ok(()), Some(c)) => Some(check_design(&state.requirements, &c.studio.design)),
        _ => None,
    };
    let title = match (&valid, &checks) {
        (Err(_), _) => "Requirements: not valid".to_string(),
        (Ok(()), _) if state.requirements.is_empty() => "Requirements: none".to_string(),
        (Ok(()), Some(k)) => format!(
            "Requirements (C {}, MF {})",
            verdict(k.classical.as_ref()),
            verdict(k.model_following.as_ref())
        ),
        (Ok(()), None) => "Requirements".to_string(),
    };
    ui.separator();
    let shown = egui::CollapsingHeader::new(title)
        .id_salt("requirements")
        .show(ui, |ui| {
            for f in RequirementField::ALL {
                target_row(ui, &mut state.requirements, f);
            }
            if ui
                .small_button("Default requirements")
                .on_hover_text("ζ ≥ 0.1, 1 ≤ ωn ≤ 10 rad/s, T_s ≤ 8 s, τ_max ≥ 0.1 s")
                .clicked()
            {
                state.requirements = Requirements::default();
            }
            if let Err(e) = &valid {
                ui.label(egui::RichText::new(e.to_string()).color(style.error_color()));
                return;
            }
            let Some(k) = checks else {
                ui.label("computing…");
                return;
            };
            checks_grid(ui, &k.classical, &k.model_following, &style);
            ui.label(
                egui::RichText::new(
                    "checked: the classical closed loop (k22, kcf, k11); model following: \
                     A − B·Kx (observer and command poles left out)",
                )
                .weak()
                .small(),
            );
        });
    shown.header_response.on_hover_text(
        "the design requirements, checked live on the classical (C) and model-following (MF) \
         closed loops; shaded on the root loci, τ_min on Robustness",
    );
}

/// A requirement's checkbox and, when on, its slider (typed values apply on Enter).
fn target_row(ui: &mut egui::Ui, req: &mut Requirements, f: RequirementField) {
    let slot = req.get_mut(f);
    let mut on = slot.is_some();
    let text = match f {
        RequirementField::ZetaMin => "damping ζ_min",
        RequirementField::WnMin => "frequency ωn_min",
        RequirementField::WnMax => "frequency ωn_max",
        RequirementField::Settling => "settling time T_s (2 %)",
        RequirementField::TauMin => "allowable delay τ_min",
    };
    if ui
        .checkbox(&mut on, text)
        .on_hover_text(f.label())
        .changed()
    {
        *slot = on.then(|| f.default_value());
    }
    let Some(v) = slot.as_mut() else { return };
    let current = *v;
    let (range, log, label) = match f {
        RequirementField::ZetaMin => (0.0..=1.0, false, "ζ_min"),
        RequirementField::WnMin => (0.0..=20.0, false, "ωn_min (rad/s)"),
        RequirementField::WnMax => (0.1..=100.0, true, "ωn_max (rad/s)"),
        RequirementField::Settling => (0.5..=30.0, true, "T_s (s)"),
        RequirementField::TauMin => (0.0..=1.0, false, "τ_min (s)"),
    };
    ui.horizontal(|ui| {
        ui.add_space(ui.spacing().indent);
        ui.add(
            egui::Slider::new(v, range)
                .text(label)
                .logarithmic(log)
                .clamping(egui::SliderClamping::Never)
                .custom_formatter(|x, _| field_text(x))
                .custom_parser(move |t| parse_field(t, current))
                .update_while_editing(false),
        );
    });
}

/// The checks of both designs, one row per requirement.
fn checks_grid(
    ui: &mut egui::Ui,
    classical: &Option<RequirementReport>,
    mf: &Option<RequirementReport>,
    style: &ViewStyle,
) {
    let reports = [classical.as_ref(), mf.as_ref()];
    for r in reports.iter().flatten() {
        if let Some(p) = r.unstable_pole {
            ui.label(
                egui::RichText::new(format!(
                    "closed loop unstable (pole at {}): every check fails",
                    crate::app::format::complex(p.re, p.im)
                ))
                .color(style.error_color()),
            );
        }
    }
    let Some(rows) = reports.iter().flatten().map(|r| r.items.len()).max() else {
        return;
    };
    egui::Grid::new("requirement_checks")
        .striped(true)
        .num_columns(3)
        .show(ui, |ui| {
            ui.label("");
            ui.label(egui::RichText::new("classical").strong());
            ui.label(egui::RichText::new("MF").strong())
                .on_hover_text("model following with LTR");
            ui.end_row();
            for i in 0..rows {
                let first = reports.iter().flatten().find_map(|r| r.items.get(i));
                ui.label(first.map(|c| c.target_text()).unwrap_or_default());
                for r in reports {
                    match r.and_then(|r| r.items.get(i)) {
                        Some(c) => {
                            let text = format!("{} {}", word(c.pass), c.measured_text());
                            let mut rt = egui::RichText::new(text);
                            if !c.pass {
                                rt = rt.color(style.error_color());
                            }
                            let resp = ui.label(rt);
                            if let Some(p) = c.pole_text() {
                                resp.on_hover_text(format!("worst pole {p}"));
                            }
                        }
                        None => {
                            ui.label("—");
                        }
                    }
                }
                ui.end_row();
            }
        });
}

/// The legend swatch of the τ_min envelope.
pub fn tau_legend_entry(style: &ViewStyle) -> Option<Entry> {
    style.requirements.tau_min_s.map(|t| {
        Entry::new(
            Swatch::Line {
                color: style.requirement_line_color(),
                width: style.line_width * 0.8,
                dash: Dash::Dashed,
            },
            format!("required τ_min = {} s", num(t)),
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::design::requirements::zeta_wn;
    use crate::core::lti::linalg::C64;

    /// A point is shaded exactly when a pole there fails a requirement (away from the
    /// boundaries, where the sampled arcs differ from the circles by < 0.1 %).
    #[test]
    fn shading_covers_exactly_the_failing_poles() {
        let req = Requirements {
            zeta_min: Some(0.35),
            wn_min_rad_s: Some(1.0),
            wn_max_rad_s: Some(8.0),
            settling_s: Some(10.0),
            tau_min_s: None,
        };
        let r = 10.0;
        let pieces = band_pieces(&req, r);
        let mut n_in = 0;
        for i in 0..40 {
            for j in 0..40 {
                let (x, y) = (-r + 0.5 * i as f64 + 0.013, -r + 0.5 * j as f64 + 0.017);
                let p = C64::new(x, y);
                let (z, wn) = zeta_wn(p);
                let margin = 0.02;
                let fails = z < 0.35 - margin
                    || wn < 1.0 - margin
                    || wn > 8.0 + margin
                    || x > -0.4 + margin;
                let passes = z > 0.35 + margin
                    && wn > 1.0 + margin
                    && wn < 8.0 - margin
                    && x < -0.4 - margin;
                let shaded = pieces.iter().any(|b| b.contains(x, y));
                if fails {
                    assert!(shaded, "{p} fails but is not shaded");
                    n_in += 1;
                }
                if passes {
                    assert!(!shaded, "{p} passes but is shaded");
                }
            }
        }
        assert!(n_in > 100);
        assert!(band_pieces(&Requirements::NONE, r).is_empty());
    }

    /// Pole requirements alone and in combinations (ζ_min ≤ 0, a steep ray, an ωn_min circle
    /// beyond a view whose corners pass).
    fn pole_requirement_cases() -> Vec<Requirements> {
        let base = Requirements::NONE;
        vec![
            Requirements {
                zeta_min: Some(0.35),
                wn_min_rad_s: Some(1.0),
                wn_max_rad_s: Some(8.0),
                settling_s: Some(10.0),
                ..base
            },
            Requirements {
                zeta_min: Some(0.1),
                ..base
            },
            Requirements {
                zeta_min: Some(0.0),
                ..base
            },
            Requirements {
                zeta_min: Some(0.9),
                wn_min_rad_s: Some(3.0),
                ..base
            },
            Requirements {
                wn_max_rad_s: Some(6.0),
                ..base
            },
            Requirements {
                wn_min_rad_s: Some(12.0),
                ..base
            },
            Requirements {
                settling_s: Some(2.0),
                ..base
            },
            Requirements {
                zeta_min: Some(0.2),
                settling_s: Some(4.0),
                wn_min_rad_s: Some(1.0),
                wn_max_rad_s: Some(10.0),
                ..base
            },
        ]
    }

    /// The window's shading image ([`shading_image`]) is the vector shading
    /// ([`band_pieces`], an independent construction): at every texel whose four samples lie
    /// in the same number of regions, the texel is the background with the fill composited
    /// that many times; for each requirement alone and in combinations (ζ_min ≤ 0, a steep
    /// ray, an ωn_min circle beyond the view whose corners pass).
    #[test]
    fn the_shading_image_is_the_vector_shading() {
        let cases = pole_requirement_cases();
        let fill = egui::Color32::from_rgba_unmultiplied(255, 190, 70, 30);
        let bg = egui::Color32::from_rgb(10, 10, 10);
        let over = |c: egui::Color32| {
            let (f, c) = (fill.to_array().map(f32::from), c.to_array().map(f32::from));
            let v: [f32; 4] = std::array::from_fn(|k| f[k] + c[k] * (1.0 - f[3] / 255.0));
            let [r, g, b, a] = v.map(|x| x.round() as u8);
            egui::Color32::from_rgba_premultiplied(r, g, b, a)
        };
        let (w, h) = (96, 72);
        let view = (-14.0, 10.0, -9.0, 9.0);
        let r: f64 = 14.0;
        for req in cases {
            let pieces = band_pieces(&req, r);
            let img = shading_image(&req, view, [w, h], fill, bg);
            assert_eq!(img.size, [w, h]);
            let count = |x: f64, y: f64| pieces.iter().filter(|b| b.contains(x, y)).count();
            let (dx, dy) = ((view.1 - view.0) / w as f64, (view.3 - view.2) / h as f64);
            let mut levels_seen = [0usize; 5];
            for j in 0..h {
                for i in 0..w {
                    let at = |si: f64, sj: f64| {
                        (view.0 + (i as f64 + si) * dx, view.3 - (j as f64 + sj) * dy)
                    };
                    let n: Vec<usize> =
                        [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0), (0.5, 0.5)]
                            .iter()
                            .map(|&(a, b)| {
                                let (x, y) = at(a, b);
                                count(x, y)
                            })
                            .collect();
                    if n.iter().any(|&k| k != n[0]) {
                        continue; // a boundary crosses the texel
                    }
                    let mut want = bg;
                    for _ in 0..n[0] {
                        want = over(want);
                    }
                    let got = img.pixels[j * w + i];
                    let d = got
                        .to_array()
                        .iter()
                        .zip(want.to_array())
                        .map(|(a, b)| a.abs_diff(b))
                        .max();
                    assert!(
                        d <= Some(1),
                        "{req:?}: texel ({i}, {j}) {got:?}, want {want:?} ({} regions)",
                        n[0]
                    );
                    levels_seen[n[0]] += 1;
                }
            }
            assert!(
                levels_seen[1] > 0,
                "{req:?}: no texel fails exactly one requirement"
            );
        }
        let none = shading_image(&Requirements::NONE, view, [8, 8], fill, bg);
        assert!(none.pixels.iter().all(|p| *p == bg));
    }

    /// The shading image with [`failed_count`] at every sample (the definition).
    fn shading_image_every_sample(
        req: &Requirements,
        (x0, x1, y0, y1): (f64, f64, f64, f64),
        [width, height]: [usize; 2],
        fill: egui::Color32,
        background: egui::Color32,
    ) -> egui::ColorImage {
        let levels = composite_levels(fill, background);
        let (dx, dy) = ((x1 - x0) / width as f64, (y1 - y0) / height as f64);
        let mut pixels = Vec::with_capacity(width * height);
        for j in 0..height {
            for i in 0..width {
                let mut sum = [0.0f32; 4];
                for (si, sj) in [(0.25, 0.25), (0.75, 0.25), (0.25, 0.75), (0.75, 0.75)] {
                    let x = x0 + (i as f64 + si) * dx;
                    let y = y1 - (j as f64 + sj) * dy;
                    let c = levels[usize::from(failed_count(req, x, y).min(4))];
                    for k in 0..4 {
                        sum[k] += c[k];
                    }
                }
                let [r, g, b, a] = sum.map(|v| (v / 4.0).round().clamp(0.0, 255.0) as u8);
                pixels.push(egui::Color32::from_rgba_premultiplied(r, g, b, a));
            }
        }
        egui::ColorImage::new([width, height], pixels)
    }

    /// Cutting the sample rows at the boundaries ([`row_crossings`]) gives the image that
    /// evaluating every sample gives, texel for texel: every requirement alone and together,
    /// ζ_min ≤ 0, ≥ 1 and between, negative or zero radii, views that contain the origin or
    /// not, a far zoom onto one boundary, odd sizes, a view whose top row is Im s = 0.
    #[test]
    fn the_shading_image_cut_at_boundaries_is_the_sampled_one() {
        let base = Requirements::NONE;
        let mut reqs = pole_requirement_cases();
        reqs.extend([
            Requirements {
                zeta_min: Some(0.0),
                ..base
            },
            Requirements {
                zeta_min: Some(-0.2),
                wn_max_rad_s: Some(0.5),
                ..base
            },
            Requirements {
                zeta_min: Some(1.0),
                ..base
            },
            Requirements {
                zeta_min: Some(1.3),
                settling_s: Some(0.7),
                ..base
            },
            Requirements {
                zeta_min: Some(0.999),
                wn_min_rad_s: Some(-2.0),
                wn_max_rad_s: Some(0.0),
                ..base
            },
            Requirements {
                zeta_min: Some(0.05),
                wn_min_rad_s: Some(40.0),
                settling_s: Some(100.0),
                ..base
            },
        ]);
        let views = [
            (-14.0, 10.0, -9.0, 9.0),
            (-2.0, 0.5, -6.5, 6.5),
            (-0.7, -0.3, 0.5, 1.9),
            (3.0, 5.0, 1.0, 2.0),
            (-60.0, 5.0, -35.0, 35.0),
            (-8.0, 8.0, -3.0, 0.0),
            // A far zoom onto the ζ = 0.35 ray at Im s = 1.
            (-0.373_6, -0.373_4, 0.999_9, 1.000_1),
        ];
        let fill = egui::Color32::from_rgba_unmultiplied(255, 190, 70, 30);
        let bg = egui::Color32::from_rgb(10, 10, 10);
        for req in &reqs {
            for view in views {
                for size in [[97, 61], [1, 1], [2, 300], [470, 291]] {
                    let want = shading_image_every_sample(req, view, size, fill, bg);
                    let got = shading_image(req, view, size, fill, bg);
                    assert_eq!(got.size, want.size);
                    let bad = got
                        .pixels
                        .iter()
                        .zip(&want.pixels)
                        .position(|(a, b)| a != b);
                    assert!(
                        bad.is_none(),
                        "{req:?} view {view:?} size {size:?}: texel {bad:?} differs"
                    );
                }
            }
        }
    }

    #[test]
    fn legend_names_the_pole_requirements_only() {
        let mut style = ViewStyle::new(false);
        style.requirements = Requirements {
            tau_min_s: Some(0.1),
            ..Requirements::NONE
        };
        assert!(legend_entry(&style).is_none());
        assert!(tau_legend_entry(&style).is_some());
        style.requirements.zeta_min = Some(0.4);
        assert!(legend_entry(&style).is_some());
    }
}
