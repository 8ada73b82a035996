//! Matrix-game LP (SPEC §2, the paper's operator L, paper Eq. 6).
//!
//! For a payoff matrix G of shape M×N (rows a: Red's actions, Red maximises;
//! columns b: Blue's actions, Blue minimises) the value and Red's maximin
//! strategy x solve
//!
//! ```text
//!     maximise    v
//!     over        x ∈ R^M, v ∈ R (free)
//!     subject to  v − Σ_a x_a G_ab ≤ 0      for every column b   (dual y_b)
//!                 Σ_a x_a = 1
//!                 x_a ≥ 0                    for every row a
//! ```
//!
//! and by LP duality Blue's minimax strategy y is the vector of duals of the
//! N column constraints, which is the solution of the transposed game
//!
//! ```text
//!     minimise    u
//!     over        y ∈ R^N, u ∈ R (free)
//!     subject to  Σ_b G_ab y_b − u ≤ 0      for every row a      (dual x_a)
//!                 Σ_b y_b = 1
//!                 y_b ≥ 0                    for every column b
//! ```
//!
//! with u* = v*. Red's LP has only N + 1 rows (N ≤ 5 in the real games);
//! Blue's has N + 1 variables. Which one a backend runs, and how it gets the
//! other player's strategy, is chosen for speed (3125×5 games):
//! - `microlp` (simplex, no duals): Red's LP for x, then Blue's LP by row
//!   generation seeded with the support of x for y (see `microlp.rs`);
//! - `clarabel` (interior point): Blue's LP, x from its row duals;
//! - `highs-ds`, `highs-ipm`: Red's LP, y from its row duals;
//! - `native` (the project's own, games with N ≤ 8 columns): a primal
//!   simplex on Red's LP in a form with N equality rows (an N×N basis kept in
//!   double-double), adding G's rows as they are violated; y from its
//!   multipliers, x from its basis (see `native`); [`NativeSolver`] keeps its
//!   workspace across solves and takes a warm start from a previous support.
//!
//! Which backend runs: config key `lp` = `ds` | `ipm` names the method and
//! its generic default solver ([`Backend::for_method`], what the paper's
//! Table 4 measures); `lp_solver` (`--lp-solver`) names a backend directly
//! ([`SolverName`]). The exact referee uses [`Backend::referee`]: `native`
//! wherever it applies.
//!
//! Every backend runs the same pipeline in [`Backend::solve`]:
//! 1. refuse empty matrices, non-finite entries and payoff ranges that
//!    overflow ([`Error::Lp`]);
//! 2. pure-strategy pre-check: if max_a min_b G_ab == min_b max_a G_ab the
//!    game has a saddle point, and the pure strategies are returned without
//!    an LP (exact, and common in the UAV game);
//! 3. the solver sees Ĝ = 1 + (G − min G) / (max G − min G) ∈ [1, 2]. A
//!    positive affine map changes neither x nor y and maps the value the same
//!    way, but solver tolerances are absolute: on a unit range they mean
//!    "relative to the game's spread", and removing the common offset
//!    (payoffs of order 1000 that differ by a few units) stops v − Σ x G from
//!    cancelling digits. The floor of 1 rather than 0 keeps every entry away
//!    from zero: HiGHS silently drops matrix entries of magnitude ≤ 1e-9 when
//!    a model is loaded, which on [0, 1] turned near-minimal payoffs into
//!    zeros and cost 1e-10 of accuracy;
//! 4. x and y are cleaned (negatives from solver round-off clamped to 0, then
//!    renormalised to sum 1);
//! 5. both strategies are certified on the original G: lower = min_b (xᵀG)_b,
//!    upper = max_a (Gy)_a, so lower ≤ val G ≤ upper. A gap above
//!    [`CERTIFICATE_TOL`]·(max G − min G) is an error, never a silent wrong
//!    answer; otherwise the reported value is the midpoint, within half the
//!    gap of the true value. The interior points (Clarabel, HiGHS IPM) are
//!    the exception where they stop short of the certificate or end without
//!    a solution: the native simplex finishes the solve (a crossover from
//!    their support, or from scratch), certified the same way.
//!
//! The result depends only on G: every step is sequential with fixed
//! summation order, HiGHS runs on one thread, so the same G gives the same
//! bits from whatever thread calls it.

mod clarabel;
#[cfg(feature = "highs")]
mod highs;
mod microlp;
mod native;
mod native_solver;
pub mod rowgen;
pub mod separable;
pub mod tableau;

pub use native_solver::NativeSolver;

use std::fmt;
use std::str::FromStr;

use good_lp::constraint::ConstraintReference;
use good_lp::variable::UnsolvedProblem;
use good_lp::{Expression, ProblemVariables, SolverModel, Variable, variable};
use ndarray::{Array2, ArrayView1, ArrayView2};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// Largest accepted gap between the two certificates, relative to the
/// payoff range max G − min G. The simplex backends (and HiGHS's IPM, which
/// crosses over to a basis) land at ~1e-12; Clarabel at ≤ ~1e-10 on
/// degenerate games. Above this something failed and the solve is an error.
pub const CERTIFICATE_TOL: f64 = 1e-8;

/// The LP method named by config key `lp`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LpMethod {
    /// Dual simplex.
    Ds,
    /// Interior point.
    Ipm,
}

impl LpMethod {
    /// Every method, in config order.
    pub const ALL: [LpMethod; 2] = [LpMethod::Ds, LpMethod::Ipm];

    /// The config spelling ("ds" or "ipm").
    pub fn as_str(&self) -> &'static str {
        match self {
            LpMethod::Ds => "ds",
            LpMethod::Ipm => "ipm",
        }
    }
}

impl fmt::Display for LpMethod {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for LpMethod {
    type Err = String;

    fn from_str(s: &str) -> std::result::Result<Self, Self::Err> {
        LpMethod::ALL
            .into_iter()
            .find(|m| m.as_str() == s)
            .ok_or_else(|| format!("unknown LP method {s:?}: expected one of \"ds\", \"ipm\""))
    }
}

/// A backend by its recorded name (config key `lp_solver`, `--lp-solver`),
/// whether or not this build has it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum SolverName {
    #[serde(rename = "microlp")]
    Microlp,
    #[serde(rename = "clarabel")]
    Clarabel,
    #[serde(rename = "highs-ds")]
    HighsDs,
    #[serde(rename = "highs-ipm")]
    HighsIpm,
    #[serde(rename = "native")]
    Native,
}

impl SolverName {
    /// Every solver name, in documentation order.
    pub const ALL: [SolverName; 5] = [
        SolverName::Microlp,
        SolverName::Clarabel,
        SolverName::HighsDs,
        SolverName::HighsIpm,
        SolverName::Native,
    ];

    /// The spelling of config and CLI (and the recorded `lp_solver`).
    pub fn as_str(&self) -> &'static str {
        match self {
            SolverName::Microlp => "microlp",
            SolverName::Clarabel => "clarabel",
            SolverName::HighsDs => "highs-ds",
            SolverName::HighsIpm => "highs-ipm",
            SolverName::Native => "native",
        }
    }

    /// The backend, or why this build cannot run it (the feature to enable).
    pub fn backend(&self) -> std::result::Result<Backend, String> {
        match self {
            SolverName::Microlp => Ok(Backend::Microlp),
            SolverName::Clarabel => Ok(Backend::Clarabel),
            SolverName::Native => Ok(Backend::Native),
            #[cfg(feature = "highs")]
            SolverName::HighsDs => Ok(Backend::HighsDs),
            #[cfg(feature = "highs")]
            SolverName::HighsIpm => Ok(Backend::HighsIpm),
            #[cfg(not(feature = "highs"))]
            SolverName::HighsDs | SolverName::HighsIpm => Err(format!(
                "LP solver `{}` is not compiled into this build: rebuild with \
                 `--features highs` (needs cmake and libclang-dev), e.g. \
                 `cargo run --release --features highs -- ...`",
                self.as_str()
            )),
        }
    }

    /// The LP method whose generic solver this is (`lp = "ds"` runs microlp
    /// or HiGHS's simplex), or None for a solver named on its own (native).
    pub fn generic_for(&self) -> Option<LpMethod> {
        match self {
            SolverName::Microlp | SolverName::HighsDs => Some(LpMethod::Ds),
            SolverName::Clarabel | SolverName::HighsIpm => Some(LpMethod::Ipm),
            SolverName::Native => None,
        }
    }

    /// Every name with whether this build has it, for `--help`.
    pub fn help_list() -> String {
        SolverName::ALL
            .iter()
            .map(|n| match n.backend() {
                Ok(_) => n.as_str().to_string(),
                Err(_) => format!("{} (needs --features highs)", n.as_str()),
            })
            .collect::<Vec<_>>()
            .join(", ")
    }
}

impl fmt::Display for SolverName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for SolverName {
    type Err = String;

    fn from_str(s: &str) -> std::result::Result<Self, Self::Err> {
        SolverName::ALL
            .into_iter()
            .find(|n| n.as_str() == s)
            .ok_or_else(|| {
                format!(
                    "unknown LP solver {s:?}: expected one of {}",
                    SolverName::help_list()
                )
            })
    }
}

/// A solved matrix game.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct GameSolution {
    /// The game value val G (Red's guaranteed expected payoff).
    pub value: f64,
    /// Red's maximin mixed strategy, one probability per row.
    pub x: Vec<f64>,
    /// Blue's minimax mixed strategy, one probability per column.
    pub y: Vec<f64>,
}

/// Which solver actually runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Backend {
    /// microlp simplex (pure Rust); the default for `ds`.
    Microlp,
    /// Clarabel interior point (pure Rust); the default for `ipm`.
    Clarabel,
    /// HiGHS dual simplex.
    #[cfg(feature = "highs")]
    HighsDs,
    /// HiGHS interior point.
    #[cfg(feature = "highs")]
    HighsIpm,
    /// The project's dense simplex for games with at most
    /// [`NATIVE_MAX_COLS`] columns (`native`).
    Native,
}

/// The most columns (Blue actions) the native solver takes.
pub const NATIVE_MAX_COLS: usize = native::MAX_COLS;

impl Backend {
    /// The backend that runs for `method`: HiGHS when the `highs` feature is
    /// compiled in, else microlp (`ds`) or Clarabel (`ipm`).
    pub fn for_method(method: LpMethod) -> Backend {
        #[cfg(feature = "highs")]
        {
            match method {
                LpMethod::Ds => Backend::HighsDs,
                LpMethod::Ipm => Backend::HighsIpm,
            }
        }
        #[cfg(not(feature = "highs"))]
        {
            match method {
                LpMethod::Ds => Backend::Microlp,
                LpMethod::Ipm => Backend::Clarabel,
            }
        }
    }

    /// The backend config keys `lp` and `lp_solver` pick: the named solver
    /// if given, else the method's generic default.
    pub fn choose(method: LpMethod, solver: Option<SolverName>) -> Result<Backend> {
        match solver {
            None => Ok(Backend::for_method(method)),
            Some(name) => name.backend().map_err(|message| Error::Lp {
                solver: name.as_str(),
                message,
            }),
        }
    }

    /// The exact solve's backend from `--lp` (the method's generic solver)
    /// or `--lp-solver` (the named one); neither leaves it to the referee.
    pub fn for_solve(method: Option<LpMethod>, solver: Option<SolverName>) -> Result<Option<Backend>> {
        match (method, solver) {
            (Some(method), _) => Ok(Some(Backend::for_method(method))),
            (None, Some(name)) => Backend::choose(LpMethod::Ds, Some(name)).map(Some),
            (None, None) => Ok(None),
        }
    }

    /// The exact referee's backend for games with `cols` columns: `native`
    /// where it applies (it agrees with every other backend: tests/it/lp.rs),
    /// else microlp.
    pub fn referee(cols: usize) -> Backend {
        if cols <= NATIVE_MAX_COLS {
            Backend::Native
        } else {
            Backend::Microlp
        }
    }

    /// Every backend compiled into this build.
    pub fn compiled() -> &'static [Backend] {
        #[cfg(feature = "highs")]
        {
            &[
                Backend::Microlp,
                Backend::Clarabel,
                Backend::HighsDs,
                Backend::HighsIpm,
                Backend::Native,
            ]
        }
        #[cfg(not(feature = "highs"))]
        {
            &[Backend::Microlp, Backend::Clarabel, Backend::Native]
        }
    }

    /// The recorded solver name.
    pub fn name(&self) -> &'static str {
        match self {
            Backend::Microlp => "microlp",
            Backend::Clarabel => "clarabel",
            #[cfg(feature = "highs")]
            Backend::HighsDs => "highs-ds",
            #[cfg(feature = "highs")]
            Backend::HighsIpm => "highs-ipm",
            Backend::Native => "native",
        }
    }

    /// The LP method this backend implements (`native` is a simplex).
    pub fn method(&self) -> LpMethod {
        match self {
            Backend::Microlp | Backend::Native => LpMethod::Ds,
            Backend::Clarabel => LpMethod::Ipm,
            #[cfg(feature = "highs")]
            Backend::HighsDs => LpMethod::Ds,
            #[cfg(feature = "highs")]
            Backend::HighsIpm => LpMethod::Ipm,
        }
    }

    /// val G alone (the same number as `solve(g)?.value`). With `native` it
    /// copies no strategy out of the thread's workspace: the path of
    /// bootstrap targets, which need only the value.
    pub fn value(&self, g: ArrayView2<f64>) -> Result<f64> {
        if *self == Backend::Native {
            return native_solver::NATIVE
                .with(|cell| cell.borrow_mut().solve(g, None).map(|s| s.value));
        }
        Ok(self.solve(g)?.value)
    }

    /// Solves the matrix game G (rows: Red, the maximiser).
    pub fn solve(&self, g: ArrayView2<f64>) -> Result<GameSolution> {
        if *self == Backend::Native {
            return native_solve(g, None);
        }
        validate(g, self.name())?;
        if let Some(saddle) = saddle_point(g) {
            return Ok(saddle);
        }
        let lo = g.fold(f64::INFINITY, |m, &e| m.min(e));
        let hi = g.fold(f64::NEG_INFINITY, |m, &e| m.max(e));
        // No saddle point ⇒ G is not constant ⇒ hi > lo.
        let range = hi - lo;
        if !range.is_finite() {
            return Err(self.error(format!(
                "payoff range max G − min G = {hi} − {lo} overflows f64"
            )));
        }
        let scaled = g.mapv(|e| 1.0 + (e - lo) / range);
        let (x, y) = match self.solve_scaled(&scaled) {
            Ok(xy) => xy,
            // An interior point that ends without a solution (HiGHS's IPM
            // reports "Unknown" on some degenerate games:
            // tests/fixtures/highs-ipm-unknown-status-27x3.txt) is finished
            // by the native simplex from scratch, certified as always.
            Err(_) if self.is_interior_point() && g.ncols() <= NATIVE_MAX_COLS => {
                return native_solve(g, None);
            }
            Err(message) => return Err(self.error(message)),
        };
        let x =
            clean_strategy(x, g.nrows()).map_err(|m| self.error(format!("Red strategy: {m}")))?;
        let y =
            clean_strategy(y, g.ncols()).map_err(|m| self.error(format!("Blue strategy: {m}")))?;
        let (lower, upper) = certificates(g, &x, &y);
        let gap = upper - lower;
        // gap is finite: G, x and y are.
        if gap > CERTIFICATE_TOL * range && self.is_interior_point() && g.ncols() <= NATIVE_MAX_COLS
        {
            // An interior point that stops short of the certificate (Clarabel;
            // HiGHS's even after its own crossover) is finished by a simplex
            // crossover from its support: the native simplex, warm-started on
            // the rows the interior point's x keeps, certified as always.
            let x_max = x.iter().fold(0.0f64, |m, &p| m.max(p));
            let support: Vec<usize> = (0..x.len()).filter(|&a| x[a] > 1e-6 * x_max).collect();
            return native_solve(g, Some(&support));
        }
        if gap > CERTIFICATE_TOL * range {
            return Err(self.error(format!(
                "strategies do not certify the value: min_b (xᵀG)_b = {lower}, \
                 max_a (Gy)_a = {upper}, gap {gap:e} exceeds {CERTIFICATE_TOL:e} × range {range}"
            )));
        }
        Ok(GameSolution {
            value: 0.5 * (lower + upper),
            x,
            y,
        })
    }

    /// Raw (x, y) of the game `scaled` (entries in [1, 2], no saddle point).
    fn solve_scaled(
        &self,
        scaled: &Array2<f64>,
    ) -> std::result::Result<(Vec<f64>, Vec<f64>), String> {
        match self {
            Backend::Microlp => microlp::solve(scaled.view()),
            Backend::Clarabel => clarabel::solve(scaled.view()),
            #[cfg(feature = "highs")]
            Backend::HighsDs => highs::solve(scaled.view(), LpMethod::Ds),
            #[cfg(feature = "highs")]
            Backend::HighsIpm => highs::solve(scaled.view(), LpMethod::Ipm),
            Backend::Native => unreachable!("native solves go through NativeSolver"),
        }
    }

    /// Clarabel and HiGHS's IPM: finished by the native simplex where they
    /// stop short.
    fn is_interior_point(&self) -> bool {
        match self {
            Backend::Clarabel => true,
            #[cfg(feature = "highs")]
            Backend::HighsIpm => true,
            _ => false,
        }
    }

    fn error(&self, message: impl Into<String>) -> Error {
        Error::Lp {
            solver: self.name(),
            message: message.into(),
        }
    }
}

/// A native solve on this thread's workspace, warm from `support` if given
/// (also how an interior point's solve is finished: a crossover from its
/// support, or from scratch).
fn native_solve(g: ArrayView2<f64>, support: Option<&[usize]>) -> Result<GameSolution> {
    native_solver::NATIVE.with(|cell| cell.borrow_mut().solve(g, support).cloned())
}

impl fmt::Display for Backend {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A rough cost of one solve of a `rows`×N stage game with `backend`, in
/// microseconds, from the benchmark medians (benches/lp, 27 to 46 656 rows,
/// `results/benches/lp.csv`): about linear in the rows. For budget planning
/// only.
pub fn lp_cost_us(backend: Backend, rows: usize) -> f64 {
    let scale = rows as f64 / 27.0;
    match backend {
        Backend::Native => 0.9 * scale.powf(0.98),
        b if b.method() == LpMethod::Ds => 30.0 * scale.powf(0.9),
        _ => 121.0 * scale.powf(1.06),
    }
}

/// Solves G with the backend [`Backend::for_method`] picks for `method`.
pub fn solve(g: ArrayView2<f64>, method: LpMethod) -> Result<GameSolution> {
    Backend::for_method(method).solve(g)
}

/// Refuses games no LP can answer.
fn validate(g: ArrayView2<f64>, solver: &'static str) -> Result<()> {
    let (m, n) = g.dim();
    if m == 0 || n == 0 {
        return Err(Error::Lp {
            solver,
            message: format!(
                "empty payoff matrix ({m}×{n}): each player needs at least one action"
            ),
        });
    }
    if let Some(((a, b), e)) = g.indexed_iter().find(|(_, e)| !e.is_finite()) {
        return Err(Error::Lp {
            solver,
            message: format!("payoff G[{a}, {b}] = {e} is not finite ({m}×{n} matrix)"),
        });
    }
    Ok(())
}

/// The pure-strategy solution when max_a min_b G_ab == min_b max_a G_ab.
/// Ties go to the lowest index, so the answer is deterministic.
fn saddle_point(g: ArrayView2<f64>) -> Option<GameSolution> {
    let (m, n) = g.dim();
    let (a, b, value) = saddle_indices(g)?;
    let mut x = vec![0.0; m];
    x[a] = 1.0;
    let mut y = vec![0.0; n];
    y[b] = 1.0;
    Some(GameSolution { value, x, y })
}

/// (row, column, value) of the saddle point [`saddle_point`] returns.
fn saddle_indices(g: ArrayView2<f64>) -> Option<(usize, usize, f64)> {
    let mut best_row = (0, f64::NEG_INFINITY);
    for (a, row) in g.outer_iter().enumerate() {
        let row_min = row.fold(f64::INFINITY, |acc, &e| acc.min(e));
        if row_min > best_row.1 {
            best_row = (a, row_min);
        }
    }
    let mut best_col = (0, f64::INFINITY);
    for (b, col) in g.columns().into_iter().enumerate() {
        let col_max = col.fold(f64::NEG_INFINITY, |acc, &e| acc.max(e));
        if col_max < best_col.1 {
            best_col = (b, col_max);
        }
    }
    if best_row.1 != best_col.1 {
        return None;
    }
    Some((best_row.0, best_col.0, best_row.1))
}

/// Clamps round-off negatives to 0 and renormalises to a probability vector.
fn clean_strategy(mut p: Vec<f64>, len: usize) -> std::result::Result<Vec<f64>, String> {
    if p.len() != len {
        return Err(format!(
            "solver returned {} probabilities, expected {len}",
            p.len()
        ));
    }
    clean_in_place(&mut p)?;
    Ok(p)
}

/// [`clean_strategy`] on a buffer of the right length.
pub(super) fn clean_in_place(p: &mut [f64]) -> std::result::Result<(), String> {
    clean_at(p, 0..p.len())
}

/// [`clean_in_place`] over the entries `at` (increasing) alone, the others
/// being exact zeros: the same bits as cleaning the whole vector.
pub(super) fn clean_at(
    p: &mut [f64],
    at: impl Iterator<Item = usize> + Clone,
) -> std::result::Result<(), String> {
    if let Some(bad) = at.clone().map(|i| p[i]).find(|q| !q.is_finite()) {
        return Err(format!("solver returned a non-finite probability {bad}"));
    }
    let mut total = 0.0;
    for i in at.clone() {
        p[i] = p[i].max(0.0);
        total += p[i];
    }
    // A correct solution sums to 1 up to solver tolerance; far from it means
    // the solver (or a sign convention) failed.
    if !(total > 0.5 && total < 1.5) {
        return Err(format!("solver probabilities sum to {total}, expected 1"));
    }
    for i in at {
        p[i] /= total;
    }
    Ok(())
}

/// (min_b (xᵀG)_b, max_a (Gy)_a): lower and upper bounds on val G.
fn certificates(g: ArrayView2<f64>, x: &[f64], y: &[f64]) -> (f64, f64) {
    let mut lower = f64::INFINITY;
    for col in g.columns() {
        let payoff: f64 = col.iter().zip(x).map(|(e, p)| e * p).sum();
        lower = lower.min(payoff);
    }
    let mut upper = f64::NEG_INFINITY;
    for row in g.outer_iter() {
        let payoff: f64 = row.iter().zip(y).map(|(e, p)| e * p).sum();
        upper = upper.max(payoff);
    }
    (lower, upper)
}

/// Red's LP (module docs) in good_lp form, for any solver: the model, the
/// x variables, v, and the references of the N column constraints (whose
/// duals are Blue's y).
fn red_lp<S: SolverModel>(
    g: ArrayView2<f64>,
    using: impl FnOnce(UnsolvedProblem) -> S,
) -> (S, Vec<Variable>, Variable, Vec<ConstraintReference>) {
    strategy_lp(g.columns().into_iter(), g.nrows(), true, using)
}

/// Blue's LP (the transposed game, module docs) in good_lp form: the model,
/// the y variables, u, and the references of the M row constraints (whose
/// duals are Red's x).
fn blue_lp<S: SolverModel>(
    g: ArrayView2<f64>,
    using: impl FnOnce(UnsolvedProblem) -> S,
) -> (S, Vec<Variable>, Variable, Vec<ConstraintReference>) {
    strategy_lp(g.outer_iter(), g.ncols(), false, using)
}

/// One player's LP: a probability vector p over `width` actions and a free
/// value w, one constraint per opponent action (`lines`, each the payoffs of
/// p's actions against it). The maximiser (Red) has v − Σ e·x ≤ 0 and
/// maximises v; the minimiser (Blue) has Σ e·y − u ≤ 0 and minimises u.
fn strategy_lp<'a, S: SolverModel>(
    lines: impl ExactSizeIterator<Item = ArrayView1<'a, f64>>,
    width: usize,
    maximise: bool,
    using: impl FnOnce(UnsolvedProblem) -> S,
) -> (S, Vec<Variable>, Variable, Vec<ConstraintReference>) {
    let sign = if maximise { 1.0 } else { -1.0 };
    let mut vars = ProblemVariables::new();
    let p = vars.add_vector(variable().min(0.0), width);
    let w = vars.add(variable());
    let mut model = using(if maximise {
        vars.maximise(w)
    } else {
        vars.minimise(w)
    });
    let mut constraints = Vec::with_capacity(lines.len());
    for line in lines {
        let mut expr = Expression::with_capacity(width + 1);
        expr.add_mul(sign, w);
        for (&pa, &e) in p.iter().zip(line) {
            // Exact zeros carry no information and only cost the solver.
            if e != 0.0 {
                expr.add_mul(-sign * e, pa);
            }
        }
        constraints.push(model.add_constraint(expr.leq(0.0)));
    }
    let mut total = Expression::with_capacity(width);
    for &pa in &p {
        total.add_mul(1.0, pa);
    }
    model.add_constraint(total.eq(1.0));
    (model, p, w, constraints)
}
