#!/bin/bash
# Push-recovery envelope on a Slurm cluster: one array task per shard, then a
# merge job that depends on all of them.
#
#   mkdir -p out/slurm && sbatch sweeps/slurm_array.sh     # 16 shards of envelope.toml, then the merge
#   SPEC=sweeps/quick.toml SHARDS=4 sbatch --array=0-3 sweeps/slurm_array.sh
#
# Each task runs `pushrec sweep SPEC --shard i/n --out OUT/shard_i --resume`,
# i.e. jobs i, i+n, i+2n, … of the spec (a deterministic slice: re-running a
# shard gives a byte-identical results.csv), on all the task's CPUs (rayon).
# Every finished bisection goes into OUT/shard_i/journal.csv at once, so a
# task that was cancelled, timed out or lost its node only redoes what it had
# not finished when it is resubmitted:
#   SPEC=... SHARDS=4 sbatch --array=2 sweeps/slurm_array.sh   # retry task 2 alone
# The first task of a submission also submits the merge step (sbatch --wrap,
# afterok on that submission's array; cancelled by Slurm if a task fails):
# `pushrec sweep-merge OUT/shard_* --out OUT/merged` joins the shards into
# results.csv, the polar plots and sweep.md (it refuses if a shard is missing
# or ran another spec). A retried task is the first of its own submission, so
# it submits the merge again. Build once beforehand, on a login node:
#   cargo build --release -p pushrec
# The array is 0..SHARDS-1 (or a part of it, for retries); adjust
# --cpus-per-task and --time to the cluster. LOGS (default out/slurm) must
# match --output. sweeps/slurm/cluster.sh starts a one-node Slurm to try it on;
# scripts/test-slurm runs, cancels and retries it there.
#SBATCH --job-name=pushrec-sweep
#SBATCH --array=0-15
#SBATCH --cpus-per-task=8
#SBATCH --time=02:00:00
#SBATCH --output=out/slurm/%x_%A_%a.log
set -euo pipefail

SPEC=${SPEC:-sweeps/envelope.toml}
SHARDS=${SHARDS:-16}
OUT=${OUT:-out/sweep_$(basename "$SPEC" .toml)}
BIN=${BIN:-target/release/pushrec}
LOGS=${LOGS:-out/slurm}
mkdir -p "$LOGS" "$OUT"

if [[ -z "${SLURM_ARRAY_TASK_ID:-}" ]]; then
    echo "submit with sbatch: each array task runs one shard" >&2
    exit 2
fi

# The first task submits the merge step, to run once the whole array has succeeded.
if [[ "$SLURM_ARRAY_TASK_ID" == "${SLURM_ARRAY_TASK_MIN:-0}" ]]; then
    shards=""
    for ((i = 0; i < SHARDS; i++)); do shards+=" $OUT/shard_$i"; done
    sbatch --dependency=afterok:"$SLURM_ARRAY_JOB_ID" --kill-on-invalid-dep=yes --job-name=pushrec-sweep-merge \
        --cpus-per-task=1 --time=00:20:00 --output="$LOGS/%x_%j.log" \
        --wrap "$BIN sweep-merge$shards --out $OUT/merged"
fi

export RAYON_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1}
"$BIN" sweep "$SPEC" --shard "$SLURM_ARRAY_TASK_ID/$SHARDS" --out "$OUT/shard_$SLURM_ARRAY_TASK_ID" --resume
