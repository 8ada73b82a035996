"""Bring your own learner: individual Q-learning with Boltzmann policies, in numpy.

Every agent of ``uavcj.parallel_env`` learns on its own from the rewards it
receives, over the (t, h) state in the env's ``infos`` (Leslie & Collins,
"Individual Q-learning in normal form games", SIAM J. Control Optim. 2005):

    jammer i:  Q_i(s, k) += alpha * (r + gamma * V_i(s') - Q_i(s, k)),   k = a_i
               V_i(s') = sum_k pi_i(k | s') Q_i(s', k),  pi_i = softmax(Q_i / tau)
    Blue:      Q_B(s, b) += alpha * (r + gamma * V_B(s') - Q_B(s, b))
               V_B(s') = sum_b mu(b | s') Q_B(s', b),    mu = softmax(-Q_B / tau)

with V = 0 at t = T, alpha = 1 / n(s, action)^0.6, and the temperature tau
annealed from ``--tau0`` to ``--tau1``. Episodes start at a uniformly random
(t, h) (``reset(options=...)``). The judged policies are the averages of
pi and mu over the second half of training, weighted by visits; both sides
are then judged exactly by ``uavcj.judge``.

    python python/examples/independent_q.py --scenario 3v3 --episodes 20000
"""

import argparse
import time

import numpy as np

import uavcj


def softmax(z):
    e = np.exp(z - z.max(axis=-1, keepdims=True))
    return e / e.sum(axis=-1, keepdims=True)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--scenario", default="3v3")
    p.add_argument("--episodes", type=int, default=20000)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--tau0", type=float, default=2.0)
    p.add_argument("--tau1", type=float, default=0.05)
    args = p.parse_args()

    env = uavcj.parallel_env(args.scenario)
    g = env.game
    T, N, M, gamma = g.steps, g.blue_count, g.red_count, g.gamma
    rng = np.random.default_rng(args.seed)
    reds = env.possible_agents[:-1]

    # Row T is the terminal step: its values stay 0.
    q_red = np.zeros((T + 1, N, M, N))
    q_blue = np.zeros((T + 1, N, N))
    n_red = np.zeros((T, N, M, N))
    n_blue = np.zeros((T, N, N))
    avg_red = np.zeros((T, N, M, N))
    avg_blue = np.zeros((T, N, N))

    started = time.perf_counter()
    steps = 0
    for episode in range(args.episodes):
        frac = episode / max(args.episodes - 1, 1)
        tau = args.tau0 * (args.tau1 / args.tau0) ** frac
        averaging = frac >= 0.5
        _, infos = env.reset(options={"t": int(rng.integers(T)), "head": int(rng.integers(N))})
        t, h = infos["blue"]["t"], infos["blue"]["head"]
        pi, mu = softmax(q_red[t, h] / tau), softmax(-q_blue[t, h] / tau)
        while env.agents:
            targets = (rng.random((M, 1)) > pi.cumsum(axis=1)).sum(axis=1).clip(max=N - 1)
            b = min(int((rng.random() > mu.cumsum()).sum()), N - 1)
            actions = dict(zip(reds, targets.tolist()))
            actions["blue"] = b
            _, rewards, terms, _, infos = env.step(actions)
            r = rewards["red_0"]
            t2, h2 = infos["blue"]["t"], infos["blue"]["head"]
            pi2, mu2 = softmax(q_red[t2, h2] / tau), softmax(-q_blue[t2, h2] / tau)
            v_red = (pi2 * q_red[t2, h2]).sum(axis=1)  # one per jammer; 0 at T
            v_blue = mu2 @ q_blue[t2, h2]
            jam = np.arange(M)
            n_red[t, h, jam, targets] += 1
            n_blue[t, h, b] += 1
            a_red = n_red[t, h, jam, targets] ** -0.6
            q_red[t, h, jam, targets] += a_red * (r + gamma * v_red - q_red[t, h, jam, targets])
            q_blue[t, h, b] += n_blue[t, h, b] ** -0.6 * (r + gamma * v_blue - q_blue[t, h, b])
            if averaging:
                avg_red[t, h] += pi
                avg_blue[t, h] += mu
            t, h, pi, mu = t2, h2, pi2, mu2
            steps += 1
    seconds = time.perf_counter() - started

    # States never visited while averaging keep the final softmax.
    final_red = softmax(q_red[:T] / args.tau1)
    final_blue = softmax(-q_blue[:T] / args.tau1)
    seen = avg_blue.sum(axis=-1, keepdims=True) > 0
    red = np.where(seen[..., None], avg_red / np.maximum(avg_red.sum(-1, keepdims=True), 1e-300), final_red)
    blue = np.where(seen, avg_blue / np.maximum(avg_blue.sum(-1, keepdims=True), 1e-300), final_blue)

    print(f"{args.scenario}: {args.episodes} episodes, {steps} env steps in {seconds:.1f} s "
          f"({steps / seconds:.0f} steps/s), seed {args.seed}")
    for name, (x, y) in {"average policy": (red, blue), "final policy": (final_red, final_blue)}.items():
        j = uavcj.judge(args.scenario, x, y)
        v = j["value_s0"]
        print(f"{name}: V*_0 = {v:.4f}  J vs MPE Blue = {j['j_vs_mpe']:.4f}")
        print(f"  Red exploitability  {j['exploitability']:8.4f}  ({100 * j['exploitability'] / v:.2f} % of V*_0)")
        print(f"  Blue exploitability {j['blue_exploitability']:8.4f}  ({100 * j['blue_exploitability'] / v:.2f} % of V*_0)")
        print(f"  NashConv            {j['nash_conv']:8.4f}  ({100 * j['nash_conv'] / v:.2f} % of V*_0)")
    uniform = uavcj.judge(args.scenario, np.full((T, N, M, N), 1 / N), np.full((T, N, N), 1 / N))
    print(f"uniform reference: Red {100 * uniform['exploitability'] / uniform['value_s0']:.2f} %, "
          f"Blue {100 * uniform['blue_exploitability'] / uniform['value_s0']:.2f} % of V*_0")


if __name__ == "__main__":
    main()
