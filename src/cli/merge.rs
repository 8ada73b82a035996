//! `uavcj merge DIR`: combine the complete runs of a grid dir (or of every
//! grid dir in a results dir) into the merged tables, e.g. after sharded
//! sweeps.

use std::path::{Path, PathBuf};

use clap::Args;

use crate::Result;
use crate::sweep::{self, MergeReport};

#[derive(Debug, Args)]
pub struct MergeArgs {
    /// A grid dir (DIR/GRID_NAME) or a results dir containing grid dirs.
    #[arg(value_name = "DIR")]
    pub dir: PathBuf,
}

pub fn run(args: &MergeArgs) -> Result<()> {
    for grid_dir in sweep::grid_dirs(&args.dir)? {
        merge_and_print(&grid_dir)?;
    }
    Ok(())
}

/// Merges one grid dir and prints where the tables are and the summary.
pub fn merge_and_print(grid_dir: &Path) -> Result<MergeReport> {
    let report = sweep::merge_grid(grid_dir)?;
    println!(
        "{}: merged {} complete runs into {}/<table>.parquet{}",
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
        }
    );
    print!("{}", sweep::summary_table(&report.results.runs));
    Ok(report)
}
