//! Clarabel backend (`ipm` without the `highs` feature): a pure-Rust
//! interior-point solver.
//!
//! A primal-dual method returns both LPs of the pair at once, so one solve
//! gives both strategies. It is run on Blue's LP (module docs of `lp`: N + 1
//! variables, one row per Red action) with x read from the row duals: on a
//! 3125×5 game that is three times faster, and more accurate, than Red's LP,
//! whose 3126 variables each bring their own bound row. good_lp reports a
//! dual as the shadow price ∂(objective)/∂(right-hand side); for the rows
//! Σ_b G_ab y_b − u ≤ 0 of a minimisation that is −x_a ≤ 0, with
//! Σ_a x_a = 1 (the dual constraint of the free variable u).
//!
//! Clarabel's defaults stop at a relative gap of 1e-8; the certificate check
//! in `lp` asks for better, so the gap and feasibility tolerances are
//! tightened to 1e-12 (on the unit-range game the solver sees). Where it
//! still stops short of the certificate (seen on a few 4v4 stage games of
//! MAQL's table, gap ~4e-5 of the range), `Backend::solve` finishes with a
//! simplex crossover from its support, as HiGHS's interior point does by
//! default. Clarabel runs single-threaded (`max_threads = 1`).

use good_lp::solvers::clarabel::ClarabelProblem;
use good_lp::{DualValues, Solution, SolutionWithDual, SolverModel};
use ndarray::ArrayView2;

/// Clarabel's stopping tolerances (gap absolute and relative, feasibility).
const TOL: f64 = 1e-12;

/// Raw (x, y) for a game with entries in [1, 2].
pub(super) fn solve(g: ArrayView2<f64>) -> Result<(Vec<f64>, Vec<f64>), String> {
    let (mut model, y, _u, rows): (ClarabelProblem, _, _, _) = super::blue_lp(g, good_lp::clarabel);
    model
        .settings()
        .verbose(false)
        .max_threads(1)
        .tol_gap_abs(TOL)
        .tol_gap_rel(TOL)
        .tol_feas(TOL)
        .max_iter(400);
    let mut solution = model
        .solve()
        .map_err(|e| format!("interior point failed: {e}"))?;
    let y = y.iter().map(|&yb| solution.value(yb)).collect();
    let duals = solution.compute_dual();
    // Shadow prices of Blue's rows are −x (see above).
    let x = rows.into_iter().map(|c| -duals.dual(c)).collect();
    Ok((x, y))
}
