//! The `snapshot` command: every view is written at the requested size with real content,
//! and bad input exits 2 with a clear message.

use std::process::Command;

use aeroservo::snapshot::render::RgbaImage;

fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_aeroservo"));
    let xdg = std::env::temp_dir().join("aeroservo-xdg");
    let _ = std::fs::create_dir_all(&xdg);
    c.env("XDG_RUNTIME_DIR", xdg);
    c
}

fn tmpdir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("aeroservo-snapshot-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn snapshot_all_views_have_size_and_content() {
    let out = tmpdir("all");
    let o = bin()
        .args([
            "snapshot", "--view", "all", "--width", "640", "--height", "400", "--out",
        ])
        .arg(&out)
        .output()
        .expect("run the binary");
    assert!(
        o.status.success(),
        "snapshot failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    for name in [
        "rlocus",
        "bode",
        "robustness",
        "tables",
        "steps",
        "margins",
        "delay",
        "map",
    ] {
        let path = out.join(format!("{name}.png"));
        let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let img = RgbaImage::decode_png(&bytes).expect("valid PNG");
        if name == "tables" || name == "margins" {
            // Tall views are exported as tall as their content, at least the requested height.
            assert_eq!(img.width, 640, "{name}.png width");
            assert!(img.height > 400, "{name}.png height {}", img.height);
        } else {
            assert_eq!((img.width, img.height), (640, 400), "{name}.png size");
        }
        assert!(!img.is_blank(), "{name}.png is blank");
        assert!(
            img.distinct_colors() > 20,
            "{name}.png has too few colours: {}",
            img.distinct_colors()
        );
    }
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn snapshot_bad_input_exits_2() {
    let out = tmpdir("bad");
    for args in [
        vec!["snapshot", "--view", "nyquist", "--out"],
        vec!["snapshot", "--view", "bode", "--width", "0", "--out"],
        vec!["snapshot", "--view", "bode", "--rho", "-1", "--out"],
        vec![
            "snapshot",
            "--view",
            "bode",
            "--model",
            "/nonexistent/model.toml",
            "--out",
        ],
    ] {
        let o = bin()
            .args(&args)
            .arg(out.join("x.png"))
            .output()
            .expect("run the binary");
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains("error"), "{args:?}: no message: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
}

/// `--format svg`: every view as a well-formed SVG document (parsed by roxmltree) of the
/// requested size, with the view's own words and axis units in `<text>` elements and its
/// curves as paths/polylines; the extension picks the format of a single view, and an
/// unknown one is refused before any work.
#[test]
fn snapshot_svg_of_every_view() {
    let out = tmpdir("svg");
    let o = bin()
        .args([
            "snapshot", "--view", "all", "--format", "svg", "--width", "1024", "--height", "768",
            "--out",
        ])
        .arg(&out)
        .output()
        .expect("run the binary");
    assert!(
        o.status.success(),
        "snapshot --format svg failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    for (name, words) in [
        ("rlocus", &["Re", "Im"][..]),
        ("bode", &["rad/s", "dB"][..]),
        ("robustness", &["σ", "rad/s"][..]),
        ("tables", &["τ"][..]),
        ("steps", &["s"][..]),
        ("margins", &["disk", "τ₁"][..]),
        ("delay", &["exact delay margin", "t (s)"][..]),
        ("map", &["k22", "k11", "τ_max (s)", "unstable"][..]),
    ] {
        let path = out.join(format!("{name}.svg"));
        let text =
            std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let doc = roxmltree::Document::parse(&text).unwrap_or_else(|e| panic!("{name}.svg: {e}"));
        let root = doc.root_element();
        assert_eq!(root.tag_name().name(), "svg", "{name}.svg");
        assert_eq!(root.attribute("width"), Some("1024"), "{name}.svg width");
        if name != "tables" && name != "margins" {
            assert_eq!(root.attribute("height"), Some("768"), "{name}.svg height");
        }
        let texts: String = doc
            .descendants()
            .filter(|n| n.has_tag_name("text"))
            .filter_map(|n| n.text())
            .collect::<Vec<_>>()
            .join(" ");
        for w in words {
            assert!(texts.contains(w), "{name}.svg has no text {w:?}");
        }
        let curves = doc
            .descendants()
            .filter(|n| {
                ["path", "polyline", "polygon"]
                    .iter()
                    .any(|t| n.has_tag_name(*t))
            })
            .count();
        // Dense solid curves are bands (one polygon each), dashed ones line segments.
        let segments = doc.descendants().filter(|n| n.has_tag_name("line")).count();
        // Tables has text and cell backgrounds only; the map is an image with ticks.
        assert!(
            name == "tables" || name == "map" || (curves >= 2 && segments > 10),
            "{name}.svg: {curves} curves, {segments} segments"
        );
    }
    // A single view takes its format from the extension; others are refused.
    let one = out.join("bode.svg");
    let o = bin()
        .args(["snapshot", "--view", "bode", "--out"])
        .arg(&one)
        .output()
        .expect("run the binary");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = bin()
        .args(["snapshot", "--view", "bode", "--out"])
        .arg(out.join("bode.jpg"))
        .output()
        .expect("run the binary");
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("unknown image format"), "{err}");
    let _ = std::fs::remove_dir_all(&out);
}

/// `--view map`: the design map (computed synchronously, k22 × k11 around the design) as PNG
/// of the requested size with real content, and as SVG (parsed by roxmltree) with the heat map
/// as sharp cells (rectangles drawn without anti-aliasing, no `<image>` for a viewer to
/// smooth), the colour bar's name and unit, the legend entries and round
/// gain ticks as `<text>`; `--quantity` picks the quantity and an unknown one exits 2.
#[test]
fn snapshot_map_png_and_svg() {
    let out = tmpdir("map");
    std::fs::create_dir_all(&out).expect("tmp");
    let png = out.join("map.png");
    let o = bin()
        .args([
            "snapshot", "--view", "map", "--width", "800", "--height", "600", "--out",
        ])
        .arg(&png)
        .output()
        .expect("run the binary");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let img = RgbaImage::decode_png(&std::fs::read(&png).expect("map.png")).expect("PNG");
    assert_eq!((img.width, img.height), (800, 600));
    assert!(
        img.distinct_colors() > 20,
        "{} colours",
        img.distinct_colors()
    );
    let svg = out.join("map.svg");
    let o = bin()
        .args([
            "snapshot",
            "--view",
            "map",
            "--quantity",
            "delay_margin",
            "--width",
            "1024",
            "--height",
            "768",
            "--out",
        ])
        .arg(&svg)
        .output()
        .expect("run the binary");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&svg).expect("map.svg");
    let doc = roxmltree::Document::parse(&text).expect("well-formed SVG");
    let texts: Vec<&str> = doc
        .descendants()
        .filter(|n| n.has_tag_name("text"))
        .filter_map(|n| n.text())
        .collect();
    for w in [
        "delay margin (s)",
        "unbounded",
        "unstable",
        "k22 [rad/(rad/s)]",
        "k11 [rad/(rad/s)]",
        "0.1",
        "−0.1",
    ] {
        assert!(texts.contains(&w), "map.svg has no text {w:?}: {texts:?}");
    }
    // Round gain ticks only (no 0.051…).
    for t in &texts {
        if let Ok(v) = t.replace('−', "-").parse::<f64>() {
            let r = (v * 100.0).round() / 100.0;
            assert!((v - r).abs() < 1e-12, "unround tick {t}");
        }
    }
    // The heat map as sharp cells (no <image>, which viewers smooth): a group drawn without
    // anti-aliasing holding at least one rectangle per row of the 40 × 40 grid, in at least
    // ten colours, covering one rectangle without gaps.
    assert!(
        doc.descendants().all(|n| !n.has_tag_name("image")),
        "no <image>"
    );
    let cells = doc
        .descendants()
        .find(|n| n.has_tag_name("g") && n.attribute("shape-rendering") == Some("crispEdges"))
        .expect("the heat map's cells");
    let rects: Vec<[f64; 4]> = cells
        .children()
        .filter(|n| n.has_tag_name("rect"))
        .map(|n| {
            ["x", "y", "width", "height"].map(|a| {
                n.attribute(a)
                    .and_then(|v| v.parse::<f64>().ok())
                    .expect("rect geometry")
            })
        })
        .collect();
    assert!(rects.len() >= 40, "{} cell runs", rects.len());
    let fills: std::collections::HashSet<&str> = cells
        .children()
        .filter_map(|n| n.attribute("fill"))
        .collect();
    assert!(fills.len() >= 10, "{} colours", fills.len());
    let (x0, y0) = rects
        .iter()
        .fold((f64::INFINITY, f64::INFINITY), |(x, y), r| {
            (x.min(r[0]), y.min(r[1]))
        });
    let (x1, y1) = rects
        .iter()
        .fold((f64::NEG_INFINITY, f64::NEG_INFINITY), |(x, y), r| {
            (x.max(r[0] + r[2]), y.max(r[1] + r[3]))
        });
    let area: f64 = rects.iter().map(|r| r[2] * r[3]).sum();
    assert!(
        (area - (x1 - x0) * (y1 - y0)).abs() < 1e-3 * area,
        "the cells tile the map: {area} vs {}",
        (x1 - x0) * (y1 - y0)
    );
    let o = bin()
        .args(["snapshot", "--view", "map", "--quantity", "phase", "--out"])
        .arg(out.join("x.png"))
        .output()
        .expect("run the binary");
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("--quantity"), "{err}");
    let _ = std::fs::remove_dir_all(&out);
}

/// `--plot N`: the view's N-th plot alone (as the app's "Export this plot"): the SVG of the
/// k11 locus has its title and none of the others', Robustness's first plot has its panel
/// without the window's τ buttons, the margins' delay plane is not as tall
/// as the whole (tall) view, and a plot number the view lacks exits 2 with the valid range.
#[test]
fn snapshot_one_plot() {
    let out = tmpdir("plot");
    std::fs::create_dir_all(&out).expect("tmp");
    let svg = out.join("k11.svg");
    let o = bin()
        .args(["snapshot", "--view", "rlocus", "--plot", "3", "--out"])
        .arg(&svg)
        .output()
        .expect("run the binary");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&svg).expect("k11.svg");
    assert!(text.contains(">Locus vs k11 (Fig. 6), q → δE loop</text>"));
    for other in ["Fig. 4", "Fig. 5", "Fig. 8"] {
        assert!(!text.contains(other), "{other} in the k11 plot's SVG");
    }
    // Robustness's first plot: its panel, without the window's τ buttons or the other design.
    let svg = out.join("fig11.svg");
    let o = bin()
        .args(["snapshot", "--view", "robustness", "--plot", "1", "--out"])
        .arg(&svg)
        .output()
        .expect("run the binary");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&svg).expect("fig11.svg");
    assert!(text.contains(">Classical design (Fig. 11)</text>"));
    assert!(
        !text.contains("Fig. 12") && !text.contains("τ = τ_max ("),
        "one panel only"
    );
    let png = out.join("plane.png");
    let o = bin()
        .args([
            "snapshot", "--view", "margins", "--plot", "2", "--width", "640", "--height", "400",
            "--out",
        ])
        .arg(&png)
        .output()
        .expect("run the binary");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let img = RgbaImage::decode_png(&std::fs::read(&png).expect("plane.png")).expect("PNG");
    assert_eq!(
        (img.width, img.height),
        (640, 400),
        "one plot, not the tall view"
    );
    assert!(!img.is_blank());
    for (view, n, says) in [
        ("rlocus", "5", "plots 1 to 4"),
        ("bode", "0", "plots 1 to 6"),
        ("tables", "1", "no plots"),
        ("map", "2", "one plot"),
    ] {
        let o = bin()
            .args(["snapshot", "--view", view, "--plot", n, "--out"])
            .arg(out.join("x.svg"))
            .output()
            .expect("run the binary");
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{view} {n}: {err}");
        assert!(err.contains(says), "{view} {n}: {err}");
    }
    let o = bin()
        .args(["snapshot", "--view", "all", "--plot", "1", "--out"])
        .arg(out.join("all"))
        .output()
        .expect("run the binary");
    assert_eq!(o.status.code(), Some(2));
    let _ = std::fs::remove_dir_all(&out);
}

/// `snapshot` takes the report's requirement flags: the Robustness view names the τ check
/// it was given, `off` leaves it out, and a bad target exits 2 naming the flag.
#[test]
fn snapshot_draws_the_requirements_it_is_given() {
    let out = tmpdir("requirements");
    std::fs::create_dir_all(&out).unwrap();
    let svg = |name: &str, extra: &[&str]| -> String {
        let path = out.join(format!("{name}.svg"));
        let o = bin()
            .args(["snapshot", "--view", "robustness", "--out"])
            .arg(&path)
            .args(extra)
            .output()
            .expect("run the binary");
        assert!(
            o.status.success(),
            "{extra:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        std::fs::read_to_string(&path).unwrap()
    };
    let given = svg("given", &["--tau-min", "0.3"]);
    // τ_max = 0.271 s classical, 0.349 s model following.
    assert!(
        given.contains("requirement τ_max ≥ 0.3 s: FAIL (0.271 s)"),
        "classical"
    );
    assert!(
        given.contains("requirement τ_max ≥ 0.3 s: pass (0.349 s)"),
        "model following"
    );
    let off = svg("off", &["--tau-min", "off"]);
    assert!(!off.contains("requirement τ_max"));
    let o = bin()
        .args([
            "snapshot",
            "--view",
            "robustness",
            "--zeta-min",
            "2",
            "--out",
        ])
        .arg(out.join("bad.svg"))
        .output()
        .expect("run the binary");
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--zeta-min = 2"));
    let _ = std::fs::remove_dir_all(&out);
}
