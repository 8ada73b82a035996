//! The paper's published numbers (`experiments/published.toml`): Table 4
//! training times, the 0.05 s decision bound, the < 50 % training-time claim
//! and the machine they were measured on. The numbers live only in that
//! file; the report reads them from there.

use std::collections::BTreeMap;
use std::path::Path;

use serde::Deserialize;

use super::algorithm_keys;
use crate::{Error, Result};

/// The published numbers the report compares against.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Published {
    /// The machine and language of the paper's timings.
    pub machine: String,
    /// Decision-time bound every condition met in the paper, seconds.
    pub decision_bound_s: f64,
    /// The paper's claim: M2AC's training time is below this fraction of
    /// the baselines'.
    pub train_time_ratio_claim: f64,
    /// Table 4 in minutes: size ("3v3") → algorithm key ("m2ac",
    /// "m2dqn-ds", …) → minutes.
    pub train_minutes: BTreeMap<String, BTreeMap<String, f64>>,
}

/// The copy of `experiments/published.toml` built into the binary, used when
/// no `--published` file is given (e.g. at the end of a sweep).
pub const BUILT_IN: &str = include_str!("../../experiments/published.toml");

impl Published {
    /// Reads and checks a published-numbers file.
    pub fn load(path: &Path) -> Result<Published> {
        let origin = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| Error::input(origin.clone(), format!("cannot read: {e}")))?;
        Published::parse(&text, &origin)
    }

    /// Parses and checks published numbers; `origin` names the source in
    /// errors.
    pub fn parse(text: &str, origin: &str) -> Result<Published> {
        let p: Published = toml::from_str(text)
            .map_err(|e| Error::input(origin, format!("not a published-numbers file: {e}")))?;
        p.validate(origin)?;
        Ok(p)
    }

    /// The built-in copy of `experiments/published.toml`.
    pub fn built_in() -> Result<Published> {
        Published::parse(BUILT_IN, "experiments/published.toml (built in)")
    }

    /// Checks every number is positive and finite and every algorithm key
    /// is one the report knows.
    pub fn validate(&self, origin: &str) -> Result<()> {
        let positive = |v: f64| v.is_finite() && v > 0.0;
        if !positive(self.decision_bound_s) {
            return Err(Error::input(
                format!("{origin}: key `decision_bound_s`"),
                "a positive number of seconds",
            ));
        }
        if !positive(self.train_time_ratio_claim) {
            return Err(Error::input(
                format!("{origin}: key `train_time_ratio_claim`"),
                "a positive fraction (0.5 = 50 %)",
            ));
        }
        for (size, row) in &self.train_minutes {
            for (key, minutes) in row {
                if !algorithm_keys().contains(&key.as_str()) {
                    return Err(Error::input(
                        format!("{origin}: key `train_minutes.{size}.{key}`"),
                        format!("one of {}", algorithm_keys().join(", ")),
                    ));
                }
                if !positive(*minutes) {
                    return Err(Error::input(
                        format!("{origin}: key `train_minutes.{size}.{key}`"),
                        "a positive number of minutes",
                    ));
                }
            }
        }
        Ok(())
    }

    /// Published training minutes of `key` at `size`, if the paper has it.
    pub fn minutes(&self, size: &str, key: &str) -> Option<f64> {
        self.train_minutes.get(size)?.get(key).copied()
    }
}

/// Minutes as the paper prints them, h:mm.
pub fn hmm(minutes: f64) -> String {
    let m = minutes.round() as i64;
    format!("{}:{:02}", m / 60, m % 60)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn built_in_file_holds_table_4() {
        let p = Published::built_in().expect("built-in published numbers parse");
        assert_eq!(p.minutes("3v3", "m2ac"), Some(110.0));
        assert_eq!(hmm(p.minutes("5v5", "m2dqn-ipm").unwrap_or(0.0)), "44:15");
        assert_eq!(p.decision_bound_s, 0.05);
    }

    #[test]
    fn unknown_algorithm_key_is_an_input_error() {
        let text = BUILT_IN.replace("maql-ds = 265", "maql-xx = 265");
        let e = Published::parse(&text, "p.toml").expect_err("unknown key");
        assert!(e.is_input() && e.to_string().contains("maql-xx"), "{e}");
    }
}
