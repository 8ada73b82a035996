#!/usr/bin/env bash
# Submits a sweep to Slurm: a job array with one shard per task, then a merge
# job that runs once every task has ended, however it ended.
#
#   scripts/slurm_sweep.sh GRID.toml [extra uavcj sweep args, e.g. --out results --jobs 4]
#
# Task i runs `uavcj sweep GRID ARGS --jobs J --no-report --shard i+1/SHARDS`
# on J CPUs (--cpus-per-task=J). The merge job (afterany) checks that every
# shard's runs are complete, runs `uavcj merge DIR && uavcj figures DIR &&
# uavcj report DIR` (DIR = <--out, default results>/<grid name>), or else
# names each failed shard and its log, merges the complete runs only and
# fails. Resubmitting the same command resumes (complete runs are skipped)
# and cancels the grid's stale merge job. Works from any directory.
#
# Environment:
#   SHARDS             array tasks (default 8; a positive integer)
#   UAVCJ              the binary (default <this repo>/target/release/uavcj)
#   SBATCH_ARGS        extra sbatch options of the shards only (partition,
#                      time, account...), split into words like a shell does
#                      (quotes allowed) but never expanded
#   MERGE_SBATCH_ARGS  the same for the merge job (default: none; it needs
#                      one CPU and little memory)
#   LOG_DIR            where the jobs' logs go (default: slurm-logs/ beside
#                      the results dir, e.g. ./slurm-logs for --out results)
# CPUs: --jobs J in the args requests --cpus-per-task=J for the shards; a
# --cpus-per-task=C (or -c C) in SBATCH_ARGS passes --jobs C; with neither,
# each shard gets one CPU and --jobs 1.
#
# Exit status: 0 submitted, 2 refused (nothing submitted), 1 sbatch failed.
# (`--merge-step` is the merge job's entry point, not for direct use.)
set -euo pipefail

prog=${0##*/}
here=$(cd -- "$(dirname -- "${BASH_SOURCE[0]}")" && pwd -P)
self=$here/$(basename -- "${BASH_SOURCE[0]}")
repo=$(dirname -- "$here")

die() { printf '%s: %s\n' "$prog" "$*" >&2; exit 2; }

usage() { # usage [STATUS]: 0 prints the header comment to stdout
    if [[ ${1:-2} == 0 ]]; then
        sed -n '2,/^set -euo/{/^set -euo/d;s/^# \{0,1\}//;p}' "$self"
        exit 0
    fi
    echo "usage: $prog GRID.toml [extra uavcj sweep args]  (env: SHARDS UAVCJ SBATCH_ARGS MERGE_SBATCH_ARGS LOG_DIR; --help)" >&2
    exit 2
}

# One word quoted for POSIX sh (the /bin/sh that runs sbatch --wrap may be
# dash): single quotes, each ' written as '\''.
sq() { printf "'%s'" "${1//\'/\'\\\'\'}"; }
sq_words() {
    local w out=""
    for w in "$@"; do out+=" $(sq "$w")"; done
    printf '%s' "${out# }"
}

# split_words NAME VAR: the words of environment variable VAR into array
# NAME, quotes honoured (xargs' rules), nothing expanded or globbed.
split_words() {
    local -n _words=$1
    local text=${!2:-}
    _words=()
    xargs -r printf '' <<<"$text" 2>/dev/null || die "cannot split $2 into words (unmatched quote?): $text"
    mapfile -d '' _words < <(xargs -r printf '%s\0' <<<"$text")
}

# Absolute form of a path (need not exist).
abspath() { if [[ $1 == /* ]]; then printf '%s' "$1"; else printf '%s' "$PWD/$1"; fi; }

# The merge job: bash slurm_sweep.sh --merge-step DIR NAME SHARDS ARRAY LOG_DIR
#   RESUME UAVCJ GRID -- SHARD_ARGS...
merge_step() {
    local dir=$1 name=$2 shards=$3 array=$4 logdir=$5 resume=$6 uavcj=$7 grid=$8
    shift 9
    local k task plan id n incomplete state log failed=0
    echo "merge of grid $name ($dir): checking the runs of $shards shards of array $array"
    for ((k = 1; k <= shards; k++)); do
        task=$((k - 1))
        if ! plan=$("$uavcj" sweep "$grid" "$@" --shard "$k/$shards" --list-runs); then
            echo "FAILED: cannot list the runs of shard $k/$shards (above)"
            failed=$((failed + 1))
            continue
        fi
        n=0 incomplete=0
        # --list-runs: a header, then grid_name, grid_dir, runs_in_grid,
        # run_id, complete (tab-separated) per run of the shard.
        while IFS=$'\t' read -r _ _ _ id done; do
            n=$((n + 1))
            [[ $done == 1 ]] || incomplete=$((incomplete + 1))
        done < <(tail -n +2 <<<"$plan")
        ((incomplete > 0)) || continue
        failed=$((failed + 1))
        state=$(sacct -n -X -P -j "${array}_$task" -o State,ExitCode 2>/dev/null | head -n 1) || state=""
        if [[ -z $state ]]; then
            state=$(scontrol show job -o "${array}_$task" 2>/dev/null |
                grep -o 'JobState=[^ ]*\|ExitCode=[^ ]*' | tr '\n' ' ') || state=""
        fi
        state=${state%% }
        echo "FAILED: shard $k/$shards (array task ${array}_$task${state:+, $state}): $incomplete of $n runs incomplete"
        log=$logdir/sweep-$name-${array}_$task.out
        if [[ -f $log ]]; then
            echo "  log: $log, ending:"
            tail -n 5 "$log" | sed 's/^/    /'
        else
            echo "  log: $log (none: the task never started)"
        fi
    done
    if ((failed > 0)); then
        if ((failed < shards)); then
            "$uavcj" merge "$dir" || echo "(the merge of the complete runs failed too)"
        fi
        echo "$failed of $shards shards failed: merged their complete runs only; no figures or report"
        echo "resume (complete runs are skipped): $resume"
        exit 1
    fi
    "$uavcj" merge "$dir" && "$uavcj" figures "$dir" && "$uavcj" report "$dir"
    echo "grid $name complete: tables, figures/ and report.md in $dir"
}

[[ $# -ge 1 ]] || usage
case $1 in
    --merge-step) shift; merge_step "$@"; exit ;;
    -h | --help) usage 0 ;;
esac

grid=$1
shift
args=("$@")
[[ -f $grid ]] || die "no grid file $grid"
SHARDS=${SHARDS:-8}
[[ $SHARDS =~ ^[1-9][0-9]*$ ]] || die "SHARDS must be a positive integer, not '$SHARDS'"

# The script adds --shard and --no-report itself; --jobs is linked to the CPUs.
jobs=""
for ((i = 0; i < ${#args[@]}; i++)); do
    case ${args[i]} in
        --shard | --shard=*) die "do not pass --shard: task i runs --shard i+1/SHARDS (set SHARDS=N instead); nothing submitted" ;;
        --no-report) die "do not pass --no-report: the shards never write figures or a report, the merge job does once; nothing submitted" ;;
        --dry-run) die "do not pass --dry-run: preview with 'uavcj sweep $grid --dry-run'; nothing submitted" ;;
        -h | --help) die "no help flag here: see the head of $self" ;;
        --jobs) jobs=${args[i + 1]-}; i=$((i + 1)) ;;
        --jobs=*) jobs=${args[i]#--jobs=} ;;
        --out | --set | --lp-solver) i=$((i + 1)) ;;
    esac
done

uavcj=${UAVCJ:-$repo/target/release/uavcj}
if [[ $uavcj != */* ]]; then
    uavcj=$(command -v -- "$uavcj") || die "UAVCJ=$UAVCJ is not on PATH"
fi
uavcj=$(abspath "$uavcj")
[[ -x $uavcj && -f $uavcj ]] || die "no binary $uavcj (run 'cargo build --release' in $repo, or set UAVCJ)"

sbatch_args=() merge_sbatch_args=()
split_words sbatch_args SBATCH_ARGS
split_words merge_sbatch_args MERGE_SBATCH_ARGS

cpus=""
for ((i = 0; i < ${#sbatch_args[@]}; i++)); do
    case ${sbatch_args[i]} in
        -c | --cpus-per-task) cpus=${sbatch_args[i + 1]-}; i=$((i + 1)) ;;
        --cpus-per-task=*) cpus=${sbatch_args[i]#--cpus-per-task=} ;;
        -c*) cpus=${sbatch_args[i]#-c} ;;
        --array | --array=* | -a | --dependency | --dependency=* | -d | --wrap | --wrap=*)
            die "SBATCH_ARGS must not set ${sbatch_args[i]%%=*}: the script does; nothing submitted" ;;
    esac
done
shard_args=("${args[@]}")
if [[ -n $jobs ]]; then
    [[ $jobs =~ ^[1-9][0-9]*$ ]] || die "--jobs must be a positive integer, not '$jobs'"
    [[ -z $cpus || $cpus == "$jobs" ]] ||
        die "--jobs $jobs but SBATCH_ARGS asks --cpus-per-task=$cpus: give only --jobs (it sets --cpus-per-task); nothing submitted"
    cpus=$jobs
elif [[ -n $cpus ]]; then
    [[ $cpus =~ ^[1-9][0-9]*$ ]] || die "--cpus-per-task in SBATCH_ARGS must be a positive integer, not '$cpus'"
    shard_args+=(--jobs "$cpus")
else
    cpus=1
    shard_args+=(--jobs 1)
fi
shard_args+=(--no-report)

# Validate the exact command line of the shards (grid, args, binary) before
# submitting anything, and read the grid's name, dir and size from its
# machine-readable run list (a header, then tab-separated grid_name,
# grid_dir, runs_in_grid, run_id, complete per run of shard 1).
plan=$("$uavcj" sweep "$grid" "${shard_args[@]}" --shard "1/$SHARDS" --list-runs) ||
    die "the shards' command line failed its dry run (above); nothing submitted"
header=${plan%%$'\n'*}
[[ $header == $'grid_name\tgrid_dir\truns_in_grid\trun_id\tcomplete' ]] ||
    die "unexpected --list-runs header from $uavcj: $header"
IFS=$'\t' read -r name dir nruns _ < <(tail -n +2 <<<"$plan")
[[ -n ${name:-} && ${nruns:-} =~ ^[0-9]+$ ]] ||
    die "the grid $grid has no runs to submit; nothing submitted"
dir=$(abspath "$dir")
logdir=$(abspath "${LOG_DIR:-$(dirname -- "$(dirname -- "$dir")")/slurm-logs}")

for tool in sbatch squeue scancel; do
    command -v "$tool" >/dev/null || die "$tool not found: run this on a Slurm submit host; nothing submitted"
done
mkdir -p -- "$logdir" "$(dirname -- "$dir")"
((SHARDS <= nruns)) || echo "note: SHARDS=$SHARDS > $nruns runs: $((SHARDS - nruns)) shards have nothing to do"

# A resubmission supersedes this grid's earlier merge job: the jobs named
# uavcj-merge-<name> whose comment is this grid dir.
user=$(id -un)
while read -r jid comment; do
    [[ $comment == "$dir" ]] || continue
    scancel "$jid" && echo "cancelled stale merge job $jid of $dir"
done < <(squeue -h -u "$user" -n "uavcj-merge-$name" -o '%i %k' 2>/dev/null || true)
older=$(squeue -h -u "$user" -n "uavcj-sweep-$name" -o '%i %k' 2>/dev/null |
    awk -v d="$dir" '{ id = $1; $1 = ""; if (substr($0, 2) == d) printf " %s", id }') || older=""
[[ -z $older ]] || echo "note: earlier shard arrays of $dir are still queued or running (jobs$older): a shard of theirs that is running when its twin of the new array starts makes the twin stop at once (one sweep per shard at a time; the merge job then names it), so scancel them first unless they are held"

# The command a user reruns to resume, as they ran it.
resume="cd $(sq "$PWD") &&"
for var in SHARDS UAVCJ SBATCH_ARGS MERGE_SBATCH_ARGS LOG_DIR; do
    [[ -z ${!var:-} ]] || resume+=" $var=$(sq "${!var}")"
done
resume+=" $(sq "$self") $(sq "$grid")"
((${#args[@]} == 0)) || resume+=" $(sq_words "${args[@]}")"

parsable_id() { # sbatch --parsable prints "id" or "id;cluster"
    local id=${1%%;*}
    [[ $id =~ ^[0-9]+$ ]] || return 1
    printf '%s' "$id"
}

shard_cmd="exec $(sq "$uavcj") sweep $(sq "$grid") $(sq_words "${shard_args[@]}") --shard \$((SLURM_ARRAY_TASK_ID + 1))/$SHARDS"
out=$(sbatch --parsable "${sbatch_args[@]}" --cpus-per-task="$cpus" \
    --job-name="uavcj-sweep-$name" --comment="$dir" --chdir="$PWD" \
    --array="0-$((SHARDS - 1))" --output="$logdir/sweep-$name-%A_%a.out" \
    --wrap="$shard_cmd") || { echo "$prog: sbatch of the shards failed; nothing submitted" >&2; exit 1; }
array_id=$(parsable_id "$out") || { echo "$prog: unexpected sbatch output '$out'" >&2; exit 1; }

merge_cmd="exec bash $(sq "$self") --merge-step $(sq_words "$dir" "$name" "$SHARDS" "$array_id" "$logdir" "$resume" "$uavcj" "$grid") -- $(sq_words "${shard_args[@]}")"
if ! out=$(sbatch --parsable "${merge_sbatch_args[@]}" \
    --job-name="uavcj-merge-$name" --comment="$dir" --chdir="$PWD" \
    --dependency="afterany:$array_id" --output="$logdir/merge-$name-%j.out" \
    --wrap="$merge_cmd") || ! merge_id=$(parsable_id "$out"); then
    scancel "$array_id" || true
    echo "$prog: sbatch of the merge job failed ($out); cancelled shard array $array_id" >&2
    exit 1
fi

echo "grid $name: $nruns runs -> $dir"
echo "logs: $logdir/sweep-$name-${array_id}_<task>.out, $logdir/merge-$name-$merge_id.out"
echo "submitted sweep array $array_id ($SHARDS shards, --cpus-per-task=$cpus --jobs $cpus each) and merge job $merge_id"
