//! The plotting engine of the figures (plotters, embedded DejaVu Sans), one
//! file per kind of thing it draws:
//!
//! - [`strokes`]: lines in a style's dash and markers — every
//!   line, legend sample and marker goes through [`stroke`] and [`mark`], so
//!   a legend sample shows the series' real dash and marker;
//! - [`axis`]: ticks and tick labels (linear, log, integer, seconds,
//!   percent); a log axis plots log₁₀ of the values on a linear axis whose
//!   ticks are labelled with the values;
//! - [`lines`]: line panels with bands or error bars, reference lines, dots;
//! - [`dots`]: dot panels (named values with whiskers on one axis);
//! - [`legend`]: one shared legend per figure, below the panels;
//! - [`figure`]: panels in a grid across a print width, under one title,
//!   with that legend;
//! - [`bars`]: grouped quantile markers (Fig. 9);
//! - [`heatmap`]: probability tables with a colour bar (Fig. 4).
//!
//! This file holds what they share — the title strip, text styles, the
//! panel chart and its light grid, pixel coordinates — and [`render`],
//! which writes a [`Plot`] to PNG and SVG atomically.

mod axis;
mod bars;
mod dots;
mod figure;
mod heatmap;
mod legend;
mod lines;
mod strokes;

pub(crate) use axis::*;
pub(crate) use bars::*;
pub(crate) use dots::*;
pub(crate) use figure::*;
pub(crate) use heatmap::*;
pub(crate) use legend::*;
pub(crate) use lines::*;
pub(crate) use strokes::*;

use std::path::Path;
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::FigureNote;
use super::palette::Style;
use crate::fsio::write_atomic;
use crate::{Error, Result};

/// The font family every text element uses (DejaVu Sans, embedded).
pub(crate) const FONT: &str = "sans-serif";

/// The print width a figure is drawn for: a single column (3.5 in) or a
/// page (7 in). The SVG states it (`width="7in"`), the PNG is drawn at
/// [`PX_PER_IN`], and every text is at least [`MIN_PT`] points at that width.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Width {
    Single,
    Double,
}

impl Width {
    pub(crate) fn inches(self) -> f64 {
        match self {
            Width::Single => 3.5,
            Width::Double => 7.0,
        }
    }

    /// The figure's width in pixels.
    pub(crate) fn px(self) -> u32 {
        (self.inches() * PX_PER_IN).round() as u32
    }
}

/// Pixels per inch at print width (PNG resolution; SVG user units).
pub(crate) const PX_PER_IN: f64 = 200.0;
/// The smallest text a figure holds, in points at its print width.
pub(crate) const MIN_PT: f64 = 7.0;
/// plotters draws text asked for at size s with an em of s / 1.24 pixels
/// (the SVG's `font-size`).
const PLOTTERS_EM: f64 = 1.24;

/// The size to ask plotters for text `points` high at print width.
pub(crate) fn pt(points: f64) -> u32 {
    (points.max(MIN_PT) * PX_PER_IN / 72.0 * PLOTTERS_EM).ceil() as u32
}

/// The em, in pixels, of text asked for at plotters size `size`.
pub(crate) fn em_px(size: u32) -> f64 {
    size as f64 / PLOTTERS_EM
}

/// About how many pixels `chars` characters of text at plotters size
/// `size` take (DejaVu Sans averages 0.6 em per character).
pub(crate) fn text_px(chars: usize, size: u32) -> u32 {
    (chars as f64 * 0.6 * em_px(size)).ceil() as u32
}

/// Text sizes at print width, points.
pub(crate) const TITLE_PT: f64 = 9.0;
pub(crate) const CAPTION_PT: f64 = 8.0;
pub(crate) const DESC_PT: f64 = 7.5;
pub(crate) const TICK_PT: f64 = 7.0;

pub(crate) type DrawResult = std::result::Result<(), Box<dyn std::error::Error>>;
type DrawError = Box<dyn std::error::Error>;

/// A figure that draws itself on any plotters backend.
pub(crate) trait Plot {
    /// The print width; `size().0` is its pixels.
    fn width(&self) -> Width;
    /// Pixels, the width's first.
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

/// Draws `plot` into `out/<name>.png` and `out/<name>.svg`, each atomically;
/// the SVG states the print width and height in inches.
pub(crate) fn render(out: &Path, name: &str, plot: &impl Plot) -> Result<FigureNote> {
    let size = plot.size();
    let err = |e: DrawError| Error::Figure {
        name: name.to_string(),
        message: e.to_string(),
    };
    if size.0 != plot.width().px() {
        return Err(err(format!(
            "drawn {} px wide, not the {} px of its {} in",
            size.0,
            plot.width().px(),
            plot.width().inches()
        )
        .into()));
    }
    let png = out.join(format!("{name}.png"));
    let tmp = crate::fsio::temp_sibling(&png);
    {
        let root = BitMapBackend::new(&tmp, size).into_drawing_area();
        if let Err(e) = paint(&root, plot) {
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
        paint(&root, plot).map_err(err)?;
    }
    let svg = in_inches(&svg, size).map_err(|m| err(m.into()))?;
    write_atomic(&out.join(format!("{name}.svg")), svg.as_bytes())?;
    Ok(FigureNote::Written(name.to_string()))
}

/// The SVG with its width and height in inches at [`PX_PER_IN`] (the
/// viewBox keeps the pixels).
fn in_inches(svg: &str, (w, h): (u32, u32)) -> std::result::Result<String, String> {
    let px = format!("<svg width=\"{w}\" height=\"{h}\"");
    if !svg.starts_with(&px) {
        return Err(format!("the SVG does not start with {px}"));
    }
    let inches = |v: u32| {
        let s = format!("{:.4}", v as f64 / PX_PER_IN);
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    };
    Ok(format!(
        "<svg width=\"{}in\" height=\"{}in\"{}",
        inches(w),
        inches(h),
        &svg[px.len()..]
    ))
}

/// White background, the plot, then the backend's flush.
fn paint<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, plot: &impl Plot) -> DrawResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    plot.draw(root)?;
    root.present()?;
    Ok(())
}

// ---------------------------------------------------------------- shared

/// Text of `size` px in `color`, anchored at `h`, `v`.
pub(crate) fn text<'a>(size: u32, color: &'a RGBColor, h: HPos, v: VPos) -> TextStyle<'a> {
    TextStyle::from((FONT, size))
        .color(color)
        .pos(Pos::new(h, v))
}

/// The lines of `title` wrapped to `w` pixels at plotters size `size`.
pub(crate) fn title_lines(title: &str, w: u32, size: u32) -> Vec<String> {
    let per_line = (w.saturating_sub(40) as f64 / (0.6 * em_px(size))).max(10.0) as usize;
    wrap(title, per_line)
}

/// Height of the title strip of `title` across `w` pixels.
pub(crate) fn title_height(title: &str, w: u32) -> u32 {
    let size = pt(TITLE_PT);
    let lines = title_lines(title, w, size).len() as f64;
    (lines * 1.3 * em_px(size) + 0.9 * em_px(size)).ceil() as u32
}

/// Draws `title` centred in a strip across the top of `root`, wrapped to
/// its width, and returns the area below it.
pub(crate) fn title_strip<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
) -> std::result::Result<DrawingArea<DB, Shift>, DrawError>
where
    DB::ErrorType: 'static,
{
    let (w, _) = root.dim_in_pixel();
    let size = pt(TITLE_PT);
    let h = title_height(title, w);
    let (top, body) = root.split_vertically(h);
    let line_h = 1.3 * em_px(size);
    for (i, l) in title_lines(title, w, size).iter().enumerate() {
        let y = 0.45 * em_px(size) + line_h * (i as f64 + 0.5);
        top.draw(&Text::new(
            l.clone(),
            (w as i32 / 2, y.round() as i32),
            text(size, &BLACK, HPos::Center, VPos::Center),
        ))?;
    }
    Ok(body)
}

/// A chart on plot-space axes with the ticks of [`Ticked`].
pub(crate) type TickedChart<'a, DB> = ChartContext<'a, DB, Cartesian2d<Ticked, Ticked>>;

/// The chart of a line or dot panel: its title as caption, the margins the
/// panels share, and a y label area `y_label_px` wide.
pub(crate) fn panel_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    title: &str,
    y_label_px: u32,
    x_desc: bool,
    x: Ticked,
    y: Ticked,
) -> std::result::Result<TickedChart<'a, DB>, DrawError>
where
    DB::ErrorType: 'static,
{
    let tick = em_px(pt(TICK_PT));
    let desc = if x_desc { em_px(pt(DESC_PT)) } else { 0.0 };
    Ok(ChartBuilder::on(area)
        .caption(title, (FONT, pt(CAPTION_PT)))
        .margin(10)
        .margin_right(24)
        .x_label_area_size((1.5 * tick + 1.6 * desc + 12.0) as u32)
        .y_label_area_size(y_label_px)
        .build_cartesian_2d(x, y)?)
}

/// A chart's mesh with the light grid every panel uses (faint major lines,
/// no minor ones), tick labels and axis titles at their print sizes.
pub(crate) fn light_mesh<'a, 'b, DB: DrawingBackend>(
    chart: &'b mut TickedChart<'a, DB>,
) -> plotters::chart::MeshStyle<'a, 'b, Ticked, Ticked, DB> {
    let mut mesh = chart.configure_mesh();
    mesh.label_style((FONT, pt(TICK_PT)))
        .axis_desc_style((FONT, pt(DESC_PT)))
        .bold_line_style(BLACK.mix(0.12))
        .light_line_style(WHITE.mix(0.0));
    mesh
}

/// The y label area, pixels, for tick labels of at most `chars` characters
/// (and the axis title, if the panel draws it).
pub(crate) fn y_label_px(chars: usize, desc: bool) -> u32 {
    let desc = if desc { 1.6 * em_px(pt(DESC_PT)) } else { 0.0 };
    text_px(chars, pt(TICK_PT)) + desc as u32 + 18
}

/// Maps plot-space (x, y) of `chart` to pixels of `area`, the chart's
/// drawing area (what [`stroke`] and [`mark`] take).
pub(crate) fn pixels<'c, DB: DrawingBackend>(
    chart: &'c TickedChart<'_, DB>,
    area: &DrawingArea<DB, Shift>,
) -> impl Fn(f64, f64) -> (i32, i32) + 'c {
    let base = area.get_base_pixel();
    move |x, y| {
        let (a, b) = chart.backend_coord(&(x, y));
        (a - base.0, b - base.1)
    }
}
