//! The legend of a figure: one entry per label (a line sample with the
//! series' real dash and marker, or a bar patch), then notes (coinciding
//! curves), in a column beside the panels or in rows below them.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::{DrawResult, FONT, mark, patch, stroke, text};
use crate::report::figures::palette::Style;

/// Legend text size and row height.
const LEGEND_FONT: u32 = 18;
pub(crate) const LEGEND_ROW: i32 = 28;

/// A legend entry: a line sample (dash and marker) or a bar patch.
#[derive(Clone)]
pub(crate) struct Entry {
    pub(crate) label: String,
    pub(crate) style: Style,
    pub(crate) patch: bool,
}

/// Width in pixels of a legend column for these labels and notes.
pub(crate) fn legend_width(entries: &[Entry]) -> u32 {
    let chars = entries
        .iter()
        .map(|e| e.label.chars().count())
        .max()
        .unwrap_or(0) as u32;
    (chars * 11 + 100).clamp(260, 560)
}

/// The legend's note lines, wrapped to a column `w` pixels wide.
pub(crate) fn note_lines(notes: &[String], w: u32) -> Vec<String> {
    let note_w = ((w as usize).saturating_sub(30) / 9).max(10);
    notes
        .iter()
        .flat_map(|n| wrap(&format!("• {n}"), note_w))
        .collect()
}

/// Wraps a note to lines of at most `width` characters.
fn wrap(text: &str, width: usize) -> Vec<String> {
    let mut lines = vec![String::new()];
    for w in text.split(' ') {
        let last = lines.last_mut().expect("one line");
        if !last.is_empty() && last.chars().count() + 1 + w.chars().count() > width {
            lines.push(w.to_string());
        } else {
            if !last.is_empty() {
                last.push(' ');
            }
            last.push_str(w);
        }
    }
    lines
}

/// Draws the legend (entries, then notes) into `area`, in `columns`
/// columns (1: a column beside the panels).
pub(crate) fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[Entry],
    notes: &[String],
    columns: usize,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    if entries.is_empty() && notes.is_empty() {
        return Ok(());
    }
    let (w, _) = area.dim_in_pixel();
    let w = w as i32;
    let columns = columns.max(1);
    let col_w = (w - 20) / columns as i32;
    let note_lines = note_lines(notes, w as u32);
    let top = if columns > 1 { 22 } else { 40 };
    let rows = entries.len().div_ceil(columns) as i32;
    let entries_h = LEGEND_ROW * rows;
    let notes_h = if note_lines.is_empty() {
        0
    } else {
        34 + 22 * note_lines.len() as i32
    };
    let bottom = top + entries_h + notes_h + 16;
    area.draw(&Rectangle::new(
        [(8, top - 14), (w - 10, bottom)],
        BLACK.mix(0.6).stroke_width(1),
    ))?;
    let label = text(LEGEND_FONT, &BLACK, HPos::Left, VPos::Center);
    for (i, e) in entries.iter().enumerate() {
        let y = top + LEGEND_ROW * (i / columns) as i32;
        let x = col_w * (i % columns) as i32;
        if e.patch {
            patch(area, (x + 20, y - 9), (x + 58, y + 9), &e.style)?;
        } else {
            stroke(area, vec![(x + 18, y), (x + 64, y)], &e.style)?;
            mark(area, (x + 41, y), &e.style, 6)?;
        }
        area.draw(&Text::new(e.label.clone(), (x + 74, y), label.clone()))?;
    }
    if !note_lines.is_empty() {
        let y0 = top + entries_h + 14;
        let head = TextStyle::from((FONT, 17).into_font().style(FontStyle::Bold))
            .color(&BLACK)
            .pos(Pos::new(HPos::Left, VPos::Center));
        area.draw(&Text::new("Coinciding curves".to_string(), (18, y0), head))?;
        let small = text(16, &BLACK, HPos::Left, VPos::Center);
        for (i, l) in note_lines.iter().enumerate() {
            area.draw(&Text::new(
                l.clone(),
                (18, y0 + 24 + 22 * i as i32),
                small.clone(),
            ))?;
        }
    }
    Ok(())
}
