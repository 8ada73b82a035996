//! The physics models of SPEC §1.10 against independent sources: the
//! SPEC's worked values on 2v2-toy; every reward r(t, h, a, b) against the
//! formulas recomputed here from the UAVs' positions; every stage game of
//! the joint solve certified by both strategies on payoffs enumerated pair
//! by pair; `jsr` unchanged bit for bit; and every part that assumes a sum
//! over jammers refusing the other physics, naming `physics`.

use std::process::Command;

use uavcj::game::Physics;
use uavcj::game::{Game, State};
use uavcj::learn::{Algorithm, NullObserver};
use uavcj::lp::Backend;
use uavcj::referee::joint;
use uavcj::referee::product::ProductPolicy;
use uavcj::referee::{self, LpForm, RedTable, Referee, factored};
use uavcj::run::{self, RunConfig};
use uavcj::store::Results;

const BIN: &str = env!("CARGO_BIN_EXE_uavcj");

fn game(scenario: &str, physics: &str) -> Game {
    Game::from_spec(scenario, &[format!("physics={physics}")]).expect("valid game")
}

fn dist(p: [f64; 2], q: [f64; 2]) -> f64 {
    ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt()
}

/// r(t, h, a, b) written out from SPEC §1.4 and §1.10, from positions only.
fn reward_by_hand(g: &Game, t: usize, h: usize, a: usize, b: usize) -> f64 {
    let p = g.params();
    let (m, n) = (g.red_count(), g.blue_count());
    let (red, blue) = (g.red_positions(t), g.blue_positions(t));
    let targets: Vec<usize> = (0..m).map(|i| (a / n.pow(i as u32)) % n).collect();
    let mut r = if b != h { p.switch_cost } else { 0.0 };
    for j in 0..n {
        let sig = if j == b {
            (0..n)
                .filter(|&k| k != b)
                .map(|k| dist(blue[b], blue[k]))
                .fold(0.0, f64::max)
        } else {
            dist(blue[j], blue[b])
        };
        let jsr: f64 = (0..m)
            .filter(|&i| targets[i] == j)
            .map(|i| p.power_ratio * (sig / dist(red[i], blue[j])).powf(p.alpha))
            .sum();
        let omega = if j == b { p.w_head } else { p.w_member };
        let f = match p.physics {
            Physics::Jsr => jsr,
            Physics::Outage => f64::from(u8::from(jsr >= p.jsr_threshold)),
            Physics::Rate => {
                let snr = p.snr_1km * (1.0 / sig).powf(p.alpha);
                let sinr = 1.0 / (1.0 / snr + jsr);
                (1.0 + snr).log2() - (1.0 + sinr).log2()
            }
        };
        r += omega * f;
    }
    r
}

/// SPEC §1.10's worked example, on every compiled LP backend.
#[test]
fn spec_worked_values_on_2v2_toy() {
    for (physics, v00, v40) in [("outage", 7.351493, 1.5), ("rate", 52.564184, 10.787266)] {
        let g = game("2v2-toy", physics);
        for &backend in Backend::compiled() {
            let eq = joint::solve_equilibrium(&g, backend).expect("joint solve");
            assert!(
                (eq.values[[0, 0]] - v00).abs() < 1e-6,
                "{physics} {backend:?}: V*_0(0) = {}",
                eq.values[[0, 0]]
            );
            assert!(
                (eq.values[[4, 0]] - v40).abs() < 1e-6,
                "{physics} {backend:?}: V*_4(0) = {}",
                eq.values[[4, 0]]
            );
        }
    }
}

/// Every reward of every state and joint action, in all three of the
/// game's paths (by joint index, by targets, the stage matrix), equals the
/// formula written out here.
#[test]
fn rewards_match_the_formulas_pair_by_pair() {
    for physics in ["jsr", "outage", "rate"] {
        for scenario in ["2v2-toy", "3v3", "line-3v4"] {
            let g = game(scenario, physics);
            let mut worst = 0.0f64;
            for t in 0..g.steps() {
                for h in 0..g.blue_count() {
                    let zero = vec![0.0; g.blue_count()];
                    let stage = joint::stage_matrix(&g, State { t, head: h }, &zero);
                    for a in 0..g.num_actions() {
                        for b in 0..g.blue_count() {
                            let truth = reward_by_hand(&g, t, h, a, b);
                            let targets = g.decode(a);
                            for got in [
                                g.reward(t, h, a, b),
                                g.reward_targets(t, h, &targets, b),
                                stage[[a, b]],
                            ] {
                                worst = worst.max((got - truth).abs() / truth.abs().max(1.0));
                            }
                        }
                    }
                }
            }
            assert!(worst < 1e-12, "{physics} {scenario}: worst {worst:e}");
        }
    }
}

/// Under `jsr` named explicitly the game is the default game, bit for bit.
#[test]
fn jsr_is_the_default_bit_for_bit() {
    for scenario in ["3v3", "line-4v5"] {
        let default = Game::from_spec(scenario, &[]).unwrap();
        let named = game(scenario, "jsr");
        assert_eq!(default.physics(), Physics::Jsr);
        for t in 0..default.steps() {
            assert_eq!(default.jam_step(t), named.jam_step(t));
            for h in 0..default.blue_count() {
                assert_eq!(default.reward_matrix(t, h), named.reward_matrix(t, h));
            }
        }
    }
}

/// The joint solve's strategies certify its value at every state of the
/// non-additive games, on stage payoffs enumerated here pair by pair
/// (the formula above plus γ·V*_{t+1}); and both strategies are
/// unexploitable for the referee's own evaluation.
#[test]
fn joint_solves_are_certified_by_both_strategies() {
    for physics in ["outage", "rate"] {
        for scenario in ["2v2-toy", "3v3", "line-2v3", "line-3v2", "4v4"] {
            let g = game(scenario, physics);
            let eq = joint::solve_equilibrium(&g, Backend::referee(g.blue_count())).unwrap();
            let n = g.blue_count();
            for t in 0..g.steps() {
                for h in 0..n {
                    let s = State { t, head: h };
                    let (x, y) = (eq.red.at(s), eq.blue.at(s));
                    let payoff = |a: usize, b: usize| {
                        reward_by_hand(&g, t, h, a, b) + g.gamma() * eq.values[[t + 1, b]]
                    };
                    let lower = (0..n)
                        .map(|b| {
                            (0..g.num_actions())
                                .map(|a| x[a] * payoff(a, b))
                                .sum::<f64>()
                        })
                        .fold(f64::INFINITY, f64::min);
                    let upper = (0..g.num_actions())
                        .map(|a| (0..n).map(|b| y[b] * payoff(a, b)).sum::<f64>())
                        .fold(f64::NEG_INFINITY, f64::max);
                    let v = eq.values[[t, h]];
                    let tol = 1e-9 * v.abs().max(1.0);
                    assert!(
                        lower >= v - tol && upper <= v + tol,
                        "{physics} {scenario} ({t}, {h}): {lower} ≤ {v} ≤ {upper}"
                    );
                }
            }
            let v0 = eq.value(g.initial_state());
            let red = joint::red_exploitability(&g, &eq, &eq.red).unwrap();
            let blue = joint::blue_exploitability(&g, &eq, &eq.blue).unwrap();
            assert!(
                red.abs() < 1e-9 * v0 && blue.abs() < 1e-9 * v0,
                "{red} {blue}"
            );
        }
    }
}

/// The physics change the game: a threshold makes concentration pay, a
/// concave rate spreading — the three equilibria differ at s_0.
#[test]
fn the_three_physics_are_different_games() {
    let v: Vec<f64> = ["jsr", "outage", "rate"]
        .iter()
        .map(|p| {
            let g = game("3v3", p);
            joint::solve_equilibrium(&g, Backend::Native)
                .unwrap()
                .value(g.initial_state())
        })
        .collect();
    assert!(
        (v[0] - v[1]).abs() > 1.0 && (v[0] - v[2]).abs() > 1.0 && (v[1] - v[2]).abs() > 1.0,
        "{v:?}"
    );
}

fn assert_refuses<T: std::fmt::Debug>(what: &str, r: uavcj::Result<T>, needles: &[&str]) {
    let message = r.expect_err(what).to_string();
    for needle in needles {
        assert!(
            message.contains(needle),
            "{what}: `{needle}` not in: {message}"
        );
    }
}

/// Every part that assumes a sum over jammers refuses, naming `physics`
/// (product policies and Red's best response are judged under any physics:
/// tests/it/partition.rs).
#[test]
fn additive_parts_refuse_other_physics() {
    for physics in ["outage", "rate"] {
        let g = game("3v3", physics);
        assert_refuses(
            "factored solve",
            factored::solve_equilibrium(&g, Backend::Native),
            &["physics", physics, "joint"],
        );
        assert_refuses(
            "factored referee",
            Referee::solve(&g, LpForm::Factored),
            &["physics", "joint"],
        );
        // Runs: the factored referee, the additive learners.
        let refuse_run = |algorithm: Algorithm, sets: &[&str], needles: &[&str]| {
            let mut keys = vec![format!("physics={physics}")];
            keys.extend(sets.iter().map(|s| s.to_string()));
            let config = RunConfig {
                scenario: "3v3".into(),
                algorithm,
                ..RunConfig::default()
            }
            .with_overrides(&keys)
            .unwrap();
            assert_refuses(
                &format!("{algorithm:?} run"),
                config.resolve("test"),
                needles,
            );
        };
        refuse_run(
            Algorithm::M2ac,
            &["lp_form=factored"],
            &["physics", "lp_form = \"partition\""],
        );
        refuse_run(Algorithm::Mmd, &["lp_form=joint"], &["physics", "MMD"]);
        refuse_run(Algorithm::Lsvi, &["lp_form=joint"], &["physics", "LSVI"]);
        refuse_run(
            Algorithm::M2dqn,
            &["lp_form=joint"],
            &["physics", "m2dqn.head = \"dense\""],
        );
        refuse_run(
            Algorithm::M2dqn,
            &["lp_form=joint", "m2dqn.lp_form=factored"],
            &["physics"],
        );
    }
}

/// The per-jammer accessors are a programming error under another physics.
#[test]
#[should_panic(expected = "non-additive")]
fn separable_terms_do_not_exist_under_outage() {
    let g = game("3v3", "outage");
    let _ = g.jam_step(0);
}

/// A product policy under another physics is judged in the joint form: the
/// same numbers as its joint expansion, and the referee's own strategies
/// unexploitable.
#[test]
fn product_policies_are_judged_in_the_joint_form() {
    let g = game("3v3", "rate");
    let referee = Referee::solve(&g, LpForm::for_game(&g)).unwrap();
    assert_eq!(referee.form(), LpForm::Joint);
    let n = g.blue_count();
    let skewed = ProductPolicy::from_fn(&g, |s| {
        let mut x = Vec::new();
        for i in 0..g.red_count() {
            let mut row = vec![0.1; n];
            row[(i + s.head) % n] = 1.0 - 0.1 * (n - 1) as f64;
            x.extend(row);
        }
        x
    })
    .unwrap();
    let joint = RedTable::Joint(skewed.to_joint(&g).unwrap());
    let product = RedTable::Product(skewed);
    let e_product = referee::red_exploitability(&g, &referee, &product).unwrap();
    let e_joint = referee::red_exploitability(&g, &referee, &joint).unwrap();
    assert_eq!(e_product, e_joint);
    assert!(e_product > 1e-3, "{e_product}");
    let own = referee::red_exploitability(&g, &referee, &referee.red).unwrap();
    assert!(own.abs() < 1e-9 * referee.value(g.initial_state()), "{own}");
}

/// An end-to-end run under `outage`: judged in the joint form, its row
/// records the physics and its parameters.
#[test]
fn a_run_under_outage_records_its_physics() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let status = Command::new(BIN)
        .args([
            "run",
            "--scenario",
            "2v2-toy",
            "--algorithm",
            "maql",
            "--set",
            "physics=outage",
            "--set",
            "jsr_threshold=2",
            "--set",
            "lp_form=joint",
            "--set",
            "maql.episodes=300",
            "--set",
            "eval.checkpoints=2",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    let results = Results::load(&out).unwrap();
    let row = &results.runs[0];
    assert_eq!(row.physics, "outage");
    assert_eq!(row.jsr_threshold, 2.0);
    assert_eq!(row.lp_form, "joint");
    let g = Game::from_spec(
        "2v2-toy",
        &["physics=outage".into(), "jsr_threshold=2".into()],
    )
    .unwrap();
    let v0 = joint::solve_equilibrium(&g, Backend::Native)
        .unwrap()
        .value(g.initial_state());
    assert!(
        (row.exact_value_s0 - v0).abs() < 1e-9 * v0,
        "{} {v0}",
        row.exact_value_s0
    );
    assert!(row.exploitability >= -1e-9 * v0);
    // The library's run path agrees with the command line.
    let config = RunConfig {
        scenario: "2v2-toy".into(),
        algorithm: Algorithm::Uniform,
        ..RunConfig::default()
    }
    .with_overrides(&["physics=outage".into(), "lp_form=joint".into()])
    .unwrap();
    let resolved = config.resolve("test").unwrap();
    let uniform = run::run(&resolved, &NullObserver).unwrap();
    assert!(uniform.summary.exploitability > 0.0);
}
