//! egui_kittest snapshots of every view at the paper's design (PNG under tests/snapshots/),
//! and of the whole app window.
//!
//! Refresh with `UPDATE_SNAPSHOTS=1 cargo test --test app_snapshots`.

use aeroservo::app::export::{snapshot_ui, SnapshotOptions};
use aeroservo::app::views::ViewKind;
use aeroservo::app::worker::{compute, Computed};
use aeroservo::app::{AppOptions, StudioApp};
use aeroservo::core::design::model::Model;
use aeroservo::core::design::pipeline::DesignInputs;
use egui_kittest::Harness;

fn paper() -> Computed {
    compute(&Model::elastic_transport(), &DesignInputs::default()).expect("paper design")
}

fn view_snapshot(kind: ViewKind) {
    let c = paper();
    let opts = SnapshotOptions::default();
    let mut harness = Harness::builder()
        .with_size(egui::vec2(800.0, 500.0))
        .with_pixels_per_point(1.0)
        .wgpu()
        .build_ui(move |ui| {
            aeroservo::app::state::apply_theme(ui.ctx(), false);
            egui::CentralPanel::default().show(ui, |ui| snapshot_ui(ui, kind, &c, &opts));
        });
    harness.run();
    harness.snapshot(format!("view_{}", kind.name()));
}

#[test]
fn snapshot_rlocus() {
    view_snapshot(ViewKind::RootLoci);
}

#[test]
fn snapshot_bode() {
    view_snapshot(ViewKind::Bode);
}

#[test]
fn snapshot_robustness() {
    view_snapshot(ViewKind::Robustness);
}

#[test]
fn snapshot_tables() {
    view_snapshot(ViewKind::Tables);
}

#[test]
fn snapshot_steps() {
    view_snapshot(ViewKind::Steps);
}

#[test]
fn snapshot_app_window() {
    let mut app = StudioApp::with_design(
        Model::elastic_transport(),
        "elastic_transport.toml".into(),
        DesignInputs::default(),
        AppOptions {
            background: false,
            persist: false,
        },
        None,
    );
    app.state_mut().view.show_timing = false;
    let mut harness = Harness::builder()
        .with_size(egui::vec2(800.0, 500.0))
        .with_pixels_per_point(1.0)
        .wgpu()
        .build_ui_state(|ui, app: &mut StudioApp| app.show(ui), app);
    harness.run_steps(4);
    assert!(harness.state().state().computed.is_some());
    assert!(harness.state().state().error.is_none());
    harness.snapshot("app_window");
}
