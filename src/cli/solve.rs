//! `uavcj solve`: the exact Markov perfect equilibrium of one scenario.

use std::fmt::Write as _;
use std::time::Instant;

use clap::Args;
use serde_json::json;

use crate::cli::{LpArg, parse_solver};
use crate::config::GAME_PARAM_KEYS;
use crate::exact::Equilibrium;
use crate::game::Game;
use crate::lp::{Backend, SolverName};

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

    /// The LP solver by name (list below); default: native.
    #[arg(long, value_name = "NAME", value_parser = parse_solver)]
    pub lp_solver: Option<SolverName>,

    /// Override a game parameter, e.g. --set gamma=0.95 (repeatable; keys below).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,

    /// Print one JSON object instead of tables.
    #[arg(long)]
    pub json: bool,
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
    let game = Game::from_spec(&args.scenario, &args.set)?;
    let backend = match (args.lp, args.lp_solver) {
        (Some(lp), _) => Backend::for_method(lp.into()),
        (None, Some(name)) => Backend::choose(crate::lp::LpMethod::Ds, Some(name))?,
        (None, None) => Backend::referee(game.blue_count()),
    };
    let started = Instant::now();
    let eq = crate::exact::solve_equilibrium_reporting(&game, backend)?;
    let seconds = started.elapsed().as_secs_f64();
    if args.json {
        println!("{}", to_json(&game, &eq, seconds));
    } else {
        print!("{}", to_text(&game, &eq, seconds));
    }
    Ok(())
}

fn to_json(game: &Game, eq: &Equilibrium, seconds: f64) -> serde_json::Value {
    let s0 = game.initial_state();
    let x = eq.red.at(s0);
    let values: Vec<Vec<f64>> = (0..game.steps())
        .map(|t| eq.values.row(t).to_vec())
        .collect();
    let top: Vec<_> = top_actions(x, TOP_ACTIONS)
        .into_iter()
        .map(|(a, p)| json!({"action": a, "targets": game.decode(a), "probability": p}))
        .collect();
    json!({
        "scenario": game.name(),
        "red_jammers": game.red_count(),
        "blue_nodes": game.blue_count(),
        "steps": game.steps(),
        "actions": game.num_actions(),
        "initial_head": s0.head,
        "value_s0": eq.value(s0),
        "values": values,
        "blue_strategy_s0": eq.blue.at(s0),
        "red_marginals_s0": red_marginals(game, x),
        "red_top_actions_s0": top,
        "lp_method": eq.lp_method,
        "lp_solver": eq.lp_solver,
        "lp_solves": game.steps() * game.blue_count(),
        "solve_seconds": seconds,
        "params": game.params(),
    })
}

fn to_text(game: &Game, eq: &Equilibrium, seconds: f64) -> String {
    let (m, n) = (game.red_count(), game.blue_count());
    let s0 = game.initial_state();
    let mut o = String::new();
    let _ = writeln!(
        o,
        "scenario {}: {m} jammers vs {n} Blue nodes, T = {} steps, |A| = {} joint Red actions",
        game.name(),
        game.steps(),
        game.num_actions()
    );
    let _ = writeln!(
        o,
        "LP {} ({}): {} matrix games solved in {seconds:.3} s\n",
        eq.lp_method,
        eq.lp_solver,
        game.steps() * n
    );
    let _ = writeln!(
        o,
        "V*_0(s_0) = {:.6}   (s_0 = (t=0, h={}))\n",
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
    for (b, p) in eq.blue.at(s0).iter().enumerate() {
        let _ = write!(o, "  B{b} {p:.4}");
    }
    let x = eq.red.at(s0);
    let _ = writeln!(
        o,
        "\n\nRed equilibrium strategy at s_0, per-jammer target marginals P(a_i = j):"
    );
    let _ = write!(o, "{:>6}", "");
    for j in 0..n {
        let _ = write!(o, " {:>7}", format!("B{j}"));
    }
    o.push('\n');
    for (i, row) in red_marginals(game, x).iter().enumerate() {
        let _ = write!(o, "{:>6}", format!("J{i}"));
        for p in row {
            let _ = write!(o, " {p:>7.4}");
        }
        o.push('\n');
    }
    let _ = writeln!(o, "top joint actions:");
    for (a, p) in top_actions(x, TOP_ACTIONS) {
        let targets: Vec<String> = game
            .decode(a)
            .iter()
            .enumerate()
            .map(|(i, j)| format!("J{i}→B{j}"))
            .collect();
        let _ = writeln!(o, "  p = {p:.4}  a = {a:<5} ({})", targets.join(", "));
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
