//! The results store: seven Parquet tables per run, and the same seven
//! merged across the complete runs of a grid (SPEC §4).
//!
//! A run directory holds `config.toml` (the resolved config whose hash is
//! part of the run id), one `<table>.parquet` per [`Table`] and, written
//! last, the [`COMPLETE`] marker: a directory without the marker is never
//! counted. Every file is written to a temporary name in the same directory
//! and renamed into place, so a reader never sees half a file.
//!
//! Column types are deliberately plain so that pandas/pyarrow, polars and
//! DuckDB read them without extensions: `String` → Utf8, `i64` → Int64,
//! `f64` → Float64, `Option<i64>` → nullable Int64. Readers check every
//! column's name and type and name the file in their errors.
//!
//! The tables, their rows and their files are here; a run's identity and
//! its directory (the manifest, what counts as complete, merging) are in
//! `store/run_dir.rs`, re-exported here.

use std::fmt;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use polars::prelude::{Column, DataFrame, DataType, ParquetReader, ParquetWriter, SerReader};
use serde::{Deserialize, Serialize};

use crate::fsio::{io_error, write_atomic, write_atomic_with};
use crate::{Error, Result};

// Run ids, run directories and their checks, merging: `run_dir.rs`.
mod run_dir;
pub use run_dir::*;

/// The version of the tables' schema this build writes (column
/// `runs.schema_version`). Older versions are read and upgraded in memory:
/// version 1 had no `schema_version` column; versions 1–2 had no
/// `train_cpu_seconds` (read as NaN), `blue_exploitability` and `nash_conv`
/// (read as null) in `runs`; versions 1–3 had no `worker_threads` and
/// `concurrent_runs` (read as null); versions 1–4 had no `lp_form` (read as
/// "joint", the only form then) and `exact_seconds` (read as null); versions
/// 1–5 had no `physics` (read as "jsr", the only physics then); versions
/// 1–6 had no `learner_lp_form` and wrote a factored learner's solver as
/// `lp_solver = "<solver>+factored"` (split into the two columns on read,
/// in [`upgrade_runs`]).
pub const SCHEMA_VERSION: i64 = 7;

/// The metric names of the `curves` table (column `metric`).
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
    /// Exact exploitability of the learner's Blue policy, max_π J(π, μ) − V*_0
    /// (learners with a Blue policy only).
    pub const BLUE_EXPLOITABILITY: &str = "blue_exploitability";
    /// Red plus Blue exploitability.
    pub const NASH_CONV: &str = "nash_conv";
    /// Cumulative training wall seconds at the checkpoint.
    pub const TRAIN_SECONDS: &str = "train_seconds";
    /// Cumulative training CPU seconds (every thread of the run).
    pub const TRAIN_CPU_SECONDS: &str = "train_cpu_seconds";
    /// Cumulative training environment steps (all threads).
    pub const ENV_STEPS: &str = "env_steps";

    /// The metrics that are wall-clock measurements: the only numbers that
    /// differ between two runs of the same config and seed.
    pub const TIMINGS: [&str; 2] = [TRAIN_SECONDS, TRAIN_CPU_SECONDS];
}

/// A series of the `decision_rewards` table (column `series`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Series {
    /// M2AC's actor n against Blue n (`thread-<n>`).
    Thread(usize),
    /// A single-view learner's (every learner but M2AC) Red against its
    /// own Blue (`lp-policy`, named when only the LP learners had one).
    LpPolicy,
    /// Red's decision policy against the equilibrium Blue (`decision-vs-mpe`).
    DecisionVsMpe,
    /// The exact equilibrium (`mpe`).
    Mpe,
}

impl fmt::Display for Series {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Series::Thread(n) => write!(f, "thread-{n}"),
            Series::LpPolicy => f.write_str("lp-policy"),
            Series::DecisionVsMpe => f.write_str("decision-vs-mpe"),
            Series::Mpe => f.write_str("mpe"),
        }
    }
}

impl FromStr for Series {
    type Err = String;

    fn from_str(s: &str) -> std::result::Result<Self, Self::Err> {
        match s {
            "lp-policy" => Ok(Series::LpPolicy),
            "decision-vs-mpe" => Ok(Series::DecisionVsMpe),
            "mpe" => Ok(Series::Mpe),
            _ => s
                .strip_prefix("thread-")
                .and_then(|n| n.parse().ok())
                .map(Series::Thread)
                .ok_or_else(|| format!("unknown decision-reward series {s:?}")),
        }
    }
}

/// The form of the LPs a learner solves while training and deciding (column
/// `runs.learner_lp_form`): the joint form's N^M-column games, the factored
/// form's restricted games (M2DQN's additive head, SPEC §1.8), or none.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LearnerLpForm {
    Joint,
    Factored,
    /// A learner without LPs, or a reference row.
    None,
}

impl LearnerLpForm {
    /// Every form, in column order of the report's keys.
    pub const ALL: [LearnerLpForm; 3] = [
        LearnerLpForm::Joint,
        LearnerLpForm::Factored,
        LearnerLpForm::None,
    ];

    /// The stored spelling.
    pub fn as_str(&self) -> &'static str {
        match self {
            LearnerLpForm::Joint => "joint",
            LearnerLpForm::Factored => "factored",
            LearnerLpForm::None => "none",
        }
    }

    /// How the solver of a run in this form is shown: `native+factored` for
    /// the factored form's restricted games, the plain name otherwise.
    pub fn solver_label(&self, lp_solver: &str) -> String {
        match self {
            LearnerLpForm::Factored => format!("{lp_solver}+factored"),
            _ => lp_solver.to_string(),
        }
    }
}

impl fmt::Display for LearnerLpForm {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for LearnerLpForm {
    type Err = String;

    fn from_str(s: &str) -> std::result::Result<Self, Self::Err> {
        LearnerLpForm::ALL
            .into_iter()
            .find(|f| f.as_str() == s)
            .ok_or_else(|| format!("holds {s:?}, expected \"joint\", \"factored\" or \"none\""))
    }
}

/// The marker file written last into a finished run directory.
pub const COMPLETE: &str = "COMPLETE";

/// The resolved config file of a run directory.
pub const CONFIG_FILE: &str = "config.toml";

/// One Parquet table. File name in a run dir and in the merged grid dir:
/// `"<name>.parquet"`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Table {
    Runs,
    Curves,
    Decisions,
    Policy,
    Forecast,
    DecisionRewards,
    Threads,
}

impl Table {
    /// Every table, in file order.
    pub const ALL: [Table; 7] = [
        Table::Runs,
        Table::Curves,
        Table::Decisions,
        Table::Policy,
        Table::Forecast,
        Table::DecisionRewards,
        Table::Threads,
    ];

    /// The table's name (the file stem).
    pub fn name(&self) -> &'static str {
        match self {
            Table::Runs => "runs",
            Table::Curves => "curves",
            Table::Decisions => "decisions",
            Table::Policy => "policy",
            Table::Forecast => "forecast",
            Table::DecisionRewards => "decision_rewards",
            Table::Threads => "threads",
        }
    }

    /// The table's file name, `<name>.parquet`.
    pub fn file_name(&self) -> String {
        format!("{}.parquet", self.name())
    }

    /// The table's file inside `dir` (a run dir or a grid dir).
    pub fn path_in(&self, dir: &Path) -> PathBuf {
        dir.join(self.file_name())
    }
}

impl std::fmt::Display for Table {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

// ---------------------------------------------------------------------------
// Cells: the four column types
// ---------------------------------------------------------------------------

/// A Rust type stored as one Parquet column type.
trait Cell: Sized + Clone {
    /// The polars dtype of the column.
    fn dtype() -> DataType;
    /// True if the column may hold nulls.
    fn nullable() -> bool {
        false
    }
    /// Builds the column.
    fn column(name: &str, values: Vec<Self>) -> Column;
    /// Reads the column back (its dtype already checked).
    fn read(column: &Column) -> std::result::Result<Vec<Self>, String>;
}

fn no_nulls<T>(values: impl Iterator<Item = Option<T>>) -> std::result::Result<Vec<T>, String> {
    values
        .map(|v| v.ok_or_else(|| "holds a null in a non-nullable column".to_string()))
        .collect()
}

impl Cell for String {
    fn dtype() -> DataType {
        DataType::String
    }
    fn column(name: &str, values: Vec<Self>) -> Column {
        Column::new(name.into(), values)
    }
    fn read(column: &Column) -> std::result::Result<Vec<Self>, String> {
        let ca = column.str().map_err(|e| e.to_string())?;
        no_nulls(ca.iter().map(|v| v.map(str::to_string)))
    }
}

impl Cell for i64 {
    fn dtype() -> DataType {
        DataType::Int64
    }
    fn column(name: &str, values: Vec<Self>) -> Column {
        Column::new(name.into(), values)
    }
    fn read(column: &Column) -> std::result::Result<Vec<Self>, String> {
        let ca = column.i64().map_err(|e| e.to_string())?;
        no_nulls(ca.iter())
    }
}

impl Cell for f64 {
    fn dtype() -> DataType {
        DataType::Float64
    }
    fn column(name: &str, values: Vec<Self>) -> Column {
        Column::new(name.into(), values)
    }
    fn read(column: &Column) -> std::result::Result<Vec<Self>, String> {
        let ca = column.f64().map_err(|e| e.to_string())?;
        no_nulls(ca.iter())
    }
}

impl Cell for LearnerLpForm {
    fn dtype() -> DataType {
        DataType::String
    }
    fn column(name: &str, values: Vec<Self>) -> Column {
        Column::new(name.into(), values.iter().map(|v| v.as_str()).collect::<Vec<_>>())
    }
    fn read(column: &Column) -> std::result::Result<Vec<Self>, String> {
        String::read(column)?.iter().map(|v| v.parse()).collect()
    }
}

impl Cell for Option<i64> {
    fn dtype() -> DataType {
        DataType::Int64
    }
    fn nullable() -> bool {
        true
    }
    fn column(name: &str, values: Vec<Self>) -> Column {
        Column::new(name.into(), values)
    }
    fn read(column: &Column) -> std::result::Result<Vec<Self>, String> {
        let ca = column.i64().map_err(|e| e.to_string())?;
        Ok(ca.iter().collect())
    }
}

impl Cell for Option<f64> {
    fn dtype() -> DataType {
        DataType::Float64
    }
    fn nullable() -> bool {
        true
    }
    fn column(name: &str, values: Vec<Self>) -> Column {
        Column::new(name.into(), values)
    }
    fn read(column: &Column) -> std::result::Result<Vec<Self>, String> {
        let ca = column.f64().map_err(|e| e.to_string())?;
        Ok(ca.iter().collect())
    }
}

/// One row type of one [`Table`].
pub trait Record: Sized + Clone {
    /// The table the rows belong to.
    const TABLE: Table;
    /// Column names and polars dtypes, in file order.
    fn schema() -> Vec<(&'static str, DataType)>;
    /// The rows as a data frame.
    fn to_frame(rows: &[Self]) -> Result<DataFrame>;
    /// Rows from a data frame whose schema is checked first; `path` names
    /// the file in errors.
    fn from_frame(df: &DataFrame, path: &Path) -> Result<Vec<Self>>;
}

fn table_error(path: &Path, message: impl Into<String>) -> Error {
    Error::Table {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

/// The schema version of a data frame: its `schema_version` column's first
/// row (runs table); `None` without the column or without rows.
fn schema_version_of(df: &DataFrame) -> Option<i64> {
    let column = df.column("schema_version").ok()?;
    // (`get(0)` panics on an empty column: a table of zero runs.)
    column.i64().ok()?.iter().next().flatten()
}

/// A schema mismatch, with the version the file was written by.
fn schema_error(df: &DataFrame, path: &Path, message: String) -> Error {
    let version = schema_version_of(df).map_or_else(
        || "an older build".to_string(),
        |v| format!("results schema version {v}"),
    );
    table_error(
        path,
        format!(
            "{message}: the table was written by {version}; this build reads versions 1 to \
             {SCHEMA_VERSION} — rerun the grid's sweep with this build to rewrite it"
        ),
    )
}

/// Checks that `df` has exactly the columns of `schema`, in any order.
fn check_schema(df: &DataFrame, schema: &[(&str, DataType)], path: &Path) -> Result<()> {
    for (name, dtype) in schema {
        let column = df
            .column(name)
            .map_err(|_| schema_error(df, path, format!("missing column `{name}` ({dtype})")))?;
        if column.dtype() != dtype {
            return Err(schema_error(
                df,
                path,
                format!(
                    "column `{name}` has type {}, expected {dtype}",
                    column.dtype()
                ),
            ));
        }
    }
    for name in df.get_column_names() {
        if !schema.iter().any(|(n, _)| *n == name.as_str()) {
            return Err(schema_error(
                df,
                path,
                format!("unexpected column `{name}`"),
            ));
        }
    }
    Ok(())
}

/// Defines a record struct and its [`Record`] impl from one field list, so
/// the struct, the schema and the reader/writer can never disagree.
macro_rules! record {
    (
        $(#[$meta:meta])*
        pub struct $name:ident in $table:ident {
            $( $(#[$fmeta:meta])* pub $field:ident : $ty:ty, )*
        }
    ) => {
        $(#[$meta])*
        #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
        pub struct $name {
            $( $(#[$fmeta])* pub $field: $ty, )*
        }

        impl Record for $name {
            const TABLE: Table = Table::$table;

            fn schema() -> Vec<(&'static str, DataType)> {
                vec![$( (stringify!($field), <$ty as Cell>::dtype()), )*]
            }

            fn to_frame(rows: &[Self]) -> Result<DataFrame> {
                let columns = vec![$(
                    <$ty as Cell>::column(
                        stringify!($field),
                        rows.iter().map(|r| r.$field.clone()).collect(),
                    ),
                )*];
                DataFrame::new(rows.len(), columns).map_err(|e| Error::Table {
                    path: PathBuf::from(Table::$table.file_name()),
                    message: e.to_string(),
                })
            }

            fn from_frame(df: &DataFrame, path: &Path) -> Result<Vec<Self>> {
                check_schema(df, &Self::schema(), path)?;
                $(
                    let column = df.column(stringify!($field)).map_err(|e| {
                        table_error(path, e.to_string())
                    })?;
                    if !<$ty as Cell>::nullable() && column.null_count() > 0 {
                        return Err(table_error(
                            path,
                            format!("column `{}` holds nulls", stringify!($field)),
                        ));
                    }
                    let $field: Vec<$ty> = <$ty as Cell>::read(column).map_err(|m| {
                        table_error(path, format!("column `{}` {m}", stringify!($field)))
                    })?;
                )*
                Ok((0..df.height())
                    .map(|i| $name { $( $field: $field[i].clone(), )* })
                    .collect())
            }
        }
    };
}

record! {
    /// Table `runs`: one row per run.
    pub struct RunRecord in Runs {
        pub run_id: String,
        /// The grid's `name` (the run command writes "run").
        pub grid: String,
        pub scenario: String,
        /// A learner, "m2ac" | "m2dqn" | "maql" | "mmd" | "lsvi", or a
        /// reference row, "uniform" | "mpe".
        pub algorithm: String,
        /// "ds" | "ipm" for the LP learners (m2dqn, maql); "none" for the
        /// others.
        pub lp_method: String,
        /// "microlp" | "clarabel" | "highs-ds" | "highs-ipm" | "native"
        /// (or "dense": the factored form's restricted games wider than
        /// native's) for the LP learners; "none" for the others.
        pub lp_solver: String,
        /// The form of the learner's LPs, "joint" | "factored" | "none"
        /// (version ≤ 6: split from `lp_solver`, see [`SCHEMA_VERSION`]).
        pub learner_lp_form: LearnerLpForm,
        /// The LP backend of the exact ground truth: "native" where it
        /// applies, else "microlp" (joint form) or "dense" (the factored
        /// form's restricted games wider than native's).
        pub exact_lp_solver: String,
        /// The exact referee's LP form, "factored", "joint" or "partition" (SPEC §1.8, §1.11).
        pub lp_form: String,
        /// Wall seconds of the exact referee's solve (null in version ≤ 4).
        pub exact_seconds: Option<f64>,
        pub seed: i64,
        /// Training episodes (M2AC: per thread).
        pub episodes: i64,
        /// Environment steps in training (all threads).
        pub env_steps: i64,
        pub train_seconds: f64,
        pub decision_latency_mean_us: f64,
        pub decision_latency_std_us: f64,
        pub decision_latency_p50_us: f64,
        pub decision_latency_p99_us: f64,
        pub value_estimate_s0: f64,
        pub exact_value_s0: f64,
        pub j_vs_mpe_blue: f64,
        pub exploitability: f64,
        /// Exploitability of the learner's Blue policy (LP learners: the dual
        /// strategy; MMD, LSVI and the reference rows: their Blue policy);
        /// null for M2AC, which has none.
        pub blue_exploitability: Option<f64>,
        /// Red plus Blue exploitability; null without a Blue policy.
        pub nash_conv: Option<f64>,
        /// Training CPU seconds over every thread of the run (NaN where the
        /// platform has no thread CPU clock, and in version ≤ 2 tables).
        pub train_cpu_seconds: f64,
        /// Threads the learner trained on at once (M2AC: N, capped by the
        /// pool); null in version ≤ 3 tables.
        pub worker_threads: Option<i64>,
        /// The most runs of the same process in flight at once while this
        /// run ran (1: timed alone in its process); null in version ≤ 3.
        pub concurrent_runs: Option<i64>,
        /// M2AC: the thread the decision rule picks at s_0.
        pub decided_thread_s0: Option<i64>,
        pub speed_mps: f64,
        pub step_s: f64,
        pub power_ratio: f64,
        pub alpha: f64,
        pub w_head: f64,
        pub w_member: f64,
        pub switch_cost: f64,
        pub gamma: f64,
        pub initial_head: i64,
        /// The reward model, "jsr" | "outage" | "rate" (SPEC §1.10; "jsr"
        /// in version ≤ 5, with the defaults of the two keys below).
        pub physics: String,
        pub jsr_threshold: f64,
        pub snr_1km: f64,
        /// JSON object of the run's grid coordinates beyond
        /// scenario/algorithm/lp/seed, e.g. `{"w_member":0.1}`; `{}` if none.
        pub axes: String,
        /// The hash part of the run id (of the resolved config).
        pub config_hash: String,
        pub git_commit: String,
        pub crate_version: String,
        pub cpu_model: String,
        pub cpu_cores: i64,
        /// [`SCHEMA_VERSION`] of the build that wrote the row.
        pub schema_version: i64,
    }
}

record! {
    /// Table `curves`: one training-curve point (metric names are
    /// [`metric`]`::*`; thread null for whole-learner metrics).
    pub struct CurveRecord in Curves {
        pub run_id: String,
        pub episode: i64,
        pub thread: Option<i64>,
        pub metric: String,
        pub value: f64,
    }
}

record! {
    /// Table `decisions`: one decision-latency sample (sorted ascending).
    pub struct DecisionRecord in Decisions {
        pub run_id: String,
        pub sample: i64,
        pub latency_us: f64,
    }
}

record! {
    /// Table `policy`: P(jammer targets Blue node) at s_0 per view (thread
    /// null for a single-view learner, every learner but M2AC).
    pub struct PolicyRecord in Policy {
        pub run_id: String,
        pub thread: Option<i64>,
        pub jammer: i64,
        pub target: i64,
        pub prob: f64,
    }
}

record! {
    /// Table `forecast`: forecast vs actual return-to-go per step and view.
    pub struct ForecastRecord in Forecast {
        pub run_id: String,
        pub thread: Option<i64>,
        pub step: i64,
        pub forecast: f64,
        pub actual_mean: f64,
        pub actual_std: f64,
        pub exact: f64,
        pub episodes: i64,
    }
}

record! {
    /// Table `decision_rewards`: expected reward per step of one
    /// [`Series`] (`"thread-<n>"`, "lp-policy", "decision-vs-mpe", "mpe").
    pub struct DecisionRewardRecord in DecisionRewards {
        pub run_id: String,
        pub series: String,
        pub thread: Option<i64>,
        pub step: i64,
        pub reward: f64,
    }
}

record! {
    /// Table `threads`: per M2AC thread, its critic at s_0 and the exact
    /// value of Red's best response to constant Blue n (empty otherwise).
    pub struct ThreadRecord in Threads {
        pub run_id: String,
        pub thread: i64,
        pub critic_value_s0: f64,
        pub br_value_s0: f64,
    }
}

// ---------------------------------------------------------------------------
// Files
// ---------------------------------------------------------------------------

/// Writes a small text file atomically.
pub fn write_text_atomic(path: &Path, text: &str) -> Result<()> {
    write_atomic(path, text.as_bytes())
}

/// Writes `rows` as one Parquet file at `path` (atomic).
pub fn write_table<R: Record>(path: &Path, rows: &[R]) -> Result<()> {
    let mut df = R::to_frame(rows)?;
    write_atomic_with(path, |file| {
        ParquetWriter::new(file)
            .finish(&mut df)
            .map(|_| ())
            .map_err(|e| table_error(path, e.to_string()))
    })
}

/// Reads a Parquet file written by [`write_table`], checking every
/// column's name and type.
pub fn read_table<R: Record>(path: &Path) -> Result<Vec<R>> {
    let file = std::fs::File::open(path).map_err(|e| io_error(path, e))?;
    let df = ParquetReader::new(file)
        .finish()
        .map_err(|e| table_error(path, format!("not a readable Parquet file: {e}")))?;
    let df = if R::TABLE == Table::Runs {
        upgrade_runs(df).map_err(|e| table_error(path, e.to_string()))?
    } else {
        df
    };
    R::from_frame(&df, path)
}

/// Brings a runs table of an older schema version to the current one, in
/// memory (see [`SCHEMA_VERSION`]); a table of the current or an unknown
/// shape passes unchanged, to be checked against the schema.
fn upgrade_runs(mut df: DataFrame) -> polars::prelude::PolarsResult<DataFrame> {
    let h = df.height();
    // Version 1 had no `schema_version` column (known even without rows).
    let version = if df.column("schema_version").is_err() {
        df.with_column(Column::new("schema_version".into(), vec![1i64; h]))?;
        Some(1)
    } else {
        schema_version_of(&df)
    };
    if version.is_some_and(|v| v < 7) && df.column("learner_lp_form").is_err() {
        split_learner_lp_form(&mut df)?;
    }
    if version.is_some_and(|v| v < 6) && df.column("physics").is_err() {
        let defaults = crate::game::GameParams::default();
        df.with_column(Column::new("physics".into(), vec!["jsr"; h]))?;
        df.with_column(Column::new(
            "jsr_threshold".into(),
            vec![defaults.jsr_threshold; h],
        ))?;
        df.with_column(Column::new("snr_1km".into(), vec![defaults.snr_1km; h]))?;
    }
    if version.is_some_and(|v| v < 5) {
        if df.column("lp_form").is_err() {
            df.with_column(Column::new("lp_form".into(), vec!["joint"; h]))?;
        }
        if df.column("exact_seconds").is_err() {
            df.with_column(Column::new("exact_seconds".into(), vec![None::<f64>; h]))?;
        }
    }
    if version.is_some_and(|v| v < 4) {
        for name in ["worker_threads", "concurrent_runs"] {
            if df.column(name).is_err() {
                df.with_column(Column::new(name.into(), vec![None::<i64>; h]))?;
            }
        }
    }
    if version.is_some_and(|v| v < 3) {
        if df.column("train_cpu_seconds").is_err() {
            df.with_column(Column::new("train_cpu_seconds".into(), vec![f64::NAN; h]))?;
        }
        for name in ["blue_exploitability", "nash_conv"] {
            if df.column(name).is_err() {
                df.with_column(Column::new(name.into(), vec![None::<f64>; h]))?;
            }
        }
    }
    Ok(df)
}

/// Version ≤ 6 spelled a factored learner's solver `<solver>+factored`:
/// the plain solver goes to `lp_solver`, the form to `learner_lp_form`
/// ("factored" there, "none" for rows without an LP method, else "joint").
/// The only reader of the old suffix.
fn split_learner_lp_form(df: &mut DataFrame) -> polars::prelude::PolarsResult<()> {
    let text = |name: &str| -> polars::prelude::PolarsResult<Vec<Option<String>>> {
        Ok(df.column(name)?.str()?.iter().map(|v| v.map(str::to_string)).collect())
    };
    let (solvers, methods) = (text("lp_solver")?, text("lp_method")?);
    let (mut plain, mut forms) = (Vec::new(), Vec::new());
    for (solver, method) in solvers.into_iter().zip(methods) {
        // A null stays null, for the schema check to name.
        let factored = solver.as_deref().and_then(|s| s.strip_suffix("+factored"));
        let form = match (factored, method.as_deref()) {
            (Some(_), _) => LearnerLpForm::Factored,
            (None, Some("none")) => LearnerLpForm::None,
            (None, _) => LearnerLpForm::Joint,
        };
        plain.push(factored.map(str::to_string).or(solver));
        forms.push(form.as_str());
    }
    df.with_column(Column::new("lp_solver".into(), plain))?;
    df.with_column(Column::new("learner_lp_form".into(), forms))?;
    Ok(())
}

macro_rules! table_io {
    ($($write:ident, $read:ident, $ty:ty;)*) => {$(
        #[doc = concat!("Writes `", stringify!($ty), "` rows to `path` (atomic).")]
        pub fn $write(path: &Path, rows: &[$ty]) -> Result<()> {
            write_table(path, rows)
        }
        #[doc = concat!("Reads `", stringify!($ty), "` rows from `path`, checking the schema.")]
        pub fn $read(path: &Path) -> Result<Vec<$ty>> {
            read_table(path)
        }
    )*};
}

table_io! {
    write_runs, read_runs, RunRecord;
    write_curves, read_curves, CurveRecord;
    write_decisions, read_decisions, DecisionRecord;
    write_policy, read_policy, PolicyRecord;
    write_forecast, read_forecast, ForecastRecord;
    write_decision_rewards, read_decision_rewards, DecisionRewardRecord;
    write_threads, read_threads, ThreadRecord;
}

// ---------------------------------------------------------------------------
// A results set
// ---------------------------------------------------------------------------

/// Everything of one results set: one run's tables, or a grid's merged
/// tables.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Results {
    pub runs: Vec<RunRecord>,
    pub curves: Vec<CurveRecord>,
    pub decisions: Vec<DecisionRecord>,
    pub policy: Vec<PolicyRecord>,
    pub forecast: Vec<ForecastRecord>,
    pub decision_rewards: Vec<DecisionRewardRecord>,
    pub threads: Vec<ThreadRecord>,
}

impl Results {
    /// Figures and a report need at least one run: merged tables without a
    /// row (a grid whose every run failed, merged by an older build) are an
    /// input error naming `dir`, not an empty report.
    pub fn require_runs(&self, dir: &Path) -> Result<()> {
        if self.runs.is_empty() {
            return Err(Error::input(
                dir.display().to_string(),
                "the merged tables hold no run (no run of the grid completed); rerun the grid's \
                 `uavcj sweep` until runs complete, then `uavcj merge` it",
            ));
        }
        Ok(())
    }

    /// Reads the seven tables of `dir`: a grid dir's merged tables (or a
    /// run dir's own).
    pub fn load(grid_dir: &Path) -> Result<Results> {
        Ok(Results {
            runs: read_runs(&Table::Runs.path_in(grid_dir))?,
            curves: read_curves(&Table::Curves.path_in(grid_dir))?,
            decisions: read_decisions(&Table::Decisions.path_in(grid_dir))?,
            policy: read_policy(&Table::Policy.path_in(grid_dir))?,
            forecast: read_forecast(&Table::Forecast.path_in(grid_dir))?,
            decision_rewards: read_decision_rewards(&Table::DecisionRewards.path_in(grid_dir))?,
            threads: read_threads(&Table::Threads.path_in(grid_dir))?,
        })
    }

    /// Writes the seven tables into `dir` (each atomically).
    pub fn write(&self, dir: &Path) -> Result<()> {
        write_runs(&Table::Runs.path_in(dir), &self.runs)?;
        write_curves(&Table::Curves.path_in(dir), &self.curves)?;
        write_decisions(&Table::Decisions.path_in(dir), &self.decisions)?;
        write_policy(&Table::Policy.path_in(dir), &self.policy)?;
        write_forecast(&Table::Forecast.path_in(dir), &self.forecast)?;
        write_decision_rewards(&Table::DecisionRewards.path_in(dir), &self.decision_rewards)?;
        write_threads(&Table::Threads.path_in(dir), &self.threads)
    }

    /// Appends another results set (merging runs).
    pub fn extend(&mut self, other: Results) {
        self.runs.extend(other.runs);
        self.curves.extend(other.curves);
        self.decisions.extend(other.decisions);
        self.policy.extend(other.policy);
        self.forecast.extend(other.forecast);
        self.decision_rewards.extend(other.decision_rewards);
        self.threads.extend(other.threads);
    }
}
