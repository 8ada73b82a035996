//! Selecting what a figure shows: runs of a scenario and learner, the
//! representative run, per-thread bands, the decision-return series, the
//! sizes and learner variants of the scale figures.

use std::collections::BTreeMap;

use crate::report::select::is_default_axes;
use crate::report::{algorithm_key, algorithm_keys, algorithm_label, scale};
use crate::stats::mean;
use crate::store::{Results, RunRecord, Series};

use super::draw::*;
use super::palette;

/// Default-parameter runs (no sensitivity coordinates) of one scenario and
/// report key, sorted by seed.
pub(crate) fn runs_of<'a>(results: &'a Results, scenario: &str, key: &str) -> Vec<&'a RunRecord> {
    let mut v: Vec<&RunRecord> = results
        .runs
        .iter()
        .filter(|r| {
            r.scenario == scenario
                && algorithm_key(r) == key
                && is_default_axes(&r.axes)
        })
        .collect();
    v.sort_by(|a, b| (a.seed, &a.run_id).cmp(&(b.seed, &b.run_id)));
    v
}

/// The run the single-run figures show: seed 1 if present, else the
/// lowest seed.
pub(crate) fn representative<'a>(runs: &[&'a RunRecord]) -> Option<&'a RunRecord> {
    runs.iter()
        .find(|r| r.seed == 1)
        .or_else(|| runs.first())
        .copied()
}

/// One series per M2AC thread of `metric_name`, in the thread's palette
/// style, labelled `M2AC-B{n}`, mean over seeds with a min–max band.
pub(crate) fn thread_bands(
    results: &Results,
    runs: &[&RunRecord],
    threads: &[i64],
    metric_name: &str,
) -> Vec<Line> {
    threads
        .iter()
        .map(|&t| {
            Line::band(
                format!("M2AC-B{t}"),
                palette::thread(t),
                curve_band(results, runs, metric_name, Some(t)),
            )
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

/// The two panels of a decision figure for one size: the per-step return
/// of each series (one seed), and the values at s₀ the argument needs
/// (mean over the seeds, whisker min–max): V*_0, M2AC's own estimate
/// min_n V_n(s₀), and its decision against the equilibrium Blue and
/// against a best-responding Blue (V*_0 minus its exploitability). The
/// per-step return against a best-responding Blue is not stored
/// (`decision_rewards` holds thread-n, lp-policy, decision-vs-mpe and mpe
/// only), so that one is a value at s₀.
pub(crate) fn decision_panels(results: &Results, scenario: &str) -> Option<(LinePanel, DotPanel)> {
    let m2ac = runs_of(results, scenario, "m2ac");
    let m2dqn = runs_of(results, scenario, "m2dqn-ds");
    let (m2ac_run, m2dqn_run) = decision_runs(results, &m2ac, &m2dqn);
    let panel = step_panel(results, scenario, m2ac_run, m2dqn_run)?;
    Some((panel, values_panel(results, scenario, &m2ac, &m2dqn)))
}

/// The M2AC and M2DQN-ds runs whose per-step returns a decision figure
/// shows: M2AC's representative run with stored decision rewards, and
/// M2DQN's of the same seed (else its representative).
fn decision_runs<'a>(
    results: &Results,
    m2ac: &[&'a RunRecord],
    m2dqn: &[&'a RunRecord],
) -> (Option<&'a RunRecord>, Option<&'a RunRecord>) {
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
    (m2ac_run, m2dqn_run)
}

/// M2AC's decision against the equilibrium Blue: M2AC's colour, dashed,
/// with squares.
fn vs_mpe_style() -> palette::Style {
    palette::learner("m2ac")
        .dashed(palette::Dash::Dashed)
        .marked(palette::Marker::Square)
}

/// The per-step return panel (one seed): the equilibrium, each M2AC
/// thread, their per-step minimum (M2AC's decision), M2DQN's MPE policy
/// and M2AC's decision against the equilibrium Blue. None without any.
fn step_panel(
    results: &Results,
    scenario: &str,
    m2ac_run: Option<&RunRecord>,
    m2dqn_run: Option<&RunRecord>,
) -> Option<LinePanel> {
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
    let m2ac_style = palette::learner("m2ac");
    let mut lines = Vec::new();
    // The equilibrium first: a wide grey band the curves that meet it lie on.
    let mpe = series(m2ac_run.or(m2dqn_run), Series::Mpe);
    lines.push(Line::plain("exact equilibrium (MPE)", palette::mpe(), mpe));
    let mut per_step_min: BTreeMap<i64, f64> = BTreeMap::new();
    for t in &threads {
        let pts = series(m2ac_run, Series::Thread(*t as usize));
        for &(x, y) in &pts {
            let e = per_step_min.entry(x as i64).or_insert(f64::INFINITY);
            *e = e.min(y);
        }
        lines.push(Line::plain(format!("M2AC-B{t}"), palette::thread(*t), pts));
    }
    let min: Vec<(f64, f64)> = per_step_min
        .into_iter()
        .map(|(x, y)| (x as f64, y))
        .collect();
    lines.push(Line::plain(
        "M2AC decision (per-step min over threads)",
        m2ac_style,
        min,
    ));
    let lp = series(m2dqn_run, Series::LpPolicy);
    lines.push(Line::plain(
        "M2DQN-ds MPE policy",
        palette::learner("m2dqn-ds"),
        lp,
    ));
    let dvm = series(m2ac_run, Series::DecisionVsMpe);
    lines.push(Line::plain(
        "M2AC decision vs equilibrium Blue",
        vs_mpe_style(),
        dvm,
    ));
    lines.retain(|b| !b.points.is_empty());
    if lines.is_empty() {
        return None;
    }
    let seeds = match (m2ac_run, m2dqn_run) {
        (Some(a), Some(b)) if a.seed == b.seed => format!("seed {}", a.seed),
        (Some(a), Some(b)) => format!("M2AC seed {}, M2DQN seed {}", a.seed, b.seed),
        (Some(a), None) | (None, Some(a)) => format!("seed {}", a.seed),
        (None, None) => String::new(),
    };
    let mut panel = LinePanel::new(
        format!("{scenario}: reward at each step ({seeds})"),
        Axis::new("decision step t", Unit::Integer),
        Axis::new("expected reward at step t (weighted JSR)", Unit::Plain),
    );
    panel.series = lines;
    Some(panel)
}

/// The values at s₀ over every seed (mean, whisker min–max): V*_0, M2AC's
/// estimate, its decision against the equilibrium and a best-responding
/// Blue, M2DQN-ds's and the uniform Red's against a best-responding Blue.
fn values_panel(
    results: &Results,
    scenario: &str,
    m2ac: &[&RunRecord],
    m2dqn: &[&RunRecord],
) -> DotPanel {
    let (m2ac_style, vs_mpe_style) = (palette::learner("m2ac"), vs_mpe_style());
    let row = |label: &str, style: palette::Style, v: Vec<f64>| {
        (!v.is_empty()).then(|| DotRow {
            label: label.to_string(),
            style,
            mean: crate::stats::mean(&v),
            lo: v.iter().copied().fold(f64::INFINITY, f64::min),
            hi: v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        })
    };
    let br = |runs: &[&RunRecord]| -> Vec<f64> {
        runs.iter()
            .map(|r| r.exact_value_s0 - r.exploitability)
            .collect()
    };
    let all: Vec<&RunRecord> = m2ac.iter().chain(m2dqn).copied().collect();
    let uniform = runs_of(results, scenario, "uniform");
    let rows: Vec<DotRow> = [
        row(
            "V*₀, the exact value",
            palette::vstar().marked(palette::Marker::Diamond),
            all.iter().map(|r| r.exact_value_s0).collect(),
        ),
        row(
            "M2AC estimate minₙ Vₙ(s₀)",
            m2ac_style.marked(palette::Marker::Plus),
            m2ac.iter().map(|r| r.value_estimate_s0).collect(),
        ),
        row(
            "M2AC decision vs equilibrium Blue",
            vs_mpe_style,
            m2ac.iter().map(|r| r.j_vs_mpe_blue).collect(),
        ),
        row(
            "M2AC decision vs best-responding Blue",
            m2ac_style,
            br(m2ac),
        ),
        row(
            "M2DQN-ds vs best-responding Blue",
            palette::learner("m2dqn-ds"),
            br(m2dqn),
        ),
        row(
            "uniform Red vs best-responding Blue",
            palette::uniform().marked(palette::Marker::Circle),
            br(&uniform),
        ),
    ]
    .into_iter()
    .flatten()
    .collect();
    DotPanel {
        title: {
            let mut seeds: Vec<i64> = all.iter().map(|r| r.seed).collect();
            seeds.sort_unstable();
            seeds.dedup();
            match seeds.as_slice() {
                [one] => format!("{scenario}: value at s₀ (seed {one})"),
                s => format!(
                    "{scenario}: value at s₀ (mean over {} seeds, whisker min–max)",
                    s.len()
                ),
            }
        },
        x: Axis::new("return from s₀", Unit::Plain),
        rows,
    }
}

/// The exploitability-vs-training-time panel of one size, with the
/// clock of the report's tables: per learner (reference rows aside) the IQM
/// over seeds at each checkpoint of exploitability in % of V*_0, banded by
/// its 95 % bootstrap interval, against the mean training CPU seconds (wall
/// seconds where a run has no CPU clock), its seed counts in `seeds`; a
/// diamond on the 1 % line where every seed reached 1 %
/// for good, at the IQM of their CPU seconds (the time-to-quality table's
/// cell); the uniform-random Red and the 1 % level as lines. None when no
/// run of the size has training-time checkpoints.
pub(crate) fn quality_time_panel(
    results: &Results,
    scenario: &str,
    seeds: &mut Vec<usize>,
) -> Option<LinePanel> {
    use crate::report::quality::{Cell, Checkpoint, cell, checkpoints};
    use crate::stats::iqm;
    let learners: Vec<&str> = crate::report::algorithm_keys()
        .iter()
        .copied()
        .filter(|k| !crate::report::is_reference_key(k))
        .collect();
    let curves_of = |key: &str| -> Vec<Vec<Checkpoint>> {
        runs_of(results, scenario, key)
            .iter()
            .map(|r| checkpoints(results, r))
            .filter(|c| !c.is_empty() && c.iter().all(|p| p.train_seconds.is_finite()))
            .collect()
    };
    let cpu = learners
        .iter()
        .flat_map(|k| curves_of(k))
        .flatten()
        .all(|c| c.train_cpu_seconds.is_finite());
    let clock = |c: &Checkpoint| {
        if cpu {
            c.train_cpu_seconds
        } else {
            c.train_seconds
        }
    };
    let mut panel = LinePanel::new(
        scenario.to_string(),
        Axis::log(
            if cpu {
                "training CPU seconds (log scale)"
            } else {
                "training wall seconds (log scale)"
            },
            Unit::Seconds,
        ),
        Axis::log(
            "exploitability, % of V*₀ (log scale)",
            Unit::Percent,
        )
        .with_floor(super::FLOOR_PCT),
    );
    let mut counts = Vec::new();
    for key in learners {
        let curves = curves_of(key);
        let Some(len) = curves.iter().map(Vec::len).min() else {
            continue;
        };
        let style = palette::learner(key);
        let mut points = Vec::new();
        for k in 0..len {
            let x: Vec<f64> = curves.iter().map(|c| clock(&c[k])).collect();
            let y: Vec<f64> = curves.iter().map(|c| 100.0 * c[k].exploitability).collect();
            let xm = mean(&x);
            if xm > 0.0 {
                let (m, lo, hi) = iqm_band(&y, &format!("{scenario}/{key}/{k}"));
                points.push((xm, m, lo, hi));
            }
        }
        if points.is_empty() {
            continue;
        }
        points.sort_by(|a, b| a.0.total_cmp(&b.0));
        counts.push(curves.len());
        let mut s = Line::band(crate::report::algorithm_label(key), style, points);
        s.mark_last = true;
        // M2AC's end point is the number the text quotes.
        if key == "m2ac" {
            s.label_last = Some(Unit::Percent);
        }
        panel.series.push(s);
        let runs = runs_of(results, scenario, key);
        if let Cell::Reached(cps) = cell(results, &runs, 0.01) {
            let t: Vec<f64> = cps.iter().map(clock).collect();
            if t.iter().all(|v| v.is_finite() && *v > 0.0) {
                panel.dots.push(Dot {
                    label: format!(
                        "1 % for good, every seed (IQM {} s)",
                        if cpu { "CPU" } else { "wall" }
                    ),
                    style: style
                        .dashed(palette::Dash::Solid)
                        .marked(palette::Marker::Diamond),
                    at: (iqm(&t), 1.0),
                });
            }
        }
    }
    if panel.series.is_empty() {
        return None;
    }
    panel.title = scenario.to_string();
    *seeds = counts;
    if let Some(u) = runs_of(results, scenario, "uniform").first() {
        panel.hlines.push(HLine {
            label: "uniform-random Red".into(),
            style: palette::uniform(),
            y: 100.0 * u.exploitability / u.exact_value_s0.abs().max(f64::MIN_POSITIVE),
        });
    }
    panel.hlines.push(HLine {
        label: "1 % of V*₀".into(),
        style: palette::bound(),
        y: 1.0,
    });
    Some(panel)
}

/// For results that compare physics (fig14 has them all): the physics the
/// paper's figures draw, the runs without grid axes, named in their titles.
pub(crate) fn scope(results: &Results) -> String {
    if !crate::report::physics::applies(results) {
        return String::new();
    }
    results
        .runs
        .iter()
        .find(|r| is_default_axes(&r.axes))
        .map_or(String::new(), |r| {
            let alpha = if r.alpha == 2.0 {
                String::new()
            } else {
                format!(", α = {}", r.alpha)
            };
            format!(" — {}{alpha} runs only", r.physics)
        })
}

/// The panels of a scale figure: one per physics where the results hold
/// several (titled by it), else one; `panel` draws one from its physics.
pub(crate) fn per_physics(results: &Results, panel: &dyn Fn(Option<&str>) -> Vec<Panel>) -> Vec<Panel> {
    let physics = physics_in(results);
    if physics.len() < 2 {
        return panel(None);
    }
    physics.iter().flat_map(|p| panel(Some(p))).collect()
}

/// A panel title under a physics: "outage: training".
pub(crate) fn under(physics: Option<&str>, title: &str) -> String {
    match physics {
        Some(p) => format!("{p}: {title}"),
        None => title.to_string(),
    }
}

/// Median, p5, p99 and mean decision seconds of `runs`: from every stored
/// sample, else from the runs' own p50 / p99 / mean (no p5: the whisker
/// starts at the median).
pub(crate) fn decision_stat(results: &Results, runs: &[&RunRecord]) -> Option<BarStat> {
    use crate::stats::quantile;
    let samples = crate::report::select::decision_samples_s(results, runs);
    if !samples.is_empty() {
        return Some(BarStat {
            p5: quantile(&samples, 0.05),
            median: quantile(&samples, 0.5),
            p99: quantile(&samples, 0.99),
            mean: mean(&samples),
        });
    }
    if runs.is_empty() {
        return None;
    }
    let of =
        |f: &dyn Fn(&RunRecord) -> f64| mean(&runs.iter().map(|r| f(r) * 1e-6).collect::<Vec<_>>());
    let median = of(&|r| r.decision_latency_p50_us);
    Some(BarStat {
        p5: median,
        median,
        p99: of(&|r| r.decision_latency_p99_us),
        mean: of(&|r| r.decision_latency_mean_us),
    })
}

#[cfg(test)]
mod default_axes_tests {
    use crate::report::select::is_default_axes;

    #[test]
    fn a_replicate_is_the_default_setting_repeated() {
        assert!(is_default_axes(""));
        assert!(is_default_axes("{}"));
        assert!(is_default_axes(r#"{"replicate":2}"#));
        assert!(!is_default_axes(r#"{"w_member":0.1}"#));
        assert!(!is_default_axes(r#"{"replicate":1,"w_member":0.1}"#));
    }
}

/// The symmetric sizes (M = N) of a scaling study, ascending, one
/// scenario each.
pub(crate) fn symmetric_sizes(results: &Results) -> Vec<(String, usize)> {
    scale::symmetric_sizes(results)
}

/// The style of a scale variant label (`M2DQN-native`, `M2DQN-native
/// (m2dqn.head=dense)`): its learner's, dotted when it has grid axes.
pub(crate) fn variant_style(label: &str) -> palette::Style {
    let (base, axes) = match label.split_once(" (") {
        Some((b, _)) => (b, true),
        None => (label, false),
    };
    let key = algorithm_keys()
        .iter()
        .find(|k| algorithm_label(k) == base)
        .map_or_else(|| base.to_lowercase(), |k| k.to_string());
    palette::variant(&key, axes)
}

/// IQM of `v` and the 95 % bootstrap interval of the IQM (the IQM at both
/// ends below [`BOOTSTRAP_MIN_RUNS`](crate::stats::BOOTSTRAP_MIN_RUNS)
/// values); `name` seeds the resampling.
pub(crate) fn iqm_band(v: &[f64], name: &str) -> (f64, f64, f64) {
    let m = crate::stats::iqm(v);
    let (lo, hi) = crate::stats::bootstrap_ci_of(&[v], name, crate::stats::iqm).unwrap_or((m, m));
    (m, lo, hi)
}

/// "n = 5" or "n = 3–5": the per-point counts of a line, for its legend.
pub(crate) fn n_text(counts: &[usize]) -> String {
    let lo = counts.iter().copied().min().unwrap_or(0);
    let hi = counts.iter().copied().max().unwrap_or(0);
    if lo == hi {
        format!("n = {lo}")
    } else {
        format!("n = {lo}–{hi}")
    }
}

/// The physics of the results' runs, `jsr`, `outage`, `rate` first.
pub(crate) fn physics_in(results: &Results) -> Vec<String> {
    let mut v: Vec<String> = results.runs.iter().map(|r| r.physics.clone()).collect();
    v.sort_by_key(|p| {
        let rank = ["jsr", "outage", "rate"].iter().position(|x| x == p);
        (rank.unwrap_or(3), p.clone())
    });
    v.dedup();
    v
}

/// A variant label without its `physics=…` axis (a panel per physics names
/// it): `M2AC (physics=rate)` → `M2AC`, `M2AC (physics=rate, seed=2)` →
/// `M2AC (seed=2)`.
pub(crate) fn without_physics(label: &str) -> String {
    let Some((base, rest)) = label.split_once(" (") else {
        return label.to_string();
    };
    let axes: Vec<&str> = rest
        .trim_end_matches(')')
        .split(", ")
        .filter(|a| !a.starts_with("physics="))
        .collect();
    if axes.is_empty() {
        base.to_string()
    } else {
        format!("{base} ({})", axes.join(", "))
    }
}

/// One learner variant's line of a scale figure, before its label: the
/// variant as the panel names it, its seed counts and, if fitted, its
/// log–log slope ("2.41 [2.33, 2.48]").
pub(crate) struct VariantLine {
    pub(crate) line: Line,
    pub(crate) shown: String,
    pub(crate) n: String,
    pub(crate) slope: Option<String>,
}

/// One line per learner variant over the symmetric sizes, of the runs under
/// `physics` (every run: None): `f` maps a cell's runs to per-run values;
/// the line is their IQM, the band its 95 % bootstrap interval, labelled
/// "variant (n = …)"; given `slope_of` (`train`, `decision`), the log–log
/// slope b of value ∝ M^b with its interval, the report's fit of that cost.
pub(crate) fn variant_bands(
    results: &Results,
    physics: Option<&str>,
    f: &dyn Fn(&[&RunRecord]) -> Vec<f64>,
    slope_of: Option<&str>,
) -> Vec<VariantLine> {
    let sizes = symmetric_sizes(results);
    scale::variants(results)
        .iter()
        .filter_map(|label| {
            let mut counts = Vec::new();
            let mut strata: Vec<(f64, Vec<f64>)> = Vec::new();
            let points: Vec<(f64, f64, f64, f64)> = sizes
                .iter()
                .filter_map(|(s, m)| {
                    let runs: Vec<&RunRecord> = scale::runs_of(results, s, label)
                        .into_iter()
                        .filter(|r| physics.is_none_or(|p| r.physics == p))
                        .collect();
                    let v = f(&runs);
                    (!v.is_empty()).then(|| {
                        counts.push(v.len());
                        strata.push((*m as f64, v.clone()));
                        let (y, lo, hi) = iqm_band(&v, &format!("{label}/{s}"));
                        (*m as f64, y, lo, hi)
                    })
                })
                .collect();
            let shown = match physics {
                Some(_) => without_physics(label),
                None => label.clone(),
            };
            let slope = slope_of
                .and_then(|q| crate::stats::loglog_slope(&strata, &format!("{q}/{label}")))
                .map(|(b, ci)| match ci {
                    Some((lo, hi)) => format!("{b:.2} [{lo:.2}, {hi:.2}]"),
                    None => format!("{b:.2}"),
                });
            let n = n_text(&counts);
            (!points.is_empty()).then(|| VariantLine {
                line: Line::band(format!("{shown} ({n})"), variant_style(&shown), points),
                shown,
                n,
                slope,
            })
        })
        .collect()
}

/// The x axis of the scale figures: M = N on a log scale, a tick at each
/// measured size.
pub(crate) fn size_axis(results: &Results) -> Axis {
    Axis::log("jammers = Blue nodes, M = N (log scale)", Unit::Integer).with_marks(
        symmetric_sizes(results)
            .iter()
            .map(|(_, m)| *m as f64)
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use crate::report::scale::one_per_size;

    #[test]
    fn one_scenario_per_symmetric_size_the_line_one_first() {
        let sizes = |v: &[(&str, usize, usize)]| {
            v.iter()
                .map(|&(s, m, n)| (s.to_string(), (m, n)))
                .collect::<Vec<_>>()
        };
        let got = one_per_size(sizes(&[
            ("3v3", 3, 3),
            ("line-3v3", 3, 3),
            ("line-4v4", 4, 4),
            ("4v4", 4, 4),
            ("line-10v6", 10, 6),
            ("arc-12v12", 12, 12),
        ]));
        let want: Vec<(String, usize)> = [("line-3v3", 3), ("line-4v4", 4), ("arc-12v12", 12)]
            .iter()
            .map(|&(s, m)| (s.to_string(), m))
            .collect();
        assert_eq!(got, want);
    }
}
