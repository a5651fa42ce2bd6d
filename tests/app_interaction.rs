//! Interaction: moving the k22 slider (drag, then an exact value) and the ρ slider moves the
//! locus markers to the closed-loop poles the core computes for the new value; a design that
//! cannot be computed shows an error and keeps the last good one.

use aeroservo::app::StudioApp;
use aeroservo::core::design::inputs::InputField;
use aeroservo::core::design::model::Model;
use aeroservo::core::design::pipeline::run;
use aeroservo::core::lti::linalg::C64;
use egui_kittest::kittest::{NodeT, Queryable};
use egui_kittest::Harness;

mod common;
use common::{app_harness, settle};

/// Every pole of `a` has a partner in `b` within `tol` (same count).
fn same_poles(a: &[C64], b: &[C64], tol: f64) {
    assert_eq!(a.len(), b.len(), "{a:?} vs {b:?}");
    let mut left: Vec<C64> = b.to_vec();
    for p in a {
        let (i, d) = left
            .iter()
            .enumerate()
            .map(|(i, q)| (i, (p - q).norm()))
            .min_by(|x, y| x.1.total_cmp(&y.1))
            .expect("non-empty");
        assert!(
            d < tol * (1.0 + p.norm()),
            "pole {p} has no match in {b:?} (distance {d})"
        );
        left.remove(i);
    }
}

fn slider(h: &Harness<'static, StudioApp>, label: &'static str) -> egui::Rect {
    h.get_by_role_and_label(egui::accesskit::Role::Slider, label)
        .rect()
}

/// Presses at `path[0]`, moves through the rest one frame each, releases at the last point.
fn drag_through(h: &mut Harness<'static, StudioApp>, path: &[egui::Pos2]) {
    let (Some(first), Some(last)) = (path.first(), path.last()) else {
        return;
    };
    h.hover_at(*first);
    h.step();
    h.drag_at(*first);
    h.step();
    for p in &path[1..] {
        h.hover_at(*p);
        h.step();
    }
    h.drop_at(*last);
}

fn check_k22(h: &Harness<'static, StudioApp>) -> f64 {
    let st = h.state().state();
    let inputs = st.inputs;
    let shown = st.computed.as_ref().expect("computed").studio.inputs;
    assert_eq!(shown, inputs, "the drawn design is the edited one");
    let core = run(&Model::elastic_transport(), &inputs).expect("core");
    let markers = st.rlocus_markers("k22");
    assert!(!markers.is_empty());
    same_poles(&markers, &core.classical.locus_k22.current_poles, 1e-9);
    inputs.classical.k22
}

#[test]
fn k22_slider_moves_the_locus_markers() {
    let mut h = app_harness();
    let before = h.state().state().rlocus_markers("k22");

    // Drag the k22 handle to the right.
    let r = slider(&h, "k22");
    let k22_0 = h.state().state().inputs.classical.k22;
    let from = egui::pos2(r.left() + (r.width() * 0.25), r.center().y);
    let to = egui::pos2(r.left() + r.width() * 0.8, r.center().y);
    drag_through(&mut h, &[from, to]);
    settle(&mut h);
    let k22_1 = check_k22(&h);
    assert!(
        k22_1 > k22_0 + 0.02,
        "drag should raise k22: {k22_0} → {k22_1}"
    );
    let after = h.state().state().rlocus_markers("k22");
    assert!(
        before
            .iter()
            .zip(&after)
            .any(|(a, b)| (a - b).norm() > 1e-3),
        "markers did not move"
    );

    // An exact value, as assistive technology (or typed entry) would set it.
    h.get_by_role_and_label(egui::accesskit::Role::Slider, "k22")
        .set_value_accesskit(0.12);
    settle(&mut h);
    let k22 = check_k22(&h);
    assert!((k22 - 0.12).abs() < 1e-12, "k22 = {k22}");
    // The classical closed loop carries the new gain too.
    let st = h.state().state();
    let core = run(&Model::elastic_transport(), &st.inputs).expect("core");
    same_poles(
        &st.computed
            .as_ref()
            .expect("computed")
            .studio
            .classical
            .closed_loop_poles,
        &core.classical.closed_loop_poles,
        1e-9,
    );
}

#[test]
fn rho_slider_moves_the_rho_locus_markers() {
    let mut h = app_harness();
    let before = h.state().state().rlocus_markers("rho");
    h.get_by_role_and_label(egui::accesskit::Role::Slider, "ρ")
        .set_value_accesskit(2.0);
    settle(&mut h);
    let st = h.state().state();
    assert!(
        (st.inputs.mf.rho - 2.0).abs() < 1e-12,
        "ρ = {}",
        st.inputs.mf.rho
    );
    let core = run(&Model::elastic_transport(), &st.inputs).expect("core");
    let markers = st.rlocus_markers("rho");
    same_poles(
        &markers,
        &core.model_following.rho_locus.current_poles,
        1e-9,
    );
    assert!(
        before
            .iter()
            .zip(&markers)
            .any(|(a, b)| (a - b).norm() > 1e-3),
        "markers did not move"
    );
}

#[test]
fn bad_weight_shows_error_and_keeps_last_good_design() {
    let mut h = app_harness();
    let good = h.state().state().rlocus_markers("rho");
    h.state_mut().state_mut().inputs.mf.model.wn = -1.0;
    settle(&mut h);
    let st = h.state().state();
    assert_eq!(
        st.invalid.iter().map(|e| e.field).collect::<Vec<_>>(),
        [InputField::ModelWn]
    );
    assert_eq!(st.rlocus_markers("rho"), good, "the last good design stays");
    h.get_by_label_contains("model ωn = -1 is not allowed");
}

/// Issue #13 point 2: with ρ = −1 typed, the ρ field is outlined with its reason beside it,
/// and the other views keep following every valid field: k22 = 0.15 typed next moves the
/// classical locus markers to the core's poles for k22 = 0.15 (with the last good ρ). Fixing
/// ρ clears the message and the views take the new ρ.
#[test]
fn a_bad_field_leaves_the_other_views_live() {
    let mut h = app_harness();
    let rho_good = h.state().state().inputs.mf.rho;
    let mf_good = h.state().state().rlocus_markers("rho");
    h.get_by_role_and_label(egui::accesskit::Role::Slider, "ρ")
        .set_value_accesskit(-1.0);
    settle(&mut h);
    assert_eq!(
        h.state().state().inputs.mf.rho,
        -1.0,
        "the typed value is kept"
    );
    h.get_by_label_contains("ρ = -1 is not allowed: the control weight ρ must be a positive");
    h.get_by_label_contains("Not valid: ρ");
    assert!(
        h.state().state().error.is_none(),
        "no error banner: a field strip"
    );

    h.get_by_role_and_label(egui::accesskit::Role::Slider, "k22")
        .set_value_accesskit(0.15);
    settle(&mut h);
    let st = h.state().state();
    let shown = st.computed.as_ref().expect("computed").studio.inputs;
    assert_eq!(shown.classical.k22, 0.15, "the classical views follow k22");
    assert_eq!(shown.mf.rho, rho_good, "ρ stays at its last good value");
    let core = run(&Model::elastic_transport(), &shown).expect("core");
    same_poles(
        &st.rlocus_markers("k22"),
        &core.classical.locus_k22.current_poles,
        1e-9,
    );
    assert_eq!(st.rlocus_markers("rho"), mf_good);

    h.get_by_role_and_label(egui::accesskit::Role::Slider, "ρ")
        .set_value_accesskit(2.0);
    settle(&mut h);
    let st = h.state().state();
    assert!(st.invalid.is_empty());
    assert_eq!(
        st.computed.as_ref().expect("computed").studio.inputs,
        st.inputs
    );
    assert!(h.query_by_label_contains("is not allowed").is_none());
}

/// A slider drag through many values is one undo step; Ctrl+Z, the Undo button, Ctrl+Y and
/// Ctrl+Shift+Z walk the history, the views follow each step, and a new edit clears redo.
#[test]
fn undo_and_redo_walk_the_design_history() {
    let mut h = app_harness();
    let k22_0 = h.state().state().inputs.classical.k22;
    let rho_0 = h.state().state().inputs.mf.rho;

    // Step 1: drag the k22 handle across the track (many intermediate values).
    let r = slider(&h, "k22");
    let path: Vec<_> = [0.25, 0.35, 0.45, 0.55, 0.65, 0.8]
        .map(|f| egui::pos2(r.left() + r.width() * f, r.center().y))
        .into();
    drag_through(&mut h, &path);
    settle(&mut h);
    let k22_1 = h.state().state().inputs.classical.k22;
    assert!(
        k22_1 > k22_0 + 0.02,
        "drag should raise k22: {k22_0} → {k22_1}"
    );

    // Step 2: ρ.
    h.get_by_role_and_label(egui::accesskit::Role::Slider, "ρ")
        .set_value_accesskit(2.0);
    settle(&mut h);
    assert!((h.state().state().inputs.mf.rho - 2.0).abs() < 1e-12);

    // Ctrl+Z undoes ρ, with the views recomputed at the old ρ.
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
    settle(&mut h);
    let st = h.state().state();
    assert_eq!(st.inputs.mf.rho, rho_0);
    assert_eq!(st.inputs.classical.k22, k22_1);
    let core = run(&Model::elastic_transport(), &st.inputs).expect("core");
    same_poles(
        &st.rlocus_markers("rho"),
        &core.model_following.rho_locus.current_poles,
        1e-9,
    );

    // The Undo button undoes the whole drag in one step.
    h.get_by_label("Undo").click();
    settle(&mut h);
    assert_eq!(h.state().state().inputs.classical.k22, k22_0);
    assert!(
        h.get_by_label("Undo").accesskit_node().is_disabled(),
        "nothing left to undo"
    );

    // Ctrl+Y redoes the drag, Ctrl+Shift+Z redoes ρ.
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Y);
    settle(&mut h);
    assert_eq!(h.state().state().inputs.classical.k22, k22_1);
    h.key_press_modifiers(
        egui::Modifiers::COMMAND | egui::Modifiers::SHIFT,
        egui::Key::Z,
    );
    settle(&mut h);
    assert!((h.state().state().inputs.mf.rho - 2.0).abs() < 1e-12);

    // Undo, then a new edit: redo is gone.
    h.get_by_label("Undo").click();
    settle(&mut h);
    h.get_by_role_and_label(egui::accesskit::Role::Slider, "ρ")
        .set_value_accesskit(5.0);
    settle(&mut h);
    assert!(h.get_by_label("Redo").accesskit_node().is_disabled());
    assert!((h.state().state().inputs.mf.rho - 5.0).abs() < 1e-12);
}

/// The keyboard shortcuts: number keys switch views, P and D toggle Presentation mode and
/// the design panel, R restores the paper values (and Ctrl+Z takes them back), F1 opens the
/// shortcut list and Escape closes it.
#[test]
fn keyboard_shortcuts_switch_views_toggle_modes_and_open_the_list() {
    use aeroservo::app::state::Tab;
    let mut h = app_harness();
    h.key_press(egui::Key::Num2);
    h.run_steps(2);
    assert_eq!(h.state().state().view.tab, Tab::Bode);
    h.key_press(egui::Key::Num1);
    h.run_steps(2);
    assert_eq!(h.state().state().view.tab, Tab::RootLoci);

    let p0 = h.state().state().view.presentation;
    h.key_press(egui::Key::P);
    h.run_steps(2);
    assert_eq!(h.state().state().view.presentation, !p0);
    h.key_press(egui::Key::P);
    h.run_steps(2);
    assert_eq!(h.state().state().view.presentation, p0);
    h.key_press(egui::Key::D);
    h.run_steps(2);
    assert!(!h.state().state().view.design_panel);
    h.key_press(egui::Key::D);
    h.run_steps(2);
    assert!(h.state().state().view.design_panel);

    // R: paper values, undone by Ctrl+Z.
    h.get_by_role_and_label(egui::accesskit::Role::Slider, "ρ")
        .set_value_accesskit(2.0);
    settle(&mut h);
    h.key_press(egui::Key::R);
    settle(&mut h);
    let paper_rho = h.state().state().inputs.mf.rho;
    assert!((paper_rho - 2.0).abs() > 1e-6, "R restored ρ = {paper_rho}");
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
    settle(&mut h);
    assert!((h.state().state().inputs.mf.rho - 2.0).abs() < 1e-12);

    // F1 opens the list (each shortcut named), Escape closes it.
    assert!(h.query_by_label("Keyboard shortcuts").is_none());
    h.key_press(egui::Key::F1);
    h.run_steps(2);
    assert!(h.query_by_label("Keyboard shortcuts").is_some());
    for (keys, _) in aeroservo::app::SHORTCUTS {
        assert!(h.query_by_label(keys).is_some(), "{keys} listed");
    }
    h.key_press(egui::Key::Escape);
    h.run_steps(2);
    assert!(h.query_by_label("Keyboard shortcuts").is_none());
    // The ? button opens it too, and ? typed with Shift closes it.
    h.get_by_label("?").click();
    h.run_steps(2);
    assert!(h.query_by_label("Keyboard shortcuts").is_some());
    h.key_press_modifiers(egui::Modifiers::SHIFT, egui::Key::Questionmark);
    h.run_steps(2);
    assert!(h.query_by_label("Keyboard shortcuts").is_none());
}

/// A number field keeps full precision and applies on Enter, not while typing: ρ typed as
/// 1.2345678901e-4 arrives exactly (shown as 1.23457e-4), the design does not change before
/// Enter, and going into the field and out again keeps the exact value.
#[test]
fn number_fields_apply_on_enter_with_full_precision() {
    let mut h = app_harness();
    let rho_0 = h.state().state().inputs.mf.rho;
    fn focus_rho_field(h: &Harness<'static, StudioApp>) {
        let shown = aeroservo::app::format::field_text(h.state().state().inputs.mf.rho);
        h.get_all_by_value(&shown)
            .find(|n| n.accesskit_node().role() == egui::accesskit::Role::SpinButton)
            .expect("the ρ number field")
            .focus();
    }
    fn type_into_rho(h: &Harness<'static, StudioApp>, text: &str) {
        // The focused field is in text mode with its text selected: typing replaces it.
        h.get_all_by_role_and_label(egui::accesskit::Role::SpinButton, "ρ")
            .find(|n| n.is_focused())
            .expect("the ρ field has the keyboard")
            .type_text(text);
    }
    focus_rho_field(&h);
    h.run_steps(2);
    type_into_rho(&h, "1.2345678901e-4");
    h.run_steps(2);
    assert_eq!(
        h.state().state().inputs.mf.rho,
        rho_0,
        "applied while typing"
    );
    h.key_press(egui::Key::Enter);
    settle(&mut h);
    assert_eq!(h.state().state().inputs.mf.rho, 1.2345678901e-4);
    assert!(
        h.query_by_value("1.23457e-4").is_some(),
        "shown to 6 digits"
    );
    // Into the field and out again (Enter with the text as shown): nothing is rounded.
    focus_rho_field(&h);
    h.run_steps(2);
    h.key_press(egui::Key::Enter);
    settle(&mut h);
    assert_eq!(h.state().state().inputs.mf.rho, 1.2345678901e-4);
}

/// Issue #13 point 1: on each of the four loci, pressing on a closed-loop pole marker and
/// dragging it along its branch sets that locus's parameter (k22, kcf, k11, ρ) to the value
/// of the branch point under the pointer. The core, run independently at the new inputs,
/// puts a closed-loop pole of that locus under the pointer (within 3 points), the markers are
/// the core's, every view is drawn from the new inputs, and the whole drag is one undo step.
#[test]
fn dragging_a_pole_along_each_locus_sets_its_parameter() {
    use aeroservo::app::state::with_studio_ranges;
    use aeroservo::app::views::rlocus::{
        drawn_frame, drawn_markers, loci, screen_position, snap_to_branch, LOCUS_IDS,
    };
    let mut h = app_harness();
    // The studio's locus ranges (as the app opens): each branch spans its plot.
    let inputs = h.state().state().inputs;
    h.state_mut().state_mut().inputs = with_studio_ranges(inputs);
    settle(&mut h);
    let ctx = h.ctx.clone();
    for (i, id) in LOCUS_IDS.into_iter().enumerate() {
        let before = h.state().state().inputs;
        let c = h.state().state().computed.clone().expect("computed");
        let l = &loci(&c.studio)[i];
        let markers = drawn_markers(&ctx, id);
        assert!(!markers.is_empty(), "{id}: no markers drawn");
        let frame = drawn_frame(&ctx, id).expect("drawn");
        // A marker, the branch point nearest to it, and a point of the same branch 25–150
        // points away on screen whose snap is unambiguous.
        let mut plan = None;
        'search: for p in l.current.iter().filter(|p| p.im >= 0.0) {
            let Some(from) = screen_position(&ctx, id, *p) else {
                continue;
            };
            if !markers.iter().any(|m| m.distance(from) < 1.0) {
                continue;
            }
            let (bi, k) = l
                .branches
                .iter()
                .enumerate()
                .flat_map(|(bi, b)| b.iter().enumerate().map(move |(k, q)| (bi, k, *q)))
                .filter(|(_, _, q)| q.re.is_finite())
                .min_by(|a, b| (a.2 - p).norm().total_cmp(&(b.2 - p).norm()))
                .map(|(bi, k, _)| (bi, k))
                .expect("a branch point");
            let b = &l.branches[bi];
            for step in (1..b.len()).flat_map(|m| [m as isize, -(m as isize)]) {
                let Some(t) = k.checked_add_signed(step) else {
                    continue;
                };
                let Some(q) = b.get(t).filter(|q| q.re.is_finite()) else {
                    continue;
                };
                let to = screen_position(&ctx, id, *q).expect("drawn");
                let d = to.distance(from);
                let inside = frame.shrink(10.0).contains(to);
                if !(25.0..150.0).contains(&d) || !inside {
                    continue;
                }
                let snapped = snap_to_branch(l, *q).expect("snap");
                if (snapped.0 - l.values[t]).abs() <= 1e-12 * (1.0 + l.values[t].abs()) {
                    plan = Some((from, to, *q, l.values[t]));
                    break 'search;
                }
            }
        }
        let (from, to, target, value) = plan.unwrap_or_else(|| panic!("{id}: no drag found"));

        let path: Vec<_> = [0.0, 0.25, 0.5, 0.75, 1.0]
            .map(|f| from + (to - from) * f)
            .into();
        drag_through(&mut h, &path);
        settle(&mut h);

        let st = h.state().state();
        let got = match i {
            0 => st.inputs.classical.k22,
            1 => st.inputs.classical.kcf,
            2 => st.inputs.classical.k11,
            _ => st.inputs.mf.rho,
        };
        // The pointer lands within a fraction of a point of the branch point.
        let tol = 2e-2 * value.abs().max(1e-3);
        assert!(
            (got - value).abs() <= tol,
            "{id}: parameter {got}, the branch point's {value}"
        );
        let mut rest = st.inputs;
        match i {
            0 => rest.classical.k22 = before.classical.k22,
            1 => rest.classical.kcf = before.classical.kcf,
            2 => rest.classical.k11 = before.classical.k11,
            _ => rest.mf.rho = before.mf.rho,
        }
        assert_eq!(rest, before, "{id}: only its own parameter changed");
        let shown = st.computed.as_ref().expect("computed");
        assert_eq!(shown.studio.inputs, st.inputs, "{id}: every view follows");
        let core = run(&Model::elastic_transport(), &st.inputs).expect("core");
        let core_poles = [
            &core.classical.locus_k22.current_poles,
            &core.classical.locus_kcf.current_poles,
            &core.classical.locus_k11.current_poles,
            &core.model_following.rho_locus.current_poles,
        ][i];
        same_poles(
            &st.rlocus_markers(["k22", "kcf", "k11", "rho"][i]),
            core_poles,
            1e-9,
        );
        let under = core_poles
            .iter()
            .map(|p| screen_position(&ctx, id, *p).expect("drawn").distance(to))
            .fold(f32::INFINITY, f32::min);
        assert!(
            under < 3.0,
            "{id}: no closed-loop pole under the pointer ({under} pt away; target {target})"
        );

        // One undo step for the whole drag.
        h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
        settle(&mut h);
        assert_eq!(h.state().state().inputs, before, "{id}: undo restores");
        h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Y);
        settle(&mut h);
    }
}

/// Issue #13 point 3 (its last clause): the sliders' ends are editable. With the k22 slider
/// running to 1.0 instead of 0.2, dragging its handle to the right end sets k22 near 1.0 (and
/// the views follow); an unusable range says so and the default range serves.
#[test]
fn slider_ranges_are_editable() {
    let mut h = app_harness();
    h.state_mut().state_mut().view.slider_ranges.k22 = (0.0, 1.0);
    h.run_steps(2);
    let r = slider(&h, "k22");
    let from = egui::pos2(r.left() + r.width() * 0.05, r.center().y);
    let to = egui::pos2(r.right() - 1.0, r.center().y);
    drag_through(&mut h, &[from, to]);
    settle(&mut h);
    let k22 = check_k22(&h);
    assert!(k22 > 0.9, "the slider now reaches 1.0: k22 = {k22}");

    h.get_by_label("Slider ranges").click();
    h.run_steps(2);
    h.state_mut().state_mut().view.slider_ranges.rho = (0.0, 10.0);
    h.run_steps(2);
    h.get_by_label_contains("ρ slider: both ends must be positive");
    h.get_by_label("Default slider ranges").click();
    h.run_steps(2);
    assert_eq!(
        h.state().state().view.slider_ranges,
        aeroservo::app::state::SliderRanges::default()
    );
    assert!(h.query_by_label_contains("ρ slider: both ends").is_none());
}

/// The paper's design with the studio's slider ranges, computed on the UI thread.
fn feather_test_app() -> StudioApp {
    StudioApp::with_design(
        Model::elastic_transport(),
        "elastic_transport.toml".into(),
        aeroservo::app::state::with_studio_ranges(
            aeroservo::core::design::pipeline::DesignInputs::default(),
        ),
        aeroservo::app::AppOptions {
            background: false,
            persist: false,
        },
        None,
    )
}

/// Whether egui's anti-aliasing feather is on before, during and after a drag of the k22
/// handle (from 20 % to 40 % of its track; the release is followed by two frames).
fn feather_around_a_k22_drag(h: &mut Harness<'static, StudioApp>) -> [bool; 3] {
    settle(h);
    let feather = |h: &Harness<'static, StudioApp>| h.ctx.tessellation_options(|o| o.feathering);
    let before = feather(h);
    let r = slider(h, "k22");
    let at = |f: f32| egui::pos2(r.left() + r.width() * f, r.center().y);
    h.hover_at(at(0.2));
    h.step();
    h.drag_at(at(0.2));
    h.step();
    h.hover_at(at(0.3));
    h.step();
    h.hover_at(at(0.4));
    h.step();
    let during = feather(h);
    h.drop_at(at(0.4));
    h.step();
    h.step();
    [before, during, feather(h)]
}

/// On a software rasteriser (lavapipe here: the wgpu adapter's device type is `Cpu`) a drag
/// draws without egui's anti-aliasing feather (half the triangles; the drag frame rate in
/// `cargo bench --bench app` rose from 8.5 to 10.8–11.0 frames/s with it), and the frame
/// after the release is feathered again. Skipped without a wgpu adapter, and on a hardware
/// one (where the feather stays on throughout).
#[test]
fn software_rendering_drops_the_feather_only_while_dragging() {
    let app = feather_test_app();
    let built = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        Harness::builder()
            .with_size(egui::vec2(1400.0, 860.0))
            .wgpu()
            .build_eframe(|_| app)
    }));
    let Ok(mut h) = built else {
        println!("SKIPPED: no wgpu adapter for kittest");
        return;
    };
    // The adapter wgpu picks here (the one kittest's default set-up picks too).
    let software = aeroservo::gpu::device::GpuContext::new_blocking()
        .ok()
        .map(|g| g.is_software());
    let [before, during, after] = feather_around_a_k22_drag(&mut h);
    assert!(before, "feathered before the drag");
    match software {
        Some(true) => assert!(!during, "a software drag is drawn without the feather"),
        _ => {
            assert!(during, "a hardware drag keeps the feather");
            println!("hardware adapter: the feather stays on");
        }
    }
    assert!(after, "feathered again after the release");
}

/// The browser names its renderer to the app (`StudioApp::with_renderer_name`, from WebGL's
/// debug extension): SwiftShader's name drops the feather while a drag is under way, as the
/// wgpu adapter's device type does natively; a hardware name keeps it.
#[test]
fn a_named_software_renderer_drops_the_feather_while_dragging() {
    let swiftshader = "ANGLE (Google, Vulkan 1.3.0 (SwiftShader Device (Subzero) (0x0000C0DE)), \
                       SwiftShader driver)";
    for (name, software) in [
        (swiftshader, true),
        (
            "ANGLE (NVIDIA, NVIDIA GeForce RTX 3060 Direct3D11 vs_5_0 ps_5_0)",
            false,
        ),
    ] {
        let app = feather_test_app().with_renderer_name(name);
        let mut h = Harness::builder()
            .with_size(egui::vec2(1400.0, 860.0))
            .build_eframe(|_| app);
        let [before, during, after] = feather_around_a_k22_drag(&mut h);
        assert!(before, "{name}: feathered before the drag");
        assert_eq!(!during, software, "{name}: feather while dragging");
        assert!(after, "{name}: feathered again after the release");
    }
}
