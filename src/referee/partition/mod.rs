//! The partition form of the exact referee (SPEC §1.11): the equilibrium of
//! every physics at any swarm size the oracle can search. Each stage game
//! G_ab = r_jam(t, a, b) + d_h(b) is solved by row generation
//! ([`crate::lp::rowgen`]) over Red's joint actions against all N Blue
//! actions, with Red's exact best response to Blue's restricted y from
//! [`oracle`] (a partition of the jammers over the nodes). A basic solution
//! mixes at most N joint actions, so Red's equilibrium is stored as its
//! support. Every stage is certified by both strategies on the whole game
//! (lower = min_b (xG)_b, upper = the oracle's best row against y), and the
//! certified error accumulates as E_t = max_h gap_t(h)/2 + γ·E_{t+1}.
//! The oracle does not depend on the head, so a step's N stage games share
//! warm starts: every row in the supports one step later.

pub mod oracle;

use ndarray::Array2;
use rayon::prelude::*;

use crate::error::Result;
use crate::game::{Game, State};
use crate::lp::rowgen::{BestRow, RowGame, StageSolution, solve_rows};
use crate::lp::{Backend, CERTIFICATE_TOL};
use crate::lp::separable::{range, restricted_backend, uses_dense};
use oracle::Oracle;

/// Rounds stop once a stage's certified gap is at most this, relative to
/// the stage's payoff scale (the LPs land near round-off; the bound of a
/// swarm game sums T of these).
pub const STOP_TOL: f64 = 1e-12;

/// One stage game (t, h) in the partition form.
struct Stage<'a> {
    game: &'a Game,
    t: usize,
    oracle: &'a Oracle<'a>,
    /// d_h(b) = switch_cost·[b ≠ h] + γ·V_{t+1}(b).
    d: Vec<f64>,
}

impl RowGame for Stage<'_> {
    fn jammers(&self) -> usize {
        self.game.red_count()
    }
    fn columns(&self) -> usize {
        self.game.blue_count()
    }
    fn row_payoffs(&self, targets: &[usize], out: &mut [f64]) {
        for (b, o) in out.iter_mut().enumerate() {
            *o = self.game.jam_targets(self.t, targets, b) + self.d[b];
        }
    }
    fn best_row(&self, y: &[f64], known: &[Vec<usize>]) -> Result<BestRow> {
        let dy: f64 = y.iter().zip(&self.d).map(|(p, d)| p * d).sum();
        let row = self.oracle.best(y, known)?;
        Ok(BestRow {
            payoff: row.payoff + dy,
            ..row
        })
    }
}

/// The exact equilibrium in the partition form.
#[derive(Debug, Clone)]
pub struct PartitionEquilibrium {
    /// V*_t(h) for t = 0..=T (row T is zero), shape (T+1)×N.
    pub values: Array2<f64>,
    /// Red's equilibrium at every state (index t·N + h): joint actions
    /// (each jammer's target) with their probabilities.
    pub support: Vec<Vec<(Vec<usize>, f64)>>,
    /// Red's per-jammer marginals of that support at every state, index
    /// ((t·N + h)·M + i)·N + k (not an equilibrium unless the physics is
    /// additive).
    pub marginals: Vec<f64>,
    /// Blue's strategy at every state: index (t·N + h)·N + b.
    pub blue: Vec<f64>,
    /// The backend of the restricted games.
    pub lp_solver: &'static str,
    /// Rounds of row generation (best responses) over all states.
    pub rounds: usize,
    /// A certified bound on |values − V*| at t = 0 (every head).
    pub value_error_bound: f64,
}

impl PartitionEquilibrium {
    pub fn value(&self, s: State) -> f64 {
        self.values[[s.t, s.head]]
    }

    /// Red's support at s.
    pub fn support_at(&self, game: &Game, s: State) -> &[(Vec<usize>, f64)] {
        &self.support[s.t * game.blue_count() + s.head]
    }

    pub fn blue_at(&self, game: &Game, s: State) -> &[f64] {
        let n = game.blue_count();
        let k = (s.t * n + s.head) * n;
        &self.blue[k..k + n]
    }
}

/// A bound on the jamming part of every stage payoff at step t, the scale of
/// the stage games' tolerances with d's range: Σ_j max_b ν(j, b, ∞) (a
/// node's term is at most its full term).
fn jam_scale(game: &Game, t: usize) -> f64 {
    let n = game.blue_count();
    if game.physics().is_additive() {
        // Σ_i max c_t(i, ·, ·): the additive bound.
        game.jsr_terms(t)
            .chunks(n * n)
            .map(|c| c.iter().copied().fold(0.0, f64::max))
            .sum()
    } else {
        (0..n)
            .map(|j| {
                (0..n)
                    .map(|b| game.node_term(t, j, b, f64::MAX))
                    .fold(0.0, f64::max)
            })
            .sum()
    }
}

/// Solves `game` by backward induction in the partition form; the N heads
/// of a step run in parallel (the result does not depend on the thread
/// count), each warm-started from every support one step later.
pub fn solve_equilibrium(game: &Game, backend: Backend) -> Result<PartitionEquilibrium> {
    let (steps, m, n) = (game.steps(), game.red_count(), game.blue_count());
    let backend = restricted_backend(n, backend);
    let mut values = Array2::zeros((steps + 1, n));
    let mut support = vec![Vec::new(); steps * n];
    let mut marginals = vec![0.0; steps * n * m * n];
    let mut blue = vec![0.0; steps * n * n];
    let mut warm: Vec<Vec<usize>> = Vec::new();
    let mut rounds = 0;
    let mut bound = 0.0;
    for t in (0..steps).rev() {
        crate::referee::cancel::check()?;
        let next = values.row(t + 1).to_vec();
        let oracle = Oracle::new(game, t);
        let jam = jam_scale(game, t);
        let solve = |h: usize| -> Result<StageSolution> {
            let stage = Stage {
                game,
                t,
                oracle: &oracle,
                d: game.continuation(h, &next),
            };
            let scale = jam + range(&stage.d);
            let where_ = || format!("partition stage game at t = {t}, h = {h}");
            solve_rows(
                &stage,
                STOP_TOL * scale,
                CERTIFICATE_TOL * scale,
                backend,
                &warm,
                &where_,
            )
        };
        let solved: Vec<StageSolution> = (0..n).into_par_iter().map(solve).collect::<Result<_>>()?;
        let stage_error = solved
            .iter()
            .map(|sol| 0.5 * sol.gap + 1e-14 * sol.value.abs().max(1.0))
            .fold(0.0, f64::max);
        bound = stage_error + game.gamma() * bound;
        warm.clear();
        for (h, sol) in solved.into_iter().enumerate() {
            values[[t, h]] = sol.value;
            let k = t * n + h;
            marginals[k * m * n..(k + 1) * m * n].copy_from_slice(&sol.marginals);
            blue[k * n..(k + 1) * n].copy_from_slice(&sol.y);
            rounds += sol.rounds;
            for (row, _) in &sol.support {
                if !warm.contains(row) {
                    warm.push(row.clone());
                }
            }
            support[k] = sol.support;
        }
    }
    Ok(PartitionEquilibrium {
        values,
        support,
        marginals,
        blue,
        lp_solver: if uses_dense(n, backend) { "dense" } else { backend.name() },
        rounds,
        value_error_bound: bound,
    })
}

/// Rough seconds of one partition solve on one core: per state a few
/// rounds, each one best response (its search) and a small LP.
pub fn estimate_seconds(game: &Game) -> f64 {
    let (m, n) = (game.red_count(), game.blue_count());
    let states = (game.steps() * n) as f64;
    let per_response = 2e-8 * (m * n * n) as f64 * if game.physics().is_additive() { 1.0 } else { 50.0 };
    states * 4.0 * (2e-5 + per_response)
}
