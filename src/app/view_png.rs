//! PNG export of a view from a screenshot of the window (the browser's "Export PNG": the
//! offscreen renderer in [`crate::snapshot`] is native only).
//!
//! The app asks eframe for a screenshot (`ViewportCommand::Screenshot`, which eframe's web
//! backend answers with wgpu), then [`crop_to_png`] cuts the view's rectangle out of it.

/// Crops `image` (a whole-window screenshot, physical pixels) to `rect` (egui points, scaled
/// by `pixels_per_point`, rounded outwards and clamped to the image) and encodes it as an
/// 8-bit RGB PNG (opaque: the alpha of the window surface is dropped).
pub(super) fn crop_to_png(
    image: &egui::ColorImage,
    rect: egui::Rect,
    pixels_per_point: f32,
) -> Result<Vec<u8>, String> {
    let [w, h] = image.size;
    let px = |v: f32, max: usize| (v * pixels_per_point).clamp(0.0, max as f32);
    let x0 = px(rect.min.x, w).floor() as usize;
    let y0 = px(rect.min.y, h).floor() as usize;
    let x1 = px(rect.max.x, w).ceil() as usize;
    let y1 = px(rect.max.y, h).ceil() as usize;
    if x1 <= x0 || y1 <= y0 {
        return Err(format!(
            "PNG export failed: the view ({rect:?}) is outside the {w}×{h} screenshot"
        ));
    }
    let (cw, ch) = (x1 - x0, y1 - y0);
    let mut rgb = Vec::with_capacity(cw * ch * 3);
    for row in image.pixels[y0 * w..y1 * w].chunks_exact(w) {
        for p in &row[x0..x1] {
            rgb.extend_from_slice(&[p.r(), p.g(), p.b()]);
        }
    }
    let mut out = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut out, cw as u32, ch as u32);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        encoder.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
        let mut writer = encoder
            .write_header()
            .map_err(|e| format!("PNG export failed: {e}"))?;
        writer
            .write_image_data(&rgb)
            .map_err(|e| format!("PNG export failed: {e}"))?;
        writer
            .finish()
            .map_err(|e| format!("PNG export failed: {e}"))?;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use egui::{pos2, Color32, ColorImage, Rect};

    #[test]
    fn crops_in_physical_pixels() {
        // 8×6 pixels; the red block at x 4..8, y 2..6 is the points rect (2,1)-(4,3) at 2 px/pt.
        let mut image = ColorImage::filled([8, 6], Color32::BLUE);
        for y in 2..6 {
            for x in 4..8 {
                image.pixels[y * 8 + x] = Color32::RED;
            }
        }
        let bytes = crop_to_png(
            &image,
            Rect::from_min_max(pos2(2.0, 1.0), pos2(4.0, 3.0)),
            2.0,
        )
        .unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
        let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!((info.width, info.height), (4, 4));
        assert!(buf[..info.buffer_size()]
            .chunks_exact(3)
            .all(|p| p == [255, 0, 0]));
    }

    #[test]
    fn clamps_to_the_image_and_rejects_empty_crops() {
        let image = ColorImage::filled([4, 4], Color32::WHITE);
        let big = Rect::from_min_max(pos2(-10.0, -10.0), pos2(100.0, 100.0));
        assert!(crop_to_png(&image, big, 1.0).is_ok());
        let outside = Rect::from_min_max(pos2(10.0, 10.0), pos2(20.0, 20.0));
        assert!(crop_to_png(&image, outside, 1.0).is_err());
    }
}
