//! The partition form of the exact referee (SPEC §1.11), on one core:
//! - `exact-partition/<scenario>/<physics>`: the whole solve (line-8v8 and
//!   line-10v10 under `outage` and `rate`);
//! - `partition-response/M<m>xN<n>/<physics>`: one exact best response (the
//!   subset DP) to a fixed mixed Blue at t = 0 of line-MvN, for M = 4..14
//!   at N = 8 and N = 4..14 at M = 8: how its cost grows with M and N.
//!
//! Run: `cargo bench --bench referee`; `scripts/bench_medians.py
//! exact-partition partition-response --out results/benches/referee.csv`
//! collects the medians.

use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use uavcj::game::Game;
use uavcj::lp::Backend;
use uavcj::referee::partition::{self, oracle::Oracle};

fn game(scenario: &str, physics: &str) -> Game {
    Game::from_spec(scenario, &[format!("physics={physics}")]).expect("scenario")
}

fn one_core() -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("a pool")
}

fn exact_partition(c: &mut Criterion) {
    let mut group = c.benchmark_group("exact-partition");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(20))
        .warm_up_time(Duration::from_secs(1));
    let pool = one_core();
    for scenario in ["line-8v8", "line-10v10"] {
        for physics in ["outage", "rate"] {
            let g = game(scenario, physics);
            let backend = Backend::referee(g.blue_count());
            group.bench_function(format!("{scenario}/{physics}"), |bench| {
                bench.iter(|| {
                    pool.install(|| partition::solve_equilibrium(&g, backend).expect("solve"))
                })
            });
        }
    }
    group.finish();
}

fn partition_response(c: &mut Criterion) {
    let mut group = c.benchmark_group("partition-response");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_millis(500));
    let sizes = (4..=14)
        .map(|m| (m, 8))
        .chain((4..=14).filter(|&n| n != 8).map(|n| (8, n)));
    for (m, n) in sizes {
        for physics in ["outage", "rate"] {
            let g = game(&format!("line-{m}v{n}"), physics);
            let oracle = Oracle::new(&g, 0);
            // A fixed mixed Blue over every head, heavier on the first.
            let mut y: Vec<f64> = (0..n).map(|b| 1.0 / (1.0 + b as f64)).collect();
            let sum: f64 = y.iter().sum();
            y.iter_mut().for_each(|p| *p /= sum);
            group.bench_function(format!("M{m:02}xN{n:02}/{physics}"), |bench| {
                bench.iter(|| oracle.best_dp(&y))
            });
        }
    }
    group.finish();
}

criterion_group!(benches, exact_partition, partition_response);
criterion_main!(benches);
