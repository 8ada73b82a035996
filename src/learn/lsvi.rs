//! LSVI — Nash least-squares value iteration on an additive critic shared
//! across heads, with regret-matching stage solves: sample-based planning
//! on an exact additive feature map (the critic's form is the reward's own
//! under `jsr`), from simulator resets, LP-free, built for swarms under the
//! additive physics (SPEC §3.5; least-squares value iteration for
//! finite-horizon Markov games after Xie, Chen, Wang, Yang, COLT 2020;
//! predictive regret matching+ after Farina, Kroer, Sandholm, AAAI 2021).
//!
//! Every quantity is learnt from sampled transitions (the reward and next
//! state [`Env::step`] returns); no LP, no stage matrix is read.
//!
//! **Critic.** For each step t, one linear model over indicator features:
//!
//! ```text
//! Q_t(h, a, b) = u_t(h, b) + Σ_i w_t(i, a_i, b)
//! ```
//!
//! Additive over jammers, like MMD's critic, and the jammer terms w_t are
//! shared by every head h: the jammers' part of the reward depends on the
//! step's positions, the targets and the new head b, never on the previous
//! head (SPEC §1.3–1.4; the head only enters through the switching cost and
//! the next state (t+1, b), both functions of (h, b) held by u_t). So the
//! critic has N²·(M + 1) entries per step instead of N³·M + N², and one
//! sample teaches every head. Under SPEC §1.8's physics it represents Q*
//! exactly.
//!
//! **Data.** Every episode starts at [`TrainContext::start_state`] (uniform
//! (t, h) with exploring starts) and takes one step with every jammer and
//! Blue acting uniformly at random (whole episodes from s_0 without
//! exploring starts). The fit is off-policy and exact where the data span
//! the critic, so uniform play is the behaviour that covers every entry
//! fastest. The budget is `samples_per_param` · T · N² · (M + 1)
//! transitions — that many samples per critic parameter — unless
//! `episodes` is set.
//!
//! **Fit.** At each checkpoint, for every t (independently, in parallel),
//! the reward part is fitted by least squares over all samples at t,
//! min_θ Σ_j (r_j − φ_j·θ)², by conjugate gradients on the normal equations
//! with a Jacobi preconditioner (warm-started from the previous fit, until
//! ‖Aᵀ(r − Aθ)‖ ≤ `fit_tol`·‖Aᵀr‖ or `fit_iters`). The continuation
//! γ·V̂(s') depends on (h, b) only (the next state is observed to be a
//! function of the cell (t, h, b); a learner that saw otherwise stops with
//! an error), so it lies in the span of u_t and adding it to u_t(h, b) gives
//! the least-squares fit of the bootstrapped targets r + γ·V̂(s') without
//! refitting.
//!
//! **Backward pass.** For t = T−1 down to 0, for every head h (in parallel),
//! the critic's stage game G(a, b) = u_t(h, b) + γ·V̂(s'(t, h, b)) +
//! Σ_i w_t(i, a_i, b) is solved by alternating predictive regret matching+
//! with linear averaging, one regret vector per jammer (Red's payoff is a
//! sum over jammers, so regret on the product of simplices is the sum of
//! the jammers' regrets):
//!
//! ```text
//! Red, against Blue's current y, for every jammer i:
//!   q_i(k) = Σ_b y_b w_t(i, k, b)
//!   R_i ← [R_i + q_i − ⟨q_i, x_i⟩]⁺,   P_i ← q_i − ⟨q_i, x_i⟩,   x_i ∝ [R_i + P_i]⁺
//! Blue, against the new x (c_b = u_t(h, b) + γ·V̂(s'(t, h, b))):
//!   g_b = c_b + Σ_ik x_ik w_t(i, k, b)
//!   R_B ← [R_B + ⟨g, y⟩ − g]⁺,   P_B ← ⟨g, y⟩ − g,   y ∝ [R_B + P_B]⁺
//! x̄ = Σ_τ τ·x^τ / Σ_τ τ, likewise ȳ      (linear averaging)
//! ```
//!
//! until the Nash gap of (x̄, ȳ) in the stage game, [Σ_b ȳ_b c_b + Σ_i max_k
//! q_i(k)] − min_b g_b(x̄), is at most `stage_tol` times
//! the stage game's payoff range, or after `stage_iters` iterations.
//! V̂(t, h) = Σ_b ȳ_b g_b(x̄). The policies are x̄ (one marginal per jammer;
//! Red is judged as their product) and ȳ.
//!
//! **Decision.** A lookup of the state's marginals and one draw per jammer.
//!
//! **Determinism.** Samples come from streams `lsvi/start` and `lsvi/act`
//! on one thread; the fits (one task per t) and the stage solves (one task
//! per head) are independent tasks on the rayon pool, so its size cannot
//! change a number.

use rand::Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

pub use super::env::{Env, MatrixGame};
use super::env::{PolicyTables, TableLearner};
use super::{Learner, LearnerConfig, TrainContext, section_toml};
use crate::clock::CpuMeter;
use crate::error::{Error, Result};
use crate::game::{Game, State};
use crate::lp::Backend;
use crate::rng::{Rng64, rng_stream};
use crate::store::metric;

/// No key was ever renamed.
pub const KEY_ALIASES: &[(&str, &str)] = &[];
/// No key was added after results were first stored.
pub const ADDED_KEYS: &[&str] = &[];

/// LSVI hyper-parameters (config table `[lsvi]`). How the defaults were
/// chosen, and on which seeds and scenarios: paper.md (the LSVI section).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LsviConfig {
    /// Training episodes; 0 (the default) takes the budget formula
    /// `samples_per_param` · T · N² · (M + 1) transitions (one per episode
    /// with exploring starts, T per episode without).
    pub episodes: usize,
    /// Samples per critic parameter κ in the budget formula (default 3):
    /// the critic has N²·(M + 1) parameters per step.
    pub samples_per_param: f64,
    /// Relative residual at which a fit stops (default 1e-10).
    pub fit_tol: f64,
    /// Conjugate-gradient iterations of a fit at most (default 400).
    pub fit_iters: usize,
    /// Nash gap at which a stage solve stops, as a fraction of the stage
    /// game's payoff range (default 1e-4).
    pub stage_tol: f64,
    /// Regret-matching iterations of a stage solve at most (default 20 000).
    pub stage_iters: usize,
}

impl Default for LsviConfig {
    fn default() -> Self {
        LsviConfig {
            episodes: 0,
            samples_per_param: 3.0,
            fit_tol: 1e-10,
            fit_iters: 400,
            stage_tol: 1e-4,
            stage_iters: 20_000,
        }
    }
}

/// How often a stage solve checks its gap (iterations).
const GAP_EVERY: usize = 10;

impl LsviConfig {
    /// Transitions per training episode: 1 with exploring starts, T without.
    fn steps_per_episode(game: &Game, exploring_starts: bool) -> usize {
        if exploring_starts { 1 } else { game.steps().max(1) }
    }

    /// The critic's parameters per step, N²·(M + 1).
    fn params_per_step(game: &Game) -> f64 {
        let (m, n) = (game.red_count() as f64, game.blue_count() as f64);
        n * n * (m + 1.0)
    }

    /// Training episodes on `game` (`episodes`, or the budget formula) for
    /// a run with or without exploring starts.
    pub fn episodes_for(&self, game: &Game, exploring_starts: bool) -> usize {
        if self.episodes > 0 {
            return self.episodes;
        }
        let samples = self.samples_per_param * game.steps() as f64 * Self::params_per_step(game);
        let per = Self::steps_per_episode(game, exploring_starts) as f64;
        ((samples / per).ceil() as usize).max(1)
    }
}

impl LearnerConfig for LsviConfig {
    fn additive_only(&self) -> Option<&'static str> {
        Some(
            "LSVI's critic, which is additive over jammers; M2AC, MAQL and M2DQN with the \
             dense head (`m2dqn.head = \"dense\"`) learn under any physics",
        )
    }

    fn validate(&self, origin: &str) -> Result<()> {
        let err = |key: &str, what: &str| Error::input(format!("{origin}: key `{key}`"), what);
        for (key, v) in [
            ("samples_per_param", self.samples_per_param),
            ("fit_tol", self.fit_tol),
            ("stage_tol", self.stage_tol),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(err(key, "must be a finite number > 0"));
            }
        }
        // A relative residual of 1 is met by θ = 0 before any iteration: the
        // critic would stay unfitted.
        if self.fit_tol >= 1.0 {
            return Err(err(
                "fit_tol",
                "must be below 1 (a relative residual; the default is 1e-10)",
            ));
        }
        if self.samples_per_param > 1e6 {
            return Err(err("samples_per_param", "must be at most 1e6"));
        }
        if self.fit_iters == 0 {
            return Err(err("fit_iters", "must be at least 1"));
        }
        if self.stage_iters == 0 {
            return Err(err("stage_iters", "must be at least 1"));
        }
        Ok(())
    }

    /// With exploring starts (the default): the run's transitions.
    fn episodes(&self, game: &Game) -> usize {
        self.episodes_for(game, true)
    }

    fn train(&self, ctx: &mut TrainContext) -> Result<Box<dyn Learner>> {
        train(self, ctx)
    }

    /// The stored transitions (head, Blue action, next head, reward and M
    /// targets each), the critic (N²·(M + 1) per step) and the policies.
    fn table_bytes(&self, game: &Game) -> f64 {
        let (m, n, t) = (
            game.red_count() as f64,
            game.blue_count() as f64,
            game.steps() as f64,
        );
        // A sample holds a head, a Blue action (u16 each), a reward (f64) and
        // M targets (u16); its per-step vectors grow by doubling, so they
        // hold up to twice what they store.
        let samples = self.episodes(game) as f64;
        2.0 * samples * (2.0 * 2.0 + 8.0 + 2.0 * m)
            + 3.0 * t * Self::params_per_step(game) * 8.0
            + t * n * (m * n + n + 2.0) * 8.0
    }

    /// Per transition, wall µs on two cores (runs of line-10v10 and
    /// line-20v20 at the defaults): its step and its share of the refits,
    /// 30 + 3·(M + 1). The sweep counts T steps per episode, and an episode
    /// here is one transition, so the cost is spread over the T counted.
    fn step_cost_us(&self, game: &Game, _lp: Backend) -> f64 {
        let m = game.red_count() as f64;
        (30.0 + 3.0 * (m + 1.0)) / game.steps().max(1) as f64
    }

    fn to_toml(&self) -> toml::Value {
        section_toml(self)
    }
}

fn core_err(message: impl Into<String>) -> Error {
    Error::Internal {
        what: "lsvi".into(),
        message: message.into(),
    }
}

// ---------------------------------------------------------------------------
// Samples and the least-squares fit
// ---------------------------------------------------------------------------

/// The transitions sampled at one step t.
#[derive(Debug, Clone, Default)]
struct StepSamples {
    head: Vec<u16>,
    blue: Vec<u16>,
    reward: Vec<f64>,
    /// M targets per sample.
    targets: Vec<u16>,
}

impl StepSamples {
    fn len(&self) -> usize {
        self.reward.len()
    }
}

/// The critic's layout at one step: u(h, b) at h·N + b, then w(i, k, b) at
/// N² + (i·K + k)·N + b.
#[derive(Debug, Clone, Copy)]
struct Layout {
    m: usize,
    k: usize,
    n: usize,
}

impl Layout {
    fn params(&self) -> usize {
        self.n * self.n + self.m * self.k * self.n
    }

    /// Calls `f(column)` for each of the M + 1 features of sample j.
    #[inline]
    fn columns(&self, s: &StepSamples, j: usize, mut f: impl FnMut(usize)) {
        let (m, k, n) = (self.m, self.k, self.n);
        let b = s.blue[j] as usize;
        f(s.head[j] as usize * n + b);
        let base = n * n;
        for (i, &c) in s.targets[j * m..(j + 1) * m].iter().enumerate() {
            f(base + (i * k + c as usize) * n + b);
        }
    }

    /// out = Aᵀ(A·p).
    fn normal_product(&self, s: &StepSamples, p: &[f64], out: &mut [f64]) {
        out.iter_mut().for_each(|v| *v = 0.0);
        for j in 0..s.len() {
            let mut v = 0.0;
            self.columns(s, j, |c| v += p[c]);
            self.columns(s, j, |c| out[c] += v);
        }
    }

    /// out = Aᵀ(r − A·θ); returns Σ_j (r_j − φ_j·θ)².
    fn residual(&self, s: &StepSamples, theta: &[f64], out: &mut [f64]) -> f64 {
        out.iter_mut().for_each(|v| *v = 0.0);
        let mut sq = 0.0;
        for j in 0..s.len() {
            let mut v = s.reward[j];
            self.columns(s, j, |c| v -= theta[c]);
            sq += v * v;
            self.columns(s, j, |c| out[c] += v);
        }
        sq
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Fits θ (warm start: its current value) to the rewards of `s` by
/// Jacobi-preconditioned conjugate gradients on the normal equations;
/// returns the mean squared residual after the fit.
fn fit_step(lay: Layout, s: &StepSamples, theta: &mut [f64], tol: f64, iters: usize) -> f64 {
    let p_len = lay.params();
    let mut diag = vec![0.0; p_len];
    for j in 0..s.len() {
        lay.columns(s, j, |c| diag[c] += 1.0);
    }
    let inv: Vec<f64> = diag.iter().map(|&d| if d > 0.0 { 1.0 / d } else { 0.0 }).collect();
    let mut r = vec![0.0; p_len];
    let mut sq = lay.residual(s, theta, &mut r);
    // ‖Aᵀr‖ of the rewards alone, the scale of the stopping rule.
    let scale = {
        let mut atr = vec![0.0; p_len];
        for j in 0..s.len() {
            let v = s.reward[j];
            lay.columns(s, j, |c| atr[c] += v);
        }
        dot(&atr, &atr).sqrt()
    };
    if s.len() == 0 || scale == 0.0 {
        return if s.len() == 0 { 0.0 } else { sq / s.len() as f64 };
    }
    let mut z: Vec<f64> = r.iter().zip(&inv).map(|(r, i)| r * i).collect();
    let mut p = z.clone();
    let mut q = vec![0.0; p_len];
    let mut rz = dot(&r, &z);
    for _ in 0..iters {
        if dot(&r, &r).sqrt() <= tol * scale {
            break;
        }
        lay.normal_product(s, &p, &mut q);
        let pq = dot(&p, &q);
        if pq <= 0.0 {
            break;
        }
        let alpha = rz / pq;
        for ((th, pi), (ri, qi)) in theta.iter_mut().zip(&p).zip(r.iter_mut().zip(&q)) {
            *th += alpha * pi;
            *ri -= alpha * qi;
        }
        for ((zi, ri), ii) in z.iter_mut().zip(&r).zip(&inv) {
            *zi = ri * ii;
        }
        let rz_new = dot(&r, &z);
        let beta = rz_new / rz;
        rz = rz_new;
        for (pi, zi) in p.iter_mut().zip(&z) {
            *pi = zi + beta * *pi;
        }
    }
    sq = lay.residual(s, theta, &mut r);
    sq / s.len() as f64
}

// ---------------------------------------------------------------------------
// The stage solve
// ---------------------------------------------------------------------------

/// A stage game's approximate equilibrium.
#[derive(Debug, Clone)]
struct StageSolution {
    /// Red's marginals, i·K + k.
    x: Vec<f64>,
    /// Blue's strategy.
    y: Vec<f64>,
    /// Σ_b ȳ_b g_b(x̄).
    value: f64,
}

/// v ← [v]⁺ normalised, uniform when it is all zero.
fn positive_part_normalised(src: impl Iterator<Item = f64>, out: &mut [f64]) {
    let mut sum = 0.0;
    for (o, v) in out.iter_mut().zip(src) {
        *o = v.max(0.0);
        sum += *o;
    }
    if sum > 0.0 {
        out.iter_mut().for_each(|o| *o /= sum);
    } else {
        let u = 1.0 / out.len() as f64;
        out.iter_mut().for_each(|o| *o = u);
    }
}

/// g_b = c_b + Σ_ik x_ik w(i, k, b).
fn blue_losses(lay: Layout, c: &[f64], w: &[f64], x: &[f64], g: &mut [f64]) {
    g.copy_from_slice(c);
    for (ik, &p) in x.iter().enumerate() {
        if p != 0.0 {
            let row = &w[ik * lay.n..(ik + 1) * lay.n];
            for (gb, &wb) in g.iter_mut().zip(row) {
                *gb += p * wb;
            }
        }
    }
}

/// q_i(k) = Σ_b y_b w(i, k, b).
fn red_payoffs(lay: Layout, w: &[f64], y: &[f64], q: &mut [f64]) {
    for (ik, qv) in q.iter_mut().enumerate() {
        *qv = dot(&w[ik * lay.n..(ik + 1) * lay.n], y);
    }
}

/// The Nash gap of (x, y) in the stage game with head terms c (module doc).
fn stage_gap(lay: Layout, c: &[f64], w: &[f64], x: &[f64], y: &[f64], g: &mut [f64], q: &mut [f64]) -> f64 {
    blue_losses(lay, c, w, x, g);
    let blue_best = g.iter().fold(f64::INFINITY, |a, &v| a.min(v));
    red_payoffs(lay, w, y, q);
    let mut red_best = dot(c, y);
    for i in 0..lay.m {
        red_best += q[i * lay.k..(i + 1) * lay.k]
            .iter()
            .fold(f64::NEG_INFINITY, |a, &v| a.max(v));
    }
    red_best - blue_best
}

/// Solves the stage game G(a, b) = c_b + Σ_i w(i, a_i, b) (module doc).
fn solve_stage(lay: Layout, c: &[f64], w: &[f64], tol: f64, iters: usize) -> StageSolution {
    let (m, k, n) = (lay.m, lay.k, lay.n);
    // Payoff range: max_b (c_b + Σ_i max_k w) − min_b (c_b + Σ_i min_k w).
    let (mut hi, mut lo) = (f64::NEG_INFINITY, f64::INFINITY);
    for b in 0..n {
        let (mut top, mut bottom) = (c[b], c[b]);
        for i in 0..m {
            let col = (0..k).map(|kk| w[(i * k + kk) * n + b]);
            let (l, h) = col.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| (l.min(v), h.max(v)));
            top += h;
            bottom += l;
        }
        hi = hi.max(top);
        lo = lo.min(bottom);
    }
    let tol_abs = tol * (hi - lo);
    let mut x = vec![1.0 / k as f64; m * k];
    let mut y = vec![1.0 / n as f64; n];
    let (mut rx, mut px) = (vec![0.0; m * k], vec![0.0; m * k]);
    let (mut ry, mut py) = (vec![0.0; n], vec![0.0; n]);
    let (mut xs, mut ys) = (vec![0.0; m * k], vec![0.0; n]);
    let (mut xa, mut ya) = (x.clone(), y.clone());
    let mut q = vec![0.0; m * k];
    let mut g = vec![0.0; n];
    let mut weight = 0.0;
    if hi - lo > 0.0 {
        for it in 1..=iters {
            // Red against Blue's current strategy.
            red_payoffs(lay, w, &y, &mut q);
            for i in 0..m {
                let span = i * k..(i + 1) * k;
                let qx = dot(&q[span.clone()], &x[span.clone()]);
                for j in span.clone() {
                    let inst = q[j] - qx;
                    rx[j] = (rx[j] + inst).max(0.0);
                    px[j] = inst;
                }
                positive_part_normalised(
                    rx[span.clone()].iter().zip(&px[span.clone()]).map(|(r, p)| r + p),
                    &mut x[span],
                );
            }
            // Blue against Red's new strategy.
            blue_losses(lay, c, w, &x, &mut g);
            let gy = dot(&g, &y);
            for b in 0..n {
                let inst = gy - g[b];
                ry[b] = (ry[b] + inst).max(0.0);
                py[b] = inst;
            }
            positive_part_normalised(ry.iter().zip(&py).map(|(r, p)| r + p), &mut y);
            let tw = it as f64;
            weight += tw;
            xs.iter_mut().zip(&x).for_each(|(s, v)| *s += tw * v);
            ys.iter_mut().zip(&y).for_each(|(s, v)| *s += tw * v);
            if it % GAP_EVERY == 0 || it == iters {
                xa.iter_mut().zip(&xs).for_each(|(a, s)| *a = s / weight);
                ya.iter_mut().zip(&ys).for_each(|(a, s)| *a = s / weight);
                if stage_gap(lay, c, w, &xa, &ya, &mut g, &mut q) <= tol_abs {
                    break;
                }
            }
        }
    }
    blue_losses(lay, c, w, &xa, &mut g);
    let value = dot(&g, &ya);
    StageSolution { x: xa, y: ya, value }
}

// ---------------------------------------------------------------------------
// The learner
// ---------------------------------------------------------------------------

/// LSVI's samples, critic and policies over every state of an [`Env`].
#[derive(Debug, Clone)]
pub struct LsviCore {
    lay: Layout,
    steps: usize,
    gamma: f64,
    samples: Vec<StepSamples>,
    /// The next state seen from cell (t, h, b), at (t·N + h)·N + b.
    next: Vec<Option<State>>,
    /// The critic's reward fit per step.
    theta: Vec<Vec<f64>>,
    /// Per state s = t·N + h: marginals (M·K), Blue (N), value.
    red: Vec<f64>,
    blue: Vec<f64>,
    value: Vec<f64>,
    /// Mean squared residual of the last fit, over all steps.
    fit_residual: f64,
}

impl LsviCore {
    /// No samples, zero critic, uniform policies.
    pub fn new(env: &dyn Env) -> Result<Self> {
        let (m, k, n, steps) = (env.jammers(), env.options(), env.blue_actions(), env.steps());
        if m == 0 || k == 0 || n == 0 || steps == 0 {
            return Err(core_err(format!(
                "M = {m}, K = {k}, N = {n}, T = {steps}: every size must be at least 1"
            )));
        }
        if k > u16::MAX as usize || n > u16::MAX as usize {
            return Err(core_err(format!("K = {k}, N = {n}: at most {} each", u16::MAX)));
        }
        let lay = Layout { m, k, n };
        let states = steps * n;
        Ok(LsviCore {
            lay,
            steps,
            gamma: env.gamma(),
            samples: vec![StepSamples::default(); steps],
            next: vec![None; steps * n * n],
            theta: vec![vec![0.0; lay.params()]; steps],
            red: vec![1.0 / k as f64; states * m * k],
            blue: vec![1.0 / n as f64; states * n],
            value: vec![0.0; states],
            fit_residual: 0.0,
        })
    }

    fn index(&self, s: State) -> Result<usize> {
        if s.t >= self.steps || s.head >= self.lay.n {
            return Err(core_err(format!(
                "state (t = {}, h = {}) is not a decision state (T = {}, N = {})",
                s.t, s.head, self.steps, self.lay.n
            )));
        }
        Ok(s.t * self.lay.n + s.head)
    }

    /// Samples one episode from `start` (one step, or to T when `to_end`),
    /// both sides uniformly at random; returns the transitions taken.
    pub fn sample_episode(
        &mut self,
        env: &dyn Env,
        start: State,
        to_end: bool,
        rng: &mut Rng64,
        choices: &mut Vec<usize>,
    ) -> Result<usize> {
        let Layout { m, k, n } = self.lay;
        self.index(start)?;
        let mut s = start;
        let mut taken = 0;
        while s.t < self.steps {
            choices.clear();
            choices.extend((0..m).map(|_| rng.random_range(0..k)));
            let b = rng.random_range(0..n);
            let (r, next) = env.step(s, choices, b);
            if next.t != s.t + 1 || (next.t < self.steps && next.head >= n) || !r.is_finite() {
                return Err(core_err(format!(
                    "the environment stepped from {s:?} to {next:?} with reward {r}"
                )));
            }
            let cell = (s.t * n + s.head) * n + b;
            match self.next[cell] {
                None => self.next[cell] = Some(next),
                Some(seen) if seen != next => {
                    return Err(core_err(format!(
                        "the next state from {s:?} with Blue action {b} was {seen:?} and then \
                         {next:?}: the critic needs it to depend on (t, h, b) only"
                    )));
                }
                Some(_) => {}
            }
            let st = &mut self.samples[s.t];
            st.head.push(s.head as u16);
            st.blue.push(b as u16);
            st.reward.push(r);
            st.targets.extend(choices.iter().map(|&c| c as u16));
            taken += 1;
            s = next;
            if !to_end {
                break;
            }
        }
        Ok(taken)
    }

    /// Refits the critic on every sample so far and runs the backward pass
    /// (module doc); every task adds its CPU time to `meter`.
    pub fn refit(&mut self, cfg: &LsviConfig, meter: &CpuMeter) {
        let lay = self.lay;
        let (tol, iters) = (cfg.fit_tol, cfg.fit_iters);
        let samples = &self.samples;
        let residuals: Vec<(f64, usize)> = self
            .theta
            .par_iter_mut()
            .zip(samples.par_iter())
            .map(|(theta, s)| {
                let mse = meter.measure(|| fit_step(lay, s, theta, tol, iters));
                (mse * s.len() as f64, s.len())
            })
            .collect();
        let (sq, count) = residuals
            .iter()
            .fold((0.0, 0), |(a, c), &(s, n)| (a + s, c + n));
        self.fit_residual = if count > 0 { sq / count as f64 } else { 0.0 };
        let Layout { m, k, n } = lay;
        for t in (0..self.steps).rev() {
            let theta = &self.theta[t];
            let w = &theta[n * n..];
            let value = &self.value;
            let next = &self.next;
            let (steps, gamma) = (self.steps, self.gamma);
            let solved: Vec<StageSolution> = (0..n)
                .into_par_iter()
                .map(|h| meter.measure(|| {
                    let c: Vec<f64> = (0..n)
                        .map(|b| {
                            let cont = match next[(t * n + h) * n + b] {
                                Some(s) if s.t < steps => gamma * value[s.t * n + s.head],
                                _ => 0.0,
                            };
                            theta[h * n + b] + cont
                        })
                        .collect();
                    solve_stage(lay, &c, w, cfg.stage_tol, cfg.stage_iters)
                }))
                .collect();
            for (h, sol) in solved.into_iter().enumerate() {
                let si = t * n + h;
                self.red[si * m * k..(si + 1) * m * k].copy_from_slice(&sol.x);
                self.blue[si * n..(si + 1) * n].copy_from_slice(&sol.y);
                self.value[si] = sol.value;
            }
        }
    }

    /// Red's per-jammer marginals at s: entry i·K + k is x_i(k|s).
    pub fn marginals(&self, s: State) -> Result<&[f64]> {
        let si = self.index(s)?;
        let len = self.lay.m * self.lay.k;
        Ok(&self.red[si * len..(si + 1) * len])
    }

    /// Blue's policy at s.
    pub fn blue(&self, s: State) -> Result<&[f64]> {
        let si = self.index(s)?;
        Ok(&self.blue[si * self.lay.n..(si + 1) * self.lay.n])
    }

    /// The critic's value of s under both policies.
    pub fn value(&self, s: State) -> Result<f64> {
        Ok(self.value[self.index(s)?])
    }

    /// Mean squared residual of the last fit (0 when the critic represents
    /// the rewards exactly).
    pub fn fit_residual(&self) -> f64 {
        self.fit_residual
    }

    /// The critic's fitted reward u_t(h, b) + Σ_i w_t(i, a_i, b) for Red's
    /// per-jammer choices `a` (without the continuation).
    pub fn reward_fit(&self, t: usize, h: usize, a: &[usize], b: usize) -> Result<f64> {
        let Layout { m, k, n } = self.lay;
        self.index(State { t, head: h })?;
        if a.len() != m || b >= n || a.iter().any(|&c| c >= k) {
            return Err(core_err(format!("action ({a:?}, {b}) out of range")));
        }
        let theta = &self.theta[t];
        let w: f64 = a
            .iter()
            .enumerate()
            .map(|(i, &c)| theta[n * n + (i * k + c) * n + b])
            .sum();
        Ok(theta[h * n + b] + w)
    }

    /// Transitions stored so far.
    pub fn sample_count(&self) -> usize {
        self.samples.iter().map(StepSamples::len).sum()
    }
}

impl PolicyTables for LsviCore {
    fn marginals(&self, s: State) -> Result<&[f64]> {
        LsviCore::marginals(self, s)
    }
    fn blue(&self, s: State) -> Result<&[f64]> {
        LsviCore::blue(self, s)
    }
    fn value(&mut self, s: State) -> Result<f64> {
        LsviCore::value(self, s)
    }
}

/// The trained (or training) LSVI learner on the UAV game.
pub type LsviLearner = TableLearner<LsviCore>;

/// Samples `episodes` more episodes on `env`, each from `start()`, then
/// refits (the loop of [`train`], for any environment); returns the
/// transitions taken. Every thread's CPU time goes to `meter`.
#[allow(clippy::too_many_arguments)]
pub fn sample_and_refit(
    core: &mut LsviCore,
    env: &dyn Env,
    cfg: &LsviConfig,
    episodes: usize,
    to_end: bool,
    start: &mut dyn FnMut() -> State,
    rng: &mut Rng64,
    meter: &CpuMeter,
) -> Result<usize> {
    let taken = meter.measure(|| {
        let mut choices = Vec::with_capacity(core.lay.m);
        let mut taken = 0;
        for _ in 0..episodes {
            taken += core.sample_episode(env, start(), to_end, rng, &mut choices)?;
        }
        Ok::<usize, Error>(taken)
    })?;
    core.refit(cfg, meter);
    Ok(taken)
}

/// Trains LSVI on `ctx` (module doc), refitting and checkpointing at every
/// count of `ctx.checkpoint_episodes`.
pub fn train(cfg: &LsviConfig, ctx: &mut TrainContext) -> Result<Box<dyn Learner>> {
    let game = ctx.game;
    let total = cfg.episodes_for(game, ctx.exploring_starts);
    let mut learner = LsviLearner {
        n: game.blue_count(),
        core: LsviCore::new(game)?,
    };
    let mut start_rng = rng_stream(ctx.seed, "lsvi/start");
    let mut act_rng = rng_stream(ctx.seed, "lsvi/act");
    let to_end = !ctx.exploring_starts;
    ctx.observer.set_total(total);
    let mut done = 0;
    for mark in ctx.checkpoint_episodes(total) {
        let starts: Vec<State> = (done..mark).map(|_| ctx.start_state(&mut start_rng)).collect();
        let core = &mut learner.core;
        let meter = ctx.cpu_meter();
        let taken = ctx.time_parallel(|| {
            let mut it = starts.into_iter();
            let mut next = || it.next().unwrap_or_else(|| game.initial_state());
            let n = mark - done;
            sample_and_refit(core, game, cfg, n, to_end, &mut next, &mut act_rng, &meter)
        })?;
        ctx.add_env_steps(taken as u64);
        ctx.observer.advance(mark - done);
        ctx.observer
            .record(mark, None, metric::Q_LOSS, learner.core.fit_residual());
        ctx.checkpoint(mark, &mut learner)?;
        done = mark;
    }
    Ok(Box::new(learner))
}
