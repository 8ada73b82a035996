//! One style per learner, per M2AC thread and per reference line, the same
//! in every figure of every grid. Learners get colours (no greys); reference
//! rows and lines (uniform-random Red, exact equilibrium, V*_0, bounds,
//! quality levels) are grey or black, drawn dashed or dotted. Every colour
//! has at least 3:1 contrast on white, and the colours of one figure stay
//! apart under deuteranopia and protanopia (tests/it/figures.rs checks
//! both on every SVG). A learner's colour and marker are named on
//! its `learners!` line (`src/learn/mod.rs`); this file turns them into
//! styles ([`learners`]).

use crate::lp::LpMethod;

/// How a line is stroked.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dash {
    Solid,
    Dashed,
    Dotted,
    /// Markers only, no line.
    None,
}

/// The marker drawn at a series' points.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Marker {
    None,
    Circle,
    Square,
    Triangle,
    InvTriangle,
    Diamond,
    Cross,
    Plus,
    Star,
}

/// The look of one series: colour, dash, marker, line width, and whether it
/// is a reference (grey or black, hatched when drawn as a bar).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Style {
    pub rgb: (u8, u8, u8),
    pub dash: Dash,
    pub marker: Marker,
    pub width: u32,
    pub reference: bool,
}

impl Style {
    /// The colour as the SVG files spell it (`#1F77B4`).
    pub fn hex(&self) -> String {
        let (r, g, b) = self.rgb;
        format!("#{r:02X}{g:02X}{b:02X}")
    }

    /// The same style with another dash.
    pub fn dashed(self, dash: Dash) -> Style {
        Style { dash, ..self }
    }

    /// The same style with another marker.
    pub fn marked(self, marker: Marker) -> Style {
        Style { marker, ..self }
    }
}

const fn line(rgb: (u8, u8, u8), dash: Dash, marker: Marker) -> Style {
    Style {
        rgb,
        dash,
        marker,
        width: 3,
        reference: false,
    }
}

const fn reference(rgb: (u8, u8, u8), dash: Dash) -> Style {
    Style {
        rgb,
        dash,
        marker: Marker::None,
        width: 2,
        reference: true,
    }
}

impl Marker {
    /// The marker a `learners!` line names (`Circle`, `InvTriangle`).
    pub fn named(name: &str) -> Option<Marker> {
        Some(match name {
            "None" => Marker::None,
            "Circle" => Marker::Circle,
            "Square" => Marker::Square,
            "Triangle" => Marker::Triangle,
            "InvTriangle" => Marker::InvTriangle,
            "Diamond" => Marker::Diamond,
            "Cross" => Marker::Cross,
            "Plus" => Marker::Plus,
            "Star" => Marker::Star,
            _ => return None,
        })
    }
}

/// Colours for learners whose `learners!` line names no style (in
/// registration order) and for unknown keys (by the key's name).
const EXTRA: [(u8, u8, u8); 4] = [(123, 0, 123), (181, 137, 0), (31, 31, 120), (90, 140, 0)];

/// Every learner of the report (its keys, `report::algorithm_keys`, the
/// reference rows aside) with its style, in report order: the colour and
/// marker its `learners!` line names for that variant (`style: [...]` in
/// `src/learn/mod.rs`, one per variant in `learn::variants` order),
/// dashed for the interior-point rows. A variant the line gives no style
/// takes the next colour of [`EXTRA`] with circles.
pub fn learners() -> &'static [(&'static str, Style)] {
    static STYLES: std::sync::OnceLock<Vec<(&'static str, Style)>> = std::sync::OnceLock::new();
    STYLES.get_or_init(|| {
        let keys = crate::report::algorithm_keys();
        let mut unstyled = 0;
        crate::learn::variants()
            .into_iter()
            .filter(|v| !v.algorithm.is_reference())
            .map(|v| {
                let ipm = v.lp == LpMethod::Ipm && v.lp_solver.is_none();
                let dash = if ipm { Dash::Dashed } else { Dash::Solid };
                let named = v.style.and_then(|(rgb, m)| Some((rgb, Marker::named(m)?)));
                let style = match named {
                    Some((rgb, marker)) => {
                        let [_, r, g, b] = rgb.to_be_bytes();
                        line((r, g, b), dash, marker)
                    }
                    None => {
                        unstyled += 1;
                        line(EXTRA[(unstyled - 1) % EXTRA.len()], dash, Marker::Circle)
                    }
                };
                let key = keys.iter().copied().find(|k| *k == v.key).unwrap_or("");
                (key, style)
            })
            .collect()
    })
}

/// The style of a learner by its report key (`m2ac`, `maql-native`);
/// a key no learner has gets a colour of [`EXTRA`] picked by its name.
pub fn learner(key: &str) -> Style {
    if let Some((_, s)) = learners().iter().find(|(k, _)| *k == key) {
        return *s;
    }
    let h = key
        .bytes()
        .fold(0usize, |h, b| h.wrapping_mul(31).wrapping_add(b as usize));
    line(EXTRA[h % EXTRA.len()], Dash::Solid, Marker::Circle)
}

/// The style of a learner variant of a scaling grid: the learner's colour
/// and marker, dotted when it has non-default axes (`M2DQN-native
/// (m2dqn.head=dense)`).
pub fn variant(key: &str, has_axes: bool) -> Style {
    let s = learner(key);
    if has_axes { s.dashed(Dash::Dotted) } else { s }
}

/// M2AC's thread n (Blue action Bn): a scheme of their own, a blue ramp
/// from dark to light (M2AC's hue), one marker each; every step ≥ 3:1 on
/// white and apart from every learner and reference colour under
/// deuteranopia and protanopia (tests/it/figures.rs).
pub fn thread(n: i64) -> Style {
    const T: [((u8, u8, u8), Marker); 5] = [
        ((0, 0, 94), Marker::Circle),
        ((0, 0, 148), Marker::Square),
        ((0, 0, 201), Marker::Triangle),
        ((0, 0, 255), Marker::Diamond),
        ((80, 80, 255), Marker::InvTriangle),
    ];
    let i = usize::try_from(n).unwrap_or(0) % T.len();
    let (rgb, marker) = T[i];
    Style {
        width: 2,
        ..line(rgb, Dash::Solid, marker)
    }
}

/// The uniform-random Red (reference row `uniform`).
pub fn uniform() -> Style {
    reference((127, 127, 127), Dash::Dashed)
}

/// The exact equilibrium (reference row `mpe`, the MPE curve).
pub fn mpe() -> Style {
    Style {
        width: 7,
        ..reference((120, 120, 120), Dash::Solid)
    }
}

/// V*_0, the exact value at s₀.
pub fn vstar() -> Style {
    reference((0, 0, 0), Dash::Dashed)
}

/// A bound or threshold (the paper's 0.05 s, the 1 % level).
pub fn bound() -> Style {
    reference((0, 0, 0), Dash::Dotted)
}

#[cfg(test)]
mod tests {
    use super::Marker;
    use crate::learn::Algorithm;

    /// A misspelt marker on a `learners!` line would fall back silently.
    #[test]
    fn every_marker_a_learners_line_names_exists() {
        for a in Algorithm::ALL {
            for (rgb, m) in a.styles() {
                assert!(Marker::named(m).is_some(), "{a}: marker {m}");
                assert!(*rgb <= 0xFF_FF_FF, "{a}: colour {rgb:#x}");
            }
        }
    }
}
