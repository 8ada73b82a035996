//! Stored results. Placeholder until the Parquet store lands: writes the
//! resolved config only.

use std::path::Path;

use crate::learn::{ResolvedRun, RunOutput};
use crate::{Error, Result};

/// Writes one run's resolved config into `dir`.
pub fn write_run(dir: &Path, resolved: &ResolvedRun, _output: &RunOutput) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|source| Error::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let path = dir.join("config.toml");
    std::fs::write(&path, resolved.resolved_toml()).map_err(|source| Error::Io { path, source })
}
