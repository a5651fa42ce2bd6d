//! Closed-loop poles of the classical map's points without an eigenvalue solve per point, twin
//! of the `aberth` entry point of `shaders/map_classical.wgsl`.
//!
//! **Method.** The closed-loop poles at gains `K` are the roots of
//! `P(s) = φ(s)·det(I + K·G(s))`, `φ = det(sI − A)` (for `D_fb ≠ 0` as well, as long as
//! `det(I + K·D_fb) ≠ 0`: the loop is well posed and `P` has degree n). With the plant's
//! modal form `G(s) = D + Σⱼ Rⱼ/(s − λⱼ)` ([`ModalForm`], one eigen-decomposition per map)
//! the logarithmic derivative `P′/P = Σⱼ 1/(s − λⱼ) + f′/f`, `f = det M`,
//! `M = I + K·D + Σⱼ K·Rⱼ/(s − λⱼ)`, `M′ = −Σⱼ K·Rⱼ/(s − λⱼ)²` costs O(n) per evaluation
//! (a 2×2 determinant and its derivative), so one sweep of the Aberth–Ehrlich iteration
//! (Aberth 1973; Bini, *Numer. Algorithms* 13, 1996) costs O(n²) and no polynomial of degree n
//! is formed. It finds every root, so stability and the two modes are judged exactly as from
//! `eig(A − B·K·C)` ([`ClassicalMapData::closed_loop_poles`]), which the tests compare it with.
//!
//! **Warm starts.** The iteration starts from nearby roots: the grid's *anchors* (every
//! [`ANCHOR_STEP`]-th point of each axis, and the last) start from the eigenvalues at the
//! central anchor; every point starts from its nearest anchor's roots ([`AnchorPlan`]). The
//! GPU path (`f32`) runs the same two levels; the host polishes its roots in `f64` where they
//! are uncertain ([`f32_roots_uncertain`]). Where the iteration does not converge the
//! eigenvalues are used instead (always correct, O(n³)).

use nalgebra::DMatrix;

use super::classical::{ClassicalMapData, ModalForm};
use super::common::to4;
use super::MapError;
use crate::core::design::classical::ClassicalGains;
use crate::core::lti::linalg::{clean_conjugates, mul_2x2, C64};
use crate::core::lti::poly::aberth_by;

/// Anchors lie every `ANCHOR_STEP` grid points along each axis (and at the last point).
pub const ANCHOR_STEP: usize = 8;

/// Aberth sweeps allowed for an anchor (started from the central anchor's roots).
pub const ANCHOR_SWEEPS: usize = 64;

/// Aberth sweeps allowed for a point (started from its nearest anchor's roots).
pub const POINT_SWEEPS: usize = 32;

/// The anchors of one axis of `count` points: `0, S, 2S, …` and `count − 1`
/// (`S` = [`ANCHOR_STEP`]).
fn axis_anchors(count: usize) -> Vec<usize> {
    let mut a: Vec<usize> = (0..count).step_by(ANCHOR_STEP).collect();
    if count > 0 && a.last() != Some(&(count - 1)) {
        a.push(count - 1);
    }
    a
}

/// Index (into [`axis_anchors`]) of the anchor nearest to `i`.
fn nearest(anchors: &[usize], i: usize) -> usize {
    let k = anchors.partition_point(|&a| a < i);
    if k == 0 {
        return 0;
    }
    if k == anchors.len() {
        return k - 1;
    }
    if anchors[k] - i < i - anchors[k - 1] {
        k
    } else {
        k - 1
    }
}

/// The two-level warm-start plan of a grid of `nx × ny` points (row-major, x fastest).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct AnchorPlan {
    /// Grid width.
    pub nx: usize,
    ax: Vec<usize>,
    ay: Vec<usize>,
}

impl AnchorPlan {
    /// The plan of an `nx × ny` grid.
    pub fn new(nx: usize, ny: usize) -> Self {
        AnchorPlan {
            nx,
            ax: axis_anchors(nx),
            ay: axis_anchors(ny),
        }
    }

    /// Grid indices of the anchors, row-major (anchor `a` is `anchors()[a]`).
    pub fn anchors(&self) -> Vec<usize> {
        self.ay
            .iter()
            .flat_map(|&iy| self.ax.iter().map(move |&ix| iy * self.nx + ix))
            .collect()
    }

    /// The anchor (index into [`AnchorPlan::anchors`]) at the middle of the grid, where the
    /// eigenvalues are computed.
    pub fn central(&self) -> usize {
        (self.ay.len() / 2) * self.ax.len() + self.ax.len() / 2
    }

    /// The anchor (index into [`AnchorPlan::anchors`]) nearest to grid point `idx`.
    pub fn nearest(&self, idx: usize) -> usize {
        let (ix, iy) = (idx % self.nx, idx / self.nx);
        nearest(&self.ay, iy) * self.ax.len() + nearest(&self.ax, ix)
    }
}

/// The loop data at one gain point: `K·Rⱼ` per pole and `I + K·D`.
struct LoopAt<'a> {
    form: &'a ModalForm,
    kr: Vec<[C64; 4]>,
    m_inf: [C64; 4],
}

impl<'a> LoopAt<'a> {
    fn new(form: &'a ModalForm, k: &[f64; 4]) -> Self {
        let d = form.d.map(|v| C64::new(v, 0.0));
        let kd = mul_2x2(k, &d);
        let one = C64::new(1.0, 0.0);
        LoopAt {
            form,
            kr: form.residues.iter().map(|r| mul_2x2(k, r)).collect(),
            m_inf: [one + kd[0], kd[1], kd[2], one + kd[3]],
        }
    }

    /// `P′/P` at `s` (`None` where `P(s) = 0` exactly: `s` is a root); at an open-loop pole
    /// exactly, a rounding step away.
    fn log_derivative(&self, s: C64) -> Option<C64> {
        let mut m = self.m_inf;
        let mut mp = [C64::new(0.0, 0.0); 4];
        let mut sphi = C64::new(0.0, 0.0);
        for (l, kr) in self.form.poles.iter().zip(&self.kr) {
            let mut dz = s - l;
            if dz.re == 0.0 && dz.im == 0.0 {
                dz = C64::new(1e-14 * (1.0 + l.norm()), 0.0);
            }
            let t = dz.inv();
            let t2 = t * t;
            sphi += t;
            for q in 0..4 {
                m[q] += kr[q] * t;
                mp[q] -= kr[q] * t2;
            }
        }
        let f = m[0] * m[3] - m[1] * m[2];
        if f.re == 0.0 && f.im == 0.0 {
            return None;
        }
        let fp = mp[0] * m[3] + m[0] * mp[3] - mp[1] * m[2] - m[1] * mp[2];
        Some(sphi + fp / f)
    }
}

fn finite(z: &C64) -> bool {
    z.re.is_finite() && z.im.is_finite()
}

/// The closed-loop poles at `k` (row-major 2×2 gain) by the Aberth–Ehrlich iteration on the
/// modal form from `guess` (Gauss–Seidel sweeps, at most `max_sweeps`), conjugate-cleaned;
/// `None` when a root does not converge (or the guess is not usable), so the caller falls
/// back to the eigenvalues.
pub fn modal_aberth(
    form: &ModalForm,
    k: &[f64; 4],
    guess: &[C64],
    max_sweeps: usize,
) -> Option<Vec<C64>> {
    let n = form.poles.len();
    if guess.len() != n || n == 0 || !guess.iter().all(finite) {
        return None;
    }
    let lp = LoopAt::new(form, k);
    let tiny = 1e-8 * crate::core::lti::linalg::modulus_band(&form.poles).1;
    let mut z = guess.to_vec();
    // Separate exact duplicates (the Aberth correction is undefined there).
    for i in 0..n {
        if z[..i].contains(&z[i]) {
            let nudge = C64::new(1e-9, 1e-9) * (z[i].norm() + tiny);
            z[i] += nudge;
        }
    }
    let mut z = aberth_by(&z, max_sweeps, tiny, |s| lp.log_derivative(s))?;
    clean_conjugates(&mut z);
    Some(z)
}

/// The first two power sums of the closed-loop poles, `Σzᵢ = tr A_cl` and
/// `Σzᵢ² = tr A_cl²` with `A_cl = A − B·K̃·C`, `K̃ = (I + K·D)⁻¹K`, from 2×2 products
/// (`tr A`, `tr A²`, `C·B`, `C·A·B` precomputed): an O(1) check per point that a root set is
/// complete (a lost root, or two iterates on one root, changes them).
#[derive(Clone, Debug, PartialEq)]
pub struct PowerSums {
    tr_a: f64,
    tr_a2: f64,
    cb: [f64; 4],
    cab: [f64; 4],
    d: [f64; 4],
}

impl PowerSums {
    /// From the feedback plant (2 inputs, 2 measurements).
    pub fn new(a: &DMatrix<f64>, b: &DMatrix<f64>, c: &DMatrix<f64>, d: &DMatrix<f64>) -> Self {
        let cb = c * b;
        let cab = c * a * b;
        PowerSums {
            tr_a: a.trace(),
            tr_a2: (a * a).trace(),
            cb: to4(&cb),
            cab: to4(&cab),
            d: to4(d),
        }
    }

    /// `(Σzᵢ, Σzᵢ²)` at gain `k` (row-major 2×2); `None` when `I + K·D` is singular.
    pub fn at(&self, k: &[f64; 4]) -> Option<(f64, f64)> {
        let kd = mul_2x2(k, &self.d);
        let e = [1.0 + kd[0], kd[1], kd[2], 1.0 + kd[3]];
        let det = e[0] * e[3] - e[1] * e[2];
        if det == 0.0 || !det.is_finite() {
            return None;
        }
        let einv = [e[3] / det, -e[1] / det, -e[2] / det, e[0] / det];
        let kt = mul_2x2(&einv, k);
        let tr = |m: [f64; 4]| m[0] + m[3];
        let kcb = mul_2x2(&kt, &self.cb);
        let p1 = self.tr_a - tr(kcb);
        let p2 = self.tr_a2 - 2.0 * tr(mul_2x2(&kt, &self.cab)) + tr(mul_2x2(&kcb, &kcb));
        Some((p1, p2))
    }

    /// Whether `roots` have the power sums of the closed loop at `k` within `tol` relative to
    /// `Σ|zᵢ|` and `Σ|zᵢ|²`.
    pub fn matches(&self, k: &[f64; 4], roots: &[C64], tol: f64) -> bool {
        let Some((p1, p2)) = self.at(k) else {
            return false;
        };
        let s1: C64 = roots.iter().sum();
        let s2: C64 = roots.iter().map(|z| z * z).sum();
        let m1: f64 = roots.iter().map(|z| z.norm()).sum();
        let m2: f64 = roots.iter().map(|z| z.norm_sqr()).sum();
        (s1 - p1).norm() <= tol * m1.max(1e-300) && (s2 - p2).norm() <= tol * m2.max(1e-300)
    }
}

/// Whether roots found in `f32` (with their convergence flags) need an `f64` polish before
/// the point's stability and modes are read from them: a root did not converge, lies within
/// 10⁻³ (relative) of the imaginary axis, or is within 10⁻³ of the real axis without being
/// on it (real or complex is then a matter of rounding).
pub fn f32_roots_uncertain(roots: &[C64], converged: &[bool]) -> bool {
    converged.iter().any(|c| !c)
        || roots.iter().any(|z| {
            let m = z.norm();
            !finite(z) || z.re.abs() <= 1e-3 * m || (z.im != 0.0 && z.im.abs() <= 1e-3 * m)
        })
}

impl ClassicalMapData {
    /// The closed-loop poles at `gains` from `guess` (nearby roots) by [`modal_aberth`]
    /// within `max_sweeps`; the eigenvalues ([`ClassicalMapData::closed_loop_poles`]) when the
    /// plant has no modal form or the iteration does not converge.
    ///
    /// # Errors
    /// As [`ClassicalMapData::closed_loop_poles`].
    pub fn poles_from(
        &self,
        gains: &ClassicalGains,
        guess: &[C64],
        max_sweeps: usize,
    ) -> Result<Vec<C64>, MapError> {
        if let Some(form) = &self.modal {
            let k = gains.k_entries();
            if let Some(z) = modal_aberth(form, &k, guess, max_sweeps) {
                if self.sums.matches(&k, &z, 1e-9) {
                    return Ok(z);
                }
            }
        }
        self.closed_loop_poles(gains)
    }

    /// Whether `roots` have the closed loop's power sums at `gains` to `tol` ([`PowerSums`]).
    pub fn power_sums_match(&self, gains: &ClassicalGains, roots: &[C64], tol: f64) -> bool {
        self.sums.matches(&gains.k_entries(), roots, tol)
    }

    /// The closed-loop poles of every anchor of `plan` on the grid `xs × ys` of `spec`
    /// (anchors from the eigenvalues at the central anchor), in [`AnchorPlan::anchors`] order.
    ///
    /// # Errors
    /// As [`ClassicalMapData::closed_loop_poles`].
    pub fn anchor_poles(
        &self,
        plan: &AnchorPlan,
        gains_at: impl Fn(usize) -> ClassicalGains + Sync,
    ) -> Result<Vec<Vec<C64>>, MapError> {
        let anchors = plan.anchors();
        let reference = self.closed_loop_poles(&gains_at(anchors[plan.central()]))?;
        super::sweep::par_map(&anchors, |a| {
            self.poles_from(&gains_at(a), &reference, ANCHOR_SWEEPS)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::super::{MapAxis, MapDesign, MapSpec};
    use super::*;
    use crate::core::design::model::Model;
    use crate::core::design::plant::PlantAnalysis;
    use crate::core::lti::linalg::sort_roots;

    /// The classical map data of `model` on a 3×3 k22 × k11 grid.
    fn map_data(model: &Model) -> ClassicalMapData {
        let plant = PlantAnalysis::new(model).unwrap();
        let spec = MapSpec::new(
            MapDesign::Classical,
            MapAxis::parse("k22:0:0.2:3").unwrap(),
            MapAxis::parse("k11:-0.2:0:3").unwrap(),
        );
        ClassicalMapData::new(&plant, &spec).unwrap()
    }

    #[test]
    fn anchors_cover_the_grid() {
        let plan = AnchorPlan::new(17, 3);
        assert_eq!(plan.ax, vec![0, 8, 16]);
        assert_eq!(plan.ay, vec![0, 2]);
        assert_eq!(plan.anchors(), vec![0, 8, 16, 34, 42, 50]);
        // Point (ix 5, iy 2) → anchor (8, 2); (ix 5, iy 1) → (8, 0) (a tie goes to the
        // lower anchor); (ix 3, iy 0) → (0, 0).
        assert_eq!(plan.nearest(2 * 17 + 5), 4);
        assert_eq!(plan.nearest(17 + 5), 1);
        assert_eq!(plan.nearest(3), 0);
        assert_eq!(plan.central(), 4);
        let one = AnchorPlan::new(1, 1);
        assert_eq!(one.anchors(), vec![0]);
        assert_eq!(one.nearest(0), 0);
    }

    /// The power sums from the state space are those of the eigenvalues (D ≠ 0 included), and a
    /// root set with one root lost to a duplicate of another fails the check.
    #[test]
    fn power_sums_check_a_root_set() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        for model in [
            Model::elastic_transport(),
            Model::load(&root.join("tests/models/d_nonzero_stable.toml")).unwrap(),
            Model::load(&root.join("tests/models/elastic_transport_24.toml")).unwrap(),
        ] {
            let data = map_data(&model);
            for g in [
                ClassicalGains::PAPER,
                ClassicalGains {
                    k22: 0.2,
                    k11: -0.3,
                    ..ClassicalGains::PAPER
                },
            ] {
                let k = g.k_entries();
                let mut z = data.closed_loop_poles(&g).unwrap();
                assert!(data.sums.matches(&k, &z, 1e-9), "{g:?}");
                sort_roots(&mut z);
                // The slowest root replaced by a copy of the next one.
                z[0] = z[1];
                assert!(
                    !data.sums.matches(&k, &z, 1e-9),
                    "{g:?}: a lost root passed"
                );
            }
        }
    }

    /// The modal Aberth roots are the eigenvalues of the closed loop (1e-8 relative, matched
    /// one to one) on the paper model, on many-mode plants, with D ≠ 0 and with an unstable
    /// mode, started from another gain's roots.
    #[test]
    fn modal_aberth_finds_the_eigenvalues() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let models = [
            None,
            Some("tests/models/elastic_transport_24.toml"),
            Some("assets/models/elastic_transport_96.toml"),
            Some("tests/models/d_nonzero_stable.toml"),
            Some("tests/models/unstable_mode.toml"),
        ];
        for file in models {
            let model = match file {
                None => Model::elastic_transport(),
                Some(f) => Model::load(&root.join(f)).unwrap(),
            };
            let data = map_data(&model);
            assert!(data.modal.is_some(), "{file:?}: modal form");
            let start = ClassicalGains::PAPER;
            let guess = data.closed_loop_poles(&start).unwrap();
            for (k22, k11) in [(0.0, -0.2), (0.2, 0.0), (0.12, -0.15), (0.05, -0.05)] {
                let g = ClassicalGains { k22, k11, ..start };
                let form = data.modal.as_ref().unwrap();
                let mut got = modal_aberth(form, &g.k_entries(), &guess, ANCHOR_SWEEPS)
                    .unwrap_or_else(|| panic!("{file:?}: no convergence at {g:?}"));
                let mut want = data.closed_loop_poles(&g).unwrap();
                sort_roots(&mut got);
                sort_roots(&mut want);
                let scale = want.iter().fold(0.0f64, |m, z| m.max(z.norm()));
                for (a, b) in got.iter().zip(&want) {
                    assert!(
                        (a - b).norm() <= 1e-8 * (b.norm() + 1e-6 * scale),
                        "{file:?} at {g:?}: {a} vs {b}"
                    );
                }
                assert_eq!(
                    got.iter().filter(|z| z.im > 0.0).count(),
                    want.iter().filter(|z| z.im > 0.0).count(),
                    "{file:?}: complex pairs"
                );
            }
        }
    }

    #[test]
    fn uncertain_f32_roots_are_flagged() {
        let c = |re, im| C64::new(re, im);
        assert!(!f32_roots_uncertain(
            &[c(-1.0, 2.0), c(-1.0, -2.0), c(-3.0, 0.0)],
            &[true; 3]
        ));
        assert!(f32_roots_uncertain(&[c(-1.0, 0.0)], &[false]));
        assert!(f32_roots_uncertain(&[c(-1e-4, 1.0)], &[true]));
        assert!(f32_roots_uncertain(&[c(-1.0, 1e-5)], &[true]));
        assert!(f32_roots_uncertain(&[c(f64::NAN, 0.0)], &[true]));
    }
}
