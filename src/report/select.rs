//! Which stored runs a table or figure shows, and the CSV writer: shared by
//! the report's sections and the figures, so neither imports the other.

use crate::stats::{mean, std};
use crate::store::{Results, RunRecord};

/// True for a run at the default game parameters: an empty `axes` object,
/// or one that names only a replicate or the default physics.
pub fn is_default_axes(axes: &str) -> bool {
    let t: String = axes.chars().filter(|c| !c.is_whitespace()).collect();
    if t.is_empty() || t == "{}" {
        return true;
    }
    // A replicate changes only the run id: its runs are the default
    // setting's, repeated (the spread of their timings).
    serde_json::from_str::<serde_json::Map<String, serde_json::Value>>(&t).is_ok_and(|m| {
        m.iter()
            .all(|(k, v)| k == "replicate" || (k == "physics" && v.as_str() == Some("jsr")))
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

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// A CSV table with a header row (fields quoted where they need it).
pub fn csv(header: &[&str], rows: &[Vec<String>]) -> String {
    let mut out = header.join(",");
    out.push('\n');
    for r in rows {
        out.push_str(&r.iter().map(|f| csv_field(f)).collect::<Vec<_>>().join(","));
        out.push('\n');
    }
    out
}
