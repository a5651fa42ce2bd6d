//! The design panel: classical gains (sliders with typed entry, paper reset), model-following
//! ρ (log), Q weights, followed model ωn and ζ, q_ltr (log), the phase-loss τ, and the model
//! choice (shipped models, or a model file).

use crate::app::format::{field_text, parse_field};
use crate::app::state::{usable_range, with_studio_ranges, AppState, SliderRanges};
use crate::core::design::inputs::{InputError, InputField};
use crate::core::design::model::SHIPPED_MODELS;

/// What the panel asks the app to do (file dialogs and the like live in the app).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum DesignAction {
    /// Switch to a shipped model (file name).
    ShippedModel(String),
    /// Open the "load model file" dialog.
    LoadModelFile,
    /// Save the design as TOML.
    SaveDesign,
    /// Load a design TOML.
    LoadDesign,
    /// Open a model or design file by a typed path (native).
    TypePath,
    /// Undo the last design change.
    Undo,
    /// Redo the last undone change.
    Redo,
}

/// What the design panel's Undo and Redo buttons can do (from the app's
/// [`History`](crate::app::history::History)).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct UndoState {
    /// There is a change to undo.
    pub can_undo: bool,
    /// There is an undone change to redo.
    pub can_redo: bool,
}

/// Draws `add`, outlined in the error colour with the problem in words beside it when
/// `field` is not valid as typed (`state.invalid`, from
/// [`DesignInputs::problems`](crate::core::design::inputs::DesignInputs::problems)).
fn field_ui(
    ui: &mut egui::Ui,
    bad: &[InputError],
    field: InputField,
    add: impl FnOnce(&mut egui::Ui),
) {
    let Some(e) = bad.iter().find(|e| e.field == field) else {
        add(ui);
        return;
    };
    let color = ui.visuals().error_fg_color;
    egui::Frame::new()
        .stroke(egui::Stroke::new(1.5, color))
        .inner_margin(egui::Margin::same(2))
        .show(ui, |ui| {
            add(ui);
            ui.add(
                egui::Label::new(
                    egui::RichText::new(format!(
                        "{}. The views use the last good value until it is fixed.",
                        e.user_message()
                    ))
                    .small()
                    .color(color),
                )
                .wrap(),
            );
        });
}

/// Every number field of the panel: its text from [`field_text`] and read by
/// [`parse_field`] (full precision: what was shown comes back exactly, `1e-12` typed is
/// `1e-12`), applied on Enter or when the field is left, not on each keystroke (typing 1e-12
/// no longer passes through 1). `current` is the value before this frame's edit.
fn exact(s: egui::Slider<'_>, current: f64) -> egui::Slider<'_> {
    s.custom_formatter(|x, _| field_text(x))
        .custom_parser(move |t| parse_field(t, current))
        .update_while_editing(false)
}

/// [`exact`] for a bare number field.
fn exact_value(d: egui::DragValue<'_>, current: f64) -> egui::DragValue<'_> {
    d.custom_formatter(|x, _| field_text(x))
        .custom_parser(move |t| parse_field(t, current))
        .update_while_editing(false)
}

fn gain_slider(
    ui: &mut egui::Ui,
    v: &mut f64,
    range: std::ops::RangeInclusive<f64>,
    label: &str,
    unit: &str,
) {
    let current = *v;
    ui.add(exact(
        egui::Slider::new(v, range)
            .text(label)
            .clamping(egui::SliderClamping::Never)
            .drag_value_speed(0.001),
        current,
    ))
    .on_hover_text(format!(
        "{label} ({unit}); click the number to type any value (e.g. 1e-3), applied on Enter"
    ));
}

fn log_slider(
    ui: &mut egui::Ui,
    v: &mut f64,
    range: std::ops::RangeInclusive<f64>,
    label: &str,
    hover: &str,
) {
    let current = *v;
    ui.add(exact(
        egui::Slider::new(v, range)
            .text(label)
            .logarithmic(true)
            .clamping(egui::SliderClamping::Never),
        current,
    ))
    .on_hover_text(hover);
}

/// A "from … to …" row of a locus's gain range.
fn range_row(ui: &mut egui::Ui, label: &str, r: &mut (f64, f64), speed: f64) {
    ui.horizontal(|ui| {
        ui.label(format!("{label} from"));
        let (lo, hi) = *r;
        ui.add(exact_value(egui::DragValue::new(&mut r.0).speed(speed), lo));
        ui.label("to");
        ui.add(exact_value(egui::DragValue::new(&mut r.1).speed(speed), hi));
    });
}

/// Draws the panel, editing `state.inputs` and `state.view.tau_s` in place; returns the
/// actions the user asked for.
pub fn design_ui(ui: &mut egui::Ui, state: &mut AppState, undo: UndoState) -> Vec<DesignAction> {
    let mut actions = Vec::new();
    ui.horizontal(|ui| {
        ui.label("Model:");
        ui.menu_button(state.model_name.clone(), |ui| {
            for (file, _) in SHIPPED_MODELS {
                if ui.button(*file).clicked() {
                    actions.push(DesignAction::ShippedModel(file.to_string()));
                    ui.close();
                }
            }
            ui.separator();
            if ui.button("Load model file…").clicked() {
                actions.push(DesignAction::LoadModelFile);
                ui.close();
            }
        });
    });
    ui.label(egui::RichText::new(&state.model.name).small());
    ui.horizontal(|ui| {
        if ui.button("Save design…").clicked() {
            actions.push(DesignAction::SaveDesign);
        }
        if ui.button("Load design…").clicked() {
            actions.push(DesignAction::LoadDesign);
        }
    });
    ui.horizontal(|ui| {
        if ui
            .add_enabled(undo.can_undo, egui::Button::new("Undo"))
            .on_hover_text("undo the last design change (Ctrl+Z)")
            .clicked()
        {
            actions.push(DesignAction::Undo);
        }
        if ui
            .add_enabled(undo.can_redo, egui::Button::new("Redo"))
            .on_hover_text("redo (Ctrl+Shift+Z or Ctrl+Y)")
            .clicked()
        {
            actions.push(DesignAction::Redo);
        }
        if cfg!(not(target_arch = "wasm32"))
            && ui
                .button("Open path…")
                .on_hover_text(
                    "open a model or design file by typing its path (or drop the file on the \
                     window)",
                )
                .clicked()
        {
            actions.push(DesignAction::TypePath);
        }
    });
    ui.separator();

    ui.heading("Classical (Fig. 7)");
    let bad = state.invalid.clone();
    let bad = bad.as_slice();
    let c = &mut state.inputs.classical;
    let sr = state.view.slider_ranges;
    let d = SliderRanges::default();
    let range = |r: (f64, f64), d: (f64, f64), log: bool| usable_range(r, log).unwrap_or(d.0..=d.1);
    field_ui(ui, bad, InputField::K22, |ui| {
        let r = range(sr.k22, d.k22, false);
        gain_slider(ui, &mut c.k22, r, "k22", "rad per rad/s, q' to δC");
    });
    field_ui(ui, bad, InputField::Kcf, |ui| {
        let r = range(sr.kcf, d.kcf, false);
        gain_slider(ui, &mut c.kcf, r, "kcf", "rad/rad, δE to δC crossfeed");
    });
    field_ui(ui, bad, InputField::K11, |ui| {
        let r = range(sr.k11, d.k11, false);
        gain_slider(ui, &mut c.k11, r, "k11", "rad per rad/s, q to δE");
    });
    field_ui(ui, bad, InputField::P, |ui| {
        let r = range(sr.p, d.p, false);
        gain_slider(ui, &mut c.p, r, "p", "rad/rad, prefilter on δ");
    });
    if ui.button("Paper values (classical)").clicked() {
        state.reset_classical();
    }
    ui.separator();

    ui.heading("Model following");
    let mf = &mut state.inputs.mf;
    field_ui(ui, bad, InputField::Rho, |ui| {
        log_slider(
            ui,
            &mut mf.rho,
            range(sr.rho, d.rho, true),
            "ρ",
            "LQR control weight, R = ρI",
        );
    });
    field_ui(ui, bad, InputField::QAlpha, |ui| {
        let current = mf.q_weights[0];
        ui.add(exact(
            egui::Slider::new(&mut mf.q_weights[0], 0.0..=10.0)
                .text("Q weight α")
                .clamping(egui::SliderClamping::Never),
            current,
        ));
    });
    field_ui(ui, bad, InputField::QQ, |ui| {
        let current = mf.q_weights[1];
        ui.add(exact(
            egui::Slider::new(&mut mf.q_weights[1], 0.0..=10.0)
                .text("Q weight q")
                .clamping(egui::SliderClamping::Never),
            current,
        ));
    });
    field_ui(ui, bad, InputField::ModelWn, |ui| {
        let current = mf.model.wn;
        ui.add(exact(
            egui::Slider::new(&mut mf.model.wn, 0.2..=5.0)
                .text("model ωn (rad/s)")
                .clamping(egui::SliderClamping::Never),
            current,
        ));
    });
    field_ui(ui, bad, InputField::ModelZeta, |ui| {
        let current = mf.model.zeta;
        ui.add(exact(
            egui::Slider::new(&mut mf.model.zeta, 0.05..=1.5)
                .text("model ζ")
                .clamping(egui::SliderClamping::Never),
            current,
        ));
    });
    field_ui(ui, bad, InputField::LtrQ, |ui| {
        log_slider(
            ui,
            &mut mf.ltr_q,
            1.0..=1e5,
            "q_ltr",
            "LTR recovery gain q (W = I + q²BBᵀ)",
        );
    });
    if ui.button("Paper values (model following)").clicked() {
        state.reset_mf();
    }
    ui.separator();

    egui::CollapsingHeader::new("Slider ranges")
        .id_salt("slider_ranges")
        .show(ui, |ui| {
            let r = &mut state.view.slider_ranges;
            for (label, v, log) in [
                ("k22", &mut r.k22, false),
                ("kcf", &mut r.kcf, false),
                ("k11", &mut r.k11, false),
                ("p", &mut r.p, false),
                ("ρ", &mut r.rho, true),
            ] {
                range_row(ui, &format!("{label} slider"), v, 0.0);
                if usable_range(*v, log).is_none() {
                    let why = if log {
                        "both ends must be positive, finite and different"
                    } else {
                        "the ends must be finite and different"
                    };
                    ui.colored_label(
                        ui.visuals().error_fg_color,
                        format!("{label} slider: {why}; the default range is used"),
                    );
                }
            }
            if ui.button("Default slider ranges").clicked() {
                *r = SliderRanges::default();
            }
        });

    egui::CollapsingHeader::new("Root-locus ranges")
        .id_salt("locus_ranges")
        .show(ui, |ui| {
            field_ui(ui, bad, InputField::LocusRange, |ui| {
                let r = &mut state.inputs.ranges;
                range_row(ui, "k22", &mut r.k22, 0.01);
                range_row(ui, "kcf", &mut r.kcf, 0.05);
                range_row(ui, "k11", &mut r.k11, 0.01);
            });
            field_ui(ui, bad, InputField::RhoRange, |ui| {
                let (lo, hi) = &mut state.inputs.mf.rho_range;
                let (lo0, hi0) = (*lo, *hi);
                ui.horizontal(|ui| {
                    ui.label("ρ from");
                    ui.add(exact_value(egui::DragValue::new(lo).speed(0.0), lo0));
                    ui.label("to");
                    ui.add(exact_value(egui::DragValue::new(hi).speed(0.0), hi0));
                });
            });
            if ui.button("Studio ranges").clicked() {
                let d = with_studio_ranges(state.inputs);
                state.inputs.ranges = d.ranges;
                state.inputs.mf.rho_range = d.mf.rho_range;
                state.inputs.mf.rho_points = d.mf.rho_points;
            }
        });
    ui.separator();

    ui.heading("Robustness");
    let current = state.view.tau_s;
    ui.add(exact(
        egui::Slider::new(&mut state.view.tau_s, 0.0..=1.0)
            .text("phase-loss τ (s)")
            .clamping(egui::SliderClamping::Never),
        current,
    ))
    .on_hover_text("delay of the envelope |exp(−jωτ) − 1| on the σ_min plots");
    if !(state.view.tau_s.is_finite() && state.view.tau_s >= 0.0) {
        state.view.tau_s = 0.0;
    }
    actions
}
