//! A sweep from start to end, once its grid is expanded and validated:
//!
//! 1. the runs held at once must fit the machine, and every output path
//!    takes files (checked before anything is written);
//! 2. the grid dir is created, locked ([`super::lock`]) and claimed by its
//!    grid file (`grid_source.txt`); the run list and a copy of the grid
//!    file are written;
//! 3. the shard's runs are trained ([`super::runner::run_all`]);
//! 4. the failed runs are recorded (`failed_runs.tsv`), or the record is
//!    cleared;
//! 5. an unsharded sweep merges the complete runs and, unless asked not
//!    to, draws the figures and writes report.md (nothing of either
//!    without a complete run);
//! 6. the sweep's row is appended to its log ([`super::log`]), whatever
//!    step 5 did.
//!
//! The caller (`uavcj sweep`) prints the outcome.

use std::path::{Path, PathBuf};
use std::time::SystemTime;

use super::grid::Grid;
use super::merge::{MergeReport, merge_grid};
use super::runner::{self, SweepReport};
use crate::{Error, Result};

/// The file in a grid dir naming the grid file that owns it (a path
/// relative to the grid dir, so it survives moving or cloning the tree).
pub const GRID_SOURCE: &str = "grid_source.txt";

/// `--jobs` is at most this many per core.
pub const MAX_JOBS_PER_CORE: usize = 4;

/// The runs trained at once: `jobs`, by default the number of cores this
/// process may use; refused when 0 or more than [`MAX_JOBS_PER_CORE`] per
/// core (more only share the cores).
pub fn check_jobs(jobs: Option<usize>) -> Result<usize> {
    let jobs = jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    if jobs == 0 || jobs > MAX_JOBS_PER_CORE * cores {
        return Err(Error::input(
            format!("--jobs {jobs}"),
            format!(
                "expected 1 to {} ({MAX_JOBS_PER_CORE} × the {cores} cores this process may \
                 use); more runs at once than that only share the cores",
                MAX_JOBS_PER_CORE * cores
            ),
        ));
    }
    Ok(jobs)
}

/// The second home of the figures: the grid's `figures_dir`, unless no
/// report is drawn, or the results go to a results dir the caller chose
/// (`out_given`) and publishing was not asked for: then nothing is written
/// outside it.
pub fn figures_home(grid: &Grid, report: bool, out_given: bool, publish: bool) -> Option<&Path> {
    grid.figures_dir
        .as_deref()
        .filter(|_| report && (!out_given || publish))
}

/// What to sweep and how.
pub struct SweepPlan<'a> {
    pub grid: &'a Grid,
    /// The grid file (named in errors, copied and claimed).
    pub grid_file: &'a Path,
    /// The results dir; the grid's go to `out/<grid name>`.
    pub out: &'a Path,
    /// Shard K of N (1-based; (1, 1) unsharded).
    pub shard: (usize, usize),
    /// Runs trained at once.
    pub jobs: usize,
    /// Retrain complete runs.
    pub force: bool,
    /// Claim a grid dir another grid file of the same name owns.
    pub replace_grid: bool,
    /// Draw the figures and write report.md after an unsharded sweep.
    pub report: bool,
    /// A second home for the figures (the grid's `figures_dir`, if used).
    pub figures_dir: Option<&'a Path>,
}

impl SweepPlan<'_> {
    /// The grid's results dir, `out/<grid name>`.
    pub fn grid_dir(&self) -> PathBuf {
        self.out.join(&self.grid.name)
    }
}

/// What a sweep did.
pub struct SweepOutcome {
    /// The runs trained, skipped and failed.
    pub runs: SweepReport,
    /// Where the failed runs are listed (removed when none failed).
    pub failed_list: PathBuf,
    /// The merge of an unsharded sweep (`None` for a shard), or the error
    /// of the merge, figures or report.
    pub merged: Result<Option<MergeReport>>,
    /// True if the figures and report.md were written.
    pub reported: bool,
    /// Appending the sweep's row to its log.
    pub logged: Result<()>,
}

impl SweepOutcome {
    /// The sweep's own error when runs failed: how many of the shard's
    /// `shard_runs` runs of the grid `grid_name`.
    pub fn failure(&self, grid_name: &str, shard_runs: usize) -> Result<()> {
        if self.runs.failed.is_empty() {
            return Ok(());
        }
        Err(Error::Internal {
            what: format!("sweep {grid_name}"),
            message: format!("{} of {shard_runs} runs failed", self.runs.failed.len()),
        })
    }
}

/// Runs `plan` (module docs); `started` is when the command started (the
/// log's start). Errors before training (a path, the lock, the claim) end
/// it; later ones are in the outcome, so the failures and the log row are
/// never lost to them.
pub fn execute(plan: &SweepPlan, started: SystemTime) -> Result<SweepOutcome> {
    let (k, n) = plan.shard;
    let runs = plan.grid.shard(k, n);
    let grid_dir = plan.grid_dir();
    // The runs held at once must fit the machine.
    if let Some(available) = runner::machine_bytes() {
        runner::check_concurrent_memory(&runs, plan.jobs, available)?;
    }
    // Every output path is checked before any work starts.
    crate::fsio::check_output_dir("--out", plan.out)?;
    crate::fsio::check_output_dir("grid dir --out/<name>", &grid_dir)?;
    // Runs are written into runs/: a file there, or a directory that takes
    // no new file, would fail every run after it trained.
    crate::fsio::check_output_dir("run dir --out/<name>/runs", &runner::runs_dir(&grid_dir))?;
    if let Some(dir) = plan.figures_dir {
        crate::fsio::check_output_dir(
            &format!("{}: key `figures_dir`", plan.grid_file.display()),
            dir,
        )?;
    }
    std::fs::create_dir_all(&grid_dir).map_err(|e| crate::fsio::io_error(&grid_dir, e))?;
    let _lock = super::lock::acquire(&grid_dir, k, n)?;
    claim_grid_dir(&grid_dir, plan.grid_file, plan.replace_grid)?;
    runner::write_run_list(&grid_dir, &plan.grid.runs)?;
    let reference_start = super::reference::cpu_seconds();
    if let Ok(text) = std::fs::read_to_string(plan.grid_file) {
        crate::store::write_text_atomic(&grid_dir.join("grid.toml"), &text)?;
    }
    let report = runner::run_all(&grid_dir, &runs, plan.jobs, plan.force)?;
    // Each failure is recorded in the grid dir (the other runs are kept and
    // merged); a sweep without failures clears the record.
    let failed_list = grid_dir.join(if n > 1 {
        format!("failed_runs-{k}-of-{n}.tsv")
    } else {
        runner::FAILED_LIST.to_string()
    });
    if report.failed.is_empty() {
        let _ = std::fs::remove_file(&failed_list);
    } else {
        let text: String = report
            .failed
            .iter()
            .map(|(id, e)| format!("{id}\t{}\n", e.replace(['\n', '\t'], " ")))
            .collect();
        crate::store::write_text_atomic(&failed_list, &text)?;
    }
    let mut reported = false;
    let merged = if n > 1 {
        Ok(None)
    } else {
        merge_and_report(plan, &grid_dir, &mut reported).map(Some)
    };
    let reference_end = super::reference::cpu_seconds();
    // The sweep's own duration, training to report, beside its results.
    let logged = super::log::append(
        &super::log::path(&grid_dir, k, n),
        &super::log::SweepEntry {
            started,
            ended: SystemTime::now(),
            runs_in_grid: plan.grid.runs.len(),
            runs_in_shard: runs.len(),
            trained: report.ran.len(),
            skipped: report.skipped.len(),
            failed: report.failed.len(),
            jobs: plan.jobs,
            shard: format!("{k}/{n}"),
            reference_cpu_seconds: (reference_start, reference_end),
        },
    );
    Ok(SweepOutcome {
        runs: report,
        failed_list,
        merged,
        reported,
        logged,
    })
}

/// Step 5: the merge, then (with at least one complete run, and unless
/// the plan says not to) the figures and report.md, and the figures' second
/// home; `reported` says whether they were written.
fn merge_and_report(plan: &SweepPlan, grid_dir: &Path, reported: &mut bool) -> Result<MergeReport> {
    let merged = merge_grid(grid_dir)?;
    if plan.report && merged.merged > 0 {
        crate::report::generate_all(grid_dir)?;
        if let Some(dir) = plan.figures_dir {
            let results = crate::report::load(grid_dir)?;
            let published = crate::report::Published::built_in()?;
            crate::report::figures::write_all(&results, &published, dir)?;
        }
        *reported = true;
    }
    Ok(merged)
}

/// A grid dir belongs to one grid file: another file with the same grid
/// name is refused unless `replace`. A dir without the record (written
/// before it existed) is claimed by this file.
fn claim_grid_dir(grid_dir: &Path, grid_file: &Path, replace: bool) -> Result<()> {
    let record = grid_dir.join(GRID_SOURCE);
    let mine = std::fs::canonicalize(grid_file).map_err(|e| crate::fsio::io_error(grid_file, e))?;
    let dir = std::fs::canonicalize(grid_dir).map_err(|e| crate::fsio::io_error(grid_dir, e))?;
    if let Ok(text) = std::fs::read_to_string(&record) {
        let recorded = text.trim();
        let owner = std::fs::canonicalize(dir.join(recorded)).ok();
        match owner {
            Some(owner) if owner != mine && !replace => {
                return Err(Error::input(
                    grid_file.display().to_string(),
                    format!(
                        "{} holds the results of another grid file with the same name ({}); \
                         give this grid another `name`, sweep into another --out, or pass \
                         --replace-grid to make this file its grid (the other grid's runs stay \
                         on disk but leave the merged tables)",
                        grid_dir.display(),
                        owner.display()
                    ),
                ));
            }
            Some(owner) if owner == mine => return Ok(()),
            // The recorded file is gone (moved or renamed): this file takes over.
            _ => {}
        }
    }
    crate::store::write_text_atomic(&record, &format!("{}\n", relative_path(&dir, &mine)))
}

/// `to` relative to the directory `from` (both absolute, canonical).
fn relative_path(from: &Path, to: &Path) -> String {
    let from: Vec<_> = from.components().collect();
    let to_parts: Vec<_> = to.components().collect();
    let common = from
        .iter()
        .zip(&to_parts)
        .take_while(|(a, b)| a == b)
        .count();
    let mut out = PathBuf::new();
    for _ in common..from.len() {
        out.push("..");
    }
    for c in to_parts.iter().skip(common) {
        out.push(c);
    }
    out.display().to_string()
}
