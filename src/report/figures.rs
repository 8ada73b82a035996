//! The paper's figures 3–9 from stored tables, one function per figure, each
//! written as PNG and SVG. A figure whose data is absent from the results
//! (no 4v4 runs, no M2DQN run) is skipped with a note, not an error.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::coord::ranged1d::SegmentValue;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::stats::{mean, std};
use super::{ALGORITHM_KEYS, Published, algorithm_key, algorithm_label};
use crate::fsio::write_atomic;
use crate::store::metric;
use crate::store::{ForecastRecord, Results, RunRecord};
use crate::{Error, Result};

/// Pixel size of the one-panel figures: ≥ 1000 px wide so they read at 100 %.
const SIZE: (u32, u32) = (1400, 850);
/// Pixel size of the figures with side-by-side panels.
const WIDE: (u32, u32) = (1800, 800);
/// The font family every text element uses (DejaVu Sans, embedded).
const FONT: &str = "sans-serif";

/// What happened to one figure.
#[derive(Debug, Clone, PartialEq)]
pub enum FigureNote {
    /// Written as `<name>.png` and `<name>.svg`.
    Written(String),
    /// Not drawn: the reason names the missing data.
    Skipped { name: String, reason: String },
}

impl std::fmt::Display for FigureNote {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FigureNote::Written(n) => write!(f, "{n}: written (.png, .svg)"),
            FigureNote::Skipped { name, reason } => write!(f, "{name}: skipped ({reason})"),
        }
    }
}

type DrawResult = std::result::Result<(), Box<dyn std::error::Error>>;

/// A figure that draws itself on any plotters backend.
trait Plot {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static;
}

/// A line colour per series, colour-blind-friendly (Tableau 10).
const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
];

fn color(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// Registers DejaVu Sans as "sans-serif" once: plotters' ab_glyph text
/// needs an embedded font (no system fontconfig).
fn register_fonts() -> Result<()> {
    static LOADED: OnceLock<bool> = OnceLock::new();
    let loaded = *LOADED.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular()).is_ok()
            && plotters::style::register_font(FONT, FontStyle::Bold, dejavu::sans::bold()).is_ok()
    });
    if loaded {
        Ok(())
    } else {
        Err(Error::Model {
            what: "figure font".into(),
            message: "the embedded DejaVu Sans did not load".into(),
        })
    }
}

/// Draws `plot` into `out/<name>.png` and `out/<name>.svg`, each atomically.
fn render(out: &Path, name: &str, size: (u32, u32), plot: &impl Plot) -> Result<FigureNote> {
    let err = |e: Box<dyn std::error::Error>| Error::Model {
        what: format!("figure {name}"),
        message: e.to_string(),
    };
    let png = out.join(format!("{name}.png"));
    let tmp = super::temp_path(&png);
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

/// One figure: draws `name` from the results into a directory.
type FigureFn = fn(&Results, &Published, &Path, &str) -> Result<FigureNote>;

/// Writes every figure the results have data for into `out_dir` (created if
/// needed); returns what was written and what was skipped.
pub fn write_all(
    results: &Results,
    published: &Published,
    out_dir: &Path,
) -> Result<Vec<FigureNote>> {
    register_fonts()?;
    std::fs::create_dir_all(out_dir).map_err(|source| Error::Io {
        path: out_dir.to_path_buf(),
        source,
    })?;
    let figs: [(&str, FigureFn); 7] = [
        ("fig3_training_3v3", fig3_training),
        ("fig4_policy_3v3", fig4_policy),
        ("fig5_critic_3v3", fig5_critic),
        ("fig6_forecast_3v3", fig6_forecast),
        ("fig7_decision_3v3", fig7_decision),
        ("fig8_decision_4v4_5v5", fig8_decision),
        ("fig9_decision_time", fig9_decision_time),
    ];
    figs.iter()
        .map(|(name, f)| f(results, published, out_dir, name))
        .collect()
}

fn skipped(name: &str, reason: impl Into<String>) -> Result<FigureNote> {
    Ok(FigureNote::Skipped {
        name: name.to_string(),
        reason: reason.into(),
    })
}

/// Default-parameter runs (no sensitivity coordinates) of one scenario and
/// report key, sorted by seed.
fn runs_of<'a>(results: &'a Results, scenario: &str, key: &str) -> Vec<&'a RunRecord> {
    let mut v: Vec<&RunRecord> = results
        .runs
        .iter()
        .filter(|r| {
            r.scenario == scenario
                && algorithm_key(&r.algorithm, &r.lp_method) == key
                && is_default_axes(&r.axes)
        })
        .collect();
    v.sort_by(|a, b| (a.seed, &a.run_id).cmp(&(b.seed, &b.run_id)));
    v
}

/// True for a run at the default game parameters (empty `axes` object).
pub fn is_default_axes(axes: &str) -> bool {
    let t: String = axes.chars().filter(|c| !c.is_whitespace()).collect();
    t.is_empty() || t == "{}"
}

/// The run the single-run figures show: seed 1 if present, else the
/// lowest seed.
fn representative<'a>(runs: &[&'a RunRecord]) -> Option<&'a RunRecord> {
    runs.iter()
        .find(|r| r.seed == 1)
        .or_else(|| runs.first())
        .copied()
}

/// One line with a min–max band over seeds.
struct Band {
    label: String,
    color: RGBColor,
    /// (x, mean, min, max), sorted by x.
    points: Vec<(f64, f64, f64, f64)>,
    dashed: bool,
}

/// A dashed horizontal reference line.
struct HLine {
    label: String,
    color: RGBColor,
    y: f64,
}

struct LinePanel {
    title: String,
    x_desc: String,
    y_desc: String,
    bands: Vec<Band>,
    hlines: Vec<HLine>,
    /// Empty space above the data for the legend, as a fraction of the
    /// data's span (the legend sits in the upper right).
    legend_room: f64,
}

/// One band per M2AC thread of `metric_name`, coloured by position and
/// labelled `{prefix}B{n}`.
fn thread_bands(
    results: &Results,
    runs: &[&RunRecord],
    threads: &[i64],
    metric_name: &str,
    prefix: &str,
) -> Vec<Band> {
    threads
        .iter()
        .enumerate()
        .map(|(i, &t)| Band {
            label: format!("{prefix}B{}", t + 1),
            color: color(i),
            points: curve_band(results, runs, metric_name, Some(t)),
            dashed: false,
        })
        .collect()
}

/// Mean and min–max over seeds of one curve (metric, thread) of `runs`.
fn curve_band(
    results: &Results,
    runs: &[&RunRecord],
    metric_name: &str,
    thread: Option<i64>,
) -> Vec<(f64, f64, f64, f64)> {
    let mut by_ep: BTreeMap<i64, Vec<f64>> = BTreeMap::new();
    for c in &results.curves {
        if c.metric == metric_name
            && c.thread == thread
            && c.value.is_finite()
            && runs.iter().any(|r| r.run_id == c.run_id)
        {
            by_ep.entry(c.episode).or_default().push(c.value);
        }
    }
    by_ep
        .into_iter()
        .map(|(ep, v)| {
            let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            (ep as f64, mean(&v), lo, hi)
        })
        .collect()
}

/// The M2AC threads present in a curve metric of `runs`, sorted.
fn threads_in(results: &Results, runs: &[&RunRecord], metric_name: &str) -> Vec<i64> {
    let mut t: Vec<i64> = results
        .curves
        .iter()
        .filter(|c| c.metric == metric_name && runs.iter().any(|r| r.run_id == c.run_id))
        .filter_map(|c| c.thread)
        .collect();
    t.sort_unstable();
    t.dedup();
    t
}

fn padded(lo: f64, hi: f64) -> (f64, f64) {
    if !lo.is_finite() || !hi.is_finite() {
        return (0.0, 1.0);
    }
    let span = (hi - lo).abs().max(1e-9 * hi.abs().max(1.0));
    (lo - 0.06 * span, hi + 0.06 * span)
}

fn draw_line_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &LinePanel) -> DrawResult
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
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, (FONT, 28))
        .margin(20)
        .x_label_area_size(60)
        .y_label_area_size(90)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc(p.x_desc.as_str())
        .y_desc(p.y_desc.as_str())
        .label_style((FONT, 18))
        .axis_desc_style((FONT, 22))
        .light_line_style(WHITE.mix(0.0))
        .draw()?;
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

struct Panels(Vec<LinePanel>);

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

fn seeds_text(runs: &[&RunRecord]) -> String {
    match runs.len() {
        1 => format!("seed {}", runs[0].seed),
        n => format!("mean over {n} seeds, band min–max"),
    }
}

/// Fig. 3: exact evaluation return vs episode per M2AC thread and for
/// M2DQN (ds, and ipm if present), 3v3, mean over seeds with a min–max band.
pub fn fig3_training(
    results: &Results,
    _published: &Published,
    out: &Path,
    name: &str,
) -> Result<FigureNote> {
    let m2ac = runs_of(results, "3v3", "m2ac");
    let threads = threads_in(results, &m2ac, metric::EVAL_RETURN);
    let mut bands = thread_bands(results, &m2ac, &threads, metric::EVAL_RETURN, "M2AC-");
    let n_threads = bands.len();
    for (j, key) in ["m2dqn-ds", "m2dqn-ipm"].iter().enumerate() {
        let runs = runs_of(results, "3v3", key);
        let points = curve_band(results, &runs, metric::EVAL_RETURN, None);
        if !points.is_empty() {
            bands.push(Band {
                label: algorithm_label(key),
                color: if j == 0 { BLACK } else { color(n_threads + 3) },
                points,
                dashed: j == 1,
            });
        }
    }
    bands.retain(|b| !b.points.is_empty());
    if bands.is_empty() {
        return skipped(name, "no 3v3 eval_return curves of M2AC or M2DQN");
    }
    let mut seeds = m2ac.clone();
    seeds.extend(runs_of(results, "3v3", "m2dqn-ds"));
    let panel = LinePanel {
        title: format!(
            "Fig. 3: training of 3v3 UAVs-CJ, exact evaluation return ({})",
            seeds_text(&m2ac_or(&m2ac, &seeds))
        ),
        x_desc: "training episode (per thread for M2AC)".into(),
        y_desc: "exact evaluation return J(s₀) (weighted JSR, discounted)".into(),
        bands,
        hlines: vec![],
        legend_room: 0.3,
    };
    render(out, name, SIZE, &Panels(vec![panel]))
}

fn m2ac_or<'a>(m2ac: &[&'a RunRecord], other: &[&'a RunRecord]) -> Vec<&'a RunRecord> {
    if m2ac.is_empty() {
        other.to_vec()
    } else {
        m2ac.to_vec()
    }
}

/// Fig. 4 data: per thread, a jammer × target probability table.
struct Heatmaps {
    title: String,
    /// (thread, probs[jammer][target])
    maps: Vec<(i64, Vec<Vec<f64>>)>,
}

/// White → dark blue ("Blues"): probability 0 → 1.
fn heat(p: f64) -> RGBColor {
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
                    format!("Blue action B{0} (cluster head Blue{0})", thread + 1),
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
                    SegmentValue::CenterOf(t) => format!("Blue{}", t + 1),
                    _ => String::new(),
                })
                .y_label_formatter(&|v| match v {
                    SegmentValue::CenterOf(r) => format!("Red{}", nj - r),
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

/// Fig. 4: M2AC's jamming policy at s₀ per Blue action (thread), Red
/// jammer × Blue target, cell values printed, 3v3, mean over seeds.
pub fn fig4_policy(
    results: &Results,
    _published: &Published,
    out: &Path,
    name: &str,
) -> Result<FigureNote> {
    let runs = runs_of(results, "3v3", "m2ac");
    let mut cells: BTreeMap<(i64, i64, i64), Vec<f64>> = BTreeMap::new();
    for p in &results.policy {
        if let Some(t) = p.thread
            && runs.iter().any(|r| r.run_id == p.run_id)
        {
            cells
                .entry((t, p.jammer, p.target))
                .or_default()
                .push(p.prob);
        }
    }
    if cells.is_empty() {
        return skipped(name, "no 3v3 M2AC policy rows");
    }
    let mut maps: BTreeMap<i64, Vec<Vec<f64>>> = BTreeMap::new();
    for ((t, j, k), v) in &cells {
        let (j, k) = (
            usize::try_from(*j).unwrap_or(0),
            usize::try_from(*k).unwrap_or(0),
        );
        let m = maps.entry(*t).or_default();
        if m.len() <= j {
            m.resize(j + 1, Vec::new());
        }
        if m[j].len() <= k {
            m[j].resize(k + 1, 0.0);
        }
        m[j][k] = mean(v);
    }
    let width = (maps.len() as u32 * 560 + 170).max(WIDE.0);
    let plot = Heatmaps {
        title: format!(
            "Fig. 4: M2AC jamming policy at s₀, 3v3 (P(Red jammer → Blue target), {})",
            seeds_text(&runs).replace(", band min–max", "")
        ),
        maps: maps.into_iter().collect(),
    };
    render(out, name, (width, 720), &plot)
}

/// Fig. 5: (a) critic loss per thread, (b) critic output V_n(s₀) per thread
/// with the exact best-response values as dashed lines; 3v3, mean over
/// seeds with a min–max band.
pub fn fig5_critic(
    results: &Results,
    _published: &Published,
    out: &Path,
    name: &str,
) -> Result<FigureNote> {
    let runs = runs_of(results, "3v3", "m2ac");
    let threads = threads_in(results, &runs, metric::CRITIC_LOSS);
    let vthreads = threads_in(results, &runs, metric::VIEW_VALUE_S0);
    if threads.is_empty() && vthreads.is_empty() {
        return skipped(name, "no 3v3 M2AC critic_loss / view_value_s0 curves");
    }
    let loss = LinePanel {
        title: "(a) critic loss".into(),
        x_desc: "training episode (per thread)".into(),
        y_desc: "critic loss (mean squared TD error)".into(),
        bands: thread_bands(results, &runs, &threads, metric::CRITIC_LOSS, "M2AC-"),
        hlines: vec![],
        legend_room: 0.25,
    };
    let hlines = vthreads
        .iter()
        .enumerate()
        .filter_map(|(i, &t)| {
            let v: Vec<f64> = results
                .threads
                .iter()
                .filter(|r| r.thread == t && runs.iter().any(|x| x.run_id == r.run_id))
                .map(|r| r.br_value_s0)
                .collect();
            (!v.is_empty()).then(|| HLine {
                label: format!("B{} exact best-response value", t + 1),
                color: color(i),
                y: mean(&v),
            })
        })
        .collect();
    let value = LinePanel {
        title: "(b) critic output V_n(s₀)".into(),
        x_desc: "training episode (per thread)".into(),
        y_desc: "critic value at s₀".into(),
        bands: thread_bands(results, &runs, &vthreads, metric::VIEW_VALUE_S0, "V M2AC-"),
        hlines,
        legend_room: 0.6,
    };
    let plot = TitledPanels {
        title: format!("Fig. 5: M2AC critic training, 3v3 ({})", seeds_text(&runs)),
        panels: vec![loss, value],
    };
    render(out, name, WIDE, &plot)
}

struct TitledPanels {
    title: String,
    panels: Vec<LinePanel>,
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
struct Forecasts {
    title: String,
    per_thread: Vec<(i64, Vec<ForecastRecord>)>,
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
                .caption(format!("thread B{}", thread + 1), (FONT, 24))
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

/// Fig. 6: per thread, the actual discounted return-to-go (error bars: std
/// over the sampled episodes) vs the critic's forecast at each step, 3v3.
pub fn fig6_forecast(
    results: &Results,
    _published: &Published,
    out: &Path,
    name: &str,
) -> Result<FigureNote> {
    let runs = runs_of(results, "3v3", "m2ac");
    let with_rows: Vec<&RunRecord> = runs
        .iter()
        .copied()
        .filter(|r| results.forecast.iter().any(|f| f.run_id == r.run_id))
        .collect();
    let Some(run) = representative(&with_rows) else {
        return skipped(name, "no 3v3 M2AC forecast rows");
    };
    let mut per: BTreeMap<i64, Vec<ForecastRecord>> = BTreeMap::new();
    for f in &results.forecast {
        if let (true, Some(t)) = (f.run_id == run.run_id, f.thread) {
            per.entry(t).or_default().push(f.clone());
        }
    }
    if per.is_empty() {
        return skipped(name, "no 3v3 M2AC forecast rows with a thread");
    }
    for rows in per.values_mut() {
        rows.sort_by_key(|r| r.step);
    }
    let episodes = per
        .values()
        .flatten()
        .map(|r| r.episodes)
        .max()
        .unwrap_or(0);
    let plot = Forecasts {
        title: format!(
            "Fig. 6: critic forecast vs actual return, 3v3 (seed {}, {episodes} sampled episodes)",
            run.seed
        ),
        per_thread: per.into_iter().collect(),
    };
    let width = (plot.per_thread.len() as u32 * 600).max(WIDE.0);
    render(out, name, (width, WIDE.1), &plot)
}

/// Per-step return series of one decision figure panel.
fn decision_panel(results: &Results, scenario: &str) -> Option<LinePanel> {
    let m2ac = runs_of(results, scenario, "m2ac");
    let m2dqn = runs_of(results, scenario, "m2dqn-ds");
    let has = |r: &&RunRecord| {
        results
            .decision_rewards
            .iter()
            .any(|d| d.run_id == r.run_id)
    };
    let m2ac_run = representative(&m2ac.iter().copied().filter(has).collect::<Vec<_>>());
    let seed = m2ac_run.map(|r| r.seed);
    let m2dqn_with: Vec<&RunRecord> = m2dqn.iter().copied().filter(has).collect();
    let m2dqn_run = m2dqn_with
        .iter()
        .find(|r| Some(r.seed) == seed)
        .copied()
        .or_else(|| representative(&m2dqn_with));
    let series = |run: Option<&RunRecord>, name: &str| -> Vec<(f64, f64)> {
        let Some(run) = run else { return vec![] };
        let mut v: Vec<(f64, f64)> = results
            .decision_rewards
            .iter()
            .filter(|d| d.run_id == run.run_id && d.series == name)
            .map(|d| (d.step as f64, d.reward))
            .collect();
        v.sort_by(|a, b| a.0.total_cmp(&b.0));
        v
    };
    let line = |label: String, color: RGBColor, points: Vec<(f64, f64)>, dashed| Band {
        label,
        color,
        points: points.into_iter().map(|(x, y)| (x, y, y, y)).collect(),
        dashed,
    };
    let mut threads: Vec<i64> = results
        .decision_rewards
        .iter()
        .filter(|d| Some(d.run_id.as_str()) == m2ac_run.map(|r| r.run_id.as_str()))
        .filter(|d| d.series.starts_with("thread-"))
        .filter_map(|d| d.thread)
        .collect();
    threads.sort_unstable();
    threads.dedup();
    let mut bands = Vec::new();
    let mut per_step_min: BTreeMap<i64, f64> = BTreeMap::new();
    for (i, t) in threads.iter().enumerate() {
        let pts = series(m2ac_run, &format!("thread-{t}"));
        for &(x, y) in &pts {
            let e = per_step_min.entry(x as i64).or_insert(f64::INFINITY);
            *e = e.min(y);
        }
        bands.push(line(format!("M2AC-B{}", t + 1), color(i), pts, false));
    }
    if !per_step_min.is_empty() {
        bands.push(line(
            "M2AC decision (per-step min over threads)".into(),
            BLACK,
            per_step_min
                .into_iter()
                .map(|(x, y)| (x as f64, y))
                .collect(),
            false,
        ));
    }
    let lp = series(m2dqn_run, "lp-policy");
    if !lp.is_empty() {
        bands.push(line(
            "M2DQN-ds MPE policy".into(),
            RGBColor(227, 119, 194),
            lp,
            true,
        ));
    }
    let mpe = series(m2ac_run.or(m2dqn_run), "mpe");
    if !mpe.is_empty() {
        bands.push(line(
            "exact equilibrium (MPE)".into(),
            RGBColor(23, 190, 207),
            mpe,
            true,
        ));
    }
    let dvm = series(m2ac_run, "decision-vs-mpe");
    if !dvm.is_empty() {
        bands.push(line(
            "M2AC decision vs equilibrium Blue".into(),
            RGBColor(127, 127, 127),
            dvm,
            true,
        ));
    }
    bands.retain(|b| !b.points.is_empty());
    if bands.is_empty() {
        return None;
    }
    let seeds = match (m2ac_run, m2dqn_run) {
        (Some(a), Some(b)) if a.seed == b.seed => format!("seed {}", a.seed),
        (Some(a), Some(b)) => format!("M2AC seed {}, M2DQN seed {}", a.seed, b.seed),
        (Some(a), None) | (None, Some(a)) => format!("seed {}", a.seed),
        (None, None) => String::new(),
    };
    Some(LinePanel {
        title: format!("{scenario} ({seeds})"),
        x_desc: "decision step t".into(),
        y_desc: "expected reward at step t (weighted JSR)".into(),
        bands,
        hlines: vec![],
        legend_room: 0.75,
    })
}

/// Fig. 7: per-step return of each thread's policy, their minimum (M2AC's
/// decision), M2DQN's MPE policy, the exact equilibrium and M2AC's decision
/// against the equilibrium Blue; 3v3, one seed (seed 1 if present).
pub fn fig7_decision(
    results: &Results,
    _published: &Published,
    out: &Path,
    name: &str,
) -> Result<FigureNote> {
    let Some(mut panel) = decision_panel(results, "3v3") else {
        return skipped(name, "no 3v3 decision-reward rows");
    };
    panel.title = format!("Fig. 7: decision result of {}", panel.title);
    render(out, name, SIZE, &Panels(vec![panel]))
}

/// Fig. 8: as Fig. 7 for 4v4 and 5v5, one panel each (whichever exist).
pub fn fig8_decision(
    results: &Results,
    _published: &Published,
    out: &Path,
    name: &str,
) -> Result<FigureNote> {
    let panels: Vec<LinePanel> = ["4v4", "5v5"]
        .iter()
        .filter_map(|s| decision_panel(results, s))
        .collect();
    if panels.is_empty() {
        return skipped(name, "no 4v4 or 5v5 decision-reward rows");
    }
    let plot = TitledPanels {
        title: "Fig. 8: decision results of 4v4 and 5v5 UAVs-CJ".into(),
        panels,
    };
    render(out, name, WIDE, &plot)
}

/// Fig. 9 data: per size, per algorithm key, (mean, std) seconds.
struct Bars {
    title: String,
    sizes: Vec<String>,
    keys: Vec<String>,
    /// [size][key] → (mean s, std s), None when absent.
    values: Vec<Vec<Option<(f64, f64)>>>,
    bound_s: f64,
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

fn format_seconds(y: f64) -> String {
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

/// Every stored decision-latency sample of `runs`, in seconds.
pub fn decision_samples_s(results: &Results, runs: &[&RunRecord]) -> Vec<f64> {
    results
        .decisions
        .iter()
        .filter(|d| runs.iter().any(|r| r.run_id == d.run_id))
        .map(|d| d.latency_us * 1e-6)
        .collect()
}

/// Decision time (mean, std) in seconds of the default runs of one scenario
/// and key: pooled over every stored sample, or from the runs table's
/// per-run moments when no samples were stored.
pub fn decision_time_s(results: &Results, runs: &[&RunRecord]) -> Option<(f64, f64)> {
    let samples = decision_samples_s(results, runs);
    if !samples.is_empty() {
        return Some((mean(&samples), std(&samples)));
    }
    if runs.is_empty() {
        return None;
    }
    let m: Vec<f64> = runs
        .iter()
        .map(|r| r.decision_latency_mean_us * 1e-6)
        .collect();
    // Pooled std of equal-size groups: within-run variance plus the spread of the run means.
    let within = mean(
        &runs
            .iter()
            .map(|r| (r.decision_latency_std_us * 1e-6).powi(2))
            .collect::<Vec<_>>(),
    );
    let between = if m.len() > 1 {
        std(&m).powi(2) * (m.len() - 1) as f64 / m.len() as f64
    } else {
        0.0
    };
    Some((mean(&m), (within + between).sqrt()))
}

/// Fig. 9: mean decision time per algorithm and size (grouped bars, std
/// error bars, log scale) with the paper's decision bound (0.05 s, from
/// the published numbers).
pub fn fig9_decision_time(
    results: &Results,
    published: &Published,
    out: &Path,
    name: &str,
) -> Result<FigureNote> {
    let bound_s = published.decision_bound_s;
    let mut sizes: Vec<String> = results
        .runs
        .iter()
        .filter(|r| is_default_axes(&r.axes))
        .map(|r| r.scenario.clone())
        .collect();
    sizes.sort();
    sizes.dedup();
    let keys: Vec<String> = ALGORITHM_KEYS
        .iter()
        .filter(|k| sizes.iter().any(|s| !runs_of(results, s, k).is_empty()))
        .map(|k| k.to_string())
        .collect();
    let values: Vec<Vec<Option<(f64, f64)>>> = sizes
        .iter()
        .map(|s| {
            keys.iter()
                .map(|k| decision_time_s(results, &runs_of(results, s, k)))
                .collect()
        })
        .collect();
    if values.iter().flatten().all(Option::is_none) {
        return skipped(name, "no runs with decision times");
    }
    let plot = Bars {
        title: "Fig. 9: decision time per call (mean ± std over every sample and seed)".into(),
        sizes,
        keys,
        values,
        bound_s,
    };
    render(out, name, SIZE, &plot)
}
