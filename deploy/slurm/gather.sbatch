#!/bin/bash
# deploy/slurm/gather.sbatch: joins the shard files of a sweep into one CSV, in grid order, once
# every array task has succeeded:
#
#   sbatch --dependency=afterok:<array job id> deploy/slurm/gather.sbatch /shared/run1 /shared/run1.csv
#
# It fails (exit 1, the missing shards named in its output) when a shard file is missing or of
# another grid; see deploy/slurm/README.md for resubmitting one index.
#SBATCH --job-name=lugre-sweep-gather
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --output=lugre-sweep-gather-%j.out
set -euo pipefail
[ $# -eq 2 ] || { echo "usage: sbatch gather.sbatch RESULTS_DIR OUT.csv" >&2; exit 2; }
exec "${LUGRE:-lugre}" sweep-gather "$1" --out "$2"
