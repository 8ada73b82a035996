#!/usr/bin/env bash
# Solves every built-in scenario exactly with both LP methods and stores the
# JSON of `uavcj solve --json` under results/equilibrium/, one file each.
# Each file is written to a temporary name and renamed, so a failed or
# interrupted run never leaves a half-written result.
#
# Usage: scripts/solve-all.sh [extra cargo flags, e.g. --features highs]
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release "$@"
out=results/equilibrium
mkdir -p "$out"
for scenario in 2v2-toy 3v3 4v4 5v5; do
  for lp in ds ipm; do
    tmp=$(mktemp "$out/.$scenario-$lp.XXXXXX")
    target/release/uavcj solve --scenario "$scenario" --lp "$lp" --json > "$tmp"
    chmod 644 "$tmp"   # mktemp makes it private
    mv "$tmp" "$out/$scenario-$lp.json"
    echo "$out/$scenario-$lp.json"
  done
done
