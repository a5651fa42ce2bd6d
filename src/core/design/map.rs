//! Design-space maps: τ_max, σ_min, the damping of both modes and the exact common-delay
//! margin over a plane of two gains.
//!
//! **Classical** (Fig. 7 law, `K = [[k11, 0], [kcf·k11, k22]]`): any two of k22, kcf, k11 are
//! swept, the third and p fixed. The loop at the plant input is `L(jω) = K·G(jω)` with
//! `G = C_fb(sI − A)⁻¹B`, so `G(jω)` and `det G(jω)` are evaluated once per frequency (Hessenberg
//! solves, Laub 1981) and every grid point only forms `L = K·G` (2×2). With
//! `adj(I + L) = I + adj L`, `L·adj(I + L) = L + det(L)·I`, hence
//! `σ_min[I + L⁻¹] = 1/σ_max[L(I+L)⁻¹] = |1 + tr L + det L| / σ_max[L + det(L)·I]`, where
//! `det L = k11·k22·det G` comes from the precomputed `det G` (no cancellation between the
//! entries of `L`). σ_max of a 2×2 complex matrix is the largest eigenvalue of `MMᴴ`,
//! `(p + t)/2 + hypot((p − t)/2, |r|)` with `p, t` the squared row norms and `r` the row
//! inner product: no difference of nearly equal squares. Closed-loop poles: eigenvalues of
//! `A − BKC_fb` (balanced real Schur, [`crate::core::lti::linalg::eig`]).
//!
//! **Model following** (ρ × q_ltr): the LQR depends only on ρ and the Kalman filter only on
//! q, so each is solved once per grid column/row and reused; the closed-loop poles of the
//! observer-based loop are the state-feedback poles ∪ the observer poles (separation
//! principle). The loop is `L(jω) = K(jω)G(jω)` with the LTR compensator `K(s)`.
//!
//! **τ bound.** On one frequency set per map, derived from the model as the `report` sweep
//! derives its own ([`MapSpec::omega_for`]: the spec's range — default 0.01–100 rad/s at 512
//! points, i.e. 128 per decade — widened to a decade beyond every pole and zero, plus clusters
//! at lightly damped ones), the bound `2·asin(σ/2)/ω` (σ < 2) is sampled; its best grid local minima (those within 5 % of the
//! grid minimum, at most three) are refined by Brent's method in log ω
//! ([`crate::core::lti::robustness::brent_log`]; the GPU shaders use golden section, Kiefer 1953)
//! between the neighbouring grid points, as [`crate::core::lti::robustness`] does, and each
//! point's own lightly damped closed-loop poles that the shared set does not resolve are
//! sampled and refined ([`light_mode_minima`], f64 on the CPU for both paths), so τ_max matches
//! the `report` pipeline. σ_min is refined the same way. For the refinement the classical path
//! evaluates `G` from its modal (partial-fraction) form `G(s) = D + Σ R_k/(s − λ_k)` with
//! residues `R_k = N(λ_k)/d′(λ_k)`, and `det G = ψ_G/d` in product form; the same data feed
//! the GPU path ([`crate::gpu::map`]).
//!
//! **Exact common-delay margin** ([`delay_margin_2x2`]): on the same frequency set, the
//! eigenvalues of the 2×2 loop `L(jω)` in closed form; the margin is the smallest
//! `τ = ((arg λ − π) mod 2π)/ω` over the frequencies where an eigenvalue crosses |λ| = 1, the
//! sign changes (and near misses) of `h(ω) = Π(|λᵢ|² − 1)` bisected in ln ω — the method and
//! the code of [`crate::core::lti::margins`] ([`crate::core::lti::margins::common_delay_of`]).
//! Classical: `L = K·G` from the `G(jω)` table and [`ClassicalMapData::eval`]; model
//! following: `L = K(jω)·G(jω)` with the LTR compensator, evaluated as for σ. It is about
//! half of a classical point's CPU time (dev profile, 597 frequencies: 0.13 of 0.29 ms), so
//! [`MapSpec::delay_margin`] can turn it off. The GPU shaders (f32) do not compute it: the
//! classical GPU map gets it in `f64` on the CPU in its touch-up pass when the spec asks (it
//! needs only the precomputed `G(jω)` table); the model-following GPU map leaves it out
//! ([`DesignMap::has_delay_margin`] false), since it would need a CPU sweep of the compensator
//! per point. The CPU path, the app's, has it.
//!
//! The CPU path runs in `f64` on all cores with rayon natively, serially on wasm32.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use nalgebra::DMatrix;

use super::classical::{hurwitz, ClassicalGains};
use super::model::Model;
use super::model_following::MfProblem;
use super::plant::{modes, PlantAnalysis};
use crate::core::design::inputs::DesignInputs;
use crate::core::error::CoreError;
use crate::core::lti::freq::{adaptive_grid, log_grid};
use crate::core::lti::linalg::{eig, CMatrix, C64};
use crate::core::lti::margins::{common_delay_of, eigenvalues_2x2};
use crate::core::lti::poly::damping;
use crate::core::lti::riccati::kalman;
pub use crate::core::lti::robustness::tau_bound;
use crate::core::lti::robustness::{brent_log, search_range};
use crate::core::lti::robustness::{refined_min, sigma_min_2x2};
use crate::core::lti::statespace::{FreqEvaluator, StateSpace};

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
        /// What is wrong (e.g. `--x`).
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

fn invalid(what: &str, reason: impl Into<String>) -> MapError {
    MapError::InvalidSpec {
        what: what.to_string(),
        reason: reason.into(),
    }
}

/// A gain that can be swept.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum MapGain {
    /// q′ → δC gain k22 (classical).
    K22,
    /// Elevator-to-canard crossfeed kcf (classical).
    Kcf,
    /// q → δE gain k11 (classical).
    K11,
    /// LQR control weight ρ (model following, log spaced).
    Rho,
    /// LTR recovery gain q (model following, log spaced).
    LtrQ,
}

impl MapGain {
    /// All gains.
    pub const ALL: [MapGain; 5] = [
        MapGain::K22,
        MapGain::Kcf,
        MapGain::K11,
        MapGain::Rho,
        MapGain::LtrQ,
    ];

    /// The name used on the command line and as the CSV column (`k22`, …, `ltr_q`).
    pub fn name(self) -> &'static str {
        match self {
            MapGain::K22 => "k22",
            MapGain::Kcf => "kcf",
            MapGain::K11 => "k11",
            MapGain::Rho => "rho",
            MapGain::LtrQ => "ltr_q",
        }
    }

    /// Unit for axis labels.
    pub fn unit(self) -> &'static str {
        match self {
            MapGain::K22 | MapGain::K11 => "rad/(rad/s)",
            MapGain::Kcf => "rad/rad",
            MapGain::Rho | MapGain::LtrQ => "–",
        }
    }

    /// Whether the axis is log spaced (ρ and q_ltr).
    pub fn is_log(self) -> bool {
        matches!(self, MapGain::Rho | MapGain::LtrQ)
    }

    /// Whether the gain belongs to the classical design.
    pub fn is_classical(self) -> bool {
        matches!(self, MapGain::K22 | MapGain::Kcf | MapGain::K11)
    }

    /// Parses a name (`k22`, `kcf`, `k11`, `rho`, `ltr_q` / `ltr-q` / `q`).
    pub fn parse(s: &str) -> Option<MapGain> {
        match s.trim().to_ascii_lowercase().as_str() {
            "k22" => Some(MapGain::K22),
            "kcf" => Some(MapGain::Kcf),
            "k11" => Some(MapGain::K11),
            "rho" | "ρ" => Some(MapGain::Rho),
            "ltr_q" | "ltr-q" | "q" | "q_ltr" => Some(MapGain::LtrQ),
            _ => None,
        }
    }
}

/// One axis of the map: `count` values from `from` to `to`, both ends included (linear, or
/// logarithmic for ρ and q_ltr).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MapAxis {
    /// The swept gain.
    pub gain: MapGain,
    /// First value.
    pub from: f64,
    /// Last value.
    pub to: f64,
    /// Number of values (≥ 2, or 1 when `from == to`).
    pub count: usize,
}

impl MapAxis {
    /// Parses `NAME:FROM:TO:COUNT` (e.g. `k22:0:0.2:256`).
    pub fn parse(spec: &str) -> Result<MapAxis, MapError> {
        let parts: Vec<&str> = spec.split(':').collect();
        if parts.len() != 4 {
            return Err(invalid(
                spec,
                "an axis is NAME:FROM:TO:COUNT, e.g. k22:0:0.2:256",
            ));
        }
        let gain = MapGain::parse(parts[0]).ok_or_else(|| {
            invalid(
                spec,
                format!(
                    "unknown gain `{}` (one of k22, kcf, k11, rho, ltr_q)",
                    parts[0]
                ),
            )
        })?;
        let num = |s: &str, what: &str| -> Result<f64, MapError> {
            s.trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| invalid(spec, format!("{what} `{s}` is not a finite number")))
        };
        let from = num(parts[1], "FROM")?;
        let to = num(parts[2], "TO")?;
        let count: usize = parts[3]
            .trim()
            .parse()
            .map_err(|_| invalid(spec, format!("COUNT `{}` is not a whole number", parts[3])))?;
        let axis = MapAxis {
            gain,
            from,
            to,
            count,
        };
        axis.validate()?;
        Ok(axis)
    }

    /// Checks the axis.
    pub fn validate(&self) -> Result<(), MapError> {
        let what = self.gain.name();
        if !(self.from.is_finite() && self.to.is_finite()) {
            return Err(invalid(what, "the axis ends must be finite"));
        }
        if self.count == 0 || self.count > 4096 {
            return Err(invalid(what, "COUNT must be between 1 and 4096"));
        }
        if self.count == 1 && self.from != self.to {
            return Err(invalid(what, "COUNT 1 needs FROM == TO"));
        }
        if self.count > 1 && self.from == self.to {
            return Err(invalid(what, "FROM and TO must differ"));
        }
        if self.gain.is_log() && !(self.from > 0.0 && self.to > 0.0) {
            return Err(invalid(
                what,
                "ρ and q_ltr are log spaced: both ends must be positive",
            ));
        }
        Ok(())
    }

    /// The axis values.
    pub fn values(&self) -> Vec<f64> {
        if self.count <= 1 {
            return vec![self.from];
        }
        let n = (self.count - 1) as f64;
        (0..self.count)
            .map(|k| {
                let t = k as f64 / n;
                if self.gain.is_log() {
                    let (a, b) = (self.from.ln(), self.to.ln());
                    (a + (b - a) * t).exp()
                } else {
                    self.from + (self.to - self.from) * t
                }
            })
            .collect()
    }
}

/// Which design a map sweeps.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MapDesign {
    /// The classical design (two of k22, kcf, k11).
    Classical,
    /// The model-following design with LTR (ρ × q_ltr).
    ModelFollowing,
}

/// A complete map request.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MapSpec {
    /// The design.
    pub design: MapDesign,
    /// Horizontal axis.
    pub x: MapAxis,
    /// Vertical axis.
    pub y: MapAxis,
    /// The fixed gains (classical: the one not swept and p; model following: everything but
    /// ρ and q_ltr).
    pub fixed_classical: ClassicalGains,
    /// Fixed model-following parameters.
    pub fixed_mf: super::model_following::MfParams,
    /// Number of log-spaced frequencies.
    pub n_freq: usize,
    /// Frequency range (rad/s).
    pub omega_range_rad_s: (f64, f64),
    /// Compute the exact common-delay margin per point (default true). The CPU paths and the
    /// classical GPU path (in its f64 touch-up) honour it; the model-following GPU path never
    /// computes it. Off, the map costs about half as much CPU time per point.
    pub delay_margin: bool,
}

impl MapSpec {
    /// A spec with the paper's fixed gains and the default frequency grid.
    pub fn new(design: MapDesign, x: MapAxis, y: MapAxis) -> MapSpec {
        MapSpec {
            design,
            x,
            y,
            fixed_classical: ClassicalGains::PAPER,
            fixed_mf: Default::default(),
            n_freq: DEFAULT_N_FREQ,
            omega_range_rad_s: (0.01, 100.0),
            delay_margin: true,
        }
    }

    /// Checks the axes against the design and the frequency grid.
    pub fn validate(&self) -> Result<(), MapError> {
        self.x.validate()?;
        self.y.validate()?;
        if self.x.gain == self.y.gain {
            return Err(invalid(
                "axes",
                format!("the x and y axes both sweep {}", self.x.gain.name()),
            ));
        }
        // The fixed design inputs: the one check of the core.
        DesignInputs {
            classical: self.fixed_classical,
            mf: self.fixed_mf,
            ..Default::default()
        }
        .validate()
        .map_err(|e| {
            invalid(
                e.field.name(),
                format!("the fixed value {}: {}", e.value, e.reason),
            )
        })?;
        match self.design {
            MapDesign::Classical => {
                for a in [&self.x, &self.y] {
                    if !a.gain.is_classical() {
                        return Err(invalid(
                            a.gain.name(),
                            "the classical map sweeps two of k22, kcf, k11",
                        ));
                    }
                }
            }
            MapDesign::ModelFollowing => {
                for a in [&self.x, &self.y] {
                    if a.gain.is_classical() {
                        return Err(invalid(
                            a.gain.name(),
                            "the model-following map sweeps rho × ltr_q",
                        ));
                    }
                }
            }
        }
        if !(2..=65536).contains(&self.n_freq) {
            return Err(invalid("frequencies", "between 2 and 65536 points"));
        }
        let (w0, w1) = self.omega_range_rad_s;
        if !(w0 > 0.0 && w1 > w0 && w1.is_finite()) {
            return Err(invalid(
                "frequency range",
                "need 0 < omega_min < omega_max < ∞",
            ));
        }
        Ok(())
    }

    /// Number of grid points.
    pub fn n_points(&self) -> usize {
        self.x.count * self.y.count
    }

    /// The classical gains at axis values `(x, y)`.
    pub fn classical_gains_at(&self, x: f64, y: f64) -> ClassicalGains {
        let mut g = self.fixed_classical;
        for (gain, v) in [(self.x.gain, x), (self.y.gain, y)] {
            match gain {
                MapGain::K22 => g.k22 = v,
                MapGain::Kcf => g.kcf = v,
                MapGain::K11 => g.k11 = v,
                MapGain::Rho | MapGain::LtrQ => {}
            }
        }
        g
    }

    /// The frequency set of a map whose loops have the poles and zeros `roots`: the spec's
    /// range widened by [`search_range`] (a decade beyond the slowest and fastest root), at
    /// the spec's density (`n_freq` points over its own range, per decade, at least
    /// [`crate::core::lti::robustness::MIN_POINTS_PER_DECADE`]), with 25 points across every
    /// lightly damped root ([`adaptive_grid`]); the same derivation as the `report` sweep.
    pub fn omega_for(&self, roots: &[C64]) -> Vec<f64> {
        let (w0, w1) = self.omega_range_rad_s;
        let per_decade = (self.n_freq as f64 / (w1 / w0).log10().max(1e-3))
            .max(crate::core::lti::robustness::MIN_POINTS_PER_DECADE);
        let (lo, hi) = search_range(self.omega_range_rad_s, roots);
        let n = ((hi / lo).log10() * per_decade).ceil().max(2.0) as usize + 1;
        adaptive_grid(lo, hi, n, roots)
    }

    /// The fixed logarithmic grid of `n_freq` points over `omega_range_rad_s` (the maps use
    /// [`MapSpec::omega_for`]).
    pub fn omega(&self) -> Vec<f64> {
        log_grid(
            self.omega_range_rad_s.0,
            self.omega_range_rad_s.1,
            self.n_freq,
        )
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

    /// The CSV header.
    pub fn csv_header(&self) -> String {
        format!(
            "{},{},tau_max_s,sigma_min,sigma_min_freq_rad_s,stable,zeta_sp,wn_sp,zeta_f1,wn_f1,\
             delay_margin_s,delay_margin_freq_rad_s",
            self.spec.x.gain.name(),
            self.spec.y.gain.name()
        )
    }

    /// The whole map as CSV (header + one row per point, y outer). `tau_max_s` and
    /// `delay_margin_s` are empty when unbounded or unstable; `delay_margin_s` is `n/a` when
    /// the map did not compute it.
    pub fn to_csv(&self) -> String {
        let f = |v: f64| {
            if v.is_nan() {
                String::new()
            } else {
                format!("{v:.9e}")
            }
        };
        let mut out = self.csv_header();
        out.push('\n');
        for (iy, &y) in self.y_values.iter().enumerate() {
            for (ix, &x) in self.x_values.iter().enumerate() {
                let p = &self.points[iy * self.x_values.len() + ix];
                out.push_str(&format!(
                    "{x:.9e},{y:.9e},{},{},{},{},{},{},{},{},{},{}\n",
                    p.tau_max_s.map(|t| format!("{t:.9e}")).unwrap_or_default(),
                    if p.sigma_min.is_finite() {
                        format!("{:.9e}", p.sigma_min)
                    } else {
                        "inf".into()
                    },
                    f(p.sigma_min_freq_rad_s),
                    p.stable,
                    f(p.zeta_sp),
                    f(p.wn_sp),
                    f(p.zeta_f1),
                    f(p.wn_f1),
                    if self.has_delay_margin {
                        p.delay_margin_s
                            .map(|t| format!("{t:.9e}"))
                            .unwrap_or_default()
                    } else {
                        "n/a".into()
                    },
                    if self.has_delay_margin {
                        f(p.delay_margin_freq_rad_s)
                    } else {
                        "n/a".into()
                    },
                ));
            }
        }
        out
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
    fn add(&self, n: usize) {
        self.done.fetch_add(n, Ordering::Relaxed);
    }
    fn cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }
}

// ---------------------------------------------------------------------------
// Loop numerics shared by both designs (and mirrored by the shaders)
// ---------------------------------------------------------------------------

/// Indices of the best grid local minima of `vals` (finite, within [`REFINE_WITHIN`] of the
/// smallest, at most [`MAX_REFINE`], best first).
pub fn best_local_minima(vals: &[f64]) -> Vec<usize> {
    let n = vals.len();
    let mut cand: Vec<usize> = (0..n)
        .filter(|&k| {
            let v = vals[k];
            let left = if k > 0 { vals[k - 1] } else { f64::INFINITY };
            let right = if k + 1 < n {
                vals[k + 1]
            } else {
                f64::INFINITY
            };
            v.is_finite() && v <= left && v <= right
        })
        .collect();
    cand.sort_by(|&i, &j| vals[i].total_cmp(&vals[j]));
    if let Some(&best) = cand.first() {
        let lim = vals[best] * REFINE_WITHIN;
        cand.retain(|&k| vals[k] <= lim);
    }
    cand.truncate(MAX_REFINE);
    cand
}

/// Refined minimum `(ω, value)` of `f` sampled as `vals` on `omega` (NaN/∞ when none): only
/// the [`best_local_minima`] are refined, by [`refined_min`] on the samples with all other
/// entries masked to +∞ (the shaders refine the same candidates).
fn refine(omega: &[f64], vals: &[f64], f: impl Fn(f64) -> f64) -> (f64, f64) {
    let mut masked = vec![f64::INFINITY; vals.len()];
    for k in best_local_minima(vals) {
        masked[k] = vals[k];
    }
    refined_min(omega, &masked, f)
}

/// The per-point summary from sampled σ and an evaluator of σ at any frequency.
fn summarise(
    omega: &[f64],
    sigma: &[f64],
    sig_at: impl Fn(f64) -> f64,
    poles: &[C64],
    stable: bool,
) -> MapPoint {
    let taus: Vec<f64> = omega
        .iter()
        .zip(sigma)
        .map(|(&w, &s)| tau_bound(s, w))
        .collect();
    let (w_t, t) = refine(omega, &taus, |w| tau_bound(sig_at(w), w));
    let (w_s, s) = refine(omega, sigma, &sig_at);
    let (tau, sig) = light_mode_minima(omega, poles, (w_t, t), (w_s, s), &sig_at);
    finish_point(tau, sig, poles, stable)
}

/// The refined minima `tau` = (ω, τ bound) and `sigma` = (ω, σ) improved at the point's own
/// lightly damped closed-loop poles (ζ < 0.5) that the shared frequency set does not resolve
/// (its spacing there wider than ζωn/2): 25 samples over ωn·(1 ± 3ζ), then Brent's method
/// around the best of them. A closed-loop dip is ≈ 2ζωn wide and moves with the gains, so no
/// fixed set catches every one (issue 11, finding 2); shared by the CPU and GPU paths.
pub fn light_mode_minima(
    omega: &[f64],
    poles: &[C64],
    tau: (f64, f64),
    sigma: (f64, f64),
    sig_at: &impl Fn(f64) -> f64,
) -> ((f64, f64), (f64, f64)) {
    let (mut tau, mut sigma) = (tau, sigma);
    let (Some(&w_lo), Some(&w_hi)) = (omega.first(), omega.last()) else {
        return (tau, sigma);
    };
    for p in poles.iter().filter(|p| p.im > 0.0) {
        let (zeta, wn) = damping(*p);
        if !(zeta > 0.0 && zeta < 0.5 && wn > w_lo && wn < w_hi) {
            continue;
        }
        let k = omega.partition_point(|&w| w < wn);
        let spacing = omega[k.min(omega.len() - 1)] - omega[k.saturating_sub(1)];
        if spacing <= 0.5 * zeta * wn {
            continue;
        }
        let pts: Vec<f64> = (-12..=12)
            .map(|i| wn * (1.0 + f64::from(i) * zeta / 4.0))
            .filter(|w| *w > 0.0)
            .collect();
        let vals: Vec<f64> = pts.iter().map(|&w| sig_at(w)).collect();
        let taus: Vec<f64> = pts
            .iter()
            .zip(&vals)
            .map(|(&w, &v)| tau_bound(v, w))
            .collect();
        for (obj, best) in [(0, &mut sigma), (1, &mut tau)] {
            let v = if obj == 0 { &vals } else { &taus };
            let Some((i, &vi)) = v.iter().enumerate().min_by(|a, b| a.1.total_cmp(b.1)) else {
                continue;
            };
            if !vi.is_finite() {
                continue;
            }
            let (lo, hi) = (pts[i.saturating_sub(1)], pts[(i + 1).min(pts.len() - 1)]);
            let cand = if hi > lo {
                if obj == 0 {
                    brent_log(sig_at, lo, pts[i], vi, hi)
                } else {
                    brent_log(&|w| tau_bound(sig_at(w), w), lo, pts[i], vi, hi)
                }
            } else {
                (pts[i], vi)
            };
            if cand.1 < best.1 {
                *best = cand;
            }
        }
    }
    (tau, sigma)
}

/// A map point from the refined `(ω, τ bound)` and `(ω, σ)` minima (value +∞ when there is
/// none), the poles whose modes are reported and the nominal stability (shared by the CPU
/// and GPU paths).
pub fn finish_point(tau: (f64, f64), sigma: (f64, f64), poles: &[C64], stable: bool) -> MapPoint {
    let ((w_t, t), (w_s, s)) = (tau, sigma);
    let (w_s, s) = if s.is_finite() {
        (w_s, s)
    } else {
        (f64::NAN, f64::INFINITY)
    };
    let (tau, tau_w) = if stable && t.is_finite() {
        (Some(t), w_t)
    } else {
        (None, f64::NAN)
    };
    let m = modes(poles);
    let (zeta_sp, wn_sp) = m.first().map_or((f64::NAN, f64::NAN), |m| (m.zeta, m.wn));
    let (zeta_f1, wn_f1) = m.get(1).map_or((f64::NAN, f64::NAN), |m| (m.zeta, m.wn));
    MapPoint {
        tau_max_s: tau,
        tau_freq_rad_s: tau_w,
        sigma_min: s,
        sigma_min_freq_rad_s: w_s,
        stable,
        zeta_sp,
        wn_sp,
        zeta_f1,
        wn_f1,
        delay_margin_s: None,
        delay_margin_freq_rad_s: f64::NAN,
    }
}

/// The exact common-delay margin of a 2×2 loop `L` (closed by `det(I + L) ≠ 0`) sampled as
/// `l_grid` on `omega` (ascending) and evaluated anywhere by `l_at`, with feedthrough
/// `L(j∞) = d_inf`: `(τ, ω)` with `τ = ((arg λ − π) mod 2π)/ω` at the frequencies where an
/// eigenvalue λ of `L(jω)` (closed form, [`eigenvalues_2x2`]) crosses |λ| = 1, found as the
/// sign changes and near misses of `Π(|λᵢ|² − 1)` bisected in ln ω
/// ([`crate::core::lti::margins::common_delay_of`], the method of `report`'s
/// `delay_margin_s`); `(None, NaN)` when no eigenvalue crosses.
pub fn delay_margin_2x2(
    omega: &[f64],
    l_grid: &[[C64; 4]],
    l_at: impl Fn(f64) -> Option<[C64; 4]>,
    d_inf: [C64; 4],
) -> (Option<f64>, f64) {
    let finite = |l: [C64; 4]| l.iter().all(|z| z.re.is_finite() && z.im.is_finite());
    let eig = |l: Option<[C64; 4]>| l.filter(|l| finite(*l)).map(eigenvalues_2x2);
    let radius = eigenvalues_2x2(d_inf)
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max);
    let dm = common_delay_of(
        omega,
        |k| eig(l_grid.get(k).copied()),
        |w| eig(l_at(w)),
        radius,
    );
    match (dm.tau_s, dm.freq_rad_s) {
        (Some(t), Some(w)) => (Some(t), w),
        _ => (None, f64::NAN),
    }
}

// ---------------------------------------------------------------------------
// Classical
// ---------------------------------------------------------------------------

/// Modal (partial-fraction) form of the 2×2 feedback plant:
/// `G(s) = D + Σ_k R_k/(s − λ_k)` and `det G(s) = g_ψ·Π(s − z_i)/Π(s − λ_k)`.
#[derive(Clone, Debug, PartialEq)]
pub struct ModalForm {
    /// Poles λ_k (eigenvalues of A).
    pub poles: Vec<C64>,
    /// Residues R_k (row-major 2×2: measurement × input).
    pub residues: Vec<[C64; 4]>,
    /// Feedthrough D (row-major).
    pub d: [f64; 4],
    /// Gain of ψ_G.
    pub psi_gain: f64,
    /// Zeros of ψ_G (transmission zeros of G).
    pub psi_zeros: Vec<C64>,
}

impl ModalForm {
    /// `(G(jω), det G(jω))`.
    pub fn eval(&self, omega: f64) -> ([C64; 4], C64) {
        let s = C64::new(0.0, omega);
        let mut g = self.d.map(|v| C64::new(v, 0.0));
        let mut den = C64::new(1.0, 0.0);
        for (p, r) in self.poles.iter().zip(&self.residues) {
            let inv = (s - p).inv();
            for (gi, ri) in g.iter_mut().zip(r) {
                *gi += ri * inv;
            }
            den *= s - p;
        }
        let mut num = C64::new(self.psi_gain, 0.0);
        for z in &self.psi_zeros {
            num *= s - z;
        }
        (g, num / den)
    }
}

/// Everything a classical map needs from the plant, computed once in `f64` (shared with the
/// GPU path, which uploads it in `f32`).
#[derive(Clone, Debug)]
pub struct ClassicalMapData {
    /// Frequency grid (rad/s).
    pub omega: Vec<f64>,
    /// G(jω_k), row-major (measurement × input).
    pub g: Vec<[C64; 4]>,
    /// det G(jω_k).
    pub det_g: Vec<C64>,
    /// Modal form for evaluation between grid points (`None` when the poles are repeated or
    /// the reconstruction is inaccurate; the CPU then uses Hessenberg solves).
    pub modal: Option<ModalForm>,
    /// Ascending coefficients of d, n11, n12, n22 and ψ_G (each of length n + 1): the
    /// closed-loop characteristic polynomial is
    /// `d + k11·n11 + kcf·k11·n12 + k22·n22 + k11·k22·ψ_G`.
    pub char_basis: [Vec<f64>; 5],
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    c: DMatrix<f64>,
    /// D_fb (the closed loop is A − B(I + K·D_fb)⁻¹K·C_fb).
    d: DMatrix<f64>,
    hess: FreqEvaluator,
    /// [`MapSpec::delay_margin`].
    with_delay: bool,
}

fn to4(m: &CMatrix) -> [C64; 4] {
    [m[(0, 0)], m[(0, 1)], m[(1, 0)], m[(1, 1)]]
}

fn det4(m: &[C64; 4]) -> C64 {
    m[0] * m[3] - m[1] * m[2]
}

impl ClassicalMapData {
    /// Precomputes the plant data for `spec` (which must be a classical spec).
    pub fn new(plant: &PlantAnalysis, spec: &MapSpec) -> Result<Self, MapError> {
        spec.validate()?;
        let gsys = &plant.g;
        if gsys.n_inputs() != 2 || gsys.n_outputs() != 2 || plant.n.len() != 2 {
            return Err(invalid(
                "model",
                "the classical map needs 2 inputs and 2 feedback measurements",
            ));
        }
        let fixed_k = spec.fixed_classical.k_matrix();
        let mut roots: Vec<C64> = plant.sweep_features(&[]);
        roots.extend(eig(&(&gsys.a - &gsys.b * &fixed_k * &gsys.c)).unwrap_or_default());
        let omega = spec.omega_for(&roots);
        let hess = FreqEvaluator::new(gsys);
        let mut g = Vec::with_capacity(omega.len());
        let mut det_g = Vec::with_capacity(omega.len());
        for &w in &omega {
            let m = to4(&hess.eval(C64::new(0.0, w))?);
            det_g.push(det4(&m));
            g.push(m);
        }
        let nx = gsys.n_states();
        let pad = |c: &[f64]| {
            let mut v = c.to_vec();
            v.resize(nx + 1, 0.0);
            v
        };
        let psi = plant.psi_g.numerator();
        let char_basis = [
            pad(&plant.d.coeffs),
            pad(&plant.n[0][0].coeffs),
            pad(&plant.n[0][1].coeffs),
            pad(&plant.n[1][1].coeffs),
            pad(&psi.coeffs),
        ];
        let modal = modal_form(plant, &omega, &g, &det_g);
        Ok(ClassicalMapData {
            omega,
            g,
            det_g,
            modal,
            char_basis,
            a: gsys.a.clone(),
            b: gsys.b.clone(),
            c: gsys.c.clone(),
            d: gsys.d.clone(),
            hess,
            with_delay: spec.delay_margin,
        })
    }

    /// `(G(jω), det G(jω))` at any frequency.
    pub fn eval(&self, omega: f64) -> ([C64; 4], C64) {
        match &self.modal {
            Some(m) => m.eval(omega),
            None => match self.hess.eval(C64::new(0.0, omega)) {
                Ok(m) => {
                    let m = to4(&m);
                    (m, det4(&m))
                }
                Err(_) => ([C64::new(f64::NAN, 0.0); 4], C64::new(f64::NAN, 0.0)),
            },
        }
    }

    /// Whether the feedback plant has a feedthrough D_fb ≠ 0 (the GPU shader's characteristic
    /// polynomial omits it).
    pub fn has_feedthrough(&self) -> bool {
        self.d.iter().any(|v| *v != 0.0)
    }

    /// Closed-loop poles at `gains`: eigenvalues of `A − B(I + K·D_fb)⁻¹K·C_fb`.
    pub fn closed_loop_poles(&self, gains: &ClassicalGains) -> Result<Vec<C64>, MapError> {
        let k = gains.k_matrix();
        let kc = if self.has_feedthrough() {
            let e = DMatrix::<f64>::identity(2, 2) + &k * &self.d;
            let einv = e.try_inverse().ok_or_else(|| {
                invalid(
                    "gains",
                    "I + K·D_fb is singular at these gains: the loop is not well posed",
                )
            })?;
            einv * &k * &self.c
        } else {
            &k * &self.c
        };
        Ok(eig(&(&self.a - &self.b * kc))?)
    }

    /// σ_min[I + L⁻¹] at one frequency for `gains` (+∞ where it cannot be evaluated).
    pub fn sigma_at(&self, gains: &ClassicalGains, w: f64) -> f64 {
        let (g, dg) = self.eval(w);
        let s = classical_sigma(gains, &g, dg);
        if s.is_nan() {
            f64::INFINITY
        } else {
            s
        }
    }

    /// `mp` (e.g. from the GPU) improved at the point's unresolved light closed-loop modes
    /// ([`light_mode_minima`], in `f64`).
    /// The GPU path has no delay margin: it is added here, in `f64`
    /// ([`ClassicalMapData::delay_margin`]), when the spec asks for it.
    pub fn touch_up(&self, gains: &ClassicalGains, mp: MapPoint) -> Result<MapPoint, MapError> {
        let poles = self.closed_loop_poles(gains)?;
        let mut out = touch_up_point(&self.omega, &poles, mp, |w| self.sigma_at(gains, w));
        if self.with_delay {
            (out.delay_margin_s, out.delay_margin_freq_rad_s) = self.delay_margin(gains, mp.stable);
        }
        Ok(out)
    }

    /// The exact common-delay margin `(τ s, ω rad/s)` of the loop at `gains`
    /// ([`delay_margin_2x2`] on the map's frequencies); `(None, NaN)` for an unstable point.
    pub fn delay_margin(&self, gains: &ClassicalGains, stable: bool) -> (Option<f64>, f64) {
        if !stable {
            return (None, f64::NAN);
        }
        let l: Vec<[C64; 4]> = self
            .g
            .iter()
            .map(|g| classical_loop_2x2(gains, g))
            .collect();
        let k = gains.k_matrix();
        let kd = &k * &self.d;
        let d_inf = [kd[(0, 0)], kd[(0, 1)], kd[(1, 0)], kd[(1, 1)]].map(|v| C64::new(v, 0.0));
        delay_margin_2x2(
            &self.omega,
            &l,
            |w| Some(classical_loop_2x2(gains, &self.eval(w).0)),
            d_inf,
        )
    }

    /// The map point at `gains`.
    pub fn point(&self, gains: &ClassicalGains) -> Result<MapPoint, MapError> {
        let poles = self.closed_loop_poles(gains)?;
        let stable = hurwitz(&poles);
        let sigma: Vec<f64> = self
            .g
            .iter()
            .zip(&self.det_g)
            .map(|(g, &dg)| classical_sigma(gains, g, dg))
            .collect();
        let sig_at = |w: f64| self.sigma_at(gains, w);
        let mut p = summarise(&self.omega, &sigma, sig_at, &poles, stable);
        if self.with_delay {
            (p.delay_margin_s, p.delay_margin_freq_rad_s) = self.delay_margin(gains, stable);
        }
        Ok(p)
    }
}

/// The classical loop `L = K·G` (row-major) from `G(jω)`, `K = [[k11, 0], [kcf·k11, k22]]`.
fn classical_loop_2x2(gains: &ClassicalGains, g: &[C64; 4]) -> [C64; 4] {
    let (k11, kc, k22) = (gains.k11, gains.kcf * gains.k11, gains.k22);
    [
        k11 * g[0],
        k11 * g[1],
        kc * g[0] + k22 * g[2],
        kc * g[1] + k22 * g[3],
    ]
}

/// σ_min[I + L⁻¹] of the classical loop `L = K·G` from `G(jω)` and `det G(jω)`.
fn classical_sigma(gains: &ClassicalGains, g: &[C64; 4], dg: C64) -> f64 {
    sigma_min_2x2(classical_loop_2x2(gains, g), dg * gains.k11 * gains.k22)
}

/// `mp` with its minima improved by [`light_mode_minima`] at `poles` (τ only for a stable
/// point).
pub fn touch_up_point(
    omega: &[f64],
    poles: &[C64],
    mp: MapPoint,
    sig_at: impl Fn(f64) -> f64,
) -> MapPoint {
    let tau = (mp.tau_freq_rad_s, mp.tau_max_s.unwrap_or(f64::INFINITY));
    let sig = (mp.sigma_min_freq_rad_s, mp.sigma_min);
    let (tau, sig) = light_mode_minima(omega, poles, tau, sig, &sig_at);
    let mut out = mp;
    if sig.1 < mp.sigma_min {
        out.sigma_min = sig.1;
        out.sigma_min_freq_rad_s = sig.0;
    }
    if mp.stable && tau.1.is_finite() && mp.tau_max_s.is_none_or(|t| tau.1 < t) {
        out.tau_max_s = Some(tau.1);
        out.tau_freq_rad_s = tau.0;
    }
    out
}

/// The modal form of the feedback plant, checked against the Hessenberg evaluation.
fn modal_form(
    plant: &PlantAnalysis,
    omega: &[f64],
    g: &[[C64; 4]],
    det_g: &[C64],
) -> Option<ModalForm> {
    let poles = plant.poles.clone();
    let n = poles.len();
    let scale = poles.iter().fold(1.0f64, |m, p| m.max(p.norm()));
    let mut residues = Vec::with_capacity(n);
    for (k, &p) in poles.iter().enumerate() {
        let mut dprime = C64::new(1.0, 0.0);
        for (j, &q) in poles.iter().enumerate() {
            if j != k {
                if (p - q).norm() < 1e-6 * scale {
                    return None;
                }
                dprime *= p - q;
            }
        }
        let r = [
            plant.n[0][0].eval(p) / dprime,
            plant.n[0][1].eval(p) / dprime,
            plant.n[1][0].eval(p) / dprime,
            plant.n[1][1].eval(p) / dprime,
        ];
        residues.push(r);
    }
    let dm = &plant.g.d;
    let form = ModalForm {
        poles,
        residues,
        d: [dm[(0, 0)], dm[(0, 1)], dm[(1, 0)], dm[(1, 1)]],
        psi_gain: plant.psi_g.gain,
        psi_zeros: plant.psi_g.zeros.clone(),
    };
    // Check the reconstruction at every 16th grid frequency.
    for k in (0..omega.len()).step_by(16) {
        let (gm, dm) = form.eval(omega[k]);
        let gmax = g[k].iter().fold(0.0f64, |m, z| m.max(z.norm()));
        for (a, b) in gm.iter().zip(&g[k]) {
            let err = (a - b).norm();
            if err.is_nan() || err > 1e-7 * gmax.max(1e-300) {
                return None;
            }
        }
        let dref = g[k][0].norm() * g[k][3].norm() + g[k][1].norm() * g[k][2].norm();
        let err = (dm - det_g[k]).norm();
        if err.is_nan() || err > 1e-7 * dref.max(1e-300) {
            return None;
        }
    }
    Some(form)
}

// ---------------------------------------------------------------------------
// Sweeps
// ---------------------------------------------------------------------------

/// Runs `f(iy)` for every row, in parallel natively, collecting rows in order.
fn rows<T: Send>(
    ny: usize,
    progress: Option<&MapProgress>,
    f: impl Fn(usize) -> Result<Vec<T>, MapError> + Sync + Send,
) -> Result<Vec<T>, MapError> {
    let run = |iy: usize| -> Result<Vec<T>, MapError> {
        if progress.is_some_and(|p| p.cancelled()) {
            return Err(MapError::Cancelled);
        }
        let r = f(iy)?;
        if let Some(p) = progress {
            p.add(r.len());
        }
        Ok(r)
    };
    #[cfg(not(target_arch = "wasm32"))]
    let out: Result<Vec<Vec<T>>, MapError> = {
        use rayon::prelude::*;
        (0..ny).into_par_iter().map(run).collect()
    };
    #[cfg(target_arch = "wasm32")]
    let out: Result<Vec<Vec<T>>, MapError> = (0..ny).map(run).collect();
    Ok(out?.into_iter().flatten().collect())
}

/// Runs the map on the CPU (`f64`, rayon over rows natively).
///
/// # Errors
/// [`MapError::InvalidSpec`] for a bad spec, [`MapError::Core`] when a Riccati equation or an
/// eigenvalue problem fails, [`MapError::Cancelled`] when `progress.cancel` is set.
pub fn sweep_cpu(
    model: &Model,
    spec: &MapSpec,
    progress: Option<&MapProgress>,
) -> Result<DesignMap, MapError> {
    spec.validate()?;
    let plant = PlantAnalysis::new(model)?;
    sweep_cpu_with_plant(&plant, model, spec, progress)
}

/// [`sweep_cpu`] with the plant analysis already done.
///
/// # Errors
/// As [`sweep_cpu`].
pub fn sweep_cpu_with_plant(
    plant: &PlantAnalysis,
    model: &Model,
    spec: &MapSpec,
    progress: Option<&MapProgress>,
) -> Result<DesignMap, MapError> {
    spec.validate()?;
    let xs = spec.x.values();
    let ys = spec.y.values();
    let points = match spec.design {
        MapDesign::Classical => {
            let data = ClassicalMapData::new(plant, spec)?;
            rows(ys.len(), progress, |iy| {
                xs.iter()
                    .map(|&x| data.point(&spec.classical_gains_at(x, ys[iy])))
                    .collect()
            })?
        }
        MapDesign::ModelFollowing => mf_points(plant, model, spec, progress)?,
    };
    Ok(DesignMap {
        spec: *spec,
        x_values: xs,
        y_values: ys,
        points,
        has_delay_margin: spec.delay_margin,
    })
}

/// Per-ρ data of a model-following map.
#[derive(Clone, Debug)]
pub struct MfRho {
    /// The swept ρ.
    pub rho: f64,
    /// State-feedback gain `K_x` (inputs × plant states; the LQR gain without its
    /// followed-model column).
    pub kx: DMatrix<f64>,
    /// `A − B·K_x`.
    pub a_bk: DMatrix<f64>,
    /// State-feedback poles (eigenvalues of `A_z − B_z·K`); their modes are reported.
    pub poles: Vec<C64>,
}

/// Per-q data of a model-following map.
#[derive(Clone, Debug)]
pub struct MfQ {
    /// The swept recovery gain q.
    pub q: f64,
    /// Kalman gain `L_q` (plant states × measurements), `W = I + q²BBᵀ`, `V = I`.
    pub l: DMatrix<f64>,
    /// `L_q·C_y`.
    pub lc: DMatrix<f64>,
    /// Observer poles (eigenvalues of `A − L_q·C_y`).
    pub poles: Vec<C64>,
}

/// Everything a model-following map needs, computed once in `f64`: the LQR per ρ, the
/// Kalman filter per q, the table of `G(jω_k)` and the modal form of `G` (shared with the GPU
/// path, which uploads it in `f32`).
#[derive(Clone, Debug)]
pub struct MfMapData {
    /// Frequency grid (rad/s).
    pub omega: Vec<f64>,
    /// G(jω_k), row-major (measurement × input).
    pub g: Vec<[C64; 4]>,
    /// Modal form of `G` for evaluation between grid points (`None` when the poles are
    /// repeated or the reconstruction is inaccurate).
    pub modal: Option<ModalForm>,
    /// One entry per ρ value.
    pub rho: Vec<MfRho>,
    /// One entry per q value.
    pub q: Vec<MfQ>,
    /// Whether ρ is the x axis (else q is).
    pub rho_is_x: bool,
    gev: FreqEvaluator,
    /// [`MapSpec::delay_margin`].
    with_delay: bool,
}

impl MfMapData {
    /// Solves the LQR for every ρ and the Kalman filter for every q of `spec` (which must be
    /// a model-following spec) and tabulates `G(jω)`.
    ///
    /// # Errors
    /// [`MapError::InvalidSpec`] for a bad spec or a model without two inputs and two
    /// measurements, [`MapError::Core`] when a Riccati equation or an eigenvalue problem fails.
    pub fn new(plant: &PlantAnalysis, model: &Model, spec: &MapSpec) -> Result<Self, MapError> {
        spec.validate()?;
        if spec.design != MapDesign::ModelFollowing {
            return Err(invalid("design", "MfMapData needs a model-following spec"));
        }
        let sys = &plant.sys;
        let cy = &plant.g.c;
        if plant.g.n_inputs() != 2 || plant.g.n_outputs() != 2 || plant.n.len() != 2 {
            return Err(invalid(
                "model",
                "the model-following map needs 2 inputs and 2 feedback measurements",
            ));
        }
        let h = model.followed_plant().c;
        let problem = MfProblem::new(plant, &h, &spec.fixed_mf)?;
        let nx = sys.n_states();
        let rho_is_x = spec.x.gain == MapGain::Rho;
        let (rhos, qs) = if rho_is_x {
            (spec.x.values(), spec.y.values())
        } else {
            (spec.y.values(), spec.x.values())
        };
        let rho = par_map(&rhos, |rho| {
            let sol = problem.solve(rho)?;
            let kx = sol.gain.columns(0, nx).into_owned();
            let poles = eig(&(&problem.az - &problem.bz * &sol.gain))?;
            Ok(MfRho {
                rho,
                a_bk: &sys.a - &sys.b * &kx,
                kx,
                poles,
            })
        })?;
        // The Kalman filter (W = I + q²BBᵀ, V = I) does not depend on K_x.
        let q = par_map(&qs, |q| {
            let w = DMatrix::identity(nx, nx) + &sys.b * sys.b.transpose() * (q * q);
            let v = DMatrix::identity(cy.nrows(), cy.nrows());
            let kf = kalman(&sys.a, cy, &w, &v).map_err(CoreError::from)?;
            Ok(MfQ {
                q,
                lc: &kf.gain * cy,
                l: kf.gain,
                poles: kf.observer_poles,
            })
        })?;
        // The range from every state-feedback and observer pole of the map, the clusters
        // from the plant's poles and zeros (closed-loop light modes: per point, see
        // [`light_mode_minima`]).
        let mut omega = spec.omega_for(&plant.sweep_features(&[]));
        let all: Vec<C64> = rho
            .iter()
            .flat_map(|r| r.poles.iter())
            .chain(q.iter().flat_map(|q| q.poles.iter()))
            .copied()
            .collect();
        let (lo, hi) = search_range(spec.omega_range_rad_s, &all);
        let (w_lo, w_hi) = (omega[0], omega[omega.len() - 1]);
        if lo < w_lo || hi > w_hi {
            let per_decade = (omega.len() as f64 / (w_hi / w_lo).log10()).max(20.0);
            let ext = |a: f64, b: f64| {
                let n = ((b / a).log10() * per_decade).ceil() as usize + 1;
                log_grid(a, b, n.max(2))
            };
            let mut w: Vec<f64> = Vec::new();
            if lo < w_lo {
                w.extend(ext(lo, w_lo).into_iter().filter(|&v| v < w_lo));
            }
            w.extend(omega.iter().copied());
            if hi > w_hi {
                w.extend(ext(w_hi, hi).into_iter().filter(|&v| v > w_hi));
            }
            omega = w;
        }
        let gev = FreqEvaluator::new(&plant.g);
        let mut g = Vec::with_capacity(omega.len());
        let mut det_g = Vec::with_capacity(omega.len());
        for &w in &omega {
            let m = to4(&gev.eval(C64::new(0.0, w))?);
            det_g.push(det4(&m));
            g.push(m);
        }
        let modal = modal_form(plant, &omega, &g, &det_g);
        Ok(MfMapData {
            omega,
            g,
            modal,
            rho,
            q,
            rho_is_x,
            gev,
            with_delay: spec.delay_margin,
        })
    }

    /// `(index into rho, index into q)` of grid point `(ix, iy)`.
    pub fn indices(&self, ix: usize, iy: usize) -> (usize, usize) {
        if self.rho_is_x {
            (ix, iy)
        } else {
            (iy, ix)
        }
    }

    /// Closed-loop stability (separation principle: state-feedback ∪ observer poles).
    pub fn stable(&self, ir: usize, iq: usize) -> bool {
        hurwitz(&self.rho[ir].poles) && hurwitz(&self.q[iq].poles)
    }

    /// `mp` (e.g. from the GPU) improved at the point's unresolved light closed-loop modes
    /// ([`light_mode_minima`], in `f64`).
    ///
    /// # Errors
    /// [`MapError::Core`] when the compensator cannot be formed.
    pub fn touch_up(&self, ir: usize, iq: usize, mp: MapPoint) -> Result<MapPoint, MapError> {
        let (r, q) = (&self.rho[ir], &self.q[iq]);
        let poles = &r.poles;
        if !poles.iter().any(|p| {
            let (z, _) = damping(*p);
            p.im > 0.0 && z < 0.5
        }) {
            return Ok(mp);
        }
        let comp = StateSpace::new(&r.a_bk - &q.lc, q.l.clone(), r.kx.clone(), None)?;
        let kev = FreqEvaluator::new(&comp);
        let sig_at = |w: f64| {
            let s = C64::new(0.0, w);
            match (kev.eval(s), self.gev.eval(s)) {
                (Ok(k), Ok(g)) => {
                    let l = to4(&(k * g));
                    sigma_min_2x2(l, det4(&l))
                }
                _ => f64::INFINITY,
            }
        };
        Ok(touch_up_point(&self.omega, poles, mp, sig_at))
    }

    /// The map point at `(ρ index, q index)` (CPU, `f64`).
    ///
    /// # Errors
    /// [`MapError::Core`] when the compensator cannot be evaluated on the grid.
    pub fn point(&self, ir: usize, iq: usize) -> Result<MapPoint, MapError> {
        let (r, q) = (&self.rho[ir], &self.q[iq]);
        let comp = StateSpace::new(&r.a_bk - &q.lc, q.l.clone(), r.kx.clone(), None)?;
        let kev = FreqEvaluator::new(&comp);
        let sig = |k: &CMatrix, g: &[C64; 4]| -> f64 {
            let gm = CMatrix::from_row_slice(2, 2, g);
            let l = to4(&(k * gm));
            sigma_min_2x2(l, det4(&l))
        };
        let mut sigma = Vec::with_capacity(self.omega.len());
        let mut loops = Vec::with_capacity(self.omega.len());
        for (w, g) in self.omega.iter().zip(&self.g) {
            let k = kev.eval(C64::new(0.0, *w))?;
            sigma.push(sig(&k, g));
            if self.with_delay {
                loops.push(to4(&(k * CMatrix::from_row_slice(2, 2, g))));
            }
        }
        let sig_at = |w: f64| {
            let s = C64::new(0.0, w);
            match (kev.eval(s), self.gev.eval(s)) {
                (Ok(k), Ok(g)) => sig(&k, &to4(&g)),
                _ => f64::INFINITY,
            }
        };
        let stable = self.stable(ir, iq);
        let mut p = summarise(&self.omega, &sigma, sig_at, &r.poles, stable);
        if stable && self.with_delay {
            // The compensator is strictly proper (no D), so L(j∞) = 0.
            let l_at = |w: f64| {
                let s = C64::new(0.0, w);
                match (kev.eval(s), self.gev.eval(s)) {
                    (Ok(k), Ok(g)) => Some(to4(&(k * g))),
                    _ => None,
                }
            };
            (p.delay_margin_s, p.delay_margin_freq_rad_s) =
                delay_margin_2x2(&self.omega, &loops, l_at, [C64::new(0.0, 0.0); 4]);
        }
        Ok(p)
    }
}

fn par_map<T: Send>(
    v: &[f64],
    f: impl Fn(f64) -> Result<T, MapError> + Sync + Send,
) -> Result<Vec<T>, MapError> {
    #[cfg(not(target_arch = "wasm32"))]
    {
        use rayon::prelude::*;
        v.par_iter().map(|&x| f(x)).collect()
    }
    #[cfg(target_arch = "wasm32")]
    {
        v.iter().map(|&x| f(x)).collect()
    }
}

fn mf_points(
    plant: &PlantAnalysis,
    model: &Model,
    spec: &MapSpec,
    progress: Option<&MapProgress>,
) -> Result<Vec<MapPoint>, MapError> {
    let data = MfMapData::new(plant, model, spec)?;
    rows(spec.y.count, progress, |iy| {
        (0..spec.x.count)
            .map(|ix| {
                let (ir, iq) = data.indices(ix, iy);
                data.point(ir, iq)
            })
            .collect()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axis_parsing() {
        let a = MapAxis::parse("k22:0:0.2:5").unwrap();
        assert_eq!(a.values(), vec![0.0, 0.05, 0.1, 0.15000000000000002, 0.2]);
        let r = MapAxis::parse("rho:0.001:10000:8").unwrap();
        let v = r.values();
        assert!((v[0] - 1e-3).abs() < 1e-15 && (v[7] - 1e4).abs() < 1e-9);
        for bad in [
            "k22:0:0.2",
            "x:0:1:3",
            "k22:a:1:3",
            "k22:0:1:0",
            "rho:0:1:3",
            "k22:1:1:3",
        ] {
            assert!(MapAxis::parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn paper_point_matches_the_reproduction() {
        let model = Model::elastic_transport();
        let plant = PlantAnalysis::new(&model).unwrap();
        let spec = MapSpec::new(
            MapDesign::Classical,
            MapAxis::parse("k22:0.05:0.05:1").unwrap(),
            MapAxis::parse("k11:-0.05:-0.05:1").unwrap(),
        );
        let data = ClassicalMapData::new(&plant, &spec).unwrap();
        assert!(data.modal.is_some());
        let p = data.point(&ClassicalGains::PAPER).unwrap();
        assert!((p.tau_max_s.unwrap() - 0.27143).abs() < 1e-4, "{p:?}");
        assert!((p.sigma_min - 1.46376).abs() < 1e-4, "{p:?}");
        assert!((p.zeta_sp - 0.5362).abs() < 1e-3 && (p.zeta_f1 - 0.1243).abs() < 1e-3);
    }
}
