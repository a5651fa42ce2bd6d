//! Design-space map view (placeholder; being built).

use crate::core::model::Model;
use crate::core::pipeline::DesignInputs;

/// The map view's state (its own background computation included).
#[derive(Default)]
pub struct MapView {}

impl MapView {
    /// A new view.
    pub fn new() -> Self {
        MapView {}
    }

    /// Draws the map for `model` around `inputs`; a click sets the two swept gains in
    /// `inputs` (returns true when it changed them).
    pub fn ui(&mut self, ui: &mut egui::Ui, _model: &Model, _inputs: &mut DesignInputs) -> bool {
        ui.label("design-space map: not available yet");
        false
    }
}
