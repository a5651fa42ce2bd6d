//! The app's Export design menu and Export SVG button write what `aeroservo export` and
//! `aeroservo snapshot --out F.svg` write, the Map tab has a hover readout and Export
//! CSV/SVG/PNG, and a `.mat` model dropped on the window loads. Native saving goes into the working directory
//! (`app::platform::save_file`), so this test binary runs alone in a temporary folder.

use egui_kittest::kittest::{NodeT, Queryable};

mod common;
use common::{app_harness, settle};

/// A file dropped on the window (native: egui hands over its path).
#[derive(Debug)]
struct Dropped(std::path::PathBuf);

impl egui::DroppedFile for Dropped {
    fn path(&self) -> &std::path::Path {
        &self.0
    }
    fn bytes(&self) -> Result<Vec<u8>, String> {
        std::fs::read(&self.0).map_err(|e| e.to_string())
    }
}

#[test]
fn export_design_menu_svg_button_and_dropped_model() {
    let dir = std::env::temp_dir().join(format!("aeroservo-app-export-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::env::set_current_dir(&dir).unwrap();

    let mut h = app_harness();

    // Export design → the classical design's JSON (the first "json (.json)" entry).
    h.get_by_label("Export design").click();
    h.run();
    h.get_all_by_label("json (.json)")
        .next()
        .expect("json entry")
        .click();
    h.run();
    let text = std::fs::read_to_string(dir.join("classical.json")).expect("classical.json");
    let v: serde_json::Value = serde_json::from_str(&text).expect("JSON");
    assert_eq!(v["design"], "classical", "{v}");
    let k = &v["matrices"]["K"];
    assert!(k.is_array(), "K in {v}");

    // Export SVG of the current view (Root loci).
    h.get_by_label("Export SVG").click();
    h.run();
    let svg = std::fs::read_to_string(dir.join("rlocus.svg")).expect("rlocus.svg");
    assert!(svg.starts_with("<?xml") && svg.trim_end().ends_with("</svg>"));
    assert!(
        svg.contains("<polygon") || svg.contains("<polyline"),
        "curves in the SVG"
    );

    // The Map tab: its map is computed in the background; then the hover readout names the
    // gains and the quantity with units, and Export CSV / SVG / PNG write the map.
    h.get_by_label("Map").click();
    h.run();
    for _ in 0..2000 {
        if h.state().map_view().figure().is_some() {
            break;
        }
        h.step();
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    assert!(
        h.state().map_view().figure().is_some(),
        "the map was computed"
    );
    h.hover_at(egui::pos2(750.0, 420.0));
    for _ in 0..40 {
        h.step();
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    // The tooltip (and the map widget it describes) carry the readout.
    let readout = h
        .query_all_by_label_contains("k22 = ")
        .next()
        .expect("hover readout");
    let text = readout.accesskit_node().label().unwrap_or_default();
    assert!(
        text.contains("rad/(rad/s)") && text.contains("τ_max") && text.contains("delay margin"),
        "{text}"
    );
    h.get_by_label("Export CSV").click();
    h.run();
    let csv = std::fs::read_to_string(dir.join("map.csv")).expect("map.csv");
    assert!(
        csv.starts_with("k22,k11,tau_max_s,"),
        "{}",
        &csv[..80.min(csv.len())]
    );
    assert!(csv
        .lines()
        .next()
        .unwrap_or_default()
        .contains("delay_margin_s"));
    h.get_by_label("Export SVG").click();
    h.run();
    let svg = std::fs::read_to_string(dir.join("map.svg")).expect("map.svg");
    assert!(
        svg.contains(r#"<g shape-rendering="crispEdges">"#) && svg.contains(">τ_max (s)</text>")
    );
    h.get_by_label("Export PNG").click();
    for _ in 0..2000 {
        h.step();
        if dir.join("map.png").exists() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let png = std::fs::read(dir.join("map.png")).expect("map.png");
    assert_eq!(&png[1..4], b"PNG");

    // A 24-state .mat model dropped on the window replaces the 4-state one.
    let mat = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/models/interchange/elastic_transport_24.mat");
    h.input_mut()
        .dropped_files
        .push(std::sync::Arc::new(Dropped(mat)));
    h.step();
    settle(&mut h);
    let st = h.state().state();
    assert!(st.error.is_none(), "{:?}", st.error);
    assert_eq!(st.model.sys.a.nrows(), 24, "the dropped model is loaded");
    let _ = std::fs::remove_dir_all(&dir);
}
