//! `uavcj merge DIR`: combine the complete runs of a grid dir (or of every
//! grid dir in a results dir) into the merged tables, e.g. after sharded
//! sweeps.

use std::path::{Path, PathBuf};

use clap::Args;

use crate::sweep::{self, MergeReport};
use crate::{Error, Result};

#[derive(Debug, Args)]
pub struct MergeArgs {
    /// A grid dir (DIR/GRID_NAME) or a results dir containing grid dirs.
    #[arg(value_name = "DIR")]
    pub dir: PathBuf,
}

/// Merges every grid dir named; a grid dir without a complete run keeps
/// its merged tables and is an input error when it is the only one (or
/// every one) named.
pub fn run(args: &MergeArgs) -> Result<()> {
    let grids = sweep::grid_dirs(&args.dir)?;
    let mut empty = Vec::new();
    for grid_dir in &grids {
        let report = merge_and_print(grid_dir)?;
        if report.merged == 0 {
            empty.push(report);
        }
    }
    match empty.first() {
        Some(report) if empty.len() == grids.len() => Err(no_complete_runs(report)),
        _ => Ok(()),
    }
}

/// The error of a merge that found no complete run.
fn no_complete_runs(report: &MergeReport) -> Error {
    Error::input(
        report.grid_dir.display().to_string(),
        format!(
            "none of the grid's {} runs is complete, so there is nothing to merge (merged \
             tables from before are left as they were); run the grid's `uavcj sweep` first",
            report.missing.len()
        ),
    )
}

/// Merges one grid dir and prints where the tables are and the summary;
/// a grid dir without a complete run is left as it was, with a note.
pub fn merge_and_print(grid_dir: &Path) -> Result<MergeReport> {
    let report = sweep::merge_grid(grid_dir)?;
    print_merge(&report)?;
    Ok(report)
}

/// Prints a merge: where the tables are and the summary (stdout), or that
/// there was nothing to merge (stderr).
pub fn print_merge(report: &MergeReport) -> Result<()> {
    let grid_dir = &report.grid_dir;
    if report.merged == 0 {
        crate::fsio::note_line(&format!(
            "{}: no complete run to merge; the merged tables are left as they were",
            grid_dir.display()
        ));
        return Ok(());
    }
    crate::cli::out(&format!(
        "{}: merged {} complete runs into {}/<table>.parquet{}\n{}",
        grid_dir.display(),
        report.merged,
        grid_dir.display(),
        if report.missing.is_empty() {
            String::new()
        } else {
            format!(
                " ({} runs of the grid not complete yet)",
                report.missing.len()
            )
        },
        sweep::summary_table(&report.results.runs)
    ))
}
