//! The interactive studio (egui/eframe with the wgpu renderer).
//!
//! [`StudioApp`] holds an [`AppState`](state::AppState): the model and inputs the user edits,
//! the last good computation (made off the UI thread by [`worker`]), view settings and the
//! error banner. Each view lives in [`views`] and only draws what was computed.

pub mod export;
pub mod fonts;
pub mod format;
pub mod history;
pub mod map_view;
pub mod platform;
pub mod state;
#[cfg(any(target_arch = "wasm32", test))]
mod view_png;
pub mod views;
pub mod web_link;
pub mod worker;

use std::sync::mpsc::Receiver;

use state::{apply_theme, shipped_model, AppState, DesignFile, Tab, ViewStyle};
use views::design::{design_ui, DesignAction, UndoState};
use views::ViewKind;

use crate::core::design::model::Model;
use crate::core::design::pipeline::DesignInputs;

/// Options for building the app outside eframe's defaults (CLI, tests).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct AppOptions {
    /// Compute on a background thread (native only; the web always computes in place).
    pub background: bool,
    /// Save the design into eframe's storage as it changes ([`DESIGN_KEY`]: a file natively,
    /// localStorage in the browser).
    pub persist: bool,
}

impl Default for AppOptions {
    fn default() -> Self {
        AppOptions {
            background: true,
            persist: true,
        }
    }
}

/// A rendered PNG export: (file name, bytes), or the error.
type PngResult = Result<(String, Vec<u8>), String>;

/// What a pending file pick is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum PickKind {
    Model,
    Design,
    /// A dropped or typed file: a design file if it is one ([`file_kind`]), else a model.
    Any,
}

/// Whether a file is a design file (a TOML with the design file's `model_name`) or a model
/// (anything else: .mat, .npz, a model TOML).
fn file_kind(name: &str, bytes: &[u8]) -> PickKind {
    use crate::interchange::ModelFormat;
    if matches!(
        ModelFormat::of(name),
        Some(ModelFormat::Mat) | Some(ModelFormat::Npz)
    ) {
        return PickKind::Model;
    }
    let is_design = std::str::from_utf8(bytes)
        .ok()
        .and_then(|t| t.parse::<toml::Table>().ok())
        .is_some_and(|t| t.contains_key("model_name"));
    if is_design {
        PickKind::Design
    } else {
        PickKind::Model
    }
}

/// The "open a file by its path" window (native): shown at once, with the reason, when no
/// file dialog is available, and from the "Open a path…" buttons.
#[derive(Clone, Debug, Default)]
struct PathPrompt {
    /// What the file is for (`Any`: a design if it is one, else a model).
    kind: Option<PickKind>,
    /// The path as typed.
    text: String,
    /// Why the dialog is not used (no dialog here), if that is why the prompt is open.
    reason: Option<String>,
    /// The last attempt's problem (unreadable path, …).
    problem: Option<String>,
}

/// The studio application.
pub struct StudioApp {
    state: AppState,
    map: map_view::MapView,
    pick: Option<(PickKind, Receiver<platform::PickedFile>)>,
    png: Option<Receiver<PngResult>>,
    /// Where the current view was drawn in the last frame (points): the browser's PNG export
    /// crops a screenshot to it.
    #[cfg(target_arch = "wasm32")]
    view_rect: Option<egui::Rect>,
    theme_applied: Option<bool>,
    /// Passes still to repaint after a style change, input or not (see [`Self::show`]).
    settle_frames: u8,
    persist: bool,
    /// The design last written to the storage (or read from it at start).
    last_saved: Option<DesignFile>,
    /// The design the page URL's fragment holds (browser; see [`web_link`]).
    #[cfg(target_arch = "wasm32")]
    last_linked: Option<DesignFile>,
    /// A pointer button is held or a text field has the keyboard (an edit is under way):
    /// the storage and the page URL wait for it to finish.
    editing: bool,
    /// Why the stored design or the link's could not be opened: shown again once the first
    /// computation is back (a good result clears the banner).
    startup_error: Option<String>,
    /// Undo/redo of the design inputs.
    history: history::History,
    /// The keyboard-shortcut overlay is open.
    help: bool,
    /// Whether a file dialog can be shown ([`platform::file_dialog_available`]).
    file_dialog: Result<(), String>,
    /// The typed-path window, when open.
    path_prompt: Option<PathPrompt>,
    /// Whether frames are rasterised in software (lavapipe, llvmpipe, SwiftShader), from the
    /// renderer; decided on the first frame ([`frame_is_software`]).
    software: Option<bool>,
}

/// Whether a renderer's name is a software rasteriser's (SwiftShader, llvmpipe, lavapipe,
/// softpipe, WARP).
pub fn software_renderer_name(name: &str) -> bool {
    let name = name.to_ascii_lowercase();
    [
        "swiftshader",
        "llvmpipe",
        "lavapipe",
        "softpipe",
        "microsoft basic render",
    ]
    .iter()
    .any(|k| name.contains(k))
}

/// Whether this frame is rasterised on the CPU: natively the wgpu adapter's device type is
/// `Cpu` (or its name says so).
#[cfg(not(target_arch = "wasm32"))]
fn frame_is_software(frame: &eframe::Frame) -> bool {
    frame.wgpu_render_state().is_some_and(|rs| {
        let info = rs.adapter.get_info();
        info.device_type == egui_wgpu::wgpu::DeviceType::Cpu || software_renderer_name(&info.name)
    })
}

/// In the browser (glow on WebGL2) eframe's frame does not name the renderer (that needs an
/// `unsafe` GL query): the page's entry point reads it from the WebGL context's debug
/// extension and tells the app ([`StudioApp::with_renderer_name`]); without that, hardware.
#[cfg(target_arch = "wasm32")]
fn frame_is_software(_frame: &eframe::Frame) -> bool {
    false
}

/// The keyboard shortcuts and what they do (the help overlay lists them; the README too).
pub const SHORTCUTS: [(&str, &str); 11] = [
    ("Ctrl+Z", "undo the last design change"),
    ("Ctrl+Shift+Z, Ctrl+Y", "redo"),
    (
        "1 … 7",
        "Root loci, Bode, Robustness, Margins, Tables, Step responses, Map",
    ),
    ("F", "fit every root locus to its poles and zeros"),
    ("R", "paper values of both designs"),
    ("P", "Presentation mode on/off"),
    ("D", "design panel on/off"),
    ("E", "Export PNG of the view (or of the maximised plot)"),
    ("Escape", "close this list; restore a maximised plot"),
    ("F1, ?", "this list"),
    (
        "drag a ■ on a locus",
        "move that closed-loop pole along its branch (sets k22, kcf, k11 or ρ)",
    ),
];

/// The key under which the design (its [`DesignFile`] TOML) is kept in eframe's storage.
pub const DESIGN_KEY: &str = "aeroservo.design";

impl StudioApp {
    /// Creates the app (native and web): the design of a shared link in the page URL (browser),
    /// else the last saved design, else the paper's.
    pub fn new(cc: &eframe::CreationContext<'_>) -> Self {
        #[cfg(target_arch = "wasm32")]
        let fragment = web_link::browser::hash();
        #[cfg(not(target_arch = "wasm32"))]
        let fragment: Option<String> = None;
        let stored = cc
            .storage
            .and_then(|s| s.get_string(DESIGN_KEY))
            .or_else(legacy_autosave);
        Self::restored(
            stored.as_deref(),
            fragment.as_deref(),
            Some(cc.egui_ctx.clone()),
        )
    }

    /// Creates the app as [`Self::new`] does, from the stored design's TOML (what eframe's
    /// storage holds under [`DESIGN_KEY`]) and a URL fragment; tests call it with their own.
    /// The fragment's design ([`web_link::design_in_fragment`]) wins over the stored one; a
    /// bad one of either leaves an error banner and the next design in line (stored, paper's).
    pub fn restored(
        stored: Option<&str>,
        fragment: Option<&str>,
        repaint: Option<egui::Context>,
    ) -> Self {
        let mut app = Self::with_design(
            Model::elastic_transport(),
            "elastic_transport.toml".into(),
            state::with_studio_ranges(DesignInputs::default()),
            AppOptions::default(),
            repaint,
        );
        let mut errors = Vec::new();
        let mut fallback = "the paper's design";
        if let Some(text) = stored {
            match DesignFile::from_toml_str(text) {
                Ok(d) => match app.state.load_design(&d) {
                    Ok(()) => {
                        fallback = "the last saved design";
                        app.last_saved = Some(d);
                    }
                    Err(e) => errors.push(format!("could not restore the last design: {e}")),
                },
                Err(e) => errors.push(format!("could not restore the last design: {e}")),
            }
        }
        match fragment.and_then(web_link::design_in_fragment) {
            Some(Ok(d)) => match app.state.load_design(&d) {
                Ok(()) => {
                    #[cfg(target_arch = "wasm32")]
                    {
                        app.last_linked = Some(d);
                    }
                }
                Err(e) => errors.push(format!("could not open the link's design: {e}")),
            },
            Some(Err(e)) => errors.push(format!("{e} (opened {fallback} instead)")),
            None => {}
        }
        if !errors.is_empty() {
            app.state.error = Some(errors.join("; "));
            app.startup_error.clone_from(&app.state.error);
        }
        // The opened design is where the history starts.
        app.history = history::History::new(app.edited());
        app
    }

    /// The app told which renderer rasterises its frames (`name` as the graphics API reports
    /// it), for when the frame cannot say (the browser): on a software rasteriser
    /// ([`software_renderer_name`]) drags are drawn without the anti-aliasing feather.
    pub fn with_renderer_name(mut self, name: &str) -> Self {
        self.software = Some(software_renderer_name(name));
        self
    }

    /// The app with `requirements` in place of its own (the `gui` requirement flags): where
    /// its history starts, so that undo does not take them back.
    pub fn with_requirements(
        mut self,
        requirements: crate::core::design::requirements::Requirements,
    ) -> Self {
        self.state.requirements = requirements;
        self.history = history::History::new(self.edited());
        self
    }

    /// The state one undo step restores: inputs and requirements.
    fn edited(&self) -> history::Edited {
        history::Edited::of(&self.state)
    }

    /// Creates the app for a given model and inputs (the `gui --model` flag, tests).
    pub fn with_design(
        model: Model,
        model_name: String,
        inputs: DesignInputs,
        options: AppOptions,
        repaint: Option<egui::Context>,
    ) -> Self {
        let mut state = AppState::new(model, model_name, inputs, options.background, repaint);
        let history = history::History::new(history::Edited::of(&state));
        state.request_if_changed(true);
        StudioApp {
            history,
            help: false,
            file_dialog: platform::file_dialog_available(),
            path_prompt: None,
            software: None,
            state,
            map: map_view::MapView::new(),
            pick: None,
            png: None,
            #[cfg(target_arch = "wasm32")]
            view_rect: None,
            theme_applied: None,
            settle_frames: 0,
            persist: options.persist,
            last_saved: None,
            #[cfg(target_arch = "wasm32")]
            last_linked: None,
            editing: false,
            startup_error: None,
        }
    }

    /// The state (inputs, last computation, marker positions).
    pub fn state(&self) -> &AppState {
        &self.state
    }

    /// The state, mutable.
    pub fn state_mut(&mut self) -> &mut AppState {
        &mut self.state
    }

    /// The Map tab's view (its computed figure).
    pub fn map_view(&self) -> &map_view::MapView {
        &self.map
    }

    /// Draws the whole app into `ui` (what [`eframe::App::ui`] calls; tests call it directly).
    pub fn show(&mut self, ui: &mut egui::Ui) {
        if self.theme_applied != Some(self.state.view.presentation) {
            apply_theme(ui.ctx(), self.state.view.presentation);
            self.theme_applied = Some(self.state.view.presentation);
            // This pass was begun with the old style, and panels, scroll areas and the plots'
            // notes size themselves from the previous frame: lay the frame out again (a second
            // pass) and paint the next two frames (passes counted down, the discarded one
            // included), or a window that gets no further input keeps a half-old
            // layout (clipped design panel, axis titles on tick labels after toggling
            // Presentation mode).
            ui.ctx()
                .request_discard("the style changed (Presentation mode)");
            self.settle_frames = 3;
        }
        if self.settle_frames > 0 {
            self.settle_frames -= 1;
            ui.ctx().request_repaint();
        }
        self.state.poll();
        if self.state.computed.is_some() && !self.state.is_busy() {
            if let Some(e) = self.startup_error.take() {
                self.state.error.get_or_insert(e);
            }
        }
        self.poll_files();
        self.open_dropped(ui.ctx());
        self.keyboard_shortcuts(ui.ctx());
        // A maximised plot belongs to the shown view; Escape restores every plot.
        let shown_view = tab_view(&self.state.view);
        if self
            .state
            .view
            .maximised
            .is_some_and(|m| Some(m.view) != shown_view)
        {
            self.state.view.maximised = None;
        }
        if self.help {
            self.help_window(ui.ctx());
        }
        self.path_prompt_window(ui.ctx());
        if self.state.view.maximised.is_some()
            && ui
                .ctx()
                .input_mut(|i| i.consume_key(egui::Modifiers::NONE, egui::Key::Escape))
        {
            self.state.view.maximised = None;
        }
        let style = ViewStyle {
            focus: self.state.view.maximised,
            controls: true,
            shading_image: true,
            requirements: self.state.requirements,
            ..ViewStyle::new(self.state.view.presentation)
        };

        // The panels leave their fill to the window's clear colour ([`eframe::App::clear_color`]
        // is `panel_fill`): the same pixels, but a software rasteriser (lavapipe, SwiftShader)
        // spends ≈ 40 ms of a 1400×860 frame shading one full-window layer (issue #13 point 6).
        let side_frame = unfilled(egui::Frame::side_top_panel(ui.style()));
        egui::Panel::top("tabs")
            .frame(side_frame)
            .show(ui, |ui| self.top_bar(ui));
        egui::Panel::bottom("status")
            .frame(side_frame)
            .show(ui, |ui| self.status_line(ui));
        let mut actions = Vec::new();
        if self.state.view.design_panel {
            egui::Panel::left("design")
                .frame(side_frame)
                .resizable(true)
                .default_size(300.0)
                .show(ui, |ui| {
                    let shown = egui::ScrollArea::vertical().show(ui, |ui| {
                        let undo = UndoState {
                            can_undo: self.history.can_undo(&self.edited()),
                            can_redo: self.history.can_redo(),
                        };
                        actions = design_ui(ui, &mut self.state, undo);
                        views::requirements::requirements_ui(ui, &mut self.state);
                    });
                    views::report_viewport(ui.ctx(), shown.inner_rect);
                });
        }
        // A gain moved in the design panel is requested before the views are drawn: computed
        // in place (the browser, when the last computation was fast: INLINE_COMPUTE_MS), the
        // views show it in this same frame instead of the next; the worker thread starts a
        // frame earlier.
        self.state.request_if_changed(false);
        self.state.poll();
        egui::CentralPanel::default()
            .frame(unfilled(egui::Frame::central_panel(ui.style())))
            .show(ui, |ui| {
                if let Some(e) = self.state.error.clone() {
                    error_banner(ui, &e, &mut self.state.error);
                }
                if !self.state.invalid.is_empty() {
                    invalid_fields_strip(ui, &self.state.invalid);
                }
                if let Some(id) = self.state.view.maximised {
                    // Its export buttons name the file from the plots of the last pass.
                    self.maximised_bar(ui, id);
                }
                views::begin_plots(ui.ctx());
                match self.state.view.tab {
                    Tab::Map => {
                        let model = self.state.model.clone();
                        #[cfg(target_arch = "wasm32")]
                        let top_left = ui.cursor().min;
                        self.map.ui(ui, &model, &mut self.state.inputs, &style);
                        #[cfg(target_arch = "wasm32")]
                        {
                            self.view_rect =
                                Some(egui::Rect::from_min_max(top_left, ui.min_rect().max));
                        }
                    }
                    _ => match (&self.state.computed, tab_view(&self.state.view)) {
                        (Some(c), Some(kind)) => {
                            let c = c.clone();
                            if self.state.view.tab == Tab::Steps {
                                ui.horizontal(|ui| {
                                    let d = &mut self.state.view.steps_delay;
                                    ui.selectable_value(d, false, "Pilot input");
                                    ui.selectable_value(d, true, "Delayed loop").on_hover_text(
                                        "the loops with a true delay at the plant input: at the \
                                         σ bound, the exact margin and beyond",
                                    );
                                });
                            }
                            #[cfg(target_arch = "wasm32")]
                            let top_left = ui.cursor().min;
                            if kind.scrolls_in_window() && self.state.view.maximised.is_none() {
                                // Possibly taller than the window: scroll (the export is sized
                                // to it).
                                let shown = egui::ScrollArea::vertical()
                                    .auto_shrink([false, false])
                                    .show(ui, |ui| {
                                        views::view_ui(
                                            ui,
                                            kind,
                                            &c,
                                            &mut self.state.view.tau_s,
                                            &style,
                                        )
                                    });
                                views::report_viewport(ui.ctx(), shown.inner_rect);
                            } else {
                                views::view_ui(ui, kind, &c, &mut self.state.view.tau_s, &style);
                            }
                            #[cfg(target_arch = "wasm32")]
                            {
                                self.view_rect =
                                    Some(egui::Rect::from_min_max(top_left, ui.min_rect().max));
                            }
                        }
                        _ => {
                            ui.spinner();
                            ui.label("computing…");
                        }
                    },
                }
            });
        if let Some(request) = views::take_focus_request(ui.ctx()) {
            self.state.view.maximised = request;
        }
        if let Some(drag) = views::rlocus::take_pole_drag(ui.ctx()) {
            self.state.apply_pole_drag(drag);
        }
        for a in actions {
            self.act(a);
        }
        // One history step per finished edit: not while a pointer button is held (a slider
        // or plot drag) or a text field has the keyboard (typing a number).
        let editing =
            ui.ctx().input(|i| i.pointer.any_down()) || ui.ctx().egui_wants_keyboard_input();
        self.editing = editing;
        self.history.observe(&self.edited(), editing);
        self.state.request_if_changed(false);
        // A result computed in place after the views were drawn (an edit applied by an action)
        // shows in the next frame; one taken mid-frame (above) needs no extra frame — egui
        // already paints once more after every input event.
        if self.state.poll() {
            ui.ctx().request_repaint();
        }
        if self.state.is_busy() || self.pick.is_some() || self.png.is_some() {
            ui.ctx()
                .request_repaint_after(std::time::Duration::from_millis(30));
        }
    }

    /// The keyboard shortcuts ([`SHORTCUTS`]); none while a text field has the keyboard (it
    /// has its own, undo included).
    fn keyboard_shortcuts(&mut self, ctx: &egui::Context) {
        if ctx.egui_wants_keyboard_input() {
            return;
        }
        use egui::{Key, Modifiers};
        let none = Modifiers::NONE;
        let pressed = |m: Modifiers, k: Key| ctx.input_mut(|i| i.consume_key(m, k));
        if pressed(Modifiers::COMMAND | Modifiers::SHIFT, Key::Z)
            || pressed(Modifiers::COMMAND, Key::Y)
        {
            self.redo();
        } else if pressed(Modifiers::COMMAND, Key::Z) {
            self.undo();
        }
        let tab_keys = [
            Key::Num1,
            Key::Num2,
            Key::Num3,
            Key::Num4,
            Key::Num5,
            Key::Num6,
            Key::Num7,
        ];
        for (key, tab) in tab_keys.into_iter().zip(Tab::ALL) {
            if pressed(none, key) {
                self.state.view.tab = tab;
            }
        }
        if pressed(none, Key::P) {
            self.state.view.presentation = !self.state.view.presentation;
        }
        if pressed(none, Key::D) {
            self.state.view.design_panel = !self.state.view.design_panel;
        }
        if pressed(none, Key::F) {
            views::rlocus::request_fit_all(ctx);
        }
        if pressed(none, Key::R) {
            self.state.reset_classical();
            self.state.reset_mf();
            self.state.info = Some("paper values (Ctrl+Z undoes)".into());
        }
        if pressed(none, Key::E) {
            if let Some(kind) = tab_view(&self.state.view) {
                self.export_png(ctx, kind, self.state.view.maximised);
            }
        }
        // A Shift the pattern does not name is ignored (egui's `matches_logically`), so this
        // also takes the ? typed with Shift.
        if pressed(none, Key::F1) || pressed(none, Key::Questionmark) {
            self.help = !self.help;
        } else if self.help && pressed(none, Key::Escape) {
            self.help = false;
        }
    }

    /// The keyboard-shortcut overlay (F1 or ?).
    fn help_window(&mut self, ctx: &egui::Context) {
        let mut open = self.help;
        centered_window("Keyboard shortcuts", &mut open).show(ctx, |ui| {
            egui::Grid::new("shortcuts").striped(true).show(ui, |ui| {
                for (keys, what) in SHORTCUTS {
                    ui.strong(keys);
                    ui.label(what);
                    ui.end_row();
                }
            });
            ui.label(egui::RichText::new("(not while a number field is being typed in)").small());
        });
        self.help = open;
    }

    /// Undoes the last design change — gains, weights, ranges or requirements (the app's Undo
    /// button and Ctrl+Z).
    pub fn undo(&mut self) {
        let mut e = self.edited();
        if self.history.undo(&mut e) {
            e.restore(&mut self.state);
            self.state.info = Some("undone".into());
        }
    }

    /// Redoes the last undone design change (Redo, Ctrl+Shift+Z, Ctrl+Y).
    pub fn redo(&mut self) {
        let mut e = self.edited();
        if self.history.redo(&mut e) {
            e.restore(&mut self.state);
            self.state.info = Some("redone".into());
        }
    }

    fn top_bar(&mut self, ui: &mut egui::Ui) {
        ui.horizontal_wrapped(|ui| {
            ui.strong("aeroservo");
            ui.separator();
            for t in Tab::ALL {
                ui.selectable_value(&mut self.state.view.tab, t, t.title());
            }
            ui.separator();
            ui.toggle_value(&mut self.state.view.design_panel, "Design panel")
                .on_hover_text("hide the design panel to give the view the whole window");
            ui.toggle_value(&mut self.state.view.presentation, "Presentation mode")
                .on_hover_text("large fonts, thick lines, light high-contrast theme");
            if let Some(kind) = tab_view(&self.state.view) {
                if ui.button("Export PNG").clicked() {
                    self.export_png(ui.ctx(), kind, None);
                }
                if ui
                    .button("Export SVG")
                    .on_hover_text("vector figure of this view, for papers and slides")
                    .clicked()
                {
                    self.export_svg(ui.ctx(), kind, None);
                }
                if ui.button("Export CSV").clicked() {
                    self.export_csv(kind);
                }
            }
            ui.menu_button("Export design", |ui| {
                use crate::interchange::export::{ExportDesign, ExportFormat};
                for which in [ExportDesign::Classical, ExportDesign::ModelFollowing] {
                    ui.label(egui::RichText::new(which.name()).strong());
                    for format in ExportFormat::ALL {
                        let label = format!("{} (.{})", format.name(), format.extension());
                        if ui.button(label).clicked() {
                            self.export_design(which, format);
                            ui.close();
                        }
                    }
                }
            })
            .response
            .on_hover_text(
                "the design as state space for MATLAB/Octave, python-control and NumPy \
                 (as `aeroservo export`)",
            );
            #[cfg(target_arch = "wasm32")]
            if ui
                .button("Copy link")
                .on_hover_text(
                    "copy this page's address: it holds the whole design (model included), \
                     so whoever opens it sees this design",
                )
                .clicked()
            {
                self.copy_link(ui.ctx());
            }
            if ui
                .button("?")
                .on_hover_text("keyboard shortcuts (F1)")
                .clicked()
            {
                self.help = !self.help;
            }
        });
    }

    /// The row above a maximised plot: the way back and the plot's own exports.
    fn maximised_bar(&mut self, ui: &mut egui::Ui, id: views::PlotId) {
        ui.horizontal_wrapped(|ui| {
            if ui
                .button("Show all plots (Esc)")
                .on_hover_text("leave the maximised plot")
                .clicked()
            {
                self.state.view.maximised = None;
            }
            ui.separator();
            ui.label("Export this plot:");
            if ui
                .button("PNG")
                .on_hover_text("this plot alone, as the snapshot draws it")
                .clicked()
            {
                self.export_png(ui.ctx(), id.view, Some(id));
            }
            if ui
                .button("SVG")
                .on_hover_text("this plot alone, as a vector figure")
                .clicked()
            {
                self.export_svg(ui.ctx(), id.view, Some(id));
            }
        });
    }

    /// The file stem of an export of `kind`, or of its plot `focus` alone (the name the view
    /// reported for it, e.g. `rlocus_k22`).
    fn export_stem(ctx: &egui::Context, kind: ViewKind, focus: Option<views::PlotId>) -> String {
        match focus {
            None => kind.name().to_string(),
            Some(id) => views::drawn_plots(ctx)
                .into_iter()
                .find(|p| p.id == id)
                .map_or_else(|| format!("{}_{}", kind.name(), id.index + 1), |p| p.name),
        }
    }

    /// The status line; it wraps rather than clip (a long save path, a narrow window), and
    /// names the model by its file alone where its description does not fit.
    fn status_line(&self, ui: &mut egui::Ui) {
        ui.horizontal_wrapped(|ui| {
            let s = &self.state;
            let t = match s.last_compute_ms {
                Some(_) if !s.view.show_timing => "last recompute: done".to_string(),
                Some(ms) if ms.is_finite() => format!("last recompute {ms:.1} ms"),
                Some(_) => "last recompute: done".to_string(),
                None => "computing…".to_string(),
            };
            ui.label(t);
            if s.is_busy() {
                ui.spinner();
            }
            ui.separator();
            let full = format!("model: {} ({})", s.model.name, s.model_name);
            let width = views::body_text_width(ui, &full);
            // What is left of this row (a wrapping layout's available width is the whole row).
            let left = ui.max_rect().right() - ui.cursor().min.x - ui.spacing().item_spacing.x;
            if width <= left {
                ui.label(full);
            } else {
                ui.label(format!("model: {}", s.model_name))
                    .on_hover_text(&s.model.name);
            }
            if let Some(info) = &s.info {
                ui.separator();
                ui.label(info);
            }
        });
    }

    fn act(&mut self, a: DesignAction) {
        match a {
            DesignAction::ShippedModel(name) => match shipped_model(&name) {
                Ok(m) => self.state.set_model(m, name, None),
                Err(e) => self.state.error = Some(e),
            },
            DesignAction::LoadModelFile => self.pick_or_prompt(
                PickKind::Model,
                "Load model",
                &crate::interchange::MODEL_EXTENSIONS,
            ),
            DesignAction::LoadDesign => {
                self.pick_or_prompt(PickKind::Design, "Load design", &["toml"])
            }
            DesignAction::TypePath => {
                self.path_prompt = Some(PathPrompt {
                    kind: Some(PickKind::Any),
                    ..Default::default()
                });
            }
            DesignAction::Undo => self.undo(),
            DesignAction::Redo => self.redo(),
            DesignAction::SaveDesign if !self.state.invalid.is_empty() => {
                self.state.error = Some(format!(
                    "not saved: {} (fix the outlined field first)",
                    self.state.invalid[0].user_message()
                ));
            }
            DesignAction::SaveDesign => {
                let text = self.state.design_file().to_toml_string();
                self.report_save(platform::save_file("design.toml", text.into_bytes()));
            }
        }
    }

    fn report_save(&mut self, r: Result<String, String>) {
        match r {
            Ok(where_) => self.state.info = Some(format!("saved {where_}")),
            Err(e) => self.state.error = Some(e),
        }
    }

    /// Opens the file dialog, or, where there is none ([`Self::file_dialog`]), the typed-path
    /// window at once with the reason.
    fn pick_or_prompt(&mut self, kind: PickKind, title: &str, extensions: &[&str]) {
        match &self.file_dialog {
            Ok(()) => self.pick = Some((kind, platform::pick_file(title, extensions))),
            Err(reason) => {
                self.path_prompt = Some(PathPrompt {
                    kind: Some(kind),
                    reason: Some(reason.clone()),
                    ..Default::default()
                });
            }
        }
    }

    /// Says there is no file dialog (`Err(reason)`) or that there is one: "Load …" then opens
    /// the typed-path window instead. The app finds this out itself at start
    /// ([`platform::file_dialog_available`]); tests set it.
    pub fn set_file_dialog(&mut self, available: Result<(), String>) {
        self.file_dialog = available;
    }

    /// The typed-path window (native; the browser has no paths to type).
    fn path_prompt_window(&mut self, ctx: &egui::Context) {
        let Some(mut p) = self.path_prompt.take() else {
            return;
        };
        let mut open = true;
        let mut submit = false;
        let what = match p.kind {
            Some(PickKind::Model) => "model file (.toml, .mat, .npz)",
            Some(PickKind::Design) => "design file (.toml)",
            _ => "model or design file",
        };
        centered_window("Open a file by path", &mut open).show(ctx, |ui| {
            if let Some(r) = &p.reason {
                ui.colored_label(ui.visuals().warn_fg_color, r);
            }
            ui.label(format!("Path of the {what}:"));
            // Read before the field takes the key (a single-line field consumes Enter).
            let enter_pressed = ui.input(|i| i.key_pressed(egui::Key::Enter));
            let edit = ui.add(
                egui::TextEdit::singleline(&mut p.text)
                    .hint_text("/home/me/models/aircraft.toml")
                    .desired_width(420.0),
            );
            if ui.memory(|m| m.focused().is_none()) {
                edit.request_focus();
            }
            let enter = enter_pressed && (edit.lost_focus() || edit.has_focus());
            if let Some(e) = &p.problem {
                ui.colored_label(ui.visuals().error_fg_color, e);
            }
            ui.horizontal(|ui| {
                submit = ui.button("Open").clicked() || enter;
                if ui.button("Cancel").clicked() {
                    p.text.clear();
                    p.kind = None;
                }
            });
            ui.label(
                egui::RichText::new("a file dropped on the window opens the same way").small(),
            );
        });
        if !open || p.kind.is_none() {
            return;
        }
        if submit {
            match self.open_path(p.kind.unwrap_or(PickKind::Any), p.text.trim()) {
                Ok(()) => return,
                Err(e) => p.problem = Some(e),
            }
        }
        self.path_prompt = Some(p);
    }

    /// Reads and opens a model or design file from a path (typed or dropped), with the size
    /// checks of `--model`; a model TOML's `matrices = "FILE"` resolves next to it.
    #[cfg(not(target_arch = "wasm32"))]
    fn open_path(&mut self, kind: PickKind, path: &str) -> Result<(), String> {
        if path.is_empty() {
            return Err("type a path first".into());
        }
        let path = std::path::Path::new(path);
        let bytes = Model::read_bytes(path).map_err(|e| e.to_string())?;
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| path.display().to_string());
        self.open_file(kind, &name, &bytes, path.parent())?;
        self.state.info = Some(format!("opened {}", path.display()));
        Ok(())
    }

    #[cfg(target_arch = "wasm32")]
    fn open_path(&mut self, _kind: PickKind, _path: &str) -> Result<(), String> {
        Err("the browser cannot open a typed path: use the upload dialog or drop the file".into())
    }

    fn poll_files(&mut self) {
        if let Some((kind, rx)) = &self.pick {
            match rx.try_recv() {
                Ok(Ok((name, bytes))) => {
                    let kind = *kind;
                    self.pick = None;
                    if let Err(e) = self.open_file(kind, &name, &bytes, None) {
                        self.state.error = Some(e);
                    }
                }
                Ok(Err(e)) => {
                    self.pick = None;
                    self.state.error = Some(e);
                }
                Err(std::sync::mpsc::TryRecvError::Empty) => {}
                Err(std::sync::mpsc::TryRecvError::Disconnected) => self.pick = None,
            }
        }
        if let Some(rx) = &self.png {
            match rx.try_recv() {
                Ok(Ok((name, bytes))) => {
                    self.png = None;
                    let r = platform::save_file(&name, bytes);
                    self.report_save(r);
                }
                Ok(Err(e)) => {
                    self.png = None;
                    self.state.error = Some(e);
                }
                Err(std::sync::mpsc::TryRecvError::Empty) => {}
                Err(std::sync::mpsc::TryRecvError::Disconnected) => {
                    self.png = None;
                    self.state.error = Some("PNG export failed: no image came back".into());
                }
            }
        }
    }

    /// Files dropped on the window: a design file opens as "Load design…" does, anything else
    /// (.toml, .mat, .npz) as "Load model file…" ([`file_kind`]); natively read from the
    /// dropped path with the checks of `--model`.
    #[cfg(not(target_arch = "wasm32"))]
    fn open_dropped(&mut self, ctx: &egui::Context) {
        let dropped = ctx.input(|i| i.raw.dropped_files.clone());
        for f in dropped {
            let path = f.path().display().to_string();
            if let Err(e) = self.open_path(PickKind::Any, &path) {
                self.state.error = Some(e);
            }
        }
    }

    /// In the browser a dropped file is read asynchronously and opened when it arrives (as an
    /// upload is, through [`Self::poll_files`]).
    #[cfg(target_arch = "wasm32")]
    fn open_dropped(&mut self, ctx: &egui::Context) {
        let dropped = ctx.input(|i| i.raw.dropped_files.clone());
        let Some(f) = dropped.into_iter().next() else {
            return;
        };
        let (tx, rx) = std::sync::mpsc::channel();
        let repaint = ctx.clone();
        wasm_bindgen_futures::spawn_local(async move {
            let name = f
                .path()
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_else(|| "dropped file".into());
            let r = f.bytes_async().await.map(|b| (name, b));
            let _ = tx.send(r);
            repaint.request_repaint();
        });
        self.pick = Some((PickKind::Any, rx));
    }

    /// Opens a picked model or design file; on error (said with the file's name) the design
    /// is kept. `base_dir` is the file's folder when known (a typed or dropped path).
    fn open_file(
        &mut self,
        kind: PickKind,
        name: &str,
        bytes: &[u8],
        base_dir: Option<&std::path::Path>,
    ) -> Result<(), String> {
        use crate::interchange::ModelFormat;
        let kind = match kind {
            PickKind::Any => file_kind(name, bytes),
            k => k,
        };
        if kind != PickKind::Design {
            // .toml, .mat or .npz: the same loader as the command line's --model (without a
            // folder, an upload, a TOML's matrices = "FILE" is refused with a message).
            let m = crate::interchange::model_from_bytes(bytes, name, base_dir)
                .map_err(|e| format!("{name}: {e}"))?;
            // The design file keeps the model as self-contained TOML: the file's own text
            // when it stands alone (not a .mat/.npz, no matrices = "FILE" beside it).
            let text = match std::str::from_utf8(bytes) {
                Ok(t)
                    if !matches!(
                        ModelFormat::of(name),
                        Some(ModelFormat::Mat) | Some(ModelFormat::Npz)
                    ) && (base_dir.is_none() || Model::from_toml_str(t, name).is_ok()) =>
                {
                    t.to_string()
                }
                _ => crate::interchange::model_to_toml(&m),
            };
            self.state.set_model(m, name.to_string(), Some(text));
            return Ok(());
        }
        let text =
            std::str::from_utf8(bytes).map_err(|_| format!("{name}: not a UTF-8 text file"))?;
        DesignFile::from_toml_str(text)
            .and_then(|d| self.state.load_design(&d))
            .map_err(|e| format!("{name}: {e}"))
    }

    /// The current design written as `aeroservo export` writes it
    /// ([`crate::interchange::export`]).
    fn export_design(
        &mut self,
        which: crate::interchange::export::ExportDesign,
        format: crate::interchange::export::ExportFormat,
    ) {
        let Some(c) = &self.state.computed else {
            return;
        };
        let r = crate::interchange::export::Export::new(&c.studio.design, which)
            .and_then(|e| e.to_bytes(format))
            .map_err(|e| e.to_string())
            .and_then(|bytes| {
                let name = format!("{}.{}", which.name(), format.extension());
                platform::save_file(&name, bytes)
            });
        self.report_save(r);
    }

    /// What an export of `kind` draws: the last computation, with the Map tab's figure for
    /// the map (`None`, with a note, while it is still being computed).
    fn export_source(&mut self, kind: ViewKind) -> Option<std::sync::Arc<worker::Computed>> {
        let mut c = self.state.computed.clone()?;
        if kind == ViewKind::Map {
            match self.map.figure() {
                Some(f) => std::sync::Arc::make_mut(&mut c).map = Some(f),
                None => {
                    self.state.info = Some("the design map is still being computed".into());
                    return None;
                }
            }
        }
        Some(c)
    }

    fn export_csv(&mut self, kind: ViewKind) {
        let Some(c) = self.export_source(kind) else {
            return;
        };
        let csv = views::view_csv(kind, &c, self.state.view.tau_s);
        let r = platform::save_file(&format!("{}.csv", kind.name()), csv.into_bytes());
        self.report_save(r);
    }

    /// The view (or its plot `focus` alone) as SVG ([`export::render_svg`]: egui layout only,
    /// no renderer; tens of milliseconds, so on the UI thread), natively and in the browser.
    fn export_svg(&mut self, ctx: &egui::Context, kind: ViewKind, focus: Option<views::PlotId>) {
        let Some(c) = self.export_source(kind) else {
            return;
        };
        let opts = export::SnapshotOptions {
            tau_s: self.state.view.tau_s,
            presentation: self.state.view.presentation,
            focus,
            requirements: self.state.requirements,
            ..Default::default()
        };
        let svg = export::render_svg(kind, &c, &opts);
        let stem = Self::export_stem(ctx, kind, focus);
        let r = platform::save_file(&format!("{stem}.svg"), svg.into_bytes());
        self.report_save(r);
    }

    /// Renders the view offscreen (as `aeroservo snapshot` does) on a helper thread.
    #[cfg(not(target_arch = "wasm32"))]
    fn export_png(&mut self, ctx: &egui::Context, kind: ViewKind, focus: Option<views::PlotId>) {
        let Some(c) = self.export_source(kind) else {
            return;
        };
        let (tx, rx) = std::sync::mpsc::channel();
        let tau = self.state.view.tau_s;
        let presentation = self.state.view.presentation;
        let requirements = self.state.requirements;
        let stem = Self::export_stem(ctx, kind, focus);
        let ctx = ctx.clone();
        self.state.info = Some(format!("rendering {stem}.png…"));
        std::thread::spawn(move || {
            let opts = export::SnapshotOptions {
                tau_s: tau,
                presentation,
                focus,
                requirements,
                ..Default::default()
            };
            let r = export::render_png(kind, &c, &opts)
                .map(|bytes| (format!("{stem}.png"), bytes))
                .map_err(|e| format!("PNG export failed: {e}"));
            let _ = tx.send(r);
            ctx.request_repaint();
        });
        self.png = Some(rx);
    }

    /// In the browser (no offscreen renderer): asks eframe for a screenshot of the next frame
    /// and crops it to the view's rectangle of the last frame; [`Self::poll_files`] downloads it.
    /// A maximised plot (`focus`) is what the view shows, so the crop holds it alone.
    #[cfg(target_arch = "wasm32")]
    fn export_png(&mut self, ctx: &egui::Context, kind: ViewKind, focus: Option<views::PlotId>) {
        let Some(rect) = self.view_rect else {
            return;
        };
        let (tx, rx) = std::sync::mpsc::channel();
        let pixels_per_point = ctx.pixels_per_point();
        let repaint = ctx.clone();
        let stem = Self::export_stem(ctx, kind, focus);
        self.state.info = Some(format!("rendering {stem}.png…"));
        ctx.send_viewport_cmd(egui::ViewportCommand::Screenshot(
            egui::ScreenshotCallback::new(move |image| {
                let r = view_png::crop_to_png(&image, rect, pixels_per_point)
                    .map(|bytes| (format!("{stem}.png"), bytes));
                let _ = tx.send(r);
                repaint.request_repaint();
            }),
        ));
        self.png = Some(rx);
    }

    /// The design to keep (in the storage, in the page URL) once it changed: none while an
    /// edit is under way, before the first result, while an error shows (the inputs may be
    /// the bad ones), or while a field is not valid.
    fn settled_design(&self, last: Option<&DesignFile>) -> Option<DesignFile> {
        if self.editing
            || self.state.computed.is_none()
            || self.state.error.is_some()
            || !self.state.invalid.is_empty()
        {
            return None;
        }
        if last.is_some_and(|d| self.state.design_is(d)) {
            return None;
        }
        Some(self.state.design_file())
    }

    /// Writes the design into `storage` ([`DESIGN_KEY`]) when it changed (and persistence is
    /// on), and flushes it: the storage is current after every finished edit, in the browser
    /// (localStorage) and natively (eframe's app.ron, written on a helper thread; eframe
    /// itself would only write it at its next autosave frame or on a clean exit). eframe's
    /// [`eframe::App::save`] calls it, and [`eframe::App::ui`] after every frame.
    pub fn save_design(&mut self, storage: &mut dyn eframe::Storage) {
        if !self.persist {
            return;
        }
        if let Some(d) = self.settled_design(self.last_saved.as_ref()) {
            storage.set_string(DESIGN_KEY, d.to_toml_string());
            storage.flush();
            self.last_saved = Some(d);
        }
    }

    /// Keeps the page URL's fragment on the current design (`history.replaceState`: no new
    /// history entry per edit), so that the address bar is always a link to it.
    #[cfg(target_arch = "wasm32")]
    fn update_link(&mut self) {
        if let Some(d) = self.settled_design(self.last_linked.as_ref()) {
            if let Err(e) = web_link::browser::replace_fragment(&web_link::fragment(&d)) {
                log::warn!("{e}");
            }
            self.last_linked = Some(d);
        }
    }

    /// "Copy link": the page URL with the current design in its fragment, to the clipboard.
    #[cfg(target_arch = "wasm32")]
    fn copy_link(&mut self, ctx: &egui::Context) {
        let d = self.state.design_file();
        let fragment = web_link::fragment(&d);
        let _ = web_link::browser::replace_fragment(&fragment);
        self.last_linked = Some(d);
        match web_link::browser::href() {
            Some(url) => {
                let url = web_link::with_fragment(&url, &fragment);
                self.state.info = Some(format!("link copied ({} characters)", url.len()));
                ctx.copy_text(url);
            }
            None => self.state.error = Some("could not read the page URL".into()),
        }
    }
}

/// The design autosaved by versions before eframe's storage kept it (native:
/// `$XDG_CONFIG_HOME/aeroservo/last_design.toml`), read once when the storage has none.
#[cfg(not(target_arch = "wasm32"))]
fn legacy_autosave() -> Option<String> {
    let base = std::env::var_os("XDG_CONFIG_HOME")
        .map(std::path::PathBuf::from)
        .filter(|p| p.is_absolute())
        .or_else(|| std::env::var_os("APPDATA").map(std::path::PathBuf::from))
        .or_else(|| {
            std::env::var_os("HOME").map(|h| std::path::PathBuf::from(h).join(".config"))
        })?;
    std::fs::read_to_string(base.join("aeroservo").join("last_design.toml")).ok()
}

#[cfg(target_arch = "wasm32")]
fn legacy_autosave() -> Option<String> {
    None
}

fn tab_view(view: &state::ViewState) -> Option<ViewKind> {
    match view.tab {
        Tab::RootLoci => Some(ViewKind::RootLoci),
        Tab::Bode => Some(ViewKind::Bode),
        Tab::Robustness => Some(ViewKind::Robustness),
        Tab::Tables => Some(ViewKind::Tables),
        Tab::Steps if view.steps_delay => Some(ViewKind::Delay),
        Tab::Steps => Some(ViewKind::Steps),
        Tab::Margins => Some(ViewKind::Margins),
        Tab::Map => Some(ViewKind::Map),
    }
}

/// A fixed, centred window with a close button (the shortcut list, the typed-path window).
fn centered_window<'a>(title: &'static str, open: &'a mut bool) -> egui::Window<'a> {
    egui::Window::new(title)
        .open(open)
        .collapsible(false)
        .resizable(false)
        .anchor(egui::Align2::CENTER_CENTER, egui::Vec2::ZERO)
}

/// The line above the view while fields are not valid: which ones, and that the views use
/// their last good values (each field's own message is beside it in the design panel).
fn invalid_fields_strip(ui: &mut egui::Ui, invalid: &[crate::core::design::inputs::InputError]) {
    let names: Vec<String> = invalid.iter().map(|e| e.field.to_string()).collect();
    let text = format!(
        "Not valid: {} — outlined in the design panel with the reason; the views use the last \
         good value until it is fixed",
        names.join(", ")
    );
    banner(ui, egui::Color32::from_rgb(120, 80, 0), &text, None);
}

fn error_banner(ui: &mut egui::Ui, e: &str, slot: &mut Option<String>) {
    let text = format!("Error: {e} — showing the last good design");
    banner(ui, egui::Color32::from_rgb(150, 20, 20), &text, Some(slot));
}

/// A line of white text on `fill` above the view; with `dismiss`, a button that clears it.
fn banner(
    ui: &mut egui::Ui,
    fill: egui::Color32,
    text: &str,
    dismiss: Option<&mut Option<String>>,
) {
    egui::Frame::new()
        .fill(fill)
        .inner_margin(6.0)
        .show(ui, |ui| {
            ui.horizontal_wrapped(|ui| {
                ui.colored_label(egui::Color32::WHITE, text);
                if let Some(slot) = dismiss {
                    if ui.button("dismiss").clicked() {
                        *slot = None;
                    }
                }
            });
        });
}

/// `frame` without its fill (see [`StudioApp::show`]: the clear colour paints it).
fn unfilled(frame: egui::Frame) -> egui::Frame {
    frame.fill(egui::Color32::TRANSPARENT)
}

impl eframe::App for StudioApp {
    /// The panels' colour: they are drawn unfilled over it ([`StudioApp::show`]).
    fn clear_color(&self, visuals: &egui::Visuals) -> [f32; 4] {
        visuals.panel_fill.to_normalized_gamma_f32()
    }

    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        let software = *self
            .software
            .get_or_insert_with(|| frame_is_software(frame));
        if software {
            // A software rasteriser pays per triangle: while a drag is under way, lines and
            // shapes are drawn without their anti-aliasing feather (half the triangles); the
            // frame after the release is drawn in full quality again.
            let dragging = ui.ctx().dragged_id().is_some();
            ui.ctx()
                .tessellation_options_mut(|o| o.feathering = !dragging);
        }
        self.show(ui);
        if let Some(storage) = frame.storage_mut() {
            self.save_design(storage);
        }
        #[cfg(target_arch = "wasm32")]
        self.update_link();
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        self.save_design(storage);
    }

    /// How often eframe writes its storage to disk natively (only when something changed);
    /// in the browser [`eframe::App::ui`] writes the design to localStorage as it changes.
    fn auto_save_interval(&self) -> std::time::Duration {
        std::time::Duration::from_secs(2)
    }

    /// Only the design is kept, not egui's widget memory (open menus, scroll offsets).
    fn persist_egui_memory(&self) -> bool {
        false
    }
}
