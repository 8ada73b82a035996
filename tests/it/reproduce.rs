//! The committed numbers reproduce: one cell of every committed grid is
//! trained again and its tables compared with `results/<grid>/`, timings
//! and machine columns aside (the `decisions` table holds only latency
//! samples). Learner-side numbers must agree to 1e-9 relative: the exact
//! referee now solves with `native` where the committed tables used
//! microlp, which moves exact values in their last digits. Metrics and
//! columns added after a table was written are left out of the
//! comparison. Slow (about a minute), so ignored by default:
//!
//! ```sh
//! cargo test --release --test reproduce -- --ignored
//! ```

use std::path::Path;

use serde::Serialize;
use uavcj::learn::NullObserver;
use uavcj::run;
use uavcj::store::{Results, RunRecord};
use uavcj::sweep::grid::Grid;

/// The run's row with the columns that legitimately differ between two
/// executions blanked: timings, the machine, the build and the schema.
fn comparable(r: &RunRecord) -> RunRecord {
    RunRecord {
        train_seconds: 0.0,
        decision_latency_mean_us: 0.0,
        decision_latency_std_us: 0.0,
        decision_latency_p50_us: 0.0,
        decision_latency_p99_us: 0.0,
        git_commit: String::new(),
        cpu_model: String::new(),
        cpu_cores: 0,
        schema_version: 0,
        train_cpu_seconds: 0.0,
        blue_exploitability: None,
        nash_conv: None,
        worker_threads: None,
        concurrent_runs: None,
        exact_lp_solver: String::new(),
        lp_form: String::new(),
        exact_seconds: None,
        ..r.clone()
    }
}

/// Two JSON values equal up to 1e-9 relative in every number.
fn close(a: &serde_json::Value, b: &serde_json::Value) -> bool {
    use serde_json::Value;
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            (x - y).abs() <= 1e-9 * x.abs().max(y.abs()).max(1.0)
        }
        (Value::Array(x), Value::Array(y)) => {
            x.len() == y.len() && x.iter().zip(y).all(|(p, q)| close(p, q))
        }
        (Value::Object(x), Value::Object(y)) => {
            x.len() == y.len() && x.iter().all(|(k, v)| y.get(k).is_some_and(|w| close(v, w)))
        }
        _ => a == b,
    }
}

fn assert_close<T: Serialize + std::fmt::Debug>(got: &[T], want: &[T], what: &str) {
    let (g, w) = (
        serde_json::to_value(got).unwrap(),
        serde_json::to_value(want).unwrap(),
    );
    assert!(close(&g, &w), "{what}: got {got:?}\nwant {want:?}");
}

/// Trains `run_id` of `grid_file` afresh and compares every table with the
/// committed merged tables of `results_dir`.
fn reproduce(grid_file: &str, results_dir: &str, run_id: &str) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let grid = Grid::load(&root.join(grid_file), &[]).expect("the grid parses");
    let cell = grid
        .runs
        .iter()
        .find(|r| r.ids.run_id == run_id)
        .unwrap_or_else(|| panic!("{grid_file} has no run {run_id}: run ids changed"));
    let committed = Results::load(&root.join(results_dir)).expect("committed tables load");
    let output = run::run(&cell.resolved, &NullObserver).expect("the run trains");
    let fresh = run::record::records(&cell.ids, &cell.resolved, &output);
    let of = |r: &Results| Results {
        runs: r
            .runs
            .iter()
            .filter(|x| x.run_id == run_id)
            .map(comparable)
            .collect(),
        // Training seconds at each checkpoint are timings, not numbers.
        curves: r
            .curves
            .iter()
            .filter(|x| {
                x.run_id == run_id && !uavcj::store::metric::TIMINGS.contains(&x.metric.as_str())
            })
            .cloned()
            .collect(),
        decisions: Vec::new(),
        policy: r
            .policy
            .iter()
            .filter(|x| x.run_id == run_id)
            .cloned()
            .collect(),
        forecast: r
            .forecast
            .iter()
            .filter(|x| x.run_id == run_id)
            .cloned()
            .collect(),
        decision_rewards: r
            .decision_rewards
            .iter()
            .filter(|x| x.run_id == run_id)
            .cloned()
            .collect(),
        threads: r
            .threads
            .iter()
            .filter(|x| x.run_id == run_id)
            .cloned()
            .collect(),
    };
    let (want, mut got) = (of(&committed), of(&fresh));
    let metrics: std::collections::BTreeSet<&str> =
        want.curves.iter().map(|c| c.metric.as_str()).collect();
    got.curves.retain(|c| metrics.contains(c.metric.as_str()));
    assert_eq!(want.runs.len(), 1, "{run_id} is in {results_dir}");
    assert_close(&got.runs, &want.runs, &format!("{run_id}: runs row"));
    assert_close(&got.curves, &want.curves, &format!("{run_id}: curves"));
    assert_close(&got.policy, &want.policy, &format!("{run_id}: policy"));
    assert_close(
        &got.forecast,
        &want.forecast,
        &format!("{run_id}: forecast"),
    );
    assert_close(
        &got.decision_rewards,
        &want.decision_rewards,
        &format!("{run_id}: decision rewards"),
    );
    assert_close(&got.threads, &want.threads, &format!("{run_id}: threads"));
}

#[test]
#[ignore = "trains thirteen runs (about three minutes); run with --ignored"]
fn one_cell_of_every_committed_grid() {
    for (grid, dir) in [
        ("experiments/sensitivity.toml", "results/sensitivity"),
        ("experiments/m2dqn-variants.toml", "results/m2dqn-variants"),
        ("experiments/paper-lr.toml", "results/paper-lr"),
        ("experiments/paper-lr-m2dqn.toml", "results/paper-lr-m2dqn"),
        ("experiments/mmd-grid.toml", "results/mmd-grid"),
    ] {
        let ids = std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR"))
                .join(dir)
                .join("run_ids.txt"),
        )
        .expect("run_ids.txt");
        let first = ids.lines().next().expect("one run").to_string();
        reproduce(grid, dir, &first);
    }
    // The main grid: M2AC, an LP learner with the paper's solver (MAQL
    // 4v4 ds, the quickest) and one with the native path.
    let ids = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("results/table4/run_ids.txt"),
    )
    .unwrap();
    for prefix in [
        "3v3__m2ac__seed1__",
        "4v4__maql-ds__seed1__",
        "3v3__maql-native__seed1__",
        "3v3__mmd__seed1__",
    ] {
        let id = ids
            .lines()
            .find(|l| l.starts_with(prefix))
            .unwrap_or_else(|| panic!("results/table4 has no run {prefix}…"))
            .to_string();
        reproduce("experiments/table4.toml", "results/table4", &id);
    }
    // The scaling grid: a cell of M2DQN with the factored L and of MMD; the
    // swarm grid: LSVI on a line and on a held-out geometry.
    for (grid, dir, prefixes) in [
        (
            "experiments/scaling.toml",
            "results/scaling",
            &["line-3v3__m2dqn-native-factored__seed1__", "line-3v3__mmd__seed1__"][..],
        ),
        (
            "experiments/swarm.toml",
            "results/swarm",
            &["line-6v6__lsvi__seed1__", "arc-12v16__lsvi__seed2__"][..],
        ),
    ] {
        let list = Path::new(env!("CARGO_MANIFEST_DIR")).join(dir).join("run_ids.txt");
        let ids = std::fs::read_to_string(&list)
            .unwrap_or_else(|e| panic!("{}: {e}", list.display()));
        for prefix in prefixes {
            let id = ids
                .lines()
                .find(|l| l.starts_with(prefix))
                .unwrap_or_else(|| panic!("{dir} has no run {prefix}…"))
                .to_string();
            reproduce(grid, dir, &id);
        }
    }
}
