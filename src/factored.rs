//! The factored form (SPEC §1.8): the exact equilibrium without the joint
//! action space.
//!
//! Every stage game is G_ab = Σ_i c_t(i, a_i, b) + d_h(b). Blue has only N
//! actions, and against a mixed Blue y Red's best joint action decomposes:
//! each jammer takes argmax_k Σ_b y_b c_t(i, k, b) on its own, O(M·N²). So
//! a stage game is solved by *row generation* (double oracle with Blue's
//! side complete): solve the restricted game on a few joint rows R with an
//! LP backend, ask the oracle for Red's best row against the restricted y,
//! add it, repeat. It stops when Red's mixture over R and y certify each
//! other on the *whole* game:
//!
//!   lower = min_b Σ_r x_r G_rb  ≤  val G  ≤  upper = max_a (G y)_a,
//!
//! upper from the oracle, with the gap ≤ `CERTIFICATE_TOL`·(max G − min G),
//! the joint pipeline's tolerance. The reported value is the midpoint, Red's
//! strategy its per-jammer marginals (the product policy of the marginals
//! earns the same against every b, so it is minimax too), Blue's the
//! restricted y. Rows start from the support found at the same head one step
//! later, so most states need one or two rounds.
//!
//! Memory is O(T·M·N²) (the marginals), work O(rounds·(LP + M·N²)) per
//! state; the restricted games have at most a few times N rows.

use ndarray::{Array2, ArrayView2};
use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::game::{Game, State};
use crate::lp::{Backend, CERTIFICATE_TOL};

/// Most rounds of row generation per state before giving up (the oracle
/// adds a new joint row each round, and a basic solution needs ≤ N).
const MAX_ROUNDS_PER_COL: usize = 20;

/// Below this many jamming terms per step (M·N²), a step's N stage games
/// are solved on the calling thread.
const PARALLEL_MIN_WORK: usize = 300;

/// One solved stage game of the factored form.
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
}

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
    fn best_row(&self, y: &[f64]) -> (Vec<usize>, f64) {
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

/// max − min of `v`.
fn range(v: &[f64]) -> f64 {
    let (lo, hi) = v
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &e| {
            (lo.min(e), hi.max(e))
        });
    hi - lo
}

/// min_b Σ_r x_r G_rb: what Red's mixture x over the rows of G guarantees.
fn worst_column(x: &[f64], g: ArrayView2<f64>) -> f64 {
    g.columns()
        .into_iter()
        .map(|col| x.iter().zip(col).map(|(p, e)| p * e).sum::<f64>())
        .fold(f64::INFINITY, f64::min)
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
    let (m, n) = (game.m, game.n);
    let tol = CERTIFICATE_TOL * (c_spread + range(game.d));

    let mut rows: Vec<Vec<usize>> = Vec::new();
    for r in warm {
        if !rows.contains(r) {
            rows.push(r.clone());
        }
    }
    if rows.is_empty() {
        rows.push(game.best_row(&vec![1.0 / n as f64; n]).0);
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
        let (mut candidate, mut upper) = game.best_row(&sol.y);
        let mut known = rows.contains(&candidate);
        if known && upper - lower > tol && uses_dense(n, backend) {
            // The dense tableau was not accurate enough: the backend decides.
            sol = backend.solve(g.view())?;
            lower = worst_column(&sol.x, g);
            (candidate, upper) = game.best_row(&sol.y);
            known = rows.contains(&candidate);
        }
        let gap = upper - lower;
        if gap <= tol || known {
            if gap > tol {
                return Err(Error::Lp {
                    solver: backend.name(),
                    message: format!(
                        "{}: the best row against Blue's strategy is already in the restricted \
                         game but the certificate gap {gap:e} exceeds {tol:e}",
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
            });
        }
        let start = flat.len();
        flat.resize(start + n, 0.0);
        game.row_payoffs(&candidate, &mut flat[start..]);
        rows.push(candidate);
    }
    Err(Error::Lp {
        solver: backend.name(),
        message: format!(
            "{}: no certificate after {cap} rounds of row generation",
            where_()
        ),
    })
}

/// Solves the stage game of state (t, head) whose continuation values at
/// t + 1 are `next`, starting from the joint rows `warm` (may be empty).
fn solve_stage(
    game: &Game,
    backend: Backend,
    s: State,
    next: &[f64],
    warm: &[Vec<usize>],
    c_spread: f64,
) -> Result<StageSolution> {
    let d = game.continuation(s.head, next);
    let sep = Separable {
        m: game.red_count(),
        n: game.blue_count(),
        c: game.jam_step(s.t),
        d: &d,
    };
    let where_ = || format!("factored stage game at t = {}, h = {}", s.t, s.head);
    solve_separable(sep, c_spread, backend, warm, &where_)
}

/// A small dense matrix game (the restricted games, a few times N rows) by
/// a tableau simplex on Blue's side: with every entry scaled into [1, 2],
/// max Σ w s.t. A w ≤ 1, w ≥ 0 has the slack basis feasible at w = 0, its
/// optimum is 1/val, y = w/Σw, and Red's x is the normalised duals. `None`
/// if it does not finish (the caller then uses the LP backend). Its answer
/// needs no trust: the caller certifies x and y on the whole game.
fn dense_game(g: ArrayView2<f64>) -> Option<crate::lp::GameSolution> {
    let (rows, cols) = g.dim();
    let lo = g.fold(f64::INFINITY, |m, &e| m.min(e));
    let hi = g.fold(f64::NEG_INFINITY, |m, &e| m.max(e));
    let range = hi - lo;
    if range.is_nan() || range <= 0.0 {
        // A constant game: any strategies.
        let mut x = vec![0.0; rows];
        x[0] = 1.0;
        return Some(crate::lp::GameSolution {
            value: lo,
            x,
            y: vec![1.0 / cols as f64; cols],
        });
    }
    // Tableau: rows × (cols structural + rows slack + rhs); objective last.
    let width = cols + rows + 1;
    let mut tab = vec![0.0; (rows + 1) * width];
    for r in 0..rows {
        for b in 0..cols {
            tab[r * width + b] = 1.0 + (g[[r, b]] - lo) / range;
        }
        tab[r * width + cols + r] = 1.0;
        tab[r * width + width - 1] = 1.0;
    }
    // Reduced costs (maximise Σ w): stored negated, as z-row = −c.
    for b in 0..cols {
        tab[rows * width + b] = -1.0;
    }
    let mut basis: Vec<usize> = (cols..cols + rows).collect();
    let eps = 1e-12;
    for pivots in 0.. {
        if pivots > 50 * (rows + cols) {
            return None;
        }
        // Entering: the most negative z-row entry (Bland's rule, lowest
        // index, after many pivots, against cycling).
        let z = &tab[rows * width..rows * width + width - 1];
        let enter = if pivots < 10 * (rows + cols) {
            let (j, v) =
                z.iter().enumerate().fold(
                    (0, 0.0),
                    |best, (j, &v)| if v < best.1 { (j, v) } else { best },
                );
            (v < -eps).then_some(j)
        } else {
            z.iter().position(|&v| v < -eps)
        };
        let Some(enter) = enter else { break };
        // Leaving: the minimum ratio, ties to the lowest basic variable.
        let mut leave: Option<(usize, f64)> = None;
        for r in 0..rows {
            let a = tab[r * width + enter];
            if a > eps {
                let ratio = tab[r * width + width - 1] / a;
                let better = match leave {
                    None => true,
                    Some((l, best)) => {
                        ratio < best - 1e-15 || (ratio <= best + 1e-15 && basis[r] < basis[l])
                    }
                };
                if better {
                    leave = Some((r, ratio));
                }
            }
        }
        let (pr, _) = leave?; // unbounded cannot happen on a positive A
        let pivot = tab[pr * width + enter];
        for j in 0..width {
            tab[pr * width + j] /= pivot;
        }
        for r in 0..=rows {
            if r != pr {
                let f = tab[r * width + enter];
                if f != 0.0 {
                    for j in 0..width {
                        tab[r * width + j] -= f * tab[pr * width + j];
                    }
                }
            }
        }
        basis[pr] = enter;
    }
    let mut w = vec![0.0; cols];
    for (r, &v) in basis.iter().enumerate() {
        if v < cols {
            w[v] = tab[r * width + width - 1].max(0.0);
        }
    }
    let duals: Vec<f64> = (0..rows)
        .map(|r| tab[rows * width + cols + r].max(0.0))
        .collect();
    let (sw, sd): (f64, f64) = (w.iter().sum(), duals.iter().sum());
    if !(sw > 0.0 && sd > 0.0) {
        return None;
    }
    Some(crate::lp::GameSolution {
        value: lo + (1.0 / sw - 1.0) * range,
        x: duals.iter().map(|d| d / sd).collect(),
        y: w.iter().map(|v| v / sw).collect(),
    })
}

/// The exact equilibrium in the factored form.
#[derive(Debug, Clone)]
pub struct FactoredEquilibrium {
    /// V*_t(h) for t = 0..=T (row T is zero), shape (T+1)×N.
    pub values: Array2<f64>,
    /// Red's per-jammer marginals at every state: index ((t·N + h)·M + i)·N + k.
    pub red: Vec<f64>,
    /// Blue's strategy at every state: index (t·N + h)·N + b.
    pub blue: Vec<f64>,
    /// Red's joint support at s_0 with its probabilities.
    pub support_s0: Vec<(Vec<usize>, f64)>,
    /// The backend of the restricted games.
    pub lp_solver: &'static str,
    /// Rounds of row generation over all states.
    pub rounds: usize,
}

impl FactoredEquilibrium {
    /// V*_t(h).
    pub fn value(&self, s: State) -> f64 {
        self.values[[s.t, s.head]]
    }

    /// Red's marginals at s (M·N entries).
    pub fn marginals(&self, game: &Game, s: State) -> &[f64] {
        let (m, n) = (game.red_count(), game.blue_count());
        let k = (s.t * n + s.head) * m * n;
        &self.red[k..k + m * n]
    }

    /// Blue's strategy at s.
    pub fn blue_at(&self, game: &Game, s: State) -> &[f64] {
        let n = game.blue_count();
        let k = (s.t * n + s.head) * n;
        &self.blue[k..k + n]
    }
}

/// Rough seconds of one factored solve on one core: per state a few
/// rounds of a small LP and the oracle's M·N² scans (fitted to the
/// `exact-factored` benchmark medians, good to a factor of a few).
pub fn estimate_seconds(game: &Game) -> f64 {
    let (m, n) = (game.red_count(), game.blue_count());
    let states = (game.steps() * n) as f64;
    states * (4e-6 + 3e-9 * (m * n * n) as f64)
}

/// The restricted games' backend of the factored form: native where N fits
/// it, else microlp (which the dense tableau of [`dense_game`] stands in
/// for: see [`restricted_solver`]).
pub fn default_backend(game: &Game) -> Backend {
    Backend::referee(game.blue_count())
}

/// The name of what solves the restricted games with `backend`: `dense`
/// (the tableau simplex, microlp where it does not finish) for microlp on
/// games wider than the native solver, else the backend's own.
pub fn restricted_solver(game: &Game, backend: Backend) -> &'static str {
    let backend = restricted_backend(game.blue_count(), backend);
    if uses_dense(game.blue_count(), backend) {
        "dense"
    } else {
        backend.name()
    }
}

/// The backend restricted games of N columns use when `backend` is asked
/// for: the native solver's games are at most `NATIVE_MAX_COLS` wide, so
/// beyond that native stands for the dense tableau (via microlp).
pub fn restricted_backend(n: usize, backend: Backend) -> Backend {
    if backend == Backend::Native && n > crate::lp::NATIVE_MAX_COLS {
        Backend::Microlp
    } else {
        backend
    }
}

fn uses_dense(n: usize, backend: Backend) -> bool {
    backend == Backend::Microlp && n > crate::lp::NATIVE_MAX_COLS
}

/// Solves the game by backward induction in the factored form; the N heads
/// of each step run in parallel (the result does not depend on the thread
/// count), each warm-started from its own support one step later.
pub fn solve_equilibrium(game: &Game, backend: Backend) -> Result<FactoredEquilibrium> {
    let (steps, m, n) = (game.steps(), game.red_count(), game.blue_count());
    let backend = restricted_backend(n, backend);
    let mut values = Array2::zeros((steps + 1, n));
    let mut red = vec![0.0; steps * n * m * n];
    let mut blue = vec![0.0; steps * n * n];
    let mut warm: Vec<Vec<Vec<usize>>> = vec![Vec::new(); n];
    let mut support_s0 = Vec::new();
    let mut rounds = 0;
    let s0 = game.initial_state();
    for t in (0..steps).rev() {
        let next = values.row(t + 1).to_vec();
        let c_spread = Separable {
            m,
            n,
            c: game.jam_step(t),
            d: &next,
        }
        .c_spread();
        let solve = |h: usize| {
            solve_stage(
                game,
                backend,
                State { t, head: h },
                &next,
                &warm[h],
                c_spread,
            )
        };
        // Small stages are cheaper than handing them to the thread pool.
        let solved: Vec<StageSolution> = if m * n * n < PARALLEL_MIN_WORK {
            (0..n).map(solve).collect::<Result<_>>()?
        } else {
            (0..n).into_par_iter().map(solve).collect::<Result<_>>()?
        };
        for (h, sol) in solved.into_iter().enumerate() {
            values[[t, h]] = sol.value;
            let k = t * n + h;
            red[k * m * n..(k + 1) * m * n].copy_from_slice(&sol.marginals);
            blue[k * n..(k + 1) * n].copy_from_slice(&sol.y);
            rounds += sol.rounds;
            if (State { t, head: h }) == s0 {
                support_s0.clone_from(&sol.support);
            }
            warm[h] = sol.support.into_iter().map(|(r, _)| r).collect();
        }
    }
    Ok(FactoredEquilibrium {
        values,
        red,
        blue,
        support_s0,
        lp_solver: restricted_solver(game, backend),
        rounds,
    })
}

// ---------------------------------------------------------------------------
// Product policies: exact evaluation and best responses in O(T·N·M·N²)
// ---------------------------------------------------------------------------

/// A factorised Red policy: at every state, one distribution over targets
/// per jammer (M2AC's actor is one softmax per jammer). The joint policy it
/// stands for is π(a|s) = Π_i x_i(a_i|s).
#[derive(Debug, Clone, PartialEq)]
pub struct ProductPolicy {
    m: usize,
    n: usize,
    /// Index ((t·N + h)·M + i)·N + k.
    probs: Vec<f64>,
}

impl ProductPolicy {
    /// From a function of the state returning the M·N marginals (entry
    /// i·N + k); every jammer's row must be a probability vector.
    pub fn from_fn(game: &Game, f: impl Fn(State) -> Vec<f64>) -> Result<ProductPolicy> {
        let (m, n) = (game.red_count(), game.blue_count());
        let mut probs = Vec::with_capacity(game.steps() * n * m * n);
        for t in 0..game.steps() {
            for head in 0..n {
                let p = f(State { t, head });
                let bad = |message: String| Error::Model {
                    what: format!("product Red policy at (t={t}, h={head})"),
                    message,
                };
                if p.len() != m * n {
                    return Err(bad(format!(
                        "has {} entries, expected M·N = {}",
                        p.len(),
                        m * n
                    )));
                }
                for (i, row) in p.chunks(n).enumerate() {
                    let sum: f64 = row.iter().sum();
                    if row.iter().any(|&q| !(q >= 0.0 && q.is_finite())) || (sum - 1.0).abs() > 1e-9
                    {
                        return Err(bad(format!(
                            "jammer {i}'s targets are not a probability vector (sum {sum})"
                        )));
                    }
                }
                probs.extend_from_slice(&p);
            }
        }
        Ok(ProductPolicy { m, n, probs })
    }

    /// The equilibrium's marginals as a policy.
    pub fn from_equilibrium(game: &Game, eq: &FactoredEquilibrium) -> Result<ProductPolicy> {
        ProductPolicy::from_fn(game, |s| eq.marginals(game, s).to_vec())
    }

    /// The M·N marginals at s.
    pub fn at(&self, s: State) -> &[f64] {
        let k = (s.t * self.n + s.head) * self.m * self.n;
        &self.probs[k..k + self.m * self.n]
    }

    /// The joint distribution Π_i x_i(a_i|s) over the N^M joint actions at
    /// s (empty where the joint form does not fit).
    pub fn joint_at(&self, game: &Game, s: State) -> Vec<f64> {
        let x = self.at(s);
        (0..game.num_actions())
            .map(|a| {
                let (mut rest, mut p) = (a, 1.0);
                for i in 0..self.m {
                    p *= x[i * self.n + rest % self.n];
                    rest /= self.n;
                }
                p
            })
            .collect()
    }

    /// The joint policy it stands for (where the joint form fits).
    pub fn to_joint(&self, game: &Game) -> Result<crate::exact::PolicyTable> {
        game.check_joint("expanding a product policy")?;
        crate::exact::PolicyTable::red_from_fn(game, |s| self.joint_at(game, s))
    }
}

/// E_π[Σ_i c_t(i, a_i, b)] for every b: Σ_i Σ_k x_ik c_t(i, k, b).
fn expected_jam(game: &Game, t: usize, x: &[f64], out: &mut [f64]) {
    let n = game.blue_count();
    out.iter_mut().for_each(|o| *o = 0.0);
    for (ik, &p) in x.iter().enumerate() {
        if p != 0.0 {
            let (i, k) = (ik / n, ik % n);
            for (b, o) in out.iter_mut().enumerate() {
                *o += p * game.jam_term(t, i, k, b);
            }
        }
    }
}

fn check_game(game: &Game, red: &ProductPolicy) -> Result<()> {
    let expected = game.steps() * game.blue_count() * game.red_count() * game.blue_count();
    if red.m != game.red_count() || red.n != game.blue_count() || red.probs.len() != expected {
        return Err(Error::Model {
            what: "product Red policy".into(),
            message: format!(
                "is for {} jammers × {} nodes, the game has {} × {}",
                red.m,
                red.n,
                game.red_count(),
                game.blue_count()
            ),
        });
    }
    Ok(())
}

/// Exact J_t(h) of (π, μ), π a product policy, shape (T+1)×N.
pub fn evaluate(
    game: &Game,
    red: &ProductPolicy,
    blue: &crate::exact::PolicyTable,
) -> Result<Array2<f64>> {
    check_game(game, red)?;
    let n = game.blue_count();
    if blue.width() != n {
        return Err(Error::Model {
            what: "Blue policy".into(),
            message: format!("ranges over {} actions, the game has {n}", blue.width()),
        });
    }
    let mut values = Array2::zeros((game.steps() + 1, n));
    let mut jam = vec![0.0; n];
    for t in (0..game.steps()).rev() {
        for h in 0..n {
            let s = State { t, head: h };
            expected_jam(game, t, red.at(s), &mut jam);
            let d = game.continuation(h, values.row(t + 1).as_slice().expect("standard layout"));
            values[[t, h]] = blue
                .at(s)
                .iter()
                .zip(jam.iter().zip(&d))
                .map(|(p, (j, d))| p * (j + d))
                .sum();
        }
    }
    Ok(values)
}

/// Blue's best response to a product policy: its values (T+1)×N and the
/// pure policy (ties to the lowest head).
pub fn blue_best_response(
    game: &Game,
    red: &ProductPolicy,
) -> Result<(Array2<f64>, crate::exact::PolicyTable)> {
    check_game(game, red)?;
    let n = game.blue_count();
    let mut values = Array2::zeros((game.steps() + 1, n));
    let mut choice = vec![0usize; game.steps() * n];
    let mut jam = vec![0.0; n];
    for t in (0..game.steps()).rev() {
        for h in 0..n {
            expected_jam(game, t, red.at(State { t, head: h }), &mut jam);
            let d = game.continuation(h, values.row(t + 1).as_slice().expect("standard layout"));
            let (b, v) = (0..n)
                .map(|b| (b, jam[b] + d[b]))
                .fold(
                    (0, f64::INFINITY),
                    |best, c| if c.1 < best.1 { c } else { best },
                );
            values[[t, h]] = v;
            choice[t * n + h] = b;
        }
    }
    let policy = crate::exact::PolicyTable::blue_pure(game, |s| choice[s.t * n + s.head])?;
    Ok((values, policy))
}

/// Red's best response to a mixed Blue policy, each jammer on its own:
/// its values (T+1)×N and the pure product policy (ties to the lowest target).
pub fn red_best_response(
    game: &Game,
    blue: &crate::exact::PolicyTable,
) -> Result<(Array2<f64>, ProductPolicy)> {
    let (m, n) = (game.red_count(), game.blue_count());
    let mut values = Array2::zeros((game.steps() + 1, n));
    let mut targets = vec![0usize; game.steps() * n * m];
    for t in (0..game.steps()).rev() {
        for h in 0..n {
            let y = blue.at(State { t, head: h });
            let d = game.continuation(h, values.row(t + 1).as_slice().expect("standard layout"));
            let sep = Separable {
                m,
                n,
                c: game.jam_step(t),
                d: &d,
            };
            let (row, v) = sep.best_row(y);
            values[[t, h]] = v;
            targets[(t * n + h) * m..(t * n + h + 1) * m].copy_from_slice(&row);
        }
    }
    let policy = ProductPolicy::from_fn(game, |s| {
        let mut x = vec![0.0; m * n];
        for (i, &k) in targets[(s.t * n + s.head) * m..][..m].iter().enumerate() {
            x[i * n + k] = 1.0;
        }
        x
    })?;
    Ok((values, policy))
}

/// Red's exploitability: V*_0(s_0) − min_μ J(π, μ) ≥ 0 (SPEC §1.6).
pub fn red_exploitability(game: &Game, value_s0: f64, red: &ProductPolicy) -> Result<f64> {
    let s0 = game.initial_state();
    Ok(value_s0 - blue_best_response(game, red)?.0[[s0.t, s0.head]])
}

/// Blue's exploitability: max_π J(π, μ) − V*_0(s_0) ≥ 0.
pub fn blue_exploitability(
    game: &Game,
    value_s0: f64,
    blue: &crate::exact::PolicyTable,
) -> Result<f64> {
    let s0 = game.initial_state();
    Ok(red_best_response(game, blue)?.0[[s0.t, s0.head]] - value_s0)
}

/// Expected reward at each step t = 0..T−1 when (π, μ) are played from s_0,
/// π a product policy: the head distribution is pushed forward exactly.
pub fn expected_step_rewards(
    game: &Game,
    red: &ProductPolicy,
    blue: &crate::exact::PolicyTable,
) -> Result<Vec<f64>> {
    check_game(game, red)?;
    let n = game.blue_count();
    let mut jam = vec![0.0; n];
    Ok(crate::exact::push_forward_rewards(game, blue, |s| {
        expected_jam(game, s.t, red.at(s), &mut jam);
        (0..n)
            .map(|b| jam[b] + game.switch_term(s.head, b))
            .collect()
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The dense tableau against the LP backends on games of many shapes:
    /// the same value, and strategies that certify it.
    #[test]
    fn the_dense_tableau_solves_matrix_games() {
        let mut seed = 7u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for (rows, cols) in [
            (1, 1),
            (1, 5),
            (5, 1),
            (3, 3),
            (12, 9),
            (30, 12),
            (9, 30),
            (40, 64),
        ] {
            for _ in 0..5 {
                let g = Array2::from_shape_fn((rows, cols), |_| (10.0 * next()).round() - 3.0);
                let sol = dense_game(g.view()).expect("finishes");
                let reference = Backend::Microlp.solve(g.view()).unwrap();
                let range = g.fold(0.0f64, |m, &e| m.max(e.abs())).max(1.0);
                assert!(
                    (sol.value - reference.value).abs() <= 1e-9 * range,
                    "{rows}x{cols}"
                );
                let lower = worst_column(&sol.x, g.view());
                let upper = (0..rows)
                    .map(|a| sol.y.iter().zip(g.row(a)).map(|(p, e)| p * e).sum::<f64>())
                    .fold(f64::NEG_INFINITY, f64::max);
                assert!(
                    upper - lower <= 1e-9 * range,
                    "{rows}x{cols}: {lower} {upper}"
                );
            }
        }
    }
}
