//! The reference rows and both sides' exploitability against independent
//! computations: the uniform-random Red's exploitability on 2v2-toy by
//! enumerating every deterministic Blue policy, and the exact equilibrium's
//! Blue exploitability (0).

use uavcj::game::Game;
use uavcj::learn::{Algorithm, NullObserver};
use uavcj::run::{self, RunConfig};
use uavcj::store::metric;

/// V*_0 of 2v2-toy (SPEC §1.7).
const TOY_VALUE: f64 = 72.714689;

fn reference(algorithm: Algorithm) -> run::RunOutput {
    let config = RunConfig {
        scenario: "2v2-toy".into(),
        algorithm,
        ..RunConfig::default()
    };
    run::run(&config.resolve("test").unwrap(), &NullObserver).unwrap()
}

#[test]
fn uniform_red_exploitability_by_enumerating_blue_policies() {
    let game = Game::from_spec("2v2-toy", &[]).unwrap();
    let (steps, n, actions) = (game.steps(), game.blue_count(), game.num_actions());
    let states = steps * n;
    // Every deterministic Markov Blue policy μ: (t, h) ↦ b, as the bits of k.
    let mut best = f64::INFINITY;
    for k in 0..(1u64 << states) {
        let mu = |t: usize, h: usize| ((k >> (t * n + h)) & 1) as usize;
        // J(uniform, μ) from s_0 by the recursion over t, with the rewards
        // read from the game one entry at a time.
        let mut next = vec![0.0; n];
        for t in (0..steps).rev() {
            let mut now = vec![0.0; n];
            for (h, v) in now.iter_mut().enumerate() {
                let b = mu(t, h);
                let mean_r: f64 =
                    (0..actions).map(|a| game.reward(t, h, a, b)).sum::<f64>() / actions as f64;
                *v = mean_r + game.gamma() * next[b];
            }
            next = now;
        }
        best = best.min(next[game.initial_state().head]);
    }
    let expected = TOY_VALUE - best;
    let out = reference(Algorithm::Uniform);
    let s = &out.summary;
    assert!((s.exact_value_s0 - TOY_VALUE).abs() < 1e-5);
    assert!(
        (s.exploitability - expected).abs() < 1e-5,
        "{} vs {expected}",
        s.exploitability
    );
    assert!(s.exploitability > 0.0 && s.blue_exploitability.unwrap() > 0.0);
    assert_eq!(
        s.nash_conv,
        Some(s.exploitability + s.blue_exploitability.unwrap())
    );
    // One checkpoint, at episode 0, with its cost: nothing spent.
    let at = |m: &str| {
        out.curves
            .iter()
            .filter(|p| p.metric == m)
            .map(|p| (p.episode, p.value))
            .collect::<Vec<_>>()
    };
    assert_eq!(at(metric::ENV_STEPS), vec![(0, 0.0)]);
    assert_eq!(at(metric::EXPLOITABILITY), vec![(0, s.exploitability)]);
}

#[test]
fn the_equilibrium_is_unexploitable_on_both_sides() {
    let out = reference(Algorithm::Mpe);
    let s = &out.summary;
    assert!(
        s.exploitability.abs() < 1e-9 * TOY_VALUE,
        "{}",
        s.exploitability
    );
    let blue = s.blue_exploitability.expect("the MPE has a Blue policy");
    assert!(blue.abs() < 1e-9 * TOY_VALUE, "{blue}");
    assert!(s.nash_conv.unwrap().abs() < 1e-9 * TOY_VALUE);
    // M2AC has no Blue policy, so no Blue exploitability.
    let config = RunConfig {
        scenario: "2v2-toy".into(),
        algorithm: Algorithm::M2ac,
        ..RunConfig::default()
    }
    .with_overrides(&[
        "m2ac.episodes=5".into(),
        "m2ac.critic_refit_episodes=0".into(),
        "eval.checkpoints=2".into(),
    ])
    .unwrap();
    let m2ac = run::run(&config.resolve("t").unwrap(), &NullObserver).unwrap();
    assert_eq!(m2ac.summary.blue_exploitability, None);
    assert!(
        m2ac.curves
            .iter()
            .all(|p| p.metric != metric::BLUE_EXPLOITABILITY)
    );
    // Its checkpoints carry the cumulative cost, non-decreasing.
    let steps: Vec<f64> = m2ac
        .curves
        .iter()
        .filter(|p| p.metric == metric::ENV_STEPS)
        .map(|p| p.value)
        .collect();
    assert_eq!(steps.len(), 2);
    assert!(steps[0] > 0.0 && steps[1] >= steps[0]);
    assert_eq!(*steps.last().unwrap(), m2ac.summary.env_steps as f64);
}
