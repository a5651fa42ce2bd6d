//! The interactive studio (egui/eframe with the wgpu renderer). Placeholder: being built.

/// The studio application.
pub struct StudioApp {}

impl StudioApp {
    /// Creates the app (native and web).
    pub fn new(_cc: &eframe::CreationContext<'_>) -> Self {
        StudioApp {}
    }
}

impl eframe::App for StudioApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        ui.heading("aeroservo");
    }
}

pub mod map_view;
pub mod platform;
