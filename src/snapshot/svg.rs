//! Vector export: a view drawn by the same `*_ui` function as on screen and in the PNG, laid
//! out by egui (no GPU: only the layout passes run), and its paint shapes — the plot lines,
//! markers, grid, axes, text and widgets egui would tessellate — written as SVG 1.1
//! elements: paths and polylines with their stroke widths and colours, circles, rectangles
//! and `<text>` per laid-out row (rotated rows keep their angle), each group clipped to its
//! egui clip rectangle. The caller's font (the app's bundled DejaVu Sans subset) is embedded as
//! a data-URI `@font-face`, so the SVG looks the same on a machine without it. Textured
//! meshes (the design map's heat-map image) whose texture the caller provides become one
//! rectangle per run of equal texels, drawn without anti-aliasing, so no viewer smooths the
//! map's cells (an embedded `<image>` with `image-rendering` set was still smoothed by
//! librsvg 2.54); other meshes become their triangles.

use std::collections::HashMap;
use std::fmt::Write as _;

use egui::epaint::{ClippedShape, Mesh, PathStroke, Shape, TextShape};
use egui::{Color32, Pos2, Rect};

/// How many layout passes run before the shapes are taken (as the PNG renderer does).
pub const LAYOUT_PASSES: usize = 3;

/// Lays out `ui` in a `width_pt × height_pt` central panel of `ctx` and returns the shapes
/// of the last pass (textures are not uploaded anywhere: the SVG needs none).
pub fn layout_shapes(
    ctx: &egui::Context,
    width_pt: f32,
    height_pt: f32,
    mut ui: impl FnMut(&mut egui::Ui),
) -> Vec<ClippedShape> {
    let input = egui::RawInput {
        screen_rect: Some(Rect::from_min_size(
            Pos2::ZERO,
            egui::vec2(width_pt, height_pt),
        )),
        ..Default::default()
    };
    let mut shapes = Vec::new();
    for _ in 0..LAYOUT_PASSES {
        let mut out = ctx.run_ui(input.clone(), |root| {
            egui::CentralPanel::default().show(root, |panel| ui(panel));
        });
        out.textures_delta.clear();
        shapes = out.shapes;
    }
    shapes
}

fn color(c: Color32) -> Option<(String, f32)> {
    if c.a() == 0 {
        return None;
    }
    let u = c.to_srgba_unmultiplied();
    Some((
        format!("#{:02x}{:02x}{:02x}", u[0], u[1], u[2]),
        f32::from(u[3]) / 255.0,
    ))
}

fn fill_attr(c: Color32) -> String {
    match color(c) {
        Some((hex, a)) if a < 1.0 => format!(r#" fill="{hex}" fill-opacity="{a:.3}""#),
        Some((hex, _)) => format!(r#" fill="{hex}""#),
        None => r#" fill="none""#.into(),
    }
}

fn stroke_attr(width: f32, c: Color32) -> String {
    match color(c) {
        Some((hex, a)) if width > 0.0 => {
            let op = if a < 1.0 {
                format!(r#" stroke-opacity="{a:.3}""#)
            } else {
                String::new()
            };
            format!(r#" stroke="{hex}" stroke-width="{width:.2}"{op}"#)
        }
        _ => String::new(),
    }
}

fn path_stroke(s: &PathStroke) -> String {
    match s.color {
        egui::epaint::ColorMode::Solid(c) => stroke_attr(s.width, c),
        egui::epaint::ColorMode::UV(_) => String::new(),
    }
}

fn points(p: &[Pos2]) -> String {
    let mut s = String::with_capacity(p.len() * 14);
    for q in p {
        let _ = write!(s, "{:.2},{:.2} ", q.x, q.y);
    }
    s
}

fn escape(t: &str) -> String {
    t.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn text(out: &mut String, t: &TextShape) {
    let g = &t.galley;
    let fmt = g.job.sections.first().map(|s| s.format.clone());
    let size = fmt.as_ref().map_or(14.0, |f| f.font_id.size);
    let mono = fmt
        .as_ref()
        .is_some_and(|f| f.font_id.family == egui::FontFamily::Monospace);
    let base = t
        .override_text_color
        .or_else(|| {
            fmt.as_ref()
                .map(|f| f.color)
                .filter(|c| *c != Color32::PLACEHOLDER)
        })
        .unwrap_or(t.fallback_color);
    let base = base.gamma_multiply(t.opacity_factor);
    let family = if mono {
        "DejaVu Sans Mono, monospace"
    } else {
        "DejaVu Sans, sans-serif"
    };
    let rotate = if t.angle == 0.0 {
        String::new()
    } else {
        format!(
            r#" transform="rotate({:.3} {:.2} {:.2})""#,
            t.angle.to_degrees(),
            t.pos.x,
            t.pos.y
        )
    };
    for row in &g.rows {
        let Some(first) = row.row.glyphs.first() else {
            continue;
        };
        let s: String = row.row.glyphs.iter().map(|gl| gl.chr).collect();
        if s.trim().is_empty() {
            continue;
        }
        let x = t.pos.x + row.pos.x + first.pos.x;
        let y = t.pos.y + row.pos.y + first.pos.y;
        let _ = writeln!(
            out,
            r#"<text x="{x:.2}" y="{y:.2}" font-family="{family}" font-size="{size:.2}"{}{rotate} xml:space="preserve">{}</text>"#,
            fill_attr(base),
            escape(&s)
        );
    }
}

/// Writes the shapes of one clip group.
fn shape(out: &mut String, s: &Shape, images: &HashMap<egui::TextureId, egui::ColorImage>) {
    match s {
        Shape::Noop | Shape::Callback(_) => {}
        Shape::Vec(v) => {
            for x in v {
                shape(out, x, images);
            }
        }
        Shape::Circle(c) => {
            let _ = writeln!(
                out,
                r#"<circle cx="{:.2}" cy="{:.2}" r="{:.2}"{}{}/>"#,
                c.center.x,
                c.center.y,
                c.radius,
                fill_attr(c.fill),
                stroke_attr(c.stroke.width, c.stroke.color)
            );
        }
        Shape::Ellipse(e) => {
            let _ = writeln!(
                out,
                r#"<ellipse cx="{:.2}" cy="{:.2}" rx="{:.2}" ry="{:.2}"{}{}/>"#,
                e.center.x,
                e.center.y,
                e.radius.x,
                e.radius.y,
                fill_attr(e.fill),
                stroke_attr(e.stroke.width, e.stroke.color)
            );
        }
        Shape::LineSegment { points: p, stroke } => {
            if let Some(st) =
                Some(stroke_attr(stroke.width, stroke.color)).filter(|s| !s.is_empty())
            {
                let _ = writeln!(
                    out,
                    r#"<line x1="{:.2}" y1="{:.2}" x2="{:.2}" y2="{:.2}"{st}/>"#,
                    p[0].x, p[0].y, p[1].x, p[1].y
                );
            }
        }
        Shape::Path(p) => {
            let tag = if p.closed { "polygon" } else { "polyline" };
            let fill = if p.closed {
                fill_attr(p.fill)
            } else {
                r#" fill="none""#.into()
            };
            let _ = writeln!(
                out,
                r#"<{tag} points="{}"{fill}{} stroke-linejoin="round" stroke-linecap="round"/>"#,
                points(&p.points),
                path_stroke(&p.stroke)
            );
        }
        Shape::Rect(r) => {
            let rr = r.corner_radius.nw.max(r.corner_radius.ne) as f32;
            let _ = writeln!(
                out,
                r#"<rect x="{:.2}" y="{:.2}" width="{:.2}" height="{:.2}" rx="{rr:.1}"{}{}/>"#,
                r.rect.min.x,
                r.rect.min.y,
                r.rect.width(),
                r.rect.height(),
                fill_attr(r.fill),
                stroke_attr(r.stroke.width, r.stroke.color)
            );
        }
        Shape::Text(t) => text(out, t),
        Shape::Mesh(m) => mesh(out, m, images),
        Shape::QuadraticBezier(b) => {
            let p = b.points;
            let _ = writeln!(
                out,
                r#"<path d="M{:.2},{:.2} Q{:.2},{:.2} {:.2},{:.2}"{}{}/>"#,
                p[0].x,
                p[0].y,
                p[1].x,
                p[1].y,
                p[2].x,
                p[2].y,
                fill_attr(b.fill),
                path_stroke(&b.stroke)
            );
        }
        Shape::CubicBezier(b) => {
            let p = b.points;
            let _ = writeln!(
                out,
                r#"<path d="M{:.2},{:.2} C{:.2},{:.2} {:.2},{:.2} {:.2},{:.2}"{}{}/>"#,
                p[0].x,
                p[0].y,
                p[1].x,
                p[1].y,
                p[2].x,
                p[2].y,
                p[3].x,
                p[3].y,
                fill_attr(b.fill),
                path_stroke(&b.stroke)
            );
        }
        Shape::Band(b) => band(out, b),
    }
}

/// A varying-width band (egui_plot draws a dense solid line as one: per pixel column the
/// vertical extent of the samples there, widened by the stroke) as one polygon — the upper
/// edge left to right, the lower edge back — rotated by the band's angle about the origin.
fn band(out: &mut String, b: &egui::epaint::BandShape) {
    let pts: Vec<_> = b.points.iter().filter(|p| p.is_finite()).collect();
    if pts.len() < 2 {
        return;
    }
    let rot = egui::emath::Rot2::from_angle(b.angle);
    let outline: Vec<Pos2> = pts
        .iter()
        .map(|p| Pos2::new(p.x, p.y.min))
        .chain(pts.iter().rev().map(|p| Pos2::new(p.x, p.y.max)))
        .map(|q| (rot * q.to_vec2()).to_pos2())
        .collect();
    let _ = writeln!(
        out,
        r#"<polygon points="{}"{}{} stroke-linejoin="round"/>"#,
        points(&outline),
        fill_attr(b.fill),
        stroke_attr(b.stroke.width, b.stroke.color)
    );
}

fn mesh(out: &mut String, m: &Mesh, images: &HashMap<egui::TextureId, egui::ColorImage>) {
    if let Some(img) = images.get(&m.texture_id) {
        image_cells(out, m, img);
        return;
    }
    if m.texture_id != egui::TextureId::default() {
        return;
    }
    for t in m.indices.chunks_exact(3) {
        let v: Vec<_> = t
            .iter()
            .filter_map(|i| m.vertices.get(*i as usize))
            .collect();
        if v.len() == 3 {
            let _ = writeln!(
                out,
                r#"<polygon points="{}"{}/>"#,
                points(&[v[0].pos, v[1].pos, v[2].pos]),
                fill_attr(v[0].color)
            );
        }
    }
}

/// A textured mesh whose texture is `img` (the map's cells, one texel each) as one `<rect>`
/// per run of equal texels along a row, in a group drawn without anti-aliasing
/// (`shape-rendering="crispEdges"`): sharp squares in every viewer, where an embedded
/// `<image>` was smoothed by librsvg 2.54 whatever `image-rendering` asked (browsers honour
/// `pixelated`; other viewers vary). The mesh's bounding box and UV range say where the
/// texels go.
fn image_cells(out: &mut String, m: &Mesh, img: &egui::ColorImage) {
    let [w, h] = img.size;
    if w == 0 || h == 0 || m.vertices.is_empty() {
        return;
    }
    let r = Rect::from_points(&m.vertices.iter().map(|v| v.pos).collect::<Vec<_>>());
    let uv = Rect::from_points(&m.vertices.iter().map(|v| v.uv).collect::<Vec<_>>());
    let texel = |t: f32, n: usize| ((t * n as f32).round().max(0.0) as usize).min(n);
    let (x0, x1) = (texel(uv.min.x, w), texel(uv.max.x, w));
    let (y0, y1) = (texel(uv.min.y, h), texel(uv.max.y, h));
    if x1 <= x0 || y1 <= y0 {
        return;
    }
    let cw = r.width() / (x1 - x0) as f32;
    let ch = r.height() / (y1 - y0) as f32;
    let _ = writeln!(out, r#"<g shape-rendering="crispEdges">"#);
    for y in y0..y1 {
        let mut x = x0;
        while x < x1 {
            let c = img.pixels[y * w + x];
            let mut end = x + 1;
            while end < x1 && img.pixels[y * w + end] == c {
                end += 1;
            }
            let _ = writeln!(
                out,
                r#"<rect x="{:.2}" y="{:.2}" width="{:.2}" height="{:.2}"{}/>"#,
                r.min.x + (x - x0) as f32 * cw,
                r.min.y + (y - y0) as f32 * ch,
                (end - x) as f32 * cw,
                ch,
                fill_attr(c)
            );
            x = end;
        }
    }
    out.push_str("</g>\n");
}

/// Base64 (standard alphabet, padded).
pub fn base64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for c in bytes.chunks(3) {
        let n = (u32::from(c[0]) << 16)
            | (u32::from(*c.get(1).unwrap_or(&0)) << 8)
            | u32::from(*c.get(2).unwrap_or(&0));
        for k in 0..4 {
            if k <= c.len() {
                s.push(A[((n >> (18 - 6 * k)) & 63) as usize] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

/// The SVG document of `shapes` on a `width_pt × height_pt` canvas filled with `background`;
/// `images` maps texture ids to their texels for textured meshes (drawn as cells).
pub fn to_svg(
    shapes: &[ClippedShape],
    width_pt: f32,
    height_pt: f32,
    background: Color32,
    font_ttf: Option<&[u8]>,
    images: &HashMap<egui::TextureId, egui::ColorImage>,
) -> String {
    let mut out = String::new();
    let style = font_ttf.map_or(String::new(), |ttf| {
        format!(
            "<style>@font-face {{ font-family: \"DejaVu Sans\"; src: url(data:font/ttf;base64,{}) format(\"truetype\"); }}</style>\n",
            base64(ttf)
        )
    });
    let _ = writeln!(
        out,
        r#"<?xml version="1.0" encoding="UTF-8"?>
<svg xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink" version="1.1" width="{width_pt}" height="{height_pt}" viewBox="0 0 {width_pt} {height_pt}">
{style}<rect width="100%" height="100%"{}/>"#,
        fill_attr(background)
    );
    let mut clips: Vec<Rect> = Vec::new();
    let mut open: Option<usize> = None;
    let mut defs = String::new();
    for cs in shapes {
        let idx = match clips.iter().position(|c| *c == cs.clip_rect) {
            Some(i) => i,
            None => {
                clips.push(cs.clip_rect);
                let c = cs.clip_rect.intersect(Rect::from_min_size(
                    Pos2::ZERO,
                    egui::vec2(width_pt, height_pt),
                ));
                let _ = writeln!(
                    defs,
                    r#"<clipPath id="c{}"><rect x="{:.2}" y="{:.2}" width="{:.2}" height="{:.2}"/></clipPath>"#,
                    clips.len() - 1,
                    c.min.x,
                    c.min.y,
                    c.width().max(0.0),
                    c.height().max(0.0)
                );
                clips.len() - 1
            }
        };
        if open != Some(idx) {
            if open.is_some() {
                out.push_str("</g>\n");
            }
            let _ = writeln!(out, r#"<g clip-path="url(#c{idx})">"#);
            open = Some(idx);
        }
        shape(&mut out, &cs.shape, images);
    }
    if open.is_some() {
        out.push_str("</g>\n");
    }
    let _ = writeln!(out, "<defs>\n{defs}</defs>\n</svg>");
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_rfc_4648_vectors() {
        // RFC 4648, section 10.
        for (i, o) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(base64(i.as_bytes()), o);
        }
    }

    #[test]
    fn shapes_become_svg_elements_with_their_clip() {
        let ctx = egui::Context::default();
        let shapes = layout_shapes(&ctx, 200.0, 100.0, |ui| {
            ui.label("σ_min < 1 & ρ");
            ui.painter().line_segment(
                [egui::pos2(0.0, 0.0), egui::pos2(50.0, 50.0)],
                egui::Stroke::new(2.0, Color32::RED),
            );
            ui.painter()
                .circle_filled(egui::pos2(20.0, 20.0), 3.0, Color32::BLUE);
        });
        let svg = to_svg(
            &shapes,
            200.0,
            100.0,
            Color32::WHITE,
            Some(b"ttf"),
            &HashMap::new(),
        );
        assert!(svg.contains("base64,dHRm"), "the font is embedded");
        assert!(svg.starts_with("<?xml"));
        assert!(svg.contains(">σ_min &lt; 1 &amp; ρ</text>"), "{svg}");
        assert!(svg.contains(r##"stroke="#ff0000" stroke-width="2.00""##));
        assert!(svg.contains(r##"<circle cx="20.00" cy="20.00" r="3.00" fill="#0000ff""##));
        assert!(svg.contains(r#"<clipPath id="c0">"#));
        assert!(svg.trim_end().ends_with("</svg>"));
    }

    #[test]
    fn textured_meshes_become_sharp_cells() {
        // A 3 × 2 texture: a run of two equal texels on the top row, three single ones below,
        // drawn over (10, 20)–(40, 40): cells 10 × 10.
        let (a, b, c) = (Color32::RED, Color32::BLUE, Color32::from_rgb(0, 200, 0));
        let img = egui::ColorImage::new([3, 2], vec![a, a, b, c, b, a]);
        let tex = egui::TextureId::User(7);
        let mut mesh = Mesh::with_texture(tex);
        mesh.add_rect_with_uv(
            Rect::from_min_max(egui::pos2(10.0, 20.0), egui::pos2(40.0, 40.0)),
            Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0)),
            Color32::WHITE,
        );
        let shapes = vec![ClippedShape::new(Rect::EVERYTHING, Shape::mesh(mesh))];
        let images = HashMap::from([(tex, img)]);
        let svg = to_svg(&shapes, 100.0, 100.0, Color32::WHITE, None, &images);
        assert!(!svg.contains("<image"), "{svg}");
        assert!(svg.contains(r#"<g shape-rendering="crispEdges">"#), "{svg}");
        for cell in [
            r##"<rect x="10.00" y="20.00" width="20.00" height="10.00" fill="#ff0000"/>"##,
            r##"<rect x="30.00" y="20.00" width="10.00" height="10.00" fill="#0000ff"/>"##,
            r##"<rect x="10.00" y="30.00" width="10.00" height="10.00" fill="#00c800"/>"##,
            r##"<rect x="20.00" y="30.00" width="10.00" height="10.00" fill="#0000ff"/>"##,
            r##"<rect x="30.00" y="30.00" width="10.00" height="10.00" fill="#ff0000"/>"##,
        ] {
            assert!(svg.contains(cell), "{cell} in {svg}");
        }
        let group = svg
            .split(r#"<g shape-rendering="crispEdges">"#)
            .nth(1)
            .and_then(|g| g.split("</g>").next())
            .unwrap_or_default();
        assert_eq!(group.matches("<rect ").count(), 5, "{svg}");
    }
}
