//! The run config's entry points agree: `run --set`, `run --config` and a
//! grid resolve the same keys to the same config; old key spellings are
//! aliases that keep run ids; the committed grids still expand to their
//! committed run ids; stored tables of every schema version load.

use std::path::Path;

use uavcj::learn::Algorithm;
use uavcj::run::{RunConfig, record};
use uavcj::store::{Results, SCHEMA_VERSION};
use uavcj::sweep::grid::Grid;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The one run of a grid file's text, given one axis (seed 1, the
/// default: a grid needs an axis).
fn grid_config(text: &str) -> RunConfig {
    let text = format!("{text}[axes]\nseed = [1]\n");
    let grid = Grid::parse(&text, "g.toml", &[]).expect("the grid parses");
    assert_eq!(grid.runs.len(), 1);
    grid.runs[0].resolved.config.clone()
}

#[test]
fn a_partial_nested_table_keeps_the_other_defaults_in_every_entry_point() {
    let via_set = RunConfig::default()
        .with_overrides(&["m2ac.actor.hidden=[32, 32]".into()])
        .unwrap();
    let via_dotted_grid = grid_config("name = 'g'\n[base]\n\"m2ac.actor.hidden\" = [32, 32]\n");
    let via_table_grid = grid_config("name = 'g'\n[base.m2ac.actor]\nhidden = [32, 32]\n");
    let table: toml::Table = toml::from_str("[m2ac.actor]\nhidden = [32, 32]\n").unwrap();
    let via_config_file = RunConfig::from_table(table, "run.toml").unwrap();
    for c in [&via_dotted_grid, &via_table_grid, &via_config_file] {
        assert_eq!(c, &via_set);
    }
    let actor = &via_set.learners.m2ac.actor;
    assert_eq!(actor.hidden, vec![32, 32]);
    // The actor's own default rate (not the network default 5e-4) survives.
    assert_eq!(actor.lr, RunConfig::default().learners.m2ac.actor.lr);
    assert_ne!(actor.lr, uavcj::nn::NetConfig::default().lr);
}

#[test]
fn old_key_spellings_are_aliases_with_the_same_run_id() {
    let cases: [(&str, &[&str], &[&str]); 3] = [
        (
            "m2ac",
            &[
                "m2ac.batch=16",
                "m2ac.update_every=2",
                "m2ac.replay_size=5000",
                "m2ac.warmup=100",
                "m2ac.epsilon_decay=0.5",
            ],
            &[
                "m2ac.batch_size=16",
                "m2ac.train_every=2",
                "m2ac.buffer_size=5000",
                "m2ac.learning_starts=100",
                "m2ac.epsilon_decay_fraction=0.5",
            ],
        ),
        (
            "m2dqn",
            &[
                "m2dqn.red_eps_start=0.4",
                "m2dqn.blue_eps_end=0.2",
                "m2dqn.eps_decay_frac=0.5",
                "m2dqn.q_scale=40",
                "m2dqn.warmup=64",
                "m2dqn.replay_size=9000",
            ],
            &[
                "m2dqn.epsilon_start=0.4",
                "m2dqn.blue_epsilon_end=0.2",
                "m2dqn.epsilon_decay_fraction=0.5",
                "m2dqn.value_scale=40",
                "m2dqn.learning_starts=64",
                "m2dqn.buffer_size=9000",
            ],
        ),
        (
            "maql",
            &[
                "maql.epsilon_red_start=0.7",
                "maql.epsilon_blue_start=0.4",
                "maql.epsilon_decay=0.5",
            ],
            &[
                "maql.epsilon_start=0.7",
                "maql.blue_epsilon_start=0.4",
                "maql.epsilon_decay_fraction=0.5",
            ],
        ),
    ];
    for (algorithm, old, new) in cases {
        let with = |sets: &[&str]| {
            let mut all = vec![format!("algorithm={algorithm}"), "scenario=2v2-toy".into()];
            all.extend(sets.iter().map(|s| s.to_string()));
            RunConfig::default().with_overrides(&all).unwrap()
        };
        let (a, b) = (with(old), with(new));
        assert_eq!(a, b, "{algorithm}");
        assert_ne!(a, with(&[]), "{algorithm}: the keys took effect");
        let (ra, rb) = (a.resolve("t").unwrap(), b.resolve("t").unwrap());
        assert_eq!(record::run_id(&ra, &[]), record::run_id(&rb, &[]));
        // The config written beside a run uses the current names only.
        let written = rb.resolved_toml();
        for o in old {
            let key = o.split_once('.').unwrap().1.split_once('=').unwrap().0;
            assert!(
                !written.contains(&format!("\n{key} =")),
                "{algorithm}: {key} in\n{written}"
            );
        }
        // ... and reads back to the same config.
        let table: toml::Table = toml::from_str(&written).unwrap();
        let mut table = table;
        table.remove("scenario_data");
        table.insert("scenario".into(), "2v2-toy".into());
        let back = RunConfig::from_table(table, "config.toml").unwrap();
        assert_eq!(back.learner().to_toml(), b.learner().to_toml());
    }
    // Both spellings of one key at once is an error naming both.
    let table: toml::Table = toml::from_str("[m2ac]\nbatch = 8\nbatch_size = 16\n").unwrap();
    let e = RunConfig::from_table(table, "run.toml")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("run.toml") && e.contains("batch") && e.contains("batch_size"),
        "{e}"
    );
    // An old name in a grid axis is the same axis as the new one.
    let e = Grid::parse(
        "name = 'g'\n[axes]\nalgorithm = ['m2ac']\n\"m2ac.batch\" = [8]\n\"m2ac.batch_size\" = [16]\n",
        "g.toml",
        &[],
    )
    .map(|_| ())
    .unwrap_err()
    .to_string();
    assert!(e.contains("m2ac.batch_size") && e.contains("twice"), "{e}");
}

#[test]
fn committed_grids_expand_to_their_committed_run_ids() {
    for (grid, dir) in [
        ("table4", "table4"),
        ("sensitivity", "sensitivity"),
        ("m2dqn-variants", "m2dqn-variants"),
        ("paper-lr", "paper-lr"),
        ("paper-lr-m2dqn", "paper-lr-m2dqn"),
        ("budget-probe", "budget-probe"),
        ("lp-solvers", "lp-solvers"),
        ("table4-long", "table4-long"),
        ("timing-spread", "timing-spread"),
    ] {
        let g = Grid::load(&root().join(format!("experiments/{grid}.toml")), &[]).unwrap();
        let ids: Vec<&str> = g.runs.iter().map(|r| r.ids.run_id.as_str()).collect();
        let committed =
            std::fs::read_to_string(root().join(format!("results/{dir}/run_ids.txt"))).unwrap();
        let committed: Vec<&str> = committed.lines().collect();
        assert_eq!(ids, committed, "{grid}");
    }
    // The main grid's figures also go to the repository's figures/,
    // resolved against the grid file's directory.
    let main = Grid::load(&root().join("experiments/table4.toml"), &[]).unwrap();
    assert_eq!(
        main.figures_dir,
        Some(root().join("experiments").join("../figures"))
    );
    let e = Grid::parse("name = 'g'\nfigures_dir = ''\n[axes]\nseed = [1]\n", "g.toml", &[])
        .map(|_| ())
        .unwrap_err();
    assert!(e.to_string().contains("figures_dir"), "{e}");
}

/// Rewrites the runs table of `dir` with the column `make(rows)` (added,
/// or in place of the one of its name) and returns the error loading `dir`
/// then gives.
fn load_error_with_column(dir: &Path, make: impl Fn(usize) -> polars::prelude::Column) -> String {
    use polars::prelude::SerReader as _;
    let runs = uavcj::store::Table::Runs.path_in(dir);
    let mut df = polars::prelude::ParquetReader::new(std::fs::File::open(&runs).unwrap())
        .finish()
        .unwrap();
    df.with_column(make(df.height())).unwrap();
    let mut f = std::fs::File::create(&runs).unwrap();
    polars::prelude::ParquetWriter::new(&mut f)
        .finish(&mut df)
        .unwrap();
    Results::load(dir).unwrap_err().to_string()
}

#[test]
fn stored_tables_of_every_schema_version_load() {
    // tests/fixtures/results-v1 holds the first Table 4 tables, written by
    // schema version 1 (no version column, no CPU seconds, no Blue
    // exploitability, no thread counts).
    let old = Results::load(&root().join("tests/fixtures/results-v1")).unwrap();
    assert!(!old.runs.is_empty());
    assert!(old.runs.iter().all(|r| r.schema_version == 1
        && r.train_cpu_seconds.is_nan()
        && r.blue_exploitability.is_none()
        && r.nash_conv.is_none()
        && r.worker_threads.is_none()
        && r.concurrent_runs.is_none()));
    // Written now, read back: the current version.
    let dir = tempfile::tempdir().unwrap();
    let mut new = old.clone();
    for r in &mut new.runs {
        r.schema_version = SCHEMA_VERSION;
        r.train_cpu_seconds = 1.5;
        r.blue_exploitability = Some(0.25);
        r.nash_conv = Some(0.5);
        r.worker_threads = Some(2);
        r.concurrent_runs = Some(1);
    }
    new.write(dir.path()).unwrap();
    assert_eq!(Results::load(dir.path()).unwrap().runs, new.runs);
    // A table of another schema is refused with the version that wrote it.
    let e = load_error_with_column(dir.path(), |h| {
        polars::prelude::Column::new("surprise".into(), vec![1i64; h])
    });
    assert!(
        e.contains("surprise") && e.contains(&format!("schema version {SCHEMA_VERSION}")),
        "{e}"
    );
}

#[test]
fn a_factored_learner_of_an_older_schema_reads_as_solver_and_form() {
    use uavcj::store::LearnerLpForm;
    // results/scaling was written by schema versions ≤ 6, whose factored
    // M2DQN rows spelled their solver `native+factored`.
    let old = Results::load(&root().join("results/scaling")).unwrap();
    assert!(old.runs.iter().all(|r| r.schema_version <= 6));
    let mut forms = std::collections::BTreeSet::new();
    for r in &old.runs {
        assert!(!r.lp_solver.contains('+'), "{}: {}", r.run_id, r.lp_solver);
        let want = if r.run_id.contains("-factored__") {
            LearnerLpForm::Factored
        } else if r.lp_method == "none" {
            LearnerLpForm::None
        } else {
            LearnerLpForm::Joint
        };
        assert_eq!(r.learner_lp_form, want, "{}", r.run_id);
        if want == LearnerLpForm::Factored {
            assert_eq!(uavcj::report::algorithm_key(r), "m2dqn-factored");
            assert!(["native", "dense"].contains(&r.lp_solver.as_str()), "{}", r.lp_solver);
        }
        forms.insert(r.learner_lp_form);
    }
    assert_eq!(forms.len(), 3, "the grid has rows of every form");
    // Written now, read back unchanged; a form no build writes is refused.
    let dir = tempfile::tempdir().unwrap();
    let mut new = old.clone();
    for r in &mut new.runs {
        r.schema_version = SCHEMA_VERSION;
    }
    new.write(dir.path()).unwrap();
    assert_eq!(Results::load(dir.path()).unwrap().runs, new.runs);
    let e = load_error_with_column(dir.path(), |h| {
        polars::prelude::Column::new("learner_lp_form".into(), vec!["sideways"; h])
    });
    assert!(e.contains("learner_lp_form") && e.contains("sideways"), "{e}");
}

#[test]
fn every_registered_learner_parses_and_validates_its_defaults() {
    for &a in Algorithm::ALL {
        assert_eq!(a.as_str().parse::<Algorithm>(), Ok(a));
        let c = RunConfig {
            algorithm: a,
            ..RunConfig::default()
        };
        c.resolve("defaults").unwrap();
        // Every alias names a current key of the learner's table.
        let toml::Value::Table(t) = c.learner().to_toml() else {
            panic!()
        };
        for (old, new) in a.key_aliases() {
            assert!(
                t.contains_key(*new) && !t.contains_key(*old),
                "{a}: {old} -> {new}"
            );
        }
    }
}

#[test]
fn grid_groups_are_the_union_of_their_sub_grids() {
    let grouped = Grid::parse(
        r#"
name = "g"
[base]
eval.checkpoints = 3
[[group]]
description = "the paper's solvers at a fixed budget"
base = { "maql.episodes" = 40 }
axes = { scenario = ["2v2-toy"], algorithm = ["maql"], lp = ["ds", "ipm"], seed = [1, 2] }
[[group]]
axes = { scenario = ["2v2-toy", "3v3"], algorithm = ["maql", "uniform"], lp_solver = ["native"], seed = [1] }
[group.per_scenario."3v3"]
"maql.episodes" = 50
"#,
        "g.toml",
        &[],
    )
    .unwrap();
    let first = Grid::parse(
        "name = 'g'\n[base]\neval.checkpoints = 3\n\"maql.episodes\" = 40\n[axes]\n\
         scenario = ['2v2-toy']\nalgorithm = ['maql']\nlp = ['ds', 'ipm']\nseed = [1, 2]\n",
        "a.toml",
        &[],
    )
    .unwrap();
    let second = Grid::parse(
        "name = 'g'\n[base]\neval.checkpoints = 3\n[axes]\nscenario = ['2v2-toy', '3v3']\n\
         algorithm = ['maql', 'uniform']\nlp_solver = ['native']\nseed = [1]\n\
         [per_scenario.'3v3']\n\"maql.episodes\" = 50\n",
        "b.toml",
        &[],
    )
    .unwrap();
    let mut expected: Vec<(String, String)> = first
        .runs
        .iter()
        .chain(&second.runs)
        .map(|r| (r.ids.run_id.clone(), r.config_toml.clone()))
        .collect();
    expected.sort();
    let got: Vec<(String, String)> = grouped
        .runs
        .iter()
        .map(|r| (r.ids.run_id.clone(), r.config_toml.clone()))
        .collect();
    assert_eq!(got.len(), 4 + 4);
    assert_eq!(got, expected);
    let episodes = |scenario: &str, solver: &str| {
        grouped
            .runs
            .iter()
            .find(|r| {
                let c = &r.resolved.config;
                c.scenario == scenario
                    && c.algorithm == Algorithm::Maql
                    && r.resolved.learner_backend().name() == solver
            })
            .map(|r| r.resolved.config.learners.maql.episodes)
            .unwrap()
    };
    // `lp = ds` with no solver named: its generic default (HiGHS with the feature).
    let ds_default = uavcj::lp::Backend::choose(uavcj::lp::LpMethod::Ds, None)
        .unwrap()
        .name();
    assert_eq!(episodes("2v2-toy", ds_default), 40);
    assert_eq!(episodes("3v3", "native"), 50);
    assert_eq!(
        episodes("2v2-toy", "native"),
        RunConfig::default().learners.maql.episodes
    );

    // Errors name the group and the key.
    let group = "[[group]]\naxes = { algorithm = ['maql'] }\n";
    for (body, key) in [
        (format!("name = 'g'\n[axes]\nseed = [1]\n{group}"), "`axes`"),
        (
            format!("name = 'g'\n{group}[[group]]\nbase = {{ nope = 1 }}\n"),
            "group[2].base.nope",
        ),
        (
            format!("name = 'g'\n{group}[group.per_scenario.'5v5']\n\"maql.episodes\" = 3\n"),
            "group[1].per_scenario.5v5",
        ),
        (
            "name = 'g'\n[[group]]\naxes = { seed = 1 }\n".to_string(),
            "group[1].axes.seed",
        ),
        ("name = 'g'\n[[group]]\nbogus = 1\n".to_string(), "bogus"),
    ] {
        let e = Grid::parse(&body, "g.toml", &[])
            .map(|_| ())
            .unwrap_err()
            .to_string();
        assert!(e.contains("g.toml") && e.contains(key), "{key}: {e}");
    }
}

#[test]
fn a_replicate_changes_the_run_id_and_nothing_else() {
    let grid = Grid::parse(
        "name = 'g'\n[base]\n\"maql.episodes\" = 30\neval.checkpoints = 2\n[axes]\n\
         scenario = ['2v2-toy']\nalgorithm = ['maql']\nreplicate = [1, 2]\n",
        "g.toml",
        &[],
    )
    .unwrap();
    assert_eq!(grid.runs.len(), 2);
    let (a, b) = (&grid.runs[0], &grid.runs[1]);
    assert_ne!(a.ids.run_id, b.ids.run_id);
    assert!(a.ids.run_id.contains("replicate1"), "{}", a.ids.run_id);
    let observer = uavcj::learn::NullObserver;
    let run = |r: &uavcj::sweep::grid::GridRun| uavcj::run::run(&r.resolved, &observer).unwrap();
    let (x, y) = (run(a), run(b));
    assert_eq!(x.curves_without_timings(), y.curves_without_timings());
    assert_eq!(x.summary.without_timings(), y.summary.without_timings());
    // Not a repeat (the default): the key is not in the resolved config.
    let plain = grid_config("name = 'g'\n[base]\nscenario = '2v2-toy'\n");
    assert_eq!(plain.replicate, 0);
    let resolved = plain.resolve("g").unwrap();
    assert!(!resolved.resolved_toml().contains("replicate"));
    assert!(a.resolved.resolved_toml().contains("replicate = 1"));
}

#[test]
fn two_scenarios_with_one_name_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let text = |x: f64| {
        format!(
            "name = 'twin'\nred_start = [[0, 0]]\nred_end = [[1, 0]]\n\
             blue_start = [[{x}, 0], [{x}, 1]]\nblue_end = [[4, 0], [4, 1]]\n"
        )
    };
    let (a, b, c) = (
        dir.path().join("a.toml"),
        dir.path().join("b.toml"),
        dir.path().join("c.toml"),
    );
    std::fs::write(&a, text(5.0)).unwrap();
    std::fs::write(&b, text(6.0)).unwrap();
    std::fs::write(&c, text(5.0)).unwrap();
    let grid = |x: &Path, y: &Path| {
        format!(
            "name = 'g'\n[axes]\nscenario = [{:?}, {:?}]\nalgorithm = ['uniform']\n",
            x.display().to_string(),
            y.display().to_string()
        )
    };
    let e = Grid::parse(&grid(&a, &b), "g.toml", &[])
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("g.toml") && e.contains("twin") && e.contains("a.toml") && e.contains("b.toml"),
        "{e}"
    );
    // The same game under two paths is one game.
    let g = Grid::parse(&grid(&a, &c), "g.toml", &[]).unwrap();
    assert_eq!(g.runs.len(), 1);
}

#[test]
fn a_stored_config_replays_bit_for_bit() {
    // A run on a scenario file that is gone by the time of the replay: the
    // stored config (what `--print-config` prints and a run's config.toml
    // holds) carries the tracks.
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("pair.toml");
    std::fs::write(
        &file,
        "name = 'pair'\nred_start = [[0, 0]]\nred_end = [[5, 0]]\n\
         blue_start = [[15, 1], [15, 0]]\nblue_end = [[10, 1], [10, 0]]\n",
    )
    .unwrap();
    let config = RunConfig {
        scenario: file.display().to_string(),
        algorithm: Algorithm::Maql,
        ..RunConfig::default()
    }
    .with_overrides(&[
        "maql.episodes=30".into(),
        "eval.checkpoints=2".into(),
        "w_member=0.25".into(),
    ])
    .unwrap();
    let resolved = config.resolve("test").unwrap();
    let stored = resolved.resolved_toml();
    std::fs::remove_file(&file).unwrap();
    let replay = RunConfig::from_table(toml::from_str(&stored).unwrap(), "config.toml")
        .unwrap()
        .resolve("config.toml")
        .unwrap();
    assert_eq!(replay.resolved_toml(), stored);
    assert_eq!(record::run_id(&replay, &[]), record::run_id(&resolved, &[]));
    // `--print-config` lists every key (defaults too) and replays to the
    // same run id.
    let printed = resolved.print_toml();
    for key in [
        "# lp_form: not set, so the form the physics and size call for (factored)",
        "replicate = 0",
        "lp = \"ds\"",
        "# lp_solver: not set",
    ] {
        assert!(printed.contains(key), "{key}: {printed}");
    }
    let replay_printed = RunConfig::from_table(toml::from_str(&printed).unwrap(), "p.toml")
        .unwrap()
        .resolve("p.toml")
        .unwrap();
    assert_eq!(
        record::run_id(&replay_printed, &[]),
        record::run_id(&resolved, &[])
    );
    let observer = uavcj::learn::NullObserver;
    let a = uavcj::run::run(&resolved, &observer).unwrap();
    let b = uavcj::run::run(&replay, &observer).unwrap();
    assert_eq!(a.curves_without_timings(), b.curves_without_timings());
    assert_eq!(a.summary.without_timings(), b.summary.without_timings());

    // A built-in scenario replays too; stored tracks that no longer match
    // the scenario are an error naming the key.
    let builtin = RunConfig::default().resolve("t").unwrap().resolved_toml();
    let mut table: toml::Table = toml::from_str(&builtin).unwrap();
    RunConfig::from_table(table.clone(), "c.toml")
        .unwrap()
        .resolve("c.toml")
        .unwrap();
    let toml::Value::Table(data) = table.get_mut("scenario_data").unwrap() else {
        panic!("scenario_data is a table")
    };
    data.insert(
        "red_start".into(),
        toml::Value::try_from(vec![[0.5, 1.0], [0.3, 0.5], [0.0, 0.0]]).unwrap(),
    );
    let e = RunConfig::from_table(table, "c.toml")
        .unwrap()
        .resolve("c.toml")
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(e.contains("c.toml") && e.contains("scenario_data"), "{e}");
}
