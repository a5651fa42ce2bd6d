//! What a user sets ([`DesignInputs`]) and its one validation ([`DesignInputs::validate`]),
//! with neutral field names ([`InputField`]): the command line maps a field to its flag, the
//! app to the widget it highlights.

use serde::{Deserialize, Serialize};

use super::classical::{ClassicalGains, LocusRanges, SweepOptions};
use super::model_following::MfParams;

/// Everything a user can set.
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(default)]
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

/// One field of [`DesignInputs`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum InputField {
    /// Classical q′ → δC gain k22.
    K22,
    /// Classical crossfeed kcf.
    Kcf,
    /// Classical q → δE gain k11.
    K11,
    /// Classical prefilter p.
    P,
    /// LQR control weight ρ.
    Rho,
    /// Q weight on α.
    QAlpha,
    /// Q weight on q.
    QQ,
    /// Followed model ωn.
    ModelWn,
    /// Followed model ζ.
    ModelZeta,
    /// Followed model α gain k_α.
    ModelAlphaGain,
    /// Followed model q gain k_q.
    ModelQGain,
    /// Followed model q zero z_q.
    ModelQZero,
    /// LTR recovery gain q.
    LtrQ,
    /// The ρ locus range.
    RhoRange,
    /// The compensator's cancellation tolerance.
    CancelTol,
    /// A classical locus gain range.
    LocusRange,
}

impl InputField {
    /// The field's name in the paper's notation.
    pub fn name(self) -> &'static str {
        match self {
            InputField::K22 => "k22",
            InputField::Kcf => "kcf",
            InputField::K11 => "k11",
            InputField::P => "p",
            InputField::Rho => "ρ",
            InputField::QAlpha => "Q weight on α",
            InputField::QQ => "Q weight on q",
            InputField::ModelWn => "model ωn",
            InputField::ModelZeta => "model ζ",
            InputField::ModelAlphaGain => "model α gain",
            InputField::ModelQGain => "model q gain",
            InputField::ModelQZero => "model q zero",
            InputField::LtrQ => "q_ltr",
            InputField::RhoRange => "ρ locus range",
            InputField::CancelTol => "cancellation tolerance",
            InputField::LocusRange => "locus gain range",
        }
    }
}

impl std::fmt::Display for InputField {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A design input out of its admissible range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("invalid {field} = {value}: {reason}")]
pub struct InputError {
    /// Which field.
    pub field: InputField,
    /// The value given.
    pub value: f64,
    /// Why it is not admissible.
    pub reason: &'static str,
}

/// Reason of a non-finite number.
pub const MUST_BE_FINITE: &str = "must be a finite number";
/// Reason of a non-positive ρ.
pub const RHO_POSITIVE: &str = "the control weight ρ must be a positive finite number";
/// Reason of a negative recovery gain.
pub const LTR_Q_NON_NEGATIVE: &str = "the recovery gain q must be a non-negative finite number";

impl DesignInputs {
    /// Checks every field (the first offending one is named): finite classical gains,
    /// ρ > 0, positive Q weights, a followed model with ωn > 0 and non-zero gains, q_ltr ≥ 0,
    /// a positive ρ locus range, a finite cancellation tolerance and finite, non-empty locus
    /// ranges.
    pub fn validate(&self) -> Result<(), InputError> {
        let err = |field, value, reason| {
            Err(InputError {
                field,
                value,
                reason,
            })
        };
        let c = &self.classical;
        for (f, v) in [
            (InputField::K22, c.k22),
            (InputField::Kcf, c.kcf),
            (InputField::K11, c.k11),
            (InputField::P, c.p),
        ] {
            if !v.is_finite() {
                return err(f, v, MUST_BE_FINITE);
            }
        }
        let mf = &self.mf;
        if !(mf.rho.is_finite() && mf.rho > 0.0) {
            return err(InputField::Rho, mf.rho, RHO_POSITIVE);
        }
        for (f, w) in [
            (InputField::QAlpha, mf.q_weights[0]),
            (InputField::QQ, mf.q_weights[1]),
        ] {
            if !(w.is_finite() && w > 0.0) {
                return err(f, w, "must be positive");
            }
        }
        let m = &mf.model;
        for (f, v) in [
            (InputField::ModelWn, m.wn),
            (InputField::ModelZeta, m.zeta),
            (InputField::ModelAlphaGain, m.alpha_gain),
            (InputField::ModelQGain, m.q_gain),
            (InputField::ModelQZero, m.q_zero),
        ] {
            if !v.is_finite() {
                return err(f, v, "must be finite");
            }
        }
        if m.wn <= 0.0 {
            return err(InputField::ModelWn, m.wn, "must be positive");
        }
        for (f, v) in [
            (InputField::ModelAlphaGain, m.alpha_gain),
            (InputField::ModelQGain, m.q_gain),
        ] {
            if v == 0.0 {
                return err(f, v, "the α and q gains of Eq. 14 must be non-zero");
            }
        }
        if !(mf.ltr_q.is_finite() && mf.ltr_q >= 0.0) {
            return err(InputField::LtrQ, mf.ltr_q, LTR_Q_NON_NEGATIVE);
        }
        for v in [mf.rho_range.0, mf.rho_range.1] {
            if !(v.is_finite() && v > 0.0) {
                return err(InputField::RhoRange, v, RHO_POSITIVE);
            }
        }
        if !mf.cancel_tol.is_finite() {
            return err(InputField::CancelTol, mf.cancel_tol, MUST_BE_FINITE);
        }
        let r = &self.ranges;
        for (a, b) in [r.k22, r.kcf, r.k11] {
            for v in [a, b] {
                if !v.is_finite() {
                    return err(InputField::LocusRange, v, MUST_BE_FINITE);
                }
            }
            if a == b {
                return err(InputField::LocusRange, a, "the range must not be empty");
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_each_field_is_named() {
        assert_eq!(DesignInputs::default().validate(), Ok(()));
        let field = |f: fn(&mut DesignInputs)| {
            let mut i = DesignInputs::default();
            f(&mut i);
            i.validate().map_err(|e| e.field)
        };
        assert_eq!(field(|i| i.classical.kcf = f64::NAN), Err(InputField::Kcf));
        assert_eq!(field(|i| i.mf.rho = 0.0), Err(InputField::Rho));
        assert_eq!(field(|i| i.mf.rho = -3.0), Err(InputField::Rho));
        assert_eq!(field(|i| i.mf.ltr_q = -1.0), Err(InputField::LtrQ));
        assert_eq!(field(|i| i.mf.ltr_q = 0.0), Ok(()));
        assert_eq!(field(|i| i.mf.q_weights[1] = 0.0), Err(InputField::QQ));
        assert_eq!(field(|i| i.mf.model.wn = -1.0), Err(InputField::ModelWn));
        let e = DesignInputs {
            mf: MfParams {
                rho: 0.0,
                ..Default::default()
            },
            ..Default::default()
        }
        .validate()
        .expect_err("ρ = 0");
        // Neutral words: the field's own name, no command-line flag.
        assert_eq!(
            e.to_string(),
            "invalid ρ = 0: the control weight ρ must be a positive finite number"
        );
    }
}
