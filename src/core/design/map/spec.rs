//! The map request ([`MapSpec`]): which design, the two swept gains ([`MapGain`]) on their
//! axes ([`MapAxis`], `NAME:FROM:TO:COUNT`, linear or logarithmic for ρ and q_ltr), the fixed
//! gains, and the frequency set of a map ([`MapSpec::omega_for`], derived from the model's
//! poles and zeros as the `report` sweep derives its own: the range of
//! [`crate::core::lti::robustness::search_range`] with the clusters of
//! [`crate::core::lti::freq::adaptive_grid`] at lightly damped roots).

use super::{invalid, MapError, DEFAULT_N_FREQ};
use crate::core::design::classical::ClassicalGains;
use crate::core::design::inputs::DesignInputs;
use crate::core::design::model_following::MfParams;
use crate::core::lti::freq::{adaptive_grid, log_grid};
use crate::core::lti::linalg::C64;
use crate::core::lti::robustness::search_range;

/// A gain that can be swept.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum MapGain {
    /// q′ → δC gain k22 (classical).
    K22,
    /// Elevator-to-canard crossfeed kcf (classical).
    Kcf,
    /// q → δE gain k11 (classical).
    K11,
    /// LQR control weight ρ (model following, log spaced).
    Rho,
    /// LTR recovery gain q (model following, log spaced).
    LtrQ,
}

impl MapGain {
    /// All gains.
    pub const ALL: [MapGain; 5] = [
        MapGain::K22,
        MapGain::Kcf,
        MapGain::K11,
        MapGain::Rho,
        MapGain::LtrQ,
    ];

    /// The name used on the command line and as the CSV column (`k22`, …, `ltr_q`).
    pub fn name(self) -> &'static str {
        match self {
            MapGain::K22 => "k22",
            MapGain::Kcf => "kcf",
            MapGain::K11 => "k11",
            MapGain::Rho => "rho",
            MapGain::LtrQ => "ltr_q",
        }
    }

    /// Unit for axis labels.
    pub fn unit(self) -> &'static str {
        match self {
            MapGain::K22 | MapGain::K11 => "rad/(rad/s)",
            MapGain::Kcf => "rad/rad",
            MapGain::Rho | MapGain::LtrQ => "–",
        }
    }

    /// Whether the axis is log spaced (ρ and q_ltr).
    pub fn is_log(self) -> bool {
        matches!(self, MapGain::Rho | MapGain::LtrQ)
    }

    /// Whether the gain belongs to the classical design.
    pub fn is_classical(self) -> bool {
        matches!(self, MapGain::K22 | MapGain::Kcf | MapGain::K11)
    }

    /// Parses a name (`k22`, `kcf`, `k11`, `rho`, `ltr_q` / `ltr-q` / `q`).
    pub fn parse(s: &str) -> Option<MapGain> {
        match s.trim().to_ascii_lowercase().as_str() {
            "k22" => Some(MapGain::K22),
            "kcf" => Some(MapGain::Kcf),
            "k11" => Some(MapGain::K11),
            "rho" | "ρ" => Some(MapGain::Rho),
            "ltr_q" | "ltr-q" | "q" | "q_ltr" => Some(MapGain::LtrQ),
            _ => None,
        }
    }
}

/// One axis of the map: `count` values from `from` to `to`, both ends included (linear, or
/// logarithmic for ρ and q_ltr).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MapAxis {
    /// The swept gain.
    pub gain: MapGain,
    /// First value.
    pub from: f64,
    /// Last value.
    pub to: f64,
    /// Number of values (≥ 2, or 1 when `from == to`).
    pub count: usize,
}

impl MapAxis {
    /// Parses `NAME:FROM:TO:COUNT` (e.g. `k22:0:0.2:256`).
    pub fn parse(spec: &str) -> Result<MapAxis, MapError> {
        let parts: Vec<&str> = spec.split(':').collect();
        if parts.len() != 4 {
            return Err(invalid(
                spec,
                "an axis is NAME:FROM:TO:COUNT, e.g. k22:0:0.2:256",
            ));
        }
        let gain = MapGain::parse(parts[0]).ok_or_else(|| {
            invalid(
                spec,
                format!(
                    "unknown gain `{}` (one of k22, kcf, k11, rho, ltr_q)",
                    parts[0]
                ),
            )
        })?;
        let num = |s: &str, what: &str| -> Result<f64, MapError> {
            s.trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| invalid(spec, format!("{what} `{s}` is not a finite number")))
        };
        let from = num(parts[1], "FROM")?;
        let to = num(parts[2], "TO")?;
        let count: usize = parts[3]
            .trim()
            .parse()
            .map_err(|_| invalid(spec, format!("COUNT `{}` is not a whole number", parts[3])))?;
        let axis = MapAxis {
            gain,
            from,
            to,
            count,
        };
        axis.validate()?;
        Ok(axis)
    }

    /// Checks the axis.
    pub fn validate(&self) -> Result<(), MapError> {
        let what = self.gain.name();
        if !(self.from.is_finite() && self.to.is_finite()) {
            return Err(invalid(what, "the axis ends must be finite"));
        }
        if self.count == 0 || self.count > 4096 {
            return Err(invalid(what, "COUNT must be between 1 and 4096"));
        }
        if self.count == 1 && self.from != self.to {
            return Err(invalid(what, "COUNT 1 needs FROM == TO"));
        }
        if self.count > 1 && self.from == self.to {
            return Err(invalid(what, "FROM and TO must differ"));
        }
        if self.gain.is_log() && !(self.from > 0.0 && self.to > 0.0) {
            return Err(invalid(
                what,
                "ρ and q_ltr are log spaced: both ends must be positive",
            ));
        }
        Ok(())
    }

    /// The axis values.
    pub fn values(&self) -> Vec<f64> {
        if self.count <= 1 {
            return vec![self.from];
        }
        let n = (self.count - 1) as f64;
        (0..self.count)
            .map(|k| {
                let t = k as f64 / n;
                if self.gain.is_log() {
                    let (a, b) = (self.from.ln(), self.to.ln());
                    (a + (b - a) * t).exp()
                } else {
                    self.from + (self.to - self.from) * t
                }
            })
            .collect()
    }
}

/// Which design a map sweeps.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MapDesign {
    /// The classical design (two of k22, kcf, k11).
    Classical,
    /// The model-following design with LTR (ρ × q_ltr).
    ModelFollowing,
}

/// A complete map request.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MapSpec {
    /// The design.
    pub design: MapDesign,
    /// Horizontal axis.
    pub x: MapAxis,
    /// Vertical axis.
    pub y: MapAxis,
    /// The fixed gains (classical: the one not swept and p; model following: everything but
    /// ρ and q_ltr).
    pub fixed_classical: ClassicalGains,
    /// Fixed model-following parameters.
    pub fixed_mf: MfParams,
    /// Number of log-spaced frequencies.
    pub n_freq: usize,
    /// Frequency range (rad/s).
    pub omega_range_rad_s: (f64, f64),
    /// Compute the exact common-delay margin per point (default true). The CPU paths and the
    /// classical GPU path (in its f64 touch-up) honour it; the model-following GPU path never
    /// computes it. Off, the map costs about half as much CPU time per point.
    pub delay_margin: bool,
}

impl MapSpec {
    /// A spec with the paper's fixed gains and the default frequency grid.
    pub fn new(design: MapDesign, x: MapAxis, y: MapAxis) -> MapSpec {
        MapSpec {
            design,
            x,
            y,
            fixed_classical: ClassicalGains::PAPER,
            fixed_mf: Default::default(),
            n_freq: DEFAULT_N_FREQ,
            omega_range_rad_s: (0.01, 100.0),
            delay_margin: true,
        }
    }

    /// Checks the axes against the design and the frequency grid.
    pub fn validate(&self) -> Result<(), MapError> {
        self.x.validate()?;
        self.y.validate()?;
        if self.x.gain == self.y.gain {
            return Err(invalid(
                "axes",
                format!("the x and y axes both sweep {}", self.x.gain.name()),
            ));
        }
        // The fixed design inputs: the one check of the core.
        DesignInputs {
            classical: self.fixed_classical,
            mf: self.fixed_mf,
            ..Default::default()
        }
        .validate()
        .map_err(|e| {
            invalid(
                e.field.name(),
                format!("the fixed value {}: {}", e.value, e.reason),
            )
        })?;
        match self.design {
            MapDesign::Classical => {
                for a in [&self.x, &self.y] {
                    if !a.gain.is_classical() {
                        return Err(invalid(
                            a.gain.name(),
                            "the classical map sweeps two of k22, kcf, k11",
                        ));
                    }
                }
            }
            MapDesign::ModelFollowing => {
                for a in [&self.x, &self.y] {
                    if a.gain.is_classical() {
                        return Err(invalid(
                            a.gain.name(),
                            "the model-following map sweeps rho × ltr_q",
                        ));
                    }
                }
            }
        }
        if !(2..=65536).contains(&self.n_freq) {
            return Err(invalid("frequencies", "between 2 and 65536 points"));
        }
        let (w0, w1) = self.omega_range_rad_s;
        if !(w0 > 0.0 && w1 > w0 && w1.is_finite()) {
            return Err(invalid(
                "frequency range",
                "need 0 < omega_min < omega_max < ∞",
            ));
        }
        Ok(())
    }

    /// Number of grid points.
    pub fn n_points(&self) -> usize {
        self.x.count * self.y.count
    }

    /// The classical gains at axis values `(x, y)`.
    pub fn classical_gains_at(&self, x: f64, y: f64) -> ClassicalGains {
        let mut g = self.fixed_classical;
        for (gain, v) in [(self.x.gain, x), (self.y.gain, y)] {
            match gain {
                MapGain::K22 => g.k22 = v,
                MapGain::Kcf => g.kcf = v,
                MapGain::K11 => g.k11 = v,
                MapGain::Rho | MapGain::LtrQ => {}
            }
        }
        g
    }

    /// The frequency set of a map whose loops have the poles and zeros `roots`: the spec's
    /// range widened by [`search_range`] (a decade beyond the slowest and fastest root), at
    /// the spec's density (`n_freq` points over its own range, per decade, at least
    /// [`crate::core::lti::robustness::MIN_POINTS_PER_DECADE`]), with 25 points across every
    /// lightly damped root ([`adaptive_grid`]); the same derivation as the `report` sweep.
    pub fn omega_for(&self, roots: &[C64]) -> Vec<f64> {
        let (w0, w1) = self.omega_range_rad_s;
        let per_decade = (self.n_freq as f64 / (w1 / w0).log10().max(1e-3))
            .max(crate::core::lti::robustness::MIN_POINTS_PER_DECADE);
        let (lo, hi) = search_range(self.omega_range_rad_s, roots);
        let n = ((hi / lo).log10() * per_decade).ceil().max(2.0) as usize + 1;
        adaptive_grid(lo, hi, n, roots)
    }

    /// The fixed logarithmic grid of `n_freq` points over `omega_range_rad_s` (the maps use
    /// [`MapSpec::omega_for`]).
    pub fn omega(&self) -> Vec<f64> {
        log_grid(
            self.omega_range_rad_s.0,
            self.omega_range_rad_s.1,
            self.n_freq,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axis_parsing() {
        let a = MapAxis::parse("k22:0:0.2:5").unwrap();
        assert_eq!(a.values(), vec![0.0, 0.05, 0.1, 0.15000000000000002, 0.2]);
        let r = MapAxis::parse("rho:0.001:10000:8").unwrap();
        let v = r.values();
        assert!((v[0] - 1e-3).abs() < 1e-15 && (v[7] - 1e4).abs() < 1e-9);
        for bad in [
            "k22:0:0.2",
            "x:0:1:3",
            "k22:a:1:3",
            "k22:0:1:0",
            "rho:0:1:3",
            "k22:1:1:3",
        ] {
            assert!(MapAxis::parse(bad).is_err(), "{bad}");
        }
    }
}
