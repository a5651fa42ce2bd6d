//! The staged pipeline: both syntheses, their frequency and step responses and the
//! approximations, as named [`Stage`]s, each a function of exactly the inputs it reads and
//! memoized on them (compared by value). [`Pipeline::update`] recomputes only the stages whose
//! inputs changed and times each one; it is the single source of every number the report, the
//! app, the snapshots and the benchmark show.
//!
//! Dependencies (an arrow: "is read by"):
//!
//! ```text
//! model → plant → locus_k22 (–) · locus_kcf (k22) · locus_k11 (k22, kcf)
//!                 (each over its range extended to its own gain) → locus_markers (own gain)
//!               → classical_loop (k22, kcf, k11) → classical_forms → classical_sigma
//!                                      classical_forms, classical_sigma → classical_approx
//!                                                                      → classical_margins
//!               → classical_channels (k22, kcf, k11, p)
//!               → mf_problem (Q, followed model) → mf_lqr (ρ) → mf_loop → mf_sf_forms
//!                                                  mf_sf_forms → mf_sf_sigma → mf_sf_margins
//!                                                 → rho_sweep (ρ range, points) → rho_locus (ρ)
//!                                       mf_loop → mf_ltr (q_ltr) → mf_forms → mf_sigma
//!                                                        mf_forms, mf_sigma → mf_approx
//!                                                                           → mf_margins
//!   (a *_forms stage: the loop's evaluators of L and T, built once and shared)
//!   loops → responses (grid) · steps;  model, plant → literal (Eqs. 37–38)
//!   classical (k22, kcf, k11, p), classical_sigma, classical_margins → delay_steps
//!   mf_loop, mf_ltr, mf_sigma, mf_margins                          → delay_steps
//! ```
//!
//! A stage's memo key holds its inputs: scalars by value and upstream results as [`Dep`]s
//! (equal when they are the same result or equal values), so a stage whose upstream was
//! recomputed to an equal value is not recomputed either.

use std::sync::Arc;

use super::analytic::{literal_dipole, LiteralDipole, SigmaApprox};
pub use super::inputs::DesignInputs;

use super::classical::{
    check_classical, classical_approximation, classical_channels_from_unit, classical_loop,
    locus_at, locus_range, locus_shape, loop_robustness_with, unit_channel_tfs, ClassicalChannels,
    ClassicalDesign, ClassicalGains, ClassicalLocus, ClassicalLoop, LocusGains, SweepOptions,
};
use super::delay::{classical_delayed_loop, delay_steps, ltr_delayed_loop, DelaySteps};
use super::model::{Derivatives, DipoleDerivatives, Model, ELASTIC_TRANSPORT_DERIVATIVES_TOML};
use super::model_following::{
    ltr_approximation, ltr_kalman, ltr_loop_evaluator, ltr_robustness_with, ltr_with, mf_loop, Ltr,
    MfDesign, MfLoop, MfParams, MfProblem, RhoSweep,
};
use super::plant::{ChannelTf, PlantAnalysis};
use crate::core::error::CoreResult;
use crate::core::lti::freq::{adaptive_grid, log_grid, responses_of, FrequencyResponse};
use crate::core::lti::linalg::C64;
use crate::core::lti::margins::{loop_margins_with, LoopMargins};
use crate::core::lti::riccati::{CareSolution, KalmanSolution};
use crate::core::lti::rlocus::{ParametricLocus, RootLocus};
use crate::core::lti::robustness::{LoopEvaluator, Robustness};
use crate::core::lti::statespace::FreqEvaluator;
use crate::core::lti::step::{step_response_with, StepResponse};
use crate::core::par::join;

/// Which syntheses a pipeline runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum DesignChoice {
    /// Classical only.
    Classical,
    /// Model following only.
    ModelFollowing,
    /// Both.
    #[default]
    Both,
}

impl DesignChoice {
    /// The classical design is computed.
    pub fn classical(self) -> bool {
        self != DesignChoice::ModelFollowing
    }

    /// The model-following design is computed.
    pub fn model_following(self) -> bool {
        self != DesignChoice::Classical
    }
}

/// The frequency grid of the Bode responses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ResponseGrid {
    /// `sweep.n_base` log points over `sweep.omega_range_rad_s`, refined near the lightly
    /// damped poles and zeros of the plant and both closed loops ([`adaptive_grid`]).
    #[default]
    Adaptive,
    /// This many log points over `sweep.omega_range_rad_s` (python-control's fixed grid).
    Log(usize),
}

/// What a pipeline computes besides the designs' own numbers, and on which grids.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PipelineOptions {
    /// Which syntheses.
    pub designs: DesignChoice,
    /// The gains of the three classical loci.
    pub locus_gains: LocusGains,
    /// The Bode responses (open loop and both closed loops, so both designs), or none.
    pub responses: Option<ResponseGrid>,
    /// The step responses (both designs).
    pub steps: bool,
}

impl Default for PipelineOptions {
    /// Everything the app shows: both designs, adaptive loci and Bode grids, step responses.
    fn default() -> Self {
        PipelineOptions {
            designs: DesignChoice::Both,
            locus_gains: LocusGains::Adaptive,
            responses: Some(ResponseGrid::Adaptive),
            steps: true,
        }
    }
}

impl PipelineOptions {
    /// What `aeroservo report` prints: the chosen designs, no Bode or step responses.
    pub fn report(designs: DesignChoice) -> Self {
        PipelineOptions {
            designs,
            responses: None,
            steps: false,
            ..Default::default()
        }
    }
}

/// Bode data: α, q, q′ (all outputs) for the open loop from the first input, and both closed
/// loops from δ, on one grid.
#[derive(Clone, Debug, PartialEq)]
pub struct BodeSet {
    /// The frequencies (rad/s).
    pub omega_rad_s: Arc<Vec<f64>>,
    /// Open loop from input 0 (δE), one response per output.
    pub open_loop: Arc<Vec<FrequencyResponse>>,
    /// Classical closed loop from δ.
    pub classical: Arc<Vec<FrequencyResponse>>,
    /// Model-following closed loop from δ.
    pub model_following: Arc<Vec<FrequencyResponse>>,
}

/// Step responses of all outputs.
#[derive(Clone, Debug, PartialEq)]
pub struct StepSet {
    /// Open loop, unit step on input 0 (δE).
    pub open_loop: Arc<StepResponse>,
    /// Classical, unit step on δ.
    pub classical: Arc<StepResponse>,
    /// Model following, unit step on δ.
    pub model_following: Arc<StepResponse>,
}

/// Eqs. 37–38 and the source of the derivatives they use.
pub type Literal = Option<(LiteralDipole, &'static str)>;

/// The named stages, in the order [`Pipeline::update`] runs them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Stage {
    /// Open-loop analysis ([`PlantAnalysis`]).
    Plant,
    /// Root locus versus k22 (Fig. 4).
    LocusK22,
    /// Root locus versus kcf (Fig. 5).
    LocusKcf,
    /// Root locus versus k11 (Fig. 6).
    LocusK11,
    /// The three loci's markers at the current gains ([`locus_at`]; the loci themselves do not
    /// depend on their own gain inside its range).
    LocusMarkers,
    /// Classical loop poles and the loop at the plant input ([`classical_loop`]).
    ClassicalLoop,
    /// Classical closed loop from δ and its channels ([`classical_channels`]).
    ClassicalChannels,
    /// The classical loop's evaluators of L and T ([`LoopEvaluator`]), shared by its σ, its
    /// approximation and its margins.
    ClassicalForms,
    /// Classical σ_min and τ_max.
    ClassicalSigma,
    /// Eq. 33 approximation.
    ClassicalApprox,
    /// Exact delay, loop-at-a-time and disk margins of the classical loop
    /// ([`crate::core::lti::margins`]).
    ClassicalMargins,
    /// The augmented model-following LQR problem ([`MfProblem::new`]).
    MfProblem,
    /// The LQR at the current ρ.
    MfLqr,
    /// The ρ values and the symmetric locus over them ([`MfProblem::rho_sweep`]).
    RhoSweep,
    /// The ρ locus with its current-ρ markers ([`MfProblem::rho_locus_on`]).
    RhoLocus,
    /// The state-feedback closed loop ([`mf_loop`]).
    MfLoop,
    /// The state-feedback loop's evaluators (as [`Stage::ClassicalForms`]).
    MfSfForms,
    /// σ_min and τ_max of the state-feedback loop.
    MfSfSigma,
    /// Exact and disk margins of the state-feedback loop.
    MfSfMargins,
    /// The LTR Kalman filter and compensator ([`ltr`]).
    MfLtr,
    /// The LTR loop's evaluators (as [`Stage::ClassicalForms`]).
    MfForms,
    /// σ_min and τ_max with the LTR compensator.
    MfSigma,
    /// Eq. 42 approximation.
    MfApprox,
    /// Exact and disk margins with the LTR compensator.
    MfMargins,
    /// Bode responses (grid and the three responses).
    Responses,
    /// Step responses.
    Steps,
    /// Step responses with a true delay at the plant input ([`super::delay`]).
    DelaySteps,
    /// Eqs. 37–38.
    Literal,
    /// Assembling the designs from their stages.
    Assemble,
}

impl Stage {
    /// All stages, in run order.
    pub const ALL: [Stage; 29] = [
        Stage::Plant,
        Stage::LocusK22,
        Stage::LocusKcf,
        Stage::LocusK11,
        Stage::LocusMarkers,
        Stage::ClassicalLoop,
        Stage::ClassicalChannels,
        Stage::ClassicalForms,
        Stage::ClassicalSigma,
        Stage::ClassicalApprox,
        Stage::ClassicalMargins,
        Stage::MfProblem,
        Stage::MfLqr,
        Stage::RhoSweep,
        Stage::RhoLocus,
        Stage::MfLoop,
        Stage::MfSfForms,
        Stage::MfSfSigma,
        Stage::MfSfMargins,
        Stage::MfLtr,
        Stage::MfForms,
        Stage::MfSigma,
        Stage::MfApprox,
        Stage::MfMargins,
        Stage::Responses,
        Stage::Steps,
        Stage::DelaySteps,
        Stage::Literal,
        Stage::Assemble,
    ];

    /// The stage's name (bench output, JSON keys).
    pub fn name(self) -> &'static str {
        match self {
            Stage::Plant => "plant",
            Stage::LocusK22 => "locus_k22",
            Stage::LocusKcf => "locus_kcf",
            Stage::LocusK11 => "locus_k11",
            Stage::LocusMarkers => "locus_markers",
            Stage::ClassicalLoop => "classical_loop",
            Stage::ClassicalChannels => "classical_channels",
            Stage::ClassicalForms => "classical_forms",
            Stage::ClassicalSigma => "classical_sigma",
            Stage::ClassicalApprox => "classical_approx",
            Stage::ClassicalMargins => "classical_margins",
            Stage::MfProblem => "mf_problem",
            Stage::MfLqr => "mf_lqr",
            Stage::RhoSweep => "rho_sweep",
            Stage::RhoLocus => "rho_locus",
            Stage::MfLoop => "mf_loop",
            Stage::MfSfForms => "mf_sf_forms",
            Stage::MfSfSigma => "mf_sf_sigma",
            Stage::MfSfMargins => "mf_sf_margins",
            Stage::MfLtr => "mf_ltr",
            Stage::MfForms => "mf_forms",
            Stage::MfSigma => "mf_sigma",
            Stage::MfApprox => "mf_approx",
            Stage::MfMargins => "mf_margins",
            Stage::Responses => "responses",
            Stage::Steps => "steps",
            Stage::DelaySteps => "delay_steps",
            Stage::Literal => "literal",
            Stage::Assemble => "assemble",
        }
    }
}

/// Seconds each [`Stage`] spent computing in one update (0 where its result was reused; NaN
/// on wasm32, which has no clock here).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct StageTimes(pub [f64; Stage::ALL.len()]);

impl StageTimes {
    /// Seconds of one stage.
    pub fn get(&self, s: Stage) -> f64 {
        self.0[s as usize]
    }

    /// The stages that were recomputed (time > 0), in run order.
    pub fn recomputed(&self) -> Vec<Stage> {
        Stage::ALL
            .into_iter()
            .filter(|s| self.get(*s) > 0.0)
            .collect()
    }

    fn slot(&mut self, s: Stage) -> &mut f64 {
        &mut self.0[s as usize]
    }

    /// Adds another update's stage times (the two designs', timed on their own threads).
    fn add(&mut self, other: &StageTimes) {
        for (a, b) in self.0.iter_mut().zip(other.0) {
            *a += b;
        }
    }
}

/// The result of one [`Pipeline::update`]: every stage's output for one model and one set of
/// inputs (the parts the options left out are `None`).
#[derive(Clone, Debug)]
pub struct Design {
    /// The model.
    pub model: Arc<Model>,
    /// The inputs used.
    pub inputs: DesignInputs,
    /// The options used.
    pub options: PipelineOptions,
    /// Open-loop analysis.
    pub plant: Arc<PlantAnalysis>,
    /// Classical design.
    pub classical: Option<Arc<ClassicalDesign>>,
    /// Model-following design with LTR.
    pub model_following: Option<Arc<MfDesign>>,
    /// Bode data.
    pub bode: Option<BodeSet>,
    /// Step responses.
    pub steps: Option<StepSet>,
    /// Eqs. 37–38, when derivatives are available (see [`literal_for`]).
    pub literal: Literal,
    /// Margins beyond the σ bound of each loop.
    pub margins: MarginSet,
    /// The delayed loops simulated (with the step responses).
    pub delay: DelaySet,
    /// Seconds each stage spent in this update.
    pub times: StageTimes,
}

/// A [`Design`] with every part computed (both syntheses, Bode and step responses): what the
/// app's views and the snapshots draw.
#[derive(Clone, Debug)]
pub struct Studio {
    /// The pipeline's result this view was taken from.
    pub design: Arc<Design>,
    /// The model.
    pub model: Arc<Model>,
    /// The inputs used.
    pub inputs: DesignInputs,
    /// Open-loop analysis.
    pub plant: Arc<PlantAnalysis>,
    /// Classical design.
    pub classical: Arc<ClassicalDesign>,
    /// Model-following design with LTR.
    pub model_following: Arc<MfDesign>,
    /// Bode data.
    pub bode: BodeSet,
    /// Step responses.
    pub steps: StepSet,
    /// Eqs. 37–38.
    pub literal: Literal,
    /// The classical loop with a delay at the plant input, simulated.
    pub classical_delay: Arc<DelaySteps>,
    /// The model-following loop (LTR compensator) with a delay at the plant input, simulated.
    pub mf_delay: Arc<DelaySteps>,
}

impl Studio {
    /// The complete view of `design`, or an error naming the missing part (a pipeline whose
    /// options left it out).
    pub fn new(design: Arc<Design>) -> CoreResult<Self> {
        let missing = |what: &str| {
            crate::core::error::numerical("pipeline", format!("the {what} was not computed"))
        };
        Ok(Studio {
            model: design.model.clone(),
            inputs: design.inputs,
            plant: design.plant.clone(),
            classical: design
                .classical
                .clone()
                .ok_or_else(|| missing("classical design"))?,
            model_following: design
                .model_following
                .clone()
                .ok_or_else(|| missing("model-following design"))?,
            bode: design.bode.clone().ok_or_else(|| missing("Bode data"))?,
            steps: design
                .steps
                .clone()
                .ok_or_else(|| missing("step responses"))?,
            literal: design.literal.clone(),
            classical_delay: design
                .delay
                .classical
                .clone()
                .ok_or_else(|| missing("classical delayed loop"))?,
            mf_delay: design
                .delay
                .ltr
                .clone()
                .ok_or_else(|| missing("model-following delayed loop"))?,
            design,
        })
    }
}

/// One loop's margins: `None` inside when its nominal closed loop is unstable.
pub type Margins = Arc<Option<LoopMargins>>;

/// The margins beyond the σ bound ([`crate::core::lti::margins`]) of the three loops broken
/// at the plant input, each on the grid of its own certified σ sweep (`None`: design not
/// computed).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MarginSet {
    /// The classical loop K·G(s).
    pub classical: Option<Margins>,
    /// The model-following state-feedback loop K_x(sI − A)⁻¹B.
    pub state_feedback: Option<Margins>,
    /// The loop with the LTR compensator K(s)G(s).
    pub ltr: Option<Margins>,
}

/// The delayed loops simulated ([`super::delay`]), computed with the step responses (`None`:
/// not asked for or design not computed).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DelaySet {
    /// The classical loop.
    pub classical: Option<Arc<DelaySteps>>,
    /// The loop with the LTR compensator.
    pub ltr: Option<Arc<DelaySteps>>,
}

/// Step-response horizon and sample time (s).
pub const STEP_TIME_S: (f64, f64) = (10.0, 0.01);

/// An upstream result in a memo key: equal when it is the same result or an equal value.
#[derive(Debug)]
pub struct Dep<T>(pub Arc<T>);

impl<T> Clone for Dep<T> {
    fn clone(&self) -> Self {
        Dep(self.0.clone())
    }
}

impl<T: PartialEq> PartialEq for Dep<T> {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.0, &other.0) || *self.0 == *other.0
    }
}

impl<T> std::ops::Deref for Dep<T> {
    type Target = T;
    fn deref(&self) -> &T {
        &self.0
    }
}

/// One stage's memo: the key (its inputs) it last ran on and its result.
#[derive(Debug)]
struct Memo<K, V>(Option<(K, Arc<V>)>);

impl<K, V> Default for Memo<K, V> {
    fn default() -> Self {
        Memo(None)
    }
}

impl<K: PartialEq, V> Memo<K, V> {
    /// The result for `key`: the stored one when `key` equals the last key, else `f(&key)`
    /// (its time added to `seconds`). `f` sees only the key, so the result is a function of
    /// exactly the inputs compared.
    fn get(
        &mut self,
        key: K,
        seconds: &mut f64,
        f: impl FnOnce(&K) -> CoreResult<V>,
    ) -> CoreResult<Arc<V>> {
        if let Some((k, v)) = &self.0 {
            if *k == key {
                return Ok(v.clone());
            }
        }
        let t0 = clock::now();
        let v = Arc::new(f(&key)?);
        *seconds += clock::since(t0);
        self.0 = Some((key, v.clone()));
        Ok(v)
    }
}

#[cfg(not(target_arch = "wasm32"))]
mod clock {
    //! Stage timing natively: a monotonic `Instant`.

    pub fn now() -> std::time::Instant {
        std::time::Instant::now()
    }
    pub fn since(t0: std::time::Instant) -> f64 {
        // At least a nanosecond, so a recomputed stage never reads as reused.
        t0.elapsed().as_secs_f64().max(1e-9)
    }
}

#[cfg(target_arch = "wasm32")]
mod clock {
    //! No clock on wasm32 (`std::time::Instant::now` panics there): a start time holds nothing
    //! and every stage time reads NaN.

    /// A start time that holds nothing (zero-sized; a value rather than `()`, so that
    /// `let t0 = now();` reads the same as natively).
    #[derive(Clone, Copy, Debug)]
    pub struct Start;

    pub fn now() -> Start {
        Start
    }
    pub fn since(_: Start) -> f64 {
        f64::NAN
    }
}

type P = Dep<PlantAnalysis>;
/// A loop's shared evaluators as a memo key.
type Forms = Dep<LoopEvaluator>;
type M = Dep<Model>;

/// The memoized stages (see the module docs for what each reads). Each memo's key type spells
/// out the inputs of its stage, which is the point (so the types are long).
#[allow(clippy::type_complexity)]
#[derive(Debug, Default)]
struct Memos {
    plant: Memo<M, PlantAnalysis>,
    loci: [Memo<(P, ClassicalGains, (f64, f64), LocusGains), RootLocus>; 3],
    locus_markers: [Memo<(P, Dep<RootLocus>, ClassicalGains), RootLocus>; 3],
    classical_loop: Memo<(P, ClassicalGains), ClassicalLoop>,
    classical_unit_tfs: Memo<(P, M, ClassicalGains), Vec<ChannelTf>>,
    classical_channels: Memo<(P, M, ClassicalGains), ClassicalChannels>,
    classical_forms: Memo<Dep<ClassicalLoop>, LoopEvaluator>,
    classical_sigma: Memo<(P, Dep<ClassicalLoop>, Forms, SweepOptions), Robustness>,
    classical_approx:
        Memo<(P, Dep<ClassicalLoop>, Forms, Dep<Robustness>, SweepOptions), SigmaApprox>,
    classical: Memo<ClassicalParts, ClassicalDesign>,
    classical_margins: Memo<(Forms, Dep<Robustness>), Option<LoopMargins>>,
    mf_sf_margins: Memo<(Forms, Dep<Robustness>), Option<LoopMargins>>,
    mf_margins: Memo<(Forms, Dep<Robustness>), Option<LoopMargins>>,
    mf_problem: Memo<(P, M, [f64; 2], super::model_following::FollowedModel), MfProblem>,
    mf_lqr: Memo<(Dep<MfProblem>, f64), CareSolution>,
    rho_sweep: Memo<(Dep<MfProblem>, (f64, f64), usize), RhoSweep>,
    rho_locus: Memo<(Dep<MfProblem>, Dep<RhoSweep>, Dep<CareSolution>, f64), ParametricLocus>,
    mf_loop: Memo<(P, M, Dep<MfProblem>, Dep<CareSolution>), MfLoop>,
    mf_sf_forms: Memo<Dep<MfLoop>, LoopEvaluator>,
    mf_sf_sigma: Memo<(P, Dep<MfLoop>, Forms, SweepOptions), Robustness>,
    mf_kalman: Memo<(P, f64), KalmanSolution>,
    mf_ltr: Memo<(P, Dep<MfLoop>, Dep<KalmanSolution>, f64), Ltr>,
    mf_forms: Memo<(P, Dep<Ltr>), LoopEvaluator>,
    mf_sigma: Memo<(P, Dep<MfLoop>, Dep<Ltr>, Forms, SweepOptions), Robustness>,
    mf_approx: Memo<
        (
            P,
            Dep<MfLoop>,
            Dep<Ltr>,
            Forms,
            Dep<Robustness>,
            SweepOptions,
        ),
        SigmaApprox,
    >,
    model_following: Memo<MfParts, MfDesign>,
    grid: Memo<(Vec<C64>, SweepOptions, ResponseGrid), Vec<f64>>,
    evaluators: EvaluatorMemos,
    responses: ResponseMemos,
    steps: StepMemos,
    literal: Memo<(M, P), Literal>,
}

/// The Bode responses' memos: each on its system's stage and the grid.
#[allow(clippy::type_complexity)]
#[derive(Debug, Default)]
struct ResponseMemos {
    open_loop: Memo<(P, Dep<Vec<f64>>), Vec<FrequencyResponse>>,
    classical: Memo<(Dep<ClassicalChannels>, Dep<Vec<f64>>), Vec<FrequencyResponse>>,
    model_following: Memo<(Dep<MfLoop>, Dep<Vec<f64>>), Vec<FrequencyResponse>>,
}

/// Each system's evaluator, built once per system (the adaptive grid moves with the closed-loop
/// poles, so any gain moves it and every response is sampled again) and shared by its Bode and
/// step responses.
#[derive(Debug, Default)]
struct EvaluatorMemos {
    open_loop: Memo<P, FreqEvaluator>,
    classical: Memo<Dep<ClassicalChannels>, FreqEvaluator>,
    model_following: Memo<Dep<MfLoop>, FreqEvaluator>,
}

/// The step responses' memos: each on its system's stage (the delayed ones also on the σ
/// bound and the margins).
#[allow(clippy::type_complexity)]
#[derive(Debug, Default)]
struct StepMemos {
    open_loop: Memo<P, StepResponse>,
    classical: Memo<Dep<ClassicalChannels>, StepResponse>,
    model_following: Memo<Dep<MfLoop>, StepResponse>,
    classical_delay: Memo<(P, M, ClassicalGains, Dep<Robustness>, MarginsDep), DelaySteps>,
    mf_delay: Memo<(P, M, Dep<MfLoop>, Dep<Ltr>, Dep<Robustness>, MarginsDep), DelaySteps>,
}

/// A loop's margins as a memo key.
type MarginsDep = Dep<Option<LoopMargins>>;

type ClassicalParts = (
    ClassicalGains,
    [Dep<RootLocus>; 3],
    Dep<ClassicalLoop>,
    Dep<ClassicalChannels>,
    Dep<Robustness>,
    Dep<SigmaApprox>,
);

type MfParts = (
    MfParams,
    Dep<CareSolution>,
    Dep<MfLoop>,
    Dep<ParametricLocus>,
    Dep<Robustness>,
    Dep<Ltr>,
    Dep<Robustness>,
    Dep<SigmaApprox>,
);

/// The staged, memoized computation of both designs (see the module docs).
#[derive(Debug, Default)]
pub struct Pipeline {
    options: PipelineOptions,
    model: Option<Arc<Model>>,
    memos: Memos,
}

impl Pipeline {
    /// A pipeline computing what `options` ask for (nothing computed yet).
    pub fn new(options: PipelineOptions) -> Self {
        Pipeline {
            options,
            ..Default::default()
        }
    }

    /// The options.
    pub fn options(&self) -> PipelineOptions {
        self.options
    }

    /// The design for `model` and `inputs`, recomputing only the stages whose inputs differ
    /// from the ones they last ran on. The inputs are checked first
    /// ([`DesignInputs::validate`]); on an error the stages computed before it keep their
    /// results.
    pub fn update(&mut self, model: &Model, inputs: &DesignInputs) -> CoreResult<Arc<Design>> {
        inputs.validate()?;
        let opts = self.options;
        let mut times = StageTimes::default();
        let model = match &self.model {
            Some(m) if **m == *model => m.clone(),
            _ => {
                let m = Arc::new(model.clone());
                self.model = Some(m.clone());
                m
            }
        };
        let mem = &mut self.memos;
        let m = Dep(model.clone());
        let plant = mem.plant.get(m.clone(), times.slot(Stage::Plant), |m| {
            PlantAnalysis::new(m)
        })?;
        let p = Dep(plant.clone());

        // The two designs share only the plant: computed side by side (two threads natively;
        // one after the other on wasm32), each timing its own stages.
        let classical_block = || -> CoreResult<_> {
            let mut times = StageTimes::default();
            let mut classical_parts = None;
            let mut classical_margins = None;
            let mut margin = None;
            if opts.designs.classical() {
                let g = inputs.classical;
                check_classical(&plant, &g)?;
                // The three loci and the loop chain (loop, channels, σ, margins) both start
                // from the gains: side by side.
                let loci_part = || -> CoreResult<_> {
                    let mut times = StageTimes::default();
                    let loci = [
                        (ClassicalLocus::K22, Stage::LocusK22),
                        (ClassicalLocus::Kcf, Stage::LocusKcf),
                        (ClassicalLocus::K11, Stage::LocusK11),
                    ];
                    let mut locus = Vec::with_capacity(3);
                    let memos = mem.loci.iter_mut().zip(mem.locus_markers.iter_mut());
                    for ((which, stage), (memo, markers)) in loci.into_iter().zip(memos) {
                        let grid = opts.locus_gains;
                        let range =
                            locus_range(&plant, which, &g, which.range(&inputs.ranges), grid);
                        let key = (p.clone(), which.shape_gains(&g), range, grid);
                        let shape = Dep(memo.get(key, times.slot(stage), |(p, g, r, grid)| {
                            locus_shape(p, which, g, *r, *grid)
                        })?);
                        locus.push(Dep(markers.get(
                            (p.clone(), shape, which.gains_read(&g)),
                            times.slot(Stage::LocusMarkers),
                            |(p, shape, g)| locus_at(p, which, g, shape),
                        )?));
                    }
                    Ok((times, locus))
                };
                let loop_part = || -> CoreResult<_> {
                    let mut times = StageTimes::default();
                    let feedback_gains = ClassicalGains { p: 0.0, ..g };
                    let lp = Dep(mem.classical_loop.get(
                        (p.clone(), feedback_gains),
                        times.slot(Stage::ClassicalLoop),
                        |(p, g)| classical_loop(p, g),
                    )?);
                    // The channels' zeros at p = 1, rescaled by p (a p move costs no QZ).
                    let unit = mem.classical_unit_tfs.get(
                        (p.clone(), m.clone(), ClassicalGains { p: 1.0, ..g }),
                        times.slot(Stage::ClassicalChannels),
                        // `lp` is the loop of the same feedback gains (part of the key).
                        |(p, m, g)| unit_channel_tfs(p, &m.outputs, g, &lp),
                    )?;
                    let ch = Dep(mem.classical_channels.get(
                        (p.clone(), m.clone(), g),
                        times.slot(Stage::ClassicalChannels),
                        |(p, m, g)| classical_channels_from_unit(p, &m.outputs, g, &unit),
                    )?);
                    let forms = Dep(mem.classical_forms.get(
                        lp.clone(),
                        times.slot(Stage::ClassicalForms),
                        |lp| Ok(LoopEvaluator::new(&lp.loop_ss)),
                    )?);
                    let rob = Dep(mem.classical_sigma.get(
                        (p.clone(), lp.clone(), forms.clone(), inputs.sweep),
                        times.slot(Stage::ClassicalSigma),
                        |(p, lp, f, sweep)| {
                            loop_robustness_with(p, f, &lp.closed_loop_poles, sweep)
                        },
                    )?);
                    let approx = Dep(mem.classical_approx.get(
                        (
                            p.clone(),
                            lp.clone(),
                            forms.clone(),
                            rob.clone(),
                            inputs.sweep,
                        ),
                        times.slot(Stage::ClassicalApprox),
                        |(p, lp, f, rob, sweep)| {
                            classical_approximation(p, &lp.k, f, &lp.closed_loop_poles, rob, sweep)
                        },
                    )?);
                    let cm = mem.classical_margins.get(
                        (forms, rob.clone()),
                        times.slot(Stage::ClassicalMargins),
                        |(f, rob)| loop_margins_with(f, &rob.omega_rad_s, rob.nominal_stable),
                    )?;
                    Ok((times, lp, ch, rob, approx, cm))
                };
                let (loci_out, loop_out) = join(loci_part, loop_part);
                let (t_loci, locus) = loci_out?;
                let (t_loop, lp, ch, rob, approx, cm) = loop_out?;
                times.add(&t_loci);
                times.add(&t_loop);
                margin = Some(cm.clone());
                let [l22, lcf, l11]: [Dep<RootLocus>; 3] = locus.try_into().map_err(|_| {
                    crate::core::error::numerical("pipeline", "three loci expected")
                })?;
                classical_margins = Some(Dep(cm));
                classical_parts = Some((g, [l22, lcf, l11], lp, ch, rob, approx));
            }
            Ok((times, classical_parts, classical_margins, margin))
        };
        let mf_block = || -> CoreResult<_> {
            let mut times = StageTimes::default();
            let mut mf_parts = None;
            let mut mf_margins = None;
            let (mut sf_margin, mut ltr_margin) = (None, None);
            if opts.designs.model_following() {
                let mf = inputs.mf;
                let problem = Dep(mem.mf_problem.get(
                    (p.clone(), m.clone(), mf.q_weights, mf.model),
                    times.slot(Stage::MfProblem),
                    |(p, m, q, fm)| {
                        let params = MfParams {
                            q_weights: *q,
                            model: *fm,
                            ..MfParams::default()
                        };
                        MfProblem::new(p, &m.followed_plant().c, &params)
                    },
                )?);
                let lqr = Dep(mem.mf_lqr.get(
                    (problem.clone(), mf.rho),
                    times.slot(Stage::MfLqr),
                    |(pr, rho)| pr.solve(*rho),
                )?);
                // The ρ locus and the loop chain (state feedback, LTR, σ, margins) both start
                // from the LQR: side by side too.
                let rho_part = || -> CoreResult<_> {
                    let mut times = StageTimes::default();
                    let sweep = Dep(mem.rho_sweep.get(
                        (problem.clone(), mf.rho_range, mf.rho_points),
                        times.slot(Stage::RhoSweep),
                        |(pr, range, points)| pr.rho_sweep(*range, *points),
                    )?);
                    let rho_locus = Dep(mem.rho_locus.get(
                        (problem.clone(), sweep, lqr.clone(), mf.rho),
                        times.slot(Stage::RhoLocus),
                        |(pr, sw, lqr, rho)| pr.rho_locus_on(sw, lqr, *rho),
                    )?);
                    Ok((times, rho_locus))
                };
                let chain = || -> CoreResult<_> {
                    let mut times = StageTimes::default();
                    let lp = Dep(mem.mf_loop.get(
                        (p.clone(), m.clone(), problem.clone(), lqr.clone()),
                        times.slot(Stage::MfLoop),
                        |(p, m, pr, lqr)| mf_loop(p, &m.outputs, pr, lqr),
                    )?);
                    // The state-feedback loop's σ and margins and the LTR chain both start
                    // from the loop: side by side.
                    let sf_part = || -> CoreResult<_> {
                        let mut times = StageTimes::default();
                        let sf_forms = Dep(mem.mf_sf_forms.get(
                            lp.clone(),
                            times.slot(Stage::MfSfForms),
                            |lp| Ok(LoopEvaluator::new(&lp.sf_loop)),
                        )?);
                        let sf_rob = Dep(mem.mf_sf_sigma.get(
                            (p.clone(), lp.clone(), sf_forms.clone(), inputs.sweep),
                            times.slot(Stage::MfSfSigma),
                            |(p, lp, f, sweep)| {
                                loop_robustness_with(p, f, &lp.closed_loop_poles, sweep)
                            },
                        )?);
                        let sf_margin = mem.mf_sf_margins.get(
                            (sf_forms, sf_rob.clone()),
                            times.slot(Stage::MfSfMargins),
                            |(f, rob)| loop_margins_with(f, &rob.omega_rad_s, rob.nominal_stable),
                        )?;
                        Ok((times, sf_rob, sf_margin))
                    };
                    let ltr_part = || -> CoreResult<_> {
                        let mut times = StageTimes::default();
                        // The Kalman filter depends on q only (a ρ move keeps it).
                        let kf = Dep(mem.mf_kalman.get(
                            (p.clone(), mf.ltr_q),
                            times.slot(Stage::MfLtr),
                            |(p, q)| ltr_kalman(p, *q),
                        )?);
                        let l = Dep(mem.mf_ltr.get(
                            (p.clone(), lp.clone(), kf, mf.cancel_tol),
                            times.slot(Stage::MfLtr),
                            |(p, lp, kf, tol)| ltr_with(p, &lp.kx, kf, *tol),
                        )?);
                        let forms = Dep(mem.mf_forms.get(
                            (p.clone(), l.clone()),
                            times.slot(Stage::MfForms),
                            |(p, l)| ltr_loop_evaluator(p, l),
                        )?);
                        let rob = Dep(mem.mf_sigma.get(
                            (
                                p.clone(),
                                lp.clone(),
                                l.clone(),
                                forms.clone(),
                                inputs.sweep,
                            ),
                            times.slot(Stage::MfSigma),
                            |(p, lp, l, f, sweep)| ltr_robustness_with(p, lp, l, f, sweep),
                        )?);
                        // The approximation and the margins read σ: side by side.
                        let approx_part = || -> CoreResult<_> {
                            let mut times = StageTimes::default();
                            let approx = Dep(mem.mf_approx.get(
                                (
                                    p.clone(),
                                    lp.clone(),
                                    l.clone(),
                                    forms.clone(),
                                    rob.clone(),
                                    inputs.sweep,
                                ),
                                times.slot(Stage::MfApprox),
                                |(p, lp, l, f, rob, sweep)| {
                                    ltr_approximation(p, lp, l, f, rob, sweep)
                                },
                            )?);
                            Ok((times, approx))
                        };
                        let margins_part = || -> CoreResult<_> {
                            let mut times = StageTimes::default();
                            let lm = mem.mf_margins.get(
                                (forms.clone(), rob.clone()),
                                times.slot(Stage::MfMargins),
                                |(f, rob)| {
                                    loop_margins_with(f, &rob.omega_rad_s, rob.nominal_stable)
                                },
                            )?;
                            Ok((times, lm))
                        };
                        let (approx_out, margins_out) = join(approx_part, margins_part);
                        let (t_a, approx) = approx_out?;
                        let (t_m, lm) = margins_out?;
                        times.add(&t_a);
                        times.add(&t_m);
                        Ok((times, l, rob, approx, lm))
                    };
                    let (sf_out, ltr_out) = join(sf_part, ltr_part);
                    let (t_s, sf_rob, sf_margin) = sf_out?;
                    let (t_l, l, rob, approx, lm) = ltr_out?;
                    times.add(&t_s);
                    times.add(&t_l);
                    Ok((times, lp, sf_rob, sf_margin, l, rob, approx, lm))
                };
                let (rho_out, chain_out) = join(rho_part, chain);
                let (t_r, rho_locus) = rho_out?;
                let (t_l, lp, sf_rob, sf, l, rob, approx, lm) = chain_out?;
                times.add(&t_r);
                times.add(&t_l);
                sf_margin = Some(sf);
                ltr_margin = Some(lm.clone());
                mf_margins = Some(Dep(lm));
                mf_parts = Some((mf, lqr, lp, rho_locus, sf_rob, l, rob, approx));
            }
            Ok((times, mf_parts, mf_margins, sf_margin, ltr_margin))
        };
        let (classical_out, mf_out) = join(classical_block, mf_block);
        let (t_c, classical_parts, classical_margins, classical_margin) = classical_out?;
        let (t_m, mf_parts, mf_margins, sf_margin, ltr_margin) = mf_out?;
        times.add(&t_c);
        times.add(&t_m);
        let margins = MarginSet {
            classical: classical_margin,
            state_feedback: sf_margin,
            ltr: ltr_margin,
        };

        // Responses need both closed loops.
        let both = classical_parts.as_ref().zip(mf_parts.as_ref());
        // Each system's evaluator (with its modal form), built once per system and shared by
        // its Bode response, its step response and the delayed loop's undelayed response
        // (timed with the Bode responses when they are computed, else with the steps).
        let evs = match (opts.responses.is_some() || opts.steps, both) {
            (true, Some((c, f))) => {
                let stage = match opts.responses {
                    Some(_) => Stage::Responses,
                    None => Stage::Steps,
                };
                let t = times.slot(stage);
                let r = &mut mem.evaluators;
                let ol = r
                    .open_loop
                    .get(p.clone(), t, |p| Ok(FreqEvaluator::new_sweep(&p.sys)))?;
                let cl = r.classical.get(c.3.clone(), t, |ch| {
                    Ok(FreqEvaluator::new_sweep(&ch.closed_loop))
                })?;
                let mf = r.model_following.get(f.2.clone(), t, |lp| {
                    Ok(FreqEvaluator::new_sweep(&lp.closed_loop))
                })?;
                Some((ol, cl, mf))
            }
            _ => None,
        };
        let bode = match (opts.responses, both, &evs) {
            (Some(grid), Some((c, f)), Some((ev_ol, ev_c, ev_mf))) => {
                let (ch, lp, mfl) = (&c.3, &c.2, &f.2);
                let features: Vec<C64> = match grid {
                    ResponseGrid::Adaptive => plant
                        .poles
                        .iter()
                        .chain(lp.closed_loop_poles.iter())
                        .chain(mfl.state_feedback_poles.iter())
                        .chain(
                            plant
                                .transfer_functions
                                .iter()
                                .flat_map(|t| t.zpk.zeros.iter()),
                        )
                        .copied()
                        .collect(),
                    ResponseGrid::Log(_) => Vec::new(),
                };
                let t = times.slot(Stage::Responses);
                let omega = Dep(mem.grid.get(
                    (features, inputs.sweep, grid),
                    t,
                    |(features, sweep, grid)| {
                        let (w0, w1) = sweep.omega_range_rad_s;
                        Ok(match grid {
                            ResponseGrid::Adaptive => adaptive_grid(w0, w1, sweep.n_base, features),
                            ResponseGrid::Log(n) => log_grid(w0, w1, *n),
                        })
                    },
                )?);
                let r = &mut mem.responses;
                let open_loop = r.open_loop.get((p.clone(), omega.clone()), t, |(_, w)| {
                    responses_of(ev_ol, 0, w)
                })?;
                let classical = r.classical.get((ch.clone(), omega.clone()), t, |(_, w)| {
                    responses_of(ev_c, 0, w)
                })?;
                let model_following =
                    r.model_following
                        .get((mfl.clone(), omega.clone()), t, |(_, w)| {
                            responses_of(ev_mf, 0, w)
                        })?;
                Some(BodeSet {
                    omega_rad_s: omega.0,
                    open_loop,
                    classical,
                    model_following,
                })
            }
            _ => None,
        };
        // The step responses from the evaluators' modal forms where they have one
        // ([`step_response_with`]; the evaluators are functions of the same systems as the
        // memo keys).
        let steps = match (opts.steps, both, &evs) {
            (true, Some((c, f)), Some((ev_ol, ev_c, ev_mf))) => {
                let t = times.slot(Stage::Steps);
                let (tf, dt) = STEP_TIME_S;
                let r = &mut mem.steps;
                let open_loop = r.open_loop.get(p.clone(), t, |p| {
                    step_response_with(&p.sys, ev_ol, 0, tf, dt)
                })?;
                let classical = r.classical.get(c.3.clone(), t, |ch| {
                    step_response_with(&ch.closed_loop, ev_c, 0, tf, dt)
                })?;
                let model_following = r.model_following.get(f.2.clone(), t, |lp| {
                    step_response_with(&lp.closed_loop, ev_mf, 0, tf, dt)
                })?;
                Some(StepSet {
                    open_loop,
                    classical,
                    model_following,
                })
            }
            _ => None,
        };
        let mut delay = DelaySet::default();
        if opts.steps {
            let t = times.slot(Stage::DelaySteps);
            if let (Some(c), Some(cm)) = (&classical_parts, &classical_margins) {
                let key = (p.clone(), m.clone(), c.0, c.4.clone(), cm.clone());
                delay.classical = Some(mem.steps.classical_delay.get(
                    key,
                    t,
                    |(p, m, g, rob, cm)| {
                        let dl = classical_delayed_loop(p, m, g)?;
                        // τ = 0: the design's closed loop (the same system; a function of
                        // the key's plant, model and gains).
                        let undelayed = evs.as_ref().map(|e| (&c.3.closed_loop, &*e.1));
                        delay_steps(&dl, undelayed, rob.tau_max_s, cm.0.as_ref().as_ref())
                    },
                )?);
            }
            if let (Some(f), Some(lm)) = (&mf_parts, &mf_margins) {
                let key = (
                    p.clone(),
                    m.clone(),
                    f.2.clone(),
                    f.5.clone(),
                    f.6.clone(),
                    lm.clone(),
                );
                delay.ltr = Some(mem.steps.mf_delay.get(key, t, |(p, m, lp, l, rob, lm)| {
                    let dl = ltr_delayed_loop(p, m, lp, l)?;
                    // τ = 0: the state-feedback closed loop (separation principle: the
                    // observer error is never excited), of 96 states where the LTR loop has
                    // 192, without the Kalman gains' ≈ 2e6 in its matrices.
                    let undelayed = evs.as_ref().map(|e| (&lp.closed_loop, &*e.2));
                    delay_steps(&dl, undelayed, rob.tau_max_s, lm.0.as_ref().as_ref())
                })?);
            }
        }
        let literal = mem.literal.get(
            (m.clone(), p.clone()),
            times.slot(Stage::Literal),
            |(m, p)| Ok(literal_for(m, p)),
        )?;

        let t = times.slot(Stage::Assemble);
        let classical = match classical_parts {
            Some(parts) => Some(mem.classical.get(
                parts,
                t,
                |(g, loci, lp, ch, rob, approx)| {
                    Ok(ClassicalDesign::assemble(
                        *g,
                        loci.clone().map(|l| (*l.0).clone()),
                        (*lp.0).clone(),
                        (*ch.0).clone(),
                        (*rob.0).clone(),
                        (*approx.0).clone(),
                    ))
                },
            )?),
            None => None,
        };
        let model_following = match mf_parts {
            Some(parts) => Some(mem.model_following.get(
                parts,
                t,
                |(mf, lqr, lp, locus, sf_rob, l, rob, approx)| {
                    Ok(MfDesign::assemble(
                        *mf,
                        (*lqr.0).clone(),
                        (*lp.0).clone(),
                        (*locus.0).clone(),
                        (*sf_rob.0).clone(),
                        (*l.0).clone(),
                        (*rob.0).clone(),
                        (*approx.0).clone(),
                    ))
                },
            )?),
            None => None,
        };
        Ok(Arc::new(Design {
            model,
            inputs: *inputs,
            options: opts,
            plant,
            classical,
            model_following,
            bode,
            steps,
            literal: (*literal).clone(),
            margins,
            delay,
            times,
        }))
    }
}

/// Runs both syntheses and their responses once (a fresh [`Pipeline`] with the default
/// options).
pub fn run(model: &Model, inputs: &DesignInputs) -> CoreResult<Studio> {
    Studio::new(Pipeline::default().update(model, inputs)?)
}

/// The aeroelastic (highest-frequency) mode pole and the dipole zero: the upper-half-plane
/// zero of the second feedback measurement from the second input (q′/δC) nearest
/// `zero_near_rad_s` in modulus ([`DipoleSpec`](super::model::DipoleSpec)).
fn dipole(plant: &PlantAnalysis, model: &Model, zero_near_rad_s: f64) -> Option<(C64, C64)> {
    let pole = plant.modes.last()?.pole;
    let q_cockpit = model.outputs.get(*model.feedback.get(1)?)?;
    let canard = model.inputs.get(1)?;
    let tf = plant.channel(q_cockpit, canard)?;
    let near = |z: &C64| (z.norm() - zero_near_rad_s).abs();
    let zero = tf
        .zpk
        .zeros
        .iter()
        .filter(|z| z.im > 0.0)
        .min_by(|a, b| near(a).total_cmp(&near(b)))
        .copied()?;
    Some((pole, zero))
}

/// Eqs. 37–38 for `model` when its file has a `[dipole]` table ([`DipoleSpec`](super::model::DipoleSpec)), with the
/// derivatives it names (the model's own, or the paper's Eq. 39 model).
pub fn literal_for(model: &Model, plant: &PlantAnalysis) -> Literal {
    let spec = model.dipole.as_ref()?;
    let (pole, zero) = dipole(plant, model, spec.zero_near_rad_s)?;
    match spec.source() {
        DipoleDerivatives::Own => {
            let d = model.derivatives.as_ref()?;
            Some((literal_dipole(d, pole, zero), "this model's derivatives"))
        }
        DipoleDerivatives::Eq39 => {
            // The shipped Eq. 39 model, parsed once.
            static EQ39: std::sync::OnceLock<Option<Derivatives>> = std::sync::OnceLock::new();
            let der = EQ39
                .get_or_init(|| {
                    Model::from_toml_str(ELASTIC_TRANSPORT_DERIVATIVES_TOML, "<embedded>")
                        .ok()?
                        .derivatives
                })
                .as_ref()?;
            Some((
                literal_dipole(der, pole, zero),
                "Eq. 39 derivatives (elastic_transport_derivatives.toml)",
            ))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::design::model::ELASTIC_TRANSPORT_TOML;

    /// The stages `update` recomputed, by name.
    fn recomputed(d: &Design) -> Vec<&'static str> {
        d.times.recomputed().into_iter().map(Stage::name).collect()
    }

    #[test]
    fn a_slider_recomputes_only_the_stages_it_feeds() {
        let model = Model::elastic_transport();
        let base = DesignInputs::default();
        let mut p = Pipeline::default();
        let first = p.update(&model, &base).expect("first");
        assert_eq!(first.times.recomputed().len(), Stage::ALL.len());
        let again = p.update(&model, &base).expect("same inputs");
        assert!(recomputed(&again).is_empty(), "{:?}", recomputed(&again));
        let mut inp = base;
        inp.classical.p *= 1.1;
        let d = p.update(&model, &inp).expect("p");
        assert_eq!(
            recomputed(&d),
            [
                "classical_channels",
                "responses",
                "steps",
                "delay_steps",
                "assemble"
            ]
        );
        inp.mf.ltr_q *= 2.0;
        let d = p.update(&model, &inp).expect("q_ltr");
        assert_eq!(
            recomputed(&d),
            [
                "mf_ltr",
                "mf_forms",
                "mf_sigma",
                "mf_approx",
                "mf_margins",
                "delay_steps",
                "assemble"
            ]
        );
        let kalman = |p: &Pipeline| p.memos.mf_kalman.0.as_ref().map(|(_, v)| v.clone());
        let before = kalman(&p).expect("the Kalman filter computed");
        inp.mf.rho *= 1.1;
        let d = p.update(&model, &inp).expect("ρ");
        // The LTR compensator is rebuilt from the Kalman filter of the same q.
        assert!(recomputed(&d).contains(&"mf_ltr"));
        assert!(
            Arc::ptr_eq(&before, &kalman(&p).expect("kept")),
            "Kalman recomputed for ρ"
        );
        for s in [
            "plant",
            "locus_k22",
            "classical_sigma",
            "mf_problem",
            "rho_sweep",
        ] {
            assert!(!recomputed(&d).contains(&s), "{s} recomputed for ρ");
        }
        assert!(recomputed(&d).contains(&"rho_locus"));
        // A gain inside its locus range moves that locus's markers, not the locus.
        inp.classical.kcf *= 1.1;
        let d = p.update(&model, &inp).expect("kcf");
        let r = recomputed(&d);
        assert!(
            !r.contains(&"locus_k22") && !r.contains(&"locus_kcf"),
            "{r:?}"
        );
        assert!(
            r.contains(&"locus_k11") && r.contains(&"locus_markers"),
            "{r:?}"
        );
        assert!(!r.contains(&"mf_lqr"));
        inp.classical.k11 *= 1.1;
        let d = p.update(&model, &inp).expect("k11");
        let r = recomputed(&d);
        assert!(r.iter().all(|s| !s.starts_with("locus_k")), "{r:?}");
        assert!(
            r.contains(&"locus_markers") && r.contains(&"classical_sigma"),
            "{r:?}"
        );
        assert_eq!(
            d.classical.as_ref().map(|c| c.locus_k11.current_gain),
            Some(inp.classical.k11)
        );
        // Outside the range the locus is extended to the gain: traced again.
        inp.classical.k11 = 1.5 * base.ranges.k11.1;
        let d = p.update(&model, &inp).expect("k11 outside");
        assert!(recomputed(&d).contains(&"locus_k11"));
    }

    #[test]
    fn incremental_updates_equal_fresh_ones() {
        let model = Model::elastic_transport();
        let mut p = Pipeline::default();
        let mut inp = DesignInputs::default();
        let moves: [fn(&mut DesignInputs); 7] = [
            |i| i.classical.k22 = 0.08,
            |i| i.classical.kcf = -1.2,
            |i| i.classical.k11 = -0.07,
            |i| i.classical.p = 0.5,
            |i| i.mf.rho = 3.0,
            |i| i.mf.ltr_q = 300.0,
            |i| i.mf.q_weights = [2.0, 0.5],
        ];
        p.update(&model, &inp).expect("first");
        for mv in moves {
            mv(&mut inp);
            let got = Studio::new(p.update(&model, &inp).expect("update")).expect("all");
            let fresh = run(&model, &inp).expect("fresh");
            assert_eq!(got.classical, fresh.classical);
            assert_eq!(
                got.model_following.rho_locus,
                fresh.model_following.rho_locus
            );
            assert_eq!(
                got.model_following.robustness,
                fresh.model_following.robustness
            );
            assert_eq!(got.model_following.k, fresh.model_following.k);
            assert_eq!(got.bode, fresh.bode);
            assert_eq!(got.steps, fresh.steps);
            assert_eq!(got.literal, fresh.literal);
            assert_eq!(got.design.margins, fresh.design.margins);
        }
        // A new model (same numbers, another origin) recomputes the plant.
        let other = Model::from_toml_str(ELASTIC_TRANSPORT_TOML, "copy.toml").expect("model");
        let d = p.update(&other, &inp).expect("model change");
        assert!(recomputed(&d).contains(&"plant"));
    }

    #[test]
    fn invalid_inputs_name_the_field() {
        let mut inp = DesignInputs::default();
        inp.mf.rho = -1.0;
        let e = Pipeline::default()
            .update(&Model::elastic_transport(), &inp)
            .expect_err("ρ < 0");
        assert!(matches!(
            e,
            crate::core::error::CoreError::Input(crate::core::design::inputs::InputError {
                field: crate::core::design::inputs::InputField::Rho,
                ..
            })
        ));
        assert!(!e.to_string().contains("--"), "{e}");
        // The LTR stage's own check (behind validate) names q_ltr, not a flag.
        let plant = PlantAnalysis::new(&Model::elastic_transport()).expect("plant");
        let kx = nalgebra::DMatrix::zeros(2, plant.sys.n_states());
        let e =
            super::super::model_following::ltr_state_space(&plant, &kx, -1.0).expect_err("q < 0");
        assert!(
            e.to_string().contains("q_ltr") && !e.to_string().contains("--"),
            "{e}"
        );
    }

    #[test]
    fn eq37_38_only_with_a_dipole_table() {
        let paper = Model::elastic_transport();
        let plant = PlantAnalysis::new(&paper).expect("plant");
        let (_, src) = literal_for(&paper, &plant).expect("the paper model has [dipole]");
        assert!(src.contains("Eq. 39"));
        // The same file with a [paper] table but no [dipole] table: no Eqs. 37–38.
        let text = ELASTIC_TRANSPORT_TOML.replace(
            "[dipole]\nzero_near_rad_s = 3.0\nderivatives = \"eq39\"\n",
            "",
        );
        let m = Model::from_toml_str(&text, "no_dipole.toml").expect("model");
        assert!(!m.paper.is_empty());
        assert!(literal_for(&m, &plant).is_none());
        // "own" derivatives need a [derivatives] table.
        let bad = ELASTIC_TRANSPORT_TOML.replace("derivatives = \"eq39\"", "derivatives = \"own\"");
        let e = Model::from_toml_str(&bad, "bad.toml").expect_err("own without derivatives");
        assert_eq!(e.field, "dipole.derivatives");
    }
}
