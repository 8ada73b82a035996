//! SIGINT and SIGTERM during `run` and `sweep`: remove the sweep's lock
//! file, say what survives and how to resume, and exit with 130 (SIGINT) or
//! 143 (SIGTERM). Run directories are atomic, so nothing else needs undoing:
//! a killed run leaves only a hidden temp dir that the next sweep removes.

use std::ffi::CString;
use std::sync::atomic::{AtomicPtr, Ordering};

/// The lock file to remove on a signal (a leaked C string), or null.
static LOCK_PATH: AtomicPtr<libc::c_char> = AtomicPtr::new(std::ptr::null_mut());
/// The message to print on a signal (a leaked C string), or null.
static MESSAGE: AtomicPtr<libc::c_char> = AtomicPtr::new(std::ptr::null_mut());

extern "C" fn on_signal(sig: libc::c_int) {
    // Only async-signal-safe calls: unlink, write, _exit.
    unsafe {
        let lock = LOCK_PATH.load(Ordering::SeqCst);
        if !lock.is_null() {
            libc::unlink(lock);
        }
        let msg = MESSAGE.load(Ordering::SeqCst);
        if !msg.is_null() {
            libc::write(2, msg.cast(), libc::strlen(msg));
        }
        libc::_exit(128 + sig);
    }
}

fn leak(text: &str) -> *mut libc::c_char {
    CString::new(text)
        .unwrap_or_else(|_| CString::new("interrupted\n").expect("no NUL"))
        .into_raw()
}

/// Installs the handler; `message` is printed on SIGINT or SIGTERM.
pub fn install(message: &str) {
    MESSAGE.store(leak(&format!("\n{message}\n")), Ordering::SeqCst);
    let handler = on_signal as extern "C" fn(libc::c_int) as libc::sighandler_t;
    unsafe {
        libc::signal(libc::SIGINT, handler);
        libc::signal(libc::SIGTERM, handler);
    }
}

/// The lock file the handler removes (`None`: none).
pub fn set_lock(path: Option<&std::path::Path>) {
    let new = path.map_or(std::ptr::null_mut(), |p| leak(&p.display().to_string()));
    // The old string is leaked on purpose: the handler may be reading it.
    LOCK_PATH.store(new, Ordering::SeqCst);
}
