//! Real Schur decomposition `A = Q·T·Qᵀ` (`Q` orthogonal, `T` upper quasi-triangular with
//! 1×1 and 2×2 diagonal blocks), the factorisation behind the Bartels–Stewart Lyapunov solver
//! ([`super::lyapunov`]) and the small-matrix eigenvalue path of [`super::eigen`].
//!
//! Algorithm: nalgebra's `Schur` (Householder reduction to Hessenberg form, then the Francis
//! implicit double-shift QR iteration accumulating `Q`; Golub & Van Loan, *Matrix
//! Computations*, 4th ed., Alg. 7.5.2). faer 0.24 has a faster multishift QR for large
//! matrices but does not expose its Schur factors, only eigenvalues and eigenvectors, so the
//! factors come from nalgebra.
//!
//! The Francis iteration without exceptional shifts can cycle (e.g. on matrices whose spectrum
//! is symmetric about the origin). When it does not converge, the decomposition is retried once
//! on `P·A·P` with a fixed Householder reflector `P` (an exact orthogonal similarity that
//! changes the Hessenberg form the iteration starts from) and `Q` is mapped back.

use nalgebra::{DMatrix, DVector};

use crate::core::error::{numerical, CoreResult};

/// QR sweeps allowed: `MAX_SWEEPS_FACTOR·max(10, n)` (LAPACK `dhseqr`'s limit).
pub(crate) const MAX_SWEEPS_FACTOR: usize = 30;

/// The real Schur decomposition `A = Q·T·Qᵀ`.
#[derive(Clone, Debug)]
pub struct RealSchur {
    q: DMatrix<f64>,
    t: DMatrix<f64>,
}

impl RealSchur {
    /// Decomposes a finite square matrix; an error when the QR iteration does not converge
    /// (also after the retry described in the [module docs](self)).
    pub fn new(a: &DMatrix<f64>) -> CoreResult<Self> {
        let n = a.nrows();
        if n != a.ncols() {
            return Err(numerical(
                "real Schur decomposition",
                format!("matrix is {}×{}, not square", a.nrows(), a.ncols()),
            ));
        }
        if a.iter().any(|v| !v.is_finite()) {
            return Err(numerical(
                "real Schur decomposition",
                "matrix has non-finite entries",
            ));
        }
        let limit = MAX_SWEEPS_FACTOR * n.max(10);
        if let Some(s) = nalgebra::Schur::try_new(a.clone(), f64::EPSILON, limit) {
            let (q, t) = s.unpack();
            return Ok(RealSchur { q, t });
        }
        // Retry on P·A·P with P = I − 2vvᵀ/vᵀv (P = Pᵀ = P⁻¹): A = P·(Q'T Q'ᵀ)·P.
        let v = DVector::from_fn(n, |i, _| 1.0 + 0.5 * (i as f64 + 1.0).sqrt());
        let p = DMatrix::identity(n, n) - &v * v.transpose() * (2.0 / v.norm_squared());
        let rotated = &p * a * &p;
        let s = nalgebra::Schur::try_new(rotated, f64::EPSILON, limit).ok_or_else(|| {
            numerical(
                "real Schur decomposition (Francis QR)",
                format!("no convergence for a {n}×{n} matrix"),
            )
        })?;
        let (q, t) = s.unpack();
        Ok(RealSchur { q: p * q, t })
    }

    /// The orthogonal factor `Q`.
    pub fn q(&self) -> &DMatrix<f64> {
        &self.q
    }

    /// The upper quasi-triangular factor `T`.
    pub fn t(&self) -> &DMatrix<f64> {
        &self.t
    }

    /// Splits into `(Q, T)`.
    pub fn unpack(self) -> (DMatrix<f64>, DMatrix<f64>) {
        (self.q, self.t)
    }

    /// Start index and size (1 or 2) of each diagonal block of `T`.
    pub fn blocks(&self) -> Vec<(usize, usize)> {
        diagonal_blocks(&self.t)
    }
}

/// Start index and size (1 or 2) of each diagonal block of an upper quasi-triangular `t`
/// (a block of 2 where the subdiagonal entry is non-zero).
pub fn diagonal_blocks(t: &DMatrix<f64>) -> Vec<(usize, usize)> {
    let n = t.nrows();
    let mut out = Vec::with_capacity(n);
    let mut i = 0;
    while i < n {
        if i + 1 < n && t[(i + 1, i)] != 0.0 {
            out.push((i, 2));
            i += 2;
        } else {
            out.push((i, 1));
            i += 1;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    #[allow(clippy::approx_constant)] // −0.318 is plant data, not 1/π
    fn reconstructs_and_is_quasi_triangular() {
        let a = DMatrix::from_row_slice(
            4,
            4,
            &[
                -0.517, 3.85, 0.150, 4.24, -9.39, -0.318, -0.523, -4.67, 0.0438, 0.0164, -0.0128,
                -2.06, -0.0591, -0.0165, 0.764, -0.986,
            ],
        );
        let s = RealSchur::new(&a).unwrap();
        let (q, t) = (s.q(), s.t());
        assert!((q * t * q.transpose() - &a).norm() < 1e-13 * a.norm());
        assert!((q.transpose() * q - DMatrix::identity(4, 4)).norm() < 1e-14);
        let blocks = s.blocks();
        for &(i, _) in &blocks {
            for j in 0..i {
                for r in i..4 {
                    assert_eq!(t[(r, j)], 0.0, "T[{r},{j}] below the blocks");
                }
            }
        }
        assert_eq!(blocks.iter().map(|b| b.1).sum::<usize>(), 4);
    }
}
