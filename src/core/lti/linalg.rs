//! Small dense linear-algebra helpers on top of nalgebra.
//!
//! * eigenvalues of a real matrix: [`eig`], a thin wrapper of [`super::eigen`] (balancing,
//!   then faer's multishift real Schur QR);
//! * complex linear solves by partial-pivoting LU;
//! * 2×2 complex singular values in closed form (eigenvalues of the 2×2 Hermitian `MᴴM`).
//!
//! Eigenvalues are returned sorted by imaginary part descending within a conjugate pair and
//! by magnitude overall (see [`sort_roots`]), and complex pairs are made exactly conjugate.

use nalgebra::{DMatrix, DVector};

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

/// Converts a real matrix to complex.
pub fn to_complex(a: &DMatrix<f64>) -> CMatrix {
    a.map(|v| C64::new(v, 0.0))
}

/// Singular values (σ_max, σ_min) of a 2×2 complex matrix `[[a, b], [c, d]]`, in closed form:
/// σ² are the eigenvalues of MᴴM, whose trace is ‖M‖_F² and determinant |det M|².
/// σ_min is computed as |det M| / σ_max to avoid cancellation.
pub fn svd2(a: C64, b: C64, c: C64, d: C64) -> (f64, f64) {
    let f2 = a.norm_sqr() + b.norm_sqr() + c.norm_sqr() + d.norm_sqr();
    let det = a * d - b * c;
    // |det| without `hypot` where |det|² is a normal number.
    let det2 = det.norm_sqr();
    let det = if det2.is_normal() && det2 < 1e300 {
        det2.sqrt()
    } else {
        det.norm()
    };
    let disc = (f2 * f2 - 4.0 * det * det).max(0.0).sqrt();
    let smax = (0.5 * (f2 + disc)).sqrt();
    let smin = if smax > 0.0 { det / smax } else { 0.0 };
    (smax, smin)
}

/// Largest singular value of a complex matrix (closed form for 1×1 and 2×2, SVD otherwise).
pub fn sigma_max(m: &CMatrix) -> f64 {
    match (m.nrows(), m.ncols()) {
        (1, 1) => m[(0, 0)].norm(),
        (2, 2) => svd2(m[(0, 0)], m[(0, 1)], m[(1, 0)], m[(1, 1)]).0,
        _ => m
            .clone()
            .singular_values()
            .iter()
            .copied()
            .fold(0.0, f64::max),
    }
}

/// Smallest singular value of a real matrix (SVD).
pub fn sigma_min_real(m: &DMatrix<f64>) -> f64 {
    let sv: DVector<f64> = m.clone().singular_values();
    sv.iter().copied().fold(f64::INFINITY, f64::min)
}

/// Frobenius norm helper that also works on empty matrices.
pub fn fro(m: &DMatrix<f64>) -> f64 {
    m.iter().map(|v| v * v).sum::<f64>().sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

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
        let sv = m.clone().singular_values();
        let (gmax, gmin) = (sv.max(), sv.min());
        assert!((smax - gmax).abs() < 1e-12 * gmax);
        assert!((smin - gmin).abs() < 1e-12 * gmax);
    }
}
