//! The data behind the paper's figures, computed from a trained learner's
//! views (SPEC §4): decision-latency samples (Fig. 9), per-jammer target
//! marginals at s_0 (Fig. 4), critic forecast against sampled returns
//! (Fig. 6), and exact expected per-step rewards (Figs. 7–8).

use std::time::Instant;

use crate::error::Result;
use crate::game::Game;
use crate::learn::{Learner, RedTable, Referee};
use crate::referee;
use crate::rng::{rng_stream, sample_index};
use crate::store::Series;

use super::RunConfig;

/// One heatmap cell (paper Fig. 4): P(jammer i targets Blue node j) at s_0
/// in view `thread` (M2AC thread n; None for an LP learner's strategy).
#[derive(Debug, Clone, PartialEq)]
pub struct PolicyCell {
    pub thread: Option<usize>,
    pub jammer: usize,
    pub target: usize,
    pub prob: f64,
}

/// One step of the forecast figure (paper Fig. 6) for one view.
#[derive(Debug, Clone, PartialEq)]
pub struct ForecastRow {
    pub thread: Option<usize>,
    pub step: usize,
    /// Mean over the sampled episodes of the view's prediction at s_t.
    pub forecast: f64,
    /// Mean and std over the episodes of the sampled discounted return-to-go.
    pub actual_mean: f64,
    pub actual_std: f64,
    /// Mean over the episodes of the exact expected return-to-go at s_t.
    pub exact: f64,
    pub episodes: usize,
}

/// One step's expected reward (paper Figs. 7–8) of one series.
#[derive(Debug, Clone, PartialEq)]
pub struct DecisionReward {
    pub series: Series,
    pub thread: Option<usize>,
    pub step: usize,
    pub reward: f64,
}

/// Decision latency (SPEC §4): every decision of `latency_episodes`
/// evaluation episodes from s_0 after one warm-up episode; Blue plays its
/// equilibrium strategy (sampled), so the states are those of real play.
pub fn measure_latency(
    game: &Game,
    eq: &Referee,
    learner: &mut dyn Learner,
    c: &RunConfig,
) -> Result<Vec<f64>> {
    let mut rng = rng_stream(c.seed, "latency");
    let mut samples = Vec::with_capacity(c.eval.latency_episodes * game.steps());
    let mut targets = vec![0; game.red_count()];
    for episode in 0..=c.eval.latency_episodes {
        let mut s = game.initial_state();
        while s.t < game.steps() {
            let start = Instant::now();
            learner.decide(s, &mut rng, &mut targets)?;
            let elapsed = start.elapsed();
            if episode > 0 {
                samples.push(elapsed.as_secs_f64() * 1e6);
            }
            let b = sample_index(eq.blue.at(s), &mut rng);
            s = game.step_targets(s, &targets, b).next;
        }
    }
    Ok(samples)
}

/// Per view: each jammer's target marginals at s_0 (paper Fig. 4).
pub fn heatmap(game: &Game, learner: &mut dyn Learner) -> Result<Vec<PolicyCell>> {
    let s0 = game.initial_state();
    let (m, n) = (game.red_count(), game.blue_count());
    let mut cells = Vec::new();
    for k in 0..learner.views() {
        let thread = learner.view_thread(k);
        let marg = learner.view(k, s0)?.red.marginals(game);
        for i in 0..m {
            for j in 0..n {
                cells.push(PolicyCell {
                    thread,
                    jammer: i,
                    target: j,
                    prob: marg[i * n + j],
                });
            }
        }
    }
    Ok(cells)
}

/// Per view: forecast vs actual discounted return-to-go along sampled
/// episodes from s_0 (paper Fig. 6).
pub fn forecast(game: &Game, learner: &mut dyn Learner, c: &RunConfig) -> Result<Vec<ForecastRow>> {
    let steps = game.steps();
    let episodes = c.eval.forecast_episodes;
    let mut rows = Vec::new();
    for k in 0..learner.views() {
        let thread = learner.view_thread(k);
        let (red, blue) = crate::learn::judge::view_tables(game, learner, k)?;
        let exact_j = referee::evaluate(game, &red, &blue)?;
        let mut targets = vec![0; game.red_count()];
        let mut rng = rng_stream(c.seed, &format!("forecast/{k}"));
        // [episode][step] → (prediction, reward, exact)
        let mut pred = vec![vec![0.0; steps]; episodes];
        let mut reward = vec![vec![0.0; steps]; episodes];
        let mut exact_v = vec![vec![0.0; steps]; episodes];
        for e in 0..episodes {
            let mut s = game.initial_state();
            while s.t < steps {
                let t = s.t;
                pred[e][t] = learner.view(k, s)?.value;
                exact_v[e][t] = exact_j[[s.t, s.head]];
                red.sample(game, s, &mut rng, &mut targets);
                let b = sample_index(blue.at(s), &mut rng);
                let st = game.step_targets(s, &targets, b);
                reward[e][t] = st.reward;
                s = st.next;
            }
        }
        let gamma = game.gamma();
        let mut to_go = vec![vec![0.0; steps]; episodes];
        for e in 0..episodes {
            let mut g = 0.0;
            for t in (0..steps).rev() {
                g = reward[e][t] + gamma * g;
                to_go[e][t] = g;
            }
        }
        let ne = episodes as f64;
        for t in 0..steps {
            let mean = |v: &Vec<Vec<f64>>| v.iter().map(|r| r[t]).sum::<f64>() / ne;
            let actual_mean = mean(&to_go);
            let var = to_go
                .iter()
                .map(|r| (r[t] - actual_mean).powi(2))
                .sum::<f64>()
                / ne;
            rows.push(ForecastRow {
                thread,
                step: t,
                forecast: mean(&pred),
                actual_mean,
                actual_std: var.sqrt(),
                exact: mean(&exact_v),
                episodes,
            });
        }
    }
    Ok(rows)
}

/// Expected per-step rewards from s_0 (paper Figs. 7–8), computed exactly:
/// each view's Red against its Blue, the decision policy against the
/// equilibrium Blue, and the exact equilibrium itself.
pub fn decision_rewards(
    game: &Game,
    eq: &Referee,
    learner: &mut dyn Learner,
    decision: &RedTable,
) -> Result<Vec<DecisionReward>> {
    let mut out = Vec::new();
    let mut push = |series: Series, thread: Option<usize>, rewards: Vec<f64>| {
        for (step, reward) in rewards.into_iter().enumerate() {
            out.push(DecisionReward {
                series,
                thread,
                step,
                reward,
            });
        }
    };
    for k in 0..learner.views() {
        let thread = learner.view_thread(k);
        let (red, blue) = crate::learn::judge::view_tables(game, learner, k)?;
        push(
            super::view_series(thread),
            thread,
            referee::expected_step_rewards(game, &red, &blue)?,
        );
    }
    push(
        Series::DecisionVsMpe,
        None,
        referee::expected_step_rewards(game, decision, &eq.blue)?,
    );
    push(
        Series::Mpe,
        None,
        referee::expected_step_rewards(game, &eq.red, &eq.blue)?,
    );
    Ok(out)
}
