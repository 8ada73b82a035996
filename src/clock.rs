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

    fn ns(meter: &CpuMeter) -> u64 {
        meter.ns.load(Ordering::Relaxed)
    }

    /// `f` measured three ways on this thread's CPU clock: (inside the
    /// meter's window, the meter's own delta, around the meter's window).
    fn bracketed(meter: &CpuMeter, f: impl FnOnce()) -> (u64, u64, u64) {
        let before = ns(meter);
        let outer_start = thread_cpu_ns().expect("thread CPU clock");
        let inner = meter.measure(|| {
            let a = thread_cpu_ns().expect("thread CPU clock");
            f();
            thread_cpu_ns().expect("thread CPU clock") - a
        });
        let outer = thread_cpu_ns().expect("thread CPU clock") - outer_start;
        (inner, ns(meter) - before, outer)
    }

    /// The meter adds exactly the thread CPU time of its window: busy work
    /// counts, and a sleep counts no more than the thread's CPU clock says
    /// (a wall-clock meter would add the whole sleep and fail).
    #[test]
    fn the_meter_adds_the_threads_cpu_time_of_its_window() {
        let meter = CpuMeter::new();
        let busy = || {
            let x = (0..20_000_000u64).fold(0u64, |a, b| a.wrapping_add(b * b));
            std::hint::black_box(x);
        };
        let (inner, got, outer) = bracketed(&meter, busy);
        assert!(
            inner > 0 && inner <= got && got <= outer,
            "{inner} {got} {outer}"
        );
        let (inner, got, outer) = bracketed(&meter, || {
            std::thread::sleep(std::time::Duration::from_millis(50))
        });
        assert!(inner <= got && got <= outer, "{inner} {got} {outer}");
    }

    /// Clones sum the CPU time of every thread they measure on.
    #[test]
    fn clones_sum_over_threads() {
        let meter = CpuMeter::new();
        let work = |m: CpuMeter| {
            bracketed(&m, || {
                let x = (0..5_000_000u64).fold(0u64, |a, b| a ^ b.rotate_left(7));
                std::hint::black_box(x);
            })
        };
        let other = meter.clone();
        let (i1, _, o1) = std::thread::spawn(move || work(other)).join().unwrap();
        let (i2, _, o2) = work(meter.clone());
        let total = ns(&meter);
        assert!(
            i1 + i2 <= total && total <= o1 + o2,
            "{i1}+{i2} ≤ {total} ≤ {o1}+{o2}"
        );
        assert!((meter.seconds() - total as f64 * 1e-9).abs() < 1e-12);
    }
}
