//! HiGHS backends (the `highs` feature): the solver the paper uses, as dual
//! simplex (`highs-ds`) or interior point (`highs-ipm`).
//!
//! One solve gives both strategies: x from the primal and y from the row
//! duals of the N column constraints. HiGHS models are not `Send`, so each
//! call builds and solves its own; `threads = 1` keeps the result independent
//! of the calling thread and avoids oversubscribing the rayon pool.

use good_lp::{DualValues, Solution, SolutionWithDual, SolverModel};
use ndarray::ArrayView2;

use super::LpMethod;

/// Raw (x, y) for a game with entries in [0, 1].
pub(super) fn solve(g: ArrayView2<f64>, method: LpMethod) -> Result<(Vec<f64>, Vec<f64>), String> {
    let (model, x, _v, columns) = super::red_lp(g, good_lp::highs);
    let model = model
        .set_option("output_flag", false)
        .set_option("log_to_console", false)
        .set_option("threads", 1);
    let model = match method {
        LpMethod::Ds => model
            .set_option("solver", "simplex")
            .set_option("simplex_strategy", 1),
        LpMethod::Ipm => model.set_option("solver", "ipm"),
    };
    let mut solution = model.solve().map_err(|e| format!("HiGHS failed: {e}"))?;
    let x = x.iter().map(|&xa| solution.value(xa)).collect();
    let duals = solution.compute_dual();
    // The sign is fixed by the convention check in tests/lp.rs.
    let y = columns
        .into_iter()
        .map(|c| DUAL_SIGN * duals.dual(c))
        .collect();
    Ok((x, y))
}

/// HiGHS reports row duals of a maximisation with this sign relative to
/// good_lp's shadow price.
const DUAL_SIGN: f64 = 1.0;
