//! Typed errors of the compute core.
//!
//! Every failure names what failed and why: the numerical method (`method`), the parameter
//! (`name`) or the model field. User input never causes a panic; it produces one of these.

use super::lti::riccati::RiccatiError;

/// Errors of the compute core.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CoreError {
    /// A numerical method failed (did not converge, met a singular matrix, …).
    #[error("{method} failed: {reason}")]
    Numerical {
        /// The numerical method, e.g. "real Schur (eigenvalues)".
        method: &'static str,
        /// Why it failed, with the offending numbers.
        reason: String,
    },
    /// A user parameter is out of its admissible range.
    #[error("invalid parameter {name} = {value}: {reason}")]
    InvalidParameter {
        /// The parameter's name (e.g. `ρ`, `model wn`).
        name: String,
        /// The value given.
        value: String,
        /// Why it is not admissible.
        reason: String,
    },
    /// Matrices of incompatible shape.
    #[error("dimension mismatch in {what}: expected {expected}, got {got}")]
    Dimension {
        /// Which matrix or operation.
        what: String,
        /// The expected shape.
        expected: String,
        /// The actual shape.
        got: String,
    },
    /// The nominal closed loop is unstable, so the robustness test does not apply.
    #[error("the nominal closed loop is unstable (pole {pole_re:.6} {pole_im:+.6}j): {context}")]
    UnstableClosedLoop {
        /// Real part of the rightmost closed-loop pole.
        pole_re: f64,
        /// Imaginary part of that pole.
        pole_im: f64,
        /// Which loop.
        context: String,
    },
    /// Riccati / LQR / Kalman failure.
    #[error(transparent)]
    Riccati(#[from] RiccatiError),
    /// A design input out of its range, with the field named
    /// ([`DesignInputs::validate`](super::design::inputs::DesignInputs::validate)).
    #[error(transparent)]
    Input(#[from] super::design::inputs::InputError),
}

/// Result alias of the core.
pub type CoreResult<T> = Result<T, CoreError>;

/// Shorthand for a [`CoreError::Numerical`].
pub fn numerical(method: &'static str, reason: impl Into<String>) -> CoreError {
    CoreError::Numerical {
        method,
        reason: reason.into(),
    }
}
