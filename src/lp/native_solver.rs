//! The native backend behind the pipeline of `lp` (refuse, saddle
//! pre-check, scale to [1, 2], clean, certify both strategies on the
//! original G), with a workspace that is reused across solves — no
//! allocation per solve once its buffers have grown — and a warm start.

use ndarray::ArrayView2;

use super::{CERTIFICATE_TOL, GameSolution, NATIVE_MAX_COLS, clean_in_place, native};
use crate::error::{Error, Result};

thread_local! {
    /// The native workspace of each thread that solves through
    /// [`Backend::solve`](super::Backend::solve).
    pub(super) static NATIVE: std::cell::RefCell<NativeSolver> = std::cell::RefCell::new(NativeSolver::new());
}

/// The native backend with its reusable workspace: the same pipeline as
/// [`Backend::solve`](super::Backend::solve) (refuse, saddle pre-check, scale to [1, 2], clean,
/// certify) with no allocation per solve once its buffers have grown to the
/// largest game seen, and an optional warm start from a previous support.
#[derive(Debug, Default, Clone)]
pub struct NativeSolver {
    workspace: native::NativeWorkspace,
    scaled: Vec<f64>,
    support: Vec<usize>,
    solution: GameSolution,
    rounds: usize,
    /// The entries of `solution.x` that may be non-zero: x is reset and
    /// cleaned over these alone, not over every row.
    x_nonzero: Vec<usize>,
}

impl NativeSolver {
    pub fn new() -> Self {
        NativeSolver {
            workspace: native::NativeWorkspace::new(),
            ..NativeSolver::default()
        }
    }

    /// Solves G; `warm` seeds the solver's active rows (a previous
    /// solution's [`support`](Self::support)). The result is the same, to
    /// the certificate tolerance, with or without it.
    pub fn solve(&mut self, g: ArrayView2<f64>, warm: Option<&[usize]>) -> Result<&GameSolution> {
        let (rows, cols) = g.dim();
        let err = |message: String| Error::Lp {
            solver: "native",
            message,
        };
        if rows == 0 || cols == 0 {
            return Err(err(format!(
                "empty payoff matrix ({rows}×{cols}): each player needs at least one action"
            )));
        }
        if cols > NATIVE_MAX_COLS {
            return Err(err(format!(
                "{rows}×{cols} game: the native solver takes at most {NATIVE_MAX_COLS} columns \
                 (choose another --lp-solver)"
            )));
        }
        let g = g.as_standard_layout();
        let flat = g.as_slice().expect("a standard-layout array is one slice");
        // Compile-time widths: the passes over G below unroll per column.
        match cols {
            1 => self.solve_n::<1>(flat, warm),
            2 => self.solve_n::<2>(flat, warm),
            3 => self.solve_n::<3>(flat, warm),
            4 => self.solve_n::<4>(flat, warm),
            5 => self.solve_n::<5>(flat, warm),
            6 => self.solve_n::<6>(flat, warm),
            7 => self.solve_n::<7>(flat, warm),
            _ => self.solve_n::<8>(flat, warm),
        }
    }

    /// [`solve`](Self::solve) for a game with N columns, row-major in `flat`.
    fn solve_n<const N: usize>(
        &mut self,
        flat: &[f64],
        warm: Option<&[usize]>,
    ) -> Result<&GameSolution> {
        let (cols, rows) = (N, flat.len() / N);
        let (grid, _) = flat.as_chunks::<N>();
        self.support.clear();
        let err = |message: String| Error::Lp {
            solver: "native",
            message,
        };
        // A warm start needs only the range and finiteness (one light pass;
        // the solve from its support handles a saddle point); a cold solve
        // also takes the pure maximin / minimax for the saddle test. A
        // constant game always takes the saddle test.
        let warm = warm.filter(|w| !w.is_empty());
        let light = warm
            .map(|_| range_pass(flat))
            .filter(|&(lo, hi, _)| hi > lo);
        let (lo, hi, poison, saddle) = match light {
            Some((lo, hi, poison)) => (lo, hi, poison, None),
            None => {
                let (lo, hi, poison, best_row, best_col) = saddle_pass::<N>(grid);
                (lo, hi, poison, Some((best_row, best_col)))
            }
        };
        if poison != 0.0 || poison.is_nan() {
            let (i, e) = flat
                .iter()
                .enumerate()
                .find(|(_, e)| !e.is_finite())
                .map(|(i, &e)| (i, e))
                .unwrap_or((0, f64::NAN));
            return Err(err(format!(
                "payoff G[{}, {}] = {e} is not finite ({rows}×{cols} matrix)",
                i / cols,
                i % cols
            )));
        }
        self.reset_x(rows);
        let sol = &mut self.solution;
        sol.y.clear();
        sol.y.resize(cols, 0.0);
        // A saddle point (the same test and tie-breaking as `saddle_point`).
        if let Some((best_row, best_col)) = saddle
            && best_row.1 == best_col.1
        {
            sol.x[best_row.0] = 1.0;
            self.x_nonzero.push(best_row.0);
            sol.y[best_col.0] = 1.0;
            sol.value = best_row.1;
            self.support.push(best_row.0);
            self.rounds = 0;
            return Ok(&self.solution);
        }
        let range = hi - lo;
        if !range.is_finite() {
            return Err(err(format!(
                "payoff range max G − min G = {hi} − {lo} overflows f64"
            )));
        }
        self.scaled.clear();
        let inv = 1.0 / range;
        self.scaled
            .extend(flat.iter().map(|&e| 1.0 + (e - lo) * inv));
        self.workspace
            .solve_validated(&self.scaled, rows, cols, warm)
            .map_err(err)?;
        self.take_x()
            .map_err(|m| err(format!("Red strategy: {m}")))?;
        let sol = &mut self.solution;
        sol.y.copy_from_slice(self.workspace.y());
        clean_in_place(&mut sol.y).map_err(|m| err(format!("Blue strategy: {m}")))?;
        // Both certificates on the original G (the same sums, in the same
        // order, as `certificates`; rows off Red's support add exact zeros
        // to xᵀG, so its sums run over the support alone).
        let mut upper = f64::NEG_INFINITY;
        for row in grid {
            let mut pay = 0.0;
            for (&e, &yb) in row.iter().zip(&sol.y) {
                pay += e * yb;
            }
            upper = upper.max(pay);
        }
        let mut col_pay = [0.0; N];
        for &a in self.workspace.support() {
            let xa = sol.x[a];
            for (c, &e) in col_pay.iter_mut().zip(&grid[a]) {
                *c += e * xa;
            }
        }
        let lower = col_pay.iter().fold(f64::INFINITY, |m, &v| m.min(v));
        let gap = upper - lower;
        if gap > CERTIFICATE_TOL * range {
            return Err(err(format!(
                "strategies do not certify the value: min_b (xᵀG)_b = {lower}, \
                 max_a (Gy)_a = {upper}, gap {gap:e} exceeds {CERTIFICATE_TOL:e} × range {range}"
            )));
        }
        sol.value = 0.5 * (lower + upper);
        self.support.extend(self.workspace.support());
        self.rounds = self.workspace.rounds();
        Ok(&self.solution)
    }

    /// Sets `solution.x` to zeros of length `rows`, touching only the
    /// entries the last solve set.
    fn reset_x(&mut self, rows: usize) {
        let x = &mut self.solution.x;
        if x.len() == rows {
            for &a in &self.x_nonzero {
                x[a] = 0.0;
            }
        } else {
            x.clear();
            x.resize(rows, 0.0);
        }
        self.x_nonzero.clear();
    }

    /// Red's strategy from the workspace's support, cleaned as
    /// `clean_in_place` cleans the whole vector (the same bits: every other
    /// entry is an exact zero and the support is in increasing order).
    fn take_x(&mut self) -> std::result::Result<(), String> {
        let x = &mut self.solution.x;
        let from = self.workspace.x();
        for &a in self.workspace.support() {
            x[a] = from[a];
            self.x_nonzero.push(a);
        }
        super::clean_at(x, self.x_nonzero.iter().copied())
    }

    /// The rows with x_a > 0 of the last solve (a warm start for the next).
    pub fn support(&self) -> &[usize] {
        &self.support
    }

    /// Row-generation rounds of the last solve (0 for a saddle point).
    pub fn rounds(&self) -> usize {
        self.rounds
    }
}

/// One pass over G: (min, max, Σ e·0) with independent lanes (short
/// dependency chains); the sum is NaN if any entry is not finite.
fn range_pass(flat: &[f64]) -> (f64, f64, f64) {
    let (chunks, rest) = flat.as_chunks::<4>();
    let mut lo = [f64::INFINITY; 4];
    let mut hi = [f64::NEG_INFINITY; 4];
    let mut poison = [0.0; 4];
    // Plain comparisons (not f64::min/max): a NaN is caught by `poison`.
    for c in chunks {
        for k in 0..4 {
            let e = c[k];
            poison[k] += e * 0.0;
            lo[k] = if e < lo[k] { e } else { lo[k] };
            hi[k] = if e > hi[k] { e } else { hi[k] };
        }
    }
    for &e in rest {
        poison[0] += e * 0.0;
        lo[0] = if e < lo[0] { e } else { lo[0] };
        hi[0] = if e > hi[0] { e } else { hi[0] };
    }
    let lo = lo
        .iter()
        .fold(f64::INFINITY, |m, &v| if v < m { v } else { m });
    let hi = hi
        .iter()
        .fold(f64::NEG_INFINITY, |m, &v| if v > m { v } else { m });
    (lo, hi, poison.iter().sum())
}

/// One pass over G: the range, Σ e·0 (NaN if any entry is not finite), the
/// first row with the largest minimum and the first column with the
/// smallest maximum, each with that value.
#[allow(clippy::type_complexity)]
fn saddle_pass<const N: usize>(grid: &[[f64; N]]) -> (f64, f64, f64, (usize, f64), (usize, f64)) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut col_max = [f64::NEG_INFINITY; N];
    let mut best_row = (0, f64::NEG_INFINITY);
    let mut poison = [0.0; N];
    // Plain comparisons (not f64::min/max, whose NaN rules cost a branch
    // each): a NaN entry is caught by `poison`.
    for (a, row) in grid.iter().enumerate() {
        let (mut row_min, mut row_max) = (row[0], row[0]);
        for (b, &e) in row.iter().enumerate() {
            poison[b] += e * 0.0;
            row_min = if e < row_min { e } else { row_min };
            row_max = if e > row_max { e } else { row_max };
            col_max[b] = if e > col_max[b] { e } else { col_max[b] };
        }
        lo = if row_min < lo { row_min } else { lo };
        hi = if row_max > hi { row_max } else { hi };
        if row_min > best_row.1 {
            best_row = (a, row_min);
        }
    }
    let mut best_col = (0, f64::INFINITY);
    for (b, &m) in col_max.iter().enumerate() {
        if m < best_col.1 {
            best_col = (b, m);
        }
    }
    (lo, hi, poison.iter().sum(), best_row, best_col)
}
