//! Atomic file writes: a temporary sibling, flushed to disk, renamed over
//! the target, so a crash never leaves a half-written file that looks
//! complete. Every writer of results, models and figures goes through here.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use crate::error::{Error, Result};

/// The I/O error of `path`.
pub fn io_error(path: &Path, source: std::io::Error) -> Error {
    Error::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// A temporary sibling of `path`, unique within this process and across
/// processes (pid), so concurrent writers never share one. Its name starts
/// with `.` and contains `.tmp-`, which no result file does, and keeps the
/// extension (an encoder that picks the format from it still works).
pub fn temp_sibling(path: &Path) -> PathBuf {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let stem = path
        .file_stem()
        .map_or_else(|| "file".into(), |n| n.to_string_lossy().into_owned());
    let ext = path
        .extension()
        .map_or_else(String::new, |e| format!(".{}", e.to_string_lossy()));
    path.with_file_name(format!(".{stem}.tmp-{}-{n}{ext}", std::process::id()))
}

/// Writes `path` atomically; `write` fills the temporary file. Creates the
/// parent directory if needed.
pub fn write_atomic_with(
    path: &Path,
    write: impl FnOnce(&mut std::fs::File) -> Result<()>,
) -> Result<()> {
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).map_err(|e| io_error(parent, e))?;
    }
    let tmp = temp_sibling(path);
    let result = (|| {
        let mut file = std::fs::File::create(&tmp).map_err(|e| io_error(&tmp, e))?;
        write(&mut file)?;
        file.sync_all().map_err(|e| io_error(&tmp, e))?;
        std::fs::rename(&tmp, path).map_err(|e| io_error(path, e))
    })();
    if result.is_err() {
        // Best effort: the original error is the one that matters.
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Writes `bytes` to `path` atomically.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    write_atomic_with(path, |f| {
        use std::io::Write as _;
        f.write_all(bytes).map_err(|e| io_error(path, e))
    })
}

/// Checks, before any work, that `dir` can be an output directory: it is a
/// directory or can be created (no file on its path), and the nearest
/// existing directory on its path takes a new file. `what` names the flag or
/// key for the error (an input error, exit code 2). Creates nothing.
pub fn check_output_dir(what: &str, dir: &Path) -> Result<()> {
    let origin = format!("{what} {}", dir.display());
    let mut existing = dir;
    loop {
        match std::fs::metadata(existing) {
            Ok(m) if m.is_dir() => break,
            Ok(_) if existing == dir => {
                return Err(Error::input(origin, "exists and is not a directory"));
            }
            Ok(_) => {
                return Err(Error::input(
                    origin,
                    format!(
                        "cannot be created: {} is a file, not a directory",
                        existing.display()
                    ),
                ));
            }
            // Not there yet (or under a file, found one level up): look up.
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::NotFound | std::io::ErrorKind::NotADirectory
                ) =>
            {
                match existing.parent() {
                    Some(p) if !p.as_os_str().is_empty() => existing = p,
                    _ => {
                        existing = Path::new(".");
                        break;
                    }
                }
            }
            // A symlink loop, a name too long, no permission to look.
            Err(e) => {
                return Err(Error::input(
                    origin,
                    format!("cannot be used: {} ({e}); choose another path", existing.display()),
                ));
            }
        }
    }
    let probe = existing.join(format!(".uavcj-probe-{}", std::process::id()));
    match std::fs::File::create(&probe) {
        Ok(_) => {
            let _ = std::fs::remove_file(&probe);
            Ok(())
        }
        Err(e) => Err(Error::input(
            origin,
            format!("cannot be written: {} does not take new files ({e})", existing.display()),
        )),
    }
}

/// Writes a line to standard error and ignores a failed write: progress and
/// notes on a closed pipe (`uavcj sweep … 2>&1 | head -1`) must not panic
/// or end a run whose results are still to be written.
pub fn note_line(text: &str) {
    note(&format!("{text}\n"));
}

/// [`note_line`] without the newline (a terminal's `\r` progress line).
pub fn note(text: &str) {
    use std::io::Write as _;
    let mut err = std::io::stderr().lock();
    let _ = err.write_all(text.as_bytes()).and_then(|()| err.flush());
}
