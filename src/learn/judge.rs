//! Judging a learner exactly (SPEC §1.6): its views and its decision policy
//! as policy tables over every state, judged by the referee. Pure functions
//! of the learner's answers; nothing here trains.

use super::Learner;
use crate::error::Result;
use crate::game::{Game, State};
use crate::referee::joint::PolicyTable;
use crate::referee::{self, RedTable, Referee, states};

/// Red's and Blue's policy tables of view k.
pub fn view_tables(
    game: &Game,
    learner: &mut dyn Learner,
    k: usize,
) -> Result<(RedTable, PolicyTable)> {
    let mut red = Vec::with_capacity(game.steps() * game.blue_count());
    let mut blue = Vec::with_capacity(red.capacity());
    for s in states(game) {
        let v = learner.view(k, s)?;
        red.push(v.red);
        blue.push(v.blue);
    }
    let n = game.blue_count();
    let at = |s: State| s.t * n + s.head;
    Ok((
        RedTable::from_fn(game, |s| red[at(s)].clone())?,
        PolicyTable::blue_from_fn(game, |s| blue[at(s)].clone())?,
    ))
}

/// The table of Red's decision policy.
pub fn decision_table(game: &Game, learner: &mut dyn Learner) -> Result<RedTable> {
    let mut red = Vec::with_capacity(game.steps() * game.blue_count());
    for s in states(game) {
        red.push(learner.decision(s)?.red);
    }
    let n = game.blue_count();
    RedTable::from_fn(game, |s| red[s.t * n + s.head].clone())
}

/// The table of Blue's decision policy, for learners that have one.
pub fn blue_decision_table(game: &Game, learner: &mut dyn Learner) -> Result<Option<PolicyTable>> {
    let mut blue = Vec::with_capacity(game.steps() * game.blue_count());
    for s in states(game) {
        match learner.blue_decision(s)? {
            Some(y) => blue.push(y),
            None => return Ok(None),
        }
    }
    let n = game.blue_count();
    PolicyTable::blue_from_fn(game, |s| blue[s.t * n + s.head].clone()).map(Some)
}

/// The exact judgement of a learner's decision policy.
#[derive(Debug, Clone, PartialEq)]
pub struct Judgement {
    pub value_estimate_s0: f64,
    pub exploitability: f64,
    pub j_vs_mpe_blue: f64,
    /// Exploitability of the learner's Blue policy (None without one).
    pub blue_exploitability: Option<f64>,
    pub decision_table: RedTable,
}

/// Judges the decision policy against the referee (SPEC §1.6), and the
/// learner's Blue policy where it has one.
pub fn judge(game: &Game, referee: &Referee, learner: &mut dyn Learner) -> Result<Judgement> {
    let s0 = game.initial_state();
    let table = decision_table(game, learner)?;
    let exploitability = referee::red_exploitability(game, referee, &table)?;
    let j = referee::evaluate(game, &table, &referee.blue)?;
    let blue_exploitability = match blue_decision_table(game, learner)? {
        Some(blue) => Some(referee::blue_exploitability(game, referee, &blue)?),
        None => None,
    };
    Ok(Judgement {
        value_estimate_s0: learner.value_estimate(s0)?,
        exploitability,
        j_vs_mpe_blue: j[[s0.t, s0.head]],
        blue_exploitability,
        decision_table: table,
    })
}
