//! Separable matrix games G_ab = Σ_i c(i, a_i, b) + d(b) (SPEC §1.8): M
//! jammers choosing among N targets against N columns, solved by row
//! generation (double oracle with the column side complete). Against a
//! mixed y the best joint row decomposes: each jammer takes
//! argmax_k Σ_b y_b c(i, k, b) on its own, O(M·N²). Solve the restricted
//! game on a few joint rows with an LP backend, add the oracle's best row
//! against its y, repeat, until Red's mixture and y certify each other on
//! the *whole* game:
//!
//!   lower = min_b Σ_r x_r G_rb  ≤  val G  ≤  upper = max_a (G y)_a,
//!
//! with the gap ≤ `CERTIFICATE_TOL`·(max G − min G). The value is the
//! midpoint; Red's strategy its per-jammer marginals (their product earns
//! the same against every b, so it is minimax too); Blue's the restricted y.
//! Used by the factored referee and by M2DQN's additive head.

use super::rowgen::{BestRow, RowGame, solve_rows};
use super::{Backend, CERTIFICATE_TOL, NATIVE_MAX_COLS};
use crate::error::{Error, Result};

pub use super::rowgen::{StageSolution, uses_dense};

/// A separable matrix game G_ab = Σ_i c(i, a_i, b) + d(b) with M jammers
/// choosing among N targets against N columns: a stage game of the game
/// (c = c_t, d = d_h) or of a learned additive Q (M2DQN's head).
#[derive(Debug, Clone, Copy)]
pub struct Separable<'a> {
    pub m: usize,
    pub n: usize,
    /// c(i, k, b) at index (i·N + k)·N + b.
    pub c: &'a [f64],
    /// d(b), N entries.
    pub d: &'a [f64],
}

impl Separable<'_> {
    fn c(&self, i: usize, k: usize, b: usize) -> f64 {
        self.c[(i * self.n + k) * self.n + b]
    }

    /// Row r's payoffs against every b.
    fn row_payoffs(&self, targets: &[usize], out: &mut [f64]) {
        out.copy_from_slice(self.d);
        for (i, &k) in targets.iter().enumerate() {
            let row = &self.c[(i * self.n + k) * self.n..][..self.n];
            for (o, &e) in out.iter_mut().zip(row) {
                *o += e;
            }
        }
    }

    /// Red's best joint row against y (each jammer on its own; ties to the
    /// lowest target) and its payoff Σ_b y_b G_ab.
    pub fn best_row(&self, y: &[f64]) -> (Vec<usize>, f64) {
        let n = self.n;
        let mut payoff: f64 = y.iter().zip(self.d).map(|(p, v)| p * v).sum();
        let targets = (0..self.m)
            .map(|i| {
                let mut best = (0, f64::NEG_INFINITY);
                for k in 0..n {
                    let s: f64 = (0..n).map(|b| y[b] * self.c(i, k, b)).sum();
                    if s > best.1 {
                        best = (k, s);
                    }
                }
                payoff += best.1;
                best.0
            })
            .collect();
        (targets, payoff)
    }

    /// Σ_i (max − min of c(i, ·, ·)): with the spread of d, a bound on
    /// max G − min G (the tolerance's scale). Shared by every stage game of
    /// a step, so computed once per step.
    pub fn c_spread(&self) -> f64 {
        self.c.chunks(self.n * self.n).map(range).sum()
    }

    fn check(&self) -> Result<()> {
        let bad = |message: String| Error::Lp {
            solver: "factored",
            message,
        };
        if self.m == 0 || self.n == 0 {
            return Err(bad(format!(
                "a separable game of {} jammers × {} targets",
                self.m, self.n
            )));
        }
        if self.c.len() != self.m * self.n * self.n || self.d.len() != self.n {
            return Err(bad(format!(
                "a separable game of {} jammers × {} targets needs {} + {} entries, got {} + {}",
                self.m,
                self.n,
                self.m * self.n * self.n,
                self.n,
                self.c.len(),
                self.d.len()
            )));
        }
        if let Some(e) = self.c.iter().chain(self.d).find(|e| !e.is_finite()) {
            return Err(bad(format!(
                "a separable game of {} jammers × {} targets has an entry {e}",
                self.m, self.n
            )));
        }
        Ok(())
    }
}

impl RowGame for Separable<'_> {
    fn jammers(&self) -> usize {
        self.m
    }
    fn columns(&self) -> usize {
        self.n
    }
    fn row_payoffs(&self, targets: &[usize], out: &mut [f64]) {
        Separable::row_payoffs(self, targets, out)
    }
    fn best_row(&self, y: &[f64], _known: &[Vec<usize>]) -> Result<BestRow> {
        let (targets, payoff) = Separable::best_row(self, y);
        Ok(BestRow {
            targets,
            payoff,
            slack: 0.0,
        })
    }
}

/// max − min of `v`.
pub fn range(v: &[f64]) -> f64 {
    let (lo, hi) = v
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &e| {
            (lo.min(e), hi.max(e))
        });
    hi - lo
}

/// Solves a separable game by row generation (module doc) from the joint
/// rows `warm` (may be empty); `c_spread` is [`Separable::c_spread`], and
/// `where_` names the game in errors.
pub fn solve_separable(
    game: Separable,
    c_spread: f64,
    backend: Backend,
    warm: &[Vec<usize>],
    where_: &dyn Fn() -> String,
) -> Result<StageSolution> {
    game.check()?;
    let tol = CERTIFICATE_TOL * (c_spread + range(game.d));
    solve_rows(&game, tol, tol, backend, warm, where_)
}

/// The backend restricted games of N columns use when `backend` is asked
/// for: the native solver's games are at most `NATIVE_MAX_COLS` wide, so
/// beyond that native stands for the dense tableau (via microlp).
pub fn restricted_backend(n: usize, backend: Backend) -> Backend {
    if backend == Backend::Native && n > NATIVE_MAX_COLS {
        Backend::Microlp
    } else {
        backend
    }
}
