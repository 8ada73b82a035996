//! A reference "learner" that plays the exact equilibrium (SPEC §1.5): Red's
//! and Blue's MPE strategies as its one view, V* as its value. Its judged
//! numbers are known in closed form (exploitability 0, value estimate =
//! J against the equilibrium Blue = V*_0), which makes it the yardstick for
//! the run pipeline, the store and the report, and a zero-exploitability
//! baseline beside the learners.

use super::{Decision, Learner, Referee, ViewAt};
use crate::error::Result;
use crate::game::{Game, State};
use crate::rng::Rng64;

/// Plays the referee's equilibrium on both sides (joint or per jammer, in
/// the referee's form).
pub struct EquilibriumPlayer {
    game: Game,
    eq: Referee,
}

impl EquilibriumPlayer {
    pub fn new(game: &Game, eq: Referee) -> Self {
        EquilibriumPlayer {
            game: game.clone(),
            eq,
        }
    }
}

impl Learner for EquilibriumPlayer {
    /// Reported as the tabular learner: it is what MAQL converges to.
    fn views(&self) -> usize {
        1
    }
    fn view_thread(&self, _: usize) -> Option<usize> {
        None
    }
    fn view(&mut self, _: usize, s: State) -> Result<ViewAt> {
        Ok(ViewAt {
            red: self.eq.red.at(s),
            blue: self.eq.blue.at(s).to_vec(),
            value: self.eq.value(s),
        })
    }
    fn decision(&mut self, s: State) -> Result<Decision> {
        Ok(Decision {
            red: self.eq.red.at(s),
            value: self.eq.value(s),
            view: 0,
        })
    }
    fn decide(&mut self, s: State, rng: &mut Rng64, targets: &mut [usize]) -> Result<()> {
        self.eq.red.sample(&self.game, s, rng, targets);
        Ok(())
    }
    fn blue_decision(&mut self, s: State) -> Result<Option<Vec<f64>>> {
        Ok(Some(self.eq.blue.at(s).to_vec()))
    }
}
