//! Stopping a long exact solve from outside: a caller (the Python binding,
//! on Ctrl-C) runs the solve under a flag with [`with_flag`], and every
//! backward induction checks it once per stage with [`check`], so a solve
//! stops within one stage of the flag being set. Without a flag (the
//! command line, runs, sweeps) [`check`] always passes.

use std::cell::RefCell;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use crate::error::{Error, Result};

thread_local! {
    static FLAG: RefCell<Option<Arc<AtomicBool>>> = const { RefCell::new(None) };
}

/// Runs `f` with `flag` as this thread's cancellation flag (the previous
/// one, if any, is restored after).
pub fn with_flag<T>(flag: Arc<AtomicBool>, f: impl FnOnce() -> T) -> T {
    struct Restore(Option<Arc<AtomicBool>>);
    impl Drop for Restore {
        fn drop(&mut self) {
            let previous = self.0.take();
            FLAG.with(|slot| *slot.borrow_mut() = previous);
        }
    }
    let _restore = Restore(FLAG.with(|slot| slot.borrow_mut().replace(flag)));
    f()
}

/// `Err(Error::Cancelled)` once this thread's flag is set.
pub fn check() -> Result<()> {
    let cancelled = FLAG.with(|slot| {
        slot.borrow()
            .as_ref()
            .is_some_and(|f| f.load(Ordering::Relaxed))
    });
    if cancelled {
        Err(Error::Cancelled)
    } else {
        Ok(())
    }
}
