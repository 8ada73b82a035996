//! Native exact solver for matrix games with few columns (at most
//! [`MAX_COLS`]): a primal simplex with column generation, std only.
//! The double-double arithmetic is in `dd`, the passes over the whole
//! matrix in `scan`, the unit tests in `tests`.
//!
//! # The LP
//!
//! G is M×N (rows a: Red, the maximiser; columns b: Blue, the minimiser) with
//! every entry finite and positive (the caller maps payoffs to [1, 2]), so
//! val G > 0. With u = x / val G and q = y / val G the game is the dual pair
//!
//! ```text
//!     (R)  minimise  Σ_a u_a   subject to  Σ_a G_ab u_a − t_b = 1  (every column b),  u, t ≥ 0
//!     (B)  maximise  Σ_b q_b   subject to  Σ_b G_ab q_b ≤ 1        (every row a),     q ≥ 0
//! ```
//!
//! with common optimum Σu = Σq = 1 / val G; then x = u / Σu and y = q / Σq.
//! (R) has N equality rows whatever M is, so a basis holds N of the M + N
//! variables u_a, t_b, B is N×N, and the simplex multipliers of (R) are
//! Blue's q = c_Bᵀ B⁻¹. The reduced costs are d(u_a) = 1 − (G q)_a and
//! d(t_b) = q_b, so (R) is optimal exactly when q is feasible for (B).
//!
//! # The algorithm
//!
//! 1. Scale. Work with G' = G / g_max, g_max the largest entry of the rows
//!    read first (all of G cold, the warm rows warm), so that the
//!    tolerances are relative to the payoffs.
//! 2. Start. Take a row a₀ maximising min_b G_a₀b (over the warm rows if
//!    any). The basis {u_a₀} ∪ {t_b : b ≠ b₀}, b₀ the first column
//!    minimising G_a₀b, is feasible (u_a₀ = 1 / G'_a₀b₀, t_b = G'_a₀b /
//!    G'_a₀b₀ − 1 ≥ 0), so there is no phase 1.
//! 3. Active set. Cold, R = {a₀}, each column's best row argmax_a G_ab
//!    (Red's reply to pure b) and the best row against uniform y; one pass
//!    over G finds them and validates every entry. Warm, R = the warm rows,
//!    and the first scan validates G. Only the columns u_a, a ∈ R, and the
//!    t_b are priced in step 4.
//! 4. Restricted solve. Primal simplex on (R) over those columns: entering
//!    variable by the rule below, ratio test on α = B⁻¹·column, product-form
//!    update of B⁻¹, of xb = B⁻¹·1 and of q. B⁻¹, xb and q are kept in
//!    double-double arithmetic (see below); pricing is in f64 from q rounded.
//! 5. Scan. With q clamped to q ≥ 0, compute (G q)_a for every row. If some
//!    row a ∉ R has (G' q)_a > 1 + `SCAN_TOL` (its u_a would improve (R)),
//!    add the `ROWS_PER_COL`·N most violated such rows to R (ties to the
//!    lower index) and return to 4: the basis stays feasible, so the simplex
//!    resumes from it. Otherwise q is feasible for (B) and the basis is
//!    optimal for (R).
//! 6. Output. y = q / Σq; x_a = u_a / Σu over the basic u_a; the support is
//!    the rows with x_a > 0.
//! 7. Certificate. lower = min_b (xᵀG)_b ≤ val G ≤ upper = max_a (G y)_a (the
//!    maximum comes from the last scan). A gap above `CERT_TOL`·upper is an
//!    error; otherwise the value is the midpoint.
//!
//! # Pivoting rule and termination
//!
//! Dantzig's rule: the most negative reduced cost below −`PRICE_TOL`, ties
//! to the lowest index; the leaving variable has the smallest ratio
//! xb_i / α_i over α_i > 0, ties to the largest pivot. After
//! `DEGENERATE_LIMIT` consecutive degenerate pivots, or when a basis
//! recurs, the round switches to Bland's rule (entering: the lowest index
//! with a negative reduced cost; leaving: the lowest basic variable among
//! ratio ties), which cannot cycle, so every round takes finitely many
//! pivots. Every round but the last adds a row not yet in R, so there are at
//! most M rounds. `MAX_PIVOTS` and `MAX_ROUNDS` turn a failure of these
//! guarantees into an error instead of a hang.
//!
//! # Why double-double
//!
//! Rows that are nearly equal (payoffs agreeing to 1e-9, say) make bases
//! with cond(B) ≈ 1e9. In f64 their reduced costs and ratios are then
//! round-off: the simplex cycles, or pivots into an infeasible basis. In
//! double-double (unit round-off ≈ 1e-32, from error-free transformations
//! of f64 operations) the decisions that matter, the sign of a reduced cost
//! beyond `PRICE_TOL`, the smallest ratio and its ties, are those of exact
//! arithmetic for any basis with cond(B) up to about 1e12, so the argument
//! above holds. The O(N²) work per pivot is small next to the O(M·N) scan,
//! which stays in f64.
//!
//! # Who certifies what
//!
//! Step 5 is LP duality: a basis feasible for (R) whose multipliers are
//! feasible for (B) (to `SCAN_TOL`) is optimal, and proving it needs only the
//! scan, not the other M − |R| columns. Step 7 checks the returned x and y on
//! G itself, so a numerical failure is an error, never a wrong answer; the
//! caller re-certifies after cleaning x and y.
//!
//! # Determinism and memory
//!
//! No randomness, no threads, no FMA, fixed summation orders: the same input
//! gives the same bits on every call from any thread. All buffers live in
//! [`NativeWorkspace`] and only grow (`resize`) when a larger game arrives.

mod dd;
mod scan;
#[cfg(test)]
mod tests;

use dd::Dd;
use scan::{bad_entry, dot, is_positive_finite, scan, survey};

/// Largest number of columns the native solver accepts.
pub const MAX_COLS: usize = 8;

/// A variable improves (R) when its reduced cost is below −`PRICE_TOL`
/// (reduced costs are relative to 1 on the scaled matrix).
const PRICE_TOL: f64 = 1e-13;

/// A row outside R is violated when (G' q)_a > 1 + `SCAN_TOL`, q clamped to
/// q ≥ 0. The margin over `PRICE_TOL` keeps the scan from flagging rows that
/// the simplex, pricing with the unclamped q, would then not enter.
const SCAN_TOL: f64 = 2e-13;

/// A basic value or step below this (relative to 1) is zero: double-double
/// round-off on data of order 1.
const DD_ZERO: f64 = 1e-26;

/// Entries of B⁻¹·column at most this fraction of the largest are zero
/// (round-off even for cond(B) ≈ 1e12), never pivots.
const PIVOT_ZERO: f64 = 1e-18;

/// Consecutive degenerate pivots after which a round switches from
/// Dantzig's rule to Bland's.
const DEGENERATE_LIMIT: usize = 10;

/// Bases remembered to detect cycling.
const SEEN_BASES: usize = 32;

/// Pivots between two refactorisations of B⁻¹ (in double-double the
/// product-form update loses nothing measurable; this is hygiene).
const REFACTOR_EVERY: usize = 64;

/// Rows added to R per round, per column of the game.
const ROWS_PER_COL: usize = 4;

/// Pivot cap for one solve.
const MAX_PIVOTS: usize = 100_000;

/// Round (scan) cap for one solve.
const MAX_ROUNDS: usize = 1_000;

/// Largest accepted certificate gap, relative to the upper bound.
const CERT_TOL: f64 = 1e-9;

/// Reusable buffers for native solves; one per thread.
#[derive(Debug, Default, Clone)]
pub struct NativeWorkspace {
    /// Rows of the active set R in insertion order; variable N + k is u of
    /// `active[k]`, variable j < N is the surplus t_j.
    active: Vec<usize>,
    /// Scaled rows G'_a of R, |R|×N, row-major.
    active_g: Vec<f64>,
    /// `in_active[a]` ⇔ a ∈ R (of the current or last solve).
    in_active: Vec<bool>,
    /// Basic variable of each basis position.
    basis: [usize; MAX_COLS],
    /// B⁻¹ (N×N in the top-left corner), in double-double.
    binv: [[Dd; MAX_COLS]; MAX_COLS],
    /// Values of the basic variables, B⁻¹·1.
    xb: [Dd; MAX_COLS],
    /// Simplex multipliers c_Bᵀ B⁻¹ (Blue's q on the scaled matrix), and
    /// the same rounded to f64 for pricing.
    q: [Dd; MAX_COLS],
    q_f64: [f64; MAX_COLS],
    /// Signatures of recently visited bases (a ring), to detect cycling.
    seen: [u64; SEEN_BASES],
    seen_count: usize,
    /// Violated rows of the current scan, most violated first.
    candidates: Vec<(f64, usize)>,
    x: Vec<f64>,
    y: Vec<f64>,
    support: Vec<usize>,
    value: f64,
    rounds: usize,
}

impl NativeWorkspace {
    /// An empty workspace; its buffers grow on the first solves.
    pub fn new() -> Self {
        Self::default()
    }

    /// Solves the game `g` (row-major, `rows`×`cols`, entries finite and > 0).
    /// `warm`: optional row indices to seed the active set (out-of-range indices → Err).
    /// On Ok, `x()`, `y()`, `value()` and `support()` describe the solution.
    #[cfg(test)]
    pub fn solve(
        &mut self,
        g: &[f64],
        rows: usize,
        cols: usize,
        warm: Option<&[usize]>,
    ) -> Result<(), String> {
        self.solve_checked_input(g, rows, cols, warm, false)
    }

    /// [`solve`](Self::solve) for a matrix whose entries the caller has
    /// already checked to be finite and positive (the scaled copy of
    /// `NativeSolver`): a warm start then skips re-validating G in its first
    /// scan. The arithmetic, and so the result, is the same.
    pub(super) fn solve_validated(
        &mut self,
        g: &[f64],
        rows: usize,
        cols: usize,
        warm: Option<&[usize]>,
    ) -> Result<(), String> {
        self.solve_checked_input(g, rows, cols, warm, true)
    }

    fn solve_checked_input(
        &mut self,
        g: &[f64],
        rows: usize,
        cols: usize,
        warm: Option<&[usize]>,
        validated: bool,
    ) -> Result<(), String> {
        // x is kept all-zero outside the support, so clearing the old
        // support resets it without touching every row.
        for &a in &self.support {
            if let Some(xa) = self.x.get_mut(a) {
                *xa = 0.0;
            }
        }
        self.support.clear();
        self.y.clear();
        self.value = f64::NAN;
        self.rounds = 0;
        // The previous active set is left in place until now (tests inspect
        // the final basis); its rows are unmarked by index.
        for &a in &self.active {
            self.in_active[a] = false;
        }
        self.active.clear();
        self.active_g.clear();
        check_shape(g.len(), rows, cols)?;
        self.x.resize(rows, 0.0);
        self.y.resize(cols, 0.0);
        if self.in_active.len() < rows {
            self.in_active.resize(rows, false);
        }
        let result = match cols {
            1 => self.solve_n::<1>(g, warm, validated),
            2 => self.solve_n::<2>(g, warm, validated),
            3 => self.solve_n::<3>(g, warm, validated),
            4 => self.solve_n::<4>(g, warm, validated),
            5 => self.solve_n::<5>(g, warm, validated),
            6 => self.solve_n::<6>(g, warm, validated),
            7 => self.solve_n::<7>(g, warm, validated),
            _ => self.solve_n::<8>(g, warm, validated),
        };
        if result.is_err() {
            for &a in &self.support {
                self.x[a] = 0.0;
            }
            self.support.clear();
            self.y.fill(0.0);
            self.value = f64::NAN;
        }
        result
    }

    /// Red's maximin strategy (length rows).
    pub fn x(&self) -> &[f64] {
        &self.x
    }

    /// Blue's minimax strategy (length cols).
    pub fn y(&self) -> &[f64] {
        &self.y
    }

    /// val G, the midpoint of the certified bounds (the crate reads the
    /// value certified on the unscaled game from `NativeSolver`).
    #[cfg(test)]
    pub fn value(&self) -> f64 {
        self.value
    }

    /// Rows with x_a > 0, increasing (what to pass as `warm` next time).
    pub fn support(&self) -> &[usize] {
        &self.support
    }

    /// Row-generation rounds (full scans) of the last solve.
    pub fn rounds(&self) -> usize {
        self.rounds
    }

    /// Steps 1–7 of the module docs for a game with N columns.
    fn solve_n<const N: usize>(
        &mut self,
        g: &[f64],
        warm: Option<&[usize]>,
        validated: bool,
    ) -> Result<(), String> {
        let (grid, _) = g.as_chunks::<N>();
        let rows = grid.len();
        let warm = warm.filter(|w| !w.is_empty());

        // Steps 1 and 3: scale, start row a₀ (first in R) and the first
        // active set. Without a warm start one survey pass validates G and
        // finds the cold-start rows; with one, only the warm rows are checked
        // now and the first scan validates the rest.
        let (scale, mut all_checked) = match warm {
            Some(warm) => {
                let mut start = 0;
                let mut start_min = f64::NEG_INFINITY;
                let mut g_max = 0.0f64;
                for &a in warm {
                    let Some(row) = grid.get(a) else {
                        return Err(format!(
                            "warm-start row {a} is out of range for a {rows}×{N} game"
                        ));
                    };
                    if let Some(b) = row.iter().position(|&v| !is_positive_finite(v)) {
                        return Err(bad_entry(row[b], a, b, rows, N));
                    }
                    let row_min = row.iter().fold(f64::INFINITY, |m, &v| m.min(v));
                    if row_min > start_min {
                        start_min = row_min;
                        start = a;
                    }
                    g_max = row.iter().fold(g_max, |m, &v| m.max(v));
                }
                let scale = 1.0 / g_max;
                self.push_active(start, &grid[start], scale);
                for &a in warm {
                    self.push_active(a, &grid[a], scale);
                }
                (scale, validated)
            }
            None => {
                let survey = survey(grid).map_err(|(a, b)| bad_entry(grid[a][b], a, b, rows, N))?;
                let scale = 1.0 / survey.g_max;
                self.push_active(survey.maximin_row, &grid[survey.maximin_row], scale);
                for &a in &survey.col_best[..N] {
                    self.push_active(a, &grid[a], scale);
                }
                self.push_active(survey.sum_best, &grid[survey.sum_best], scale);
                (scale, true)
            }
        };
        if !(scale.is_finite() && scale > 0.0) {
            return Err(format!(
                "{rows}×{N} game: payoff scale {scale} is not usable"
            ));
        }
        self.set_start_basis::<N>();

        let cap = ROWS_PER_COL * N;
        self.candidates.reserve(cap);
        let mut pivots = 0;
        loop {
            self.rounds += 1;
            if self.rounds > MAX_ROUNDS {
                return Err(format!(
                    "{rows}×{N} game: no optimum after {MAX_ROUNDS} row-generation rounds"
                ));
            }
            // Step 4.
            self.optimise_restricted::<N>(&mut pivots)?;
            // Step 5: scan with the clamped, unscaled multipliers.
            let q: [f64; N] = std::array::from_fn(|b| self.q_f64[b].max(0.0) * scale);
            let scanned = if all_checked {
                scan::<N, false>(
                    grid,
                    &q,
                    &self.in_active,
                    1.0 + SCAN_TOL,
                    cap,
                    &mut self.candidates,
                )
            } else {
                scan::<N, true>(
                    grid,
                    &q,
                    &self.in_active,
                    1.0 + SCAN_TOL,
                    cap,
                    &mut self.candidates,
                )
            };
            let max_gq = scanned.map_err(|(a, b)| bad_entry(grid[a][b], a, b, rows, N))?;
            all_checked = true;
            if self.candidates.is_empty() {
                return self.finish::<N>(grid, &q, max_gq);
            }
            for i in 0..self.candidates.len() {
                let a = self.candidates[i].1;
                self.push_active(a, &grid[a], scale);
            }
        }
    }

    /// Adds row `a` to R unless it is there already.
    fn push_active(&mut self, a: usize, row: &[f64], scale: f64) {
        if !self.in_active[a] {
            self.in_active[a] = true;
            self.active.push(a);
            self.active_g.extend(row.iter().map(|&v| v * scale));
        }
    }

    /// Step 2: the basis {u_a₀} ∪ {t_b : b ≠ b₀} with a₀ = active[0] and b₀
    /// its first smallest entry, and its inverse in closed form: B z = v
    /// gives z_b₀ = v_b₀ / g_b₀ and z_b = (g_b / g_b₀) v_b₀ − v_b (g = G'_a₀).
    fn set_start_basis<const N: usize>(&mut self) {
        let g: [f64; N] = std::array::from_fn(|b| self.active_g[b]);
        let mut b0 = 0;
        for b in 1..N {
            if g[b] < g[b0] {
                b0 = b;
            }
        }
        let inv_g0 = Dd::ONE / Dd::from(g[b0]);
        for (i, &gi) in g.iter().enumerate() {
            self.basis[i] = if i == b0 { N } else { i };
            self.binv[i] = [Dd::ZERO; MAX_COLS];
            if i == b0 {
                self.binv[i][b0] = inv_g0;
            } else {
                self.binv[i][b0] = inv_g0.mul_f64(gi);
                self.binv[i][i] = -Dd::ONE;
            }
        }
        self.update_values::<N>();
    }

    /// Step 4: primal simplex on (R) restricted to the columns of R, from the
    /// current (feasible) basis to optimality.
    fn optimise_restricted<const N: usize>(&mut self, pivots: &mut usize) -> Result<(), String> {
        let mut bland = false;
        let mut degenerate_run = 0;
        let mut since_refactor = 0;
        self.seen_count = 0;
        while let Some(entering) = self.price::<N>(bland) {
            *pivots += 1;
            if *pivots > MAX_PIVOTS {
                return Err(format!(
                    "{}-row active set, {N} columns: no optimum after {MAX_PIVOTS} simplex pivots",
                    self.active.len()
                ));
            }
            let alpha = self.entering_column::<N>(entering);
            let leaving = self.ratio_test::<N>(&alpha, bland).ok_or_else(|| {
                format!(
                    "{}-row active set, {N} columns: the restricted LP looks unbounded \
                     (numerical failure)",
                    self.active.len()
                )
            })?;
            let step = self.pivot::<N>(entering, leaving, &alpha);
            since_refactor += 1;
            if since_refactor >= REFACTOR_EVERY {
                self.refactor::<N>()?;
                since_refactor = 0;
            }
            if step <= DD_ZERO {
                degenerate_run += 1;
                bland |= degenerate_run >= DEGENERATE_LIMIT;
            } else {
                degenerate_run = 0;
            }
            // Dantzig's rule may cycle through degenerate bases, so a basis
            // recurring under it switches to Bland's rule; under Bland's rule
            // (which cannot cycle with exact decisions) it is a failure.
            if self.revisits_basis::<N>() {
                if bland {
                    return Err(format!(
                        "{}-row active set, {N} columns: the simplex cycles (numerical failure)",
                        self.active.len()
                    ));
                }
                bland = true;
                self.seen_count = 0;
            }
        }
        Ok(())
    }

    /// Records the current basis; true if it was seen since the last reset.
    fn revisits_basis<const N: usize>(&mut self) -> bool {
        let signature = basis_signature(&self.basis[..N]);
        let remembered = self.seen_count.min(SEEN_BASES);
        if self.seen[..remembered].contains(&signature) {
            return true;
        }
        self.seen[self.seen_count % SEEN_BASES] = signature;
        self.seen_count += 1;
        false
    }

    /// The entering variable: most negative reduced cost below −PRICE_TOL,
    /// ties to the lowest index (Dantzig), or the lowest-index such variable
    /// (Bland); None when the basis is optimal on R. Priced in f64 from the
    /// rounded q, whose error (~1e-16) is far below PRICE_TOL.
    fn price<const N: usize>(&self, bland: bool) -> Option<usize> {
        let q: [f64; N] = std::array::from_fn(|b| self.q_f64[b]);
        let mut best = None;
        let mut best_d = -PRICE_TOL;
        for (j, &d) in q.iter().enumerate() {
            if d < best_d && !self.is_basic::<N>(j) {
                if bland {
                    return Some(j);
                }
                best_d = d;
                best = Some(j);
            }
        }
        let (rows, _) = self.active_g.as_chunks::<N>();
        for (k, row) in rows.iter().enumerate() {
            let d = 1.0 - dot(row, &q);
            if d < best_d && !self.is_basic::<N>(N + k) {
                if bland {
                    return Some(N + k);
                }
                best_d = d;
                best = Some(N + k);
            }
        }
        best
    }

    /// The leaving basis position for entering column B⁻¹a = `alpha`: the
    /// smallest ratio xb_i / alpha_i over alpha_i > 0; among ties (ratios
    /// equal to f64 precision) the largest pivot (Dantzig; stability) or the
    /// lowest basic variable (Bland).
    fn ratio_test<const N: usize>(&self, alpha: &[Dd; N], bland: bool) -> Option<usize> {
        let largest = alpha.iter().fold(1.0f64, |m, a| m.max(a.hi.abs()));
        // None for entries that are not pivots (zero to round-off, or negative).
        let ratios: [Option<Dd>; N] = std::array::from_fn(|i| {
            (alpha[i].hi > PIVOT_ZERO * largest).then(|| {
                // A basic value at round-off level is zero.
                let v = self.xb[i];
                if v.hi > DD_ZERO {
                    v / alpha[i]
                } else {
                    Dd::ZERO
                }
            })
        });
        let min_ratio = ratios.iter().flatten().fold(None, |m: Option<Dd>, &r| {
            Some(m.map_or(r, |m| if r < m { r } else { m }))
        })?;
        let mut leaving: Option<usize> = None;
        for (i, ratio) in ratios.iter().enumerate() {
            if ratio.is_some_and(|r| r.hi <= min_ratio.hi) {
                let better = match leaving {
                    None => true,
                    Some(r) if bland => self.basis[i] < self.basis[r],
                    Some(r) => alpha[i] > alpha[r],
                };
                if better {
                    leaving = Some(i);
                }
            }
        }
        leaving
    }

    /// B⁻¹·a for the column a of variable `var` (for a surplus t_j, a = −e_j
    /// and this is minus column j of B⁻¹).
    fn entering_column<const N: usize>(&self, var: usize) -> [Dd; N] {
        if var < N {
            std::array::from_fn(|i| -self.binv[i][var])
        } else {
            let column = self.column::<N>(var);
            std::array::from_fn(|i| {
                (0..N).fold(Dd::ZERO, |s, j| s + self.binv[i][j].mul_f64(column[j]))
            })
        }
    }

    /// Replaces basis position `r` by `entering`, with product-form updates
    /// of B⁻¹, xb (xb_i −= θ alpha_i, θ = xb_r / alpha_r) and q (q += (d_e /
    /// alpha_r) ρ_r, ρ_r the old row r of B⁻¹, d_e the entering reduced
    /// cost); returns θ.
    fn pivot<const N: usize>(&mut self, entering: usize, r: usize, alpha: &[Dd; N]) -> f64 {
        let column = self.column::<N>(entering);
        let cost = if entering >= N { Dd::ONE } else { Dd::ZERO };
        let reduced = (0..N).fold(cost, |s, j| s - self.q[j].mul_f64(column[j]));
        let inv_pivot = Dd::ONE / alpha[r];
        let old_row: [Dd; N] = std::array::from_fn(|j| self.binv[r][j]);
        let shift = reduced * inv_pivot;
        for (qj, &p) in self.q.iter_mut().zip(&old_row) {
            *qj = *qj + shift * p;
        }
        // As in the ratio test, a basic value at round-off level is zero.
        let leaving_value = if self.xb[r].hi > DD_ZERO {
            self.xb[r]
        } else {
            Dd::ZERO
        };
        let step = leaving_value * inv_pivot;
        for (i, (xb, &a)) in self.xb.iter_mut().zip(alpha).enumerate() {
            *xb = if i == r { step } else { *xb - step * a };
        }
        let pivot_row: [Dd; N] = std::array::from_fn(|j| old_row[j] * inv_pivot);
        for (i, (row, &f)) in self.binv.iter_mut().zip(alpha).enumerate() {
            if i == r {
                row[..N].copy_from_slice(&pivot_row);
            } else if f.hi != 0.0 {
                for (v, &p) in row.iter_mut().zip(&pivot_row) {
                    *v = *v - f * p;
                }
            }
        }
        self.basis[r] = entering;
        for (qf, qd) in self.q_f64.iter_mut().zip(&self.q) {
            *qf = qd.hi;
        }
        step.hi
    }

    /// Recomputes B⁻¹ from the basis columns (Gauss–Jordan with partial
    /// pivoting, in double-double), then xb and q.
    fn refactor<const N: usize>(&mut self) -> Result<(), String> {
        let mut b_mat = [[Dd::ZERO; N]; N];
        for (i, &var) in self.basis[..N].iter().enumerate() {
            let column = self.column::<N>(var);
            for (row, &v) in b_mat.iter_mut().zip(&column) {
                row[i] = Dd::from(v);
            }
        }
        let mut inv = [[Dd::ZERO; N]; N];
        for (i, row) in inv.iter_mut().enumerate() {
            row[i] = Dd::ONE;
        }
        for c in 0..N {
            let mut p = c;
            for r in c + 1..N {
                if b_mat[r][c].hi.abs() > b_mat[p][c].hi.abs() {
                    p = r;
                }
            }
            // Written so that a NaN pivot also counts as singular.
            let usable = b_mat[p][c].hi.abs() > 0.0;
            if !usable {
                return Err(format!(
                    "{}-row active set, {N} columns: singular simplex basis (numerical failure)",
                    self.active.len()
                ));
            }
            b_mat.swap(c, p);
            inv.swap(c, p);
            let pivot = b_mat[c][c];
            for j in 0..N {
                b_mat[c][j] = b_mat[c][j] / pivot;
                inv[c][j] = inv[c][j] / pivot;
            }
            for r in 0..N {
                let f = b_mat[r][c];
                if r != c && f.hi != 0.0 {
                    for j in 0..N {
                        b_mat[r][j] = b_mat[r][j] - f * b_mat[c][j];
                        inv[r][j] = inv[r][j] - f * inv[c][j];
                    }
                }
            }
        }
        for (i, row) in inv.iter().enumerate() {
            self.binv[i][..N].copy_from_slice(row);
        }
        self.update_values::<N>();
        Ok(())
    }

    /// xb = B⁻¹·1 and q = c_Bᵀ B⁻¹ (c = 1 on u variables, 0 on surpluses).
    fn update_values<const N: usize>(&mut self) {
        let mut q = [Dd::ZERO; MAX_COLS];
        for (i, row) in self.binv[..N].iter().enumerate() {
            self.xb[i] = row[..N].iter().fold(Dd::ZERO, |s, &v| s + v);
            if self.basis[i] >= N {
                for (qj, &v) in q.iter_mut().zip(&row[..N]) {
                    *qj = *qj + v;
                }
            }
        }
        self.q = q;
        for (qf, qd) in self.q_f64.iter_mut().zip(&self.q) {
            *qf = qd.hi;
        }
    }

    /// Column of variable `var` in (R): −e_j for surplus t_j, G'_a for u_a.
    fn column<const N: usize>(&self, var: usize) -> [f64; N] {
        let mut column = [0.0; N];
        if var < N {
            column[var] = -1.0;
        } else {
            let k = (var - N) * N;
            column.copy_from_slice(&self.active_g[k..k + N]);
        }
        column
    }

    fn is_basic<const N: usize>(&self, var: usize) -> bool {
        self.basis[..N].contains(&var)
    }

    /// Steps 6–7: strategies from the optimal basis, and their certificate.
    /// `q` is the clamped unscaled q of the last scan, `max_gq` = max_a (G q)_a.
    fn finish<const N: usize>(
        &mut self,
        grid: &[[f64; N]],
        q: &[f64; N],
        max_gq: f64,
    ) -> Result<(), String> {
        let rows = grid.len();
        let sum_q: f64 = q.iter().sum();
        // Basic u at round-off level are zero, as in the ratio test.
        let u = |i: usize| {
            let v = self.xb[i].hi;
            if self.basis[i] >= N && v > DD_ZERO {
                v
            } else {
                0.0
            }
        };
        let sum_u = (0..N).fold(0.0, |s, i| s + u(i));
        if !(sum_q > 0.0 && sum_q.is_finite() && sum_u > 0.0 && sum_u.is_finite()) {
            return Err(format!(
                "{rows}×{N} game: degenerate optimum (Σq = {sum_q}, Σu = {sum_u})"
            ));
        }
        for (yb, &qb) in self.y.iter_mut().zip(q) {
            *yb = qb / sum_q;
        }
        for i in 0..N {
            let ui = u(i);
            if ui > 0.0 {
                let a = self.active[self.basis[i] - N];
                self.x[a] = ui / sum_u;
                self.support.push(a);
            }
        }
        self.support.sort_unstable();
        let upper = max_gq / sum_q;
        let lower = (0..N)
            .map(|b| (self.support.iter()).fold(0.0, |s, &a| s + self.x[a] * grid[a][b]))
            .fold(f64::INFINITY, f64::min);
        // Written so that a NaN or infinite bound also fails.
        let certified = lower.is_finite() && upper.is_finite() && upper - lower <= CERT_TOL * upper;
        if !certified {
            return Err(format!(
                "{rows}×{N} game: certificate gap {:.3e} (lower {lower}, upper {upper}) \
                 exceeds the tolerance (numerical failure)",
                upper - lower
            ));
        }
        // Not (lower + upper) / 2, which overflows for payoffs near f64::MAX.
        self.value = lower + 0.5 * (upper - lower);
        Ok(())
    }
}

/// Refuses shapes the solver does not take.
fn check_shape(len: usize, rows: usize, cols: usize) -> Result<(), String> {
    if rows == 0 || cols == 0 {
        return Err(format!(
            "{rows}×{cols} game: the native solver needs a non-empty matrix"
        ));
    }
    if cols > MAX_COLS {
        return Err(format!(
            "{rows}×{cols} game: the native solver takes at most {MAX_COLS} columns"
        ));
    }
    if rows.checked_mul(cols) != Some(len) {
        return Err(format!(
            "{rows}×{cols} game: the matrix has {len} entries, expected rows·cols"
        ));
    }
    Ok(())
}

/// Order-independent hash of a basis (the set of its variables).
fn basis_signature(basis: &[usize]) -> u64 {
    basis.iter().fold(0u64, |h, &var| {
        // SplitMix64 finaliser of the variable index, summed.
        let mut z = (var as u64).wrapping_add(0x9E37_79B9_7F4A_7C15);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        h.wrapping_add(z ^ (z >> 31))
    })
}
