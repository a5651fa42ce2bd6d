//! Compute core: pure `f64` numerics, no egui/wgpu.
//!
//! Layers, bottom up: [`linalg`], [`poly`] → [`statespace`], [`zeros`] → [`freq`],
//! [`rlocus`], [`riccati`], [`robustness`], [`analytic`], [`step`] → [`model`], [`plant`] →
//! the syntheses [`classical`] and [`model_following`] → [`pipeline`] (both designs at once,
//! the single source of numbers for the report, the app and the snapshots).
pub mod analytic;
pub mod classical;
pub mod error;
pub mod freq;
pub mod linalg;
pub mod map;
pub mod model;
pub mod model_following;
pub mod pipeline;
pub mod plant;
pub mod poly;
pub mod riccati;
pub mod rlocus;
pub mod robustness;
pub mod statespace;
pub mod step;
pub mod symmetric_locus;
pub mod zeros;
