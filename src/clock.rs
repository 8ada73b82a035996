//! CPU time of the calling thread, for the training CPU seconds of a run
//! (SPEC §4): a run's work may share a thread pool with other runs, so it
//! is measured per task on the thread that does it and summed.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

#[cfg(target_os = "linux")]
mod sys {
    /// `struct timespec` of the C library on 64-bit Linux.
    #[repr(C)]
    pub struct Timespec {
        pub tv_sec: i64,
        pub tv_nsec: i64,
    }
    /// `CLOCK_THREAD_CPUTIME_ID` of Linux.
    pub const CLOCK_THREAD_CPUTIME_ID: i32 = 3;
    unsafe extern "C" {
        pub fn clock_gettime(clock: i32, tp: *mut Timespec) -> i32;
    }
}

/// CPU nanoseconds the calling thread has used, if the platform says.
pub fn thread_cpu_ns() -> Option<u64> {
    #[cfg(all(target_os = "linux", target_pointer_width = "64"))]
    {
        let mut ts = sys::Timespec {
            tv_sec: 0,
            tv_nsec: 0,
        };
        // SAFETY: clock_gettime writes one timespec into the valid pointer.
        let rc = unsafe { sys::clock_gettime(sys::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
        (rc == 0).then(|| ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64)
    }
    #[cfg(not(all(target_os = "linux", target_pointer_width = "64")))]
    {
        None
    }
}

/// A sum of CPU time over the threads that did a run's work; cheap to
/// clone into parallel tasks.
#[derive(Debug, Clone, Default)]
pub struct CpuMeter {
    ns: Arc<AtomicU64>,
    /// False once a measurement was unavailable: the total is then unknown.
    known: Arc<std::sync::atomic::AtomicBool>,
}

impl CpuMeter {
    pub fn new() -> Self {
        let m = CpuMeter::default();
        m.known.store(true, Ordering::Relaxed);
        m
    }

    /// Runs `f` and adds the calling thread's CPU time during it.
    pub fn measure<R>(&self, f: impl FnOnce() -> R) -> R {
        let start = thread_cpu_ns();
        let out = f();
        match (start, thread_cpu_ns()) {
            (Some(a), Some(b)) => {
                self.ns.fetch_add(b.saturating_sub(a), Ordering::Relaxed);
            }
            _ => self.known.store(false, Ordering::Relaxed),
        }
        out
    }

    /// The CPU seconds measured so far; NaN if the platform has no thread
    /// CPU clock.
    pub fn seconds(&self) -> f64 {
        if self.known.load(Ordering::Relaxed) {
            self.ns.load(Ordering::Relaxed) as f64 * 1e-9
        } else {
            f64::NAN
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn busy_work_costs_cpu_and_sleep_does_not() {
        let meter = CpuMeter::new();
        let x = meter.measure(|| (0..20_000_000u64).fold(0u64, |a, b| a.wrapping_add(b * b)));
        std::hint::black_box(x);
        let busy = meter.seconds();
        assert!(busy > 0.0, "{busy}");
        meter.measure(|| std::thread::sleep(std::time::Duration::from_millis(50)));
        assert!(meter.seconds() - busy < 0.02, "sleeping used CPU");
    }
}
