//! The interactive-update benchmark: exactly the workload of
//! `shared/bench/python_control_workload.py` (one "update" = what the studio recomputes after a
//! slider moves), built from the compute core's own functions so that every number is the one
//! the `report` pipeline shows.
//!
//! One update, stage by stage ([`STAGES`]):
//!
//! 1. `plant` — open-loop analysis ([`PlantAnalysis::new`]: poles, numerators `n_ij`, ψ_G);
//! 2. `locus_k22`, `locus_kcf`, `locus_k11` — the three root loci of Figs. 4–6 at 400 fixed
//!    gains each, as the script: `d + k·n22` for k ∈ [0, 0.2]; the zero-locus form
//!    `(n11 + k22ψ_G) + k·n12` for k ∈ [0, 3] (the script's `loop1[0,1]/loop1[0,0]`, whose
//!    common closed-loop denominator cancels); `(d + k22 n22) − k·(n11 + k22ψ_G + kcf n12)` for
//!    k ∈ [0, 0.2] (the script's `−eff`). Roots by the Aberth–Ehrlich iteration warm-started
//!    at the previous gain ([`roots_at_gains`]);
//! 3. `classical_freq` — the classical closed loop `A − BKC_fb` and its responses α, q, q′
//!    from δ on the script's 1000 log frequencies 0.01…100 rad/s;
//! 4. `classical_sigma` — σ_min[I + (KG)⁻¹] and τ_max by [`analyze`] (the script's 1000 log
//!    points as the base grid, refined near lightly damped roots, minima refined by golden
//!    section: the report's method, so τ_max and min σ agree with [`crate::core::design::pipeline::run`]);
//! 5. `mf_lqr`, `mf_rho_locus` — the model-following LQR at the current ρ and the closed-loop
//!    poles at the script's 100 values of ρ (1e4 → 1e-3, [`MfProblem::rho_locus`]): where the
//!    script solves 100 Riccati equations, the studio gets the same poles from the symmetric
//!    root locus (one degree-5 root-finding per ρ, [`crate::core::design::symmetric_locus`]), checked
//!    against the LQR at the current and the smallest ρ (a Riccati sweep otherwise; tested
//!    against 100 LQR solves to 1e-8);
//! 6. `mf_ltr` — the LTR Kalman filter at the current q and the compensator
//!    ([`ltr_loop_compensator`], the state space of [`ltr_compensator`](crate::core::design::model_following::ltr_compensator));
//! 7. `mf_freq` — the closed loop from δ and its responses α, q, q′ on the 1000 frequencies,
//!    formed as the report does (state feedback, 4 states): the script's observer-based
//!    `feedback(G, comp)` (8 states) has the same transfer from δ, because the estimation error
//!    is uncontrollable from δ (the test `update_shapes_and_responses` checks both);
//! 8. `mf_sigma` — σ_min and τ_max of the LTR loop `K(s)G(s)` by [`analyze`].

use std::time::Instant;

use nalgebra::DMatrix;

use crate::core::design::classical::{hurwitz, ClassicalGains, SweepOptions};
use crate::core::design::model::Model;
use crate::core::design::model_following::{ltr_state_space, MfParams, MfProblem};
use crate::core::design::pipeline::DesignInputs;
use crate::core::design::plant::PlantAnalysis;
use crate::core::error::{CoreError, CoreResult};
use crate::core::lti::freq::{log_grid, responses_from_input, FrequencyResponse};
use crate::core::lti::linalg::{eig, C64};
use crate::core::lti::rlocus::{roots_at_gains, ParametricLocus};
use crate::core::lti::robustness::{analyze, Robustness};
use crate::core::lti::statespace::StateSpace;

/// Number of gains per root locus in the script (`np.linspace(0, 1, 400)`).
pub const LOCUS_GAINS: usize = 400;
/// Number of frequencies in the script (`np.logspace(-2, 2, 1000)`).
pub const N_FREQ: usize = 1000;

/// Names of the timed stages of one update, in order.
pub const STAGES: [&str; 11] = [
    "plant",
    "locus_k22",
    "locus_kcf",
    "locus_k11",
    "classical_freq",
    "classical_sigma",
    "mf_lqr",
    "mf_rho_locus",
    "mf_ltr",
    "mf_freq",
    "mf_sigma",
];

/// The workload's fixed data: the model, the inputs and the frequency grid.
#[derive(Clone, Debug)]
pub struct Workload {
    /// The aircraft model (the paper's Table 1 for the comparison).
    pub model: Model,
    /// The design inputs (the script's gains, ρ = 70, q = 1000; sweep base grid 1000 points).
    pub inputs: DesignInputs,
    /// The 1000 log frequencies of the responses (rad/s).
    pub omega_rad_s: Vec<f64>,
}

/// What one update produces.
#[derive(Clone, Debug)]
pub struct UpdateOutput {
    /// Roots of the three loci (k22, kcf, k11), `[locus][gain][root]`.
    pub loci: [Vec<Vec<C64>>; 3],
    /// Classical closed-loop responses α, q, q′ from δ.
    pub classical_freq: Vec<FrequencyResponse>,
    /// Classical robustness (σ_min sweep, τ_max).
    pub classical: Robustness,
    /// The ρ locus.
    pub rho_locus: ParametricLocus,
    /// Model-following (observer-based) closed-loop responses α, q, q′ from δ.
    pub mf_freq: Vec<FrequencyResponse>,
    /// Robustness of the LTR loop.
    pub mf: Robustness,
}

/// Seconds spent in each of [`STAGES`] during one update.
pub type StageTimes = [f64; STAGES.len()];

impl Workload {
    /// The comparison workload on the paper's model: the script's gains (k22 = 0.05,
    /// kcf = −1.5, k11 = −0.05, p = 0.6), ρ = 70, q = 1000, 100 ρ-locus points, and a base
    /// grid of [`N_FREQ`] log points over 0.01…100 rad/s.
    pub fn paper() -> Self {
        let inputs = DesignInputs {
            classical: ClassicalGains::PAPER,
            mf: MfParams::default(),
            ranges: Default::default(),
            sweep: SweepOptions {
                omega_range_rad_s: (0.01, 100.0),
                n_base: N_FREQ,
            },
        };
        Workload::new(Model::elastic_transport(), inputs)
    }

    /// A workload for any model and inputs (responses on `inputs.sweep.n_base` log points).
    pub fn new(model: Model, inputs: DesignInputs) -> Self {
        let (w0, w1) = inputs.sweep.omega_range_rad_s;
        let omega_rad_s = log_grid(w0, w1, inputs.sweep.n_base);
        Workload {
            model,
            inputs,
            omega_rad_s,
        }
    }

    /// One update, without timing.
    pub fn update(&self) -> CoreResult<UpdateOutput> {
        let mut cache = Cache::default();
        self.update_cached(&self.inputs, &mut cache)?;
        cache.output()
    }

    /// One full update (nothing reused, as the python script does) with the time of each
    /// stage.
    pub fn update_timed(&self) -> CoreResult<StageTimes> {
        self.update_cached(&self.inputs, &mut Cache::default())
    }

    /// One update at `inp` that recomputes only the stages whose inputs differ from the ones
    /// `cache` holds (a fresh cache recomputes everything); returns the time of each stage.
    ///
    /// What each stage depends on: the k22 locus on the plant only; the kcf locus on k22; the
    /// k11 locus on k22 and kcf; the classical responses on all four gains; the classical σ
    /// sweep on k22, kcf, k11 (not p); the LQR on ρ, Q and the followed model; the ρ locus on
    /// Q and the followed model (not on ρ: only its current-value markers move); LTR and the
    /// model-following sweeps on ρ and q.
    pub fn update_cached(&self, inp: &DesignInputs, cache: &mut Cache) -> CoreResult<StageTimes> {
        let mut times = [0.0; STAGES.len()];
        let mut t = Instant::now();
        let mut lap = |k: usize, t: &mut Instant| {
            let now = Instant::now();
            times[k] = now.duration_since(*t).as_secs_f64();
            *t = now;
        };
        let model = &self.model;
        let gains = &inp.classical;
        if cache.plant.is_none() {
            cache.plant = Some(PlantAnalysis::new(model)?);
        }
        let Some(plant) = cache.plant.as_ref() else {
            return Err(CoreError::Numerical {
                method: "bench",
                reason: "plant analysis missing".into(),
            });
        };
        lap(0, &mut t);

        // Root loci (the script's three `root_locus_map` calls).
        let unit: Vec<f64> = (0..LOCUS_GAINS)
            .map(|k| k as f64 / (LOCUS_GAINS - 1) as f64)
            .collect();
        let scaled = |s: f64| unit.iter().map(|u| u * s).collect::<Vec<f64>>();
        let d = &plant.d;
        let n = &plant.n;
        let psi = plant.psi_g.numerator();
        let (n11, n12, n22) = (&n[0][0], &n[0][1], &n[1][1]);
        memo(&mut cache.locus_k22, (), || {
            roots_at_gains(d, n22, &scaled(0.2))
        })?;
        lap(1, &mut t);
        let den2 = n11.add_scaled(&psi, gains.k22);
        memo(&mut cache.locus_kcf, gains.k22, || {
            roots_at_gains(&den2, n12, &scaled(3.0))
        })?;
        lap(2, &mut t);
        memo(&mut cache.locus_k11, (gains.k22, gains.kcf), || {
            let den3 = d.add_scaled(n22, gains.k22);
            let num3 = den2.add_scaled(n12, gains.kcf);
            roots_at_gains(&den3, &num3, &scaled(-0.2))
        })?;
        lap(3, &mut t);

        // Classical closed loop and its frequency responses.
        let sys = &plant.sys;
        let g = &plant.g;
        let k = gains.k_matrix();
        let omega = &self.omega_rad_s;
        memo(&mut cache.classical_freq, *gains, || {
            let cl = StateSpace::new(
                &sys.a - &sys.b * &k * &g.c,
                &sys.b * gains.prefilter(),
                sys.c.clone(),
                None,
            )?;
            responses_from_input(&cl, 0, omega)
        })?;
        lap(4, &mut t);
        memo(
            &mut cache.classical,
            (gains.k22, gains.kcf, gains.k11),
            || {
                let cl_poles = eig(&(&sys.a - &sys.b * &k * &g.c))?;
                let loop_ss = StateSpace::new(sys.a.clone(), sys.b.clone(), &k * &g.c, None)?;
                let features = plant.sweep_features(&cl_poles);
                analyze(
                    &loop_ss,
                    inp.sweep.omega_range_rad_s,
                    inp.sweep.n_base,
                    &features,
                    hurwitz(&cl_poles),
                )
            },
        )?;
        lap(5, &mut t);

        // Model following: LQR, ρ locus, LTR.
        let mf_key = (inp.mf.q_weights, inp.mf.model);
        let problem = memo(&mut cache.problem, mf_key, || {
            MfProblem::new(plant, &model.followed_plant().c, &inp.mf)
        })?;
        let lqr = memo(&mut cache.lqr, (mf_key, inp.mf.rho), || {
            problem.solve(inp.mf.rho)
        })?;
        lap(6, &mut t);
        let locus = memo(
            &mut cache.rho_locus,
            (mf_key, inp.mf.rho_range, inp.mf.rho_points),
            || problem.rho_locus(inp.mf.rho_range, inp.mf.rho_points, lqr, inp.mf.rho),
        )?;
        // Only the current-value markers follow ρ.
        locus.current_value = inp.mf.rho;
        locus.current_poles.clone_from(&lqr.closed_loop_poles);
        lap(7, &mut t);
        let nx = sys.n_states();
        let kx = lqr.gain.columns(0, nx).into_owned();
        let kd = lqr.gain.columns(nx, 1).into_owned();
        let ltr_key = (mf_key, inp.mf.rho, inp.mf.ltr_q);
        let (comp, observer_poles) = memo(&mut cache.ltr, ltr_key, || {
            ltr_loop_compensator(plant, &kx, inp.mf.ltr_q)
        })?;
        lap(8, &mut t);

        // The closed loop from δ, as the report pipeline forms it: the state-feedback loop
        // (A − B·K_x, −B·K_δ, C). The script's observer-based loop `feedback(G, comp)` has the
        // same transfer from δ: the estimation error e = x − x̂ obeys ė = (A − LC)e whatever δ
        // does, so its 4 modes are uncontrollable from δ and cancel exactly (tested below
        // against the 8-state loop).
        memo(&mut cache.mf_freq, ltr_key, || {
            let mf_cl =
                StateSpace::new(&sys.a - &sys.b * &kx, -(&sys.b * &kd), sys.c.clone(), None)?;
            responses_from_input(&mf_cl, 0, omega)
        })?;
        lap(9, &mut t);

        memo(&mut cache.mf, ltr_key, || {
            let mut sf_poles = eig(&(&sys.a - &sys.b * &kx))?;
            let mf_features = plant.sweep_features(&sf_poles);
            sf_poles.extend(observer_poles.iter().copied());
            let ltr_loop = g.series(comp)?;
            analyze(
                &ltr_loop,
                inp.sweep.omega_range_rad_s,
                inp.sweep.n_base,
                &mf_features,
                hurwitz(&sf_poles),
            )
        })?;
        lap(10, &mut t);
        Ok(times)
    }
}

/// The value in `slot` when it was computed for `key`, else `f()` (stored for next time).
fn memo<K: PartialEq, V>(
    slot: &mut Option<(K, V)>,
    key: K,
    f: impl FnOnce() -> CoreResult<V>,
) -> CoreResult<&mut V> {
    if !matches!(slot, Some((k, _)) if *k == key) {
        *slot = Some((key, f()?));
    }
    match slot {
        Some((_, v)) => Ok(v),
        None => Err(CoreError::Numerical {
            method: "bench",
            reason: "cache slot empty".into(),
        }),
    }
}

type MfKey = (
    [f64; 2],
    crate::core::design::model_following::FollowedModel,
);
/// A cache slot: the key the value was computed for, and the value.
type Slot<K, V> = Option<(K, V)>;
type Roots = Vec<Vec<C64>>;
type LtrKey = (MfKey, f64, f64);

/// Stage results of the last update, each with the inputs it was computed from.
#[derive(Default)]
pub struct Cache {
    plant: Option<PlantAnalysis>,
    locus_k22: Slot<(), Roots>,
    locus_kcf: Slot<f64, Roots>,
    locus_k11: Slot<(f64, f64), Roots>,
    classical_freq: Slot<ClassicalGains, Vec<FrequencyResponse>>,
    classical: Slot<(f64, f64, f64), Robustness>,
    problem: Slot<MfKey, MfProblem>,
    lqr: Slot<(MfKey, f64), crate::core::lti::riccati::CareSolution>,
    rho_locus: Slot<(MfKey, (f64, f64), usize), ParametricLocus>,
    ltr: Slot<LtrKey, (StateSpace, Vec<C64>)>,
    mf_freq: Slot<LtrKey, Vec<FrequencyResponse>>,
    mf: Slot<LtrKey, Robustness>,
}

/// The value of a filled cache slot (an error when the update did not fill it).
fn filled<K, V: Clone>(slot: &Slot<K, V>) -> CoreResult<V> {
    slot.as_ref()
        .map(|(_, v)| v.clone())
        .ok_or_else(|| CoreError::Numerical {
            method: "bench",
            reason: "update incomplete".into(),
        })
}

impl Cache {
    fn output(&self) -> CoreResult<UpdateOutput> {
        Ok(UpdateOutput {
            loci: [
                filled(&self.locus_k22)?,
                filled(&self.locus_kcf)?,
                filled(&self.locus_k11)?,
            ],
            classical_freq: filled(&self.classical_freq)?,
            classical: filled(&self.classical)?,
            rho_locus: filled(&self.rho_locus)?,
            mf_freq: filled(&self.mf_freq)?,
            mf: filled(&self.mf)?,
        })
    }
}

/// The inputs of slider update `i` of a session: one slider moves per update, in turn k22, kcf,
/// k11, p, ρ, q_ltr, alternately 2 % above and back to its base value.
pub fn slider_inputs(base: &DesignInputs, i: usize) -> DesignInputs {
    let mut inp = *base;
    let f = if (i / 6).is_multiple_of(2) { 1.02 } else { 1.0 };
    match i % 6 {
        0 => inp.classical.k22 *= f,
        1 => inp.classical.kcf *= f,
        2 => inp.classical.k11 *= f,
        3 => inp.classical.p *= f,
        4 => inp.mf.rho *= f,
        _ => inp.mf.ltr_q *= f,
    }
    inp
}

/// The LTR compensator `K(s) = K_x(sI − A + BK_x + LC_y)⁻¹L` and the observer poles
/// ([`ltr_state_space`], the state space of
/// [`ltr_compensator`](crate::core::design::model_following::ltr_compensator)), without the per-entry
/// ZPK forms the report displays (the script's `lqe` + `ss` do not form them either).
pub fn ltr_loop_compensator(
    plant: &PlantAnalysis,
    kx: &DMatrix<f64>,
    q: f64,
) -> CoreResult<(StateSpace, Vec<C64>)> {
    let (ss, _, poles) = ltr_state_space(plant, kx, q)?;
    Ok((ss, poles))
}

/// Median of a sample (NaN when empty).
pub fn median(v: &[f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len();
    if n % 2 == 1 {
        s[n / 2]
    } else {
        0.5 * (s[n / 2 - 1] + s[n / 2])
    }
}

/// Timings of repeated updates.
#[derive(Clone, Debug, Default)]
pub struct BenchTimes {
    /// Total seconds of each update.
    pub total: Vec<f64>,
    /// `stages[k]`: seconds of stage `STAGES[k]` in each update.
    pub stages: Vec<Vec<f64>>,
}

/// Times `updates` calls of `update(i)` (i = 1…updates), total and per stage.
fn time_updates(
    updates: usize,
    mut update: impl FnMut(usize) -> CoreResult<StageTimes>,
) -> CoreResult<BenchTimes> {
    let mut out = BenchTimes {
        total: Vec::with_capacity(updates),
        stages: vec![Vec::with_capacity(updates); STAGES.len()],
    };
    for i in 1..=updates {
        let t0 = Instant::now();
        let st = update(i)?;
        out.total.push(t0.elapsed().as_secs_f64());
        for (k, s) in st.iter().enumerate() {
            out.stages[k].push(*s);
        }
    }
    Ok(out)
}

/// Runs one warm-up update, then `updates` timed full ones.
pub fn run_updates(w: &Workload, updates: usize) -> CoreResult<BenchTimes> {
    w.update()?;
    time_updates(updates, |_| w.update_timed())
}

/// A slider session: one warm-up update, then `updates` updates each moving one slider
/// ([`slider_inputs`]) and recomputing only what that slider changes.
pub fn run_slider_updates(w: &Workload, updates: usize) -> CoreResult<BenchTimes> {
    let mut cache = Cache::default();
    w.update_cached(&w.inputs, &mut cache)?;
    time_updates(updates, |i| {
        w.update_cached(&slider_inputs(&w.inputs, i), &mut cache)
    })
}

/// Seconds of each of `runs` computations of the ρ locus by the script's method, a warm-started
/// LQR solve at each of its 100 values ([`MfProblem::rho_locus_riccati`]); a reference beside
/// the `mf_rho_locus` stage, which gets the same poles from the symmetric root locus.
pub fn run_rho_locus_riccati(w: &Workload, runs: usize) -> CoreResult<Vec<f64>> {
    let plant = PlantAnalysis::new(&w.model)?;
    let mf = &w.inputs.mf;
    let problem = MfProblem::new(&plant, &w.model.followed_plant().c, mf)?;
    let lqr = problem.solve(mf.rho)?;
    let mut out = Vec::with_capacity(runs);
    for _ in 0..=runs {
        let t0 = Instant::now();
        problem.rho_locus_riccati(mf.rho_range, mf.rho_points, &lqr, mf.rho)?;
        out.push(t0.elapsed().as_secs_f64());
    }
    out.remove(0); // warm-up
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::design::model_following::ltr_compensator;
    use crate::core::design::pipeline::run;

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs().max(1e-300)
    }

    #[test]
    fn update_matches_report_pipeline() {
        let w = Workload::paper();
        let out = w.update().expect("update");
        // Same inputs (base grid of 1000 points): the same functions, the same numbers.
        let studio = run(&w.model, &w.inputs).expect("pipeline");
        // The report's own inputs (base grid of 400 points): the refined minima agree.
        let report = run(&w.model, &DesignInputs::default()).expect("pipeline");
        for (got, want) in [
            (&out.classical, &studio.classical.robustness),
            (&out.mf, &studio.model_following.robustness),
            (&out.classical, &report.classical.robustness),
            (&out.mf, &report.model_following.robustness),
        ] {
            let (t, tw) = (
                got.tau_max_s.expect("τ_max"),
                want.tau_max_s.expect("τ_max"),
            );
            // Certified lower bounds, each within CERT_REL_GAP of an attained value: two grids
            // agree to twice that.
            let tol = 2.0 * crate::core::lti::robustness::CERT_REL_GAP;
            assert!(rel(t, tw) < tol, "τ_max {t} vs {tw}");
            assert!(
                rel(got.sigma_min_min, want.sigma_min_min) < tol,
                "σ_min {} vs {}",
                got.sigma_min_min,
                want.sigma_min_min
            );
        }
        assert!((out.classical.tau_max_s.unwrap_or(0.0) - 0.27143).abs() < 1e-4);
        assert!((out.mf.tau_max_s.unwrap_or(0.0) - 0.34860).abs() < 1e-3);
    }

    #[test]
    fn update_shapes_and_responses() {
        let w = Workload::paper();
        let out = w.update().expect("update");
        for l in &out.loci {
            assert_eq!(l.len(), LOCUS_GAINS);
            assert!(l
                .iter()
                .flatten()
                .all(|z| z.re.is_finite() && z.im.is_finite()));
        }
        assert_eq!(out.rho_locus.values.len(), 100);
        // The model-following responses are the report's closed loop's, and equal those of
        // the script's observer-based loop (plant x, compensator x̂, u = −K_x x̂ − K_δ δ; the
        // observer error is not excited by δ) to 1e-9 relative.
        let studio = run(&w.model, &w.inputs).expect("pipeline");
        let sf = responses_from_input(&studio.model_following.closed_loop, 0, &w.omega_rad_s)
            .expect("responses");
        assert_eq!(out.mf_freq, sf);
        let plant = &studio.plant;
        let (sys, g) = (&plant.sys, &plant.g);
        let nx = sys.n_states();
        let kx = studio.model_following.k.columns(0, nx).into_owned();
        let kd = studio.model_following.k.columns(nx, 1).into_owned();
        let (comp, _) = ltr_loop_compensator(plant, &kx, w.inputs.mf.ltr_q).expect("ltr");
        let nc = comp.n_states();
        let mut a_cl = DMatrix::zeros(nx + nc, nx + nc);
        a_cl.view_mut((0, 0), (nx, nx)).copy_from(&sys.a);
        a_cl.view_mut((0, nx), (nx, nc))
            .copy_from(&(-(&sys.b * &comp.c)));
        a_cl.view_mut((nx, 0), (nc, nx))
            .copy_from(&(&comp.b * &g.c));
        a_cl.view_mut((nx, nx), (nc, nc)).copy_from(&comp.a);
        let bkd = -(&sys.b * &kd);
        let mut b_cl = DMatrix::zeros(nx + nc, 1);
        b_cl.view_mut((0, 0), (nx, 1)).copy_from(&bkd);
        b_cl.view_mut((nx, 0), (nc, 1)).copy_from(&bkd);
        let mut c_cl = DMatrix::zeros(sys.n_outputs(), nx + nc);
        c_cl.view_mut((0, 0), (sys.n_outputs(), nx))
            .copy_from(&sys.c);
        let observer_loop = StateSpace::new(a_cl, b_cl, c_cl, None).expect("loop");
        let ob = responses_from_input(&observer_loop, 0, &w.omega_rad_s).expect("responses");
        for (a, b) in out.mf_freq.iter().zip(&ob) {
            assert_eq!(a.response.len(), N_FREQ);
            for (x, y) in a.response.iter().zip(&b.response) {
                assert!((x - y).norm() <= 1e-9 * y.norm().max(1e-300), "{x} vs {y}");
            }
        }
        let cl = responses_from_input(&studio.classical.closed_loop, 0, &w.omega_rad_s)
            .expect("responses");
        assert_eq!(out.classical_freq, cl);
        // Locus end points: the k22 locus at k = 0 starts at the open-loop poles.
        let mut start = out.loci[0][0].clone();
        crate::core::lti::linalg::sort_roots(&mut start);
        for (a, b) in start.iter().zip(&studio.plant.poles) {
            assert!((a - b).norm() < 1e-8);
        }
    }

    #[test]
    fn compensator_is_the_reports() {
        let w = Workload::paper();
        let studio = run(&w.model, &w.inputs).expect("pipeline");
        let kx = studio.model_following.k.columns(0, 4).into_owned();
        let (ss, poles) = ltr_loop_compensator(&studio.plant, &kx, w.inputs.mf.ltr_q).expect("ltr");
        let (comp, _, want_poles) = ltr_compensator(
            &studio.plant,
            &kx,
            w.inputs.mf.ltr_q,
            w.inputs.mf.cancel_tol,
        )
        .expect("ltr");
        assert_eq!(ss, comp.ss);
        assert_eq!(poles, want_poles);
        assert!(ltr_loop_compensator(&studio.plant, &kx, f64::NAN).is_err());
    }

    #[test]
    fn slider_session_gives_the_full_updates_results() {
        // After any sequence of slider moves, the cached update equals a full update at the
        // same inputs.
        let w = Workload::paper();
        let mut cache = Cache::default();
        for i in 0..14 {
            let inp = slider_inputs(&w.inputs, i);
            w.update_cached(&inp, &mut cache).expect("cached update");
            let fresh = Workload::new(w.model.clone(), inp)
                .update()
                .expect("full update");
            let got = cache.output().expect("output");
            assert_eq!(got.classical, fresh.classical, "slider update {i}");
            assert_eq!(got.mf, fresh.mf, "slider update {i}");
            assert_eq!(got.loci, fresh.loci, "slider update {i}");
            assert_eq!(
                got.classical_freq, fresh.classical_freq,
                "slider update {i}"
            );
            assert_eq!(got.rho_locus.current_poles, fresh.rho_locus.current_poles);
            assert_eq!(got.rho_locus.branches, fresh.rho_locus.branches);
        }
    }

    #[test]
    fn median_of_even_and_odd() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 2.0, 3.0]), 2.5);
        assert!(median(&[]).is_nan());
    }
}
