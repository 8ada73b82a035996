//! The plotting engine of the figures (plotters, embedded DejaVu Sans), one
//! file per kind of thing it draws:
//!
//! - [`strokes`]: lines in a style's dash, markers, bar patches — every
//!   line, legend sample and marker goes through [`stroke`] and [`mark`], so
//!   a legend sample shows the series' real dash and marker;
//! - [`axis`]: ticks and tick labels (linear, log, integer, seconds,
//!   percent); a log axis plots log₁₀ of the values on a linear axis whose
//!   ticks are labelled with the values;
//! - [`lines`]: line panels with bands or error bars, reference lines, dots;
//! - [`dots`]: dot panels (named values with whiskers on one axis);
//! - [`legend`]: one shared legend per figure, outside the panels;
//! - [`figure`]: panels in a grid under one title with that legend;
//! - [`bars`]: grouped bars (Fig. 9);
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
/// Pixel size of one line panel.
pub(crate) const PANEL: (u32, u32) = (900, 620);
/// Height of a figure's title strip.
const TITLE_H: u32 = 56;

pub(crate) type DrawResult = std::result::Result<(), Box<dyn std::error::Error>>;
type DrawError = Box<dyn std::error::Error>;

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
    let err = |e: DrawError| Error::Figure {
        name: name.to_string(),
        message: e.to_string(),
    };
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
    write_atomic(&out.join(format!("{name}.svg")), svg.as_bytes())?;
    Ok(FigureNote::Written(name.to_string()))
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

/// Draws `title` centred in a strip across the top of `root` (`size` px
/// text) and returns the area below it.
pub(crate) fn title_strip<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    size: u32,
) -> std::result::Result<DrawingArea<DB, Shift>, DrawError>
where
    DB::ErrorType: 'static,
{
    let (top, body) = root.split_vertically(TITLE_H);
    let (w, _) = top.dim_in_pixel();
    top.draw(&Text::new(
        title.to_string(),
        (w as i32 / 2, TITLE_H as i32 / 2),
        text(size, &BLACK, HPos::Center, VPos::Center),
    ))?;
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
    x: Ticked,
    y: Ticked,
) -> std::result::Result<TickedChart<'a, DB>, DrawError>
where
    DB::ErrorType: 'static,
{
    Ok(ChartBuilder::on(area)
        .caption(title, (FONT, 24))
        .margin(12)
        .margin_right(28)
        .x_label_area_size(62)
        .y_label_area_size(y_label_px)
        .build_cartesian_2d(x, y)?)
}

/// A chart's mesh with the light grid every panel uses (faint major lines,
/// no minor ones), tick labels of `label` px and axis titles of `desc` px.
pub(crate) fn light_mesh<'a, 'b, DB: DrawingBackend>(
    chart: &'b mut TickedChart<'a, DB>,
    label: u32,
    desc: u32,
) -> plotters::chart::MeshStyle<'a, 'b, Ticked, Ticked, DB> {
    let mut mesh = chart.configure_mesh();
    mesh.label_style((FONT, label))
        .axis_desc_style((FONT, desc))
        .bold_line_style(BLACK.mix(0.12))
        .light_line_style(WHITE.mix(0.0));
    mesh
}

/// Maps plot-space (x, y) of `chart` to pixels of `area`, the chart's
/// drawing area (what [`stroke`], [`mark`] and [`patch`] take).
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
