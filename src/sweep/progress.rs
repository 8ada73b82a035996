//! Sweep progress: on a terminal an indicatif MultiProgress (overall runs
//! with ETA plus one bar per active run, in episodes); otherwise one plain
//! line per finished run and a heartbeat every ~30 s, which is what a Slurm
//! log wants.

use std::io::IsTerminal;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant};

use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::learn::Observer;

/// How often the plain reporter prints a heartbeat.
const HEARTBEAT: Duration = Duration::from_secs(30);

/// Progress of a whole sweep.
pub struct Progress {
    bars: Option<(MultiProgress, ProgressBar)>,
    total: usize,
    done: AtomicUsize,
    active: AtomicUsize,
    start: Instant,
    stop: Arc<(Mutex<bool>, Condvar)>,
    heartbeat: Mutex<Option<std::thread::JoinHandle<()>>>,
    state: Arc<Mutex<(usize, usize)>>,
}

/// Progress of one run: forwards episodes to its bar.
pub struct RunProgress {
    bar: Option<ProgressBar>,
}

impl Observer for RunProgress {
    fn record(&self, _: usize, _: Option<usize>, _: &str, _: f64) {}
    fn advance(&self, episodes: usize) {
        if let Some(b) = &self.bar {
            b.inc(episodes as u64);
        }
    }
    fn set_total(&self, episodes: usize) {
        if let Some(b) = &self.bar {
            b.set_length(episodes as u64);
        }
    }
}

impl Progress {
    /// Progress over `total` runs; bars if stderr is a terminal.
    pub fn new(total: usize) -> Progress {
        let stop = Arc::new((Mutex::new(false), Condvar::new()));
        let state = Arc::new(Mutex::new((0usize, 0usize)));
        let start = Instant::now();
        let bars = std::io::stderr().is_terminal().then(|| {
            let multi = MultiProgress::with_draw_target(ProgressDrawTarget::stderr());
            let overall = multi.add(ProgressBar::new(total as u64));
            overall.set_style(
                ProgressStyle::with_template(
                    "runs {bar:30.cyan/blue} {pos}/{len} [{elapsed_precise}, ETA {eta}] {msg}",
                )
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
            );
            (multi, overall)
        });
        let heartbeat = if bars.is_none() && total > 0 {
            let (stop, state) = (Arc::clone(&stop), Arc::clone(&state));
            Some(std::thread::spawn(move || {
                let (lock, cv) = &*stop;
                let mut stopped = lock.lock().unwrap_or_else(|e| e.into_inner());
                loop {
                    let (g, timeout) = cv
                        .wait_timeout(stopped, HEARTBEAT)
                        .unwrap_or_else(|e| e.into_inner());
                    stopped = g;
                    if *stopped {
                        break;
                    }
                    if timeout.timed_out() {
                        let (done, active) = *state.lock().unwrap_or_else(|e| e.into_inner());
                        eprintln!(
                            "[{:>7.0} s] {done}/{total} runs done, {active} running",
                            start.elapsed().as_secs_f64()
                        );
                    }
                }
            }))
        } else {
            None
        };
        Progress {
            bars,
            total,
            done: AtomicUsize::new(0),
            active: AtomicUsize::new(0),
            start,
            stop,
            heartbeat: Mutex::new(heartbeat),
            state,
        }
    }

    fn publish(&self) {
        let mut s = self.state.lock().unwrap_or_else(|e| e.into_inner());
        *s = (
            self.done.load(Ordering::SeqCst),
            self.active.load(Ordering::SeqCst),
        );
    }

    /// A run starts: its bar (if any).
    pub fn start_run(&self, run_id: &str, episodes: usize) -> RunProgress {
        self.active.fetch_add(1, Ordering::SeqCst);
        self.publish();
        let bar = self.bars.as_ref().map(|(multi, _)| {
            let bar = multi.add(ProgressBar::new(episodes as u64));
            bar.set_style(
                ProgressStyle::with_template("  {bar:20} {pos}/{len} ep  {msg}")
                    .unwrap_or_else(|_| ProgressStyle::default_bar()),
            );
            bar.set_message(run_id.to_string());
            bar
        });
        RunProgress { bar }
    }

    /// A run ended; `line` describes it (printed above the bars or as a
    /// plain line).
    pub fn finish_run(&self, run: RunProgress, line: &str) {
        self.active.fetch_sub(1, Ordering::SeqCst);
        let done = self.done.fetch_add(1, Ordering::SeqCst) + 1;
        self.publish();
        match &self.bars {
            Some((multi, overall)) => {
                if let Some(bar) = run.bar {
                    bar.finish_and_clear();
                    multi.remove(&bar);
                }
                overall.inc(1);
                let _ = multi.println(line);
            }
            None => eprintln!(
                "[{:>7.0} s] {done}/{} {line}",
                self.start.elapsed().as_secs_f64(),
                self.total
            ),
        }
    }

    /// Stops the bars and the heartbeat.
    pub fn finish(&self) {
        if let Some((_, overall)) = &self.bars {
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

impl Drop for Progress {
    fn drop(&mut self) {
        self.finish();
    }
}
