//! `uavcj solve`: the exact Markov perfect equilibrium of one scenario.

use std::fmt::Write as _;

use clap::Args;

use crate::cli::LpArg;
use crate::game::Game;
use crate::game::params::GAME_PARAM_KEYS;
use crate::lp::{Backend, SolverName};
use crate::referee::{self, LpForm};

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

    /// The LP form (SPEC §1.8, §1.11): `factored` solves each stage game on
    /// Red's per-jammer marginals by row generation (any swarm size,
    /// additive physics only); `joint` solves the paper's LP over all N^M
    /// joint actions (at most 2^20); `partition` solves by row generation
    /// with Red's exact best response (any physics, any size its search
    /// finishes). Default: factored under `physics = "jsr"`; under the other
    /// physics joint up to 4096 joint actions, partition beyond.
    #[arg(long, value_parser = parse_form, value_name = "factored|joint|partition")]
    pub form: Option<LpForm>,

    /// Print one JSON object instead of tables.
    #[arg(long)]
    pub json: bool,
}

/// `--form`: a form's config spelling.
fn parse_form(s: &str) -> std::result::Result<LpForm, String> {
    s.parse()
}

pub fn run(args: &SolveArgs) -> crate::Result<()> {
    let game = Game::from_spec(&args.scenario, &args.shared.set)?;
    let backend = Backend::for_solve(args.lp.map(Into::into), args.shared.lp_solver)?;
    let solution = referee::solve(&game, args.form, backend)?;
    if args.json {
        println!("{}", solution.to_json(&game));
    } else {
        print!("{}", solution.to_text(&game));
    }
    Ok(())
}
