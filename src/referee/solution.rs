//! One exact solve as every caller reports it — `uavcj solve`, the Python
//! binding's `solve` — in whichever form [`LpForm::for_game`] picks (or the
//! caller names): the value table, both sides' equilibrium strategies at
//! every state (Red's as its support of joint actions, and as per-jammer
//! marginals), and how it was solved.

use std::fmt::Write as _;
use std::time::Instant;

use ndarray::Array2;
use serde_json::json;

use super::{LpForm, factored, joint, partition, states};
use crate::error::Result;
use crate::game::{Game, State};
use crate::lp::{Backend, LpMethod};

/// An exact equilibrium with what produced it.
#[derive(Debug, Clone)]
pub struct Solution {
    pub form: LpForm,
    /// V*_t(h), shape (T+1)×N (row T is zero).
    pub values: Array2<f64>,
    /// Red's equilibrium at every state (index t·N + h): joint actions with
    /// positive probability, as each jammer's target.
    pub red_support: Vec<Vec<(Vec<usize>, f64)>>,
    /// Red's per-jammer marginals of that equilibrium at every state, index
    /// ((t·N + h)·M + i)·N + k. Their product is an equilibrium only where
    /// the reward is a sum over jammers ([`Solution::marginals_are_equilibrium`]).
    pub red_marginals: Vec<f64>,
    /// Blue's strategy at every state, index (t·N + h)·N + b.
    pub blue: Vec<f64>,
    pub lp_method: LpMethod,
    pub lp_solver: &'static str,
    /// Rounds of row generation (factored and partition forms).
    pub rounds: Option<usize>,
    /// A certified bound on |V − V*| at t = 0 (factored and partition forms).
    pub value_error_bound: Option<f64>,
    /// Wall seconds of the solve.
    pub seconds: f64,
    /// Whether the product of Red's marginals is itself an equilibrium.
    pub marginals_are_equilibrium: bool,
}

/// Solves `game` exactly: in `form` (unset: [`LpForm::for_game`]) with
/// `backend` (unset: [`Backend::referee`]).
pub fn solve(game: &Game, form: Option<LpForm>, backend: Option<Backend>) -> Result<Solution> {
    let form = form.unwrap_or_else(|| LpForm::for_game(game));
    let backend = backend.unwrap_or_else(|| Backend::referee(game.blue_count()));
    if form == LpForm::Joint
        && backend == Backend::Native
        && game.blue_count() > crate::lp::NATIVE_MAX_COLS
    {
        return Err(crate::error::Error::input(
            "key `lp_solver` (`--lp-solver`)",
            format!(
                "the native solver takes games of at most {} Blue actions, and the joint form's \
                 stage games have N = {}; leave the solver unset (microlp) or use another",
                crate::lp::NATIVE_MAX_COLS,
                game.blue_count()
            ),
        ));
    }
    let started = Instant::now();
    let (m, n) = (game.red_count(), game.blue_count());
    let mut solution = match form {
        LpForm::Joint => {
            let eq = joint::solve_equilibrium_reporting(game, backend)?;
            let (mut support, mut marginals, mut blue) = (Vec::new(), Vec::new(), Vec::new());
            for s in states(game) {
                let x = eq.red.at(s);
                support.push(
                    x.iter()
                        .enumerate()
                        .filter(|(_, p)| **p > 0.0)
                        .map(|(a, p)| (game.decode(a), *p))
                        .collect(),
                );
                marginals.extend(game.jammer_marginals(x));
                blue.extend_from_slice(eq.blue.at(s));
            }
            Solution {
                form,
                values: eq.values,
                red_support: support,
                red_marginals: marginals,
                blue,
                lp_method: eq.lp_method,
                lp_solver: eq.lp_solver,
                rounds: None,
                value_error_bound: None,
                seconds: 0.0,
                marginals_are_equilibrium: false,
            }
        }
        LpForm::Factored => {
            let eq = factored::solve_equilibrium(game, backend)?;
            let (support, marginals) = (eq.support, eq.red);
            let sol = (eq.values, eq.blue, eq.lp_solver, eq.rounds, eq.value_error_bound);
            row_generated(form, backend, support, marginals, sol)
        }
        LpForm::Partition => {
            let eq = partition::solve_equilibrium(game, backend)?;
            let (support, marginals) = (eq.support, eq.marginals);
            let sol = (eq.values, eq.blue, eq.lp_solver, eq.rounds, eq.value_error_bound);
            row_generated(form, backend, support, marginals, sol)
        }
    };
    debug_assert_eq!(solution.red_marginals.len(), game.steps() * n * m * n);
    solution.marginals_are_equilibrium = game.physics().is_additive();
    solution.seconds = started.elapsed().as_secs_f64();
    Ok(solution)
}

/// What a row-generation form solved: values, Blue, the restricted games'
/// solver, rounds and the certified bound.
type RowGenerated = (Array2<f64>, Vec<f64>, &'static str, usize, f64);

/// A factored or partition solve as a [`Solution`].
fn row_generated(
    form: LpForm,
    backend: Backend,
    red_support: Vec<Vec<(Vec<usize>, f64)>>,
    red_marginals: Vec<f64>,
    (values, blue, lp_solver, rounds, bound): RowGenerated,
) -> Solution {
    Solution {
        form,
        values,
        red_support,
        red_marginals,
        blue,
        lp_method: backend.method(),
        lp_solver,
        rounds: Some(rounds),
        value_error_bound: Some(bound),
        seconds: 0.0,
        marginals_are_equilibrium: false,
    }
}

impl Solution {
    /// V*_t(h).
    pub fn value(&self, s: State) -> f64 {
        self.values[[s.t, s.head]]
    }

    /// Red's support at s.
    pub fn support_at(&self, game: &Game, s: State) -> &[(Vec<usize>, f64)] {
        &self.red_support[s.t * game.blue_count() + s.head]
    }

    /// Red's marginals at s, entry i·N + k.
    pub fn marginals_at(&self, game: &Game, s: State) -> &[f64] {
        let (m, n) = (game.red_count(), game.blue_count());
        let k = (s.t * n + s.head) * m * n;
        &self.red_marginals[k..k + m * n]
    }

    /// Blue's strategy at s.
    pub fn blue_at(&self, game: &Game, s: State) -> &[f64] {
        let n = game.blue_count();
        let k = (s.t * n + s.head) * n;
        &self.blue[k..k + n]
    }

    /// Red's `k` most likely joint actions at s, most likely first (ties by
    /// the targets).
    pub fn top_at(&self, game: &Game, s: State, k: usize) -> Vec<(Vec<usize>, f64)> {
        let mut top = self.support_at(game, s).to_vec();
        top.sort_by(|a, b| b.1.total_cmp(&a.1).then_with(|| a.0.cmp(&b.0)));
        top.truncate(k);
        top
    }

    /// The object `solve --json` prints (and the Python binding returns):
    /// the summary at s_0, every value, and Red's support at every state.
    pub fn to_json(&self, game: &Game) -> serde_json::Value {
        let s0 = game.initial_state();
        let n = game.blue_count();
        let values: Vec<Vec<f64>> = (0..game.steps())
            .map(|t| self.values.row(t).to_vec())
            .collect();
        let joint = game.num_actions() > 0;
        let rows = |rows: &[(Vec<usize>, f64)]| -> Vec<serde_json::Value> {
            rows.iter()
                .map(|(targets, p)| {
                    let action = joint.then(|| game.encode(targets));
                    json!({"action": action, "targets": targets, "probability": p})
                })
                .collect()
        };
        let support: Vec<Vec<Vec<serde_json::Value>>> = (0..game.steps())
            .map(|t| {
                (0..n)
                    .map(|head| rows(self.support_at(game, State { t, head })))
                    .collect()
            })
            .collect();
        let marginals_s0: Vec<Vec<f64>> = self
            .marginals_at(game, s0)
            .chunks(n)
            .map(<[f64]>::to_vec)
            .collect();
        json!({
            "scenario": game.name(),
            "red_jammers": game.red_count(),
            "blue_nodes": n,
            "steps": game.steps(),
            "actions": joint.then(|| game.num_actions()),
            "initial_head": s0.head,
            "physics": game.physics().as_str(),
            "value_s0": self.value(s0),
            "values": values,
            "blue_strategy_s0": self.blue_at(game, s0),
            "red_marginals_s0": marginals_s0,
            "red_marginals_are_equilibrium": self.marginals_are_equilibrium,
            "red_top_actions_s0": rows(&self.top_at(game, s0, TOP_ACTIONS)),
            "red_support": support,
            "lp_form": self.form.as_str(),
            "lp_method": self.lp_method,
            "lp_solver": self.lp_solver,
            "lp_solves": game.steps() * n,
            "row_generation_rounds": self.rounds,
            "value_error_bound": self.value_error_bound,
            "solve_seconds": self.seconds,
            "params": game.params(),
        })
    }

    /// The tables `solve` prints: the game, how it was solved, V*_0(s_0),
    /// the value table, and both sides' equilibrium strategies at s_0.
    pub fn to_text(&self, game: &Game) -> String {
        let eq = self;
        let (m, n) = (game.red_count(), game.blue_count());
        let s0 = game.initial_state();
        let mut o = String::new();
        let actions = if game.num_actions() > 0 {
            game.num_actions().to_string()
        } else {
            format!("{n}^{m}")
        };
        let _ = writeln!(
            o,
            "scenario {}: {m} jammers vs {n} Blue nodes, T = {} steps, |A| = {actions} joint Red actions",
            game.name(),
            game.steps(),
        );
        let how = match eq.rounds {
            Some(r) => format!(
                "{} form, {r} rounds of row generation, restricted games by {}",
                eq.form.as_str(),
                eq.lp_solver
            ),
            None => format!("joint form, LP {} ({})", eq.lp_method, eq.lp_solver),
        };
        let _ = writeln!(
            o,
            "{how}: {} matrix games solved in {:.3} s\n",
            game.steps() * n,
            eq.seconds
        );
        let bound = eq
            .value_error_bound
            .map_or(String::new(), |b| format!(", certified within ±{b:.1e}"));
        let _ = writeln!(
            o,
            "V*_0(s_0) = {:.6}   (s_0 = (t=0, h={}){bound})\n",
            eq.value(s0),
            s0.head
        );
        let _ = writeln!(o, "value table V*_t(h):");
        let _ = write!(o, "{:>4}", "t");
        for h in 0..n {
            let _ = write!(o, " {:>12}", format!("h={h}"));
        }
        o.push('\n');
        for t in 0..game.steps() {
            let _ = write!(o, "{t:>4}");
            for h in 0..n {
                let _ = write!(o, " {:>12.6}", eq.values[[t, h]]);
            }
            o.push('\n');
        }
        let _ = writeln!(
            o,
            "\nBlue equilibrium strategy at s_0 (probability of each new head):"
        );
        for (b, p) in eq.blue_at(game, s0).iter().enumerate() {
            let _ = write!(o, "  B{b} {p:.4}");
        }
        let what = if eq.marginals_are_equilibrium {
            "Red equilibrium strategy at s_0, per-jammer target marginals P(a_i = j):"
        } else {
            "Red equilibrium's per-jammer target marginals at s_0, P(a_i = j) (their product is \
             not an equilibrium under this physics: Red plays the joint actions below):"
        };
        let _ = writeln!(o, "\n\n{what}");
        let _ = write!(o, "{:>6}", "");
        for j in 0..n {
            let _ = write!(o, " {:>7}", format!("B{j}"));
        }
        o.push('\n');
        for (i, row) in eq.marginals_at(game, s0).chunks(n).enumerate() {
            let _ = write!(o, "{:>6}", format!("J{i}"));
            for p in row {
                let _ = write!(o, " {p:>7.4}");
            }
            o.push('\n');
        }
        let _ = writeln!(o, "top joint actions:");
        for (targets, p) in eq.top_at(game, s0, TOP_ACTIONS) {
            let text: Vec<String> = targets
                .iter()
                .enumerate()
                .map(|(i, j)| format!("J{i}→B{j}"))
                .collect();
            let index = if game.num_actions() > 0 {
                format!("a = {:<5} ", game.encode(&targets))
            } else {
                String::new()
            };
            let _ = writeln!(o, "  p = {p:.4}  {index}({})", text.join(", "));
        }
        o
    }
}

/// How many of Red's most likely joint actions the summary lists.
pub const TOP_ACTIONS: usize = 5;
