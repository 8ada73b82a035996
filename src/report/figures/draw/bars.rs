//! Grouped bars (Fig. 9): per size a group of bars, one per learner, with
//! quantile whiskers and a mean marker on a log axis, and a bound line.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{
    Axis, DrawResult, Entry, Plot, Unit, draw_legend, format_seconds, legend_width, light_mesh,
    mark, patch, pixels, stroke, ticked, title_strip,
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
            style: palette::bound(),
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
        let body = title_strip(root, &self.title, 26)?;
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
        light_mesh(&mut chart, 20, 21)
            .x_label_formatter(&fx)
            .y_label_formatter(&fy)
            .x_desc("swarm size")
            .y_desc("decision time per call: median, whisker p5–p99 (log scale)")
            .disable_x_mesh()
            .draw()?;
        let px = pixels(&chart, &area);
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
        stroke(&area, vec![px(-0.5, y), px(ng - 0.5, y)], &palette::bound())?;
        draw_legend(&legend, &entries, &[], 1)
    }
}
