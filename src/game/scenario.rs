//! Scenarios are data: a TOML file names the swarms' start and end points
//! and may set any game parameter in a `[params]` table. The four built-in
//! scenarios are the files in `experiments/scenarios/`, compiled in; the
//! generated `line-MvN` scenarios (SPEC §1.9) are built from M and N.
//!
//! ```toml
//! name = "3v3"
//! description = "optional free text"
//! red_start  = [[0.0, 1.0], [0.3, 0.5], [0.0, 0.0]]   # km, jammer 0 first
//! red_end    = [[5.0, 1.0], [5.3, 0.5], [5.0, 0.0]]
//! blue_start = [[15.0, 1.0], [14.7, 0.5], [15.0, 0.0]]
//! blue_end   = [[10.0, 1.0], [9.7, 0.5], [10.0, 0.0]]
//! [params]                                             # optional
//! gamma = 0.99
//! ```

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::game::params::GameParams;
use crate::input::{read_file, toml_error_paragraph};
use crate::error::{Error, Result};

/// The built-in scenarios: (name, TOML text).
pub const BUILTIN: &[(&str, &str)] = &[
    ("3v3", include_str!("../../experiments/scenarios/3v3.toml")),
    ("4v4", include_str!("../../experiments/scenarios/4v4.toml")),
    ("5v5", include_str!("../../experiments/scenarios/5v5.toml")),
    (
        "2v2-toy",
        include_str!("../../experiments/scenarios/2v2-toy.toml"),
    ),
];

/// Largest joint Red action space the harness accepts (N^M): beyond this a
/// single stage game no longer fits comfortably in memory.
pub const MAX_JOINT_ACTIONS: usize = 1 << 20;

/// Largest M or N of a generated `line-MvN` scenario.
pub const MAX_LINE_SIZE: usize = 64;

/// Largest coordinate magnitude, km: beyond it a 5 km track loses digits
/// in f64 and the horizon T would change silently.
pub const MAX_COORD_KM: f64 = 1e4;

/// A 2-D point in km.
pub type Point = [f64; 2];

/// A scenario: both swarms' straight-line tracks plus the game parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    pub name: String,
    #[serde(default)]
    pub description: String,
    #[serde(deserialize_with = "points")]
    pub red_start: Vec<Point>,
    #[serde(deserialize_with = "points")]
    pub red_end: Vec<Point>,
    #[serde(deserialize_with = "points")]
    pub blue_start: Vec<Point>,
    #[serde(deserialize_with = "points")]
    pub blue_end: Vec<Point>,
    #[serde(default)]
    pub params: GameParams,
}

/// A list of points, each exactly `[x, y]` (a fixed-size array would
/// silently drop a third coordinate).
fn points<'de, D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Vec<Point>, D::Error> {
    let raw: Vec<Vec<f64>> = Vec::deserialize(d)?;
    raw.into_iter()
        .enumerate()
        .map(|(i, p)| match p.as_slice() {
            &[x, y] => Ok([x, y]),
            _ => Err(serde::de::Error::custom(format!(
                "point {i} has {} coordinate{}, expected 2: [x, y] in km",
                p.len(),
                if p.len() == 1 { "" } else { "s" }
            ))),
        })
        .collect()
}

/// True if `name` is a built-in or generated (`line-…`) scenario name,
/// not a file path.
pub fn is_builtin_name(name: &str) -> bool {
    BUILTIN.iter().any(|(n, _)| *n == name) || name.starts_with("line-")
}

/// The sizes a generated `line-MvN` accepts.
fn line_sizes_ok(m: usize, n: usize) -> bool {
    (1..=MAX_LINE_SIZE).contains(&m) && (2..=MAX_LINE_SIZE).contains(&n)
}

impl Scenario {
    /// A built-in scenario by name, or a TOML file if `name_or_path` is not
    /// one (a path is anything ending in `.toml` or naming an existing file).
    pub fn load(name_or_path: &str) -> Result<Scenario> {
        if let Some((_, text)) = BUILTIN.iter().find(|(n, _)| *n == name_or_path) {
            return Scenario::from_toml(text, &format!("built-in scenario `{name_or_path}`"));
        }
        if let Some(sizes) = name_or_path.strip_prefix("line-") {
            let parsed = sizes
                .split_once('v')
                .and_then(|(m, n)| Some((m.parse::<usize>().ok()?, n.parse::<usize>().ok()?)));
            return match parsed {
                Some((m, n)) if line_sizes_ok(m, n) => {
                    let s = Scenario::line(m, n);
                    s.validate(&format!("generated scenario `{name_or_path}`"))?;
                    Ok(s)
                }
                _ => Err(Error::input(
                    format!("--scenario {name_or_path}"),
                    format!(
                        "a generated scenario is `line-MvN` with 1 ≤ M ≤ {MAX_LINE_SIZE} and \
                         2 ≤ N ≤ {MAX_LINE_SIZE} (a star network needs a head and a member), \
                         e.g. line-6v6"
                    ),
                )),
            };
        }
        let path = Path::new(name_or_path);
        if name_or_path.ends_with(".toml") || path.exists() {
            let text = read_file(path)?;
            let origin = path.display().to_string();
            let s = Scenario::from_toml(&text, &origin)?;
            s.check_identity(&origin, true)?;
            return Ok(s);
        }
        let names: Vec<&str> = BUILTIN.iter().map(|(n, _)| *n).collect();
        Err(Error::input(
            format!("--scenario {name_or_path}"),
            format!(
                "unknown scenario; expected a built-in name ({}) or a path to a .toml file",
                names.join(", ")
            ),
        ))
    }

    /// The generated scenario `line-MvN` (SPEC §1.9): M jammers and N Blue
    /// nodes on two vertical lines, the first and last of each 0.3 km behind
    /// the others, flying 5 km towards each other.
    pub fn line(m: usize, n: usize) -> Scenario {
        let y = |i: usize, count: usize| {
            if count == 1 {
                1.0
            } else {
                1.0 - i as f64 / (count - 1) as f64
            }
        };
        let edge = |i: usize, count: usize| i == 0 || i + 1 == count;
        let red_start: Vec<Point> = (0..m)
            .map(|i| [if edge(i, m) { 0.0 } else { 0.3 }, y(i, m)])
            .collect();
        let blue_start: Vec<Point> = (0..n)
            .map(|j| [if edge(j, n) { 15.0 } else { 14.7 }, y(j, n)])
            .collect();
        Scenario {
            name: format!("line-{m}v{n}"),
            description: format!("generated (SPEC §1.9): {m} jammers vs {n} Blue nodes on lines"),
            red_end: red_start.iter().map(|p| [p[0] + 5.0, p[1]]).collect(),
            blue_end: blue_start.iter().map(|p| [p[0] - 5.0, p[1]]).collect(),
            red_start,
            blue_start,
            params: GameParams::default(),
        }
    }

    /// Parses and validates a scenario; `origin` names the file in errors.
    pub fn from_toml(text: &str, origin: &str) -> Result<Scenario> {
        let scenario: Scenario = toml::from_str(text)
            .map_err(|e| Error::input(origin, toml_error_paragraph(&e, text)))?;
        scenario.validate(origin)?;
        Ok(scenario)
    }

    /// Number of Red jammers M.
    pub fn red_count(&self) -> usize {
        self.red_start.len()
    }

    /// Number of Blue nodes N.
    pub fn blue_count(&self) -> usize {
        self.blue_start.len()
    }

    /// The built-in or generated scenario `name` denotes, if any.
    fn builtin_named(name: &str) -> Option<Scenario> {
        if let Some((_, text)) = BUILTIN.iter().find(|(n, _)| *n == name) {
            return Scenario::from_toml(text, name).ok();
        }
        let (m, n) = name.strip_prefix("line-")?.split_once('v')?;
        let (m, n) = (m.parse().ok()?, n.parse().ok()?);
        line_sizes_ok(m, n).then(|| Scenario::line(m, n))
    }

    /// A scenario that takes a built-in's name is that scenario: a custom
    /// file can never pass as a built-in (runs and report rows are named
    /// by it). `params` also compares the `[params]` table (a stored
    /// config keeps its parameters apart).
    pub fn check_identity(&self, origin: &str, params: bool) -> Result<()> {
        let reserved = is_builtin_name(&self.name);
        let same = |b: &Scenario| {
            (&self.red_start, &self.red_end, &self.blue_start, &self.blue_end)
                == (&b.red_start, &b.red_end, &b.blue_start, &b.blue_end)
                && (!params || self.params == b.params)
        };
        match Scenario::builtin_named(&self.name) {
            Some(b) if same(&b) => Ok(()),
            Some(_) => Err(Error::input(
                origin,
                format!(
                    "key `name` = {:?} is the name of a built-in scenario, but the tracks{} \
                     differ from it; give this scenario its own name (runs and report rows are \
                     named by it)",
                    self.name,
                    if params { " or [params]" } else { "" }
                ),
            )),
            None if reserved => Err(Error::input(
                origin,
                format!(
                    "key `name` = {:?}: names starting with `line-` are reserved for the \
                     generated scenarios; give this scenario its own name",
                    self.name
                ),
            )),
            None => Ok(()),
        }
    }

    /// Checks shapes, coordinates and parameters.
    pub fn validate(&self, origin: &str) -> Result<()> {
        // The name starts every run id (a directory name): letters, digits,
        // `-`, `_`, `.`, not starting with `.` (hidden and temp names).
        if self.name.is_empty()
            || self.name.starts_with('.')
            || !self
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'))
        {
            return Err(Error::input(
                origin,
                format!(
                    "key `name` = {:?}: expected letters, digits, `-`, `_` or `.`, not starting \
                     with `.` (it starts every run id, a directory name)",
                    self.name
                ),
            ));
        }
        let m = self.red_start.len();
        let n = self.blue_start.len();
        if m == 0 {
            return Err(Error::input(
                origin,
                "key `red_start` must list at least one jammer",
            ));
        }
        if n < 2 {
            return Err(Error::input(
                origin,
                "key `blue_start` must list at least two Blue nodes (a star network needs a head and a member)",
            ));
        }
        for (end_key, end, start_key, count) in [
            ("red_end", &self.red_end, "red_start", m),
            ("blue_end", &self.blue_end, "blue_start", n),
        ] {
            if end.len() != count {
                return Err(Error::input(
                    origin,
                    format!(
                        "key `{end_key}` has {} points but `{start_key}` has {count}",
                        end.len()
                    ),
                ));
            }
        }
        for (key, points) in [
            ("red_start", &self.red_start),
            ("red_end", &self.red_end),
            ("blue_start", &self.blue_start),
            ("blue_end", &self.blue_end),
        ] {
            if let Some(i) = points
                .iter()
                .position(|p| !(p[0].is_finite() && p[1].is_finite()))
            {
                return Err(Error::input(
                    origin,
                    format!("key `{key}`: point {i} is not finite"),
                ));
            }
            if let Some(i) = points
                .iter()
                .position(|p| p[0].abs() > MAX_COORD_KM || p[1].abs() > MAX_COORD_KM)
            {
                return Err(Error::input(
                    origin,
                    format!(
                        "key `{key}`: point {i} = [{}, {}] is beyond ±{MAX_COORD_KM} km (the \
                         tracks would lose precision)",
                        points[i][0], points[i][1]
                    ),
                ));
            }
        }
        self.params.validate(n, &format!("{origin}, [params]"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtins_parse() {
        for (name, _) in BUILTIN {
            let s = Scenario::load(name).unwrap();
            assert_eq!(&s.name, name);
            assert_eq!(s.params, GameParams::default());
        }
        let s = Scenario::load("5v5").unwrap();
        assert_eq!((s.red_count(), s.blue_count()), (5, 5));
        assert_eq!(s.blue_start[1], [14.7, 0.7]);
    }

    #[test]
    fn line_scenarios_follow_spec_1_9() {
        // line-3v3 is the paper's 3v3.
        let mut line = Scenario::load("line-3v3").unwrap();
        let paper = Scenario::load("3v3").unwrap();
        line.name = paper.name.clone();
        line.description = paper.description.clone();
        assert_eq!(line, paper);
        let one = Scenario::line(1, 2);
        assert_eq!(one.red_start, vec![[0.0, 1.0]]);
        assert_eq!(one.blue_start, vec![[15.0, 1.0], [15.0, 0.0]]);
        for bad in ["line-0v3", "line-3v0", "line-65v2", "line-3x3", "line-v3"] {
            let e = Scenario::load(bad).unwrap_err();
            assert!(e.is_input(), "{bad}: {e}");
        }
        // Beyond the joint form's 2^20 actions a scenario is still valid
        // (the factored form solves it; the joint form refuses: tests/it/factored.rs).
        assert_eq!(Scenario::load("line-64v64").unwrap().red_count(), 64);
    }

    #[test]
    fn bad_scenarios_are_input_errors() {
        let base = "name='x'\nred_start=[[0,0]]\nred_end=[[1,0]]\nblue_start=[[5,0],[5,1]]\nblue_end=[[4,0],[4,1]]\n";
        assert!(Scenario::from_toml(base, "f.toml").is_ok());
        let e = Scenario::from_toml(&format!("{base}colour='red'\n"), "f.toml").unwrap_err();
        assert!(e.is_input() && e.to_string().contains("colour"), "{e}");
        let e = Scenario::from_toml(&format!("{base}[params]\ngamma=1.0\n"), "f.toml").unwrap_err();
        assert!(e.to_string().contains("gamma"), "{e}");
        let e = Scenario::from_toml(&base.replace("red_end=[[1,0]]", "red_end=[]"), "f.toml")
            .unwrap_err();
        assert!(e.to_string().contains("red_end"), "{e}");
        let e = Scenario::from_toml("name='x'\nred_start=[[0,0]\n", "f.toml").unwrap_err();
        assert!(e.to_string().contains("f.toml: line 2"), "{e}");
        // A point is exactly [x, y]: a third (or a missing) coordinate is an
        // error naming the line of blue_start, never silently dropped.
        for (bad, count) in [
            ("[[5,0,50],[5,1]]", "3 coordinates"),
            ("[[5],[5,1]]", "1 coordinate,"),
        ] {
            let text = base.replace("blue_start=[[5,0],[5,1]]", &format!("blue_start={bad}"));
            let e = Scenario::from_toml(&text, "f.toml")
                .unwrap_err()
                .to_string();
            assert!(e.contains("f.toml: line 4") && e.contains(count), "{e}");
        }
        for name in ["", ".tmp-host-1-x", "a/b", "x y"] {
            let text = base.replace("name='x'", &format!("name={name:?}"));
            let e = Scenario::from_toml(&text, "f.toml")
                .unwrap_err()
                .to_string();
            assert!(
                e.contains("f.toml") && e.contains("`name`"),
                "{name:?}: {e}"
            );
        }
        let e = Scenario::load("6v6").unwrap_err();
        assert!(e.is_input() && e.to_string().contains("3v3"), "{e}");
    }
}
