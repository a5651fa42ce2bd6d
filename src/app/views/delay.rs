//! The delayed loop simulated (the Steps tab's Delay page, issue #14): the response of the
//! first feedback output (the pitch rate q for the paper's aircraft) to a unit pilot step δ,
//! with a true delay at the plant input at τ = 0, the σ-bound τ_max, the exact delay margin
//! and 1.05× it ([`crate::core::design::delay`]), one panel per design. Each legend entry
//! says whether that loop is stable (from the margins) and, beyond the exact margin, how fast
//! it grows (the growth rate of the delay system); the y range fits the responses that do not
//! grow, so a diverging one runs off the plot.

use egui_plot::{Line, Plot};

use super::bode::hover_readout;
use super::legend::{legend_ui, Dash, Entry, Swatch};
use super::robustness::{exact_margin_text, margins_of};
use super::{csv_num, finite_points, PlotId, ViewKind};
use crate::app::format::{num, signal_name};
use crate::app::state::ViewStyle;
use crate::core::design::delay::{DelayCase, DelaySteps, DelayedStep};
use crate::core::design::pipeline::Studio;
use crate::core::lti::margins::LoopMargins;
use crate::core::lti::robustness::Robustness;

struct Panel<'a> {
    id: &'static str,
    /// The title, then shorter forms for a narrow panel.
    title: &'static [&'static str],
    steps: &'a DelaySteps,
    /// Its σ bound (the τ_min requirement is checked against it, as on Robustness).
    rob: &'a Robustness,
    margins: Option<&'a LoopMargins>,
    color: egui::Color32,
}

/// The output shown: the first feedback measurement (else the first output).
fn shown_output(s: &Studio) -> usize {
    s.model
        .feedback
        .first()
        .copied()
        .filter(|i| *i < s.model.outputs.len())
        .unwrap_or(0)
}

/// A response's colour and dash: grey without delay, the design's colour at the σ bound
/// (dashed at 4× it), the envelope's colour at the exact margin, red beyond it.
fn case_color(case: DelayCase, design: egui::Color32, style: &ViewStyle) -> (egui::Color32, Dash) {
    match case {
        DelayCase::None => (style.open_loop_color(), Dash::Solid),
        DelayCase::SigmaBound => (design, Dash::Solid),
        DelayCase::ExactMargin => (style.envelope_color(), Dash::Solid),
        DelayCase::BeyondMargin => (style.error_color(), Dash::Solid),
        DelayCase::BeyondBound => (design, Dash::Dashed),
    }
}

/// The legend label of one response: its delay and what the loop does (compact, so that an
/// entry fits half a 1024-point window in Presentation mode).
fn case_label(st: &DelayedStep) -> String {
    let rate = |g: f64| crate::app::format::num_digits(g, 3);
    let (case, what) = match st.case {
        DelayCase::None => return "no delay".to_string(),
        // Stable: the σ bound guarantees it.
        DelayCase::SigmaBound => ("σ bound", " · stable (guaranteed)".to_string()),
        DelayCase::ExactMargin => ("exact margin", " · marginal".to_string()),
        DelayCase::BeyondMargin => (
            "1.05 × margin",
            match st.growth_rate_per_s {
                Some(g) => format!(" · grows, +{}/s", rate(g)),
                None => " · unstable".to_string(),
            },
        ),
        // Stable: no delay destabilises the loop.
        DelayCase::BeyondBound => ("4 × σ bound", " · stable".to_string()),
    };
    format!("{case} {} s{what}", num(st.tau_s))
}

/// Draws one panel per design.
pub fn delay_ui(ui: &mut egui::Ui, s: &Studio, style: &ViewStyle) {
    let m = &s.design.margins;
    let panels = [
        Panel {
            id: "delay_classical",
            title: &["Classical design", "Classical"],
            steps: &s.classical_delay,
            rob: &s.classical.robustness,
            margins: margins_of(&m.classical),
            color: style.classical_color(),
        },
        Panel {
            id: "delay_mf",
            title: &["Model following with LTR", "Model following"],
            steps: &s.mf_delay,
            rob: &s.model_following.robustness,
            margins: margins_of(&m.ltr),
            color: style.mf_color(),
        },
    ];
    let out = shown_output(s);
    ui.label(
        egui::RichText::new(format!(
            "{} response to a unit pilot step with a pure delay at the plant input (simulated, \
             no Padé approximant)",
            signal_name(s.model.outputs.get(out).map_or("y", |n| n.as_str()))
        ))
        .strong(),
    );
    let focus = super::focused(style, ViewKind::Delay);
    super::panel_cells(
        ui,
        super::MIN_PANEL_WIDTH,
        &panels,
        focus,
        |ui, i, p, w, h| panel_ui(ui, s, p, i, out, w, h, style),
    );
}

#[allow(clippy::too_many_arguments)]
fn panel_ui(
    ui: &mut egui::Ui,
    s: &Studio,
    p: &Panel<'_>,
    index: usize,
    out: usize,
    w: f32,
    h: f32,
    style: &ViewStyle,
) {
    let top = ui.cursor().min.y;
    let id = PlotId::new(ViewKind::Delay, index);
    super::panel_title(ui, id, p.title, style);
    let bound = p
        .steps
        .sigma_bound_s
        .map_or("unbounded".to_string(), |t| format!("{} s", num(t)));
    ui.label(format!(
        "σ-bound τ_max = {bound}; {}",
        exact_margin_text(p.margins)
    ));
    super::requirements::tau_check_ui(ui, p.rob, style);
    let entries: Vec<Entry> = p
        .steps
        .steps
        .iter()
        .map(|st| {
            let (color, dash) = case_color(st.case, p.color, style);
            Entry::new(
                Swatch::Line {
                    color,
                    width: style.line_width,
                    dash,
                },
                case_label(st),
            )
        })
        .collect();
    legend_ui(ui, &entries);
    ui.add_space(0.4 * ui.text_style_height(&egui::TextStyle::Body));
    let curves: Vec<(String, Vec<[f64; 2]>, DelayCase)> = p
        .steps
        .steps
        .iter()
        .filter_map(|st| {
            let y = st.response.outputs.get(out)?;
            Some((
                case_label(st),
                finite_points(st.response.time_s.iter().copied().zip(y.iter().copied())),
                st.case,
            ))
        })
        .collect();
    // y range from the responses that do not grow (all but the one beyond the margin).
    let (mut lo, mut hi) = (0.0f64, 0.0f64);
    for ((_, pts, _), st) in curves.iter().zip(&p.steps.steps) {
        if st.case == DelayCase::BeyondMargin {
            continue;
        }
        for q in pts {
            lo = lo.min(q[1]);
            hi = hi.max(q[1]);
        }
    }
    let pad = 0.15 * (hi - lo).max(1e-12);
    let t_end = curves
        .iter()
        .filter_map(|c| c.1.last().map(|q| q[0]))
        .fold(0.0f64, f64::max);
    let (t0, t1) = super::time_bounds(t_end);
    let unit = s.model.output_unit(out).to_string();
    let hover: Vec<(String, Vec<[f64; 2]>)> =
        curves.iter().map(|c| (c.0.clone(), c.1.clone())).collect();
    let hover_unit = unit.clone();
    let used = ui.cursor().min.y - top;
    let shown = Plot::new(p.id)
        .width(w)
        .height((h - used).max(super::min_plot_height(ui)))
        .x_axis_label("t (s)")
        .y_axis_label(format!("{unit} per unit δ"))
        .default_x_bounds(t0, t1)
        .default_y_bounds(lo - pad, hi + pad)
        .x_grid_spacer(super::x_grid(ui))
        .y_grid_spacer(super::y_grid(ui, false))
        .x_axis_formatter(super::x_ticks)
        .y_axis_formatter(super::y_ticks)
        .allow_scroll(false)
        .label_formatter(move |pos| {
            hover_readout(&hover, pos, |x| format!("t = {} s", num(x)), &hover_unit)
        })
        .show(ui, |pu| {
            for (name, pts, case) in curves {
                let (color, dash) = case_color(case, p.color, style);
                pu.line(
                    Line::new(name, pts)
                        .color(color)
                        .width(style.line_width)
                        .style(dash.line_style()),
                );
            }
        });
    super::report_plot(ui.ctx(), id, p.id, shown.response.rect);
}

/// CSV: `design,case,tau_s,growth_rate_per_s,t_s` and one column per output.
pub fn delay_csv(s: &Studio) -> String {
    let mut o = String::from("design,case,tau_s,growth_rate_per_s,t_s");
    for out in &s.model.outputs {
        o += &format!(",{out}");
    }
    o.push('\n');
    for (design, d) in [
        ("classical", &s.classical_delay),
        ("model_following_ltr", &s.mf_delay),
    ] {
        for st in &d.steps {
            let case = st.case.key();
            let g = st.growth_rate_per_s.map_or(String::new(), csv_num);
            for (k, t) in st.response.time_s.iter().enumerate() {
                o += &format!("{design},{case},{},{g},{}", csv_num(st.tau_s), csv_num(*t));
                for y in &st.response.outputs {
                    o.push(',');
                    o += &csv_num(y.get(k).copied().unwrap_or(f64::NAN));
                }
                o.push('\n');
            }
        }
    }
    o
}
