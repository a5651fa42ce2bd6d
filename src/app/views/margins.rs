//! Margins beyond the σ bound (issue #14), for the three loops broken at the plant input
//! (classical, model-following state feedback, model following with the LTR compensator),
//! from [`crate::core::lti::margins`]:
//!
//! - a table of each loop's σ-bound τ_max beside its exact common-delay margin, its
//!   independent per-channel delay margin and its multiloop disk margin (Seiler, Packard &
//!   Gahinet 2020);
//! - the loop-at-a-time table: gain margins (low/high), phase margin, delay margin and disk
//!   margin of each input channel with the other loop closed (python-control's
//!   `stability_margins` conventions);
//! - the multiloop disk margin α(ω) against log ω, its minimum marked;
//! - the stability boundary in the (τ₁, τ₂) plane of independent delays, with the square
//!   max(τ₁, τ₂) < margin that is certified stable.
//!
//! The view is as tall as its content ([`super::ViewKind::is_tall`]).

use egui_plot::{Line, Plot, PlotPoint, Points, Text};

use super::legend::{legend_ui, Dash, Entry, Swatch};
use super::robustness::margins_of;
use super::table::Cell;
use super::{csv_num, finite_points, log_omega_plot, PlotId, ViewKind};
use crate::app::format::{num, signal_name};
use crate::app::state::ViewStyle;
use crate::core::design::pipeline::Studio;
use crate::core::lti::margins::{ChannelMargins, DiskMargin, LoopMargins};
use crate::core::lti::robustness::Robustness;

/// One loop of the view.
struct LoopRow<'a> {
    name: &'static str,
    /// The name in two lines (table cells).
    name2: &'static str,
    key: &'static str,
    sigma: &'a Robustness,
    margins: Option<&'a LoopMargins>,
    color: egui::Color32,
    dash: Dash,
}

fn loops<'a>(s: &'a Studio, style: &ViewStyle) -> [LoopRow<'a>; 3] {
    let m = &s.design.margins;
    [
        LoopRow {
            name: "classical",
            name2: "classical",
            key: "classical",
            sigma: &s.classical.robustness,
            margins: margins_of(&m.classical),
            color: style.classical_color(),
            dash: Dash::Solid,
        },
        LoopRow {
            name: "model following, state feedback",
            name2: "model following\nstate feedback",
            key: "model_following_state_feedback",
            sigma: &s.model_following.robustness_state_feedback,
            margins: margins_of(&m.state_feedback),
            color: style.open_loop_color(),
            dash: Dash::Dotted,
        },
        LoopRow {
            name: "model following, LTR",
            name2: "model following\nwith LTR",
            key: "model_following_ltr",
            sigma: &s.model_following.robustness,
            margins: margins_of(&m.ltr),
            color: style.mf_color(),
            dash: Dash::Solid,
        },
    ]
}

/// `value unit at f rad/s`, or `none` when there is no value.
fn at(v: Option<f64>, unit: &str, f: Option<f64>, none: &str) -> String {
    match v {
        None => none.to_string(),
        Some(v) => {
            let sep = if unit == "°" { "" } else { " " };
            match f {
                Some(f) if f.is_finite() && f > 0.0 => {
                    format!("{}{sep}{unit}\nat {} rad/s", num(v), num(f))
                }
                Some(0.0) => format!("{}{sep}{unit}\nat ω = 0", num(v)),
                Some(f) if f.is_infinite() => format!("{}{sep}{unit}\nat ω → ∞", num(v)),
                _ => format!("{}{sep}{unit}", num(v)),
            }
        }
    }
}

/// The disk margin in three lines: α, where, and the gain and phase it allows (balanced
/// skew: the gain margins are symmetric in dB).
fn disk_text(d: &DiskMargin) -> String {
    let freq = if d.freq_rad_s == 0.0 {
        "at ω = 0".to_string()
    } else if d.freq_rad_s.is_infinite() {
        "at ω → ∞".to_string()
    } else {
        format!("at {} rad/s", num(d.freq_rad_s))
    };
    let gm = d.gain_margin_db[1].map_or("∞".to_string(), num);
    format!(
        "α = {}\n{freq}\n±{gm} dB, ±{}°",
        num(d.alpha),
        num(d.phase_margin_deg)
    )
}

/// Draws the two tables and the two plots.
pub fn margins_ui(ui: &mut egui::Ui, s: &Studio, style: &ViewStyle) {
    let rows = loops(s, style);
    if let Some(i) = super::focused(style, ViewKind::Margins).filter(|i| *i < 2) {
        // The maximised plot alone, in the whole area.
        let (w, h) = super::cell_size(ui, 1, 1);
        ui.allocate_ui(egui::vec2(w, h), |ui| {
            ui.set_width(w);
            ui.vertical(|ui| {
                if i == 0 {
                    disk_plot(ui, &rows, w, h, style);
                } else {
                    delay_plane_plot(ui, s, &rows, w, h, style);
                }
            });
        });
        return;
    }
    // The width of the view (the grids below may widen the ui).
    let full_w = ui.available_width();
    ui.label(egui::RichText::new("Margins at the plant input, beyond the σ bound").strong());
    ui.label(
        egui::RichText::new(
            "τ_max (σ bound) holds for every complex perturbation of its size; the exact \
             margins hold for a delay (common or per channel) or a gain/phase change only.",
        )
        .weak(),
    );
    let summary: Vec<Vec<Cell>> = rows.iter().map(summary_row).collect();
    super::table::table_ui(ui, "margins_summary", &SUMMARY_HEADERS, &summary, 1);
    ui.add_space(0.5 * ui.text_style_height(&egui::TextStyle::Body));
    ui.label(egui::RichText::new("Loop at a time (the other channel closed)").strong());
    let channels: Vec<Vec<Cell>> = rows
        .iter()
        .filter_map(|r| Some((r, r.margins?)))
        .flat_map(|(r, m)| m.loop_at_a_time.iter().map(move |c| channel_row(s, r, c)))
        .collect();
    super::table::table_ui(ui, "margins_loop_at_a_time", &CHANNEL_HEADERS, &channels, 1);
    ui.add_space(0.5 * ui.text_style_height(&egui::TextStyle::Body));
    // The rest of the window (a finite available height: the snapshot, and the window's
    // scroll area), between 16 and 40 text rows.
    let row = ui.text_style_height(&egui::TextStyle::Body);
    let avail_h = ui.available_height();
    let plot_h = if avail_h.is_finite() {
        (avail_h - row).clamp(16.0 * row, 40.0 * row)
    } else {
        16.0 * row
    };
    let gap = ui.spacing().item_spacing.x;
    let side = (full_w - gap) / 2.0 >= super::MIN_PANEL_WIDTH;
    let w = if side {
        ((full_w - gap) / 2.0).floor()
    } else {
        full_w.floor()
    };
    let plots = |ui: &mut egui::Ui, which: usize| {
        ui.allocate_ui(egui::vec2(w, plot_h), |ui| {
            ui.set_width(w);
            ui.vertical(|ui| {
                if which == 0 {
                    disk_plot(ui, &rows, w, plot_h, style);
                } else {
                    delay_plane_plot(ui, s, &rows, w, plot_h, style);
                }
            });
        });
    };
    if side {
        ui.horizontal_top(|ui| {
            plots(ui, 0);
            plots(ui, 1);
        });
    } else {
        plots(ui, 0);
        plots(ui, 1);
    }
}

/// The columns of the summary table.
const SUMMARY_HEADERS: [&str; 5] = [
    "loop",
    "σ bound\nτ_max",
    "exact\ncommon delay",
    "independent\ndelays",
    "multiloop\ndisk margin",
];

/// The columns of the loop-at-a-time table.
const CHANNEL_HEADERS: [&str; 6] = [
    "loop · input",
    "gain margin\nlow",
    "gain margin\nhigh",
    "phase\nmargin",
    "delay\nmargin",
    "disk\nmargin",
];

/// One loop's row of the summary table.
fn summary_row(r: &LoopRow<'_>) -> Vec<Cell> {
    let mut row = vec![
        Cell::colored(r.color, r.name2),
        Cell::text(at(
            r.sigma.tau_max_s,
            "s",
            r.sigma.tau_max_freq_rad_s,
            "unbounded",
        )),
    ];
    match r.margins {
        None => row.extend((0..3).map(|_| Cell::text("unstable"))),
        Some(m) => {
            row.push(Cell::text(match m.delay.tau_s {
                Some(t) => at(Some(t), "s", m.delay.freq_rad_s, ""),
                None => format!(
                    "unbounded\nmax |λ(L)| = {}",
                    num(m.delay.max_abs_eigenvalue)
                ),
            }));
            row.push(Cell::text(match &m.independent {
                None => "— (not 2 inputs)".to_string(),
                Some(ind) => match (ind.tau_s, ind.tau_pair_s) {
                    (Some(t), Some([t1, t2])) => {
                        format!("{} s\nτ₁ {} s\nτ₂ {} s", num(t), num(t1), num(t2))
                    }
                    (Some(t), None) => format!("{} s", num(t)),
                    (None, _) => "unbounded".to_string(),
                },
            }));
            row.push(Cell::text(disk_text(&m.disk)));
        }
    }
    row
}

/// One channel's row of the loop-at-a-time table.
fn channel_row(s: &Studio, r: &LoopRow<'_>, c: &ChannelMargins) -> Vec<Cell> {
    let input = s
        .model
        .inputs
        .get(c.channel)
        .map_or_else(|| format!("input {}", c.channel + 1), |n| signal_name(n));
    vec![
        Cell::colored(r.color, format!("{} · {input}", r.name2)),
        Cell::text(at(
            c.gain_margin_low_db,
            "dB",
            c.gain_margin_low_freq_rad_s,
            "none (to 0)",
        )),
        Cell::text(at(
            c.gain_margin_high_db,
            "dB",
            c.gain_margin_high_freq_rad_s,
            "unbounded",
        )),
        Cell::text(at(
            c.phase_margin_deg,
            "°",
            c.phase_margin_freq_rad_s,
            "no crossover",
        )),
        Cell::text(at(
            c.delay_margin_s,
            "s",
            c.delay_margin_freq_rad_s,
            "unbounded",
        )),
        Cell::text(disk_text(&c.disk)),
    ]
}

/// The multiloop disk margin α(ω) of every stable loop, its minimum marked.
fn disk_plot(ui: &mut egui::Ui, rows: &[LoopRow<'_>], w: f32, h: f32, style: &ViewStyle) {
    let id = PlotId::new(ViewKind::Margins, 0);
    super::panel_title(
        ui,
        id,
        &["Multiloop disk margin α(ω)", "Disk margin α(ω)"],
        style,
    );
    let entries: Vec<Entry> = rows
        .iter()
        .filter(|r| r.margins.is_some())
        .map(|r| {
            Entry::new(
                Swatch::Line {
                    color: r.color,
                    width: style.line_width,
                    dash: r.dash,
                },
                r.name,
            )
        })
        .collect();
    legend_ui(ui, &entries);
    let (lo, hi) = super::marked_range(
        rows.iter()
            .filter_map(|r| r.margins.map(|m| m.disk.freq_rad_s)),
    );
    // Dotted curves last, so that they show on a solid one they coincide with.
    let mut order: Vec<&LoopRow<'_>> = rows.iter().collect();
    order.sort_by_key(|r| r.dash != Dash::Solid);
    let curves: Vec<(String, Vec<[f64; 2]>, &LoopRow<'_>)> = order
        .into_iter()
        .filter_map(|r| {
            let m = r.margins?;
            let pts = finite_points(
                m.omega_rad_s
                    .iter()
                    .zip(&m.disk_alpha)
                    .filter(|(w, _)| **w >= lo && **w <= hi)
                    .map(|(w, a)| (w.log10(), *a)),
            );
            Some((r.name.to_string(), pts, r))
        })
        .collect();
    let top = curves
        .iter()
        .flat_map(|c| c.1.iter().map(|p| p[1]))
        .fold(2.0f64, f64::max)
        .min(4.0)
        * 1.15;
    let used = ui.min_rect().height();
    let hover: Vec<(String, Vec<[f64; 2]>)> =
        curves.iter().map(|c| (c.0.clone(), c.1.clone())).collect();
    let shown = log_omega_plot("disk_alpha", w, (h - used).max(100.0))
        .y_axis_label("disk margin α")
        .default_x_bounds(lo.log10(), hi.log10())
        .default_y_bounds(0.0, top)
        .y_grid_spacer(super::y_grid(ui, false))
        .y_axis_formatter(super::y_ticks)
        .allow_scroll(false)
        .label_formatter(move |pos| {
            super::bode::hover_readout(
                &hover,
                pos,
                |x| format!("ω = {} rad/s", num(10f64.powf(x))),
                "",
            )
        })
        .show(ui, |pu| {
            for (name, pts, r) in &curves {
                // Dotted thinner, so that a solid curve under it still shows.
                let width = if r.dash == Dash::Solid {
                    style.line_width
                } else {
                    0.6 * style.line_width
                };
                pu.line(
                    Line::new(name.clone(), pts.clone())
                        .color(r.color)
                        .width(width)
                        .style(r.dash.line_style()),
                );
                if let Some(m) = r.margins {
                    let f = m.disk.freq_rad_s;
                    if f.is_finite() && f > 0.0 && f >= lo && f <= hi && m.disk.alpha <= top {
                        pu.points(
                            Points::new(format!("{name} minimum"), vec![[f.log10(), m.disk.alpha]])
                                .radius(style.marker_radius)
                                .color(r.color),
                        );
                    }
                }
            }
        });
    super::report_plot(ui.ctx(), id, "margins_disk_alpha", shown.response.rect);
}

/// The (τ₁, τ₂) plane: the stability boundary of each stable two-input loop and the square
/// max(τ₁, τ₂) < its independent-delay margin.
fn delay_plane_plot(
    ui: &mut egui::Ui,
    s: &Studio,
    rows: &[LoopRow<'_>],
    w: f32,
    h: f32,
    style: &ViewStyle,
) {
    let id = PlotId::new(ViewKind::Margins, 1);
    super::panel_title(
        ui,
        id,
        &[
            "Independent delays: stability boundary",
            "Independent delays",
        ],
        style,
    );
    let bounded: Vec<f64> = rows
        .iter()
        .filter_map(|r| r.margins?.independent.as_ref()?.tau_s)
        .collect();
    // Twice the largest finite margin (the region around every square), else 1 s.
    let limit = bounded.iter().copied().fold(0.0f64, f64::max) * 2.0;
    let limit = if limit > 0.0 { limit } else { 1.0 };
    let mut entries = Vec::new();
    let mut sets = Vec::new();
    for r in rows {
        let Some(ind) = r.margins.and_then(|m| m.independent.as_ref()) else {
            continue;
        };
        let pts: Vec<[f64; 2]> = ind.boundary_within(limit);
        if let Some(t) = ind.tau_s {
            entries.push(Entry::new(
                Swatch::Dot(r.color),
                format!("{}: max(τ₁, τ₂) < {} s stable", r.name, num(t)),
            ));
        }
        sets.push((r, pts, ind.tau_s, ind.tau_pair_s));
    }
    let any_boundary = sets.iter().any(|s| !s.1.is_empty());
    if entries.is_empty() {
        ui.label(format!(
            "no pair of delays in [0, {} s]² destabilises these loops",
            num(limit)
        ));
    } else {
        legend_ui(ui, &entries);
    }
    let name = |i: usize| {
        s.model
            .inputs
            .get(i)
            .map_or_else(|| format!("input {}", i + 1), |n| signal_name(n))
    };
    let used = ui.min_rect().height();
    let shown = Plot::new("delay_plane")
        .width(w)
        .height((h - used).max(100.0))
        .x_axis_label(format!("τ₁ at {} (s)", name(0)))
        .y_axis_label(format!("τ₂ at {} (s)", name(1)))
        .default_x_bounds(0.0, limit)
        .default_y_bounds(0.0, limit)
        .x_grid_spacer(super::x_grid(ui))
        .y_grid_spacer(super::y_grid(ui, false))
        .x_axis_formatter(super::x_ticks)
        .y_axis_formatter(super::y_ticks)
        .allow_scroll(false)
        .label_formatter(|pos| {
            let (name, p) = match pos {
                egui_plot::HoverPosition::NearDataPoint {
                    plot_name,
                    position,
                    ..
                } => (plot_name.to_string(), *position),
                egui_plot::HoverPosition::Elsewhere { position } => (String::new(), *position),
            };
            let head = if name.is_empty() {
                String::new()
            } else {
                format!("{name}\n")
            };
            Some(format!("{head}τ₁ = {} s\nτ₂ = {} s", num(p.x), num(p.y)))
        })
        .show(ui, |pu| {
            for (r, pts, tau, pair) in &sets {
                if !pts.is_empty() {
                    pu.points(
                        Points::new(format!("{} boundary", r.name), pts.clone())
                            .radius(0.35 * style.marker_radius)
                            .color(r.color),
                    );
                }
                if let Some(t) = tau {
                    pu.line(
                        Line::new(
                            format!("{} stable square", r.name),
                            vec![[*t, 0.0], [*t, *t], [0.0, *t]],
                        )
                        .color(r.color)
                        .width(style.line_width)
                        .style(Dash::Dashed.line_style()),
                    );
                }
                if let Some([t1, t2]) = pair {
                    pu.points(
                        Points::new(format!("{} critical pair", r.name), vec![[*t1, *t2]])
                            .shape(egui_plot::MarkerShape::Diamond)
                            .radius(style.marker_radius + 1.5)
                            .color(r.color),
                    );
                }
            }
            if !any_boundary {
                pu.text(
                    Text::new(
                        "",
                        PlotPoint::new(0.5 * limit, 0.5 * limit),
                        "stable throughout",
                    )
                    .color(style.guide_label_color()),
                );
            }
        });
    super::report_plot(ui.ctx(), id, "margins_delay_plane", shown.response.rect);
}

/// CSV, long form `loop,quantity,x,y`: the scalar margins (`x` the value, `y` its frequency
/// in rad/s), `disk_alpha` rows (`x` = ω in rad/s, `y` = α) and `boundary_tau_s` rows (the
/// (τ₁, τ₂) boundary points within 2 s, in s).
pub fn margins_csv(s: &Studio) -> String {
    let style = ViewStyle::new(false);
    let mut o = String::from("loop,quantity,x,y\n");
    let opt = |v: Option<f64>| v.map_or(String::new(), csv_num);
    for r in loops(s, &style) {
        let k = r.key;
        o += &format!(
            "{k},sigma_bound_tau_max_s,{},{}\n",
            opt(r.sigma.tau_max_s),
            opt(r.sigma.tau_max_freq_rad_s)
        );
        let Some(m) = r.margins else {
            o += &format!("{k},unstable,,\n");
            continue;
        };
        o += &format!(
            "{k},delay_margin_s,{},{}\n",
            opt(m.delay.tau_s),
            opt(m.delay.freq_rad_s)
        );
        if let Some(ind) = &m.independent {
            o += &format!(
                "{k},independent_delay_margin_s,{},{}\n",
                opt(ind.tau_s),
                opt(ind.freq_rad_s)
            );
        }
        o += &format!(
            "{k},disk_alpha_min,{},{}\n",
            csv_num(m.disk.alpha),
            csv_num(m.disk.freq_rad_s)
        );
        for c in &m.loop_at_a_time {
            let i = c.channel + 1;
            for (q, v, f) in [
                (
                    "gain_margin_low_db",
                    c.gain_margin_low_db,
                    c.gain_margin_low_freq_rad_s,
                ),
                (
                    "gain_margin_high_db",
                    c.gain_margin_high_db,
                    c.gain_margin_high_freq_rad_s,
                ),
                (
                    "phase_margin_deg",
                    c.phase_margin_deg,
                    c.phase_margin_freq_rad_s,
                ),
                (
                    "delay_margin_s",
                    c.delay_margin_s,
                    c.delay_margin_freq_rad_s,
                ),
                ("disk_alpha", Some(c.disk.alpha), Some(c.disk.freq_rad_s)),
            ] {
                o += &format!("{k},channel{i}_{q},{},{}\n", opt(v), opt(f));
            }
        }
        for (w, a) in m.omega_rad_s.iter().zip(&m.disk_alpha) {
            o += &format!("{k},disk_alpha,{},{}\n", csv_num(*w), csv_num(*a));
        }
        if let Some(ind) = &m.independent {
            for [t1, t2] in ind.boundary_within(2.0) {
                o += &format!("{k},boundary_tau_s,{},{}\n", csv_num(t1), csv_num(t2));
            }
        }
    }
    o
}
