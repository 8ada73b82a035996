//! The cases of a hostile pass over the sweep, the store and the command
//! line: a grid whose every run fails, a merge without a complete run, a
//! closed stdout pipe, a run id longer than a directory name, `--set` on an
//! axis, a copied run dir, a `run_ids.txt` reaching outside the grid, an
//! unwritable merged table, and paths the OS refuses. Each ends with a
//! clear message and the right exit code, and loses nothing.

use std::os::fd::{FromRawFd, OwnedFd};
use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

use uavcj::run::{self, RunConfig};
use uavcj::store::{self, Results, Table};

const BIN: &str = env!("CARGO_BIN_EXE_uavcj");

/// Cheap evaluation: the reference row `uniform` trains nothing.
const BASE: &str = "[base]\neval.checkpoints = 1\neval.latency_episodes = 1\n\
                    eval.forecast_episodes = 1\n";

/// A grid `g` of uniform-random runs on 2v2-toy over `seeds`, plus `axes`.
fn grid(seeds: &str, axes: &str) -> String {
    format!(
        "name = 'g'\n{BASE}[axes]\nscenario = ['2v2-toy']\nalgorithm = ['uniform']\n\
         seed = [{seeds}]\n{axes}"
    )
}

fn setup(body: &str) -> (tempfile::TempDir, PathBuf) {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("g.toml"), body).unwrap();
    let g = tmp.path().join("r/g");
    (tmp, g)
}

fn uavcj(cwd: &Path, args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .current_dir(cwd)
        .env_remove("UAVCJ_FAULT")
        .output()
        .unwrap()
}

fn sweep(cwd: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["sweep", "g.toml", "--out", "r", "--jobs", "1", "--no-report"];
    args.extend(extra);
    uavcj(cwd, &args)
}

fn text(o: &Output) -> String {
    format!(
        "status {:?}\nstdout:\n{}\nstderr:\n{}",
        o.status,
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn ok(o: &Output) {
    assert!(o.status.success(), "{}", text(o));
}

fn refused(o: &Output, needles: &[&str]) {
    assert_eq!(o.status.code(), Some(2), "{}", text(o));
    let err = String::from_utf8_lossy(&o.stderr);
    for n in needles {
        assert!(err.contains(n), "missing {n:?} in:\n{err}");
    }
}

/// The run ids of the grid, as `--list-runs` prints them.
fn run_ids(cwd: &Path) -> Vec<String> {
    let o = sweep(cwd, &["--list-runs"]);
    ok(&o);
    String::from_utf8_lossy(&o.stdout)
        .lines()
        .skip(1)
        .filter_map(|l| l.split('\t').nth(3).map(str::to_string))
        .collect()
}

/// Sweeps and figures of a grid without one complete run end with their
/// failures, a log row and exit codes 1 (sweep) and 2 (report, figures),
/// never a panic.
#[test]
fn a_grid_whose_every_run_fails_reports_its_failures_and_logs_the_sweep() {
    let (tmp, g) = setup(&grid("1", ""));
    let ids = run_ids(tmp.path());
    assert_eq!(ids.len(), 1);
    let o = Command::new(BIN)
        .args(["sweep", "g.toml", "--out", "r", "--jobs", "1"])
        .current_dir(tmp.path())
        .env("UAVCJ_FAULT", format!("panic:{}", ids[0]))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains(&format!("failed: {}", ids[0])), "{err}");
    assert!(err.contains("rerun the same command to retry them"), "{err}");
    let log = std::fs::read_to_string(g.join("sweeps.csv")).unwrap();
    assert_eq!(log.lines().count(), 2, "{log}");
    assert_eq!(log.lines().nth(1).unwrap().split(',').nth(7), Some("1"), "{log}");
    assert!(!g.join(".lock-all").exists());

    // Merged tables without a row (an older build merged such a grid):
    // report and figures refuse them, nothing is written.
    Results::default().write(&g).unwrap();
    for cmd in ["report", "figures"] {
        let o = uavcj(tmp.path(), &[cmd, "r/g"]);
        refused(&o, &["r/g", "no run"]);
    }
    assert!(!g.join("report.md").exists() && !g.join("figures").exists());
}

/// A merge that finds no complete run leaves good merged tables alone and
/// says why (exit 2).
#[test]
fn a_merge_without_a_complete_run_keeps_the_merged_tables() {
    let (tmp, g) = setup(&grid("1", ""));
    ok(&sweep(tmp.path(), &[]));
    let before: Vec<Vec<u8>> = Table::ALL
        .iter()
        .map(|t| std::fs::read(t.path_in(&g)).unwrap())
        .collect();
    let id = &run_ids(tmp.path())[0];
    std::fs::remove_file(g.join("runs").join(id).join(store::COMPLETE)).unwrap();
    let o = uavcj(tmp.path(), &["merge", "r/g"]);
    refused(&o, &["r/g", "none of the grid's 1 runs is complete", "uavcj sweep"]);
    let after: Vec<Vec<u8>> = Table::ALL
        .iter()
        .map(|t| std::fs::read(t.path_in(&g)).unwrap())
        .collect();
    assert!(before == after, "the merged tables changed");
}

/// The write end of a pipe whose read end is already closed.
fn closed_pipe() -> Stdio {
    let mut fds = [0; 2];
    // CLOEXEC: no other test's child keeps the read end open.
    assert_eq!(unsafe { libc::pipe2(fds.as_mut_ptr(), libc::O_CLOEXEC) }, 0);
    unsafe { libc::close(fds[0]) };
    Stdio::from(unsafe { OwnedFd::from_raw_fd(fds[1]) })
}

/// A command whose stdout is a pipe already closed (`| head -1` after the
/// first line) ends quietly: exit 0, or killed by SIGPIPE as `cat` is, and
/// never a panic. A sweep or run that trains finishes and exits 0.
#[test]
fn a_closed_stdout_pipe_ends_quietly() {
    let (tmp, g) = setup(&grid("1, 2", ""));
    let run = |args: &[&str]| {
        Command::new(BIN)
            .args(args)
            .current_dir(tmp.path())
            .stdout(closed_pipe())
            .stderr(Stdio::piped())
            .output()
            .unwrap()
    };
    let quiet = |o: &Output, trains: bool| {
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!err.contains("panicked") && !err.contains("Broken pipe"), "{}", text(o));
        let by_sigpipe = o.status.signal() == Some(libc::SIGPIPE);
        assert!(
            o.status.code() == Some(0) || (!trains && by_sigpipe),
            "{}",
            text(o)
        );
    };
    let sweep_args = ["sweep", "g.toml", "--out", "r", "--jobs", "1", "--no-report"];
    for extra in [&["--dry-run"][..], &["--list-runs"]] {
        let args: Vec<&str> = sweep_args.iter().chain(extra).copied().collect();
        quiet(&run(&args), false);
    }
    quiet(&run(&["solve", "--scenario", "2v2-toy", "--json"]), false);
    quiet(&run(&["solve", "--scenario", "2v2-toy"]), false);
    // Training commands: the results and the log are written, exit 0.
    quiet(&run(&sweep_args), true);
    assert_eq!(Results::load(&g).unwrap().runs.len(), 2);
    assert_eq!(std::fs::read_to_string(g.join("sweeps.csv")).unwrap().lines().count(), 2);
    quiet(&run(&["merge", "r/g"]), false);
    let single = [
        "run", "--scenario", "2v2-toy", "--algorithm", "uniform", "--set",
        "eval.checkpoints=1", "--set", "eval.latency_episodes=1", "--set",
        "eval.forecast_episodes=1",
    ];
    quiet(&run(&single), true);
    let json: Vec<&str> = single.iter().copied().chain(["--json"]).collect();
    quiet(&run(&json), true);
    let print: Vec<&str> = single.iter().copied().chain(["--print-config"]).collect();
    quiet(&run(&print), true);
}

/// A training command whose stderr is a pipe already closed (`2>&1 | head
/// -1` after the first line) gets no panic from its notes and progress: the
/// runs, the merged tables and the log are written and it exits 0.
#[test]
fn a_closed_stderr_pipe_does_not_end_a_run() {
    let (tmp, g) = setup(&grid("1, 2", ""));
    let run = |args: &[&str]| {
        Command::new(BIN)
            .args(args)
            .current_dir(tmp.path())
            .stdout(Stdio::null())
            .stderr(closed_pipe())
            .status()
            .unwrap()
    };
    let status = run(&["sweep", "g.toml", "--out", "r", "--jobs", "1", "--no-report"]);
    assert_eq!(status.code(), Some(0), "{status:?}");
    assert_eq!(Results::load(&g).unwrap().runs.len(), 2);
    assert_eq!(std::fs::read_to_string(g.join("sweeps.csv")).unwrap().lines().count(), 2);
    // A second sweep notes that every run is complete, and merges.
    assert_eq!(run(&["sweep", "g.toml", "--out", "r", "--jobs", "1"]).code(), Some(0));
    let single = [
        "run", "--scenario", "2v2-toy", "--algorithm", "uniform", "--set",
        "eval.checkpoints=1", "--set", "eval.latency_episodes=1", "--set",
        "eval.forecast_episodes=1", "--out", "single",
    ];
    assert_eq!(run(&single).code(), Some(0));
    assert!(tmp.path().join("single").is_dir());
}

/// A scenario file of the given name, 2 jammers against 2 nodes.
fn named_scenario(name: &str) -> String {
    format!(
        "name = '{name}'\nred_start = [[0, 0], [0, 1]]\nred_end = [[0.5, 0], [0.5, 1]]\n\
         blue_start = [[3, 0], [3, 0.8]]\nblue_end = [[2.5, 0], [2.5, 0.8]]\n"
    )
}

/// A run id that fits a directory name trains and completes (its temp dir
/// name is bounded too); a longer one is refused before anything runs,
/// naming the scenario key.
#[test]
fn run_ids_fit_a_directory_name_or_are_refused_up_front() {
    let tmp = tempfile::tempdir().unwrap();
    for (len, fits) in [(226, true), (240, false)] {
        let name = "s".repeat(len);
        std::fs::write(tmp.path().join("long.toml"), named_scenario(&name)).unwrap();
        std::fs::write(
            tmp.path().join("g.toml"),
            format!(
                "name = 'g'\n{BASE}[axes]\nscenario = ['long.toml']\nalgorithm = ['uniform']\n"
            ),
        )
        .unwrap();
        if !fits {
            std::fs::remove_dir_all(tmp.path().join("r")).unwrap();
        }
        let o = sweep(tmp.path(), &[]);
        if fits {
            ok(&o);
            let runs = Results::load(&tmp.path().join("r/g")).unwrap().runs;
            assert_eq!(runs.len(), 1);
            assert!(runs[0].run_id.len() <= 255 && runs[0].run_id.len() > 240);
        } else {
            refused(&o, &["g.toml: key `axes.scenario`", "255 bytes", "shorter name"]);
            assert!(!tmp.path().join("r").exists(), "wrote before refusing");
            let dry = sweep(tmp.path(), &["--dry-run"]);
            refused(&dry, &["key `axes.scenario`"]);
        }
    }
}

/// `--set` on a key that is also an axis is refused (exit 2) naming both;
/// on a key that is not, it applies to every run.
#[test]
fn set_on_an_axis_key_is_refused() {
    let (tmp, _g) = setup(&grid("1", "w_member = [0.1, 0.9]\n"));
    let o = sweep(tmp.path(), &["--dry-run", "--set", "w_member=0.5"]);
    refused(&o, &["--set w_member=0.5", "axes.w_member", "drop the --set"]);
    let o = sweep(tmp.path(), &["--dry-run", "--set", "params.w_member=0.5"]);
    refused(&o, &["axes.w_member"]);
    let o = sweep(tmp.path(), &["--dry-run", "--set", "scenario=3v3"]);
    refused(&o, &["--set scenario=3v3", "axes.scenario"]);
    let o = sweep(tmp.path(), &["--dry-run", "--set", "seed=4"]);
    refused(&o, &["axes.seed"]);
    ok(&sweep(tmp.path(), &["--dry-run", "--set", "switch_cost=0.1"]));
}

/// A run dir copied over another run's name is not counted as that run:
/// merge refuses it with a repair that works (the sweep trains it again),
/// and a `run_ids.txt` line reaching outside the grid is refused.
#[test]
fn merge_trusts_no_run_dir_name() {
    let (tmp, g) = setup(&grid("1, 2", ""));
    ok(&sweep(tmp.path(), &[]));
    let ids = run_ids(tmp.path());
    let (a, b) = (g.join("runs").join(&ids[0]), g.join("runs").join(&ids[1]));
    std::fs::remove_dir_all(&b).unwrap();
    let o = Command::new("cp").arg("-r").arg(&a).arg(&b).output().unwrap();
    ok(&o);
    let o = uavcj(tmp.path(), &["merge", "r/g"]);
    refused(&o, &[&ids[1], "copied or renamed", "Rerun the same `uavcj sweep`"]);
    let o = sweep(tmp.path(), &[]);
    ok(&o);
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("1 runs trained, 1 already complete"),
        "{}",
        text(&o)
    );
    let mut merged: Vec<String> =
        Results::load(&g).unwrap().runs.into_iter().map(|r| r.run_id).collect();
    merged.sort();
    assert_eq!(merged, ids);

    // A list line naming a dir outside runs/.
    let outside = tmp.path().join("r/elsewhere");
    std::fs::create_dir_all(&outside).unwrap();
    std::fs::write(g.join("run_ids.txt"), format!("{}\n../../elsewhere\n", ids[0])).unwrap();
    let o = uavcj(tmp.path(), &["merge", "r/g"]);
    refused(&o, &["run_ids.txt", "../../elsewhere", "not a run id"]);
}

/// A merged table that cannot be written is not blamed on a run: the
/// message says the run dirs are intact and how to merge again.
#[test]
fn an_unwritable_merged_table_is_not_blamed_on_a_run() {
    let (tmp, g) = setup(&grid("1", ""));
    ok(&sweep(tmp.path(), &[]));
    let curves = Table::Curves.path_in(&g);
    std::fs::remove_file(&curves).unwrap();
    std::fs::create_dir(&curves).unwrap();
    let o = uavcj(tmp.path(), &["merge", "r/g"]);
    assert!(!o.status.success(), "{}", text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("every run directory is intact") && err.contains("uavcj merge"), "{err}");
    assert!(!err.contains("delete its run directory"), "{err}");
    std::fs::remove_dir(&curves).unwrap();
    ok(&uavcj(tmp.path(), &["merge", "r/g"]));
}

/// Paths the OS refuses are input errors named up front: a symlink loop as
/// `--out`, a file where `runs/` belongs, a marker that leaves a table out.
#[test]
fn paths_the_os_refuses_are_named_up_front() {
    let (tmp, g) = setup(&grid("1", ""));
    std::os::unix::fs::symlink("loop", tmp.path().join("loop")).unwrap();
    let o = uavcj(
        tmp.path(),
        &["sweep", "g.toml", "--out", "loop", "--jobs", "1", "--no-report"],
    );
    refused(&o, &["--out loop", "choose another path"]);

    std::fs::create_dir_all(&g).unwrap();
    std::fs::write(g.join("runs"), "not a dir").unwrap();
    let o = sweep(tmp.path(), &[]);
    refused(&o, &["runs", "not a directory"]);
    std::fs::remove_file(g.join("runs")).unwrap();

    ok(&sweep(tmp.path(), &[]));
    let run = g.join("runs").join(&run_ids(tmp.path())[0]);
    let marker = run.join(store::COMPLETE);
    let kept: String = std::fs::read_to_string(&marker)
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with("curves.parquet "))
        .map(|l| format!("{l}\n"))
        .collect();
    std::fs::write(&marker, kept).unwrap();
    std::fs::remove_file(Table::Curves.path_in(&run)).unwrap();
    let o = uavcj(tmp.path(), &["merge", "r/g"]);
    refused(&o, &["does not list curves.parquet"]);
}

/// `run` checks every learner's table, as a grid does.
#[test]
fn run_validates_every_learners_table() {
    let tmp = tempfile::tempdir().unwrap();
    for set in ["lsvi.stage_tol=-1", "maql.episodes=0", "lsvi.fit_tol=1"] {
        let o = uavcj(
            tmp.path(),
            &["run", "--scenario", "2v2-toy", "--algorithm", "uniform", "--set", set],
        );
        let key = set.split('=').next().unwrap().split('.').nth(1).unwrap();
        refused(&o, &[key]);
    }
}

/// LSVI without exploring starts records the episodes it takes: each runs
/// from s_0 to the end, T steps, so env steps = episodes · T.
#[test]
fn lsvi_without_exploring_starts_records_the_episodes_it_takes() {
    let config = RunConfig {
        scenario: "2v2-toy".into(),
        algorithm: uavcj::learn::Algorithm::Lsvi,
        ..RunConfig::default()
    }
    .with_overrides(&[
        "exploring_starts=false".into(),
        "eval.checkpoints=1".into(),
        "eval.latency_episodes=1".into(),
        "eval.forecast_episodes=1".into(),
    ])
    .unwrap();
    let resolved = config.resolve("test").unwrap();
    let out = run::run(&resolved, &uavcj::learn::NullObserver).unwrap();
    let t = resolved.game.steps() as u64;
    let s = &out.summary;
    assert_eq!(s.episodes as u64 * t, s.env_steps as u64, "{} episodes of {t} steps", s.episodes);
    assert_eq!(resolved.total_episodes(), s.episodes as usize);
}

/// The exact equilibrium's exploitabilities are never a negative rounding
/// residue (2v2-toy and 3v3 at w_member = 0.9 gave Blue's as −1.4e−14).
#[test]
fn the_equilibriums_exploitability_is_not_negative() {
    for (scenario, w_member) in [("2v2-toy", "0.9"), ("3v3", "0.9"), ("4v4", "0.1")] {
        let resolved = RunConfig {
            scenario: scenario.into(),
            algorithm: uavcj::learn::Algorithm::Mpe,
            ..RunConfig::default()
        }
        .with_overrides(&[
            format!("w_member={w_member}"),
            "eval.checkpoints=1".into(),
            "eval.latency_episodes=1".into(),
            "eval.forecast_episodes=1".into(),
        ])
        .unwrap()
        .resolve("test")
        .unwrap();
        let s = run::run(&resolved, &uavcj::learn::NullObserver).unwrap().summary;
        assert!(s.exploitability >= 0.0, "{scenario}: {}", s.exploitability);
        let blue = s.blue_exploitability;
        assert!(blue.is_none_or(|b| b >= 0.0), "{scenario}: {blue:?}");
    }
}

/// Runs `uavcj args` in `cwd` under an address-space limit of `gib` GiB.
fn limited(cwd: &Path, args: &[&str], gib: u64) -> Output {
    use std::os::unix::process::CommandExt as _;
    let mut c = Command::new(BIN);
    c.args(args).current_dir(cwd);
    unsafe {
        c.pre_exec(move || {
            let limit = libc::rlimit {
                rlim_cur: gib << 30,
                rlim_max: gib << 30,
            };
            if libc::setrlimit(libc::RLIMIT_AS, &limit) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        });
    }
    c.output().unwrap()
}

/// The runs of a grid on one game share its tables: sixteen seeds on
/// line-64v64 (about 100 MB of jamming terms each) expand within 1 GiB of
/// address space, `--dry-run` and `--list-runs` included.
#[test]
fn runs_on_one_game_share_its_tables() {
    let seeds: Vec<String> = (1..=16).map(|s| s.to_string()).collect();
    let body = format!(
        "name = 'g'\n{BASE}[axes]\nscenario = ['line-64v64']\nalgorithm = ['uniform']\n\
         seed = [{}]\n",
        seeds.join(", ")
    );
    let (tmp, _g) = setup(&body);
    for flag in ["--dry-run", "--list-runs"] {
        let o = limited(tmp.path(), &["sweep", "g.toml", "--out", "r", flag], 1);
        ok(&o);
        assert!(String::from_utf8_lossy(&o.stdout).contains("seed16"), "{}", text(&o));
    }
}

/// A scenario too large to hold (5 000 jammers over 50 000 steps: 4 GB of
/// positions alone) is refused, exit 2, before anything proportional to it
/// is allocated: the check passes under a 2 GiB address-space limit.
#[test]
fn a_huge_scenario_is_refused_before_it_is_allocated() {
    let tmp = tempfile::tempdir().unwrap();
    let p = uavcj::game::GameParams::default();
    let length = 50_000.0 * p.speed_mps * p.step_s / 1000.0;
    let red = |x: f64| {
        (0..5000)
            .map(|i| format!("[{x}, {}]", i as f64 * 0.01))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let text = format!(
        "name = 'huge'\nred_start = [{}]\nred_end = [{}]\nblue_start = [[{b}, 0], [{b}, 1]]\n\
         blue_end = [[{e}, 0], [{e}, 1]]\n",
        red(0.0),
        red(length),
        b = length + 10.0,
        e = length + 9.0
    );
    std::fs::write(tmp.path().join("huge.toml"), text).unwrap();
    let o = limited(tmp.path(), &["solve", "--scenario", "huge.toml"], 2);
    refused(&o, &["huge", "5000 jammers against 2 nodes over 50000 steps", "fewer UAVs"]);
}

/// A memory refusal names its cause and a way out that works: LSVI's
/// samples are blamed on `lsvi.episodes`, not on the swarm; a swarm under
/// `outage` is not sent to the factored solve, which refuses `outage`.
#[test]
fn memory_refusals_name_their_cause() {
    let tmp = tempfile::tempdir().unwrap();
    let o = uavcj(
        tmp.path(),
        &["run", "--scenario", "2v2-toy", "--algorithm", "lsvi", "--set", "lsvi.episodes=600000000"],
    );
    refused(&o, &["key `lsvi.episodes`", "fewer episodes fit"]);
    assert!(!String::from_utf8_lossy(&o.stderr).contains("swarm"), "{}", text(&o));
    let o = uavcj(
        tmp.path(),
        &[
            "run", "--scenario", "line-7v7", "--algorithm", "maql", "--set", "physics=outage",
            "--set", "lp_form=joint",
        ],
    );
    refused(&o, &["line-7v7", "a smaller swarm fits"]);
    assert!(!String::from_utf8_lossy(&o.stderr).contains("factored"), "{}", text(&o));
    // A huge mini-batch is blamed on the batch, not on the network's width.
    let o = uavcj(
        tmp.path(),
        &["run", "--scenario", "3v3", "--algorithm", "m2dqn", "--set", "m2dqn.batch_size=100000000"],
    );
    refused(&o, &["key `m2dqn.batch_size`"]);
}

/// One latency sample has no standard deviation: the summary says n/a
/// rather than 0.00 (a one-step scenario, one timed episode).
#[test]
fn one_latency_sample_prints_no_std() {
    let tmp = tempfile::tempdir().unwrap();
    let p = uavcj::game::GameParams::default();
    let ell = p.speed_mps * p.step_s / 1000.0;
    std::fs::write(
        tmp.path().join("one.toml"),
        format!(
            "name = 'one-step'\nred_start = [[0, 0], [0, 1]]\nred_end = [[{ell}, 0], [{ell}, 1]]\n\
             blue_start = [[3, 0], [3, 0.8]]\nblue_end = [[3, 0], [3, 0.8]]\n"
        ),
    )
    .unwrap();
    let o = uavcj(
        tmp.path(),
        &[
            "run", "--scenario", "one.toml", "--algorithm", "uniform", "--set",
            "eval.checkpoints=1", "--set", "eval.latency_episodes=1", "--set",
            "eval.forecast_episodes=1",
        ],
    );
    ok(&o);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("std n/a") && out.contains("(1 samples)"), "{out}");
}

/// The memory estimate of a run (what `--dry-run` prints and `--jobs` is
/// checked with) is within 1.5× of its measured peak RSS at three sizes in
/// the factored form and two in the joint form, and of an LSVI run whose
/// samples are most of its memory.
#[test]
fn the_memory_estimate_is_within_1_5x_of_the_peak() {
    let tmp = tempfile::tempdir().unwrap();
    let factored = ["eval.checkpoints=1", "eval.latency_episodes=1", "eval.forecast_episodes=1"];
    let joint = [
        "eval.checkpoints=1", "eval.latency_episodes=1", "eval.forecast_episodes=1",
        "physics=outage", "lp_form=joint",
    ];
    // LSVI with a hundred samples per critic parameter: its samples are
    // most of its memory.
    let lsvi = [
        "eval.checkpoints=1", "eval.latency_episodes=1", "eval.forecast_episodes=1",
        "lsvi.samples_per_param=100",
    ];
    let cases: [(&str, &str, &[&str]); 6] = [
        ("line-16v16", "uniform", &factored),
        ("line-32v32", "uniform", &factored),
        ("line-64v64", "uniform", &factored),
        ("line-5v5", "uniform", &joint),
        ("line-6v6", "uniform", &joint),
        ("line-8v8", "lsvi", &lsvi),
    ];
    for (scenario, algorithm, sets) in cases {
        let toml_sets: Vec<String> = sets
            .iter()
            .map(|s| s.replace("outage", "'outage'").replace("joint", "'joint'"))
            .collect();
        let body = format!(
            "name = 'g'\n[base]\n{}\n[axes]\nscenario = ['{scenario}']\n\
             algorithm = ['{algorithm}']\n",
            toml_sets.join("\n")
        );
        let grid = uavcj::sweep::Grid::parse(&body, "g.toml", &[]).unwrap();
        let estimate = uavcj::sweep::runner::estimated_bytes(&grid.runs[0]);
        // GNU time forks the run from its own small process and reports
        // the run's peak RSS; a child forked from this test process would
        // report this process's peak if it were larger (Linux keeps the
        // pre-exec high-water mark in ru_maxrss).
        let time = Path::new("/usr/bin/time");
        if !time.exists() {
            eprintln!("skipped: /usr/bin/time (GNU time) is not installed");
            return;
        }
        let mut args = vec!["-f", "peak_kib=%M", BIN, "run", "--scenario", scenario];
        args.extend(["--algorithm", algorithm]);
        for s in sets {
            args.extend(["--set", s]);
        }
        let o = Command::new(time).args(&args).current_dir(tmp.path()).output().unwrap();
        ok(&o);
        let err = String::from_utf8_lossy(&o.stderr);
        let peak_kib: f64 = err
            .lines()
            .find_map(|l| l.strip_prefix("peak_kib="))
            .and_then(|v| v.trim().parse().ok())
            .unwrap_or_else(|| panic!("no peak in {err}"));
        let peak = peak_kib * 1024.0;
        let ratio = estimate / peak;
        assert!(
            (1.0 / 1.5..=1.5).contains(&ratio),
            "{scenario}: estimate {estimate:.3e} B, peak RSS {peak:.3e} B"
        );
    }
}

/// `--jobs` runs held at once must fit the machine: the largest `jobs`
/// runs' estimates together are checked, and the refusal says what fits.
#[test]
fn the_runs_held_at_once_must_fit_the_machine() {
    let grid = uavcj::sweep::Grid::parse(&grid("1, 2, 3", ""), "g.toml", &[]).unwrap();
    let runs: Vec<_> = grid.runs.iter().collect();
    let each = uavcj::sweep::runner::estimated_bytes(runs[0]);
    let check = |jobs| uavcj::sweep::runner::check_concurrent_memory(&runs, jobs, 2.5 * each);
    assert!(check(1).is_ok() && check(2).is_ok());
    let e = check(3).unwrap_err();
    assert!(e.is_input(), "{e}");
    let message = e.to_string();
    assert!(message.starts_with("--jobs 3:") && message.contains("--jobs 2 fits"), "{message}");
    let e = uavcj::sweep::runner::check_concurrent_memory(&runs, 1, 0.5 * each).unwrap_err();
    assert!(e.to_string().contains("its largest run alone"), "{e}");
}
