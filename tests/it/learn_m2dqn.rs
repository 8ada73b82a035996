//! M2DQN (SPEC §3.2) through the run pipeline, judged against the exact
//! equilibrium of SPEC §1.5 (the ground truth, computed independently by
//! backward induction).

use uavcj::game::Game;
use uavcj::learn::{Algorithm, NullObserver};
use uavcj::lp::{Backend, LpMethod};
use uavcj::nn::AdditiveQ;
use uavcj::referee::joint::{self, PolicyTable};
use uavcj::run::{self, RunConfig, RunOutput};
use uavcj::store::metric;

/// The worked example of SPEC §1.7: V*_0(0) = 72.714689.
const TOY_VALUE: f64 = 72.714689;

fn toy_config(extra: &[&str]) -> RunConfig {
    let base = RunConfig {
        scenario: "2v2-toy".into(),
        algorithm: Algorithm::M2dqn,
        ..RunConfig::default()
    };
    let sets: Vec<String> = ["eval.latency_episodes=2", "eval.forecast_episodes=2"]
        .iter()
        .chain(extra)
        .map(|s| s.to_string())
        .collect();
    base.with_overrides(&sets).unwrap()
}

fn run(config: &RunConfig) -> RunOutput {
    let resolved = config.resolve("test").unwrap();
    run::run(&resolved, &NullObserver).unwrap()
}

/// A reduced budget (600 toy episodes, ~1 800 steps, ~400 updates) learns
/// val Q(s_0) within 5% of V*_0, and its decision policy is less than half
/// as exploitable as uniform play (whose exploitability is computed here
/// from the exact solver); one episode (no update: the buffer is
/// still below the warm-up) leaves Q ≡ 0 and misses by 100%.
/// Both heads (the additive default and the dense one of Algorithm 1), and
/// the double-estimator target.
#[test]
fn learns_the_toy_value_and_a_fresh_network_does_not() {
    for variant in [
        "m2dqn.head=\"additive\"",
        "m2dqn.head=\"dense\"",
        "m2dqn.double=true",
    ] {
        learns_the_toy_value_with(variant);
    }
}

fn learns_the_toy_value_with(variant: &str) {
    let trained = run(&toy_config(&[
        variant,
        "m2dqn.episodes=600",
        // The default decay to 1e-5 is for 2500 episodes; at this budget it
        // freezes the dense head early (exploitability 4.3 against uniform
        // play's 5.3, seed 1), so the test decays to 5e-5 only.
        "m2dqn.lr_end=0.00005",
        "m2dqn.learning_starts=100",
        "m2dqn.target_period=25",
        "m2dqn.train_every=2",
    ]));
    let config = toy_config(&[]);
    let resolved = config.resolve("test").unwrap();
    let game = &resolved.game;
    let eq = joint::solve_equilibrium(game, Backend::for_method(config.lp)).unwrap();
    let uniform = PolicyTable::uniform(game, game.num_actions());
    let uniform_expl = joint::red_exploitability(game, &eq, &uniform).unwrap();
    let s = &trained.summary;
    assert!((s.exact_value_s0 - TOY_VALUE).abs() < 1e-5);
    let rel = (s.value_estimate_s0 - TOY_VALUE).abs() / TOY_VALUE;
    assert!(
        rel < 0.05,
        "{variant}: trained val Q(s_0) = {} vs V* {TOY_VALUE}",
        s.value_estimate_s0
    );
    assert!(s.exploitability >= -1e-9);
    assert!(
        s.exploitability < 0.5 * uniform_expl,
        "{variant}: exploitability {} vs uniform play's {uniform_expl}",
        s.exploitability
    );
    assert!(s.env_steps > 0);
    // Curves: every checkpoint records the value, the loss and ε.
    let count = |m: &str| trained.curves.iter().filter(|p| p.metric == m).count();
    assert_eq!(count(metric::VALUE_ESTIMATE_S0), 20);
    assert_eq!(count(metric::EPSILON), 20);
    assert!(count(metric::Q_LOSS) >= 15);
    let last_eps = trained
        .curves
        .iter()
        .filter(|p| p.metric == metric::EPSILON)
        .max_by_key(|p| p.episode)
        .unwrap();
    assert!((last_eps.value - 0.1).abs() < 1e-12);

    let fresh = run(&toy_config(&[variant, "m2dqn.episodes=1"]));
    let f = &fresh.summary;
    let rel = (f.value_estimate_s0 - TOY_VALUE).abs() / TOY_VALUE;
    assert!(
        rel > 0.5,
        "{variant}: fresh val Q(s_0) = {}",
        f.value_estimate_s0
    );
}

/// The additive head can hold the game's Q* exactly: at every state of the
/// toy, 3v3 and 4v4, Q*(s, a, b) = r(t, h, a, b) + γ·V*_{t+1}(b) (from
/// `Game::reward` and the exact equilibrium) is rebuilt from single-jammer
/// contrasts — u_b = Q*(s, 0, b), w_{i,k,b} = Q*(s, k·N^i, b) − Q*(s, 0, b)
/// — to 1e-9. A reward with any interaction between jammers would fail.
#[test]
fn the_games_q_star_is_additive_over_jammers() {
    for name in ["2v2-toy", "3v3", "4v4"] {
        let game = Game::from_spec(name, &[]).unwrap();
        let eq = joint::solve_equilibrium(&game, Backend::for_method(LpMethod::Ds)).unwrap();
        let (m, n, na) = (game.red_count(), game.blue_count(), game.num_actions());
        let head = AdditiveQ::new(m, n).unwrap();
        let mut row = ndarray::Array1::<f64>::zeros(head.n_outputs());
        let mut g = ndarray::Array2::zeros((na, n));
        let mut worst: f64 = 0.0;
        for t in 0..game.steps() {
            for h in 0..n {
                let q = |a: usize, b: usize| {
                    game.reward(t, h, a, b) + game.gamma() * eq.values[[t + 1, b]]
                };
                for b in 0..n {
                    row[b] = q(0, b);
                    for i in 0..m {
                        for k in 0..n {
                            row[n + (i * n + k) * n + b] = q(k * n.pow(i as u32), b) - q(0, b);
                        }
                    }
                }
                head.matrix_into(row.view(), 1.0, &mut g).unwrap();
                for a in 0..na {
                    for b in 0..n {
                        worst = worst.max((g[[a, b]] - q(a, b)).abs());
                    }
                }
            }
        }
        assert!(worst < 1e-9, "{name}: worst |additive − Q*| = {worst:e}");
    }
}

/// Same config and seed ⇒ the same numbers (timings aside); another seed
/// gives other numbers.
#[test]
fn same_seed_same_numbers() {
    let cfg = toy_config(&[
        "m2dqn.episodes=150",
        "m2dqn.warmup=50",
        "eval.checkpoints=5",
    ]);
    let (a, b) = (run(&cfg), run(&cfg));
    assert_eq!(a.curves_without_timings(), b.curves_without_timings());
    assert_eq!(a.policy, b.policy);
    assert_eq!(a.forecast, b.forecast);
    assert_eq!(a.decision_rewards, b.decision_rewards);
    let strip = |o: &RunOutput| o.summary.without_timings();
    assert_eq!(strip(&a), strip(&b));
    let other = run(&cfg.with_overrides(&["seed=2".into()]).unwrap());
    assert_ne!(other.curves_without_timings(), a.curves_without_timings());
}

/// Impossible values are input errors that name the key.
#[test]
fn bad_values_name_the_key() {
    let cases = [
        ("m2dqn.episodes=0", "episodes"),
        ("m2dqn.batch_size=0", "batch_size"),
        ("m2dqn.buffer_size=0", "buffer_size"),
        ("m2dqn.replay_size=0", "buffer_size"),
        ("m2dqn.train_every=0", "train_every"),
        ("m2dqn.target_period=0", "target_period"),
        ("m2dqn.learning_starts=30000", "learning_starts"),
        ("m2dqn.warmup=30000", "learning_starts"),
        ("m2dqn.value_scale=0", "value_scale"),
        ("m2dqn.q_scale=-1", "value_scale"),
        ("m2dqn.lr_end=0", "lr_end"),
        ("m2dqn.out_init_scale=-0.5", "out_init_scale"),
        ("m2dqn.epsilon_start=1.5", "epsilon_start"),
        ("m2dqn.red_eps_start=1.5", "epsilon_start"),
        ("m2dqn.epsilon_end=-0.1", "epsilon_end"),
        ("m2dqn.blue_epsilon_start=2", "blue_epsilon_start"),
        ("m2dqn.blue_eps_end=-1", "blue_epsilon_end"),
        ("m2dqn.epsilon_decay_fraction=1.1", "epsilon_decay_fraction"),
        ("m2dqn.eps_decay_frac=1.1", "epsilon_decay_fraction"),
        ("m2dqn.net.lr=0", "lr"),
        ("m2dqn.net.hidden=[64, 0]", "hidden"),
    ];
    for (set, key) in cases {
        let e = toy_config(&[set])
            .resolve("exp.toml")
            .map(|_| ())
            .unwrap_err();
        assert!(e.is_input(), "{set}: {e}");
        let text = e.to_string();
        assert!(text.contains(&format!("`{key}`")), "{set}: {text}");
        assert!(text.contains("exp.toml"), "{set}: {text}");
    }
    let e = RunConfig::default()
        .with_overrides(&["m2dqn.epsilon=0.1".into()])
        .unwrap_err();
    assert!(e.is_input(), "{e}");
    assert!(e.to_string().contains("epsilon"), "{e}");
    let e = RunConfig::default()
        .with_overrides(&["m2dqn.head=\"wide\"".into()])
        .unwrap_err();
    let text = e.to_string();
    assert!(e.is_input(), "{e}");
    assert!(
        text.contains("m2dqn.head") && text.contains("`additive` or `dense`"),
        "{text}"
    );
}

/// The default budget on a scenario with a value target (3v3 or 4v4):
/// val Q(s_0) within 3 % of V*_0 (from the exact solver). Slow (~20 s on
/// 3v3, ~2 min on 4v4), so not part of CI:
/// `M2DQN_SCENARIO=4v4 M2DQN_SEED=2 cargo test --release --test learn_m2dqn -- --ignored`
/// (`M2DQN_SET="k=v;k=v"` adds overrides, e.g. `m2dqn.head=\"dense\"`).
#[test]
#[ignore]
fn default_budget_meets_the_value_target() {
    let var = |k: &str| std::env::var(k).ok();
    let sets: Vec<String> = var("M2DQN_SET")
        .map(|v| v.split(';').map(str::to_string).collect())
        .unwrap_or_default();
    let config = RunConfig {
        scenario: var("M2DQN_SCENARIO").unwrap_or_else(|| "3v3".into()),
        algorithm: Algorithm::M2dqn,
        seed: var("M2DQN_SEED").and_then(|v| v.parse().ok()).unwrap_or(1),
        ..RunConfig::default()
    }
    .with_overrides(&sets)
    .expect("valid M2DQN_SET");
    let s = run(&config).summary;
    let rel = (s.value_estimate_s0 - s.exact_value_s0) / s.exact_value_s0;
    eprintln!(
        "{} seed {}: val Q(s_0) = {:.4}, V*_0 = {:.4} ({:+.2} %), exploitability {:.4}",
        config.scenario,
        config.seed,
        s.value_estimate_s0,
        s.exact_value_s0,
        100.0 * rel,
        s.exploitability
    );
    assert!(rel.abs() <= 0.03, "value error {:+.2} %", 100.0 * rel);
}

/// The target cache reuses val[Q_θ'(s')] between target copies: the same
/// targets bit for bit, so the same curves and summary as one LP per sample.
#[test]
fn the_target_cache_changes_no_number() {
    let plain = toy_config(&["m2dqn.episodes=300", "eval.checkpoints=5"]);
    let cached = plain
        .with_overrides(&["m2dqn.target_cache=true".into()])
        .unwrap();
    let (a, b) = (run(&plain), run(&cached));
    assert_eq!(a.curves_without_timings(), b.curves_without_timings());
    assert_eq!(a.summary.without_timings(), b.summary.without_timings());
    assert_eq!(a.policy, b.policy);
    // And it refuses the double estimator, whose targets move every update.
    let e = cached
        .with_overrides(&["m2dqn.double=true".into()])
        .and_then(|c| c.resolve("t").map(|_| ()))
        .unwrap_err();
    assert!(e.to_string().contains("target_cache"), "{e}");
}
