//! Clarabel backend (`ipm` without the `highs` feature): a pure-Rust
//! interior-point solver.
//!
//! One solve gives both strategies: x from the primal and y from the duals of
//! the N column constraints. good_lp reports a dual as the shadow price
//! ∂(objective)/∂(right-hand side); for the rows v − Σ_a x_a G_ab ≤ 0 of a
//! maximisation that is y_b ≥ 0 with Σ_b y_b = 1 (the dual constraint of the
//! free variable v).
//!
//! Clarabel's defaults stop at a relative gap of 1e-8; the certificate check
//! in `lp` needs better, so the gap and feasibility tolerances are tightened
//! to 1e-10 (on the unit-range game the solver sees).

use good_lp::solvers::clarabel::ClarabelProblem;
use good_lp::{DualValues, Solution, SolutionWithDual, SolverModel};
use ndarray::ArrayView2;

/// Clarabel's stopping tolerances (gap absolute and relative, feasibility).
const TOL: f64 = 1e-10;

/// Raw (x, y) for a game with entries in [0, 1].
pub(super) fn solve(g: ArrayView2<f64>) -> Result<(Vec<f64>, Vec<f64>), String> {
    let (mut model, x, _v, columns): (ClarabelProblem, _, _, _) = super::red_lp(g, good_lp::clarabel);
    model
        .settings()
        .verbose(false)
        .max_threads(1)
        .tol_gap_abs(TOL)
        .tol_gap_rel(TOL)
        .tol_feas(TOL)
        .max_iter(400);
    let mut solution = model.solve().map_err(|e| format!("interior point failed: {e}"))?;
    let x = x.iter().map(|&xa| solution.value(xa)).collect();
    let duals = solution.compute_dual();
    let y = columns.into_iter().map(|c| duals.dual(c)).collect();
    Ok((x, y))
}
