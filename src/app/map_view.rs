//! Design-space map view: a heat map of one quantity over two gains (see
//! [`crate::core::design::map`]) — τ_max (the σ bound), the exact common-delay margin, σ_min,
//! ζ_sp, ζ_f1 or closed-loop stability — with a colour bar (the quantity's name and unit,
//! round ticks, "unbounded" and "unstable" as legend entries), round ticks on the gain axes
//! (1, 2, 5 × 10ᵏ steps; decades on the log axes of ρ and q_ltr), a hover readout of the
//! point under the pointer and the current design marked; a click sets the two swept gains.
//! Text takes the ui's body font, so it scales with Presentation mode.
//!
//! The map is recomputed on the CPU path (`f64`, which has every quantity, the exact delay
//! margin included) in a background thread (natively; synchronously and on a small grid on
//! wasm32) whenever the fixed gains, the axes or the model change; the running job is
//! cancelled through its [`MapProgress`] flag when a newer one starts, and its progress is
//! shown. The drawing ([`heat_map`], of a [`MapFigure`]) is shared with `aeroservo map`'s PNG,
//! the app's exports and `aeroservo snapshot --view map` ([`snapshot_figure`] computes the map
//! synchronously there, on a [`SNAPSHOT_GRID`]² grid).

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

use egui::{Color32, Pos2, Rect, Sense, Stroke, TextureHandle, TextureOptions, Vec2};

use crate::core::design::classical::LocusRanges;
use crate::core::design::map::{
    DesignMap, MapAxis, MapDesign, MapError, MapGain, MapPoint, MapProgress, MapSpec,
};
use crate::core::design::model::Model;
use crate::core::design::pipeline::DesignInputs;
use crate::core::lti::statespace::StateSpace;

use super::format::num;
use super::state::ViewStyle;
use super::views::{decade_label, nice_step, STEPS_125};

/// Colour of points where the quantity is unbounded (the best case: no delay destabilizes,
/// σ_min ≥ 2 everywhere): a saturated orange beyond the colour map's yellow end, unlike any
/// colour of the map and unlike "no data".
pub const UNBOUNDED: Color32 = Color32::from_rgb(255, 128, 0);
/// Colour of points where the nominal closed loop is unstable.
pub const UNSTABLE: Color32 = Color32::from_rgb(110, 30, 30);
/// Colour of stable points in the stability map.
pub const STABLE: Color32 = Color32::from_rgb(33, 145, 140);
/// Colour of points without the quantity (no such mode pair; no delay margin on this path).
pub const NO_DATA: Color32 = Color32::from_rgb(128, 128, 128);

/// Top of the σ_min colour range (see [`MapFigure::range`]).
pub const SIGMA_TOP: f64 = 2.0;

/// Grid size of the map `aeroservo snapshot --view map` computes (per axis).
pub const SNAPSHOT_GRID: usize = 40;

/// The quantity a map shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum MapQuantity {
    /// The σ-bound allowable delay τ_max (s).
    #[default]
    TauMax,
    /// The exact common-delay margin (s).
    DelayMargin,
    /// min over ω of σ_min[I + L⁻¹].
    SigmaMin,
    /// Short-period damping ratio.
    ZetaSp,
    /// First bending (aeroelastic) mode damping ratio.
    ZetaF1,
    /// Nominal closed-loop stability.
    Stability,
}

/// What a map point shows for a quantity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Cell {
    /// A finite value.
    Value(f64),
    /// Unbounded (the best case).
    Unbounded,
    /// The nominal closed loop is unstable.
    Unstable,
    /// Stable (the stability map).
    Stable,
    /// No value (no such mode; not computed).
    Missing,
}

impl MapQuantity {
    /// All quantities, in menu order.
    pub const ALL: [MapQuantity; 6] = [
        MapQuantity::TauMax,
        MapQuantity::DelayMargin,
        MapQuantity::SigmaMin,
        MapQuantity::ZetaSp,
        MapQuantity::ZetaF1,
        MapQuantity::Stability,
    ];

    /// The command-line name (`tau_max`, `delay_margin`, `sigma_min`, `zeta_sp`, `zeta_f1`,
    /// `stability`).
    pub fn name(self) -> &'static str {
        match self {
            MapQuantity::TauMax => "tau_max",
            MapQuantity::DelayMargin => "delay_margin",
            MapQuantity::SigmaMin => "sigma_min",
            MapQuantity::ZetaSp => "zeta_sp",
            MapQuantity::ZetaF1 => "zeta_f1",
            MapQuantity::Stability => "stability",
        }
    }

    /// Parses a command-line name.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|q| q.name() == name)
    }

    /// The menu entry.
    pub fn menu_label(self) -> &'static str {
        match self {
            MapQuantity::TauMax => "τ_max (σ bound)",
            MapQuantity::DelayMargin => "exact delay margin",
            MapQuantity::SigmaMin => "σ_min[I + L⁻¹]",
            MapQuantity::ZetaSp => "ζ_sp (short period)",
            MapQuantity::ZetaF1 => "ζ_f1 (first bending)",
            MapQuantity::Stability => "stability",
        }
    }

    /// The short symbol of the colour bar and the readout.
    pub fn symbol(self) -> &'static str {
        match self {
            MapQuantity::TauMax => "τ_max",
            MapQuantity::DelayMargin => "delay margin",
            MapQuantity::SigmaMin => "σ_min",
            MapQuantity::ZetaSp => "ζ_sp",
            MapQuantity::ZetaF1 => "ζ_f1",
            MapQuantity::Stability => "stability",
        }
    }

    /// Unit ("" for a ratio).
    pub fn unit(self) -> &'static str {
        match self {
            MapQuantity::TauMax | MapQuantity::DelayMargin => "s",
            _ => "",
        }
    }

    /// The colour bar's title: symbol and unit.
    pub fn title(self) -> String {
        match self.unit() {
            "" => self.symbol().to_string(),
            u => format!("{} ({u})", self.symbol()),
        }
    }

    /// The value of point `p` (`has_delay`: whether the map computed the delay margin).
    pub fn cell(self, p: &MapPoint, has_delay: bool) -> Cell {
        if self == MapQuantity::Stability {
            return if p.stable {
                Cell::Stable
            } else {
                Cell::Unstable
            };
        }
        if self == MapQuantity::DelayMargin && !has_delay {
            return Cell::Missing;
        }
        if !p.stable {
            return Cell::Unstable;
        }
        let finite = |v: f64| {
            if v.is_finite() {
                Cell::Value(v)
            } else {
                Cell::Missing
            }
        };
        match self {
            MapQuantity::TauMax => p.tau_max_s.map_or(Cell::Unbounded, Cell::Value),
            MapQuantity::DelayMargin => p.delay_margin_s.map_or(Cell::Unbounded, Cell::Value),
            MapQuantity::SigmaMin if p.sigma_min == f64::INFINITY => Cell::Unbounded,
            MapQuantity::SigmaMin => finite(p.sigma_min),
            MapQuantity::ZetaSp => finite(p.zeta_sp),
            MapQuantity::ZetaF1 => finite(p.zeta_f1),
            MapQuantity::Stability => Cell::Stable,
        }
    }

    /// The readout of a cell with its unit.
    pub fn format(self, c: Cell) -> String {
        match c {
            Cell::Value(v) => match self.unit() {
                "" => num(v),
                u => format!("{} {u}", num(v)),
            },
            Cell::Unbounded => "unbounded".into(),
            Cell::Unstable => "unstable".into(),
            Cell::Stable => "stable".into(),
            Cell::Missing => "—".into(),
        }
    }
}

/// A computed map and the quantity it shows (what the view, its exports and the snapshot
/// draw). Each figure has its own texture id, so a new map or quantity uploads a new image.
#[derive(Debug)]
pub struct MapFigure {
    /// The map.
    pub map: Arc<DesignMap>,
    /// The quantity shown.
    pub quantity: MapQuantity,
    id: u64,
}

static NEXT_FIGURE: AtomicU64 = AtomicU64::new(1);

impl MapFigure {
    /// A figure of `quantity` over `map`.
    pub fn new(map: Arc<DesignMap>, quantity: MapQuantity) -> Self {
        MapFigure {
            map,
            quantity,
            id: NEXT_FIGURE.fetch_add(1, Ordering::Relaxed),
        }
    }

    /// The value at grid point `(ix, iy)`.
    pub fn cell(&self, ix: usize, iy: usize) -> Cell {
        self.map.at(ix, iy).map_or(Cell::Missing, |p| {
            self.quantity.cell(p, self.map.has_delay_margin)
        })
    }

    /// `(min, max)` of the finite values, if any: the colour map's range. For σ_min the top
    /// is at most 2 (σ_min ≥ 2: the σ bound allows any delay), so that the range that matters
    /// is not squeezed by the large values near zero gain; larger values take the top colour.
    pub fn range(&self) -> Option<(f64, f64)> {
        let mut r: Option<(f64, f64)> = None;
        for p in &self.map.points {
            if let Cell::Value(v) = self.quantity.cell(p, self.map.has_delay_margin) {
                r = Some(r.map_or((v, v), |(a, b)| (a.min(v), b.max(v))));
            }
        }
        match (self.quantity, r) {
            (MapQuantity::SigmaMin, Some((lo, hi))) if lo < SIGMA_TOP && hi > SIGMA_TOP => {
                Some((lo, SIGMA_TOP))
            }
            _ => r,
        }
    }

    /// Which special cells occur: (unbounded, missing).
    fn specials(&self) -> (bool, bool) {
        let mut out = (false, false);
        for p in &self.map.points {
            match self.quantity.cell(p, self.map.has_delay_margin) {
                Cell::Unbounded => out.0 = true,
                Cell::Missing => out.1 = true,
                _ => {}
            }
        }
        out
    }
}

/// Viridis-like colour map, `t` in [0, 1].
pub fn colour(t: f64) -> Color32 {
    const STOPS: [[f64; 3]; 5] = [
        [68.0, 1.0, 84.0],
        [59.0, 82.0, 139.0],
        [33.0, 145.0, 140.0],
        [94.0, 201.0, 98.0],
        [253.0, 231.0, 37.0],
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * (STOPS.len() - 1) as f64;
    let i = (x.floor() as usize).min(STOPS.len() - 2);
    let f = x - i as f64;
    let c = |k: usize| (STOPS[i][k] + (STOPS[i + 1][k] - STOPS[i][k]) * f).round() as u8;
    Color32::from_rgb(c(0), c(1), c(2))
}

/// The image of a figure: one pixel per grid point, y increasing upwards.
pub fn map_image(fig: &MapFigure) -> egui::ColorImage {
    let map = &fig.map;
    let (nx, ny) = (map.x_values.len(), map.y_values.len());
    let (lo, hi) = fig.range().unwrap_or((0.0, 1.0));
    let span = if hi > lo { hi - lo } else { 1.0 };
    let mut pixels = Vec::with_capacity(nx * ny);
    for row in 0..ny {
        let iy = ny - 1 - row;
        for ix in 0..nx {
            pixels.push(match fig.cell(ix, iy) {
                Cell::Value(v) => colour((v - lo) / span),
                Cell::Unbounded => UNBOUNDED,
                Cell::Unstable => UNSTABLE,
                Cell::Stable => STABLE,
                Cell::Missing => NO_DATA,
            });
        }
    }
    egui::ColorImage::new([nx, ny], pixels)
}

/// The figure's texture (nearest-neighbour filtering), uploaded once per figure and kept in
/// the context's memory.
pub fn figure_texture(ctx: &egui::Context, fig: &MapFigure) -> TextureHandle {
    let key = egui::Id::unique("aeroservo-map-texture");
    if let Some((id, tex)) = ctx.data(|d| d.get_temp::<(u64, TextureHandle)>(key)) {
        if id == fig.id {
            return tex;
        }
    }
    let tex = ctx.load_texture("design-map", map_image(fig), TextureOptions::NEAREST);
    ctx.data_mut(|d| d.insert_temp(key, (fig.id, tex.clone())));
    tex
}

fn fraction(axis: &MapAxis, v: f64) -> f64 {
    if axis.count <= 1 || axis.from == axis.to {
        return 0.5;
    }
    let t = if axis.gain.is_log() {
        (v.ln() - axis.from.ln()) / (axis.to.ln() - axis.from.ln())
    } else {
        (v - axis.from) / (axis.to - axis.from)
    };
    // Cell centres: index fraction t·(n−1) → (idx + 0.5)/n.
    let n = axis.count as f64;
    (t * (n - 1.0) + 0.5) / n
}

/// The grid index under fraction `frac` of the axis.
fn index_at(axis: &MapAxis, frac: f64) -> usize {
    let n = axis.count as f64;
    (frac * n - 0.5).round().clamp(0.0, n - 1.0) as usize
}

fn value_of_index(axis: &MapAxis, idx: usize) -> f64 {
    let n = axis.count as f64;
    let t = if axis.count > 1 {
        idx as f64 / (n - 1.0)
    } else {
        0.0
    };
    if axis.gain.is_log() {
        (axis.from.ln() + (axis.to.ln() - axis.from.ln()) * t).exp()
    } else {
        axis.from + (axis.to - axis.from) * t
    }
}

fn gain_symbol(g: MapGain) -> &'static str {
    match g {
        MapGain::Rho => "ρ",
        MapGain::LtrQ => "q_ltr",
        g => g.name(),
    }
}

fn axis_label(a: &MapAxis) -> String {
    let scale = if a.gain.is_log() { ", log" } else { "" };
    format!("{} [{}{scale}]", gain_symbol(a.gain), a.gain.unit())
}

fn with_gain_unit(g: MapGain, v: f64) -> String {
    match g.unit() {
        "–" => num(v),
        u => format!("{} {u}", num(v)),
    }
}

/// Round tick values of a gain axis: multiples of a 1, 2, 5 × 10ᵏ step at least `min_frac`
/// of the span apart (linear), or decades (log; every second one when crowded).
pub fn axis_ticks(axis: &MapAxis, min_frac: f64) -> Vec<(f64, String)> {
    let (lo, hi) = (axis.from.min(axis.to), axis.from.max(axis.to));
    if hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) {
        return vec![(lo, num(lo))];
    }
    if axis.gain.is_log() {
        let (k0, k1) = (lo.log10().ceil() as i32, hi.log10().floor() as i32);
        let decades = (hi / lo).log10();
        let every = ((min_frac * decades).ceil() as i32).max(1);
        return (k0..=k1)
            .filter(|k| k.rem_euclid(every) == 0)
            .map(|k| (10f64.powi(k), decade_label(k)))
            .collect();
    }
    round_ticks(lo, hi, (hi - lo) * min_frac)
}

/// Multiples of `nice_step(min_step)` within `[lo, hi]`, labelled.
fn round_ticks(lo: f64, hi: f64, min_step: f64) -> Vec<(f64, String)> {
    let step = nice_step(min_step, &STEPS_125);
    let (k0, k1) = (
        (lo / step - 1e-9).ceil() as i64,
        (hi / step + 1e-9).floor() as i64,
    );
    if k1 < k0 || k1 - k0 > 200 {
        return Vec::new();
    }
    (k0..=k1)
        .map(|k| {
            let v = k as f64 * step;
            // Exact zero, not −0 or 1e-17.
            let v = if v.abs() < 1e-9 * step { 0.0 } else { v };
            (v, num(v))
        })
        .collect()
}

/// What a [`heat_map`] interaction gives back.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MapResponse {
    /// The snapped axis values of a click on the map.
    pub clicked: Option<(f64, f64)>,
    /// The grid point under the pointer.
    pub hovered: Option<(usize, usize)>,
}

/// Draws the labelled heat map of `fig` with its colour bar into `size`; `marker` (x, y) is
/// the current design. Text uses the ui's body font (larger in Presentation mode).
pub fn heat_map(
    ui: &mut egui::Ui,
    fig: &MapFigure,
    marker: Option<(f64, f64)>,
    size: Vec2,
    style: &ViewStyle,
) -> MapResponse {
    let mut out = MapResponse::default();
    let map = &fig.map;
    let (outer, resp) = ui.allocate_exact_size(size, Sense::click());
    let painter = ui.painter_at(outer);
    let text = ui.visuals().text_color();
    let font = egui::TextStyle::Body.resolve(ui.style());
    let tick_font = egui::FontId::new(font.size * 0.9, font.family.clone());
    let galley = |s: &str, f: &egui::FontId| painter.layout_no_wrap(s.to_string(), f.clone(), text);
    let line_h = galley("0", &font).size().y;
    let tick_h = galley("0", &tick_font).size().y;
    let (xa, ya) = (&map.spec.x, &map.spec.y);

    // Colour bar column: width of its widest text.
    let q = fig.quantity;
    let range = fig.range();
    let (has_unbounded, has_missing) = fig.specials();
    let missing_label = if q == MapQuantity::DelayMargin && !map.has_delay_margin {
        "not computed"
    } else {
        "no such mode"
    };
    let mut legend: Vec<(Color32, &str)> = Vec::new();
    if q == MapQuantity::Stability {
        legend.push((STABLE, "stable"));
        legend.push((UNSTABLE, "unstable"));
    } else {
        if has_unbounded || range.is_none() {
            legend.push((UNBOUNDED, "unbounded"));
        }
        legend.push((UNSTABLE, "unstable"));
        if has_missing {
            legend.push((NO_DATA, missing_label));
        }
    }
    let swatch = Vec2::new(1.3 * line_h, line_h);
    let row_h = 1.5 * line_h;
    let bar_w = 1.2 * line_h;
    let gap = 1.5 * line_h;
    let title = q.title();
    let mut col_w = galley(&title, &font).size().x;
    for (_, l) in &legend {
        col_w = col_w.max(swatch.x + 6.0 + galley(l, &font).size().x);
    }
    // Gain-axis ticks: spacing from the widest label.
    let plot_guess_w = (outer.width() - col_w - gap - 80.0).max(50.0);
    let plot_guess_h = (outer.height() - 5.0 * line_h).max(50.0);
    let xt = {
        let probe = axis_ticks(xa, 0.1);
        let w = probe
            .iter()
            .map(|(_, l)| galley(l, &tick_font).size().x)
            .fold(0.0f32, f32::max);
        axis_ticks(xa, f64::from((w + 4.0 * line_h) / plot_guess_w))
    };
    let yt = axis_ticks(ya, f64::from(4.0 * tick_h / plot_guess_h));
    let y_label_w = yt
        .iter()
        .map(|(_, l)| galley(l, &tick_font).size().x)
        .fold(0.0f32, f32::max);
    let bar_tick_w = galley("0.000", &tick_font).size().x;
    let right = gap + (bar_w + 6.0 + bar_tick_w).max(col_w) + 6.0;
    let plot = Rect::from_min_max(
        outer.min + Vec2::new(y_label_w + 12.0, line_h + 0.5 * tick_h + 8.0),
        outer.max - Vec2::new(right, 4.0 + tick_h + 6.0 + line_h + 6.0),
    );
    if plot.width() < 20.0 || plot.height() < 20.0 {
        return out;
    }
    crate::app::views::report_plot(
        ui.ctx(),
        crate::app::views::PlotId::new(crate::app::views::ViewKind::Map, 0),
        "map",
        plot,
    );
    let texture = figure_texture(ui.ctx(), fig);
    painter.image(
        texture.id(),
        plot,
        Rect::from_min_max(Pos2::ZERO, Pos2::new(1.0, 1.0)),
        Color32::WHITE,
    );
    let axis_stroke = Stroke::new(1.0, text);
    painter.rect_stroke(plot, 0.0, axis_stroke, egui::StrokeKind::Outside);
    // x ticks: labels below the plot, clear of the y labels' column (left of the plot) and
    // of the colour bar.
    for (v, label) in &xt {
        let px = plot.left() + fraction(xa, *v) as f32 * plot.width();
        let g = galley(label, &tick_font);
        let (l, r) = (px - 0.5 * g.size().x, px + 0.5 * g.size().x);
        if l < plot.left() - 4.0 || r > plot.right() + gap - 4.0 {
            continue;
        }
        painter.line_segment(
            [
                Pos2::new(px, plot.bottom()),
                Pos2::new(px, plot.bottom() + 4.0),
            ],
            axis_stroke,
        );
        painter.galley(Pos2::new(l, plot.bottom() + 6.0), g, text);
    }
    // y ticks: labels left of the plot, centred on ticks inside its height (the axis label
    // sits half a label above the plot; the x labels keep right of this column).
    for (v, label) in &yt {
        let py = plot.bottom() - fraction(ya, *v) as f32 * plot.height();
        let g = galley(label, &tick_font);
        if py < plot.top() || py > plot.bottom() {
            continue;
        }
        painter.line_segment(
            [Pos2::new(plot.left() - 4.0, py), Pos2::new(plot.left(), py)],
            axis_stroke,
        );
        painter.galley(
            Pos2::new(plot.left() - 6.0 - g.size().x, py - 0.5 * g.size().y),
            g,
            text,
        );
    }
    painter.text(
        Pos2::new(plot.center().x, plot.bottom() + 6.0 + tick_h + 4.0),
        egui::Align2::CENTER_TOP,
        axis_label(xa),
        font.clone(),
        text,
    );
    painter.text(
        Pos2::new(outer.left() + 2.0, plot.top() - 0.5 * tick_h - 4.0),
        egui::Align2::LEFT_BOTTOM,
        axis_label(ya),
        font.clone(),
        text,
    );
    // Colour bar: title, "unbounded" above the gradient (beyond its best end), the gradient
    // with round ticks, then "unstable" (and "no such mode") below.
    let col_left = plot.right() + gap;
    painter.text(
        Pos2::new(col_left, plot.top() - 0.5 * tick_h - 4.0),
        egui::Align2::LEFT_BOTTOM,
        title,
        font.clone(),
        text,
    );
    let draw_swatch = |y: f32, c: Color32, label: &str| {
        let sw = Rect::from_min_size(Pos2::new(col_left, y), swatch);
        painter.rect_filled(sw, 0.0, c);
        painter.rect_stroke(sw, 0.0, axis_stroke, egui::StrokeKind::Outside);
        painter.text(
            Pos2::new(sw.right() + 6.0, sw.center().y),
            egui::Align2::LEFT_CENTER,
            label,
            font.clone(),
            text,
        );
    };
    let gradient = range.filter(|_| q != MapQuantity::Stability);
    let (above, below): (Vec<_>, Vec<_>) = legend
        .iter()
        .partition(|(c, _)| *c == UNBOUNDED && gradient.is_some());
    let mut y = plot.top();
    for (c, l) in &above {
        draw_swatch(y, *c, l);
        y += row_h;
    }
    if let Some((lo, hi)) = gradient {
        let bar = Rect::from_min_max(
            Pos2::new(
                col_left,
                y + if above.is_empty() { 0.0 } else { 0.5 * line_h },
            ),
            Pos2::new(
                col_left + bar_w,
                plot.bottom() - below.len() as f32 * row_h - 0.5 * line_h,
            ),
        );
        if bar.height() > 2.0 * tick_h {
            let steps = 64;
            for k in 0..steps {
                let t0 = k as f32 / steps as f32;
                let t1 = (k + 1) as f32 / steps as f32;
                // Slices overlap by half a point: no seams between them in the SVG.
                let top = (bar.bottom() - t1 * bar.height() - 0.5).max(bar.top());
                let r = Rect::from_min_max(
                    Pos2::new(bar.left(), top),
                    Pos2::new(bar.right(), bar.bottom() - t0 * bar.height()),
                );
                painter.rect_filled(r, 0.0, colour(f64::from(t0 + t1) * 0.5));
            }
            painter.rect_stroke(bar, 0.0, axis_stroke, egui::StrokeKind::Outside);
            let span = hi - lo;
            let mut ticks = if span > 0.0 {
                let n = f64::from((bar.height() / (3.0 * tick_h)).max(1.0));
                round_ticks(lo, hi, span / n)
            } else {
                vec![(lo, num(lo))]
            };
            // σ_min above the top of the range takes the top colour: say so at the top tick.
            if q == MapQuantity::SigmaMin && hi == SIGMA_TOP {
                if let Some(last) = ticks.last_mut().filter(|t| t.0 == SIGMA_TOP) {
                    last.1 = format!("≥ {}", num(SIGMA_TOP));
                }
            }
            for (v, label) in ticks {
                let t = if span > 0.0 { (v - lo) / span } else { 0.5 };
                let yy = bar.bottom() - t as f32 * bar.height();
                painter.line_segment(
                    [Pos2::new(bar.right(), yy), Pos2::new(bar.right() + 3.0, yy)],
                    axis_stroke,
                );
                painter.text(
                    Pos2::new(bar.right() + 5.0, yy),
                    egui::Align2::LEFT_CENTER,
                    label,
                    tick_font.clone(),
                    text,
                );
            }
        }
        y = plot.bottom() - below.len() as f32 * row_h + (row_h - line_h);
    }
    for (c, l) in &below {
        draw_swatch(y, *c, l);
        y += row_h;
    }
    if let Some((mx, my)) = marker {
        let p = Pos2::new(
            plot.left() + fraction(xa, mx) as f32 * plot.width(),
            plot.bottom() - fraction(ya, my) as f32 * plot.height(),
        );
        if plot.expand(1.0).contains(p) {
            let r = style.marker_radius + 2.0;
            painter.circle_stroke(p, r, Stroke::new(2.5, Color32::WHITE));
            painter.circle_stroke(p, r, Stroke::new(1.0, Color32::BLACK));
        }
    }
    let Some(pos) = resp.interact_pointer_pos().or(resp.hover_pos()) else {
        return out;
    };
    if !plot.contains(pos) {
        return out;
    }
    let fx = f64::from((pos.x - plot.left()) / plot.width());
    let fy = f64::from((plot.bottom() - pos.y) / plot.height());
    let (ix, iy) = (index_at(xa, fx), index_at(ya, fy));
    let (xv, yv) = (value_of_index(xa, ix), value_of_index(ya, iy));
    out.hovered = Some((ix, iy));
    // The hovered cell, outlined.
    let (cw, ch) = (
        plot.width() / xa.count as f32,
        plot.height() / ya.count as f32,
    );
    let cell = Rect::from_min_size(
        Pos2::new(
            plot.left() + ix as f32 * cw,
            plot.bottom() - (iy + 1) as f32 * ch,
        ),
        Vec2::new(cw, ch),
    );
    painter.rect_stroke(
        cell,
        0.0,
        Stroke::new(1.5, Color32::WHITE),
        egui::StrokeKind::Outside,
    );
    if let Some(p) = map.at(ix, iy) {
        // σ_min and the dampings are shown for unstable points too (the colour says
        // "unstable"; the readout keeps the number, e.g. a negative ζ).
        let cell_text = |q: MapQuantity| {
            let raw = match q {
                MapQuantity::SigmaMin => p.sigma_min,
                MapQuantity::ZetaSp => p.zeta_sp,
                MapQuantity::ZetaF1 => p.zeta_f1,
                _ => f64::NAN,
            };
            if !p.stable && raw.is_finite() {
                q.format(Cell::Value(raw))
            } else {
                q.format(q.cell(p, map.has_delay_margin))
            }
        };
        let mut lines = vec![
            format!(
                "{} = {}, {} = {}",
                gain_symbol(xa.gain),
                with_gain_unit(xa.gain, xv),
                gain_symbol(ya.gain),
                with_gain_unit(ya.gain, yv)
            ),
            format!("{}: {}", q.symbol(), cell_text(q)),
        ];
        let others: Vec<String> = MapQuantity::ALL
            .into_iter()
            .filter(|o| *o != q && *o != MapQuantity::Stability)
            .map(|o| format!("{} {}", o.symbol(), cell_text(o)))
            .collect();
        lines.push(others.join(", "));
        if q != MapQuantity::Stability {
            lines.push(if p.stable { "stable" } else { "unstable" }.to_string());
        }
        resp.clone().on_hover_text(lines.join("\n"));
    }
    out.clicked = resp.clicked().then_some((xv, yv));
    out
}

/// Which plane the view shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MapPlane {
    /// k22 (x) × k11 (y).
    K22K11,
    /// k22 (x) × kcf (y).
    K22Kcf,
    /// kcf (x) × k11 (y).
    KcfK11,
    /// ρ (x) × q_ltr (y), model following.
    RhoQ,
}

impl MapPlane {
    const ALL: [MapPlane; 4] = [
        MapPlane::K22K11,
        MapPlane::K22Kcf,
        MapPlane::KcfK11,
        MapPlane::RhoQ,
    ];

    fn label(self) -> &'static str {
        match self {
            MapPlane::K22K11 => "k22 × k11",
            MapPlane::K22Kcf => "k22 × kcf",
            MapPlane::KcfK11 => "kcf × k11",
            MapPlane::RhoQ => "ρ × q_ltr (model following)",
        }
    }

    fn gains(self) -> (MapGain, MapGain) {
        match self {
            MapPlane::K22K11 => (MapGain::K22, MapGain::K11),
            MapPlane::K22Kcf => (MapGain::K22, MapGain::Kcf),
            MapPlane::KcfK11 => (MapGain::Kcf, MapGain::K11),
            MapPlane::RhoQ => (MapGain::Rho, MapGain::LtrQ),
        }
    }
}

fn current(inputs: &DesignInputs, g: MapGain) -> f64 {
    match g {
        MapGain::K22 => inputs.classical.k22,
        MapGain::Kcf => inputs.classical.kcf,
        MapGain::K11 => inputs.classical.k11,
        MapGain::Rho => inputs.mf.rho,
        MapGain::LtrQ => inputs.mf.ltr_q,
    }
}

fn set(inputs: &mut DesignInputs, g: MapGain, v: f64) {
    match g {
        MapGain::K22 => inputs.classical.k22 = v,
        MapGain::Kcf => inputs.classical.kcf = v,
        MapGain::K11 => inputs.classical.k11 = v,
        MapGain::Rho => inputs.mf.rho = v,
        MapGain::LtrQ => inputs.mf.ltr_q = v,
    }
}

/// The spec for a plane around `inputs` over the classical gain `ranges`, with the swept
/// gains normalised out of the fixed ones (so clicking the map does not trigger a
/// recomputation).
fn spec_for(plane: MapPlane, inputs: &DesignInputs, ranges: &LocusRanges, n: usize) -> MapSpec {
    let (gx, gy) = plane.gains();
    let range = |g: MapGain| -> (f64, f64) {
        let (a, b) = match g {
            MapGain::K22 => ranges.k22,
            MapGain::Kcf => ranges.kcf,
            MapGain::K11 => ranges.k11,
            MapGain::Rho => (1e-3, 1e4),
            MapGain::LtrQ => (1.0, 1e4),
        };
        (a.min(b), a.max(b))
    };
    let axis = |g: MapGain| {
        let (from, to) = range(g);
        MapAxis {
            gain: g,
            from,
            to,
            count: n,
        }
    };
    let design = if plane == MapPlane::RhoQ {
        MapDesign::ModelFollowing
    } else {
        MapDesign::Classical
    };
    let mut spec = MapSpec::new(design, axis(gx), axis(gy));
    let mut fixed = *inputs;
    set(&mut fixed, gx, 0.0);
    set(&mut fixed, gy, 0.0);
    spec.fixed_classical = fixed.classical;
    spec.fixed_mf = fixed.mf;
    spec.fixed_mf.rho = 1.0;
    spec.fixed_mf.ltr_q = 1.0;
    if cfg!(target_arch = "wasm32") {
        spec.n_freq = 256;
    }
    spec
}

#[cfg(not(target_arch = "wasm32"))]
struct Job {
    spec: MapSpec,
    progress: Arc<MapProgress>,
    rx: std::sync::mpsc::Receiver<Result<DesignMap, MapError>>,
}

/// The map for `aeroservo snapshot --view map` and headless exports: the k22 × k11 plane
/// around `inputs` (the app's default plane, over the paper's ranges k22 0…0.2,
/// k11 −0.2…0) on an `n × n` grid ([`SNAPSHOT_GRID`] for the snapshot command), computed
/// synchronously on the CPU path.
///
/// # Errors
/// As [`crate::core::design::map::sweep_cpu`].
pub fn snapshot_figure(
    model: &Model,
    inputs: &DesignInputs,
    quantity: MapQuantity,
    n: usize,
) -> Result<MapFigure, MapError> {
    let spec = spec_for(MapPlane::K22K11, inputs, &LocusRanges::default(), n);
    let map = crate::core::design::map::sweep_cpu(model, &spec, None)?;
    Ok(MapFigure::new(Arc::new(map), quantity))
}

/// The current design's position on the figure's axes.
pub fn marker_of(fig: &MapFigure, inputs: &DesignInputs) -> (f64, f64) {
    (
        current(inputs, fig.map.spec.x.gain),
        current(inputs, fig.map.spec.y.gain),
    )
}

/// The figure as drawn in snapshots and exports (`None`: a note that no map was computed).
pub fn figure_ui(
    ui: &mut egui::Ui,
    fig: Option<&MapFigure>,
    inputs: &DesignInputs,
    style: &ViewStyle,
) {
    match fig {
        Some(fig) => {
            let size = ui.available_size().max(Vec2::new(360.0, 260.0));
            heat_map(ui, fig, Some(marker_of(fig, inputs)), size, style);
        }
        None => {
            ui.label("no design map was computed for this export");
        }
    }
}

/// The map view's state (its own background computation included).
pub struct MapView {
    plane: MapPlane,
    resolution: usize,
    quantity: MapQuantity,
    /// Sweep the root-locus ranges of the design panel instead of the paper's ranges.
    locus_ranges: bool,
    figure: Option<Arc<MapFigure>>,
    /// The spec and model the shown (or running) map is for.
    spec: Option<MapSpec>,
    model_sys: Option<StateSpace>,
    error: Option<String>,
    #[cfg(not(target_arch = "wasm32"))]
    job: Option<Job>,
    last_progress: Option<Arc<MapProgress>>,
}

impl Default for MapView {
    fn default() -> Self {
        Self::new()
    }
}

impl MapView {
    /// A new view (k22 × k11 plane).
    pub fn new() -> Self {
        MapView {
            plane: MapPlane::K22K11,
            resolution: if cfg!(target_arch = "wasm32") { 24 } else { 64 },
            quantity: MapQuantity::TauMax,
            locus_ranges: false,
            figure: None,
            spec: None,
            model_sys: None,
            error: None,
            #[cfg(not(target_arch = "wasm32"))]
            job: None,
            last_progress: None,
        }
    }

    fn resolution_for(&self) -> usize {
        if self.plane == MapPlane::RhoQ {
            (self.resolution / 2).max(8)
        } else {
            self.resolution
        }
    }

    /// Starts (or, on wasm, runs) a computation when the spec or the model changed.
    fn ensure(&mut self, ctx: &egui::Context, model: &Model, inputs: &DesignInputs) {
        let ranges = if self.locus_ranges {
            inputs.ranges
        } else {
            LocusRanges::default()
        };
        let spec = spec_for(self.plane, inputs, &ranges, self.resolution_for());
        if self.spec == Some(spec) && self.model_sys.as_ref() == Some(&model.sys) {
            return;
        }
        self.spec = Some(spec);
        self.model_sys = Some(model.sys.clone());
        self.error = None;
        let progress = Arc::new(MapProgress::default());
        self.last_progress = Some(progress.clone());
        #[cfg(not(target_arch = "wasm32"))]
        {
            if let Some(old) = self.job.take() {
                old.progress
                    .cancel
                    .store(true, std::sync::atomic::Ordering::Relaxed);
            }
            let (tx, rx) = std::sync::mpsc::channel();
            let model = model.clone();
            let p = progress.clone();
            let ctx = ctx.clone();
            std::thread::spawn(move || {
                let r = crate::core::design::map::sweep_cpu(&model, &spec, Some(&p));
                let _ = tx.send(r);
                ctx.request_repaint();
            });
            self.job = Some(Job { spec, progress, rx });
        }
        #[cfg(target_arch = "wasm32")]
        {
            let r = crate::core::design::map::sweep_cpu(model, &spec, Some(&progress));
            let _ = ctx;
            self.accept(r);
        }
    }

    /// The shown figure (what Export PNG/SVG/CSV write), once a map is computed.
    pub fn figure(&self) -> Option<Arc<MapFigure>> {
        self.figure.clone()
    }

    fn accept(&mut self, r: Result<DesignMap, MapError>) {
        match r {
            Ok(map) => {
                self.figure = Some(Arc::new(MapFigure::new(Arc::new(map), self.quantity)));
            }
            Err(MapError::Cancelled) => {}
            Err(e) => self.error = Some(e.to_string()),
        }
    }

    #[cfg(not(target_arch = "wasm32"))]
    fn poll(&mut self, ctx: &egui::Context) {
        let Some(job) = &self.job else { return };
        match job.rx.try_recv() {
            Ok(r) => {
                let current = self.spec == Some(job.spec);
                self.job = None;
                if current {
                    self.accept(r);
                }
            }
            Err(std::sync::mpsc::TryRecvError::Empty) => {
                ctx.request_repaint_after(std::time::Duration::from_millis(100));
            }
            Err(std::sync::mpsc::TryRecvError::Disconnected) => {
                self.job = None;
                self.error = Some("the map computation stopped unexpectedly".into());
            }
        }
    }

    fn running(&self) -> bool {
        #[cfg(not(target_arch = "wasm32"))]
        {
            self.job.is_some()
        }
        #[cfg(target_arch = "wasm32")]
        {
            false
        }
    }

    /// Draws the map for `model` around `inputs`; a click sets the two swept gains in
    /// `inputs` (returns true when it changed them).
    pub fn ui(
        &mut self,
        ui: &mut egui::Ui,
        model: &Model,
        inputs: &mut DesignInputs,
        style: &ViewStyle,
    ) -> bool {
        let ctx = ui.ctx().clone();
        // The panel's width before anything is drawn (a row that overflows would widen it).
        let width = ui.available_width();
        // Maximised: the map alone (the window's header has Restore and the exports).
        let maximised =
            crate::app::views::focused(style, crate::app::views::ViewKind::Map).is_some();
        if !maximised {
            ui.horizontal_wrapped(|ui| {
                crate::app::views::maximise_button(
                    ui,
                    crate::app::views::PlotId::new(crate::app::views::ViewKind::Map, 0),
                    style,
                );
                let label = ui.add(egui::Label::new("Plane:").extend());
                egui::ComboBox::from_id_salt("map-plane")
                    .selected_text(self.plane.label())
                    .show_ui(ui, |ui| {
                        for p in MapPlane::ALL {
                            ui.selectable_value(&mut self.plane, p, p.label());
                        }
                    })
                    .response
                    .labelled_by(label.id);
                let label = ui.add(egui::Label::new("Grid:").extend());
                egui::ComboBox::from_id_salt("map-res")
                    .selected_text(format!("{0}×{0}", self.resolution))
                    .show_ui(ui, |ui| {
                        for n in [16usize, 32, 64, 128] {
                            ui.selectable_value(&mut self.resolution, n, format!("{n}×{n}"));
                        }
                    })
                    .response
                    .labelled_by(label.id);
                ui.checkbox(&mut self.locus_ranges, "root-locus ranges")
                    .on_hover_text(
                        "sweep the design panel's root-locus ranges instead of the paper's \
                     (k22 0…0.2, kcf −3…0, k11 −0.2…0)",
                    );
                let label = ui.add(egui::Label::new("Show:").extend());
                egui::ComboBox::from_id_salt("map-quantity")
                    .selected_text(self.quantity.menu_label())
                    .show_ui(ui, |ui| {
                        for q in MapQuantity::ALL {
                            ui.selectable_value(&mut self.quantity, q, q.menu_label());
                        }
                    })
                    .response
                    .labelled_by(label.id);
            });
        }
        if let Some(f) = &self.figure {
            if f.quantity != self.quantity {
                self.figure = Some(Arc::new(MapFigure::new(f.map.clone(), self.quantity)));
            }
        }
        self.ensure(&ctx, model, inputs);
        #[cfg(not(target_arch = "wasm32"))]
        self.poll(&ctx);
        if self.running() {
            if let (Some(p), Some(spec)) = (&self.last_progress, &self.spec) {
                let done = p.done.load(std::sync::atomic::Ordering::Relaxed);
                let total = spec.n_points().max(1);
                ui.add(
                    egui::ProgressBar::new(done as f32 / total as f32)
                        .text(format!("computing map: {done}/{total} points"))
                        .show_percentage(),
                );
            }
        }
        if let Some(e) = &self.error {
            ui.colored_label(Color32::from_rgb(200, 60, 60), e);
        }
        let mut changed = false;
        if let Some(fig) = &self.figure {
            let (gx, gy) = (fig.map.spec.x.gain, fig.map.spec.y.gain);
            let marker = Some(marker_of(fig, inputs));
            let size = Vec2::new(width, ui.available_height()).max(Vec2::new(200.0, 160.0));
            if let Some((x, y)) = heat_map(ui, fig, marker, size, style).clicked {
                if current(inputs, gx) != x || current(inputs, gy) != y {
                    set(inputs, gx, x);
                    set(inputs, gy, y);
                    changed = true;
                }
            }
        } else if self.error.is_none() {
            ui.label("computing the design map…");
        }
        changed
    }
}
