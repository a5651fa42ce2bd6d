//! Closed-form robustness insight: the paper's Eq. 30 approximation of σ_min[I + (KG)⁻¹] and
//! the literal aeroelastic-dipole approximations of Eqs. 37–38.
//!
//! **Eq. 30** (2×2 loops, after Eqs. 20–31 of the paper, following Ref. 13 there): with
//! `k_ij g_pq = n_kij n_gpq / φ_ol`, `Δ = ψ_K ψ_G / φ_ol`, `det(I + KG) = φ_cl / φ_ol`,
//! `σ_min ≈ |φ_cl(jω)| / (|n₁₁|² + |n₁₂|² + |n₂₁|² + |n₂₂|²)^{1/2}` with
//! `n₁₁ = n_k21 n_g12 + n_k22 n_g22 + ψ_Kψ_G`, `n₁₂ = n_k11 n_g12 + n_k12 n_g22`,
//! `n₂₁ = n_k21 n_g11 + n_k22 n_g21`, `n₂₂ = n_k11 n_g11 + n_k12 n_g21 + ψ_Kψ_G`.
//! The denominator is written as `|D(jω)|` with `D` the stable spectral factor of the even
//! polynomial `P(s) = Σ n_ij(s) n_ij(−s)` (roots of P in the open left half plane; gain
//! `√|lead P|`), which gives Eq. 33's printed form `|φ_cl| / (gain·|Π(jω − p)|)`.
//!
//! **Eqs. 37–38**: the open-loop aeroelastic pole terms `(ω²)_f1`, `(2ζω)_f1` and the q′/δC
//! zero terms, written literally from the stability derivatives of Eq. 39.

use super::model::Derivatives;
use crate::core::error::{numerical, CoreResult};
use crate::core::lti::linalg::{fro, C64};
use crate::core::lti::poly::{Poly, Zpk};
use crate::core::lti::statespace::{FreqEvaluator, StateSpace};

/// Numerator polynomials of a 2×2 transfer matrix over a common denominator.
#[derive(Clone, Debug, PartialEq)]
pub struct PolyMatrix2 {
    /// `n[i][j]`: numerator of entry (i, j).
    pub n: [[Poly; 2]; 2],
    /// The common denominator (monic).
    pub den: Poly,
    /// Transmission-zero polynomial ψ = den·det (as a polynomial).
    pub psi: Poly,
}

impl PolyMatrix2 {
    /// From a 2×2 state-space system: numerators of the SISO entries (no cancellation) over
    /// det(sI − A), and ψ from the transmission zeros (0 when det ≡ 0).
    pub fn from_state_space(sys: &StateSpace) -> CoreResult<Self> {
        if sys.n_inputs() != 2 || sys.n_outputs() != 2 {
            return Err(numerical(
                "Eq. 30 approximation",
                format!(
                    "needs a 2×2 loop, got {}×{}",
                    sys.n_outputs(),
                    sys.n_inputs()
                ),
            ));
        }
        let den = sys.char_poly()?;
        let entry = |i: usize, j: usize| -> CoreResult<Poly> {
            let sub = sys.select(&[i], &[j]);
            match sub.siso_zpk(0, 0) {
                Ok(z) => Ok(z.numerator()),
                // an identically zero entry
                Err(_) if sys.n_states() == 0 || is_zero_channel(&sub) => Ok(Poly::zero()),
                Err(e) => Err(e),
            }
        };
        let n = [[entry(0, 0)?, entry(0, 1)?], [entry(1, 0)?, entry(1, 1)?]];
        let psi = match sys.zero_polynomial() {
            Ok(z) => z.numerator(),
            Err(_) => Poly::zero(),
        };
        Ok(PolyMatrix2 { n, den, psi })
    }
}

/// Whether a SISO system is identically zero (every Markov parameter and D vanish).
pub fn is_zero_channel(sub: &StateSpace) -> bool {
    // All Markov parameters c·Aᵏ·b (k < n) and d vanish (relative to ‖c‖‖A‖ᵏ‖b‖).
    if sub.d[(0, 0)] != 0.0 {
        return false;
    }
    let an = fro(&sub.a).max(1.0);
    let mut scale = (fro(&sub.c) * fro(&sub.b)).max(f64::MIN_POSITIVE);
    let mut ck = sub.c.clone();
    for _ in 0..sub.n_states() {
        if (&ck * &sub.b)[(0, 0)].abs() > 1e-12 * scale {
            return false;
        }
        ck = &ck * &sub.a;
        scale *= an;
    }
    true
}

/// The Eq. 30 approximation of a design.
#[derive(Clone, Debug, PartialEq)]
pub struct SigmaApprox {
    /// The four numerators of Eq. 31.
    pub n: [[Poly; 2]; 2],
    /// φ_cl: its roots (the closed-loop poles) are the approximation's "zeros".
    pub phi_cl: Poly,
    /// The approximation in ZPK form: `zeros` = closed-loop poles, `poles` = spectral-factor
    /// roots, `gain` = spectral-factor gain, so σ ≈ |Π(jω − z)| / (gain·|Π(jω − p)|).
    pub form: Zpk,
    /// Frequencies of the comparison (rad/s).
    pub omega_rad_s: Vec<f64>,
    /// The approximation on that grid.
    pub approx: Vec<f64>,
    /// Largest |approx − exact| / exact over the grid.
    pub max_rel_error: f64,
    /// Why the approximation could not be formed (an auxiliary result: the design stands
    /// without it); `None` when it is available.
    pub unavailable: Option<String>,
    /// Whether the closed form (`n`, `phi_cl`, `form`) was formed: only for loops of at most
    /// [`APPROX_MAX_STATES`] states (beyond, its polynomials leave the range of f64 and the
    /// approximation is evaluated on the grid from the state space instead).
    pub closed_form: bool,
    /// A warning when the approximation does not apply here (its error beyond
    /// [`APPROX_WARN_REL`], or the closed form not formed).
    pub warning: Option<String>,
}

/// Largest loop order (K states + G states) for which Eq. 30's polynomials are formed.
pub const APPROX_MAX_STATES: usize = 16;

/// Relative error above which the approximation gets a warning.
pub const APPROX_WARN_REL: f64 = 0.05;

/// The a-priori bound of Eq. 30 with exact inputs: for a 2×2 `M = I + L⁻¹`,
/// `σ_max ≤ ‖M‖_F ≤ √2·σ_max`, so `|det M|/‖M‖_F` lies in `[σ_min/√2, σ_min]`: at most
/// `1 − 1/√2` (29.3 %) low.
pub const APPROX_ERROR_BOUND: f64 = 1.0 - std::f64::consts::FRAC_1_SQRT_2;

/// The warning for a measured maximum relative error (None when within [`APPROX_WARN_REL`]).
fn warning_for(max_rel_error: f64, closed_form: bool, n_states: usize) -> Option<String> {
    if !closed_form {
        return Some(format!(
            "closed form not formed for a {n_states}-state loop (its polynomials exceed the \
             range of f64 beyond {APPROX_MAX_STATES} states); |det M|/‖M‖_F evaluated on the \
             grid, max rel. error {:.1} % (bound {:.1} %)",
            100.0 * max_rel_error,
            100.0 * APPROX_ERROR_BOUND
        ));
    }
    if max_rel_error.is_nan() || max_rel_error > APPROX_WARN_REL {
        let what = if max_rel_error.is_finite() && max_rel_error <= APPROX_ERROR_BOUND + 1e-3 {
            format!("{:.1} %", 100.0 * max_rel_error)
        } else if max_rel_error.is_finite() && max_rel_error < 10.0 {
            format!(
                "{:.1} %, beyond its exact-arithmetic bound of {:.1} %: the polynomial form \
                 lost accuracy",
                100.0 * max_rel_error,
                100.0 * APPROX_ERROR_BOUND
            )
        } else {
            format!(
                "> 1000 % (bound {:.1} %): the polynomial form lost accuracy",
                100.0 * APPROX_ERROR_BOUND
            )
        };
        return Some(format!(
            "the approximation does not apply here: max rel. error {what}; read σ_min from \
             the exact sweep"
        ));
    }
    None
}

impl SigmaApprox {
    /// The printed (Eq. 33/42) form: zero–pole pairs within `cancel_tol` (relative) cancelled
    /// and roots beyond `fold_beyond_rad_s` folded into the gain (|jω − r| ≈ |r| for
    /// ω ≪ |r|). Same convention as [`SigmaApprox::form`]: σ ≈ |Π(jω − z)| / (gain·|Π(jω − p)|).
    pub fn reduced(&self, cancel_tol: f64, fold_beyond_rad_s: f64) -> Zpk {
        let mut z = self.form.clone();
        z.cancel(cancel_tol);
        let mut gain = z.gain;
        z.zeros.retain(|r| {
            let far = r.norm() > fold_beyond_rad_s;
            if far {
                gain /= r.norm();
            }
            !far
        });
        z.poles.retain(|r| {
            let far = r.norm() > fold_beyond_rad_s;
            if far {
                gain *= r.norm();
            }
            !far
        });
        z.gain = gain;
        z
    }

    /// Evaluates the approximation at ω.
    pub fn eval(&self, omega_rad_s: f64) -> f64 {
        let s = C64::new(0.0, omega_rad_s);
        let mut v = 1.0 / self.form.gain;
        for z in &self.form.zeros {
            v *= (s - z).norm();
        }
        for p in &self.form.poles {
            v /= (s - p).norm();
        }
        v
    }
}

/// Builds the Eq. 30 approximation for the compensator `k` (y → u, u = −K y) and plant `g`
/// (both 2×2), with the exact σ_min samples `exact` on `omega_rad_s` for the error.
///
/// The approximation is auxiliary: when it cannot be formed (a loop that is not 2×2, a
/// polynomial root finder that fails) the result carries the reason in
/// [`SigmaApprox::unavailable`] (with `approx` all NaN) instead of failing the design.
pub fn sigma_approximation(
    k: &StateSpace,
    g: &StateSpace,
    closed_loop_poles: &[C64],
    omega_rad_s: &[f64],
    exact: &[f64],
) -> CoreResult<SigmaApprox> {
    sigma_approximation_with(k, g, None, closed_loop_poles, omega_rad_s, exact)
}

/// [`sigma_approximation`] with the evaluator of `L = K·G` when the caller has one (the
/// loop's shared [`crate::core::lti::robustness::LoopEvaluator`]); used only above
/// [`APPROX_MAX_STATES`], where the approximation is sampled from L on the grid.
pub fn sigma_approximation_with(
    k: &StateSpace,
    g: &StateSpace,
    loop_ev: Option<&FreqEvaluator>,
    closed_loop_poles: &[C64],
    omega_rad_s: &[f64],
    exact: &[f64],
) -> CoreResult<SigmaApprox> {
    Ok(
        try_sigma_approximation(k, g, loop_ev, closed_loop_poles, omega_rad_s, exact)
            .unwrap_or_else(|e| SigmaApprox {
                n: Default::default(),
                phi_cl: Poly::from_roots(1.0, closed_loop_poles),
                form: Zpk {
                    gain: f64::NAN,
                    zeros: Vec::new(),
                    poles: Vec::new(),
                },
                omega_rad_s: omega_rad_s.to_vec(),
                approx: vec![f64::NAN; omega_rad_s.len()],
                max_rel_error: f64::NAN,
                closed_form: false,
                warning: Some(format!("not available: {e}")),
                unavailable: Some(e.to_string()),
            }),
    )
}

fn try_sigma_approximation(
    k: &StateSpace,
    g: &StateSpace,
    loop_ev: Option<&FreqEvaluator>,
    closed_loop_poles: &[C64],
    omega_rad_s: &[f64],
    exact: &[f64],
) -> CoreResult<SigmaApprox> {
    let n_states = k.n_states() + g.n_states();
    if n_states > APPROX_MAX_STATES {
        return grid_approximation(k, g, loop_ev, closed_loop_poles, omega_rad_s, exact);
    }
    let kp = PolyMatrix2::from_state_space(k)?;
    let gp = PolyMatrix2::from_state_space(g)?;
    let psi = kp.psi.mul(&gp.psi);
    let nk = &kp.n;
    let ng = &gp.n;
    let n11 = nk[1][0]
        .mul(&ng[0][1])
        .add(&nk[1][1].mul(&ng[1][1]))
        .add(&psi);
    let n12 = nk[0][0].mul(&ng[0][1]).add(&nk[0][1].mul(&ng[1][1]));
    let n21 = nk[1][0].mul(&ng[0][0]).add(&nk[1][1].mul(&ng[1][0]));
    let n22 = nk[0][0]
        .mul(&ng[0][0])
        .add(&nk[0][1].mul(&ng[1][0]))
        .add(&psi);
    let n = [[n11, n12], [n21, n22]];
    let mut p = Poly::zero();
    for row in &n {
        for e in row {
            p = p.add(&e.mul(&e.reflect()));
        }
    }
    let p = p.trim_relative(1e-14);
    if p.is_zero() {
        // A zero loop (K = 0): σ_min = ∞ exactly, and so is the approximation.
        return Ok(SigmaApprox {
            n,
            phi_cl: Poly::from_roots(1.0, closed_loop_poles),
            form: Zpk {
                gain: 0.0,
                zeros: closed_loop_poles.to_vec(),
                poles: Vec::new(),
            },
            omega_rad_s: omega_rad_s.to_vec(),
            approx: vec![f64::INFINITY; omega_rad_s.len()],
            max_rel_error: 0.0,
            unavailable: None,
            closed_form: true,
            warning: None,
        });
    }
    let roots = p.roots()?;
    let mut stable: Vec<C64> = roots.iter().copied().filter(|r| r.re < 0.0).collect();
    // Roots on the axis (Re = 0) come in pairs; take one of each.
    let on_axis: Vec<C64> = roots
        .iter()
        .copied()
        .filter(|r| r.re >= 0.0 && r.re.abs() <= 1e-9 * (1.0 + r.norm()))
        .collect();
    stable.extend(on_axis.iter().step_by(2));
    let gain = p.leading().abs().sqrt();
    let phi_cl = Poly::from_roots(1.0, closed_loop_poles);
    let form = Zpk {
        gain,
        zeros: closed_loop_poles.to_vec(),
        poles: stable,
    };
    let mut out = SigmaApprox {
        n,
        phi_cl,
        form,
        omega_rad_s: omega_rad_s.to_vec(),
        approx: Vec::new(),
        max_rel_error: 0.0,
        unavailable: None,
        closed_form: true,
        warning: None,
    };
    out.approx = omega_rad_s.iter().map(|&w| out.eval(w)).collect();
    out.max_rel_error = max_rel(&out.approx, exact);
    out.warning = warning_for(out.max_rel_error, true, n_states);
    Ok(out)
}

fn max_rel(approx: &[f64], exact: &[f64]) -> f64 {
    approx
        .iter()
        .zip(exact)
        .filter(|(_, e)| e.is_finite() && **e > 0.0)
        .map(|(a, e)| {
            let r = (a - e).abs() / e;
            if r.is_nan() {
                f64::INFINITY
            } else {
                r
            }
        })
        .fold(0.0, f64::max)
}

/// Eq. 30 for a loop too large for its polynomials: `|det M|/‖M‖_F`, `M = I + L⁻¹`, on the
/// grid, with `L = K·G` from the state space (modal form, O(n) per frequency); written without
/// L⁻¹ as `|1 + tr L + det L| / ‖adj L + det L·I‖_F`.
fn grid_approximation(
    k: &StateSpace,
    g: &StateSpace,
    loop_ev: Option<&FreqEvaluator>,
    closed_loop_poles: &[C64],
    omega_rad_s: &[f64],
    exact: &[f64],
) -> CoreResult<SigmaApprox> {
    let n_states = k.n_states() + g.n_states();
    let own;
    let ev = match loop_ev {
        Some(ev) => ev,
        None => {
            own = FreqEvaluator::new_sweep(&g.series(k)?);
            &own
        }
    };
    let one = C64::new(1.0, 0.0);
    let approx: Vec<f64> = omega_rad_s
        .iter()
        .map(|&w| match ev.eval(C64::new(0.0, w)) {
            Ok(m) if m.nrows() == 2 && m.ncols() == 2 => {
                let (a, b, c, d) = (m[(0, 0)], m[(0, 1)], m[(1, 0)], m[(1, 1)]);
                let det = a * d - b * c;
                let num = (one + a + d + det).norm();
                let fro =
                    ((d + det).norm_sqr() + (a + det).norm_sqr() + b.norm_sqr() + c.norm_sqr())
                        .sqrt();
                if fro == 0.0 {
                    f64::INFINITY
                } else {
                    num / fro
                }
            }
            _ => f64::NAN,
        })
        .collect();
    let max_rel_error = max_rel(&approx, exact);
    let zero = || [[Poly::zero(), Poly::zero()], [Poly::zero(), Poly::zero()]];
    Ok(SigmaApprox {
        n: zero(),
        phi_cl: Poly::zero(),
        form: Zpk {
            gain: f64::NAN,
            zeros: closed_loop_poles.to_vec(),
            poles: Vec::new(),
        },
        omega_rad_s: omega_rad_s.to_vec(),
        approx,
        max_rel_error,
        unavailable: None,
        closed_form: false,
        warning: warning_for(max_rel_error, false, n_states),
    })
}

/// One literal approximation: the two terms the paper prints and their sum.
#[derive(Clone, Debug, PartialEq)]
pub struct LiteralTerm {
    /// The dominant (structural) term.
    pub first: f64,
    /// The coupling term (added; the paper prints Eq. 38's as "− (−x)").
    pub second: f64,
    /// first + second.
    pub total: f64,
    /// The exact value from the assembled state-space model.
    pub exact: f64,
}

/// The literal aeroelastic-dipole approximations of Eqs. 37–38.
#[derive(Clone, Debug, PartialEq)]
pub struct LiteralDipole {
    /// Eq. 37: (ω²)_f1 (1/s²).
    pub omega_sq_f1: LiteralTerm,
    /// Eq. 37: (2ζω)_f1 (1/s).
    pub two_zeta_omega_f1: LiteralTerm,
    /// Eq. 38: ω² of the q′/δC aeroelastic zeros (1/s²).
    pub omega_sq_zero: LiteralTerm,
    /// Eq. 38: 2ζω of the q′/δC aeroelastic zeros (1/s).
    pub two_zeta_omega_zero: LiteralTerm,
}

fn term(first: f64, second: f64, exact: f64) -> LiteralTerm {
    LiteralTerm {
        first,
        second,
        total: first + second,
        exact,
    }
}

/// Eqs. 37–38 from the derivatives; `exact_pole`/`exact_zero` are the aeroelastic pole and
/// q′/δC zero (upper half plane) of the model they are compared with.
pub fn literal_dipole(d: &Derivatives, exact_pole: C64, exact_zero: C64) -> LiteralDipole {
    let w2 = d.omega1_sq_minus_F1eta;
    let c = d.one_plus_Zq_over_V;
    let damp = d.two_zeta1_omega1_minus_F1etadot;
    let phi = d.phi1_prime;
    let md = d.M_dC - phi * d.F1_dC;
    let omega_sq_f1 = term(w2, c * d.M_eta * d.F1_alpha / w2, exact_pole.norm_sqr());
    let two_zeta_omega_f1 = term(
        damp,
        (d.M_eta * d.F1_q + (d.Z_eta_over_V + c * d.M_etadot) * d.F1_alpha) / w2,
        -2.0 * exact_pole.re,
    );
    let omega_sq_zero = term(
        w2 * d.M_dC / md,
        -(d.M_eta + phi * c * d.M_alpha) / phi,
        exact_zero.norm_sqr(),
    );
    let two_zeta_omega_zero = term(
        (damp * d.M_dC + phi * d.M_q * d.F1_dC) / md,
        -(phi * c * d.Z_alpha_over_V * d.M_alpha * d.F1_dC) / (w2 * d.M_dC),
        -2.0 * exact_zero.re,
    );
    LiteralDipole {
        omega_sq_f1,
        two_zeta_omega_f1,
        omega_sq_zero,
        two_zeta_omega_zero,
    }
}
