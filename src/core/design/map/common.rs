//! Loop numerics shared by both designs, twin of `shaders/map_common.wgsl` (which mirrors
//! them in `f32`): the best grid local minima of σ and of the τ bound ([`best_local_minima`]),
//! their refinement by Brent's method in ln ω (Brent 1973,
//! [`crate::core::lti::robustness::brent_log`]; the shaders use golden section), the
//! per-point light-mode minima ([`light_mode_minima`]), the point summary ([`finish_point`])
//! and the exact common-delay margin of a 2×2 loop ([`delay_margin_2x2`]).
//!
//! **Exact common-delay margin.** On the map's frequency set, the eigenvalues of the 2×2 loop
//! `L(jω)` in closed form; the margin is the smallest `τ = ((arg λ − π) mod 2π)/ω` over the
//! frequencies where an eigenvalue crosses |λ| = 1, the sign changes (and near misses) of
//! `h(ω) = Π(|λᵢ|² − 1)` bisected in ln ω — the method and the code of
//! [`crate::core::lti::margins`] ([`crate::core::lti::margins::common_delay_of`]). Classical:
//! `L = K·G` from the `G(jω)` table and [`super::ClassicalMapData::eval`]; model following:
//! `L = K(jω)·G(jω)` with the LTR compensator, evaluated as for σ. It costs about as much CPU
//! time per classical point as everything else together (figures in the README), so
//! [`super::MapSpec::delay_margin`] can turn it off. The GPU shaders (`f32`) do not compute
//! it: the classical GPU map gets it in `f64` on the CPU in its touch-up pass when the spec
//! asks (it needs only the precomputed `G(jω)` table); the model-following GPU map leaves it
//! out ([`super::DesignMap::has_delay_margin`] false), since it would need a CPU sweep of the
//! compensator per point. The CPU path, the app's, has it.

use super::{MapPoint, MAX_REFINE, REFINE_WITHIN};
use crate::core::design::plant::modes;
use crate::core::lti::linalg::C64;
use crate::core::lti::margins::{common_delay_of, eigenvalues_2x2};
use crate::core::lti::poly::damping;
use crate::core::lti::robustness::{brent_log, refined_min, tau_bound};

pub(super) fn to4<T: nalgebra::Scalar + Copy>(m: &nalgebra::DMatrix<T>) -> [T; 4] {
    [m[(0, 0)], m[(0, 1)], m[(1, 0)], m[(1, 1)]]
}

pub(super) fn det4(m: &[C64; 4]) -> C64 {
    m[0] * m[3] - m[1] * m[2]
}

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
pub(super) fn summarise(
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
