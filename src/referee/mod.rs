//! The exact referee (SPEC §1.5–1.8): ground truth for every run. It owns
//! the equilibrium in both forms — [`joint`] (one LP over the N^M joint
//! actions per state, the paper's form) and [`factored`] (one separable LP
//! on Red's M·N marginals per state, any swarm size) — and the exact
//! judging of policy tables: evaluation, best responses, exploitability.
//!
//! Red's tables come in a policy's own form ([`RedTable`]): joint tables for
//! the LP learners, product tables (per-jammer marginals, [`product`]) for
//! factorised actors, judged in O(T·N·M·N²) at any size where the reward is
//! additive over jammers; under another physics (SPEC §1.10) they are
//! expanded to joint tables and judged in the joint form. Which form judges
//! what is decided here, in one place, and nowhere else.

pub mod factored;
pub mod joint;
pub mod product;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::game::{Game, State};
use crate::lp::Backend;
use crate::rng::{Rng64, argmax, sample_index};
use factored::FactoredEquilibrium;
use joint::{Equilibrium, PolicyTable};
use product::ProductPolicy;

/// Red's mixed strategy at one state: a distribution over the N^M joint
/// actions (the LP learners' tables and networks), or one distribution over
/// targets per jammer (factorised actors, π(a) = Π_i x_i(a_i); entry
/// i·N + k), which needs no joint action space at any swarm size.
#[derive(Debug, Clone, PartialEq)]
pub enum RedMix {
    Joint(Vec<f64>),
    Product(Vec<f64>),
}

impl RedMix {
    /// Each jammer's target marginals, entry i·N + k.
    pub fn marginals(&self, game: &Game) -> Vec<f64> {
        match self {
            RedMix::Joint(x) => game.jammer_marginals(x),
            RedMix::Product(p) => p.clone(),
        }
    }
}

/// The form of the exact referee's LPs (SPEC §1.8; config key `lp_form`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LpForm {
    /// One LP on Red's M·N marginals per stage game (any swarm size).
    #[default]
    Factored,
    /// The paper's LP over the N^M joint actions (up to 2^20 of them).
    Joint,
}

impl LpForm {
    /// The form that judges `game` at any size it allows: factored where the
    /// reward is a sum over jammers, joint otherwise (SPEC §1.10).
    pub fn for_game(game: &Game) -> LpForm {
        if game.physics().is_additive() {
            LpForm::Factored
        } else {
            LpForm::Joint
        }
    }

    pub fn as_str(&self) -> &'static str {
        match self {
            LpForm::Factored => "factored",
            LpForm::Joint => "joint",
        }
    }
}

/// A Red policy table in a learner's own form.
#[derive(Debug, Clone, PartialEq)]
pub enum RedTable {
    Joint(PolicyTable),
    Product(ProductPolicy),
}

impl RedTable {
    /// Tabulates `f` over every state; all its answers must have one form.
    pub fn from_fn(game: &Game, f: impl Fn(State) -> RedMix) -> Result<RedTable> {
        let mixes: Vec<RedMix> = states(game).map(&f).collect();
        let product = matches!(mixes.first(), Some(RedMix::Product(_)));
        let mut parts = Vec::with_capacity(mixes.len());
        for mix in mixes {
            match (mix, product) {
                (RedMix::Product(x), true) | (RedMix::Joint(x), false) => parts.push(x),
                _ => {
                    return Err(Error::Internal {
                        what: "Red policy".into(),
                        message: "a learner answered in both the joint and the product form".into(),
                    });
                }
            }
        }
        let n = game.blue_count();
        let at = |s: State| parts[s.t * n + s.head].clone();
        if product {
            ProductPolicy::from_fn(game, at).map(RedTable::Product)
        } else {
            PolicyTable::red_from_fn(game, at).map(RedTable::Joint)
        }
    }

    /// The strategy at s.
    pub fn at(&self, s: State) -> RedMix {
        match self {
            RedTable::Joint(t) => RedMix::Joint(t.at(s).to_vec()),
            RedTable::Product(p) => RedMix::Product(p.at(s).to_vec()),
        }
    }

    /// Draws every jammer's target at s into `targets`. A joint table draws
    /// its joint action with one uniform; so does a product table where the
    /// joint form fits (the draw the stored results were made with), else
    /// one uniform per jammer.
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
        match form {
            LpForm::Joint => Ok(Referee::from_joint(joint::solve_equilibrium_reporting(
                game,
                Backend::referee(game.blue_count()),
            )?)),
            LpForm::Factored => {
                let eq = factored::solve_equilibrium(game, factored::default_backend(game))?;
                Referee::from_factored(game, &eq)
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

    pub fn form(&self) -> LpForm {
        self.form
    }

    /// V*_t(h).
    pub fn value(&self, s: State) -> f64 {
        self.values[[s.t, s.head]]
    }
}

/// Exact J_t(h) of (π, μ), shape (T+1)×N.
pub fn evaluate(game: &Game, red: &RedTable, blue: &PolicyTable) -> Result<ndarray::Array2<f64>> {
    match red {
        RedTable::Joint(t) => joint::evaluate(game, t, blue),
        RedTable::Product(p) if game.physics().is_additive() => product::evaluate(game, p, blue),
        RedTable::Product(p) => joint::evaluate(game, &p.to_joint(game)?, blue),
    }
}

/// min_μ J(π, μ) at every state: the values of Blue's best response to π.
pub fn blue_best_response_values(game: &Game, red: &RedTable) -> Result<ndarray::Array2<f64>> {
    Ok(match red {
        RedTable::Joint(t) => joint::blue_best_response(game, t)?.0,
        RedTable::Product(p) if game.physics().is_additive() => {
            product::blue_best_response(game, p)?.0
        }
        RedTable::Product(p) => joint::blue_best_response(game, &p.to_joint(game)?)?.0,
    })
}

/// max_π J(π, μ) at every state: the values of Red's best response to μ,
/// in the referee's form (per jammer in the factored form).
pub fn red_best_response_values(
    game: &Game,
    form: LpForm,
    blue: &PolicyTable,
) -> Result<ndarray::Array2<f64>> {
    Ok(match form {
        LpForm::Joint => joint::red_best_response(game, blue)?.0,
        LpForm::Factored => product::red_best_response(game, blue)?.0,
    })
}

/// Expected reward at each step from s_0 under (π, μ), pushed forward exactly.
pub fn expected_step_rewards(game: &Game, red: &RedTable, blue: &PolicyTable) -> Result<Vec<f64>> {
    match red {
        RedTable::Joint(t) => joint::expected_step_rewards(game, t, blue),
        RedTable::Product(p) if game.physics().is_additive() => {
            product::expected_step_rewards(game, p, blue)
        }
        RedTable::Product(p) => joint::expected_step_rewards(game, &p.to_joint(game)?, blue),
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
