#!/usr/bin/env bash
# One twin batch as a Slurm job array: each task runs one shard, then a merge job (submitted
# by the array's first task, held until every task has succeeded) joins the parts into the
# same table1.csv, JSON, plots and report as one unsharded run. See docs/cluster.md.
#
#   TWIN_OUT=/scratch/$USER/capture TWIN_ARGS="--protocol random:10000 --seed 1" \
#     sbatch --array=0-99 deploy/slurm/twin-array.sbatch
#
# Environment (sbatch passes the submitting shell's environment to the tasks):
#   TWIN_OUT   the batch's directory on a file system every node sees (required); the
#              shards write TWIN_OUT/part-<task id>, the merge TWIN_OUT/merged
#   TWIN_ARGS  the batch's arguments, the same for every task: --cycles N or --protocol
#              FILE|SPEC, --seed S, --scene FILE ... (not --shard, --out or --jobs);
#              split at white space, so paths in it must not contain spaces
#   TWIN       the twin binary (default: `twin` on PATH)
#   TWIN_JOBS  cycles each task runs at once (default: the task's CPUs)
#
# The array must be one even range (--array=0-(N-1), or 1-N): task ids map onto shards
# 1..N through SLURM_ARRAY_TASK_MIN and SLURM_ARRAY_TASK_COUNT (`twin run --shard auto`).
#SBATCH --job-name=twin
#SBATCH --array=0-9
#SBATCH --cpus-per-task=2
#SBATCH --time=04:00:00
#SBATCH --output=twin-%A_%a.out
# A task that is pre-empted, or requeued by hand (`scontrol requeue`), runs this script
# again: `twin run` goes on from its part's journal (journal.jsonl), so the cycles it had
# finished are not run twice, and the part's outputs are those of a task never stopped.
#SBATCH --requeue
#SBATCH --open-mode=append
set -euo pipefail

: "${TWIN_OUT:?set TWIN_OUT to the batch directory (shared by all nodes)}"
: "${SLURM_ARRAY_TASK_ID:?submit this script with sbatch as a job array (--array=0-N)}"
TWIN=${TWIN:-twin}
TWIN_JOBS=${TWIN_JOBS:-${SLURM_CPUS_PER_TASK:-1}}
read -r -a args <<< "${TWIN_ARGS:-}"
mkdir -p "$TWIN_OUT"

# The first task submits the merge, once per array (mkdir is atomic: a requeued task
# does not submit it again). afterok waits for every task of the array; if one fails, the merge
# is cancelled instead of waiting forever.
if [ "$SLURM_ARRAY_TASK_ID" = "${SLURM_ARRAY_TASK_MIN:-0}" ] && mkdir "$TWIN_OUT/.merge-submitted-$SLURM_ARRAY_JOB_ID" 2>/dev/null; then
    printf -v merge_cmd '%q merge %q/part-* --out %q' "$TWIN" "$TWIN_OUT" "$TWIN_OUT/merged"
    # The star stays unquoted: the merge expands it when it runs, after every part.
    sbatch --parsable --job-name=twin-merge \
        --dependency="afterok:${SLURM_ARRAY_JOB_ID}" --kill-on-invalid-dep=yes \
        --cpus-per-task=1 --output="$TWIN_OUT/merge-%j.out" \
        --wrap "$merge_cmd" > "$TWIN_OUT/merge.jobid"
    echo "merge job $(cat "$TWIN_OUT/merge.jobid") waits for array ${SLURM_ARRAY_JOB_ID}"
fi

exec "$TWIN" run "${args[@]}" --shard auto --jobs "$TWIN_JOBS" \
    --out "$TWIN_OUT/part-$SLURM_ARRAY_TASK_ID"
