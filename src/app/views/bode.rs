//! Bode plots (Figs. 1–3): |α|, |q|, |q'| in dB and unwrapped phase in degrees against log ω,
//! open loop from δE and the classical and model-following closed loops from δ. Each panel
//! has a title, round ticks (1–2–5 steps in dB, 15–30–45–90° in phase) and a hover readout
//! of the nearest curve's value; one legend above the panels names the curves.

use egui_plot::Line;

use super::legend::line_legend_ui;
use super::{cell_size, csv_num, finite_points, log_omega_plot, PlotId, ViewKind};
use crate::app::format::{num, signal_name};
use crate::app::state::ViewStyle;
use crate::core::design::pipeline::Studio;
use crate::core::lti::freq::FrequencyResponse;

fn series<'a>(
    s: &'a Studio,
    style: &ViewStyle,
) -> [(&'static str, &'a [FrequencyResponse], egui::Color32); 3] {
    [
        (
            "open loop (from δE)",
            &s.bode.open_loop,
            style.open_loop_color(),
        ),
        (
            "classical (from δ)",
            &s.bode.classical,
            style.classical_color(),
        ),
        (
            "model following (from δ)",
            &s.bode.model_following,
            style.mf_color(),
        ),
    ]
}

/// Draws magnitude (top row) and phase (bottom row) for each output (columns), each panel
/// titled, with one legend above them all — where the columns would be narrower than
/// [`min_panel_width`], a row per output instead (magnitude, phase); with a maximised panel
/// ([`ViewStyle::focus`], plot `row × outputs + output`) that one alone.
pub fn bode_ui(ui: &mut egui::Ui, s: &Studio, style: &ViewStyle) {
    let n = s.model.outputs.len().max(1);
    let sets = series(s, style);
    line_legend_ui(
        ui,
        sets.iter().map(|(name, _, color)| (*name, *color)),
        style.line_width,
    );
    if let Some(k) = super::focused(style, ViewKind::Bode).filter(|k| *k < 2 * n) {
        let (w, h) = cell_size(ui, 1, 1);
        bode_panel(ui, s, &sets, k / n, k % n, w, h, style);
        return;
    }
    let (w, h) = cell_size(ui, n, 2);
    if w >= min_panel_width(ui) || n == 1 {
        for row in 0..2 {
            ui.horizontal_top(|ui| {
                for i in 0..s.model.outputs.len() {
                    bode_panel(ui, s, &sets, row, i, w, h, style);
                }
            });
        }
        return;
    }
    // Too narrow for a column per output (its decades lose their labels): a row per output,
    // magnitude beside phase; the window scrolls.
    let (w, h) = cell_size(ui, 2, n);
    for i in 0..s.model.outputs.len() {
        ui.horizontal_top(|ui| {
            for row in 0..2 {
                bode_panel(ui, s, &sets, row, i, w, h, style);
            }
        });
    }
}

/// The least width (points) of a Bode panel in a column per output: eleven text rows (room
/// for the y tick labels, the axis title and a labelled decade every 2 or 4).
fn min_panel_width(ui: &egui::Ui) -> f32 {
    11.0 * ui.text_style_height(&egui::TextStyle::Body)
}

/// One titled panel (magnitude for `row` 0, phase for 1) of output `i` in a `w × h` cell.
#[allow(clippy::too_many_arguments)]
fn bode_panel(
    ui: &mut egui::Ui,
    s: &Studio,
    sets: &[(&'static str, &[FrequencyResponse], egui::Color32)],
    row: usize,
    i: usize,
    w: f32,
    h: f32,
    style: &ViewStyle,
) {
    let n = s.model.outputs.len().max(1);
    let title_h = super::panel_title_height(ui);
    let raw = s.model.outputs.get(i).map_or("y", |o| o.as_str());
    let unit = s.model.output_unit(i);
    let out = signal_name(raw);
    let (id, (title, short), ylabel, y_unit) = if row == 0 {
        (
            format!("bode_mag_{i}"),
            (format!("|{out}| magnitude"), format!("|{out}|")),
            format!("dB re 1 {unit}"),
            "dB",
        )
    } else {
        (
            format!("bode_phase_{i}"),
            (format!("{out} phase"), format!("∠{out}")),
            "deg".to_string(),
            "°",
        )
    };
    let name = format!(
        "bode_{}_{}",
        if row == 0 { "mag" } else { "phase" },
        super::file_stem(raw)
    );
    let curves: Vec<(String, Vec<[f64; 2]>)> = sets
        .iter()
        .filter_map(|(name, set, _)| {
            let fr = set.get(i)?;
            Some((
                (*name).to_string(),
                finite_points(fr.omega_rad_s.iter().enumerate().map(|(k, w)| {
                    let y = if row == 0 {
                        fr.magnitude_db.get(k).copied().unwrap_or(f64::NAN)
                    } else {
                        fr.phase_rad.get(k).map_or(f64::NAN, |p| p.to_degrees())
                    };
                    (w.log10(), y)
                })),
            ))
        })
        .collect();
    let hover = curves.clone();
    let plot = log_omega_plot(&id, w, (h - title_h).max(super::min_plot_height(ui)))
        .y_axis_label(ylabel)
        .y_grid_spacer(super::y_grid(ui, row == 1))
        .y_axis_formatter(super::y_ticks)
        .allow_scroll(false)
        .link_axis(egui::Id::unique("bode_x"), [true, false])
        .link_cursor(egui::Id::unique("bode_x"), [true, false])
        .label_formatter(move |pos| {
            hover_readout(
                &hover,
                pos,
                |x| format!("ω = {} rad/s", num(10f64.powf(x))),
                y_unit,
            )
        });
    let plot_id = PlotId::new(ViewKind::Bode, row * n + i);
    ui.allocate_ui(egui::vec2(w, h), |ui| {
        ui.set_width(w);
        ui.vertical(|ui| {
            super::panel_title(ui, plot_id, &[&title, &short], style);
            ui.add_space(0.4 * ui.text_style_height(&egui::TextStyle::Body));
            let shown = plot.show(ui, |pu| {
                for ((name, pts), (_, _, color)) in curves.into_iter().zip(sets) {
                    pu.line(Line::new(name, pts).color(*color).width(style.line_width));
                }
            });
            super::report_plot(ui.ctx(), plot_id, &name, shown.response.rect);
        });
    });
}

/// The hover text of a plot with named curves: the hovered curve's point, or else the
/// value of the curve nearest to the pointer at its x ([`super::nearest_curve`]).
pub fn hover_readout(
    curves: &[(String, Vec<[f64; 2]>)],
    pos: &egui_plot::HoverPosition<'_>,
    x_text: impl Fn(f64) -> String,
    y_unit: &str,
) -> Option<String> {
    let (name, x, v) = match pos {
        egui_plot::HoverPosition::NearDataPoint {
            plot_name,
            position,
            ..
        } if !plot_name.is_empty() => (plot_name.to_string(), position.x, position.y),
        egui_plot::HoverPosition::NearDataPoint { position, .. }
        | egui_plot::HoverPosition::Elsewhere { position } => {
            let (n, v) = super::nearest_curve(
                curves.iter().map(|(n, c)| (n.as_str(), c.as_slice())),
                position.x,
                position.y,
            )?;
            (n.to_string(), position.x, v)
        }
    };
    let sep = if y_unit == "°" { "" } else { " " };
    Some(format!("{name}\n{}\n{}{sep}{y_unit}", x_text(x), num(v)))
}

/// CSV: `response,output,omega_rad_s,magnitude_db,phase_deg`.
pub fn bode_csv(s: &Studio) -> String {
    let mut o = String::from("response,output,omega_rad_s,magnitude_db,phase_deg\n");
    for (name, set) in [
        ("open_loop_from_elevator", &s.bode.open_loop),
        ("classical_from_delta", &s.bode.classical),
        ("model_following_from_delta", &s.bode.model_following),
    ] {
        for (i, fr) in set.iter().enumerate() {
            let out = s.model.outputs.get(i).map_or("?", |x| x.as_str());
            for (k, w) in fr.omega_rad_s.iter().enumerate() {
                let m = fr.magnitude_db.get(k).copied().unwrap_or(f64::NAN);
                let p = fr.phase_rad.get(k).map_or(f64::NAN, |p| p.to_degrees());
                o += &format!(
                    "{name},{out},{},{},{}\n",
                    csv_num(*w),
                    csv_num(m),
                    csv_num(p)
                );
            }
        }
    }
    o
}
