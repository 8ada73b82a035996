//! uavcj: a research harness for the UAV swarm confrontation-jamming Markov
//! game of He et al. (Drones 2024), with exact equilibrium ground truth.

pub mod error;
pub mod lp;
pub mod nn;

pub use error::{Error, Result};
