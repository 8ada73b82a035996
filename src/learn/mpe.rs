//! Reference row, exact and without training (SPEC §4): the Markov perfect
//! equilibrium itself (`algorithm = "mpe"`), played by the
//! [`EquilibriumPlayer`]: exploitability 0 on both sides, beside the
//! learners in the store and the report. One checkpoint, at episode 0.

use serde::{Deserialize, Serialize};

use super::{EquilibriumPlayer, Learner, LearnerConfig, Referee, TrainContext, section_toml};
use crate::error::Result;
use crate::game::Game;
use crate::lp::Backend;

/// No keys were ever renamed or added.
pub const KEY_ALIASES: &[(&str, &str)] = &[];
pub const ADDED_KEYS: &[&str] = &[];

/// The equilibrium reference (table `[mpe]`, no keys).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MpeConfig {}

impl LearnerConfig for MpeConfig {
    fn validate(&self, _origin: &str) -> Result<()> {
        Ok(())
    }
    fn episodes(&self, _game: &Game) -> usize {
        0
    }
    fn train(&self, ctx: &mut TrainContext) -> Result<Box<dyn Learner>> {
        // The reference is the exact solution itself, not a learner.
        let eq = Referee::solve(ctx.game, ctx.lp_form())?;
        let mut player = EquilibriumPlayer::new(ctx.game, eq);
        ctx.checkpoint(0, &mut player)?;
        Ok(Box::new(player))
    }
    fn step_cost_us(&self, _game: &Game, _lp: Backend) -> f64 {
        0.0
    }
    fn to_toml(&self) -> toml::Value {
        section_toml(self)
    }
}
