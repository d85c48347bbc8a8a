#!/usr/bin/env bash
# The 3 x 3 τ_GT x d_max sweep of a corpus against one build of it, side by
# side in one run, each under /usr/bin/time -v (wall, CPU, peak memory).
#
#   bench/sweep_vs_build.sh [DATASET] [GTBUILD] [WORK] [MODES]
#
# DATASET defaults to /work/corpus/data (the synthetic 424-image corpus),
# GTBUILD to build/gtbuild, WORK to a fresh directory under /tmp (removed at
# the end), MODES to "all labels":
#   all     gtbuild build (default outputs)            vs  gtbuild sweep --write all
#   labels  gtbuild build with Output.* = false        vs  gtbuild sweep --write labels
#   stats   (sweep only)                                   gtbuild sweep --write stats
# Threads: GTBUILD_THREADS (default 2). Repetitions: GTBUILD_REPEAT (default
# 1): the build and the sweep run alternately that many times and the table
# gives each one's fastest run (wall and CPU minimum, peak RSS maximum), which
# on a shared VM is the least disturbed figure. Prints one Markdown table,
# with the number of points that failed a sequence (the sweep's summary.json).
set -euo pipefail
dataset=${1:-/work/corpus/data}
gtbuild=${2:-build/gtbuild}
work=${3:-$(mktemp -d /tmp/gtbuild-sweep-bench-XXXXXX)}
modes=${4:-all labels}
threads=${GTBUILD_THREADS:-2}
repeat=${GTBUILD_REPEAT:-1}
# GTBUILD_GRID: the --grid arguments (default: τ = 5, 10, 20 mm × d_max = 1.4, 2, 3 m).
read -r -a grid <<<"${GTBUILD_GRID:---grid GT.DifferenceThreshold=0.005,0.010,0.020 --grid GT.MaxDist=1.4,2.0,3.0}"
labels_only=(--set Output.Overlay=false --set Output.Clusters=false --set Output.Clouds=false
             --set Output.Meshes=false --set Output.Coco=false --set Output.Report=false)
mkdir -p "$work"

# once NAME CMD...: time CMD, print "wall cpu peak_mb"
once() {
  local name=$1
  shift
  rm -rf "${work:?}/$name"
  /usr/bin/time -v -o "$work/$name.time" "$@" >/dev/null 2>"$work/$name.log" || true
  awk -F': ' '
    /Elapsed \(wall clock\)/ { n = split($2, t, ":"); w = 0; for (i = 1; i <= n; i++) w = w * 60 + t[i] }
    /User time/ { u = $2 } /System time/ { s = $2 } /Maximum resident/ { m = $2 / 1024 }
    END { printf "%.1f %.1f %.0f\n", w, u + s, m }' "$work/$name.time"
}

# best NAME: the fastest of the runs recorded for NAME
best() { awk 'NR == 1 || $1 < w { w = $1 } NR == 1 || $2 < c { c = $2 } $3 > m { m = $3 } END { print w, c, m }' "$work/$1.runs"; }

# run NAME CMD...: once, appended to NAME's runs
run() {
  local name=$1
  once "$@" >>"$work/$name.runs"
}

echo "| run | wall [s] | CPU [s] | peak RSS [MB] | wall / build | CPU / build |"
echo "|---|---:|---:|---:|---:|---:|"
for mode in $modes; do
  extra=()
  [ "$mode" = labels ] && extra=("${labels_only[@]}")
  rm -f "$work/build-$mode.runs" "$work/sweep-$mode.runs"
  for ((i = 0; i < repeat; i++)); do
    if [ "$mode" != stats ]; then
      run "build-$mode" "$gtbuild" --threads "$threads" -q build "$dataset" --out "$work/build-$mode" --force "${extra[@]}"
    fi
    run "sweep-$mode" "$gtbuild" --threads "$threads" -q sweep "$dataset" --out "$work/sweep-$mode" "${grid[@]}" \
      --write "$mode"
  done
  read -r sw sc sm < <(best "sweep-$mode")
  # How many points failed a sequence (summary.json of the last sweep run).
  failing=$(python3 -c 'import json, sys
p = json.load(open(sys.argv[1]))["points"]
print("%d of %d points failed a sequence" % (sum(1 for x in p if x["sequences_failed"] > 0), len(p)))' \
    "$work/sweep-$mode/summary.json" 2>/dev/null || echo "no summary")
  if [ "$mode" = stats ]; then
    echo "| sweep 3x3 --write stats ($failing) | $sw | $sc | $sm | | |"
  else
    read -r bw bc bm < <(best "build-$mode")
    echo "| build ($mode outputs) | $bw | $bc | $bm | 1.00 | 1.00 |"
    echo "| sweep 3x3 --write $mode ($failing) | $sw | $sc | $sm | $(awk -v a="$sw" -v b="$bw" 'BEGIN{printf "%.2f", a/b}') |" \
         "$(awk -v a="$sc" -v b="$bc" 'BEGIN{printf "%.2f", a/b}') |"
  fi
  rm -rf "${work:?}/build-$mode" "${work:?}/sweep-$mode"
done
[ -z "${3:-}" ] && rm -rf "$work"
exit 0
