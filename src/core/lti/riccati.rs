//! Continuous-time algebraic Riccati equations (CARE) with cross term, LQR and
//! the steady-state Kalman–Bucy filter, in pure `f64` on `nalgebra::DMatrix`.
//!
//! # Problem
//!
//! Find the symmetric, stabilizing solution `X` of
//!
//! ```text
//! AᵀX + XA − (XB + N) R⁻¹ (BᵀX + Nᵀ) + Q = 0,     K = R⁻¹(BᵀX + Nᵀ),
//! ```
//!
//! such that the closed loop `A − BK` is Hurwitz. The cross term is folded in
//! first (`Ā = A − B R⁻¹ Nᵀ`, `Q̄ = Q − N R⁻¹ Nᵀ`, `G = B R⁻¹ Bᵀ`), giving the
//! plain CARE `ĀᵀX + XĀ − XGX + Q̄ = 0` with the same `X` and `A − BK = Ā − GX`.
//!
//! # Algorithms
//!
//! * **Cold solve ([`care`]): matrix sign function of the Hamiltonian**
//!   `H = [Ā, −G; −Q̄, −Āᵀ]` (Roberts 1971, "Linear model reduction and solution
//!   of the algebraic Riccati equation by use of the sign function", reprinted
//!   Int. J. Control 1980; Byers 1987, "Solving the algebraic Riccati equation
//!   with the matrix sign function", Lin. Alg. Appl. 85; Kenney & Laub 1995,
//!   "The matrix sign function", IEEE TAC 40). Before forming `H` the problem is
//!   scaled by `X = s·Y`, `s = sqrt(‖Q̄‖_F/‖G‖_F)`, which equilibrates the two
//!   off-diagonal blocks (essential for Kalman problems with `W ~ 1e11` and
//!   `CᵀV⁻¹C ~ 1e-3`). `sign(H)` is computed by the Newton iteration
//!   `Z ← ½(μZ + (μZ)⁻¹)` with determinant scaling `μ = |det Z|^(−1/2n)`
//!   (computed from the LU log-determinant, so no overflow), switched off once
//!   the relative step is below 1e-2 to recover quadratic convergence. It stops
//!   when `‖Z_{k+1} − Z_k‖_F ≤ 1e-12 ‖Z_k‖_F`, or at the rounding floor (step
//!   stops decreasing once below 1e-6), after at most 100 iterations. `Y` is
//!   the least-squares solution (SVD) of `[W₁₂; W₂₂ + I] Y = −[W₁₁ + I; W₂₁]`
//!   with `W = sign(H)`; a rank-deficient coefficient (reciprocal condition
//!   < 1e-12) means the stable invariant subspace is not a graph, i.e. no
//!   stabilizing solution.
//! * **Refinement and warm start ([`care_warm`]): Newton–Kleinman** (Kleinman
//!   1968, "On an iterative technique for Riccati equation computations",
//!   IEEE TAC 13) in correction form: with `F_k = Ā − G X_k` and the residual
//!   `ℛ(X_k)`, solve the Lyapunov equation `F_kᵀΔ + ΔF_k + ℛ(X_k) = 0` and set
//!   `X_{k+1} = X_k + Δ`. From a stabilizing start it converges monotonically
//!   and quadratically. The Lyapunov factorisation (the real Schur form of `F_k`)
//!   is reused for the next step (a chord step) as long as each step still
//!   reduces the residual 100-fold, which near the solution saves most
//!   factorisations. The warm iteration stops at a relative residual of
//!   1e-12, or once the correction is below `1e-13‖X‖_F` (with the residual
//!   below 1e-11); the refinement of the cold solve polishes to
//!   `max(8nε, 1e-15)`. Both stop at the rounding floor (no 4× progress once
//!   below 1e-11), return the best iterate seen, and take at most 12 steps
//!   (warm) or 8 (refinement). The cold solve runs it after the sign function,
//!   whose solution usually already has a residual of 1e-15…1e-17 (otherwise
//!   1–2 steps from ~1e-11); for `n > 32` it refines only when that residual is
//!   above 1e-10.
//! * **Lyapunov equations ([`lyapunov`])**: `FᵀX + XF + S = 0` by Bartels–Stewart
//!   ([`super::lyapunov`]: real Schur form of `F`, quasi-triangular solve), O(n³).
//! * **Eigenvalues** (closed-loop poles, Hamiltonian diagnosis): the crate's
//!   routine [`super::eigen`]. The sign-function inverses use partial-pivoting LU
//!   (nalgebra's up to order 64, faer's blocked one beyond), the PSD check
//!   nalgebra's Cholesky.
//!
//! # Checks made on every returned solution
//!
//! 1. all inputs finite, dimensions consistent, `Q` and `R` symmetric to a
//!    relative 1e-10 (they are then symmetrized), `R` positive definite
//!    (Cholesky);
//! 2. the solution is finite;
//! 3. `A − BK` is Hurwitz (every pole has `Re < 0`);
//! 4. the relative residual (see [`CareSolution::residual`]) is ≤ 1e-8;
//! 5. `X` is positive semidefinite, eigenvalues `≥ −1e-10‖X‖_F`. This is only
//!    enforced when `Q̄ ≥ 0` (always the case without cross term, or when the
//!    joint weight `[Q N; Nᵀ R] ≥ 0`); with an indefinite `Q̄` the stabilizing
//!    solution may legitimately be indefinite and is returned as is, as in
//!    SciPy/MATLAB.
//!
//! When a check fails, the Hamiltonian eigenvalues are computed to tell the
//! user *why*: an eigenvalue with `|Re λ| ≤ 1e-7‖H‖_F` means `(A, B)` is not
//! stabilizable or `(Q, A)` has an unobservable mode on the imaginary axis.
//!
//! Everything returns typed [`RiccatiError`]s; no input makes these functions
//! panic.

use std::borrow::Cow;

use nalgebra::{Cholesky, DMatrix, SymmetricEigen};

use super::linalg::svd_real;
use super::lyapunov::Lyapunov;

/// Complex number type used for poles.
pub type Complex64 = nalgebra::Complex<f64>;

/// Errors of the Riccati / Lyapunov solvers.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RiccatiError {
    /// A matrix has the wrong shape.
    #[error("dimension mismatch: {matrix} must be {}×{} but is {}×{}", expected.0, expected.1, actual.0, actual.1)]
    DimensionMismatch {
        /// Name of the offending matrix.
        matrix: &'static str,
        /// Expected `(rows, cols)`.
        expected: (usize, usize),
        /// Actual `(rows, cols)`.
        actual: (usize, usize),
    },
    /// A dimension is zero (no states or no inputs).
    #[error("empty problem: {what}")]
    Empty {
        /// What is empty.
        what: &'static str,
    },
    /// A matrix that must be symmetric is not (relative asymmetry
    /// `max|M − Mᵀ| / max|M|`).
    #[error("{matrix} must be symmetric; relative asymmetry {asymmetry:e}")]
    NotSymmetric {
        /// Name of the offending matrix.
        matrix: &'static str,
        /// Relative asymmetry.
        asymmetry: f64,
    },
    /// The control (or measurement-noise) weight is not symmetric positive
    /// definite: its Cholesky factorisation failed.
    #[error("{matrix} is not symmetric positive definite (Cholesky failed; smallest eigenvalue {min_eigenvalue:e})")]
    NotPositiveDefinite {
        /// Name of the offending matrix (`R` or `V`).
        matrix: &'static str,
        /// Smallest eigenvalue of its symmetric part.
        min_eigenvalue: f64,
    },
    /// The Hamiltonian has an eigenvalue on or near the imaginary axis.
    #[error(
        "no stabilizing solution: Hamiltonian eigenvalue {eigenvalue} is on/near the imaginary axis \
         (|Re λ|/‖H‖ = {relative_distance:e}); (A, B) is not stabilizable or (Q, A) has an \
         unobservable mode on the imaginary axis"
    )]
    HamiltonianImaginaryAxis {
        /// The eigenvalue closest to the imaginary axis (of the scaled Hamiltonian).
        eigenvalue: Complex64,
        /// `|Re λ| / ‖H‖_F`.
        relative_distance: f64,
    },
    /// The stable invariant subspace of the Hamiltonian is not the graph of
    /// a matrix `X` (its top block is singular).
    #[error(
        "no stabilizing solution: the stable invariant subspace of the Hamiltonian is not a graph \
         (reciprocal condition {rcond:e}); (A, B) is not stabilizable (uncontrollable unstable mode)"
    )]
    NotStabilizable {
        /// Reciprocal condition number of the least-squares coefficient.
        rcond: f64,
    },
    /// Kalman filter: the filter Hamiltonian has an eigenvalue on or near the imaginary axis
    /// (the dual of [`RiccatiError::HamiltonianImaginaryAxis`]).
    #[error(
        "no stabilizing filter: Hamiltonian eigenvalue {eigenvalue} is on/near the imaginary axis \
         (|Re λ|/‖H‖ = {relative_distance:e}); (A, C) is not detectable (a mode on the axis the \
         measurements cannot see) or (A, W) has an undisturbed mode on the imaginary axis"
    )]
    FilterHamiltonianImaginaryAxis {
        /// The eigenvalue closest to the imaginary axis (of the scaled Hamiltonian).
        eigenvalue: Complex64,
        /// `|Re λ| / ‖H‖_F`.
        relative_distance: f64,
    },
    /// Kalman filter: an unstable mode the measurements cannot see (the dual of
    /// [`RiccatiError::NotStabilizable`]).
    #[error(
        "no stabilizing filter: the stable invariant subspace of the filter Hamiltonian is not a \
         graph (reciprocal condition {rcond:e}); (A, C) is not detectable (an unstable mode the \
         measurements cannot see)"
    )]
    NotDetectable {
        /// Reciprocal condition number of the least-squares coefficient.
        rcond: f64,
    },
    /// The computed solution does not stabilise the closed loop.
    #[error("no stabilizing solution: closed loop A − BK has pole {pole} with Re ≥ 0")]
    ClosedLoopNotHurwitz {
        /// The rightmost closed-loop pole.
        pole: Complex64,
    },
    /// The computed solution is not positive semidefinite although `Q̄ ≥ 0`.
    #[error("no stabilizing solution: X is not positive semidefinite (smallest eigenvalue {min_eigenvalue:e}, ‖X‖_F = {norm:e})")]
    NotPositiveSemidefinite {
        /// Smallest eigenvalue of `X`.
        min_eigenvalue: f64,
        /// Frobenius norm of `X`.
        norm: f64,
    },
    /// The Lyapunov operator `X ↦ FᵀX + XF` is (numerically) singular:
    /// `F` has eigenvalues with `λᵢ + λⱼ ≈ 0`.
    #[error("Lyapunov equation is singular: F has eigenvalues with λi + λj ≈ 0 (relative pivot {pivot:e})")]
    LyapunovSingular {
        /// Smallest LU pivot relative to the largest matrix entry.
        pivot: f64,
    },
    /// An iteration did not converge.
    #[error("{method} did not converge after {iterations} iterations (residual {residual:e})")]
    NotConverged {
        /// The iteration.
        method: &'static str,
        /// Iterations performed.
        iterations: usize,
        /// Last (relative) residual or step.
        residual: f64,
    },
    /// An input or an intermediate result is not finite.
    #[error("non-finite values in {what}")]
    NonFinite {
        /// Where.
        what: &'static str,
    },
}

/// Stabilizing solution of the CARE.
#[derive(Debug, Clone, PartialEq)]
pub struct CareSolution {
    /// Stabilizing symmetric solution `X`.
    pub x: DMatrix<f64>,
    /// Gain `K = R⁻¹(BᵀX + Nᵀ)` (`m×n`); the control law is `u = −Kx`.
    pub gain: DMatrix<f64>,
    /// Eigenvalues of `A − BK`, sorted by real part, then imaginary part.
    pub closed_loop_poles: Vec<Complex64>,
    /// Relative residual `‖ℛ‖_F / (‖Q̄‖_F + 2‖ĀᵀX‖_F + ‖XGX‖_F)` with
    /// `ℛ = ĀᵀX + XĀ − XGX + Q̄` (the cross term folded in; equal to
    /// `‖Q‖_F + 2‖AᵀX‖_F + ‖XBR⁻¹BᵀX‖_F` in the denominator when `N = 0`).
    pub residual: f64,
}

/// Steady-state Kalman–Bucy filter.
#[derive(Debug, Clone, PartialEq)]
pub struct KalmanSolution {
    /// Stabilizing error covariance `P`.
    pub p: DMatrix<f64>,
    /// Filter gain `L = P Cᵀ V⁻¹` (`n×p`).
    pub gain: DMatrix<f64>,
    /// Eigenvalues of `A − LC`, sorted by real part, then imaginary part.
    pub observer_poles: Vec<Complex64>,
    /// Relative residual of the filter Riccati equation (as in [`CareSolution::residual`]).
    pub residual: f64,
}

// ---------------------------------------------------------------------------
// Tolerances
// ---------------------------------------------------------------------------

/// Accepted relative asymmetry of `Q`, `R`, `W`, `V`, `S`.
const SYM_TOL: f64 = 1e-10;
/// Sign iteration: relative step for convergence.
const SIGN_TOL: f64 = 1e-12;
const SIGN_MAX_ITER: usize = 100;
/// Least-squares coefficient: reciprocal condition below which the stable
/// subspace is declared "not a graph".
const GRAPH_RCOND: f64 = 1e-12;
/// Largest accepted relative Riccati residual of a returned solution.
const ACCEPT_RESIDUAL: f64 = 1e-8;
/// Below this relative residual, lack of progress means the rounding floor.
const NK_FLOOR: f64 = 1e-11;
const NK_COLD_MAX_ITER: usize = 8;
const NK_WARM_MAX_ITER: usize = 12;
/// Warm Newton–Kleinman: relative residual at which it stops.
const NK_WARM_STOP: f64 = 1e-12;
/// Warm Newton–Kleinman: stop once `‖Δ‖_F ≤ NK_WARM_STEP ‖X‖_F` (and the residual is small).
const NK_WARM_STEP: f64 = 1e-13;
/// Largest `n` for which the cold solve always refines with Newton–Kleinman.
const NK_COLD_MAX_N: usize = 32;
/// PSD check: eigenvalues of `X` must be `≥ −PSD_TOL ‖X‖_F`.
const PSD_TOL: f64 = 1e-10;
/// Hamiltonian eigenvalue declared on the imaginary axis if `|Re λ| ≤ AXIS_TOL ‖H‖_F`.
const AXIS_TOL: f64 = 1e-7;

// ---------------------------------------------------------------------------
// Public API
// ---------------------------------------------------------------------------

/// Solves the CARE `AᵀX + XA − (XB + N)R⁻¹(BᵀX + Nᵀ) + Q = 0` for its
/// stabilizing solution (matrix sign function of the Hamiltonian followed by
/// Newton–Kleinman refinement, see the [module docs](self)).
///
/// Shapes: `A` `n×n`, `B` `n×m`, `Q` `n×n` symmetric, `R` `m×m` symmetric
/// positive definite, `N` `n×m` (optional cross term).
pub fn care(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    n: Option<&DMatrix<f64>>,
) -> Result<CareSolution, RiccatiError> {
    let p = Prepared::new(a, b, q, r, n, &CARE_NAMES)?;
    care_cold(&p)
}

/// Newton–Kleinman from an initial guess `x0` of `X` (warm start for
/// parameter sweeps, e.g. `ρ` loci of 100 solves: pass the solution of the
/// neighbouring point).
///
/// The guess should be stabilizing (`A − BR⁻¹(Bᵀx0 + Nᵀ)` Hurwitz); it is
/// symmetrized first. If it is not finite, not stabilizing, the iteration does
/// not converge within 12 steps, or the result fails any of the checks of
/// [`care`], this falls back to [`care`] — the result is the same stabilizing
/// solution either way, only the cost differs. A wrongly shaped `x0` is an error.
pub fn care_warm(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    n: Option<&DMatrix<f64>>,
    x0: &DMatrix<f64>,
) -> Result<CareSolution, RiccatiError> {
    let p = Prepared::new(a, b, q, r, n, &CARE_NAMES)?;
    care_warm_prepared(&p, x0, "X0")
}

/// Linear-quadratic regulator: the state feedback `u = −Kx` minimising
/// `∫₀^∞ xᵀQx + 2xᵀNu + uᵀRu dt` for `ẋ = Ax + Bu`. Same as [`care`].
pub fn lqr(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    n: Option<&DMatrix<f64>>,
) -> Result<CareSolution, RiccatiError> {
    care(a, b, q, r, n)
}

/// Warm-started LQR (see [`care_warm`]).
pub fn lqr_warm(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    n: Option<&DMatrix<f64>>,
    x0: &DMatrix<f64>,
) -> Result<CareSolution, RiccatiError> {
    care_warm(a, b, q, r, n, x0)
}

/// Steady-state Kalman–Bucy filter for `ẋ = Ax + w`, `y = Cx + v` with
/// process noise intensity `W` (`n×n`, symmetric) and measurement noise
/// intensity `V` (`p×p`, symmetric positive definite).
///
/// Solves the filter Riccati equation `AP + PAᵀ − PCᵀV⁻¹CP + W = 0` (dual of
/// [`care`] with `Aᵀ`, `Cᵀ`); the observer `x̂̇ = Ax̂ + L(y − Cx̂)` has poles
/// `eig(A − LC)`. An unstable (or imaginary-axis) mode that the measurements cannot see is
/// reported as [`RiccatiError::NotDetectable`] (or
/// [`RiccatiError::FilterHamiltonianImaginaryAxis`]): "(A, C) not detectable".
pub fn kalman(
    a: &DMatrix<f64>,
    c: &DMatrix<f64>,
    w: &DMatrix<f64>,
    v: &DMatrix<f64>,
) -> Result<KalmanSolution, RiccatiError> {
    let (at, ct) = kalman_dual(a, c, w, v)?;
    let p = Prepared::new(&at, &ct, w, v, None, &KALMAN_NAMES)?;
    care_cold(&p).map(into_kalman).map_err(dual_error)
}

/// Warm-started Kalman filter from a guess `p0` of `P` (see [`care_warm`]).
pub fn kalman_warm(
    a: &DMatrix<f64>,
    c: &DMatrix<f64>,
    w: &DMatrix<f64>,
    v: &DMatrix<f64>,
    p0: &DMatrix<f64>,
) -> Result<KalmanSolution, RiccatiError> {
    let (at, ct) = kalman_dual(a, c, w, v)?;
    let p = Prepared::new(&at, &ct, w, v, None, &KALMAN_NAMES)?;
    care_warm_prepared(&p, p0, "P0")
        .map(into_kalman)
        .map_err(dual_error)
}

/// Solves the Lyapunov equation `FᵀX + XF + S = 0` for symmetric `S`.
///
/// Method: Bartels–Stewart ([`super::lyapunov`]), O(n³). The solution is
/// unique iff no two eigenvalues of `F` satisfy
/// `λᵢ + λⱼ = 0` (e.g. `F` Hurwitz); otherwise
/// [`RiccatiError::LyapunovSingular`]. `S` must be symmetric to a relative
/// 1e-10 (it is symmetrized).
pub fn lyapunov(f: &DMatrix<f64>, s: &DMatrix<f64>) -> Result<DMatrix<f64>, RiccatiError> {
    let n = f.nrows();
    if n == 0 {
        return Err(RiccatiError::Empty { what: "F is 0×0" });
    }
    check_shape("F", f, n, n)?;
    check_shape("S", s, n, n)?;
    check_finite("F", f)?;
    check_finite("S", s)?;
    let s = symmetric_or_err("S", s)?;
    super::lyapunov::solve(f, &s)
}

// ---------------------------------------------------------------------------
// Preparation (validation, cross-term reduction)
// ---------------------------------------------------------------------------

struct Names {
    a: &'static str,
    b: &'static str,
    q: &'static str,
    r: &'static str,
    n: &'static str,
}

const CARE_NAMES: Names = Names {
    a: "A",
    b: "B",
    q: "Q",
    r: "R",
    n: "N",
};

const KALMAN_NAMES: Names = Names {
    a: "Aᵀ",
    b: "Cᵀ",
    q: "W",
    r: "V",
    n: "N",
};

/// Validated problem with the cross term folded in.
struct Prepared<'a> {
    n: usize,
    m: usize,
    b: &'a DMatrix<f64>,
    /// `Ā = A − B R⁻¹ Nᵀ`.
    abar: Cow<'a, DMatrix<f64>>,
    /// `Q̄ = Q − N R⁻¹ Nᵀ` (symmetrized).
    qbar: Cow<'a, DMatrix<f64>>,
    /// `R⁻¹ Bᵀ` (`m×n`).
    rinv_bt: DMatrix<f64>,
    /// `R⁻¹ Nᵀ` (`m×n`).
    rinv_nt: Option<DMatrix<f64>>,
    qbar_norm: f64,
}

impl<'a> Prepared<'a> {
    fn new(
        a: &'a DMatrix<f64>,
        b: &'a DMatrix<f64>,
        q: &'a DMatrix<f64>,
        r: &'a DMatrix<f64>,
        nx: Option<&'a DMatrix<f64>>,
        names: &Names,
    ) -> Result<Self, RiccatiError> {
        let n = a.nrows();
        if n == 0 {
            return Err(RiccatiError::Empty {
                what: "the system has no states",
            });
        }
        check_shape(names.a, a, n, n)?;
        if b.nrows() != n {
            return Err(RiccatiError::DimensionMismatch {
                matrix: names.b,
                expected: (n, b.ncols()),
                actual: b.shape(),
            });
        }
        let m = b.ncols();
        if m == 0 {
            return Err(RiccatiError::Empty {
                what: "the system has no inputs",
            });
        }
        check_shape(names.q, q, n, n)?;
        check_shape(names.r, r, m, m)?;
        if let Some(nx) = nx {
            check_shape(names.n, nx, n, m)?;
        }
        check_finite(names.a, a)?;
        check_finite(names.b, b)?;
        check_finite(names.q, q)?;
        check_finite(names.r, r)?;
        if let Some(nx) = nx {
            check_finite(names.n, nx)?;
        }
        let q = symmetric_or_err(names.q, q)?;
        let r = symmetric_or_err(names.r, r)?;

        let chol = match Cholesky::new(r.clone().into_owned()) {
            Some(c) => c,
            None => {
                return Err(RiccatiError::NotPositiveDefinite {
                    matrix: names.r,
                    min_eigenvalue: min_sym_eigenvalue(&r),
                })
            }
        };
        let rinv_bt = chol.solve(&b.transpose());
        if !all_finite(&rinv_bt) {
            return Err(RiccatiError::NonFinite { what: "R⁻¹Bᵀ" });
        }
        let (abar, qbar, rinv_nt) = match nx {
            None => (Cow::Borrowed(a), q, None),
            Some(nx) => {
                let rinv_nt = chol.solve(&nx.transpose());
                let mut abar = a.clone();
                abar.gemm(-1.0, b, &rinv_nt, 1.0);
                let mut qbar = q.into_owned();
                qbar.gemm(-1.0, nx, &rinv_nt, 1.0);
                symmetrize(&mut qbar);
                if !all_finite(&abar) || !all_finite(&qbar) {
                    return Err(RiccatiError::NonFinite {
                        what: "cross-term reduction (A − BR⁻¹Nᵀ, Q − NR⁻¹Nᵀ)",
                    });
                }
                (Cow::Owned(abar), Cow::Owned(qbar), Some(rinv_nt))
            }
        };
        let qbar_norm = qbar.norm();
        Ok(Prepared {
            n,
            m,
            b,
            abar,
            qbar,
            rinv_bt,
            rinv_nt,
            qbar_norm,
        })
    }

    /// `G = B R⁻¹ Bᵀ` (symmetrized).
    fn g(&self) -> DMatrix<f64> {
        let mut g = DMatrix::zeros(self.n, self.n);
        g.gemm(1.0, self.b, &self.rinv_bt, 0.0);
        symmetrize(&mut g);
        g
    }

    /// Whether `Q̄ ≥ 0` (to a relative tolerance).
    fn qbar_is_psd(&self) -> bool {
        self.qbar_norm == 0.0 || min_sym_eigenvalue(&self.qbar) >= -PSD_TOL * self.qbar_norm
    }
}

fn kalman_dual(
    a: &DMatrix<f64>,
    c: &DMatrix<f64>,
    w: &DMatrix<f64>,
    v: &DMatrix<f64>,
) -> Result<(DMatrix<f64>, DMatrix<f64>), RiccatiError> {
    let n = a.nrows();
    if n == 0 {
        return Err(RiccatiError::Empty {
            what: "the system has no states",
        });
    }
    check_shape("A", a, n, n)?;
    if c.ncols() != n {
        return Err(RiccatiError::DimensionMismatch {
            matrix: "C",
            expected: (c.nrows(), n),
            actual: c.shape(),
        });
    }
    if c.nrows() == 0 {
        return Err(RiccatiError::Empty {
            what: "the system has no measurements",
        });
    }
    check_shape("W", w, n, n)?;
    check_shape("V", v, c.nrows(), c.nrows())?;
    check_finite("A", a)?;
    check_finite("C", c)?;
    Ok((a.transpose(), c.transpose()))
}

/// The filter's reading of a diagnosis made on the dual regulator problem `(Aᵀ, Cᵀ)`:
/// "(Aᵀ, Cᵀ) not stabilizable" is "(A, C) not detectable".
fn dual_error(e: RiccatiError) -> RiccatiError {
    match e {
        RiccatiError::NotStabilizable { rcond } => RiccatiError::NotDetectable { rcond },
        RiccatiError::HamiltonianImaginaryAxis {
            eigenvalue,
            relative_distance,
        } => RiccatiError::FilterHamiltonianImaginaryAxis {
            eigenvalue,
            relative_distance,
        },
        other => other,
    }
}

fn into_kalman(s: CareSolution) -> KalmanSolution {
    KalmanSolution {
        p: s.x,
        gain: s.gain.transpose(),
        observer_poles: s.closed_loop_poles,
        residual: s.residual,
    }
}

// ---------------------------------------------------------------------------
// Cold solve: matrix sign function
// ---------------------------------------------------------------------------

fn care_cold(p: &Prepared) -> Result<CareSolution, RiccatiError> {
    let n = p.n;
    let g = p.g();
    let gn = g.norm();
    let scale = if gn > 0.0 && p.qbar_norm > 0.0 {
        (p.qbar_norm / gn).sqrt()
    } else {
        1.0
    };
    // Scaled Hamiltonian for X = scale·Y.
    let mut h = DMatrix::zeros(2 * n, 2 * n);
    for j in 0..n {
        for i in 0..n {
            h[(i, j)] = p.abar[(i, j)];
            h[(i, j + n)] = -scale * g[(i, j)];
            h[(i + n, j)] = -p.qbar[(i, j)] / scale;
            h[(i + n, j + n)] = -p.abar[(j, i)];
        }
    }
    if !all_finite(&h) {
        return Err(RiccatiError::NonFinite {
            what: "Hamiltonian",
        });
    }

    let w = match matrix_sign(&h) {
        Ok(w) => w,
        Err(e) => return Err(diagnose_hamiltonian(&h).unwrap_or(e)),
    };

    // [W12; W22 + I] Y = −[W11 + I; W21]
    let mut lhs = DMatrix::zeros(2 * n, n);
    let mut rhs = DMatrix::zeros(2 * n, n);
    for j in 0..n {
        for i in 0..2 * n {
            lhs[(i, j)] = w[(i, j + n)];
            rhs[(i, j)] = -w[(i, j)];
        }
        lhs[(j + n, j)] += 1.0;
        rhs[(j, j)] -= 1.0;
    }
    let svd = svd_real(&lhs).map_err(|_| RiccatiError::NotConverged {
        method: "SVD (least-squares for X)",
        iterations: 0,
        residual: f64::NAN,
    })?;
    let smax = svd.s.first().copied().unwrap_or(0.0);
    let smin = svd.s.last().copied().unwrap_or(0.0);
    let rcond = if smax > 0.0 { smin / smax } else { 0.0 };
    if rcond.is_nan() || rcond <= GRAPH_RCOND {
        return Err(diagnose_hamiltonian(&h).unwrap_or(RiccatiError::NotStabilizable { rcond }));
    }
    let mut x = svd.solve(&rhs, 0.0);
    x *= scale;
    symmetrize(&mut x);
    if !all_finite(&x) {
        return Err(RiccatiError::NonFinite {
            what: "sign-function solution X",
        });
    }

    // Newton–Kleinman refinement.
    let mut work = NkWork::take(n, p.m);
    let rel0 = evaluate(p, &x, &mut work);
    let (x, rel, iters) = if n <= NK_COLD_MAX_N || rel0.is_nan() || rel0 > 1e-10 {
        let x_sign = x.clone();
        let (x_nk, rel_nk, iters) = newton_kleinman(p, x, &mut work, NK_COLD_MAX_ITER, false);
        if rel_nk <= rel0 || !rel0.is_finite() {
            (x_nk, rel_nk, iters)
        } else {
            let rel = evaluate(p, &x_sign, &mut work);
            (x_sign, rel, 0)
        }
    } else {
        (x, rel0, 0)
    };
    let result = finalize(p, x, &mut work, rel, "Newton–Kleinman refinement", iters);
    work.give_back();
    match result {
        Err(
            e @ (RiccatiError::ClosedLoopNotHurwitz { .. }
            | RiccatiError::NotConverged { .. }
            | RiccatiError::NotPositiveSemidefinite { .. }),
        ) => Err(diagnose_hamiltonian(&h).unwrap_or(e)),
        other => other,
    }
}

/// Matrix sign function by the scaled Newton iteration (each step one inverse by faer's
/// partial-pivoting LU).
fn matrix_sign(h: &DMatrix<f64>) -> Result<DMatrix<f64>, RiccatiError> {
    let dim = h.nrows();
    let mut z = h.clone();
    let mut scaling = true;
    let mut prev_step = f64::INFINITY;
    let mut step = f64::NAN;
    for it in 0..SIGN_MAX_ITER {
        let singular = RiccatiError::NotConverged {
            method: "matrix sign function (singular iterate)",
            iterations: it,
            residual: step,
        };
        let (logdet, zinv) = inverse_logdet(&z).ok_or(singular)?;
        let mu = if scaling {
            (-logdet / dim as f64).exp()
        } else {
            1.0
        };
        if !mu.is_finite() || mu == 0.0 {
            return Err(RiccatiError::NonFinite {
                what: "matrix sign determinant scaling",
            });
        }
        let znorm = z.norm();
        let mut diff = 0.0;
        for j in 0..dim {
            for i in 0..dim {
                let zi = &mut z[(i, j)];
                let new = 0.5 * (mu * *zi + zinv[(i, j)] / mu);
                diff += (new - *zi) * (new - *zi);
                *zi = new;
            }
        }
        step = diff.sqrt() / znorm;
        if !step.is_finite() {
            return Err(RiccatiError::NonFinite {
                what: "matrix sign iterate",
            });
        }
        if step < 1e-2 {
            scaling = false;
        }
        if step <= SIGN_TOL || (!scaling && prev_step < 1e-6 && step >= prev_step) {
            return Ok(z);
        }
        prev_step = step;
    }
    Err(RiccatiError::NotConverged {
        method: "matrix sign function (Newton)",
        iterations: SIGN_MAX_ITER,
        residual: step,
    })
}

/// Largest order inverted by nalgebra's LU in the sign iteration (faster there); faer's
/// blocked LU beyond.
const SMALL_LU: usize = 64;

/// `(log|det z|, z⁻¹)` by partial-pivoting LU; `None` when a pivot is zero or not finite.
fn inverse_logdet(z: &DMatrix<f64>) -> Option<(f64, DMatrix<f64>)> {
    let dim = z.nrows();
    let ok = |p: f64| p != 0.0 && p.is_finite();
    if dim <= SMALL_LU {
        let lu = z.clone().lu();
        let u = lu.u();
        let mut logdet = 0.0;
        for k in 0..dim {
            let p = u[(k, k)].abs();
            if !ok(p) {
                return None;
            }
            logdet += p.ln();
        }
        return lu.try_inverse().map(|inv| (logdet, inv));
    }
    use faer::linalg::solvers::DenseSolveCore;
    let lu = faer::MatRef::from_column_major_slice(z.as_slice(), dim, dim).partial_piv_lu();
    let udiag = lu.U().diagonal().column_vector();
    let mut logdet = 0.0;
    for k in 0..dim {
        let p = udiag[k].abs();
        if !ok(p) {
            return None;
        }
        logdet += p.ln();
    }
    let inv = lu.inverse();
    Some((logdet, DMatrix::from_fn(dim, dim, |i, j| inv[(i, j)])))
}

/// If the (scaled) Hamiltonian has an eigenvalue on or near the imaginary
/// axis, the corresponding error.
fn diagnose_hamiltonian(h: &DMatrix<f64>) -> Option<RiccatiError> {
    let eig = eigenvalues(h).ok()?;
    let hn = h.norm().max(f64::MIN_POSITIVE);
    let closest = eig
        .iter()
        .copied()
        .min_by(|x, y| x.re.abs().total_cmp(&y.re.abs()))?;
    let rel = closest.re.abs() / hn;
    (rel <= AXIS_TOL).then_some(RiccatiError::HamiltonianImaginaryAxis {
        eigenvalue: closest,
        relative_distance: rel,
    })
}

// ---------------------------------------------------------------------------
// Newton–Kleinman
// ---------------------------------------------------------------------------

fn care_warm_prepared(
    p: &Prepared,
    x0: &DMatrix<f64>,
    name: &'static str,
) -> Result<CareSolution, RiccatiError> {
    check_shape(name, x0, p.n, p.n)?;
    if all_finite(x0) {
        let mut x = x0.clone();
        symmetrize(&mut x);
        let mut work = NkWork::take(p.n, p.m);
        let (x, rel, iterations) = newton_kleinman(p, x, &mut work, NK_WARM_MAX_ITER, true);
        let result = if rel <= ACCEPT_RESIDUAL {
            finalize(p, x, &mut work, rel, "Newton–Kleinman", iterations).ok()
        } else {
            None
        };
        work.give_back();
        if let Some(sol) = result {
            return Ok(sol);
        }
    }
    care_cold(p)
}

/// Work space of the Newton–Kleinman iteration and the final checks. One
/// per thread is cached (see [`NkWork::take`]), so a warm solve allocates
/// only its outputs.
struct NkWork {
    n: usize,
    m: usize,
    /// `K̄ = R⁻¹BᵀX` (`m×n`).
    kbar: DMatrix<f64>,
    /// `B K̄ = G X`.
    bk: DMatrix<f64>,
    /// `F = Ā − GX` (the closed loop).
    f: DMatrix<f64>,
    /// `ĀᵀX`.
    atx: DMatrix<f64>,
    /// Residual `ℛ(X)`.
    res: DMatrix<f64>,
    /// Newton correction.
    delta: DMatrix<f64>,
    /// Best iterate so far (when it is not the current one).
    best: DMatrix<f64>,
    /// The factorised Lyapunov operator of the last refactorisation (chord steps reuse it).
    lyap: Option<Lyapunov>,
}

thread_local! {
    static NK_WORK_CACHE: std::cell::Cell<Option<NkWork>> = const { std::cell::Cell::new(None) };
}

impl NkWork {
    /// The cached work space of this thread if it has the right size, else a new one.
    fn take(n: usize, m: usize) -> Self {
        NK_WORK_CACHE
            .try_with(|c| c.take())
            .ok()
            .flatten()
            .filter(|w| w.n == n && w.m == m)
            .unwrap_or_else(|| NkWork::new(n, m))
    }

    /// Returns the work space to this thread's cache.
    fn give_back(self) {
        let _ = NK_WORK_CACHE.try_with(|c| c.set(Some(self)));
    }

    fn new(n: usize, m: usize) -> Self {
        NkWork {
            n,
            m,
            kbar: DMatrix::zeros(m, n),
            bk: DMatrix::zeros(n, n),
            f: DMatrix::zeros(n, n),
            atx: DMatrix::zeros(n, n),
            res: DMatrix::zeros(n, n),
            delta: DMatrix::zeros(n, n),
            best: DMatrix::zeros(n, n),
            lyap: None,
        }
    }
}

/// Evaluates gain, closed loop and residual at `x`; returns the relative
/// residual (NaN/inf if something overflowed).
///
/// Hand-written column-major kernels (faster than `gemm` at `n ≈ 5`) that
/// exploit the symmetry of `X`: `(XGX)ᵢⱼ = Σₖ X[k,i]·(GX)[k,j]` is a dot of two
/// contiguous columns, and only the upper triangle of the symmetric residual is
/// formed (mirrored into the lower one).
fn evaluate(p: &Prepared, x: &DMatrix<f64>, w: &mut NkWork) -> f64 {
    let (n, m) = (p.n, p.m);
    let xs = x.as_slice();
    let rb = p.rinv_bt.as_slice();
    let bs = p.b.as_slice();
    let abar = p.abar.as_slice();
    let qbar = p.qbar.as_slice();
    // K̄ = R⁻¹Bᵀ X (m×n): column j of K̄ is R⁻¹Bᵀ·(column j of X).
    let kbar = w.kbar.as_mut_slice();
    for j in 0..n {
        let xj = &xs[j * n..(j + 1) * n];
        let kj = &mut kbar[j * m..(j + 1) * m];
        kj.iter_mut().for_each(|v| *v = 0.0);
        for (i, &xij) in xj.iter().enumerate() {
            for (kv, &r) in kj.iter_mut().zip(&rb[i * m..(i + 1) * m]) {
                *kv += r * xij;
            }
        }
    }
    // GX = B K̄ and F = Ā − GX (n×n).
    let bk = w.bk.as_mut_slice();
    let f = w.f.as_mut_slice();
    for j in 0..n {
        let bkj = &mut bk[j * n..(j + 1) * n];
        bkj.iter_mut().for_each(|v| *v = 0.0);
        for k in 0..m {
            let c = kbar[j * m + k];
            for (v, &b) in bkj.iter_mut().zip(&bs[k * n..(k + 1) * n]) {
                *v += b * c;
            }
        }
        for ((fv, &a), &g) in f[j * n..(j + 1) * n]
            .iter_mut()
            .zip(&abar[j * n..(j + 1) * n])
            .zip(bkj.iter())
        {
            *fv = a - g;
        }
    }
    // ĀᵀX: entry (i, j) is the dot of column i of Ā and column j of X.
    let atx = w.atx.as_mut_slice();
    let mut atx2 = 0.0;
    for j in 0..n {
        let xj = &xs[j * n..(j + 1) * n];
        for i in 0..n {
            let v = dot(&abar[i * n..(i + 1) * n], xj);
            atx[j * n + i] = v;
            atx2 += v * v;
        }
    }
    // Upper triangle of ℛ = ĀᵀX + XĀ − XGX + Q̄, mirrored.
    let res = w.res.as_mut_slice();
    let (mut xgx2, mut res2) = (0.0, 0.0);
    for j in 0..n {
        let bkj = &bk[j * n..(j + 1) * n];
        for i in 0..=j {
            let xgx = dot(&xs[i * n..(i + 1) * n], bkj);
            let r = atx[j * n + i] + atx[i * n + j] - xgx + qbar[j * n + i];
            res[j * n + i] = r;
            res[i * n + j] = r;
            let wgt = if i == j { 1.0 } else { 2.0 };
            xgx2 += wgt * xgx * xgx;
            res2 += wgt * r * r;
        }
    }
    let denom = p.qbar_norm + 2.0 * atx2.sqrt() + xgx2.sqrt();
    let rn = res2.sqrt();
    if denom > 0.0 {
        rn / denom
    } else {
        rn
    }
}

#[inline(always)]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Newton–Kleinman in correction form from `x`; returns the best iterate,
/// its relative residual and the number of steps. On return `w` holds the
/// evaluation at the returned iterate.
///
/// The LU factorisation of the Lyapunov operator is reused (chord step) as
/// long as each step still reduces the residual by 100×; near the solution
/// this saves most factorisations without losing the fast convergence.
fn newton_kleinman(
    p: &Prepared,
    mut x: DMatrix<f64>,
    w: &mut NkWork,
    max_iter: usize,
    warm: bool,
) -> (DMatrix<f64>, f64, usize) {
    let floor = (8.0 * p.n as f64 * f64::EPSILON).max(1e-15);
    // Warm solves stop at a relative residual of 1e-12 or once the correction
    // is below 1e-13‖X‖ (the next step would only move X by rounding); the
    // cold refinement polishes the sign-function solution to the floor.
    let (stop, step_tol) = if warm {
        (floor.max(NK_WARM_STOP), NK_WARM_STEP)
    } else {
        (floor, 0.0)
    };
    let mut rel = evaluate(p, &x, w);
    let mut best_rel = rel;
    let mut best_iter = 0;
    let mut iterations = 0;
    let mut refactor = true;
    while rel > stop && iterations < max_iter && rel.is_finite() {
        if refactor || w.lyap.is_none() {
            match Lyapunov::new(&w.f) {
                Ok(op) => w.lyap = Some(op),
                Err(_) => break,
            }
        }
        let Some(op) = w.lyap.as_ref() else { break };
        w.delta = op.solve(&w.res);
        if iterations == best_iter {
            // x is the best iterate so far: keep it before stepping.
            w.best.copy_from(&x);
        }
        let (mut d2, mut x2) = (0.0, 0.0);
        for (xv, &dv) in x.as_mut_slice().iter_mut().zip(w.delta.as_slice()) {
            // Δ is exactly symmetric, so X stays exactly symmetric.
            *xv += dv;
            d2 += dv * dv;
            x2 += *xv * *xv;
        }
        iterations += 1;
        let new_rel = evaluate(p, &x, w);
        let small_step = d2 <= step_tol * step_tol * x2;
        let stalled = new_rel.is_nan() || new_rel > 0.25 * rel;
        refactor = new_rel.is_nan() || new_rel > 1e-2 * rel;
        rel = new_rel;
        if rel < best_rel {
            best_rel = rel;
            best_iter = iterations;
        }
        if (stalled && best_rel <= NK_FLOOR) || (small_step && rel <= NK_FLOOR) {
            break;
        }
    }
    if best_iter != iterations {
        // The last iterate is not the best one (rounding floor or divergence).
        x.copy_from(&w.best);
        rel = evaluate(p, &x, w);
    }
    (x, rel, iterations)
}

/// Final checks and assembly of the solution. `w` must hold the evaluation at `x`.
fn finalize(
    p: &Prepared,
    x: DMatrix<f64>,
    w: &mut NkWork,
    rel: f64,
    method: &'static str,
    iterations: usize,
) -> Result<CareSolution, RiccatiError> {
    if !all_finite(&x) || !rel.is_finite() {
        return Err(RiccatiError::NonFinite { what: "solution X" });
    }
    let poles = eigenvalues(&w.f)?;
    // Sorted by real part: the last pole is the rightmost.
    if let Some(&rightmost) = poles.last() {
        if rightmost.re.is_nan() || rightmost.re >= 0.0 {
            return Err(RiccatiError::ClosedLoopNotHurwitz { pole: rightmost });
        }
    }
    if rel > ACCEPT_RESIDUAL {
        return Err(RiccatiError::NotConverged {
            method,
            iterations,
            residual: rel,
        });
    }
    check_psd(p, &x, &mut w.best)?;
    let mut gain = w.kbar.clone();
    if let Some(rn) = &p.rinv_nt {
        gain += rn;
    }
    Ok(CareSolution {
        x,
        gain,
        closed_loop_poles: poles,
        residual: rel,
    })
}

/// `X ≥ −PSD_TOL‖X‖ I`, enforced only when `Q̄ ≥ 0`.
/// `scratch` is an `n×n` work matrix (overwritten).
fn check_psd(
    p: &Prepared,
    x: &DMatrix<f64>,
    scratch: &mut DMatrix<f64>,
) -> Result<(), RiccatiError> {
    let n = p.n;
    let xn = x.norm();
    if xn == 0.0 {
        return Ok(());
    }
    scratch.copy_from(x);
    for i in 0..n {
        scratch[(i, i)] += PSD_TOL * xn;
    }
    if Cholesky::new(scratch.clone()).is_some() {
        return Ok(());
    }
    let min_eigenvalue = min_sym_eigenvalue(x);
    if min_eigenvalue >= -PSD_TOL * xn || !p.qbar_is_psd() {
        return Ok(());
    }
    Err(RiccatiError::NotPositiveSemidefinite {
        min_eigenvalue,
        norm: xn,
    })
}

// ---------------------------------------------------------------------------
// Small helpers
// ---------------------------------------------------------------------------

/// Eigenvalues by the crate's routine ([`super::eigen`]), sorted by real part, then imaginary
/// part.
fn eigenvalues(mat: &DMatrix<f64>) -> Result<Vec<Complex64>, RiccatiError> {
    if !all_finite(mat) {
        return Err(RiccatiError::NonFinite {
            what: "matrix for eigenvalues",
        });
    }
    let mut out = super::eigen::eigenvalues(mat).map_err(|_| RiccatiError::NotConverged {
        method: "eigenvalues (multishift QR)",
        iterations: 0,
        residual: f64::NAN,
    })?;
    out.sort_by(|x, y| x.re.total_cmp(&y.re).then(x.im.total_cmp(&y.im)));
    Ok(out)
}

fn check_shape(
    name: &'static str,
    m: &DMatrix<f64>,
    rows: usize,
    cols: usize,
) -> Result<(), RiccatiError> {
    if m.shape() != (rows, cols) {
        return Err(RiccatiError::DimensionMismatch {
            matrix: name,
            expected: (rows, cols),
            actual: m.shape(),
        });
    }
    Ok(())
}

fn all_finite(m: &DMatrix<f64>) -> bool {
    m.iter().all(|v| v.is_finite())
}

fn check_finite(name: &'static str, m: &DMatrix<f64>) -> Result<(), RiccatiError> {
    if all_finite(m) {
        Ok(())
    } else {
        Err(RiccatiError::NonFinite { what: name })
    }
}

/// Borrowed if exactly symmetric, symmetrized copy if nearly, error otherwise.
fn symmetric_or_err<'a>(
    name: &'static str,
    m: &'a DMatrix<f64>,
) -> Result<Cow<'a, DMatrix<f64>>, RiccatiError> {
    let n = m.nrows();
    let mut asym = 0.0_f64;
    let mut maxabs = 0.0_f64;
    for j in 0..n {
        for i in 0..n {
            maxabs = maxabs.max(m[(i, j)].abs());
            if i < j {
                asym = asym.max((m[(i, j)] - m[(j, i)]).abs());
            }
        }
    }
    if asym == 0.0 {
        return Ok(Cow::Borrowed(m));
    }
    let rel = asym / maxabs;
    if rel > SYM_TOL {
        return Err(RiccatiError::NotSymmetric {
            matrix: name,
            asymmetry: rel,
        });
    }
    let mut s = m.clone();
    symmetrize(&mut s);
    Ok(Cow::Owned(s))
}

fn symmetrize(m: &mut DMatrix<f64>) {
    let n = m.nrows();
    for j in 0..n {
        for i in 0..j {
            let v = 0.5 * (m[(i, j)] + m[(j, i)]);
            m[(i, j)] = v;
            m[(j, i)] = v;
        }
    }
}

/// Smallest eigenvalue of a symmetric matrix (NaN if the iteration fails).
fn min_sym_eigenvalue(m: &DMatrix<f64>) -> f64 {
    SymmetricEigen::try_new(m.clone(), f64::EPSILON, 10_000)
        .map(|e| e.eigenvalues.iter().copied().fold(f64::INFINITY, f64::min))
        .unwrap_or(f64::NAN)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn mat(rows: &[&[f64]]) -> DMatrix<f64> {
        DMatrix::from_fn(rows.len(), rows[0].len(), |i, j| rows[i][j])
    }

    fn rel_err(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
        (a - b).norm() / b.norm().max(f64::MIN_POSITIVE)
    }

    /// Aircraft data of the task brief (4 states, 2 inputs, 3 outputs).
    #[allow(clippy::approx_constant)] // −0.318 is plant data, not 1/π
    fn aircraft() -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
        let a = mat(&[
            &[-0.517, 3.85, 0.150, 4.24],
            &[-9.39, -0.318, -0.523, -4.67],
            &[0.0438, 0.0164, -0.0128, -2.06],
            &[-0.0591, -0.0165, 0.764, -0.986],
        ]);
        let b = mat(&[
            &[-292.0, -182.0],
            &[-598.0, -424.0],
            &[53.7, -31.2],
            &[-38.4, 17.7],
        ]);
        let c = mat(&[
            &[0.000480, -0.0000247, -0.0188, -0.02867],
            &[0.00147, 0.00170, -0.0264, 0.0549],
            &[-0.0222, -0.0213, -0.0372, 0.0687],
        ]);
        (a, b, c)
    }

    /// Residual `AᵀX + XA − (XB + N)R⁻¹(BᵀX + Nᵀ) + Q` in its original
    /// (unreduced) form: `(‖·‖_F, relative as in CareSolution::residual)`.
    fn original_residual_abs_rel(
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        q: &DMatrix<f64>,
        r: &DMatrix<f64>,
        n: Option<&DMatrix<f64>>,
        x: &DMatrix<f64>,
    ) -> (f64, f64) {
        let nn = n
            .cloned()
            .unwrap_or_else(|| DMatrix::zeros(b.nrows(), b.ncols()));
        let xbn = x * b + &nn;
        let rinv = r.clone().try_inverse().unwrap();
        let quad = &xbn * rinv * xbn.transpose();
        let atx = a.transpose() * x;
        let res = (&atx + atx.transpose() - &quad + q).norm();
        (res, res / (q.norm() + 2.0 * atx.norm() + quad.norm()))
    }

    fn original_residual(
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        q: &DMatrix<f64>,
        r: &DMatrix<f64>,
        n: Option<&DMatrix<f64>>,
        x: &DMatrix<f64>,
    ) -> f64 {
        original_residual_abs_rel(a, b, q, r, n, x).1
    }

    fn assert_poles(got: &[Complex64], want: &[(f64, f64)], tol: f64, what: &str) {
        assert_eq!(got.len(), want.len(), "{what}: pole count");
        for (g, &(re, im)) in got.iter().zip(want) {
            let w = Complex64::new(re, im);
            let err = (g - w).norm() / w.norm();
            assert!(
                err <= tol,
                "{what}: pole {g} vs reference {w} (rel err {err:e})"
            );
        }
    }

    /// A draw CI's proptest found (kalman_is_dual_of_care, 2026-12-17): five unstable modes
    /// and one input, ‖X‖ ≈ 1.4e5, the graph basis `[W12; W22 + I]` of the sign function has
    /// rcond 1.2e-5. nalgebra's SVD (with ε tolerance) returned its two smallest singular values
    /// 8 % off, X came out 12 % off and Newton–Kleinman, started from it, left the stabilizing
    /// solution. The least-squares step now uses faer's SVD.
    /// Reference: scipy 1.17.1 `solve_continuous_are(A.T, b, Q, R)`, closed-loop poles.
    #[test]
    fn care_on_a_five_unstable_mode_single_input_draw() {
        let a_cm = [
            1.5384290068267654,
            -0.11363645198284707,
            -0.6664993627039986,
            1.1250257662729506,
            0.8085299230109839,
            1.5790281319141628,
            -1.4187458704567175,
            -1.8008456959410781,
            0.5757008804987955,
            1.7017749446335435,
            -1.7509761934968708,
            -1.8295116213224252,
            0.21345018247926847,
            1.4031644476897105,
            0.381493004797716,
            0.0,
            -1.8767534376416737,
            -1.690954028505983,
            -0.20747448715601424,
            0.43806245702847,
            -0.8541270985075987,
            1.5741378342409935,
            1.5967657980755736,
            -1.6952261288496273,
            -0.4775896096736139,
            -1.2729853664542603,
            1.551123056587495,
            -1.8724900856129836,
            0.45180785714678817,
            -0.6736083292344432,
            -0.3929967747728415,
            -1.1357622052579597,
            1.920094822813727,
            -0.5959247311198679,
            -1.0874850568557837,
            1.2906517051440438,
        ];
        let b_cm = [
            0.33005196976329537,
            -0.05300307296602606,
            1.9042386304536707,
            0.3308093608348909,
            0.9092479710551181,
            0.7267348193595383,
        ];
        let q_cm = [
            0.8940653063395735,
            0.436840321486799,
            0.9477719285333578,
            -0.2243639229136764,
            0.028412359030775013,
            0.840909934033265,
            0.436840321486799,
            3.3401411050224064,
            0.3818104077119667,
            -0.6353662018083935,
            -0.45973799676444377,
            -0.53189782443226,
            0.9477719285333578,
            0.3818104077119667,
            3.227012205132162,
            1.1273720205720288,
            -1.1737964953441073,
            0.7847742142907217,
            -0.2243639229136764,
            -0.6353662018083935,
            1.1273720205720288,
            2.6926241199797527,
            -0.22816401541310108,
            -0.02559770418452817,
            0.028412359030775013,
            -0.45973799676444377,
            -1.1737964953441073,
            -0.22816401541310108,
            2.368126044528025,
            0.24055349605528653,
            0.840909934033265,
            -0.53189782443226,
            0.7847742142907217,
            -0.02559770418452817,
            0.24055349605528653,
            2.23251297363718,
        ];

        let a = DMatrix::from_column_slice(6, 6, &a_cm).transpose();
        let b = DMatrix::from_column_slice(6, 1, &b_cm);
        let q = DMatrix::from_column_slice(6, 6, &q_cm);
        let r = DMatrix::from_element(1, 1, 2.278256675297409);
        let sol = care(&a, &b, &q, &r, None).unwrap();
        let poles = [
            (-3.1868086246594403, 0.0),
            (-2.3029926983336955, -2.1233977091333314),
            (-2.3029926983336955, 2.1233977091333314),
            (-1.5795489448368105, 0.0),
            (-1.4200101025330443, -1.7963707272390617),
            (-1.4200101025330443, 1.7963707272390617),
        ];
        assert_poles(&sol.closed_loop_poles, &poles, 1e-8, "care (scipy)");
        let x_norm_scipy = 143650.2554953041;
        assert!(
            (sol.x.norm() - x_norm_scipy).abs() < 1e-8 * x_norm_scipy,
            "‖X‖ {:e}",
            sol.x.norm()
        );
    }

    struct CareCase {
        name: &'static str,
        /// Where the reference comes from.
        source: &'static str,
        a: DMatrix<f64>,
        b: DMatrix<f64>,
        q: DMatrix<f64>,
        r: DMatrix<f64>,
        n: Option<DMatrix<f64>>,
        x: DMatrix<f64>,
        k: DMatrix<f64>,
        poles: Vec<(f64, f64)>,
        /// Relative tolerance on X, K (Frobenius) and on each pole.
        tol: f64,
    }

    fn care_cases() -> Vec<CareCase> {
        let (a, b, _c) = aircraft();
        let s3 = 3f64.sqrt();
        let s7 = 7f64.sqrt();
        vec![
            CareCase {
                name: "double integrator",
                source: "analytic: X = [√3 1; 1 √3], K = [1 √3]",
                a: mat(&[&[0.0, 1.0], &[0.0, 0.0]]),
                b: mat(&[&[0.0], &[1.0]]),
                q: DMatrix::identity(2, 2),
                r: mat(&[&[1.0]]),
                n: None,
                x: mat(&[&[s3, 1.0], &[1.0, s3]]),
                k: mat(&[&[1.0, s3]]),
                poles: vec![(-s3 / 2.0, -0.5), (-s3 / 2.0, 0.5)],
                tol: 1e-12,
            },
            CareCase {
                name: "unstable scalar",
                source: "analytic: x = a + sqrt(a² + q) for b = r = 1",
                a: mat(&[&[2.0]]),
                b: mat(&[&[1.0]]),
                q: mat(&[&[3.0]]),
                r: mat(&[&[1.0]]),
                n: None,
                x: mat(&[&[2.0 + s7]]),
                k: mat(&[&[2.0 + s7]]),
                poles: vec![(-s7, 0.0)],
                tol: 1e-13,
            },
            CareCase {
                name: "aircraft LQR with cross term",
                source: "scipy 1.17.1 solve_continuous_are(A, B, Q, R, s=N), numpy 2.4.6",
                a: a.clone(),
                b: b.clone(),
                q: DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![1.0, 2.0, 0.5, 0.1])),
                r: mat(&[&[2e-3, 3e-4], &[3e-4, 1e-3]]),
                n: Some(mat(&[
                    &[0.003, -0.006],
                    &[0.0, 0.009],
                    &[-0.003, 0.0],
                    &[0.006, 0.003],
                ])),
                x: mat(&[
                    &[
                        0.28763217618004633,
                        -0.132786297459286,
                        0.29166494465005954,
                        0.29069499228997,
                    ],
                    &[
                        -0.132786297459286,
                        0.06140020373810972,
                        -0.13513791960954108,
                        -0.13494495606134532,
                    ],
                    &[
                        0.29166494465005954,
                        -0.13513791960954108,
                        0.34955865925308793,
                        0.3763808074486026,
                    ],
                    &[
                        0.29069499228997,
                        -0.13494495606134532,
                        0.3763808074486026,
                        0.41886224716561476,
                    ],
                ]),
                k: mat(&[
                    &[
                        -40.406536478004874,
                        -5.131981258542057,
                        -15.581858026645863,
                        -24.97432557991665,
                    ],
                    &[
                        3.8111093628415067,
                        -28.26328345903907,
                        -24.157331313506262,
                        -8.554346655163883,
                    ],
                ]),
                poles: vec![
                    (-25452.542733619433, 0.0),
                    (-1423.0811057624978, 0.0),
                    (-6.81073163502423, 0.0),
                    (-1.6080831869372054, 0.0),
                ],
                // SciPy's own residual here is ~4e-12 absolute on ‖X‖ ≈ 1.
                tol: 1e-8,
            },
            CareCase {
                name: "unstable 3-state with cross term",
                source: "scipy 1.17.1 solve_continuous_are(A, B, Q, R, s=N), numpy 2.4.6",
                a: mat(&[&[0.0, 1.0, 0.0], &[0.0, 0.0, 1.0], &[2.0, -1.0, 0.5]]),
                b: mat(&[&[0.0], &[1.0], &[1.0]]),
                q: DMatrix::identity(3, 3),
                r: mat(&[&[0.5]]),
                n: Some(mat(&[&[0.1], &[0.2], &[0.0]])),
                x: mat(&[
                    &[6.873147756853345, 0.055140228108582975, 1.9356024288838174],
                    &[
                        0.055140228108582975,
                        1.1959210210680322,
                        -0.4123236197570798,
                    ],
                    &[1.9356024288838174, -0.4123236197570798, 1.2592643120552842],
                ]),
                k: mat(&[&[4.1814853139848, 1.9671948026219046, 1.6938813845964087]]),
                poles: vec![
                    (-1.740417088392707, 0.0),
                    (-0.7103295494128042, -1.2223313337854351),
                    (-0.7103295494128042, 1.2223313337854351),
                ],
                tol: 1e-10,
            },
        ]
    }

    #[test]
    fn care_matches_references() {
        for c in care_cases() {
            let what = format!("{} ({})", c.name, c.source);
            let sol = care(&c.a, &c.b, &c.q, &c.r, c.n.as_ref())
                .unwrap_or_else(|e| panic!("{what}: {e}"));
            assert!(
                rel_err(&sol.x, &c.x) <= c.tol,
                "{what}: X rel err {:e}",
                rel_err(&sol.x, &c.x)
            );
            assert!(
                rel_err(&sol.gain, &c.k) <= c.tol,
                "{what}: K rel err {:e}",
                rel_err(&sol.gain, &c.k)
            );
            assert_poles(&sol.closed_loop_poles, &c.poles, c.tol, &what);
            // Rounding floor: the aircraft case has ‖BᵀX‖ ≪ ‖B‖‖X‖ (cheap control).
            assert!(sol.residual < 1e-12, "{what}: residual {:e}", sol.residual);
            let orig = original_residual(&c.a, &c.b, &c.q, &c.r, c.n.as_ref(), &sol.x);
            assert!(orig < 1e-11, "{what}: original-form residual {orig:e}");
            // lqr is the same computation; the warm start from the answer is exact.
            let l = lqr(&c.a, &c.b, &c.q, &c.r, c.n.as_ref()).unwrap();
            assert_eq!(l.x, sol.x);
            let w = care_warm(&c.a, &c.b, &c.q, &c.r, c.n.as_ref(), &c.x).unwrap();
            assert!(
                rel_err(&w.x, &c.x) <= c.tol,
                "{what}: warm X rel err {:e}",
                rel_err(&w.x, &c.x)
            );
        }
    }

    /// Kalman filter of the brief: badly scaled (W ≈ 4e11, CᵀC ≈ 1e-3),
    /// observer poles spanning −0.08 … −21439.
    /// Reference: scipy 1.17.1 `solve_continuous_are(A.T, Cy.T, W, V)`.
    #[test]
    fn kalman_badly_scaled_aircraft() {
        let (a, b, c) = aircraft();
        let cy = c.rows(1, 2).into_owned();
        let w = DMatrix::identity(4, 4) + &b * b.transpose() * 1e6;
        let v = DMatrix::identity(2, 2);
        let sol = kalman(&a, &cy, &w, &v).unwrap();
        // Brief's tolerance is 1e-3 relative; we achieve far better.
        let poles = [
            (-21439.303685239778, 0.0),
            (-4131.38553190734, 0.0),
            (-0.45643050848789835, 0.0),
            (-0.08278462077808034, 0.0),
        ];
        assert_poles(
            &sol.observer_poles,
            &poles,
            1e-3,
            "kalman (brief tolerance)",
        );
        assert_poles(&sol.observer_poles, &poles, 1e-7, "kalman (tight)");
        let p_ref = mat(&[
            &[
                6820129.975754459,
                13572752.699306121,
                -1394666.699028031,
                981518.3496999252,
            ],
            &[
                13572752.699306121,
                28163187.560147572,
                -2337188.1079808697,
                1686291.644297386,
            ],
            &[
                -1394666.699028031,
                -2337188.1079808697,
                886875.9790719186,
                -587320.9431724646,
            ],
            &[
                981518.3496999252,
                1686291.644297386,
                -587320.9431724646,
                391289.45506440493,
            ],
        ]);
        assert!(
            rel_err(&sol.p, &p_ref) < 1e-8,
            "P rel err {:e}",
            rel_err(&sol.p, &p_ref)
        );
        let l_ref = &p_ref * cy.transpose();
        assert!(rel_err(&sol.gain, &l_ref) < 1e-8);
        assert!(sol.residual < 1e-12, "residual {:e}", sol.residual);
        // Independent check of the filter equation A P + P Aᵀ − P Cᵀ V⁻¹ C P + W = 0.
        let ap = &a * &sol.p;
        let pct = &sol.p * cy.transpose();
        let quad = &pct * pct.transpose();
        let res = &ap + ap.transpose() - &quad + &w;
        let rel = res.norm() / (w.norm() + 2.0 * ap.norm() + quad.norm());
        assert!(rel < 1e-12, "filter residual {rel:e}");
        // Warm start from a perturbed covariance converges to the same P.
        let warm = kalman_warm(&a, &cy, &w, &v, &(&sol.p * 1.02)).unwrap();
        assert!(rel_err(&warm.p, &sol.p) < 1e-10);
    }

    #[test]
    fn unstabilizable_is_an_error() {
        // Unstable mode at +1 that B cannot reach.
        let a = mat(&[&[1.0, 0.0], &[0.0, -1.0]]);
        let b = mat(&[&[0.0], &[1.0]]);
        let r = mat(&[&[1.0]]);
        for q in [DMatrix::identity(2, 2), mat(&[&[0.0, 0.0], &[0.0, 1.0]])] {
            let err = care(&a, &b, &q, &r, None).unwrap_err();
            assert!(matches!(err, RiccatiError::NotStabilizable { .. }), "{err}");
            assert!(err.to_string().contains("not stabilizable"), "{err}");
            // The warm start cannot hide it.
            let err = care_warm(&a, &b, &q, &r, None, &DMatrix::identity(2, 2)).unwrap_err();
            assert!(matches!(err, RiccatiError::NotStabilizable { .. }), "{err}");
        }
    }

    #[test]
    fn undetectable_is_reported_as_such_by_the_filter() {
        // Unstable mode at +1 that C cannot see (the dual of the test above).
        let a = mat(&[&[1.0, 0.0], &[0.0, -1.0]]);
        let c = mat(&[&[0.0, 1.0]]);
        let v = mat(&[&[1.0]]);
        let err = kalman(&a, &c, &DMatrix::identity(2, 2), &v).unwrap_err();
        assert!(matches!(err, RiccatiError::NotDetectable { .. }), "{err}");
        assert!(
            err.to_string().contains("(A, C) is not detectable"),
            "{err}"
        );
        assert!(!err.to_string().contains("stabilizable"), "{err}");
        let err = kalman_warm(
            &a,
            &c,
            &DMatrix::identity(2, 2),
            &v,
            &DMatrix::identity(2, 2),
        )
        .unwrap_err();
        assert!(matches!(err, RiccatiError::NotDetectable { .. }), "{err}");
        // A mode on the axis (integrator) that C cannot see.
        let a = mat(&[&[0.0, 0.0], &[0.0, -1.0]]);
        let err = kalman(&a, &c, &DMatrix::identity(2, 2), &v).unwrap_err();
        assert!(
            matches!(
                err,
                RiccatiError::FilterHamiltonianImaginaryAxis { .. }
                    | RiccatiError::NotDetectable { .. }
            ),
            "{err}"
        );
        assert!(
            err.to_string().contains("(A, C) is not detectable"),
            "{err}"
        );
    }

    #[test]
    fn imaginary_axis_hamiltonian_is_an_error() {
        let r = mat(&[&[1.0]]);
        // Integrator that Q does not see: X = 0 leaves the pole at 0.
        let err = care(&mat(&[&[0.0]]), &mat(&[&[1.0]]), &mat(&[&[0.0]]), &r, None).unwrap_err();
        assert!(
            matches!(err, RiccatiError::HamiltonianImaginaryAxis { .. }),
            "{err}"
        );
        // Undamped oscillator, unobserved by Q = 0: Hamiltonian eigenvalues ±i.
        let a = mat(&[&[0.0, 1.0], &[-1.0, 0.0]]);
        let b = mat(&[&[0.0], &[1.0]]);
        let err = care(&a, &b, &DMatrix::zeros(2, 2), &r, None).unwrap_err();
        match err {
            RiccatiError::HamiltonianImaginaryAxis { eigenvalue, .. } => {
                assert!((eigenvalue.im.abs() - 1.0).abs() < 1e-6, "{eigenvalue}")
            }
            e => panic!("unexpected {e}"),
        }
        // Same oscillator with no input at all.
        let err = care(
            &a,
            &DMatrix::zeros(2, 1),
            &DMatrix::identity(2, 2),
            &r,
            None,
        )
        .unwrap_err();
        assert!(
            matches!(err, RiccatiError::HamiltonianImaginaryAxis { .. }),
            "{err}"
        );
    }

    #[test]
    fn weight_errors() {
        let a = mat(&[&[0.0, 1.0], &[0.0, 0.0]]);
        let b = DMatrix::identity(2, 2);
        let q = DMatrix::identity(2, 2);
        let indefinite = mat(&[&[1.0, 2.0], &[2.0, 1.0]]);
        match care(&a, &b, &q, &indefinite, None).unwrap_err() {
            RiccatiError::NotPositiveDefinite {
                matrix,
                min_eigenvalue,
            } => {
                assert_eq!(matrix, "R");
                assert!((min_eigenvalue + 1.0).abs() < 1e-12);
            }
            e => panic!("unexpected {e}"),
        }
        let singular = mat(&[&[1.0, 0.0], &[0.0, 0.0]]);
        assert!(matches!(
            care(&a, &b, &q, &singular, None),
            Err(RiccatiError::NotPositiveDefinite { matrix: "R", .. })
        ));
        let asym = mat(&[&[1.0, 0.5], &[0.0, 1.0]]);
        assert!(matches!(
            care(&a, &b, &q, &asym, None),
            Err(RiccatiError::NotSymmetric { matrix: "R", .. })
        ));
        assert!(matches!(
            care(&a, &b, &asym, &q, None),
            Err(RiccatiError::NotSymmetric { matrix: "Q", .. })
        ));
        let c = mat(&[&[1.0, 0.0]]);
        assert!(matches!(
            kalman(&a, &c, &q, &mat(&[&[-1.0]])),
            Err(RiccatiError::NotPositiveDefinite { matrix: "V", .. })
        ));
        let mut nan = a.clone();
        nan[(0, 1)] = f64::NAN;
        assert_eq!(
            care(&nan, &b, &q, &q, None).unwrap_err(),
            RiccatiError::NonFinite { what: "A" }
        );
        assert_eq!(
            kalman(&nan, &c, &q, &mat(&[&[1.0]])).unwrap_err(),
            RiccatiError::NonFinite { what: "A" }
        );
        let mut inf = q.clone();
        inf[(1, 1)] = f64::INFINITY;
        assert_eq!(
            care(&a, &b, &inf, &q, None).unwrap_err(),
            RiccatiError::NonFinite { what: "Q" }
        );
    }

    #[test]
    fn dimension_errors() {
        let (a, b, c) = aircraft();
        let q = DMatrix::identity(4, 4);
        let r = DMatrix::identity(2, 2);
        type Case = (
            Result<CareSolution, RiccatiError>,
            &'static str,
            (usize, usize),
            (usize, usize),
        );
        let cases: Vec<Case> = vec![
            (
                care(&a.rows(0, 3).into_owned(), &b, &q, &r, None),
                "A",
                (3, 3),
                (3, 4),
            ),
            (
                care(&a, &b.rows(0, 3).into_owned(), &q, &r, None),
                "B",
                (4, 2),
                (3, 2),
            ),
            (
                care(&a, &b, &DMatrix::identity(3, 3), &r, None),
                "Q",
                (4, 4),
                (3, 3),
            ),
            (
                care(&a, &b, &q, &DMatrix::identity(3, 3), None),
                "R",
                (2, 2),
                (3, 3),
            ),
            (
                care(&a, &b, &q, &r, Some(&DMatrix::zeros(2, 4))),
                "N",
                (4, 2),
                (2, 4),
            ),
            (
                care_warm(&a, &b, &q, &r, None, &DMatrix::zeros(3, 3)),
                "X0",
                (4, 4),
                (3, 3),
            ),
        ];
        for (res, matrix, expected, actual) in cases {
            assert_eq!(
                res.unwrap_err(),
                RiccatiError::DimensionMismatch {
                    matrix,
                    expected,
                    actual
                }
            );
        }
        assert_eq!(
            kalman(&a, &c.transpose(), &q, &DMatrix::identity(3, 3)).unwrap_err(),
            RiccatiError::DimensionMismatch {
                matrix: "C",
                expected: (4, 4),
                actual: (4, 3)
            }
        );
        assert_eq!(
            kalman(&a, &c, &q, &r).unwrap_err(),
            RiccatiError::DimensionMismatch {
                matrix: "V",
                expected: (3, 3),
                actual: (2, 2)
            }
        );
        assert!(matches!(
            care(
                &DMatrix::zeros(0, 0),
                &DMatrix::zeros(0, 1),
                &DMatrix::zeros(0, 0),
                &mat(&[&[1.0]]),
                None
            ),
            Err(RiccatiError::Empty { .. })
        ));
        assert!(matches!(
            care(&a, &DMatrix::zeros(4, 0), &q, &DMatrix::zeros(0, 0), None),
            Err(RiccatiError::Empty { .. })
        ));
        assert!(matches!(
            lyapunov(&DMatrix::identity(2, 2), &DMatrix::identity(3, 3)),
            Err(RiccatiError::DimensionMismatch { matrix: "S", .. })
        ));
    }

    #[test]
    fn lyapunov_solves_and_detects_singularity() {
        // Fᵀ X + X F + S = 0 with F = −I, S = 2I: X = I.
        let x = lyapunov(
            &(-DMatrix::<f64>::identity(3, 3)),
            &(DMatrix::identity(3, 3) * 2.0),
        )
        .unwrap();
        assert!(rel_err(&x, &DMatrix::identity(3, 3)) < 1e-15);
        let (a, _, c) = aircraft();
        let s = c.transpose() * &c;
        let x = lyapunov(&a, &s).unwrap();
        let res = a.transpose() * &x + &x * &a + &s;
        assert!(res.norm() < 1e-12 * s.norm(), "{:e}", res.norm());
        assert_eq!(x, x.transpose());
        assert!(matches!(
            lyapunov(&mat(&[&[0.0]]), &mat(&[&[1.0]])),
            Err(RiccatiError::LyapunovSingular { .. })
        ));
        // λ = ±1: λ1 + λ2 = 0.
        assert!(matches!(
            lyapunov(&mat(&[&[1.0, 0.0], &[0.0, -1.0]]), &DMatrix::identity(2, 2)),
            Err(RiccatiError::LyapunovSingular { .. })
        ));
        assert!(matches!(
            lyapunov(&DMatrix::identity(2, 2), &mat(&[&[1.0, 1.0], &[0.0, 1.0]])),
            Err(RiccatiError::NotSymmetric { matrix: "S", .. })
        ));
    }

    #[test]
    fn warm_start_falls_back() {
        let (a, b, _) = aircraft();
        let q = DMatrix::identity(4, 4);
        let r = DMatrix::identity(2, 2);
        let cold = care(&a, &b, &q, &r, None).unwrap();
        // Unstable plant: X0 = 0 is not stabilizing; −X is an anti-stabilizing guess.
        let a_unstable = &a + DMatrix::identity(4, 4) * 2.0;
        let cold_u = care(&a_unstable, &b, &q, &r, None).unwrap();
        for x0 in [
            DMatrix::zeros(4, 4),
            -&cold_u.x * 3.0,
            DMatrix::from_element(4, 4, f64::NAN),
        ] {
            let w = care_warm(&a_unstable, &b, &q, &r, None, &x0).unwrap();
            assert!(rel_err(&w.x, &cold_u.x) < 1e-10);
            assert!(w.closed_loop_poles.iter().all(|p| p.re < 0.0));
        }
        let w = care_warm(&a, &b, &q, &r, None, &(&cold.x * 1.5)).unwrap();
        assert!(rel_err(&w.x, &cold.x) < 1e-10);
    }

    #[test]
    fn eigenvalues_match_nalgebra_schur() {
        let (a, b, c) = aircraft();
        let mats = [
            a.clone(),
            &a - &b * mat(&[&[1.0, 0.0, 0.0, 2.0], &[0.0, 3.0, -1.0, 0.0]]) * 0.01,
            c.transpose() * &c,
            mat(&[&[0.0, 1.0], &[-1.0, 0.0]]),
            mat(&[&[3.0]]),
            DMatrix::zeros(3, 3),
            mat(&[&[1.0, 1e6], &[1e-6, 1.0]]),
        ];
        for m in mats {
            let ours = eigenvalues(&m).unwrap();
            let mut theirs: Vec<Complex64> = m.complex_eigenvalues().iter().copied().collect();
            theirs.sort_by(|x, y| x.re.total_cmp(&y.re).then(x.im.total_cmp(&y.im)));
            let scale = m.norm().max(1.0);
            for (o, t) in ours.iter().zip(&theirs) {
                assert!((o - t).norm() < 1e-10 * scale, "{o} vs {t} for {m}");
            }
        }
    }

    /// Eigenvalues by nalgebra's real Schur with a sweep limit (`complex_eigenvalues()` has
    /// none and cycled for minutes on one random draw in a 60 000-case run); a NaN when it does
    /// not converge, which fails any `re < 0` check and makes `pbh_margin` reject the draw.
    fn bounded_eigenvalues(a: &DMatrix<f64>) -> Vec<Complex64> {
        match nalgebra::Schur::try_new(a.clone(), f64::EPSILON, 3000) {
            Some(s) => s.complex_eigenvalues().iter().copied().collect(),
            None => vec![Complex64::new(f64::NAN, f64::NAN)],
        }
    }

    /// Stabilizability margin: min over eigenvalues λ of A with Re λ ≥ −0.2 of
    /// σ_min([A − λI, B]) (PBH test; zero iff a mode near the axis or unstable
    /// is uncontrollable).
    fn pbh_margin(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
        let n = a.nrows();
        let mut margin = f64::INFINITY;
        let eigs = bounded_eigenvalues(a);
        if eigs.iter().any(|l| l.re.is_nan()) {
            return 0.0;
        }
        for lam in eigs.iter().filter(|l| l.re >= -0.2) {
            let m = DMatrix::from_fn(n, n + b.ncols(), |i, j| {
                if j < n {
                    Complex64::new(a[(i, j)], 0.0)
                        - if i == j {
                            *lam
                        } else {
                            Complex64::new(0.0, 0.0)
                        }
                } else {
                    Complex64::new(b[(i, j - n)], 0.0)
                }
            });
            let sv = super::super::linalg::singular_values_complex(&m).unwrap();
            margin = margin.min(sv.last().copied().unwrap_or(0.0));
        }
        margin
    }

    /// Random problem: A, B arbitrary; joint weight [Q N; Nᵀ R] = LLᵀ + 0.1 I ≻ 0.
    type Problem = (
        DMatrix<f64>,
        DMatrix<f64>,
        DMatrix<f64>,
        DMatrix<f64>,
        Option<DMatrix<f64>>,
    );

    fn random_problem() -> impl Strategy<Value = Problem> {
        (1usize..=6, 1usize..=3).prop_flat_map(|(n, m)| {
            (
                prop::collection::vec(-2.0f64..2.0, n * n),
                prop::collection::vec(-2.0f64..2.0, n * m),
                prop::collection::vec(-1.0f64..1.0, (n + m) * (n + m)),
                any::<bool>(),
            )
                .prop_map(move |(av, bv, lv, cross)| {
                    let a = DMatrix::from_vec(n, n, av);
                    let b = DMatrix::from_vec(n, m, bv);
                    let l = DMatrix::from_vec(n + m, n + m, lv);
                    let joint = &l * l.transpose() + DMatrix::identity(n + m, n + m) * 0.1;
                    let q = joint.view((0, 0), (n, n)).into_owned();
                    let r = joint.view((n, n), (m, m)).into_owned();
                    let nx = cross.then(|| joint.view((0, n), (n, m)).into_owned());
                    (a, b, q, r, nx)
                })
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig {
            cases: 256,
            failure_persistence: None,
            ..ProptestConfig::default()
        })]

        #[test]
        fn care_properties((a, b, q, r, nx) in random_problem(), bump in 0.0f64..0.2) {
            // Stabilizable with a margin (rejects ~1.5% of draws: nearly
            // uncontrollable systems whose X is ill-conditioned, ‖X‖ ~ 1e9).
            prop_assume!(pbh_margin(&a, &b) >= 0.05);
            let sol = care(&a, &b, &q, &r, nx.as_ref()).map_err(|e| TestCaseError::fail(e.to_string()))?;
            prop_assert!(sol.residual < 1e-9, "residual {:e}", sol.residual);
            let orig = original_residual(&a, &b, &q, &r, nx.as_ref(), &sol.x);
            prop_assert!(orig < 1e-9, "original-form residual {:e}", orig);
            prop_assert_eq!(&sol.x, &sol.x.transpose());
            let min_eig = sol.x.clone().symmetric_eigenvalues().min();
            prop_assert!(min_eig >= -1e-10 * sol.x.norm(), "min eig {:e}", min_eig);
            prop_assert!(sol.closed_loop_poles.iter().all(|p| p.re < 0.0));
            let cl = &a - &b * &sol.gain;
            prop_assert!(bounded_eigenvalues(&cl).iter().all(|p| p.re < 0.0));
            // Gain formula.
            let nn = nx.clone().unwrap_or_else(|| DMatrix::zeros(b.nrows(), b.ncols()));
            let k = r.clone().cholesky().unwrap().solve(&(b.transpose() * &sol.x + nn.transpose()));
            prop_assert!(rel_err(&sol.gain, &k) < 1e-9);

            // Warm start from the solution of a neighbouring problem
            // (Q + δ·diag Q keeps the joint weight positive definite).
            let q_near = &q + DMatrix::from_diagonal(&q.diagonal()) * bump;
            let near = care(&a, &b, &q_near, &r, nx.as_ref()).map_err(|e| TestCaseError::fail(e.to_string()))?;
            let warm = care_warm(&a, &b, &q, &r, nx.as_ref(), &near.x).map_err(|e| TestCaseError::fail(e.to_string()))?;
            prop_assert!(warm.residual < 1e-9);
            // Equal up to the conditioning of the problem: to first order
            // ‖δX‖ ≤ ‖Ω⁻¹‖·‖δℛ‖ with Ω(Z) = FᵀZ + ZF, F = A − BK, and
            // ‖Ω⁻¹‖₂ = ‖Ω⁻¹(I)‖₂ for Hurwitz F (Ω⁻¹ is a positive map).
            // For well-conditioned draws this is the 1e-9·‖X‖ term.
            let sens = lyapunov(&cl, &DMatrix::identity(a.nrows(), a.nrows())).unwrap().symmetric_eigenvalues().amax();
            let res_c = original_residual_abs_rel(&a, &b, &q, &r, nx.as_ref(), &sol.x).0;
            let res_w = original_residual_abs_rel(&a, &b, &q, &r, nx.as_ref(), &warm.x).0;
            let tol = 1e-9 * sol.x.norm() + 10.0 * sens * (res_c + res_w);
            let diff = (&warm.x - &sol.x).norm();
            prop_assert!(diff <= tol, "warm vs cold {:e} > tol {:e} (rel {:e})", diff, tol, rel_err(&warm.x, &sol.x));
        }

        #[test]
        fn kalman_is_dual_of_care((a, b, q, r, _nx) in random_problem()) {
            prop_assume!(pbh_margin(&a.transpose(), &b) >= 0.05);
            let c = b.transpose();
            let k = kalman(&a, &c, &q, &r).map_err(|e| TestCaseError::fail(e.to_string()))?;
            let d = care(&a.transpose(), &b, &q, &r, None).map_err(|e| TestCaseError::fail(e.to_string()))?;
            prop_assert_eq!(&k.p, &d.x);
            prop_assert_eq!(&k.gain, &d.gain.transpose());
            prop_assert!(k.observer_poles.iter().all(|p| p.re < 0.0));
        }

        #[test]
        fn eigenvalues_random((a, _b, _q, _r, _nx) in random_problem()) {
            let ours = eigenvalues(&a).map_err(|e| TestCaseError::fail(e.to_string()))?;
            // Each of ours is an eigenvalue: σ_min(A − λI) small.
            for o in &ours {
                let shifted = a.map(|v| Complex64::new(v, 0.0)) - DMatrix::<Complex64>::identity(a.nrows(), a.nrows()) * *o;
                let smin = *super::super::linalg::singular_values_complex(&shifted).unwrap().last().unwrap();
                prop_assert!(smin < 1e-9 * a.norm().max(1.0), "{} not an eigenvalue (σmin {:e})", o, smin);
            }
            let sum_ours: Complex64 = ours.iter().sum();
            // …and together they are all of them: their sum is the trace.
            let trace = Complex64::new(a.trace(), 0.0);
            prop_assert!((sum_ours - trace).norm() < 1e-10 * a.norm().max(1.0));
        }
    }
}
