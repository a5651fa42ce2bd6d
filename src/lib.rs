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
//! | core | [`core`] | pure `f64` numerics, no egui/wgpu. [`core::lti`]: general LTI tools ([`core::lti::linalg`], [`core::lti::poly`], [`core::lti::statespace`], [`core::lti::zeros`], [`core::lti::freq`], [`core::lti::rlocus`], [`core::lti::riccati`], [`core::lti::robustness`], [`core::lti::margins`] (exact delay, loop-at-a-time and disk margins), [`core::lti::step`]). [`core::design`]: this paper's models and syntheses ([`core::design::model`], [`core::design::plant`], [`core::design::classical`], [`core::design::model_following`], [`core::design::symmetric_locus`] (ρ loci), [`core::design::analytic`], [`core::design::inputs`] (what a user sets, one validation), [`core::design::delay`] (the loops simulated with a true delay), [`core::design::requirements`] (ζ, ωn, settling and τ requirements checked on the closed loops), [`core::design::pipeline`] (the staged, memoized [`core::design::pipeline::Pipeline`]: the single source of numbers for the app, the report and the bench; the two designs, the ρ locus beside the LTR chain, the classical loci beside the classical loop chain, the state-feedback loop's σ beside the LTR chain, on two threads natively), [`core::design::map`] (design-space sweeps, CPU twin of the GPU path)). [`core::par`]: the fork–join (rayon natively, sequential on wasm32) the stages and evaluators use for independent pieces |
//! | gpu | `gpu` (native) | wgpu device acquisition and the WGSL compute pipelines (`shaders/*.wgsl`), each with a CPU path giving the same answer |
//! | app | [`app`] | the egui views (`*_ui` functions over computed results; `app::views::table` lays out the tables that must fit narrow windows), background recomputation, undo/redo of inputs and requirements (`app::history`), platform services (files natively, upload/download in the browser) |
//! | edges | [`interchange`] (`.mat`/`.npz` models in, designs out), [`report`], `snapshot`, `cli`, `bench`, `fileio` (native), `web` (wasm32) | text/JSON report, headless PNG rendering through egui-wgpu, the command line, the python-control comparison workload, atomic file output (temporary file + rename), the browser entry point |
//!
//! Errors are typed (`thiserror`) in the library ([`core::error::CoreError`],
//! [`core::design::model::ModelError`], [`core::lti::riccati::RiccatiError`], …); `anyhow` only at the CLI edge.
#![forbid(unsafe_code)]

pub mod app;
#[cfg(not(target_arch = "wasm32"))]
pub mod bench;
pub mod core;
#[cfg(not(target_arch = "wasm32"))]
pub mod fileio;
#[cfg(not(target_arch = "wasm32"))]
pub mod gpu;
pub mod interchange;
pub mod report;
pub mod snapshot;

#[cfg(not(target_arch = "wasm32"))]
pub mod cli;

#[cfg(target_arch = "wasm32")]
pub mod web;
