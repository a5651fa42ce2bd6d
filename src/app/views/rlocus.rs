//! Root loci versus k22 (Fig. 4), kcf (Fig. 5), k11 (Fig. 6) and ρ (Fig. 8): open-loop poles ×,
//! zeros ○, the branches, the closed-loop poles at the current value as large markers, and
//! damping-ratio rays and ωn circles; equal axis scale, hover readout of gain, pole, ζ, ωn.

use egui_plot::{Legend, Line, LineStyle, MarkerShape, Plot, PlotPoint, Points, Text};

use super::{cell_size, csv_num};
use crate::app::state::ViewStyle;
use crate::core::design::pipeline::Studio;
use crate::core::lti::linalg::C64;
use crate::core::lti::poly::fmt_num;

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
        }
    }
}

/// The four loci of a computed design.
pub fn loci(s: &Studio) -> [LocusData<'_>; 4] {
    let c = &s.classical;
    let mf = &s.model_following;
    [
        LocusData::gain_locus(
            "rlocus_k22",
            "q'-to-δC loop: locus vs k22 (Fig. 4)",
            "k22",
            &c.locus_k22,
        ),
        LocusData::gain_locus(
            "rlocus_kcf",
            "crossfeed: locus vs kcf (Fig. 5)",
            "kcf",
            &c.locus_kcf,
        ),
        LocusData::gain_locus(
            "rlocus_k11",
            "q-to-δE loop: locus vs k11 (Fig. 6)",
            "k11",
            &c.locus_k11,
        ),
        LocusData {
            id: "rlocus_rho",
            title: "model following: locus vs ρ (Fig. 8)".into(),
            parameter: "ρ",
            values: &mf.rho_locus.values,
            branches: &mf.rho_locus.branches,
            poles: &s.plant.poles,
            zeros: &s.plant.zeros_followed,
            current_value: mf.rho_locus.current_value,
            current: &mf.rho_locus.current_poles,
        },
    ]
}

/// Draws the four loci in a 2 × 2 grid.
pub fn rlocus_ui(ui: &mut egui::Ui, s: &Studio, style: &ViewStyle) {
    let all = loci(s);
    let title_h = ui.text_style_height(&egui::TextStyle::Body) + ui.spacing().item_spacing.y;
    let (w, h) = cell_size(ui, 2, 2);
    let h = (h - title_h).max(60.0);
    let mut it = all.iter();
    for _ in 0..2 {
        ui.horizontal(|ui| {
            for _ in 0..2 {
                if let Some(l) = it.next() {
                    ui.vertical(|ui| {
                        ui.label(egui::RichText::new(&l.title).strong());
                        locus_plot(ui, l, w, h, style);
                    });
                }
            }
        });
    }
}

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

/// One locus plot.
pub fn locus_plot(
    ui: &mut egui::Ui,
    l: &LocusData<'_>,
    width: f32,
    height: f32,
    style: &ViewStyle,
) {
    let guide = style.guide_color();
    let lw = style.line_width;
    let branch_color = style.classical_color();
    let marker_color = style.mf_color();
    let param = l.parameter;
    // Cover re −8…1 and im −8…8 at equal scale, whatever the cell's shape.
    let aspect = f64::from(width.max(1.0)) / f64::from(height.max(1.0));
    let ys = 16.5f64.max(9.5 / aspect);
    let xs = ys * aspect;
    let (x0, x1) = (1.0 - xs, 1.0);
    let plot = Plot::new(l.id)
        .width(width)
        .height(height)
        .data_aspect(1.0)
        .default_x_bounds(x0, x1)
        .default_y_bounds(-ys / 2.0, ys / 2.0)
        .x_axis_label("Re s (1/s)")
        .y_axis_label("Im s (rad/s)")
        .legend(
            Legend::default()
                .position(egui_plot::Corner::LeftTop)
                .text_style(egui::TextStyle::Small),
        )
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
                "s = {} {} j{}\nζ = {:.3}, ωn = {:.3} rad/s",
                fmt_num(p.re, 4),
                if p.im < 0.0 { "−" } else { "+" },
                fmt_num(p.im.abs(), 4),
                z,
                wn
            );
            if near {
                if let Some((v, _)) = nearest_value(l, p) {
                    text += &format!("\n{param} = {}", fmt_num(v, 4));
                }
            }
            Some(text)
        });
    plot.show(ui, |pu| {
        // ζ rays and ωn circles.
        for zeta in [0.1f64, 0.2, 0.4, 0.6, 0.8] {
            let r = 30.0;
            let s = (1.0 - zeta * zeta).sqrt();
            for sign in [1.0, -1.0] {
                pu.line(
                    Line::new("", vec![[0.0, 0.0], [-zeta * r, sign * s * r]])
                        .color(guide)
                        .width(0.7)
                        .style(LineStyle::dashed_dense())
                        .allow_hover(false),
                );
            }
            pu.text(
                Text::new(
                    "",
                    PlotPoint::new(-zeta * 7.6, s * 7.6),
                    format!("ζ={zeta}"),
                )
                .color(guide),
            );
        }
        for wn in [1.0f64, 2.0, 4.0, 6.0, 8.0, 12.0] {
            let pts: Vec<[f64; 2]> = (0..=64)
                .map(|i| {
                    let t = std::f64::consts::FRAC_PI_2 + std::f64::consts::PI * i as f64 / 64.0;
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
        // Branches, split where they go to infinity.
        for b in l.branches {
            let mut seg: Vec<[f64; 2]> = Vec::new();
            for p in b
                .iter()
                .chain(std::iter::once(&C64::new(f64::NAN, f64::NAN)))
            {
                if p.re.is_finite() && p.im.is_finite() {
                    seg.push([p.re, p.im]);
                } else if !seg.is_empty() {
                    pu.line(
                        Line::new("branches", std::mem::take(&mut seg))
                            .color(branch_color)
                            .width(lw),
                    );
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
            Points::new("open-loop poles (x)", pts(l.poles))
                .shape(MarkerShape::Cross)
                .radius(style.marker_radius + 1.0)
                .color(style.open_loop_color()),
        );
        pu.points(
            Points::new("zeros (o)", pts(l.zeros))
                .shape(MarkerShape::Circle)
                .filled(false)
                .radius(style.marker_radius)
                .color(style.open_loop_color()),
        );
        pu.points(
            Points::new(
                format!("closed loop, {param} = {}", fmt_num(l.current_value, 4)),
                pts(l.current),
            )
            .shape(MarkerShape::Square)
            .filled(true)
            .radius(style.marker_radius + 1.5)
            .color(marker_color),
        );
    });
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
