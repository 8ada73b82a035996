//! The referee's joint form (SPEC §1.5–1.6): the Markov perfect equilibrium
//! by backward induction over the N^M joint Red actions, exact evaluation of
//! any stationary policy pair, best responses and exploitability.
//!
//! The state space is the finite set {(t, h)}, and time only moves forward,
//! so everything is one backward sweep over t:
//!
//! - Equilibrium: V*_T ≡ 0, and for t < T and every head h
//!   V*_t(h) = `val[G]`,  G_ab = r(t, h, a, b) + γ·V*_{t+1}(b),
//!   one matrix-game LP per state (T·N LPs in all).
//! - Evaluation of (π, μ): J_t(h) = Σ_a Σ_b π_t,h(a)·μ_t,h(b)·G^J_ab, where
//!   G^J uses J_{t+1} in place of V*_{t+1}.
//! - Blue's best response to π: BR_t(h) = min_b Σ_a π_t,h(a)·(r + γ·BR_{t+1}(b));
//!   Red's best response to μ: max_a Σ_b μ_t,h(b)·(r + γ·BR_{t+1}(b)).
//! - Exploitability of π: V*_0(s_0) − min_μ J(π, μ) ≥ 0; of μ:
//!   max_π J(π, μ) − V*_0(s_0) ≥ 0. Both are 0 exactly at minimax policies.
//!
//! Ties in best responses go to the lowest action index, so results are
//! deterministic.

use ndarray::{Array2, ArrayView1};
use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::game::{Game, State};
use crate::lp::{Backend, LpMethod};

/// A pure strategy as a probability vector (all zeros, hence rejected, when
/// the action is out of range).
fn one_hot(width: usize, f: impl Fn(State) -> usize) -> impl Fn(State) -> Vec<f64> {
    move |s| {
        let mut p = vec![0.0; width];
        if let Some(slot) = p.get_mut(f(s)) {
            *slot = 1.0;
        }
        p
    }
}

/// Tolerance on a strategy's sum and sign when a policy is checked.
const PROB_TOL: f64 = 1e-6;

/// A stationary policy as a table over states: for each (t, h) with t < T a
/// probability vector of length `width` (|A| for Red, N for Blue).
#[derive(Debug, Clone, PartialEq)]
pub struct PolicyTable {
    width: usize,
    heads: usize,
    probs: Vec<f64>,
}

impl PolicyTable {
    fn check(game: &Game, width: usize, side: &str, probs: Vec<f64>) -> Result<PolicyTable> {
        let heads = game.blue_count();
        debug_assert_eq!(probs.len(), game.steps() * heads * width);
        for (k, p) in probs.chunks(width).enumerate() {
            let (t, h) = (k / heads, k % heads);
            let sum: f64 = p.iter().sum();
            if p.iter().any(|v| !v.is_finite() || *v < -PROB_TOL) || (sum - 1.0).abs() > PROB_TOL {
                return Err(Error::Model {
                    what: format!("{side} policy at (t={t}, h={h})"),
                    message: format!(
                        "not a probability vector over {width} actions (sum {sum}, min {})",
                        p.iter().cloned().fold(f64::INFINITY, f64::min)
                    ),
                });
            }
        }
        Ok(PolicyTable {
            width,
            heads,
            probs,
        })
    }

    fn tabulate(
        game: &Game,
        width: usize,
        side: &str,
        f: impl Fn(State) -> Vec<f64>,
    ) -> Result<PolicyTable> {
        let mut probs = Vec::with_capacity(game.steps() * game.blue_count() * width);
        for t in 0..game.steps() {
            for head in 0..game.blue_count() {
                let p = f(State { t, head });
                if p.len() != width {
                    return Err(Error::Model {
                        what: format!("{side} policy at (t={t}, h={head})"),
                        message: format!("has {} probabilities, expected {width}", p.len()),
                    });
                }
                probs.extend_from_slice(&p);
            }
        }
        PolicyTable::check(game, width, side, probs)
    }

    /// Red's policy from a function of the state returning x over |A|.
    pub fn red_from_fn(game: &Game, f: impl Fn(State) -> Vec<f64>) -> Result<PolicyTable> {
        PolicyTable::tabulate(game, game.num_actions(), "Red", f)
    }

    /// Blue's policy from a function of the state returning y over N.
    pub fn blue_from_fn(game: &Game, f: impl Fn(State) -> Vec<f64>) -> Result<PolicyTable> {
        PolicyTable::tabulate(game, game.blue_count(), "Blue", f)
    }

    /// Red's deterministic policy: `f(s)` is the joint action taken at s.
    pub fn red_pure(game: &Game, f: impl Fn(State) -> usize) -> Result<PolicyTable> {
        PolicyTable::tabulate(
            game,
            game.num_actions(),
            "Red",
            one_hot(game.num_actions(), f),
        )
    }

    /// Blue's deterministic policy: `f(s)` is the new head chosen at s.
    pub fn blue_pure(game: &Game, f: impl Fn(State) -> usize) -> Result<PolicyTable> {
        PolicyTable::tabulate(
            game,
            game.blue_count(),
            "Blue",
            one_hot(game.blue_count(), f),
        )
    }

    /// The uniform policy over `width` actions.
    pub fn uniform(game: &Game, width: usize) -> PolicyTable {
        let len = game.steps() * game.blue_count() * width;
        PolicyTable {
            width,
            heads: game.blue_count(),
            probs: vec![1.0 / width as f64; len],
        }
    }

    /// The strategy at state s (t < T).
    pub fn at(&self, s: State) -> &[f64] {
        let k = s.t * self.heads + s.head;
        &self.probs[k * self.width..(k + 1) * self.width]
    }

    /// Number of actions each strategy ranges over.
    pub fn width(&self) -> usize {
        self.width
    }
}

/// The Markov perfect equilibrium of a game.
#[derive(Debug, Clone)]
pub struct Equilibrium {
    /// V*_t(h) for t = 0..=T (row T is zero), shape (T+1)×N.
    pub values: Array2<f64>,
    /// Red's equilibrium strategy x at every state.
    pub red: PolicyTable,
    /// Blue's equilibrium strategy y at every state.
    pub blue: PolicyTable,
    /// The LP method and the solver that actually ran.
    pub lp_method: LpMethod,
    pub lp_solver: &'static str,
}

impl Equilibrium {
    /// V*_t(h).
    pub fn value(&self, s: State) -> f64 {
        self.values[[s.t, s.head]]
    }
}

/// Turns `g`, holding the jamming part of the reward at t, into the stage
/// matrix G_ab = r(t, h, a, b) + γ·next(b).
fn add_continuation(game: &Game, h: usize, next: &[f64], g: &mut Array2<f64>) {
    let tail = game.continuation(h, next);
    for mut row in g.rows_mut() {
        for (v, add) in row.iter_mut().zip(&tail) {
            *v += add;
        }
    }
}

/// The stage matrix G_ab = r(t, h, a, b) + γ·next(b) of state (t, h),
/// where `next` holds the values at t+1 (length N).
pub fn stage_matrix(game: &Game, s: State, next: &[f64]) -> Array2<f64> {
    let mut g = Array2::zeros((game.num_actions(), game.blue_count()));
    game.jam_matrix_into(s.t, &mut g);
    add_continuation(game, s.head, next, &mut g);
    g
}

/// Solves the game by backward induction with one LP per state; the N
/// states of each step are solved in parallel (results do not depend on
/// the number of threads: every LP is deterministic and its own).
pub fn solve_equilibrium(game: &Game, backend: Backend) -> Result<Equilibrium> {
    solve_equilibrium_with(game, backend, &mut |_, _| {})
}

/// [`solve_equilibrium`], calling `progress(steps done, T)` after each step.
pub fn solve_equilibrium_with(
    game: &Game,
    backend: Backend,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Equilibrium> {
    game.check_joint("the joint exact solve (`--form joint`, `lp_form = \"joint\"`)")?;
    check_size(game)?;
    let (steps, n, actions) = (game.steps(), game.blue_count(), game.num_actions());
    let mut values = Array2::zeros((steps + 1, n));
    let mut red = vec![0.0; steps * n * actions];
    let mut blue = vec![0.0; steps * n * n];
    let mut jam = Array2::zeros((actions, n));
    for t in (0..steps).rev() {
        super::cancel::check()?;
        game.jam_matrix_into(t, &mut jam);
        let next = values.row(t + 1).to_vec();
        let solved: Vec<_> = (0..n)
            .into_par_iter()
            .map(|h| {
                let mut g = jam.clone();
                add_continuation(game, h, &next, &mut g);
                backend.solve(g.view())
            })
            .collect::<Result<_>>()?;
        for (h, sol) in solved.into_iter().enumerate() {
            values[[t, h]] = sol.value;
            let k = t * n + h;
            red[k * actions..(k + 1) * actions].copy_from_slice(&sol.x);
            blue[k * n..(k + 1) * n].copy_from_slice(&sol.y);
        }
        progress(steps - t, steps);
    }
    Ok(Equilibrium {
        values,
        red: PolicyTable::check(game, actions, "Red equilibrium", red)?,
        blue: PolicyTable::check(game, n, "Blue equilibrium", blue)?,
        lp_method: backend.method(),
        lp_solver: backend.name(),
    })
}

/// The joint-form referee's cost: the bytes of the equilibrium's Red table
/// (T·N·|A| probabilities; the evaluation tables are the same size) and
/// rough seconds of one solve with `backend` on one core (per stage-matrix
/// entry, from the `exact-5v5` benchmark medians).
pub fn estimate(game: &Game, backend: Backend) -> (f64, f64) {
    let entries = (game.steps() * game.blue_count()) as f64
        * game.num_actions() as f64
        * game.blue_count() as f64;
    let bytes = entries / game.blue_count() as f64 * 8.0;
    let ns_per_entry = match backend {
        Backend::Native => 6.0,
        Backend::Microlp => 85.0,
        _ => 640.0,
    };
    (bytes, entries * ns_per_entry * 1e-9)
}

/// The most memory the joint-form referee's tables may take.
pub const MAX_EXACT_BYTES: f64 = 4.0 * (1u64 << 30) as f64;

/// Refuses a game whose joint-form tables would not fit (checked before
/// allocating them).
pub fn check_size(game: &Game) -> Result<()> {
    let (bytes, _) = estimate(game, Backend::Native);
    if bytes > MAX_EXACT_BYTES {
        return Err(Error::input(
            format!("scenario `{}`", game.name()),
            format!(
                "{} jammers against {} nodes: the exact referee's joint-form tables need \
                 {:.1} GiB (T·N·N^M = {}·{}·{} probabilities, several copies), more than the \
                 {:.0} GiB limit; a smaller swarm or a shorter horizon fits",
                game.red_count(),
                game.blue_count(),
                bytes / (1u64 << 30) as f64,
                game.steps(),
                game.blue_count(),
                game.num_actions(),
                MAX_EXACT_BYTES / (1u64 << 30) as f64
            ),
        ));
    }
    Ok(())
}

/// [`solve_equilibrium`] for the command line: a game whose solve is
/// estimated to take more than a few seconds or hundreds of MB says so on
/// stderr before starting, then reports progress with an ETA (overwritten
/// in place on a terminal, a line every 10 s otherwise).
pub fn solve_equilibrium_reporting(game: &Game, backend: Backend) -> Result<Equilibrium> {
    use std::io::{IsTerminal as _, Write as _};
    // (Beyond the joint form the estimate is 0 and the solve refuses.)
    let (bytes, seconds) = estimate(game, backend);
    if bytes < 256e6 && seconds < 5.0 {
        return solve_equilibrium(game, backend);
    }
    check_size(game)?;
    crate::fsio::note_line(&format!(
        "note: the exact solve of {} ({} joint Red actions, {} LPs with {}) needs about {:.1} GB \
         for its tables and roughly {:.0} s on an idle core (from benchmark medians: a loaded \
         machine takes several times longer; the progress below has the ETA as measured)",
        game.name(),
        game.num_actions(),
        game.steps() * game.blue_count(),
        backend.name(),
        bytes / 1e9,
        seconds
    ));
    let terminal = std::io::stderr().is_terminal();
    let started = std::time::Instant::now();
    let mut last = 0.0;
    let eq = solve_equilibrium_with(game, backend, &mut |done, total| {
        let elapsed = started.elapsed().as_secs_f64();
        if done < total && elapsed - last < if terminal { 1.0 } else { 10.0 } {
            return;
        }
        last = elapsed;
        let eta = elapsed / done as f64 * (total - done) as f64;
        let line = format!("exact solve: step {done}/{total}, {elapsed:.0} s, ~{eta:.0} s left");
        if terminal {
            crate::fsio::note(&format!("\r{line}   "));
            if done == total {
                crate::fsio::note_line("");
            }
            let _ = std::io::stderr().flush();
        } else {
            crate::fsio::note_line(&line);
        }
    })?;
    Ok(eq)
}

fn check_width(p: &PolicyTable, width: usize, side: &str) -> Result<()> {
    if p.width != width {
        return Err(Error::Model {
            what: format!("{side} policy"),
            message: format!("ranges over {} actions, the game has {width}", p.width),
        });
    }
    Ok(())
}

/// One backward sweep: at each (t, h), `stage(s, G)` reduces the stage
/// matrix G (built on the values already found for t+1) to a value.
fn backward(game: &Game, mut stage: impl FnMut(State, &Array2<f64>) -> f64) -> Array2<f64> {
    let (steps, n, actions) = (game.steps(), game.blue_count(), game.num_actions());
    let mut values = Array2::zeros((steps + 1, n));
    let mut jam = Array2::zeros((actions, n));
    let mut g = Array2::zeros((actions, n));
    for t in (0..steps).rev() {
        game.jam_matrix_into(t, &mut jam);
        let next = values.row(t + 1).to_vec();
        for h in 0..n {
            g.assign(&jam);
            add_continuation(game, h, &next, &mut g);
            values[[t, h]] = stage(State { t, head: h }, &g);
        }
    }
    values
}

/// xᵀG: Red's mixed strategy against each Blue action.
fn red_mix(x: &[f64], g: &Array2<f64>) -> Vec<f64> {
    let mut out = vec![0.0; g.ncols()];
    for (xa, row) in x.iter().zip(g.rows()) {
        if *xa != 0.0 {
            for (o, v) in out.iter_mut().zip(row) {
                *o += xa * v;
            }
        }
    }
    out
}

/// Exact J_t(h) of the pair (π, μ) at every state, shape (T+1)×N.
pub fn evaluate(game: &Game, red: &PolicyTable, blue: &PolicyTable) -> Result<Array2<f64>> {
    check_width(red, game.num_actions(), "Red")?;
    check_width(blue, game.blue_count(), "Blue")?;
    Ok(backward(game, |s, g| {
        red_mix(red.at(s), g)
            .iter()
            .zip(blue.at(s))
            .map(|(v, y)| v * y)
            .sum()
    }))
}

/// Blue's best response to π: its values (T+1)×N and a pure policy.
pub fn blue_best_response(game: &Game, red: &PolicyTable) -> Result<(Array2<f64>, PolicyTable)> {
    check_width(red, game.num_actions(), "Red")?;
    let mut choice = vec![0usize; game.steps() * game.blue_count()];
    let values = backward(game, |s, g| {
        let mix = red_mix(red.at(s), g);
        let (b, v) = argbest(&mix, |a, b| a < b);
        choice[s.t * game.blue_count() + s.head] = b;
        v
    });
    let n = game.blue_count();
    let policy = PolicyTable::blue_pure(game, |s| choice[s.t * n + s.head])?;
    Ok((values, policy))
}

/// Red's best response to μ: its values (T+1)×N and a pure policy.
pub fn red_best_response(game: &Game, blue: &PolicyTable) -> Result<(Array2<f64>, PolicyTable)> {
    check_width(blue, game.blue_count(), "Blue")?;
    let mut choice = vec![0usize; game.steps() * game.blue_count()];
    let values = backward(game, |s, g| {
        let y = blue.at(s);
        let against: Vec<f64> = g
            .rows()
            .into_iter()
            .map(|row| row.dot(&ArrayView1::from(y)))
            .collect();
        let (a, v) = argbest(&against, |a, b| a > b);
        choice[s.t * game.blue_count() + s.head] = a;
        v
    });
    let n = game.blue_count();
    let policy = PolicyTable::red_pure(game, |s| choice[s.t * n + s.head])?;
    Ok((values, policy))
}

/// Index and value of the best entry under `better`; ties keep the lowest index.
fn argbest(v: &[f64], better: impl Fn(f64, f64) -> bool) -> (usize, f64) {
    let mut best = (0, v[0]);
    for (i, &x) in v.iter().enumerate().skip(1) {
        if better(x, best.1) {
            best = (i, x);
        }
    }
    best
}

/// Red's exploitability V*_0(s_0) − min_μ J(π, μ) (≥ 0).
pub fn red_exploitability(game: &Game, eq: &Equilibrium, red: &PolicyTable) -> Result<f64> {
    let s0 = game.initial_state();
    let (br, _) = blue_best_response(game, red)?;
    Ok(eq.value(s0) - br[[s0.t, s0.head]])
}

/// Blue's exploitability max_π J(π, μ) − V*_0(s_0) (≥ 0).
pub fn blue_exploitability(game: &Game, eq: &Equilibrium, blue: &PolicyTable) -> Result<f64> {
    let s0 = game.initial_state();
    let (br, _) = red_best_response(game, blue)?;
    Ok(br[[s0.t, s0.head]] - eq.value(s0))
}

/// Expected reward at each step t = 0..T−1 when (π, μ) are played from
/// s_0: the state distribution is pushed forward exactly (no sampling).
pub fn expected_step_rewards(
    game: &Game,
    red: &PolicyTable,
    blue: &PolicyTable,
) -> Result<Vec<f64>> {
    check_width(red, game.num_actions(), "Red")?;
    check_width(blue, game.blue_count(), "Blue")?;
    Ok(push_forward_rewards(game, blue, |s| {
        red_mix(red.at(s), &game.reward_matrix(s.t, s.head))
    }))
}

/// Exact J_t(h), shape (T+1)×N, when Blue plays `blue` and `jam(s, out)`
/// writes Red's expected jamming reward against every b at s (product and
/// support policies, whose expectation needs no stage matrix).
pub fn evaluate_expected(
    game: &Game,
    blue: &PolicyTable,
    mut jam: impl FnMut(State, &mut [f64]),
) -> Array2<f64> {
    let n = game.blue_count();
    let mut values = Array2::zeros((game.steps() + 1, n));
    let mut e = vec![0.0; n];
    for t in (0..game.steps()).rev() {
        for h in 0..n {
            let s = State { t, head: h };
            jam(s, &mut e);
            let d = game.continuation(h, values.row(t + 1).as_slice().expect("standard layout"));
            values[[t, h]] = blue
                .at(s)
                .iter()
                .zip(e.iter().zip(&d))
                .map(|(p, (j, d))| p * (j + d))
                .sum();
        }
    }
    values
}

/// Blue's best response when `jam(s, out)` writes Red's expected jamming
/// reward against every b at s: its values (T+1)×N and the head it picks at
/// every state, index t·N + h (ties to the lowest head).
pub fn blue_best_expected(
    game: &Game,
    mut jam: impl FnMut(State, &mut [f64]),
) -> (Array2<f64>, Vec<usize>) {
    let n = game.blue_count();
    let mut values = Array2::zeros((game.steps() + 1, n));
    let mut choice = vec![0usize; game.steps() * n];
    let mut e = vec![0.0; n];
    for t in (0..game.steps()).rev() {
        for h in 0..n {
            jam(State { t, head: h }, &mut e);
            let d = game.continuation(h, values.row(t + 1).as_slice().expect("standard layout"));
            let (b, v) = (0..n)
                .map(|b| (b, e[b] + d[b]))
                .fold((0, f64::INFINITY), |best, c| if c.1 < best.1 { c } else { best });
            values[[t, h]] = v;
            choice[t * n + h] = b;
        }
    }
    (values, choice)
}

/// The expected reward at each step from s_0 when Blue plays `blue` and
/// `stage(s)` gives Red's expected reward against every b at s: the head
/// distribution is pushed forward exactly (joint and product policies).
pub fn push_forward_rewards(
    game: &Game,
    blue: &PolicyTable,
    mut stage: impl FnMut(State) -> Vec<f64>,
) -> Vec<f64> {
    let n = game.blue_count();
    let s0 = game.initial_state();
    let mut dist = vec![0.0; n];
    dist[s0.head] = 1.0;
    let mut out = Vec::with_capacity(game.steps());
    for t in 0..game.steps() {
        let mut next = vec![0.0; n];
        let mut expected = 0.0;
        for (h, &p) in dist.iter().enumerate() {
            if p == 0.0 {
                continue;
            }
            let s = State { t, head: h };
            let mix = stage(s);
            for (b, (&y, v)) in blue.at(s).iter().zip(&mix).enumerate() {
                expected += p * y * v;
                next[b] += p * y;
            }
        }
        out.push(expected);
        dist = next;
    }
    out
}
