//! Merging a grid's complete runs into `<grid dir>/<table>.parquet`, and the
//! summary table printed after a sweep.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::runner::{RUN_LIST, runs_dir};
use crate::store::{self, Results, RunRecord};
use crate::{Error, Result};

/// What a merge combined.
#[derive(Debug, Clone)]
pub struct MergeReport {
    pub grid_dir: PathBuf,
    /// Complete runs merged.
    pub merged: usize,
    /// Runs of the grid's run list not (yet) complete.
    pub missing: Vec<String>,
    pub results: Results,
}

/// True if `dir` looks like a grid dir (has `runs/`).
pub fn is_grid_dir(dir: &Path) -> bool {
    runs_dir(dir).is_dir()
}

/// The grid dirs named by `dir`: itself if it is one, else its
/// sub-directories that are (a results dir). Sorted.
pub fn grid_dirs(dir: &Path) -> Result<Vec<PathBuf>> {
    if is_grid_dir(dir) {
        return Ok(vec![dir.to_path_buf()]);
    }
    let entries = std::fs::read_dir(dir).map_err(|e| {
        Error::input(
            dir.display().to_string(),
            format!("cannot be read as a grid dir or a results dir: {e}"),
        )
    })?;
    let mut out: Vec<PathBuf> = entries
        .flatten()
        .map(|e| e.path())
        .filter(|p| is_grid_dir(p))
        .collect();
    out.sort();
    if out.is_empty() {
        return Err(Error::input(
            dir.display().to_string(),
            "neither a grid dir (with runs/) nor a results dir containing grid dirs",
        ));
    }
    Ok(out)
}

/// A run id as a run directory name: one plain path component (a
/// `run_ids.txt` line such as `../x` would reach outside the grid dir).
fn plain_component(id: &str) -> bool {
    !id.is_empty()
        && !id.starts_with('.')
        && !id.contains(['/', '\\', '\0'])
        && id.len() <= super::grid::MAX_RUN_ID_BYTES
}

/// Merges the complete runs of `grid_dir` (those of its run list if it has
/// one, else every complete run), in run-id order, into the merged tables.
/// With no complete run nothing is written (`merged` is 0): merged tables
/// of an earlier merge stay as they were.
pub fn merge_grid(grid_dir: &Path) -> Result<MergeReport> {
    let runs = runs_dir(grid_dir);
    let list = grid_dir.join(RUN_LIST);
    let listed: Option<Vec<String>> = std::fs::read_to_string(&list).ok().map(|t| {
        t.lines()
            .map(|l| l.trim_end_matches('\r').to_string())
            .filter(|l| !l.is_empty())
            .collect()
    });
    if let Some(bad) = listed.iter().flatten().find(|id| !plain_component(id)) {
        return Err(Error::input(
            list.display().to_string(),
            format!(
                "line {bad:?} is not a run id (a run id is one directory name inside runs/, \
                 at most {} bytes); rerun the grid's `uavcj sweep` to rewrite the list",
                super::grid::MAX_RUN_ID_BYTES
            ),
        ));
    }
    let ids: Vec<String> = match listed {
        Some(ids) => ids,
        None => std::fs::read_dir(&runs)
            .map_err(|source| Error::Io {
                path: runs.clone(),
                source,
            })?
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| !n.starts_with('.'))
            .collect(),
    };
    let mut ids = ids;
    ids.sort();
    ids.dedup();
    let mut complete = Vec::new();
    let mut missing = Vec::new();
    let mut broken = Vec::new();
    for id in ids {
        match store::grid_run_state(&runs.join(&id)) {
            store::RunState::Complete => complete.push(id),
            store::RunState::Missing => missing.push(id),
            store::RunState::Broken(why) => broken.push(format!("{id}: {why}")),
        }
    }
    if !broken.is_empty() {
        return Err(Error::input(
            runs.display().to_string(),
            format!(
                "{} run(s) marked complete have files that do not read back:\n  {}\n\
                 Rerun the same `uavcj sweep` command to train them again (the other runs \
                 are kept), or delete those run directories; then merge again",
                broken.len(),
                broken.join("\n  ")
            ),
        ));
    }
    let dirs: Vec<PathBuf> = complete.iter().map(|id| runs.join(id)).collect();
    if dirs.is_empty() {
        return Ok(MergeReport {
            grid_dir: grid_dir.to_path_buf(),
            merged: 0,
            missing,
            results: Results::default(),
        });
    }
    // Reading a run and writing the merged tables fail for different
    // reasons with different repairs: only a read failure is the run's.
    let mut results = Results::default();
    for dir in &dirs {
        let run = store::load_grid_run(dir).map_err(|e| match e {
            Error::Table { path, message } => Error::input(
                path.display().to_string(),
                format!(
                    "{message}; this run's tables do not read back: rerun the same `uavcj \
                     sweep` command to train it again, or delete its run directory"
                ),
            ),
            e => e,
        })?;
        results.extend(run);
    }
    // A grid dir that takes no file is the user's to fix (exit 2), and is
    // found before a temp file is named in a raw error.
    crate::fsio::check_output_dir("grid dir", grid_dir)?;
    results.write(grid_dir).map_err(|e| Error::Internal {
        what: format!("the merged tables in {}", grid_dir.display()),
        message: format!(
            "cannot be written: {e}; every run directory is intact (the merged tables are \
             rebuilt from them): free space or fix the directory, then run `uavcj merge {}`",
            grid_dir.display()
        ),
    })?;
    Ok(MergeReport {
        grid_dir: grid_dir.to_path_buf(),
        merged: dirs.len(),
        missing,
        results,
    })
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

/// Per scenario × algorithm key (the report's): runs, mean train seconds, value estimate,
/// V*, exploitability (also as % of V*).
pub fn summary_table(runs: &[RunRecord]) -> String {
    let mut groups: BTreeMap<(String, String), Vec<&RunRecord>> = BTreeMap::new();
    for r in runs {
        // The report's key: runs of different solvers never share a row.
        let algo = crate::report::algorithm_key(r);
        groups
            .entry((r.scenario.clone(), algo))
            .or_default()
            .push(r);
    }
    let mut t = String::new();
    let _ = writeln!(
        t,
        "{:<10} {:<10} {:>4} {:>10} {:>12} {:>12} {:>14} {:>8}",
        "scenario", "algorithm", "runs", "train s", "value est.", "V*", "exploitability", "% of V*"
    );
    for ((scenario, algo), rs) in &groups {
        let col = |f: fn(&RunRecord) -> f64| mean(&rs.iter().map(|r| f(r)).collect::<Vec<_>>());
        let v = col(|r| r.exact_value_s0);
        let e = col(|r| r.exploitability);
        let _ = writeln!(
            t,
            "{:<10} {:<10} {:>4} {:>10.2} {:>12.4} {:>12.4} {:>14.4} {:>7.2}%",
            scenario,
            algo,
            rs.len(),
            col(|r| r.train_seconds),
            col(|r| r.value_estimate_s0),
            v,
            e,
            100.0 * e / v.abs().max(f64::MIN_POSITIVE)
        );
    }
    t
}
