//! The interactive-update benchmark: the workload of `shared/bench/python_control_workload.py`
//! written as pipeline inputs and options ([`Workload::paper`]), timed through the same
//! [`Pipeline::update`] the app's worker runs, stage by stage ([`Stage`]).
//!
//! The script's fixed grids are pipeline options: 400 evenly spaced gains per root locus
//! ([`LocusGains::Uniform`]; k22 ∈ [0, 0.2], the crossfeed's zero locus for kcf ∈ [0, 3], k11 ∈
//! [0, −0.2], the script's ranges), 1000 log frequencies 0.01…100 rad/s for the closed-loop
//! responses ([`ResponseGrid::Log`]) and as the base grid of the σ sweeps, 100 values of ρ from
//! 1e4 to 1e-3. No step responses (the script has none). The pipeline computes a few things the
//! script does not (the ZPK forms of the closed loops and the compensator, the state-feedback σ
//! sweep, the Eq. 33/42 and 37–38 approximations, breakaway points and asymptotes); their
//! stages are timed like the others.
//!
//! Where the script solves 100 Riccati equations for the ρ locus, the pipeline gets the same
//! poles from the symmetric root locus ([`crate::core::design::symmetric_locus`]), checked
//! against the LQR; [`run_rho_locus_riccati`] times the script's method as a reference.
//!
//! Three measurements:
//! * the **full update**: a fresh pipeline per update (nothing reused, as the script);
//! * the **slider update**: one pipeline for the session, one slider moved per update
//!   ([`slider_inputs`]: k22, kcf, k11, p, ρ, q_ltr in turn), only the stages it feeds
//!   recomputed;
//! * the **app's slider update**: the same session with the app's own inputs and options
//!   ([`Workload::app`]: adaptive loci and Bode grid, step responses), i.e. what the app's
//!   worker computes after a slider move.

use std::time::Instant;

use crate::core::design::classical::{ClassicalGains, LocusGains, LocusRanges, SweepOptions};
use crate::core::design::model::Model;
use crate::core::design::model_following::{MfParams, MfProblem};
use crate::core::design::pipeline::{
    Design, DesignInputs, Pipeline, PipelineOptions, ResponseGrid, Stage,
};
use crate::core::design::plant::PlantAnalysis;
use crate::core::error::CoreResult;

/// Number of gains per root locus in the script (`np.linspace(0, 1, 400)`).
pub const LOCUS_GAINS: usize = 400;
/// Number of frequencies in the script (`np.logspace(-2, 2, 1000)`).
pub const N_FREQ: usize = 1000;

/// The sliders of a session, in the order [`slider_inputs`] moves them.
pub const SLIDERS: [&str; 6] = ["k22", "kcf", "k11", "p", "rho", "q_ltr"];

/// A workload: the model, the inputs and the pipeline options.
#[derive(Clone, Debug)]
pub struct Workload {
    /// The aircraft model (the paper's Table 1 for the comparison).
    pub model: Model,
    /// The design inputs.
    pub inputs: DesignInputs,
    /// The pipeline options (grids, which parts).
    pub options: PipelineOptions,
}

impl Workload {
    /// The comparison workload on the paper's model: the script's gains (k22 = 0.05,
    /// kcf = −1.5, k11 = −0.05, p = 0.6), ρ = 70, q = 1000, its grids (module docs).
    pub fn paper() -> Self {
        Workload::script(Model::elastic_transport())
    }

    /// The script's workload on another model (the same inputs and grids).
    pub fn script(model: Model) -> Self {
        let inputs = DesignInputs {
            classical: ClassicalGains::PAPER,
            mf: MfParams::default(),
            ranges: LocusRanges {
                k22: (0.0, 0.2),
                kcf: (0.0, 3.0),
                k11: (0.0, -0.2),
            },
            sweep: SweepOptions {
                omega_range_rad_s: (0.01, 100.0),
                n_base: N_FREQ,
            },
        };
        let options = PipelineOptions {
            locus_gains: LocusGains::Uniform(LOCUS_GAINS),
            responses: Some(ResponseGrid::Log(N_FREQ)),
            steps: false,
            ..PipelineOptions::default()
        };
        Workload {
            model,
            inputs,
            options,
        }
    }

    /// What the app computes: the paper's model, the default inputs and options.
    pub fn app() -> Self {
        Workload {
            model: Model::elastic_transport(),
            inputs: DesignInputs::default(),
            options: PipelineOptions::default(),
        }
    }

    /// A fresh pipeline with this workload's options.
    pub fn pipeline(&self) -> Pipeline {
        Pipeline::new(self.options)
    }

    /// One full update (a fresh pipeline).
    pub fn update(&self) -> CoreResult<std::sync::Arc<Design>> {
        self.pipeline().update(&self.model, &self.inputs)
    }
}

/// The inputs of slider update `i` of a session: update `i` moves exactly one slider from the
/// inputs of update `i − 1`, in turn k22, kcf, k11, p, ρ, q_ltr ([`SLIDERS`], slider `i % 6`),
/// each slider alternately to 2 % above its base value and back (so the per-slider times
/// charge each slider with its own stages only; update 0 is `base` itself).
pub fn slider_inputs(base: &DesignInputs, i: usize) -> DesignInputs {
    let mut inp = *base;
    // Slider k has moved ⌊(i − k)/6⌋ + 1 times in updates 1..=i (k = 0 counts from update 6):
    // an odd count leaves it 2 % above its base.
    for k in 0..SLIDERS.len() {
        let moves = (1..=i).filter(|j| j % 6 == k).count();
        if moves % 2 == 0 {
            continue;
        }
        let f = 1.02;
        match k {
            0 => inp.classical.k22 *= f,
            1 => inp.classical.kcf *= f,
            2 => inp.classical.k11 *= f,
            3 => inp.classical.p *= f,
            4 => inp.mf.rho *= f,
            _ => inp.mf.ltr_q *= f,
        }
    }
    inp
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
    /// Total seconds of each update (the whole [`Pipeline::update`] call).
    pub total: Vec<f64>,
    /// `stages[k]`: seconds of stage `Stage::ALL[k]` in each update.
    pub stages: Vec<Vec<f64>>,
    /// The slider moved before each update (`None` for full updates).
    pub slider: Vec<Option<usize>>,
}

impl BenchTimes {
    /// The smallest total.
    pub fn min(&self) -> f64 {
        self.total.iter().copied().fold(f64::INFINITY, f64::min)
    }

    /// The median total of the updates that moved slider `k` ([`SLIDERS`]).
    pub fn slider_median(&self, k: usize) -> f64 {
        let v: Vec<f64> = self
            .total
            .iter()
            .zip(&self.slider)
            .filter(|(_, s)| **s == Some(k))
            .map(|(t, _)| *t)
            .collect();
        median(&v)
    }

    fn push(&mut self, total: f64, design: &Design, slider: Option<usize>) {
        self.total.push(total);
        if self.stages.is_empty() {
            self.stages = vec![Vec::new(); Stage::ALL.len()];
        }
        for (k, s) in Stage::ALL.iter().enumerate() {
            self.stages[k].push(design.times.get(*s));
        }
        self.slider.push(slider);
    }
}

/// Runs one warm-up update, then `updates` timed full ones (a fresh pipeline each).
pub fn run_updates(w: &Workload, updates: usize) -> CoreResult<BenchTimes> {
    w.update()?;
    let mut out = BenchTimes::default();
    for _ in 0..updates {
        let mut p = w.pipeline();
        let t0 = Instant::now();
        let d = p.update(&w.model, &w.inputs)?;
        out.push(t0.elapsed().as_secs_f64(), &d, None);
    }
    Ok(out)
}

/// A slider session: one pipeline, one warm-up update, then `updates` updates each moving one
/// slider ([`slider_inputs`], i = 1…updates) through [`Pipeline::update`].
pub fn run_slider_updates(w: &Workload, updates: usize) -> CoreResult<BenchTimes> {
    let mut p = w.pipeline();
    p.update(&w.model, &w.inputs)?;
    let mut out = BenchTimes::default();
    for i in 1..=updates {
        let inp = slider_inputs(&w.inputs, i);
        let t0 = Instant::now();
        let d = p.update(&w.model, &inp)?;
        out.push(t0.elapsed().as_secs_f64(), &d, Some(i % 6));
    }
    Ok(out)
}

/// Seconds of each of `runs` computations of the ρ locus by the script's method, a warm-started
/// LQR solve at each of its 100 values ([`MfProblem::rho_locus_riccati`]); a reference beside
/// the `rho_sweep` stage, which gets the same poles from the symmetric root locus.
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
    use nalgebra::DMatrix;

    use super::*;
    use crate::core::design::model_following::ltr_state_space;
    use crate::core::design::pipeline::run;
    use crate::core::lti::freq::{log_grid, responses_from_input};
    use crate::core::lti::statespace::StateSpace;

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs().max(1e-300)
    }

    /// The design with the parts the workload computes (no step responses) unwrapped.
    struct Parts {
        plant: std::sync::Arc<PlantAnalysis>,
        classical: std::sync::Arc<crate::core::design::classical::ClassicalDesign>,
        model_following: std::sync::Arc<crate::core::design::model_following::MfDesign>,
        bode: crate::core::design::pipeline::BodeSet,
    }

    fn parts(d: &Design) -> Parts {
        Parts {
            plant: d.plant.clone(),
            classical: d.classical.clone().expect("classical"),
            model_following: d.model_following.clone().expect("model following"),
            bode: d.bode.clone().expect("Bode data"),
        }
    }

    fn studio(w: &Workload) -> Parts {
        parts(&w.update().expect("update"))
    }

    #[test]
    fn update_matches_report_pipeline() {
        let w = Workload::paper();
        let out = studio(&w);
        // Same inputs, the app's grids: the σ sweeps do not depend on them.
        let app_grids = run(&w.model, &w.inputs).expect("pipeline");
        // The report's own inputs (base grid of 400 points): certified lower bounds, each within
        // CERT_REL_GAP of an attained value, so two grids agree to twice that.
        let report = run(&w.model, &DesignInputs::default()).expect("pipeline");
        let cert = 2.0 * crate::core::lti::robustness::CERT_REL_GAP;
        for (got, want, tol) in [
            (
                &out.classical.robustness,
                &app_grids.classical.robustness,
                0.0,
            ),
            (
                &out.model_following.robustness,
                &app_grids.model_following.robustness,
                0.0,
            ),
            (
                &out.classical.robustness,
                &report.classical.robustness,
                cert,
            ),
            (
                &out.model_following.robustness,
                &report.model_following.robustness,
                cert,
            ),
        ] {
            let (t, tw) = (
                got.tau_max_s.expect("τ_max"),
                want.tau_max_s.expect("τ_max"),
            );
            assert!(rel(t, tw) <= tol, "τ_max {t} vs {tw}");
            assert!(
                rel(got.sigma_min_min, want.sigma_min_min) <= tol,
                "σ_min {} vs {}",
                got.sigma_min_min,
                want.sigma_min_min
            );
        }
        let tau = |r: &crate::core::lti::robustness::Robustness| r.tau_max_s.unwrap_or(0.0);
        assert!((tau(&out.classical.robustness) - 0.27143).abs() < 1e-4);
        assert!((tau(&out.model_following.robustness) - 0.34860).abs() < 1e-3);
    }

    #[test]
    fn update_shapes_and_responses() {
        let w = Workload::paper();
        let out = studio(&w);
        let c = &out.classical;
        for l in [&c.locus_k22, &c.locus_kcf, &c.locus_k11] {
            assert_eq!(l.gains.len(), LOCUS_GAINS);
            assert!(l
                .branches
                .iter()
                .flatten()
                .all(|z| z.re.is_finite() && z.im.is_finite()));
        }
        assert_eq!(out.model_following.rho_locus.values.len(), 100);
        let omega = log_grid(0.01, 100.0, N_FREQ);
        assert_eq!(*out.bode.omega_rad_s, omega);
        // The model-following responses are those of the report's 4-state closed loop, and
        // equal those of the script's observer-based loop (plant x, compensator x̂,
        // u = −K_x x̂ − K_δ δ; the observer error is not excited by δ) to 1e-9 relative.
        let plant = &out.plant;
        let (sys, g) = (&plant.sys, &plant.g);
        let nx = sys.n_states();
        let kx = out.model_following.k.columns(0, nx).into_owned();
        let kd = out.model_following.k.columns(nx, 1).into_owned();
        let (comp, _, _) = ltr_state_space(plant, &kx, w.inputs.mf.ltr_q).expect("ltr");
        assert_eq!(comp, out.model_following.compensator.ss);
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
        let ob = responses_from_input(&observer_loop, 0, &omega).expect("responses");
        for (a, b) in out.bode.model_following.iter().zip(&ob) {
            assert_eq!(a.response.len(), N_FREQ);
            for (x, y) in a.response.iter().zip(&b.response) {
                assert!((x - y).norm() <= 1e-9 * y.norm().max(1e-300), "{x} vs {y}");
            }
        }
        // Locus end points: the k22 locus at k = 0 starts at the open-loop poles.
        let mut start: Vec<_> = c.locus_k22.branches.iter().map(|b| b[0]).collect();
        crate::core::lti::linalg::sort_roots(&mut start);
        for (a, b) in start.iter().zip(&out.plant.poles) {
            assert!((a - b).norm() < 1e-8);
        }
    }

    #[test]
    fn slider_session_gives_the_full_updates_results() {
        // After any sequence of slider moves, the session's pipeline gives what a fresh one
        // gives at the same inputs.
        let w = Workload::paper();
        let mut p = w.pipeline();
        for i in 0..14 {
            let inp = slider_inputs(&w.inputs, i);
            let got = parts(&p.update(&w.model, &inp).expect("slider update"));
            let fresh = parts(
                &Workload {
                    inputs: inp,
                    ..w.clone()
                }
                .update()
                .expect("full update"),
            );
            assert_eq!(got.classical, fresh.classical, "slider update {i}");
            assert_eq!(
                got.model_following.robustness, fresh.model_following.robustness,
                "slider update {i}"
            );
            assert_eq!(
                got.model_following.rho_locus, fresh.model_following.rho_locus,
                "slider update {i}"
            );
            assert_eq!(got.bode, fresh.bode, "slider update {i}");
        }
    }

    #[test]
    fn each_slider_update_moves_one_slider() {
        let base = Workload::paper().inputs;
        assert_eq!(slider_inputs(&base, 0), base);
        let key = |d: &DesignInputs| {
            [
                d.classical.k22,
                d.classical.kcf,
                d.classical.k11,
                d.classical.p,
                d.mf.rho,
                d.mf.ltr_q,
            ]
        };
        for i in 1..30 {
            let (a, b) = (
                key(&slider_inputs(&base, i - 1)),
                key(&slider_inputs(&base, i)),
            );
            let moved: Vec<usize> = (0..6).filter(|k| a[*k] != b[*k]).collect();
            assert_eq!(moved, [i % 6], "update {i}");
        }
    }

    #[test]
    fn slider_times_are_grouped_by_slider() {
        let w = Workload::paper();
        let t = run_slider_updates(&w, 12).expect("session");
        assert_eq!(t.total.len(), 12);
        for k in 0..SLIDERS.len() {
            assert!(t.slider_median(k) > 0.0);
        }
    }

    #[test]
    fn median_of_even_and_odd() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 2.0, 3.0]), 2.5);
        assert!(median(&[]).is_nan());
    }
}
