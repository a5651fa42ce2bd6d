//! Frequency responses on grids that never step over a lightly damped mode.
//!
//! The grid ([`adaptive_grid`]) is logarithmic between `omega_min` and `omega_max`, plus, for
//! each pole or zero with natural frequency ωn in range and damping ζ < 0.5, a dense cluster
//! `ωn·(1 + k·ζ/4)`, k = −12…12 (the half-power width of a resonance is ≈ 2ζωn, so the peak
//! and the ±180° phase swing are each resolved by ~8 points). Phase is unwrapped along the grid
//! (jumps over 180° are taken modulo 360°, as in `numpy.unwrap`), stored in radians.

use super::linalg::C64;
use super::poly::damping;
use super::statespace::{FreqEvaluator, StateSpace};
use crate::core::error::CoreResult;

/// Default frequency range of the studio's plots (rad/s).
pub const OMEGA_RANGE_RAD_S: (f64, f64) = (0.01, 100.0);

/// A logarithmic grid of `n` points from `omega_min` to `omega_max` (both included).
///
/// The last grid made on this thread is kept: sweeps ask for the same base grid after every
/// slider move, and its `n` calls of `powf` cost more than the copy.
pub fn log_grid(omega_min: f64, omega_max: f64, n: usize) -> Vec<f64> {
    if n < 2 {
        return vec![omega_min];
    }
    let key = (omega_min.to_bits(), omega_max.to_bits(), n);
    let cached = LAST_GRID.with(|c| {
        c.borrow()
            .as_ref()
            .and_then(|(k, g)| (*k == key).then(|| g.clone()))
    });
    if let Some(g) = cached {
        return g;
    }
    let (l0, l1) = (omega_min.log10(), omega_max.log10());
    let g: Vec<f64> = (0..n)
        .map(|k| 10f64.powf(l0 + (l1 - l0) * k as f64 / (n - 1) as f64))
        .collect();
    LAST_GRID.with(|c| *c.borrow_mut() = Some((key, g.clone())));
    g
}

type GridKey = (u64, u64, usize);

thread_local! {
    /// The last grid [`log_grid`] made on this thread, with its arguments.
    static LAST_GRID: std::cell::RefCell<Option<(GridKey, Vec<f64>)>> =
        const { std::cell::RefCell::new(None) };
}

/// A logarithmic grid refined near every lightly damped root in `features` (poles and zeros).
pub fn adaptive_grid(omega_min: f64, omega_max: f64, n_base: usize, features: &[C64]) -> Vec<f64> {
    let base = log_grid(omega_min, omega_max, n_base);
    let mut extra = Vec::new();
    for &r in features {
        let (zeta, wn) = damping(r);
        if r.im < 0.0 {
            continue; // each pair once
        }
        if !(wn > omega_min && wn < omega_max) || zeta.abs() >= 0.5 {
            continue;
        }
        let width = zeta.abs().max(1e-4) / 4.0;
        for k in -12..=12 {
            let v = wn * (1.0 + k as f64 * width);
            if v > omega_min && v < omega_max {
                extra.push(v);
            }
        }
    }
    // The base grid is sorted: sort the few cluster points and merge (the same sorted list as
    // sorting everything, without re-sorting the base).
    extra.sort_by(f64::total_cmp);
    if !base.windows(2).all(|p| p[0] <= p[1]) {
        // A reversed or degenerate range: sort everything.
        let mut w: Vec<f64> = base.into_iter().chain(extra).collect();
        w.sort_by(f64::total_cmp);
        w.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * b.abs());
        return w;
    }
    let mut w = Vec::with_capacity(base.len() + extra.len());
    let (mut i, mut j) = (0, 0);
    while i < base.len() || j < extra.len() {
        let take_base = j == extra.len()
            || (i < base.len() && base[i].total_cmp(&extra[j]) != std::cmp::Ordering::Greater);
        if take_base {
            w.push(base[i]);
            i += 1;
        } else {
            w.push(extra[j]);
            j += 1;
        }
    }
    w.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * b.abs());
    w
}

/// A SISO frequency response.
#[derive(Clone, Debug, PartialEq)]
pub struct FrequencyResponse {
    /// Frequencies (rad/s).
    pub omega_rad_s: Vec<f64>,
    /// Complex response G(jω).
    pub response: Vec<C64>,
    /// Magnitude (dB).
    pub magnitude_db: Vec<f64>,
    /// Unwrapped phase (rad).
    pub phase_rad: Vec<f64>,
}

impl FrequencyResponse {
    /// Builds magnitude and unwrapped phase from complex samples.
    pub fn from_samples(omega_rad_s: Vec<f64>, response: Vec<C64>) -> Self {
        let magnitude_db = response.iter().map(|g| magnitude_db(*g)).collect();
        let phase_rad = unwrapped_phase(&response);
        FrequencyResponse {
            omega_rad_s,
            response,
            magnitude_db,
            phase_rad,
        }
    }

    /// Phase in degrees (for display).
    pub fn phase_deg(&self) -> Vec<f64> {
        self.phase_rad.iter().map(|p| p.to_degrees()).collect()
    }
}

/// `20·log10|g|` (dB), as `(10/ln 10)·ln|g|²` where `|g|²` is a normal number (no `hypot`; `ln`
/// is about twice as fast as `log10` here, within 1 ulp of it), else through `|g|` (no overflow
/// or underflow).
pub fn magnitude_db(g: C64) -> f64 {
    const DB_PER_NEPER2: f64 = 10.0 / std::f64::consts::LN_10;
    let n2 = g.norm_sqr();
    if n2.is_normal() && n2 < 1e300 {
        DB_PER_NEPER2 * n2.ln()
    } else {
        20.0 * g.norm().log10()
    }
}

/// Unwrapped phase (rad) of complex samples, equal to [`unwrap_phase`] of their `arg`s.
///
/// Each step adds the principal angle of `g_k·ḡ_{k−1}`, which is the wrapped difference of the
/// two `arg`s; small step angles (|tan| ≤ 1/20, the usual case on a dense grid) come from the
/// arctangent series to degree 15 (truncation below 1e-19 relative) instead of `atan2`. Every
/// 32nd sample is re-anchored on its own `arg`, so rounding cannot accumulate; steps whose
/// product would under- or overflow use the difference of the `arg`s.
pub fn unwrapped_phase(g: &[C64]) -> Vec<f64> {
    use std::f64::consts::PI;
    let mut out = Vec::with_capacity(g.len());
    let Some(first) = g.first() else {
        return out;
    };
    let mut u = first.arg();
    out.push(u);
    for k in 1..g.len() {
        let (a, b) = (g[k], g[k - 1]);
        if k % 32 == 0 {
            // Re-anchor: the sample's own arg plus the multiple of 2π nearest the running value.
            let p = a.arg();
            let d = wrap(p - b.arg());
            let predicted = u + d;
            u = p + 2.0 * PI * ((predicted - p) / (2.0 * PI)).round();
            out.push(u);
            continue;
        }
        let r = a * b.conj();
        let n2 = r.norm_sqr();
        let d = if !(n2.is_normal() && n2 < 1e300) {
            wrap(a.arg() - b.arg())
        } else if r.re > 0.0 && r.im.abs() <= 0.05 * r.re {
            small_atan(r.im / r.re)
        } else {
            r.arg()
        };
        u += d;
        out.push(u);
    }
    out
}

/// `x` brought into (−π, π] (for differences of two `arg`s, |x| < 2π).
fn wrap(x: f64) -> f64 {
    use std::f64::consts::PI;
    if x > PI {
        x - 2.0 * PI
    } else if x <= -PI {
        x + 2.0 * PI
    } else {
        x
    }
}

/// `atan t` for |t| ≤ 1/20: the series t − t³/3 + … − t¹⁵/15 (next term < 2.6e-22·|t|).
#[inline]
fn small_atan(t: f64) -> f64 {
    let t2 = t * t;
    let c = [
        1.0,
        -1.0 / 3.0,
        1.0 / 5.0,
        -1.0 / 7.0,
        1.0 / 9.0,
        -1.0 / 11.0,
        1.0 / 13.0,
        -1.0 / 15.0,
    ];
    let mut acc = c[7];
    for &ck in c[..7].iter().rev() {
        acc = acc * t2 + ck;
    }
    t * acc
}

/// Unwraps a phase sequence (rad): successive differences are brought into (−π, π].
pub fn unwrap_phase(p: &[f64]) -> Vec<f64> {
    let mut out = Vec::with_capacity(p.len());
    let mut offset = 0.0;
    for (k, &v) in p.iter().enumerate() {
        if k > 0 {
            let prev = p[k - 1];
            let d = v - prev;
            if d > std::f64::consts::PI {
                offset -= 2.0 * std::f64::consts::PI;
            } else if d < -std::f64::consts::PI {
                offset += 2.0 * std::f64::consts::PI;
            }
        }
        out.push(v + offset);
    }
    out
}

/// Frequency responses of every output of `sys` from input `inp` on the grid `omega_rad_s`.
pub fn responses_from_input(
    sys: &StateSpace,
    inp: usize,
    omega_rad_s: &[f64],
) -> CoreResult<Vec<FrequencyResponse>> {
    responses_of(&FreqEvaluator::new_sweep(sys), inp, omega_rad_s)
}

/// [`responses_from_input`] through an evaluator built once ([`FreqEvaluator::new_sweep`]), so
/// a new grid costs O(n) per frequency and output, not another eigen-decomposition.
pub fn responses_of(
    ev: &FreqEvaluator,
    inp: usize,
    omega_rad_s: &[f64],
) -> CoreResult<Vec<FrequencyResponse>> {
    let p = ev.feedthrough().nrows();
    // Runs of frequencies side by side ([`crate::core::par`]), each sample G(jω)'s column.
    let columns = crate::core::par::map_in_runs(omega_rad_s, crate::core::par::SAMPLE_RUN, &|&w| {
        ev.eval(C64::new(0.0, w))
            .map(|g| (0..p).map(|i| g[(i, inp)]).collect::<Vec<C64>>())
    });
    let mut samples = vec![Vec::with_capacity(omega_rad_s.len()); p];
    for column in columns {
        for (s, v) in samples.iter_mut().zip(column?) {
            s.push(v);
        }
    }
    Ok(samples
        .into_iter()
        .map(|s| FrequencyResponse::from_samples(omega_rad_s.to_vec(), s))
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_is_dense_at_a_light_resonance() {
        let p = C64::new(-0.4435, 6.0212);
        let w = adaptive_grid(0.01, 100.0, 200, &[p, p.conj()]);
        // at least 8 points inside the half-power band ωn(1 ± ζ) of the resonance
        let (zeta, wn) = damping(p);
        let near = w.iter().filter(|&&v| (v - wn).abs() <= zeta * wn).count();
        assert!(near >= 8, "only {near} points in the half-power band");
        assert!(w.windows(2).all(|x| x[1] > x[0]));
    }

    #[test]
    fn unwrapped_phase_matches_unwrap_of_args() {
        // Reference: unwrap_phase (numpy.unwrap semantics) of atan2 on the same samples, for a
        // lightly damped pair, an integrator chain and a delay-like spiral; tolerance 1e-12 rad.
        let w = log_grid(0.01, 100.0, 1000);
        let cases: [&dyn Fn(f64) -> C64; 3] = [
            &|w| C64::new(36.0, 0.0) / (C64::new(36.0 - w * w, 0.0) + C64::new(0.0, 0.9 * w)),
            &|w| C64::new(1.0, 0.0) / (C64::new(0.0, w).powi(3) * C64::new(1.0, w)),
            &|w| C64::from_polar(1.0 + w, -0.7 * w),
        ];
        for f in cases {
            let g: Vec<C64> = w.iter().map(|&w| f(w)).collect();
            let want = unwrap_phase(&g.iter().map(|v| v.arg()).collect::<Vec<_>>());
            let got = unwrapped_phase(&g);
            for (a, b) in got.iter().zip(&want) {
                assert!((a - b).abs() <= 1e-12, "{a} vs {b}");
            }
        }
        for t in [0.05, -0.01, 1e-5, 0.0321] {
            assert!(
                (small_atan(t) - t.atan()).abs() <= 2.0 * f64::EPSILON * t.abs(),
                "{t}"
            );
        }
    }

    #[test]
    fn magnitude_db_matches_twenty_log10() {
        for g in [
            C64::new(3.0, -4.0),
            C64::new(1e-3, 2e-4),
            C64::new(-7e5, 1.0),
            C64::new(1e-170, 0.0),
            C64::new(1e200, 1e200),
        ] {
            let want = 20.0 * g.norm().log10();
            assert!((magnitude_db(g) - want).abs() <= 4.0 * f64::EPSILON * want.abs().max(1.0));
        }
    }

    #[test]
    fn unwrap_removes_jumps() {
        let p = [3.0, -3.0, -2.9, 3.1];
        let u = unwrap_phase(&p);
        for k in 1..u.len() {
            assert!((u[k] - u[k - 1]).abs() < std::f64::consts::PI);
        }
    }
}
