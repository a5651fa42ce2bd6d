//! Headless rendering: the offscreen egui-wgpu renderer ([`render::OffscreenRenderer`]) that
//! the app's Export PNG ([`crate::app::export`]) and `aeroservo snapshot` draw the views with,
//! and the SVG writer ([`svg`]) of the same drawing (no GPU needed; plain string building, so
//! the browser build has it too: the renderer is native only).
#[cfg(not(target_arch = "wasm32"))]
pub mod render;
pub mod svg;
