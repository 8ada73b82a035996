//! Reference row, exact and without training (SPEC §4): the uniform-random
//! policy on both sides (`algorithm = "uniform"`). It runs through the same
//! pipeline as the learners, so the store and the report put it beside
//! them: it is the quality any learner must beat, and its exploitability is
//! the first threshold of the time-to-quality table. One checkpoint, at
//! episode 0.

use serde::{Deserialize, Serialize};

use super::{
    Decision, Learner, LearnerConfig, RedMix, RedTable, TrainContext, ViewAt, section_toml,
};
use crate::error::Result;
use crate::game::{Game, State};
use crate::lp::Backend;
use crate::referee::joint::PolicyTable;
use crate::rng::Rng64;

/// No keys were ever renamed or added.
pub const KEY_ALIASES: &[(&str, &str)] = &[];
pub const ADDED_KEYS: &[&str] = &[];

/// The uniform-random reference (table `[uniform]`, no keys).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UniformConfig {}

impl LearnerConfig for UniformConfig {
    fn validate(&self, _origin: &str) -> Result<()> {
        Ok(())
    }
    fn episodes(&self, _game: &Game) -> usize {
        0
    }
    fn train(&self, ctx: &mut TrainContext) -> Result<Box<dyn Learner>> {
        let mut player = UniformPlayer::new(ctx.game)?;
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

/// Plays uniformly at random on both sides; its value is the exact
/// J(uniform, uniform). Red's strategy is the joint uniform where the joint
/// form fits (as its stored results were made), else per jammer.
pub struct UniformPlayer {
    red: RedMix,
    blue: Vec<f64>,
    /// J(uniform, uniform) per state, T×N (+ the terminal row).
    values: ndarray::Array2<f64>,
}

impl UniformPlayer {
    pub fn new(game: &Game) -> Result<Self> {
        let (a, m, n) = (game.num_actions(), game.red_count(), game.blue_count());
        let red = if a > 0 {
            RedMix::Joint(vec![1.0 / a as f64; a])
        } else {
            RedMix::Product(vec![1.0 / n as f64; m * n])
        };
        let table = RedTable::from_fn(game, |_| red.clone())?;
        let values = crate::referee::evaluate(game, &table, &PolicyTable::uniform(game, n))?;
        Ok(UniformPlayer {
            red,
            blue: vec![1.0 / n as f64; n],
            values,
        })
    }
}

impl Learner for UniformPlayer {
    fn views(&self) -> usize {
        1
    }
    fn view_thread(&self, _: usize) -> Option<usize> {
        None
    }
    fn view(&mut self, _: usize, s: State) -> Result<ViewAt> {
        Ok(ViewAt {
            red: self.red.clone(),
            blue: self.blue.clone(),
            value: self.values[[s.t, s.head]],
        })
    }
    fn decision(&mut self, s: State) -> Result<Decision> {
        Ok(Decision {
            red: self.red.clone(),
            value: self.values[[s.t, s.head]],
            view: 0,
        })
    }
    fn decide(&mut self, _s: State, rng: &mut Rng64, targets: &mut [usize]) -> Result<()> {
        use rand::Rng as _;
        let n = self.blue.len();
        match &self.red {
            RedMix::Joint(x) => {
                let mut a = rng.random_range(0..x.len());
                for t in targets.iter_mut() {
                    *t = a % n;
                    a /= n;
                }
            }
            RedMix::Product(_) | RedMix::Support(_) => {
                targets.iter_mut().for_each(|t| *t = rng.random_range(0..n))
            }
        }
        Ok(())
    }
    fn blue_decision(&mut self, _s: State) -> Result<Option<Vec<f64>>> {
        Ok(Some(self.blue.clone()))
    }
}
