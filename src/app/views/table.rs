//! Responsive tables: a striped [`egui::Grid`] where its columns fit the width, and otherwise
//! one wrapped paragraph per row ("name: header value · header value …"), so that a
//! narrow window (1024 points wide with the design panel open, Presentation mode) never cuts a
//! column off. Widths are measured with the body font before anything is drawn.

/// One cell: its text (may hold line breaks) and, for a row's name, its series colour.
#[derive(Clone, Debug, PartialEq)]
pub struct Cell {
    /// The text.
    pub text: String,
    /// The colour of a row name (a series in a plot), `None` for the text colour.
    pub color: Option<egui::Color32>,
}

impl Cell {
    /// A plain cell.
    pub fn text(text: impl Into<String>) -> Self {
        Self {
            text: text.into(),
            color: None,
        }
    }

    /// A cell in a series colour.
    pub fn colored(color: egui::Color32, text: impl Into<String>) -> Self {
        Self {
            text: text.into(),
            color: Some(color),
        }
    }
}

/// The width (points) the grid form of the table needs: the widest cell of each column
/// (headers strong, the same face), the gaps between columns, and a 4 % margin.
pub fn grid_width(ui: &egui::Ui, headers: &[&str], rows: &[Vec<Cell>]) -> f32 {
    let mut cols: Vec<f32> = headers
        .iter()
        .map(|h| super::body_text_width(ui, h))
        .collect();
    for row in rows {
        for (j, c) in row.iter().enumerate() {
            let w = super::body_text_width(ui, &c.text);
            match cols.get_mut(j) {
                Some(x) => *x = x.max(w),
                None => cols.push(w),
            }
        }
    }
    let gaps = ui.spacing().item_spacing.x * cols.len().saturating_sub(1) as f32;
    1.04 * (cols.iter().sum::<f32>() + gaps)
}

/// Whether the table is drawn as a grid at the ui's available width.
pub fn fits(ui: &egui::Ui, headers: &[&str], rows: &[Vec<Cell>]) -> bool {
    grid_width(ui, headers, rows) <= ui.available_width()
}

/// About how many text lines the table takes as [`table_ui`] draws it: its header's lines
/// and a line per row as a grid, two lines per row as paragraphs (a narrow window).
pub fn lines(ui: &egui::Ui, headers: &[&str], rows: &[Vec<Cell>]) -> usize {
    if fits(ui, headers, rows) {
        let header = headers.iter().map(|h| h.lines().count()).max().unwrap_or(1);
        header + rows.len()
    } else {
        2 * rows.len()
    }
}

fn cell_label(ui: &mut egui::Ui, c: &Cell, text: &str) {
    match c.color {
        Some(color) => ui.colored_label(color, text),
        None => ui.label(text),
    };
}

/// Draws the table: a striped grid with `headers` (strong) as its first row where it fits
/// ([`fits`]), otherwise one paragraph per row that wraps at the width: its first `lead`
/// cells (what names the row), then "header value" for the others, separated by " · " (a
/// line break within a value becomes ", ").
pub fn table_ui(ui: &mut egui::Ui, id: &str, headers: &[&str], rows: &[Vec<Cell>], lead: usize) {
    if fits(ui, headers, rows) {
        egui::Grid::new(id)
            .striped(true)
            .num_columns(headers.len())
            .show(ui, |ui| {
                for h in headers {
                    ui.strong(*h);
                }
                ui.end_row();
                for row in rows {
                    for c in row {
                        cell_label(ui, c, &c.text);
                    }
                    ui.end_row();
                }
            });
        return;
    }
    for (k, row) in rows.iter().enumerate() {
        if k > 0 {
            ui.separator();
        }
        let job = paragraph(ui.style(), headers, row, lead);
        ui.add(egui::Label::new(job).wrap());
    }
}

/// One row as a paragraph: the first `lead` cells strong (in their colours), then each other
/// cell after its header (weak), " · " between them.
fn paragraph(
    style: &egui::Style,
    headers: &[&str],
    row: &[Cell],
    lead: usize,
) -> egui::text::LayoutJob {
    let words = |t: &str| t.split_whitespace().collect::<Vec<_>>().join(" ");
    let value_line = |t: &str| t.lines().map(words).collect::<Vec<_>>().join(", ");
    let mut job = egui::text::LayoutJob::default();
    let mut add = |t: egui::RichText| {
        t.append_to(
            &mut job,
            style,
            egui::FontSelection::Default,
            egui::Align::Center,
        );
    };
    let lead = lead.clamp(1, row.len().max(1));
    for (j, c) in row.iter().enumerate() {
        let mut value = egui::RichText::new(value_line(&c.text));
        if let Some(color) = c.color {
            value = value.color(color);
        }
        if j < lead {
            add(value.strong());
            add(egui::RichText::new(if j + 1 == lead { ": " } else { " " }));
            continue;
        }
        if j > lead {
            add(egui::RichText::new(" · "));
        }
        if let Some(h) = headers.get(j) {
            add(egui::RichText::new(format!("{} ", words(h))).weak());
        }
        add(value);
    }
    job
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rows() -> Vec<Vec<Cell>> {
        vec![
            vec![
                Cell::colored(egui::Color32::RED, "classical"),
                Cell::text("22.24 dB\nat 2.94 rad/s"),
            ],
            vec![Cell::text("model following"), Cell::text("unbounded")],
        ]
    }

    /// The grid form needs the widest cell of each column: wider than either column alone,
    /// and a line break counts its longer line only.
    #[test]
    fn grid_width_adds_the_widest_cell_of_each_column() {
        let ctx = egui::Context::default();
        let mut checked = false;
        let mut out = ctx.run_ui(egui::RawInput::default(), |ui| {
            let headers = ["loop", "gain margin"];
            let w = grid_width(ui, &headers, &rows());
            let first = super::super::body_text_width(ui, "model following");
            let second = super::super::body_text_width(ui, "at 2.94 rad/s");
            let gap = ui.spacing().item_spacing.x;
            assert!((w - 1.04 * (first + second + gap)).abs() < 0.5, "{w}");
            checked = true;
        });
        out.textures_delta.clear();
        assert!(checked);
    }

    /// The narrow form names every value after its header, on one paragraph per row.
    #[test]
    fn a_row_reads_as_a_paragraph() {
        let job = paragraph(
            &egui::Style::default(),
            &["loop", "gain margin"],
            &rows()[0],
            1,
        );
        assert_eq!(job.text, "classical: gain margin 22.24 dB, at 2.94 rad/s");
        assert_eq!(job.sections[0].format.color, egui::Color32::RED);
        let headers = ["loop", "input", "delay\nmargin"];
        let row = [
            Cell::text("classical"),
            Cell::text("δE"),
            Cell::text("0.3 s"),
        ];
        let job = paragraph(&egui::Style::default(), &headers, &row, 2);
        assert_eq!(job.text, "classical δE: delay margin 0.3 s");
    }
}
