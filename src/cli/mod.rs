//! The `uavcj` command line: one module per subcommand. `main.rs` only
//! parses, calls [`run()`], prints errors with their causes and sets the exit
//! code.

pub mod figures;
pub mod merge;
pub mod report;
pub mod run;
pub mod solve;
pub mod sweep;

use clap::{Parser, Subcommand, ValueEnum};

use crate::lp::LpMethod;

/// Research harness for UAV swarm confrontation jamming: the two-swarm
/// Markov game of He et al. (Drones 2024), its exact Markov perfect
/// equilibrium, and learners (the paper's M2AC, M2DQN and MAQL among them)
/// judged against it.
#[derive(Debug, Parser)]
#[command(name = "uavcj", version)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Solve a scenario exactly: the Markov perfect equilibrium by backward
    /// induction with one matrix-game LP per state (T·N LPs).
    Solve(solve::SolveArgs),
    /// Train one learner (see --algorithm) on one scenario, then judge it
    /// exactly: value estimate, J against the equilibrium Blue,
    /// exploitability, decision latency.
    Run(run::RunArgs),
    /// Draw the paper's figures 3–9 and this harness's 10–14 (PNG and SVG) from a results directory's
    /// stored Parquet tables.
    Figures(figures::FiguresArgs),
    /// Write report.md and CSVs (Table 4, decision time, quality,
    /// sensitivity) beside the paper's published numbers.
    Report(report::ReportArgs),
    /// Run a grid of runs from a grid file (resumable, shardable, parallel)
    /// into Parquet tables, merge them and print a summary.
    Sweep(sweep::SweepArgs),
    /// Merge the complete runs of a grid dir (or of every grid dir in a
    /// results dir) into the grid's tables.
    Merge(merge::MergeArgs),
}

/// The LP method (config key `lp`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum LpArg {
    /// Dual simplex (microlp by default; HiGHS dual simplex with --features highs).
    Ds,
    /// Interior point (clarabel by default; HiGHS IPM with --features highs).
    Ipm,
}

impl From<LpArg> for LpMethod {
    fn from(a: LpArg) -> LpMethod {
        match a {
            LpArg::Ds => LpMethod::Ds,
            LpArg::Ipm => LpMethod::Ipm,
        }
    }
}

impl Cli {
    /// True for the subcommands that train learners (run, sweep).
    pub fn trains(&self) -> bool {
        matches!(self.command, Command::Run(_) | Command::Sweep(_))
    }
}

/// The flags that `run`, `sweep` and `solve` share, defined once.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct SharedFlags {
    /// The LP solver by name: microlp, clarabel, highs-ds, highs-ipm or
    /// native (run, sweep: of the LP learners, the config key `lp_solver`;
    /// solve: of the exact solve, default native).
    #[arg(long, value_name = "NAME", value_parser = parse_solver)]
    pub lp_solver: Option<crate::lp::SolverName>,

    /// Override a config key, e.g. --set gamma=0.95 or --set
    /// m2ac.episodes=200, after every file (repeatable; solve takes the
    /// game's keys only).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

/// Parses `--lp-solver NAME`: a known solver that this build has (else the
/// message names the feature to enable; clap exits with code 2).
pub fn parse_solver(s: &str) -> std::result::Result<crate::lp::SolverName, String> {
    let name: crate::lp::SolverName = s.parse()?;
    name.backend()?;
    Ok(name)
}

/// Writes `text` to stdout. A closed pipe (`uavcj … | head -1`) ends the
/// output quietly, as Unix tools do, and the command goes on (a sweep still
/// logs its row); any other write error is returned.
pub fn out(text: &str) -> crate::Result<()> {
    use std::io::Write as _;
    let mut stdout = std::io::stdout().lock();
    match stdout.write_all(text.as_bytes()).and_then(|()| stdout.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(crate::Error::Io {
            path: "standard output".into(),
            source: e,
        }),
        _ => Ok(()),
    }
}

/// True for a command that only reads and prints: on a closed stdout pipe
/// it ends as Unix tools do (SIGPIPE, exit 141 in the shell) rather than
/// panicking. A command that trains keeps SIGPIPE ignored and prints
/// through [`out`], so a closed pipe never kills it before its results
/// and log are written.
fn ends_on_closed_pipe(command: &Command) -> bool {
    match command {
        Command::Run(_) => false,
        Command::Sweep(args) => args.dry_run || args.list_runs,
        Command::Solve(_) | Command::Figures(_) | Command::Report(_) | Command::Merge(_) => true,
    }
}

/// Runs a parsed command line.
pub fn run(cli: Cli) -> crate::Result<()> {
    if ends_on_closed_pipe(&cli.command) {
        // Rust ignores SIGPIPE, which turns a write to a closed pipe into a
        // panic in `println!`; the default action ends the process quietly.
        unsafe {
            libc::signal(libc::SIGPIPE, libc::SIG_DFL);
        }
    }
    match &cli.command {
        Command::Sweep(_) => crate::sweep::signals::install(
            "interrupted — complete runs are kept; rerun the same command to resume",
        ),
        Command::Run(_) => crate::sweep::signals::install("interrupted — rerun the same command"),
        _ => {}
    }
    match cli.command {
        Command::Solve(args) => solve::run(&args),
        Command::Run(args) => run::run(&args),
        Command::Figures(args) => figures::run(&args),
        Command::Report(args) => report::run(&args),
        Command::Sweep(args) => sweep::run(&args),
        Command::Merge(args) => merge::run(&args),
    }
}
