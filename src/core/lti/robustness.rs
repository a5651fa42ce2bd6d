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

use super::freq::{adaptive_grid, log_grid};
use crate::core::error::CoreResult;
use std::cell::RefCell;
use std::sync::Arc;

use super::linalg::eig;
use super::linalg::{sigma_max, sigma_max_2x2, svd2, CMatrix, C64};
use super::statespace::{FreqEvaluator, StateSpace};
use nalgebra::DMatrix;

/// The result of a robustness sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct Robustness {
    /// Grid frequencies (rad/s), over the searched range (see [`search_range`]).
    pub omega_rad_s: Vec<f64>,
    /// σ_min[I + L⁻¹] on the grid.
    pub sigma_min: Vec<f64>,
    /// The minimum of σ_min over all ω ≥ 0 (ω = ∞ included): when `certified`, a lower bound
    /// within [`CERT_REL_GAP`] of a value attained at `sigma_min_freq_rad_s`.
    pub sigma_min_min: f64,
    /// Its frequency (rad/s; 0 when the minimum is the DC value, ∞ when it is the limit σ(∞)).
    pub sigma_min_freq_rad_s: f64,
    /// The allowable delay τ_max (s); `None` when σ_min ≥ 2 at every frequency (unbounded) or
    /// the nominal loop is unstable. When `certified`, a lower bound within [`CERT_REL_GAP`]
    /// of the bound attained at `tau_max_freq_rad_s`.
    pub tau_max_s: Option<f64>,
    /// The binding frequency of τ_max (rad/s).
    pub tau_max_freq_rad_s: Option<f64>,
    /// Whether the nominal closed loop is stable (the test is meaningless otherwise).
    pub nominal_stable: bool,
    /// σ_min at ω = 0, from the closed-loop realization (finite with integrators in L).
    pub sigma_at_zero: f64,
    /// Whether both minima are certified over [0, ∞) by the branch-and-bound of [`analyze`].
    pub certified: bool,
}

impl Robustness {
    /// The grid samples `(ω, σ)` inside `range` (e.g. the plotted range).
    pub fn within(&self, range: (f64, f64)) -> (Vec<f64>, Vec<f64>) {
        self.omega_rad_s
            .iter()
            .zip(&self.sigma_min)
            .filter(|(w, _)| **w >= range.0 * (1.0 - 1e-12) && **w <= range.1 * (1.0 + 1e-12))
            .map(|(w, s)| (*w, *s))
            .unzip()
    }
}

/// Relative gap to which the certified minima of [`analyze`] are closed: the reported
/// σ_min and τ_max are at most this much (relatively) below values attained at the reported
/// frequencies, and never above the true minima.
pub const CERT_REL_GAP: f64 = 1e-7;

/// Largest eigenvector-basis condition number of the modal form of T used by the certificate
/// (the form is accepted only where it reproduces the Hessenberg evaluation to
/// [`super::statespace::MODAL_TOL`]; a larger condition number only loosens the residue bounds).
pub const CERT_MAX_COND: f64 = 1e6;

/// Evaluates σ_min[I + L(jω)⁻¹] for a loop transfer given in state-space form.
///
/// σ comes from the closed-loop realization of `T = L(I + L)⁻¹ = I − (I + L)⁻¹`:
/// with `E = I + D`, `T(s) = (I − E⁻¹) + E⁻¹C(sI − A + BE⁻¹C)⁻¹BE⁻¹`, and
/// `σ_min[I + L⁻¹] = 1/σ_max[T(jω)]`. Its poles are the closed-loop poles, so T is finite at
/// open-loop poles on the jω axis (integrators, ω = 0 included) where L is not. When `I + D` is
/// singular (a loop that is not well posed) L itself is used.
///
/// It is built once per loop and shared: σ ([`analyze_with`]), the margins
/// ([`super::margins::loop_margins_with`]) and the Eq. 30 approximation on the grid evaluate
/// L and T through it (at 96 plant states one loop's forms cost 10–70 ms, an evaluation on the
/// whole grid ≈ 1 ms).
#[derive(Clone, Debug)]
pub struct LoopEvaluator {
    loop_ss: StateSpace,
    ev: Arc<FreqEvaluator>,
    t_ev: Option<Arc<FreqEvaluator>>,
    m: usize,
    /// σ is sampled from L (falling back to T at poles of L) because the closed-loop
    /// realization is much stiffer than the loop's ([`STIFF_RATIO`]), or because T evaluates
    /// only by Hessenberg solves where L has a fast form (no certificate either way).
    via_loop: bool,
}

/// Ratio `‖A_T‖_F/‖A_L‖_F` beyond which σ is sampled from the loop's realization instead of
/// T's, and the sweep is not certified.
///
/// Why: a backward-stable solve or eigen-decomposition of `A_T = A − B(I + D)⁻¹C` errs by
/// ≈ ε‖A_T‖ in absolute terms, i.e. relatively by ε‖A_T‖/|λ| at a closed-loop pole λ. With a
/// gain near its limit (hf_mode_850 with k11 = −9.05e5: ‖A_T‖ ≈ 2.9e10 against ‖A‖ ≈ 7.2e5)
/// that is ≈ 1e-5 at the slow poles, and σ(0.01 rad/s) from T was 7e-6 off the 60-digit
/// value (the fuzz finding of issue 11) while the loop's realization gives it to 1e-10. At
/// 100× the loss is two digits at most, still far inside the 1e-9 slack of the bounds for
/// every shipped and test model (their ratios are ≤ 20).
pub const STIFF_RATIO: f64 = 100.0;

/// Largest order of a given series realization of T ([`LoopEvaluator::with_complementary`])
/// whose modal form is tried first (for the certificate): the paper's 8-state LTR loop is
/// certified that way, while the 48-, 96- and 192-state LTR loops of the 24-, 48- and
/// 96-state models never were (their modal forms miss the tolerance after an O(n³) solve: 40
/// ms at 192 states).
pub const SERIES_T_MIN_STATES: usize = 16;

/// Evaluators of equal loops are equal (they are a deterministic function of the loop).
impl PartialEq for LoopEvaluator {
    fn eq(&self, other: &Self) -> bool {
        self.loop_ss == other.loop_ss
    }
}

impl LoopEvaluator {
    /// The loop `L` (square, m×m) in state-space form: L's fast form (cascade or modal,
    /// [`FreqEvaluator::new_series`]) and T's ([`FreqEvaluator::new_sweep_cond`] to
    /// [`CERT_MAX_COND`]).
    pub fn new(loop_ss: &StateSpace) -> Self {
        Self::from_parts(loop_ss, complementary(loop_ss), false)
    }

    /// [`LoopEvaluator::new`] with T's realization given: a realization of `L(I + L)⁻¹` in
    /// coordinates where its state matrix is block lower triangular (a series connection, such
    /// as the LTR loop's closed loop in observer-error coordinates,
    /// [`crate::core::design::model_following::ltr_complementary`]). Above
    /// [`SERIES_T_MIN_STATES`] T's block split ([`FreqEvaluator::new_series_cond`], to
    /// [`CERT_MAX_COND`] as [`LoopEvaluator::new`]'s T) is tried before
    /// the modal form of the whole (which the certificate needs, and which such loops' near
    /// pole–zero cancellations defeat at 24 plant states and above); at or below it, the modal
    /// form first, as [`LoopEvaluator::new`].
    ///
    /// The caller vouches that `t` realizes T of `loop_ss` (the LTR unit tests compare them).
    pub fn with_complementary(loop_ss: &StateSpace, t: StateSpace) -> Self {
        Self::from_parts(loop_ss, Some(t), true)
    }

    fn from_parts(loop_ss: &StateSpace, t: Option<StateSpace>, t_series: bool) -> Self {
        let a_l = loop_ss.a.norm();
        let via_loop = t
            .as_ref()
            .is_some_and(|t| loop_ss.n_states() > 0 && t.a.norm() > STIFF_RATIO * a_l);
        // T's form and L's (below) are independent: built side by side.
        let (t_ev, ev) = crate::core::par::join(
            || {
                t.map(|t| {
                    if t_series && t.n_states() > SERIES_T_MIN_STATES {
                        FreqEvaluator::new_series_cond(&t, CERT_MAX_COND)
                    } else {
                        FreqEvaluator::new_sweep_cond(&t, CERT_MAX_COND)
                    }
                })
            },
            || FreqEvaluator::new_series(loop_ss),
        );
        let t_fast = t_ev.as_ref().is_some_and(FreqEvaluator::is_fast);
        // σ comes from T where it exists and evaluates fast. Where T has only the O(n²)
        // Hessenberg solve but L a fast form (the 96-state LTR loop: T's modal form misses
        // MODAL_TOL, L = K·G splits into its two blocks), σ comes from L: nothing is lost, a
        // sweep is certified only from T's modal form, and the sweep costs O(n) per frequency
        // instead of O(n²). L's fast form is built either way: the margins and the Eq. 30
        // approximation sample L.
        let slow_t = t_ev.is_some() && !t_fast && ev.is_fast();
        let via_loop = via_loop || slow_t;
        LoopEvaluator {
            loop_ss: loop_ss.clone(),
            ev: Arc::new(ev),
            t_ev: t_ev.map(Arc::new),
            m: loop_ss.n_inputs(),
            via_loop,
        }
    }

    /// Whether σ is sampled from the loop's realization (a closed-loop realization much
    /// stiffer than the loop's, see [`STIFF_RATIO`], or one without a fast evaluation where
    /// the loop has one); such a sweep is not certified.
    pub fn samples_from_loop(&self) -> bool {
        self.via_loop
    }

    /// Whether a sweep of this loop can be certified: T has a modal form and σ is sampled
    /// from it (the nominal closed loop must be stable as well).
    pub fn certifiable(&self) -> bool {
        !self.via_loop && self.t_ev.as_ref().is_some_and(|t| t.is_modal())
    }

    /// L(jω).
    pub fn loop_at(&self, omega_rad_s: f64) -> CoreResult<CMatrix> {
        self.ev.eval(C64::new(0.0, omega_rad_s))
    }

    /// The evaluator of `T = L(I + L)⁻¹`, when the loop is well posed.
    pub fn complementary_evaluator(&self) -> Option<&Arc<FreqEvaluator>> {
        self.t_ev.as_ref()
    }

    /// The evaluator of L itself (its fast form where it has one).
    pub fn loop_evaluator(&self) -> &Arc<FreqEvaluator> {
        &self.ev
    }

    /// The loop's state space.
    pub fn loop_ss(&self) -> &StateSpace {
        &self.loop_ss
    }

    /// σ_min[I + L⁻¹] at one frequency (`f64::INFINITY` where L(I+L)⁻¹ vanishes, 0 at a
    /// closed-loop pole on the jω axis).
    ///
    /// Uses a per-thread scratch matrix and solve buffer, so a sweep does not allocate.
    pub fn sigma(&self, omega_rad_s: f64) -> CoreResult<f64> {
        SCRATCH.with(|cell| match cell.try_borrow_mut() {
            Ok(mut scratch) => {
                let (l, work) = &mut *scratch;
                if l.nrows() != self.m || l.ncols() != self.m {
                    *l = CMatrix::zeros(self.m, self.m);
                }
                self.sigma_into(omega_rad_s, l, work)
            }
            // Re-entered (cannot happen today): fall back to fresh buffers.
            Err(_) => {
                let mut l = CMatrix::zeros(self.m, self.m);
                self.sigma_into(omega_rad_s, &mut l, &mut Vec::new())
            }
        })
    }

    fn sigma_into(&self, w: f64, l: &mut CMatrix, work: &mut Vec<C64>) -> CoreResult<f64> {
        let s = C64::new(0.0, w);
        if self.via_loop && self.ev.eval_into(s, l, work).is_ok() {
            let v = sigma_from_loop(l, self.m);
            if !v.is_nan() {
                return Ok(v);
            }
        }
        match &self.t_ev {
            Some(t) => match t.eval_into(s, l, work) {
                Ok(()) => Ok(sigma_from_complementary(l, self.m)),
                // s is a closed-loop pole: I + L is singular there.
                Err(_) => Ok(0.0),
            },
            None => {
                self.ev.eval_into(s, l, work)?;
                Ok(sigma_from_loop(l, self.m))
            }
        }
    }
}

/// The realization of `T = L(I + L)⁻¹` (see [`LoopEvaluator`]); `None` when `I + D` is
/// singular.
pub fn complementary(l: &StateSpace) -> Option<StateSpace> {
    let m = l.n_inputs();
    let einv = feedthrough_inverse(l)?;
    let a = &l.a - &l.b * &einv * &l.c;
    let b = &l.b * &einv;
    let c = &einv * &l.c;
    let d = DMatrix::<f64>::identity(m, m) - &einv;
    StateSpace::new(a, b, c, Some(d)).ok()
}

/// `(I + D)⁻¹` of a loop, when it exists and is finite (the loop is well posed).
fn feedthrough_inverse(l: &StateSpace) -> Option<DMatrix<f64>> {
    let m = l.n_inputs();
    let einv = (DMatrix::<f64>::identity(m, m) + &l.d).try_inverse()?;
    einv.iter().all(|v| v.is_finite()).then_some(einv)
}

/// σ_max of T's first Markov parameter `C_T·B_T = (I + D)⁻¹C·B(I + D)⁻¹` (the products of
/// [`complementary`]'s C and B, without forming its state matrix); `None` when the loop is not
/// well posed or it is not finite.
fn complementary_markov_sigma(l: &StateSpace) -> Option<f64> {
    let einv = feedthrough_inverse(l)?;
    let cb = sigma_max(&super::linalg::to_complex(
        &((&einv * &l.c) * (&l.b * &einv)),
    ));
    cb.is_finite().then_some(cb)
}

/// σ_min[I + L⁻¹] = 1/σ_max[T] from `T = L(I + L)⁻¹` at one frequency.
pub fn sigma_from_complementary(t: &CMatrix, m: usize) -> f64 {
    let s = if m == 2 {
        sigma_max_2x2([t[(0, 0)], t[(0, 1)], t[(1, 0)], t[(1, 1)]])
    } else {
        sigma_max(t)
    };
    if s == 0.0 {
        f64::INFINITY
    } else if s.is_finite() {
        1.0 / s
    } else {
        0.0
    }
}

thread_local! {
    /// Scratch of [`LoopEvaluator::sigma`]: the loop matrix and the Hessenberg solve buffer.
    static SCRATCH: RefCell<(CMatrix, Vec<C64>)> = RefCell::new((CMatrix::zeros(0, 0), Vec::new()));
}

/// σ_min[I + L⁻¹] of a 2×2 loop `l` (row-major) with determinant `det_l`, in closed form
/// without a division by det L: `I + L⁻¹ = (adj L + det L·I)/det L` and
/// `det(adj L + det L·I) = det L·(1 + tr L + det L)`, so
/// `σ_min[I + L⁻¹] = |1 + tr L + det L| / σ_max[L + det L·I]` (the singular values of
/// `adj L + det L·I` are those of `L + det L·I`; σ_max by [`sigma_max_2x2`]). 0 where `I + L`
/// is singular (a closed-loop pole on the jω axis), +∞ where `L + det L·I` vanishes, NaN when
/// the squares are out of range (entries beyond ≈ 1e154; [`sigma_from_loop`] then scales).
/// The one 2×2 kernel of σ_min: the `report` sweep ([`sigma_from_loop`]) and the design maps
/// (which pass `det L = k11·k22·det G` from a precomputed `det G`) call it; its `f32` twin is
/// in `shaders/map_classical.wgsl` and `shaders/map_mf.wgsl`.
pub fn sigma_min_2x2(l: [C64; 4], det_l: C64) -> f64 {
    let one = C64::new(1.0, 0.0);
    let det_ipl = one + l[0] + l[3] + det_l;
    if det_ipl.re == 0.0 && det_ipl.im == 0.0 {
        return 0.0;
    }
    let smax = sigma_max_2x2([l[0] + det_l, l[1], l[2], l[3] + det_l]);
    if smax == 0.0 {
        f64::INFINITY
    } else {
        det_ipl.norm() / smax
    }
}

/// σ_min[I + L⁻¹] from L at one frequency (`+∞` where L(I + L)⁻¹ vanishes).
///
/// For 2×2 loops in closed form ([`sigma_min_2x2`]), at extreme magnitudes (squares out of
/// range) through `T = L(I + L)⁻¹`, which scales. Other sizes: `1/σ_max[L(I + L)⁻¹]` by LU and
/// SVD.
pub fn sigma_from_loop(l: &CMatrix, m: usize) -> f64 {
    let one = C64::new(1.0, 0.0);
    if m == 2 {
        let (a, b, c, d) = (l[(0, 0)], l[(0, 1)], l[(1, 0)], l[(1, 1)]);
        let s = sigma_min_2x2([a, b, c, d], a * d - b * c);
        if !s.is_nan() {
            return s;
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

/// Base points per decade of the search grid, at least (the caller's `n_base` is spread over
/// its own range; the paper's 400 points over 0.01–100 rad/s give 100 per decade).
pub const MIN_POINTS_PER_DECADE: f64 = 20.0;

/// Most σ evaluations the branch-and-bound of [`analyze`] may spend beyond the grid.
pub const MAX_CERT_EVALS: usize = 200_000;

/// Decades the search may add above its range to bound the tail ω → ∞.
const MAX_TAIL_DECADES: usize = 12;

/// The searched frequency range: the requested (plotted) range, widened to a decade below the
/// slowest and a decade above the fastest nonzero root in `roots` (open- and closed-loop
/// poles and zeros).
pub fn search_range(omega_range_rad_s: (f64, f64), roots: &[C64]) -> (f64, f64) {
    let (mut lo, mut hi) = omega_range_rad_s;
    for r in roots {
        let w = r.norm();
        if w > 0.0 && w.is_finite() {
            lo = lo.min(0.1 * w);
            hi = hi.max(10.0 * w);
        }
    }
    (lo, hi)
}

/// The robustness sweep of a loop `L` for a closed loop whose nominal stability is
/// `nominal_stable`: σ_min[I + L(jω)⁻¹] and τ_max over every ω ≥ 0.
///
/// * **Range.** [`search_range`] of `omega_range_rad_s` and the roots: `features` (the
///   caller's poles and zeros) plus the poles of L and of the closed loop (eigenvalues of the
///   realizations) and the high-frequency crossover 2·σ_max(C_T·B_T) (where σ ≈ ω/σ_max(CB)
///   reaches 2); `n_base` over `omega_range_rad_s` sets the density per decade
///   (≥ [`MIN_POINTS_PER_DECADE`]), and [`adaptive_grid`] adds 25 points across every lightly
///   damped root (ζ < 0.5, over ±3ζωn: the dip of a resonance is ≈ 2ζωn wide).
/// * **ω = 0** is evaluated exactly from the closed-loop realization of `T = L(I + L)⁻¹` (so
///   integrators in L are no special case), **ω → ∞** from its feedthrough `I − (I + D)⁻¹`.
/// * **Refinement.** Every grid local minimum of σ and of `2·asin(σ/2)/ω` is refined by
///   [`brent_log`].
/// * **Certificate** (stable loops whose T has a modal form, [`FreqEvaluator::modal_residues`]):
///   with `T(s) = D_T + Σ Rₖ/(s − λₖ)`, on `[a, b]`
///   `‖T(jω) − T(ja)‖₂ ≤ (ω − a)·Σ ‖Rₖ‖/(dₖ·|ja − λₖ|)`, `dₖ` the distance of λₖ to the segment
///   `j[a, b]` (and likewise from `b`), and the second-order bound of T against its linear
///   interpolation (Newton's remainder, `Certifier::f_upper`) give an upper bound of
///   σ_max T, hence a lower bound of σ on the interval; τ's bound is tested against the
///   phase-loss envelope to second order as well (`Certifier::tau_ok`). Intervals whose
///   bound is not within [`CERT_REL_GAP`] of the best value found are bisected (new samples
///   improve the best),
///   and the tail `[ω_hi, ∞)` is bounded by `‖D_T‖₂ + Σ ‖Rₖ‖/dₖ` (the range grows a decade at a
///   time until that bound suffices). The reported minima are then the smallest lower bound
///   over all intervals: never above the true minima (up to rounding and the modal form's
///   accuracy, checked to [`super::statespace::MODAL_TOL`] against a Hessenberg solve), and at
///   most [`CERT_REL_GAP`] below values attained at the reported frequencies. Otherwise
///   (unstable loop, no modal form, or more than [`MAX_CERT_EVALS`] evaluations) the values
///   are the refined samples and `certified` is false.
pub fn analyze(
    loop_ss: &StateSpace,
    omega_range_rad_s: (f64, f64),
    n_base: usize,
    features: &[C64],
    nominal_stable: bool,
) -> CoreResult<Robustness> {
    let ev = LoopEvaluator::new(loop_ss);
    analyze_with(&ev, omega_range_rad_s, n_base, features, nominal_stable)
}

/// [`analyze`] on a loop's shared evaluator ([`LoopEvaluator`]).
pub fn analyze_with(
    ev: &LoopEvaluator,
    omega_range_rad_s: (f64, f64),
    n_base: usize,
    features: &[C64],
    nominal_stable: bool,
) -> CoreResult<Robustness> {
    let loop_ss = &ev.loop_ss;
    let mut roots: Vec<C64> = features.to_vec();
    match ev.ev.poles() {
        Some(p) => roots.extend(p),
        None => roots.extend(eig(&loop_ss.a).unwrap_or_default()),
    }
    if let Some(t) = &ev.t_ev {
        if let Some(r) = t.modal_residues() {
            roots.extend(r.iter().map(|x| x.0));
        }
    }
    // The high-frequency crossover: for ω above every pole, L(jω) ≈ D + CB/(jω), so σ rises
    // like ω/σ_max(CB) and stays below 2 up to ≈ 2·σ_max(CB), which can lie far above the
    // poles (a large state-feedback gain). Treated as one more root.
    if let Some(cb) = complementary_markov_sigma(loop_ss).filter(|cb| *cb > 0.0) {
        roots.push(C64::new(-2.0 * cb, 0.0));
    }
    let (w0, w1) = omega_range_rad_s;
    let decades = if w0 > 0.0 && w1 > w0 {
        (w1 / w0).log10()
    } else {
        1.0
    };
    let per_decade = (n_base as f64 / decades).max(MIN_POINTS_PER_DECADE);
    let certifiable = nominal_stable && ev.certifiable();
    if certifiable {
        // Outside the requested range the certificate, not the grid, finds the minima:
        // a coarse grid there (the light-root clusters kept), densified afterwards around
        // the binding frequencies for the plots.
        let r = sweep(
            ev,
            omega_range_rad_s,
            per_decade,
            COARSE_POINTS_PER_DECADE,
            &roots,
            true,
        )?;
        if r.certified {
            return densify_around_minima(ev, r, omega_range_rad_s, per_decade);
        }
    }
    sweep(
        ev,
        omega_range_rad_s,
        per_decade,
        per_decade,
        &roots,
        nominal_stable,
    )
}

/// Grid density (points per decade) outside the requested range when the sweep is certified.
const COARSE_POINTS_PER_DECADE: f64 = 10.0;

/// The grid and its completion ([`analyze_samples`]): `per_decade` points per decade over
/// `omega_range_rad_s`, `outside` per decade over the rest of [`search_range`], and the
/// light-root clusters of [`adaptive_grid`] everywhere.
fn sweep(
    ev: &LoopEvaluator,
    omega_range_rad_s: (f64, f64),
    per_decade: f64,
    outside: f64,
    roots: &[C64],
    nominal_stable: bool,
) -> CoreResult<Robustness> {
    let omega = search_grid(
        search_range(omega_range_rad_s, roots),
        omega_range_rad_s,
        per_decade,
        outside,
        roots,
    );
    let sigma =
        crate::core::par::map_in_runs(&omega, crate::core::par::SAMPLE_RUN, &|&w| ev.sigma(w))
            .into_iter()
            .collect::<CoreResult<Vec<f64>>>()?;
    analyze_samples(ev, omega, sigma, nominal_stable, outside)
}

/// The log grid over `(lo, hi)` at `inside` points per decade, merged with the light-root
/// clusters of [`adaptive_grid`]; outside `range` only every `inside/outside`-th base point is
/// kept (so the samples inside `range`, which the plots and the Eq. 30 comparison use, do not
/// depend on `outside`).
fn search_grid(
    (lo, hi): (f64, f64),
    range: (f64, f64),
    inside: f64,
    outside: f64,
    roots: &[C64],
) -> Vec<f64> {
    let n = ((hi / lo).log10() * inside).ceil().max(2.0) as usize + 1;
    let stride = (inside / outside).floor().max(1.0) as usize;
    if stride == 1 || !(lo > 0.0 && hi > lo && lo.is_finite() && hi.is_finite()) {
        return adaptive_grid(lo, hi, n, roots);
    }
    let (r0, r1) = (range.0 * (1.0 - 1e-12), range.1 * (1.0 + 1e-12));
    let base: Vec<f64> = log_grid(lo, hi, n)
        .into_iter()
        .enumerate()
        .filter(|&(k, w)| k % stride == 0 || k + 1 == n || (w >= r0 && w <= r1))
        .map(|(_, w)| w)
        .collect();
    // [lo, hi] plus the clusters, sorted.
    let clusters = adaptive_grid(lo, hi, 2, roots);
    let mut w = Vec::with_capacity(base.len() + clusters.len());
    let (mut i, mut j) = (0, 0);
    while i < base.len() || j < clusters.len() {
        let take_base = j == clusters.len() || (i < base.len() && base[i] <= clusters[j]);
        if take_base {
            w.push(base[i]);
            i += 1;
        } else {
            w.push(clusters[j]);
            j += 1;
        }
    }
    w.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * b.abs());
    w
}

/// Adds samples at `per_decade` over `[f/3, 3f]` (outside `range`, where the certified grid
/// is coarse) around the binding frequencies of σ_min and τ_max, for the plots; the minima
/// are unchanged (they are certified).
fn densify_around_minima(
    ev: &LoopEvaluator,
    mut r: Robustness,
    range: (f64, f64),
    per_decade: f64,
) -> CoreResult<Robustness> {
    let mut extra = Vec::new();
    for f in [
        r.sigma_min_freq_rad_s,
        r.tau_max_freq_rad_s.unwrap_or(f64::NAN),
    ] {
        if !(f.is_finite() && f > 0.0) || (f >= range.0 && f <= range.1) {
            continue;
        }
        let (a, b) = (f / 3.0, 3.0 * f);
        let n = ((b / a).log10() * per_decade).ceil() as usize + 1;
        extra.extend(
            log_grid(a, b, n)
                .into_iter()
                .filter(|w| *w < range.0 || *w > range.1),
        );
    }
    if extra.is_empty() {
        return Ok(r);
    }
    let mut pts: Vec<(f64, f64)> = r
        .omega_rad_s
        .iter()
        .copied()
        .zip(r.sigma_min.iter().copied())
        .collect();
    for w in extra {
        pts.push((w, ev.sigma(w)?));
    }
    pts.sort_by(|x, y| x.0.total_cmp(&y.0));
    pts.dedup_by(|x, y| (x.0 - y.0).abs() <= 1e-12 * y.0.abs());
    (r.omega_rad_s, r.sigma_min) = pts.into_iter().unzip();
    Ok(r)
}

/// Completes a sweep from samples on an ascending positive grid (see [`analyze`]).
pub fn analyze_samples(
    ev: &LoopEvaluator,
    mut omega: Vec<f64>,
    mut sigma: Vec<f64>,
    nominal_stable: bool,
    per_decade: f64,
) -> CoreResult<Robustness> {
    let sig = |w: f64| ev.sigma(w).unwrap_or(f64::INFINITY);
    let sigma_at_zero = ev.sigma(0.0).unwrap_or(f64::NAN);
    let mut cert = match (nominal_stable && !ev.via_loop, &ev.t_ev) {
        (true, Some(t)) => t.modal_residues().map(|res| Certifier::new(t, res)),
        _ => None,
    };
    // The tail: extend the grid a decade at a time until [ω_hi, ∞) is bounded well enough.
    if let Some(c) = &mut cert {
        let mut added = 0;
        loop {
            let (sb, tb) = best_of(&omega, &sigma, sigma_at_zero, c.sigma_inf);
            let hi = *omega.last().unwrap_or(&1.0);
            let f_hi = inv(*sigma.last().unwrap_or(&f64::INFINITY));
            if c.tail_ok(hi, f_hi, sb.1, tb.1) {
                break;
            }
            if added == MAX_TAIL_DECADES {
                c.failed = true;
                break;
            }
            let k = per_decade.ceil() as usize;
            for i in 1..=k {
                let w = hi * 10f64.powf(i as f64 / k as f64);
                omega.push(w);
                sigma.push(sig(w));
            }
            added += 1;
        }
    }
    let (w_s, s_min) = refined_min(&omega, &sigma, sig);
    let taus: Vec<f64> = omega
        .iter()
        .zip(&sigma)
        .map(|(&w, &s)| tau_bound(s, w))
        .collect();
    let (w_t, t_min) = refined_min(&omega, &taus, |w| tau_bound(sig(w), w));
    let (mut best_s, mut best_t) = ((w_s, s_min), (w_t, t_min));
    let (sb, tb) = best_of(&omega, &sigma, sigma_at_zero, ev_sigma_inf(ev));
    if sb.1 < best_s.1 {
        best_s = sb;
    }
    if tb.1 < best_t.1 {
        best_t = tb;
    }
    let mut certified = false;
    if let Some(c) = &mut cert {
        if !c.failed {
            let (lb_s, lb_t) = c.run(&omega, &sigma, sigma_at_zero, &mut best_s, &mut best_t);
            if !c.failed {
                certified = true;
                best_s.1 = best_s.1.min(lb_s);
                best_t.1 = best_t.1.min(lb_t);
            }
        }
    }
    let (tau, tau_w) = if nominal_stable && best_t.1.is_finite() {
        (Some(best_t.1), Some(best_t.0))
    } else {
        (None, None)
    };
    Ok(Robustness {
        omega_rad_s: omega,
        sigma_min: sigma,
        sigma_min_min: best_s.1,
        sigma_min_freq_rad_s: if best_s.1.is_finite() {
            best_s.0
        } else {
            f64::NAN
        },
        tau_max_s: tau,
        tau_max_freq_rad_s: tau_w,
        nominal_stable,
        sigma_at_zero,
        certified,
    })
}

/// `1/x` with `1/∞ = 0`, `1/0 = ∞`.
fn inv(x: f64) -> f64 {
    if x == 0.0 {
        f64::INFINITY
    } else {
        1.0 / x
    }
}

/// σ(∞) = 1/σ_max(I − (I + D)⁻¹) (∞ for a strictly proper loop).
fn ev_sigma_inf(ev: &LoopEvaluator) -> f64 {
    ev.t_ev.as_ref().map_or(f64::INFINITY, |t| {
        inv(sigma_max(&super::linalg::to_complex(t.feedthrough())))
    })
}

/// The best samples `(ω, σ)` and `(ω, τ bound)` among the grid, ω = 0 and ω = ∞ (τ bound 0
/// at ∞ when σ(∞) < 2: the phase loss of any delay reaches 2 there).
fn best_of(omega: &[f64], sigma: &[f64], s0: f64, s_inf: f64) -> ((f64, f64), (f64, f64)) {
    let mut bs = (f64::NAN, f64::INFINITY);
    let mut bt = (f64::NAN, f64::INFINITY);
    if s0 < bs.1 {
        bs = (0.0, s0);
    }
    for (&w, &s) in omega.iter().zip(sigma) {
        if s < bs.1 {
            bs = (w, s);
        }
        let t = tau_bound(s, w);
        if t < bt.1 {
            bt = (w, t);
        }
    }
    if s_inf < bs.1 {
        bs = (f64::INFINITY, s_inf);
    }
    if s_inf < 2.0 {
        bt = (f64::INFINITY, 0.0);
    }
    (bs, bt)
}

/// The branch-and-bound certificate of [`analyze`] over the modal form of T.
struct Certifier<'a> {
    t: &'a FreqEvaluator,
    res: &'a [(C64, f64)],
    /// ‖D_T‖₂.
    d_norm: f64,
    /// σ(∞).
    sigma_inf: f64,
    failed: bool,
}

/// Relative inflation of every upper bound of σ_max T (rounding, modal-form accuracy).
const BOUND_SLACK: f64 = 1e-9;

impl<'a> Certifier<'a> {
    fn new(t: &'a FreqEvaluator, res: &'a [(C64, f64)]) -> Self {
        let d_norm = sigma_max(&super::linalg::to_complex(t.feedthrough()));
        Certifier {
            t,
            res,
            d_norm,
            sigma_inf: inv(d_norm),
            failed: false,
        }
    }

    /// σ at ω from T (0 at a pole), through the per-thread scratch of [`LoopEvaluator`].
    fn sigma(&self, w: f64) -> f64 {
        SCRATCH.with(|cell| match cell.try_borrow_mut() {
            Ok(mut scratch) => {
                let (l, work) = &mut *scratch;
                let m = self.t.n_outputs();
                if l.nrows() != m || l.ncols() != m {
                    *l = CMatrix::zeros(m, m);
                }
                match self.t.eval_into(C64::new(0.0, w), l, work) {
                    Ok(()) => sigma_from_complementary(l, m),
                    Err(_) => 0.0,
                }
            }
            Err(_) => match self.t.eval(C64::new(0.0, w)) {
                Ok(t) => sigma_from_complementary(&t, t.nrows()),
                Err(_) => 0.0,
            },
        })
    }

    /// Upper bounds of σ_max T over `[a, b]` from the endpoint values `fa = ‖T(ja)‖₂`,
    /// `fb = ‖T(jb)‖₂`: `(U, K)` with `U ≥ max ‖T(jω)‖₂` and `K` the coefficient of the
    /// second-order remainder below, for [`Certifier::tau_ok`].
    ///
    /// With `T = D_T + Σ Rₖ/(s − λₖ)`, `eₖ(x) = |jx − λₖ|` and `dₖ` the distance of λₖ to the
    /// segment `j[a, b]`, `U` is the smaller of
    /// * **first order**: `‖T(jω) − T(ja)‖ ≤ (ω − a)·Σ ‖Rₖ‖/(dₖ·eₖ(a))` (the exact difference
    ///   of `1/(s − λ)`), likewise from b; the two lines' crossing;
    /// * **second order**: `T(jω)` minus its linear interpolation between `ja` and `jb` is, per
    ///   term, `(ω − a)(ω − b)·Rₖ·f[a, b, ω]` with the divided difference
    ///   `|f[a, b, ω]| = 1/(eₖ(a)·eₖ(b)·eₖ(ω))` (Newton's interpolation remainder of
    ///   `1/(jx − λ)`), so `‖T(jω)‖ ≤ ℓ(ω) + (ω − a)(b − ω)·K ≤ max(fa, fb) + h²K/4` with
    ///   `ℓ` the linear interpolation of `fa`, `fb` (the norm is convex),
    ///   `K = Σ ‖Rₖ‖/(eₖ(a)·eₖ(b)·dₖ)`, `h = b − a`.
    ///
    /// The second order closes a smooth extremum with intervals of relative width ≈ √gap
    /// instead of ≈ gap, so bisection needs O(log 1/gap) evaluations around each minimum.
    fn f_upper(&self, a: f64, fa: f64, b: f64, fb: f64) -> (f64, f64) {
        let (mut ma, mut mb, mut k2) = (0.0f64, 0.0f64, 0.0f64);
        for &(l, r) in self.res {
            // (x² + y²)^½ rather than hypot: the poles are ≤ 1e12·n in modulus (the input
            // limits), far from overflow, and hypot dominated the certificate's cost.
            let re2 = l.re * l.re;
            let d = (re2 + (l.im - l.im.clamp(a, b)).powi(2)).sqrt();
            let ea = (re2 + (l.im - a).powi(2)).sqrt();
            let eb = (re2 + (l.im - b).powi(2)).sqrt();
            ma += r / (d * ea);
            mb += r / (d * eb);
            k2 += r / (d * ea * eb);
        }
        let h = b - a;
        if !(ma.is_finite() && mb.is_finite() && k2.is_finite() && fa.is_finite() && fb.is_finite())
        {
            return (f64::INFINITY, f64::INFINITY);
        }
        let first = if ma + mb == 0.0 {
            fa.max(fb)
        } else {
            // max over the interval of min(fa + ma·(ω − a), fb + mb·(b − ω)): at the
            // crossing of the two lines, clipped to the interval.
            let x = ((fb - fa + mb * h) / (ma + mb)).clamp(0.0, h);
            (fa + ma * x).min(fb + mb * (h - x))
        };
        let second = fa.max(fb) + 0.25 * h * h * k2;
        (first.min(second) * (1.0 + BOUND_SLACK), k2)
    }

    /// Whether `2·asin(σ(ω)/2)/ω ≥ t` (the delay bound) at every ω of `[a, b]`, from
    /// the endpoint values (`span = (a, fa, b, fb)`) and the remainder coefficient `k2` of [`Certifier::f_upper`]; `u` is
    /// the upper bound of `‖T‖` there.
    ///
    /// The condition is `φ(ω)·‖T(jω)‖ ≤ 1` with the phase-loss envelope
    /// `φ(ω) = 2 sin(min(ωt, π)/2)` (nondecreasing and concave in ω). With the tangent
    /// `ψ(ω) = φ(a) + φ′(a)(ω − a) ≥ φ(ω)` and `‖T(jω)‖ ≤ ℓ(ω) + h²k2/4` (see
    /// [`Certifier::f_upper`]): `φ‖T‖ ≤ max_[a,b] ψ·ℓ + φ(b)·h²k2/4`, `ψ·ℓ` a quadratic whose
    /// maximum over the interval is exact. Second order in h, as the σ bound; the first-order
    /// test `φ(b)·u ≤ 1` is tried first.
    fn tau_ok(&self, span: (f64, f64, f64, f64), t: f64, u: f64, k2: f64) -> bool {
        let (a, fa, b, fb) = span;
        let pi = std::f64::consts::PI;
        let phi = |x: f64| 2.0 * (0.5 * (x * t).min(pi)).sin();
        let slack = 1.0 + BOUND_SLACK;
        let (pa, pb) = (phi(a), phi(b));
        if pb * u * slack <= 1.0 {
            return true;
        }
        if !(k2.is_finite() && t.is_finite()) {
            return false;
        }
        let h = b - a;
        let dpa = if a * t < pi {
            t * (0.5 * a * t).cos()
        } else {
            0.0
        };
        // q(x) = (pa + dpa·x)·(fa + s·x), x ∈ [0, h], s the slope of ℓ.
        let s = (fb - fa) / h;
        let q = |x: f64| (pa + dpa * x) * (fa + s * x);
        let mut qmax = q(0.0).max(q(h));
        let curv = dpa * s; // q'' / 2
        if curv < 0.0 {
            let xv = -(pa * s + dpa * fa) / (2.0 * curv);
            if xv > 0.0 && xv < h {
                qmax = qmax.max(q(xv));
            }
        }
        // φ ≤ 2 and ℓ ≤ max(fa, fb) bound the same product.
        let qmax = qmax.min(2.0 * fa.max(fb));
        (qmax + pb * 0.25 * h * h * k2) * slack <= 1.0
    }

    /// Whether the tail `[hi, ∞)` is bounded within the gap of the best σ and τ so far.
    fn tail_ok(&self, hi: f64, f_hi: f64, best_s: f64, best_t: f64) -> bool {
        let crude: f64 = self.d_norm
            + self
                .res
                .iter()
                .map(|&(l, r)| r / l.re.hypot(l.im - l.im.max(hi)))
                .sum::<f64>();
        let from_hi: f64 = f_hi
            + self
                .res
                .iter()
                .map(|&(l, r)| {
                    r * (1.0 / l.re.hypot(l.im - l.im.max(hi)) + 1.0 / l.re.hypot(l.im - hi))
                })
                .sum::<f64>();
        let s_lb = inv(crude.min(from_hi) * (1.0 + BOUND_SLACK));
        let s_ok = s_lb >= best_s * (1.0 - CERT_REL_GAP);
        let t_ok = s_lb >= 2.0 || best_t == 0.0;
        s_ok && t_ok
    }

    /// Bisects the grid intervals (and [0, ω₀]) until every interval's lower bounds are within
    /// the gap of the best values; returns the smallest lower bounds `(σ, τ)`.
    ///
    /// The grid is taken [`CERT_CHUNK`] intervals at a time, and such a span is split at its
    /// middle grid sample (no new evaluation) until it is one grid interval; only those are
    /// bisected with new samples. Far from the minima a span certifies at once, so the bounds
    /// are formed for a few hundred spans rather than for every grid interval.
    fn run(
        &mut self,
        omega: &[f64],
        sigma: &[f64],
        s0: f64,
        best_s: &mut (f64, f64),
        best_t: &mut (f64, f64),
    ) -> (f64, f64) {
        // (a, f(a), b, f(b), grid index of a, grid index of b); OFF_GRID for new samples.
        const OFF_GRID: usize = usize::MAX;
        let n = omega.len();
        let mut stack: Vec<(f64, f64, f64, f64, usize, usize)> =
            Vec::with_capacity(n / CERT_CHUNK + 64);
        if let (Some(&w0), Some(&s_0)) = (omega.first(), sigma.first()) {
            stack.push((0.0, inv(s0), w0, inv(s_0), OFF_GRID, 0));
        }
        let mut i = 0;
        while i + 1 < n {
            let j = (i + CERT_CHUNK).min(n - 1);
            stack.push((omega[i], inv(sigma[i]), omega[j], inv(sigma[j]), i, j));
            i = j;
        }
        let (mut lb_s, mut lb_t) = (f64::INFINITY, f64::INFINITY);
        let mut evals = 0usize;
        while let Some((a, fa, b, fb, ia, ib)) = stack.pop() {
            let (u, k2) = self.f_upper(a, fa, b, fb);
            let s_lb = inv(u);
            let ok_s = s_lb >= best_s.1 * (1.0 - CERT_REL_GAP);
            // The delay bound certified on the interval: the first-order value, or the target
            // within the gap of the best sample when the second-order test passes.
            let t_first = if s_lb >= 2.0 {
                f64::INFINITY
            } else {
                2.0 * (0.5 * s_lb).asin() / b
            };
            let target = best_t.1 * (1.0 - CERT_REL_GAP);
            let t_lb = if t_first >= target {
                t_first
            } else if self.tau_ok((a, fa, b, fb), target, u, k2) {
                target
            } else {
                t_first
            };
            let ok_t = t_lb >= target;
            if ok_s && ok_t {
                lb_s = lb_s.min(s_lb);
                lb_t = lb_t.min(t_lb);
                continue;
            }
            if ia != OFF_GRID && ib != OFF_GRID && ib - ia >= 2 {
                // A span of grid intervals: split at its middle sample.
                let im = (ia + ib) / 2;
                let (wm, fm) = (omega[im], inv(sigma[im]));
                stack.push((a, fa, wm, fm, ia, im));
                stack.push((wm, fm, b, fb, im, ib));
                continue;
            }
            let tiny = b - a <= 1e-13 * b;
            if tiny || evals >= MAX_CERT_EVALS {
                if !tiny {
                    self.failed = true;
                }
                lb_s = lb_s.min(s_lb);
                lb_t = lb_t.min(t_lb);
                continue;
            }
            let mid = if a > 0.0 { (a * b).sqrt() } else { 0.5 * b };
            let sm = self.sigma(mid);
            evals += 1;

            if sm < best_s.1 {
                *best_s = (mid, sm);
            }
            let tm = tau_bound(sm, mid);
            if tm < best_t.1 {
                *best_t = (mid, tm);
            }
            let fm = inv(sm);
            stack.push((a, fa, mid, fm, OFF_GRID, OFF_GRID));
            stack.push((mid, fm, b, fb, OFF_GRID, OFF_GRID));
        }
        (lb_s, lb_t)
    }
}

/// Grid intervals per initial span of the certificate's bisection ([`Certifier::run`]).
const CERT_CHUNK: usize = 32;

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

    /// The closed-form 2×2 σ_min[I + L⁻¹] against 1/σ_max[L(I + L)⁻¹] by LU and faer's SVD,
    /// from small to large magnitudes (squares near the top of the range).
    #[test]
    fn sigma_min_2x2_matches_general_svd() {
        let base = [
            C64::new(1.0, 2.0),
            C64::new(-0.5, 0.1),
            C64::new(3.0, -1.0),
            C64::new(0.2, 0.7),
        ];
        for scale in [1e-3, 1.0, 1e3, 1e150] {
            let l = CMatrix::from_row_slice(2, 2, &base.map(|z| z * scale));
            let t = &l * (CMatrix::identity(2, 2) + &l).lu().try_inverse().unwrap();
            let sv = super::super::linalg::singular_values_complex(&t).unwrap();
            let want = 1.0 / sv[0];
            let got = sigma_from_loop(&l, 2);
            assert!(
                (got - want).abs() < 1e-12 * want,
                "{scale}: {got} vs {want}"
            );
        }
        // I + L singular: 0; L = 0: ∞.
        let minus_i = [-1.0, 0.0, 0.0, -1.0].map(|v| C64::new(v, 0.0));
        assert_eq!(sigma_min_2x2(minus_i, C64::new(1.0, 0.0)), 0.0);
        let zero = [C64::new(0.0, 0.0); 4];
        assert_eq!(sigma_min_2x2(zero, zero[0]), f64::INFINITY);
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

    /// The interval bounds of the certificate against dense sampling (4001 points per
    /// interval) on a lightly damped 2×2 loop with feedthrough: `f_upper` is never below
    /// σ_max T anywhere on the interval, and `tau_ok(t)` holds only where every sample's delay
    /// bound is ≥ t. Intervals of every width from 1e-4 to 3 decades, at and around the
    /// resonance (ζ = 0.01 at 10 rad/s) and the minima.
    #[test]
    fn interval_bounds_hold_on_dense_samples() {
        let a = DMatrix::from_row_slice(
            4,
            4,
            &[
                0.0, 1.0, 0.0, 0.0, -100.0, -0.2, 0.0, 0.0, 0.0, 0.0, -1.0, 0.3, 0.0, 0.0, -0.3,
                -1.0,
            ],
        );
        let b = DMatrix::from_row_slice(4, 2, &[0.0, 0.0, 1.0, 0.5, 1.0, 0.0, 0.2, 1.0]);
        let c = DMatrix::from_row_slice(2, 4, &[3.0, 0.1, 1.0, 0.0, 0.0, 0.2, 0.5, 2.0]);
        let d = DMatrix::from_row_slice(2, 2, &[0.1, 0.0, 0.05, 0.2]);
        let l = StateSpace::new(a, b, c, Some(d)).unwrap();
        let ev = LoopEvaluator::new(&l);
        let t_ev = ev.complementary_evaluator().unwrap();
        let res = t_ev.modal_residues().expect("modal form of T");
        let cert = Certifier::new(t_ev, res);
        let f = |w: f64| inv(cert.sigma(w));
        let (mut checked, mut tau_checked) = (0, 0);
        for (lo, hi) in [
            (0.0, 0.5),
            (9.0, 11.0),
            (9.95, 10.05),
            (9.999, 10.001),
            (0.3, 3.0),
            (1.0, 1000.0),
            (10.0, 10.1),
            (2.0, 2.0002),
        ] {
            let (fa, fb) = (f(lo), f(hi));
            let (u, k2) = cert.f_upper(lo, fa, hi, fb);
            let n = 4000;
            let ws: Vec<f64> = (0..=n)
                .map(|i| lo + (hi - lo) * i as f64 / n as f64)
                .collect();
            let fmax = ws.iter().map(|&w| f(w)).fold(0.0f64, f64::max);
            assert!(
                u >= fmax,
                "[{lo}, {hi}]: bound {u} below sampled max {fmax}"
            );
            checked += 1;
            // The smallest sampled delay bound, and targets just above and below it.
            let tmin = ws
                .iter()
                .filter(|w| **w > 0.0)
                .map(|&w| tau_bound(cert.sigma(w), w))
                .fold(f64::INFINITY, f64::min);
            if tmin.is_finite() {
                for t in [tmin * 1.001, tmin * (1.0 - 1e-3), tmin * 0.5, tmin * 0.9] {
                    if cert.tau_ok((lo, fa, hi, fb), t, u, k2) {
                        assert!(t <= tmin, "[{lo}, {hi}]: τ ≥ {t} claimed, sampled {tmin}");
                        tau_checked += 1;
                    }
                }
            }
        }
        assert_eq!(checked, 8);
        assert!(tau_checked >= 4, "the τ test never passed ({tau_checked})");
    }

    #[test]
    fn envelope() {
        assert!((phase_loss_envelope(1.0, 0.5) - 2.0 * 0.25f64.sin()).abs() < 1e-15);
        assert_eq!(phase_loss_envelope(10.0, 1.0), 2.0);
    }
}
