//! Tests of the hand-written networks against independent numbers: central
//! finite differences (f64), hand-computed Adam steps, closed forms.
//!
//! Gradient tolerance: an analytic entry `a` and its central difference `n`
//! (h = 1e-5, f64) must satisfy |a − n| ≤ 1e-5·max(|a|, |n|) + 1e-9; the
//! absolute floor only matters for entries that are (near) zero. f32
//! gradients are checked against the f64 analytic ones at 1e-3 relative to
//! the array's largest entry (f32 has ~7 digits; a sum over 64 units loses ~2).

use ndarray::{Array1, Array2};
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use uavcj::Error;
use uavcj::nn::{
    self, Activation, Adam, AdditiveQ, FactorisedPolicy, Mlp, Params, QLayout, clip_global_norm,
    loss,
};

fn rng(seed: u64) -> Xoshiro256PlusPlus {
    Xoshiro256PlusPlus::seed_from_u64(seed)
}

fn uniform(rng: &mut Xoshiro256PlusPlus, shape: (usize, usize), scale: f64) -> Array2<f64> {
    Array2::from_shape_fn(shape, |_| scale * (2.0 * rng.random::<f64>() - 1.0))
}

const H: f64 = 1e-5;

fn assert_grad_close(what: &str, analytic: &[f64], numeric: &[f64]) {
    assert_eq!(analytic.len(), numeric.len(), "{what}: lengths");
    let mut worst: f64 = 0.0;
    for (i, (&a, &n)) in analytic.iter().zip(numeric).enumerate() {
        let err = (a - n).abs();
        let scale = a.abs().max(n.abs());
        assert!(
            err <= 1e-5 * scale + 1e-9,
            "{what}[{i}]: analytic {a:e}, numeric {n:e}"
        );
        if scale > 1e-6 {
            worst = worst.max(err / scale);
        }
    }
    // A check of all-zero gradients would pass vacuously.
    let max = analytic.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(
        max > 1e-3,
        "{what}: gradient is ~0 (max {max:e}); the check would be vacuous"
    );
    eprintln!("{what}: worst relative error {worst:.2e}");
}

/// Central differences of `f` with respect to every parameter of `net`.
fn fd_params(net: &Mlp<f64>, f: &dyn Fn(&Mlp<f64>) -> f64) -> Vec<f64> {
    let base = net.params().to_vec();
    let mut probe = net.clone();
    let mut p = base.clone();
    let mut out = vec![0.0; base.len()];
    for i in 0..base.len() {
        p[i] = base[i] + H;
        probe.params_mut().assign_from_slice(&p).unwrap();
        let fp = f(&probe);
        p[i] = base[i] - H;
        probe.params_mut().assign_from_slice(&p).unwrap();
        let fm = f(&probe);
        p[i] = base[i];
        out[i] = (fp - fm) / (2.0 * H);
    }
    out
}

/// Central differences of `f` with respect to every entry of `x`.
fn fd_array(x: &Array2<f64>, f: &dyn Fn(&Array2<f64>) -> f64) -> Vec<f64> {
    let mut probe = x.clone();
    let mut out = Vec::with_capacity(x.len());
    for idx in 0..x.len() {
        let (r, c) = (idx / x.ncols(), idx % x.ncols());
        let v = x[[r, c]];
        probe[[r, c]] = v + H;
        let fp = f(&probe);
        probe[[r, c]] = v - H;
        let fm = f(&probe);
        probe[[r, c]] = v;
        out.push((fp - fm) / (2.0 * H));
    }
    out
}

/// Naive loop forward pass, independent of the library's; returns the output
/// and every hidden pre-activation (to keep ReLU checks away from kinks).
fn naive_forward(net: &Mlp<f64>, x: &Array2<f64>) -> (Array2<f64>, Vec<f64>) {
    let p = net.params();
    let mut a = x.clone();
    let mut pre = Vec::new();
    for l in 0..p.w.len() {
        let (din, dout) = p.w[l].dim();
        let mut z = Array2::zeros((a.nrows(), dout));
        for k in 0..a.nrows() {
            for j in 0..dout {
                let mut s = p.b[l][j];
                for i in 0..din {
                    s += a[[k, i]] * p.w[l][[i, j]];
                }
                z[[k, j]] = s;
            }
        }
        if l + 1 < p.w.len() {
            pre.extend(z.iter().copied());
            z.mapv_inplace(|v| match net.activation() {
                Activation::Relu => v.max(0.0),
                Activation::Tanh => v.tanh(),
            });
        }
        a = z;
    }
    (a, pre)
}

fn backward_of(net: &Mlp<f64>, x: &Array2<f64>, d_out: &Array2<f64>) -> Vec<f64> {
    let mut ws = net.workspace(x.nrows());
    let mut g = net.zero_grads();
    net.forward(x.view(), &mut ws).unwrap();
    net.backward(&mut ws, d_out.view(), &mut g).unwrap();
    g.to_vec()
}

// ---------------------------------------------------------------- gradients

#[test]
fn mlp_parameter_gradients_match_finite_differences() {
    let hiddens: [&[usize]; 4] = [&[], &[6], &[6, 5], &[5, 4, 3]];
    for act in [Activation::Relu, Activation::Tanh] {
        for hidden in hiddens {
            let mut r = rng(11);
            let net = Mlp::<f64>::new(4, hidden, 3, act, &mut r).unwrap();
            // Random biases too, so their gradients are exercised off zero.
            let mut net = net;
            for b in net.params_mut().b.iter_mut() {
                b.mapv_inplace(|_| 0.5 * (2.0 * r.random::<f64>() - 1.0));
            }
            let x = uniform(&mut r, (5, 4), 1.5);
            let c = uniform(&mut r, (5, 3), 1.0);
            let (y_ref, pre) = naive_forward(&net, &x);
            let y = net.predict(x.view()).unwrap();
            assert!(
                (&y - &y_ref).iter().all(|d| d.abs() < 1e-12),
                "forward differs from naive loops"
            );
            if act == Activation::Relu {
                let closest = pre.iter().fold(f64::INFINITY, |m, v| m.min(v.abs()));
                assert!(
                    closest > 1e-3,
                    "seed puts a ReLU input at {closest:e}, too near the kink"
                );
            }
            // ℒ = Σ C ⊙ Y, so ∂ℒ/∂Y = C.
            let f = |n: &Mlp<f64>| (&n.predict(x.view()).unwrap() * &c).sum();
            let numeric = fd_params(&net, &f);
            let analytic = backward_of(&net, &x, &c);
            assert_grad_close(&format!("{} {:?}", act.name(), hidden), &analytic, &numeric);
        }
    }
}

#[test]
fn f32_gradients_agree_with_f64() {
    let mut r = rng(5);
    let net64 = Mlp::<f64>::new(31, &[64, 64], 9, Activation::Relu, &mut r).unwrap();
    let x = uniform(&mut r, (32, 31), 1.0);
    let c = uniform(&mut r, (32, 9), 1.0);
    let g64 = {
        let mut ws = net64.workspace(32);
        let mut g = net64.zero_grads();
        net64.forward(x.view(), &mut ws).unwrap();
        net64.backward(&mut ws, c.view(), &mut g).unwrap();
        g
    };
    let net32: Mlp<f32> = net64.cast();
    let mut ws = net32.workspace(32);
    let mut g32 = net32.zero_grads();
    net32.forward(x.mapv(|v| v as f32).view(), &mut ws).unwrap();
    net32
        .backward(&mut ws, c.mapv(|v| v as f32).view(), &mut g32)
        .unwrap();
    for l in 0..3 {
        let scale = g64.w[l].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for (a, b) in g64.w[l].iter().zip(g32.w[l].iter()) {
            assert!(
                (a - *b as f64).abs() <= 1e-3 * scale,
                "layer {l}: {a} vs {b}"
            );
        }
    }
}

#[test]
fn squared_error_gradients_match_finite_differences() {
    let mut r = rng(3);
    let out = uniform(&mut r, (6, 5), 2.0);
    let index = [0, 4, 2, 2, 1, 3];
    let target = [0.3, -1.0, 0.5, 2.0, 0.0, -0.7];
    let weight = [1.0, 0.2, 3.0, 0.5, 1.5, 0.9];
    for w in [None, Some(&weight[..])] {
        let mut d = Array2::zeros((6, 5));
        let l = loss::squared_error_selected(out.view(), &index, &target, w, &mut d).unwrap();
        // Closed form of the mean weighted ½e².
        let closed: f64 = (0..6)
            .map(|k| w.map_or(1.0, |w| w[k]) * 0.5 * (out[[k, index[k]]] - target[k]).powi(2))
            .sum::<f64>()
            / 6.0;
        assert!((l - closed).abs() < 1e-14);
        let f = |o: &Array2<f64>| {
            let mut s = Array2::zeros((6, 5));
            loss::squared_error_selected(o.view(), &index, &target, w, &mut s).unwrap()
        };
        assert_grad_close(
            "squared error",
            &d.iter().copied().collect::<Vec<_>>(),
            &fd_array(&out, &f),
        );
    }
}

#[test]
fn critic_loss_is_rho_delta_squared_over_two_with_its_gradient() {
    let mut r = rng(4);
    let v = uniform(&mut r, (7, 1), 3.0);
    let target: Vec<f64> = (0..7).map(|k| k as f64 * 0.4 - 1.0).collect();
    let rho: Vec<f64> = (0..7).map(|k| 0.2 + 0.3 * k as f64).collect();
    let mut d = Array2::zeros((7, 1));
    let l = loss::critic_loss(v.view(), &target, &rho, &mut d).unwrap();
    let closed: f64 = (0..7)
        .map(|k| rho[k] * (target[k] - v[[k, 0]]).powi(2) / 2.0)
        .sum::<f64>()
        / 7.0;
    assert!((l - closed).abs() < 1e-14);
    // ∂ℒ/∂V = −ρδ/B, checked numerically.
    let f = |o: &Array2<f64>| {
        let mut s = Array2::zeros((7, 1));
        loss::critic_loss(o.view(), &target, &rho, &mut s).unwrap()
    };
    assert_grad_close(
        "critic",
        &d.iter().copied().collect::<Vec<_>>(),
        &fd_array(&v, &f),
    );
}

/// Joint actions as the actor loss takes them: M per-jammer targets each.
fn targets_of(pol: &FactorisedPolicy, actions: &[usize]) -> Vec<usize> {
    actions
        .iter()
        .flat_map(|&a| pol.decode(a).unwrap())
        .collect()
}

#[test]
fn actor_loss_and_entropy_gradients_match_finite_differences() {
    let pol = FactorisedPolicy::new(3, 4).unwrap();
    let mut r = rng(6);
    let z = uniform(&mut r, (5, 12), 3.0);
    let actions = [0, 63, 17, 42, 5];
    let coef = [1.3, -0.4, 0.8, 2.0, -1.1];
    let mut d = Array2::zeros((5, 12));
    loss::actor_loss(&pol, z.view(), &targets_of(&pol, &actions), &coef, &mut d).unwrap();
    let f = |o: &Array2<f64>| {
        let mut s = Array2::zeros((5, 12));
        loss::actor_loss(&pol, o.view(), &targets_of(&pol, &actions), &coef, &mut s).unwrap()
    };
    assert_grad_close(
        "actor",
        &d.iter().copied().collect::<Vec<_>>(),
        &fd_array(&z, &f),
    );

    // Entropy bonus: ℒ' = actor − β·mean H.
    let beta = 0.7;
    let h = loss::add_entropy_bonus(&pol, z.view(), beta, &mut d).unwrap();
    let f2 = |o: &Array2<f64>| {
        let mut s = Array2::zeros((5, 12));
        let a =
            loss::actor_loss(&pol, o.view(), &targets_of(&pol, &actions), &coef, &mut s).unwrap();
        let mean_h: f64 = (0..5).map(|k| pol.entropy(o.row(k)).unwrap()).sum::<f64>() / 5.0;
        a - beta * mean_h
    };
    assert_grad_close(
        "actor + entropy",
        &d.iter().copied().collect::<Vec<_>>(),
        &fd_array(&z, &f2),
    );
    let mean_h: f64 = (0..5).map(|k| pol.entropy(z.row(k)).unwrap()).sum::<f64>() / 5.0;
    assert!((h - mean_h).abs() < 1e-14);
}

#[test]
fn log_prob_and_entropy_row_gradients_match_finite_differences() {
    let pol = FactorisedPolicy::new(2, 5).unwrap();
    let mut r = rng(8);
    let z = uniform(&mut r, (1, 10), 2.5);
    for a in [0, 7, 24] {
        let mut g = Array1::zeros(10);
        pol.log_prob_grad(z.row(0), a, g.view_mut()).unwrap();
        let f = |o: &Array2<f64>| pol.log_prob(o.row(0), a).unwrap();
        assert_grad_close("∇ ln π", g.as_slice().unwrap(), &fd_array(&z, &f));
    }
    let mut g = Array1::zeros(10);
    pol.entropy_grad(z.row(0), g.view_mut()).unwrap();
    let f = |o: &Array2<f64>| pol.entropy(o.row(0)).unwrap();
    assert_grad_close("∇H", g.as_slice().unwrap(), &fd_array(&z, &f));
}

#[test]
fn heads_backpropagate_through_the_network() {
    // Actor: ℒ(θ) = actor_loss(π_θ) end to end, tanh so no kinks.
    let pol = FactorisedPolicy::new(2, 3).unwrap();
    let mut r = rng(9);
    let actor = Mlp::<f64>::new(5, &[7, 6], pol.n_logits(), Activation::Tanh, &mut r).unwrap();
    let x = uniform(&mut r, (4, 5), 1.0);
    let actions = [8, 0, 4, 5];
    let coef = [0.5, -1.5, 2.0, 1.0];
    let f = |n: &Mlp<f64>| {
        let out = n.predict(x.view()).unwrap();
        let mut s = Array2::zeros(out.raw_dim());
        loss::actor_loss(&pol, out.view(), &targets_of(&pol, &actions), &coef, &mut s).unwrap()
    };
    let out = actor.predict(x.view()).unwrap();
    let mut d = Array2::zeros(out.raw_dim());
    loss::actor_loss(&pol, out.view(), &targets_of(&pol, &actions), &coef, &mut d).unwrap();
    assert_grad_close(
        "actor net",
        &backward_of(&actor, &x, &d),
        &fd_params(&actor, &f),
    );

    // Q-network: squared error on the taken (a, b) entries, index a·N + b.
    let q = QLayout::new(9, 3).unwrap();
    let qnet = Mlp::<f64>::new(5, &[7, 6], q.n_outputs(), Activation::Tanh, &mut r).unwrap();
    let (a, b) = ([8, 0, 4, 5], [2, 1, 0, 2]);
    let idx: Vec<usize> = a.iter().zip(&b).map(|(&a, &b)| q.index(a, b)).collect();
    let target = [1.0, -2.0, 0.5, 3.0];
    let f = |n: &Mlp<f64>| {
        let out = n.predict(x.view()).unwrap();
        let mut s = Array2::zeros(out.raw_dim());
        loss::squared_error_selected(out.view(), &idx, &target, None, &mut s).unwrap()
    };
    let out = qnet.predict(x.view()).unwrap();
    let mut d = Array2::zeros(out.raw_dim());
    loss::squared_error_selected(out.view(), &idx, &target, None, &mut d).unwrap();
    assert_grad_close("Q net", &backward_of(&qnet, &x, &d), &fd_params(&qnet, &f));

    // Additive Q head: the same loss on Q = u_b + Σ_i w_{i,a_i,b}, M = 2, N = 3.
    let head = AdditiveQ::new(2, 3).unwrap();
    let anet = Mlp::<f64>::new(5, &[7, 6], head.n_outputs(), Activation::Tanh, &mut r).unwrap();
    let f = |n: &Mlp<f64>| {
        let out = n.predict(x.view()).unwrap();
        let mut s = Array2::zeros(out.raw_dim());
        loss::squared_error_additive(&head, out.view(), &a, &b, &target, &mut s).unwrap()
    };
    let out = anet.predict(x.view()).unwrap();
    let mut d = Array2::zeros(out.raw_dim());
    loss::squared_error_additive(&head, out.view(), &a, &b, &target, &mut d).unwrap();
    assert_grad_close(
        "additive Q net",
        &backward_of(&anet, &x, &d),
        &fd_params(&anet, &f),
    );

    // Critic: ρδ²/2 through a ReLU network (inputs checked away from kinks).
    let critic = Mlp::<f64>::new(5, &[7, 6], 1, Activation::Relu, &mut r).unwrap();
    let (_, pre) = naive_forward(&critic, &x);
    assert!(pre.iter().all(|v| v.abs() > 1e-3));
    let (tg, rho) = ([1.0, 0.0, -1.0, 2.0], [0.5, 1.0, 1.5, 0.25]);
    let f = |n: &Mlp<f64>| {
        let out = n.predict(x.view()).unwrap();
        let mut s = Array2::zeros(out.raw_dim());
        loss::critic_loss(out.view(), &tg, &rho, &mut s).unwrap()
    };
    let out = critic.predict(x.view()).unwrap();
    let mut d = Array2::zeros(out.raw_dim());
    loss::critic_loss(out.view(), &tg, &rho, &mut d).unwrap();
    assert_grad_close(
        "critic net",
        &backward_of(&critic, &x, &d),
        &fd_params(&critic, &f),
    );
}

// ---------------------------------------------------------------- Adam

#[test]
fn adam_three_steps_match_hand_arithmetic() {
    // A 1 → 1 linear model: w = 1.0, b = −0.5; lr = 0.1, β1 = 0.9,
    // β2 = 0.999, ε = 1e-8. Gradients are fed directly:
    // g_w = 2, −1, 0.5 and g_b = −0.3 at every step.
    //
    // w, step 1: m = 0.1·2 = 0.2;  v = 0.001·4 = 0.004;
    //   m̂ = 0.2/0.1 = 2;  v̂ = 0.004/0.001 = 4;  √v̂ = 2;
    //   Δ = 0.1·2/(2 + 1e-8) = 0.0999999995000000025;  w = 0.9000000004999999975.
    // w, step 2: m = 0.9·0.2 + 0.1·(−1) = 0.08;  v = 0.999·0.004 + 0.001·1 = 0.004996;
    //   m̂ = 0.08/0.19 = 0.42105263157894737;  v̂ = 0.004996/0.001999 = 2.4992496248124062;
    //   √v̂ = 1.5809015228066567;  Δ = 0.1·m̂/(√v̂ + 1e-8) = 0.026633703797568640;
    //   w = 0.87336629670243136.
    // w, step 3: m = 0.9·0.08 + 0.1·0.5 = 0.122;  v = 0.999·0.004996 + 0.001·0.25 = 0.005241004;
    //   m̂ = 0.122/0.271 = 0.45018450184501845;  v̂ = 0.005241004/0.002997001 = 1.7487494999167501;
    //   √v̂ = 1.3224029264625627;  Δ = 0.034042914563488886;  w = 0.83932338213894247.
    // b: with a constant gradient m̂ = g and v̂ = g² exactly at every step
    //   (step 1: m = −0.03, v = 0.00009; step 2: m = −0.057, v = 0.00017991,
    //   m̂ = −0.057/0.19 = −0.3, v̂ = 0.00017991/0.001999 = 0.09; step 3:
    //   m = −0.0813, v = 0.00026973009, m̂ = −0.3, v̂ = 0.09), so
    //   Δ = 0.1·(−0.3)/(0.3 + 1e-8) = −0.099999996666666678 each step:
    //   b = −0.40000000333333332, −0.30000000666666664, −0.20000000999999997.
    let mut net = Mlp::<f64>::new(1, &[], 1, Activation::Relu, &mut rng(0)).unwrap();
    net.params_mut().w[0][[0, 0]] = 1.0;
    net.params_mut().b[0][0] = -0.5;
    let mut adam = Adam::new(&net, 0.1, None);
    let expect_w = [0.9000000005, 0.8733662967024314, 0.8393233821389425];
    let expect_b = [-0.4000000033333333, -0.3000000066666666, -0.20000001];
    let expect_m = [0.2, 0.08, 0.122];
    let expect_v = [0.004, 0.004996, 0.005241004];
    for (t, g_w) in [2.0, -1.0, 0.5].into_iter().enumerate() {
        let mut g = net.zero_grads();
        g.w[0][[0, 0]] = g_w;
        g.b[0][0] = -0.3;
        adam.step(&mut net, &mut g).unwrap();
        assert!(
            (net.params().w[0][[0, 0]] - expect_w[t]).abs() < 1e-14,
            "w at step {}",
            t + 1
        );
        assert!(
            (net.params().b[0][0] - expect_b[t]).abs() < 1e-14,
            "b at step {}",
            t + 1
        );
        assert!((adam.first_moment().w[0][[0, 0]] - expect_m[t]).abs() < 1e-15);
        assert!((adam.second_moment().w[0][[0, 0]] - expect_v[t]).abs() < 1e-15);
        assert_eq!(adam.steps(), t as u64 + 1);
    }
}

#[test]
fn clipping_scales_the_global_norm_to_the_limit() {
    let net = Mlp::<f64>::new(3, &[4], 2, Activation::Relu, &mut rng(1)).unwrap();
    let mut g = net.zero_grads();
    g.fill(1.0);
    let n = g.len() as f64; // 3·4 + 4 + 4·2 + 2 = 26
    assert_eq!(n, 26.0);
    let before = clip_global_norm(&mut g, 2.0);
    assert!((before - n.sqrt()).abs() < 1e-12);
    assert!((g.norm() - 2.0).abs() < 1e-12);
    // Direction kept: every entry 2/√26.
    assert!(
        g.to_vec()
            .iter()
            .all(|&v| (v - 2.0 / n.sqrt()).abs() < 1e-14)
    );
    // Below the limit: untouched.
    let snapshot = g.clone();
    assert!((clip_global_norm(&mut g, 10.0) - 2.0).abs() < 1e-12);
    assert_eq!(g, snapshot);
}

#[test]
fn adam_applies_clipping_and_refuses_non_finite_gradients() {
    // With clipping the step sees g·c/‖g‖; Adam's first step is lr·sign(g)
    // regardless of scale, so compare moments: m_1 = 0.1·g_clipped.
    let mut net = Mlp::<f64>::new(2, &[], 1, Activation::Relu, &mut rng(2)).unwrap();
    let mut adam = Adam::new(&net, 0.01, Some(1.0));
    let mut g = net.zero_grads();
    g.w[0][[0, 0]] = 3.0;
    g.w[0][[1, 0]] = 4.0; // norm 5 → clipped to (0.6, 0.8)
    let norm = adam.step(&mut net, &mut g).unwrap();
    assert!((norm - 5.0).abs() < 1e-12);
    assert!((adam.first_moment().w[0][[0, 0]] - 0.06).abs() < 1e-15);
    assert!((adam.first_moment().w[0][[1, 0]] - 0.08).abs() < 1e-15);

    let before = net.clone();
    let state = adam.clone();
    let mut bad = net.zero_grads();
    bad.b[0][0] = f64::NAN;
    assert!(matches!(
        adam.step(&mut net, &mut bad),
        Err(Error::Model { .. })
    ));
    assert_eq!(net, before);
    assert_eq!(adam, state);
}

#[test]
fn adam_flushes_subnormal_moments_to_zero() {
    // One step with g = 1 then 900 steps with g = 0: m = 0.1·0.9^900 ≈ 5e-43,
    // a subnormal f32 (below 1.18e-38) unless flushed.
    let mut net = Mlp::<f32>::new(1, &[], 1, Activation::Relu, &mut rng(0)).unwrap();
    let mut adam = Adam::new(&net, 1e-3, None);
    let mut g = net.zero_grads();
    g.fill(1.0);
    adam.step(&mut net, &mut g).unwrap();
    for _ in 0..900 {
        let mut zero = net.zero_grads();
        adam.step(&mut net, &mut zero).unwrap();
    }
    assert!(0.1f64 * 0.9f64.powi(900) < f32::MIN_POSITIVE as f64);
    assert!(adam.first_moment().to_vec().iter().all(|&m| m == 0.0));
    assert!(
        adam.second_moment()
            .to_vec()
            .iter()
            .all(|&v| v > 0.0 && v.is_normal())
    );
}

// ---------------------------------------------------------------- learning

#[test]
fn mlp_fits_sine_on_a_grid() {
    // y = sin x at 64 points of [−π, π], f32 (the learners' type), full batch,
    // Adam lr 0.01, 3000 steps from seed 7: mean ½e² must fall below 1e-4
    // (the initial loss is ~0.77).
    let n = 64;
    let x = Array2::from_shape_fn((n, 1), |(k, _)| {
        -std::f32::consts::PI + 2.0 * std::f32::consts::PI * k as f32 / (n - 1) as f32
    });
    let y: Vec<f32> = x.iter().map(|v| v.sin()).collect();
    let idx = vec![0usize; n];
    let mut net = Mlp::<f32>::new(1, &[32, 32], 1, Activation::Tanh, &mut rng(7)).unwrap();
    let mut adam = Adam::new(&net, 0.01, None);
    let mut ws = net.workspace(n);
    let mut g = net.zero_grads();
    let mut d = Array2::zeros((n, 1));
    let mut first = 0.0;
    let mut last = 0.0;
    for step in 0..3000 {
        let out = net.forward(x.view(), &mut ws).unwrap();
        last = loss::squared_error_selected(out, &idx, &y, None, &mut d).unwrap();
        if step == 0 {
            first = last;
        }
        net.backward(&mut ws, d.view(), &mut g).unwrap();
        adam.step(&mut net, &mut g).unwrap();
    }
    eprintln!("sine fit: loss {first:.3e} → {last:.3e}");
    assert!(first > 0.05);
    assert!(last < 1e-4, "final loss {last}");
}

#[test]
fn mlp_learns_xor() {
    // XOR with ReLU, seed 3, lr 0.01, 1000 steps: every output within 0.05.
    let x = ndarray::arr2(&[[0.0f32, 0.0], [0.0, 1.0], [1.0, 0.0], [1.0, 1.0]]);
    let y = [0.0f32, 1.0, 1.0, 0.0];
    let mut net = Mlp::<f32>::new(2, &[16, 16], 1, Activation::Relu, &mut rng(3)).unwrap();
    let mut adam = Adam::new(&net, 0.01, None);
    let mut ws = net.workspace(4);
    let mut g = net.zero_grads();
    let mut d = Array2::zeros((4, 1));
    for _ in 0..1000 {
        let out = net.forward(x.view(), &mut ws).unwrap();
        loss::squared_error_selected(out, &[0; 4], &y, None, &mut d).unwrap();
        net.backward(&mut ws, d.view(), &mut g).unwrap();
        adam.step(&mut net, &mut g).unwrap();
    }
    let out = net.predict(x.view()).unwrap();
    for k in 0..4 {
        assert!(
            (out[[k, 0]] - y[k]).abs() < 0.05,
            "xor {k}: {}",
            out[[k, 0]]
        );
    }
}

#[test]
fn actor_loss_ascent_learns_a_bandit() {
    // One state, M = 2 jammers × N = 3 targets, reward r(a) = 1 for the joint
    // action a* = encode([2, 1]) = 5 and 0 otherwise. Sampling a ~ π and
    // ascending (r − b)·∇ln π(a) with the baseline b = π(a*) (its expected
    // reward) must drive π(a*) above 0.9 in 400 batches of 32, seed 17.
    let pol = FactorisedPolicy::new(2, 3).unwrap();
    let a_star = pol.encode(&[2, 1]).unwrap();
    assert_eq!(a_star, 5);
    let mut r = rng(17);
    let mut net = Mlp::<f32>::new(3, &[16, 16], pol.n_logits(), Activation::Tanh, &mut r).unwrap();
    let mut adam = Adam::new(&net, 0.01, None);
    let x = Array2::from_elem((32, 3), 0.5f32);
    let mut ws = net.workspace(32);
    let mut g = net.zero_grads();
    let mut d = Array2::zeros((32, pol.n_logits()));
    let p_star = |n: &Mlp<f32>| {
        let out = n.predict(x.slice(ndarray::s![0..1, ..])).unwrap();
        pol.log_prob(out.row(0), a_star).unwrap().exp()
    };
    let start = p_star(&net);
    for _ in 0..400 {
        let base = p_star(&net);
        let out = net.forward(x.view(), &mut ws).unwrap();
        let actions: Vec<usize> = (0..32)
            .map(|k| pol.sample(out.row(k), &mut r).unwrap())
            .collect();
        let coef: Vec<f32> = actions
            .iter()
            .map(|&a| if a == a_star { 1.0 } else { 0.0 } - base)
            .collect();
        loss::actor_loss(&pol, out, &targets_of(&pol, &actions), &coef, &mut d).unwrap();
        net.backward(&mut ws, d.view(), &mut g).unwrap();
        adam.step(&mut net, &mut g).unwrap();
    }
    let end = p_star(&net);
    eprintln!("bandit: π(a*) {start:.3} → {end:.3}");
    assert!(start < 0.3 && end > 0.9, "π(a*) {start} → {end}");
}

// ---------------------------------------------------------------- heads

fn naive_log_softmax(z: &[f64]) -> Vec<f64> {
    let s: f64 = z.iter().map(|v| v.exp()).sum();
    z.iter().map(|v| (v.exp() / s).ln()).collect()
}

#[test]
fn policy_marginals_sum_to_one_and_log_prob_factorises() {
    let pol = FactorisedPolicy::new(3, 4).unwrap();
    let z = uniform(&mut rng(12), (1, 12), 3.0);
    let mut p = Array1::zeros(12);
    pol.marginals(z.row(0), p.view_mut()).unwrap();
    for i in 0..3 {
        let s: f64 = p.slice(ndarray::s![i * 4..i * 4 + 4]).sum();
        assert!((s - 1.0).abs() < 1e-14, "jammer {i}: {s}");
    }
    let per: Vec<Vec<f64>> = (0..3)
        .map(|i| naive_log_softmax(&z.as_slice().unwrap()[i * 4..i * 4 + 4]))
        .collect();
    let joint = pol.joint_probs(z.row(0)).unwrap();
    assert_eq!(joint.len(), 64);
    assert!((joint.sum() - 1.0).abs() < 1e-13);
    for a in 0..64 {
        let t = pol.decode(a).unwrap();
        let expect: f64 = (0..3).map(|i| per[i][t[i]]).sum();
        let lp = pol.log_prob(z.row(0), a).unwrap();
        assert!((lp - expect).abs() < 1e-12, "a = {a}");
        assert!((joint[a] - expect.exp()).abs() < 1e-14);
    }
    // The joint entropy −Σ_a π(a) ln π(a) over all 64 actions equals the sum
    // of the per-jammer entropies the head computes.
    let h_joint: f64 = -joint.iter().map(|&p| p * p.ln()).sum::<f64>();
    assert!((pol.entropy(z.row(0)).unwrap() - h_joint).abs() < 1e-12);
    assert!(h_joint > 0.5);
}

#[test]
fn joint_index_encoding_has_jammer_zero_least_significant() {
    let pol = FactorisedPolicy::new(3, 5).unwrap();
    assert_eq!(pol.n_joint(), 125);
    assert_eq!(pol.decode(1).unwrap(), vec![1, 0, 0]);
    assert_eq!(pol.decode(5).unwrap(), vec![0, 1, 0]);
    assert_eq!(pol.encode(&[0, 0, 1]).unwrap(), 25);
    assert_eq!(pol.encode(&[4, 3, 2]).unwrap(), 4 + 3 * 5 + 2 * 25);
    for a in 0..125 {
        assert_eq!(pol.encode(&pol.decode(a).unwrap()).unwrap(), a);
    }
    assert!(pol.decode(125).is_err());
    assert!(pol.encode(&[5, 0, 0]).is_err());
    assert!(pol.encode(&[0, 0]).is_err());
    assert!(FactorisedPolicy::new(0, 3).is_err());
    // 5^64 overflows an index: the policy exists, its joint-index methods refuse.
    let big = FactorisedPolicy::new(64, 5).unwrap();
    assert_eq!(big.n_joint(), 0);
    assert!(big.decode(0).is_err());
    assert!(
        big.greedy(ndarray::Array1::<f64>::zeros(320).view())
            .is_err()
    );
    assert!(
        big.joint_probs(ndarray::Array1::<f64>::zeros(320).view())
            .is_err()
    );
    // Greedy takes each jammer's argmax.
    let z = ndarray::arr1(&[
        0.0, 2.0, 1.0, 0.0, 0.0, 5.0, 0.0, 0.0, 3.0, -1.0, 0.0, 9.0, 0.0, 0.0, 0.0,
    ]);
    assert_eq!(
        pol.greedy(z.view()).unwrap(),
        pol.encode(&[1, 0, 1]).unwrap()
    );
}

#[test]
fn policy_is_stable_for_huge_logits() {
    let pol = FactorisedPolicy::new(2, 3).unwrap();
    let z64 = ndarray::arr1(&[1e4f64, -1e4, 0.0, -1e4, -1e4, 1e4]);
    let z32 = z64.mapv(|v| v as f32);
    // Winner of jammer 0 is target 0, of jammer 1 target 2.
    let best = pol.encode(&[0, 2]).unwrap();
    assert_eq!(pol.log_prob(z64.view(), best).unwrap(), 0.0);
    for a in 0..9 {
        let lp = pol.log_prob(z64.view(), a).unwrap();
        let lp32 = pol.log_prob(z32.view(), a).unwrap();
        assert!(lp.is_finite() && lp32.is_finite(), "a = {a}: {lp} {lp32}");
        let mut g = Array1::zeros(6);
        pol.log_prob_grad(z32.view(), a, g.view_mut()).unwrap();
        assert!(g.iter().all(|v| v.is_finite()));
    }
    // ln π(target 1 | jammer 0) = −1e4 − lse, lse = 1e4 + ln(1 + 2e^{−1e4}) = 1e4.
    let lp = pol
        .log_prob(z64.view(), pol.encode(&[1, 2]).unwrap())
        .unwrap();
    assert_eq!(lp, -2e4);
    let mut p = Array1::zeros(6);
    pol.marginals(z32.view(), p.view_mut()).unwrap();
    assert_eq!(p.to_vec(), vec![1.0, 0.0, 0.0, 0.0, 0.0, 1.0]);
    assert_eq!(pol.entropy(z32.view()).unwrap(), 0.0);
    let mut g = Array1::zeros(6);
    pol.entropy_grad(z32.view(), g.view_mut()).unwrap();
    assert!(g.iter().all(|v| v.is_finite()));
    assert!(
        pol.joint_probs(z32.view())
            .unwrap()
            .iter()
            .all(|v| v.is_finite())
    );
    let mut d = Array2::zeros((1, 6));
    let l = loss::actor_loss(
        &pol,
        z32.view().insert_axis(ndarray::Axis(0)),
        &targets_of(&pol, &[4]),
        &[1.0],
        &mut d,
    )
    .unwrap();
    assert!(l.is_finite() && d.iter().all(|v| v.is_finite()));
}

#[test]
fn sampling_follows_the_joint_distribution_and_is_seeded() {
    let pol = FactorisedPolicy::new(2, 3).unwrap();
    let z = ndarray::arr1(&[0.5f32, -1.0, 1.0, 2.0, 0.0, 0.3]);
    let p = pol.joint_probs(z.view()).unwrap();
    let n = 60_000;
    let mut r = rng(21);
    let mut counts = [0usize; 9];
    for _ in 0..n {
        counts[pol.sample(z.view(), &mut r).unwrap()] += 1;
    }
    for a in 0..9 {
        let pa = p[a] as f64;
        let sigma = (pa * (1.0 - pa) / n as f64).sqrt();
        let freq = counts[a] as f64 / n as f64;
        assert!((freq - pa).abs() < 5.0 * sigma, "a = {a}: {freq} vs {pa}");
    }
    let draw = |seed| {
        let mut r = rng(seed);
        (0..50)
            .map(|_| pol.sample(z.view(), &mut r).unwrap())
            .collect::<Vec<_>>()
    };
    assert_eq!(draw(4), draw(4));
    assert_ne!(draw(4), draw(5));

    // Behaviour policy: β(a) = (1 − ε)π(a) + ε/|A|; ε = 1 is uniform.
    let mut r = rng(22);
    for _ in 0..20 {
        let (a, beta) = pol.sample_behaviour(z.view(), 0.3, &mut r).unwrap();
        assert!((beta - (0.7 * p[a] as f64 + 0.3 / 9.0)).abs() < 1e-7);
    }
    let mut counts = [0usize; 9];
    for _ in 0..n {
        counts[pol.sample_behaviour(z.view(), 1.0, &mut r).unwrap().0] += 1;
    }
    let sigma = ((1.0 / 9.0) * (8.0 / 9.0) / n as f64).sqrt();
    assert!(
        counts
            .iter()
            .all(|&c| (c as f64 / n as f64 - 1.0 / 9.0).abs() < 5.0 * sigma)
    );
}

#[test]
fn q_layout_is_a_times_n_plus_b() {
    let q = QLayout::new(27, 3).unwrap();
    assert_eq!(q.n_outputs(), 81);
    assert_eq!(q.index(0, 0), 0);
    assert_eq!(q.index(0, 2), 2);
    assert_eq!(q.index(1, 0), 3);
    assert_eq!(q.index(26, 2), 80);
    let out = Array2::from_shape_fn((2, 81), |(k, j)| (100 * k + j) as f64);
    let g = q.matrix(out.row(1)).unwrap();
    assert_eq!(g.dim(), (27, 3));
    assert_eq!(g[[5, 1]], 100.0 + 16.0);
    let mut got = [0.0; 2];
    q.gather(out.view(), &[5, 26], &[1, 2], &mut got).unwrap();
    assert_eq!(got, [16.0, 180.0]);
    assert!(q.gather(out.view(), &[27, 0], &[0, 0], &mut got).is_err());
    let v = Array2::from_shape_fn((3, 1), |(k, _)| k as f64);
    assert_eq!(nn::values(v.view()).to_vec(), vec![0.0, 1.0, 2.0]);
}

/// The additive head against its definition, summed by hand from the
/// output layout u_b at b, w_{i,k,b} at N + (i·N + k)·N + b, for every joint
/// action of M = 3 jammers on N = 4 targets (the incremental sums of
/// `matrix_into` must agree with the direct sum everywhere).
#[test]
fn additive_q_is_u_plus_the_sum_over_jammers() {
    let (m, n) = (3usize, 4usize);
    let head = AdditiveQ::new(m, n).unwrap();
    assert_eq!(head.n_outputs(), 4 * (1 + 12));
    assert_eq!((head.red_actions(), head.blue_actions()), (64, 4));
    let mut r = rng(21);
    let row = Array1::from_shape_fn(head.n_outputs(), |_| 2.0 * r.random::<f64>() - 1.0);
    let mut g = Array2::zeros((64, 4));
    head.matrix_into(row.view(), 3.0, &mut g).unwrap();
    for a in 0..64 {
        let digits = [a % 4, (a / 4) % 4, a / 16];
        for b in 0..n {
            let hand = row[b]
                + (0..m)
                    .map(|i| row[n + (i * n + digits[i]) * n + b])
                    .sum::<f64>();
            assert!((head.entry(row.view(), a, b).unwrap() - hand).abs() < 1e-12);
            assert!((g[[a, b]] - 3.0 * hand).abs() < 1e-12, "({a}, {b})");
        }
    }
    // Gradient of one entry: 1 on each of its M + 1 outputs, 0 elsewhere.
    let mut d = Array1::zeros(head.n_outputs());
    head.add_entry_grad(37, 2, 1.0, d.view_mut()).unwrap();
    let hot: Vec<usize> = (0..d.len()).filter(|&j| d[j] != 0.0).collect();
    // 37 = 1 + 1·4 + 2·16: targets (1, 1, 2).
    assert_eq!(
        hot,
        vec![2, 4 + 4 + 2, 4 + (4 + 1) * 4 + 2, 4 + (8 + 2) * 4 + 2]
    );
    assert!(head.entry(row.view(), 64, 0).is_err());
    assert!(head.entry(row.view(), 0, 4).is_err());
    assert!(
        head.matrix_into(row.view(), 1.0, &mut Array2::zeros((63, 4)))
            .is_err()
    );
    assert!(AdditiveQ::new(0, 3).is_err());
}

// ---------------------------------------------------------------- init, targets

#[test]
fn same_seed_same_weights_bit_for_bit() {
    let make = |seed| Mlp::<f32>::new(31, &[64, 64], 81, Activation::Relu, &mut rng(seed)).unwrap();
    let bits = |n: &Mlp<f32>| {
        n.params()
            .to_vec()
            .iter()
            .map(|v| v.to_bits())
            .collect::<Vec<_>>()
    };
    assert_eq!(bits(&make(42)), bits(&make(42)));
    assert_ne!(bits(&make(42)), bits(&make(43)));
    // f32 weights are the f64 draws rounded.
    let n64 = Mlp::<f64>::new(31, &[64, 64], 81, Activation::Relu, &mut rng(42)).unwrap();
    assert_eq!(bits(&n64.cast::<f32>()), bits(&make(42)));
    // Biases start at zero.
    assert!(
        make(1)
            .params()
            .b
            .iter()
            .all(|b| b.iter().all(|&v| v == 0.0))
    );
}

#[test]
fn init_uses_he_for_relu_and_xavier_otherwise() {
    // U(−L, L) has variance L²/3; He L = √(6/d_in), Xavier L = √(6/(d_in+d_out)).
    for act in [Activation::Relu, Activation::Tanh] {
        let net = Mlp::<f64>::new(200, &[300], 100, act, &mut rng(13)).unwrap();
        let limits = [
            if act == Activation::Relu {
                (6.0f64 / 200.0).sqrt()
            } else {
                (6.0f64 / 500.0).sqrt()
            },
            (6.0f64 / 400.0).sqrt(),
        ];
        for (w, lim) in net.params().w.iter().zip(limits) {
            assert!(w.iter().all(|v| v.abs() <= lim));
            let var = w.iter().map(|v| v * v).sum::<f64>() / w.len() as f64;
            assert!(
                (var / (lim * lim / 3.0) - 1.0).abs() < 0.02,
                "{} var {var}",
                act.name()
            );
        }
    }
}

#[test]
fn soft_update_endpoints_and_midpoint() {
    let online = Mlp::<f64>::new(4, &[5, 5], 3, Activation::Relu, &mut rng(1)).unwrap();
    let target0 = Mlp::<f64>::new(4, &[5, 5], 3, Activation::Relu, &mut rng(2)).unwrap();

    let mut hard = target0.clone();
    hard.copy_from(&online).unwrap();
    assert_eq!(hard, online);

    let mut t1 = target0.clone();
    t1.soft_update_from(&online, 1.0).unwrap();
    assert_eq!(t1, hard);

    let mut t0 = target0.clone();
    t0.soft_update_from(&online, 0.0).unwrap();
    assert_eq!(t0, target0);

    let mut tq = target0.clone();
    tq.soft_update_from(&online, 0.25).unwrap();
    let expect: Vec<f64> = online
        .params()
        .to_vec()
        .iter()
        .zip(target0.params().to_vec())
        .map(|(o, t)| 0.25 * o + 0.75 * t)
        .collect();
    assert!(
        tq.params()
            .to_vec()
            .iter()
            .zip(&expect)
            .all(|(a, b)| (a - b).abs() < 1e-15)
    );

    assert!(tq.soft_update_from(&online, 1.5).is_err());
    let other = Mlp::<f64>::new(4, &[6, 5], 3, Activation::Relu, &mut rng(1)).unwrap();
    assert!(matches!(tq.copy_from(&other), Err(Error::Model { .. })));
}

// ---------------------------------------------------------------- shapes

#[test]
fn shape_errors_are_model_errors() {
    let net = Mlp::<f32>::new(3, &[4], 2, Activation::Relu, &mut rng(1)).unwrap();
    let mut ws = net.workspace(2);
    let mut g = net.zero_grads();
    assert!(matches!(
        net.backward(&mut ws, Array2::zeros((2, 2)).view(), &mut g),
        Err(Error::Model { .. })
    ));
    assert!(matches!(
        net.forward(Array2::zeros((2, 4)).view(), &mut ws),
        Err(Error::Model { .. })
    ));
    net.forward(Array2::zeros((2, 3)).view(), &mut ws).unwrap();
    assert!(matches!(
        net.backward(&mut ws, Array2::zeros((2, 3)).view(), &mut g),
        Err(Error::Model { .. })
    ));
    let mut wrong = Params::<f32>::zeros(&[3, 5, 2]);
    assert!(
        net.backward(&mut ws, Array2::zeros((2, 2)).view(), &mut wrong)
            .is_err()
    );
    assert!(Mlp::<f32>::new(3, &[0], 2, Activation::Relu, &mut rng(1)).is_err());
    let mut d = Array2::zeros((2, 2));
    assert!(
        loss::squared_error_selected(
            Array2::<f32>::zeros((2, 2)).view(),
            &[0, 2],
            &[0.0, 0.0],
            None,
            &mut d
        )
        .is_err()
    );
    assert!(
        loss::critic_loss(
            Array2::<f32>::zeros((2, 2)).view(),
            &[0.0; 2],
            &[1.0; 2],
            &mut d
        )
        .is_err()
    );
}

#[test]
fn workspace_reuse_across_batch_sizes_is_correct() {
    let net = Mlp::<f32>::new(5, &[8, 8], 3, Activation::Tanh, &mut rng(1)).unwrap();
    let x = uniform(&mut rng(2), (6, 5), 1.0).mapv(|v| v as f32);
    let full = net.predict(x.view()).unwrap();
    let mut ws = net.workspace(1);
    for k in [0, 3] {
        let row = x.slice(ndarray::s![k..k + 1, ..]);
        let y = net.forward(row, &mut ws).unwrap();
        assert_eq!(y.row(0), full.row(k));
    }
    assert_eq!(net.forward(x.view(), &mut ws).unwrap(), full);
    assert_eq!(ws.batch(), 6);
}

// ---------------------------------------------------------------- save/load

fn trained_pair<T: nn::Scalar>(seed: u64) -> (Mlp<T>, Adam<T>, Array2<T>) {
    let mut r = rng(seed);
    let mut net = Mlp::<T>::new(7, &[16, 16], 4, Activation::Relu, &mut r).unwrap();
    let mut adam = Adam::new(&net, 1e-3, Some(5.0));
    let x = uniform(&mut r, (8, 7), 1.0).mapv(T::cast_from);
    let mut ws = net.workspace(8);
    let mut g = net.zero_grads();
    let mut d = Array2::zeros((8, 4));
    let target: Vec<T> = (0..8).map(|k| T::cast_from(k as f64 * 0.1)).collect();
    for _ in 0..5 {
        let out = net.forward(x.view(), &mut ws).unwrap();
        loss::squared_error_selected(out, &[0, 1, 2, 3, 0, 1, 2, 3], &target, None, &mut d)
            .unwrap();
        net.backward(&mut ws, d.view(), &mut g).unwrap();
        adam.step(&mut net, &mut g).unwrap();
    }
    (net, adam, x)
}

fn roundtrip<T: nn::Scalar + Bits>() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("model.json");
    let (net, adam, x) = trained_pair::<T>(31);
    nn::save(&path, &net, Some(&adam)).unwrap();
    // Atomic write leaves only the target behind.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    let (net2, adam2) = nn::load_matching::<T>(&path, &net).unwrap();
    let adam2 = adam2.unwrap();
    assert_eq!(net2, net);
    assert_eq!(adam2, adam);
    let a = net.predict(x.view()).unwrap();
    let b = net2.predict(x.view()).unwrap();
    assert!(
        a.iter()
            .zip(b.iter())
            .all(|(p, q)| (*p).to_f64_bits() == (*q).to_f64_bits())
    );
    // Training continues identically after a reload.
    let (mut n1, mut a1, mut n2, mut a2) = (net.clone(), adam.clone(), net2, adam2);
    let mut g = n1.zero_grads();
    g.fill(T::cast_from(0.01));
    let mut g2 = g.clone();
    a1.step(&mut n1, &mut g).unwrap();
    a2.step(&mut n2, &mut g2).unwrap();
    assert_eq!(n1, n2);
    // Without optimiser state.
    nn::save(&path, &net, None).unwrap();
    let (net3, none) = nn::load::<T>(&path).unwrap();
    assert!(none.is_none());
    assert_eq!(net3, net);
}

trait Bits {
    fn to_f64_bits(self) -> u64;
}
impl Bits for f32 {
    fn to_f64_bits(self) -> u64 {
        self.to_bits() as u64
    }
}
impl Bits for f64 {
    fn to_f64_bits(self) -> u64 {
        self.to_bits()
    }
}

#[test]
fn save_load_round_trip_is_bit_identical() {
    roundtrip::<f32>();
    roundtrip::<f64>();
}

#[test]
fn loading_a_mismatched_or_broken_file_is_an_error_not_a_panic() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.json");
    let (net, adam, _) = trained_pair::<f32>(1);
    nn::save(&path, &net, Some(&adam)).unwrap();

    let other = Mlp::<f32>::new(7, &[16, 8], 4, Activation::Relu, &mut rng(0)).unwrap();
    assert!(matches!(
        nn::load_matching::<f32>(&path, &other),
        Err(Error::Model { .. })
    ));
    let tanh = Mlp::<f32>::new(7, &[16, 16], 4, Activation::Tanh, &mut rng(0)).unwrap();
    assert!(matches!(
        nn::load_matching::<f32>(&path, &tanh),
        Err(Error::Model { .. })
    ));
    assert!(matches!(nn::load::<f64>(&path), Err(Error::Model { .. })));

    let text = std::fs::read_to_string(&path).unwrap();
    let bad_sizes = text.replacen("\"sizes\":[7,16,16,4]", "\"sizes\":[7,16,15,4]", 1);
    assert_ne!(bad_sizes, text);
    let cases = [
        bad_sizes,
        text.replacen("\"shape\":[7,16]", "\"shape\":[16,7]", 1),
        text.replacen("\"data\":\"", "\"data\":\"1e0 ", 1),
        text.replacen("\"data\":\"", "\"data\":\"x ", 1),
        text[..text.len() / 2].to_string(),
        "{}".to_string(),
        text.replacen("uavcj-nn-checkpoint/1", "other/9", 1),
    ];
    for (i, c) in cases.iter().enumerate() {
        std::fs::write(&path, c).unwrap();
        match nn::load::<f32>(&path) {
            Err(Error::Model { .. }) => {}
            other => panic!("case {i}: {:?}", other.map(|_| ())),
        }
    }
    let missing = dir.path().join("absent.json");
    assert!(matches!(nn::load::<f32>(&missing), Err(Error::Io { .. })));
}

/// The single-row decision path computes the same function as the batched
/// forward pass (up to summation order), for both activations and any depth.
#[test]
fn forward_row_matches_batched_forward() {
    use uavcj::nn::RowScratch;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
    for (hidden, activation) in [
        (vec![64, 64], Activation::Relu),
        (vec![16], Activation::Tanh),
        (vec![], Activation::Relu),
    ] {
        let cfg = nn::NetConfig {
            hidden,
            activation,
            ..nn::NetConfig::default()
        };
        let net = Mlp::<f32>::from_config(71, 25, &cfg, &mut rng).unwrap();
        let mut ws = net.workspace(1);
        let mut scratch = RowScratch::default();
        for _ in 0..20 {
            let x: Vec<f32> = (0..71).map(|_| rng.random::<f32>() * 2.0 - 1.0).collect();
            let xa = Array2::from_shape_vec((1, 71), x.clone()).unwrap();
            let batched = net.forward(xa.view(), &mut ws).unwrap().row(0).to_vec();
            let row = net.forward_row(&x, &mut scratch).unwrap().to_vec();
            let scale = batched.iter().fold(1.0f32, |m, v| m.max(v.abs()));
            for (a, b) in batched.iter().zip(&row) {
                assert!((a - b).abs() <= 1e-5 * scale, "{a} vs {b}");
            }
        }
        assert!(net.forward_row(&[0.0; 3], &mut scratch).is_err());
    }
}

/// The size estimate that refuses oversized networks before allocating
/// counts exactly the parameters a built network has (×4: weights,
/// gradients, Adam's two moments, f32) plus a batch's units (×3).
#[test]
fn training_bytes_counts_the_parameters_a_network_has() {
    for (input, hidden, output, batch) in [
        (31, vec![64, 64], 9, 32),
        (71, vec![128], 15625, 8),
        (5, vec![], 3, 1),
        (49, vec![7, 11, 13], 1, 0),
    ] {
        let cfg = nn::NetConfig {
            hidden: hidden.clone(),
            ..nn::NetConfig::default()
        };
        let net = Mlp::<f32>::from_config(input, output, &cfg, &mut rng(1)).unwrap();
        let units: usize = input + hidden.iter().sum::<usize>() + output;
        let expected = net.n_params() as f64 * 16.0 + (batch * units) as f64 * 12.0;
        assert_eq!(cfg.training_bytes(input, output, batch), expected, "{hidden:?}");
    }
}
