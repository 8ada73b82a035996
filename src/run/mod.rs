//! One run, end to end (SPEC §4): solve the exact equilibrium, train the
//! configured learner, judge it exactly, time its decisions, and collect
//! what the store keeps. The caller (the `run` command or the sweep)
//! decides where it goes.
//!
//! - [`config`]: the run config, overrides, resolution into a checked run;
//! - [`artifacts`]: the data behind the paper's figures (latency samples,
//!   heatmap, forecast, decision returns), computed from the learner's views;
//! - [`record`]: the run id and the store's records of one run.
//!
//! **Evaluation is exact.** "Evaluation return" is J(greedy Red of the view,
//! Blue of the view) from s_0 by exact backward recursion (SPEC §1.6), not a
//! noisy rollout; exploitability and J against the equilibrium Blue likewise.
//! Evaluation time is excluded from the training time (SPEC §4).

pub mod artifacts;
pub mod config;
pub mod record;

use std::sync::Mutex;

use serde::Serialize;

use crate::error::Result;
use crate::learn::{Algorithm, Learner, Observer, Referee, TrainContext};
use crate::referee;
use crate::referee::joint::PolicyTable;
use crate::stats;
use crate::store::{LearnerLpForm, Series};

pub use artifacts::{DecisionReward, ForecastRow, PolicyCell};
pub use config::{EvalConfig, ResolvedRun, RunConfig};

/// One recorded curve point.
#[derive(Debug, Clone, PartialEq)]
pub struct CurvePoint {
    pub episode: usize,
    pub thread: Option<usize>,
    pub metric: String,
    pub value: f64,
}

/// An observer that keeps every point and forwards progress to another.
pub struct Recorder<'a> {
    points: Mutex<Vec<CurvePoint>>,
    forward: &'a dyn Observer,
}

impl<'a> Recorder<'a> {
    pub fn new(forward: &'a dyn Observer) -> Self {
        Recorder {
            points: Mutex::new(Vec::new()),
            forward,
        }
    }
    /// The points in a canonical order (metric, thread, episode).
    pub fn into_points(self) -> Vec<CurvePoint> {
        let mut p = self.points.into_inner().unwrap_or_else(|e| e.into_inner());
        p.sort_by(|a, b| (&a.metric, a.thread, a.episode).cmp(&(&b.metric, b.thread, b.episode)));
        p
    }
}

impl Observer for Recorder<'_> {
    fn record(&self, episode: usize, thread: Option<usize>, metric: &str, value: f64) {
        self.points
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push(CurvePoint {
                episode,
                thread,
                metric: metric.to_string(),
                value,
            });
        self.forward.record(episode, thread, metric, value);
    }
    fn advance(&self, episodes: usize) {
        self.forward.advance(episodes);
    }
    fn set_total(&self, episodes: usize) {
        self.forward.set_total(episodes);
    }
}

/// The one-row summary of a run (the `runs` table and `uavcj run --json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunSummary {
    pub scenario: String,
    pub algorithm: Algorithm,
    /// "ds"/"ipm" for the LP learners, "none" for M2AC.
    pub lp_method: String,
    /// The LP backend the learner ran ("none" for M2AC).
    pub lp_solver: String,
    /// The form of the learner's LPs ("none" for M2AC).
    pub learner_lp_form: LearnerLpForm,
    /// The LP backend of the exact ground truth.
    pub exact_lp_solver: String,
    /// The exact referee's LP form ("factored", "joint" or "partition").
    pub lp_form: String,
    /// Wall seconds of the exact referee's solve.
    pub exact_seconds: f64,
    pub seed: u64,
    /// Training episodes (M2AC: per thread).
    pub episodes: usize,
    /// Environment steps taken in training (all threads).
    pub env_steps: u64,
    pub train_seconds: f64,
    pub value_estimate_s0: f64,
    /// V*_0(s_0).
    pub exact_value_s0: f64,
    pub j_vs_mpe_blue: f64,
    pub exploitability: f64,
    /// Exploitability of the learner's Blue policy (None without one).
    pub blue_exploitability: Option<f64>,
    /// Red plus Blue exploitability (None without a Blue policy).
    pub nash_conv: Option<f64>,
    /// Training CPU seconds over every thread of the run.
    pub train_cpu_seconds: f64,
    /// Threads the learner trained on at once: its own threads (M2AC: N),
    /// capped by the thread pool it ran in.
    pub worker_threads: usize,
    /// The most runs this process had in flight at once while this run ran
    /// (1: alone; a sweep with `--jobs 2` records up to 2). Other processes
    /// on the machine are not counted.
    pub concurrent_runs: usize,
    pub decision_latency_mean_us: f64,
    pub decision_latency_std_us: f64,
    pub decision_latency_p50_us: f64,
    pub decision_latency_p99_us: f64,
    /// M2AC: each thread's critic at s_0; empty otherwise.
    pub thread_values_s0: Vec<f64>,
    /// M2AC: exact value at s_0 of Red's best response to constant Blue n.
    pub thread_br_values_s0: Vec<f64>,
    /// M2AC: the thread the decision rule picks at s_0.
    pub decided_thread_s0: Option<usize>,
}

impl RunSummary {
    /// The summary with its wall-clock fields zeroed: what must be identical
    /// between two runs of the same config and seed (SPEC: timings aside).
    pub fn without_timings(&self) -> RunSummary {
        RunSummary {
            train_seconds: 0.0,
            train_cpu_seconds: 0.0,
            exact_seconds: 0.0,
            decision_latency_mean_us: 0.0,
            decision_latency_std_us: 0.0,
            decision_latency_p50_us: 0.0,
            decision_latency_p99_us: 0.0,
            worker_threads: 0,
            concurrent_runs: 0,
            ..self.clone()
        }
    }
}

/// Everything one run produces.
#[derive(Debug, Clone)]
pub struct RunOutput {
    pub summary: RunSummary,
    pub curves: Vec<CurvePoint>,
    /// Every decision-latency sample, microseconds, sorted.
    pub latencies_us: Vec<f64>,
    pub policy: Vec<PolicyCell>,
    pub forecast: Vec<ForecastRow>,
    pub decision_rewards: Vec<DecisionReward>,
}

impl RunOutput {
    /// The summary as one JSON object (what `uavcj run --json` prints).
    pub fn summary_json(&self) -> String {
        serde_json::to_string_pretty(&self.summary).expect("a run summary serialises")
    }

    /// The curve points without the wall-clock metrics: what must be
    /// identical between two runs of the same config and seed.
    pub fn curves_without_timings(&self) -> Vec<CurvePoint> {
        self.curves
            .iter()
            .filter(|p| !crate::store::metric::TIMINGS.contains(&p.metric.as_str()))
            .cloned()
            .collect()
    }
}

/// Trains, evaluates and collects one run. `observer` sees every curve
/// point and the progress as they happen.
pub fn run(resolved: &ResolvedRun, observer: &dyn Observer) -> Result<RunOutput> {
    run_with(resolved, observer, |ctx| {
        resolved.config.learner().train(ctx)
    })
}

/// [`run`] with any training function in place of the configured learner
/// (tests drive the pipeline with a learner whose answers are known).
pub fn run_with(
    resolved: &ResolvedRun,
    observer: &dyn Observer,
    train: impl FnOnce(&mut TrainContext) -> Result<Box<dyn Learner>>,
) -> Result<RunOutput> {
    let game = &resolved.game;
    let c = &resolved.config;
    let backend = resolved.learner_backend();
    let solve_start = std::time::Instant::now();
    let eq = Referee::solve(game, resolved.referee_form())?;
    let exact_seconds = solve_start.elapsed().as_secs_f64();
    let recorder = Recorder::new(observer);
    let mut ctx = TrainContext::new(
        game,
        &eq,
        backend,
        c.seed,
        c.exploring_starts,
        &recorder,
        c.eval.checkpoints,
    );
    let mut learner = train(&mut ctx)?;
    let (train_time, env_steps) = (ctx.train_time(), ctx.env_steps());
    let train_cpu_seconds = ctx.train_cpu_seconds();
    let learner = learner.as_mut();
    let s0 = game.initial_state();

    let judged = crate::learn::judge::judge(game, &eq, learner)?;
    let mut latencies_us = artifacts::measure_latency(game, &eq, learner, c)?;
    latencies_us.sort_by(f64::total_cmp);
    let latency = stats::Summary::of_sorted(&latencies_us);

    let mut thread_values_s0 = Vec::new();
    let mut thread_br_values_s0 = Vec::new();
    let mut decided_thread_s0 = None;
    // Learners with one view per Blue action (M2AC's threads).
    if learner.view_thread(0).is_some() {
        for k in 0..learner.views() {
            thread_values_s0.push(learner.view(k, s0)?.value);
            let n = learner.view_thread(k).unwrap_or(k);
            let blue = PolicyTable::blue_pure(game, |_| n)?;
            let br = referee::red_best_response_values(game, eq.form(), &blue)?;
            thread_br_values_s0.push(br[[s0.t, s0.head]]);
        }
        decided_thread_s0 = learner.decision(s0)?.view.into();
    }

    let policy = artifacts::heatmap(game, learner)?;
    let forecast = artifacts::forecast(game, learner, c)?;
    let decision_rewards = artifacts::decision_rewards(game, &eq, learner, &judged.decision_table)?;

    let learner_lp_form = resolved.learner_lp_form();
    // An exploitability is ≥ 0; the exact equilibrium's comes out as a
    // rounding residue such as −1.8e−15, stored and printed as 0.
    let v0 = eq.value(s0);
    let exploitability = rounding_to_zero(judged.exploitability, v0);
    let blue_exploitability = judged.blue_exploitability.map(|b| rounding_to_zero(b, v0));
    let summary = RunSummary {
        scenario: game.name().to_string(),
        algorithm: c.algorithm,
        lp_method: resolved
            .lp_method()
            .map_or("none".into(), |m| m.as_str().into()),
        lp_solver: match learner_lp_form {
            // The factored form's restricted games pick their own solver.
            LearnerLpForm::Factored => {
                crate::referee::factored::restricted_solver(game, backend).into()
            }
            LearnerLpForm::Joint => backend.name().into(),
            LearnerLpForm::None => "none".into(),
        },
        learner_lp_form,
        exact_lp_solver: eq.lp_solver.into(),
        lp_form: eq.form().as_str().into(),
        exact_seconds,
        seed: c.seed,
        episodes: resolved.episodes(),
        env_steps,
        train_seconds: train_time.as_secs_f64(),
        value_estimate_s0: judged.value_estimate_s0,
        exact_value_s0: eq.value(s0),
        j_vs_mpe_blue: judged.j_vs_mpe_blue,
        exploitability,
        blue_exploitability,
        nash_conv: blue_exploitability.map(|b| b + exploitability),
        train_cpu_seconds,
        worker_threads: c.learner().threads(game).min(rayon::current_num_threads()),
        concurrent_runs: 1,
        decision_latency_mean_us: latency.mean,
        decision_latency_std_us: latency.std,
        decision_latency_p50_us: latency.p50,
        decision_latency_p99_us: latency.p99,
        thread_values_s0,
        thread_br_values_s0,
        decided_thread_s0,
    };
    Ok(RunOutput {
        summary,
        curves: recorder.into_points(),
        latencies_us,
        policy,
        forecast,
        decision_rewards,
    })
}

/// `x` if it is not a negative rounding residue of a quantity of `scale`;
/// else 0. A larger negative stays visible: it would be a fault.
fn rounding_to_zero(x: f64, scale: f64) -> f64 {
    if x < 0.0 && x > -1e-9 * scale.abs().max(1.0) {
        0.0
    } else {
        x
    }
}

/// The series name of view `thread` in the decision-return table.
pub(crate) fn view_series(thread: Option<usize>) -> Series {
    match thread {
        Some(n) => Series::Thread(n),
        None => Series::LpPolicy,
    }
}
