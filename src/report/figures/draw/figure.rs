//! Figures of panels: line and dot panels in a grid under one title, at a
//! stated print width, with one legend for all of them below the grid and
//! the coinciding series named under it.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::{
    DESC_PT, DotPanel, DrawResult, Entry, FONT, LinePanel, Plot, Width, draw_dot_panel,
    draw_legend, draw_line_panel, em_px, legend_columns, legend_height, pt, text, thread_of,
    title_height, title_strip,
};
use crate::report::figures::palette::{Dash, Style};

/// A panel of a figure.
pub(crate) enum Panel {
    Line(LinePanel),
    Dots(DotPanel),
}

/// Panels in a grid (row-major, `cols` wide) across a print width, under
/// one title, with one legend for all of them below the grid, and notes
/// (coinciding series) under the legend.
pub(crate) struct Figure {
    pub(crate) title: String,
    pub(crate) panels: Vec<Panel>,
    pub(crate) cols: usize,
    pub(crate) width: Width,
    /// A panel's height over its width.
    pub(crate) aspect: f64,
    pub(crate) notes: Vec<String>,
    /// The axis titles every panel shares, drawn once (left of the grid,
    /// below it) instead of in each panel.
    pub(crate) shared_x: Option<String>,
    pub(crate) shared_y: Option<String>,
}

/// The narrowest a panel is drawn, pixels (2.2 in).
const MIN_PANEL_W: u32 = 440;

impl Figure {
    /// Panels across a page (7 in) in as few rows as fit, the rows balanced.
    pub(crate) fn new(title: impl Into<String>, panels: Vec<Panel>) -> Figure {
        let n = panels.len().max(1);
        let mut f = Figure {
            title: title.into(),
            panels,
            cols: 1,
            width: Width::Double,
            aspect: 0.72,
            notes: vec![],
            shared_x: None,
            shared_y: None,
        };
        f.cols = f.balanced_cols(n);
        f.share_axis_titles();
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

    /// Several line panels with one x (y) axis title: the figure draws it
    /// once, the panels none.
    fn share_axis_titles(&mut self) {
        let descs: Option<Vec<(String, String)>> = self
            .panels
            .iter()
            .map(|p| match p {
                Panel::Line(l) => Some((l.x.desc.clone(), l.y.desc.clone())),
                Panel::Dots(_) => None,
            })
            .collect();
        let Some(descs) = descs.filter(|d| d.len() > 1) else {
            return;
        };
        let same = |f: fn(&(String, String)) -> &String| {
            let first = f(&descs[0]);
            descs.iter().all(|d| f(d) == first).then(|| first.clone())
        };
        self.shared_x = same(|d| &d.0);
        self.shared_y = same(|d| &d.1);
        for p in &mut self.panels {
            if let Panel::Line(l) = p {
                l.own_x_desc = self.shared_x.is_none();
                l.own_y_desc = self.shared_y.is_none();
            }
        }
    }

    /// Pixels of the strip that holds a shared axis title.
    fn strip() -> u32 {
        (2.0 * em_px(pt(DESC_PT))).ceil() as u32
    }

    fn y_strip(&self) -> u32 {
        if self.shared_y.is_some() { Self::strip() } else { 0 }
    }

    fn x_strip(&self) -> u32 {
        if self.shared_x.is_some() { Self::strip() } else { 0 }
    }

    fn balanced_cols(&self, n: usize) -> usize {
        let fit = (self.width.px() / MIN_PANEL_W).max(1) as usize;
        let rows = n.div_ceil(fit);
        n.div_ceil(rows)
    }

    /// The same figure for a single column (3.5 in).
    pub(crate) fn single(self) -> Figure {
        let n = self.panels.len().max(1);
        let mut f = Figure {
            width: Width::Single,
            ..self
        };
        f.cols = f.balanced_cols(n);
        f
    }

    /// The same figure in `cols` columns.
    pub(crate) fn in_cols(self, cols: usize) -> Figure {
        Figure { cols, ..self }
    }

    /// Pixels of one panel's width: the width shared out.
    fn panel_w(&self) -> u32 {
        (self.width.px() - self.y_strip()) / self.cols.max(1) as u32
    }

    /// Pixels of each row of panels: what its tallest dot panel needs for
    /// its rows, and at least the aspect's height where it holds a line
    /// panel.
    fn row_heights(&self) -> Vec<u32> {
        let w = self.panel_w();
        self.panels
            .chunks(self.cols.max(1))
            .map(|row| {
                let dots = row
                    .iter()
                    .map(|p| match p {
                        Panel::Dots(d) => d.needed_height(),
                        Panel::Line(_) => 0,
                    })
                    .max()
                    .unwrap_or(0);
                if row.iter().all(|p| matches!(p, Panel::Dots(_))) {
                    dots
                } else {
                    dots.max((w as f64 * self.aspect) as u32)
                }
            })
            .collect()
    }

    /// Every series, reference line and dot of the panels, once per label.
    pub(crate) fn entries(&self) -> Vec<Entry> {
        let mut out: Vec<Entry> = Vec::new();
        let mut push = |label: &str, style: Style| {
            if !out.iter().any(|e| e.label == label) {
                out.push(Entry {
                    label: label.to_string(),
                    style,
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

    fn legend_columns(&self) -> usize {
        legend_columns(&self.entries(), self.width.px())
    }
}

impl Plot for Figure {
    fn width(&self) -> Width {
        self.width
    }

    fn size(&self) -> (u32, u32) {
        let w = self.width.px();
        let grid = self.row_heights().iter().sum::<u32>() + self.x_strip();
        let legend = legend_height(&self.entries(), &self.notes, w, self.legend_columns());
        (w, title_height(&self.title, w) + grid + legend)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let body = title_strip(root, &self.title)?;
        let heights = self.row_heights();
        let grid_h: u32 = heights.iter().sum();
        let (grid, legend) = body.split_vertically(grid_h + self.x_strip());
        let (grid, x_strip) = grid.split_vertically(grid_h);
        let (y_strip, grid) = grid.split_horizontally(self.y_strip());
        let desc = pt(DESC_PT);
        if let Some(t) = &self.shared_y {
            let style = TextStyle::from((FONT, desc).into_font().transform(FontTransform::Rotate270))
                .color(&BLACK)
                .pos(Pos::new(HPos::Center, VPos::Center));
            let (w, h) = y_strip.dim_in_pixel();
            y_strip.draw(&Text::new(t.clone(), (w as i32 / 2, h as i32 / 2), style))?;
        }
        if let Some(t) = &self.shared_x {
            let (w, h) = x_strip.dim_in_pixel();
            let x = (self.y_strip() + (w - self.y_strip()) / 2) as i32;
            x_strip.draw(&Text::new(
                t.clone(),
                (x, h as i32 / 2),
                text(desc, &BLACK, HPos::Center, VPos::Center),
            ))?;
        }
        let mut cells = Vec::new();
        let mut rest = grid;
        for h in &heights {
            let (row, below) = rest.split_vertically(*h);
            cells.extend(row.split_evenly((1, self.cols.max(1))));
            rest = below;
        }
        for (a, p) in cells.iter().zip(&self.panels) {
            match p {
                Panel::Line(l) => draw_line_panel(a, l)?,
                Panel::Dots(d) => draw_dot_panel(a, d)?,
            }
        }
        draw_legend(&legend, &self.entries(), &self.notes, self.legend_columns())
    }
}
