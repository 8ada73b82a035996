//! M2DQN — minimax DQN (SPEC §3.2; paper §3.2 and Algorithm 1, after
//! Littman's minimax-Q \[13\] with a deep Q-network in place of the table).
//!
//! One network Q_θ(s) maps the observation of s = (t, h) (`Game::observe_into`)
//! to the |A|·N values Q_θ(s, a, b): the |A| × N matrix game of state s.
//! By default the last layer has N·(1 + M·N) units read additively,
//! Q_θ(s, a, b) = u_b(s) + Σ_i w_{i,a_i,b}(s) ([`AdditiveQ`], `head =
//! "additive"`), the exact shape of this game's Q* (see [`QHeadKind`]);
//! `head = "dense"` gives every (a, b) its own unit at index a·N + b
//! ([`QLayout`]), the network of Algorithm 1. The operator L of paper Eq. 6
//! solves that game by LP (`ctx.backend`, f64):
//!
//!   (val Q(s), x(s), y(s)) = L(Q(s)),  val Q(s) = max_x min_b Σ_a x_a Q(s, a, b),
//!
//! x Red's maximin strategy, y Blue's minimax strategy (the dual).
//!
//! Acting (self-play, both sides off the online network):
//!   a ~ (1 − ε_R)·x(s) + ε_R·uniform(A),   b ~ (1 − ε_B)·y(s) + ε_B·uniform(N),
//! with ε_R, ε_B decaying linearly (`epsilon_*`, `blue_epsilon_*`,
//! `epsilon_decay_fraction`).
//!
//! Every `train_every` environment steps, once the replay buffer D holds
//! `learning_starts` transitions, one update on a uniform batch of
//! B = `batch_size` transitions (s, a, b, r, s'):
//!
//!   y_k = r_k + γ · val[Q_θ'(s'_k)]      (one LP per sample; val = 0 if s'_k is terminal)
//!   ℒ(θ) = (1/B) Σ_k ½ (Q_θ(s_k, a_k, b_k) − y_k)²
//!          (`squared_error_additive`, `squared_error_selected` for the dense head)
//!   θ ← Adam(θ, ∇_θ ℒ),   θ' ← θ every `target_period` updates (hard copy).
//!
//! The network works in units of `value_scale` reward: it outputs
//! Q/value_scale and is fitted to y/value_scale. L is invariant to a
//! positive scaling (same x, y; value scaled), so only the fit's
//! conditioning changes.
//!
//! `double = true` bootstraps with the double estimator instead: the online
//! network's strategies (x, y) = L(Q_θ(s')) valued on the target network,
//! y_k = r_k + γ·xᵀ Q_θ'(s'_k) y (a second forward pass per update). Why
//! the defaults differ from a textbook DQN (the LP's max over noisy rows
//! overestimates val Q): paper.md, Appendix A.2.
//!
//! Decision at s: L(Q_θ(s)), one forward pass and one LP per call.
//!
//! **The factored LP** (`lp_form = "factored"`, additive head only; SPEC
//! §1.8). The additive head's game Q_θ(s, a, b) = u_b + Σ_i w_{i,a_i,b} is
//! separable, so L is solved on Red's M·N marginals by row generation
//! ([`crate::lp::separable::solve_separable`]) instead of over the N^M joint
//! rows: the same value val Q(s) (to the certificate's tolerance), x(s) the
//! per-jammer marginals (their product is a maximin strategy of the joint
//! game), y(s) the same kind of minimax strategy. Acting, targets and the
//! decision then need no joint action space, so M2DQN trains at any swarm
//! size: Red explores each jammer uniformly (the joint uniform), samples
//! each jammer from its marginal otherwise, and the replay keeps per-jammer
//! targets. Each state's solve starts from the joint rows of the last
//! acting solve at that state (a warm start; the targets keep their own
//! rows). The checkpoints' and decisions' solves read those rows but never
//! write them, and keep their own cache, so judging never changes what
//! training does next.
//!
//! [`QLayout`]: crate::nn::QLayout
//! [`AdditiveQ`]: crate::nn::AdditiveQ

use std::collections::BTreeSet;

use ndarray::Array2;
use rand::Rng;
use serde::{Deserialize, Serialize};

mod head;

pub use head::QHeadKind;
use head::{FactoredLp, LpWork, QHead};

use super::replay::{Replay, SlotTargets};
use super::schedule::epsilon_pair;
use super::{Decision, Learner, LearnerConfig, LpForm, TrainContext, ViewAt, section_toml};
use crate::error::{Error, Result};
use crate::game::{Game, State};
use crate::lp::{Backend, GameSolution, lp_cost_us};
use crate::nn::{Adam, Mlp, NetConfig, Params, Workspace, loss};
use crate::rng::{Rng64, rng_stream, sample_index};
use crate::store::metric;

/// The old spellings of M2DQN's keys, (old, current); both are accepted.
pub const KEY_ALIASES: &[(&str, &str)] = &[
    ("red_eps_start", "epsilon_start"),
    ("red_eps_end", "epsilon_end"),
    ("blue_eps_start", "blue_epsilon_start"),
    ("blue_eps_end", "blue_epsilon_end"),
    ("eps_decay_frac", "epsilon_decay_fraction"),
    ("replay_size", "buffer_size"),
    ("warmup", "learning_starts"),
    ("q_scale", "value_scale"),
];

/// Keys added after results were first stored, whose default is the
/// earlier behaviour: left out of the run id's hash while at the default.
pub const ADDED_KEYS: &[&str] = &["target_cache", "lp_form"];

/// Hyper-parameters of M2DQN (table `[m2dqn]`; the network is `[m2dqn.net]`,
/// whose missing keys keep these defaults). Why each default was chosen,
/// with the runs that chose it: paper.md, appendix A.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct M2dqnConfig {
    /// Training episodes (default 2500).
    pub episodes: usize,
    /// The Q-network (default hidden [64, 64], relu, lr 0.001 decaying to
    /// `lr_end`): the faster early fit lowers the overestimation built up
    /// while the bootstrapped values rise.
    pub net: NetConfig,
    /// How the network's outputs make the |A|·N Q-values of a state
    /// (default `additive`; `dense` is Algorithm 1's head). See [`QHeadKind`].
    pub head: QHeadKind,
    /// Bootstrap with the double estimator (default false): the online
    /// network's LP strategies (x, y) valued on the target network,
    /// y_k = r_k + γ·xᵀ Q_θ'(s'_k) y, instead of SPEC §3.2's val[Q_θ'(s'_k)].
    pub double: bool,
    /// Adam's learning rate at the last episode (default 1e-5); it decays
    /// geometrically from `net.lr`, lr_e = lr·(lr_end/lr)^(e/episodes), since
    /// the LP's max over jittering entries turns a large late rate into an
    /// upward bias of val Q. Equal to `net.lr` for a constant rate.
    pub lr_end: f64,
    /// Samples per update (default 32, paper §4.1); each costs one LP.
    pub batch_size: usize,
    /// Replay capacity in transitions (default 20 000).
    pub buffer_size: usize,
    /// Transitions stored before the first update (default 500).
    pub learning_starts: usize,
    /// One update every this many environment steps (default 4, as in DQN).
    pub train_every: usize,
    /// Updates between hard copies θ' ← θ (default 100).
    pub target_period: usize,
    /// Output unit of the network, in reward units (default 50, the order
    /// of V*_0; module doc).
    pub value_scale: f64,
    /// Factor on the output layer's initial weights, biases start at 0
    /// (default 0: Q ≡ 0 at the start, since random outputs bias the LP's
    /// max upwards and bootstrapping compounds it).
    pub out_init_scale: f64,
    /// Red's exploration rate at the first episode (default 0.5).
    pub epsilon_start: f64,
    /// Red's final exploration rate (default 0.1).
    pub epsilon_end: f64,
    /// Blue's exploration rate at the first episode (default 0.5).
    pub blue_epsilon_start: f64,
    /// Blue's final exploration rate (default 0.1).
    pub blue_epsilon_end: f64,
    /// Fraction of the episodes over which both ε move linearly to their
    /// end values (default 0.3).
    pub epsilon_decay_fraction: f64,
    /// Reuse val[Q_θ'(s')] per next state s' between two target copies
    /// (default false: the paper's cost model, one fresh LP per sample).
    /// The targets are the same bit for bit (tests/learn_m2dqn.rs); only the
    /// number of LPs drops, to at most T·N per target period. Needs
    /// `double = false` (the double estimator reads the changing online
    /// network).
    pub target_cache: bool,
    /// How L(Q(s)) is solved (default `joint`: the paper's LP over the N^M
    /// joint rows): `factored` solves the additive head's separable game on
    /// per-jammer marginals (module doc), the same values at any swarm
    /// size; needs `head = "additive"`.
    pub lp_form: LpForm,
}

impl Default for M2dqnConfig {
    fn default() -> Self {
        M2dqnConfig {
            episodes: 2500,
            net: NetConfig {
                lr: 1e-3,
                ..NetConfig::default()
            },
            head: QHeadKind::Additive,
            double: false,
            lr_end: 1e-5,
            batch_size: 32,
            buffer_size: 20_000,
            learning_starts: 500,
            train_every: 4,
            target_period: 100,
            value_scale: 50.0,
            out_init_scale: 0.0,
            epsilon_start: 0.5,
            epsilon_end: 0.1,
            blue_epsilon_start: 0.5,
            blue_epsilon_end: 0.1,
            epsilon_decay_fraction: 0.3,
            target_cache: false,
            lp_form: LpForm::Joint,
        }
    }
}

impl LearnerConfig for M2dqnConfig {
    fn validate(&self, origin: &str) -> Result<()> {
        let at = |key: &str| format!("{origin}: key `{key}`");
        for (key, v) in [
            ("episodes", self.episodes),
            ("batch_size", self.batch_size),
            ("buffer_size", self.buffer_size),
            ("train_every", self.train_every),
            ("target_period", self.target_period),
        ] {
            if v == 0 {
                return Err(Error::input(at(key), "must be at least 1"));
            }
        }
        if self.learning_starts > self.buffer_size {
            return Err(Error::input(
                at("learning_starts"),
                format!(
                    "{} exceeds `buffer_size` = {}: the buffer could never hold that many",
                    self.learning_starts, self.buffer_size
                ),
            ));
        }
        if !(self.lr_end.is_finite() && self.lr_end > 0.0) {
            return Err(Error::input(at("lr_end"), "must be a finite number > 0"));
        }
        // The network works in f32: beyond these ranges its outputs or
        // gradients overflow and training stops on NaN.
        if !(self.value_scale.is_finite() && (1e-6..=1e6).contains(&self.value_scale)) {
            return Err(Error::input(
                at("value_scale"),
                "must be a number in [1e-6, 1e6] (the order of V*_0 is what it is for)",
            ));
        }
        if !(self.out_init_scale.is_finite() && (0.0..=1e3).contains(&self.out_init_scale)) {
            return Err(Error::input(
                at("out_init_scale"),
                "must be a number in [0, 1e3]",
            ));
        }
        super::check_epsilon_keys(
            origin,
            (self.epsilon_start, self.epsilon_end),
            (self.blue_epsilon_start, self.blue_epsilon_end),
            self.epsilon_decay_fraction,
        )?;
        if self.target_cache && self.double {
            return Err(Error::input(
                at("target_cache"),
                "needs `double = false`: the double estimator's targets change with every update",
            ));
        }
        if self.lp_form == LpForm::Partition {
            return Err(Error::input(
                at("lp_form"),
                "M2DQN solves its L in the `joint` or `factored` form; `partition` is a form of \
                 the referee (top-level `lp_form`)",
            ));
        }
        if self.lp_form == LpForm::Factored && self.head == QHeadKind::Dense {
            return Err(Error::input(
                at("lp_form"),
                "`factored` needs `head = \"additive\"`: a dense head's game is not separable",
            ));
        }
        self.net.validate(&format!("{origin} [m2dqn.net]"))
    }

    fn joint_form(&self) -> Option<&'static str> {
        match (self.head, self.lp_form) {
            (QHeadKind::Additive, LpForm::Factored) => None,
            (QHeadKind::Dense, _) => Some("M2DQN with the dense head (|A|·N outputs)"),
            (QHeadKind::Additive, LpForm::Joint | LpForm::Partition) => Some(
                "M2DQN with the joint LP (`m2dqn.lp_form = \"factored\"` solves on per-jammer \
                 marginals instead)",
            ),
        }
    }

    fn additive_only(&self) -> Option<&'static str> {
        match self.head {
            QHeadKind::Additive => Some(
                "M2DQN's additive Q head (`m2dqn.head = \"additive\"`); the dense head \
                 (`m2dqn.head = \"dense\"`, |A|·N outputs) represents any physics",
            ),
            QHeadKind::Dense => None,
        }
    }

    fn episodes(&self, _game: &Game) -> usize {
        self.episodes
    }

    fn train(&self, ctx: &mut TrainContext) -> Result<Box<dyn Learner>> {
        train(self, ctx)
    }

    /// The online network and its target copy (the dense head's output
    /// layer is counted by `table_bytes`), and the replay buffer.
    fn net_bytes(&self, game: &Game) -> Vec<(&'static str, f64)> {
        let (d, m, n) = (game.obs_dim(), game.red_count(), game.blue_count());
        let outputs = match self.head {
            QHeadKind::Dense => 0,
            QHeadKind::Additive => n * (1 + m * n),
        };
        let weights = self.net.training_bytes(d, outputs, 0);
        let batch = self.net.training_bytes(d, outputs, self.batch_size) - weights;
        let target = weights / 4.0;
        let transition = (2 * d + m + 4) as f64 * 8.0;
        // The buffer grows to its capacity or to every transition trained on.
        let held = (self.buffer_size as f64).min(self.episodes(game) as f64 * game.steps() as f64);
        vec![
            ("m2dqn.net.hidden", weights + target),
            ("m2dqn.batch_size", batch),
            ("m2dqn.buffer_size", held * transition),
        ]
    }

    /// The dense head's output layer (|A|·N units on the last hidden layer):
    /// weights, target copy, gradient and Adam's two moments, f32.
    fn table_bytes(&self, game: &Game) -> f64 {
        match self.head {
            QHeadKind::Dense => {
                let last = self.net.hidden.last().copied().unwrap_or(1) as f64 + 1.0;
                last * game.num_actions() as f64 * game.blue_count() as f64 * 4.0 * 5.0
            }
            QHeadKind::Additive => 0.0,
        }
    }

    /// An acting LP every step; every `train_every` steps a mini-batch of
    /// targets, one LP each, plus the network step. An LP of an |A|×N game
    /// costs about linearly in |A|; a dense Q-network step too, an additive
    /// one linearly in its N·(1 + M·N) outputs (benches/lp, benches/nn).
    fn step_cost_us(&self, game: &Game, lp: Backend) -> f64 {
        let (m, n) = (game.red_count(), game.blue_count());
        let lp_us = match self.lp_form {
            LpForm::Joint | LpForm::Partition => lp_cost_us(lp, game.num_actions()),
            // A few rounds of a restricted game of ~N rows plus the M·N²
            // oracle scans (benches/lp, exact-factored per state).
            LpForm::Factored => 4.0 + 0.003 * (m * n * n) as f64,
        };
        let scale = game.num_actions() as f64 / 27.0;
        let q_net_us = match self.head {
            QHeadKind::Dense => 58.0 * scale.powf(1.05),
            QHeadKind::Additive => 40.0 + 0.26 * (n * (1 + m * n)) as f64,
        };
        let every = self.train_every.max(1) as f64;
        // With the target cache an update solves at most the T·N states'
        // targets once per target period.
        let states = (game.steps() * game.blue_count()) as f64;
        let target_lps = if self.target_cache {
            (states / self.target_period as f64 + 1.0).min(self.batch_size as f64)
        } else {
            self.batch_size as f64
        };
        lp_us + (target_lps * lp_us + q_net_us) / every
    }

    fn to_toml(&self) -> toml::Value {
        section_toml(self)
    }
}

impl M2dqnConfig {
    /// Adam's learning rate for `episode` (from 0): geometric decay from
    /// `net.lr` towards `lr_end`.
    fn learning_rate(&self, episode: usize) -> f64 {
        let f = episode as f64 / self.episodes as f64;
        self.net.lr * (self.lr_end / self.net.lr).powf(f)
    }

    /// (ε_R, ε_B) during `episode` (from 0).
    fn epsilons(&self, episode: usize) -> (f64, f64) {
        epsilon_pair(
            (self.epsilon_start, self.epsilon_end),
            (self.blue_epsilon_start, self.blue_epsilon_end),
            self.epsilon_decay_fraction,
            episode,
            self.episodes,
        )
    }
}

/// One stored transition; observations are recomputed from the states.
#[derive(Debug, Clone, Copy)]
struct Transition {
    s: State,
    a: usize,
    b: usize,
    r: f64,
    next: State,
}

/// The trained (or training) minimax DQN: the online network and what it
/// needs to answer L(Q(s)).
pub struct M2dqn {
    game: Game,
    backend: Backend,
    head: QHead,
    value_scale: f64,
    online: Mlp<f32>,
    /// Batch-1 forward buffers for decisions.
    ws1: Workspace<f32>,
    /// The 1 × obs_dim input row.
    obs1: Array2<f32>,
    /// L's buffers (the online network's) for judging and deciding.
    lp: LpWork,
    /// L(Q_θ(s)) per state t·N + h, valid while θ is unchanged (evaluation).
    cache: Vec<Option<GameSolution>>,
    /// The same for acting in training (warm-started in the factored form).
    act_lp: LpWork,
    act_cache: Vec<Option<GameSolution>>,
}

impl M2dqn {
    fn new(game: &Game, backend: Backend, cfg: &M2dqnConfig, rng: &mut Rng64) -> Result<Self> {
        let head = QHead::new(cfg.head, game)?;
        let mut online = Mlp::from_config(game.obs_dim(), head.n_outputs(), &cfg.net, rng)?;
        if let Some(w) = online.params_mut().w.last_mut() {
            w.mapv_inplace(|v| v * cfg.out_init_scale as f32);
        }
        Ok(M2dqn {
            ws1: online.workspace(1),
            obs1: Array2::zeros((1, game.obs_dim())),
            lp: LpWork::new(cfg.lp_form, &head, game, false),
            cache: vec![None; game.steps() * game.blue_count()],
            act_lp: LpWork::new(cfg.lp_form, &head, game, true),
            act_cache: vec![None; game.steps() * game.blue_count()],
            game: game.clone(),
            backend,
            head,
            value_scale: cfg.value_scale,
            online,
        })
    }

    /// The network changed: forget every cached solution.
    fn invalidate(&mut self) {
        self.cache.iter_mut().for_each(|c| *c = None);
        self.act_cache.iter_mut().for_each(|c| *c = None);
    }

    /// L(Q_θ(s)): one forward pass and one LP, no cache (`acting`: the
    /// training path's buffers, else the judging path's).
    fn solve_with(&mut self, s: State, acting: bool) -> Result<GameSolution> {
        self.check_state(s)?;
        let obs = self
            .obs1
            .as_slice_mut()
            .ok_or_else(|| model_err("observation buffer is not contiguous"))?;
        self.game.observe_into(s, obs);
        let out = self.online.forward(self.obs1.view(), &mut self.ws1)?;
        let slot = s.t * self.game.blue_count() + s.head;
        if acting {
            return self
                .act_lp
                .solve(&self.head, out.row(0), self.value_scale, self.backend, slot);
        }
        // Judging starts from the acting path's rows without moving them.
        let rows = match &self.act_lp {
            LpWork::Factored(FactoredLp { warm: Some(w), .. }) => Some(&w[slot][..]),
            _ => None,
        };
        self.lp.solve_from(
            &self.head,
            out.row(0),
            self.value_scale,
            self.backend,
            slot,
            rows,
        )
    }

    /// L(Q_θ(s)) for judging and deciding, no cache.
    fn solve_fresh(&mut self, s: State) -> Result<GameSolution> {
        self.solve_with(s, false)
    }

    /// L(Q_θ(s)) for acting in training, cached until the next update.
    fn solve_acting(&mut self, s: State) -> Result<&GameSolution> {
        self.check_state(s)?;
        let i = s.t * self.game.blue_count() + s.head;
        if self.act_cache[i].is_none() {
            self.act_cache[i] = Some(self.solve_with(s, true)?);
        }
        self.act_cache[i]
            .as_ref()
            .ok_or_else(|| model_err("cache slot empty after a solve"))
    }

    /// L(Q_θ(s)), cached until the next update.
    fn solve_cached(&mut self, s: State) -> Result<&GameSolution> {
        self.check_state(s)?;
        let i = s.t * self.game.blue_count() + s.head;
        if self.cache[i].is_none() {
            self.cache[i] = Some(self.solve_fresh(s)?);
        }
        self.cache[i]
            .as_ref()
            .ok_or_else(|| model_err("cache slot empty after a solve"))
    }

    fn check_state(&self, s: State) -> Result<()> {
        if s.t >= self.game.steps() || s.head >= self.game.blue_count() {
            return Err(model_err(format!(
                "state (t = {}, h = {}) is not a decision state of a game with T = {}, N = {}",
                s.t,
                s.head,
                self.game.steps(),
                self.game.blue_count()
            )));
        }
        Ok(())
    }
}

fn model_err(message: impl Into<String>) -> Error {
    Error::Internal {
        what: "m2dqn".into(),
        message: message.into(),
    }
}

impl Learner for M2dqn {
    fn views(&self) -> usize {
        1
    }
    fn view_thread(&self, _k: usize) -> Option<usize> {
        None
    }
    fn view(&mut self, _k: usize, s: State) -> Result<ViewAt> {
        let sol = self.solve_cached(s)?.clone();
        Ok(ViewAt {
            red: self.lp.red(&sol.x),
            blue: sol.y.clone(),
            value: sol.value,
        })
    }
    fn decision(&mut self, s: State) -> Result<Decision> {
        let sol = self.solve_cached(s)?.clone();
        Ok(Decision {
            red: self.lp.red(&sol.x),
            value: sol.value,
            view: 0,
        })
    }
    fn decide(&mut self, s: State, rng: &mut Rng64, targets: &mut [usize]) -> Result<()> {
        let sol = self.solve_fresh(s)?;
        self.lp.sample_red(&self.game, &sol.x, rng, targets);
        Ok(())
    }
    fn blue_decision(&mut self, s: State) -> Result<Option<Vec<f64>>> {
        Ok(Some(self.solve_cached(s)?.y.clone()))
    }
}

/// Everything training needs besides the learner itself.
struct Trainer {
    target: Mlp<f32>,
    adam: Adam<f32>,
    ws_online: Workspace<f32>,
    ws_target: Workspace<f32>,
    ws_next: Workspace<f32>,
    /// L's buffers for the next states' games (target network; the online
    /// one with `double`), and for valuing x, y on the target network.
    lp_next: LpWork,
    lp_eval: LpWork,
    grads: Params<f32>,
    d_out: Array2<f32>,
    x: Array2<f32>,
    x_next: Array2<f32>,
    idx: Vec<usize>,
    a: Vec<usize>,
    /// Factored L: the batch's per-jammer targets (M per sample), every
    /// replayed transition's (M per slot), and the acting step's.
    a_targets: Vec<usize>,
    replay_targets: SlotTargets,
    act_targets: Vec<usize>,
    b: Vec<usize>,
    sel: Vec<usize>,
    y: Vec<f32>,
    replay: Replay<Transition>,
    updates: u64,
    loss_sum: f64,
    loss_count: u64,
    /// `target_cache`: val[Q_θ'(s')] per state t·N + h since the last copy.
    target_values: Vec<Option<f64>>,
}

impl Trainer {
    fn new(learner: &M2dqn, cfg: &M2dqnConfig) -> Self {
        let (bsz, d) = (cfg.batch_size, learner.game.obs_dim());
        Trainer {
            target: learner.online.clone(),
            adam: Adam::from_config(&learner.online, &cfg.net),
            ws_online: learner.online.workspace(bsz),
            ws_target: learner.online.workspace(bsz),
            ws_next: learner.online.workspace(bsz),
            lp_next: LpWork::new(cfg.lp_form, &learner.head, &learner.game, true),
            lp_eval: LpWork::new(cfg.lp_form, &learner.head, &learner.game, false),
            grads: learner.online.zero_grads(),
            d_out: Array2::zeros((bsz, learner.head.n_outputs())),
            x: Array2::zeros((bsz, d)),
            x_next: Array2::zeros((bsz, d)),
            idx: Vec::with_capacity(bsz),
            a: vec![0; bsz],
            a_targets: vec![0; bsz * learner.game.red_count()],
            replay_targets: SlotTargets::new(learner.game.red_count()),
            act_targets: vec![0; learner.game.red_count()],
            b: vec![0; bsz],
            sel: vec![0; bsz],
            y: vec![0.0; bsz],
            replay: Replay::new(cfg.buffer_size),
            updates: 0,
            loss_sum: 0.0,
            loss_count: 0,
            target_values: vec![None; learner.game.steps() * learner.game.blue_count()],
        }
    }

    /// One minimax-DQN update on a uniform batch (module doc).
    fn update(&mut self, learner: &mut M2dqn, cfg: &M2dqnConfig, rng: &mut Rng64) -> Result<()> {
        let game = &learner.game;
        let gamma = game.gamma();
        let inv_scale = 1.0 / learner.value_scale;
        self.replay
            .sample_indices(cfg.batch_size, rng, &mut self.idx);
        let m = game.red_count();
        for (k, &i) in self.idx.iter().enumerate() {
            let tr = self.replay.get(i);
            game.observe_into(tr.s, batch_row(&mut self.x, k)?);
            game.observe_into(tr.next, batch_row(&mut self.x_next, k)?);
            self.a[k] = tr.a;
            self.b[k] = tr.b;
            if learner.lp.is_factored() {
                self.replay_targets
                    .read_into(i, &mut self.a_targets[k * m..(k + 1) * m]);
            }
        }
        let q_next = self
            .target
            .forward(self.x_next.view(), &mut self.ws_target)?;
        let q_next_online = if cfg.double {
            Some(
                learner
                    .online
                    .forward(self.x_next.view(), &mut self.ws_next)?,
            )
        } else {
            None
        };
        for (k, &i) in self.idx.iter().enumerate() {
            let tr = self.replay.get(i);
            let slot = tr.next.t * game.blue_count() + tr.next.head;
            let (head, scale, backend) = (&learner.head, learner.value_scale, learner.backend);
            let boot = if tr.next.t >= game.steps() {
                0.0
            } else if let Some(qo) = &q_next_online {
                let sol = self.lp_next.solve(head, qo.row(k), scale, backend, slot)?;
                self.lp_eval.value_of(head, q_next.row(k), scale, &sol)?
            } else {
                match self.target_values[slot].filter(|_| cfg.target_cache) {
                    Some(v) => v,
                    None => {
                        let v = self
                            .lp_next
                            .value(head, q_next.row(k), scale, backend, slot)?;
                        if cfg.target_cache {
                            self.target_values[slot] = Some(v);
                        }
                        v
                    }
                }
            };
            self.y[k] = ((tr.r + gamma * boot) * inv_scale) as f32;
        }
        let q = learner.online.forward(self.x.view(), &mut self.ws_online)?;
        let l = match (&learner.head, learner.lp.is_factored()) {
            (QHead::Additive(h), true) => loss::squared_error_additive_targets(
                h,
                q,
                &self.a_targets,
                &self.b,
                &self.y,
                &mut self.d_out,
            )?,
            (head, _) => head.loss(q, &self.a, &self.b, &self.y, &mut self.sel, &mut self.d_out)?,
        };
        learner
            .online
            .backward(&mut self.ws_online, self.d_out.view(), &mut self.grads)?;
        self.adam.step(&mut learner.online, &mut self.grads)?;
        learner.invalidate();
        self.updates += 1;
        if self.updates.is_multiple_of(cfg.target_period as u64) {
            self.target.copy_from(&learner.online)?;
            self.target_values.iter_mut().for_each(|v| *v = None);
        }
        // Reported in reward² units.
        self.loss_sum += f64::from(l) * learner.value_scale * learner.value_scale;
        self.loss_count += 1;
        Ok(())
    }
}

/// Row k of a batch input matrix as a slice.
fn batch_row(m: &mut Array2<f32>, k: usize) -> Result<&mut [f32]> {
    m.row_mut(k)
        .into_slice()
        .ok_or_else(|| model_err("batch row is not contiguous"))
}

/// Trains M2DQN for `cfg.episodes` episodes (module doc), checkpointing at
/// every count of `ctx.checkpoint_episodes`.
pub fn train(cfg: &M2dqnConfig, ctx: &mut TrainContext) -> Result<Box<dyn Learner>> {
    let game = ctx.game;
    let backend = ctx.backend;
    let mut init_rng = rng_stream(ctx.seed, "m2dqn/init");
    let mut act_rng = rng_stream(ctx.seed, "m2dqn/act");
    let mut start_rng = rng_stream(ctx.seed, "m2dqn/start");
    let mut batch_rng = rng_stream(ctx.seed, "m2dqn/replay");
    let mut learner = M2dqn::new(game, backend, cfg, &mut init_rng)?;
    let mut trainer = Trainer::new(&learner, cfg);
    let checkpoints: BTreeSet<usize> = ctx.checkpoint_episodes(cfg.episodes).into_iter().collect();
    ctx.observer.set_total(cfg.episodes);
    let (n_red, n_blue) = (game.num_actions(), game.blue_count());
    let factored = learner.lp.is_factored();
    let mut steps_total: u64 = 0;
    for episode in 0..cfg.episodes {
        let (eps_red, eps_blue) = cfg.epsilons(episode);
        trainer.adam.hyper.lr = cfg.learning_rate(episode);
        let start = ctx.start_state(&mut start_rng);
        let steps = ctx.time(|| -> Result<u64> {
            let mut s = start;
            let mut steps = 0;
            while s.t < game.steps() {
                let explore_red = act_rng.random::<f64>() < eps_red;
                let explore_blue = act_rng.random::<f64>() < eps_blue;
                let st = if factored {
                    // Per jammer (module doc): uniform targets when
                    // exploring, else each jammer's marginal.
                    let targets = &mut trainer.act_targets;
                    let b = if explore_red && explore_blue {
                        for t in targets.iter_mut() {
                            *t = act_rng.random_range(0..n_blue);
                        }
                        act_rng.random_range(0..n_blue)
                    } else {
                        let sol = learner.solve_acting(s)?;
                        for (t, x) in targets.iter_mut().zip(sol.x.chunks(n_blue)) {
                            *t = if explore_red {
                                act_rng.random_range(0..n_blue)
                            } else {
                                sample_index(x, &mut act_rng)
                            };
                        }
                        if explore_blue {
                            act_rng.random_range(0..n_blue)
                        } else {
                            sample_index(&sol.y, &mut act_rng)
                        }
                    };
                    let st = game.step_targets(s, targets, b);
                    let slot = trainer.replay.push(Transition {
                        s,
                        a: 0,
                        b,
                        r: st.reward,
                        next: st.next,
                    });
                    trainer.replay_targets.set(slot, targets);
                    st
                } else {
                    let (a, b) = if explore_red && explore_blue {
                        (
                            act_rng.random_range(0..n_red),
                            act_rng.random_range(0..n_blue),
                        )
                    } else {
                        let sol = learner.solve_acting(s)?;
                        let a = if explore_red {
                            act_rng.random_range(0..n_red)
                        } else {
                            sample_index(&sol.x, &mut act_rng)
                        };
                        let b = if explore_blue {
                            act_rng.random_range(0..n_blue)
                        } else {
                            sample_index(&sol.y, &mut act_rng)
                        };
                        (a, b)
                    };
                    let st = game.step(s, a, b);
                    trainer.replay.push(Transition {
                        s,
                        a,
                        b,
                        r: st.reward,
                        next: st.next,
                    });
                    st
                };
                steps += 1;
                steps_total += 1;
                if trainer.replay.len() >= cfg.learning_starts.max(1)
                    && steps_total.is_multiple_of(cfg.train_every as u64)
                {
                    trainer.update(&mut learner, cfg, &mut batch_rng)?;
                }
                s = st.next;
            }
            Ok(steps)
        })?;
        ctx.add_env_steps(steps);
        ctx.observer.advance(1);
        let done = episode + 1;
        if checkpoints.contains(&done) {
            if trainer.loss_count > 0 {
                let mean = trainer.loss_sum / trainer.loss_count as f64;
                ctx.observer.record(done, None, metric::Q_LOSS, mean);
            }
            trainer.loss_sum = 0.0;
            trainer.loss_count = 0;
            ctx.observer.record(done, None, metric::EPSILON, eps_red);
            ctx.checkpoint(done, &mut learner)?;
        }
    }
    Ok(Box::new(learner))
}
