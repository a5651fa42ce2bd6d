//! The CSV of a computed map: a header naming the two axes, then one row per grid point (y
//! outer), every number in `{:.9e}`; `inf`, empty (unbounded, unstable) and `n/a` (not
//! computed) as documented on [`DesignMap::to_csv`].

use super::DesignMap;

impl DesignMap {
    /// The CSV header.
    pub fn csv_header(&self) -> String {
        format!(
            "{},{},tau_max_s,sigma_min,sigma_min_freq_rad_s,stable,zeta_sp,wn_sp,zeta_f1,wn_f1,\
             delay_margin_s,delay_margin_freq_rad_s",
            self.spec.x.gain.name(),
            self.spec.y.gain.name()
        )
    }

    /// The whole map as CSV (header + one row per point, y outer). `tau_max_s` and
    /// `delay_margin_s` are empty when unbounded or unstable; `delay_margin_s` is `n/a` when
    /// the map did not compute it.
    pub fn to_csv(&self) -> String {
        let f = |v: f64| {
            if v.is_nan() {
                String::new()
            } else {
                format!("{v:.9e}")
            }
        };
        let mut out = self.csv_header();
        out.push('\n');
        for (iy, &y) in self.y_values.iter().enumerate() {
            for (ix, &x) in self.x_values.iter().enumerate() {
                let p = &self.points[iy * self.x_values.len() + ix];
                out.push_str(&format!(
                    "{x:.9e},{y:.9e},{},{},{},{},{},{},{},{},{},{}\n",
                    p.tau_max_s.map(|t| format!("{t:.9e}")).unwrap_or_default(),
                    if p.sigma_min.is_finite() {
                        format!("{:.9e}", p.sigma_min)
                    } else {
                        "inf".into()
                    },
                    f(p.sigma_min_freq_rad_s),
                    p.stable,
                    f(p.zeta_sp),
                    f(p.wn_sp),
                    f(p.zeta_f1),
                    f(p.wn_f1),
                    if self.has_delay_margin {
                        p.delay_margin_s
                            .map(|t| format!("{t:.9e}"))
                            .unwrap_or_default()
                    } else {
                        "n/a".into()
                    },
                    if self.has_delay_margin {
                        f(p.delay_margin_freq_rad_s)
                    } else {
                        "n/a".into()
                    },
                ));
            }
        }
        out
    }
}
