//! Heat maps (Fig. 4): per M2AC thread a jammer × target probability
//! table, cell values printed, with one colour bar.

use plotters::coord::Shift;
use plotters::coord::ranged1d::SegmentValue;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

use super::{DrawResult, FONT, Plot, text, trimmed};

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
                    let style = text(24, &text_color, HPos::Center, VPos::Center);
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
