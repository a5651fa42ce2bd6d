//! Robustness (Figs. 11–12): σ_min[I + (KG)^-1] against log ω for both designs, the Eq. 30
//! analytical approximation (dashed), the phase-loss envelope |e^(−jωτ) − 1| for the current τ,
//! and τ_max with its binding frequency.

use egui_plot::{Legend, Line, LineStyle, Points, VLine};

use super::{cell_size, csv_num, finite_points, log_omega_plot};
use crate::app::state::ViewStyle;
use crate::core::design::analytic::SigmaApprox;
use crate::core::design::pipeline::Studio;
use crate::core::lti::robustness::{phase_loss_envelope, Robustness};

struct Panel<'a> {
    id: &'static str,
    title: &'static str,
    rob: &'a Robustness,
    extra: Option<(&'static str, &'a Robustness)>,
    approx: &'a SigmaApprox,
    color: egui::Color32,
}

/// Draws one σ_min plot per design.
pub fn robustness_ui(ui: &mut egui::Ui, s: &Studio, tau_s: f64, style: &ViewStyle) {
    let panels = [
        Panel {
            id: "sigma_classical",
            title: "Classical design (Fig. 11)",
            rob: &s.classical.robustness,
            extra: None,
            approx: &s.classical.analytic,
            color: style.classical_color(),
        },
        Panel {
            id: "sigma_mf",
            title: "Model following with LTR (Fig. 12)",
            rob: &s.model_following.robustness,
            extra: Some((
                "state feedback Kx(sI−A)^-1 B",
                &s.model_following.robustness_state_feedback,
            )),
            approx: &s.model_following.analytic,
            color: style.mf_color(),
        },
    ];
    let title_h =
        2.0 * (ui.text_style_height(&egui::TextStyle::Body) + ui.spacing().item_spacing.y);
    let (w, h) = cell_size(ui, 2, 1);
    let h = (h - title_h).max(60.0);
    ui.horizontal(|ui| {
        for p in &panels {
            ui.vertical(|ui| {
                ui.label(egui::RichText::new(p.title).strong());
                let tau = match (p.rob.tau_max_s, p.rob.tau_max_freq_rad_s) {
                    (Some(t), Some(f)) => format!("τ_max = {t:.4} s (binding at {f:.3} rad/s)"),
                    _ => "τ_max: no delay bound (σ_min ≥ 2 or unstable)".to_string(),
                };
                ui.label(if p.rob.sigma_min_min.is_finite() {
                    format!(
                        "min σ = {:.4} at {:.3} rad/s; {tau}",
                        p.rob.sigma_min_min, p.rob.sigma_min_freq_rad_s
                    )
                } else {
                    format!("min σ unbounded (zero loop gain); {tau}")
                });
                sigma_plot(ui, p, tau_s, w, h, style);
            });
        }
    });
}

/// The plotted frequency range: the paper's 0.01–100 rad/s (Figs. 11–12), widened to show
/// the binding frequencies of σ_min and τ_max (×3 either side) when they lie outside it; the
/// sweep itself covers the loop-derived range (see `core::lti::robustness::analyze`).
fn plot_range(r: &Robustness) -> (f64, f64) {
    let (mut lo, mut hi) = crate::core::lti::freq::OMEGA_RANGE_RAD_S;
    for f in [
        r.sigma_min_freq_rad_s,
        r.tau_max_freq_rad_s.unwrap_or(f64::NAN),
    ] {
        if f.is_finite() && f > 0.0 {
            lo = lo.min(f / 3.0);
            hi = hi.max(3.0 * f);
        }
    }
    (lo, hi)
}

fn sigma_plot(ui: &mut egui::Ui, p: &Panel<'_>, tau_s: f64, w: f32, h: f32, style: &ViewStyle) {
    let plot = log_omega_plot(p.id, w, h)
        .y_axis_label("σ_min[I + (KG)^-1]")
        .default_y_bounds(0.0, 3.0)
        .legend(
            Legend::default()
                .text_style(egui::TextStyle::Small)
                .position(egui_plot::Corner::LeftTop),
        )
        .label_formatter(|pos| {
            let q = match pos {
                egui_plot::HoverPosition::NearDataPoint { position, .. } => position,
                egui_plot::HoverPosition::Elsewhere { position } => position,
            };
            Some(format!("ω = {:.4} rad/s\nσ = {:.4}", 10f64.powf(q.x), q.y))
        });
    let (w_lo, w_hi) = plot_range(p.rob);
    let shown = move |w: &f64| *w >= w_lo && *w <= w_hi;
    plot.show(ui, |pu| {
        let line = |r: &Robustness| {
            finite_points(
                r.omega_rad_s
                    .iter()
                    .zip(&r.sigma_min)
                    .filter(|(w, _)| shown(w))
                    .map(|(w, s)| (w.log10(), *s)),
            )
        };
        pu.line(
            Line::new("σ_min (exact)", line(p.rob))
                .color(p.color)
                .width(style.line_width),
        );
        if let Some((name, r)) = p.extra {
            pu.line(
                Line::new(name, line(r))
                    .color(style.open_loop_color())
                    .width(style.line_width * 0.8),
            );
        }
        let a = p.approx;
        pu.line(
            Line::new(
                "Eq. 30 approximation",
                finite_points(
                    a.omega_rad_s
                        .iter()
                        .zip(&a.approx)
                        .map(|(w, s)| (w.log10(), *s)),
                ),
            )
            .color(p.color)
            .width(style.line_width)
            .style(LineStyle::dashed_loose()),
        );
        pu.line(
            Line::new(
                format!("|e^(−jωτ) − 1|, τ = {tau_s:.3} s"),
                finite_points(
                    p.rob
                        .omega_rad_s
                        .iter()
                        .filter(|w| shown(w))
                        .map(|w| (w.log10(), phase_loss_envelope(*w, tau_s))),
                ),
            )
            .color(style.guide_color())
            .width(style.line_width),
        );
        if let (Some(t), Some(f)) = (p.rob.tau_max_s, p.rob.tau_max_freq_rad_s) {
            pu.vline(
                VLine::new(format!("τ_max = {t:.3} s binds here"), f.log10())
                    .color(p.color)
                    .style(LineStyle::dotted_dense()),
            );
            pu.points(
                Points::new("", vec![[f.log10(), phase_loss_envelope(f, t)]])
                    .radius(style.marker_radius)
                    .color(p.color),
            );
        }
    });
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
