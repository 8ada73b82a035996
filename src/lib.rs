//! uavcj: a research harness for the UAV swarm confrontation-jamming Markov
//! game of He et al. (Drones 2024), with exact equilibrium ground truth.
//!
//! - [`game`]: the game itself (SPEC §1), its parameters, scenarios as data;
//! - [`lp`]: the matrix-game LP with interchangeable backends (SPEC §2);
//! - [`referee`]: exact ground truth: the equilibrium in the joint and the
//!   factored form, exact evaluation, best responses and exploitability of
//!   any policy (SPEC §1.5–1.8);
//! - [`nn`]: hand-written ndarray networks for the learners;
//! - [`learn`]: the learner interface and one module per learner (SPEC §3);
//! - [`run`]: one run end to end: config, training, exact judgement (SPEC §4);
//! - [`report`]: the paper's figures and tables from stored Parquet only;
//! - [`store`]: the Parquet tables of runs and grids;
//! - [`sweep`]: grids of runs, resumable and shardable;
//! - [`cli`]: one module per subcommand of the `uavcj` binary;
//! - [`rng`], [`stats`], [`fsio`], [`clock`], [`input`]: seeded streams,
//!   summary statistics, atomic writes, thread CPU time and reading user
//!   input (files, TOML errors, `--set`), shared by every layer.

pub mod cli;
pub mod clock;
pub mod error;
pub mod fsio;
pub mod game;
pub mod input;
pub mod learn;
pub mod lp;
pub mod nn;
pub mod referee;
pub mod report;
pub mod rng;
pub mod run;
pub mod stats;
pub mod store;
pub mod sweep;

pub use error::{Error, Result};
