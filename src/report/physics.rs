//! Other physics (SPEC §1.10): do the findings survive a threshold or a
//! rate model, or another path-loss exponent? A section of the report
//! whenever the results hold two or more physics variants (a physics with
//! its `alpha`); `physics.csv` holds every cell.
//!
//! Four findings side by side per variant and scenario, each with its 95 %
//! bootstrap interval over seeds: M2AC's exploitability against the
//! uniform-random Red's; the learner fastest to 1 % of V*_0 (sustained, IQM
//! of training CPU seconds); the least exploitable LP-free learner; decision
//! time (median per call) of M2AC against the LP learners.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use super::quality::{Cell, cell};
use super::scale::{exploitability_pct, sizes};
use super::select::csv;
use super::{algorithm_key, algorithm_label, is_reference_row, key_rank};
use crate::stats::{bootstrap_ci, bootstrap_ci_of, iqm, mean};
use crate::store::{Results, RunRecord};

/// The grid axes a physics comparison may vary; a run with any other
/// non-default axis (a sensitivity row) is not part of it.
const PHYSICS_AXES: [&str; 4] = ["physics", "alpha", "replicate", "lp_form"];

/// A physics and its path-loss exponent.
#[derive(Debug, Clone, PartialEq)]
pub struct Variant {
    pub physics: String,
    pub alpha: f64,
}

impl Variant {
    fn of(r: &RunRecord) -> Variant {
        Variant {
            physics: r.physics.clone(),
            alpha: r.alpha,
        }
    }

    /// `jsr`, `outage`, `jsr, α = 3`: the exponent only where it is not 2.
    pub fn label(&self) -> String {
        if self.alpha == 2.0 {
            self.physics.clone()
        } else {
            format!("{}, α = {}", self.physics, self.alpha)
        }
    }

    fn rank(&self) -> (bool, usize, u64) {
        let p = ["jsr", "outage", "rate"]
            .iter()
            .position(|x| *x == self.physics)
            .unwrap_or(3);
        (self.alpha != 2.0, p, self.alpha.to_bits())
    }
}

fn in_comparison(r: &RunRecord) -> bool {
    let axes: BTreeMap<String, serde_json::Value> =
        serde_json::from_str(&r.axes).unwrap_or_default();
    axes.keys().all(|k| PHYSICS_AXES.contains(&k.as_str()))
}

/// The physics variants of the results, `jsr` first, other exponents last.
pub fn variants(results: &Results) -> Vec<Variant> {
    let mut v: Vec<Variant> = Vec::new();
    for r in results.runs.iter().filter(|r| in_comparison(r)) {
        let x = Variant::of(r);
        if !v.contains(&x) {
            v.push(x);
        }
    }
    v.sort_by_key(Variant::rank);
    v
}

/// Whether the results compare physics (module doc).
pub fn applies(results: &Results) -> bool {
    variants(results).len() >= 2
}

/// The runs of one learner key at one variant and scenario.
pub fn runs_of<'a>(
    results: &'a Results,
    variant: &Variant,
    scenario: &str,
    key: &str,
) -> Vec<&'a RunRecord> {
    results
        .runs
        .iter()
        .filter(|r| {
            in_comparison(r)
                && r.scenario == scenario
                && Variant::of(r) == *variant
                && algorithm_key(r) == key
        })
        .collect()
}

/// A mean over seeds with its 95 % bootstrap interval (None below three
/// seeds).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    pub value: f64,
    pub ci: Option<(f64, f64)>,
}

impl Estimate {
    fn mean_of(values: &[f64], name: &str) -> Option<Estimate> {
        (!values.is_empty()).then(|| Estimate {
            value: mean(values),
            ci: bootstrap_ci(&[values], name),
        })
    }

    fn iqm_of(values: &[f64], name: &str) -> Option<Estimate> {
        (!values.is_empty()).then(|| Estimate {
            value: iqm(values),
            ci: bootstrap_ci_of(&[values], name, iqm),
        })
    }

    fn text(&self, digits: usize) -> String {
        let mut s = format!("{:.digits$}", self.value);
        if let Some((lo, hi)) = self.ci {
            let _ = write!(s, " [{lo:.digits$}, {hi:.digits$}]");
        }
        s
    }
}

/// One learner at one variant and scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct LearnerCell {
    /// The report key (`maql-native`) and its label (`MAQL-native`).
    pub key: String,
    pub label: String,
    pub runs: usize,
    pub uses_lp: bool,
    /// Exploitability, % of V*_0.
    pub exploitability_pct: Option<Estimate>,
    /// IQM training CPU seconds to 1 % where every seed sustained it.
    pub cpu_to_1pct: Option<Estimate>,
    /// Median decision time per call, µs.
    pub decision_p50_us: Option<Estimate>,
}

/// Every learner's cell at one variant and scenario.
pub fn learner_cells(results: &Results, variant: &Variant, scenario: &str) -> Vec<LearnerCell> {
    let name =
        |what: &str, key: &str| format!("physics/{}/{scenario}/{key}/{what}", variant.label());
    learner_keys(results)
        .into_iter()
        .filter_map(|key| {
            let runs = runs_of(results, variant, scenario, &key);
            let first = runs.first()?;
            let cpu_to_1pct = match cell(results, &runs, 0.01) {
                Cell::Reached(hits) => {
                    let cpu: Vec<f64> = hits.iter().map(|c| c.train_cpu_seconds).collect();
                    Estimate::iqm_of(&cpu, &name("cpu_to_1pct", &key))
                        .filter(|e| e.value.is_finite())
                }
                Cell::NotReached { .. } => None,
            };
            let p50: Vec<f64> = runs.iter().map(|r| r.decision_latency_p50_us).collect();
            Some(LearnerCell {
                label: algorithm_label(&key),
                key: key.clone(),
                runs: runs.len(),
                uses_lp: first.lp_method != "none",
                exploitability_pct: Estimate::mean_of(
                    &exploitability_pct(&runs),
                    &name("exploitability", &key),
                ),
                cpu_to_1pct,
                decision_p50_us: Estimate::mean_of(&p50, &name("decision_p50", &key)),
            })
        })
        .collect()
}

/// The four findings at one variant and scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Findings {
    /// The uniform-random Red's exploitability, % of V*_0.
    pub uniform_pct: Option<f64>,
    /// M2AC's exploitability, % of V*_0.
    pub m2ac_pct: Option<Estimate>,
    /// The learner fastest to 1 % (every seed sustained), IQM CPU seconds.
    pub fastest_to_1pct: Option<(String, Estimate)>,
    /// Learners that ran here but did not reach 1 % on every seed.
    pub not_reaching: Vec<String>,
    /// The least exploitable learner without an LP, % of V*_0.
    pub best_lp_free: Option<(String, Estimate)>,
    /// Median decision time per call, µs: M2AC's and each LP learner's.
    pub decision_us: Vec<(String, Estimate)>,
}

/// The learner keys present, in [`algorithm_keys`](super::algorithm_keys)
/// order (no references).
fn learner_keys(results: &Results) -> Vec<String> {
    let mut keys: Vec<String> = results
        .runs
        .iter()
        .filter(|r| in_comparison(r) && !is_reference_row(r))
        .map(|r| algorithm_key(r))
        .collect();
    keys.sort_by_key(|k| key_rank(k));
    keys.dedup();
    keys
}

/// The findings at one cell (module doc), from its [`learner_cells`].
pub fn findings(
    results: &Results,
    variant: &Variant,
    scenario: &str,
    cells: &[LearnerCell],
) -> Findings {
    let uniform_pct = runs_of(results, variant, scenario, "uniform")
        .first()
        .map(|r| exploitability_pct(&[r])[0]);
    let min_by = |pick: &dyn Fn(&LearnerCell) -> Option<Estimate>, lp_free: bool| {
        cells
            .iter()
            .filter(|c| !lp_free || !c.uses_lp)
            .filter_map(|c| pick(c).map(|e| (c.label.clone(), e)))
            .min_by(|a, b| a.1.value.total_cmp(&b.1.value))
    };
    Findings {
        uniform_pct,
        m2ac_pct: cells
            .iter()
            .find(|c| c.label == "M2AC")
            .and_then(|c| c.exploitability_pct),
        fastest_to_1pct: min_by(&|c| c.cpu_to_1pct, false),
        not_reaching: cells
            .iter()
            .filter(|c| c.cpu_to_1pct.is_none())
            .map(|c| c.label.clone())
            .collect(),
        best_lp_free: min_by(&|c| c.exploitability_pct, true),
        decision_us: cells
            .iter()
            .filter(|c| c.uses_lp || c.label == "M2AC")
            .filter_map(|c| c.decision_p50_us.map(|e| (c.label.clone(), e)))
            .collect(),
    }
}

/// The scenarios of a physics comparison, in size order.
pub fn scenarios(results: &Results) -> Vec<String> {
    sizes(results)
        .into_iter()
        .map(|(s, _)| s)
        .filter(|s| {
            results
                .runs
                .iter()
                .any(|r| in_comparison(r) && r.scenario == *s)
        })
        .collect()
}

/// The section and `physics.csv`, `physics_learners.csv` (nothing unless
/// [`applies`]).
pub fn section(md: &mut String, csvs: &mut Vec<(String, String)>, results: &Results) {
    if !applies(results) {
        return;
    }
    let variants = variants(results);
    let scenarios = scenarios(results);
    // Each cell's learners are summarised (bootstrap included) once, for
    // the tables and for the CSVs.
    let per_cell: Vec<(&Variant, &String, Vec<LearnerCell>)> = variants
        .iter()
        .flat_map(|v| scenarios.iter().map(move |s| (v, s)))
        .map(|(v, s)| (v, s, learner_cells(results, v, s)))
        .collect();
    let cells: Vec<(&Variant, &String, Findings)> = per_cell
        .iter()
        .map(|(v, s, lc)| (*v, *s, findings(results, v, s, lc)))
        .collect();
    let _ = writeln!(
        md,
        "## Other physics: do the findings survive?\n\n\
         The same rows under each reward model (SPEC §1.10: `jsr` is additive over jammers, \
         `outage` a threshold, `rate` the Shannon rate denied) and path-loss exponent, each \
         judged exactly in the joint form. Means over seeds with the 95 % bootstrap interval \
         in brackets; time to 1 % is sustained (every later checkpoint at or below 1 % of \
         V*_0), the IQM of training CPU seconds over seeds, for learners whose every seed \
         reached it; `—`: no such run.\n"
    );
    findings_tables(md, &variants, &scenarios, &cells);
    csvs.push(("physics.csv".into(), findings_csv(&cells)));
    csvs.push(("physics_learners.csv".into(), learners_csv(&per_cell)));
}

/// `Option<f64>` as a CSV cell (empty for None).
fn opt(v: Option<f64>) -> String {
    v.map_or(String::new(), |x| format!("{x}"))
}

/// The four tables of findings: one row per physics variant, one column
/// per scenario.
fn findings_tables(
    md: &mut String,
    variants: &[Variant],
    scenarios: &[String],
    cells: &[(&Variant, &String, Findings)],
) {
    let table = |md: &mut String, title: &str, f: &dyn Fn(&Findings) -> String| {
        let _ = writeln!(md, "**{title}**\n");
        let _ = writeln!(md, "| physics | {} |", scenarios.join(" | "));
        let _ = writeln!(md, "|---|{}", "---|".repeat(scenarios.len()));
        for v in variants {
            let row: Vec<String> = scenarios
                .iter()
                .map(|s| {
                    cells
                        .iter()
                        .find(|(cv, cs, _)| *cv == v && *cs == s)
                        .map_or("—".into(), |(_, _, x)| f(x))
                })
                .collect();
            let _ = writeln!(md, "| {} | {} |", v.label(), row.join(" | "));
        }
        md.push('\n');
    };
    table(
        md,
        "M2AC's exploitability, % of V*_0 (uniform-random Red's after the slash)",
        &|x| match (x.m2ac_pct, x.uniform_pct) {
            (Some(m), Some(u)) => format!("{} / {u:.2}", m.text(2)),
            (Some(m), None) => m.text(2),
            _ => "—".into(),
        },
    );
    table(
        md,
        "Fastest learner to 1 % of V*_0 (IQM training CPU seconds)",
        &|x| match &x.fastest_to_1pct {
            Some((who, e)) => format!("{who} {}", e.text(2)),
            None if !x.not_reaching.is_empty() => "none reached 1 %".into(),
            None => "—".into(),
        },
    );
    table(
        md,
        "Least exploitable LP-free learner, % of V*_0",
        &|x| match &x.best_lp_free {
            Some((who, e)) => format!("{who} {}", e.text(3)),
            None => "—".into(),
        },
    );
    table(
        md,
        "Median decision time per call, µs (M2AC, then the LP learners)",
        &|x| {
            if x.decision_us.is_empty() {
                return "—".into();
            }
            x.decision_us
                .iter()
                .map(|(who, e)| format!("{who} {}", e.text(1)))
                .collect::<Vec<_>>()
                .join("; ")
        },
    );
}

/// `physics.csv`: one row per physics variant and scenario, its findings.
fn findings_csv(cells: &[(&Variant, &String, Findings)]) -> String {
    let rows: Vec<Vec<String>> = cells
        .iter()
        .map(|(v, s, x)| {
            let est = |e: Option<&Estimate>| {
                vec![
                    opt(e.map(|e| e.value)),
                    opt(e.and_then(|e| e.ci).map(|c| c.0)),
                    opt(e.and_then(|e| e.ci).map(|c| c.1)),
                ]
            };
            let mut row = vec![
                v.physics.clone(),
                format!("{}", v.alpha),
                (*s).clone(),
                opt(x.uniform_pct),
            ];
            row.extend(est(x.m2ac_pct.as_ref()));
            row.push(
                x.fastest_to_1pct
                    .as_ref()
                    .map_or(String::new(), |f| f.0.clone()),
            );
            row.extend(est(x.fastest_to_1pct.as_ref().map(|f| &f.1)));
            row.push(
                x.best_lp_free
                    .as_ref()
                    .map_or(String::new(), |f| f.0.clone()),
            );
            row.extend(est(x.best_lp_free.as_ref().map(|f| &f.1)));
            row
        })
        .collect();
    csv(
        &[
            "physics",
            "alpha",
            "scenario",
            "uniform_exploitability_pct",
            "m2ac_exploitability_pct_mean",
            "m2ac_exploitability_pct_lo",
            "m2ac_exploitability_pct_hi",
            "fastest_to_1pct",
            "fastest_cpu_seconds_iqm",
            "fastest_cpu_seconds_lo",
            "fastest_cpu_seconds_hi",
            "best_lp_free",
            "best_lp_free_pct_mean",
            "best_lp_free_pct_lo",
            "best_lp_free_pct_hi",
        ],
        &rows,
    )
}

/// `physics_learners.csv`: one row per physics variant, scenario and
/// learner, the estimates behind the findings.
fn learners_csv(per_cell: &[(&Variant, &String, Vec<LearnerCell>)]) -> String {
    let mut rows = Vec::new();
    for (v, s, lc) in per_cell {
        for c in lc.iter().cloned() {
            let mut row = vec![
                v.physics.clone(),
                format!("{}", v.alpha),
                (*s).clone(),
                c.label,
            ];
            row.push(c.runs.to_string());
            for e in [c.exploitability_pct, c.cpu_to_1pct, c.decision_p50_us] {
                row.extend([
                    opt(e.map(|e| e.value)),
                    opt(e.and_then(|e| e.ci).map(|c| c.0)),
                    opt(e.and_then(|e| e.ci).map(|c| c.1)),
                ]);
            }
            rows.push(row);
        }
    }
    csv(
        &[
            "physics",
            "alpha",
            "scenario",
            "learner",
            "runs",
            "exploitability_pct_mean",
            "exploitability_pct_lo",
            "exploitability_pct_hi",
            "cpu_seconds_to_1pct_iqm",
            "cpu_seconds_to_1pct_lo",
            "cpu_seconds_to_1pct_hi",
            "decision_p50_us_mean",
            "decision_p50_us_lo",
            "decision_p50_us_hi",
        ],
        &rows,
    )
}
