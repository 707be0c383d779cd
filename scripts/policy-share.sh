#!/usr/bin/env bash
# A policy's share of a run's wall time as the frame grows: one `harness run` per platform,
# size and scheduler (the kitchen, 64 blocks, 2 samples, depth 5, the paper's regime
# `paper-boeing777`), each alone on the machine with two threads, and from its summary the
# rays, the policy's calls, its wall seconds (`scheduler_wall_s`, what the engine times as
# the policy's) and their share of the run's (`wall_s`). `harness reproduce --quick`'s cost
# table sums runs of at most 128x128 x 2 spp; this says what the same policies cost on the
# frames of millions of paths that similar frames and sweeps are run at.
#
# Prints one line per run: platform, scheduler, frame side, rays, calls, policy and run wall
# seconds, share.
#
# Usage: scripts/policy-share.sh [--harness PATH] [--sizes "64 128 ..."] [--platforms "..."] SCHEDULER...
#   SCHEDULER    a scheduler spec `harness list` names (gmb, gmb-predict, gmb(ties=within) ...)
#   --harness    the harness binary to run (default: cargo build --release -p harness, then
#                target/release/harness)
#   --sizes      frame sides in pixels (default: 64 128 256 512 1024)
#   --platforms  platforms, each `NAME` or `NAME:COMPOSITION` (default:
#                "workstation:2cpu+4gpu cluster8h")
# Exits 2 on bad usage, 1 when the build or a run fails.
set -euo pipefail

usage() {
  sed -n '/^# Usage:/p' "$0" | sed 's/^# Usage: /usage: /' >&2
  exit 2
}

harness=""
sizes="64 128 256 512 1024"
platforms="workstation:2cpu+4gpu cluster8h"
schedulers=()
while [ $# -gt 0 ]; do
  case "$1" in
    --harness) [ $# -ge 2 ] || usage; harness="$2"; shift 2 ;;
    --sizes) [ $# -ge 2 ] || usage; sizes="$2"; shift 2 ;;
    --platforms) [ $# -ge 2 ] || usage; platforms="$2"; shift 2 ;;
    -h|--help) usage ;;
    -*) echo "policy-share.sh: unknown option $1" >&2; usage ;;
    *) schedulers+=("$1"); shift ;;
  esac
done
[ ${#schedulers[@]} -gt 0 ] || usage
[ -n "${sizes// /}" ] || { echo "policy-share.sh: --sizes names no frame side" >&2; exit 2; }
[ -n "${platforms// /}" ] || { echo "policy-share.sh: --platforms names no platform" >&2; exit 2; }
for platform in $platforms; do
  case "$platform" in
    :*|*:) echo "policy-share.sh: --platforms: $platform has an empty name or composition" >&2; exit 2 ;;
  esac
done
for w in $sizes; do
  [[ "$w" =~ ^[1-9][0-9]*$ ]] || { echo "policy-share.sh: --sizes: $w is not a frame side in pixels" >&2; exit 2; }
done

root="$(cd "$(dirname "$0")/.." && pwd)"
if [ -z "$harness" ]; then
  (cd "$root" && cargo build --release -p harness --quiet) || { echo "policy-share.sh: the build failed" >&2; exit 1; }
  harness="${CARGO_TARGET_DIR:-$root/target}/release/harness"
fi
[ -x "$harness" ] || { echo "policy-share.sh: $harness is not an executable" >&2; exit 2; }
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

# The rows are printed once every run has given its own: a failed run leaves no table.
printf '%-12s %-24s %5s %10s %7s %9s %9s %6s\n' platform scheduler side rays calls policy_s wall_s share >"$work/table"
for platform in $platforms; do
  name="${platform%%:*}"
  composition=()
  [ "$name" = "$platform" ] || composition=(--composition "${platform#*:}")
  for w in $sizes; do
    for s in "${schedulers[@]}"; do
      rm -f "$work/summary.json"
      if ! "$harness" run --scene kitchen --platform "$name" "${composition[@]}" --scheduler "$s" \
        --threads 2 --width "$w" --height "$w" --spp 2 --blocks 64 --depth 5 \
        --regime paper-boeing777 --summary "$work/summary.json" >/dev/null 2>"$work/err"; then
        echo "policy-share.sh: $name $s ${w}x$w failed:" >&2
        tail -3 "$work/err" >&2
        exit 1
      fi
      [ -s "$work/summary.json" ] || { echo "policy-share.sh: $name $s ${w}x$w wrote no summary" >&2; exit 1; }
      python3 - "$work/summary.json" "$name" "$s" "$w" >>"$work/table" <<'PY'
import json, sys
path, platform, scheduler, side = sys.argv[1:]
d = json.load(open(path))
policy, wall = d["scheduler_wall_s"], d["wall_s"]
print("%-12s %-24s %5s %10d %7d %9.3f %9.3f %5.1f%%" % (
    platform, scheduler, side, d["rays"], d["scheduler_calls"], policy, wall,
    100 * policy / wall if wall > 0 else 0.0))
PY
    done
  done
done
cat "$work/table"
