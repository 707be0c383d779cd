#!/usr/bin/env bash
# Two builds of the harness on the frame of the render_cost bench (kitchen 512x512 x 4 spp,
# depth 5, 64 blocks, workstation 2cpu+4gpu), each run in a fresh process, the two builds
# alternating (odd rounds the first build first, even rounds the second), so that a drift of
# a shared machine's speed falls on both alike. Per run: the run's wall (`wall_s` of its
# summary) and the CPU seconds of its process (user and system). Per round: the second
# build's ratios to the first's in the same round. At the end, per scheduler, the medians of
# the rounds' own ratios of wall and of CPU time and the builds' median walls: a change that
# should make the simulator cheaper, measured as this project's figures are (one run, paired
# rounds, never a timed test). The images of all runs must agree: the builds must compute the
# same frame.
#
# Prints a line per run, then a line per scheduler: rounds, median wall of each build, and
# the medians of the rounds' wall and CPU ratios (second over first).
#
# Usage: scripts/alternate.sh [--rounds N] [--scheduler S]... FIRST SECOND
#   FIRST, SECOND  harness binaries (a copy of target/release/harness from each build)
#   --rounds       rounds (default 8)
#   --scheduler    a scheduler to run, repeatable (default: work-queue and gmb)
# Exits 2 on bad usage, 1 when a run fails, writes no summary or the images differ.
set -euo pipefail

usage() {
  sed -n '/^# Usage:/,/^# Exits/p' "$0" | sed 's/^# \{0,1\}//' | sed 's/^Usage: /usage: /' >&2
  exit 2
}

rounds=8
schedulers=()
binaries=()
while [ $# -gt 0 ]; do
  case "$1" in
    --rounds) [ $# -ge 2 ] || usage; rounds="$2"; shift 2 ;;
    --scheduler) [ $# -ge 2 ] || usage; schedulers+=("$2"); shift 2 ;;
    -h|--help) usage ;;
    -*) echo "alternate.sh: unknown option $1" >&2; usage ;;
    *) binaries+=("$1"); shift ;;
  esac
done
[ ${#binaries[@]} -eq 2 ] || { echo "alternate.sh: two harness binaries are needed, ${#binaries[@]} given" >&2; usage; }
[[ "$rounds" =~ ^[1-9][0-9]*$ ]] || { echo "alternate.sh: --rounds: $rounds is not a positive count" >&2; exit 2; }
[ ${#schedulers[@]} -gt 0 ] || schedulers=(work-queue gmb)
for b in "${binaries[@]}"; do
  [ -x "$b" ] || { echo "alternate.sh: $b is not an executable" >&2; exit 2; }
done
command -v python3 >/dev/null || { echo "alternate.sh: python3 is not installed" >&2; exit 1; }

python3 - "$rounds" "${binaries[0]}" "${binaries[1]}" "${schedulers[@]}" <<'PY'
import json, os, resource, statistics, subprocess, sys, tempfile

rounds, first, second, schedulers = int(sys.argv[1]), sys.argv[2], sys.argv[3], sys.argv[4:]
frame = ["--scene", "kitchen", "--width", "512", "--height", "512", "--spp", "4", "--depth", "5",
         "--blocks", "64", "--platform", "workstation", "--composition", "2cpu+4gpu"]


def children_cpu():
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def run(binary, scheduler, summary):
    before = children_cpu()
    done = subprocess.run([binary, "run", *frame, "--scheduler", scheduler, "--summary", summary],
                          stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    cpu = children_cpu() - before
    if done.returncode != 0:
        tail = "\n".join(done.stderr.strip().splitlines()[-3:])
        sys.exit(f"alternate.sh: {binary} with {scheduler} failed:\n{tail}")
    try:
        with open(summary) as f:
            s = json.load(f)
    except (OSError, ValueError) as e:
        sys.exit(f"alternate.sh: {binary} with {scheduler} wrote no summary: {e}")
    return s["wall_s"], cpu, s["image_hash"]


with tempfile.TemporaryDirectory() as work:
    summary = os.path.join(work, "summary.json")
    runs = {s: [] for s in schedulers}
    images = {}
    for r in range(1, rounds + 1):
        order = [(0, first), (1, second)] if r % 2 else [(1, second), (0, first)]
        for s in schedulers:
            got = {}
            for which, binary in order:
                wall, cpu, image = run(binary, s, summary)
                got[which] = (wall, cpu)
                images.setdefault(image, []).append((r, s, which + 1))
                print(f"round {r} {s:<12} build {which + 1}: wall {wall:.3f} s, cpu {cpu:.2f} s, image {image[:16]}")
            runs[s].append(got)
    for s in schedulers:
        med = lambda xs: statistics.median(xs)
        walls = [[g[k][0] for g in runs[s]] for k in (0, 1)]
        wall_r = med([g[1][0] / g[0][0] for g in runs[s]])
        cpu_r = med([g[1][1] / g[0][1] for g in runs[s]])
        print(f"{s}: {rounds} rounds, median wall {med(walls[0]):.3f} s and {med(walls[1]):.3f} s; "
              f"second over first, median of the rounds' ratios: wall {wall_r:.3f}, cpu {cpu_r:.3f}")
    if len(images) > 1:
        sys.exit("alternate.sh: the images differ: " + "; ".join(
            f"{image[:16]} in {len(where)} runs" for image, where in images.items()))
PY
