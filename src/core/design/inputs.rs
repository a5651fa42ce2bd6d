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
        match self.problems().into_iter().next() {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }

    /// Every offending field, one error each, in the order [`Self::validate`] checks them
    /// (the app outlines each with its message, and keeps computing with the others).
    pub fn problems(&self) -> Vec<InputError> {
        let mut out: Vec<InputError> = Vec::new();
        let mut err = |field, value, reason| {
            if !out.iter().any(|e| e.field == field) {
                out.push(InputError {
                    field,
                    value,
                    reason,
                });
            }
        };
        let c = &self.classical;
        for (f, v) in [
            (InputField::K22, c.k22),
            (InputField::Kcf, c.kcf),
            (InputField::K11, c.k11),
            (InputField::P, c.p),
        ] {
            if !v.is_finite() {
                err(f, v, MUST_BE_FINITE);
            }
        }
        let mf = &self.mf;
        if !(mf.rho.is_finite() && mf.rho > 0.0) {
            err(InputField::Rho, mf.rho, RHO_POSITIVE);
        }
        for (f, w) in [
            (InputField::QAlpha, mf.q_weights[0]),
            (InputField::QQ, mf.q_weights[1]),
        ] {
            if !(w.is_finite() && w > 0.0) {
                err(f, w, "a state weight of Q must be a positive finite number");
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
                err(f, v, "must be finite");
            }
        }
        if m.wn <= 0.0 {
            err(
                InputField::ModelWn,
                m.wn,
                "the followed model's natural frequency must be positive",
            );
        }
        for (f, v) in [
            (InputField::ModelAlphaGain, m.alpha_gain),
            (InputField::ModelQGain, m.q_gain),
        ] {
            if v == 0.0 {
                err(f, v, "the α and q gains of Eq. 14 must be non-zero");
            }
        }
        if !(mf.ltr_q.is_finite() && mf.ltr_q >= 0.0) {
            err(InputField::LtrQ, mf.ltr_q, LTR_Q_NON_NEGATIVE);
        }
        for v in [mf.rho_range.0, mf.rho_range.1] {
            if !(v.is_finite() && v > 0.0) {
                err(
                    InputField::RhoRange,
                    v,
                    "both ends of the ρ locus range must be positive finite numbers",
                );
            }
        }
        if !mf.cancel_tol.is_finite() {
            err(InputField::CancelTol, mf.cancel_tol, MUST_BE_FINITE);
        }
        let r = &self.ranges;
        for (a, b) in [r.k22, r.kcf, r.k11] {
            for v in [a, b] {
                if !v.is_finite() {
                    err(InputField::LocusRange, v, MUST_BE_FINITE);
                }
            }
            if a == b {
                err(
                    InputField::LocusRange,
                    a,
                    "a locus range must not be empty (from and to are equal)",
                );
            }
        }
        out
    }

    /// Sets `field` (the whole group for a range) to its value in `from`.
    pub fn copy_field(&mut self, field: InputField, from: &DesignInputs) {
        let (c, f) = (&mut self.classical, &from.classical);
        let (mf, g) = (&mut self.mf, &from.mf);
        match field {
            InputField::K22 => c.k22 = f.k22,
            InputField::Kcf => c.kcf = f.kcf,
            InputField::K11 => c.k11 = f.k11,
            InputField::P => c.p = f.p,
            InputField::Rho => mf.rho = g.rho,
            InputField::QAlpha => mf.q_weights[0] = g.q_weights[0],
            InputField::QQ => mf.q_weights[1] = g.q_weights[1],
            InputField::ModelWn => mf.model.wn = g.model.wn,
            InputField::ModelZeta => mf.model.zeta = g.model.zeta,
            InputField::ModelAlphaGain => mf.model.alpha_gain = g.model.alpha_gain,
            InputField::ModelQGain => mf.model.q_gain = g.model.q_gain,
            InputField::ModelQZero => mf.model.q_zero = g.model.q_zero,
            InputField::LtrQ => mf.ltr_q = g.ltr_q,
            InputField::RhoRange => {
                mf.rho_range = g.rho_range;
                mf.rho_points = g.rho_points;
            }
            InputField::CancelTol => mf.cancel_tol = g.cancel_tol,
            InputField::LocusRange => self.ranges = from.ranges,
        }
    }

    /// These inputs with every offending field taken from `last_good` (a valid set), and the
    /// problems found: what the app computes while a field is being fixed, so the views keep
    /// following every valid field. When `last_good` is itself invalid the result may be too
    /// (the caller validates before computing).
    pub fn repaired(&self, last_good: &DesignInputs) -> (DesignInputs, Vec<InputError>) {
        let problems = self.problems();
        let mut fixed = *self;
        for e in &problems {
            fixed.copy_field(e.field, last_good);
        }
        (fixed, problems)
    }
}

impl InputError {
    /// The problem in the user's words, for the message beside the field: what is wrong and
    /// why (`ρ = -1 is not allowed: the control weight ρ must be a positive finite number`).
    pub fn user_message(&self) -> String {
        format!(
            "{} = {} is not allowed: {}",
            self.field, self.value, self.reason
        )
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
        assert_eq!(
            e.user_message(),
            "ρ = 0 is not allowed: the control weight ρ must be a positive finite number"
        );
        // Neutral words: the field's own name, no command-line flag.
        assert_eq!(
            e.to_string(),
            "invalid ρ = 0: the control weight ρ must be a positive finite number"
        );
    }

    #[test]
    fn every_bad_field_is_listed_and_repaired_from_the_last_good_design() {
        let good = DesignInputs::default();
        let mut bad = good;
        bad.classical.k22 = 0.5; // valid edit
        bad.mf.rho = -1.0;
        bad.mf.model.wn = f64::NAN;
        bad.ranges.kcf = (0.0, 0.0);
        let fields: Vec<_> = bad.problems().iter().map(|e| e.field).collect();
        assert_eq!(
            fields,
            [InputField::Rho, InputField::ModelWn, InputField::LocusRange]
        );
        // validate names the first of them.
        assert_eq!(bad.validate().map_err(|e| e.field), Err(InputField::Rho));
        let (fixed, problems) = bad.repaired(&good);
        assert_eq!(problems.len(), 3);
        assert_eq!(fixed.validate(), Ok(()));
        assert_eq!(fixed.classical.k22, 0.5, "the valid edit is kept");
        assert_eq!(fixed.mf.rho, good.mf.rho);
        assert_eq!(fixed.mf.model.wn, good.mf.model.wn);
        assert_eq!(fixed.ranges, good.ranges);
        // A valid set is its own repair.
        assert_eq!(good.repaired(&bad), (good, Vec::new()));
    }

    #[test]
    fn copy_field_covers_every_field() {
        let a = DesignInputs::default();
        let mut b = a;
        b.classical = ClassicalGains {
            k22: 9.0,
            kcf: 9.0,
            k11: 9.0,
            p: 9.0,
        };
        b.mf.rho = 9.0;
        b.mf.q_weights = [9.0, 9.0];
        b.mf.model.wn = 9.0;
        b.mf.model.zeta = 9.0;
        b.mf.model.alpha_gain = 9.0;
        b.mf.model.q_gain = 9.0;
        b.mf.model.q_zero = 9.0;
        b.mf.ltr_q = 9.0;
        b.mf.rho_range = (9.0, 99.0);
        b.mf.cancel_tol = 9.0;
        b.ranges.k22 = (9.0, 99.0);
        let mut c = a;
        for f in [
            InputField::K22,
            InputField::Kcf,
            InputField::K11,
            InputField::P,
            InputField::Rho,
            InputField::QAlpha,
            InputField::QQ,
            InputField::ModelWn,
            InputField::ModelZeta,
            InputField::ModelAlphaGain,
            InputField::ModelQGain,
            InputField::ModelQZero,
            InputField::LtrQ,
            InputField::RhoRange,
            InputField::CancelTol,
            InputField::LocusRange,
        ] {
            c.copy_field(f, &b);
        }
        assert_eq!(c, b);
    }
}
