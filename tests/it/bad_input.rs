//! The error contract, table-driven: every bad input — scenario files and
//! their fields, `--set` families, flags, grid files and their sections,
//! config files, results-directory states — exits 2 with a message naming
//! the file and the key, prints nothing on stdout, and writes or changes
//! nothing.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_uavcj");

fn uavcj(dir: &Path, args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run uavcj")
}

/// Every file under `dir` with its bytes (directories as empty entries).
fn snapshot(dir: &Path) -> BTreeMap<PathBuf, Option<Vec<u8>>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            let rel = p.strip_prefix(dir).unwrap().to_path_buf();
            let ft = e.file_type().unwrap();
            if ft.is_dir() {
                out.insert(rel, None);
                stack.push(p);
            } else if ft.is_file() {
                out.insert(rel, Some(std::fs::read(&p).unwrap()));
            } else {
                out.insert(rel, None);
            }
        }
    }
    out
}

/// A scenario with two jammers and three Blue nodes, `{RED}` / `{BLUE}`
/// replaced by the case's start points (ends are 0.5 km further on).
fn scenario(red: &str, blue: &str, extra: &str) -> String {
    let shift = |pts: &str, dx: f64| -> String {
        let nums: Vec<Vec<f64>> = pts
            .split("],")
            .map(|p| {
                p.trim_matches(|c| c == '[' || c == ']' || c == ' ')
                    .split(',')
                    .map(|x| x.trim().parse::<f64>().unwrap())
                    .collect()
            })
            .collect();
        let moved: Vec<String> = nums
            .iter()
            .map(|p| {
                let mut q: Vec<String> = p.iter().map(|v| v.to_string()).collect();
                q[0] = (p[0] + dx).to_string();
                format!("[{}]", q.join(", "))
            })
            .collect();
        format!("[{}]", moved.join(", "))
    };
    format!(
        "name = 'mine'\nred_start = [{red}]\nred_end = {}\nblue_start = [{blue}]\nblue_end = {}\n{extra}",
        shift(red, 0.5),
        shift(blue, -0.5)
    )
}

const RED: &str = "[0, 0], [0, 1]";
const BLUE: &str = "[3, 0], [3, 0.8], [3, 1.6]";

/// One case: files to create in a fresh directory, the command line, and
/// the texts the message must contain (the file and the key among them).
struct Case {
    files: Vec<(&'static str, Vec<u8>)>,
    args: Vec<String>,
    needles: Vec<&'static str>,
}

fn case(files: &[(&'static str, &str)], args: &str, needles: &[&'static str]) -> Case {
    let files = files
        .iter()
        .map(|(n, t)| (*n, t.as_bytes().to_vec()))
        .collect();
    bytes_case(files, args, needles)
}

/// [`case`] with files given as bytes (not UTF-8, or empty).
fn bytes_case(files: Vec<(&'static str, Vec<u8>)>, args: &str, needles: &[&'static str]) -> Case {
    Case {
        files,
        args: args.split_whitespace().map(str::to_string).collect(),
        needles: needles.to_vec(),
    }
}

/// A committed results dir, by absolute path.
fn committed(rel: &str) -> String {
    format!("{}/{rel}", env!("CARGO_MANIFEST_DIR"))
}

const GRID_OK: &str = "name = 'g'\n[axes]\nscenario = ['2v2-toy']\nalgorithm = ['maql']\n";

fn grid(body: &str) -> String {
    format!("name = 'g'\n{body}")
}

fn cases() -> Vec<Case> {
    let sc = |extra: &str| scenario(RED, BLUE, extra);
    let mut v = vec![
        // --- Scenario files: syntax, keys, shapes, values.
        case(
            &[("s.toml", "name = 'x'\nred_start = = 1\n")],
            "solve --scenario s.toml",
            &["s.toml", "line 2"],
        ),
        case(
            &[("s.toml", &sc("wind = 3\n"))],
            "solve --scenario s.toml",
            &["s.toml", "wind"],
        ),
        case(
            &[("s.toml", &scenario("[0, 0, 50], [0, 1]", BLUE, ""))],
            "solve --scenario s.toml",
            &["s.toml", "point 0 has 3 coordinates"],
        ),
        case(
            &[("s.toml", &scenario("[0], [0, 1]", BLUE, ""))],
            "solve --scenario s.toml",
            &["s.toml", "point 0 has 1 coordinate"],
        ),
        case(
            &[(
                "s.toml",
                &sc("").replace("red_end = [[0.5, 0], [0.5, 1]]", "red_end = [[0.5, 0]]"),
            )],
            "solve --scenario s.toml",
            &["s.toml", "red_end"],
        ),
        case(
            &[("s.toml", &scenario(RED, "[3, 0]", ""))],
            "solve --scenario s.toml",
            &["s.toml", "blue_start"],
        ),
        case(
            &[(
                "s.toml",
                "name = 'x'\nred_start = []\nred_end = []\nblue_start = [[3, 0], [3, 1]]\nblue_end = [[2, 0], [2, 1]]\n",
            )],
            "solve --scenario s.toml",
            &["s.toml", "red_start"],
        ),
        case(
            &[(
                "s.toml",
                &sc("").replace("[[0, 0], [0, 1]]", "[[inf, 0], [0, 1]]"),
            )],
            "solve --scenario s.toml",
            &["s.toml", "red_start", "not finite"],
        ),
        case(
            &[("s.toml", &sc("").replace("name = 'mine'", "name = 'a b'"))],
            "solve --scenario s.toml",
            &["s.toml", "name"],
        ),
        case(
            &[(
                "s.toml",
                &sc("").replace("name = 'mine'", "name = '.tmp-host-1-x'"),
            )],
            "solve --scenario s.toml",
            &["s.toml", "name"],
        ),
        case(
            &[("s.toml", &sc("[params]\ngamma = 1.5\n"))],
            "solve --scenario s.toml",
            &["s.toml", "gamma", "[0, 1)"],
        ),
        case(
            &[("s.toml", &sc("[params]\nwind = 1\n"))],
            "solve --scenario s.toml",
            &["s.toml", "wind"],
        ),
        case(
            &[("s.toml", &sc("[params]\nswitch_cost = 1e308\n"))],
            "solve --scenario s.toml",
            &["s.toml", "switch_cost"],
        ),
        case(
            &[("s.toml", &scenario("[3, 0], [0, 1]", BLUE, ""))],
            "solve --scenario s.toml",
            &["s.toml", "jammer 0 and Blue node 0", "km apart"],
        ),
        case(
            &[("s.toml", &scenario("[3.0000000001, 0], [0, 1]", BLUE, ""))],
            "solve --scenario s.toml",
            &["s.toml", "jammer 0 and Blue node 0", "0.001"],
        ),
        case(
            &[("s.toml", &scenario(RED, "[3, 0], [3, 0], [3, 1.6]", ""))],
            "solve --scenario s.toml",
            &["s.toml", "Blue nodes", "apart"],
        ),
        case(
            &[(
                "s.toml",
                "name = 'x'\nred_start = [[0, 0]]\nred_end = [[0, 0]]\nblue_start = [[3, 0], [3, 1]]\nblue_end = [[3, 0], [3, 1]]\n",
            )],
            "solve --scenario s.toml",
            &["s.toml", "horizon"],
        ),
        case(
            &[],
            "solve --scenario missing.toml",
            &["missing.toml", "no such file"],
        ),
        case(
            &[],
            "solve --scenario /dev/null",
            &["/dev/null", "not a regular file"],
        ),
        case(&[], "solve --scenario 9v9", &["9v9", "unknown scenario"]),
        case(&[], "solve --scenario line-0v3", &["line-0v3", "line-MvN"]),
        case(
            &[],
            "solve --form joint --scenario line-21v2",
            &["2^21", "joint Red actions", "--form factored"],
        ),
        // --- --set families: game parameters, learners, eval, solver, seed.
        case(
            &[],
            "solve --scenario 3v3 --set wind=3",
            &["--set wind=3", "wind"],
        ),
        case(
            &[],
            "solve --scenario 3v3 --set gamma=fast",
            &["gamma", "number"],
        ),
        case(
            &[],
            "solve --scenario 3v3 --set gamma=1",
            &["gamma", "[0, 1)"],
        ),
        case(
            &[],
            "solve --scenario 3v3 --set speed_mps=-5",
            &["speed_mps"],
        ),
        case(
            &[],
            "solve --scenario 3v3 --set initial_head=3",
            &["initial_head"],
        ),
        // The physics keys (SPEC §1.10).
        case(
            &[],
            "solve --scenario 3v3 --set physics=linear",
            &["physics", "jsr, outage, rate"],
        ),
        case(&[], "solve --scenario 3v3 --set physics=3", &["physics"]),
        case(
            &[],
            "solve --scenario 3v3 --set physics=outage --set jsr_threshold=0",
            &["jsr_threshold", "> 0"],
        ),
        case(
            &[],
            "solve --scenario 3v3 --set physics=outage --set jsr_threshold=-1",
            &["jsr_threshold"],
        ),
        case(
            &[],
            "solve --scenario 3v3 --set physics=rate --set snr_1km=nan",
            &["snr_1km"],
        ),
        case(
            &[],
            "solve --scenario 3v3 --set physics=rate --set snr_1km=inf",
            &["snr_1km"],
        ),
        case(
            &[],
            "solve --scenario 3v3 --set snr_1km=0",
            &["snr_1km", "> 0"],
        ),
        // The joint form named beyond its size is refused, naming it (the
        // partition form solves this game: tests/it/partition.rs).
        case(
            &[],
            "solve --scenario line-8v8 --set physics=outage --form joint",
            &["joint", "8^8"],
        ),
        case(
            &[],
            "solve --scenario 3v3 --set physics=rate --form factored",
            &["physics", "factored", "joint"],
        ),
        // The parts that assume a sum over jammers refuse, naming `physics`.
        case(
            &[],
            "run --scenario 2v2-toy --algorithm m2ac --set physics=outage --set lp_form=factored",
            &["physics", "factored", "lp_form = \"partition\""],
        ),
        case(
            &[],
            "run --scenario 2v2-toy --algorithm mmd --set physics=outage --set lp_form=joint",
            &["physics", "MMD", "additive"],
        ),
        case(
            &[],
            "run --scenario 2v2-toy --algorithm lsvi --set physics=rate --set lp_form=joint",
            &["physics", "LSVI"],
        ),
        case(
            &[],
            "run --scenario 2v2-toy --algorithm m2dqn --set physics=rate --set lp_form=joint",
            &["physics", "additive Q head", "m2dqn.head = \"dense\""],
        ),
        case(
            &[],
            "solve --scenario 3v3 --set switch_cost=1e308",
            &["switch_cost", "1e12"],
        ),
        case(
            &[],
            "solve --scenario 3v3 --set switch_cost=-1e308",
            &["switch_cost", "1e12"],
        ),
        case(
            &[],
            "solve --scenario 3v3 --set w_head=1e308",
            &["w_head", "jamming term"],
        ),
        case(
            &[],
            "solve --scenario 3v3 --set power_ratio=1e300",
            &["power_ratio", "jamming term"],
        ),
        case(&[], "solve --scenario 3v3 --set gamma", &["key=value"]),
        case(
            &[],
            "run --scenario 2v2-toy --algorithm m2ac --set m2ac.episodes=abc",
            &["m2ac.episodes", "abc"],
        ),
        case(
            &[],
            "run --scenario 2v2-toy --algorithm m2ac --set m2ac.nope=1",
            &["m2ac", "nope"],
        ),
        case(
            &[],
            "run --scenario 2v2-toy --algorithm maql --set maql.episodes=0",
            &["maql", "episodes"],
        ),
        case(
            &[],
            "run --scenario 2v2-toy --algorithm maql --set maql.epsilon_start=2",
            &["epsilon_start", "[0, 1]"],
        ),
        case(
            &[],
            "run --scenario 2v2-toy --set eval.checkpoints=-1",
            &["eval.checkpoints"],
        ),
        case(
            &[],
            "run --scenario 2v2-toy --set eval.nope=1",
            &["eval", "nope"],
        ),
        case(
            &[],
            "run --scenario 2v2-toy --set lp_solver=simplex",
            &["lp_solver", "simplex"],
        ),
        case(&[], "run --scenario 2v2-toy --set seed=-1", &["seed"]),
        case(
            &[],
            "run --scenario 2v2-toy --set switch_cost=1e308",
            &["switch_cost"],
        ),
        // --- Sizes: a run's joint-form tables are sized before allocating.
        case(
            &[],
            "run --scenario line-7v7 --algorithm maql",
            &["line-7v7", "run of maql", "GiB limit"],
        ),
        case(
            &[],
            "run --scenario line-7v7 --algorithm m2dqn --set m2dqn.head=dense",
            &["line-7v7", "run of m2dqn", "GiB limit"],
        ),
        case(
            &[],
            "run --scenario line-8v8 --algorithm m2ac --set lp_form=joint",
            &["line-8v8", "8^8", "joint form", "lp_form"],
        ),
        case(
            &[],
            "run --scenario line-8v8 --algorithm m2dqn",
            &["line-8v8", "8^8", "joint form", "m2dqn.lp_form"],
        ),
        // Values the f32 networks cannot train with are refused up front.
        case(&[], "run --scenario 3v3 --algorithm m2ac --set m2ac.value_scale=1e300", &["value_scale", "[1e-6, 1e6]"]),
        case(&[], "run --scenario 3v3 --algorithm m2ac --set m2ac.value_scale=1e-300", &["value_scale", "[1e-6, 1e6]"]),
        case(&[], "run --scenario 3v3 --algorithm m2ac --set m2ac.entropy_coef=1e300", &["entropy_coef", "[0, 1e3]"]),
        case(&[], "run --scenario 3v3 --algorithm m2dqn --set m2dqn.value_scale=1e-300", &["value_scale", "[1e-6, 1e6]"]),
        case(&[], "run --scenario 3v3 --algorithm m2dqn --set m2dqn.out_init_scale=1e300", &["out_init_scale", "[0, 1e3]"]),
        // The native solver named for a joint solve wider than it takes.
        case(&[], "solve --scenario line-2v9 --lp-solver native --form joint", &["lp_solver", "native", "N = 9"]),
        case(
            &[],
            "run --scenario 3v3 --algorithm m2dqn --set m2dqn.head=dense --set m2dqn.lp_form=factored",
            &["m2dqn", "lp_form", "additive"],
        ),
        // --- Flags.
        case(
            &[],
            "run --scenario 2v2-toy --seed 9223372036854775808",
            &["--seed", "9223372036854775808"],
        ),
        case(&[], "run --scenario 2v2-toy --algorithm sarsa", &["sarsa"]),
        case(
            &[],
            "run --scenario 2v2-toy --lp-solver simplex",
            &["simplex", "native"],
        ),
        case(
            &[],
            "solve --scenario 3v3 --lp simplex",
            &["simplex", "ds", "ipm"],
        ),
        case(
            &[("g.toml", GRID_OK)],
            "sweep g.toml --shard -1/2",
            &["--shard -1/2", "K/N"],
        ),
        case(
            &[("g.toml", GRID_OK)],
            "sweep g.toml --shard 0/2",
            &["--shard 0/2"],
        ),
        case(
            &[("g.toml", GRID_OK)],
            "sweep g.toml --shard 3/2",
            &["--shard 3/2"],
        ),
        case(
            &[("g.toml", GRID_OK)],
            "sweep g.toml --jobs 0",
            &["--jobs 0"],
        ),
        case(
            &[("g.toml", GRID_OK)],
            "sweep g.toml --jobs 100000",
            &["--jobs 100000", "cores"],
        ),
        case(
            &[("g.toml", GRID_OK)],
            "sweep g.toml --set maql.nope=1",
            &["maql", "nope"],
        ),
        // --- Grid files: sections and keys.
        case(
            &[("g.toml", &format!("{GRID_OK}bogus = 1\n"))],
            "sweep g.toml",
            &["g.toml", "bogus"],
        ),
        case(
            &[("g.toml", "name = 'g'\nbogus = 1\n")],
            "sweep g.toml",
            &["g.toml", "bogus"],
        ),
        case(
            &[("g.toml", &grid("[axes]\nseed = [1]\nseed = [2]\n"))],
            "sweep g.toml",
            &["g.toml", "duplicate key `seed`", "line 4"],
        ),
        case(
            &[("g.toml", &grid("[axes]\nseed = []\n"))],
            "sweep g.toml",
            &["g.toml", "axes.seed"],
        ),
        case(
            &[("g.toml", &grid("[axes]\nseed = 3\n"))],
            "sweep g.toml",
            &["g.toml", "axes.seed"],
        ),
        case(
            &[("g.toml", &grid("[axes]\nalgorithm = ['sarsa']\n"))],
            "sweep g.toml",
            &["g.toml", "axes.algorithm"],
        ),
        case(
            &[("g.toml", &grid("[axes]\nw_member = [0.5, -1.0]\n"))],
            "sweep g.toml",
            &["g.toml", "w_member"],
        ),
        case(
            &[("g.toml", &grid("[base]\nnope = 1\n"))],
            "sweep g.toml",
            &["g.toml", "base.nope"],
        ),
        case(
            &[("g.toml", &grid("[base]\n\"maql.episodes\" = 'many'\n"))],
            "sweep g.toml",
            &["g.toml", "maql.episodes"],
        ),
        case(
            &[(
                "g.toml",
                &format!("{GRID_OK}[per_scenario.'5v5']\n\"maql.episodes\" = 3\n"),
            )],
            "sweep g.toml",
            &["g.toml", "per_scenario.5v5"],
        ),
        case(
            &[("g.toml", "name = '../up'\n")],
            "sweep g.toml",
            &["g.toml", "name"],
        ),
        case(
            &[(
                "g.toml",
                &grid("[axes]\nseed = [1]\n[[group]]\naxes = { seed = [2] }\n"),
            )],
            "sweep g.toml",
            &["g.toml", "axes"],
        ),
        case(
            &[("g.toml", &grid("[[group]]\nbase = { nope = 1 }\n"))],
            "sweep g.toml",
            &["g.toml", "group[1].base.nope"],
        ),
        case(
            &[(
                "g.toml",
                &grid(&format!(
                    "[axes]\nseed = [{}]\n",
                    (0..20_001)
                        .map(|i| i.to_string())
                        .collect::<Vec<_>>()
                        .join(", ")
                )),
            )],
            "sweep g.toml --dry-run",
            &["g.toml", "axes", "20000"],
        ),
        case(
            &[
                ("a.toml", &sc("")),
                ("b.toml", &sc("").replace("[3, 1.6]", "[3, 1.9]")),
                (
                    "g.toml",
                    &grid("[axes]\nscenario = ['a.toml', 'b.toml']\nalgorithm = ['uniform']\n"),
                ),
            ],
            "sweep g.toml",
            &["g.toml", "same name", "mine"],
        ),
        case(
            &[("g.toml", &grid("[axes]\nscenario = ['nowhere.toml']\n"))],
            "sweep g.toml",
            &["g.toml", "nowhere.toml", "no such file"],
        ),
        case(&[], "sweep missing.toml", &["missing.toml", "no such file"]),
        // --- Run config files.
        case(
            &[("c.toml", "seed = 1\nbogus = 2\n")],
            "run --config c.toml",
            &["c.toml", "bogus"],
        ),
        case(
            &[("c.toml", "seed = = 1\n")],
            "run --config c.toml",
            &["c.toml", "line 1"],
        ),
        case(
            &[("c.toml", "[m2ac]\nepisodes = 'x'\n")],
            "run --config c.toml",
            &["c.toml", "m2ac.episodes"],
        ),
        case(
            &[],
            "run --config nope.toml",
            &["nope.toml", "no such file"],
        ),
        // --- Results directories.
        case(
            &[("out/x.txt", "keep")],
            "run --scenario 2v2-toy --algorithm uniform --out out",
            &["--out out", "not empty"],
        ),
        case(
            &[("out", "a file")],
            "run --scenario 2v2-toy --algorithm uniform --out out",
            &["--out out", "not a directory"],
        ),
        // Output paths under a file or where nothing can be written are
        // refused before any work (a run's training is not thrown away).
        case(
            &[("afile", "x")],
            "run --scenario 2v2-toy --algorithm m2ac --out afile/sub",
            &["--out afile/sub", "afile is a file"],
        ),
        case(
            &[],
            "run --scenario 2v2-toy --algorithm m2ac --out /proc/uavcj-out",
            &["--out /proc/uavcj-out", "cannot be written"],
        ),
        case(
            &[("g.toml", GRID_OK), ("afile", "x")],
            "sweep g.toml --out afile",
            &["--out afile", "not a directory"],
        ),
        case(
            &[("g.toml", GRID_OK), ("afile", "x")],
            "sweep g.toml --out afile/r",
            &["--out afile/r", "afile is a file"],
        ),
        case(
            &[("g.toml", GRID_OK), ("r/g", "x")],
            "sweep g.toml --out r",
            &["r/g", "not a directory"],
        ),
        case(
            &[(
                "g.toml",
                &grid("figures_dir = '/proc/uavcj-figs'\n[axes]\nscenario = ['2v2-toy']\n"),
            )],
            "sweep g.toml",
            &["g.toml", "figures_dir", "/proc/uavcj-figs"],
        ),
        case(
            &[("afile", "x")],
            &format!("figures {} --out afile", committed("results/physics")),
            &["--out afile", "not a directory"],
        ),
        case(
            &[("afile", "x")],
            &format!("figures {} --out afile/sub", committed("results/physics")),
            &["--out afile/sub", "afile is a file"],
        ),
        case(
            &[],
            &format!("figures {} --out /proc/uavcj-figures", committed("results/physics")),
            &["--out /proc/uavcj-figures", "cannot be written"],
        ),
        case(&[], "merge nothere", &["nothere", "cannot be read"]),
        // A custom scenario never passes as a built-in: a built-in name
        // with other tracks, or the generated scenarios' prefix.
        case(
            &[("s.toml", &sc("").replace("name = 'mine'", "name = '3v3'"))],
            "solve --scenario s.toml",
            &["s.toml", "name", "3v3", "built-in"],
        ),
        case(
            &[("s.toml", &sc("").replace("name = 'mine'", "name = 'line-2v3'"))],
            "solve --scenario s.toml",
            &["s.toml", "name", "line-2v3", "built-in"],
        ),
        case(
            &[("s.toml", &sc("").replace("name = 'mine'", "name = 'line-x'"))],
            "solve --scenario s.toml",
            &["s.toml", "name", "reserved"],
        ),
        case(
            &[(
                "s.toml",
                &sc("").replace("[[0, 0], [0, 1]]", "[[1e16, 0], [0, 1]]"),
            )],
            "solve --scenario s.toml",
            &["s.toml", "red_start", "10000 km"],
        ),
        case(&[], "solve --scenario line-1v1", &["line-1v1", "2 ≤ N"]),
        // Sizes are checked before anything is allocated: networks,
        // buffers and evaluation samples, in a run and in a grid (which
        // then trains nothing, takes no lock and writes nothing).
        case(
            &[],
            "run --scenario 3v3 --set m2ac.actor.hidden=[100000000,100000000]",
            &["m2ac.actor.hidden", "GiB", "8 GiB limit"],
        ),
        case(
            &[],
            "run --scenario 3v3 --algorithm m2dqn --set m2dqn.net.hidden=[100000000,100000000]",
            &["m2dqn.net.hidden", "8 GiB limit"],
        ),
        case(
            &[],
            "run --scenario 3v3 --set eval.forecast_episodes=10000000000000",
            &["eval.forecast_episodes", "8 GiB limit"],
        ),
        case(
            &[],
            "run --scenario 3v3 --set eval.latency_episodes=10000000000000 --print-config",
            &["eval.latency_episodes", "8 GiB limit"],
        ),
        case(
            &[(
                "g.toml",
                "name = 'g'\n[axes]\nscenario = ['2v2-toy']\n\
                 \"m2ac.actor.hidden\" = [[8], [100000000, 100000000]]\n",
            )],
            "sweep g.toml",
            &["g.toml", "m2ac.actor.hidden", "8 GiB limit"],
        ),
        case(
            &[(
                "g.toml",
                "name = 'g'\n[axes]\nscenario = ['2v2-toy']\n\
                 \"m2ac.actor.hidden\" = [[8], [100000000, 100000000]]\n",
            )],
            "sweep g.toml --dry-run",
            &["g.toml", "m2ac.actor.hidden", "8 GiB limit"],
        ),
        // A bad --set is blamed on the assignment, not on the grid file.
        case(
            &[("g.toml", GRID_OK)],
            "sweep g.toml --set maql.episodes=0",
            &["--set maql.episodes=0", "at least 1"],
        ),
        case(
            &[],
            "run --scenario 2v2-toy --set seed=9223372036854775808",
            &["--set seed=9223372036854775808", "2^63 − 1 = 9223372036854775807"],
        ),
        case(
            &[],
            "run --scenario 2v2-toy --set speed_mps=1e-300",
            &["horizon", "e30", "too long"],
        ),
        // Command-line parse errors: one line and where the help is.
        case(&[], "run --bogus", &["--bogus", "uavcj run --help"]),
        case(&[], "bogus", &["bogus", "uavcj --help"]),
        case(&[], "sweep", &["GRID.toml", "uavcj sweep --help"]),
        // A grid without axes, or a group without axes.
        case(&[("g.toml", "name = 'g'\n")], "sweep g.toml", &["g.toml", "`axes`", "at least one axis"]),
        case(
            &[("g.toml", "name = 'g'\n[[group]]\n[[group]]\n[group.axes]\nseed = [1]\n")],
            "sweep g.toml",
            &["g.toml", "group[1].axes", "at least one axis"],
        ),
        case(&[("r/x.txt", "")], "merge r", &["r", "neither a grid dir"]),
        case(&[("r/x.txt", "")], "report r", &["r"]),
    ];
    // A grid dir owned by another grid file with the same name, and one
    // held by a live sweep (pid 1 on this host).
    v.push(case(
        &[
            ("other.toml", GRID_OK),
            ("g.toml", GRID_OK),
            ("r/g/grid_source.txt", "../../other.toml\n"),
        ],
        "sweep g.toml --out r",
        &[
            "g.toml",
            "another grid file with the same name",
            "other.toml",
            "--replace-grid",
        ],
    ));
    let host: String = std::fs::read_to_string("/proc/sys/kernel/hostname")
        .unwrap_or_default()
        .trim()
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '-' })
        .collect();
    v.push(bytes_case(
        vec![
            ("g.toml", GRID_OK.as_bytes().to_vec()),
            ("r/g/.lock-all", format!("{host} 1").into_bytes()),
        ],
        "sweep g.toml --out r",
        &["r/g", "another sweep is using this grid dir", "pid 1"],
    ));
    // Files that are not UTF-8 text, and a directory given as a file.
    for (files, args, needles) in [
        (
            vec![("s.toml", vec![b'n', b'a', 0xff, 0xfe, b'\n'])],
            "solve --scenario s.toml",
            ["s.toml", "UTF-8"],
        ),
        (
            vec![("g.toml", vec![0xc3, 0x28])],
            "sweep g.toml",
            ["g.toml", "UTF-8"],
        ),
        (
            vec![("d.toml/x", Vec::new())],
            "solve --scenario d.toml",
            ["d.toml", "is a directory"],
        ),
        (
            vec![("d.toml/x", Vec::new())],
            "run --config d.toml",
            ["d.toml", "is a directory"],
        ),
    ] {
        v.push(bytes_case(files, args, &needles));
    }
    v
}

#[test]
fn every_bad_input_exits_2_names_file_and_key_and_changes_nothing() {
    let all = cases();
    assert!(all.len() >= 50, "{} cases", all.len());
    let mut failures = Vec::new();
    for (i, c) in all.iter().enumerate() {
        let dir = tempfile::tempdir().unwrap();
        for (name, bytes) in &c.files {
            let p = dir.path().join(name);
            std::fs::create_dir_all(p.parent().unwrap()).unwrap();
            std::fs::write(&p, bytes).unwrap();
        }
        let before = snapshot(dir.path());
        let args: Vec<&str> = c.args.iter().map(String::as_str).collect();
        let o = uavcj(dir.path(), &args);
        let err = String::from_utf8_lossy(&o.stderr);
        let mut problems = Vec::new();
        if o.status.code() != Some(2) {
            problems.push(format!("exit {:?}", o.status.code()));
        }
        for n in &c.needles {
            if !err.contains(n) {
                problems.push(format!("no {n:?}"));
            }
        }
        if err.contains("panicked") {
            problems.push("panic".into());
        }
        if err.contains("Usage:") || err.contains("For more information") {
            problems.push("a usage block after the message".into());
        }
        if !o.stdout.is_empty() {
            problems.push("printed to stdout".into());
        }
        if snapshot(dir.path()) != before {
            problems.push("changed files".into());
        }
        if !problems.is_empty() {
            failures.push(format!(
                "case {i} `{}`: {}\n    stderr: {}",
                c.args.join(" "),
                problems.join(", "),
                err.trim()
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
