//! `uavcj figures` and `uavcj report` end to end on synthetic but
//! schema-correct stored tables: every figure is a real PNG/SVG, the report
//! puts the published numbers (read from the file) beside ours, and a
//! missing or corrupt table is an input error that writes nothing.

use std::path::Path;
use std::process::{Command, Output};

use uavcj::store::{
    self as data, CurveRecord, DecisionRecord, DecisionRewardRecord, ForecastRecord, PolicyRecord,
    RunRecord, ThreadRecord,
};

const FIGURES: [&str; 8] = [
    "fig3_training_3v3",
    "fig4_policy_3v3",
    "fig5_critic_3v3",
    "fig6_forecast_3v3",
    "fig7_decision_3v3",
    "fig8_decision_4v4_5v5",
    "fig9_decision_time",
    "fig10_exploitability_vs_time",
];

/// Per-size N (Blue UAVs = M2AC threads) and a made-up V*₀.
fn size(s: &str) -> (i64, f64) {
    match s {
        "3v3" => (3, 51.884614),
        "4v4" => (4, 75.858602),
        "line-6v6" => (6, 90.0),
        "line-10v10" => (10, 100.0),
        _ => (5, 59.858080),
    }
}

#[derive(Default)]
struct Tables {
    runs: Vec<RunRecord>,
    curves: Vec<CurveRecord>,
    decisions: Vec<DecisionRecord>,
    policy: Vec<PolicyRecord>,
    forecast: Vec<ForecastRecord>,
    rewards: Vec<DecisionRewardRecord>,
    threads: Vec<ThreadRecord>,
}

/// One run of `algorithm`/`lp` with every table filled in. Train seconds are
/// `train` + seed/10 so that means are known: mean over seeds 1..=3 is
/// `train + 0.2`.
fn add_run(
    t: &mut Tables,
    scenario: &str,
    algorithm: &str,
    lp: &str,
    seed: i64,
    train: f64,
    axes: &str,
) {
    let (n, vstar) = size(scenario);
    let run_id = format!("{scenario}-{algorithm}-{lp}-s{seed}-{}", axes.len());
    let m2ac = algorithm == "m2ac";
    let expl = if m2ac { 0.5 } else { 1.5 } + 0.1 * seed as f64;
    t.runs.push(RunRecord {
        run_id: run_id.clone(),
        grid: "test".into(),
        scenario: scenario.into(),
        algorithm: algorithm.into(),
        lp_method: lp.into(),
        lp_solver: match lp {
            "ds" => "microlp",
            "ipm" => "clarabel",
            _ => "none",
        }
        .into(),
        learner_lp_form: if lp == "none" {
            uavcj::store::LearnerLpForm::None
        } else {
            uavcj::store::LearnerLpForm::Joint
        },
        exact_lp_solver: "microlp".into(),
        lp_form: "joint".into(),
        exact_seconds: Some(0.02),
        seed,
        episodes: 200,
        env_steps: 200 * 14,
        train_seconds: train + seed as f64 / 10.0,
        decision_latency_mean_us: if m2ac { 40.0 } else { 900.0 },
        decision_latency_std_us: if m2ac { 5.0 } else { 100.0 },
        decision_latency_p50_us: if m2ac { 39.0 } else { 880.0 },
        decision_latency_p99_us: if m2ac { 60.0 } else { 1300.0 },
        value_estimate_s0: vstar - 1.0,
        exact_value_s0: vstar,
        j_vs_mpe_blue: vstar - expl,
        exploitability: expl,
        decided_thread_s0: m2ac.then_some(0),
        speed_mps: 50.0,
        step_s: 1.0,
        power_ratio: 10.0,
        alpha: 1.0,
        w_head: 0.7,
        w_member: 0.1,
        switch_cost: 0.0,
        gamma: 0.95,
        initial_head: 0,
        physics: "jsr".into(),
        jsr_threshold: 1.0,
        snr_1km: 100.0,
        axes: axes.into(),
        config_hash: "abc".into(),
        git_commit: "deadbeef".into(),
        crate_version: "0.1.0".into(),
        cpu_model: "Test CPU 9000".into(),
        cpu_cores: 2,
        schema_version: uavcj::store::SCHEMA_VERSION,
        blue_exploitability: None,
        nash_conv: None,
        // CPU time differs from wall time (M2AC: half, the others 0.8), so
        // the CPU ratios are not the wall ratios.
        train_cpu_seconds: if m2ac { 0.5 } else { 0.8 } * train,
        worker_threads: Some(if m2ac { n } else { 1 }),
        concurrent_runs: Some(1),
    });
    for k in 0..50 {
        let base = if m2ac { 40.0 } else { 900.0 };
        t.decisions.push(DecisionRecord {
            run_id: run_id.clone(),
            sample: k,
            latency_us: base + (k % 7) as f64,
        });
    }
    let views: Vec<Option<i64>> = if m2ac {
        (0..n).map(Some).collect()
    } else {
        vec![None]
    };
    for &view in &views {
        let off = view.unwrap_or(-1) as f64;
        for ep in (0..=200).step_by(20) {
            let progress = ep as f64 / 200.0;
            let y = vstar * (0.6 + 0.4 * progress) + off + 0.3 * seed as f64;
            t.curves.push(CurveRecord {
                run_id: run_id.clone(),
                episode: ep,
                thread: view,
                metric: "eval_return".into(),
                value: y,
            });
            t.curves.push(CurveRecord {
                run_id: run_id.clone(),
                episode: ep,
                thread: view,
                metric: "view_value_s0".into(),
                value: y + 2.0 * (1.0 - progress),
            });
            let loss = if m2ac { "critic_loss" } else { "q_loss" };
            t.curves.push(CurveRecord {
                run_id: run_id.clone(),
                episode: ep,
                thread: view,
                metric: loss.into(),
                value: 30.0 * (-(ep as f64) / 50.0).exp() + 0.1 * seed as f64,
            });
        }
        for jammer in 0..n {
            for target in 0..n {
                let head = view.unwrap_or(0);
                let prob = if target == head {
                    0.7
                } else {
                    0.3 / (n - 1) as f64
                };
                t.policy.push(PolicyRecord {
                    run_id: run_id.clone(),
                    thread: view,
                    jammer,
                    target,
                    prob,
                });
            }
        }
        for step in 0..14 {
            let togo = (14 - step) as f64 * 3.0 + off;
            t.forecast.push(ForecastRecord {
                run_id: run_id.clone(),
                thread: view,
                step,
                forecast: togo + 0.8,
                actual_mean: togo,
                actual_std: 1.0 + step as f64 * 0.1,
                exact: togo + 0.2,
                episodes: 64,
            });
        }
        if let Some(th) = view {
            t.threads.push(ThreadRecord {
                run_id: run_id.clone(),
                thread: th,
                critic_value_s0: vstar + off,
                br_value_s0: vstar + off - 0.5,
            });
        }
    }
    // Whole-learner checkpoints: exploitability falls linearly from 30 % to
    // 0.5 % of V*₀ over the 200 episodes, training time ep/10 s (CPU twice
    // that), 25 env steps per episode; so time to 10 % is episode 140
    // (0.30 − 0.295·p ≤ 0.10 ⇔ p ≥ 0.678) at 14 s, and 1 % only at 200.
    for ep in (0..=200).step_by(20) {
        let p = ep as f64 / 200.0;
        for (metric, value) in [
            ("exploitability", vstar * (0.30 - 0.295 * p)),
            ("train_seconds", ep as f64 / 10.0),
            ("train_cpu_seconds", ep as f64 / 5.0),
            ("env_steps", 25.0 * ep as f64),
        ] {
            t.curves.push(CurveRecord {
                run_id: run_id.clone(),
                episode: ep,
                thread: None,
                metric: metric.into(),
                value,
            });
        }
    }
    let mut push = |series: String, thread: Option<i64>, shift: f64| {
        for step in 0..14 {
            t.rewards.push(DecisionRewardRecord {
                run_id: run_id.clone(),
                series: series.clone(),
                thread,
                step,
                reward: 4.0 + (step as f64 * 0.7).sin() + shift,
            });
        }
    };
    if m2ac {
        for th in 0..n {
            push(format!("thread-{th}"), Some(th), 0.3 * th as f64);
        }
        push("decision-vs-mpe".into(), None, -0.1);
    } else {
        push("lp-policy".into(), None, 0.05);
    }
    push("mpe".into(), None, 0.0);
}

fn write(dir: &Path, t: &Tables) {
    std::fs::create_dir_all(dir).expect("results dir");
    data::write_runs(&dir.join("runs.parquet"), &t.runs).expect("runs");
    data::write_curves(&dir.join("curves.parquet"), &t.curves).expect("curves");
    data::write_decisions(&dir.join("decisions.parquet"), &t.decisions).expect("decisions");
    data::write_policy(&dir.join("policy.parquet"), &t.policy).expect("policy");
    data::write_forecast(&dir.join("forecast.parquet"), &t.forecast).expect("forecast");
    data::write_decision_rewards(&dir.join("decision_rewards.parquet"), &t.rewards)
        .expect("decision_rewards");
    data::write_threads(&dir.join("threads.parquet"), &t.threads).expect("threads");
}

/// 3v3 with every algorithm × 3 seeds, 4v4 and 5v5 with M2AC and M2DQN-ds,
/// and a w_member sensitivity setting for M2AC and MAQL-ds.
fn full_results(dir: &Path) {
    let mut t = Tables::default();
    for seed in 1..=3 {
        add_run(&mut t, "3v3", "m2ac", "none", seed, 10.0, "{}");
        add_run(&mut t, "3v3", "m2dqn", "ds", seed, 40.0, "{}");
        add_run(&mut t, "3v3", "m2dqn", "ipm", seed, 80.0, "{}");
        add_run(&mut t, "3v3", "maql", "ds", seed, 20.0, "{}");
        add_run(&mut t, "3v3", "maql", "ipm", seed, 30.0, "{}");
        add_run(
            &mut t,
            "3v3",
            "m2ac",
            "none",
            seed,
            10.0,
            r#"{"w_member":0.2}"#,
        );
        add_run(
            &mut t,
            "3v3",
            "maql",
            "ds",
            seed,
            20.0,
            r#"{"w_member":0.2}"#,
        );
    }
    for s in ["4v4", "5v5"] {
        add_run(&mut t, s, "m2ac", "none", 1, 12.0, "{}");
        add_run(&mut t, s, "m2dqn", "ds", 1, 50.0, "{}");
    }
    write(dir, &t);
}

fn uavcj(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_uavcj"))
        .args(args)
        .output()
        .expect("run uavcj")
}

fn ok(out: &Output) -> String {
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "uavcj failed: {err}");
    err
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 temp path")
}

#[test]
fn figures_and_report_from_stored_tables() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let dir = tmp.path().join("grid");
    full_results(&dir);

    let notes = ok(&uavcj(&["figures", s(&dir)]));
    for name in FIGURES {
        assert!(notes.contains(&format!("{name}: written")), "{notes}");
    }
    // The scale figures need a scaling study, which Table 4's grid is not.
    assert_eq!(
        notes.matches("skipped (not a scaling study").count(),
        3,
        "{notes}"
    );
    // Time to quality, from the synthetic curves (see `add_run`).
    ok(&uavcj(&["report", s(&dir)]));
    let ttq = std::fs::read_to_string(dir.join("time_to_quality.csv")).expect("ttq csv");
    let row = |q: &str| {
        ttq.lines()
            .find(|l| l.starts_with(&format!("3v3,m2ac,{q},")))
            .unwrap_or_else(|| panic!("no 3v3 m2ac {q} row in\n{ttq}"))
            .split(',')
            .map(str::to_string)
            .collect::<Vec<_>>()
    };
    let ten = row("10 %");
    assert_eq!(ten[5], "reached");
    assert_eq!(
        (ten[6].as_str(), ten[7].as_str(), ten[8].as_str()),
        ("140", "3500", "14")
    );
    assert_eq!(ten[9], "28");
    let one = row("1 %");
    assert_eq!((one[5].as_str(), one[6].as_str()), ("reached", "200"));
    // Other levels on request; an unknown or impossible one is exit 2
    // naming the flag and the level, and rewrites nothing.
    ok(&uavcj(&["report", s(&dir), "--levels", "2.5,10"]));
    let ttq2 = std::fs::read_to_string(dir.join("time_to_quality.csv")).expect("ttq csv");
    assert!(ttq2.contains("3v3,m2ac,2.5 %,0.025,"), "{ttq2}");
    assert!(
        !ttq2.contains(",1 %,") && !ttq2.contains(",uniform,"),
        "{ttq2}"
    );
    for bad in ["uniform,fast", "0", "150", ""] {
        let out = uavcj(&["report", s(&dir), "--levels", bad]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "--levels {bad}: {err}");
        assert!(err.contains("--levels"), "{err}");
        assert_eq!(
            std::fs::read_to_string(dir.join("time_to_quality.csv")).unwrap(),
            ttq2
        );
    }
    ok(&uavcj(&["report", s(&dir)]));
    for name in FIGURES {
        let png = std::fs::read(dir.join("figures").join(format!("{name}.png"))).expect(name);
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{name} is not a PNG");
        assert!(png.len() > 10_000, "{name}.png only {} bytes", png.len());
        let svg =
            std::fs::read_to_string(dir.join("figures").join(format!("{name}.svg"))).expect(name);
        let head = svg.trim_start();
        assert!(
            head.starts_with("<svg") || head.starts_with("<?xml"),
            "{name}.svg"
        );
        assert!(
            svg.trim_end().ends_with("</svg>"),
            "{name}.svg is not closed"
        );
    }
    // No temp files left behind.
    let leftovers: Vec<_> = std::fs::read_dir(dir.join("figures"))
        .expect("figures dir")
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().starts_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");

    ok(&uavcj(&["report", s(&dir)]));
    let md = std::fs::read_to_string(dir.join("report.md")).expect("report.md");
    let row = |prefix: &str| {
        md.lines()
            .find(|l| l.starts_with(prefix))
            .unwrap_or_else(|| panic!("no row `{prefix}` in\n{md}"))
            .to_string()
    };
    // Table 4: the budget (200 episodes, 2800 env steps a run), the CPU cost
    // per step (5.0 CPU s / 2800 steps = 1785.7 µs), wall (mean of 10.1,
    // 10.2, 10.3 s) and CPU seconds, threads and runs at once, beside the
    // paper's 1:50 (10.2 s / 6600 s = 1.55e-3).
    let m2ac = row("| 3v3 | M2AC | none | 3 | 200 | 1785.7 | 10.20 ± 0.10");
    assert!(
        m2ac.contains("| 5.00 ± 0.00") && m2ac.contains("| 3 | 1 | 1:50 | 1.55e-3 |"),
        "{m2ac}"
    );
    let dqn = row("| 3v3 | M2DQN-ipm | clarabel | 3 | 200 |");
    assert!(dqn.contains("| 80.20") && dqn.contains("25:23"), "{dqn}");
    let dqn5 = row("| 5v5 | M2DQN-ds | microlp | 1 | 200 |");
    assert!(dqn5.contains("| 50.10") && dqn5.contains("27:00"), "{dqn5}");
    // Ratios: ours 10.2/40.2 (wall) and 5.0/32.0 (CPU), paper 110/972.
    let ratio = row("| 3v3 | M2AC / M2DQN-ds | ");
    assert!(
        ratio.contains(&format!(
            "| {:.1} % | {:.1} % |",
            100.0 * 5.0 / (0.8 * 40.0),
            100.0 * 10.2 / 40.2
        )),
        "{ratio}"
    );
    assert!(
        ratio.contains(&format!("{:.1} %", 100.0 * 110.0 / 972.0)),
        "{ratio}"
    );
    // At equal quality: the time-to-quality cells of both learners.
    let eq = row("| 3v3 | M2AC / M2DQN-ds | 10 % |");
    assert!(eq.ends_with(" % |"), "{eq}");
    // Decision time against the paper's bound.
    assert!(md.contains("0.05 s"), "{md}");
    // Quality: exploitability 0.6, 0.7, 0.8 → 0.7000 ± 0.1000 and a bootstrap interval.
    let q = row("| 3v3 | M2AC | none | microlp | 3 |");
    assert!(q.contains("0.7000 ± 0.1000 ["), "{q}");
    assert!(q.contains("51.8846"), "{q}");
    // The machines and the sensitivity grid.
    assert!(md.contains("Test CPU 9000 (2 cores)") && md.contains("Intel Xeon Gold 5218"));
    assert!(md.contains(r#"`{"w_member":0.2}`"#), "{md}");
    // Every stored value estimate is V*₀ − 1: the error column is −1/V*₀.
    let sens = row(r#"| 3v3 | `{"w_member":0.2}` | M2AC |"#);
    assert!(sens.contains("50.8846 ± 0.0000 ["), "{sens}");
    assert!(
        sens.contains(&format!("| {:.2} % |", -100.0 / 51.8846)),
        "{sens}"
    );
    for csv in [
        "table4_train_time.csv",
        "train_time_ratios.csv",
        "decision_time.csv",
        "quality.csv",
        "sensitivity.csv",
    ] {
        let text = std::fs::read_to_string(dir.join(csv)).expect(csv);
        assert!(text.lines().count() > 1, "{csv} is empty");
    }

    // Same stored tables ⇒ the same report, bootstrap intervals included.
    ok(&uavcj(&["report", s(&dir)]));
    assert_eq!(
        md,
        std::fs::read_to_string(dir.join("report.md")).expect("report.md")
    );
}

#[test]
fn published_numbers_come_from_the_file() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let dir = tmp.path().join("grid");
    let mut t = Tables::default();
    add_run(&mut t, "3v3", "m2ac", "none", 1, 10.0, "{}");
    write(&dir, &t);
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/experiments/published.toml"
    ))
    .expect("published.toml")
    .replace("m2ac = 110", "m2ac = 123")
    .replace("Intel Xeon Gold 5218, Python", "Elsewhere 1");
    let published = tmp.path().join("published.toml");
    std::fs::write(&published, text).expect("write published");
    ok(&uavcj(&["report", s(&dir), "--published", s(&published)]));
    let md = std::fs::read_to_string(dir.join("report.md")).expect("report.md");
    // 10.1 s against 123 min: 1.37e-3.
    assert!(
        md.contains("| 2:03 | 1.37e-3 |") && md.contains("Elsewhere 1"),
        "{md}"
    );
    assert!(!md.contains("1:50"), "{md}");
}

#[test]
fn figures_without_data_are_skipped_with_a_note() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let dir = tmp.path().join("grid");
    let mut t = Tables::default();
    add_run(&mut t, "3v3", "m2ac", "none", 1, 10.0, "{}");
    write(&dir, &t);
    let notes = ok(&uavcj(&[
        "figures",
        s(&dir),
        "--out",
        s(&tmp.path().join("f")),
    ]));
    assert!(notes.contains("fig8_decision_4v4_5v5: skipped"), "{notes}");
    assert!(!tmp.path().join("f/fig8_decision_4v4_5v5.png").exists());
    assert!(tmp.path().join("f/fig3_training_3v3.png").exists());
}

#[test]
fn a_dir_of_grid_dirs_is_read_together() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let mut a = Tables::default();
    add_run(&mut a, "3v3", "m2ac", "none", 1, 10.0, "{}");
    write(&tmp.path().join("main"), &a);
    let mut b = Tables::default();
    add_run(
        &mut b,
        "3v3",
        "maql",
        "ds",
        1,
        20.0,
        r#"{"switch_cost":1.0}"#,
    );
    write(&tmp.path().join("sensitivity"), &b);
    ok(&uavcj(&["report", s(tmp.path())]));
    let md = std::fs::read_to_string(tmp.path().join("report.md")).expect("report.md");
    assert!(md.contains("| 3v3 | M2AC | none | 1 | 200 |"), "{md}");
    assert!(md.contains("| 10.10"), "{md}");
    assert!(md.contains(r#"`{"switch_cost":1.0}`"#), "{md}");
}

#[test]
fn a_missing_or_corrupt_table_is_named_and_nothing_is_written() {
    let tmp = tempfile::tempdir().expect("tempdir");
    for (table, corrupt) in [("curves", false), ("policy", true), ("runs", true)] {
        let dir = tmp.path().join(table);
        full_results(&dir);
        let file = dir.join(format!("{table}.parquet"));
        if corrupt {
            std::fs::write(&file, b"PAR1 this is not parquet").expect("corrupt");
        } else {
            std::fs::remove_file(&file).expect("remove");
        }
        for cmd in ["figures", "report"] {
            let out = uavcj(&[cmd, s(&dir)]);
            let err = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(2), "{cmd} {table}: {err}");
            assert!(
                err.contains(&format!("{table}.parquet")),
                "{cmd} {table}: {err}"
            );
        }
        assert!(!dir.join("figures").exists(), "{table}: figures written");
        assert!(!dir.join("report.md").exists(), "{table}: report written");
        let csvs = std::fs::read_dir(&dir)
            .expect("dir")
            .filter_map(|e| e.ok())
            .filter(|e| !e.file_name().to_string_lossy().ends_with(".parquet"))
            .count();
        assert_eq!(csvs, 0, "{table}: outputs written");
    }
    // An empty dir names the runs table it expected.
    let empty = tmp.path().join("empty");
    std::fs::create_dir_all(&empty).expect("mkdir");
    let out = uavcj(&["report", s(&empty)]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("runs.parquet"));
}

mod pipeline {
    //! One real run through the learn pipeline and the store: a learner that
    //! plays the exact equilibrium, so its report row has known answers
    //! (J = V*₀ = 51.884614 at 3v3, exploitability 0).

    use uavcj::learn::{
        Algorithm, EquilibriumPlayer, Learner, NullObserver, Referee, TrainContext,
    };
    use uavcj::lp::Backend;
    use uavcj::referee::joint::solve_equilibrium;
    use uavcj::run::{self, RunConfig};
    use uavcj::store;

    #[test]
    fn an_equilibrium_player_reports_zero_exploitability() {
        let tmp = tempfile::tempdir().expect("tempdir");
        let config = RunConfig {
            scenario: "3v3".into(),
            algorithm: Algorithm::Maql,
            ..RunConfig::default()
        };
        let resolved = config.resolve("test").expect("resolve");
        let eq = solve_equilibrium(&resolved.game, Backend::referee(resolved.game.blue_count()))
            .expect("solve");
        let out = run::run_with(&resolved, &NullObserver, |ctx: &mut TrainContext| {
            let mut oracle = EquilibriumPlayer::new(ctx.game, Referee::from_joint(eq));
            for e in ctx.checkpoint_episodes(10) {
                ctx.checkpoint(e, &mut oracle)?;
            }
            Ok(Box::new(oracle) as Box<dyn Learner>)
        })
        .expect("run");
        let run_dir = tmp.path().join("run");
        run::record::write_run(&run_dir, &resolved, &out).expect("write run");
        let grid = tmp.path().join("grid");
        store::merge_runs(&[run_dir], &grid).expect("merge");

        super::ok(&super::uavcj(&["report", super::s(&grid)]));
        let notes = super::ok(&super::uavcj(&["figures", super::s(&grid)]));
        assert!(notes.contains("fig9_decision_time: written"), "{notes}");
        assert!(notes.contains("fig4_policy_3v3: skipped"), "{notes}");
        let md = std::fs::read_to_string(grid.join("report.md")).expect("report.md");
        let row = md
            .lines()
            .find(|l| l.starts_with("| 3v3 | MAQL-ds |") && l.contains("51.8846"))
            .unwrap_or_else(|| panic!("no quality row in\n{md}"));
        // value estimate, V*, J: all V*₀; exploitability 0 (to 4 decimals).
        assert_eq!(row.matches("51.8846").count(), 3, "{row}");
        assert!(
            row.contains("| 0.0000 (1 run) |") || row.contains("| -0.0000 (1 run) |"),
            "{row}"
        );
        assert!(row.contains("| 100.00 % |"), "{row}");

        // What the sweep calls at its end: the same report, plus the figures.
        std::fs::remove_dir_all(grid.join("figures")).expect("rm figures");
        uavcj::report::generate_all(&grid).expect("generate_all");
        assert!(grid.join("figures/fig9_decision_time.png").exists());
        let again = std::fs::read_to_string(grid.join("report.md")).expect("report.md");
        assert!(
            again.starts_with(&md) && again.contains("## Figures"),
            "{again}"
        );
    }
}

/// A scaling study (3+ sizes, one beyond 5v5): the report's scale section
/// with the factored and joint solve times, the per-variant means computed
/// here by hand, `scale.csv`, and figures 11–13.
#[test]
fn a_scaling_study_gets_its_section_and_figures() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let dir = tmp.path().join("scaling");
    let mut t = Tables::default();
    for sc in ["3v3", "line-6v6", "line-10v10"] {
        for seed in 1..=3 {
            add_run(&mut t, sc, "m2ac", "none", seed, 10.0, "{}");
        }
        add_run(&mut t, sc, "mpe", "none", 1, 0.0, "{}");
    }
    add_run(
        &mut t,
        "3v3",
        "mpe",
        "none",
        1,
        0.0,
        r#"{"lp_form":"joint"}"#,
    );
    for r in &mut t.runs {
        let joint = r.axes.contains("joint");
        r.lp_form = if joint { "joint" } else { "factored" }.into();
        r.exact_seconds = Some(if joint { 0.02 } else { 0.001 });
        r.env_steps = 1000;
        // A Blue policy at line-10v10 only: 2·seed, mean 4.0 of V*_0 = 100.
        if r.scenario == "line-10v10" && r.algorithm == "m2ac" {
            r.blue_exploitability = Some(2.0 * r.seed as f64);
        }
    }
    write(&dir, &t);
    ok(&uavcj(&["report", s(&dir)]));
    let md = std::fs::read_to_string(dir.join("report.md")).expect("report.md");
    assert!(md.contains("## Scale"), "{md}");
    let blue = md
        .split("Blue's exploitability, % of V*_0")
        .nth(1)
        .unwrap_or_else(|| panic!("no Blue table: {md}"));
    assert!(blue.contains("| line-10v10 | 4.00 ["), "{blue}");
    assert!(blue.contains("| line-6v6 | n/a |"), "{blue}");
    // 3v3: factored 1.0 ms, joint 20.0 ms; line-10v10: no joint solve.
    assert!(
        md.contains("| 3v3 | 27 | 51.8846 | 1.0 ms | 20.0 ms |"),
        "{md}"
    );
    assert!(
        md.contains("| line-10v10 | 10^10.0 | 100.0000 | 1.0 ms | — |"),
        "{md}"
    );
    // M2AC's exploitability 0.5 + 0.1·seed: mean 0.7, at line-6v6 0.7/90.
    let pct = 100.0 * 0.7 / 90.0;
    let csv = std::fs::read_to_string(dir.join("scale.csv")).expect("scale.csv");
    let row = csv
        .lines()
        .find(|l| l.starts_with("line-6v6,6,6,M2AC,3,"))
        .unwrap_or_else(|| panic!("{csv}"));
    let cols: Vec<&str> = row.split(',').collect();
    let got: f64 = cols[8].parse().unwrap();
    assert!((got - pct).abs() < 1e-9, "{got} vs {pct}");
    // Train seconds 10 + seed/10: mean 10.2; per env step 10.2e6/1000 µs.
    assert!((cols[5].parse::<f64>().unwrap() - 10.2).abs() < 1e-9);
    assert!((cols[6].parse::<f64>().unwrap() - 10_200.0).abs() < 1e-6);
    ok(&uavcj(&["figures", s(&dir)]));
    for f in [
        "fig11_scale_exact_solve",
        "fig12_scale_cost",
        "fig13_scale_exploitability",
    ] {
        assert!(dir.join(format!("figures/{f}.png")).exists(), "{f}");
        assert!(dir.join(format!("figures/{f}.svg")).exists(), "{f}");
    }
    // Table 4's grid (three sizes up to 5v5) is not a scaling study.
    let t4 = tmp.path().join("t4");
    full_results(&t4);
    ok(&uavcj(&["report", s(&t4)]));
    let md = std::fs::read_to_string(t4.join("report.md")).expect("report.md");
    assert!(!md.contains("## Scale"));
}

/// A physics comparison gets its section: the four findings per physics
/// and scenario from the stored rows, and `physics_learners.csv`; results
/// of one physics do not.
#[test]
fn a_physics_comparison_gets_its_section() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let dir = tmp.path().join("physics");
    let mut t = Tables::default();
    for physics in ["jsr", "outage"] {
        let axes = format!(r#"{{"physics":"{physics}"}}"#);
        for sc in ["3v3", "4v4"] {
            for seed in 1..=5 {
                add_run(&mut t, sc, "m2ac", "none", seed, 10.0, &axes);
                add_run(&mut t, sc, "maql", "ds", seed, 10.0, &axes);
            }
            add_run(&mut t, sc, "uniform", "none", 1, 0.0, &axes);
            add_run(&mut t, sc, "mpe", "none", 1, 0.0, &axes);
        }
    }
    for r in &mut t.runs {
        r.physics = if r.axes.contains("outage") {
            "outage"
        } else {
            "jsr"
        }
        .into();
        r.alpha = 2.0;
    }
    // Under outage MAQL's CPU seconds are halved: it reaches 1 % (at the
    // last checkpoint, 40 CPU s for everyone else) at 20 s.
    for c in &mut t.curves {
        if c.run_id.contains("maql") && c.run_id.ends_with("-20") && c.metric == "train_cpu_seconds"
        {
            c.value *= 0.5;
        }
    }
    write(&dir, &t);
    ok(&uavcj(&["report", s(&dir)]));
    let md = std::fs::read_to_string(dir.join("report.md")).expect("report.md");
    let section = md
        .split("## Other physics")
        .nth(1)
        .unwrap_or_else(|| panic!("no physics section: {md}"));
    // M2AC's exploitability 0.5 + 0.1·seed, mean 0.8 of V*_0 = 51.884614;
    // uniform's 1.6.
    let m2ac = 100.0 * 0.8 / 51.884614;
    let uniform = 100.0 * 1.6 / 51.884614;
    let row = format!("| jsr | {m2ac:.2} [");
    assert!(section.contains(&row), "{row} in {section}");
    assert!(
        section.contains(&format!("] / {uniform:.2} |")),
        "{section}"
    );
    assert!(
        section
            .contains("| outage | MAQL-ds 20.00 [20.00, 20.00] | MAQL-ds 20.00 [20.00, 20.00] |"),
        "{section}"
    );
    assert!(
        section.contains("| jsr | M2AC 40.00 [40.00, 40.00] |"),
        "{section}"
    );
    assert!(
        section.contains("M2AC 39.0 [39.0, 39.0]; MAQL-ds 880.0 [880.0, 880.0]"),
        "{section}"
    );
    let csv = std::fs::read_to_string(dir.join("physics_learners.csv")).expect("csv");
    let row = csv
        .lines()
        .find(|l| l.starts_with("outage,2,3v3,M2AC,5,"))
        .unwrap_or_else(|| panic!("{csv}"));
    let got: f64 = row.split(',').nth(5).unwrap().parse().unwrap();
    assert!((got - m2ac).abs() < 1e-9, "{got} vs {m2ac}");
    ok(&uavcj(&["figures", s(&dir)]));
    let svg = std::fs::read_to_string(dir.join("figures/fig14_physics.svg")).expect("fig14");
    assert!(dir.join("figures/fig14_physics.png").exists());
    for label in [
        "3v3 · outage: MAQL-ds",
        "4v4 · jsr: uniform",
        "3v3 · jsr: M2AC",
    ] {
        assert!(svg.contains(label), "{label} not in fig14");
    }
    // One physics only: no section.
    t.runs.retain(|r| r.physics == "jsr");
    let one = tmp.path().join("one");
    write(&one, &t);
    ok(&uavcj(&["report", s(&one)]));
    let md = std::fs::read_to_string(one.join("report.md")).expect("report.md");
    assert!(!md.contains("## Other physics"), "{md}");
    ok(&uavcj(&["figures", s(&one)]));
    assert!(!one.join("figures/fig14_physics.png").exists());
}
