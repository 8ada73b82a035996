//! Unit tests of the native solver, against an independent brute-force
//! solver (support enumeration) on small games.

use super::*;

/// SplitMix64: a tiny deterministic generator for test games.
struct SplitMix64(u64);

impl SplitMix64 {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in 0..n.
    fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
}

/// Entries uniform in [1, 2].
fn uniform_game(rng: &mut SplitMix64, rows: usize, cols: usize) -> Vec<f64> {
    (0..rows * cols).map(|_| 1.0 + rng.unit()).collect()
}

/// Integer entries 1..=levels (many ties), with a share of rows copied
/// from earlier rows (duplicates).
fn degenerate_game(rng: &mut SplitMix64, rows: usize, cols: usize, levels: usize) -> Vec<f64> {
    let mut g = Vec::with_capacity(rows * cols);
    for a in 0..rows {
        if a > 0 && rng.below(3) == 0 {
            let src = rng.below(a);
            for b in 0..cols {
                g.push(g[src * cols + b]);
            }
        } else {
            for _ in 0..cols {
                g.push(1.0 + rng.below(levels) as f64);
            }
        }
    }
    g
}

/// Additive game like the UAV reward: rows are all tuples of per-unit
/// choices, each contributing an integer vector over the columns, so
/// many rows tie and optimal strategies are rarely unique.
fn additive_game(rng: &mut SplitMix64, units: usize, choices: usize, cols: usize) -> Vec<f64> {
    let terms: Vec<f64> = (0..units * choices * cols)
        .map(|_| rng.below(4) as f64)
        .collect();
    let rows = choices.pow(units as u32);
    let mut g = vec![1.0; rows * cols];
    for a in 0..rows {
        let mut rest = a;
        for i in 0..units {
            let c = rest % choices;
            rest /= choices;
            for b in 0..cols {
                g[a * cols + b] += terms[(i * choices + c) * cols + b];
            }
        }
    }
    g
}

/// Game with many optimal strategies: the first rows form a symmetric
/// game, the others are convex combinations of pairs of them (ties), and
/// the last column duplicates the first.
fn many_optima_game(rng: &mut SplitMix64, base: usize, rows: usize) -> Vec<f64> {
    let cols = base + 1;
    let mut g = vec![0.0; rows * cols];
    for a in 0..base {
        for b in 0..base {
            // Cyclic skew-symmetric base: value 0 before the shift.
            let d = (b + base - a) % base;
            g[a * cols + b] = if d == 0 {
                0.0
            } else if d % 2 == 1 {
                -1.0
            } else {
                1.0
            };
        }
    }
    for a in base..rows {
        let (i, j) = (rng.below(base), rng.below(base));
        for b in 0..base {
            g[a * cols + b] = 0.5 * (g[i * cols + b] + g[j * cols + b]);
        }
    }
    for a in 0..rows {
        g[a * cols + base] = g[a * cols];
    }
    g.iter_mut().for_each(|v| *v += 2.0);
    g
}

/// Entries 1 + (level + eps·noise) / 2 with iid levels in {0, 1, 2}: few
/// distinct rows, so rows nearly equal to within eps abound and bases
/// are ill-conditioned (cond ≈ 1 / eps).
fn near_tie_game(rng: &mut SplitMix64, rows: usize, cols: usize, eps: f64) -> Vec<f64> {
    (0..rows * cols)
        .map(|_| 1.0 + 0.5 * (rng.below(3) as f64 + eps * rng.unit()))
        .collect()
}

/// (lower, upper) certificate of the workspace's strategies on g.
fn certificate(ws: &NativeWorkspace, g: &[f64], rows: usize, cols: usize) -> (f64, f64) {
    let (x, y) = (ws.x(), ws.y());
    assert_eq!(x.len(), rows);
    assert_eq!(y.len(), cols);
    assert!(x.iter().chain(y).all(|&p| p >= 0.0 && p.is_finite()));
    assert!((x.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    assert!((y.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    let support: Vec<usize> = (0..rows).filter(|&a| x[a] > 0.0).collect();
    assert_eq!(support, ws.support());
    let lower = (0..cols)
        .map(|b| (0..rows).map(|a| x[a] * g[a * cols + b]).sum::<f64>())
        .fold(f64::INFINITY, f64::min);
    let upper = (0..rows)
        .map(|a| (0..cols).map(|b| g[a * cols + b] * y[b]).sum::<f64>())
        .fold(f64::NEG_INFINITY, f64::max);
    (lower, upper)
}

/// Solves cold, certifies to `tol`, re-solves warm from the support and
/// checks the value agrees; returns the value.
fn solve_checked(ws: &mut NativeWorkspace, g: &[f64], rows: usize, cols: usize, tol: f64) -> f64 {
    ws.solve(g, rows, cols, None).unwrap();
    let value = ws.value();
    let (lower, upper) = certificate(ws, g, rows, cols);
    assert!(
        (lower - value).abs() <= tol && (upper - value).abs() <= tol,
        "{rows}×{cols}: lower {lower} value {value} upper {upper}"
    );
    let support = ws.support().to_vec();
    ws.solve(g, rows, cols, Some(&support)).unwrap();
    assert!(
        (ws.value() - value).abs() <= 1e-12,
        "warm {} cold {value}",
        ws.value()
    );
    let (lower, upper) = certificate(ws, g, rows, cols);
    assert!((lower - value).abs() <= tol && (upper - value).abs() <= tol);
    value
}

/// Solves A z = rhs (n×n, row-major) by Gaussian elimination with
/// partial pivoting; None when singular.
fn gauss(mut a: Vec<f64>, mut rhs: Vec<f64>, n: usize) -> Option<Vec<f64>> {
    for c in 0..n {
        let p = (c..n).max_by(|&i, &j| a[i * n + c].abs().total_cmp(&a[j * n + c].abs()))?;
        if a[p * n + c].abs() < 1e-10 {
            return None;
        }
        for j in 0..n {
            a.swap(c * n + j, p * n + j);
        }
        rhs.swap(c, p);
        for r in c + 1..n {
            let f = a[r * n + c] / a[c * n + c];
            for j in c..n {
                a[r * n + j] -= f * a[c * n + j];
            }
            rhs[r] -= f * rhs[c];
        }
    }
    let mut z = vec![0.0; n];
    for r in (0..n).rev() {
        let s: f64 = (r + 1..n).map(|j| a[r * n + j] * z[j]).sum();
        z[r] = (rhs[r] - s) / a[r * n + r];
    }
    Some(z)
}

/// Values of every equilibrium with square supports S×T whose
/// indifference systems are nonsingular (Shapley–Snow: at least one
/// exists), found by enumeration.
fn brute_force_values(g: &[f64], rows: usize, cols: usize) -> Vec<f64> {
    let mut values = Vec::new();
    for s_mask in 1u32..(1 << rows) {
        let s: Vec<usize> = (0..rows).filter(|&a| s_mask >> a & 1 == 1).collect();
        for t_mask in 1u32..(1 << cols) {
            let t: Vec<usize> = (0..cols).filter(|&b| t_mask >> b & 1 == 1).collect();
            let k = s.len();
            if t.len() != k {
                continue;
            }
            // x on S: Σ_a x_a G_ab − v = 0 (b ∈ T), Σ x = 1; unknowns (x, v).
            let n = k + 1;
            let mut ax = vec![0.0; n * n];
            let mut ay = vec![0.0; n * n];
            for (i, &b) in t.iter().enumerate() {
                for (j, &a) in s.iter().enumerate() {
                    ax[i * n + j] = g[a * cols + b];
                    ay[j * n + i] = g[a * cols + b];
                }
                ax[i * n + k] = -1.0;
                ay[i * n + k] = -1.0;
            }
            for j in 0..k {
                ax[k * n + j] = 1.0;
                ay[k * n + j] = 1.0;
            }
            let mut rhs = vec![0.0; n];
            rhs[k] = 1.0;
            let (Some(xs), Some(ys)) = (gauss(ax, rhs.clone(), n), gauss(ay, rhs, n)) else {
                continue;
            };
            let (v, w) = (xs[k], ys[k]);
            if xs[..k].iter().chain(&ys[..k]).any(|&p| p < -1e-12) {
                continue;
            }
            let red_ok = (0..cols).all(|b| {
                let s_b: f64 = s.iter().zip(&xs).map(|(&a, &p)| p * g[a * cols + b]).sum();
                s_b >= v - 1e-11
            });
            let blue_ok = (0..rows).all(|a| {
                let s_a: f64 = t.iter().zip(&ys).map(|(&b, &p)| p * g[a * cols + b]).sum();
                s_a <= w + 1e-11
            });
            if red_ok && blue_ok {
                values.push(v);
            }
        }
    }
    values
}

#[test]
fn rock_paper_scissors() {
    let g: Vec<f64> = [0.0, -1.0, 1.0, 1.0, 0.0, -1.0, -1.0, 1.0, 0.0]
        .iter()
        .map(|v| v + 2.0)
        .collect();
    let mut ws = NativeWorkspace::new();
    ws.solve(&g, 3, 3, None).unwrap();
    assert!((ws.value() - 2.0).abs() < 1e-14);
    for p in ws.x().iter().chain(ws.y()) {
        assert!((p - 1.0 / 3.0).abs() < 1e-14);
    }
    assert_eq!(ws.support(), &[0, 1, 2]);
}

#[test]
fn biased_rock_paper_scissors() {
    let g: Vec<f64> = [0.0, -0.25, 0.5, 0.25, 0.0, -0.05, -0.5, 0.05, 0.0]
        .iter()
        .map(|v| v + 1.0)
        .collect();
    let mut ws = NativeWorkspace::new();
    ws.solve(&g, 3, 3, None).unwrap();
    let expected = [1.0 / 16.0, 10.0 / 16.0, 5.0 / 16.0];
    assert!((ws.value() - 1.0).abs() < 1e-14);
    for (p, e) in ws.x().iter().zip(&expected) {
        assert!((p - e).abs() < 1e-14, "x {:?}", ws.x());
    }
    for (p, e) in ws.y().iter().zip(&expected) {
        assert!((p - e).abs() < 1e-14, "y {:?}", ws.y());
    }
}

#[test]
fn pure_saddle_point() {
    // Row 1 and column 2 form a saddle with value 3.
    let g = [1.0, 5.0, 2.0, 4.0, 6.0, 3.0, 2.0, 1.0, 1.5];
    let mut ws = NativeWorkspace::new();
    ws.solve(&g, 3, 3, None).unwrap();
    assert_eq!(ws.value(), 3.0);
    assert_eq!(ws.x(), &[0.0, 1.0, 0.0]);
    assert_eq!(ws.y(), &[0.0, 0.0, 1.0]);
    assert_eq!(ws.support(), &[1]);
}

#[test]
fn single_row_and_single_column() {
    let mut ws = NativeWorkspace::new();
    ws.solve(&[3.0, 1.5, 2.0, 1.5], 1, 4, None).unwrap();
    assert_eq!(ws.value(), 1.5);
    assert_eq!(ws.x(), &[1.0]);
    assert_eq!(ws.y(), &[0.0, 1.0, 0.0, 0.0]);
    ws.solve(&[3.0, 1.5, 4.0, 4.0], 4, 1, None).unwrap();
    assert_eq!(ws.value(), 4.0);
    assert_eq!(ws.x(), &[0.0, 0.0, 1.0, 0.0]);
    assert_eq!(ws.y(), &[1.0]);
    ws.solve(&[2.5], 1, 1, None).unwrap();
    assert_eq!((ws.value(), ws.x(), ws.y()), (2.5, &[1.0][..], &[1.0][..]));
}

#[test]
fn duplicate_and_dominated_rows() {
    let rps = [2.0, 1.0, 3.0, 3.0, 2.0, 1.0, 1.0, 3.0, 2.0];
    let mut g = Vec::new();
    // Each RPS row three times, then rows dominated by a mixture.
    for _ in 0..3 {
        g.extend_from_slice(&rps);
    }
    g.extend_from_slice(&[1.9, 1.9, 1.9, 1.0, 1.0, 1.0, 1.5, 1.2, 1.9]);
    let rows = g.len() / 3;
    let mut ws = NativeWorkspace::new();
    let value = solve_checked(&mut ws, &g, rows, 3, 1e-14);
    assert!((value - 2.0).abs() < 1e-14);
    for p in ws.y() {
        assert!((p - 1.0 / 3.0).abs() < 1e-14);
    }
    assert!(ws.support().iter().all(|&a| a < 9));
}

#[test]
fn constant_and_tied_games() {
    let mut ws = NativeWorkspace::new();
    let g = vec![1.5; 20 * 4];
    assert_eq!(solve_checked(&mut ws, &g, 20, 4, 0.0), 1.5);
    // All columns equal: every y is optimal, value = max row entry.
    let g: Vec<f64> = (0..30)
        .flat_map(|a| [1.0 + (a % 7) as f64 / 7.0; 3])
        .collect();
    let value = solve_checked(&mut ws, &g, 30, 3, 1e-15);
    assert!((value - (1.0 + 6.0 / 7.0)).abs() < 1e-15);
}

#[test]
fn bad_input_is_an_error() {
    let mut ws = NativeWorkspace::new();
    let g = [1.0; 6];
    assert!(ws.solve(&g, 0, 3, None).is_err());
    assert!(ws.solve(&g, 2, 0, None).is_err());
    assert!(ws.solve(&g, 2, 4, None).is_err());
    assert!(ws.solve(&g, usize::MAX, 2, None).is_err());
    let err = ws.solve(&vec![1.0; 3125 * 9], 3125, 9, None).unwrap_err();
    assert!(
        err.contains("3125×9") && err.contains("at most 8 columns"),
        "{err}"
    );
    for bad in [f64::NAN, f64::INFINITY, -1.0, 0.0, -0.0] {
        let mut h = g;
        h[4] = bad;
        let err = ws.solve(&h, 2, 3, None).unwrap_err();
        assert!(err.contains("(1, 1)"), "{err}");
        let err = ws.solve(&h, 2, 3, Some(&[0])).unwrap_err();
        assert!(err.contains("(1, 1)"), "{err}");
        assert!(ws.solve(&h, 2, 3, Some(&[1])).is_err());
    }
    assert!(
        ws.solve(&g, 2, 3, Some(&[2]))
            .unwrap_err()
            .contains("out of range")
    );
    // The workspace still works after errors.
    ws.solve(&g, 2, 3, Some(&[1, 1, 0])).unwrap();
    assert_eq!(ws.value(), 1.0);
}

#[test]
fn brute_force_agrees_on_small_games() {
    let mut rng = SplitMix64(1);
    let mut ws = NativeWorkspace::new();
    let mut games = 0;
    for round in 0..3000 {
        let rows = 1 + rng.below(6);
        let cols = 1 + rng.below(4);
        let g = match round % 3 {
            0 => uniform_game(&mut rng, rows, cols),
            1 => degenerate_game(&mut rng, rows, cols, 3),
            _ => degenerate_game(&mut rng, rows, cols, 2),
        };
        let value = solve_checked(&mut ws, &g, rows, cols, 1e-12);
        let reference = brute_force_values(&g, rows, cols);
        assert!(!reference.is_empty(), "no equilibrium found for {g:?}");
        for v in reference {
            assert!(
                (v - value).abs() < 1e-9,
                "{rows}×{cols} {g:?}: {v} vs {value}"
            );
        }
        games += 1;
    }
    assert_eq!(games, 3000);
}

#[test]
fn certificates_on_random_games() {
    let mut rng = SplitMix64(2);
    let mut ws = NativeWorkspace::new();
    for (rows, cols, count) in [(27, 3, 200), (256, 4, 100), (3125, 5, 20), (46656, 6, 3)] {
        for i in 0..count {
            let g = match i % 3 {
                0 => uniform_game(&mut rng, rows, cols),
                1 => degenerate_game(&mut rng, rows, cols, 4),
                _ => degenerate_game(&mut rng, rows, cols, 2),
            };
            solve_checked(&mut ws, &g, rows, cols, 1e-10);
        }
    }
}

#[test]
fn certificates_on_structured_games() {
    let mut rng = SplitMix64(3);
    let mut ws = NativeWorkspace::new();
    for (units, cols) in [(3, 3), (4, 4), (5, 5)] {
        for _ in 0..5 {
            let g = additive_game(&mut rng, units, cols, cols);
            let rows = g.len() / cols;
            solve_checked(&mut ws, &g, rows, cols, 1e-10);
        }
    }
    for base in [3, 5, 7] {
        for _ in 0..10 {
            let g = many_optima_game(&mut rng, base, 200);
            let value = solve_checked(&mut ws, &g, 200, base + 1, 1e-12);
            assert!((value - 2.0).abs() < 1e-12);
        }
    }
}

#[test]
fn nearly_equal_rows() {
    let mut rng = SplitMix64(5);
    let mut ws = NativeWorkspace::new();
    for eps in [1e-14, 1e-11, 1e-9, 1e-8, 1e-7, 1e-5] {
        for (rows, cols, count) in [(12, 3, 100), (200, 5, 40), (3125, 5, 4), (1000, 8, 4)] {
            for _ in 0..count {
                let g = near_tie_game(&mut rng, rows, cols, eps);
                solve_checked(&mut ws, &g, rows, cols, 1e-11);
            }
        }
    }
}

#[test]
fn wide_payoff_range() {
    // Entries 10^[-3, 3]: the solver scales internally, and certifies
    // relative to the value.
    let mut rng = SplitMix64(6);
    let mut ws = NativeWorkspace::new();
    for (rows, cols) in [(30, 4), (300, 6), (40, 8)] {
        for _ in 0..30 {
            let g: Vec<f64> = (0..rows * cols)
                .map(|_| 10f64.powf(6.0 * rng.unit() - 3.0))
                .collect();
            ws.solve(&g, rows, cols, None).unwrap();
            let value = ws.value();
            let (lower, upper) = certificate(&ws, &g, rows, cols);
            assert!(upper - lower <= 1e-10 * value, "{lower} {value} {upper}");
        }
    }
}

#[test]
fn product_form_updates_match_a_refactorisation() {
    // After a solve the final basis is still in the workspace: B⁻¹, xb
    // and q from the pivots' updates agree with a fresh factorisation.
    let mut rng = SplitMix64(7);
    let mut ws = NativeWorkspace::new();
    for eps in [1e-3, 1e-9] {
        for _ in 0..20 {
            let (rows, cols) = (500, 6);
            let g = near_tie_game(&mut rng, rows, cols, eps);
            ws.solve(&g, rows, cols, None).unwrap();
            let (xb, q) = (ws.xb, ws.q);
            ws.refactor::<6>().unwrap();
            for (updated, fresh) in xb.iter().zip(&ws.xb).chain(q.iter().zip(&ws.q)) {
                let error = (*updated - *fresh).hi.abs();
                assert!(
                    error <= 1e-18 * (1.0 + fresh.hi.abs()),
                    "{updated:?} {fresh:?}"
                );
            }
        }
    }
}

#[test]
fn warm_start_matches_cold_and_is_deterministic() {
    let mut rng = SplitMix64(4);
    let (rows, cols) = (3125, 5);
    let g = uniform_game(&mut rng, rows, cols);
    let mut cold = NativeWorkspace::new();
    cold.solve(&g, rows, cols, None).unwrap();
    let mut again = NativeWorkspace::new();
    again.solve(&g, rows, cols, None).unwrap();
    assert_eq!(cold.value().to_bits(), again.value().to_bits());
    assert_eq!(cold.x(), again.x());
    assert_eq!(cold.y(), again.y());
    let mut warm = NativeWorkspace::new();
    warm.solve(&g, rows, cols, Some(cold.support())).unwrap();
    assert!((warm.value() - cold.value()).abs() <= 1e-12);
    assert_eq!(warm.support(), cold.support());
    assert_eq!(warm.rounds(), 1);
    // Warm from a perturbed game's support still gives the cold value.
    let h: Vec<f64> = g.iter().map(|v| v + 1e-3 * rng.unit()).collect();
    cold.solve(&h, rows, cols, None).unwrap();
    warm.solve(&h, rows, cols, Some(again.support())).unwrap();
    assert!((warm.value() - cold.value()).abs() <= 1e-12);
}
