//! The classical synthesis (paper, "Classical Control Synthesis", Fig. 7): sequential loop
//! closures with root loci versus k22 (q′/δC loop), kcf (elevator-to-canard crossfeed) and k11
//! (q/δE loop), and the prefilter p.
//!
//! The law `δE = p·δ − k11·q`, `δC = kcf·δE − k22·q′` is `u = −K·[q, q′] + P·δ` with
//! `K = [[k11, 0], [kcf·k11, k22]]`, `P = [p, kcf·p]ᵀ`. The loci are (Eqs. 2–7)
//! `1 + k22·n22/d`, `1 + kcf·n12/(n11 + k22ψ_G)` and
//! `1 + k11·(n11 + k22ψ_G + kcf·n12)/(d + k22·n22)`.

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use super::analytic::{is_zero_channel, sigma_approximation_with, SigmaApprox};
use super::plant::{modes, ChannelTf, Mode, PlantAnalysis};
use crate::core::error::{CoreError, CoreResult};
use crate::core::lti::linalg::{eig, C64};
use crate::core::lti::poly::{Poly, Zpk};
use crate::core::lti::rlocus::{
    root_locus, root_locus_ss, root_locus_uniform, RootLocus, SsLocus, POLY_LOCUS_MAX_N,
};
use crate::core::lti::robustness::{analyze_with, LoopEvaluator, Robustness};
use crate::core::lti::statespace::StateSpace;

/// Classical gains (rad/rad/s for k22, k11; rad/rad for kcf, p).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ClassicalGains {
    /// q′ → δC feedback gain.
    pub k22: f64,
    /// Elevator-to-canard crossfeed.
    pub kcf: f64,
    /// q → δE feedback gain.
    pub k11: f64,
    /// Prefilter gain on the pilot input δ.
    pub p: f64,
}

impl ClassicalGains {
    /// The paper's gains.
    pub const PAPER: ClassicalGains = ClassicalGains {
        k22: 0.05,
        kcf: -1.5,
        k11: -0.05,
        p: 0.6,
    };

    /// K with u = −K·[q, q′] + P·δ.
    pub fn k_matrix(&self) -> DMatrix<f64> {
        DMatrix::from_row_slice(2, 2, &self.k_entries())
    }

    /// K's entries, row-major: `[k11, 0, kcf·k11, k22]` (the 2×2 form of the design maps).
    pub fn k_entries(&self) -> [f64; 4] {
        [self.k11, 0.0, self.kcf * self.k11, self.k22]
    }

    /// P (2×1).
    pub fn prefilter(&self) -> DMatrix<f64> {
        DMatrix::from_row_slice(2, 1, &[self.p, self.kcf * self.p])
    }

    fn check(&self) -> CoreResult<()> {
        for (name, v) in [
            ("k22", self.k22),
            ("kcf", self.kcf),
            ("k11", self.k11),
            ("p", self.p),
        ] {
            if !v.is_finite() {
                return Err(CoreError::InvalidParameter {
                    name: name.to_string(),
                    value: v.to_string(),
                    reason: "must be a finite number".into(),
                });
            }
        }
        Ok(())
    }
}

impl Default for ClassicalGains {
    fn default() -> Self {
        Self::PAPER
    }
}

/// Settings shared by the robustness sweeps.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SweepOptions {
    /// Frequency range (rad/s).
    pub omega_range_rad_s: (f64, f64),
    /// Base logarithmic points (refined near lightly damped roots).
    pub n_base: usize,
}

impl Default for SweepOptions {
    fn default() -> Self {
        SweepOptions {
            omega_range_rad_s: (0.01, 100.0),
            n_base: 400,
        }
    }
}

/// Gain ranges of the three loci (each extended to include the current gain).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct LocusRanges {
    /// k22 range (Fig. 4).
    pub k22: (f64, f64),
    /// kcf range (Fig. 5).
    pub kcf: (f64, f64),
    /// k11 range (Fig. 6).
    pub k11: (f64, f64),
}

impl Default for LocusRanges {
    fn default() -> Self {
        LocusRanges {
            k22: (0.0, 0.2),
            kcf: (0.0, -3.0),
            k11: (0.0, -0.2),
        }
    }
}

fn include(range: (f64, f64), v: f64) -> (f64, f64) {
    let (a, b) = range;
    if (v - a) * (v - b) <= 0.0 {
        range
    } else if (v - b).abs() < (v - a).abs() {
        (a, v + 0.25 * (v - a))
    } else {
        (v + 0.25 * (v - b), b)
    }
}

/// The classical design at given gains.
#[derive(Clone, Debug, PartialEq)]
pub struct ClassicalDesign {
    /// The gains.
    pub gains: ClassicalGains,
    /// K (u = −K y_fb + P δ).
    pub k: DMatrix<f64>,
    /// P.
    pub prefilter: DMatrix<f64>,
    /// Locus versus k22 (Fig. 4).
    pub locus_k22: RootLocus,
    /// Locus versus kcf (Fig. 5).
    pub locus_kcf: RootLocus,
    /// Locus versus k11 (Fig. 6).
    pub locus_k11: RootLocus,
    /// Closed loop from δ to all outputs.
    pub closed_loop: StateSpace,
    /// Closed-loop poles.
    pub closed_loop_poles: Vec<C64>,
    /// Closed-loop modes.
    pub modes: Vec<Mode>,
    /// Closed-loop transfer functions from δ (Table 3).
    pub closed_loop_tfs: Vec<ChannelTf>,
    /// The loop at the plant input, L = K·C_fb·(sI − A)⁻¹B.
    pub loop_ss: StateSpace,
    /// Robustness (Fig. 11).
    pub robustness: Robustness,
    /// Eq. 30/33 approximation.
    pub analytic: SigmaApprox,
}

/// The classical closed loop from δ and the loop at the plant input, with feedthrough:
/// `u = −K·y_fb + P·δ`, `y_fb = C_fb·x + D_fb·u` give `u = E⁻¹(−K·C_fb·x + P·δ)` with
/// `E = I + K·D_fb`, so `A_cl = A − B·E⁻¹·K·C_fb`, `B_cl = B·E⁻¹·P`, `C_cl = C − D·E⁻¹·K·C_fb`,
/// `D_cl = D·E⁻¹·P`; the loop is `L = K·G = (A, B, K·C_fb, K·D_fb)`. An error when `E` is
/// singular (the loop is not well posed).
pub fn classical_loops(
    sys: &StateSpace,
    g: &StateSpace,
    k: &DMatrix<f64>,
    prefilter: &DMatrix<f64>,
) -> CoreResult<(StateSpace, StateSpace)> {
    let m = sys.n_inputs();
    if sys.d.iter().all(|v| *v == 0.0) {
        // D = 0 (so D_fb = 0): E = I; the same products as every other path forms.
        let closed_loop = StateSpace::new(
            &sys.a - &sys.b * k * &g.c,
            &sys.b * prefilter,
            sys.c.clone(),
            None,
        )?;
        let loop_ss = StateSpace::new(sys.a.clone(), sys.b.clone(), k * &g.c, None)?;
        return Ok((closed_loop, loop_ss));
    }
    let e = DMatrix::<f64>::identity(m, m) + k * &g.d;
    let einv = e
        .clone()
        .try_inverse()
        .ok_or_else(|| CoreError::InvalidParameter {
            name: "model D".into(),
            value: format!("K·D_fb = {}", k * &g.d),
            reason: "I + K·D_fb is singular: the feedback loop is not well posed with these gains \
                 and this feedthrough D"
                .into(),
        })?;
    let kc = &einv * k * &g.c;
    let a_cl = &sys.a - &sys.b * &kc;
    let b_cl = &sys.b * &einv * prefilter;
    let c_cl = &sys.c - &sys.d * &kc;
    let d_cl = &sys.d * &einv * prefilter;
    let closed_loop = StateSpace::new(a_cl, b_cl, c_cl, Some(d_cl))?;
    let loop_ss = StateSpace::new(sys.a.clone(), sys.b.clone(), k * &g.c, Some(k * &g.d))?;
    Ok((closed_loop, loop_ss))
}

/// True when every pole has a negative real part.
pub fn hurwitz(poles: &[C64]) -> bool {
    poles.iter().all(|p| p.re < 0.0)
}

/// Closed-loop channels from the single reference input of `cl`. A channel that is
/// identically zero (e.g. the prefilter p = 0) gets gain 0 and no zeros; one whose zeros cannot
/// be computed carries the reason in [`ChannelTf::unavailable`] (the ZPK form is display
/// only, so it never fails the design).
pub fn closed_loop_channels(
    cl: &StateSpace,
    outputs: &[String],
    input: &str,
) -> CoreResult<Vec<ChannelTf>> {
    closed_loop_channels_with_poles(cl, outputs, input, &eig(&cl.a)?)
}

/// [`closed_loop_channels`] with the closed loop's poles (eig of `cl.a`) already known, e.g.
/// from the loop of the same gains ([`ClassicalLoop::closed_loop_poles`]): one n×n eigenvalue
/// problem less per gain move.
pub fn closed_loop_channels_with_poles(
    cl: &StateSpace,
    outputs: &[String],
    input: &str,
    poles: &[C64],
) -> CoreResult<Vec<ChannelTf>> {
    let poles = poles.to_vec();
    Ok(outputs
        .iter()
        .enumerate()
        .map(|(i, o)| {
            let sub = cl.select(&[i], &[0]);
            let (zpk, unavailable) = if is_zero_channel(&sub) {
                (
                    Zpk {
                        gain: 0.0,
                        zeros: Vec::new(),
                        poles: poles.clone(),
                    },
                    None,
                )
            } else {
                match cl.siso_zpk_with_poles(i, 0, poles.clone()) {
                    Ok(z) => (z, None),
                    Err(e) => (
                        Zpk {
                            gain: f64::NAN,
                            zeros: Vec::new(),
                            poles: poles.clone(),
                        },
                        Some(e.to_string()),
                    ),
                }
            };
            ChannelTf {
                output: o.clone(),
                input: input.to_string(),
                zpk,
                unavailable,
            }
        })
        .collect())
}

/// Checks the gains and that the model has the two inputs and two feedback measurements the
/// law of Fig. 7 needs.
pub fn check_classical(plant: &PlantAnalysis, gains: &ClassicalGains) -> CoreResult<()> {
    gains.check()?;
    if plant.sys.n_inputs() != 2 || plant.n.len() != 2 {
        return Err(CoreError::InvalidParameter {
            name: "model".into(),
            value: format!(
                "{} inputs, {} feedback",
                plant.sys.n_inputs(),
                plant.n.len()
            ),
            reason: "the classical law of Fig. 7 needs 2 inputs and 2 feedback measurements".into(),
        });
    }
    Ok(())
}

/// How the gains of the three classical loci are chosen.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum LocusGains {
    /// Adaptive steps over each range extended to include the current gain ([`root_locus`]).
    #[default]
    Adaptive,
    /// This many evenly spaced gains over each range as given (python-control's
    /// `root_locus_map` on a fixed grid, [`root_locus_uniform`]).
    Uniform(usize),
}

/// Which of the three classical loci (Figs. 4–6).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ClassicalLocus {
    /// `1 + k22·n22/d` (Fig. 4).
    K22,
    /// `1 + kcf·n12/(n11 + k22ψ_G)` (Fig. 5).
    Kcf,
    /// `1 + k11·(n11 + k22ψ_G + kcf·n12)/(d + k22·n22)` (Fig. 6).
    K11,
}

impl ClassicalLocus {
    /// The gains this locus reads, `[k22, kcf, k11]` with the unread ones zero: k22 only,
    /// k22 and kcf, or all three (p never).
    pub fn gains_read(self, g: &ClassicalGains) -> ClassicalGains {
        let (kcf, k11) = match self {
            ClassicalLocus::K22 => (0.0, 0.0),
            ClassicalLocus::Kcf => (g.kcf, 0.0),
            ClassicalLocus::K11 => (g.kcf, g.k11),
        };
        ClassicalGains {
            k22: g.k22,
            kcf,
            k11,
            p: 0.0,
        }
    }

    /// This locus's own gain (its variable; the markers sit at it).
    pub fn own(self, g: &ClassicalGains) -> f64 {
        match self {
            ClassicalLocus::K22 => g.k22,
            ClassicalLocus::Kcf => g.kcf,
            ClassicalLocus::K11 => g.k11,
        }
    }

    /// The gains the locus itself depends on: [`ClassicalLocus::gains_read`] without its own
    /// (zero), so moving that gain inside the range leaves the locus as it is.
    pub fn shape_gains(self, g: &ClassicalGains) -> ClassicalGains {
        let mut r = self.gains_read(g);
        match self {
            ClassicalLocus::K22 => r.k22 = 0.0,
            ClassicalLocus::Kcf => r.kcf = 0.0,
            ClassicalLocus::K11 => r.k11 = 0.0,
        }
        r
    }

    /// The gain's name (`k22`, `kcf`, `k11`).
    pub fn name(self) -> &'static str {
        match self {
            ClassicalLocus::K22 => "k22",
            ClassicalLocus::Kcf => "kcf",
            ClassicalLocus::K11 => "k11",
        }
    }

    /// This locus's gain range.
    pub fn range(self, r: &LocusRanges) -> (f64, f64) {
        match self {
            ClassicalLocus::K22 => r.k22,
            ClassicalLocus::Kcf => r.kcf,
            ClassicalLocus::K11 => r.k11,
        }
    }
}

/// One of the three classical root loci at the current gains: [`locus_shape`] over `range`
/// extended to the current gain, with the markers of [`locus_at`].
pub fn classical_locus(
    plant: &PlantAnalysis,
    which: ClassicalLocus,
    gains: &ClassicalGains,
    range: (f64, f64),
    grid: LocusGains,
) -> CoreResult<RootLocus> {
    let range = locus_range(plant, which, gains, range, grid);
    locus_at(
        plant,
        which,
        gains,
        &locus_shape(plant, which, gains, range, grid)?,
    )
}

/// The range a locus is drawn over: `range` extended to include the current gain, except on a
/// fixed grid of gains ([`LocusGains::Uniform`], honoured up to [`POLY_LOCUS_MAX_N`] states),
/// which is drawn over `range` as given.
pub fn locus_range(
    plant: &PlantAnalysis,
    which: ClassicalLocus,
    gains: &ClassicalGains,
    range: (f64, f64),
    grid: LocusGains,
) -> (f64, f64) {
    let fixed = matches!(grid, LocusGains::Uniform(_));
    if fixed && plant.sys.n_states() <= POLY_LOCUS_MAX_N {
        range
    } else {
        include(range, which.own(gains))
    }
}

/// The locus proper over `range` (no extension): it reads the gains of
/// [`ClassicalLocus::gains_read`] but not its own, so its markers
/// ([`RootLocus::current_poles`]) are those at the start of the range; [`locus_at`] moves them.
pub fn locus_shape(
    plant: &PlantAnalysis,
    which: ClassicalLocus,
    gains: &ClassicalGains,
    range: (f64, f64),
    grid: LocusGains,
) -> CoreResult<RootLocus> {
    let (name, at) = (which.name(), range.0);
    match locus_system(plant, which, gains)? {
        LocusSystem::Poly { den, num } => match grid {
            LocusGains::Adaptive => root_locus(name, &den, &num, range, at),
            LocusGains::Uniform(points) => root_locus_uniform(name, &den, &num, range, points, at),
        },
        LocusSystem::Ss(sys) => root_locus_ss(name, &sys, range, at),
    }
}

/// `shape` (from [`locus_shape`]) with its markers at the current gain of `gains`: the
/// closed-loop roots there (one root solve; the locus is not traced again).
pub fn locus_at(
    plant: &PlantAnalysis,
    which: ClassicalLocus,
    gains: &ClassicalGains,
    shape: &RootLocus,
) -> CoreResult<RootLocus> {
    let k = which.own(gains);
    let current_poles = match locus_system(plant, which, gains)? {
        LocusSystem::Poly { den, num } => den.add_scaled(&num, k).roots()?,
        LocusSystem::Ss(sys) => sys.direct_roots(k)?,
    };
    Ok(RootLocus {
        current_gain: k,
        current_poles,
        ..shape.clone()
    })
}

/// The system whose roots a locus follows: `den + k·num` (at most [`POLY_LOCUS_MAX_N`]
/// states) or its state-space form.
enum LocusSystem {
    Poly { den: Poly, num: Poly },
    Ss(SsLocus),
}

/// The system of one of the three loci (Eqs. 2–7): the polynomials `den`, `num` of
/// `1 + k·num/den` for small plants; above [`POLY_LOCUS_MAX_N`] states the same loop on the
/// state space (no polynomial of degree n): with the feedback plant `(A, [b₁ b₂], [c₁; c₂], D)`,
/// * k22: closed-loop poles of `(A, b₂, c₂, d₂₂)` under `δC = −k22·q′`;
/// * kcf: zeros of the δE → q channel with the inner loop closed and `δC = kcf·δE − k22·q′`
///   (`α = 1/(1 + k22·d₂₂)`): `A′ = A − αk22·b₂c₂`, `b′ = b₁ − αk22·d₂₁b₂ + kcf·αb₂`,
///   `c′ = c₁ − αk22·d₁₂c₂`, `d′ = d₁₁ − αk22·d₂₁d₁₂ + kcf·αd₁₂`;
/// * k11: closed-loop poles of that channel `(A′, b′, c′, d′)` at the current kcf.
fn locus_system(
    plant: &PlantAnalysis,
    which: ClassicalLocus,
    gains: &ClassicalGains,
) -> CoreResult<LocusSystem> {
    if plant.sys.n_states() <= POLY_LOCUS_MAX_N {
        let n = &plant.n;
        let d = &plant.d;
        let (n11, n12, n22) = (&n[0][0], &n[0][1], &n[1][1]);
        let den2 = || n11.add_scaled(&plant.psi_g.numerator(), gains.k22);
        let (den, num) = match which {
            ClassicalLocus::K22 => (d.clone(), n22.clone()),
            ClassicalLocus::Kcf => (den2(), n12.clone()),
            ClassicalLocus::K11 => (
                d.add_scaled(n22, gains.k22),
                den2().add_scaled(n12, gains.kcf),
            ),
        };
        return Ok(LocusSystem::Poly { den, num });
    }
    let g = &plant.g;
    let a = &g.a;
    let (b1, b2) = (g.b.column(0).into_owned(), g.b.column(1).into_owned());
    let (c1, c2) = (
        g.c.row(0).transpose().into_owned(),
        g.c.row(1).transpose().into_owned(),
    );
    let d = &g.d;
    let k22 = gains.k22;
    if which == ClassicalLocus::K22 {
        return Ok(LocusSystem::Ss(SsLocus::closed_loop(
            a,
            &b2,
            &c2,
            d[(1, 1)],
        )));
    }
    let alpha = 1.0 / (1.0 + k22 * d[(1, 1)]);
    if !alpha.is_finite() {
        return Err(CoreError::InvalidParameter {
            name: "k22".into(),
            value: k22.to_string(),
            reason: "1 + k22·D[q′, δC] = 0: the inner loop is not well posed".into(),
        });
    }
    let ak = alpha * k22;
    let a1 = a - &b2 * c2.transpose() * ak;
    let b_den = &b1 - &b2 * (ak * d[(1, 0)]);
    let b_num = &b2 * alpha;
    let c_q = &c1 - &c2 * (ak * d[(0, 1)]);
    let d_den = d[(0, 0)] - ak * d[(1, 0)] * d[(0, 1)];
    let d_num = alpha * d[(0, 1)];
    if which == ClassicalLocus::Kcf {
        return Ok(LocusSystem::Ss(SsLocus::new(
            &a1, &b_den, &b_num, &c_q, d_den, d_num,
        )));
    }
    let b3 = &b_den + &b_num * gains.kcf;
    let d3 = d_den + d_num * gains.kcf;
    Ok(LocusSystem::Ss(SsLocus::closed_loop(&a1, &b3, &c_q, d3)))
}

/// The classical loop at the feedback gains k22, kcf, k11 (the prefilter p does not enter).
#[derive(Clone, Debug, PartialEq)]
pub struct ClassicalLoop {
    /// K (u = −K y_fb + P δ).
    pub k: DMatrix<f64>,
    /// Closed-loop poles, eig(A − BKC_fb).
    pub closed_loop_poles: Vec<C64>,
    /// Closed-loop modes.
    pub modes: Vec<Mode>,
    /// The loop at the plant input, L = K·C_fb·(sI − A)⁻¹B.
    pub loop_ss: StateSpace,
}

/// The classical loop ([`classical_loops`]): its closed-loop poles, modes and the loop at the
/// plant input.
pub fn classical_loop(plant: &PlantAnalysis, gains: &ClassicalGains) -> CoreResult<ClassicalLoop> {
    let k = gains.k_matrix();
    // The closed-loop A and the loop do not depend on the prefilter.
    let no_prefilter = DMatrix::zeros(plant.sys.n_inputs(), 1);
    let (closed_loop, loop_ss) = classical_loops(&plant.sys, &plant.g, &k, &no_prefilter)?;
    let closed_loop_poles = eig(&closed_loop.a)?;
    Ok(ClassicalLoop {
        k,
        modes: modes(&closed_loop_poles),
        closed_loop_poles,
        loop_ss,
    })
}

/// The classical closed loop from the pilot input δ (all four gains).
#[derive(Clone, Debug, PartialEq)]
pub struct ClassicalChannels {
    /// P.
    pub prefilter: DMatrix<f64>,
    /// Closed loop from δ to all outputs.
    pub closed_loop: StateSpace,
    /// Closed-loop transfer functions from δ (Table 3).
    pub closed_loop_tfs: Vec<ChannelTf>,
}

/// The classical closed loop from δ ([`classical_loops`]) and its channels.
pub fn classical_channels(
    plant: &PlantAnalysis,
    outputs: &[String],
    gains: &ClassicalGains,
) -> CoreResult<ClassicalChannels> {
    let (prefilter, closed_loop) = delta_loop(plant, gains)?;
    let closed_loop_tfs = closed_loop_channels(&closed_loop, outputs, "delta")?;
    Ok(ClassicalChannels {
        prefilter,
        closed_loop,
        closed_loop_tfs,
    })
}

/// The prefilter P and the classical closed loop from δ ([`classical_loops`]) at `gains`.
fn delta_loop(
    plant: &PlantAnalysis,
    gains: &ClassicalGains,
) -> CoreResult<(DMatrix<f64>, StateSpace)> {
    let prefilter = gains.prefilter();
    let (closed_loop, _) = classical_loops(&plant.sys, &plant.g, &gains.k_matrix(), &prefilter)?;
    Ok((prefilter, closed_loop))
}

/// The ZPK forms of the classical closed loop's channels at the same gains with p = 1 (what
/// [`classical_channels_from_unit`] rescales). `lp` is the loop at the same feedback gains
/// ([`classical_loop`]): its closed-loop poles are the δ loop's (the prefilter does not move
/// them), so they are not computed again.
pub fn unit_channel_tfs(
    plant: &PlantAnalysis,
    outputs: &[String],
    gains: &ClassicalGains,
    lp: &ClassicalLoop,
) -> CoreResult<Vec<ChannelTf>> {
    let unit = ClassicalGains { p: 1.0, ..*gains };
    let (_, closed_loop) = delta_loop(plant, &unit)?;
    closed_loop_channels_with_poles(&closed_loop, outputs, "delta", &lp.closed_loop_poles)
}

/// [`classical_channels`] with the channels' ZPK forms rescaled from `unit`
/// ([`unit_channel_tfs`] of the same gains): the closed loop from δ is linear in the prefilter
/// P = p·[1, kcf]ᵀ, so its poles and zeros do not depend on p and each channel's gain is p
/// times the unit one. Why: the zeros cost one QZ per channel (19 ms of a 96-state p move's
/// 36). At p = 0 (every channel zero), or when `unit` is not one per output, they are computed.
pub fn classical_channels_from_unit(
    plant: &PlantAnalysis,
    outputs: &[String],
    gains: &ClassicalGains,
    unit: &[ChannelTf],
) -> CoreResult<ClassicalChannels> {
    if gains.p == 0.0 || !gains.p.is_finite() || unit.len() != outputs.len() {
        return classical_channels(plant, outputs, gains);
    }
    let (prefilter, closed_loop) = delta_loop(plant, gains)?;
    let closed_loop_tfs = unit
        .iter()
        .map(|t| ChannelTf {
            zpk: Zpk {
                gain: t.zpk.gain * gains.p,
                ..t.zpk.clone()
            },
            ..t.clone()
        })
        .collect();
    Ok(ClassicalChannels {
        prefilter,
        closed_loop,
        closed_loop_tfs,
    })
}

/// σ_min[I + L⁻¹] and τ_max of a loop `loop_ss` whose closed loop has `closed_loop_poles`.
pub fn loop_robustness(
    plant: &PlantAnalysis,
    loop_ss: &StateSpace,
    closed_loop_poles: &[C64],
    sweep: &SweepOptions,
) -> CoreResult<Robustness> {
    let lev = LoopEvaluator::new(loop_ss);
    loop_robustness_with(plant, &lev, closed_loop_poles, sweep)
}

/// [`loop_robustness`] on the loop's shared evaluator `lev`.
pub fn loop_robustness_with(
    plant: &PlantAnalysis,
    lev: &LoopEvaluator,
    closed_loop_poles: &[C64],
    sweep: &SweepOptions,
) -> CoreResult<Robustness> {
    let features = plant.sweep_features(closed_loop_poles);
    analyze_with(
        lev,
        sweep.omega_range_rad_s,
        sweep.n_base,
        &features,
        hurwitz(closed_loop_poles),
    )
}

/// The Eq. 30/33 approximation of the classical loop's σ_min (static compensator K).
pub fn classical_approximation(
    plant: &PlantAnalysis,
    k: &DMatrix<f64>,
    lev: &LoopEvaluator,
    closed_loop_poles: &[C64],
    robustness: &Robustness,
    sweep: &SweepOptions,
) -> CoreResult<SigmaApprox> {
    let k_ss = StateSpace::new(
        DMatrix::zeros(0, 0),
        DMatrix::zeros(0, 2),
        DMatrix::zeros(2, 0),
        Some(k.clone()),
    )?;
    let (w_plot, s_plot) = robustness.within(sweep.omega_range_rad_s);
    let ev = Some(&**lev.loop_evaluator());
    sigma_approximation_with(&k_ss, &plant.g, ev, closed_loop_poles, &w_plot, &s_plot)
}

/// Synthesises the classical design (the stages of
/// [`Pipeline`](super::pipeline::Pipeline), run in order without memoization).
pub fn design_classical(
    plant: &PlantAnalysis,
    outputs: &[String],
    gains: &ClassicalGains,
    ranges: &LocusRanges,
    sweep: &SweepOptions,
) -> CoreResult<ClassicalDesign> {
    check_classical(plant, gains)?;
    let locus =
        |w: ClassicalLocus| classical_locus(plant, w, gains, w.range(ranges), LocusGains::Adaptive);
    let locus_k22 = locus(ClassicalLocus::K22)?;
    let locus_kcf = locus(ClassicalLocus::Kcf)?;
    let locus_k11 = locus(ClassicalLocus::K11)?;
    let lp = classical_loop(plant, gains)?;
    let ch = classical_channels(plant, outputs, gains)?;
    let lev = LoopEvaluator::new(&lp.loop_ss);
    let robustness = loop_robustness_with(plant, &lev, &lp.closed_loop_poles, sweep)?;
    let analytic = classical_approximation(
        plant,
        &lp.k,
        &lev,
        &lp.closed_loop_poles,
        &robustness,
        sweep,
    )?;
    Ok(ClassicalDesign::assemble(
        *gains,
        [locus_k22, locus_kcf, locus_k11],
        lp,
        ch,
        robustness,
        analytic,
    ))
}

impl ClassicalDesign {
    /// The design from its stages' results.
    pub fn assemble(
        gains: ClassicalGains,
        [locus_k22, locus_kcf, locus_k11]: [RootLocus; 3],
        lp: ClassicalLoop,
        ch: ClassicalChannels,
        robustness: Robustness,
        analytic: SigmaApprox,
    ) -> Self {
        ClassicalDesign {
            gains,
            k: lp.k,
            prefilter: ch.prefilter,
            locus_k22,
            locus_kcf,
            locus_k11,
            closed_loop: ch.closed_loop,
            closed_loop_poles: lp.closed_loop_poles,
            modes: lp.modes,
            closed_loop_tfs: ch.closed_loop_tfs,
            loop_ss: lp.loop_ss,
            robustness,
            analytic,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::design::model::Model;
    use crate::core::lti::poly::match_to;

    /// The channels rescaled from p = 1 are the channels computed at p: the same gains to
    /// rounding, the same zeros and poles (paper and 24-state models, p of either sign); p = 0
    /// is computed.
    #[test]
    fn channels_rescaled_from_unit_p_are_the_computed_ones() {
        for file in [None, Some("tests/models/elastic_transport_24.toml")] {
            let model = file.map_or_else(Model::elastic_transport, Model::repo_file);
            let plant = PlantAnalysis::new(&model).unwrap();
            for p in [0.6, -2.3, 0.0] {
                let g = ClassicalGains {
                    p,
                    ..ClassicalGains::PAPER
                };
                let lp = classical_loop(&plant, &g).unwrap();
                let unit = unit_channel_tfs(&plant, &model.outputs, &g, &lp).unwrap();
                let got = classical_channels_from_unit(&plant, &model.outputs, &g, &unit).unwrap();
                let want = classical_channels(&plant, &model.outputs, &g).unwrap();
                assert_eq!(got.closed_loop, want.closed_loop);
                assert_eq!(got.prefilter, want.prefilter);
                for (a, b) in got.closed_loop_tfs.iter().zip(&want.closed_loop_tfs) {
                    let (za, zb) = (&a.zpk, &b.zpk);
                    assert!(
                        (za.gain - zb.gain).abs() <= 1e-10 * zb.gain.abs(),
                        "{file:?} p = {p} {}: gain {} vs {}",
                        a.output,
                        za.gain,
                        zb.gain
                    );
                    assert_eq!(za.zeros.len(), zb.zeros.len(), "{file:?} p = {p}");
                    let m = match_to(&zb.zeros, za.zeros.clone());
                    for (x, y) in m.iter().zip(&zb.zeros) {
                        assert!((x - y).norm() <= 1e-7 * y.norm().max(1.0), "{x} vs {y}");
                    }
                    assert_eq!(za.poles, zb.poles);
                }
            }
        }
    }

    fn plant_96() -> PlantAnalysis {
        let model = Model::repo_file("assets/models/elastic_transport_96.toml");
        PlantAnalysis::new(&model).unwrap()
    }

    /// A locus is traced once per range: its own gain moves only the markers, which are the
    /// closed-loop roots there (the k11 locus's are the classical loop's poles).
    #[test]
    fn a_locus_does_not_depend_on_its_own_gain_at_96_states() {
        let plant = plant_96();
        let g = ClassicalGains::default();
        let ranges = LocusRanges::default();
        let which = ClassicalLocus::K11;
        let range = locus_range(
            &plant,
            which,
            &g,
            which.range(&ranges),
            LocusGains::Adaptive,
        );
        let moved = ClassicalGains {
            k11: 0.5 * (g.k11 + range.1),
            ..g
        };
        assert_eq!(
            range,
            locus_range(
                &plant,
                which,
                &moved,
                which.range(&ranges),
                LocusGains::Adaptive
            )
        );
        let a = classical_locus(
            &plant,
            which,
            &g,
            which.range(&ranges),
            LocusGains::Adaptive,
        );
        let b = classical_locus(
            &plant,
            which,
            &moved,
            which.range(&ranges),
            LocusGains::Adaptive,
        );
        let (a, b) = (a.unwrap(), b.unwrap());
        assert_eq!((&a.gains, &a.branches), (&b.gains, &b.branches));
        assert_eq!(b.current_gain, moved.k11);
        let want = classical_loop(&plant, &moved).unwrap().closed_loop_poles;
        assert_eq!(want.len(), b.current_poles.len());
        for (got, w) in match_to(&want, b.current_poles.clone()).iter().zip(&want) {
            assert!((got - w).norm() <= 1e-8 * w.norm().max(1.0), "{got} vs {w}");
        }
    }
}
