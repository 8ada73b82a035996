//! Finite-support Red policies: at every state a few joint actions (each
//! jammer's target) with their probabilities — the partition form's
//! equilibrium (SPEC §1.11), whose support has at most N rows. Judged
//! exactly at any swarm size and under any physics by enumerating the
//! support: a state costs K·N·(M + N) for K rows.

use ndarray::Array2;

use super::joint::{PolicyTable, blue_best_expected, evaluate_expected, push_forward_rewards};
use crate::error::{Error, Result};
use crate::game::{Game, State};
use crate::rng::{Rng64, sample_index};

/// Red's joint actions with their probabilities at every state.
#[derive(Debug, Clone, PartialEq)]
pub struct SupportPolicy {
    m: usize,
    n: usize,
    /// Index t·N + h.
    rows: Vec<Vec<(Vec<usize>, f64)>>,
}

impl SupportPolicy {
    /// From a function of the state returning (targets, probability) rows;
    /// each state's probabilities must sum to 1 and every target must be a
    /// node.
    pub fn from_fn(
        game: &Game,
        f: impl Fn(State) -> Vec<(Vec<usize>, f64)>,
    ) -> Result<SupportPolicy> {
        let (m, n) = (game.red_count(), game.blue_count());
        let mut rows = Vec::with_capacity(game.steps() * n);
        for s in super::states(game) {
            let r = f(s);
            let bad = |message: String| Error::Model {
                what: format!("Red support policy at (t={}, h={})", s.t, s.head),
                message,
            };
            if r.is_empty() {
                return Err(bad("has no joint action".into()));
            }
            let sum: f64 = r.iter().map(|(_, p)| p).sum();
            if r.iter().any(|(_, p)| !(*p >= 0.0 && p.is_finite())) || (sum - 1.0).abs() > 1e-9 {
                return Err(bad(format!("probabilities are not a distribution (sum {sum})")));
            }
            if let Some((targets, _)) = r
                .iter()
                .find(|(targets, _)| targets.len() != m || targets.iter().any(|&k| k >= n))
            {
                return Err(bad(format!(
                    "joint action {targets:?} is not one target in 0..{n} for each of {m} jammers"
                )));
            }
            rows.push(r);
        }
        Ok(SupportPolicy { m, n, rows })
    }

    /// The rows at s.
    pub fn at(&self, s: State) -> &[(Vec<usize>, f64)] {
        &self.rows[s.t * self.n + s.head]
    }

    /// Each jammer's target marginals at s, entry i·N + k.
    pub fn marginals(&self, s: State) -> Vec<f64> {
        let mut x = vec![0.0; self.m * self.n];
        for (targets, p) in self.at(s) {
            for (i, &k) in targets.iter().enumerate() {
                x[i * self.n + k] += p;
            }
        }
        x
    }

    /// Draws a joint action at s into `targets` (one uniform).
    pub fn sample(&self, s: State, rng: &mut Rng64, targets: &mut [usize]) {
        let rows = self.at(s);
        let p: Vec<f64> = rows.iter().map(|(_, p)| *p).collect();
        targets.copy_from_slice(&rows[sample_index(&p, rng)].0);
    }

    /// The deterministic policy of each state's most probable row (ties to
    /// the first listed).
    pub fn greedy(&self, game: &Game) -> Result<SupportPolicy> {
        SupportPolicy::from_fn(game, |s| {
            let rows = self.at(s);
            let best = rows
                .iter()
                .enumerate()
                .fold(0, |b, (k, r)| if r.1 > rows[b].1 { k } else { b });
            vec![(rows[best].0.clone(), 1.0)]
        })
    }

    fn check(&self, game: &Game) -> Result<()> {
        if self.m != game.red_count()
            || self.n != game.blue_count()
            || self.rows.len() != game.steps() * game.blue_count()
        {
            return Err(Error::Model {
                what: "Red support policy".into(),
                message: format!(
                    "is for {} jammers × {} nodes over {} states, the game has {} × {} over {}",
                    self.m,
                    self.n,
                    self.rows.len(),
                    game.red_count(),
                    game.blue_count(),
                    game.steps() * game.blue_count()
                ),
            });
        }
        Ok(())
    }

    /// E[r_jam(t, a, b)] at s for every b.
    fn expected_jam(&self, game: &Game, s: State, out: &mut [f64]) {
        out.iter_mut().for_each(|o| *o = 0.0);
        for (targets, p) in self.at(s) {
            for (b, o) in out.iter_mut().enumerate() {
                *o += p * game.jam_targets(s.t, targets, b);
            }
        }
    }
}

/// Exact J_t(h) of (π, μ), π a support policy, shape (T+1)×N.
pub fn evaluate(game: &Game, red: &SupportPolicy, blue: &PolicyTable) -> Result<Array2<f64>> {
    red.check(game)?;
    Ok(evaluate_expected(game, blue, |s, out| red.expected_jam(game, s, out)))
}

/// The values (T+1)×N of Blue's best response to a support policy.
pub fn blue_best_response_values(game: &Game, red: &SupportPolicy) -> Result<Array2<f64>> {
    red.check(game)?;
    Ok(blue_best_expected(game, |s, out| red.expected_jam(game, s, out)).0)
}

/// Expected reward at each step from s_0 under (π, μ), pushed forward exactly.
pub fn expected_step_rewards(
    game: &Game,
    red: &SupportPolicy,
    blue: &PolicyTable,
) -> Result<Vec<f64>> {
    red.check(game)?;
    let n = game.blue_count();
    let mut jam = vec![0.0; n];
    Ok(push_forward_rewards(game, blue, |s| {
        red.expected_jam(game, s, &mut jam);
        (0..n).map(|b| jam[b] + game.switch_term(s.head, b)).collect()
    }))
}
