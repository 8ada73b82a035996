//! `uavcj figures`: the paper's figures 3–9 and this harness's 10–14 as PNG and SVG, from a results
//! directory's stored Parquet tables only.

use std::path::PathBuf;

use clap::Args;

use crate::Result;
use crate::report::{self, Published};

#[derive(Debug, Args)]
pub struct FiguresArgs {
    /// A grid dir holding the merged tables (runs.parquet, curves.parquet, …),
    /// or a dir whose subdirectories are grid dirs (read together).
    #[arg(value_name = "RESULTS_DIR")]
    pub results_dir: PathBuf,

    /// Where the figures go [default: RESULTS_DIR/figures].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,

    /// The paper's numbers (the decision-time bound drawn in Fig. 9)
    /// [default: the built-in copy of experiments/published.toml].
    #[arg(long, value_name = "FILE")]
    pub published: Option<PathBuf>,
}

/// Reads every table first (a missing or corrupt one is an input error,
/// exit code 2, and nothing is written), then draws each figure; a figure
/// without data is skipped with a note on stderr.
pub fn run(args: &FiguresArgs) -> Result<()> {
    let published = match &args.published {
        Some(p) => Published::load(p)?,
        None => Published::built_in()?,
    };
    let results = report::load(&args.results_dir)?;
    results.require_runs(&args.results_dir)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| args.results_dir.join("figures"));
    crate::fsio::check_output_dir(if args.out.is_some() { "--out" } else { "figures dir" }, &out)?;
    for note in report::figures::write_all(&results, &published, &out)? {
        crate::fsio::note_line(&format!("{note}"));
    }
    crate::fsio::note_line(&format!("figures in {}", out.display()));
    Ok(())
}
