//! # aeroservo — flight-control law design for flexible aircraft
//!
//! (crate map: see README)
#![forbid(unsafe_code)]

pub mod app;
pub mod core;
pub mod gpu;
pub mod report;
pub mod snapshot;

#[cfg(not(target_arch = "wasm32"))]
pub mod cli;
