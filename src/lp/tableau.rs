//! A small dense matrix game by a tableau simplex: the restricted games of
//! the separable solver (a few times N rows), faster there than a general
//! LP backend. Its answers need no trust: the caller certifies them.

use ndarray::ArrayView2;

use super::GameSolution;

/// A small dense matrix game (the restricted games, a few times N rows) by
/// a tableau simplex on Blue's side: with every entry scaled into [1, 2],
/// max Σ w s.t. A w ≤ 1, w ≥ 0 has the slack basis feasible at w = 0, its
/// optimum is 1/val, y = w/Σw, and Red's x is the normalised duals. `None`
/// if it does not finish (the caller then uses the LP backend). Its answer
/// needs no trust: the caller certifies x and y on the whole game.
pub fn dense_game(g: ArrayView2<f64>) -> Option<GameSolution> {
    let (rows, cols) = g.dim();
    let lo = g.fold(f64::INFINITY, |m, &e| m.min(e));
    let hi = g.fold(f64::NEG_INFINITY, |m, &e| m.max(e));
    let range = hi - lo;
    if range.is_nan() || range <= 0.0 {
        // A constant game: any strategies.
        let mut x = vec![0.0; rows];
        x[0] = 1.0;
        return Some(GameSolution {
            value: lo,
            x,
            y: vec![1.0 / cols as f64; cols],
        });
    }
    // Tableau: rows × (cols structural + rows slack + rhs); objective last.
    let width = cols + rows + 1;
    let mut tab = vec![0.0; (rows + 1) * width];
    for r in 0..rows {
        for b in 0..cols {
            tab[r * width + b] = 1.0 + (g[[r, b]] - lo) / range;
        }
        tab[r * width + cols + r] = 1.0;
        tab[r * width + width - 1] = 1.0;
    }
    // Reduced costs (maximise Σ w): stored negated, as z-row = −c.
    for b in 0..cols {
        tab[rows * width + b] = -1.0;
    }
    let mut basis: Vec<usize> = (cols..cols + rows).collect();
    let eps = 1e-12;
    for pivots in 0.. {
        if pivots > 50 * (rows + cols) {
            return None;
        }
        // Entering: the most negative z-row entry (Bland's rule, lowest
        // index, after many pivots, against cycling).
        let z = &tab[rows * width..rows * width + width - 1];
        let enter = if pivots < 10 * (rows + cols) {
            let (j, v) =
                z.iter().enumerate().fold(
                    (0, 0.0),
                    |best, (j, &v)| if v < best.1 { (j, v) } else { best },
                );
            (v < -eps).then_some(j)
        } else {
            z.iter().position(|&v| v < -eps)
        };
        let Some(enter) = enter else { break };
        // Leaving: the minimum ratio, ties to the lowest basic variable.
        let mut leave: Option<(usize, f64)> = None;
        for r in 0..rows {
            let a = tab[r * width + enter];
            if a > eps {
                let ratio = tab[r * width + width - 1] / a;
                let better = match leave {
                    None => true,
                    Some((l, best)) => {
                        ratio < best - 1e-15 || (ratio <= best + 1e-15 && basis[r] < basis[l])
                    }
                };
                if better {
                    leave = Some((r, ratio));
                }
            }
        }
        let (pr, _) = leave?; // unbounded cannot happen on a positive A
        let pivot = tab[pr * width + enter];
        for j in 0..width {
            tab[pr * width + j] /= pivot;
        }
        for r in 0..=rows {
            if r != pr {
                let f = tab[r * width + enter];
                if f != 0.0 {
                    for j in 0..width {
                        tab[r * width + j] -= f * tab[pr * width + j];
                    }
                }
            }
        }
        basis[pr] = enter;
    }
    let mut w = vec![0.0; cols];
    for (r, &v) in basis.iter().enumerate() {
        if v < cols {
            w[v] = tab[r * width + width - 1].max(0.0);
        }
    }
    let duals: Vec<f64> = (0..rows)
        .map(|r| tab[rows * width + cols + r].max(0.0))
        .collect();
    let (sw, sd): (f64, f64) = (w.iter().sum(), duals.iter().sum());
    if !(sw > 0.0 && sd > 0.0) {
        return None;
    }
    Some(GameSolution {
        value: lo + (1.0 / sw - 1.0) * range,
        x: duals.iter().map(|d| d / sd).collect(),
        y: w.iter().map(|v| v / sw).collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lp::Backend;
    use ndarray::Array2;

    /// The dense tableau against the LP backends on games of many shapes:
    /// the same value, and strategies that certify it.
    #[test]
    fn the_dense_tableau_solves_matrix_games() {
        let mut seed = 7u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for (rows, cols) in [
            (1, 1),
            (1, 5),
            (5, 1),
            (3, 3),
            (12, 9),
            (30, 12),
            (9, 30),
            (40, 64),
        ] {
            for _ in 0..5 {
                let g = Array2::from_shape_fn((rows, cols), |_| (10.0 * next()).round() - 3.0);
                let sol = dense_game(g.view()).expect("finishes");
                let reference = Backend::Microlp.solve(g.view()).unwrap();
                let range = g.fold(0.0f64, |m, &e| m.max(e.abs())).max(1.0);
                assert!(
                    (sol.value - reference.value).abs() <= 1e-9 * range,
                    "{rows}x{cols}"
                );
                let lower = g
                    .columns()
                    .into_iter()
                    .map(|col| sol.x.iter().zip(col).map(|(p, e)| p * e).sum::<f64>())
                    .fold(f64::INFINITY, f64::min);
                let upper = (0..rows)
                    .map(|a| sol.y.iter().zip(g.row(a)).map(|(p, e)| p * e).sum::<f64>())
                    .fold(f64::NEG_INFINITY, f64::max);
                assert!(
                    upper - lower <= 1e-9 * range,
                    "{rows}x{cols}: {lower} {upper}"
                );
            }
        }
    }
}
