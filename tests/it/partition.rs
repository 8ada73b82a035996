//! The partition form (SPEC §1.11) against independent sources: the SPEC's
//! worked values; the joint form's values at every size the test can
//! afford it (2v2-toy to 5v5, all three physics); the factored form under
//! `jsr` up to line-20v20; its best-response oracle against brute-force
//! enumeration (random Blue mixtures and random node weights, thresholds
//! and SNRs); its equilibrium unexploitable on both sides; product policies
//! judged node by node against their joint expansion; the form picked by
//! default; and the same bits whatever the thread count.

use std::process::Command;

use rand::Rng;
use uavcj::game::Game;
use uavcj::lp::Backend;
use uavcj::referee::joint::{self, PolicyTable};
use uavcj::referee::partition::oracle::{DP_MAX_JAMMERS, Oracle};
use uavcj::referee::partition::{self, PartitionEquilibrium};
use uavcj::referee::product::{self, ProductPolicy};
use uavcj::referee::{self, LpForm, RedTable, Referee, factored};
use uavcj::rng::rng_stream;

const BIN: &str = env!("CARGO_BIN_EXE_uavcj");

fn game(scenario: &str, sets: &[&str]) -> Game {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    Game::from_spec(scenario, &sets).expect("valid game")
}

fn solve(g: &Game) -> PartitionEquilibrium {
    partition::solve_equilibrium(g, Backend::referee(g.blue_count())).expect("partition solve")
}

fn assert_rel(what: &str, a: f64, b: f64, tol: f64) {
    let rel = (a - b).abs() / b.abs().max(1.0);
    assert!(rel <= tol, "{what}: {a} vs {b} (relative {rel:e} > {tol:e})");
}

/// SPEC §1.11's worked values (six decimals) and the uniform-random Red's.
#[test]
fn spec_worked_values() {
    for (scenario, physics, value) in [
        ("line-6v6", "outage", 43.815675),
        ("line-6v6", "rate", 826.887460),
        ("line-8v8", "outage", 48.097637),
        ("line-8v8", "rate", 1073.686453),
        ("line-8v8", "jsr", 84.403336),
    ] {
        let g = game(scenario, &[&format!("physics={physics}")]);
        let eq = solve(&g);
        let v = eq.value(g.initial_state());
        assert!(
            (v - value).abs() < 5e-7,
            "{scenario} {physics}: V*_0 = {v}, SPEC {value}"
        );
        assert!(eq.value_error_bound <= 1e-9 * v, "bound {}", eq.value_error_bound);
    }
    // The uniform-random Red at line-6v6, Blue best-responding: judged node
    // by node (product::) and through the referee (its joint expansion).
    for (physics, value) in [("outage", 13.473522), ("rate", 571.452557)] {
        let g = game("line-6v6", &[&format!("physics={physics}")]);
        let (m, n) = (g.red_count(), g.blue_count());
        let uniform = ProductPolicy::from_fn(&g, |_| vec![1.0 / n as f64; m * n]).unwrap();
        let s0 = g.initial_state();
        let by_node = product::blue_best_response(&g, &uniform).unwrap().0[[s0.t, s0.head]];
        assert!((by_node - value).abs() < 5e-7, "{physics}: {by_node} vs SPEC {value}");
        let by_referee =
            referee::blue_best_response_values(&g, &RedTable::Product(uniform)).unwrap();
        assert_rel(physics, by_referee[[s0.t, s0.head]], by_node, 1e-10);
    }
}

/// Every value of the value table equals the joint form's, every physics,
/// every size up to 5v5.
#[test]
fn partition_equals_joint() {
    for scenario in ["2v2-toy", "3v3", "4v4", "5v5"] {
        for physics in ["jsr", "outage", "rate"] {
            let g = game(scenario, &[&format!("physics={physics}")]);
            let eq = solve(&g);
            let j = joint::solve_equilibrium(&g, Backend::Native).unwrap();
            let v0 = j.values[[0, 0]].abs().max(1.0);
            for (a, b) in eq.values.iter().zip(j.values.iter()) {
                assert!(
                    (a - b).abs() <= 1e-9 * v0,
                    "{scenario} {physics}: {a} vs joint {b}"
                );
            }
            assert!(eq.value_error_bound <= 1e-9 * v0);
        }
    }
}

/// Under `jsr` the partition form reproduces the factored form to line-20v20
/// (above the DP's size the branch and bound, whose bound is exact there).
#[test]
fn partition_equals_factored_under_jsr() {
    for scenario in ["3v3", "line-10v10", "line-14v14", "line-20v20"] {
        let g = game(scenario, &[]);
        let eq = solve(&g);
        let f = factored::solve_equilibrium(&g, factored::default_backend(&g)).unwrap();
        let v0 = f.values[[0, 0]].abs();
        for (a, b) in eq.values.iter().zip(f.values.iter()) {
            assert!((a - b).abs() <= 1e-9 * v0, "{scenario}: {a} vs factored {b}");
        }
        assert!(eq.value_error_bound <= 1e-9 * v0, "{scenario}: bound {}", eq.value_error_bound);
    }
}

/// A random Blue mixture: some heads at zero, the rest random.
fn random_y(rng: &mut impl Rng, n: usize) -> Vec<f64> {
    let mut y: Vec<f64> = (0..n)
        .map(|_| if rng.random_bool(0.3) { 0.0 } else { rng.random::<f64>() })
        .collect();
    if y.iter().all(|&p| p == 0.0) {
        y[rng.random_range(0..n)] = 1.0;
    }
    let sum: f64 = y.iter().sum();
    y.iter_mut().for_each(|p| *p /= sum);
    y
}

/// The oracle's two methods against every joint action, on the paper's
/// games and on random node weights, thresholds and SNRs.
#[test]
fn oracle_matches_brute_force() {
    let mut rng = rng_stream(11, "tests/partition/oracle");
    let mut checked = 0;
    for scenario in ["2v2-toy", "3v3", "4v4", "line-5v3", "line-3v5"] {
        for physics in ["jsr", "outage", "rate"] {
            for draw in 0..3 {
                let mut sets = vec![format!("physics={physics}")];
                if draw > 0 {
                    let w_member = rng.random_range(0.05..1.0);
                    sets.push(format!("w_member={w_member}"));
                    sets.push(format!("w_head={}", w_member + rng.random_range(0.0..2.0)));
                    sets.push(format!("jsr_threshold={}", rng.random_range(0.05..3.0)));
                    sets.push(format!("snr_1km={}", rng.random_range(5.0..500.0)));
                }
                let sets: Vec<&str> = sets.iter().map(String::as_str).collect();
                let g = game(scenario, &sets);
                for t in [0, g.steps() / 2, g.steps() - 1] {
                    let o = Oracle::new(&g, t);
                    for _ in 0..4 {
                        let y = random_y(&mut rng, g.blue_count());
                        let (_, brute) = o.best_brute_force(&y);
                        let (dp_row, dp) = o.best_dp(&y);
                        let (bb, stats) = o.best_search(&y, &[], u64::MAX).unwrap();
                        assert_rel("dp", dp, brute, 1e-12);
                        assert_rel("dp row", o.payoff(&y, &dp_row), dp, 0.0);
                        assert_rel("search", bb.payoff, brute, 1e-12);
                        assert!(bb.slack <= 1e-12 * brute.abs().max(1.0));
                        assert!(stats.nodes > 0);
                        checked += 1;
                    }
                }
            }
        }
    }
    assert_eq!(checked, 5 * 3 * 3 * 3 * 4);
}

/// Above brute force's reach the DP and the branch and bound agree.
#[test]
fn dp_and_search_agree_at_swarm_size() {
    let mut rng = rng_stream(12, "tests/partition/dp-search");
    for physics in ["outage", "rate"] {
        let g = game("line-8v8", &[&format!("physics={physics}")]);
        assert!(g.red_count() <= DP_MAX_JAMMERS);
        for t in [0, 25, 49] {
            let o = Oracle::new(&g, t);
            for _ in 0..3 {
                let y = random_y(&mut rng, g.blue_count());
                let (_, dp) = o.best_dp(&y);
                let (bb, _) = o.best_search(&y, &[], u64::MAX).unwrap();
                assert_rel(physics, bb.payoff, dp, 1e-12);
            }
        }
    }
}

/// A search stopped by its budget still certifies: its answer plus its
/// slack bounds the true best response.
#[test]
fn a_budgeted_search_is_still_a_bound() {
    let mut rng = rng_stream(13, "tests/partition/budget");
    let g = game("line-8v8", &["physics=outage"]);
    let o = Oracle::new(&g, 10);
    for _ in 0..5 {
        let y = random_y(&mut rng, g.blue_count());
        let (_, exact) = o.best_dp(&y);
        let (row, stats) = o.best_search(&y, &[], 50).unwrap();
        assert!(stats.nodes <= 50);
        assert!(row.payoff <= exact + 1e-12 * exact.abs().max(1.0));
        assert!(row.payoff + row.slack >= exact - 1e-12 * exact.abs().max(1.0));
    }
}

/// The partition equilibrium judged exactly: neither side can gain, and the
/// product of Red's marginals is not an equilibrium under `outage`.
#[test]
fn the_partition_equilibrium_is_unexploitable() {
    for (scenario, physics) in [("3v3", "outage"), ("line-8v8", "outage"), ("line-8v8", "rate")] {
        let g = game(scenario, &[&format!("physics={physics}")]);
        let referee = Referee::solve(&g, LpForm::Partition).unwrap();
        let v0 = referee.value(g.initial_state());
        let red = referee::red_exploitability(&g, &referee, &referee.red).unwrap();
        let blue = referee::blue_exploitability(&g, &referee, &referee.blue).unwrap();
        assert!(red.abs() <= 1e-9 * v0, "{scenario} {physics}: Red {red}");
        assert!(blue.abs() <= 1e-9 * v0, "{scenario} {physics}: Blue {blue}");
        if scenario == "3v3" {
            let RedTable::Support(support) = &referee.red else {
                panic!("a support policy")
            };
            let marginals =
                ProductPolicy::from_fn(&g, |s| support.marginals(s)).expect("marginals");
            let e = referee::red_exploitability(&g, &referee, &RedTable::Product(marginals)).unwrap();
            assert!(e > 0.01 * v0, "marginals exploitable by {e}");
        }
    }
}

/// A random product policy judged node by node equals its joint expansion:
/// evaluation, Blue's best response, Red's best response (the oracle).
#[test]
fn product_policies_are_judged_node_by_node() {
    let mut rng = rng_stream(14, "tests/partition/product");
    for physics in ["outage", "rate"] {
        let g = game("3v3", &[&format!("physics={physics}")]);
        let (m, n) = (g.red_count(), g.blue_count());
        let seed: u64 = rng.random();
        let red = ProductPolicy::from_fn(&g, |s| {
            let mut r = rng_stream(seed, &format!("red {} {}", s.t, s.head));
            let mut x = vec![0.0; m * n];
            for row in x.chunks_mut(n) {
                row.copy_from_slice(&random_y(&mut r, n));
            }
            x
        })
        .unwrap();
        let blue = PolicyTable::blue_from_fn(&g, |s| {
            random_y(&mut rng_stream(seed, &format!("blue {} {}", s.t, s.head)), n)
        })
        .unwrap();
        let joint_red = red.to_joint(&g).unwrap();
        let pairs = [
            (product::evaluate(&g, &red, &blue).unwrap(), joint::evaluate(&g, &joint_red, &blue).unwrap()),
            (
                product::blue_best_response(&g, &red).unwrap().0,
                joint::blue_best_response(&g, &joint_red).unwrap().0,
            ),
            (
                product::red_best_response(&g, &blue).unwrap().0,
                joint::red_best_response(&g, &blue).unwrap().0,
            ),
        ];
        for (k, (a, b)) in pairs.iter().enumerate() {
            for (x, y) in a.iter().zip(b.iter()) {
                assert_rel(&format!("{physics} pair {k}"), *x, *y, 1e-12);
            }
        }
    }
}

/// The form picked when none is named, and a swarm under `outage` solved
/// and run without naming one.
#[test]
fn the_form_that_applies_is_the_default() {
    assert_eq!(LpForm::for_game(&game("line-8v8", &[])), LpForm::Factored);
    assert_eq!(LpForm::for_game(&game("3v3", &["physics=outage"])), LpForm::Joint);
    assert_eq!(LpForm::for_game(&game("line-6v6", &["physics=rate"])), LpForm::Partition);
    assert_eq!(LpForm::for_game(&game("line-8v8", &["physics=outage"])), LpForm::Partition);
    let out = Command::new(BIN)
        .args(["solve", "--scenario", "line-8v8", "--set", "physics=outage", "--json"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["lp_form"], "partition");
    assert_eq!(json["red_marginals_are_equilibrium"], false);
    assert!((json["value_s0"].as_f64().unwrap() - 48.097637).abs() < 5e-7);
    let support = &json["red_support"][0][0];
    let total: f64 = support
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["probability"].as_f64().unwrap())
        .sum();
    assert!((total - 1.0).abs() < 1e-9 && support.as_array().unwrap().len() <= 8);
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(BIN)
        .args(["run", "--algorithm", "uniform", "--scenario", "line-6v6"])
        .args(["--set", "physics=outage", "--out"])
        .arg(dir.path().join("run"))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
}

/// The same bits with one worker thread and with two.
#[test]
fn the_partition_solve_does_not_depend_on_the_thread_count() {
    let g = game("line-8v8", &["physics=rate"]);
    let with = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| solve(&g))
    };
    let (one, two) = (with(1), with(2));
    assert_eq!(one.values, two.values);
    assert_eq!(one.support, two.support);
    assert_eq!(one.blue, two.blue);
}
