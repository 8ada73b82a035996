//! Drawing helpers and panel types for the figures (plotters, embedded
//! DejaVu Sans): line panels with bands, heatmaps, forecast panels, bars,
//! and rendering to PNG and SVG atomically.

use std::path::Path;
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::coord::ranged1d::SegmentValue;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::FigureNote;
use crate::fsio::write_atomic;
use crate::report::algorithm_label;
use crate::store::ForecastRecord;
use crate::{Error, Result};

/// Pixel size of the one-panel figures: ≥ 1000 px wide so they read at 100 %.
pub(crate) const SIZE: (u32, u32) = (1400, 850);
/// Pixel size of the figures with side-by-side panels.
pub(crate) const WIDE: (u32, u32) = (1800, 800);
/// The font family every text element uses (DejaVu Sans, embedded).
pub(crate) const FONT: &str = "sans-serif";

pub(crate) type DrawResult = std::result::Result<(), Box<dyn std::error::Error>>;

/// A figure that draws itself on any plotters backend.
pub(crate) trait Plot {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static;
}

/// A line colour per series, colour-blind-friendly (Tableau 10).
pub(crate) const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
];

pub(crate) fn color(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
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
pub(crate) fn render(
    out: &Path,
    name: &str,
    size: (u32, u32),
    plot: &impl Plot,
) -> Result<FigureNote> {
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

/// One line with a min–max band over seeds.
pub(crate) struct Band {
    pub(crate) label: String,
    pub(crate) color: RGBColor,
    /// (x, mean, min, max), sorted by x.
    pub(crate) points: Vec<(f64, f64, f64, f64)>,
    pub(crate) dashed: bool,
}

/// A dashed horizontal reference line.
pub(crate) struct HLine {
    pub(crate) label: String,
    pub(crate) color: RGBColor,
    pub(crate) y: f64,
}

pub(crate) struct LinePanel {
    pub(crate) title: String,
    pub(crate) x_desc: String,
    pub(crate) y_desc: String,
    pub(crate) bands: Vec<Band>,
    pub(crate) hlines: Vec<HLine>,
    /// Empty space above the data for the legend, as a fraction of the
    /// data's span (the legend sits in the upper right).
    pub(crate) legend_room: f64,
    /// A logarithmic x axis (x > 0).
    pub(crate) log_x: bool,
}

pub(crate) fn padded(lo: f64, hi: f64) -> (f64, f64) {
    if !lo.is_finite() || !hi.is_finite() {
        return (0.0, 1.0);
    }
    let span = (hi - lo).abs().max(1e-9 * hi.abs().max(1.0));
    (lo - 0.06 * span, hi + 0.06 * span)
}

pub(crate) fn draw_line_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &LinePanel,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let xs = p.bands.iter().flat_map(|b| b.points.iter().map(|q| q.0));
    let (x0, x1) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
        (a.min(x), b.max(x))
    });
    let ys = p
        .bands
        .iter()
        .flat_map(|b| b.points.iter().flat_map(|q| [q.2, q.3]))
        .chain(p.hlines.iter().map(|h| h.y));
    let (y0, y1) = ys.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| {
        (a.min(y), b.max(y))
    });
    let (x0, x1) = if x0 < x1 {
        (x0, x1)
    } else {
        (x0 - 1.0, x0 + 1.0)
    };
    let (y0, y1) = padded(y0, y1);
    // Room for the legend above the data, so it hides no curve and the axis
    // shows no impossible negative values for non-negative quantities.
    let y1 = y1 + p.legend_room * (y1 - y0);
    let mut builder = ChartBuilder::on(area);
    builder
        .caption(&p.title, (FONT, 28))
        .margin(20)
        .x_label_area_size(60)
        .y_label_area_size(90);
    if p.log_x {
        let chart = builder.build_cartesian_2d((x0..x1).log_scale(), y0..y1)?;
        draw_panel_body(chart, p, x0, x1)
    } else {
        let chart = builder.build_cartesian_2d(x0..x1, y0..y1)?;
        draw_panel_body(chart, p, x0, x1)
    }
}

/// The label of a log-axis tick: `0.5`, `2`, `100` for 1, 2 or 5 × 10^k,
/// empty for the ticks between.
pub(crate) fn log_tick_label(x: f64) -> String {
    if !(x > 0.0 && x.is_finite()) {
        return String::new();
    }
    let decade = x.log10().floor();
    let mantissa = x / 10f64.powf(decade);
    let nice = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .any(|m| (mantissa - m).abs() < 1e-6 * m);
    if !nice {
        return String::new();
    }
    let digits = if decade < 0.0 { (-decade) as usize } else { 0 };
    format!("{x:.digits$}")
}

/// The bands, reference lines and legend of a line panel, on either axis kind.
fn draw_panel_body<'a, DB, X>(
    mut chart: ChartContext<'a, DB, Cartesian2d<X, plotters::coord::types::RangedCoordf64>>,
    p: &LinePanel,
    x0: f64,
    x1: f64,
) -> DrawResult
where
    DB: DrawingBackend + 'a,
    DB::ErrorType: 'static,
    X: Ranged<ValueType = f64> + plotters::coord::ranged1d::ValueFormatter<f64>,
{
    let mut mesh = chart.configure_mesh();
    mesh.x_labels(10)
        .x_desc(p.x_desc.as_str())
        .y_desc(p.y_desc.as_str())
        .label_style((FONT, 18))
        .axis_desc_style((FONT, 22))
        .light_line_style(WHITE.mix(0.0));
    // A log axis labels only 1, 2 and 5 × 10^k (its ticks crowd within a
    // decade otherwise).
    let log_label = |x: &f64| log_tick_label(*x);
    if p.log_x {
        mesh.x_label_formatter(&log_label);
    }
    mesh.draw()?;
    for b in &p.bands {
        if b.points.iter().any(|q| q.2 < q.3) {
            let upper = b.points.iter().map(|q| (q.0, q.3));
            let lower = b.points.iter().rev().map(|q| (q.0, q.2));
            chart.draw_series(std::iter::once(Polygon::new(
                upper.chain(lower).collect::<Vec<_>>(),
                b.color.mix(0.18).filled(),
            )))?;
        }
        let style = b.color.stroke_width(3);
        let pts: Vec<(f64, f64)> = b.points.iter().map(|q| (q.0, q.1)).collect();
        let legend = move |(x, y): (i32, i32)| PathElement::new(vec![(x, y), (x + 30, y)], style);
        if b.dashed {
            chart
                .draw_series(DashedLineSeries::new(pts, 12, 8, style))?
                .label(b.label.as_str())
                .legend(legend);
        } else {
            chart
                .draw_series(LineSeries::new(pts, style))?
                .label(b.label.as_str())
                .legend(legend);
        }
    }
    for h in &p.hlines {
        let style = h.color.stroke_width(2);
        chart
            .draw_series(DashedLineSeries::new(
                vec![(x0, h.y), (x1, h.y)],
                10,
                8,
                style,
            ))?
            .label(h.label.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 30, y)], style));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font((FONT, 18))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()?;
    Ok(())
}

pub(crate) struct Panels(pub(crate) Vec<LinePanel>);

impl Plot for Panels {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let areas = root.split_evenly((1, self.0.len().max(1)));
        for (a, p) in areas.iter().zip(&self.0) {
            draw_line_panel(a, p)?;
        }
        Ok(())
    }
}

/// Fig. 4 data: per thread, a jammer × target probability table.
pub(crate) struct Heatmaps {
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
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let root = root.titled(&self.title, (FONT, 30))?;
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

pub(crate) struct TitledPanels {
    pub(crate) title: String,
    pub(crate) panels: Vec<LinePanel>,
}

impl Plot for TitledPanels {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let root = root.titled(&self.title, (FONT, 30))?;
        let areas = root.split_evenly((1, self.panels.len().max(1)));
        for (a, p) in areas.iter().zip(&self.panels) {
            draw_line_panel(a, p)?;
        }
        Ok(())
    }
}

/// Fig. 6 data: per thread, the forecast rows by step.
pub(crate) struct Forecasts {
    pub(crate) title: String,
    pub(crate) per_thread: Vec<(i64, Vec<ForecastRecord>)>,
}

impl Plot for Forecasts {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let root = root.titled(&self.title, (FONT, 30))?;
        let areas = root.split_evenly((1, self.per_thread.len().max(1)));
        for (i, (area, (thread, rows))) in areas.iter().zip(&self.per_thread).enumerate() {
            let c = color(i);
            let x1 = rows.iter().map(|r| r.step).max().unwrap_or(1) as f64;
            let ys = rows.iter().flat_map(|r| {
                [
                    r.actual_mean - r.actual_std,
                    r.actual_mean + r.actual_std,
                    r.forecast,
                    r.exact,
                ]
            });
            let (y0, y1) = ys
                .filter(|y| y.is_finite())
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| {
                    (a.min(y), b.max(y))
                });
            let (y0, y1) = padded(y0, y1);
            let mut chart = ChartBuilder::on(area)
                .caption(format!("thread B{thread}"), (FONT, 24))
                .margin(15)
                .x_label_area_size(60)
                .y_label_area_size(80)
                .build_cartesian_2d(-0.5..x1 + 0.5, y0..y1)?;
            chart
                .configure_mesh()
                .x_desc("decision step t")
                .y_desc("discounted return-to-go from s_t")
                .label_style((FONT, 18))
                .axis_desc_style((FONT, 20))
                .light_line_style(WHITE.mix(0.0))
                .draw()?;
            let actual = c.stroke_width(3);
            chart
                .draw_series(LineSeries::new(
                    rows.iter().map(|r| (r.step as f64, r.actual_mean)),
                    actual,
                ))?
                .label("actual (mean ± std)")
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 30, y)], actual));
            let bar = c.stroke_width(2);
            chart.draw_series(rows.iter().flat_map(|r| {
                let (x, lo, hi) = (
                    r.step as f64,
                    r.actual_mean - r.actual_std,
                    r.actual_mean + r.actual_std,
                );
                [
                    PathElement::new(vec![(x, lo), (x, hi)], bar),
                    PathElement::new(vec![(x - 0.12, lo), (x + 0.12, lo)], bar),
                    PathElement::new(vec![(x - 0.12, hi), (x + 0.12, hi)], bar),
                ]
            }))?;
            let exact = BLACK.stroke_width(2);
            chart
                .draw_series(DashedLineSeries::new(
                    rows.iter().map(|r| (r.step as f64, r.exact)),
                    8,
                    6,
                    exact,
                ))?
                .label("exact value of the policy")
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 30, y)], exact));
            let marker = BLACK.stroke_width(2);
            chart
                .draw_series(
                    rows.iter()
                        .map(|r| Circle::new((r.step as f64, r.forecast), 8, marker)),
                )?
                .label("critic forecast V(s_t)")
                .legend(move |(x, y)| Circle::new((x + 15, y), 7, marker));
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .label_font((FONT, 18))
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .draw()?;
        }
        Ok(())
    }
}

/// Fig. 9 data: per size, per algorithm key, (mean, std) seconds.
pub(crate) struct Bars {
    pub(crate) title: String,
    pub(crate) sizes: Vec<String>,
    pub(crate) keys: Vec<String>,
    /// [size][key] → (mean s, std s), None when absent.
    pub(crate) values: Vec<Vec<Option<(f64, f64)>>>,
    pub(crate) bound_s: f64,
}

impl Plot for Bars {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let all = self.values.iter().flatten().flatten();
        let lo = all
            .clone()
            .map(|&(m, _)| m)
            .fold(f64::INFINITY, f64::min)
            .min(self.bound_s);
        let hi = all
            .map(|&(m, s)| m + s)
            .fold(f64::NEG_INFINITY, f64::max)
            .max(self.bound_s);
        let (y0, y1) = (lo / 5.0, hi * 5.0);
        let ng = self.sizes.len() as f64;
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, (FONT, 28))
            .margin(20)
            .x_label_area_size(60)
            .y_label_area_size(130)
            .build_cartesian_2d(-0.5..ng - 0.5, (y0..y1).log_scale())?;
        let sizes = self.sizes.clone();
        chart
            .configure_mesh()
            .x_labels(self.sizes.len())
            .x_label_formatter(&|x| {
                let i = x.round();
                if (x - i).abs() < 1e-6 && i >= 0.0 {
                    sizes.get(i as usize).cloned().unwrap_or_default()
                } else {
                    String::new()
                }
            })
            .y_label_formatter(&|y| format_seconds(*y))
            .x_desc("swarm size")
            .y_desc("decision time per call (s, log scale)")
            .label_style((FONT, 20))
            .axis_desc_style((FONT, 22))
            .disable_x_mesh()
            .draw()?;
        let nk = self.keys.len() as f64;
        let width = 0.8 / nk;
        for (k, key) in self.keys.iter().enumerate() {
            let c = color(k);
            let mut first = true;
            for (g, row) in self.values.iter().enumerate() {
                let Some((m, s)) = row[k] else { continue };
                let x0 = g as f64 - 0.4 + k as f64 * width;
                let (xa, xb) = (x0 + 0.1 * width, x0 + 0.9 * width);
                let series = chart.draw_series(std::iter::once(Rectangle::new(
                    [(xa, y0), (xb, m)],
                    c.filled(),
                )))?;
                if first {
                    series.label(algorithm_label(key)).legend(move |(x, y)| {
                        Rectangle::new([(x, y - 8), (x + 20, y + 8)], c.filled())
                    });
                    first = false;
                }
                let xm = (xa + xb) / 2.0;
                let (lo, hi) = ((m - s).max(y0 * 1.01), m + s);
                let bar = BLACK.stroke_width(2);
                chart.draw_series([
                    PathElement::new(vec![(xm, lo), (xm, hi)], bar),
                    PathElement::new(vec![(xm - width * 0.2, hi), (xm + width * 0.2, hi)], bar),
                    PathElement::new(vec![(xm - width * 0.2, lo), (xm + width * 0.2, lo)], bar),
                ])?;
            }
        }
        let bound = RGBColor(214, 39, 40).stroke_width(3);
        chart
            .draw_series(DashedLineSeries::new(
                vec![(-0.5, self.bound_s), (ng - 0.5, self.bound_s)],
                14,
                8,
                bound,
            ))?
            .label(format!("paper's bound {} s", self.bound_s))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 30, y)], bound));
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .label_font((FONT, 18))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()?;
        Ok(())
    }
}

pub(crate) fn format_seconds(y: f64) -> String {
    let trim = |v: f64| {
        let t = format!("{v:.3}");
        t.trim_end_matches('0').trim_end_matches('.').to_string()
    };
    if y >= 1.0 {
        format!("{} s", trim(y))
    } else if y >= 1e-3 {
        format!("{} ms", trim(y * 1e3))
    } else {
        format!("{} µs", trim(y * 1e6))
    }
}

#[cfg(test)]
mod tests {
    use super::log_tick_label;

    #[test]
    fn log_ticks_label_one_two_five_per_decade() {
        for (x, want) in [
            (0.05, "0.05"),
            (0.1, "0.1"),
            (0.2, "0.2"),
            (0.3, ""),
            (1.0, "1"),
            (2.0, "2"),
            (3.0, ""),
            (5.0, "5"),
            (7.0, ""),
            (20.0, "20"),
            (50.0, "50"),
            (100.0, "100"),
            (1000.0, "1000"),
            (0.0, ""),
        ] {
            assert_eq!(log_tick_label(x), want, "{x}");
        }
    }
}
