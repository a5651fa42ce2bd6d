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

/// The return-difference identity of the module docs in modal form, for models whose
/// polynomials would over- or underflow (no polynomial is formed).
///
/// With `A = VΛV⁻¹` (one O(n³) eigen-decomposition, [`crate::core::lti::eigen::Eigen`]),
/// `T(s) = D + Σⱼ Rⱼ/(s − λⱼ)`, `Rⱼ = (MV)ⱼ(V⁻¹B)ⱼ` (rank one), and
/// `p(w) = φ(s)φ(−s)·det(ρI + T(−s)ᵀQT(s))`, `w = s²`, has the n roots whose stable square
/// roots are the closed-loop poles. Its logarithmic derivative
/// `dlog p/dw = [Σⱼ (1/(s − λⱼ) + 1/(s + λⱼ)) + tr(M⁻¹M′)]/(2s)`,
/// `M = ρI + T(−s)ᵀQT(s)`, costs O(n) per root, so each ρ is one Aberth–Ehrlich iteration in
/// w (O(n²) per sweep) warm-started from the previous ρ.
#[derive(Clone, Debug)]
pub struct ModalRhoLocus {
    lambda: Vec<C64>,
    /// `(MV)ⱼ`: the two output weights of mode j.
    cv: Vec<[C64; 2]>,
    /// `(V⁻¹B)ⱼ`: the two input weights of mode j.
    vb: Vec<[C64; 2]>,
    d: [[f64; 2]; 2],
    q: [f64; 2],
    scale: f64,
}

/// Accepted relative disagreement of the modal T(s) with the Hessenberg evaluation.
const RHO_MODAL_TOL: f64 = 1e-9;

/// Largest accepted `‖V‖_F·‖V⁻¹‖_F / n`.
const RHO_MAX_COND: f64 = 1e6;

type M2 = [[C64; 2]; 2];

fn m2_mul(a: &M2, b: &M2) -> M2 {
    let mut o = [[C64::new(0.0, 0.0); 2]; 2];
    for (i, row) in o.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = a[i][0] * b[0][j] + a[i][1] * b[1][j];
        }
    }
    o
}

fn m2_t(a: &M2) -> M2 {
    [[a[0][0], a[1][0]], [a[0][1], a[1][1]]]
}

impl ModalRhoLocus {
    /// The modal form of `t` (two inputs, two outputs) with `Q = diag q`; `None` when A is
    /// defective or ill conditioned, or the modal form does not reproduce T(s).
    pub fn new(t: &StateSpace, q: [f64; 2]) -> Option<Self> {
        let n = t.n_states();
        if n == 0 || t.n_inputs() != 2 || t.n_outputs() != 2 {
            return None;
        }
        let e = crate::core::lti::eigen::Eigen::new(&t.a).ok()?;
        let vinv = e.inverse_vectors().ok()?;
        let v = e.vectors();
        let cond = v.norm() * vinv.norm() / n as f64;
        if !(cond.is_finite() && cond <= RHO_MAX_COND) {
            return None;
        }
        let mv = crate::core::lti::linalg::real_times_complex(&t.c, v);
        let vb = &vinv * crate::core::lti::linalg::to_complex(&t.b);
        let lambda = e.values().to_vec();
        let scale = lambda.iter().fold(1e-300f64, |m, l| m.max(l.norm()));
        let ml = ModalRhoLocus {
            cv: (0..n).map(|j| [mv[(0, j)], mv[(1, j)]]).collect(),
            vb: (0..n).map(|j| [vb[(j, 0)], vb[(j, 1)]]).collect(),
            lambda,
            d: [[t.d[(0, 0)], t.d[(0, 1)]], [t.d[(1, 0)], t.d[(1, 1)]]],
            q,
            scale,
        };
        ml.agrees(t).then_some(ml)
    }

    /// Number of closed-loop poles.
    pub fn n_poles(&self) -> usize {
        self.lambda.len()
    }

    fn t_of(&self, s: C64) -> M2 {
        let mut o = [[C64::new(0.0, 0.0); 2]; 2];
        for (i, row) in o.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = C64::new(self.d[i][j], 0.0);
            }
        }
        for ((l, c), b) in self.lambda.iter().zip(&self.cv).zip(&self.vb) {
            let t = (s - l).inv();
            for (i, row) in o.iter_mut().enumerate() {
                for (j, v) in row.iter_mut().enumerate() {
                    *v += c[i] * b[j] * t;
                }
            }
        }
        o
    }

    fn agrees(&self, t: &StateSpace) -> bool {
        let ev = crate::core::lti::statespace::FreqEvaluator::new(t);
        let (lo, _) = crate::core::lti::linalg::modulus_band(&self.lambda);
        let mut w = 0.1 * lo;
        while w < 10.0 * self.scale {
            for s in [C64::new(-0.05 * w, w), C64::new(0.3 * w, 0.7 * w)] {
                let Ok(g) = ev.eval(s) else { continue };
                let m = self.t_of(s);
                let scale = g.iter().fold(0.0f64, |a, v| a.max(v.norm()));
                let mut err = 0.0f64;
                for i in 0..2 {
                    for j in 0..2 {
                        err = err.max((m[i][j] - g[(i, j)]).norm());
                    }
                }
                if err.is_nan() || err > RHO_MODAL_TOL * scale {
                    return false;
                }
            }
            w *= 4.0;
        }
        true
    }

    /// `d log p / dw` at `w` (s = √w); `None` where `det M = 0` exactly, i.e. `w` is a root
    /// to the last bit (the iteration then lands on it: on the 300-state aircraft 37 of 100 ρ
    /// steps did, and each fell back to a Riccati solve while this returned NaN).
    fn log_derivative(&self, rho: f64, w: C64) -> Option<C64> {
        let mut s = w.sqrt();
        if s.norm() < 1e-150 {
            s = C64::new(1e-150, 0.0);
        }
        let zero = C64::new(0.0, 0.0);
        let mut sphi = zero;
        let mut tp = [[zero; 2]; 2];
        let mut tm = [[zero; 2]; 2];
        let mut dtp = [[zero; 2]; 2];
        let mut dtm = [[zero; 2]; 2];
        for i in 0..2 {
            for j in 0..2 {
                tp[i][j] = C64::new(self.d[i][j], 0.0);
                tm[i][j] = tp[i][j];
            }
        }
        // A root exactly at a pole or a mirrored pole (an uncontrollable mode, e.g. the
        // δ state's −100) would divide by zero: nudge by a rounding-size amount.
        let nudge = |d: C64, l: &C64| {
            if d.re == 0.0 && d.im == 0.0 {
                C64::new(1e-15 * (1.0 + l.norm()), 0.0)
            } else {
                d
            }
        };
        for ((l, c), b) in self.lambda.iter().zip(&self.cv).zip(&self.vb) {
            let t = nudge(s - l, l).inv();
            let u = nudge(s + l, l).inv();
            sphi += t + u;
            let (t2, u2) = (t * t, u * u);
            for i in 0..2 {
                for j in 0..2 {
                    let r = c[i] * b[j];
                    tp[i][j] += r * t;
                    tm[i][j] -= r * u;
                    dtp[i][j] -= r * t2;
                    dtm[i][j] += r * u2;
                }
            }
        }
        let qd = |m: &M2| -> M2 {
            [
                [m[0][0] * self.q[0], m[0][1] * self.q[0]],
                [m[1][0] * self.q[1], m[1][1] * self.q[1]],
            ]
        };
        let mut mm = m2_mul(&m2_t(&tm), &qd(&tp));
        mm[0][0] += rho;
        mm[1][1] += rho;
        let a1 = m2_mul(&m2_t(&dtm), &qd(&tp));
        let a2 = m2_mul(&m2_t(&tm), &qd(&dtp));
        let mp = [
            [a1[0][0] + a2[0][0], a1[0][1] + a2[0][1]],
            [a1[1][0] + a2[1][0], a1[1][1] + a2[1][1]],
        ];
        let det = mm[0][0] * mm[1][1] - mm[0][1] * mm[1][0];
        if det.re == 0.0 && det.im == 0.0 {
            return None;
        }
        // tr(adj(M)·M′)
        let tr =
            mm[1][1] * mp[0][0] - mm[0][1] * mp[1][0] - mm[1][0] * mp[0][1] + mm[0][0] * mp[1][1];
        Some((sphi + tr / det) / (s * 2.0))
    }

    /// The n roots in w at ρ by the Aberth–Ehrlich iteration from `guess` (in w); `None`
    /// when some root does not converge within `sweeps` sweeps.
    fn aberth_w(&self, rho: f64, guess: &[C64], sweeps: usize) -> Option<Vec<C64>> {
        let tiny = 1e-8 * self.scale * self.scale;
        crate::core::lti::poly::aberth_by(guess, sweeps, tiny, |w| self.log_derivative(rho, w))
    }

    /// The closed-loop poles at each ρ of `rho` (each column in the previous column's order),
    /// continued from `start`, the poles at `rho[0]` (e.g. from an LQR solve); steps that do
    /// not converge are halved in log ρ (up to 2⁴ sub-steps). `None` when that fails.
    pub fn sweep_from(&self, rho: &[f64], start: &[C64]) -> Option<Vec<Vec<C64>>> {
        self.sweep_with(rho, start, |_| None)
    }

    /// [`ModalRhoLocus::sweep_from`] with `fallback(ρ)` giving the poles at a ρ where the
    /// continuation does not converge (e.g. an LQR solve); `None` when that fails too.
    pub fn sweep_with(
        &self,
        rho: &[f64],
        start: &[C64],
        fallback: impl Fn(f64) -> Option<Vec<C64>>,
    ) -> Option<Vec<Vec<C64>>> {
        let n = self.n_poles();
        if start.len() != n || rho.is_empty() {
            return None;
        }
        let to_w = |s: &[C64]| -> Vec<C64> { s.iter().map(|s| s * s).collect() };
        let to_s = |w: &[C64]| -> Vec<C64> { w.iter().map(|w| -w.sqrt()).collect() };
        let mut w_cur = self.aberth_w(rho[0], &to_w(start), 4 * ABERTH_SWEEPS)?;
        let mut out = vec![to_s(&w_cur)];
        let mut w_before: Option<Vec<C64>> = None;
        for pair in rho.windows(2) {
            let (r0, r1) = (pair[0], pair[1]);
            // Linear predictor in log ρ from the previous point (the sweep is log-spaced).
            let guess: Vec<C64> = match &w_before {
                Some(b) => w_cur.iter().zip(b).map(|(a, b)| a * 2.0 - b).collect(),
                None => w_cur.clone(),
            };
            let next = match self
                .aberth_w(r1, &guess, ABERTH_SWEEPS)
                .or_else(|| self.substeps(r0, r1, &w_cur, 4))
            {
                Some(w) => w,
                None => {
                    let poles = fallback(r1)?;
                    if poles.len() != n {
                        return None;
                    }
                    to_w(&poles)
                }
            };
            let next = match_to(&w_cur, next);
            out.push(to_s(&next));
            w_before = Some(std::mem::replace(&mut w_cur, next));
        }
        Some(out)
    }

    /// From `w0` at ρ `r0` to ρ `r1` in halved log steps.
    fn substeps(&self, r0: f64, r1: f64, w0: &[C64], depth: usize) -> Option<Vec<C64>> {
        if let Some(w) = self.aberth_w(r1, w0, ABERTH_SWEEPS) {
            return Some(w);
        }
        if depth == 0 {
            return None;
        }
        let mid = (r0 * r1).sqrt();
        let wm = self.substeps(r0, mid, w0, depth - 1)?;
        self.substeps(mid, r1, &match_to(w0, wm), depth - 1)
    }
}

/// Aberth sweeps per ρ step before it is halved.
const ABERTH_SWEEPS: usize = 60;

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

    /// On the 96-state aircraft the continuation alone (no LQR fallback) sweeps ρ from 10⁴
    /// down to 10⁻³: an iterate that lands on a root to the last bit (det M = 0 exactly) is
    /// a converged root, not a failed step (it was NaN, and on the 300-state model 37 of 100
    /// steps fell back to a Riccati solve). The last column matches a Riccati solve.
    #[test]
    fn the_rho_continuation_needs_no_riccati_fallback_at_96_states() {
        use crate::core::design::model::Model;
        use crate::core::design::model_following::{MfParams, MfProblem};
        use crate::core::design::plant::PlantAnalysis;
        let model = Model::repo_file("assets/models/elastic_transport_96.toml");
        let plant = PlantAnalysis::new(&model).unwrap();
        let h = model.followed_plant().c;
        let p = MfProblem::new(&plant, &h, &MfParams::default()).unwrap();
        let ml = ModalRhoLocus::new(&p.cost_output, p.q_weights).expect("modal form");
        let rho: Vec<f64> = crate::core::lti::freq::log_grid(1e-3, 1e4, 100)
            .into_iter()
            .rev()
            .collect();
        let start = p.solve(rho[0]).unwrap().closed_loop_poles;
        let cols = ml
            .sweep_with(&rho, &start, |r| panic!("a Riccati fallback at ρ = {r}"))
            .expect("the continuation");
        let want = p.solve(rho[99]).unwrap().closed_loop_poles;
        let got = match_to(&want, cols[99].clone());
        for (g, w) in got.iter().zip(&want) {
            assert!((g - w).norm() <= 1e-6 * w.norm().max(1.0), "{g} vs {w}");
        }
    }
}
