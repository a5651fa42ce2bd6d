//! The symmetric root locus of an LQR versus its control weight ρ (Chang–Letov; Kalman's
//! return-difference identity, see Anderson & Moore, *Optimal Control: Linear Quadratic
//! Methods*, 1990, §6.1, or Kwakernaak & Sivan 1972, §3.8).
//!
//! For `ẋ = Ax + Bu` with the cost `∫ yᵀQy + ρ uᵀu dt`, `y = Mx + Du` (the model-following cost
//! `‖Mz + HB·u‖²_Q`: `Q_z = MᵀQM`, `N = MᵀQD`, `R = DᵀQD + ρI`), the optimal closed loop
//! satisfies
//!
//! ```text
//! [I + K(−sI − A)⁻¹B]ᵀ R [I + K(sI − A)⁻¹B] = ρI + T(−s)ᵀ Q T(s),   T(s) = M(sI − A)⁻¹B + D,
//! ```
//!
//! so, with two inputs, `φ(s) = det(sI − A)`, `n_ij = φ·T_ij` and `ψ = φ·det T`,
//!
//! ```text
//! det R · φ_cl(s) φ_cl(−s) = ρ²·φ(s)φ(−s) + ρ·Σ_ij q_i n_ij(s) n_ij(−s) + det Q·ψ(s)ψ(−s).
//! ```
//!
//! The right side is even in `s`: a polynomial of degree n in `w = s²` whose three coefficient
//! vectors are computed once per (A, B, M, D, Q). The closed-loop poles at each ρ are then
//! `s = −√w` over its n roots (the stable half of the symmetric locus), found by the
//! Aberth–Ehrlich iteration warm-started from the previous ρ — an n-th degree root-finding per
//! point instead of a Riccati solve. Callers check the result against an LQR solve (see
//! [`super::model_following::MfProblem::rho_locus`]).

use crate::core::error::{CoreError, CoreResult};
use crate::core::lti::linalg::{eig, C64};
use crate::core::lti::poly::{aberth_from, match_to, Poly};
use crate::core::lti::statespace::StateSpace;

/// The three even polynomials of the identity, in `w = s²` (ascending powers).
#[derive(Clone, Debug, PartialEq)]
pub struct SymmetricLocus {
    /// `φ(s)φ(−s)` in w.
    pub phi2: Vec<f64>,
    /// `Σ q_i n_ij(s)n_ij(−s)` in w.
    pub cross: Vec<f64>,
    /// `det Q · ψ(s)ψ(−s)` in w.
    pub psi2: Vec<f64>,
}

fn numerical(reason: impl Into<String>) -> CoreError {
    CoreError::Numerical {
        method: "symmetric root locus (Chang–Letov)",
        reason: reason.into(),
    }
}

/// The even part of `p(s)·p(−s)` as a polynomial in `w = s²`; an error when the odd part is
/// not negligible (it vanishes exactly in exact arithmetic).
fn even_in_w(p: &Poly) -> CoreResult<Vec<f64>> {
    let pp = p.mul(&p.reflect());
    let scale = pp.coeffs.iter().fold(0.0f64, |a, c| a.max(c.abs()));
    let mut w = Vec::with_capacity(pp.coeffs.len() / 2 + 1);
    for (k, &c) in pp.coeffs.iter().enumerate() {
        if k % 2 == 0 {
            w.push(c);
        } else if c.abs() > 1e-9 * scale {
            return Err(numerical(format!(
                "p(s)p(−s) has an odd coefficient {c:.3e} (scale {scale:.3e})"
            )));
        }
    }
    Ok(w)
}

/// `n_ij = φ·T_ij`: `d_ij·det(sI − A + b_j c_i/d_ij)` when `d_ij ≠ 0` (one eigenvalue problem),
/// else the SISO zeros and gain ([`StateSpace::siso_zpk`], which keeps all n poles).
fn numerator(t: &StateSpace, i: usize, j: usize) -> CoreResult<Poly> {
    let d = t.d[(i, j)];
    let scale = t.b.column(j).amax() * t.c.row(i).amax();
    if d != 0.0 && d.abs() > 1e-8 * scale {
        let a = &t.a - t.b.column(j) * t.c.row(i) / d;
        return Ok(Poly::from_roots(d, &eig(&a)?));
    }
    Ok(t.siso_zpk(i, j)?.numerator())
}

fn add_into(acc: &mut Vec<f64>, v: &[f64], k: f64) {
    if acc.len() < v.len() {
        acc.resize(v.len(), 0.0);
    }
    for (a, b) in acc.iter_mut().zip(v) {
        *a += k * b;
    }
}

impl SymmetricLocus {
    /// The polynomials for `T(s) = M(sI − A)⁻¹B + D` (`t`, two inputs, two outputs) and the
    /// output weights `q` (Q = diag q).
    pub fn new(t: &StateSpace, q: [f64; 2]) -> CoreResult<Self> {
        if t.n_inputs() != 2 || t.n_outputs() != 2 {
            return Err(numerical(format!(
                "needs a 2×2 weighted output, got {}×{}",
                t.n_outputs(),
                t.n_inputs()
            )));
        }
        let poles = t.poles()?;
        let phi = Poly::from_roots(1.0, &poles);
        let phi2 = even_in_w(&phi)?;
        let mut cross = Vec::new();
        for (i, qi) in q.iter().enumerate() {
            for j in 0..2 {
                add_into(&mut cross, &even_in_w(&numerator(t, i, j)?)?, *qi);
            }
        }
        // ψ = φ·det T = det D·det(sI − A + B D⁻¹ M) when D is invertible.
        let psi = match t.d.clone().try_inverse() {
            Some(dinv) if t.d.determinant().abs() > 1e-12 * t.d.norm().powi(2) => {
                let zeros = eig(&(&t.a - &t.b * dinv * &t.c))?;
                Poly::from_roots(t.d.determinant(), &zeros)
            }
            _ => t.zero_polynomial()?.numerator(),
        };
        let mut psi2 = even_in_w(&psi)?;
        for c in psi2.iter_mut() {
            *c *= q[0] * q[1];
        }
        let all = phi2.iter().chain(&cross).chain(&psi2);
        if all.clone().any(|c| !c.is_finite()) {
            return Err(numerical("the polynomials are not finite"));
        }
        Ok(SymmetricLocus { phi2, cross, psi2 })
    }

    /// Number of closed-loop poles (the state dimension).
    pub fn n_poles(&self) -> usize {
        self.phi2.len().saturating_sub(1)
    }

    /// Coefficients in w of `ρ²φφ* + ρΣq n n* + det Q ψψ*` (trailing zeros removed).
    pub fn coeffs_at(&self, rho: f64, out: &mut Vec<f64>) {
        out.clear();
        add_into(out, &self.phi2, rho * rho);
        add_into(out, &self.cross, rho);
        add_into(out, &self.psi2, 1.0);
        while out.last() == Some(&0.0) {
            out.pop();
        }
    }

    /// The closed-loop poles at each ρ of `rho` (in that order; each column matched to the
    /// previous one), warm-started along the sweep.
    pub fn sweep(&self, rho: &[f64]) -> CoreResult<Vec<Vec<C64>>> {
        let n = self.n_poles();
        let mut out: Vec<Vec<C64>> = Vec::with_capacity(rho.len());
        let mut w_prev: Vec<Vec<C64>> = Vec::with_capacity(2);
        let mut coeffs = Vec::with_capacity(n + 1);
        let mut guess = Vec::with_capacity(n);
        for (idx, &r) in rho.iter().enumerate() {
            self.coeffs_at(r, &mut coeffs);
            if coeffs.len() != n + 1 {
                return Err(numerical(format!("the degree drops at ρ = {r}")));
            }
            let w = match (w_prev.len(), idx) {
                (2, _) => {
                    // Linear predictor in the sweep index (the ρ points are log-spaced).
                    guess.clear();
                    guess.extend(w_prev[1].iter().zip(&w_prev[0]).map(|(a, b)| a * 2.0 - b));
                    match aberth_from(&coeffs, &guess) {
                        Some(w) => w,
                        None => match_to(&guess, Poly::new(coeffs.clone()).roots()?),
                    }
                }
                (1, _) => Poly::new(coeffs.clone()).roots_from(&w_prev[0])?,
                _ => Poly::new(coeffs.clone()).roots()?,
            };
            out.push(w.iter().map(|&w| -w.sqrt()).collect());
            if w_prev.len() == 2 {
                w_prev.remove(0);
            }
            w_prev.push(w);
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::lti::riccati::care;
    use nalgebra::DMatrix;

    /// Closed-loop poles of the LQR of (A, B) with cost ‖Mx + Du‖²_Q + ρ‖u‖², via the CARE.
    fn lqr_poles(t: &StateSpace, q: [f64; 2], rho: f64) -> Vec<C64> {
        let qm = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(&q));
        let (m, d) = (&t.c, &t.d);
        let r = d.transpose() * &qm * d + DMatrix::identity(2, 2) * rho;
        let sol = care(
            &t.a,
            &t.b,
            &(m.transpose() * &qm * m),
            &r,
            Some(&(m.transpose() * &qm * d)),
        )
        .expect("CARE");
        eig(&(&t.a - &t.b * &sol.gain)).expect("eig")
    }

    #[test]
    fn matches_riccati_solves_on_an_unstable_three_state_plant() {
        // Source: the return-difference identity (module docs); reference: the CARE solver.
        let t = StateSpace::new(
            DMatrix::from_row_slice(3, 3, &[0.3, 1.0, 0.0, -2.0, -0.4, 1.5, 0.1, 0.0, -3.0]),
            DMatrix::from_row_slice(3, 2, &[1.0, 0.2, 0.0, 1.0, 0.5, -0.3]),
            DMatrix::from_row_slice(2, 3, &[1.0, 0.5, -0.2, 0.0, 1.0, 0.7]),
            Some(DMatrix::from_row_slice(2, 2, &[0.4, 0.1, -0.2, 0.9])),
        )
        .expect("valid system");
        let q = [2.0, 0.5];
        let sl = SymmetricLocus::new(&t, q).expect("locus");
        assert_eq!(sl.n_poles(), 3);
        let rho: Vec<f64> = (0..40)
            .map(|k| 10f64.powf(3.0 - 6.0 * k as f64 / 39.0))
            .collect();
        let cols = sl.sweep(&rho).expect("sweep");
        for (r, col) in rho.iter().zip(&cols) {
            let want = lqr_poles(&t, q, *r);
            let got = match_to(&want, col.clone());
            for (g, w) in got.iter().zip(&want) {
                // Tolerance: 1e-9 relative (both sides are backward stable to ~1e-13).
                assert!(
                    (g - w).norm() <= 1e-9 * w.norm().max(1.0),
                    "ρ = {r}: {g} vs {w}"
                );
            }
        }
    }
}
