//! What a sweep would do, without doing any of it: the shard's run list
//! with each run's state (`--list-runs`), and the work estimate per run and
//! in total (`--dry-run`). The caller (`uavcj sweep`) prints them.

use std::path::Path;

use super::grid::{Grid, GridRun};
use super::runner;
use crate::{Error, Result};

/// One run of a shard as `--list-runs` names it.
pub struct ListedRun<'a> {
    pub run_id: &'a str,
    /// True if the run's directory is complete.
    pub complete: bool,
}

/// The shard's runs for `--list-runs`, after checking that the grid's
/// name and `grid_dir` fit on one tab-separated line (an input error
/// naming `grid_file` otherwise).
pub fn list_runs<'a>(
    grid: &Grid,
    grid_file: &Path,
    grid_dir: &Path,
    runs: &[&'a GridRun],
) -> Result<Vec<ListedRun<'a>>> {
    let dir = grid_dir.display().to_string();
    for (what, text) in [
        ("grid name", grid.name.as_str()),
        ("grid dir", dir.as_str()),
    ] {
        if text.contains(['\t', '\n', '\r']) {
            return Err(Error::input(
                grid_file.display().to_string(),
                format!("--list-runs: the {what} {text:?} holds a tab or a line break"),
            ));
        }
    }
    Ok(runs
        .iter()
        .map(|r| ListedRun {
            run_id: &r.ids.run_id,
            complete: is_complete(grid_dir, r),
        })
        .collect())
}

/// True if the run's directory under `grid_dir` is complete.
fn is_complete(grid_dir: &Path, run: &GridRun) -> bool {
    crate::store::is_complete_grid_run(&runner::runs_dir(grid_dir).join(&run.ids.run_id))
}

/// One run's estimated work, as `--dry-run` prints it.
pub struct RunEstimate<'a> {
    pub run_id: &'a str,
    /// Episodes as the config counts them (per thread).
    pub episodes: usize,
    /// The learner's threads (M2AC: N; 1 for the others).
    pub threads: usize,
    pub env_steps: f64,
    /// Training and exact solves together, seconds on one core.
    pub seconds: f64,
    /// Estimated peak memory, bytes.
    pub bytes: f64,
    pub complete: bool,
}

/// The work estimate of a shard's runs.
pub struct Estimate<'a> {
    pub runs: Vec<RunEstimate<'a>>,
    /// Training environment steps of every run.
    pub env_steps: f64,
    /// Training seconds of every run on one core.
    pub train_seconds: f64,
    /// Exact solve and evaluation seconds of every run on one core.
    pub exact_seconds: f64,
    /// The refusal the sweep would give these runs at `jobs` runs at once
    /// on this machine's memory (none when the memory is unknown).
    pub memory_refusal: Option<Error>,
}

/// Estimates the work of `runs` (of the grid dir `grid_dir`) trained
/// `jobs` at once.
pub fn estimate<'a>(grid_dir: &Path, runs: &[&'a GridRun], jobs: usize) -> Estimate<'a> {
    let (mut steps, mut secs, mut exact) = (0.0, 0.0, 0.0);
    let mut estimates = Vec::with_capacity(runs.len());
    for r in runs {
        let (s, t) = (runner::estimated_env_steps(r), runner::estimated_seconds(r));
        let x = runner::estimated_exact_seconds(r);
        steps += s;
        secs += t;
        exact += x;
        estimates.push(RunEstimate {
            run_id: &r.ids.run_id,
            episodes: r.episodes(),
            threads: r.total_episodes() / r.episodes().max(1),
            env_steps: s,
            seconds: t + x,
            bytes: runner::estimated_bytes(r),
            complete: is_complete(grid_dir, r),
        });
    }
    let memory_refusal = runner::machine_bytes()
        .and_then(|available| runner::check_concurrent_memory(runs, jobs, available).err());
    Estimate {
        runs: estimates,
        env_steps: steps,
        train_seconds: secs,
        exact_seconds: exact,
        memory_refusal,
    }
}
