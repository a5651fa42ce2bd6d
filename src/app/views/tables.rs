//! Tables: Table 2 (open loop) and Table 3 (both closed loops) in ZPK form, modes (ωn, ζ),
//! ψG, ψK, τ_max, the Eq. 33/42 forms and the Eq. 37–38 terms, each beside the paper's
//! printed value (the report text of the same computation, its ASCII names shown as symbols:
//! [`pretty_text`]).

use super::csv_num;
use crate::app::format::{num, pretty_text};
use crate::app::state::ViewStyle;
use crate::app::worker::Computed;
use crate::core::design::pipeline::Studio;
use crate::core::design::plant::Mode;
use crate::core::lti::linalg::C64;
use crate::core::lti::robustness::phase_loss_envelope;

/// Draws the summary grid and the report as tables (quantity | aeroservo | paper).
pub fn tables_ui(ui: &mut egui::Ui, c: &Computed, tau_s: f64, _style: &ViewStyle) {
    let s = &c.studio;
    let paper = |k: &str| s.model.paper_value(k).unwrap_or("—").to_string();
    egui::Grid::new("tables_summary")
        .striped(true)
        .num_columns(5)
        .max_col_width((ui.available_width() - 5.0 * ui.spacing().item_spacing.x) / 5.0)
        .show(ui, |ui| {
            cell(ui, egui::RichText::new("design").strong());
            cell(ui, egui::RichText::new("short period ζ / ωn").strong());
            cell(ui, egui::RichText::new("aeroelastic ζ / ωn").strong());
            cell(ui, egui::RichText::new("τ_max (s) [paper]").strong());
            cell(
                ui,
                egui::RichText::new(format!("margin at τ = {} s", num(tau_s))).strong(),
            );
            ui.end_row();
            let mode_text = |m: Option<&Mode>| {
                m.map_or("—".to_string(), |m| {
                    format!("{} / {} rad/s", num(m.zeta), num(m.wn))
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
                cell(ui, name);
                cell(ui, mode_text(modes.first()));
                cell(ui, mode_text(modes.get(1)));
                match rob {
                    Some(r) => {
                        let t = r.tau_max_s.map_or("—".into(), num);
                        cell(ui, format!("{t} [{pv}]"));
                        let ok = r.nominal_stable && r.tau_max_s.is_none_or(|t| t >= tau_s);
                        let worst = r
                            .omega_rad_s
                            .iter()
                            .zip(&r.sigma_min)
                            .map(|(w, sg)| sg - phase_loss_envelope(*w, tau_s))
                            .fold(f64::INFINITY, f64::min);
                        cell(
                            ui,
                            if !r.nominal_stable {
                                "NOT guaranteed (closed loop unstable)".to_string()
                            } else if r.tau_max_s.is_none() {
                                "robust: unbounded (σ_min ≥ 2 at every frequency)".to_string()
                            } else {
                                format!(
                                    "{} (min σ − envelope = {})",
                                    if ok { "robust" } else { "NOT guaranteed" },
                                    num(worst)
                                )
                            },
                        );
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
    report_tables(ui, &c.report_text);
}

/// A table cell that wraps at its column's width.
fn cell(ui: &mut egui::Ui, text: impl Into<egui::WidgetText>) {
    ui.add(egui::Label::new(text).wrap());
}

/// One line of the report: a section heading, a `value   [paper: …]` row, or plain text.
#[derive(Debug, PartialEq, Eq)]
pub enum ReportLine<'a> {
    /// `== title ==`.
    Heading(&'a str),
    /// A computed value beside the paper's printed one.
    Row(&'a str, &'a str),
    /// Any other line.
    Text(&'a str),
}

/// Splits a report line (see [`ReportLine`]).
pub fn parse_line(line: &str) -> ReportLine<'_> {
    let t = line.trim_end();
    if let Some(h) = t.strip_prefix("== ").and_then(|h| h.strip_suffix(" ==")) {
        return ReportLine::Heading(h);
    }
    if let Some(i) = t.rfind("[paper: ") {
        if t.ends_with(']') {
            return ReportLine::Row(t[..i].trim_end(), &t[i + 8..t.len() - 1]);
        }
    }
    ReportLine::Text(t)
}

/// The most words a quantity's name has in [`split_quantity`].
const MAX_NAME_WORDS: usize = 4;

/// A report value split into what it is and its value, at its first `=` outside brackets:
/// `α/δE = −0.034 (s + 157) / d(s)` → (`α/δE`, `−0.034 (s + 157) / d(s)`). A line without one
/// is a caption when it ends in `:` (quantity column), else a value (a matrix row); so is one
/// whose left side is longer than [`MAX_NAME_WORDS`] words.
pub fn split_quantity(line: &str) -> (&str, &str) {
    let t = line.trim();
    let mut depth = 0i32;
    for (i, c) in t.char_indices() {
        match c {
            '(' | '[' | '{' => depth += 1,
            ')' | ']' | '}' => depth -= 1,
            '=' if depth == 0 && t[..i].ends_with(' ') && t[i + 1..].starts_with(' ') => {
                let name = t[..i].trim_end();
                // A name is a few words; a longer left side is a sentence with a value in it
                // ("input 1: GM down to 0 …, disk α = 2.0"), kept whole.
                if name.split_whitespace().count() > MAX_NAME_WORDS {
                    break;
                }
                return (name, t[i + 1..].trim_start());
            }
            _ => {}
        }
    }
    if t.ends_with(':') {
        (t, "")
    } else {
        ("", t)
    }
}

/// A label wrapping at `width` points in a grid cell `width` wide.
fn wrapped_cell(ui: &mut egui::Ui, width: f32, text: impl Into<egui::WidgetText>) {
    // A scope takes the whole cell from its top (allocate_ui with no height centred the
    // child in the row, which then grew frame after frame); its width is the column's
    // exactly, so the columns are known from the first frame and the grid settles at once.
    ui.scope(|ui| {
        ui.set_min_width(width);
        ui.set_max_width(width);
        ui.add(egui::Label::new(text).wrap());
    });
}

/// The report as tables: one grid per section with the columns quantity | aeroservo | paper
/// (the quantity split off at its `=`: [`split_quantity`]), headings between them, each cell
/// wrapping at its column's width so nothing runs off the right edge.
fn report_tables(ui: &mut egui::Ui, text: &str) {
    let width = ui.available_width();
    let gap = ui.spacing().item_spacing.x;
    let quantity_w = (0.24 * width - gap).max(40.0);
    let value_w = (0.43 * width - gap).max(60.0);
    let paper_w = (width - quantity_w - value_w - 3.0 * gap).max(60.0);
    let mut section: Vec<ReportLine<'_>> = Vec::new();
    let mut k = 0;
    let flush = |ui: &mut egui::Ui, rows: &mut Vec<ReportLine<'_>>, k: &mut usize| {
        if rows.is_empty() {
            return;
        }
        let weak = |t: &str| egui::RichText::new(t.to_string()).weak();
        egui::Grid::new(("report_section", *k))
            .striped(true)
            .num_columns(3)
            .show(ui, |ui| {
                if *k == 0 {
                    // The columns' names, once above the first section.
                    wrapped_cell(ui, quantity_w, weak("quantity"));
                    wrapped_cell(ui, value_w, weak("aeroservo"));
                    wrapped_cell(ui, paper_w, weak("paper"));
                    ui.end_row();
                }
                for r in rows.drain(..) {
                    let (v, p) = match r {
                        ReportLine::Row(v, p) => (v, pretty_text(p)),
                        ReportLine::Text(v) | ReportLine::Heading(v) => (v, String::new()),
                    };
                    let (q, v) = split_quantity(v);
                    wrapped_cell(ui, quantity_w, pretty_text(q));
                    wrapped_cell(ui, value_w, pretty_text(v));
                    wrapped_cell(ui, paper_w, p);
                    ui.end_row();
                }
            });
        *k += 1;
    };
    for line in text.lines() {
        match parse_line(line) {
            ReportLine::Heading(h) => {
                flush(ui, &mut section, &mut k);
                ui.add_space(4.0);
                ui.strong(pretty_text(h));
            }
            ReportLine::Text("") => {}
            other => section.push(other),
        }
    }
    flush(ui, &mut section, &mut k);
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn report_lines_split_into_value_and_paper() {
        assert_eq!(
            parse_line("== Classical design (Fig. 7) =="),
            ReportLine::Heading("Classical design (Fig. 7)")
        );
        assert_eq!(
            parse_line("d(s) = (s + 0.47)   [paper: (s + 0.47 ± j1.2)]"),
            ReportLine::Row("d(s) = (s + 0.47)", "(s + 0.47 ± j1.2)")
        );
        assert_eq!(
            parse_line("  σ_min = 1.46 at 6.0 rad/s"),
            ReportLine::Text("  σ_min = 1.46 at 6.0 rad/s")
        );
    }

    #[test]
    fn a_value_splits_at_its_first_equals_outside_brackets() {
        assert_eq!(
            split_quantity("      α/δE = −0.034 (s + 157) / d(s)"),
            ("α/δE", "−0.034 (s + 157) / d(s)")
        );
        assert_eq!(
            split_quantity("state-feedback gain K (u = −K·[x, δ]):"),
            ("state-feedback gain K (u = −K·[x, δ]):", "")
        );
        assert_eq!(
            split_quantity("mode short period    ωn = 1.27 rad/s  ζ = 0.37"),
            ("mode short period    ωn", "1.27 rad/s  ζ = 0.37")
        );
        assert_eq!(
            split_quantity("[ 3.8e-4  -6.9e-4 ]"),
            ("", "[ 3.8e-4  -6.9e-4 ]")
        );
        assert_eq!(split_quantity("a==b"), ("", "a==b"));
        let sentence = "input 1: GM down to 0 / up to ∞, delay margin unbounded, disk α = 2.0";
        assert_eq!(split_quantity(sentence), ("", sentence));
    }
}
