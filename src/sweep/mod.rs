//! Grids of runs (SPEC §4): expand a grid file into runs, run them with
//! resume, sharding and parallel jobs, store each as a run directory of
//! Parquet tables, and merge the tables per grid.
//!
//! - [`grid`]: the grid file, its expansion and validation;
//! - [`executor`]: a sweep start to end: checks, lock, runs, failures,
//!   merge, report, log;
//! - [`preview`]: a sweep's run list and work estimate, running nothing;
//! - [`runner`]: resume, atomic run directories, the thread pool, estimates;
//! - [`progress`]: progress bars on a terminal, plain lines otherwise;
//! - [`merge`]: merged tables per grid and the summary table;
//! - [`lock`]: one sweep per grid dir (or shard) at a time;
//! - [`log`]: every sweep's start, end, wall time, runs and build;
//! - [`signals`]: SIGINT/SIGTERM remove the lock held and exit with a note.
//!
//! Results layout:
//!
//! ```text
//! DIR/<grid name>/run_ids.txt          the grid's run ids (merge uses it)
//! DIR/<grid name>/grid.toml            a copy of the grid file; grid_source.txt: its path
//! DIR/<grid name>/.lock-all, .lock-K-of-N   held while a sweep (shard) runs
//! DIR/<grid name>/runs/<run id>/       config.toml, <table>.parquet ×7, COMPLETE
//! DIR/<grid name>/<table>.parquet      merged over the complete runs
//! DIR/<grid name>/sweeps.csv           one row per sweep (sweeps-K-of-N.csv per shard)
//! ```

pub mod executor;
pub mod grid;
pub mod lock;
pub mod log;
pub mod merge;
pub mod preview;
pub mod progress;
pub mod reference;
pub mod runner;
pub mod signals;

pub use grid::{Grid, GridRun, parse_shard};
pub use merge::{MergeReport, grid_dirs, merge_grid, summary_table};
pub use runner::{SweepReport, run_all};
