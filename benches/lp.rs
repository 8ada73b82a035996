//! LP speed on the real stage games, every compiled backend side by side
//! in one run:
//!
//! - `lp-game/<backend>/<shape>`: one cold solve of the stage game at s_0
//!   (rewards plus γ·V*_1) of 3v3 (27×3), 4v4 (256×4), 5v5 (3125×5) and
//!   line-6v6 (46656×6, SPEC §1.9);
//! - `lp-warm/<variant>/<shape>`: the native solver with its workspace kept:
//!   cold, warm from the support of the same game (`native-warm-same`), and
//!   warm from the support the game had before one entry of its support
//!   moved by 0.1 % of the payoff range (`native-warm`, what a MAQL update
//!   does to a state's game);
//! - `exact-5v5/<backend>`: the full exact solve of 5v5 (250 LPs of 3125×5);
//! - `m2dqn-update-5v5/<backend>`: the LP work of one M2DQN update on 5v5
//!   (32 bootstrap targets, one 3125×5 stage game each);
//! - `exact-factored/<scenario>/<form>`: the exact solve in the factored form
//!   (5v5 to line-64v64) beside the joint form on 5v5, and the exact
//!   exploitability of a product policy on line-20v20.
//!
//! Run: `cargo bench --bench lp` (add `--features highs` for HiGHS);
//! `scripts/bench_medians.py lp-game lp-warm exact-5v5 m2dqn-update` collects the medians into
//! `results/benches/lp.csv`.

use std::time::Duration;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use ndarray::Array2;
use uavcj::game::{Game, State};
use uavcj::lp::separable;
use uavcj::lp::{Backend, NativeSolver};
use uavcj::referee::joint::{solve_equilibrium, stage_matrix};
use uavcj::referee::{factored, product};

/// The stage game at s_0 of each benchmarked scenario.
fn games() -> Vec<(String, Array2<f64>)> {
    ["3v3", "4v4", "5v5", "line-6v6"]
        .into_iter()
        .map(|name| {
            let game = Game::from_spec(name, &[]).expect("scenario");
            let eq = solve_equilibrium(&game, Backend::referee(game.blue_count())).expect("solve");
            let next = eq.values.row(1).to_vec();
            let g = stage_matrix(&game, State { t: 0, head: 0 }, &next);
            (format!("{}x{}", g.nrows(), g.ncols()), g)
        })
        .collect()
}

fn stage_games(c: &mut Criterion) {
    let mut group = c.benchmark_group("lp-game");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_secs(1));
    for (shape, g) in games() {
        for &backend in Backend::compiled() {
            group.bench_with_input(BenchmarkId::new(backend.name(), &shape), &g, |bench, g| {
                bench.iter(|| backend.solve(g.view()).expect("solve"))
            });
        }
    }
    group.finish();
}

fn warm_starts(c: &mut Criterion) {
    let mut group = c.benchmark_group("lp-warm");
    group
        .sample_size(20)
        .measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_secs(1));
    for (shape, g) in games() {
        let mut solver = NativeSolver::new();
        solver.solve(g.view(), None).expect("solve");
        let support = solver.support().to_vec();
        // One entry of the game moves, as after one MAQL update at the state.
        let range =
            g.fold(f64::NEG_INFINITY, |m, &e| m.max(e)) - g.fold(f64::INFINITY, |m, &e| m.min(e));
        let mut moved = g.clone();
        let a = support[0];
        moved[[a, 0]] += 1e-3 * range;
        group.bench_with_input(
            BenchmarkId::new("native-warm-same", &shape),
            &g,
            |bench, g| {
                bench.iter(|| {
                    solver
                        .solve(g.view(), Some(&support))
                        .map(|s| s.value)
                        .expect("solve")
                })
            },
        );
        group.bench_with_input(
            BenchmarkId::new("native-cold", &shape),
            &moved,
            |bench, m| {
                bench.iter(|| {
                    solver
                        .solve(m.view(), None)
                        .map(|s| s.value)
                        .expect("solve")
                })
            },
        );
        group.bench_with_input(
            BenchmarkId::new("native-warm", &shape),
            &moved,
            |bench, m| {
                bench.iter(|| {
                    solver
                        .solve(m.view(), Some(&support))
                        .map(|s| s.value)
                        .expect("solve")
                })
            },
        );
    }
    group.finish();
}

fn exact_5v5(c: &mut Criterion) {
    let mut group = c.benchmark_group("exact-5v5");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(10))
        .warm_up_time(Duration::from_secs(1));
    let game = Game::from_spec("5v5", &[]).expect("built-in scenario");
    for &backend in Backend::compiled() {
        group.bench_function(backend.name(), |bench| {
            bench.iter(|| solve_equilibrium(&game, backend).expect("solve"))
        });
    }
    group.finish();
}

/// The LP work of one M2DQN update on 5v5 under the paper's cost model: the
/// 32 bootstrap targets val[Q(s')] of a batch, each a 3125×5 stage game at a
/// sampled state (here with the exact continuation values in place of the
/// target network's: the same shape and scale of game).
fn m2dqn_update_5v5(c: &mut Criterion) {
    let mut group = c.benchmark_group("m2dqn-update-5v5");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(5))
        .warm_up_time(Duration::from_secs(1));
    let game = Game::from_spec("5v5", &[]).expect("built-in scenario");
    let eq = solve_equilibrium(&game, Backend::referee(game.blue_count())).expect("solve");
    let (steps, n) = (game.steps(), game.blue_count());
    // 32 states spread over the horizon and the heads (fixed, no RNG).
    let batch: Vec<Array2<f64>> = (0..32)
        .map(|k| {
            let t = (k * 7) % (steps - 1);
            let next = eq.values.row(t + 1).to_vec();
            stage_matrix(&game, State { t, head: k % n }, &next)
        })
        .collect();
    for &backend in Backend::compiled() {
        group.bench_function(backend.name(), |bench| {
            bench.iter(|| {
                batch
                    .iter()
                    .map(|g| backend.value(g.view()).expect("solve"))
                    .sum::<f64>()
            })
        });
    }
    // The same 32 games as separable games, solved by the factored L
    // (native restricted games, cold: no warm rows).
    let separable: Vec<(usize, Vec<f64>)> = (0..32)
        .map(|k| {
            let t = (k * 7) % (steps - 1);
            let next = eq.values.row(t + 1).to_vec();
            (t, game.continuation(k % n, &next))
        })
        .collect();
    group.bench_function("factored-native", |bench| {
        bench.iter(|| {
            separable
                .iter()
                .map(|(t, d)| {
                    let sep = separable::Separable {
                        m: game.red_count(),
                        n,
                        c: game.jam_step(*t),
                        d,
                    };
                    separable::solve_separable(sep, sep.c_spread(), Backend::Native, &[], &|| {
                        String::new()
                    })
                    .expect("solve")
                    .value
                })
                .sum::<f64>()
        })
    });
    group.finish();
}

/// The exact solve in the factored form (SPEC §1.8) against the joint form
/// (native) on 5v5, and the factored form alone where the joint one cannot
/// go (restricted games by native up to N = 8, microlp beyond).
fn exact_factored(c: &mut Criterion) {
    let mut group = c.benchmark_group("exact-factored");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(5))
        .warm_up_time(Duration::from_secs(1));
    let five = Game::from_spec("5v5", &[]).expect("built-in scenario");
    group.bench_function("5v5/joint-native", |bench| {
        bench.iter(|| solve_equilibrium(&five, Backend::Native).expect("solve"))
    });
    for name in ["5v5", "line-8v8", "line-10v10", "line-20v20", "line-64v64"] {
        let game = Game::from_spec(name, &[]).expect("scenario");
        let backend = factored::default_backend(&game);
        let solver = factored::restricted_solver(&game, backend);
        group.bench_function(format!("{name}/factored-{solver}"), |bench| {
            bench.iter(|| factored::solve_equilibrium(&game, backend).expect("solve"))
        });
    }
    // Red's exact exploitability of a mixed product policy (M2AC's kind):
    // Blue's best response in O(T·N·M·N²), given V*_0.
    let game = Game::from_spec("line-20v20", &[]).expect("scenario");
    let (m, n) = (game.red_count(), game.blue_count());
    let red = product::ProductPolicy::from_fn(&game, |s| {
        let w: Vec<f64> = (0..m * n)
            .map(|ik| 1.0 + ((s.t * 31 + s.head * 17 + ik * 3) % 5) as f64)
            .collect();
        w.chunks(n)
            .flat_map(|row| {
                let total: f64 = row.iter().sum();
                row.iter().map(move |v| v / total)
            })
            .collect()
    })
    .expect("a product policy");
    group.bench_function("line-20v20/red-exploitability", |bench| {
        bench.iter(|| product::red_exploitability(&game, 183.7, &red).expect("exploitability"))
    });
    group.finish();
}

criterion_group!(
    benches,
    stage_games,
    warm_starts,
    exact_5v5,
    m2dqn_update_5v5,
    exact_factored
);
criterion_main!(benches);
