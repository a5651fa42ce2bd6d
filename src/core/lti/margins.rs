//! Stability margins beyond the σ bound, for a square loop `L(s) = K(s)G(s)` (m×m) broken at
//! the plant input and closed by `det(I + L) ≠ 0` (unity negative feedback).
//!
//! The σ bound of [`super::robustness`] guards against every complex perturbation of a size,
//! so it is sufficient, not necessary. This module computes what a pure delay, per-channel
//! delays and per-channel gain/phase changes actually do:
//!
//! * **Exact common-delay margin.** With the same delay τ in every channel the loop is
//!   `e^{−jωτ}L(jω)`; the closed loop loses stability first where an eigenvalue λ of `L(jω)`
//!   lies on the unit circle and `e^{−jωτ}λ = −1`, i.e. `τ = ((arg λ − π) mod 2π)/ω`; the margin
//!   is the smallest such τ (unbounded when no eigenvalue reaches |λ| = 1). The frequencies
//!   are the sign changes of `h(ω) = Π(|λᵢ|² − 1)` (no eigenvalue tracking) on the model-derived
//!   grid of the certified σ sweep ([`super::robustness::analyze`]: a decade beyond every pole
//!   and zero, 25 points across each lightly damped root), bisected in ln ω to 1e-12 relative.
//!   **Near misses:** two crossings between neighbouring grid points cancel in a sign test (a
//!   lightly damped mode can push an eigenvalue through the circle and back within one grid
//!   step). Every grid local minimum of |h| that is not at a sign change is therefore refined
//!   by Brent's minimisation of `sign(h)·h` over its two neighbouring intervals
//!   ([`super::robustness::brent_log`]); a minimum of the opposite sign reveals the pair, and
//!   each of the two is then bisected ([`sign_roots`]). At ω → ∞ a feedthrough with spectral
//!   radius > 1 makes every delay destabilising (margin 0).
//! * **Independent per-channel delays (τ₁, τ₂)** (two inputs): `det(I + diag(z₁, z₂)L)` =
//!   `1 + z₁L₁₁ + z₂L₂₂ + z₁z₂·det L` is affine in each zᵢ, so `z₂ = −(1 + z₁L₁₁)/(L₂₂ + z₁ det L)`;
//!   `|z₂| = 1` reads `Re(z₁c) = −k/2` with `c = L₁₁ − det L·conj(L₂₂)`,
//!   `k = 1 + |L₁₁|² − |L₂₂|² − |det L|²`, which with `z₁ = e^{−jθ₁}` has the closed-form solutions
//!   `θ₁ = arg c ± acos(−k/(2|c|))` (none when `|k| > 2|c|`). Each gives a boundary point
//!   `(τ₁, τ₂) = (θ₁, −arg z₂ mod 2π)/ω` of the stability region in the delay plane; the margin is
//!   the smallest `max(τ₁, τ₂)` over the boundary (every pair with both delays below it is
//!   stable), minimised over ω like the σ minima ([`super::robustness::refined_min`]), with the
//!   loop-at-a-time delay margins (the boundary points on the axes) as candidates. Frequency
//!   bands where a solution exists only between grid points are found by minimising
//!   `|k| − 2|c|` at its grid local minima.
//! * **Loop-at-a-time margins** of input channel i with the other loops closed:
//!   `Lᵢ = Lᵢᵢ − Lᵢₒ(I + Lₒₒ)⁻¹Lₒᵢ`, from the MIMO loop's samples (its state-space form is
//!   [`loop_at_channel`], the tests' reference); gain margins from the
//!   phase crossovers (`Im Lᵢ = 0`, `Re Lᵢ < 0`, ω = 0 included; low: the largest destabilising
//!   gain below 1, high: the smallest above 1), the phase margin of least |PM| at the gain
//!   crossovers, and the delay margin (the common-delay margin of the SISO loop); the conventions
//!   of python-control's `stability_margins`.
//! * **Disk margins** (Seiler, Packard & Gahinet, "An introduction to disk margins", *IEEE
//!   Control Systems* 40(5), 2020), balanced skew σ = 0: `α = 1/max_ω μ(S(jω) − I/2)`,
//!   `S = (I + L)⁻¹` from the closed-loop realization of `T = L(I + L)⁻¹` (finite at open-loop
//!   poles on the axis), ω = 0 and ω → ∞ included. Loop at a time μ = |Sᵢ − ½|. Multiloop
//!   (independent complex perturbations in the channels) μ is bounded by one real D-scaling,
//!   `min_d σ̄(diag(d, 1)·M·diag(1/d, 1))`, exact for two complex scalar blocks (Doyle 1982);
//!   for 2×2 the minimum is closed form: with `F = |m₁₁|² + |m₂₂|² + 2|m₁₂m₂₁|`,
//!   `μ² = (F + √(F² − 4|det M|²))/2` (σ̄² depends on d only through the Frobenius norm, which
//!   `d² = |m₂₁|/|m₁₂|` minimises). For m > 2 σ̄(M) is used (a conservative α). Disk gain margin
//!   `[(2 − α)/(2 + α), (2 + α)/(2 − α)]`, disk phase margin `2·atan(α/2)`.
//! * **The delayed loop simulated** ([`DelayedLoop`]): the closed loop with a true delay line at
//!   the plant input (no Padé approximant). The state equation is discretized exactly for an
//!   input that is linear over each step (Van Loan's block exponential with a ramp), the delayed
//!   control is read from the line with `τ = (d + f)·Δt` (d whole steps, f ∈ [0, 1) linearly
//!   interpolated between neighbouring samples), so the only approximation is the piecewise-
//!   linear control (O(Δt²)). [`DelayedLoop::growth_rate`] gives the growth rate of that
//!   discrete system from the eigenvalues of its companion matrix.

use std::borrow::Cow;
use std::f64::consts::{PI, TAU};
use std::sync::Arc;

use nalgebra::DMatrix;

use super::linalg::{CMatrix, C64};
use super::robustness::{brent_log, refined_min, LoopEvaluator};
use super::statespace::{FreqEvaluator, StateSpace};
use super::step::{step_response, StepResponse};
use crate::core::error::{numerical, CoreError, CoreResult};

/// One frequency where an eigenvalue of `L(jω)` crosses the unit circle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UnitCrossing {
    /// The frequency (rad/s).
    pub omega_rad_s: f64,
    /// The eigenvalue on the unit circle.
    pub eigenvalue: C64,
    /// The smallest delay that rotates it onto −1 (s).
    pub tau_s: f64,
}

/// The exact common-delay margin.
#[derive(Clone, Debug, PartialEq)]
pub struct DelayMargin {
    /// The smallest destabilising delay common to all channels (s); `None`: unbounded.
    pub tau_s: Option<f64>,
    /// Its frequency (rad/s; ∞ when the feedthrough alone makes every delay destabilising).
    pub freq_rad_s: Option<f64>,
    /// Every unit-circle crossing found, by increasing delay.
    pub crossings: Vec<UnitCrossing>,
    /// The largest |λ(L(jω))| seen (grid and refinements).
    pub max_abs_eigenvalue: f64,
}

/// A point of the stability boundary in the (τ₁, τ₂) plane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoundaryPoint {
    /// The frequency of the critical closed-loop pole j·ω (rad/s).
    pub omega_rad_s: f64,
    /// The delays (s) of channels 1 and 2, each in [0, 2π/ω).
    pub tau_s: [f64; 2],
}

/// Boundary points drawn per sweep-grid interval where the (τ₁, τ₂) boundary exists at both
/// ends ([`IndependentDelays::boundary`]).
pub const BOUNDARY_SUBDIVISIONS: usize = 16;

/// Independent per-channel delays (two-input loops).
#[derive(Clone, Debug, PartialEq)]
pub struct IndependentDelays {
    /// The smallest max(τ₁, τ₂) on the stability boundary (s); `None`: unbounded.
    pub tau_s: Option<f64>,
    /// Its frequency (rad/s).
    pub freq_rad_s: Option<f64>,
    /// The boundary point (τ₁, τ₂) attaining it (s).
    pub tau_pair_s: Option<[f64; 2]>,
    /// Boundary points on the sweep grid and, for drawing, [`BOUNDARY_SUBDIVISIONS`] per grid
    /// interval where the boundary exists at both ends (base copies, each delay in [0, 2π/ω)).
    pub boundary: Vec<BoundaryPoint>,
}

impl IndependentDelays {
    /// The boundary points with both delays ≤ `limit_s`, including the periodic copies
    /// `τᵢ + 2πk/ω` (for plotting the region around the origin).
    pub fn boundary_within(&self, limit_s: f64) -> Vec<[f64; 2]> {
        let mut out = Vec::new();
        for p in &self.boundary {
            let period = TAU / p.omega_rad_s;
            if !(period.is_finite() && period > 0.0) {
                continue;
            }
            let n1 = ((limit_s - p.tau_s[0]) / period).floor().clamp(-1.0, 50.0) as i64;
            let n2 = ((limit_s - p.tau_s[1]) / period).floor().clamp(-1.0, 50.0) as i64;
            for i in 0..=n1 {
                for j in 0..=n2 {
                    out.push([
                        p.tau_s[0] + i as f64 * period,
                        p.tau_s[1] + j as f64 * period,
                    ]);
                }
            }
        }
        out
    }
}

/// A disk margin (Seiler, Packard & Gahinet 2020), skew σ = 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DiskMargin {
    /// α = 1/max_ω μ(S − I/2) (∞ when S − I/2 vanishes at every frequency).
    pub alpha: f64,
    /// The critical frequency (rad/s; 0 for DC, ∞ for the limit ω → ∞).
    pub freq_rad_s: f64,
    /// Disk gain margin [low, high] (dB); `None`: unbounded (gain down to 0 / up to ∞).
    pub gain_margin_db: [Option<f64>; 2],
    /// Disk phase margin 2·atan(α/2) (deg).
    pub phase_margin_deg: f64,
}

impl DiskMargin {
    /// The margins of a disk of size `alpha` found at `freq_rad_s`.
    pub fn from_alpha(alpha: f64, freq_rad_s: f64) -> Self {
        let low = (2.0 - alpha) / (2.0 + alpha);
        let high = if alpha < 2.0 {
            (2.0 + alpha) / (2.0 - alpha)
        } else {
            f64::INFINITY
        };
        let db = |g: f64| (g > 0.0 && g.is_finite()).then(|| 20.0 * g.log10());
        DiskMargin {
            alpha,
            freq_rad_s,
            gain_margin_db: [db(low), db(high)],
            phase_margin_deg: (2.0 * (0.5 * alpha).atan()).to_degrees(),
        }
    }
}

/// Classical margins of one input channel with the other loops closed.
#[derive(Clone, Debug, PartialEq)]
pub struct ChannelMargins {
    /// The input channel (0-based).
    pub channel: usize,
    /// The largest destabilising gain factor below 1 (dB, < 0); `None`: down to 0.
    pub gain_margin_low_db: Option<f64>,
    /// Its phase-crossover frequency (rad/s).
    pub gain_margin_low_freq_rad_s: Option<f64>,
    /// The smallest destabilising gain factor above 1 (dB, > 0); `None`: unbounded.
    pub gain_margin_high_db: Option<f64>,
    /// Its phase-crossover frequency (rad/s).
    pub gain_margin_high_freq_rad_s: Option<f64>,
    /// The phase margin of least magnitude (deg, in [−180, 180)); `None`: no gain crossover.
    pub phase_margin_deg: Option<f64>,
    /// Its gain-crossover frequency (rad/s).
    pub phase_margin_freq_rad_s: Option<f64>,
    /// The delay margin of this channel alone (s); `None`: unbounded.
    pub delay_margin_s: Option<f64>,
    /// Its frequency (rad/s).
    pub delay_margin_freq_rad_s: Option<f64>,
    /// The loop-at-a-time disk margin.
    pub disk: DiskMargin,
    /// α(ω) of this channel on the sweep grid.
    pub disk_alpha: Vec<f64>,
}

/// Every margin of one loop (nominally stable closed loop).
#[derive(Clone, Debug, PartialEq)]
pub struct LoopMargins {
    /// The sweep grid (rad/s).
    pub omega_rad_s: Vec<f64>,
    /// The exact common-delay margin.
    pub delay: DelayMargin,
    /// Independent per-channel delays (two-input loops only).
    pub independent: Option<IndependentDelays>,
    /// Loop-at-a-time margins, one per input channel.
    pub loop_at_a_time: Vec<ChannelMargins>,
    /// The multiloop disk margin.
    pub disk: DiskMargin,
    /// Multiloop α(ω) on the grid.
    pub disk_alpha: Vec<f64>,
}

/// The margins of the loop `loop_ss` (m×m) on the ascending positive grid `omega_rad_s`
/// (the model-derived grid of the certified σ sweep, [`super::robustness::Robustness`]);
/// `None` when the nominal closed loop is not stable (no margin is defined).
pub fn loop_margins(
    loop_ss: &StateSpace,
    omega_rad_s: &[f64],
    nominal_stable: bool,
) -> CoreResult<Option<LoopMargins>> {
    loop_margins_with(&LoopEvaluator::new(loop_ss), omega_rad_s, nominal_stable)
}

/// [`loop_margins`] on the loop's shared evaluator (its L and T forms, [`LoopEvaluator`]).
pub fn loop_margins_with(
    lev: &LoopEvaluator,
    omega_rad_s: &[f64],
    nominal_stable: bool,
) -> CoreResult<Option<LoopMargins>> {
    let loop_ss = lev.loop_ss();
    let m = loop_ss.n_inputs();
    if loop_ss.n_outputs() != m {
        return Err(CoreError::Dimension {
            what: "loop for the margins".into(),
            expected: format!("{m}×{m}"),
            got: format!("{}×{m}", loop_ss.n_outputs()),
        });
    }
    if !nominal_stable || m == 0 {
        return Ok(None);
    }
    let sl = Sampled::new(lev, omega_rad_s);
    let delay = sl.common_delay();
    let mut loop_at_a_time = Vec::with_capacity(m);
    if m == 1 {
        loop_at_a_time.push(sl.channel_margins(0, &delay));
    } else {
        for i in 0..m {
            let si = sl.channel(i);
            let d = si.common_delay();
            loop_at_a_time.push(si.channel_margins(i, &d));
        }
    }
    let independent = (m == 2).then(|| sl.independent_delays(&loop_at_a_time));
    let (disk, disk_alpha) = sl.disk();
    Ok(Some(LoopMargins {
        omega_rad_s: omega_rad_s.to_vec(),
        delay,
        independent,
        loop_at_a_time,
        disk,
        disk_alpha,
    }))
}

/// The SISO loop seen at input channel `i` of `l` with every other channel closed by unity
/// negative feedback, as a state space (the margins take it from the MIMO loop's samples
/// instead, `reduce_to_channel`; this form is their test reference): with `E = (I + D_oo)⁻¹`,
/// `A − B_o E C_o`, `B_i − B_o E D_oi`, `C_i − D_io E C_o`, `D_ii − D_io E D_oi`.
pub fn loop_at_channel(l: &StateSpace, i: usize) -> CoreResult<StateSpace> {
    let m = l.n_inputs();
    if i >= m {
        return Err(numerical(
            "loop at a time",
            format!("channel {i} does not exist"),
        ));
    }
    let others: Vec<usize> = (0..m).filter(|&j| j != i).collect();
    let o = others.len();
    let n = l.n_states();
    let d_oo = DMatrix::from_fn(o, o, |a, b| l.d[(others[a], others[b])]);
    let e = (DMatrix::identity(o, o) + d_oo)
        .try_inverse()
        .ok_or_else(|| {
            numerical(
                "loop at a time",
                format!("I + D of the other loops is singular (channel {i}): not well posed"),
            )
        })?;
    let b_o = DMatrix::from_fn(n, o, |r, c| l.b[(r, others[c])]);
    let c_o = DMatrix::from_fn(o, n, |r, c| l.c[(others[r], c)]);
    let d_oi = DMatrix::from_fn(o, 1, |r, _| l.d[(others[r], i)]);
    let d_io = DMatrix::from_fn(1, o, |_, c| l.d[(i, others[c])]);
    let b_i = l.b.columns(i, 1).into_owned();
    let c_i = l.c.rows(i, 1).into_owned();
    let d_ii = DMatrix::from_element(1, 1, l.d[(i, i)]);
    let ec = &e * &c_o;
    let ed = &e * &d_oi;
    StateSpace::new(
        &l.a - &b_o * &ec,
        b_i - &b_o * &ed,
        c_i - &d_io * &ec,
        Some(d_ii - &d_io * &ed),
    )
}

/// The eigenvalues of one loop sample: inline up to two (the per-sample path of the margins
/// allocates nothing for the 1- and 2-input loops), on the heap beyond.
enum Eigs {
    /// `n ≤ 2` values.
    Inline([C64; 2], usize),
    /// More than two.
    Heap(Vec<C64>),
}

impl AsRef<[C64]> for Eigs {
    fn as_ref(&self) -> &[C64] {
        match self {
            Eigs::Inline(v, n) => &v[..*n],
            Eigs::Heap(v) => v,
        }
    }
}

/// Eigenvalues of a small complex matrix (closed form up to 2×2, complex Schur beyond).
fn eigenvalues(l: &CMatrix) -> Option<Eigs> {
    let zero = C64::new(0.0, 0.0);
    match l.nrows() {
        0 => Some(Eigs::Inline([zero; 2], 0)),
        1 => Some(Eigs::Inline([l[(0, 0)], zero], 1)),
        2 => Some(Eigs::Inline(
            eigenvalues_2x2([l[(0, 0)], l[(0, 1)], l[(1, 0)], l[(1, 1)]]),
            2,
        )),
        // nalgebra's complex Schur with a sweep limit (`schur()` iterates without one and can
        // cycle forever); `None` (no convergence) makes the sample NaN, never a hang.
        n => l
            .clone()
            .try_schur(f64::EPSILON, super::schur::MAX_SWEEPS_FACTOR * n.max(10))?
            .eigenvalues()
            .map(|v| Eigs::Heap(v.iter().copied().collect())),
    }
}

/// Zeros of `f` between the samples `vals = f(omega)` on an ascending grid: every sign change
/// is bisected in ln ω to 1e-12 relative; every grid local minimum of |f| between samples of
/// one sign is refined by Brent's minimisation of sign·f over its two neighbouring intervals,
/// and a minimum of the other sign yields the pair of zeros on either side of it. NaN samples
/// (failed evaluations) break brackets.
pub fn sign_roots(omega: &[f64], vals: &[f64], f: &impl Fn(f64) -> f64) -> Vec<f64> {
    let n = omega.len().min(vals.len());
    let mut roots = Vec::new();
    for k in 0..n.saturating_sub(1) {
        let (a, b) = (vals[k], vals[k + 1]);
        if a == 0.0 {
            roots.push(omega[k]);
        } else if a.is_finite() && b.is_finite() && (a > 0.0) != (b > 0.0) && b != 0.0 {
            roots.push(bisect(f, omega[k], a, omega[k + 1]));
        }
    }
    for k in 1..n.saturating_sub(1) {
        let (l, v, r) = (vals[k - 1], vals[k], vals[k + 1]);
        if !(l.is_finite() && v.is_finite() && r.is_finite()) || v == 0.0 {
            continue;
        }
        let s = v.signum();
        if l.signum() != s || r.signum() != s || v.abs() > l.abs() || v.abs() > r.abs() {
            continue;
        }
        let g = |w: f64| s * f(w);
        let (w_min, g_min) = brent_log(&g, omega[k - 1], omega[k], s * v, omega[k + 1]);
        if g_min < 0.0 {
            roots.push(bisect(f, omega[k - 1], l, w_min));
            roots.push(bisect(f, w_min, f(w_min), omega[k + 1]));
        }
    }
    roots.sort_by(f64::total_cmp);
    roots
}

/// Bisection in ln ω of a sign change of `f` on `[a, b]` (`fa = f(a)`), to 1e-12 relative.
fn bisect(f: &impl Fn(f64) -> f64, mut a: f64, mut fa: f64, mut b: f64) -> f64 {
    for _ in 0..200 {
        if b - a <= 1e-12 * a {
            break;
        }
        let mid = (a * b).sqrt();
        let fm = f(mid);
        if fm == 0.0 {
            return mid;
        }
        if (fm > 0.0) == (fa > 0.0) {
            a = mid;
            fa = fm;
        } else {
            b = mid;
        }
    }
    (a * b).sqrt()
}

/// The SISO loop of channel `i` from the MIMO loop's value `l` (the other channels closed):
/// `L_ii − L_io (I + L_oo)⁻¹ L_oi` ([`loop_at_channel`] at one frequency).
fn reduce_to_channel(l: &CMatrix, i: usize) -> Option<CMatrix> {
    let m = l.nrows();
    if m == 1 {
        return Some(l.clone());
    }
    if m == 2 {
        // L_i = L_ii − L_io L_oi / (1 + L_oo), no temporaries.
        let o = usize::from(i == 0);
        let v = l[(i, i)] - l[(i, o)] * l[(o, i)] / (l[(o, o)] + 1.0);
        return v.is_finite().then(|| CMatrix::from_element(1, 1, v));
    }
    let others: Vec<usize> = (0..m).filter(|&j| j != i).collect();
    let o = others.len();
    let mut e = CMatrix::from_fn(o, o, |a, b| l[(others[a], others[b])]);
    for k in 0..o {
        e[(k, k)] += C64::new(1.0, 0.0);
    }
    let einv = e.try_inverse()?;
    let l_io = CMatrix::from_fn(1, o, |_, c| l[(i, others[c])]);
    let l_oi = CMatrix::from_fn(o, 1, |r, _| l[(others[r], i)]);
    let v = l[(i, i)] - (l_io * einv * l_oi)[(0, 0)];
    v.is_finite().then(|| CMatrix::from_element(1, 1, v))
}

/// The eigenvalues of the 2×2 complex matrix `[[a, b], [c, d]]` (row-major) in closed form,
/// the larger first: `tr/2 ± √(tr²/4 − det)`, the smaller from `det/λ_big` (no cancellation).
pub fn eigenvalues_2x2(l: [C64; 4]) -> [C64; 2] {
    let [a, b, c, d] = l;
    let half_tr = 0.5 * (a + d);
    let det = a * d - b * c;
    let disc = (half_tr * half_tr - det).sqrt();
    let l1 = half_tr + disc;
    let l2 = half_tr - disc;
    let big = if l1.norm_sqr() >= l2.norm_sqr() {
        l1
    } else {
        l2
    };
    let small = if big.re != 0.0 || big.im != 0.0 {
        det / big
    } else {
        C64::new(0.0, 0.0)
    };
    [big, small]
}

/// The exact common-delay margin (module doc) from the eigenvalues of `L(jω)`: `eig_grid(k)`
/// at `omega[k]` (ascending, positive), `eig_at(ω)` anywhere (`None` where `L` is not finite),
/// and the spectral radius of the feedthrough `L(j∞)`. The sign changes and near misses of
/// `h(ω) = Π(|λᵢ|² − 1)` are found by [`sign_roots`]; each crossing's delay is
/// `((arg λ − π) mod 2π)/ω` with λ the eigenvalue nearest the unit circle there. Used by
/// [`loop_margins`] and by the design maps ([`crate::core::design::map`]).
pub fn common_delay_of<E: AsRef<[C64]>>(
    omega: &[f64],
    eig_grid: impl Fn(usize) -> Option<E>,
    eig_at: impl Fn(f64) -> Option<E>,
    feedthrough_radius: f64,
) -> DelayMargin {
    let h_of = |e: Option<&E>| match e {
        Some(lams) => lams.as_ref().iter().map(|x| x.norm_sqr() - 1.0).product(),
        None => f64::NAN,
    };
    // max |λ|² on the grid (no hypot per sample).
    let mut max_abs_sqr = 0.0f64;
    let vals: Vec<f64> = (0..omega.len())
        .map(|k| {
            let e = eig_grid(k);
            if let Some(lams) = &e {
                for x in lams.as_ref() {
                    max_abs_sqr = max_abs_sqr.max(x.norm_sqr());
                }
            }
            h_of(e.as_ref())
        })
        .collect();
    let mut max_abs = max_abs_sqr.sqrt();
    let h = |w: f64| h_of(eig_at(w).as_ref());
    let mut crossings = Vec::new();
    for w in sign_roots(omega, &vals, &h) {
        let Some(lams) = eig_at(w) else {
            continue;
        };
        let Some(lam) = lams
            .as_ref()
            .iter()
            .min_by(|a, b| (a.norm() - 1.0).abs().total_cmp(&(b.norm() - 1.0).abs()))
        else {
            continue;
        };
        max_abs = max_abs.max(lam.norm());
        crossings.push(UnitCrossing {
            omega_rad_s: w,
            eigenvalue: *lam,
            tau_s: (lam.arg() - PI).rem_euclid(TAU) / w,
        });
    }
    crossings.sort_by(|a, b| a.tau_s.total_cmp(&b.tau_s));
    // ω → ∞: L → D.
    let (tau_s, freq_rad_s) = if feedthrough_radius > 1.0 {
        (Some(0.0), Some(f64::INFINITY))
    } else {
        match crossings.first() {
            Some(c) => (Some(c.tau_s), Some(c.omega_rad_s)),
            None => (None, None),
        }
    };
    DelayMargin {
        tau_s,
        freq_rad_s,
        crossings,
        max_abs_eigenvalue: max_abs.max(feedthrough_radius),
    }
}

/// A loop sampled on a grid, with its evaluators: the MIMO loop, or one channel of it with
/// the other channels closed, computed from the MIMO loop's values (so a channel costs no
/// evaluation of the state space of its own: at 96 plant states the LTR loop has 192, and
/// the evaluations are the cost).
struct Sampled {
    ev: Arc<FreqEvaluator>,
    /// `T = L(I + L)⁻¹` of the MIMO loop (closed-loop realization), when it is well posed:
    /// S comes from L except where I + L is near singular.
    t_ev: Option<Arc<FreqEvaluator>>,
    /// `Some(i)`: this is channel i of the MIMO loop `ev`.
    channel: Option<usize>,
    omega: Arc<Vec<f64>>,
    /// L(jω) on the grid (`None` where the evaluation failed: a pole on the axis).
    l: Arc<Vec<Option<CMatrix>>>,
    /// The MIMO loop's L(jω) on the grid.
    full: Arc<Vec<Option<CMatrix>>>,
    /// The MIMO loop's S = (I + L)⁻¹ on the grid where the samples give it safely
    /// ([`Sampled::sensitivity_from`]), computed once for the loop and its channels.
    full_s: Arc<Vec<Option<CMatrix>>>,
}

impl Sampled {
    fn new(lev: &LoopEvaluator, omega: &[f64]) -> Self {
        let ev = lev.loop_evaluator();
        let full: Arc<Vec<Option<CMatrix>>> = Arc::new(crate::core::par::map_in_runs(
            omega,
            crate::core::par::SAMPLE_RUN,
            &|&w| ev.eval(C64::new(0.0, w)).ok(),
        ));
        let full_s = Arc::new(
            full.iter()
                .map(|l| l.as_ref().and_then(Self::sensitivity_from))
                .collect(),
        );
        Sampled {
            t_ev: lev.complementary_evaluator().cloned(),
            ev: ev.clone(),
            channel: None,
            omega: Arc::new(omega.to_vec()),
            l: full.clone(),
            full,
            full_s,
        }
    }

    /// Channel `i` of this (MIMO) loop with the other channels closed.
    fn channel(&self, i: usize) -> Sampled {
        Sampled {
            ev: self.ev.clone(),
            t_ev: self.t_ev.clone(),
            channel: Some(i),
            omega: self.omega.clone(),
            l: Arc::new(
                self.full
                    .iter()
                    .map(|l| l.as_ref().and_then(|l| reduce_to_channel(l, i)))
                    .collect(),
            ),
            full: self.full.clone(),
            full_s: self.full_s.clone(),
        }
    }

    /// This loop's value from the MIMO loop's.
    fn select(&self, full: CMatrix) -> Option<CMatrix> {
        match self.channel {
            None => Some(full),
            Some(i) => reduce_to_channel(&full, i),
        }
    }

    fn at(&self, w: f64) -> Option<CMatrix> {
        self.select(self.ev.eval(C64::new(0.0, w)).ok()?)
    }

    /// The feedthrough (ω → ∞) of this loop.
    fn feedthrough(&self) -> Option<CMatrix> {
        self.select(super::linalg::to_complex(self.ev.feedthrough()))
    }

    fn common_delay(&self) -> DelayMargin {
        let rho_d = self
            .feedthrough()
            .as_ref()
            .and_then(eigenvalues)
            .map(|v| v.as_ref().iter().map(|x| x.norm()).fold(0.0, f64::max))
            .unwrap_or(0.0);
        common_delay_of(
            &self.omega,
            |k| self.l[k].as_ref().and_then(eigenvalues),
            |w| self.at(w).as_ref().and_then(eigenvalues),
            rho_d,
        )
    }

    /// Boundary points of the (τ₁, τ₂) stability region at one frequency (two-input loop).
    fn boundary_at(l: &CMatrix, w: f64) -> Vec<[f64; 2]> {
        let (a, b) = (l[(0, 0)], l[(1, 1)]);
        let det = a * b - l[(0, 1)] * l[(1, 0)];
        let c = a - det * b.conj();
        let k = 1.0 + a.norm_sqr() - b.norm_sqr() - det.norm_sqr();
        let cn = c.norm();
        if cn.is_nan() || cn <= 0.0 || k.abs() > 2.0 * cn {
            return Vec::new();
        }
        let phi = (-k / (2.0 * cn)).clamp(-1.0, 1.0).acos();
        let mut out = Vec::with_capacity(2);
        for th in [c.arg() - phi, c.arg() + phi] {
            let z1 = C64::from_polar(1.0, -th);
            let den = b + z1 * det;
            if den.norm() == 0.0 {
                continue;
            }
            let z2 = -(C64::new(1.0, 0.0) + z1 * a) / den;
            let t1 = th.rem_euclid(TAU) / w;
            let t2 = (-z2.arg()).rem_euclid(TAU) / w;
            out.push([t1, t2]);
        }
        out
    }

    /// |k| − 2|c|: ≤ 0 where the boundary has points at this frequency.
    fn existence(l: &CMatrix) -> f64 {
        let (a, b) = (l[(0, 0)], l[(1, 1)]);
        let det = a * b - l[(0, 1)] * l[(1, 0)];
        let c = a - det * b.conj();
        let k = 1.0 + a.norm_sqr() - b.norm_sqr() - det.norm_sqr();
        k.abs() - 2.0 * c.norm()
    }

    fn independent_delays(&self, lat: &[ChannelMargins]) -> IndependentDelays {
        let worst = |pts: &[[f64; 2]]| {
            pts.iter()
                .map(|p| p[0].max(p[1]))
                .fold(f64::INFINITY, f64::min)
        };
        let fw = |w: f64| match self.at(w) {
            Some(l) => worst(&Self::boundary_at(&l, w)),
            None => f64::INFINITY,
        };
        // Samples: the grid (its sampled L) plus the bands found between grid points
        // (evaluated).
        let mut samples: Vec<(f64, Option<Cow<'_, CMatrix>>)> = self
            .omega
            .iter()
            .copied()
            .zip(self.l.iter().map(|l| l.as_ref().map(Cow::Borrowed)))
            .collect();
        let g: Vec<f64> = self
            .l
            .iter()
            .map(|l| l.as_ref().map_or(f64::NAN, Self::existence))
            .collect();
        for k in 1..g.len().saturating_sub(1) {
            let (l, v, r) = (g[k - 1], g[k], g[k + 1]);
            if v > 0.0 && v <= l && v <= r && l.is_finite() && r.is_finite() {
                let gf = |w: f64| self.at(w).as_ref().map_or(f64::INFINITY, Self::existence);
                let (w_min, g_min) =
                    brent_log(&gf, self.omega[k - 1], self.omega[k], v, self.omega[k + 1]);
                if g_min <= 0.0 {
                    samples.push((w_min, self.at(w_min).map(Cow::Owned)));
                }
            }
        }
        samples.sort_by(|a, b| a.0.total_cmp(&b.0));
        let omega: Vec<f64> = samples.iter().map(|s| s.0).collect();
        let mut boundary = Vec::new();
        let vals: Vec<f64> = samples
            .iter()
            .map(|(w, l)| match l {
                Some(l) => {
                    let w = *w;
                    let pts = Self::boundary_at(l, w);
                    boundary.extend(pts.iter().map(|p| BoundaryPoint {
                        omega_rad_s: w,
                        tau_s: *p,
                    }));
                    worst(&pts)
                }
                None => f64::INFINITY,
            })
            .collect();
        // For drawing: the boundary between neighbouring samples that both have points, at
        // BOUNDARY_SUBDIVISIONS − 1 log-spaced frequencies in between (the curve moves fast
        // near lightly damped modes, where one grid step spans much of the plane).
        for (pair, v) in omega.windows(2).zip(vals.windows(2)) {
            let (w0, w1) = (pair[0], pair[1]);
            // A finite worst delay: the boundary has points there.
            if !(w0 > 0.0 && w1 > w0 && w1.is_finite() && v[0].is_finite() && v[1].is_finite()) {
                continue;
            }
            for j in 1..BOUNDARY_SUBDIVISIONS {
                let t = j as f64 / BOUNDARY_SUBDIVISIONS as f64;
                let w = (w0.ln() + t * (w1.ln() - w0.ln())).exp();
                if let Some(l) = self.at(w) {
                    boundary.extend(Self::boundary_at(&l, w).iter().map(|p| BoundaryPoint {
                        omega_rad_s: w,
                        tau_s: *p,
                    }));
                }
            }
        }
        let (w_best, t_best) = refined_min(&omega, &vals, fw);
        let mut best = t_best
            .is_finite()
            .then(|| {
                let l = self.at(w_best)?;
                let pts = Self::boundary_at(&l, w_best);
                let p = pts
                    .into_iter()
                    .min_by(|a, b| a[0].max(a[1]).total_cmp(&b[0].max(b[1])))?;
                Some((p[0].max(p[1]), w_best, p))
            })
            .flatten();
        // The boundary points on the axes: one channel's delay alone (loop at a time).
        for c in lat.iter().take(2) {
            if let (Some(t), Some(w)) = (c.delay_margin_s, c.delay_margin_freq_rad_s) {
                if best.is_none_or(|b| t < b.0) {
                    let mut p = [0.0; 2];
                    p[c.channel] = t;
                    best = Some((t, w, p));
                }
            }
        }
        IndependentDelays {
            tau_s: best.map(|b| b.0),
            freq_rad_s: best.map(|b| b.1),
            tau_pair_s: best.map(|b| b.2),
            boundary,
        }
    }

    /// The MIMO loop's S = (I + L)⁻¹ from a sampled L when L is finite and I + L is not near
    /// singular (|det| > 1e-8 relative), else `None` (the realization of T is used). Closed
    /// form for 2×2 (the per-sample path allocates one matrix).
    fn sensitivity_from(l: &CMatrix) -> Option<CMatrix> {
        let m = l.nrows();
        let one = C64::new(1.0, 0.0);
        if m == 2 {
            let (a, b, c, d) = (l[(0, 0)] + one, l[(0, 1)], l[(1, 0)], l[(1, 1)] + one);
            let scale = 1.0 + a.norm_sqr() + b.norm_sqr() + c.norm_sqr() + d.norm_sqr();
            let det = a * d - b * c;
            if !scale.is_finite() || det.norm() <= 1e-8 * scale {
                return None;
            }
            let s = CMatrix::from_row_slice(2, 2, &[d / det, -b / det, -c / det, a / det]);
            return s.iter().all(|x| x.is_finite()).then_some(s);
        }
        let e = CMatrix::identity(m, m) + l;
        let scale = 1.0 + e.iter().map(|x| x.norm_sqr()).sum::<f64>();
        if !scale.is_finite() || e.determinant().norm() <= 1e-8 * scale.powf(0.5 * m as f64) {
            return None;
        }
        e.try_inverse().filter(|s| s.iter().all(|x| x.is_finite()))
    }

    /// The MIMO loop's S(jω): `(I + L)⁻¹` from L where that is safe
    /// ([`Sampled::sensitivity_from`], as on the grid), else `I − T(jω)` (or `(I + L)⁻¹` when
    /// the loop is not well posed); ω = ∞ allowed. (L first: the loop's evaluator is the fast
    /// one, a modal form or a [`Cascade`](super::statespace) of the series connection, where
    /// T's realization of the same order often has only the O(n²) Hessenberg solve: that
    /// solve dominated the 96-state LTR loop's refinements.)
    fn sensitivity(&self, w: f64) -> Option<CMatrix> {
        if w.is_infinite() {
            let full_m = self.ev.feedthrough().nrows();
            let d = super::linalg::to_complex(self.ev.feedthrough());
            return (CMatrix::identity(full_m, full_m) + d).try_inverse();
        }
        let l = self.ev.eval(C64::new(0.0, w)).ok();
        self.sensitivity_given(w, l.as_ref())
    }

    /// [`Sampled::sensitivity`] at a finite ω where L(jω) = `l` is known (`None`: its
    /// evaluation failed), so a grid point is not evaluated again.
    fn sensitivity_given(&self, w: f64, l: Option<&CMatrix>) -> Option<CMatrix> {
        if let Some(s) = l.and_then(Self::sensitivity_from) {
            return Some(s);
        }
        let full_m = self.ev.feedthrough().nrows();
        let eye = CMatrix::identity(full_m, full_m);
        match self.t_ev.as_deref() {
            Some(t) => t.eval(C64::new(0.0, w)).ok().map(|t| eye - t),
            None => l.and_then(|l| (eye + l).try_inverse()),
        }
    }

    /// α(ω) = 1/μ(S − I/2) (μ: closed form for m ≤ 2, σ̄ beyond).
    fn alpha_at(&self, w: f64) -> f64 {
        self.alpha_of(self.sensitivity(w).as_ref())
    }

    /// α on grid point `k`: from the sampled L where it gives S safely, else as
    /// [`Sampled::alpha_at`] (from the same sample, not a new evaluation).
    fn alpha_on_grid(&self, k: usize) -> f64 {
        match &self.full_s[k] {
            Some(s) => self.alpha_of(Some(s)),
            None => self.alpha_of(
                self.sensitivity_given(self.omega[k], self.full[k].as_ref())
                    .as_ref(),
            ),
        }
    }

    /// α = 1/μ(S − I/2) of this loop from the MIMO loop's sensitivity `s` (for channel i
    /// its diagonal entry: `1/(1 + L_i)` is the Schur complement's inverse, `[(I + L)⁻¹]_ii`);
    /// 0 without one (a closed-loop pole on the axis: no margin).
    fn alpha_of(&self, s: Option<&CMatrix>) -> f64 {
        let Some(s) = s else {
            return 0.0;
        };
        let half = C64::new(0.5, 0.0);
        let mu = match (self.channel, s.nrows()) {
            (Some(i), _) => (s[(i, i)] - half).norm(),
            (None, 2) => mu_2x2([s[(0, 0)] - half, s[(0, 1)], s[(1, 0)], s[(1, 1)] - half]),
            (None, m) => {
                let mut s = s.clone();
                for i in 0..m {
                    s[(i, i)] -= half;
                }
                mu_upper(&s)
            }
        };
        if mu > 0.0 {
            1.0 / mu
        } else {
            f64::INFINITY
        }
    }

    fn disk(&self) -> (DiskMargin, Vec<f64>) {
        let alpha: Vec<f64> = (0..self.omega.len())
            .map(|k| self.alpha_on_grid(k))
            .collect();
        let (mut w_best, mut a_best) = refined_min(&self.omega, &alpha, |w| self.alpha_at(w));
        for w in [0.0, f64::INFINITY] {
            let a = self.alpha_at(w);
            if a < a_best {
                (w_best, a_best) = (w, a);
            }
        }
        if a_best.is_infinite() {
            w_best = f64::NAN;
        }
        (DiskMargin::from_alpha(a_best, w_best), alpha)
    }

    /// Classical margins of this SISO loop (channel `channel` of the MIMO loop).
    fn channel_margins(&self, channel: usize, delay: &DelayMargin) -> ChannelMargins {
        let g = |l: Option<&CMatrix>| l.map_or(f64::NAN, |l| l[(0, 0)].im);
        let im: Vec<f64> = self.l.iter().map(|l| g(l.as_ref())).collect();
        let imf = |w: f64| g(self.at(w).as_ref());
        let mut crossings: Vec<(f64, f64)> = Vec::new(); // (destabilising gain, ω)
        let mut consider = |w: f64, l: C64| {
            if l.re < 0.0 {
                crossings.push((-1.0 / l.re, w));
            }
        };
        if let Some(l0) = self.at(0.0) {
            consider(0.0, l0[(0, 0)]);
        }
        for w in sign_roots(&self.omega, &im, &imf) {
            if let Some(l) = self.at(w) {
                consider(w, l[(0, 0)]);
            }
        }
        let low = crossings
            .iter()
            .filter(|c| c.0 > 0.0 && c.0 < 1.0)
            .max_by(|a, b| a.0.total_cmp(&b.0))
            .copied();
        let high = crossings
            .iter()
            .filter(|c| c.0 > 1.0 && c.0.is_finite())
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .copied();
        let db = |g: f64| 20.0 * g.log10();
        // Phase margins at the gain crossovers (the unit crossings of the SISO loop).
        let pm = delay
            .crossings
            .iter()
            .map(|c| (c.eigenvalue.arg().rem_euclid(TAU) - PI, c.omega_rad_s))
            .min_by(|a, b| a.0.abs().total_cmp(&b.0.abs()));
        let (disk, disk_alpha) = self.disk();
        ChannelMargins {
            channel,
            gain_margin_low_db: low.map(|c| db(c.0)),
            gain_margin_low_freq_rad_s: low.map(|c| c.1),
            gain_margin_high_db: high.map(|c| db(c.0)),
            gain_margin_high_freq_rad_s: high.map(|c| c.1),
            phase_margin_deg: pm.map(|p| p.0.to_degrees()),
            phase_margin_freq_rad_s: pm.map(|p| p.1),
            delay_margin_s: delay.tau_s,
            delay_margin_freq_rad_s: delay.freq_rad_s,
            disk,
            disk_alpha,
        }
    }
}

/// μ of M for independent complex scalar perturbations: |m| (1×1), the D-scaled bound in closed
/// form (2×2, exact), σ̄(M) beyond (an upper bound).
pub fn mu_upper(mm: &CMatrix) -> f64 {
    match mm.nrows() {
        0 => 0.0,
        1 => mm[(0, 0)].norm(),
        2 => mu_2x2([mm[(0, 0)], mm[(0, 1)], mm[(1, 0)], mm[(1, 1)]]),
        _ => super::linalg::sigma_max(mm),
    }
}

/// μ of the 2×2 `[[a, b], [c, d]]` (row-major) for two complex scalar blocks, in closed form
/// (module doc): `μ² = (F + √(F² − 4|det M|²))/2`, `F = |a|² + |d|² + 2|b||c|`.
fn mu_2x2([a, b, c, d]: [C64; 4]) -> f64 {
    let f = a.norm_sqr() + d.norm_sqr() + 2.0 * (b.norm_sqr() * c.norm_sqr()).sqrt();
    let det_sqr = (a * d - b * c).norm_sqr();
    let disc = (f * f - 4.0 * det_sqr).max(0.0).sqrt();
    (0.5 * (f + disc)).sqrt()
}

/// The closed loop with a delay line at the plant input:
/// `Ẋ = F X + G u_d + E r`, `u = H X + J u_d + N r`, `y = C_y X + D_y u_d`, `u_d(t) = u(t − τ)`
/// (zero control history before t = 0, unit step command r from t = 0).
#[derive(Clone, Debug, PartialEq)]
pub struct DelayedLoop {
    /// F (N×N).
    pub f: DMatrix<f64>,
    /// G (N×m).
    pub g: DMatrix<f64>,
    /// E (N×1).
    pub e: DMatrix<f64>,
    /// H (m×N).
    pub h: DMatrix<f64>,
    /// J (m×m).
    pub j: DMatrix<f64>,
    /// N (m×1).
    pub n: DMatrix<f64>,
    /// Output matrix C_y (p×N).
    pub c_y: DMatrix<f64>,
    /// Output feedthrough D_y (p×m).
    pub d_y: DMatrix<f64>,
}

/// Loops above this many states (plant and compensator) are simulated in modal coordinates
/// when their eigenvector basis passes [`MODAL_SIM_TOL`] (below it, or failing it, by Φ).
pub const MODAL_SIM_MIN_STATES: usize = 32;

/// Accepted `‖V⁻¹(ΦV − V·e^{ΛΔt})‖_F = ‖V⁻¹ΦV − e^{ΛΔt}‖_F ≤ MODAL_SIM_TOL·‖Φ‖_F·√n` (by
/// an LU solve with V) for the modal simulation: the
/// diagonal recurrence then reproduces Φ's to that relative accuracy per sample (a step
/// response is shown, not differentiated; the loop's stability is read from the margins and
/// the growth rate, not from these samples).
pub const MODAL_SIM_TOL: f64 = 1e-9;

/// The exact discretization of a [`DelayedLoop`] for one sample time:
/// `X⁺ = ΦX + Γ_a u_d(t) + Γ_b u_d(t + Δt) + Γ_r r` for a control linear over the step
/// ([`DelayedLoop::discretized`]); [`DelayedLoop::steps_with`] and
/// [`DelayedLoop::growth_rate_with`] share it (one matrix exponential of order N + 2m + 1).
#[derive(Clone, Debug)]
pub struct Discretized {
    /// The sample time Δt (s).
    pub dt_s: f64,
    /// Φ = e^{FΔt}.
    pub phi: DMatrix<f64>,
    /// Γ_a (N×m).
    pub ga: DMatrix<f64>,
    /// Γ_b (N×m).
    pub gb: DMatrix<f64>,
    /// Γ_r (N×1).
    pub gr: DMatrix<f64>,
}

/// One real vector per row of a complex matrix's kept columns, real and imaginary parts
/// apart (structure of arrays: the per-sample loops over the modes vectorise).
struct SplitRows {
    re: Vec<Vec<f64>>,
    im: Vec<Vec<f64>>,
}

impl SplitRows {
    /// Row r of the result: `m[(r, k)]·w` over the kept `(k, w)`.
    fn of_rows(m: &CMatrix, keep: &[(usize, f64)]) -> Self {
        let row =
            |r: usize, f: fn(C64) -> f64| keep.iter().map(|&(k, w)| f(m[(r, k)]) * w).collect();
        SplitRows {
            re: (0..m.nrows()).map(|r| row(r, |z| z.re)).collect(),
            im: (0..m.nrows()).map(|r| row(r, |z| z.im)).collect(),
        }
    }

    /// Row q of the result: column q of `m` at the kept rows (`m` is kept×inputs).
    fn of_columns(m: &CMatrix, keep: &[(usize, f64)]) -> Self {
        let col = |q: usize, f: fn(C64) -> f64| keep.iter().map(|&(k, _)| f(m[(k, q)])).collect();
        SplitRows {
            re: (0..m.ncols()).map(|q| col(q, |z| z.re)).collect(),
            im: (0..m.ncols()).map(|q| col(q, |z| z.im)).collect(),
        }
    }

    /// `Re(row_r · z)` for `z = zr + j zi`, in four interleaved partial sums (a sequential
    /// f64 sum does not vectorise: at 192 states this dot product was the simulation's cost).
    fn re_dot(&self, r: usize, zr: &[f64], zi: &[f64]) -> f64 {
        let (a, b) = (&self.re[r], &self.im[r]);
        let mut acc = [0.0f64; 4];
        let n4 = a.len().min(b.len()).min(zr.len()).min(zi.len()) / 4 * 4;
        for (((ca, cb), cr), ci) in a[..n4]
            .chunks_exact(4)
            .zip(b[..n4].chunks_exact(4))
            .zip(zr[..n4].chunks_exact(4))
            .zip(zi[..n4].chunks_exact(4))
        {
            for l in 0..4 {
                acc[l] += ca[l] * cr[l] - cb[l] * ci[l];
            }
        }
        let tail: f64 = (n4..a.len()).map(|k| a[k] * zr[k] - b[k] * zi[k]).sum();
        (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
    }
}

/// The state update of [`DelayedLoop::simulate_by`] for several delays at once: by Φ (O(n²) per
/// sample and delay, Φ streamed once per sample for all of them), or in the eigenvector basis
/// of F, where Φ is the diagonal e^{ΛΔt} (O(n·m) per sample: at 192 states ≈ 100× fewer
/// operations; the O(n³) basis, its LU and the check cost one matrix exponential's worth).
// One value per simulation, never moved in a loop: the variants' sizes do not matter.
#[allow(clippy::large_enum_variant)]
enum Propagation<'a> {
    Dense {
        disc: &'a Discretized,
        /// Column j: the state of delay j.
        x: DMatrix<f64>,
        /// Scratch for the next states.
        next: DMatrix<f64>,
    },
    /// Only one eigenvalue of each conjugate pair is kept (its modal state is the conjugate of
    /// the other's, the inputs being real): the output rows carry the pair's factor 2, and
    /// the real part is taken.
    Modal {
        mu_re: Vec<f64>,
        mu_im: Vec<f64>,
        /// V⁻¹Γ_a, V⁻¹Γ_b by input (kept rows) and V⁻¹Γ_r.
        ga: SplitRows,
        gb: SplitRows,
        gr: SplitRows,
        /// H·V and C_y·V by row (kept columns, each pair's column doubled).
        hv: SplitRows,
        cv: SplitRows,
        /// The modal states V⁻¹x of the delays (kept eigenvalues), by delay.
        z_re: Vec<Vec<f64>>,
        z_im: Vec<Vec<f64>>,
    },
}

impl<'a> Propagation<'a> {
    fn new(dl: &DelayedLoop, disc: &'a Discretized, cases: usize, allow_modal: bool) -> Self {
        let nb = disc.phi.nrows();
        if allow_modal && nb > MODAL_SIM_MIN_STATES {
            if let Some(modal) = Self::modal(dl, disc, cases) {
                return modal;
            }
        }
        Propagation::Dense {
            disc,
            x: DMatrix::zeros(nb, cases),
            next: DMatrix::zeros(nb, cases),
        }
    }

    /// The modal form, when F's eigenvector basis reproduces Φ ([`MODAL_SIM_TOL`]).
    fn modal(dl: &DelayedLoop, disc: &Discretized, cases: usize) -> Option<Self> {
        let phi = &disc.phi;
        let dt = disc.dt_s;
        let eig = super::eigen::Eigen::new(&dl.f).ok()?;
        let v = eig.vectors();
        let lu = eig.factored_vectors().ok()?;
        let mu: Vec<C64> = eig.values().iter().map(|l| (l * dt).exp()).collect();
        let rc = super::linalg::real_times_complex;
        // V⁻¹(ΦV − V·e^{ΛΔt}) = V⁻¹ΦV − e^{ΛΔt}, by a solve.
        let mut resid = rc(phi, v);
        for (j, m) in mu.iter().enumerate() {
            for i in 0..resid.nrows() {
                resid[(i, j)] -= v[(i, j)] * m;
            }
        }
        let n = phi.nrows() as f64;
        let ok = lu
            .solve(&resid)
            .is_some_and(|e| e.norm() <= MODAL_SIM_TOL * phi.norm() * n.sqrt());
        if !ok || mu.iter().any(|m| !(m.re.is_finite() && m.im.is_finite())) {
            return None;
        }
        // The kept eigenvalues with their weights: a real one, or the first of an exact
        // conjugate pair (weight 2; its partner dropped).
        let keep: Vec<(usize, f64)> = super::linalg::conjugate_terms(eig.values())
            .into_iter()
            .map(|(k, pair)| (k, if pair { 2.0 } else { 1.0 }))
            .collect();
        let kept = keep.len();
        Some(Propagation::Modal {
            ga: SplitRows::of_columns(&lu.solve_real(&disc.ga)?, &keep),
            gb: SplitRows::of_columns(&lu.solve_real(&disc.gb)?, &keep),
            gr: SplitRows::of_columns(&lu.solve_real(&disc.gr)?, &keep),
            hv: SplitRows::of_rows(&rc(&dl.h, v), &keep),
            cv: SplitRows::of_rows(&rc(&dl.c_y, v), &keep),
            z_re: vec![vec![0.0; kept]; cases],
            z_im: vec![vec![0.0; kept]; cases],
            mu_re: keep.iter().map(|&(i, _)| mu[i].re).collect(),
            mu_im: keep.iter().map(|&(i, _)| mu[i].im).collect(),
        })
    }

    /// `(H·x, C_y·x)` of every delay into `hx` (m×cases) and `cx` (p×cases).
    fn observe(&self, dl: &DelayedLoop, hx: &mut DMatrix<f64>, cx: &mut DMatrix<f64>) {
        match self {
            Propagation::Dense { x, .. } => {
                hx.gemm(1.0, &dl.h, x, 0.0);
                cx.gemm(1.0, &dl.c_y, x, 0.0);
            }
            Propagation::Modal {
                hv, cv, z_re, z_im, ..
            } => {
                for (j, (zr, zi)) in z_re.iter().zip(z_im).enumerate() {
                    for r in 0..hx.nrows() {
                        hx[(r, j)] = hv.re_dot(r, zr, zi);
                    }
                    for r in 0..cx.nrows() {
                        cx[(r, j)] = cv.re_dot(r, zr, zi);
                    }
                }
            }
        }
    }

    /// `x ← Φx + Γ_a u_d + Γ_b u_d1 + Γ_r r` (r = 1) for every delay.
    fn advance(&mut self, ud: &DMatrix<f64>, ud1: &DMatrix<f64>) {
        match self {
            Propagation::Dense { disc, x, next } => {
                // The inputs' terms first, then Φx column by column of Φ (an axpy into every
                // delay's state: Φ is streamed once per sample).
                let nb = disc.phi.nrows();
                next.gemm(1.0, &disc.ga, ud, 0.0);
                next.gemm(1.0, &disc.gb, ud1, 1.0);
                for mut col in next.column_iter_mut() {
                    col += disc.gr.column(0);
                }
                let (xs, out) = (x.as_slice(), next.as_mut_slice());
                for (kk, col) in disc.phi.as_slice().chunks_exact(nb).enumerate() {
                    for j in 0..ud.ncols() {
                        let a = xs[j * nb + kk];
                        if a != 0.0 {
                            for (o, c) in out[j * nb..(j + 1) * nb].iter_mut().zip(col) {
                                *o += a * c;
                            }
                        }
                    }
                }
                std::mem::swap(x, next);
            }
            Propagation::Modal {
                mu_re,
                mu_im,
                ga,
                gb,
                gr,
                z_re,
                z_im,
                ..
            } => {
                for (j, (zr, zi)) in z_re.iter_mut().zip(z_im.iter_mut()).enumerate() {
                    // z ← μ z + Γ_r (one pass), then each input's column (one pass each).
                    for ((((r, i), (mr, mi)), gre), gim) in zr
                        .iter_mut()
                        .zip(zi.iter_mut())
                        .zip(mu_re.iter().zip(mu_im.iter()))
                        .zip(&gr.re[0])
                        .zip(&gr.im[0])
                    {
                        let (a, b) = (*r, *i);
                        *r = mr * a - mi * b + gre;
                        *i = mr * b + mi * a + gim;
                    }
                    for q in 0..ud.nrows() {
                        let (a, b) = (ud[(q, j)], ud1[(q, j)]);
                        if a == 0.0 && b == 0.0 {
                            continue;
                        }
                        for (((r, i), (ar, ai)), (br, bi)) in zr
                            .iter_mut()
                            .zip(zi.iter_mut())
                            .zip(ga.re[q].iter().zip(&ga.im[q]))
                            .zip(gb.re[q].iter().zip(&gb.im[q]))
                        {
                            *r += ar * a + br * b;
                            *i += ai * a + bi * b;
                        }
                    }
                }
            }
        }
    }
}

/// A delayed simulation's time grid: Δt and the horizon positive, fewer than 10⁷ samples.
fn check_grid(t_final_s: f64, dt_s: f64) -> CoreResult<()> {
    if dt_s > 0.0 && t_final_s > 0.0 && t_final_s / dt_s < 1e7 {
        Ok(())
    } else {
        Err(numerical(
            "delayed step response",
            format!("invalid time grid: t_final {t_final_s} s, dt {dt_s} s"),
        ))
    }
}

impl DelayedLoop {
    /// A plant `(A, B, C_fb, D_fb)` (feedback outputs) with outputs `(C_y, D_y)` shown, under a
    /// dynamic output-feedback law `ξ̇ = A_k ξ + B_k y_fb`, `u = C_k ξ + D_k y_fb + N r`
    /// (`controller = (A_k, B_k, C_k, D_k)`; the sign of the feedback is in it).
    pub fn output_feedback(
        plant_fb: &StateSpace,
        c_y: &DMatrix<f64>,
        d_y: &DMatrix<f64>,
        controller: &StateSpace,
        n: &DMatrix<f64>,
    ) -> CoreResult<Self> {
        let (nx, m) = (plant_fb.n_states(), plant_fb.n_inputs());
        let nk = controller.n_states();
        let p_fb = plant_fb.n_outputs();
        if controller.n_inputs() != p_fb
            || controller.n_outputs() != m
            || n.nrows() != m
            || n.ncols() != 1
            || c_y.ncols() != nx
            || d_y.ncols() != m
            || d_y.nrows() != c_y.nrows()
        {
            return Err(CoreError::Dimension {
                what: "delayed loop".into(),
                expected: format!("controller {p_fb}→{m}, N {m}×1, C_y p×{nx}, D_y p×{m}"),
                got: format!(
                    "controller {}→{}, N {}×{}, C_y {}×{}, D_y {}×{}",
                    controller.n_inputs(),
                    controller.n_outputs(),
                    n.nrows(),
                    n.ncols(),
                    c_y.nrows(),
                    c_y.ncols(),
                    d_y.nrows(),
                    d_y.ncols()
                ),
            });
        }
        let big = nx + nk;
        let mut f = DMatrix::zeros(big, big);
        f.view_mut((0, 0), (nx, nx)).copy_from(&plant_fb.a);
        f.view_mut((nx, 0), (nk, nx))
            .copy_from(&(&controller.b * &plant_fb.c));
        f.view_mut((nx, nx), (nk, nk)).copy_from(&controller.a);
        let mut g = DMatrix::zeros(big, m);
        g.view_mut((0, 0), (nx, m)).copy_from(&plant_fb.b);
        g.view_mut((nx, 0), (nk, m))
            .copy_from(&(&controller.b * &plant_fb.d));
        let mut h = DMatrix::zeros(m, big);
        h.view_mut((0, 0), (m, nx))
            .copy_from(&(&controller.d * &plant_fb.c));
        h.view_mut((0, nx), (m, nk)).copy_from(&controller.c);
        let mut cy = DMatrix::zeros(c_y.nrows(), big);
        cy.view_mut((0, 0), (c_y.nrows(), nx)).copy_from(c_y);
        Ok(DelayedLoop {
            f,
            g,
            e: DMatrix::zeros(big, 1),
            h,
            j: &controller.d * &plant_fb.d,
            n: n.clone(),
            c_y: cy,
            d_y: d_y.clone(),
        })
    }

    /// `(Φ, Γ_a, Γ_b, Γ_r)` for step `dt_s` ([`Discretized`]; Van Loan's block exponential
    /// with a ramp input).
    ///
    /// # Errors
    /// The exponential overflows.
    pub fn discretized(&self, dt_s: f64) -> CoreResult<Discretized> {
        let (nb, m) = (self.f.nrows(), self.g.ncols());
        let size = nb + 2 * m + 1;
        let mut blk = DMatrix::zeros(size, size);
        blk.view_mut((0, 0), (nb, nb)).copy_from(&(&self.f * dt_s));
        blk.view_mut((0, nb), (nb, m)).copy_from(&(&self.g * dt_s));
        blk.view_mut((0, nb + 2 * m), (nb, 1))
            .copy_from(&(&self.e * dt_s));
        for i in 0..m {
            blk[(nb + i, nb + m + i)] = 1.0;
        }
        let ex = blk.exp();
        if ex.iter().any(|v| !v.is_finite()) {
            return Err(numerical("delayed loop (matrix exponential)", "overflow"));
        }
        let g0 = ex.view((0, nb), (nb, m)).into_owned();
        let g1 = ex.view((0, nb + m), (nb, m)).into_owned();
        Ok(Discretized {
            dt_s,
            phi: ex.view((0, 0), (nb, nb)).into_owned(),
            ga: &g0 - &g1,
            gb: g1,
            gr: ex.view((0, nb + 2 * m), (nb, 1)).into_owned(),
        })
    }

    /// The sample time the delay `tau_s` is simulated with at step `dt_s` (shortened to τ when
    /// 0 < τ < Δt).
    pub fn sample_time(tau_s: f64, dt_s: f64) -> f64 {
        Self::line(tau_s, dt_s).2
    }

    /// The order of [`DelayedLoop::growth_rate`]'s companion matrix for delay `tau_s` > 0 at
    /// step `dt_s`: the loop's states plus the inputs × (delay steps + 1).
    pub fn growth_order(&self, tau_s: f64, dt_s: f64) -> usize {
        self.f.nrows() + self.g.ncols() * (Self::line(tau_s, dt_s).0 + 1)
    }

    /// `known`'s discretization at `dt_s` (the same bits), or a new one.
    fn discretized_from<'a>(
        &self,
        dt_s: f64,
        known: &'a [Discretized],
    ) -> CoreResult<Cow<'a, Discretized>> {
        match known.iter().find(|d| d.dt_s.to_bits() == dt_s.to_bits()) {
            Some(d) if d.phi.nrows() == self.f.nrows() => Ok(Cow::Borrowed(d)),
            _ => Ok(Cow::Owned(self.discretized(dt_s)?)),
        }
    }

    /// Whole steps and fraction of the delay for step `dt` (a step shortened to τ when
    /// 0 < τ < Δt, so that the line is at least one step long).
    fn line(tau_s: f64, dt_s: f64) -> (usize, f64, f64) {
        if tau_s > 0.0 && tau_s < dt_s {
            return (1, 0.0, tau_s);
        }
        let x = tau_s / dt_s;
        let d = (x + 1e-9).floor();
        let frac = (x - d).max(0.0);
        (d as usize, frac, dt_s)
    }

    /// The response of every output to a unit step command with delay `tau_s` at the plant
    /// input, over `[0, t_final_s]` with step `dt_s` (shortened to τ when 0 < τ < Δt).
    pub fn step(&self, tau_s: f64, t_final_s: f64, dt_s: f64) -> CoreResult<StepResponse> {
        if !(tau_s >= 0.0 && tau_s.is_finite()) {
            return Err(numerical(
                "delayed step response",
                format!("invalid delay {tau_s} s"),
            ));
        }
        check_grid(t_final_s, dt_s)?;
        if tau_s == 0.0 {
            return step_response(&self.undelayed()?, 0, t_final_s, dt_s);
        }
        let mut r = self.simulate_by(&[tau_s], t_final_s, dt_s, true, &[])?;
        r.pop()
            .ok_or_else(|| numerical("delayed step response", "no response simulated"))
    }

    /// [`DelayedLoop::step`] for several `(τ, t_final)` runs (the responses in their order).
    /// The runs that share a sample time and a horizon share one discretization and are
    /// simulated in lockstep: each sample's state update serves all their states (at 192 states
    /// the update is the cost; Φ is read once per sample instead of once per delay, and the
    /// matrix exponential is formed once).
    pub fn steps(&self, runs_s: &[(f64, f64)], dt_s: f64) -> CoreResult<Vec<StepResponse>> {
        self.steps_with(runs_s, dt_s, &[])
    }

    /// [`DelayedLoop::steps`] with discretizations already formed (`known`, matched by
    /// sample time; the others are formed here).
    pub fn steps_with(
        &self,
        runs_s: &[(f64, f64)],
        dt_s: f64,
        known: &[Discretized],
    ) -> CoreResult<Vec<StepResponse>> {
        let mut out: Vec<Option<StepResponse>> = vec![None; runs_s.len()];
        // (sample time, horizon) → the runs simulated together.
        let mut groups: Vec<((f64, f64), Vec<usize>)> = Vec::new();
        for (i, &(tau_s, t_final_s)) in runs_s.iter().enumerate() {
            if tau_s == 0.0 || !(tau_s > 0.0 && tau_s.is_finite()) {
                out[i] = Some(self.step(tau_s, t_final_s, dt_s)?);
                continue;
            }
            let key = (Self::line(tau_s, dt_s).2, t_final_s);
            match groups.iter_mut().find(|g| g.0 == key) {
                Some(g) => g.1.push(i),
                None => groups.push((key, vec![i])),
            }
        }
        for ((_, t_final_s), idx) in groups {
            let taus: Vec<f64> = idx.iter().map(|&i| runs_s[i].0).collect();
            let rs = self.simulate_by(&taus, t_final_s, dt_s, true, known)?;
            for (i, r) in idx.into_iter().zip(rs) {
                out[i] = Some(r);
            }
        }
        out.into_iter()
            .map(|r| {
                r.ok_or_else(|| numerical("delayed step response", "a delay was not simulated"))
            })
            .collect()
    }

    /// Whether the simulations at sample time `dt` use the modal state update (F's basis
    /// passed [`MODAL_SIM_TOL`]).
    #[cfg(test)]
    pub(crate) fn simulates_modally(&self, dt: f64) -> bool {
        self.discretized(dt).is_ok_and(|d| {
            matches!(
                Propagation::new(self, &d, 1, true),
                Propagation::Modal { .. }
            )
        })
    }

    /// The delayed responses at `taus_s` (all > 0, one sample time) over one horizon, in
    /// lockstep, with the modal state update allowed or not (`modal`; the test of the modal
    /// path compares the two) and discretizations already formed (`known`).
    pub(crate) fn simulate_by(
        &self,
        taus_s: &[f64],
        t_final_s: f64,
        dt_s: f64,
        modal: bool,
        known: &[Discretized],
    ) -> CoreResult<Vec<StepResponse>> {
        check_grid(t_final_s, dt_s)?;
        let lines: Vec<(usize, f64, f64)> = taus_s.iter().map(|&t| Self::line(t, dt_s)).collect();
        let Some(&(_, _, dt)) = lines.first() else {
            return Ok(Vec::new());
        };
        let (m, p) = (self.g.ncols(), self.c_y.nrows());
        let cases = lines.len();
        let disc = self.discretized_from(dt, known)?;
        let mut state = Propagation::new(self, &disc, cases, modal);
        let steps = (t_final_s / dt).round() as usize;
        let time_s: Vec<f64> = (0..=steps).map(|k| k as f64 * dt).collect();
        let mut outputs = vec![vec![Vec::with_capacity(steps + 1); p]; cases];
        // The delay lines: u_hist[j][k·m..(k+1)·m] = u_k of delay j (u_k = 0 for k < 0).
        let mut u_hist: Vec<Vec<f64>> = vec![Vec::with_capacity(m * (steps + 1)); cases];
        // u((k − d − f)Δt), linear between the samples, into column j of `out`.
        let delayed = |hist: &[f64], (d, frac, _): (usize, f64, f64), k: i64, out: &mut [f64]| {
            let at = |i: i64, q: usize| {
                if i < 0 {
                    0.0
                } else {
                    hist.get(i as usize * m + q).copied().unwrap_or(0.0)
                }
            };
            let i = k - d as i64;
            for (q, o) in out.iter_mut().enumerate() {
                *o = if frac == 0.0 {
                    at(i, q)
                } else {
                    at(i, q) * (1.0 - frac) + at(i - 1, q) * frac
                };
            }
        };
        let n_r = self.n.column(0);
        let mut ud = DMatrix::<f64>::zeros(m, cases);
        let mut ud1 = DMatrix::<f64>::zeros(m, cases);
        let (mut hx, mut cx) = (DMatrix::zeros(m, cases), DMatrix::zeros(p, cases));
        for k in 0..=steps {
            let k = k as i64;
            for (j, col) in ud.as_mut_slice().chunks_exact_mut(m.max(1)).enumerate() {
                delayed(&u_hist[j], lines[j], k, col);
            }
            state.observe(self, &mut hx, &mut cx);
            // u = H x + J u_d + N r, y = C_y x + D_y u_d.
            hx.gemm(1.0, &self.j, &ud, 1.0);
            cx.gemm(1.0, &self.d_y, &ud, 1.0);
            for j in 0..cases {
                for (i, out) in outputs[j].iter_mut().enumerate() {
                    out.push(cx[(i, j)]);
                }
                for q in 0..m {
                    u_hist[j].push(hx[(q, j)] + n_r[q]);
                }
            }
            // d ≥ 1, so u_d at the next sample only needs samples up to u_k.
            for (j, col) in ud1.as_mut_slice().chunks_exact_mut(m.max(1)).enumerate() {
                delayed(&u_hist[j], lines[j], k + 1, col);
            }
            state.advance(&ud, &ud1);
        }
        Ok(outputs
            .into_iter()
            .map(|outputs| StepResponse {
                time_s: time_s.clone(),
                outputs,
            })
            .collect())
    }

    /// The loop without delay as one system from the command r to the outputs:
    /// `u = (I − J)⁻¹(H X + N r)`.
    pub fn undelayed(&self) -> CoreResult<StateSpace> {
        let m = self.g.ncols();
        let inv = (DMatrix::<f64>::identity(m, m) - &self.j)
            .try_inverse()
            .ok_or_else(|| numerical("delayed loop", "I − J is singular (loop not well posed)"))?;
        let uh = &inv * &self.h;
        let un = &inv * &self.n;
        StateSpace::new(
            &self.f + &self.g * &uh,
            &self.e + &self.g * &un,
            &self.c_y + &self.d_y * &uh,
            Some(&self.d_y * &un),
        )
    }

    /// The growth rate (1/s) of the discretized delay system for delay `tau_s` and step `dt_s`:
    /// ln ρ(M)/Δt with M the companion matrix on `[X_k, u_{k−1}, …, u_{k−d−1}]` (positive:
    /// unstable).
    pub fn growth_rate(&self, tau_s: f64, dt_s: f64) -> CoreResult<f64> {
        self.growth_rate_with(tau_s, dt_s, &[])
    }

    /// [`DelayedLoop::growth_rate`] with discretizations already formed (`known`, matched by
    /// sample time).
    pub fn growth_rate_with(
        &self,
        tau_s: f64,
        dt_s: f64,
        known: &[Discretized],
    ) -> CoreResult<f64> {
        let (d, frac, dt) = Self::line(tau_s, dt_s);
        if d == 0 {
            return Err(numerical(
                "delayed growth rate",
                "the delay must be positive",
            ));
        }
        let disc = self.discretized_from(dt, known)?;
        let (phi, ga, gb) = (&disc.phi, &disc.ga, &disc.gb);
        let (nb, m) = (self.f.nrows(), self.g.ncols());
        // Slots: X (nb), then u_{k-1}, ..., u_{k-L} with L = d + 1.
        let lag = d + 1;
        let size = nb + m * lag;
        let slot = |i: usize| nb + m * (i - 1); // u_{k-i}, i = 1..=lag
                                                // u_d(k) = (1-f) u_{k-d} + f u_{k-d-1}; u_d(k+1) = (1-f) u_{k+1-d} + f u_{k-d}.
                                                // u_k = H X_k + J u_d(k). Express every term through the state.
                                                // Row block of u_k (as a map from the state), length `size`:
        let mut ud_k = DMatrix::<f64>::zeros(m, size);
        let eye = DMatrix::<f64>::identity(m, m);
        let add = |mat: &mut DMatrix<f64>, i: usize, coef: f64| {
            let mut v = mat.view_mut((0, slot(i)), (m, m));
            v += &eye * coef;
        };
        add(&mut ud_k, d, 1.0 - frac);
        if frac > 0.0 {
            add(&mut ud_k, d + 1, frac);
        }
        let mut u_k = &self.j * &ud_k;
        {
            let mut v = u_k.view_mut((0, 0), (m, nb));
            v += &self.h;
        }
        // u_d(k+1): (1-f) u_{k+1-d} + f u_{k-d}; u_{k+1-d} is u_k when d = 1.
        let mut ud_k1 = DMatrix::<f64>::zeros(m, size);
        if d == 1 {
            ud_k1 += &u_k * (1.0 - frac);
        } else {
            add(&mut ud_k1, d - 1, 1.0 - frac);
        }
        if frac > 0.0 {
            add(&mut ud_k1, d, frac);
        }
        let mut t = DMatrix::<f64>::zeros(size, size);
        // X_{k+1} = Φ X_k + Γa u_d(k) + Γb u_d(k+1)
        let mut xrow = ga * &ud_k + gb * &ud_k1;
        {
            let mut v = xrow.view_mut((0, 0), (nb, nb));
            v += phi;
        }
        t.view_mut((0, 0), (nb, size)).copy_from(&xrow);
        // new u_{(k+1)-1} = u_k
        t.view_mut((slot(1), 0), (m, size)).copy_from(&u_k);
        // shift: new u_{(k+1)-i} = u_{k-(i-1)}
        for i in 2..=lag {
            for r in 0..m {
                t[(slot(i) + r, slot(i - 1) + r)] = 1.0;
            }
        }
        let lams = super::linalg::eig(&t)?;
        let rho = lams.iter().map(|x| x.norm()).fold(0.0, f64::max);
        Ok(rho.ln() / dt)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The channel loops the margins use (from the MIMO loop's samples) equal the state-space
    /// channel loops evaluated directly, on a 2×2 loop with cross-coupling and feedthrough.
    #[test]
    fn sampled_channels_equal_the_state_space_channel_loops() {
        let l = StateSpace::new(
            DMatrix::from_row_slice(3, 3, &[-1.0, 2.0, 0.0, -2.0, -0.5, 0.3, 0.0, 0.4, -3.0]),
            DMatrix::from_row_slice(3, 2, &[1.0, 0.2, 0.0, 1.0, 0.5, -0.7]),
            DMatrix::from_row_slice(2, 3, &[0.8, -0.3, 0.1, 0.2, 1.1, -0.4]),
            Some(DMatrix::from_row_slice(2, 2, &[0.1, 0.05, -0.2, 0.3])),
        )
        .unwrap();
        let w: Vec<f64> = (0..60)
            .map(|i| 10f64.powf(-2.0 + i as f64 / 15.0))
            .collect();
        let sl = Sampled::new(&LoopEvaluator::new(&l), &w);
        for i in 0..2 {
            let reference = FreqEvaluator::new_sweep(&loop_at_channel(&l, i).unwrap());
            let ch = sl.channel(i);
            for (k, &wk) in w.iter().enumerate() {
                let want = reference.eval(C64::new(0.0, wk)).unwrap()[(0, 0)];
                let got = ch.l[k].as_ref().unwrap()[(0, 0)];
                assert!(
                    (got - want).norm() <= 1e-12 * (1.0 + want.norm()),
                    "channel {i} at {wk} rad/s: {got} vs {want}"
                );
                let at = ch.at(wk).unwrap()[(0, 0)];
                assert!((at - want).norm() <= 1e-12 * (1.0 + want.norm()));
            }
        }
    }

    fn siso(a: f64, b: f64, c: f64, d: f64) -> StateSpace {
        StateSpace::new(
            DMatrix::from_element(1, 1, a),
            DMatrix::from_element(1, 1, b),
            DMatrix::from_element(1, 1, c),
            Some(DMatrix::from_element(1, 1, d)),
        )
        .unwrap()
    }

    #[test]
    fn first_order_delay_margin_is_analytic() {
        // L = k/(s + 1), k = 2: |L| = 1 at ω = √3, arg L = −atan √3 = −π/3;
        // τ = ((−π/3 − π) mod 2π)/√3 = (2π/3)/√3.
        let l = siso(-1.0, 1.0, 2.0, 0.0);
        let w: Vec<f64> = (0..400)
            .map(|i| 10f64.powf(-2.0 + i as f64 / 100.0))
            .collect();
        let mm = loop_margins(&l, &w, true).unwrap().unwrap();
        let tau = mm.delay.tau_s.unwrap();
        let exact = (2.0 * PI / 3.0) / 3f64.sqrt();
        assert!((tau - exact).abs() < 1e-10 * exact, "{tau} vs {exact}");
        assert!((mm.delay.freq_rad_s.unwrap() - 3f64.sqrt()).abs() < 1e-10);
        let pm = mm.loop_at_a_time[0].phase_margin_deg.unwrap();
        assert!((pm - 120.0).abs() < 1e-8, "{pm}");
        // S − 1/2 = (1 − L)/(2(1 + L)) = (s − 1)/(2(s + 3)): peak 1/2 at ω → ∞, α = 2.
        assert!((mm.disk.alpha - 2.0).abs() < 1e-6, "{}", mm.disk.alpha);
    }

    #[test]
    fn near_miss_pair_between_grid_points_is_found() {
        // f dips below zero only inside (1.0, 1.1) between the samples 0.9, 1.1.
        let f = |w: f64| (w - 1.05).powi(2) - 1e-4;
        let w = [0.8, 0.9, 1.1, 1.2];
        let v: Vec<f64> = w.iter().map(|&x| f(x)).collect();
        let r = sign_roots(&w, &v, &f);
        assert_eq!(r.len(), 2, "{r:?}");
        assert!(
            (r[0] - 1.04).abs() < 1e-9 && (r[1] - 1.06).abs() < 1e-9,
            "{r:?}"
        );
    }

    #[test]
    fn mu_closed_form_matches_a_scan_over_d() {
        let m = CMatrix::from_row_slice(
            2,
            2,
            &[
                C64::new(0.3, -0.2),
                C64::new(1.5, 0.7),
                C64::new(-0.1, 0.4),
                C64::new(0.8, 0.1),
            ],
        );
        let mut best = f64::INFINITY;
        for i in 0..=4000 {
            let d = 10f64.powf(-4.0 + 8.0 * i as f64 / 4000.0);
            let mut s = m.clone();
            s[(0, 1)] *= d;
            s[(1, 0)] /= d;
            best = best.min(super::super::linalg::sigma_max(&s));
        }
        let mu = mu_upper(&m);
        assert!(
            mu <= best * (1.0 + 1e-12) && mu >= best * (1.0 - 1e-5),
            "{mu} {best}"
        );
    }
}
