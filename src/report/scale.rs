//! Scale (SPEC §1.8–1.9): how the exact referee, the learners' training
//! and decision costs and their exploitability grow with the swarm, one row
//! per swarm size. A section of the report whenever the results span three
//! or more sizes, one of them beyond the paper's (more than 5 jammers or
//! nodes); `scale.csv` holds every cell.
//!
//! A *variant* is a learner's report key plus the run's non-default grid
//! axes (`M2DQN-native (m2dqn.head=dense)`), so each learner configuration
//! of a scaling grid gets its own column.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;

use super::select::csv;
use super::select::is_default_axes;
use super::{algorithm_key, algorithm_label, is_reference_row, key_rank};
use crate::stats::{bootstrap_ci, mean, quantile};
use crate::store::{Results, RunRecord};

/// (M, N) of a scenario named `…MvN` (`3v3`, `line-10v6`).
pub fn size_of(scenario: &str) -> Option<(usize, usize)> {
    let tail = scenario.rsplit('-').next()?;
    let (m, n) = tail.split_once('v')?;
    Some((m.parse().ok()?, n.parse().ok()?))
}

/// The scenarios of the results in size order (M + N, then M), with their
/// sizes; scenarios without a size are left out.
pub fn sizes(results: &Results) -> Vec<(String, (usize, usize))> {
    let names: BTreeSet<&str> = results.runs.iter().map(|r| r.scenario.as_str()).collect();
    let mut v: Vec<(String, (usize, usize))> = names
        .into_iter()
        .filter_map(|s| size_of(s).map(|mn| (s.to_string(), mn)))
        .collect();
    v.sort_by_key(|(s, (m, n))| (m + n, *m, s.clone()));
    v
}

/// One scenario per symmetric size (M = N), ascending: the generated
/// `line-MvN` where there is one (a line through two layouts of one size,
/// the paper's 4v4 and line-4v4, would zigzag at that size).
pub fn symmetric_sizes(results: &Results) -> Vec<(String, usize)> {
    one_per_size(sizes(results))
}

/// [`symmetric_sizes`] of scenarios in size order.
pub fn one_per_size(sizes: Vec<(String, (usize, usize))>) -> Vec<(String, usize)> {
    let mut out: Vec<(String, usize)> = Vec::new();
    for (s, (m, n)) in sizes {
        if m != n {
            continue;
        }
        match out.last_mut() {
            Some(last) if last.1 == m => {
                if s.starts_with("line-") && !last.0.starts_with("line-") {
                    *last = (s, m);
                }
            }
            _ => out.push((s, m)),
        }
    }
    out
}

/// The exponent of a cost ∝ M^b over the symmetric sizes, from `value` of
/// each run `keep` selects (per size: its runs' values), with its 95 %
/// bootstrap interval ([`crate::stats::loglog_slope`]).
pub fn slope(
    results: &Results,
    keep: &dyn Fn(&RunRecord) -> bool,
    value: &dyn Fn(&RunRecord) -> Option<f64>,
    name: &str,
) -> Option<Slope> {
    let strata: Vec<(f64, Vec<f64>)> = symmetric_sizes(results)
        .into_iter()
        .map(|(s, m)| {
            let v: Vec<f64> = results
                .runs
                .iter()
                .filter(|r| r.scenario == s && keep(r))
                .filter_map(value)
                .filter(|v| *v > 0.0)
                .collect();
            (m as f64, v)
        })
        .filter(|(_, v)| !v.is_empty())
        .collect();
    let (b, ci) = crate::stats::loglog_slope(&strata, name)?;
    Some(Slope {
        slope: b,
        ci,
        sizes: strata.len(),
        runs: strata.iter().map(|(_, v)| v.len()).sum(),
        m_range: (
            strata.first().map_or(0.0, |s| s.0),
            strata.last().map_or(0.0, |s| s.0),
        ),
    })
}

/// A fitted log–log slope.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Slope {
    pub slope: f64,
    pub ci: Option<(f64, f64)>,
    pub sizes: usize,
    pub runs: usize,
    pub m_range: (f64, f64),
}

impl Slope {
    /// `2.31 [2.10, 2.52]`, or the slope alone without an interval.
    pub fn text(&self) -> String {
        match self.ci {
            Some((lo, hi)) => format!("{:.2} [{lo:.2}, {hi:.2}]", self.slope),
            None => format!("{:.2}", self.slope),
        }
    }
}

/// Whether the results are a scaling study (module doc).
pub fn applies(results: &Results) -> bool {
    let s = sizes(results);
    s.len() >= 3 && s.iter().any(|(_, (m, n))| *m > 5 || *n > 5)
}

/// The variant label of a run (module doc).
pub fn variant(r: &RunRecord) -> String {
    let key = algorithm_label(&algorithm_key(r));
    if is_default_axes(&r.axes) {
        return key;
    }
    let axes: BTreeMap<String, serde_json::Value> =
        serde_json::from_str(&r.axes).unwrap_or_default();
    let text: Vec<String> = axes
        .iter()
        .filter(|(k, _)| k.as_str() != "lp_form")
        .map(|(k, v)| format!("{k}={}", v.as_str().map_or(v.to_string(), str::to_string)))
        .collect();
    if text.is_empty() {
        key
    } else {
        format!("{key} ({})", text.join(", "))
    }
}

/// The learner variants (no reference rows), in
/// [`algorithm_keys`](super::algorithm_keys) order.
pub fn variants(results: &Results) -> Vec<String> {
    let rank = |r: &RunRecord| key_rank(&algorithm_key(r));
    let mut v: Vec<(usize, String)> = results
        .runs
        .iter()
        .filter(|r| !is_reference_row(r))
        .map(|r| (rank(r), variant(r)))
        .collect();
    v.sort();
    v.dedup();
    v.into_iter().map(|(_, s)| s).collect()
}

/// The runs of one variant at one scenario.
pub fn runs_of<'a>(
    results: &'a Results,
    scenario: &str,
    variant_label: &str,
) -> Vec<&'a RunRecord> {
    results
        .runs
        .iter()
        .filter(|r| r.scenario == scenario && variant(r) == variant_label)
        .collect()
}

/// Median exact-solve seconds of the runs judged in `form`.
pub fn exact_seconds(results: &Results, scenario: &str, form: &str) -> Option<f64> {
    let v: Vec<f64> = results
        .runs
        .iter()
        .filter(|r| r.scenario == scenario && r.lp_form == form)
        .filter_map(|r| r.exact_seconds)
        .collect();
    (!v.is_empty()).then(|| quantile(&v, 0.5))
}

/// Exploitability of each run, % of V*_0.
pub fn exploitability_pct(runs: &[&RunRecord]) -> Vec<f64> {
    runs.iter()
        .map(|r| 100.0 * r.exploitability / r.exact_value_s0.abs().max(f64::MIN_POSITIVE))
        .collect()
}

/// Training microseconds per environment step of each run.
pub fn us_per_step(runs: &[&RunRecord]) -> Vec<f64> {
    runs.iter()
        .filter(|r| r.env_steps > 0)
        .map(|r| 1e6 * r.train_seconds / r.env_steps as f64)
        .collect()
}

fn joint_actions(m: usize, n: usize) -> String {
    let digits = m as f64 * (n as f64).log10();
    if digits < 6.0 {
        format!("{}", (n as f64).powi(m as i32))
    } else {
        format!("10^{digits:.1}")
    }
}

fn seconds(s: Option<f64>) -> String {
    match s {
        Some(s) if s < 1e-3 => format!("{:.0} µs", s * 1e6),
        Some(s) if s < 1.0 => format!("{:.1} ms", s * 1e3),
        Some(s) => format!("{s:.2} s"),
        None => "—".into(),
    }
}

fn mean_ci(v: &[f64], digits: usize, name: &str) -> String {
    if v.is_empty() {
        return "—".into();
    }
    let mut s = format!("{:.digits$}", mean(v));
    if let Some((lo, hi)) = bootstrap_ci(&[v], name) {
        let _ = write!(s, " [{lo:.digits$}, {hi:.digits$}]");
    } else if v.len() == 1 {
        s.push_str(" (1 run)");
    }
    s
}

/// The scale section and `scale.csv`.
pub fn section(md: &mut String, csvs: &mut Vec<(String, String)>, results: &Results) {
    if !applies(results) {
        return;
    }
    let sizes = sizes(results);
    let variants = variants(results);
    let _ = writeln!(
        md,
        "## Scale: the exact referee and the learners by swarm size\n\n\
         Every run is judged exactly by the factored referee (SPEC §1.8) unless its `lp_form` \
         says `joint`. Exact solve: median wall seconds of the runs' referee solves \
         (`exact_seconds`) in each form (`—`: no run solved it in that form; the joint form \
         stops at 2^20 joint actions). Learners at the grid's fixed budgets; means over seeds \
         with the 95 % bootstrap interval in brackets. Timings are wall seconds on this machine \
         with the grid's runs in parallel.\n"
    );
    let _ = writeln!(
        md,
        "| size | joint Red actions N^M | V*_0 | exact solve, factored | exact solve, joint |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|");
    let mut rows = Vec::new();
    for (scenario, (m, n)) in &sizes {
        let v0 = results
            .runs
            .iter()
            .find(|r| &r.scenario == scenario)
            .map_or(f64::NAN, |r| r.exact_value_s0);
        let (f, j) = (
            exact_seconds(results, scenario, "factored"),
            exact_seconds(results, scenario, "joint"),
        );
        let _ = writeln!(
            md,
            "| {scenario} | {} | {v0:.4} | {} | {} |",
            joint_actions(*m, *n),
            seconds(f),
            seconds(j)
        );
        for label in &variants {
            let runs = runs_of(results, scenario, label);
            if runs.is_empty() {
                continue;
            }
            let train: Vec<f64> = runs.iter().map(|r| r.train_seconds).collect();
            let decision: Vec<f64> = runs.iter().map(|r| r.decision_latency_mean_us).collect();
            let expl = exploitability_pct(&runs);
            rows.push(vec![
                scenario.clone(),
                m.to_string(),
                n.to_string(),
                label.clone(),
                runs.len().to_string(),
                format!("{}", mean(&train)),
                format!("{}", mean(&us_per_step(&runs))),
                format!("{}", mean(&decision)),
                format!("{}", mean(&expl)),
                f.map_or(String::new(), |s| s.to_string()),
                j.map_or(String::new(), |s| s.to_string()),
            ]);
        }
    }
    md.push('\n');
    let cell_table = |md: &mut String, title: &str, f: &dyn Fn(&[&RunRecord], &str) -> String| {
        let _ = writeln!(md, "{title}\n");
        let _ = writeln!(md, "| size | {} |", variants.join(" | "));
        let _ = writeln!(md, "|---|{}", "---|".repeat(variants.len()));
        for (scenario, _) in &sizes {
            let cells: Vec<String> = variants
                .iter()
                .map(|label| {
                    let runs = runs_of(results, scenario, label);
                    if runs.is_empty() {
                        "—".into()
                    } else {
                        f(&runs, &format!("scale/{scenario}/{label}"))
                    }
                })
                .collect();
            if cells.iter().all(|c| c == "—") {
                continue;
            }
            let _ = writeln!(md, "| {scenario} | {} |", cells.join(" | "));
        }
        md.push('\n');
    };
    cell_table(
        md,
        "Training: wall seconds per run · µs per environment step (`—`: not run at that size, \
         or refused: the joint form does not fit)",
        &|runs, _| {
            let train: Vec<f64> = runs.iter().map(|r| r.train_seconds).collect();
            format!("{:.1} s · {:.0} µs", mean(&train), mean(&us_per_step(runs)))
        },
    );
    cell_table(md, "Decision time per call, mean µs", &|runs, name| {
        let v: Vec<f64> = runs.iter().map(|r| r.decision_latency_mean_us).collect();
        mean_ci(&v, 1, name)
    });
    cell_table(
        md,
        "Exploitability of the decision policy, % of V*_0",
        &|runs, name| mean_ci(&exploitability_pct(runs), 2, name),
    );
    cell_table(
        md,
        "Blue's exploitability, % of V*_0 (`n/a`: the learner has no Blue policy)",
        &|runs, name| {
            let v: Vec<f64> = runs
                .iter()
                .filter_map(|r| {
                    r.blue_exploitability
                        .map(|b| 100.0 * b / r.exact_value_s0.abs().max(f64::MIN_POSITIVE))
                })
                .collect();
            if v.is_empty() {
                "n/a".into()
            } else {
                mean_ci(&v, 2, &format!("{name}/blue"))
            }
        },
    );
    slopes_table(md, csvs, results, &variants);
    csvs.push((
        "scale.csv".into(),
        csv(
            &[
                "scenario",
                "jammers",
                "nodes",
                "variant",
                "runs",
                "train_seconds_mean",
                "train_us_per_step_mean",
                "decision_us_mean",
                "exploitability_pct_mean",
                "exact_seconds_factored",
                "exact_seconds_joint",
            ],
            &rows,
        ),
    ));
}

/// The log–log slopes of the section: the exact solve per form, and each
/// variant's training and decision time, in the text and `scale_slopes.csv`.
fn slopes_table(
    md: &mut String,
    csvs: &mut Vec<(String, String)>,
    results: &Results,
    variants: &[String],
) {
    let mut found: Vec<(String, String, Slope)> = Vec::new();
    for form in ["factored", "joint", "partition"] {
        let keep = |r: &RunRecord| r.lp_form == form;
        if let Some(s) = slope(results, &keep, &|r| r.exact_seconds, &format!("exact/{form}")) {
            found.push(("exact_solve_seconds".into(), format!("{form} form"), s));
        }
    }
    for label in variants {
        let keep = |r: &RunRecord| variant(r) == *label;
        let train = |r: &RunRecord| Some(r.train_seconds);
        let decide = |r: &RunRecord| Some(r.decision_latency_mean_us);
        if let Some(s) = slope(results, &keep, &train, &format!("train/{label}")) {
            found.push(("train_seconds".into(), label.clone(), s));
        }
        if let Some(s) = slope(results, &keep, &decide, &format!("decision/{label}")) {
            found.push(("decision_us".into(), label.clone(), s));
        }
    }
    if found.is_empty() {
        return;
    }
    let _ = writeln!(
        md,
        "Log–log slopes: b in cost ∝ M^b over the symmetric sizes M = N, least squares on \
         every run's ln cost against ln M, with the 95 % bootstrap interval (runs resampled \
         within each size; none where a size has fewer than three runs).\n\n\
         | cost | of | b [95 % interval] | sizes | M | runs |\n|---|---|---|---|---|---|"
    );
    let mut rows = Vec::new();
    for (quantity, of, s) in &found {
        let _ = writeln!(
            md,
            "| {quantity} | {of} | {} | {} | {}–{} | {} |",
            s.text(),
            s.sizes,
            s.m_range.0,
            s.m_range.1,
            s.runs
        );
        let (lo, hi) = s.ci.map_or((String::new(), String::new()), |(l, h)| (l.to_string(), h.to_string()));
        rows.push(vec![
            quantity.clone(),
            of.clone(),
            s.slope.to_string(),
            lo,
            hi,
            s.sizes.to_string(),
            s.m_range.0.to_string(),
            s.m_range.1.to_string(),
            s.runs.to_string(),
        ]);
    }
    md.push('\n');
    csvs.push((
        "scale_slopes.csv".into(),
        csv(
            &["cost", "of", "slope", "slope_lo", "slope_hi", "sizes", "m_min", "m_max", "runs"],
            &rows,
        ),
    ));
}

#[cfg(test)]
mod tests {
    use super::size_of;

    #[test]
    fn sizes_are_read_from_scenario_names() {
        assert_eq!(size_of("3v3"), Some((3, 3)));
        assert_eq!(size_of("line-10v6"), Some((10, 6)));
        assert_eq!(size_of("2v2-toy"), None);
        assert_eq!(size_of("my-game"), None);
    }
}
