//! The Margins tab, the Steps tab's Delayed-loop page and the Robustness view's exact-margin
//! button, driven in the app under egui_kittest (issue #14): the views show the pipeline's
//! margins, and one click sets the envelope's τ to the exact delay margin; and the design
//! panel hides and shows (issue #12).

use egui_kittest::kittest::Queryable;

mod common;
use common::{app_harness, settle};

#[test]
fn margins_tab_delay_page_and_exact_margin_button() {
    let mut h = app_harness();

    // The Margins tab: both tables and both plots.
    h.get_by_label("Margins").click();
    h.run();
    for label in [
        "Loop at a time (the other channel closed)",
        "Multiloop disk margin α(ω)",
        "Independent delays: stability boundary",
    ] {
        h.get_by_label(label);
    }
    // The paper's loops: no delay destabilises them (max |λ(L)| = 0.7024 classical).
    h.get_by_label("unbounded\nmax |λ(L)| = 0.7024");

    // Steps → Delayed loop: the delayed responses of both designs.
    h.get_by_label("Step responses").click();
    h.run();
    h.get_by_label("Delayed loop").click();
    h.run();
    assert!(h.state().state().view.steps_delay);
    h.get_by_label("Classical design");
    h.get_by_label("4 × σ bound 1.086 s · stable");
    // The τ_min requirement is checked here too, against each design's σ bound.
    h.get_by_label("requirement τ_max ≥ 0.1 s: pass (0.271 s)");
    h.get_by_label("requirement τ_max ≥ 0.1 s: pass (0.349 s)");

    // A design with a bounded exact margin (issue #14's example): the Robustness view offers
    // "τ = exact margin", which sets the envelope's τ to it.
    {
        let st = h.state_mut().state_mut();
        st.inputs.classical.k22 = 0.12;
        st.inputs.classical.kcf = -0.5;
        st.inputs.classical.k11 = -0.15;
    }
    h.step();
    settle(&mut h);
    h.get_by_label("1.05 × margin 0.319 s · grows, +0.0548/s");
    // The tab (drawn first; the design panel has a "Robustness" heading too).
    h.get_all_by_label("Robustness")
        .next()
        .expect("Robustness tab")
        .click();
    h.run();
    h.get_by_label("τ = exact margin (classical)").click();
    h.run();
    let st = h.state().state();
    let exact = st
        .computed
        .as_ref()
        .and_then(|c| c.studio.design.margins.classical.clone())
        .and_then(|m| (*m).as_ref().and_then(|m| m.delay.tau_s))
        .expect("bounded margin");
    assert_eq!(st.view.tau_s, exact);
    assert!((exact - 0.3038).abs() < 5e-4, "{exact}");

    // The design panel can be hidden (the view gets the whole window) and shown again.
    assert!(h.query_by_label("Paper values (classical)").is_some());
    h.get_by_label("Design panel").click();
    h.run();
    assert!(!h.state().state().view.design_panel);
    assert!(h.query_by_label("Paper values (classical)").is_none());
    h.get_by_label("Design panel").click();
    h.run();
    assert!(h.query_by_label("Paper values (classical)").is_some());
}
