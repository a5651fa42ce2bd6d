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
        // Tables has text and cell backgrounds only.
        assert!(
            name == "tables" || (curves >= 2 && segments > 10),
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
