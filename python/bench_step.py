"""Steps per second of `Game.step` (one call per transition),
`Game.step_batch` (one call per batch of numpy arrays) and the
ParallelEnv's `env.step`, on one scenario; prints one line per way.

    python python/bench_step.py [--scenario 3v3] [--batch 100000]
"""

import argparse
import pathlib
import statistics
import sys
import time

import numpy as np

# The installed package, not the sources beside this script (no _core there).
HERE = pathlib.Path(__file__).resolve().parent
sys.path = [p for p in sys.path if pathlib.Path(p or ".").resolve() != HERE]
import uavcj  # noqa: E402


def rate(fn, steps, repeats=5):
    """Median steps per second over `repeats` timings of `fn` (one warm-up)."""
    fn()
    times = []
    for _ in range(repeats):
        started = time.perf_counter()
        fn()
        times.append(time.perf_counter() - started)
    return steps / statistics.median(times)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--scenario", default="3v3")
    p.add_argument("--batch", type=int, default=100_000)
    args = p.parse_args()
    g = uavcj.Game(args.scenario)
    rng = np.random.default_rng(0)
    b = args.batch
    t = rng.integers(0, g.steps, b)
    head = rng.integers(0, g.blue_count, b)
    targets = rng.integers(0, g.blue_count, (b, g.red_count))
    nxt = rng.integers(0, g.blue_count, b)
    singles = list(zip(t.tolist(), head.tolist(), targets.tolist(), nxt.tolist()))[:20_000]

    def single():
        step = g.step
        for args_ in singles:
            step(*args_)

    env = uavcj.parallel_env(g)
    actions = {a: 1 for a in env.possible_agents}
    env_steps = 20_000

    def env_loop():
        env.reset()
        for _ in range(env_steps):
            if not env.agents:
                env.reset()
            env.step(actions)

    print(f"{args.scenario}: Game.step        {rate(single, len(singles)):12.0f} steps/s")
    print(f"{args.scenario}: Game.step_batch  {rate(lambda: g.step_batch(t, head, targets, nxt), b):12.0f} steps/s (batches of {b})")
    print(f"{args.scenario}: env.step         {rate(env_loop, env_steps):12.0f} steps/s")


if __name__ == "__main__":
    main()
