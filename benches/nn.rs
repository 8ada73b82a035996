//! One training step (forward + loss + backward + Adam) at batch 32 for the
//! real network shapes: M2DQN's Q-network with the dense head (N^M·N
//! outputs) and the additive head (N·(1 + M·N) outputs, the default), and
//! M2AC's actor (M·N logits) and critic (1 output), at 3v3, 4v4 and 5v5,
//! f32, default hidden widths. obs_dim = 2(M+N) + N² + M² + 1.

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use ndarray::Array2;
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use uavcj::nn::{Adam, AdditiveQ, FactorisedPolicy, Mlp, NetConfig, QLayout, loss};

const BATCH: usize = 32;
const N_BATCHES: usize = 64;

enum Head {
    Q(QLayout),
    AdditiveQ(AdditiveQ),
    Actor(FactorisedPolicy),
    Critic,
}

fn bench_step(c: &mut Criterion, name: &str, obs_dim: usize, head: Head) {
    let cfg = NetConfig::default();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    let outputs = match &head {
        Head::Q(q) => q.n_outputs(),
        Head::AdditiveQ(q) => q.n_outputs(),
        Head::Actor(p) => p.n_logits(),
        Head::Critic => 1,
    };
    let mut net = Mlp::<f32>::from_config(obs_dim, outputs, &cfg, &mut rng).expect("valid shapes");
    let mut adam = Adam::from_config(&net, &cfg);
    let mut ws = net.workspace(BATCH);
    let mut grads = net.zero_grads();
    let mut d_out = Array2::<f32>::zeros((BATCH, outputs));
    // Several random batches, cycled, as a learner sees fresh samples: a single
    // fixed batch would be fitted to near-zero gradients.
    let batches: Vec<(Array2<f32>, Vec<f32>)> = (0..N_BATCHES)
        .map(|_| {
            let x = Array2::from_shape_fn((BATCH, obs_dim), |_| rng.random::<f32>());
            let t = (0..BATCH)
                .map(|_| 10.0 * rng.random::<f32>() - 5.0)
                .collect();
            (x, t)
        })
        .collect();
    let rho: Vec<f32> = (0..BATCH)
        .map(|_| 2.0 * rng.random::<f32>() - 1.0)
        .collect();
    // Random samples: the dense head's output indices, the additive head's
    // (a, b) pairs, the actor's joint actions.
    let mut draw =
        |k: usize| -> Vec<usize> { (0..BATCH).map(|_| rng.random_range(0..k)).collect() };
    let (index, red, blue): (Vec<usize>, Vec<usize>, Vec<usize>) = match &head {
        Head::Q(q) => (draw(q.n_outputs()), vec![], vec![]),
        Head::AdditiveQ(q) => (vec![], draw(q.red_actions()), draw(q.blue_actions())),
        Head::Actor(p) => (
            vec![],
            draw(p.n_joint())
                .into_iter()
                .flat_map(|a| p.decode(a).expect("a joint action"))
                .collect(),
            vec![],
        ),
        Head::Critic => (vec![], vec![], vec![]),
    };
    let mut group = c.benchmark_group("train_step_b32");
    group
        .sample_size(20)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    let mut next = 0;
    group.bench_function(name, |b| {
        b.iter(|| {
            let (x, target) = &batches[next % N_BATCHES];
            next += 1;
            let out = net.forward(black_box(x.view()), &mut ws).expect("shapes");
            let l = match &head {
                Head::Q(_) => loss::squared_error_selected(out, &index, target, None, &mut d_out),
                Head::AdditiveQ(q) => {
                    loss::squared_error_additive(q, out, &red, &blue, target, &mut d_out)
                }
                Head::Actor(p) => loss::actor_loss(p, out, &red, &rho, &mut d_out),
                Head::Critic => loss::critic_loss(out, target, &rho, &mut d_out),
            }
            .expect("shapes");
            net.backward(&mut ws, d_out.view(), &mut grads)
                .expect("shapes");
            adam.step(&mut net, &mut grads).expect("finite gradients");
            black_box(l)
        })
    });
    group.finish();
}

fn train_steps(c: &mut Criterion) {
    for k in [3usize, 4, 5] {
        let (m, n) = (k, k);
        let obs_dim = 2 * (m + n) + n * n + m * m + 1;
        let joint = n.pow(m as u32);
        let size = format!("{m}v{n}");
        bench_step(
            c,
            &format!("q_net_{size}_{}out", joint * n),
            obs_dim,
            Head::Q(QLayout::new(joint, n).expect("layout")),
        );
        bench_step(
            c,
            &format!("q_net_additive_{size}_{}out", n * (1 + m * n)),
            obs_dim,
            Head::AdditiveQ(AdditiveQ::new(m, n).expect("additive head")),
        );
        bench_step(
            c,
            &format!("actor_{size}_{}out", m * n),
            obs_dim,
            Head::Actor(FactorisedPolicy::new(m, n).expect("policy")),
        );
        bench_step(c, &format!("critic_{size}_1out"), obs_dim, Head::Critic);
    }
}

criterion_group!(benches, train_steps);
criterion_main!(benches);
