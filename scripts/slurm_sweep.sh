#!/usr/bin/env bash
# Submits a sweep as a Slurm job array, one shard per array task, and a
# merge job that runs after every shard succeeded (afterok).
#
#   scripts/slurm_sweep.sh GRID.toml [extra sweep args, e.g. --out results --jobs 4]
#
# Environment: SHARDS (default 8) tasks; UAVCJ (default target/release/uavcj)
# the binary; SBATCH_ARGS extra sbatch options for both jobs (partition,
# time, account), e.g. SBATCH_ARGS="--partition=cpu --time=04:00:00".
# Every shard writes into the same results dir without clashing (disjoint
# runs, atomic run directories); rerunning the script resumes.
set -euo pipefail

if [[ $# -lt 1 ]]; then
    echo "usage: $0 GRID.toml [extra uavcj sweep args]" >&2
    exit 2
fi
GRID=$1
shift
SHARDS=${SHARDS:-8}
UAVCJ=${UAVCJ:-target/release/uavcj}
SBATCH_ARGS=${SBATCH_ARGS:-}

[[ -f $GRID ]] || { echo "$0: no grid file $GRID" >&2; exit 2; }
[[ -x $UAVCJ ]] || { echo "$0: no binary $UAVCJ (cargo build --release)" >&2; exit 2; }

# Validate the grid (and the extra args) before submitting anything; the
# first line of the dry run is "grid <name> (...)".
plan=$("$UAVCJ" sweep "$GRID" "$@" --dry-run)
name=$(awk 'NR == 1 { print $2 }' <<<"$plan")

# The grid dir the merge job combines: <--out DIR, else results>/<name>.
OUT=results
args=("$@")
for ((i = 0; i < ${#args[@]}; i++)); do
    case ${args[i]} in
        --out) OUT=${args[i + 1]} ;;
        --out=*) OUT=${args[i]#--out=} ;;
    esac
done

mkdir -p slurm-logs
quoted=$(printf ' %q' "$@")
# shellcheck disable=SC2086
array_id=$(sbatch --parsable $SBATCH_ARGS \
    --job-name="uavcj-sweep" --array="0-$((SHARDS - 1))" \
    --output="slurm-logs/sweep-%A_%a.out" \
    --wrap="$(printf '%q' "$UAVCJ") sweep $(printf '%q' "$GRID")$quoted --no-report --shard \$((SLURM_ARRAY_TASK_ID+1))/$SHARDS")
# shellcheck disable=SC2086
merge_id=$(sbatch --parsable $SBATCH_ARGS \
    --job-name="uavcj-merge" --dependency="afterok:${array_id}" \
    --output="slurm-logs/merge-%j.out" \
    --wrap="$(printf '%q' "$UAVCJ") merge $(printf '%q' "$OUT/$name")")
echo "submitted sweep array ${array_id} (${SHARDS} shards) and merge job ${merge_id}"
