//! Legends drawn beside a plot (not over it): each entry's swatch is the series' own marker
//! (× poles, ○ zeros, ■ closed-loop poles) or line (colour, width, dash), so series that share
//! a colour stay distinguishable. Entries are laid out left to right and wrap, so a legend
//! never overlaps a curve, a tick label or another entry.

use egui::{Color32, Pos2, Rect, Sense, Stroke, Vec2};

/// What a legend entry's swatch shows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Swatch {
    /// A line segment: colour, width (points), dashed.
    Line {
        /// Colour.
        color: Color32,
        /// Width (points).
        width: f32,
        /// Dash pattern: none, dashed, dotted.
        dash: Dash,
    },
    /// A cross marker (open-loop poles).
    Cross(Color32),
    /// An open circle (zeros).
    Circle(Color32),
    /// A filled square (the current closed-loop poles).
    Square(Color32),
    /// A filled dot (marked points).
    Dot(Color32),
}

/// A line's dash pattern.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dash {
    /// Solid.
    Solid,
    /// Long dashes.
    Dashed,
    /// Dots.
    Dotted,
}

impl Dash {
    /// The egui_plot line style of this pattern.
    pub fn line_style(self) -> egui_plot::LineStyle {
        match self {
            Dash::Solid => egui_plot::LineStyle::Solid,
            Dash::Dashed => egui_plot::LineStyle::Dashed { length: 10.0 },
            Dash::Dotted => egui_plot::LineStyle::Dotted { spacing: 6.0 },
        }
    }
}

/// One legend entry.
#[derive(Clone, Debug, PartialEq)]
pub struct Entry {
    /// The swatch.
    pub swatch: Swatch,
    /// The label.
    pub label: String,
}

impl Entry {
    /// An entry.
    pub fn new(swatch: Swatch, label: impl Into<String>) -> Self {
        Entry {
            swatch,
            label: label.into(),
        }
    }
}

/// Paints a swatch into `r`.
pub fn paint_swatch(painter: &egui::Painter, r: Rect, s: Swatch) {
    let c = r.center();
    let h = r.height() * 0.32;
    match s {
        Swatch::Line { color, width, dash } => {
            let (a, b) = (Pos2::new(r.left(), c.y), Pos2::new(r.right(), c.y));
            let stroke = Stroke::new(width, color);
            match dash {
                Dash::Solid => {
                    painter.line_segment([a, b], stroke);
                }
                Dash::Dashed => {
                    painter.extend(egui::Shape::dashed_line(&[a, b], stroke, 7.0, 4.0));
                }
                Dash::Dotted => {
                    painter.extend(egui::Shape::dotted_line(&[a, b], color, 5.0, width * 0.6));
                }
            }
        }
        Swatch::Cross(color) => {
            let st = Stroke::new(2.0, color);
            painter.line_segment([c + Vec2::new(-h, -h), c + Vec2::new(h, h)], st);
            painter.line_segment([c + Vec2::new(-h, h), c + Vec2::new(h, -h)], st);
        }
        Swatch::Circle(color) => {
            painter.circle_stroke(c, h, Stroke::new(1.8, color));
        }
        Swatch::Square(color) => {
            painter.rect_filled(Rect::from_center_size(c, Vec2::splat(2.0 * h)), 0.0, color);
        }
        Swatch::Dot(color) => {
            painter.circle_filled(c, h, color);
        }
    }
}

/// The legend of a set of solid curves: one [`Swatch::Line`] entry per `(label, colour)`, at
/// the views' line width `width`.
pub fn line_legend_ui<'a>(
    ui: &mut egui::Ui,
    curves: impl IntoIterator<Item = (&'a str, egui::Color32)>,
    width: f32,
) {
    let entries: Vec<Entry> = curves
        .into_iter()
        .map(|(label, color)| {
            Entry::new(
                Swatch::Line {
                    color,
                    width,
                    dash: Dash::Solid,
                },
                label,
            )
        })
        .collect();
    legend_ui(ui, &entries);
}

/// Draws the entries in rows that wrap between entries (never inside one).
pub fn legend_ui(ui: &mut egui::Ui, entries: &[Entry]) {
    legend_row(ui, entries, |_| {});
}

/// [`legend_ui`] after `lead` (buttons, say) in the same wrapping row.
pub fn legend_row(ui: &mut egui::Ui, entries: &[Entry], lead: impl FnOnce(&mut egui::Ui)) {
    ui.horizontal_wrapped(|ui| {
        lead(ui);
        let h = ui.text_style_height(&egui::TextStyle::Body);
        let gap = ui.spacing().item_spacing.x;
        let right = ui.max_rect().right();
        for (k, e) in entries.iter().enumerate() {
            let galley = egui::WidgetText::from(e.label.as_str()).into_galley(
                ui,
                Some(egui::TextWrapMode::Extend),
                f32::INFINITY,
                egui::TextStyle::Body,
            );
            let width = 2.2 * h + gap + galley.size().x;
            // Space between entries only inside a row: a trailing space would widen the ui.
            if k > 0 || ui.cursor().min.x > ui.max_rect().left() + 0.5 {
                if ui.cursor().min.x + 0.6 * h + gap + width > right {
                    ui.end_row();
                } else {
                    ui.add_space(h * 0.6);
                }
            }
            let (r, _) = ui.allocate_exact_size(Vec2::new(2.2 * h, h), Sense::hover());
            paint_swatch(ui.painter(), r, e.swatch);
            ui.add(egui::Label::new(galley));
        }
    });
}
