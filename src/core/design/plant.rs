//! Open-loop analysis of a model: poles, modes, per-channel transfer functions (Table 2),
//! the feedback plant's numerators `n_ij` and transmission-zero polynomial ψ_G (Eq. 5), and the
//! transmission zeros of the followed outputs.

use super::model::Model;
use crate::core::error::CoreResult;
use crate::core::lti::linalg::C64;
use crate::core::lti::poly::{damping, Poly, Zpk};
use crate::core::lti::statespace::StateSpace;

/// A lightly or well damped oscillatory mode (a complex pole pair).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mode {
    /// Natural frequency ωn (rad/s).
    pub wn: f64,
    /// Damping ratio ζ.
    pub zeta: f64,
    /// The upper-half-plane pole.
    pub pole: C64,
}

/// The complex pole pairs of `poles` as modes sorted by ωn (real poles are skipped).
pub fn modes(poles: &[C64]) -> Vec<Mode> {
    let mut m: Vec<Mode> = poles
        .iter()
        .filter(|p| p.im > 0.0)
        .map(|&p| {
            let (zeta, wn) = damping(p);
            Mode { wn, zeta, pole: p }
        })
        .collect();
    m.sort_by(|a, b| a.wn.total_cmp(&b.wn));
    m
}

/// For each mode of `closed`, the index of the open-loop mode of `open` it continues, or
/// `None`: the pairs (closed, open) are taken in order of increasing pole distance
/// `|p_cl − p_ol|`, each mode at most once. So a closed-loop pair is named after the open-loop
/// mode it came from (with `k11 = 0.5` the short-period pair splits into real poles, and the
/// remaining pair is still the aeroelastic one), not after its rank in ωn.
pub fn mode_labels(open: &[Mode], closed: &[Mode]) -> Vec<Option<usize>> {
    let mut pairs: Vec<(f64, usize, usize)> = Vec::with_capacity(open.len() * closed.len());
    for (i, c) in closed.iter().enumerate() {
        for (j, o) in open.iter().enumerate() {
            pairs.push(((c.pole - o.pole).norm(), i, j));
        }
    }
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut label = vec![None; closed.len()];
    let mut used = vec![false; open.len()];
    for (_, i, j) in pairs {
        if label[i].is_none() && !used[j] {
            label[i] = Some(j);
            used[j] = true;
        }
    }
    label
}

/// A SISO channel in ZPK form.
#[derive(Clone, Debug, PartialEq)]
pub struct ChannelTf {
    /// Output name.
    pub output: String,
    /// Input name.
    pub input: String,
    /// The transfer function.
    pub zpk: Zpk,
    /// Why the ZPK form could not be computed (a display-only result: the design stands
    /// without it; `zpk` is then gain NaN with the poles only); `None` when available.
    pub unavailable: Option<String>,
}

/// Everything the two syntheses need from the open-loop plant.
#[derive(Clone, Debug, PartialEq)]
pub struct PlantAnalysis {
    /// The plant.
    pub sys: StateSpace,
    /// Poles (eigenvalues of A).
    pub poles: Vec<C64>,
    /// Modes sorted by ωn.
    pub modes: Vec<Mode>,
    /// Characteristic polynomial d(s).
    pub d: Poly,
    /// All output/input channels (Table 2), output-major.
    pub transfer_functions: Vec<ChannelTf>,
    /// Feedback plant G (measurements from inputs).
    pub g: StateSpace,
    /// `n[i][j]`: numerator of g_ij = feedback i / input j over d (g11 = q/δE, g12 = q/δC,
    /// g21 = q′/δE, g22 = q′/δC for the paper's model).
    pub n: Vec<Vec<Poly>>,
    /// ψ_G = d·det G (Eq. 5).
    pub psi_g: Zpk,
    /// Transmission zeros of the feedback plant.
    pub zeros_feedback: Vec<C64>,
    /// Transmission zeros of the followed outputs.
    pub zeros_followed: Vec<C64>,
}

impl PlantAnalysis {
    /// Analyses a model.
    pub fn new(model: &Model) -> CoreResult<Self> {
        let sys = model.sys.clone();
        let poles = sys.poles()?;
        let d = Poly::from_roots(1.0, &poles);
        let mut transfer_functions = Vec::new();
        for (i, out) in model.outputs.iter().enumerate() {
            for (j, inp) in model.inputs.iter().enumerate() {
                transfer_functions.push(ChannelTf {
                    output: out.clone(),
                    input: inp.clone(),
                    zpk: sys.siso_zpk_with_poles(i, j, poles.clone())?,
                    unavailable: None,
                });
            }
        }
        let g = model.feedback_plant();
        let n = model
            .feedback
            .iter()
            .map(|&fi| {
                (0..sys.n_inputs())
                    .map(|j| transfer_functions[fi * sys.n_inputs() + j].zpk.numerator())
                    .collect()
            })
            .collect();
        // A plant that is not of full normal rank has ψ ≡ 0 (and no isolated zeros); the
        // syntheses that need more say so themselves.
        let psi_g = g.zero_polynomial().unwrap_or_default();
        let zeros_feedback = psi_g.zeros.clone();
        let zeros_followed = model.followed_plant().zeros().unwrap_or_default();
        Ok(PlantAnalysis {
            modes: modes(&poles),
            sys,
            poles,
            d,
            transfer_functions,
            g,
            n,
            psi_g,
            zeros_feedback,
            zeros_followed,
        })
    }

    /// The roots a robustness sweep must resolve for a loop with these closed-loop poles:
    /// the plant's poles, the closed-loop poles and the feedback transmission zeros (the
    /// frequency grid is refined around each lightly damped one).
    pub fn sweep_features(&self, closed_loop_poles: &[C64]) -> Vec<C64> {
        self.poles
            .iter()
            .chain(closed_loop_poles.iter())
            .chain(self.zeros_feedback.iter())
            .copied()
            .collect()
    }

    /// The channel `output/input` by names.
    pub fn channel(&self, output: &str, input: &str) -> Option<&ChannelTf> {
        self.transfer_functions
            .iter()
            .find(|c| c.output == output && c.input == input)
    }
}
