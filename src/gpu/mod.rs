//! GPU layer: wgpu device acquisition and WGSL compute pipelines (each with a CPU twin).
pub mod device;
pub mod map;
