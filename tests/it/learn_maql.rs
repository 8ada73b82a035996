//! Tabular minimax-Q (SPEC §3.1) judged against the exact equilibrium.
//!
//! Budgets are reduced from the defaults so the file runs in well under a
//! minute; each test states the tolerance it allows at its budget. The
//! uniform random Red policy is checked to fail every quality threshold, so
//! passing means something was learnt.

use uavcj::learn::{Algorithm, NullObserver};
use uavcj::lp::{Backend, LpMethod};
use uavcj::referee::joint::{self, PolicyTable, solve_equilibrium};
use uavcj::run::{self, RunConfig, RunOutput};
use uavcj::store::metric;

fn config(scenario: &str, lp: LpMethod, episodes: usize) -> RunConfig {
    let mut c = RunConfig {
        scenario: scenario.into(),
        algorithm: Algorithm::Maql,
        lp,
        seed: 3,
        ..RunConfig::default()
    };
    c.learners.maql.episodes = episodes;
    c.eval.checkpoints = 5;
    c.eval.latency_episodes = 2;
    c.eval.forecast_episodes = 2;
    c
}

fn run(c: &RunConfig) -> RunOutput {
    let resolved = c.resolve("test").expect("valid config");
    run::run(&resolved, &NullObserver).expect("run succeeds")
}

/// Runs MAQL and checks |val Q(s_0) − V*_0| and the exploitability against
/// `rel_tol`·V*_0, with V*_0 and the exploitability of the uniform Red
/// policy computed here, independently of the run.
fn assert_learns(c: &RunConfig, rel_tol: f64) -> RunOutput {
    let resolved = c.resolve("test").expect("valid config");
    let game = &resolved.game;
    let eq = solve_equilibrium(game, Backend::for_method(c.lp)).expect("exact solve");
    let v = eq.value(game.initial_state());
    let tol = rel_tol * v;
    let uniform = PolicyTable::uniform(game, game.num_actions());
    let uniform_expl = joint::red_exploitability(game, &eq, &uniform).expect("uniform");
    assert!(
        uniform_expl > tol,
        "the threshold {tol} would pass the uniform policy ({uniform_expl})"
    );

    let out = run(c);
    let s = &out.summary;
    assert!((s.exact_value_s0 - v).abs() < 1e-9 * v);
    assert!(
        (s.value_estimate_s0 - v).abs() <= tol,
        "{}/{}: val Q(s_0) = {} vs V*_0 = {v} (tolerance {tol})",
        c.scenario,
        c.lp,
        s.value_estimate_s0
    );
    assert!(
        s.exploitability >= -1e-9 && s.exploitability <= tol,
        "{}/{}: exploitability {} (tolerance {tol}, uniform {uniform_expl})",
        c.scenario,
        c.lp,
        s.exploitability
    );
    assert_eq!(s.lp_solver, Backend::for_method(c.lp).name());
    assert!(s.env_steps >= c.learners.maql.episodes as u64);
    out
}

#[test]
fn toy_game_converges_with_both_lp_methods() {
    for lp in LpMethod::ALL {
        let out = assert_learns(&config("2v2-toy", lp, 3000), 0.005);
        // Curves: every checkpoint records the TD loss and ε, and the loss
        // at the end is below the loss of the first chunk of episodes.
        let loss: Vec<f64> = out
            .curves
            .iter()
            .filter(|p| p.metric == metric::Q_LOSS)
            .map(|p| p.value)
            .collect();
        assert_eq!(loss.len(), 5);
        assert!(loss[4] < loss[0], "{loss:?}");
        let eps: Vec<f64> = out
            .curves
            .iter()
            .filter(|p| p.metric == metric::EPSILON)
            .map(|p| p.value)
            .collect();
        assert_eq!(eps.len(), 5);
        assert!(eps.windows(2).all(|w| w[1] <= w[0]), "{eps:?}");
    }
}

#[test]
fn three_v_three_learns_at_reduced_budget() {
    // At a short budget a greedier Red gets s_0's value up sooner (the
    // default's heavy Red exploration pays off only over the full budget).
    let mut c = config("3v3", LpMethod::Ds, 8000);
    c.learners.maql.epsilon_start = 0.5;
    c.learners.maql.epsilon_end = 0.1;
    c.learners.maql.blue_epsilon_end = 0.1;
    assert_learns(&c, 0.03);
}

#[test]
fn same_seed_same_numbers() {
    let c = config("2v2-toy", LpMethod::Ds, 500);
    let (a, b) = (run(&c), run(&c));
    assert_eq!(a.curves_without_timings(), b.curves_without_timings());
    let strip = |o: &RunOutput| o.summary.without_timings();
    assert_eq!(strip(&a), strip(&b));
    assert_eq!(a.policy, b.policy);
    assert_eq!(a.forecast, b.forecast);
    assert_eq!(a.decision_rewards, b.decision_rewards);

    // A different seed explores differently.
    let mut other = c.clone();
    other.seed = 4;
    assert_ne!(
        run(&other).curves_without_timings(),
        a.curves_without_timings()
    );
}

#[test]
fn bad_values_are_input_errors_naming_the_key() {
    let base = config("2v2-toy", LpMethod::Ds, 10);
    for (set, key) in [
        ("maql.episodes=0", "episodes"),
        ("maql.epsilon_start=1.5", "epsilon_start"),
        ("maql.epsilon_red_start=1.5", "epsilon_start"),
        ("maql.epsilon_end=-0.1", "epsilon_end"),
        ("maql.blue_epsilon_start=2", "blue_epsilon_start"),
        ("maql.epsilon_blue_end=nan", "blue_epsilon_end"),
        ("maql.epsilon_decay_fraction=1.5", "epsilon_decay_fraction"),
        ("maql.epsilon_decay=1.5", "epsilon_decay_fraction"),
        ("maql.alpha_omega=1.5", "alpha_omega"),
        ("maql.q_init=inf", "q_init"),
    ] {
        let e = base
            .with_overrides(&[set.into()])
            .and_then(|c| c.resolve("test").map(|_| ()))
            .expect_err(set);
        assert!(e.is_input(), "{set}: {e}");
        let text = e.to_string();
        assert!(text.contains(&format!("`{key}`")), "{set}: {text}");
        assert!(text.contains("[maql]"), "{set}: {text}");
    }
    let e = base
        .with_overrides(&["maql.learning_rate=0.1".into()])
        .expect_err("unknown key");
    assert!(e.is_input(), "{e}");
}
