//! From a run's output to the store's records: the run id, the seven
//! tables of one run, and the run directory `uavcj run --out` writes.

use std::path::Path;

use crate::error::{Error, Result};
use crate::store::{
    CurveRecord, DecisionRecord, LearnerLpForm, DecisionRewardRecord, ForecastRecord, GIT_COMMIT, PolicyRecord,
    Results, RunIds, RunRecord, SCHEMA_VERSION, ThreadRecord, config_hash, cpu_cores, cpu_model,
    sanitize, write_run_files,
};

use super::{ResolvedRun, RunOutput, RunSummary};

/// The run id of `resolved`: `3v3__m2dqn-ds__seed1__<hash>`
/// (`3v3__m2ac__seed1__<hash>` for M2AC), with `extra` (readable extra-axis
/// coordinates such as `w_member0.1`) inserted before the hash.
pub fn run_id(resolved: &ResolvedRun, extra: &[String]) -> (String, String) {
    let hash = config_hash(&resolved.hash_text());
    let c = &resolved.config;
    let algo = match (resolved.lp_method(), resolved.lp_solver()) {
        (Some(_), Some(solver)) => format!("{}-{}", c.algorithm.as_str(), solver.as_str()),
        (Some(lp), None) => format!("{}-{}", c.algorithm.as_str(), lp.as_str()),
        (None, _) => c.algorithm.as_str().to_string(),
    };
    // An LP learner in the factored form (M2DQN's additive head) says so.
    let algo = if resolved.learner_lp_form() == LearnerLpForm::Factored {
        format!("{algo}-factored")
    } else {
        algo
    };
    let mut parts = vec![
        sanitize(resolved.game.name()),
        algo,
        format!("seed{}", c.seed),
    ];
    parts.extend(extra.iter().map(|e| sanitize(e)));
    parts.push(hash.clone());
    (parts.join("__"), hash)
}

fn opt(v: Option<usize>) -> Option<i64> {
    v.map(|x| x as i64)
}

/// A run's seven tables from its output and ids.
pub fn records(ids: &RunIds, resolved: &ResolvedRun, output: &RunOutput) -> Results {
    let id = &ids.run_id;
    Results {
        runs: vec![run_record(ids, resolved, &output.summary)],
        curves: output
            .curves
            .iter()
            .map(|c| CurveRecord {
                run_id: id.clone(),
                episode: c.episode as i64,
                thread: opt(c.thread),
                metric: c.metric.clone(),
                value: c.value,
            })
            .collect(),
        decisions: output
            .latencies_us
            .iter()
            .enumerate()
            .map(|(i, &latency_us)| DecisionRecord {
                run_id: id.clone(),
                sample: i as i64,
                latency_us,
            })
            .collect(),
        policy: output
            .policy
            .iter()
            .map(|c| PolicyRecord {
                run_id: id.clone(),
                thread: opt(c.thread),
                jammer: c.jammer as i64,
                target: c.target as i64,
                prob: c.prob,
            })
            .collect(),
        forecast: output
            .forecast
            .iter()
            .map(|r| ForecastRecord {
                run_id: id.clone(),
                thread: opt(r.thread),
                step: r.step as i64,
                forecast: r.forecast,
                actual_mean: r.actual_mean,
                actual_std: r.actual_std,
                exact: r.exact,
                episodes: r.episodes as i64,
            })
            .collect(),
        decision_rewards: output
            .decision_rewards
            .iter()
            .map(|r| DecisionRewardRecord {
                run_id: id.clone(),
                series: r.series.to_string(),
                thread: opt(r.thread),
                step: r.step as i64,
                reward: r.reward,
            })
            .collect(),
        threads: output
            .summary
            .thread_values_s0
            .iter()
            .zip(&output.summary.thread_br_values_s0)
            .enumerate()
            .map(|(n, (&critic_value_s0, &br_value_s0))| ThreadRecord {
                run_id: id.clone(),
                thread: n as i64,
                critic_value_s0,
                br_value_s0,
            })
            .collect(),
    }
}

/// The run's `runs` row: the summary's fields, the ids, the game's
/// parameters and the build and machine. The summary is taken apart field by
/// field (no `..`), so a field added to [`RunSummary`] does not compile until
/// it has its column here or is named as one the row leaves out.
fn run_record(ids: &RunIds, resolved: &ResolvedRun, summary: &RunSummary) -> RunRecord {
    let RunSummary {
        scenario,
        algorithm,
        lp_method,
        lp_solver,
        learner_lp_form,
        exact_lp_solver,
        lp_form,
        exact_seconds,
        seed,
        episodes,
        env_steps,
        train_seconds,
        value_estimate_s0,
        exact_value_s0,
        j_vs_mpe_blue,
        exploitability,
        blue_exploitability,
        nash_conv,
        train_cpu_seconds,
        worker_threads,
        concurrent_runs,
        decision_latency_mean_us,
        decision_latency_std_us,
        decision_latency_p50_us,
        decision_latency_p99_us,
        // Stored in the `threads` table.
        thread_values_s0: _,
        thread_br_values_s0: _,
        decided_thread_s0,
    } = summary.clone();
    let p = resolved.game.params();
    RunRecord {
        run_id: ids.run_id.clone(),
        grid: ids.grid.clone(),
        scenario,
        algorithm: algorithm.as_str().into(),
        lp_method,
        lp_solver,
        learner_lp_form,
        exact_lp_solver,
        lp_form,
        exact_seconds: Some(exact_seconds),
        seed: seed as i64,
        episodes: episodes as i64,
        env_steps: env_steps as i64,
        train_seconds,
        decision_latency_mean_us,
        decision_latency_std_us,
        decision_latency_p50_us,
        decision_latency_p99_us,
        value_estimate_s0,
        exact_value_s0,
        j_vs_mpe_blue,
        exploitability,
        blue_exploitability,
        nash_conv,
        train_cpu_seconds,
        worker_threads: Some(worker_threads as i64),
        concurrent_runs: Some(concurrent_runs as i64),
        decided_thread_s0: opt(decided_thread_s0),
        speed_mps: p.speed_mps,
        step_s: p.step_s,
        power_ratio: p.power_ratio,
        alpha: p.alpha,
        w_head: p.w_head,
        w_member: p.w_member,
        switch_cost: p.switch_cost,
        gamma: p.gamma,
        initial_head: p.initial_head as i64,
        physics: p.physics.as_str().into(),
        jsr_threshold: p.jsr_threshold,
        snr_1km: p.snr_1km,
        axes: ids.axes.clone(),
        config_hash: ids.config_hash.clone(),
        git_commit: GIT_COMMIT.into(),
        crate_version: env!("CARGO_PKG_VERSION").into(),
        cpu_model: cpu_model(),
        cpu_cores: cpu_cores(),
        schema_version: SCHEMA_VERSION,
    }
}

/// Writes one run (`uavcj run --out DIR`) as a run directory: its id has
/// no extra coordinates and its grid is "run".
pub fn write_run(dir: &Path, resolved: &ResolvedRun, output: &RunOutput) -> Result<()> {
    let (run_id, config_hash) = run_id(resolved, &[]);
    let ids = RunIds {
        run_id,
        grid: "run".into(),
        axes: "{}".into(),
        config_hash,
    };
    write_run_files(
        dir,
        &resolved.resolved_toml(),
        &records(&ids, resolved, output),
    )
}

/// `--out DIR` of `uavcj run` must be new, empty or a file-free directory
/// unless `force`: checked before training, so nothing is overwritten or
/// mixed silently.
pub fn check_out_dir(dir: &Path, force: bool) -> Result<()> {
    crate::fsio::check_output_dir("--out", dir)?;
    let origin = format!("--out {}", dir.display());
    match std::fs::metadata(dir) {
        Err(_) => Ok(()),
        Ok(m) if !m.is_dir() => Err(Error::input(origin, "exists and is not a directory")),
        Ok(_) => {
            let entries = std::fs::read_dir(dir)
                .map_err(|e| Error::input(&origin, format!("cannot be read: {e}")))?;
            if entries.count() > 0 && !force {
                return Err(Error::input(
                    origin,
                    "is not empty; choose a new directory, or pass --force to replace the run \
                     files in it",
                ));
            }
            Ok(())
        }
    }
}
