#!/usr/bin/env python3
"""Collect criterion medians into results/benches/<bench>.csv.

Usage: scripts/bench_medians.py GROUP_PREFIX... --out results/benches/lp.csv
Reads target/criterion/<group>/<function>/<parameter>/new/estimates.json
(the last `cargo bench` run) for every group whose name starts with a
prefix, and writes group,function,parameter,median_ns,lower_ns,upper_ns.
"""
import csv
import json
import pathlib
import sys


def main(argv):
    if "--out" not in argv:
        sys.exit("usage: bench_medians.py PREFIX... --out FILE.csv")
    i = argv.index("--out")
    prefixes, out = argv[:i], pathlib.Path(argv[i + 1])
    root = pathlib.Path("target/criterion")
    rows = []
    for est in sorted(root.glob("**/new/estimates.json")):
        parts = est.relative_to(root).parts[:-2]
        if not parts or not any(parts[0].startswith(p) for p in prefixes):
            continue
        group, function = parts[0], parts[1] if len(parts) > 1 else ""
        parameter = parts[2] if len(parts) > 2 else ""
        median = json.loads(est.read_text())["median"]
        ci = median["confidence_interval"]
        rows.append([group, function, parameter, f"{median['point_estimate']:.1f}",
                     f"{ci['lower_bound']:.1f}", f"{ci['upper_bound']:.1f}"])
    if not rows:
        sys.exit(f"no criterion results under {root} for {prefixes}")
    out.parent.mkdir(parents=True, exist_ok=True)
    with out.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["group", "function", "parameter", "median_ns", "ci_lower_ns", "ci_upper_ns"])
        w.writerows(rows)
    print(f"{len(rows)} medians -> {out}")


if __name__ == "__main__":
    main(sys.argv[1:])
