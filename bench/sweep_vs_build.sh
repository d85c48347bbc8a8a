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
# Threads: GTBUILD_THREADS (default 2). Prints one Markdown table.
set -euo pipefail
dataset=${1:-/work/corpus/data}
gtbuild=${2:-build/gtbuild}
work=${3:-$(mktemp -d /tmp/gtbuild-sweep-bench-XXXXXX)}
modes=${4:-all labels}
threads=${GTBUILD_THREADS:-2}
grid=(--grid GT.DifferenceThreshold=0.005,0.010,0.020 --grid GT.MaxDist=1.4,2.0,3.0)
labels_only=(--set Output.Overlay=false --set Output.Clusters=false --set Output.Clouds=false
             --set Output.Meshes=false --set Output.Coco=false --set Output.Report=false)
mkdir -p "$work"

# run NAME CMD...: time CMD, print "wall cpu peak_mb"
run() {
  local name=$1
  shift
  rm -rf "${work:?}/$name"
  /usr/bin/time -v -o "$work/$name.time" "$@" >/dev/null 2>"$work/$name.log" || true
  awk -F': ' '
    /Elapsed \(wall clock\)/ { n = split($2, t, ":"); w = 0; for (i = 1; i <= n; i++) w = w * 60 + t[i] }
    /User time/ { u = $2 } /System time/ { s = $2 } /Maximum resident/ { m = $2 / 1024 }
    END { printf "%.1f %.1f %.0f\n", w, u + s, m }' "$work/$name.time"
}

echo "| run | wall [s] | CPU [s] | peak RSS [MB] | wall / build | CPU / build |"
echo "|---|---:|---:|---:|---:|---:|"
for mode in $modes; do
  if [ "$mode" = stats ]; then
    read -r w c m < <(run sweep-stats "$gtbuild" --threads "$threads" -q sweep "$dataset" --out "$work/sweep-stats" \
                      "${grid[@]}" --write stats)
    echo "| sweep 3x3 --write stats | $w | $c | $m | | |"
    continue
  fi
  extra=()
  [ "$mode" = labels ] && extra=("${labels_only[@]}")
  read -r bw bc bm < <(run "build-$mode" "$gtbuild" --threads "$threads" -q build "$dataset" --out "$work/build-$mode" \
                       --force "${extra[@]}")
  read -r sw sc sm < <(run "sweep-$mode" "$gtbuild" --threads "$threads" -q sweep "$dataset" --out "$work/sweep-$mode" \
                       "${grid[@]}" --write "$mode")
  echo "| build ($mode outputs) | $bw | $bc | $bm | 1.00 | 1.00 |"
  echo "| sweep 3x3 --write $mode | $sw | $sc | $sm | $(awk -v a="$sw" -v b="$bw" 'BEGIN{printf "%.2f", a/b}') |" \
       "$(awk -v a="$sc" -v b="$bc" 'BEGIN{printf "%.2f", a/b}') |"
  rm -rf "${work:?}/build-$mode" "${work:?}/sweep-$mode"
done
[ -z "${3:-}" ] && rm -rf "$work"
exit 0
