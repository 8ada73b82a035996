//! The exact referee (SPEC §1.5–1.8, §1.11): ground truth for every run. It
//! owns the equilibrium in three forms — [`joint`] (one LP over the N^M
//! joint actions per state, the paper's form), [`factored`] (row generation
//! on Red's M·N marginals, any swarm size, additive physics) and
//! [`partition`] (row generation with an exact partition best response, any
//! physics, any size its search finishes) — and the exact judging of
//! policy tables: evaluation, best responses, exploitability.
//!
//! Red's tables come in a policy's own form ([`RedTable`]): joint tables for
//! the LP learners, product tables (per-jammer marginals, [`product`]) for
//! factorised actors, and finite supports ([`support`]: the partition
//! form's equilibrium). Product tables are judged in O(T·N·M·N²) at any size
//! where the reward is additive over jammers; under another physics
//! (SPEC §1.10) by the joint form where it fits and node by node beyond it.
//! Which form solves and judges what is decided here, in one place
//! ([`LpForm::for_game`], [`solve`]), and nowhere else.

pub mod cancel;
pub mod factored;
pub mod joint;
pub mod partition;
pub mod product;
pub mod solution;
pub mod support;

pub use solution::{Solution, solve};

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::game::{Game, State};
use crate::lp::Backend;
use crate::rng::{Rng64, argmax, sample_index};
use factored::FactoredEquilibrium;
use joint::{Equilibrium, PolicyTable};
use partition::PartitionEquilibrium;
use product::ProductPolicy;
use support::SupportPolicy;

/// Red's mixed strategy at one state: a distribution over the N^M joint
/// actions (the LP learners' tables and networks), or one distribution over
/// targets per jammer (factorised actors, π(a) = Π_i x_i(a_i); entry
/// i·N + k), which needs no joint action space at any swarm size.
#[derive(Debug, Clone, PartialEq)]
pub enum RedMix {
    Joint(Vec<f64>),
    Product(Vec<f64>),
    /// A few joint actions (each jammer's target) with their probabilities.
    Support(Vec<(Vec<usize>, f64)>),
}

impl RedMix {
    /// Each jammer's target marginals, entry i·N + k.
    pub fn marginals(&self, game: &Game) -> Vec<f64> {
        match self {
            RedMix::Joint(x) => game.jammer_marginals(x),
            RedMix::Product(p) => p.clone(),
            RedMix::Support(rows) => {
                let n = game.blue_count();
                let mut x = vec![0.0; game.red_count() * n];
                for (targets, p) in rows {
                    for (i, &k) in targets.iter().enumerate() {
                        x[i * n + k] += p;
                    }
                }
                x
            }
        }
    }
}

/// The form of the exact referee's LPs (SPEC §1.8, §1.11; config key
/// `lp_form`, unset: [`LpForm::for_game`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LpForm {
    /// Row generation on Red's M·N marginals per stage game (any swarm
    /// size; additive physics only).
    #[default]
    Factored,
    /// The paper's LP over the N^M joint actions (up to 2^20 of them).
    Joint,
    /// Row generation with the exact partition best response (any physics).
    Partition,
}

/// Joint actions up to which the joint form is the default under a physics
/// that is not a sum over jammers (it is the faster form there: see the
/// `referee` benchmark).
pub const JOINT_DEFAULT_MAX_ACTIONS: usize = 4096;

impl LpForm {
    /// Every form, in config order.
    pub const ALL: [LpForm; 3] = [LpForm::Factored, LpForm::Joint, LpForm::Partition];

    /// The form that solves and judges `game` when none is named: factored
    /// where the reward is a sum over jammers; otherwise joint for small
    /// games (N^M ≤ [`JOINT_DEFAULT_MAX_ACTIONS`]) and partition beyond.
    pub fn for_game(game: &Game) -> LpForm {
        if game.physics().is_additive() {
            LpForm::Factored
        } else if game.num_actions() > 0 && game.num_actions() <= JOINT_DEFAULT_MAX_ACTIONS {
            LpForm::Joint
        } else {
            LpForm::Partition
        }
    }

    pub fn as_str(&self) -> &'static str {
        match self {
            LpForm::Factored => "factored",
            LpForm::Joint => "joint",
            LpForm::Partition => "partition",
        }
    }
}

impl std::str::FromStr for LpForm {
    type Err = String;

    fn from_str(s: &str) -> std::result::Result<Self, Self::Err> {
        LpForm::ALL
            .into_iter()
            .find(|f| f.as_str() == s)
            .ok_or_else(|| {
                format!("unknown LP form {s:?}: expected one of \"factored\", \"joint\", \"partition\"")
            })
    }
}

/// A Red policy table in a learner's own form.
#[derive(Debug, Clone, PartialEq)]
pub enum RedTable {
    Joint(PolicyTable),
    Product(ProductPolicy),
    Support(SupportPolicy),
}

impl RedTable {
    /// Tabulates `f` over every state; all its answers must have one form.
    pub fn from_fn(game: &Game, f: impl Fn(State) -> RedMix) -> Result<RedTable> {
        let mixes: Vec<RedMix> = states(game).map(&f).collect();
        let same = |a: &RedMix, b: &RedMix| std::mem::discriminant(a) == std::mem::discriminant(b);
        if let Some(first) = mixes.first()
            && mixes.iter().any(|m| !same(m, first))
        {
            return Err(Error::Internal {
                what: "Red policy".into(),
                message: "a learner answered in more than one of the joint, product and \
                          support forms"
                    .into(),
            });
        }
        let n = game.blue_count();
        let at = |s: State| &mixes[s.t * n + s.head];
        match mixes.first() {
            Some(RedMix::Product(_)) => ProductPolicy::from_fn(game, |s| match at(s) {
                RedMix::Product(x) => x.clone(),
                _ => unreachable!("one form"),
            })
            .map(RedTable::Product),
            Some(RedMix::Support(_)) => SupportPolicy::from_fn(game, |s| match at(s) {
                RedMix::Support(rows) => rows.clone(),
                _ => unreachable!("one form"),
            })
            .map(RedTable::Support),
            _ => PolicyTable::red_from_fn(game, |s| match at(s) {
                RedMix::Joint(x) => x.clone(),
                _ => unreachable!("one form"),
            })
            .map(RedTable::Joint),
        }
    }

    /// The strategy at s.
    pub fn at(&self, s: State) -> RedMix {
        match self {
            RedTable::Joint(t) => RedMix::Joint(t.at(s).to_vec()),
            RedTable::Product(p) => RedMix::Product(p.at(s).to_vec()),
            RedTable::Support(p) => RedMix::Support(p.at(s).to_vec()),
        }
    }

    /// Draws every jammer's target at s into `targets`. A joint table draws
    /// its joint action with one uniform; so does a product table where the
    /// joint form fits (the draw the stored results were made with), else
    /// one uniform per jammer; a support table one uniform over its rows.
    pub fn sample(&self, game: &Game, s: State, rng: &mut Rng64, targets: &mut [usize]) {
        let n = game.blue_count();
        match self {
            RedTable::Joint(t) => game.decode_into(sample_index(t.at(s), rng), targets),
            RedTable::Product(p) if game.num_actions() > 0 => {
                game.decode_into(sample_index(&p.joint_at(game, s), rng), targets)
            }
            RedTable::Product(p) => {
                for (target, x) in targets.iter_mut().zip(p.at(s).chunks(n)) {
                    *target = sample_index(x, rng);
                }
            }
            RedTable::Support(p) => p.sample(s, rng, targets),
        }
    }
}

pub fn states(game: &Game) -> impl Iterator<Item = State> + '_ {
    (0..game.steps()).flat_map(move |t| (0..game.blue_count()).map(move |head| State { t, head }))
}

/// The exact equilibrium a run is judged against, in its LP form.
#[derive(Debug, Clone)]
pub struct Referee {
    form: LpForm,
    /// V*_t(h), shape (T+1)×N.
    values: ndarray::Array2<f64>,
    /// Red's minimax strategy at every state (joint or per-jammer).
    pub red: RedTable,
    /// Blue's minimax strategy at every state.
    pub blue: PolicyTable,
    /// The backend that solved it (the restricted games' for `factored`).
    pub lp_solver: &'static str,
}

impl Referee {
    /// Solves `game` in `form` with the referee's default backend (the
    /// joint form with progress lines for long solves).
    pub fn solve(game: &Game, form: LpForm) -> Result<Referee> {
        let backend = Backend::referee(game.blue_count());
        match form {
            LpForm::Joint => Ok(Referee::from_joint(joint::solve_equilibrium_reporting(
                game, backend,
            )?)),
            LpForm::Factored => {
                let eq = factored::solve_equilibrium(game, factored::default_backend(game))?;
                Referee::from_factored(game, &eq)
            }
            LpForm::Partition => {
                let eq = partition::solve_equilibrium(game, backend)?;
                Referee::from_partition(game, &eq)
            }
        }
    }

    /// The joint form's equilibrium as a referee.
    pub fn from_joint(eq: Equilibrium) -> Referee {
        Referee {
            form: LpForm::Joint,
            values: eq.values,
            red: RedTable::Joint(eq.red),
            blue: eq.blue,
            lp_solver: eq.lp_solver,
        }
    }

    /// The factored form's equilibrium as a referee.
    pub fn from_factored(game: &Game, eq: &FactoredEquilibrium) -> Result<Referee> {
        Ok(Referee {
            form: LpForm::Factored,
            values: eq.values.clone(),
            red: RedTable::Product(ProductPolicy::from_equilibrium(game, eq)?),
            blue: PolicyTable::blue_from_fn(game, |s| eq.blue_at(game, s).to_vec())?,
            lp_solver: eq.lp_solver,
        })
    }

    /// The partition form's equilibrium as a referee: Red plays its support.
    pub fn from_partition(game: &Game, eq: &PartitionEquilibrium) -> Result<Referee> {
        Ok(Referee {
            form: LpForm::Partition,
            values: eq.values.clone(),
            red: RedTable::Support(SupportPolicy::from_fn(game, |s| {
                eq.support_at(game, s).to_vec()
            })?),
            blue: PolicyTable::blue_from_fn(game, |s| eq.blue_at(game, s).to_vec())?,
            lp_solver: eq.lp_solver,
        })
    }

    pub fn form(&self) -> LpForm {
        self.form
    }

    /// V*_t(h).
    pub fn value(&self, s: State) -> f64 {
        self.values[[s.t, s.head]]
    }
}

/// True where a product table is judged by expanding it to the joint form:
/// a physics that is not a sum over jammers, on a game the joint form fits.
fn product_as_joint(game: &Game) -> bool {
    !game.physics().is_additive() && game.num_actions() > 0
}

/// Exact J_t(h) of (π, μ), shape (T+1)×N.
pub fn evaluate(game: &Game, red: &RedTable, blue: &PolicyTable) -> Result<ndarray::Array2<f64>> {
    match red {
        RedTable::Joint(t) => joint::evaluate(game, t, blue),
        RedTable::Product(p) if product_as_joint(game) => {
            joint::evaluate(game, &p.to_joint(game)?, blue)
        }
        RedTable::Product(p) => product::evaluate(game, p, blue),
        RedTable::Support(p) => support::evaluate(game, p, blue),
    }
}

/// min_μ J(π, μ) at every state: the values of Blue's best response to π.
pub fn blue_best_response_values(game: &Game, red: &RedTable) -> Result<ndarray::Array2<f64>> {
    Ok(match red {
        RedTable::Joint(t) => joint::blue_best_response(game, t)?.0,
        RedTable::Product(p) if product_as_joint(game) => {
            joint::blue_best_response(game, &p.to_joint(game)?)?.0
        }
        RedTable::Product(p) => product::blue_best_response(game, p)?.0,
        RedTable::Support(p) => support::blue_best_response_values(game, p)?,
    })
}

/// max_π J(π, μ) at every state: the values of Red's best response to μ,
/// in the referee's form (per jammer in the factored form, by the partition
/// oracle in the partition form).
pub fn red_best_response_values(
    game: &Game,
    form: LpForm,
    blue: &PolicyTable,
) -> Result<ndarray::Array2<f64>> {
    Ok(match form {
        LpForm::Joint => joint::red_best_response(game, blue)?.0,
        LpForm::Factored | LpForm::Partition => product::red_best_response(game, blue)?.0,
    })
}

/// Expected reward at each step from s_0 under (π, μ), pushed forward exactly.
pub fn expected_step_rewards(game: &Game, red: &RedTable, blue: &PolicyTable) -> Result<Vec<f64>> {
    match red {
        RedTable::Joint(t) => joint::expected_step_rewards(game, t, blue),
        RedTable::Product(p) if product_as_joint(game) => {
            joint::expected_step_rewards(game, &p.to_joint(game)?, blue)
        }
        RedTable::Product(p) => product::expected_step_rewards(game, p, blue),
        RedTable::Support(p) => support::expected_step_rewards(game, p, blue),
    }
}

/// The deterministic Red policy playing the most probable action of
/// `table` (a product table: every jammer its most probable target).
pub fn greedy_red(game: &Game, table: &RedTable) -> Result<RedTable> {
    match table {
        RedTable::Joint(t) => Ok(RedTable::Joint(PolicyTable::red_pure(game, |s| {
            argmax(t.at(s))
        })?)),
        RedTable::Product(p) => {
            let n = game.blue_count();
            ProductPolicy::from_fn(game, |s| {
                let mut x = vec![0.0; p.at(s).len()];
                for (i, row) in p.at(s).chunks(n).enumerate() {
                    x[i * n + argmax(row)] = 1.0;
                }
                x
            })
            .map(RedTable::Product)
        }
        RedTable::Support(p) => p.greedy(game).map(RedTable::Support),
    }
}

/// The deterministic Blue policy playing the most probable head of `table`.
pub fn greedy_blue(game: &Game, table: &PolicyTable) -> Result<PolicyTable> {
    PolicyTable::blue_pure(game, |s| argmax(table.at(s)))
}

/// Exploitability of a Red policy π (SPEC §1.6): V*_0 − min_μ J(π, μ).
pub fn red_exploitability(game: &Game, referee: &Referee, red: &RedTable) -> Result<f64> {
    let s0 = game.initial_state();
    Ok(referee.value(s0) - blue_best_response_values(game, red)?[[s0.t, s0.head]])
}

/// Exploitability of a Blue policy μ (SPEC §1.6): max_π J(π, μ) − V*_0,
/// Red's exact best response to it.
pub fn blue_exploitability(game: &Game, referee: &Referee, blue: &PolicyTable) -> Result<f64> {
    let s0 = game.initial_state();
    let br = red_best_response_values(game, referee.form(), blue)?;
    Ok(br[[s0.t, s0.head]] - referee.value(s0))
}
