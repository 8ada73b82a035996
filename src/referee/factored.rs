//! The factored referee (SPEC §1.8): the exact equilibrium without the
//! joint action space. Every stage game is separable,
//! G_ab = Σ_i c_t(i, a_i, b) + d_h(b), and is solved by row generation
//! ([`crate::lp::separable`]) warm-started from the support found at the
//! same head one step later, so most states need one or two rounds.
//! Memory O(T·M·N²) (the marginals), work O(rounds·(LP + M·N²)) per state.

use ndarray::Array2;
use rayon::prelude::*;

use crate::error::Result;
use crate::game::{Game, State};
use crate::lp::Backend;
use crate::lp::separable::{
    Separable, StageSolution, restricted_backend, solve_separable, uses_dense,
};

/// Below this many jamming terms per step (M·N²), a step's N stage games
/// are solved on the calling thread.
const PARALLEL_MIN_WORK: usize = 300;

/// Solves the stage game of state (t, head) whose continuation values at
/// t + 1 are `next`, starting from the joint rows `warm` (may be empty).
fn solve_stage(
    game: &Game,
    backend: Backend,
    s: State,
    next: &[f64],
    warm: &[Vec<usize>],
    c_spread: f64,
) -> Result<StageSolution> {
    let d = game.continuation(s.head, next);
    let sep = Separable {
        m: game.red_count(),
        n: game.blue_count(),
        c: game.jam_step(s.t),
        d: &d,
    };
    let where_ = || format!("factored stage game at t = {}, h = {}", s.t, s.head);
    solve_separable(sep, c_spread, backend, warm, &where_)
}

/// The exact equilibrium in the factored form.
#[derive(Debug, Clone)]
pub struct FactoredEquilibrium {
    /// V*_t(h) for t = 0..=T (row T is zero), shape (T+1)×N.
    pub values: Array2<f64>,
    /// Red's per-jammer marginals at every state: index ((t·N + h)·M + i)·N + k.
    pub red: Vec<f64>,
    /// Blue's strategy at every state: index (t·N + h)·N + b.
    pub blue: Vec<f64>,
    /// Red's joint rows with their probabilities at every state (index
    /// t·N + h): the restricted game's mixture, whose marginals these are.
    pub support: Vec<Vec<(Vec<usize>, f64)>>,
    /// The backend of the restricted games.
    pub lp_solver: &'static str,
    /// Rounds of row generation over all states.
    pub rounds: usize,
    /// A certified bound on |values − V*| at t = 0 (every head): each
    /// stage's value is the midpoint of its certificate, within gap/2 of
    /// the stage game's value, and a matrix game's value moves at most as
    /// far as its entries, so E_t = max_h gap_t(h)/2 + γ·E_{t+1}.
    pub value_error_bound: f64,
}

impl FactoredEquilibrium {
    /// V*_t(h).
    pub fn value(&self, s: State) -> f64 {
        self.values[[s.t, s.head]]
    }

    /// Red's marginals at s (M·N entries).
    pub fn marginals(&self, game: &Game, s: State) -> &[f64] {
        let (m, n) = (game.red_count(), game.blue_count());
        let k = (s.t * n + s.head) * m * n;
        &self.red[k..k + m * n]
    }

    /// Blue's strategy at s.
    pub fn blue_at(&self, game: &Game, s: State) -> &[f64] {
        let n = game.blue_count();
        let k = (s.t * n + s.head) * n;
        &self.blue[k..k + n]
    }
}

/// Rough seconds of one factored solve on one core: per state a few
/// rounds of a small LP and the oracle's M·N² scans (fitted to the
/// `exact-factored` benchmark medians, good to a factor of a few).
pub fn estimate_seconds(game: &Game) -> f64 {
    let (m, n) = (game.red_count(), game.blue_count());
    let states = (game.steps() * n) as f64;
    states * (4e-6 + 3e-9 * (m * n * n) as f64)
}

/// The restricted games' backend of the factored form: native where N fits
/// it, else microlp (which the dense tableau of [`dense_game`] stands in
/// for: see [`restricted_solver`]).
pub fn default_backend(game: &Game) -> Backend {
    Backend::referee(game.blue_count())
}

/// The name of what solves the restricted games with `backend`: `dense`
/// (the tableau simplex, microlp where it does not finish) for microlp on
/// games wider than the native solver, else the backend's own.
pub fn restricted_solver(game: &Game, backend: Backend) -> &'static str {
    let backend = restricted_backend(game.blue_count(), backend);
    if uses_dense(game.blue_count(), backend) {
        "dense"
    } else {
        backend.name()
    }
}

/// Solves the game by backward induction in the factored form; the N heads
/// of each step run in parallel (the result does not depend on the thread
/// count), each warm-started from its own support one step later.
pub fn solve_equilibrium(game: &Game, backend: Backend) -> Result<FactoredEquilibrium> {
    game.check_additive(
        "the factored exact solve (`--form factored`, `lp_form = \"factored\"`)",
        "the partition form (`--form partition`, `lp_form = \"partition\"`, or no form named) \
         solves it exactly at any size its search finishes, and the joint form (`--form joint`) \
         where N^M ≤ 2^20",
    )?;
    let (steps, m, n) = (game.steps(), game.red_count(), game.blue_count());
    let backend = restricted_backend(n, backend);
    let mut values = Array2::zeros((steps + 1, n));
    let mut red = vec![0.0; steps * n * m * n];
    let mut blue = vec![0.0; steps * n * n];
    let mut warm: Vec<Vec<Vec<usize>>> = vec![Vec::new(); n];
    let mut support = vec![Vec::new(); steps * n];
    let mut rounds = 0;
    let mut bound = 0.0;
    for t in (0..steps).rev() {
        super::cancel::check()?;
        let next = values.row(t + 1).to_vec();
        let c_spread = Separable {
            m,
            n,
            c: game.jam_step(t),
            d: &next,
        }
        .c_spread();
        let solve = |h: usize| {
            solve_stage(
                game,
                backend,
                State { t, head: h },
                &next,
                &warm[h],
                c_spread,
            )
        };
        // Small stages are cheaper than handing them to the thread pool.
        let solved: Vec<StageSolution> = if m * n * n < PARALLEL_MIN_WORK {
            (0..n).map(solve).collect::<Result<_>>()?
        } else {
            (0..n).into_par_iter().map(solve).collect::<Result<_>>()?
        };
        // The gap's own rounding: a few ulps of the largest payoff.
        let stage_error = solved
            .iter()
            .map(|sol| 0.5 * sol.gap + 1e-14 * sol.value.abs().max(1.0))
            .fold(0.0, f64::max);
        bound = stage_error + game.gamma() * bound;
        for (h, sol) in solved.into_iter().enumerate() {
            values[[t, h]] = sol.value;
            let k = t * n + h;
            red[k * m * n..(k + 1) * m * n].copy_from_slice(&sol.marginals);
            blue[k * n..(k + 1) * n].copy_from_slice(&sol.y);
            rounds += sol.rounds;
            warm[h] = sol.support.iter().map(|(r, _)| r.clone()).collect();
            support[k] = sol.support;
        }
    }
    Ok(FactoredEquilibrium {
        values,
        red,
        blue,
        support,
        lp_solver: restricted_solver(game, backend),
        rounds,
        value_error_bound: bound,
    })
}
