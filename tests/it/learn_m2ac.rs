//! M2AC end to end through `uavcj::learn::run`, judged by the exact solver:
//! each thread's critic at s_0 against the exact value of Red's best response
//! to constant Blue n (`thread_br_values_s0`, computed by backward induction,
//! independent of the learner), each thread's actor at s_0 against the best
//! response's target (Blue node n, for every jammer), determinism across rayon
//! pool sizes, and input errors naming the key.

use uavcj::learn::{Algorithm, NullObserver};
use uavcj::run::{self, RunConfig, RunOutput};
use uavcj::store::metric;

/// Reduced budget for CI (3v3): 450 episodes per thread instead of 900, a
/// shorter refit, few checkpoints and evaluation episodes.
fn small_config(seed: u64) -> RunConfig {
    RunConfig {
        scenario: "3v3".into(),
        algorithm: Algorithm::M2ac,
        seed,
        ..RunConfig::default()
    }
    .with_overrides(&[
        "m2ac.episodes=450".into(),
        "m2ac.learning_starts=300".into(),
        "m2ac.critic_refit_episodes=100".into(),
        "m2ac.critic_refit_steps=2000".into(),
        "eval.checkpoints=3".into(),
        "eval.latency_episodes=2".into(),
        "eval.forecast_episodes=2".into(),
    ])
    .expect("valid overrides")
}

fn run(config: &RunConfig) -> RunOutput {
    let resolved = config.resolve("test").expect("valid config");
    run::run(&resolved, &NullObserver).expect("run succeeds")
}

/// min over jammers of P(jammer i targets Blue node n) at s_0, thread n.
fn min_prob_on_own_head(out: &RunOutput, n: usize) -> f64 {
    out.policy
        .iter()
        .filter(|c| c.thread == Some(n) && c.target == n)
        .map(|c| c.prob)
        .fold(f64::INFINITY, f64::min)
}

/// Relative error of each thread's critic at s_0 against the exact BR value.
fn critic_errors(out: &RunOutput) -> Vec<f64> {
    let s = &out.summary;
    s.thread_values_s0
        .iter()
        .zip(&s.thread_br_values_s0)
        .map(|(v, br)| (v - br).abs() / br.abs())
        .collect()
}

fn report(out: &RunOutput) {
    let s = &out.summary;
    eprintln!(
        "{}: train {:.2}s, steps {}, values {:?}, BR {:?}, decided {:?}, exploitability {:.3}, \
         latency mean {:.2}us p50 {:.2}us p99 {:.2}us",
        s.scenario,
        s.train_seconds,
        s.env_steps,
        s.thread_values_s0,
        s.thread_br_values_s0,
        s.decided_thread_s0,
        s.exploitability,
        s.decision_latency_mean_us,
        s.decision_latency_p50_us,
        s.decision_latency_p99_us
    );
    let n = s.thread_values_s0.len();
    let mins: Vec<f64> = (0..n).map(|k| min_prob_on_own_head(out, k)).collect();
    eprintln!(
        "  heatmap minima {mins:?}, critic errors {:?}",
        critic_errors(out)
    );
    if std::env::var("M2AC_VERBOSE").is_ok() {
        for k in 0..n {
            let curve: Vec<String> = out
                .curves
                .iter()
                .filter(|p| p.metric == metric::EVAL_RETURN && p.thread == Some(k))
                .map(|p| format!("{:.1}", p.value))
                .collect();
            let cells: Vec<String> = out
                .policy
                .iter()
                .filter(|c| c.thread == Some(k))
                .map(|c| format!("{:.2}", c.prob))
                .collect();
            eprintln!("  thread {k}: eval {curve:?}\n    heatmap {cells:?}");
        }
    }
}

/// The reduced 3v3 budget already meets both quality properties: critics
/// within 5 % (the default budget's target is 3 %) and actors ≥ 0.9 on
/// their own Blue head for every jammer; the untrained actors (one episode,
/// no update: warm-up exceeds the data) fail the 0.9 check.
#[test]
fn small_budget_learns_each_threads_best_response() {
    let out = run(&small_config(1));
    report(&out);
    let s = &out.summary;
    assert_eq!(s.thread_values_s0.len(), 3);
    for (n, err) in critic_errors(&out).into_iter().enumerate() {
        assert!(err < 0.05, "thread {n}: critic error {err}");
    }
    for n in 0..3 {
        let p = min_prob_on_own_head(&out, n);
        assert!(p >= 0.9, "thread {n}: min prob on own head {p}");
    }
    // The decision rule picks the thread of the smallest critic.
    let (argmin, _) =
        s.thread_values_s0
            .iter()
            .enumerate()
            .fold(
                (0, f64::INFINITY),
                |b, (k, &v)| if v < b.1 { (k, v) } else { b },
            );
    assert_eq!(s.decided_thread_s0, Some(argmin));
    assert!((s.value_estimate_s0 - s.thread_values_s0[argmin]).abs() < 1e-9);
    // Losses and ε per thread at every checkpoint.
    for m in [metric::ACTOR_LOSS, metric::CRITIC_LOSS, metric::EPSILON] {
        for n in 0..3 {
            let k = out
                .curves
                .iter()
                .filter(|p| p.metric == m && p.thread == Some(n))
                .count();
            assert_eq!(k, 3, "{m} thread {n}");
        }
    }

    let untrained = run(&small_config(1)
        .with_overrides(&[
            "m2ac.episodes=1".into(),
            "m2ac.critic_refit_episodes=0".into(),
        ])
        .expect("valid overrides"));
    let worst = (0..3)
        .map(|n| min_prob_on_own_head(&untrained, n))
        .fold(f64::INFINITY, f64::min);
    assert!(worst < 0.9, "untrained actor already at {worst}");
}

/// Same config and seed in a 1-thread and a 2-thread rayon pool: identical
/// summaries (timings aside) and curves.
#[test]
fn identical_for_any_pool_size() {
    let config = small_config(7)
        .with_overrides(&[
            "m2ac.episodes=40".into(),
            "m2ac.critic_refit_steps=200".into(),
        ])
        .expect("valid overrides");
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
    assert_eq!(a.forecast, b.forecast);
    // And a different seed gives different numbers.
    let c = run(&config.with_overrides(&["seed=8".into()]).expect("valid"));
    assert_ne!(strip(&a).thread_values_s0, strip(&c).thread_values_s0);
}

#[test]
fn bad_values_are_input_errors_naming_the_key() {
    let cases = [
        ("m2ac.episodes=0", "`episodes`"),
        ("m2ac.epsilon_start=1.5", "`epsilon_start`"),
        ("m2ac.epsilon_end=-0.1", "`epsilon_end`"),
        ("m2ac.epsilon_decay_fraction=2", "`epsilon_decay_fraction`"),
        // An old spelling is accepted; the error names the current key.
        ("m2ac.epsilon_decay=2", "`epsilon_decay_fraction`"),
        ("m2ac.rho_max=0", "`rho_max`"),
        ("m2ac.tau=0", "`tau`"),
        ("m2ac.tau=1.5", "`tau`"),
        ("m2ac.batch_size=0", "`batch_size`"),
        ("m2ac.batch=0", "`batch_size`"),
        ("m2ac.train_every=0", "`train_every`"),
        ("m2ac.update_every=0", "`train_every`"),
        ("m2ac.buffer_size=8", "`buffer_size`"),
        ("m2ac.replay_size=8", "`buffer_size`"),
        ("m2ac.entropy_coef=-1", "`entropy_coef`"),
        ("m2ac.entropy_end=-0.1", "`entropy_end`"),
        ("m2ac.value_scale=0", "`value_scale`"),
        ("m2ac.critic_refit_steps=0", "`critic_refit_steps`"),
        ("m2ac.actor.lr=0", "`lr`"),
        ("m2ac.critic.hidden=[64, 0]", "`hidden`"),
    ];
    for (set, key) in cases {
        let config = small_config(1)
            .with_overrides(&[set.into()])
            .expect("parses");
        let e = config.resolve("exp.toml").expect_err(set);
        assert!(e.is_input(), "{set}: {e}");
        let msg = e.to_string();
        assert!(
            msg.contains(key) && msg.contains("exp.toml"),
            "{set}: {msg}"
        );
    }
    let e = small_config(1)
        .with_overrides(&["m2ac.no_such_key=1".into()])
        .expect_err("unknown key");
    assert!(e.is_input() && e.to_string().contains("no_such_key"), "{e}");
}

/// The default budget on one scenario (`M2AC_SCENARIO`, default 3v3): the
/// quality targets of the defaults (critics within 3 %, actors ≥ 0.9).
/// Slow (seconds to tens of seconds per scenario), so not part of CI:
/// `M2AC_SCENARIO=5v5 cargo test --release --test learn_m2ac -- --ignored`
/// (`M2AC_SEED` picks the seed, `M2AC_SET="k=v;k=v"` adds overrides,
/// `M2AC_VERBOSE=1` prints each thread's curve and heatmap).
#[test]
#[ignore]
fn default_budget_meets_targets() {
    let scenario = std::env::var("M2AC_SCENARIO").unwrap_or_else(|_| "3v3".into());
    // Extra `key=value` overrides, `;`-separated, for tuning (`M2AC_SET`).
    let sets: Vec<String> = std::env::var("M2AC_SET")
        .map(|v| v.split(';').map(str::to_string).collect())
        .unwrap_or_default();
    let seed = std::env::var("M2AC_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1);
    let config = RunConfig {
        scenario,
        algorithm: Algorithm::M2ac,
        seed,
        ..RunConfig::default()
    }
    .with_overrides(&sets)
    .expect("valid M2AC_SET");
    let out = run(&config);
    report(&out);
    for (n, err) in critic_errors(&out).into_iter().enumerate() {
        assert!(err < 0.03, "thread {n}: critic error {err}");
    }
    for n in 0..out.summary.thread_values_s0.len() {
        let p = min_prob_on_own_head(&out, n);
        assert!(p >= 0.9, "thread {n}: min prob on own head {p}");
    }
}
