#!/usr/bin/env bash
# Checks the wgpu kernel and live mode on this machine's GPU in one go, within 8 minutes of wall
# time, and writes everything under one folder (CSV, PNG, SUMMARY.md). Steps, each under a
# timeout of its own so that one slow step cannot eat the rest's time; a step that fails or
# times out is recorded in SUMMARY.md and the next one runs:
#   build        cargo build --release -p harness (none when HARNESS names a built binary)
#   machine      CPU, cores, memory, and nvidia-smi's GPU where there is one: machine.txt
#   kernel       harness kernel-bench: the adapter wgpu picked (name, backend, driver), then the
#                wgpu kernel beside the CPU kernel on kitchen camera and diffuse rays in batches
#                of 1k to 4M rays, rays/s and the hits' agreement: kernel.csv, kernel.png
#   calibrate    harness calibrate on this machine: calibrated.toml, calibration.json,
#                calibration-jobs.csv, calibration-jobs.png
#   sim-vs-live  harness sweep sim-vs-live --full --calibrated calibrated.toml: live runs on this
#                machine's devices, its GPU included: sim-vs-live/ (CSV and its plots)
# and last SUMMARY.md: the adapter, the machine, each step's status and wall time, key figures.
# Logs are in logs/; an earlier check's files in DIR are removed first. Exits 1 when any step
# failed, 2 on bad arguments.
#
# Usage: scripts/gpu-check.sh --out DIR [--small]
#   --small  toy sizes: the same steps in about 15 s on two cores with lavapipe (what the test
#            harness/tests/gpu_check.rs runs); sim-vs-live at its quick size.
# Environment:
#   HARNESS=PATH         run this harness binary instead of building one
#   CARGO_NET_OFFLINE=1  build with --offline: the dependencies (the cargo registry, which also
#                        holds the kitchen inside the obvhs package) must already be there
#   HARNESS_KITCHEN      the kitchen elsewhere (kitchen.obj.zst)
#   GPU_CHECK_BUILD_S, GPU_CHECK_KERNEL_S, GPU_CHECK_CALIBRATE_S, GPU_CHECK_SIM_VS_LIVE_S
#                        step timeouts in seconds (180, 80, 50, 150 by default: with the
#                        machine step's 10, 470 s in all)
set -uo pipefail

usage() {
  echo "usage: $0 --out DIR [--small]" >&2
  exit 2
}
out=""
small=0
while [ $# -gt 0 ]; do
  case "$1" in
    --out)
      [ $# -ge 2 ] && [ -n "$2" ] || { echo "--out: needs a directory" >&2; usage; }
      out=$2
      shift 2
      ;;
    --small)
      small=1
      shift
      ;;
    *)
      echo "unknown argument: $1" >&2
      usage
      ;;
  esac
done
[ -n "$out" ] || { echo "--out: missing" >&2; usage; }
harness=${HARNESS:-}
harness_from="given by HARNESS"
if [ -n "$harness" ]; then
  [ -x "$harness" ] || { echo "HARNESS: $harness is not an executable" >&2; exit 2; }
  harness=$(cd "$(dirname "$harness")" && pwd)/$(basename "$harness")
fi
mkdir -p "$out" || { echo "--out: cannot create $out" >&2; exit 2; }
out=$(cd "$out" && pwd)
# An earlier check's files would pass for this one's.
rm -rf "$out"/{logs,sim-vs-live,SUMMARY.md,machine.txt,calibrated.toml,calibration.json} \
  "$out"/{kernel,calibration-jobs}.{csv,svg,png}
mkdir -p "$out/logs"
cd "$(dirname "$0")/.."

build_s=${GPU_CHECK_BUILD_S:-180}
kernel_s=${GPU_CHECK_KERNEL_S:-80}
calibrate_s=${GPU_CHECK_CALIBRATE_S:-50}
sim_vs_live_s=${GPU_CHECK_SIM_VS_LIVE_S:-150}
if [ "$small" = 1 ]; then
  mode=small
  kernel_args=(--sizes 1024,4096,16384 --min-seconds 0.05)
  # Sizes far apart, so that the fitted lines rise on a noisy machine.
  calibrate_args=(--no-live-frame --blocks 16 --size 32 --samples 2 --sizes 256,16384 --queues 1
    --repeats 3)
  sweep_args=()
else
  mode=full
  kernel_args=()
  calibrate_args=()
  sweep_args=(--full)
fi

steps="$out/logs/steps.tsv"
: >"$steps"
script_start=$(date +%s.%N)

# Runs one step under its timeout, its output into logs/NAME.log; records status and seconds.
run_step() {
  local name=$1 limit=$2
  shift 2
  local start rc status seconds
  start=$(date +%s.%N)
  echo "== $name (timeout ${limit} s)"
  timeout --kill-after=10 "$limit" "$@" >"$out/logs/$name.log" 2>&1
  rc=$?
  seconds=$(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }')
  case $rc in
    0) status=ok ;;
    124 | 137) status="timed out after $limit s" ;;
    *) status="failed (exit $rc)" ;;
  esac
  printf '%s\t%s\t%s\n' "$name" "$status" "$seconds" >>"$steps"
  echo "   $status, $seconds s"
  [ "$rc" = 0 ] || tail -n 5 "$out/logs/$name.log" | sed 's/^/   | /'
  return "$rc"
}

# Records a step that could not start.
skip_step() {
  printf '%s\tskipped: %s\t0.0\n' "$1" "$2" >>"$steps"
  echo "== $1 skipped: $2"
}

if [ -z "$harness" ]; then
  offline=()
  [ -n "${CARGO_NET_OFFLINE:-}" ] && offline=(--offline)
  harness="${CARGO_TARGET_DIR:-$PWD/target}/release/harness"
  harness_from="built by the build step"
  run_step build "$build_s" cargo build --release "${offline[@]}" -p harness || harness=""
fi

machine() {
  echo "host: $(uname -n), $(uname -srm)"
  echo "cpu: $(lscpu 2>/dev/null | sed -n 's/^Model name: *//p' | head -n 1), $(nproc) cores"
  echo "memory: $(awk '/^MemTotal/ { printf "%.1f GiB", $2 / 1048576 }' /proc/meminfo)"
  if command -v nvidia-smi >/dev/null; then
    echo "gpu: $(nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader)"
  else
    echo "gpu: no nvidia-smi"
  fi
}
run_step machine 10 bash -c "$(declare -f machine); machine" && cp "$out/logs/machine.log" \
  "$out/machine.txt"

if [ -n "$harness" ]; then
  run_step kernel "$kernel_s" "$harness" kernel-bench "${kernel_args[@]}" --out "$out/kernel.csv"
  sed -n 's/^adapter: /   adapter: /p' "$out/logs/kernel.log"
  if run_step calibrate "$calibrate_s" "$harness" calibrate "${calibrate_args[@]}" \
    --out "$out/calibrated.toml" --summary "$out/calibration.json" \
    --jobs "$out/calibration-jobs.csv"; then
    run_step sim-vs-live "$sim_vs_live_s" "$harness" sweep sim-vs-live "${sweep_args[@]}" \
      --calibrated "$out/calibrated.toml" --out "$out/sim-vs-live" --quiet
  else
    skip_step sim-vs-live "no calibrated platform (calibrate did not pass)"
  fi
else
  for step in kernel calibrate sim-vs-live; do skip_step "$step" "no harness binary"; done
fi

# Splits a CSV line into f[1..n] (double-quoted fields, doubled quotes inside); returns n.
csv_awk='
function split_csv(line, f,   n, i, c, q, cur) {
  n = 0; cur = ""; q = 0
  for (i = 1; i <= length(line); i++) {
    c = substr(line, i, 1)
    if (q) {
      if (c != "\"") cur = cur c
      else if (substr(line, i + 1, 1) == "\"") { cur = cur c; i++ }
      else q = 0
    } else if (c == "\"") q = 1
    else if (c == ",") { f[++n] = cur; cur = "" }
    else cur = cur c
  }
  f[++n] = cur
  return n
}
# Reads the header into col[name] = index.
function header(line,   h, n, i) { n = split_csv(line, h); for (i = 1; i <= n; i++) col[h[i]] = i }
'

summary() {
  local total adapter
  total=$(awk -v a="$script_start" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }')
  adapter=$(sed -n 's/^adapter: //p' "$out/logs/kernel.log" 2>/dev/null | head -n 1)
  echo "# GPU check ($mode mode)"
  echo
  [ "$mode" = small ] && echo "Toy sizes: the figures show that the steps work, not what the machine does." && echo
  echo "- Adapter wgpu picked: ${adapter:-none (see logs/kernel.log)}"
  sed 's/^/- /' "$out/machine.txt" 2>/dev/null
  echo "- Harness: $harness ($harness_from)"
  echo "- Commit: $(git rev-parse --short HEAD 2>/dev/null || echo unknown), $(date -u '+%Y-%m-%d %H:%M UTC')"
  echo "- Wall time: $total s in all (the budget on a GPU machine: 480 s)"
  echo
  echo "| step | status | wall (s) |"
  echo "|---|---|---|"
  awk -F '\t' '{ printf "| %s | %s | %s |\n", $1, $2, $3 }' "$steps"
  if [ -s "$out/kernel.csv" ]; then
    echo
    echo "## Kernel: kitchen, one block, closest hits ([kernel.csv](kernel.csv), [kernel.png](kernel.png))"
    echo
    echo "M rays/s; \"dispatch\" from GPU timestamps (empty where the adapter has none);"
    echo "agreement of the wgpu kernel's hits with the CPU kernel's, per ray."
    echo
    echo "| kind | rays | wgpu | wgpu dispatch | cpu | exact hits | within 1e-4 | same counters |"
    echo "|---|---|---|---|---|---|---|---|"
    awk "$csv_awk"'
      function m(v) { return v == "" ? "" : sprintf("%.2f", v / 1e6) }
      function p(v) { return sprintf("%.4f%%", 100 * v) }
      NR == 1 { header($0); next }
      {
        split_csv($0, f)
        printf "| %s | %s | %s | %s | %s | %s | %s | %s |\n", f[col["kind"]], f[col["rays"]],
          m(f[col["wgpu_rays_per_s"]]), m(f[col["wgpu_dispatch_rays_per_s"]]),
          m(f[col["cpu_rays_per_s"]]), p(f[col["exact_share"]]),
          p(f[col["within_tolerance_share"]]), p(f[col["same_counters_share"]])
      }' "$out/kernel.csv"
  fi
  if [ -s "$out/calibrated.toml" ]; then
    echo
    echo "## Calibration ([calibrated.toml](calibrated.toml), [calibration-jobs.csv](calibration-jobs.csv), [calibration-jobs.png](calibration-jobs.png))"
    echo
    echo '```'
    grep -v '^wrote \|XDG_RUNTIME_DIR' "$out/logs/calibrate.log"
    echo '```'
  fi
  local svl="$out/sim-vs-live/sim-vs-live.csv"
  if [ -s "$svl" ]; then
    echo
    echo "## Sim vs live on the calibrated platform ([sim-vs-live/](sim-vs-live/sim-vs-live.csv))"
    echo
    echo "Frame time, mean over seeds; error |sim - live| / live. Plots:" \
      "$(cd "$out/sim-vs-live" && for png in *.png; do printf '[%s](sim-vs-live/%s) ' "$png" "$png"; done)"
    echo
    echo "| composition | policy | simulated (s) | live (s) | error |"
    echo "|---|---|---|---|---|"
    awk "$csv_awk"'
      NR == 1 { header($0); next }
      {
        split_csv($0, f)
        if (f[col["status"]] != "ok") { failed++; next }
        k = f[col["composition"]] SUBSEP f[col["scheduler"]]
        if (!(k in seen)) { seen[k] = 1; order[++keys] = k }
        sum[k, f[col["mode"]]] += f[col["frame_time_s"]]
        runs[k, f[col["mode"]]]++
      }
      END {
        for (i = 1; i <= keys; i++) {
          k = order[i]
          if (!runs[k, "simulate"] || !runs[k, "live"]) continue
          s = sum[k, "simulate"] / runs[k, "simulate"]
          l = sum[k, "live"] / runs[k, "live"]
          e = (s > l ? s - l : l - s) / l
          split(k, name, SUBSEP)
          printf "| %s | %s | %.3f | %.3f | %.1f%% |\n", name[1], name[2], s, l, 100 * e
          total += e; n++; if (e > worst) worst = e
        }
        printf "\nMean error %.1f%%, largest %.1f%%, over %d configurations; %d runs failed.\n",
          n ? 100 * total / n : 0, 100 * worst, n, failed
      }' "$svl"
  fi
}
summary >"$out/SUMMARY.md"
echo "wrote $out/SUMMARY.md"
if grep -qv $'\tok\t' "$steps"; then
  echo "some steps did not pass: see $out/SUMMARY.md" >&2
  exit 1
fi
