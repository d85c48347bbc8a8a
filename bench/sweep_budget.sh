#!/usr/bin/env bash
# Where a sweep's time goes against one build (issue 23, item 2): the work the
# points share (load, clustering up to the largest d_max, restrictions) and
# each point's own (label + write), from the sweep's summary.json and the
# build's dataset_stats.json, and what a point may take for the sweep to cost
# at most RATIO builds: (RATIO x build - shared) / points.
#
#   bench/sweep_budget.sh [DATASET] [GTBUILD] [RATIO]
#
# DATASET defaults to /work/corpus/data, GTBUILD to build/gtbuild, RATIO to 2.
# One thread (GTBUILD_THREADS to change), `--write labels` against a build with
# the labels outputs only, the grid of GTBUILD_GRID (default: τ = 8, 10, 14 mm
# × d_max = 1.8, 2.0, 2.5 m). Stage seconds are the programs' own (CPU-like on
# one thread). WORK: a fresh directory under /tmp, removed at the end.
set -euo pipefail
dataset=${1:-/work/corpus/data}
gtbuild=${2:-build/gtbuild}
ratio=${3:-2}
threads=${GTBUILD_THREADS:-1}
read -r -a grid <<<"${GTBUILD_GRID:---grid GT.DifferenceThreshold=0.008,0.010,0.014 --grid GT.MaxDist=1.8,2.0,2.5}"
work=$(mktemp -d /tmp/gtbuild-sweep-budget-XXXXXX)
trap 'rm -rf "$work"' EXIT
labels_only=(--set Output.Overlay=false --set Output.Clusters=false --set Output.Clouds=false
             --set Output.Meshes=false --set Output.Coco=false --set Output.Report=false)
"$gtbuild" --threads "$threads" -q build "$dataset" --out "$work/build" "${labels_only[@]}"
# A point that fails a sequence (e.g. the camera-motion check at a large τ) makes the sweep exit 1: still measured.
status=0
"$gtbuild" sweep "$dataset" --out "$work/sweep" --write labels --threads "$threads" -q "${grid[@]}" 2>"$work/sweep.log" ||
  status=$?
if [ "$status" -gt 1 ] || [ ! -f "$work/sweep/summary.json" ]; then
  cat "$work/sweep.log" >&2
  exit 1
fi
python3 - "$work/build/dataset_stats.json" "$work/sweep/summary.json" "$ratio" <<'EOF'
import json, sys
build = json.load(open(sys.argv[1]))["run"]["time_per_stage_seconds"]
summary = json.load(open(sys.argv[2]))
ratio = float(sys.argv[3])
shared = summary["shared_work"]
points = [p["seconds"] for p in summary["points"]]
b_shared = build["load"] + build["cluster"]
b_own = build["label"] + build["write"]
b_total = b_shared + b_own
s_shared = shared["load_seconds"] + shared["cluster_seconds"]
s_total = s_shared + sum(points)
budget = (ratio * b_total - s_shared) / len(points)
print("| | load [s] | clustering [s] | label + write, per point [s] | total [s] | / build |")
print("|---|---:|---:|---:|---:|---:|")
print(f"| build | {build['load']:.2f} | {build['cluster']:.2f} | {b_own:.2f} | {b_total:.2f} | 1.00 |")
print(f"| sweep, {len(points)} points | {shared['load_seconds']:.2f} | {shared['cluster_seconds']:.2f} | "
      f"{min(points):.2f}-{max(points):.2f} (mean {sum(points) / len(points):.2f}) | {s_total:.2f} | {s_total / b_total:.2f} |")
print()
print(f"shared work: sweep {s_shared:.2f} s against the build's {b_shared:.2f} s "
      f"(+{(s_shared - b_shared) / b_total:.2f} of a build); for {ratio:g}x a point may take "
      f"{budget:.3f} s, {100 * (1 - budget / (sum(points) / len(points))):.0f}% less than now")
failed = sum(1 for p in summary["points"] if p["sequences_failed"])
if failed:
    print(f"({failed} of {len(points)} points failed a sequence; summary.md says which and why)")
EOF
