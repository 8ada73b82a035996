//! LP speed on the real stage games: one matrix-game solve per backend for
//! the 27×3 (3v3), 256×4 (4v4) and 3125×5 (5v5) games at s_0, and the full
//! 5v5 exact solve (250 LPs of 3125×5) per LP method.
//!
//! Run: `cargo bench --bench lp` (add `--features highs` for HiGHS).

use std::time::Duration;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use uavcj::exact::{solve_equilibrium, stage_matrix};
use uavcj::game::{Game, State};
use uavcj::lp::{Backend, LpMethod};

fn stage_games(c: &mut Criterion) {
    let mut group = c.benchmark_group("lp-game");
    group
        .sample_size(20)
        .measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_secs(1));
    for name in ["3v3", "4v4", "5v5"] {
        let game = Game::from_spec(name, &[]).expect("built-in scenario");
        // The real stage game at s_0: rewards plus γ·V*_1 from the equilibrium.
        let eq = solve_equilibrium(&game, Backend::for_method(LpMethod::Ds)).expect("solve");
        let next = eq.values.row(1).to_vec();
        let g = stage_matrix(&game, State { t: 0, head: 0 }, &next);
        let shape = format!("{}x{}", g.nrows(), g.ncols());
        for &backend in Backend::compiled() {
            group.bench_with_input(BenchmarkId::new(backend.name(), &shape), &g, |bench, g| {
                bench.iter(|| backend.solve(g.view()).expect("solve"))
            });
        }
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

criterion_group!(benches, stage_games, exact_5v5);
criterion_main!(benches);
