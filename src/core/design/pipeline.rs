//! Both syntheses, their frequency and step responses, at once: the single source of every
//! number the report, the app, the snapshots and the benchmark show.

use super::analytic::{literal_dipole, LiteralDipole};
use super::classical::{
    design_classical, ClassicalDesign, ClassicalGains, LocusRanges, SweepOptions,
};
use super::model::{Derivatives, Model, ELASTIC_TRANSPORT_DERIVATIVES_TOML};
use super::model_following::{design_model_following, MfDesign, MfParams};
use super::plant::PlantAnalysis;
use crate::core::error::CoreResult;
use crate::core::lti::freq::{adaptive_grid, responses_from_input, FrequencyResponse};
use crate::core::lti::linalg::C64;
use crate::core::lti::step::{step_response, StepResponse};

/// Everything a user can set.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct DesignInputs {
    /// Classical gains.
    pub classical: ClassicalGains,
    /// Model-following parameters.
    pub mf: MfParams,
    /// Root-locus gain ranges.
    pub ranges: LocusRanges,
    /// Frequency sweep settings.
    pub sweep: SweepOptions,
}

/// Bode data: α, q, q′ (all outputs) for the open loop from the first input, and both closed
/// loops from δ, on one adaptive grid.
#[derive(Clone, Debug, PartialEq)]
pub struct BodeSet {
    /// Open loop from input 0 (δE), one response per output.
    pub open_loop: Vec<FrequencyResponse>,
    /// Classical closed loop from δ.
    pub classical: Vec<FrequencyResponse>,
    /// Model-following closed loop from δ.
    pub model_following: Vec<FrequencyResponse>,
}

/// Step responses of all outputs.
#[derive(Clone, Debug, PartialEq)]
pub struct StepSet {
    /// Open loop, unit step on input 0 (δE).
    pub open_loop: StepResponse,
    /// Classical, unit step on δ.
    pub classical: StepResponse,
    /// Model following, unit step on δ.
    pub model_following: StepResponse,
}

/// The full computation for one model and one set of inputs.
#[derive(Clone, Debug)]
pub struct Studio {
    /// The model.
    pub model: Model,
    /// The inputs used.
    pub inputs: DesignInputs,
    /// Open-loop analysis.
    pub plant: PlantAnalysis,
    /// Classical design.
    pub classical: ClassicalDesign,
    /// Model-following design with LTR.
    pub model_following: MfDesign,
    /// Bode data.
    pub bode: BodeSet,
    /// Step responses.
    pub steps: StepSet,
    /// Eqs. 37–38, when derivatives are available (the model's own, or for the paper's
    /// Table 1 model, the shipped Eq. 39 derivative model).
    pub literal: Option<(LiteralDipole, &'static str)>,
}

/// Step-response horizon and sample time (s).
pub const STEP_TIME_S: (f64, f64) = (10.0, 0.01);

/// The aeroelastic (highest-frequency) mode pole and the matching q′/δC zero in the upper
/// half plane, used to compare Eqs. 37–38.
fn dipole(plant: &PlantAnalysis, model: &Model) -> Option<(C64, C64)> {
    let pole = plant.modes.last()?.pole;
    let q_cockpit = model.outputs.get(*model.feedback.get(1)?)?;
    let canard = model.inputs.get(1)?;
    let tf = plant.channel(q_cockpit, canard)?;
    let zero = tf
        .zpk
        .zeros
        .iter()
        .filter(|z| z.im > 0.0)
        .min_by(|a, b| (a.norm() - 3.0).abs().total_cmp(&(b.norm() - 3.0).abs()))
        .copied()?;
    Some((pole, zero))
}

/// Runs both syntheses.
pub fn run(model: &Model, inputs: &DesignInputs) -> CoreResult<Studio> {
    let plant = PlantAnalysis::new(model)?;
    let classical = design_classical(
        &plant,
        &model.outputs,
        &inputs.classical,
        &inputs.ranges,
        &inputs.sweep,
    )?;
    let h = model.followed_plant().c;
    let model_following =
        design_model_following(&plant, &h, &model.outputs, &inputs.mf, &inputs.sweep)?;
    let features: Vec<C64> = plant
        .poles
        .iter()
        .chain(classical.closed_loop_poles.iter())
        .chain(model_following.state_feedback_poles.iter())
        .chain(
            plant
                .transfer_functions
                .iter()
                .flat_map(|t| t.zpk.zeros.iter()),
        )
        .copied()
        .collect();
    let (w0, w1) = inputs.sweep.omega_range_rad_s;
    let omega = adaptive_grid(w0, w1, inputs.sweep.n_base, &features);
    let bode = BodeSet {
        open_loop: responses_from_input(&plant.sys, 0, &omega)?,
        classical: responses_from_input(&classical.closed_loop, 0, &omega)?,
        model_following: responses_from_input(&model_following.closed_loop, 0, &omega)?,
    };
    let (tf, dt) = STEP_TIME_S;
    let steps = StepSet {
        open_loop: step_response(&plant.sys, 0, tf, dt)?,
        classical: step_response(&classical.closed_loop, 0, tf, dt)?,
        model_following: step_response(&model_following.closed_loop, 0, tf, dt)?,
    };
    let literal = literal_for(model, &plant);
    Ok(Studio {
        model: model.clone(),
        inputs: *inputs,
        plant,
        classical,
        model_following,
        bode,
        steps,
        literal,
    })
}

pub fn literal_for(model: &Model, plant: &PlantAnalysis) -> Option<(LiteralDipole, &'static str)> {
    let (pole, zero) = dipole(plant, model)?;
    if let Some(d) = &model.derivatives {
        return Some((literal_dipole(d, pole, zero), "this model's derivatives"));
    }
    if model.paper.is_empty() {
        return None;
    }
    let der: Derivatives = Model::from_toml_str(ELASTIC_TRANSPORT_DERIVATIVES_TOML, "<embedded>")
        .ok()?
        .derivatives?;
    Some((
        literal_dipole(&der, pole, zero),
        "Eq. 39 derivatives (elastic_transport_derivatives.toml)",
    ))
}
