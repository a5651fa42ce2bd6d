//! Model and design flags shared by `report`, `snapshot`, `gui`, `map` and `bench`, their
//! documented ranges, and the mapping of the core's neutral parameter names (ρ, q_ltr, k22,
//! …) to the flags the user typed.
//!
//! | flag | accepted |
//! | --- | --- |
//! | `--k22`, `--kcf`, `--k11`, `--p` | finite, \|x\| ≤ [`MAX_GAIN_ABS`] (1e6), and 0 or \|x\| ≥ 1e-100 ([`MIN_ENTRY_ABS`], as for model entries) |
//! | `--rho` | [`RHO_RANGE`]: 1e-6 to 1e9 |
//! | `--ltr-q` | [`LTR_Q_RANGE`]: 0 to 1e8 |
//!
//! | `--zeta-min`, `--wn-min`, `--wn-max`, `--settling`, `--tau-min` (`report`, `snapshot`) | a requirement's target ([`Requirements::validate`]), or `off` |
//!
//! Beyond these the closed loops leave the range where double precision resolves them (the
//! characteristic polynomials overflow at |k| ≈ 1e300, the Hamiltonian of a ρ = 1e-12 problem
//! has a condition number above 1e16, the LTR weight q²·BBᵀ overflows at q ≈ 1e150).

use std::path::PathBuf;

use anyhow::bail;
use clap::Args;

use super::output::terminal_safe;
use crate::core::design::classical::ClassicalGains;
use crate::core::design::model::{Model, MIN_ENTRY_ABS};
use crate::core::design::pipeline::DesignInputs;
use crate::core::design::requirements::{RequirementError, RequirementField, Requirements};
use crate::core::error::CoreError;

/// Largest accepted magnitude of a classical gain or the prefilter.
pub const MAX_GAIN_ABS: f64 = 1e6;

/// Accepted range of the LQR control weight ρ.
pub const RHO_RANGE: (f64, f64) = (1e-6, 1e9);

/// Accepted range of the LTR recovery gain q.
pub const LTR_Q_RANGE: (f64, f64) = (0.0, 1e8);

/// A number as the user wrote it on the command line: messages quote `text`, the
/// computation uses `value`.
#[derive(Clone, Debug, PartialEq)]
pub struct Written {
    /// The parsed value.
    pub value: f64,
    /// The text given.
    pub text: String,
}

impl std::str::FromStr for Written {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let value = s
            .trim()
            .parse::<f64>()
            .map_err(|_| format!("`{}` is not a number", terminal_safe(s)))?;
        Ok(Written {
            value,
            text: s.trim().to_string(),
        })
    }
}

impl std::fmt::Display for Written {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&terminal_safe(&self.text))
    }
}

impl From<f64> for Written {
    fn from(value: f64) -> Self {
        Written {
            value,
            text: format!("{value:?}"),
        }
    }
}

/// Model and design parameters (defaults: the paper's).
#[derive(Args, Clone, Debug, Default)]
pub struct DesignFlags {
    /// Model file: .toml, MATLAB .mat (v5/v7) or NumPy .npz with A, B, C (D) (default: the
    /// paper's Table 1 model).
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// q′ → δC gain k22 (rad/rad/s), |k22| ≤ 1e6 [paper: 0.05].
    #[arg(long, allow_hyphen_values = true)]
    pub k22: Option<Written>,
    /// Elevator-to-canard crossfeed kcf (rad/rad), |kcf| ≤ 1e6 [paper: −1.5].
    #[arg(long, allow_hyphen_values = true)]
    pub kcf: Option<Written>,
    /// q → δE gain k11 (rad/rad/s), |k11| ≤ 1e6 [paper: −0.05].
    #[arg(long, allow_hyphen_values = true)]
    pub k11: Option<Written>,
    /// Prefilter gain p (rad/rad), |p| ≤ 1e6 [paper: 0.6].
    #[arg(long, allow_hyphen_values = true)]
    pub p: Option<Written>,
    /// LQR control weight ρ, R = ρI, 1e-6 to 1e9 [paper: 70].
    #[arg(long, allow_hyphen_values = true)]
    pub rho: Option<Written>,
    /// LTR recovery gain q, 0 to 1e8 [default 1000].
    #[arg(long = "ltr-q", allow_hyphen_values = true)]
    pub ltr_q: Option<Written>,
}

/// The flag of a core parameter name (`ρ`, `rho`, `q_ltr`, `k22`, … or already a flag).
pub fn flag_of(name: &str) -> Option<&'static str> {
    Some(match name.trim_start_matches('-') {
        "k22" => "--k22",
        "kcf" => "--kcf",
        "k11" => "--k11",
        "p" => "--p",
        "ρ" | "rho" => "--rho",
        "q_ltr" | "ltr_q" | "ltr-q" | "q" => "--ltr-q",
        _ => return None,
    })
}

impl DesignFlags {
    /// Loads the model and applies the flags to the paper's defaults.
    pub fn load(&self) -> anyhow::Result<(Model, DesignInputs)> {
        let inputs = self.inputs()?;
        let model = match &self.model {
            Some(p) => crate::interchange::load_model(p)?,
            None => Model::elastic_transport(),
        };
        Ok((model, inputs))
    }

    /// The flags given, as the user wrote them (`--model m.toml --k22 = 0.1`), or "the
    /// paper's model and gains" when none.
    pub fn given(&self) -> String {
        let mut parts = Vec::new();
        if let Some(m) = &self.model {
            parts.push(format!("--model {}", m.display()));
        }
        for (flag, v) in self.values() {
            if let Some(w) = v {
                parts.push(format!("{flag} = {w}"));
            }
        }
        if parts.is_empty() {
            "the paper's model and parameters".into()
        } else {
            terminal_safe(&parts.join(", ")).into_owned()
        }
    }

    fn values(&self) -> [(&'static str, Option<&Written>); 6] {
        [
            ("--k22", self.k22.as_ref()),
            ("--kcf", self.kcf.as_ref()),
            ("--k11", self.k11.as_ref()),
            ("--p", self.p.as_ref()),
            ("--rho", self.rho.as_ref()),
            ("--ltr-q", self.ltr_q.as_ref()),
        ]
    }

    /// A core error of the design computed from these flags, in the user's words: an invalid
    /// parameter is named by its flag; any other failure says which flags (and model file)
    /// it was computed for.
    pub fn explain(&self, e: CoreError) -> anyhow::Error {
        if let CoreError::InvalidParameter {
            name,
            value,
            reason,
        } = &e
        {
            if let Some(flag) = flag_of(name) {
                return anyhow::anyhow!("{flag} = {value}: {reason}");
            }
        }
        anyhow::Error::new(e).context(format!("design for {}", self.given()))
    }

    /// The design inputs (validated against the documented ranges).
    pub fn inputs(&self) -> anyhow::Result<DesignInputs> {
        let mut inputs = DesignInputs::default();
        for (name, v) in &self.values()[..4] {
            if let Some(w) = v {
                if !(w.value.is_finite() && w.value.abs() <= MAX_GAIN_ABS) {
                    bail!(
                        "{name} = {w} is out of range: give a finite gain with |{}| ≤ {MAX_GAIN_ABS:e} \
                         (larger gains make the closed loop numerically meaningless)",
                        &name[2..]
                    );
                }
                if w.value != 0.0 && w.value.abs() < MIN_ENTRY_ABS {
                    bail!(
                        "{name} = {w} is out of range: a non-zero gain needs |{}| ≥ \
                         {MIN_ENTRY_ABS:e} (write 0)",
                        &name[2..]
                    );
                }
            }
        }
        let c = inputs.classical;
        let or = |w: &Option<Written>, d: f64| w.as_ref().map_or(d, |w| w.value);
        inputs.classical = ClassicalGains {
            k22: or(&self.k22, c.k22),
            kcf: or(&self.kcf, c.kcf),
            k11: or(&self.k11, c.k11),
            p: or(&self.p, c.p),
        };
        if let Some(w) = &self.rho {
            let (lo, hi) = RHO_RANGE;
            if !(w.value.is_finite() && (lo..=hi).contains(&w.value)) {
                bail!(
                    "--rho = {w} is out of range: the control weight ρ must lie in [{lo:e}, {hi:e}]"
                );
            }
            inputs.mf.rho = w.value;
        }
        if let Some(w) = &self.ltr_q {
            let (lo, hi) = LTR_Q_RANGE;
            if !(w.value.is_finite() && (lo..=hi).contains(&w.value)) {
                bail!(
                    "--ltr-q = {w} is out of range: the recovery gain q must lie in [{lo}, {hi:e}]"
                );
            }
            inputs.mf.ltr_q = w.value;
        }
        Ok(inputs)
    }
}

/// A requirement's target as typed: a number, or `off`.
#[derive(Clone, Debug, PartialEq)]
pub enum Target {
    /// The requirement is checked against this value.
    On(Written),
    /// The requirement is not checked.
    Off,
}

impl std::str::FromStr for Target {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        if matches!(s.trim().to_ascii_lowercase().as_str(), "off" | "none") {
            return Ok(Target::Off);
        }
        s.parse::<Written>()
            .map(Target::On)
            .map_err(|e| format!("{e} (give a number, or `off`)"))
    }
}

/// The requirement flags of `report`, `snapshot` and `gui` (defaults: [`Requirements::default`];
/// `off` drops one).
#[derive(Args, Clone, Debug, Default)]
pub struct RequirementFlags {
    /// Requirement: minimum damping ratio ζ of every closed-loop pole, 0 to 1, or `off`
    /// [default 0.1].
    #[arg(long = "zeta-min", allow_hyphen_values = true)]
    pub zeta_min: Option<Target>,
    /// Requirement: minimum natural frequency ωn (rad/s), or `off` [default 1].
    #[arg(long = "wn-min", allow_hyphen_values = true)]
    pub wn_min: Option<Target>,
    /// Requirement: maximum natural frequency ωn (rad/s), or `off` [default 10].
    #[arg(long = "wn-max", allow_hyphen_values = true)]
    pub wn_max: Option<Target>,
    /// Requirement: 2 % settling time T_s (s): every pole has Re s ≤ −4/T_s, or `off`
    /// [default 8].
    #[arg(long = "settling", allow_hyphen_values = true)]
    pub settling: Option<Target>,
    /// Requirement: minimum allowable delay τ_max (s), or `off` [default 0.1].
    #[arg(long = "tau-min", allow_hyphen_values = true)]
    pub tau_min: Option<Target>,
}

/// The flag of a requirement.
pub fn requirement_flag(f: RequirementField) -> &'static str {
    match f {
        RequirementField::ZetaMin => "--zeta-min",
        RequirementField::WnMin => "--wn-min",
        RequirementField::WnMax => "--wn-max",
        RequirementField::Settling => "--settling",
        RequirementField::TauMin => "--tau-min",
    }
}

impl RequirementFlags {
    fn values(&self) -> [(RequirementField, Option<&Target>); 5] {
        [
            (RequirementField::ZetaMin, self.zeta_min.as_ref()),
            (RequirementField::WnMin, self.wn_min.as_ref()),
            (RequirementField::WnMax, self.wn_max.as_ref()),
            (RequirementField::Settling, self.settling.as_ref()),
            (RequirementField::TauMin, self.tau_min.as_ref()),
        ]
    }

    /// Whether no requirement flag was given.
    pub fn is_empty(&self) -> bool {
        self.values().iter().all(|(_, t)| t.is_none())
    }

    /// The requirements: the defaults with the flags applied, validated; an error names
    /// the flag and the value as typed.
    pub fn requirements(&self) -> anyhow::Result<Requirements> {
        let mut req = Requirements::default();
        for (f, t) in self.values() {
            match t {
                Some(Target::On(w)) => *req.get_mut(f) = Some(w.value),
                Some(Target::Off) => *req.get_mut(f) = None,
                None => {}
            }
        }
        req.validate().map_err(|e| {
            let typed = |f: RequirementField| match self.values().into_iter().find(|(g, _)| *g == f)
            {
                Some((_, Some(Target::On(w)))) => w.to_string(),
                _ => req.get(f).map_or_else(String::new, |v| v.to_string()),
            };
            match &e {
                RequirementError::EmptyBand { .. } => anyhow::anyhow!(
                    "{} = {}, {} = {}: {e}",
                    requirement_flag(RequirementField::WnMin),
                    typed(RequirementField::WnMin),
                    requirement_flag(RequirementField::WnMax),
                    typed(RequirementField::WnMax)
                ),
                _ => anyhow::anyhow!(
                    "{} = {}: {e}",
                    requirement_flag(e.field()),
                    typed(e.field())
                ),
            }
        })?;
        Ok(req)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_name_the_flag_and_value() {
        let f = DesignFlags {
            k22: Some("1e308".parse().unwrap()),
            ..Default::default()
        };
        let e = f.inputs().unwrap_err().to_string();
        assert!(e.starts_with("--k22 = 1e308 is out of range"), "{e}");
        let f = DesignFlags {
            rho: Some(0.0.into()),
            ..Default::default()
        };
        assert!(f.inputs().unwrap_err().to_string().contains("--rho = 0"));
        let f = DesignFlags {
            ltr_q: Some(1e300.into()),
            ..Default::default()
        };
        assert!(f.inputs().unwrap_err().to_string().contains("--ltr-q"));
    }

    #[test]
    fn requirement_flags_name_the_flag_and_switch_off() {
        let f = RequirementFlags {
            zeta_min: Some("nan".parse().unwrap()),
            ..Default::default()
        };
        let e = f.requirements().unwrap_err().to_string();
        assert!(
            e.starts_with("--zeta-min = nan: minimum damping ratio"),
            "{e}"
        );
        let f = RequirementFlags {
            wn_min: Some("20".parse().unwrap()),
            ..Default::default()
        };
        let e = f.requirements().unwrap_err().to_string();
        assert!(e.contains("--wn-min = 20, --wn-max = 10"), "{e}");
        let f = RequirementFlags {
            settling: Some("off".parse().unwrap()),
            tau_min: Some("0.3".parse().unwrap()),
            ..Default::default()
        };
        let r = f.requirements().unwrap();
        assert_eq!(r.settling_s, None);
        assert_eq!(r.tau_min_s, Some(0.3));
        assert_eq!(r.zeta_min, Requirements::default().zeta_min);
        assert!("x".parse::<Target>().unwrap_err().contains("`off`"));
    }

    #[test]
    fn core_names_map_to_flags() {
        let f = DesignFlags::default();
        let e = f.explain(CoreError::InvalidParameter {
            name: "ρ".into(),
            value: "0".into(),
            reason: "must be positive".into(),
        });
        assert_eq!(e.to_string(), "--rho = 0: must be positive");
        let e = f.explain(crate::core::error::numerical("x", "y"));
        assert!(format!("{e:#}").contains("the paper's model"), "{e:#}");
    }
}
