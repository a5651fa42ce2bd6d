//! Compute core: pure `f64` numerics, no egui/wgpu.
//!
//! Two folders, one direction:
//! * [`lti`] — general tools for linear time-invariant systems, usable for any model:
//!   [`lti::linalg`], [`lti::poly`] → [`lti::statespace`], [`lti::zeros`] → [`lti::freq`],
//!   [`lti::rlocus`], [`lti::riccati`], [`lti::robustness`], [`lti::step`];
//! * [`design`] — this paper's aircraft models and syntheses, built on [`lti`]:
//!   [`design::model`], [`design::plant`] → [`design::classical`],
//!   [`design::model_following`] (with [`design::symmetric_locus`]), [`design::analytic`],
//!   [`design::inputs`] → [`design::pipeline`] (both designs as memoized stages, the single
//!   source of numbers for the report, the app, the snapshots and the bench) and
//!   [`design::map`] (design-space sweeps).
//!
//! [`error`] holds the typed errors both share; [`par`] the fork–join both use for independent
//! pieces of one computation.
pub mod design;
pub mod error;
pub mod lti;
pub mod par;
