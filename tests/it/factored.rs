//! The factored form (SPEC §1.8) against independent references: the joint
//! LP (values, and the factored strategies judged in the joint game), the
//! closed form of 2×2 games (one jammer, two nodes), the paper's 3v3 as
//! `line-3v3`, and size refusals that return before allocating.

use ndarray::Array2;
use uavcj::game::scenario::Scenario;
use uavcj::game::{Game, State};
use uavcj::lp::Backend;
use uavcj::referee::joint::{self, stage_matrix};
use uavcj::referee::{factored, product};

fn game(name: &str) -> Game {
    Game::from_spec(name, &[]).unwrap()
}

/// Factored and joint values agree at every state, and at every state the
/// factored Red marginals (as a product policy) and Blue strategy certify
/// the value in the joint stage game.
#[test]
fn factored_equals_joint_and_its_strategies_are_minimax_in_the_joint_game() {
    for name in ["2v2-toy", "3v3", "4v4", "5v5", "line-6v6"] {
        let g = game(name);
        let (m, n) = (g.red_count(), g.blue_count());
        let joint = joint::solve_equilibrium(&g, Backend::referee(n)).unwrap();
        let fact = factored::solve_equilibrium(&g, factored::default_backend(&g)).unwrap();
        let scale = joint.values[[0, g.initial_state().head]].abs();
        for t in 0..g.steps() {
            for h in 0..n {
                let (vj, vf) = (joint.values[[t, h]], fact.values[[t, h]]);
                assert!(
                    (vj - vf).abs() <= 1e-9 * scale,
                    "{name} ({t},{h}): {vj} vs {vf}"
                );
            }
        }
        // The joint stage game at a few states of every step, built on the
        // factored values one step later.
        for t in (0..g.steps()).step_by(if name == "line-6v6" { 7 } else { 1 }) {
            let next = fact.values.row(t + 1).to_vec();
            for h in 0..n {
                let s = State { t, head: h };
                let gm: Array2<f64> = stage_matrix(&g, s, &next);
                let marg = fact.marginals(&g, s);
                let y = fact.blue_at(&g, s);
                // x(a) = Π_i P(jammer i targets a_i).
                let x: Vec<f64> = (0..g.num_actions())
                    .map(|a| {
                        g.decode(a)
                            .iter()
                            .enumerate()
                            .map(|(i, &k)| marg[i * n + k])
                            .product()
                    })
                    .collect();
                let lower = (0..n)
                    .map(|b| x.iter().zip(gm.column(b)).map(|(p, e)| p * e).sum::<f64>())
                    .fold(f64::INFINITY, f64::min);
                let upper = gm
                    .rows()
                    .into_iter()
                    .map(|r| r.iter().zip(y).map(|(e, p)| e * p).sum::<f64>())
                    .fold(f64::NEG_INFINITY, f64::max);
                let v = fact.values[[t, h]];
                let tol = 1e-9 * scale;
                assert!(
                    lower >= v - tol && upper <= v + tol,
                    "{name} ({t},{h}): {lower} ≤ {v} ≤ {upper}"
                );
                assert!((marg.iter().sum::<f64>() - m as f64).abs() < 1e-12);
            }
        }
    }
}

/// One jammer against two nodes: every stage game is 2×2, whose value has
/// a closed form (a saddle point, or (ad − bc)/(a + d − b − c)).
#[test]
fn one_jammer_reduces_to_two_by_two_games_with_a_closed_form() {
    let text = "name = 'one-vs-two'\nred_start = [[0, 0.5]]\nred_end = [[5, 0.5]]\n\
                blue_start = [[15, 1], [14.7, 0]]\nblue_end = [[10, 1], [9.7, 0]]\n";
    let g = Game::new(Scenario::from_toml(text, "1v2").unwrap()).unwrap();
    let fact = factored::solve_equilibrium(&g, factored::default_backend(&g)).unwrap();
    for t in 0..g.steps() {
        for h in 0..2 {
            let e = |k: usize, b: usize| {
                g.jam_term(t, 0, k, b) + g.switch_term(h, b) + g.gamma() * fact.values[[t + 1, b]]
            };
            let (a, b, c, d) = (e(0, 0), e(0, 1), e(1, 0), e(1, 1));
            let maximin = a.min(b).max(c.min(d));
            let minimax = a.max(c).min(b.max(d));
            let value = if maximin == minimax {
                maximin
            } else {
                (a * d - b * c) / (a + d - b - c)
            };
            let got = fact.values[[t, h]];
            assert!(
                (got - value).abs() <= 1e-9 * value.abs(),
                "({t},{h}): {got} vs {value}"
            );
        }
    }
}

#[test]
fn line_3v3_is_the_papers_3v3() {
    let (line, paper) = (game("line-3v3"), game("3v3"));
    let (a, b) = (line.scenario(), paper.scenario());
    assert_eq!(
        (&a.red_start, &a.red_end, &a.blue_start, &a.blue_end),
        (&b.red_start, &b.red_end, &b.blue_start, &b.blue_end)
    );
    let backend = factored::default_backend(&paper);
    let (x, y) = (
        factored::solve_equilibrium(&line, backend).unwrap(),
        factored::solve_equilibrium(&paper, backend).unwrap(),
    );
    assert_eq!(x.values, y.values);
}

#[test]
fn the_factored_solve_does_not_depend_on_the_thread_count() {
    let g = game("line-10v6");
    let solve = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| factored::solve_equilibrium(&g, factored::default_backend(&g)).unwrap())
    };
    let (one, two) = (solve(1), solve(2));
    assert_eq!(one.values, two.values);
    assert_eq!(one.red, two.red);
    assert_eq!(one.blue, two.blue);
}

/// Sizes beyond a form are refused by a check on the sizes, before any
/// table is allocated: the joint form past 2^20 joint actions, and any game
/// whose T·M·N² jamming terms would not fit.
#[test]
fn impossible_sizes_are_refused_before_allocating() {
    let big = game("line-8v8"); // 8^8 = 16.7 M joint actions
    let err = joint::solve_equilibrium(&big, Backend::Native).unwrap_err();
    assert!(err.is_input(), "{err}");
    assert!(err.to_string().contains("8^8"), "{err}");
    // The factored form solves it.
    let fact = factored::solve_equilibrium(&big, factored::default_backend(&big)).unwrap();
    assert!(fact.values[[0, 0]] > 0.0);
    // 300 × 300 over 50 steps: 1.35e9 jamming terms.
    let err = Game::new(Scenario::line(300, 300)).unwrap_err();
    assert!(
        err.is_input() && err.to_string().contains("T·M·N²"),
        "{err}"
    );
}

/// A mixed product policy and a mixed Blue policy that vary by state.
fn mixed_policies(g: &Game) -> (product::ProductPolicy, joint::PolicyTable) {
    let (m, n) = (g.red_count(), g.blue_count());
    let red = product::ProductPolicy::from_fn(g, |s| {
        let mut x = Vec::with_capacity(m * n);
        for i in 0..m {
            let w: Vec<f64> = (0..n)
                .map(|k| 1.0 + ((s.t * 31 + s.head * 17 + i * 7 + k * 3) % 5) as f64)
                .collect();
            let total: f64 = w.iter().sum();
            x.extend(w.iter().map(|v| v / total));
        }
        x
    })
    .unwrap();
    let blue = joint::PolicyTable::blue_from_fn(g, |s| {
        let w: Vec<f64> = (0..n)
            .map(|b| 1.0 + ((s.t * 13 + s.head * 5 + b * 11) % 7) as f64)
            .collect();
        let total: f64 = w.iter().sum();
        w.iter().map(|v| v / total).collect()
    })
    .unwrap();
    (red, blue)
}

/// Product-policy evaluation and both best responses equal the joint-form
/// computations on the expanded product policy (enumeration over N^M).
#[test]
fn product_policies_are_judged_as_their_joint_expansion() {
    for name in ["2v2-toy", "3v3", "4v4", "5v5"] {
        let g = game(name);
        let (red, blue) = mixed_policies(&g);
        let joint = red.to_joint(&g).unwrap();
        let close = |a: &Array2<f64>, b: &Array2<f64>, what: &str| {
            let scale = b.iter().fold(1.0f64, |m, v| m.max(v.abs()));
            for (x, y) in a.iter().zip(b) {
                assert!((x - y).abs() <= 1e-10 * scale, "{name} {what}: {x} vs {y}");
            }
        };
        close(
            &product::evaluate(&g, &red, &blue).unwrap(),
            &joint::evaluate(&g, &joint, &blue).unwrap(),
            "J(π, μ)",
        );
        let (bf, bpol) = product::blue_best_response(&g, &red).unwrap();
        let (bj, _) = joint::blue_best_response(&g, &joint).unwrap();
        close(&bf, &bj, "Blue's best response");
        // Blue's best-response policy earns its value against π.
        close(
            &product::evaluate(&g, &red, &bpol).unwrap(),
            &bj,
            "J(π, BR)",
        );
        let (rf, rpol) = product::red_best_response(&g, &blue).unwrap();
        let (rj, _) = joint::red_best_response(&g, &blue).unwrap();
        close(&rf, &rj, "Red's best response");
        close(
            &product::evaluate(&g, &rpol, &blue).unwrap(),
            &rj,
            "J(BR, μ)",
        );
    }
}

/// Both best responses against brute force on 2v2-toy (T = 5, N = 2: 10
/// states): Blue's against every one of its 2^10 deterministic policies,
/// Red's against every one of its 4^10 deterministic joint policies, each
/// evaluated exactly by the joint-form code.
#[test]
fn both_best_responses_match_brute_force_on_the_toy() {
    let g = game("2v2-toy");
    let (red, blue) = mixed_policies(&g);
    let s0 = g.initial_state();
    let states = g.steps() * g.blue_count();
    let joint_red = red.to_joint(&g).unwrap();
    let mut blue_best = f64::INFINITY;
    for code in 0..(1usize << states) {
        let pol = joint::PolicyTable::blue_pure(&g, |s| (code >> (s.t * 2 + s.head)) & 1).unwrap();
        let j = joint::evaluate(&g, &joint_red, &pol).unwrap()[[s0.t, s0.head]];
        blue_best = blue_best.min(j);
    }
    let (bf, _) = product::blue_best_response(&g, &red).unwrap();
    assert!((bf[[s0.t, s0.head]] - blue_best).abs() <= 1e-10 * blue_best.abs());

    let mut red_best = f64::NEG_INFINITY;
    for code in 0..(1usize << (2 * states)) {
        let pol =
            joint::PolicyTable::red_pure(&g, |s| (code >> (2 * (s.t * 2 + s.head))) & 3).unwrap();
        let j = joint::evaluate(&g, &pol, &blue).unwrap()[[s0.t, s0.head]];
        red_best = red_best.max(j);
    }
    let (rf, _) = product::red_best_response(&g, &blue).unwrap();
    assert!((rf[[s0.t, s0.head]] - red_best).abs() <= 1e-10 * red_best.abs());
}

/// The factored equilibrium's own strategies are unexploitable on both
/// sides (to the certificate tolerance) at sizes the joint form cannot take.
#[test]
fn the_factored_equilibrium_is_unexploitable_at_any_size() {
    for name in ["3v3", "line-8v8", "line-12v12"] {
        let g = game(name);
        let eq = factored::solve_equilibrium(&g, factored::default_backend(&g)).unwrap();
        let s0 = g.initial_state();
        let v = eq.value(s0);
        let red = product::ProductPolicy::from_equilibrium(&g, &eq).unwrap();
        let blue = joint::PolicyTable::blue_from_fn(&g, |s| eq.blue_at(&g, s).to_vec()).unwrap();
        let er = product::red_exploitability(&g, v, &red).unwrap();
        let eb = product::blue_exploitability(&g, v, &blue).unwrap();
        assert!(
            er.abs() <= 1e-7 * v && eb.abs() <= 1e-7 * v,
            "{name}: {er} {eb}"
        );
        // A uniform Red is exploitable.
        let n = g.blue_count();
        let uniform =
            product::ProductPolicy::from_fn(&g, |_| vec![1.0 / n as f64; g.red_count() * n])
                .unwrap();
        assert!(product::red_exploitability(&g, v, &uniform).unwrap() > 1e-3 * v);
    }
}

/// V* of a scenario at the default parameters by an independent reading of
/// SPEC §1.2–1.8: positions, signal distances and c_t(i, k, b) computed
/// here from the tracks, and each stage game solved as the factored LP over
/// Red's per-jammer marginals (M·N + 1 variables), with good_lp's simplex:
/// no game tables, no row generation, no native solver.
fn marginal_lp_values(sc: &Scenario) -> Array2<f64> {
    use good_lp::{Expression, ProblemVariables, Solution, SolverModel, variable};
    let (power_ratio, alpha, w_head, w_member, switch_cost, gamma) = (100.0, 2.0, 1.0, 0.5, 0.5, 0.99);
    let ell: f64 = 5.0 * 20.0 / 1000.0;
    let dist = |p: [f64; 2], q: [f64; 2]| ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt();
    let tracks = |s: &[[f64; 2]], e: &[[f64; 2]]| -> Vec<([f64; 2], [f64; 2])> {
        s.iter().copied().zip(e.iter().copied()).collect()
    };
    let (red, blue) = (tracks(&sc.red_start, &sc.red_end), tracks(&sc.blue_start, &sc.blue_end));
    let longest = red.iter().chain(&blue).map(|&(s, e)| dist(s, e)).fold(0.0, f64::max);
    let steps = (longest / ell).round() as usize;
    let at = |(s, e): ([f64; 2], [f64; 2]), t: usize| {
        let l = dist(s, e);
        if l == 0.0 {
            return s;
        }
        let f = (ell * t as f64).min(l) / l;
        [s[0] + (e[0] - s[0]) * f, s[1] + (e[1] - s[1]) * f]
    };
    let (m, n) = (red.len(), blue.len());
    let mut values = Array2::zeros((steps + 1, n));
    for t in (0..steps).rev() {
        let r: Vec<_> = red.iter().map(|&tr| at(tr, t)).collect();
        let bl: Vec<_> = blue.iter().map(|&tr| at(tr, t)).collect();
        // c(i, k, b): jammer i on node k while b is the head.
        let c = |i: usize, k: usize, b: usize| {
            let sig = if k == b {
                (0..n).map(|j| dist(bl[b], bl[j])).fold(0.0, f64::max)
            } else {
                dist(bl[k], bl[b])
            };
            let w = if k == b { w_head } else { w_member };
            w * power_ratio * (sig / dist(r[i], bl[k])).powf(alpha)
        };
        for h in 0..n {
            let mut vars = ProblemVariables::new();
            let x: Vec<_> = (0..m * n).map(|_| vars.add(variable().min(0.0).max(1.0))).collect();
            let v = vars.add(variable());
            let mut problem = vars.maximise(v).using(good_lp::microlp);
            for b in 0..n {
                let d = if b != h { switch_cost } else { 0.0 } + gamma * values[[t + 1, b]];
                let mut pay = Expression::from(d);
                for i in 0..m {
                    for k in 0..n {
                        pay += c(i, k, b) * x[i * n + k];
                    }
                }
                problem = problem.with((pay - v).geq(0.0));
            }
            for i in 0..m {
                let sum: Expression = (0..n).map(|k| x[i * n + k]).sum();
                problem = problem.with(sum.eq(1.0));
            }
            values[[t, h]] = problem.solve().unwrap().value(v);
        }
    }
    values
}

/// The factored referee agrees with the independent marginal LP at every
/// state within its certified bound (plus the simplex's own rounding), and
/// the bound is tight: below 1e-9 of V*_0 at every size.
#[test]
fn factored_values_agree_with_an_independent_marginal_lp_within_the_certified_bound() {
    for name in ["3v3", "line-8v8", "line-20v20"] {
        let g = game(name);
        let eq = factored::solve_equilibrium(&g, factored::default_backend(&g)).unwrap();
        let v0 = eq.value(g.initial_state());
        let reference = marginal_lp_values(g.scenario());
        assert_eq!(reference.dim(), eq.values.dim(), "{name}: the horizon");
        let worst = (&eq.values - &reference)
            .iter()
            .fold(0.0f64, |w, e| w.max(e.abs()));
        eprintln!(
            "{name}: V*_0 {v0}, largest difference {worst:e} ({:e} relative), certified bound {:e}",
            worst / v0.abs(),
            eq.value_error_bound
        );
        assert!(
            worst <= eq.value_error_bound + 1e-10 * v0.abs(),
            "{name}: differs by {worst:e}, certified {:e}",
            eq.value_error_bound
        );
        assert!(
            eq.value_error_bound <= 1e-9 * v0.abs() && worst <= 1e-9 * v0.abs(),
            "{name}: bound {:e}, difference {worst:e}, V*_0 {v0}",
            eq.value_error_bound
        );
    }
}
