//! Dot panels: named values, each with a min–max whisker, on one shared
//! horizontal axis (Figs. 7–8: values at s₀).

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

use super::{
    Axis, DrawResult, MIN_PT, TICK_PT, Unit, em_px, format_seconds, light_mesh, mark, panel_chart,
    pixels, pt, range_of, rgb, text, text_px, ticked, trimmed,
};
use crate::report::figures::palette::{Marker, Style};

/// One row of a dot panel: a value with a min–max whisker.
pub(crate) struct DotRow {
    pub(crate) label: String,
    pub(crate) style: Style,
    pub(crate) mean: f64,
    pub(crate) lo: f64,
    pub(crate) hi: f64,
}

/// Named values on a common horizontal axis (Figs. 7–8: values at s₀).
pub(crate) struct DotPanel {
    pub(crate) title: String,
    pub(crate) x: Axis,
    pub(crate) rows: Vec<DotRow>,
}

impl DotPanel {
    /// Pixels a panel needs for its rows (each a value label over a dot),
    /// caption and x axis.
    pub(crate) fn needed_height(&self) -> u32 {
        let row = 1.9 * em_px(pt(MIN_PT));
        (self.rows.len() as f64 * row + 9.0 * em_px(pt(TICK_PT))) as u32
    }
}

/// Draws a dot panel into `area`, the first row at the top.
pub(crate) fn draw_dot_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &DotPanel,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let n = p.rows.len();
    // Plot space: log₁₀ of the values on a log axis.
    let t = |v: f64| p.x.t(v).unwrap_or(f64::NAN);
    let (x0, x1) = range_of(
        p.rows.iter().flat_map(|r| [t(r.lo), t(r.hi), t(r.mean)]),
        p.x.log,
    );
    let span = x1 - x0;
    let (x0, x1) = (x0 - 0.05 * span, x1 + 0.3 * span);
    let (w, _) = area.dim_in_pixel();
    let labw = p
        .rows
        .iter()
        .map(|r| r.label.chars().count())
        .max()
        .unwrap_or(10);
    let y_px = text_px(labw, pt(TICK_PT)) + 24;
    let xt = p.x.ticks_max(x0, x1, (w.saturating_sub(y_px + 40) / 95) as usize);
    let mut chart = panel_chart(
        area,
        &p.title,
        y_px,
        true,
        ticked(x0..x1, xt),
        ticked(-0.5..n as f64 - 0.5, (0..n).map(|i| i as f64).collect()),
    )?;
    let xa = p.x.clone();
    let fx = move |v: &f64| xa.label(*v);
    let labels: Vec<String> = p.rows.iter().map(|r| r.label.clone()).collect();
    let fy = move |v: &f64| {
        let i = v.round();
        if (v - i).abs() < 1e-6 && i >= 0.0 {
            labels.get(n - 1 - i as usize).cloned().unwrap_or_default()
        } else {
            String::new()
        }
    };
    light_mesh(&mut chart)
        .x_desc(p.x.desc.as_str())
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .draw()?;
    let px = pixels(&chart, area);
    for (i, r) in p.rows.iter().enumerate() {
        let y = (n - 1 - i) as f64;
        let c = rgb(&r.style).stroke_width(2);
        let (a, b) = (px(t(r.lo), y), px(t(r.hi), y));
        area.draw(&PathElement::new(vec![a, b], c))?;
        area.draw(&PathElement::new(vec![(a.0, a.1 - 7), (a.0, a.1 + 7)], c))?;
        area.draw(&PathElement::new(vec![(b.0, b.1 - 7), (b.0, b.1 + 7)], c))?;
        let m = if r.style.marker == Marker::None {
            r.style.marked(Marker::Circle)
        } else {
            r.style
        };
        mark(area, px(t(r.mean), y), &m, 8)?;
        // The value right of the whisker, so rows sit close.
        let value = text(pt(MIN_PT), &BLACK, HPos::Left, VPos::Center);
        let at = (b.0.max(px(t(r.mean), y).0) + 12, b.1);
        let text = if p.x.unit == Unit::Seconds {
            format_seconds(r.mean)
        } else {
            trimmed(r.mean)
        };
        area.draw(&Text::new(text, at, value))?;
    }
    Ok(())
}
