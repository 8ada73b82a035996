//! Selecting what a figure shows: runs of a scenario and learner, the
//! representative run, per-thread bands, the decision-return series.

use std::collections::BTreeMap;

use plotters::prelude::*;

use crate::report::algorithm_key;
use crate::stats::{mean, std};
use crate::store::{Results, RunRecord, Series};

use super::draw::*;

/// Default-parameter runs (no sensitivity coordinates) of one scenario and
/// report key, sorted by seed.
pub(crate) fn runs_of<'a>(results: &'a Results, scenario: &str, key: &str) -> Vec<&'a RunRecord> {
    let mut v: Vec<&RunRecord> = results
        .runs
        .iter()
        .filter(|r| {
            r.scenario == scenario
                && algorithm_key(&r.algorithm, &r.lp_method, &r.lp_solver) == key
                && is_default_axes(&r.axes)
        })
        .collect();
    v.sort_by(|a, b| (a.seed, &a.run_id).cmp(&(b.seed, &b.run_id)));
    v
}

/// True for a run at the default game parameters (empty `axes` object).
pub fn is_default_axes(axes: &str) -> bool {
    let t: String = axes.chars().filter(|c| !c.is_whitespace()).collect();
    if t.is_empty() || t == "{}" {
        return true;
    }
    // A replicate changes only the run id: its runs are the default
    // setting's, repeated (the spread of their timings).
    serde_json::from_str::<serde_json::Map<String, serde_json::Value>>(&t)
        .is_ok_and(|m| m.keys().all(|k| k == "replicate"))
}

/// The run the single-run figures show: seed 1 if present, else the
/// lowest seed.
pub(crate) fn representative<'a>(runs: &[&'a RunRecord]) -> Option<&'a RunRecord> {
    runs.iter()
        .find(|r| r.seed == 1)
        .or_else(|| runs.first())
        .copied()
}

/// One band per M2AC thread of `metric_name`, coloured by position and
/// labelled `{prefix}B{n}`.
pub(crate) fn thread_bands(
    results: &Results,
    runs: &[&RunRecord],
    threads: &[i64],
    metric_name: &str,
    prefix: &str,
) -> Vec<Band> {
    threads
        .iter()
        .enumerate()
        .map(|(i, &t)| Band {
            label: format!("{prefix}B{t}"),
            color: color(i),
            points: curve_band(results, runs, metric_name, Some(t)),
            dashed: false,
        })
        .collect()
}

/// Mean and min–max over seeds of one curve (metric, thread) of `runs`.
pub(crate) fn curve_band(
    results: &Results,
    runs: &[&RunRecord],
    metric_name: &str,
    thread: Option<i64>,
) -> Vec<(f64, f64, f64, f64)> {
    let mut by_ep: BTreeMap<i64, Vec<f64>> = BTreeMap::new();
    for c in &results.curves {
        if c.metric == metric_name
            && c.thread == thread
            && c.value.is_finite()
            && runs.iter().any(|r| r.run_id == c.run_id)
        {
            by_ep.entry(c.episode).or_default().push(c.value);
        }
    }
    by_ep
        .into_iter()
        .map(|(ep, v)| {
            let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            (ep as f64, mean(&v), lo, hi)
        })
        .collect()
}

/// The M2AC threads present in a curve metric of `runs`, sorted.
pub(crate) fn threads_in(results: &Results, runs: &[&RunRecord], metric_name: &str) -> Vec<i64> {
    let mut t: Vec<i64> = results
        .curves
        .iter()
        .filter(|c| c.metric == metric_name && runs.iter().any(|r| r.run_id == c.run_id))
        .filter_map(|c| c.thread)
        .collect();
    t.sort_unstable();
    t.dedup();
    t
}

pub(crate) fn seeds_text(runs: &[&RunRecord]) -> String {
    match runs.len() {
        1 => format!("seed {}", runs[0].seed),
        n => format!("mean over {n} seeds, band min–max"),
    }
}

pub(crate) fn m2ac_or<'a>(m2ac: &[&'a RunRecord], other: &[&'a RunRecord]) -> Vec<&'a RunRecord> {
    if m2ac.is_empty() {
        other.to_vec()
    } else {
        m2ac.to_vec()
    }
}

/// Per-step return series of one decision figure panel.
pub(crate) fn decision_panel(results: &Results, scenario: &str) -> Option<LinePanel> {
    let m2ac = runs_of(results, scenario, "m2ac");
    let m2dqn = runs_of(results, scenario, "m2dqn-ds");
    let has = |r: &&RunRecord| {
        results
            .decision_rewards
            .iter()
            .any(|d| d.run_id == r.run_id)
    };
    let m2ac_run = representative(&m2ac.iter().copied().filter(has).collect::<Vec<_>>());
    let seed = m2ac_run.map(|r| r.seed);
    let m2dqn_with: Vec<&RunRecord> = m2dqn.iter().copied().filter(has).collect();
    let m2dqn_run = m2dqn_with
        .iter()
        .find(|r| Some(r.seed) == seed)
        .copied()
        .or_else(|| representative(&m2dqn_with));
    let series = |run: Option<&RunRecord>, wanted: Series| -> Vec<(f64, f64)> {
        let Some(run) = run else { return vec![] };
        let mut v: Vec<(f64, f64)> = results
            .decision_rewards
            .iter()
            .filter(|d| d.run_id == run.run_id && d.series.parse() == Ok(wanted))
            .map(|d| (d.step as f64, d.reward))
            .collect();
        v.sort_by(|a, b| a.0.total_cmp(&b.0));
        v
    };
    let line = |label: String, color: RGBColor, points: Vec<(f64, f64)>, dashed| Band {
        label,
        color,
        points: points.into_iter().map(|(x, y)| (x, y, y, y)).collect(),
        dashed,
    };
    let mut threads: Vec<i64> = results
        .decision_rewards
        .iter()
        .filter(|d| Some(d.run_id.as_str()) == m2ac_run.map(|r| r.run_id.as_str()))
        .filter_map(|d| match d.series.parse() {
            Ok(Series::Thread(n)) => Some(n as i64),
            _ => None,
        })
        .collect();
    threads.sort_unstable();
    threads.dedup();
    let mut bands = Vec::new();
    let mut per_step_min: BTreeMap<i64, f64> = BTreeMap::new();
    for (i, t) in threads.iter().enumerate() {
        let pts = series(m2ac_run, Series::Thread(*t as usize));
        for &(x, y) in &pts {
            let e = per_step_min.entry(x as i64).or_insert(f64::INFINITY);
            *e = e.min(y);
        }
        bands.push(line(format!("M2AC-B{t}"), color(i), pts, false));
    }
    if !per_step_min.is_empty() {
        bands.push(line(
            "M2AC decision (per-step min over threads)".into(),
            BLACK,
            per_step_min
                .into_iter()
                .map(|(x, y)| (x as f64, y))
                .collect(),
            false,
        ));
    }
    let lp = series(m2dqn_run, Series::LpPolicy);
    if !lp.is_empty() {
        bands.push(line(
            "M2DQN-ds MPE policy".into(),
            RGBColor(227, 119, 194),
            lp,
            true,
        ));
    }
    let mpe = series(m2ac_run.or(m2dqn_run), Series::Mpe);
    if !mpe.is_empty() {
        bands.push(line(
            "exact equilibrium (MPE)".into(),
            RGBColor(23, 190, 207),
            mpe,
            true,
        ));
    }
    let dvm = series(m2ac_run, Series::DecisionVsMpe);
    if !dvm.is_empty() {
        bands.push(line(
            "M2AC decision vs equilibrium Blue".into(),
            RGBColor(127, 127, 127),
            dvm,
            true,
        ));
    }
    bands.retain(|b| !b.points.is_empty());
    if bands.is_empty() {
        return None;
    }
    let seeds = match (m2ac_run, m2dqn_run) {
        (Some(a), Some(b)) if a.seed == b.seed => format!("seed {}", a.seed),
        (Some(a), Some(b)) => format!("M2AC seed {}, M2DQN seed {}", a.seed, b.seed),
        (Some(a), None) | (None, Some(a)) => format!("seed {}", a.seed),
        (None, None) => String::new(),
    };
    Some(LinePanel {
        title: format!("{scenario} ({seeds})"),
        x_desc: "decision step t".into(),
        y_desc: "expected reward at step t (weighted JSR)".into(),
        bands,
        hlines: vec![],
        legend_room: 0.75,
        log_x: false,
    })
}

/// Every stored decision-latency sample of `runs`, in seconds.
pub fn decision_samples_s(results: &Results, runs: &[&RunRecord]) -> Vec<f64> {
    results
        .decisions
        .iter()
        .filter(|d| runs.iter().any(|r| r.run_id == d.run_id))
        .map(|d| d.latency_us * 1e-6)
        .collect()
}

/// Decision time (mean, std) in seconds of the default runs of one scenario
/// and key: pooled over every stored sample, or from the runs table's
/// per-run moments when no samples were stored.
pub fn decision_time_s(results: &Results, runs: &[&RunRecord]) -> Option<(f64, f64)> {
    let samples = decision_samples_s(results, runs);
    if !samples.is_empty() {
        return Some((mean(&samples), std(&samples)));
    }
    if runs.is_empty() {
        return None;
    }
    let m: Vec<f64> = runs
        .iter()
        .map(|r| r.decision_latency_mean_us * 1e-6)
        .collect();
    // Pooled std of equal-size groups: within-run variance plus the spread of the run means.
    let within = mean(
        &runs
            .iter()
            .map(|r| (r.decision_latency_std_us * 1e-6).powi(2))
            .collect::<Vec<_>>(),
    );
    let between = if m.len() > 1 {
        std(&m).powi(2) * (m.len() - 1) as f64 / m.len() as f64
    } else {
        0.0
    };
    Some((mean(&m), (within + between).sqrt()))
}

/// The exploitability-vs-training-time panel of one size: per learner (the
/// report's keys, reference rows aside) the IQM over seeds at each
/// checkpoint of exploitability in % of V*_0 against the IQM of training
/// wall seconds, with the bootstrap interval of the IQM as a band (min–max
/// below three seeds); the uniform-random Red as a horizontal line. None
/// when no run of the size has training-time checkpoints.
pub(crate) fn quality_time_panel(results: &Results, scenario: &str) -> Option<LinePanel> {
    use crate::report::ALGORITHM_KEYS;
    use crate::report::quality::checkpoints;
    use crate::stats::{bootstrap_ci_of, iqm};
    let mut bands = Vec::new();
    let learners = ALGORITHM_KEYS
        .iter()
        .filter(|k| !matches!(**k, "uniform" | "mpe"));
    for (i, key) in learners.enumerate() {
        let runs = runs_of(results, scenario, key);
        let curves: Vec<Vec<crate::report::quality::Checkpoint>> = runs
            .iter()
            .map(|r| checkpoints(results, r))
            .filter(|c| !c.is_empty() && c.iter().all(|p| p.train_seconds.is_finite()))
            .collect();
        let Some(len) = curves.iter().map(Vec::len).min() else {
            continue;
        };
        let mut points = Vec::new();
        for k in 0..len {
            let x: Vec<f64> = curves.iter().map(|c| c[k].train_seconds).collect();
            let y: Vec<f64> = curves.iter().map(|c| 100.0 * c[k].exploitability).collect();
            let xm = iqm(&x);
            if xm <= 0.0 {
                continue;
            }
            let name = format!("fig-quality/{scenario}/{key}/{k}");
            let (lo, hi) = bootstrap_ci_of(&[&y], &name, iqm).unwrap_or_else(|| {
                let lo = y.iter().copied().fold(f64::INFINITY, f64::min);
                let hi = y.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                (lo, hi)
            });
            points.push((xm, iqm(&y), lo, hi));
        }
        if points.is_empty() {
            continue;
        }
        points.sort_by(|a, b| a.0.total_cmp(&b.0));
        bands.push(Band {
            label: format!(
                "{} ({} seed{})",
                crate::report::algorithm_label(key),
                curves.len(),
                if curves.len() == 1 { "" } else { "s" }
            ),
            color: color(i),
            points,
            dashed: false,
        });
    }
    if bands.is_empty() {
        return None;
    }
    let hlines = runs_of(results, scenario, "uniform")
        .first()
        .map(|u| HLine {
            label: "uniform-random Red".into(),
            color: BLACK,
            y: 100.0 * u.exploitability / u.exact_value_s0.abs().max(f64::MIN_POSITIVE),
        })
        .into_iter()
        .collect();
    Some(LinePanel {
        title: scenario.to_string(),
        x_desc: "training wall seconds (log scale)".into(),
        y_desc: "exploitability, % of V*₀".into(),
        bands,
        hlines,
        legend_room: 0.35,
        log_x: true,
    })
}

#[cfg(test)]
mod default_axes_tests {
    use super::is_default_axes;

    #[test]
    fn a_replicate_is_the_default_setting_repeated() {
        assert!(is_default_axes(""));
        assert!(is_default_axes("{}"));
        assert!(is_default_axes(r#"{"replicate":2}"#));
        assert!(!is_default_axes(r#"{"w_member":0.1}"#));
        assert!(!is_default_axes(r#"{"replicate":1,"w_member":0.1}"#));
    }
}
