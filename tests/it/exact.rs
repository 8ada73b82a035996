//! The exact module against independent numbers: the SPEC §1.7 worked
//! example, and the defining properties of an equilibrium (zero
//! exploitability for both sides, non-negative exploitability for every
//! other policy).

use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use uavcj::game::{Game, Scenario, State};
use uavcj::lp::{Backend, LpMethod};
use uavcj::referee::joint::{
    PolicyTable, blue_best_response, blue_exploitability, evaluate, red_best_response,
    red_exploitability, solve_equilibrium,
};

fn game(name: &str) -> Game {
    Game::from_spec(name, &[]).unwrap()
}

/// A 2-jammer, 3-node scenario and its mirror (M ≠ N both ways).
fn uneven(m: usize, n: usize) -> Game {
    let pts = |x: f64, k: usize| -> String {
        let v: Vec<String> = (0..k)
            .map(|i| format!("[{x}, {}]", 0.4 * i as f64))
            .collect();
        format!("[{}]", v.join(", "))
    };
    let text = format!(
        "name = '{m}v{n}'\nred_start = {}\nred_end = {}\nblue_start = {}\nblue_end = {}\n[params]\nspeed_mps = 25\n",
        pts(0.0, m),
        pts(4.0, m),
        pts(15.0, n),
        pts(10.0, n)
    );
    Game::new(Scenario::from_toml(&text, "uneven").unwrap()).unwrap()
}

fn random_policy(game: &Game, width: usize, seed: u64) -> PolicyTable {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let table: Vec<Vec<f64>> = (0..game.steps() * game.blue_count())
        .map(|_| {
            let w: Vec<f64> = (0..width).map(|_| rng.random::<f64>().powi(3)).collect();
            let s: f64 = w.iter().sum();
            w.into_iter().map(|v| v / s).collect()
        })
        .collect();
    let n = game.blue_count();
    let f = |s: State| table[s.t * n + s.head].clone();
    if width == n {
        PolicyTable::blue_from_fn(game, f)
    } else {
        PolicyTable::red_from_fn(game, f)
    }
    .unwrap()
}

#[test]
fn worked_example_values_on_every_backend() {
    let g = game("2v2-toy");
    for &backend in Backend::compiled() {
        let eq = solve_equilibrium(&g, backend).unwrap();
        let v = |t, head| eq.value(State { t, head });
        assert!(
            (v(0, 0) - 72.714689).abs() < 1e-5,
            "{}: V*_0(0) = {}",
            backend.name(),
            v(0, 0)
        );
        assert!(
            (v(0, 1) - 72.726326).abs() < 1e-5,
            "{}: V*_0(1) = {}",
            backend.name(),
            v(0, 1)
        );
        assert!(
            (v(4, 0) - 19.943536).abs() < 1e-5,
            "{}: V*_4(0) = {}",
            backend.name(),
            v(4, 0)
        );
        assert_eq!(eq.values.row(5).to_vec(), vec![0.0, 0.0]);
        assert_eq!(eq.lp_solver, backend.name());
    }
}

#[test]
fn backends_agree_on_the_3v3_value_table() {
    let g = game("3v3");
    let tables: Vec<_> = Backend::compiled()
        .iter()
        .map(|&b| solve_equilibrium(&g, b).unwrap().values)
        .collect();
    for t in &tables[1..] {
        let diff = (t - &tables[0])
            .mapv(f64::abs)
            .fold(0.0f64, |a, &b| a.max(b));
        assert!(
            diff < 1e-6 * tables[0][[0, 0]].abs().max(1.0),
            "max difference {diff}"
        );
    }
}

#[test]
fn equilibrium_is_unexploitable_and_consistent() {
    for g in [game("2v2-toy"), game("3v3"), uneven(2, 3), uneven(3, 2)] {
        for method in [LpMethod::Ds, LpMethod::Ipm] {
            let eq = solve_equilibrium(&g, Backend::for_method(method)).unwrap();
            let s0 = g.initial_state();
            let scale = eq.value(s0).abs().max(1.0);
            let er = red_exploitability(&g, &eq, &eq.red).unwrap();
            let eb = blue_exploitability(&g, &eq, &eq.blue).unwrap();
            assert!(
                er.abs() < 1e-6 * scale,
                "{} {method:?}: Red exploitability {er}",
                g.name()
            );
            assert!(
                eb.abs() < 1e-6 * scale,
                "{} {method:?}: Blue exploitability {eb}",
                g.name()
            );
            // Playing the pair exactly gives the game value at every state.
            let j = evaluate(&g, &eq.red, &eq.blue).unwrap();
            let diff = (&j - &eq.values)
                .mapv(f64::abs)
                .fold(0.0f64, |a, &b| a.max(b));
            assert!(
                diff < 1e-6 * scale,
                "{}: J(π*, μ*) differs from V* by {diff}",
                g.name()
            );
        }
    }
}

#[test]
fn other_policies_are_exploitable() {
    let g = game("3v3");
    let eq = solve_equilibrium(&g, Backend::for_method(LpMethod::Ds)).unwrap();
    let scale = eq.value(g.initial_state());
    let uniform_red = PolicyTable::uniform(&g, g.num_actions());
    let uniform_blue = PolicyTable::uniform(&g, g.blue_count());
    for seed in 0..5 {
        let red = random_policy(&g, g.num_actions(), seed);
        let blue = random_policy(&g, g.blue_count(), 100 + seed);
        assert!(red_exploitability(&g, &eq, &red).unwrap() >= -1e-9 * scale);
        assert!(blue_exploitability(&g, &eq, &blue).unwrap() >= -1e-9 * scale);
    }
    assert!(red_exploitability(&g, &eq, &uniform_red).unwrap() > 0.0);
    assert!(blue_exploitability(&g, &eq, &uniform_blue).unwrap() > 0.0);
    // Always jamming Blue node 0 (every jammer targets B0, a = 0): Blue
    // moves its head elsewhere and Red loses a clear margin.
    let jam0 = PolicyTable::red_pure(&g, |_| 0).unwrap();
    let e = red_exploitability(&g, &eq, &jam0).unwrap();
    assert!(
        e > 1e-3 * scale,
        "always-jam-B0 exploitability {e} (value {scale})"
    );
}

#[test]
fn best_responses_are_consistent_with_evaluation() {
    let g = uneven(2, 3);
    let red = random_policy(&g, g.num_actions(), 7);
    let blue = random_policy(&g, g.blue_count(), 8);
    let (br_values, br_blue) = blue_best_response(&g, &red).unwrap();
    let j = evaluate(&g, &red, &br_blue).unwrap();
    assert!((&j - &br_values).mapv(f64::abs).iter().all(|d| *d < 1e-9));
    // Blue's best response does at least as well for Blue as a random Blue.
    let s0 = g.initial_state();
    assert!(br_values[[0, s0.head]] <= evaluate(&g, &red, &blue).unwrap()[[0, s0.head]] + 1e-12);
    let (br_values, br_red) = red_best_response(&g, &blue).unwrap();
    let j = evaluate(&g, &br_red, &blue).unwrap();
    assert!((&j - &br_values).mapv(f64::abs).iter().all(|d| *d < 1e-9));
}

#[test]
fn wrong_policies_are_errors() {
    let g = game("2v2-toy");
    let e = PolicyTable::red_from_fn(&g, |_| vec![0.5, 0.5, 0.5, 0.0]).unwrap_err();
    assert!(e.to_string().contains("Red policy at (t=0, h=0)"), "{e}");
    let e = PolicyTable::blue_from_fn(&g, |_| vec![1.0]).unwrap_err();
    assert!(e.to_string().contains("expected 2"), "{e}");
    let blue = PolicyTable::uniform(&g, 2);
    assert!(evaluate(&g, &blue, &blue).is_err());
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let g = game("4v4");
    let solve_with = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| solve_equilibrium(&g, Backend::for_method(LpMethod::Ds)).unwrap())
    };
    let (one, two) = (solve_with(1), solve_with(2));
    assert_eq!(one.values, two.values);
    assert_eq!(one.red, two.red);
    assert_eq!(one.blue, two.blue);
}
