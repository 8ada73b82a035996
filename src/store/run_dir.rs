//! Run identity and run directories: a run's ids, the files of a finished
//! run directory with its `COMPLETE` manifest, the checks that decide
//! whether a run directory counts, and merging run directories.

use std::path::{Path, PathBuf};

use super::{COMPLETE, CONFIG_FILE, Results, Table, read_runs, table_error, write_text_atomic};
use crate::Result;
use crate::fsio::io_error;

/// A run's identity in the store.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunIds {
    /// The directory name and `run_id` column.
    pub run_id: String,
    /// The grid's name.
    pub grid: String,
    /// JSON object of the extra grid coordinates (`{}` if none).
    pub axes: String,
    /// 8 hex digits of the resolved config's hash.
    pub config_hash: String,
}

/// 8 hex digits of FNV-1a (64 bit, folded to 32) of `text`: the hash part
/// of a run id. Stable across platforms and builds, unlike `std`'s hasher.
pub fn config_hash(text: &str) -> String {
    let h = crate::rng::fnv1a64(text.as_bytes());
    format!("{:08x}", (h ^ (h >> 32)) as u32)
}

/// Keeps a path component readable and safe: letters, digits and `.-_`.
pub fn sanitize(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '.' | '-' | '_') {
                c
            } else {
                '-'
            }
        })
        .collect()
}

/// The git commit the binary was built from ("unknown" outside a checkout).
pub const GIT_COMMIT: &str = env!("UAVCJ_GIT_COMMIT");

/// The CPU model of this machine (first `model name` of /proc/cpuinfo).
pub fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|text| {
            text.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|(_, v)| v.trim().to_string())
        })
        .unwrap_or_else(|| "unknown".into())
}

/// Logical CPUs available to this process.
pub fn cpu_cores() -> i64 {
    std::thread::available_parallelism().map_or(1, |n| n.get() as i64)
}

/// Writes a finished run's files into `dir`: `config.toml`, the seven
/// tables, and the [`COMPLETE`] marker last. The marker lists every file
/// with its size in bytes and its FNV-1a checksum, so a truncated file is
/// found without reading it and a file changed in place by reading it.
pub fn write_run_files(dir: &Path, config_toml: &str, tables: &Results) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| io_error(dir, e))?;
    write_text_atomic(&dir.join(CONFIG_FILE), config_toml)?;
    tables.write(dir)?;
    let mut manifest = String::new();
    for name in run_file_names() {
        let path = dir.join(&name);
        let bytes = std::fs::read(&path).map_err(|e| io_error(&path, e))?;
        let sum = crate::rng::fnv1a64(&bytes);
        manifest.push_str(&format!("{name} {} {sum:016x}\n", bytes.len()));
    }
    write_text_atomic(&dir.join(COMPLETE), &manifest)
}

/// The files of a run directory besides the marker.
fn run_file_names() -> Vec<String> {
    std::iter::once(CONFIG_FILE.to_string())
        .chain(Table::ALL.iter().map(Table::file_name))
        .collect()
}

/// What a run directory holds.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum RunState {
    /// Finished: the marker is there and every file it lists has its size.
    Complete,
    /// Not finished (no marker, or no directory).
    Missing,
    /// The marker is there but a file is missing, truncated or not Parquet:
    /// not counted; the reason names the file.
    Broken(String),
}

/// The state of run directory `dir`. Markers written before the manifest
/// (empty) are checked by each table's Parquet magic bytes instead, and
/// markers without checksums (`name len` lines) by reading every table.
pub fn run_state(dir: &Path) -> RunState {
    let marker = dir.join(COMPLETE);
    let Ok(text) = std::fs::read_to_string(&marker) else {
        return RunState::Missing;
    };
    let broken = |m: String| RunState::Broken(m);
    if text.trim().is_empty() {
        for table in Table::ALL {
            let path = table.path_in(dir);
            if let Err(m) = parquet_magic_ok(&path) {
                return broken(format!("{}: {m}", path.display()));
            }
        }
        return RunState::Complete;
    }
    let mut summed = true;
    for line in text.lines().filter(|l| !l.trim().is_empty()) {
        let fields: Vec<&str> = line.split(' ').collect();
        let (name, len, sum) = match fields[..] {
            [name, len] => (name, len, None),
            [name, len, sum] => (name, len, Some(sum)),
            _ => return broken(format!("{}: unreadable line {line:?}", marker.display())),
        };
        summed &= sum.is_some();
        let Ok(len) = len.parse::<u64>() else {
            return broken(format!("{}: unreadable line {line:?}", marker.display()));
        };
        let path = dir.join(name);
        match std::fs::metadata(&path) {
            Err(_) => return broken(format!("{} is missing", path.display())),
            Ok(m) if m.len() != len => {
                return broken(format!(
                    "{} is {} bytes, the marker says {len}",
                    path.display(),
                    m.len()
                ));
            }
            Ok(_) => {}
        }
        if let Some(sum) = sum {
            let now = std::fs::read(&path).map(|b| format!("{:016x}", crate::rng::fnv1a64(&b)));
            match now {
                Ok(now) if now == sum => {}
                Ok(_) => {
                    return broken(format!(
                        "{} has changed since the run completed (its checksum differs from \
                         the marker's)",
                        path.display()
                    ));
                }
                Err(e) => return broken(format!("{} cannot be read: {e}", path.display())),
            }
        } else if name.ends_with(".parquet")
            && let Err(m) = parquet_magic_ok(&path)
        {
            return broken(format!("{}: {m}", path.display()));
        }
    }
    // A marker that leaves a file out would let a missing table pass.
    let listed: Vec<&str> = text
        .lines()
        .filter_map(|l| l.split(' ').next())
        .collect();
    if let Some(name) = run_file_names().into_iter().find(|n| !listed.contains(&n.as_str())) {
        return broken(format!(
            "{} does not list {name} (the marker of another build, or edited)",
            marker.display()
        ));
    }
    if !summed && let Err(e) = Results::load(dir) {
        return broken(format!("{}: a table does not read back: {e}", dir.display()));
    }
    RunState::Complete
}

/// The state of a grid's run directory `runs/<run id>`: [`run_state`], and
/// its runs table must hold that run. A run dir copied or renamed to
/// another run's name passes every other check but holds the other run's
/// rows; it is broken, so the next sweep trains the run again.
pub fn grid_run_state(dir: &Path) -> RunState {
    let state = run_state(dir);
    if state != RunState::Complete {
        return state;
    }
    let runs = Table::Runs.path_in(dir);
    let name = dir.file_name().map(|n| n.to_string_lossy().into_owned());
    match read_runs(&runs) {
        Ok(rows) if rows.len() == 1 && rows.first().map(|r| &r.run_id) == name.as_ref() => {
            RunState::Complete
        }
        Ok(rows) => {
            let held: Vec<&str> = rows.iter().map(|r| r.run_id.as_str()).collect();
            RunState::Broken(format!(
                "{} holds the row(s) of run {held:?}, not of the run its directory is named \
                 after (a copied or renamed run directory)",
                runs.display()
            ))
        }
        Err(e) => RunState::Broken(format!("{}: does not read back: {e}", runs.display())),
    }
}

/// A Parquet file starts and ends with `PAR1`.
fn parquet_magic_ok(path: &Path) -> std::result::Result<(), String> {
    use std::io::{Read as _, Seek as _, SeekFrom};
    let mut f = std::fs::File::open(path).map_err(|e| e.to_string())?;
    let mut head = [0u8; 4];
    let mut tail = [0u8; 4];
    f.read_exact(&mut head)
        .map_err(|_| "shorter than a Parquet file".to_string())?;
    f.seek(SeekFrom::End(-4))
        .map_err(|_| "shorter than a Parquet file".to_string())?;
    f.read_exact(&mut tail)
        .map_err(|_| "shorter than a Parquet file".to_string())?;
    if &head != b"PAR1" || &tail != b"PAR1" {
        return Err("not a complete Parquet file (truncated or overwritten)".into());
    }
    Ok(())
}

/// True if `dir` is a finished run directory whose files are all there.
pub fn is_complete(dir: &Path) -> bool {
    run_state(dir) == RunState::Complete
}

/// True if the grid's run directory `dir` is complete ([`grid_run_state`]).
pub fn is_complete_grid_run(dir: &Path) -> bool {
    grid_run_state(dir) == RunState::Complete
}

/// Reads the tables of a grid's run directory `runs/<run id>` and checks
/// that every row belongs to the run the directory is named after (a
/// copied or renamed run dir holds another run's rows).
pub fn load_grid_run(dir: &Path) -> Result<Results> {
    let results = Results::load(dir)?;
    let name = dir.file_name().map(|n| n.to_string_lossy().into_owned());
    let mut ids = (results.runs.iter().map(|r| &r.run_id))
        .chain(results.curves.iter().map(|r| &r.run_id))
        .chain(results.decisions.iter().map(|r| &r.run_id))
        .chain(results.policy.iter().map(|r| &r.run_id))
        .chain(results.forecast.iter().map(|r| &r.run_id))
        .chain(results.decision_rewards.iter().map(|r| &r.run_id))
        .chain(results.threads.iter().map(|r| &r.run_id));
    if let Some(other) = ids.find(|id| Some(id.as_str()) != name.as_deref()) {
        return Err(table_error(
            &Table::Runs.path_in(dir),
            format!(
                "holds the rows of run `{other}`, not of the run its directory is named after \
                 (a copied or renamed run directory)"
            ),
        ));
    }
    if results.runs.len() != 1 {
        return Err(table_error(
            &Table::Runs.path_in(dir),
            format!("holds {} rows, expected one (the run's)", results.runs.len()),
        ));
    }
    Ok(results)
}

/// Combines the tables of `run_dirs` (complete runs; sorted by the caller
/// for a deterministic order) into the grid dir's merged tables.
pub fn merge_runs(run_dirs: &[PathBuf], grid_dir: &Path) -> Result<Results> {
    let mut all = Results::default();
    for dir in run_dirs {
        all.extend(Results::load(dir)?);
    }
    all.write(grid_dir)?;
    Ok(all)
}
