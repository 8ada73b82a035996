//! Summary statistics, one convention everywhere: mean, sample standard
//! deviation (n − 1), quantiles by linear interpolation between order
//! statistics, and a seeded stratified-bootstrap confidence interval
//! (rliable, Agarwal et al. 2021: resample runs with replacement within each
//! stratum, recompute the statistic, take the 2.5/97.5 % percentiles).

use crate::rng::{Rng64, rng_stream};
use rand::Rng;

/// Bootstrap resamples per interval: enough for stable 2.5/97.5 %
/// percentiles (rliable uses 2000 for its per-task intervals).
pub const BOOTSTRAP_REPS: usize = 2000;

/// The least number of runs for which a bootstrap interval is printed; with
/// fewer, resampling says nothing beyond min and max.
pub const BOOTSTRAP_MIN_RUNS: usize = 3;

/// Arithmetic mean; NaN for no values.
pub fn mean(v: &[f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.iter().sum::<f64>() / v.len() as f64
}

/// Sample standard deviation (n − 1); 0 for a single value, NaN for none.
pub fn std(v: &[f64]) -> f64 {
    match v.len() {
        0 => f64::NAN,
        1 => 0.0,
        n => {
            let m = mean(v);
            (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
        }
    }
}

/// The q-quantile (0 ≤ q ≤ 1) of `v` by linear interpolation between order
/// statistics; NaN for no values.
pub fn quantile(v: &[f64], q: f64) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    quantile_sorted(&s, q)
}

/// [`quantile`] of values already sorted ascending.
pub fn quantile_sorted(s: &[f64], q: f64) -> f64 {
    if s.is_empty() {
        return f64::NAN;
    }
    let pos = q.clamp(0.0, 1.0) * (s.len() - 1) as f64;
    let (lo, hi) = (pos.floor() as usize, pos.ceil() as usize);
    s[lo] + (s[hi] - s[lo]) * (pos - lo as f64)
}

/// Mean, standard deviation, median and 99th percentile of a sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Summary {
    pub mean: f64,
    pub std: f64,
    pub p50: f64,
    pub p99: f64,
}

impl Summary {
    /// The summary of `sorted` (ascending); NaN fields for no values.
    pub fn of_sorted(sorted: &[f64]) -> Summary {
        Summary {
            mean: mean(sorted),
            std: std(sorted),
            p50: quantile_sorted(sorted, 0.5),
            p99: quantile_sorted(sorted, 0.99),
        }
    }
}

/// Interquartile mean (rliable's IQM): the mean of the middle half, after
/// dropping ⌊n/4⌋ values at each end (scipy's `trim_mean(v, 0.25)`); NaN
/// for no values.
pub fn iqm(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let cut = s.len() / 4;
    mean(&s[cut..s.len() - cut])
}

/// 95 % stratified-bootstrap interval of the mean over all values: each
/// stratum (a task, e.g. one scenario) is resampled with replacement on its
/// own. `name` seeds the stream, so the same data and name give the same
/// interval. None when any stratum has fewer than [`BOOTSTRAP_MIN_RUNS`].
pub fn bootstrap_ci(strata: &[&[f64]], name: &str) -> Option<(f64, f64)> {
    bootstrap_ci_of(strata, name, mean)
}

/// [`bootstrap_ci`] of any statistic of the pooled resample (e.g. [`iqm`]).
pub fn bootstrap_ci_of(
    strata: &[&[f64]],
    name: &str,
    statistic: fn(&[f64]) -> f64,
) -> Option<(f64, f64)> {
    if strata.is_empty() || strata.iter().any(|s| s.len() < BOOTSTRAP_MIN_RUNS) {
        return None;
    }
    let mut rng: Rng64 = rng_stream(0, &format!("bootstrap/{name}"));
    let total: usize = strata.iter().map(|s| s.len()).sum();
    let mut sample = Vec::with_capacity(total);
    let stats: Vec<f64> = (0..BOOTSTRAP_REPS)
        .map(|_| {
            sample.clear();
            for s in strata {
                for _ in 0..s.len() {
                    sample.push(s[rng.random_range(0..s.len())]);
                }
            }
            statistic(&sample)
        })
        .collect();
    Some((quantile(&stats, 0.025), quantile(&stats, 0.975)))
}

/// P(X < Y) for independent draws of X from `x` and Y from `y`, ties
/// counting one half (rliable's probability of improvement, for "lower is
/// better" quantities such as time to quality); NaN if either is empty.
pub fn probability_less(x: &[f64], y: &[f64]) -> f64 {
    if x.is_empty() || y.is_empty() {
        return f64::NAN;
    }
    let mut wins = 0.0;
    for a in x {
        for b in y {
            wins += if a < b {
                1.0
            } else if a == b {
                0.5
            } else {
                0.0
            };
        }
    }
    wins / (x.len() * y.len()) as f64
}

/// Least-squares slope of y on x; None without two distinct x.
pub fn ols_slope(points: &[(f64, f64)]) -> Option<f64> {
    let n = points.len() as f64;
    let mx = points.iter().map(|p| p.0).sum::<f64>() / n;
    let my = points.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = points.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = points.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    (points.len() >= 2 && sxx > 1e-12).then(|| sxy / sxx)
}

/// The exponent b of y ∝ x^b: the least-squares slope of ln y on ln x over
/// every value of every stratum (`(x, values at x)`, e.g. a swarm size and
/// its runs' seconds), with a 95 % stratified-bootstrap interval (values
/// resampled within each stratum; `name` seeds it). None without two
/// positive x; no interval when a stratum has fewer than
/// [`BOOTSTRAP_MIN_RUNS`] values.
pub fn loglog_slope(strata: &[(f64, Vec<f64>)], name: &str) -> Option<(f64, Option<(f64, f64)>)> {
    let strata: Vec<(f64, Vec<f64>)> = strata
        .iter()
        .filter(|(x, _)| *x > 0.0)
        .map(|(x, v)| (x.ln(), v.iter().filter(|y| **y > 0.0).map(|y| y.ln()).collect()))
        .filter(|(_, v): &(f64, Vec<f64>)| !v.is_empty())
        .collect();
    let points = |s: &[(f64, Vec<f64>)]| -> Vec<(f64, f64)> {
        s.iter().flat_map(|(x, v)| v.iter().map(move |y| (*x, *y))).collect()
    };
    let slope = ols_slope(&points(&strata))?;
    if strata.iter().any(|(_, v)| v.len() < BOOTSTRAP_MIN_RUNS) {
        return Some((slope, None));
    }
    let mut rng: Rng64 = rng_stream(0, &format!("bootstrap/slope/{name}"));
    let mut sample: Vec<(f64, f64)> = Vec::new();
    let slopes: Vec<f64> = (0..BOOTSTRAP_REPS)
        .filter_map(|_| {
            sample.clear();
            for (x, v) in &strata {
                for _ in 0..v.len() {
                    sample.push((*x, v[rng.random_range(0..v.len())]));
                }
            }
            ols_slope(&sample)
        })
        .collect();
    Some((slope, Some((quantile(&slopes, 0.025), quantile(&slopes, 0.975)))))
}

#[cfg(test)]
mod tests {
    /// y = 3 x² exactly: slope 2, and every resample gives 2.
    #[test]
    fn a_power_law_has_its_exponent_as_log_log_slope() {
        let strata: Vec<(f64, Vec<f64>)> =
            [2.0, 4.0, 8.0].iter().map(|&x| (x, vec![3.0 * x * x; 3])).collect();
        let (b, ci) = loglog_slope(&strata, "t").expect("slope");
        assert!((b - 2.0).abs() < 1e-12, "{b}");
        let (lo, hi) = ci.expect("interval");
        assert!((lo - 2.0).abs() < 1e-9 && (hi - 2.0).abs() < 1e-9);
        // Spread within sizes widens the interval around the fitted slope.
        let noisy: Vec<(f64, Vec<f64>)> = [2.0, 4.0, 8.0]
            .iter()
            .map(|&x| (x, vec![2.0 * x, 3.0 * x, 4.5 * x]))
            .collect();
        let (b, ci) = loglog_slope(&noisy, "t").expect("slope");
        let (lo, hi) = ci.expect("interval");
        assert!((b - 1.0).abs() < 1e-12 && lo < b && b < hi, "{b} [{lo}, {hi}]");
        // One size is no slope; one value per size no interval.
        assert!(loglog_slope(&strata[..1], "t").is_none());
        let single: Vec<(f64, Vec<f64>)> = strata.iter().map(|(x, v)| (*x, v[..1].to_vec())).collect();
        assert!(loglog_slope(&single, "t").expect("slope").1.is_none());
    }
    use super::*;

    #[test]
    fn moments_and_quantiles_by_hand() {
        let v = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(mean(&v), 2.5);
        assert!((std(&v) - (5.0f64 / 3.0).sqrt()).abs() < 1e-12);
        assert_eq!(quantile(&v, 0.5), 2.5);
        assert_eq!(quantile(&v, 1.0), 4.0);
    }

    #[test]
    fn iqm_and_probability_by_hand() {
        // n = 8: drop two at each end, mean of 3, 4, 5, 6.
        assert_eq!(iqm(&[8.0, 1.0, 7.0, 2.0, 6.0, 3.0, 5.0, 4.0]), 4.5);
        // n = 5: drop one at each end.
        assert_eq!(iqm(&[100.0, 1.0, 2.0, 3.0, -50.0]), 2.0);
        assert_eq!(iqm(&[3.0]), 3.0);
        assert_eq!(
            probability_less(&[1.0, 2.0], &[2.0, 3.0]),
            (1.0 + 1.0 + 0.5 + 1.0) / 4.0
        );
        // The bootstrap interval of the IQM brackets it, inside the data.
        let v = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0];
        let (lo, hi) = bootstrap_ci_of(&[&v], "iqm", iqm).unwrap();
        assert!(
            1.0 <= lo && lo <= iqm(&v) && iqm(&v) <= hi && hi <= 8.0,
            "{lo} {hi}"
        );
        assert_eq!(bootstrap_ci_of(&[&v], "iqm", iqm), Some((lo, hi)));
    }

    #[test]
    fn bootstrap_is_deterministic_and_inside_the_range() {
        let v = [1.0, 5.0, 2.0, 8.0, 3.0];
        let a = bootstrap_ci(&[&v], "x").expect("enough runs");
        assert_eq!(Some(a), bootstrap_ci(&[&v], "x"));
        assert!(
            a.0 >= 1.0 && a.1 <= 8.0 && a.0 < mean(&v) && mean(&v) < a.1,
            "{a:?}"
        );
        assert_eq!(bootstrap_ci(&[&v[..2]], "x"), None);
        // A constant stratum adds no width.
        let c = [4.0; 5];
        assert_eq!(bootstrap_ci(&[&c], "c"), Some((4.0, 4.0)));
    }
}
