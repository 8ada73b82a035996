//! The native matrix-game solver against the general-purpose backends:
//! the same value (to 1e-9 of the payoff range) with both strategies
//! certified, on seeded random games of every real stage-game shape, on
//! constructed degenerate games, and on every stage game of the exact
//! equilibrium of 3v3, 4v4 and 5v5; warm starts change nothing; bad input
//! is an `Error::Lp` naming the shape.

use ndarray::{Array2, ArrayView2};
use rand::Rng;
use uavcj::Error;
use uavcj::game::{Game, State};
use uavcj::lp::{Backend, GameSolution, NATIVE_MAX_COLS, NativeSolver};
use uavcj::referee::joint::{solve_equilibrium, stage_matrix};
use uavcj::rng::{Rng64, rng_stream};

/// max G − min G (1 for a constant game).
fn range(g: ArrayView2<f64>) -> f64 {
    let lo = g.fold(f64::INFINITY, |m, &e| m.min(e));
    let hi = g.fold(f64::NEG_INFINITY, |m, &e| m.max(e));
    (hi - lo).max(1.0e-300)
}

/// x and y are distributions that certify the value within 1e-9 of the range.
fn assert_certified(name: &str, g: ArrayView2<f64>, s: &GameSolution) {
    let tol = 1e-9 * range(g);
    for p in [&s.x, &s.y] {
        assert!(p.iter().all(|q| (0.0..=1.0).contains(q)), "{name}: {p:?}");
        assert!((p.iter().sum::<f64>() - 1.0).abs() <= 1e-12, "{name}: sum");
    }
    let lower = g
        .columns()
        .into_iter()
        .map(|c| c.iter().zip(&s.x).map(|(e, p)| e * p).sum::<f64>())
        .fold(f64::INFINITY, f64::min);
    let upper = g
        .outer_iter()
        .map(|r| r.iter().zip(&s.y).map(|(e, p)| e * p).sum::<f64>())
        .fold(f64::NEG_INFINITY, f64::max);
    assert!(
        lower >= s.value - tol && upper <= s.value + tol,
        "{name}: [{lower}, {upper}] vs {}",
        s.value
    );
}

/// Native, microlp and (when `clarabel`) Clarabel agree on `g`.
fn agree(g: ArrayView2<f64>, clarabel: bool, what: &str) {
    let tol = 1e-9 * range(g);
    let native = Backend::Native
        .solve(g)
        .unwrap_or_else(|e| panic!("{what}: {e}"));
    assert_certified(&format!("native {what}"), g, &native);
    let mut others = vec![Backend::Microlp];
    if clarabel {
        others.push(Backend::Clarabel);
    }
    #[cfg(feature = "highs")]
    others.push(Backend::HighsDs);
    for b in others {
        let s = b.solve(g).unwrap_or_else(|e| panic!("{b} {what}: {e}"));
        assert!(
            (s.value - native.value).abs() <= tol,
            "{what}: native {} vs {b} {}",
            native.value,
            s.value
        );
    }
}

/// A random game of `rows`×`cols` of one of four kinds: uniform, small
/// integers (ties and degenerate bases), duplicated and dominated rows, or
/// entries of order 1000 differing by a few units (the UAV games' shape).
fn random_game(rng: &mut Rng64, rows: usize, cols: usize, kind: usize) -> Array2<f64> {
    let mut g = Array2::from_shape_fn((rows, cols), |_| match kind {
        0 => rng.random::<f64>(),
        1 => f64::from(rng.random_range(0..4u8)),
        _ => 1000.0 + 5.0 * rng.random::<f64>(),
    });
    if kind == 2 && rows > 1 {
        for a in 0..rows / 2 {
            let src = rng.random_range(0..rows);
            let row = g.row(src).to_owned();
            let shift = if a % 2 == 0 {
                0.0
            } else {
                -rng.random::<f64>()
            };
            g.row_mut(a).assign(&row.mapv(|e| e + shift));
        }
    }
    g
}

#[test]
fn native_agrees_with_the_general_solvers_on_ten_thousand_games() {
    let mut rng = rng_stream(2024, "tests/lp_native");
    // (rows, cols, games, every how many also through Clarabel)
    let plan: [(usize, usize, usize, usize); 10] = [
        (1, 5, 200, 10),
        (7, 1, 200, 10),
        (2, 2, 1000, 10),
        (5, 3, 1000, 10),
        (9, 8, 900, 10),
        (27, 3, 3500, 10),
        (256, 4, 2500, 25),
        (60, 7, 400, 25),
        (3125, 5, 250, 50),
        (46656, 6, 50, 0),
    ];
    let mut count = 0;
    for (rows, cols, games, every) in plan {
        for k in 0..games {
            let g = random_game(&mut rng, rows, cols, k % 4);
            let clarabel = every > 0 && k % every == 0;
            agree(g.view(), clarabel, &format!("{rows}×{cols} game {k}"));
            count += 1;
        }
    }
    assert!(count >= 10_000);
}

#[test]
fn native_is_exact_on_constructed_degenerate_games() {
    let cases: Vec<(Array2<f64>, f64)> = vec![
        // Rock-paper-scissors: value 0.
        (
            ndarray::array![[0.0, -1.0, 1.0], [1.0, 0.0, -1.0], [-1.0, 1.0, 0.0]],
            0.0,
        ),
        // A constant game: every strategy is optimal.
        (Array2::from_elem((6, 4), 3.5), 3.5),
        // A pure saddle with ties around it.
        (
            ndarray::array![[1.0, 1.0, 1.0], [1.0, 1.0, 1.0], [0.0, 2.0, 1.0]],
            1.0,
        ),
        // Duplicate optimal rows and a dominated one: value 1/2.
        (
            ndarray::array![[1.0, 0.0], [0.0, 1.0], [1.0, 0.0], [0.2, 0.2]],
            0.5,
        ),
        // One row; one column.
        (ndarray::array![[3.0, 1.0, 2.0]], 1.0),
        (ndarray::array![[3.0], [1.0], [2.0]], 3.0),
        // Eight columns, all of them needed (a cyclic game): value 1/8.
        (
            Array2::from_shape_fn((8, 8), |(a, b)| if a == b { 1.0 } else { 0.0 }),
            0.125,
        ),
    ];
    for (k, (g, value)) in cases.iter().enumerate() {
        let s = Backend::Native.solve(g.view()).unwrap();
        assert_certified(&format!("case {k}"), g.view(), &s);
        assert!(
            (s.value - value).abs() <= 1e-12,
            "case {k}: {} vs {value}",
            s.value
        );
        agree(g.view(), true, &format!("case {k}"));
    }
}

#[test]
fn native_agrees_on_every_stage_game_of_the_paper_equilibria() {
    for name in ["3v3", "4v4", "5v5"] {
        let game = Game::from_spec(name, &[]).unwrap();
        let eq = solve_equilibrium(&game, Backend::Microlp).unwrap();
        let native = solve_equilibrium(&game, Backend::Native).unwrap();
        let n = game.blue_count();
        for t in 0..game.steps() {
            let next: Vec<f64> = eq.values.row(t + 1).to_vec();
            for head in 0..n {
                let g = stage_matrix(&game, State { t, head }, &next);
                let tol = 1e-9 * range(g.view());
                let s = Backend::Native.solve(g.view()).unwrap();
                assert_certified(&format!("{name} t={t} h={head}"), g.view(), &s);
                assert!(
                    (s.value - eq.values[[t, head]]).abs() <= tol,
                    "{name} t={t} h={head}"
                );
                assert!(
                    (native.values[[t, head]] - eq.values[[t, head]]).abs()
                        <= 1e-9 * eq.values[[t, head]].abs().max(1.0),
                    "{name}: V*_{t}({head})"
                );
            }
        }
    }
}

#[test]
fn warm_starts_give_the_cold_answer() {
    let mut rng = rng_stream(7, "tests/lp_native/warm");
    let mut cold = NativeSolver::new();
    let mut warm = NativeSolver::new();
    for (rows, cols) in [(27, 3), (256, 4), (3125, 5)] {
        for k in 0..60 {
            let g = random_game(&mut rng, rows, cols, k % 4);
            let base = cold.solve(g.view(), None).unwrap().clone();
            let support = cold.support().to_vec();
            // Warm from its own support, and from the support of a perturbed game.
            let again = warm.solve(g.view(), Some(&support)).unwrap().clone();
            let tol = 1e-12 * range(g.view()).max(1.0);
            assert!(
                (again.value - base.value).abs() <= tol,
                "{rows}×{cols} #{k}"
            );
            assert_certified("warm", g.view(), &again);
            let mut h = g.clone();
            h.mapv_inplace(|e| e + 1e-3 * rng.random::<f64>());
            let perturbed = cold.solve(h.view(), None).unwrap().value;
            let from_old = warm.solve(h.view(), Some(&support)).unwrap().value;
            assert!(
                (perturbed - from_old).abs() <= tol,
                "{rows}×{cols} #{k} perturbed"
            );
        }
    }
    // Warm starts skip the saddle pre-check: a pure saddle and a constant
    // game, started from a row off the saddle, still get the cold answer.
    for (rows, cols, g) in [
        (2, 2, vec![3.0, 5.0, 1.0, 4.0]),
        (3, 2, vec![2.0, 2.0, 2.0, 2.0, 2.0, 2.0]),
        (3, 3, vec![1.0, 0.0, 0.0, 7.0, 6.0, 8.0, 0.0, 1.0, 0.0]),
    ] {
        let g = ndarray::Array2::from_shape_vec((rows, cols), g).unwrap();
        let base = cold.solve(g.view(), None).unwrap().value;
        for start in 0..rows {
            let again = warm.solve(g.view(), Some(&[start])).unwrap().clone();
            assert!((again.value - base).abs() <= 1e-12, "{g} from row {start}");
            assert_certified("warm saddle", g.view(), &again);
        }
    }
}

#[test]
fn the_same_matrix_gives_the_same_bits_from_any_thread() {
    let mut rng = rng_stream(11, "tests/lp_native/threads");
    let g = random_game(&mut rng, 3125, 5, 0);
    let here = Backend::Native.solve(g.view()).unwrap();
    let there: Vec<GameSolution> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..3)
            .map(|_| scope.spawn(|| Backend::Native.solve(g.view()).unwrap()))
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for s in there {
        assert_eq!(s, here);
    }
}

#[test]
fn bad_games_are_lp_errors_naming_the_shape() {
    let nine = Array2::<f64>::zeros((4, NATIVE_MAX_COLS + 1));
    let mut cases: Vec<(Array2<f64>, &str)> = vec![
        (Array2::zeros((0, 3)), "0×3"),
        (Array2::zeros((3, 0)), "3×0"),
        (nine, "4×9"),
    ];
    let mut nan = Array2::from_elem((27, 3), 1.0);
    nan[[5, 1]] = f64::NAN;
    cases.push((nan, "27×3"));
    let mut inf = Array2::from_elem((4, 2), 1.0);
    inf[[0, 0]] = f64::INFINITY;
    cases.push((inf, "4×2"));
    // No saddle point, and max G − min G overflows.
    let wide = ndarray::array![[f64::MAX, -f64::MAX], [-f64::MAX, f64::MAX]];
    cases.push((wide, "overflows"));
    for (g, needle) in cases {
        let e = Backend::Native.solve(g.view()).unwrap_err();
        assert!(
            matches!(
                e,
                Error::Lp {
                    solver: "native",
                    ..
                }
            ),
            "{e}"
        );
        assert!(e.to_string().contains(needle), "{needle}: {e}");
    }
}
