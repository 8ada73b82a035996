//! Heat maps (Fig. 4): per M2AC thread a jammer × target probability
//! table, cell values printed, with one colour bar.

use plotters::coord::Shift;
use plotters::coord::ranged1d::SegmentValue;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

use super::{
    CAPTION_PT, DESC_PT, DrawResult, FONT, MIN_PT, Plot, TICK_PT, Width, pt, text, title_height,
    title_strip, trimmed,
};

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

/// Width of the colour bar, pixels.
const BAR_W: u32 = 170;

impl Plot for Heatmaps {
    fn width(&self) -> Width {
        Width::Double
    }

    /// Square maps side by side, the colour bar right of them.
    fn size(&self) -> (u32, u32) {
        let w = self.width().px();
        let side = (w - BAR_W) / self.maps.len().max(1) as u32;
        (w, title_height(&self.title, w) + side + 40)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let root = title_strip(root, &self.title)?;
        let (w, _) = root.dim_in_pixel();
        let (maps_area, bar_area) = root.split_horizontally(w.saturating_sub(BAR_W));
        let panels = maps_area.split_evenly((1, self.maps.len().max(1)));
        for (area, (thread, probs)) in panels.iter().zip(&self.maps) {
            let nj = probs.len();
            let nt = probs.first().map_or(0, Vec::len);
            let mut chart = ChartBuilder::on(area)
                .caption(
                    format!("Blue action B{thread}"),
                    (FONT, pt(CAPTION_PT)),
                )
                .margin(12)
                .x_label_area_size(70)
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
                .label_style((FONT, pt(TICK_PT)))
                .axis_desc_style((FONT, pt(DESC_PT)))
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
                    let style = text(pt(MIN_PT + 1.0), &text_color, HPos::Center, VPos::Center);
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
            .margin_top(60)
            .margin_bottom(80)
            .margin_right(15)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..1.0, 0.0..1.0)?;
        bar.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_desc("probability")
            .y_label_formatter(&|v| trimmed(*v))
            .label_style((FONT, pt(TICK_PT)))
            .axis_desc_style((FONT, pt(DESC_PT)))
            .draw()?;
        let steps = 100;
        bar.draw_series((0..steps).map(|i| {
            let (a, b) = (i as f64 / steps as f64, (i + 1) as f64 / steps as f64);
            Rectangle::new([(0.0, a), (1.0, b)], heat((a + b) / 2.0).filled())
        }))?;
        Ok(())
    }
}
