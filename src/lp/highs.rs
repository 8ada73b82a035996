//! HiGHS backends (the `highs` feature): the solver the paper uses, as dual
//! simplex (`highs-ds`: `solver = simplex`, `simplex_strategy = 1`) or
//! interior point (`highs-ipm`: `solver = ipm`, with HiGHS's default
//! crossover to a basic solution).
//!
//! Both run Red's LP (module docs of `lp`: N + 1 rows) and read x from the
//! primal and y from the row duals of the N column constraints. good_lp
//! passes HiGHS's row duals through unchanged; for the rows
//! v − Σ_a x_a G_ab ≤ 0 of a maximisation they are y_b ≥ 0 with Σ_b y_b = 1
//! (checked by the duality tests in tests/it/lp.rs, which fail on the other sign).
//!
//! HiGHS models are not `Send`, so each call builds and solves its own.
//! `threads = 1` keeps the result independent of the calling thread and
//! leaves parallelism to the caller's rayon pool; output is off. The
//! feasibility and IPM optimality tolerances are tightened from HiGHS's
//! 1e-7/1e-8 to 1e-10: on the unit-range game the solver sees, the defaults
//! would allow certificate gaps of order 1e-7 of the payoff range.

use good_lp::{DualValues, Solution, SolutionWithDual, SolverModel};
use ndarray::ArrayView2;

use super::LpMethod;

/// HiGHS feasibility and IPM optimality tolerances (the smallest HiGHS
/// accepts for the feasibility ones).
const TOL: f64 = 1e-10;

/// Raw (x, y) for a game with entries in [1, 2].
pub(super) fn solve(g: ArrayView2<f64>, method: LpMethod) -> Result<(Vec<f64>, Vec<f64>), String> {
    let (model, x, _v, columns) = super::red_lp(g, good_lp::highs);
    let model = model
        .set_option("output_flag", false)
        .set_option("log_to_console", false)
        .set_option("threads", 1)
        .set_option("primal_feasibility_tolerance", TOL)
        .set_option("dual_feasibility_tolerance", TOL)
        .set_option("ipm_optimality_tolerance", TOL);
    let model = match method {
        LpMethod::Ds => model
            .set_option("solver", "simplex")
            .set_option("simplex_strategy", 1),
        LpMethod::Ipm => model.set_option("solver", "ipm"),
    };
    let mut solution = model.solve().map_err(|e| format!("HiGHS failed: {e}"))?;
    let x = x.iter().map(|&xa| solution.value(xa)).collect();
    let duals = solution.compute_dual();
    let y = columns.into_iter().map(|c| duals.dual(c)).collect();
    Ok((x, y))
}
