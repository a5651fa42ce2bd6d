//! The classical map's CPU kernel, twin of `shaders/map_classical.wgsl` (the `f32` GPU path
//! uploads [`ClassicalMapData`] and evaluates the same formulas per point).
//!
//! Fig. 7 law, `K = [[k11, 0], [kcf·k11, k22]]`: any two of k22, kcf, k11 are swept, the third
//! and p fixed. The loop at the plant input is `L(jω) = K·G(jω)` with `G = C_fb(sI − A)⁻¹B`,
//! so `G(jω)` and `det G(jω)` are evaluated once per frequency (Hessenberg solves, Laub 1981)
//! and every grid point only forms `L = K·G` (2×2). With `adj(I + L) = I + adj L`,
//! `L·adj(I + L) = L + det(L)·I`, hence
//! `σ_min[I + L⁻¹] = 1/σ_max[L(I+L)⁻¹] = |1 + tr L + det L| / σ_max[L + det(L)·I]`
//! ([`crate::core::lti::robustness::sigma_min_2x2`]), where `det L = k11·k22·det G` comes from
//! the precomputed `det G` (no cancellation between the entries of `L`); σ_max of the 2×2 in
//! closed form ([`crate::core::lti::linalg::sigma_max_2x2`]). Closed-loop poles: the roots of
//! `det(sI − A)·det(I + K·G(s))` by the Aberth iteration on the modal form, warm-started from
//! the grid's anchors (`poles.rs`: O(n²) per point); the eigenvalues of
//! `A − B(I + K·D_fb)⁻¹K·C_fb` (balanced real Schur, [`crate::core::lti::linalg::eig`]) start
//! the anchors, stand in where the iteration does not converge, and are the reference of the
//! tests ([`ClassicalMapData::point`]).
//!
//! For the refinement between grid points `G` comes from its modal (partial-fraction) form
//! `G(s) = D + Σ R_k/(s − λ_k)` ([`ModalForm`]: the state-space modal form of
//! [`crate::core::lti::statespace`], one eigen-decomposition, laid out per pole), and
//! `det G = ψ_G/d` in product form; the same data feed the GPU path.

use nalgebra::DMatrix;

use super::common::{delay_margin_2x2, det4, summarise, to4, touch_up_point};
use super::poles::PowerSums;
use super::{invalid, MapError, MapPoint, MapSpec};
use crate::core::design::classical::{hurwitz, ClassicalGains};
use crate::core::design::plant::PlantAnalysis;
use crate::core::lti::linalg::{eig, C64};
use crate::core::lti::robustness::sigma_min_2x2;
use crate::core::lti::statespace::FreqEvaluator;

/// Modal (partial-fraction) form of the 2×2 feedback plant:
/// `G(s) = D + Σ_k R_k/(s − λ_k)` and `det G(s) = g_ψ·Π(s − z_i)/Π(s − λ_k)`.
///
/// Not a second modal form: the poles and residues are those of
/// [`FreqEvaluator::modal_form`] (the eigen-decomposition and the residues `(CV)ₖ(V⁻¹B)ₖ` exist
/// once, in [`crate::core::lti::statespace`]). This is their layout for the GPU upload, which
/// needs every residue per pole as a row-major 2×2 (the evaluator folds conjugate pairs into
/// real-coefficient terms, column-major) and `det G` in product form from ψ_G's zeros.
#[derive(Clone, Debug, PartialEq)]
pub struct ModalForm {
    /// Poles λ_k (eigenvalues of A, in ascending magnitude).
    pub poles: Vec<C64>,
    /// Residues R_k (row-major 2×2: measurement × input).
    pub residues: Vec<[C64; 4]>,
    /// Feedthrough D (row-major).
    pub d: [f64; 4],
    /// Gain of ψ_G.
    pub psi_gain: f64,
    /// Zeros of ψ_G (transmission zeros of G), in ascending magnitude.
    pub psi_zeros: Vec<C64>,
}

impl ModalForm {
    /// `(G(jω), det G(jω))`. `det G` multiplies the ratios `(jω − z_i)/(jω − λ_i)` in turn
    /// (then the leftover poles' `1/(jω − λ_i)`): with the zeros and poles each in ascending
    /// magnitude ([`modal_form`] orders them so) every partial product stays near the value's
    /// own scale, where `Π(jω − z)` and `Π(jω − λ)` apart overflow for dozens of modes (at
    /// 100 rad/s, 96 poles: 10¹⁹²; the GPU's f32 at 10³⁸).
    pub fn eval(&self, omega: f64) -> ([C64; 4], C64) {
        let s = C64::new(0.0, omega);
        let mut g = self.d.map(|v| C64::new(v, 0.0));
        let mut det = C64::new(self.psi_gain, 0.0);
        for (i, (p, r)) in self.poles.iter().zip(&self.residues).enumerate() {
            let inv = (s - p).inv();
            for (gi, ri) in g.iter_mut().zip(r) {
                *gi += ri * inv;
            }
            if let Some(z) = self.psi_zeros.get(i) {
                det *= s - z;
            }
            det *= inv;
        }
        for z in self.psi_zeros.iter().skip(self.poles.len()) {
            det *= s - z;
        }
        (g, det)
    }
}

/// Everything a classical map needs from the plant, computed once in `f64` (shared with the
/// GPU path, which uploads it in `f32`).
#[derive(Clone, Debug)]
pub struct ClassicalMapData {
    /// Frequency grid (rad/s).
    pub omega: Vec<f64>,
    /// G(jω_k), row-major (measurement × input).
    pub g: Vec<[C64; 4]>,
    /// det G(jω_k).
    pub det_g: Vec<C64>,
    /// Modal form for evaluation between grid points (`None` when the poles are repeated or
    /// the reconstruction is inaccurate; the CPU then uses Hessenberg solves).
    pub modal: Option<ModalForm>,
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    c: DMatrix<f64>,
    /// D_fb (the closed loop is A − B(I + K·D_fb)⁻¹K·C_fb).
    d: DMatrix<f64>,
    hess: FreqEvaluator,
    /// Power sums of the closed-loop poles from the state space (the roots' check).
    pub(super) sums: PowerSums,
    /// [`MapSpec::delay_margin`].
    with_delay: bool,
}

impl ClassicalMapData {
    /// Precomputes the plant data for `spec` (which must be a classical spec).
    pub fn new(plant: &PlantAnalysis, spec: &MapSpec) -> Result<Self, MapError> {
        spec.validate()?;
        let gsys = &plant.g;
        if gsys.n_inputs() != 2 || gsys.n_outputs() != 2 || plant.n.len() != 2 {
            return Err(invalid(
                "model",
                "the classical map needs 2 inputs and 2 feedback measurements",
            ));
        }
        let fixed_k = spec.fixed_classical.k_matrix();
        let mut roots: Vec<C64> = plant.sweep_features(&[]);
        roots.extend(eig(&(&gsys.a - &gsys.b * &fixed_k * &gsys.c)).unwrap_or_default());
        let omega = spec.omega_for(&roots);
        let hess = FreqEvaluator::new(gsys);
        let mut g = Vec::with_capacity(omega.len());
        let mut det_g = Vec::with_capacity(omega.len());
        for &w in &omega {
            let m = to4(&hess.eval(C64::new(0.0, w))?);
            det_g.push(det4(&m));
            g.push(m);
        }
        let modal = modal_form(plant, &omega, &g, &det_g);
        Ok(ClassicalMapData {
            omega,
            g,
            det_g,
            modal,
            a: gsys.a.clone(),
            b: gsys.b.clone(),
            c: gsys.c.clone(),
            d: gsys.d.clone(),
            hess,
            sums: PowerSums::new(&gsys.a, &gsys.b, &gsys.c, &gsys.d),
            with_delay: spec.delay_margin,
        })
    }

    /// `(G(jω), det G(jω))` at any frequency.
    pub fn eval(&self, omega: f64) -> ([C64; 4], C64) {
        match &self.modal {
            Some(m) => m.eval(omega),
            None => match self.hess.eval(C64::new(0.0, omega)) {
                Ok(m) => {
                    let m = to4(&m);
                    (m, det4(&m))
                }
                Err(_) => ([C64::new(f64::NAN, 0.0); 4], C64::new(f64::NAN, 0.0)),
            },
        }
    }

    /// Whether the feedback plant has a feedthrough D_fb ≠ 0.
    pub fn has_feedthrough(&self) -> bool {
        self.d.iter().any(|v| *v != 0.0)
    }

    /// Closed-loop poles at `gains`: eigenvalues of `A − B(I + K·D_fb)⁻¹K·C_fb`.
    pub fn closed_loop_poles(&self, gains: &ClassicalGains) -> Result<Vec<C64>, MapError> {
        let k = gains.k_matrix();
        let kc = if self.has_feedthrough() {
            let e = DMatrix::<f64>::identity(2, 2) + &k * &self.d;
            let einv = e.try_inverse().ok_or_else(|| {
                invalid(
                    "gains",
                    "I + K·D_fb is singular at these gains: the loop is not well posed",
                )
            })?;
            einv * &k * &self.c
        } else {
            &k * &self.c
        };
        Ok(eig(&(&self.a - &self.b * kc))?)
    }

    /// σ_min[I + L⁻¹] at one frequency for `gains` (+∞ where it cannot be evaluated).
    pub fn sigma_at(&self, gains: &ClassicalGains, w: f64) -> f64 {
        let (g, dg) = self.eval(w);
        let s = classical_sigma(gains, &g, dg);
        if s.is_nan() {
            f64::INFINITY
        } else {
            s
        }
    }

    /// `mp` (e.g. from the GPU) improved at the point's unresolved light closed-loop modes
    /// ([`light_mode_minima`], in `f64`).
    /// The GPU path has no delay margin: it is added here, in `f64`
    /// ([`ClassicalMapData::delay_margin`]), when the spec asks for it.
    /// `poles` are the point's closed-loop poles (the GPU path finds them by the same
    /// iteration as the CPU path, [`ClassicalMapData::poles_from`]).
    pub fn touch_up(&self, gains: &ClassicalGains, mp: MapPoint, poles: &[C64]) -> MapPoint {
        let mut out = touch_up_point(&self.omega, poles, mp, |w| self.sigma_at(gains, w));
        if self.with_delay {
            (out.delay_margin_s, out.delay_margin_freq_rad_s) = self.delay_margin(gains, mp.stable);
        }
        out
    }

    /// The exact common-delay margin `(τ s, ω rad/s)` of the loop at `gains`
    /// ([`delay_margin_2x2`] on the map's frequencies); `(None, NaN)` for an unstable point.
    pub fn delay_margin(&self, gains: &ClassicalGains, stable: bool) -> (Option<f64>, f64) {
        if !stable {
            return (None, f64::NAN);
        }
        let l: Vec<[C64; 4]> = self
            .g
            .iter()
            .map(|g| classical_loop_2x2(gains, g))
            .collect();
        let k = gains.k_matrix();
        let kd = &k * &self.d;
        let d_inf = [kd[(0, 0)], kd[(0, 1)], kd[(1, 0)], kd[(1, 1)]].map(|v| C64::new(v, 0.0));
        delay_margin_2x2(
            &self.omega,
            &l,
            |w| Some(classical_loop_2x2(gains, &self.eval(w).0)),
            d_inf,
        )
    }

    /// The map point at `gains`, its closed-loop poles from the eigenvalues (the reference
    /// of the sweep, which finds them by [`ClassicalMapData::poles_from`]).
    pub fn point(&self, gains: &ClassicalGains) -> Result<MapPoint, MapError> {
        let poles = self.closed_loop_poles(gains)?;
        Ok(self.point_with_poles(gains, &poles))
    }

    /// The map point at `gains` whose closed-loop poles are `poles`.
    pub fn point_with_poles(&self, gains: &ClassicalGains, poles: &[C64]) -> MapPoint {
        let stable = hurwitz(poles);
        let sigma: Vec<f64> = self
            .g
            .iter()
            .zip(&self.det_g)
            .map(|(g, &dg)| classical_sigma(gains, g, dg))
            .collect();
        let sig_at = |w: f64| self.sigma_at(gains, w);
        let mut p = summarise(&self.omega, &sigma, sig_at, poles, stable);
        if self.with_delay {
            (p.delay_margin_s, p.delay_margin_freq_rad_s) = self.delay_margin(gains, stable);
        }
        p
    }
}

/// The classical loop `L = K·G` (row-major) from `G(jω)`, `K = [[k11, 0], [kcf·k11, k22]]`.
fn classical_loop_2x2(gains: &ClassicalGains, g: &[C64; 4]) -> [C64; 4] {
    let (k11, kc, k22) = (gains.k11, gains.kcf * gains.k11, gains.k22);
    [
        k11 * g[0],
        k11 * g[1],
        kc * g[0] + k22 * g[2],
        kc * g[1] + k22 * g[3],
    ]
}

/// σ_min[I + L⁻¹] of the classical loop `L = K·G` from `G(jω)` and `det G(jω)`.
fn classical_sigma(gains: &ClassicalGains, g: &[C64; 4], dg: C64) -> f64 {
    sigma_min_2x2(classical_loop_2x2(gains, g), dg * gains.k11 * gains.k22)
}

/// Largest condition number of the eigenvector basis accepted for the map's modal form (as
/// the robustness certificate's: the form is still accepted only where it reproduces the
/// Hessenberg evaluation, [`crate::core::lti::statespace::MODAL_TOL`]).
const MAP_MODAL_MAX_COND: f64 = crate::core::lti::robustness::CERT_MAX_COND;

/// The modal form of the feedback plant, built from the state-space modal form
/// ([`FreqEvaluator::modal_form`]: one eigen-decomposition, residues `(CV)ₖ(V⁻¹B)ₖ`; `None`
/// where that is refused) re-laid out per pole for the GPU upload, with `det G` in product
/// form from the plant's transmission zeros, and checked against the Hessenberg table `g`,
/// `det_g` at every 16th grid frequency.
pub(super) fn modal_form(
    plant: &PlantAnalysis,
    omega: &[f64],
    g: &[[C64; 4]],
    det_g: &[C64],
) -> Option<ModalForm> {
    let ev = FreqEvaluator::new_sweep_cond(&plant.g, MAP_MODAL_MAX_COND);
    let (poles, res) = ev.modal_form()?;
    // p = m = 2, column-major [R₀₀, R₁₀, R₀₁, R₁₁] → row-major.
    let mut terms: Vec<(C64, [C64; 4])> = poles
        .iter()
        .zip(res.chunks_exact(4))
        .map(|(&p, r)| (p, [r[0], r[2], r[1], r[3]]))
        .collect();
    // Ascending magnitude, poles and zeros alike: `eval` pairs them (see there); the order of
    // the partial fractions does not matter.
    terms.sort_by(|a, b| a.0.norm().total_cmp(&b.0.norm()));
    let mut psi_zeros = plant.psi_g.zeros.clone();
    psi_zeros.sort_by(|a, b| a.norm().total_cmp(&b.norm()));
    let dm = &plant.g.d;
    let form = ModalForm {
        poles: terms.iter().map(|t| t.0).collect(),
        residues: terms.iter().map(|t| t.1).collect(),
        d: [dm[(0, 0)], dm[(0, 1)], dm[(1, 0)], dm[(1, 1)]],
        psi_gain: plant.psi_g.gain,
        psi_zeros,
    };
    // Check the reconstruction at every 16th grid frequency.
    for k in (0..omega.len()).step_by(16) {
        let (gm, dm) = form.eval(omega[k]);
        let gmax = g[k].iter().fold(0.0f64, |m, z| m.max(z.norm()));
        for (a, b) in gm.iter().zip(&g[k]) {
            let err = (a - b).norm();
            if err.is_nan() || err > 1e-7 * gmax.max(1e-300) {
                return None;
            }
        }
        let dref = g[k][0].norm() * g[k][3].norm() + g[k][1].norm() * g[k][2].norm();
        let err = (dm - det_g[k]).norm();
        if err.is_nan() || err > 1e-7 * dref.max(1e-300) {
            return None;
        }
    }
    Some(form)
}

#[cfg(test)]
mod tests {
    use super::super::{MapAxis, MapDesign};
    use super::*;
    use crate::core::design::model::Model;

    #[test]
    fn paper_point_matches_the_reproduction() {
        let model = Model::elastic_transport();
        let plant = PlantAnalysis::new(&model).unwrap();
        let spec = MapSpec::new(
            MapDesign::Classical,
            MapAxis::parse("k22:0.05:0.05:1").unwrap(),
            MapAxis::parse("k11:-0.05:-0.05:1").unwrap(),
        );
        let data = ClassicalMapData::new(&plant, &spec).unwrap();
        assert!(data.modal.is_some());
        let p = data.point(&ClassicalGains::PAPER).unwrap();
        assert!((p.tau_max_s.unwrap() - 0.27143).abs() < 1e-4, "{p:?}");
        assert!((p.sigma_min - 1.46376).abs() < 1e-4, "{p:?}");
        assert!((p.zeta_sp - 0.5362).abs() < 1e-3 && (p.zeta_f1 - 0.1243).abs() < 1e-3);
    }

    /// With 48 and 96 states `Π(jω − λ)` alone overflows f64 near the top of the grid; the
    /// paired product keeps det G finite, so the modal form is accepted (it was refused, and
    /// the map fell back to Hessenberg solves between grid points), and the map's points
    /// equal those of the Hessenberg path (the modal form dropped) to 1e-9.
    #[test]
    fn many_mode_plants_keep_their_modal_form() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        for file in [
            "tests/models/elastic_transport_48.toml",
            "assets/models/elastic_transport_96.toml",
        ] {
            let model = Model::load(&root.join(file)).unwrap();
            let plant = PlantAnalysis::new(&model).unwrap();
            let spec = MapSpec::new(
                MapDesign::Classical,
                MapAxis::parse("k22:0.05:0.05:1").unwrap(),
                MapAxis::parse("k11:-0.05:-0.05:1").unwrap(),
            );
            let mut data = ClassicalMapData::new(&plant, &spec).unwrap();
            let modal = data.modal.clone().expect("modal form accepted");
            for (k, &w) in data.omega.iter().enumerate().step_by(7) {
                let (_, d) = modal.eval(w);
                let want = data.det_g[k];
                assert!(
                    (d - want).norm() <= 1e-8 * want.norm().max(1e-300),
                    "{file}: ω = {w}"
                );
            }
            for gains in [
                ClassicalGains::PAPER,
                ClassicalGains {
                    k22: 0.12,
                    k11: -0.15,
                    ..ClassicalGains::PAPER
                },
            ] {
                let a = data.point(&gains).unwrap();
                data.modal = None;
                let b = data.point(&gains).unwrap();
                data.modal = Some(modal.clone());
                let close = |x: f64, y: f64| (x - y).abs() <= 1e-9 * (1.0 + y.abs());
                assert_eq!(a.stable, b.stable, "{file}");
                assert!(close(a.sigma_min, b.sigma_min), "{file}: {a:?} vs {b:?}");
                match (a.tau_max_s, b.tau_max_s) {
                    (Some(x), Some(y)) => assert!(close(x, y), "{file}: {a:?} vs {b:?}"),
                    (x, y) => assert_eq!(x, y, "{file}"),
                }
            }
        }
    }
}
