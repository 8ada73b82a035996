//! The passes over the whole matrix G (steps 3 and 5 of the parent module):
//! the cold-start survey and the row scan, each validating the entries at
//! little more than the cost of reading them, in f64.

use super::MAX_COLS;

/// Σ_i a_i b_i, summed left to right.
#[inline(always)]
pub(super) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).fold(0.0, |s, (&x, &y)| s + x * y)
}

pub(super) fn is_positive_finite(v: f64) -> bool {
    v > 0.0 && v <= f64::MAX
}

pub(super) fn bad_entry(v: f64, a: usize, b: usize, rows: usize, cols: usize) -> String {
    format!(
        "{rows}×{cols} game: entry ({a}, {b}) (flat index {}) is {v}; the native solver needs \
         finite positive entries",
        a * cols + b
    )
}

/// What the cold-start pass over G learns (step 3).
pub(super) struct Survey {
    /// A row maximising min_b G_ab (first one).
    pub(super) maximin_row: usize,
    /// For each column b, a row maximising G_ab (first one).
    pub(super) col_best: [usize; MAX_COLS],
    /// A row maximising Σ_b G_ab (first one).
    pub(super) sum_best: usize,
    /// The largest entry.
    pub(super) g_max: f64,
}

/// One pass over G: validates every entry (Err with its (row, column)) and
/// collects the cold-start rows.
pub(super) fn survey<const N: usize>(grid: &[[f64; N]]) -> Result<Survey, (usize, usize)> {
    let mut survey = Survey {
        maximin_row: 0,
        col_best: [0; MAX_COLS],
        sum_best: 0,
        g_max: 0.0,
    };
    let mut min_entry = f64::INFINITY;
    let mut sums_finite = true;
    let mut maximin = f64::NEG_INFINITY;
    let mut col_max = [f64::NEG_INFINITY; N];
    let mut sum_max = f64::NEG_INFINITY;
    for (a, row) in grid.iter().enumerate() {
        // Selects rather than f64::min: one instruction each (NaN is caught
        // by the sum below instead).
        let mut row_min = f64::INFINITY;
        let mut row_sum = 0.0;
        for &v in row {
            row_min = if v < row_min { v } else { row_min };
            row_sum += v;
        }
        // Validation at the cost of a row, not of an entry: a NaN or
        // infinite entry makes the sum non-finite, a non-positive one the
        // minimum.
        min_entry = if row_min < min_entry {
            row_min
        } else {
            min_entry
        };
        sums_finite &= row_sum <= f64::MAX;
        if row_min > maximin {
            maximin = row_min;
            survey.maximin_row = a;
        }
        if row_sum > sum_max {
            sum_max = row_sum;
            survey.sum_best = a;
        }
        for (b, &v) in row.iter().enumerate() {
            if v > col_max[b] {
                col_max[b] = v;
                survey.col_best[b] = a;
            }
        }
    }
    if !(min_entry > 0.0 && sums_finite)
        && let Some(bad) = first_bad_entry(grid)
    {
        return Err(bad);
    }
    survey.g_max = col_max.iter().fold(0.0, |m, &v| m.max(v));
    Ok(survey)
}

/// (row, column) of the first entry that is not finite and positive.
fn first_bad_entry<const N: usize>(grid: &[[f64; N]]) -> Option<(usize, usize)> {
    grid.iter().enumerate().find_map(|(a, row)| {
        let b = row.iter().position(|&v| !is_positive_finite(v))?;
        Some((a, b))
    })
}

/// Step 5: (G q)_a for every row. Fills `candidates` with the (at most `cap`)
/// rows outside R with (G q)_a > `cut`, largest first, ties to the
/// lower index, and returns max_a (G q)_a. With `CHECK` it also validates G
/// (Err with the first bad entry), at little more than the cost of the scan.
pub(super) fn scan<const N: usize, const CHECK: bool>(
    grid: &[[f64; N]],
    q: &[f64; N],
    in_active: &[bool],
    cut: f64,
    cap: usize,
    candidates: &mut Vec<(f64, usize)>,
) -> Result<f64, (usize, usize)> {
    candidates.clear();
    let mut floor = cut;
    let mut max_gq = f64::NEG_INFINITY;
    let mut col_min = [f64::INFINITY; N];
    let mut finite = true;
    for (a, row) in grid.iter().enumerate() {
        let v = dot(row, q);
        if CHECK {
            // q is finite and ≥ 0, so a NaN or infinite entry makes v NaN or
            // ±∞; −∞ and non-positive entries show in the column minima.
            for (m, &x) in col_min.iter_mut().zip(row) {
                *m = if x < *m { x } else { *m };
            }
            finite &= v <= f64::MAX;
        }
        max_gq = if v > max_gq { v } else { max_gq };
        if v > floor && !in_active[a] {
            let pos = candidates
                .iter()
                .position(|&(w, _)| w < v)
                .unwrap_or(candidates.len());
            if candidates.len() == cap {
                candidates.pop();
            }
            candidates.insert(pos, (v, a));
            // Once full, only rows beating the weakest candidate can enter.
            if candidates.len() == cap {
                floor = candidates[cap - 1].0;
            }
        }
    }
    // None below: only (G q)_a overflowed, and the entries are fine.
    if CHECK
        && !(finite && col_min.iter().all(|&m| m > 0.0))
        && let Some(bad) = first_bad_entry(grid)
    {
        return Err(bad);
    }
    Ok(max_gq)
}
