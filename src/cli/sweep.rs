//! `uavcj sweep GRID.toml`: expand a grid file into runs, validate every one,
//! run what is not yet complete (resumable, shardable, parallel), merge the
//! tables and print a summary.

use std::path::{Path, PathBuf};

use clap::Args;

use crate::sweep::progress::seconds_text;
use crate::sweep::{self, Grid, runner};
use crate::{Error, Result};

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
    let jobs = args
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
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
    // With --out, nothing goes outside it unless asked.
    let figures_dir = grid
        .figures_dir
        .as_deref()
        .filter(|_| !args.no_report && (args.out.is_none() || args.publish_figures));

    if args.list_runs {
        let dir = grid_dir.display().to_string();
        for (what, text) in [
            ("grid name", grid.name.as_str()),
            ("grid dir", dir.as_str()),
        ] {
            if text.contains(['\t', '\n', '\r']) {
                return Err(Error::input(
                    args.grid.display().to_string(),
                    format!("--list-runs: the {what} {text:?} holds a tab or a line break"),
                ));
            }
        }
        println!("grid_name\tgrid_dir\truns_in_grid\trun_id\tcomplete");
        for r in &runs {
            let done = crate::store::is_complete(&runner::runs_dir(&grid_dir).join(&r.ids.run_id));
            println!(
                "{}\t{dir}\t{}\t{}\t{}",
                grid.name,
                grid.runs.len(),
                r.ids.run_id,
                u8::from(done)
            );
        }
        return Ok(());
    }

    if args.dry_run {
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
        let (mut steps, mut secs, mut exact) = (0.0, 0.0, 0.0);
        for r in &runs {
            let (s, t) = (runner::estimated_env_steps(r), runner::estimated_seconds(r));
            let x = runner::estimated_exact_seconds(r);
            steps += s;
            secs += t;
            exact += x;
            let t = t + x;
            let done = crate::store::is_complete(&runner::runs_dir(&grid_dir).join(&r.ids.run_id));
            // Episodes as the config counts them: per thread (M2AC: × N).
            let threads = r.total_episodes() / r.episodes().max(1);
            let episodes = if threads > 1 {
                format!("{}×{threads}", r.episodes())
            } else {
                r.episodes().to_string()
            };
            let bytes: f64 = crate::run::config::memory_parts(&r.resolved.game, &r.resolved.config)
                .iter()
                .map(|p| p.1)
                .sum();
            println!(
                "{:<60} {:>10} episodes  ~{:>10.0} env steps  ~{}  ~{}{}",
                r.ids.run_id,
                episodes,
                s,
                seconds_text(t),
                bytes_text(bytes),
                if done { "  (complete)" } else { "" }
            );
        }
        println!(
            "total ~{steps:.0} env steps, roughly {} of training and {} of exact solves and \
             evaluation on one core (good to a factor of a few; the LP learners' own \
             checkpoint LPs are not included)",
            seconds_text(secs),
            seconds_text(exact)
        );
        return Ok(());
    }

    // Every output path is checked before any work starts.
    crate::fsio::check_output_dir("--out", &out)?;
    crate::fsio::check_output_dir("grid dir --out/<name>", &grid_dir)?;
    if let Some(dir) = figures_dir {
        crate::fsio::check_output_dir(
            &format!("{}: key `figures_dir`", args.grid.display()),
            dir,
        )?;
    }
    std::fs::create_dir_all(&grid_dir).map_err(|source| Error::Io {
        path: grid_dir.clone(),
        source,
    })?;
    let _lock = sweep::lock::acquire(&grid_dir, k, n)?;
    claim_grid_dir(&grid_dir, &args.grid, args.replace_grid)?;
    runner::write_run_list(&grid_dir, &grid.runs)?;
    if let Ok(text) = std::fs::read_to_string(&args.grid) {
        crate::store::write_text_atomic(&grid_dir.join("grid.toml"), &text)?;
    }
    let report = sweep::run_all(&grid_dir, &runs, jobs, args.force)?;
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
    eprintln!(
        "{} runs trained, {} already complete, {} failed",
        report.ran.len(),
        report.skipped.len(),
        report.failed.len()
    );
    if n > 1 {
        println!(
            "shard {k}/{n} done: runs in {}; combine the shards with `uavcj merge {}`",
            runner::runs_dir(&grid_dir).display(),
            grid_dir.display()
        );
    } else {
        after_sweep(&grid_dir, !args.no_report, figures_dir)?;
    }
    // The sweep's own duration, training to report, beside its results.
    sweep::log::append(
        &sweep::log::path(&grid_dir, k, n),
        &sweep::log::SweepEntry {
            started,
            ended: std::time::SystemTime::now(),
            runs_in_grid: grid.runs.len(),
            runs_in_shard: runs.len(),
            trained: report.ran.len(),
            skipped: report.skipped.len(),
            failed: report.failed.len(),
            jobs,
            shard: format!("{k}/{n}"),
        },
    )?;
    if !report.failed.is_empty() {
        for (id, e) in &report.failed {
            eprintln!("failed: {id}: {e}");
        }
        eprintln!(
            "the failures are listed in {}; rerun the same command to retry them (complete \
             runs are kept)",
            failed_list.display()
        );
        return Err(Error::Internal {
            what: format!("sweep {}", grid.name),
            message: format!("{} of {} runs failed", report.failed.len(), runs.len()),
        });
    }
    Ok(())
}

/// Bytes as people read them: `12 MB`, `1.5 GB`.
fn bytes_text(b: f64) -> String {
    if b < 1e9 {
        format!("{:.0} MB", (b / 1e6).max(1.0))
    } else {
        format!("{:.1} GB", b / 1e9)
    }
}

/// `--jobs` is at most this many per core.
pub const MAX_JOBS_PER_CORE: usize = 4;

/// The file in a grid dir naming the grid file that owns it (a path
/// relative to the grid dir, so it survives moving or cloning the tree).
pub const GRID_SOURCE: &str = "grid_source.txt";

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
    for c in &to_parts[common..] {
        out.push(c);
    }
    out.display().to_string()
}

/// What follows a finished (unsharded) sweep: merge the tables, print the
/// summary, then draw the figures and write report.md from the merged
/// tables, unless `--no-report` (`report` false).
pub fn after_sweep(grid_dir: &Path, report: bool, figures_dir: Option<&Path>) -> Result<()> {
    super::merge::merge_and_print(grid_dir)?;
    if report {
        crate::report::generate_all(grid_dir)?;
        eprintln!(
            "figures in {}, report in {}",
            grid_dir.join("figures").display(),
            grid_dir.join("report.md").display()
        );
        if let Some(dir) = figures_dir {
            let results = crate::report::load(grid_dir)?;
            let published = crate::report::Published::built_in()?;
            crate::report::figures::write_all(&results, &published, dir)?;
            eprintln!("figures also in {}", dir.display());
        }
    }
    Ok(())
}
