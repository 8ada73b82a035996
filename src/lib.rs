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

/// Adding a learner is its file and its `learners!` line: the test-only
/// learner `learn::toy`, added that way, reaches every room that lists
/// learners.
#[cfg(test)]
mod tests {
    use crate::learn::{Algorithm, variants};
    use crate::report::figures::palette;
    use crate::run::RunConfig;

    #[test]
    fn adding_a_learner_is_its_file_and_one_line() {
        // The registry: its name, its table, its report key.
        let toy: Algorithm = "toy".parse().expect("registered");
        assert!(!toy.is_reference() && !toy.uses_lp());
        let keys = crate::report::algorithm_keys();
        assert!(keys.contains(&"toy"), "{keys:?}");
        // The LP-free learners come before the LP learners' keys.
        let at = |k: &str| keys.iter().position(|x| *x == k).unwrap();
        assert!(at("lsvi") < at("toy") && at("toy") < at("m2dqn-ds"));
        assert!(
            variants()
                .iter()
                .any(|v| v.key == "toy" && v.style.is_none())
        );
        // The palette gives it a learner's colour no other learner has.
        let style = palette::learner("toy");
        let (r, g, b) = style.rgb;
        assert!(!(r == g && g == b) && !style.reference);
        let others = palette::learners().iter().filter(|(k, _)| *k != "toy");
        assert!(others.clone().all(|(_, s)| s.rgb != style.rgb));
        assert_eq!(others.count() + 1, palette::learners().len());
        // The command line lists it with its line.
        let help = crate::cli::run::algorithm_help();
        assert!(
            help.contains(&format!("  toy      {}", toy.about())),
            "{help}"
        );
        // A config names it and its table; a bad key is refused by name.
        let table: toml::Table = toml::from_str(
            "scenario = \"2v2-toy\"\nalgorithm = \"toy\"\n[toy]\nepisodes = 3\n[eval]\nlatency_episodes = 2\nforecast_episodes = 1\n",
        )
        .unwrap();
        let config = RunConfig::from_table(table, "toy.toml").expect("parses");
        assert_eq!(config.algorithm, toy);
        let bad: toml::Table = toml::from_str("algorithm = \"toy\"\n[toy]\nepochs = 3\n").unwrap();
        let err = RunConfig::from_table(bad, "bad.toml")
            .unwrap_err()
            .to_string();
        assert!(err.contains("toy.epochs"), "{err}");
        // The pipeline trains, judges and summarises it.
        let resolved = config.resolve("toy.toml").expect("resolves");
        let out = crate::run::run(&resolved, &crate::learn::NullObserver).expect("runs");
        assert_eq!(out.summary.algorithm, toy);
        assert_eq!(out.summary.episodes, 3);
        assert!(out.summary.exploitability >= 0.0);
    }
}
