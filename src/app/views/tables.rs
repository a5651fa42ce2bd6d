//! Tables: Table 2 (open loop) and Table 3 (both closed loops) in ZPK form, modes (ωn, ζ),
//! ψG, ψK, τ_max, the Eq. 33/42 forms and the Eq. 37–38 terms, each beside the paper's
//! printed value (the report text of the same computation).

use super::csv_num;
use crate::app::state::ViewStyle;
use crate::app::worker::Computed;
use crate::core::design::pipeline::Studio;
use crate::core::design::plant::Mode;
use crate::core::lti::linalg::C64;
use crate::core::lti::robustness::phase_loss_envelope;

/// Draws the summary grid and the full monospace report.
pub fn tables_ui(ui: &mut egui::Ui, c: &Computed, tau_s: f64, _style: &ViewStyle) {
    let s = &c.studio;
    let paper = |k: &str| s.model.paper_value(k).unwrap_or("—").to_string();
    egui::Grid::new("tables_summary")
        .striped(true)
        .num_columns(5)
        .show(ui, |ui| {
            ui.strong("design");
            ui.strong("short period ζ / ωn");
            ui.strong("aeroelastic ζ / ωn");
            ui.strong("τ_max (s) [paper]");
            ui.strong(format!("margin at τ = {tau_s:.3} s"));
            ui.end_row();
            let mode_text = |m: Option<&Mode>| {
                m.map_or("—".to_string(), |m| {
                    format!("{:.3} / {:.3} rad/s", m.zeta, m.wn)
                })
            };
            let rows: [(
                &str,
                &[Mode],
                Option<&crate::core::lti::robustness::Robustness>,
                String,
            ); 3] = [
                ("open loop", &s.plant.modes, None, String::new()),
                (
                    "classical",
                    &s.classical.modes,
                    Some(&s.classical.robustness),
                    paper("classical.tau_max_s"),
                ),
                (
                    "model following",
                    &s.model_following.modes,
                    Some(&s.model_following.robustness),
                    paper("model_following.tau_max_s"),
                ),
            ];
            for (name, modes, rob, pv) in rows {
                ui.label(name);
                ui.label(mode_text(modes.first()));
                ui.label(mode_text(modes.get(1)));
                match rob {
                    Some(r) => {
                        let t = r.tau_max_s.map_or("—".into(), |t| format!("{t:.4}"));
                        ui.label(format!("{t} [{pv}]"));
                        let ok = r.nominal_stable && r.tau_max_s.is_none_or(|t| t >= tau_s);
                        let worst = r
                            .omega_rad_s
                            .iter()
                            .zip(&r.sigma_min)
                            .map(|(w, sg)| sg - phase_loss_envelope(*w, tau_s))
                            .fold(f64::INFINITY, f64::min);
                        ui.label(if !r.nominal_stable {
                            "NOT guaranteed (closed loop unstable)".to_string()
                        } else if r.tau_max_s.is_none() {
                            "robust: unbounded (σ_min ≥ 2 at every frequency)".to_string()
                        } else {
                            format!(
                                "{} (min σ − envelope = {worst:.3})",
                                if ok { "robust" } else { "NOT guaranteed" }
                            )
                        });
                    }
                    None => {
                        ui.label("—");
                        ui.label("—");
                    }
                }
                ui.end_row();
            }
        });
    ui.separator();
    egui::ScrollArea::both()
        .auto_shrink([false, false])
        .show(ui, |ui| {
            ui.add(
                egui::Label::new(
                    egui::RichText::new(&c.report_text)
                        .monospace()
                        .size(ui.text_style_height(&egui::TextStyle::Monospace) * 0.85),
                )
                .extend(),
            );
        });
}

fn pole_rows(o: &mut String, design: &str, poles: &[C64]) {
    for p in poles {
        let wn = p.norm();
        let zeta = if wn > 0.0 { -p.re / wn } else { f64::NAN };
        *o += &format!(
            "{design},pole,{},{},{},{}\n",
            csv_num(p.re),
            csv_num(p.im),
            csv_num(wn),
            csv_num(zeta)
        );
    }
}

/// CSV: `design,kind,re,im,wn_rad_s,zeta` for poles and zeros of every table, then τ_max.
pub fn tables_csv(s: &Studio) -> String {
    let mut o = String::from("design,kind,re,im,wn_rad_s,zeta\n");
    pole_rows(&mut o, "open_loop", &s.plant.poles);
    pole_rows(&mut o, "classical", &s.classical.closed_loop_poles);
    pole_rows(
        &mut o,
        "model_following",
        &s.model_following.state_feedback_poles,
    );
    for (design, tfs) in [
        ("open_loop", &s.plant.transfer_functions),
        ("classical", &s.classical.closed_loop_tfs),
        ("model_following", &s.model_following.closed_loop_tfs),
    ] {
        for tf in tfs {
            o += &format!(
                "{design},gain {}/{},{},,,\n",
                tf.output,
                tf.input,
                csv_num(tf.zpk.gain)
            );
            for z in &tf.zpk.zeros {
                o += &format!(
                    "{design},zero {}/{},{},{},,\n",
                    tf.output,
                    tf.input,
                    csv_num(z.re),
                    csv_num(z.im)
                );
            }
        }
    }
    for z in &s.plant.psi_g.zeros {
        o += &format!(
            "open_loop,zero psi_G,{},{},,\n",
            csv_num(z.re),
            csv_num(z.im)
        );
    }
    for z in &s.model_following.compensator.psi_k.zeros {
        o += &format!(
            "model_following,zero psi_K,{},{},,\n",
            csv_num(z.re),
            csv_num(z.im)
        );
    }
    for (design, r) in [
        ("classical", &s.classical.robustness),
        ("model_following", &s.model_following.robustness),
    ] {
        o += &format!(
            "{design},tau_max_s,{},{},,\n",
            r.tau_max_s.map_or(String::new(), csv_num),
            r.tau_max_freq_rad_s.map_or(String::new(), csv_num)
        );
    }
    o
}
