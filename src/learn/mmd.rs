//! MMD — magnetic mirror descent actor–critic, LP-free and not exploitable
//! (SPEC §3.4; Sokota, D'Orazio, Kolter, Loizou, Lanctot, Mitliagkas, Brown,
//! Kroer, "A Unified Approach to Reinforcement Learning, Quantal Response
//! Equilibria, and Two-Player Zero-Sum Games", ICLR 2023, §3–4; optimistic
//! steps after Rakhlin & Sridharan 2013 / Daskalakis & Panageas 2019).
//!
//! Self-play of two actors on one additive critic, every quantity learnt
//! from sampled transitions (the reward and next state `step` returns,
//! nothing else), no LP anywhere:
//!
//! - a **critic** per state s = (t, h) in the additive form of this game's Q*
//!   (SPEC §1.8; the layout of [`AdditiveQ`]):
//!   Q(s, a, b) = u_b(s) + Σ_i w_{i,a_i,b}(s);
//! - a **factorised Red actor**: one softmax per jammer, x_i(·|s) ∈ Δ_K
//!   (K = N targets), π(a|s) = Π_i x_i(a_i|s) (as M2AC's actor);
//! - a **Blue actor**: one softmax over the N heads, y(·|s) ∈ Δ_N;
//! - a **magnet** per softmax and state, ρ_i(·|s) and σ(·|s) (uniform unless
//!   `magnet_lr` > 0).
//!
//! Critic and actors are tables over the game's finite state set {(t, h)}:
//! T·N states, each with N·(1 + M·N) critic entries and M·N + N logits
//! (130 + 30 per state at 5v5, 505 000 critic entries in all at line-10v10).
//! Nothing grows with the joint action count N^M. A decision is one lookup
//! of the state's M softmaxes and one draw per jammer.
//!
//! **Sampling.** An episode starts at [`TrainContext::start_state`]
//! (uniform (t0, h) with exploring starts) and is cut after `rollout_steps`
//! steps (default 1; 0 runs it to T), bootstrapping from the critic at the
//! cut, so that uniform starts spread the samples evenly over the T·N
//! states (why: paper.md, Appendix A.4). Without exploring starts every
//! episode runs from s_0 to T.
//! Both sides act on their actors and explore independently:
//!
//! ```text
//! a_i ~ (1 − ε_R)·x_i(·|s) + ε_R·uniform(K)      for every jammer i
//! b   ~ (1 − ε_B)·y(·|s)   + ε_B·uniform(N)
//! (r, s') = env.step(s, a, b)
//! ```
//!
//! **Updates.** An episode's transitions are replayed last to first
//! (`backward_updates`), so each target already sees its successor's update.
//! At each transition (s, a, b, r, s'), with c = `critic_lr`, η = `eta`,
//! λ = `optimism`, α the current magnet weight, β = `magnet_lr`:
//!
//! ```text
//! critic (expected SARSA on the additive form, normalised LMS):
//!   V(s')  = Σ_b' y_b'(s') · [u_b'(s') + Σ_i Σ_k x_ik(s') w_{i,k,b'}(s')]   (0 at t' = T)
//!   δ      = r + γ·V(s') − [u_b(s) + Σ_i w_{i,a_i,b}(s)]
//!   u_b(s) += c·δ/(M + 1),   w_{i,a_i,b}(s) += c·δ/(M + 1)  for every i
//! the stage game of s read off the critic (exact expectations, no sampling):
//!   q_i(k) = Σ_b y_b(s) w_{i,k,b}(s)                      (Red maximises)
//!   g_b    = u_b(s) + Σ_i Σ_k x_ik(s) w_{i,k,b}(s)        (Blue minimises)
//! optimism (the state's advantages at its previous step, q⁻ and g⁻):
//!   q̂ = q + λ·(q − q⁻),   ĝ = g + λ·(g − g⁻)
//! scale-free step (`scale_free`; σ_R(s) = max_{i,b} range_k w_{i,k,b}(s)):
//!   η_s = η / max(range_b g_b, max_i range_k q_i(k), f·σ_R(s))   (f = `spread_floor`)
//! magnetic mirror descent (Sokota et al. Eq. 6 with the negative-entropy
//! mirror map, closed form), `policy_steps` times, both sides at once:
//!   ln x_i ← [ln x_i + η_s α·ln ρ_i + η_s·q̂_i] / (1 + η_s α)   − log-normaliser
//!   ln y   ← [ln y   + η_s α·ln σ   − η_s·ĝ  ] / (1 + η_s α)   − log-normaliser
//! moving magnet (β > 0 only; a geometric average of the actor's iterates):
//!   ln ρ_i ← (1 − β)·ln ρ_i + β·ln x_i − log-normaliser,  likewise σ
//! ```
//!
//! Each MMD step is π ← argmax_π η⟨q, π⟩ − ηα·KL(π, ρ) − KL(π, π_old) for
//! every softmax separately; the jammers' payoff is additive, so the product
//! of per-jammer steps is the step on the product of simplices. Its fixed
//! point does not depend on η: with the uniform magnet it is the
//! quantal-response equilibrium x_i ∝ exp(q_i/α), y ∝ exp(−g/α) of the
//! critic's stage game (η only sets speed and stability, which is why the
//! step may be rescaled per state). That equilibrium is within O(α) of Nash,
//! so α decays geometrically from `alpha_start` to `alpha_end` over the first
//! `alpha_decay_fraction` of the episodes. Once the critic is exact (Q is
//! additive in this game, SPEC §1.8) the stage game is exact, and the product
//! of the jammers' marginals at its equilibrium is a minimax policy of the
//! joint game.
//!
//! ε_R and ε_B move linearly from their `_start` to their `_end` values over
//! the first `epsilon_decay_fraction` of the episodes. The critic starts at
//! Q ≡ 0, actors and magnets uniform.
//!
//! **Decision.** a_i ~ x_i(·|s) for every jammer; value estimate V(s)
//! (above); Blue's policy y(·|s). The referee judges Red's policy as the
//! product of the marginals ([`MmdCore::marginals`]) in the factored form,
//! so no joint action space is formed at any swarm size.
//!
//! **The core runs on any [`Env`].** The UAV game is one ([`Game`]); a
//! one-step matrix game ([`MatrixGame`]: one "jammer" choosing a row, Blue a
//! column) is another, on which tests/it/mmd.rs checks the core's last iterate
//! against a known mixed equilibrium.
//!
//! **Determinism.** One thread; streams `mmd/start` (episode starts) and
//! `mmd/act` (both sides' actions), derived from the run seed. Nothing runs
//! on the rayon pool, so its size cannot change a number.
//!
//! [`AdditiveQ`]: crate::nn::AdditiveQ

use rand::Rng;
use serde::{Deserialize, Serialize};

pub use super::env::{Env, MatrixGame};
use super::env::{PolicyTables, TableLearner};
use super::{
    Learner, LearnerConfig, LinearSchedule, TrainContext, check_unit, section_toml,
};
use crate::error::{Error, Result};
use crate::game::{Game, State};
use crate::lp::Backend;
use crate::rng::{Rng64, rng_stream, sample_index};
use crate::store::metric;

/// No key was ever renamed.
pub const KEY_ALIASES: &[(&str, &str)] = &[];
/// No key was added after results were first stored.
pub const ADDED_KEYS: &[&str] = &[];

/// MMD hyper-parameters (config table `[mmd]`). Why each default was
/// chosen, with the runs that chose it: paper.md (the MMD section) and
/// `results/mmd-grid`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MmdConfig {
    /// Training episodes (default 2 500 000; each is `rollout_steps` = 1
    /// step at the default, so 2.5 M environment steps).
    pub episodes: usize,
    /// Normalised step c of the critic (default 0.5): one update moves the
    /// sampled entry Q(s, a, b) the fraction c of the way to its target.
    /// In (0, 1]; the game is deterministic, so the only noise in a target
    /// is the drift of the values downstream.
    pub critic_lr: f64,
    /// Mirror-descent step η (default 0.05): per unit of the state's payoff
    /// spread with `scale_free`, else per reward unit.
    pub eta: f64,
    /// Magnet weight α at the first episode, the temperature of the
    /// regularised equilibrium in reward units (default 1.0).
    pub alpha_start: f64,
    /// Magnet weight α after the decay (default 0.005): the residual bias of
    /// the last iterate towards the magnet (results/mmd-grid).
    pub alpha_end: f64,
    /// Fraction of the episodes over which α decays geometrically to
    /// `alpha_end` (default 0.8).
    pub alpha_decay_fraction: f64,
    /// Step β of a moving magnet towards the actor (default 0: the uniform
    /// magnet, whose fixed point is the quantal-response equilibrium at
    /// temperature α; a moving one makes the fixed points Nash equilibria but
    /// trained worse here, results/mmd-grid).
    pub magnet_lr: f64,
    /// MMD steps per visit of a state (default 1).
    pub policy_steps: usize,
    /// Weight λ of the optimistic correction (default 1.0; 0 is plain MMD):
    /// each step uses q + λ·(q − q_prev), q_prev the state's advantages at
    /// its previous step (optimistic mirror descent).
    pub optimism: f64,
    /// Divide η by the state's payoff spread σ(s) (default true): σ(s) =
    /// max(max_b g_b − min_b g_b, max_i (max_k q_i(k) − min_k q_i(k)), floor),
    /// so η is unitless and one step moves the policies of a state with
    /// payoffs of 0.1 as far as those of a state with payoffs of 10. The
    /// fixed point does not depend on η (module doc).
    pub scale_free: bool,
    /// With `scale_free`, σ(s) is at least this fraction of the largest
    /// payoff difference one jammer's choice makes against a single head,
    /// max_{i,b} (max_k w_{i,k,b} − min_k w_{i,k,b}) (default 0.1): the
    /// ranges of q and g vanish at a fully mixed equilibrium, this does not.
    pub spread_floor: f64,
    /// Red's per-jammer exploration rate at the first episode (default 0.5).
    pub epsilon_start: f64,
    /// Red's exploration rate after the decay (default 0.2): the critic
    /// needs every (jammer, target, head) entry sampled.
    pub epsilon_end: f64,
    /// Blue's exploration rate at the first episode (default 0.5).
    pub blue_epsilon_start: f64,
    /// Blue's exploration rate after the decay (default 0.2): Blue's action
    /// is the next head, so it decides which states are visited.
    pub blue_epsilon_end: f64,
    /// Fraction of the episodes over which both ε move linearly to their
    /// end values (default 0.5).
    pub epsilon_decay_fraction: f64,
    /// Steps per training episode before it is cut, bootstrapping from the
    /// critic at the cut (default 1; 0 runs every episode to T). Episodes
    /// start at uniformly drawn states, so a short cut spreads the samples
    /// evenly over the steps t instead of in proportion to t + 1.
    pub rollout_steps: usize,
    /// Replay each episode's transitions last to first (default true);
    /// false updates them in the order they happened.
    pub backward_updates: bool,
}

impl Default for MmdConfig {
    fn default() -> Self {
        MmdConfig {
            episodes: 2_500_000,
            critic_lr: 0.5,
            eta: 0.05,
            alpha_start: 1.0,
            alpha_end: 0.005,
            alpha_decay_fraction: 0.8,
            magnet_lr: 0.0,
            policy_steps: 1,
            optimism: 1.0,
            scale_free: true,
            spread_floor: 0.1,
            epsilon_start: 0.5,
            epsilon_end: 0.2,
            blue_epsilon_start: 0.5,
            blue_epsilon_end: 0.2,
            epsilon_decay_fraction: 0.5,
            rollout_steps: 1,
            backward_updates: true,
        }
    }
}

impl LearnerConfig for MmdConfig {
    fn additive_only(&self) -> Option<&'static str> {
        Some(
            "MMD's critic, which is additive over jammers; M2AC, MAQL and M2DQN with the \
             dense head (`m2dqn.head = \"dense\"`) learn under any physics",
        )
    }

    fn validate(&self, origin: &str) -> Result<()> {
        let err = |key: &str, what: &str| Error::input(format!("{origin}: key `{key}`"), what);
        if self.episodes == 0 {
            return Err(err("episodes", "must be at least 1"));
        }
        if !(self.critic_lr > 0.0 && self.critic_lr <= 1.0) {
            return Err(err("critic_lr", "must be a number in (0, 1]"));
        }
        for (key, v) in [
            ("eta", self.eta),
            ("alpha_start", self.alpha_start),
            ("alpha_end", self.alpha_end),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(err(key, "must be a finite number > 0"));
            }
        }
        check_unit(origin, "alpha_decay_fraction", self.alpha_decay_fraction)?;
        check_unit(origin, "magnet_lr", self.magnet_lr)?;
        if !(self.optimism.is_finite() && self.optimism >= 0.0) {
            return Err(err("optimism", "must be a finite number ≥ 0"));
        }
        if !(self.spread_floor.is_finite() && self.spread_floor >= 0.0) {
            return Err(err("spread_floor", "must be a finite number ≥ 0"));
        }
        if self.policy_steps == 0 {
            return Err(err("policy_steps", "must be at least 1"));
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

    /// The critic and actor tables: T·N states of N·(1 + M·N) critic
    /// entries and four f64 copies of the M·N + N actor entries
    /// (log-probabilities, probabilities, magnet, previous advantages). No
    /// joint-action table.
    fn table_bytes(&self, game: &Game) -> f64 {
        let (m, n) = (game.red_count() as f64, game.blue_count() as f64);
        let states = game.steps() as f64 * n;
        states * (n * (1.0 + m * n) + 4.0 * (m * n + n)) * 8.0
    }

    /// Per step: the critic's expected next value and the MMD steps, each
    /// O(M·N²) (benches/learn). The sweep counts T steps per episode; an
    /// episode here is `rollout_steps` steps (about T/2 without a cut), so
    /// the cost of a real step is spread over the T counted ones.
    fn step_cost_us(&self, game: &Game, _lp: Backend) -> f64 {
        let (m, n) = (game.red_count() as f64, game.blue_count() as f64);
        let real = 0.3 + 0.004 * m * n * n * (1.0 + self.policy_steps as f64);
        let t = game.steps().max(1) as f64;
        let per_episode = if self.rollout_steps == 0 {
            t / 2.0
        } else {
            (self.rollout_steps as f64).min(t)
        };
        real * per_episode / t
    }

    fn to_toml(&self) -> toml::Value {
        section_toml(self)
    }
}

impl MmdConfig {
    /// (ε_R, ε_B) during `episode` (0-based).
    fn epsilons(&self, episode: usize) -> (f64, f64) {
        super::schedule::epsilon_pair(
            (self.epsilon_start, self.epsilon_end),
            (self.blue_epsilon_start, self.blue_epsilon_end),
            self.epsilon_decay_fraction,
            episode,
            self.episodes,
        )
    }

    /// α during `episode`: geometric from `alpha_start` to `alpha_end`.
    fn alpha(&self, episode: usize) -> f64 {
        let p = LinearSchedule {
            start: 0.0,
            end: 1.0,
            fraction: self.alpha_decay_fraction,
        }
        .at(episode, self.episodes);
        self.alpha_start * (self.alpha_end / self.alpha_start).powf(p)
    }

    /// The per-episode settings of the core.
    pub fn schedule(&self, episode: usize) -> EpisodeSettings {
        self.schedule_with(episode, true)
    }

    /// [`schedule`](Self::schedule) for a run with or without exploring
    /// starts: without them every episode starts at s_0, so it runs to T
    /// whatever `rollout_steps` says (a cut would train s_0 alone).
    pub fn schedule_with(&self, episode: usize, exploring_starts: bool) -> EpisodeSettings {
        let (eps_red, eps_blue) = self.epsilons(episode);
        EpisodeSettings {
            eps_red,
            eps_blue,
            alpha: self.alpha(episode),
            eta: self.eta,
            magnet_lr: self.magnet_lr,
            critic_lr: self.critic_lr,
            policy_steps: self.policy_steps,
            optimism: self.optimism,
            rollout_steps: if exploring_starts { self.rollout_steps } else { 0 },
            scale_free: self.scale_free,
            spread_floor: self.spread_floor,
            backward: self.backward_updates,
        }
    }
}

fn core_err(message: impl Into<String>) -> Error {
    Error::Internal {
        what: "mmd".into(),
        message: message.into(),
    }
}

// ---------------------------------------------------------------------------
// The core: tables and updates
// ---------------------------------------------------------------------------

/// The settings of one episode (from [`MmdConfig::schedule`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EpisodeSettings {
    pub eps_red: f64,
    pub eps_blue: f64,
    pub alpha: f64,
    pub eta: f64,
    pub magnet_lr: f64,
    pub critic_lr: f64,
    pub policy_steps: usize,
    pub optimism: f64,
    pub rollout_steps: usize,
    pub scale_free: bool,
    pub spread_floor: f64,
    pub backward: bool,
}

/// One stored step of an episode; the choices are in [`MmdCore::choices`].
#[derive(Debug, Clone, Copy)]
struct Step {
    s: State,
    b: usize,
    r: f64,
    next: State,
}

/// The critic, both actors and their magnets over every state of an
/// [`Env`], and one episode of training (module doc).
#[derive(Debug, Clone)]
pub struct MmdCore {
    m: usize,
    k: usize,
    n: usize,
    steps: usize,
    gamma: f64,
    /// u_b(s) at s·N + b.
    u: Vec<f64>,
    /// w_{i,k,b}(s) at ((s·M + i)·K + k)·N + b.
    w: Vec<f64>,
    /// Red: ln x_i(k|s), x_i(k|s), ln ρ_i(k|s) at s·M·K + i·K + k.
    red_log: Vec<f64>,
    red: Vec<f64>,
    red_magnet: Vec<f64>,
    /// Blue: ln y(b|s), y(b|s), ln σ(b|s) at s·N + b.
    blue_log: Vec<f64>,
    blue: Vec<f64>,
    blue_magnet: Vec<f64>,
    /// The advantages of each state's previous MMD step, q_i(k) at
    /// s·M·K + i·K + k and g_b at s·N + b (the optimistic correction).
    red_prev: Vec<f64>,
    blue_prev: Vec<f64>,
    /// Whether state s has had an MMD step yet.
    stepped: Vec<bool>,
    // Scratch: q_i(k), g_b, an episode's steps and choices.
    q: Vec<f64>,
    g: Vec<f64>,
    episode: Vec<Step>,
    choices: Vec<usize>,
}

/// Normalises a group of log-probabilities in place and writes the
/// probabilities (stable: max subtracted first).
fn normalise(logp: &mut [f64], p: &mut [f64]) {
    let mx = logp.iter().fold(f64::NEG_INFINITY, |m, &v| m.max(v));
    let sum: f64 = logp.iter().map(|&v| (v - mx).exp()).sum();
    let lse = mx + sum.ln();
    for (l, q) in logp.iter_mut().zip(p.iter_mut()) {
        *l -= lse;
        *q = l.exp();
    }
}

/// Normalises a group of log-probabilities in place.
fn normalise_log(logp: &mut [f64]) {
    let mx = logp.iter().fold(f64::NEG_INFINITY, |m, &v| m.max(v));
    let lse = mx + logp.iter().map(|&v| (v - mx).exp()).sum::<f64>().ln();
    logp.iter_mut().for_each(|l| *l -= lse);
}

impl MmdCore {
    /// Q ≡ 0, uniform actors and magnets over every state of `env`.
    pub fn new(env: &dyn Env) -> Result<Self> {
        let (m, k, n, steps) = (env.jammers(), env.options(), env.blue_actions(), env.steps());
        if m == 0 || k == 0 || n == 0 || steps == 0 {
            return Err(core_err(format!(
                "M = {m}, K = {k}, N = {n}, T = {steps}: every size must be at least 1"
            )));
        }
        let states = steps * n;
        let lk = -(k as f64).ln();
        let ln = -(n as f64).ln();
        Ok(MmdCore {
            m,
            k,
            n,
            steps,
            gamma: env.gamma(),
            u: vec![0.0; states * n],
            w: vec![0.0; states * m * k * n],
            red_log: vec![lk; states * m * k],
            red: vec![1.0 / k as f64; states * m * k],
            red_magnet: vec![lk; states * m * k],
            blue_log: vec![ln; states * n],
            blue: vec![1.0 / n as f64; states * n],
            blue_magnet: vec![ln; states * n],
            red_prev: vec![0.0; states * m * k],
            blue_prev: vec![0.0; states * n],
            stepped: vec![false; states],
            q: vec![0.0; m * k],
            g: vec![0.0; n],
            episode: Vec::with_capacity(steps),
            choices: Vec::with_capacity(steps * m),
        })
    }

    /// The table index of s; an error outside the decision states.
    fn index(&self, s: State) -> Result<usize> {
        if s.t >= self.steps || s.head >= self.n {
            return Err(core_err(format!(
                "state (t = {}, h = {}) is not a decision state (T = {}, N = {})",
                s.t, s.head, self.steps, self.n
            )));
        }
        Ok(s.t * self.n + s.head)
    }

    /// Red's per-jammer marginals at s: entry i·K + k is x_i(k|s).
    pub fn marginals(&self, s: State) -> Result<&[f64]> {
        let si = self.index(s)?;
        let len = self.m * self.k;
        Ok(&self.red[si * len..(si + 1) * len])
    }

    /// Blue's policy y(·|s).
    pub fn blue(&self, s: State) -> Result<&[f64]> {
        let si = self.index(s)?;
        Ok(&self.blue[si * self.n..(si + 1) * self.n])
    }

    /// Fills `g` with g_b = u_b + Σ_i Σ_k x_ik w_{i,k,b} at state index si
    /// and returns V = Σ_b y_b g_b.
    fn blue_values(&mut self, si: usize) -> f64 {
        let (m, k, n) = (self.m, self.k, self.n);
        let x = &self.red[si * m * k..(si + 1) * m * k];
        let w = &self.w[si * m * k * n..(si + 1) * m * k * n];
        self.g.copy_from_slice(&self.u[si * n..(si + 1) * n]);
        for (ik, &p) in x.iter().enumerate() {
            let row = &w[ik * n..(ik + 1) * n];
            for (gb, &wb) in self.g.iter_mut().zip(row) {
                *gb += p * wb;
            }
        }
        let y = &self.blue[si * n..(si + 1) * n];
        self.g.iter().zip(y).map(|(g, y)| g * y).sum()
    }

    /// The critic's value of s under both actors, E_{x(s), y(s)} Q(s, a, b).
    pub fn value(&mut self, s: State) -> Result<f64> {
        let si = self.index(s)?;
        Ok(self.blue_values(si))
    }

    /// The Nash gap of (x(s), y(s)) in the critic's stage game at s: what
    /// Red gains by each jammer's best reply to y plus what Blue gains by
    /// its best reply to x, [Σ_b y_b u_b + Σ_i max_k q_i(k)] − min_b g_b
    /// (0 iff the pair is an equilibrium of the stage game).
    pub fn stage_gap(&mut self, s: State) -> Result<f64> {
        let si = self.index(s)?;
        let (m, k, n) = (self.m, self.k, self.n);
        self.blue_values(si);
        let blue_best = self.g.iter().fold(f64::INFINITY, |a, &v| a.min(v));
        let y = &self.blue[si * n..(si + 1) * n];
        let w = &self.w[si * m * k * n..(si + 1) * m * k * n];
        let mut red_best: f64 = self.u[si * n..(si + 1) * n]
            .iter()
            .zip(y)
            .map(|(u, y)| u * y)
            .sum();
        for i in 0..m {
            let best = (0..k)
                .map(|c| {
                    let row = &w[(i * k + c) * n..(i * k + c + 1) * n];
                    row.iter().zip(y).map(|(w, y)| w * y).sum::<f64>()
                })
                .fold(f64::NEG_INFINITY, f64::max);
            red_best += best;
        }
        Ok(red_best - blue_best)
    }

    /// Q(s, a, b) of the critic for Red's per-jammer choices `a`.
    pub fn q_value(&self, s: State, a: &[usize], b: usize) -> Result<f64> {
        let si = self.index(s)?;
        if a.len() != self.m || b >= self.n || a.iter().any(|&c| c >= self.k) {
            return Err(core_err(format!("action ({a:?}, {b}) out of range")));
        }
        let (m, k, n) = (self.m, self.k, self.n);
        let mut q = self.u[si * n + b];
        for (i, &c) in a.iter().enumerate() {
            q += self.w[((si * m + i) * k + c) * n + b];
        }
        Ok(q)
    }

    /// One normalised-LMS step of the critic on (s, a, b) towards `target`;
    /// returns the squared TD error before the step.
    fn critic_step(&mut self, si: usize, a: &[usize], b: usize, target: f64, lr: f64) -> f64 {
        let (m, k, n) = (self.m, self.k, self.n);
        let mut pred = self.u[si * n + b];
        for (i, &c) in a.iter().enumerate() {
            pred += self.w[((si * m + i) * k + c) * n + b];
        }
        let delta = target - pred;
        let step = lr * delta / (m + 1) as f64;
        self.u[si * n + b] += step;
        for (i, &c) in a.iter().enumerate() {
            self.w[((si * m + i) * k + c) * n + b] += step;
        }
        delta * delta
    }

    /// One magnetic-mirror-descent step of both actors at state index si on
    /// the critic's stage game, then the magnets' step (module doc).
    fn policy_step(&mut self, si: usize, set: &EpisodeSettings) {
        let (m, k, n) = (self.m, self.k, self.n);
        self.blue_values(si);
        // q_i(k) = Σ_b y_b w_{i,k,b}
        {
            let y = &self.blue[si * n..(si + 1) * n];
            let w = &self.w[si * m * k * n..(si + 1) * m * k * n];
            for (ik, q) in self.q.iter_mut().enumerate() {
                let row = &w[ik * n..(ik + 1) * n];
                *q = row.iter().zip(y).map(|(w, y)| w * y).sum();
            }
        }
        // Optimism: q ← q + λ(q − q_prev), likewise g (none at a first step).
        let (rp, bp) = (si * m * k..(si + 1) * m * k, si * n..(si + 1) * n);
        if !self.stepped[si] {
            self.red_prev[rp.clone()].copy_from_slice(&self.q);
            self.blue_prev[bp.clone()].copy_from_slice(&self.g);
            self.stepped[si] = true;
        }
        let lam = set.optimism;
        for (q, p) in self.q.iter_mut().zip(&mut self.red_prev[rp]) {
            let now = *q;
            *q += lam * (now - *p);
            *p = now;
        }
        for (g, p) in self.g.iter_mut().zip(&mut self.blue_prev[bp]) {
            let now = *g;
            *g += lam * (now - *p);
            *p = now;
        }
        let (mut eta, alpha) = (set.eta, set.alpha);
        if set.scale_free {
            let range = |v: &[f64]| {
                let (lo, hi) = v.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| {
                    (lo.min(x), hi.max(x))
                });
                hi - lo
            };
            let mut sigma = range(&self.g);
            for i in 0..m {
                sigma = sigma.max(range(&self.q[i * k..(i + 1) * k]));
            }
            // Floor: the most one jammer's choice can change Red's payoff
            // against any single head, max_{i,b} range_k w_{i,k,b}. It does
            // not vanish at a fully mixed equilibrium (where the ranges of q
            // and g do), and is invariant to the critic's redundant offsets.
            let w = &self.w[si * m * k * n..(si + 1) * m * k * n];
            for i in 0..m {
                for b in 0..n {
                    let (lo, hi) = (0..k)
                        .map(|c| w[(i * k + c) * n + b])
                        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                            (lo.min(v), hi.max(v))
                        });
                    sigma = sigma.max(set.spread_floor * (hi - lo));
                }
            }
            if sigma > 1e-9 {
                eta /= sigma;
            }
        }
        let c = 1.0 / (1.0 + eta * alpha);
        let beta = set.magnet_lr;
        let red = si * m * k;
        for i in 0..m {
            let g = red + i * k..red + (i + 1) * k;
            for j in g.clone() {
                self.red_log[j] = c
                    * (self.red_log[j] + eta * alpha * self.red_magnet[j] + eta * self.q[j - red]);
            }
            normalise(&mut self.red_log[g.clone()], &mut self.red[g.clone()]);
            if beta > 0.0 {
                for j in g.clone() {
                    self.red_magnet[j] += beta * (self.red_log[j] - self.red_magnet[j]);
                }
                normalise_log(&mut self.red_magnet[g]);
            }
        }
        let g = si * n..(si + 1) * n;
        for (j, b) in g.clone().zip(0..n) {
            self.blue_log[j] =
                c * (self.blue_log[j] + eta * alpha * self.blue_magnet[j] - eta * self.g[b]);
        }
        normalise(&mut self.blue_log[g.clone()], &mut self.blue[g.clone()]);
        if beta > 0.0 {
            for j in g.clone() {
                self.blue_magnet[j] += beta * (self.blue_log[j] - self.blue_magnet[j]);
            }
            normalise_log(&mut self.blue_magnet[g]);
        }
    }

    /// One training episode from `start` (module doc); returns (Σ δ², number
    /// of transitions).
    pub fn train_episode(
        &mut self,
        env: &dyn Env,
        start: State,
        set: &EpisodeSettings,
        rng: &mut Rng64,
    ) -> Result<(f64, usize)> {
        let (m, k, n) = (self.m, self.k, self.n);
        self.index(start)?;
        self.episode.clear();
        self.choices.clear();
        let mut s = start;
        let limit = if set.rollout_steps == 0 { usize::MAX } else { set.rollout_steps };
        while s.t < self.steps && self.episode.len() < limit {
            let si = self.index(s)?;
            for i in 0..m {
                let c = if rng.random::<f64>() < set.eps_red {
                    rng.random_range(0..k)
                } else {
                    let o = (si * m + i) * k;
                    sample_index(&self.red[o..o + k], rng)
                };
                self.choices.push(c);
            }
            let b = if rng.random::<f64>() < set.eps_blue {
                rng.random_range(0..n)
            } else {
                sample_index(&self.blue[si * n..(si + 1) * n], rng)
            };
            let at = self.choices.len() - m;
            let (r, next) = env.step(s, &self.choices[at..], b);
            if next.t != s.t + 1 || (next.t < self.steps && next.head >= n) {
                return Err(core_err(format!(
                    "the environment stepped from {s:?} to {next:?}"
                )));
            }
            self.episode.push(Step { s, b, r, next });
            s = next;
        }
        let len = self.episode.len();
        let mut sq = 0.0;
        for e in 0..len {
            let e = if set.backward { len - 1 - e } else { e };
            let step = self.episode[e];
            // The choices apart from the tables (borrowed while they change).
            let a = std::mem::take(&mut self.choices);
            sq += self.update(step, &a[e * m..(e + 1) * m], set);
            self.choices = a;
        }
        Ok((sq, len))
    }

    /// The critic step and the actors' MMD steps of one transition; returns
    /// the squared TD error.
    fn update(&mut self, step: Step, a: &[usize], set: &EpisodeSettings) -> f64 {
        let n = self.n;
        let Step { s, b, r, next } = step;
        let si = s.t * n + s.head;
        let boot = if next.t < self.steps {
            self.blue_values(next.t * n + next.head)
        } else {
            0.0
        };
        let sq = self.critic_step(si, a, b, r + self.gamma * boot, set.critic_lr);
        for _ in 0..set.policy_steps {
            self.policy_step(si, set);
        }
        sq
    }

    /// Trains `episodes` episodes on `env` with the settings of `cfg`,
    /// starting every episode at `start(rng)`: the loop the UAV learner runs
    /// between checkpoints, for any environment (tests).
    pub fn train_for(
        &mut self,
        env: &dyn Env,
        cfg: &MmdConfig,
        episodes: std::ops::Range<usize>,
        exploring_starts: bool,
        start: &mut dyn FnMut() -> State,
        rng: &mut Rng64,
    ) -> Result<(f64, usize)> {
        let (mut sq, mut count) = (0.0, 0);
        for e in episodes {
            let s0 = start();
            let set = cfg.schedule_with(e, exploring_starts);
            let (s, c) = self.train_episode(env, s0, &set, rng)?;
            sq += s;
            count += c;
        }
        Ok((sq, count))
    }
}

// ---------------------------------------------------------------------------
// The learner on the UAV game
// ---------------------------------------------------------------------------

impl PolicyTables for MmdCore {
    fn marginals(&self, s: State) -> Result<&[f64]> {
        MmdCore::marginals(self, s)
    }
    fn blue(&self, s: State) -> Result<&[f64]> {
        MmdCore::blue(self, s)
    }
    fn value(&mut self, s: State) -> Result<f64> {
        MmdCore::value(self, s)
    }
}

/// The trained (or training) MMD learner on the UAV game.
pub type MmdLearner = TableLearner<MmdCore>;

/// Trains MMD for `cfg.episodes` episodes (module doc), checkpointing at
/// every count of `ctx.checkpoint_episodes`.
pub fn train(cfg: &MmdConfig, ctx: &mut TrainContext) -> Result<Box<dyn Learner>> {
    let game = ctx.game;
    let mut learner = MmdLearner {
        n: game.blue_count(),
        core: MmdCore::new(game)?,
    };
    let mut start_rng = rng_stream(ctx.seed, "mmd/start");
    let mut act_rng = rng_stream(ctx.seed, "mmd/act");
    ctx.observer.set_total(cfg.episodes);
    let mut done = 0;
    for mark in ctx.checkpoint_episodes(cfg.episodes) {
        let starts: Vec<State> = (done..mark)
            .map(|_| ctx.start_state(&mut start_rng))
            .collect();
        let core = &mut learner.core;
        let exploring = ctx.exploring_starts;
        let (sq, count) = ctx.time(|| {
            let mut it = starts.into_iter();
            let mut next = || it.next().unwrap_or_else(|| game.initial_state());
            core.train_for(game, cfg, done..mark, exploring, &mut next, &mut act_rng)
        })?;
        ctx.add_env_steps(count as u64);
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
