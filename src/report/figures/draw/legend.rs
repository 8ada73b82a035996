//! The legend of a figure: one entry per label (a line sample with the
//! series' real dash and marker), then notes (coinciding curves), in rows
//! below the panels.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::{DrawResult, FONT, MIN_PT, em_px, mark, pt, stroke, text, text_px};
use crate::report::figures::palette::Style;

/// Legend text size (plotters size) and row height, pixels.
fn legend_font() -> u32 {
    pt(MIN_PT)
}
pub(crate) fn legend_row() -> u32 {
    (1.55 * em_px(legend_font())).ceil() as u32
}
/// Where a legend entry's label starts, pixels from its column's left.
const SAMPLE_W: u32 = 74;

/// A legend entry: a line sample with the series' dash and marker.
#[derive(Clone)]
pub(crate) struct Entry {
    pub(crate) label: String,
    pub(crate) style: Style,
}

/// Width in pixels of a legend entry (sample and label).
fn entry_width(e: &Entry) -> u32 {
    text_px(e.label.chars().count(), legend_font()) + SAMPLE_W + 24
}

/// The widths of the legend's columns when its entries fill `columns`
/// columns row by row: each as wide as its widest entry.
fn column_widths(entries: &[Entry], columns: usize) -> Vec<u32> {
    let columns = columns.max(1);
    (0..columns)
        .map(|j| {
            entries
                .iter()
                .skip(j)
                .step_by(columns)
                .map(entry_width)
                .max()
                .unwrap_or(0)
        })
        .collect()
}

/// The legend's note lines, wrapped to a legend `w` pixels wide.
pub(crate) fn note_lines(notes: &[String], w: u32) -> Vec<String> {
    let note_w = (w.saturating_sub(40) as f64 / (0.6 * em_px(legend_font()))).max(10.0) as usize;
    notes
        .iter()
        .flat_map(|n| wrap(&format!("• {n}"), note_w))
        .collect()
}

/// Pixels of a legend `w` wide in `columns` columns, notes included.
pub(crate) fn legend_height(entries: &[Entry], notes: &[String], w: u32, columns: usize) -> u32 {
    if entries.is_empty() && notes.is_empty() {
        return 0;
    }
    let rows = entries.len().div_ceil(columns.max(1)) as u32;
    let notes = note_lines(notes, w).len() as u32;
    let notes_h = if notes == 0 {
        0
    } else {
        legend_row() * (notes + 1) + 6
    };
    legend_row() * rows + notes_h + 30
}

/// How many legend columns fit across `w` pixels (at most one per entry).
pub(crate) fn legend_columns(entries: &[Entry], w: u32) -> usize {
    let room = w.saturating_sub(20);
    (1..=entries.len().max(1))
        .rev()
        .find(|&c| column_widths(entries, c).iter().sum::<u32>() <= room)
        .unwrap_or(1)
}

/// Wraps a note to lines of at most `width` characters.
pub(crate) fn wrap(text: &str, width: usize) -> Vec<String> {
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
/// columns.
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
    let columns = columns.max(1);
    let widths = column_widths(entries, columns);
    let lefts: Vec<i32> = widths
        .iter()
        .scan(10i32, |x, cw| {
            let left = *x;
            *x += *cw as i32;
            Some(left)
        })
        .collect();
    let note_lines = note_lines(notes, w);
    let row = legend_row() as i32;
    let top = 12 + row / 2;
    let rows = entries.len().div_ceil(columns) as i32;
    let bottom = legend_height(entries, notes, w, columns) as i32 - 6;
    area.draw(&Rectangle::new(
        [(8, 6), (w as i32 - 10, bottom)],
        BLACK.mix(0.6).stroke_width(1),
    ))?;
    let label = text(legend_font(), &BLACK, HPos::Left, VPos::Center);
    for (i, e) in entries.iter().enumerate() {
        let y = top + row * (i / columns) as i32;
        let x = lefts[i % columns];
        stroke(area, vec![(x + 14, y), (x + 62, y)], &e.style)?;
        mark(area, (x + 38, y), &e.style, 6)?;
        area.draw(&Text::new(
            e.label.clone(),
            (x + SAMPLE_W as i32, y),
            label.clone(),
        ))?;
    }
    if !note_lines.is_empty() {
        let y0 = top + row * rows + 4;
        let head = TextStyle::from((FONT, legend_font()).into_font().style(FontStyle::Bold))
            .color(&BLACK)
            .pos(Pos::new(HPos::Left, VPos::Center));
        area.draw(&Text::new("Coinciding curves".to_string(), (20, y0), head))?;
        for (i, l) in note_lines.iter().enumerate() {
            area.draw(&Text::new(
                l.clone(),
                (20, y0 + row * (i as i32 + 1)),
                label.clone(),
            ))?;
        }
    }
    Ok(())
}
