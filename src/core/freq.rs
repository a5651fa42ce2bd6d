//! Frequency responses on grids that never step over a lightly damped mode.
//!
//! The grid ([`adaptive_grid`]) is logarithmic between `omega_min` and `omega_max`, plus, for
//! each pole or zero with natural frequency ωn in range and damping ζ < 0.5, a dense cluster
//! `ωn·(1 + k·ζ/4)`, k = −12…12 (the half-power width of a resonance is ≈ 2ζωn, so the peak
//! and the ±180° phase swing are each resolved by ~8 points). Phase is unwrapped along the grid
//! (jumps over 180° are taken modulo 360°, as in `numpy.unwrap`), stored in radians.

use super::error::CoreResult;
use super::linalg::{CMatrix, C64};
use super::poly::damping;
use super::statespace::{FreqEvaluator, StateSpace};

/// Default frequency range of the studio's plots (rad/s).
pub const OMEGA_RANGE_RAD_S: (f64, f64) = (0.01, 100.0);

/// A logarithmic grid of `n` points from `omega_min` to `omega_max` (both included).
pub fn log_grid(omega_min: f64, omega_max: f64, n: usize) -> Vec<f64> {
    if n < 2 {
        return vec![omega_min];
    }
    let (l0, l1) = (omega_min.log10(), omega_max.log10());
    (0..n)
        .map(|k| 10f64.powf(l0 + (l1 - l0) * k as f64 / (n - 1) as f64))
        .collect()
}

/// A logarithmic grid refined near every lightly damped root in `features` (poles and zeros).
pub fn adaptive_grid(omega_min: f64, omega_max: f64, n_base: usize, features: &[C64]) -> Vec<f64> {
    let mut w = log_grid(omega_min, omega_max, n_base);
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
                w.push(v);
            }
        }
    }
    w.sort_by(f64::total_cmp);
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
        let magnitude_db = response.iter().map(|g| 20.0 * g.norm().log10()).collect();
        let phase_rad = unwrap_phase(&response.iter().map(|g| g.arg()).collect::<Vec<_>>());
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
    let ev = FreqEvaluator::new_sweep(sys);
    let p = sys.n_outputs();
    let mut samples = vec![Vec::with_capacity(omega_rad_s.len()); p];
    let mut g = CMatrix::zeros(p, sys.n_inputs());
    let mut work = Vec::new();
    for &w in omega_rad_s {
        ev.eval_into(C64::new(0.0, w), &mut g, &mut work)?;
        for (i, s) in samples.iter_mut().enumerate() {
            s.push(g[(i, inp)]);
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
    fn unwrap_removes_jumps() {
        let p = [3.0, -3.0, -2.9, 3.1];
        let u = unwrap_phase(&p);
        for k in 1..u.len() {
            assert!((u[k] - u[k - 1]).abs() < std::f64::consts::PI);
        }
    }
}
