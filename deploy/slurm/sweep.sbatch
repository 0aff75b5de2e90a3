#!/bin/bash
# deploy/slurm/sweep.sbatch: one task of a `lugre sweep` spread over a Slurm job array. The
# task takes its shard from Slurm itself (lugre reads SLURM_ARRAY_TASK_ID, see
# docs/scale.md): no shell arithmetic here. Every argument is passed to `lugre sweep`; give it
# --out-dir on a folder every node sees, so that each task writes D/shard-IIII-of-NNNN.csv
# (atomically: a retried task rewrites its own file with the same bytes).
#
#   export LUGRE_SHARD_COUNT=100          # the shard count, also for resubmitted indexes
#   sbatch --array=0-99 deploy/slurm/sweep.sbatch --out-dir /shared/run1 \
#       --preset paper-fig4 --vary sigma2=0:2:1000 --vary vp=0.05:3:1000 --until 20
#
# LUGRE: the lugre program (default: lugre on PATH). sbatch exports the submitter's
# environment (--export=ALL), so LUGRE and LUGRE_SHARD_COUNT reach the task.
#SBATCH --job-name=lugre-sweep
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --output=lugre-sweep-%A_%a.out
set -euo pipefail
[ -n "${SLURM_ARRAY_TASK_ID:-}" ] || { echo "sweep.sbatch: submit it as an array: sbatch --array=0-N-1" >&2; exit 2; }
echo "sweep.sbatch: job ${SLURM_ARRAY_JOB_ID:-?} task ${SLURM_ARRAY_TASK_ID} (array min ${SLURM_ARRAY_TASK_MIN:-?} step ${SLURM_ARRAY_TASK_STEP:-?} count ${SLURM_ARRAY_TASK_COUNT:-?}, LUGRE_SHARD_COUNT=${LUGRE_SHARD_COUNT:-unset}) on $(hostname)" >&2
exec "${LUGRE:-lugre}" sweep --quiet "$@"
