//! M2AC — minimax actor–critic (SPEC §3.3; paper §3.3, Algorithm 2, Eqs. 17–18).
//!
//! Blue's minimisation is taken apart into N *threads*, one per Blue action:
//! in thread n Blue plays b = n at every step, so thread n is a plain MDP for
//! Red, solved by an off-policy actor–critic. The decision rule then takes
//! the minimum over the threads' critics — Red assumes Blue commits to the
//! head that hurts Red most — and plays that thread's actor. No LP anywhere.
//!
//! Thread n owns an actor π_θn (M·N logits, one softmax per jammer, so
//! π(a|s) = Π_i π_i(a_i|s)), a critic V_φn, a target critic V_φ'n, a replay
//! buffer D_n and its own random streams `m2ac/thread{n}/{init,act,replay,start,refit}`.
//! Actions are per-jammer targets throughout (sampled per jammer, replayed
//! as targets), so no joint index is formed and M2AC runs at any swarm size.
//! Per environment step, with ε the current exploration rate:
//!
//! ```text
//! a ~ β(·|s) = (1 − ε)·π_θn(·|s) + ε·uniform(A)          (behaviour policy)
//! D_n ← (s, a, r = r(s, a, n), s', done, β(a|s))
//! sample a batch of B transitions k from D_n, then
//!   ρ_k = min(π_θn(a_k|s_k) / β_k, rho_max)                (truncated IS ratio)
//!   y_k = r_k + γ·V_φ'n(s'_k)·(1 − done_k)                 (held constant)
//!   δ_k = y_k − V_φn(s_k)
//!   critic: φ ← Adam(∇_φ (1/B) Σ ρ_k δ_k² / 2)               (Eq. 18)
//!   actor:  θ ← Adam(−∇_θ (1/B) Σ [ρ_k δ_k ln π_θ(a_k|s_k) + c_H·H(π_θ(·|s_k))])  (Eq. 17)
//!   target: φ' ← τ·φ + (1 − τ)·φ'
//! ```
//!
//! (δ uses the critic before its update; the actor's coefficient ρδ is a
//! constant, [`loss::actor_loss`].) Updates start once D_n holds `learning_starts`
//! transitions, happen every `train_every` steps, and the actor joins after
//! `actor_delay` critic updates. The critic's network outputs V/`value_scale`,
//! so its outputs are O(1) whatever the reward magnitude; every equation
//! above, ρδ and c_H included, is in reward units.
//!
//! ε decays linearly from `epsilon_start` to `epsilon_end`, and c_H from
//! `entropy_coef` to `entropy_end`, over the first `epsilon_decay_fraction`
//! of the thread's episodes. Training episodes start at
//! [`TrainContext::start_state`]'s distribution.
//!
//! **Step 15 (critic refit).** TD bootstrapping over a 50-step horizon leaves
//! the critic biased (the target lags, and the actor moved under it), and the
//! decision rule compares critics across threads, so after training each
//! critic is re-fitted to the final actor's on-policy returns:
//! `critic_refit_episodes` rollouts with β = π (ε = 0) against Blue n,
//! rollout e starting at state e mod T·N (every state in turn; s_0 only
//! without exploring starts), give Monte-Carlo returns
//! G_t = Σ_{u≥t} γ^{u−t} r_u; they are averaged per visited state (t, h), and
//! `critic_refit_steps` Adam steps on batches of visited states minimise
//! (1/B) Σ (Ĝ(s_k) − V_φn(s_k))²/2; then φ' ← φ. This is training time.
//!
//! **Decision.** n* = argmin_n V_φn(s) (ties → lowest n), a ~ π_θn*(·|s).
//!
//! **Determinism.** The threads share nothing while training (their own
//! networks, buffers and named streams), and run with rayon's `par_iter_mut`
//! between checkpoints, so the numbers do not depend on the pool size.

use ndarray::Array2;
use rand::Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::replay::{Replay, SlotTargets};
use super::{
    Decision, Learner, LearnerConfig, LinearSchedule, Observer, RedMix, TrainContext, ViewAt,
    check_unit, section_toml,
};
use crate::error::{Error, Result};
use crate::game::{Game, State};
use crate::lp::Backend;
use crate::rng::{Rng64, rng_stream};
use crate::store::metric;
use crate::nn::{Adam, FactorisedPolicy, Mlp, NetConfig, Params, RowScratch, Workspace, loss};

/// The old spellings of M2AC's keys, (old, current); both are accepted.
pub const KEY_ALIASES: &[(&str, &str)] = &[
    ("epsilon_decay", "epsilon_decay_fraction"),
    ("replay_size", "buffer_size"),
    ("warmup", "learning_starts"),
    ("update_every", "train_every"),
    ("batch", "batch_size"),
];

/// Keys added after results were first stored (none yet); see
/// `m2dqn::ADDED_KEYS`.
pub const ADDED_KEYS: &[&str] = &[];

/// M2AC hyper-parameters (config table `[m2ac]`; sub-tables `[m2ac.actor]`
/// and `[m2ac.critic]`, whose missing keys keep these defaults). Why each
/// default was chosen, with the runs that chose it: paper.md, appendix A.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct M2acConfig {
    /// Training episodes *per thread* (default 900): what the hardest
    /// thread needs for its actor at s_0 to settle on its head.
    pub episodes: usize,
    /// Exploration rate at the first episode (default 0.5).
    pub epsilon_start: f64,
    /// Exploration rate after the decay (default 0.02).
    pub epsilon_end: f64,
    /// Fraction of the episodes over which ε and the entropy bonus move
    /// linearly to their end values (default 0.8).
    pub epsilon_decay_fraction: f64,
    /// Truncation of the importance ratio π/β (default 2.0): old samples
    /// keep some weight, one unlikely action cannot dominate a batch.
    pub rho_max: f64,
    /// Soft target-critic update rate (default 0.01).
    pub tau: f64,
    /// Replay capacity per thread in transitions (default 20 000).
    pub buffer_size: usize,
    /// Transitions collected before the first update (default 500).
    pub learning_starts: usize,
    /// Critic updates before the actor's first update (default 1000): until
    /// the critic has a baseline, δ ≈ r > 0 reinforces whatever is sampled.
    pub actor_delay: usize,
    /// Environment steps per update (default 1: the paper updates every step).
    pub train_every: usize,
    /// Samples per update (default 32, paper §4.1).
    pub batch_size: usize,
    /// Entropy-bonus coefficient c_H at the first episode, in reward units
    /// (default 0.1): keeps a softmax from collapsing early on whatever
    /// target the noisy δ favoured.
    pub entropy_coef: f64,
    /// Floor c_H decays to (default 0.005): keeps a drift onto a member
    /// reversible, small enough for the actor to commit to its head.
    pub entropy_end: f64,
    /// Networks output V/value_scale (default 50, the order of V*_0), so
    /// outputs stay O(1).
    pub value_scale: f64,
    /// On-policy rollouts per thread for the final critic refit (Step 15;
    /// default 300 ≥ T·N at 5v5, so every state starts one; 0 skips it).
    pub critic_refit_episodes: usize,
    /// Adam steps of the critic refit (default 3000).
    pub critic_refit_steps: usize,
    /// Actor network (default hidden [64, 64], relu, lr 1.5e-4).
    pub actor: NetConfig,
    /// Critic network (default hidden [64, 64], relu, lr 5e-4).
    pub critic: NetConfig,
}

impl Default for M2acConfig {
    fn default() -> Self {
        M2acConfig {
            episodes: 900,
            epsilon_start: 0.5,
            epsilon_end: 0.02,
            epsilon_decay_fraction: 0.8,
            rho_max: 2.0,
            tau: 0.01,
            buffer_size: 20_000,
            learning_starts: 500,
            actor_delay: 1000,
            train_every: 1,
            batch_size: 32,
            entropy_coef: 0.1,
            entropy_end: 0.005,
            value_scale: 50.0,
            critic_refit_episodes: 300,
            critic_refit_steps: 3000,
            actor: NetConfig {
                lr: 1.5e-4,
                ..NetConfig::default()
            },
            critic: NetConfig::default(),
        }
    }
}

impl LearnerConfig for M2acConfig {
    /// Per thread (one per Blue action): the actor (M·N logits), the
    /// critic and its target copy, and the replay buffer.
    fn net_bytes(&self, game: &Game) -> Vec<(&'static str, f64)> {
        let (d, m, n) = (game.obs_dim(), game.red_count(), game.blue_count());
        let threads = n as f64;
        let critic = self.critic.training_bytes(d, 1, self.batch_size);
        let target = self.critic.training_bytes(d, 1, 0) / 4.0;
        let transition = (2 * d + m + 4) as f64 * 8.0;
        // The buffer grows to its capacity or to every transition trained on.
        let held = (self.buffer_size as f64).min(self.episodes(game) as f64 * game.steps() as f64);
        vec![
            ("m2ac.actor.hidden", threads * self.actor.training_bytes(d, m * n, self.batch_size)),
            ("m2ac.critic.hidden", threads * (critic + target)),
            ("m2ac.buffer_size", threads * held * transition),
        ]
    }
    fn validate(&self, origin: &str) -> Result<()> {
        let err = |key: &str, what: &str| Error::input(format!("{origin}: key `{key}`"), what);
        if self.episodes == 0 {
            return Err(err("episodes", "must be at least 1"));
        }
        check_unit(origin, "epsilon_start", self.epsilon_start)?;
        check_unit(origin, "epsilon_end", self.epsilon_end)?;
        check_unit(origin, "epsilon_decay_fraction", self.epsilon_decay_fraction)?;
        if !(self.rho_max.is_finite() && self.rho_max > 0.0) {
            return Err(err("rho_max", "must be a finite number > 0"));
        }
        if !(self.tau > 0.0 && self.tau <= 1.0) {
            return Err(err("tau", "must be a number in (0, 1]"));
        }
        if self.train_every == 0 {
            return Err(err("train_every", "must be at least 1"));
        }
        if self.batch_size == 0 {
            return Err(err("batch_size", "must be at least 1"));
        }
        if self.buffer_size < self.batch_size {
            return Err(err("buffer_size", "must be at least `batch_size`"));
        }
        // The networks work in f32: beyond these ranges their outputs or
        // gradients overflow and training stops on NaN.
        if !(self.entropy_coef.is_finite() && (0.0..=1e3).contains(&self.entropy_coef)) {
            return Err(err("entropy_coef", "must be a number in [0, 1e3]"));
        }
        if !(self.entropy_end.is_finite() && (0.0..=1e3).contains(&self.entropy_end)) {
            return Err(err("entropy_end", "must be a number in [0, 1e3]"));
        }
        if !(self.value_scale.is_finite() && (1e-6..=1e6).contains(&self.value_scale)) {
            return Err(err(
                "value_scale",
                "must be a number in [1e-6, 1e6] (the order of V*_0 is what it is for)",
            ));
        }
        if self.critic_refit_episodes > 0 && self.critic_refit_steps == 0 {
            return Err(err(
                "critic_refit_steps",
                "must be at least 1 when `critic_refit_episodes` > 0",
            ));
        }
        self.actor.validate(&format!("{origin} [m2ac.actor]"))?;
        self.critic.validate(&format!("{origin} [m2ac.critic]"))?;
        Ok(())
    }

    fn episodes(&self, _game: &Game) -> usize {
        self.episodes
    }

    fn threads(&self, game: &Game) -> usize {
        game.blue_count()
    }

    fn extra_rollouts(&self) -> usize {
        self.critic_refit_episodes
    }

    fn train(&self, ctx: &mut TrainContext) -> Result<Box<dyn Learner>> {
        train(self, ctx)
    }

    /// An actor and a critic step per thread step, no LP (benches/learn).
    fn step_cost_us(&self, game: &Game, _lp: Backend) -> f64 {
        150.0 + 30.0 * game.blue_count() as f64
    }

    fn to_toml(&self) -> toml::Value {
        section_toml(self)
    }
}

impl M2acConfig {
    /// ε over a thread's episodes.
    fn epsilon_schedule(&self) -> LinearSchedule {
        LinearSchedule {
            start: self.epsilon_start,
            end: self.epsilon_end,
            fraction: self.epsilon_decay_fraction,
        }
    }

    /// ε after `episode` of the thread's episodes.
    fn epsilon(&self, episode: usize) -> f64 {
        self.epsilon_schedule().at(episode, self.episodes)
    }

    /// c_H after `episode` of the thread's episodes (decays with ε).
    fn entropy(&self, episode: usize) -> f64 {
        LinearSchedule {
            start: self.entropy_coef,
            end: self.entropy_end,
            ..self.epsilon_schedule()
        }
        .at(episode, self.episodes)
    }
}

/// One stored step of thread n (Blue's action is always n).
#[derive(Debug, Clone, Copy)]
/// A replayed step; its per-jammer targets a sit in the thread's
/// `replay_targets` at the transition's slot (M entries), so no joint index
/// is ever formed.
struct Transition {
    s: State,
    r: f32,
    next: State,
    done: bool,
    /// β(a|s) at the time of acting.
    beta: f32,
}

/// Everything thread n owns while training.
struct Thread {
    n: usize,
    actor: Mlp<f32>,
    critic: Mlp<f32>,
    target: Mlp<f32>,
    actor_opt: Adam<f32>,
    critic_opt: Adam<f32>,
    replay: Replay<Transition>,
    rng_act: Rng64,
    rng_replay: Rng64,
    rng_start: Rng64,
    episodes_done: usize,
    env_steps: u64,
    // Loss sums since the last checkpoint.
    actor_loss_sum: f64,
    critic_loss_sum: f64,
    updates: usize,
    actor_updates: usize,
    /// Updates since the start of training (for `actor_delay`).
    total_updates: usize,
    // Reused buffers.
    obs1: Array2<f32>,
    ws_act: Workspace<f32>,
    ws_actor: Workspace<f32>,
    ws_critic: Workspace<f32>,
    ws_target: Workspace<f32>,
    actor_grads: Params<f32>,
    critic_grads: Params<f32>,
    xs: Array2<f32>,
    xs_next: Array2<f32>,
    d_logits: Array2<f32>,
    d_v: Array2<f32>,
    idx: Vec<usize>,
    /// The batch's targets, M per sample.
    actions: Vec<usize>,
    /// Targets of every replayed transition, M per slot.
    replay_targets: SlotTargets,
    /// The acting step's targets (M).
    act_targets: Vec<usize>,
    targets: Vec<f32>,
    rho: Vec<f32>,
    coef: Vec<f32>,
}

/// The settings every thread reads (shared, immutable).
struct Shared<'g> {
    game: &'g Game,
    policy: FactorisedPolicy,
    cfg: &'g M2acConfig,
    exploring_starts: bool,
    seed: u64,
    observer: &'g dyn Observer,
}

impl Shared<'_> {
    /// The start of an episode, drawn like [`TrainContext::start_state`]
    /// (the context itself stays outside the parallel section).
    fn start_state(&self, rng: &mut Rng64) -> State {
        super::start_state(self.game, self.exploring_starts, rng)
    }
}

fn row_mut(x: &mut Array2<f32>, k: usize) -> Result<&mut [f32]> {
    x.row_mut(k).into_slice().ok_or_else(|| Error::Internal {
        what: "m2ac".into(),
        message: "observation buffer is not contiguous".into(),
    })
}

impl Thread {
    fn new(
        n: usize,
        cfg: &M2acConfig,
        game: &Game,
        policy: &FactorisedPolicy,
        seed: u64,
    ) -> Result<Self> {
        let d = game.obs_dim();
        let mut rng_init = rng_stream(seed, &format!("m2ac/thread{n}/init"));
        let actor = Mlp::<f32>::from_config(d, policy.n_logits(), &cfg.actor, &mut rng_init)?;
        let critic = Mlp::<f32>::from_config(d, 1, &cfg.critic, &mut rng_init)?;
        let target = critic.clone();
        let b = cfg.batch_size;
        Ok(Thread {
            n,
            actor_opt: Adam::from_config(&actor, &cfg.actor),
            critic_opt: Adam::from_config(&critic, &cfg.critic),
            replay: Replay::new(cfg.buffer_size),
            rng_act: rng_stream(seed, &format!("m2ac/thread{n}/act")),
            rng_replay: rng_stream(seed, &format!("m2ac/thread{n}/replay")),
            rng_start: rng_stream(seed, &format!("m2ac/thread{n}/start")),
            episodes_done: 0,
            env_steps: 0,
            actor_loss_sum: 0.0,
            critic_loss_sum: 0.0,
            updates: 0,
            actor_updates: 0,
            total_updates: 0,
            obs1: Array2::zeros((1, d)),
            ws_act: actor.workspace(1),
            ws_actor: actor.workspace(b),
            ws_critic: critic.workspace(b),
            ws_target: target.workspace(b),
            actor_grads: actor.zero_grads(),
            critic_grads: critic.zero_grads(),
            xs: Array2::zeros((b, d)),
            xs_next: Array2::zeros((b, d)),
            d_logits: Array2::zeros((b, policy.n_logits())),
            d_v: Array2::zeros((b, 1)),
            idx: Vec::with_capacity(b),
            actions: vec![0; b * game.red_count()],
            replay_targets: SlotTargets::new(game.red_count()),
            act_targets: vec![0; game.red_count()],
            targets: vec![0.0; b],
            rho: vec![0.0; b],
            coef: vec![0.0; b],
            actor,
            critic,
            target,
        })
    }

    /// Trains until `until` episodes are done.
    fn train_until(&mut self, until: usize, sh: &Shared) -> Result<()> {
        let (game, cfg) = (sh.game, sh.cfg);
        let learning_starts = cfg.learning_starts.max(cfg.batch_size);
        while self.episodes_done < until {
            let eps = cfg.epsilon(self.episodes_done);
            let mut s = sh.start_state(&mut self.rng_start);
            while s.t < game.steps() {
                game.observe_into(s, row_mut(&mut self.obs1, 0)?);
                let logits = self.actor.forward(self.obs1.view(), &mut self.ws_act)?;
                let beta = sh.policy.sample_behaviour_targets(
                    logits.row(0),
                    eps,
                    &mut self.rng_act,
                    &mut self.act_targets,
                )?;
                let step = game.step_targets(s, &self.act_targets, self.n);
                let slot = self.replay.push(Transition {
                    s,
                    r: step.reward as f32,
                    next: step.next,
                    done: step.done,
                    beta: beta as f32,
                });
                self.replay_targets.set(slot, &self.act_targets);
                self.env_steps += 1;
                if self.replay.len() >= learning_starts
                    && self.env_steps.is_multiple_of(cfg.train_every as u64)
                {
                    self.update(sh)?;
                }
                s = step.next;
            }
            self.episodes_done += 1;
            sh.observer.advance(1);
        }
        Ok(())
    }

    /// One actor and critic update on a replay batch (module doc).
    fn update(&mut self, sh: &Shared) -> Result<()> {
        let (game, cfg) = (sh.game, sh.cfg);
        let b = cfg.batch_size;
        let scale = cfg.value_scale as f32;
        let gamma = game.gamma() as f32;
        self.replay
            .sample_indices(b, &mut self.rng_replay, &mut self.idx);
        for k in 0..b {
            let tr = *self.replay.get(self.idx[k]);
            game.observe_into(tr.s, row_mut(&mut self.xs, k)?);
            game.observe_into(tr.next, row_mut(&mut self.xs_next, k)?);
            let m = self.act_targets.len();
            self.replay_targets
                .read_into(self.idx[k], &mut self.actions[k * m..(k + 1) * m]);
        }
        // Targets in network units: y/scale = r/scale + γ·V'(s')·(1 − done).
        let v_next = self
            .target
            .forward(self.xs_next.view(), &mut self.ws_target)?;
        for k in 0..b {
            let tr = self.replay.get(self.idx[k]);
            let boot = if tr.done { 0.0 } else { gamma * v_next[[k, 0]] };
            self.targets[k] = tr.r / scale + boot;
        }
        let logits = self.actor.forward(self.xs.view(), &mut self.ws_actor)?;
        for k in 0..b {
            let tr = self.replay.get(self.idx[k]);
            let m = self.act_targets.len();
            let a = &self.actions[k * m..(k + 1) * m];
            let pi = sh.policy.log_prob_targets(logits.row(k), a)?.exp();
            self.rho[k] = (pi / tr.beta).min(cfg.rho_max as f32);
        }
        let v = self.critic.forward(self.xs.view(), &mut self.ws_critic)?;
        for k in 0..b {
            // ρδ in reward units, so `entropy_coef` is in reward units too.
            self.coef[k] = self.rho[k] * (self.targets[k] - v[[k, 0]]) * scale;
        }
        let c_loss = loss::critic_loss(v, &self.targets, &self.rho, &mut self.d_v)?;
        self.critic
            .backward(&mut self.ws_critic, self.d_v.view(), &mut self.critic_grads)?;
        self.critic_opt
            .step(&mut self.critic, &mut self.critic_grads)?;

        self.total_updates += 1;
        self.updates += 1;
        self.critic_loss_sum += f64::from(c_loss) * cfg.value_scale * cfg.value_scale;
        self.target.soft_update_from(&self.critic, cfg.tau)?;
        if self.total_updates <= cfg.actor_delay {
            return Ok(());
        }
        let logits = self.ws_actor.output();
        let a_loss = loss::actor_loss(
            &sh.policy,
            logits,
            &self.actions,
            &self.coef,
            &mut self.d_logits,
        )?;
        let c_h = cfg.entropy(self.episodes_done);
        if c_h > 0.0 {
            loss::add_entropy_bonus(
                &sh.policy,
                self.ws_actor.output(),
                c_h as f32,
                &mut self.d_logits,
            )?;
        }
        self.actor.backward(
            &mut self.ws_actor,
            self.d_logits.view(),
            &mut self.actor_grads,
        )?;
        self.actor_opt
            .step(&mut self.actor, &mut self.actor_grads)?;
        // Losses in reward units (the critic's in squared reward units).
        self.actor_loss_sum += f64::from(a_loss);
        self.actor_updates += 1;
        Ok(())
    }

    /// Step 15: re-fits the critic to the final actor's on-policy
    /// Monte-Carlo returns (module doc), then copies it to the target.
    fn refit_critic(&mut self, sh: &Shared) -> Result<()> {
        let (game, cfg) = (sh.game, sh.cfg);
        if cfg.critic_refit_episodes == 0 {
            return Ok(());
        }
        let (steps, nb) = (game.steps(), game.blue_count());
        let gamma = game.gamma();
        let mut rng = rng_stream(sh.seed, &format!("m2ac/thread{}/refit", self.n));
        let mut sum = vec![0.0f64; steps * nb];
        let mut count = vec![0u32; steps * nb];
        let mut visited: Vec<State> = Vec::with_capacity(steps);
        let mut rewards: Vec<f64> = Vec::with_capacity(steps);
        for e in 0..cfg.critic_refit_episodes {
            visited.clear();
            rewards.clear();
            // Stratified exploring starts: episode e starts at state e mod T·N,
            // so every (t, h) gets a return even with few episodes (uniform
            // draws would leave ~1/e of the states, often s_0, unvisited).
            let mut s = if sh.exploring_starts {
                let i = e % (steps * nb);
                State {
                    t: i / nb,
                    head: i % nb,
                }
            } else {
                game.initial_state()
            };
            while s.t < steps {
                game.observe_into(s, row_mut(&mut self.obs1, 0)?);
                let logits = self.actor.forward(self.obs1.view(), &mut self.ws_act)?;
                sh.policy
                    .sample_targets(logits.row(0), &mut rng, &mut self.act_targets)?;
                let step = game.step_targets(s, &self.act_targets, self.n);
                visited.push(s);
                rewards.push(step.reward);
                s = step.next;
            }
            self.env_steps += visited.len() as u64;
            let mut g = 0.0;
            for (s, r) in visited.iter().zip(&rewards).rev() {
                g = r + gamma * g;
                let i = s.t * nb + s.head;
                sum[i] += g;
                count[i] += 1;
            }
        }
        let states: Vec<(State, f32)> = (0..steps * nb)
            .filter(|&i| count[i] > 0)
            .map(|i| {
                let s = State {
                    t: i / nb,
                    head: i % nb,
                };
                (s, (sum[i] / f64::from(count[i]) / cfg.value_scale) as f32)
            })
            .collect();
        let b = cfg.batch_size;
        let ones = vec![1.0f32; b];
        for _ in 0..cfg.critic_refit_steps {
            for k in 0..b {
                let (s, y) = states[rng.random_range(0..states.len())];
                game.observe_into(s, row_mut(&mut self.xs, k)?);
                self.targets[k] = y;
            }
            let v = self.critic.forward(self.xs.view(), &mut self.ws_critic)?;
            loss::critic_loss(v, &self.targets, &ones, &mut self.d_v)?;
            self.critic
                .backward(&mut self.ws_critic, self.d_v.view(), &mut self.critic_grads)?;
            self.critic_opt
                .step(&mut self.critic, &mut self.critic_grads)?;
        }
        self.target.copy_from(&self.critic)?;
        Ok(())
    }
}

/// The trained M2AC: N actors and critics, and the buffers of the fast
/// decision path.
pub struct M2acLearner {
    game: Game,
    policy: FactorisedPolicy,
    actors: Vec<Mlp<f32>>,
    critics: Vec<Mlp<f32>>,
    value_scale: f64,
    obs: Array2<f32>,
    ws_actor: Workspace<f32>,
    ws_critic: Workspace<f32>,
    values: Vec<f64>,
    /// The decision fast path's observation and scratch (`decide`).
    obs_row: Vec<f32>,
    row: RowScratch<f32>,
}

impl M2acLearner {
    fn from_threads(
        game: &Game,
        policy: FactorisedPolicy,
        threads: &[Thread],
        value_scale: f64,
    ) -> Self {
        let actors: Vec<Mlp<f32>> = threads.iter().map(|t| t.actor.clone()).collect();
        let critics: Vec<Mlp<f32>> = threads.iter().map(|t| t.critic.clone()).collect();
        M2acLearner {
            game: game.clone(),
            policy,
            obs: Array2::zeros((1, game.obs_dim())),
            ws_actor: actors[0].workspace(1),
            ws_critic: critics[0].workspace(1),
            values: vec![0.0; critics.len()],
            obs_row: vec![0.0; game.obs_dim()],
            row: RowScratch::default(),
            actors,
            critics,
            value_scale,
        }
    }

    fn check_state(&self, s: State) -> Result<()> {
        if s.t >= self.game.steps() || s.head >= self.game.blue_count() {
            return Err(Error::Internal {
                what: "m2ac".into(),
                message: format!("state {s:?} is outside the game"),
            });
        }
        Ok(())
    }

    fn observe(&mut self, s: State) -> Result<()> {
        self.check_state(s)?;
        self.game.observe_into(s, row_mut(&mut self.obs, 0)?);
        Ok(())
    }

    /// V_k at the observed state, in reward units.
    fn critic_value(&mut self, k: usize) -> Result<f64> {
        let v = self.critics[k].forward(self.obs.view(), &mut self.ws_critic)?;
        Ok(f64::from(v[[0, 0]]) * self.value_scale)
    }

    /// Fills `values` with every critic at the observed state and returns
    /// argmin_n (ties → lowest n).
    fn argmin_thread(&mut self) -> Result<usize> {
        let mut best = 0;
        for k in 0..self.critics.len() {
            let v = self.critic_value(k)?;
            self.values[k] = v;
            if v < self.values[best] {
                best = k;
            }
        }
        Ok(best)
    }

    /// Actor k's per-jammer marginals at the observed state, in f64 (in f32
    /// a softmax sums to 1 only within ~1e-7, short of the exact
    /// evaluation's tolerance).
    fn red_probs(&mut self, k: usize) -> Result<RedMix> {
        let logits = self.actors[k].forward(self.obs.view(), &mut self.ws_actor)?;
        let z = logits.row(0).mapv(f64::from);
        let mut p = ndarray::Array1::zeros(self.policy.n_logits());
        self.policy.marginals(z.view(), p.view_mut())?;
        Ok(RedMix::Product(p.to_vec()))
    }
}

impl Learner for M2acLearner {
    fn views(&self) -> usize {
        self.actors.len()
    }
    fn view_thread(&self, k: usize) -> Option<usize> {
        Some(k)
    }
    fn view(&mut self, k: usize, s: State) -> Result<ViewAt> {
        if k >= self.actors.len() {
            return Err(Error::Internal {
                what: "m2ac".into(),
                message: format!("view {k} of {}", self.actors.len()),
            });
        }
        self.observe(s)?;
        let mut blue = vec![0.0; self.game.blue_count()];
        blue[k] = 1.0;
        Ok(ViewAt {
            red: self.red_probs(k)?,
            blue,
            value: self.critic_value(k)?,
        })
    }
    fn decision(&mut self, s: State) -> Result<Decision> {
        self.observe(s)?;
        let n = self.argmin_thread()?;
        Ok(Decision {
            red: self.red_probs(n)?,
            value: self.values[n],
            view: n,
        })
    }
    /// The fast path: per-row forward passes (no matrix-product packing),
    /// argmin over the critics, one actor pass, one sample per jammer.
    fn decide(&mut self, s: State, rng: &mut Rng64, targets: &mut [usize]) -> Result<()> {
        self.check_state(s)?;
        self.game.observe_into(s, &mut self.obs_row);
        let mut best = (0, f32::INFINITY);
        for (k, critic) in self.critics.iter().enumerate() {
            let v = critic.forward_row(&self.obs_row, &mut self.row)?[0];
            if v < best.1 {
                best = (k, v);
            }
        }
        let logits = self.actors[best.0].forward_row(&self.obs_row, &mut self.row)?;
        self.policy
            .sample_targets(ndarray::ArrayView1::from(logits), rng, targets)
    }
    fn value_estimate(&mut self, s: State) -> Result<f64> {
        self.observe(s)?;
        let n = self.argmin_thread()?;
        Ok(self.values[n])
    }
}

/// Trains M2AC (module doc): N threads in parallel between checkpoints,
/// the critic refit after the last chunk, then the final checkpoint.
pub fn train(cfg: &M2acConfig, ctx: &mut TrainContext) -> Result<Box<dyn Learner>> {
    let game = ctx.game;
    let nb = game.blue_count();
    let policy = FactorisedPolicy::new(game.red_count(), nb)?;
    let mut threads = (0..nb)
        .map(|n| Thread::new(n, cfg, game, &policy, ctx.seed))
        .collect::<Result<Vec<_>>>()?;
    let observer = ctx.observer;
    observer.set_total(nb * cfg.episodes);
    let shared = Shared {
        game,
        policy,
        cfg,
        exploring_starts: ctx.exploring_starts,
        seed: ctx.seed,
        observer,
    };
    let marks = ctx.checkpoint_episodes(cfg.episodes);
    let last = marks.last().copied().unwrap_or(cfg.episodes);
    for &until in &marks {
        let steps_before: u64 = threads.iter().map(|t| t.env_steps).sum();
        let meter = ctx.cpu_meter();
        ctx.time_parallel(|| {
            threads
                .par_iter_mut()
                .try_for_each(|th| meter.measure(|| th.train_until(until, &shared)))?;
            if until == last {
                threads
                    .par_iter_mut()
                    .try_for_each(|th| meter.measure(|| th.refit_critic(&shared)))?;
            }
            Ok::<(), Error>(())
        })?;
        let steps_after: u64 = threads.iter().map(|t| t.env_steps).sum();
        ctx.add_env_steps(steps_after - steps_before);
        for th in &mut threads {
            let n = Some(th.n);
            // Means since the last checkpoint; no point while a network has
            // not been updated yet (warm-up, actor delay).
            if th.actor_updates > 0 {
                let mean = th.actor_loss_sum / th.actor_updates as f64;
                observer.record(until, n, metric::ACTOR_LOSS, mean);
            }
            if th.updates > 0 {
                let mean = th.critic_loss_sum / th.updates as f64;
                observer.record(until, n, metric::CRITIC_LOSS, mean);
            }
            observer.record(until, n, metric::EPSILON, cfg.epsilon(th.episodes_done));
            th.actor_loss_sum = 0.0;
            th.critic_loss_sum = 0.0;
            th.updates = 0;
            th.actor_updates = 0;
        }
        let mut learner = M2acLearner::from_threads(game, policy, &threads, cfg.value_scale);
        ctx.checkpoint(until, &mut learner)?;
    }
    Ok(Box::new(M2acLearner::from_threads(
        game,
        policy,
        &threads,
        cfg.value_scale,
    )))
}
