//! Multivariable stability robustness at the plant input (the paper's Eq. 19).
//!
//! For the loop `L(s) = K(s)G(s)` broken at the plant input, the guaranteed-stability test
//! against a multiplicative input error `E` is `σ̄[E(jω)] < σ_min[I + L(jω)⁻¹]`. We evaluate
//! `σ_min[I + L⁻¹] = 1/σ_max[L(I + L)⁻¹]`, which stays defined when `L` is singular (a zero
//! gain); for 2×2 loops in the closed form of [`sigma_from_loop`]. For the generic phase loss
//! `E = (e^{−jωτ} − 1)I`, `σ̄[E] = 2 sin(ωτ/2)` for ωτ ≤ π and 2 beyond, so the largest
//! allowable delay is
//! `τ_max = min_{ω: σ(ω) < 2} 2·asin(σ(ω)/2)/ω` (unbounded when σ ≥ 2 everywhere).
//! Both minima (of σ and of that bound) are found on an adaptive grid, then refined by Brent's
//! method in log ω around every grid local minimum ([`brent_log`]; golden section with
//! parabolic steps, Brent 1973), to ±5e-11 in ln ω.

use super::freq::adaptive_grid;
use crate::core::error::CoreResult;
use std::cell::RefCell;

use super::linalg::{sigma_max, svd2, CMatrix, C64};
use super::statespace::{FreqEvaluator, StateSpace};

/// The result of a robustness sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct Robustness {
    /// Grid frequencies (rad/s).
    pub omega_rad_s: Vec<f64>,
    /// σ_min[I + L⁻¹] on the grid.
    pub sigma_min: Vec<f64>,
    /// The refined minimum of σ_min over the grid range.
    pub sigma_min_min: f64,
    /// Its frequency (rad/s).
    pub sigma_min_freq_rad_s: f64,
    /// The allowable delay τ_max (s); `None` when σ_min ≥ 2 at every frequency (unbounded).
    pub tau_max_s: Option<f64>,
    /// The binding frequency of τ_max (rad/s).
    pub tau_max_freq_rad_s: Option<f64>,
    /// Whether the nominal closed loop is stable (the test is meaningless otherwise).
    pub nominal_stable: bool,
}

/// Evaluates σ_min[I + L(jω)⁻¹] for a loop transfer given in state-space form.
#[derive(Clone, Debug)]
pub struct LoopEvaluator {
    ev: FreqEvaluator,
    m: usize,
}

impl LoopEvaluator {
    /// The loop `L` (square, m×m) in state-space form.
    pub fn new(loop_ss: &StateSpace) -> Self {
        LoopEvaluator {
            ev: FreqEvaluator::new_sweep(loop_ss),
            m: loop_ss.n_inputs(),
        }
    }

    /// L(jω).
    pub fn loop_at(&self, omega_rad_s: f64) -> CoreResult<CMatrix> {
        self.ev.eval(C64::new(0.0, omega_rad_s))
    }

    /// σ_min[I + L⁻¹] at one frequency (`f64::INFINITY` where L(I+L)⁻¹ vanishes).
    ///
    /// Uses a per-thread scratch loop matrix and solve buffer, so a sweep does not allocate.
    pub fn sigma(&self, omega_rad_s: f64) -> CoreResult<f64> {
        SCRATCH.with(|cell| match cell.try_borrow_mut() {
            Ok(mut scratch) => {
                let (l, work) = &mut *scratch;
                if l.nrows() != self.m || l.ncols() != self.m {
                    *l = CMatrix::zeros(self.m, self.m);
                }
                self.ev.eval_into(C64::new(0.0, omega_rad_s), l, work)?;
                Ok(sigma_from_loop(l, self.m))
            }
            // Re-entered (cannot happen today): fall back to fresh buffers.
            Err(_) => {
                let l = self.loop_at(omega_rad_s)?;
                Ok(sigma_from_loop(&l, self.m))
            }
        })
    }
}

thread_local! {
    /// Scratch of [`LoopEvaluator::sigma`]: the loop matrix and the Hessenberg solve buffer.
    static SCRATCH: RefCell<(CMatrix, Vec<C64>)> = RefCell::new((CMatrix::zeros(0, 0), Vec::new()));
}

/// σ_min[I + L⁻¹] from L at one frequency (`+∞` where L(I + L)⁻¹ vanishes).
///
/// For 2×2 loops in closed form without a division by det L:
/// `I + L⁻¹ = (adj L + det L·I)/det L` and `det(adj L + det L·I) = det L·(1 + tr L + det L)`, so
/// `σ_min[I + L⁻¹] = |1 + tr L + det L| / σ_max[adj L + det L·I]` (the singular values of
/// `adj L + det L·I` are those of `L + det L·I`), with σ_max of the 2×2 in closed form. Other
/// sizes: `1/σ_max[L(I + L)⁻¹]` by LU and SVD.
pub fn sigma_from_loop(l: &CMatrix, m: usize) -> f64 {
    let one = C64::new(1.0, 0.0);
    if m == 2 {
        let (a, b, c, d) = (l[(0, 0)], l[(0, 1)], l[(1, 0)], l[(1, 1)]);
        let det = a * d - b * c;
        let num = one + a + d + det; // det(I + L)
        let (n11, n22) = (a + det, d + det);
        let f2 = n11.norm_sqr() + n22.norm_sqr() + b.norm_sqr() + c.norm_sqr();
        // |det N| = |det L|·|det(I + L)|.
        let num2 = num.norm_sqr();
        if num2 == 0.0 {
            return 0.0; // I + L singular: a closed-loop pole on the jω axis
        }
        let det_n2 = det.norm_sqr() * num2;
        let disc = (f2 * f2 - 4.0 * det_n2).max(0.0).sqrt();
        let smax = (0.5 * (f2 + disc)).sqrt();
        if num2.is_normal() && num2 < 1e300 && f2.is_finite() && f2 < 1e150 {
            return if smax == 0.0 {
                f64::INFINITY
            } else {
                num2.sqrt() / smax
            };
        }
        // Extreme magnitudes (squares out of range): the two-step form, which scales.
        let r = (a + one) * (d + one) - b * c;
        let r = r.inv();
        let inv = [(d + one) * r, -b * r, -c * r, (a + one) * r];
        let t = |i: usize, j: usize| l[(i, 0)] * inv[j] + l[(i, 1)] * inv[2 + j];
        let s = svd2(t(0, 0), t(0, 1), t(1, 0), t(1, 1)).0;
        return if s == 0.0 { f64::INFINITY } else { 1.0 / s };
    }
    let ipl = CMatrix::identity(m, m) + l;
    let s = match ipl.lu().try_inverse() {
        Some(inv) => sigma_max(&(l * inv)),
        None => return 0.0,
    };
    if s == 0.0 {
        f64::INFINITY
    } else {
        1.0 / s
    }
}

/// |e^{−jωτ} − 1| = 2 sin(ωτ/2) for ωτ ≤ π, 2 beyond.
pub fn phase_loss_envelope(omega_rad_s: f64, tau_s: f64) -> f64 {
    let x = omega_rad_s * tau_s;
    if x >= std::f64::consts::PI {
        2.0
    } else {
        2.0 * (0.5 * x).sin()
    }
}

/// The delay bound at one frequency: 2·asin(σ/2)/ω for σ < 2, +∞ otherwise.
pub fn tau_bound(sigma: f64, omega_rad_s: f64) -> f64 {
    if sigma < 2.0 {
        2.0 * (0.5 * sigma).asin() / omega_rad_s
    } else {
        f64::INFINITY
    }
}

/// Golden-section minimisation (Kiefer 1953) of `f` over ln ω in `[lo, hi]` (`0 < lo < hi`),
/// to a bracket of 1e-10 in ln ω (at most 200 steps); returns `(ω*, f(ω*))` at the middle of
/// the final bracket. The method of the GPU map shaders (`shaders/map_*.wgsl`, where a fixed
/// step count suits the hardware); the CPU paths use [`brent_log`], tested against this.
pub fn golden_log(f: &impl Fn(f64) -> f64, lo: f64, hi: f64) -> (f64, f64) {
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let (mut a, mut b) = (lo.ln(), hi.ln());
    let mut c = b - g * (b - a);
    let mut d = a + g * (b - a);
    let (mut fc, mut fd) = (f(c.exp()), f(d.exp()));
    for _ in 0..200 {
        if (b - a).abs() <= 1e-10 {
            break;
        }
        if fc < fd {
            b = d;
            d = c;
            fd = fc;
            c = b - g * (b - a);
            fc = f(c.exp());
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + g * (b - a);
            fd = f(d.exp());
        }
    }
    let x = (0.5 * (a + b)).exp();
    (x, f(x))
}

/// Brent's minimisation (Brent 1973, ch. 5: golden section with parabolic interpolation; as
/// `scipy.optimize.brent`) of `f` over ln ω in `[lo, hi]`, started at the sample `mid` where
/// `f(mid) = f_mid` (`lo ≤ mid ≤ hi`), stopping when the minimiser is known to ±5e-11 in ln ω
/// (at most 100 steps); returns the best `(ω*, f(ω*))` it evaluated. On the smooth minima of
/// σ_min this takes ~10 evaluations where [`golden_log`] takes ~45.
pub fn brent_log(f: &impl Fn(f64) -> f64, lo: f64, mid: f64, f_mid: f64, hi: f64) -> (f64, f64) {
    const CGOLD: f64 = 0.381_966_011_250_105_1;
    const TOL: f64 = 2.5e-11;
    let (mut a, mut b) = (lo.ln(), hi.ln());
    let mut x = mid.ln();
    let (mut w, mut v) = (x, x);
    let (mut fx, mut fw, mut fv) = (f_mid, f_mid, f_mid);
    let (mut d, mut e) = (0.0f64, 0.0f64);
    for _ in 0..100 {
        let xm = 0.5 * (a + b);
        let tol2 = 2.0 * TOL;
        if (x - xm).abs() <= tol2 - 0.5 * (b - a) {
            break;
        }
        let mut golden = true;
        if e.abs() > TOL {
            // Parabola through (x, fx), (w, fw), (v, fv).
            let r = (x - w) * (fx - fv);
            let mut q = (x - v) * (fx - fw);
            let mut p = (x - v) * q - (x - w) * r;
            q = 2.0 * (q - r);
            if q > 0.0 {
                p = -p;
            }
            q = q.abs();
            let e_prev = e;
            e = d;
            if p.abs() < (0.5 * q * e_prev).abs() && p > q * (a - x) && p < q * (b - x) {
                d = p / q;
                let u = x + d;
                if u - a < tol2 || b - u < tol2 {
                    d = TOL.copysign(xm - x);
                }
                golden = false;
            }
        }
        if golden {
            e = if x >= xm { a - x } else { b - x };
            d = CGOLD * e;
        }
        let u = if d.abs() >= TOL {
            x + d
        } else {
            x + TOL.copysign(d)
        };
        let fu = f(u.exp());
        if fu <= fx {
            if u >= x {
                a = x;
            } else {
                b = x;
            }
            (v, fv) = (w, fw);
            (w, fw) = (x, fx);
            (x, fx) = (u, fu);
        } else {
            if u < x {
                a = u;
            } else {
                b = u;
            }
            if fu <= fw || w == x {
                (v, fv) = (w, fw);
                (w, fw) = (u, fu);
            } else if fu <= fv || v == x || v == w {
                (v, fv) = (u, fu);
            }
        }
    }
    (x.exp(), fx)
}

/// Refined global minimum `(ω, value)` of `f` sampled as `vals` on the ascending grid
/// `omega`: every finite grid local minimum is refined by [`brent_log`] between its
/// neighbours, starting from the grid sample (so the refined value is never worse than the
/// grid value); `(NaN, +∞)` when no sample is finite. Shared with the design maps
/// ([`crate::core::design::map`]).
pub fn refined_min(omega: &[f64], vals: &[f64], f: impl Fn(f64) -> f64) -> (f64, f64) {
    let n = omega.len();
    let mut best = (f64::NAN, f64::INFINITY);
    for k in 0..n {
        let v = vals[k];
        if !v.is_finite() {
            continue;
        }
        let left = if k > 0 { vals[k - 1] } else { f64::INFINITY };
        let right = if k + 1 < n {
            vals[k + 1]
        } else {
            f64::INFINITY
        };
        if v <= left && v <= right {
            let lo = omega[k.saturating_sub(1)];
            let hi = omega[(k + 1).min(n - 1)];
            let cand = if hi > lo {
                brent_log(&f, lo, omega[k], v, hi)
            } else {
                (omega[k], v)
            };
            if cand.1 < best.1 {
                best = cand;
            }
        }
    }
    best
}

/// The robustness sweep of a loop `L` over `[omega_min, omega_max]` with `n_base` log points
/// refined near `features` (the lightly damped poles/zeros), for a closed loop whose nominal
/// stability is `nominal_stable`.
pub fn analyze(
    loop_ss: &StateSpace,
    omega_range_rad_s: (f64, f64),
    n_base: usize,
    features: &[C64],
    nominal_stable: bool,
) -> CoreResult<Robustness> {
    let ev = LoopEvaluator::new(loop_ss);
    let omega = adaptive_grid(omega_range_rad_s.0, omega_range_rad_s.1, n_base, features);
    let mut sigma = Vec::with_capacity(omega.len());
    for &w in &omega {
        sigma.push(ev.sigma(w)?);
    }
    analyze_samples(&ev, omega, sigma, nominal_stable)
}

/// Completes a sweep from precomputed samples (shared by the CPU paths).
pub fn analyze_samples(
    ev: &LoopEvaluator,
    omega: Vec<f64>,
    sigma: Vec<f64>,
    nominal_stable: bool,
) -> CoreResult<Robustness> {
    let sig = |w: f64| ev.sigma(w).unwrap_or(f64::INFINITY);
    let (w_s, s_min) = refined_min(&omega, &sigma, sig);
    let taus: Vec<f64> = omega
        .iter()
        .zip(&sigma)
        .map(|(&w, &s)| tau_bound(s, w))
        .collect();
    let (w_t, t_min) = refined_min(&omega, &taus, |w| tau_bound(sig(w), w));
    let (tau, tau_w) = if nominal_stable && t_min.is_finite() {
        (Some(t_min), Some(w_t))
    } else {
        (None, None)
    };
    Ok(Robustness {
        omega_rad_s: omega,
        sigma_min: sigma,
        sigma_min_min: s_min,
        sigma_min_freq_rad_s: w_s,
        tau_max_s: tau,
        tau_max_freq_rad_s: tau_w,
        nominal_stable,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;

    #[test]
    fn scalar_loop_matches_closed_form() {
        // L = k/(s+1), scalar: σ_min[1 + 1/L] = |1 + (jω+1)/k|.
        let k = 3.0;
        let l = StateSpace::new(
            DMatrix::from_element(1, 1, -1.0),
            DMatrix::from_element(1, 1, 1.0),
            DMatrix::from_element(1, 1, k),
            None,
        )
        .unwrap();
        let ev = LoopEvaluator::new(&l);
        for w in [0.1, 1.0, 10.0] {
            let want = (C64::new(1.0, 0.0) + C64::new(1.0, w) / k).norm();
            assert!((ev.sigma(w).unwrap() - want).abs() < 1e-12);
        }
    }

    #[test]
    fn zero_gain_loop_is_unbounded() {
        let l = StateSpace::new(
            DMatrix::from_element(1, 1, -1.0),
            DMatrix::from_element(1, 1, 1.0),
            DMatrix::from_element(1, 1, 0.0),
            None,
        )
        .unwrap();
        let r = analyze(&l, (0.01, 100.0), 50, &[], true).unwrap();
        assert!(r.tau_max_s.is_none());
        assert!(r.sigma_min.iter().all(|s| s.is_infinite()));
    }

    #[test]
    fn brent_agrees_with_golden_section() {
        // Reference: golden_log on the same bracket; smooth, notch-like and kinked minima.
        // Tolerance: minimisers to 1e-7 relative (a smooth minimum fixes its minimiser only to
        // ~√ε from function values), minima no worse than golden's to 1e-12 relative.
        let fs: [&dyn Fn(f64) -> f64; 3] = [
            &|w: f64| (w.ln() - 0.3).powi(2) + 1.5,
            &|w: f64| ((w * w - 36.0).powi(2) + (0.9 * w).powi(2)).sqrt() / 36.0 + 0.2,
            &|w: f64| (w - 2.0).abs() + 0.7,
        ];
        let brackets = [(1.2, 1.35, 1.5), (5.9, 6.0, 6.1), (1.9, 2.01, 2.1)];
        for (f, (lo, mid, hi)) in fs.iter().zip(brackets) {
            let (wg, fg) = golden_log(f, lo, hi);
            let (wb, fb) = brent_log(f, lo, mid, f(mid), hi);
            assert!((wb - wg).abs() <= 1e-7 * wg, "{wb} vs {wg}");
            assert!(fb <= fg * (1.0 + 1e-12), "{fb} vs {fg}");
        }
        // The quadratic's exact minimiser e^0.3.
        let quad = |w: f64| (w.ln() - 0.3).powi(2) + 1.5;
        let (wb, _) = brent_log(&quad, 1.2, 1.35, quad(1.35), 1.5);
        assert!((wb - 0.3f64.exp()).abs() <= 1e-7 * wb);
    }

    #[test]
    fn envelope() {
        assert!((phase_loss_envelope(1.0, 0.5) - 2.0 * 0.25f64.sin()).abs() < 1e-15);
        assert_eq!(phase_loss_envelope(10.0, 1.0), 2.0);
    }
}
