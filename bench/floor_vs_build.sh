#!/usr/bin/env bash
# A one-core build against its I/O floor (issue 23, item 3), side by side in
# one run, for each dataset given:
#   build  gtbuild --threads 1 build DATASET (default configuration, every
#          default output), under /usr/bin/time: wall and CPU (user + system)
#   floor  bench_floor DATASET OUT: decode every input image as the build does
#          (depth, filtered/ or each raw/ burst frame, colour) and encode a
#          label PNG and an overlay PNG per frame, nothing else (one thread;
#          its timed sections only)
#
#   bench/floor_vs_build.sh [GTBUILD] [BENCH_FLOOR] DATASET...
#
# GTBUILD defaults to build/gtbuild, BENCH_FLOOR to build/bench/bench_floor.
# GTBUILD_REPEAT (default 1): build and floor alternate that many times per
# dataset; the table gives each one's fastest run (wall and CPU minimum).
# GTBUILD_BUILD_ARGS: more arguments of the build (e.g. "--set Cluster.Method=pixel").
# WORK: a fresh directory under /tmp, removed at the end. Prints one Markdown table.
set -euo pipefail
gtbuild=${1:-build/gtbuild}
floor=${2:-build/bench/bench_floor}
shift 2 || true
[ $# -ge 1 ] || { echo "usage: $0 [GTBUILD] [BENCH_FLOOR] DATASET..." >&2; exit 2; }
repeat=${GTBUILD_REPEAT:-1}
read -r -a build_args <<<"${GTBUILD_BUILD_ARGS:-}"
work=$(mktemp -d /tmp/gtbuild-floor-bench-XXXXXX)
trap 'rm -rf "$work"' EXIT

echo "| dataset | frames | images decoded | build wall [s] | build CPU [s] | floor wall [s] | floor CPU [s] | build / floor, wall | build / floor, CPU |"
echo "|---|---:|---:|---:|---:|---:|---:|---:|---:|"
for dataset in "$@"; do
  : >"$work/build.runs"
  : >"$work/floor.runs"
  for ((i = 0; i < repeat; i++)); do
    rm -rf "$work/out"
    /usr/bin/time -f "%e %U %S" -o "$work/time" "$gtbuild" --threads 1 -q build "$dataset" --out "$work/out" \
      ${build_args[@]+"${build_args[@]}"} >/dev/null 2>"$work/build.log" || true
    awk '{ printf "%.2f %.2f\n", $1, $2 + $3 }' "$work/time" >>"$work/build.runs"
    "$floor" "$dataset" "$work/out" >"$work/floor.out"
    awk '{ for (i = 1; i < NF; i += 2) v[$i] = $(i + 1); printf "%.2f %.2f %d %d\n", v["wall_s"], v["cpu_s"], v["frames"], v["images_decoded"] }' \
      "$work/floor.out" >>"$work/floor.runs"
  done
  read -r bw bc < <(awk 'NR == 1 || $1 < w { w = $1 } NR == 1 || $2 < c { c = $2 } END { print w, c }' "$work/build.runs")
  read -r fw fc frames images < <(awk 'NR == 1 || $1 < w { w = $1 } NR == 1 || $2 < c { c = $2 } { f = $3; n = $4 } END { print w, c, f, n }' "$work/floor.runs")
  echo "| $dataset | $frames | $images | $bw | $bc | $fw | $fc |" \
       "$(awk -v a="$bw" -v b="$fw" 'BEGIN { printf "%.2f", a / b }') |" \
       "$(awk -v a="$bc" -v b="$fc" 'BEGIN { printf "%.2f", a / b }') |"
done
