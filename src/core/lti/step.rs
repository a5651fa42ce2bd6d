//! Step responses by exact (zero-order-hold) discretization.
//!
//! `[Φ Γ; 0 I] = exp([A B; 0 0]·Δt)` (Van Loan, *IEEE TAC* 23, 1978), computed with nalgebra's
//! scaled-and-squared Padé matrix exponential; then `x_{k+1} = Φx_k + Γu`, `y_k = Cx_k + Du`,
//! which is exact at the samples for a step input.

use nalgebra::{DMatrix, DVector};

use super::statespace::StateSpace;
use crate::core::error::{numerical, CoreResult};

/// Responses of every output to a unit step on one input.
#[derive(Clone, Debug, PartialEq)]
pub struct StepResponse {
    /// Sample times (s).
    pub time_s: Vec<f64>,
    /// `outputs[i][k]`: output i at `time_s[k]` (units of the output per unit input).
    pub outputs: Vec<Vec<f64>>,
}

/// The unit-step response of `sys` from input `input` over `[0, t_final_s]` with step `dt_s`.
pub fn step_response(
    sys: &StateSpace,
    input: usize,
    t_final_s: f64,
    dt_s: f64,
) -> CoreResult<StepResponse> {
    if input >= sys.n_inputs() {
        return Err(numerical(
            "step response",
            format!("input {input} does not exist"),
        ));
    }
    if !(dt_s > 0.0 && t_final_s > 0.0 && t_final_s / dt_s < 1e6) {
        return Err(numerical(
            "step response",
            format!("invalid time grid: t_final {t_final_s} s, dt {dt_s} s"),
        ));
    }
    let n = sys.n_states();
    let mut aug = DMatrix::<f64>::zeros(n + 1, n + 1);
    aug.view_mut((0, 0), (n, n)).copy_from(&(&sys.a * dt_s));
    for i in 0..n {
        aug[(i, n)] = sys.b[(i, input)] * dt_s;
    }
    let e = aug.exp();
    if e.iter().any(|v| !v.is_finite()) {
        return Err(numerical("step response (matrix exponential)", "overflow"));
    }
    let phi = e.view((0, 0), (n, n)).into_owned();
    let gamma = e.view((0, n), (n, 1)).into_owned();
    let steps = (t_final_s / dt_s).round() as usize;
    let p = sys.n_outputs();
    let mut x = DVector::<f64>::zeros(n);
    let mut time_s = Vec::with_capacity(steps + 1);
    let mut outputs = vec![Vec::with_capacity(steps + 1); p];
    for k in 0..=steps {
        time_s.push(k as f64 * dt_s);
        let y = &sys.c * &x;
        for i in 0..p {
            outputs[i].push(y[i] + sys.d[(i, input)]);
        }
        x = &phi * &x + &gamma;
    }
    Ok(StepResponse { time_s, outputs })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_order_step_is_exact() {
        let sys = StateSpace::new(
            DMatrix::from_element(1, 1, -2.0),
            DMatrix::from_element(1, 1, 2.0),
            DMatrix::from_element(1, 1, 1.0),
            None,
        )
        .unwrap();
        let r = step_response(&sys, 0, 3.0, 0.1).unwrap();
        for (t, y) in r.time_s.iter().zip(&r.outputs[0]) {
            assert!((y - (1.0 - (-2.0 * t).exp())).abs() < 1e-12);
        }
    }
}
