//! `uavcj solve`: the exact Markov perfect equilibrium of one scenario.

use std::fmt::Write as _;
use std::time::Instant;

use clap::Args;
use serde_json::json;

use crate::cli::LpArg;
use crate::game::params::GAME_PARAM_KEYS;
use crate::game::Game;
use crate::lp::{Backend, SolverName};
use crate::referee::joint::Equilibrium;

/// How many of Red's most likely joint actions to list.
const TOP_ACTIONS: usize = 5;

fn param_help() -> String {
    let mut s = String::from("Game parameters for --set (scenario-file values are overridden):\n");
    for (k, what) in GAME_PARAM_KEYS {
        let _ = writeln!(s, "  {k:<13} {what}");
    }
    let _ = write!(
        s,
        "\nLP solvers for --lp-solver: {}.\nWithout --lp or --lp-solver the equilibrium is solved by `native` \
         (games with at most {} Blue actions; microlp beyond).",
        SolverName::help_list(),
        crate::lp::NATIVE_MAX_COLS
    );
    s
}

#[derive(Debug, Args)]
#[command(after_help = param_help())]
pub struct SolveArgs {
    /// Built-in scenario (3v3, 4v4, 5v5, 2v2-toy) or a path to a scenario TOML file.
    #[arg(long, value_name = "NAME|FILE")]
    pub scenario: String,

    /// LP method for the per-state matrix games, with its generic solver
    /// (ds: microlp, ipm: clarabel; HiGHS with --features highs).
    #[arg(long, value_enum, conflicts_with = "lp_solver")]
    pub lp: Option<LpArg>,

    #[command(flatten)]
    pub shared: crate::cli::SharedFlags,

    /// The LP form (SPEC §1.8): `factored` solves each stage game on Red's
    /// per-jammer marginals by row generation (any swarm size, additive
    /// physics only); `joint` solves the paper's LP over all N^M joint
    /// actions (at most 2^20). Default: factored under `physics = "jsr"`,
    /// joint under the other physics.
    #[arg(long, value_enum)]
    pub form: Option<Form>,

    /// Print one JSON object instead of tables.
    #[arg(long)]
    pub json: bool,
}

/// `--form` (config key `lp_form`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Form {
    Factored,
    Joint,
}

impl Form {
    fn as_str(self) -> &'static str {
        match self {
            Form::Factored => "factored",
            Form::Joint => "joint",
        }
    }
}

/// What `solve` prints, from either form.
struct Solved {
    form: Form,
    values: ndarray::Array2<f64>,
    blue_s0: Vec<f64>,
    /// Per-jammer marginals at s_0, `[i][k]`.
    marginals_s0: Vec<Vec<f64>>,
    /// Red's most likely joint actions at s_0: (targets, probability).
    top_s0: Vec<(Vec<usize>, f64)>,
    lp_method: crate::lp::LpMethod,
    lp_solver: &'static str,
    /// Rounds of row generation (factored form).
    rounds: Option<usize>,
    /// The factored form's certified bound on |V − V*| at t = 0.
    value_error_bound: Option<f64>,
}

fn solved_joint(game: &Game, eq: &Equilibrium) -> Solved {
    let s0 = game.initial_state();
    let x = eq.red.at(s0);
    Solved {
        form: Form::Joint,
        values: eq.values.clone(),
        blue_s0: eq.blue.at(s0).to_vec(),
        marginals_s0: red_marginals(game, x),
        top_s0: top_actions(x, TOP_ACTIONS)
            .into_iter()
            .map(|(a, p)| (game.decode(a), p))
            .collect(),
        lp_method: eq.lp_method,
        lp_solver: eq.lp_solver,
        rounds: None,
        value_error_bound: None,
    }
}

fn solved_factored(
    game: &Game,
    eq: &crate::referee::factored::FactoredEquilibrium,
    backend: Backend,
) -> Solved {
    let s0 = game.initial_state();
    let mut top = eq.support_s0.clone();
    top.sort_by(|a, b| b.1.total_cmp(&a.1).then_with(|| a.0.cmp(&b.0)));
    top.truncate(TOP_ACTIONS);
    Solved {
        form: Form::Factored,
        values: eq.values.clone(),
        blue_s0: eq.blue_at(game, s0).to_vec(),
        marginals_s0: eq
            .marginals(game, s0)
            .chunks(game.blue_count())
            .map(<[f64]>::to_vec)
            .collect(),
        top_s0: top,
        lp_method: backend.method(),
        lp_solver: eq.lp_solver,
        rounds: Some(eq.rounds),
        value_error_bound: Some(eq.value_error_bound),
    }
}

/// Red's per-jammer target marginals at a strategy x: `marg[i][j]` = P(a_i = j).
pub fn red_marginals(game: &Game, x: &[f64]) -> Vec<Vec<f64>> {
    game.jammer_marginals(x)
        .chunks(game.blue_count())
        .map(<[f64]>::to_vec)
        .collect()
}

/// Red's most likely joint actions: (index, probability), most likely first.
pub fn top_actions(x: &[f64], k: usize) -> Vec<(usize, f64)> {
    let mut idx: Vec<usize> = (0..x.len()).collect();
    idx.sort_by(|&a, &b| x[b].total_cmp(&x[a]).then(a.cmp(&b)));
    idx.into_iter()
        .take(k)
        .filter(|&a| x[a] > 0.0)
        .map(|a| (a, x[a]))
        .collect()
}

pub fn run(args: &SolveArgs) -> crate::Result<()> {
    let game = Game::from_spec(&args.scenario, &args.shared.set)?;
    let backend = match (args.lp, args.shared.lp_solver) {
        (Some(lp), _) => Backend::for_method(lp.into()),
        (None, Some(name)) => Backend::choose(crate::lp::LpMethod::Ds, Some(name))?,
        (None, None) => Backend::referee(game.blue_count()),
    };
    let form = args.form.unwrap_or(if game.physics().is_additive() {
        Form::Factored
    } else {
        Form::Joint
    });
    let solution = solve(&game, form, backend)?;
    if args.json {
        println!("{}", solution.to_json(&game));
    } else {
        print!("{}", to_text(&game, &solution.solved, solution.seconds));
    }
    Ok(())
}

/// An exact solve as `solve` reports it: the summary printed at s_0 and
/// both sides' strategies at every state (the Python binding returns them).
pub struct Solution {
    solved: Solved,
    seconds: f64,
    /// Red's per-jammer marginals at every state, index ((t·N + h)·M + i)·N + k.
    pub red_marginals: Vec<f64>,
    /// Blue's strategy at every state, index (t·N + h)·N + b.
    pub blue: Vec<f64>,
}

impl Solution {
    /// The object `solve --json` prints.
    pub fn to_json(&self, game: &Game) -> serde_json::Value {
        to_json(game, &self.solved, self.seconds)
    }
}

/// Solves `game` exactly in `form` with `backend`.
pub fn solve(game: &Game, form: Form, backend: Backend) -> crate::Result<Solution> {
    let started = Instant::now();
    let (solved, red_marginals, blue) = match form {
        Form::Joint => {
            let eq = crate::referee::joint::solve_equilibrium_reporting(game, backend)?;
            let states = (0..game.steps()).flat_map(|t| {
                (0..game.blue_count()).map(move |head| crate::game::State { t, head })
            });
            let (mut red, mut blue) = (Vec::new(), Vec::new());
            for s in states {
                red.extend(game.jammer_marginals(eq.red.at(s)));
                blue.extend_from_slice(eq.blue.at(s));
            }
            (solved_joint(game, &eq), red, blue)
        }
        Form::Factored => {
            let eq = crate::referee::factored::solve_equilibrium(game, backend)?;
            let solved = solved_factored(game, &eq, backend);
            (solved, eq.red, eq.blue)
        }
    };
    Ok(Solution {
        solved,
        seconds: started.elapsed().as_secs_f64(),
        red_marginals,
        blue,
    })
}

fn to_json(game: &Game, eq: &Solved, seconds: f64) -> serde_json::Value {
    let s0 = game.initial_state();
    let values: Vec<Vec<f64>> = (0..game.steps())
        .map(|t| eq.values.row(t).to_vec())
        .collect();
    let joint = game.num_actions() > 0;
    let top: Vec<_> = eq
        .top_s0
        .iter()
        .map(|(targets, p)| {
            let action = joint.then(|| game.encode(targets));
            json!({"action": action, "targets": targets, "probability": p})
        })
        .collect();
    json!({
        "scenario": game.name(),
        "red_jammers": game.red_count(),
        "blue_nodes": game.blue_count(),
        "steps": game.steps(),
        "actions": joint.then(|| game.num_actions()),
        "initial_head": s0.head,
        "physics": game.physics().as_str(),
        "value_s0": eq.values[[s0.t, s0.head]],
        "values": values,
        "blue_strategy_s0": eq.blue_s0,
        "red_marginals_s0": eq.marginals_s0,
        "red_top_actions_s0": top,
        "lp_form": eq.form.as_str(),
        "lp_method": eq.lp_method,
        "lp_solver": eq.lp_solver,
        "lp_solves": game.steps() * game.blue_count(),
        "row_generation_rounds": eq.rounds,
        "value_error_bound": eq.value_error_bound,
        "solve_seconds": seconds,
        "params": game.params(),
    })
}

fn to_text(game: &Game, eq: &Solved, seconds: f64) -> String {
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
            "factored form, {r} rounds of row generation, restricted games by {}",
            eq.lp_solver
        ),
        None => format!("joint form, LP {} ({})", eq.lp_method, eq.lp_solver),
    };
    let _ = writeln!(
        o,
        "{how}: {} matrix games solved in {seconds:.3} s\n",
        game.steps() * n
    );
    let bound = eq
        .value_error_bound
        .map_or(String::new(), |b| format!(", certified within ±{b:.1e}"));
    let _ = writeln!(
        o,
        "V*_0(s_0) = {:.6}   (s_0 = (t=0, h={}){bound})\n",
        eq.values[[s0.t, s0.head]],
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
    for (b, p) in eq.blue_s0.iter().enumerate() {
        let _ = write!(o, "  B{b} {p:.4}");
    }
    let _ = writeln!(
        o,
        "\n\nRed equilibrium strategy at s_0, per-jammer target marginals P(a_i = j):"
    );
    let _ = write!(o, "{:>6}", "");
    for j in 0..n {
        let _ = write!(o, " {:>7}", format!("B{j}"));
    }
    o.push('\n');
    for (i, row) in eq.marginals_s0.iter().enumerate() {
        let _ = write!(o, "{:>6}", format!("J{i}"));
        for p in row {
            let _ = write!(o, " {p:>7.4}");
        }
        o.push('\n');
    }
    let _ = writeln!(o, "top joint actions:");
    for (targets, p) in &eq.top_s0 {
        let text: Vec<String> = targets
            .iter()
            .enumerate()
            .map(|(i, j)| format!("J{i}→B{j}"))
            .collect();
        let index = if game.num_actions() > 0 {
            format!("a = {:<5} ", game.encode(targets))
        } else {
            String::new()
        };
        let _ = writeln!(o, "  p = {p:.4}  {index}({})", text.join(", "));
    }
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn marginals_and_top_actions() {
        let game = Game::from_spec("2v2-toy", &[]).unwrap();
        // a=1 is (J0→B1, J1→B0), a=2 is (J0→B0, J1→B1).
        let x = [0.0, 0.75, 0.25, 0.0];
        let marg = red_marginals(&game, &x);
        assert_eq!(marg, vec![vec![0.25, 0.75], vec![0.75, 0.25]]);
        assert_eq!(top_actions(&x, 5), vec![(1, 0.75), (2, 0.25)]);
    }
}
