//! Design-space maps: τ_max, σ_min, the damping of both modes and the exact common-delay
//! margin over a plane of two gains, in `f64` on the CPU; the `f32` GPU path
//! ([`crate::gpu::map`]) uploads the same precomputed data and mirrors the kernels.
//!
//! | file | concern | WGSL twin |
//! |---|---|---|
//! | `spec.rs` | the request: gains, axes, design, frequency set; parsing and validation | — |
//! | `common.rs` | loop numerics of both designs: grid candidates, refinement, light-mode minima, the exact delay margin, the point summary | `shaders/map_common.wgsl` |
//! | `classical.rs` | the classical kernel (two of k22, kcf, k11) | `shaders/map_classical.wgsl` |
//! | `model_following.rs` | the model-following kernel (ρ × q_ltr) | `shaders/map_mf.wgsl` |
//! | `poles.rs` | the classical points' closed-loop poles: Aberth on the modal form, warm-started from anchors | `aberth` in `shaders/map_classical.wgsl` |
//! | `sweep.rs` | the CPU sweep over the grid (rayon) | — |
//! | `csv.rs` | the CSV of a computed map | — |
//!
//! **τ bound.** On one frequency set per map, derived from the model as the `report` sweep
//! derives its own ([`MapSpec::omega_for`]: the spec's range — default 0.01–100 rad/s at 512
//! points, i.e. 128 per decade — widened to a decade beyond every pole and zero, plus clusters
//! at lightly damped ones), the bound `2·asin(σ/2)/ω` (σ < 2) of the input-multiplicative
//! robustness test (the paper's Eq. 19, [`crate::core::lti::robustness`]) is sampled; its best
//! grid local minima (those within 5 % of the grid minimum, at most three) are refined by
//! Brent's method in log ω ([`crate::core::lti::robustness::brent_log`]; the GPU shaders use
//! golden section, Kiefer 1953) between the neighbouring grid points, as
//! [`crate::core::lti::robustness`] does, and each point's own lightly damped closed-loop poles
//! that the shared set does not resolve are sampled and refined ([`light_mode_minima`], f64 on
//! the CPU for both paths), so τ_max matches the `report` pipeline. σ_min is refined the same
//! way.
//!
//! Every existing path `crate::core::design::map::X` names the item wherever it lives now:
//! the public items of the files are re-exported here.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use crate::core::error::CoreError;

mod classical;
mod common;
mod csv;
mod model_following;
mod poles;
mod spec;
mod sweep;

pub use crate::core::lti::robustness::tau_bound;
pub use classical::{ClassicalMapData, ModalForm};
pub use common::{
    best_local_minima, delay_margin_2x2, finish_point, light_mode_minima, touch_up_point,
};
pub use model_following::{MfMapData, MfModal, MfQ, MfRho};
pub use poles::{
    f32_roots_uncertain, modal_aberth, AnchorPlan, ANCHOR_STEP, ANCHOR_SWEEPS, POINT_SWEEPS,
};
pub use spec::{MapAxis, MapDesign, MapGain, MapSpec};
pub use sweep::{sweep_cpu, sweep_cpu_with_plant};

/// Default number of frequencies of a map sweep (the benchmark size).
pub const DEFAULT_N_FREQ: usize = 512;

/// Grid local minima within this factor of the grid minimum are refined.
pub const REFINE_WITHIN: f64 = 1.05;

/// At most this many grid local minima are refined per point.
pub const MAX_REFINE: usize = 3;

/// Errors of the map sweep.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MapError {
    /// An axis or grid setting is not admissible.
    #[error("invalid map setting {what}: {reason}")]
    InvalidSpec {
        /// What is wrong, in neutral words: the axis (`k22:0:1:0`, `k22`), a setting (`axes`,
        /// `frequencies`) or a design input's name (`q_ltr`); the CLI names its flag for it
        /// (`cli/map.rs`).
        what: String,
        /// Why.
        reason: String,
    },
    /// The compute core failed (Riccati, eigenvalues, …).
    #[error(transparent)]
    Core(#[from] CoreError),
    /// The sweep was cancelled through [`MapProgress::cancel`].
    #[error("the map computation was cancelled")]
    Cancelled,
}

pub(super) fn invalid(what: &str, reason: impl Into<String>) -> MapError {
    MapError::InvalidSpec {
        what: what.to_string(),
        reason: reason.into(),
    }
}

/// Results at one grid point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MapPoint {
    /// Allowable delay τ_max (s); `None` when unbounded (σ ≥ 2 everywhere) or unstable.
    pub tau_max_s: Option<f64>,
    /// Binding frequency of τ_max (rad/s), NaN when `tau_max_s` is `None`.
    pub tau_freq_rad_s: f64,
    /// Minimum of σ_min[I + L⁻¹] over the frequency range (∞ when L vanishes).
    pub sigma_min: f64,
    /// Its frequency (rad/s).
    pub sigma_min_freq_rad_s: f64,
    /// Nominal closed-loop stability.
    pub stable: bool,
    /// Short-period (lower-ωn complex pair) damping ratio; NaN if there is no such pair.
    pub zeta_sp: f64,
    /// Short-period natural frequency (rad/s).
    pub wn_sp: f64,
    /// Aeroelastic (higher-ωn pair) damping ratio; NaN if there is no such pair.
    pub zeta_f1: f64,
    /// Aeroelastic natural frequency (rad/s).
    pub wn_f1: f64,
    /// Exact common-delay margin (s): the smallest delay common to both plant inputs that
    /// destabilizes the loop ([`delay_margin_2x2`]); `None` when unbounded (no eigenvalue of
    /// `L(jω)` reaches the unit circle), when the nominal loop is unstable, or when the map
    /// did not compute it ([`DesignMap::has_delay_margin`]).
    pub delay_margin_s: Option<f64>,
    /// Its frequency (rad/s; ∞ when the feedthrough alone destabilizes), NaN when
    /// `delay_margin_s` is `None`.
    pub delay_margin_freq_rad_s: f64,
}

/// A computed map; `points` is row-major with y outer: index `iy·nx + ix`.
#[derive(Clone, Debug, PartialEq)]
pub struct DesignMap {
    /// The request.
    pub spec: MapSpec,
    /// x axis values.
    pub x_values: Vec<f64>,
    /// y axis values.
    pub y_values: Vec<f64>,
    /// Per-point results.
    pub points: Vec<MapPoint>,
    /// Whether the points carry the exact delay margin (the CPU paths and the classical GPU
    /// path, completed on the CPU, do; the model-following GPU path does not).
    pub has_delay_margin: bool,
}

impl DesignMap {
    /// The point at `(ix, iy)`.
    pub fn at(&self, ix: usize, iy: usize) -> Option<&MapPoint> {
        if ix >= self.x_values.len() {
            return None;
        }
        self.points.get(iy * self.x_values.len() + ix)
    }

    /// Finite τ_max range `(min, max)` over the map, if any point has one.
    pub fn tau_range(&self) -> Option<(f64, f64)> {
        let mut r: Option<(f64, f64)> = None;
        for t in self.points.iter().filter_map(|p| p.tau_max_s) {
            r = Some(match r {
                None => (t, t),
                Some((a, b)) => (a.min(t), b.max(t)),
            });
        }
        r
    }
}

/// Shared progress counter and cancel flag of a running sweep.
#[derive(Debug, Default)]
pub struct MapProgress {
    /// Grid points done.
    pub done: AtomicUsize,
    /// Set to stop the sweep early (it returns [`MapError::Cancelled`]).
    pub cancel: AtomicBool,
}

impl MapProgress {
    /// Counts `n` more grid points done (the GPU path counts its batches).
    pub fn add(&self, n: usize) {
        self.done.fetch_add(n, Ordering::Relaxed);
    }
    pub(super) fn cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }
}
