//! Figures 3–9 (the paper's) and 10–14 (beyond it) from stored tables, one
//! function per figure, each written as PNG and SVG for a stated print
//! width (a 3.5 in column or a 7 in page; text ≥ 7 pt at that width). A
//! figure whose data is absent (no 4v4 runs, no M2DQN run) is skipped with
//! a note, not an error.
//!
//! - `data`: selecting the runs and series a figure shows;
//! - `draw`: the plotting engine, one file per kind of panel (plotters);
//! - `palette`: one style per learner (named on its `learners!` line), M2AC
//!   thread and reference line.

mod data;
mod draw;
pub mod palette;

use data::*;
use draw::*;
use palette::{Dash, Marker};
use std::collections::BTreeMap;
use std::path::Path;

use crate::report::select::is_default_axes;
use crate::report::{Published, algorithm_keys, algorithm_label, is_reference_key, scale};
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
    let figs: [(&str, FigureFn); 12] = [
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
        ("fig14_physics", fig14_physics),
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

/// The scenarios of the runs in swarm-size order (M + N, then M), those
/// without a size last.
fn scenarios_by_size<'a>(
    results: &Results,
    runs: impl Iterator<Item = &'a RunRecord>,
) -> Vec<String> {
    let mut names: Vec<String> = runs.map(|r| r.scenario.clone()).collect();
    names.sort();
    names.dedup();
    let order: Vec<String> = scale::sizes(results).into_iter().map(|(s, _)| s).collect();
    names.sort_by_key(|s| order.iter().position(|o| o == s).unwrap_or(usize::MAX));
    names
}

/// V*_0 of a set of runs (the mean; one value per scenario).
fn vstar_line(runs: &[&RunRecord]) -> Option<HLine> {
    let v: Vec<f64> = runs
        .iter()
        .map(|r| r.exact_value_s0)
        .filter(|v| v.is_finite())
        .collect();
    (!v.is_empty()).then(|| HLine {
        label: "V*₀, the exact value at s₀".into(),
        style: palette::vstar(),
        y: mean(&v),
    })
}

/// Fig. 3: exact evaluation return vs episode per M2AC thread and for
/// M2DQN (ds, and ipm if present), 3v3, mean over seeds with a min–max
/// band, with V*_0.
pub fn fig3_training(
    results: &Results,
    _published: &Published,
    out: &Path,
    name: &str,
) -> Result<FigureNote> {
    let m2ac = runs_of(results, "3v3", "m2ac");
    let threads = threads_in(results, &m2ac, metric::EVAL_RETURN);
    let mut lines = thread_bands(results, &m2ac, &threads, metric::EVAL_RETURN);
    for key in ["m2dqn-ds", "m2dqn-ipm"] {
        let runs = runs_of(results, "3v3", key);
        let points = curve_band(results, &runs, metric::EVAL_RETURN, None);
        lines.push(Line::band(
            algorithm_label(key),
            palette::learner(key),
            points,
        ));
    }
    lines.retain(|b| !b.points.is_empty());
    if lines.is_empty() {
        return skipped(name, "no 3v3 eval_return curves of M2AC or M2DQN");
    }
    let mut seeds = m2ac.clone();
    seeds.extend(runs_of(results, "3v3", "m2dqn-ds"));
    let mut panel = LinePanel::new(
        "",
        Axis::new("training episode (per thread for M2AC)", Unit::Integer),
        Axis::new(
            "exact return J(s₀), discounted",
            Unit::Plain,
        ),
    );
    panel.series = lines;
    panel.hlines.extend(vstar_line(&seeds));
    let fig = Figure::new(
        format!(
            "Fig. 3: training of 3v3 UAVs-CJ, exact evaluation return ({}){}",
            seeds_text(&m2ac_or(&m2ac, &seeds)),
            scope(results)
        ),
        vec![Panel::Line(panel)],
    )
    .single();
    render(out, name, &fig)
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
    let plot = Heatmaps {
        title: format!(
            "Fig. 4: M2AC jamming policy at s₀, 3v3, per Blue action Bn (Blue node n is the \
             cluster head): P(Red jammer → Blue target), {}{}",
            seeds_text(&runs).replace(", band min–max", ""),
            scope(results)
        ),
        maps: maps.into_iter().collect(),
    };
    render(out, name, &plot)
}

/// Fig. 5: (a) critic loss per thread (log scale), (b) critic output
/// V_n(s₀) per thread with each thread's exact best-response value and
/// V*_0 as dashed lines; 3v3, mean over seeds with a min–max band.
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
    let mut loss = LinePanel::new(
        "(a) critic loss",
        Axis::new("training episode (per thread)", Unit::Integer),
        Axis::log(
            "critic loss, mean sq. TD error (log)",
            Unit::Plain,
        ),
    );
    loss.series = thread_bands(results, &runs, &threads, metric::CRITIC_LOSS);
    let mut value = LinePanel::new(
        "(b) critic output Vₙ(s₀)",
        Axis::new("training episode (per thread)", Unit::Integer),
        Axis::new("critic value at s₀", Unit::Plain),
    );
    value.series = thread_bands(results, &runs, &vthreads, metric::VIEW_VALUE_S0);
    value.hlines = vthreads
        .iter()
        .filter_map(|&t| {
            let v: Vec<f64> = results
                .threads
                .iter()
                .filter(|r| r.thread == t && runs.iter().any(|x| x.run_id == r.run_id))
                .map(|r| r.br_value_s0)
                .collect();
            (!v.is_empty()).then(|| HLine {
                label: format!("B{t}: exact best-response value"),
                style: palette::thread(t).dashed(Dash::Dashed).marked(Marker::None),
                y: mean(&v),
            })
        })
        .collect();
    value.hlines.extend(vstar_line(&runs));
    let fig = Figure::new(
        format!(
            "Fig. 5: M2AC critic training, 3v3 ({}){}",
            seeds_text(&runs),
            scope(results)
        ),
        vec![Panel::Line(loss), Panel::Line(value)],
    );
    render(out, name, &fig)
}

/// Fig. 6: per thread, the actual discounted return-to-go (error bars: std
/// over the sampled episodes) vs the critic's forecast at each step and the
/// policy's exact value, 3v3.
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
    let episodes = per
        .values()
        .flatten()
        .map(|r| r.episodes)
        .max()
        .unwrap_or(0);
    let panels = per
        .into_iter()
        .map(|(t, mut rows)| {
            rows.sort_by_key(|r| r.step);
            let style = palette::thread(t);
            let mut p = LinePanel::new(
                format!("thread B{t}"),
                Axis::new("decision step t", Unit::Integer),
                Axis::new("discounted return-to-go from sₜ", Unit::Plain),
            );
            p.series.push(Line {
                spread: Spread::Bars,
                ..Line::band(
                    format!("B{t} actual (mean ± std)"),
                    style,
                    rows.iter()
                        .map(|r| {
                            let x = r.step as f64;
                            (
                                x,
                                r.actual_mean,
                                r.actual_mean - r.actual_std,
                                r.actual_mean + r.actual_std,
                            )
                        })
                        .collect(),
                )
            });
            p.series.push(Line::plain(
                "exact value of the policy",
                palette::vstar(),
                rows.iter().map(|r| (r.step as f64, r.exact)).collect(),
            ));
            p.series.push(Line::plain(
                format!("B{t} critic forecast V(sₜ)"),
                style.dashed(Dash::None).marked(Marker::Circle),
                rows.iter().map(|r| (r.step as f64, r.forecast)).collect(),
            ));
            Panel::Line(p)
        })
        .collect();
    let fig = Figure::new(
        format!(
            "Fig. 6: critic forecast vs actual return, 3v3 (seed {}, {episodes} sampled episodes){}",
            run.seed,
            scope(results)
        ),
        panels,
    );
    render(out, name, &fig)
}

/// Figs. 7–8 for some sizes: per size a row of two panels, the per-step
/// return (one seed) and the values at s₀ (every seed).
/// `label` (e.g. "Fig. 8") names the sizes it draws.
fn decision_figure(results: &Results, sizes: &[&str], label: &str) -> Option<Figure> {
    let drawn: Vec<(&str, (LinePanel, DotPanel))> = sizes
        .iter()
        .filter_map(|s| Some((*s, decision_panels(results, s)?)))
        .collect();
    if drawn.is_empty() {
        return None;
    }
    let names: Vec<&str> = drawn.iter().map(|(s, _)| *s).collect();
    let title = format!(
        "{label}: decision result{} of {} UAVs-CJ{}",
        if names.len() > 1 { "s" } else { "" },
        names.join(" and "),
        scope(results)
    );
    let panels = drawn
        .into_iter()
        .flat_map(|(_, (l, d))| [Panel::Line(l), Panel::Dots(d)])
        .collect();
    Some(Figure::new(title, panels).in_cols(2))
}

/// Fig. 7: per-step return of each thread's policy, their minimum (M2AC's
/// decision), M2DQN's MPE policy, the exact equilibrium and M2AC's decision
/// against the equilibrium Blue (3v3, one seed), beside the values at s₀:
/// V*_0, M2AC's estimate, its decision against the equilibrium and against
/// a best-responding Blue.
pub fn fig7_decision(
    results: &Results,
    _published: &Published,
    out: &Path,
    name: &str,
) -> Result<FigureNote> {
    match decision_figure(results, &["3v3"], "Fig. 7") {
        Some(fig) => render(out, name, &fig),
        None => skipped(name, "no 3v3 decision-reward rows"),
    }
}

/// Fig. 8: as Fig. 7 for 4v4 and 5v5, one row each (whichever exist).
pub fn fig8_decision(
    results: &Results,
    _published: &Published,
    out: &Path,
    name: &str,
) -> Result<FigureNote> {
    match decision_figure(results, &["4v4", "5v5"], "Fig. 8") {
        Some(fig) => render(out, name, &fig),
        None => skipped(name, "no 4v4 or 5v5 decision-reward rows"),
    }
}

/// Beyond the paper: exploitability (% of V*_0) against training CPU
/// seconds, one panel per size in size order, one line per learner (mean
/// over seeds, as the text and tables quote), the uniform-random Red and
/// the 1 % level as lines, and where each learner reached 1 % for good.
pub fn fig10_quality_time(
    results: &Results,
    _published: &Published,
    out: &Path,
    name: &str,
) -> Result<FigureNote> {
    let sizes = scenarios_by_size(results, results.runs.iter());
    let mut seeds = Vec::new();
    let panels: Vec<Panel> = sizes
        .iter()
        .filter_map(|s| {
            let mut n = Vec::new();
            let p = quality_time_panel(results, s, &mut n);
            seeds.extend(n);
            p
        })
        .map(Panel::Line)
        .collect();
    if panels.is_empty() {
        return skipped(name, "no runs with training-time checkpoints");
    }
    let fig = Figure::new(
        format!(
            "Exploitability against training time (IQM over {} seeds per learner and size, with \
             its 95 % bootstrap band; ● end of training; below {FLOOR_PCT} % drawn at {FLOOR_PCT} %){}",
            n_text(&seeds).trim_start_matches("n = "),
            scope(results)
        ),
        panels,
    );
    render(out, name, &fig)
}

/// A reference row's slot in Fig. 9: its legend and its style (grey).
fn reference_bar(key: &str) -> (String, palette::Style) {
    match key {
        "uniform" => ("uniform-random Red (reference)".into(), palette::uniform()),
        "mpe" => (
            "MPE lookup (reference)".into(),
            palette::Style {
                rgb: (60, 60, 60),
                ..palette::uniform()
            },
        ),
        _ => (format!("{} (reference)", algorithm_label(key)), palette::uniform()),
    }
}

/// Fig. 9: decision time per algorithm and size (grouped markers at the
/// median, whiskers p5–p99, a diamond at the mean; log scale) with the
/// paper's decision bound (0.05 s, from the published numbers). Reference
/// rows are grey.
pub fn fig9_decision_time(
    results: &Results,
    published: &Published,
    out: &Path,
    name: &str,
) -> Result<FigureNote> {
    let bound_s = published.decision_bound_s;
    let sizes = scenarios_by_size(
        results,
        results.runs.iter().filter(|r| is_default_axes(&r.axes)),
    );
    let keys: Vec<&str> = algorithm_keys()
        .iter()
        .copied()
        .filter(|k| sizes.iter().any(|s| !runs_of(results, s, k).is_empty()))
        .collect();
    let values: Vec<Vec<Option<BarStat>>> = sizes
        .iter()
        .map(|s| {
            keys.iter()
                .map(|k| decision_stat(results, &runs_of(results, s, k)))
                .collect()
        })
        .collect();
    if values.iter().flatten().all(Option::is_none) {
        return skipped(name, "no runs with decision times");
    }
    let plot = Bars {
        title: format!(
            "Fig. 9: decision time per call (marker: median, whisker p5–p99, ◇ mean; every \
             sample of every seed){}",
            scope(results)
        ),
        sizes,
        keys: keys
            .iter()
            .map(|k| match *k {
                k if is_reference_key(k) => reference_bar(k),
                _ => (algorithm_label(k), palette::learner(k)),
            })
            .collect(),
        values,
        bound_s,
    };
    render(out, name, &plot)
}

/// Why a scale figure is skipped.
const NOT_SCALING: &str = "not a scaling study (fewer than 3 sizes, none beyond 5v5)";

/// Beyond the paper: the exact solve's wall time against the swarm size
/// M = N (log–log), per form the runs were judged in (factored, joint where
/// it fits, partition): the median over the runs that solved it, and the
/// fitted slope with its interval in the legend.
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
    let styles = [
        (
            "factored",
            palette::vstar().dashed(Dash::Solid).marked(Marker::Circle),
        ),
        ("joint", palette::uniform().marked(Marker::Square)),
        ("partition", palette::vstar().marked(Marker::Triangle)),
    ];
    let lines: Vec<Line> = styles
        .iter()
        .filter_map(|(form, style)| {
            let points: Vec<(f64, f64)> = sizes
                .iter()
                .filter_map(|(s, m)| {
                    let t = scale::exact_seconds(results, s, form)?;
                    (t > 0.0).then_some((*m as f64, t))
                })
                .collect();
            let keep = |r: &RunRecord| r.lp_form == *form;
            let slope = scale::slope(results, &keep, &|r| r.exact_seconds, &format!("exact/{form}"))
                .map_or(String::new(), |s| format!(" (slope {})", s.text()));
            (!points.is_empty()).then(|| Line::plain(format!("{form} form{slope}"), *style, points))
        })
        .collect();
    if lines.is_empty() {
        return skipped(name, "no runs with exact solve times");
    }
    let mut panel = LinePanel::new(
        "median over the runs' referee solves",
        size_axis(results),
        Axis::log("exact solve, wall time (log scale)", Unit::Seconds),
    );
    panel.series = lines;
    let fig = Figure::new(
        "Exact equilibrium solve time by swarm size",
        vec![Panel::Line(panel)],
    )
    .single();
    render(out, name, &fig)
}

/// Beyond the paper: training wall seconds per run and decision time per
/// call against the swarm size (log–log), one line per learner variant
/// (IQM over seeds, band its 95 % bootstrap interval), a pair of panels per
/// physics.
pub fn fig12_scale_cost(
    results: &Results,
    _published: &Published,
    out: &Path,
    name: &str,
) -> Result<FigureNote> {
    if !scale::applies(results) {
        return skipped(name, NOT_SCALING);
    }
    let train_s = |runs: &[&RunRecord]| -> Vec<f64> {
        runs.iter()
            .map(|r| r.train_seconds)
            .filter(|v| *v > 0.0)
            .collect()
    };
    let decide_s = |runs: &[&RunRecord]| -> Vec<f64> {
        runs.iter()
            .map(|r| r.decision_latency_mean_us * 1e-6)
            .filter(|v| *v > 0.0)
            .collect()
    };
    let panel = |title: String, y: &str, lines: Vec<Line>| {
        let mut p = LinePanel::new(title, size_axis(results), Axis::log(y, Unit::Seconds));
        p.series = lines;
        Panel::Line(p)
    };
    let panels = per_physics(results, &|physics| {
        let train = variant_bands(results, physics, &train_s, Some("train"));
        if train.is_empty() {
            return vec![];
        }
        let decide = variant_bands(results, physics, &decide_s, Some("decision"));
        // One legend entry per variant, naming both slopes.
        let label = |v: &VariantLine| {
            let of = |lines: &[VariantLine]| {
                lines
                    .iter()
                    .find(|o| o.shown == v.shown)
                    .and_then(|o| o.slope.clone())
                    .unwrap_or_else(|| "—".into())
            };
            // A panel per physics: the slopes are that physics'.
            let under = physics.map_or(String::new(), |p| format!(" under {p}"));
            format!(
                "{}{under} ({}; slope b: training {}, decision {})",
                v.shown,
                v.n,
                of(&train),
                of(&decide)
            )
        };
        let relabel = |lines: &[VariantLine]| -> Vec<Line> {
            lines
                .iter()
                .map(|v| Line {
                    label: label(v),
                    style: v.line.style,
                    points: v.line.points.clone(),
                    spread: v.line.spread,
                    mark_last: v.line.mark_last,
                    label_last: v.line.label_last,
                })
                .collect()
        };
        vec![
            panel(
                under(physics, "training"),
                "training wall time per run (log scale)",
                relabel(&train),
            ),
            panel(
                under(physics, "decision"),
                "mean decision time per call (log scale)",
                relabel(&decide),
            ),
        ]
    });
    if panels.is_empty() {
        return skipped(name, "no learner runs");
    }
    let fig = Figure::new(
        "Training and decision cost by swarm size (IQM over seeds, band: its 95 % bootstrap \
         interval; slope b: cost ∝ M^b, fitted to every run)",
        panels,
    )
    .in_cols(2);
    render(out, name, &fig)
}

/// Beyond the paper: exploitability of each learner's decision policy (% of
/// V*_0, exact; log scale) against the swarm size, with the uniform-random
/// Red; IQM over seeds with its 95 % bootstrap interval, a panel per
/// physics.
pub fn fig13_scale_quality(
    results: &Results,
    _published: &Published,
    out: &Path,
    name: &str,
) -> Result<FigureNote> {
    if !scale::applies(results) {
        return skipped(name, NOT_SCALING);
    }
    let panels = per_physics(results, &|physics| {
        let mut lines: Vec<Line> =
            variant_bands(results, physics, &|runs| scale::exploitability_pct(runs), None)
                .into_iter()
                .map(|v| v.line)
                .collect();
        if lines.is_empty() {
            return vec![];
        }
        let uniform: Vec<(f64, f64)> = symmetric_sizes(results)
            .iter()
            .filter_map(|(s, m)| {
                let u: Vec<&RunRecord> = results
                    .runs
                    .iter()
                    .filter(|r| &r.scenario == s && r.algorithm == "uniform")
                    .filter(|r| physics.is_none_or(|p| r.physics == p))
                    .collect();
                let v = scale::exploitability_pct(&u);
                (!v.is_empty()).then(|| (*m as f64, mean(&v)))
            })
            .collect();
        if !uniform.is_empty() {
            lines.push(Line::plain(
                "uniform-random Red (exact, no seeds)",
                palette::uniform().marked(Marker::Circle),
                uniform,
            ));
        }
        let mut panel = LinePanel::new(
            under(physics, "decision policy against Blue's best response"),
            size_axis(results),
            Axis::log(
                "exploitability, % of V*₀ (log scale)",
                Unit::Percent,
            )
            .with_floor(FLOOR_PCT),
        );
        panel.series = lines;
        vec![Panel::Line(panel)]
    });
    if panels.is_empty() {
        return skipped(name, "no learner runs");
    }
    let fig = Figure::new(
        format!(
            "Exploitability by swarm size (exact; IQM over seeds with its 95 % bootstrap band; \
             below {FLOOR_PCT} % drawn at {FLOOR_PCT} %)"
        ),
        panels,
    );
    let fig = if fig.panels.len() == 1 { fig.single() } else { fig.in_cols(2) };
    render(out, name, &fig)
}

/// The floor of the log exploitability axes (% of V*_0): values below it
/// are drawn at it, and the axis says so.
pub(crate) const FLOOR_PCT: f64 = 0.001;

/// Beyond the paper: the findings under each physics (SPEC §1.10), one
/// panel per finding, one row per scenario and physics, the whisker the
/// 95 % bootstrap interval over seeds.
pub fn fig14_physics(
    results: &Results,
    _published: &Published,
    out: &Path,
    name: &str,
) -> Result<FigureNote> {
    use crate::report::physics::{self, Estimate};
    if !physics::applies(results) {
        return skipped(name, "not a physics comparison (fewer than two physics)");
    }
    let variants = physics::variants(results);
    let scenarios = physics::scenarios(results);
    let row = |label: String, style: palette::Style, e: &Estimate, scale: f64| DotRow {
        label,
        style,
        mean: scale * e.value,
        lo: scale * e.ci.map_or(e.value, |c| c.0),
        hi: scale * e.ci.map_or(e.value, |c| c.1),
    };
    let (mut m2ac, mut fastest, mut lp_free, mut decide) = (vec![], vec![], vec![], vec![]);
    let mut seeds = Vec::new();
    for s in &scenarios {
        for v in &variants {
            let at = format!("{s} · {}", v.label());
            let cells = physics::learner_cells(results, v, s);
            let f = physics::findings(results, v, s, &cells);
            let style_of = |label: &str| {
                cells
                    .iter()
                    .find(|c| c.label == label)
                    .map_or(palette::uniform(), |c| palette::learner(&c.key))
            };
            // The learner; its number of seeds goes to the title.
            let mut named = |label: &str| {
                if let Some(c) = cells.iter().find(|c| c.label == label) {
                    seeds.push(physics::runs_of(results, v, s, &c.key).len());
                }
                label.to_string()
            };
            if let Some(e) = &f.m2ac_pct {
                m2ac.push(row(format!("{at}: {}", named("M2AC")), style_of("M2AC"), e, 1.0));
                if let Some(u) = f.uniform_pct {
                    let e = Estimate { value: u, ci: None };
                    m2ac.push(row(format!("{at}: uniform"), palette::uniform(), &e, 1.0));
                }
            }
            if let Some((who, e)) = &f.fastest_to_1pct {
                fastest.push(row(format!("{at}: {}", named(who)), style_of(who), e, 1.0));
            }
            if let Some((who, e)) = &f.best_lp_free {
                lp_free.push(row(format!("{at}: {}", named(who)), style_of(who), e, 1.0));
            }
            for (who, e) in &f.decision_us {
                decide.push(row(format!("{at}: {}", named(who)), style_of(who), e, 1e-6));
            }
        }
    }
    let panel = |title: &str, x: Axis, rows: Vec<DotRow>| {
        (!rows.is_empty()).then(|| {
            Panel::Dots(DotPanel {
                title: title.into(),
                x,
                rows,
            })
        })
    };
    let panels: Vec<Panel> = [
        panel(
            "M2AC against the uniform-random Red",
            Axis::new("exploitability, % of V*₀", Unit::Percent),
            m2ac,
        ),
        panel(
            "fastest learner to 1 % of V*₀",
            Axis::log("training CPU time to 1 %, IQM (log scale)", Unit::Seconds),
            fastest,
        ),
        panel(
            "least exploitable LP-free learner",
            Axis::log("exploitability, % of V*₀ (log scale)", Unit::Percent),
            lp_free,
        ),
        panel(
            "decision time: M2AC and the LP learners",
            Axis::log("median decision time per call (log scale)", Unit::Seconds),
            decide,
        ),
    ]
    .into_iter()
    .flatten()
    .collect();
    if panels.is_empty() {
        return skipped(name, "no learner runs");
    }
    let fig = Figure::new(
        format!(
            "The findings under each physics (mean over {} seeds per row; whisker: 95 % \
             bootstrap interval)",
            n_text(&seeds).trim_start_matches("n = ")
        ),
        panels,
    )
    .in_cols(1);
    render(out, name, &fig)
}
