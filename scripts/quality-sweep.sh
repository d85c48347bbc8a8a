#!/usr/bin/env bash
# Choosing the defaults of issue 18 (docs/quality.md, "How the defaults were
# chosen"): a sweep of the label-memory and noise items on ONE corpus (seed 1,
# kinect noise), ranked by mean IoU. The defaults are then reported by
# scripts/quality.sh on corpora they were not chosen on (other seeds, the
# other noise profile, the real fixtures).
#   bash scripts/quality-sweep.sh [WORK_DIR]   (default /tmp/gtbuild-quality; GTBUILD=, THREADS=, SEQUENCES=)
set -euo pipefail
cd "$(dirname "$0")/.."
W=${1:-/tmp/gtbuild-quality}
BIN=${GTBUILD:-build/gtbuild}
T="--threads ${THREADS:-2}"
N=${SEQUENCES:-40}
mkdir -p "$W"
[ -f "$W/choose1/ref/corpus.json" ] ||
  $BIN -q $T synth --out "$W/choose1/data" --reference "$W/choose1/ref" --seed 1 --sequences "$N" --noise kinect
rm -rf "$W/choose1/sweep"
# Motion.Action=warn: a flagged sequence is still labelled and scored.
$BIN -q $T sweep "$W/choose1/data" --out "$W/choose1/sweep" --reference "$W/choose1/ref" --write stats \
  --set Motion.Action=warn \
  --grid GT.MinDisturbedArea=5,10,20 --grid Noise.SignificantSigmas=3,4,6 --grid GT.GrowThreshold=0,0.004 || true
cat "$W/choose1/sweep/summary.md"
