//! A run's configuration: every key of SPEC §1–§3 with its default, the one
//! vocabulary of learner keys (old spellings accepted as aliases), `--set`
//! overrides, and resolution into a checked run (the game built, every value
//! validated) before any work starts.
//!
//! Every entry point — `run --config`, `run --set`, a grid's `[base]`, axes
//! and `[per_scenario]` — goes through [`RunConfig::from_table`], which
//! (1) renames old learner keys to the current ones, (2) merges the given
//! tables onto the defaults key by key (a partial `[m2ac.actor]` keeps the
//! actor's other defaults), (3) deserialises with unknown keys refused.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::game::params::{ADDED_PARAM_KEYS, GAME_PARAM_KEYS, GameParams};
use crate::input::Override;
use crate::error::{Error, Result};
use crate::game::{Game, Scenario};
use crate::learn::{Algorithm, LearnerConfig, LearnerTables, LpForm, section_toml};
use crate::lp::{Backend, LpMethod, SolverName};
use crate::store::LearnerLpForm;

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

/// The top-level keys of [`RunConfig`] besides the learner tables, for the
/// unknown-key message (a test checks them against the struct).
const COMMON_KEYS: [&str; 11] = [
    "scenario",
    "algorithm",
    "lp",
    "lp_solver",
    "lp_form",
    "seed",
    "exploring_starts",
    "replicate",
    "scenario_data",
    "params",
    "eval",
];

/// One run's configuration: every key of SPEC §1–§3. All keys have
/// defaults; unknown keys are errors. (De)serialised without the learner
/// tables, which [`RunConfig::from_table`] and [`RunConfig::to_table`]
/// handle one learner at a time.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RunConfig {
    /// A built-in scenario name or a scenario TOML file.
    pub scenario: String,
    pub algorithm: Algorithm,
    /// LP method for MAQL and M2DQN (ignored by the LP-free learners M2AC,
    /// MMD and LSVI and by the reference rows); its generic default solver
    /// runs unless `lp_solver` names one.
    pub lp: LpMethod,
    /// The LP backend MAQL and M2DQN train and decide with, by name
    /// (`microlp`, `clarabel`, `highs-ds`, `highs-ipm`, `native`; ignored
    /// like `lp` by the other learners); unset: the default of `lp`. The
    /// exact referee uses `native` (and the dense tableau for restricted
    /// games wider than native's, SPEC §1.8).
    pub lp_solver: Option<SolverName>,
    /// The form of the exact referee's LPs (SPEC §1.8, §1.11): `factored`
    /// (per-jammer marginals, any swarm size, additive physics), `joint`
    /// (the paper's LP over the N^M joint actions, the cross-check; same
    /// values to 1e-9) or `partition` (any physics, any size its search
    /// finishes). Unset: the form the physics and size call for
    /// ([`LpForm::for_game`]); a stored run records the form that ran.
    pub lp_form: Option<LpForm>,
    /// The run's one seed; every random stream derives from it by name.
    pub seed: u64,
    /// SPEC §3: training episodes start at a uniformly random (t0, h);
    /// evaluation always starts at s_0.
    pub exploring_starts: bool,
    /// A repeat of the same run for timing spread: changes the run id and
    /// nothing else (same seed, same numbers). 0: not a repeat.
    pub replicate: u32,
    /// The scenario's tracks as stored with a run (`config.toml`,
    /// `--print-config`), so that a stored config replays: used when
    /// `scenario` names no built-in scenario or file, checked against it
    /// when it does.
    pub scenario_data: Option<toml::Table>,
    /// Game parameters overriding the scenario's (keys of SPEC §1.2–1.4).
    pub params: toml::Table,
    pub eval: EvalConfig,
    /// Every learner's table; only `algorithm`'s is used.
    #[serde(skip)]
    pub learners: LearnerTables,
}

impl Default for RunConfig {
    fn default() -> Self {
        RunConfig {
            scenario: "3v3".into(),
            algorithm: Algorithm::M2ac,
            lp: LpMethod::Ds,
            lp_solver: None,
            lp_form: None,
            seed: 1,
            exploring_starts: true,
            replicate: 0,
            scenario_data: None,
            params: toml::Table::new(),
            eval: EvalConfig::default(),
            learners: LearnerTables::default(),
        }
    }
}

/// True if `key` is a game parameter's bare spelling (`w_member`).
pub fn is_game_param(key: &str) -> bool {
    GAME_PARAM_KEYS.iter().any(|(k, _)| *k == key)
}

/// The canonical dotted form of a key: a bare game parameter means
/// `params.<key>`; an old learner key spelling becomes the current one.
pub fn canonical_key(key: &str) -> String {
    if is_game_param(key) {
        return format!("params.{key}");
    }
    if let Some((table, rest)) = key.split_once('.')
        && let Ok(algorithm) = table.parse::<Algorithm>()
    {
        let (first, tail) = rest
            .split_once('.')
            .map_or((rest, None), |(f, t)| (f, Some(t)));
        if let Some((_, new)) = algorithm
            .key_aliases()
            .iter()
            .find(|(old, _)| *old == first)
        {
            return match tail {
                Some(t) => format!("{table}.{new}.{t}"),
                None => format!("{table}.{new}"),
            };
        }
    }
    key.to_string()
}

/// Sets a dotted `key` (`m2ac.tau`, `eval.checkpoints`; a bare game
/// parameter such as `w_member` means `params.w_member`) in a config table.
pub fn set_dotted(table: &mut toml::Table, key: &str, value: toml::Value) -> Result<()> {
    let canonical = canonical_key(key);
    let path: Vec<&str> = canonical.split('.').collect();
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

/// Merges `over` onto `base` key by key; nested tables merge, every other
/// value replaces.
fn merge_onto(base: &mut toml::Table, over: toml::Table) {
    for (k, v) in over {
        match (base.get_mut(&k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge_onto(b, o),
            (_, v) => {
                base.insert(k, v);
            }
        }
    }
}

/// Renames a learner table's old key spellings to the current ones; both
/// spellings at once is an error naming them.
fn rename_aliases(table: &mut toml::Table, algorithm: Algorithm, origin: &str) -> Result<()> {
    for (old, new) in algorithm.key_aliases() {
        if let Some(v) = table.remove(*old) {
            if table.contains_key(*new) {
                return Err(Error::input(
                    format!("{origin}: key `{algorithm}.{old}`"),
                    format!(
                        "is the old name of `{algorithm}.{new}`, which is also given; keep one"
                    ),
                ));
            }
            table.insert((*new).to_string(), v);
        }
    }
    Ok(())
}

/// The most memory a run's joint-form tables may take: the referee's
/// (equilibrium and judged policy, T·N·|A| probabilities each) and the
/// learner's own.
pub const MAX_RUN_BYTES: f64 = 8.0 * (1u64 << 30) as f64;

/// A run's joint-form tables, bytes: the joint referee's equilibrium table,
/// a joint learner's judged policy tables (a view's and its greedy or
/// decision table at once), and the learner's own.
fn run_bytes(game: &Game, learner: &dyn crate::learn::LearnerConfig, form: LpForm) -> f64 {
    let (table, _) = crate::referee::joint::estimate(game, crate::lp::Backend::Native);
    let referee = if form == LpForm::Joint { table } else { 0.0 };
    let judged = if learner.joint_form().is_some() {
        2.0 * table
    } else {
        0.0
    };
    referee + judged + learner.table_bytes(game)
}

/// The parts of [`memory_parts`] that no config key sizes: the swarm and
/// the horizon do.
pub const GAME_SIZED_PARTS: [&str; 4] = [
    "joint-form tables",
    "game tables",
    "factored referee and judging",
    "process",
];

/// A run's memory by part, each with the key that sizes it: the joint-form
/// tables, the game's own tables (jamming terms T·M·N², SNRs, positions),
/// the factored referee's and the judging's per-state marginals (about five
/// tables of T·N·M·N, measured on line-16v16 to line-64v64 under
/// `uniform`), the process itself, the learner's networks and buffers, and
/// the evaluation's samples. One estimate for the refusal, the `--jobs`
/// check and `sweep --dry-run`.
pub fn memory_parts(game: &Game, c: &RunConfig) -> Vec<(&'static str, f64)> {
    let learner = c.learner();
    let steps = game.steps() as f64;
    let views = learner.threads(game).max(1) as f64;
    let form = c.lp_form.unwrap_or_else(|| LpForm::for_game(game));
    let (m, n) = (game.red_count() as f64, game.blue_count() as f64);
    let jam = steps * m * n * n * 8.0;
    let game_tables = jam + steps * n * n * 8.0 + (steps + 1.0) * (m + n) * 16.0;
    let mut parts = vec![
        ("joint-form tables", run_bytes(game, learner, form)),
        ("game tables", game_tables),
        ("factored referee and judging", 5.0 * jam),
        // The binary, its allocator and thread stacks at rest.
        ("process", 10e6),
    ];
    parts.extend(learner.net_bytes(game));
    // Forecast: four T-long f64 series per sampled episode and view;
    // latency: one sample and one stored row per decision.
    parts.push((
        "eval.forecast_episodes",
        views * c.eval.forecast_episodes as f64 * steps * 4.0 * 8.0,
    ));
    parts.push((
        "eval.latency_episodes",
        (c.eval.latency_episodes as f64 + 1.0) * steps * (8.0 + 48.0),
    ));
    parts
}

/// Refuses a run whose networks, buffers and evaluation samples would not
/// fit in [`MAX_RUN_BYTES`] with its tables, naming the key of the largest
/// part (the joint-form tables have their own message, [`check_run_memory`]).
fn check_run_footprint(game: &Game, c: &RunConfig, origin: &str) -> Result<()> {
    let parts = memory_parts(game, c);
    let total: f64 = parts.iter().map(|p| p.1).sum();
    if total <= MAX_RUN_BYTES {
        return Ok(());
    }
    let Some((key, bytes)) = parts.iter().copied().max_by(|a, b| a.1.total_cmp(&b.1)) else {
        return Ok(());
    };
    let gib = |b: f64| b / (1u64 << 30) as f64;
    let value = |b: f64| crate::input::number_text((gib(b) * 10.0).round() / 10.0);
    if GAME_SIZED_PARTS.contains(&key) {
        return Err(Error::input(
            format!("scenario `{}`", game.name()),
            format!(
                "a run of {} on {} jammers × {} nodes over {} steps needs about {} GiB, {} GiB \
                 of it for its {key}, more than the {:.0} GiB limit; a smaller swarm or a \
                 shorter horizon fits",
                c.algorithm,
                game.red_count(),
                game.blue_count(),
                game.steps(),
                value(total),
                value(bytes),
                gib(MAX_RUN_BYTES)
            ),
        ));
    }
    Err(Error::input(
        format!("{origin}: key `{key}`"),
        format!(
            "a run of {} on {} needs about {} GiB, {} GiB of it for `{key}`, more than the {:.0} \
             GiB limit; a smaller value fits",
            c.algorithm,
            game.name(),
            value(total),
            value(bytes),
            gib(MAX_RUN_BYTES)
        ),
    ))
}

/// The learner's own tables as they would be after one training episode:
/// the rest of them grows with `episodes` (LSVI's stored samples), not with
/// the swarm. `None` for a learner without an `episodes` key.
fn table_bytes_at_one_episode(
    algorithm: Algorithm,
    learner: &dyn crate::learn::LearnerConfig,
    game: &Game,
) -> Option<f64> {
    let toml::Value::Table(mut table) = learner.to_toml() else {
        return None;
    };
    table.get("episodes")?;
    table.insert("episodes".into(), toml::Value::Integer(1));
    let mut tables = LearnerTables::default();
    tables
        .set_from(algorithm, toml::Value::Table(table), "memory estimate")
        .ok()?;
    Some(tables.get(algorithm).table_bytes(game))
}

/// Refuses a run whose tables would not fit in [`MAX_RUN_BYTES`], before
/// anything is allocated, naming the size, its cause (the joint-action
/// tables of a swarm this size, or what grows with the learner's training
/// episodes) and what would fit.
fn check_run_memory(
    game: &Game,
    learner: &dyn crate::learn::LearnerConfig,
    algorithm: Algorithm,
    form: LpForm,
    origin: &str,
) -> Result<()> {
    let bytes = run_bytes(game, learner, form);
    if bytes <= MAX_RUN_BYTES {
        return Ok(());
    }
    let gib = |b: f64| b / (1u64 << 30) as f64;
    let own = learner.table_bytes(game);
    let by_episodes = table_bytes_at_one_episode(algorithm, learner, game)
        .map_or(0.0, |fixed| (own - fixed).max(0.0));
    if by_episodes > bytes - by_episodes {
        return Err(Error::input(
            format!("{origin}: key `{algorithm}.episodes`"),
            format!(
                "a run of {algorithm} on {} needs about {:.1} GiB, {:.1} GiB of it for what it \
                 stores per training episode ({} episodes), more than the {:.0} GiB limit; fewer \
                 episodes fit",
                game.name(),
                gib(bytes),
                gib(by_episodes),
                learner.episodes(game),
                gib(MAX_RUN_BYTES)
            ),
        ));
    }
    // The factored solve is a way out only for a reward that sums over
    // jammers (it refuses `outage` and `rate`).
    let alone = if game.physics().is_additive() {
        " (the exact solve alone: `uavcj solve`, factored)"
    } else {
        ""
    };
    Err(Error::input(
        format!("scenario `{}`", game.name()),
        format!(
            "a run of {algorithm} on {} jammers × {} nodes needs about {:.1} GiB for its tables \
             (T·N·N^M = {}·{}·{} joint-action entries), more than the {:.0} GiB limit; a smaller \
             swarm fits{alone}",
            game.red_count(),
            game.blue_count(),
            gib(bytes),
            game.steps(),
            game.blue_count(),
            game.num_actions(),
            gib(MAX_RUN_BYTES)
        ),
    ))
}

impl RunConfig {
    /// Reads a run config TOML file (any keys), errors naming the file.
    pub fn from_file(path: &std::path::Path) -> Result<RunConfig> {
        let text = crate::input::read_file(path)?;
        let origin = path.display().to_string();
        let table: toml::Table = toml::from_str(&text)
            .map_err(|e| Error::input(&origin, crate::input::toml_error_paragraph(&e, &text)))?;
        RunConfig::from_table(table, &origin)
    }

    /// Parses a config table; `origin` names its file for errors. Old
    /// learner key spellings are renamed, and the tables merge onto the
    /// defaults (module docs).
    pub fn from_table(mut table: toml::Table, origin: &str) -> Result<RunConfig> {
        let mut learners = LearnerTables::default();
        for &algorithm in Algorithm::ALL {
            let Some(given) = table.remove(algorithm.as_str()) else {
                continue;
            };
            let toml::Value::Table(mut given) = given else {
                return Err(Error::input(
                    format!("{origin}: key `{algorithm}`"),
                    "expected a table of learner keys",
                ));
            };
            rename_aliases(&mut given, algorithm, origin)?;
            let toml::Value::Table(defaults) = learners.get(algorithm).to_toml() else {
                unreachable!("a learner config serialises to a table");
            };
            let mut full = defaults.clone();
            merge_onto(&mut full, given.clone());
            if let Err(e) = learners.set_from(algorithm, toml::Value::Table(full), origin) {
                // Serde's message names the type, not the key: find the key
                // that fails on its own over the defaults.
                let bad = given.iter().find(|(k, v)| {
                    let mut probe = defaults.clone();
                    let mut one = toml::Table::new();
                    one.insert((*k).clone(), (*v).clone());
                    merge_onto(&mut probe, one);
                    LearnerTables::default()
                        .set_from(algorithm, toml::Value::Table(probe), origin)
                        .is_err()
                });
                return Err(match (bad, e) {
                    (Some((key, _)), Error::Input { message, .. }) => {
                        Error::input(format!("{origin}: key `{algorithm}.{key}`"), message)
                    }
                    (_, e) => e,
                });
            }
        }
        if let Some(unknown) = table.keys().find(|k| !COMMON_KEYS.contains(&k.as_str())) {
            let mut valid: Vec<&str> = COMMON_KEYS.to_vec();
            valid.extend(Algorithm::ALL.iter().map(|a| a.as_str()));
            return Err(Error::input(
                format!("{origin}: key `{unknown}`"),
                format!("unknown key; valid keys are {}", valid.join(", ")),
            ));
        }
        let common: RunConfig = crate::learn::typed_section(toml::Value::Table(table), origin)?;
        Ok(RunConfig { learners, ..common })
    }

    /// As a TOML table (every key, defaults filled in).
    pub fn to_table(&self) -> toml::Table {
        let toml::Value::Table(mut t) = section_toml(self) else {
            unreachable!("the common keys serialise to a table");
        };
        for &a in Algorithm::ALL {
            t.insert(a.as_str().into(), self.learners.get(a).to_toml());
        }
        t
    }

    /// The scenario `scenario` names, or the stored `scenario_data` where
    /// it names none (a replayed config whose scenario file is elsewhere);
    /// both given must agree on the tracks.
    fn load_scenario(&self, origin: &str) -> Result<Scenario> {
        let data_key = format!("{origin}: key `scenario_data`");
        let stored = match &self.scenario_data {
            None => None,
            Some(data) => {
                let mut t = data.clone();
                t.remove("params");
                let s: Scenario = crate::learn::typed_section(toml::Value::Table(t), &data_key)?;
                s.validate(&data_key)?;
                s.check_identity(&data_key, false)?;
                Some(s)
            }
        };
        match (Scenario::load(&self.scenario), stored) {
            (Ok(s), None) => Ok(s),
            (Ok(s), Some(d)) => {
                let tracks = |x: &Scenario| {
                    (
                        x.name.clone(),
                        x.red_start.clone(),
                        x.red_end.clone(),
                        x.blue_start.clone(),
                        x.blue_end.clone(),
                    )
                };
                if tracks(&s) != tracks(&d) {
                    return Err(Error::input(
                        data_key,
                        format!(
                            "the stored tracks differ from scenario `{}` as it loads now (the \
                             file changed since the config was written?); remove \
                             `scenario_data` to use the scenario as it is",
                            self.scenario
                        ),
                    ));
                }
                Ok(s)
            }
            // Not a built-in name nor a file here: the stored tracks (a file
            // that exists but does not load is its own error).
            (Err(_), Some(d)) if !std::path::Path::new(&self.scenario).exists() => Ok(d),
            (Err(e), _) => Err(Error::input(
                format!("{origin}: key `scenario`"),
                e.to_string(),
            )),
        }
    }

    /// The table of the learner this run trains.
    pub fn learner(&self) -> &dyn LearnerConfig {
        self.learners.get(self.algorithm)
    }

    /// Applies `key=value` overrides (`--set`), in order; each is parsed
    /// once and checked on its own, so an error names the assignment.
    pub fn with_overrides(&self, overrides: &[String]) -> Result<RunConfig> {
        self.with_parsed_overrides(&Override::parse_all(overrides)?)
    }

    /// [`with_overrides`](Self::with_overrides) for parsed assignments.
    pub fn with_parsed_overrides(&self, overrides: &[Override]) -> Result<RunConfig> {
        let mut table = self.to_table();
        for o in overrides {
            set_dotted(&mut table, &o.key, o.value.clone())
                .map_err(|e| Error::input(o.origin(), e.to_string()))?;
            RunConfig::from_table(table.clone(), &o.origin())?;
        }
        RunConfig::from_table(table, "--set")
    }

    /// Builds the game and checks every value, naming `origin` (a file or
    /// flag) and the key in errors.
    pub fn resolve(&self, origin: &str) -> Result<ResolvedRun> {
        self.resolve_shared(origin, &mut BTreeMap::new())
    }

    /// [`resolve`](Self::resolve) with the games already built: runs on one
    /// game (the same tracks and parameters) share its tables, and the game
    /// is built once, so a grid over seeds and learners holds one copy.
    pub fn resolve_shared(
        &self,
        origin: &str,
        games: &mut BTreeMap<String, Game>,
    ) -> Result<ResolvedRun> {
        if self.seed > i64::MAX as u64 {
            return Err(Error::input(
                format!("{origin}: key `seed`"),
                format!(
                    "{} is too large: seeds are 0 to 2^63 − 1 = {} (stored as a signed 64-bit integer)",
                    self.seed,
                    i64::MAX
                ),
            ));
        }
        let mut scenario = self.load_scenario(origin)?;
        for (key, value) in &self.params {
            scenario
                .params
                .set(key, value)
                .map_err(|m| Error::input(format!("{origin}: key `params.{key}`"), m))?;
        }
        scenario
            .params
            .validate(scenario.blue_count(), &format!("{origin} [params]"))?;
        self.eval.validate(origin)?;
        // Every learner's table, not only the one that trains: a bad key of
        // another learner is refused here as a grid refuses it.
        for &a in Algorithm::ALL {
            self.learners.get(a).validate(&format!("{origin} [{a}]"))?;
        }
        if self.algorithm.uses_lp()
            && let Some(name) = self.lp_solver
        {
            name.backend()
                .map_err(|m| Error::input(format!("{origin}: key `lp_solver`"), m))?;
            // (A learner in the factored form solves restricted games of N
            // columns; beyond native's width they go to the dense tableau.)
            if name == SolverName::Native
                && scenario.blue_count() > crate::lp::NATIVE_MAX_COLS
                && self.learner().joint_form().is_some()
            {
                return Err(Error::input(
                    format!("{origin}: key `lp_solver`"),
                    format!(
                        "the native solver takes at most {} Blue actions; this scenario has {}",
                        crate::lp::NATIVE_MAX_COLS,
                        scenario.blue_count()
                    ),
                ));
            }
        }
        let key = toml::to_string(&scenario).ok();
        let game = match key.as_ref().and_then(|k| games.get(k)) {
            Some(game) => game.clone(),
            None => {
                let where_ = format!("{origin}: scenario {}", self.scenario);
                let game = Game::with_origin(scenario, &where_)?;
                if let Some(k) = key {
                    games.insert(k, game.clone());
                }
                game
            }
        };
        // The joint form is needed only by the joint referee and the
        // learners that work over joint actions; both are sized first.
        let form = self.lp_form.unwrap_or_else(|| LpForm::for_game(&game));
        if form == LpForm::Joint {
            game.check_joint("a run judged in the joint form (`lp_form = \"joint\"`)")?;
        }
        if let Some(why) = self.learner().joint_form() {
            game.check_joint(&format!("a run of {why}"))?;
        }
        // A non-additive physics (SPEC §1.10) needs the joint referee and a
        // learner that does not assume a sum over jammers.
        if form == LpForm::Factored {
            game.check_additive(
                "the factored referee (`lp_form = \"factored\"`)",
                "`lp_form = \"partition\"` (or leaving `lp_form` unset) judges any physics exactly",
            )?;
        }
        if let Some(why) = self.learner().additive_only() {
            game.check_additive(why, "choose another learner or `physics = \"jsr\"`")?;
        }
        check_run_memory(&game, self.learner(), self.algorithm, form, origin)?;
        check_run_footprint(&game, self, origin)?;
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
    /// The LP method the learner uses (None for the learners without an LP).
    pub fn lp_method(&self) -> Option<LpMethod> {
        self.config.algorithm.uses_lp().then_some(self.config.lp)
    }

    /// The solver named by `lp_solver`, for a learner that uses LPs.
    pub fn lp_solver(&self) -> Option<SolverName> {
        self.config
            .lp_solver
            .filter(|_| self.config.algorithm.uses_lp())
    }

    /// The referee's form: `lp_form`, or where unset the form the physics
    /// and size call for.
    pub fn referee_form(&self) -> LpForm {
        self.config
            .lp_form
            .unwrap_or_else(|| LpForm::for_game(&self.game))
    }

    /// The form of the learner's LPs: factored for an LP learner that works
    /// per jammer (M2DQN's additive head with `m2dqn.lp_form = "factored"`).
    pub fn learner_lp_form(&self) -> LearnerLpForm {
        match self.config.algorithm.uses_lp() {
            false => LearnerLpForm::None,
            true if self.config.learner().joint_form().is_none() => LearnerLpForm::Factored,
            true => LearnerLpForm::Joint,
        }
    }

    /// The backend the learner trains and decides with.
    pub fn learner_backend(&self) -> Backend {
        Backend::choose(self.config.lp, self.lp_solver())
            .expect("resolve checked that the named solver is compiled in")
    }

    /// Training episodes per thread, as the learner takes them in this run.
    /// LSVI's budget counts transitions, so its episode count depends on
    /// `exploring_starts` (one transition per episode with, T without),
    /// which the learner interface's `episodes` does not see.
    pub fn episodes(&self) -> usize {
        match self.config.algorithm {
            crate::learn::Algorithm::Lsvi => self
                .config
                .learners
                .lsvi
                .episodes_for(&self.game, self.config.exploring_starts),
            _ => self.config.learner().episodes(&self.game),
        }
    }

    /// Training episodes over all threads (M2AC trains N threads, every
    /// other learner one).
    pub fn total_episodes(&self) -> usize {
        self.episodes() * self.config.learner().threads(&self.game)
    }

    /// The fully resolved configuration as a table: the scenario's data and
    /// every game parameter written out, and only the chosen learner's table
    /// (so changing another learner's keys does not change this run).
    fn resolved_table(&self) -> toml::Table {
        let c = &self.config;
        let mut t = toml::Table::new();
        t.insert("scenario".into(), self.game.name().to_string().into());
        t.insert("algorithm".into(), c.algorithm.as_str().into());
        if let Some(lp) = self.lp_method() {
            t.insert("lp".into(), lp.as_str().into());
        }
        if let Some(solver) = self.lp_solver() {
            t.insert("lp_solver".into(), solver.as_str().into());
        }
        // Written only when set to a form other than factored, so ids stored
        // before the key existed (or while factored was its default, which
        // unset still means under `jsr`) stay valid.
        if let Some(form) = c.lp_form.filter(|f| *f != LpForm::Factored) {
            t.insert("lp_form".into(), form.as_str().into());
        }
        t.insert("seed".into(), toml::Value::Integer(c.seed as i64));
        t.insert("exploring_starts".into(), c.exploring_starts.into());
        // Only a repeat says so (the ids of other runs stay as they were).
        if c.replicate != 0 {
            t.insert("replicate".into(), toml::Value::Integer(c.replicate.into()));
        }
        t.insert("eval".into(), section_toml(&c.eval));
        t.insert(c.algorithm.as_str().into(), c.learner().to_toml());
        let params: &GameParams = self.game.params();
        t.insert("params".into(), section_toml(params));
        let mut scenario = toml::Table::try_from(self.game.scenario())
            .expect("a scenario is representable as TOML");
        scenario.remove("params");
        t.insert("scenario_data".into(), toml::Value::Table(scenario));
        t
    }

    /// The resolved configuration as TOML, written beside the run's results.
    pub fn resolved_toml(&self) -> String {
        toml::to_string(&self.resolved_table()).expect("a TOML table always serialises")
    }

    /// `--print-config`: every key, defaults included (`lp_form`,
    /// `replicate`), and a comment where a key is not set or not used.
    /// Replaying it gives the same run id.
    pub fn print_toml(&self) -> String {
        let c = &self.config;
        let mut t = self.resolved_table();
        if let Some(form) = c.lp_form {
            t.insert("lp_form".into(), form.as_str().into());
        }
        t.insert("replicate".into(), toml::Value::Integer(c.replicate.into()));
        let form_note = match c.lp_form {
            Some(_) => String::new(),
            None => format!(
                "# lp_form: not set, so the form the physics and size call for ({})\n",
                self.referee_form().as_str()
            ),
        };
        let note = if !c.algorithm.uses_lp() {
            format!("# lp, lp_solver: not used by {}\n", c.algorithm)
        } else if self.lp_solver().is_none() {
            format!(
                "# lp_solver: not set, so the `lp` method's generic solver ({})\n",
                self.learner_backend().name()
            )
        } else {
            String::new()
        };
        form_note + &note + &toml::to_string(&t).expect("a TOML table always serialises")
    }

    /// The text the run id hashes: [`resolved_toml`](Self::resolved_toml)
    /// with the learner's keys under their first spellings (the aliases) and
    /// without keys added later while they hold their default, so the ids
    /// of results stored before a key was renamed or added stay valid.
    pub fn hash_text(&self) -> String {
        let mut t = self.resolved_table();
        let a = self.config.algorithm;
        if let Some(toml::Value::Table(learner)) = t.get_mut(a.as_str()) {
            let defaults = LearnerTables::default().get(a).to_toml();
            for key in a.added_keys() {
                if learner.get(*key) == defaults.get(key) {
                    learner.remove(*key);
                }
            }
            for (old, new) in a.key_aliases() {
                if let Some(v) = learner.remove(*new) {
                    learner.insert((*old).to_string(), v);
                }
            }
        }
        if let Some(toml::Value::Table(params)) = t.get_mut("params") {
            let defaults = section_toml(&GameParams::default());
            for key in ADDED_PARAM_KEYS {
                if params.get(*key) == defaults.get(key) {
                    params.remove(*key);
                }
            }
        }
        toml::to_string(&t).expect("a TOML table always serialises")
    }
}

#[cfg(test)]
mod key_tests {
    use super::*;

    /// The unknown-key list is the struct's keys: every key of a config
    /// with every optional key set, and no other.
    #[test]
    fn common_keys_are_the_structs_keys() {
        let c = RunConfig {
            lp_solver: Some(SolverName::Native),
            lp_form: Some(LpForm::Joint),
            scenario_data: Some(toml::Table::new()),
            ..RunConfig::default()
        };
        let toml::Value::Table(t) = section_toml(&c) else {
            panic!("a table")
        };
        let mut keys: Vec<&str> = t.keys().map(String::as_str).collect();
        let mut expected = COMMON_KEYS.to_vec();
        keys.sort_unstable();
        expected.sort_unstable();
        assert_eq!(keys, expected);
    }
}
