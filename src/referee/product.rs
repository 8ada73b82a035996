//! Product policies (a distribution over targets per jammer, as M2AC's and
//! the LP-free learners' actors): exact evaluation and best responses in
//! O(T·N·M·N²), at any swarm size, where the reward is additive over
//! jammers (SPEC §1.8).

use ndarray::Array2;

use super::factored::FactoredEquilibrium;
use super::joint::{PolicyTable, push_forward_rewards};
use crate::error::{Error, Result};
use crate::game::{Game, State};
use crate::lp::separable::Separable;

/// A factorised Red policy: at every state, one distribution over targets
/// per jammer (M2AC's actor is one softmax per jammer). The joint policy it
/// stands for is π(a|s) = Π_i x_i(a_i|s).
#[derive(Debug, Clone, PartialEq)]
pub struct ProductPolicy {
    m: usize,
    n: usize,
    /// Index ((t·N + h)·M + i)·N + k.
    probs: Vec<f64>,
}

impl ProductPolicy {
    /// From a function of the state returning the M·N marginals (entry
    /// i·N + k); every jammer's row must be a probability vector.
    pub fn from_fn(game: &Game, f: impl Fn(State) -> Vec<f64>) -> Result<ProductPolicy> {
        let (m, n) = (game.red_count(), game.blue_count());
        let mut probs = Vec::with_capacity(game.steps() * n * m * n);
        for t in 0..game.steps() {
            for head in 0..n {
                let p = f(State { t, head });
                let bad = |message: String| Error::Model {
                    what: format!("product Red policy at (t={t}, h={head})"),
                    message,
                };
                if p.len() != m * n {
                    return Err(bad(format!(
                        "has {} entries, expected M·N = {}",
                        p.len(),
                        m * n
                    )));
                }
                for (i, row) in p.chunks(n).enumerate() {
                    let sum: f64 = row.iter().sum();
                    if row.iter().any(|&q| !(q >= 0.0 && q.is_finite())) || (sum - 1.0).abs() > 1e-9
                    {
                        return Err(bad(format!(
                            "jammer {i}'s targets are not a probability vector (sum {sum})"
                        )));
                    }
                }
                probs.extend_from_slice(&p);
            }
        }
        Ok(ProductPolicy { m, n, probs })
    }

    /// The equilibrium's marginals as a policy.
    pub fn from_equilibrium(game: &Game, eq: &FactoredEquilibrium) -> Result<ProductPolicy> {
        ProductPolicy::from_fn(game, |s| eq.marginals(game, s).to_vec())
    }

    /// The M·N marginals at s.
    pub fn at(&self, s: State) -> &[f64] {
        let k = (s.t * self.n + s.head) * self.m * self.n;
        &self.probs[k..k + self.m * self.n]
    }

    /// The joint distribution Π_i x_i(a_i|s) over the N^M joint actions at
    /// s (empty where the joint form does not fit).
    pub fn joint_at(&self, game: &Game, s: State) -> Vec<f64> {
        let x = self.at(s);
        (0..game.num_actions())
            .map(|a| {
                let (mut rest, mut p) = (a, 1.0);
                for i in 0..self.m {
                    p *= x[i * self.n + rest % self.n];
                    rest /= self.n;
                }
                p
            })
            .collect()
    }

    /// The joint policy it stands for (where the joint form fits).
    pub fn to_joint(&self, game: &Game) -> Result<PolicyTable> {
        game.check_joint("expanding a product policy")?;
        PolicyTable::red_from_fn(game, |s| self.joint_at(game, s))
    }
}

/// E_π[Σ_i c_t(i, a_i, b)] for every b: Σ_i Σ_k x_ik c_t(i, k, b).
fn expected_jam(game: &Game, t: usize, x: &[f64], out: &mut [f64]) {
    let n = game.blue_count();
    out.iter_mut().for_each(|o| *o = 0.0);
    for (ik, &p) in x.iter().enumerate() {
        if p != 0.0 {
            let (i, k) = (ik / n, ik % n);
            for (b, o) in out.iter_mut().enumerate() {
                *o += p * game.jam_term(t, i, k, b);
            }
        }
    }
}

/// Refuses a non-additive physics: the per-jammer shortcuts below need a
/// reward that is a sum over jammers.
fn check_additive(game: &Game) -> Result<()> {
    game.check_additive(
        "judging per jammer (product policies, Red's per-jammer best response)",
        "the joint form judges any physics where N^M ≤ 2^20",
    )
}

fn check_game(game: &Game, red: &ProductPolicy) -> Result<()> {
    check_additive(game)?;
    let expected = game.steps() * game.blue_count() * game.red_count() * game.blue_count();
    if red.m != game.red_count() || red.n != game.blue_count() || red.probs.len() != expected {
        return Err(Error::Model {
            what: "product Red policy".into(),
            message: format!(
                "is for {} jammers × {} nodes, the game has {} × {}",
                red.m,
                red.n,
                game.red_count(),
                game.blue_count()
            ),
        });
    }
    Ok(())
}

/// Exact J_t(h) of (π, μ), π a product policy, shape (T+1)×N.
pub fn evaluate(game: &Game, red: &ProductPolicy, blue: &PolicyTable) -> Result<Array2<f64>> {
    check_game(game, red)?;
    let n = game.blue_count();
    if blue.width() != n {
        return Err(Error::Model {
            what: "Blue policy".into(),
            message: format!("ranges over {} actions, the game has {n}", blue.width()),
        });
    }
    let mut values = Array2::zeros((game.steps() + 1, n));
    let mut jam = vec![0.0; n];
    for t in (0..game.steps()).rev() {
        for h in 0..n {
            let s = State { t, head: h };
            expected_jam(game, t, red.at(s), &mut jam);
            let d = game.continuation(h, values.row(t + 1).as_slice().expect("standard layout"));
            values[[t, h]] = blue
                .at(s)
                .iter()
                .zip(jam.iter().zip(&d))
                .map(|(p, (j, d))| p * (j + d))
                .sum();
        }
    }
    Ok(values)
}

/// Blue's best response to a product policy: its values (T+1)×N and the
/// pure policy (ties to the lowest head).
pub fn blue_best_response(game: &Game, red: &ProductPolicy) -> Result<(Array2<f64>, PolicyTable)> {
    check_game(game, red)?;
    let n = game.blue_count();
    let mut values = Array2::zeros((game.steps() + 1, n));
    let mut choice = vec![0usize; game.steps() * n];
    let mut jam = vec![0.0; n];
    for t in (0..game.steps()).rev() {
        for h in 0..n {
            expected_jam(game, t, red.at(State { t, head: h }), &mut jam);
            let d = game.continuation(h, values.row(t + 1).as_slice().expect("standard layout"));
            let (b, v) = (0..n)
                .map(|b| (b, jam[b] + d[b]))
                .fold(
                    (0, f64::INFINITY),
                    |best, c| if c.1 < best.1 { c } else { best },
                );
            values[[t, h]] = v;
            choice[t * n + h] = b;
        }
    }
    let policy = PolicyTable::blue_pure(game, |s| choice[s.t * n + s.head])?;
    Ok((values, policy))
}

/// Red's best response to a mixed Blue policy, each jammer on its own:
/// its values (T+1)×N and the pure product policy (ties to the lowest target).
pub fn red_best_response(game: &Game, blue: &PolicyTable) -> Result<(Array2<f64>, ProductPolicy)> {
    check_additive(game)?;
    let (m, n) = (game.red_count(), game.blue_count());
    let mut values = Array2::zeros((game.steps() + 1, n));
    let mut targets = vec![0usize; game.steps() * n * m];
    for t in (0..game.steps()).rev() {
        for h in 0..n {
            let y = blue.at(State { t, head: h });
            let d = game.continuation(h, values.row(t + 1).as_slice().expect("standard layout"));
            let sep = Separable {
                m,
                n,
                c: game.jam_step(t),
                d: &d,
            };
            let (row, v) = sep.best_row(y);
            values[[t, h]] = v;
            targets[(t * n + h) * m..(t * n + h + 1) * m].copy_from_slice(&row);
        }
    }
    let policy = ProductPolicy::from_fn(game, |s| {
        let mut x = vec![0.0; m * n];
        for (i, &k) in targets[(s.t * n + s.head) * m..][..m].iter().enumerate() {
            x[i * n + k] = 1.0;
        }
        x
    })?;
    Ok((values, policy))
}

/// Red's exploitability: V*_0(s_0) − min_μ J(π, μ) ≥ 0 (SPEC §1.6).
pub fn red_exploitability(game: &Game, value_s0: f64, red: &ProductPolicy) -> Result<f64> {
    let s0 = game.initial_state();
    Ok(value_s0 - blue_best_response(game, red)?.0[[s0.t, s0.head]])
}

/// Blue's exploitability: max_π J(π, μ) − V*_0(s_0) ≥ 0.
pub fn blue_exploitability(game: &Game, value_s0: f64, blue: &PolicyTable) -> Result<f64> {
    let s0 = game.initial_state();
    Ok(red_best_response(game, blue)?.0[[s0.t, s0.head]] - value_s0)
}

/// Expected reward at each step t = 0..T−1 when (π, μ) are played from s_0,
/// π a product policy: the head distribution is pushed forward exactly.
pub fn expected_step_rewards(
    game: &Game,
    red: &ProductPolicy,
    blue: &PolicyTable,
) -> Result<Vec<f64>> {
    check_game(game, red)?;
    let n = game.blue_count();
    let mut jam = vec![0.0; n];
    Ok(push_forward_rewards(game, blue, |s| {
        expected_jam(game, s.t, red.at(s), &mut jam);
        (0..n)
            .map(|b| jam[b] + game.switch_term(s.head, b))
            .collect()
    }))
}
