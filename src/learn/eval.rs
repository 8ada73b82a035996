//! Judging a learner exactly (SPEC §1.6): its views and its decision
//! policy as policy tables over every state, and the exploitability of the
//! decision policy against the exact equilibrium. Pure functions of the
//! learner's answers; nothing here trains.

use super::Learner;
use crate::error::Result;
use crate::exact::{self, Equilibrium, PolicyTable};
use crate::game::{Game, State};
use crate::rng::argmax;

/// Red's and Blue's policy tables of view k.
pub fn view_tables(
    game: &Game,
    learner: &mut dyn Learner,
    k: usize,
) -> Result<(PolicyTable, PolicyTable)> {
    let mut red = Vec::with_capacity(game.steps() * game.blue_count());
    let mut blue = Vec::with_capacity(red.capacity());
    for t in 0..game.steps() {
        for head in 0..game.blue_count() {
            let v = learner.view(k, State { t, head })?;
            red.push(v.red);
            blue.push(v.blue);
        }
    }
    let n = game.blue_count();
    let at = |s: State| s.t * n + s.head;
    Ok((
        PolicyTable::red_from_fn(game, |s| red[at(s)].clone())?,
        PolicyTable::blue_from_fn(game, |s| blue[at(s)].clone())?,
    ))
}

/// The table of Red's decision policy.
pub fn decision_table(game: &Game, learner: &mut dyn Learner) -> Result<PolicyTable> {
    let mut red = Vec::with_capacity(game.steps() * game.blue_count());
    for t in 0..game.steps() {
        for head in 0..game.blue_count() {
            red.push(learner.decision(State { t, head })?.red);
        }
    }
    let n = game.blue_count();
    PolicyTable::red_from_fn(game, |s| red[s.t * n + s.head].clone())
}

/// The deterministic policy playing the most probable action of `table`.
pub fn greedy_table(game: &Game, table: &PolicyTable) -> Result<PolicyTable> {
    if table.width() == game.num_actions() {
        PolicyTable::red_pure(game, |s| argmax(table.at(s)))
    } else {
        PolicyTable::blue_pure(game, |s| argmax(table.at(s)))
    }
}

/// The table of Blue's decision policy, for learners that have one.
pub fn blue_decision_table(game: &Game, learner: &mut dyn Learner) -> Result<Option<PolicyTable>> {
    let mut blue = Vec::with_capacity(game.steps() * game.blue_count());
    for t in 0..game.steps() {
        for head in 0..game.blue_count() {
            match learner.blue_decision(State { t, head })? {
                Some(y) => blue.push(y),
                None => return Ok(None),
            }
        }
    }
    let n = game.blue_count();
    PolicyTable::blue_from_fn(game, |s| blue[s.t * n + s.head].clone()).map(Some)
}

/// Exploitability of a Blue policy μ (SPEC §1.6): max_π J(π, μ) − V*_0,
/// Red's exact best response to it.
pub fn blue_exploitability(game: &Game, eq: &Equilibrium, blue: &PolicyTable) -> Result<f64> {
    let s0 = game.initial_state();
    let (br, _) = exact::red_best_response(game, blue)?;
    Ok(br[[s0.t, s0.head]] - eq.value(s0))
}

/// The exact judgement of a learner's decision policy.
#[derive(Debug, Clone, PartialEq)]
pub struct Judgement {
    pub value_estimate_s0: f64,
    pub exploitability: f64,
    pub j_vs_mpe_blue: f64,
    /// Exploitability of the learner's Blue policy (None without one).
    pub blue_exploitability: Option<f64>,
    pub decision_table: PolicyTable,
}

/// Judges the decision policy against the equilibrium (SPEC §1.6), and the
/// learner's Blue policy where it has one.
pub fn judge(game: &Game, eq: &Equilibrium, learner: &mut dyn Learner) -> Result<Judgement> {
    let s0 = game.initial_state();
    let table = decision_table(game, learner)?;
    let exploitability = exact::red_exploitability(game, eq, &table)?;
    let j = exact::evaluate(game, &table, &eq.blue)?;
    let blue_exploitability = match blue_decision_table(game, learner)? {
        Some(blue) => Some(blue_exploitability(game, eq, &blue)?),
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
