#!/usr/bin/env bash
# A sweep spread over a Slurm cluster: a job array of N tasks, task K running the K-th of N
# parts of the experiment's grid (`harness sweep --shard K/N`), then a job that waits for every
# task to succeed and merges the parts into the files one unsharded sweep writes
# (`harness sweep --merge`), plots included.
#
# Usage (on a login node, from a directory every node sees):
#
#   scripts/sweep-slurm.sh EXPERIMENT OUT [N [PARTS]]
#
# EXPERIMENT is a shipped name or an experiment .toml file; N (default 8) is the number of
# parts; PARTS (default 1-N, all of them) the parts to submit, as sbatch's --array takes them
# (`2`, `2,5`, `1-4`). Part K goes to OUT/parts/shard-K; the merge takes every part found in
# OUT/parts and writes OUT. The harness binary is $HARNESS (default: `harness` on the PATH;
# e.g. HARNESS=$PWD/target/release/harness). Extra sbatch options (partition, account, cores)
# go in $SBATCH_OPTIONS.
#
# Cores: each task asks for one core (the #SBATCH line below), which every node has, and runs
# its part on the cores it was given. For C cores a task, set SBATCH_OPTIONS="--cpus-per-task=C"
# with C at most the CPUs of one node of the partition (`sinfo -o "%P %c"`: partition, CPUs
# per node); the parts run side by side, so N parts of one core keep N cores busy as well.
# Before submitting, `sbatch --test-only` asks Slurm whether a node can run a task so asked;
# if none can, the script says so, submits nothing and exits with code 2.
#
# If a part fails, the merge job is cancelled (afterok, --kill-on-invalid-dep); the part's
# output, harness-sweep-<array>_K.out, says why and names the command that reruns part K and
# merges, `scripts/sweep-slurm.sh EXPERIMENT OUT N K` (the script prints it on submission too).
#
#SBATCH --job-name=harness-sweep
#SBATCH --cpus-per-task=1
#SBATCH --output=harness-sweep-%A_%a.out
set -euo pipefail

harness=${HARNESS:-harness}

# Prints the command that submits part $1 of the sweep again (and a merge after it), given the
# script's path, the experiment, the output and N.
rerun_command() {
  local part=$1 script=$2 experiment=$3 out=$4 parts=$5
  printf 'HARNESS=%q ' "$harness"
  [[ -z "${SBATCH_OPTIONS:-}" ]] || printf 'SBATCH_OPTIONS=%q ' "$SBATCH_OPTIONS"
  printf '%q %q %q %q %s\n' "$script" "$experiment" "$out" "$parts" "$part"
}

if [[ -n "${SLURM_ARRAY_TASK_ID:-}" ]]; then
  # One task of the array: its part of the grid. $4 is the submitted script's path ($0 here is
  # Slurm's copy of it).
  experiment=$1 out=$2 parts=$3 script=$4
  k=$SLURM_ARRAY_TASK_ID
  status=0
  "$harness" sweep "$experiment" --shard "$k/$parts" --out "$out/parts/shard-$k" \
    --threads "${SLURM_CPUS_PER_TASK:-1}" --quiet || status=$?
  if ((status != 0)); then
    echo "part $k of $parts failed (exit code $status), so the merge job is cancelled;" \
      "once the cause is fixed, rerun this part and merge with, from $PWD:" >&2
    echo "  $(rerun_command "$k" "$script" "$experiment" "$out" "$parts")" >&2
  fi
  exit "$status"
fi

usage="usage: scripts/sweep-slurm.sh EXPERIMENT OUT [N [PARTS]]"
experiment=${1:?$usage}
out=${2:?$usage}
parts=${3:-8}
list=${4:-1-$parts}
script=$(realpath "$0")
read -r -a options <<<"${SBATCH_OPTIONS:-}"
task=("${options[@]}" --array="$list" --export="ALL,HARNESS=$harness"
  "$0" "$experiment" "$out" "$parts" "$script")

# sbatch accepts tasks no node can run (they then wait forever, reason PartitionConfig), so ask
# first.
if ! verdict=$(sbatch --test-only "${task[@]}" 2>&1); then
  cat >&2 <<EOF
sweep-slurm.sh: Slurm would not run the parts as asked, so nothing was submitted:
  $verdict
Each task asks for the cores of --cpus-per-task: 1 unless SBATCH_OPTIONS sets it
(here SBATCH_OPTIONS="${SBATCH_OPTIONS:-}"). CPUs per node, by partition:
$(sinfo -h -o '  %P %c' 2>&1)
Set SBATCH_OPTIONS="--cpus-per-task=C" with C at most a node's CPUs (and the partition or
account it needs), then run the script again.
EOF
  exit 2
fi

array=$(sbatch --parsable "${task[@]}")
array=${array%%;*}
# The glob is outside the quoting: the merge job's shell expands it when it runs.
merge=$(printf '%q sweep %q --merge %q/parts/shard-* --out %q --quiet' \
  "$harness" "$experiment" "$out" "$out")
merge_job=$(sbatch --parsable "${options[@]}" --dependency="afterok:$array" \
  --kill-on-invalid-dep=yes --job-name=harness-merge --output=harness-merge-%j.out \
  --wrap="$merge")
echo "submitted parts $list of $parts as job array $array and their merge as job ${merge_job%%;*}"
echo "part K's output is harness-sweep-${array}_K.out; if it fails, the merge job is cancelled;" \
  "rerun part K and merge with, from $PWD:"
echo "  $(rerun_command K "$script" "$experiment" "$out" "$parts")"
