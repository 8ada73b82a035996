//! Every library call of the binding runs through [`run`]:
//!
//! 1. on a rayon pool the binding owns, built again in a `fork()`ed child
//!    (the parent's pool threads do not exist there, so a parallel solve
//!    would wait for them forever); the global pool is never used;
//! 2. on a worker thread, while the calling thread, holding the GIL every
//!    [`POLL`], runs Python's signal handlers: when one raises (Ctrl-C's
//!    KeyboardInterrupt), the solve is cancelled at its next stage
//!    ([`uavcj::referee::cancel`]) and the exception is raised;
//! 3. with Rust panics caught and raised as RuntimeError ([`guarded`]),
//!    which every entry point also wraps around its conversions.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::time::Duration;

use pyo3::exceptions::{PyKeyboardInterrupt, PyRuntimeError, PyValueError};
use pyo3::prelude::*;

use uavcj::referee::cancel;

/// How often a waiting call serves Python's signal handlers.
const POLL: Duration = Duration::from_millis(20);

/// The binding's pool and the process that built it.
static POOL: Mutex<Option<(u32, Arc<rayon::ThreadPool>)>> = Mutex::new(None);

fn pool() -> PyResult<Arc<rayon::ThreadPool>> {
    let pid = std::process::id();
    let mut slot = POOL.lock().unwrap_or_else(|p| p.into_inner());
    if let Some((owner, pool)) = slot.as_ref() {
        if *owner == pid {
            return Ok(pool.clone());
        }
    }
    // A pool inherited through fork(): its threads are gone, and dropping
    // it would wake them; it is leaked instead.
    if let Some((_, stale)) = slot.take() {
        std::mem::forget(stale);
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .thread_name(|i| format!("uavcj-{i}"))
        .build()
        .map_err(|e| {
            PyRuntimeError::new_err(format!("uavcj: cannot start its thread pool: {e}"))
        })?;
    let pool = Arc::new(pool);
    *slot = Some((pid, pool.clone()));
    Ok(pool)
}

/// Set by the worker when it has finished.
#[derive(Default)]
struct Done {
    flag: Mutex<bool>,
    changed: Condvar,
}

impl Done {
    fn set(&self) {
        *self.flag.lock().unwrap_or_else(|p| p.into_inner()) = true;
        self.changed.notify_all();
    }

    /// True once set; waits at most `timeout` (forever when None).
    fn wait(&self, timeout: Option<Duration>) -> bool {
        let guard = self.flag.lock().unwrap_or_else(|p| p.into_inner());
        match timeout {
            Some(d) => {
                *self
                    .changed
                    .wait_timeout_while(guard, d, |done| !*done)
                    .unwrap_or_else(|p| p.into_inner())
                    .0
            }
            None => *self
                .changed
                .wait_while(guard, |done| !*done)
                .unwrap_or_else(|p| p.into_inner()),
        }
    }
}

/// Runs the library call `f` as the module header says.
pub fn run<T: Send>(py: Python<'_>, f: impl FnOnce() -> uavcj::Result<T> + Send) -> PyResult<T> {
    let pool = pool()?;
    let cancelled = Arc::new(AtomicBool::new(false));
    let done = Done::default();
    std::thread::scope(|scope| {
        let worker = {
            let (flag, done, pool) = (cancelled.clone(), &done, &pool);
            scope.spawn(move || {
                let out = catch_unwind(AssertUnwindSafe(|| {
                    pool.install(|| cancel::with_flag(flag, f))
                }));
                done.set();
                out
            })
        };
        while !py.detach(|| done.wait(Some(POLL))) {
            if let Err(raised) = py.check_signals() {
                cancelled.store(true, Ordering::Relaxed);
                // The solve stops at its next stage.
                py.detach(|| done.wait(None));
                return Err(raised);
            }
        }
        match worker.join() {
            Ok(Ok(result)) => result.map_err(to_py),
            Ok(Err(payload)) | Err(payload) => Err(panic_error(payload)),
        }
    })
}

/// Runs `f`, turning a Rust panic into a RuntimeError.
pub fn guarded<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or_else(|payload| Err(panic_error(payload)))
}

fn panic_error(payload: Box<dyn std::any::Any + Send>) -> PyErr {
    let what = payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into());
    PyRuntimeError::new_err(format!("internal error in uavcj: {what}"))
}

/// A library error as the Python exception it is, in Python's words.
pub fn to_py(err: uavcj::Error) -> PyErr {
    match err {
        uavcj::Error::Input { .. } | uavcj::Error::Model { .. } => {
            PyValueError::new_err(python_wording(&err.to_string()))
        }
        uavcj::Error::Cancelled => PyKeyboardInterrupt::new_err("uavcj: the solve was cancelled"),
        other => PyRuntimeError::new_err(python_wording(&other.to_string())),
    }
}

/// The library's messages name command-line flags where the command line
/// meets them (`--scenario 6v6`, `` `--form joint` ``); from Python the
/// same things are arguments.
pub fn python_wording(text: &str) -> String {
    let mut out = text.to_string();
    // "(`--form joint`, `lp_form = "joint"`)" → "(form='joint')"
    for (from, to) in [
        (", `lp_form = \"joint\"`", ""),
        (", `lp_form = \"factored\"`", ""),
        (", `lp_form = \"partition\"`", ""),
        ("`solve --form factored`", "form='factored'"),
        ("`--form joint`", "form='joint'"),
        ("`--form factored`", "form='factored'"),
        ("`--form partition`", "form='partition'"),
        (" (`--lp-solver`)", ""),
    ] {
        out = out.replace(from, to);
    }
    if let Some(rest) = out.strip_prefix("--scenario ") {
        if let Some((name, message)) = rest.split_once(": ") {
            out = format!("scenario {name:?}: {message}");
        }
    }
    out
}
