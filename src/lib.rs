//! # aeroservo — flight-control law design for flexible aircraft
//!
//! Implements *Aeroelastic Vehicle Multivariable Control Synthesis with Analytical Robustness
//! Evaluation*: a classical synthesis by sequential loop closures (root loci versus k22, kcf,
//! k11), a model-following LQR (locus versus ρ) with loop transfer recovery, and the
//! σ_min[I + (KG)⁻¹] robustness analysis with its closed-form approximations.
//!
//! ## Crate map (layers depend only downwards)
//!
//! | layer | modules | role |
//! | --- | --- | --- |
//! | core | [`core`] | pure `f64` numerics, no egui/wgpu: [`core::poly`], [`core::statespace`], [`core::zeros`], [`core::freq`], [`core::rlocus`], [`core::riccati`], [`core::symmetric_locus`] (ρ loci), [`core::robustness`], [`core::analytic`], [`core::step`], [`core::model`], [`core::plant`], [`core::classical`], [`core::model_following`], [`core::pipeline`] (the single source of numbers), [`core::map`] (design-space sweeps, CPU twin of the GPU path) |
//! | gpu | `gpu` (native) | wgpu device acquisition and the WGSL compute pipelines (`shaders/*.wgsl`), each with a CPU path giving the same answer |
//! | app | [`app`] | the egui views (`*_ui` functions over computed results), background recomputation, platform services (files natively, upload/download in the browser) |
//! | edges | [`report`], `snapshot`, `cli`, `bench` (native), `web` (wasm32) | text/JSON report, headless PNG rendering through egui-wgpu, the command line, the python-control comparison workload, the browser entry point |
//!
//! Errors are typed (`thiserror`) in the library ([`core::error::CoreError`],
//! [`core::model::ModelError`], [`core::riccati::RiccatiError`], …); `anyhow` only at the CLI edge.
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
