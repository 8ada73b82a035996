//! The UAVs-CJ Markov game, exactly as SPEC §1.2–1.4.
//!
//! Two swarms fly straight lines; Red (M jammers, the maximiser) jams, Blue
//! (N nodes) re-forms its star network around a new cluster head each step.
//!
//! - Motion: step length ℓ = speed_mps·step_s/1000 km; a UAV with track
//!   length L is at `start + (end − start)·min(ℓ·t, L)/L` at step t (L = 0:
//!   it stays). Horizon T = round(max L/ℓ); decisions at t = 0..T−1, t = T is
//!   terminal.
//! - State s_t = (t, h), h = Blue's current head; s_0 = (0, initial_head).
//! - Blue action b ∈ 0..N: the new head; the star C_jk = 1 iff j ≠ k and
//!   (j = b or k = b).
//! - Red action: jammer i puts all its power on target a_i ∈ 0..N; the joint
//!   index is a = Σ_i a_i·N^i (jammer 0 is the least significant digit).
//! - Transition: (t, h) --a,b--> (t+1, b), deterministic.
//! - Reward (paper Eq. 1): with d_ij = |Red_i − Blue_j|, e_jk = |Blue_j − Blue_k|,
//!   signal distance d^sig_j = e_jb (j ≠ b), d^sig_b = max_k e_bk,
//!   JSR_j = power_ratio·Σ_{i: a_i = j} (d^sig_j/d_ij)^alpha,
//!   ω_j = w_head if j = b else w_member,
//!   r(t, h, a, b) = Σ_j ω_j·JSR_j + switch_cost·[b ≠ h].
//!
//! Under `physics = "jsr"` (the default) the reward is a sum over jammers,
//! r = Σ_i c_t(i, a_i, b) + switch term with
//! c_t(i, j, b) = ω_j(b)·power_ratio·(d^sig_j(b)/d_ij)^alpha, so the game
//! precomputes the T·M·N·N table c and builds any stage matrix from it.
//! Under `outage` and `rate` (SPEC §1.10) r = Σ_j ω_j f(JSR_j) for a
//! threshold or a concave f, not a sum over jammers: the table then holds
//! the unweighted terms e_t(i, j, b) = power_ratio·(d^sig_j(b)/d_ij)^alpha,
//! summed per node before f, and the separable accessors refuse.
//!
//! The game knows nothing of the algorithms that play it.

pub mod params;
pub mod scenario;

use std::sync::Arc;

use ndarray::Array2;

use crate::input::number_text;
pub use params::{GameParams, Physics};
use crate::error::{Error, Result};
pub use scenario::{Point, Scenario};

/// Scale of x coordinates in observations (the paper's field is 15 km wide).
pub const OBS_X_SCALE_KM: f64 = 15.0;

/// A game state (t, h): the step and Blue's current cluster head.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct State {
    pub t: usize,
    pub head: usize,
}

/// The result of one transition.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    pub reward: f64,
    pub next: State,
    /// True when `next` is the terminal step T.
    pub done: bool,
}

/// The UAVs-CJ game built from a validated scenario.
#[derive(Debug, Clone)]
pub struct Game {
    scenario: Scenario,
    m: usize,
    n: usize,
    steps: usize,
    actions: usize,
    /// Positions at t = 0..=T: `red_pos[t][i]`, `blue_pos[t][j]`. Shared
    /// like the tables: a clone of a game (one per run of a grid) copies
    /// only its scenario's endpoints and parameters.
    red_pos: Arc<Vec<Vec<Point>>>,
    blue_pos: Arc<Vec<Vec<Point>>>,
    /// c_t(i, j, b) (`jsr`) or e_t(i, j, b) (other physics) at index
    /// ((t·M + i)·N + j)·N + b. Shared: the runs of a grid on one game hold
    /// one copy of its largest table.
    jam: Arc<Vec<f64>>,
    /// `rate`: SNR_t(j, b) of node j's link when b is the head, index
    /// (t·N + j)·N + b (empty for other physics).
    snr: Arc<Vec<f64>>,
}

/// The closest two UAVs of different kinds (a jammer and a Blue node), or
/// two Blue nodes, may come at any step, km (1 m): the JSR grows as
/// 1/d^alpha, and a zero signal distance makes it 0.
pub const MIN_DISTANCE_KM: f64 = 1e-3;

/// The largest magnitude a stage payoff's jamming term or `switch_cost` may
/// have: values sum T of them and learners square them.
pub const MAX_STAGE_PAYOFF: f64 = 1e12;

/// The most jamming terms c_t(i, k, b) a game holds (1 GiB): T·M·N² bounds
/// the factored form's memory too.
pub const MAX_JAM_ENTRIES: usize = 1 << 27;

fn distance(p: Point, q: Point) -> f64 {
    ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt()
}

/// Where a UAV flying `start → end` with step length `ell` is at step t.
fn position(start: Point, end: Point, ell: f64, t: usize) -> Point {
    let len = distance(start, end);
    if len == 0.0 {
        return start;
    }
    let f = (ell * t as f64).min(len) / len;
    [
        start[0] + (end[0] - start[0]) * f,
        start[1] + (end[1] - start[1]) * f,
    ]
}

/// max over (t, b) of Σ_i max_j c_t(i, j, b): the largest jamming part of a
/// stage payoff under `jsr`.
fn jsr_bound(jam: &[f64], steps: usize, m: usize, n: usize) -> f64 {
    (0..steps * n)
        .map(|tb| {
            let (t, b) = (tb / n, tb % n);
            (0..m)
                .map(|i| {
                    (0..n)
                        .map(|j| jam[((t * m + i) * n + j) * n + b])
                        .fold(0.0, f64::max)
                })
                .sum::<f64>()
        })
        .fold(0.0, f64::max)
}

/// The horizon T of a scenario whose UAVs fly `ell` km a step (SPEC §1.2),
/// refused when 0 or over 100000 steps.
fn horizon(scenario: &Scenario, ell: f64, origin: &str) -> Result<usize> {
    let longest = scenario
        .red_start
        .iter()
        .zip(&scenario.red_end)
        .chain(scenario.blue_start.iter().zip(&scenario.blue_end))
        .map(|(s, e)| distance(*s, *e))
        .fold(0.0, f64::max);
    // SPEC §1.2: T = round(max L / ℓ); an exact half rounds away from zero
    // (f64::round), e.g. 2.5 → 3, unlike banker's rounding.
    let steps_f = (longest / ell).round();
    if steps_f < 1.0 {
        return Err(Error::input(
            origin,
            format!(
                "horizon T = round(max track length / step length) = round({} km / {} km) is 0; the UAVs must move at least half a step",
                number_text(longest),
                number_text(ell)
            ),
        ));
    }
    if steps_f > 100_000.0 {
        return Err(Error::input(
            origin,
            format!(
                "horizon T = {} steps is too long (at most 100000)",
                number_text(steps_f)
            ),
        ));
    }
    Ok(steps_f as usize)
}

/// c_t(i, k, b) for every t, i, k, b: sized before it, or the (T + 1)·
/// (M + N) positions (no more numbers than it for N ≥ 2), is allocated.
fn check_jam_size(m: usize, n: usize, steps: usize, origin: &str) -> Result<()> {
    let entries = (steps as u128) * (m as u128) * (n as u128) * (n as u128);
    if entries > MAX_JAM_ENTRIES as u128 {
        return Err(Error::input(
            origin,
            format!(
                "{m} jammers against {n} nodes over {steps} steps: the jamming terms \
                 c_t(i, k, b) take T·M·N² = {entries} numbers, more than {MAX_JAM_ENTRIES} \
                 ({} GiB); fewer UAVs or a shorter horizon fit",
                (MAX_JAM_ENTRIES * 8) >> 30
            ),
        ));
    }
    Ok(())
}

/// The positions at steps 0..=steps of UAVs flying `start → end`, `ell` km
/// a step: one row per step.
fn tracks(start: &[Point], end: &[Point], ell: f64, steps: usize) -> Vec<Vec<Point>> {
    (0..=steps)
        .map(|t| {
            start
                .iter()
                .zip(end)
                .map(|(s, e)| position(*s, *e, ell, t))
                .collect()
        })
        .collect()
}

/// The jamming terms c_t(i, j, b) at index ((t·M + i)·N + j)·N + b, and
/// under `rate` the SNRs at (t·N + j)·N + b (else empty), from the
/// positions at every step; refused when two Blue nodes, or a jammer and a
/// Blue node, come too close.
fn jamming_tables(
    p: &GameParams,
    red_pos: &[Vec<Point>],
    blue_pos: &[Vec<Point>],
    origin: &str,
) -> Result<(Vec<f64>, Vec<f64>)> {
    let steps = red_pos.len() - 1;
    let m = red_pos[0].len();
    let n = blue_pos[0].len();
    let mut jam = vec![0.0; steps * m * n * n];
    let mut snr = if p.physics == Physics::Rate {
        vec![0.0; steps * n * n]
    } else {
        Vec::new()
    };
    for t in 0..steps {
        let (red, blue) = (&red_pos[t], &blue_pos[t]);
        for b in 0..n {
            for j in 0..n {
                let sig = if j == b {
                    (0..n)
                        .filter(|&k| k != b)
                        .map(|k| distance(blue[b], blue[k]))
                        .fold(0.0, f64::max)
                } else {
                    distance(blue[j], blue[b])
                };
                let weight = if j == b { p.w_head } else { p.w_member };
                if j != b && sig < MIN_DISTANCE_KM {
                    return Err(Error::input(
                        origin,
                        format!(
                            "Blue nodes {j} and {b} are {sig:.3e} km apart at step {t}; nodes must \
                             stay at least {MIN_DISTANCE_KM} km apart (a zero signal distance \
                             makes every JSR 0)"
                        ),
                    ));
                }
                for i in 0..m {
                    let d = distance(red[i], blue[j]);
                    if d < MIN_DISTANCE_KM {
                        return Err(Error::input(
                            origin,
                            format!(
                                "jammer {i} and Blue node {j} are {d:.3e} km apart at step {t}; \
                                 they must stay at least {MIN_DISTANCE_KM} km apart (the JSR \
                                 grows as 1/d^alpha)"
                            ),
                        ));
                    }
                    jam[((t * m + i) * n + j) * n + b] = if p.physics == Physics::Jsr {
                        weight * p.power_ratio * (sig / d).powf(p.alpha)
                    } else {
                        p.power_ratio * (sig / d).powf(p.alpha)
                    };
                }
                if p.physics == Physics::Rate {
                    snr[(t * n + j) * n + b] = p.snr_1km * (1.0 / sig).powf(p.alpha);
                }
            }
        }
    }
    Ok((jam, snr))
}

/// Every stage payoff is at most Σ_i max c_t(i, ·, b) + |switch_cost|
/// (`jsr`), Σ_j ω_j (`outage`) or Σ_j ω_j log2(1 + SNR_j) (`rate`):
/// bounded so that values, squares and gradients stay finite.
fn check_payoff_bounds(
    p: &GameParams,
    jam: &[f64],
    snr: &[f64],
    (steps, m, n): (usize, usize, usize),
    origin: &str,
) -> Result<()> {
    let jam_max = match p.physics {
        Physics::Jsr => jsr_bound(jam, steps, m, n),
        Physics::Outage => p.w_head + (n - 1) as f64 * p.w_member,
        Physics::Rate => {
            snr.iter().map(|&v| (1.0 + v).log2()).fold(0.0, f64::max)
                * (p.w_head + (n - 1) as f64 * p.w_member)
        }
    };
    if jam_max.is_nan() || jam_max > MAX_STAGE_PAYOFF {
        return Err(Error::input(
            origin,
            format!(
                "the jamming term of a stage payoff reaches {jam_max:.3e}; it must be finite and \
                 at most {MAX_STAGE_PAYOFF:e} (lower `w_head`, `w_member`, `power_ratio`, \
                 `snr_1km` or `alpha`, or move the UAVs apart)"
            ),
        ));
    }
    if p.switch_cost.is_nan() || p.switch_cost.abs() > MAX_STAGE_PAYOFF {
        return Err(Error::input(
            origin,
            format!(
                "key `switch_cost` = {:e}: its magnitude must be at most {MAX_STAGE_PAYOFF:e} \
                 (stage payoffs, values and learners' squared errors must stay finite)",
                p.switch_cost
            ),
        ));
    }
    Ok(())
}

/// The scenario `name_or_path` (a built-in name or a TOML path) with typed
/// parameter values set in order and validated together, errors naming the
/// parameter: what [`Game::from_spec`] does for `--set`, before the game's
/// tables are built (a caller may look it up in a cache first).
pub fn scenario_with_values(name_or_path: &str, params: &[(String, toml::Value)]) -> Result<Scenario> {
    let mut scenario = Scenario::load(name_or_path)?;
    for (key, value) in params {
        scenario
            .params
            .set(key, value)
            .map_err(|m| Error::input(format!("parameter {key}"), m))?;
    }
    if !params.is_empty() {
        let n = scenario.blue_count();
        scenario.params.validate(n, "parameters")?;
    }
    Ok(scenario)
}

impl Game {
    /// Builds the game; the scenario (and any overrides) must be valid.
    pub fn new(scenario: Scenario) -> Result<Game> {
        let origin = format!("scenario `{}`", scenario.name);
        Game::with_origin(scenario, &origin)
    }

    /// [`Game::new`]; `origin` (the scenario's file or name) starts errors.
    pub fn with_origin(scenario: Scenario, origin: &str) -> Result<Game> {
        scenario.validate(origin)?;
        let p = &scenario.params;
        let m = scenario.red_count();
        let n = scenario.blue_count();
        let ell = p.speed_mps * p.step_s / 1000.0;
        let steps = horizon(&scenario, ell, origin)?;
        check_jam_size(m, n, steps, origin)?;
        let red_pos = tracks(&scenario.red_start, &scenario.red_end, ell, steps);
        let blue_pos = tracks(&scenario.blue_start, &scenario.blue_end, ell, steps);
        let (jam, snr) = jamming_tables(p, &red_pos, &blue_pos, origin)?;
        check_payoff_bounds(p, &jam, &snr, (steps, m, n), origin)?;
        // The joint action count where the joint form is supported, else 0
        // (every joint-form user calls `check_joint` first).
        let actions = n
            .checked_pow(m as u32)
            .filter(|&a| a <= scenario::MAX_JOINT_ACTIONS)
            .unwrap_or(0);
        Ok(Game {
            scenario,
            m,
            n,
            steps,
            actions,
            red_pos: Arc::new(red_pos),
            blue_pos: Arc::new(blue_pos),
            jam: Arc::new(jam),
            snr: Arc::new(snr),
        })
    }

    /// A built-in scenario or TOML file, with `--set` overrides applied.
    pub fn from_spec(name_or_path: &str, overrides: &[String]) -> Result<Game> {
        let mut scenario = Scenario::load(name_or_path)?;
        for o in overrides {
            scenario.params.apply_override(o)?;
        }
        let n = scenario.blue_count();
        if !overrides.is_empty() {
            scenario
                .params
                .validate(n, &format!("--set {}", overrides.join(" --set ")))?;
        }
        Game::with_origin(scenario, &Game::spec_origin(name_or_path))
    }

    /// [`from_spec`](Self::from_spec) for callers with typed parameter
    /// values (the Python binding): see [`scenario_with_values`].
    pub fn from_spec_values(name_or_path: &str, params: &[(String, toml::Value)]) -> Result<Game> {
        let scenario = scenario_with_values(name_or_path, params)?;
        Game::with_origin(scenario, &Game::spec_origin(name_or_path))
    }

    /// How errors name a scenario given by built-in name or file path.
    pub fn spec_origin(name_or_path: &str) -> String {
        if scenario::is_builtin_name(name_or_path) {
            format!("scenario `{name_or_path}`")
        } else {
            format!("scenario file {name_or_path}")
        }
    }

    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }
    pub fn name(&self) -> &str {
        &self.scenario.name
    }
    pub fn params(&self) -> &GameParams {
        &self.scenario.params
    }
    /// M, the number of Red jammers.
    pub fn red_count(&self) -> usize {
        self.m
    }
    /// N, the number of Blue nodes (and Blue actions).
    pub fn blue_count(&self) -> usize {
        self.n
    }
    /// The horizon T: decisions at t = 0..T−1.
    pub fn steps(&self) -> usize {
        self.steps
    }
    /// Refuses a game whose joint form (N^M joint Red actions) is beyond
    /// [`scenario::MAX_JOINT_ACTIONS`]; `what` names the part that needs it.
    pub fn check_joint(&self, what: &str) -> Result<()> {
        if self.actions > 0 {
            return Ok(());
        }
        let (m, n) = (self.m, self.n);
        let instead = if self.physics().is_additive() {
            "the exact solve's factored form (`solve --form factored`) has no such limit"
                .to_string()
        } else {
            format!(
                "key `physics` = \"{}\" is not a sum over jammers, so no other exact form \
                 applies: a smaller swarm, or `physics = \"jsr\"` (factored, any size)",
                self.physics()
            )
        };
        Err(Error::input(
            format!("scenario `{}`", self.scenario.name),
            format!(
                "{what} needs the joint form: N^M = {n}^{m} joint Red actions, more than the \
                 {} it supports (at {n} nodes, at most {} jammers); {instead}",
                scenario::MAX_JOINT_ACTIONS,
                (1..=m)
                    .take_while(|&k| n
                        .checked_pow(k as u32)
                        .is_some_and(|a| a <= scenario::MAX_JOINT_ACTIONS))
                    .last()
                    .unwrap_or(0)
            ),
        ))
    }

    /// |A| = N^M, the number of joint Red actions (0 where the joint form
    /// is not supported: see [`check_joint`](Self::check_joint)).
    pub fn num_actions(&self) -> usize {
        self.actions
    }
    pub fn gamma(&self) -> f64 {
        self.scenario.params.gamma
    }
    pub fn initial_state(&self) -> State {
        State {
            t: 0,
            head: self.scenario.params.initial_head,
        }
    }

    /// Per-jammer targets of joint action `a` (jammer 0 first).
    pub fn decode(&self, mut a: usize) -> Vec<usize> {
        (0..self.m)
            .map(|_| {
                let d = a % self.n;
                a /= self.n;
                d
            })
            .collect()
    }

    /// [`decode`](Self::decode) into `out` (M long), allocating nothing.
    pub fn decode_into(&self, mut a: usize, out: &mut [usize]) {
        for d in out.iter_mut() {
            *d = a % self.n;
            a /= self.n;
        }
    }

    /// Joint index of per-jammer targets: a = Σ_i a_i·N^i.
    pub fn encode(&self, targets: &[usize]) -> usize {
        targets.iter().rev().fold(0, |acc, &d| acc * self.n + d)
    }

    /// Each jammer's target marginals under a joint strategy `x` over the
    /// |A| actions: entry i·N + j is P(a_i = j).
    pub fn jammer_marginals(&self, x: &[f64]) -> Vec<f64> {
        let mut marg = vec![0.0; self.m * self.n];
        for (a, &p) in x.iter().enumerate() {
            let mut rest = a;
            for i in 0..self.m {
                marg[i * self.n + rest % self.n] += p;
                rest /= self.n;
            }
        }
        marg
    }

    /// Red positions at step t (t ≤ T).
    pub fn red_positions(&self, t: usize) -> &[Point] {
        &self.red_pos[t]
    }
    /// Blue positions at step t (t ≤ T).
    pub fn blue_positions(&self, t: usize) -> &[Point] {
        &self.blue_pos[t]
    }

    /// The reward model (SPEC §1.10).
    pub fn physics(&self) -> Physics {
        self.scenario.params.physics
    }

    /// Refuses a physics whose reward is not a sum over jammers; `what`
    /// names the part that needs the sum (SPEC §1.8) and `instead` what
    /// would work.
    pub fn check_additive(&self, what: &str, instead: &str) -> Result<()> {
        if self.physics().is_additive() {
            return Ok(());
        }
        Err(Error::input(
            format!("scenario `{}`", self.scenario.name),
            format!(
                "key `physics` = \"{}\": {what} needs a reward that is a sum over jammers \
                 (`physics = \"jsr\"`), and this one is not; {instead}",
                self.physics()
            ),
        ))
    }

    /// c_t(i, j, b): jammer i's contribution to the reward when it targets j
    /// and Blue's head is b (t < T). Additive physics only: callers check
    /// [`check_additive`](Self::check_additive) first.
    pub fn jam_term(&self, t: usize, i: usize, j: usize, b: usize) -> f64 {
        assert!(
            self.physics().is_additive(),
            "jam_term under a non-additive physics"
        );
        self.jam[((t * self.m + i) * self.n + j) * self.n + b]
    }

    /// Every c_t(i, k, b) of step t (t < T), at index (i·N + k)·N + b: the
    /// separable part of the stage games (SPEC §1.8). Additive physics only.
    pub fn jam_step(&self, t: usize) -> &[f64] {
        assert!(
            self.physics().is_additive(),
            "jam_step under a non-additive physics"
        );
        let size = self.m * self.n * self.n;
        &self.jam[t * size..(t + 1) * size]
    }

    /// The jamming part of the reward at step t for per-jammer `targets`
    /// when b is the head, under a non-additive physics: every node's JSR
    /// summed over its jammers, then Σ_j ω_j f(JSR_j).
    fn node_jam(&self, t: usize, targets: impl Iterator<Item = usize>, b: usize) -> f64 {
        let (m, n) = (self.m, self.n);
        let mut stack = [0.0f64; 64];
        let mut heap = Vec::new();
        let jsr: &mut [f64] = if n <= stack.len() {
            &mut stack[..n]
        } else {
            heap.resize(n, 0.0);
            &mut heap
        };
        for (i, k) in targets.enumerate() {
            jsr[k] += self.jam[((t * m + i) * n + k) * n + b];
        }
        let mut r = 0.0;
        for (j, &e) in jsr.iter().enumerate() {
            r += self.node_term(t, j, b, e);
        }
        r
    }

    /// Node j's term of the reward at step t under head b when the jammers
    /// on it sum to `load` (their [`jsr_terms`](Self::jsr_terms) added in
    /// jammer order): ω_j·f(JSR_j) under `outage` and `rate`; under `jsr`
    /// the load itself (its terms carry ω_j already). Nondecreasing in
    /// `load` under every physics.
    pub fn node_term(&self, t: usize, j: usize, b: usize, load: f64) -> f64 {
        let p = &self.scenario.params;
        let weight = if j == b { p.w_head } else { p.w_member };
        let f = match p.physics {
            Physics::Outage => {
                if load >= p.jsr_threshold {
                    1.0
                } else {
                    0.0
                }
            }
            Physics::Rate => {
                if load == 0.0 {
                    0.0
                } else {
                    let snr = self.snr[(t * self.n + j) * self.n + b];
                    (1.0 + snr).log2() - (1.0 + 1.0 / (1.0 / snr + load)).log2()
                }
            }
            Physics::Jsr => return load,
        };
        weight * f
    }

    /// Every jammer's term at step t (t < T), index (i·N + j)·N + b: what
    /// jammer i adds to node j's load when b is the head — c_t(i, j, b)
    /// under `jsr`, its JSR contribution under the other physics. A node's
    /// reward term is [`node_term`](Self::node_term) of its load.
    pub fn jsr_terms(&self, t: usize) -> &[f64] {
        let size = self.m * self.n * self.n;
        &self.jam[t * size..(t + 1) * size]
    }

    /// The jamming part of r(t, ·, targets, b) (without the switch term):
    /// the same sums, in the same order, as [`reward_targets`](Self::reward_targets).
    pub fn jam_targets(&self, t: usize, targets: &[usize], b: usize) -> f64 {
        if !self.physics().is_additive() {
            return self.node_jam(t, targets.iter().copied(), b);
        }
        let mut r = 0.0;
        for (i, &k) in targets.iter().enumerate() {
            r += self.jam[((t * self.m + i) * self.n + k) * self.n + b];
        }
        r
    }

    /// r(t, h, a, b) of SPEC §1.4 / §1.10 (t < T).
    pub fn reward(&self, t: usize, h: usize, a: usize, b: usize) -> f64 {
        if !self.physics().is_additive() {
            let n = self.n;
            let digits = (0..self.m).scan(a, |rest, _| {
                let d = *rest % n;
                *rest /= n;
                Some(d)
            });
            return self.node_jam(t, digits, b) + self.switch_term(h, b);
        }
        let mut rest = a;
        let mut r = 0.0;
        for i in 0..self.m {
            r += self.jam[((t * self.m + i) * self.n + rest % self.n) * self.n + b];
            rest /= self.n;
        }
        r + self.switch_term(h, b)
    }

    /// d_h(b) = switch_cost·[b ≠ h] + γ·next(b) for every b: the part of a
    /// stage payoff that does not depend on Red's action, given the values
    /// `next` one step later.
    pub fn continuation(&self, h: usize, next: &[f64]) -> Vec<f64> {
        (0..self.n)
            .map(|b| self.switch_term(h, b) + self.gamma() * next[b])
            .collect()
    }

    /// switch_cost·[b ≠ h].
    pub fn switch_term(&self, h: usize, b: usize) -> f64 {
        if b != h {
            self.scenario.params.switch_cost
        } else {
            0.0
        }
    }

    /// Fills `out` (|A|×N) with the jamming part of the reward at step t,
    /// Σ_i c_t(i, a_i, b), i.e. r(t, h, a, b) without the switch term.
    pub fn jam_matrix_into(&self, t: usize, out: &mut Array2<f64>) {
        let (m, n) = (self.m, self.n);
        assert_eq!(out.dim(), (self.actions, n), "jam matrix shape");
        let additive = self.physics().is_additive();
        let base = &self.jam[t * m * n * n..(t + 1) * m * n * n];
        let mut digits = vec![0usize; m];
        for (a, mut row) in out.rows_mut().into_iter().enumerate() {
            if a > 0 {
                // Increment the base-N counter of per-jammer targets.
                for d in digits.iter_mut() {
                    *d += 1;
                    if *d < n {
                        break;
                    }
                    *d = 0;
                }
            }
            for b in 0..n {
                row[b] = if additive {
                    (0..m).map(|i| base[(i * n + digits[i]) * n + b]).sum()
                } else {
                    self.node_jam(t, digits.iter().copied(), b)
                };
            }
        }
    }

    /// The reward matrix r(t, h, ·, ·) as |A|×N.
    pub fn reward_matrix(&self, t: usize, h: usize) -> Array2<f64> {
        let mut g = Array2::zeros((self.actions, self.n));
        self.jam_matrix_into(t, &mut g);
        for mut row in g.rows_mut() {
            for b in 0..self.n {
                row[b] += self.switch_term(h, b);
            }
        }
        g
    }

    /// r(t, h, a, b) for per-jammer targets (jammer 0 first): the same sum,
    /// in the same order, as [`reward`](Self::reward) of the joint index.
    pub fn reward_targets(&self, t: usize, h: usize, targets: &[usize], b: usize) -> f64 {
        self.jam_targets(t, targets, b) + self.switch_term(h, b)
    }

    /// [`step`](Self::step) for per-jammer targets: the transition of a game
    /// of any size (no joint index).
    pub fn step_targets(&self, s: State, targets: &[usize], b: usize) -> Step {
        debug_assert!(s.t < self.steps && targets.len() == self.m && b < self.n);
        self.transition(s, b, self.reward_targets(s.t, s.head, targets, b))
    }

    /// The step from s when Blue picks head b and Red earns `reward`.
    fn transition(&self, s: State, b: usize, reward: f64) -> Step {
        let next = State {
            t: s.t + 1,
            head: b,
        };
        Step {
            reward,
            next,
            done: next.t == self.steps,
        }
    }

    /// One deterministic transition from a non-terminal state.
    pub fn step(&self, s: State, a: usize, b: usize) -> Step {
        debug_assert!(s.t < self.steps && a < self.actions && b < self.n);
        self.transition(s, b, self.reward(s.t, s.head, a, b))
    }

    /// Length of the observation vector: 2(M+N) + N² + M² + 1.
    pub fn obs_dim(&self) -> usize {
        2 * (self.m + self.n) + self.n * self.n + self.m * self.m + 1
    }

    /// Writes the observation of state (t, h) into `out` (len = `obs_dim`),
    /// t ≤ T. Layout, in order:
    /// 1. Red positions at t, jammer 0 first, as (x/15, y) pairs: 2M values;
    /// 2. Blue positions at t, node 0 first, (x/15, y): 2N values;
    /// 3. Blue's connectivity for head h, row-major N×N (star around h);
    /// 4. Red's fixed connectivity, row-major M×M (star around jammer 0);
    /// 5. t/T.
    pub fn observe_into(&self, s: State, out: &mut [f32]) {
        assert_eq!(out.len(), self.obs_dim(), "observation buffer length");
        let mut k = 0;
        let mut push = |v: f64| {
            out[k] = v as f32;
            k += 1;
        };
        for p in self.red_pos[s.t].iter().chain(&self.blue_pos[s.t]) {
            push(p[0] / OBS_X_SCALE_KM);
            push(p[1]);
        }
        for (size, head) in [(self.n, s.head), (self.m, 0)] {
            for j in 0..size {
                for l in 0..size {
                    push(if j != l && (j == head || l == head) {
                        1.0
                    } else {
                        0.0
                    });
                }
            }
        }
        push(s.t as f64 / self.steps as f64);
    }

    /// The observation of state (t, h) as a new vector.
    pub fn observe(&self, s: State) -> Vec<f32> {
        let mut v = vec![0.0; self.obs_dim()];
        self.observe_into(s, &mut v);
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn toy() -> Game {
        Game::from_spec("2v2-toy", &[]).unwrap()
    }

    #[test]
    fn horizons_match_the_spec() {
        for name in ["3v3", "4v4", "5v5"] {
            let g = Game::from_spec(name, &[]).unwrap();
            assert_eq!(g.steps(), 50, "{name}");
        }
        assert_eq!(toy().steps(), 5);
        assert_eq!(Game::from_spec("5v5", &[]).unwrap().num_actions(), 3125);
    }

    #[test]
    fn motion_stops_at_the_end() {
        let g = toy();
        assert_eq!(g.red_positions(0)[1], [0.0, 1.0]);
        let p = g.red_positions(3)[0];
        assert!((p[0] - 0.3).abs() < 1e-12 && p[1] == 0.0);
        assert_eq!(g.red_positions(5)[0], [0.5, 0.0]);
        // Longer steps overshoot the track: the UAV waits at its end.
        let g = Game::from_spec("2v2-toy", &["speed_mps=9".into()]).unwrap();
        assert_eq!(g.steps(), 3); // round(0.5 km / 0.18 km) = 3, and 3·0.18 > 0.5
        assert_eq!(g.blue_positions(3)[1], [2.5, 0.8]);
    }

    #[test]
    fn spec_worked_example_rewards() {
        // SPEC §1.7, r(0, 0, a, b).
        let want = [
            [13.511111, 7.255556],
            [9.719502, 10.339004],
            [10.650934, 11.135202],
            [6.859325, 14.218650],
        ];
        let g = toy();
        let r = g.reward_matrix(0, 0);
        for a in 0..4 {
            for b in 0..2 {
                assert!(
                    (r[[a, b]] - want[a][b]).abs() < 1e-5,
                    "a={a} b={b}: {}",
                    r[[a, b]]
                );
                assert_eq!(r[[a, b]], g.reward(0, 0, a, b));
            }
        }
        // Hand check of one entry: both jam B0, head B0, d^sig_0 = 0.8,
        // d_00 = 3, d_10 = √10: 100·(0.64/9 + 0.64/10) = 13.5111…
        assert!((r[[0, 0]] - 100.0 * (0.64 / 9.0 + 0.064)).abs() < 1e-12);
    }

    #[test]
    fn joint_index_round_trips() {
        let g = Game::from_spec("4v4", &[]).unwrap();
        for a in [0, 1, 5, 77, 255] {
            assert_eq!(g.encode(&g.decode(a)), a);
        }
        assert_eq!(g.decode(1), vec![1, 0, 0, 0]);
        assert_eq!(g.decode(4), vec![0, 1, 0, 0]);
    }

    #[test]
    fn transition_and_observation() {
        let g = Game::from_spec("3v3", &[]).unwrap();
        let st = g.step(State { t: 49, head: 0 }, 0, 2);
        assert_eq!(st.next, State { t: 50, head: 2 });
        assert!(st.done);
        let o = g.observe(State { t: 25, head: 1 });
        assert_eq!(o.len(), 31);
        assert!((o[0] - 2.5 / 15.0).abs() < 1e-6);
        // Blue star around node 1: row 0 = [0,1,0], row 1 = [1,0,1].
        assert_eq!(&o[12..18], &[0.0, 1.0, 0.0, 1.0, 0.0, 1.0]);
        assert_eq!(o[30], 0.5);
    }
}
