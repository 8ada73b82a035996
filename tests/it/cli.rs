//! End-to-end tests of the `uavcj` binary: output shape, and every kind of
//! bad input giving a one-paragraph message, exit code 2 and no files.

use std::path::Path;
use std::process::{Command, Output};

fn uavcj(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_uavcj"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run uavcj")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Runs a command that must fail on input: exit 2, a message on stderr
/// containing every `needle`, nothing on stdout, nothing written.
fn rejects(args: &[&str], needles: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    for (name, text) in FILES {
        std::fs::write(dir.path().join(name), text).unwrap();
    }
    let o = uavcj(dir.path(), args);
    let err = stderr(&o);
    assert_eq!(
        o.status.code(),
        Some(2),
        "{args:?}: exit {:?}, stderr {err}",
        o.status
    );
    for n in needles {
        assert!(err.contains(n), "{args:?}: stderr lacks {n:?}: {err}");
    }
    assert!(o.stdout.is_empty(), "{args:?} printed to stdout");
    let mut left: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    left.sort();
    let mut want: Vec<_> = FILES.iter().map(|(n, _)| n.to_string()).collect();
    want.sort();
    assert_eq!(left, want, "{args:?} wrote files");
}

const GOOD: &str = "name = 'mine'\nred_start = [[0, 0], [0, 1]]\nred_end = [[0.5, 0], [0.5, 1]]\nblue_start = [[3, 0], [3, 0.8], [3, 1.6]]\nblue_end = [[2.5, 0], [2.5, 0.8], [2.5, 1.6]]\n";

const FILES: &[(&str, &str)] = &[
    ("good.toml", GOOD),
    (
        "broken.toml",
        "name = 'x'\nred_start = = [[0, 0]]\nred_end = []\n",
    ),
    (
        "extra.toml",
        "name = 'x'\nred_start = [[0, 0]]\nred_end = [[1, 0]]\nblue_start = [[5, 0], [5, 1]]\nblue_end = [[4, 0], [4, 1]]\nwind_speed = 3\n",
    ),
    (
        "badparam.toml",
        "name = 'x'\nred_start = [[0, 0]]\nred_end = [[1, 0]]\nblue_start = [[5, 0], [5, 1]]\nblue_end = [[4, 0], [4, 1]]\n[params]\ngamma = 1.5\n",
    ),
];

#[test]
fn solve_json_has_the_documented_fields() {
    let dir = tempfile::tempdir().unwrap();
    let o = uavcj(dir.path(), &["solve", "--scenario", "2v2-toy", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("one JSON object");
    assert_eq!(v["scenario"], "2v2-toy");
    assert_eq!(v["steps"], 5);
    assert_eq!(v["actions"], 4);
    assert_eq!(v["lp_method"], "ds");
    assert!(v["lp_solver"].is_string());
    assert!(v["solve_seconds"].is_number());
    let values = v["values"].as_array().unwrap();
    assert_eq!(values.len(), 5, "values[t] for t = 0..T-1");
    assert_eq!(values[0].as_array().unwrap().len(), 2);
    // SPEC §1.7.
    assert!((v["value_s0"].as_f64().unwrap() - 72.714689).abs() < 1e-5);
    assert!((values[0][1].as_f64().unwrap() - 72.726326).abs() < 1e-5);
    assert!((values[4][0].as_f64().unwrap() - 19.943536).abs() < 1e-5);
    let marg = v["red_marginals_s0"].as_array().unwrap();
    assert_eq!(marg.len(), 2);
    for row in marg {
        let s: f64 = row
            .as_array()
            .unwrap()
            .iter()
            .map(|p| p.as_f64().unwrap())
            .sum();
        assert!((s - 1.0).abs() < 1e-9);
    }
    assert!(
        std::fs::read_dir(dir.path()).unwrap().next().is_none(),
        "solve wrote files"
    );
}

#[test]
fn solve_text_from_a_file_with_overrides() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("good.toml"), GOOD).unwrap();
    let args = [
        "solve",
        "--scenario",
        "good.toml",
        "--lp",
        "ipm",
        "--set",
        "gamma=0.9",
        "--set",
        "initial_head=2",
    ];
    let o = uavcj(dir.path(), &args);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8(o.stdout).unwrap();
    for needle in [
        "scenario mine: 2 jammers vs 3 Blue nodes",
        "V*_0(s_0) =",
        "top joint actions",
        "J1→B",
    ] {
        assert!(out.contains(needle), "output lacks {needle:?}:\n{out}");
    }
    // The overrides reach the game: the JSON's resolved parameters, and its
    // value against the library's solve of the same game built directly.
    let o = uavcj(dir.path(), &[&args[..], &["--json"]].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["params"]["gamma"].as_f64(), Some(0.9));
    assert_eq!(v["params"]["initial_head"].as_u64(), Some(2));
    assert_eq!(v["initial_head"].as_u64(), Some(2));
    let mut scenario =
        uavcj::game::Scenario::load(dir.path().join("good.toml").to_str().unwrap()).unwrap();
    let default_game = uavcj::game::Game::new(scenario.clone()).unwrap();
    scenario.params.gamma = 0.9;
    scenario.params.initial_head = 2;
    let game = uavcj::game::Game::new(scenario).unwrap();
    let backend = uavcj::lp::Backend::for_method(uavcj::lp::LpMethod::Ipm);
    let eq = uavcj::referee::joint::solve_equilibrium(&game, backend).unwrap();
    let expected = eq.value(game.initial_state());
    let got = v["value_s0"].as_f64().unwrap();
    assert!(
        (got - expected).abs() <= 1e-9 * expected.abs(),
        "{got} vs {expected}"
    );
    let eq_default = uavcj::referee::joint::solve_equilibrium(&default_game, backend).unwrap();
    assert!((eq_default.value(default_game.initial_state()) - got).abs() > 1e-3);
}

#[test]
fn help_lists_every_option() {
    let dir = tempfile::tempdir().unwrap();
    let o = uavcj(dir.path(), &["--help"]);
    let out = String::from_utf8(o.stdout).unwrap();
    assert!(o.status.success() && out.contains("solve"), "{out}");
    let o = uavcj(dir.path(), &["solve", "--help"]);
    let out = String::from_utf8(o.stdout).unwrap();
    for flag in [
        "--scenario",
        "--lp",
        "--set",
        "--json",
        "gamma",
        "initial_head",
        "switch_cost",
    ] {
        assert!(out.contains(flag), "solve --help lacks {flag}:\n{out}");
    }
}

#[test]
fn unknown_scenario() {
    rejects(
        &["solve", "--scenario", "6v6"],
        &["6v6", "unknown scenario", "3v3"],
    );
    rejects(
        &["solve", "--scenario", "missing.toml"],
        &["missing.toml", "no such file"],
    );
}

#[test]
fn bad_scenario_files_name_the_file_and_what_is_wrong() {
    for (file, needles) in [
        // Malformed TOML: the file and the line.
        ("broken.toml", &["broken.toml", "line 2"][..]),
        // An unknown key.
        ("extra.toml", &["extra.toml", "wind_speed"]),
        // An out-of-range parameter in the [params] table.
        ("badparam.toml", &["badparam.toml", "gamma", "[0, 1)"]),
    ] {
        rejects(&["solve", "--scenario", file], needles);
    }
}

#[test]
fn bad_set_overrides() {
    let s = |kv: &'static str| ["solve", "--scenario", "3v3", "--set", kv];
    rejects(
        &s("wind=3"),
        &["--set wind=3", "unknown key `wind`", "speed_mps"],
    );
    rejects(&s("gamma=fast"), &["gamma", "number"]);
    rejects(&s("initial_head=0.5"), &["initial_head", "integer"]);
    rejects(&s("speed_mps=-5"), &["speed_mps", "> 0"]);
    rejects(&s("gamma=1"), &["gamma", "[0, 1)"]);
    rejects(&s("initial_head=3"), &["initial_head", "[0, 3)"]);
    rejects(&s("gamma"), &["key=value"]);
}

#[test]
fn bad_flags() {
    rejects(
        &["solve", "--scenario", "3v3", "--lp", "simplex"],
        &["simplex", "ds", "ipm"],
    );
    rejects(&["solve"], &["--scenario"]);
    // Seeds are stored as signed 64-bit integers: 2^63 is refused up front.
    rejects(
        &[
            "run",
            "--scenario",
            "2v2-toy",
            "--seed",
            "9223372036854775808",
        ],
        &["--seed", "9223372036854775808"],
    );
}

#[test]
fn solve_5v5_json() {
    let dir = tempfile::tempdir().unwrap();
    let o = uavcj(dir.path(), &["solve", "--scenario", "5v5", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("one JSON object");
    assert_eq!(
        (v["steps"].as_u64(), v["actions"].as_u64()),
        (Some(50), Some(3125))
    );
    let values = v["values"].as_array().unwrap();
    assert_eq!(values.len(), 50);
    assert!(values.iter().all(|row| row.as_array().unwrap().len() == 5));
    assert_eq!(v["value_s0"], values[0][0]);
    // Values fall towards the end of the horizon: fewer rewards remain.
    assert!(values[49][0].as_f64().unwrap() < values[0][0].as_f64().unwrap());
}

#[test]
fn solve_with_each_solver_reproduces_every_built_in_value() {
    let dir = tempfile::tempdir().unwrap();
    let value = |args: &[&str]| -> (f64, String) {
        let o = uavcj(dir.path(), args);
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        (
            v["value_s0"].as_f64().unwrap(),
            v["lp_solver"].as_str().unwrap().to_string(),
        )
    };
    for s in ["2v2-toy", "3v3", "4v4", "5v5"] {
        let (reference, solver) = value(&["solve", "--scenario", s, "--lp", "ds", "--json"]);
        assert_ne!(solver, "native");
        for args in [
            vec!["solve", "--scenario", s, "--lp-solver", "native", "--json"],
            vec!["solve", "--scenario", s, "--json"],
        ] {
            let (v, solver) = value(&args);
            assert_eq!(solver, "native", "{args:?}");
            assert!(
                (v - reference).abs() <= 1e-9 * reference.abs(),
                "{s}: {v} vs {reference}"
            );
        }
    }
    // A solver this build lacks is a usage error naming the feature.
    if !cfg!(feature = "highs") {
        let o = uavcj(
            dir.path(),
            &["solve", "--scenario", "3v3", "--lp-solver", "highs-ds"],
        );
        assert_eq!(o.status.code(), Some(2));
        assert!(stderr(&o).contains("--features highs"), "{}", stderr(&o));
    }
    let o = uavcj(
        dir.path(),
        &["solve", "--scenario", "3v3", "--lp-solver", "simplex9"],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("native"), "{}", stderr(&o));
    let o = uavcj(dir.path(), &["solve", "--help"]);
    let help = String::from_utf8(o.stdout).unwrap();
    for name in ["microlp", "clarabel", "highs-ds", "highs-ipm", "native"] {
        assert!(help.contains(name), "solve --help lacks {name}");
    }
}

/// Flags win over `--config`: a config written for a custom scenario
/// (with its stored tracks) runs on the scenario `--scenario` names.
#[test]
fn scenario_flag_wins_over_a_config_file() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("pair.toml"),
        "name = 'pair'\nred_start = [[0, 0]]\nred_end = [[5, 0]]\n\
         blue_start = [[15, 1], [15, 0]]\nblue_end = [[10, 1], [10, 0]]\n",
    )
    .unwrap();
    let o = uavcj(dir.path(), &["run", "--scenario", "pair.toml", "--print-config"]);
    assert!(o.status.success(), "{}", stderr(&o));
    std::fs::write(dir.path().join("c.toml"), &o.stdout).unwrap();
    let o = uavcj(
        dir.path(),
        &["run", "--config", "c.toml", "--scenario", "3v3", "--print-config"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let printed = String::from_utf8_lossy(&o.stdout);
    assert!(printed.contains("scenario = \"3v3\""), "{printed}");
    // The tracks are the built-in 3v3's (three jammers), not the pair's.
    let table: toml::Table = toml::from_str(&printed).unwrap();
    let red = table["scenario_data"]["red_start"].as_array().unwrap();
    assert_eq!(red.len(), 3);
}
