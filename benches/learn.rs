//! Learner benchmarks (SPEC §4), one group per question:
//!
//! - `decide/<algorithm>/<size>`: one decision from a state to Red's joint
//!   action, on a briefly trained learner, cycling through the states of an
//!   evaluation episode from s_0 (M2AC: N critics, argmin, one actor; M2DQN:
//!   forward pass + LP; MAQL: table lookup + LP; MMD: a lookup of the
//!   state's M softmaxes, one draw per jammer). The paper's bound is 0.05 s.
//! - `train/<algorithm>/<size>`: training throughput at equal budgets —
//!   wall time of `EPISODES` training episodes from s_0 (no exploring starts,
//!   so every run takes exactly T steps per episode and thread), evaluation
//!   excluded; criterion reports environment steps per second. Updates start
//!   at once (warm-up = one batch, no actor delay) and M2AC's final critic
//!   refit is left out, so this is the cost of a training *step*; whole-run
//!   training times at the default budgets are in the sweep's `runs` table.
//!   MAQL's and M2DQN's LPs are cheap while their values are still ≈ 0 (a
//!   zero table, a zero-initialised output layer: pure saddle points skip
//!   the LP), so their throughput here is an upper bound; the sweep's
//!   whole runs give the per-step cost at real budgets.
//!
//! MMD runs without exploring starts here, so its episodes run from s_0 to T
//! like everyone's (its default one-step rollouts need uniform starts).
//!
//! The variants benched are the registered learners' report keys
//! (`uavcj::learn::variants`, reference rows aside): LP learners with `ds`
//! (the generic microlp) and `native` (the project's solver; M2DQN with its
//! target cache, MAQL with warm starts), and `m2dqn-factored`, M2DQN's
//! additive head with the factored L (native restricted games, target
//! cache); `UAVCJ_BENCH_IPM=1` adds `ipm`.

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use uavcj::game::State;
use uavcj::learn::{Algorithm, Learner, NullObserver, Referee, TrainContext, Variant};
use uavcj::lp::LpMethod;
use uavcj::rng::{rng_stream, sample_index};
use uavcj::run::{ResolvedRun, RunConfig};
use uavcj::store::LearnerLpForm;

const SIZES: [&str; 3] = ["3v3", "4v4", "5v5"];

/// Episodes per training measurement (per thread for M2AC).
const EPISODES: usize = 4;

/// The registered learners' variants (`uavcj::learn::variants`), reference
/// rows aside; `ipm` only with `UAVCJ_BENCH_IPM`.
fn variants() -> Vec<Variant> {
    let ipm = std::env::var_os("UAVCJ_BENCH_IPM").is_some();
    uavcj::learn::variants()
        .into_iter()
        .filter(|v| !v.algorithm.is_reference())
        .filter(|v| ipm || v.lp != LpMethod::Ipm)
        .collect()
}

fn resolved(size: &str, variant: &Variant, episodes: usize) -> ResolvedRun {
    let Variant {
        algorithm: alg,
        lp,
        lp_solver: solver,
        lp_form,
        ..
    } = variant.clone();
    let config = RunConfig {
        scenario: size.into(),
        algorithm: alg,
        lp,
        lp_solver: solver,
        exploring_starts: false,
        ..RunConfig::default()
    };
    let mut keys = vec![format!("{alg}.episodes={episodes}")];
    match alg {
        Algorithm::M2ac => keys.extend([
            "m2ac.learning_starts=32".to_string(),
            "m2ac.actor_delay=0".to_string(),
            "m2ac.critic_refit_episodes=0".to_string(),
        ]),
        Algorithm::M2dqn => {
            keys.push("m2dqn.learning_starts=32".to_string());
            if solver.is_some() {
                keys.push("m2dqn.target_cache=true".to_string());
            }
        }
        // Every other learner at its defaults.
        _ => {}
    }
    if lp_form == LearnerLpForm::Factored {
        keys.push(format!("{alg}.lp_form=factored"));
    }
    config
        .with_overrides(&keys)
        .and_then(|c| c.resolve("bench"))
        .expect("valid bench config")
}

/// Trains with one checkpoint; returns the learner and the training time.
fn train(r: &ResolvedRun) -> (Box<dyn Learner>, Duration) {
    let c = &r.config;
    let backend = r.learner_backend();
    let eq = Referee::solve(&r.game, r.referee_form()).expect("exact solve");
    let mut ctx = TrainContext::new(
        &r.game,
        &eq,
        backend,
        c.seed,
        c.exploring_starts,
        &NullObserver,
        1,
    );
    let learner = c.learner().train(&mut ctx).expect("training succeeds");
    (learner, ctx.train_time())
}

fn decide(c: &mut Criterion) {
    let mut group = c.benchmark_group("decide");
    group
        .sample_size(30)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    for size in SIZES {
        for variant in variants() {
            let name = variant.key.clone();
            let r = resolved(size, &variant, 20);
            let (mut learner, _) = train(&r);
            // The states of one evaluation episode against the equilibrium Blue.
            let eq = Referee::solve(&r.game, r.referee_form()).expect("exact solve");
            let mut rng = rng_stream(1, "bench/decide");
            let mut states = Vec::new();
            let mut s = r.game.initial_state();
            let mut targets = vec![0; r.game.red_count()];
            while s.t < r.game.steps() {
                states.push(s);
                learner.decide(s, &mut rng, &mut targets).expect("decision");
                let b = sample_index(eq.blue.at(s), &mut rng);
                s = r.game.step_targets(s, &targets, b).next;
            }
            let mut k = 0;
            group.bench_function(BenchmarkId::new(&name, size), |bench| {
                bench.iter(|| {
                    let s: State = states[k % states.len()];
                    k += 1;
                    learner
                        .decide(black_box(s), &mut rng, &mut targets)
                        .expect("decision");
                    black_box(targets[0])
                })
            });
        }
    }
    group.finish();
}

fn training(c: &mut Criterion) {
    let mut group = c.benchmark_group("train");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_millis(100))
        .measurement_time(Duration::from_secs(5));
    for size in SIZES {
        for variant in variants() {
            let (alg, name) = (variant.algorithm, variant.key.clone());
            let r = resolved(size, &variant, EPISODES);
            let threads = if alg == Algorithm::M2ac {
                r.game.blue_count()
            } else {
                1
            };
            let steps = (EPISODES * threads * r.game.steps()) as u64;
            group.throughput(Throughput::Elements(steps));
            group.bench_function(BenchmarkId::new(&name, size), |bench| {
                bench.iter_custom(|iters| (0..iters).map(|_| train(&r).1).sum())
            });
        }
    }
    group.finish();
}

criterion_group!(benches, decide, training);
criterion_main!(benches);
