//! The game's parameters (SPEC §1.2–1.4, §1.10) with the SPEC's defaults:
//! every physical parameter is a key of [`GameParams`]. A scenario file may
//! set any of them in a `[params]` table, and the command line may override
//! them with `--set key=value` (applied after the file, so the command line
//! wins); each is validated before any work starts.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::input::Override;

/// How jamming turns into Red's reward (SPEC §1.10, key `physics`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Physics {
    /// r = Σ_j ω_j JSR_j: additive over jammers (SPEC §1.4).
    #[default]
    Jsr,
    /// r = Σ_j ω_j [JSR_j ≥ jsr_threshold]: a node is cut off or not.
    Outage,
    /// r = Σ_j ω_j (log2(1 + SNR_j) − log2(1 + SINR_j)): the rate denied.
    Rate,
}

impl Physics {
    pub const ALL: [Physics; 3] = [Physics::Jsr, Physics::Outage, Physics::Rate];

    pub fn as_str(&self) -> &'static str {
        match self {
            Physics::Jsr => "jsr",
            Physics::Outage => "outage",
            Physics::Rate => "rate",
        }
    }

    /// Whether the reward is a sum over jammers (SPEC §1.8): only then do
    /// the factored referee, product-policy best responses and additive
    /// heads or critics apply.
    pub fn is_additive(&self) -> bool {
        *self == Physics::Jsr
    }
}

impl std::str::FromStr for Physics {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Physics, String> {
        Physics::ALL
            .into_iter()
            .find(|p| p.as_str() == s)
            .ok_or_else(|| format!("key `physics` expects one of jsr, outage, rate, got `{s}`"))
    }
}

impl std::fmt::Display for Physics {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// The game parameters added after runs were first stored: a run id's hash
/// leaves them out while they hold their default, so older ids stay valid.
pub const ADDED_PARAM_KEYS: &[&str] = &["physics", "jsr_threshold", "snr_1km"];

/// The physical and game parameters of SPEC §1.2–1.5 and §1.10.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GameParams {
    /// UAV speed in metres per second (paper Table 1).
    pub speed_mps: f64,
    /// Seconds of flight per decision step.
    pub step_s: f64,
    /// P_jam / P_signal: jammer power over Blue's link power.
    pub power_ratio: f64,
    /// Path-loss exponent: received power ∝ P / d^alpha.
    pub alpha: f64,
    /// Weight ω of the cluster head in the reward.
    pub w_head: f64,
    /// Weight ω of every other Blue node.
    pub w_member: f64,
    /// Reward to Red when Blue changes its cluster head (b ≠ h).
    pub switch_cost: f64,
    /// Discount factor.
    pub gamma: f64,
    /// Blue's cluster head in the initial state s_0 = (0, initial_head).
    pub initial_head: usize,
    /// How jamming turns into reward (SPEC §1.10).
    pub physics: Physics,
    /// `outage`: the JSR at which a node is cut off.
    pub jsr_threshold: f64,
    /// `rate`: a link's signal-to-noise ratio at 1 km, unjammed.
    pub snr_1km: f64,
}

impl Default for GameParams {
    fn default() -> Self {
        GameParams {
            speed_mps: 5.0,
            step_s: 20.0,
            power_ratio: 100.0,
            alpha: 2.0,
            w_head: 1.0,
            w_member: 0.5,
            switch_cost: 0.5,
            gamma: 0.99,
            initial_head: 0,
            physics: Physics::Jsr,
            jsr_threshold: 1.0,
            snr_1km: 100.0,
        }
    }
}

/// What each key means, for error messages and `--help`.
pub const GAME_PARAM_KEYS: &[(&str, &str)] = &[
    ("speed_mps", "UAV speed, m/s (> 0; default 5)"),
    ("step_s", "seconds per decision step (> 0; default 20)"),
    (
        "power_ratio",
        "jammer-to-signal power ratio (> 0; default 100)",
    ),
    ("alpha", "path-loss exponent (> 0; default 2)"),
    (
        "w_head",
        "reward weight of Blue's cluster head (>= 0; default 1.0)",
    ),
    (
        "w_member",
        "reward weight of every other Blue node (>= 0; default 0.5)",
    ),
    (
        "switch_cost",
        "reward to Red when Blue changes head (finite; default 0.5)",
    ),
    ("gamma", "discount factor (in [0, 1); default 0.99)"),
    (
        "initial_head",
        "Blue's head in s_0 (integer in [0, N); default 0)",
    ),
    (
        "physics",
        "reward model: jsr (additive JSR), outage (threshold) or rate (Shannon rate); default jsr",
    ),
    (
        "jsr_threshold",
        "outage: JSR at which a node is cut off (> 0; default 1.0, i.e. 0 dB)",
    ),
    (
        "snr_1km",
        "rate: unjammed SNR of a 1 km link (> 0; default 100, i.e. 20 dB)",
    ),
];

/// The valid keys as one comma-separated list, for messages.
pub fn game_param_key_list() -> String {
    GAME_PARAM_KEYS
        .iter()
        .map(|(k, _)| *k)
        .collect::<Vec<_>>()
        .join(", ")
}

/// A short rendering of a TOML value for messages (`0.5`, `"abc"`).
fn value_text(v: &toml::Value) -> String {
    v.to_string()
}

impl GameParams {
    /// Sets one parameter from a typed value. Integers are accepted where a
    /// float is expected (`speed_mps=5`). The error says what was expected;
    /// on error the parameters are unchanged.
    pub fn set(&mut self, key: &str, value: &toml::Value) -> std::result::Result<(), String> {
        let float = |v: &toml::Value| match v {
            toml::Value::Float(f) => Some(*f),
            toml::Value::Integer(i) => Some(*i as f64),
            _ => None,
        };
        let slot = match key {
            "speed_mps" => &mut self.speed_mps,
            "step_s" => &mut self.step_s,
            "power_ratio" => &mut self.power_ratio,
            "alpha" => &mut self.alpha,
            "w_head" => &mut self.w_head,
            "w_member" => &mut self.w_member,
            "switch_cost" => &mut self.switch_cost,
            "gamma" => &mut self.gamma,
            "jsr_threshold" => &mut self.jsr_threshold,
            "snr_1km" => &mut self.snr_1km,
            "physics" => {
                return match value {
                    toml::Value::String(text) => {
                        self.physics = text.parse()?;
                        Ok(())
                    }
                    other => Err(format!(
                        "key `physics` expects one of jsr, outage, rate, got `{}`",
                        value_text(other)
                    )),
                };
            }
            "initial_head" => {
                return match value {
                    toml::Value::Integer(i) if *i >= 0 => {
                        self.initial_head = *i as usize;
                        Ok(())
                    }
                    other => Err(format!(
                        "key `initial_head` expects a non-negative integer, got `{}`",
                        value_text(other)
                    )),
                };
            }
            _ => {
                return Err(format!(
                    "unknown key `{key}`; valid keys are {}",
                    game_param_key_list()
                ));
            }
        };
        *slot = float(value)
            .ok_or_else(|| format!("key `{key}` expects a number, got `{}`", value_text(value)))?;
        Ok(())
    }

    /// Applies one `key=value` override (the text after `--set`).
    pub fn apply_override(&mut self, assignment: &str) -> Result<()> {
        let o = Override::parse(assignment)?;
        self.set(&o.key, &o.value)
            .map_err(|m| Error::input(o.origin(), m))
    }

    /// Checks every value against its range. `blue_nodes` is N, for
    /// `initial_head`; `origin` names where the values came from.
    pub fn validate(&self, blue_nodes: usize, origin: &str) -> Result<()> {
        let positive = [
            ("speed_mps", self.speed_mps),
            ("step_s", self.step_s),
            ("power_ratio", self.power_ratio),
            ("alpha", self.alpha),
            ("jsr_threshold", self.jsr_threshold),
            ("snr_1km", self.snr_1km),
        ];
        for (key, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::input(
                    origin,
                    format!("key `{key}` must be a finite number > 0, got {v}"),
                ));
            }
        }
        for (key, v) in [("w_head", self.w_head), ("w_member", self.w_member)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::input(
                    origin,
                    format!("key `{key}` must be a finite number >= 0, got {v}"),
                ));
            }
        }
        if !self.switch_cost.is_finite() {
            return Err(Error::input(
                origin,
                format!("key `switch_cost` must be finite, got {}", self.switch_cost),
            ));
        }
        if !(self.gamma.is_finite() && (0.0..1.0).contains(&self.gamma)) {
            return Err(Error::input(
                origin,
                format!("key `gamma` must be in [0, 1), got {}", self.gamma),
            ));
        }
        if self.initial_head >= blue_nodes {
            return Err(Error::input(
                origin,
                format!(
                    "key `initial_head` must be a Blue node index in [0, {blue_nodes}), got {}",
                    self.initial_head
                ),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overrides_parse_and_validate() {
        let mut p = GameParams::default();
        p.apply_override("gamma=0.9").unwrap();
        p.apply_override("speed_mps=7").unwrap();
        p.apply_override("initial_head=2").unwrap();
        assert_eq!((p.gamma, p.speed_mps, p.initial_head), (0.9, 7.0, 2));
        assert!(p.validate(3, "x").is_ok());
        assert!(
            p.validate(2, "x")
                .unwrap_err()
                .to_string()
                .contains("initial_head")
        );
    }

    #[test]
    fn bad_overrides_name_the_key() {
        let mut p = GameParams::default();
        let e = p.apply_override("gama=0.9").unwrap_err().to_string();
        assert!(
            e.contains("unknown key `gama`") && e.contains("gamma"),
            "{e}"
        );
        let e = p.apply_override("gamma=fast").unwrap_err().to_string();
        assert!(e.contains("gamma"), "{e}");
        let e = p
            .apply_override("initial_head=1.5")
            .unwrap_err()
            .to_string();
        assert!(e.contains("initial_head"), "{e}");
        let e = p.apply_override("gamma").unwrap_err().to_string();
        assert!(e.contains("key=value"), "{e}");
        p.apply_override("gamma=1.0").unwrap();
        assert!(
            p.validate(3, "x")
                .unwrap_err()
                .to_string()
                .contains("gamma")
        );
        let mut p = GameParams::default();
        p.apply_override("speed_mps=-1").unwrap();
        assert!(
            p.validate(3, "x")
                .unwrap_err()
                .to_string()
                .contains("speed_mps")
        );
        // Failed overrides leave the parameters as they were.
        let mut p = GameParams::default();
        let _ = p.apply_override("initial_head=-1");
        assert_eq!(p, GameParams::default());
    }
}
