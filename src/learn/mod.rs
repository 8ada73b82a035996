//! The learner interface (SPEC §3) and the registry of learners.
//!
//! - [`maql`]: tabular minimax-Q (SPEC §3.1);
//! - [`m2dqn`]: minimax DQN with one LP per target (SPEC §3.2, paper Alg. 1);
//! - [`m2ac`]: minimax actor–critic, one thread per Blue action (SPEC §3.3,
//!   paper Alg. 2);
//! - [`mmd`]: magnetic mirror descent actor–critic, LP-free self-play of a
//!   factorised Red and a Blue actor on an additive critic (SPEC §3.4);
//! - [`lsvi`]: least-squares value iteration on an additive critic shared
//!   across heads, regret-matching stage solves: LP-free, for swarms
//!   (SPEC §3.5);
//! - [`env`]: the environment interface the LP-free learners learn on, and
//!   the learner shell of the table learners (MMD, LSVI);
//! - [`judge`]: judging a learner exactly (its views and decision policy as
//!   tables, exploitability);
//! - [`replay`], [`schedule`]: the replay buffer and the linear schedule the
//!   learners share;
//! - [`oracle`]: a player of the exact equilibrium, the pipeline's yardstick;
//! - [`uniform`], [`mpe`]: the reference rows (uniform-random play, the
//!   equilibrium), run and stored like learners but not trained.
//! - `toy` (tests only): a learner added as a new one is, to test that
//!   path.
//!
//! Division of labour (argmin's solver / executor / observer split): a
//! learner only knows how to train and decide. Its config type implements
//! [`LearnerConfig`] (validate, budget, threads, train, cost estimate); it
//! reports metrics through an [`Observer`] and calls
//! [`TrainContext::checkpoint`] at its evaluation points. The run pipeline
//! (`crate::run`) drives everything else.
//!
//! **Views.** Every learner exposes one or more *views*: a Red policy, the
//! Blue policy it was trained against, and the value it predicts. M2AC has N
//! views (thread n: actor π_n, Blue always plays n, critic V_n); every other
//! learner has one (the LP learners: Red's LP strategy x of Q(s), Blue's
//! dual strategy y, val Q(s); MMD and LSVI: their per-jammer marginals, Blue
//! policy and critic value). Training curves, the heatmap, the forecast and the decision
//! returns are all computed from views, the same way for every learner.
//!
//! **Adding a learner** is one new file and one line, nothing else:
//!
//! 1. `src/learn/<name>.rs`: a `//!` header citing its source and writing
//!    its update equations; its config type (`#[serde(default,
//!    deny_unknown_fields)]`, `Debug, Clone, PartialEq, Default, Serialize,
//!    Deserialize`) implementing [`LearnerConfig`] (`validate`, `episodes`,
//!    `train`, `step_cost_us`, `to_toml`; the others have defaults); its
//!    [`Learner`]; and `pub const KEY_ALIASES: &[(&str, &str)] = &[];`,
//!    `pub const ADDED_KEYS: &[&str] = &[];` (what they mean: the
//!    `learners!` macro's doc).
//! 2. Its line in the `learners!` registration below:
//!    `<name> => <Name>(<Name>Config), reference: false, lp: [..], style:
//!    [0xRRGGBB Marker, ..], "what it is";`.
//!
//! From these the config key `algorithm = "<name>"` and the `[<name>]`
//! table, `--algorithm` and its help, the report's keys ([`variants`]), the
//! figure palette, the sweep's cost model, the stores and the benchmarks
//! all list it. The test-only learner `toy` (`toy.rs`) is added exactly
//! so, under `#[cfg(test)]`, and the crate test
//! `adding_a_learner_is_its_file_and_one_line` (`src/lib.rs`) follows it
//! into each of those rooms.
//!
//! **Training cost** ([`LearnerConfig::step_cost_us`]): a rough µs per
//! environment step that only plans a sweep (budget, order, ETA); every
//! learner's constants, fitted to criterion medians, are in one table
//! there with the commands that regenerate the medians.

pub mod env;
pub mod judge;
pub mod oracle;
pub mod replay;
pub mod schedule;

use std::fmt;
use std::str::FromStr;
use std::time::{Duration, Instant};

use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::clock::CpuMeter;
use crate::error::{Error, Result};
use crate::game::{Game, State};
use crate::lp::{Backend, LpMethod, SolverName};
use crate::store::{LearnerLpForm, metric};

pub use crate::referee::{LpForm, RedMix, RedTable, Referee};
pub use crate::rng::Rng64;
pub use oracle::EquilibriumPlayer;
pub use schedule::LinearSchedule;

/// What a learner's config table must provide (linfa's checked
/// hyper-parameters: the run validates, then trains through this).
pub trait LearnerConfig: fmt::Debug + Send + Sync {
    /// Checks every key; errors name `origin` (file and table) and the key.
    fn validate(&self, origin: &str) -> Result<()>;
    /// Training episodes of each thread on `game` (the config key
    /// `episodes`, or a budget formula of the game's size).
    fn episodes(&self, game: &Game) -> usize;
    /// Threads that each train [`episodes`](Self::episodes) episodes (M2AC:
    /// one per Blue action).
    fn threads(&self, _game: &Game) -> usize {
        1
    }
    /// Bytes of the learner's networks and buffers, each with the config
    /// key that sizes it (`m2ac.actor.hidden`): checked with the tables
    /// before training allocates anything.
    fn net_bytes(&self, _game: &Game) -> Vec<(&'static str, f64)> {
        Vec::new()
    }
    /// Bytes of the learner's own tables that grow with the joint action
    /// count (MAQL's Q table, a dense M2DQN head): checked before training
    /// allocates them.
    fn table_bytes(&self, _game: &Game) -> f64 {
        0.0
    }
    /// Why the learner needs the joint form (N^M joint actions: its table,
    /// network head or LP), or None if it works per jammer at any size.
    fn joint_form(&self) -> Option<&'static str> {
        None
    }
    /// Why the learner needs a reward that is a sum over jammers (an
    /// additive head or critic), or None if it learns under any physics
    /// (SPEC §1.10). A run refuses a non-additive physics for it.
    fn additive_only(&self) -> Option<&'static str> {
        None
    }
    /// Further rollouts per thread after the training episodes that count as
    /// environment steps but not as episodes (M2AC's critic refit).
    fn extra_rollouts(&self) -> usize {
        0
    }
    /// Trains on `ctx` and returns the trained learner.
    fn train(&self, ctx: &mut TrainContext) -> Result<Box<dyn Learner>>;
    /// A rough training cost of one environment step on `game` with the LP
    /// backend `lp`, in microseconds, from the benchmark medians: enough for
    /// the sweep to plan a budget, good to a factor of a few. Every
    /// learner's constants, in one table (M Red, N Blue, T steps, A = N^M
    /// joint actions; `lp(A)` is `lp::lp_cost_us`):
    ///
    /// | learner | µs per counted step | fitted to |
    /// |---|---|---|
    /// | `m2ac` | 150 + 30·N | `train/m2ac/*` (benches/learn) |
    /// | `mmd` | (0.3 + 0.004·M·N²·(1 + policy_steps)) · min(rollout_steps, T) / T (T/2 for rollout_steps = 0) | `train/mmd/*` |
    /// | `lsvi` | (30 + 3·(M + 1)) / T | whole runs of line-10v10, line-20v20 |
    /// | `maql` | lp(A) + 2 | `train/maql-*`, `lp-game` |
    /// | `m2dqn` | lp + (targets · lp + net) / train_every; lp = lp(A), factored 4 + 0.003·M·N²; targets = batch_size, with the target cache min(T·N / target_period + 1, batch_size); net = dense 58·(A/27)^1.05, additive 40 + 0.26·N·(1 + M·N) | `train/m2dqn-*`, `train_step_b32` (benches/nn), `m2dqn-update-5v5`, `exact-factored` |
    /// | lp(A) | native 0.9·(A/27)^0.98, ds 30·(A/27)^0.9, ipm 121·(A/27)^1.06 | `lp-game` (`results/benches/lp.csv`) |
    /// | `uniform`, `mpe` | 0 | — |
    ///
    /// Regenerate the medians with `cargo bench --bench learn -- train`,
    /// `cargo bench --bench nn` and `cargo bench --bench lp`, then
    /// `scripts/bench_medians.py lp-game lp-warm exact-5v5 m2dqn-update
    /// exact-factored --out results/benches/lp.csv` (and `train` or
    /// `train_step` with another `--out` for the others), and refit a row
    /// where they moved by more than the factor of a few this needs.
    fn step_cost_us(&self, game: &Game, lp: Backend) -> f64;
    /// The table as TOML (every key, defaults filled in).
    fn to_toml(&self) -> toml::Value;
}

/// Declares the learners, one line each:
///
/// ```text
/// [#[cfg(..)]] module => Variant(ConfigType), reference: bool, lp: [forms],
///     style: [0xRRGGBB Marker, ..], "one line on what it is";
/// ```
///
/// which gives the module `src/learn/<module>.rs`, the [`Algorithm`]
/// variant, the config key `algorithm = "<module>"` and its `[<module>]`
/// table (a field of [`LearnerTables`]); whether it is a reference row (run
/// like a learner, not trained); the forms of the LPs it can solve (`[]`:
/// LP-free), which give its report keys ([`variants`]); and its figure
/// style, one colour and marker (`report::figures::palette::Marker`) per
/// variant in [`variants`] order (`[]`: the palette picks). A `#[cfg(..)]`
/// before the line applies to everything it declares. The line's order is
/// the config order of [`Algorithm::ALL`] and the report's order within
/// each group of its keys (`report::algorithm_keys`).
///
/// The module must define `KEY_ALIASES` (old spellings of its keys, (old,
/// current): the run id hashes the old ones) and `ADDED_KEYS` (keys added
/// after results were first stored whose default is the earlier behaviour:
/// left out of the run id's hash at their default, so stored ids stay
/// valid); both are `&[]` for a new learner.
macro_rules! learners {
    ($($(#[cfg($cfg:meta)])* $module:ident => $variant:ident($config:ident), reference: $reference:expr, lp: [$($form:ident),*], style: [$($rgb:literal $marker:ident),*], $doc:literal;)+) => {
        $($(#[cfg($cfg)])* pub mod $module;)+
        $($(#[cfg($cfg)])* pub use $module::$config;)+

        /// Which learner a run trains (config key `algorithm`).
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
        #[serde(rename_all = "lowercase")]
        pub enum Algorithm {
            $(#[doc = $doc] $(#[cfg($cfg)])* $variant,)+
        }

        impl Algorithm {
            /// Every algorithm, in config order.
            pub const ALL: &'static [Algorithm] = &[$($(#[cfg($cfg)])* Algorithm::$variant),+];

            /// The config spelling (also the name of its table, `[m2ac]`).
            pub fn as_str(&self) -> &'static str {
                match self {
                    $($(#[cfg($cfg)])* Algorithm::$variant => stringify!($module),)+
                }
            }

            /// True for the learners that solve LPs while training and
            /// deciding; config key `lp` only matters for them.
            pub fn uses_lp(&self) -> bool {
                !self.lp_forms().is_empty()
            }

            /// The forms of the LPs the learner can solve, empty for an
            /// LP-free learner or a reference row.
            pub fn lp_forms(&self) -> &'static [LearnerLpForm] {
                match self {
                    $($(#[cfg($cfg)])* Algorithm::$variant => &[$(LearnerLpForm::$form),*],)+
                }
            }

            /// True for the reference rows (uniform-random play, the
            /// equilibrium): run and stored like learners, never trained.
            pub fn is_reference(&self) -> bool {
                match self {
                    $($(#[cfg($cfg)])* Algorithm::$variant => $reference,)+
                }
            }

            /// One line on what the learner is (the help of `--algorithm`).
            pub fn about(&self) -> &'static str {
                match self {
                    $($(#[cfg($cfg)])* Algorithm::$variant => $doc,)+
                }
            }

            /// Keys added after results were first stored whose default is
            /// the earlier behaviour (left out of the run id's hash while
            /// at the default, so adding them kept existing ids): the
            /// module's `ADDED_KEYS`.
            pub fn added_keys(&self) -> &'static [&'static str] {
                match self {
                    $($(#[cfg($cfg)])* Algorithm::$variant => $module::ADDED_KEYS,)+
                }
            }

            /// The figure style its line names per variant, in [`variants`]
            /// order: (colour 0xRRGGBB, marker name); empty: none named.
            pub fn styles(&self) -> &'static [(u32, &'static str)] {
                match self {
                    $($(#[cfg($cfg)])* Algorithm::$variant => &[$(($rgb, stringify!($marker))),*],)+
                }
            }

            /// The old spellings of this learner's keys, (old, current).
            pub fn key_aliases(&self) -> &'static [(&'static str, &'static str)] {
                match self {
                    $($(#[cfg($cfg)])* Algorithm::$variant => $module::KEY_ALIASES,)+
                }
            }
        }

        /// Every learner's config table (`[m2ac]`, `[m2dqn]`, `[maql]`,
        /// `[mmd]`, `[lsvi]`, and the empty `[uniform]`, `[mpe]`).
        #[derive(Debug, Clone, PartialEq, Default)]
        pub struct LearnerTables {
            $($(#[cfg($cfg)])* pub $module: $config,)+
        }

        impl LearnerTables {
            /// The table of learner `a`.
            pub fn get(&self, a: Algorithm) -> &dyn LearnerConfig {
                match a {
                    $($(#[cfg($cfg)])* Algorithm::$variant => &self.$module,)+
                }
            }

            /// Replaces learner `a`'s table by `value` (a full table), the
            /// error naming `origin` and the table.
            pub fn set_from(&mut self, a: Algorithm, value: toml::Value, origin: &str) -> Result<()> {
                let origin = format!("{origin} [{}]", a.as_str());
                match a {
                    $($(#[cfg($cfg)])* Algorithm::$variant => self.$module = typed_section(value, &origin)?,)+
                }
                Ok(())
            }
        }
    };
}

learners! {
    m2ac => M2ac(M2acConfig), reference: false, lp: [], style: [0x1F77B4 Circle], "Minimax actor–critic (the paper's method; no LP).";
    m2dqn => M2dqn(M2dqnConfig), reference: false, lp: [Joint, Factored], style: [0x5E3C99 Triangle, 0xCC79A7 InvTriangle, 0x8B4513 Star, 0x005F5F Diamond], "Minimax DQN, LP in the loop.";
    maql => Maql(MaqlConfig), reference: false, lp: [Joint], style: [0x332288 Diamond, 0x8C564B Square, 0x999933 Cross], "Tabular minimax-Q, LP in the loop.";
    mmd => Mmd(MmdConfig), reference: false, lp: [], style: [0xD55E00 Square], "Magnetic mirror descent actor–critic (LP-free self-play).";
    lsvi => Lsvi(LsviConfig), reference: false, lp: [], style: [0x1A9850 Plus], "Least-squares value iteration on an additive critic, regret-matching stage solves (LP-free, for swarms).";
    #[cfg(test)]
    toy => Toy(ToyConfig), reference: false, lp: [], style: [], "A learner of the tests: uniform play, no training.";
    uniform => Uniform(UniformConfig), reference: true, lp: [], style: [], "Reference: uniform-random play on both sides.";
    mpe => Mpe(MpeConfig), reference: true, lp: [], style: [], "Reference: the exact equilibrium (no training).";
}

/// M2AC, the paper's method, is what a config without `algorithm` trains.
impl Default for Algorithm {
    fn default() -> Self {
        Algorithm::M2ac
    }
}

pub use m2dqn::QHeadKind;

/// One way to run a registered learner that results keep apart: its report
/// key (`m2dqn-ds`, `maql-native`, `m2dqn-factored`) and the config keys
/// `lp` and `lp_solver` that give it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Variant {
    pub algorithm: Algorithm,
    /// Config key `lp` (`ds` where only the solver matters).
    pub lp: LpMethod,
    /// Config key `lp_solver`, if the variant names one.
    pub lp_solver: Option<SolverName>,
    /// The form of its LPs (set by the learner's own keys, such as
    /// `m2dqn.lp_form`).
    pub lp_form: LearnerLpForm,
    pub key: String,
    /// Its figure style as its `learners!` line names it (colour 0xRRGGBB,
    /// marker name), if the line names one for this variant.
    pub style: Option<(u32, &'static str)>,
}

/// Every variant of the registered learners, in the report's order: the
/// reference rows, the learners without LP, then the joint-form LP learners
/// per LP method with its generic solvers, then per solver named on its own
/// (native), then the LP learners in the factored form; [`Algorithm::ALL`]'s
/// order within each group.
pub fn variants() -> Vec<Variant> {
    let all = Algorithm::ALL;
    let variant = |a: &Algorithm, lp: LpMethod, lp_solver: Option<SolverName>, lp_form| {
        let solver = lp_solver.map_or(Backend::for_method(lp).name(), |s| s.as_str());
        let key = variant_key(a.as_str(), lp.as_str(), solver, lp_form);
        Variant {
            algorithm: *a,
            lp,
            lp_solver,
            lp_form,
            key,
            style: None,
        }
    };
    let plain = |a: &Algorithm| variant(a, LpMethod::Ds, None, LearnerLpForm::None);
    let with = |form: LearnerLpForm| all.iter().filter(move |a| a.lp_forms().contains(&form));
    let own_solvers = SolverName::ALL
        .into_iter()
        .filter(|s| s.generic_for().is_none());
    let per_method = with(LearnerLpForm::Joint)
        .flat_map(|a| LpMethod::ALL.map(|lp| variant(a, lp, None, LearnerLpForm::Joint)));
    let per_solver = with(LearnerLpForm::Joint).flat_map(|a| {
        own_solvers
            .clone()
            .map(move |s| variant(a, LpMethod::Ds, Some(s), LearnerLpForm::Joint))
    });
    let factored = with(LearnerLpForm::Factored).map(|a| {
        variant(
            a,
            LpMethod::Ds,
            Some(SolverName::Native),
            LearnerLpForm::Factored,
        )
    });
    let mut out: Vec<Variant> = (all.iter().filter(|a| a.is_reference()).map(plain))
        .chain(
            all.iter()
                .filter(|a| !a.is_reference() && !a.uses_lp())
                .map(plain),
        )
        .chain(per_method)
        .chain(per_solver)
        .chain(factored)
        .collect();
    // A learner's k-th variant takes the k-th style its line names.
    for i in 0..out.len() {
        let a = out[i].algorithm;
        let k = out[..i].iter().filter(|v| v.algorithm == a).count();
        out[i].style = a.styles().get(k).copied();
    }
    out
}

/// The report key of a run (stored spellings, as a runs row has them):
/// `m2ac` (or another learner without LP), `<algorithm>-<lp_method>` with a
/// method's generic solver (microlp or HiGHS for ds, clarabel or HiGHS for
/// ipm), `<algorithm>-<solver>` with a solver named on its own
/// (`maql-native`), `<algorithm>-factored` for LPs in the factored form, so
/// runs of different solvers never share a row.
pub fn variant_key(
    algorithm: &str,
    lp_method: &str,
    lp_solver: &str,
    form: LearnerLpForm,
) -> String {
    let generic = SolverName::ALL.iter().any(|n| {
        n.as_str() == lp_solver && n.generic_for().is_some_and(|m| m.as_str() == lp_method)
    });
    match form {
        LearnerLpForm::None => algorithm.to_string(),
        LearnerLpForm::Factored => format!("{algorithm}-factored"),
        LearnerLpForm::Joint if generic => format!("{algorithm}-{lp_method}"),
        LearnerLpForm::Joint => format!("{algorithm}-{lp_solver}"),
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
            .iter()
            .copied()
            .find(|a| a.as_str() == s)
            .ok_or_else(|| {
                let names: Vec<String> = Algorithm::ALL
                    .iter()
                    .map(|a| format!("{:?}", a.as_str()))
                    .collect();
                format!(
                    "unknown algorithm {s:?}: expected one of {}",
                    names.join(", ")
                )
            })
    }
}

/// Serialises a config section to a TOML value.
pub fn section_toml<T: Serialize>(section: &T) -> toml::Value {
    toml::Value::try_from(section).expect("config sections are representable as TOML")
}

/// Deserialises a config section from TOML, the error naming `origin`.
pub fn typed_section<T: serde::de::DeserializeOwned>(
    value: toml::Value,
    origin: &str,
) -> Result<T> {
    value
        .try_into()
        .map_err(|e: toml::de::Error| Error::input(origin, e.message().trim().to_string()))
}

/// Checks that `value` is a number in [0, 1] (rates, fractions).
pub fn check_unit(origin: &str, key: &str, value: f64) -> Result<()> {
    if (0.0..=1.0).contains(&value) {
        Ok(())
    } else {
        Err(Error::input(
            format!("{origin}: key `{key}`"),
            format!("must be a number in [0, 1], got {value}"),
        ))
    }
}

/// Checks the exploration keys of a self-play learner (`epsilon_start`,
/// `epsilon_end`, `blue_epsilon_start`, `blue_epsilon_end`,
/// `epsilon_decay_fraction`): each a number in [0, 1].
pub fn check_epsilon_keys(
    origin: &str,
    red: (f64, f64),
    blue: (f64, f64),
    decay_fraction: f64,
) -> Result<()> {
    check_unit(origin, "epsilon_start", red.0)?;
    check_unit(origin, "epsilon_end", red.1)?;
    check_unit(origin, "blue_epsilon_start", blue.0)?;
    check_unit(origin, "blue_epsilon_end", blue.1)?;
    check_unit(origin, "epsilon_decay_fraction", decay_fraction)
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

/// What a learner sees while training.
pub struct TrainContext<'a> {
    pub game: &'a Game,
    /// Ground truth, for the checkpoints only — learners never look at it.
    referee: &'a Referee,
    /// Backend of the run's LP method (what MAQL/M2DQN must use).
    pub backend: Backend,
    pub seed: u64,
    pub exploring_starts: bool,
    pub observer: &'a dyn Observer,
    checkpoints: usize,
    train_time: Duration,
    cpu: CpuMeter,
    env_steps: u64,
}

impl<'a> TrainContext<'a> {
    /// A context for training on `game`; `referee` is used only by
    /// [`checkpoint`](Self::checkpoint), `checkpoints` is how many there are.
    pub fn new(
        game: &'a Game,
        referee: &'a Referee,
        backend: Backend,
        seed: u64,
        exploring_starts: bool,
        observer: &'a dyn Observer,
        checkpoints: usize,
    ) -> Self {
        TrainContext {
            game,
            referee,
            backend,
            seed,
            exploring_starts,
            observer,
            checkpoints,
            train_time: Duration::ZERO,
            cpu: CpuMeter::new(),
            env_steps: 0,
        }
    }

    /// Training wall time so far (excludes checkpoints).
    pub fn train_time(&self) -> Duration {
        self.train_time
    }

    /// Training CPU seconds so far, over every thread that did the work.
    pub fn train_cpu_seconds(&self) -> f64 {
        self.cpu.seconds()
    }

    /// The LP form of the run's referee (the `mpe` reference row plays it).
    pub fn lp_form(&self) -> LpForm {
        self.referee.form()
    }

    /// Environment steps counted so far.
    pub fn env_steps(&self) -> u64 {
        self.env_steps
    }

    /// Runs `f` as training work on the calling thread: its wall time
    /// counts as training time, the thread's CPU time as training CPU time.
    pub fn time<R>(&mut self, f: impl FnOnce() -> R) -> R {
        let start = Instant::now();
        let out = self.cpu.measure(f);
        self.train_time += start.elapsed();
        out
    }

    /// Runs `f`, which spreads training work over a thread pool, as training
    /// work: its wall time counts here, and each task must measure its own
    /// CPU time with [`cpu_meter`](Self::cpu_meter) (the pool may be shared
    /// with other runs).
    pub fn time_parallel<R>(&mut self, f: impl FnOnce() -> R) -> R {
        let start = Instant::now();
        let out = f();
        self.train_time += start.elapsed();
        out
    }

    /// The meter parallel tasks add their CPU time to.
    pub fn cpu_meter(&self) -> CpuMeter {
        self.cpu.clone()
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

    /// The start of a training episode (SPEC §3): with exploring starts a
    /// uniformly random (t0, h), else s_0.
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
            let (red, blue) = judge::view_tables(game, learner, k)?;
            let greedy = crate::referee::greedy_red(game, &red)?;
            let j = crate::referee::evaluate(game, &greedy, &blue)?;
            self.observer
                .record(episode, thread, metric::EVAL_RETURN, j[[s0.t, s0.head]]);
            let v = learner.view(k, s0)?.value;
            self.observer
                .record(episode, thread, metric::VIEW_VALUE_S0, v);
        }
        let judged = judge::judge(game, self.referee, learner)?;
        let record = |m: &str, v: f64| self.observer.record(episode, None, m, v);
        record(metric::VALUE_ESTIMATE_S0, judged.value_estimate_s0);
        record(metric::EXPLOITABILITY, judged.exploitability);
        record(metric::J_VS_MPE_BLUE, judged.j_vs_mpe_blue);
        if let Some(blue) = judged.blue_exploitability {
            record(metric::BLUE_EXPLOITABILITY, blue);
            record(metric::NASH_CONV, judged.exploitability + blue);
        }
        // Where the checkpoint stands: cumulative training cost (SPEC §4).
        record(metric::TRAIN_SECONDS, self.train_time.as_secs_f64());
        record(metric::TRAIN_CPU_SECONDS, self.cpu.seconds());
        record(metric::ENV_STEPS, self.env_steps as f64);
        Ok(())
    }
}

// ---------------------------------------------------------------------------
// The learner interface
// ---------------------------------------------------------------------------

/// A view's strategies and prediction at one state.
#[derive(Debug, Clone, PartialEq)]
pub struct ViewAt {
    /// Red's strategy.
    pub red: RedMix,
    /// Blue's distribution over its N actions.
    pub blue: Vec<f64>,
    /// The view's value prediction at the state.
    pub value: f64,
}

/// What the decision rule does at a state.
#[derive(Debug, Clone, PartialEq)]
pub struct Decision {
    /// Red's decision strategy.
    pub red: RedMix,
    /// The value the rule promises (M2AC: min_n V_n(s); LP learners: val Q(s);
    /// MMD, LSVI: their critic's value of the state).
    pub value: f64,
    /// The view the decision came from (M2AC: argmin thread; else 0).
    pub view: usize,
}

/// A trained (or training) learner, as the pipeline sees it.
pub trait Learner: Send {
    /// Number of views (M2AC: N; every other learner: 1).
    fn views(&self) -> usize;
    /// The M2AC thread (= Blue action) of view k; None for every other learner.
    fn view_thread(&self, k: usize) -> Option<usize>;
    /// View k at state s (t < T).
    fn view(&mut self, k: usize, s: State) -> Result<ViewAt>;
    /// The decision rule at s, as a distribution.
    fn decision(&mut self, s: State) -> Result<Decision>;
    /// One decision: every jammer's target (`targets`, M long, jammer 0
    /// first) sampled from the decision rule. The fast path whose wall time
    /// is the decision latency.
    fn decide(&mut self, s: State, rng: &mut Rng64, targets: &mut [usize]) -> Result<()>;
    /// The value the decision rule promises at s.
    fn value_estimate(&mut self, s: State) -> Result<f64> {
        Ok(self.decision(s)?.value)
    }
    /// Blue's policy at s, for learners that have one (the LP learners: the
    /// dual strategy of their decision LP; MMD, LSVI: their Blue policy; the
    /// reference rows: theirs); None for M2AC, whose threads only assume a
    /// constant Blue.
    fn blue_decision(&mut self, _s: State) -> Result<Option<Vec<f64>>> {
        Ok(None)
    }
}
