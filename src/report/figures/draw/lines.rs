//! Line panels: series with a band or error bars, horizontal reference
//! lines and single dots on shared axes; the pairs of series that coincide.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

use super::{
    Axis, DrawResult, MIN_PT, Unit, format_seconds, light_mesh, mark, panel_chart, pixels, pt,
    range_of, rgb, stroke, text, ticked, trimmed, y_label_px,
};
use crate::report::figures::palette::{Dash, Style};

/// How a series shows its spread.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Spread {
    None,
    /// A shaded band between lo and hi.
    Band,
    /// Error bars from lo to hi at each point.
    Bars,
}

/// One line: (x, y, lo, hi) points sorted by x.
pub(crate) struct Line {
    pub(crate) label: String,
    pub(crate) style: Style,
    pub(crate) points: Vec<(f64, f64, f64, f64)>,
    pub(crate) spread: Spread,
    /// A larger marker on the last point (the value a text quotes).
    pub(crate) mark_last: bool,
    /// The last point's value printed beside it.
    pub(crate) label_last: Option<Unit>,
}

impl Line {
    pub(crate) fn plain(label: impl Into<String>, style: Style, pts: Vec<(f64, f64)>) -> Line {
        Line {
            label: label.into(),
            style,
            points: pts.into_iter().map(|(x, y)| (x, y, y, y)).collect(),
            spread: Spread::None,
            mark_last: false,
            label_last: None,
        }
    }
    pub(crate) fn band(
        label: impl Into<String>,
        style: Style,
        pts: Vec<(f64, f64, f64, f64)>,
    ) -> Line {
        Line {
            label: label.into(),
            style,
            points: pts,
            spread: Spread::Band,
            mark_last: false,
            label_last: None,
        }
    }
}

/// A horizontal reference line across the panel.
pub(crate) struct HLine {
    pub(crate) label: String,
    pub(crate) style: Style,
    pub(crate) y: f64,
}

/// Single markers (no line), e.g. where a curve reached a level for good.
pub(crate) struct Dot {
    pub(crate) label: String,
    pub(crate) style: Style,
    pub(crate) at: (f64, f64),
}

pub(crate) struct LinePanel {
    pub(crate) title: String,
    pub(crate) x: Axis,
    pub(crate) y: Axis,
    pub(crate) series: Vec<Line>,
    pub(crate) hlines: Vec<HLine>,
    pub(crate) dots: Vec<Dot>,
    /// Whether the panel titles its own axes (false: the figure titles
    /// them once for all its panels).
    pub(crate) own_x_desc: bool,
    pub(crate) own_y_desc: bool,
}

impl LinePanel {
    pub(crate) fn new(title: impl Into<String>, x: Axis, y: Axis) -> LinePanel {
        LinePanel {
            title: title.into(),
            x,
            y,
            series: vec![],
            hlines: vec![],
            dots: vec![],
            own_x_desc: true,
            own_y_desc: true,
        }
    }

    /// The padded plot-space ranges of x and y: every point, band, dot and
    /// reference line, and the x axis' marks.
    fn ranges(&self) -> ((f64, f64), (f64, f64)) {
        let tx = |v: f64| self.x.t(v);
        let ty = |v: f64| self.y.t(v);
        let xs = self
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|q| q.0))
            .chain(self.dots.iter().map(|d| d.at.0))
            .chain(self.x.marks.iter().copied())
            .filter_map(tx);
        let (x0, x1) = range_of(xs, self.x.log);
        let ys = self
            .series
            .iter()
            .flat_map(|s| {
                let spread = s.spread != Spread::None;
                s.points.iter().flat_map(move |q| {
                    if spread {
                        vec![q.1, q.2, q.3]
                    } else {
                        vec![q.1]
                    }
                })
            })
            .chain(self.hlines.iter().map(|h| h.y))
            .chain(self.dots.iter().map(|d| d.at.1))
            .filter_map(ty);
        let (y0, y1) = range_of(ys, self.y.log);
        ((x0, x1), (y0, y1))
    }

    /// Pairs of series that coincide: the same x and, at every x (or all
    /// but a few), y within 0.5 % of the panel's y span. Sentences for the
    /// legend, e.g. "M2AC-B0 = M2AC-B2 (mirror-image heads)".
    pub(crate) fn coinciding(&self) -> Vec<String> {
        // In plot space (log₁₀ on a log axis): what the reader sees.
        let y = |v: f64| self.y.t(v).unwrap_or(f64::NAN);
        let ys = self
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| y(p.1)));
        let (lo, hi) = ys
            .filter(|v| v.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| {
                (a.min(y), b.max(y))
            });
        let tol = 0.005 * (hi - lo).abs().max(1e-12);
        let threads = self
            .series
            .iter()
            .filter(|s| thread_of(&s.label).is_some())
            .count() as i64;
        let mut out = Vec::new();
        for (i, a) in self.series.iter().enumerate() {
            for b in &self.series[i + 1..] {
                if a.points.len() < 2 || a.points.len() != b.points.len() {
                    continue;
                }
                if a.points
                    .iter()
                    .zip(&b.points)
                    .any(|(p, q)| (p.0 - q.0).abs() > 1e-9)
                {
                    continue;
                }
                let n = a.points.len();
                let close = a
                    .points
                    .iter()
                    .zip(&b.points)
                    .filter(|(p, q)| (y(p.1) - y(q.1)).abs() <= tol)
                    .count();
                if close * 10 < n * 9 {
                    continue;
                }
                let why = match (thread_of(&a.label), thread_of(&b.label)) {
                    (Some(x), Some(y)) if x + y == threads - 1 => {
                        " by symmetry (mirror-image heads)"
                    }
                    _ => "",
                };
                let at = if close == n {
                    String::new()
                } else {
                    format!(", at {close} of {n} points")
                };
                out.push(format!("{} = {}{why}{at}", a.label, b.label));
            }
        }
        out
    }
}

/// The thread n of a label ending in `-B<n>` (M2AC's threads).
pub(crate) fn thread_of(label: &str) -> Option<i64> {
    label.rsplit_once("-B").and_then(|(_, n)| n.parse().ok())
}

/// Where markers go on a series of `n` points: every point when few, else
/// about ten, shifted per series so coinciding series show both markers.
fn marker_indices(n: usize, k: usize, of: usize) -> Vec<usize> {
    if n <= 25 {
        return (0..n).collect();
    }
    let step = n.div_ceil(10);
    let phase = (k * step) / of.max(1);
    let mut v: Vec<usize> = (phase..n).step_by(step).collect();
    if v.last() != Some(&(n - 1)) {
        v.push(n - 1);
    }
    v
}

/// Draws a line panel into `area`: bands under reference lines under the
/// series, the dots on top.
pub(crate) fn draw_line_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &LinePanel,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let tx = |v: f64| p.x.t(v);
    let ty = |v: f64| p.y.t(v);
    let ((x0, x1), (y0, y1)) = p.ranges();
    let (w, h) = area.dim_in_pixel();
    let yt = p.y.ticks_max(y0, y1, (h.saturating_sub(120) / 45) as usize);
    let ylab = yt
        .iter()
        .map(|t| p.y.label(*t).chars().count())
        .max()
        .unwrap_or(3);
    let y_px = y_label_px(ylab, p.own_y_desc);
    let xt = p.x.ticks_max(x0, x1, (w.saturating_sub(y_px + 40) / 95) as usize);
    let mut chart = panel_chart(
        area,
        &p.title,
        y_px,
        p.own_x_desc,
        ticked(x0..x1, xt),
        ticked(y0..y1, yt),
    )?;
    let (xa, ya) = (p.x.clone(), p.y.clone());
    let fx = move |v: &f64| xa.label(*v);
    let fy = move |v: &f64| ya.label(*v);
    let desc = |own: bool, d: &str| if own { d.to_string() } else { String::new() };
    light_mesh(&mut chart)
        .x_desc(desc(p.own_x_desc, &p.x.desc))
        .y_desc(desc(p.own_y_desc, &p.y.desc))
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .draw()?;
    let px = pixels(&chart, area);
    for s in &p.series {
        // Drawn even where it has no width (seeds that agree): the band is
        // how a reader knows the line has an interval.
        if s.spread == Spread::Band && s.points.len() > 1 {
            let upper = s.points.iter().filter_map(|q| Some(px(tx(q.0)?, ty(q.3)?)));
            let lower = s
                .points
                .iter()
                .rev()
                .filter_map(|q| Some(px(tx(q.0)?, ty(q.2)?)));
            area.draw(&Polygon::new(
                upper.chain(lower).collect::<Vec<_>>(),
                rgb(&s.style).mix(0.13).filled(),
            ))?;
        }
    }
    for h in &p.hlines {
        if let Some(y) = ty(h.y) {
            stroke(area, vec![px(x0, y), px(x1, y)], &h.style)?;
        }
    }
    let n = p.series.len();
    for (k, s) in p.series.iter().enumerate() {
        draw_series(area, &px, p, s, (k, n))?;
    }
    for d in &p.dots {
        if let (Some(x), Some(y)) = (tx(d.at.0), ty(d.at.1)) {
            let c = px(x, y);
            mark(area, c, &d.style.marked(d.style.marker), 11)?;
            let outline = Style {
                rgb: (0, 0, 0),
                dash: Dash::None,
                ..d.style
            };
            mark(area, c, &outline, 12)?;
        }
    }
    Ok(())
}

/// Draws series `s`, the `k`-th of `n` of panel `p`, through `px` (plot
/// space to pixels): its error bars, its line, its markers (shifted per
/// series, see [`marker_indices`]) and the value at its last point.
fn draw_series<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    px: &impl Fn(f64, f64) -> (i32, i32),
    p: &LinePanel,
    s: &Line,
    (k, n): (usize, usize),
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let tx = |v: f64| p.x.t(v);
    let ty = |v: f64| p.y.t(v);
    let pts: Vec<(f64, f64)> = s
        .points
        .iter()
        .filter_map(|q| Some((tx(q.0)?, ty(q.1)?)))
        .collect();
    if s.spread == Spread::Bars {
        let bar = rgb(&s.style).stroke_width(2);
        for q in &s.points {
            let (Some(x), Some(lo), Some(hi)) = (tx(q.0), ty(q.2), ty(q.3)) else {
                continue;
            };
            let (a, b) = (px(x, lo), px(x, hi));
            area.draw(&PathElement::new(vec![a, b], bar))?;
            area.draw(&PathElement::new(vec![(a.0 - 5, a.1), (a.0 + 5, a.1)], bar))?;
            area.draw(&PathElement::new(vec![(b.0 - 5, b.1), (b.0 + 5, b.1)], bar))?;
        }
    }
    stroke(area, pts.iter().map(|&(x, y)| px(x, y)).collect(), &s.style)?;
    let idx = if s.style.dash == Dash::None {
        (0..pts.len()).collect()
    } else {
        marker_indices(pts.len(), k, n)
    };
    for i in idx {
        mark(area, px(pts[i].0, pts[i].1), &s.style, 6)?;
    }
    if s.mark_last
        && let Some(&(x, y)) = pts.last()
    {
        mark(area, px(x, y), &s.style, 9)?;
    }
    if let (Some(unit), Some(q)) = (s.label_last, s.points.last()) {
        let value = match unit {
            Unit::Percent => format!("end {:.1} %", q.1),
            Unit::Seconds => format_seconds(q.1),
            _ => trimmed(q.1),
        };
        if let (Some(x), Some(y)) = (tx(q.0), ty(q.1)) {
            let (a, b) = px(x, y);
            let c = rgb(&s.style);
            let style = text(pt(MIN_PT), &c, HPos::Right, VPos::Top);
            area.draw(&Text::new(value, (a - 6, b + 12), style))?;
        }
    }
    Ok(())
}
