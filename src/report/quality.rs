//! Time to quality (SPEC §4): how many episodes, environment steps, wall
//! and CPU seconds each learner needs to reach exploitability ≤ q·V*_0 and
//! stay there. A run reaches q at the first checkpoint from which every
//! later checkpoint is at or below q·V*_0 (sustained, not touched once).
//! Per size × learner the cell reports the interquartile mean over seeds
//! with a 95 % bootstrap interval, when every seed reached q; otherwise how
//! many did and the best level sustained over the last third of the budget.
//! The thresholds are the uniform-random Red's exploitability at that size
//! (the `uniform` reference row; skipped without one), 10 %, 5 % and 1 %
//! by default (`uavcj report --levels`).

use std::collections::BTreeMap;
use std::fmt::Write as _;

use super::algorithm_label;
use crate::stats::{bootstrap_ci_of, iqm};
use crate::store::{Results, RunRecord, metric};

/// The quality levels of the time-to-quality tables: the uniform-random
/// Red's exploitability at each size (if `uniform`), then fixed fractions
/// of V*_0.
#[derive(Debug, Clone, PartialEq)]
pub struct QualityLevels {
    pub uniform: bool,
    /// Fractions of V*_0, in the order given.
    pub fixed: Vec<f64>,
}

impl Default for QualityLevels {
    /// uniform, 10 %, 5 %, 3 %, 1 % (SPEC §4; 3 % and 5 % are SPEC §3.5's
    /// targets at swarm scale).
    fn default() -> Self {
        QualityLevels {
            uniform: true,
            fixed: vec![0.10, 0.05, 0.03, 0.01],
        }
    }
}

impl QualityLevels {
    /// Parses `uniform,10,5,1` (percentages of V*_0, each in (0, 100];
    /// `uniform` for the uniform-random Red's level); `origin` names the
    /// flag or key in errors.
    pub fn parse(text: &str, origin: &str) -> crate::Result<QualityLevels> {
        let mut levels = QualityLevels {
            uniform: false,
            fixed: Vec::new(),
        };
        for token in text.split(',').map(str::trim) {
            if token == "uniform" {
                levels.uniform = true;
                continue;
            }
            let pct: f64 = token.trim_end_matches('%').trim().parse().map_err(|_| {
                crate::Error::input(
                    origin,
                    format!(
                        "unknown quality level `{token}`: expected `uniform` or a percentage \
                         of V*_0 in (0, 100], e.g. uniform,10,5,1"
                    ),
                )
            })?;
            if !(pct > 0.0 && pct <= 100.0) {
                return Err(crate::Error::input(
                    origin,
                    format!("quality level {token} % is outside (0, 100]"),
                ));
            }
            levels.fixed.push(pct / 100.0);
        }
        if !levels.uniform && levels.fixed.is_empty() {
            return Err(crate::Error::input(origin, "expected at least one level"));
        }
        Ok(levels)
    }
}

/// The label of a fixed level: `10 %`, `0.5 %`.
fn level_label(q: f64) -> String {
    let pct = 100.0 * q;
    if (pct - pct.round()).abs() < 1e-9 {
        format!("{pct:.0} %")
    } else {
        format!("{pct} %")
    }
}

/// One checkpoint of a run: where training stood and how exploitable the
/// decision policy was there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Checkpoint {
    pub episode: f64,
    pub env_steps: f64,
    pub train_seconds: f64,
    pub train_cpu_seconds: f64,
    /// Exploitability in units of V*_0.
    pub exploitability: f64,
}

/// A run's checkpoints in episode order, from its curves (the whole-learner
/// metrics). Runs stored before the cost metrics existed have NaN there.
pub fn checkpoints(results: &Results, run: &RunRecord) -> Vec<Checkpoint> {
    let mut by_episode: BTreeMap<i64, Checkpoint> = BTreeMap::new();
    let vstar = run.exact_value_s0.abs().max(f64::MIN_POSITIVE);
    for c in results
        .curves
        .iter()
        .filter(|c| c.run_id == run.run_id && c.thread.is_none())
    {
        let e = by_episode.entry(c.episode).or_insert(Checkpoint {
            episode: c.episode as f64,
            env_steps: f64::NAN,
            train_seconds: f64::NAN,
            train_cpu_seconds: f64::NAN,
            exploitability: f64::NAN,
        });
        match c.metric.as_str() {
            metric::EXPLOITABILITY => e.exploitability = c.value / vstar,
            metric::ENV_STEPS => e.env_steps = c.value,
            metric::TRAIN_SECONDS => e.train_seconds = c.value,
            metric::TRAIN_CPU_SECONDS => e.train_cpu_seconds = c.value,
            _ => {}
        }
    }
    by_episode
        .into_values()
        .filter(|c| c.exploitability.is_finite())
        .collect()
}

/// The first checkpoint from which every later one has exploitability ≤
/// `level` (units of V*_0); None if the last one is above it.
pub fn time_to_quality(cps: &[Checkpoint], level: f64) -> Option<Checkpoint> {
    let mut first = None;
    for (i, c) in cps.iter().enumerate().rev() {
        if c.exploitability <= level {
            first = Some(i);
        } else {
            break;
        }
    }
    first.map(|i| cps[i])
}

/// The level a run stays at or below over the last third of its
/// checkpoints (at least the last one): its best sustained quality, and the
/// evidence of a plateau when it is far from 0.
pub fn best_sustained(cps: &[Checkpoint]) -> f64 {
    let tail = cps.len().div_ceil(3).max(1).min(cps.len());
    cps[cps.len() - tail..]
        .iter()
        .map(|c| c.exploitability)
        .fold(f64::NEG_INFINITY, f64::max)
}

/// Where the last third of a run's checkpoints starts and ends:
/// (exploitability at its first checkpoint, at the last). A plateau moves
/// little between the two; a curve still falling does not.
pub fn last_third_trend(cps: &[Checkpoint]) -> (f64, f64) {
    let tail = cps.len().div_ceil(3).max(1).min(cps.len());
    let part = &cps[cps.len() - tail..];
    match (part.first(), part.last()) {
        (Some(a), Some(b)) => (a.exploitability, b.exploitability),
        // A run stored without checkpoints has no trend.
        _ => (f64::NAN, f64::NAN),
    }
}

/// One cell of the table: every seed's time to a level, or why not.
#[derive(Debug, Clone, PartialEq)]
pub enum Cell {
    /// Every seed reached the level: the checkpoints where each did.
    Reached(Vec<Checkpoint>),
    /// `reached` of `runs` seeds did; `episodes` is the budget, `best` the
    /// worst seed's best sustained level, `trend` the mean over seeds of
    /// [`last_third_trend`].
    NotReached {
        reached: usize,
        runs: usize,
        episodes: f64,
        best: f64,
        trend: (f64, f64),
    },
}

/// The cell of `runs` (one size × learner) at `level`.
pub fn cell(results: &Results, runs: &[&RunRecord], level: f64) -> Cell {
    let mut hits = Vec::new();
    let mut best: f64 = f64::NEG_INFINITY;
    let mut episodes: f64 = 0.0;
    let mut with_curves = 0;
    let mut trend = (0.0, 0.0);
    for r in runs {
        let cps = checkpoints(results, r);
        if cps.is_empty() {
            continue;
        }
        with_curves += 1;
        let (from, to) = last_third_trend(&cps);
        trend.0 += from;
        trend.1 += to;
        episodes = episodes.max(cps.last().map_or(0.0, |c| c.episode));
        best = best.max(best_sustained(&cps));
        if let Some(c) = time_to_quality(&cps, level) {
            hits.push(c);
        }
    }
    if with_curves > 0 && hits.len() == with_curves {
        Cell::Reached(hits)
    } else {
        let n = with_curves.max(1) as f64;
        Cell::NotReached {
            reached: hits.len(),
            runs: with_curves,
            episodes,
            best,
            trend: (trend.0 / n, trend.1 / n),
        }
    }
}

/// The quality levels at `size`: the uniform-random Red's exploitability
/// there (from the `uniform` reference row, if the grid has one and
/// `wanted` asks for it), then the fixed levels.
pub fn levels(
    order: &[(&str, &str, &[&RunRecord])],
    size: &str,
    wanted: &QualityLevels,
) -> Vec<(String, f64)> {
    let uniform = order
        .iter()
        .find(|(s, k, _)| *s == size && *k == "uniform")
        .and_then(|(_, _, r)| r.first())
        .map(|r| r.exploitability / r.exact_value_s0.abs().max(f64::MIN_POSITIVE));
    let mut levels: Vec<(String, f64)> = Vec::new();
    if let Some(u) = uniform.filter(|_| wanted.uniform) {
        levels.push(("uniform".into(), u));
    }
    levels.extend(wanted.fixed.iter().map(|&q| (level_label(q), q)));
    levels
}

/// `IQM [lo, hi]` of one quantity over the seeds that reached a level.
fn iqm_text(values: &[f64], digits: usize, name: &str) -> String {
    if values.iter().any(|v| !v.is_finite()) {
        return "—".into();
    }
    let mut s = format!("{:.digits$}", iqm(values));
    if let Some((lo, hi)) = bootstrap_ci_of(&[values], name, iqm) {
        let _ = write!(s, " [{lo:.digits$}, {hi:.digits$}]");
    }
    s
}

/// The time-to-quality section and its CSV. `order` lists the (size,
/// learner key, runs) cells in display order.
pub fn section(
    md: &mut String,
    csvs: &mut Vec<(String, String)>,
    results: &Results,
    order: &[(&str, &str, &[&RunRecord])],
    wanted: &QualityLevels,
) {
    let _ = writeln!(md, "## Time to quality\n");
    let _ = writeln!(
        md,
        "Training cost until the decision policy's exploitability is at most q·V*₀ at a \
         checkpoint and at every later one (SPEC §4). IQM over seeds [95 % bootstrap interval \
         of the IQM, from 3 seeds]; a cell whose seeds did not all get there says how many \
         missed it in how many episodes, the level every seed stayed at or below over the \
         last third of its budget, and the mean exploitability at the start and at the end of \
         that third (the plateau evidence: a plateau moves little, a falling curve does not). q = uniform: the uniform-random Red's \
         exploitability at that size. Wall seconds of runs that shared the machine are noisier \
         than CPU seconds.\n"
    );
    let _ = writeln!(
        md,
        "| size | algorithm | q | runs | episodes | env steps | wall s | CPU s |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|");
    let mut rows = Vec::new();
    for &(size, key, runs) in order {
        for (label, level) in levels(order, size, wanted) {
            let name = format!("ttq/{size}/{key}/{label}");
            let row_start = vec![
                size.to_string(),
                key.to_string(),
                label.clone(),
                format!("{level}"),
                runs.len().to_string(),
            ];
            match cell(results, runs, level) {
                Cell::Reached(hits) => {
                    let col = |f: fn(&Checkpoint) -> f64| hits.iter().map(f).collect::<Vec<f64>>();
                    let (ep, st, wall, cpu) = (
                        col(|c| c.episode),
                        col(|c| c.env_steps),
                        col(|c| c.train_seconds),
                        col(|c| c.train_cpu_seconds),
                    );
                    let _ = writeln!(
                        md,
                        "| {size} | {} | {label} | {} | {} | {} | {} | {} |",
                        algorithm_label(key),
                        runs.len(),
                        iqm_text(&ep, 0, &format!("{name}/ep")),
                        iqm_text(&st, 0, &format!("{name}/steps")),
                        iqm_text(&wall, 2, &format!("{name}/wall")),
                        iqm_text(&cpu, 2, &format!("{name}/cpu")),
                    );
                    let mut row = row_start;
                    row.push("reached".into());
                    for v in [&ep, &st, &wall, &cpu] {
                        row.push(format!("{}", iqm(v)));
                    }
                    row.extend([String::new(), String::new(), String::new()]);
                    rows.push(row);
                }
                Cell::NotReached {
                    reached,
                    runs: n,
                    episodes,
                    best,
                    trend,
                } => {
                    let text = if episodes == 0.0 {
                        format!("reference row, not trained: {:.2} %", 100.0 * best)
                    } else {
                        format!(
                            "not reached in {episodes:.0} episodes by {}/{n} seeds (last third \
                             of the budget: ≤ {:.2} %, mean {:.2} % → {:.2} %)",
                            n - reached,
                            100.0 * best,
                            100.0 * trend.0,
                            100.0 * trend.1
                        )
                    };
                    let _ = writeln!(
                        md,
                        "| {size} | {} | {label} | {} | {text} | | | |",
                        algorithm_label(key),
                        runs.len()
                    );
                    let mut row = row_start;
                    row.push(format!("not reached by {}/{n}", n - reached));
                    row.extend([String::new(), String::new(), String::new(), String::new()]);
                    row.push(format!("{best}"));
                    row.push(format!("{}", trend.0));
                    row.push(format!("{}", trend.1));
                    rows.push(row);
                }
            }
        }
    }
    md.push('\n');
    csvs.push((
        "time_to_quality.csv".into(),
        super::select::csv(
            &[
                "size",
                "algorithm",
                "q_label",
                "q",
                "runs",
                "status",
                "episodes_iqm",
                "env_steps_iqm",
                "wall_seconds_iqm",
                "cpu_seconds_iqm",
                "best_sustained",
                "last_third_start_mean",
                "last_third_end_mean",
            ],
            &rows,
        ),
    ));
}

#[cfg(test)]
mod tests {
    use super::*;

    fn curve(expl: &[f64]) -> Vec<Checkpoint> {
        expl.iter()
            .enumerate()
            .map(|(i, &e)| Checkpoint {
                episode: (10 * (i + 1)) as f64,
                env_steps: (100 * (i + 1)) as f64,
                train_seconds: (i + 1) as f64,
                train_cpu_seconds: 2.0 * (i + 1) as f64,
                exploitability: e,
            })
            .collect()
    }

    #[test]
    fn quality_levels_parse_and_refuse() {
        assert_eq!(
            QualityLevels::parse("uniform,10,5,3,1", "--levels").unwrap(),
            QualityLevels::default()
        );
        let l = QualityLevels::parse(" 2.5 %, 50", "--levels").unwrap();
        assert!(!l.uniform);
        assert_eq!(l.fixed, vec![0.025, 0.5]);
        assert_eq!(level_label(0.025), "2.5 %");
        assert_eq!(level_label(0.1), "10 %");
        for bad in ["", "uniform,fast", "0", "-1", "101", "nan", "inf"] {
            let e = QualityLevels::parse(bad, "--levels x").unwrap_err();
            assert!(
                e.is_input() && e.to_string().contains("--levels x"),
                "{bad}: {e}"
            );
        }
    }

    #[test]
    fn sustained_not_touched_once() {
        // Touches 5 % at the second checkpoint, rises, then stays below from
        // the fourth on: time to 5 % is the fourth checkpoint.
        let c = curve(&[0.30, 0.04, 0.20, 0.05, 0.03, 0.02]);
        assert_eq!(time_to_quality(&c, 0.05).map(|c| c.episode), Some(40.0));
        assert_eq!(time_to_quality(&c, 0.01), None);
        assert_eq!(time_to_quality(&c, 0.30).map(|c| c.episode), Some(10.0));
        // Last third = the last two checkpoints: it stays at or below 3 %.
        assert_eq!(best_sustained(&c), 0.03);
        // Rising at the end: never sustained.
        let up = curve(&[0.01, 0.01, 0.02]);
        assert_eq!(time_to_quality(&up, 0.01), None);
        assert_eq!(best_sustained(&up), 0.02);
        // The last third of six checkpoints: from the fifth to the sixth.
        assert_eq!(last_third_trend(&c), (0.03, 0.02));
        assert_eq!(last_third_trend(&up), (0.02, 0.02));
    }
}
