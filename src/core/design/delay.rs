//! The delayed loop simulated (issue #14): step responses of the classical and the
//! model-following (LTR compensator) closed loops with a true delay τ at the plant input —
//! no Padé approximant — at τ = 0, at the σ-bound τ_max of [`crate::core::lti::robustness`],
//! at the exact common-delay margin of [`crate::core::lti::margins`] and at 1.05× it, so that
//! the user sees the loop go unstable where the exact margin says (and stay stable at the
//! bound). The simulation and the growth rate are [`DelayedLoop::step`] and
//! [`DelayedLoop::growth_rate`] (exact ZOH-ramp discretization with a delay line).
//!
//! When no delay destabilises the loop (the exact margin is unbounded) the responses are
//! taken at τ = 0, the σ bound and 4× the σ bound, which then shows that the bound is only
//! sufficient. Whether each loop is stable is known from the margins (below the exact margin
//! it is); the growth rate of the delay system is computed for the response beyond the margin
//! only (it sets the horizon: long enough to grow e⁴-fold, 10–60 s), since an eigenvalue solve
//! of the delay line's companion matrix per case would cost the paper's slider update tens of
//! milliseconds. The tests check the others' growth rates against the margins.
//!
//! The loops (u = plant input before the delay line):
//! * classical: `u = −K y_fb + P δ` ([`ClassicalGains::k_matrix`], [`ClassicalGains::prefilter`]);
//! * model following with LTR: the observer-based compensator of
//!   [`super::model_following::ltr_state_space`] with the command fed forward,
//!   `x̂′ = A x̂ + B u + L(y_fb − C_fb x̂ − D_fb u)`, `u = −K_x x̂ − K_δ δ` — at τ = 0 the
//!   observer error is never excited and the response is the state-feedback design's
//!   (separation principle).

use nalgebra::DMatrix;

use super::classical::ClassicalGains;
use super::model::Model;
use super::model_following::{Ltr, MfLoop};
use super::plant::PlantAnalysis;
use crate::core::error::{CoreError, CoreResult};
use crate::core::lti::margins::{DelayedLoop, Discretized, LoopMargins};
use crate::core::lti::statespace::{FreqEvaluator, StateSpace};
use crate::core::lti::step::{step_response_with, StepResponse};

/// Sample time of the delayed simulations (s; shortened to τ when 0 < τ is smaller).
pub const DELAY_DT_S: f64 = 0.01;

/// Horizon bounds of the delayed simulations (s).
pub const DELAY_HORIZON_S: (f64, f64) = (10.0, 60.0);

/// The largest companion matrix [`DelayedLoop::growth_rate`] is asked to factor (its order is
/// the loop's states plus inputs × (delay steps + 1)); beyond it the rate is not computed.
pub const MAX_GROWTH_ORDER: usize = 300;

/// Which delay a response was simulated at.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DelayCase {
    /// No delay.
    None,
    /// The σ-bound τ_max (guaranteed stable).
    SigmaBound,
    /// The exact common-delay margin (the loop is marginally stable).
    ExactMargin,
    /// 1.05× the exact margin (unstable).
    BeyondMargin,
    /// 4× the σ bound, shown when no delay destabilises the loop.
    BeyondBound,
}

impl DelayCase {
    /// A key for CSV files (`none`, `sigma_bound`, `exact_margin`, `beyond_margin`,
    /// `beyond_bound`).
    pub fn key(self) -> &'static str {
        match self {
            DelayCase::None => "none",
            DelayCase::SigmaBound => "sigma_bound",
            DelayCase::ExactMargin => "exact_margin",
            DelayCase::BeyondMargin => "beyond_margin",
            DelayCase::BeyondBound => "beyond_bound",
        }
    }

    /// A label for legends and tables.
    pub fn label(self) -> &'static str {
        match self {
            DelayCase::None => "no delay",
            DelayCase::SigmaBound => "σ-bound τ_max",
            DelayCase::ExactMargin => "exact delay margin",
            DelayCase::BeyondMargin => "1.05 × exact margin",
            DelayCase::BeyondBound => "4 × σ bound",
        }
    }
}

/// One delayed step response.
#[derive(Clone, Debug, PartialEq)]
pub struct DelayedStep {
    /// Which delay.
    pub case: DelayCase,
    /// The delay (s).
    pub tau_s: f64,
    /// The response of every output to a unit command step.
    pub response: StepResponse,
    /// Growth rate of the delayed loop (1/s; > 0 unstable): computed for
    /// [`DelayCase::BeyondMargin`] only (module docs), when its companion matrix is at most
    /// [`MAX_GROWTH_ORDER`]; `None` otherwise.
    pub growth_rate_per_s: Option<f64>,
}

/// The delayed responses of one loop.
#[derive(Clone, Debug, PartialEq)]
pub struct DelaySteps {
    /// The σ-bound τ_max (s); `None` unbounded.
    pub sigma_bound_s: Option<f64>,
    /// The exact common-delay margin (s); `None` unbounded.
    pub exact_margin_s: Option<f64>,
    /// Its frequency (rad/s).
    pub exact_margin_freq_rad_s: Option<f64>,
    /// The responses, by increasing delay.
    pub steps: Vec<DelayedStep>,
}

/// The classical closed loop with a delay line at the plant input.
///
/// # Errors
/// Dimension mismatches of a model whose feedback plant is not 2-input.
pub fn classical_delayed_loop(
    plant: &PlantAnalysis,
    model: &Model,
    gains: &ClassicalGains,
) -> CoreResult<DelayedLoop> {
    let m = plant.g.n_inputs();
    let controller = StateSpace::new(
        DMatrix::zeros(0, 0),
        DMatrix::zeros(0, plant.g.n_outputs()),
        DMatrix::zeros(m, 0),
        Some(-gains.k_matrix()),
    )?;
    DelayedLoop::output_feedback(
        &plant.g,
        &model.sys.c,
        &model.sys.d,
        &controller,
        &gains.prefilter(),
    )
}

/// The model-following loop with the LTR observer-based compensator and the command fed
/// forward (module docs), with a delay line at the plant input.
///
/// # Errors
/// Dimension mismatches (a state-feedback gain without its δ column).
pub fn ltr_delayed_loop(
    plant: &PlantAnalysis,
    model: &Model,
    lp: &MfLoop,
    ltr: &Ltr,
) -> CoreResult<DelayedLoop> {
    let nx = plant.sys.n_states();
    if lp.k.ncols() != nx + 1 {
        return Err(CoreError::Dimension {
            what: "model-following gain [K_x, K_δ]".into(),
            expected: format!("{} columns", nx + 1),
            got: format!("{} columns", lp.k.ncols()),
        });
    }
    let kd = lp.k.columns(nx, 1).into_owned();
    let k = &ltr.compensator.ss;
    // u = −K_x x̂ − K_δ δ: the compensator's output with its sign, and N = −K_δ.
    let controller = StateSpace::new(k.a.clone(), k.b.clone(), -&k.c, None)?;
    let mut dl =
        DelayedLoop::output_feedback(&plant.g, &model.sys.c, &model.sys.d, &controller, &(-&kd))?;
    // The observer sees the command through B u − L D_fb u: E = −(B − L D_fb) K_δ.
    let e_k = -(&plant.sys.b - &ltr.kalman_gain * &plant.g.d) * &kd;
    dl.e.view_mut((nx, 0), (e_k.nrows(), 1)).copy_from(&e_k);
    Ok(dl)
}

/// The growth rate when its companion matrix is small enough ([`MAX_GROWTH_ORDER`]).
pub fn growth(dl: &DelayedLoop, tau_s: f64) -> CoreResult<Option<f64>> {
    growth_with(dl, tau_s, &[])
}

/// [`growth`] with discretizations already formed ([`DelayedLoop::growth_rate_with`]).
fn growth_with(dl: &DelayedLoop, tau_s: f64, known: &[Discretized]) -> CoreResult<Option<f64>> {
    if tau_s <= 0.0 {
        return Ok(None);
    }
    if dl.growth_order(tau_s, DELAY_DT_S) > MAX_GROWTH_ORDER {
        return Ok(None);
    }
    dl.growth_rate_with(tau_s, DELAY_DT_S, known).map(Some)
}

/// The delayed responses of `dl` at the delays of the module docs, from the loop's σ bound
/// and margins (`margins` `None`: the nominal loop is unstable, and only τ = 0 is shown).
///
/// `undelayed`: the loop without delay as a system from the command to the outputs with its
/// evaluator (the design's closed loop, whose evaluator the Bode plot built), from which the
/// τ = 0 response is taken by [`step_response_with`] (its modal form, O(n) per sample);
/// `None`: from [`DelayedLoop::undelayed`] by Φ. For the LTR loop it is the state-feedback
/// closed loop — the same response by the separation principle (unit test), at half the order.
///
/// # Errors
/// A failed discretization (overflow) or growth-rate eigenvalue solve.
pub fn delay_steps(
    dl: &DelayedLoop,
    undelayed: Option<(&StateSpace, &FreqEvaluator)>,
    sigma_bound_s: Option<f64>,
    margins: Option<&LoopMargins>,
) -> CoreResult<DelaySteps> {
    let exact = margins.and_then(|m| m.delay.tau_s);
    let exact_freq = margins.and_then(|m| m.delay.freq_rad_s);
    let mut cases = vec![(DelayCase::None, 0.0)];
    if margins.is_some() {
        if let Some(t) = sigma_bound_s.filter(|t| *t > 0.0) {
            cases.push((DelayCase::SigmaBound, t));
        }
        match exact {
            Some(t) if t > 0.0 => {
                cases.push((DelayCase::ExactMargin, t));
                cases.push((DelayCase::BeyondMargin, 1.05 * t));
            }
            Some(_) => {}
            None => {
                if let Some(t) = sigma_bound_s.filter(|t| *t > 0.0) {
                    cases.push((DelayCase::BeyondBound, 4.0 * t));
                }
            }
        }
    }
    cases.sort_by(|a, b| a.1.total_cmp(&b.1));
    // One discretization per sample time, shared by the growth rate and the simulations.
    let mut known: Vec<Discretized> = Vec::new();
    for &(_, t) in cases.iter().filter(|c| c.1 > 0.0) {
        let dt = DelayedLoop::sample_time(t, DELAY_DT_S);
        if !known.iter().any(|d| d.dt_s.to_bits() == dt.to_bits()) {
            known.push(dl.discretized(dt)?);
        }
    }
    let rates = cases
        .iter()
        .map(|(case, t)| match case {
            DelayCase::BeyondMargin => growth_with(dl, *t, &known),
            _ => Ok(None),
        })
        .collect::<CoreResult<Vec<_>>>()?;
    let fastest = rates.iter().flatten().fold(0.0f64, |a, r| a.max(*r));
    let (lo, hi) = DELAY_HORIZON_S;
    let t_final = if fastest > 0.0 {
        (4.0 / fastest).clamp(lo, hi)
    } else {
        lo
    };
    // A delay shorter than the sample time shortens the step to τ: keep ≤ 20 000 steps.
    let horizon = |tau_s: f64| {
        let dt = if tau_s > 0.0 {
            DELAY_DT_S.min(tau_s)
        } else {
            DELAY_DT_S
        };
        t_final.min(20_000.0 * dt)
    };
    // All the delays in one call: those of one sample time are simulated together.
    let runs: Vec<(f64, f64)> = cases.iter().map(|&(_, t)| (t, horizon(t))).collect();
    let responses = match undelayed {
        Some((sys, _)) if sys.n_outputs() != dl.c_y.nrows() || sys.n_inputs() == 0 => {
            return Err(CoreError::Dimension {
                what: "undelayed loop of a delayed loop".into(),
                expected: format!("{} outputs and a command input", dl.c_y.nrows()),
                got: format!("{} outputs, {} inputs", sys.n_outputs(), sys.n_inputs()),
            });
        }
        Some((sys, ev)) => {
            // The delays > 0 by the delay line, τ = 0 (first: the cases are sorted) from the
            // given system.
            let delayed: Vec<(f64, f64)> =
                runs.iter().skip_while(|r| r.0 == 0.0).copied().collect();
            let mut out = Vec::with_capacity(runs.len());
            for &(_, t_final_s) in runs.iter().take_while(|r| r.0 == 0.0) {
                out.push(step_response_with(sys, ev, 0, t_final_s, DELAY_DT_S)?);
            }
            out.extend(dl.steps_with(&delayed, DELAY_DT_S, &known)?);
            out
        }
        None => dl.steps_with(&runs, DELAY_DT_S, &known)?,
    };
    let mut steps = Vec::with_capacity(cases.len());
    for (((case, tau_s), growth_rate_per_s), response) in
        cases.into_iter().zip(rates).zip(responses)
    {
        steps.push(DelayedStep {
            case,
            tau_s,
            response,
            growth_rate_per_s,
        });
    }
    Ok(DelaySteps {
        sigma_bound_s,
        exact_margin_s: exact,
        exact_margin_freq_rad_s: exact_freq,
        steps,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::design::pipeline::{run, DesignInputs, Studio, STEP_TIME_S};

    /// The paper's model with the classical design of issue #14 (k22 = 0.12, kcf = −0.5,
    /// k11 = −0.15), whose exact delay margin is finite.
    fn issue_design() -> (Model, Studio) {
        let model = Model::elastic_transport();
        let mut inputs = DesignInputs::default();
        inputs.classical.k22 = 0.12;
        inputs.classical.kcf = -0.5;
        inputs.classical.k11 = -0.15;
        let s = run(&model, &inputs).expect("design");
        (model, s)
    }

    fn max_diff(a: &StepResponse, b: &StepResponse) -> f64 {
        let mut d = 0.0f64;
        for (ya, yb) in a.outputs.iter().zip(&b.outputs) {
            for (x, y) in ya.iter().zip(yb) {
                d = d.max((x - y).abs());
            }
        }
        d
    }

    /// Delays simulated together (one discretization per sample time, Φ applied to all
    /// states at once) give each delay's own simulation, whatever the mix of sample times.
    #[test]
    fn delays_simulated_together_equal_one_at_a_time() {
        let model = Model::elastic_transport();
        let s = run(&model, &DesignInputs::default()).expect("design");
        let dl = classical_delayed_loop(&s.plant, &model, &s.inputs.classical).expect("loop");
        let taus = [0.3, 0.0, 0.004, 0.125, 0.3155, 0.004];
        let runs: Vec<(f64, f64)> = taus.iter().map(|&t| (t, 8.0)).collect();
        let together = dl.steps(&runs, DELAY_DT_S).expect("together");
        assert_eq!(together.len(), taus.len());
        for (tau, r) in taus.iter().zip(&together) {
            let alone = dl.step(*tau, 8.0, DELAY_DT_S).expect("alone");
            assert_eq!(r.time_s, alone.time_s, "τ = {tau}");
            let scale = alone
                .outputs
                .iter()
                .flatten()
                .fold(1.0f64, |m, v| m.max(v.abs()));
            let diff = max_diff(r, &alone);
            assert!(diff <= 1e-12 * scale, "τ = {tau}: {diff}");
        }
    }

    /// A discretization formed once and handed to the growth rate and the simulations gives
    /// their own results bit for bit; it serves only the runs of its own sample time (the
    /// 4 ms one the τ = 4 ms run, the 10 ms one the others), the rest are formed anew.
    #[test]
    fn a_shared_discretization_changes_nothing() {
        let (model, s) = issue_design();
        let dl = classical_delayed_loop(&s.plant, &model, &s.inputs.classical).expect("loop");
        let known = [dl.discretized(DELAY_DT_S).expect("Φ")];
        let other = [dl.discretized(0.004).expect("Φ")];
        let runs = [(0.125, 8.0), (0.3155, 8.0), (0.004, 2.0)];
        let alone = dl.steps(&runs, DELAY_DT_S).expect("alone");
        for k in [&known[..], &other[..]] {
            assert_eq!(dl.steps_with(&runs, DELAY_DT_S, k).expect("shared"), alone);
            for tau in [0.3155, 0.004] {
                assert_eq!(
                    dl.growth_rate_with(tau, DELAY_DT_S, k)
                        .expect("rate")
                        .to_bits(),
                    dl.growth_rate(tau, DELAY_DT_S).expect("rate").to_bits()
                );
            }
        }
    }

    /// The 96-state LTR loop (192 states with the compensator) is simulated in modal
    /// coordinates, and agrees with the simulation by Φ at the σ bound, the exact margin and
    /// beyond it (growing).
    #[test]
    fn the_96_state_ltr_delay_steps_in_modal_coordinates_match_phi() {
        let model = Model::repo_file("assets/models/elastic_transport_96.toml");
        let s = run(&model, &DesignInputs::default()).expect("design");
        let (plant, lp, l) = crate::core::design::model_following::tests::ltr_design(&model);
        let dl = ltr_delayed_loop(&plant, &model, &lp, &l).expect("loop");
        assert!(dl.f.nrows() > crate::core::lti::margins::MODAL_SIM_MIN_STATES);
        assert!(dl.simulates_modally(DELAY_DT_S), "F's basis refused");
        let d = &s.mf_delay;
        let taus: Vec<f64> = d
            .steps
            .iter()
            .map(|s| s.tau_s)
            .filter(|t| *t > 0.0)
            .collect();
        assert!(taus.len() >= 2, "{taus:?}");
        let modal = dl.simulate_by(&taus, 20.0, DELAY_DT_S, true, &[]).unwrap();
        let dense = dl.simulate_by(&taus, 20.0, DELAY_DT_S, false, &[]).unwrap();
        for ((a, b), tau) in modal.iter().zip(&dense).zip(&taus) {
            let scale = b
                .outputs
                .iter()
                .flatten()
                .fold(1.0f64, |m, v| m.max(v.abs()));
            let diff = max_diff(a, b);
            assert!(diff <= 1e-7 * scale, "τ = {tau}: {diff} of {scale}");
        }
        // τ = 0: the pipeline takes the responses from the designs' closed loops in modal form
        // (the state-feedback loop for LTR: separation principle); each is the delayed loop's
        // own undelayed response by Φ over the whole horizon.
        let cl = classical_delayed_loop(&s.plant, &model, &s.inputs.classical).expect("loop");
        for (own_loop, d) in [(&dl, &s.mf_delay), (&cl, &s.classical_delay)] {
            let first = &d.steps[0];
            assert_eq!(first.case, DelayCase::None);
            let t_final = *first.response.time_s.last().expect("samples");
            let own = own_loop.step(0.0, t_final, DELAY_DT_S).expect("Φ");
            assert_eq!(own.time_s.len(), first.response.time_s.len());
            let scale = own
                .outputs
                .iter()
                .flatten()
                .fold(1.0f64, |m, v| m.max(v.abs()));
            let diff = max_diff(&first.response, &own);
            assert!(diff <= 1e-7 * scale, "τ = 0: {diff} of {scale}");
        }
    }

    /// τ = 0: both delayed loops reproduce the pipeline's closed-loop step responses (the LTR
    /// observer with the command fed forward is the state-feedback design, separation
    /// principle); the paper's loops are not destabilised by any delay, so the cases are
    /// τ = 0, the σ bound and 4× it, all stable.
    #[test]
    fn undelayed_loops_are_the_designs() {
        let model = Model::elastic_transport();
        let s = run(&model, &DesignInputs::default()).expect("design");
        let (tf, dt) = STEP_TIME_S;
        let c = classical_delayed_loop(&s.plant, &model, &s.inputs.classical).expect("classical");
        let r = c.step(0.0, tf, dt).expect("step");
        assert!(max_diff(&r, &s.steps.classical) < 1e-9);
        let cl = classical_delayed_loop(&s.plant, &model, &s.inputs.classical).expect("loop");
        for (d, steps, dl) in [
            (&s.classical_delay, &s.steps.classical, Some(&cl)),
            (&s.mf_delay, &s.steps.model_following, None),
        ] {
            let first = &d.steps[0];
            assert_eq!(first.case, DelayCase::None);
            let n = steps.time_s.len();
            let head = StepResponse {
                time_s: first.response.time_s[..n].to_vec(),
                outputs: first
                    .response
                    .outputs
                    .iter()
                    .map(|y| y[..n].to_vec())
                    .collect(),
            };
            let diff = max_diff(&head, steps);
            assert!(diff < 1e-8, "τ = 0 differs from the design by {diff}");
            assert_eq!(d.exact_margin_s, None);
            let cases: Vec<DelayCase> = d.steps.iter().map(|s| s.case).collect();
            assert_eq!(
                cases,
                [
                    DelayCase::None,
                    DelayCase::SigmaBound,
                    DelayCase::BeyondBound
                ]
            );
            // Below the (unbounded) exact margin the delay system decays (its growth rate is
            // computed here only: the pipeline does not need it).
            for st in &d.steps[1..] {
                assert_eq!(st.growth_rate_per_s, None);
                if let Some(dl) = dl {
                    let g = growth(dl, st.tau_s).expect("rate").expect("small");
                    assert!(g < 0.0, "{:?} at {} s: growth {g}", st.case, st.tau_s);
                }
            }
        }
    }

    /// The issue's design (classical k22 = 0.12, kcf = −0.5, k11 = −0.15): exact margin
    /// ≈ 0.3038 s (tests/margins.rs against numpy/scipy); stable at the σ bound and at the
    /// margin's 0.97×, growing at 1.05×, and the horizon long enough to show it.
    #[test]
    fn beyond_the_exact_margin_the_loop_grows() {
        let (model, s) = issue_design();
        let d = &s.classical_delay;
        let exact = d.exact_margin_s.expect("bounded");
        assert!((exact - 0.3038).abs() < 5e-4, "{exact}");
        let cases: Vec<DelayCase> = d.steps.iter().map(|s| s.case).collect();
        assert_eq!(
            cases,
            [
                DelayCase::None,
                DelayCase::SigmaBound,
                DelayCase::ExactMargin,
                DelayCase::BeyondMargin
            ]
        );
        let beyond = &d.steps[3];
        let g = beyond.growth_rate_per_s.expect("rate");
        assert!(g > 0.0, "1.05× margin: growth {g}");
        let dl = classical_delayed_loop(&s.plant, &model, &s.inputs.classical).expect("loop");
        let at_bound = growth(&dl, d.steps[1].tau_s).expect("rate").expect("small");
        assert!(at_bound < 0.0, "σ bound: growth {at_bound}");
        let horizon = *beyond.response.time_s.last().expect("samples");
        assert!(horizon * g >= 4.0 - 1e-9 || horizon >= DELAY_HORIZON_S.1 - 1e-9);
    }
}
