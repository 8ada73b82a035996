//! The run pipeline driven by a learner that plays the exact equilibrium:
//! every judged quantity then has a known answer.

use uavcj::game::Game;
use uavcj::learn::{Algorithm, EquilibriumPlayer, Learner, NullObserver, Referee, TrainContext};
use uavcj::lp::Backend;
use uavcj::referee::joint::{Equilibrium, solve_equilibrium};
use uavcj::run::{self, RunConfig, RunOutput};
use uavcj::store::{Series, metric};

fn oracle_run(scenario: &str) -> (Game, Equilibrium, RunOutput) {
    let config = RunConfig {
        scenario: scenario.into(),
        algorithm: Algorithm::Maql,
        ..RunConfig::default()
    };
    let resolved = config.resolve("test").unwrap();
    let game = resolved.game.clone();
    let eq = solve_equilibrium(&game, Backend::referee(game.blue_count())).unwrap();
    let oracle_eq = eq.clone();
    let out = run::run_with(&resolved, &NullObserver, |ctx: &mut TrainContext| {
        let mut oracle = EquilibriumPlayer::new(ctx.game, Referee::from_joint(oracle_eq.clone()));
        for e in ctx.checkpoint_episodes(10) {
            ctx.checkpoint(e, &mut oracle)?;
        }
        Ok(Box::new(oracle) as Box<dyn Learner>)
    })
    .unwrap();
    (game, eq, out)
}

#[test]
fn equilibrium_player_is_judged_exact() {
    let (game, eq, out) = oracle_run("2v2-toy");
    let s = &out.summary;
    let v = eq.value(game.initial_state());
    assert!((s.exact_value_s0 - 72.714689).abs() < 1e-5);
    // Its value estimate is the SPEC §1.7 value, not just the referee's own.
    assert!((s.value_estimate_s0 - 72.714689).abs() < 1e-5);
    assert!((s.j_vs_mpe_blue - v).abs() < 1e-9);
    assert!(s.exploitability.abs() < 1e-6 * v);
    assert_eq!(out.latencies_us.len(), 20 * game.steps());
    // The latency summary is of the stored samples (median by hand).
    let mut samples = out.latencies_us.clone();
    samples.sort_by(f64::total_cmp);
    let n = samples.len();
    let median = 0.5 * (samples[(n - 1) / 2] + samples[n / 2]);
    assert_eq!(s.decision_latency_p50_us, median);

    // Checkpoints: 10 episodes, 20 requested → one per episode.
    let expl: Vec<_> = out
        .curves
        .iter()
        .filter(|p| p.metric == metric::EXPLOITABILITY)
        .collect();
    assert_eq!(expl.len(), 10);
    assert_eq!(expl.last().unwrap().episode, 10);

    // The heatmap sums to 1 per jammer.
    for i in 0..game.red_count() {
        let sum: f64 = out
            .policy
            .iter()
            .filter(|c| c.jammer == i)
            .map(|c| c.prob)
            .sum();
        assert!((sum - 1.0).abs() < 1e-9);
    }

    // The forecast of an exact value function is the exact return-to-go,
    // and the discounted sum of the exact per-step rewards is V*_0.
    // The sampled returns-to-go agree with the exact ones within four
    // standard errors (an independent, Monte Carlo estimate).
    for row in &out.forecast {
        assert!((row.forecast - row.exact).abs() < 1e-9, "{row:?}");
        let se = row.actual_std / (row.episodes as f64).sqrt();
        assert!(
            (row.actual_mean - row.exact).abs() <= 4.0 * se + 1e-9 * row.exact.abs(),
            "{row:?}"
        );
    }
    let mpe: Vec<f64> = out
        .decision_rewards
        .iter()
        .filter(|r| r.series == Series::Mpe)
        .map(|r| r.reward)
        .collect();
    assert_eq!(mpe.len(), game.steps());
    let discounted: f64 = mpe
        .iter()
        .enumerate()
        .map(|(t, r)| game.gamma().powi(t as i32) * r)
        .sum();
    assert!((discounted - v).abs() < 1e-9 * v, "{discounted} vs {v}");
    let lp: Vec<f64> = out
        .decision_rewards
        .iter()
        .filter(|r| r.series == Series::LpPolicy)
        .map(|r| r.reward)
        .collect();
    // The oracle plays the joint form's equilibrium, the referee's is the
    // factored form's: the same rewards up to rounding.
    assert_eq!(lp.len(), mpe.len());
    for (a, b) in lp.iter().zip(&mpe) {
        assert!((a - b).abs() <= 1e-12 * b.abs(), "{a} vs {b}");
    }
}

#[test]
fn overrides_and_bad_keys() {
    let base = RunConfig::default();
    let c = base
        .with_overrides(&[
            "w_member=0.1".into(),
            "seed=7".into(),
            "eval.checkpoints=3".into(),
        ])
        .unwrap();
    assert_eq!(c.seed, 7);
    assert_eq!(c.eval.checkpoints, 3);
    let r = c.resolve("test").unwrap();
    assert_eq!(r.game.params().w_member, 0.1);
    assert!(r.resolved_toml().contains("w_member = 0.1"));
    for bad in [
        "nonsense=1",
        "eval.nope=2",
        "seed=-1",
        "w_member=-1",
        "algorithm=sarsa",
    ] {
        let e = base
            .with_overrides(&[bad.into()])
            .and_then(|c| c.resolve("test").map(|_| ()))
            .unwrap_err();
        assert!(e.is_input(), "{bad}: {e}");
    }
}
