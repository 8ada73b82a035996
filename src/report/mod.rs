//! The paper's figures (3–9) and ours beyond it (10–14), Table 4 and the
//! comparison report, regenerated from stored Parquet tables only (SPEC §4:
//! plots read stored data, never live runs).
//!
//! - [`figures`]: one function per figure (3–14), PNG and SVG;
//! - [`tables`]: Table 4 (training time), decision time, quality,
//!   sensitivity, as `report.md` and CSVs;
//! - [`quality`]: time to quality (SPEC §4), a section of the same report;
//! - [`scale`]: the referee and the learners by swarm size, a section of
//!   the report for scaling studies;
//! - [`physics`]: the findings under each physics model, a section of the
//!   report for physics comparisons;
//! - [`select`]: which stored runs a table or figure shows, and the CSV
//!   writer, shared by the sections and the figures;
//! - [`published`]: the paper's numbers, read from
//!   `experiments/published.toml`.
//!
//! A results directory is either one grid dir (holding the merged
//! `runs.parquet`, `curves.parquet`, …) or a directory whose immediate
//! subdirectories are grid dirs; the latter are read together, so a main
//! grid and a sensitivity grid give one report. Every output is written
//! atomically (temp file + rename) and only after every input table has
//! been read, so a missing or corrupt table leaves nothing behind.

pub mod figures;
pub mod physics;
pub mod published;
pub mod quality;
pub mod scale;
pub mod select;
pub mod tables;

use std::path::{Path, PathBuf};

use crate::learn::Algorithm;
pub use crate::store::Results;
use crate::store::{RunRecord, Table};
pub use published::Published;

use crate::{Error, Result};

/// Every algorithm column of the report, in display order: the keys of the
/// registered learners' [`variants`](crate::learn::variants).
pub fn algorithm_keys() -> &'static [&'static str] {
    static KEYS: std::sync::OnceLock<Vec<&'static str>> = std::sync::OnceLock::new();
    KEYS.get_or_init(|| {
        // Built once per process, so leaking gives the keys a static life.
        crate::learn::variants()
            .into_iter()
            .map(|v| &*Box::leak(v.key.into_boxed_str()))
            .collect()
    })
}

/// The position of `key` in [`algorithm_keys`] (unknown keys last).
pub fn key_rank(key: &str) -> usize {
    let keys = algorithm_keys();
    keys.iter().position(|k| *k == key).unwrap_or(keys.len())
}

/// True for a reference row (`uniform`, `mpe`).
pub fn is_reference_row(r: &RunRecord) -> bool {
    is_reference_key(&r.algorithm)
}

/// True for a reference row's key (`uniform`, `mpe`).
pub fn is_reference_key(key: &str) -> bool {
    key.parse::<Algorithm>().is_ok_and(|a| a.is_reference())
}

/// The report key of a run ([`variant_key`](crate::learn::variant_key) of
/// its typed columns): `m2ac`, `m2dqn-ds`, `maql-native`, `m2dqn-factored`.
pub fn algorithm_key(r: &RunRecord) -> String {
    crate::learn::variant_key(&r.algorithm, &r.lp_method, &r.lp_solver, r.learner_lp_form)
}

/// The learner's solver as the report shows it (`native+factored` for the
/// factored form).
pub fn solver_label(r: &RunRecord) -> String {
    r.learner_lp_form.solver_label(&r.lp_solver)
}

/// How a key is printed: `M2AC`, `M2DQN-ds`, `MAQL-ipm`.
pub fn algorithm_label(key: &str) -> String {
    match key.split_once('-') {
        Some((a, lp)) => format!("{}-{lp}", a.to_uppercase()),
        None => key.to_uppercase(),
    }
}

/// Reads a results directory (one grid dir, or a dir of grid dirs). Every
/// failure is an input error naming the file: the directory is what the
/// user pointed at (exit code 2).
pub fn load(results_dir: &Path) -> Result<Results> {
    let runs = results_dir.join(Table::Runs.file_name());
    if runs.exists() {
        let results = load_grid(results_dir)?;
        check_one_game_per_name(&results, results_dir)?;
        return Ok(results);
    }
    let mut grids: Vec<PathBuf> = match std::fs::read_dir(results_dir) {
        Ok(entries) => entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.join(Table::Runs.file_name()).exists())
            .collect(),
        Err(e) => {
            return Err(Error::input(
                results_dir.display().to_string(),
                format!("cannot read the results directory: {e}"),
            ));
        }
    };
    if grids.is_empty() {
        return Err(Error::input(
            runs.display().to_string(),
            "missing: expected a grid dir holding runs.parquet (or a dir of grid dirs)",
        ));
    }
    grids.sort();
    let mut all = Results::default();
    for g in grids {
        all.extend(load_grid(&g)?);
    }
    check_one_game_per_name(&all, results_dir)?;
    Ok(all)
}

/// Rows are grouped by scenario name and grid axes, so one name and axes
/// must be one game: runs whose exact V*_0 differ there are two games (other
/// tracks under the same name, or game parameters set outside the axes; the
/// value is the game's fingerprint) and are refused rather than averaged.
fn check_one_game_per_name(results: &Results, dir: &Path) -> Result<()> {
    let mut first: std::collections::HashMap<(&str, &str), (&str, f64)> = Default::default();
    for r in &results.runs {
        let (id, v) = *first
            .entry((r.scenario.as_str(), r.axes.as_str()))
            .or_insert((r.run_id.as_str(), r.exact_value_s0));
        if (r.exact_value_s0 - v).abs() > 1e-6 * v.abs().max(1.0) {
            return Err(Error::input(
                dir.display().to_string(),
                format!(
                    "scenario `{}` names two different games here: run {id} has V*_0 = {v} and \
                     run {} has V*_0 = {} under the same grid axes {}; the report would average \
                     them. Give one scenario file another name, or make the game parameter that \
                     differs a grid axis",
                    r.scenario, r.run_id, r.exact_value_s0, r.axes
                ),
            ));
        }
    }
    Ok(())
}

fn load_grid(grid_dir: &Path) -> Result<Results> {
    Results::load(grid_dir).map_err(|e| match e {
        Error::Input { .. } => e,
        Error::Io { path, source } => Error::input(
            path.display().to_string(),
            format!("cannot read stored table: {source}"),
        ),
        other => Error::input(
            grid_dir.display().to_string(),
            format!("corrupt stored table: {other}"),
        ),
    })
}

/// Figures into `grid_dir/figures`, then `report.md` and the CSVs into
/// `grid_dir`, with the built-in published numbers; the report lists the
/// figures written and those skipped for missing data.
pub fn generate_all(grid_dir: &Path) -> Result<()> {
    let results = load(grid_dir)?;
    let published = Published::built_in()?;
    let notes = figures::write_all(&results, &published, &grid_dir.join("figures"))?;
    tables::write_report(
        &results,
        &published,
        grid_dir,
        Some(&notes),
        &quality::QualityLevels::default(),
    )
}
