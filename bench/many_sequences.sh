#!/usr/bin/env bash
# Peak memory of a build over many small sequences (docs/performance.md "Memory").
#
#   bench/many_sequences.sh N [GTBUILD] [WORKDIR]
#
# Makes N sequences of two 16x12 depth frames (the fixture
# tests/data/bad/pcd/data/good), 1,000 per group directory, as hard links (one
# copy of the frames per group: ext4 allows 65,000 links per file), then runs
# one build with 2 threads, overlays and report off, and prints the peak
# resident set size and the wall time (GNU time). What is kept per sequence
# until the corpus-level files are written shows as the growth of the peak
# with N.
set -euo pipefail
cd "$(dirname "$0")/.."
n=${1:?usage: bench/many_sequences.sh N [GTBUILD] [WORKDIR]}
gtbuild=$(realpath "${2:-build/gtbuild}")
work=${3:-/tmp/gtbuild-many}
frames=tests/data/bad/pcd/data/good/depth

rm -rf "$work"
python3 - "$n" "$work" "$frames" <<'PY'
import os, shutil, sys
n, work, frames = int(sys.argv[1]), sys.argv[2], sys.argv[3]
for i in range(n):
    group = "g%03d" % (i // 1000)
    if i % 1000 == 0:  # one copy of the frames per group, outside the dataset tree
        os.makedirs(f"{work}/frames/{group}")
        for f in ("0000.png", "0001.png"):
            shutil.copy(f"{frames}/{f}", f"{work}/frames/{group}/{f}")
    depth = f"{work}/data/{group}/s{i:06d}/depth"
    os.makedirs(depth)
    for f in ("0000.png", "0001.png"):
        os.link(f"{work}/frames/{group}/{f}", f"{depth}/{f}")
PY

status=0
/usr/bin/time -v "$gtbuild" build "$work/data" --out "$work/out" --threads 2 -q --set Motion.Action=warn \
  --set GT.minConnectedComponentSize=4 --set Output.Overlay=false --set Output.Report=false \
  2>"$work/time.txt" || status=$?
peak_kb=$(grep 'Maximum resident set size' "$work/time.txt" | grep -o '[0-9]*$')
wall=$(grep 'Elapsed (wall clock)' "$work/time.txt" | awk '{print $NF}')
echo "sequences $n: peak RSS $((peak_kb / 1024)) MB, wall $wall, exit status $status"
