#!/usr/bin/env bash
# The identity check: does the work tree compute exactly what commit BASE computes?
#
#   scripts/identical.sh [--quick] [--added] [-j N] [--only NAME[,NAME...]] [--keep DIR] [--list] BASE
#
# Builds BASE (in a git worktree kept at target/identical-base/tree, with its own target
# directory beside it, so that reruns are incremental; the first one builds every dependency)
# and the work tree (release), runs each configuration below with both binaries, and
# compares, per configuration: the whole `--summary` JSON without what this machine measures
# (every key ending in `wall_s`, and the `cost` section), the `--trace` JSON and the `--image-out` PNG and PFM, byte
# for byte. A policy's own figures (mis_ordering_rate and the like), which a BASE before
# their move writes at the top of the summary, are compared at their new place (`figures`).
#
# With --quick it also runs `harness reproduce --quick` with the work tree's binary and
# compares every CSV of it against the committed results/, column by column, except what
# depends on this machine: wall-clock columns (names ending in `wall_s`, `wall_saved` and
# `peak_rss_bytes`),
# every cell of rows whose `mode` is `live`, the CSVs of experiments with `calibrated = true`
# (harness/experiments/*.toml: they run on the platform this machine's calibration measured)
# and machine-jobs.csv (that calibration's own jobs).
#
# With --added, what the work tree adds on purpose is allowed and everything else held to the
# same bytes: summary keys BASE does not write, CSV columns results/ does not have, CSVs that
# results/ does not have, and CSV rows whose parameters (the columns up to `mode`) no
# committed row has; rows are then matched by their parameters, not by their place.
#
# Prints one line per item (OK, DIFFERS or FAILED, with what differs) and exits 1 if any item
# is not OK (2 on bad usage). Runs N runs at once (default 2); --only runs the named
# configurations alone; --keep DIR keeps the binaries and outputs in DIR; --list names the
# configurations. `git worktree remove --force target/identical-base/tree` undoes the worktree.
set -euo pipefail

usage() {
  sed -n '4p' "$0" | sed 's/^#   /usage: /' >&2
  exit 2
}

quick=0
added=0
jobs=2
only=""
keep=""
list=0
base=""
while [ $# -gt 0 ]; do
  case "$1" in
    --quick | --reproduce) quick=1 ;;
    --added) added=1 ;;
    -j) jobs="${2:?}"; shift ;;
    --only) only="${2:?}"; shift ;;
    --keep) keep="${2:?}"; shift ;;
    --list) list=1 ;;
    -h | --help) sed -n '2,/^set /p' "$0" | sed '$d; s/^# \{0,1\}//'; exit 0 ;;
    -*) usage ;;
    *) [ -z "$base" ] || usage; base="$1" ;;
  esac
  shift
done

# The configurations: a name, then `harness run` arguments split on spaces (an underscore
# stands for a space inside an argument). Every one renders 64x64 at 2 spp, depth 5 (the
# default), 64 blocks (the default), and writes a summary, a trace and an image.
common="--width 64 --height 64 --spp 2 --depth 5"
ws="--scene kitchen --platform workstation --composition 2cpu+4gpu"
cl="--scene atrium --platform cluster8h --composition 8node"
configs=(
  "ws-work-queue        $ws --scheduler work-queue"
  "ws-greedy-locality   $ws --scheduler greedy-locality"
  "ws-budge2009         $ws --scheduler budge2009"
  "ws-dmda              $ws --scheduler dmda"
  "ws-gmb               $ws --scheduler gmb"
  "ws-gmb-predict       $ws --scheduler gmb-predict"
  "cl-work-queue        $cl --scheduler work-queue"
  "cl-greedy-locality   $cl --scheduler greedy-locality"
  "cl-budge2009         $cl --scheduler budge2009"
  "cl-dmda              $cl --scheduler dmda"
  "cl-gmb               $cl --scheduler gmb"
  "cl-gmb-predict       $cl --scheduler gmb-predict"
  "ws-gpu1-gmb          $ws --scheduler gmb --gpu-memory-blocks 1"
  "ws-gpu2-gmb          $ws --scheduler gmb --gpu-memory-blocks 2"
  "ws-gpu1-budge2009    $ws --scheduler budge2009 --gpu-memory-blocks 1"
  "ws-gpu2-budge2009    $ws --scheduler budge2009 --gpu-memory-blocks 2"
  "ws-noise-gmb         $ws --scheduler gmb --noise 0.1"
  "ws-progressive-gmb   $ws --scheduler gmb --progressive"
  "ws-pages-budge2009   $ws --scheduler budge2009 --pages"
  "ws-main2-gmb         $ws --scheduler gmb --main-memory-blocks 2"
  "ws-main2-budge2009   $ws --scheduler budge2009 --main-memory-blocks 2"
  "cl-lan50-gmb         $cl --scheduler gmb --lan-mb-s 50"
  # Newer paths: faults and their recovery, the scale knobs.
  "ws-fault-gpu-gmb     $ws --scheduler gmb --faults device_fastest-gpu_@_50%"
  "ws-fault-gpu-dmda    $ws --scheduler dmda --faults device_fastest-gpu_@_25%"
  "cl-fault-node-budge  $cl --scheduler budge2009 --faults node_a3_@_50%"
  "cl-fault-slow-gmb    $cl --scheduler gmb-predict --faults slow_a0/main->b/main_x4_@_20%..60%"
  "ws-boeing777-gmb     $ws --scheduler gmb --regime paper-boeing777"
  "ws-weight2-budge     $ws --scheduler budge2009 --ray-weight 2 --block-scale 2"
)

if [ "$list" = 1 ]; then
  for c in "${configs[@]}"; do echo "$c" | tr '_' ' '; done
  exit 0
fi
[ -n "$base" ] || usage
command -v python3 >/dev/null || { echo "identical.sh: needs python3" >&2; exit 2; }

root="$(git rev-parse --show-toplevel)"
cd "$root"
sha="$(git rev-parse --verify --quiet "$base^{commit}")" || {
  echo "identical.sh: $base is not a commit" >&2
  exit 2
}
start=$(date +%s)
if [ -n "$keep" ]; then
  # Only a directory this script made is emptied.
  if [ -e "$keep" ] && [ ! -e "$keep/.identical" ]; then
    echo "identical.sh: --keep $keep exists and was not made by identical.sh" >&2
    exit 2
  fi
  tmp="$keep"
  rm -rf "$tmp"
  mkdir -p "$tmp"
  touch "$tmp/.identical"
else
  tmp="$(mktemp -d)"
  trap 'rm -rf "$tmp"' EXIT
fi

# Builds the harness of the workspace at $1 into target directory $2 and copies the binary to
# $3.
build() {
  local exe
  exe="$(cargo build --release -p harness --manifest-path "$1/Cargo.toml" \
    --target-dir "$2" --message-format=json-render-diagnostics |
    python3 -c 'import json, sys
for line in sys.stdin:
    m = json.loads(line)
    if m.get("reason") == "compiler-artifact" and m.get("executable") and m["target"]["name"] == "harness":
        print(m["executable"])')"
  [ -n "$exe" ] || { echo "identical.sh: no harness binary built in $1" >&2; exit 1; }
  cp "$exe" "$3"
}

tree="$root/target/identical-base/tree"
if [ -e "$tree/.git" ]; then
  git -C "$tree" checkout --quiet --force --detach "$sha"
else
  mkdir -p "$(dirname "$tree")"
  git worktree add --quiet --force --detach "$tree" "$sha"
fi
# Not seeded from this tree's target/: cargo would take the work tree's artifacts, newer than
# the base tree's files, for the base's own.
base_target="$root/target/identical-base/target"
echo "building base $(git rev-parse --short "$sha") and the work tree..." >&2
build "$tree" "$base_target" "$tmp/harness-base"
build "$root" "$root/target" "$tmp/harness-work"
built=$(date +%s)

# Runs configuration "$1" (its line) with binary side $2 (base or work) into $tmp/$2/.
run_one() {
  local name args dir
  read -r name args <<<"$1"
  read -r -a args <<<"$common $args"
  args=("${args[@]//_/ }")
  dir="$tmp/$2"
  mkdir -p "$dir"
  if ! (cd "$dir" && "$tmp/harness-$2" run "${args[@]}" --summary "$name.json" \
    --trace "$name.trace.json" --image-out "$name.png" >"$name.log" 2>&1); then
    echo "failed" >"$dir/$name.failed"
  fi
}

selected=()
for c in "${configs[@]}"; do
  name="${c%% *}"
  if [ -z "$only" ] || [[ ",$only," == *",$name,"* ]]; then selected+=("$c"); fi
done
[ ${#selected[@]} -gt 0 ] || { echo "identical.sh: --only names no configuration" >&2; exit 2; }
running=0
for c in "${selected[@]}"; do
  for side in base work; do
    if [ "$running" -ge "$jobs" ]; then
      wait -n
      running=$((running - 1))
    fi
    run_one "$c" "$side" &
    running=$((running + 1))
  done
done
wait
ran=$(date +%s)

status=0
names=()
for c in "${selected[@]}"; do names+=("${c%% *}"); done
python3 - "$tmp" "$added" "${names[@]}" <<'EOF' || status=1
import json, os, sys

tmp, added, names = sys.argv[1], sys.argv[2] == "1", sys.argv[3:]

def strip(value, top=True):
    """The summary without what this machine measures: keys ending in wall_s at any depth, and
    the run's `cost` section."""
    if isinstance(value, dict):
        return {
            k: strip(v, False)
            for k, v in value.items()
            if not k.endswith("wall_s") and not (top and k == "cost")
        }
    if isinstance(value, list):
        return [strip(v, False) for v in value]
    return value

def read(path):
    with open(path, "rb") as f:
        return f.read()

def lift_figures(new, old):
    """The new summary with its `figures` section lifted to the top, where an old summary
    without that section has the same keys."""
    figures = new.get("figures")
    if "figures" in old or not isinstance(figures, dict):
        return new
    lifted = {k: v for k, v in new.items() if k != "figures"}
    lifted.update(figures)
    return lifted

def only_known(new, old):
    """The new summary with only the keys the old one has, at any depth (--added)."""
    if isinstance(new, dict) and isinstance(old, dict):
        return {k: only_known(v, old[k]) for k, v in new.items() if k in old}
    if isinstance(new, list) and isinstance(old, list) and len(new) == len(old):
        return [only_known(v, o) for v, o in zip(new, old)]
    return new

bad = 0
for name in names:
    base, work = (os.path.join(tmp, side, name) for side in ("base", "work"))
    failed = [s for s, p in (("base", base), ("work", work)) if os.path.exists(p + ".failed")]
    if failed:
        bad += 1
        def last(side):
            lines = read(os.path.join(tmp, side, name + ".log")).decode(errors="replace").splitlines()
            return lines[-1] if lines else "no output"
        why = "; ".join(f"{s}: {last(s)}" for s in failed)
        print(f"FAILED   {name}: {why}")
        continue
    differs = []
    a, b = (strip(json.loads(read(p + ".json"))) for p in (base, work))
    b = lift_figures(b, a)
    if added:
        b = only_known(b, a)
    if json.dumps(a, sort_keys=True) != json.dumps(b, sort_keys=True):
        keys = [
            k for k in a.keys() | b.keys()
            if json.dumps(a.get(k), sort_keys=True) != json.dumps(b.get(k), sort_keys=True)
        ]
        differs.append("summary (" + ", ".join(sorted(keys)) + ")")
    for part in ("trace.json", "png", "pfm"):
        if read(f"{base}.{part}") != read(f"{work}.{part}"):
            differs.append(part)
    if differs:
        bad += 1
        print(f"DIFFERS  {name}: {', '.join(differs)}")
    else:
        print(f"OK       {name}")
print(f"{len(names) - bad} of {len(names)} configurations identical")
sys.exit(1 if bad else 0)
EOF

if [ "$quick" = 1 ]; then
  echo "running reproduce --quick with the work tree's binary..." >&2
  if ! "$tmp/harness-work" reproduce --quick --quiet --out "$tmp/reproduce" >"$tmp/reproduce.log" 2>&1; then
    echo "FAILED   reproduce --quick: $(tail -1 "$tmp/reproduce.log")"
    status=1
  else
    calibrated=$(grep -l -E '^calibrated *= *true' harness/experiments/*.toml |
      xargs -r -n1 basename | sed 's/\.toml$//' | tr '\n' ' ')
    python3 - "$root/results" "$tmp/reproduce" "$calibrated" "$added" <<'EOF' || status=1
import csv, os, sys

committed, fresh, calibrated = sys.argv[1], sys.argv[2], sys.argv[3].split()
added = sys.argv[4] == "1"

def machine(name):
    """True for the CSVs whose numbers depend on this machine's calibration."""
    stem = name[: -len(".csv")]
    return stem == "machine-jobs" or any(stem == e or stem.startswith(e + "-") for e in calibrated)

def wall(column):
    return column.endswith("wall_s") or column in ("wall_saved", "peak_rss_bytes")

def rows(path):
    with open(path, newline="") as f:
        return list(csv.reader(f))

files = sorted(
    f for d in (committed, fresh) if os.path.isdir(d) for f in os.listdir(d) if f.endswith(".csv")
)
bad = 0
for name in sorted(set(files)):
    if machine(name):
        print(f"SKIPPED  {name}: depends on this machine's calibration")
        continue
    a_path, b_path = os.path.join(committed, name), os.path.join(fresh, name)
    if added and not os.path.exists(a_path):
        print(f"ADDED    {name}")
        continue
    if not os.path.exists(a_path) or not os.path.exists(b_path):
        bad += 1
        print(f"DIFFERS  {name}: only in {'results/' if os.path.exists(a_path) else 'the new run'}")
        continue
    a, b = rows(a_path), rows(b_path)
    (ha, *ra), (hb, *rb) = a, b
    problems = []
    if ha != hb and not (added and set(ha) <= set(hb)):
        problems.append(
            f"columns only in results/: {sorted(set(ha) - set(hb))}, only new: {sorted(set(hb) - set(ha))}"
        )
    mode_a = ha.index("mode") if "mode" in ha else None
    mode_b = hb.index("mode") if "mode" in hb else None
    columns = [c for c in ha if c in hb and not wall(c)]
    if added and mode_a is not None:
        # Rows by their parameters (each with its place among rows of the same ones).
        keys = [c for c in ha[: mode_a + 1] if c in hb]
        def keyed(header, table):
            seen, out = {}, {}
            for row in table:
                k = tuple(row[header.index(c)] for c in keys)
                seen[k] = seen.get(k, 0) + 1
                out[k + (seen[k],)] = row
            return out
        ka, kb = keyed(ha, ra), keyed(hb, rb)
        missing = [k for k in ka if k not in kb]
        if missing:
            problems.append(f"{len(missing)} rows of results/ not run, e.g. {missing[0]}")
        pairs = [(ka[k], kb[k]) for k in ka if k in kb]
        new_rows = len(kb) - len(pairs)
    else:
        if len(ra) != len(rb):
            problems.append(f"{len(ra)} rows in results/, {len(rb)} new")
        pairs = list(zip(ra, rb))
        new_rows = 0
    differing = {}
    for i, (x, y) in enumerate(pairs):
        if (mode_a is not None and x[mode_a] == "live") or (mode_b is not None and y[mode_b] == "live"):
            continue
        for c in columns:
            if x[ha.index(c)] != y[hb.index(c)]:
                differing.setdefault(c, i + 2)
    if differing:
        problems.append(
            "columns differ: " + ", ".join(f"{c} (first at line {l})" for c, l in differing.items())
        )
    if problems:
        bad += 1
        print(f"DIFFERS  {name}: {'; '.join(problems)}")
    else:
        extra = f" ({new_rows} rows added)" if new_rows else ""
        print(f"OK       {name}{extra}")
sys.exit(1 if bad else 0)
EOF
  fi
fi
end=$(date +%s)
echo "identical.sh: builds $((built - start)) s, ${#selected[@]} configurations $((ran - built)) s$([ "$quick" = 1 ] && echo ", reproduce --quick and its comparison $((end - ran)) s"); $((end - start)) s in all" >&2
exit "$status"
