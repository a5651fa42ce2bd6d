//! Step responses of α, q, q′ to a unit pilot input δ (closed loops) and to a unit elevator
//! step (open loop), titled panels with round ticks and a hover readout of the nearest
//! curve, and the step characteristics of every curve ([`step_infos`]: rise time, overshoot,
//! settling time, steady state, python-control's definitions).

use egui_plot::{Line, Plot};

use super::bode::hover_readout;
use super::legend::line_legend_ui;
use super::table::Cell;
use super::{csv_num, finite_points, PlotId, ViewKind};
use crate::app::format::{num, signal_name};
use crate::app::state::ViewStyle;
use crate::core::design::pipeline::Studio;
use crate::core::lti::statespace::StateSpace;
use crate::core::lti::step::{step_infos, StepInfo, StepResponse};

/// The responses drawn: name, response, system (for the DC gain), colour.
fn sets<'a>(
    s: &'a Studio,
    style: &ViewStyle,
) -> [(
    &'static str,
    &'a StepResponse,
    &'a StateSpace,
    egui::Color32,
); 3] {
    [
        (
            "open loop (unit δE)",
            &s.steps.open_loop,
            &s.plant.sys,
            style.open_loop_color(),
        ),
        (
            "classical (unit δ)",
            &s.steps.classical,
            &s.classical.closed_loop,
            style.classical_color(),
        ),
        (
            "model following (unit δ)",
            &s.steps.model_following,
            &s.model_following.closed_loop,
            style.mf_color(),
        ),
    ]
}

/// Draws one titled plot per output, a legend above them and the step characteristics of
/// every curve below.
pub fn steps_ui(ui: &mut egui::Ui, s: &Studio, style: &ViewStyle) {
    let n = s.model.outputs.len().max(1);
    let sets = sets(s, style);
    line_legend_ui(
        ui,
        sets.iter().map(|(name, _, _, color)| (*name, *color)),
        style.line_width,
    );
    let infos: Vec<Vec<Option<StepInfo>>> = sets
        .iter()
        .map(|(_, r, sys, _)| step_infos(sys, 0, r))
        .collect();
    let rows = step_info_rows(s, &sets, &infos);
    let row_h = ui.text_style_height(&egui::TextStyle::Body) + 2.0 * ui.spacing().item_spacing.y;
    let lines = super::table::lines(ui, &STEP_INFO_HEADERS, &rows);
    let table_h = row_h * lines as f32 + ui.spacing().item_spacing.y * 4.0;
    let avail = ui.available_size();
    let gap = ui.spacing().item_spacing.x;
    let focus = super::focused(style, ViewKind::Steps).filter(|i| *i < s.model.outputs.len());
    if let Some(i) = focus {
        // The maximised panel alone: the whole area, no table.
        let w = avail.x.floor().max(80.0);
        let h = avail.y.floor().max(120.0);
        step_panel(ui, s, &sets, i, w, h, style);
        return;
    }
    let w = ((avail.x - gap * (n as f32 - 1.0)) / n as f32)
        .floor()
        .max(80.0);
    let title_h = super::panel_title_height(ui);
    let h = (avail.y - table_h).max(super::min_plot_height(ui) + title_h);
    ui.horizontal_top(|ui| {
        for i in 0..s.model.outputs.len() {
            step_panel(ui, s, &sets, i, w, h, style);
        }
    });
    super::table::table_ui(ui, "step_info", &STEP_INFO_HEADERS, &rows, 2);
}

/// The columns of the step-characteristics table.
const STEP_INFO_HEADERS: [&str; 6] = [
    "response",
    "output",
    "rise time\n10–90 %",
    "overshoot",
    "settling\ntime (2 %)",
    "steady\nstate",
];

/// A peak this many times the steady state makes the overshoot (in % of the steady state)
/// say nothing useful: the response is mostly transient (q′ settles near zero).
pub const OVERSHOOT_PEAK_RATIO: f64 = 10.0;

/// The overshoot cell: `12.3 %`, or, for a response whose peak is more than
/// [`OVERSHOOT_PEAK_RATIO`] times its steady state, the ratio instead (python-control's
/// overshoot of such a response reads thousands of per cent; `report --json` keeps it).
fn overshoot_text(si: &StepInfo) -> String {
    let ratio = si.peak / si.steady_state.abs();
    if ratio > OVERSHOOT_PEAK_RATIO {
        format!("— (peak {ratio:.0}× final)")
    } else {
        format!("{} %", num(si.overshoot_pct))
    }
}

/// The rows of the step-characteristics table: one per response and output.
fn step_info_rows(
    s: &Studio,
    sets: &[(&'static str, &StepResponse, &StateSpace, egui::Color32)],
    infos: &[Vec<Option<StepInfo>>],
) -> Vec<Vec<Cell>> {
    let mut rows = Vec::new();
    for ((name, _, _, color), info) in sets.iter().zip(infos) {
        for (i, out) in s.model.outputs.iter().enumerate() {
            let unit = s.model.output_unit(i);
            // The legend above says what the input is ("(unit δ)").
            let short = name.split(" (").next().unwrap_or(name);
            let mut row = vec![Cell::colored(*color, short), Cell::text(signal_name(out))];
            match info.get(i).copied().flatten() {
                Some(si) => {
                    let t = |v: Option<f64>| {
                        v.map_or("not within 10 s".to_string(), |t| format!("{} s", num(t)))
                    };
                    row.push(Cell::text(t(si.rise_time_s)));
                    row.push(Cell::text(overshoot_text(&si)));
                    row.push(Cell::text(t(si.settling_time_s)));
                    row.push(Cell::text(format!("{} {unit}", num(si.steady_state))));
                }
                None => {
                    for t in ["—", "—", "—", "no steady state"] {
                        row.push(Cell::text(t));
                    }
                }
            }
            rows.push(row);
        }
    }
    rows
}

/// The titled step-response panel of output `i` (plot `i` of the view) in a `w × h` cell.
fn step_panel(
    ui: &mut egui::Ui,
    s: &Studio,
    sets: &[(&'static str, &StepResponse, &StateSpace, egui::Color32)],
    i: usize,
    w: f32,
    h: f32,
    style: &ViewStyle,
) {
    let title_h = super::panel_title_height(ui);
    let (t0, t1) = super::time_bounds(s.steps.classical.time_s.last().copied().unwrap_or(1.0));
    let raw = s.model.outputs.get(i).map_or("y", |o| o.as_str());
    let unit = s.model.output_unit(i).to_string();
    let out = signal_name(raw);
    let curves: Vec<(String, Vec<[f64; 2]>)> = sets
        .iter()
        .filter_map(|(name, sr, _, _)| {
            let y = sr.outputs.get(i)?;
            Some((
                (*name).to_string(),
                finite_points(sr.time_s.iter().copied().zip(y.iter().copied())),
            ))
        })
        .collect();
    let hover = curves.clone();
    let hover_unit = unit.clone();
    let plot_h = (h - title_h).max(super::min_plot_height(ui));
    // Along the frame: the plot less its x axis (about two rows).
    let y_label = super::fitted_axis_label(
        ui,
        &[format!("{unit} per unit input"), unit.clone()],
        plot_h - 2.5 * ui.text_style_height(&egui::TextStyle::Body),
    );
    let plot = Plot::new(format!("step_{i}"))
        .width(w)
        .height(plot_h)
        .x_axis_label("t (s)")
        .y_axis_label(y_label)
        .default_x_bounds(t0, t1)
        .x_grid_spacer(super::x_grid(ui))
        .y_grid_spacer(super::y_grid(ui, false))
        .x_axis_formatter(super::x_ticks)
        .y_axis_formatter(super::y_ticks)
        .allow_scroll(false)
        .link_axis(egui::Id::unique("steps_x"), [true, false])
        .label_formatter(move |pos| {
            hover_readout(&hover, pos, |x| format!("t = {} s", num(x)), &hover_unit)
        });
    let id = PlotId::new(ViewKind::Steps, i);
    ui.allocate_ui(egui::vec2(w, h), |ui| {
        ui.set_width(w);
        ui.vertical(|ui| {
            super::panel_title(
                ui,
                id,
                &[
                    &format!("{out} step response"),
                    &format!("{out} step"),
                    &out,
                ],
                style,
            );
            ui.add_space(0.4 * ui.text_style_height(&egui::TextStyle::Body));
            let shown = plot.show(ui, |pu| {
                for ((name, pts), (_, _, _, color)) in curves.into_iter().zip(sets) {
                    pu.line(Line::new(name, pts).color(*color).width(style.line_width));
                }
            });
            let name = format!("steps_{}", super::file_stem(raw));
            super::report_plot(ui.ctx(), id, &name, shown.response.rect);
        });
    });
}

/// CSV: `t_s` and one column per response and output.
pub fn steps_csv(s: &Studio) -> String {
    let sets = [
        ("open_loop", &s.steps.open_loop),
        ("classical", &s.steps.classical),
        ("model_following", &s.steps.model_following),
    ];
    let mut o = String::from("t_s");
    for (name, _) in &sets {
        for out in &s.model.outputs {
            o += &format!(",{name}_{out}");
        }
    }
    o.push('\n');
    for (k, t) in s.steps.classical.time_s.iter().enumerate() {
        o += &csv_num(*t);
        for (_, sr) in &sets {
            for i in 0..s.model.outputs.len() {
                let v = sr
                    .outputs
                    .get(i)
                    .and_then(|y| y.get(k))
                    .copied()
                    .unwrap_or(f64::NAN);
                o.push(',');
                o += &csv_num(v);
            }
        }
        o.push('\n');
    }
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    fn info(steady_state: f64, peak: f64, overshoot_pct: f64) -> StepInfo {
        StepInfo {
            steady_state,
            rise_time_s: Some(0.5),
            settling_time_s: Some(2.0),
            overshoot_pct,
            peak,
            peak_time_s: 0.4,
        }
    }

    /// An ordinary overshoot reads in per cent; a response mostly transient (peak ≫ steady
    /// state, the paper's q′ with its 4090 %) reads as the peak ratio instead.
    #[test]
    fn overshoot_of_a_mostly_transient_response_reads_as_its_peak_ratio() {
        assert_eq!(overshoot_text(&info(1.0, 1.2, 20.0)), "20 %");
        assert_eq!(overshoot_text(&info(-0.5, 0.6, 20.0)), "20 %");
        let t = overshoot_text(&info(0.01, 0.419, 4090.0));
        assert_eq!(t, "— (peak 42× final)");
        assert!(!t.contains('%'), "{t}");
    }
}
