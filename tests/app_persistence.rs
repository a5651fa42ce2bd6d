//! The design kept between sessions and carried by shared links: the studio writes its design
//! into eframe's storage (a file natively, localStorage in the browser) as it changes, and a
//! new studio opens it again; a link's design (the URL fragment) wins over the stored one;
//! a bad stored design or link leaves an error banner and the next design in line.

mod common;

use std::collections::HashMap;

use aeroservo::app::state::DesignFile;
use aeroservo::app::{web_link, StudioApp, DESIGN_KEY};
use aeroservo::core::design::classical::ClassicalGains;
use egui_kittest::Harness;

/// eframe's storage in memory (what the file and localStorage backends do, minus the disk).
#[derive(Default)]
struct MemoryStorage(HashMap<String, String>);

impl eframe::Storage for MemoryStorage {
    fn get_string(&self, key: &str) -> Option<String> {
        self.0.get(key).cloned()
    }
    fn set_string(&mut self, key: &str, value: String) {
        self.0.insert(key.to_string(), value);
    }
    fn remove_string(&mut self, key: &str) {
        self.0.remove(key);
    }
    fn flush(&mut self) {}
}

fn harness(app: StudioApp) -> Harness<'static, StudioApp> {
    let mut h = Harness::builder()
        .with_size(egui::vec2(1200.0, 760.0))
        .with_pixels_per_point(1.0)
        .build_ui_state(|ui, app: &mut StudioApp| app.show(ui), app);
    common::settle(&mut h);
    h
}

fn k22(app: &StudioApp) -> f64 {
    app.state().inputs.classical.k22
}

/// A design file of the paper's model with this k22.
fn design_with_k22(k22: f64) -> DesignFile {
    let mut h = harness(StudioApp::restored(None, None, None));
    h.state_mut().state_mut().inputs.classical.k22 = k22;
    h.state().state().design_file()
}

#[test]
fn the_design_survives_a_restart_through_the_storage() {
    let mut store = MemoryStorage::default();
    let mut h = harness(StudioApp::restored(None, None, None));
    assert_eq!(k22(h.state()), ClassicalGains::PAPER.k22);
    h.state_mut().state_mut().inputs.classical.k22 = 0.43;
    common::settle(&mut h);
    h.state_mut().save_design(&mut store);
    let text = store
        .0
        .get(DESIGN_KEY)
        .expect("the design was stored")
        .clone();
    assert_eq!(
        DesignFile::from_toml_str(&text)
            .unwrap()
            .inputs
            .classical
            .k22,
        0.43
    );

    // Unchanged: not written again (the storage is written on change only).
    store.0.insert(DESIGN_KEY.into(), "sentinel".into());
    h.state_mut().save_design(&mut store);
    assert_eq!(store.0[DESIGN_KEY], "sentinel");
    store.0.insert(DESIGN_KEY.into(), text.clone());

    // The next session opens it, and its undo history starts there.
    let again = harness(StudioApp::restored(Some(&text), None, None));
    assert_eq!(k22(again.state()), 0.43);
    assert_eq!(again.state().state().error, None);
    assert_eq!(
        again.state().state().design_file(),
        h.state().state().design_file()
    );
}

#[test]
fn nothing_is_stored_without_persistence() {
    // The interaction tests' studio: persistence off.
    let mut h = common::app_harness();
    let mut store = MemoryStorage::default();
    h.state_mut().save_design(&mut store);
    assert!(store.0.is_empty());
}

#[test]
fn a_link_wins_over_the_stored_design() {
    let stored = design_with_k22(0.41).to_toml_string();
    let link = web_link::fragment(&design_with_k22(0.47));
    let app = harness(StudioApp::restored(Some(&stored), Some(&link), None));
    assert_eq!(k22(app.state()), 0.47);
    assert_eq!(app.state().state().error, None);
    // A fragment without a design is not a link: the stored design opens.
    let app = harness(StudioApp::restored(Some(&stored), Some("#top"), None));
    assert_eq!(k22(app.state()), 0.41);
    assert_eq!(app.state().state().error, None);
}

#[test]
fn a_bad_link_shows_an_error_and_opens_the_stored_design() {
    let stored = design_with_k22(0.41).to_toml_string();
    let link = web_link::fragment(&design_with_k22(0.47));
    let cut = &link[..link.len() / 2];
    let app = harness(StudioApp::restored(Some(&stored), Some(cut), None));
    assert_eq!(k22(app.state()), 0.41);
    // Still shown after the first computation came back.
    let e = app.state().state().error.clone().expect("an error banner");
    assert!(e.contains("link") && e.contains("last saved design"), "{e}");

    let app = StudioApp::restored(None, Some("#design=%%%"), None);
    assert_eq!(k22(&app), ClassicalGains::PAPER.k22);
    let e = app.state().error.clone().expect("an error banner");
    assert!(
        e.contains("not base64url") && e.contains("paper's design"),
        "{e}"
    );
}

#[test]
fn a_bad_stored_design_shows_an_error_and_opens_the_paper_design() {
    for stored in ["not = [toml", "model_name = \"nowhere.toml\"\n"] {
        let app = StudioApp::restored(Some(stored), None, None);
        assert_eq!(k22(&app), ClassicalGains::PAPER.k22);
        let e = app.state().error.clone().expect("an error banner");
        assert!(e.contains("could not restore the last design"), "{e}");
    }
}
