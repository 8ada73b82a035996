//! `uavcj run`: train one learner on one scenario, judge it against the
//! exact equilibrium and print a summary.

use std::fmt::Write as _;
use std::path::PathBuf;

use clap::Args;

use crate::cli::LpArg;
use crate::learn::Algorithm;
use crate::run::{self, RunConfig, RunOutput};
use crate::Result;

/// Parses `--algorithm` against the registered learners.
fn parse_algorithm(s: &str) -> std::result::Result<Algorithm, String> {
    s.parse()
}

/// The help after the flags: the `--set` keys, with every registered
/// learner's table.
fn run_help() -> String {
    let learners: Vec<&str> = trained().map(|a| a.as_str()).collect();
    let tables: Vec<String> = learners.iter().map(|a| format!("{a}.<key>")).collect();
    format!(
        "Config keys for --set (dotted; bare game parameters such as w_member mean params.w_member):\n  \
         seed, exploring_starts, replicate, eval.checkpoints, eval.latency_episodes, eval.forecast_episodes,\n  \
         params.<game parameter>, {}\n\
         The learner tables and their defaults are documented in src/learn/{{{}}}.rs\n\
         (`uavcj run --print-config` shows every key with its default).",
        tables.join(", "),
        learners.join(","),
    )
}

/// The help of `--lp`: which registered learners it applies to.
fn lp_help() -> String {
    let name = |a: &&Algorithm| a.as_str().to_uppercase();
    let (lp, free): (Vec<_>, Vec<_>) = trained().partition(|a| a.uses_lp());
    format!(
        "LP method of {} ({} use no LP)",
        lp.iter().map(name).collect::<Vec<_>>().join(" and "),
        free.iter().map(name).collect::<Vec<_>>().join(", ")
    )
}

/// The registered learners that train (the reference rows have no keys).
fn trained() -> impl Iterator<Item = &'static Algorithm> {
    Algorithm::ALL.iter().filter(|a| !a.is_reference())
}

/// The short help of `--algorithm`: the names.
fn algorithm_names() -> String {
    let names = |reference: bool| {
        Algorithm::ALL
            .iter()
            .filter(|a| a.is_reference() == reference)
            .map(|a| a.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    };
    format!(
        "The learner to train: {} (default {}), or a reference row: {}",
        names(false),
        Algorithm::default().as_str(),
        names(true)
    )
}

/// The help of `--algorithm`: every registered learner and reference row
/// with its line.
pub fn algorithm_help() -> String {
    let mut s = format!(
        "The learner to train (default {}):",
        Algorithm::default().as_str()
    );
    for a in Algorithm::ALL {
        let _ = write!(s, "\n  {:<8} {}", a.as_str(), a.about());
    }
    s
}

#[derive(Debug, Args)]
#[command(after_help = run_help())]
pub struct RunArgs {
    /// Built-in scenario (3v3, 4v4, 5v5, 2v2-toy) or a scenario TOML file.
    #[arg(long, value_name = "NAME|FILE")]
    pub scenario: Option<String>,

    /// The learner to train (the lists are the registered learners').
    #[arg(long, value_parser = parse_algorithm, help = algorithm_names(), long_help = algorithm_help())]
    pub algorithm: Option<Algorithm>,

    /// LP method of the LP learners (the others use no LP).
    #[arg(long, value_enum, help = lp_help())]
    pub lp: Option<LpArg>,

    /// The run's seed (every random stream is derived from it), 0 to
    /// 2^63 − 1 (it is stored as a signed 64-bit integer).
    #[arg(long, value_parser = clap::value_parser!(u64).range(..=i64::MAX as u64))]
    pub seed: Option<u64>,

    /// A run config TOML file (any keys; the flags above and --set win).
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,

    #[command(flatten)]
    pub shared: crate::cli::SharedFlags,

    /// Write the resolved config and the run's tables into DIR (a new or
    /// empty directory; see --force).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,

    /// Let --out write into a directory that is not empty (its run files
    /// are replaced; other files are left alone).
    #[arg(long)]
    pub force: bool,

    /// Print one JSON object instead of a text summary.
    #[arg(long)]
    pub json: bool,

    /// Print the resolved config (every key, defaults filled in) and exit.
    #[arg(long)]
    pub print_config: bool,
}

/// The run config the flags describe.
pub fn config_from_args(args: &RunArgs) -> Result<RunConfig> {
    let mut config = match &args.config {
        Some(path) => RunConfig::from_file(path)?,
        None => RunConfig::default(),
    };
    if let Some(s) = &args.scenario {
        // The flag wins over the config file's scenario and its stored tracks.
        config.scenario = s.clone();
        config.scenario_data = None;
    }
    if let Some(a) = args.algorithm {
        config.algorithm = a;
    }
    if let Some(lp) = args.lp {
        config.lp = lp.into();
    }
    if let Some(name) = args.shared.lp_solver {
        config.lp_solver = Some(name);
    }
    if let Some(seed) = args.seed {
        config.seed = seed;
    }
    config.with_overrides(&args.shared.set)
}

pub fn run(args: &RunArgs) -> Result<()> {
    let config = config_from_args(args)?;
    let origin = args
        .config
        .as_ref()
        .map_or("run config".to_string(), |p| p.display().to_string());
    let resolved = config.resolve(&origin)?;
    if args.print_config {
        return crate::cli::out(&resolved.print_toml());
    }
    if let Some(dir) = &args.out {
        run::record::check_out_dir(dir, args.force)?;
    }
    // Progress on stderr: a bar on a terminal, else a line every 15 s.
    let progress = crate::sweep::progress::Progress::single();
    let observer = progress.start_run(
        &format!(
            "{} on {}, seed {}",
            resolved.config.algorithm, resolved.game.name(), resolved.config.seed
        ),
        resolved.total_episodes(),
        1.0,
    );
    let output = run::run(&resolved, &observer);
    progress.finish_run(observer, "");
    progress.finish();
    let output = output?;
    if let Some(dir) = &args.out {
        run::record::write_run(dir, &resolved, &output)?;
    }
    if args.json {
        crate::cli::out(&format!("{}\n", output.summary_json()))
    } else {
        let threads = resolved.config.learner().threads(&resolved.game);
        crate::cli::out(&to_text(&output, threads))
    }
}

fn to_text(output: &RunOutput, threads: usize) -> String {
    let s = &output.summary;
    let mut t = String::new();
    // Learners without an LP record "none"; the solver is what ran.
    let lp = if s.lp_solver == "none" {
        String::new()
    } else {
        format!(", LP solver {}", s.learner_lp_form.solver_label(&s.lp_solver))
    };
    // Episodes as the config counts them (M2AC: per thread); env steps
    // count every step taken, the critic refit's included.
    let episodes = if threads > 1 {
        format!("{} episodes per thread × {threads} threads", s.episodes)
    } else {
        format!("{} episodes", s.episodes)
    };
    let _ = writeln!(
        t,
        "{} on {} (seed {}{lp}): {episodes}, {} env steps in {:.2} s",
        s.algorithm, s.scenario, s.seed, s.env_steps, s.train_seconds
    );
    let rel = |x: f64| 100.0 * x / s.exact_value_s0.abs().max(f64::MIN_POSITIVE);
    let _ = writeln!(t, "  exact V*_0(s_0)          {:.6}", s.exact_value_s0);
    let _ = writeln!(
        t,
        "  value estimate at s_0    {:.6}  ({:+.2}% of V*)",
        s.value_estimate_s0,
        rel(s.value_estimate_s0 - s.exact_value_s0)
    );
    let _ = writeln!(
        t,
        "  J vs equilibrium Blue    {:.6}  ({:+.2}% of V*)",
        s.j_vs_mpe_blue,
        rel(s.j_vs_mpe_blue - s.exact_value_s0)
    );
    let _ = writeln!(
        t,
        "  exploitability           {:.6}  ({:.2}% of V*)",
        s.exploitability,
        rel(s.exploitability)
    );
    if !s.thread_values_s0.is_empty() {
        for (n, (v, br)) in s
            .thread_values_s0
            .iter()
            .zip(&s.thread_br_values_s0)
            .enumerate()
        {
            let mark = if s.decided_thread_s0 == Some(n) {
                "  <- decision"
            } else {
                ""
            };
            let _ = writeln!(
                t,
                "  thread B{n} critic V(s_0)  {:.6}  (exact best response to B{n}: {:.6}, {:+.2}%){mark}",
                v,
                br,
                100.0 * (v - br) / br.abs().max(f64::MIN_POSITIVE)
            );
        }
    }
    // A standard deviation needs two samples; one has none to print.
    let std = if output.latencies_us.len() < 2 {
        "n/a".to_string()
    } else {
        format!("{:.2}", s.decision_latency_std_us)
    };
    let _ = writeln!(
        t,
        "  decision latency         mean {:.2} µs, std {std}, p50 {:.2}, p99 {:.2} ({} samples)",
        s.decision_latency_mean_us,
        s.decision_latency_p50_us,
        s.decision_latency_p99_us,
        output.latencies_us.len()
    );
    t
}
