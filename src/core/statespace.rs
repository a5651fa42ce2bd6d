//! State-space systems `ẋ = Ax + Bu, y = Cx + Du`: the numeric form of every model.
//!
//! * transfer-matrix evaluation `G(s) = C(sI − A)⁻¹B + D` via a Hessenberg reduction of `A`
//!   computed once (Laub, *IEEE TAC* 26, 1981): each frequency then costs one O(n²) shifted
//!   Hessenberg solve per input;
//! * per-channel transfer functions in ZPK form: zeros from [`super::zeros`], poles = eig(A),
//!   gain from one evaluation at a point away from all roots;
//! * the transmission-zero polynomial ψ(s) = det(sI − A)·det G(s) of a square system.

use nalgebra::{DMatrix, DVector};

use super::error::{numerical, CoreError, CoreResult};
use super::linalg::{eig, CMatrix, C64};
use super::poly::{Poly, Zpk};
use super::zeros::transmission_zeros;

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
        let sub = self.select(&[out], &[inp]);
        let zeros = sub.zeros()?;
        let poles = self.poles()?;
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
        let mut ratio = g;
        for p in poles {
            ratio *= s0 - p;
        }
        for z in zeros {
            ratio /= s0 - z;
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
#[derive(Clone, Debug)]
pub struct FreqEvaluator {
    h: DMatrix<f64>,
    bt: DMatrix<f64>,
    ct: DMatrix<f64>,
    d: DMatrix<f64>,
}

impl FreqEvaluator {
    /// Precomputes the Hessenberg form.
    pub fn new(sys: &StateSpace) -> Self {
        let n = sys.n_states();
        if n == 0 {
            return FreqEvaluator {
                h: DMatrix::zeros(0, 0),
                bt: DMatrix::zeros(0, sys.n_inputs()),
                ct: DMatrix::zeros(sys.n_outputs(), 0),
                d: sys.d.clone(),
            };
        }
        let (q, h) = sys.a.clone().hessenberg().unpack();
        FreqEvaluator {
            bt: q.transpose() * &sys.b,
            ct: &sys.c * &q,
            h,
            d: sys.d.clone(),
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

    /// `G(s)` into `out` (p×m), reusing `work` (no allocation after the first call).
    pub fn eval_into(&self, s: C64, out: &mut CMatrix, work: &mut Vec<C64>) -> CoreResult<()> {
        let n = self.h.nrows();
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
        work.clear();
        work.resize(n * n + n * m, C64::new(0.0, 0.0));
        let (mm, rhs) = work.split_at_mut(n * n);
        for i in 0..n {
            for j in 0..n {
                let hij = if j + 1 >= i { self.h[(i, j)] } else { 0.0 };
                mm[i * n + j] = C64::new(-hij, 0.0);
            }
            mm[i * n + i] += s;
            for j in 0..m {
                rhs[i * m + j] = C64::new(self.bt[(i, j)], 0.0);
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
                    v += rhs[l * m + j] * self.ct[(i, l)];
                }
                out[(i, j)] = v;
            }
        }
        Ok(())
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
