//! MAQL: tabular minimax-Q (SPEC §3.1; Littman 1994, paper refs. \[13\], \[32\];
//! the baseline of paper §4, Table 4).
//!
//! One table Q[t, h, a, b] (f64) over every non-terminal state s = (t, h),
//! Red joint action a and Blue action b, initialised to `q_init`. Both sides
//! learn from the same table by self-play. One training step at s:
//!
//! ```text
//!   (v(s), x(s), y(s)) = L(Q(s))                   the matrix-game LP (SPEC §2)
//!   a ~ (1 − ε_R)·x(s) + ε_R·uniform(A)           Red, ε-greedy on its LP strategy
//!   b ~ (1 − ε_B)·y(s) + ε_B·uniform(N)           Blue, ε-greedy on its dual strategy
//!   r = r(s, a, b),  s' = (t + 1, b)
//!   v(s') = val L(Q(s'))  if t + 1 < T,  else 0
//!   δ = r + γ·v(s') − Q(s, a, b)
//!   Q(s, a, b) ← Q(s, a, b) + α_n·δ,   α_n = 1 / (1 + n(s, a, b))^ω
//!   n(s, a, b) ← n(s, a, b) + 1
//! ```
//!
//! n(s, a, b) counts earlier updates of the entry, so the first update of an
//! entry has α = 1 and overwrites the arbitrary initial value. ω = 1 is the
//! running average of the targets; smaller ω forgets old targets faster,
//! which matters here because the targets are not stationary: v(s') grows as
//! the values of later steps are learnt. The game is deterministic, so that
//! drift is the only noise in a target, and the default ω = 0 (α = 1: the
//! entry is its latest target, an asynchronous backward-induction step)
//! learns fastest.
//!
//! ε_R and ε_B fall linearly from their `_start` to their `_end` value over
//! the first `epsilon_decay_fraction` of the episodes and then stay. Every
//! episode starts at `ctx.start_state` (exploring starts, SPEC §3) and runs
//! to the terminal step T.
//!
//! **One LP per environment step.** The LP of Q(s') solved for the target is
//! exactly Red's and Blue's acting LP at s' on the next step: Q(s') cannot
//! change in between because updates only touch Q(s) with t < t + 1. The
//! learner keeps each state's last solution until that state's row is
//! updated, so an episode's first state costs an LP only if it changed since
//! it was last solved. The same per-state cache serves [`Learner::view`] and
//! [`Learner::decision`] during evaluation (Q is fixed then);
//! [`Learner::decide`] always solves afresh, since that solve is MAQL's
//! decision latency.
//!
//! Checkpoints record `q_loss` (mean squared TD error δ² over the updates
//! since the previous checkpoint) and `epsilon` (Red's ε_R at the
//! checkpoint).

use ndarray::ArrayView2;
use serde::{Deserialize, Serialize};

use super::{
    Decision, Learner, LearnerConfig, RedMix, TrainContext, ViewAt, check_unit,
    section_toml,
};
use super::schedule::epsilon_pair;
use crate::error::{Error, Result};
use crate::game::{Game, State};
use crate::lp::{Backend, GameSolution, NativeSolver, lp_cost_us};
use crate::rng::{Rng64, rng_stream, sample_index};
use crate::store::metric;
use rand::Rng;

/// Keys added after results were first stored, whose default is the
/// earlier behaviour for every stored run (no stored run used `native`).
pub const ADDED_KEYS: &[&str] = &["warm_start"];

/// The old spellings of MAQL's keys, (old, current); both are accepted.
pub const KEY_ALIASES: &[(&str, &str)] = &[
    ("epsilon_red_start", "epsilon_start"),
    ("epsilon_red_end", "epsilon_end"),
    ("epsilon_blue_start", "blue_epsilon_start"),
    ("epsilon_blue_end", "blue_epsilon_end"),
    ("epsilon_decay", "epsilon_decay_fraction"),
];

/// Hyper-parameters of tabular minimax-Q (SPEC §3.1). The paper states none
/// of them beyond γ (a game parameter); these defaults are the project's,
/// and why each was chosen is in paper.md, appendix A.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MaqlConfig {
    /// Training episodes (default 20 000, what 3v3 needs; the grids set
    /// larger games' budgets per scenario).
    pub episodes: usize,
    /// Exponent ω of the per-entry learning rate α = 1/(1 + n)^ω (default
    /// 0, i.e. α = 1: the game is deterministic, so a target carries no
    /// noise to average, only staleness). ω in (0.5, 1] is the classic
    /// stochastic-approximation schedule.
    pub alpha_omega: f64,
    /// Initial value of every Q entry (default 0: the rewards are
    /// non-negative, so pessimistic for Red and optimistic for Blue).
    pub q_init: f64,
    /// Red's exploration rate at the first episode (default 0.8): Red's
    /// behaviour changes no visited state or target, and heavy exploration
    /// keeps every joint action's entry fresh.
    pub epsilon_start: f64,
    /// Red's exploration rate after the decay (default 0.8: constant).
    pub epsilon_end: f64,
    /// Blue's exploration rate at the first episode (default 0.5); Blue's
    /// action is the next head, so it decides which states are visited.
    pub blue_epsilon_start: f64,
    /// Blue's exploration rate after the decay (default 0.3): keeps visiting
    /// the heads the equilibrium Blue avoids.
    pub blue_epsilon_end: f64,
    /// Fraction of the episodes over which both ε move linearly to their
    /// end values (default 0.8).
    pub epsilon_decay_fraction: f64,
    /// With `lp_solver = "native"`, start each state's LP from the support
    /// of its previous solution (default true): an update changes one entry
    /// of Q(s), so the old support is nearly right. Same values to the
    /// certificate tolerance; other solvers take no warm start.
    pub warm_start: bool,
}

impl Default for MaqlConfig {
    fn default() -> Self {
        MaqlConfig {
            episodes: 20_000,
            alpha_omega: 0.0,
            q_init: 0.0,
            epsilon_start: 0.8,
            epsilon_end: 0.8,
            blue_epsilon_start: 0.5,
            blue_epsilon_end: 0.3,
            epsilon_decay_fraction: 0.8,
            warm_start: true,
        }
    }
}

impl LearnerConfig for MaqlConfig {
    fn validate(&self, origin: &str) -> Result<()> {
        let key = |k: &str| format!("{origin}: key `{k}`");
        if self.episodes == 0 {
            return Err(Error::input(key("episodes"), "must be at least 1"));
        }
        check_unit(origin, "alpha_omega", self.alpha_omega)?;
        if !self.q_init.is_finite() {
            return Err(Error::input(
                key("q_init"),
                format!("must be a finite number, got {}", self.q_init),
            ));
        }
        super::check_epsilon_keys(
            origin,
            (self.epsilon_start, self.epsilon_end),
            (self.blue_epsilon_start, self.blue_epsilon_end),
            self.epsilon_decay_fraction,
        )
    }

    fn episodes(&self, _game: &Game) -> usize {
        self.episodes
    }

    fn train(&self, ctx: &mut TrainContext) -> Result<Box<dyn Learner>> {
        train(self, ctx)
    }

    /// One LP per step (the target's LP is the next acting LP), plus the
    /// table bookkeeping.
    /// Q (f64) and visit counts (u32) for every (t, h, a, b).
    fn joint_form(&self) -> Option<&'static str> {
        Some("MAQL (its Q table is over joint actions)")
    }
    fn table_bytes(&self, game: &Game) -> f64 {
        (game.steps() * game.blue_count()) as f64
            * game.num_actions() as f64
            * game.blue_count() as f64
            * 12.0
    }

    fn step_cost_us(&self, game: &Game, lp: Backend) -> f64 {
        lp_cost_us(lp, game.num_actions()) + 2.0
    }

    fn to_toml(&self) -> toml::Value {
        section_toml(self)
    }
}

impl MaqlConfig {
    /// (ε_R, ε_B) during episode `e` (0-based).
    fn epsilons(&self, e: usize) -> (f64, f64) {
        epsilon_pair(
            (self.epsilon_start, self.epsilon_end),
            (self.blue_epsilon_start, self.blue_epsilon_end),
            self.epsilon_decay_fraction,
            e,
            self.episodes,
        )
    }
}

/// State `i`'s |A|×N block of the table `q` (a view, no copy).
fn state_block(q: &[f64], actions: usize, n: usize, i: usize) -> ArrayView2<'_, f64> {
    let len = actions * n;
    ArrayView2::from_shape((actions, n), &q[i * len..(i + 1) * len])
        .expect("a state's block is |A|×N by construction")
}

/// The minimax-Q table and what it needs to act and learn.
pub struct Maql {
    game: Game,
    backend: Backend,
    /// Q[t, h, a, b], row-major: state (t, h) owns one contiguous |A|×N block.
    q: Vec<f64>,
    /// n(s, a, b): updates of each entry so far (for α).
    visits: Vec<u32>,
    /// The LP solution of each state's block, kept until the block changes.
    cache: Vec<Option<GameSolution>>,
    /// With the native backend and `warm_start`: its workspace, and each
    /// state's last support (the warm start of its next solve).
    native: Option<NativeSolver>,
    supports: Vec<Vec<usize>>,
    actions: usize,
    n: usize,
}

impl Maql {
    fn new(game: &Game, backend: Backend, cfg: &MaqlConfig) -> Maql {
        let (actions, n) = (game.num_actions(), game.blue_count());
        let states = game.steps() * n;
        let warm = cfg.warm_start && backend == Backend::Native;
        Maql {
            game: game.clone(),
            backend,
            q: vec![cfg.q_init; states * actions * n],
            visits: vec![0; states * actions * n],
            cache: vec![None; states],
            native: warm.then(NativeSolver::new),
            supports: vec![Vec::new(); if warm { states } else { 0 }],
            actions,
            n,
        }
    }

    fn state_index(&self, s: State) -> usize {
        s.t * self.n + s.head
    }

    /// Q(s) as an |A|×N matrix (a view into the table, no copy).
    fn block(&self, s: State) -> ArrayView2<'_, f64> {
        state_block(&self.q, self.actions, self.n, self.state_index(s))
    }

    /// L(Q(s)), solved now (cold: the decision path).
    fn solve(&self, s: State) -> Result<GameSolution> {
        self.backend.solve(self.block(s))
    }

    /// L(Q(s)) from the cache, solving (and caching) only if Q(s) changed
    /// since the last solve; warm-started from the state's last support
    /// when the native solver keeps one.
    fn cached(&mut self, s: State) -> Result<&GameSolution> {
        let i = self.state_index(s);
        if self.cache[i].is_none() {
            let solution = match self.native.as_mut() {
                Some(native) => {
                    // The fields apart: the table is read while the solver
                    // (another field) is borrowed mutably.
                    let block = state_block(&self.q, self.actions, self.n, i);
                    let warm = Some(self.supports[i].as_slice()).filter(|w| !w.is_empty());
                    let solution = native.solve(block, warm)?.clone();
                    self.supports[i].clear();
                    self.supports[i].extend_from_slice(native.support());
                    solution
                }
                None => self.solve(s)?,
            };
            self.cache[i] = Some(solution);
        }
        Ok(self.cache[i].as_ref().expect("filled just above"))
    }

    /// One training episode from `start` with exploration rates (ε_R, ε_B);
    /// returns (Σ δ², number of updates).
    fn episode(
        &mut self,
        start: State,
        eps: (f64, f64),
        omega: f64,
        rng: &mut Rng64,
    ) -> Result<(f64, u64)> {
        let steps = self.game.steps();
        let gamma = self.game.gamma();
        let (mut sq, mut count) = (0.0, 0u64);
        let mut s = start;
        while s.t < steps {
            let (actions, n) = (self.actions, self.n);
            let (a, b) = {
                let sol = self.cached(s)?;
                let a = if rng.random::<f64>() < eps.0 {
                    rng.random_range(0..actions)
                } else {
                    sample_index(&sol.x, rng)
                };
                let b = if rng.random::<f64>() < eps.1 {
                    rng.random_range(0..n)
                } else {
                    sample_index(&sol.y, rng)
                };
                (a, b)
            };
            let step = self.game.step(s, a, b);
            // The LP of Q(s') both gives the target and is the acting LP at
            // s' on the next iteration (it stays cached: Q(s') is untouched).
            let next_value = if step.done {
                0.0
            } else {
                self.cached(step.next)?.value
            };
            let i = self.state_index(s);
            let e = (i * self.actions + a) * self.n + b;
            let delta = step.reward + gamma * next_value - self.q[e];
            let alpha = (1.0 + f64::from(self.visits[e])).powf(-omega);
            self.q[e] += alpha * delta;
            self.visits[e] = self.visits[e].saturating_add(1);
            self.cache[i] = None;
            sq += delta * delta;
            count += 1;
            s = step.next;
        }
        Ok((sq, count))
    }
}

impl Learner for Maql {

    fn views(&self) -> usize {
        1
    }

    fn view_thread(&self, _k: usize) -> Option<usize> {
        None
    }

    fn view(&mut self, _k: usize, s: State) -> Result<ViewAt> {
        let sol = self.cached(s)?;
        Ok(ViewAt {
            red: RedMix::Joint(sol.x.clone()),
            blue: sol.y.clone(),
            value: sol.value,
        })
    }

    fn decision(&mut self, s: State) -> Result<Decision> {
        let sol = self.cached(s)?;
        Ok(Decision {
            red: RedMix::Joint(sol.x.clone()),
            value: sol.value,
            view: 0,
        })
    }

    fn decide(&mut self, s: State, rng: &mut Rng64, targets: &mut [usize]) -> Result<()> {
        // One LP per decision, never cached: this is the latency MAQL pays.
        let sol = self.solve(s)?;
        let a = sample_index(&sol.x, rng);
        self.game.decode_into(a, targets);
        Ok(())
    }

    fn blue_decision(&mut self, s: State) -> Result<Option<Vec<f64>>> {
        Ok(Some(self.cached(s)?.y.clone()))
    }
}

/// Trains tabular minimax-Q for `cfg.episodes` episodes, checkpointing at
/// every episode count of `ctx.checkpoint_episodes`.
pub fn train(cfg: &MaqlConfig, ctx: &mut TrainContext) -> Result<Box<dyn Learner>> {
    let game = ctx.game;
    let mut learner = Maql::new(game, ctx.backend, cfg);
    let mut start_rng = rng_stream(ctx.seed, "maql/start");
    let mut act_rng = rng_stream(ctx.seed, "maql/act");
    ctx.observer.set_total(cfg.episodes);
    let mut done = 0;
    for mark in ctx.checkpoint_episodes(cfg.episodes) {
        let starts: Vec<State> = (done..mark)
            .map(|_| ctx.start_state(&mut start_rng))
            .collect();
        let (sq, count) = ctx.time(|| -> Result<(f64, u64)> {
            let (mut sq, mut count) = (0.0, 0);
            for (e, start) in (done..mark).zip(starts) {
                let (s, c) =
                    learner.episode(start, cfg.epsilons(e), cfg.alpha_omega, &mut act_rng)?;
                sq += s;
                count += c;
            }
            Ok((sq, count))
        })?;
        ctx.add_env_steps(count);
        ctx.observer.advance(mark - done);
        let loss = if count > 0 { sq / count as f64 } else { 0.0 };
        ctx.observer.record(mark, None, metric::Q_LOSS, loss);
        ctx.observer
            .record(mark, None, metric::EPSILON, cfg.epsilons(mark - 1).0);
        ctx.checkpoint(mark, &mut learner)?;
        done = mark;
    }
    Ok(Box::new(learner))
}
