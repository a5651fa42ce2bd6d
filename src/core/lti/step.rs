//! Step responses by exact (zero-order-hold) discretization.
//!
//! `[Φ Γ; 0 I] = exp([A B; 0 0]·Δt)` (Van Loan, *IEEE TAC* 23, 1978), computed with nalgebra's
//! scaled-and-squared Padé matrix exponential; then `x_{k+1} = Φx_k + Γu`, `y_k = Cx_k + Du`,
//! which is exact at the samples for a step input.
//!
//! Above [`MODAL_STEP_MIN_STATES`] states, [`step_response_with`] takes the response from the
//! modal form `G(s) = D + Σₖ Rₖ/(s − λₖ)` of a [`FreqEvaluator`] that already has one (built
//! for the Bode plots): `y(t) = D + Σₖ Rₖ·(e^{λₖt} − 1)/λₖ`, sampled by the recurrence
//! `zₖ ← e^{λₖΔt}zₖ + (e^{λₖΔt} − 1)/λₖ` — O(n·p) per sample instead of Φ's O(n²), and no
//! matrix exponential. The modal form was accepted against the Hessenberg evaluation at every
//! mode's natural frequency ([`crate::core::lti::statespace::MODAL_TOL`]); the step also
//! checks the first Markov parameter `Σₖ Rₖ = CB` (the response's initial slope, where the
//! fastest modes act) to [`MODAL_STEP_TOL`], and falls back to Φ otherwise.
//!
//! [`step_info`] reads the step characteristics off the samples with python-control's
//! definitions (`control.step_info`, timeresp.py): rise time 10 % → 90 % of the steady
//! state, settling time to within 2 % of it, overshoot in % of it, peak |y|.

use nalgebra::{DMatrix, DVector};

use super::linalg::{conjugate_terms, C64};
use super::statespace::{FreqEvaluator, StateSpace};
use crate::core::error::{numerical, CoreResult};

/// Systems of more states than this take their step response from a modal form when one is
/// given ([`step_response_with`]); at or below it Φ is cheap and the paper's loops keep the
/// path their numbers were reproduced with.
pub const MODAL_STEP_MIN_STATES: usize = 12;

/// Accepted `max_i |Σₖ Rₖ,ᵢ − (CB)ᵢ| ≤ MODAL_STEP_TOL · max_i Σₖ |Rₖ,ᵢ|` (the first Markov
/// parameter against the sum of the residues' moduli, which bounds the cancellation in the sum)
/// for the modal step response.
pub const MODAL_STEP_TOL: f64 = 1e-9;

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
    check_step_args(sys, input, t_final_s, dt_s)?;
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

/// The arguments of a step response: an existing input and a time grid of < 10⁶ samples.
fn check_step_args(sys: &StateSpace, input: usize, t_final_s: f64, dt_s: f64) -> CoreResult<()> {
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
    Ok(())
}

/// [`step_response`] of `sys`, from the modal form of `ev` (an evaluator of `sys`) when `sys`
/// has more than [`MODAL_STEP_MIN_STATES`] states and `ev` has a modal form that passes the
/// Markov check (module docs); by Φ otherwise. The same samples either way, to the modal
/// form's accuracy (unit tests: 2.5e-13 of the peak on a 42-state flexible system; the
/// 96-state model's closed loops within 1e-7 of Φ over 60 s).
pub fn step_response_with(
    sys: &StateSpace,
    ev: &FreqEvaluator,
    input: usize,
    t_final_s: f64,
    dt_s: f64,
) -> CoreResult<StepResponse> {
    check_step_args(sys, input, t_final_s, dt_s)?;
    if sys.n_states() > MODAL_STEP_MIN_STATES {
        if let Some(r) = modal_step(sys, ev, input, t_final_s, dt_s) {
            return Ok(r);
        }
    }
    step_response(sys, input, t_final_s, dt_s)
}

/// `e^z − 1` without the cancellation of `exp(z) − 1` for small |z|.
fn exp_m1(z: C64) -> C64 {
    let (s, c) = z.im.sin_cos();
    let half = (0.5 * z.im).sin();
    C64::new(z.re.exp_m1() * c - 2.0 * half * half, z.re.exp() * s)
}

/// The modal step response (module docs); `None` without a modal form, when `ev` is not of
/// `sys`'s shape, when the Markov check fails or a sample is not finite.
fn modal_step(
    sys: &StateSpace,
    ev: &FreqEvaluator,
    input: usize,
    t_final_s: f64,
    dt_s: f64,
) -> Option<StepResponse> {
    let (lambda, res) = ev.modal_form()?;
    let (n, p, m) = (sys.n_states(), sys.n_outputs(), sys.n_inputs());
    if lambda.len() != n || ev.n_outputs() != p || ev.n_inputs() != m || res.len() != n * p * m {
        return None;
    }
    // Terms: a real pole, or a conjugate pair folded into twice the real part of one.
    let (mut lam, mut r) = (Vec::with_capacity(n), Vec::with_capacity(n * p));
    for (k, pair) in conjugate_terms(lambda) {
        let w = if pair { 2.0 } else { 1.0 };
        lam.push(lambda[k]);
        r.extend((0..p).map(|i| res[k * p * m + input * p + i] * w));
    }
    // The first Markov parameter: Σ Re Rₖ = CB.
    let cb = &sys.c * sys.b.column(input);
    let (mut err, mut scale) = (0.0f64, 0.0f64);
    for i in 0..p {
        let (sum, abs) = (0..lam.len()).fold((0.0, 0.0), |(s, a), t| {
            let v = r[t * p + i];
            (s + v.re, a + v.norm())
        });
        err = err.max((sum - cb[i]).abs());
        scale = scale.max(abs);
    }
    if err.is_nan() || err > MODAL_STEP_TOL * scale {
        return None;
    }
    let mu: Vec<C64> = lam.iter().map(|l| (l * dt_s).exp()).collect();
    let gain: Vec<C64> = lam
        .iter()
        .map(|l| {
            if l.norm() == 0.0 {
                C64::new(dt_s, 0.0)
            } else {
                exp_m1(l * dt_s) / l
            }
        })
        .collect();
    let steps = (t_final_s / dt_s).round() as usize;
    let mut time_s = Vec::with_capacity(steps + 1);
    let mut outputs = vec![Vec::with_capacity(steps + 1); p];
    let mut z = vec![C64::new(0.0, 0.0); lam.len()];
    let mut y = vec![0.0; p];
    for k in 0..=steps {
        time_s.push(k as f64 * dt_s);
        y.iter_mut()
            .enumerate()
            .for_each(|(i, v)| *v = sys.d[(i, input)]);
        for (t, zt) in z.iter().enumerate() {
            for (v, rt) in y.iter_mut().zip(&r[t * p..(t + 1) * p]) {
                *v += rt.re * zt.re - rt.im * zt.im;
            }
        }
        for (out, v) in outputs.iter_mut().zip(&y) {
            out.push(*v);
        }
        for ((zt, mt), gt) in z.iter_mut().zip(&mu).zip(&gain) {
            *zt = mt * *zt + gt;
        }
    }
    let finite = outputs.iter().flatten().all(|v| v.is_finite());
    finite.then_some(StepResponse { time_s, outputs })
}

/// Step characteristics of one response (python-control's `step_info` definitions).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepInfo {
    /// The steady-state value (the DC gain, given).
    pub steady_state: f64,
    /// Time from the first sample at 10 % of the steady state to the first at 90 % (s);
    /// `None` when the response never gets there.
    pub rise_time_s: Option<f64>,
    /// Time after which the response stays within 2 % of the steady state (s); `None` when
    /// it is still outside at the last sample.
    pub settling_time_s: Option<f64>,
    /// Overshoot in % of the steady state (0 without overshoot).
    pub overshoot_pct: f64,
    /// The largest |y|.
    pub peak: f64,
    /// Its time (s).
    pub peak_time_s: f64,
}

/// The rise-time limits (fractions of the steady state) and the settling band.
pub const RISE_TIME_LIMITS: (f64, f64) = (0.1, 0.9);
/// The settling band (fraction of the steady state).
pub const SETTLING_THRESHOLD: f64 = 0.02;

/// The step characteristics of `y` sampled at `time_s` with steady state `y_final` (e.g. the
/// DC gain); `None` when `y_final` is zero or not finite (no steady state to refer to) or
/// the samples are empty.
pub fn step_info(time_s: &[f64], y: &[f64], y_final: f64) -> Option<StepInfo> {
    let n = time_s.len().min(y.len());
    if n == 0 || !y_final.is_finite() || y_final == 0.0 {
        return None;
    }
    let (t, y) = (&time_s[..n], &y[..n]);
    let sgn = y_final.signum();
    let first = |f: &dyn Fn(f64) -> bool| y.iter().position(|v| f(*v));
    let lo = first(&|v| sgn * (v - RISE_TIME_LIMITS.0 * y_final) >= 0.0);
    let hi = first(&|v| sgn * v >= sgn * RISE_TIME_LIMITS.1 * y_final);
    let rise_time_s = match (lo, hi) {
        (Some(a), Some(b)) => Some(t[b] - t[a]),
        _ => None,
    };
    let outside = y
        .iter()
        .rposition(|v| (v / y_final - 1.0).abs() >= SETTLING_THRESHOLD);
    let settling_time_s = match outside {
        None => Some(0.0),
        Some(k) if k + 1 < n => Some(t[k + 1] - t[0]),
        Some(_) => None,
    };
    let y_os = y.iter().map(|v| sgn * v).fold(f64::NEG_INFINITY, f64::max);
    let dy = y_os.abs() - y_final.abs();
    let overshoot_pct = if dy > 0.0 {
        (100.0 * dy / y_final).abs()
    } else {
        0.0
    };
    let (k_peak, peak) =
        y.iter()
            .map(|v| v.abs())
            .enumerate()
            .fold(
                (0, f64::NEG_INFINITY),
                |b, (k, v)| if v > b.1 { (k, v) } else { b },
            );
    Some(StepInfo {
        steady_state: y_final,
        rise_time_s,
        settling_time_s,
        overshoot_pct,
        peak,
        peak_time_s: t[k_peak],
    })
}

/// The DC gain `D − C A⁻¹ B` from input `input` to every output; `None` when A is singular
/// (a pole at the origin: no steady state).
pub fn dc_gain(sys: &StateSpace, input: usize) -> Option<Vec<f64>> {
    if input >= sys.n_inputs() {
        return None;
    }
    let lu = sys.a.clone().lu();
    let b = sys.b.column(input).into_owned();
    let x = lu.solve(&b)?;
    if x.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let y = &sys.c * &x;
    Some(
        (0..sys.n_outputs())
            .map(|i| sys.d[(i, input)] - y[i])
            .collect(),
    )
}

/// The step characteristics of every output of `resp` (a unit step on `input` of `sys`),
/// each referred to its DC gain; `None` for an output without a steady state.
pub fn step_infos(sys: &StateSpace, input: usize, resp: &StepResponse) -> Vec<Option<StepInfo>> {
    let dc = dc_gain(sys, input);
    resp.outputs
        .iter()
        .enumerate()
        .map(|(i, y)| {
            let y_final = dc.as_ref().and_then(|d| d.get(i).copied())?;
            step_info(&resp.time_s, y, y_final)
        })
        .collect()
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

    /// A deterministic test system of `modes` lightly damped modes (0.4 … 900 rad/s,
    /// ζ 0.002 … 0.3), a stable and an unstable real pole, in a non-orthogonal basis,
    /// 2 inputs, 3 outputs, D ≠ 0.
    fn flexible(modes: usize) -> StateSpace {
        let n = 2 * modes + 2;
        let mut seed = 12345u64;
        let mut rnd = move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        let mut a = DMatrix::<f64>::zeros(n, n);
        for k in 0..modes {
            let f = k as f64 / (modes - 1).max(1) as f64;
            let wn = 0.4 * (900.0f64 / 0.4).powf(f);
            let zeta = 0.002 + 0.298 * (1.0 - f).powi(2);
            let (i, j) = (2 * k, 2 * k + 1);
            // The real normal form [σ ω; −ω σ] of the pair σ ± jω.
            let (sigma, wd) = (-zeta * wn, wn * (1.0 - zeta * zeta).sqrt());
            a[(i, i)] = sigma;
            a[(j, j)] = sigma;
            a[(i, j)] = wd;
            a[(j, i)] = -wd;
        }
        a[(n - 2, n - 2)] = -3.0; // a real pole
        a[(n - 1, n - 1)] = 0.05; // unstable
        let t = DMatrix::from_fn(n, n, |i, j| if i == j { 1.0 } else { 0.2 * rnd() });
        let ti = t.clone().try_inverse().expect("T invertible");
        let b = DMatrix::from_fn(n, 2, |_, _| rnd());
        let c = DMatrix::from_fn(3, n, |_, _| rnd());
        let d = DMatrix::from_fn(3, 2, |_, _| 0.1 * rnd());
        StateSpace::new(&t * a * &ti, &t * b, c * &ti, Some(d)).expect("system")
    }

    fn max_diff(a: &StepResponse, b: &StepResponse) -> (f64, f64) {
        assert_eq!(a.time_s, b.time_s);
        let mut d = 0.0f64;
        let mut peak = 0.0f64;
        for (ya, yb) in a.outputs.iter().zip(&b.outputs) {
            for (x, y) in ya.iter().zip(yb) {
                d = d.max((x - y).abs());
                peak = peak.max(y.abs());
            }
        }
        (d, peak)
    }

    /// The modal recurrence against Φ on a 42-state flexible system with modes up to
    /// 900 rad/s, an unstable pole and D ≠ 0 (two independent algorithms).
    #[test]
    fn modal_step_matches_phi() {
        let sys = flexible(20);
        let ev = FreqEvaluator::new_sweep(&sys);
        assert!(ev.is_modal(), "test system should have a modal form");
        for input in 0..2 {
            let dense = step_response(&sys, input, 10.0, 0.01).unwrap();
            assert!(modal_step(&sys, &ev, input, 10.0, 0.01).is_some());
            let modal = step_response_with(&sys, &ev, input, 10.0, 0.01).unwrap();
            let (d, peak) = max_diff(&modal, &dense);
            assert!(d <= 1e-9 * peak, "input {input}: {d} of {peak}");
        }
    }

    /// Without a modal form (or at or below the size limit) the samples are Φ's, bit for bit.
    #[test]
    fn modal_step_falls_back_to_phi() {
        let sys = flexible(20);
        let ev = FreqEvaluator::new_sweep(&sys).hessenberg_only();
        let a = step_response_with(&sys, &ev, 1, 5.0, 0.01).unwrap();
        assert_eq!(a, step_response(&sys, 1, 5.0, 0.01).unwrap());
        let small = flexible(4);
        let ev = FreqEvaluator::new_sweep(&small);
        let a = step_response_with(&small, &ev, 0, 5.0, 0.01).unwrap();
        assert_eq!(a, step_response(&small, 0, 5.0, 0.01).unwrap());
        // An evaluator of another system is not used.
        let ev = FreqEvaluator::new_sweep(&flexible(19));
        assert!(modal_step(&sys, &ev, 0, 5.0, 0.01).is_none());
    }

    /// `e^z − 1` near 0 keeps its digits (exp(z) − 1 loses them).
    #[test]
    fn exp_m1_is_accurate_near_zero() {
        let z = C64::new(1e-12, 2e-12);
        let e = exp_m1(z);
        assert!((e - z).norm() <= 1e-23, "{e}");
        let z = C64::new(-0.3, 2.0);
        assert!((exp_m1(z) - (z.exp() - 1.0)).norm() < 1e-15);
    }
}
