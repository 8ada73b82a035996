#!/usr/bin/env python3
"""Time the partition form's exact solve on one core at growing swarm sizes.

Usage: scripts/partition_scale.py [--timeout SECONDS] [--out FILE.csv] SCENARIO...
Runs `target/release/uavcj solve --scenario S --set physics=P --form
partition --json` with RAYON_NUM_THREADS=1 for P in outage and rate and
appends one row per solve to FILE.csv (default
results/benches/partition-scale.csv): scenario, physics, value_s0,
value_error_bound, rounds, solve_seconds, finished (false when the solve
did not end within the timeout; the other fields are then empty).
"""
import csv
import json
import os
import pathlib
import subprocess
import sys

FIELDS = ["scenario", "physics", "value_s0", "value_error_bound", "rounds",
          "solve_seconds", "timeout_seconds", "finished"]


def main(argv):
    timeout, out = 1200.0, pathlib.Path("results/benches/partition-scale.csv")
    scenarios = []
    it = iter(argv)
    for a in it:
        if a == "--timeout":
            timeout = float(next(it))
        elif a == "--out":
            out = pathlib.Path(next(it))
        else:
            scenarios.append(a)
    if not scenarios:
        sys.exit(__doc__)
    new = not out.exists()
    out.parent.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ, RAYON_NUM_THREADS="1")
    with out.open("a", newline="") as f:
        w = csv.DictWriter(f, FIELDS)
        if new:
            w.writeheader()
        for scenario in scenarios:
            for physics in ["outage", "rate"]:
                row = {"scenario": scenario, "physics": physics,
                       "timeout_seconds": timeout, "finished": "false"}
                try:
                    done = subprocess.run(
                        ["target/release/uavcj", "solve", "--scenario", scenario,
                         "--set", f"physics={physics}", "--form", "partition", "--json"],
                        capture_output=True, text=True, timeout=timeout, env=env, check=True)
                    d = json.loads(done.stdout)
                    row.update(value_s0=d["value_s0"], value_error_bound=d["value_error_bound"],
                               rounds=d["row_generation_rounds"],
                               solve_seconds=d["solve_seconds"], finished="true")
                except subprocess.TimeoutExpired:
                    pass
                w.writerow(row)
                f.flush()
                print(row, flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
