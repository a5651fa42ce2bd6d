//! The views. Each module has a `*_ui` function drawing an already computed
//! [`Computed`](crate::app::worker::Computed) (no computation while drawing) and a `*_csv`
//! function with the data behind it.

pub mod bode;
pub mod delay;
pub mod design;
pub mod legend;
pub mod margins;
pub mod requirements;
pub mod rlocus;
pub mod robustness;
pub mod steps;
pub mod table;
pub mod tables;

use egui_plot::{GridInput, GridMark, Plot};

/// The views that can be exported and snapshotted.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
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
    /// Margins beyond the σ bound: exact delay, loop-at-a-time and disk margins.
    Margins,
    /// Step responses with a true delay at the plant input (the Steps tab's Delay page).
    Delay,
    /// The design-space map ([`crate::app::map_view`]; drawn from `Computed::map`).
    Map,
}

impl ViewKind {
    /// All views, in snapshot order.
    pub const ALL: [ViewKind; 8] = [
        ViewKind::RootLoci,
        ViewKind::Bode,
        ViewKind::Robustness,
        ViewKind::Tables,
        ViewKind::Steps,
        ViewKind::Margins,
        ViewKind::Delay,
        ViewKind::Map,
    ];

    /// The file stem (`rlocus`, `bode`, `robustness`, `tables`, `steps`, `margins`, `delay`,
    /// `map`).
    pub fn name(self) -> &'static str {
        match self {
            ViewKind::RootLoci => "rlocus",
            ViewKind::Bode => "bode",
            ViewKind::Robustness => "robustness",
            ViewKind::Tables => "tables",
            ViewKind::Steps => "steps",
            ViewKind::Margins => "margins",
            ViewKind::Delay => "delay",
            ViewKind::Map => "map",
        }
    }

    /// Views laid out as tall as their content (scrolled in the window, exported whole)
    /// instead of fitted to it.
    pub fn is_tall(self) -> bool {
        matches!(self, ViewKind::Tables | ViewKind::Margins)
    }

    /// Whether the window shows this view in a vertical scroll area: all but the root loci
    /// (whose four plots always share the window) and the map. A view whose plots would be
    /// squeezed below [`min_plot_height`] (a narrow window in Presentation mode, where two
    /// panels stack) grows taller than the window instead.
    pub fn scrolls_in_window(self) -> bool {
        !matches!(self, ViewKind::RootLoci | ViewKind::Map)
    }

    /// Parses a file stem.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|v| v.name() == name)
    }
}

/// One plot of a view: what "Maximise" shows alone and "Export this plot" writes. `index`
/// numbers the view's plots in drawing order (root loci: k22, kcf, k11, ρ; Bode: the
/// magnitudes, then the phases; Steps: one per output; Robustness and Delay: classical,
/// model following; Margins: disk margin, delay plane; Map: the map).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct PlotId {
    /// The view the plot belongs to.
    pub view: ViewKind,
    /// The plot's number within its view.
    pub index: usize,
}

impl PlotId {
    /// Plot `index` of `view`.
    pub const fn new(view: ViewKind, index: usize) -> Self {
        PlotId { view, index }
    }
}

/// A plot as drawn: its id, a file-name stem (`rlocus_k22`, `bode_mag_alpha`, …) and the
/// screen rectangle of its frame (the data area, without the axes' labels).
#[derive(Clone, Debug, PartialEq)]
pub struct DrawnPlot {
    /// Which plot.
    pub id: PlotId,
    /// File-name stem of its single-plot export.
    pub name: String,
    /// The frame (points).
    pub frame: egui::Rect,
}

fn drawn_plots_id() -> egui::Id {
    egui::Id::unique("aeroservo-drawn-plots")
}

fn focus_request_id() -> egui::Id {
    egui::Id::unique("aeroservo-focus-request")
}

/// How many plots view `kind` of `c` draws (what [`PlotId::index`] numbers): 4 root loci, a
/// magnitude and a phase per output, one step response per output, 2 for Robustness, Delay
/// and Margins, 1 map, none in Tables.
pub fn plot_count(kind: ViewKind, c: &crate::app::worker::Computed) -> usize {
    let outputs = c.studio.model.outputs.len();
    match kind {
        ViewKind::RootLoci => 4,
        ViewKind::Bode => 2 * outputs,
        ViewKind::Steps => outputs,
        ViewKind::Robustness | ViewKind::Delay | ViewKind::Margins => 2,
        ViewKind::Map => 1,
        ViewKind::Tables => 0,
    }
}

/// Records that `id` was drawn with its frame at `frame` in the current pass (the views call
/// it for each plot; [`drawn_plots`] reads the list).
pub fn report_plot(ctx: &egui::Context, id: PlotId, name: &str, frame: egui::Rect) {
    this_pass(ctx, drawn_plots_id(), |list: &mut Vec<DrawnPlot>| {
        list.retain(|p| p.id != id);
        list.push(DrawnPlot {
            id,
            name: name.to_string(),
            frame,
        });
    });
}

/// Edits the list kept under `id` for the current pass (the first edit of a pass starts it
/// empty): the registries of [`report_plot`] and [`report_viewport`].
fn this_pass<T: Clone + Send + Sync + 'static>(
    ctx: &egui::Context,
    id: egui::Id,
    edit: impl FnOnce(&mut Vec<T>),
) {
    let pass = ctx.cumulative_pass_nr();
    ctx.data_mut(|d| {
        let slot = d.get_temp_mut_or_default::<(u64, Vec<T>)>(id);
        if slot.0 != pass {
            *slot = (pass, Vec::new());
        }
        edit(&mut slot.1);
    });
}

/// The list kept under `id` by the latest pass that edited it ([`this_pass`]).
fn latest_pass<T: Clone + Send + Sync + 'static>(ctx: &egui::Context, id: egui::Id) -> Vec<T> {
    ctx.data(|d| d.get_temp::<(u64, Vec<T>)>(id))
        .map(|(_, v)| v)
        .unwrap_or_default()
}

fn viewports_id() -> egui::Id {
    egui::Id::unique("aeroservo-scroll-viewports")
}

/// Records that a vertical scroll area with viewport `rect` was drawn in the current pass
/// (the window's design panel and its tall views): what lies past its top or bottom edge
/// scrolls into view rather than being cut off. [`scroll_viewports`] reads the list.
pub fn report_viewport(ctx: &egui::Context, rect: egui::Rect) {
    this_pass(ctx, viewports_id(), |list| list.push(rect));
}

/// The viewports of the vertical scroll areas of the latest pass that drew any
/// ([`report_viewport`]).
pub fn scroll_viewports(ctx: &egui::Context) -> Vec<egui::Rect> {
    latest_pass(ctx, viewports_id())
}

/// Starts the list of the plots drawn in this pass (the window calls it before it draws a
/// view): a view that draws none (Tables) leaves it empty instead of listing the last tab's.
pub fn begin_plots(ctx: &egui::Context) {
    this_pass(ctx, drawn_plots_id(), Vec::<DrawnPlot>::clear);
}

/// The plots of the latest pass that drew any ([`report_plot`]), in drawing order.
pub fn drawn_plots(ctx: &egui::Context) -> Vec<DrawnPlot> {
    latest_pass(ctx, drawn_plots_id())
}

/// Takes the Maximise/Restore request of the last click, if any: `Some(Some(id))` to show
/// `id` alone, `Some(None)` to restore every plot.
pub fn take_focus_request(ctx: &egui::Context) -> Option<Option<PlotId>> {
    ctx.data_mut(|d| d.remove_temp::<Option<PlotId>>(focus_request_id()))
}

/// The Maximise button of plot `id` (Restore when it is the maximised one); only where
/// `style.controls` (the window, not the exports). A click is read by [`take_focus_request`].
pub fn maximise_button(ui: &mut egui::Ui, id: PlotId, style: &crate::app::state::ViewStyle) {
    if !style.controls {
        return;
    }
    let focused = style.focus == Some(id);
    let (text, hint) = if focused {
        ("Restore", "show every plot of this view again (Esc)")
    } else {
        (
            "Maximise",
            "show this plot alone, filling the view (Esc or Restore goes back)",
        )
    };
    if ui.small_button(text).on_hover_text(hint).clicked() {
        let request = if focused { None } else { Some(id) };
        ui.ctx()
            .data_mut(|d| d.insert_temp(focus_request_id(), request));
    }
}

/// A plot panel's title row: [`maximise_button`], then the title in bold: the longest of
/// `forms` (the full title first, then shorter ones) that fits the row ([`fitted_label`]).
pub fn panel_title(
    ui: &mut egui::Ui,
    id: PlotId,
    forms: &[&str],
    style: &crate::app::state::ViewStyle,
) {
    ui.horizontal(|ui| {
        maximise_button(ui, id, style);
        fitted_label(ui, forms);
    });
}

/// The height (points) a [`panel_title`] row takes above its plot.
pub fn panel_title_height(ui: &egui::Ui) -> f32 {
    1.4 * ui.text_style_height(&egui::TextStyle::Body) + 2.0 * ui.spacing().item_spacing.y
}

/// The first of `forms` (longest first) whose body-font width times `margin` is at most
/// `width`, else the last; `None` only for no forms.
fn longest_fitting<'a, S: AsRef<str>>(
    ui: &egui::Ui,
    forms: &'a [S],
    width: f32,
    margin: f32,
) -> Option<&'a S> {
    forms
        .iter()
        .find(|t| body_text_width(ui, t.as_ref()) * margin <= width)
        .or(forms.last())
}

/// A strong label on one line: the longest of `forms` (longest first) that fits the row,
/// with the first on hover when shortened; wrapped only if even the last does not fit —
/// never elided.
pub fn fitted_label(ui: &mut egui::Ui, forms: &[&str]) {
    // A 6 % margin over the measured width, so that a title just at the edge takes the
    // shorter form rather than wrapping.
    let Some(&text) = longest_fitting(ui, forms, ui.available_width(), 1.06) else {
        return;
    };
    let r = ui.add(egui::Label::new(egui::RichText::new(text).strong()).wrap());
    if text != forms[0] {
        r.on_hover_text(forms[0]);
    }
}

/// The longest of `forms` (longest first) that fits `length` points in the body font — an
/// axis title along an axis that long (a y-axis title taller than a short plot ran into the
/// panel's title row); the last form where none fits.
pub fn fitted_axis_label(ui: &egui::Ui, forms: &[String], length: f32) -> String {
    longest_fitting(ui, forms, length, 1.0)
        .cloned()
        .unwrap_or_default()
}

/// The least height (points) of a plot frame in the window: nine text rows. A view whose
/// panels would be squeezed below it grows taller than the window and scrolls (the window
/// puts every view but the root loci and the map in a vertical scroll area).
pub fn min_plot_height(ui: &egui::Ui) -> f32 {
    9.0 * ui.text_style_height(&egui::TextStyle::Body)
}

/// The index of the plot of `view` shown alone, if one is maximised.
pub fn focused(style: &crate::app::state::ViewStyle, view: ViewKind) -> Option<usize> {
    style.focus.filter(|f| f.view == view).map(|f| f.index)
}

/// Draws a view; the robustness view's "τ = τ_max" buttons set `tau_s`.
pub fn view_ui(
    ui: &mut egui::Ui,
    kind: ViewKind,
    c: &crate::app::worker::Computed,
    tau_s: &mut f64,
    style: &crate::app::state::ViewStyle,
) {
    match kind {
        ViewKind::RootLoci => rlocus::rlocus_ui(ui, &c.studio, style),
        ViewKind::Bode => bode::bode_ui(ui, &c.studio, style),
        ViewKind::Robustness => robustness::robustness_ui(ui, &c.studio, tau_s, style),
        ViewKind::Tables => tables::tables_ui(ui, c, *tau_s, style),
        ViewKind::Steps => steps::steps_ui(ui, &c.studio, style),
        ViewKind::Margins => margins::margins_ui(ui, &c.studio, style),
        ViewKind::Delay => delay::delay_ui(ui, &c.studio, style),
        ViewKind::Map => {
            crate::app::map_view::figure_ui(ui, c.map.as_deref(), &c.studio.inputs, style)
        }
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
        ViewKind::Margins => margins::margins_csv(&c.studio),
        ViewKind::Delay => delay::delay_csv(&c.studio),
        ViewKind::Map => c.map.as_ref().map_or(String::new(), |f| f.map.to_csv()),
    }
}

/// The plotted frequency range of the σ and disk-margin views: the paper's 0.01–100 rad/s
/// (Figs. 11–12), widened to show each finite positive `marked` frequency (×3 either side)
/// that lies outside it; the sweeps themselves cover the loop-derived range (see
/// `core::lti::robustness::analyze`).
pub fn marked_range(marked: impl IntoIterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = crate::core::lti::freq::OMEGA_RANGE_RAD_S;
    for f in marked {
        if f.is_finite() && f > 0.0 {
            lo = lo.min(f / 3.0);
            hi = hi.max(3.0 * f);
        }
    }
    (lo, hi)
}

/// Narrowest panel (points) of a two-design view drawn beside its neighbour; narrower ones
/// stack ([`two_panels`]).
pub const MIN_PANEL_WIDTH: f32 = 420.0;

/// Panels of a two-design view: side by side when each gets at least `min_width` points,
/// stacked otherwise; returns (side by side, cell width, cell height).
pub fn two_panels(ui: &egui::Ui, min_width: f32) -> (bool, f32, f32) {
    let gap = ui.spacing().item_spacing.x;
    let side = (ui.available_width() - gap) / 2.0 >= min_width;
    let (w, h) = if side {
        cell_size(ui, 2, 1)
    } else {
        cell_size(ui, 1, 2)
    };
    (side, w, h)
}

/// Draws `panels` (side by side or stacked, see [`two_panels`]), each by `draw(ui, index,
/// panel, width, height)` in its own cell; with `focus` (a maximised panel's index) that
/// panel alone, in the whole area.
pub fn panel_cells<T>(
    ui: &mut egui::Ui,
    min_width: f32,
    panels: &[T],
    focus: Option<usize>,
    mut draw: impl FnMut(&mut egui::Ui, usize, &T, f32, f32),
) {
    if let Some((i, p)) = focus.and_then(|i| Some((i, panels.get(i)?))) {
        let (w, h) = cell_size(ui, 1, 1);
        ui.allocate_ui(egui::vec2(w, h), |ui| {
            ui.set_width(w);
            ui.vertical(|ui| draw(ui, i, p, w, h));
        });
        return;
    }
    let (side, w, h) = two_panels(ui, min_width);
    let mut cell = |ui: &mut egui::Ui, i: usize, p: &T| {
        ui.allocate_ui(egui::vec2(w, h), |ui| {
            ui.set_width(w);
            ui.vertical(|ui| draw(ui, i, p, w, h));
        });
    };
    if side {
        ui.horizontal_top(|ui| {
            for (i, p) in panels.iter().enumerate() {
                cell(ui, i, p);
            }
        });
    } else {
        for (i, p) in panels.iter().enumerate() {
            cell(ui, i, p);
        }
    }
}

/// A decade tick label: 0.001 … 1000 as plain numbers, beyond as 10ᵏ.
pub fn decade_label(k: i32) -> String {
    if (-3..=3).contains(&k) {
        let v = 10f64.powi(k);
        if k < 0 {
            format!("{v:.*}", k.unsigned_abs() as usize)
        } else {
            format!("{v:.0}")
        }
    } else {
        format!("10{}", crate::app::format::superscript(k))
    }
}

/// Round steps `m × 10^k` for `m` in `mantissas` (ascending, within one decade): the
/// smallest at least `min_step`.
pub fn nice_step(min_step: f64, mantissas: &[f64]) -> f64 {
    if !(min_step.is_finite() && min_step > 0.0) {
        return 1.0;
    }
    let first = mantissas.first().copied().unwrap_or(1.0);
    let mut mag = 10f64.powf((min_step / first).log10().floor());
    for _ in 0..4 {
        for m in mantissas {
            if m * mag >= min_step * (1.0 - 1e-9) {
                return m * mag;
            }
        }
        mag *= 10.0;
    }
    min_step
}

/// Steps 1, 2, 5 × 10^k.
pub const STEPS_125: [f64; 3] = [1.0, 2.0, 5.0];
/// Steps for degrees: 1, 2, 5, 10, 15, 30, 45, 90, 180, 360 (beyond, 1, 2, 5 × 10^k).
pub const STEPS_DEG: [f64; 10] = [1.0, 2.0, 5.0, 10.0, 15.0, 30.0, 45.0, 90.0, 180.0, 360.0];

/// A grid spacer of round ticks at least `min_px` points apart, every one labelled at full
/// strength (egui_plot fades labels closer than its label spacing; these never are): the
/// major marks every `nice_step`, minor marks at a fifth of it.
pub fn round_grid(min_px: f32, degrees: bool) -> impl Fn(GridInput) -> Vec<GridMark> {
    round_grid_floor(min_px, min_px, degrees)
}

/// [`round_grid`] that steps down to closer ticks (the next smaller round step, as long as
/// its marks stay at least `floor_px` points apart) while fewer than two major marks lie in
/// the labelled part of the axis (inside [`edge_safe`]'s 6 % margins): a short axis otherwise
/// kept a single label ("0" on the Im axis of a small root locus in Presentation mode).
pub fn round_grid_floor(
    min_px: f32,
    floor_px: f32,
    degrees: bool,
) -> impl Fn(GridInput) -> Vec<GridMark> {
    move |input: GridInput| {
        let (lo, hi) = input.bounds;
        // egui_plot's base step is the data span of its minimum grid spacing (8 points).
        let per_px = input.base_step_size / 8.0;
        if !(lo.is_finite() && hi.is_finite() && per_px > 0.0 && hi > lo) {
            return Vec::new();
        }
        let min_step = per_px * f64::from(min_px);
        let mut step = if degrees && min_step <= 360.0 {
            STEPS_DEG
                .into_iter()
                .find(|s| *s >= min_step)
                .unwrap_or(360.0)
        } else {
            nice_step(min_step, &STEPS_125)
        };
        let m = 0.06 * (hi - lo);
        let labelled = |step: f64| {
            let k0 = ((lo + m) / step).ceil();
            let k1 = ((hi - m) / step).floor();
            k1 - k0 + 1.0
        };
        while labelled(step) < 2.0 {
            let smaller = smaller_step(step, degrees);
            if smaller / per_px < f64::from(floor_px) {
                break;
            }
            step = smaller;
        }
        let minor = step / 5.0;
        let mut marks = Vec::new();
        let k0 = (lo / minor).ceil() as i64;
        let k1 = (hi / minor).floor() as i64;
        if k1 - k0 > 2000 {
            return marks;
        }
        for k in k0..=k1 {
            let v = k as f64 * minor;
            let major = (v / step - (v / step).round()).abs() < 1e-6;
            // A minor mark claims half its spacing: egui_plot labels any mark whose step is
            // at least its label spacing (20–30 points on y), and on a tall plot it labelled
            // the fifths of the round step too (−36°, −72° … between −180° and 0°; every 4 dB).
            marks.push(GridMark {
                value: if major { (v / step).round() * step } else { v },
                step_size: if major { step } else { 0.5 * minor },
            });
        }
        marks
    }
}

/// The round step below `step`: 1 → 0.5, 2 → 1, 2.5 → 2, 5 → 2.5 (× 10^k), or the previous
/// of [`STEPS_DEG`] for degrees. 2.5 sits between 5 and 2 so that a short axis spanning about
/// ±5 (labels ±5 dropped at its ends) gets ±2.5 where ±2 would be too close together.
pub fn smaller_step(step: f64, degrees: bool) -> f64 {
    if degrees && step > 1.0 && step <= 360.0 {
        if let Some(s) = STEPS_DEG
            .into_iter()
            .rev()
            .find(|s| *s < step * (1.0 - 1e-9))
        {
            return s;
        }
    }
    let mag = 10f64.powf(step.log10().floor());
    let m = step / mag;
    if m < 1.5 {
        0.5 * mag
    } else if m < 2.25 {
        mag
    } else if m < 3.5 {
        2.0 * mag
    } else {
        2.5 * mag
    }
}

/// The y-axis grid of the views: round ticks at least 3 text rows apart (2.2 gave ≈ 25 labels on a
/// 1080-point delay plot, a comb rather than a figure), down to 1.4 rows (at least
/// the 30 points from which egui_plot paints y labels fully opaque) when needed for two
/// labels ([`round_grid_floor`]).
pub fn y_grid(ui: &egui::Ui, degrees: bool) -> impl Fn(GridInput) -> Vec<GridMark> {
    round_grid_floor(
        tick_px(ui, 3.0),
        tick_px(ui, 1.4).max(Y_LABEL_OPAQUE_PX),
        degrees,
    )
}

/// The x-axis grid of the views' linear x axes: [`x_tick_px`] apart, never closer than
/// [`X_LABEL_OPAQUE_PX`].
pub fn x_grid(ui: &egui::Ui) -> impl Fn(GridInput) -> Vec<GridMark> {
    round_grid_floor(x_tick_px(ui), X_LABEL_OPAQUE_PX, false)
}

/// Spacing (points) from which egui_plot paints y tick labels fully opaque (its `AxisHints`
/// `label_spacing` for Y, egui_plot 0.38: dropped below 20, faded up to 30).
pub const Y_LABEL_OPAQUE_PX: f32 = 30.0;

/// A tick label, or nothing for a mark within `margin` (a fraction of the span) of either
/// end of the axis: such labels would stick out of the plot (clipped at the panel's edge)
/// or collide with the other axis's label in the corner.
pub fn edge_safe(
    mark: GridMark,
    range: &std::ops::RangeInclusive<f64>,
    margin: f64,
) -> Option<f64> {
    let (lo, hi) = (*range.start(), *range.end());
    let m = margin * (hi - lo).abs();
    (mark.value >= lo.min(hi) + m && mark.value <= lo.max(hi) - m).then_some(mark.value)
}

/// [`edge_safe`] tick labels through [`crate::app::format::num`]: x axes keep 6 % clear at
/// either end, y axes 5 %.
pub fn x_ticks(mark: GridMark, range: &std::ops::RangeInclusive<f64>) -> String {
    edge_safe(mark, range, 0.06).map_or(String::new(), crate::app::format::num)
}

/// See [`x_ticks`].
pub fn y_ticks(mark: GridMark, range: &std::ops::RangeInclusive<f64>) -> String {
    edge_safe(mark, range, 0.05).map_or(String::new(), crate::app::format::num)
}

/// The minimum tick spacing (points) for labels of this ui's body font: `rows` text heights
/// (about 2.2 for a y axis, 5 for an x axis with numbers up to five characters wide).
pub fn tick_px(ui: &egui::Ui, rows: f32) -> f32 {
    rows * ui.text_style_height(&egui::TextStyle::Body)
}

/// Width (points) of `text` on one line in this ui's body font.
pub fn body_text_width(ui: &egui::Ui, text: &str) -> f32 {
    let font = egui::TextStyle::Body.resolve(ui.style());
    ui.fonts_mut(|f| f.layout_no_wrap(text.to_owned(), font, egui::Color32::PLACEHOLDER))
        .size()
        .x
}

/// Spacing (points) from which egui_plot paints x tick labels fully opaque: it drops them
/// below 60 points and fades them in up to 80 (`AxisHints` `label_spacing` for X, egui_plot
/// 0.38), so a spacing picked from the font alone (≈ 51 points at the default size) lost the
/// Re-axis labels of some root loci at 1920×1080.
pub const X_LABEL_OPAQUE_PX: f32 = 80.0;

/// The minimum tick spacing of a linear x axis: [`tick_px`] of 3.5 rows, at least
/// [`X_LABEL_OPAQUE_PX`].
pub fn x_tick_px(ui: &egui::Ui) -> f32 {
    tick_px(ui, 3.5).max(X_LABEL_OPAQUE_PX)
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
        // Every other decade (and every fourth) also counts as a coarser step: where decades
        // lie closer than the labels' spacing, egui_plot labels those instead of none.
        let step_size = if k % 4 == 0 {
            4.0
        } else if k % 2 == 0 {
            2.0
        } else {
            1.0
        };
        marks.push(GridMark {
            value: k as f64,
            step_size,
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

/// A plot whose x axis is log10(ω) in rad/s, labelled at the decades (every decade that
/// has room for its label: egui_plot's default label spacing of 60 points dropped them all
/// on narrow panels).
pub fn log_omega_plot<'a>(id: &str, width: f32, height: f32) -> Plot<'a> {
    Plot::new(id)
        .width(width)
        .height(height)
        .x_grid_spacer(log10_grid)
        .custom_x_axes(vec![egui_plot::AxisHints::new_x()
            .label("ω (rad/s)")
            .label_spacing(24.0..=26.0)
            .formatter(|mark, range| {
                let r = mark.value.round();
                if edge_safe(mark, range, 0.05).is_some() && (mark.value - r).abs() < 1e-9 {
                    decade_label(r as i32)
                } else {
                    String::new()
                }
            })])
}

/// The plotted range of a time axis over `[0, t_end_s]`: 8 % of the span either side, so that
/// the tick labels at 0 and at the end clear [`x_ticks`]'s 6 % edge rule (a narrow Steps panel
/// otherwise showed only the middle label).
pub fn time_bounds(t_end_s: f64) -> (f64, f64) {
    let t = if t_end_s.is_finite() && t_end_s > 0.0 {
        t_end_s
    } else {
        1.0
    };
    (-0.08 * t, 1.08 * t)
}

/// Splits the available area into `cols × rows` cells (width, height of one cell).
pub fn cell_size(ui: &egui::Ui, cols: usize, rows: usize) -> (f32, f32) {
    let avail = ui.available_size();
    let sp = ui.spacing().item_spacing;
    // Floor the sizes so that the cells and their gaps never exceed the area.
    let w = ((avail.x - sp.x * (cols as f32 - 1.0)) / cols as f32)
        .floor()
        .max(80.0);
    let h = ((avail.y - sp.y * (rows as f32 - 1.0)) / rows as f32)
        .floor()
        .max(60.0);
    (w, h)
}

/// Finite points of a series as plot points.
pub fn finite_points(xy: impl Iterator<Item = (f64, f64)>) -> Vec<[f64; 2]> {
    xy.filter(|(x, y)| x.is_finite() && y.is_finite())
        .map(|(x, y)| [x, y])
        .collect()
}

/// The curve nearest (vertically) to `(x, y)` at `x`, and its value there (linear
/// interpolation between samples; each curve's points ascend in x): what hover readouts
/// show instead of the pointer's coordinates.
pub fn nearest_curve<'c>(
    curves: impl Iterator<Item = (&'c str, &'c [[f64; 2]])>,
    x: f64,
    y: f64,
) -> Option<(&'c str, f64)> {
    let mut best: Option<(&str, f64)> = None;
    for (name, pts) in curves {
        let Some(v) = interpolate(pts, x) else {
            continue;
        };
        if best.is_none_or(|(_, b)| (v - y).abs() < (b - y).abs()) {
            best = Some((name, v));
        }
    }
    best
}

/// The value of a polyline (x ascending) at `x`; `None` outside its range.
pub fn interpolate(pts: &[[f64; 2]], x: f64) -> Option<f64> {
    let i = pts.partition_point(|p| p[0] < x);
    if i == 0 {
        return pts.first().filter(|p| p[0] == x).map(|p| p[1]);
    }
    let (a, b) = (pts.get(i - 1)?, pts.get(i)?);
    let t = if b[0] > a[0] {
        (x - a[0]) / (b[0] - a[0])
    } else {
        0.0
    };
    Some(a[1] + t * (b[1] - a[1]))
}

/// `name` as a file-name stem: ASCII letters and digits kept, anything else as `_`
/// (`q′` → `q_`).
pub fn file_stem(name: &str) -> String {
    name.chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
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

/// Cohen–Sutherland outcode of `p` against `r`: one bit per side it lies beyond.
fn outcode(p: egui::Pos2, r: egui::Rect) -> u8 {
    u8::from(p.x < r.left())
        | u8::from(p.x > r.right()) << 1
        | u8::from(p.y < r.top()) << 2
        | u8::from(p.y > r.bottom()) << 3
}

/// The points of a polyline that draw it to within `tol_px` screen pixels in `frame`: what
/// the root loci hand to egui_plot, whose tessellated vertices (4 per point, anti-aliased)
/// are what the software renderers spend their time and memory on (a 96-state model's four
/// loci: ≈ 800 000 points).
///
/// Inside `frame` (grown by 16 px) a point is dropped while it lies within `tol_px` of the
/// last kept one (radial-distance simplification: the drawn line then departs from the
/// data by less than `tol_px`). Outside, points are dropped while the run since the last kept
/// point and the next point all lie beyond one common side of the frame: that run, and the
/// chord that replaces it, stay in that half-plane and never show. The first and last points
/// are always kept. `to_screen` maps a data point to screen pixels (the plot's transform).
pub fn screen_decimated(
    pts: &[[f64; 2]],
    to_screen: impl Fn([f64; 2]) -> egui::Pos2,
    frame: egui::Rect,
    tol_px: f32,
) -> Vec<[f64; 2]> {
    if pts.len() <= 2 {
        return pts.to_vec();
    }
    let r = frame.expand(16.0);
    let tol2 = tol_px * tol_px;
    let screen: Vec<egui::Pos2> = pts.iter().map(|&p| to_screen(p)).collect();
    let codes: Vec<u8> = screen.iter().map(|&s| outcode(s, r)).collect();
    let mut out = Vec::with_capacity(pts.len().min(4096));
    out.push(pts[0]);
    let (mut last, mut run) = (screen[0], codes[0]);
    for i in 1..pts.len() - 1 {
        let off = run & codes[i] & codes[i + 1];
        let drop = if off != 0 {
            true
        } else {
            codes[i] == 0 && codes[i + 1] == 0 && run == 0 && (screen[i] - last).length_sq() < tol2
        };
        if drop {
            run &= codes[i];
        } else {
            out.push(pts[i]);
            last = screen[i];
            run = codes[i];
        }
    }
    out.push(pts[pts.len() - 1]);
    out
}

#[cfg(test)]
mod decimation_tests {
    use super::screen_decimated;
    use egui::{pos2, Rect};

    /// Distance from `p` to the segment `a`–`b`.
    fn seg_dist(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let l2 = dx * dx + dy * dy;
        let t = if l2 > 0.0 {
            (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / l2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        ((p[0] - a[0] - t * dx).powi(2) + (p[1] - a[1] - t * dy).powi(2)).sqrt()
    }

    /// Every visible original point lies within the tolerance of the decimated polyline, the
    /// off-screen parts collapse, and the end points stay.
    #[test]
    fn keeps_the_visible_shape_and_drops_the_rest() {
        // A spiral through and far beyond a 400×300 frame at 1 px per data unit, 20 000 points.
        let frame = Rect::from_min_max(pos2(0.0, 0.0), pos2(400.0, 300.0));
        let to_screen = |p: [f64; 2]| pos2(p[0] as f32 + 200.0, 150.0 - p[1] as f32);
        let pts: Vec<[f64; 2]> = (0..20_000)
            .map(|i| {
                let t = i as f64 * 0.002;
                let r = 5.0 + 40.0 * t;
                [r * (3.0 * t).cos(), r * (3.0 * t).sin()]
            })
            .collect();
        let tol = 0.5;
        let d = screen_decimated(&pts, to_screen, frame, tol);
        assert!(
            d.len() < pts.len() / 5,
            "{} of {} points kept",
            d.len(),
            pts.len()
        );
        assert_eq!(d.first(), pts.first());
        assert_eq!(d.last(), pts.last());
        let inside = |p: [f64; 2]| frame.contains(to_screen(p));
        for &p in pts.iter().filter(|&&p| inside(p)) {
            let best = d
                .windows(2)
                .map(|w| seg_dist(p, w[0], w[1]))
                .fold(f64::INFINITY, f64::min);
            assert!(
                best <= f64::from(tol) + 1e-9,
                "point {p:?} is {best} px off the drawn line"
            );
        }
        // No drawn segment crosses the frame unless the data did near it: every segment that
        // touches the frame has an end point within the grown frame.
        let grown = frame.expand(16.0);
        for w in d.windows(2) {
            let (a, b) = (to_screen(w[0]), to_screen(w[1]));
            let mid = a + (b - a) * 0.5;
            if frame.contains(mid) {
                assert!(
                    grown.contains(a) || grown.contains(b),
                    "segment {a:?}–{b:?} invented"
                );
            }
        }
        // Short polylines come back as they are.
        assert_eq!(
            screen_decimated(&pts[..2], to_screen, frame, tol),
            pts[..2].to_vec()
        );
    }
}

#[cfg(test)]
mod grid_tests {
    use super::{round_grid_floor, GridInput};

    /// egui_plot labels a y mark once its step spans this many points (`AxisHints` label
    /// spacing for Y, egui_plot 0.38: from 20, fully opaque at 30).
    const Y_LABEL_MIN_PX: f64 = 20.0;

    /// Only the round (major) marks can be labelled: on plots from 150 to 1 400 points tall,
    /// in degrees and in plain numbers, every mark whose claimed step reaches egui_plot's label
    /// spacing is a multiple of the major step (a tall Presentation-mode phase plot labelled
    /// −36°, −72° … between −180° and 0°).
    #[test]
    fn minor_marks_stay_below_the_label_spacing() {
        // Text rows of 14 and 22 points (the two modes), three rows apart at least.
        for row in [14.0f32, 22.0] {
            for height_px in [150.0f64, 300.0, 600.0, 1000.0, 1400.0] {
                for (lo, hi, degrees) in [
                    (-540.0, 30.0, true),
                    (-45.0, 30.0, false),
                    (0.0, 2.3, false),
                ] {
                    let per_px = (hi - lo) / height_px;
                    let spacer = round_grid_floor(3.0 * row, 1.4 * row, degrees);
                    let marks = spacer(GridInput {
                        bounds: (lo, hi),
                        base_step_size: 8.0 * per_px,
                    });
                    let major = marks.iter().map(|m| m.step_size).fold(0.0f64, f64::max);
                    assert!(major > 0.0);
                    for m in &marks {
                        if m.step_size / per_px >= Y_LABEL_MIN_PX {
                            let k = m.value / major;
                            assert!(
                                (k - k.round()).abs() < 1e-6,
                                "{height_px} px, {lo}…{hi}: mark {} (step {}) would be labelled \
                                 between the majors of step {major}",
                                m.value,
                                m.step_size
                            );
                        }
                    }
                }
            }
        }
    }
}
