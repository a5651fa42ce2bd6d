//! Headless rendering: the offscreen egui-wgpu renderer ([`render::OffscreenRenderer`]) that
//! the app's Export PNG ([`crate::app::export`]) and `aeroservo snapshot` draw the views with.
pub mod render;
