//! MMD (SPEC §3.4) judged by independent sources: the core's last iterate
//! on biased rock–paper–scissors against the equilibrium the LP backends
//! certify (OpenSpiel's (1, 10, 5)/16), the exact referee's exploitability
//! on `2v2-toy` (SPEC §1.7's game) for both sides, determinism across seeds
//! and rayon pool sizes, and input errors naming the key.

use ndarray::array;
use uavcj::game::State;
use uavcj::learn::mmd::{MatrixGame, MmdConfig, MmdCore};
use uavcj::learn::{Algorithm, NullObserver};
use uavcj::lp::Backend;
use uavcj::rng::rng_stream;
use uavcj::run::{self, RunConfig, RunOutput};
use uavcj::store::metric;

/// OpenSpiel's biased RPS (lp_solver_test), Red's payoff, rows Red.
fn biased_rps() -> ndarray::Array2<f64> {
    array![[0.0, -0.25, 0.5], [0.25, 0.0, -0.05], [-0.5, 0.05, 0.0]]
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// The core's last iterate after `episodes` one-step episodes of `cfg`, and
/// its Nash gap in the critic's stage game.
fn rps_last_iterate(cfg: &MmdConfig, episodes: usize) -> (Vec<f64>, Vec<f64>, f64) {
    let env = MatrixGame::new(biased_rps()).expect("valid game");
    let mut core = MmdCore::new(&env).expect("core");
    let mut rng = rng_stream(1, "test/rps");
    let s0 = State { t: 0, head: 0 };
    let cfg = MmdConfig {
        episodes,
        ..cfg.clone()
    };
    core.train_for(&env, &cfg, 0..episodes, true, &mut || s0, &mut rng)
        .expect("training");
    (
        core.marginals(s0).expect("state").to_vec(),
        core.blue(s0).expect("state").to_vec(),
        core.stage_gap(s0).expect("state"),
    )
}

/// The LP backends agree on the equilibrium the test expects (so the
/// expected numbers are not only ours), and MMD's last iterate — no
/// averaging — gets within 1e-2 of it on both sides; the uniform start is
/// 0.31 away, and 100 episodes are not enough.
#[test]
fn last_iterate_reaches_the_biased_rps_equilibrium() {
    let expected = [1.0 / 16.0, 10.0 / 16.0, 5.0 / 16.0];
    for backend in [Backend::Microlp, Backend::Clarabel, Backend::Native] {
        let sol = backend.solve(biased_rps().view()).expect("LP solve");
        assert!(sol.value.abs() < 1e-7, "{backend:?}: value {}", sol.value);
        assert!(
            max_abs_diff(&sol.x, &expected) < 1e-6,
            "{backend:?}: x {:?}",
            sol.x
        );
        assert!(
            max_abs_diff(&sol.y, &expected) < 1e-6,
            "{backend:?}: y {:?}",
            sol.y
        );
    }
    // The fixed point of MMD with a uniform magnet is the quantal-response
    // equilibrium at temperature α·σ (module doc), within O(α) of Nash in
    // payoff; on this game's small payoffs (entries of 0.05) that moves the
    // strategies by ~α/0.3, so α ends at 1e-3 here instead of the default
    // 0.005 (which stops 0.014 away).
    let cfg = MmdConfig {
        alpha_end: 1e-3,
        ..MmdConfig::default()
    };
    let (x, y, gap) = rps_last_iterate(&cfg, 1_000_000);
    eprintln!("MMD last iterate: x {x:?}, y {y:?}, stage gap {gap}");
    assert!(max_abs_diff(&x, &expected) < 1e-2, "x = {x:?}");
    assert!(max_abs_diff(&y, &expected) < 1e-2, "y = {y:?}");
    // The critic has learnt the payoffs (the stage game is exact), so its
    // Nash gap is the pair's: under 1 % of the payoff range (1.0).
    assert!((0.0..1e-2).contains(&gap), "stage gap {gap}");
    // Too short a run is not there yet: the check can fail.
    let (x, y, _) = rps_last_iterate(&cfg, 100);
    assert!(
        max_abs_diff(&x, &expected).max(max_abs_diff(&y, &expected)) > 1e-2,
        "after 100 episodes already: x {x:?}, y {y:?}"
    );
}

fn toy_config(seed: u64, episodes: usize) -> RunConfig {
    RunConfig {
        scenario: "2v2-toy".into(),
        algorithm: Algorithm::Mmd,
        seed,
        ..RunConfig::default()
    }
    .with_overrides(&[
        format!("mmd.episodes={episodes}"),
        "eval.checkpoints=5".into(),
        "eval.latency_episodes=2".into(),
        "eval.forecast_episodes=2".into(),
    ])
    .expect("valid overrides")
}

fn run(config: &RunConfig) -> RunOutput {
    let resolved = config.resolve("test").expect("valid config");
    run::run(&resolved, &NullObserver).expect("run succeeds")
}

/// On SPEC §1.7's game (V*_0 = 72.714689, checked by the exact solver the
/// referee uses) seed 1 gets both sides within 1 % of V*_0, judged exactly
/// (SPEC §1.6); one episode does not.
#[test]
fn toy_game_red_and_blue_within_one_percent() {
    let out = run(&toy_config(1, 100_000));
    let s = &out.summary;
    eprintln!(
        "2v2-toy: exploitability {:.4}, Blue {:?}, value {:.4}, V* {:.6}, train {:.2}s",
        s.exploitability,
        s.blue_exploitability,
        s.value_estimate_s0,
        s.exact_value_s0,
        s.train_seconds
    );
    assert!((s.exact_value_s0 - 72.714689).abs() < 1e-5);
    let v = s.exact_value_s0;
    assert!(s.exploitability <= 0.01 * v, "Red {}", s.exploitability);
    let blue = s.blue_exploitability.expect("MMD has a Blue policy");
    assert!(blue <= 0.01 * v, "Blue {blue}");
    assert_eq!(s.nash_conv, Some(s.exploitability + blue));
    // Its own value estimate is near the game's value too.
    assert!((s.value_estimate_s0 - v).abs() <= 0.01 * v);
    // Every checkpoint stores both sides.
    let count = |m: &str| out.curves.iter().filter(|p| p.metric == m).count();
    assert_eq!(count(metric::EXPLOITABILITY), 5);
    assert_eq!(count(metric::BLUE_EXPLOITABILITY), 5);

    let untrained = run(&toy_config(1, 1)).summary;
    assert!(
        untrained.exploitability > 0.01 * v,
        "one episode: {}",
        untrained.exploitability
    );
}

/// Same config and seed: identical numbers in a 1-thread and a 2-thread
/// rayon pool; another seed gives other numbers.
#[test]
fn identical_for_any_pool_size_and_seed_dependent() {
    let config = toy_config(7, 5_000);
    let in_pool = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool")
            .install(|| run(&config))
    };
    let (a, b) = (in_pool(1), in_pool(2));
    let strip = |o: &RunOutput| o.summary.without_timings();
    assert_eq!(strip(&a), strip(&b));
    assert_eq!(a.curves_without_timings(), b.curves_without_timings());
    assert_eq!(a.policy, b.policy);
    let again = run(&config);
    assert_eq!(a.curves_without_timings(), again.curves_without_timings());
    let other = run(&config.with_overrides(&["seed=8".into()]).expect("valid"));
    assert_ne!(strip(&a).exploitability, strip(&other).exploitability);
}

#[test]
fn bad_values_are_input_errors_naming_the_key() {
    let cases = [
        ("mmd.episodes=0", "`episodes`"),
        ("mmd.critic_lr=0", "`critic_lr`"),
        ("mmd.critic_lr=1.5", "`critic_lr`"),
        ("mmd.eta=0", "`eta`"),
        ("mmd.alpha_start=-1", "`alpha_start`"),
        ("mmd.alpha_end=0", "`alpha_end`"),
        ("mmd.alpha_decay_fraction=2", "`alpha_decay_fraction`"),
        ("mmd.magnet_lr=1.5", "`magnet_lr`"),
        ("mmd.optimism=-1", "`optimism`"),
        ("mmd.policy_steps=0", "`policy_steps`"),
        ("mmd.epsilon_start=2", "`epsilon_start`"),
        ("mmd.blue_epsilon_end=-0.1", "`blue_epsilon_end`"),
        ("mmd.epsilon_decay_fraction=1.5", "`epsilon_decay_fraction`"),
        ("mmd.no_such_key=1", "`mmd.no_such_key`"),
        ("mmd.rollout_steps=-1", "`mmd.rollout_steps`"),
    ];
    for (set, key) in cases {
        let err = toy_config(1, 10)
            .with_overrides(&[set.into()])
            .and_then(|c| c.resolve("exp.toml"))
            .expect_err(set);
        assert!(err.is_input(), "{set}: {err}");
        let msg = err.to_string();
        assert!(msg.contains(key), "{set}: {msg}");
    }
}
