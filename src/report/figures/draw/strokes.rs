//! Strokes: a polyline in a style's dash and a style's marker. Every line,
//! legend sample and marker of the figures is drawn here.

use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;

use super::{DrawResult, rgb};
use crate::report::figures::palette::{Dash, Marker, Style};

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
