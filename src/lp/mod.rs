//! Matrix-game LP (SPEC §2, the paper's operator L).
//!
//! PUBLIC API CONTRACT (kept by every backend):
//! - `LpMethod` {Ds, Ipm}: the method named by config key `lp` ("ds"/"ipm").
//! - `Backend`: which solver actually runs; `Backend::for_method(m)` picks
//!   HiGHS when the `highs` feature is compiled, else microlp (ds) / clarabel (ipm).
//!   `Backend::name()` is the recorded solver name: "microlp", "clarabel",
//!   "highs-ds", "highs-ipm". `Backend::compiled()` lists every compiled backend.
//! - `Backend::solve(&self, g: ArrayView2<f64>) -> Result<GameSolution>` and
//!   the free function `solve(g, method)`.
//! - `GameSolution { value, x (Red, len = rows), y (Blue, len = cols) }`.

use ndarray::ArrayView2;
use serde::{Deserialize, Serialize};

use crate::error::Result;

/// The LP method named by config key `lp`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LpMethod {
    /// Dual simplex.
    Ds,
    /// Interior point.
    Ipm,
}

/// A solved matrix game.
#[derive(Debug, Clone, PartialEq)]
pub struct GameSolution {
    pub value: f64,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
}

/// Which solver actually runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Backend {
    Microlp,
    Clarabel,
}

impl Backend {
    pub fn for_method(method: LpMethod) -> Backend {
        match method {
            LpMethod::Ds => Backend::Microlp,
            LpMethod::Ipm => Backend::Clarabel,
        }
    }
    pub fn name(&self) -> &'static str {
        match self {
            Backend::Microlp => "microlp",
            Backend::Clarabel => "clarabel",
        }
    }
    pub fn method(&self) -> LpMethod {
        match self {
            Backend::Microlp => LpMethod::Ds,
            Backend::Clarabel => LpMethod::Ipm,
        }
    }
    pub fn compiled() -> &'static [Backend] {
        &[Backend::Microlp, Backend::Clarabel]
    }
    pub fn solve(&self, _g: ArrayView2<f64>) -> Result<GameSolution> {
        unimplemented!("LP backends are being written")
    }
}

pub fn solve(g: ArrayView2<f64>, method: LpMethod) -> Result<GameSolution> {
    Backend::for_method(method).solve(g)
}
