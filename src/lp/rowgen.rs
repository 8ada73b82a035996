//! Row generation (double oracle with the column side complete) for matrix
//! games whose rows are Red's joint actions — one target per jammer, N^M of
//! them — against Blue's N columns. Only a few rows are ever written down:
//! solve the restricted game on them with an LP backend, ask the game's
//! exact best-response oracle for Red's best row against the restricted y,
//! add it, repeat, until Red's mixture and y certify each other on the
//! *whole* game:
//!
//!   lower = min_b Σ_r x_r G_rb  ≤  val G  ≤  upper = max_a (G y)_a,
//!
//! `upper` being the oracle's answer (plus the slack it declares). A basic
//! solution mixes at most N rows, so the loop ends after a few rounds. The
//! value is the midpoint, within gap/2 of val G. Used by the factored form
//! (the oracle decomposes per jammer, SPEC §1.8) and the partition form
//! (the oracle solves a partition of the jammers over the nodes, §1.11).

use ndarray::ArrayView2;

use super::tableau::dense_game;
use super::{Backend, NATIVE_MAX_COLS};
use crate::error::{Error, Result};

/// Most rounds of row generation per state before giving up (the oracle
/// adds a new joint row each round, and a basic solution needs ≤ N).
const MAX_ROUNDS_PER_COL: usize = 20;

/// Red's best row against a mixed Blue, as an oracle finds it.
#[derive(Debug, Clone, PartialEq)]
pub struct BestRow {
    /// Each jammer's target.
    pub targets: Vec<usize>,
    /// Σ_b y_b G_ab of that row.
    pub payoff: f64,
    /// How far above `payoff` the best row's payoff may lie (0 for an
    /// oracle that is exact up to its own round-off).
    pub slack: f64,
}

/// A matrix game over joint rows with an exact best-response oracle.
pub trait RowGame {
    /// M: entries of a row's target vector.
    fn jammers(&self) -> usize;
    /// N: Blue's columns (and each jammer's targets).
    fn columns(&self) -> usize;
    /// G's row `targets` against every column b.
    fn row_payoffs(&self, targets: &[usize], out: &mut [f64]);
    /// Red's best row against the mixed column strategy y; `known` are the
    /// restricted game's rows (an oracle may start its search from them).
    fn best_row(&self, y: &[f64], known: &[Vec<usize>]) -> Result<BestRow>;
}

/// One solved stage game.
#[derive(Debug, Clone, PartialEq)]
pub struct StageSolution {
    /// val G (midpoint of the certificate).
    pub value: f64,
    /// Red's per-jammer marginals, entry i·N + k = P(jammer i targets k).
    pub marginals: Vec<f64>,
    /// Blue's minimax strategy.
    pub y: Vec<f64>,
    /// Red's joint rows with positive probability: (targets, probability).
    pub support: Vec<(Vec<usize>, f64)>,
    /// Rounds of row generation taken.
    pub rounds: usize,
    /// The certified gap upper − lower: val G is within gap/2 of `value`.
    pub gap: f64,
}

/// min_b Σ_r x_r G_rb: what Red's mixture x over the rows of G guarantees.
pub fn worst_column(x: &[f64], g: ArrayView2<f64>) -> f64 {
    g.columns()
        .into_iter()
        .map(|col| x.iter().zip(col).map(|(p, e)| p * e).sum::<f64>())
        .fold(f64::INFINITY, f64::min)
}

/// Solves `game` by row generation from the rows `warm` (may be empty):
/// rounds go on until the gap is at most `stop_tol` or the oracle's row is
/// already in the restricted game, which is an error if the gap is then
/// above `accept_tol`. `where_` names the game in errors.
pub fn solve_rows<G: RowGame + ?Sized>(
    game: &G,
    stop_tol: f64,
    accept_tol: f64,
    backend: Backend,
    warm: &[Vec<usize>],
    where_: &dyn Fn() -> String,
) -> Result<StageSolution> {
    let (m, n) = (game.jammers(), game.columns());
    let mut rows: Vec<Vec<usize>> = Vec::new();
    for r in warm {
        if !rows.contains(r) {
            rows.push(r.clone());
        }
    }
    if rows.is_empty() {
        rows.push(game.best_row(&vec![1.0 / n as f64; n], &[])?.targets);
    }
    let cap = MAX_ROUNDS_PER_COL * n + warm.len();
    // The restricted game's payoffs, row after row: a round appends one.
    let mut flat = vec![0.0; rows.len() * n];
    for (targets, out) in rows.iter().zip(flat.chunks_mut(n)) {
        game.row_payoffs(targets, out);
    }
    for round in 1..=cap {
        let g = ArrayView2::from_shape((rows.len(), n), &flat).expect("rows × N payoffs");
        // Games wider than the native solver's columns go to the dense
        // tableau below when the backend would be microlp (the default);
        // a named backend is used as named.
        let mut sol = match uses_dense(n, backend).then(|| dense_game(g)).flatten() {
            Some(sol) => sol,
            None => backend.solve(g.view())?,
        };
        // Red's mixture over the rows guarantees `lower` in the whole game.
        let mut lower = worst_column(&sol.x, g);
        let mut best = game.best_row(&sol.y, &rows)?;
        let mut known = rows.contains(&best.targets);
        if known && best.payoff + best.slack - lower > stop_tol && uses_dense(n, backend) {
            // The dense tableau was not accurate enough: the backend decides.
            sol = backend.solve(g.view())?;
            lower = worst_column(&sol.x, g);
            best = game.best_row(&sol.y, &rows)?;
            known = rows.contains(&best.targets);
        }
        let upper = best.payoff + best.slack;
        let gap = upper - lower;
        if gap <= stop_tol || known {
            if gap > accept_tol {
                return Err(Error::Lp {
                    solver: backend.name(),
                    message: format!(
                        "{}: the best row against Blue's strategy is already in the restricted \
                         game but the certificate gap {gap:e} exceeds {accept_tol:e}",
                        where_()
                    ),
                });
            }
            let mut marginals = vec![0.0; m * n];
            let mut support = Vec::new();
            for (targets, &p) in rows.iter().zip(&sol.x) {
                if p > 0.0 {
                    for (i, &k) in targets.iter().enumerate() {
                        marginals[i * n + k] += p;
                    }
                    support.push((targets.clone(), p));
                }
            }
            return Ok(StageSolution {
                value: 0.5 * (lower + upper),
                marginals,
                y: sol.y.clone(),
                support,
                rounds: round,
                gap,
            });
        }
        let start = flat.len();
        flat.resize(start + n, 0.0);
        game.row_payoffs(&best.targets, &mut flat[start..]);
        rows.push(best.targets);
    }
    Err(Error::Lp {
        solver: backend.name(),
        message: format!(
            "{}: no certificate after {cap} rounds of row generation",
            where_()
        ),
    })
}

/// True where restricted games of N columns go to the dense tableau: the
/// default microlp on games wider than the native solver's.
pub fn uses_dense(n: usize, backend: Backend) -> bool {
    backend == Backend::Microlp && n > NATIVE_MAX_COLS
}
