//! Native exact solver for matrix games with few columns (at most
//! [`MAX_COLS`]): a primal simplex with column generation, std only.
//! (The file runs past 700 lines because the solver's unit tests, with an
//! independent brute-force solver, live beside it.)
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

/// A double-double number hi + lo with |lo| ≤ ulp(hi)/2: about 106 bits of
/// significand, from error-free transformations of f64 operations
/// (Dekker; Knuth; the QD library's algorithms). Deterministic, no FMA.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Dd {
    hi: f64,
    lo: f64,
}

impl Dd {
    const ZERO: Dd = Dd { hi: 0.0, lo: 0.0 };
    const ONE: Dd = Dd { hi: 1.0, lo: 0.0 };

    fn from(v: f64) -> Dd {
        Dd { hi: v, lo: 0.0 }
    }

    fn normalised(hi: f64, lo: f64) -> Dd {
        let (hi, lo) = quick_two_sum(hi, lo);
        Dd { hi, lo }
    }

    /// self · b for an f64 b (cheaper than a full product).
    fn mul_f64(self, b: f64) -> Dd {
        let (p, e) = two_prod(self.hi, b);
        Dd::normalised(p, e + self.lo * b)
    }
}

impl std::ops::Add for Dd {
    type Output = Dd;
    fn add(self, b: Dd) -> Dd {
        let (s, e) = two_sum(self.hi, b.hi);
        let (t, f) = two_sum(self.lo, b.lo);
        let (s, e) = quick_two_sum(s, e + t);
        Dd::normalised(s, e + f)
    }
}

impl std::ops::Neg for Dd {
    type Output = Dd;
    fn neg(self) -> Dd {
        Dd {
            hi: -self.hi,
            lo: -self.lo,
        }
    }
}

impl std::ops::Sub for Dd {
    type Output = Dd;
    fn sub(self, b: Dd) -> Dd {
        self + -b
    }
}

impl std::ops::Mul for Dd {
    type Output = Dd;
    fn mul(self, b: Dd) -> Dd {
        let (p, e) = two_prod(self.hi, b.hi);
        Dd::normalised(p, e + (self.hi * b.lo + self.lo * b.hi))
    }
}

impl std::ops::Div for Dd {
    type Output = Dd;
    fn div(self, b: Dd) -> Dd {
        // Three f64 quotient digits, each from the exact remainder.
        let q1 = self.hi / b.hi;
        let r = self - b.mul_f64(q1);
        let q2 = r.hi / b.hi;
        let r = r - b.mul_f64(q2);
        let q3 = r.hi / b.hi;
        Dd::normalised(q1, q2) + Dd::from(q3)
    }
}

impl PartialOrd for Dd {
    /// Normalised values compare lexicographically.
    fn partial_cmp(&self, other: &Dd) -> Option<std::cmp::Ordering> {
        match self.hi.partial_cmp(&other.hi) {
            Some(std::cmp::Ordering::Equal) => self.lo.partial_cmp(&other.lo),
            ordering => ordering,
        }
    }
}

/// a + b = s + e exactly (Knuth).
fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bb = s - a;
    (s, (a - (s - bb)) + (b - bb))
}

/// a + b = s + e exactly, given |a| ≥ |b| (Dekker).
fn quick_two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    (s, b - (s - a))
}

/// a·b = p + e exactly (Dekker, with Veltkamp splitting).
fn two_prod(a: f64, b: f64) -> (f64, f64) {
    let p = a * b;
    let (ah, al) = split(a);
    let (bh, bl) = split(b);
    (p, ((ah * bh - p) + ah * bl + al * bh) + al * bl)
}

/// a = h + l with h holding the upper 26 bits of the significand.
fn split(a: f64) -> (f64, f64) {
    let c = 134_217_729.0 * a; // 2^27 + 1
    let h = c - (c - a);
    (h, a - h)
}

/// Σ_i a_i b_i, summed left to right.
#[inline(always)]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).fold(0.0, |s, (&x, &y)| s + x * y)
}

fn is_positive_finite(v: f64) -> bool {
    v > 0.0 && v <= f64::MAX
}

fn bad_entry(v: f64, a: usize, b: usize, rows: usize, cols: usize) -> String {
    format!(
        "{rows}×{cols} game: entry ({a}, {b}) (flat index {}) is {v}; the native solver needs \
         finite positive entries",
        a * cols + b
    )
}

/// What the cold-start pass over G learns (step 3).
struct Survey {
    /// A row maximising min_b G_ab (first one).
    maximin_row: usize,
    /// For each column b, a row maximising G_ab (first one).
    col_best: [usize; MAX_COLS],
    /// A row maximising Σ_b G_ab (first one).
    sum_best: usize,
    /// The largest entry.
    g_max: f64,
}

/// One pass over G: validates every entry (Err with its (row, column)) and
/// collects the cold-start rows.
fn survey<const N: usize>(grid: &[[f64; N]]) -> Result<Survey, (usize, usize)> {
    let mut survey = Survey {
        maximin_row: 0,
        col_best: [0; MAX_COLS],
        sum_best: 0,
        g_max: 0.0,
    };
    let mut min_entry = f64::INFINITY;
    let mut sums_finite = true;
    let mut maximin = f64::NEG_INFINITY;
    let mut col_max = [f64::NEG_INFINITY; N];
    let mut sum_max = f64::NEG_INFINITY;
    for (a, row) in grid.iter().enumerate() {
        // Selects rather than f64::min: one instruction each (NaN is caught
        // by the sum below instead).
        let mut row_min = f64::INFINITY;
        let mut row_sum = 0.0;
        for &v in row {
            row_min = if v < row_min { v } else { row_min };
            row_sum += v;
        }
        // Validation at the cost of a row, not of an entry: a NaN or
        // infinite entry makes the sum non-finite, a non-positive one the
        // minimum.
        min_entry = if row_min < min_entry {
            row_min
        } else {
            min_entry
        };
        sums_finite &= row_sum <= f64::MAX;
        if row_min > maximin {
            maximin = row_min;
            survey.maximin_row = a;
        }
        if row_sum > sum_max {
            sum_max = row_sum;
            survey.sum_best = a;
        }
        for (b, &v) in row.iter().enumerate() {
            if v > col_max[b] {
                col_max[b] = v;
                survey.col_best[b] = a;
            }
        }
    }
    if !(min_entry > 0.0 && sums_finite)
        && let Some(bad) = first_bad_entry(grid)
    {
        return Err(bad);
    }
    survey.g_max = col_max.iter().fold(0.0, |m, &v| m.max(v));
    Ok(survey)
}

/// (row, column) of the first entry that is not finite and positive.
fn first_bad_entry<const N: usize>(grid: &[[f64; N]]) -> Option<(usize, usize)> {
    grid.iter().enumerate().find_map(|(a, row)| {
        let b = row.iter().position(|&v| !is_positive_finite(v))?;
        Some((a, b))
    })
}

/// Step 5: (G q)_a for every row. Fills `candidates` with the (at most `cap`)
/// rows outside R with (G q)_a > `cut`, largest first, ties to the
/// lower index, and returns max_a (G q)_a. With `CHECK` it also validates G
/// (Err with the first bad entry), at little more than the cost of the scan.
fn scan<const N: usize, const CHECK: bool>(
    grid: &[[f64; N]],
    q: &[f64; N],
    in_active: &[bool],
    cut: f64,
    cap: usize,
    candidates: &mut Vec<(f64, usize)>,
) -> Result<f64, (usize, usize)> {
    candidates.clear();
    let mut floor = cut;
    let mut max_gq = f64::NEG_INFINITY;
    let mut col_min = [f64::INFINITY; N];
    let mut finite = true;
    for (a, row) in grid.iter().enumerate() {
        let v = dot(row, q);
        if CHECK {
            // q is finite and ≥ 0, so a NaN or infinite entry makes v NaN or
            // ±∞; −∞ and non-positive entries show in the column minima.
            for (m, &x) in col_min.iter_mut().zip(row) {
                *m = if x < *m { x } else { *m };
            }
            finite &= v <= f64::MAX;
        }
        max_gq = if v > max_gq { v } else { max_gq };
        if v > floor && !in_active[a] {
            let pos = candidates
                .iter()
                .position(|&(w, _)| w < v)
                .unwrap_or(candidates.len());
            if candidates.len() == cap {
                candidates.pop();
            }
            candidates.insert(pos, (v, a));
            // Once full, only rows beating the weakest candidate can enter.
            if candidates.len() == cap {
                floor = candidates[cap - 1].0;
            }
        }
    }
    // None below: only (G q)_a overflowed, and the entries are fine.
    if CHECK
        && !(finite && col_min.iter().all(|&m| m > 0.0))
        && let Some(bad) = first_bad_entry(grid)
    {
        return Err(bad);
    }
    Ok(max_gq)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// SplitMix64: a tiny deterministic generator for test games.
    struct SplitMix64(u64);

    impl SplitMix64 {
        fn next_u64(&mut self) -> u64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        }

        /// Uniform in [0, 1).
        fn unit(&mut self) -> f64 {
            (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
        }

        /// Uniform in 0..n.
        fn below(&mut self, n: usize) -> usize {
            (self.next_u64() % n as u64) as usize
        }
    }

    /// Entries uniform in [1, 2].
    fn uniform_game(rng: &mut SplitMix64, rows: usize, cols: usize) -> Vec<f64> {
        (0..rows * cols).map(|_| 1.0 + rng.unit()).collect()
    }

    /// Integer entries 1..=levels (many ties), with a share of rows copied
    /// from earlier rows (duplicates).
    fn degenerate_game(rng: &mut SplitMix64, rows: usize, cols: usize, levels: usize) -> Vec<f64> {
        let mut g = Vec::with_capacity(rows * cols);
        for a in 0..rows {
            if a > 0 && rng.below(3) == 0 {
                let src = rng.below(a);
                for b in 0..cols {
                    g.push(g[src * cols + b]);
                }
            } else {
                for _ in 0..cols {
                    g.push(1.0 + rng.below(levels) as f64);
                }
            }
        }
        g
    }

    /// Additive game like the UAV reward: rows are all tuples of per-unit
    /// choices, each contributing an integer vector over the columns, so
    /// many rows tie and optimal strategies are rarely unique.
    fn additive_game(rng: &mut SplitMix64, units: usize, choices: usize, cols: usize) -> Vec<f64> {
        let terms: Vec<f64> = (0..units * choices * cols)
            .map(|_| rng.below(4) as f64)
            .collect();
        let rows = choices.pow(units as u32);
        let mut g = vec![1.0; rows * cols];
        for a in 0..rows {
            let mut rest = a;
            for i in 0..units {
                let c = rest % choices;
                rest /= choices;
                for b in 0..cols {
                    g[a * cols + b] += terms[(i * choices + c) * cols + b];
                }
            }
        }
        g
    }

    /// Game with many optimal strategies: the first rows form a symmetric
    /// game, the others are convex combinations of pairs of them (ties), and
    /// the last column duplicates the first.
    fn many_optima_game(rng: &mut SplitMix64, base: usize, rows: usize) -> Vec<f64> {
        let cols = base + 1;
        let mut g = vec![0.0; rows * cols];
        for a in 0..base {
            for b in 0..base {
                // Cyclic skew-symmetric base: value 0 before the shift.
                let d = (b + base - a) % base;
                g[a * cols + b] = if d == 0 {
                    0.0
                } else if d % 2 == 1 {
                    -1.0
                } else {
                    1.0
                };
            }
        }
        for a in base..rows {
            let (i, j) = (rng.below(base), rng.below(base));
            for b in 0..base {
                g[a * cols + b] = 0.5 * (g[i * cols + b] + g[j * cols + b]);
            }
        }
        for a in 0..rows {
            g[a * cols + base] = g[a * cols];
        }
        g.iter_mut().for_each(|v| *v += 2.0);
        g
    }

    /// Entries 1 + (level + eps·noise) / 2 with iid levels in {0, 1, 2}: few
    /// distinct rows, so rows nearly equal to within eps abound and bases
    /// are ill-conditioned (cond ≈ 1 / eps).
    fn near_tie_game(rng: &mut SplitMix64, rows: usize, cols: usize, eps: f64) -> Vec<f64> {
        (0..rows * cols)
            .map(|_| 1.0 + 0.5 * (rng.below(3) as f64 + eps * rng.unit()))
            .collect()
    }

    /// (lower, upper) certificate of the workspace's strategies on g.
    fn certificate(ws: &NativeWorkspace, g: &[f64], rows: usize, cols: usize) -> (f64, f64) {
        let (x, y) = (ws.x(), ws.y());
        assert_eq!(x.len(), rows);
        assert_eq!(y.len(), cols);
        assert!(x.iter().chain(y).all(|&p| p >= 0.0 && p.is_finite()));
        assert!((x.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        assert!((y.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        let support: Vec<usize> = (0..rows).filter(|&a| x[a] > 0.0).collect();
        assert_eq!(support, ws.support());
        let lower = (0..cols)
            .map(|b| (0..rows).map(|a| x[a] * g[a * cols + b]).sum::<f64>())
            .fold(f64::INFINITY, f64::min);
        let upper = (0..rows)
            .map(|a| (0..cols).map(|b| g[a * cols + b] * y[b]).sum::<f64>())
            .fold(f64::NEG_INFINITY, f64::max);
        (lower, upper)
    }

    /// Solves cold, certifies to `tol`, re-solves warm from the support and
    /// checks the value agrees; returns the value.
    fn solve_checked(
        ws: &mut NativeWorkspace,
        g: &[f64],
        rows: usize,
        cols: usize,
        tol: f64,
    ) -> f64 {
        ws.solve(g, rows, cols, None).unwrap();
        let value = ws.value();
        let (lower, upper) = certificate(ws, g, rows, cols);
        assert!(
            (lower - value).abs() <= tol && (upper - value).abs() <= tol,
            "{rows}×{cols}: lower {lower} value {value} upper {upper}"
        );
        let support = ws.support().to_vec();
        ws.solve(g, rows, cols, Some(&support)).unwrap();
        assert!(
            (ws.value() - value).abs() <= 1e-12,
            "warm {} cold {value}",
            ws.value()
        );
        let (lower, upper) = certificate(ws, g, rows, cols);
        assert!((lower - value).abs() <= tol && (upper - value).abs() <= tol);
        value
    }

    /// Solves A z = rhs (n×n, row-major) by Gaussian elimination with
    /// partial pivoting; None when singular.
    fn gauss(mut a: Vec<f64>, mut rhs: Vec<f64>, n: usize) -> Option<Vec<f64>> {
        for c in 0..n {
            let p = (c..n).max_by(|&i, &j| a[i * n + c].abs().total_cmp(&a[j * n + c].abs()))?;
            if a[p * n + c].abs() < 1e-10 {
                return None;
            }
            for j in 0..n {
                a.swap(c * n + j, p * n + j);
            }
            rhs.swap(c, p);
            for r in c + 1..n {
                let f = a[r * n + c] / a[c * n + c];
                for j in c..n {
                    a[r * n + j] -= f * a[c * n + j];
                }
                rhs[r] -= f * rhs[c];
            }
        }
        let mut z = vec![0.0; n];
        for r in (0..n).rev() {
            let s: f64 = (r + 1..n).map(|j| a[r * n + j] * z[j]).sum();
            z[r] = (rhs[r] - s) / a[r * n + r];
        }
        Some(z)
    }

    /// Values of every equilibrium with square supports S×T whose
    /// indifference systems are nonsingular (Shapley–Snow: at least one
    /// exists), found by enumeration.
    fn brute_force_values(g: &[f64], rows: usize, cols: usize) -> Vec<f64> {
        let mut values = Vec::new();
        for s_mask in 1u32..(1 << rows) {
            let s: Vec<usize> = (0..rows).filter(|&a| s_mask >> a & 1 == 1).collect();
            for t_mask in 1u32..(1 << cols) {
                let t: Vec<usize> = (0..cols).filter(|&b| t_mask >> b & 1 == 1).collect();
                let k = s.len();
                if t.len() != k {
                    continue;
                }
                // x on S: Σ_a x_a G_ab − v = 0 (b ∈ T), Σ x = 1; unknowns (x, v).
                let n = k + 1;
                let mut ax = vec![0.0; n * n];
                let mut ay = vec![0.0; n * n];
                for (i, &b) in t.iter().enumerate() {
                    for (j, &a) in s.iter().enumerate() {
                        ax[i * n + j] = g[a * cols + b];
                        ay[j * n + i] = g[a * cols + b];
                    }
                    ax[i * n + k] = -1.0;
                    ay[i * n + k] = -1.0;
                }
                for j in 0..k {
                    ax[k * n + j] = 1.0;
                    ay[k * n + j] = 1.0;
                }
                let mut rhs = vec![0.0; n];
                rhs[k] = 1.0;
                let (Some(xs), Some(ys)) = (gauss(ax, rhs.clone(), n), gauss(ay, rhs, n)) else {
                    continue;
                };
                let (v, w) = (xs[k], ys[k]);
                if xs[..k].iter().chain(&ys[..k]).any(|&p| p < -1e-12) {
                    continue;
                }
                let red_ok = (0..cols).all(|b| {
                    let s_b: f64 = s.iter().zip(&xs).map(|(&a, &p)| p * g[a * cols + b]).sum();
                    s_b >= v - 1e-11
                });
                let blue_ok = (0..rows).all(|a| {
                    let s_a: f64 = t.iter().zip(&ys).map(|(&b, &p)| p * g[a * cols + b]).sum();
                    s_a <= w + 1e-11
                });
                if red_ok && blue_ok {
                    values.push(v);
                }
            }
        }
        values
    }

    #[test]
    fn rock_paper_scissors() {
        let g: Vec<f64> = [0.0, -1.0, 1.0, 1.0, 0.0, -1.0, -1.0, 1.0, 0.0]
            .iter()
            .map(|v| v + 2.0)
            .collect();
        let mut ws = NativeWorkspace::new();
        ws.solve(&g, 3, 3, None).unwrap();
        assert!((ws.value() - 2.0).abs() < 1e-14);
        for p in ws.x().iter().chain(ws.y()) {
            assert!((p - 1.0 / 3.0).abs() < 1e-14);
        }
        assert_eq!(ws.support(), &[0, 1, 2]);
    }

    #[test]
    fn biased_rock_paper_scissors() {
        let g: Vec<f64> = [0.0, -0.25, 0.5, 0.25, 0.0, -0.05, -0.5, 0.05, 0.0]
            .iter()
            .map(|v| v + 1.0)
            .collect();
        let mut ws = NativeWorkspace::new();
        ws.solve(&g, 3, 3, None).unwrap();
        let expected = [1.0 / 16.0, 10.0 / 16.0, 5.0 / 16.0];
        assert!((ws.value() - 1.0).abs() < 1e-14);
        for (p, e) in ws.x().iter().zip(&expected) {
            assert!((p - e).abs() < 1e-14, "x {:?}", ws.x());
        }
        for (p, e) in ws.y().iter().zip(&expected) {
            assert!((p - e).abs() < 1e-14, "y {:?}", ws.y());
        }
    }

    #[test]
    fn pure_saddle_point() {
        // Row 1 and column 2 form a saddle with value 3.
        let g = [1.0, 5.0, 2.0, 4.0, 6.0, 3.0, 2.0, 1.0, 1.5];
        let mut ws = NativeWorkspace::new();
        ws.solve(&g, 3, 3, None).unwrap();
        assert_eq!(ws.value(), 3.0);
        assert_eq!(ws.x(), &[0.0, 1.0, 0.0]);
        assert_eq!(ws.y(), &[0.0, 0.0, 1.0]);
        assert_eq!(ws.support(), &[1]);
    }

    #[test]
    fn single_row_and_single_column() {
        let mut ws = NativeWorkspace::new();
        ws.solve(&[3.0, 1.5, 2.0, 1.5], 1, 4, None).unwrap();
        assert_eq!(ws.value(), 1.5);
        assert_eq!(ws.x(), &[1.0]);
        assert_eq!(ws.y(), &[0.0, 1.0, 0.0, 0.0]);
        ws.solve(&[3.0, 1.5, 4.0, 4.0], 4, 1, None).unwrap();
        assert_eq!(ws.value(), 4.0);
        assert_eq!(ws.x(), &[0.0, 0.0, 1.0, 0.0]);
        assert_eq!(ws.y(), &[1.0]);
        ws.solve(&[2.5], 1, 1, None).unwrap();
        assert_eq!((ws.value(), ws.x(), ws.y()), (2.5, &[1.0][..], &[1.0][..]));
    }

    #[test]
    fn duplicate_and_dominated_rows() {
        let rps = [2.0, 1.0, 3.0, 3.0, 2.0, 1.0, 1.0, 3.0, 2.0];
        let mut g = Vec::new();
        // Each RPS row three times, then rows dominated by a mixture.
        for _ in 0..3 {
            g.extend_from_slice(&rps);
        }
        g.extend_from_slice(&[1.9, 1.9, 1.9, 1.0, 1.0, 1.0, 1.5, 1.2, 1.9]);
        let rows = g.len() / 3;
        let mut ws = NativeWorkspace::new();
        let value = solve_checked(&mut ws, &g, rows, 3, 1e-14);
        assert!((value - 2.0).abs() < 1e-14);
        for p in ws.y() {
            assert!((p - 1.0 / 3.0).abs() < 1e-14);
        }
        assert!(ws.support().iter().all(|&a| a < 9));
    }

    #[test]
    fn constant_and_tied_games() {
        let mut ws = NativeWorkspace::new();
        let g = vec![1.5; 20 * 4];
        assert_eq!(solve_checked(&mut ws, &g, 20, 4, 0.0), 1.5);
        // All columns equal: every y is optimal, value = max row entry.
        let g: Vec<f64> = (0..30)
            .flat_map(|a| [1.0 + (a % 7) as f64 / 7.0; 3])
            .collect();
        let value = solve_checked(&mut ws, &g, 30, 3, 1e-15);
        assert!((value - (1.0 + 6.0 / 7.0)).abs() < 1e-15);
    }

    #[test]
    fn bad_input_is_an_error() {
        let mut ws = NativeWorkspace::new();
        let g = [1.0; 6];
        assert!(ws.solve(&g, 0, 3, None).is_err());
        assert!(ws.solve(&g, 2, 0, None).is_err());
        assert!(ws.solve(&g, 2, 4, None).is_err());
        assert!(ws.solve(&g, usize::MAX, 2, None).is_err());
        let err = ws.solve(&vec![1.0; 3125 * 9], 3125, 9, None).unwrap_err();
        assert!(
            err.contains("3125×9") && err.contains("at most 8 columns"),
            "{err}"
        );
        for bad in [f64::NAN, f64::INFINITY, -1.0, 0.0, -0.0] {
            let mut h = g;
            h[4] = bad;
            let err = ws.solve(&h, 2, 3, None).unwrap_err();
            assert!(err.contains("(1, 1)"), "{err}");
            let err = ws.solve(&h, 2, 3, Some(&[0])).unwrap_err();
            assert!(err.contains("(1, 1)"), "{err}");
            assert!(ws.solve(&h, 2, 3, Some(&[1])).is_err());
        }
        assert!(
            ws.solve(&g, 2, 3, Some(&[2]))
                .unwrap_err()
                .contains("out of range")
        );
        // The workspace still works after errors.
        ws.solve(&g, 2, 3, Some(&[1, 1, 0])).unwrap();
        assert_eq!(ws.value(), 1.0);
    }

    #[test]
    fn brute_force_agrees_on_small_games() {
        let mut rng = SplitMix64(1);
        let mut ws = NativeWorkspace::new();
        let mut games = 0;
        for round in 0..3000 {
            let rows = 1 + rng.below(6);
            let cols = 1 + rng.below(4);
            let g = match round % 3 {
                0 => uniform_game(&mut rng, rows, cols),
                1 => degenerate_game(&mut rng, rows, cols, 3),
                _ => degenerate_game(&mut rng, rows, cols, 2),
            };
            let value = solve_checked(&mut ws, &g, rows, cols, 1e-12);
            let reference = brute_force_values(&g, rows, cols);
            assert!(!reference.is_empty(), "no equilibrium found for {g:?}");
            for v in reference {
                assert!(
                    (v - value).abs() < 1e-9,
                    "{rows}×{cols} {g:?}: {v} vs {value}"
                );
            }
            games += 1;
        }
        assert_eq!(games, 3000);
    }

    #[test]
    fn certificates_on_random_games() {
        let mut rng = SplitMix64(2);
        let mut ws = NativeWorkspace::new();
        for (rows, cols, count) in [(27, 3, 200), (256, 4, 100), (3125, 5, 20), (46656, 6, 3)] {
            for i in 0..count {
                let g = match i % 3 {
                    0 => uniform_game(&mut rng, rows, cols),
                    1 => degenerate_game(&mut rng, rows, cols, 4),
                    _ => degenerate_game(&mut rng, rows, cols, 2),
                };
                solve_checked(&mut ws, &g, rows, cols, 1e-10);
            }
        }
    }

    #[test]
    fn certificates_on_structured_games() {
        let mut rng = SplitMix64(3);
        let mut ws = NativeWorkspace::new();
        for (units, cols) in [(3, 3), (4, 4), (5, 5)] {
            for _ in 0..5 {
                let g = additive_game(&mut rng, units, cols, cols);
                let rows = g.len() / cols;
                solve_checked(&mut ws, &g, rows, cols, 1e-10);
            }
        }
        for base in [3, 5, 7] {
            for _ in 0..10 {
                let g = many_optima_game(&mut rng, base, 200);
                let value = solve_checked(&mut ws, &g, 200, base + 1, 1e-12);
                assert!((value - 2.0).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn nearly_equal_rows() {
        let mut rng = SplitMix64(5);
        let mut ws = NativeWorkspace::new();
        for eps in [1e-14, 1e-11, 1e-9, 1e-8, 1e-7, 1e-5] {
            for (rows, cols, count) in [(12, 3, 100), (200, 5, 40), (3125, 5, 4), (1000, 8, 4)] {
                for _ in 0..count {
                    let g = near_tie_game(&mut rng, rows, cols, eps);
                    solve_checked(&mut ws, &g, rows, cols, 1e-11);
                }
            }
        }
    }

    #[test]
    fn wide_payoff_range() {
        // Entries 10^[-3, 3]: the solver scales internally, and certifies
        // relative to the value.
        let mut rng = SplitMix64(6);
        let mut ws = NativeWorkspace::new();
        for (rows, cols) in [(30, 4), (300, 6), (40, 8)] {
            for _ in 0..30 {
                let g: Vec<f64> = (0..rows * cols)
                    .map(|_| 10f64.powf(6.0 * rng.unit() - 3.0))
                    .collect();
                ws.solve(&g, rows, cols, None).unwrap();
                let value = ws.value();
                let (lower, upper) = certificate(&ws, &g, rows, cols);
                assert!(upper - lower <= 1e-10 * value, "{lower} {value} {upper}");
            }
        }
    }

    #[test]
    fn product_form_updates_match_a_refactorisation() {
        // After a solve the final basis is still in the workspace: B⁻¹, xb
        // and q from the pivots' updates agree with a fresh factorisation.
        let mut rng = SplitMix64(7);
        let mut ws = NativeWorkspace::new();
        for eps in [1e-3, 1e-9] {
            for _ in 0..20 {
                let (rows, cols) = (500, 6);
                let g = near_tie_game(&mut rng, rows, cols, eps);
                ws.solve(&g, rows, cols, None).unwrap();
                let (xb, q) = (ws.xb, ws.q);
                ws.refactor::<6>().unwrap();
                for (updated, fresh) in xb.iter().zip(&ws.xb).chain(q.iter().zip(&ws.q)) {
                    let error = (*updated - *fresh).hi.abs();
                    assert!(
                        error <= 1e-18 * (1.0 + fresh.hi.abs()),
                        "{updated:?} {fresh:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn warm_start_matches_cold_and_is_deterministic() {
        let mut rng = SplitMix64(4);
        let (rows, cols) = (3125, 5);
        let g = uniform_game(&mut rng, rows, cols);
        let mut cold = NativeWorkspace::new();
        cold.solve(&g, rows, cols, None).unwrap();
        let mut again = NativeWorkspace::new();
        again.solve(&g, rows, cols, None).unwrap();
        assert_eq!(cold.value().to_bits(), again.value().to_bits());
        assert_eq!(cold.x(), again.x());
        assert_eq!(cold.y(), again.y());
        let mut warm = NativeWorkspace::new();
        warm.solve(&g, rows, cols, Some(cold.support())).unwrap();
        assert!((warm.value() - cold.value()).abs() <= 1e-12);
        assert_eq!(warm.support(), cold.support());
        assert_eq!(warm.rounds(), 1);
        // Warm from a perturbed game's support still gives the cold value.
        let h: Vec<f64> = g.iter().map(|v| v + 1e-3 * rng.unit()).collect();
        cold.solve(&h, rows, cols, None).unwrap();
        warm.solve(&h, rows, cols, Some(again.support())).unwrap();
        assert!((warm.value() - cold.value()).abs() <= 1e-12);
    }
}
