//! Progress of a sweep or of one run. On a terminal: indicatif bars (a
//! sweep's runs with ETA plus one bar per active run, in episodes, with the
//! latest exploitability). Otherwise, which is what a Slurm log wants: one
//! plain line per finished run and a heartbeat naming every run in flight
//! with its episodes, ETA and latest exploitability, and the sweep's ETA.

use std::io::IsTerminal;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant};

use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::learn::Observer;
use crate::store::metric;

/// How often the plain reporter of a sweep prints a heartbeat.
const SWEEP_HEARTBEAT: Duration = Duration::from_secs(30);
/// How often the plain reporter of a single run prints a line.
const RUN_HEARTBEAT: Duration = Duration::from_secs(15);

/// What one run in flight has done so far.
struct RunState {
    id: String,
    start: Instant,
    total: AtomicUsize,
    done: AtomicUsize,
    /// The latest whole-learner exploitability from a checkpoint.
    exploitability: Mutex<Option<f64>>,
    /// The run's estimated seconds (its weight in the sweep's ETA).
    weight: f64,
}

impl RunState {
    fn fraction(&self) -> f64 {
        let total = self.total.load(Ordering::Relaxed);
        if total == 0 {
            return 0.0;
        }
        (self.done.load(Ordering::Relaxed) as f64 / total as f64).min(1.0)
    }

    /// `id: 1200/3000 episodes (40 %), ETA ~45 s, exploitability 0.1234`.
    fn line(&self) -> String {
        let (done, total) = (
            self.done.load(Ordering::Relaxed),
            self.total.load(Ordering::Relaxed),
        );
        let f = self.fraction();
        let eta = if f > 0.0 && f < 1.0 {
            let elapsed = self.start.elapsed().as_secs_f64();
            format!(", ETA ~{}", seconds_text(elapsed * (1.0 - f) / f))
        } else if f >= 1.0 {
            ", training done, judging".to_string()
        } else {
            String::new()
        };
        let exploit = match *self.exploitability.lock().unwrap_or_else(|e| e.into_inner()) {
            Some(v) => format!(", exploitability {v:.4}"),
            None => String::new(),
        };
        format!(
            "{}: {done}/{total} episodes ({:.0} %){eta}{exploit}",
            self.id,
            100.0 * f
        )
    }
}

/// Seconds as people read them: `45 s`, `12.5 min`, `3.1 h`.
pub fn seconds_text(s: f64) -> String {
    if s < 120.0 {
        format!("{s:.0} s")
    } else if s < 7200.0 {
        format!("{:.1} min", s / 60.0)
    } else {
        format!("{:.1} h", s / 3600.0)
    }
}

/// Bytes as people read them: `12 MB`, `1.5 GB`.
pub fn bytes_text(b: f64) -> String {
    if b < 1e9 {
        format!("{:.0} MB", (b / 1e6).max(1.0))
    } else {
        format!("{:.1} GB", b / 1e9)
    }
}

/// What the heartbeat reads.
#[derive(Default)]
struct Shared {
    active: Mutex<Vec<Arc<RunState>>>,
    /// Estimated seconds of the runs finished.
    finished_weight: Mutex<f64>,
    done: AtomicUsize,
}

/// Progress of a whole sweep (or of one run, [`Progress::single`]).
pub struct Progress {
    bars: Option<(MultiProgress, Option<ProgressBar>)>,
    total: usize,
    start: Instant,
    shared: Arc<Shared>,
    stop: Arc<(Mutex<bool>, Condvar)>,
    heartbeat: Mutex<Option<std::thread::JoinHandle<()>>>,
}

/// Progress of one run: episodes and checkpoints to its bar or heartbeat.
pub struct RunProgress {
    bar: Option<ProgressBar>,
    state: Arc<RunState>,
}

impl Observer for RunProgress {
    fn record(&self, _: usize, thread: Option<usize>, name: &str, value: f64) {
        if name == metric::EXPLOITABILITY && thread.is_none() {
            *self
                .state
                .exploitability
                .lock()
                .unwrap_or_else(|e| e.into_inner()) = Some(value);
            if let Some(b) = &self.bar {
                b.set_message(format!("{}  exploitability {value:.4}", self.state.id));
            }
        }
    }
    fn advance(&self, episodes: usize) {
        self.state.done.fetch_add(episodes, Ordering::Relaxed);
        if let Some(b) = &self.bar {
            b.inc(episodes as u64);
        }
    }
    fn set_total(&self, episodes: usize) {
        self.state.total.store(episodes, Ordering::Relaxed);
        if let Some(b) = &self.bar {
            b.set_length(episodes as u64);
        }
    }
}

impl Progress {
    /// Progress over runs of the given estimated seconds; bars if stderr is
    /// a terminal.
    pub fn new(weights: &[f64]) -> Progress {
        let total = weights.len();
        let bars = std::io::stderr().is_terminal().then(|| {
            let multi = MultiProgress::with_draw_target(ProgressDrawTarget::stderr());
            let overall = multi.add(ProgressBar::new(total as u64));
            overall.set_style(
                ProgressStyle::with_template(
                    "runs {bar:30.cyan/blue} {pos}/{len} [{elapsed_precise}, ETA {eta}] {msg}",
                )
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
            );
            (multi, Some(overall))
        });
        Progress::with(bars, weights, SWEEP_HEARTBEAT)
    }

    /// Progress of a single run (`uavcj run`): a bar on a terminal, else a
    /// line every [`RUN_HEARTBEAT`].
    pub fn single() -> Progress {
        let bars = std::io::stderr()
            .is_terminal()
            .then(|| (MultiProgress::with_draw_target(ProgressDrawTarget::stderr()), None));
        Progress::with(bars, &[1.0], RUN_HEARTBEAT)
    }

    fn with(
        bars: Option<(MultiProgress, Option<ProgressBar>)>,
        weights: &[f64],
        every: Duration,
    ) -> Progress {
        let total = weights.len();
        let total_weight: f64 = weights.iter().map(|w| w.max(1e-3)).sum();
        let stop = Arc::new((Mutex::new(false), Condvar::new()));
        let shared = Arc::new(Shared::default());
        let start = Instant::now();
        // (The heartbeat runs only without bars; one run has no header.)
        let sweep = total > 1;
        let heartbeat = (bars.is_none() && total > 0).then(|| {
            let (stop, shared) = (Arc::clone(&stop), Arc::clone(&shared));
            std::thread::spawn(move || {
                heartbeat_loop(&stop, every, || {
                    crate::fsio::note(&format!("{}", heartbeat_text(&shared, start, total, total_weight, sweep)));
                });
            })
        });
        Progress {
            bars,
            total,
            start,
            shared,
            stop,
            heartbeat: Mutex::new(heartbeat),
        }
    }

    /// A run starts: its bar (if any) and its entry in the heartbeat.
    /// `weight` is its estimated seconds.
    pub fn start_run(&self, run_id: &str, episodes: usize, weight: f64) -> RunProgress {
        let state = Arc::new(RunState {
            id: run_id.to_string(),
            start: Instant::now(),
            total: AtomicUsize::new(episodes),
            done: AtomicUsize::new(0),
            exploitability: Mutex::new(None),
            weight: weight.max(1e-3),
        });
        self.shared
            .active
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push(Arc::clone(&state));
        let bar = self.bars.as_ref().map(|(multi, overall)| {
            let bar = multi.add(ProgressBar::new(episodes as u64));
            let template = if overall.is_some() {
                "  {bar:20} {pos}/{len} ep  {msg}"
            } else {
                "{bar:30.cyan/blue} {pos}/{len} episodes [{elapsed_precise}, ETA {eta}] {msg}"
            };
            bar.set_style(
                ProgressStyle::with_template(template)
                    .unwrap_or_else(|_| ProgressStyle::default_bar()),
            );
            bar.set_message(run_id.to_string());
            bar
        });
        RunProgress { bar, state }
    }

    /// A run ended; `line` describes it (printed above the bars or as a
    /// plain line; a single run prints nothing here).
    pub fn finish_run(&self, run: RunProgress, line: &str) {
        let done = self.shared.done.fetch_add(1, Ordering::SeqCst) + 1;
        {
            let mut active = self.shared.active.lock().unwrap_or_else(|e| e.into_inner());
            active.retain(|s| !Arc::ptr_eq(s, &run.state));
            *self
                .shared
                .finished_weight
                .lock()
                .unwrap_or_else(|e| e.into_inner()) += run.state.weight;
        }
        match &self.bars {
            Some((multi, overall)) => {
                if let Some(bar) = run.bar {
                    bar.finish_and_clear();
                    multi.remove(&bar);
                }
                if let Some(overall) = overall {
                    overall.inc(1);
                    let _ = multi.println(line);
                }
            }
            None if !line.is_empty() => crate::fsio::note_line(&format!(
                "[{:>7.0} s] {done}/{} {line}",
                self.start.elapsed().as_secs_f64(),
                self.total
            )),
            None => {}
        }
    }

    /// Stops the bars and the heartbeat.
    pub fn finish(&self) {
        if let Some((_, Some(overall))) = &self.bars {
            overall.finish_and_clear();
        }
        let (lock, cv) = &*self.stop;
        *lock.lock().unwrap_or_else(|e| e.into_inner()) = true;
        cv.notify_all();
        if let Some(h) = self
            .heartbeat
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .take()
        {
            let _ = h.join();
        }
    }
}

/// Calls `beat` every `every` until `stop` holds true. The flag is checked
/// before each wait: a stop set before the thread first takes the lock has
/// already been notified, and waiting would sleep a whole `every` after
/// the run ended (a lost wake-up).
fn heartbeat_loop(stop: &(Mutex<bool>, Condvar), every: Duration, mut beat: impl FnMut()) {
    let (lock, cv) = stop;
    let mut stopped = lock.lock().unwrap_or_else(|e| e.into_inner());
    while !*stopped {
        let (g, timeout) = cv
            .wait_timeout(stopped, every)
            .unwrap_or_else(|e| e.into_inner());
        stopped = g;
        if !*stopped && timeout.timed_out() {
            // Not under the lock: `finish` must be able to set the flag.
            drop(stopped);
            beat();
            stopped = lock.lock().unwrap_or_else(|e| e.into_inner());
        }
    }
}

/// The heartbeat: for a sweep, a header with the runs done and the sweep's
/// ETA (from the runs' estimated seconds, the finished ones and the
/// fraction of those in flight), then one line per run in flight.
fn heartbeat_text(
    shared: &Shared,
    start: Instant,
    total: usize,
    total_weight: f64,
    sweep: bool,
) -> String {
    let elapsed = start.elapsed().as_secs_f64();
    let active = shared.active.lock().unwrap_or_else(|e| e.into_inner());
    let finished = *shared.finished_weight.lock().unwrap_or_else(|e| e.into_inner());
    let mut out = String::new();
    if sweep {
        let work: f64 = finished + active.iter().map(|s| s.weight * s.fraction()).sum::<f64>();
        let eta = if work > 0.0 {
            format!(
                "; sweep ETA ~{}",
                seconds_text(elapsed * (total_weight - work).max(0.0) / work)
            )
        } else {
            String::new()
        };
        out.push_str(&format!(
            "[{elapsed:>7.0} s] {}/{total} runs done, {} running{eta}\n",
            shared.done.load(Ordering::SeqCst),
            active.len()
        ));
        for s in active.iter() {
            out.push_str(&format!("            {}\n", s.line()));
        }
    } else {
        for s in active.iter() {
            out.push_str(&format!("[{elapsed:>7.0} s] {}\n", s.line()));
        }
    }
    out
}

impl Drop for Progress {
    fn drop(&mut self) {
        self.finish();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state(id: &str, done: usize, total: usize, weight: f64) -> Arc<RunState> {
        Arc::new(RunState {
            id: id.into(),
            start: Instant::now() - Duration::from_secs(10),
            total: AtomicUsize::new(total),
            done: AtomicUsize::new(done),
            exploitability: Mutex::new(None),
            weight,
        })
    }

    /// A stop that comes before the heartbeat thread first waits ends it at
    /// once: the flag is read before waiting, not only after a wake-up.
    #[test]
    fn a_stop_before_the_first_wait_is_not_lost() {
        let stop = Arc::new((Mutex::new(true), Condvar::new()));
        let (tx, rx) = std::sync::mpsc::channel();
        let thread_stop = Arc::clone(&stop);
        std::thread::spawn(move || {
            let mut beats = 0;
            // An hour between beats: a lost wake-up would sleep through it.
            heartbeat_loop(&thread_stop, Duration::from_secs(3600), || beats += 1);
            let _ = tx.send(beats);
        });
        // A hang guard, not a timing assertion: the loop returns at once.
        let beats = rx.recv_timeout(Duration::from_secs(120));
        assert_eq!(beats, Ok(0), "the heartbeat waited although told to stop");
    }

    #[test]
    fn the_heartbeat_names_each_run_in_flight_with_progress_and_etas() {
        let shared = Shared::default();
        let a = state("3v3__m2ac__seed1__x", 250, 1000, 4.0);
        *a.exploitability.lock().unwrap() = Some(0.125);
        shared.active.lock().unwrap().extend([a, state("4v4__maql__seed2__y", 0, 50, 4.0)]);
        *shared.finished_weight.lock().unwrap() = 2.0;
        shared.done.store(1, Ordering::SeqCst);
        let start = Instant::now() - Duration::from_secs(30);
        let text = heartbeat_text(&shared, start, 4, 14.0, true);
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 3, "{text}");
        // Work done: 2 + 4·0.25 = 3 of 14 estimated seconds in 30 s, so
        // 30·11/3 = 110 s remain; the run at 25 % after 10 s has 30 s left.
        assert!(lines[0].contains("1/4 runs done, 2 running; sweep ETA ~110 s"), "{text}");
        assert!(
            lines[1].contains("3v3__m2ac__seed1__x: 250/1000 episodes (25 %), ETA ~30 s, exploitability 0.1250"),
            "{text}"
        );
        assert!(lines[2].contains("4v4__maql__seed2__y: 0/50 episodes (0 %)"), "{text}");
        // A single run: its own line only.
        let single = heartbeat_text(&shared, start, 1, 1.0, false);
        assert_eq!(single.lines().count(), 2, "{single}");
        assert!(single.starts_with("[     30 s] 3v3__m2ac__seed1__x: 250/1000"), "{single}");
    }
}
