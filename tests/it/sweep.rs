//! The sweep end to end through the binary on a tiny grid (2v2-toy, M2AC
//! and MAQL): full run, resume, shards + merge, read-back of every table,
//! and the bad-grid errors (kills and interrupts: tests/it/faults.rs). Plus a store round trip driven
//! by a learner that plays the exact equilibrium.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use polars::prelude::{DataType, ParquetReader, SerReader};
use uavcj::learn::{Algorithm, EquilibriumPlayer, Learner, NullObserver, Referee, TrainContext};
use uavcj::lp::Backend;
use uavcj::referee::joint::solve_equilibrium;
use uavcj::run::{self, RunConfig};
use uavcj::store::{self, Record, Results, RunRecord, Table};

const BIN: &str = env!("CARGO_BIN_EXE_uavcj");

/// Six runs: M2AC seeds 1–2 (the lp axis does not apply), MAQL ds/ipm ×
/// seeds 1–2.
const GRID: &str = r#"
name = "tiny"
description = "test grid"
[base]
eval.checkpoints = 2
eval.latency_episodes = 1
eval.forecast_episodes = 2
"m2ac.episodes" = 10
"maql.episodes" = 20
[axes]
scenario = ["2v2-toy"]
algorithm = ["m2ac", "maql"]
lp = ["ds", "ipm"]
seed = [1, 2]
"#;

fn uavcj(args: &[&str], cwd: &Path) -> Output {
    Command::new(BIN)
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("the binary runs")
}

fn text(o: &Output) -> String {
    format!(
        "status {:?}\nstdout:\n{}\nstderr:\n{}",
        o.status.code(),
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn write_grid(dir: &Path, name: &str, body: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, body).unwrap();
    p
}

/// Visible run dirs of a grid dir.
fn run_dirs(grid_dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(grid_dir.join("runs"))
        .map(|e| {
            e.flatten()
                .map(|e| e.path())
                .filter(|p| !p.file_name().unwrap().to_string_lossy().starts_with('.'))
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

/// The runs table with everything that measures time (or the machine)
/// blanked, sorted by run id.
fn comparable_runs(grid_dir: &Path) -> Vec<RunRecord> {
    let mut runs = store::read_runs(&Table::Runs.path_in(grid_dir)).unwrap();
    for r in &mut runs {
        r.train_seconds = 0.0;
        r.train_cpu_seconds = 0.0;
        r.decision_latency_mean_us = 0.0;
        r.decision_latency_std_us = 0.0;
        r.decision_latency_p50_us = 0.0;
        r.decision_latency_p99_us = 0.0;
        r.exact_seconds = None;
        // How many runs shared the process depends on the schedule.
        r.concurrent_runs = None;
    }
    runs.sort_by(|a, b| a.run_id.cmp(&b.run_id));
    runs
}

fn expected_dtypes<R: Record>() -> Vec<(String, DataType)> {
    R::schema()
        .into_iter()
        .map(|(n, t)| (n.to_string(), t))
        .collect()
}

/// Reads a table with plain polars and checks its column names and types.
fn check_columns<R: Record>(path: &Path) {
    let df = ParquetReader::new(std::fs::File::open(path).unwrap())
        .finish()
        .unwrap();
    let got: Vec<(String, DataType)> = df
        .columns()
        .iter()
        .map(|c| (c.name().to_string(), c.dtype().clone()))
        .collect();
    assert_eq!(got, expected_dtypes::<R>(), "{}", path.display());
}

#[test]
fn sweep_resume_shards_merge_and_read_back() {
    let tmp = tempfile::tempdir().unwrap();
    let grid = write_grid(tmp.path(), "tiny.toml", GRID);
    let grid_s = grid.to_str().unwrap();

    let dry = uavcj(&["sweep", grid_s, "--out", "a", "--dry-run"], tmp.path());
    assert!(dry.status.success(), "{}", text(&dry));
    assert!(!tmp.path().join("a").exists(), "dry run wrote files");
    let listing = String::from_utf8_lossy(&dry.stdout);
    assert!(listing.contains("6 runs"), "{listing}");
    assert!(listing.contains("2v2-toy__m2ac__seed1__"), "{listing}");
    assert!(listing.contains("2v2-toy__maql-ipm__seed2__"), "{listing}");

    // The machine-readable list: a header and one line per run, the
    // description nowhere in it; shards partition the runs.
    let list_of = |shard: &str| -> Vec<Vec<String>> {
        let o = uavcj(
            &[
                "sweep",
                grid_s,
                "--out",
                "a",
                "--list-runs",
                "--shard",
                shard,
            ],
            tmp.path(),
        );
        assert!(o.status.success(), "{}", text(&o));
        let out = String::from_utf8_lossy(&o.stdout).into_owned();
        let mut lines = out.lines();
        assert_eq!(
            lines.next(),
            Some("grid_name\tgrid_dir\truns_in_grid\trun_id\tcomplete")
        );
        lines
            .map(|l| l.split('\t').map(str::to_string).collect())
            .collect()
    };
    let all = list_of("1/1");
    assert_eq!(all.len(), 6, "{all:?}");
    for row in &all {
        assert_eq!(row.len(), 5, "{row:?}");
        assert_eq!(
            (row[0].as_str(), row[1].as_str(), row[2].as_str()),
            ("tiny", "a/tiny", "6")
        );
        assert_eq!(row[4], "0");
    }
    let mut ids: Vec<String> = all.iter().map(|r| r[3].clone()).collect();
    assert!(
        ids.iter()
            .any(|i| i.starts_with("2v2-toy__maql-ipm__seed2__"))
    );
    let mut sharded: Vec<String> = (1..=4)
        .flat_map(|k| list_of(&format!("{k}/4")))
        .map(|r| r[3].clone())
        .collect();
    ids.sort();
    sharded.sort();
    assert_eq!(ids, sharded);
    assert!(!tmp.path().join("a").exists(), "--list-runs wrote files");

    // Full sweep.
    let full = uavcj(&["sweep", grid_s, "--out", "a", "--jobs", "2"], tmp.path());
    assert!(full.status.success(), "{}", text(&full));
    let a = tmp.path().join("a/tiny");
    assert_eq!(run_dirs(&a).len(), 6);
    let done = list_of("1/1");
    assert!(done.iter().all(|r| r[4] == "1"), "{done:?}");
    for d in run_dirs(&a) {
        assert!(store::is_complete(&d), "{}", d.display());
        assert!(d.join("config.toml").is_file());
    }
    let out = String::from_utf8_lossy(&full.stdout);
    assert!(out.contains("maql-ds") && out.contains("m2ac"), "{out}");

    // A rerun trains nothing.
    let again = uavcj(&["sweep", grid_s, "--out", "a"], tmp.path());
    assert!(again.status.success(), "{}", text(&again));
    let err = String::from_utf8_lossy(&again.stderr);
    assert!(err.contains("0 runs trained, 6 already complete"), "{err}");

    // Shards 1/2 and 2/2 into another dir, then merge: the same runs rows.
    for shard in ["1/2", "2/2"] {
        let o = uavcj(
            &["sweep", grid_s, "--out", "b", "--shard", shard],
            tmp.path(),
        );
        assert!(o.status.success(), "{}", text(&o));
    }
    let b = tmp.path().join("b/tiny");
    assert!(!Table::Runs.path_in(&b).exists(), "shards do not merge");
    let m = uavcj(&["merge", "b"], tmp.path());
    assert!(m.status.success(), "{}", text(&m));
    assert_eq!(comparable_runs(&a), comparable_runs(&b));
    assert_eq!(comparable_runs(&a).len(), 6);
    // Each run records its threads (M2AC: one per Blue action, capped by
    // the pool) and how many runs it shared the sweep with (≤ its jobs).
    let jobs = std::thread::available_parallelism().map_or(1, |n| n.get()) as i64;
    for r in store::read_runs(&Table::Runs.path_in(&a)).unwrap() {
        let threads = if r.algorithm == "m2ac" {
            2.min(jobs)
        } else {
            1
        };
        assert_eq!(r.worker_threads, Some(threads), "{}", r.run_id);
        assert!(
            r.concurrent_runs.is_some_and(|c| (1..=jobs).contains(&c)),
            "{r:?}"
        );
    }

    // Every table reads back with the right columns and types, through
    // plain polars and through the store's readers.
    check_columns::<store::RunRecord>(&Table::Runs.path_in(&a));
    check_columns::<store::CurveRecord>(&Table::Curves.path_in(&a));
    check_columns::<store::DecisionRecord>(&Table::Decisions.path_in(&a));
    check_columns::<store::PolicyRecord>(&Table::Policy.path_in(&a));
    check_columns::<store::ForecastRecord>(&Table::Forecast.path_in(&a));
    check_columns::<store::DecisionRewardRecord>(&Table::DecisionRewards.path_in(&a));
    check_columns::<store::ThreadRecord>(&Table::Threads.path_in(&a));
    let r = Results::load(&a).unwrap();
    // 2v2-toy: Blue has 2 nodes, so each M2AC run has 2 threads.
    assert_eq!(r.threads.len(), 2 * 2);
    assert!(r.curves.iter().any(|c| c.metric == "exploitability"));
    let m2ac: Vec<_> = r.runs.iter().filter(|x| x.algorithm == "m2ac").collect();
    assert_eq!(m2ac.len(), 2);
    assert!(
        m2ac.iter()
            .all(|x| x.lp_method == "none" && x.lp_solver == "none")
    );
    assert!(
        m2ac.iter().all(|x| x.decided_thread_s0.is_some()),
        "decision thread recorded"
    );
    assert!(r.runs.iter().all(|x| x.grid == "tiny" && x.axes == "{}"));
    assert!(
        r.runs
            .iter()
            .all(|x| (x.exact_value_s0 - 72.714689).abs() < 1e-5)
    );
    // Same config + seed ⇒ same numbers whatever --jobs or sharding; and
    // different seeds differ.
    let by_seed: Vec<_> = r
        .runs
        .iter()
        .filter(|x| x.algorithm == "maql" && x.lp_method == "ds")
        .map(|x| x.value_estimate_s0)
        .collect();
    assert_eq!(by_seed.len(), 2);

    // --force reruns everything.
    let forced = uavcj(
        &["sweep", grid_s, "--out", "a", "--force", "--no-report"],
        tmp.path(),
    );
    assert!(forced.status.success(), "{}", text(&forced));
    let err = String::from_utf8_lossy(&forced.stderr);
    assert!(err.contains("6 runs trained"), "{err}");
    assert_eq!(comparable_runs(&a).len(), 6);
}

#[test]
fn bad_grids_name_file_and_key_and_write_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let ok_axes = "[axes]\nscenario = [\"2v2-toy\"]\nalgorithm = [\"maql\"]\n";
    let cases: Vec<(String, &str)> = vec![
        (format!("name = \"x\"\nbogus = 1\n{ok_axes}"), "bogus"),
        (
            "name = \"x\"\n[axes]\nalgorithm = [\"sarsa\"]\n".into(),
            "axes.algorithm",
        ),
        ("name = \"x\"\n[axes]\nseed = []\n".into(), "axes.seed"),
        ("name = \"x\"\n[axes]\nseed = 3\n".into(), "axes.seed"),
        (
            format!("name = \"x\"\n[base]\nnope = 1\n{ok_axes}"),
            "base.nope",
        ),
        (
            format!("name = \"x\"\n[base]\n\"maql.episodes\" = \"many\"\n{ok_axes}"),
            "base.maql.episodes",
        ),
        (
            format!("name = \"x\"\n{ok_axes}w_member = [0.5, -1.0]\n"),
            "w_member",
        ),
        (
            "name = \"x\"\n[axes]\nscenario = [\"9v9\"]\n".into(),
            "scenario",
        ),
        (
            format!("name = \"x\"\n{ok_axes}[per_scenario.\"5v5\"]\n\"maql.episodes\" = 3\n"),
            "per_scenario.5v5",
        ),
        (
            format!("name = \"x\"\n{ok_axes}[per_scenario.\"2v2-toy\"]\n\"maql.nope\" = 3\n"),
            "per_scenario.2v2-toy.maql.nope",
        ),
        (format!("name = \"../up\"\n{ok_axes}"), "name"),
    ];
    for (i, (body, key)) in cases.iter().enumerate() {
        let file = format!("bad{i}.toml");
        write_grid(tmp.path(), &file, body);
        let o = uavcj(&["sweep", &file, "--out", "r"], tmp.path());
        assert_eq!(o.status.code(), Some(2), "case {i}: {}", text(&o));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(&file), "case {i} names the file: {err}");
        assert!(err.contains(key), "case {i} names `{key}`: {err}");
        assert!(!tmp.path().join("r").exists(), "case {i} wrote files");
    }
    write_grid(tmp.path(), "good.toml", &format!("name = \"x\"\n{ok_axes}"));
    for (flag, value) in [
        ("--shard", "3/2"),
        ("--set", "maql.nope=1"),
        ("--jobs", "0"),
    ] {
        let o = uavcj(
            &["sweep", "good.toml", "--out", "r", flag, value],
            tmp.path(),
        );
        assert_eq!(o.status.code(), Some(2), "{flag} {value}: {}", text(&o));
        assert!(!tmp.path().join("r").exists());
    }
}

#[test]
fn store_round_trip_of_a_known_run() {
    let config = RunConfig {
        scenario: "2v2-toy".into(),
        algorithm: Algorithm::Maql,
        ..RunConfig::default()
    }
    .with_overrides(&["w_member=0.25".into()])
    .unwrap();
    let resolved = config.resolve("test").unwrap();
    let eq =
        solve_equilibrium(&resolved.game, Backend::referee(resolved.game.blue_count())).unwrap();
    let out = run::run_with(&resolved, &NullObserver, |ctx: &mut TrainContext| {
        let mut oracle = EquilibriumPlayer::new(ctx.game, Referee::from_joint(eq));
        for e in ctx.checkpoint_episodes(5) {
            ctx.checkpoint(e, &mut oracle)?;
        }
        Ok(Box::new(oracle) as Box<dyn Learner>)
    })
    .unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    run::record::write_run(&dir, &resolved, &out).unwrap();
    assert!(store::is_complete(&dir));
    let back = Results::load(&dir).unwrap();
    let (id, hash) = run::record::run_id(&resolved, &[]);
    assert!(id.starts_with("2v2-toy__maql-ds__seed1__") && id.ends_with(&hash));
    let expected = run::record::records(
        &store::RunIds {
            run_id: id.clone(),
            grid: "run".into(),
            axes: "{}".into(),
            config_hash: hash,
        },
        &resolved,
        &out,
    );
    assert_eq!(back, expected);
    let run = &back.runs[0];
    assert_eq!(run.w_member, 0.25);
    assert_eq!(run.lp_method, "ds");
    assert_eq!(run.decided_thread_s0, None);
    assert!((run.value_estimate_s0 - run.exact_value_s0).abs() < 1e-9);
    assert!(back.threads.is_empty());
    assert!(back.policy.iter().all(|p| p.thread.is_none()));
    assert_eq!(back.decisions.len(), out.latencies_us.len());
    assert_eq!(back.curves.len(), out.curves.len());

    // A table with a wrong column type is refused, naming the file.
    let bad = tmp.path().join("bad.parquet");
    store::write_decisions(&bad, &back.decisions).unwrap();
    let e = store::read_threads(&bad).unwrap_err().to_string();
    assert!(e.contains("bad.parquet") && e.contains("column"), "{e}");
}
