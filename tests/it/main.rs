//! Every integration test in one binary, so the crate and its dependencies
//! (polars among them) link once; each file is one suite, run one alone
//! with `cargo test --release --test it -- SUITE::`.

mod architecture;
mod bad_input;
mod claims;
mod cli;
mod config;
mod exact;
mod factored;
mod faults;
mod hostile;
mod figures;
mod learn_m2ac;
mod learn_m2dqn;
mod learn_maql;
mod learn_pipeline;
mod lp;
mod lp_native;
mod lsvi;
mod mmd;
mod nn;
mod partition;
mod physics;
mod quality;
mod report;
mod reproduce;
mod scale;
mod sweep;
