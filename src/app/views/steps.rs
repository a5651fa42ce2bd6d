//! Step responses of α, q, q' to a unit pilot input δ (closed loops) and to a unit elevator
//! step (open loop).

use egui_plot::{Legend, Line, Plot};

use super::{cell_size, csv_num, finite_points};
use crate::app::state::ViewStyle;
use crate::core::design::pipeline::Studio;
use crate::core::lti::step::StepResponse;

/// Draws one plot per output.
pub fn steps_ui(ui: &mut egui::Ui, s: &Studio, style: &ViewStyle) {
    let n = s.model.outputs.len().max(1);
    let (w, h) = cell_size(ui, n, 1);
    let sets: [(&str, &StepResponse, egui::Color32); 3] = [
        (
            "open loop (unit δE)",
            &s.steps.open_loop,
            style.open_loop_color(),
        ),
        (
            "classical (unit δ)",
            &s.steps.classical,
            style.classical_color(),
        ),
        (
            "model following (unit δ)",
            &s.steps.model_following,
            style.mf_color(),
        ),
    ];
    ui.horizontal(|ui| {
        for (i, out) in s.model.outputs.iter().enumerate() {
            let unit = s.model.output_unit(i).to_string();
            let mut plot = Plot::new(format!("step_{i}"))
                .width(w)
                .height(h)
                .x_axis_label("t (s)")
                .y_axis_label(format!("{out} ({unit} per unit input)"))
                .link_axis(egui::Id::unique("steps_x"), [true, false])
                .label_formatter(move |pos| {
                    let p = match pos {
                        egui_plot::HoverPosition::NearDataPoint { position, .. } => position,
                        egui_plot::HoverPosition::Elsewhere { position } => position,
                    };
                    Some(format!("t = {:.2} s\n{:.4} {unit}", p.x, p.y))
                });
            if i == 0 {
                plot = plot.legend(
                    Legend::default()
                        .text_style(egui::TextStyle::Small)
                        .position(egui_plot::Corner::RightBottom),
                );
            }
            plot.show(ui, |pu| {
                for (name, sr, color) in &sets {
                    let Some(y) = sr.outputs.get(i) else { continue };
                    let pts = finite_points(sr.time_s.iter().copied().zip(y.iter().copied()));
                    pu.line(Line::new(*name, pts).color(*color).width(style.line_width));
                }
            });
        }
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
