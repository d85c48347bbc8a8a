#!/usr/bin/env bash
# The review queue's measurement of docs/quality.md (issue 19): on synthetic
# corpora with an exact reference, are the frames whose labels are worst near
# the top of review.json? The score's weights are chosen on seed 1 (both noise
# profiles; CHOOSE=1 prints the weights a coordinate search finds there, which
# are then written into src/pipeline/review.cpp by hand) and reported on seeds 2
# and 4 (kinect noise) and seeds 3 and 5 (gaussian noise), which they were not
# chosen on; and on seeds 6 (kinect) and 7 (gaussian), two fresh corpora added on 2026-12-24 and looked at
# once, with the rules fixed (docs/quality.md says which corpus was seen how often).
#   bash scripts/review-quality.sh [WORK_DIR]   (default /tmp/gtbuild-review; GTBUILD=, THREADS=, SEQUENCES=,
#                                                CHOOSE=1, CHOOSE_SEQUENCES=)
# Corpora already generated in WORK_DIR are reused; builds are redone.
set -euo pipefail
cd "$(dirname "$0")/.."
W=${1:-/tmp/gtbuild-review}
BIN=${GTBUILD:-build/gtbuild}
T="--threads ${THREADS:-2}"
S=${SEQUENCES:-40}
mkdir -p "$W"

synth() {  # NAME SYNTH-OPTIONS...
  local name=$1
  shift
  [ -f "$W/$name/ref/corpus.json" ] || $BIN -q $T synth --out "$W/$name/data" --reference "$W/$name/ref" "$@"
}
build_eval() {  # CORPUS
  local out="$W/$1/out"
  rm -rf "$out"
  # Motion.Action=warn: a sequence flagged as moved is still labelled, scored and queued (camera_motion).
  $BIN -q $T build "$W/$1/data" --out "$out" --set Motion.Action=warn --set Output.Overlay=false \
    --set Output.Coco=false --set Output.Report=false
  $BIN -q $T eval --reference "$W/$1/ref" --labels "$out" --json "$out/eval.json" > /dev/null
}

synth choose1 --seed 1 --sequences "$S" --noise kinect
synth choose1g --seed 1 --sequences "$S" --noise gaussian
synth report2 --seed 2 --sequences "$S" --noise kinect
synth report3 --seed 3 --sequences "$S" --noise gaussian
# More report corpora (seed 2 kinect alone has ~6 bad frames: too few for a share to mean much).
synth report4 --seed 4 --sequences "$S" --noise kinect
synth report5 --seed 5 --sequences "$S" --noise gaussian
# Fresh report corpora (seeds 2 to 5 had been looked at twice when the score was changed again).
synth report6 --seed 6 --sequences "$S" --noise kinect
synth report7 --seed 7 --sequences "$S" --noise gaussian
for c in choose1 choose1g report2 report3 report4 report5 report6 report7; do build_eval "$c"; done
if [ "${CHOOSE:-0}" = 1 ]; then
  # The choice reads seed 1 only, with more of its sequences than the table's corpora (CHOOSE_SEQUENCES,
  # default 360: the first SEQUENCES of them are the table's seed-1 sequences), so that the weights
  # are not fitted to the few sequences where the bad frames of 120 lie.
  C=${CHOOSE_SEQUENCES:-360}
  synth "choose1-$C" --seed 1 --sequences "$C" --noise kinect
  synth "choose1g-$C" --seed 1 --sequences "$C" --noise gaussian
  for c in "choose1-$C" "choose1g-$C"; do build_eval "$c"; done
  python3 scripts/review-quality.py choose "$W/choose1-$C/out" "$W/choose1g-$C/out"
fi
python3 scripts/review-quality.py report "$W"/{choose1,choose1g,report2,report3,report4,report5,report6,report7}/out
