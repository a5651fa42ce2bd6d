//! Bode plots (Figs. 1–3): |α|, |q|, |q'| in dB and unwrapped phase in degrees against log ω,
//! open loop from δE and the classical and model-following closed loops from δ.

use egui_plot::{Legend, Line};

use super::{cell_size, csv_num, finite_points, log_omega_plot};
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

/// Draws magnitude (top row) and phase (bottom row) for each output (columns).
pub fn bode_ui(ui: &mut egui::Ui, s: &Studio, style: &ViewStyle) {
    let n = s.model.outputs.len().max(1);
    let (w, h) = cell_size(ui, n, 2);
    let sets = series(s, style);
    for row in 0..2 {
        ui.horizontal(|ui| {
            for (i, out) in s.model.outputs.iter().enumerate() {
                let unit = s.model.output_unit(i);
                let (id, ylabel) = if row == 0 {
                    (format!("bode_mag_{i}"), format!("|{out}| (dB re 1 {unit})"))
                } else {
                    (format!("bode_phase_{i}"), format!("phase {out} (deg)"))
                };
                let mut plot = log_omega_plot(&id, w, h)
                    .y_axis_label(ylabel)
                    .link_axis(egui::Id::unique("bode_x"), [true, false])
                    .link_cursor(egui::Id::unique("bode_x"), [true, false])
                    .label_formatter(move |pos| {
                        let p = match pos {
                            egui_plot::HoverPosition::NearDataPoint { position, .. } => position,
                            egui_plot::HoverPosition::Elsewhere { position } => position,
                        };
                        let unit = if row == 0 { "dB" } else { "deg" };
                        Some(format!(
                            "ω = {:.4} rad/s\n{:.2} {unit}",
                            10f64.powf(p.x),
                            p.y
                        ))
                    });
                if i == 0 && row == 0 {
                    plot = plot.legend(
                        Legend::default()
                            .text_style(egui::TextStyle::Small)
                            .position(egui_plot::Corner::LeftBottom),
                    );
                }
                plot.show(ui, |pu| {
                    for (name, set, color) in &sets {
                        let Some(fr) = set.get(i) else { continue };
                        let pts = finite_points(fr.omega_rad_s.iter().enumerate().map(|(k, w)| {
                            let y = if row == 0 {
                                fr.magnitude_db.get(k).copied().unwrap_or(f64::NAN)
                            } else {
                                fr.phase_rad.get(k).map_or(f64::NAN, |p| p.to_degrees())
                            };
                            (w.log10(), y)
                        }));
                        pu.line(Line::new(*name, pts).color(*color).width(style.line_width));
                    }
                });
            }
        });
    }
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
