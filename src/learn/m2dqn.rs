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
//! with ε_R, ε_B decaying linearly (`red_eps_*`, `blue_eps_*`, `eps_decay_frac`).
//!
//! Every `train_every` environment steps, once the replay buffer D holds
//! `warmup` transitions, one update on a uniform batch of B = 32 (s, a, b, r, s'):
//!
//!   y_k = r_k + γ · val[Q_θ'(s'_k)]      (one LP per sample; val = 0 if s'_k is terminal)
//!   ℒ(θ) = (1/B) Σ_k ½ (Q_θ(s_k, a_k, b_k) − y_k)²
//!          (`squared_error_additive`, `squared_error_selected` for the dense head)
//!   θ ← Adam(θ, ∇_θ ℒ),   θ' ← θ every `target_period` updates (hard copy).
//!
//! The network works in units of `q_scale` reward: it outputs Q/q_scale and
//! is fitted to y/q_scale. L is invariant to a positive scaling (same x, y;
//! value scaled), so this only changes the optimisation's conditioning: the
//! values (~50–80) become O(1), which Adam (whose steps are ~lr per weight
//! whatever the gradient's size) reaches in hundreds instead of tens of
//! thousands of updates.
//!
//! **Overestimation.** val is a max over |A| rows of fitted entries, so
//! fitting noise of size σ biases val Q(s') upwards by O(σ) per step, and
//! bootstrapping sums that bias over the 50-step horizon: val Q(s_0) first
//! overshoots V*_0 while the values build up, then falls back as the fit
//! tightens. The knobs that shrink σ — the additive head (each sample trains
//! the M + 1 units its entry sums, so every unit sees ~|A|/N times more data
//! than a dense unit), the decaying learning rate (`lr_end`), the Q ≡ 0
//! start (`out_init_scale`) and sampling mostly from the LP strategies
//! (`*_eps_*`) — are why the defaults differ from a textbook DQN. With the
//! dense head every unit (a, b) learns only from samples of (a, b), and the
//! bias grows with |A|: at the default budget val Q(s_0) ends +56–58 % above
//! V*_0 on 4v4 (1024 entries per state). `double = true` values the online
//! network's strategies on the target network (the double estimator), which
//! halves the dense head's bias, at the price of a second forward pass per
//! update (results/m2dqn-variants).
//!
//! Decision at s: L(Q_θ(s)), one forward pass and one LP per call.
//!
//! [`QLayout`]: crate::nn::QLayout
//! [`AdditiveQ`]: crate::nn::AdditiveQ

use std::collections::BTreeSet;

use ndarray::Array2;
use rand::Rng;
use serde::{Deserialize, Serialize};

use super::replay::Replay;
use super::{
    Algorithm, Decision, Learner, Rng64, TrainContext, ViewAt, argmax, metric, rng_stream,
    sample_index,
};
use crate::error::{Error, Result};
use crate::game::{Game, State};
use crate::lp::{Backend, GameSolution};
use crate::nn::{Adam, AdditiveQ, Mlp, NetConfig, Params, QLayout, Workspace, loss};

/// Hyper-parameters of M2DQN (table `[m2dqn]`; the network is `[m2dqn.net]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct M2dqnConfig {
    /// Training episodes. Default 2500: with exploring starts an episode is
    /// ~T/2 = 25 steps, so ~64 000 steps and ~16 000 updates at
    /// `train_every` = 4 (~160 target copies for a 50-step horizon). val
    /// Q(s_0) rises to V*_0 in ~750 episodes, overshoots by up to ~20 % and
    /// settles over the rest (4v4, ds, seed 2: 90.6 at episode 1000, 77.1 at
    /// 2500 against V*_0 = 75.86; still falling slowly). At this budget 3v3
    /// and 4v4 end within 2 % of V*_0 (results/table4); 5v5 has no quality
    /// target and its budget is set by its LP cost.
    pub episodes: usize,
    /// The Q-network: hidden [64, 64], ReLU, Adam; lr 0.001 (twice the
    /// paper's 0.0005, decayed to `lr_end`): the faster early fit lowers the
    /// overestimation built up while the bootstrapped values rise (3v3, 1500
    /// episodes, ε from 1.0: val Q(s_0) +19% at 0.0005, +8% at 0.001).
    pub net: NetConfig,
    /// How the network's outputs make the |A|·N Q-values of a state.
    /// Default `additive`; `dense` is the literal one-output-per-(a, b) head.
    /// See [`QHeadKind`].
    pub head: QHeadKind,
    /// Bootstrap with the double estimator: the strategies (x, y) =
    /// L(Q_θ(s')) of the online network, valued on the target network,
    /// y_k = r_k + γ·x^T Q_θ'(s'_k) y, instead of val[Q_θ'(s'_k)] (still one LP
    /// per sample, plus the online network's forward pass on s'). The value
    /// noise the LP selects is then not the noise it reports, which removes
    /// much of the overestimation of the module doc. Measured
    /// (results/m2dqn-variants, ds, seeds 1/2, % of V*_0): with the dense
    /// head, 4v4 +26 % / +38 % instead of +56 % / +58 %; with the additive
    /// head, 3v3 −0.8 % / +0.5 % (exploitability 5–8 % instead of 11 %) and
    /// 4v4 +1.6 % / +0.6 % instead of +0.9 % / +1.7 %. Default false: SPEC
    /// §3.2's target val[Q_θ'(s')], which the additive head already brings
    /// within 2 % at 3v3 and 4v4.
    pub double: bool,
    /// Adam's learning rate at the last episode; it decays geometrically from
    /// `net.lr` at the first, lr_e = lr·(lr_end/lr)^(e/episodes). Default
    /// 0.00001 (a fiftieth of the paper's 0.0005). Why: near convergence Adam
    /// moves every weight by ~lr per update whatever the gradient, so the
    /// fitted Q entries jitter by an amount ∝ lr; the LP's max over |A| noisy
    /// rows turns that jitter into an upward bias of val Q, and bootstrapping
    /// sums the bias over the horizon. Measured (ds, seeds 1/2, val Q(s_0)
    /// − V*_0 in % of V*_0): lr_end 0.00005 gave 3v3 −0.7 / +0.8 and 4v4
    /// +1.9 / +5.9; 0.00001 gives 3v3 −1.8 / +0.1 and 4v4 +0.9 / +1.6. The
    /// paper's constant 0.0005 ends 3v3 at +1.9 / +10.8
    /// (results/paper-lr-m2dqn; the dense head settled ~35 % high). Set equal
    /// to `net.lr` for a constant rate.
    pub lr_end: f64,
    /// Samples per update. Default 32 (paper §4.1); each costs one LP.
    pub batch_size: usize,
    /// Replay capacity in transitions. Default 20 000: the game has only T·N
    /// (≤ 250) states, so a buffer of roughly the last 800 episodes covers
    /// every state many times while old ε-heavy data ages out.
    pub replay_size: usize,
    /// Transitions stored before the first update. Default 500: ~20
    /// exploring-start episodes, so the first batches already span every t.
    pub warmup: usize,
    /// One update every this many environment steps. Default 4 (as in DQN):
    /// an update costs `batch_size` LPs, an environment step one; updating
    /// every step would spend 4× the LP time for little gain on a
    /// deterministic game whose states are revisited constantly.
    pub train_every: usize,
    /// Updates between hard copies θ' ← θ. Default 100: each copy moves the
    /// bootstrapped value one step further back, so the value needs ≥ 50
    /// copies to see the whole horizon; 30 was unstable on 3v3 (val Q(s_0)
    /// swung between 76 and 229) and 150 propagated too slowly for 2500
    /// episodes.
    pub target_period: usize,
    /// Output unit of the network, in reward units (see the module doc).
    /// Default 50, the order of V*_0 (52, 76, 60 on 3v3/4v4/5v5).
    pub q_scale: f64,
    /// Factor on the output layer's initial weights (its biases start at 0).
    /// Default 0.0: the network starts at Q ≡ 0. A randomly initialised
    /// output layer gives each of the |A|·N entries O(1) noise, i.e. O(q_scale)
    /// reward; max over |A| rows of noise is strongly positive, and bootstrapping
    /// compounds that bias over the 50-step horizon (measured on 3v3 with the
    /// default 1.0 of Xavier: val Q(s_0) rose to ~3× V*_0 before decaying).
    pub out_init_scale: f64,
    /// Red's exploration rate at the first episode. Default 0.5: half
    /// uniform play still spreads the replay over the joint actions, and the
    /// other half samples the LP strategy, whose overestimated entries then
    /// get corrected (3v3: ε from 1.0 overshot val Q(s_0) to 2.1× V*_0 and
    /// unwound more slowly than from 0.5, which peaked at 1.4×).
    pub red_eps_start: f64,
    /// Red's final exploration rate. Default 0.1: keeps revisiting actions
    /// outside the support of x, whose Q entries the LP still reads.
    pub red_eps_end: f64,
    /// Blue's exploration rate at the first episode. Default 0.5 (as Red).
    pub blue_eps_start: f64,
    /// Blue's final exploration rate. Default 0.1.
    pub blue_eps_end: f64,
    /// Fraction of `episodes` over which both ε decay linearly from start to
    /// end (then stay at end). Default 0.3: most of the run then samples
    /// the strategies whose entries the LP reads.
    pub eps_decay_frac: f64,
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
            replay_size: 20_000,
            warmup: 500,
            train_every: 4,
            target_period: 100,
            q_scale: 50.0,
            out_init_scale: 0.0,
            red_eps_start: 0.5,
            red_eps_end: 0.1,
            blue_eps_start: 0.5,
            blue_eps_end: 0.1,
            eps_decay_frac: 0.3,
        }
    }
}

impl M2dqnConfig {
    /// Rejects impossible values, naming the key.
    pub fn validate(&self, origin: &str) -> Result<()> {
        let at = |key: &str| format!("{origin}: key `{key}`");
        for (key, v) in [
            ("episodes", self.episodes),
            ("batch_size", self.batch_size),
            ("replay_size", self.replay_size),
            ("train_every", self.train_every),
            ("target_period", self.target_period),
        ] {
            if v == 0 {
                return Err(Error::input(at(key), "must be at least 1"));
            }
        }
        if self.warmup > self.replay_size {
            return Err(Error::input(
                at("warmup"),
                format!(
                    "{} exceeds `replay_size` = {}: the buffer could never hold that many",
                    self.warmup, self.replay_size
                ),
            ));
        }
        if !(self.lr_end.is_finite() && self.lr_end > 0.0) {
            return Err(Error::input(at("lr_end"), "must be a finite number > 0"));
        }
        if !(self.q_scale.is_finite() && self.q_scale > 0.0) {
            return Err(Error::input(at("q_scale"), "must be a finite number > 0"));
        }
        if !(self.out_init_scale.is_finite() && self.out_init_scale >= 0.0) {
            return Err(Error::input(
                at("out_init_scale"),
                "must be a finite number ≥ 0",
            ));
        }
        for (key, v) in [
            ("red_eps_start", self.red_eps_start),
            ("red_eps_end", self.red_eps_end),
            ("blue_eps_start", self.blue_eps_start),
            ("blue_eps_end", self.blue_eps_end),
            ("eps_decay_frac", self.eps_decay_frac),
        ] {
            if !(0.0..=1.0).contains(&v) {
                return Err(Error::input(at(key), "must be a number in [0, 1]"));
            }
        }
        self.net.validate(&format!("{origin} [net]"))
    }

    /// Adam's learning rate for `episode` (from 0): geometric decay from
    /// `net.lr` towards `lr_end`.
    fn learning_rate(&self, episode: usize) -> f64 {
        let f = episode as f64 / self.episodes as f64;
        self.net.lr * (self.lr_end / self.net.lr).powf(f)
    }

    /// Linear decay from `start` to `end` over the first `eps_decay_frac` of
    /// the episodes; `episode` counts from 0.
    fn epsilon(&self, start: f64, end: f64, episode: usize) -> f64 {
        let span = self.eps_decay_frac * self.episodes as f64;
        if span <= 0.0 {
            return end;
        }
        let f = (episode as f64 / span).min(1.0);
        start + (end - start) * f
    }
}

/// The output head of the Q-network (`m2dqn.head`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum QHeadKind {
    /// N·(1 + M·N) outputs read as Q(s, a, b) = u_b(s) + Σ_i w_{i,a_i,b}(s)
    /// ([`AdditiveQ`]): 130 outputs at 5v5 instead of 15 625. Lossless for
    /// this game — its reward is a sum over jammers plus a term in b
    /// (SPEC §1.4) and the continuation γ·V*_{t+1}(b) depends on b alone, so
    /// Q* has exactly this form — and every sample of (a, b) trains the
    /// M + 1 outputs it sums, which a dense head spreads over |A| separate
    /// units. The LP still solves the full |A| × N game.
    Additive,
    /// |A|·N outputs, Q(s, a, b) at index a·N + b ([`QLayout`]), the network
    /// of paper Algorithm 1. Each unit learns only from samples of its own
    /// (a, b), so val Q(s_0) overestimates V*_0 (module doc): measured at the
    /// default budget (ds, seeds 1/2; results/m2dqn-variants) +2.4 % / +0.5 %
    /// on 3v3 but +56 % / +58 % on 4v4, against +0.9 % / +1.7 % for the
    /// additive head; its policy is also twice as exploitable (23–24 % of
    /// V*_0 against 9–11 %).
    Dense,
}

/// The head in use: how one output row becomes the state's matrix game.
#[derive(Debug, Clone, Copy)]
enum QHead {
    Additive(AdditiveQ),
    Dense(QLayout),
}

impl QHead {
    fn new(kind: QHeadKind, game: &Game) -> Result<Self> {
        Ok(match kind {
            QHeadKind::Additive => {
                QHead::Additive(AdditiveQ::new(game.red_count(), game.blue_count())?)
            }
            QHeadKind::Dense => QHead::Dense(QLayout::new(game.num_actions(), game.blue_count())?),
        })
    }
    fn n_outputs(&self) -> usize {
        match self {
            QHead::Additive(h) => h.n_outputs(),
            QHead::Dense(l) => l.n_outputs(),
        }
    }
    fn shape(&self) -> (usize, usize) {
        match self {
            QHead::Additive(h) => (h.red_actions(), h.blue_actions()),
            QHead::Dense(l) => (l.red_actions(), l.blue_actions()),
        }
    }
    /// Writes one output row (units of `q_scale`) into the |A| × N game `g`
    /// in reward units.
    fn fill_game(
        &self,
        row: ndarray::ArrayView1<f32>,
        q_scale: f64,
        g: &mut Array2<f64>,
    ) -> Result<()> {
        match self {
            QHead::Additive(h) => h.matrix_into(row, q_scale, g),
            QHead::Dense(l) => {
                let m = l.matrix(row)?;
                ndarray::Zip::from(g)
                    .and(&m)
                    .for_each(|d, &q| *d = f64::from(q) * q_scale);
                Ok(())
            }
        }
    }
    /// Mean ½(Q(s_k, a_k, b_k) − y_k)², its gradient written to `d_out`.
    fn loss(
        &self,
        q: ndarray::ArrayView2<f32>,
        a: &[usize],
        b: &[usize],
        y: &[f32],
        sel: &mut [usize],
        d_out: &mut Array2<f32>,
    ) -> Result<f32> {
        match self {
            QHead::Additive(h) => loss::squared_error_additive(h, q, a, b, y, d_out),
            QHead::Dense(l) => {
                for (k, j) in sel.iter_mut().enumerate() {
                    *j = l.index(a[k], b[k]);
                }
                loss::squared_error_selected(q, sel, y, None, d_out)
            }
        }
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
    q_scale: f64,
    online: Mlp<f32>,
    /// Batch-1 forward buffers for decisions.
    ws1: Workspace<f32>,
    /// The 1 × obs_dim input row.
    obs1: Array2<f32>,
    /// The |A| × N game in reward units.
    g: Array2<f64>,
    /// L(Q_θ(s)) per state t·N + h, valid while θ is unchanged (evaluation).
    cache: Vec<Option<GameSolution>>,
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
            g: Array2::zeros(head.shape()),
            cache: vec![None; game.steps() * game.blue_count()],
            game: game.clone(),
            backend,
            head,
            q_scale: cfg.q_scale,
            online,
        })
    }

    /// The network changed: forget every cached solution.
    fn invalidate(&mut self) {
        self.cache.iter_mut().for_each(|c| *c = None);
    }

    /// L(Q_θ(s)): one forward pass and one LP, no cache.
    fn solve_fresh(&mut self, s: State) -> Result<GameSolution> {
        self.check_state(s)?;
        let obs = self
            .obs1
            .as_slice_mut()
            .ok_or_else(|| model_err("observation buffer is not contiguous"))?;
        self.game.observe_into(s, obs);
        let out = self.online.forward(self.obs1.view(), &mut self.ws1)?;
        self.head.fill_game(out.row(0), self.q_scale, &mut self.g)?;
        self.backend.solve(self.g.view())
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
    Error::Model {
        what: "m2dqn".into(),
        message: message.into(),
    }
}

impl Learner for M2dqn {
    fn algorithm(&self) -> Algorithm {
        Algorithm::M2dqn
    }
    fn views(&self) -> usize {
        1
    }
    fn view_thread(&self, _k: usize) -> Option<usize> {
        None
    }
    fn view(&mut self, _k: usize, s: State) -> Result<ViewAt> {
        let sol = self.solve_cached(s)?;
        Ok(ViewAt {
            red: sol.x.clone(),
            blue: sol.y.clone(),
            value: sol.value,
        })
    }
    fn decision(&mut self, s: State) -> Result<Decision> {
        let sol = self.solve_cached(s)?;
        Ok(Decision {
            red: sol.x.clone(),
            value: sol.value,
            view: 0,
        })
    }
    fn decide(&mut self, s: State, rng: &mut Rng64) -> Result<usize> {
        let sol = self.solve_fresh(s)?;
        Ok(sample_index(&sol.x, rng))
    }
    fn decide_greedy(&mut self, s: State) -> Result<usize> {
        let sol = self.solve_fresh(s)?;
        Ok(argmax(&sol.x))
    }
}

/// Everything training needs besides the learner itself.
struct Trainer {
    target: Mlp<f32>,
    adam: Adam<f32>,
    ws_online: Workspace<f32>,
    ws_target: Workspace<f32>,
    ws_next: Workspace<f32>,
    g_eval: Array2<f64>,
    grads: Params<f32>,
    d_out: Array2<f32>,
    x: Array2<f32>,
    x_next: Array2<f32>,
    g: Array2<f64>,
    idx: Vec<usize>,
    a: Vec<usize>,
    b: Vec<usize>,
    sel: Vec<usize>,
    y: Vec<f32>,
    replay: Replay<Transition>,
    updates: u64,
    loss_sum: f64,
    loss_count: u64,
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
            g_eval: Array2::zeros(learner.head.shape()),
            grads: learner.online.zero_grads(),
            d_out: Array2::zeros((bsz, learner.head.n_outputs())),
            x: Array2::zeros((bsz, d)),
            x_next: Array2::zeros((bsz, d)),
            g: Array2::zeros(learner.head.shape()),
            idx: Vec::with_capacity(bsz),
            a: vec![0; bsz],
            b: vec![0; bsz],
            sel: vec![0; bsz],
            y: vec![0.0; bsz],
            replay: Replay::new(cfg.replay_size),
            updates: 0,
            loss_sum: 0.0,
            loss_count: 0,
        }
    }

    /// One minimax-DQN update on a uniform batch (module doc).
    fn update(&mut self, learner: &mut M2dqn, cfg: &M2dqnConfig, rng: &mut Rng64) -> Result<()> {
        let game = &learner.game;
        let gamma = game.gamma();
        let inv_scale = 1.0 / learner.q_scale;
        self.replay
            .sample_indices(cfg.batch_size, rng, &mut self.idx);
        for (k, &i) in self.idx.iter().enumerate() {
            let tr = self.replay.get(i);
            game.observe_into(tr.s, batch_row(&mut self.x, k)?);
            game.observe_into(tr.next, batch_row(&mut self.x_next, k)?);
            self.a[k] = tr.a;
            self.b[k] = tr.b;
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
            let boot = if tr.next.t >= game.steps() {
                0.0
            } else if let Some(qo) = &q_next_online {
                learner
                    .head
                    .fill_game(qo.row(k), learner.q_scale, &mut self.g)?;
                let sol = learner.backend.solve(self.g.view())?;
                learner
                    .head
                    .fill_game(q_next.row(k), learner.q_scale, &mut self.g_eval)?;
                // x^T G y, G the target network's game (the committed
                // m2dqn-variants runs were made with this summation order).
                let xg = ndarray::Array1::from(sol.x).dot(&self.g_eval);
                xg.iter().zip(&sol.y).map(|(v, y)| v * y).sum()
            } else {
                learner
                    .head
                    .fill_game(q_next.row(k), learner.q_scale, &mut self.g)?;
                learner.backend.solve(self.g.view())?.value
            };
            self.y[k] = ((tr.r + gamma * boot) * inv_scale) as f32;
        }
        let q = learner.online.forward(self.x.view(), &mut self.ws_online)?;
        let l = learner
            .head
            .loss(q, &self.a, &self.b, &self.y, &mut self.sel, &mut self.d_out)?;
        learner
            .online
            .backward(&mut self.ws_online, self.d_out.view(), &mut self.grads)?;
        self.adam.step(&mut learner.online, &mut self.grads)?;
        learner.invalidate();
        self.updates += 1;
        if self.updates.is_multiple_of(cfg.target_period as u64) {
            self.target.copy_from(&learner.online)?;
        }
        // Reported in reward² units.
        self.loss_sum += f64::from(l) * learner.q_scale * learner.q_scale;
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
    let mut steps_total: u64 = 0;
    for episode in 0..cfg.episodes {
        let eps_red = cfg.epsilon(cfg.red_eps_start, cfg.red_eps_end, episode);
        let eps_blue = cfg.epsilon(cfg.blue_eps_start, cfg.blue_eps_end, episode);
        trainer.adam.hyper.lr = cfg.learning_rate(episode);
        let start = ctx.start_state(&mut start_rng);
        let steps = ctx.time(|| -> Result<u64> {
            let mut s = start;
            let mut steps = 0;
            while s.t < game.steps() {
                let explore_red = act_rng.random::<f64>() < eps_red;
                let explore_blue = act_rng.random::<f64>() < eps_blue;
                let (a, b) = if explore_red && explore_blue {
                    (
                        act_rng.random_range(0..n_red),
                        act_rng.random_range(0..n_blue),
                    )
                } else {
                    let sol = learner.solve_cached(s)?;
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
                steps += 1;
                steps_total += 1;
                if trainer.replay.len() >= cfg.warmup.max(1)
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
