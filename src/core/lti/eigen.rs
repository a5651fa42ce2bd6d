//! Eigenvalues and eigenvectors of a real square matrix: the crate's one eigenvalue routine.
//!
//! Algorithm (every eigenvalue in the crate comes from here):
//!
//! 1. the matrix is scaled by a power of two so that its largest entry is in [1, 2) (exact,
//!    so no overflow later), then balanced by a diagonal similarity of powers of two
//!    (Parlett & Reinsch, *Numer. Math.* 13, 1969; nalgebra's `balance_parlett_reinsch`);
//! 2. faer's `evd_real` (faer 0.24, pure Rust): Householder reduction to Hessenberg form,
//!    the small-bulge multishift QR iteration with aggressive early deflation (Braman, Byers &
//!    Mathias, *SIAM J. Matrix Anal. Appl.* 23, 2002; LAPACK `dhseqr`/`dlahqr` with its
//!    exceptional shifts) to the real Schur form `T = ZᵀAZ`, and, when asked for, the
//!    eigenvectors of `T` by back substitution (LAPACK `dtrevc`) mapped back with `Z`;
//!    Eigenvalues alone of a matrix of order ≤ 64 go through nalgebra's Francis double-shift QR
//!    first (Golub & Van Loan, Alg. 7.5.2; faster there), and through faer whenever that does
//!    not converge within 30·max(10, n) sweeps (it has no exceptional shifts and can cycle,
//!    e.g. on the companion matrix of an even polynomial);
//! 3. the result is checked (finite; `Σλ = trace A` to a rounding tolerance; with
//!    eigenvectors, `‖AV − VΛ‖ ≤ tol·‖A‖`), since a QR iteration that ran out of sweeps does
//!    not otherwise report it.
//!
//! [`Eigen::new`] remembers the decompositions of the last [`CACHE_ENTRIES`] matrices of order
//! ≥ [`CACHE_MIN_N`] (at most [`CACHE_BYTES`]) and answers a bit-identical matrix from that memory: the pipeline forms
//! the same closed loop in several places (the state-feedback loop `A − BK_x` is the Bode
//! plot's system, T's state matrix of the state-feedback loop and the second block of the LTR
//! loop's T; `A − BKC` of the classical loop the Bode plot's and T's), each of which used to
//! pay its own O(n³) decomposition. Pure memoization: the answer is the one a recomputation
//! gives, bit for bit (unit test).
//!
//! Complex eigenvalues of a real matrix come as exact conjugate pairs `a + jb, a − jb`
//! (`b > 0` first) with exactly conjugate eigenvector columns. [`eigenvalues`] returns them
//! in the order of [`sort_roots`](super::linalg::sort_roots) after
//! [`clean_conjugates`](super::linalg::clean_conjugates); [`Eigen`] keeps the pairs adjacent
//! and sorts them the same way.

use nalgebra::DMatrix;

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::evd::{evd_real, evd_scratch, ComputeEigenvectors};
use faer::{Mat, MatRef, Par};

use super::linalg::{clean_conjugates, sort_roots, CMatrix, C64};
use crate::core::error::{numerical, CoreError, CoreResult};

/// Smallest order whose decomposition [`Eigen::new`] remembers (below it a decomposition costs
/// less than the comparison is worth bothering with).
pub const CACHE_MIN_N: usize = 24;

/// How many decompositions [`Eigen::new`] remembers at most.
pub const CACHE_ENTRIES: usize = 8;

/// The most memory the remembered decompositions hold (matrix and eigenvectors: 24 bytes per
/// entry, ≈ 0.9 MB at 192 states, 8.6 MB at 600); the oldest go first.
pub const CACHE_BYTES: usize = 32 << 20;

/// The remembered decompositions, most recent last.
static CACHE: std::sync::Mutex<Vec<(DMatrix<f64>, Eigen)>> = std::sync::Mutex::new(Vec::new());

/// Whether two matrices are bit-identical (NaNs included).
fn same_bits(a: &DMatrix<f64>, b: &DMatrix<f64>) -> bool {
    a.shape() == b.shape()
        && a.as_slice()
            .iter()
            .zip(b.as_slice())
            .all(|(x, y)| x.to_bits() == y.to_bits())
}

/// Largest order for which eigenvalues (without vectors) go through nalgebra's Francis QR
/// first: measured faster than faer's code up to n ≈ 96 (`cargo bench --bench kernels`).
const SMALL_N: usize = 64;

/// Accepted eigenvector residual `‖AV − VΛ‖_F ≤ EIGVEC_TOL·n·‖A‖_F` (unit columns).
const EIGVEC_TOL: f64 = 1e-11;

/// Eigen-decomposition `A·V = V·Λ` of a real square matrix.
#[derive(Clone, Debug)]
pub struct Eigen {
    values: Vec<C64>,
    vectors: CMatrix,
}

/// Eigenvalues of a real square matrix (balanced multishift QR, see the [module docs](self)),
/// conjugate pairs exact (imaginary parts below
/// [`IMAG_TOL`](super::linalg::IMAG_TOL) relative zeroed), sorted by
/// [`sort_roots`](super::linalg::sort_roots).
pub fn eigenvalues(a: &DMatrix<f64>) -> CoreResult<Vec<C64>> {
    let mut out = raw(a, false)?.0;
    clean_conjugates(&mut out);
    sort_roots(&mut out);
    Ok(out)
}

impl Eigen {
    /// Eigenvalues and right eigenvectors (unit 2-norm columns; a conjugate pair of values
    /// has conjugate columns), sorted by modulus, then real part, then imaginary part
    /// descending (a conjugate pair adjacent, `Im > 0` first).
    pub fn new(a: &DMatrix<f64>) -> CoreResult<Self> {
        if a.nrows() < CACHE_MIN_N {
            return Self::compute(a);
        }
        if let Ok(cache) = CACHE.lock() {
            if let Some((_, e)) = cache.iter().rev().find(|(m, _)| same_bits(m, a)) {
                return Ok(e.clone());
            }
        }
        let e = Self::compute(a)?;
        let bytes = |m: &DMatrix<f64>| 24 * m.len();
        if bytes(a) <= CACHE_BYTES {
            if let Ok(mut cache) = CACHE.lock() {
                cache.push((a.clone(), e.clone()));
                while cache.len() > CACHE_ENTRIES
                    || cache.iter().map(|(m, _)| bytes(m)).sum::<usize>() > CACHE_BYTES
                {
                    cache.remove(0);
                }
            }
        }
        Ok(e)
    }

    /// [`Eigen::new`] without the memory.
    fn compute(a: &DMatrix<f64>) -> CoreResult<Self> {
        let (values, vectors) = raw(a, true)?;
        let vectors = vectors.unwrap_or_else(|| CMatrix::zeros(0, 0));
        let n = values.len();
        let mut order: Vec<usize> = (0..n).collect();
        {
            let mut keyed: Vec<(C64, usize)> = values.iter().copied().zip(0..).collect();
            sort_keyed(&mut keyed);
            for (slot, (_, k)) in order.iter_mut().zip(keyed) {
                *slot = k;
            }
        }
        let values_sorted: Vec<C64> = order.iter().map(|&k| values[k]).collect();
        let vectors_sorted = CMatrix::from_fn(n, n, |i, j| vectors[(i, order[j])]);
        Ok(Eigen {
            values: values_sorted,
            vectors: vectors_sorted,
        })
    }

    /// The eigenvalues `λ_k` (exact conjugate pairs, adjacent, `Im > 0` first).
    pub fn values(&self) -> &[C64] {
        &self.values
    }

    /// The right eigenvectors as columns of `V` (`A·V = V·Λ`), unit 2-norm.
    pub fn vectors(&self) -> &CMatrix {
        &self.vectors
    }

    /// `V⁻¹` (its rows are the left eigenvectors scaled so that `V⁻¹·V = I`), by
    /// [`super::linalg::ComplexLu`] (for norms and the rows themselves: to apply it, solve with
    /// [`Eigen::factored_vectors`]); an error when `V` is numerically singular (a defective
    /// matrix).
    pub fn inverse_vectors(&self) -> CoreResult<CMatrix> {
        self.factored_vectors()?
            .inverse()
            .ok_or_else(|| self.singular())
    }

    /// The eigenvector matrix factored (LU), to solve `V·X = B` with.
    ///
    /// # Errors
    /// A singular (defective) basis.
    pub fn factored_vectors(&self) -> CoreResult<super::linalg::ComplexLu> {
        super::linalg::ComplexLu::new(&self.vectors).ok_or_else(|| self.singular())
    }

    /// The error of a singular basis.
    fn singular(&self) -> crate::core::error::CoreError {
        let n = self.vectors.nrows();
        numerical(
            "eigenvector basis inverse",
            format!(
                "the {n}×{n} eigenvector matrix is singular or numerically singular \
                 (defective matrix)"
            ),
        )
    }

    /// Splits into `(values, vectors)`.
    pub fn unpack(self) -> (Vec<C64>, CMatrix) {
        (self.values, self.vectors)
    }
}

/// Sorts `(λ, index)` pairs by modulus, then real part, then imaginary part descending, so a
/// conjugate pair stays adjacent (`Im > 0` first) even beside another pair of equal modulus.
fn sort_keyed(keyed: &mut [(C64, usize)]) {
    keyed.sort_by(|(x, _), (y, _)| {
        let (mx, my) = (x.norm(), y.norm());
        let tol = 1e-12 * mx.max(my).max(1e-300);
        if (mx - my).abs() > tol {
            mx.total_cmp(&my)
        } else if (x.re - y.re).abs() > tol {
            x.re.total_cmp(&y.re)
        } else {
            y.im.total_cmp(&x.im)
        }
    });
}

fn check_input(a: &DMatrix<f64>) -> CoreResult<()> {
    if a.nrows() != a.ncols() {
        return Err(CoreError::Dimension {
            what: "eigenvalues".into(),
            expected: "a square matrix".into(),
            got: format!("{}×{}", a.nrows(), a.ncols()),
        });
    }
    if a.iter().any(|v| !v.is_finite()) {
        return Err(numerical("eigenvalues", "matrix has non-finite entries"));
    }
    Ok(())
}

/// Eigenvalues (faer's order: pairs adjacent, `Im > 0` first) and, if `vectors`, the
/// unit-norm right eigenvectors.
fn raw(a: &DMatrix<f64>, vectors: bool) -> CoreResult<(Vec<C64>, Option<CMatrix>)> {
    check_input(a)?;
    let n = a.nrows();
    if n == 0 {
        return Ok((Vec::new(), vectors.then(|| CMatrix::zeros(0, 0))));
    }
    let amax = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if amax == 0.0 {
        let vecs = vectors.then(|| CMatrix::identity(n, n));
        return Ok((vec![C64::new(0.0, 0.0); n], vecs));
    }
    // Power-of-two scaling to max |entry| ∈ [1, 2): exact, and keeps the balancing's squared
    // norms (≤ 4n) finite for any finite input.
    let exp = amax.log2().floor() as i32;
    let scale = 2f64.powi(-exp);
    let mut m = a * scale;
    let d = nalgebra::linalg::balancing::balance_parlett_reinsch(&mut m);
    let inv_scale = 2f64.powi(exp);
    if !vectors && n <= SMALL_N {
        // Small matrices: nalgebra's Francis QR is faster than faer's general code; faer's
        // (with exceptional shifts) takes over when it does not converge.
        let limit = super::schur::MAX_SWEEPS_FACTOR * n.max(10);
        if let Some(schur) = nalgebra::Schur::try_new(m.clone(), f64::EPSILON, limit) {
            let values: Vec<C64> = schur
                .complex_eigenvalues()
                .iter()
                .map(|v| v * inv_scale)
                .collect();
            if check_trace(a, &values) {
                return Ok((values, None));
            }
        }
    }

    let mut re = faer::diag::Diag::<f64>::zeros(n);
    let mut im = faer::diag::Diag::<f64>::zeros(n);
    let mut u = vectors.then(|| Mat::<f64>::zeros(n, n));
    let want = if vectors {
        ComputeEigenvectors::Yes
    } else {
        ComputeEigenvectors::No
    };
    let par = Par::Seq;
    let mut mem = MemBuffer::new(evd_scratch::<f64>(
        n,
        ComputeEigenvectors::No,
        want,
        par,
        Default::default(),
    ));
    let mref = MatRef::from_column_major_slice(m.as_slice(), n, n);
    evd_real(
        mref,
        re.as_mut(),
        im.as_mut(),
        None,
        u.as_mut().map(|u| u.as_mut()),
        par,
        MemStack::new(&mut mem),
        Default::default(),
    )
    .map_err(|_| no_convergence(n))?;

    let re = re.column_vector();
    let im = im.column_vector();
    let mut values: Vec<C64> = (0..n)
        .map(|k| C64::new(re[k] * inv_scale, im[k] * inv_scale))
        .collect();
    if values
        .iter()
        .any(|v| !v.re.is_finite() || !v.im.is_finite())
    {
        return Err(no_convergence(n));
    }
    // A QR iteration out of sweeps leaves unconverged values: the trace check catches it.
    if !check_trace(a, &values) {
        return Err(no_convergence(n));
    }
    // faer gives pairs as (a + jb, a − jb) with b > 0? Make sure (a + jb first).
    let mut k = 0;
    while k + 1 < n {
        if values[k].im != 0.0 && values[k + 1] == values[k].conj() {
            if values[k].im < 0.0 {
                values.swap(k, k + 1);
                if let Some(u) = u.as_mut() {
                    for i in 0..n {
                        u[(i, k + 1)] = -u[(i, k + 1)];
                    }
                }
            }
            k += 2;
        } else {
            k += 1;
        }
    }
    let Some(u) = u else {
        return Ok((values, None));
    };
    // Real storage of faer: a pair (k, k+1) has the vector u_k + j·u_{k+1} for λ_k and its
    // conjugate for λ_{k+1}. Undo the balancing (x = D·x_bal) and normalise.
    let mut v = CMatrix::zeros(n, n);
    let mut k = 0;
    while k < n {
        if values[k].im != 0.0 && k + 1 < n {
            for i in 0..n {
                let z = C64::new(u[(i, k)] * d[i], u[(i, k + 1)] * d[i]);
                v[(i, k)] = z;
                v[(i, k + 1)] = z.conj();
            }
            k += 2;
        } else {
            for i in 0..n {
                v[(i, k)] = C64::new(u[(i, k)] * d[i], 0.0);
            }
            k += 1;
        }
    }
    for j in 0..n {
        let nrm = v.column(j).norm();
        if nrm > 0.0 && nrm.is_finite() {
            v.column_mut(j).unscale_mut(nrm);
        } else {
            return Err(numerical(
                "eigenvectors (real Schur back substitution)",
                format!("eigenvector {j} of a {n}×{n} matrix is zero or not finite"),
            ));
        }
    }
    // Residual check ‖AV − VΛ‖_F ≤ tol·n·‖A‖_F.
    let mut r = super::linalg::real_times_complex(a, &v);
    for j in 0..n {
        let lam = values[j];
        for i in 0..n {
            r[(i, j)] -= v[(i, j)] * lam;
        }
    }
    let res = r.norm();
    let fro = a.norm();
    let accepted = res <= EIGVEC_TOL * n as f64 * fro.max(f64::MIN_POSITIVE);
    if !accepted {
        return Err(numerical(
            "eigenvectors (real Schur back substitution)",
            format!("residual ‖AV − VΛ‖ = {res:.3e} for ‖A‖ = {fro:.3e} ({n}×{n} matrix)"),
        ));
    }
    Ok((values, Some(v)))
}

/// `Σλ = trace A` to a rounding tolerance (a QR iteration out of sweeps fails it).
fn check_trace(a: &DMatrix<f64>, values: &[C64]) -> bool {
    let n = a.nrows();
    let trace: f64 = (0..n).map(|k| a[(k, k)]).sum();
    let sum: C64 = values.iter().sum();
    let tol = 1e-8 * n as f64 * a.norm();
    values.iter().all(|v| v.re.is_finite() && v.im.is_finite())
        && (sum.re - trace).abs() <= tol
        && sum.im.abs() <= tol
}

fn no_convergence(n: usize) -> CoreError {
    numerical(
        "eigenvalues (multishift QR, faer)",
        format!("no convergence for a {n}×{n} matrix"),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn companion_and_vectors() {
        // (s+1)(s²+2s+5): eigenvalues −1, −1 ± 2j.
        let a = DMatrix::from_row_slice(3, 3, &[0.0, 1.0, 0.0, 0.0, 0.0, 1.0, -5.0, -7.0, -3.0]);
        let e = eigenvalues(&a).unwrap();
        assert!((e[0] - C64::new(-1.0, 0.0)).norm() < 1e-12, "{e:?}");
        assert!((e[1] - C64::new(-1.0, 2.0)).norm() < 1e-12, "{e:?}");
        assert!((e[2] - C64::new(-1.0, -2.0)).norm() < 1e-12, "{e:?}");
        let ed = Eigen::new(&a).unwrap();
        let v = ed.vectors();
        let ac = super::super::linalg::to_complex(&a);
        for (j, &lam) in ed.values().iter().enumerate() {
            let r = &ac * v.column(j) - v.column(j) * lam;
            assert!(r.norm() < 1e-12, "{j}: {}", r.norm());
        }
        assert_eq!(ed.values()[1], ed.values()[2].conj());
        for i in 0..3 {
            assert_eq!(v[(i, 1)], v[(i, 2)].conj());
        }
        let w = ed.inverse_vectors().unwrap();
        let id = &w * v;
        assert!((id - CMatrix::identity(3, 3)).norm() < 1e-12);
    }

    /// The remembered decomposition is the computed one, bit for bit; a matrix one bit away
    /// gets its own.
    #[test]
    fn remembered_decompositions_are_the_computed_ones() {
        let n = CACHE_MIN_N + 6;
        let a = DMatrix::from_fn(n, n, |i, j| {
            ((i * 7 + j * 3) % 11) as f64 - 5.0 + (i == j) as u8 as f64 * 0.25
        });
        let fresh = Eigen::compute(&a).unwrap();
        let first = Eigen::new(&a).unwrap();
        let again = Eigen::new(&a).unwrap();
        for e in [&first, &again] {
            assert_eq!(e.values(), fresh.values());
            assert_eq!(e.vectors(), fresh.vectors());
        }
        let mut b = a.clone();
        b[(3, 4)] = f64::from_bits(b[(3, 4)].to_bits() + 1);
        let other = Eigen::new(&b).unwrap();
        let want = Eigen::compute(&b).unwrap();
        assert_eq!(other.values(), want.values());
        assert_eq!(other.vectors(), want.vectors());
        assert!(!same_bits(&a, &b));
    }
}
