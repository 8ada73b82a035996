//! `uavcj report`: Table 4, decision time, quality and sensitivity beside the
//! paper's published numbers, as RESULTS_DIR/report.md plus CSVs, from the
//! stored Parquet tables only.

use std::path::PathBuf;

use clap::Args;

use crate::Result;
use crate::report::quality::QualityLevels;
use crate::report::{self, Published};

#[derive(Debug, Args)]
pub struct ReportArgs {
    /// A grid dir holding the merged tables (runs.parquet, …), or a dir whose
    /// subdirectories are grid dirs (e.g. a main grid and a sensitivity
    /// grid), read together. report.md and the CSVs are written here.
    #[arg(value_name = "RESULTS_DIR")]
    pub results_dir: PathBuf,

    /// The paper's numbers to compare against
    /// [default: the built-in copy of experiments/published.toml].
    #[arg(long, value_name = "FILE")]
    pub published: Option<PathBuf>,

    /// Quality levels of the time-to-quality tables: `uniform` (the
    /// uniform-random Red's exploitability at each size) and percentages
    /// of V*_0, comma-separated.
    #[arg(long, value_name = "LIST", default_value = "uniform,10,5,3,1")]
    pub levels: String,

    /// Also draw RESULTS_DIR/figures/ and list them in report.md, as a
    /// sweep's report does.
    #[arg(long)]
    pub figures: bool,
}

/// Reads every table first (a missing or corrupt one is an input error,
/// exit code 2, and nothing is written), then writes each output atomically.
pub fn run(args: &ReportArgs) -> Result<()> {
    let levels = QualityLevels::parse(&args.levels, &format!("--levels {}", args.levels))?;
    let published = match &args.published {
        Some(p) => Published::load(p)?,
        None => Published::built_in()?,
    };
    let results = report::load(&args.results_dir)?;
    results.require_runs(&args.results_dir)?;
    crate::fsio::check_output_dir("RESULTS_DIR", &args.results_dir)?;
    let notes = match args.figures {
        true => Some(report::figures::write_all(
            &results,
            &published,
            &args.results_dir.join("figures"),
        )?),
        false => None,
    };
    report::tables::write_report(&results, &published, &args.results_dir, notes.as_deref(), &levels)?;
    crate::fsio::note_line(&format!("wrote {}", args.results_dir.join("report.md").display()));
    Ok(())
}
