#!/usr/bin/env bash
# CI test of scripts/slurm_sweep.sh on a real one-node Slurm cluster that
# this script starts (munged, slurmctld, slurmd as plain daemons, all state
# in a temp dir) and stops again. Needs root; installs Debian's slurm-wlm and
# munge when missing. Takes the binary from target/release/uavcj.
#
#   bash scripts/test_slurm.sh        (under a minute; KEEP=1 keeps the temp dir)
#
# Checks, on a 6-run grid of seconds of work:
#   refusals  SHARDS=0, --shard, --no-report, a missing grid, a bad --set:
#             exit 2 and no job submitted
#   (a)       a 3-shard sweep through the script, run from another directory
#             into a dir whose name needs quoting, equals the local sweep:
#             every non-timing column of every merged table (pyarrow in a
#             venv; rows sorted), run_ids.txt and every run's config.toml
#   (b)       the merge job wrote figures/ and report.md; the logs are in
#             slurm-logs/ beside the results dir
#   (c)       with one array task cancelled the merge job still ends (FAILED),
#             naming the shard, its log and the resume command; the same
#             with the whole array cancelled
#   (d)       a resubmission cancels the grid's stale merge job and completes
#             the grid (figures, report, tables equal to the local sweep)
# A machine that cannot run Slurm here (not root, no apt, daemons that do not
# start) prints "SKIPPED: <reason>" and exits 0.
set -euo pipefail
cd "$(dirname -- "${BASH_SOURCE[0]}")/.."
repo=$PWD
bin=$repo/target/release/uavcj
sweep_sh=$repo/scripts/slurm_sweep.sh
t0=$SECONDS
passed=0 failed=0 skipped=0

ok() { echo "PASS: $*"; passed=$((passed + 1)); }
bad() { echo "FAIL: $*"; failed=$((failed + 1)); }
skip() {
    echo "SKIPPED: $*"
    echo "slurm test SKIPPED: Slurm was not tested on this machine"
    exit 0
}

[[ -x $bin ]] || { echo "FAIL: no $bin (cargo build --release first)"; exit 1; }
[[ $(id -u) == 0 ]] || skip "not root (a test cluster's slurmd must run as root)"

# --- install -----------------------------------------------------------------
have_slurm() {
    local c
    for c in munged munge slurmctld slurmd sbatch squeue scontrol scancel sinfo; do
        command -v "$c" >/dev/null || return 1
    done
}
if ! have_slurm; then
    command -v apt-get >/dev/null || skip "slurm-wlm/munge missing and no apt-get"
    echo "installing slurm-wlm and munge"
    export DEBIAN_FRONTEND=noninteractive
    { apt-get update -qq && apt-get install -y -qq slurm-wlm munge; } >/tmp/uavcj-slurm-apt.log 2>&1 ||
        skip "apt-get could not install slurm-wlm munge (see /tmp/uavcj-slurm-apt.log)"
    have_slurm || skip "slurm-wlm/munge installed but their commands are missing"
fi

# --- one-node cluster in a temp dir ------------------------------------------
T=$(mktemp -d /tmp/uavcj-slurm-test.XXXXXX)
chmod 755 "$T" # munged wants its socket dir reachable by all
mkdir -m 700 "$T/munge"
mkdir -m 755 "$T/run" "$T/state" "$T/spool" "$T/log" "$T/work"

stop_daemons() { # the daemons this script started, by their pid files
    local f pid i
    if [[ -f $T/run/slurmctld.pid ]]; then
        scancel --quiet --user=root 2>/dev/null || true
        sleep 1
    fi
    for f in slurmd slurmctld munged; do
        [[ -f $T/run/$f.pid ]] || continue
        pid=$(cat "$T/run/$f.pid")
        rm -f "$T/run/$f.pid"
        kill "$pid" 2>/dev/null || continue
        for ((i = 0; i < 100; i++)); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
        kill -9 "$pid" 2>/dev/null || true
    done
}
finish() { # stop the daemons; remove the temp dir unless something failed or KEEP is set
    stop_daemons
    if (($1 != 0 || failed > 0)) || [[ -n ${KEEP:-} ]]; then
        echo "kept $T (slurm logs in $T/log, job logs under $T/work)"
    else
        rm -rf -- "$T"
    fi
}
trap 'rc=$?; trap - EXIT; finish "$rc"; exit "$rc"' EXIT
trap 'exit 130' INT TERM

dd if=/dev/urandom of="$T/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$T/munge/munge.key"
sock=$T/run/munge.socket.2
munged --key-file="$T/munge/munge.key" --socket="$sock" --pid-file="$T/run/munged.pid" \
    --log-file="$T/log/munged.log" --seed-file="$T/munge/munged.seed" >"$T/log/munged.out" 2>&1 ||
    skip "munged did not start: $(tail -n 2 "$T/log/munged.out")"
munge -S "$sock" -n | unmunge -S "$sock" >/dev/null 2>&1 || skip "munge does not round-trip a credential"

free_port() { # the first of $1, $1+10, ... that nobody listens on
    local p
    for ((p = $1; p < $1 + 100; p += 10)); do
        (exec 3<>"/dev/tcp/127.0.0.1/$p") 2>/dev/null || { echo "$p"; return; }
    done
    return 1
}
host=$(hostname -s)
ctld_port=$(free_port 16817) || skip "no free port for slurmctld"
slurmd_port=$(free_port 16818) || skip "no free port for slurmd"
node=$(slurmd -C | head -n 1) || skip "slurmd -C failed"
cpus=$(grep -o 'CPUs=[0-9]*' <<<"$node" | cut -d= -f2)
mem=$(grep -o 'RealMemory=[0-9]*' <<<"$node" | cut -d= -f2)
[[ -n $cpus && -n $mem ]] || skip "cannot read CPUs/RealMemory from slurmd -C: $node"

export SLURM_CONF=$T/slurm.conf
cat >"$SLURM_CONF" <<EOF
ClusterName=uavcjtest
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$sock
StateSaveLocation=$T/state
SlurmdSpoolDir=$T/spool
SlurmctldPidFile=$T/run/slurmctld.pid
SlurmdPidFile=$T/run/slurmd.pid
SlurmctldLogFile=$T/log/slurmctld.log
SlurmdLogFile=$T/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
ReturnToService=2
KillWait=2
MinJobAge=600
InactiveLimit=0
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF

slurmctld -f "$SLURM_CONF" >"$T/log/slurmctld.out" 2>&1 ||
    skip "slurmctld did not start: $(tail -q -n 2 "$T/log/slurmctld.out" "$T/log/slurmctld.log" 2>/dev/null)"
slurmd -f "$SLURM_CONF" >"$T/log/slurmd.out" 2>&1 ||
    skip "slurmd did not start: $(tail -q -n 2 "$T/log/slurmd.out" "$T/log/slurmd.log" 2>/dev/null)"
for ((i = 0; i < 60; i++)); do
    state=$(sinfo -h -N -n "$host" -o %T 2>/dev/null || true)
    [[ $state == idle ]] && break
    sleep 0.5
done
[[ $state == idle ]] || skip "node $host not idle after 30 s (state '${state:-none}'): $(tail -n 3 "$T/log/slurmd.log" 2>/dev/null)"
echo "one-node cluster up in $((SECONDS - t0)) s: $host, $cpus CPUs, ${mem} MB, ports $ctld_port/$slurmd_port, $T"

# --- helpers -------------------------------------------------------------------
job_state() { scontrol show job -o "$1" 2>/dev/null | grep -o 'JobState=[A-Z_]*' | head -n 1 | cut -d= -f2; }
wait_job() { # ID SECONDS: wait until job ID ended; print its final state
    local s i
    for ((i = 0; i < $2 * 2; i++)); do
        s=$(job_state "$1")
        case $s in
            PENDING | RUNNING | CONFIGURING | COMPLETING | SUSPENDED | REQUEUED | "") sleep 0.5 ;;
            *) echo "$s"; return 0 ;;
        esac
    done
    echo "STILL-$s($(scontrol show job -o "$1" | grep -o 'Reason=[^ ]*'))"
}
ids() { # the array and merge ids from slurm_sweep.sh's last line
    sed -n 's/^submitted sweep array \([0-9]*\) .* and merge job \([0-9]*\)$/\1 \2/p' "$1"
}
njobs() { squeue -h -o %i | wc -l; }

unset UAVCJ SBATCH_ARGS MERGE_SBATCH_ARGS LOG_DIR SHARDS
cd "$T/work" # not the repository: the script finds the binary itself
# A description and a per-algorithm axis, as in every committed grid.
cat >tiny.toml <<'EOF'
name = "tiny"
description = "Slurm path: two learners, both LP methods, two seeds (run ids are never read from this line)"
[base]
eval.checkpoints = 2
eval.latency_episodes = 1
eval.forecast_episodes = 2
"m2ac.episodes" = 10
"maql.episodes" = 20
[axes]
scenario = ["2v2-toy"]
algorithm = ["m2ac", "maql"]
lp = ["ds", "ipm"]
seed = [1, 2]
EOF

# The reference: the same grid swept locally, one run at a time like a shard.
"$bin" sweep tiny.toml --out "$T/local" --jobs 1 >"$T/local.log" 2>&1 || { cat "$T/local.log"; exit 1; }

# pyarrow for the table comparison (a venv in the temp dir).
compare=""
if python3 -m venv "$T/venv" >"$T/venv.log" 2>&1 &&
    "$T/venv/bin/pip" install -q --disable-pip-version-check pyarrow >>"$T/venv.log" 2>&1; then
    compare=$T/venv/bin/python
else
    echo "SKIPPED: (a)/(d) table comparison: cannot install pyarrow into a venv ($(tail -n 1 "$T/venv.log"))"
    skipped=2
fi
cat >"$T/compare.py" <<'EOF'
"""Compare the merged tables of two grid dirs, timing columns left out."""
import math
import sys

import pyarrow.parquet as pq

TABLES = ["runs", "curves", "decisions", "policy", "forecast", "decision_rewards", "threads"]
TIMING = {  # columns that hold wall/CPU time, latencies or concurrency
    "runs": lambda c: c in ("train_seconds", "train_cpu_seconds", "concurrent_runs", "exact_seconds")
    or c.startswith("decision_latency_"),
    "decisions": lambda c: c == "latency_us",
}
TIMING_METRICS = {"train_seconds", "train_cpu_seconds"}  # curves rows


def rows(grid_dir, table):
    t = pq.read_table(f"{grid_dir}/{table}.parquet")
    timing = TIMING.get(table, lambda c: False)
    cols = [c for c in t.column_names if not timing(c)]
    data = t.select(cols).to_pylist()
    if table == "curves":
        data = [r for r in data if r["metric"] not in TIMING_METRICS]
    nan = lambda v: "NaN" if isinstance(v, float) and math.isnan(v) else v
    return cols, sorted((tuple(nan(r[c]) for c in cols) for r in data), key=repr)


bad = 0
for table in TABLES:
    ca, ra = rows(sys.argv[1], table)
    cb, rb = rows(sys.argv[2], table)
    if ca != cb:
        print(f"  {table}: columns differ: {ca} vs {cb}")
        bad += 1
    elif ra != rb:
        diff = next((i for i, (x, y) in enumerate(zip(ra, rb)) if x != y), min(len(ra), len(rb)))
        print(f"  {table}: {len(ra)} vs {len(rb)} rows; first difference at sorted row {diff}:")
        print(f"    {dict(zip(ca, ra[diff])) if diff < len(ra) else None}")
        print(f"    {dict(zip(cb, rb[diff])) if diff < len(rb) else None}")
        bad += 1
    elif not ra:
        print(f"  {table}: empty on both sides")
        bad += 1
    else:
        print(f"  {table}: {len(ra)} rows x {len(ca)} non-timing columns equal")
sys.exit(1 if bad else 0)
EOF
same_as_local() { # GRID_DIR LABEL
    local d=$1 f id n=0
    if [[ -n $compare ]]; then
        if "$compare" "$T/compare.py" "$T/local/tiny" "$d"; then
            ok "$2: every non-timing column of the 7 merged tables equals the local sweep's"
        else
            bad "$2: merged tables differ from the local sweep's"
        fi
    fi
    if cmp -s "$T/local/tiny/run_ids.txt" "$d/run_ids.txt"; then
        while read -r id; do
            if ! cmp -s "$T/local/tiny/runs/$id/config.toml" "$d/runs/$id/config.toml" ||
                [[ ! -f $d/runs/$id/COMPLETE ]]; then
                bad "$2: run $id differs or is incomplete"
                return
            fi
            n=$((n + 1))
        done <"$T/local/tiny/run_ids.txt"
        ok "$2: run_ids.txt and the $n runs' config.toml equal the local sweep's, all COMPLETE"
    else
        bad "$2: run_ids.txt differs from the local sweep's"
    fi
}
has_outputs() { # GRID_DIR: report.md and at least one figure
    [[ -s $1/report.md ]] && compgen -G "$1/figures/*.png" >/dev/null && compgen -G "$1/figures/*.svg" >/dev/null
}

# --- refusals: exit 2 and nothing submitted ---------------------------------
refuse() { # LABEL EXPECTED-MESSAGE ENV... -- ARGS...
    local label=$1 want=$2 envs=() rc=0 before
    shift 2
    while [[ $1 != -- ]]; do envs+=("$1"); shift; done
    shift
    before=$(njobs)
    env "${envs[@]}" bash "$sweep_sh" "$@" >"$T/refuse.out" 2>&1 || rc=$?
    if ((rc == 2)) && grep -q -- "$want" "$T/refuse.out" && (($(njobs) == before)); then
        ok "refused $label: $(head -n 1 "$T/refuse.out")"
    else
        bad "refusal $label: exit $rc, $(njobs) jobs (before $before): $(cat "$T/refuse.out")"
    fi
}
refuse "SHARDS=0" "SHARDS must be a positive integer" SHARDS=0 -- tiny.toml
refuse "an extra --shard" "do not pass --shard" SHARDS=3 -- tiny.toml --shard 1/2
refuse "an extra --no-report" "do not pass --no-report" -- tiny.toml --no-report
refuse "a missing grid" "no grid file" -- missing.toml
refuse "a bad --set key" "failed its dry run" -- tiny.toml --set nosuch=1

# --- (a) + (b): sharded sweep == local sweep, figures + report -----------------
out_a="$T/work/slurm out/it's" # a space and a quote: the --wrap command must quote for sh
SHARDS=3 bash "$sweep_sh" tiny.toml --out "$out_a" >"$T/a.out" 2>&1 || { cat "$T/a.out"; exit 1; }
cat "$T/a.out"
read -r arr_a merge_a < <(ids "$T/a.out")
st=$(wait_job "$merge_a" 60)
logs_a="$T/work/slurm out/slurm-logs"
if [[ $st == COMPLETED ]]; then
    ok "(a) merge job $merge_a of array $arr_a COMPLETED"
else
    bad "(a) merge job $merge_a ended $st: $(cat "$logs_a/merge-tiny-$merge_a.out" 2>/dev/null)"
fi
for k in 0 1 2; do
    [[ $(job_state "${arr_a}_$k") == COMPLETED ]] || bad "(a) array task ${arr_a}_$k: $(job_state "${arr_a}_$k")"
done
same_as_local "$out_a/tiny" "(a)"
if has_outputs "$out_a/tiny"; then
    ok "(b) figures ($(find "$out_a/tiny/figures" -name '*.png' | wc -l) PNG) and report.md after the merge"
else
    bad "(b) no figures or report.md in $out_a/tiny"
fi
if [[ -f $logs_a/merge-tiny-$merge_a.out && -f $logs_a/sweep-tiny-${arr_a}_2.out ]]; then
    ok "(b) logs in slurm-logs/ beside the results dir: $(cd "$logs_a" && echo *)"
else
    bad "(b) logs not in $logs_a"
fi

# --- (c): a cancelled shard; the merge job ends and names it -----------------
out_c=$T/work/cancel
SHARDS=3 SBATCH_ARGS=--hold bash "$sweep_sh" tiny.toml --out "$out_c" >"$T/c.out" 2>&1 || { cat "$T/c.out"; exit 1; }
read -r arr_c merge_c < <(ids "$T/c.out")
scancel "${arr_c}_1"      # shard 2/3, while it is held
scontrol release "$arr_c" # the other two run
st=$(wait_job "$merge_c" 60)
mlog=$T/work/slurm-logs/merge-tiny-$merge_c.out
echo "--- merge log of (c):"
cat "$mlog" 2>/dev/null || true
echo "---"
if [[ $st == FAILED ]] && grep -q "FAILED: shard 2/3 (array task ${arr_c}_1" "$mlog" &&
    grep -q "sweep-tiny-${arr_c}_1.out" "$mlog" && grep -q '^resume' "$mlog"; then
    ok "(c) with task ${arr_c}_1 cancelled, merge job $merge_c ended ($st), naming shard 2/3, its log and the resume command"
else
    bad "(c) merge job $merge_c ended '$st' without naming the cancelled shard"
fi
if [[ ! -e $out_c/tiny/report.md ]] && (($(find "$out_c/tiny/runs" -name COMPLETE | wc -l) == 4)); then
    ok "(c) the other shards' 4 runs are complete; no report from a partial grid"
else
    bad "(c) unexpected state of $out_c/tiny"
fi

# A whole array cancelled: the merge job still ends, naming all three shards.
SHARDS=3 SBATCH_ARGS=--hold bash "$sweep_sh" tiny.toml --out "$T/work/all-cancelled" >"$T/c2.out" 2>&1 || { cat "$T/c2.out"; exit 1; }
read -r arr_c2 merge_c2 < <(ids "$T/c2.out")
scancel "$arr_c2"
st=$(wait_job "$merge_c2" 60)
mlog=$T/work/slurm-logs/merge-tiny-$merge_c2.out
if [[ $st == FAILED ]] && (($(grep -c '^FAILED: shard [123]/3' "$mlog") == 3)) && grep -q '^3 of 3 shards failed' "$mlog"; then
    ok "(c) with array $arr_c2 cancelled whole, merge job $merge_c2 ended ($st), naming the 3 shards"
else
    bad "(c) merge job $merge_c2 after a cancelled array: '$st' $(cat "$mlog" 2>/dev/null)"
fi

# --- (d): resubmission supersedes the stale merge job and completes ----------
SHARDS=3 SBATCH_ARGS=--hold bash "$sweep_sh" tiny.toml --out "$out_c" >"$T/d1.out" 2>&1 || { cat "$T/d1.out"; exit 1; }
read -r arr_stale merge_stale < <(ids "$T/d1.out")
SHARDS=3 bash "$sweep_sh" tiny.toml --out "$out_c" >"$T/d.out" 2>&1 || { cat "$T/d.out"; exit 1; }
cat "$T/d.out"
read -r arr_d merge_d < <(ids "$T/d.out")
if grep -q "cancelled stale merge job $merge_stale " "$T/d.out" && [[ $(job_state "$merge_stale") == CANCELLED ]]; then
    ok "(d) the resubmission cancelled the stale merge job $merge_stale (and noted held array $arr_stale)"
else
    bad "(d) stale merge job $merge_stale not cancelled: $(job_state "$merge_stale")"
fi
scancel "$arr_stale"
st=$(wait_job "$merge_d" 60)
if [[ $st == COMPLETED ]] && has_outputs "$out_c/tiny"; then
    ok "(d) the resubmission (array $arr_d) completed the grid: merge job $merge_d COMPLETED, figures and report.md"
else
    bad "(d) merge job $merge_d ended $st: $(cat "$T/work/slurm-logs/merge-tiny-$merge_d.out" 2>/dev/null)"
fi
same_as_local "$out_c/tiny" "(d)"

trap - EXIT
finish 0
echo "slurm test took $((SECONDS - t0)) s, the daemons it started stopped"
echo "slurm: $passed passed, $failed failed$( ((skipped == 0)) || echo ", $skipped skipped")"
((failed == 0))
