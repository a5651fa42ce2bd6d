//! Offscreen rendering of egui frames into RGBA images, with no window and no surface.
//!
//! [`OffscreenRenderer`] owns a [`GpuContext`], an [`egui_wgpu::Renderer`] and an
//! [`egui::Context`]. Each [`OffscreenRenderer::render`] call lays the ui out in a
//! [`egui::CentralPanel`] filling the frame, runs egui a few passes so the layout settles,
//! paints the last pass into a texture and reads it back as an [`RgbaImage`].
//!
//! The target is [`TARGET_FORMAT`] (`Rgba8Unorm`, the gamma-space framebuffer that eframe
//! and egui_kittest also render into), so the bytes read back are sRGB-encoded RGBA, ready
//! for a PNG, and look the same as the live app.

use std::collections::HashSet;
use std::path::Path;
use std::time::Duration;

use crate::gpu::device::{pop_validation, read_mapped, GpuContext, GpuError};

/// Texture format rendered into: gamma-space RGBA, 8 bits per channel.
///
/// egui-wgpu prefers a non-sRGB target: egui blends in gamma space, like eframe's window
/// surface and egui_kittest's snapshots, and the values written are already sRGB-encoded.
pub const TARGET_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;

/// How many egui passes [`OffscreenRenderer::render`] runs before painting the last one.
pub const LAYOUT_PASSES: usize = 3;

/// How long to wait for the GPU to finish a frame (software rasterisers can be slow).
const GPU_TIMEOUT: Duration = Duration::from_secs(60);

/// Largest per-channel difference still counted as "the same colour" by [`RgbaImage::is_blank`].
const BLANK_TOLERANCE: u8 = 4;

/// Errors from offscreen rendering and PNG encoding.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// Acquiring or using the GPU failed.
    #[error(transparent)]
    Gpu(#[from] GpuError),

    /// The requested frame size is zero or larger than the device allows.
    #[error("invalid frame size {width}×{height} px (each side must be 1..={max})")]
    InvalidSize {
        /// Requested width in pixels.
        width: u32,
        /// Requested height in pixels.
        height: u32,
        /// The device's largest 2D texture side.
        max: u32,
    },

    /// `pixels_per_point` was not a finite positive number.
    #[error("invalid pixels_per_point {0} (must be finite and > 0)")]
    InvalidScale(f32),

    /// The pixel buffer does not hold `width × height × 4` bytes.
    #[error("image buffer holds {actual} bytes, but {width}×{height} RGBA needs {expected}")]
    BufferSize {
        /// Image width in pixels.
        width: u32,
        /// Image height in pixels.
        height: u32,
        /// `width × height × 4`.
        expected: usize,
        /// `pixels.len()`.
        actual: usize,
    },

    /// Encoding a PNG failed.
    #[error("PNG encoding failed: {0}")]
    PngEncode(#[from] png::EncodingError),

    /// Decoding a PNG failed.
    #[error("PNG decoding failed: {0}")]
    PngDecode(#[from] png::DecodingError),

    /// The PNG decoded to a layout this module does not convert to RGBA8.
    #[error("unsupported PNG layout {0} (expected 8-bit RGBA, RGB, grey or grey+alpha)")]
    UnsupportedPng(String),

    /// Writing a file failed.
    #[error("could not write {path}: {source}")]
    Io {
        /// The file being written.
        path: String,
        /// The underlying error.
        source: std::io::Error,
    },
}

/// An 8-bit, sRGB-encoded RGBA image, rows top to bottom, no padding.
#[derive(Clone, PartialEq, Eq)]
pub struct RgbaImage {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width × height × 4` bytes, RGBA per pixel.
    pub pixels: Vec<u8>,
}

impl std::fmt::Debug for RgbaImage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RgbaImage")
            .field("width", &self.width)
            .field("height", &self.height)
            .field("bytes", &self.pixels.len())
            .finish()
    }
}

impl RgbaImage {
    /// Number of bytes `width × height` RGBA pixels need.
    fn expected_len(width: u32, height: u32) -> usize {
        width as usize * height as usize * 4
    }

    fn check_len(&self) -> Result<(), RenderError> {
        let expected = Self::expected_len(self.width, self.height);
        if self.pixels.len() == expected {
            Ok(())
        } else {
            Err(RenderError::BufferSize {
                width: self.width,
                height: self.height,
                expected,
                actual: self.pixels.len(),
            })
        }
    }

    /// The RGBA value at `(x, y)`, or `None` outside the image.
    pub fn pixel(&self, x: u32, y: u32) -> Option<[u8; 4]> {
        if x >= self.width || y >= self.height {
            return None;
        }
        let i = (y as usize * self.width as usize + x as usize) * 4;
        let p = self.pixels.get(i..i + 4)?;
        Some([p[0], p[1], p[2], p[3]])
    }

    /// Encodes the image as an 8-bit RGBA PNG tagged sRGB.
    ///
    /// # Errors
    /// [`RenderError::BufferSize`] if `pixels` does not match the size, or a PNG error.
    pub fn encode_png(&self) -> Result<Vec<u8>, RenderError> {
        self.check_len()?;
        let mut out = Vec::new();
        {
            let mut encoder = png::Encoder::new(&mut out, self.width, self.height);
            encoder.set_color(png::ColorType::Rgba);
            encoder.set_depth(png::BitDepth::Eight);
            encoder.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
            let mut writer = encoder.write_header()?;
            writer.write_image_data(&self.pixels)?;
            writer.finish()?;
        }
        Ok(out)
    }

    /// Decodes a PNG (8-bit, or 16-bit stripped to 8; RGBA, RGB, grey, grey+alpha or
    /// indexed) into RGBA.
    ///
    /// # Errors
    /// A PNG decoding error, or [`RenderError::UnsupportedPng`].
    pub fn decode_png(bytes: &[u8]) -> Result<Self, RenderError> {
        let mut decoder = png::Decoder::new(std::io::Cursor::new(bytes));
        decoder.set_transformations(png::Transformations::normalize_to_color8());
        let mut reader = decoder.read_info()?;
        let size = reader.output_buffer_size().ok_or_else(|| {
            RenderError::UnsupportedPng("image too large to decode into memory".into())
        })?;
        let mut buf = vec![0; size];
        let info = reader.next_frame(&mut buf)?;
        if info.bit_depth != png::BitDepth::Eight {
            return Err(RenderError::UnsupportedPng(format!(
                "{:?} {:?}",
                info.color_type, info.bit_depth
            )));
        }
        let (width, height) = (info.width, info.height);
        let row = info.line_size;
        let mut pixels = Vec::with_capacity(Self::expected_len(width, height));
        for line in buf.chunks_exact(row).take(height as usize) {
            match info.color_type {
                png::ColorType::Rgba => pixels.extend_from_slice(&line[..width as usize * 4]),
                png::ColorType::Rgb => {
                    for p in line.chunks_exact(3).take(width as usize) {
                        pixels.extend_from_slice(&[p[0], p[1], p[2], 255]);
                    }
                }
                png::ColorType::GrayscaleAlpha => {
                    for p in line.chunks_exact(2).take(width as usize) {
                        pixels.extend_from_slice(&[p[0], p[0], p[0], p[1]]);
                    }
                }
                png::ColorType::Grayscale => {
                    for &g in line.iter().take(width as usize) {
                        pixels.extend_from_slice(&[g, g, g, 255]);
                    }
                }
                png::ColorType::Indexed => {
                    return Err(RenderError::UnsupportedPng("indexed, not expanded".into()));
                }
            }
        }
        let image = Self {
            width,
            height,
            pixels,
        };
        image.check_len()?;
        Ok(image)
    }

    /// Writes the image to `path` as a PNG (see [`Self::encode_png`]), atomically
    /// ([`crate::fileio::write_atomic`]: a failed write leaves the previous file intact).
    ///
    /// # Errors
    /// A PNG error, or [`RenderError::Io`] if the file cannot be written.
    pub fn save_png(&self, path: &Path) -> Result<(), RenderError> {
        let bytes = self.encode_png()?;
        crate::fileio::write_atomic(path, &bytes).map_err(|source| RenderError::Io {
            path: path.display().to_string(),
            source,
        })
    }

    /// Number of distinct RGBA values in the image.
    pub fn distinct_colors(&self) -> usize {
        self.pixels
            .chunks_exact(4)
            .map(|p| u32::from_le_bytes([p[0], p[1], p[2], p[3]]))
            .collect::<HashSet<_>>()
            .len()
    }

    /// Whether the image is (nearly) one colour: every pixel within a few levels per channel
    /// of the first. An empty image is blank.
    pub fn is_blank(&self) -> bool {
        let Some(first) = self.pixels.get(..4) else {
            return true;
        };
        self.pixels.chunks_exact(4).all(|p| {
            p.iter()
                .zip(first)
                .all(|(a, b)| a.abs_diff(*b) <= BLANK_TOLERANCE)
        })
    }
}

/// Renders egui uis offscreen into [`RgbaImage`]s; reusable for any number of frames.
pub struct OffscreenRenderer {
    gpu: GpuContext,
    renderer: egui_wgpu::Renderer,
    ctx: egui::Context,
}

impl std::fmt::Debug for OffscreenRenderer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("OffscreenRenderer")
            .field("gpu", &self.gpu)
            .finish_non_exhaustive()
    }
}

impl OffscreenRenderer {
    /// Acquires a GPU (see [`GpuContext::new_blocking`]) and sets up egui for snapshots:
    /// predictable rendering (no dithering, no MSAA, software texture filtering), no
    /// animations and no blinking cursor, so the same ui gives the same pixels.
    ///
    /// # Errors
    /// [`RenderError::Gpu`] when no adapter or device is available.
    pub fn new() -> Result<Self, RenderError> {
        Self::with_options(egui_wgpu::RendererOptions::PREDICTABLE)
    }

    /// Like [`Self::new`], with other egui-wgpu options (e.g. `RendererOptions::default()`,
    /// with dithering and hardware texture filtering, as the live app renders).
    ///
    /// # Errors
    /// [`RenderError::Gpu`] when no adapter or device is available.
    pub fn with_options(options: egui_wgpu::RendererOptions) -> Result<Self, RenderError> {
        let gpu = GpuContext::new_blocking()?;
        let renderer = egui_wgpu::Renderer::new(&gpu.device, TARGET_FORMAT, options);
        let ctx = egui::Context::default();
        ctx.all_styles_mut(|style| {
            style.animation_time = 0.0;
            style.visuals.text_cursor.blink = false;
            style.scroll_animation = egui::style::ScrollAnimation::none();
        });
        Ok(Self { gpu, renderer, ctx })
    }

    /// The adapter in use, e.g. `"Vulkan | llvmpipe (LLVM 15.0.6, 256 bits) | Cpu"`.
    pub fn adapter(&self) -> String {
        self.gpu.describe()
    }

    /// The GPU device and queue this renderer draws with.
    pub fn gpu(&self) -> &GpuContext {
        &self.gpu
    }

    /// The egui context, kept across frames (style, fonts and memory persist).
    pub fn context(&self) -> &egui::Context {
        &self.ctx
    }

    /// Renders `ui` into a `width_px × height_px` image at `pixels_per_point` physical pixels
    /// per egui point.
    ///
    /// `ui` is shown inside a [`egui::CentralPanel`] that fills the frame, and is called once
    /// per pass ([`LAYOUT_PASSES`] passes, so sizes measured in one pass are used by the next);
    /// the last pass is painted.
    ///
    /// # Errors
    /// [`RenderError::InvalidSize`] / [`RenderError::InvalidScale`] for bad arguments,
    /// [`RenderError::Gpu`] if the GPU reports an error or the read-back fails.
    pub fn render(
        &mut self,
        width_px: u32,
        height_px: u32,
        pixels_per_point: f32,
        mut ui: impl FnMut(&mut egui::Ui),
    ) -> Result<RgbaImage, RenderError> {
        let max = self.gpu.device.limits().max_texture_dimension_2d;
        if width_px == 0 || height_px == 0 || width_px > max || height_px > max {
            return Err(RenderError::InvalidSize {
                width: width_px,
                height: height_px,
                max,
            });
        }
        if !(pixels_per_point.is_finite() && pixels_per_point > 0.0) {
            return Err(RenderError::InvalidScale(pixels_per_point));
        }

        let mut input = egui::RawInput {
            screen_rect: Some(egui::Rect::from_min_size(
                egui::Pos2::ZERO,
                egui::vec2(width_px as f32, height_px as f32) / pixels_per_point,
            )),
            max_texture_side: Some(max as usize),
            ..Default::default()
        };
        input
            .viewports
            .entry(egui::ViewportId::ROOT)
            .or_default()
            .native_pixels_per_point = Some(pixels_per_point);

        let mut output = self.run_pass(input.clone(), &mut ui);
        for _ in 1..LAYOUT_PASSES {
            let next = self.run_pass(input.clone(), &mut ui);
            // Nothing of an unpainted pass is drawn, so its frees can happen right away.
            self.free_textures(std::mem::replace(&mut output, next));
        }

        let ppp = output.pixels_per_point;
        let primitives = self.ctx.tessellate(output.shapes.clone(), ppp);
        let result = self.paint(&primitives, [width_px, height_px], ppp);
        // Free after painting, whether or not painting worked, so no delta is left unapplied.
        self.free_textures(output);
        result
    }

    /// Runs one egui pass with `ui` in a full-frame central panel and uploads its textures.
    fn run_pass(
        &mut self,
        input: egui::RawInput,
        ui: &mut impl FnMut(&mut egui::Ui),
    ) -> egui::FullOutput {
        let mut output = self.ctx.run_ui(input, |root| {
            // The panel's fill is left to the clear colour (`paint` clears with
            // `panel_fill`): same pixels, but a software rasteriser spends most of a frame
            // shading one full-screen quad.
            let frame = egui::Frame::central_panel(root.style()).fill(egui::Color32::TRANSPARENT);
            egui::CentralPanel::default()
                .frame(frame)
                .show(root, |panel| ui(panel));
        });
        self.upload_textures(&mut output.textures_delta);
        output
    }

    /// Applies the texture uploads of one pass (the font atlas on the first frame).
    fn upload_textures(&mut self, delta: &mut egui::TexturesDelta) {
        for (id, images) in delta.set.drain() {
            for image in &images {
                self.renderer
                    .update_texture(&self.gpu.device, &self.gpu.queue, id, image);
            }
        }
    }

    /// Applies the texture frees of one pass's output and drops it.
    fn free_textures(&mut self, mut output: egui::FullOutput) {
        for id in output.textures_delta.free.drain() {
            self.renderer.free_texture(&id);
        }
        // Uploads were applied already; clear defensively so the drop check never fires.
        output.textures_delta.clear();
    }

    /// Paints tessellated primitives into a fresh texture and reads it back.
    fn paint(
        &mut self,
        primitives: &[egui::ClippedPrimitive],
        size_in_pixels: [u32; 2],
        pixels_per_point: f32,
    ) -> Result<RgbaImage, RenderError> {
        let device = &self.gpu.device;
        let queue = &self.gpu.queue;
        let [width, height] = size_in_pixels;
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);

        let screen = egui_wgpu::ScreenDescriptor {
            size_in_pixels,
            pixels_per_point,
        };
        let extent = wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        };
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("offscreen egui target"),
            size: extent,
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: TARGET_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let view = texture.create_view(&wgpu::TextureViewDescriptor::default());

        // Rows in a texture-to-buffer copy must start on 256-byte boundaries.
        let unpadded_row = width as usize * 4;
        let align = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT as usize;
        let padded_row = unpadded_row.div_ceil(align) * align;
        let readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("offscreen egui readback"),
            size: (padded_row * height as usize) as wgpu::BufferAddress,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });

        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("offscreen egui encoder"),
        });
        let user_buffers =
            self.renderer
                .update_buffers(device, queue, &mut encoder, primitives, &screen);

        // The central panel's background (see `run_pass`).
        let clear = self.ctx.global_style().visuals.panel_fill;
        {
            let mut pass = encoder
                .begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some("offscreen egui pass"),
                    color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                        view: &view,
                        resolve_target: None,
                        ops: wgpu::Operations {
                            // The target is gamma-space, so the sRGB bytes go in unconverted.
                            load: wgpu::LoadOp::Clear(wgpu::Color {
                                r: f64::from(clear.r()) / 255.0,
                                g: f64::from(clear.g()) / 255.0,
                                b: f64::from(clear.b()) / 255.0,
                                a: f64::from(clear.a()) / 255.0,
                            }),
                            store: wgpu::StoreOp::Store,
                        },
                        depth_slice: None,
                    })],
                    ..Default::default()
                })
                .forget_lifetime();
            self.renderer.render(&mut pass, primitives, &screen);
        }

        encoder.copy_texture_to_buffer(
            texture.as_image_copy(),
            wgpu::TexelCopyBufferInfo {
                buffer: &readback,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(padded_row as u32),
                    rows_per_image: Some(height),
                },
            },
            extent,
        );

        let submission = queue.submit(user_buffers.into_iter().chain([encoder.finish()]));
        pop_validation(scope)?;

        let pixels = read_mapped(device, &readback, None, submission, GPU_TIMEOUT, |mapped| {
            let mut pixels = Vec::with_capacity(unpadded_row * height as usize);
            for row in mapped.chunks_exact(padded_row) {
                pixels.extend_from_slice(&row[..unpadded_row]);
            }
            pixels
        })?;

        Ok(RgbaImage {
            width,
            height,
            pixels,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A renderer, or a panic that says how to get an adapter.
    fn renderer() -> OffscreenRenderer {
        OffscreenRenderer::new().unwrap_or_else(|err| panic!("{err}"))
    }

    /// A heading, a label and a hand-painted diagonal line.
    fn sample_ui(ui: &mut egui::Ui) {
        ui.heading("Pitch loop");
        ui.label("short-period damping 0.7");
        let (rect, _) = ui.allocate_exact_size(egui::vec2(200.0, 80.0), egui::Sense::hover());
        ui.painter().line_segment(
            [rect.left_bottom(), rect.right_top()],
            egui::Stroke::new(3.0, egui::Color32::from_rgb(230, 80, 40)),
        );
    }

    #[test]
    fn renders_heading_and_line() {
        let mut r = renderer();
        let image = r
            .render(320, 200, 1.0, sample_ui)
            .unwrap_or_else(|err| panic!("{err}"));
        assert_eq!((image.width, image.height), (320, 200));
        assert_eq!(image.pixels.len(), 320 * 200 * 4);
        assert!(!image.is_blank(), "frame came back one colour");
        // Anti-aliased text and the orange line give many shades.
        assert!(image.distinct_colors() > 20, "{}", image.distinct_colors());
        // The line's middle (panel margin 8 pt, heading + label above it) is orange-ish.
        let orange = image
            .pixels
            .chunks_exact(4)
            .filter(|p| p[0] > 180 && p[1] < 130 && p[2] < 100)
            .count();
        assert!(orange > 100, "only {orange} orange pixels");
    }

    #[test]
    fn renderer_is_reusable_and_deterministic() {
        let mut r = renderer();
        let first = r
            .render(320, 200, 1.0, sample_ui)
            .unwrap_or_else(|err| panic!("{err}"));
        let second = r
            .render(320, 200, 1.0, sample_ui)
            .unwrap_or_else(|err| panic!("{err}"));
        assert_eq!(first, second);
        // A different size and scale on the same renderer.
        let hidpi = r
            .render(300, 150, 2.0, |ui| {
                ui.label("hi-dpi");
            })
            .unwrap_or_else(|err| panic!("{err}"));
        assert_eq!((hidpi.width, hidpi.height), (300, 150));
        assert!(!hidpi.is_blank());
    }

    #[test]
    fn rejects_bad_sizes() {
        let mut r = renderer();
        assert!(matches!(
            r.render(0, 10, 1.0, |_| {}),
            Err(RenderError::InvalidSize { .. })
        ));
        assert!(matches!(
            r.render(10, 10, f32::NAN, |_| {}),
            Err(RenderError::InvalidScale(_))
        ));
    }

    #[test]
    fn png_round_trip() {
        let mut r = renderer();
        let image = r
            .render(320, 200, 1.0, sample_ui)
            .unwrap_or_else(|err| panic!("{err}"));
        let bytes = image.encode_png().unwrap_or_else(|err| panic!("{err}"));
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
        let back = RgbaImage::decode_png(&bytes).unwrap_or_else(|err| panic!("{err}"));
        assert_eq!(back, image);

        let dir = std::env::temp_dir().join(format!("aeroservo-render-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap_or_else(|err| panic!("{err}"));
        let path = dir.join("frame.png");
        image.save_png(&path).unwrap_or_else(|err| panic!("{err}"));
        let from_disk = std::fs::read(&path).unwrap_or_else(|err| panic!("{err}"));
        assert_eq!(from_disk, bytes);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn blank_and_distinct_colour_helpers() {
        let mut image = RgbaImage {
            width: 2,
            height: 2,
            pixels: [10, 20, 30, 255].repeat(4),
        };
        assert!(image.is_blank());
        assert_eq!(image.distinct_colors(), 1);
        image.pixels[4] = 12; // within tolerance: still blank, but two colours
        assert!(image.is_blank());
        assert_eq!(image.distinct_colors(), 2);
        image.pixels[8] = 200;
        assert!(!image.is_blank());
        assert_eq!(image.pixel(1, 1), Some([10, 20, 30, 255]));
        assert_eq!(image.pixel(2, 0), None);

        image.pixels.pop();
        assert!(matches!(
            image.encode_png(),
            Err(RenderError::BufferSize { .. })
        ));
    }

    /// Measures the cost of a 1280×800 frame: `cargo test --release --lib render_time -- --ignored --nocapture`.
    #[test]
    #[ignore = "timing, not a check"]
    fn render_time_1280x800() {
        let mut r = renderer();
        let busy = |ui: &mut egui::Ui| {
            ui.heading("Bode margins");
            for i in 0..30 {
                ui.label(format!("mode {i}: ζ = 0.{i:02}, ω = {i}.5 rad/s"));
            }
            let (rect, _) = ui.allocate_exact_size(ui.available_size(), egui::Sense::hover());
            let points: Vec<egui::Pos2> = (0..1000)
                .map(|i| {
                    let t = i as f32 / 999.0;
                    egui::pos2(
                        rect.left() + t * rect.width(),
                        rect.center().y + (t * 40.0).sin() * rect.height() * 0.4,
                    )
                })
                .collect();
            ui.painter().add(egui::Shape::line(
                points,
                egui::Stroke::new(1.5, egui::Color32::LIGHT_BLUE),
            ));
        };
        let warm = std::time::Instant::now();
        let _ = r
            .render(1280, 800, 1.0, busy)
            .unwrap_or_else(|err| panic!("{err}"));
        let first = warm.elapsed();
        let n = 10;
        let start = std::time::Instant::now();
        for _ in 0..n {
            let image = r
                .render(1280, 800, 1.0, busy)
                .unwrap_or_else(|err| panic!("{err}"));
            assert!(!image.is_blank());
        }
        let each = start.elapsed() / n;
        eprintln!(
            "{}: first frame {first:?}, then {each:?} per 1280×800 frame",
            r.adapter()
        );
    }
}
