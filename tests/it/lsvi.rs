//! LSVI (SPEC §3.5) judged by independent sources: its stage solves on
//! biased rock–paper–scissors against the equilibrium the LP backends
//! certify (OpenSpiel's (1, 10, 5)/16); its critic against the game's own
//! reward function at every (t, h, a, b); the exact referee's
//! exploitability on `2v2-toy` (SPEC §1.7) and line-6v6 for both sides;
//! determinism across rayon pool sizes; a transition it cannot represent;
//! input errors naming the key.

use ndarray::array;
use uavcj::clock::CpuMeter;
use uavcj::game::{Game, Scenario, State};
use uavcj::learn::lsvi::{Env, LsviConfig, LsviCore, MatrixGame, sample_and_refit};
use uavcj::learn::{Algorithm, NullObserver};
use uavcj::lp::Backend;
use uavcj::rng::rng_stream;
use uavcj::run::{self, RunConfig, RunOutput};
use uavcj::store::metric;

fn biased_rps() -> ndarray::Array2<f64> {
    array![[0.0, -0.25, 0.5], [0.25, 0.0, -0.05], [-0.5, 0.05, 0.0]]
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

fn trained_core(env: &dyn Env, cfg: &LsviConfig, episodes: usize, start: State) -> LsviCore {
    let mut core = LsviCore::new(env).expect("core");
    let mut rng = rng_stream(1, "test/lsvi");
    sample_and_refit(
        &mut core,
        env,
        cfg,
        episodes,
        false,
        &mut || start,
        &mut rng,
        &CpuMeter::new(),
    )
    .expect("training");
    core
}

/// The LP backends agree on the equilibrium; LSVI's averaged strategies
/// get within 1e-3 of it and its value within 1e-4 of 0, learnt from 200
/// sampled plays; 3 plays cannot cover the 9 payoffs, and miss it.
#[test]
fn reaches_the_biased_rps_equilibrium() {
    let expected = [1.0 / 16.0, 10.0 / 16.0, 5.0 / 16.0];
    for backend in [Backend::Microlp, Backend::Native] {
        let sol = backend.solve(biased_rps().view()).expect("LP solve");
        assert!(max_abs_diff(&sol.x, &expected) < 1e-6, "{backend:?}");
        assert!(max_abs_diff(&sol.y, &expected) < 1e-6, "{backend:?}");
    }
    let env = MatrixGame::new(biased_rps()).expect("game");
    let s0 = State { t: 0, head: 0 };
    let cfg = LsviConfig {
        stage_tol: 1e-7,
        stage_iters: 200_000,
        ..LsviConfig::default()
    };
    let core = trained_core(&env, &cfg, 200, s0);
    let (x, y) = (core.marginals(s0).unwrap(), core.blue(s0).unwrap());
    eprintln!("LSVI on biased RPS: x {x:?}, y {y:?}, value {}", core.value(s0).unwrap());
    assert!(max_abs_diff(x, &expected) < 1e-3, "x = {x:?}");
    assert!(max_abs_diff(y, &expected) < 1e-3, "y = {y:?}");
    assert!(core.value(s0).unwrap().abs() < 1e-4);
    assert!(core.fit_residual() < 1e-18, "residual {}", core.fit_residual());

    let short = trained_core(&env, &cfg, 3, s0);
    let (x, y) = (short.marginals(s0).unwrap(), short.blue(s0).unwrap());
    assert!(
        max_abs_diff(x, &expected).max(max_abs_diff(y, &expected)) > 1e-2,
        "three plays already: x {x:?}, y {y:?}"
    );
}

/// The fitted critic is the game's reward: at every step, head, joint
/// action and Blue action of 3v3, u_t(h, b) + Σ_i w_t(i, a_i, b) equals
/// `Game::reward` (SPEC §1.4) to 1e-8 relative, although LSVI only saw
/// sampled transitions (up to the gauge, which cancels in the sum).
#[test]
fn the_critic_learns_the_reward_at_every_entry() {
    let game = Game::new(Scenario::load("3v3").expect("built-in")).expect("game");
    let cfg = LsviConfig::default();
    let episodes = cfg.episodes_for(&game, true);
    let mut rng = rng_stream(3, "test/lsvi-starts");
    let mut start = || uavcj::learn::start_state(&game, true, &mut rng);
    let mut core = LsviCore::new(&game).expect("core");
    let mut act = rng_stream(3, "test/lsvi-act");
    sample_and_refit(&mut core, &game, &cfg, episodes, false, &mut start, &mut act, &CpuMeter::new())
        .expect("training");
    let (m, n) = (game.red_count(), game.blue_count());
    let mut worst: f64 = 0.0;
    for t in 0..game.steps() {
        for h in 0..n {
            for a in 0..game.num_actions() {
                let targets: Vec<usize> = (0..m).map(|i| (a / n.pow(i as u32)) % n).collect();
                for b in 0..n {
                    let truth = game.reward(t, h, a, b);
                    let fit = core.reward_fit(t, h, &targets, b).expect("in range");
                    worst = worst.max((fit - truth).abs() / truth.abs().max(1.0));
                }
            }
        }
    }
    eprintln!("worst relative error of the fitted reward: {worst:e}");
    assert!(worst < 1e-8, "worst relative error {worst}");
}

fn toy_config(scenario: &str, seed: u64, sets: &[&str]) -> RunConfig {
    let mut keys: Vec<String> = vec![
        "eval.checkpoints=4".into(),
        "eval.latency_episodes=2".into(),
        "eval.forecast_episodes=2".into(),
    ];
    keys.extend(sets.iter().map(|s| s.to_string()));
    RunConfig {
        scenario: scenario.into(),
        algorithm: Algorithm::Lsvi,
        seed,
        ..RunConfig::default()
    }
    .with_overrides(&keys)
    .expect("valid overrides")
}

fn run(config: &RunConfig) -> RunOutput {
    let resolved = config.resolve("test").expect("valid config");
    run::run(&resolved, &NullObserver).expect("run succeeds")
}

/// On SPEC §1.7's game (V*_0 = 72.714689) and on line-6v6, the default
/// budget gets both sides within 0.1 % of V*_0, judged exactly; its value
/// estimate is V*_0 within 0.1 %; twenty transitions do not suffice.
#[test]
fn red_and_blue_near_the_equilibrium_on_two_games() {
    for scenario in ["2v2-toy", "line-6v6"] {
        let out = run(&toy_config(scenario, 1, &[]));
        let s = &out.summary;
        let v = s.exact_value_s0;
        let blue = s.blue_exploitability.expect("LSVI has a Blue policy");
        eprintln!(
            "{scenario}: Red {:.3e}, Blue {blue:.3e}, value {:.6} vs V* {v:.6}, {} steps",
            s.exploitability, s.value_estimate_s0, s.env_steps
        );
        if scenario == "2v2-toy" {
            assert!((v - 72.714689).abs() < 1e-5);
        }
        assert!(s.exploitability <= 1e-3 * v, "{scenario}: Red {}", s.exploitability);
        assert!(blue <= 1e-3 * v, "{scenario}: Blue {blue}");
        assert!((s.value_estimate_s0 - v).abs() <= 1e-3 * v);
        let count = |m: &str| out.curves.iter().filter(|p| p.metric == m).count();
        assert_eq!(count(metric::BLUE_EXPLOITABILITY), 4);
    }
    let short = run(&toy_config("2v2-toy", 1, &["lsvi.episodes=20"])).summary;
    assert!(short.exploitability > 0.01 * short.exact_value_s0, "{}", short.exploitability);
}

/// Same config and seed: identical numbers in a 1-thread and a 2-thread
/// rayon pool; another seed gives other numbers.
#[test]
fn identical_for_any_pool_size_and_seed_dependent() {
    let config = toy_config("3v3", 7, &["lsvi.samples_per_param=0.5"]);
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
    let other = run(&config.with_overrides(&["seed=8".into()]).expect("valid"));
    assert_ne!(strip(&a).exploitability, strip(&other).exploitability);
}

/// A game whose next state depends on Red's action: the critic cannot
/// hold its continuation in u_t(h, b), and LSVI says so instead of
/// fitting it silently.
struct RedMovesTheHead;

impl Env for RedMovesTheHead {
    fn jammers(&self) -> usize {
        1
    }
    fn options(&self) -> usize {
        2
    }
    fn blue_actions(&self) -> usize {
        2
    }
    fn steps(&self) -> usize {
        2
    }
    fn gamma(&self) -> f64 {
        1.0
    }
    fn step(&self, s: State, choices: &[usize], _b: usize) -> (f64, State) {
        (1.0, State { t: s.t + 1, head: choices[0] })
    }
}

#[test]
fn a_transition_the_critic_cannot_hold_is_an_error() {
    let mut core = LsviCore::new(&RedMovesTheHead).expect("core");
    let mut rng = rng_stream(1, "test/lsvi-bad-env");
    let err = sample_and_refit(
        &mut core,
        &RedMovesTheHead,
        &LsviConfig::default(),
        50,
        true,
        &mut || State { t: 0, head: 0 },
        &mut rng,
        &CpuMeter::new(),
    )
    .expect_err("the next state depends on Red's action");
    assert!(err.to_string().contains("(t, h, b) only"), "{err}");
}

#[test]
fn bad_values_are_input_errors_naming_the_key() {
    let cases = [
        ("lsvi.samples_per_param=0", "`samples_per_param`"),
        ("lsvi.samples_per_param=-1", "`samples_per_param`"),
        ("lsvi.samples_per_param=nan", "`samples_per_param`"),
        ("lsvi.samples_per_param=1e9", "`samples_per_param`"),
        ("lsvi.fit_tol=0", "`fit_tol`"),
        ("lsvi.fit_tol=inf", "`fit_tol`"),
        ("lsvi.stage_tol=-1e-3", "`stage_tol`"),
        ("lsvi.fit_iters=0", "`fit_iters`"),
        ("lsvi.stage_iters=0", "`stage_iters`"),
        ("lsvi.episodes=-1", "`lsvi.episodes`"),
        ("lsvi.no_such_key=1", "`lsvi.no_such_key`"),
    ];
    for (set, key) in cases {
        let err = toy_config("2v2-toy", 1, &[])
            .with_overrides(&[set.into()])
            .and_then(|c| c.resolve("exp.toml"))
            .expect_err(set);
        assert!(err.is_input(), "{set}: {err}");
        let msg = err.to_string();
        assert!(msg.contains(key), "{set}: {msg}");
    }
}
