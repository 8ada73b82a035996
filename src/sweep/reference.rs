//! The reference workload: a fixed piece of the harness's own work — the
//! exact 4v4 equilibrium (joint form, the native solver) solved
//! [`SOLVES`] times on one thread — timed in CPU seconds at the start and
//! the end of every sweep and logged in `sweeps.csv`. The CPU seconds of
//! identical runs differ several-fold between days on a shared machine, so
//! times from two sweeps compare only as multiples of their own sweep's
//! reference seconds (a run's CPU seconds / the reference seconds).

use crate::game::Game;
use crate::lp::Backend;

/// Exact 4v4 solves per timing (about 0.16 s on this project's
/// machine).
pub const SOLVES: usize = 50;

/// The workload's CPU seconds on one thread of a pool of its own (so a
/// parallel step runs on the measured thread), or None where the platform
/// has no thread CPU clock or the workload fails.
pub fn cpu_seconds() -> Option<f64> {
    let game = Game::from_spec("4v4", &[]).ok()?;
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().ok()?;
    pool.install(|| {
        let start = crate::clock::thread_cpu_ns()?;
        for _ in 0..SOLVES {
            crate::referee::joint::solve_equilibrium(&game, Backend::Native).ok()?;
        }
        let end = crate::clock::thread_cpu_ns()?;
        Some(end.saturating_sub(start) as f64 * 1e-9)
    })
}
