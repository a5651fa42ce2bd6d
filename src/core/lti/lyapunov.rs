//! Continuous Lyapunov equations `FᵀX + XF + S = 0` (S symmetric) by the Bartels–Stewart
//! method (Bartels & Stewart, "Algorithm 432: Solution of the matrix equation AX + XB = C",
//! *Comm. ACM* 15, 1972; Golub & Van Loan, *Matrix Computations*, 4th ed., §7.6.3), the
//! Newton–Kleinman step of [`super::riccati`].
//!
//! 1. real Schur form `F = U·T·Uᵀ` ([`super::schur::RealSchur`]), once per `F`;
//! 2. with `Y = UᵀXU` and `C = UᵀSU` the equation becomes `TᵀY + YT = −C`; `Tᵀ` is lower
//!    quasi-triangular, so `Y` is found block column by block column (blocks of 1 or 2
//!    following the diagonal blocks of `T`): for block column `j` the right-hand side is
//!    `−C_{:,j} − Y_{:,<j}·T_{<j,j}`, then the block rows `i` are solved in order by forward
//!    substitution, each a Sylvester equation `T_iiᵀ Z + Z T_jj = R` of size ≤ 2×2 (a linear
//!    system of order ≤ 4, Gaussian elimination with complete pivoting);
//! 3. `X = U·Y·Uᵀ`, symmetrized.
//!
//! Cost: the Schur form (≈ 25n³ flops) plus ≈ 7n³ for the rest, against O(n⁶) for the
//! Kronecker form. A factorisation is reusable for several right-hand sides (the chord steps of
//! Newton–Kleinman). The solution is unique iff no two eigenvalues of `F` satisfy
//! `λᵢ + λⱼ = 0`; a small Sylvester system whose pivot falls below `n·ε` relative to `‖T‖`
//! reports [`RiccatiError::LyapunovSingular`].

use nalgebra::DMatrix;

use super::riccati::RiccatiError;
use super::schur::RealSchur;

/// A factorised Lyapunov operator `X ↦ FᵀX + XF` (the real Schur form of `F`).
#[derive(Clone, Debug)]
pub struct Lyapunov {
    u: DMatrix<f64>,
    t: DMatrix<f64>,
    blocks: Vec<(usize, usize)>,
    /// Largest |entry| of T (pivot scale).
    tmax: f64,
}

impl Lyapunov {
    /// Factorises the operator for `F` (finite, square).
    pub fn new(f: &DMatrix<f64>) -> Result<Self, RiccatiError> {
        let n = f.nrows();
        if n == 0 || f.ncols() != n {
            return Err(RiccatiError::DimensionMismatch {
                matrix: "F",
                expected: (n.max(1), n.max(1)),
                actual: f.shape(),
            });
        }
        if f.iter().any(|v| !v.is_finite()) {
            return Err(RiccatiError::NonFinite {
                what: "Lyapunov operator",
            });
        }
        let schur = RealSchur::new(f).map_err(|_| RiccatiError::NotConverged {
            method: "real Schur decomposition (Bartels–Stewart Lyapunov solver)",
            iterations: 0,
            residual: f64::NAN,
        })?;
        let blocks = schur.blocks();
        let (u, t) = schur.unpack();
        let tmax = t.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if tmax == 0.0 {
            return Err(RiccatiError::LyapunovSingular { pivot: 0.0 });
        }
        let op = Lyapunov { u, t, blocks, tmax };
        // Singularity check once: λᵢ + λⱼ ≈ 0 shows as a small pivot of a diagonal system.
        let mut worst = f64::INFINITY;
        for &(i, bi) in &op.blocks {
            for &(j, bj) in &op.blocks {
                let p = op.min_pivot(i, bi, j, bj);
                worst = worst.min(p);
            }
        }
        let rel = worst / op.tmax;
        if rel.is_nan() || rel <= n as f64 * f64::EPSILON {
            return Err(RiccatiError::LyapunovSingular { pivot: rel });
        }
        Ok(op)
    }

    /// The order n.
    pub fn n(&self) -> usize {
        self.t.nrows()
    }

    /// Solves `FᵀX + XF + S = 0` for a symmetric `S` (only symmetry of the result is
    /// enforced; the caller checks `S`).
    pub fn solve(&self, s: &DMatrix<f64>) -> DMatrix<f64> {
        let n = self.n();
        let u = &self.u;
        let t = &self.t;
        // C = Uᵀ S U.
        let c = u.transpose() * (s * u);
        let mut y = DMatrix::<f64>::zeros(n, n);
        let mut r = DMatrix::<f64>::zeros(n, 2);
        for &(j, bj) in &self.blocks {
            // R = −C[:, j..j+bj] − Y[:, ..j]·T[..j, j..j+bj].
            for jj in 0..bj {
                for i in 0..n {
                    r[(i, jj)] = -c[(i, j + jj)];
                }
                for k in 0..j {
                    let tk = t[(k, j + jj)];
                    if tk != 0.0 {
                        for i in 0..n {
                            r[(i, jj)] -= y[(i, k)] * tk;
                        }
                    }
                }
            }
            // Forward substitution over block rows: Tᵀ Z + Z T_jj = R.
            for &(i, bi) in &self.blocks {
                // rhs = R[i..i+bi] − T[..i, i..i+bi]ᵀ · Z[..i].
                let mut rhs = [[0.0f64; 2]; 2];
                for (ii, row) in rhs.iter_mut().enumerate().take(bi) {
                    for (jj, v) in row.iter_mut().enumerate().take(bj) {
                        let mut acc = r[(i + ii, jj)];
                        for k in 0..i {
                            acc -= t[(k, i + ii)] * y[(k, j + jj)];
                        }
                        *v = acc;
                    }
                }
                let z = self.small_sylvester(i, bi, j, bj, rhs);
                for (ii, row) in z.iter().enumerate().take(bi) {
                    for (jj, v) in row.iter().enumerate().take(bj) {
                        y[(i + ii, j + jj)] = *v;
                    }
                }
            }
        }
        let mut x = u * (y * u.transpose());
        for j in 0..n {
            for i in 0..j {
                let v = 0.5 * (x[(i, j)] + x[(j, i)]);
                x[(i, j)] = v;
                x[(j, i)] = v;
            }
        }
        x
    }

    /// The Kronecker matrix (order bi·bj ≤ 4) of `Z ↦ T_iiᵀ Z + Z T_jj`, unknowns
    /// `vec(Z)` row-major: index `ii·bj + jj`.
    fn small_matrix(&self, i: usize, bi: usize, j: usize, bj: usize) -> ([[f64; 4]; 4], usize) {
        let t = &self.t;
        let dim = bi * bj;
        let mut m = [[0.0f64; 4]; 4];
        for ii in 0..bi {
            for jj in 0..bj {
                let row = ii * bj + jj;
                // (T_iiᵀ Z)[ii, jj] = Σ_k T[i+k, i+ii] Z[k, jj]
                for k in 0..bi {
                    m[row][k * bj + jj] += t[(i + k, i + ii)];
                }
                // (Z T_jj)[ii, jj] = Σ_k Z[ii, k] T[j+k, j+jj]
                for k in 0..bj {
                    m[row][ii * bj + k] += t[(j + k, j + jj)];
                }
            }
        }
        (m, dim)
    }

    /// Smallest pivot of the complete-pivoting elimination of a small system.
    fn min_pivot(&self, i: usize, bi: usize, j: usize, bj: usize) -> f64 {
        let (mut m, dim) = self.small_matrix(i, bi, j, bj);
        let mut rhs = [0.0f64; 4];
        eliminate(&mut m, &mut rhs, dim).1
    }

    fn small_sylvester(
        &self,
        i: usize,
        bi: usize,
        j: usize,
        bj: usize,
        rhs: [[f64; 2]; 2],
    ) -> [[f64; 2]; 2] {
        if bi == 1 && bj == 1 {
            let d = self.t[(i, i)] + self.t[(j, j)];
            return [[rhs[0][0] / d, 0.0], [0.0; 2]];
        }
        let (mut m, dim) = self.small_matrix(i, bi, j, bj);
        let mut b = [0.0f64; 4];
        for ii in 0..bi {
            for jj in 0..bj {
                b[ii * bj + jj] = rhs[ii][jj];
            }
        }
        let (x, _) = eliminate(&mut m, &mut b, dim);
        let mut z = [[0.0f64; 2]; 2];
        for ii in 0..bi {
            for jj in 0..bj {
                z[ii][jj] = x[ii * bj + jj];
            }
        }
        z
    }
}

/// Gaussian elimination with complete pivoting on a `dim ≤ 4` system; returns the solution and
/// the smallest |pivot|.
fn eliminate(m: &mut [[f64; 4]; 4], b: &mut [f64; 4], dim: usize) -> ([f64; 4], f64) {
    let mut colperm = [0usize, 1, 2, 3];
    let mut min_piv = f64::INFINITY;
    for k in 0..dim {
        let (mut pr, mut pc, mut best) = (k, k, -1.0f64);
        for (r, row) in m.iter().enumerate().take(dim).skip(k) {
            for (c, v) in row.iter().enumerate().take(dim).skip(k) {
                if v.abs() > best {
                    best = v.abs();
                    pr = r;
                    pc = c;
                }
            }
        }
        m.swap(k, pr);
        b.swap(k, pr);
        if pc != k {
            for row in m.iter_mut().take(dim) {
                row.swap(k, pc);
            }
            colperm.swap(k, pc);
        }
        let piv = m[k][k];
        min_piv = min_piv.min(piv.abs());
        if piv == 0.0 {
            continue;
        }
        let (top, bottom) = m.split_at_mut(k + 1);
        let rowk = &top[k];
        for (r, row) in bottom.iter_mut().enumerate().take(dim - k - 1) {
            let l = row[k] / piv;
            if l != 0.0 {
                for (x, &y) in row[k..dim].iter_mut().zip(&rowk[k..dim]) {
                    *x -= l * y;
                }
                b[k + 1 + r] -= l * b[k];
            }
        }
    }
    let mut y = [0.0f64; 4];
    for k in (0..dim).rev() {
        let mut acc = b[k];
        for c in k + 1..dim {
            acc -= m[k][c] * y[c];
        }
        y[k] = acc / m[k][k];
    }
    let mut x = [0.0f64; 4];
    for k in 0..dim {
        x[colperm[k]] = y[k];
    }
    (x, min_piv)
}

/// Solves `FᵀX + XF + S = 0` (see the [module docs](self)); `S` is used as given (symmetric).
pub fn solve(f: &DMatrix<f64>, s: &DMatrix<f64>) -> Result<DMatrix<f64>, RiccatiError> {
    let op = Lyapunov::new(f)?;
    let x = op.solve(s);
    if x.iter().any(|v| !v.is_finite()) {
        return Err(RiccatiError::NonFinite {
            what: "Lyapunov solution",
        });
    }
    Ok(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// xorshift64 numbers in [−1, 1).
    fn rng(seed: u64) -> impl FnMut() -> f64 {
        let mut s = seed;
        move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        }
    }

    #[test]
    fn residual_on_random_stable_matrices() {
        for (seed, n) in [(1u64, 1usize), (2, 2), (3, 5), (4, 12), (5, 33)] {
            let mut r = rng(seed);
            let f = DMatrix::from_fn(n, n, |_, _| r()) * (2.0 / (n as f64).sqrt())
                - DMatrix::identity(n, n) * 1.5;
            let l = DMatrix::from_fn(n, n, |_, _| r());
            let s = &l * l.transpose();
            let x = solve(&f, &s).unwrap();
            let res = f.transpose() * &x + &x * &f + &s;
            let rel = res.norm() / (s.norm() + 2.0 * (f.transpose() * &x).norm());
            assert!(rel < 1e-13, "n = {n}: relative residual {rel:e}");
            assert_eq!(x, x.transpose());
        }
    }

    #[test]
    fn singular_operator_is_reported() {
        let f = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, -1.0]);
        assert!(matches!(
            Lyapunov::new(&f),
            Err(RiccatiError::LyapunovSingular { .. })
        ));
        // An undamped oscillator: λ = ±j, λ + λ̄ = 0.
        let f = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1.0, 0.0]);
        assert!(matches!(
            Lyapunov::new(&f),
            Err(RiccatiError::LyapunovSingular { .. })
        ));
    }
}
