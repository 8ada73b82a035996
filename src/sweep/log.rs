//! The sweep log: every sweep of a grid dir appends one row to
//! `DIR/<name>/sweeps.csv` (start and end in UTC, wall seconds, the runs it
//! trained, skipped and failed, jobs, shard, the build and the machine, and
//! the reference workload's CPU seconds at its start and end), so how long a
//! grid takes has a committed answer, and times of sweeps run on other days
//! compare through their reference seconds ([`super::reference`]).

use std::path::{Path, PathBuf};
use std::time::SystemTime;

use crate::Result;

/// The log's file name in a grid dir.
pub const SWEEP_LOG: &str = "sweeps.csv";

const HEADER: &str = "started_utc,ended_utc,wall_seconds,runs_in_grid,runs_in_shard,trained,\
skipped,failed,jobs,shard,git_commit,crate_version,cpu_model,cpu_cores,\
reference_cpu_seconds_start,reference_cpu_seconds_end";

/// The header before the reference workload's two columns: a log under it
/// gets them, empty in its old rows.
const HEADER_BEFORE_REFERENCE: &str = "started_utc,ended_utc,wall_seconds,runs_in_grid,\
runs_in_shard,trained,skipped,failed,jobs,shard,git_commit,crate_version,cpu_model,cpu_cores";

/// One sweep, as logged.
#[derive(Debug, Clone)]
pub struct SweepEntry {
    pub started: SystemTime,
    pub ended: SystemTime,
    pub runs_in_grid: usize,
    pub runs_in_shard: usize,
    pub trained: usize,
    pub skipped: usize,
    pub failed: usize,
    pub jobs: usize,
    /// `K/N`, or `1/1` unsharded.
    pub shard: String,
    /// The reference workload's CPU seconds at the start and the end (None
    /// where it could not be timed).
    pub reference_cpu_seconds: (Option<f64>, Option<f64>),
}

/// `2026-12-17T11:33:20Z` for a time after 1970.
pub fn utc_text(t: SystemTime) -> String {
    let secs = t
        .duration_since(SystemTime::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let (days, rem) = (secs / 86_400, secs % 86_400);
    // Civil date from days since 1970-01-01 (Howard Hinnant's algorithm).
    let z = days as i64 + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

/// A CSV field: quoted when it holds a comma, a quote or a newline.
fn field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Seconds to three decimals, empty when unknown.
fn seconds(s: Option<f64>) -> String {
    s.map_or(String::new(), |v| format!("{v:.3}"))
}

/// The log of shard `k` of `n` in a grid dir: [`SWEEP_LOG`] unsharded,
/// `sweeps-K-of-N.csv` per shard (shards run at once and never share one).
pub fn path(grid_dir: &Path, k: usize, n: usize) -> PathBuf {
    if n > 1 {
        grid_dir.join(format!("sweeps-{k}-of-{n}.csv"))
    } else {
        grid_dir.join(SWEEP_LOG)
    }
}

/// The log's rows so far, as LF text: a byte-order mark (a spreadsheet's)
/// is dropped and CRLF line ends (git's autocrlf) become LF. Every old row
/// is kept, under whatever header the file has; a missing or empty file
/// starts with the header.
fn existing_text(path: &Path) -> Result<String> {
    let bytes = match std::fs::read(path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Vec::new(),
        // Rewriting a log that cannot be read would lose its history.
        Err(e) => return Err(crate::fsio::io_error(path, e)),
    };
    let text = String::from_utf8_lossy(&bytes);
    let text = text.strip_prefix('\u{feff}').unwrap_or(&text);
    let mut text = text.replace("\r\n", "\n");
    if text.trim().is_empty() {
        return Ok(format!("{HEADER}\n"));
    }
    if !text.ends_with('\n') {
        text.push('\n');
    }
    if text.lines().next() == Some(HEADER_BEFORE_REFERENCE) {
        text = text
            .lines()
            .enumerate()
            .map(|(i, l)| if i == 0 { format!("{HEADER}\n") } else { format!("{l},,\n") })
            .collect();
    }
    Ok(text)
}

/// Appends `entry` to the log at `path` (written atomically: the old rows
/// and the new one).
pub fn append(path: &Path, entry: &SweepEntry) -> Result<()> {
    let mut text = existing_text(path)?;
    let wall = entry
        .ended
        .duration_since(entry.started)
        .map_or(0.0, |d| d.as_secs_f64());
    let row = [
        utc_text(entry.started),
        utc_text(entry.ended),
        format!("{wall:.1}"),
        entry.runs_in_grid.to_string(),
        entry.runs_in_shard.to_string(),
        entry.trained.to_string(),
        entry.skipped.to_string(),
        entry.failed.to_string(),
        entry.jobs.to_string(),
        entry.shard.clone(),
        crate::store::GIT_COMMIT.to_string(),
        env!("CARGO_PKG_VERSION").to_string(),
        crate::store::cpu_model(),
        crate::store::cpu_cores().to_string(),
        seconds(entry.reference_cpu_seconds.0),
        seconds(entry.reference_cpu_seconds.1),
    ]
    .map(|f| field(&f))
    .join(",");
    text.push_str(&row);
    text.push('\n');
    crate::store::write_text_atomic(path, &text)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    fn entry() -> SweepEntry {
        let t = SystemTime::UNIX_EPOCH + Duration::from_secs(1_797_507_200);
        SweepEntry {
            started: t,
            ended: t + Duration::from_secs(5),
            runs_in_grid: 2,
            runs_in_shard: 2,
            trained: 2,
            skipped: 0,
            failed: 0,
            jobs: 1,
            shard: "1/1".into(),
            reference_cpu_seconds: (Some(0.5), None),
        }
    }

    /// A log saved with CRLF line ends or a byte-order mark keeps every old
    /// row when a sweep appends to it, and is written back as LF text.
    #[test]
    fn a_crlf_or_bom_log_keeps_its_history() {
        let dir = tempfile::tempdir().unwrap();
        let old_rows = [
            "2026-12-17T12:31:00Z,2026-12-17T14:01:02Z,5401.1,150,150,150,0,0,2,1/1,abc,0.1.0,cpu,2",
            "2026-12-18T12:31:00Z,2026-12-18T12:41:02Z,602.0,150,150,0,150,0,2,1/1,abc,0.1.0,cpu,2",
        ];
        for (name, prefix, eol) in [("crlf.csv", "", "\r\n"), ("bom.csv", "\u{feff}", "\n")] {
            let path = dir.path().join(name);
            let text = format!("{prefix}{HEADER}{eol}{}{eol}", old_rows.join(eol));
            std::fs::write(&path, text).unwrap();
            append(&path, &entry()).unwrap();
            let now = std::fs::read_to_string(&path).unwrap();
            assert!(!now.contains('\r') && !now.starts_with('\u{feff}'), "{name}: {now:?}");
            let lines: Vec<&str> = now.lines().collect();
            assert_eq!(lines.len(), 4, "{name}: {now}");
            assert_eq!(lines[0], HEADER, "{name}");
            assert_eq!(&lines[1..3], &old_rows, "{name}");
            assert!(lines[3].starts_with("2026-12-17T11:33:20Z,"), "{name}: {now}");
        }
    }

    /// A log from before the reference workload gets its two columns, empty
    /// in the old rows; the new row has both (an unknown one empty).
    #[test]
    fn an_old_log_gets_the_reference_columns() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("sweeps.csv");
        let old = "2026-12-17T12:31:00Z,2026-12-17T14:01:02Z,5401.1,150,150,150,0,0,2,1/1,abc,0.1.0,cpu,2";
        std::fs::write(&path, format!("{HEADER_BEFORE_REFERENCE}\n{old}\n")).unwrap();
        append(&path, &entry()).unwrap();
        let now = std::fs::read_to_string(&path).unwrap();
        let lines: Vec<&str> = now.lines().collect();
        assert_eq!(lines[0], HEADER);
        assert_eq!(lines[1], format!("{old},,"));
        assert!(lines[2].ends_with(",0.500,"), "{}", lines[2]);
        let columns = HEADER.split(',').count();
        assert!(lines.iter().all(|l| l.split(',').count() == columns), "{now}");
    }

    #[test]
    fn utc_text_matches_known_dates() {
        let at = |s: u64| utc_text(SystemTime::UNIX_EPOCH + Duration::from_secs(s));
        assert_eq!(at(0), "1970-01-01T00:00:00Z");
        // `date -u -d @951782400` and `@1797507200`.
        assert_eq!(at(951_782_400), "2000-02-29T00:00:00Z");
        assert_eq!(at(1_797_507_200), "2026-12-17T11:33:20Z");
    }
}
