//! The model-following map's CPU kernel, twin of `shaders/map_mf.wgsl` (the `f32` GPU path
//! uploads [`MfMapData`] and evaluates the compensator per point).
//!
//! ρ × q_ltr: the LQR depends only on ρ and the Kalman filter (LTR, Doyle & Stein 1981:
//! `W = I + q²BBᵀ`, `V = I`) only on q, so each is solved once per grid column/row and reused;
//! the closed-loop poles of the observer-based loop are the state-feedback poles ∪ the observer
//! poles (separation principle). The loop is `L(jω) = K(jω)G(jω)` with the LTR compensator
//! `K(s) = K_x(sI − A + BK_x + L_qC_y)⁻¹L_q`, σ_min[I + L⁻¹] by
//! [`crate::core::lti::robustness::sigma_min_2x2`]; `G(jω)` is tabulated once and between
//! grid points evaluated from its modal form.
//!
//! **The compensator in O(n) per frequency** ([`MfModal`]). By the matrix inversion lemma
//! `K = T·(I + P)⁻¹` with `T = K_x·Φ`, `P = C_y·Φ`, `Φ = (jωI − A + B·K_x)⁻¹L_q` (which also
//! keeps `f32` accurate at large q: forming `jωI − A_k` cancels terms of order q). With one
//! eigen-decomposition per ρ, `A − B·K_x = VΛV⁻¹`, `[T; P] = Σⱼ uⱼ·wⱼᵀ/(jω − λⱼ)`, where
//! `uⱼ` is column j of `[K_x; C_y]·V` (per ρ) and `wⱼ` row j of `V⁻¹L_q` (per ρ and q, O(n²)
//! once per point): no O(n³) work per point and O(n) per frequency, on the CPU (`f64`) as on
//! the GPU (`f32`, `shaders/map_mf.wgsl`). The form is accepted per ρ when the basis is well
//! conditioned and it reproduces the Hessenberg evaluation
//! ([`crate::core::lti::statespace::FreqEvaluator`]) of `[T; P]` for the map's smallest and
//! largest q at frequencies spread over the modes; otherwise that ρ's points use Hessenberg
//! solves (and the GPU path declines the map).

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
use crate::core::lti::linalg::{eig, modulus_band, mul_2x2, CMatrix, C64};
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
    /// The modal form of the compensator's loop part for this ρ (`None`: refused, the
    /// points use Hessenberg solves).
    pub modal: Option<MfModal>,
}

/// Largest accepted condition number `‖V‖_F·‖V⁻¹‖_F / n` of the eigenvector basis of
/// `A − B·K_x`.
const MF_MODAL_MAX_COND: f64 = 1e6;

/// Accepted norm-wise relative disagreement of the modal `[T; P]` with the Hessenberg
/// evaluation at the check frequencies.
const MF_MODAL_TOL: f64 = 1e-8;

/// The modal form of `[K_x; C_y]·(sI − A + B·K_x)⁻¹` for one ρ (see the module docs).
#[derive(Clone, Debug)]
pub struct MfModal {
    /// Eigenvalues λⱼ of `A − B·K_x`.
    pub lambda: Vec<C64>,
    /// Per mode j: column j of `[K_x; C_y]·V` (rows: K_x row 0, row 1, C_y row 0, row 1).
    pub u: Vec<[C64; 4]>,
    vinv: CMatrix,
}

impl MfModal {
    /// The form of `A − B·K_x` = `a_bk`, checked against Hessenberg solves with each
    /// Kalman gain of `l_checks`; `None` when refused.
    fn new(
        a_bk: &DMatrix<f64>,
        kx: &DMatrix<f64>,
        cy: &DMatrix<f64>,
        l_checks: &[&DMatrix<f64>],
    ) -> Option<Self> {
        let n = a_bk.nrows();
        if n == 0 || kx.nrows() != 2 || cy.nrows() != 2 {
            return None;
        }
        let e = crate::core::lti::eigen::Eigen::new(a_bk).ok()?;
        let vinv = e.inverse_vectors().ok()?;
        let v = e.vectors();
        let cond = v.norm() * vinv.norm() / n as f64;
        if !(cond.is_finite() && cond <= MF_MODAL_MAX_COND) {
            return None;
        }
        let out = DMatrix::from_fn(4, n, |i, j| if i < 2 { kx[(i, j)] } else { cy[(i - 2, j)] });
        let uv = crate::core::lti::linalg::real_times_complex(&out, v);
        let m = MfModal {
            lambda: e.values().to_vec(),
            u: (0..n)
                .map(|j| [uv[(0, j)], uv[(1, j)], uv[(2, j)], uv[(3, j)]])
                .collect(),
            vinv,
        };
        let (lo, scale) = modulus_band(&m.lambda);
        for l in l_checks {
            let ss = StateSpace::new(a_bk.clone(), (*l).clone(), out.clone(), None).ok()?;
            let ev = FreqEvaluator::new(&ss);
            let w = m.w(l);
            let mut omega = lo * 0.1;
            while omega < scale * 10.0 {
                let want = ev.eval(C64::new(0.0, omega)).ok()?;
                let got = m.tp(&w, omega);
                let big = want.iter().fold(0.0f64, |a, z| a.max(z.norm()));
                let err = (0..4)
                    .flat_map(|i| (0..2).map(move |r| (i, r)))
                    .map(|(i, r)| (got[i][r] - want[(i, r)]).norm())
                    .fold(0.0f64, f64::max);
                if err.is_nan() || err > MF_MODAL_TOL * big.max(1e-300) {
                    return None;
                }
                omega *= 3.0;
            }
        }
        Some(m)
    }

    /// `V⁻¹·L` (rows j: `wⱼ`), for a Kalman gain `l` (n × 2).
    pub fn w(&self, l: &DMatrix<f64>) -> Vec<[C64; 2]> {
        let n = self.lambda.len();
        (0..n)
            .map(|j| {
                let mut r = [C64::new(0.0, 0.0); 2];
                for k in 0..n {
                    let vk = self.vinv[(j, k)];
                    r[0] += vk * l[(k, 0)];
                    r[1] += vk * l[(k, 1)];
                }
                r
            })
            .collect()
    }

    /// `[T; P](jω)` = `Σⱼ uⱼ·wⱼᵀ/(jω − λⱼ)` (4 × 2, rows as in [`MfModal::u`]).
    fn tp(&self, w: &[[C64; 2]], omega: f64) -> [[C64; 2]; 4] {
        let s = C64::new(0.0, omega);
        let mut x = [[C64::new(0.0, 0.0); 2]; 4];
        for ((l, u), wj) in self.lambda.iter().zip(&self.u).zip(w) {
            let t = (s - l).inv();
            let a = [wj[0] * t, wj[1] * t];
            for (row, ui) in x.iter_mut().zip(u) {
                row[0] += ui * a[0];
                row[1] += ui * a[1];
            }
        }
        x
    }

    /// The compensator `K(jω) = T·(I + P)⁻¹` (row-major 2×2) for `w` = [`MfModal::w`].
    pub fn comp(&self, w: &[[C64; 2]], omega: f64) -> [C64; 4] {
        let x = self.tp(w, omega);
        let one = C64::new(1.0, 0.0);
        let ip = [one + x[2][0], x[2][1], x[3][0], one + x[3][1]];
        let det = ip[0] * ip[3] - ip[1] * ip[2];
        let t = [x[0][0], x[0][1], x[1][0], x[1][1]];
        [
            (t[0] * ip[3] - t[1] * ip[2]) / det,
            (t[1] * ip[0] - t[0] * ip[1]) / det,
            (t[2] * ip[3] - t[3] * ip[2]) / det,
            (t[3] * ip[0] - t[2] * ip[1]) / det,
        ]
    }
}

/// The compensator of one map point, evaluated at any frequency.
enum CompAt<'a> {
    Modal(&'a MfModal, Vec<[C64; 2]>),
    Hessenberg(Box<FreqEvaluator>),
}

impl CompAt<'_> {
    /// `K(jω)` row-major (`None` where the Hessenberg solve fails).
    fn eval(&self, omega: f64) -> Option<[C64; 4]> {
        match self {
            CompAt::Modal(m, w) => Some(m.comp(w, omega)),
            CompAt::Hessenberg(ev) => ev.eval(C64::new(0.0, omega)).ok().map(|k| to4(&k)),
        }
    }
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
        // Each compensator's modal form is checked with the extreme Kalman gains of the map.
        let checks: Vec<&DMatrix<f64>> = match (q.first(), q.last()) {
            (Some(a), Some(b)) => vec![&a.l, &b.l],
            _ => Vec::new(),
        };
        let rho = par_map(&rhos, |rho| {
            let sol = problem.solve(rho)?;
            let kx = sol.gain.columns(0, nx).into_owned();
            let poles = eig(&(&problem.az - &problem.bz * &sol.gain))?;
            let a_bk = &sys.a - &sys.b * &kx;
            let modal = MfModal::new(&a_bk, &kx, cy, &checks);
            Ok(MfRho {
                rho,
                a_bk,
                kx,
                poles,
                modal,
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

    /// The compensator of point `(ρ index, q index)`: the modal form when this ρ has one,
    /// else Hessenberg solves (O(n³) set-up).
    fn comp_at(&self, ir: usize, iq: usize) -> Result<CompAt<'_>, MapError> {
        let (r, q) = (&self.rho[ir], &self.q[iq]);
        Ok(match &r.modal {
            Some(m) => CompAt::Modal(m, m.w(&q.l)),
            None => {
                let comp = StateSpace::new(&r.a_bk - &q.lc, q.l.clone(), r.kx.clone(), None)?;
                CompAt::Hessenberg(Box::new(FreqEvaluator::new(&comp)))
            }
        })
    }

    /// `G(jω)` row-major between grid points: the modal form, else a Hessenberg solve.
    fn g_at(&self, omega: f64) -> Option<[C64; 4]> {
        match &self.modal {
            Some(m) => Some(m.eval(omega).0),
            None => self.gev.eval(C64::new(0.0, omega)).ok().map(|g| to4(&g)),
        }
    }

    /// `V⁻¹·L_q` of point `(ρ index, q index)` when its ρ has a modal form (the GPU upload).
    pub fn pair_w(&self, ir: usize, iq: usize) -> Option<Vec<[C64; 2]>> {
        self.rho[ir].modal.as_ref().map(|m| m.w(&self.q[iq].l))
    }

    /// Whether every ρ of the map has a modal compensator form (the GPU path needs it).
    pub fn all_modal(&self) -> bool {
        self.rho.iter().all(|r| r.modal.is_some())
    }

    /// `mp` (e.g. from the GPU) improved at the point's unresolved light closed-loop modes
    /// ([`light_mode_minima`], in `f64`).
    ///
    /// # Errors
    /// [`MapError::Core`] when the compensator cannot be formed.
    pub fn touch_up(&self, ir: usize, iq: usize, mp: MapPoint) -> Result<MapPoint, MapError> {
        let poles = &self.rho[ir].poles;
        if !poles.iter().any(|p| {
            let (z, _) = damping(*p);
            p.im > 0.0 && z < 0.5
        }) {
            return Ok(mp);
        }
        let comp = self.comp_at(ir, iq)?;
        let sig_at = |w: f64| match (comp.eval(w), self.g_at(w)) {
            (Some(k), Some(g)) => {
                let l = mul_2x2(&k, &g);
                sigma_min_2x2(l, det4(&l))
            }
            _ => f64::INFINITY,
        };
        Ok(touch_up_point(&self.omega, poles, mp, sig_at))
    }

    /// The map point at `(ρ index, q index)` (CPU, `f64`).
    ///
    /// # Errors
    /// [`MapError::Core`] when the compensator cannot be evaluated on the grid.
    pub fn point(&self, ir: usize, iq: usize) -> Result<MapPoint, MapError> {
        let r = &self.rho[ir];
        let comp = self.comp_at(ir, iq)?;
        let mut sigma = Vec::with_capacity(self.omega.len());
        let mut loops = Vec::with_capacity(self.omega.len());
        for (w, g) in self.omega.iter().zip(&self.g) {
            let k = comp.eval(*w).ok_or_else(|| {
                MapError::Core(crate::core::error::numerical(
                    "LTR compensator",
                    format!("K(jω) could not be evaluated at ω = {w} rad/s"),
                ))
            })?;
            let l = mul_2x2(&k, g);
            sigma.push(sigma_min_2x2(l, det4(&l)));
            if self.with_delay {
                loops.push(l);
            }
        }
        let l_at = |w: f64| match (comp.eval(w), self.g_at(w)) {
            (Some(k), Some(g)) => Some(mul_2x2(&k, &g)),
            _ => None,
        };
        let sig_at = |w: f64| match l_at(w) {
            Some(l) => sigma_min_2x2(l, det4(&l)),
            None => f64::INFINITY,
        };
        let stable = self.stable(ir, iq);
        let mut p = summarise(&self.omega, &sigma, sig_at, &r.poles, stable);
        if stable && self.with_delay {
            // The compensator is strictly proper (no D), so L(j∞) = 0.
            (p.delay_margin_s, p.delay_margin_freq_rad_s) =
                delay_margin_2x2(&self.omega, &loops, l_at, [C64::new(0.0, 0.0); 4]);
        }
        Ok(p)
    }
}

#[cfg(test)]
mod tests {
    use super::super::MapAxis;
    use super::*;

    /// The modal compensator (O(n) per frequency) gives the Hessenberg solves' map points on
    /// the paper model and on many-mode plants (24 and 96 states), q from 10 to 10⁴: every
    /// ρ keeps its modal form, and τ_max, σ_min and the delay margin agree to 1e-8.
    #[test]
    fn modal_compensator_matches_hessenberg_solves() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        for file in [
            None,
            Some("tests/models/elastic_transport_24.toml"),
            Some("assets/models/elastic_transport_96.toml"),
        ] {
            let model = match file {
                None => Model::elastic_transport(),
                Some(f) => Model::load(&root.join(f)).unwrap(),
            };
            let plant = PlantAnalysis::new(&model).unwrap();
            let mut spec = MapSpec::new(
                MapDesign::ModelFollowing,
                MapAxis::parse("rho:1:1000:3").unwrap(),
                MapAxis::parse("ltr_q:10:10000:3").unwrap(),
            );
            spec.n_freq = 200;
            spec.delay_margin = true;
            let mut data = MfMapData::new(&plant, &model, &spec).unwrap();
            assert!(data.all_modal(), "{file:?}: a ρ lost its modal form");
            let close = |a: f64, b: f64| {
                (a.is_infinite() && a == b) || (a - b).abs() <= 1e-8 * (1.0 + b.abs())
            };
            let modal: Vec<Option<MfModal>> = data.rho.iter().map(|r| r.modal.clone()).collect();
            for ir in 0..3 {
                for iq in 0..3 {
                    let a = data.point(ir, iq).unwrap();
                    for r in &mut data.rho {
                        r.modal = None;
                    }
                    let b = data.point(ir, iq).unwrap();
                    for (r, m) in data.rho.iter_mut().zip(&modal) {
                        r.modal = m.clone();
                    }
                    let t = |p: &MapPoint| p.tau_max_s.unwrap_or(-1.0);
                    let dm = |p: &MapPoint| p.delay_margin_s.unwrap_or(-1.0);
                    assert_eq!(a.stable, b.stable);
                    assert!(close(t(&a), t(&b)), "{file:?} ({ir}, {iq}): {a:?} vs {b:?}");
                    assert!(close(a.sigma_min, b.sigma_min), "{file:?}: {a:?} vs {b:?}");
                    assert!(close(dm(&a), dm(&b)), "{file:?}: {a:?} vs {b:?}");
                }
            }
        }
    }
}
