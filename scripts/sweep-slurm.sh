#!/usr/bin/env bash
# A sweep spread over a Slurm cluster: a job array of N tasks, task i running the (i+1)-th of
# N parts of the experiment's grid (`harness sweep --shard K/N`, K counting from 1), then a job
# that waits for every task to succeed and merges the parts into the files one unsharded sweep
# writes (`harness sweep --merge`), plots included.
#
# Usage (on a login node, from a directory every node sees):
#
#   scripts/sweep-slurm.sh EXPERIMENT OUT [N]
#
# EXPERIMENT is a shipped name or an experiment .toml file; N (default 8) is the number of
# parts. Part K goes to OUT/parts/shard-K, the merged sweep to OUT. The harness binary is
# $HARNESS (default: `harness` on the PATH; e.g. HARNESS=$PWD/target/release/harness). Extra
# sbatch options (partition, account) go in $SBATCH_OPTIONS; each task asks for the cores of
# the #SBATCH line below and gives them to the sweep's workers.
#
# If a task fails, the merge job never starts (afterok); rerun that part alone with
#   sbatch --array=K-1 scripts/sweep-slurm.sh EXPERIMENT OUT N
# and then merge by hand:
#   harness sweep EXPERIMENT --merge OUT/parts/shard-* --out OUT
#
#SBATCH --job-name=harness-sweep
#SBATCH --cpus-per-task=8
#SBATCH --output=harness-sweep-%A_%a.out
set -euo pipefail

harness=${HARNESS:-harness}

if [[ -n "${SLURM_ARRAY_TASK_ID:-}" ]]; then
  # One task of the array: its part of the grid.
  experiment=$1 out=$2 parts=$3
  k=$((SLURM_ARRAY_TASK_ID + 1))
  exec "$harness" sweep "$experiment" --shard "$k/$parts" --out "$out/parts/shard-$k" \
    --threads "${SLURM_CPUS_PER_TASK:-1}" --quiet
fi

experiment=${1:?usage: scripts/sweep-slurm.sh EXPERIMENT OUT [N]}
out=${2:?usage: scripts/sweep-slurm.sh EXPERIMENT OUT [N]}
parts=${3:-8}
read -r -a options <<<"${SBATCH_OPTIONS:-}"

array=$(sbatch --parsable "${options[@]}" --array="0-$((parts - 1))" \
  --export="ALL,HARNESS=$harness" "$0" "$experiment" "$out" "$parts")
array=${array%%;*}
# The glob is outside the quoting: the merge job's shell expands it when it runs.
merge=$(printf '%q sweep %q --merge %q/parts/shard-* --out %q --quiet' \
  "$harness" "$experiment" "$out" "$out")
merge_job=$(sbatch --parsable "${options[@]}" --dependency="afterok:$array" \
  --job-name=harness-merge --output=harness-merge-%j.out --wrap="$merge")
echo "submitted the $parts parts as job array $array and their merge as job ${merge_job%%;*}"
