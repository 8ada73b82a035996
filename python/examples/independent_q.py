"""Bring your own learner: individual Q-learning with Boltzmann policies, in numpy.

Every agent of ``uavcj.parallel_env`` learns on its own from the rewards it
receives, over the (t, h) state in the env's ``infos`` (Leslie & Collins,
"Individual Q-learning in normal form games", SIAM J. Control Optim. 2005):

    jammer i:  Q_i(s, k) += alpha * (r + gamma * V_i(s') - Q_i(s, k)),   k = a_i
               V_i(s') = sum_k pi_i(k | s') Q_i(s', k),  pi_i = softmax(Q_i / tau)
    Blue:      Q_B(s, b) += alpha * (r + gamma * V_B(s') - Q_B(s, b))
               V_B(s') = sum_b mu(b | s') Q_B(s', b),    mu = softmax(-Q_B / tau)

with V = 0 at t = T, alpha = 1 / n(s, action)^0.6, and the temperature tau
annealed from ``--tau0`` to ``--tau1``. Episodes start at a random (t, h)
(``reset(options=...)``), t drawn from the last steps first: over the
first half of training the earliest start sweeps from T - 1 back to 0. The judged policies are the averages of
pi and mu over the second half of training, weighted by visits; both sides
are then judged exactly by ``uavcj.judge``.

    python python/examples/independent_q.py --scenario 3v3 --episodes 25000
"""

import argparse
import math
import time

import numpy as np
import numpy.typing as npt

import uavcj


def softmax(z: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    e = np.exp(z - z.max(axis=-1, keepdims=True))
    out: npt.NDArray[np.float64] = e / e.sum(axis=-1, keepdims=True)
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=(__doc__ or "").split("\n")[0])
    p.add_argument("--scenario", default="3v3")
    p.add_argument("--episodes", type=int, default=25000)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--tau0", type=float, default=2.0)
    p.add_argument("--tau1", type=float, default=0.05)
    args = p.parse_args()

    env = uavcj.parallel_env(args.scenario)
    g = env.game
    T, N, M, gamma = g.steps, g.blue_count, g.red_count, g.gamma
    rng = np.random.default_rng(args.seed)
    reds = env.possible_agents[:-1]

    # Tables as nested lists (pure Python is faster than numpy on rows of N).
    # Row T is the terminal step: its values stay 0.
    q_red: list[list[list[list[float]]]] = [[[[0.0] * N for _ in range(M)] for _ in range(N)] for _ in range(T + 1)]
    q_blue: list[list[list[float]]] = [[[0.0] * N for _ in range(N)] for _ in range(T + 1)]
    n_red = [[[[0] * N for _ in range(M)] for _ in range(N)] for _ in range(T)]
    n_blue = [[[0] * N for _ in range(N)] for _ in range(T)]
    avg_red = np.zeros((T, N, M, N))
    avg_blue = np.zeros((T, N, N))

    def boltzmann(q: list[float], scale: float) -> list[float]:
        top = max(q) if scale > 0 else min(q)
        e = [math.exp((v - top) * scale) for v in q]
        z = sum(e)
        return [v / z for v in e]

    def draw(p: list[float], u: float) -> int:
        acc = 0.0
        for k, pk in enumerate(p):
            acc += pk
            if u < acc:
                return k
        return len(p) - 1

    started = time.perf_counter()
    steps = 0
    for episode in range(args.episodes):
        frac = episode / max(args.episodes - 1, 1)
        inv_tau = 1.0 / (args.tau0 * (args.tau1 / args.tau0) ** frac)
        averaging = frac >= 0.5
        # Starts sweep back from the last step to the first over the first
        # half (values are learnt from the end), then cover every step.
        first = int((T - 1) * max(0.0, 1.0 - 2.0 * frac))
        start = int(rng.integers(first, T))
        _, infos = env.reset(options={"t": start, "head": int(rng.integers(N))})
        t, h = infos["blue"]["t"], infos["blue"]["head"]
        pis = [boltzmann(q, inv_tau) for q in q_red[t][h]]
        mu = boltzmann(q_blue[t][h], -inv_tau)
        while env.agents:
            u = rng.random(M + 1).tolist()
            targets = [draw(pi, u[i]) for i, pi in enumerate(pis)]
            b = draw(mu, u[M])
            actions = dict(zip(reds, targets))
            actions["blue"] = b
            _, rewards, _, _, infos = env.step(actions)
            r = rewards["red_0"]
            t2, h2 = infos["blue"]["t"], infos["blue"]["head"]
            pis2 = [boltzmann(q, inv_tau) for q in q_red[t2][h2]]
            mu2 = boltzmann(q_blue[t2][h2], -inv_tau)
            for i, k in enumerate(targets):
                v_next = sum(p * q for p, q in zip(pis2[i], q_red[t2][h2][i]))  # 0 at T
                n_red[t][h][i][k] += 1
                q = q_red[t][h][i]
                q[k] += n_red[t][h][i][k] ** -0.6 * (r + gamma * v_next - q[k])
            v_next = sum(p * q for p, q in zip(mu2, q_blue[t2][h2]))
            n_blue[t][h][b] += 1
            q = q_blue[t][h]
            q[b] += n_blue[t][h][b] ** -0.6 * (r + gamma * v_next - q[b])
            if averaging:
                avg_red[t, h] += pis
                avg_blue[t, h] += mu
            t, h, pis, mu = t2, h2, pis2, mu2
            steps += 1
    seconds = time.perf_counter() - started
    q_red_array, q_blue_array = np.array(q_red), np.array(q_blue)

    # States never visited while averaging keep the final softmax.
    final_red = softmax(q_red_array[:T] / args.tau1)
    final_blue = softmax(-q_blue_array[:T] / args.tau1)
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
