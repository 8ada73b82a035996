//! Product policies (a distribution over targets per jammer, as M2AC's and
//! the LP-free learners' actors): exact evaluation and best responses in
//! O(T·N·M·N²), at any swarm size, where the reward is additive over
//! jammers (SPEC §1.8). Under the other physics (SPEC §1.11) a node's
//! expected term is enumerated over the subsets of jammers that may target
//! it (O(T·N·N²·2^M) at most, refused beyond [`MAX_NODE_TERMS`]), and Red's
//! best response is the partition oracle's.

use ndarray::Array2;
use rayon::prelude::*;

use super::factored::FactoredEquilibrium;
use super::joint::{PolicyTable, blue_best_expected, evaluate_expected, push_forward_rewards};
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

/// E_π[r_jam(t, a, b)] for every b. Additive physics: Σ_i Σ_k x_ik c_t(i, k, b).
/// Otherwise node by node (SPEC §1.11): the jammers on node j form the set
/// U with probability Π_{i∈U} x_ij Π_{i∉U} (1 − x_ij), so
/// E[ν_j] = Σ_U P(U) ν(j, b, L_jb(U)), enumerated over the jammers with
/// x_ij > 0 (a jammer sure to be elsewhere never loads j).
fn expected_jam(game: &Game, t: usize, x: &[f64], out: &mut [f64]) {
    let n = game.blue_count();
    out.iter_mut().for_each(|o| *o = 0.0);
    if !game.physics().is_additive() {
        let m = game.red_count();
        let mut loads = Vec::new();
        for j in 0..n {
            let on: Vec<usize> = (0..m).filter(|&i| x[i * n + j] > 0.0).collect();
            // Row d of `loads`: node j's load by head with on[..d] decided.
            loads.clear();
            loads.resize((on.len() + 1) * n, 0.0);
            let node = NodeSubsets {
                game,
                t,
                j,
                x,
                e: game.jsr_terms(t),
                on: &on,
            };
            node.add(0, 1.0, &mut loads, out);
        }
        return;
    }
    for (ik, &p) in x.iter().enumerate() {
        if p != 0.0 {
            let (i, k) = (ik / n, ik % n);
            for (b, o) in out.iter_mut().enumerate() {
                *o += p * game.jam_term(t, i, k, b);
            }
        }
    }
}

/// Node j at step t under the product policy x: the jammers that may
/// target it (`on`, in jammer order, so a load sums as the game's own).
struct NodeSubsets<'a> {
    game: &'a Game,
    t: usize,
    j: usize,
    x: &'a [f64],
    e: &'a [f64],
    on: &'a [usize],
}

impl NodeSubsets<'_> {
    /// Adds Σ over the subsets of `on[from..]` of P·ν(j, b, load) to `out`,
    /// `p` being the probability of the choices for on[..from], whose load
    /// is row `from` of `loads`.
    fn add(&self, from: usize, p: f64, loads: &mut [f64], out: &mut [f64]) {
        let n = self.game.blue_count();
        if p == 0.0 {
            return;
        }
        if from == self.on.len() {
            for (b, o) in out.iter_mut().enumerate() {
                *o += p * self.game.node_term(self.t, self.j, b, loads[from * n + b]);
            }
            return;
        }
        let i = self.on[from];
        let q = self.x[i * n + self.j];
        let (done, next) = loads.split_at_mut((from + 1) * n);
        let (here, next) = (&done[from * n..], &mut next[..n]);
        // i elsewhere, then i on j.
        next.copy_from_slice(here);
        self.add(from + 1, p * (1.0 - q), loads, out);
        let (done, next) = loads.split_at_mut((from + 1) * n);
        let e = &self.e[(i * n + self.j) * n..][..n];
        for ((l, h), e) in next[..n].iter_mut().zip(&done[from * n..]).zip(e) {
            *l = h + e;
        }
        self.add(from + 1, p * q, loads, out);
    }
}

/// The most node terms judging a product policy may evaluate under a
/// physics that is not a sum over jammers (about a minute of one core).
pub const MAX_NODE_TERMS: f64 = 2e10;

/// Node terms one pass over `red` evaluates: Σ_s Σ_j 2^(jammers that may
/// target j) · N.
fn node_terms(game: &Game, red: &ProductPolicy) -> f64 {
    let (m, n) = (game.red_count(), game.blue_count());
    let mut total = 0.0;
    for s in super::states(game) {
        let x = red.at(s);
        for j in 0..n {
            let k = (0..m).filter(|&i| x[i * n + j] > 0.0).count();
            total += 2f64.powi(k as i32) * n as f64;
        }
    }
    total
}

fn check_game(game: &Game, red: &ProductPolicy) -> Result<()> {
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
    if !game.physics().is_additive() {
        let terms = node_terms(game, red);
        if terms > MAX_NODE_TERMS {
            return Err(Error::Model {
                what: "product Red policy".into(),
                message: format!(
                    "judging it exactly under `physics = \"{}\"` at {} jammers × {} nodes \
                     enumerates {terms:.1e} node terms (each node's load over the subsets of \
                     jammers that may target it), more than {MAX_NODE_TERMS:.0e}; a policy \
                     whose jammers rule out targets (zeros), or fewer jammers, fits",
                    game.physics(),
                    game.red_count(),
                    game.blue_count()
                ),
            });
        }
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
    Ok(evaluate_expected(game, blue, |s, out| expected_jam(game, s.t, red.at(s), out)))
}

/// Blue's best response to a product policy: its values (T+1)×N and the
/// pure policy (ties to the lowest head).
pub fn blue_best_response(game: &Game, red: &ProductPolicy) -> Result<(Array2<f64>, PolicyTable)> {
    check_game(game, red)?;
    let n = game.blue_count();
    let (values, choice) =
        blue_best_expected(game, |s, out| expected_jam(game, s.t, red.at(s), out));
    let policy = PolicyTable::blue_pure(game, |s| choice[s.t * n + s.head])?;
    Ok((values, policy))
}

/// Red's best response to a mixed Blue policy, each jammer on its own:
/// its values (T+1)×N and the pure product policy (ties to the lowest target).
pub fn red_best_response(game: &Game, blue: &PolicyTable) -> Result<(Array2<f64>, ProductPolicy)> {
    if !game.physics().is_additive() {
        return red_best_response_partition(game, blue);
    }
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
    Ok((values, pure(game, &targets)?))
}

/// The pure product policy of each state's targets, index (t·N + h)·M + i.
fn pure(game: &Game, targets: &[usize]) -> Result<ProductPolicy> {
    let (m, n) = (game.red_count(), game.blue_count());
    ProductPolicy::from_fn(game, |s| {
        let mut x = vec![0.0; m * n];
        for (i, &k) in targets[(s.t * n + s.head) * m..][..m].iter().enumerate() {
            x[i * n + k] = 1.0;
        }
        x
    })
}

/// Red's best response to a mixed Blue policy under any physics: at every
/// state the partition oracle's exact best joint action (SPEC §1.11), a
/// pure policy and so a product one.
fn red_best_response_partition(
    game: &Game,
    blue: &PolicyTable,
) -> Result<(Array2<f64>, ProductPolicy)> {
    let (m, n) = (game.red_count(), game.blue_count());
    if blue.width() != n {
        return Err(Error::Model {
            what: "Blue policy".into(),
            message: format!("ranges over {} actions, the game has {n}", blue.width()),
        });
    }
    let mut values = Array2::zeros((game.steps() + 1, n));
    let mut targets = vec![0usize; game.steps() * n * m];
    for t in (0..game.steps()).rev() {
        let oracle = super::partition::oracle::Oracle::new(game, t);
        let next = values.row(t + 1).to_vec();
        let solved: Vec<(Vec<usize>, f64)> = (0..n)
            .into_par_iter()
            .map(|h| {
                let y = blue.at(State { t, head: h });
                let d = game.continuation(h, &next);
                let row = oracle.best(y, &[])?;
                if row.slack > 1e-9 * row.payoff.abs().max(1.0) {
                    return Err(Error::Model {
                        what: "Red's exact best response".into(),
                        message: format!(
                            "at (t={t}, h={h}) the partition search stopped at its budget with \
                             {} jammers × {n} nodes, so Blue's exploitability would not be exact",
                            m
                        ),
                    });
                }
                let dy: f64 = y.iter().zip(&d).map(|(p, d)| p * d).sum();
                Ok((row.targets, row.payoff + dy))
            })
            .collect::<Result<_>>()?;
        for (h, (row, v)) in solved.into_iter().enumerate() {
            values[[t, h]] = v;
            targets[(t * n + h) * m..(t * n + h + 1) * m].copy_from_slice(&row);
        }
    }
    Ok((values, pure(game, &targets)?))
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
