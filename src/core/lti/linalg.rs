//! Small dense linear-algebra helpers on top of nalgebra.
//!
//! * eigenvalues of a real matrix: [`eig`], a thin wrapper of [`super::eigen`] (balancing,
//!   then faer's multishift real Schur QR);
//! * complex linear solves by partial-pivoting LU: [`ComplexLu`] and [`complex_inverse`]
//!   (faer's blocked LU from [`FAER_LU_MIN_N`] states, nalgebra's below), and real × complex products as two real GEMMs
//!   ([`real_times_complex`]): nalgebra's LU and products over
//!   `Complex<f64>` take its generic, unblocked path (at 192 states 5–10× slower), and these
//!   serve every eigenvector basis of the crate;
//! * 2×2 complex singular values in closed form ([`sigma_max_2x2`]: the largest eigenvalue of
//!   the 2×2 Hermitian `MMᴴ`, scaled; [`svd2`]);
//! * the singular value decomposition of larger matrices by faer ([`svd_real`],
//!   [`singular_values_real`], [`singular_values_complex`]). nalgebra's SVD is not used: its
//!   bidiagonal QR with the tolerance `ε` returned the two smallest singular values of a 12×6
//!   least-squares matrix 8 % off (nalgebra issue #1172, PR #1590 open), which sent a Riccati
//!   solve to a non-stabilizing solution (`riccati::tests::
//!   care_on_a_five_unstable_mode_single_input_draw`).
//!
//! Eigenvalues are returned sorted by imaginary part descending within a conjugate pair and
//! by magnitude overall (see [`sort_roots`]), and complex pairs are made exactly conjugate.

use nalgebra::DMatrix;

use crate::core::error::{numerical, CoreResult};

/// Complex number type of the core.
pub type C64 = nalgebra::Complex<f64>;

/// A complex matrix.
pub type CMatrix = DMatrix<C64>;

/// Imaginary parts below `IMAG_TOL·|λ|` are treated as real when pairing roots.
pub const IMAG_TOL: f64 = 1e-9;

/// Eigenvalues of a real square matrix (see [`super::eigen`]: balanced multishift QR).
///
/// Returns conjugate pairs made exactly conjugate, real eigenvalues with zero imaginary
/// part, sorted by [`sort_roots`].
pub fn eig(a: &DMatrix<f64>) -> CoreResult<Vec<C64>> {
    super::eigen::eigenvalues(a)
}

/// Makes a set of roots of a real problem exactly conjugate-closed: imaginary parts below
/// [`IMAG_TOL`] relative are zeroed, and each pair gets the mean real part and |imag|.
pub fn clean_conjugates(roots: &mut [C64]) {
    let n = roots.len();
    let mut used = vec![false; n];
    for i in 0..n {
        let r = roots[i];
        if r.im.abs() <= IMAG_TOL * r.norm().max(1e-300) {
            roots[i].im = 0.0;
            used[i] = true;
        }
    }
    for i in 0..n {
        if used[i] {
            continue;
        }
        used[i] = true;
        let r = roots[i];
        // Partner: closest unused root to conj(r).
        let mut best = None;
        let mut best_d = f64::INFINITY;
        for (j, u) in used.iter().enumerate() {
            if !u {
                let d = (roots[j] - r.conj()).norm();
                if d < best_d {
                    best_d = d;
                    best = Some(j);
                }
            }
        }
        if let Some(j) = best {
            used[j] = true;
            let re = 0.5 * (r.re + roots[j].re);
            let im = 0.5 * (r.im.abs() + roots[j].im.abs());
            roots[i] = C64::new(re, im);
            roots[j] = C64::new(re, -im);
        }
    }
}

/// The product of two row-major 2×2 matrices of any entries that multiply and add (real
/// gains times complex residues, complex loops): `[a₀b₀ + a₁b₂, a₀b₁ + a₁b₃, a₂b₀ + a₃b₂,
/// a₂b₁ + a₃b₃]`.
pub fn mul_2x2<A, B, C>(a: &[A; 4], b: &[B; 4]) -> [C; 4]
where
    A: Copy + std::ops::Mul<B, Output = C>,
    B: Copy,
    C: std::ops::Add<Output = C>,
{
    [
        a[0] * b[0] + a[1] * b[2],
        a[0] * b[1] + a[1] * b[3],
        a[2] * b[0] + a[3] * b[2],
        a[2] * b[1] + a[3] * b[3],
    ]
}

/// `(lo, hi)`: the smallest nonzero |λ| (1 when there is none) and the largest |λ| (at least
/// 1e-300) of a set of eigenvalues — the band over which a modal form is checked against
/// Hessenberg solves (a decade beyond either end).
pub fn modulus_band(lambda: &[C64]) -> (f64, f64) {
    let lo = lambda
        .iter()
        .map(|l| l.norm())
        .filter(|w| *w > 0.0)
        .fold(f64::INFINITY, f64::min);
    let hi = lambda.iter().fold(1e-300f64, |m, l| m.max(l.norm()));
    (if lo.is_finite() { lo } else { 1.0 }, hi)
}

/// The terms of eigenvalues whose conjugate pairs are adjacent (`Im > 0` first, exactly
/// conjugate, as [`super::eigen::Eigen`] returns them): `(k, pair)` for each real or unpaired
/// eigenvalue `k` (`pair` false) and for the first of each pair (`pair` true: its partner is
/// `k + 1`), in order.
pub fn conjugate_terms(lambda: &[C64]) -> Vec<(usize, bool)> {
    let n = lambda.len();
    let mut terms = Vec::with_capacity(n);
    let mut k = 0;
    while k < n {
        let pair = lambda[k].im > 0.0 && k + 1 < n && lambda[k + 1] == lambda[k].conj();
        terms.push((k, pair));
        k += if pair { 2 } else { 1 };
    }
    terms
}

/// Sorts roots by magnitude, then by imaginary part descending (so a pair is `a+jb, a−jb`).
pub fn sort_roots(roots: &mut [C64]) {
    roots.sort_by(|x, y| {
        let (mx, my) = (x.norm(), y.norm());
        let tol = 1e-12 * mx.max(my).max(1e-300);
        if (mx - my).abs() > tol {
            mx.total_cmp(&my)
        } else {
            y.im.total_cmp(&x.im)
        }
    });
}

/// Solves the complex system `M x = b` by LU with partial pivoting (in place on copies).
pub fn csolve(m: &CMatrix, b: &CMatrix) -> CoreResult<CMatrix> {
    m.clone()
        .lu()
        .solve(b)
        .ok_or_else(|| numerical("complex LU solve", "matrix is singular"))
}

/// Order from which [`ComplexLu`] factors with faer's blocked LU; below it with nalgebra's
/// (as fast at that size, and bit for bit the numbers the paper's and the small models'
/// references were checked with).
pub const FAER_LU_MIN_N: usize = 32;

/// A complex square matrix factored by LU with partial pivoting ([`ComplexLu::new`]): faer's
/// blocked LU from [`FAER_LU_MIN_N`], nalgebra's below.
///
/// Solve with it rather than multiply by an explicit inverse formed from triangular inverses:
/// on the 96-state LTR loop's eigenvector basis (condition ≈ 200), `V⁻¹·B` from faer's
/// `inverse()` put the modal frequency response 2e-9 off the Hessenberg one where the solve
/// gives 1e-11 (the residues of nearly uncontrollable modes are small differences).
pub enum ComplexLu {
    /// nalgebra's LU (small orders).
    Small(nalgebra::LU<C64, nalgebra::Dyn, nalgebra::Dyn>),
    /// faer's blocked LU.
    Blocked(faer::linalg::solvers::PartialPivLu<C64>),
}

impl ComplexLu {
    /// Factors `m`; `None` when it is not square, a pivot is zero or not finite (singular).
    pub fn new(m: &CMatrix) -> Option<Self> {
        let n = m.nrows();
        if n != m.ncols() {
            return None;
        }
        let bad = |p: C64| p == C64::new(0.0, 0.0) || !(p.re.is_finite() && p.im.is_finite());
        if n < FAER_LU_MIN_N {
            let lu = m.clone().lu();
            let u = lu.u();
            return (!(0..n).any(|k| bad(u[(k, k)]))).then_some(ComplexLu::Small(lu));
        }
        let lu = faer::MatRef::from_column_major_slice(m.as_slice(), n, n).partial_piv_lu();
        let udiag = lu.U().diagonal().column_vector();
        (!(0..n).any(|k| bad(udiag[k]))).then_some(ComplexLu::Blocked(lu))
    }

    /// The order.
    fn order(&self) -> usize {
        match self {
            ComplexLu::Small(lu) => lu.l().nrows(),
            ComplexLu::Blocked(lu) => lu.U().nrows(),
        }
    }

    /// `M⁻¹·B`; `None` when the dimensions differ or the solution is not finite.
    pub fn solve(&self, b: &CMatrix) -> Option<CMatrix> {
        let n = self.order();
        if b.nrows() != n {
            return None;
        }
        if n == 0 {
            return Some(CMatrix::zeros(0, b.ncols()));
        }
        match self {
            ComplexLu::Small(lu) => finite(lu.solve(b)?),
            ComplexLu::Blocked(lu) => {
                use faer::linalg::solvers::Solve;
                let x = lu.solve(faer::MatRef::from_column_major_slice(
                    b.as_slice(),
                    n,
                    b.ncols(),
                ));
                finite(CMatrix::from_fn(n, b.ncols(), |i, j| x[(i, j)]))
            }
        }
    }

    /// `M⁻¹·B` for a real `B`.
    pub fn solve_real(&self, b: &DMatrix<f64>) -> Option<CMatrix> {
        self.solve(&to_complex(b))
    }

    /// The explicit inverse, as the solve of `M·X = I` (as nalgebra's `try_inverse`: faer's
    /// own `inverse()`, by triangular inverses, was the one 2e-9 off above); `None` when not
    /// finite.
    pub fn inverse(&self) -> Option<CMatrix> {
        let n = self.order();
        self.solve(&CMatrix::identity(n, n))
    }
}

/// `m` when every entry is finite.
fn finite(m: CMatrix) -> Option<CMatrix> {
    m.iter()
        .all(|z| z.re.is_finite() && z.im.is_finite())
        .then_some(m)
}

/// The inverse of a complex square matrix by [`ComplexLu`]; `None` when it is singular or
/// numerically singular (a zero pivot, or an inverse that is not finite).
pub fn complex_inverse(m: &CMatrix) -> Option<CMatrix> {
    ComplexLu::new(m)?.inverse()
}

/// The real and imaginary parts of a complex matrix.
fn split(v: &CMatrix) -> (DMatrix<f64>, DMatrix<f64>) {
    (v.map(|z| z.re), v.map(|z| z.im))
}

/// Joins real and imaginary parts.
fn join(re: &DMatrix<f64>, im: &DMatrix<f64>) -> CMatrix {
    re.zip_map(im, C64::new)
}

/// `A·V` for real `A` and complex `V`: `A·Re V + j A·Im V` (two real GEMMs).
///
/// # Panics
/// When the inner dimensions differ (as nalgebra's product does).
pub fn real_times_complex(a: &DMatrix<f64>, v: &CMatrix) -> CMatrix {
    let (re, im) = split(v);
    join(&(a * re), &(a * im))
}

/// Converts a real matrix to complex.
pub fn to_complex(a: &DMatrix<f64>) -> CMatrix {
    a.map(|v| C64::new(v, 0.0))
}

/// σ_max of the 2×2 complex matrix `[[m₀, m₁], [m₂, m₃]]` (row-major): √λ_max(MMᴴ) with
/// `λ_max = (p + t)/2 + √((p − t)²/4 + |r|²)`, `p, t` the squared row norms and `r` the row
/// inner product, after scaling by the largest modulus (no difference of nearly equal squares,
/// no overflow). The one closed-form 2×2 singular value of the crate: [`svd2`], [`sigma_max`],
/// the robustness and margin sweeps and the design maps call it; its `f32` twin is
/// `sigma_max2` in `shaders/map_common.wgsl`.
pub fn sigma_max_2x2(m: [C64; 4]) -> f64 {
    let s = m
        .iter()
        .fold(0.0f64, |acc, z| acc.max(z.re.abs()).max(z.im.abs()));
    if s == 0.0 || !s.is_finite() {
        return s;
    }
    let [a, b, c, d] = m.map(|z| z / s);
    let p = a.norm_sqr() + b.norm_sqr();
    let t = c.norm_sqr() + d.norm_sqr();
    let r = a * c.conj() + b * d.conj();
    // Entries are ≤ 1 after the scaling, so the squares cannot overflow (and hypot, which
    // guards against that, costs several times a square root).
    let lam = 0.5 * (p + t) + (0.25 * (p - t) * (p - t) + r.norm_sqr()).sqrt();
    s * lam.sqrt()
}

/// Singular values (σ_max, σ_min) of a 2×2 complex matrix `[[a, b], [c, d]]`, in closed form:
/// σ_max by [`sigma_max_2x2`], σ_min as |det M| / σ_max (no cancellation).
pub fn svd2(a: C64, b: C64, c: C64, d: C64) -> (f64, f64) {
    let smax = sigma_max_2x2([a, b, c, d]);
    let det = a * d - b * c;
    // |det| without `hypot` where |det|² is a normal number.
    let det2 = det.norm_sqr();
    let det = if det2.is_normal() && det2 < 1e300 {
        det2.sqrt()
    } else {
        det.norm()
    };
    let smin = if smax > 0.0 { det / smax } else { 0.0 };
    (smax, smin)
}

/// Largest singular value of a complex matrix (closed form for 1×1 and 2×2, SVD otherwise).
pub fn sigma_max(m: &CMatrix) -> f64 {
    match (m.nrows(), m.ncols()) {
        (1, 1) => m[(0, 0)].norm(),
        (2, 2) => svd2(m[(0, 0)], m[(0, 1)], m[(1, 0)], m[(1, 1)]).0,
        _ => match singular_values_complex(m) {
            Ok(sv) => sv.first().copied().unwrap_or(0.0),
            Err(_) => f64::NAN,
        },
    }
}

/// Smallest singular value of a real matrix (faer's SVD); `NaN` when the SVD fails.
pub fn sigma_min_real(m: &DMatrix<f64>) -> f64 {
    match singular_values_real(m) {
        Ok(sv) => sv.last().copied().unwrap_or(f64::INFINITY),
        Err(_) => f64::NAN,
    }
}

/// Thin singular value decomposition `M = U·diag(s)·Vᵀ` of a real `r×c` matrix: `U` is
/// `r×k`, `V` is `c×k` with `k = min(r, c)`, `s` non-increasing.
#[derive(Clone, Debug)]
pub struct RealSvd {
    /// Left singular vectors (columns), `r×k`.
    pub u: DMatrix<f64>,
    /// Singular values, non-increasing.
    pub s: Vec<f64>,
    /// Right singular vectors (columns), `c×k`.
    pub v: DMatrix<f64>,
}

impl RealSvd {
    /// Minimum-norm least-squares solution of `M·X = rhs`, singular values at or below
    /// `cutoff` treated as zero.
    pub fn solve(&self, rhs: &DMatrix<f64>, cutoff: f64) -> DMatrix<f64> {
        let mut utb = self.u.transpose() * rhs;
        for (i, &si) in self.s.iter().enumerate() {
            let inv = if si > cutoff { 1.0 / si } else { 0.0 };
            utb.row_mut(i).scale_mut(inv);
        }
        &self.v * utb
    }
}

fn svd_failed(rows: usize, cols: usize) -> crate::core::error::CoreError {
    numerical(
        "singular value decomposition (faer)",
        format!("did not converge on a {rows}×{cols} matrix"),
    )
}

/// Thin SVD of a real matrix by faer (see the [module docs](self) for why not nalgebra's).
pub fn svd_real(m: &DMatrix<f64>) -> CoreResult<RealSvd> {
    let (r, c) = m.shape();
    let k = r.min(c);
    if k == 0 {
        return Ok(RealSvd {
            u: DMatrix::zeros(r, 0),
            s: Vec::new(),
            v: DMatrix::zeros(c, 0),
        });
    }
    if !m.iter().all(|v| v.is_finite()) {
        return Err(non_finite());
    }
    let svd = faer::MatRef::from_column_major_slice(m.as_slice(), r, c)
        .thin_svd()
        .map_err(|_| svd_failed(r, c))?;
    let (fu, fs, fv) = (svd.U(), svd.S().column_vector(), svd.V());
    Ok(RealSvd {
        u: DMatrix::from_fn(r, k, |i, j| fu[(i, j)]),
        s: (0..k).map(|i| fs[i]).collect(),
        v: DMatrix::from_fn(c, k, |i, j| fv[(i, j)]),
    })
}

fn non_finite() -> crate::core::error::CoreError {
    numerical(
        "singular value decomposition (faer)",
        "the matrix has a NaN or infinite entry",
    )
}

/// The empty-matrix and non-finite checks around one of faer's SVDs.
fn checked<E>(
    (r, c): (usize, usize),
    finite: bool,
    svd: impl FnOnce() -> Result<Vec<f64>, E>,
) -> CoreResult<Vec<f64>> {
    if r.min(c) == 0 {
        return Ok(Vec::new());
    }
    if !finite {
        return Err(non_finite());
    }
    svd().map_err(|_| svd_failed(r, c))
}

/// Singular values of a real matrix, non-increasing (faer).
pub fn singular_values_real(m: &DMatrix<f64>) -> CoreResult<Vec<f64>> {
    let (r, c) = m.shape();
    checked((r, c), m.iter().all(|v| v.is_finite()), || {
        faer::MatRef::from_column_major_slice(m.as_slice(), r, c).singular_values()
    })
}

/// Singular values of a complex matrix, non-increasing (faer).
pub fn singular_values_complex(m: &CMatrix) -> CoreResult<Vec<f64>> {
    let (r, c) = m.shape();
    let finite = m.iter().all(|v| v.re.is_finite() && v.im.is_finite());
    checked((r, c), finite, || {
        faer::MatRef::from_column_major_slice(m.as_slice(), r, c).singular_values()
    })
}

/// Frobenius norm helper that also works on empty matrices.
pub fn fro(m: &DMatrix<f64>) -> f64 {
    m.iter().map(|v| v * v).sum::<f64>().sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// [`ComplexLu`] (inverse, solve; faer's from 32 states) and the real-GEMM product agree
    /// with nalgebra's complex arithmetic (a deterministic 37×37 complex matrix, non-symmetric,
    /// and rectangular factors); a singular matrix gives `None`.
    #[test]
    fn complex_inverse_and_mixed_products_match_nalgebra() {
        let n = 37;
        let f = |i: usize, j: usize, s: f64| ((i * 31 + j * 17) as f64 * s).sin();
        let m = CMatrix::from_fn(n, n, |i, j| {
            C64::new(
                f(i, j, 0.37) + if i == j { 3.0 } else { 0.0 },
                f(j, i, 0.91),
            )
        });
        let inv = complex_inverse(&m).expect("regular");
        let eye = &m * &inv;
        let err = (eye - CMatrix::identity(n, n)).norm();
        assert!(err < 1e-12, "‖M·M⁻¹ − I‖ = {err}");
        let reference = m.clone().lu().try_inverse().expect("nalgebra");
        assert!((&inv - &reference).norm() < 1e-12 * reference.norm());
        let a = DMatrix::from_fn(5, n, |i, j| f(i, j, 1.3));
        let b = DMatrix::from_fn(n, 3, |i, j| f(i, j, 0.7));
        let rc = real_times_complex(&a, &m) - to_complex(&a) * &m;
        let lu = ComplexLu::new(&m).expect("regular");
        let cr = lu.solve_real(&b).expect("finite")
            - m.clone().lu().solve(&to_complex(&b)).expect("nalgebra");
        assert!(rc.norm() < 1e-13 * m.norm() * a.norm(), "{}", rc.norm());
        assert!(cr.norm() < 1e-12 * inv.norm() * b.norm(), "{}", cr.norm());
        let mut singular = m.clone();
        let row = singular.row(3).into_owned();
        singular.set_row(7, &row);
        let s = complex_inverse(&singular);
        assert!(
            s.is_none_or(|s| s.norm() > 1e12),
            "a singular matrix inverted"
        );
        assert!(complex_inverse(&CMatrix::zeros(4, 4)).is_none());
    }

    #[test]
    fn eig_of_companion_like_matrix() {
        // (s+1)(s^2+2s+5): eigenvalues -1, -1±2j
        let a = DMatrix::from_row_slice(3, 3, &[0.0, 1.0, 0.0, 0.0, 0.0, 1.0, -5.0, -7.0, -3.0]);
        let e = eig(&a).unwrap();
        assert!((e[0] - C64::new(-1.0, 0.0)).norm() < 1e-12);
        assert!((e[1] - C64::new(-1.0, 2.0)).norm() < 1e-12);
        assert!((e[2] - C64::new(-1.0, -2.0)).norm() < 1e-12);
    }

    #[test]
    fn svd2_matches_general_svd() {
        let m = CMatrix::from_row_slice(
            2,
            2,
            &[
                C64::new(1.0, 2.0),
                C64::new(-0.5, 0.1),
                C64::new(3.0, -1.0),
                C64::new(0.2, 0.7),
            ],
        );
        let (smax, smin) = svd2(m[(0, 0)], m[(0, 1)], m[(1, 0)], m[(1, 1)]);
        let sv = singular_values_complex(&m).unwrap();
        let (gmax, gmin) = (sv[0], sv[1]);
        assert!((smax - gmax).abs() < 1e-12 * gmax);
        assert!((smin - gmin).abs() < 1e-12 * gmax);
        // No overflow or underflow of the squares at extreme scales.
        for scale in [1e-200, 1e200] {
            let big = m.map(|z| z * scale);
            let s = sigma_max_2x2([big[(0, 0)], big[(0, 1)], big[(1, 0)], big[(1, 1)]]);
            assert!((s / scale - gmax).abs() < 1e-12 * gmax, "{scale}: {s}");
        }
    }

    /// `U·diag(s)·Vᵀ` with orthogonal `U`, `V` (QR of fixed pseudo-random matrices) and
    /// singular values spread over ten decades: each must come back to a relative accuracy
    /// of `ε·s₁/sᵢ` (the SVD's backward error), and `solve` must give the least-squares
    /// solution.
    #[test]
    fn svd_recovers_singular_values_over_ten_decades() {
        let (r, c) = (12, 6);
        let mut seed = 0x2545_f491_4f6c_dd1d_u64;
        let mut rnd = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let u = DMatrix::from_fn(r, r, |_, _| rnd()).qr().q();
        let v = DMatrix::from_fn(c, c, |_, _| rnd()).qr().q();
        let s_true = [1.0, 0.3, 1e-2, 1e-4, 1e-7, 1e-10];
        let mut sig = DMatrix::zeros(r, c);
        for (i, &s) in s_true.iter().enumerate() {
            sig[(i, i)] = s;
        }
        let m = &u * sig * v.transpose();
        let svd = svd_real(&m).unwrap();
        let sv = singular_values_real(&m).unwrap();
        for (i, &s) in s_true.iter().enumerate() {
            let tol = 50.0 * f64::EPSILON / s;
            assert!((svd.s[i] - s).abs() <= tol * s, "σ{i} {} vs {s}", svd.s[i]);
            assert!((sv[i] - s).abs() <= tol * s, "σ{i} {} vs {s}", sv[i]);
        }
        let rebuilt = &svd.u
            * DMatrix::from_diagonal(&nalgebra::DVector::from_vec(svd.s.clone()))
            * svd.v.transpose();
        assert!((rebuilt - &m).norm() < 1e-14);
        // Least squares (on a well-conditioned M): the residual is orthogonal to M's range.
        let mut sig2 = DMatrix::zeros(r, c);
        for i in 0..c {
            sig2[(i, i)] = 1.0 / (1.0 + i as f64);
        }
        let m2 = &u * sig2 * v.transpose();
        let rhs = DMatrix::from_fn(r, 2, |_, _| rnd());
        let x = svd_real(&m2).unwrap().solve(&rhs, 0.0);
        let normal = m2.transpose() * (&m2 * &x - &rhs);
        assert!(
            normal.norm() < 1e-12,
            "normal equations {:e}",
            normal.norm()
        );
        let cm = m.map(|x| C64::new(x, 0.0));
        let svc = singular_values_complex(&cm).unwrap();
        for (i, &s) in s_true.iter().enumerate() {
            assert!((svc[i] - s).abs() <= 50.0 * f64::EPSILON, "complex σ{i}");
        }
        assert!(svd_real(&DMatrix::from_element(2, 2, f64::NAN)).is_err());
        assert!(singular_values_real(&DMatrix::zeros(0, 3))
            .unwrap()
            .is_empty());
    }
}
