//! The model-following synthesis (paper Eqs. 8–15) and loop transfer recovery.
//!
//! **LQR.** With the followed outputs `y = Hx`, the model `ẋ_m = A_m x_m + B_m δ` (H_m = I) and
//! `G = −A_m`, the integrand `(ė + Ge)ᵀQ(ė + Ge)` of Eq. 12 loses its x_m terms and becomes
//! `‖M z + HB u‖²_Q` with `z = [x, δ]`, `M = [HA − A_m H, −B_m]` and `δ̇ = −100δ`. So the LQR has
//! `Q_z = MᵀQM`, cross term `N = MᵀQ·HB`, `R_u = (HB)ᵀQ·HB + ρI`, and `u = −Kz`
//! (`K = [K_x, K_δ]`, Eq. 13). As ρ → 0 the closed-loop poles approach the model's and the
//! (mirrored) transmission zeros of (A, B, H).
//!
//! **LTR** (Doyle & Stein 1979): a Kalman filter on the feedback measurements with process
//! noise `W = I + q²BBᵀ` and `V = I`; the compensator `K(s) = K_x(sI − A + BK_x + LC_y)⁻¹L`
//! recovers the state-feedback loop `K_x(sI − A)⁻¹B` as q → ∞.

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use super::analytic::{sigma_approximation_with, SigmaApprox};
use super::classical::{
    closed_loop_channels_with_poles, hurwitz, loop_robustness_with, SweepOptions,
};
use super::inputs::InputField;
use super::plant::{modes, ChannelTf, Mode, PlantAnalysis};
use super::symmetric_locus::{ModalRhoLocus, SymmetricLocus};
use crate::core::error::{CoreError, CoreResult};
use crate::core::lti::linalg::{eig, sigma_min_real, C64};
use crate::core::lti::poly::{match_to, Zpk};
use crate::core::lti::riccati::{care, care_warm, kalman, CareSolution, KalmanSolution};
use crate::core::lti::rlocus::{ParametricLocus, POLY_LOCUS_MAX_N};
use crate::core::lti::robustness::{analyze_with, LoopEvaluator, Robustness};
use crate::core::lti::statespace::StateSpace;

/// The followed model of Eq. 14: α_m/δ = k_α/(s² + 2ζωn s + ωn²),
/// q_m/δ = k_q(s + z_q)/(s² + 2ζωn s + ωn²).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct FollowedModel {
    /// Natural frequency (rad/s).
    pub wn: f64,
    /// Damping ratio.
    pub zeta: f64,
    /// α gain k_α (rad/s² per rad).
    pub alpha_gain: f64,
    /// q gain k_q.
    pub q_gain: f64,
    /// q zero z_q (1/s).
    pub q_zero: f64,
}

impl Default for FollowedModel {
    /// The paper's model (Eq. 14).
    fn default() -> Self {
        Self::paper()
    }
}

impl FollowedModel {
    /// Eq. 14: poles −0.89 ± j0.91, α_m/δ = −3.5/…, q_m/δ = −3.3(s + 0.36)/….
    pub fn paper() -> Self {
        let wn = (0.89f64 * 0.89 + 0.91 * 0.91).sqrt();
        FollowedModel {
            wn,
            zeta: 0.89 / wn,
            alpha_gain: -3.5,
            q_gain: -3.3,
            q_zero: 0.36,
        }
    }

    /// (A_m, B_m) with x_m = [α_m, q_m]: a11 = −z_q, b = [0, k_q], a12 = k_α/k_q,
    /// a22 = −2ζωn − a11, a21 = (a11·a22 − ωn²)/a12.
    pub fn matrices(&self) -> CoreResult<(DMatrix<f64>, DMatrix<f64>)> {
        for (name, v) in [
            ("model wn", self.wn),
            ("model zeta", self.zeta),
            ("model alpha gain", self.alpha_gain),
            ("model q gain", self.q_gain),
            ("model q zero", self.q_zero),
        ] {
            if !v.is_finite() {
                return Err(bad(name, v, "must be finite"));
            }
        }
        if self.wn <= 0.0 {
            return Err(bad("model wn", self.wn, "must be positive"));
        }
        if self.q_gain == 0.0 || self.alpha_gain == 0.0 {
            return Err(bad(
                "model gains",
                self.q_gain * self.alpha_gain,
                "the α and q gains of Eq. 14 must be non-zero",
            ));
        }
        let a11 = -self.q_zero;
        let a12 = self.alpha_gain / self.q_gain;
        let a22 = -2.0 * self.zeta * self.wn - a11;
        let a21 = (a11 * a22 - self.wn * self.wn) / a12;
        Ok((
            DMatrix::from_row_slice(2, 2, &[a11, a12, a21, a22]),
            DMatrix::from_row_slice(2, 1, &[0.0, self.q_gain]),
        ))
    }
}

fn bad(name: &str, v: f64, reason: &str) -> CoreError {
    CoreError::InvalidParameter {
        name: name.to_string(),
        value: v.to_string(),
        reason: reason.to_string(),
    }
}

/// Model-following design parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct MfParams {
    /// Control weight ρ (R = ρI).
    pub rho: f64,
    /// Q weights on the followed outputs (α, q).
    pub q_weights: [f64; 2],
    /// The followed model.
    pub model: FollowedModel,
    /// LTR recovery gain q.
    pub ltr_q: f64,
    /// The ρ locus range (ρ falls from `.1` to `.0`), log spaced.
    pub rho_range: (f64, f64),
    /// Points on the ρ locus.
    pub rho_points: usize,
    /// Relative tolerance of the compensator's pole–zero cancellations.
    pub cancel_tol: f64,
}

impl Default for MfParams {
    fn default() -> Self {
        MfParams {
            rho: 70.0,
            q_weights: [1.0, 1.0],
            model: FollowedModel::paper(),
            ltr_q: 1000.0,
            rho_range: (1e-3, 1e4),
            rho_points: 100,
            cancel_tol: 1e-3,
        }
    }
}

/// The LTR compensator.
#[derive(Clone, Debug, PartialEq)]
pub struct Compensator {
    /// K(s) (y_fb → u, u = −K(s) y_fb).
    pub ss: StateSpace,
    /// Entries K_ij(s) in ZPK form after near cancellations, row-major.
    pub entries: Vec<Vec<Zpk>>,
    /// Pole–zero pairs cancelled per entry.
    pub cancelled: Vec<Vec<usize>>,
    /// ψ_K = φ_K·det K(s).
    pub psi_k: Zpk,
    /// Why some ZPK forms above could not be computed (display only: those entries have gain
    /// NaN and the poles only); `None` when all are available.
    pub unavailable: Option<String>,
}

/// The model-following design.
#[derive(Clone, Debug)]
pub struct MfDesign {
    /// Parameters used.
    pub params: MfParams,
    /// State-feedback gain K (m×(n+1)), z = [x, δ].
    pub k: DMatrix<f64>,
    /// The LQR solution.
    pub lqr: CareSolution,
    /// Poles of A_z − B_z K (includes the δ pole −100).
    pub state_feedback_poles: Vec<C64>,
    /// Modes (complex pairs) of the closed loop.
    pub modes: Vec<Mode>,
    /// Closed loop from δ (state feedback; identical with the LTR observer).
    pub closed_loop: StateSpace,
    /// Closed-loop transfer functions from δ (Table 3).
    pub closed_loop_tfs: Vec<ChannelTf>,
    /// Locus of the closed-loop poles versus ρ (Fig. 8).
    pub rho_locus: ParametricLocus,
    /// Robustness of the state-feedback loop K_x(sI − A)⁻¹B.
    pub robustness_state_feedback: Robustness,
    /// Robustness with the LTR compensator, L = K(s)G(s) (Fig. 12).
    pub robustness: Robustness,
    /// Kalman-filter gain L.
    pub kalman_gain: DMatrix<f64>,
    /// Observer poles eig(A − LC_y).
    pub observer_poles: Vec<C64>,
    /// The compensator.
    pub compensator: Compensator,
    /// Eq. 30/42 approximation with the LTR compensator.
    pub analytic: SigmaApprox,
}

/// The pole of the command state δ in the augmented problem (δ̇ = −100δ, s⁻¹): A_z − B_z·K
/// has it besides the poles of A − B·K_x.
pub const COMMAND_POLE: f64 = -100.0;

/// The augmented LQR problem of a model-following design.
#[derive(Clone, Debug, PartialEq)]
pub struct MfProblem {
    /// A_z = blkdiag(A, −100).
    pub az: DMatrix<f64>,
    /// B_z = [B; 0].
    pub bz: DMatrix<f64>,
    /// Q_z = MᵀQM.
    pub qz: DMatrix<f64>,
    /// N = MᵀQ·HB.
    pub n: DMatrix<f64>,
    /// (HB)ᵀQ·HB.
    pub r0: DMatrix<f64>,
    /// The weighted output `‖M z + HB·u‖` as a system: `T(s) = M(sI − A_z)⁻¹B_z + HB`.
    pub cost_output: StateSpace,
    /// Q = diag(q_weights).
    pub q_weights: [f64; 2],
}

impl MfProblem {
    /// Sets up the augmented problem (checks that H·B is invertible).
    pub fn new(plant: &PlantAnalysis, h: &DMatrix<f64>, params: &MfParams) -> CoreResult<Self> {
        let sys = &plant.sys;
        let (nx, m) = (sys.n_states(), sys.n_inputs());
        let (am, bm) = params.model.matrices()?;
        if h.nrows() != 2 || m != 2 {
            return Err(CoreError::InvalidParameter {
                name: "followed".into(),
                value: format!("{} outputs, {m} inputs", h.nrows()),
                reason: "the model of Eq. 14 has two outputs (α, q) and needs two inputs".into(),
            });
        }
        for (i, w) in params.q_weights.iter().enumerate() {
            if !(w.is_finite() && *w > 0.0) {
                return Err(bad(&format!("Q weight {}", i + 1), *w, "must be positive"));
            }
        }
        let hb = h * &sys.b;
        let smin = sigma_min_real(&hb);
        let smax = hb.norm();
        if smin.is_nan() || smin <= 1e-12 * smax {
            return Err(CoreError::InvalidParameter {
                name: "followed".into(),
                value: format!("σ_min(H·B) = {smin:.3e}"),
                reason: "H·B is singular: the followed outputs cannot be commanded independently \
                         (model following needs H·B square and invertible)"
                    .into(),
            });
        }
        let mut mm = DMatrix::zeros(2, nx + 1);
        mm.view_mut((0, 0), (2, nx))
            .copy_from(&(h * &sys.a - &am * h));
        mm.view_mut((0, nx), (2, 1)).copy_from(&(-&bm));
        let q = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(&params.q_weights));
        let mut az = DMatrix::zeros(nx + 1, nx + 1);
        az.view_mut((0, 0), (nx, nx)).copy_from(&sys.a);
        az[(nx, nx)] = COMMAND_POLE;
        let mut bz = DMatrix::zeros(nx + 1, m);
        bz.view_mut((0, 0), (nx, m)).copy_from(&sys.b);
        let cost_output = StateSpace::new(az.clone(), bz.clone(), mm.clone(), Some(hb.clone()))?;
        Ok(MfProblem {
            az,
            bz,
            qz: mm.transpose() * &q * &mm,
            n: mm.transpose() * &q * &hb,
            r0: hb.transpose() * &q * &hb,
            cost_output,
            q_weights: params.q_weights,
        })
    }

    fn r(&self, rho: f64) -> DMatrix<f64> {
        &self.r0 + DMatrix::identity(self.r0.nrows(), self.r0.ncols()) * rho
    }

    /// The LQR at ρ (cold start).
    pub fn solve(&self, rho: f64) -> CoreResult<CareSolution> {
        check_rho(rho)?;
        Ok(care(
            &self.az,
            &self.bz,
            &self.qz,
            &self.r(rho),
            Some(&self.n),
        )?)
    }

    /// The LQR at ρ warm-started from a nearby solution.
    pub fn solve_warm(&self, rho: f64, x0: &DMatrix<f64>) -> CoreResult<CareSolution> {
        check_rho(rho)?;
        Ok(care_warm(
            &self.az,
            &self.bz,
            &self.qz,
            &self.r(rho),
            Some(&self.n),
            x0,
        )?)
    }

    /// Closed-loop poles versus ρ, falling from `range.1` to `range.0` in `points` log steps.
    ///
    /// Method: the symmetric root locus ([`SymmetricLocus`], one degree-n root-finding per
    /// point), accepted when it reproduces the LQR poles at the current ρ (`current`) and a
    /// Riccati solve at the smallest ρ to [`LOCUS_CHECK_TOL`]; otherwise (or when the
    /// polynomials cannot be formed) the LQR is solved at every point, warm-started along the
    /// sweep ([`MfProblem::rho_locus_riccati`]). The same as [`MfProblem::rho_sweep`] then
    /// [`MfProblem::rho_locus_on`].
    pub fn rho_locus(
        &self,
        range: (f64, f64),
        points: usize,
        current: &CareSolution,
        rho: f64,
    ) -> CoreResult<ParametricLocus> {
        self.rho_locus_on(&self.rho_sweep(range, points)?, current, rho)
    }

    /// The part of [`MfProblem::rho_locus`] that does not depend on the current ρ: the ρ
    /// values, and the symmetric locus over them when it can be formed and reproduces a
    /// Riccati solve at the smallest ρ; above [`POLY_LOCUS_MAX_N`] states the modal
    /// continuation's columns instead (from an LQR solve at the middle ρ of the sweep), so a
    /// move of ρ only moves the markers.
    pub fn rho_sweep(&self, range: (f64, f64), points: usize) -> CoreResult<RhoSweep> {
        let values = rho_values(range, points)?;
        // Above POLY_LOCUS_MAX_N states no degree-n polynomial is formed: the modal
        // continuation (from an LQR solve at the middle ρ) instead of the symmetric locus.
        let (symmetric, modal) = if self.cost_output.n_states() > POLY_LOCUS_MAX_N {
            let modal = (|| {
                let mid = values.get(values.len() / 2).copied()?;
                let start = self.solve(mid).ok()?;
                self.modal_columns(&values, &start, mid)
            })();
            (None, modal)
        } else {
            let symmetric = (|| {
                let sl = SymmetricLocus::new(&self.cost_output, self.q_weights).ok()?;
                let cols = sl.sweep(&values).ok()?;
                let last = values.last().copied()?;
                let at_last = self.solve(last).ok()?;
                let ok = cols
                    .last()
                    .is_some_and(|c| poles_agree(c, &at_last.closed_loop_poles));
                ok.then(|| {
                    let locus = ParametricLocus::from_columns(
                        "rho",
                        values.clone(),
                        cols,
                        f64::NAN,
                        Vec::new(),
                    );
                    (sl, locus)
                })
            })();
            (symmetric, None)
        };
        Ok(RhoSweep {
            values,
            symmetric,
            modal,
        })
    }

    /// The ρ locus of `sweep` with its markers at the current ρ: the symmetric locus when it
    /// also reproduces the LQR poles `current` at `rho`, else a Riccati solve at every point.
    pub fn rho_locus_on(
        &self,
        sweep: &RhoSweep,
        current: &CareSolution,
        rho: f64,
    ) -> CoreResult<ParametricLocus> {
        if let Some((sl, locus)) = &sweep.symmetric {
            let at_current = sl.sweep(&[rho]).ok();
            if at_current
                .as_ref()
                .and_then(|c| c.first())
                .is_some_and(|c| poles_agree(c, &current.closed_loop_poles))
            {
                let mut locus = locus.clone();
                locus.current_value = rho;
                locus.current_poles.clone_from(&current.closed_loop_poles);
                return Ok(locus);
            }
        }
        let cols = match &sweep.modal {
            Some(cols) => cols.clone(),
            None => self.riccati_columns(&sweep.values)?,
        };
        Ok(ParametricLocus::from_columns(
            "rho",
            sweep.values.clone(),
            cols,
            rho,
            current.closed_loop_poles.clone(),
        ))
    }

    /// [`MfProblem::rho_locus`] by a warm-started LQR solve at every point (the reference).
    pub fn rho_locus_riccati(
        &self,
        range: (f64, f64),
        points: usize,
        current: &CareSolution,
        rho: f64,
    ) -> CoreResult<ParametricLocus> {
        self.locus_by(range, points, current, rho, |values| {
            self.riccati_columns(values)
        })
    }

    /// [`MfProblem::rho_locus`] by the symmetric root locus alone (no check against the LQR).
    pub fn rho_locus_symmetric(
        &self,
        range: (f64, f64),
        points: usize,
        current: &CareSolution,
        rho: f64,
    ) -> CoreResult<ParametricLocus> {
        self.locus_by(range, points, current, rho, |values| {
            SymmetricLocus::new(&self.cost_output, self.q_weights)?.sweep(values)
        })
    }

    /// The locus over the ρ values of `range` and `points`, with the poles of `columns`.
    fn locus_by(
        &self,
        range: (f64, f64),
        points: usize,
        current: &CareSolution,
        rho: f64,
        columns: impl FnOnce(&[f64]) -> CoreResult<Vec<Vec<C64>>>,
    ) -> CoreResult<ParametricLocus> {
        let values = rho_values(range, points)?;
        let cols = columns(&values)?;
        Ok(ParametricLocus::from_columns(
            "rho",
            values,
            cols,
            rho,
            current.closed_loop_poles.clone(),
        ))
    }

    /// The columns by the modal return-difference continuation ([`ModalRhoLocus`]): from the
    /// LQR poles `current` at `rho` to the nearest swept ρ, then along the sweep both ways (an LQR solve
    /// at a point where it does not converge); accepted when
    /// it reproduces a Riccati solve at the smallest ρ to [`LOCUS_CHECK_TOL`].
    fn modal_columns(
        &self,
        values: &[f64],
        current: &CareSolution,
        rho: f64,
    ) -> Option<Vec<Vec<C64>>> {
        let ml = ModalRhoLocus::new(&self.cost_output, self.q_weights)?;
        let i0 = (0..values.len()).min_by(|&a, &b| {
            (values[a] / rho)
                .ln()
                .abs()
                .total_cmp(&(values[b] / rho).ln().abs())
        })?;
        let start = ml
            .sweep_from(&[rho, values[i0]], &current.closed_loop_poles)?
            .pop()?;
        // Where the continuation stalls (rarely: near-double roots), one LQR solve.
        let lqr = |r: f64| self.solve(r).ok().map(|s| s.closed_loop_poles);
        let fwd = ml.sweep_with(&values[i0..], &start, lqr)?;
        let back_values: Vec<f64> = values[..=i0].iter().rev().copied().collect();
        let mut cols = ml.sweep_with(&back_values, &start, lqr)?;
        cols.reverse();
        cols.pop(); // values[i0] is fwd[0]
        cols.extend(fwd);
        let last = values.last().copied()?;
        let at_last = self.solve(last).ok()?;
        let want = &at_last.closed_loop_poles;
        let got = cols.last()?;
        let ok = got.len() == want.len()
            && match_to(want, got.to_vec())
                .iter()
                .zip(want)
                .all(|(g, w)| (g - w).norm() <= LOCUS_CHECK_TOL * w.norm().max(1.0));
        ok.then_some(cols)
    }

    fn riccati_columns(&self, values: &[f64]) -> CoreResult<Vec<Vec<C64>>> {
        let mut cols = Vec::with_capacity(values.len());
        let mut prev: Option<DMatrix<f64>> = None;
        let mut before: Option<DMatrix<f64>> = None;
        for &r in values {
            let sol = match (&prev, &before) {
                // Predictor: X is smooth in log ρ and the points are equally spaced in log ρ,
                // so 2X₁ − X₀ starts Newton–Kleinman closer than X₁ (care_warm falls back to
                // the cold solver if the guess is not stabilizing: same solution either way).
                (Some(x1), Some(x0)) => self.solve_warm(r, &(x1 * 2.0 - x0))?,
                (Some(x), None) => self.solve_warm(r, x)?,
                _ => self.solve(r)?,
            };
            cols.push(sol.closed_loop_poles);
            before = prev.take();
            prev = Some(sol.x);
        }
        Ok(cols)
    }
}

/// Relative agreement (`|Δs| ≤ tol·max(|s|, 1)`) the symmetric ρ locus must reach against the
/// LQR before it is used.
pub const LOCUS_CHECK_TOL: f64 = 1e-8;

/// The ρ values of a locus and the checked symmetric locus over them
/// ([`MfProblem::rho_sweep`]).
#[derive(Clone, Debug, PartialEq)]
pub struct RhoSweep {
    /// ρ, falling log-evenly.
    pub values: Vec<f64>,
    /// The symmetric locus and its poles at `values` (markers unset), when it could be formed
    /// and agreed with the LQR at the smallest ρ.
    pub symmetric: Option<(SymmetricLocus, ParametricLocus)>,
    /// Above [`POLY_LOCUS_MAX_N`] states: the poles at `values` by the modal continuation
    /// ([`ModalRhoLocus`]), when it converged and reproduced a Riccati solve at the smallest ρ.
    pub modal: Option<Vec<Vec<C64>>>,
}

/// `got` matches `want` pole for pole to [`LOCUS_CHECK_TOL`].
fn poles_agree(got: &[C64], want: &[C64]) -> bool {
    got.len() == want.len()
        && match_to(want, got.to_vec())
            .iter()
            .zip(want)
            .all(|(g, w)| (g - w).norm() <= LOCUS_CHECK_TOL * w.norm().max(1.0))
}

/// `points` values of ρ falling log-evenly from `range.1` to `range.0`.
fn rho_values(range: (f64, f64), points: usize) -> CoreResult<Vec<f64>> {
    check_rho(range.0)?;
    check_rho(range.1)?;
    let points = points.max(2);
    let (l0, l1) = (range.1.log10(), range.0.log10());
    Ok((0..points)
        .map(|k| 10f64.powf(l0 + (l1 - l0) * k as f64 / (points - 1) as f64))
        .collect())
}

fn check_rho(rho: f64) -> CoreResult<()> {
    if !(rho.is_finite() && rho > 0.0) {
        return Err(CoreError::InvalidParameter {
            name: "ρ".into(),
            value: rho.to_string(),
            reason: "the control weight ρ must be a positive finite number".into(),
        });
    }
    Ok(())
}

/// The LTR Kalman filter on the feedback measurements for recovery gain `q`: `W = I + q²BBᵀ`,
/// `V = I` (a function of the plant and q only: a ρ move reuses it).
///
/// # Errors
/// q negative or not finite; a failed Riccati solve.
pub fn ltr_kalman(plant: &PlantAnalysis, q: f64) -> CoreResult<KalmanSolution> {
    if !(q.is_finite() && q >= 0.0) {
        return Err(CoreError::InvalidParameter {
            name: InputField::LtrQ.name().into(),
            value: q.to_string(),
            reason: "the recovery gain q must be a non-negative finite number".into(),
        });
    }
    let sys = &plant.sys;
    let cy = &plant.g.c;
    let (nx, ny) = (sys.n_states(), cy.nrows());
    let w = DMatrix::identity(nx, nx) + &sys.b * sys.b.transpose() * (q * q);
    let v = DMatrix::identity(ny, ny);
    Ok(kalman(&sys.a, cy, &w, &v)?)
}

/// The LTR compensator's state space `K(s) = K_x(sI − A + BK_x + LC_y)⁻¹L` (Kalman filter on
/// the feedback measurements with `W = I + q²BBᵀ`, `V = I`), the Kalman gain L and the
/// observer poles.
///
/// # Errors
/// As [`ltr_kalman`].
pub fn ltr_state_space(
    plant: &PlantAnalysis,
    kx: &DMatrix<f64>,
    q: f64,
) -> CoreResult<(StateSpace, DMatrix<f64>, Vec<C64>)> {
    ltr_state_space_with(plant, kx, &ltr_kalman(plant, q)?)
}

/// [`ltr_state_space`] with the Kalman filter `kf` of [`ltr_kalman`].
///
/// # Errors
/// Dimension mismatches.
pub fn ltr_state_space_with(
    plant: &PlantAnalysis,
    kx: &DMatrix<f64>,
    kf: &KalmanSolution,
) -> CoreResult<(StateSpace, DMatrix<f64>, Vec<C64>)> {
    let sys = &plant.sys;
    let cy = &plant.g.c;
    let l = kf.gain.clone();
    // With y_fb = C_fb·x + D_fb·u the observer subtracts D_fb·u = −D_fb·K_x·x̂.
    let ak = &sys.a - &sys.b * kx - &l * cy + &l * &plant.g.d * kx;
    let ss = StateSpace::new(ak, l.clone(), kx.clone(), None)?;
    Ok((ss, l, kf.observer_poles.clone()))
}

/// The LTR compensator for state-feedback gain `kx` and the Kalman filter `kf` of
/// [`ltr_kalman`], with its entries in ZPK form (pairs within `cancel_tol` cancelled) and ψ_K.
///
/// # Errors
/// Dimension mismatches; a failed eigenvalue solve of the compensator.
pub fn ltr_compensator(
    plant: &PlantAnalysis,
    kx: &DMatrix<f64>,
    kf: &KalmanSolution,
    cancel_tol: f64,
) -> CoreResult<(Compensator, DMatrix<f64>, Vec<C64>)> {
    let (ss, l, observer_poles) = ltr_state_space_with(plant, kx, kf)?;
    let poles = ss.poles()?;
    // The entries' zeros and ψ_K (one QZ each) side by side.
    let pairs: Vec<(usize, usize)> = (0..ss.n_outputs())
        .flat_map(|i| (0..ss.n_inputs()).map(move |j| (i, j)))
        .collect();
    let (computed, psi) = crate::core::par::join(
        || {
            crate::core::par::map(&pairs, &|&(i, j)| {
                ss.siso_zpk_with_poles(i, j, poles.clone())
            })
        },
        || ss.zero_polynomial(),
    );
    let mut unavailable = None;
    let mut fallback = |e: CoreError| {
        unavailable.get_or_insert_with(|| e.to_string());
        Zpk {
            gain: f64::NAN,
            zeros: Vec::new(),
            poles: poles.clone(),
        }
    };
    let mut entries = Vec::new();
    let mut cancelled = Vec::new();
    let mut computed = computed.into_iter();
    for _ in 0..ss.n_outputs() {
        let mut row = Vec::new();
        let mut crow = Vec::new();
        for z in computed.by_ref().take(ss.n_inputs()) {
            let mut z = z.unwrap_or_else(&mut fallback);
            crow.push(if z.gain.is_nan() {
                0
            } else {
                z.cancel(cancel_tol)
            });
            row.push(z);
        }
        entries.push(row);
        cancelled.push(crow);
    }
    let psi_k = psi.unwrap_or_else(|e| {
        let mut z = fallback(e);
        z.poles.clear();
        z
    });
    Ok((
        Compensator {
            ss,
            entries,
            cancelled,
            psi_k,
            unavailable,
        },
        l,
        observer_poles,
    ))
}

/// The state-feedback closed loop of a model-following design at one LQR solution.
#[derive(Clone, Debug, PartialEq)]
pub struct MfLoop {
    /// State-feedback gain K = [K_x, K_δ].
    pub k: DMatrix<f64>,
    /// K_x (the columns of K on the plant states).
    pub kx: DMatrix<f64>,
    /// Poles of A_z − B_z K (includes the δ pole −100).
    pub state_feedback_poles: Vec<C64>,
    /// Modes of `state_feedback_poles`.
    pub modes: Vec<Mode>,
    /// Closed loop from δ: (A − B·K_x, −B·K_δ, C).
    pub closed_loop: StateSpace,
    /// Closed-loop transfer functions from δ (Table 3).
    pub closed_loop_tfs: Vec<ChannelTf>,
    /// Poles of A − B·K_x.
    pub closed_loop_poles: Vec<C64>,
    /// The state-feedback loop K_x(sI − A)⁻¹B.
    pub sf_loop: StateSpace,
}

/// The state-feedback closed loop for the LQR solution `lqr` of `problem`.
pub fn mf_loop(
    plant: &PlantAnalysis,
    outputs: &[String],
    problem: &MfProblem,
    lqr: &CareSolution,
) -> CoreResult<MfLoop> {
    let sys = &plant.sys;
    let nx = sys.n_states();
    let k = lqr.gain.clone();
    let kx = k.columns(0, nx).into_owned();
    let kd = k.columns(nx, 1).into_owned();
    let state_feedback_poles = eig(&(&problem.az - &problem.bz * &k))?;
    let closed_loop = StateSpace::new(
        &sys.a - &sys.b * &kx,
        -(&sys.b * &kd),
        &sys.c - &sys.d * &kx,
        Some(-(&sys.d * &kd)),
    )?;
    let closed_loop_poles = eig(&closed_loop.a)?;
    let closed_loop_tfs =
        closed_loop_channels_with_poles(&closed_loop, outputs, "delta", &closed_loop_poles)?;
    let sf_loop = StateSpace::new(sys.a.clone(), sys.b.clone(), kx.clone(), None)?;
    Ok(MfLoop {
        k,
        kx,
        modes: modes(&state_feedback_poles),
        state_feedback_poles,
        closed_loop,
        closed_loop_tfs,
        closed_loop_poles,
        sf_loop,
    })
}

/// The LTR compensator for the state-feedback gain of `lp`, its Kalman gain and the observer
/// poles ([`ltr_compensator`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Ltr {
    /// The compensator.
    pub compensator: Compensator,
    /// Kalman-filter gain L.
    pub kalman_gain: DMatrix<f64>,
    /// Observer poles eig(A − LC_y).
    pub observer_poles: Vec<C64>,
}

/// [`ltr_compensator`] as one stage result.
pub fn ltr(plant: &PlantAnalysis, kx: &DMatrix<f64>, q: f64, cancel_tol: f64) -> CoreResult<Ltr> {
    ltr_with(plant, kx, &ltr_kalman(plant, q)?, cancel_tol)
}

/// [`ltr`] with the Kalman filter `kf` of [`ltr_kalman`] (the pipeline keeps it while ρ moves).
///
/// # Errors
/// As [`ltr_compensator`].
pub fn ltr_with(
    plant: &PlantAnalysis,
    kx: &DMatrix<f64>,
    kf: &KalmanSolution,
    cancel_tol: f64,
) -> CoreResult<Ltr> {
    let (compensator, kalman_gain, observer_poles) = ltr_compensator(plant, kx, kf, cancel_tol)?;
    Ok(Ltr {
        compensator,
        kalman_gain,
        observer_poles,
    })
}

/// The poles of the loop with the LTR compensator: the state-feedback closed loop's and the
/// observer's (separation principle).
pub fn ltr_closed_loop_poles(lp: &MfLoop, ltr: &Ltr) -> Vec<C64> {
    let mut all_cl = lp.closed_loop_poles.clone();
    all_cl.extend(ltr.observer_poles.iter().copied());
    all_cl
}

/// The loop with the LTR compensator, L = K(s)G(s) (Fig. 12), at the plant input.
pub fn ltr_loop(plant: &PlantAnalysis, ltr: &Ltr) -> CoreResult<StateSpace> {
    plant.g.series(&ltr.compensator.ss)
}

/// The LTR loop's complementary sensitivity `T = L(I + L)⁻¹` (L = K(s)G(s) at the plant
/// input) realized in the coordinates `(e, x)`, `e = x − x̂` the observer error:
///
/// ```text
/// A_T = [A − L C_fb      0    ]   B_T = [B − L D_fb]   C_T = [−K_x  K_x]   D_T = 0
///       [  B K_x     A − B K_x]         [    B     ]
/// ```
///
/// Derivation: with w injected at the plant input, `x′ = Ax + B(w − K_x x̂)`,
/// `x̂′ = A_k x̂ + L(C_fb x + D_fb(w − K_x x̂))` and `A_k = A − BK_x − LC_fb + LD_fb K_x`
/// ([`ltr_state_space`]), so `e′ = (A − LC_fb)e + (B − LD_fb)w` and
/// `x′ = (A − BK_x)x + BK_x e + Bw`; T's output is the compensator's, `K_x x̂ = K_x(x − e)`.
/// Why: the state matrix is block lower triangular (the observer, then the state-feedback
/// closed loop), so its evaluator splits into two well-conditioned modal forms instead of the
/// whole 2n-state closed loop, whose eigen-decomposition the near pole–zero cancellations of
/// the recovery defeat (then an O(n²) Hessenberg solve per frequency). Only the compensator's
/// own form: `K(s)` with no feedthrough and output matrix K_x (it is built that way).
///
/// # Errors
/// Dimension mismatches (a compensator not of [`ltr_state_space`]'s form).
pub fn ltr_complementary(plant: &PlantAnalysis, ltr: &Ltr) -> CoreResult<StateSpace> {
    let g = &plant.g;
    let k = &ltr.compensator.ss;
    let (nx, m) = (g.n_states(), g.n_inputs());
    let kx = &k.c;
    let l = &ltr.kalman_gain;
    if k.n_states() != nx || kx.nrows() != m || kx.ncols() != nx || l.nrows() != nx {
        return Err(CoreError::Dimension {
            what: "LTR compensator (observer form)".into(),
            expected: format!("{nx} states, {m} outputs, Kalman gain with {nx} rows"),
            got: format!(
                "{} states, {} outputs, Kalman gain {}×{}",
                k.n_states(),
                kx.nrows(),
                l.nrows(),
                l.ncols()
            ),
        });
    }
    let bk = &g.b * kx;
    let mut a = DMatrix::zeros(2 * nx, 2 * nx);
    a.view_mut((0, 0), (nx, nx)).copy_from(&(&g.a - l * &g.c));
    a.view_mut((nx, 0), (nx, nx)).copy_from(&bk);
    a.view_mut((nx, nx), (nx, nx)).copy_from(&(&g.a - &bk));
    let mut b = DMatrix::zeros(2 * nx, m);
    b.view_mut((0, 0), (nx, m)).copy_from(&(&g.b - l * &g.d));
    b.view_mut((nx, 0), (nx, m)).copy_from(&g.b);
    let mut c = DMatrix::zeros(m, 2 * nx);
    c.view_mut((0, 0), (m, nx)).copy_from(&(-kx));
    c.view_mut((0, nx), (m, nx)).copy_from(kx);
    StateSpace::new(a, b, c, None)
}

/// The evaluators of the LTR loop ([`ltr_loop`]) with T from [`ltr_complementary`].
pub fn ltr_loop_evaluator(plant: &PlantAnalysis, ltr: &Ltr) -> CoreResult<LoopEvaluator> {
    Ok(LoopEvaluator::with_complementary(
        &ltr_loop(plant, ltr)?,
        ltr_complementary(plant, ltr)?,
    ))
}

/// σ_min and τ_max with the LTR compensator, L = K(s)G(s) (Fig. 12); the grid is refined at
/// the features of the state-feedback closed loop.
pub fn ltr_robustness(
    plant: &PlantAnalysis,
    lp: &MfLoop,
    ltr: &Ltr,
    sweep: &SweepOptions,
) -> CoreResult<Robustness> {
    let lev = ltr_loop_evaluator(plant, ltr)?;
    ltr_robustness_with(plant, lp, ltr, &lev, sweep)
}

/// [`ltr_robustness`] on the evaluator `lev` of [`ltr_loop`].
pub fn ltr_robustness_with(
    plant: &PlantAnalysis,
    lp: &MfLoop,
    ltr: &Ltr,
    lev: &LoopEvaluator,
    sweep: &SweepOptions,
) -> CoreResult<Robustness> {
    let features = plant.sweep_features(&lp.closed_loop_poles);
    analyze_with(
        lev,
        sweep.omega_range_rad_s,
        sweep.n_base,
        &features,
        hurwitz(&ltr_closed_loop_poles(lp, ltr)),
    )
}

/// The Eq. 30/42 approximation of σ_min with the LTR compensator (`lev`: the evaluator of
/// [`ltr_loop`]).
pub fn ltr_approximation(
    plant: &PlantAnalysis,
    lp: &MfLoop,
    ltr: &Ltr,
    lev: &LoopEvaluator,
    robustness: &Robustness,
    sweep: &SweepOptions,
) -> CoreResult<SigmaApprox> {
    let (w_plot, s_plot) = robustness.within(sweep.omega_range_rad_s);
    sigma_approximation_with(
        &ltr.compensator.ss,
        &plant.g,
        Some(lev.loop_evaluator()),
        &ltr_closed_loop_poles(lp, ltr),
        &w_plot,
        &s_plot,
    )
}

/// Synthesises the model-following design with LTR (the stages of
/// [`Pipeline`](super::pipeline::Pipeline), run in order without memoization).
pub fn design_model_following(
    plant: &PlantAnalysis,
    h: &DMatrix<f64>,
    outputs: &[String],
    params: &MfParams,
    sweep: &SweepOptions,
) -> CoreResult<MfDesign> {
    let problem = MfProblem::new(plant, h, params)?;
    let lqr = problem.solve(params.rho)?;
    let rho_locus = problem.rho_locus(params.rho_range, params.rho_points, &lqr, params.rho)?;
    let lp = mf_loop(plant, outputs, &problem, &lqr)?;
    let sf_lev = LoopEvaluator::new(&lp.sf_loop);
    let robustness_state_feedback =
        loop_robustness_with(plant, &sf_lev, &lp.closed_loop_poles, sweep)?;
    let l = ltr(plant, &lp.kx, params.ltr_q, params.cancel_tol)?;
    let lev = ltr_loop_evaluator(plant, &l)?;
    let robustness = ltr_robustness_with(plant, &lp, &l, &lev, sweep)?;
    let analytic = ltr_approximation(plant, &lp, &l, &lev, &robustness, sweep)?;
    Ok(MfDesign::assemble(
        *params,
        lqr,
        lp,
        rho_locus,
        robustness_state_feedback,
        l,
        robustness,
        analytic,
    ))
}

impl MfDesign {
    /// The design from its stages' results.
    #[allow(clippy::too_many_arguments)]
    pub fn assemble(
        params: MfParams,
        lqr: CareSolution,
        lp: MfLoop,
        rho_locus: ParametricLocus,
        robustness_state_feedback: Robustness,
        ltr: Ltr,
        robustness: Robustness,
        analytic: SigmaApprox,
    ) -> Self {
        MfDesign {
            params,
            k: lp.k,
            lqr,
            state_feedback_poles: lp.state_feedback_poles,
            modes: lp.modes,
            closed_loop: lp.closed_loop,
            closed_loop_tfs: lp.closed_loop_tfs,
            rho_locus,
            robustness_state_feedback,
            robustness,
            kalman_gain: ltr.kalman_gain,
            observer_poles: ltr.observer_poles,
            compensator: ltr.compensator,
            analytic,
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::core::design::model::Model;
    use crate::core::lti::linalg::CMatrix;
    use crate::core::lti::statespace::FreqEvaluator;

    /// The default model-following design of `model` up to the LTR compensator.
    pub(crate) fn ltr_design(model: &Model) -> (PlantAnalysis, MfLoop, Ltr) {
        let plant = PlantAnalysis::new(model).unwrap();
        let params = MfParams::default();
        let pr = MfProblem::new(&plant, &model.followed_plant().c, &params).unwrap();
        let lqr = pr.solve(params.rho).unwrap();
        let lp = mf_loop(&plant, &model.outputs, &pr, &lqr).unwrap();
        let l = ltr(&plant, &lp.kx, params.ltr_q, params.cancel_tol).unwrap();
        (plant, lp, l)
    }

    /// The 96-state LTR loop K(s)G(s) evaluates block by block (no O(n³) solve of the
    /// 192-state whole): its poles are the eigenvalues of the whole, and its values those of
    /// the Hessenberg solve of the whole.
    #[test]
    fn the_96_state_ltr_loop_evaluates_as_a_cascade() {
        let model = Model::repo_file("assets/models/elastic_transport_96.toml");
        let (plant, _, l) = ltr_design(&model);
        let sys = ltr_loop(&plant, &l).unwrap();
        let ev = FreqEvaluator::new_series(&sys);
        assert_eq!(ev.form(), "cascade");
        let want = eig(&sys.a).unwrap();
        let got = match_to(&want, ev.poles().expect("the blocks' poles"));
        for (g, w) in got.iter().zip(&want) {
            assert!((g - w).norm() <= 1e-7 * w.norm().max(1.0), "{g} vs {w}");
        }
        let hess = FreqEvaluator::new(&sys);
        for w in [0.01, 0.3, 1.3, 6.0, 40.0, 300.0] {
            let s = C64::new(0.0, w);
            let (a, b) = (ev.eval(s).unwrap(), hess.eval(s).unwrap());
            assert!((&a - &b).norm() <= 1e-7 * b.norm(), "ω = {w}: {a} vs {b}");
        }
    }

    /// T of the LTR loop in observer-error coordinates ([`ltr_complementary`]) is the loop's
    /// `L(I + L)⁻¹` — computed from L's own evaluator, 2×2 algebra per frequency — on the
    /// paper's model and the 24- and 96-state ones; above [`SERIES_T_MIN_STATES`] it
    /// evaluates block by block, and the paper's LTR loop stays certifiable.
    #[test]
    fn ltr_complementary_is_the_loops_t() {
        use crate::core::lti::robustness::SERIES_T_MIN_STATES;
        for file in [
            None,
            Some("tests/models/elastic_transport_24.toml"),
            Some("assets/models/elastic_transport_96.toml"),
        ] {
            let model = file.map_or_else(Model::elastic_transport, Model::repo_file);
            let (plant, _, l) = ltr_design(&model);
            let lev = ltr_loop_evaluator(&plant, &l).unwrap();
            let t_ev = lev.complementary_evaluator().expect("T").clone();
            let n_t = 2 * plant.g.n_states();
            if n_t > SERIES_T_MIN_STATES {
                assert_eq!(t_ev.form(), "cascade", "{file:?}");
            } else {
                assert!(
                    lev.certifiable(),
                    "{file:?}: the paper's LTR loop is certifiable"
                );
            }
            let eye = CMatrix::identity(2, 2);
            for w in [0.01, 0.3, 1.3, 6.0, 40.0, 300.0, 5e3] {
                let s = C64::new(0.0, w);
                let lw = lev.loop_evaluator().eval(s).unwrap();
                let want = &lw * (&eye + &lw).try_inverse().expect("I + L invertible");
                let got = t_ev.eval(s).unwrap();
                let err = (&got - &want).norm();
                assert!(
                    err <= 1e-8 * want.norm(),
                    "{file:?} ω = {w}: {got} vs {want}"
                );
            }
        }
    }
}
