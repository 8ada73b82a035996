//! Grid files: a base config, axes whose cartesian product is the run list,
//! and per-scenario overrides. Every run is resolved (and so validated)
//! before anything runs or is written.
//!
//! ```toml
//! name = "table4"                  # results go to DIR/<name>/
//! description = "optional text"
//! figures_dir = "../figures"       # optional: the figures also go here
//!                                  # (relative to the grid file)
//! [base]                           # any RunConfig keys (dotted or tables)
//! eval.checkpoints = 10
//! [axes]                           # lists; their cartesian product is the grid
//! scenario = ["3v3", "4v4"]
//! algorithm = ["m2ac", "maql"]
//! lp = ["ds", "ipm"]               # LP learners only: M2AC runs once
//! seed = [1, 2]
//! w_member = [0.1, 0.9]            # any other key (bare game parameter or dotted)
//! [per_scenario."4v4"]             # overrides for that scenario's runs
//! "maql.episodes" = 2000
//! ```
//!
//! A run's config is built in this order, later wins: defaults, `[base]`,
//! `[per_scenario."<its scenario>"]`, its axis coordinates, `--set`.
//!
//! A grid whose rows need different budgets (say, the paper's solvers at a
//! fixed budget beside the native path at a converged one) is written as
//! groups, each a sub-grid of its own; the grid's runs are their union:
//!
//! ```toml
//! name = "table4"
//! [base]                           # shared by every group
//! eval.checkpoints = 20
//! [[group]]
//! description = "optional text"
//! base = { "maql.episodes" = 400 } # then this group's base
//! axes = { algorithm = ["maql"], lp = ["ds", "ipm"], seed = [1, 2] }
//! [group.per_scenario."5v5"]       # this group's per-scenario overrides
//! "maql.episodes" = 100
//! ```
//!
//! With groups, `[axes]` and `[per_scenario]` belong inside each group.

use std::collections::BTreeMap;
use std::path::Path;

use serde::Deserialize;

use crate::input::Override;
use crate::learn::Algorithm;
use crate::run::config::{canonical_key, set_dotted};
use crate::run::{ResolvedRun, RunConfig, record};
use crate::store;
use crate::{Error, Result};

/// The grid file as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct GridFile {
    name: String,
    #[serde(default)]
    description: Option<String>,
    #[serde(default)]
    figures_dir: Option<String>,
    #[serde(default)]
    base: toml::Table,
    #[serde(default)]
    axes: toml::Table,
    #[serde(default)]
    per_scenario: toml::Table,
    #[serde(default)]
    group: Vec<GroupFile>,
}

/// One `[[group]]`: a sub-grid with its own base, axes and per-scenario
/// overrides, on top of the file's `[base]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct GroupFile {
    #[serde(default)]
    #[allow(dead_code)] // documentation for the reader of the grid file
    description: Option<String>,
    #[serde(default)]
    base: toml::Table,
    #[serde(default)]
    axes: toml::Table,
    #[serde(default)]
    per_scenario: toml::Table,
}

/// The most runs one grid expands to (each holds its resolved config and
/// game; a larger study is several grids).
pub const MAX_GRID_RUNS: usize = 20_000;

/// The longest run id: it names the run's directory, and a directory name
/// has at most 255 bytes (NAME_MAX on Linux and macOS).
pub const MAX_RUN_ID_BYTES: usize = 255;

/// The axes with their own meaning; every other axis is a config key.
const NAMED_AXES: [&str; 4] = ["scenario", "algorithm", "lp", "seed"];

/// One expanded run of a grid.
#[derive(Debug, Clone)]
pub struct GridRun {
    /// The store's ids (run id, grid name, extra coordinates, hash).
    pub ids: store::RunIds,
    pub resolved: ResolvedRun,
    /// The resolved config as written to `config.toml`.
    pub config_toml: String,
}

impl GridRun {
    /// Training episodes of the run's learner (M2AC: per thread).
    pub fn episodes(&self) -> usize {
        self.resolved.episodes()
    }

    /// Training episodes over all threads (M2AC trains N threads).
    pub fn total_episodes(&self) -> usize {
        self.resolved.total_episodes()
    }
}

/// A parsed, expanded and fully validated grid.
#[derive(Debug, Clone)]
pub struct Grid {
    pub name: String,
    pub description: Option<String>,
    /// A second home for the grid's figures (key `figures_dir`, resolved
    /// against the grid file's directory): the main grid's go to the
    /// repository's `figures/`, which paper.md embeds.
    pub figures_dir: Option<std::path::PathBuf>,
    /// The runs, sorted by run id (the order sharding counts in).
    pub runs: Vec<GridRun>,
}

/// Flattens a TOML table into (dotted key, leaf value) pairs; arrays are
/// leaves.
fn flatten(prefix: &str, table: &toml::Table, out: &mut Vec<(String, toml::Value)>) {
    for (k, v) in table {
        let key = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(t) => flatten(&key, t, out),
            other => out.push((key, other.clone())),
        }
    }
}

/// The reason part of an input error (drops a `line …, column …:` prefix
/// that points into a generated text rather than the user's file).
fn reason(e: &Error) -> String {
    let msg = match e {
        Error::Input { message, .. } => message.clone(),
        other => other.to_string(),
    };
    match msg.split_once(": ") {
        Some((head, rest)) if head.starts_with("line ") && head.contains("column") => {
            rest.to_string()
        }
        _ => msg,
    }
}

/// Checks one assignment on its own against the config schema (unknown key,
/// wrong type), so the error names the grid file and the key.
fn check_assignment(origin: &str, key: &str, value: &toml::Value) -> Result<()> {
    let mut table = toml::Table::new();
    set_dotted(&mut table, key, value.clone()).map_err(|e| Error::input(origin, reason(&e)))?;
    let mut config =
        RunConfig::from_table(table, origin).map_err(|e| Error::input(origin, reason(&e)))?;
    // A learner key is checked against its learner's rules here, so a bad
    // `--set maql.episodes=0` is blamed on the assignment, not on the grid.
    if let Some(a) = crate::learn::Algorithm::ALL
        .iter()
        .find(|a| key.starts_with(&format!("{}.", a.as_str())))
    {
        config.algorithm = *a;
        config
            .learner()
            .validate(origin)
            .map_err(|e| Error::input(origin, reason(&e)))?;
    }
    Ok(())
}

/// A readable, short form of an axis value for run ids (`0.1`, `ds`).
fn short_value(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        toml::Value::Array(a) => a.iter().map(short_value).collect::<Vec<_>>().join("x"),
        other => other.to_string(),
    }
}

/// The short name of an axis key for run ids (`params.w_member` → `w_member`).
fn short_key(key: &str) -> &str {
    key.strip_prefix("params.").unwrap_or(key)
}

/// A JSON scalar of a TOML value (for the `axes` column).
fn json_value(v: &toml::Value) -> serde_json::Value {
    match v {
        toml::Value::String(s) => s.clone().into(),
        toml::Value::Integer(i) => (*i).into(),
        toml::Value::Float(f) => serde_json::Number::from_f64(*f)
            .map_or(serde_json::Value::Null, serde_json::Value::Number),
        toml::Value::Boolean(b) => (*b).into(),
        toml::Value::Array(a) => a.iter().map(json_value).collect(),
        other => other.to_string().into(),
    }
}

/// The learner a dotted key belongs to, if it is a learner table's key.
fn learner_of(key: &str) -> Option<Algorithm> {
    key.split('.').next().and_then(|k| k.parse().ok())
}

/// A scenario file path of a grid, resolved against the grid file's
/// directory `dir`; a name, an absolute path, or a path that exists only
/// relative to the working directory (grids written before this rule) is
/// kept as it is.
fn grid_relative(dir: &Path, scenario: &str) -> String {
    let path = Path::new(scenario);
    if dir.as_os_str().is_empty()
        || crate::game::scenario::is_builtin_name(scenario)
        || path.is_absolute()
    {
        return scenario.to_string();
    }
    let beside = dir.join(path);
    if beside.exists() || !path.exists() {
        beside.display().to_string()
    } else {
        scenario.to_string()
    }
}

/// Where a grid comes from: the file named in errors, the grid's name, and
/// the directory its scenario paths are relative to.
#[derive(Clone, Copy)]
struct GridSource<'a> {
    file: &'a str,
    name: &'a str,
    dir: &'a Path,
}

/// Expands one group (or the whole grid without groups) into `runs`:
/// `base_pairs` are the flattened base assignments already checked,
/// `prefix` names the group in errors (`group[2].`, or empty).
fn expand(
    source: &GridSource,
    prefix: &str,
    base_pairs: &[(String, toml::Value)],
    group: &GroupFile,
    set_pairs: &[Override],
    runs: &mut BTreeMap<String, GridRun>,
    games: &mut BTreeMap<String, crate::game::Game>,
) -> Result<()> {
    let file = source.file;
    let axes = group_axes(file, prefix, &group.axes)?;
    refuse_set_on_axes(file, prefix, &axes, set_pairs)?;

    // Base config (defaults + [base]) to know the unset named axes.
    let mut base_table = toml::Table::new();
    for (key, value) in base_pairs {
        set_dotted(&mut base_table, key, value.clone())?;
    }
    let base = RunConfig::from_table(base_table.clone(), &format!("{file} [{prefix}base]"))?;
    let named = |axis: &str, default: toml::Value| -> Vec<toml::Value> {
        axes.get(axis).cloned().unwrap_or_else(|| vec![default])
    };
    let scenarios = named("scenario", base.scenario.clone().into());
    let algorithms = named("algorithm", base.algorithm.as_str().into());
    let lps = named("lp", base.lp.as_str().into());
    let seeds = named("seed", toml::Value::Integer(base.seed as i64));

    let scenario_names: Vec<String> = scenarios.iter().map(short_value).collect();
    let per_scenario = group_per_scenario(file, prefix, group, &scenario_names)?;

    // The cartesian product, in axis order; the extra axes vary fastest.
    let mut dims: Vec<(&str, &Vec<toml::Value>)> = vec![
        ("scenario", &scenarios),
        ("algorithm", &algorithms),
        ("lp", &lps),
        ("seed", &seeds),
    ];
    dims.extend(
        axes.iter()
            .filter(|(k, _)| !NAMED_AXES.contains(&k.as_str()))
            .map(|(k, v)| (k.as_str(), v)),
    );
    let combos = cartesian_product(file, prefix, &dims, runs.len())?;

    let context = RunContext {
        source,
        prefix,
        base_table: &base_table,
        per_scenario: &per_scenario,
        set_pairs,
    };
    for combo in combos {
        expand_run(&context, combo, runs, games)?;
    }
    Ok(())
}

/// A group's `[axes]`, checked, by canonical key.
fn group_axes(
    file: &str,
    prefix: &str,
    axes_table: &toml::Table,
) -> Result<BTreeMap<String, Vec<toml::Value>>> {
    let mut axis_pairs = Vec::new();
    flatten("", axes_table, &mut axis_pairs);
    let mut axes: BTreeMap<String, Vec<toml::Value>> = BTreeMap::new();
    for (key, value) in axis_pairs {
        let origin = format!("{file}: key `{prefix}axes.{key}`");
        let toml::Value::Array(values) = value else {
            return Err(Error::input(
                origin,
                "expected a list of values, e.g. [1, 2]",
            ));
        };
        if values.is_empty() {
            return Err(Error::input(origin, "expected a non-empty list"));
        }
        for v in &values {
            check_assignment(&origin, &key, v)?;
        }
        // `w_member` and `params.w_member` are the same axis, and so
        // are an old and a new spelling of a learner key.
        let canonical = canonical_key(&key);
        if axes.insert(canonical.clone(), values).is_some() {
            return Err(Error::input(
                origin,
                format!("axis `{canonical}` given twice"),
            ));
        }
    }
    Ok(axes)
}

/// `--set` on an axis would override every coordinate while the run ids
/// and the `axes` column kept the axis values: refused.
fn refuse_set_on_axes(
    file: &str,
    prefix: &str,
    axes: &BTreeMap<String, Vec<toml::Value>>,
    set_pairs: &[Override],
) -> Result<()> {
    for o in set_pairs {
        let canonical = canonical_key(&o.key);
        if axes.contains_key(&canonical) {
            return Err(Error::input(
                o.origin(),
                format!(
                    "`{}` is also an axis of the grid ({file}: key `{prefix}axes.{}`), and \
                     --set would give every run the same value under the axis' labels; drop \
                     the --set to sweep the axis, or set the axis to the one value in the \
                     grid file",
                    o.key,
                    short_key(&canonical)
                ),
            ));
        }
    }
    Ok(())
}

/// A group's `[per_scenario."<name>"]` tables, flattened and checked, by
/// scenario name.
fn group_per_scenario(
    file: &str,
    prefix: &str,
    group: &GroupFile,
    scenario_names: &[String],
) -> Result<BTreeMap<String, Vec<(String, toml::Value)>>> {
    let mut per_scenario: BTreeMap<String, Vec<(String, toml::Value)>> = BTreeMap::new();
    for (name, table) in &group.per_scenario {
        let origin = format!("{file}: key `{prefix}per_scenario.{name}`");
        let toml::Value::Table(table) = table else {
            return Err(Error::input(origin, "expected a table of config overrides"));
        };
        if !scenario_names.contains(name) {
            return Err(Error::input(
                origin,
                format!(
                    "not one of the grid's scenarios ({})",
                    scenario_names.join(", ")
                ),
            ));
        }
        let mut pairs = Vec::new();
        flatten("", table, &mut pairs);
        for (key, value) in &pairs {
            check_assignment(
                &format!("{file}: key `{prefix}per_scenario.{name}.{key}`"),
                key,
                value,
            )?;
        }
        per_scenario.insert(name.clone(), pairs);
    }
    Ok(per_scenario)
}

/// The cartesian product of `dims`, in their order (the last varies
/// fastest), refused before anything is allocated for it when it would
/// take the grid (already `runs_so_far` runs) past `MAX_GRID_RUNS`.
fn cartesian_product(
    file: &str,
    prefix: &str,
    dims: &[(&str, &Vec<toml::Value>)],
    runs_so_far: usize,
) -> Result<Vec<Vec<(String, toml::Value)>>> {
    let combos_len = dims
        .iter()
        .try_fold(1usize, |acc, (_, v)| acc.checked_mul(v.len()))
        .unwrap_or(usize::MAX);
    if runs_so_far.saturating_add(combos_len) > MAX_GRID_RUNS {
        let shape: Vec<String> = dims
            .iter()
            .filter(|(_, v)| v.len() > 1)
            .map(|(k, v)| format!("{} {k}", v.len()))
            .collect();
        return Err(Error::input(
            format!("{file}: key `{prefix}axes`"),
            format!(
                "the axes' product ({}) makes more than {MAX_GRID_RUNS} runs, the most one grid \
                 holds; split it into several grids",
                shape.join(" × ")
            ),
        ));
    }
    let mut combos: Vec<Vec<(String, toml::Value)>> = vec![Vec::new()];
    for &(key, values) in dims {
        combos = combos
            .into_iter()
            .flat_map(|c| {
                values.iter().map(move |v| {
                    let mut c = c.clone();
                    c.push((key.to_string(), v.clone()));
                    c
                })
            })
            .collect();
    }
    Ok(combos)
}

/// What every run of one group is built from, besides its coordinates.
struct RunContext<'a> {
    source: &'a GridSource<'a>,
    prefix: &'a str,
    base_table: &'a toml::Table,
    per_scenario: &'a BTreeMap<String, Vec<(String, toml::Value)>>,
    set_pairs: &'a [Override],
}

/// Resolves the run at one coordinate `combo` (scenario, algorithm, lp,
/// seed, then the extra axes) and adds it to `runs` under its run id;
/// runs on one game share that game's tables through `games`.
fn expand_run(
    context: &RunContext,
    combo: Vec<(String, toml::Value)>,
    runs: &mut BTreeMap<String, GridRun>,
    games: &mut BTreeMap<String, crate::game::Game>,
) -> Result<()> {
    let RunContext {
        source,
        prefix,
        base_table,
        per_scenario,
        set_pairs,
    } = *context;
    let file = source.file;
    let scenario = short_value(&combo[0].1);
    let algorithm: Algorithm = short_value(&combo[1].1)
        .parse()
        .map_err(|e: String| Error::input(format!("{file}: key `{prefix}axes.algorithm`"), e))?;
    let label = combo
        .iter()
        .map(|(k, v)| format!("{}={}", short_key(k), short_value(v)))
        .collect::<Vec<_>>()
        .join(", ");
    let origin = format!("{file} (run {label})");
    let mut table = base_table.clone();
    for (key, value) in per_scenario.get(&scenario).into_iter().flatten() {
        set_dotted(&mut table, key, value.clone())?;
    }
    let mut readable = Vec::new();
    let mut axes_json = serde_json::Map::new();
    for (key, value) in &combo {
        // M2AC has no LP: its lp coordinate is not set (one run).
        if (key == "lp" || key == "lp_solver") && !algorithm.uses_lp() {
            continue;
        }
        // Another learner's keys do not change this run.
        if learner_of(key).is_some_and(|a| a != algorithm) {
            continue;
        }
        set_dotted(&mut table, key, value.clone())?;
        if !NAMED_AXES.contains(&key.as_str()) {
            // The solver is already in the run id's learner part.
            if key != "lp_solver" {
                readable.push(format!("{}{}", short_key(key), short_value(value)));
            }
            axes_json.insert(short_key(key).to_string(), json_value(value));
        }
    }
    // A scenario file named in the grid is relative to the grid file.
    if let Some(toml::Value::String(path)) = table.get("scenario") {
        let resolved = grid_relative(source.dir, path);
        table.insert("scenario".into(), resolved.into());
    }
    for o in set_pairs {
        set_dotted(&mut table, &o.key, o.value.clone())?;
    }
    let config = RunConfig::from_table(table, &origin)?;
    // Runs on one game (same tracks and parameters) share it: a grid over
    // seeds and learners builds and holds one copy, not one per run.
    let resolved = config.resolve_shared(&origin, games)?;
    // Another physics is a different game: its rows always say so, so
    // that no table pools them with `jsr` rows (SPEC §1.10).
    let physics = resolved.game.physics();
    if physics != crate::game::Physics::Jsr && !axes_json.contains_key("physics") {
        readable.push(format!("physics{physics}"));
        axes_json.insert("physics".into(), physics.as_str().into());
    }
    let (run_id, config_hash) = record::run_id(&resolved, &readable);
    check_run_id_length(source, prefix, &run_id, &resolved, &combo)?;
    let config_toml = resolved.resolved_toml();
    runs.entry(run_id.clone()).or_insert(GridRun {
        ids: store::RunIds {
            run_id,
            grid: source.name.to_string(),
            axes: serde_json::Value::Object(axes_json).to_string(),
            config_hash,
        },
        resolved,
        config_toml,
    });
    Ok(())
}

/// Refuses a run id longer than a directory name may be, before anything
/// trains, naming what makes it long: the scenario's name (the longest part
/// of most ids) or the extra axis with the longest value.
fn check_run_id_length(
    source: &GridSource,
    prefix: &str,
    run_id: &str,
    resolved: &ResolvedRun,
    combo: &[(String, toml::Value)],
) -> Result<()> {
    if run_id.len() <= MAX_RUN_ID_BYTES {
        return Ok(());
    }
    let name = resolved.game.name();
    let over = run_id.len() - MAX_RUN_ID_BYTES;
    let longest_axis = combo
        .iter()
        .filter(|(k, _)| !NAMED_AXES.contains(&k.as_str()))
        .map(|(k, v)| (k, short_key(k).len() + short_value(v).len()))
        .max_by_key(|(_, len)| *len);
    let head: String = run_id.chars().take(60).collect();
    let (key, what) = match longest_axis {
        Some((key, len)) if len > name.len() => (
            format!("{}axes.{key}", prefix),
            format!("a shorter value of axis `{key}` (at least {over} bytes shorter)"),
        ),
        _ => (
            format!("{}axes.scenario", prefix),
            format!(
                "a shorter name for scenario `{}` (its key `name`, now {} bytes; at least \
                 {over} bytes shorter)",
                resolved.config.scenario,
                name.len()
            ),
        ),
    };
    Err(Error::input(
        format!("{}: key `{key}`", source.file),
        format!(
            "the run id `{head}…` would be {} bytes, more than the {MAX_RUN_ID_BYTES} bytes a \
             run's directory name may have; {what} fits",
            run_id.len()
        ),
    ))
}

impl Grid {
    /// Reads, expands and validates the grid in `path`; `overrides` are
    /// `--set key=value` assignments applied to every run.
    pub fn load(path: &Path, overrides: &[String]) -> Result<Grid> {
        let text = crate::input::read_file(path)?;
        let base = path.parent().unwrap_or(Path::new(""));
        let mut grid = Grid::parse_in(&text, &path.display().to_string(), overrides, base)?;
        grid.figures_dir = grid.figures_dir.map(|d| base.join(d));
        Ok(grid)
    }

    /// [`Grid::load`] from text; `file` names it in errors; scenario paths
    /// stay relative to the working directory.
    pub fn parse(text: &str, file: &str, overrides: &[String]) -> Result<Grid> {
        Grid::parse_in(text, file, overrides, Path::new(""))
    }

    /// [`Grid::parse`] with scenario file paths relative to `dir`.
    pub fn parse_in(text: &str, file: &str, overrides: &[String], dir: &Path) -> Result<Grid> {
        let raw: GridFile = toml::from_str(text)
            .map_err(|e| Error::input(file, crate::input::toml_error_paragraph(&e, text)))?;
        if raw.name.is_empty()
            || !raw
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || matches!(c, '.' | '-' | '_'))
            || raw.name.starts_with('.')
        {
            return Err(Error::input(
                format!("{file}: key `name`"),
                "expected a non-empty directory name of letters, digits, `.`, `-`, `_`",
            ));
        }

        // [base]
        let mut base_pairs = Vec::new();
        flatten("", &raw.base, &mut base_pairs);
        for (key, value) in &base_pairs {
            check_assignment(&format!("{file}: key `base.{key}`"), key, value)?;
        }

        // --set
        let set_pairs = Override::parse_all(overrides)?;
        for o in &set_pairs {
            check_assignment(&o.origin(), &o.key, &o.value)?;
        }

        let source = GridSource {
            file,
            name: &raw.name,
            dir,
        };
        // A grid without axes would silently train one all-default run.
        let no_axes = |origin: String| {
            Error::input(
                origin,
                "a grid needs at least one axis, e.g. scenario = [\"3v3\"] or seed = [1, 2]; \
                 an empty grid would train one run of the defaults",
            )
        };
        if raw.group.is_empty() && raw.axes.is_empty() {
            return Err(no_axes(format!("{file}: key `axes`")));
        }
        let mut runs: BTreeMap<String, GridRun> = BTreeMap::new();
        let mut games = BTreeMap::new();
        if raw.group.is_empty() {
            let top = GroupFile {
                description: None,
                base: toml::Table::new(),
                axes: raw.axes.clone(),
                per_scenario: raw.per_scenario.clone(),
            };
            expand(&source, "", &base_pairs, &top, &set_pairs, &mut runs, &mut games)?;
        } else {
            for key in ["axes", "per_scenario"] {
                let given = if key == "axes" {
                    &raw.axes
                } else {
                    &raw.per_scenario
                };
                if !given.is_empty() {
                    return Err(Error::input(
                        format!("{file}: key `{key}`"),
                        "a grid with [[group]] tables takes its axes and per_scenario \
                         overrides inside each group",
                    ));
                }
            }
            for (i, group) in raw.group.iter().enumerate() {
                let prefix = format!("group[{}].", i + 1);
                let mut pairs = base_pairs.clone();
                let mut own = Vec::new();
                flatten("", &group.base, &mut own);
                for (key, value) in &own {
                    check_assignment(&format!("{file}: key `{prefix}base.{key}`"), key, value)?;
                }
                pairs.extend(own);
                if group.axes.is_empty() {
                    return Err(no_axes(format!("{file}: key `{prefix}axes`")));
                }
                expand(&source, &prefix, &pairs, group, &set_pairs, &mut runs, &mut games)?;
            }
        }
        // Runs are grouped by scenario name in the tables and the report:
        // one name, one game (the tracks; parameters may vary by axis).
        let mut tracks: BTreeMap<String, (String, String)> = BTreeMap::new();
        for run in runs.values() {
            let game = &run.resolved.game;
            let mut scenario = game.scenario().clone();
            scenario.params = Default::default();
            scenario.description = String::new();
            let data = toml::to_string(&scenario).unwrap_or_default();
            let name = game.name().to_string();
            let source = run.resolved.config.scenario.clone();
            match tracks.get(&name) {
                Some((seen, first)) if *seen != data => {
                    return Err(Error::input(
                        format!("{file}: key `scenario`"),
                        format!(
                            "`{first}` and `{source}` are different scenarios with the same name \
                             `{name}`; runs are grouped by name, so give them different names"
                        ),
                    ));
                }
                Some(_) => {}
                None => {
                    tracks.insert(name, (data, source));
                }
            }
        }
        if raw.figures_dir.as_deref() == Some("") {
            return Err(Error::input(
                format!("{file}: key `figures_dir`"),
                "expected a directory path (relative to the grid file)",
            ));
        }
        Ok(Grid {
            name: raw.name,
            description: raw.description,
            figures_dir: raw.figures_dir.map(std::path::PathBuf::from),
            runs: runs.into_values().collect(),
        })
    }

    /// The runs of shard `k` of `n` (1-based): run index % n == k − 1 over
    /// the sorted run list, so shards are disjoint and cover the grid.
    pub fn shard(&self, k: usize, n: usize) -> Vec<&GridRun> {
        self.runs
            .iter()
            .enumerate()
            .filter(|(i, _)| i % n == k - 1)
            .map(|(_, r)| r)
            .collect()
    }
}

/// Parses `--shard K/N` (1 ≤ K ≤ N).
pub fn parse_shard(s: &str) -> Result<(usize, usize)> {
    let bad = || {
        Error::input(
            format!("--shard {s}"),
            "expected K/N with 1 <= K <= N, e.g. 2/4",
        )
    };
    let (k, n) = s.split_once('/').ok_or_else(bad)?;
    let k: usize = k.trim().parse().map_err(|_| bad())?;
    let n: usize = n.trim().parse().map_err(|_| bad())?;
    if k == 0 || n == 0 || k > n {
        return Err(bad());
    }
    Ok((k, n))
}
