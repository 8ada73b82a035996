//! The matrix-game LP (SPEC §2), checked for every compiled backend against
//! closed forms and LP duality: a returned (value, x, y) is right exactly when
//! x guarantees Red at least the value, y holds Red to at most the value, and
//! both are probability vectors.

use ndarray::{Array2, ArrayView2, array};
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use uavcj::Error;
use uavcj::lp::{Backend, GameSolution, LpMethod, solve};

/// Accuracy asked of every backend: 1e-9 of the entry scale max(1, max|G|),
/// i.e. 1e-6 on the games with payoffs of order 1000.
fn tol(g: ArrayView2<f64>) -> f64 {
    1e-9 * g.fold(1.0_f64, |m, e| m.max(e.abs()))
}

fn solve_with(backend: Backend, g: ArrayView2<f64>) -> GameSolution {
    match backend.solve(g) {
        Ok(s) => s,
        Err(e) => panic!(
            "{}: {e} on a {}×{} game",
            backend.name(),
            g.nrows(),
            g.ncols()
        ),
    }
}

/// x and y are probability vectors of the right lengths and certify `value`:
/// min_b (xᵀG)_b ≥ value − tol and max_a (Gy)_a ≤ value + tol.
fn assert_certified(backend: Backend, g: ArrayView2<f64>, s: &GameSolution) {
    let name = backend.name();
    let tol = tol(g);
    assert_eq!(s.x.len(), g.nrows(), "{name}: x length");
    assert_eq!(s.y.len(), g.ncols(), "{name}: y length");
    for p in [&s.x, &s.y] {
        assert!(
            p.iter().all(|q| (0.0..=1.0).contains(q)),
            "{name}: not a probability vector {p:?}"
        );
        let total: f64 = p.iter().sum();
        assert!(
            (total - 1.0).abs() <= 1e-12,
            "{name}: probabilities sum to {total}"
        );
    }
    let red_guarantee = g
        .columns()
        .into_iter()
        .map(|col| col.iter().zip(&s.x).map(|(e, p)| e * p).sum::<f64>())
        .fold(f64::INFINITY, f64::min);
    let blue_guarantee = g
        .outer_iter()
        .map(|row| row.iter().zip(&s.y).map(|(e, p)| e * p).sum::<f64>())
        .fold(f64::NEG_INFINITY, f64::max);
    assert!(
        red_guarantee >= s.value - tol,
        "{name}: x guarantees only {red_guarantee}, value {} (tol {tol:e})",
        s.value
    );
    assert!(
        blue_guarantee <= s.value + tol,
        "{name}: y concedes {blue_guarantee}, value {} (tol {tol:e})",
        s.value
    );
}

fn assert_close(what: &str, got: &[f64], want: &[f64], tol: f64) {
    assert_eq!(got.len(), want.len(), "{what}: length");
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        assert!(
            (g - w).abs() <= tol,
            "{what}[{i}] = {g}, expected {w} (tol {tol:e}); got {got:?}"
        );
    }
}

/// Solves with every compiled backend, certifies each answer and checks the
/// closed-form value and (unique) strategies.
fn check_closed_form(g: ArrayView2<f64>, value: f64, x: &[f64], y: &[f64]) {
    // Strategies are pinned less tightly than the value: an interior point
    // stops at a gap of ~1e-10, which moves a unique equilibrium by ~1e-8.
    let strategy_tol = 1e-7;
    for &backend in Backend::compiled() {
        let s = solve_with(backend, g);
        assert_certified(backend, g, &s);
        let name = backend.name();
        assert!(
            (s.value - value).abs() <= tol(g),
            "{name}: value {} expected {value}",
            s.value
        );
        assert_close(&format!("{name} x"), &s.x, x, strategy_tol);
        assert_close(&format!("{name} y"), &s.y, y, strategy_tol);
    }
}

#[test]
fn rock_paper_scissors_is_uniform_with_value_zero() {
    let g = array![[0.0, -1.0, 1.0], [1.0, 0.0, -1.0], [-1.0, 1.0, 0.0]];
    let third = [1.0 / 3.0; 3];
    check_closed_form(g.view(), 0.0, &third, &third);
}

#[test]
fn biased_rock_paper_scissors_matches_openspiel() {
    // OpenSpiel lp_solver_test: x = y = (1, 10, 5)/16 equalises every column
    // (0.25·10 − 0.5·5 = 0, −0.25 + 0.05·5 = 0, 0.5 − 0.05·10 = 0), and the
    // game is skew-symmetric, so the value is 0.
    let g = array![[0.0, -0.25, 0.5], [0.25, 0.0, -0.05], [-0.5, 0.05, 0.0]];
    let p = [1.0 / 16.0, 10.0 / 16.0, 5.0 / 16.0];
    check_closed_form(g.view(), 0.0, &p, &p);
}

#[test]
fn two_by_two_closed_form_on_large_payoffs() {
    // [[a, b], [c, d]] without a saddle point: value (ad − bc)/(a + d − b − c),
    // x_0 = (d − c)/(a + d − b − c), y_0 = (d − b)/(a + d − b − c).
    // Shifted to order 1000, as the UAV payoffs are.
    let (a, b, c, d) = (1003.0, 997.0, 995.0, 1001.0);
    let den = a + d - b - c;
    let g = array![[a, b], [c, d]];
    let x0 = (d - c) / den;
    let y0 = (d - b) / den;
    check_closed_form(
        g.view(),
        (a * d - b * c) / den,
        &[x0, 1.0 - x0],
        &[y0, 1.0 - y0],
    );
}

#[test]
fn pure_saddle_point_gives_pure_strategies() {
    // Row minima 1, 2, 0 and column maxima 5, 2, 7: saddle at (1, 1), value 2.
    let g = array![[3.0, 1.0, 4.0], [5.0, 2.0, 6.0], [0.0, 1.0, 7.0]];
    check_closed_form(g.view(), 2.0, &[0.0, 1.0, 0.0], &[0.0, 1.0, 0.0]);
}

#[test]
fn dominated_rows_and_columns_get_probability_zero() {
    // Rows 0 and 1 with columns 0 and 1 are a symmetric game of value 1.5
    // (x = y = (1/2, 1/2)). Row 2 pays 1 < 1.5 against that y and column 2
    // costs Blue 4 > 1.5 against that x, so neither may be played.
    let g = array![[3.0, 0.0, 4.0], [0.0, 3.0, 4.0], [1.0, 1.0, 4.0]];
    check_closed_form(g.view(), 1.5, &[0.5, 0.5, 0.0], &[0.5, 0.5, 0.0]);
}

#[test]
fn value_shifts_and_scales_with_the_payoffs() {
    // val(αG + c) = α·val(G) + c for α > 0.
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
    let g = Array2::from_shape_fn((27, 3), |_| rng.random_range(0.0..10.0));
    let h = g.mapv(|e| 37.5 * e + 612.25);
    for &backend in Backend::compiled() {
        let sg = solve_with(backend, g.view());
        let sh = solve_with(backend, h.view());
        assert_certified(backend, g.view(), &sg);
        assert_certified(backend, h.view(), &sh);
        let want = 37.5 * sg.value + 612.25;
        assert!(
            (sh.value - want).abs() <= tol(h.view()),
            "{}: val(αG + c) = {}, expected {want}",
            backend.name(),
            sh.value
        );
    }
}

/// One random game: shapes of the real games and small ones; entry scales
/// from 1 to 1000; continuous, integer (many ties and degeneracy),
/// offset-dominated (order 1000 with small spread) and skewed (most entries
/// within a hair of the minimum) entries.
fn random_game(rng: &mut Xoshiro256PlusPlus, i: usize) -> Array2<f64> {
    let (m, n) = match i {
        0..=29 => (27, 3),
        30..=59 => (256, 4),
        60..=63 => (3125, 5),
        _ => (rng.random_range(1..=9), rng.random_range(1..=6)),
    };
    let scale = [1.0, 10.0, 100.0, 1000.0][i % 4];
    match (i / 4) % 4 {
        0 => Array2::from_shape_fn((m, n), |_| rng.random_range(0.0..scale)),
        1 => Array2::from_shape_fn((m, n), |_| {
            f64::from(rng.random_range(0..5_i32)) * scale / 4.0
        }),
        2 => Array2::from_shape_fn((m, n), |_| scale - rng.random_range(0.0..scale / 100.0)),
        _ => Array2::from_shape_fn((m, n), |_| scale * rng.random_range(0.0..1.0_f64).powi(8)),
    }
}

#[test]
fn random_games_agree_across_backends_and_are_certified() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(20240708);
    for i in 0..100 {
        let g = random_game(&mut rng, i);
        let tol = tol(g.view());
        let mut values = Vec::new();
        for &backend in Backend::compiled() {
            let s = solve_with(backend, g.view());
            assert_certified(backend, g.view(), &s);
            values.push((backend.name(), s.value));
        }
        let (first, v0) = values[0];
        for &(name, v) in &values[1..] {
            assert!(
                (v - v0).abs() <= tol,
                "game {i} ({}×{}): {name} value {v} vs {first} {v0} (tol {tol:e})",
                g.nrows(),
                g.ncols()
            );
        }
    }
}

#[test]
fn same_game_gives_the_same_bits_on_any_thread() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(99);
    let g = Array2::from_shape_fn((256, 4), |_| rng.random_range(1.0..1000.0));
    let bits = |s: &GameSolution| {
        let mut b = vec![s.value.to_bits()];
        b.extend(s.x.iter().chain(&s.y).map(|q| q.to_bits()));
        b
    };
    for &backend in Backend::compiled() {
        let here = bits(&solve_with(backend, g.view()));
        let there: Vec<Vec<u64>> = std::thread::scope(|scope| {
            let handles: Vec<_> = (0..3)
                .map(|_| scope.spawn(|| bits(&solve_with(backend, g.view()))))
                .collect();
            handles
                .into_iter()
                .map(|h| h.join().expect("solver thread panicked"))
                .collect()
        });
        for other in there {
            assert_eq!(
                here,
                other,
                "{}: result differs between threads",
                backend.name()
            );
        }
    }
}

fn assert_refused(g: ArrayView2<f64>, what: &str) {
    for &backend in Backend::compiled() {
        match backend.solve(g) {
            Err(Error::Lp { solver, message }) => {
                assert_eq!(solver, backend.name());
                assert!(!message.is_empty());
            }
            other => panic!(
                "{}: {what} should be an Error::Lp, got {other:?}",
                backend.name()
            ),
        }
    }
}

#[test]
fn non_finite_entries_are_refused() {
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let mut g = array![[1.0, 2.0], [3.0, 0.5]];
        g[[1, 0]] = bad;
        assert_refused(g.view(), &format!("an entry {bad}"));
    }
    assert_refused(array![[f64::NAN]].view(), "a 1×1 NaN game");
}

#[test]
fn overflowing_payoff_range_is_refused() {
    // Finite entries whose difference is not: no rescaling can represent it.
    assert_refused(
        array![[f64::MAX, -f64::MAX], [-f64::MAX, f64::MAX]].view(),
        "a range overflow",
    );
}

#[test]
fn empty_matrices_are_refused() {
    for (m, n) in [(0, 3), (3, 0), (0, 0)] {
        let g = Array2::<f64>::zeros((m, n));
        assert_refused(g.view(), &format!("a {m}×{n} matrix"));
    }
}

#[test]
fn degenerate_shapes_work() {
    // 1×1: the entry. 1×N: Red has no choice, Blue picks the smallest entry.
    // M×1: Blue has no choice, Red picks the largest entry.
    check_closed_form(array![[42.5]].view(), 42.5, &[1.0], &[1.0]);
    check_closed_form(
        array![[5.0, 2.0, 9.0, 3.0]].view(),
        2.0,
        &[1.0],
        &[0.0, 1.0, 0.0, 0.0],
    );
    check_closed_form(
        array![[5.0], [2.0], [9.0], [3.0]].view(),
        9.0,
        &[0.0, 0.0, 1.0, 0.0],
        &[1.0],
    );
    // A constant game: every strategy is optimal; the answer must certify.
    let g = Array2::from_elem((4, 3), 7.0);
    for &backend in Backend::compiled() {
        let s = solve_with(backend, g.view());
        assert_certified(backend, g.view(), &s);
        assert_eq!(s.value, 7.0, "{}", backend.name());
    }
}

#[test]
fn lp_method_parses_and_prints_its_config_names() {
    assert_eq!("ds".parse::<LpMethod>(), Ok(LpMethod::Ds));
    assert_eq!("ipm".parse::<LpMethod>(), Ok(LpMethod::Ipm));
    for m in [LpMethod::Ds, LpMethod::Ipm] {
        assert_eq!(m.to_string().parse::<LpMethod>(), Ok(m));
        assert_eq!(
            serde_json::to_string(&m).expect("serialise"),
            format!("\"{m}\"")
        );
    }
    for bad in ["", "DS", "simplex", "highs-ds", "ipm "] {
        let err = bad.parse::<LpMethod>().expect_err(bad);
        assert!(
            err.contains("\"ds\"") && err.contains("\"ipm\""),
            "message {err:?} lists the valid values"
        );
    }
}

#[test]
fn every_compiled_backend_solves_under_its_own_name() {
    let compiled = Backend::compiled();
    let mut names: Vec<&str> = compiled.iter().map(|b| b.name()).collect();
    names.sort_unstable();
    names.dedup();
    assert_eq!(names.len(), compiled.len(), "recorded names are unique");
    // Biased rock-paper-scissors (OpenSpiel): x = (1/16, 10/16, 5/16).
    let g = array![[0.0, -0.25, 0.5], [0.25, 0.0, -0.05], [-0.5, 0.05, 0.0]];
    for b in compiled {
        assert_eq!(b.to_string(), b.name());
        let s = b.solve(g.view()).expect("solve");
        assert_certified(*b, g.view(), &s);
        for (p, want) in s.x.iter().zip([1.0 / 16.0, 10.0 / 16.0, 5.0 / 16.0]) {
            assert!((p - want).abs() < 1e-6, "{b}: {:?}", s.x);
        }
    }
    for m in [LpMethod::Ds, LpMethod::Ipm] {
        let b = Backend::for_method(m);
        assert_eq!(b.method(), m, "{b} implements {m}");
        assert!(compiled.contains(&b));
    }
}

#[test]
fn free_function_uses_the_method_backend() {
    let g = array![[3.0, 0.0], [0.0, 3.0]];
    for m in [LpMethod::Ds, LpMethod::Ipm] {
        let s = solve(g.view(), m).expect("solve");
        assert_certified(Backend::for_method(m), g.view(), &s);
        assert!((s.value - 1.5).abs() <= 1e-9);
    }
}

/// A stage game of MAQL's table on 4v4 (LP ipm, seed 3, as the committed
/// Table 4 grid trained it) on which Clarabel's interior point stops 4e-5 of
/// the range short of the certificate: the solve finishes with a simplex
/// crossover from its support and agrees with every other backend.
#[test]
fn an_interior_point_short_of_the_certificate_is_finished_by_crossover() {
    let g = fixture(include_str!(
        "../fixtures/clarabel-short-of-certificate-256x4.txt"
    ));
    assert_eq!(g.dim(), (256, 4));
    let ipm = solve_with(Backend::Clarabel, g.view());
    assert_certified(Backend::Clarabel, g.view(), &ipm);
    for &other in Backend::compiled() {
        let s = solve_with(other, g.view());
        assert!(
            (s.value - ipm.value).abs() <= tol(g.view()),
            "{}: {} vs clarabel {}",
            other.name(),
            s.value,
            ipm.value
        );
    }
}

/// A 27×3 stage game from MAQL's training on 3v3 on which HiGHS's interior
/// point ends with status "Unknown" (and at HiGHS's default tolerances stops
/// short of the certificate): it is finished by the native simplex,
/// certified, and agrees with every backend.
#[test]
fn a_game_where_highs_ipm_ends_without_status_is_still_solved() {
    let g = fixture(include_str!("../fixtures/highs-ipm-unknown-status-27x3.txt"));
    assert_eq!(g.dim(), (27, 3));
    let reference = solve_with(Backend::Native, g.view());
    for &backend in Backend::compiled() {
        let s = solve_with(backend, g.view());
        assert_certified(backend, g.view(), &s);
        assert!(
            (s.value - reference.value).abs() <= tol(g.view()),
            "{}: {} vs native {}",
            backend.name(),
            s.value,
            reference.value
        );
    }
}

/// A game stored as text, one row per line.
fn fixture(text: &str) -> Array2<f64> {
    let rows: Vec<Vec<f64>> = text
        .lines()
        .map(|l| l.split_whitespace().map(|v| v.parse().unwrap()).collect())
        .collect();
    Array2::from_shape_fn((rows.len(), rows[0].len()), |(a, b)| rows[a][b])
}
