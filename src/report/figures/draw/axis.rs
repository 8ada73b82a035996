//! Axes: plot-space ranges, tick positions and tick labels (numbers,
//! integers, seconds, percent, powers of ten). A log axis is drawn by
//! plotting log₁₀ of the values on a linear axis whose ticks are labelled
//! with the values.

use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};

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
        self.ticks_max(lo, hi, 8)
    }

    /// The tick positions (plot space) for a range (plot space), at most
    /// about `max` of them (what fits the panel's pixels): every k-th decade
    /// on a long log axis; within less than a decade, round values.
    pub(crate) fn ticks_max(&self, lo: f64, hi: f64, max: usize) -> Vec<f64> {
        let max = max.max(2);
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
            if decades.len() > max {
                let every = decades.len().div_ceil(max) as i64;
                return decades
                    .into_iter()
                    .filter(|d| (*d as i64).rem_euclid(every) == 0)
                    .collect();
            }
            if decades.len() >= 3 {
                return decades;
            }
            // Within a decade or two: 1-2-5 (or 1-5) steps, as many as fit.
            let multiples = |ms: &[f64]| -> Vec<f64> {
                let mut v = Vec::new();
                for k in (lo.floor() as i64)..=(hi.ceil() as i64) {
                    for m in ms {
                        let t = k as f64 + m.log10();
                        if t >= lo - eps && t <= hi + eps {
                            v.push(t);
                        }
                    }
                }
                v
            };
            let v = multiples(&[1.0, 2.0, 5.0]);
            if (2..=max).contains(&v.len()) {
                return v;
            }
            if decades.len() >= 2 {
                return decades;
            }
            let v = multiples(&[1.0, 5.0]);
            if (2..=max).contains(&v.len()) {
                return v;
            }
            // Less than a decade: round values, placed on the log scale.
            let linear = Axis {
                log: false,
                unit: Unit::Plain,
                ..self.clone()
            };
            return linear
                .ticks_max(10f64.powf(lo), 10f64.powf(hi), max.min(5))
                .into_iter()
                .filter(|x| *x > 0.0)
                .map(f64::log10)
                .collect();
        }
        if !self.marks.is_empty() {
            return self.marks.clone();
        }
        // The 1, 2, 2.5 or 5 × 10^k step giving closest to six ticks (fewer
        // where the panel holds fewer).
        let want = max.min(6) as f64;
        let raw = (hi - lo) / want;
        let mag = 10f64.powf(raw.log10().floor());
        let mut step = [1.0, 2.0, 2.5, 5.0, 10.0]
            .iter()
            .map(|m| m * mag)
            .filter(|m| (hi - lo) / m <= max as f64 + 1.0)
            .min_by(|a, b| {
                ((hi - lo) / a - want)
                    .abs()
                    .total_cmp(&((hi - lo) / b - want).abs())
            })
            .unwrap_or(10.0 * mag);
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
pub(crate) fn range_of(vals: impl Iterator<Item = f64>, log: bool) -> (f64, f64) {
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
