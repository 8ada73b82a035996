//! One sweep per grid dir (or per shard of it) at a time.
//!
//! A sweep holds `<grid dir>/.lock-all` (unsharded) or `.lock-K-of-N`
//! (shard K/N; the shards of one N share the dir without overlapping). A
//! lock conflicts with a live lock of the whole grid, of the same shard, or
//! of a different N (whose runs overlap). A lock whose process is gone (same
//! host, pid not running) is stale and taken over; a live one makes the
//! second sweep stop with an input error saying who holds it.

use std::path::{Path, PathBuf};

use crate::{Error, Result};

const PREFIX: &str = ".lock-";

/// A held lock; released (its file removed) on drop.
#[derive(Debug)]
pub struct SweepLock {
    path: PathBuf,
}

impl Drop for SweepLock {
    fn drop(&mut self) {
        super::signals::set_lock(None);
        let _ = std::fs::remove_file(&self.path);
    }
}

/// The lock file's name for shard `k` of `n` (`n == 1`: the whole grid).
fn lock_name(k: usize, n: usize) -> String {
    if n == 1 {
        format!("{PREFIX}all")
    } else {
        format!("{PREFIX}{k}-of-{n}")
    }
}

/// Parses a lock file name back into (k, n).
fn parse_name(name: &str) -> Option<(usize, usize)> {
    let rest = name.strip_prefix(PREFIX)?;
    if rest == "all" {
        return Some((1, 1));
    }
    let (k, n) = rest.split_once("-of-")?;
    Some((k.parse().ok()?, n.parse().ok()?))
}

/// Two sweeps would train some run twice.
fn overlaps((k1, n1): (usize, usize), (k2, n2): (usize, usize)) -> bool {
    n1 == 1 || n2 == 1 || n1 != n2 || k1 == k2
}

/// Who holds a lock: `host pid`, as written into the file.
fn holder() -> String {
    format!("{} {}", super::runner::host(), std::process::id())
}

/// The holder text of a live lock at `path`, or `None` if the file is gone
/// or stale (its process ended on this host).
fn live_holder(path: &Path) -> Option<String> {
    let text = std::fs::read_to_string(path).ok()?;
    let text = text.trim().to_string();
    let mut parts = text.split_whitespace();
    let (Some(host), Some(pid)) = (parts.next(), parts.next()) else {
        // Being written by a sweep starting right now, unless it is old.
        let age = std::fs::metadata(path)
            .ok()?
            .modified()
            .ok()?
            .elapsed()
            .unwrap_or_default();
        return (age.as_secs() < 10).then(|| "? ?".to_string());
    };
    if host == super::runner::host() {
        let alive = pid
            .parse::<u32>()
            .is_ok_and(|pid| Path::new(&format!("/proc/{pid}")).exists());
        if !alive {
            return None;
        }
    }
    Some(text)
}

/// Takes the lock of shard `k`/`n` of `grid_dir` (created if needed).
pub fn acquire(grid_dir: &Path, k: usize, n: usize) -> Result<SweepLock> {
    let mine = (k, n);
    let path = grid_dir.join(lock_name(k, n));
    let busy = |other: &Path, who: &str| {
        let (host, pid) = who.split_once(' ').unwrap_or((who, "?"));
        Error::input(
            grid_dir.display().to_string(),
            format!(
                "another sweep is using this grid dir (pid {pid} on host {host}, lock file {}). \
                 Wait for it to finish and rerun the same command (complete runs are kept), \
                 run another shard, or remove the lock file if that process is gone",
                other.display()
            ),
        )
    };
    // A stale lock of this very name is removed first; a live one refuses.
    if path.exists() {
        match live_holder(&path) {
            Some(who) => return Err(busy(&path, &who)),
            None => {
                let _ = std::fs::remove_file(&path);
            }
        }
    }
    let mut file = std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&path)
        .map_err(|e| {
            if e.kind() == std::io::ErrorKind::AlreadyExists {
                busy(&path, &live_holder(&path).unwrap_or_else(|| "? ?".into()))
            } else {
                crate::fsio::io_error(&path, e)
            }
        })?;
    {
        use std::io::Write as _;
        file.write_all(holder().as_bytes())
            .map_err(|e| crate::fsio::io_error(&path, e))?;
    }
    super::signals::set_lock(Some(&path));
    let lock = SweepLock { path };
    // Checked after taking ours: of two sweeps racing, at least one sees
    // the other (both may refuse, never both run).
    let entries = std::fs::read_dir(grid_dir).map_err(|e| crate::fsio::io_error(grid_dir, e))?;
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        let Some(theirs) = parse_name(&name) else {
            continue;
        };
        if theirs == mine || !overlaps(mine, theirs) {
            continue;
        }
        if let Some(who) = live_holder(&entry.path()) {
            return Err(busy(&entry.path(), &who));
        }
    }
    Ok(lock)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_shards_of_one_n_do_not_overlap() {
        for (k, n) in [(1, 1), (2, 4), (4, 4)] {
            assert_eq!(parse_name(&lock_name(k, n)), Some((k, n)));
        }
        assert_eq!(parse_name(".lock-x"), None);
        assert!(!overlaps((1, 2), (2, 2)));
        assert!(overlaps((1, 2), (1, 2)));
        assert!(overlaps((1, 2), (1, 3)));
        assert!(overlaps((1, 1), (2, 4)));
    }
}
