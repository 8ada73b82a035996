//! The suites whose checks depend on the LP backends compiled in (each runs
//! on every backend of `Backend::compiled()`, or lists them), as a binary of
//! their own that `cargo test` does not build: CI builds it with
//! `--features highs` (`cargo test --release --features highs --test
//! backends`), which compiles these suites only, not all of `tests/it`.

#[path = "it/cli.rs"]
mod cli;
#[path = "it/config.rs"]
mod config;
#[path = "it/exact.rs"]
mod exact;
#[path = "it/factored.rs"]
mod factored;
#[path = "it/lp.rs"]
mod lp;
#[path = "it/lp_native.rs"]
mod lp_native;
#[path = "it/physics.rs"]
mod physics;
