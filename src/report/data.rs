//! Stand-in for the stored-table types of `crate::store` (same names, same
//! Parquet columns) so the report compiles before the store lands.

use std::fs::File;
use std::path::Path;

use polars::prelude::*;

use crate::{Error, Result};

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
    pub fn file_name(&self) -> String {
        format!("{}.parquet", self.name())
    }
}

#[derive(Debug, Clone, PartialEq, Default)]
pub struct RunRecord {
    pub run_id: String,
    pub grid: String,
    pub scenario: String,
    pub algorithm: String,
    pub lp_method: String,
    pub lp_solver: String,
    pub exact_lp_solver: String,
    pub seed: i64,
    pub episodes: i64,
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
    pub axes: String,
    pub config_hash: String,
    pub git_commit: String,
    pub crate_version: String,
    pub cpu_model: String,
    pub cpu_cores: i64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct CurveRecord {
    pub run_id: String,
    pub episode: i64,
    pub thread: Option<i64>,
    pub metric: String,
    pub value: f64,
}
#[derive(Debug, Clone, PartialEq)]
pub struct DecisionRecord {
    pub run_id: String,
    pub sample: i64,
    pub latency_us: f64,
}
#[derive(Debug, Clone, PartialEq)]
pub struct PolicyRecord {
    pub run_id: String,
    pub thread: Option<i64>,
    pub jammer: i64,
    pub target: i64,
    pub prob: f64,
}
#[derive(Debug, Clone, PartialEq)]
pub struct ForecastRecord {
    pub run_id: String,
    pub thread: Option<i64>,
    pub step: i64,
    pub forecast: f64,
    pub actual_mean: f64,
    pub actual_std: f64,
    pub exact: f64,
    pub episodes: i64,
}
#[derive(Debug, Clone, PartialEq)]
pub struct DecisionRewardRecord {
    pub run_id: String,
    pub series: String,
    pub thread: Option<i64>,
    pub step: i64,
    pub reward: f64,
}
#[derive(Debug, Clone, PartialEq)]
pub struct ThreadRecord {
    pub run_id: String,
    pub thread: i64,
    pub critic_value_s0: f64,
    pub br_value_s0: f64,
}

#[derive(Debug, Clone, Default)]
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
    pub fn load(grid_dir: &Path) -> Result<Results> {
        let p = |t: Table| grid_dir.join(t.file_name());
        Ok(Results {
            runs: read_runs(&p(Table::Runs))?,
            curves: read_curves(&p(Table::Curves))?,
            decisions: read_decisions(&p(Table::Decisions))?,
            policy: read_policy(&p(Table::Policy))?,
            forecast: read_forecast(&p(Table::Forecast))?,
            decision_rewards: read_decision_rewards(&p(Table::DecisionRewards))?,
            threads: read_threads(&p(Table::Threads))?,
        })
    }
}

fn perr(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Model {
        what: path.display().to_string(),
        message: e.to_string(),
    }
}

fn write_df(path: &Path, columns: Vec<Column>) -> Result<()> {
    let mut df = DataFrame::new_infer_height(columns).map_err(|e| perr(path, e))?;
    let tmp = path.with_extension("parquet.tmp");
    let file = File::create(&tmp).map_err(|source| Error::Io {
        path: tmp.clone(),
        source,
    })?;
    ParquetWriter::new(file)
        .finish(&mut df)
        .map_err(|e| perr(path, e))?;
    std::fs::rename(&tmp, path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })
}

fn read_df(path: &Path) -> Result<DataFrame> {
    let file = File::open(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })?;
    ParquetReader::new(file).finish().map_err(|e| perr(path, e))
}

fn col<'a>(df: &'a DataFrame, path: &Path, name: &str, dt: DataType) -> Result<&'a Column> {
    let c = df
        .column(name)
        .map_err(|_| perr(path, format!("missing column `{name}`")))?;
    if c.dtype() != &dt {
        return Err(perr(
            path,
            format!("column `{name}` is {}, expected {dt}", c.dtype()),
        ));
    }
    Ok(c)
}
fn strs(df: &DataFrame, path: &Path, name: &str) -> Result<Vec<String>> {
    let c = col(df, path, name, DataType::String)?;
    let ca = c.str().map_err(|e| perr(path, e))?;
    ca.iter()
        .map(|v| {
            v.map(str::to_string)
                .ok_or_else(|| perr(path, format!("null in `{name}`")))
        })
        .collect()
}
fn opt_i64s(df: &DataFrame, path: &Path, name: &str) -> Result<Vec<Option<i64>>> {
    let c = col(df, path, name, DataType::Int64)?;
    Ok(c.i64().map_err(|e| perr(path, e))?.iter().collect())
}
fn i64s(df: &DataFrame, path: &Path, name: &str) -> Result<Vec<i64>> {
    opt_i64s(df, path, name)?
        .into_iter()
        .map(|v| v.ok_or_else(|| perr(path, format!("null in `{name}`"))))
        .collect()
}
fn f64s(df: &DataFrame, path: &Path, name: &str) -> Result<Vec<f64>> {
    let c = col(df, path, name, DataType::Float64)?;
    c.f64()
        .map_err(|e| perr(path, e))?
        .iter()
        .map(|v| v.ok_or_else(|| perr(path, format!("null in `{name}`"))))
        .collect()
}

macro_rules! table_io {
    ($write:ident, $read:ident, $rec:ident { $($field:ident : $kind:ident),* $(,)? }) => {
        pub fn $write(path: &Path, rows: &[$rec]) -> Result<()> {
            write_df(path, vec![
                $(table_io!(@col $kind, stringify!($field), rows.iter().map(|r| r.$field.clone()).collect::<Vec<_>>())),*
            ])
        }
        pub fn $read(path: &Path) -> Result<Vec<$rec>> {
            let df = read_df(path)?;
            $(let $field = table_io!(@read $kind, &df, path, stringify!($field));)*
            let n = df.height();
            let mut out = Vec::with_capacity(n);
            $(let mut $field = $field.into_iter();)*
            for _ in 0..n {
                out.push($rec { $($field: $field.next().ok_or_else(|| perr(path, "short column"))?),* });
            }
            Ok(out)
        }
    };
    (@col s, $name:expr, $v:expr) => { Column::new($name.into(), $v) };
    (@col i, $name:expr, $v:expr) => { Column::new($name.into(), $v) };
    (@col o, $name:expr, $v:expr) => { Column::new($name.into(), $v) };
    (@col f, $name:expr, $v:expr) => { Column::new($name.into(), $v) };
    (@read s, $df:expr, $p:expr, $name:expr) => { strs($df, $p, $name)? };
    (@read i, $df:expr, $p:expr, $name:expr) => { i64s($df, $p, $name)? };
    (@read o, $df:expr, $p:expr, $name:expr) => { opt_i64s($df, $p, $name)? };
    (@read f, $df:expr, $p:expr, $name:expr) => { f64s($df, $p, $name)? };
}

table_io!(
    write_runs,
    read_runs,
    RunRecord {
        run_id: s,
        grid: s,
        scenario: s,
        algorithm: s,
        lp_method: s,
        lp_solver: s,
        exact_lp_solver: s,
        seed: i,
        episodes: i,
        env_steps: i,
        train_seconds: f,
        decision_latency_mean_us: f,
        decision_latency_std_us: f,
        decision_latency_p50_us: f,
        decision_latency_p99_us: f,
        value_estimate_s0: f,
        exact_value_s0: f,
        j_vs_mpe_blue: f,
        exploitability: f,
        decided_thread_s0: o,
        speed_mps: f,
        step_s: f,
        power_ratio: f,
        alpha: f,
        w_head: f,
        w_member: f,
        switch_cost: f,
        gamma: f,
        initial_head: i,
        axes: s,
        config_hash: s,
        git_commit: s,
        crate_version: s,
        cpu_model: s,
        cpu_cores: i,
    }
);
table_io!(
    write_curves,
    read_curves,
    CurveRecord {
        run_id: s,
        episode: i,
        thread: o,
        metric: s,
        value: f,
    }
);
table_io!(
    write_decisions,
    read_decisions,
    DecisionRecord {
        run_id: s,
        sample: i,
        latency_us: f,
    }
);
table_io!(
    write_policy,
    read_policy,
    PolicyRecord {
        run_id: s,
        thread: o,
        jammer: i,
        target: i,
        prob: f,
    }
);
table_io!(
    write_forecast,
    read_forecast,
    ForecastRecord {
        run_id: s,
        thread: o,
        step: i,
        forecast: f,
        actual_mean: f,
        actual_std: f,
        exact: f,
        episodes: i,
    }
);
table_io!(
    write_decision_rewards,
    read_decision_rewards,
    DecisionRewardRecord {
        run_id: s,
        series: s,
        thread: o,
        step: i,
        reward: f,
    }
);
table_io!(
    write_threads,
    read_threads,
    ThreadRecord {
        run_id: s,
        thread: i,
        critic_value_s0: f,
        br_value_s0: f,
    }
);
