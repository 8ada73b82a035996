//! The fault suite: a sweep killed (SIGKILL) or interrupted (SIGINT) at
//! several points, two sweeps on one grid dir, a truncated table and a
//! table of another schema. In every case no complete run is lost or
//! counted twice, and the damaged state is reported with its repair.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use uavcj::store::{self, Results, Table};

const BIN: &str = env!("CARGO_BIN_EXE_uavcj");

/// Eight MAQL runs on 2v2-toy, long enough to be interrupted mid-way.
const GRID: &str = r#"
name = "f"
[base]
eval.checkpoints = 2
eval.latency_episodes = 1
eval.forecast_episodes = 2
"maql.episodes" = 6000
[axes]
scenario = ["2v2-toy"]
algorithm = ["maql"]
seed = [1, 2, 3, 4, 5, 6, 7, 8]
"#;
const RUNS: usize = 8;

fn setup() -> (tempfile::TempDir, PathBuf) {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("f.toml"), GRID).unwrap();
    let g = tmp.path().join("r/f");
    (tmp, g)
}

/// The sweep of `grid` into `r/`, one run at a time, with `extra` flags.
fn command_for(cwd: &Path, grid: &str, extra: &[&str]) -> Command {
    let mut c = Command::new(BIN);
    c.args(["sweep", grid, "--out", "r", "--no-report", "--jobs", "1"])
        .args(extra)
        .current_dir(cwd);
    c
}

/// The sweep of `f.toml`.
fn command(cwd: &Path, extra: &[&str]) -> Command {
    command_for(cwd, "f.toml", extra)
}

fn sweep(cwd: &Path, extra: &[&str]) -> Output {
    command(cwd, extra).output().unwrap()
}

fn spawn(cwd: &Path, extra: &[&str]) -> Child {
    command(cwd, extra)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

fn merge(cwd: &Path) -> Output {
    Command::new(BIN)
        .args(["merge", "r/f"])
        .current_dir(cwd)
        .output()
        .unwrap()
}

fn text(o: &Output) -> String {
    format!(
        "status {:?}\nstdout:\n{}\nstderr:\n{}",
        o.status.code(),
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// Visible run dirs.
fn run_dirs(g: &Path) -> Vec<PathBuf> {
    let Ok(entries) = std::fs::read_dir(g.join("runs")) else {
        return Vec::new();
    };
    let mut v: Vec<PathBuf> = entries
        .flatten()
        .filter(|e| !e.file_name().to_string_lossy().starts_with('.'))
        .map(|e| e.path())
        .collect();
    v.sort();
    v
}

fn wait_for(mut done: impl FnMut() -> bool, limit: Duration) {
    let start = Instant::now();
    while !done() && start.elapsed() < limit {
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// Every visible run is complete and reads back; the final sweep then
/// finishes the grid with exactly `RUNS` distinct runs in the merged table.
fn check_nothing_lost(cwd: &Path, g: &Path) {
    let before = run_dirs(g);
    for d in &before {
        assert!(
            store::is_complete(d),
            "incomplete run visible: {}",
            d.display()
        );
        Results::load(d).unwrap();
    }
    let o = sweep(cwd, &[]);
    assert!(o.status.success(), "{}", text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains(&format!(
            "{} runs trained, {} already complete",
            RUNS - before.len(),
            before.len()
        )),
        "{err}"
    );
    let runs = Results::load(g).unwrap().runs;
    let mut ids: Vec<&str> = runs.iter().map(|r| r.run_id.as_str()).collect();
    ids.sort();
    ids.dedup();
    assert_eq!((runs.len(), ids.len()), (RUNS, RUNS));
    let leftovers: Vec<String> = std::fs::read_dir(g.join("runs"))
        .unwrap()
        .chain(std::fs::read_dir(g).unwrap())
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect();
    assert!(leftovers.is_empty(), "left behind: {leftovers:?}");
}

#[test]
fn sigkill_at_several_points_loses_no_complete_run() {
    for wait_runs in [0usize, 1, 3] {
        let (tmp, g) = setup();
        let mut child = spawn(tmp.path(), &[]);
        if wait_runs == 0 {
            // Killed while the first run trains (its temp dir exists).
            wait_for(
                || {
                    std::fs::read_dir(g.join("runs")).is_ok_and(|mut e| {
                        e.any(|e| {
                            e.is_ok_and(|e| e.file_name().to_string_lossy().starts_with(".tmp-"))
                        })
                    })
                },
                Duration::from_secs(60),
            );
        } else {
            wait_for(|| run_dirs(&g).len() >= wait_runs, Duration::from_secs(120));
        }
        child.kill().unwrap();
        child.wait().unwrap();
        check_nothing_lost(tmp.path(), &g);
    }
}

#[test]
fn sigint_says_how_to_resume_and_releases_the_lock() {
    let (tmp, g) = setup();
    let child = spawn(tmp.path(), &[]);
    wait_for(|| !run_dirs(&g).is_empty(), Duration::from_secs(120));
    assert!(g.join(".lock-all").exists(), "the sweep holds its lock");
    // SIGINT, as Ctrl-C sends it.
    let pid = libc::pid_t::try_from(child.id()).unwrap();
    assert_eq!(unsafe { libc::kill(pid, libc::SIGINT) }, 0);
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "{err}");
    assert!(
        err.contains("interrupted — complete runs are kept; rerun the same command to resume"),
        "{err}"
    );
    assert!(!g.join(".lock-all").exists(), "the lock is released");
    check_nothing_lost(tmp.path(), &g);
}

#[test]
fn a_second_sweep_on_the_same_dir_is_refused_and_shards_share_it() {
    let (tmp, g) = setup();
    let mut first = spawn(tmp.path(), &[]);
    wait_for(|| g.join(".lock-all").exists(), Duration::from_secs(60));
    let before: Vec<PathBuf> = run_dirs(&g);
    let second = sweep(tmp.path(), &[]);
    assert_eq!(second.status.code(), Some(2), "{}", text(&second));
    let err = String::from_utf8_lossy(&second.stderr);
    assert!(
        err.contains("another sweep is using this grid dir"),
        "{err}"
    );
    assert!(err.contains(".lock-all"), "{err}");
    // A shard overlaps the whole grid: refused too.
    let shard = sweep(tmp.path(), &["--shard", "1/2"]);
    assert_eq!(shard.status.code(), Some(2), "{}", text(&shard));
    assert!(run_dirs(&g).len() >= before.len());
    let status = first.wait().unwrap();
    assert!(status.success());
    assert_eq!(run_dirs(&g).len(), RUNS);
    assert!(!g.join(".lock-all").exists());

    // Two shards of one N run side by side and together cover the grid.
    let (tmp, g) = setup();
    let a = spawn(tmp.path(), &["--shard", "1/2"]);
    let b = spawn(tmp.path(), &["--shard", "2/2"]);
    let (a, b) = (a.wait_with_output().unwrap(), b.wait_with_output().unwrap());
    assert!(a.status.success(), "{}", String::from_utf8_lossy(&a.stderr));
    assert!(b.status.success(), "{}", String::from_utf8_lossy(&b.stderr));
    assert_eq!(run_dirs(&g).len(), RUNS);
}

#[test]
fn a_truncated_or_foreign_table_is_not_counted_and_says_how_to_repair() {
    let (tmp, g) = setup();
    let o = sweep(tmp.path(), &["--set", "maql.episodes=50"]);
    assert!(o.status.success(), "{}", text(&o));
    let runs = run_dirs(&g);

    // Truncate one table of the first run.
    let victim = Table::Curves.path_in(&runs[0]);
    let bytes = std::fs::read(&victim).unwrap();
    std::fs::write(&victim, &bytes[..bytes.len() / 2]).unwrap();
    assert!(!store::is_complete(&runs[0]));
    let merged_before = std::fs::read(Table::Runs.path_in(&g)).unwrap();
    let m = merge(tmp.path());
    assert_eq!(m.status.code(), Some(2), "{}", text(&m));
    let err = String::from_utf8_lossy(&m.stderr);
    let id = runs[0].file_name().unwrap().to_string_lossy().into_owned();
    assert!(err.contains(&id) && err.contains("curves.parquet"), "{err}");
    assert!(
        err.contains("Rerun the same `uavcj sweep` command"),
        "{err}"
    );
    assert_eq!(
        std::fs::read(Table::Runs.path_in(&g)).unwrap(),
        merged_before
    );

    // The sweep trains exactly that run again.
    let o = sweep(tmp.path(), &["--set", "maql.episodes=50"]);
    assert!(o.status.success(), "{}", text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("is marked complete but"), "{err}");
    assert!(
        err.contains(&format!("1 runs trained, {} already complete", RUNS - 1)),
        "{err}"
    );
    assert!(store::is_complete(&runs[0]));

    // A table changed in place (same size, one byte flipped) is found by
    // its checksum and trained again.
    let victim = Table::Decisions.path_in(&runs[2]);
    let mut bytes = std::fs::read(&victim).unwrap();
    let mid = bytes.len() / 2;
    bytes[mid] ^= 0x55;
    std::fs::write(&victim, &bytes).unwrap();
    assert!(!store::is_complete(&runs[2]));
    let o = sweep(tmp.path(), &["--set", "maql.episodes=50"]);
    assert!(o.status.success(), "{}", text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("has changed since the run completed"), "{err}");
    assert!(
        err.contains(&format!("1 runs trained, {} already complete", RUNS - 1)),
        "{err}"
    );
    assert!(store::is_complete(&runs[2]));

    // A table of another schema (a curves table where the runs table
    // belongs, with a marker that matches its size): merge refuses it.
    let runs_table = Table::Runs.path_in(&runs[1]);
    std::fs::copy(Table::Curves.path_in(&runs[1]), &runs_table).unwrap();
    let marker = runs[1].join(store::COMPLETE);
    let len = std::fs::metadata(&runs_table).unwrap().len();
    let fixed: String = std::fs::read_to_string(&marker)
        .unwrap()
        .lines()
        .map(|l| {
            if l.starts_with("runs.parquet ") {
                format!("runs.parquet {len}\n")
            } else {
                format!("{l}\n")
            }
        })
        .collect();
    std::fs::write(&marker, fixed).unwrap();
    let m = merge(tmp.path());
    assert_eq!(m.status.code(), Some(2), "{}", text(&m));
    let err = String::from_utf8_lossy(&m.stderr);
    assert!(
        err.contains("runs.parquet") && err.contains("do not read back"),
        "{err}"
    );
}

#[test]
fn a_grid_dir_belongs_to_one_grid_file_unless_replaced() {
    let (tmp, g) = setup();
    let quick = ["--set", "maql.episodes=20"];
    let o = sweep(tmp.path(), &quick);
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(
        std::fs::read_to_string(g.join("grid_source.txt"))
            .unwrap()
            .trim(),
        "../../f.toml"
    );
    // The same file, edited: fine (one more run).
    std::fs::write(tmp.path().join("f.toml"), GRID.replace("7, 8]", "7, 8, 9]")).unwrap();
    let o = sweep(tmp.path(), &quick);
    assert!(o.status.success(), "{}", text(&o));
    // Another file with the same grid name: refused, then replaced on request.
    std::fs::write(tmp.path().join("other.toml"), GRID).unwrap();
    let run = |extra: &[&str]| {
        let args: Vec<&str> = quick.iter().chain(extra).copied().collect();
        command_for(tmp.path(), "other.toml", &args)
            .output()
            .unwrap()
    };
    let o = run(&[]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let o = run(&["--replace-grid"]);
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(
        std::fs::read_to_string(g.join("grid_source.txt"))
            .unwrap()
            .trim(),
        "../../other.toml"
    );
    // The merged tables hold the new grid's runs only; the ninth run stays on disk.
    assert_eq!(Results::load(&g).unwrap().runs.len(), RUNS);
    assert_eq!(run_dirs(&g).len(), RUNS + 1);
}

/// Two scenario files with one name in two grids of one results dir: the
/// report refuses to average the two games.
#[test]
fn one_scenario_name_for_two_games_is_refused_by_the_report() {
    let tmp = tempfile::tempdir().unwrap();
    let track = |y: f64| {
        format!(
            "name = 'mine'\nred_start = [[0, 0], [0, {y}]]\nred_end = [[0.5, 0], [0.5, {y}]]\n\
             blue_start = [[3, 0], [3, 0.8]]\nblue_end = [[2.5, 0], [2.5, 0.8]]\n"
        )
    };
    for (grid, y) in [("a", 1.0), ("b", 1.5)] {
        std::fs::write(tmp.path().join(format!("s{grid}.toml")), track(y)).unwrap();
        std::fs::write(
            tmp.path().join(format!("{grid}.toml")),
            format!(
                "name = '{grid}'\n[base]\neval.checkpoints = 1\neval.latency_episodes = 1\n\
                 eval.forecast_episodes = 1\n[axes]\nscenario = ['s{grid}.toml']\n\
                 algorithm = ['uniform']\n"
            ),
        )
        .unwrap();
        let o = command_for(tmp.path(), &format!("{grid}.toml"), &[]).output().unwrap();
        assert!(o.status.success(), "{}", text(&o));
    }
    let o = Command::new(BIN)
        .args(["report", "r"])
        .current_dir(tmp.path())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("`mine` names two different games") && err.contains("another name"),
        "{err}"
    );
    assert!(!tmp.path().join("r/report.md").exists());
}

/// A run that fails (here a panic injected into one run) fails alone: the
/// others complete, the failure is recorded, the lock is released, the
/// merge, figures and report are done; the next sweep retrains only it.
#[test]
fn a_failing_run_fails_alone() {
    let (tmp, g) = setup();
    let list = command(tmp.path(), &["--list-runs", "--set", "maql.episodes=50"])
        .output()
        .unwrap();
    assert!(list.status.success(), "{}", text(&list));
    let ids: Vec<String> = String::from_utf8_lossy(&list.stdout)
        .lines()
        .skip(1)
        .map(|l| l.split('\t').nth(3).unwrap().to_string())
        .collect();
    assert_eq!(ids.len(), RUNS);
    let victim = &ids[3];
    let sweep_with_report = |fault: Option<&str>| {
        let mut c = Command::new(BIN);
        c.args(["sweep", "f.toml", "--out", "r", "--jobs", "2", "--set", "maql.episodes=50"])
            .current_dir(tmp.path());
        match fault {
            Some(f) => c.env("UAVCJ_FAULT", f),
            None => c.env_remove("UAVCJ_FAULT"),
        };
        c.output().unwrap()
    };
    let o = sweep_with_report(Some(&format!("panic:{victim}")));
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains(&format!("failed: {victim}")) && err.contains("panicked"), "{err}");
    assert!(err.contains(&format!("{} runs trained, 0 already complete, 1 failed", RUNS - 1)), "{err}");
    let failed = std::fs::read_to_string(g.join("failed_runs.tsv")).unwrap();
    assert!(failed.starts_with(&format!("{victim}\t")) && failed.lines().count() == 1, "{failed}");
    assert!(!g.join(".lock-all").exists());
    let merged = Results::load(&g).unwrap().runs;
    assert_eq!(merged.len(), RUNS - 1);
    assert!(merged.iter().all(|r| &r.run_id != victim));
    assert!(g.join("report.md").exists() && g.join("figures").is_dir());

    let o = sweep_with_report(None);
    assert!(o.status.success(), "{}", text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains(&format!("1 runs trained, {} already complete, 0 failed", RUNS - 1)), "{err}");
    assert!(!g.join("failed_runs.tsv").exists());
    assert_eq!(Results::load(&g).unwrap().runs.len(), RUNS);
}

/// With `--out`, a sweep writes nothing outside it (a grid's `figures_dir`
/// is skipped) unless `--publish-figures` asks.
#[test]
fn a_sweep_with_out_writes_nothing_outside_it_unless_asked() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::create_dir(tmp.path().join("exp")).unwrap();
    std::fs::write(
        tmp.path().join("exp/p.toml"),
        "name = 'p'\nfigures_dir = '../figs'\n[base]\neval.checkpoints = 1\n\
         eval.latency_episodes = 1\neval.forecast_episodes = 1\n[axes]\n\
         scenario = ['2v2-toy']\nalgorithm = ['uniform']\n",
    )
    .unwrap();
    let sweep = |extra: &[&str]| {
        Command::new(BIN)
            .args(["sweep", "exp/p.toml", "--out", "scratch"])
            .args(extra)
            .current_dir(tmp.path())
            .output()
            .unwrap()
    };
    let o = sweep(&[]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(tmp.path().join("scratch/p/report.md").exists());
    let top: Vec<String> = std::fs::read_dir(tmp.path())
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    assert!(!tmp.path().join("figs").exists(), "wrote outside --out: {top:?}");
    let o = sweep(&["--publish-figures"]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(tmp.path().join("figs").is_dir());

    // Each sweep logged its own duration and runs beside the results.
    let log = std::fs::read_to_string(tmp.path().join("scratch/p/sweeps.csv")).unwrap();
    let rows: Vec<Vec<&str>> = log.lines().map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 3, "{log}");
    assert_eq!(
        &rows[0][..10],
        [
            "started_utc", "ended_utc", "wall_seconds", "runs_in_grid", "runs_in_shard",
            "trained", "skipped", "failed", "jobs", "shard"
        ]
    );
    for (row, trained, skipped) in [(&rows[1], "1", "0"), (&rows[2], "0", "1")] {
        assert!(row[0] <= row[1] && row[0].ends_with('Z'), "{log}");
        assert!(row[2].parse::<f64>().unwrap() >= 0.0);
        assert_eq!((row[5], row[6], row[7], row[9]), (trained, skipped, "0", "1/1"), "{log}");
    }
}
