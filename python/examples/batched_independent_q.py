"""Independent Q-learning on batched episodes in several processes, judged exactly.

Each iteration, ``--workers`` forked processes each play ``--episodes``
episodes from s_0 in lockstep with ``Game.step_batch`` (one call per step
for all of them), every agent drawing from its current Boltzmann policy;
they send back the transitions, and the learner updates backwards in t,
so that a step's targets use the values just updated one step later:

    Q_i(t, h, a) += alpha * mean_{transitions at (t, h, a)} (r_i + gamma * V_i(t+1, h') - Q_i(t, h, a))
    V_i(t, h) = sum_a pi_i(a | t, h) Q_i(t, h, a),   pi_i = softmax(Q_i / tau),   V_i = 0 at t = T

for the M jammers (r_i = r) and Blue (r_i = -r), alpha = 1 / n(t, h, a)^0.6
and tau annealed from ``--tau0`` to ``--tau1``. The judged policies are the
visit-weighted averages of pi over the second half of training, judged by
``uavcj.judge`` on the training ``Game`` itself. Workers are forked after
this process has solved on the library's thread pool: each builds its own.

    python python/examples/batched_independent_q.py --scenario 3v3 --workers 2 --iterations 100
"""

from __future__ import annotations

import argparse
import multiprocessing
import time

import numpy as np
import numpy.typing as npt

import uavcj

Array = npt.NDArray[np.float64]
Ints = npt.NDArray[np.int64]
Batch = tuple[Ints, Ints, Ints, Array, Ints]  # t, h, actions (E, A), reward, next h


def softmax(z: Array) -> Array:
    e = np.exp(z - z.max(axis=-1, keepdims=True))
    out: Array = e / e.sum(axis=-1, keepdims=True)
    return out


def rollout(game: uavcj.Game, policy: Array, episodes: int, seed: int) -> list[Batch]:
    """``episodes`` episodes from s_0 under ``policy`` (T, N, M+1, N): one
    batch of transitions per step t."""
    T, N, M = game.steps, game.blue_count, game.red_count
    rng = np.random.default_rng(seed)
    t: Ints = np.zeros(episodes, dtype=np.int64)
    h: Ints = np.full(episodes, game.initial_head, dtype=np.int64)
    out = []
    for _ in range(T):
        p = policy[t, h]  # (E, M+1, N)
        u = rng.random((episodes, M + 1, 1))
        a: Ints = np.minimum((p.cumsum(axis=-1) < u).sum(axis=-1), N - 1)
        r, t2, h2, _ = game.step_batch(t, h, a[:, :M], a[:, M])
        out.append((t, h, a, r, h2))
        t, h = t2, h2
    return out


def worker(job: tuple[uavcj.Game, Array, int, int]) -> list[Batch]:
    return rollout(*job)


def main() -> None:
    p = argparse.ArgumentParser(description=(__doc__ or "").split("\n")[0])
    p.add_argument("--scenario", default="3v3")
    p.add_argument("--workers", type=int, default=2, help="worker processes")
    p.add_argument("--episodes", type=int, default=256, help="episodes per worker per iteration")
    p.add_argument("--iterations", type=int, default=100)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--tau0", type=float, default=2.0)
    p.add_argument("--tau1", type=float, default=0.05)
    args = p.parse_args()

    game = uavcj.Game(args.scenario)
    T, N, M, gamma = game.steps, game.blue_count, game.red_count, game.gamma
    A = M + 1
    sign = np.array([1.0] * M + [-1.0])  # each agent's share of r
    q = np.zeros((T + 1, N, A, N))  # row T is the terminal step: it stays 0
    visits = np.zeros((T, N, A, N))
    averaged = np.zeros((T, N, A, N))
    v_star = uavcj.solve(game)["value_s0"]  # a parallel solve before forking

    started = time.perf_counter()
    steps = 0
    with multiprocessing.get_context("fork").Pool(args.workers) as pool:
        for it in range(args.iterations):
            frac = it / max(args.iterations - 1, 1)
            inv_tau = 1.0 / (args.tau0 * (args.tau1 / args.tau0) ** frac)
            pi = softmax(q[:T] * inv_tau)
            jobs = [(game, pi, args.episodes, args.seed * 100_003 + it * args.workers + w)
                    for w in range(args.workers)]
            batches = pool.map(worker, jobs)
            for step in reversed(range(T)):  # backwards: targets use V(t+1) just updated
                t = np.concatenate([b[step][0] for b in batches])
                h = np.concatenate([b[step][1] for b in batches])
                a = np.concatenate([b[step][2] for b in batches])  # (E, A)
                r = np.concatenate([b[step][3] for b in batches])
                h2 = np.concatenate([b[step][4] for b in batches])
                e = len(t)
                v_next = (softmax(q[step + 1, h2] * inv_tau) * q[step + 1, h2]).sum(axis=-1)  # (E, A)
                target = r[:, None] * sign + gamma * v_next
                agent = np.broadcast_to(np.arange(A), (e, A))
                idx = (np.broadcast_to(t[:, None], (e, A)), np.broadcast_to(h[:, None], (e, A)), agent, a)
                flat = np.ravel_multi_index(idx, visits.shape).ravel()
                count = np.bincount(flat, minlength=visits.size).reshape(visits.shape)
                error = np.bincount(flat, weights=(target - q[idx]).ravel(), minlength=visits.size)
                seen = count > 0
                visits += count
                q[:T][seen] += visits[seen] ** -0.6 * error.reshape(visits.shape)[seen] / count[seen]
                if frac >= 0.5:
                    np.add.at(averaged, (t, h), pi[t, h])
                steps += e
    seconds = time.perf_counter() - started

    # States never visited while averaging keep the final softmax.
    final = softmax(q[:T] / args.tau1)
    total = averaged.sum(axis=-1, keepdims=True)
    policy = np.where(total > 0, averaged / np.maximum(total, 1e-300), final)
    red, blue = policy[:, :, :M, :], policy[:, :, M, :]

    print(f"{args.scenario}: {args.workers} processes, {steps} env steps in {seconds:.1f} s "
          f"({steps / seconds:.0f} env steps/s), seed {args.seed}")
    j = uavcj.judge(game, red, blue, normalize=True)
    v = j["value_s0"]
    assert abs(v - v_star) <= 1e-9 * v_star
    blue_x = j.get("blue_exploitability", float("nan"))
    print(f"average policy: V*_0 = {v:.4f}  J vs MPE Blue = {j['j_vs_mpe']:.4f}")
    print(f"  Red exploitability  {j['exploitability']:8.4f}  ({100 * j['exploitability'] / v:.2f} % of V*_0)")
    print(f"  Blue exploitability {blue_x:8.4f}  ({100 * blue_x / v:.2f} % of V*_0)")
    uniform = uavcj.judge(game, np.full((T, N, M, N), 1 / N), np.full((T, N, N), 1 / N))
    print(f"uniform reference: Red {100 * uniform['exploitability'] / v:.2f} %, "
          f"Blue {100 * uniform.get('blue_exploitability', float('nan')) / v:.2f} % of V*_0")


if __name__ == "__main__":
    main()
