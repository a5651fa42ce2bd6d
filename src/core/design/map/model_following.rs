//! The model-following map's CPU kernel, twin of `shaders/map_mf.wgsl` (the `f32` GPU path
//! uploads [`MfMapData`] and evaluates the compensator per point).
//!
//! ρ × q_ltr: the LQR depends only on ρ and the Kalman filter (LTR, Doyle & Stein 1981:
//! `W = I + q²BBᵀ`, `V = I`) only on q, so each is solved once per grid column/row and reused;
//! the closed-loop poles of the observer-based loop are the state-feedback poles ∪ the observer
//! poles (separation principle). The loop is `L(jω) = K(jω)G(jω)` with the LTR compensator
//! `K(s) = K_x(sI − A + BK_x + L_qC_y)⁻¹L_q`, σ_min[I + L⁻¹] by
//! [`crate::core::lti::robustness::sigma_min_2x2`]; `G(jω)` is tabulated once, and between
//! grid points `G` and `K` are evaluated by Hessenberg solves
//! ([`crate::core::lti::statespace::FreqEvaluator`]).

use nalgebra::DMatrix;

use super::classical::{modal_form, ModalForm};
use super::common::{delay_margin_2x2, det4, summarise, to4, touch_up_point};
use super::sweep::par_map;
use super::{invalid, MapDesign, MapError, MapGain, MapPoint, MapSpec};
use crate::core::design::classical::hurwitz;
use crate::core::design::model::Model;
use crate::core::design::model_following::MfProblem;
use crate::core::design::plant::PlantAnalysis;
use crate::core::error::CoreError;
use crate::core::lti::freq::log_grid;
use crate::core::lti::linalg::{eig, CMatrix, C64};
use crate::core::lti::poly::damping;
use crate::core::lti::riccati::kalman;
use crate::core::lti::robustness::{search_range, sigma_min_2x2};
use crate::core::lti::statespace::{FreqEvaluator, StateSpace};

/// Per-ρ data of a model-following map.
#[derive(Clone, Debug)]
pub struct MfRho {
    /// The swept ρ.
    pub rho: f64,
    /// State-feedback gain `K_x` (inputs × plant states; the LQR gain without its
    /// followed-model column).
    pub kx: DMatrix<f64>,
    /// `A − B·K_x`.
    pub a_bk: DMatrix<f64>,
    /// State-feedback poles (eigenvalues of `A_z − B_z·K`); their modes are reported.
    pub poles: Vec<C64>,
}

/// Per-q data of a model-following map.
#[derive(Clone, Debug)]
pub struct MfQ {
    /// The swept recovery gain q.
    pub q: f64,
    /// Kalman gain `L_q` (plant states × measurements), `W = I + q²BBᵀ`, `V = I`.
    pub l: DMatrix<f64>,
    /// `L_q·C_y`.
    pub lc: DMatrix<f64>,
    /// Observer poles (eigenvalues of `A − L_q·C_y`).
    pub poles: Vec<C64>,
}

/// Everything a model-following map needs, computed once in `f64`: the LQR per ρ, the
/// Kalman filter per q, the table of `G(jω_k)` and the modal form of `G` (shared with the GPU
/// path, which uploads it in `f32`).
#[derive(Clone, Debug)]
pub struct MfMapData {
    /// Frequency grid (rad/s).
    pub omega: Vec<f64>,
    /// G(jω_k), row-major (measurement × input).
    pub g: Vec<[C64; 4]>,
    /// Modal form of `G` for evaluation between grid points (`None` when the poles are
    /// repeated or the reconstruction is inaccurate).
    pub modal: Option<ModalForm>,
    /// One entry per ρ value.
    pub rho: Vec<MfRho>,
    /// One entry per q value.
    pub q: Vec<MfQ>,
    /// Whether ρ is the x axis (else q is).
    pub rho_is_x: bool,
    gev: FreqEvaluator,
    /// [`MapSpec::delay_margin`].
    with_delay: bool,
}

impl MfMapData {
    /// Solves the LQR for every ρ and the Kalman filter for every q of `spec` (which must be
    /// a model-following spec) and tabulates `G(jω)`.
    ///
    /// # Errors
    /// [`MapError::InvalidSpec`] for a bad spec or a model without two inputs and two
    /// measurements, [`MapError::Core`] when a Riccati equation or an eigenvalue problem fails.
    pub fn new(plant: &PlantAnalysis, model: &Model, spec: &MapSpec) -> Result<Self, MapError> {
        spec.validate()?;
        if spec.design != MapDesign::ModelFollowing {
            return Err(invalid("design", "MfMapData needs a model-following spec"));
        }
        let sys = &plant.sys;
        let cy = &plant.g.c;
        if plant.g.n_inputs() != 2 || plant.g.n_outputs() != 2 || plant.n.len() != 2 {
            return Err(invalid(
                "model",
                "the model-following map needs 2 inputs and 2 feedback measurements",
            ));
        }
        let h = model.followed_plant().c;
        let problem = MfProblem::new(plant, &h, &spec.fixed_mf)?;
        let nx = sys.n_states();
        let rho_is_x = spec.x.gain == MapGain::Rho;
        let (rhos, qs) = if rho_is_x {
            (spec.x.values(), spec.y.values())
        } else {
            (spec.y.values(), spec.x.values())
        };
        let rho = par_map(&rhos, |rho| {
            let sol = problem.solve(rho)?;
            let kx = sol.gain.columns(0, nx).into_owned();
            let poles = eig(&(&problem.az - &problem.bz * &sol.gain))?;
            Ok(MfRho {
                rho,
                a_bk: &sys.a - &sys.b * &kx,
                kx,
                poles,
            })
        })?;
        // The Kalman filter (W = I + q²BBᵀ, V = I) does not depend on K_x.
        let q = par_map(&qs, |q| {
            let w = DMatrix::identity(nx, nx) + &sys.b * sys.b.transpose() * (q * q);
            let v = DMatrix::identity(cy.nrows(), cy.nrows());
            let kf = kalman(&sys.a, cy, &w, &v).map_err(CoreError::from)?;
            Ok(MfQ {
                q,
                lc: &kf.gain * cy,
                l: kf.gain,
                poles: kf.observer_poles,
            })
        })?;
        // The range from every state-feedback and observer pole of the map, the clusters
        // from the plant's poles and zeros (closed-loop light modes: per point, see
        // [`light_mode_minima`]).
        let mut omega = spec.omega_for(&plant.sweep_features(&[]));
        let all: Vec<C64> = rho
            .iter()
            .flat_map(|r| r.poles.iter())
            .chain(q.iter().flat_map(|q| q.poles.iter()))
            .copied()
            .collect();
        let (lo, hi) = search_range(spec.omega_range_rad_s, &all);
        let (w_lo, w_hi) = (omega[0], omega[omega.len() - 1]);
        if lo < w_lo || hi > w_hi {
            let per_decade = (omega.len() as f64 / (w_hi / w_lo).log10()).max(20.0);
            let ext = |a: f64, b: f64| {
                let n = ((b / a).log10() * per_decade).ceil() as usize + 1;
                log_grid(a, b, n.max(2))
            };
            let mut w: Vec<f64> = Vec::new();
            if lo < w_lo {
                w.extend(ext(lo, w_lo).into_iter().filter(|&v| v < w_lo));
            }
            w.extend(omega.iter().copied());
            if hi > w_hi {
                w.extend(ext(w_hi, hi).into_iter().filter(|&v| v > w_hi));
            }
            omega = w;
        }
        let gev = FreqEvaluator::new(&plant.g);
        let mut g = Vec::with_capacity(omega.len());
        let mut det_g = Vec::with_capacity(omega.len());
        for &w in &omega {
            let m = to4(&gev.eval(C64::new(0.0, w))?);
            det_g.push(det4(&m));
            g.push(m);
        }
        let modal = modal_form(plant, &omega, &g, &det_g);
        Ok(MfMapData {
            omega,
            g,
            modal,
            rho,
            q,
            rho_is_x,
            gev,
            with_delay: spec.delay_margin,
        })
    }

    /// `(index into rho, index into q)` of grid point `(ix, iy)`.
    pub fn indices(&self, ix: usize, iy: usize) -> (usize, usize) {
        if self.rho_is_x {
            (ix, iy)
        } else {
            (iy, ix)
        }
    }

    /// Closed-loop stability (separation principle: state-feedback ∪ observer poles).
    pub fn stable(&self, ir: usize, iq: usize) -> bool {
        hurwitz(&self.rho[ir].poles) && hurwitz(&self.q[iq].poles)
    }

    /// `mp` (e.g. from the GPU) improved at the point's unresolved light closed-loop modes
    /// ([`light_mode_minima`], in `f64`).
    ///
    /// # Errors
    /// [`MapError::Core`] when the compensator cannot be formed.
    pub fn touch_up(&self, ir: usize, iq: usize, mp: MapPoint) -> Result<MapPoint, MapError> {
        let (r, q) = (&self.rho[ir], &self.q[iq]);
        let poles = &r.poles;
        if !poles.iter().any(|p| {
            let (z, _) = damping(*p);
            p.im > 0.0 && z < 0.5
        }) {
            return Ok(mp);
        }
        let comp = StateSpace::new(&r.a_bk - &q.lc, q.l.clone(), r.kx.clone(), None)?;
        let kev = FreqEvaluator::new(&comp);
        let sig_at = |w: f64| {
            let s = C64::new(0.0, w);
            match (kev.eval(s), self.gev.eval(s)) {
                (Ok(k), Ok(g)) => {
                    let l = to4(&(k * g));
                    sigma_min_2x2(l, det4(&l))
                }
                _ => f64::INFINITY,
            }
        };
        Ok(touch_up_point(&self.omega, poles, mp, sig_at))
    }

    /// The map point at `(ρ index, q index)` (CPU, `f64`).
    ///
    /// # Errors
    /// [`MapError::Core`] when the compensator cannot be evaluated on the grid.
    pub fn point(&self, ir: usize, iq: usize) -> Result<MapPoint, MapError> {
        let (r, q) = (&self.rho[ir], &self.q[iq]);
        let comp = StateSpace::new(&r.a_bk - &q.lc, q.l.clone(), r.kx.clone(), None)?;
        let kev = FreqEvaluator::new(&comp);
        let sig = |k: &CMatrix, g: &[C64; 4]| -> f64 {
            let gm = CMatrix::from_row_slice(2, 2, g);
            let l = to4(&(k * gm));
            sigma_min_2x2(l, det4(&l))
        };
        let mut sigma = Vec::with_capacity(self.omega.len());
        let mut loops = Vec::with_capacity(self.omega.len());
        for (w, g) in self.omega.iter().zip(&self.g) {
            let k = kev.eval(C64::new(0.0, *w))?;
            sigma.push(sig(&k, g));
            if self.with_delay {
                loops.push(to4(&(k * CMatrix::from_row_slice(2, 2, g))));
            }
        }
        let sig_at = |w: f64| {
            let s = C64::new(0.0, w);
            match (kev.eval(s), self.gev.eval(s)) {
                (Ok(k), Ok(g)) => sig(&k, &to4(&g)),
                _ => f64::INFINITY,
            }
        };
        let stable = self.stable(ir, iq);
        let mut p = summarise(&self.omega, &sigma, sig_at, &r.poles, stable);
        if stable && self.with_delay {
            // The compensator is strictly proper (no D), so L(j∞) = 0.
            let l_at = |w: f64| {
                let s = C64::new(0.0, w);
                match (kev.eval(s), self.gev.eval(s)) {
                    (Ok(k), Ok(g)) => Some(to4(&(k * g))),
                    _ => None,
                }
            };
            (p.delay_margin_s, p.delay_margin_freq_rad_s) =
                delay_margin_2x2(&self.omega, &loops, l_at, [C64::new(0.0, 0.0); 4]);
        }
        Ok(p)
    }
}
