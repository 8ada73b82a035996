//! microlp backend (`ds` without the `highs` feature): a pure-Rust simplex.
//!
//! x comes from Red's LP (N + 1 rows). microlp reports no duals, so y comes
//! from Blue's LP of the transposed game (module docs of `lp`), which has one
//! row per Red action — 3125 rows for 5v5, and twenty times the cost of
//! Red's LP when solved whole. It is solved by row generation instead:
//!
//! 1. R = the support of Red's optimal x. By complementary slackness every
//!    Blue minimax strategy equalises those rows, and val G_R = val G.
//! 2. Solve Blue's LP on the rows R only (|R| ≤ N + 1 for a basic x).
//! 3. If some row a ∉ R beats the restricted optimum, (G y)_a > u_R, add the
//!    N most violated such rows to R and repeat; otherwise y is optimal for
//!    the whole game (it holds every row to u_R = val G).
//!
//! R grows every round, so this ends, in practice after one or two rounds.
//! Both LPs are solved exactly up to round-off, so the two values agree.

use good_lp::{Solution, SolverModel};
use ndarray::{ArrayView2, Axis};

/// A row counts as violated above u_R + this (the game has entries in
/// [1, 2]); smaller excesses are simplex round-off, not a better reply.
const VIOLATION: f64 = 1e-12;

/// Raw (x, y) for a game with entries in [1, 2].
pub(super) fn solve(g: ArrayView2<f64>) -> Result<(Vec<f64>, Vec<f64>), String> {
    let (red, x, _v, _columns) = super::red_lp(g, good_lp::microlp);
    let red = red.solve().map_err(|e| format!("Red's LP failed: {e}"))?;
    let x: Vec<f64> = x.iter().map(|&xa| red.value(xa)).collect();
    let y = blue_by_row_generation(g, &x)?;
    Ok((x, y))
}

/// Blue's minimax strategy, given Red's optimal `x` (steps 1–3 above).
fn blue_by_row_generation(g: ArrayView2<f64>, x: &[f64]) -> Result<Vec<f64>, String> {
    let (m, n) = g.dim();
    let mut in_r = vec![false; m];
    let mut rows: Vec<usize> = (0..m).filter(|&a| x[a] > 0.0).collect();
    if rows.is_empty() {
        return Err("Red's LP returned a zero strategy".to_string());
    }
    for &a in &rows {
        in_r[a] = true;
    }
    loop {
        let sub = g.select(Axis(0), &rows);
        let (blue, y, _u, _rows) = super::blue_lp(sub.view(), good_lp::microlp);
        let blue = blue.solve().map_err(|e| format!("Blue's LP failed: {e}"))?;
        let y: Vec<f64> = y.iter().map(|&yb| blue.value(yb)).collect();
        let payoff: Vec<f64> = g
            .outer_iter()
            .map(|row| row.iter().zip(&y).map(|(e, p)| e * p).sum())
            .collect();
        let u_r = rows
            .iter()
            .map(|&a| payoff[a])
            .fold(f64::NEG_INFINITY, f64::max);
        let mut violated: Vec<usize> = (0..m)
            .filter(|&a| !in_r[a] && payoff[a] > u_r + VIOLATION)
            .collect();
        if violated.is_empty() {
            return Ok(y);
        }
        // Most violated first; ties by index, so the rounds are deterministic.
        violated.sort_by(|&a, &b| payoff[b].total_cmp(&payoff[a]).then(a.cmp(&b)));
        violated.truncate(n);
        for &a in &violated {
            in_r[a] = true;
        }
        rows.extend(violated);
        rows.sort_unstable();
    }
}
