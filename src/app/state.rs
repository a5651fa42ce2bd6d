//! The app's state: the model and inputs the user edits, the last good computation, the
//! error banner, view settings, and the small TOML design file (save/load/restore).

use std::sync::Arc;

use serde::{Deserialize, Serialize};

use super::views::PlotId;
use super::worker::{Computed, Done, Job, Worker};
use crate::core::design::classical::{ClassicalGains, LocusRanges};
use crate::core::design::inputs::{DesignInputs, InputError};
use crate::core::design::model::{Model, SHIPPED_MODELS};
use crate::core::design::model_following::FollowedModel;
use crate::core::design::requirements::Requirements;
use crate::core::lti::linalg::C64;

/// The central views (tabs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum Tab {
    /// Four root loci (Figs. 4–6, 8).
    #[default]
    RootLoci,
    /// Bode plots (Figs. 1–3).
    Bode,
    /// σ_min and τ_max (Figs. 11–12).
    Robustness,
    /// Tables 2–3 and the analytic forms.
    Tables,
    /// Step responses (pilot input, or the delayed loop).
    Steps,
    /// Margins beyond the σ bound.
    Margins,
    /// Design-space map.
    Map,
}

impl Tab {
    /// All tabs in display order.
    pub const ALL: [Tab; 7] = [
        Tab::RootLoci,
        Tab::Bode,
        Tab::Robustness,
        Tab::Margins,
        Tab::Tables,
        Tab::Steps,
        Tab::Map,
    ];

    /// Display name.
    pub fn title(self) -> &'static str {
        match self {
            Tab::RootLoci => "Root loci",
            Tab::Bode => "Bode",
            Tab::Robustness => "Robustness",
            Tab::Tables => "Tables",
            Tab::Steps => "Step responses",
            Tab::Margins => "Margins",
            Tab::Map => "Map",
        }
    }
}

/// Drawing style shared by every view (normal or presentation mode).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ViewStyle {
    /// Curve width (points).
    pub line_width: f32,
    /// Radius of the current closed-loop pole markers (points).
    pub marker_radius: f32,
    /// Presentation mode (light, high contrast, large).
    pub presentation: bool,
    /// The plot shown alone, filling the view (the view draws only that plot).
    pub focus: Option<PlotId>,
    /// Draw the window's controls on the plots (Maximise/Restore); exports leave them out.
    pub controls: bool,
    /// Shade the requirements on the loci as one image per plot (the window: two triangles to
    /// rasterise) rather than as vector regions (exports: the SVG stays vector); see
    /// [`super::views::requirements::requirement_bands_ui`].
    pub shading_image: bool,
    /// The design requirements shaded on the loci and checked on Robustness
    /// ([`super::views::requirements`]).
    pub requirements: Requirements,
}

impl ViewStyle {
    /// The style for normal or presentation mode.
    pub fn new(presentation: bool) -> Self {
        if presentation {
            ViewStyle {
                line_width: 3.5,
                marker_radius: 7.0,
                presentation,
                focus: None,
                controls: false,
                shading_image: false,
                requirements: Requirements::default(),
            }
        } else {
            ViewStyle {
                line_width: 1.5,
                marker_radius: 4.5,
                presentation,
                focus: None,
                controls: false,
                shading_image: false,
                requirements: Requirements::default(),
            }
        }
    }

    /// Colour of the open-loop curves.
    pub fn open_loop_color(&self) -> egui::Color32 {
        if self.presentation {
            egui::Color32::from_rgb(90, 90, 90)
        } else {
            egui::Color32::from_rgb(170, 170, 170)
        }
    }

    /// Colour of the classical design.
    pub fn classical_color(&self) -> egui::Color32 {
        if self.presentation {
            egui::Color32::from_rgb(0, 70, 200)
        } else {
            egui::Color32::from_rgb(90, 160, 255)
        }
    }

    /// Colour of the model-following design.
    pub fn mf_color(&self) -> egui::Color32 {
        if self.presentation {
            egui::Color32::from_rgb(200, 40, 0)
        } else {
            egui::Color32::from_rgb(255, 130, 60)
        }
    }

    /// Colour of the analytical approximations (Eq. 30), distinct from both designs.
    pub fn approx_color(&self) -> egui::Color32 {
        if self.presentation {
            egui::Color32::from_rgb(0, 130, 60)
        } else {
            egui::Color32::from_rgb(120, 220, 120)
        }
    }

    /// Colour of the phase-loss envelope |exp(−jωτ) − 1|.
    pub fn envelope_color(&self) -> egui::Color32 {
        if self.presentation {
            egui::Color32::from_rgb(130, 0, 160)
        } else {
            egui::Color32::from_rgb(210, 150, 255)
        }
    }

    /// Colour of bad news (a verdict that fails, a loop that grows).
    pub fn error_color(&self) -> egui::Color32 {
        if self.presentation {
            egui::Color32::from_rgb(180, 0, 0)
        } else {
            egui::Color32::from_rgb(255, 90, 90)
        }
    }

    /// Colour of the labels of reference lines (ζ rays): readable on either theme.
    pub fn guide_label_color(&self) -> egui::Color32 {
        if self.presentation {
            egui::Color32::from_rgb(70, 70, 70)
        } else {
            egui::Color32::from_rgb(165, 165, 165)
        }
    }

    /// Fill of the regions a requirement rules out (translucent, under the curves).
    pub fn requirement_fill_color(&self) -> egui::Color32 {
        if self.presentation {
            egui::Color32::from_rgba_unmultiplied(230, 140, 0, 46)
        } else {
            egui::Color32::from_rgba_unmultiplied(255, 190, 70, 30)
        }
    }

    /// Colour of a requirement's boundary lines (the τ_min envelope).
    pub fn requirement_line_color(&self) -> egui::Color32 {
        if self.presentation {
            egui::Color32::from_rgb(190, 110, 0)
        } else {
            egui::Color32::from_rgb(240, 180, 70)
        }
    }

    /// Colour of reference lines (grids, rays, envelopes).
    pub fn guide_color(&self) -> egui::Color32 {
        if self.presentation {
            egui::Color32::from_rgb(150, 150, 150)
        } else {
            egui::Color32::from_rgb(85, 85, 85)
        }
    }
}

/// The root-locus ranges the studio draws (its views and snapshots): wider than the core's
/// defaults (the paper's figure ranges, kept for the report and the reproduction tests) so
/// that each branch reaches its locus's geometry: Fig. 4's bending pair passes its zeros at
/// −0.73 ± j2.9, Fig. 6's real branches reach their asymptote, and the ρ locus (300 values
/// down to ρ = 10⁻¹⁰) ends next to the stable mirror images −15.9 and −20.1 of the followed
/// zeros (Kalman's ρ → 0 limit). The design panel edits them.
pub const STUDIO_RANGES: LocusRanges = LocusRanges {
    k22: (0.0, 2.0),
    kcf: (0.0, -10.0),
    k11: (0.0, -1.0),
};
/// The ρ range of the studio's ρ locus (see [`STUDIO_RANGES`]).
pub const STUDIO_RHO_RANGE: (f64, f64) = (1e-10, 1e4);
/// The number of ρ values of the studio's ρ locus.
pub const STUDIO_RHO_POINTS: usize = 300;

/// `inputs` with the studio's locus ranges ([`STUDIO_RANGES`], [`STUDIO_RHO_RANGE`],
/// [`STUDIO_RHO_POINTS`]).
pub fn with_studio_ranges(mut inputs: DesignInputs) -> DesignInputs {
    inputs.ranges = STUDIO_RANGES;
    inputs.mf.rho_range = STUDIO_RHO_RANGE;
    inputs.mf.rho_points = STUDIO_RHO_POINTS;
    inputs
}

/// Applies normal or presentation visuals (light, high-contrast, large fonts) to a context,
/// with the bundled fonts ([`super::fonts`]).
pub fn apply_theme(ctx: &egui::Context, presentation: bool) {
    super::fonts::install(ctx);
    let mut style = egui::Style::default();
    if presentation {
        let mut v = egui::Visuals::light();
        v.override_text_color = Some(egui::Color32::BLACK);
        v.panel_fill = egui::Color32::WHITE;
        v.window_fill = egui::Color32::WHITE;
        v.extreme_bg_color = egui::Color32::WHITE;
        style.visuals = v;
        for font in style.text_styles.values_mut() {
            font.size *= 1.5;
        }
    } else {
        style.visuals = egui::Visuals::dark();
    }
    let style = std::sync::Arc::new(style);
    ctx.set_style_of(egui::Theme::Dark, style.clone());
    ctx.set_style_of(egui::Theme::Light, style);
}

/// The ends of the design panel's gain sliders (typed values beyond them are still taken:
/// the sliders do not clamp). The panel's "Slider ranges" section edits them; an unusable
/// range (not finite, empty, or not positive for the log ρ slider) falls back to the default.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SliderRanges {
    /// k22 (rad per rad/s).
    pub k22: (f64, f64),
    /// kcf (rad/rad).
    pub kcf: (f64, f64),
    /// k11 (rad per rad/s).
    pub k11: (f64, f64),
    /// Prefilter p (rad/rad).
    pub p: (f64, f64),
    /// ρ (log slider: both ends positive).
    pub rho: (f64, f64),
}

impl Default for SliderRanges {
    fn default() -> Self {
        SliderRanges {
            k22: (0.0, 0.2),
            kcf: (-3.0, 0.0),
            k11: (-0.2, 0.0),
            p: (0.0, 2.0),
            rho: (1e-3, 1e4),
        }
    }
}

/// `r` as a slider range when usable (finite, not empty, positive when `log`), else `None`.
pub fn usable_range(r: (f64, f64), log: bool) -> Option<std::ops::RangeInclusive<f64>> {
    let (a, b) = r;
    let ok = a.is_finite() && b.is_finite() && a != b && (!log || (a > 0.0 && b > 0.0));
    ok.then_some(a..=b)
}

/// View settings not part of the design.
#[derive(Clone, Debug, PartialEq)]
pub struct ViewState {
    /// Selected tab.
    pub tab: Tab,
    /// Presentation mode.
    pub presentation: bool,
    /// Delay of the phase-loss envelope |exp(−jωτ) − 1| (s).
    pub tau_s: f64,
    /// Show the recompute time in the status line (off for reproducible test images).
    pub show_timing: bool,
    /// The Steps tab shows the delayed loop (else the pilot-input responses).
    pub steps_delay: bool,
    /// The design panel is shown (hidden: the view gets the whole window).
    pub design_panel: bool,
    /// The maximised plot (shown alone in the central area; Restore or Escape goes back).
    pub maximised: Option<PlotId>,
    /// The ends of the gain sliders.
    pub slider_ranges: SliderRanges,
}

impl Default for ViewState {
    fn default() -> Self {
        ViewState {
            tab: Tab::RootLoci,
            presentation: false,
            tau_s: 0.05,
            show_timing: true,
            steps_delay: false,
            design_panel: true,
            maximised: None,
            slider_ranges: SliderRanges::default(),
        }
    }
}

/// The small design file (TOML): the model, the [`DesignInputs`] (serialized from the input
/// structs themselves: `[inputs.classical]`, `[inputs.mf]`, …), the view's τ and mode, and
/// the [`Requirements`] (`[requirements]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DesignFile {
    /// Name of the model (a shipped model's file name, or the loaded file's).
    pub model_name: String,
    /// The model's TOML text when it is not a shipped model.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model_toml: Option<String>,
    /// Phase-loss delay τ (s).
    #[serde(default = "default_tau")]
    pub tau_s: f64,
    /// Presentation mode.
    #[serde(default)]
    pub presentation: bool,
    /// The design inputs (fields left out take their defaults).
    #[serde(default)]
    pub inputs: DesignInputs,
    /// The design requirements (no table: the defaults; a key left out: that one off).
    #[serde(default)]
    pub requirements: Requirements,
}

fn default_tau() -> f64 {
    ViewState::default().tau_s
}

impl DesignFile {
    /// Parses a design file.
    ///
    /// # Errors
    /// A message naming the problem when the TOML is malformed or a number is not finite.
    pub fn from_toml_str(text: &str) -> Result<Self, String> {
        let d: DesignFile = toml::from_str(text).map_err(|e| format!("bad design file: {e}"))?;
        d.inputs
            .validate()
            .map_err(|e| format!("bad design file: {e}"))?;
        d.requirements
            .validate()
            .map_err(|e| format!("bad design file: requirements: {e}"))?;
        if !d.tau_s.is_finite() {
            return Err(format!(
                "bad design file: tau_s = {} is not a finite number",
                d.tau_s
            ));
        }
        Ok(d)
    }

    /// The TOML text.
    pub fn to_toml_string(&self) -> String {
        toml::to_string(self).unwrap_or_default()
    }

    /// The model this file names.
    ///
    /// # Errors
    /// A message when the model is neither shipped nor embedded, or does not parse.
    pub fn model(&self) -> Result<Model, String> {
        if let Some(text) = &self.model_toml {
            return Model::from_toml_str(text, &self.model_name).map_err(|e| e.to_string());
        }
        shipped_model(&self.model_name)
    }

    /// The design inputs this file holds.
    pub fn apply(&self, inputs: &mut DesignInputs) {
        *inputs = self.inputs;
    }
}

/// A shipped model by file name.
///
/// # Errors
/// A message when the name is unknown or the model does not parse.
pub fn shipped_model(name: &str) -> Result<Model, String> {
    let (file, text) = SHIPPED_MODELS
        .iter()
        .find(|(f, _)| *f == name)
        .ok_or_else(|| format!("unknown shipped model {name:?}"))?;
    Model::from_toml_str(text, file).map_err(|e| e.to_string())
}

/// The app state (everything but the widgets' own memory).
pub struct AppState {
    /// The model being designed for.
    pub model: Arc<Model>,
    /// Its name (shipped file name or loaded file name).
    pub model_name: String,
    /// The model's TOML text when loaded from a file (for the design file).
    pub model_toml: Option<String>,
    /// The inputs as edited.
    pub inputs: DesignInputs,
    /// The last good computation.
    pub computed: Option<Arc<Computed>>,
    /// The error of the last computation or action (shown as a banner).
    pub error: Option<String>,
    /// The fields that are not valid as typed, each with its problem (outlined in the design
    /// panel with the message beside it); the views use each one's last good value.
    pub invalid: Vec<InputError>,
    /// The last inputs that were valid and submitted: where an invalid field's value comes
    /// from while it is being fixed.
    pub last_good: DesignInputs,
    /// A transient information message (exports).
    pub info: Option<String>,
    /// Recompute time of the last finished computation (ms).
    pub last_compute_ms: Option<f64>,
    /// View settings.
    pub view: ViewState,
    /// The design requirements (checked live, saved in the design file).
    pub requirements: Requirements,
    worker: Worker,
    next_id: u64,
    last_submitted: Option<(u64, DesignInputs)>,
    last_done: u64,
}

impl AppState {
    /// A state for `model` and `inputs`; `background` computes on a worker thread.
    pub fn new(
        model: Model,
        model_name: String,
        inputs: DesignInputs,
        background: bool,
        repaint: Option<egui::Context>,
    ) -> Self {
        AppState {
            model: Arc::new(model),
            model_name,
            model_toml: None,
            inputs,
            computed: None,
            error: None,
            invalid: Vec::new(),
            last_good: inputs,
            info: None,
            last_compute_ms: None,
            view: ViewState::default(),
            requirements: Requirements::default(),
            worker: Worker::new(background, repaint),
            next_id: 0,
            last_submitted: None,
            last_done: 0,
        }
    }

    /// Submits a computation when the inputs changed since the last request (or `force`).
    /// A field that fails validation ([`DesignInputs::problems`]) is listed in
    /// [`Self::invalid`] and takes its last good value ([`DesignInputs::repaired`]): the
    /// views keep following every valid field while the bad one is outlined.
    pub fn request_if_changed(&mut self, force: bool) {
        let (effective, problems) = self.inputs.repaired(&self.last_good);
        self.invalid = problems;
        if let Err(e) = effective.validate() {
            // Only when there never was a valid set (e.g. a bad command line).
            self.error = Some(format!(
                "{} (no valid design to show yet)",
                e.user_message()
            ));
            return;
        }
        let changed = self
            .last_submitted
            .as_ref()
            .is_none_or(|(_, i)| *i != effective);
        if !(changed || force) {
            return;
        }
        self.last_good = effective;
        self.next_id += 1;
        self.last_submitted = Some((self.next_id, effective));
        self.worker.submit(Job {
            id: self.next_id,
            model: self.model.clone(),
            inputs: effective,
        });
    }

    /// Takes finished results; returns true when something new arrived.
    pub fn poll(&mut self) -> bool {
        let Some(done): Option<Done> = self.worker.poll() else {
            return false;
        };
        self.last_done = done.id;
        self.last_compute_ms = Some(done.elapsed_ms);
        match done.result {
            Ok(c) => {
                self.computed = Some(c);
                self.error = None;
            }
            Err(e) => self.error = Some(e),
        }
        true
    }

    /// True while a requested computation has not come back.
    pub fn is_busy(&self) -> bool {
        self.last_submitted
            .as_ref()
            .is_some_and(|(id, _)| *id != self.last_done)
    }

    /// Replaces the model (keeps the inputs) and recomputes.
    pub fn set_model(&mut self, model: Model, name: String, toml_text: Option<String>) {
        self.model = Arc::new(model);
        self.model_name = name;
        self.model_toml = toml_text;
        self.request_if_changed(true);
    }

    /// The closed-loop poles drawn as the current-value markers on a locus: `"k22"`, `"kcf"`,
    /// `"k11"` (classical) or `"rho"` (model following). Empty before the first result.
    pub fn rlocus_markers(&self, locus: &str) -> Vec<C64> {
        let Some(c) = &self.computed else {
            return Vec::new();
        };
        let s = &c.studio;
        match locus {
            "k22" => s.classical.locus_k22.current_poles.clone(),
            "kcf" => s.classical.locus_kcf.current_poles.clone(),
            "k11" => s.classical.locus_k11.current_poles.clone(),
            "rho" => s.model_following.rho_locus.current_poles.clone(),
            _ => Vec::new(),
        }
    }

    /// Sets the gain (or ρ) of a closed-loop pole dragged along its locus's branch
    /// ([`rlocus::PoleDrag`](super::views::rlocus::PoleDrag)); a non-finite value or an
    /// unknown locus changes nothing.
    pub fn apply_pole_drag(&mut self, d: super::views::rlocus::PoleDrag) {
        use super::views::rlocus::LOCUS_IDS;
        if !d.value.is_finite() {
            return;
        }
        let c = &mut self.inputs.classical;
        match LOCUS_IDS.iter().position(|id| *id == d.locus) {
            Some(0) => c.k22 = d.value,
            Some(1) => c.kcf = d.value,
            Some(2) => c.k11 = d.value,
            Some(3) if d.value > 0.0 => self.inputs.mf.rho = d.value,
            _ => {}
        }
    }

    /// The current design as a design file.
    pub fn design_file(&self) -> DesignFile {
        DesignFile {
            model_name: self.model_name.clone(),
            model_toml: self.model_toml.clone(),
            tau_s: self.view.tau_s,
            presentation: self.view.presentation,
            inputs: self.inputs,
            requirements: self.requirements,
        }
    }

    /// Whether `d` is the current design (what [`Self::design_file`] would give), compared in
    /// place: no copy of the model's TOML, which a caller checking every frame would pay.
    pub fn design_is(&self, d: &DesignFile) -> bool {
        d.model_name == self.model_name
            && d.model_toml == self.model_toml
            && d.tau_s == self.view.tau_s
            && d.presentation == self.view.presentation
            && d.inputs == self.inputs
            && d.requirements == self.requirements
    }

    /// Loads a design file (model included); on error nothing changes.
    ///
    /// # Errors
    /// The file's or model's problem.
    pub fn load_design(&mut self, d: &DesignFile) -> Result<(), String> {
        let model = d.model()?;
        d.apply(&mut self.inputs);
        self.view.tau_s = d.tau_s;
        self.view.presentation = d.presentation;
        self.requirements = d.requirements;
        self.set_model(model, d.model_name.clone(), d.model_toml.clone());
        Ok(())
    }

    /// Resets the classical gains to the paper's.
    pub fn reset_classical(&mut self) {
        self.inputs.classical = ClassicalGains::PAPER;
    }

    /// Resets the model-following parameters to the paper's.
    pub fn reset_mf(&mut self) {
        let d = DesignInputs::default().mf;
        self.inputs.mf.rho = d.rho;
        self.inputs.mf.q_weights = d.q_weights;
        self.inputs.mf.model = FollowedModel::paper();
        self.inputs.mf.ltr_q = d.ltr_q;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `design_is` agrees with comparing against a fresh `design_file()`, field by field.
    #[test]
    fn design_is_matches_design_file() {
        let mut s = AppState::new(
            Model::elastic_transport(),
            "elastic_transport.toml".into(),
            DesignInputs::default(),
            false,
            None,
        );
        let d = s.design_file();
        assert!(s.design_is(&d));
        let edits: [fn(&mut AppState); 6] = [
            |s| s.model_name = "other.toml".into(),
            |s| s.model_toml = Some("x".into()),
            |s| s.view.tau_s = 0.2,
            |s| s.view.presentation = true,
            |s| s.inputs.classical.k22 = 0.11,
            |s| {
                s.requirements = Requirements {
                    zeta_min: None,
                    ..s.requirements
                }
            },
        ];
        for edit in edits {
            let mut t = AppState::new(
                Model::elastic_transport(),
                "elastic_transport.toml".into(),
                DesignInputs::default(),
                false,
                None,
            );
            edit(&mut t);
            assert!(!t.design_is(&d));
            assert_eq!(t.design_is(&d), t.design_file() == d);
        }
        s.inputs.classical.k22 = 0.11;
        assert!(!s.design_is(&d));
    }
}
