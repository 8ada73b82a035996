//! Placeholder until the learner lands.

use serde::{Deserialize, Serialize};

use super::{Learner, TrainContext};
use crate::error::{Error, Result};

/// Hyper-parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MaqlConfig {
    /// Training episodes.
    pub episodes: usize,
}

impl Default for MaqlConfig {
    fn default() -> Self {
        MaqlConfig { episodes: 100 }
    }
}

impl MaqlConfig {
    pub fn validate(&self, origin: &str) -> Result<()> {
        if self.episodes == 0 {
            return Err(Error::input(
                format!("{origin}: key `episodes`"),
                "must be at least 1",
            ));
        }
        Ok(())
    }
}

pub fn train(_cfg: &MaqlConfig, _ctx: &mut TrainContext) -> Result<Box<dyn Learner>> {
    Err(Error::Model {
        what: "maql".into(),
        message: "not implemented yet".into(),
    })
}
