"""Time `uavcj.judge` per call (median over repeated calls, after a warm-up
that solves and caches the referee) and write results/benches/python-judge.csv.

    python python/bench_judge.py [--calls 20]
"""

import argparse
import csv
import os
import pathlib
import statistics
import sys
import time

import numpy as np

# The installed package, not the sources beside this script (no _core there).
HERE = pathlib.Path(__file__).resolve().parent
sys.path = [p for p in sys.path if pathlib.Path(p or ".").resolve() != HERE]
import uavcj  # noqa: E402

REPO = HERE.parent


def policies(scenario, form, rng):
    g = uavcj.Game(scenario)
    t, n, m = g.steps, g.blue_count, g.red_count
    x = rng.dirichlet(np.ones(n), size=(t, n, m))
    if form == "joint":
        joint = np.ones((t, n, 1))
        for i in range(m):
            joint = (x[:, :, i, :, None] * joint[:, :, None, :]).reshape(t, n, -1)
        x = joint
    return x, rng.dirichlet(np.ones(n), size=(t, n))


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--calls", type=int, default=20)
    p.add_argument("--out", default=str(REPO / "results" / "benches" / "python-judge.csv"))
    args = p.parse_args()
    rng = np.random.default_rng(0)
    rows = []
    for scenario, form in [("3v3", "product"), ("3v3", "joint"), ("line-10v10", "product"), ("line-20v20", "product")]:
        red, blue = policies(scenario, form, rng)
        started = time.perf_counter()
        uavcj.judge(scenario, red, blue)  # solves the referee once
        first_ms = 1e3 * (time.perf_counter() - started)
        times = []
        for _ in range(args.calls):
            started = time.perf_counter()
            uavcj.judge(scenario, red, blue)
            times.append(1e3 * (time.perf_counter() - started))
        rows.append({
            "scenario": scenario, "form": form, "calls": args.calls,
            "median_ms": round(statistics.median(times), 3),
            "first_call_ms": round(first_ms, 1),
        })
        print(rows[-1])
    tmp = args.out + ".tmp"
    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    with open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    os.replace(tmp, args.out)


if __name__ == "__main__":
    main()
