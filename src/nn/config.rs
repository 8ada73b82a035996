//! Network hyper-parameters shared by every learner's networks.
//!
//! Defaults and why (the paper, §4.1, fixes only "two hidden layers", Adam
//! and the learning rate):
//! - `hidden = [64, 64]`: two hidden layers as in the paper; 64 units because
//!   the game has at most T·N = 250 distinct states and ≤ 71 input features,
//!   so wider layers only add cost — the 5v5 Q-network's 64 × 15 625 output
//!   layer is already a million weights.
//! - `activation = "relu"`: the common default for DQN/actor–critic MLPs;
//!   weights get He initialisation (Xavier for `tanh`).
//! - `lr = 0.0005`: the paper's Adam learning rate.
//! - `clip_norm = none`: the paper does not clip; set e.g. `10.0` to rescale
//!   the global gradient norm down to that value before each Adam step.

use serde::{Deserialize, Serialize};

use super::mlp::Activation;
use crate::{Error, Result};

/// Hyper-parameters of one network and its optimiser.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NetConfig {
    /// Widths of the hidden layers, input side first. Empty = linear model.
    pub hidden: Vec<usize>,
    /// Hidden-layer activation; the output layer is always linear.
    pub activation: Activation,
    /// Adam learning rate.
    pub lr: f64,
    /// If set, gradients are rescaled so their global L2 norm is at most this.
    pub clip_norm: Option<f64>,
}

impl Default for NetConfig {
    fn default() -> Self {
        NetConfig {
            hidden: vec![64, 64],
            activation: Activation::Relu,
            lr: 5e-4,
            clip_norm: None,
        }
    }
}

impl NetConfig {
    /// Bytes a network of this config takes while training (f32): weights,
    /// gradients and Adam's two moments, plus a batch's activations and
    /// deltas. In f64 so absurd widths are sized, not overflowed.
    pub fn training_bytes(&self, inputs: usize, outputs: usize, batch: usize) -> f64 {
        let sizes: Vec<f64> = std::iter::once(inputs)
            .chain(self.hidden.iter().copied())
            .chain(std::iter::once(outputs))
            .map(|w| w as f64)
            .collect();
        let params: f64 = sizes.windows(2).map(|w| (w[0] + 1.0) * w[1]).sum();
        let units: f64 = sizes.iter().sum();
        params * 4.0 * 4.0 + batch as f64 * units * 4.0 * 3.0
    }

    /// Rejects impossible values. `origin` names where the table came from
    /// (file and table, e.g. `"exp.toml [m2ac.actor]"`); the error adds the key.
    pub fn validate(&self, origin: &str) -> Result<()> {
        let at = |key: &str| format!("{origin}: key `{key}`");
        if let Some(pos) = self.hidden.iter().position(|&w| w == 0) {
            return Err(Error::input(
                at("hidden"),
                format!("width at position {pos} is 0; every hidden width must be at least 1"),
            ));
        }
        if !(self.lr.is_finite() && self.lr > 0.0) {
            return Err(Error::input(
                at("lr"),
                format!("learning rate {} must be a finite number > 0", self.lr),
            ));
        }
        if let Some(c) = self.clip_norm
            && !(c.is_finite() && c > 0.0)
        {
            return Err(Error::input(
                at("clip_norm"),
                format!("clip norm {c} must be a finite number > 0 (or omit the key)"),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_is_valid_and_matches_paper() {
        let c = NetConfig::default();
        c.validate("t").unwrap();
        assert_eq!(c.hidden.len(), 2);
        assert_eq!(c.lr, 0.0005);
    }

    #[test]
    fn rejects_impossible_values_naming_the_key() {
        let bad = [
            (
                NetConfig {
                    hidden: vec![64, 0],
                    ..Default::default()
                },
                "hidden",
            ),
            (
                NetConfig {
                    lr: 0.0,
                    ..Default::default()
                },
                "lr",
            ),
            (
                NetConfig {
                    lr: -1.0,
                    ..Default::default()
                },
                "lr",
            ),
            (
                NetConfig {
                    lr: f64::NAN,
                    ..Default::default()
                },
                "lr",
            ),
            (
                NetConfig {
                    clip_norm: Some(f64::INFINITY),
                    ..Default::default()
                },
                "clip_norm",
            ),
            (
                NetConfig {
                    clip_norm: Some(0.0),
                    ..Default::default()
                },
                "clip_norm",
            ),
        ];
        for (cfg, key) in bad {
            let e = cfg.validate("file.toml [net]").unwrap_err();
            assert!(e.is_input());
            assert!(e.to_string().contains(&format!("`{key}`")), "{e}");
            assert!(e.to_string().contains("file.toml [net]"), "{e}");
        }
    }

    #[test]
    fn unknown_keys_are_errors_and_missing_keys_default() {
        let e = serde_json::from_str::<NetConfig>(r#"{"hiden": [3]}"#);
        assert!(e.is_err());
        let c: NetConfig = serde_json::from_str(r#"{"activation": "tanh"}"#).unwrap();
        assert_eq!(c.activation, Activation::Tanh);
        assert_eq!(c.hidden, vec![64, 64]);
        let c: NetConfig = toml::from_str("hidden = [8]\nclip_norm = 1.5").unwrap();
        assert_eq!((c.hidden, c.clip_norm), (vec![8], Some(1.5)));
    }
}
