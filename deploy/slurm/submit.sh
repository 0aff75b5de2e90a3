#!/bin/bash
# deploy/slurm/submit.sh: submits a sharded sweep and its gather in one go; prints the two job
# ids ("ARRAY_ID GATHER_ID").
#
#   deploy/slurm/submit.sh N RESULTS_DIR OUT.csv [sbatch options --] SWEEP ARGS...
#   deploy/slurm/submit.sh 100 /shared/run1 /shared/run1.csv --partition=long -- \
#       --preset paper-fig4 --vary sigma2=0:2:1000 --vary vp=0.05:3:1000 --until 20
#
# The array is 0..N-1 with LUGRE_SHARD_COUNT=N in its environment; the gather waits for all of
# it with --dependency=afterok. INDEXES (e.g. INDEXES=2 or INDEXES=3,17) resubmits only those
# tasks of an N-shard sweep, with a gather of its own.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
[ $# -ge 3 ] || { sed -n '2,12p' "$0" >&2; exit 2; }
n=$1 dir=$2 out=$3
shift 3
case $n in ''|*[!0-9]*) echo "submit.sh: N must be a positive integer" >&2; exit 2;; esac
[ "$n" -ge 1 ] || { echo "submit.sh: N must be at least 1" >&2; exit 2; }
opts=()
for a in "$@"; do
  if [ "$a" = "--" ]; then # sbatch options before it
    while [ "$1" != "--" ]; do opts+=("$1"); shift; done
    shift
    break
  fi
done
mkdir -p "$dir"
array=${INDEXES:-0-$((n - 1))}
# LUGRE_SHARD_COUNT reaches the tasks through sbatch's default --export=ALL. (Not
# --export=ALL,LUGRE_SHARD_COUNT=N: any --export list but ALL makes slurmd load the user's
# login environment first, 3 s per task on the CI machine.)
a=$(LUGRE_SHARD_COUNT=$n sbatch --parsable --array="$array" "${opts[@]}" \
      "$here/sweep.sbatch" --out-dir "$dir" "$@")
a=${a%%;*}
g=$(sbatch --parsable "${opts[@]}" --dependency=afterok:"$a" "$here/gather.sbatch" "$dir" "$out")
g=${g%%;*}
echo "$a $g"
