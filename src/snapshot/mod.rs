//! Headless snapshots: egui views rendered offscreen through egui-wgpu into PNG.
pub mod render;
pub mod views;
