//! `uavcj sweep GRID.toml`: expand a grid file into runs, validate every one,
//! run what is not yet complete (resumable, shardable, parallel), merge the
//! tables and print a summary.

use std::path::{Path, PathBuf};

use clap::Args;

use crate::Result;
use crate::sweep::progress::{bytes_text, seconds_text};
use crate::sweep::{self, Grid, GridRun, executor, preview, runner};

const SWEEP_HELP: &str = "\
Grid file: name = \"...\", optional description, [base] (any run config keys),
[axes] (lists: scenario, algorithm, lp, seed, or any config key such as w_member or
\"m2ac.episodes\"), optional [per_scenario.\"5v5\"] tables of overrides. Later wins:
defaults < [base] < [per_scenario] < axes < --set. M2AC ignores the lp axis (one run).
Results: DIR/<name>/runs/<run id>/ per run, DIR/<name>/<table>.parquet merged.
A rerun skips complete runs; --shard K/N runs every N-th run (merge with `uavcj merge`).";

#[derive(Debug, Args)]
#[command(after_help = SWEEP_HELP)]
pub struct SweepArgs {
    /// The grid file.
    #[arg(value_name = "GRID.toml")]
    pub grid: PathBuf,

    /// Results directory; the grid's results go to DIR/GRID_NAME/
    /// [default: results]. With --out, nothing is written outside DIR (a
    /// grid's `figures_dir` is skipped unless --publish-figures).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,

    /// Also draw the figures into the grid's `figures_dir` when --out is
    /// given (without --out they always go there).
    #[arg(long)]
    pub publish_figures: bool,

    /// Runs trained in parallel (a rayon pool of J threads; M2AC's threads
    /// share it). Results do not depend on J. Default: the number of cores.
    #[arg(long, value_name = "J")]
    pub jobs: Option<usize>,

    /// Run only shard K of N (1-based): the runs whose index in the sorted
    /// run list is K-1 modulo N.
    #[arg(long, value_name = "K/N", allow_hyphen_values = true)]
    pub shard: Option<String>,

    /// Print the expanded run list and the work estimate; run nothing.
    #[arg(long)]
    pub dry_run: bool,

    /// For scripts: print the shard's runs as tab-separated lines under a
    /// header, `grid_name  grid_dir  runs_in_grid  run_id  complete` (1 or
    /// 0); run nothing.
    #[arg(long, conflicts_with = "dry_run")]
    pub list_runs: bool,

    /// Rerun runs that are already complete.
    #[arg(long)]
    pub force: bool,

    /// Make this grid file the grid of DIR/GRID_NAME even though another
    /// grid file with the same name wrote it (its runs stay on disk but
    /// leave the merged tables). Without it such a sweep is refused.
    #[arg(long)]
    pub replace_grid: bool,

    #[command(flatten)]
    pub shared: crate::cli::SharedFlags,

    /// Skip the figures and report after the sweep.
    #[arg(long)]
    pub no_report: bool,
}

pub fn run(args: &SweepArgs) -> Result<()> {
    let started = std::time::SystemTime::now();
    let jobs = executor::check_jobs(args.jobs)?;
    let shard = args.shard.as_deref().map(sweep::parse_shard).transpose()?;
    // Everything is validated here, before anything is written.
    let mut sets = args.shared.set.clone();
    if let Some(name) = args.shared.lp_solver {
        sets.push(format!("lp_solver={name}"));
    }
    let grid = Grid::load(&args.grid, &sets)?;
    let (k, n) = shard.unwrap_or((1, 1));
    let runs = grid.shard(k, n);
    let out = args.out.clone().unwrap_or_else(|| PathBuf::from("results"));
    let grid_dir = out.join(&grid.name);
    if args.list_runs {
        return print_list_runs(args, &grid, &grid_dir, &runs);
    }
    if args.dry_run {
        print_dry_run(&grid, &grid_dir, &runs, (k, n), jobs);
        return Ok(());
    }
    let figures_dir = executor::figures_home(
        &grid,
        !args.no_report,
        args.out.is_some(),
        args.publish_figures,
    );
    let plan = executor::SweepPlan {
        grid: &grid,
        grid_file: &args.grid,
        out: &out,
        shard: (k, n),
        jobs,
        force: args.force,
        replace_grid: args.replace_grid,
        report: !args.no_report,
        figures_dir,
    };
    let outcome = executor::execute(&plan, started)?;
    let report = &outcome.runs;
    crate::fsio::note_line(&format!(
        "{} runs trained, {} already complete, {} failed",
        report.ran.len(),
        report.skipped.len(),
        report.failed.len()
    ));
    let printed = match &outcome.merged {
        _ if n > 1 => crate::cli::out(&format!(
            "shard {k}/{n} done: runs in {}; combine the shards with `uavcj merge {}`\n",
            runner::runs_dir(&grid_dir).display(),
            grid_dir.display()
        )),
        Ok(Some(merged)) => super::merge::print_merge(merged),
        _ => Ok(()),
    };
    if outcome.reported {
        crate::fsio::note_line(&format!(
            "figures in {}, report in {}",
            grid_dir.join("figures").display(),
            grid_dir.join("report.md").display()
        ));
        if let Some(dir) = figures_dir {
            crate::fsio::note_line(&format!("figures also in {}", dir.display()));
        }
    }
    if !report.failed.is_empty() {
        for (id, e) in &report.failed {
            crate::fsio::note_line(&format!("failed: {id}: {e}"));
        }
        crate::fsio::note_line(&format!(
            "the failures are listed in {}; rerun the same command to retry them (complete \
             runs are kept)",
            outcome.failed_list.display()
        ));
    }
    let failure = outcome.failure(&grid.name, runs.len());
    outcome.merged?;
    outcome.logged?;
    printed?;
    failure
}

/// `--list-runs`: the shard's runs as tab-separated lines under a header.
fn print_list_runs(args: &SweepArgs, grid: &Grid, grid_dir: &Path, runs: &[&GridRun]) -> Result<()> {
    let listed = preview::list_runs(grid, &args.grid, grid_dir, runs)?;
    let dir = grid_dir.display();
    println!("grid_name\tgrid_dir\truns_in_grid\trun_id\tcomplete");
    for r in listed {
        println!(
            "{}\t{dir}\t{}\t{}\t{}",
            grid.name,
            grid.runs.len(),
            r.run_id,
            u8::from(r.complete)
        );
    }
    Ok(())
}

/// `--dry-run`: the expanded run list of shard `k` of `n` and the work
/// estimate.
fn print_dry_run(
    grid: &Grid,
    grid_dir: &Path,
    runs: &[&GridRun],
    (k, n): (usize, usize),
    jobs: usize,
) {
    println!(
        "grid {} ({} runs{}) -> {}",
        grid.name,
        grid.runs.len(),
        if n > 1 {
            format!(", shard {k}/{n}: {} runs", runs.len())
        } else {
            String::new()
        },
        grid_dir.display()
    );
    if let Some(d) = &grid.description {
        println!("  {d}");
    }
    let estimate = preview::estimate(grid_dir, runs, jobs);
    for r in &estimate.runs {
        // Episodes as the config counts them: per thread (M2AC: × N).
        let episodes = if r.threads > 1 {
            format!("{}×{}", r.episodes, r.threads)
        } else {
            r.episodes.to_string()
        };
        println!(
            "{:<60} {:>10} episodes  ~{:>10.0} env steps  ~{}  ~{}{}",
            r.run_id,
            episodes,
            r.env_steps,
            seconds_text(r.seconds),
            bytes_text(r.bytes),
            if r.complete { "  (complete)" } else { "" }
        );
    }
    println!(
        "total ~{:.0} env steps, roughly {} of training and {} of exact solves and \
         evaluation on one core (good to a factor of a few; the LP learners' own \
         checkpoint LPs are not included)",
        estimate.env_steps,
        seconds_text(estimate.train_seconds),
        seconds_text(estimate.exact_seconds)
    );
    if let Some(e) = estimate.memory_refusal {
        println!("note: the sweep would refuse this: {e}");
    }
}
