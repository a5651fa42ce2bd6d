//! Robustness (Figs. 11–12): σ_min[I + (KG)⁻¹] against log ω for both designs, the Eq. 30
//! analytical approximation (dashed, its own colour), the phase-loss envelope |exp(−jωτ) − 1|
//! at the current τ, τ_max with its binding frequency, and the verdict: when τ > τ_max the
//! first crossing of the envelope with σ_min ([`first_crossing`], linear interpolation in
//! log ω between the sweep's samples) is marked and named. One click sets τ to either
//! design's τ_max. The two panels sit side by side when each gets at least
//! [`super::MIN_PANEL_WIDTH`] points and stack otherwise.

use egui_plot::{Line, PlotPoint, Points, Text, VLine};

use super::legend::{legend_ui, Dash, Entry, Swatch};
use super::{csv_num, finite_points, log_omega_plot, PlotId, ViewKind};
use crate::app::format::{num, num_digits};
use crate::app::state::ViewStyle;
use crate::core::design::analytic::SigmaApprox;
use crate::core::design::pipeline::Studio;
use crate::core::lti::margins::LoopMargins;
use crate::core::lti::robustness::{phase_loss_envelope, Robustness};

/// The margins inside a pipeline's [`Margins`](crate::core::design::pipeline::Margins) slot.
pub fn margins_of(m: &Option<crate::core::design::pipeline::Margins>) -> Option<&LoopMargins> {
    m.as_deref().and_then(Option::as_ref)
}

/// What the exact common-delay margin says, beside the σ bound.
pub fn exact_margin_text(m: Option<&LoopMargins>) -> String {
    match m {
        None => "exact delay margin: not defined (closed loop unstable)".into(),
        Some(m) => match (m.delay.tau_s, m.delay.freq_rad_s) {
            (Some(t), Some(f)) if f.is_finite() => {
                format!("exact delay margin = {} s at {} rad/s", num(t), num(f))
            }
            (Some(t), _) => format!("exact delay margin = {} s (feedthrough)", num(t)),
            (None, _) => format!(
                "exact delay margin: unbounded (max |λ(L)| = {})",
                num_digits(m.delay.max_abs_eigenvalue, 2)
            ),
        },
    }
}

struct Panel<'a> {
    id: &'static str,
    /// The title, then shorter forms for a narrow panel.
    title: &'static [&'static str],
    short: &'static str,
    rob: &'a Robustness,
    extra: Option<(&'static str, &'a Robustness)>,
    approx: &'a SigmaApprox,
    color: egui::Color32,
    /// The loop's exact margins (`None`: nominally unstable or not computed).
    margins: Option<&'a LoopMargins>,
}

/// The first frequency where the envelope |exp(−jωτ) − 1| reaches σ_min on the samples
/// `(ω, σ)` (ascending ω): where `envelope − σ` turns from negative to non-negative, linearly
/// interpolated in log ω. `None` when it never does.
pub fn first_crossing(omega_rad_s: &[f64], sigma: &[f64], tau_s: f64) -> Option<f64> {
    let gap = |w: f64, s: f64| phase_loss_envelope(w, tau_s) - s;
    let mut prev: Option<(f64, f64)> = None;
    for (&w, &s) in omega_rad_s.iter().zip(sigma) {
        if !(w.is_finite() && w > 0.0 && s.is_finite()) {
            continue;
        }
        let g = gap(w, s);
        if g >= 0.0 {
            return Some(match prev {
                Some((w0, g0)) if g0 < 0.0 => {
                    let t = g0 / (g0 - g);
                    10f64.powf(w0.log10() + t * (w.log10() - w0.log10()))
                }
                _ => w,
            });
        }
        prev = Some((w, g));
    }
    None
}

/// The y range that shows every curve of a panel: 0 to 15 % above the highest of the
/// envelope's maximum (2) and σ_min's samples in the plotted range, capped at 4 (beyond,
/// σ_min says nothing more about the delay: the envelope never exceeds 2).
fn y_top(curves: &[&[[f64; 2]]]) -> f64 {
    let m = curves
        .iter()
        .flat_map(|c| c.iter().map(|p| p[1]))
        .filter(|v| v.is_finite())
        .fold(2.0f64, f64::max);
    1.15 * m.min(4.0)
}

/// Draws one σ_min plot per design, with the τ buttons above them.
pub fn robustness_ui(ui: &mut egui::Ui, s: &Studio, tau_s: &mut f64, style: &ViewStyle) {
    let panels = [
        Panel {
            id: "sigma_classical",
            title: &[
                "Classical design (Fig. 11)",
                "Classical (Fig. 11)",
                "Fig. 11",
            ],
            short: "classical",
            rob: &s.classical.robustness,
            extra: None,
            approx: &s.classical.analytic,
            color: style.classical_color(),
            margins: margins_of(&s.design.margins.classical),
        },
        Panel {
            id: "sigma_mf",
            title: &[
                "Model following with LTR (Fig. 12)",
                "Model following (Fig. 12)",
                "Fig. 12",
            ],
            short: "model following",
            rob: &s.model_following.robustness,
            extra: Some((
                "state feedback Kx(sI − A)⁻¹B",
                &s.model_following.robustness_state_feedback,
            )),
            approx: &s.model_following.analytic,
            color: style.mf_color(),
            margins: margins_of(&s.design.margins.ltr),
        },
    ];
    let focus = super::focused(style, ViewKind::Robustness);
    // A maximised plot exported alone: the plot's panel only (the τ buttons are the window's).
    if focus.is_none() || style.controls {
        header_ui(ui, &panels, tau_s, style.controls);
    }
    let tau = *tau_s;
    super::panel_cells(
        ui,
        super::MIN_PANEL_WIDTH,
        &panels,
        focus,
        |ui, i, p, w, h| panel_ui(ui, p, i, tau, w, h, style),
    );
}

/// The τ readout and (in the window, `controls`) its buttons above the panels, and the note
/// on what τ_max guarantees.
fn header_ui(ui: &mut egui::Ui, panels: &[Panel<'_>], tau_s: &mut f64, controls: bool) {
    ui.horizontal_wrapped(|ui| {
        ui.label(format!("phase-loss τ = {} s", num(*tau_s)));
        if !controls {
            // An export: a figure has no buttons.
            return;
        }
        for p in panels {
            if let Some(t) = p.rob.tau_max_s {
                if ui
                    .button(format!("τ = τ_max ({})", p.short))
                    .on_hover_text(format!("set τ to {} s", num(t)))
                    .clicked()
                {
                    *tau_s = t;
                }
            }
        }
        for p in panels {
            if let Some(t) = p.margins.and_then(|m| m.delay.tau_s) {
                if ui
                    .button(format!("τ = exact margin ({})", p.short))
                    .on_hover_text(format!(
                        "set τ to {} s, the smallest delay that destabilises the loop",
                        num(t)
                    ))
                    .clicked()
                {
                    *tau_s = t;
                }
            }
        }
    });
    ui.label(
        egui::RichText::new(
            "τ_max guards against any complex perturbation of its size: sufficient, not \
             necessary for a delay.",
        )
        .weak(),
    )
    .on_hover_text(
        "σ_min[I + (KG)⁻¹] > |exp(−jωτ) − 1| at every ω guarantees stability for every complex \
         perturbation of that size, of which a delay τ is one; the exact delay margin is the \
         smallest delay that destabilises the loop (the Margins view has it with the \
         per-channel, loop-at-a-time and disk margins).",
    );
}

/// Title, numbers, verdict, legend and plot of one design in a `w × h` cell.
fn panel_ui(
    ui: &mut egui::Ui,
    p: &Panel<'_>,
    index: usize,
    tau_s: f64,
    w: f32,
    h: f32,
    style: &ViewStyle,
) {
    let top = ui.cursor().min.y;
    let id = PlotId::new(ViewKind::Robustness, index);
    super::panel_title(ui, id, p.title, style);
    let tau_text = match (p.rob.tau_max_s, p.rob.tau_max_freq_rad_s) {
        (Some(t), Some(f)) => format!("τ_max = {} s (binding at {} rad/s)", num(t), num(f)),
        _ => "τ_max: no delay bound (σ_min ≥ 2 or unstable)".to_string(),
    };
    ui.label(if p.rob.sigma_min_min.is_finite() {
        format!(
            "min σ = {} at {} rad/s; {tau_text}",
            num(p.rob.sigma_min_min),
            num(p.rob.sigma_min_freq_rad_s)
        )
    } else {
        format!("min σ unbounded (zero loop gain); {tau_text}")
    });
    let crossing = crossing_of(p.rob, tau_s);
    let (verdict, bad) = verdict(p.rob, tau_s, crossing);
    let color = if bad {
        ui.visuals().error_fg_color
    } else {
        ui.visuals().text_color()
    };
    ui.label(egui::RichText::new(verdict).color(color));
    ui.label(exact_margin_text(p.margins));
    super::requirements::tau_check_ui(ui, p.rob, style);
    legend_ui(ui, &legend_entries(p, tau_s, style));
    ui.add_space(0.6 * ui.text_style_height(&egui::TextStyle::Body));
    let used = ui.cursor().min.y - top;
    let frame = sigma_plot(
        ui,
        p,
        tau_s,
        crossing,
        w,
        (h - used).max(super::min_plot_height(ui)),
        style,
    );
    super::report_plot(ui.ctx(), id, p.id, frame);
}

/// The crossing of the envelope at `tau_s` with σ_min, when τ exceeds τ_max.
fn crossing_of(r: &Robustness, tau_s: f64) -> Option<f64> {
    match r.tau_max_s {
        Some(t) if r.nominal_stable && tau_s > t => {
            first_crossing(&r.omega_rad_s, &r.sigma_min, tau_s)
        }
        _ => None,
    }
}

/// The verdict line and whether it is bad news.
fn verdict(r: &Robustness, tau_s: f64, crossing: Option<f64>) -> (String, bool) {
    let tau = num(tau_s);
    match (r.nominal_stable, r.tau_max_s) {
        (false, _) => ("closed loop unstable: no guarantee at any τ".into(), true),
        (true, None) => (
            format!("τ = {tau} s: guaranteed (τ_max unbounded, σ_min ≥ 2)"),
            false,
        ),
        (true, Some(t)) if tau_s > t => (
            match crossing {
                Some(w) => format!(
                    "τ = {tau} s > τ_max = {} s: NOT guaranteed (envelope crosses σ_min at {} rad/s)",
                    num(t),
                    num(w)
                ),
                None => format!("τ = {tau} s > τ_max = {} s: NOT guaranteed", num(t)),
            },
            true,
        ),
        (true, Some(t)) => (
            format!("τ = {tau} s ≤ τ_max = {} s: stability guaranteed", num(t)),
            false,
        ),
    }
}

fn legend_entries(p: &Panel<'_>, tau_s: f64, style: &ViewStyle) -> Vec<Entry> {
    let line = |color, width, dash| Swatch::Line { color, width, dash };
    let mut e = vec![Entry::new(
        line(p.color, style.line_width, Dash::Solid),
        "σ_min (exact)",
    )];
    if let Some((name, _)) = p.extra {
        e.push(Entry::new(
            line(style.open_loop_color(), style.line_width, Dash::Dotted),
            name,
        ));
    }
    e.push(Entry::new(
        line(style.approx_color(), style.line_width * 0.8, Dash::Dashed),
        "Eq. 30 approximation",
    ));
    e.push(Entry::new(
        line(style.envelope_color(), style.line_width, Dash::Solid),
        format!("|exp(−jωτ) − 1|, τ = {} s", num(tau_s)),
    ));
    e.extend(super::requirements::tau_legend_entry(style));
    if let Some(t) = p.rob.tau_max_s {
        e.push(Entry::new(
            Swatch::Dot(p.color),
            format!("τ_max = {} s binds", num(t)),
        ));
    }
    e
}

/// The plotted frequency range ([`super::marked_range`]): the paper's, widened to show the
/// binding frequencies of σ_min and τ_max.
fn plot_range(r: &Robustness) -> (f64, f64) {
    super::marked_range([
        r.sigma_min_freq_rad_s,
        r.tau_max_freq_rad_s.unwrap_or(f64::NAN),
    ])
}

fn sigma_plot(
    ui: &mut egui::Ui,
    p: &Panel<'_>,
    tau_s: f64,
    crossing: Option<f64>,
    w: f32,
    h: f32,
    style: &ViewStyle,
) -> egui::Rect {
    let (w_lo, w_hi) = plot_range(p.rob);
    let shown = move |w: &f64| *w >= w_lo && *w <= w_hi;
    let line = |r: &Robustness| {
        finite_points(
            r.omega_rad_s
                .iter()
                .zip(&r.sigma_min)
                .filter(|(w, _)| shown(w))
                .map(|(w, s)| (w.log10(), *s)),
        )
    };
    let exact = line(p.rob);
    let extra = p.extra.map(|(name, r)| (name, line(r)));
    let a = p.approx;
    let approx = finite_points(
        a.omega_rad_s
            .iter()
            .zip(&a.approx)
            .filter(|(w, _)| shown(w))
            .map(|(w, s)| (w.log10(), *s)),
    );
    let envelope = finite_points(
        p.rob
            .omega_rad_s
            .iter()
            .filter(|w| shown(w))
            .map(|w| (w.log10(), phase_loss_envelope(*w, tau_s))),
    );
    let mut curves: Vec<&[[f64; 2]]> = vec![&exact, &envelope];
    if let Some((_, e)) = &extra {
        curves.push(e);
    }
    let top = y_top(&curves);
    let plot = log_omega_plot(p.id, w, h)
        .y_axis_label("σ_min[I + (KG)⁻¹]")
        .default_x_bounds(w_lo.log10(), w_hi.log10())
        .default_y_bounds(0.0, top)
        .allow_scroll(false)
        .y_grid_spacer(super::y_grid(ui, false))
        .y_axis_formatter(super::y_ticks);
    let hover_curves: Vec<(String, Vec<[f64; 2]>)> = {
        let mut v = vec![("σ_min".to_string(), exact.clone())];
        if let Some((name, e)) = &extra {
            v.push(((*name).to_string(), e.clone()));
        }
        v.push(("Eq. 30".to_string(), approx.clone()));
        v.push(("envelope".to_string(), envelope.clone()));
        v
    };
    let plot = plot.label_formatter(move |pos| {
        let (x, y, name) = match pos {
            egui_plot::HoverPosition::NearDataPoint {
                plot_name,
                position,
                ..
            } if !plot_name.is_empty() => (position.x, position.y, Some(plot_name.to_string())),
            egui_plot::HoverPosition::NearDataPoint { position, .. }
            | egui_plot::HoverPosition::Elsewhere { position } => (position.x, position.y, None),
        };
        let (name, v) = match name {
            Some(n) => (n, y),
            None => {
                let (n, v) = super::nearest_curve(
                    hover_curves.iter().map(|(n, c)| (n.as_str(), c.as_slice())),
                    x,
                    y,
                )?;
                (n.to_string(), v)
            }
        };
        Some(format!(
            "{name}\nω = {} rad/s\nσ = {}",
            num(10f64.powf(x)),
            num(v)
        ))
    });
    let shown = plot.show(ui, |pu| {
        super::requirements::tau_band_ui(pu, (w_lo, w_hi), style);
        if let Some((_, e)) = &extra {
            pu.line(
                Line::new("state feedback", e.clone())
                    .color(style.open_loop_color())
                    .width(style.line_width)
                    .style(Dash::Dotted.line_style()),
            );
        }
        pu.line(
            Line::new("envelope", envelope.clone())
                .color(style.envelope_color())
                .width(style.line_width),
        );
        pu.line(
            Line::new("σ_min (exact)", exact.clone())
                .color(p.color)
                .width(style.line_width),
        );
        pu.line(
            Line::new("Eq. 30 approximation", approx.clone())
                .color(style.approx_color())
                .width(style.line_width * 0.8)
                .style(Dash::Dashed.line_style()),
        );
        if let (Some(t), Some(f)) = (p.rob.tau_max_s, p.rob.tau_max_freq_rad_s) {
            pu.vline(
                VLine::new("τ_max binds", f.log10())
                    .color(p.color)
                    .style(Dash::Dotted.line_style()),
            );
            pu.points(
                Points::new("τ_max", vec![[f.log10(), phase_loss_envelope(f, t)]])
                    .radius(style.marker_radius)
                    .color(p.color),
            );
        }
        if let Some(wc) = crossing {
            let y = phase_loss_envelope(wc, tau_s);
            pu.points(
                Points::new("crossing", vec![[wc.log10(), y]])
                    .shape(egui_plot::MarkerShape::Diamond)
                    .radius(style.marker_radius + 2.0)
                    .color(style.error_color()),
            );
            pu.text(
                Text::new(
                    "",
                    PlotPoint::new(wc.log10(), y + 0.08 * top),
                    format!("crossing, {} rad/s", num(wc)),
                )
                .color(style.error_color())
                .anchor(egui::Align2::CENTER_BOTTOM),
            );
        }
    });
    shown.response.rect
}

/// CSV: `design,omega_rad_s,sigma_min,eq30_approx,envelope_tau`.
pub fn robustness_csv(s: &Studio, tau_s: f64) -> String {
    let mut o = format!("design,omega_rad_s,sigma_min,envelope_tau_{tau_s}s\n");
    for (name, r) in [
        ("classical", &s.classical.robustness),
        ("model_following_ltr", &s.model_following.robustness),
        (
            "model_following_state_feedback",
            &s.model_following.robustness_state_feedback,
        ),
    ] {
        for (w, sg) in r.omega_rad_s.iter().zip(&r.sigma_min) {
            o += &format!(
                "{name},{},{},{}\n",
                csv_num(*w),
                csv_num(*sg),
                csv_num(phase_loss_envelope(*w, tau_s))
            );
        }
    }
    for (name, a) in [
        ("classical_eq30", &s.classical.analytic),
        ("model_following_eq30", &s.model_following.analytic),
    ] {
        for (w, sg) in a.omega_rad_s.iter().zip(&a.approx) {
            o += &format!(
                "{name},{},{},{}\n",
                csv_num(*w),
                csv_num(*sg),
                csv_num(phase_loss_envelope(*w, tau_s))
            );
        }
    }
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crossing_is_interpolated_in_log_omega() {
        // σ = 1 everywhere: 2 sin(ωτ/2) = 1 at ωτ = π/3, i.e. ω = π/(3τ) (closed form).
        let tau = 0.5;
        let omega: Vec<f64> = (0..=400)
            .map(|k| 10f64.powf(-2.0 + k as f64 / 100.0))
            .collect();
        let sigma = vec![1.0; omega.len()];
        let w = first_crossing(&omega, &sigma, tau).expect("crosses");
        let exact = std::f64::consts::PI / (3.0 * tau);
        assert!((w - exact).abs() / exact < 1e-3, "{w} vs {exact}");
        // σ ≥ 2 never crosses (the envelope's maximum is 2, reached only at ωτ ≥ π, where the
        // test is g ≥ 0 with equality: keep σ strictly above).
        let high = vec![2.5; omega.len()];
        assert_eq!(first_crossing(&omega, &high, tau), None);
        // τ = 0: the envelope is 0, below any positive σ.
        assert_eq!(first_crossing(&omega, &sigma, 0.0), None);
    }

    #[test]
    fn y_range_holds_every_curve_up_to_the_cap() {
        let c1 = [[0.0, 1.2], [1.0, 3.1]];
        let c2 = [[0.0, 0.5]];
        let top = y_top(&[&c1, &c2]);
        assert!(top > 3.1 && top < 3.6, "{top}");
        assert!((y_top(&[&c2]) - 2.3).abs() < 1e-12);
        assert!((y_top(&[&[[0.0, 50.0]]]) - 4.6).abs() < 1e-12);
    }
}
