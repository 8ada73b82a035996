//! The three learners of SPEC §3 behind one interface, and the run pipeline
//! that trains one of them, judges it against the exact equilibrium and
//! collects everything the store keeps (SPEC §4).
//!
//! - [`maql`]: tabular minimax-Q (SPEC §3.1);
//! - [`m2dqn`]: minimax DQN with one LP per target (SPEC §3.2, paper Alg. 1);
//! - [`m2ac`]: minimax actor–critic, one thread per Blue action (SPEC §3.3,
//!   paper Alg. 2);
//! - [`replay`]: the uniform replay buffer both deep learners use;
//! - [`oracle`]: a player of the exact equilibrium, the pipeline's yardstick.
//!
//! Division of labour (argmin's solver / executor / observer split): a
//! learner only knows how to train and decide. It reports metrics through an
//! [`Observer`] and calls [`TrainContext::checkpoint`] at its evaluation
//! points; [`run`] drives the whole pipeline and returns a [`RunOutput`] that
//! the caller (the `run` command or the sweep) decides how to store.
//!
//! **Views.** Every learner exposes one or more *views*: a Red policy, the
//! Blue policy it was trained against, and the value it predicts. M2AC has N
//! views (thread n: actor π_n, Blue always plays n, critic V_n); the LP
//! learners have one (Red's LP strategy x of Q(s), Blue's dual strategy y,
//! val Q(s)). Training curves, the heatmap, the forecast and the decision
//! returns are all computed from views, the same way for every learner.
//!
//! **Evaluation is exact.** "Evaluation return" is J(greedy Red of the view,
//! Blue of the view) from s_0 by exact backward recursion (SPEC §1.6), not a
//! noisy rollout; exploitability and J against the equilibrium Blue likewise.
//! Evaluation time is excluded from the training time (SPEC §4).

pub mod m2ac;
pub mod m2dqn;
pub mod maql;
pub mod oracle;
pub mod replay;

use std::fmt;
use std::str::FromStr;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

use crate::config::GameParams;
use crate::error::{Error, Result};
use crate::exact::{self, Equilibrium, PolicyTable};
use crate::game::{Game, Scenario, State};
use crate::lp::{Backend, LpMethod};

pub use m2ac::M2acConfig;
pub use m2dqn::{M2dqnConfig, QHeadKind};
pub use maql::MaqlConfig;
pub use oracle::EquilibriumPlayer;

/// The random-number generator every learner uses.
pub type Rng64 = Xoshiro256PlusPlus;

/// A named random stream derived from the run's seed: the same (seed, name)
/// always gives the same stream, and different names give independent ones
/// (FNV-1a of the name, mixed with the seed by SplitMix64 inside
/// `seed_from_u64`). Never seed from time or the OS.
pub fn rng_stream(seed: u64, name: &str) -> Rng64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for byte in name.bytes() {
        h ^= u64::from(byte);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    Rng64::seed_from_u64(seed ^ h.rotate_left(17))
}

/// Samples an index from a probability vector (the last index absorbs
/// rounding).
pub fn sample_index<R: Rng + ?Sized>(probs: &[f64], rng: &mut R) -> usize {
    let u: f64 = rng.random();
    let mut acc = 0.0;
    for (i, p) in probs.iter().enumerate() {
        acc += p;
        if u < acc {
            return i;
        }
    }
    probs.len() - 1
}

/// Index of the largest entry; ties go to the lowest index.
pub fn argmax(v: &[f64]) -> usize {
    let mut best = 0;
    for (i, &x) in v.iter().enumerate() {
        if x > v[best] {
            best = i;
        }
    }
    best
}

/// The start of a training episode (SPEC §3): with exploring starts a
/// uniformly random (t0, h), else s_0.
pub fn start_state<R: Rng + ?Sized>(game: &Game, exploring_starts: bool, rng: &mut R) -> State {
    if exploring_starts {
        State {
            t: rng.random_range(0..game.steps()),
            head: rng.random_range(0..game.blue_count()),
        }
    } else {
        game.initial_state()
    }
}

/// Which learner a run trains (config key `algorithm`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Algorithm {
    /// Minimax actor–critic (the paper's method; no LP).
    #[default]
    M2ac,
    /// Minimax DQN, LP in the loop.
    M2dqn,
    /// Tabular minimax-Q, LP in the loop.
    Maql,
}

impl Algorithm {
    /// Every algorithm, in config order.
    pub const ALL: [Algorithm; 3] = [Algorithm::M2ac, Algorithm::M2dqn, Algorithm::Maql];

    /// The config spelling.
    pub fn as_str(&self) -> &'static str {
        match self {
            Algorithm::M2ac => "m2ac",
            Algorithm::M2dqn => "m2dqn",
            Algorithm::Maql => "maql",
        }
    }

    /// True for the learners that solve LPs while training and deciding;
    /// config key `lp` only matters for them.
    pub fn uses_lp(&self) -> bool {
        !matches!(self, Algorithm::M2ac)
    }
}

impl fmt::Display for Algorithm {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for Algorithm {
    type Err = String;

    fn from_str(s: &str) -> std::result::Result<Self, Self::Err> {
        Algorithm::ALL
            .into_iter()
            .find(|a| a.as_str() == s)
            .ok_or_else(|| {
                format!("unknown algorithm {s:?}: expected one of \"m2ac\", \"m2dqn\", \"maql\"")
            })
    }
}

/// How a run is judged (not part of training).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EvalConfig {
    /// Number of evaluation checkpoints spread evenly over training (the
    /// last one is at the end). Each records the exact evaluation return per
    /// view, the value estimate at s_0 and the exact exploitability.
    pub checkpoints: usize,
    /// Timed evaluation episodes for decision latency, after one warm-up
    /// episode; every decision of every episode is one latency sample.
    pub latency_episodes: usize,
    /// Sampled episodes per view for the critic-forecast figure (error bars).
    pub forecast_episodes: usize,
}

impl Default for EvalConfig {
    fn default() -> Self {
        EvalConfig {
            checkpoints: 20,
            latency_episodes: 20,
            forecast_episodes: 20,
        }
    }
}

impl EvalConfig {
    fn validate(&self, origin: &str) -> Result<()> {
        for (key, v) in [
            ("checkpoints", self.checkpoints),
            ("latency_episodes", self.latency_episodes),
            ("forecast_episodes", self.forecast_episodes),
        ] {
            if v == 0 {
                return Err(Error::input(
                    format!("{origin}: key `eval.{key}`"),
                    "must be at least 1",
                ));
            }
        }
        Ok(())
    }
}

/// One run's configuration: every key of SPEC §1–§3. All keys have
/// defaults; unknown keys are errors.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RunConfig {
    /// A built-in scenario name or a scenario TOML file.
    pub scenario: String,
    pub algorithm: Algorithm,
    /// LP method for MAQL and M2DQN (ignored by M2AC).
    pub lp: LpMethod,
    /// The run's one seed; every random stream derives from it by name.
    pub seed: u64,
    /// SPEC §3: training episodes start at a uniformly random (t0, h);
    /// evaluation always starts at s_0.
    pub exploring_starts: bool,
    /// Game parameters overriding the scenario's (keys of SPEC §1.2–1.4).
    pub params: toml::Table,
    pub eval: EvalConfig,
    pub maql: MaqlConfig,
    pub m2dqn: M2dqnConfig,
    pub m2ac: M2acConfig,
}

impl Default for RunConfig {
    fn default() -> Self {
        RunConfig {
            scenario: "3v3".into(),
            algorithm: Algorithm::M2ac,
            lp: LpMethod::Ds,
            seed: 1,
            exploring_starts: true,
            params: toml::Table::new(),
            eval: EvalConfig::default(),
            maql: MaqlConfig::default(),
            m2dqn: M2dqnConfig::default(),
            m2ac: M2acConfig::default(),
        }
    }
}

/// A game parameter's config spelling, if `key` is one (`w_member`).
fn is_game_param(key: &str) -> bool {
    crate::config::GAME_PARAM_KEYS
        .iter()
        .any(|(k, _)| *k == key)
}

/// Reads `value` as a TOML value (`0.5`, `"ds"`, `[64, 64]`, `true`); a bare
/// word that is not TOML is taken as a string (`algorithm=maql`).
pub fn parse_toml_value(value: &str) -> toml::Value {
    match toml::from_str::<toml::Table>(&format!("v = {value}")) {
        Ok(mut t) => t.remove("v").unwrap_or(toml::Value::String(value.into())),
        Err(_) => toml::Value::String(value.into()),
    }
}

/// Sets a dotted `key` (`m2ac.tau`, `eval.checkpoints`; a bare game
/// parameter such as `w_member` means `params.w_member`) in a config table.
pub fn set_dotted(table: &mut toml::Table, key: &str, value: toml::Value) -> Result<()> {
    let path: Vec<&str> = if is_game_param(key) {
        vec!["params", key]
    } else {
        key.split('.').collect()
    };
    let mut t = table;
    for (i, part) in path.iter().enumerate() {
        if part.is_empty() {
            return Err(Error::input(format!("key `{key}`"), "empty key segment"));
        }
        if i + 1 == path.len() {
            t.insert(part.to_string(), value);
            return Ok(());
        }
        let entry = t
            .entry(part.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        t = entry.as_table_mut().ok_or_else(|| {
            Error::input(format!("key `{key}`"), format!("`{part}` is not a table"))
        })?;
    }
    Ok(())
}

impl RunConfig {
    /// Parses a config table; `origin` names its file for errors.
    pub fn from_table(table: toml::Table, origin: &str) -> Result<RunConfig> {
        let text = toml::to_string(&table)
            .map_err(|e| Error::input(origin, format!("cannot represent config: {e}")))?;
        toml::from_str(&text)
            .map_err(|e| Error::input(origin, crate::config::toml_error_paragraph(&e, &text)))
    }

    /// As a TOML table (every key, defaults filled in).
    pub fn to_table(&self) -> toml::Table {
        toml::Table::try_from(self).expect("RunConfig is always representable as TOML")
    }

    /// Applies `key=value` overrides (`--set`), in order.
    pub fn with_overrides(&self, overrides: &[String]) -> Result<RunConfig> {
        let mut table = self.to_table();
        for o in overrides {
            let origin = format!("--set {o}");
            let (key, value) = o.split_once('=').ok_or_else(|| {
                Error::input(&origin, "expected key=value, e.g. --set m2ac.episodes=100")
            })?;
            set_dotted(&mut table, key.trim(), parse_toml_value(value.trim()))
                .map_err(|e| Error::input(&origin, e.to_string()))?;
            RunConfig::from_table(table.clone(), &origin)?;
        }
        RunConfig::from_table(table, "--set")
    }

    /// Builds the game and checks every value, naming `origin` (a file or
    /// flag) and the key in errors.
    pub fn resolve(&self, origin: &str) -> Result<ResolvedRun> {
        let mut scenario = Scenario::load(&self.scenario)
            .map_err(|e| Error::input(format!("{origin}: key `scenario`"), e.to_string()))?;
        for (key, value) in &self.params {
            if !is_game_param(key) {
                return Err(Error::input(
                    format!("{origin}: key `params.{key}`"),
                    format!(
                        "unknown game parameter; valid keys are {}",
                        crate::config::game_param_key_list()
                    ),
                ));
            }
            scenario
                .params
                .apply_override(&format!("{key}={value}"))
                .map_err(|e| {
                    Error::input(format!("{origin}: key `params.{key}`"), e.to_string())
                })?;
        }
        scenario
            .params
            .validate(scenario.blue_count(), &format!("{origin} [params]"))?;
        self.eval.validate(origin)?;
        match self.algorithm {
            Algorithm::Maql => self.maql.validate(&format!("{origin} [maql]"))?,
            Algorithm::M2dqn => self.m2dqn.validate(&format!("{origin} [m2dqn]"))?,
            Algorithm::M2ac => self.m2ac.validate(&format!("{origin} [m2ac]"))?,
        }
        let game = Game::new(scenario)?;
        Ok(ResolvedRun {
            config: self.clone(),
            game,
        })
    }
}

/// A checked run: its config and the game it plays.
#[derive(Debug, Clone)]
pub struct ResolvedRun {
    pub config: RunConfig,
    pub game: Game,
}

impl ResolvedRun {
    /// The LP method the learner uses (None for M2AC).
    pub fn lp_method(&self) -> Option<LpMethod> {
        self.config.algorithm.uses_lp().then_some(self.config.lp)
    }

    /// The fully resolved configuration as TOML: the scenario's data and
    /// every game parameter written out, and only the chosen learner's
    /// table (so changing another learner's keys does not change this run).
    /// Written beside the run's results; its hash is part of the run id.
    pub fn resolved_toml(&self) -> String {
        let c = &self.config;
        let mut t = toml::Table::new();
        t.insert("scenario".into(), self.game.name().to_string().into());
        t.insert("algorithm".into(), c.algorithm.as_str().into());
        if let Some(lp) = self.lp_method() {
            t.insert("lp".into(), lp.as_str().into());
        }
        t.insert("seed".into(), toml::Value::Integer(c.seed as i64));
        t.insert("exploring_starts".into(), c.exploring_starts.into());
        let table_of = |v: &dyn erased::AsToml| v.as_toml();
        t.insert("eval".into(), table_of(&c.eval));
        let learner = match c.algorithm {
            Algorithm::Maql => table_of(&c.maql),
            Algorithm::M2dqn => table_of(&c.m2dqn),
            Algorithm::M2ac => table_of(&c.m2ac),
        };
        t.insert(c.algorithm.as_str().into(), learner);
        let params: &GameParams = self.game.params();
        t.insert("params".into(), table_of(params));
        let mut scenario = toml::Table::try_from(self.game.scenario())
            .expect("a scenario is representable as TOML");
        scenario.remove("params");
        t.insert("scenario_data".into(), toml::Value::Table(scenario));
        toml::to_string(&t).expect("a TOML table always serialises")
    }
}

mod erased {
    /// Serialises any config section to a TOML value.
    pub trait AsToml {
        fn as_toml(&self) -> toml::Value;
    }
    impl<T: serde::Serialize> AsToml for T {
        fn as_toml(&self) -> toml::Value {
            toml::Value::try_from(self).expect("config sections are representable as TOML")
        }
    }
}

// ---------------------------------------------------------------------------
// Observer and training context
// ---------------------------------------------------------------------------

/// Where learners report. Methods take `&self` so M2AC's parallel threads
/// can report; the order of records is not part of the contract (the store
/// sorts them), only their content.
pub trait Observer: Sync {
    /// One curve point: `metric` at `episode` (episodes done so far, per
    /// thread for M2AC), for `thread` (an M2AC thread / Blue action) or the
    /// learner as a whole (None).
    fn record(&self, episode: usize, thread: Option<usize>, metric: &str, value: f64);
    /// `episodes` more training episodes finished (progress bars).
    fn advance(&self, _episodes: usize) {}
    /// The total number of training episodes of this run (all threads).
    fn set_total(&self, _episodes: usize) {}
}

/// An observer that drops everything.
pub struct NullObserver;
impl Observer for NullObserver {
    fn record(&self, _: usize, _: Option<usize>, _: &str, _: f64) {}
}

/// One recorded curve point.
#[derive(Debug, Clone, PartialEq)]
pub struct CurvePoint {
    pub episode: usize,
    pub thread: Option<usize>,
    pub metric: String,
    pub value: f64,
}

/// An observer that keeps every point and forwards progress to another.
pub struct Recorder<'a> {
    points: Mutex<Vec<CurvePoint>>,
    forward: &'a dyn Observer,
}

impl<'a> Recorder<'a> {
    pub fn new(forward: &'a dyn Observer) -> Self {
        Recorder {
            points: Mutex::new(Vec::new()),
            forward,
        }
    }
    /// The points in a canonical order (metric, thread, episode).
    pub fn into_points(self) -> Vec<CurvePoint> {
        let mut p = self.points.into_inner().unwrap_or_else(|e| e.into_inner());
        p.sort_by(|a, b| (&a.metric, a.thread, a.episode).cmp(&(&b.metric, b.thread, b.episode)));
        p
    }
}

impl Observer for Recorder<'_> {
    fn record(&self, episode: usize, thread: Option<usize>, metric: &str, value: f64) {
        self.points
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push(CurvePoint {
                episode,
                thread,
                metric: metric.to_string(),
                value,
            });
        self.forward.record(episode, thread, metric, value);
    }
    fn advance(&self, episodes: usize) {
        self.forward.advance(episodes);
    }
    fn set_total(&self, episodes: usize) {
        self.forward.set_total(episodes);
    }
}

/// Metric names every learner shares (curves table, column `metric`).
pub mod metric {
    /// Exact J(greedy Red of the view, Blue of the view) from s_0.
    pub const EVAL_RETURN: &str = "eval_return";
    /// The view's value prediction at s_0 (M2AC: critic V_n(s_0)).
    pub const VIEW_VALUE_S0: &str = "view_value_s0";
    /// The value the decision rule promises at s_0.
    pub const VALUE_ESTIMATE_S0: &str = "value_estimate_s0";
    /// Exact exploitability of Red's decision policy (SPEC §1.6).
    pub const EXPLOITABILITY: &str = "exploitability";
    /// Exact J(decision policy, equilibrium Blue) from s_0.
    pub const J_VS_MPE_BLUE: &str = "j_vs_mpe_blue";
    /// Mean losses over the episodes since the previous checkpoint.
    pub const ACTOR_LOSS: &str = "actor_loss";
    pub const CRITIC_LOSS: &str = "critic_loss";
    pub const Q_LOSS: &str = "q_loss";
    /// Current exploration rate.
    pub const EPSILON: &str = "epsilon";
}

/// What a learner sees while training.
pub struct TrainContext<'a> {
    pub game: &'a Game,
    /// Ground truth, for the checkpoints only — learners never look at it.
    equilibrium: &'a Equilibrium,
    /// Backend of the run's LP method (what MAQL/M2DQN must use).
    pub backend: Backend,
    pub seed: u64,
    pub exploring_starts: bool,
    pub observer: &'a dyn Observer,
    checkpoints: usize,
    train_time: Duration,
    env_steps: u64,
}

impl<'a> TrainContext<'a> {
    /// A context for training on `game`; `equilibrium` is used only by
    /// [`checkpoint`](Self::checkpoint), `checkpoints` is how many there are.
    pub fn new(
        game: &'a Game,
        equilibrium: &'a Equilibrium,
        backend: Backend,
        seed: u64,
        exploring_starts: bool,
        observer: &'a dyn Observer,
        checkpoints: usize,
    ) -> Self {
        TrainContext {
            game,
            equilibrium,
            backend,
            seed,
            exploring_starts,
            observer,
            checkpoints,
            train_time: Duration::ZERO,
            env_steps: 0,
        }
    }

    /// Training wall time so far (excludes checkpoints).
    pub fn train_time(&self) -> Duration {
        self.train_time
    }

    /// Environment steps counted so far.
    pub fn env_steps(&self) -> u64 {
        self.env_steps
    }

    /// Runs `f` as training work: its wall time counts as training time.
    pub fn time<R>(&mut self, f: impl FnOnce() -> R) -> R {
        let start = Instant::now();
        let out = f();
        self.train_time += start.elapsed();
        out
    }

    /// Counts environment steps taken in training (for throughput).
    pub fn add_env_steps(&mut self, steps: u64) {
        self.env_steps += steps;
    }

    /// The episode counts (1-based, increasing, last = `episodes`) after
    /// which a learner training for `episodes` episodes must call
    /// [`checkpoint`](Self::checkpoint).
    pub fn checkpoint_episodes(&self, episodes: usize) -> Vec<usize> {
        let k = self.checkpoints.min(episodes).max(1);
        let mut v: Vec<usize> = (1..=k).map(|i| (i * episodes).div_ceil(k)).collect();
        v.dedup();
        v
    }

    /// The start of a training episode: s_0, or with exploring starts a
    /// uniformly random (t0, h).
    pub fn start_state<R: Rng + ?Sized>(&self, rng: &mut R) -> State {
        start_state(self.game, self.exploring_starts, rng)
    }

    /// Evaluates the learner exactly after `episode` episodes (per thread
    /// for M2AC) and records the checkpoint metrics. Not training time.
    pub fn checkpoint(&mut self, episode: usize, learner: &mut dyn Learner) -> Result<()> {
        let game = self.game;
        let s0 = game.initial_state();
        for k in 0..learner.views() {
            let thread = learner.view_thread(k);
            let (red, blue) = view_tables(game, learner, k)?;
            let greedy = greedy_table(game, &red)?;
            let j = exact::evaluate(game, &greedy, &blue)?;
            self.observer
                .record(episode, thread, metric::EVAL_RETURN, j[[s0.t, s0.head]]);
            let v = learner.view(k, s0)?.value;
            self.observer
                .record(episode, thread, metric::VIEW_VALUE_S0, v);
        }
        let judged = judge(game, self.equilibrium, learner)?;
        self.observer.record(
            episode,
            None,
            metric::VALUE_ESTIMATE_S0,
            judged.value_estimate_s0,
        );
        self.observer
            .record(episode, None, metric::EXPLOITABILITY, judged.exploitability);
        self.observer
            .record(episode, None, metric::J_VS_MPE_BLUE, judged.j_vs_mpe_blue);
        Ok(())
    }
}

// ---------------------------------------------------------------------------
// The learner interface
// ---------------------------------------------------------------------------

/// A view's strategies and prediction at one state.
#[derive(Debug, Clone, PartialEq)]
pub struct ViewAt {
    /// Red's distribution over the |A| joint actions.
    pub red: Vec<f64>,
    /// Blue's distribution over its N actions.
    pub blue: Vec<f64>,
    /// The view's value prediction at the state.
    pub value: f64,
}

/// What the decision rule does at a state.
#[derive(Debug, Clone, PartialEq)]
pub struct Decision {
    /// Red's decision distribution over the |A| joint actions.
    pub red: Vec<f64>,
    /// The value the rule promises (M2AC: min_n V_n(s); LP learners: val Q(s)).
    pub value: f64,
    /// The view the decision came from (M2AC: argmin thread; else 0).
    pub view: usize,
}

/// A trained (or training) learner, as the pipeline sees it.
pub trait Learner: Send {
    fn algorithm(&self) -> Algorithm;
    /// Number of views (M2AC: N; LP learners: 1).
    fn views(&self) -> usize;
    /// The M2AC thread (= Blue action) of view k; None for the LP learners.
    fn view_thread(&self, k: usize) -> Option<usize>;
    /// View k at state s (t < T).
    fn view(&mut self, k: usize, s: State) -> Result<ViewAt>;
    /// The decision rule at s, as a distribution.
    fn decision(&mut self, s: State) -> Result<Decision>;
    /// One decision: Red's joint action sampled from the decision rule. The
    /// fast path whose wall time is the decision latency.
    fn decide(&mut self, s: State, rng: &mut Rng64) -> Result<usize>;
    /// The most probable joint action of the decision rule.
    fn decide_greedy(&mut self, s: State) -> Result<usize>;
    /// The value the decision rule promises at s.
    fn value_estimate(&mut self, s: State) -> Result<f64> {
        Ok(self.decision(s)?.value)
    }
}

/// Red's and Blue's policy tables of view k.
pub fn view_tables(
    game: &Game,
    learner: &mut dyn Learner,
    k: usize,
) -> Result<(PolicyTable, PolicyTable)> {
    let mut red = Vec::with_capacity(game.steps() * game.blue_count());
    let mut blue = Vec::with_capacity(red.capacity());
    for t in 0..game.steps() {
        for head in 0..game.blue_count() {
            let v = learner.view(k, State { t, head })?;
            red.push(v.red);
            blue.push(v.blue);
        }
    }
    let n = game.blue_count();
    let at = |s: State| s.t * n + s.head;
    Ok((
        PolicyTable::red_from_fn(game, |s| red[at(s)].clone())?,
        PolicyTable::blue_from_fn(game, |s| blue[at(s)].clone())?,
    ))
}

/// The table of Red's decision policy.
pub fn decision_table(game: &Game, learner: &mut dyn Learner) -> Result<PolicyTable> {
    let mut red = Vec::with_capacity(game.steps() * game.blue_count());
    for t in 0..game.steps() {
        for head in 0..game.blue_count() {
            red.push(learner.decision(State { t, head })?.red);
        }
    }
    let n = game.blue_count();
    PolicyTable::red_from_fn(game, |s| red[s.t * n + s.head].clone())
}

/// The deterministic policy playing the most probable action of `table`.
pub fn greedy_table(game: &Game, table: &PolicyTable) -> Result<PolicyTable> {
    if table.width() == game.num_actions() {
        PolicyTable::red_pure(game, |s| argmax(table.at(s)))
    } else {
        PolicyTable::blue_pure(game, |s| argmax(table.at(s)))
    }
}

/// The exact judgement of a learner's decision policy.
#[derive(Debug, Clone, PartialEq)]
pub struct Judgement {
    pub value_estimate_s0: f64,
    pub exploitability: f64,
    pub j_vs_mpe_blue: f64,
    pub decision_table: PolicyTable,
}

/// Judges the decision policy against the equilibrium (SPEC §1.6).
pub fn judge(game: &Game, eq: &Equilibrium, learner: &mut dyn Learner) -> Result<Judgement> {
    let s0 = game.initial_state();
    let table = decision_table(game, learner)?;
    let exploitability = exact::red_exploitability(game, eq, &table)?;
    let j = exact::evaluate(game, &table, &eq.blue)?;
    Ok(Judgement {
        value_estimate_s0: learner.value_estimate(s0)?,
        exploitability,
        j_vs_mpe_blue: j[[s0.t, s0.head]],
        decision_table: table,
    })
}

/// Trains the configured learner. Each learner's `train` has this shape.
fn train(resolved: &ResolvedRun, ctx: &mut TrainContext) -> Result<Box<dyn Learner>> {
    let c = &resolved.config;
    Ok(match c.algorithm {
        Algorithm::Maql => maql::train(&c.maql, ctx)?,
        Algorithm::M2dqn => m2dqn::train(&c.m2dqn, ctx)?,
        Algorithm::M2ac => m2ac::train(&c.m2ac, ctx)?,
    })
}

// ---------------------------------------------------------------------------
// The run pipeline and what it returns
// ---------------------------------------------------------------------------

/// The one-row summary of a run (the `runs` table and `uavcj run --json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunSummary {
    pub scenario: String,
    pub algorithm: Algorithm,
    /// "ds"/"ipm" for the LP learners, "none" for M2AC.
    pub lp_method: String,
    /// The LP backend the learner ran ("none" for M2AC).
    pub lp_solver: String,
    /// The LP backend of the exact ground truth.
    pub exact_lp_solver: String,
    pub seed: u64,
    /// Training episodes (M2AC: per thread).
    pub episodes: usize,
    /// Environment steps taken in training (all threads).
    pub env_steps: u64,
    pub train_seconds: f64,
    pub value_estimate_s0: f64,
    /// V*_0(s_0).
    pub exact_value_s0: f64,
    pub j_vs_mpe_blue: f64,
    pub exploitability: f64,
    pub decision_latency_mean_us: f64,
    pub decision_latency_std_us: f64,
    pub decision_latency_p50_us: f64,
    pub decision_latency_p99_us: f64,
    /// M2AC: each thread's critic at s_0; empty otherwise.
    pub thread_values_s0: Vec<f64>,
    /// M2AC: exact value at s_0 of Red's best response to constant Blue n.
    pub thread_br_values_s0: Vec<f64>,
    /// M2AC: the thread the decision rule picks at s_0.
    pub decided_thread_s0: Option<usize>,
}

impl RunSummary {
    /// The summary with its wall-clock fields zeroed: what must be identical
    /// between two runs of the same config and seed (SPEC: timings aside).
    pub fn without_timings(&self) -> RunSummary {
        RunSummary {
            train_seconds: 0.0,
            decision_latency_mean_us: 0.0,
            decision_latency_std_us: 0.0,
            decision_latency_p50_us: 0.0,
            decision_latency_p99_us: 0.0,
            ..self.clone()
        }
    }
}

/// One heatmap cell (paper Fig. 4): P(jammer i targets Blue node j) at s_0
/// in view `thread` (M2AC thread n; None for an LP learner's strategy).
#[derive(Debug, Clone, PartialEq)]
pub struct PolicyCell {
    pub thread: Option<usize>,
    pub jammer: usize,
    pub target: usize,
    pub prob: f64,
}

/// One step of the forecast figure (paper Fig. 6) for one view.
#[derive(Debug, Clone, PartialEq)]
pub struct ForecastRow {
    pub thread: Option<usize>,
    pub step: usize,
    /// Mean over the sampled episodes of the view's prediction at s_t.
    pub forecast: f64,
    /// Mean and std over the episodes of the sampled discounted return-to-go.
    pub actual_mean: f64,
    pub actual_std: f64,
    /// Mean over the episodes of the exact expected return-to-go at s_t.
    pub exact: f64,
    pub episodes: usize,
}

/// One step's expected reward (paper Figs. 7–8) of one series.
#[derive(Debug, Clone, PartialEq)]
pub struct DecisionReward {
    /// `thread-n` (M2AC actor n against Blue n), `lp-policy` (an LP
    /// learner's x against its own y), `decision-vs-mpe` (Red's decision
    /// policy against the equilibrium Blue), `mpe` (exact equilibrium).
    pub series: String,
    pub thread: Option<usize>,
    pub step: usize,
    pub reward: f64,
}

/// Everything one run produces.
#[derive(Debug, Clone)]
pub struct RunOutput {
    pub summary: RunSummary,
    pub curves: Vec<CurvePoint>,
    /// Every decision-latency sample, microseconds.
    pub latencies_us: Vec<f64>,
    pub policy: Vec<PolicyCell>,
    pub forecast: Vec<ForecastRow>,
    pub decision_rewards: Vec<DecisionReward>,
}

/// Trains, evaluates and collects one run. `observer` sees every curve
/// point and the progress as they happen.
pub fn run(resolved: &ResolvedRun, observer: &dyn Observer) -> Result<RunOutput> {
    run_with(resolved, observer, |ctx| train(resolved, ctx))
}

/// [`run`] with any training function in place of the configured learner
/// (tests drive the pipeline with a learner whose answers are known).
pub fn run_with(
    resolved: &ResolvedRun,
    observer: &dyn Observer,
    train: impl FnOnce(&mut TrainContext) -> Result<Box<dyn Learner>>,
) -> Result<RunOutput> {
    let game = &resolved.game;
    let c = &resolved.config;
    let backend = Backend::for_method(c.lp);
    let eq = exact::solve_equilibrium(game, backend)?;
    let recorder = Recorder::new(observer);
    let mut ctx = TrainContext::new(
        game,
        &eq,
        backend,
        c.seed,
        c.exploring_starts,
        &recorder,
        c.eval.checkpoints,
    );
    let mut learner = train(&mut ctx)?;
    let (train_time, env_steps) = (ctx.train_time, ctx.env_steps);
    let learner = learner.as_mut();
    let s0 = game.initial_state();

    let judged = judge(game, &eq, learner)?;
    let mut latencies_us = measure_latency(game, &eq, learner, c)?;
    let stats = LatencyStats::of(&mut latencies_us);
    latencies_us.sort_by(f64::total_cmp);

    let mut thread_values_s0 = Vec::new();
    let mut thread_br_values_s0 = Vec::new();
    let mut decided_thread_s0 = None;
    if c.algorithm == Algorithm::M2ac {
        for k in 0..learner.views() {
            thread_values_s0.push(learner.view(k, s0)?.value);
            let n = learner.view_thread(k).unwrap_or(k);
            let blue = PolicyTable::blue_pure(game, |_| n)?;
            let (br, _) = exact::red_best_response(game, &blue)?;
            thread_br_values_s0.push(br[[s0.t, s0.head]]);
        }
        decided_thread_s0 = learner.decision(s0)?.view.into();
    }

    let policy = heatmap(game, learner)?;
    let forecast = forecast(game, learner, c)?;
    let decision_rewards = decision_rewards(game, &eq, learner, &judged.decision_table)?;

    let summary = RunSummary {
        scenario: game.name().to_string(),
        algorithm: c.algorithm,
        lp_method: resolved
            .lp_method()
            .map_or("none".into(), |m| m.as_str().into()),
        lp_solver: if c.algorithm.uses_lp() {
            backend.name().into()
        } else {
            "none".into()
        },
        exact_lp_solver: eq.lp_solver.into(),
        seed: c.seed,
        episodes: match c.algorithm {
            Algorithm::Maql => c.maql.episodes,
            Algorithm::M2dqn => c.m2dqn.episodes,
            Algorithm::M2ac => c.m2ac.episodes,
        },
        env_steps,
        train_seconds: train_time.as_secs_f64(),
        value_estimate_s0: judged.value_estimate_s0,
        exact_value_s0: eq.value(s0),
        j_vs_mpe_blue: judged.j_vs_mpe_blue,
        exploitability: judged.exploitability,
        decision_latency_mean_us: stats.mean,
        decision_latency_std_us: stats.std,
        decision_latency_p50_us: stats.p50,
        decision_latency_p99_us: stats.p99,
        thread_values_s0,
        thread_br_values_s0,
        decided_thread_s0,
    };
    Ok(RunOutput {
        summary,
        curves: recorder.into_points(),
        latencies_us,
        policy,
        forecast,
        decision_rewards,
    })
}

/// Mean, standard deviation and percentiles of latency samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LatencyStats {
    pub mean: f64,
    pub std: f64,
    pub p50: f64,
    pub p99: f64,
}

impl LatencyStats {
    /// Statistics of `samples` (sorted in place). Percentiles by the
    /// nearest-rank method.
    pub fn of(samples: &mut [f64]) -> LatencyStats {
        samples.sort_by(f64::total_cmp);
        let n = samples.len().max(1) as f64;
        let mean = samples.iter().sum::<f64>() / n;
        let var = samples.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
        let rank = |q: f64| {
            if samples.is_empty() {
                f64::NAN
            } else {
                let r = ((q * samples.len() as f64).ceil() as usize).clamp(1, samples.len());
                samples[r - 1]
            }
        };
        LatencyStats {
            mean,
            std: var.sqrt(),
            p50: rank(0.5),
            p99: rank(0.99),
        }
    }
}

/// Decision latency (SPEC §4): every decision of `latency_episodes`
/// evaluation episodes from s_0 after one warm-up episode; Blue plays its
/// equilibrium strategy (sampled), so the states are those of real play.
fn measure_latency(
    game: &Game,
    eq: &Equilibrium,
    learner: &mut dyn Learner,
    c: &RunConfig,
) -> Result<Vec<f64>> {
    let mut rng = rng_stream(c.seed, "latency");
    let mut samples = Vec::with_capacity(c.eval.latency_episodes * game.steps());
    for episode in 0..=c.eval.latency_episodes {
        let mut s = game.initial_state();
        while s.t < game.steps() {
            let start = Instant::now();
            let a = learner.decide(s, &mut rng)?;
            let elapsed = start.elapsed();
            if episode > 0 {
                samples.push(elapsed.as_secs_f64() * 1e6);
            }
            let b = sample_index(eq.blue.at(s), &mut rng);
            s = game.step(s, a, b).next;
        }
    }
    Ok(samples)
}

/// Per view: each jammer's target marginals at s_0 (paper Fig. 4).
fn heatmap(game: &Game, learner: &mut dyn Learner) -> Result<Vec<PolicyCell>> {
    let s0 = game.initial_state();
    let (m, n) = (game.red_count(), game.blue_count());
    let mut cells = Vec::new();
    for k in 0..learner.views() {
        let thread = learner.view_thread(k);
        let red = learner.view(k, s0)?.red;
        let mut marg = vec![0.0; m * n];
        for (a, p) in red.iter().enumerate() {
            for (i, target) in game.decode(a).into_iter().enumerate() {
                marg[i * n + target] += p;
            }
        }
        for i in 0..m {
            for j in 0..n {
                cells.push(PolicyCell {
                    thread,
                    jammer: i,
                    target: j,
                    prob: marg[i * n + j],
                });
            }
        }
    }
    Ok(cells)
}

/// Per view: forecast vs actual discounted return-to-go along sampled
/// episodes from s_0 (paper Fig. 6).
fn forecast(game: &Game, learner: &mut dyn Learner, c: &RunConfig) -> Result<Vec<ForecastRow>> {
    let steps = game.steps();
    let episodes = c.eval.forecast_episodes;
    let mut rows = Vec::new();
    for k in 0..learner.views() {
        let thread = learner.view_thread(k);
        let (red, blue) = view_tables(game, learner, k)?;
        let exact_j = exact::evaluate(game, &red, &blue)?;
        let mut rng = rng_stream(c.seed, &format!("forecast/{k}"));
        // [episode][step] → (prediction, reward, exact)
        let mut pred = vec![vec![0.0; steps]; episodes];
        let mut reward = vec![vec![0.0; steps]; episodes];
        let mut exact_v = vec![vec![0.0; steps]; episodes];
        for e in 0..episodes {
            let mut s = game.initial_state();
            while s.t < steps {
                let t = s.t;
                pred[e][t] = learner.view(k, s)?.value;
                exact_v[e][t] = exact_j[[s.t, s.head]];
                let a = sample_index(red.at(s), &mut rng);
                let b = sample_index(blue.at(s), &mut rng);
                let st = game.step(s, a, b);
                reward[e][t] = st.reward;
                s = st.next;
            }
        }
        let gamma = game.gamma();
        let mut to_go = vec![vec![0.0; steps]; episodes];
        for e in 0..episodes {
            let mut g = 0.0;
            for t in (0..steps).rev() {
                g = reward[e][t] + gamma * g;
                to_go[e][t] = g;
            }
        }
        let ne = episodes as f64;
        for t in 0..steps {
            let mean = |v: &Vec<Vec<f64>>| v.iter().map(|r| r[t]).sum::<f64>() / ne;
            let actual_mean = mean(&to_go);
            let var = to_go
                .iter()
                .map(|r| (r[t] - actual_mean).powi(2))
                .sum::<f64>()
                / ne;
            rows.push(ForecastRow {
                thread,
                step: t,
                forecast: mean(&pred),
                actual_mean,
                actual_std: var.sqrt(),
                exact: mean(&exact_v),
                episodes,
            });
        }
    }
    Ok(rows)
}

/// Expected per-step rewards from s_0 (paper Figs. 7–8), computed exactly:
/// each view's Red against its Blue, the decision policy against the
/// equilibrium Blue, and the exact equilibrium itself.
fn decision_rewards(
    game: &Game,
    eq: &Equilibrium,
    learner: &mut dyn Learner,
    decision: &PolicyTable,
) -> Result<Vec<DecisionReward>> {
    let mut out = Vec::new();
    let mut push = |series: String, thread: Option<usize>, rewards: Vec<f64>| {
        for (step, reward) in rewards.into_iter().enumerate() {
            out.push(DecisionReward {
                series: series.clone(),
                thread,
                step,
                reward,
            });
        }
    };
    for k in 0..learner.views() {
        let thread = learner.view_thread(k);
        let (red, blue) = view_tables(game, learner, k)?;
        let series = match thread {
            Some(n) => format!("thread-{n}"),
            None => "lp-policy".to_string(),
        };
        push(
            series,
            thread,
            exact::expected_step_rewards(game, &red, &blue)?,
        );
    }
    push(
        "decision-vs-mpe".into(),
        None,
        exact::expected_step_rewards(game, decision, &eq.blue)?,
    );
    push(
        "mpe".into(),
        None,
        exact::expected_step_rewards(game, &eq.red, &eq.blue)?,
    );
    Ok(out)
}
