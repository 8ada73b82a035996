//! microlp backend (`ds` without the `highs` feature): a pure-Rust simplex.
//!
//! microlp reports no duals, so Blue's y comes from a second simplex run on
//! the transposed game (module docs of `lp`). Both LPs are solved to
//! optimality exactly up to round-off, so the two values agree.

use good_lp::{Solution, SolverModel};
use ndarray::ArrayView2;

/// Raw (x, y) for a game with entries in [0, 1].
pub(super) fn solve(g: ArrayView2<f64>) -> Result<(Vec<f64>, Vec<f64>), String> {
    let (red, x, _v, _columns) = super::red_lp(g, good_lp::microlp);
    let red = red.solve().map_err(|e| format!("Red's LP failed: {e}"))?;
    let x = x.iter().map(|&xa| red.value(xa)).collect();

    let (blue, y, _u) = super::blue_lp(g, good_lp::microlp);
    let blue = blue.solve().map_err(|e| format!("Blue's LP failed: {e}"))?;
    let y = y.iter().map(|&yb| blue.value(yb)).collect();
    Ok((x, y))
}
