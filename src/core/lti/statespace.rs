//! State-space systems `ẋ = Ax + Bu, y = Cx + Du`: the numeric form of every model.
//!
//! * transfer-matrix evaluation `G(s) = C(sI − A)⁻¹B + D` via a Hessenberg reduction of `A`
//!   computed once (Laub, *IEEE TAC* 26, 1981): each frequency then costs one O(n²) shifted
//!   Hessenberg solve per input; for sweeps, the modal form `C·V·(sI − Λ)⁻¹·V⁻¹·B + D` from the
//!   eigen-decomposition ([`super::eigen`], O(n³) once) at O(n·p·m) per frequency, accepted
//!   only where it reproduces the Hessenberg evaluation to [`MODAL_TOL`]; where it does not
//!   and `A` is block lower triangular (a series connection such as the loop K(s)G(s)), the
//!   two diagonal blocks are evaluated separately, each in its own modal form, coupled
//!   through a low-rank factor of the off-diagonal block (`Cascade`: the exact inverse of a
//!   block-triangular matrix; more accurate than any factorization of the whole, which loses
//!   the zero block to rounding);
//! * per-channel transfer functions in ZPK form: zeros from [`super::zeros`], poles = eig(A),
//!   gain from one evaluation at a point away from all roots;
//! * the transmission-zero polynomial ψ(s) = det(sI − A)·det G(s) of a square system.

use nalgebra::{DMatrix, DVector};

use super::linalg::{eig, svd_real, CMatrix, C64};
use super::poly::{Poly, Zpk};
use super::zeros::transmission_zeros;
use crate::core::error::{numerical, CoreError, CoreResult};

/// A continuous-time LTI system in state-space form.
#[derive(Clone, Debug, PartialEq)]
pub struct StateSpace {
    /// State matrix (n×n).
    pub a: DMatrix<f64>,
    /// Input matrix (n×m).
    pub b: DMatrix<f64>,
    /// Output matrix (p×n).
    pub c: DMatrix<f64>,
    /// Feedthrough (p×m).
    pub d: DMatrix<f64>,
}

fn shape(m: &DMatrix<f64>) -> String {
    format!("{}×{}", m.nrows(), m.ncols())
}

impl StateSpace {
    /// Builds a system, checking dimensions and finiteness. `d = None` means zero feedthrough.
    pub fn new(
        a: DMatrix<f64>,
        b: DMatrix<f64>,
        c: DMatrix<f64>,
        d: Option<DMatrix<f64>>,
    ) -> CoreResult<Self> {
        let n = a.nrows();
        let dim = |what: &str, expected: String, got: String| CoreError::Dimension {
            what: what.to_string(),
            expected,
            got,
        };
        if a.ncols() != n {
            return Err(dim("A", format!("{n}×{n}"), shape(&a)));
        }
        if b.nrows() != n {
            return Err(dim("B", format!("{n}×m"), shape(&b)));
        }
        if c.ncols() != n {
            return Err(dim("C", format!("p×{n}"), shape(&c)));
        }
        let d = d.unwrap_or_else(|| DMatrix::zeros(c.nrows(), b.ncols()));
        if d.nrows() != c.nrows() || d.ncols() != b.ncols() {
            return Err(dim("D", format!("{}×{}", c.nrows(), b.ncols()), shape(&d)));
        }
        for (name, m) in [("A", &a), ("B", &b), ("C", &c), ("D", &d)] {
            if m.iter().any(|v| !v.is_finite()) {
                return Err(numerical(
                    "state-space model",
                    format!("matrix {name} has non-finite entries"),
                ));
            }
        }
        Ok(StateSpace { a, b, c, d })
    }

    /// Number of states.
    pub fn n_states(&self) -> usize {
        self.a.nrows()
    }

    /// Number of inputs.
    pub fn n_inputs(&self) -> usize {
        self.b.ncols()
    }

    /// Number of outputs.
    pub fn n_outputs(&self) -> usize {
        self.c.nrows()
    }

    /// Poles: eigenvalues of A.
    pub fn poles(&self) -> CoreResult<Vec<C64>> {
        eig(&self.a)
    }

    /// Characteristic polynomial det(sI − A) (monic, from the eigenvalues).
    pub fn char_poly(&self) -> CoreResult<Poly> {
        Ok(Poly::from_roots(1.0, &self.poles()?))
    }

    /// The subsystem from the inputs `cols` to the outputs `rows`.
    pub fn select(&self, rows: &[usize], cols: &[usize]) -> StateSpace {
        let n = self.n_states();
        let b = DMatrix::from_fn(n, cols.len(), |i, j| self.b[(i, cols[j])]);
        let c = DMatrix::from_fn(rows.len(), n, |i, j| self.c[(rows[i], j)]);
        let d = DMatrix::from_fn(rows.len(), cols.len(), |i, j| self.d[(rows[i], cols[j])]);
        StateSpace {
            a: self.a.clone(),
            b,
            c,
            d,
        }
    }

    /// `G(s)` at one complex point (LU solve). For sweeps use [`FreqEvaluator`].
    pub fn eval(&self, s: C64) -> CoreResult<CMatrix> {
        FreqEvaluator::new(self).eval(s)
    }

    /// Transmission zeros of a square system (see [`super::zeros`]).
    pub fn zeros(&self) -> CoreResult<Vec<C64>> {
        transmission_zeros(&self.a, &self.b, &self.c, &self.d)
    }

    /// The SISO transfer function from input `inp` to output `out` in ZPK form
    /// (all n poles kept; no cancellation).
    pub fn siso_zpk(&self, out: usize, inp: usize) -> CoreResult<Zpk> {
        self.siso_zpk_with_poles(out, inp, self.poles()?)
    }

    /// [`StateSpace::siso_zpk`] with the poles (`eig A`) already known.
    pub fn siso_zpk_with_poles(&self, out: usize, inp: usize, poles: Vec<C64>) -> CoreResult<Zpk> {
        let sub = self.select(&[out], &[inp]);
        let zeros = sub.zeros()?;
        let gain = gain_from_eval(&sub, &zeros, &poles, |g| g[(0, 0)])?;
        Ok(Zpk { gain, zeros, poles })
    }

    /// The transmission-zero polynomial ψ(s) = det(sI − A)·det G(s) of a square system, as
    /// `Zpk` with no poles (`gain · Π(s − zᵢ)`).
    pub fn zero_polynomial(&self) -> CoreResult<Zpk> {
        let zeros = self.zeros()?;
        let poles = self.poles()?;
        let gain = gain_from_eval(self, &zeros, &poles, det)?;
        Ok(Zpk {
            gain,
            zeros,
            poles: Vec::new(),
        })
    }

    /// Closed loop under static output feedback `u = −K y + P r` (D must be zero):
    /// `ẋ = (A − BKC)x + BP r`, `y = Cx`.
    pub fn static_feedback(&self, k: &DMatrix<f64>, p: &DMatrix<f64>) -> CoreResult<StateSpace> {
        if self.d.iter().any(|v| *v != 0.0) {
            return Err(numerical(
                "static output feedback",
                "systems with feedthrough D ≠ 0 are not supported",
            ));
        }
        if k.nrows() != self.n_inputs() || k.ncols() != self.n_outputs() {
            return Err(CoreError::Dimension {
                what: "feedback gain K".into(),
                expected: format!("{}×{}", self.n_inputs(), self.n_outputs()),
                got: shape(k),
            });
        }
        let a = &self.a - &self.b * k * &self.c;
        let b = &self.b * p;
        StateSpace::new(a, b, self.c.clone(), None)
    }

    /// Series connection `other ∘ self` (self's output feeds other's input).
    pub fn series(&self, other: &StateSpace) -> CoreResult<StateSpace> {
        if other.n_inputs() != self.n_outputs() {
            return Err(CoreError::Dimension {
                what: "series connection".into(),
                expected: format!("{} inputs", self.n_outputs()),
                got: format!("{} inputs", other.n_inputs()),
            });
        }
        let (n1, n2) = (self.n_states(), other.n_states());
        let mut a = DMatrix::zeros(n1 + n2, n1 + n2);
        a.view_mut((0, 0), (n1, n1)).copy_from(&self.a);
        a.view_mut((n1, n1), (n2, n2)).copy_from(&other.a);
        a.view_mut((n1, 0), (n2, n1))
            .copy_from(&(&other.b * &self.c));
        let mut b = DMatrix::zeros(n1 + n2, self.n_inputs());
        b.view_mut((0, 0), (n1, self.n_inputs())).copy_from(&self.b);
        b.view_mut((n1, 0), (n2, self.n_inputs()))
            .copy_from(&(&other.b * &self.d));
        let mut c = DMatrix::zeros(other.n_outputs(), n1 + n2);
        c.view_mut((0, 0), (other.n_outputs(), n1))
            .copy_from(&(&other.d * &self.c));
        c.view_mut((0, n1), (other.n_outputs(), n2))
            .copy_from(&other.c);
        let d = &other.d * &self.d;
        StateSpace::new(a, b, c, Some(d))
    }
}

/// Determinant of a small complex matrix.
pub fn det(g: &CMatrix) -> C64 {
    match (g.nrows(), g.ncols()) {
        (0, 0) => C64::new(1.0, 0.0),
        (1, 1) => g[(0, 0)],
        (2, 2) => g[(0, 0)] * g[(1, 1)] - g[(0, 1)] * g[(1, 0)],
        _ => g.clone().lu().determinant(),
    }
}

/// Gain of `gain·Π(s−z)/Π(s−p)` matched to `f(G(s₀))` at a point away from all roots.
fn gain_from_eval(
    sys: &StateSpace,
    zeros: &[C64],
    poles: &[C64],
    f: impl Fn(&CMatrix) -> C64,
) -> CoreResult<f64> {
    let r = zeros
        .iter()
        .chain(poles.iter())
        .fold(1.0f64, |m, z| m.max(z.norm()));
    let ev = FreqEvaluator::new(sys);
    // Two points off the real axis at twice the largest root radius; average for safety.
    let mut acc = 0.0;
    let pts = [
        C64::new(0.6, 1.7) * (2.0 * r),
        C64::new(-0.4, 2.3) * (2.0 * r),
    ];
    for s0 in pts {
        let g = f(&ev.eval(s0)?);
        // Poles and zeros interleaved: each factor pair |s0 − p|/|s0 − z| lies in [1/3, 3]
        // (|s0| = 2r), so the running product stays in range at any order (a product of all
        // poles first overflows beyond ~100 states).
        let mut ratio = g;
        for i in 0..poles.len().max(zeros.len()) {
            if let Some(p) = poles.get(i) {
                ratio *= s0 - p;
            }
            if let Some(z) = zeros.get(i) {
                ratio /= s0 - z;
            }
        }
        if !ratio.re.is_finite() {
            return Err(numerical("transfer-function gain", "evaluation overflowed"));
        }
        acc += ratio.re;
    }
    Ok(acc / pts.len() as f64)
}

/// Evaluates `G(s) = C(sI − A)⁻¹B + D` at many points, using the Hessenberg form of `A`
/// computed once (`A = Q H Qᵀ`, `B̃ = QᵀB`, `C̃ = CQ`).
///
/// [`FreqEvaluator::new_sweep`] also precomputes, when `A` is diagonalisable with a well
/// conditioned eigenvector matrix, the modal form `A = VΛV⁻¹`, `G(s) = CV(sI − Λ)⁻¹V⁻¹B + D`
/// (eigenvectors from [`super::eigen::Eigen`], O(n³) once), so that each frequency costs
/// O(n·p·m) instead of an O(n²) solve per input. The modal form is
/// accepted only when it reproduces the Hessenberg evaluation to [`MODAL_TOL`] (norm-wise
/// relative) at every mode's natural frequency and at the ends of the decade range around them;
/// otherwise (repeated or defective eigenvalues, an ill-conditioned basis) the evaluator uses
/// the Hessenberg solve.
#[derive(Clone, Debug)]
pub struct FreqEvaluator {
    /// Order n.
    n: usize,
    /// `−H` row-major (only the Hessenberg band is read).
    neg_h: Vec<f64>,
    /// `B̃ = QᵀB`, row-major n×m.
    bt: Vec<f64>,
    /// `C̃ = CQ`, row-major p×n.
    ct: Vec<f64>,
    d: DMatrix<f64>,
    modal: Option<Modal>,
    /// The block-triangular split ([`Cascade`]), where `A` has one and no modal form of the
    /// whole is accepted.
    cascade: Option<Box<Cascade>>,
}

/// A block lower-triangular realization `A = [[A₁₁, 0], [A₂₁, A₂₂]]` (a series connection,
/// such as the loop `K(s)G(s)`) evaluated block by block: with `R₁ = (sI − A₁₁)⁻¹`,
/// `R₂ = (sI − A₂₂)⁻¹` and `A₂₁ = UVᵀ` of numerical rank r (SVD),
/// `G(s) = D + C₁R₁B₁ + C₂R₂B₂ + (C₂R₂U)(VᵀR₁B₁)`, i.e. two evaluators of half the order,
/// `(A₁₁, B₁, [C₁; Vᵀ])` and `(A₂₂, [B₂, U], C₂)`, each with its own modal form.
///
/// Why: any factorization of the whole loses the exact zero block to rounding, and a large
/// coupling turns that rounding into feedback around lightly damped modes. On the 96-state LTR
/// loop (‖A₂₁‖ ≈ 2e6: the Kalman gains) the whole's modal form was 4e-8 off a 40-digit value
/// at 0.08 rad/s and was rightly refused, so every frequency cost an O(n²) Hessenberg solve;
/// the blocks' modal forms give 1e-11 there at O(n·(m + r)(p + r)) per frequency. On a
/// 22-state series connection with coupling 1e5 (unit test) the whole's Hessenberg solve is
/// 10 % off while LU solves of the whole and of the blocks agree to 1e-9.
///
/// Exact algebra given its parts, so it is checked by its parts: each block's modal form
/// against the block's Hessenberg evaluation ([`CASCADE_BLOCK_TOL`]) and `UVᵀ` against `A₂₁`
/// (the dropped singular values are below n·ε·σ₁) — not against the whole's Hessenberg
/// evaluation, which is the less accurate of the two.
#[derive(Clone, Debug)]
struct Cascade {
    /// `(A₁₁, B₁, [C₁; Vᵀ])`: (p + r)×m.
    first: FreqEvaluator,
    /// `(A₂₂, [B₂, U], C₂)`: p×(m + r).
    second: FreqEvaluator,
    /// The rank of `A₂₁`.
    r: usize,
}

/// Acceptance tolerance of a [`Cascade`] block's modal form against the block's Hessenberg
/// evaluation. Why not [`MODAL_TOL`]: the LTR compensator block (‖A‖ ≈ 2.1e6) has modal and
/// Hessenberg evaluations 8e-12 and 2.8e-11 off a 40-digit value at 56 rad/s, and their
/// difference of 1.03e-10 missed 1e-10 by the reference's own error. The cascade is never used
/// for the certificate (its residues are not exposed), only for the margins and the
/// approximations, which report 4–6 digits.
const CASCADE_BLOCK_TOL: f64 = 1e-9;

/// Largest rank of the coupling `A₂₁` for which [`Cascade`] is used (beyond it the two
/// evaluations cost about as much as the Hessenberg solve).
const CASCADE_MAX_RANK: usize = 8;

impl Cascade {
    /// The split of `sys` when `A` is block lower triangular (exact zeros above the diagonal
    /// blocks), both blocks have a modal form and `A₂₁` has rank ≤ [`CASCADE_MAX_RANK`]; the
    /// most balanced split is taken.
    fn new(sys: &StateSpace, max_cond: f64) -> Option<Cascade> {
        let n = sys.n_states();
        if n < 2 {
            return None;
        }
        // last[i]: the last non-zero column of row i; k splits when rows < k end before k.
        let mut best: Option<usize> = None;
        let mut reach = 0usize; // max over rows < k of (last non-zero column + 1)
        for k in 1..n {
            let row = k - 1;
            let last = (0..n)
                .rev()
                .find(|&j| sys.a[(row, j)] != 0.0)
                .map_or(0, |j| j + 1);
            reach = reach.max(last);
            if reach <= k {
                let bal = |k: usize| k.min(n - k);
                if best.is_none_or(|b| bal(k) > bal(b)) {
                    best = Some(k);
                }
            }
        }
        let k = best?;
        let (m, p) = (sys.n_inputs(), sys.n_outputs());
        let a11 = sys.a.view((0, 0), (k, k)).into_owned();
        let a22 = sys.a.view((k, k), (n - k, n - k)).into_owned();
        let a21 = sys.a.view((k, 0), (n - k, k)).into_owned();
        let svd = svd_real(&a21).ok()?;
        let s1 = svd.s.first().copied().unwrap_or(0.0);
        let tol = (n as f64) * f64::EPSILON * s1;
        // Singular values are non-increasing: keep the leading r.
        let r = svd.s.iter().filter(|&&s| s > tol).count();
        if r > CASCADE_MAX_RANK {
            return None;
        }
        let u_r = DMatrix::from_fn(n - k, r, |i, q| svd.u[(i, q)] * svd.s[q]);
        let vt_r = DMatrix::from_fn(r, k, |q, j| svd.v[(j, q)]);
        // The factorization reproduces the coupling (an SVD that did not converge would not).
        if (&u_r * &vt_r - &a21).amax() > 1e-10 * a21.amax() {
            return None;
        }
        let mut c1 = DMatrix::zeros(p + r, k);
        c1.view_mut((0, 0), (p, k))
            .copy_from(&sys.c.view((0, 0), (p, k)));
        c1.view_mut((p, 0), (r, k)).copy_from(&vt_r);
        let mut b2 = DMatrix::zeros(n - k, m + r);
        b2.view_mut((0, 0), (n - k, m))
            .copy_from(&sys.b.view((k, 0), (n - k, m)));
        b2.view_mut((0, m), (n - k, r)).copy_from(&u_r);
        let first = StateSpace::new(a11, sys.b.view((0, 0), (k, m)).into_owned(), c1, None).ok()?;
        let second =
            StateSpace::new(a22, b2, sys.c.view((0, k), (p, n - k)).into_owned(), None).ok()?;
        let first = FreqEvaluator::new_sweep_tol(&first, max_cond, CASCADE_BLOCK_TOL);
        let second = FreqEvaluator::new_sweep_tol(&second, max_cond, CASCADE_BLOCK_TOL);
        // Only worth it when both blocks evaluate in O(n) (a modal form, or a split of their own).
        (first.is_fast() && second.is_fast()).then_some(Cascade { first, second, r })
    }

    /// `G(s) − D` into `out` (p×m); an error at a pole of either block.
    fn eval(&self, s: C64, out: &mut CMatrix) -> CoreResult<()> {
        let f1 = self.first.eval(s)?; // (p + r)×m
        let f2 = self.second.eval(s)?; // p×(m + r)
        let (p, m) = (out.nrows(), out.ncols());
        for j in 0..m {
            for i in 0..p {
                let mut v = f1[(i, j)] + f2[(i, j)];
                for q in 0..self.r {
                    v += f2[(i, m + q)] * f1[(p + q, j)];
                }
                out[(i, j)] = v;
            }
        }
        Ok(())
    }
}

/// Modal form `G(s) = D + Σₖ Rₖ/(s − λₖ)` with the residues `Rₖ = (CV)ₖ(V⁻¹B)ₖ` (p×m,
/// column-major like the output), a conjugate pair `(λ, λ̄)` folded into one real-coefficient
/// term `(Q + sP)/((s − λ)(s − λ̄))` with `P = 2 Re R`, `Q = −2 Re(R λ̄)`.
#[derive(Clone, Debug)]
struct Modal {
    lambda: Vec<C64>,
    /// Per eigenvalue `λₖ`, the spectral norm of its rank-one residue,
    /// `‖Rₖ‖₂ = ‖(CV)ₖ‖₂·‖(V⁻¹B)ₖ‖₂` (for derivative bounds, [`FreqEvaluator::modal_residues`]).
    residue_norms: Vec<(C64, f64)>,
    /// Per eigenvalue `λₖ` (in the order of `lambda`), its residue `Rₖ` (p·m entries,
    /// column-major), pairs not folded ([`FreqEvaluator::modal_form`]).
    residues: Vec<C64>,
    terms: Vec<ModalTerm>,
    /// Per term, p·m coefficients: `Rₖ` for a single pole, `P + jQ` for a pair.
    coef: Vec<C64>,
}

/// One term of [`Modal`]: a pole, or a conjugate pair (`lam` the one with Im > 0).
#[derive(Clone, Copy, Debug)]
struct ModalTerm {
    lam: C64,
    pair: bool,
}

/// Acceptance tolerance of the modal form against the Hessenberg evaluation (norm-wise
/// relative, `max|ΔG| ≤ MODAL_TOL·max|G|` at the check frequencies).
///
/// Why 1e-10 and not tighter: on the 8-state LTR loops (observer poles at −4131 and −21439)
/// a 40-digit mpmath solve shows the Hessenberg result itself is 2.5–4e-12 off the exact
/// G(jω) and the modal one 7–9e-12 off, so the two differ by up to 4e-11; at 1e-10 both agree
/// to ten significant digits, far beyond the 4–6 digits any reported number carries.
pub const MODAL_TOL: f64 = 1e-10;

/// Eigenvalues closer than this times max|aᵢⱼ| count as repeated (no modal form): ≈ 4500 ε.
const MODAL_REPEAT_TOL: f64 = 1e-12;

/// Largest accepted condition number ‖V‖_F·‖V⁻¹‖_F / n of the eigenvector basis (unit
/// columns; 1 for an orthogonal basis).
const MODAL_MAX_COND: f64 = 1e3;

impl FreqEvaluator {
    /// Precomputes the Hessenberg form.
    pub fn new(sys: &StateSpace) -> Self {
        let n = sys.n_states();
        let (m, p) = (sys.n_inputs(), sys.n_outputs());
        if n == 0 {
            return FreqEvaluator {
                n,
                neg_h: Vec::new(),
                bt: Vec::new(),
                ct: Vec::new(),
                d: sys.d.clone(),
                modal: None,
                cascade: None,
            };
        }
        let (q, h) = sys.a.clone().hessenberg().unpack();
        let bt = q.transpose() * &sys.b;
        let ct = &sys.c * &q;
        let mut neg_h = vec![0.0; n * n];
        for i in 0..n {
            for j in i.saturating_sub(1)..n {
                neg_h[i * n + j] = -h[(i, j)];
            }
        }
        FreqEvaluator {
            n,
            neg_h,
            bt: (0..n * m).map(|k| bt[(k / m, k % m)]).collect(),
            ct: (0..p * n).map(|k| ct[(k / n, k % n)]).collect(),
            d: sys.d.clone(),
            modal: None,
            cascade: None,
        }
    }

    /// Like [`FreqEvaluator::new`], plus the modal form when `A` is diagonalisable and well
    /// conditioned (for sweeps over many frequencies; it costs one eigen-decomposition).
    pub fn new_sweep(sys: &StateSpace) -> Self {
        Self::new_sweep_cond(sys, MODAL_MAX_COND)
    }

    /// [`FreqEvaluator::new_sweep`] accepting eigenvector bases up to condition number
    /// `max_cond` (still only where the modal form reproduces the Hessenberg evaluation to
    /// [`MODAL_TOL`]); the robustness certificate uses 1e6, for its residue bounds.
    pub fn new_sweep_cond(sys: &StateSpace, max_cond: f64) -> Self {
        Self::new_sweep_tol(sys, max_cond, MODAL_TOL)
    }

    /// [`FreqEvaluator::new_sweep_cond`] with the modal form accepted to `tol` (the blocks of
    /// a [`Cascade`] use [`CASCADE_BLOCK_TOL`]).
    fn new_sweep_tol(sys: &StateSpace, max_cond: f64, tol: f64) -> Self {
        let mut ev = FreqEvaluator::new(sys);
        ev.modal = Modal::new(sys, max_cond).filter(|md| ev.modal_agrees(md, tol));
        if ev.modal.is_none() {
            ev.cascade = Cascade::new(sys, max_cond).map(Box::new);
        }
        ev
    }

    /// [`FreqEvaluator::new_sweep`] for a series connection (a loop `K(s)G(s)`): where `A` is
    /// block triangular the block-by-block [`Cascade`] is tried first and the modal form of
    /// the whole only without one. Why: the cascade is exact algebra given its blocks, and the
    /// whole's eigen-decomposition, which loses the zero block to rounding, is refused on the
    /// 96-state LTR loop anyway after an O(n³) solve at twice the blocks' order (40 ms of the
    /// loop's 70). Not for a plant: the design maps need its modal residues.
    pub fn new_series(sys: &StateSpace) -> Self {
        Self::new_series_cond(sys, MODAL_MAX_COND)
    }

    /// [`FreqEvaluator::new_series`] accepting eigenvector bases up to condition number
    /// `max_cond` (as [`FreqEvaluator::new_sweep_cond`]; T of a loop uses the certificate's
    /// bound, so that the block order changes only which form is tried first).
    pub fn new_series_cond(sys: &StateSpace, max_cond: f64) -> Self {
        let mut ev = FreqEvaluator::new(sys);
        ev.cascade = Cascade::new(sys, max_cond).map(Box::new);
        if ev.cascade.is_none() {
            ev.modal = Modal::new(sys, max_cond).filter(|md| ev.modal_agrees(md, MODAL_TOL));
        }
        ev
    }

    /// The poles of the fast form in use (the modal form's eigenvalues, or both blocks' of a
    /// [`Cascade`]); `None` for the Hessenberg evaluation.
    pub fn poles(&self) -> Option<Vec<C64>> {
        if let Some(md) = &self.modal {
            return Some(md.lambda.clone());
        }
        let c = self.cascade.as_ref()?;
        let mut p = c.first.poles()?;
        p.extend(c.second.poles()?);
        Some(p)
    }

    /// The evaluation in use: `"modal"` (the modal form of the whole), `"cascade"` (block by
    /// block, [`Cascade`]) or `"hessenberg"` (an O(n²) solve per frequency).
    pub fn form(&self) -> &'static str {
        if self.modal.is_some() {
            "modal"
        } else if self.cascade.is_some() {
            "cascade"
        } else {
            "hessenberg"
        }
    }

    /// Whether a frequency costs O(n) (the modal form or a [`Cascade`]), not an O(n²) solve.
    pub fn is_fast(&self) -> bool {
        self.modal.is_some() || self.cascade.is_some()
    }

    /// Whether the modal form is in use.
    pub fn is_modal(&self) -> bool {
        self.modal.is_some()
    }

    /// `(λₖ, ‖Rₖ‖₂)` for every eigenvalue of the modal form `G(s) = D + Σ Rₖ/(s − λₖ)`, when
    /// the modal form is in use (it reproduced the Hessenberg evaluation to [`MODAL_TOL`]).
    pub fn modal_residues(&self) -> Option<&[(C64, f64)]> {
        self.modal.as_ref().map(|md| md.residue_norms.as_slice())
    }

    /// The modal form `G(s) = D + Σₖ Rₖ/(s − λₖ)` in use, as `(λ, R)`: the eigenvalues and,
    /// per eigenvalue in the same order, its p×m residue `Rₖ = (CV)ₖ(V⁻¹B)ₖ` (column-major,
    /// `p·m` entries per eigenvalue; conjugate pairs not folded). `None` without a modal form.
    /// For consumers that need the residues themselves (the design maps' `f32` GPU upload).
    pub fn modal_form(&self) -> Option<(&[C64], &[C64])> {
        self.modal
            .as_ref()
            .map(|md| (md.lambda.as_slice(), md.residues.as_slice()))
    }

    /// The feedthrough D.
    pub fn feedthrough(&self) -> &DMatrix<f64> {
        &self.d
    }

    /// The evaluator without its modal form (Hessenberg solves only).
    pub fn hessenberg_only(&self) -> Self {
        FreqEvaluator {
            modal: None,
            cascade: None,
            ..self.clone()
        }
    }

    /// Number of outputs.
    pub fn n_outputs(&self) -> usize {
        self.d.nrows()
    }

    /// Number of inputs.
    pub fn n_inputs(&self) -> usize {
        self.d.ncols()
    }

    /// `G(s)`; an error when `s` is (numerically) a pole.
    pub fn eval(&self, s: C64) -> CoreResult<CMatrix> {
        let mut out = CMatrix::zeros(self.n_outputs(), self.n_inputs());
        let mut work = Vec::new();
        self.eval_into(s, &mut out, &mut work)?;
        Ok(out)
    }

    /// `G(s)` into `out` (p×m), reusing `work` (no allocation after the first call, except
    /// through a [`Cascade`], whose two blocks' values are two small matrices per call).
    pub fn eval_into(&self, s: C64, out: &mut CMatrix, work: &mut Vec<C64>) -> CoreResult<()> {
        if let Some(md) = &self.modal {
            if self.eval_modal(md, s, out) {
                return Ok(());
            }
        }
        if let Some(c) = &self.cascade {
            if self.eval_cascade(c, s, out) {
                return Ok(());
            }
        }
        self.eval_hessenberg(s, out, work)
    }

    /// Modal evaluation; false when some term is not finite (s at or near a pole).
    fn eval_modal(&self, md: &Modal, s: C64, out: &mut CMatrix) -> bool {
        let (m, p) = (self.n_inputs(), self.n_outputs());
        let pm = p * m;
        let o = out.as_mut_slice(); // column-major p×m
        for j in 0..m {
            for i in 0..p {
                o[j * p + i] = C64::new(self.d[(i, j)], 0.0);
            }
        }
        for (t, c) in md.terms.iter().zip(md.coef.chunks_exact(pm)) {
            if t.pair {
                let r = ((s - t.lam) * (s - t.lam.conj())).inv();
                for (o, pq) in o.iter_mut().zip(c) {
                    *o += C64::new(pq.im + pq.re * s.re, pq.re * s.im) * r;
                }
            } else {
                let r = (s - t.lam).inv();
                for (o, rk) in o.iter_mut().zip(c) {
                    *o += rk * r;
                }
            }
        }
        o.iter().all(|v| v.re.is_finite() && v.im.is_finite())
    }

    /// Whether the modal form reproduces the Hessenberg evaluation at the check frequencies.
    fn modal_agrees(&self, md: &Modal, tol: f64) -> bool {
        let moduli = md.lambda.iter().map(|l| l.norm()).collect();
        self.agrees(moduli, tol, |s, out| self.eval_modal(md, s, out))
    }

    /// Whether `fast` (false: not finite) reproduces the Hessenberg evaluation to `tol`
    /// (norm-wise relative) at `jω` for ω in `moduli` (the eigenvalue moduli, where the terms
    /// peak) and at two points beyond either end.
    fn agrees(&self, mut wn: Vec<f64>, tol: f64, fast: impl Fn(C64, &mut CMatrix) -> bool) -> bool {
        let (m, p) = (self.n_inputs(), self.n_outputs());
        wn.retain(|w| *w > 0.0 && w.is_finite());
        let lo = wn.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = wn.iter().copied().fold(0.0f64, f64::max);
        if lo.is_finite() {
            wn.extend([lo * 1e-2, lo * 0.3, hi * 3.0, hi * 1e2]);
        } else {
            wn.extend([1e-2, 1.0, 1e2]);
        }
        let mut gm = CMatrix::zeros(p, m);
        let mut gh = CMatrix::zeros(p, m);
        let mut work = Vec::new();
        for w in wn {
            let s = C64::new(0.0, w);
            if self.eval_hessenberg(s, &mut gh, &mut work).is_err() {
                continue;
            }
            if !fast(s, &mut gm) {
                return false;
            }
            let scale = gh.iter().fold(0.0f64, |a, v| a.max(v.norm()));
            let err = gm
                .iter()
                .zip(gh.iter())
                .fold(0.0f64, |a, (x, y)| a.max((x - y).norm()));
            if err.is_nan() || err > tol * scale {
                return false;
            }
        }
        true
    }

    /// The block-triangular evaluation ([`Cascade`]); false at a pole of a block or when
    /// some entry is not finite.
    fn eval_cascade(&self, c: &Cascade, s: C64, out: &mut CMatrix) -> bool {
        if c.eval(s, out).is_err() {
            return false;
        }
        for j in 0..out.ncols() {
            for i in 0..out.nrows() {
                out[(i, j)] += C64::new(self.d[(i, j)], 0.0);
            }
        }
        out.iter().all(|v| v.re.is_finite() && v.im.is_finite())
    }

    /// The Hessenberg solve (no allocation once `work` has grown).
    fn eval_hessenberg(&self, s: C64, out: &mut CMatrix, work: &mut Vec<C64>) -> CoreResult<()> {
        let n = self.n;
        let m = self.n_inputs();
        let p = self.n_outputs();
        for i in 0..p {
            for j in 0..m {
                out[(i, j)] = C64::new(self.d[(i, j)], 0.0);
            }
        }
        if n == 0 {
            return Ok(());
        }
        // work: n×n matrix M = sI − H (row-major) followed by n×m right-hand side.
        let zero = C64::new(0.0, 0.0);
        if work.len() != n * n + n * m {
            work.clear();
            work.resize(n * n + n * m, zero);
        }
        let (mm, rhs) = work.split_at_mut(n * n);
        for i in 0..n {
            let row = &mut mm[i * n..(i + 1) * n];
            let hrow = &self.neg_h[i * n..(i + 1) * n];
            for (j, (mv, &hv)) in row.iter_mut().zip(hrow).enumerate() {
                *mv = if j + 1 >= i { C64::new(hv, 0.0) } else { zero };
            }
            row[i] += s;
            for j in 0..m {
                rhs[i * m + j] = C64::new(self.bt[i * m + j], 0.0);
            }
        }
        // Gaussian elimination on an upper Hessenberg matrix: pivot between rows k and k+1.
        for k in 0..n {
            if k + 1 < n && mm[(k + 1) * n + k].norm_sqr() > mm[k * n + k].norm_sqr() {
                for j in k..n {
                    mm.swap(k * n + j, (k + 1) * n + j);
                }
                for j in 0..m {
                    rhs.swap(k * m + j, (k + 1) * m + j);
                }
            }
            let piv = mm[k * n + k];
            if (piv.re == 0.0 && piv.im == 0.0) || !piv.re.is_finite() || !piv.im.is_finite() {
                return Err(numerical(
                    "frequency response (Hessenberg solve)",
                    format!("sI − A is singular at s = {s}: s is a pole"),
                ));
            }
            if k + 1 < n {
                let f = mm[(k + 1) * n + k] / piv;
                if f.re != 0.0 || f.im != 0.0 {
                    for j in k..n {
                        let v = mm[k * n + j];
                        mm[(k + 1) * n + j] -= f * v;
                    }
                    for j in 0..m {
                        let v = rhs[k * m + j];
                        rhs[(k + 1) * m + j] -= f * v;
                    }
                }
            }
        }
        for k in (0..n).rev() {
            let piv = mm[k * n + k];
            for j in 0..m {
                let mut v = rhs[k * m + j];
                for l in k + 1..n {
                    v -= mm[k * n + l] * rhs[l * m + j];
                }
                rhs[k * m + j] = v / piv;
            }
        }
        for i in 0..p {
            for j in 0..m {
                let mut v = out[(i, j)];
                for l in 0..n {
                    v += rhs[l * m + j] * self.ct[i * n + l];
                }
                out[(i, j)] = v;
            }
        }
        Ok(())
    }
}

impl Modal {
    /// The modal form from the eigen-decomposition `A = VΛV⁻¹` ([`super::eigen::Eigen`]:
    /// eigenvectors from the real Schur form, O(n³) once), or `None` when an eigenvalue is
    /// repeated or V is ill conditioned.
    fn new(sys: &StateSpace, max_cond: f64) -> Option<Modal> {
        let n = sys.n_states();
        if n == 0 {
            return None;
        }
        let (lambda, mut v) = super::eigen::Eigen::new(&sys.a).ok()?.unpack();
        if n <= MODAL_POLISH_MAX_N {
            polish_eigenvectors(&sys.a, &lambda, &mut v);
        }
        let anorm = sys.a.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-300);
        // Distinct eigenvalues only: a value repeated to within rounding (≈ ε‖A‖, here
        // [`MODAL_REPEAT_TOL`]·max|aᵢⱼ|) is defective or needs a chosen basis. Close but
        // resolved eigenvalues are fine: a defective block splits by ≈ √ε‖A‖ under rounding,
        // and its nearly parallel eigenvectors fail the condition test below. (A relative
        // 1e-8 here rejected the 96-state LTR loop, whose compensator poles lie within
        // 0.002 of the bending poles they nearly cancel, next to Kalman gains of 2e6: a
        // basis of condition 227 went unused and every frequency cost a Hessenberg solve.)
        // Sorted by modulus: equal values are within a run of equal modulus.
        let tol = MODAL_REPEAT_TOL * anorm;
        for i in 0..n {
            for j in (0..i).rev() {
                if lambda[i].norm() - lambda[j].norm() > tol {
                    break;
                }
                if (lambda[i] - lambda[j]).norm() <= tol {
                    return None;
                }
            }
        }
        let vinv = super::linalg::complex_inverse(&v)?;
        // ‖V‖_F·‖V⁻¹‖_F ≥ n (unit columns): divide by n for a size-independent measure.
        let cond = v.norm() * vinv.norm() / n as f64;
        if !(cond.is_finite() && cond <= max_cond) {
            return None;
        }
        // V⁻¹B, n×m, from the explicit inverse (as before faer's LU: the stiff hf_mode_850
        // loop's σ at 0.01 rad/s is 5e-10 off its 60-digit value this way, 3.5e-9 by a solve
        // with B — rounding of a modal sum that cancels; tests/fuzz.rs allows 1e-9).
        let bm = &vinv * super::linalg::to_complex(&sys.b);
        let cm = super::linalg::real_times_complex(&sys.c, &v); // p×n
        let (m, p) = (sys.n_inputs(), sys.n_outputs());
        let residue = |k: usize| -> Vec<C64> {
            (0..p * m)
                .map(|idx| cm[(idx % p, k)] * bm[(k, idx / p)])
                .collect()
        };
        let residue_norms = (0..n)
            .map(|k| {
                let c2: f64 = (0..p).map(|i| cm[(i, k)].norm_sqr()).sum();
                let b2: f64 = (0..m).map(|j| bm[(k, j)].norm_sqr()).sum();
                (lambda[k], (c2 * b2).sqrt())
            })
            .collect();
        let residues = (0..n).flat_map(residue).collect();
        let mut terms = Vec::with_capacity(n);
        let mut coef = Vec::with_capacity(n * p * m);
        for (k, pair) in super::linalg::conjugate_terms(&lambda) {
            let lam = lambda[k];
            if pair {
                // R/(s − λ) + R̄/(s − λ̄) = (2Re R·s − 2Re(R λ̄))/((s − λ)(s − λ̄)).
                coef.extend(
                    residue(k)
                        .into_iter()
                        .map(|r| C64::new(2.0 * r.re, -2.0 * (r * lam.conj()).re)),
                );
            } else {
                coef.extend(residue(k));
            }
            terms.push(ModalTerm { lam, pair });
        }
        Some(Modal {
            lambda,
            residue_norms,
            residues,
            terms,
            coef,
        })
    }
}

/// Largest order whose eigenvectors get one step of inverse iteration (an O(n³) LU per vector)
/// before the modal form is built: on the stiff 8- and 12-state LTR loops (observer poles at
/// −4131 and −21439) the Schur-form vectors alone miss [`MODAL_TOL`].
const MODAL_POLISH_MAX_N: usize = 16;

/// One step of inverse iteration `(A − λI)·y = v` per eigenvector (conjugate pairs from the
/// first of the pair), each renormalised; a vector whose step fails is kept as it was.
fn polish_eigenvectors(a: &DMatrix<f64>, lambda: &[C64], v: &mut CMatrix) {
    let n = a.nrows();
    let ac = super::linalg::to_complex(a);
    let anorm = a.iter().fold(0.0f64, |m, x| m.max(x.abs())).max(1e-300);
    for (k, pair) in super::linalg::conjugate_terms(lambda) {
        let lam = lambda[k];
        let mu = lam + C64::new(1e-13 * anorm, 1e-13 * anorm);
        let shifted = &ac - CMatrix::identity(n, n) * mu;
        if let Some(y) = shifted.lu().solve(&v.column(k).into_owned()) {
            let nrm = y.norm();
            if nrm.is_finite()
                && nrm > 0.0
                && y.iter().all(|z| z.re.is_finite() && z.im.is_finite())
            {
                let y = y / C64::new(nrm, 0.0);
                v.set_column(k, &y);
                if pair {
                    v.set_column(k + 1, &y.map(|z| z.conj()));
                }
            }
        }
    }
}

/// Converts a slice of row vectors into a matrix (rows × cols), checking each row length.
pub fn matrix_from_rows(rows: &[Vec<f64>], cols: usize) -> Option<DMatrix<f64>> {
    if rows.iter().any(|r| r.len() != cols) {
        return None;
    }
    Some(DMatrix::from_fn(rows.len(), cols, |i, j| rows[i][j]))
}

/// A column vector from a slice.
pub fn col(v: &[f64]) -> DVector<f64> {
    DVector::from_column_slice(v)
}

#[cfg(test)]
mod modal_tests {
    use super::*;
    use crate::core::design::model::Model;
    use crate::core::design::pipeline::{run, DesignInputs};
    use crate::core::lti::freq::log_grid;

    /// max over the grid of max|ΔG| / max|G| between the modal and the Hessenberg paths.
    fn worst(sys: &StateSpace, omega: &[f64]) -> (bool, f64) {
        let ev = FreqEvaluator::new_sweep(sys);
        let hess = ev.hessenberg_only();
        let mut worst = 0.0f64;
        for &w in omega {
            let s = C64::new(0.0, w);
            worst = worst.max(rel_err(&ev.eval(s).unwrap(), &hess.eval(s).unwrap()));
        }
        (ev.is_modal(), worst)
    }

    #[test]
    fn modal_matches_hessenberg_on_the_papers_systems() {
        let inputs = DesignInputs::default();
        let studio = run(&Model::elastic_transport(), &inputs).unwrap();
        let omega = log_grid(0.01, 100.0, 1000);
        let gains = inputs.classical;
        let g = &studio.plant.g;
        let sys = &studio.plant.sys;
        let loop_ss =
            StateSpace::new(sys.a.clone(), sys.b.clone(), gains.k_matrix() * &g.c, None).unwrap();
        for sys in [
            sys,
            g,
            &studio.classical.closed_loop,
            &studio.model_following.closed_loop,
            &loop_ss,
        ] {
            let (modal, e) = worst(sys, &omega);
            assert!(modal, "modal form rejected on a 4-state system");
            assert!(e <= 1e-12, "modal vs Hessenberg {e:e}");
        }
    }

    /// The unfolded residues of [`FreqEvaluator::modal_form`] rebuild the folded evaluation.
    #[test]
    fn modal_form_residues_rebuild_the_evaluation() {
        let studio = run(&Model::elastic_transport(), &DesignInputs::default()).unwrap();
        let g = &studio.plant.g;
        let ev = FreqEvaluator::new_sweep(g);
        let (lam, res) = ev.modal_form().expect("modal form of the paper's G");
        let (p, m) = (g.n_outputs(), g.n_inputs());
        assert_eq!((lam.len(), res.len()), (g.n_states(), g.n_states() * p * m));
        for w in [0.05, 1.4, 6.0, 40.0] {
            let s = C64::new(0.0, w);
            let mut sum = super::super::linalg::to_complex(&g.d);
            for (k, l) in lam.iter().enumerate() {
                for j in 0..m {
                    for i in 0..p {
                        sum[(i, j)] += res[k * p * m + j * p + i] / (s - l);
                    }
                }
            }
            let e = rel_err(&sum, &ev.eval(s).unwrap());
            assert!(e <= 1e-12, "{w}: {e:e}");
        }
    }

    #[test]
    fn modal_matches_hessenberg_on_random_systems() {
        // A small deterministic generator (no dependency on the test crate's RNG).
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut rnd = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let omega = log_grid(0.01, 100.0, 400);
        let mut accepted = 0;
        for trial in 0..40 {
            let (n, m, p) = (2 + trial % 6, 1 + trial % 2, 1 + trial % 3);
            let a = DMatrix::from_fn(n, n, |_, _| 3.0 * rnd());
            let b = DMatrix::from_fn(n, m, |_, _| rnd());
            let c = DMatrix::from_fn(p, n, |_, _| rnd());
            let d = DMatrix::from_fn(p, m, |_, _| 0.1 * rnd());
            let sys = StateSpace::new(a, b, c, Some(d)).unwrap();
            if eig(&sys.a).unwrap().iter().any(|l| l.re.abs() < 1e-3) {
                continue; // a pole on the axis
            }
            let (modal, e) = worst(&sys, &omega);
            if modal {
                accepted += 1;
                assert!(e <= 1e-12, "trial {trial}: modal vs Hessenberg {e:e}");
            }
        }
        assert!(
            accepted >= 20,
            "modal form accepted on only {accepted} systems"
        );
    }

    #[test]
    fn defective_matrix_falls_back_to_hessenberg() {
        // A Jordan block: no eigenvector basis.
        let a = DMatrix::from_row_slice(2, 2, &[-1.0, 1.0, 0.0, -1.0]);
        let sys = StateSpace::new(
            a,
            DMatrix::from_column_slice(2, 1, &[0.0, 1.0]),
            DMatrix::from_row_slice(1, 2, &[1.0, 0.0]),
            None,
        )
        .unwrap();
        let ev = FreqEvaluator::new_sweep(&sys);
        assert!(!ev.is_modal());
        let g = ev.eval(C64::new(0.0, 2.0)).unwrap()[(0, 0)];
        let want = (C64::new(1.0, 2.0) * C64::new(1.0, 2.0)).inv();
        assert!((g - want).norm() < 1e-14);
        // A pole hit exactly is still an error.
        assert!(ev.eval(C64::new(-1.0, 0.0)).is_err());
    }

    /// `C(sI − A)⁻¹B + D` by a complex LU solve of the whole (partial pivoting): an
    /// evaluation independent of the Hessenberg, modal and cascade paths.
    fn lu_eval(sys: &StateSpace, s: C64) -> CMatrix {
        let n = sys.n_states();
        let m = CMatrix::identity(n, n) * s - super::super::linalg::to_complex(&sys.a);
        let x = m
            .lu()
            .solve(&super::super::linalg::to_complex(&sys.b))
            .unwrap();
        super::super::linalg::to_complex(&sys.c) * x + super::super::linalg::to_complex(&sys.d)
    }

    /// max|a − b| / max|b| (norm-wise relative).
    fn rel_err(a: &CMatrix, b: &CMatrix) -> f64 {
        let scale = b.iter().fold(0.0f64, |m, v| m.max(v.norm()));
        a.iter()
            .zip(b.iter())
            .fold(0.0f64, |m, (x, y)| m.max((x - y).norm()))
            / scale
    }

    /// A stable random system of order n with lightly damped pairs and one fast pole.
    fn random_stable(n: usize, m: usize, p: usize, seed: u64, d_scale: f64) -> StateSpace {
        let mut state = seed;
        let mut rnd = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        // Block-diagonal modes in a random (well-conditioned) basis.
        let mut a = DMatrix::zeros(n, n);
        let mut k = 0;
        while k + 1 < n {
            let w = 10f64.powf(2.0 * rnd() + 0.5);
            let zeta = 0.01 + 0.05 * rnd().abs();
            a[(k, k)] = -zeta * w;
            a[(k + 1, k + 1)] = -zeta * w;
            a[(k, k + 1)] = w;
            a[(k + 1, k)] = -w;
            k += 2;
        }
        if k < n {
            a[(k, k)] = -3e3;
        }
        let t = DMatrix::from_fn(n, n, |i, j| if i == j { 1.0 } else { 0.0 } + 0.3 * rnd());
        let ti = t.clone().try_inverse().unwrap();
        let b = DMatrix::from_fn(n, m, |_, _| rnd());
        let c = DMatrix::from_fn(p, n, |_, _| rnd());
        let d = DMatrix::from_fn(p, m, |_, _| d_scale * rnd());
        StateSpace::new(&t * a * &ti, &t * b, c * &ti, Some(d)).unwrap()
    }

    /// `G₂∘G₁` at `s` from complex LU solves of the two blocks (the exact block-triangular
    /// inverse, no SVD, no modal form): the independent reference of a series connection.
    fn series_lu_eval(g1: &StateSpace, g2: &StateSpace, s: C64) -> CMatrix {
        lu_eval(g2, s) * lu_eval(g1, s)
    }

    /// Series connections `G₂∘G₁` with a large coupling gain (the LTR loop's shape) and
    /// feedthroughs (so every block of the general cascade formula is non-zero) evaluate
    /// block by block, agree with LU solves of the two blocks to the blocks' acceptance
    /// tolerance over 0.01…1000 rad/s, and beat the whole's Hessenberg solve.
    #[test]
    fn series_connections_evaluate_block_by_block() {
        let omega = log_grid(0.01, 1e3, 300);
        for (trial, (n1, n2, gain)) in [(6, 8, 1.0), (12, 10, 1e5), (20, 21, 1e6), (9, 2, 30.0)]
            .into_iter()
            .enumerate()
        {
            let g1 = random_stable(n1, 2, 2, 0x9e37 + trial as u64, 0.1);
            let mut g2 = random_stable(n2, 2, 2, 0x7f4a + trial as u64, 0.2);
            g2.b *= gain;
            let l = g1.series(&g2).unwrap();
            let ev = FreqEvaluator::new_sweep(&l);
            assert_eq!(ev.form(), "cascade", "trial {trial}");
            let hess = ev.hessenberg_only();
            let (mut worst, mut worst_hess) = (0.0f64, 0.0f64);
            for &w in &omega {
                let s = C64::new(0.0, w);
                let want = series_lu_eval(&g1, &g2, s);
                worst = worst.max(rel_err(&ev.eval(s).unwrap(), &want));
                worst_hess = worst_hess.max(rel_err(&hess.eval(s).unwrap(), &want));
            }
            assert!(worst <= CASCADE_BLOCK_TOL, "trial {trial}: {worst:e}");
            // Why the split: the whole's Hessenberg solve loses the zero block to rounding
            // (10 % off on the second case).
            assert!(
                worst <= worst_hess,
                "trial {trial}: {worst:e} vs {worst_hess:e}"
            );
        }
    }

    /// The split is found where the zero block is (not only at the end), a block-diagonal
    /// system (coupling of rank 0) splits, a full-rank coupling does not, and a system with
    /// no zero block has no split.
    #[test]
    fn cascade_split_rules() {
        let g1 = random_stable(8, 2, 2, 11, 0.0);
        let g2 = random_stable(8, 2, 2, 12, 0.0);
        // Parallel: A block diagonal.
        let n = 16;
        let mut a = DMatrix::zeros(n, n);
        a.view_mut((0, 0), (8, 8)).copy_from(&g1.a);
        a.view_mut((8, 8), (8, 8)).copy_from(&g2.a);
        let mut b = DMatrix::zeros(n, 2);
        b.view_mut((0, 0), (8, 2)).copy_from(&g1.b);
        b.view_mut((8, 0), (8, 2)).copy_from(&g2.b);
        let mut c = DMatrix::zeros(2, n);
        c.view_mut((0, 0), (2, 8)).copy_from(&g1.c);
        c.view_mut((0, 8), (2, 8)).copy_from(&g2.c);
        let par = StateSpace::new(a.clone(), b.clone(), c.clone(), None).unwrap();
        let cs = Cascade::new(&par, MODAL_MAX_COND).expect("parallel splits");
        assert_eq!(cs.r, 0);
        let s = C64::new(0.0, 3.7);
        let mut out = CMatrix::zeros(2, 2);
        cs.eval(s, &mut out).unwrap();
        assert!(rel_err(&out, &lu_eval(&par, s)) <= 1e-12);
        // A full-rank coupling (rank 8 > CASCADE_MAX_RANK? no: rank 8 = the limit) of rank 8
        // is accepted; 9 states coupled at full rank are not.
        let g3 = random_stable(10, 2, 2, 13, 0.0);
        let g4 = random_stable(10, 2, 2, 14, 0.0);
        let mut a = DMatrix::zeros(20, 20);
        a.view_mut((0, 0), (10, 10)).copy_from(&g3.a);
        a.view_mut((10, 10), (10, 10)).copy_from(&g4.a);
        a.view_mut((10, 0), (10, 10))
            .copy_from(&DMatrix::from_fn(
                10,
                10,
                |i, j| if i == j { 1.0 } else { 0.1 },
            ));
        let mut b = DMatrix::zeros(20, 2);
        b.view_mut((0, 0), (10, 2)).copy_from(&g3.b);
        let mut c = DMatrix::zeros(2, 20);
        c.view_mut((0, 10), (2, 10)).copy_from(&g4.c);
        let full = StateSpace::new(a, b, c, None).unwrap();
        assert!(
            Cascade::new(&full, MODAL_MAX_COND).is_none(),
            "rank 10 coupling split"
        );
        // No zero block at all.
        let dense = random_stable(12, 2, 2, 15, 0.0);
        assert!(Cascade::new(&dense, MODAL_MAX_COND).is_none());
        // The evaluator of the full-rank case is still right (Hessenberg or modal).
        let ev = FreqEvaluator::new_sweep(&full);
        assert!(rel_err(&ev.eval(s).unwrap(), &lu_eval(&full, s)) <= 1e-10);
    }
}
