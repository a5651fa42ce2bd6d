//! Maximise any plot and export it alone (issue #12), driven in the app under egui_kittest:
//! every plot panel of every view has a Maximise button; clicked, the view draws that plot
//! alone, filling the central area (its frame, as the view reports it, grows to about the
//! area the view's plots shared); Restore, "Show all plots (Esc)" and Escape bring every plot
//! back; "Export this plot" writes that plot alone as SVG and PNG. Native saving goes into the
//! working directory, so this test binary runs alone in a temporary folder.

use aeroservo::app::views::{drawn_plots, plot_count, DrawnPlot, PlotId, ViewKind};
use egui::Rect;
use egui_kittest::kittest::Queryable;
use egui_kittest::Harness;

mod common;
use common::app_harness;

fn plots(h: &Harness<'static, aeroservo::app::StudioApp>) -> Vec<DrawnPlot> {
    drawn_plots(&h.ctx)
}

/// The bounding box of the plots' frames.
fn bounds(p: &[DrawnPlot]) -> Rect {
    p.iter()
        .map(|p| p.frame)
        .reduce(|a, b| a.union(b))
        .expect("some plots")
}

fn maximised(h: &Harness<'static, aeroservo::app::StudioApp>) -> Option<PlotId> {
    h.state().state().view.maximised
}

/// Clicks the tab `label` (the first node of that name: the tab bar is drawn first).
fn tab(h: &mut Harness<'static, aeroservo::app::StudioApp>, label: &str) {
    h.get_all_by_label(label)
        .next()
        .unwrap_or_else(|| panic!("tab {label}"))
        .click();
    h.run();
}

/// Maximises each plot of the shown view in turn: one plot drawn, the requested one, filling
/// the area; then `restore` brings every plot back.
fn maximise_each(
    h: &mut Harness<'static, aeroservo::app::StudioApp>,
    view: ViewKind,
    count: usize,
    restore: fn(&mut Harness<'static, aeroservo::app::StudioApp>),
) {
    let all = plots(h);
    assert_eq!(all.len(), count, "{view:?}: {all:?}");
    let c = h.state().state().computed.clone().expect("computed");
    assert_eq!(plot_count(view, &c), count, "{view:?}: views::plot_count");
    assert!(all.iter().all(|p| p.id.view == view), "{all:?}");
    let area = bounds(&all);
    let buttons = h.get_all_by_label("Maximise").count();
    assert_eq!(buttons, count, "{view:?}: one Maximise button per plot");
    for (k, drawn) in all.iter().enumerate() {
        h.get_all_by_label("Maximise")
            .nth(k)
            .expect("Maximise button")
            .click_accesskit();
        h.run();
        let id = PlotId::new(view, k);
        assert_eq!(maximised(h), Some(id));
        let shown = plots(h);
        assert_eq!(
            shown.len(),
            1,
            "{view:?} {k}: only the maximised plot: {shown:?}"
        );
        assert_eq!(shown[0].id, id);
        let f = shown[0].frame;
        let before = drawn.frame;
        assert!(
            f.width() >= 0.8 * area.width() && f.height() >= 0.6 * area.height(),
            "{view:?} {k}: frame {f:?} does not fill the area {area:?}"
        );
        // (A view of one plot, the map, already fills the area: it only loses its controls.)
        assert!(
            count == 1 || f.area() >= 1.5 * before.area(),
            "{view:?} {k}: {f:?} not larger than {before:?}"
        );
        assert!(h.query_by_label("Restore").is_some() || view == ViewKind::Map);
        restore(h);
        assert_eq!(maximised(h), None, "{view:?} {k}: restored");
        assert_eq!(plots(h).len(), count, "{view:?} {k}: every plot back");
    }
}

fn escape(h: &mut Harness<'static, aeroservo::app::StudioApp>) {
    h.key_press(egui::Key::Escape);
    h.run();
}

fn restore_button(h: &mut Harness<'static, aeroservo::app::StudioApp>) {
    h.get_by_label("Restore").click();
    h.run();
}

fn show_all(h: &mut Harness<'static, aeroservo::app::StudioApp>) {
    h.get_by_label("Show all plots (Esc)").click();
    h.run();
}

#[test]
fn every_plot_maximises_restores_and_exports_alone() {
    let dir = std::env::temp_dir().join(format!("aeroservo-maximise-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::env::set_current_dir(&dir).unwrap();

    let mut h = app_harness();

    // Root loci: a real pointer click on k22's Maximise, then Export this plot.
    let all = plots(&h);
    assert_eq!(all.len(), 4, "{all:?}");
    let area = bounds(&all);
    h.get_all_by_label("Maximise")
        .next()
        .expect("Maximise")
        .click();
    h.run();
    assert_eq!(maximised(&h), Some(PlotId::new(ViewKind::RootLoci, 0)));
    let one = plots(&h);
    assert_eq!(one.len(), 1);
    assert_eq!(one[0].name, "rlocus_k22");
    assert!(one[0].frame.area() > 3.0 * all[0].frame.area(), "{one:?}");
    assert!(
        one[0].frame.width() > 0.9 * area.width(),
        "{one:?} {area:?}"
    );
    h.get_by_label("SVG").click();
    h.run();
    let svg = std::fs::read_to_string(dir.join("rlocus_k22.svg")).expect("rlocus_k22.svg");
    assert!(svg.starts_with("<?xml") && svg.trim_end().ends_with("</svg>"));
    assert!(svg.contains(">Locus vs k22 (Fig. 4), q′ → δC loop</text>"));
    assert!(
        !svg.contains("Fig. 5") && !svg.contains("Fig. 6") && !svg.contains("Fig. 8"),
        "only the k22 locus in the single-plot SVG"
    );
    assert!(!svg.contains(">Maximise</text>") && !svg.contains(">Restore</text>"));
    h.get_by_label("PNG").click();
    for _ in 0..2000 {
        h.step();
        if dir.join("rlocus_k22.png").exists() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let png = std::fs::read(dir.join("rlocus_k22.png")).expect("rlocus_k22.png");
    assert_eq!(&png[1..4], b"PNG");
    escape(&mut h);
    assert_eq!(maximised(&h), None);
    assert_eq!(plots(&h).len(), 4);

    // Every plot of every view.
    maximise_each(&mut h, ViewKind::RootLoci, 4, restore_button);
    tab(&mut h, "Bode");
    maximise_each(&mut h, ViewKind::Bode, 6, escape);
    tab(&mut h, "Robustness");
    maximise_each(&mut h, ViewKind::Robustness, 2, show_all);
    tab(&mut h, "Margins");
    maximise_each(&mut h, ViewKind::Margins, 2, escape);
    tab(&mut h, "Step responses");
    maximise_each(&mut h, ViewKind::Steps, 3, restore_button);
    h.get_by_label("Delayed loop").click();
    h.run();
    maximise_each(&mut h, ViewKind::Delay, 2, escape);

    // The map (computed in the background): its controls row has the button.
    tab(&mut h, "Map");
    for _ in 0..2000 {
        if h.state().map_view().figure().is_some() {
            break;
        }
        h.step();
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    h.run();
    maximise_each(&mut h, ViewKind::Map, 1, show_all);
    h.get_by_label("Maximise").click();
    h.run();
    assert!(
        h.query_by_label("Plane:").is_none(),
        "the controls row is hidden"
    );
    h.get_by_label("SVG").click();
    h.run();
    let svg = std::fs::read_to_string(dir.join("map.svg")).expect("map.svg");
    assert!(svg.contains(r#"<g shape-rendering="crispEdges">"#));
    assert!(!svg.contains(">Plane:</text>"), "the map alone");

    // Switching tabs leaves the maximised plot.
    tab(&mut h, "Bode");
    assert_eq!(maximised(&h), None);
    let _ = std::fs::remove_dir_all(&dir);
}
