#!/usr/bin/env bash
# A test of twin on a real Slurm: starts a one-node cluster on this machine, runs a small
# batch as a job array of shards plus the dependent merge (deploy/slurm/twin-array.sbatch,
# as a user would submit it), and checks that the merged table1.csv, table1.json,
# report.html and manifest.json equal an unsharded run's byte for byte; 3 shards, then 1.
# Stops every daemon it started, by pid.
#
#   scripts/slurm-test.sh TWIN_BINARY [BATCH ARGS...]    (default batch: --cycles 6 --seed 1)
#   scripts/slurm-test.sh --cluster-only                 (bring-up and a trivial array only)
#
# Needs root (it installs slurm-wlm and munge where missing, and runs the daemons).
# Then a task requeued mid-run (scontrol requeue) must go on from its part's journal
# (TWIN_SLURM_REQUEUE=0 leaves that out).
# Environment: TWIN_SLURM_SHARDS ("3 1"), TWIN_SLURM_TIMEOUT_S (600, per batch),
# TWIN_SLURM_PORTS ("6817 6818": slurmctld, slurmd), TWIN_SLURM_KEEP=1 keeps the work
# directory (logs, parts) for a look afterwards.
#
# The cluster follows the one-node recipe checked on Debian 12 with slurm-wlm 22.05: munge
# authentication, proctrack/linuxproc, task/none, select/cons_tres with CR_Core, SlurmUser
# root, no systemd. Its configuration, state and logs live in a fresh temporary directory
# (SLURM_CONF points there), so a Slurm already configured on the machine is left alone.
set -euo pipefail

usage() {
    echo "usage: scripts/slurm-test.sh TWIN_BINARY [BATCH ARGS...]" >&2
    echo "       scripts/slurm-test.sh --cluster-only" >&2
    exit 2
}

cluster_only=0
if [ "${1:-}" = "--cluster-only" ]; then
    cluster_only=1
    shift
elif [ $# -lt 1 ] || [ "${1:-}" = "-h" ] || [ "${1:-}" = "--help" ]; then
    usage
fi
if [ "$cluster_only" = 0 ]; then
    [ -x "$1" ] || { echo "slurm-test: $1 is not an executable twin binary" >&2; exit 2; }
    twin=$(realpath "$1")
    shift
    batch=("$@")
    [ ${#batch[@]} -gt 0 ] || batch=(--cycles 6 --seed 1)
fi
if [ "$(id -u)" != 0 ]; then
    echo "slurm-test: needs root (it installs packages and runs munged, slurmctld, slurmd)" >&2
    exit 2
fi
repo=$(cd "$(dirname "$0")/.." && pwd)
shard_counts=${TWIN_SLURM_SHARDS:-3 1}
timeout_s=${TWIN_SLURM_TIMEOUT_S:-600}
read -r ctld_port slurmd_port <<< "${TWIN_SLURM_PORTS:-6817 6818}"

say() { echo "slurm-test: $*"; }
fail() {
    echo "slurm-test: FAIL: $*" >&2
    local log
    for log in "${work:-/nonexistent}"/logs/*.out "${work:-/nonexistent}"/batch-*/merge-*.out; do
        [ -f "$log" ] && { echo "--- $log" >&2; tail -5 "$log" >&2; }
    done
    exit 1
}

# 1. Install what is missing.
if ! command -v slurmctld > /dev/null || ! command -v slurmd > /dev/null \
    || ! command -v sbatch > /dev/null || ! command -v munged > /dev/null; then
    say "installing slurm-wlm and munge"
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurm-wlm munge > /dev/null
fi

# 2. Refuse to share ports with a Slurm already running here.
for port in "$ctld_port" "$slurmd_port"; do
    if (exec 3<> "/dev/tcp/127.0.0.1/$port") 2> /dev/null; then
        fail "port $port is in use (a Slurm already running?); set TWIN_SLURM_PORTS to two free ports"
    fi
done

work=$(mktemp -d /tmp/twin-slurm.XXXXXX)
chmod 755 "$work"
started=()   # "name pid", in start order
jobs_submitted=()
stop_all() {
    local status=$?
    set +e
    if [ ${#jobs_submitted[@]} -gt 0 ]; then
        scancel "${jobs_submitted[@]}" 2> /dev/null
    fi
    local i name pid
    for ((i = ${#started[@]} - 1; i >= 0; i--)); do
        read -r name pid <<< "${started[i]}"
        if kill -0 "$pid" 2> /dev/null; then
            kill "$pid"
            for _ in $(seq 50); do kill -0 "$pid" 2> /dev/null || break; sleep 0.1; done
            kill -0 "$pid" 2> /dev/null && kill -9 "$pid"
            say "stopped $name (pid $pid)"
        fi
    done
    if [ "${TWIN_SLURM_KEEP:-0}" = 1 ] || [ "$status" != 0 ]; then
        say "work directory kept: $work"
    else
        rm -rf "$work"
    fi
    exit "$status"
}
trap stop_all EXIT
trap 'exit 130' INT TERM

# 3. munge: a key, then munged as the munge user (unless one already answers).
if munge -n < /dev/null 2> /dev/null | unmunge > /dev/null 2>&1; then
    say "munged already running here: using it"
else
    key=/etc/munge/munge.key
    if [ ! -s "$key" ]; then
        dd if=/dev/urandom bs=1 count=1024 of="$key" status=none
    fi
    chown munge:munge "$key"
    chmod 400 "$key"
    mkdir -p /run/munge /var/lib/munge /var/log/munge
    chown munge:munge /run/munge /var/lib/munge /var/log/munge
    mkdir -p "$work/munge"
    chown munge:munge "$work/munge"
    runuser -u munge -- munged --pid-file="$work/munge/munged.pid"
    for _ in $(seq 50); do [ -s "$work/munge/munged.pid" ] && break; sleep 0.1; done
    [ -s "$work/munge/munged.pid" ] || fail "munged did not start"
    started+=("munged $(cat "$work/munge/munged.pid")")
    munge -n < /dev/null | unmunge > /dev/null || fail "munge does not authenticate"
fi

# 4. slurm.conf, and the two daemons in the foreground (their pids are $!).
host=$(hostname)
cpus=$(nproc)
mem_mb=$(awk '/^MemTotal:/ { print int($2 / 1024 * 0.9) }' /proc/meminfo)
[ "$mem_mb" -lt 2000 ] || mem_mb=2000
mkdir -p "$work/state" "$work/spool" "$work/logs"
export SLURM_CONF=$work/slurm.conf
cat > "$SLURM_CONF" << EOF
ClusterName=twintest
SlurmctldHost=$host
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
SlurmUser=root
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
NodeName=$host CPUs=$cpus RealMemory=$mem_mb State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
slurmctld -D -c -f "$SLURM_CONF" > "$work/slurmctld.out" 2>&1 &
started+=("slurmctld $!")
slurmd -D -f "$SLURM_CONF" > "$work/slurmd.out" 2>&1 &
started+=("slurmd $!")
up=0
for _ in $(seq 60); do
    if [ "$(sinfo -h -N -o %t 2> /dev/null)" = idle ]; then up=1; break; fi
    sleep 0.5
done
[ "$up" = 1 ] || { tail -20 "$work/slurmctld.log" "$work/slurmd.log" >&2; fail "the node did not come up idle in 30 s"; }
say "one-node cluster up on $host ($cpus CPUs)"

# Waits for jobs (ids) to leave the queue, at most $timeout_s; then checks that every one,
# array tasks included, COMPLETED.
wait_jobs() {
    local deadline=$((SECONDS + timeout_s)) id
    while [ -n "$(squeue -h -o %i -j "$(IFS=,; echo "$*")" 2> /dev/null)" ]; do
        [ "$SECONDS" -lt "$deadline" ] || { squeue >&2; fail "jobs $* still queued after ${timeout_s} s"; }
        sleep 1
    done
    for id in "$@"; do
        local states
        states=$(scontrol -o show job "$id" | grep -o 'JobState=[A-Z_]*' | sort -u)
        [ "$states" = "JobState=COMPLETED" ] || fail "job $id ended $(echo "$states" | tr '\n' ' ')"
    done
}

# Waits for the merge that array job $1's first task submits into $2, and for both, then
# checks that the merged outputs equal the unsharded run in $3 byte for byte ($4 names the
# case in messages).
merged_equals() {
    local array=$1 out=$2 whole=$3 what=$4 deadline=$((SECONDS + timeout_s)) merge f
    until [ -s "$out/merge.jobid" ]; do
        [ "$SECONDS" -lt "$deadline" ] || fail "$what: the array's first task did not submit the merge"
        sleep 1
    done
    merge=$(cat "$out/merge.jobid")
    jobs_submitted+=("$merge")
    wait_jobs "$array" "$merge"
    for f in table1.csv table1.json report.html manifest.json; do
        [ -f "$out/merged/$f" ] || { cat "$work"/logs/*.out "$out"/merge-*.out >&2; fail "$what: no merged $f"; }
        cmp "$whole/$f" "$out/merged/$f" \
            || { diff "$whole/$f" "$out/merged/$f" | head -20 >&2; fail "$what: merged $f differs from the unsharded run"; }
    done
}

# 5. A trivial array: the scheduler runs 3 tasks with their array variables.
id=$(sbatch --parsable --array=0-2 --output="$work/logs/smoke-%a.out" \
    --wrap 'echo "$SLURM_ARRAY_TASK_ID $SLURM_ARRAY_TASK_MIN $SLURM_ARRAY_TASK_COUNT"')
jobs_submitted+=("$id")
wait_jobs "$id"
got=$(cat "$work"/logs/smoke-*.out | sort | tr '\n' ' ')
[ "$got" = "0 0 3 1 0 3 2 0 3 " ] || fail "array tasks printed '$got'"
say "trivial array: 3 tasks ran with SLURM_ARRAY_TASK_ID/MIN/COUNT"
if [ "$cluster_only" = 1 ]; then
    say "PASS (cluster only)"
    exit 0
fi

# 6. The unsharded reference, outside Slurm.
say "unsharded run: twin run ${batch[*]}"
"$twin" run "${batch[@]}" --jobs 2 --out "$work/whole" > "$work/logs/whole.out" 2>&1 \
    || { tail -20 "$work/logs/whole.out" >&2; fail "the unsharded run failed"; }

# 7. Each shard count: the array through the deploy script, its merge, the comparison.
for n in $shard_counts; do
    out=$work/batch-$n
    array=$(TWIN=$twin TWIN_OUT=$out TWIN_ARGS="${batch[*]}" TWIN_JOBS=1 \
        sbatch --parsable --array=0-$((n - 1)) --cpus-per-task=1 \
        --output="$work/logs/batch-$n-%a.out" "$repo/deploy/slurm/twin-array.sbatch")
    jobs_submitted+=("$array")
    say "$n shard(s): array job $array submitted"
    merged_equals "$array" "$out" "$work/whole" "$n shard(s)"
    say "$n shard(s) + merge: table1.csv, table1.json, report.html and manifest.json equal the unsharded run byte for byte"
done
# 8. A task requeued mid-run (as a pre-emption does it) goes on from its part's journal,
# and the merge still equals the unsharded run.
if [ -n "${TWIN_SLURM_REQUEUE:-1}" ] && [ "${TWIN_SLURM_REQUEUE:-1}" != 0 ]; then
    long=(--protocol chapter:24 --seed 2)
    "$twin" run "${long[@]}" --jobs 2 --out "$work/whole-long" > "$work/logs/whole-long.out" 2>&1 \
        || { tail -20 "$work/logs/whole-long.out" >&2; fail "the unsharded run of the requeue test failed"; }
    out=$work/requeue
    array=$(TWIN=$twin TWIN_OUT=$out TWIN_ARGS="${long[*]}" TWIN_JOBS=1 \
        sbatch --parsable --array=0-0 --cpus-per-task=1 \
        --output="$work/logs/requeue-%a.out" "$repo/deploy/slurm/twin-array.sbatch")
    jobs_submitted+=("$array")
    deadline=$((SECONDS + timeout_s))
    # The head line and three cycles, then the requeue.
    journal_lines() { if [ -f "$out/part-0/journal.jsonl" ]; then wc -l < "$out/part-0/journal.jsonl"; else echo 0; fi; }
    until [ "$(journal_lines)" -ge 4 ]; do
        [ "$SECONDS" -lt "$deadline" ] || fail "the requeue test's task made no progress"
        sleep 0.2
    done
    scontrol requeue "${array}_0" || fail "scontrol requeue ${array}_0 failed"
    say "requeued task ${array}_0 after $(($(journal_lines) - 1)) cycles"
    merged_equals "$array" "$out" "$work/whole-long" "requeue"
    grep -q "resumed: " "$work/logs/requeue-0.out" \
        || { cat "$work/logs/requeue-0.out" >&2; fail "the requeued task did not go on from its journal"; }
    say "a task requeued mid-run went on from its journal; the merge equals the unsharded run byte for byte"
fi
say "PASS"
