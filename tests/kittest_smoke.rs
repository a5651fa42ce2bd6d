//! Smoke test: egui_kittest with its wgpu renderer works on this machine (lavapipe in CI).
//!
//! Refresh the snapshot with `UPDATE_SNAPSHOTS=1 cargo test --test kittest_smoke`.

use egui_kittest::kittest::Queryable;
use egui_kittest::Harness;

#[test]
fn label_and_slider_snapshot() {
    let mut harness = Harness::builder()
        .with_size(egui::vec2(260.0, 70.0))
        .wgpu()
        .build_ui_state(
            |ui, gain: &mut f64| {
                egui::CentralPanel::default().show(ui, |ui| {
                    ui.label("Pitch-rate gain");
                    ui.add(egui::Slider::new(gain, 0.0..=10.0).text("Kq"));
                });
            },
            2.0,
        );
    harness.run();

    // A slider's label also names its value box: find the slider by role, not by label.
    let slider = harness.get_by_role(egui::Role::Slider);

    // Drag the handle from the left end of the track towards the middle.
    let rect = slider.rect();
    let from = egui::pos2(rect.left() + 2.0, rect.center().y);
    let to = egui::pos2(rect.center().x, rect.center().y);
    harness.hover_at(from);
    harness.drag_at(from);
    harness.run();
    harness.hover_at(to);
    harness.run();
    harness.drop_at(to);
    harness.run();
    let dragged = *harness.state();
    assert!(
        dragged > 2.0 && dragged < 10.0,
        "drag should move the gain towards the middle, got {dragged}"
    );

    // Set an exact value the way assistive technology would.
    harness
        .get_by_role(egui::Role::Slider)
        .set_value_accesskit(7.5);
    harness.run();
    assert_eq!(*harness.state(), 7.5);

    harness.snapshot("smoke");
}
