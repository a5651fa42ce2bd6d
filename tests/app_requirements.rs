//! The Requirements section of the design panel, driven through its widgets: its title gives
//! both designs' verdicts, raising ζ_min to 0.9 flips the damping check of both designs to
//! FAIL (their aeroelastic mode has ζ ≈ 0.12), switching it off passes again, an empty ωn band
//! is refused by name, and the design file keeps the requirements (a switched-off one stays
//! off).

use aeroservo::app::state::DesignFile;
use aeroservo::app::StudioApp;
use aeroservo::core::design::requirements::Requirements;
use egui::accesskit::Role;
use egui_kittest::kittest::Queryable;
use egui_kittest::Harness;

mod common;
use common::{app_harness, settle};

fn count(h: &Harness<'static, StudioApp>, label: &str) -> usize {
    h.query_all_by_label(label).count()
}

#[test]
fn raising_zeta_min_flips_the_damping_checks_to_fail() {
    let mut h = app_harness();
    assert_eq!(h.state().state().requirements, Requirements::default());
    h.get_by_label("Requirements (C pass, MF pass)").click();
    settle(&mut h);
    // Open: the damping row of both designs passes with the aeroelastic mode's ζ.
    assert_eq!(count(&h, "pass 0.124"), 2);
    assert_eq!(h.query_all_by_label_contains("FAIL").count(), 0);
    assert!(h.query_by_label("ζ ≥ 0.1").is_some());

    h.get_by_role_and_label(Role::Slider, "ζ_min")
        .set_value_accesskit(0.9);
    settle(&mut h);
    assert_eq!(h.state().state().requirements.zeta_min, Some(0.9));
    assert!(h.query_by_label("ζ ≥ 0.9").is_some());
    assert_eq!(count(&h, "FAIL 0.124"), 2, "both designs fail ζ ≥ 0.9");
    assert!(h.query_by_label("Requirements (C FAIL, MF FAIL)").is_some());
    // The other checks still pass (ωn ≥ 1 rad/s: 1.31 and 1.28 rad/s).
    assert_eq!(
        count(&h, "pass 1.31 rad/s") + count(&h, "pass 1.28 rad/s"),
        2
    );

    // Switched off, the check goes and both designs pass again.
    h.get_by_role_and_label(Role::CheckBox, "damping ζ_min")
        .click();
    settle(&mut h);
    assert_eq!(h.state().state().requirements.zeta_min, None);
    assert!(h.query_by_label("Requirements (C pass, MF pass)").is_some());
    assert_eq!(h.query_all_by_label_contains("FAIL").count(), 0);

    // An empty ωn band is refused by name; no verdict is given.
    h.get_by_role_and_label(Role::Slider, "ωn_min (rad/s)")
        .set_value_accesskit(20.0);
    settle(&mut h);
    assert!(h.query_by_label("Requirements: not valid").is_some());
    assert!(h.query_by_label_contains("the ωn band is empty").is_some());
    h.get_by_label("Default requirements").click_accesskit();
    settle(&mut h);
    assert_eq!(h.state().state().requirements, Requirements::default());
}

#[test]
fn the_design_file_keeps_the_requirements() {
    let mut h = app_harness();
    let req = Requirements {
        zeta_min: Some(0.3),
        settling_s: None,
        ..Requirements::default()
    };
    h.state_mut().state_mut().requirements = req;
    let text = h.state().state().design_file().to_toml_string();
    assert!(text.contains("[requirements]"), "{text}");
    let back = DesignFile::from_toml_str(&text).expect("reads back");
    assert_eq!(back.requirements, req, "{text}");
    // A file from before requirements gets the defaults; a bad one is refused by name.
    let old: String = text
        .lines()
        .take_while(|l| !l.starts_with("[requirements]"))
        .map(|l| format!("{l}\n"))
        .collect();
    assert_eq!(
        DesignFile::from_toml_str(&old)
            .expect("old file")
            .requirements,
        Requirements::default()
    );
    let bad = text.replace("zeta_min = 0.3", "zeta_min = 1.5");
    let e = DesignFile::from_toml_str(&bad).unwrap_err();
    assert!(e.contains("minimum damping ratio ζ_min = 1.5"), "{e}");
    // Loading it applies the requirements.
    h.state_mut().state_mut().requirements = Requirements::NONE;
    h.state_mut().state_mut().load_design(&back).expect("loads");
    settle(&mut h);
    assert_eq!(h.state().state().requirements, req);
}

/// Requirement edits are design changes: Ctrl+Z undoes them (and the verdicts follow), Ctrl+Y
/// redoes them, in order with the gains.
#[test]
fn requirement_edits_are_undone_and_redone() {
    let mut h = app_harness();
    h.get_by_label("Requirements (C pass, MF pass)").click();
    settle(&mut h);
    h.get_by_role_and_label(Role::Slider, "ζ_min")
        .set_value_accesskit(0.9);
    settle(&mut h);
    assert!(h.query_by_label("Requirements (C FAIL, MF FAIL)").is_some());
    h.state_mut().state_mut().inputs.classical.k22 = 0.08;
    settle(&mut h);

    let ctrl = egui::Modifiers::COMMAND;
    h.key_press_modifiers(ctrl, egui::Key::Z);
    settle(&mut h);
    assert_eq!(
        h.state().state().inputs.classical.k22,
        0.05,
        "the gain first"
    );
    assert_eq!(h.state().state().requirements.zeta_min, Some(0.9));
    h.key_press_modifiers(ctrl, egui::Key::Z);
    settle(&mut h);
    assert_eq!(h.state().state().requirements, Requirements::default());
    assert!(h.query_by_label("Requirements (C pass, MF pass)").is_some());
    assert_eq!(h.query_all_by_label_contains("FAIL").count(), 0);
    h.key_press_modifiers(ctrl, egui::Key::Y);
    settle(&mut h);
    assert_eq!(h.state().state().requirements.zeta_min, Some(0.9));
    assert!(h.query_by_label("Requirements (C FAIL, MF FAIL)").is_some());
}
