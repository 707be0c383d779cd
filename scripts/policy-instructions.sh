#!/usr/bin/env bash
# Counts the instructions a policy executes inside itself (the methods of its `Scheduler`
# implementation that the engine times as the policy's wall: its calls, what it does with the
# news of finished jobs and of lost devices; not its figures, read once after the run), by
# valgrind's callgrind on one thread: deterministic, the same count on every run of one
# build, so that two builds compare without the noise of wall time on a shared machine. Six
# runs stand for the regimes where the policies' own cost is largest in `harness reproduce
# --quick`'s table:
#   ws-paper-128   workstation 2cpu+4gpu, 128x128 x 2, paper-boeing777 (fig1-workstation)
#   ws-paper-96    workstation 2cpu+4gpu, 96x96 x 2, paper-boeing777 (ablation, latency-hiding)
#   c8-32          cluster8h 8node, 32x32 x 4, 64 blocks (scale-model)
#   c8-similar     cluster8h 8node, 64x64 x 4, a 16-times similar frame (similarity)
#   ws-map         workstation 2cpu+4gpu, 32x32 x 4, 32 blocks, block scale 10, 2 and 8 blocks of
#                  memory (regime-map)
#   c8-map         cluster8h 8node, the same frame and memories (regime-map)
# Prints one line per run (its instructions) and their sum, per scheduler. Two runs at a time.
#
# Usage: scripts/policy-instructions.sh [--harness PATH] SCHEDULER...
#   SCHEDULER  work-queue, greedy-locality, budge2009, gmb, gmb-predict or dmda
#   --harness  the harness binary to measure (default: cargo build --release -p harness, then
#              target/release/harness)
# Exits 2 on bad usage, 1 when valgrind is missing, the build fails or a run fails or counts
# no instruction.
set -euo pipefail

usage() {
  sed -n '/^# Usage:/p' "$0" | sed 's/^# Usage: /usage: /' >&2
  exit 2
}

harness=""
schedulers=()
while [ $# -gt 0 ]; do
  case "$1" in
    --harness) [ $# -ge 2 ] || usage; harness="$2"; shift 2 ;;
    -h|--help) usage ;;
    -*) echo "policy-instructions.sh: unknown option $1" >&2; usage ;;
    *) schedulers+=("$1"); shift ;;
  esac
done
[ ${#schedulers[@]} -gt 0 ] || usage

# The type that implements each shipped policy.
type_of() {
  case "$1" in
    work-queue) echo WorkQueue ;;
    greedy-locality) echo GreedyLocality ;;
    budge2009) echo Budge2009 ;;
    gmb) echo Gmb ;;
    gmb-predict) echo GmbPredict ;;
    dmda) echo Dmda ;;
    *) echo "policy-instructions.sh: no shipped policy $1" >&2; exit 2 ;;
  esac
}
for s in "${schedulers[@]}"; do type_of "$s" >/dev/null; done

command -v valgrind >/dev/null || { echo "policy-instructions.sh: valgrind is not installed (apt-get install valgrind)" >&2; exit 1; }
root="$(cd "$(dirname "$0")/.." && pwd)"
if [ -z "$harness" ]; then
  (cd "$root" && cargo build --release -p harness --quiet) || { echo "policy-instructions.sh: the build failed" >&2; exit 1; }
  harness="$root/target/release/harness"
fi
[ -x "$harness" ] || { echo "policy-instructions.sh: $harness is not an executable" >&2; exit 2; }

names=(ws-paper-128 ws-paper-96 c8-32 c8-similar ws-map c8-map)
ws="--platform workstation --composition 2cpu+4gpu"
c8="--platform cluster8h --composition 8node"
map="--width 32 --height 32 --spp 4 --blocks 32 --depth 4 --block-scale 10 --gpu-memory-blocks 2 --main-memory-blocks 8"
runs=(
  "$ws --width 128 --height 128 --spp 2 --blocks 64 --depth 5 --regime paper-boeing777"
  "$ws --width 96 --height 96 --spp 2 --blocks 64 --depth 5 --regime paper-boeing777"
  "$c8 --width 32 --height 32 --spp 4 --blocks 64 --depth 5"
  "$c8 --width 64 --height 64 --spp 4 --blocks 64 --depth 5 --similar 16"
  "$ws $map"
  "$c8 $map"
)

out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
status=0
for s in "${schedulers[@]}"; do
  type="$(type_of "$s")"
  # The methods `engine::policy::Policy::timed` wraps.
  toggles=()
  for method in schedule job_finished devices_lost; do
    toggles+=("--toggle-collect=*::$type as schedulers::scheduler::Scheduler>::$method")
  done
  for i in "${!runs[@]}"; do
    # Each run writes its exit status beside its counts.
    (
      rc=0
      # shellcheck disable=SC2086 # each run's arguments are words
      valgrind --tool=callgrind --callgrind-out-file="$out/$s-$i.out" \
        "${toggles[@]}" \
        "$harness" run --scene kitchen --scheduler "$s" --threads 1 ${runs[$i]} \
        >"$out/$s-$i.log" 2>&1 || rc=$?
      echo "$rc" >"$out/$s-$i.rc"
    ) &
    if [ $(( (i + 1) % 2 )) -eq 0 ]; then wait; fi
  done
  wait
  sum=0
  whole=sum
  for i in "${!runs[@]}"; do
    count="$(grep -m1 '^summary:' "$out/$s-$i.out" 2>/dev/null | awk '{print $2}' || true)"
    # No instruction counted: the policy's methods were not found (a build without symbols,
    # a renamed type).
    if [ "$(cat "$out/$s-$i.rc" 2>/dev/null)" != 0 ] || [ -z "$count" ] || [ "$count" = 0 ]; then
      echo "$s ${names[$i]}: FAILED (instructions: ${count:-none}; the end of its log below)" >&2
      tail -5 "$out/$s-$i.log" >&2
      status=1
      whole="sum of the rest"
      continue
    fi
    printf '%-16s %-14s %15d\n' "$s" "${names[$i]}" "$count"
    sum=$((sum + count))
  done
  printf '%-16s %-14s %15d\n' "$s" "$whole" "$sum"
done
exit $status
