#!/usr/bin/env bash
# Builds and runs the wgpu kernel bench (kernels/benches/wgpu_kernel.rs) on a machine with a real
# GPU, then prints the adapter and each case's rays per second in a few lines. Goal on a real
# GPU: at least 1e9 diffuse rays/s on the kitchen for `wgpu-dispatch`.
#
# It assumes the dependencies are already on the machine: `cargo fetch` (or `cargo vendor` with
# its source replacement) run where there is network, and the cargo home (registry included,
# which also holds the kitchen asset inside the obvhs package) brought along. With
# CARGO_NET_OFFLINE set, cargo runs --offline and never touches the network. The kitchen can be
# given elsewhere with HARNESS_KITCHEN=/path/to/kitchen.obj.zst.
#
# Usage: scripts/gpu-bench.sh [criterion filter, e.g. diffuse]
set -euo pipefail
cd "$(dirname "$0")/.."

offline=()
if [ -n "${CARGO_NET_OFFLINE:-}" ]; then
  offline=(--offline)
fi

log="${TMPDIR:-/tmp}/gpu-bench.log"
# Criterion's own report goes to the log; the summary below is read from it.
cargo bench "${offline[@]}" -p kernels --bench wgpu_kernel -- "$@" >"$log" 2>&1 || {
  tail -n 40 "$log"
  exit 1
}

# Criterion names a case on its own line or before "time:", and gives throughput as
# [low estimate high] in elem/s (one element is one ray); its "change:" lines, in percent, are
# skipped.
awk '
  /^adapter:|^skipped wgpu|^(camera|diffuse): [0-9]+ rays/ { print; next }
  /^wgpu_kernel\// { name = $1 }
  /thrpt: *\[[0-9.]+ [KMGT]?elem\/s/ {
    sub(/.*thrpt: *\[/, "")
    unit = $4
    sub(/elem/, "rays", unit)
    printf "  %-34s %s %s\n", name, $3, unit
  }
' "$log"
echo "full log: $log"
