//! Learners beyond the joint form (SPEC §1.8, issue "swarms beyond the
//! paper"): the factored L of M2DQN's additive head against the joint LP,
//! per-jammer sampling against the joint draws it replaces, the factored
//! referee against the joint one on the same trained learner, and runs at
//! sizes whose joint action space does not fit an index.

use ndarray::{Array1, Array2};
use rand::{Rng, SeedableRng};
use uavcj::learn::{Algorithm, NullObserver};
use uavcj::lp::separable::{Separable, solve_separable};
use uavcj::lp::{Backend, CERTIFICATE_TOL};
use uavcj::nn::{AdditiveQ, FactorisedPolicy};
use uavcj::run::{self, RunConfig};

fn rng(seed: u64) -> rand::rngs::StdRng {
    rand::rngs::StdRng::seed_from_u64(seed)
}

/// One additive output row: random, or with many ties (entries rounded to
/// a coarse grid, which makes the games degenerate).
fn additive_row(head: &AdditiveQ, r: &mut rand::rngs::StdRng, ties: bool) -> Array1<f32> {
    Array1::from_shape_fn(head.n_outputs(), |_| {
        let v: f32 = 2.0 * r.random::<f32>() - 1.0;
        if ties { (v * 2.0).round() / 2.0 } else { v }
    })
}

/// The factored L of an additive game equals the joint LP's value, and the
/// product of its marginals with its y certify that value in the joint
/// matrix: 2v2 to 5v5 (and 3v2, 2v5), random and tied rows.
#[test]
fn the_factored_l_of_an_additive_head_equals_the_joint_lp() {
    let mut r = rng(13);
    for (m, n) in [(2, 2), (3, 3), (4, 4), (5, 5), (3, 2), (2, 5)] {
        let head = AdditiveQ::new(m, n).unwrap();
        let joint_actions = n.pow(m as u32);
        for case in 0..30 {
            let row = additive_row(&head, &mut r, case % 2 == 1);
            let scale = 40.0;
            let mut g = Array2::zeros((joint_actions, n));
            head.matrix_into(row.view(), scale, &mut g).unwrap();
            let joint = Backend::Native.solve(g.view()).unwrap();
            let (mut c, mut d) = (vec![0.0; m * n * n], vec![0.0; n]);
            head.separable_into(row.view(), scale, &mut c, &mut d)
                .unwrap();
            let sep = Separable { m, n, c: &c, d: &d };
            let fact = solve_separable(sep, sep.c_spread(), Backend::Native, &[], &|| {
                format!("{m}v{n} case {case}")
            })
            .unwrap();
            let range = g.fold(f64::NEG_INFINITY, |a, &b| a.max(b))
                - g.fold(f64::INFINITY, |a, &b| a.min(b));
            let tol = 1e-9 * range.max(1.0);
            assert!(
                (fact.value - joint.value).abs() <= tol,
                "{m}v{n} case {case}: factored {} vs joint {}",
                fact.value,
                joint.value
            );
            // The expanded product policy and y certify the value.
            let x: Vec<f64> = (0..joint_actions)
                .map(|a| {
                    let mut rest = a;
                    (0..m)
                        .map(|i| {
                            let k = rest % n;
                            rest /= n;
                            fact.marginals[i * n + k]
                        })
                        .product()
                })
                .collect();
            let lower = (0..n)
                .map(|b| (0..joint_actions).map(|a| x[a] * g[[a, b]]).sum::<f64>())
                .fold(f64::INFINITY, f64::min);
            let upper = (0..joint_actions)
                .map(|a| (0..n).map(|b| fact.y[b] * g[[a, b]]).sum::<f64>())
                .fold(f64::NEG_INFINITY, f64::max);
            let cert = 2.0 * CERTIFICATE_TOL * range.max(1.0);
            assert!(
                lower >= joint.value - cert && upper <= joint.value + cert,
                "{m}v{n} case {case}: [{lower}, {upper}] around {}",
                joint.value
            );
        }
    }
}

/// Per-jammer sampling makes the very draws of the joint sampler where the
/// joint index fits (so stored runs reproduce), and explores uniformly per
/// jammer beyond it with the same β.
#[test]
fn per_jammer_sampling_makes_the_joint_draws() {
    let pol = FactorisedPolicy::new(3, 4).unwrap();
    let mut r = rng(5);
    for case in 0..200 {
        let z: Array1<f64> = Array1::from_shape_fn(12, |_| 3.0 * r.random::<f64>());
        let eps = [0.0, 0.3, 1.0][case % 3];
        let (mut r1, mut r2) = (rng(case as u64), rng(case as u64));
        let (a, beta) = pol.sample_behaviour(z.view(), eps, &mut r1).unwrap();
        let mut targets = [0; 3];
        let beta2 = pol
            .sample_behaviour_targets(z.view(), eps, &mut r2, &mut targets)
            .unwrap();
        assert_eq!(pol.decode(a).unwrap(), targets.to_vec(), "case {case}");
        assert_eq!(beta.to_bits(), beta2.to_bits(), "case {case}");
        let lp = pol.log_prob(z.view(), a).unwrap();
        assert_eq!(
            lp.to_bits(),
            pol.log_prob_targets(z.view(), &targets).unwrap().to_bits()
        );
    }
    // 20 jammers × 20 targets: 20^20 joint actions do not fit an index.
    let big = FactorisedPolicy::new(20, 20).unwrap();
    assert_eq!(big.n_joint(), 0);
    assert!(
        big.sample(Array1::<f64>::zeros(400).view(), &mut r)
            .is_err()
    );
    let mut targets = vec![0; 20];
    let mut counts = vec![0usize; 20];
    for _ in 0..4000 {
        let beta = big
            .sample_behaviour_targets(Array1::<f64>::zeros(400).view(), 1.0, &mut r, &mut targets)
            .unwrap();
        // β of the joint uniform: 20^-20.
        assert!((beta / 20f64.powi(-20) - 1.0).abs() < 1e-9);
        counts[targets[7]] += 1;
    }
    // Jammer 7's targets are uniform: each of 20 bins near 200 of 4000.
    assert!(
        counts.iter().all(|&c| (140..=260).contains(&c)),
        "{counts:?}"
    );
}

fn config(scenario: &str, algorithm: Algorithm, sets: &[&str]) -> RunConfig {
    let mut keys: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    keys.push("eval.latency_episodes=1".into());
    keys.push("eval.forecast_episodes=2".into());
    RunConfig {
        scenario: scenario.into(),
        algorithm,
        ..RunConfig::default()
    }
    .with_overrides(&keys)
    .unwrap()
}

/// The same trained learner judged by the factored and by the joint
/// referee: the same numbers to 1e-9 of V*_0 (M2AC's product policies, and
/// MAQL's joint tables, on 3v3).
#[test]
fn the_factored_referee_judges_as_the_joint_one() {
    for (algorithm, sets) in [
        (
            Algorithm::M2ac,
            vec!["m2ac.episodes=40", "eval.checkpoints=3"],
        ),
        (
            Algorithm::Maql,
            vec!["maql.episodes=300", "eval.checkpoints=3"],
        ),
    ] {
        let run_in = |form: &str| {
            let mut s = sets.clone();
            let key = format!("lp_form={form}");
            s.push(&key);
            let resolved = config("3v3", algorithm, &s).resolve("test").unwrap();
            run::run(&resolved, &NullObserver).unwrap()
        };
        let (f, j) = (run_in("factored"), run_in("joint"));
        let v = j.summary.exact_value_s0;
        let close = |a: f64, b: f64, what: &str| {
            assert!((a - b).abs() <= 1e-9 * v, "{algorithm} {what}: {a} vs {b}");
        };
        close(f.summary.exact_value_s0, v, "V*_0");
        close(
            f.summary.exploitability,
            j.summary.exploitability,
            "exploitability",
        );
        close(
            f.summary.j_vs_mpe_blue,
            j.summary.j_vs_mpe_blue,
            "J vs the MPE Blue",
        );
        close(
            f.summary.value_estimate_s0,
            j.summary.value_estimate_s0,
            "value estimate",
        );
        if let (Some(a), Some(b)) = (f.summary.blue_exploitability, j.summary.blue_exploitability) {
            close(a, b, "Blue exploitability");
        }
        for (a, b) in f
            .curves_without_timings()
            .iter()
            .zip(&j.curves_without_timings())
        {
            assert_eq!(
                (&a.metric, a.episode, a.thread),
                (&b.metric, b.episode, b.thread)
            );
            close(a.value, b.value, &a.metric);
        }
        let (fb, jb) = (
            &f.summary.thread_br_values_s0,
            &j.summary.thread_br_values_s0,
        );
        assert_eq!(fb.len(), jb.len());
        for (&a, &b) in fb.iter().zip(jb) {
            close(a, b, "thread best response");
        }
    }
}

/// M2AC and M2DQN with the factored L train and are judged exactly at
/// 10v10 (10^10 joint actions), where the joint form refuses; the judged
/// numbers are those of a policy (exploitability ≥ 0 up to rounding).
#[test]
fn learners_train_and_are_judged_beyond_the_joint_form() {
    for (algorithm, sets) in [
        (
            Algorithm::M2ac,
            vec!["m2ac.episodes=3", "m2ac.learning_starts=32"],
        ),
        (
            Algorithm::M2dqn,
            vec![
                "m2dqn.episodes=3",
                "m2dqn.lp_form=factored",
                "m2dqn.learning_starts=32",
            ],
        ),
    ] {
        let mut s = sets.clone();
        s.push("eval.checkpoints=2");
        let c = config("line-10v10", algorithm, &s);
        let resolved = c.resolve("test").unwrap();
        let out = run::run(&resolved, &NullObserver).unwrap();
        let v = out.summary.exact_value_s0;
        assert!(v > 0.0);
        assert!(out.summary.exploitability >= -1e-9 * v, "{algorithm}");
        assert!(out.summary.exploitability <= v, "{algorithm}");
        if let Some(b) = out.summary.blue_exploitability {
            assert!(b >= -1e-9 * v);
        }
        // The heatmap: each jammer's marginals sum to 1.
        for i in 0..10 {
            let sum: f64 = out
                .policy
                .iter()
                .filter(|p| p.jammer == i && p.thread == out.policy[0].thread)
                .map(|p| p.prob)
                .sum();
            assert!((sum - 1.0).abs() < 1e-9);
        }
        // The joint referee refuses this size.
        let joint = config(
            "line-10v10",
            algorithm,
            &[&s[..], &["lp_form=joint"]].concat(),
        );
        let e = joint.resolve("test").unwrap_err().to_string();
        assert!(e.contains("joint"), "{e}");
    }
    // MAQL and M2DQN with the joint LP refuse it, saying what would work.
    let e = config("line-10v10", Algorithm::M2dqn, &[])
        .resolve("test")
        .unwrap_err()
        .to_string();
    assert!(e.contains("m2dqn.lp_form"), "{e}");
    assert!(
        config("line-10v10", Algorithm::Maql, &[])
            .resolve("test")
            .is_err()
    );
}

/// M2DQN with the factored L: same seed, same numbers; and 1 or 2 worker
/// threads give the same numbers.
#[test]
fn factored_m2dqn_is_deterministic() {
    let c = config(
        "4v4",
        Algorithm::M2dqn,
        &[
            "m2dqn.episodes=30",
            "m2dqn.lp_form=factored",
            "eval.checkpoints=3",
        ],
    );
    let resolved = c.resolve("test").unwrap();
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| run::run(&resolved, &NullObserver).unwrap());
    let two = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap()
        .install(|| run::run(&resolved, &NullObserver).unwrap());
    assert_eq!(one.summary.without_timings(), two.summary.without_timings());
    assert_eq!(one.curves_without_timings(), two.curves_without_timings());
    assert_eq!(one.policy, two.policy);
    // Checkpoints judge, they do not train: 2 or 5 of them, the same learner.
    let fewer = config(
        "4v4",
        Algorithm::M2dqn,
        &[
            "m2dqn.episodes=30",
            "m2dqn.lp_form=factored",
            "eval.checkpoints=2",
        ],
    )
    .resolve("test")
    .unwrap();
    let other = run::run(&fewer, &NullObserver).unwrap();
    assert_eq!(
        other.summary.without_timings(),
        one.summary.without_timings()
    );
    assert_eq!(other.policy, one.policy);
}
