//! # aeroservo — flight-control law design for flexible aircraft
//!
//! (crate map: see README)
#![forbid(unsafe_code)]

pub mod app;
#[cfg(not(target_arch = "wasm32"))]
pub mod bench;
pub mod core;
#[cfg(not(target_arch = "wasm32"))]
pub mod gpu;
pub mod report;
#[cfg(not(target_arch = "wasm32"))]
pub mod snapshot;

#[cfg(not(target_arch = "wasm32"))]
pub mod cli;

#[cfg(target_arch = "wasm32")]
pub mod web;
