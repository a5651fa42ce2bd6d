//! The views. Each module has a `*_ui` function drawing an already computed
//! [`Computed`](crate::app::worker::Computed) (no computation while drawing) and a `*_csv`
//! function with the data behind it.

pub mod bode;
pub mod design;
pub mod rlocus;
pub mod robustness;
pub mod steps;
pub mod tables;

use egui_plot::{GridInput, GridMark, Plot};

/// The views that can be exported and snapshotted.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ViewKind {
    /// Root loci.
    RootLoci,
    /// Bode plots.
    Bode,
    /// Robustness.
    Robustness,
    /// Tables.
    Tables,
    /// Step responses.
    Steps,
}

impl ViewKind {
    /// All views, in snapshot order.
    pub const ALL: [ViewKind; 5] = [
        ViewKind::RootLoci,
        ViewKind::Bode,
        ViewKind::Robustness,
        ViewKind::Tables,
        ViewKind::Steps,
    ];

    /// The file stem (`rlocus`, `bode`, `robustness`, `tables`, `steps`).
    pub fn name(self) -> &'static str {
        match self {
            ViewKind::RootLoci => "rlocus",
            ViewKind::Bode => "bode",
            ViewKind::Robustness => "robustness",
            ViewKind::Tables => "tables",
            ViewKind::Steps => "steps",
        }
    }

    /// Parses a file stem.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|v| v.name() == name)
    }
}

/// Draws a view.
pub fn view_ui(
    ui: &mut egui::Ui,
    kind: ViewKind,
    c: &crate::app::worker::Computed,
    tau_s: f64,
    style: &crate::app::state::ViewStyle,
) {
    match kind {
        ViewKind::RootLoci => rlocus::rlocus_ui(ui, &c.studio, style),
        ViewKind::Bode => bode::bode_ui(ui, &c.studio, style),
        ViewKind::Robustness => robustness::robustness_ui(ui, &c.studio, tau_s, style),
        ViewKind::Tables => tables::tables_ui(ui, c, tau_s, style),
        ViewKind::Steps => steps::steps_ui(ui, &c.studio, style),
    }
}

/// The CSV data behind a view.
pub fn view_csv(kind: ViewKind, c: &crate::app::worker::Computed, tau_s: f64) -> String {
    match kind {
        ViewKind::RootLoci => rlocus::rlocus_csv(&c.studio),
        ViewKind::Bode => bode::bode_csv(&c.studio),
        ViewKind::Robustness => robustness::robustness_csv(&c.studio, tau_s),
        ViewKind::Tables => tables::tables_csv(&c.studio),
        ViewKind::Steps => steps::steps_csv(&c.studio),
    }
}

/// A decade tick label: 0.01 … 1000 as plain numbers, beyond as 1e±k.
pub fn decade_label(k: i32) -> String {
    if (-3..=3).contains(&k) {
        let v = 10f64.powi(k);
        if k < 0 {
            format!("{v:.*}", k.unsigned_abs() as usize)
        } else {
            format!("{v:.0}")
        }
    } else {
        format!("1e{k}")
    }
}

/// Grid marks for an axis that plots log10(x): decades (labelled) and 2…9 (minor).
pub fn log10_grid(input: GridInput) -> Vec<GridMark> {
    let (lo, hi) = input.bounds;
    let mut marks = Vec::new();
    if !(lo.is_finite() && hi.is_finite()) || hi - lo > 40.0 {
        return marks;
    }
    let k0 = lo.floor() as i32 - 1;
    let k1 = hi.ceil() as i32 + 1;
    for k in k0..=k1 {
        marks.push(GridMark {
            value: k as f64,
            step_size: 1.0,
        });
        if hi - lo < 8.0 {
            for m in 2..10 {
                marks.push(GridMark {
                    value: k as f64 + (m as f64).log10(),
                    step_size: 0.1,
                });
            }
        }
    }
    marks.retain(|m| m.value >= lo && m.value <= hi);
    marks
}

/// A plot whose x axis is log10(ω) in rad/s, labelled 10^k.
pub fn log_omega_plot<'a>(id: &str, width: f32, height: f32) -> Plot<'a> {
    Plot::new(id)
        .width(width)
        .height(height)
        .x_grid_spacer(log10_grid)
        .x_axis_formatter(|mark, _range| {
            let r = mark.value.round();
            if (mark.value - r).abs() < 1e-9 {
                decade_label(r as i32)
            } else {
                String::new()
            }
        })
        .x_axis_label("ω (rad/s)")
}

/// Splits the available area into `cols × rows` cells (width, height of one cell).
pub fn cell_size(ui: &egui::Ui, cols: usize, rows: usize) -> (f32, f32) {
    let avail = ui.available_size();
    let sp = ui.spacing().item_spacing;
    let w = ((avail.x - sp.x * (cols as f32 - 1.0)) / cols as f32).max(80.0);
    let h = ((avail.y - sp.y * (rows as f32 - 1.0)) / rows as f32).max(60.0);
    (w, h)
}

/// Finite points of a series as plot points.
pub fn finite_points(xy: impl Iterator<Item = (f64, f64)>) -> Vec<[f64; 2]> {
    xy.filter(|(x, y)| x.is_finite() && y.is_finite())
        .map(|(x, y)| [x, y])
        .collect()
}

/// Formats a number for CSV.
pub fn csv_num(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.9e}")
    } else {
        String::new()
    }
}
