//! Transmission (invariant) zeros of square systems from the Rosenbrock pencil: staircase
//! reduction to a regular pencil holding only the finite zeros, then QZ.
//!
//! The zeros of `(A, B, C, D)` are the finite `s` where the Rosenbrock system matrix
//! `[sI − A, −B; C, D]` loses rank. The method is that of Emami-Naeini & Van Dooren
//! ("Computation of zeros of linear multivariable systems", *Automatica* 18, 1982; SLICOT
//! `AB08ND`/`AB08NX`, MATLAB `tzero`), with SVD-based rank decisions:
//!
//! 1. compress the rows of `D` (`UᵀD = [D₁; 0]`, rank σ). If σ = p stop;
//! 2. the outputs `C₂x` (rows of `UᵀC` beyond σ) have no feedthrough. Compress `C₂` by an
//!    orthogonal state change `W` (`C₂W = [0, C_ρ]`, `C_ρ` of full column rank ρ). In the pencil
//!    the ρ rows `[0, C_ρ, 0]` eliminate the columns of `x₂` (row operations that are
//!    invertible at every `s`), leaving the smaller pencil of
//!    `(A, B, C, D) ← (A₁₁, B₁, [C₁₁; A₂₁], [D₁; B₂])` with the same finite zeros;
//! 3. repeat. Each pass removes ρ ≥ 1 states (the infinite zero structure: relative degrees,
//!    a singular or rank-deficient `CB`), so it ends with `D` square and invertible for a
//!    system of full normal rank;
//! 4. `AB08ND`'s last step: compress the columns of `[C D]` by an orthogonal `V`
//!    (`[C D]·V = [0, D_f]`); the first n columns give the regular pencil
//!    `(A·V₁ + B·V₂) − s·V₁` of order n whose generalized eigenvalues (QZ, faer's `gevd_real`:
//!    Moler & Stewart, *SIAM J. Numer. Anal.* 10, 1973) are exactly the finite zeros. `D` is
//!    never inverted. The QZ values are accepted when they are n finite numbers summing to
//!    `trace(V₁⁻¹·E)`; otherwise (faer's QZ has been seen to return non-finite values on
//!    pencils of order ≈ 100) the zeros are the eigenvalues of `V₁⁻¹·E` ([`super::eigen`]).
//!
//! It does not need `CB` to be invertible, accepts `D ≠ 0`, and a non-minimal system keeps its
//! decoupling zeros (uncontrollable or unobservable modes are invariant zeros). It never forms
//! a determinant. Inputs and outputs are scaled to unit norm and the states balanced by a
//! diagonal similarity first (zeros are invariant under both), so rank decisions are made at a
//! uniform relative tolerance [`RANK_TOL`]. A system
//! whose `det G(s)` vanishes identically (not of full normal rank) is an error, since every `s`
//! would then be a zero.

use nalgebra::DMatrix;

use super::linalg::{
    clean_conjugates, eig, fro, singular_values_complex, sort_roots, svd_real, C64,
};
use crate::core::error::{numerical, CoreError, CoreResult};

/// Relative tolerance of the rank decisions: singular values below
/// `RANK_TOL·(n + m + p)·‖system‖_F` (after the scaling and balancing) are treated as zero
/// (SLICOT `AB08ND`'s default is `(n + p)(n + m)·ε`).
pub const RANK_TOL: f64 = 1e3 * f64::EPSILON;

/// Orthogonal `Q` (r×r) whose first `k` columns span the numerical range of `m` (r×c), and `k`.
fn range_basis(m: &DMatrix<f64>, tol: f64) -> (DMatrix<f64>, usize) {
    let r = m.nrows();
    if r == 0 || m.ncols() == 0 {
        return (DMatrix::identity(r, r), 0);
    }
    let Ok(svd) = svd_real(m) else {
        return (DMatrix::identity(r, r), 0);
    };
    // Singular values are non-increasing: the first k columns of U span the range.
    let k = svd.s.iter().filter(|&&s| s > tol).count();
    if k == 0 {
        return (DMatrix::identity(r, r), 0);
    }
    let uk = svd.u.columns(0, k).into_owned();
    // Complete to a full orthogonal basis with the Householder QR of U_k.
    let qr = uk.qr();
    let mut q = DMatrix::<f64>::identity(r, r);
    qr.q_tr_mul(&mut q); // q = Qᵀ
    (q.transpose(), k)
}

/// Transmission zeros of the square system `(A, B, C, D)` (p = m), sorted by magnitude.
pub fn transmission_zeros(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    c: &DMatrix<f64>,
    d: &DMatrix<f64>,
) -> CoreResult<Vec<C64>> {
    let (p, m) = (c.nrows(), b.ncols());
    if p != m {
        return Err(CoreError::Dimension {
            what: "transmission zeros (square systems only)".into(),
            expected: format!("as many outputs as inputs ({m})"),
            got: format!("{p} outputs"),
        });
    }
    if p == 0 {
        return Ok(Vec::new());
    }
    // Scale inputs and outputs to unit norm (zeros are invariant).
    let mut b = b.clone();
    let mut c = c.clone();
    let mut d = d.clone();
    for j in 0..m {
        let s = (b.column(j).norm_squared() + d.column(j).norm_squared()).sqrt();
        if s > 0.0 {
            b.column_mut(j).scale_mut(1.0 / s);
            d.column_mut(j).scale_mut(1.0 / s);
        }
    }
    for i in 0..p {
        let s = (c.row(i).norm_squared() + d.row(i).norm_squared()).sqrt();
        if s > 0.0 {
            c.row_mut(i).scale_mut(1.0 / s);
            d.row_mut(i).scale_mut(1.0 / s);
        }
    }
    // Balance the states (a diagonal similarity of powers of two: A ← T⁻¹AT, B ← T⁻¹B,
    // C ← CT), after an exact power-of-two scaling of A that keeps the balancing finite.
    let mut a = a.clone();
    let amax = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if amax > 0.0 && a.nrows() > 1 {
        let s = 2f64.powi(-(amax.log2().floor() as i32));
        let mut ab = &a * s;
        let t = nalgebra::linalg::balancing::balance_parlett_reinsch(&mut ab);
        a = ab / s;
        for i in 0..a.nrows() {
            b.row_mut(i).unscale_mut(t[i]);
            c.column_mut(i).scale_mut(t[i]);
        }
    }
    let scale = (fro(&a).powi(2) + fro(&b).powi(2) + fro(&c).powi(2) + fro(&d).powi(2)).sqrt();
    let dims = (a.nrows() + b.ncols() + c.nrows()) as f64;
    let tol = RANK_TOL * dims * scale.max(f64::MIN_POSITIVE);
    loop {
        let n = a.nrows();
        let p = c.nrows();
        let (ud, sigma) = range_basis(&d, tol);
        if sigma == p {
            break;
        }
        if n == 0 {
            return Err(numerical(
                "transmission zeros (structure reduction)",
                "the system is not of full normal rank (det G(s) ≡ 0): every s is a zero",
            ));
        }
        let dt = ud.transpose() * &d;
        let ct = ud.transpose() * &c;
        let d1 = dt.rows(0, sigma).into_owned();
        let c1 = ct.rows(0, sigma).into_owned();
        let c2 = ct.rows(sigma, p - sigma).into_owned();
        let (qc, rho) = range_basis(&c2.transpose(), tol);
        if rho == 0 {
            return Err(numerical(
                "transmission zeros (structure reduction)",
                "the system is not of full normal rank (an output combination is identically \
                 zero): every s is a zero",
            ));
        }
        let nr = n - rho;
        // W = [kernel of C₂ | range of C₂ᵀ]
        let mut w = DMatrix::zeros(n, n);
        w.view_mut((0, 0), (n, nr))
            .copy_from(&qc.view((0, rho), (n, nr)));
        w.view_mut((0, nr), (n, rho))
            .copy_from(&qc.view((0, 0), (n, rho)));
        let at = w.transpose() * &a * &w;
        let bt = w.transpose() * &b;
        let c1t = &c1 * &w;
        let a11 = at.view((0, 0), (nr, nr)).into_owned();
        let a21 = at.view((nr, 0), (rho, nr)).into_owned();
        let b1 = bt.rows(0, nr).into_owned();
        let b2 = bt.rows(nr, rho).into_owned();
        let c11 = c1t.columns(0, nr).into_owned();
        let mut cn = DMatrix::zeros(sigma + rho, nr);
        cn.view_mut((0, 0), (sigma, nr)).copy_from(&c11);
        cn.view_mut((sigma, 0), (rho, nr)).copy_from(&a21);
        let mut dn = DMatrix::zeros(sigma + rho, m);
        dn.view_mut((0, 0), (sigma, m)).copy_from(&d1);
        dn.view_mut((sigma, 0), (rho, m)).copy_from(&b2);
        a = a11;
        b = b1;
        c = cn;
        d = dn;
    }
    let n = a.nrows();
    if n == 0 {
        return Ok(Vec::new());
    }
    if d.nrows() != d.ncols() {
        return Err(numerical(
            "transmission zeros (structure reduction)",
            "the system is not of full normal rank",
        ));
    }
    regular_pencil_eigenvalues(&a, &b, &c, &d)
}

/// The finite zeros of `[A − λI, B; C, D]` with `D` square and invertible: compress the
/// columns of `[C D]` by an orthogonal `V` (`[C D]·V = [0, D_f]`, from the QR factorisation
/// of `[C D]ᵀ`), which leaves the regular pencil `(A·V₁ + B·V₂) − λ·V₁` of order n (`V₁`, `V₂`
/// the blocks of the first n columns of `V`), and take its generalized eigenvalues by QZ
/// (faer's `gevd_real`). No inverse of `D` is formed.
fn regular_pencil_eigenvalues(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    c: &DMatrix<f64>,
    d: &DMatrix<f64>,
) -> CoreResult<Vec<C64>> {
    let (n, m) = (a.nrows(), b.ncols());
    let mut cd = DMatrix::zeros(m, n + m);
    cd.view_mut((0, 0), (m, n)).copy_from(c);
    cd.view_mut((0, n), (m, m)).copy_from(d);
    // Full orthogonal Q of [C D]ᵀ = Q·[R; 0]: its last n columns span the null space of [C D].
    let qr = cd.transpose().qr();
    let mut qt = DMatrix::<f64>::identity(n + m, n + m);
    qr.q_tr_mul(&mut qt);
    let v_null = qt.rows(m, n).transpose(); // (n+m)×n
    let v1 = v_null.rows(0, n).into_owned();
    let v2 = v_null.rows(n, m).into_owned();
    let e = a * &v1 + b * &v2;
    // Independent reading of the same pencil: V₁⁻¹·E (V₁ is invertible when D is).
    let m_std = v1.clone().lu().solve(&e).ok_or_else(|| {
        numerical(
            "transmission zeros (reduced pencil)",
            "the reduced feedthrough is singular",
        )
    })?;
    if let Some(z) = qz_eigenvalues(e, v1).filter(|z| {
        // Accept the QZ values when they are n finite values whose sum is trace(V₁⁻¹E).
        let sum: C64 = z.iter().sum();
        let tol = 1e-8 * n as f64 * m_std.norm().max(1.0);
        z.len() == n && (sum.re - m_std.trace()).abs() <= tol && sum.im.abs() <= tol
    }) {
        let mut zeros = z;
        clean_conjugates(&mut zeros);
        sort_roots(&mut zeros);
        return Ok(zeros);
    }
    eig(&m_std)
}

/// Finite generalized eigenvalues of `e − λf` by faer's QZ (`gevd_real`), `None` when it fails.
fn qz_eigenvalues(mut e: DMatrix<f64>, mut f: DMatrix<f64>) -> Option<Vec<C64>> {
    use faer::dyn_stack::{MemBuffer, MemStack};
    use faer::linalg::evd::ComputeEigenvectors;
    use faer::linalg::gevd::{gevd_real, gevd_scratch};
    let n = e.nrows();
    let par = faer::Par::Seq;
    let mut re = faer::diag::Diag::<f64>::zeros(n);
    let mut im = faer::diag::Diag::<f64>::zeros(n);
    let mut beta = faer::diag::Diag::<f64>::zeros(n);
    let mut mem = MemBuffer::new(gevd_scratch::<f64>(
        n,
        ComputeEigenvectors::No,
        ComputeEigenvectors::No,
        par,
        Default::default(),
    ));
    let em = faer::MatMut::from_column_major_slice_mut(e.as_mut_slice(), n, n);
    let fm = faer::MatMut::from_column_major_slice_mut(f.as_mut_slice(), n, n);
    gevd_real(
        em,
        fm,
        re.as_mut(),
        im.as_mut(),
        beta.as_mut(),
        None,
        None,
        par,
        MemStack::new(&mut mem),
        Default::default(),
    )
    .ok()?;
    let (re, im, beta) = (re.column_vector(), im.column_vector(), beta.column_vector());
    // faer stores a complex pair as entry k (α_r + jα_i, β); as in faer's own
    // `GeneralizedEigen`, the second value of the pair is the conjugate of the first (entry
    // k + 1 is not used).
    let mut zeros = Vec::with_capacity(n);
    let mut k = 0;
    while k < n {
        let z = C64::new(re[k], im[k]) / beta[k];
        let pair = im[k] != 0.0 && k + 1 < n;
        if !(z.re.is_finite() && z.im.is_finite()) {
            return None;
        }
        zeros.push(z);
        if pair {
            zeros.push(z.conj());
        }
        k += if pair { 2 } else { 1 };
    }
    Some(zeros)
}

/// Smallest singular value of the Rosenbrock matrix `[zI − A, −B; C, D]` at `z`, relative to
/// its largest: ≈ 0 exactly when `z` is a transmission zero (used to verify zeros); `NaN`
/// when the SVD fails (a zero is then not confirmed).
pub fn rosenbrock_rank_drop(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    c: &DMatrix<f64>,
    d: &DMatrix<f64>,
    z: C64,
) -> f64 {
    let (n, m, p) = (a.nrows(), b.ncols(), c.nrows());
    let mut r = DMatrix::<C64>::zeros(n + p, n + m);
    for i in 0..n {
        for j in 0..n {
            r[(i, j)] = C64::new(-a[(i, j)], 0.0);
        }
        r[(i, i)] += z;
        for j in 0..m {
            r[(i, n + j)] = C64::new(-b[(i, j)], 0.0);
        }
    }
    for i in 0..p {
        for j in 0..n {
            r[(n + i, j)] = C64::new(c[(i, j)], 0.0);
        }
        for j in 0..m {
            r[(n + i, n + j)] = C64::new(d[(i, j)], 0.0);
        }
    }
    let Ok(sv) = singular_values_complex(&r) else {
        return f64::NAN;
    };
    let (mx, mn) = sv
        .iter()
        .fold((0.0f64, f64::INFINITY), |(a, b), &v| (a.max(v), b.min(v)));
    if mx == 0.0 {
        0.0
    } else {
        mn / mx
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn siso_relative_degree_two() {
        // G = (s+3)/((s+1)(s+2)(s+4)) in controllable canonical form: CB = 0.
        // den = s³ + 7s² + 14s + 8
        let a = DMatrix::from_row_slice(3, 3, &[0., 1., 0., 0., 0., 1., -8., -14., -7.]);
        let b = DMatrix::from_row_slice(3, 1, &[0., 0., 1.]);
        let c = DMatrix::from_row_slice(1, 3, &[3., 1., 0.]);
        let d = DMatrix::zeros(1, 1);
        let z = transmission_zeros(&a, &b, &c, &d).unwrap();
        assert_eq!(z.len(), 1);
        assert!((z[0] - C64::new(-3.0, 0.0)).norm() < 1e-12, "{z:?}");
    }

    #[test]
    fn siso_no_finite_zero() {
        let a = DMatrix::from_row_slice(2, 2, &[0., 1., -2., -3.]);
        let b = DMatrix::from_row_slice(2, 1, &[0., 1.]);
        let c = DMatrix::from_row_slice(1, 2, &[1., 0.]);
        let z = transmission_zeros(&a, &b, &c, &DMatrix::zeros(1, 1)).unwrap();
        assert!(z.is_empty());
    }

    #[test]
    fn zero_transfer_function_is_an_error() {
        let a = DMatrix::from_row_slice(2, 2, &[-1., 0., 0., -2.]);
        let b = DMatrix::from_row_slice(2, 1, &[1., 0.]);
        let c = DMatrix::from_row_slice(1, 2, &[0., 1.]);
        assert!(transmission_zeros(&a, &b, &c, &DMatrix::zeros(1, 1)).is_err());
    }

    #[test]
    fn mimo_singular_cb() {
        // Two decoupled channels: (s+5)/((s+1)(s+2)) [CB=0] and 1/(s+3) [CB≠0]:
        // transmission zeros = {−5}.
        let a = DMatrix::from_row_slice(3, 3, &[0., 1., 0., -2., -3., 0., 0., 0., -3.]);
        let b = DMatrix::from_row_slice(3, 2, &[0., 0., 1., 0., 0., 1.]);
        let c = DMatrix::from_row_slice(2, 3, &[5., 1., 0., 0., 0., 1.]);
        let z = transmission_zeros(&a, &b, &c, &DMatrix::zeros(2, 2)).unwrap();
        assert_eq!(z.len(), 1, "{z:?}");
        assert!((z[0] - C64::new(-5.0, 0.0)).norm() < 1e-10);
        let drop = rosenbrock_rank_drop(&a, &b, &c, &DMatrix::zeros(2, 2), z[0]);
        assert!(drop < 1e-10);
    }
}
