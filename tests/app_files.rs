//! Files (issue #13 point 5): without a file dialog "Load model file…" opens the typed-path
//! window at once with the reason; a typed path opens a model (its `matrices = "FILE"`
//! resolved next to it) or a design; a dropped file opens as a design when it is one, else as
//! a model; a bad path says why and keeps the design.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use egui_kittest::kittest::Queryable;

mod common;
use common::{app_harness, settle};

/// A dropped file for the harness (what eframe hands over natively).
#[derive(Debug)]
struct Dropped(PathBuf);

impl egui::DroppedFile for Dropped {
    fn path(&self) -> &Path {
        &self.0
    }
    fn bytes(&self) -> Result<Vec<u8>, String> {
        std::fs::read(&self.0).map_err(|e| e.to_string())
    }
}

fn models() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/models")
}

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("aeroservo-files-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

#[test]
fn without_a_dialog_load_asks_for_a_path_at_once() {
    let mut h = app_harness();
    h.state_mut()
        .set_file_dialog(Err("no file dialog here: test reason".into()));
    h.get_by_label("elastic_transport.toml").click();
    h.run_steps(2);
    h.get_by_label("Load model file…").click();
    h.run_steps(4);
    // At once (no 5–9 s wait for a dialog that never comes): the window and the reason.
    h.get_by_label("Open a file by path");
    h.get_by_label("no file dialog here: test reason");

    // A path that does not exist: said in the window, nothing else changes.
    h.get_by_role(egui::accesskit::Role::TextInput)
        .type_text("/nonexistent/model.toml");
    h.run_steps(1);
    h.get_by_label("Open").click();
    h.run_steps(2);
    h.get_by_label_contains("/nonexistent/model.toml");
    assert_eq!(h.state().state().model_name, "elastic_transport.toml");

    // A real model file, typed: it opens, the window closes, the views recompute.
    let path = models().join("elastic_transport_24.toml");
    let field = h.get_by_role(egui::accesskit::Role::TextInput);
    field.focus();
    h.run_steps(1);
    for _ in 0..40 {
        h.key_press(egui::Key::Backspace);
    }
    h.get_by_role(egui::accesskit::Role::TextInput)
        .type_text(&path.display().to_string());
    h.run_steps(1);
    h.get_by_label("Open").click();
    settle(&mut h);
    let st = h.state().state();
    assert_eq!(st.model_name, "elastic_transport_24.toml");
    assert!(st.error.is_none(), "{:?}", st.error);
    assert!(h.query_by_label("Open a file by path").is_none());
    assert_eq!(
        h.state()
            .state()
            .computed
            .as_ref()
            .expect("computed")
            .studio
            .plant
            .poles
            .len(),
        24
    );
}

#[test]
fn open_path_opens_a_design_file() {
    let mut h = app_harness();
    // A design with k22 = 0.125, written as the app saves it.
    let mut d = h.state().state().design_file();
    d.inputs.classical.k22 = 0.125;
    let dir = temp_dir("design");
    let path = dir.join("lecture.toml");
    std::fs::write(&path, d.to_toml_string()).expect("write");

    h.get_by_label("Open path…").click();
    h.run_steps(4);
    h.get_by_role(egui::accesskit::Role::TextInput)
        .type_text(&path.display().to_string());
    h.run_steps(1);
    h.key_press(egui::Key::Enter);
    settle(&mut h);
    assert!(
        h.query_by_label("Open a file by path").is_none(),
        "Enter opens it"
    );
    let st = h.state().state();
    assert_eq!(st.inputs.classical.k22, 0.125);
    assert_eq!(
        st.computed
            .as_ref()
            .expect("computed")
            .studio
            .inputs
            .classical
            .k22,
        0.125
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn dropped_files_open_as_design_or_model() {
    let mut h = app_harness();
    // A design file dropped: the design opens.
    let mut d = h.state().state().design_file();
    d.inputs.classical.kcf = -2.25;
    let dir = temp_dir("drop");
    let design = dir.join("dropped_design.toml");
    std::fs::write(&design, d.to_toml_string()).expect("write");
    h.input_mut()
        .dropped_files
        .push(Arc::new(Dropped(design.clone())));
    settle(&mut h);
    assert_eq!(h.state().state().inputs.classical.kcf, -2.25);

    // A model file dropped: the model opens, the design inputs stay.
    h.input_mut()
        .dropped_files
        .push(Arc::new(Dropped(models().join("d_nonzero_stable.toml"))));
    settle(&mut h);
    let st = h.state().state();
    assert_eq!(st.model_name, "d_nonzero_stable.toml");
    assert_eq!(st.inputs.classical.kcf, -2.25);
    assert!(st.error.is_none(), "{:?}", st.error);

    // A file that is not there: the banner says which, the model stays.
    h.input_mut()
        .dropped_files
        .push(Arc::new(Dropped(dir.join("gone.toml"))));
    h.run_steps(2);
    let st = h.state().state();
    assert!(
        st.error.as_deref().is_some_and(|e| e.contains("gone.toml")),
        "{:?}",
        st.error
    );
    assert_eq!(st.model_name, "d_nonzero_stable.toml");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A model TOML whose matrices live in a file beside it (`matrices = "FILE"`) opens from a
/// dropped path, and the design keeps a self-contained copy of the model: the design file
/// (storage, link) reopens it without that folder.
#[test]
fn a_dropped_model_with_a_matrices_file_is_kept_self_contained() {
    let mut h = app_harness();
    let path = models().join("interchange/elastic_transport_matrices.toml");
    h.input_mut().dropped_files.push(Arc::new(Dropped(path)));
    settle(&mut h);
    let st = h.state().state();
    assert!(st.error.is_none(), "{:?}", st.error);
    assert_eq!(st.model_name, "elastic_transport_matrices.toml");
    let d = st.design_file();
    let text = d.model_toml.as_deref().expect("the model's TOML is kept");
    aeroservo::core::design::model::Model::from_toml_str(text, "kept")
        .expect("the kept TOML stands alone");
    d.model().expect("the design file reopens its model");
}
