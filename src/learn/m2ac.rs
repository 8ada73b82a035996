//! Placeholder until the learner lands.

use serde::{Deserialize, Serialize};

use super::{Learner, TrainContext};
use crate::error::{Error, Result};

/// Hyper-parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct M2acConfig {
    /// Training episodes.
    pub episodes: usize,
}

impl Default for M2acConfig {
    fn default() -> Self {
        M2acConfig { episodes: 100 }
    }
}

impl M2acConfig {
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

pub fn train(_cfg: &M2acConfig, _ctx: &mut TrainContext) -> Result<Box<dyn Learner>> {
    Err(Error::Model {
        what: "m2ac".into(),
        message: "not implemented yet".into(),
    })
}
