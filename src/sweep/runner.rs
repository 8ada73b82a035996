//! Running a grid's runs: resume, atomic run directories, parallel jobs.
//!
//! A run is trained into `runs/.tmp-<host>-<pid>-<hash of run id>/`, its tables and
//! the `COMPLETE` marker are written there, and the directory is renamed to
//! `runs/<run id>/` in one step. A killed sweep therefore leaves at most
//! hidden temp dirs, which are never counted and are removed by the next
//! sweep on the same host once their process is gone. Complete runs are
//! skipped unless `force`.

use std::path::{Path, PathBuf};

use super::grid::GridRun;
use super::progress::Progress;
use crate::run;
use crate::{Error, Result, store};

/// Fault injection for the fault suite: `panic:<run id>` makes that run
/// panic as it starts training.
pub const FAULT_ENV: &str = "UAVCJ_FAULT";

/// The failed runs of the last sweep of a grid dir: `run id<TAB>error` per
/// line; removed by a sweep in which no run fails.
pub const FAILED_LIST: &str = "failed_runs.tsv";

/// The directory of the runs inside a grid dir.
pub fn runs_dir(grid_dir: &Path) -> PathBuf {
    grid_dir.join("runs")
}

/// The grid's list of run ids (one per line), written when a sweep starts;
/// merge combines exactly these runs (older runs of a changed grid stay on
/// disk but are left out).
pub const RUN_LIST: &str = "run_ids.txt";

/// What a sweep did.
#[derive(Debug, Clone, Default)]
pub struct SweepReport {
    /// Runs trained now.
    pub ran: Vec<String>,
    /// Runs found complete and skipped.
    pub skipped: Vec<String>,
    /// Runs that failed, with the error.
    pub failed: Vec<(String, String)>,
}

fn io(path: &Path, source: std::io::Error) -> Error {
    Error::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// This machine's name (temp dirs of other hosts sharing the file system
/// are never touched).
pub(crate) fn host() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .ok()
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .or_else(|| std::env::var("HOSTNAME").ok())
        .unwrap_or_else(|| "host".into())
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '-' })
        .collect()
}

/// Removes leftover temp dirs of dead sweeps on this host.
fn clean_leftovers(runs: &Path) -> Result<()> {
    let prefix = format!(".tmp-{}-", host());
    let old_prefix = format!(".old-{}-", host());
    let entries = match std::fs::read_dir(runs) {
        Ok(e) => e,
        Err(_) => return Ok(()),
    };
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        let rest = name
            .strip_prefix(&prefix)
            .or_else(|| name.strip_prefix(&old_prefix));
        let Some(rest) = rest else { continue };
        let pid = rest.split('-').next().unwrap_or("");
        let alive = pid.parse::<u32>().is_ok_and(|pid| {
            pid == std::process::id() || Path::new(&format!("/proc/{pid}")).exists()
        });
        if !alive {
            let _ = std::fs::remove_dir_all(entry.path());
        }
    }
    Ok(())
}

/// Writes the grid's run list (atomic; every shard writes the same text).
pub fn write_run_list(grid_dir: &Path, runs: &[GridRun]) -> Result<()> {
    let text: String = runs.iter().map(|r| format!("{}\n", r.ids.run_id)).collect();
    store::write_text_atomic(&grid_dir.join(RUN_LIST), &text)
}

/// Runs `runs` (skipping complete ones unless `force`) on a pool of `jobs`
/// threads, writing each into `grid_dir/runs/<run id>/`.
pub fn run_all(
    grid_dir: &Path,
    runs: &[&GridRun],
    jobs: usize,
    force: bool,
) -> Result<SweepReport> {
    let runs_root = runs_dir(grid_dir);
    std::fs::create_dir_all(&runs_root).map_err(|e| io(&runs_root, e))?;
    clean_leftovers(&runs_root)?;
    let mut report = SweepReport::default();
    let mut pending = Vec::new();
    for r in runs {
        match store::grid_run_state(&runs_root.join(&r.ids.run_id)) {
            store::RunState::Complete if !force => report.skipped.push(r.ids.run_id.clone()),
            store::RunState::Broken(why) => {
                crate::fsio::note_line(&format!(
                    "warning: run {} is marked complete but {why}; it is not counted and is \
                     trained again",
                    r.ids.run_id
                ));
                pending.push(*r);
            }
            _ => pending.push(*r),
        }
    }
    if pending.is_empty() {
        return Ok(report);
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.max(1))
        .build()
        .map_err(|e| Error::Internal {
            what: "thread pool".into(),
            message: e.to_string(),
        })?;
    // Longest first, pulled from one queue by `jobs` workers: a long run
    // started last would leave the other workers idle at the end. Which
    // worker trains a run does not change its numbers.
    pending.sort_by(|a, b| estimated_seconds(b).total_cmp(&estimated_seconds(a)));
    let weights: Vec<f64> = pending.iter().map(|r| estimated_seconds(r)).collect();
    let progress = Progress::new(&weights);
    let next = std::sync::atomic::AtomicUsize::new(0);
    let in_flight = InFlight::default();
    let slots: Vec<std::sync::Mutex<Option<Result<()>>>> = pending
        .iter()
        .map(|_| std::sync::Mutex::new(None))
        .collect();
    pool.install(|| {
        rayon::scope(|scope| {
            for _ in 0..jobs.max(1) {
                scope.spawn(|_| {
                    loop {
                        let k = next.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
                        let Some(r) = pending.get(k) else { break };
                        let result = run_one(&runs_root, r, &progress, &in_flight);
                        *slots[k].lock().unwrap_or_else(|e| e.into_inner()) = Some(result);
                    }
                });
            }
        });
    });
    let results: Vec<(String, Result<()>)> = pending
        .iter()
        .zip(slots)
        .map(|(r, slot)| {
            let result = slot
                .into_inner()
                .unwrap_or_else(|e| e.into_inner())
                .unwrap_or_else(|| {
                    Err(Error::Internal {
                        what: r.ids.run_id.clone(),
                        message: "the run was never started".into(),
                    })
                });
            (r.ids.run_id.clone(), result)
        })
        .collect();
    progress.finish();
    for (id, result) in results {
        match result {
            Ok(()) => report.ran.push(id),
            Err(e) => report.failed.push((id, e.to_string())),
        }
    }
    Ok(report)
}

/// The runs in flight in this process, each with the most that were in
/// flight at once during its life (what `runs.concurrent_runs` records).
#[derive(Default)]
struct InFlight {
    next_key: std::sync::atomic::AtomicUsize,
    /// (key, peak) of every run in flight.
    active: std::sync::Mutex<Vec<(usize, usize)>>,
}

impl InFlight {
    fn start(&self) -> usize {
        let key = self
            .next_key
            .fetch_add(1, std::sync::atomic::Ordering::SeqCst);
        let mut active = self.active.lock().unwrap_or_else(|e| e.into_inner());
        active.push((key, 0));
        let now = active.len();
        for (_, peak) in active.iter_mut() {
            *peak = (*peak).max(now);
        }
        key
    }

    /// Ends run `key`; its peak.
    fn finish(&self, key: usize) -> usize {
        let mut active = self.active.lock().unwrap_or_else(|e| e.into_inner());
        let i = active
            .iter()
            .position(|&(k, _)| k == key)
            .expect("a started run is in flight");
        active.swap_remove(i).1
    }
}

/// Trains one run and moves its complete directory into place.
fn run_one(
    runs_root: &Path,
    run: &GridRun,
    progress: &Progress,
    in_flight: &InFlight,
) -> Result<()> {
    let id = &run.ids.run_id;
    // The run id's hash, not the id: a run id may take a whole directory
    // name's 255 bytes, and the temp name must fit too.
    let tag = format!(
        "{}-{}-{:016x}",
        host(),
        std::process::id(),
        crate::rng::fnv1a64(id.as_bytes())
    );
    let tmp = runs_root.join(format!(".tmp-{tag}"));
    let _ = std::fs::remove_dir_all(&tmp);
    let observer = progress.start_run(id, run.total_episodes(), estimated_seconds(run));
    let result = (|| {
        let key = in_flight.start();
        // A panic in one run fails that run alone (the others go on, the
        // lock is released, the merge runs).
        let output = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            if std::env::var(FAULT_ENV).is_ok_and(|v| v == format!("panic:{id}")) {
                panic!("injected fault ({FAULT_ENV})");
            }
            run::run(&run.resolved, &observer)
        }))
        .unwrap_or_else(|panic| {
            let what = panic
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "a panic".into());
            Err(Error::Internal {
                what: id.clone(),
                message: format!("the run panicked: {what}"),
            })
        });
        let concurrent_runs = in_flight.finish(key);
        let mut output = output?;
        output.summary.concurrent_runs = concurrent_runs;
        let tables = run::record::records(&run.ids, &run.resolved, &output);
        store::write_run_files(&tmp, &run.config_toml, &tables)?;
        let dest = runs_root.join(id);
        if dest.exists() {
            // --force: move the old run aside, then replace it.
            let old = runs_root.join(format!(".old-{tag}"));
            std::fs::rename(&dest, &old).map_err(|e| io(&dest, e))?;
            std::fs::rename(&tmp, &dest).map_err(|e| io(&dest, e))?;
            let _ = std::fs::remove_dir_all(&old);
        } else {
            std::fs::rename(&tmp, &dest).map_err(|e| io(&dest, e))?;
        }
        Ok(output.summary)
    })();
    match result {
        Ok(s) => {
            progress.finish_run(
                observer,
                &format!(
                    "{id}: {:.2} s training, value {:.4} (V* {:.4}), exploitability {:.4}",
                    s.train_seconds, s.value_estimate_s0, s.exact_value_s0, s.exploitability
                ),
            );
            Ok(())
        }
        Err(e) => {
            let _ = std::fs::remove_dir_all(&tmp);
            progress.finish_run(observer, &format!("{id}: FAILED: {e}"));
            Err(e)
        }
    }
}

/// A run's estimated peak memory, bytes: [`run::config::memory_parts`]
/// (what the per-run refusal counts) and, in the joint form, the joint
/// referee's working tables beside its equilibrium table, about four more
/// of T·N·N^M (peak RSS of `uniform` under `outage` on line-5v5 and
/// line-6v6: 5.1 tables). What `--dry-run` prints and `--jobs` is checked
/// with.
pub fn estimated_bytes(run: &GridRun) -> f64 {
    let (game, config) = (&run.resolved.game, &run.resolved.config);
    let parts: f64 = run::config::memory_parts(game, config).iter().map(|p| p.1).sum();
    let working = match run.resolved.referee_form() {
        crate::learn::LpForm::Joint => {
            4.0 * crate::referee::joint::estimate(game, crate::lp::Backend::Native).0
        }
        crate::learn::LpForm::Factored | crate::learn::LpForm::Partition => 0.0,
    };
    parts + working
}

/// This machine's memory, bytes (`MemTotal` of /proc/meminfo), if known.
pub fn machine_bytes() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024.0)
}

/// Refuses `jobs` runs at once when the `jobs` largest of `runs`, held
/// together, would need more than `available` bytes (the machine's
/// memory): an input error naming `--jobs` and the value that fits.
pub fn check_concurrent_memory(runs: &[&GridRun], jobs: usize, available: f64) -> Result<()> {
    let mut bytes: Vec<f64> = runs.iter().map(|r| estimated_bytes(r)).collect();
    bytes.sort_by(|a, b| b.total_cmp(a));
    let at_once: f64 = bytes.iter().take(jobs).sum();
    if at_once <= available {
        return Ok(());
    }
    let gib = |b: f64| b / (1u64 << 30) as f64;
    let mut fits = 0;
    let mut sum = 0.0;
    for b in &bytes {
        if sum + b > available {
            break;
        }
        sum += b;
        fits += 1;
    }
    let what = if fits == 0 {
        format!(
            "its largest run alone needs about {:.1} GiB; run it on a machine with more memory",
            gib(bytes.first().copied().unwrap_or(0.0))
        )
    } else {
        format!("--jobs {fits} fits")
    };
    Err(Error::input(
        format!("--jobs {jobs}"),
        format!(
            "the {} largest runs, trained at once, need about {:.1} GiB (estimated), more than \
             this machine's {:.1} GiB; {what}",
            jobs.min(bytes.len()),
            gib(at_once),
            gib(available)
        ),
    ))
}

/// Rough training cost of one environment step in microseconds, as the
/// run's learner estimates it from the benchmark medians: enough to plan a
/// budget and to start the longest runs first.
fn step_cost_us(run: &GridRun) -> f64 {
    let r = &run.resolved;
    r.config
        .learner()
        .step_cost_us(&r.game, r.learner_backend())
}

/// Expected training environment steps of a run: with exploring starts an
/// episode starts at a uniform t0 and so lasts (T + 1) / 2 steps on average.
pub fn estimated_env_steps(run: &GridRun) -> f64 {
    let t = run.resolved.game.steps() as f64;
    let per_episode = if run.resolved.config.exploring_starts {
        (t + 1.0) / 2.0
    } else {
        t
    };
    let learner = run.resolved.config.learner();
    let refit = learner.extra_rollouts() * learner.threads(&run.resolved.game);
    (run.total_episodes() + refit) as f64 * per_episode
}

/// A rough training-time estimate of a run, seconds.
pub fn estimated_seconds(run: &GridRun) -> f64 {
    estimated_env_steps(run) * step_cost_us(run) * 1e-6
}

/// A rough estimate of a run's exact-referee work, seconds: the solve, and
/// a best response and an evaluation (each about half a solve) at every
/// checkpoint and at the end.
pub fn estimated_exact_seconds(run: &GridRun) -> f64 {
    let game = &run.resolved.game;
    let joint =
        crate::referee::joint::estimate(game, crate::lp::Backend::referee(game.blue_count())).1;
    let factored = crate::referee::factored::estimate_seconds(game);
    let solve = match run.resolved.referee_form() {
        crate::learn::LpForm::Joint => joint,
        crate::learn::LpForm::Factored => factored,
        crate::learn::LpForm::Partition => crate::referee::partition::estimate_seconds(game),
    };
    // Judging a joint policy costs about a joint solve's passes, a product
    // policy a factored one's.
    let judge = match run.resolved.config.learner().joint_form() {
        Some(_) => joint,
        None => factored,
    };
    solve + 0.5 * judge * (run.resolved.config.eval.checkpoints + 1) as f64
}
