"""Train in several processes with SuperSuit's vector env, then judge exactly.

``--envs`` copies of ``uavcj.parallel_env`` run in ``--cpus`` worker
processes (SuperSuit's ``concat_vec_envs_v1`` over
``pettingzoo_env_to_vec_env_v1``; each copy is pickled into its worker, and
the workers are forked). One step of the vector env steps every copy; every
agent of every copy is one row of the batch, row ``k * (M + 1) + i`` being
agent i of copy k (the M jammers ``red_i``, then ``blue``), and a copy that
reaches t = T starts again at s_0 by itself.

The learner is individual Q-learning (Leslie & Collins, SIAM J. Control
Optim. 2005) over the state s = (t, h) the env reports in ``infos``, each
agent on its own reward (Red r, Blue -r), one update per batch:

    Q_i(s, a) += alpha * mean_{rows at (s, a)} (r + gamma * V_i(s') - Q_i(s, a))
    V_i(s') = sum_a pi_i(a | s') Q_i(s', a),   pi_i = softmax(Q_i / tau),   V_i = 0 at t = T

with alpha = 1 / n(s, a)^0.6 and tau annealed from ``--tau0`` to ``--tau1``.
The judged policies are the visit-weighted averages of pi over the second
half of training; ``uavcj.judge`` is given the training ``Game`` itself, so
both use one set of parameters.

    python python/examples/vector_independent_q.py --scenario 3v3 --envs 4 --cpus 2 --steps 2000

The defaults run in seconds and learn little (SuperSuit's vector env costs
milliseconds per step, far more than the game); ``--envs 8 --steps 20000``
learns more in a couple of minutes. ``batched_independent_q.py`` trains
on ``Game.step_batch`` instead, orders of magnitude faster.
"""

from __future__ import annotations

import argparse
import time
from typing import Any

import numpy as np
import numpy.typing as npt
import supersuit as ss  # type: ignore[import-untyped]

import uavcj

Array = npt.NDArray[np.float64]


def softmax(z: Array) -> Array:
    e = np.exp(z - z.max(axis=-1, keepdims=True))
    out: Array = e / e.sum(axis=-1, keepdims=True)
    return out


def states(infos: Any, rows: int) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.int64]]:
    """(t, h) of every row, from the infos of a step (a copy that has just
    ended reports the s_0 it starts again from)."""
    t = np.fromiter((infos[k]["t"] for k in range(rows)), dtype=np.int64, count=rows)
    h = np.fromiter((infos[k]["head"] for k in range(rows)), dtype=np.int64, count=rows)
    return t, h


Ints = npt.NDArray[np.int64]


def learn(vec: Any, game: uavcj.Game, args: argparse.Namespace) -> tuple[Array, Array]:
    """``args.steps`` steps of the vector env → (Q, visit-weighted sum of
    pi over the second half), both (T+1 or T, N, M+1, N)."""
    T, N, A, gamma = game.steps, game.blue_count, game.red_count + 1, game.gamma
    rows = args.envs * A
    agent: Ints = np.tile(np.arange(A), args.envs)  # each row's agent index
    rng = np.random.default_rng(args.seed)
    q = np.zeros((T + 1, N, A, N))  # row T is the terminal step: it stays 0
    visits = np.zeros((T, N, A, N))
    averaged = np.zeros((T, N, A, N))
    vec.reset(seed=args.seed)
    # Every copy starts at s_0 (read from the game: SuperSuit's subprocess
    # vector env returns reset's infos in its own packed form).
    t: Ints = np.zeros(rows, dtype=np.int64)
    h: Ints = np.full(rows, game.initial_head, dtype=np.int64)
    for step in range(args.steps):
        frac = step / max(args.steps - 1, 1)
        inv_tau = 1.0 / (args.tau0 * (args.tau1 / args.tau0) ** frac)
        pi = softmax(q[t, h, agent] * inv_tau)  # (rows, N)
        u = rng.random((rows, 1))
        actions = np.minimum((pi.cumsum(axis=1) < u).sum(axis=1), N - 1)
        _, rewards, terms, _, infos = vec.step(actions)
        t2, h2 = states(infos, rows)  # after an episode's end: s_0 of the next
        live = 1.0 - terms.astype(np.float64)
        v_next = (softmax(q[t2, h2, agent] * inv_tau) * q[t2, h2, agent]).sum(axis=1) * live
        target = rewards.astype(np.float64) + gamma * v_next
        idx = (t, h, agent, actions)
        flat = np.ravel_multi_index(idx, visits.shape)
        count = np.bincount(flat, minlength=visits.size).reshape(visits.shape)
        error = np.bincount(flat, weights=target - q[idx], minlength=visits.size).reshape(visits.shape)
        seen = count > 0
        visits += count
        q[:T][seen] += visits[seen] ** -0.6 * error[seen] / count[seen]
        if frac >= 0.5:
            np.add.at(averaged, (t, h, agent), pi)
        t, h = t2, h2
    return q, averaged


def main() -> None:
    p = argparse.ArgumentParser(description=(__doc__ or "").split("\n")[0])
    p.add_argument("--scenario", default="3v3")
    p.add_argument("--envs", type=int, default=4, help="copies of the env")
    p.add_argument("--cpus", type=int, default=2, help="worker processes (0: all in this one)")
    p.add_argument("--steps", type=int, default=2000, help="steps of the vector env")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--tau0", type=float, default=2.0)
    p.add_argument("--tau1", type=float, default=0.05)
    args = p.parse_args()

    game = uavcj.Game(args.scenario)
    T, N, M = game.steps, game.blue_count, game.red_count
    vec = ss.concat_vec_envs_v1(
        ss.pettingzoo_env_to_vec_env_v1(uavcj.parallel_env(game)),
        args.envs, num_cpus=args.cpus, base_class="gymnasium",
    )
    started = time.perf_counter()
    try:
        q, averaged = learn(vec, game, args)
    finally:
        vec.close()
    seconds = time.perf_counter() - started

    # States never visited while averaging keep the final softmax.
    final = softmax(q[:T] / args.tau1)
    total = averaged.sum(axis=-1, keepdims=True)
    policy = np.where(total > 0, averaged / np.maximum(total, 1e-300), final)
    red, blue = policy[:, :, :M, :], policy[:, :, M, :]

    env_steps = args.steps * args.envs
    print(f"{args.scenario}: {args.envs} envs in {args.cpus} processes, {env_steps} env steps "
          f"in {seconds:.1f} s ({env_steps / seconds:.0f} env steps/s), seed {args.seed}")
    # The training Game itself: the judged game has the trained parameters.
    j = uavcj.judge(game, red, blue, normalize=True)
    v = j["value_s0"]
    blue_x = j.get("blue_exploitability", float("nan"))
    print(f"average policy: V*_0 = {v:.4f}  J vs MPE Blue = {j['j_vs_mpe']:.4f}")
    print(f"  Red exploitability  {j['exploitability']:8.4f}  ({100 * j['exploitability'] / v:.2f} % of V*_0)")
    print(f"  Blue exploitability {blue_x:8.4f}  ({100 * blue_x / v:.2f} % of V*_0)")
    uniform = uavcj.judge(game, np.full((T, N, M, N), 1 / N), np.full((T, N, N), 1 / N))
    print(f"uniform reference: Red {100 * uniform['exploitability'] / v:.2f} %, "
          f"Blue {100 * uniform.get('blue_exploitability', float('nan')) / v:.2f} % of V*_0")


if __name__ == "__main__":
    main()
