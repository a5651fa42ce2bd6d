//! # aeroservo — flight-control law design for flexible aircraft
//!
//! (crate map filled in below as modules land)
#![forbid(unsafe_code)]

pub mod core;
pub mod gpu;
pub mod report;
pub mod snapshot;
