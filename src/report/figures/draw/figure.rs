//! Figures of panels: line and dot panels in a grid under one title, with
//! one legend for all of them (a column to the right, or rows below a wide
//! grid) and the coinciding series named under it.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{
    DotPanel, DrawResult, Entry, LEGEND_ROW, LinePanel, PANEL, Plot, TITLE_H, draw_dot_panel,
    draw_legend, draw_line_panel, legend_width, note_lines, thread_of, title_strip,
};
use crate::report::figures::palette::{Dash, Style};

/// A panel of a figure.
pub(crate) enum Panel {
    Line(LinePanel),
    Dots(DotPanel),
}

/// Panels in a grid (row-major, `cols` wide) under one title, with one
/// legend for all of them (a column to the right, or rows below three or
/// more columns), and notes (coinciding series) under the legend.
pub(crate) struct Figure {
    pub(crate) title: String,
    pub(crate) panels: Vec<Panel>,
    pub(crate) cols: usize,
    pub(crate) panel_size: (u32, u32),
    pub(crate) notes: Vec<String>,
}

impl Figure {
    /// Panels in a grid: one row up to four, else about square.
    pub(crate) fn new(title: impl Into<String>, panels: Vec<Panel>) -> Figure {
        let n = panels.len().max(1);
        let cols = if n <= 4 {
            n
        } else {
            (n as f64).sqrt().ceil() as usize
        };
        let mut f = Figure {
            title: title.into(),
            panels,
            cols,
            panel_size: PANEL,
            notes: vec![],
        };
        for p in &f.panels {
            if let Panel::Line(l) = p {
                let key = l.title.split(':').next().unwrap_or(&l.title);
                let prefix = if n > 1 {
                    format!("{key}: ")
                } else {
                    String::new()
                };
                f.notes
                    .extend(l.coinciding().into_iter().map(|s| format!("{prefix}{s}")));
            }
        }
        f
    }

    /// The same figure with panels of `panel_size` pixels.
    pub(crate) fn sized(self, panel_size: (u32, u32)) -> Figure {
        Figure { panel_size, ..self }
    }

    /// The same figure in `cols` columns.
    pub(crate) fn in_cols(self, cols: usize) -> Figure {
        Figure { cols, ..self }
    }

    /// Every series, reference line and dot of the panels, once per label.
    pub(crate) fn entries(&self) -> Vec<Entry> {
        let mut out: Vec<Entry> = Vec::new();
        let mut push = |label: &str, style: Style| {
            if !out.iter().any(|e| e.label == label) {
                out.push(Entry {
                    label: label.to_string(),
                    style,
                    patch: false,
                });
            }
        };
        for p in &self.panels {
            if let Panel::Line(l) = p {
                for s in &l.series {
                    push(&s.label, s.style);
                }
                for h in &l.hlines {
                    push(&h.label, h.style);
                }
                for d in &l.dots {
                    // Drawn in each learner's colour inside a black outline.
                    let outline = Style {
                        rgb: (0, 0, 0),
                        dash: Dash::None,
                        reference: true,
                        ..d.style
                    };
                    push(&d.label, outline);
                }
            }
        }
        // M2AC's threads by number, then the learners, then reference lines.
        out.sort_by_key(|e| {
            let t = thread_of(&e.label);
            (e.style.reference, t.is_none(), t.unwrap_or(0))
        });
        out
    }

    fn rows(&self) -> usize {
        self.panels.len().max(1).div_ceil(self.cols.max(1))
    }

    /// A legend below the panels (wide grids), in this many columns; None:
    /// a column to the right.
    fn legend_below(&self) -> Option<usize> {
        (self.cols >= 3).then(|| {
            let w = self.cols as u32 * self.panel_size.0;
            (w / legend_width(&self.entries())).max(1) as usize
        })
    }

    /// Pixels of a legend below the panels in `columns` columns.
    fn legend_height(&self, columns: usize) -> u32 {
        let rows = self.entries().len().div_ceil(columns) as u32;
        let w = self.cols as u32 * self.panel_size.0;
        let notes = note_lines(&self.notes, w).len() as u32;
        let notes_h = if notes == 0 { 0 } else { 34 + 22 * notes };
        40 + LEGEND_ROW as u32 * rows + notes_h
    }
}

impl Plot for Figure {
    fn size(&self) -> (u32, u32) {
        let grid = (
            self.cols as u32 * self.panel_size.0,
            TITLE_H + self.rows() as u32 * self.panel_size.1,
        );
        match self.legend_below() {
            Some(c) => (grid.0, grid.1 + self.legend_height(c)),
            None => (grid.0 + legend_width(&self.entries()), grid.1),
        }
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let body = title_strip(root, &self.title, 28)?;
        let below = self.legend_below();
        let (grid, legend) = match below {
            Some(_) => body.split_vertically(self.rows() as u32 * self.panel_size.1),
            None => body.split_horizontally(self.cols as u32 * self.panel_size.0),
        };
        let cells = grid.split_evenly((self.rows(), self.cols.max(1)));
        for (a, p) in cells.iter().zip(&self.panels) {
            match p {
                Panel::Line(l) => draw_line_panel(a, l)?,
                Panel::Dots(d) => draw_dot_panel(a, d)?,
            }
        }
        draw_legend(&legend, &self.entries(), &self.notes, below.unwrap_or(1))
    }
}
