//! Model and design flags shared by `report`, `snapshot`, `gui` and `bench`.

use std::path::PathBuf;

use anyhow::bail;
use clap::Args;

use crate::core::design::classical::ClassicalGains;
use crate::core::design::model::Model;
use crate::core::design::pipeline::DesignInputs;

/// Model and design parameters (defaults: the paper's).
#[derive(Args, Clone, Debug, Default)]
pub struct DesignFlags {
    /// Model file (TOML; default: the paper's Table 1 model).
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// q′ → δC gain k22 (rad/rad/s) [paper: 0.05].
    #[arg(long, allow_hyphen_values = true)]
    pub k22: Option<f64>,
    /// Elevator-to-canard crossfeed kcf (rad/rad) [paper: −1.5].
    #[arg(long, allow_hyphen_values = true)]
    pub kcf: Option<f64>,
    /// q → δE gain k11 (rad/rad/s) [paper: −0.05].
    #[arg(long, allow_hyphen_values = true)]
    pub k11: Option<f64>,
    /// Prefilter gain p (rad/rad) [paper: 0.6].
    #[arg(long, allow_hyphen_values = true)]
    pub p: Option<f64>,
    /// LQR control weight ρ, R = ρI [paper: 70].
    #[arg(long, allow_hyphen_values = true)]
    pub rho: Option<f64>,
    /// LTR recovery gain q [default 1000].
    #[arg(long = "ltr-q", allow_hyphen_values = true)]
    pub ltr_q: Option<f64>,
}

impl DesignFlags {
    /// Loads the model and applies the flags to the paper's defaults.
    pub fn load(&self) -> anyhow::Result<(Model, DesignInputs)> {
        let model = match &self.model {
            Some(p) => Model::load(p)?,
            None => Model::elastic_transport(),
        };
        Ok((model, self.inputs()?))
    }

    /// The design inputs (validated).
    pub fn inputs(&self) -> anyhow::Result<DesignInputs> {
        let mut inputs = DesignInputs::default();
        for (name, v) in [
            ("--k22", self.k22),
            ("--kcf", self.kcf),
            ("--k11", self.k11),
            ("--p", self.p),
        ] {
            if let Some(v) = v {
                if !v.is_finite() {
                    bail!("invalid {name} {v}: must be a finite number");
                }
            }
        }
        let c = inputs.classical;
        inputs.classical = ClassicalGains {
            k22: self.k22.unwrap_or(c.k22),
            kcf: self.kcf.unwrap_or(c.kcf),
            k11: self.k11.unwrap_or(c.k11),
            p: self.p.unwrap_or(c.p),
        };
        if let Some(r) = self.rho {
            if !(r.is_finite() && r > 0.0) {
                bail!("invalid --rho {r}: the control weight ρ must be a positive finite number");
            }
            inputs.mf.rho = r;
        }
        if let Some(q) = self.ltr_q {
            if !(q.is_finite() && q >= 0.0) {
                bail!(
                    "invalid --ltr-q {q}: the recovery gain must be a non-negative finite number"
                );
            }
            inputs.mf.ltr_q = q;
        }
        Ok(inputs)
    }
}
