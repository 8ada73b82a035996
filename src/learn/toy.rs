//! A learner of the tests only (`algorithm = "toy"`, registered under
//! `#[cfg(test)]`): it plays uniformly at random and never trains. It is
//! added exactly as a new learner is — this file and one `learners!` line
//! in `mod.rs` — and the crate's test `adding_a_learner_is_its_file_and_one_line`
//! (`src/lib.rs`) checks that the config, the `--algorithm` help, the
//! report's keys, the palette and the run pipeline all pick it up from
//! there.

use serde::{Deserialize, Serialize};

use super::uniform::UniformPlayer;
use super::{Learner, LearnerConfig, TrainContext, section_toml};
use crate::error::{Error, Result};
use crate::game::Game;
use crate::lp::Backend;

/// No key was ever renamed or added later.
pub const KEY_ALIASES: &[(&str, &str)] = &[];
pub const ADDED_KEYS: &[&str] = &[];

/// Table `[toy]`: the episodes it claims to train (it trains none).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ToyConfig {
    pub episodes: usize,
}

impl Default for ToyConfig {
    fn default() -> Self {
        ToyConfig { episodes: 1 }
    }
}

impl LearnerConfig for ToyConfig {
    fn validate(&self, origin: &str) -> Result<()> {
        if self.episodes == 0 {
            return Err(Error::input(
                format!("{origin}: key `episodes`"),
                "must be at least 1",
            ));
        }
        Ok(())
    }
    fn episodes(&self, _game: &Game) -> usize {
        self.episodes
    }
    fn train(&self, ctx: &mut TrainContext) -> Result<Box<dyn Learner>> {
        let mut player = UniformPlayer::new(ctx.game)?;
        ctx.checkpoint(self.episodes, &mut player)?;
        Ok(Box::new(player))
    }
    fn step_cost_us(&self, _game: &Game, _lp: Backend) -> f64 {
        1.0
    }
    fn to_toml(&self) -> toml::Value {
        section_toml(self)
    }
}
