//! Grouped quantile markers (Fig. 9): per size a group of slots, one per
//! learner, each a marker at the median with a p5–p99 whisker and a
//! diamond at the mean, on a log axis (no bars: a bar's height on a log
//! axis would depend on where the axis starts), and a bound line.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{
    Axis, DrawResult, Entry, Plot, TICK_PT, Unit, Width, draw_legend, em_px, format_seconds,
    legend_columns, legend_height, light_mesh, mark, pixels, pt, stroke, ticked,
    title_height, title_strip, y_label_px,
};
use crate::report::figures::palette::{self, Dash, Marker, Style};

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
    fn entries(&self) -> Vec<Entry> {
        let mut e: Vec<Entry> = self
            .keys
            .iter()
            .map(|(label, style)| Entry {
                label: label.clone(),
                style: *style,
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
        });
        e.push(Entry {
            label: format!("paper's bound {}", format_seconds(self.bound_s)),
            style: palette::bound(),
        });
        e
    }
}

/// Pixels of the bar chart itself (the legend goes below it).
const CHART_H: u32 = 760;

impl Plot for Bars {
    fn width(&self) -> Width {
        Width::Double
    }

    fn size(&self) -> (u32, u32) {
        let w = self.width().px();
        let e = self.entries();
        let legend = legend_height(&e, &[], w, legend_columns(&e, w));
        (w, title_height(&self.title, w) + CHART_H + legend)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let body = title_strip(root, &self.title)?;
        let entries = self.entries();
        let (area, legend) = body.split_vertically(CHART_H);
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
        let ylab = yt.iter().map(|t| axis.label(*t).chars().count()).max().unwrap_or(4);
        let mut chart = ChartBuilder::on(&area)
            .margin(15)
            .x_label_area_size((3.2 * em_px(pt(TICK_PT))) as u32)
            .y_label_area_size(y_label_px(ylab, true))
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
        light_mesh(&mut chart)
            .x_label_formatter(&fx)
            .y_label_formatter(&fy)
            .x_desc("swarm size")
            .y_desc("decision time per call: median, whisker p5–p99 (log scale)")
            .disable_x_mesh()
            .draw()?;
        let px = pixels(&chart, &area);
        let nk = self.keys.len() as f64;
        let width = 0.84 / nk;
        let mean_style = entries[entries.len() - 2].style;
        for (k, (_, style)) in self.keys.iter().enumerate() {
            let whisker = super::rgb(style).stroke_width(3);
            let median = if style.marker == Marker::None {
                style.marked(Marker::Circle)
            } else {
                *style
            };
            for (g, row) in self.values.iter().enumerate() {
                let Some(b) = row[k] else { continue };
                let xm = g as f64 - 0.42 + (k as f64 + 0.5) * width;
                let (l, h) = (px(xm, b.p5.max(lo).log10()), px(xm, b.p99.log10()));
                area.draw(&PathElement::new(vec![l, h], whisker))?;
                for end in [l, h] {
                    area.draw(&PathElement::new(
                        vec![(end.0 - 5, end.1), (end.0 + 5, end.1)],
                        whisker,
                    ))?;
                }
                // The median: a bar across the slot (24 px) under the marker.
                let m = px(xm, b.median.max(lo).log10());
                area.draw(&PathElement::new(
                    vec![(m.0 - 12, m.1), (m.0 + 12, m.1)],
                    whisker,
                ))?;
                mark(&area, m, &median, 8)?;
                mark(&area, px(xm, b.mean.max(lo).log10()), &mean_style, 5)?;
            }
        }
        let y = self.bound_s.log10();
        stroke(&area, vec![px(-0.5, y), px(ng - 0.5, y)], &palette::bound())?;
        let (w, _) = legend.dim_in_pixel();
        draw_legend(&legend, &entries, &[], legend_columns(&entries, w))
    }
}
