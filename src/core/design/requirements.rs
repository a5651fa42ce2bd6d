//! Design requirements and their pass/fail check, as sisotool's design constraints: a
//! damping floor ζ_min, a natural-frequency band [ωn_min, ωn_max], a 2 % settling time
//! T_s (every pole's real part ≤ −4/T_s, from T_s ≈ 4/(ζωn)) on the closed-loop poles, and a
//! floor τ_min on the allowable delay τ_max of the σ_min robustness test.
//!
//! Which poles are checked (the loop the pilot flies, [`checked_poles`]):
//! - classical: the closed loop with k22, kcf and k11 all closed
//!   ([`ClassicalDesign::closed_loop_poles`], the k11 locus's current poles);
//! - model following: the closed loop of the LTR compensator on the plant, as the pilot's δ
//!   sees it: the poles of A − B·K_x. The observer poles of the LTR loop are not checked: they
//!   are uncontrollable from δ (separation), and the LTR recovery puts them at the plant's
//!   zeros (cancelled, e.g. −0.08 and −0.46 s⁻¹ here) and far out (−4·10³, −2·10⁴ s⁻¹), where a
//!   damping or ωn test says nothing about the response. The command state's pole
//!   ([`COMMAND_POLE`], the LQR's δ̇ = −100δ) is a device of the synthesis, not of the loop,
//!   and is left out too.
//!
//! A closed loop with a pole at Re s ≥ 0 (the origin included: not asymptotically stable) or
//! a non-finite pole fails every check, and the report says why. A real pole has ζ = 1.
//!
//! Defaults ([`Requirements::default`]): the paper states no requirements, so these are
//! defaults, chosen so that a flight-control engineer recognises them and the paper's two
//! designs pass: ζ ≥ 0.1 on every mode (the paper raises the aeroelastic mode's damping from
//! 0.073 to 0.12 and the short period's to 0.45–0.54; MIL-F-8785C's 0.35 short-period floor
//! would fail the aeroelastic mode, which is checked too), ωn within 1–10 rad/s (the range
//! where the fourth-order model is valid, paper §II: "the anticipated critical frequency range
//! of 1–10 rad/s", the next mode at 11 rad/s unmodelled), T_s ≤ 8 s, and τ_max ≥ 0.1 s
//! (MIL-F-8785C's Level 1 limit on the equivalent time delay).
//!
//! [`ClassicalDesign::closed_loop_poles`]: super::classical::ClassicalDesign::closed_loop_poles

use serde::{Deserialize, Serialize};

use super::model_following::{MfDesign, COMMAND_POLE};
use super::pipeline::Design;
use crate::core::lti::linalg::C64;
use crate::core::lti::poly::fmt_num;
use crate::core::lti::robustness::Robustness;

/// Relative slack of every comparison: a pole on a boundary (up to rounding) passes.
pub const BOUNDARY_REL_TOL: f64 = 1e-9;

/// The 2 % settling-time constant: T_s ≈ 4/(ζωn) = 4/|Re s|.
pub const SETTLING_CONSTANT: f64 = 4.0;

/// The design requirements; `None` switches a requirement off.
///
/// Serialized (the design file's `[requirements]`) with a missing key meaning "off", so a
/// saved set reads back as it was; a file without the table gets [`Requirements::default`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Requirements {
    /// Minimum damping ratio ζ of every checked pole (0 to 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub zeta_min: Option<f64>,
    /// Minimum natural frequency ωn = |s| of every checked pole (rad/s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wn_min_rad_s: Option<f64>,
    /// Maximum natural frequency ωn of every checked pole (rad/s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wn_max_rad_s: Option<f64>,
    /// Maximum 2 % settling time T_s (s): every checked pole has Re s ≤ −4/T_s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub settling_s: Option<f64>,
    /// Minimum allowable delay τ_max of the robustness test (s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tau_min_s: Option<f64>,
}

impl Default for Requirements {
    /// ζ ≥ 0.1, 1 ≤ ωn ≤ 10 rad/s, T_s ≤ 8 s, τ_max ≥ 0.1 s (see the module docs for why).
    fn default() -> Self {
        Requirements {
            zeta_min: Some(0.1),
            wn_min_rad_s: Some(1.0),
            wn_max_rad_s: Some(10.0),
            settling_s: Some(8.0),
            tau_min_s: Some(0.1),
        }
    }
}

/// One requirement (a field of [`Requirements`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum RequirementField {
    /// [`Requirements::zeta_min`].
    ZetaMin,
    /// [`Requirements::wn_min_rad_s`].
    WnMin,
    /// [`Requirements::wn_max_rad_s`].
    WnMax,
    /// [`Requirements::settling_s`].
    Settling,
    /// [`Requirements::tau_min_s`].
    TauMin,
}

impl RequirementField {
    /// All fields, in display order.
    pub const ALL: [RequirementField; 5] = [
        RequirementField::ZetaMin,
        RequirementField::WnMin,
        RequirementField::WnMax,
        RequirementField::Settling,
        RequirementField::TauMin,
    ];

    /// The JSON and design-file key (`zeta_min`, `wn_min_rad_s`, …).
    pub fn key(self) -> &'static str {
        match self {
            RequirementField::ZetaMin => "zeta_min",
            RequirementField::WnMin => "wn_min_rad_s",
            RequirementField::WnMax => "wn_max_rad_s",
            RequirementField::Settling => "settling_s",
            RequirementField::TauMin => "tau_min_s",
        }
    }

    /// The requirement in the user's words.
    pub fn label(self) -> &'static str {
        match self {
            RequirementField::ZetaMin => "minimum damping ratio ζ_min",
            RequirementField::WnMin => "minimum natural frequency ωn_min",
            RequirementField::WnMax => "maximum natural frequency ωn_max",
            RequirementField::Settling => "settling time T_s (2 %)",
            RequirementField::TauMin => "minimum allowable delay τ_min",
        }
    }

    /// The short symbol (`ζ`, `ωn`, `T_s`, `τ_max`) and the unit of its values.
    pub fn symbol_unit(self) -> (&'static str, &'static str) {
        match self {
            RequirementField::ZetaMin => ("ζ", ""),
            RequirementField::WnMin | RequirementField::WnMax => ("ωn", "rad/s"),
            RequirementField::Settling => ("T_s", "s"),
            RequirementField::TauMin => ("τ_max", "s"),
        }
    }

    /// The target's comparison (`≥` or `≤`).
    pub fn relation(self) -> &'static str {
        match self {
            RequirementField::ZetaMin | RequirementField::WnMin | RequirementField::TauMin => "≥",
            RequirementField::WnMax | RequirementField::Settling => "≤",
        }
    }

    /// The default value (switching a requirement on starts from it).
    pub fn default_value(self) -> f64 {
        Requirements::default().get(self).unwrap_or(1.0)
    }
}

/// Why a [`Requirements`] set is refused, naming the requirement.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RequirementError {
    /// A target is NaN or infinite.
    #[error("{} = {value}: give a finite number", .field.label())]
    NotFinite {
        /// Which requirement.
        field: RequirementField,
        /// The value given.
        value: f64,
    },
    /// A target outside its range.
    #[error("{} = {value}: {reason}", .field.label())]
    OutOfRange {
        /// Which requirement.
        field: RequirementField,
        /// The value given.
        value: f64,
        /// The accepted range, in words.
        reason: &'static str,
    },
    /// ωn_min above ωn_max: no pole can pass.
    #[error(
        "the ωn band is empty: ωn_min = {min_rad_s} rad/s is above ωn_max = {max_rad_s} rad/s"
    )]
    EmptyBand {
        /// ωn_min (rad/s).
        min_rad_s: f64,
        /// ωn_max (rad/s).
        max_rad_s: f64,
    },
}

impl RequirementError {
    /// The requirement the error is about (ωn_min for an empty band).
    pub fn field(&self) -> RequirementField {
        match self {
            RequirementError::NotFinite { field, .. }
            | RequirementError::OutOfRange { field, .. } => *field,
            RequirementError::EmptyBand { .. } => RequirementField::WnMin,
        }
    }
}

impl Requirements {
    /// No requirement (everything passes).
    pub const NONE: Requirements = Requirements {
        zeta_min: None,
        wn_min_rad_s: None,
        wn_max_rad_s: None,
        settling_s: None,
        tau_min_s: None,
    };

    /// The target of one requirement (`None`: off).
    pub fn get(&self, f: RequirementField) -> Option<f64> {
        match f {
            RequirementField::ZetaMin => self.zeta_min,
            RequirementField::WnMin => self.wn_min_rad_s,
            RequirementField::WnMax => self.wn_max_rad_s,
            RequirementField::Settling => self.settling_s,
            RequirementField::TauMin => self.tau_min_s,
        }
    }

    /// The slot of one requirement.
    pub fn get_mut(&mut self, f: RequirementField) -> &mut Option<f64> {
        match f {
            RequirementField::ZetaMin => &mut self.zeta_min,
            RequirementField::WnMin => &mut self.wn_min_rad_s,
            RequirementField::WnMax => &mut self.wn_max_rad_s,
            RequirementField::Settling => &mut self.settling_s,
            RequirementField::TauMin => &mut self.tau_min_s,
        }
    }

    /// Checks every target: finite; 0 ≤ ζ_min ≤ 1; ωn_min ≥ 0; ωn_max, T_s, τ_min > 0;
    /// ωn_min ≤ ωn_max.
    ///
    /// # Errors
    /// The first target refused, named ([`RequirementError`]).
    pub fn validate(&self) -> Result<(), RequirementError> {
        for f in RequirementField::ALL {
            let Some(v) = self.get(f) else { continue };
            if !v.is_finite() {
                return Err(RequirementError::NotFinite { field: f, value: v });
            }
            let bad = |reason| {
                Err(RequirementError::OutOfRange {
                    field: f,
                    value: v,
                    reason,
                })
            };
            match f {
                RequirementField::ZetaMin if !(0.0..=1.0).contains(&v) => {
                    return bad("a damping ratio lies in [0, 1]")
                }
                RequirementField::WnMin if v < 0.0 => return bad("give ωn_min ≥ 0 rad/s"),
                RequirementField::WnMax if v <= 0.0 => return bad("give ωn_max > 0 rad/s"),
                RequirementField::Settling if v <= 0.0 => return bad("give a settling time > 0 s"),
                RequirementField::TauMin if v <= 0.0 => return bad("give τ_min > 0 s"),
                _ => {}
            }
        }
        if let (Some(lo), Some(hi)) = (self.wn_min_rad_s, self.wn_max_rad_s) {
            if lo > hi {
                return Err(RequirementError::EmptyBand {
                    min_rad_s: lo,
                    max_rad_s: hi,
                });
            }
        }
        Ok(())
    }

    /// Whether no requirement is on.
    pub fn is_empty(&self) -> bool {
        *self == Requirements::NONE
    }

    /// The largest real part a pole may have to meet the settling time (−4/T_s), if set.
    pub fn settling_re_max(&self) -> Option<f64> {
        self.settling_s.map(|t| -SETTLING_CONSTANT / t)
    }
}

/// The allowable delay of a loop, as the τ check reads it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DelayBound {
    /// τ_max (s).
    Bounded(f64),
    /// σ_min ≥ 2 at every frequency: any delay is tolerated.
    Unbounded,
    /// The loop's nominal closed loop is unstable: τ_max is not defined.
    Unstable,
}

impl From<&Robustness> for DelayBound {
    fn from(r: &Robustness) -> Self {
        match (r.nominal_stable, r.tau_max_s) {
            (false, _) => DelayBound::Unstable,
            (true, Some(t)) => DelayBound::Bounded(t),
            (true, None) => DelayBound::Unbounded,
        }
    }
}

/// One requirement checked on one design.
#[derive(Clone, Debug, PartialEq)]
pub struct RequirementCheck {
    /// Which requirement.
    pub field: RequirementField,
    /// Its target (units of [`RequirementField::symbol_unit`]).
    pub target: f64,
    /// The worst value over the checked poles (lowest ζ or ωn, highest ωn, longest settling
    /// time) or τ_max; `None` when there is none (no poles, τ_max unbounded or undefined).
    pub measured: Option<f64>,
    /// The measured value in words when `measured` is `None` ("unbounded", "undefined").
    pub note: Option<&'static str>,
    /// Whether the design meets it.
    pub pass: bool,
    /// The pole that sets `measured` (pole checks only).
    pub worst_pole: Option<C64>,
}

impl RequirementCheck {
    /// The target in words: `ζ ≥ 0.1`, `ωn ≤ 10 rad/s`, `T_s ≤ 8 s`, `τ_max ≥ 0.1 s`.
    pub fn target_text(&self) -> String {
        let (sym, unit) = self.field.symbol_unit();
        let unit = if unit.is_empty() {
            String::new()
        } else {
            format!(" {unit}")
        };
        format!("{sym} {} {}{unit}", self.field.relation(), self.target)
    }

    /// The measured value in words, with its unit (three significant digits), or the note.
    pub fn measured_text(&self) -> String {
        let (_, unit) = self.field.symbol_unit();
        match (self.measured, self.note) {
            (Some(v), _) if unit.is_empty() => fmt_num(v, 3),
            (Some(v), _) => format!("{} {unit}", fmt_num(v, 3)),
            (None, Some(n)) => n.to_string(),
            (None, None) => "—".to_string(),
        }
    }

    /// The worst pole in words (`−0.754 ± j6.02`), when the check has one.
    pub fn pole_text(&self) -> Option<String> {
        self.worst_pole.map(|p| {
            if p.im == 0.0 {
                fmt_num(p.re, 3)
            } else {
                format!("{} ± j{}", fmt_num(p.re, 3), fmt_num(p.im.abs(), 3))
            }
        })
    }
}

/// Every requirement that is on, checked on one design.
#[derive(Clone, Debug, PartialEq)]
pub struct RequirementReport {
    /// The checks, in [`RequirementField::ALL`] order.
    pub items: Vec<RequirementCheck>,
    /// Whether every checked pole has Re s < 0 (and is finite): when false, every check fails.
    pub stable: bool,
    /// A pole that makes the loop unstable (or non-finite), when not `stable`.
    pub unstable_pole: Option<C64>,
}

impl RequirementReport {
    /// Whether every check passes (an empty set passes).
    pub fn pass(&self) -> bool {
        self.items.iter().all(|c| c.pass)
    }

    /// The text lines of the report: one per check, `✔ ζ ≥ 0.1: 0.125 (pole …)` or `✘ …`,
    /// after a line naming an unstable pole.
    pub fn lines(&self) -> Vec<String> {
        let mut o = Vec::new();
        if let Some(p) = self.unstable_pole {
            o.push(format!(
                "closed loop unstable (pole at {} {} j{}): every requirement fails",
                fmt_num(p.re, 3),
                if p.im < 0.0 { '−' } else { '+' },
                fmt_num(p.im.abs(), 3)
            ));
        }
        for c in &self.items {
            let pole = c
                .pole_text()
                .map(|p| format!(" (pole {p})"))
                .unwrap_or_default();
            o.push(format!(
                "{} {}: {}{pole}",
                if c.pass { '✔' } else { '✘' },
                c.target_text(),
                c.measured_text()
            ));
        }
        o
    }
}

/// What each design's check reads, in words (the report and the JSON say it).
pub const CHECKED_POLES: [(&str, &str); 2] = [
    ("classical", "the closed loop with k22, kcf and k11 closed"),
    (
        "model_following",
        "A − B·K_x, the LTR loop as the pilot's δ sees it; its observer poles \
         (uncontrollable from δ) and the LQR's command pole −100 are not checked",
    ),
];

/// ζ and ωn of a pole (ζ = −Re s/|s|; a pole at the origin gets ζ = 0, ωn = 0).
pub fn zeta_wn(p: C64) -> (f64, f64) {
    let wn = p.norm();
    if wn > 0.0 {
        (-p.re / wn, wn)
    } else {
        (0.0, 0.0)
    }
}

/// The pole minimising `key`, with its key.
fn worst(poles: &[C64], key: impl Fn(C64) -> f64) -> Option<(f64, C64)> {
    poles
        .iter()
        .map(|p| (key(*p), *p))
        .fold(None, |best: Option<(f64, C64)>, (k, p)| match best {
            Some((bk, _)) if bk <= k => best,
            _ => Some((k, p)),
        })
}

/// Checks `req` on the closed-loop `poles` of one design and its allowable delay `delay`
/// (see the module docs for which poles; a pole on a boundary passes, [`BOUNDARY_REL_TOL`]).
pub fn evaluate(req: &Requirements, poles: &[C64], delay: DelayBound) -> RequirementReport {
    let unstable_pole = poles
        .iter()
        .copied()
        .find(|p| !(p.re.is_finite() && p.im.is_finite() && p.re < 0.0));
    let stable = unstable_pole.is_none();
    let tol = BOUNDARY_REL_TOL;
    let mut items = Vec::new();
    for field in RequirementField::ALL {
        let Some(target) = req.get(field) else {
            continue;
        };
        let mut note = None;
        let (measured, worst_pole, meets) = match field {
            RequirementField::ZetaMin => {
                let w = worst(poles, |p| zeta_wn(p).0);
                (
                    w.map(|(z, _)| z),
                    w.map(|(_, p)| p),
                    w.is_none_or(|(z, _)| z >= target - tol),
                )
            }
            RequirementField::WnMin => {
                let w = worst(poles, |p| zeta_wn(p).1);
                (
                    w.map(|(z, _)| z),
                    w.map(|(_, p)| p),
                    w.is_none_or(|(v, _)| v >= target * (1.0 - tol)),
                )
            }
            RequirementField::WnMax => {
                let w = worst(poles, |p| -zeta_wn(p).1);
                (
                    w.map(|(v, _)| -v),
                    w.map(|(_, p)| p),
                    w.is_none_or(|(v, _)| -v <= target * (1.0 + tol)),
                )
            }
            RequirementField::Settling => {
                // The slowest decay sets the settling time: the largest real part.
                let w = worst(poles, |p| -p.re);
                let ts = w.map(|(v, _)| SETTLING_CONSTANT / v);
                (
                    ts.filter(|t| t.is_finite() && *t > 0.0),
                    w.map(|(_, p)| p),
                    ts.is_none_or(|t| t > 0.0 && t <= target * (1.0 + tol)),
                )
            }
            RequirementField::TauMin => match delay {
                DelayBound::Bounded(t) => (Some(t), None, t >= target * (1.0 - tol)),
                DelayBound::Unbounded => {
                    note = Some("unbounded");
                    (None, None, true)
                }
                DelayBound::Unstable => {
                    note = Some("undefined (loop unstable)");
                    (None, None, false)
                }
            },
        };
        if measured.is_none() && note.is_none() && field != RequirementField::TauMin {
            note = Some(if poles.is_empty() {
                "no poles"
            } else {
                "unstable"
            });
        }
        items.push(RequirementCheck {
            field,
            target,
            measured,
            note,
            pass: stable && meets,
            worst_pole,
        });
    }
    RequirementReport {
        items,
        stable,
        unstable_pole,
    }
}

/// The closed-loop poles the model-following check reads: A − B·K_x's, the state-feedback
/// poles less the command state's [`COMMAND_POLE`] (the one nearest it: A_z − B_z·K is block
/// triangular, so it is there exactly, up to rounding).
pub fn mf_checked_poles(m: &MfDesign) -> Vec<C64> {
    let mut poles = m.state_feedback_poles.clone();
    let command = C64::new(COMMAND_POLE, 0.0);
    if let Some((i, _)) = poles
        .iter()
        .enumerate()
        .filter(|(_, p)| p.re.is_finite() && p.im.is_finite())
        .min_by(|a, b| (a.1 - command).norm().total_cmp(&(b.1 - command).norm()))
    {
        poles.remove(i);
    }
    poles
}

/// The poles the check reads for each design of `design` (`None`: not computed): see the
/// module docs.
pub fn checked_poles(design: &Design) -> (Option<Vec<C64>>, Option<Vec<C64>>) {
    (
        design
            .classical
            .as_ref()
            .map(|c| c.closed_loop_poles.clone()),
        design.model_following.as_ref().map(|m| mf_checked_poles(m)),
    )
}

/// The requirements checked on both designs of a pipeline result.
#[derive(Clone, Debug, PartialEq)]
pub struct DesignChecks {
    /// The classical design (`None`: not computed).
    pub classical: Option<RequirementReport>,
    /// The model-following design with LTR (`None`: not computed).
    pub model_following: Option<RequirementReport>,
}

/// Checks `req` on both designs of `design`: the classical loop's poles and τ_max, the
/// model-following loop's ([`mf_checked_poles`]) and τ_max with the LTR compensator.
pub fn check_design(req: &Requirements, design: &Design) -> DesignChecks {
    DesignChecks {
        classical: design
            .classical
            .as_ref()
            .map(|c| evaluate(req, &c.closed_loop_poles, DelayBound::from(&c.robustness))),
        model_following: design
            .model_following
            .as_ref()
            .map(|m| evaluate(req, &mf_checked_poles(m), DelayBound::from(&m.robustness))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pole(zeta: f64, wn: f64) -> C64 {
        C64::new(-zeta * wn, wn * (1.0 - zeta * zeta).sqrt())
    }

    fn check(r: &RequirementReport, f: RequirementField) -> &RequirementCheck {
        r.items
            .iter()
            .find(|c| c.field == f)
            .expect("check present")
    }

    #[test]
    fn empty_requirement_set_passes_anything_stable() {
        let r = evaluate(
            &Requirements::NONE,
            &[pole(0.01, 100.0)],
            DelayBound::Bounded(1e-6),
        );
        assert!(r.items.is_empty());
        assert!(r.pass());
        assert!(Requirements::NONE.is_empty());
        assert!(!Requirements::default().is_empty());
    }

    #[test]
    fn a_pole_on_every_boundary_passes() {
        let req = Requirements {
            zeta_min: Some(0.5),
            wn_min_rad_s: Some(2.0),
            wn_max_rad_s: Some(2.0),
            settling_s: Some(4.0),
            tau_min_s: Some(0.2),
        };
        // ζ = 0.5, ωn = 2: Re s = −1 = −4/T_s.
        let p = pole(0.5, 2.0);
        let r = evaluate(&req, &[p, p.conj()], DelayBound::Bounded(0.2));
        assert_eq!(r.items.len(), 5);
        assert!(r.pass(), "{r:?}");
        // Just beyond each boundary fails that check alone.
        let q = pole(0.49, 2.0);
        let r = evaluate(&req, &[q], DelayBound::Bounded(0.2));
        assert!(!check(&r, RequirementField::ZetaMin).pass);
        assert!(check(&r, RequirementField::WnMin).pass);
        let r = evaluate(&req, &[p], DelayBound::Bounded(0.199));
        assert!(!check(&r, RequirementField::TauMin).pass);
        assert!(check(&r, RequirementField::ZetaMin).pass);
    }

    #[test]
    fn a_pole_that_fails_only_wn() {
        let req = Requirements {
            zeta_min: Some(0.3),
            wn_min_rad_s: Some(1.0),
            wn_max_rad_s: Some(10.0),
            settling_s: None,
            tau_min_s: None,
        };
        let slow = pole(0.7, 0.5);
        let r = evaluate(&req, &[pole(0.5, 5.0), slow], DelayBound::Unbounded);
        let failed: Vec<RequirementField> = r
            .items
            .iter()
            .filter(|c| !c.pass)
            .map(|c| c.field)
            .collect();
        assert_eq!(failed, vec![RequirementField::WnMin]);
        let c = check(&r, RequirementField::WnMin);
        assert_eq!(c.worst_pole, Some(slow));
        assert!((c.measured.unwrap() - 0.5).abs() < 1e-12);
        assert!((check(&r, RequirementField::ZetaMin).measured.unwrap() - 0.5).abs() < 1e-12);
    }

    #[test]
    fn settling_time_is_set_by_the_slowest_pole() {
        let req = Requirements {
            settling_s: Some(5.0),
            ..Requirements::NONE
        };
        let r = evaluate(
            &req,
            &[C64::new(-0.5, 0.0), C64::new(-3.0, 4.0)],
            DelayBound::Unbounded,
        );
        let c = check(&r, RequirementField::Settling);
        assert_eq!(c.measured, Some(8.0));
        assert_eq!(c.worst_pole, Some(C64::new(-0.5, 0.0)));
        assert!(!c.pass);
    }

    #[test]
    fn an_unstable_loop_fails_every_check() {
        let req = Requirements::default();
        let good = pole(0.6, 3.0);
        let origin = C64::new(0.0, 0.0);
        for bad in [origin, C64::new(0.1, 2.0), C64::new(f64::NAN, 0.0)] {
            let r = evaluate(&req, &[good, bad], DelayBound::Bounded(1.0));
            assert!(!r.stable);
            assert!(r.unstable_pole.is_some());
            assert!(r.items.iter().all(|c| !c.pass), "{r:?}");
        }
        let r = evaluate(&req, &[good], DelayBound::Unstable);
        assert!(!check(&r, RequirementField::TauMin).pass);
        assert!(check(&r, RequirementField::ZetaMin).pass);
        let r = evaluate(&req, &[good], DelayBound::Unbounded);
        assert!(r.pass());
        assert_eq!(check(&r, RequirementField::TauMin).note, Some("unbounded"));
    }

    #[test]
    fn nan_and_out_of_range_targets_are_refused_by_name() {
        let cases = [
            (
                Requirements {
                    zeta_min: Some(f64::NAN),
                    ..Requirements::NONE
                },
                RequirementField::ZetaMin,
            ),
            (
                Requirements {
                    zeta_min: Some(1.5),
                    ..Requirements::NONE
                },
                RequirementField::ZetaMin,
            ),
            (
                Requirements {
                    wn_max_rad_s: Some(f64::INFINITY),
                    ..Requirements::NONE
                },
                RequirementField::WnMax,
            ),
            (
                Requirements {
                    settling_s: Some(0.0),
                    ..Requirements::NONE
                },
                RequirementField::Settling,
            ),
            (
                Requirements {
                    tau_min_s: Some(-1.0),
                    ..Requirements::NONE
                },
                RequirementField::TauMin,
            ),
            (
                Requirements {
                    wn_min_rad_s: Some(5.0),
                    wn_max_rad_s: Some(2.0),
                    ..Requirements::NONE
                },
                RequirementField::WnMin,
            ),
        ];
        for (req, field) in cases {
            let e = req.validate().unwrap_err();
            assert_eq!(e.field(), field, "{e}");
            let text = e.to_string();
            assert!(
                text.contains(field.label()) || text.contains("ωn band"),
                "{text}"
            );
        }
        assert!(Requirements::default().validate().is_ok());
        assert!(Requirements::NONE.validate().is_ok());
    }

    #[test]
    fn toml_keeps_switched_off_requirements_off() {
        let req = Requirements {
            zeta_min: Some(0.4),
            ..Requirements::NONE
        };
        let text = toml::to_string(&req).unwrap();
        let back: Requirements = toml::from_str(&text).unwrap();
        assert_eq!(back, req);
    }

    #[test]
    fn the_papers_designs_pass_the_defaults() {
        use crate::core::design::model::Model;
        use crate::core::design::pipeline::{DesignInputs, Pipeline, PipelineOptions};
        let design = Pipeline::new(PipelineOptions::report(Default::default()))
            .update(&Model::elastic_transport(), &DesignInputs::default())
            .unwrap();
        let checks = check_design(&Requirements::default(), &design);
        let c = checks.classical.unwrap();
        let m = checks.model_following.unwrap();
        assert!(c.pass(), "{c:?}");
        assert!(m.pass(), "{m:?}");
        // The aeroelastic mode (ζ ≈ 0.12) is the least damped pole of both loops.
        for r in [&c, &m] {
            let z = check(r, RequirementField::ZetaMin);
            assert!((0.11..0.14).contains(&z.measured.unwrap()), "{z:?}");
            assert!(z.worst_pole.unwrap().im.abs() > 5.0);
        }
        // The model-following check reads A − B·K_x: four poles, the command pole left out.
        let mf = design.model_following.as_ref().unwrap();
        let poles = mf_checked_poles(mf);
        assert_eq!(poles.len(), mf.state_feedback_poles.len() - 1);
        assert!(poles.iter().all(|p| (p.re - COMMAND_POLE).abs() > 1.0));
        // ζ_min = 0.9 fails both.
        let strict = Requirements {
            zeta_min: Some(0.9),
            ..Requirements::default()
        };
        let checks = check_design(&strict, &design);
        assert!(!checks.classical.unwrap().pass());
        assert!(!checks.model_following.unwrap().pass());
    }
}
