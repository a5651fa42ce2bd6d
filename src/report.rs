//! `aeroservo report`: the paper's Tables 2–3 and robustness section, computed, as text (with
//! the paper's printed values beside) or as one JSON object.

use serde_json::{json, Value};

use std::sync::Arc;

use crate::core::design::analytic::SigmaApprox;
use crate::core::design::model::Model;
use crate::core::design::pipeline::{Design, DesignInputs, Pipeline, PipelineOptions};
use crate::core::design::plant::{mode_labels, ChannelTf, Mode};
use crate::core::design::requirements::{
    check_design, RequirementField, RequirementReport, Requirements, CHECKED_POLES,
};
use crate::core::error::CoreResult;
use crate::core::lti::linalg::C64;
use crate::core::lti::margins::LoopMargins;
use crate::core::lti::poly::{factors_string, fmt_num};
use crate::core::lti::robustness::Robustness;

pub use crate::core::design::pipeline::DesignChoice;

/// The report of one [`Design`] (text or JSON); `Deref`s to the design it formats.
#[derive(Clone, Debug)]
pub struct Report {
    /// The design.
    pub design: Arc<Design>,
    /// The requirements checked (`None`: no requirements section).
    pub requirements: Option<Requirements>,
}

impl std::ops::Deref for Report {
    type Target = Design;
    fn deref(&self) -> &Design {
        &self.design
    }
}

impl Report {
    /// The report of a design computed elsewhere (the app's pipeline, say).
    pub fn new(design: Arc<Design>) -> Self {
        Report {
            design,
            requirements: None,
        }
    }

    /// The report with a requirements section: `req` checked on each design
    /// ([`check_design`]).
    pub fn with_requirements(mut self, req: Requirements) -> Self {
        self.requirements = Some(req);
        self
    }

    /// Computes the requested designs (a fresh [`Pipeline`] with
    /// [`PipelineOptions::report`]) and reports them.
    pub fn compute(
        model: &Model,
        inputs: &DesignInputs,
        choice: DesignChoice,
    ) -> CoreResult<Report> {
        let design = Pipeline::new(PipelineOptions::report(choice)).update(model, inputs)?;
        Ok(Report::new(design))
    }

    /// The JSON object.
    pub fn to_json(&self) -> Value {
        let p = &self.plant;
        let mut root = json!({
            "model": {
                "name": self.model.name,
                "origin": self.model.origin,
                "names_note": self.model.names_note,
                "poles": cplx_list(&p.poles),
                "modes": modes_json(&p.modes),
                "transmission_zeros": {
                    "feedback": cplx_list(&p.zeros_feedback),
                    "followed": cplx_list(&p.zeros_followed),
                },
                "psi_g": {"gain": p.psi_g.gain, "zeros": cplx_list(&p.psi_g.zeros)},
                "transfer_functions": p.transfer_functions.iter().map(tf_json).collect::<Vec<_>>(),
            }
        });
        if let Some(c) = &self.classical {
            root["classical"] = json!({
                "gains": {"k22": c.gains.k22, "kcf": c.gains.kcf, "k11": c.gains.k11, "p": c.gains.p},
                "closed_loop_poles": cplx_list(&c.closed_loop_poles),
                "modes": modes_json(&c.modes),
                "closed_loop_transfer_functions": c.closed_loop_tfs.iter().map(tf_json).collect::<Vec<_>>(),
                "robustness": robust_json(&c.robustness, self.margins.classical.as_deref()),
                "analytic": analytic_json(&c.analytic),
            });
        }
        if let Some(m) = &self.model_following {
            let k: Vec<Vec<f64>> = (0..m.k.nrows())
                .map(|i| (0..m.k.ncols()).map(|j| m.k[(i, j)]).collect())
                .collect();
            root["model_following"] = json!({
                "rho": m.params.rho,
                "ltr_q": m.params.ltr_q,
                "q_weights": m.params.q_weights,
                "followed_model": {"wn": m.params.model.wn, "zeta": m.params.model.zeta},
                "state_feedback_gain": k,
                "state_feedback_poles": cplx_list(&m.state_feedback_poles),
                "modes": modes_json(&m.modes),
                "closed_loop_transfer_functions": m.closed_loop_tfs.iter().map(tf_json).collect::<Vec<_>>(),
                "robustness_state_feedback": robust_json(&m.robustness_state_feedback, self.margins.state_feedback.as_deref()),
                "robustness": robust_json(&m.robustness, self.margins.ltr.as_deref()),
                "observer_poles": cplx_list(&m.observer_poles),
                "compensator": {
                    "entries": m.compensator.entries.iter().map(|row| row.iter().map(|z| json!({
                        "gain": z.gain, "zeros": cplx_list(&z.zeros), "poles": cplx_list(&z.poles)
                    })).collect::<Vec<_>>()).collect::<Vec<_>>(),
                    "cancel_tolerance": m.params.cancel_tol,
                    "psi_k": {"gain": m.compensator.psi_k.gain, "zeros": cplx_list(&m.compensator.psi_k.zeros)},
                    "not_available": m.compensator.unavailable,
                },
                "analytic": analytic_json(&m.analytic),
            });
        }
        if let Some(req) = &self.requirements {
            root["requirements"] = requirements_json(req, &self.design);
        }
        if let Some((l, src)) = &self.literal {
            let t = |t: &crate::core::design::analytic::LiteralTerm| json!({"first": t.first, "second": t.second, "total": t.total, "exact": t.exact});
            root["literal"] = json!({
                "source": src,
                "eq37_omega_sq_f1": t(&l.omega_sq_f1),
                "eq37_two_zeta_omega_f1": t(&l.two_zeta_omega_f1),
                "eq38_omega_sq_zero": t(&l.omega_sq_zero),
                "eq38_two_zeta_omega_zero": t(&l.two_zeta_omega_zero),
            });
        }
        root
    }

    /// The text report.
    pub fn to_text(&self) -> String {
        let mut o = String::new();
        let m = &self.model;
        let p = &self.plant;
        let paper = |k: &str| {
            m.paper_value(k)
                .map(|v| format!("   [paper: {v}]"))
                .unwrap_or_default()
        };
        o += &format!("aeroservo report — {}\n", m.name);
        o += &format!("model: {}\n", m.origin);
        if let Some(note) = &m.names_note {
            o += &format!("note: {note}\n");
        }
        o += "\n";
        o += "== Open loop (Table 2) ==\n";
        o += &roots_text("d(s)", &p.poles, &paper("poles"));
        let own: Vec<Option<usize>> = (0..p.modes.len()).map(Some).collect();
        o += &modes_text(&p.modes, &own, &[paper("zeta_sp"), paper("zeta_f1")]);
        for tf in &p.transfer_functions {
            let key = format!("{}/{}", tf.output, tf.input);
            o += &format!(
                "{:>20} = {} / d(s){}\n",
                key,
                numerator_text(&tf.zpk, 5),
                paper(&key)
            );
        }
        let fb: Vec<&str> = m.feedback.iter().map(|&i| m.outputs[i].as_str()).collect();
        let fo: Vec<&str> = m.followed.iter().map(|&i| m.outputs[i].as_str()).collect();
        if p.psi_g.zeros.len() <= TABLE_ABOVE {
            o += &format!(
                "ψ_G [{}] from [{}] (Eq. 5) = {} {}{}\n",
                fb.join(", "),
                m.inputs.join(", "),
                fmt_num(p.psi_g.gain, 5),
                factors_string(&p.psi_g.zeros, 5),
                paper("psi_g")
            );
        } else {
            o += &format!(
                "ψ_G [{}] from [{}] (Eq. 5): gain {}, {} zeros, dominant first\n{}",
                fb.join(", "),
                m.inputs.join(", "),
                fmt_num(p.psi_g.gain, 5),
                p.psi_g.zeros.len(),
                roots_table(&p.psi_g.zeros)
            );
        }
        if p.zeros_followed.len() <= TABLE_ABOVE {
            o += &format!(
                "transmission zeros [{}] = {}{}\n\n",
                fo.join(", "),
                p.zeros_followed
                    .iter()
                    .map(|z| cfmt(*z))
                    .collect::<Vec<_>>()
                    .join(", "),
                paper("zeros_followed")
            );
        } else {
            o += &format!(
                "transmission zeros [{}]: {} zeros, dominant first\n{}\n",
                fo.join(", "),
                p.zeros_followed.len(),
                roots_table(&p.zeros_followed)
            );
        }
        if let Some(c) = &self.classical {
            let g = &c.gains;
            o += &format!(
                "== Classical design (Fig. 7): k22 = {}, kcf = {}, k11 = {}, p = {} ==\n",
                g.k22, g.kcf, g.k11, g.p
            );
            o += &roots_text(
                "closed loop d(s)",
                &c.closed_loop_poles,
                &paper("classical.poles"),
            );
            o += &modes_text(
                &c.modes,
                &mode_labels(&p.modes, &c.modes),
                &[paper("classical.zeta_sp"), paper("classical.zeta_f1")],
            );
            o += &tfs_text(&c.closed_loop_tfs, "classical", &paper);
            o += &robust_text(&c.robustness, &paper("classical.tau_max_s"));
            o += &margins_text(self.margins.classical.as_deref());
            o += &analytic_text(&c.analytic, "Eq. 33", &paper("classical.eq33"));
            o += "\n";
        }
        if let Some(mf) = &self.model_following {
            o += &format!(
                "== Model-following design: ρ = {}, Q = diag({}, {}), model ωn = {:.4} rad/s ζ = {:.4}, q_ltr = {} ==\n",
                mf.params.rho, mf.params.q_weights[0], mf.params.q_weights[1], mf.params.model.wn, mf.params.model.zeta, mf.params.ltr_q
            );
            o += "state-feedback gain K (u = −K·[x, δ]):\n";
            for i in 0..mf.k.nrows() {
                let row: Vec<String> = (0..mf.k.ncols())
                    .map(|j| format!("{:>12.5e}", mf.k[(i, j)]))
                    .collect();
                o += &format!("  [{}]\n", row.join(" "));
            }
            o += &roots_text(
                "state-feedback poles",
                &mf.state_feedback_poles,
                &paper("model_following.poles"),
            );
            o += &modes_text(
                &mf.modes,
                &mode_labels(&p.modes, &mf.modes),
                &[
                    paper("model_following.zeta_sp"),
                    paper("model_following.zeta_f1"),
                ],
            );
            o += &tfs_text(&mf.closed_loop_tfs, "model_following", &paper);
            o += "robustness, state-feedback loop Kx(sI−A)⁻¹B:\n";
            o += &robust_text(
                &mf.robustness_state_feedback,
                &paper("model_following.tau_max_s"),
            );
            o += &margins_text(self.margins.state_feedback.as_deref());
            if mf.observer_poles.len() <= TABLE_ABOVE {
                o += &format!(
                    "LTR: observer poles = {}\n",
                    mf.observer_poles
                        .iter()
                        .map(|z| cfmt(*z))
                        .collect::<Vec<_>>()
                        .join(", ")
                );
            } else {
                o += &roots_text("LTR: observer poles", &mf.observer_poles, "");
            }
            o += &format!(
                "compensator K(s) (cancellations at relative tolerance {:e}):\n",
                mf.params.cancel_tol
            );
            if let Some(why) = &mf.compensator.unavailable {
                o += &format!("  (some ZPK forms below not available: {why})\n");
            }
            for (i, row) in mf.compensator.entries.iter().enumerate() {
                for (j, z) in row.iter().enumerate() {
                    if z.gain.is_nan() {
                        o += &format!("  K{}{}(s): not available\n", i + 1, j + 1);
                        continue;
                    }
                    o += &format!(
                        "  K{}{}(s) = {} / {}   ({} pairs cancelled)\n",
                        i + 1,
                        j + 1,
                        numerator_text(z, 4),
                        if z.poles.len() <= TABLE_ABOVE {
                            factors_string(&z.poles, 4)
                        } else {
                            format!("d_K(s) ({} poles)", z.poles.len())
                        },
                        mf.compensator.cancelled[i][j]
                    );
                }
            }
            let psi_k = &mf.compensator.psi_k;
            if psi_k.gain.is_nan() {
                o += "ψ_K: not available\n";
            } else if psi_k.zeros.len() <= TABLE_ABOVE {
                o += &format!(
                    "ψ_K = {} {}{}\n",
                    fmt_num(psi_k.gain, 4),
                    factors_string(&psi_k.zeros, 4),
                    paper("model_following.psi_k")
                );
            } else {
                o += &format!(
                    "ψ_K: gain {}, {} zeros, dominant first\n{}",
                    fmt_num(psi_k.gain, 4),
                    psi_k.zeros.len(),
                    roots_table(&psi_k.zeros)
                );
            }
            o += "robustness with the LTR compensator K(s)G(s):\n";
            o += &robust_text(&mf.robustness, "");
            o += &margins_text(self.margins.ltr.as_deref());
            o += &analytic_text(&mf.analytic, "Eq. 42", &paper("model_following.eq42"));
            o += "\n";
        }
        if let Some((l, src)) = &self.literal {
            o += &format!("== Literal aeroelastic dipole (Eqs. 37–38), from {src} ==\n");
            let row = |name: &str, t: &crate::core::design::analytic::LiteralTerm, pk: &str| {
                format!(
                    "{name:<28} {:.4} + {:.4} = {:.4}   exact {:.4}{}\n",
                    t.first,
                    t.second,
                    t.total,
                    t.exact,
                    m.paper_value(pk)
                        .map(|v| format!("   [paper: {v}]"))
                        .unwrap_or_default()
                )
            };
            o += &row("(ω²)_f1 (1/s²)", &l.omega_sq_f1, "eq37_omega_sq");
            o += &row(
                "(2ζω)_f1 (1/s)",
                &l.two_zeta_omega_f1,
                "eq37_two_zeta_omega",
            );
            o += &row("q′/δC zeros ω² (1/s²)", &l.omega_sq_zero, "eq38_omega_sq");
            o += &row(
                "q′/δC zeros 2ζω (1/s)",
                &l.two_zeta_omega_zero,
                "eq38_two_zeta_omega",
            );
        }
        if let Some(req) = &self.requirements {
            o += "\n";
            o += &requirements_text(req, &self.design);
        }
        o
    }
}

/// The `requirements` object: the targets (`null`: off), what each design's check reads,
/// and per design its verdict and checks.
fn requirements_json(req: &Requirements, design: &Design) -> Value {
    let mut targets = serde_json::Map::new();
    for f in RequirementField::ALL {
        targets.insert(f.key().into(), json!(req.get(f)));
    }
    let report = |r: &RequirementReport| {
        json!({
            "pass": r.pass(),
            "stable": r.stable,
            "unstable_pole": r.unstable_pole.as_ref().map(c2),
            "checks": r.items.iter().map(|c| json!({
                "name": c.field.key(),
                "target": c.target,
                "relation": c.field.relation(),
                "measured": c.measured,
                "note": c.note,
                "pass": c.pass,
                "worst_pole": c.worst_pole.as_ref().map(c2),
            })).collect::<Vec<_>>(),
        })
    };
    let checks = check_design(req, design);
    let mut o = json!({
        "targets": targets,
        "poles_checked": CHECKED_POLES.iter().map(|(k, v)| ((*k).to_string(), json!(v))).collect::<serde_json::Map<_, _>>(),
    });
    if let Some(c) = &checks.classical {
        o["classical"] = report(c);
    }
    if let Some(m) = &checks.model_following {
        o["model_following"] = report(m);
    }
    o
}

/// The requirements section of the text report: ✔/✘ per check and design.
fn requirements_text(req: &Requirements, design: &Design) -> String {
    let mut o = String::from("== Requirements ==\n");
    if req.is_empty() {
        o += "none set\n";
        return o;
    }
    let checks = check_design(req, design);
    let reports = [
        ("classical", &checks.classical),
        ("model_following", &checks.model_following),
    ];
    for ((key, r), (_, what)) in reports.iter().zip(CHECKED_POLES) {
        let Some(r) = r else { continue };
        o += &format!(
            "{}: {} ({what})\n",
            key.replace('_', "-"),
            if r.pass() { "PASS" } else { "FAIL" }
        );
        for line in r.lines() {
            o += &format!("  {line}\n");
        }
    }
    o
}

fn c2(z: &C64) -> Value {
    json!([z.re, z.im])
}

/// `[[re, im], …]`; lists longer than [`TABLE_ABOVE`] dominant first (smallest |Re| first,
/// then ωn, a conjugate pair adjacent with Im > 0 first).
fn cplx_list(v: &[C64]) -> Value {
    if v.len() <= TABLE_ABOVE {
        return Value::Array(v.iter().map(c2).collect());
    }
    let mut sorted = v.to_vec();
    sorted.sort_by(|a, b| {
        a.re.abs()
            .total_cmp(&b.re.abs())
            .then(a.norm().total_cmp(&b.norm()))
            .then(b.im.total_cmp(&a.im))
    });
    Value::Array(sorted.iter().map(c2).collect())
}

fn modes_json(m: &[Mode]) -> Value {
    Value::Array(
        m.iter()
            .map(|m| json!({"wn": m.wn, "zeta": m.zeta}))
            .collect(),
    )
}

fn tf_json(t: &ChannelTf) -> Value {
    if let Some(why) = &t.unavailable {
        return json!({"output": t.output, "input": t.input, "not_available": why});
    }
    json!({
        "output": t.output, "input": t.input, "gain": t.zpk.gain,
        "zeros": cplx_list(&t.zpk.zeros), "poles": cplx_list(&t.zpk.poles),
    })
}

fn robust_json(r: &Robustness, margins: Option<&Option<LoopMargins>>) -> Value {
    let mut v = json!({
        "sigma_min": r.sigma_min_min,
        "sigma_min_freq_rad_s": r.sigma_min_freq_rad_s,
        "tau_max_s": r.tau_max_s,
        "tau_max_freq_rad_s": r.tau_max_freq_rad_s,
        "nominal_stable": r.nominal_stable,
        "sigma_at_zero": r.sigma_at_zero,
        "certified": r.certified,
        "search_range_rad_s": [r.omega_rad_s.first(), r.omega_rad_s.last()],
    });
    if let (Some(Some(m)), Some(o)) = (margins, v.as_object_mut()) {
        for (k, x) in margins_json(m) {
            o.insert(k, x);
        }
    }
    v
}

/// The margins beyond the σ bound, as the keys added to a `robustness` object (non-finite
/// numbers, e.g. an unbounded margin, as null).
fn margins_json(m: &LoopMargins) -> serde_json::Map<String, Value> {
    let num = |x: Option<f64>| match x {
        Some(v) if v.is_finite() => json!(v),
        _ => Value::Null,
    };
    let ind = m.independent.as_ref();
    let lat: Vec<Value> = m
        .loop_at_a_time
        .iter()
        .map(|c| {
            json!({
                "channel": c.channel,
                "gain_margin_low_db": num(c.gain_margin_low_db),
                "gain_margin_low_freq_rad_s": num(c.gain_margin_low_freq_rad_s),
                "gain_margin_high_db": num(c.gain_margin_high_db),
                "gain_margin_high_freq_rad_s": num(c.gain_margin_high_freq_rad_s),
                "phase_margin_deg": num(c.phase_margin_deg),
                "phase_margin_freq_rad_s": num(c.phase_margin_freq_rad_s),
                "delay_margin_s": num(c.delay_margin_s),
                "delay_margin_freq_rad_s": num(c.delay_margin_freq_rad_s),
                "disk_margin": disk_json(&c.disk),
            })
        })
        .collect();
    let mut o = serde_json::Map::new();
    o.insert("delay_margin_s".into(), num(m.delay.tau_s));
    o.insert("delay_margin_freq_rad_s".into(), num(m.delay.freq_rad_s));
    o.insert(
        "independent_delay_margin_s".into(),
        num(ind.and_then(|i| i.tau_s)),
    );
    o.insert(
        "independent_delay_margin_freq_rad_s".into(),
        num(ind.and_then(|i| i.freq_rad_s)),
    );
    o.insert(
        "independent_delay_pair_s".into(),
        match ind.and_then(|i| i.tau_pair_s) {
            Some(p) => json!(p),
            None => Value::Null,
        },
    );
    o.insert("loop_at_a_time".into(), Value::Array(lat));
    o.insert("disk_margin".into(), disk_json(&m.disk));
    o
}

fn disk_json(d: &crate::core::lti::margins::DiskMargin) -> Value {
    let num = |x: f64| if x.is_finite() { json!(x) } else { Value::Null };
    json!({
        "alpha": num(d.alpha),
        "gain_margin_db": [d.gain_margin_db[0], d.gain_margin_db[1]],
        "phase_margin_deg": num(d.phase_margin_deg),
        // ω → ∞ (the feedthrough) and "no critical frequency" (α = ∞) as null.
        "freq_rad_s": num(d.freq_rad_s),
    })
}

/// The margins beyond the σ bound, printed after τ_max with what each one means.
fn margins_text(m: Option<&Option<LoopMargins>>) -> String {
    let Some(Some(m)) = m else {
        return String::new();
    };
    let opt = |x: Option<f64>, unit: &str, digits: usize| match x {
        Some(v) => format!("{v:.digits$} {unit}"),
        None => "unbounded".into(),
    };
    let at = |w: Option<f64>| {
        w.map(|w| format!(" at {}", freq_text(w)))
            .unwrap_or_default()
    };
    let mut o = String::new();
    o += &format!(
        "  exact delay margin = {}{}   (the smallest delay common to both inputs that destabilizes the loop; the σ bound above is sufficient only, max |λ(L)| = {:.3})\n",
        opt(m.delay.tau_s, "s", 5),
        at(m.delay.freq_rad_s),
        m.delay.max_abs_eigenvalue
    );
    if let Some(ind) = &m.independent {
        let pair = ind
            .tau_pair_s
            .map(|p| format!(" (τ1, τ2) = ({:.5}, {:.5}) s", p[0], p[1]))
            .unwrap_or_default();
        o += &format!(
            "  independent-delay margin = {}{}{}   (any delays τ1, τ2 at the two inputs both below it keep the loop stable)\n",
            opt(ind.tau_s, "s", 5),
            at(ind.freq_rad_s),
            pair
        );
    }
    o += "  loop at a time (one input perturbed, the other loop closed):\n";
    for c in &m.loop_at_a_time {
        let db = |x: Option<f64>, w: Option<f64>, none: &str| match x {
            Some(v) => format!("{v:+.2} dB{}", at(w)),
            None => none.into(),
        };
        o += &format!(
            "    input {}: GM {} / {}, PM {}, delay margin {}{}, disk α = {:.4}\n",
            c.channel + 1,
            db(
                c.gain_margin_low_db,
                c.gain_margin_low_freq_rad_s,
                "down to 0"
            ),
            db(
                c.gain_margin_high_db,
                c.gain_margin_high_freq_rad_s,
                "up to ∞"
            ),
            match c.phase_margin_deg {
                Some(p) => format!("{p:.2}°{}", at(c.phase_margin_freq_rad_s)),
                None => "none (|L| ≠ 1)".into(),
            },
            opt(c.delay_margin_s, "s", 5),
            at(c.delay_margin_freq_rad_s),
            c.disk.alpha
        );
    }
    let d = &m.disk;
    let g = |x: Option<f64>, none: &str| x.map(|v| format!("{v:+.2} dB")).unwrap_or(none.into());
    o += &format!(
        "  multiloop disk margin α = {:.4}{}: gains [{}, {}] and phases ±{:.2}° in both inputs at once keep the loop stable (Seiler–Packard–Gahinet, skew 0)\n",
        d.alpha,
        if d.freq_rad_s.is_nan() { String::new() } else { format!(" at {}", freq_text(d.freq_rad_s)) },
        g(d.gain_margin_db[0], "0"),
        g(d.gain_margin_db[1], "∞"),
        d.phase_margin_deg
    );
    o
}

/// Cancellation tolerance and folding frequency of the printed Eq. 33/42 forms.
pub const REDUCED_FORM: (f64, f64) = (1e-3, 1000.0);

fn analytic_json(a: &SigmaApprox) -> Value {
    if let Some(why) = &a.unavailable {
        return json!({ "available": false, "not_available": why });
    }
    let bound = crate::core::design::analytic::APPROX_ERROR_BOUND;
    let err = |e: f64| if e.is_finite() { json!(e) } else { Value::Null };
    if !a.closed_form {
        return json!({
            "closed_form": false,
            "max_rel_error": err(a.max_rel_error),
            "error_bound": bound,
            "warning": a.warning,
        });
    }
    let r = a.reduced(REDUCED_FORM.0, REDUCED_FORM.1);
    json!({
        "closed_form": true,
        "error_bound": bound,
        "warning": a.warning,
        "gain": a.form.gain,
        "zeros": cplx_list(&a.form.zeros),
        "poles": cplx_list(&a.form.poles),
        "max_rel_error": err(a.max_rel_error),
        "reduced": {"gain": r.gain, "zeros": cplx_list(&r.zeros), "poles": cplx_list(&r.poles),
                    "cancel_tolerance": REDUCED_FORM.0, "folded_beyond_rad_s": REDUCED_FORM.1},
    })
}

/// `a ± jb` style for one root.
pub fn cfmt(z: C64) -> String {
    if z.im == 0.0 {
        fmt_num(z.re, 5)
    } else {
        format!(
            "{}{}j{}",
            fmt_num(z.re, 5),
            if z.im < 0.0 { "−" } else { "+" },
            fmt_num(z.im.abs(), 5)
        )
    }
}

/// One line per mode, named by `labels` (the open-loop mode each continues, see
/// [`mode_labels`]): 0 short period, 1 aeroelastic f1, k ≥ 2 "mode k+1", none "other".
fn modes_text(m: &[Mode], labels: &[Option<usize>], paper: &[String]) -> String {
    let names = ["short period", "aeroelastic f1"];
    m.iter()
        .zip(labels)
        .map(|(md, l)| {
            let name = match l {
                Some(k) => names
                    .get(*k)
                    .map_or(format!("mode {}", k + 1), |s| s.to_string()),
                None => "other".to_string(),
            };
            format!(
                "  mode {:<16} ωn = {:.4} rad/s  ζ = {:.4}{}\n",
                name,
                md.wn,
                md.zeta,
                l.and_then(|k| paper.get(k)).cloned().unwrap_or_default()
            )
        })
        .collect()
}

fn tfs_text(t: &[ChannelTf], prefix: &str, paper: &dyn Fn(&str) -> String) -> String {
    t.iter()
        .map(|tf| {
            if let Some(why) = &tf.unavailable {
                return format!("{:>20}: not available: {why}\n", format!("{}/δ", tf.output));
            }
            format!(
                "{:>20} = {} / d(s){}\n",
                format!("{}/δ", tf.output),
                numerator_text(&tf.zpk, 5),
                paper(&format!("{prefix}.{}", tf.output))
            )
        })
        .collect()
}

fn robust_text(r: &Robustness, paper_tau: &str) -> String {
    let mut o = if r.sigma_min_min.is_infinite() {
        "  σ_min[I+(KG)⁻¹] unbounded (the loop gain is zero at every frequency)\n".to_string()
    } else {
        format!(
            "  σ_min[I+(KG)⁻¹] = {:.5} at {}\n",
            r.sigma_min_min,
            freq_text(r.sigma_min_freq_rad_s)
        )
    };
    if !r.nominal_stable {
        o += "  nominal closed loop UNSTABLE: the phase-loss test does not apply\n";
    } else {
        match (r.tau_max_s, r.tau_max_freq_rad_s) {
            (Some(t), Some(w)) => {
                o += &format!(
                    "  τ_max = {t:.5} s (binding at {}){paper_tau}\n",
                    freq_text(w)
                )
            }
            _ => o += "  τ_max unbounded (σ_min ≥ 2 at every frequency)\n",
        }
    }
    o
}

/// A binding frequency: "ω = 0 (DC)", "ω → ∞" or "x rad/s".
fn freq_text(w: f64) -> String {
    if w == 0.0 {
        "ω = 0 (DC)".into()
    } else if w.is_infinite() {
        "ω → ∞ (the feedthrough D)".into()
    } else {
        format!("{w:.4} rad/s")
    }
}

fn analytic_text(a: &SigmaApprox, label: &str, paper: &str) -> String {
    if let Some(why) = &a.unavailable {
        return format!("  {label}: not available: {why}\n");
    }
    if a.form.gain == 0.0 {
        return format!("  {label}: σ_min = ∞ (the loop gain is zero)\n");
    }
    let warn = a
        .warning
        .as_ref()
        .map(|w| format!("  WARNING ({label}): {w}\n"))
        .unwrap_or_default();
    if !a.closed_form {
        return format!("  {label}: not printed\n{warn}");
    }
    let r = a.reduced(REDUCED_FORM.0, REDUCED_FORM.1);
    if a.warning.is_some() {
        return format!(
            "  {label}: σ_min ≈ |φ_cl(jω)| / |D(jω)|, {} zeros / {} poles (not printed: it does not apply here){paper}\n{warn}",
            r.zeros.len(),
            r.poles.len()
        );
    }
    format!(
        "  {label}: σ_min ≈ |{}| / {}|{}|   (max rel. error {:.2} % over {}–{} rad/s){paper}\n",
        factors_string(&r.zeros, 4).replace("(s", "(jω"),
        fmt_num(r.gain, 4),
        factors_string(&r.poles, 4).replace("(s", "(jω"),
        100.0 * a.max_rel_error,
        fmt_num(a.omega_rad_s.first().copied().unwrap_or(0.0), 2),
        fmt_num(a.omega_rad_s.last().copied().unwrap_or(0.0), 2),
    )
}

/// Above this many roots a list is printed as a table (dominant first), not as factors.
pub const TABLE_ABOVE: usize = 12;

/// Roots of a real problem, one per conjugate pair (Im ≥ 0), dominant first: slowest decay
/// (smallest |Re s|) first, then by ωn.
pub fn dominant_first(roots: &[C64]) -> Vec<C64> {
    let mut r: Vec<C64> = roots.iter().copied().filter(|z| z.im >= 0.0).collect();
    r.sort_by(|a, b| {
        a.re.abs()
            .total_cmp(&b.re.abs())
            .then(a.norm().total_cmp(&b.norm()))
    });
    r
}

/// A sorted table of roots (`re, ±im, ωn, ζ`, dominant first), indented.
pub fn roots_table(roots: &[C64]) -> String {
    let mut o = format!(
        "    {:>4} {:>14} {:>14} {:>14} {:>9}\n",
        "#", "re (1/s)", "±im (rad/s)", "ωn (rad/s)", "ζ"
    );
    for (i, z) in dominant_first(roots).iter().enumerate() {
        let wn = z.norm();
        let zeta = if wn > 0.0 { -z.re / wn } else { f64::NAN };
        o += &format!(
            "    {:>4} {:>14} {:>14} {:>14} {:>9.4}\n",
            i + 1,
            fmt_num(z.re, 6),
            fmt_num(z.im, 6),
            fmt_num(wn, 6),
            zeta
        );
    }
    o
}

/// `label = factors` for short lists, else `label: N roots (M pairs), dominant first` and a
/// table.
fn roots_text(label: &str, roots: &[C64], paper: &str) -> String {
    if roots.len() <= TABLE_ABOVE {
        return format!("{label} = {}{paper}\n", factors_string(roots, 5));
    }
    format!(
        "{label}: {} roots, dominant first{paper}\n{}",
        roots.len(),
        roots_table(roots)
    )
}

/// A channel's numerator: `gain·Π(s − z)` for few zeros, else the gain, the zero count and
/// the dominant zeros.
fn numerator_text(z: &crate::core::lti::poly::Zpk, digits: usize) -> String {
    if z.zeros.len() <= TABLE_ABOVE {
        return z.numerator_string(digits);
    }
    let dom: Vec<String> = dominant_first(&z.zeros)
        .iter()
        .take(4)
        .map(|r| cfmt_pm(*r))
        .collect();
    format!(
        "{} × ({} zeros; dominant {}, …; all in --json)",
        fmt_num(z.gain, digits),
        z.zeros.len(),
        dom.join(", ")
    )
}

/// `a ± jb` for an upper-half-plane root (a conjugate pair), `a` for a real one.
fn cfmt_pm(z: C64) -> String {
    if z.im == 0.0 {
        fmt_num(z.re, 5)
    } else {
        format!("{}±j{}", fmt_num(z.re, 5), fmt_num(z.im.abs(), 5))
    }
}
