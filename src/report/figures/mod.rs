//! The paper's figures 3–9 from stored tables, one function per figure, each
//! written as PNG and SVG. A figure whose data is absent from the results
//! (no 4v4 runs, no M2DQN run) is skipped with a note, not an error.
//!
//! - `data`: selecting the runs and series a figure shows;
//! - `draw`: the drawing helpers and panel types (plotters).

mod data;
mod draw;

use data::*;
pub use data::{decision_samples_s, decision_time_s, is_default_axes};
use draw::*;
use std::collections::BTreeMap;
use std::path::Path;

use plotters::prelude::*;

use crate::report::{ALGORITHM_KEYS, Published, algorithm_label, scale};
use crate::stats::mean;
use crate::store::metric;
use crate::store::{ForecastRecord, Results, RunRecord};
use crate::{Error, Result};

/// What happened to one figure.
#[derive(Debug, Clone, PartialEq)]
pub enum FigureNote {
    /// Written as `<name>.png` and `<name>.svg`.
    Written(String),
    /// Not drawn: the reason names the missing data.
    Skipped { name: String, reason: String },
}

impl std::fmt::Display for FigureNote {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FigureNote::Written(n) => write!(f, "{n}: written (.png, .svg)"),
            FigureNote::Skipped { name, reason } => write!(f, "{name}: skipped ({reason})"),
        }
    }
}

/// One figure: draws `name` from the results into a directory.
type FigureFn = fn(&Results, &Published, &Path, &str) -> Result<FigureNote>;

/// Writes every figure the results have data for into `out_dir` (created if
/// needed); returns what was written and what was skipped.
pub fn write_all(
    results: &Results,
    published: &Published,
    out_dir: &Path,
) -> Result<Vec<FigureNote>> {
    register_fonts()?;
    std::fs::create_dir_all(out_dir).map_err(|source| Error::Io {
        path: out_dir.to_path_buf(),
        source,
    })?;
    let figs: [(&str, FigureFn); 11] = [
        ("fig3_training_3v3", fig3_training),
        ("fig4_policy_3v3", fig4_policy),
        ("fig5_critic_3v3", fig5_critic),
        ("fig6_forecast_3v3", fig6_forecast),
        ("fig7_decision_3v3", fig7_decision),
        ("fig8_decision_4v4_5v5", fig8_decision),
        ("fig9_decision_time", fig9_decision_time),
        ("fig10_exploitability_vs_time", fig10_quality_time),
        ("fig11_scale_exact_solve", fig11_scale_exact),
        ("fig12_scale_cost", fig12_scale_cost),
        ("fig13_scale_exploitability", fig13_scale_quality),
    ];
    figs.iter()
        .map(|(name, f)| f(results, published, out_dir, name))
        .collect()
}

fn skipped(name: &str, reason: impl Into<String>) -> Result<FigureNote> {
    Ok(FigureNote::Skipped {
        name: name.to_string(),
        reason: reason.into(),
    })
}

/// Fig. 3: exact evaluation return vs episode per M2AC thread and for
/// M2DQN (ds, and ipm if present), 3v3, mean over seeds with a min–max band.
pub fn fig3_training(
    results: &Results,
    _published: &Published,
    out: &Path,
    name: &str,
) -> Result<FigureNote> {
    let m2ac = runs_of(results, "3v3", "m2ac");
    let threads = threads_in(results, &m2ac, metric::EVAL_RETURN);
    let mut bands = thread_bands(results, &m2ac, &threads, metric::EVAL_RETURN, "M2AC-");
    let n_threads = bands.len();
    for (j, key) in ["m2dqn-ds", "m2dqn-ipm"].iter().enumerate() {
        let runs = runs_of(results, "3v3", key);
        let points = curve_band(results, &runs, metric::EVAL_RETURN, None);
        if !points.is_empty() {
            bands.push(Band {
                label: algorithm_label(key),
                color: if j == 0 { BLACK } else { color(n_threads + 3) },
                points,
                dashed: j == 1,
            });
        }
    }
    bands.retain(|b| !b.points.is_empty());
    if bands.is_empty() {
        return skipped(name, "no 3v3 eval_return curves of M2AC or M2DQN");
    }
    let mut seeds = m2ac.clone();
    seeds.extend(runs_of(results, "3v3", "m2dqn-ds"));
    let panel = LinePanel {
        title: format!(
            "Fig. 3: training of 3v3 UAVs-CJ, exact evaluation return ({})",
            seeds_text(&m2ac_or(&m2ac, &seeds))
        ),
        x_desc: "training episode (per thread for M2AC)".into(),
        y_desc: "exact evaluation return J(s₀) (weighted JSR, discounted)".into(),
        bands,
        hlines: vec![],
        legend_room: 0.3,
        log_x: false,
    };
    render(out, name, SIZE, &Panels(vec![panel]))
}

/// Fig. 4: M2AC's jamming policy at s₀ per Blue action (thread), Red
/// jammer × Blue target, cell values printed, 3v3, mean over seeds.
pub fn fig4_policy(
    results: &Results,
    _published: &Published,
    out: &Path,
    name: &str,
) -> Result<FigureNote> {
    let runs = runs_of(results, "3v3", "m2ac");
    let mut cells: BTreeMap<(i64, i64, i64), Vec<f64>> = BTreeMap::new();
    for p in &results.policy {
        if let Some(t) = p.thread
            && runs.iter().any(|r| r.run_id == p.run_id)
        {
            cells
                .entry((t, p.jammer, p.target))
                .or_default()
                .push(p.prob);
        }
    }
    if cells.is_empty() {
        return skipped(name, "no 3v3 M2AC policy rows");
    }
    let mut maps: BTreeMap<i64, Vec<Vec<f64>>> = BTreeMap::new();
    for ((t, j, k), v) in &cells {
        let (j, k) = (
            usize::try_from(*j).unwrap_or(0),
            usize::try_from(*k).unwrap_or(0),
        );
        let m = maps.entry(*t).or_default();
        if m.len() <= j {
            m.resize(j + 1, Vec::new());
        }
        if m[j].len() <= k {
            m[j].resize(k + 1, 0.0);
        }
        m[j][k] = mean(v);
    }
    let width = (maps.len() as u32 * 560 + 170).max(WIDE.0);
    let plot = Heatmaps {
        title: format!(
            "Fig. 4: M2AC jamming policy at s₀, 3v3 (P(Red jammer → Blue target), {})",
            seeds_text(&runs).replace(", band min–max", "")
        ),
        maps: maps.into_iter().collect(),
    };
    render(out, name, (width, 720), &plot)
}

/// Fig. 5: (a) critic loss per thread, (b) critic output V_n(s₀) per thread
/// with the exact best-response values as dashed lines; 3v3, mean over
/// seeds with a min–max band.
pub fn fig5_critic(
    results: &Results,
    _published: &Published,
    out: &Path,
    name: &str,
) -> Result<FigureNote> {
    let runs = runs_of(results, "3v3", "m2ac");
    let threads = threads_in(results, &runs, metric::CRITIC_LOSS);
    let vthreads = threads_in(results, &runs, metric::VIEW_VALUE_S0);
    if threads.is_empty() && vthreads.is_empty() {
        return skipped(name, "no 3v3 M2AC critic_loss / view_value_s0 curves");
    }
    let loss = LinePanel {
        title: "(a) critic loss".into(),
        x_desc: "training episode (per thread)".into(),
        y_desc: "critic loss (mean squared TD error)".into(),
        bands: thread_bands(results, &runs, &threads, metric::CRITIC_LOSS, "M2AC-"),
        hlines: vec![],
        legend_room: 0.25,
        log_x: false,
    };
    let hlines = vthreads
        .iter()
        .enumerate()
        .filter_map(|(i, &t)| {
            let v: Vec<f64> = results
                .threads
                .iter()
                .filter(|r| r.thread == t && runs.iter().any(|x| x.run_id == r.run_id))
                .map(|r| r.br_value_s0)
                .collect();
            (!v.is_empty()).then(|| HLine {
                label: format!("B{t} exact best-response value"),
                color: color(i),
                y: mean(&v),
            })
        })
        .collect();
    let value = LinePanel {
        title: "(b) critic output V_n(s₀)".into(),
        x_desc: "training episode (per thread)".into(),
        y_desc: "critic value at s₀".into(),
        bands: thread_bands(results, &runs, &vthreads, metric::VIEW_VALUE_S0, "V M2AC-"),
        hlines,
        legend_room: 0.6,
        log_x: false,
    };
    let plot = TitledPanels {
        title: format!("Fig. 5: M2AC critic training, 3v3 ({})", seeds_text(&runs)),
        panels: vec![loss, value],
    };
    render(out, name, WIDE, &plot)
}

/// Fig. 6: per thread, the actual discounted return-to-go (error bars: std
/// over the sampled episodes) vs the critic's forecast at each step, 3v3.
pub fn fig6_forecast(
    results: &Results,
    _published: &Published,
    out: &Path,
    name: &str,
) -> Result<FigureNote> {
    let runs = runs_of(results, "3v3", "m2ac");
    let with_rows: Vec<&RunRecord> = runs
        .iter()
        .copied()
        .filter(|r| results.forecast.iter().any(|f| f.run_id == r.run_id))
        .collect();
    let Some(run) = representative(&with_rows) else {
        return skipped(name, "no 3v3 M2AC forecast rows");
    };
    let mut per: BTreeMap<i64, Vec<ForecastRecord>> = BTreeMap::new();
    for f in &results.forecast {
        if let (true, Some(t)) = (f.run_id == run.run_id, f.thread) {
            per.entry(t).or_default().push(f.clone());
        }
    }
    if per.is_empty() {
        return skipped(name, "no 3v3 M2AC forecast rows with a thread");
    }
    for rows in per.values_mut() {
        rows.sort_by_key(|r| r.step);
    }
    let episodes = per
        .values()
        .flatten()
        .map(|r| r.episodes)
        .max()
        .unwrap_or(0);
    let plot = Forecasts {
        title: format!(
            "Fig. 6: critic forecast vs actual return, 3v3 (seed {}, {episodes} sampled episodes)",
            run.seed
        ),
        per_thread: per.into_iter().collect(),
    };
    let width = (plot.per_thread.len() as u32 * 600).max(WIDE.0);
    render(out, name, (width, WIDE.1), &plot)
}

/// Fig. 7: per-step return of each thread's policy, their minimum (M2AC's
/// decision), M2DQN's MPE policy, the exact equilibrium and M2AC's decision
/// against the equilibrium Blue; 3v3, one seed (seed 1 if present).
pub fn fig7_decision(
    results: &Results,
    _published: &Published,
    out: &Path,
    name: &str,
) -> Result<FigureNote> {
    let Some(mut panel) = decision_panel(results, "3v3") else {
        return skipped(name, "no 3v3 decision-reward rows");
    };
    panel.title = format!("Fig. 7: decision result of {}", panel.title);
    render(out, name, SIZE, &Panels(vec![panel]))
}

/// Fig. 8: as Fig. 7 for 4v4 and 5v5, one panel each (whichever exist).
pub fn fig8_decision(
    results: &Results,
    _published: &Published,
    out: &Path,
    name: &str,
) -> Result<FigureNote> {
    let panels: Vec<LinePanel> = ["4v4", "5v5"]
        .iter()
        .filter_map(|s| decision_panel(results, s))
        .collect();
    if panels.is_empty() {
        return skipped(name, "no 4v4 or 5v5 decision-reward rows");
    }
    let plot = TitledPanels {
        title: "Fig. 8: decision results of 4v4 and 5v5 UAVs-CJ".into(),
        panels,
    };
    render(out, name, WIDE, &plot)
}

/// Beyond the paper: exploitability (% of V*_0) against training wall
/// seconds, one panel per size, one line per learner (IQM over seeds, band
/// = its 95 % bootstrap interval), the uniform-random Red as a dashed line.
pub fn fig10_quality_time(
    results: &Results,
    _published: &Published,
    out: &Path,
    name: &str,
) -> Result<FigureNote> {
    let mut sizes: Vec<String> = results.runs.iter().map(|r| r.scenario.clone()).collect();
    sizes.sort();
    sizes.dedup();
    let panels: Vec<LinePanel> = sizes
        .iter()
        .filter_map(|s| quality_time_panel(results, s))
        .collect();
    if panels.is_empty() {
        return skipped(name, "no runs with training-time checkpoints");
    }
    let width = (panels.len() as u32 * 700).max(WIDE.0);
    let plot = TitledPanels {
        title: "Exploitability against training time".into(),
        panels,
    };
    render(out, name, (width, WIDE.1), &plot)
}

/// Fig. 9: mean decision time per algorithm and size (grouped bars, std
/// error bars, log scale) with the paper's decision bound (0.05 s, from
/// the published numbers).
pub fn fig9_decision_time(
    results: &Results,
    published: &Published,
    out: &Path,
    name: &str,
) -> Result<FigureNote> {
    let bound_s = published.decision_bound_s;
    let mut sizes: Vec<String> = results
        .runs
        .iter()
        .filter(|r| is_default_axes(&r.axes))
        .map(|r| r.scenario.clone())
        .collect();
    sizes.sort();
    sizes.dedup();
    let keys: Vec<String> = ALGORITHM_KEYS
        .iter()
        .filter(|k| sizes.iter().any(|s| !runs_of(results, s, k).is_empty()))
        .map(|k| k.to_string())
        .collect();
    let values: Vec<Vec<Option<(f64, f64)>>> = sizes
        .iter()
        .map(|s| {
            keys.iter()
                .map(|k| decision_time_s(results, &runs_of(results, s, k)))
                .collect()
        })
        .collect();
    if values.iter().flatten().all(Option::is_none) {
        return skipped(name, "no runs with decision times");
    }
    let plot = Bars {
        title: "Fig. 9: decision time per call (mean ± std over every sample and seed)".into(),
        sizes,
        keys,
        values,
        bound_s,
    };
    render(out, name, SIZE, &plot)
}

/// Why a scale figure is skipped.
const NOT_SCALING: &str = "not a scaling study (fewer than 3 sizes, none beyond 5v5)";

/// The symmetric sizes (M = N) of a scaling study, ascending.
fn symmetric_sizes(results: &Results) -> Vec<(String, usize)> {
    one_per_size(scale::sizes(results))
}

/// One scenario per symmetric size, from scenarios in size order: the
/// generated `line-MvN` where there is one (a line through two layouts of
/// one size, the paper's 4v4 and line-4v4, would zigzag at that size).
fn one_per_size(sizes: Vec<(String, (usize, usize))>) -> Vec<(String, usize)> {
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

/// One line per learner variant over the symmetric sizes: `f` maps a
/// cell's runs to per-run values; the band is their min–max.
fn variant_bands(results: &Results, f: &dyn Fn(&[&RunRecord]) -> Vec<f64>) -> Vec<Band> {
    let sizes = symmetric_sizes(results);
    scale::variants(results)
        .iter()
        .enumerate()
        .filter_map(|(i, label)| {
            let points: Vec<(f64, f64, f64, f64)> = sizes
                .iter()
                .filter_map(|(s, m)| {
                    let v = f(&scale::runs_of(results, s, label));
                    (!v.is_empty()).then(|| {
                        let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
                        let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                        (*m as f64, mean(&v), lo, hi)
                    })
                })
                .collect();
            (!points.is_empty()).then(|| Band {
                label: label.clone(),
                color: color(i),
                points,
                dashed: false,
            })
        })
        .collect()
}

fn log10_all(v: Vec<f64>) -> Vec<f64> {
    v.into_iter().filter(|x| *x > 0.0).map(f64::log10).collect()
}

/// Beyond the paper: the exact solve's wall time against the swarm size
/// M = N (log–log), the factored form at every size and the joint form
/// where it fits (median over the runs that solved it).
pub fn fig11_scale_exact(
    results: &Results,
    _published: &Published,
    out: &Path,
    name: &str,
) -> Result<FigureNote> {
    if !scale::applies(results) {
        return skipped(name, NOT_SCALING);
    }
    let sizes = symmetric_sizes(results);
    let bands: Vec<Band> = [("factored", 0), ("joint", 1)]
        .iter()
        .filter_map(|(form, i)| {
            let points: Vec<(f64, f64, f64, f64)> = sizes
                .iter()
                .filter_map(|(s, m)| {
                    let t = scale::exact_seconds(results, s, form)?;
                    (t > 0.0).then(|| (*m as f64, t.log10(), t.log10(), t.log10()))
                })
                .collect();
            (!points.is_empty()).then(|| Band {
                label: format!("{form} form"),
                color: color(*i),
                points,
                dashed: *form == "joint",
            })
        })
        .collect();
    if bands.is_empty() {
        return skipped(name, "no runs with exact solve times");
    }
    let plot = TitledPanels {
        title: "Exact equilibrium solve time by swarm size".into(),
        panels: vec![LinePanel {
            title: "median over the runs' referee solves".into(),
            x_desc: "jammers = Blue nodes, M = N (log scale)".into(),
            y_desc: "log₁₀ wall seconds".into(),
            bands,
            hlines: vec![],
            legend_room: 0.3,
            log_x: true,
        }],
    };
    render(out, name, SIZE, &plot)
}

/// Beyond the paper: training wall seconds per run and decision time per
/// call against the swarm size (log–log), one line per learner variant.
pub fn fig12_scale_cost(
    results: &Results,
    _published: &Published,
    out: &Path,
    name: &str,
) -> Result<FigureNote> {
    if !scale::applies(results) {
        return skipped(name, NOT_SCALING);
    }
    let train = variant_bands(results, &|runs| {
        log10_all(runs.iter().map(|r| r.train_seconds).collect())
    });
    let decide = variant_bands(results, &|runs| {
        log10_all(runs.iter().map(|r| r.decision_latency_mean_us).collect())
    });
    if train.is_empty() {
        return skipped(name, "no learner runs");
    }
    let panel = |title: &str, y: &str, bands: Vec<Band>| LinePanel {
        title: title.into(),
        x_desc: "jammers = Blue nodes, M = N (log scale)".into(),
        y_desc: y.into(),
        bands,
        hlines: vec![],
        legend_room: 0.45,
        log_x: true,
    };
    let plot = TitledPanels {
        title: "Training and decision cost by swarm size (band: min–max over seeds)".into(),
        panels: vec![
            panel("training", "log₁₀ training wall seconds per run", train),
            panel("decision", "log₁₀ µs per decision", decide),
        ],
    };
    render(out, name, WIDE, &plot)
}

/// Beyond the paper: exploitability of each learner's decision policy (% of
/// V*_0, exact) against the swarm size, with the uniform-random Red.
pub fn fig13_scale_quality(
    results: &Results,
    _published: &Published,
    out: &Path,
    name: &str,
) -> Result<FigureNote> {
    if !scale::applies(results) {
        return skipped(name, NOT_SCALING);
    }
    let mut bands = variant_bands(results, &|runs| scale::exploitability_pct(runs));
    if bands.is_empty() {
        return skipped(name, "no learner runs");
    }
    let uniform: Vec<(f64, f64, f64, f64)> = symmetric_sizes(results)
        .iter()
        .filter_map(|(s, m)| {
            let u: Vec<&RunRecord> = results
                .runs
                .iter()
                .filter(|r| &r.scenario == s && r.algorithm == "uniform")
                .collect();
            let v = scale::exploitability_pct(&u);
            (!v.is_empty()).then(|| (*m as f64, mean(&v), mean(&v), mean(&v)))
        })
        .collect();
    if !uniform.is_empty() {
        bands.push(Band {
            label: "uniform-random Red".into(),
            color: BLACK,
            points: uniform,
            dashed: true,
        });
    }
    let plot = TitledPanels {
        title: "Exploitability by swarm size (exact; band: min–max over seeds)".into(),
        panels: vec![LinePanel {
            title: "decision policy against Blue's best response".into(),
            x_desc: "jammers = Blue nodes, M = N (log scale)".into(),
            y_desc: "exploitability, % of V*₀".into(),
            bands,
            hlines: vec![],
            legend_room: 0.4,
            log_x: true,
        }],
    };
    render(out, name, SIZE, &plot)
}

#[cfg(test)]
mod tests {
    use super::one_per_size;

    #[test]
    fn one_scenario_per_symmetric_size_the_line_one_first() {
        let sizes = |v: &[(&str, usize, usize)]| {
            v.iter().map(|&(s, m, n)| (s.to_string(), (m, n))).collect::<Vec<_>>()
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
