//! Drawing helpers and panel types for the figures (plotters, embedded
//! DejaVu Sans): line panels with bands or error bars, dot panels, bars,
//! heatmaps, one shared legend per figure outside the panels, and rendering
//! to PNG and SVG atomically. Every line, legend sample and marker goes
//! through [`stroke`] and [`mark`], so a legend sample shows the series'
//! real dash and marker. A log axis is drawn by plotting log₁₀ of the
//! values on a linear axis whose ticks are labelled with the values.

use std::path::Path;
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::coord::ranged1d::SegmentValue;
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::FigureNote;
use super::palette::{Dash, Marker, Style};
use crate::fsio::write_atomic;
use crate::{Error, Result};

/// The font family every text element uses (DejaVu Sans, embedded).
pub(crate) const FONT: &str = "sans-serif";
/// Pixel size of one line panel.
pub(crate) const PANEL: (u32, u32) = (900, 620);
/// Height of a figure's title strip.
const TITLE_H: u32 = 56;
/// Legend text size and row height.
const LEGEND_FONT: u32 = 18;
const LEGEND_ROW: i32 = 28;

pub(crate) type DrawResult = std::result::Result<(), Box<dyn std::error::Error>>;

/// A figure that draws itself on any plotters backend.
pub(crate) trait Plot {
    fn size(&self) -> (u32, u32);
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static;
}

pub(crate) fn rgb(s: &Style) -> RGBColor {
    RGBColor(s.rgb.0, s.rgb.1, s.rgb.2)
}

/// Registers DejaVu Sans as "sans-serif" once: plotters' ab_glyph text
/// needs an embedded font (no system fontconfig).
pub(crate) fn register_fonts() -> Result<()> {
    static LOADED: OnceLock<bool> = OnceLock::new();
    let loaded = *LOADED.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular()).is_ok()
            && plotters::style::register_font(FONT, FontStyle::Bold, dejavu::sans::bold()).is_ok()
    });
    if loaded {
        Ok(())
    } else {
        Err(Error::Figure {
            name: "font".into(),
            message: "the embedded DejaVu Sans did not load".into(),
        })
    }
}

/// Draws `plot` into `out/<name>.png` and `out/<name>.svg`, each atomically.
pub(crate) fn render(out: &Path, name: &str, plot: &impl Plot) -> Result<FigureNote> {
    let size = plot.size();
    let err = |e: Box<dyn std::error::Error>| Error::Figure {
        name: name.to_string(),
        message: e.to_string(),
    };
    let png = out.join(format!("{name}.png"));
    let tmp = crate::fsio::temp_sibling(&png);
    {
        let root = BitMapBackend::new(&tmp, size).into_drawing_area();
        let r: DrawResult = (|| {
            root.fill(&WHITE)?;
            plot.draw(&root)?;
            root.present()?;
            Ok(())
        })();
        if let Err(e) = r {
            let _ = std::fs::remove_file(&tmp);
            return Err(err(e));
        }
    }
    std::fs::rename(&tmp, &png).map_err(|source| Error::Io {
        path: png.clone(),
        source,
    })?;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        let r: DrawResult = (|| {
            root.fill(&WHITE)?;
            plot.draw(&root)?;
            root.present()?;
            Ok(())
        })();
        r.map_err(err)?;
    }
    write_atomic(&out.join(format!("{name}.svg")), svg.as_bytes())?;
    Ok(FigureNote::Written(name.to_string()))
}

// ---------------------------------------------------------------- strokes

/// Draws a polyline (pixel coordinates of `area`) in the style's dash.
pub(crate) fn stroke<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    pts: Vec<(i32, i32)>,
    s: &Style,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let st = rgb(s).stroke_width(s.width);
    match s.dash {
        Dash::Solid => area.draw(&PathElement::new(pts, st))?,
        Dash::Dashed => area.draw(&DashedPathElement::new(pts, 12, 7, st))?,
        Dash::Dotted => area.draw(&DashedPathElement::new(pts, 3, 6, st))?,
        Dash::None => {}
    }
    Ok(())
}

/// Draws the style's marker centred at a pixel of `area`, radius `r`.
pub(crate) fn mark<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    (x, y): (i32, i32),
    s: &Style,
    r: i32,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let c = rgb(s);
    // Markers-only series are hollow so the lines under them stay visible.
    let fill: ShapeStyle = if s.dash == Dash::None {
        c.stroke_width(2)
    } else {
        c.filled()
    };
    let line = c.stroke_width(3);
    let poly = |v: Vec<(f64, f64)>| -> Vec<(i32, i32)> {
        v.into_iter()
            .map(|(a, b)| {
                (
                    x + (a * r as f64).round() as i32,
                    y + (b * r as f64).round() as i32,
                )
            })
            .collect()
    };
    match s.marker {
        Marker::None => {}
        Marker::Circle => area.draw(&Circle::new((x, y), r, fill))?,
        Marker::Square => {
            let q = (r as f64 * 0.85) as i32;
            area.draw(&Rectangle::new([(x - q, y - q), (x + q, y + q)], fill))?
        }
        Marker::Triangle => {
            let p = poly(vec![
                (0.0, -1.15),
                (1.05, 0.75),
                (-1.05, 0.75),
                (0.0, -1.15),
            ]);
            if s.dash == Dash::None {
                area.draw(&PathElement::new(p, fill))?
            } else {
                area.draw(&Polygon::new(p, fill))?
            }
        }
        Marker::InvTriangle => {
            let p = poly(vec![
                (0.0, 1.15),
                (1.05, -0.75),
                (-1.05, -0.75),
                (0.0, 1.15),
            ]);
            if s.dash == Dash::None {
                area.draw(&PathElement::new(p, fill))?
            } else {
                area.draw(&Polygon::new(p, fill))?
            }
        }
        Marker::Diamond => {
            let p = poly(vec![
                (0.0, -1.25),
                (1.0, 0.0),
                (0.0, 1.25),
                (-1.0, 0.0),
                (0.0, -1.25),
            ]);
            if s.dash == Dash::None {
                area.draw(&PathElement::new(p, fill))?
            } else {
                area.draw(&Polygon::new(p, fill))?
            }
        }
        Marker::Cross => {
            area.draw(&PathElement::new(
                poly(vec![(-1.0, -1.0), (1.0, 1.0)]),
                line,
            ))?;
            area.draw(&PathElement::new(
                poly(vec![(-1.0, 1.0), (1.0, -1.0)]),
                line,
            ))?;
        }
        Marker::Plus => {
            area.draw(&PathElement::new(poly(vec![(-1.2, 0.0), (1.2, 0.0)]), line))?;
            area.draw(&PathElement::new(poly(vec![(0.0, -1.2), (0.0, 1.2)]), line))?;
        }
        Marker::Star => {
            for (a, b) in [(1.2, 0.0), (0.6, 1.04), (-0.6, 1.04)] {
                area.draw(&PathElement::new(poly(vec![(-a, -b), (a, b)]), line))?;
            }
        }
    }
    Ok(())
}

/// Draws a filled patch (a bar or a legend patch), hatched for a reference
/// row, with a thin outline.
pub(crate) fn patch<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    (x0, y0): (i32, i32),
    (x1, y1): (i32, i32),
    s: &Style,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let (x0, x1) = (x0.min(x1), x0.max(x1));
    let (y0, y1) = (y0.min(y1), y0.max(y1));
    let c = rgb(s);
    if s.reference {
        area.draw(&Rectangle::new([(x0, y0), (x1, y1)], WHITE.filled()))?;
        // Diagonal hatching, clipped to the rectangle by hand.
        let step = 7;
        let (w, h) = (x1 - x0, y1 - y0);
        let mut k = -h;
        while k < w {
            let (mut ax, mut ay) = (x0 + k, y1);
            let (mut bx, mut by) = (x0 + k + h, y0);
            if ax < x0 {
                ay -= x0 - ax;
                ax = x0;
            }
            if bx > x1 {
                by += bx - x1;
                bx = x1;
            }
            if ax <= bx {
                area.draw(&PathElement::new(
                    vec![(ax, ay), (bx, by)],
                    c.stroke_width(2),
                ))?;
            }
            k += step;
        }
        area.draw(&Rectangle::new([(x0, y0), (x1, y1)], c.stroke_width(2)))?;
    } else {
        area.draw(&Rectangle::new([(x0, y0), (x1, y1)], c.filled()))?;
    }
    Ok(())
}

// ---------------------------------------------------------------- axes

/// A linear f64 axis with the ticks given (plotters' own f64 axis picks
/// its ticks and formats them itself).
pub(crate) struct Ticked {
    lo: f64,
    hi: f64,
    ticks: Vec<f64>,
}

pub(crate) fn ticked(r: std::ops::Range<f64>, ticks: Vec<f64>) -> Ticked {
    Ticked {
        lo: r.start,
        hi: r.end,
        ticks,
    }
}

impl Ranged for Ticked {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        let f = (v - self.lo) / (self.hi - self.lo);
        limit.0 + (f * (limit.1 - limit.0) as f64).round() as i32
    }

    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            vec![]
        } else {
            self.ticks.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

/// How an axis' ticks are labelled.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Unit {
    /// Numbers, trailing zeros trimmed (`0.5`, `2`, `10⁴`).
    Plain,
    /// Whole numbers only (episodes, steps, sizes).
    Integer,
    /// Seconds with a unit (`10 µs`, `1 ms`, `2 s`).
    Seconds,
    /// Percent (`1 %`, `0.1 %`).
    Percent,
}

#[derive(Debug, Clone)]
pub(crate) struct Axis {
    pub(crate) desc: String,
    pub(crate) log: bool,
    pub(crate) unit: Unit,
    /// Values with a tick each (a log axis: the measured sizes); empty: nice
    /// ticks.
    pub(crate) marks: Vec<f64>,
    /// A log axis: values below are drawn at it (0 % exploitability).
    pub(crate) floor: Option<f64>,
}

impl Axis {
    pub(crate) fn new(desc: impl Into<String>, unit: Unit) -> Axis {
        Axis {
            desc: desc.into(),
            log: false,
            unit,
            marks: vec![],
            floor: None,
        }
    }
    pub(crate) fn log(desc: impl Into<String>, unit: Unit) -> Axis {
        Axis {
            log: true,
            ..Axis::new(desc, unit)
        }
    }
    pub(crate) fn with_marks(mut self, marks: Vec<f64>) -> Axis {
        self.marks = marks;
        self
    }
    pub(crate) fn with_floor(mut self, floor: f64) -> Axis {
        self.floor = Some(floor);
        self
    }
    /// A value in plot space (log₁₀ on a log axis); None if not drawable.
    pub(crate) fn t(&self, v: f64) -> Option<f64> {
        if !v.is_finite() {
            return None;
        }
        if !self.log {
            return Some(v);
        }
        let v = match self.floor {
            Some(f) => v.max(f),
            None => v,
        };
        (v > 0.0).then(|| v.log10())
    }

    /// The tick positions (plot space) for a range (plot space).
    pub(crate) fn ticks(&self, lo: f64, hi: f64) -> Vec<f64> {
        let eps = 1e-9 * (hi - lo).abs().max(1e-12);
        if self.log {
            if !self.marks.is_empty() {
                return self
                    .marks
                    .iter()
                    .filter_map(|&m| self.t(m))
                    .filter(|t| *t >= lo - eps && *t <= hi + eps)
                    .collect();
            }
            let decades: Vec<f64> = ((lo - eps).ceil() as i64..=(hi + eps).floor() as i64)
                .map(|k| k as f64)
                .collect();
            if decades.len() >= 3 {
                return decades;
            }
            let mut v = Vec::new();
            for k in (lo.floor() as i64)..=(hi.ceil() as i64) {
                for m in [1.0f64, 2.0, 5.0] {
                    let t = k as f64 + m.log10();
                    if t >= lo - eps && t <= hi + eps {
                        v.push(t);
                    }
                }
            }
            return v;
        }
        if !self.marks.is_empty() {
            return self.marks.clone();
        }
        // The 1, 2, 2.5 or 5 × 10^k step giving closest to six ticks.
        let raw = (hi - lo) / 6.0;
        let mag = 10f64.powf(raw.log10().floor());
        let mut step = [1.0, 2.0, 2.5, 5.0, 10.0]
            .iter()
            .map(|m| m * mag)
            .min_by(|a, b| {
                ((hi - lo) / a - 6.0)
                    .abs()
                    .total_cmp(&((hi - lo) / b - 6.0).abs())
            })
            .unwrap_or(mag);
        if self.unit == Unit::Integer {
            step = step.max(1.0).round();
        }
        let mut v = Vec::new();
        let mut t = (lo / step).ceil() * step;
        while t <= hi + eps {
            v.push(if t.abs() < eps { 0.0 } else { t });
            t += step;
        }
        v
    }

    /// The label of a tick at plot-space position `t`.
    pub(crate) fn label(&self, t: f64) -> String {
        let v = if self.log { 10f64.powf(t) } else { t };
        match self.unit {
            Unit::Seconds => format_seconds(v),
            Unit::Percent => format!("{} %", trimmed(v)),
            Unit::Integer => format!("{:.0}", v.round()),
            Unit::Plain if self.log && !(1e-3..1e4).contains(&v.abs()) => power(v),
            Unit::Plain => trimmed(v),
        }
    }
}

/// `v` with at most 4 significant decimals, trailing zeros trimmed.
pub(crate) fn trimmed(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return "0".into();
    }
    let digits = (3 - v.abs().log10().floor() as i64).clamp(0, 8) as usize;
    let t = format!("{v:.digits$}");
    let t = if t.contains('.') {
        t.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        t
    };
    if t == "-0" { "0".into() } else { t }
}

/// `10⁻³`, `2·10⁴`.
pub(crate) fn power(v: f64) -> String {
    const SUP: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    let k = v.abs().log10().floor();
    let m = (v / 10f64.powf(k) * 1e6).round() / 1e6;
    let exp: String = format!("{}", k as i64)
        .chars()
        .map(|c| match c {
            '-' => '⁻',
            d => SUP[d.to_digit(10).unwrap_or(0) as usize],
        })
        .collect();
    if (m - 1.0).abs() < 1e-9 {
        format!("10{exp}")
    } else {
        format!("{}·10{exp}", trimmed(m))
    }
}

pub(crate) fn format_seconds(y: f64) -> String {
    if y >= 1.0 {
        format!("{} s", trimmed(y))
    } else if y >= 1e-3 {
        format!("{} ms", trimmed(y * 1e3))
    } else if y >= 1e-6 {
        format!("{} µs", trimmed(y * 1e6))
    } else {
        format!("{} ns", trimmed(y * 1e9))
    }
}

/// A padded plot-space range of the values (two units wide if flat).
fn range_of(vals: impl Iterator<Item = f64>, log: bool) -> (f64, f64) {
    let (lo, hi) = vals
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let span = hi - lo;
    let pad = if log {
        (0.06 * span).max(0.08)
    } else {
        0.05 * span
    };
    if span <= 1e-12 * hi.abs().max(1.0) {
        let d = if log { 0.3 } else { hi.abs().max(1.0) * 0.1 };
        return (lo - d, hi + d);
    }
    (lo - pad, hi + pad)
}

// ---------------------------------------------------------------- line panels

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
        }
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
fn thread_of(label: &str) -> Option<i64> {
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

pub(crate) fn draw_line_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &LinePanel,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let tx = |v: f64| p.x.t(v);
    let ty = |v: f64| p.y.t(v);
    let xs = p
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|q| q.0))
        .chain(p.dots.iter().map(|d| d.at.0))
        .chain(p.x.marks.iter().copied())
        .filter_map(tx);
    let (x0, x1) = range_of(xs, p.x.log);
    let ys = p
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
        .chain(p.hlines.iter().map(|h| h.y))
        .chain(p.dots.iter().map(|d| d.at.1))
        .filter_map(ty);
    let (y0, y1) = range_of(ys, p.y.log);
    let xt = p.x.ticks(x0, x1);
    let yt = p.y.ticks(y0, y1);
    let ylab = yt
        .iter()
        .map(|t| p.y.label(*t).chars().count())
        .max()
        .unwrap_or(3) as u32;
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, (FONT, 24))
        .margin(12)
        .margin_right(28)
        .x_label_area_size(62)
        .y_label_area_size(60 + 10 * ylab)
        .build_cartesian_2d(ticked(x0..x1, xt), ticked(y0..y1, yt))?;
    let (xa, ya) = (p.x.clone(), p.y.clone());
    let fx = move |v: &f64| xa.label(*v);
    let fy = move |v: &f64| ya.label(*v);
    chart
        .configure_mesh()
        .x_desc(p.x.desc.as_str())
        .y_desc(p.y.desc.as_str())
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .label_style((FONT, 18))
        .axis_desc_style((FONT, 20))
        .bold_line_style(BLACK.mix(0.12))
        .light_line_style(WHITE.mix(0.0))
        .draw()?;
    let base = area.get_base_pixel();
    let px = |x: f64, y: f64| {
        let (a, b) = chart.backend_coord(&(x, y));
        (a - base.0, b - base.1)
    };
    for s in &p.series {
        if s.spread == Spread::Band && s.points.iter().any(|q| q.2 < q.3) {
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
            let text = match unit {
                Unit::Percent => format!("end {:.1} %", q.1),
                Unit::Seconds => format_seconds(q.1),
                _ => trimmed(q.1),
            };
            if let (Some(x), Some(y)) = (tx(q.0), ty(q.1)) {
                let (a, b) = px(x, y);
                let c = rgb(&s.style);
                let style = TextStyle::from((FONT, 18))
                    .color(&c)
                    .pos(Pos::new(HPos::Right, VPos::Bottom));
                area.draw(&Text::new(text, (a - 4, b - 12), style))?;
            }
        }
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

// ---------------------------------------------------------------- dot panel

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
    let (x0, x1) = (x0 - 0.05 * span, x1 + 0.05 * span);
    let xt = p.x.ticks(x0, x1);
    let labw = p
        .rows
        .iter()
        .map(|r| r.label.chars().count())
        .max()
        .unwrap_or(10) as u32;
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, (FONT, 24))
        .margin(12)
        .margin_right(28)
        .x_label_area_size(62)
        .y_label_area_size(30 + 9 * labw)
        .build_cartesian_2d(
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
    chart
        .configure_mesh()
        .x_desc(p.x.desc.as_str())
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .label_style((FONT, 17))
        .axis_desc_style((FONT, 20))
        .bold_line_style(BLACK.mix(0.12))
        .light_line_style(WHITE.mix(0.0))
        .draw()?;
    let base = area.get_base_pixel();
    let px = |x: f64, y: f64| {
        let (a, b) = chart.backend_coord(&(x, y));
        (a - base.0, b - base.1)
    };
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
        let value = TextStyle::from((FONT, 17))
            .color(&BLACK)
            .pos(Pos::new(HPos::Center, VPos::Bottom));
        let at = px(t(r.mean), y);
        let text = if p.x.unit == Unit::Seconds {
            format_seconds(r.mean)
        } else {
            trimmed(r.mean)
        };
        area.draw(&Text::new(text, (at.0, at.1 - 12), value))?;
    }
    Ok(())
}

// ---------------------------------------------------------------- figures

/// A panel of a figure.
pub(crate) enum Panel {
    Line(LinePanel),
    Dots(DotPanel),
}

/// A legend entry: a line sample (dash and marker) or a bar patch.
#[derive(Clone)]
pub(crate) struct Entry {
    pub(crate) label: String,
    pub(crate) style: Style,
    pub(crate) patch: bool,
}

/// Panels in a grid (row-major, `cols` wide) under one title, with one
/// legend for all of them in a column to the right, and notes (coinciding
/// series) under the legend.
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
}

/// Width in pixels of a legend column for these labels and notes.
fn legend_width(entries: &[Entry]) -> u32 {
    let chars = entries
        .iter()
        .map(|e| e.label.chars().count())
        .max()
        .unwrap_or(0) as u32;
    (chars * 11 + 100).clamp(260, 560)
}

/// The legend's note lines, wrapped to a column `w` pixels wide.
fn note_lines(notes: &[String], w: u32) -> Vec<String> {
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

/// Draws the legend (entries, then notes) into `area`, a column beside
/// the panels.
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
    let text = TextStyle::from((FONT, LEGEND_FONT))
        .color(&BLACK)
        .pos(Pos::new(HPos::Left, VPos::Center));
    for (i, e) in entries.iter().enumerate() {
        let y = top + LEGEND_ROW * (i / columns) as i32;
        let x = col_w * (i % columns) as i32;
        if e.patch {
            patch(area, (x + 20, y - 9), (x + 58, y + 9), &e.style)?;
        } else {
            stroke(area, vec![(x + 18, y), (x + 64, y)], &e.style)?;
            mark(area, (x + 41, y), &e.style, 6)?;
        }
        area.draw(&Text::new(e.label.clone(), (x + 74, y), text.clone()))?;
    }
    if !note_lines.is_empty() {
        let y0 = top + entries_h + 14;
        let head = TextStyle::from((FONT, 17).into_font().style(FontStyle::Bold))
            .color(&BLACK)
            .pos(Pos::new(HPos::Left, VPos::Center));
        area.draw(&Text::new("Coinciding curves".to_string(), (18, y0), head))?;
        let small = TextStyle::from((FONT, 16))
            .color(&BLACK)
            .pos(Pos::new(HPos::Left, VPos::Center));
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

impl Figure {
    /// A legend below the panels (wide grids), in this many columns; None:
    /// a column to the right.
    fn legend_below(&self) -> Option<usize> {
        (self.cols >= 3).then(|| {
            let w = self.cols as u32 * self.panel_size.0;
            (w / legend_width(&self.entries())).max(1) as usize
        })
    }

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
        let (top, body) = root.split_vertically(TITLE_H);
        let t = TextStyle::from((FONT, 28))
            .color(&BLACK)
            .pos(Pos::new(HPos::Center, VPos::Center));
        let (w, _) = top.dim_in_pixel();
        top.draw(&Text::new(
            self.title.clone(),
            (w as i32 / 2, TITLE_H as i32 / 2),
            t,
        ))?;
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

// ---------------------------------------------------------------- bars

/// One bar of Fig. 9: quantiles and mean of the decision time, seconds.
#[derive(Debug, Clone, Copy)]
pub(crate) struct BarStat {
    pub(crate) p5: f64,
    pub(crate) median: f64,
    pub(crate) p99: f64,
    pub(crate) mean: f64,
}

/// Fig. 9 data: per size, per algorithm key, the bar's statistics.
pub(crate) struct Bars {
    pub(crate) title: String,
    pub(crate) sizes: Vec<String>,
    /// (label, style) per key, in display order.
    pub(crate) keys: Vec<(String, Style)>,
    /// [size][key], None when absent.
    pub(crate) values: Vec<Vec<Option<BarStat>>>,
    pub(crate) bound_s: f64,
}

impl Bars {
    /// Pixels per bar: 42, narrower when there are many.
    fn bar_px(&self) -> u32 {
        let bars = (self.sizes.len() * self.keys.len()).max(1) as u32;
        (2200 / bars).clamp(18, 42)
    }

    fn entries(&self) -> Vec<Entry> {
        let mut e: Vec<Entry> = self
            .keys
            .iter()
            .map(|(label, style)| Entry {
                label: label.clone(),
                style: *style,
                patch: true,
            })
            .collect();
        e.push(Entry {
            label: "mean".into(),
            style: Style {
                rgb: (0, 0, 0),
                dash: Dash::None,
                marker: Marker::Diamond,
                width: 2,
                reference: true,
            },
            patch: false,
        });
        e.push(Entry {
            label: format!("paper's bound {}", format_seconds(self.bound_s)),
            style: super::palette::bound(),
            patch: false,
        });
        e
    }
}

impl Plot for Bars {
    fn size(&self) -> (u32, u32) {
        let w = self.sizes.len() as u32 * (self.keys.len() as u32 * self.bar_px() + 60) + 140;
        let w = w.max(1100);
        (w + legend_width(&self.entries()), 900)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let (top, body) = root.split_vertically(TITLE_H);
        let t = TextStyle::from((FONT, 26))
            .color(&BLACK)
            .pos(Pos::new(HPos::Center, VPos::Center));
        let (w, _) = top.dim_in_pixel();
        top.draw(&Text::new(
            self.title.clone(),
            (w as i32 / 2, TITLE_H as i32 / 2),
            t,
        ))?;
        let entries = self.entries();
        let (bw, _) = body.dim_in_pixel();
        let (area, legend) = body.split_horizontally(bw - legend_width(&entries));
        let all = self.values.iter().flatten().flatten();
        let lo = all
            .clone()
            .map(|b| b.p5.min(b.median))
            .filter(|v| *v > 0.0)
            .fold(f64::INFINITY, f64::min)
            .min(self.bound_s);
        let hi = all
            .map(|b| b.p99.max(b.mean))
            .fold(f64::NEG_INFINITY, f64::max)
            .max(self.bound_s);
        let axis = Axis::log("decision time per call (log scale)", Unit::Seconds);
        let (y0, y1) = (lo.log10() - 0.45, hi.log10() + 0.3);
        let yt = axis.ticks(y0, y1);
        let ng = self.sizes.len() as f64;
        let mut chart = ChartBuilder::on(&area)
            .margin(15)
            .x_label_area_size(60)
            .y_label_area_size(120)
            .build_cartesian_2d(
                ticked(
                    -0.5..ng - 0.5,
                    (0..self.sizes.len()).map(|i| i as f64).collect(),
                ),
                ticked(y0..y1, yt),
            )?;
        let sizes = self.sizes.clone();
        let ax = axis.clone();
        let fy = move |v: &f64| ax.label(*v);
        let fx = move |x: &f64| {
            let i = x.round();
            if (x - i).abs() < 1e-6 && i >= 0.0 {
                sizes.get(i as usize).cloned().unwrap_or_default()
            } else {
                String::new()
            }
        };
        chart
            .configure_mesh()
            .x_label_formatter(&fx)
            .y_label_formatter(&fy)
            .x_desc("swarm size")
            .y_desc("decision time per call: median, whisker p5–p99 (log scale)")
            .label_style((FONT, 20))
            .axis_desc_style((FONT, 21))
            .disable_x_mesh()
            .bold_line_style(BLACK.mix(0.12))
            .light_line_style(WHITE.mix(0.0))
            .draw()?;
        let base = area.get_base_pixel();
        let px = |x: f64, y: f64| {
            let (a, b) = chart.backend_coord(&(x, y));
            (a - base.0, b - base.1)
        };
        let nk = self.keys.len() as f64;
        let width = 0.84 / nk;
        let whisker = BLACK.stroke_width(2);
        let mean_style = entries[entries.len() - 2].style;
        for (k, (_, style)) in self.keys.iter().enumerate() {
            for (g, row) in self.values.iter().enumerate() {
                let Some(b) = row[k] else { continue };
                let x0 = g as f64 - 0.42 + k as f64 * width;
                let (xa, xb) = (x0 + 0.1 * width, x0 + 0.9 * width);
                patch(&area, px(xa, y0), px(xb, b.median.max(lo).log10()), style)?;
                let xm = (xa + xb) / 2.0;
                let (l, h) = (px(xm, b.p5.max(lo).log10()), px(xm, b.p99.log10()));
                area.draw(&PathElement::new(vec![l, h], whisker))?;
                area.draw(&PathElement::new(
                    vec![(l.0 - 6, l.1), (l.0 + 6, l.1)],
                    whisker,
                ))?;
                area.draw(&PathElement::new(
                    vec![(h.0 - 6, h.1), (h.0 + 6, h.1)],
                    whisker,
                ))?;
                mark(&area, px(xm, b.mean.max(lo).log10()), &mean_style, 6)?;
            }
        }
        let y = self.bound_s.log10();
        stroke(
            &area,
            vec![px(-0.5, y), px(ng - 0.5, y)],
            &super::palette::bound(),
        )?;
        draw_legend(&legend, &entries, &[], 1)
    }
}
/// Fig. 4 data: per thread, a jammer × target probability table.
pub(crate) struct Heatmaps {
    pub(crate) size: (u32, u32),
    pub(crate) title: String,
    /// (thread, probs[jammer][target])
    pub(crate) maps: Vec<(i64, Vec<Vec<f64>>)>,
}

/// White → dark blue ("Blues"): probability 0 → 1.
pub(crate) fn heat(p: f64) -> RGBColor {
    let p = p.clamp(0.0, 1.0);
    let (a, b) = ((247.0, 251.0, 255.0), (8.0, 48.0, 107.0));
    let mix = |x: f64, y: f64| (x + (y - x) * p).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

impl Plot for Heatmaps {
    fn size(&self) -> (u32, u32) {
        self.size
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let root = root.margin(12, 0, 0, 0).titled(&self.title, (FONT, 30))?;
        let (w, _) = root.dim_in_pixel();
        let (maps_area, bar_area) = root.split_horizontally(w.saturating_sub(170));
        let panels = maps_area.split_evenly((1, self.maps.len().max(1)));
        for (area, (thread, probs)) in panels.iter().zip(&self.maps) {
            let nj = probs.len();
            let nt = probs.first().map_or(0, Vec::len);
            let mut chart = ChartBuilder::on(area)
                .caption(
                    format!("Blue action B{thread} (Blue node {thread} is the cluster head)"),
                    (FONT, 24),
                )
                .margin(15)
                .x_label_area_size(60)
                .y_label_area_size(80)
                // A segmented 0..k range has k + 1 segments: 0..=k.
                .build_cartesian_2d(
                    (0..nt.saturating_sub(1)).into_segmented(),
                    (0..nj.saturating_sub(1)).into_segmented(),
                )?;
            chart
                .configure_mesh()
                .disable_mesh()
                .x_desc("Blue target UAV")
                .y_desc("Red jammer UAV")
                .label_style((FONT, 20))
                .axis_desc_style((FONT, 22))
                .x_label_formatter(&|v| match v {
                    SegmentValue::CenterOf(t) => format!("B{t}"),
                    _ => String::new(),
                })
                .y_label_formatter(&|v| match v {
                    SegmentValue::CenterOf(r) => format!("J{}", nj - 1 - r),
                    _ => String::new(),
                })
                .draw()?;
            for (j, row) in probs.iter().enumerate() {
                let r = nj - 1 - j;
                for (t, &p) in row.iter().enumerate() {
                    chart.draw_series(std::iter::once(Rectangle::new(
                        [
                            (SegmentValue::Exact(t), SegmentValue::Exact(r)),
                            (SegmentValue::Exact(t + 1), SegmentValue::Exact(r + 1)),
                        ],
                        heat(p).filled(),
                    )))?;
                    let text_color = if p > 0.55 { WHITE } else { BLACK };
                    let style = TextStyle::from((FONT, 24))
                        .color(&text_color)
                        .pos(Pos::new(HPos::Center, VPos::Center));
                    chart.draw_series(std::iter::once(Text::new(
                        format!("{p:.2}"),
                        (SegmentValue::CenterOf(t), SegmentValue::CenterOf(r)),
                        style,
                    )))?;
                }
            }
        }
        // Colour bar.
        let mut bar = ChartBuilder::on(&bar_area)
            .margin_top(70)
            .margin_bottom(75)
            .margin_right(15)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..1.0, 0.0..1.0)?;
        bar.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_desc("probability")
            .y_label_formatter(&|v| trimmed(*v))
            .label_style((FONT, 18))
            .axis_desc_style((FONT, 20))
            .draw()?;
        let steps = 100;
        bar.draw_series((0..steps).map(|i| {
            let (a, b) = (i as f64 / steps as f64, (i + 1) as f64 / steps as f64);
            Rectangle::new([(0.0, a), (1.0, b)], heat((a + b) / 2.0).filled())
        }))?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::{Axis, Unit, power, trimmed};

    #[test]
    fn labels_trim_and_log_ticks_are_decades() {
        assert_eq!(trimmed(500.0), "500");
        assert_eq!(trimmed(0.25), "0.25");
        assert_eq!(trimmed(-0.0), "0");
        assert_eq!(power(1e-5), "10⁻⁵");
        assert_eq!(power(2e5), "2·10⁵");
        let a = Axis::log("s", Unit::Seconds);
        assert_eq!(a.ticks(-5.2, -1.1), vec![-5.0, -4.0, -3.0, -2.0]);
        assert_eq!(a.label(-3.0), "1 ms");
        let i = Axis::new("episode", Unit::Integer);
        assert!(i.ticks(0.0, 4.0).iter().all(|t| t.fract() == 0.0));
        assert_eq!(i.label(500.0), "500");
        let m = Axis::log("M", Unit::Integer).with_marks(vec![3.0, 4.0, 20.0]);
        let labels: Vec<String> = m.ticks(0.4, 1.4).iter().map(|t| m.label(*t)).collect();
        assert_eq!(labels, ["3", "4", "20"]);
    }
}
