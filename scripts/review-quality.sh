#!/usr/bin/env bash
# The review queue's measurement of docs/quality.md (issue 19): on synthetic
# corpora with an exact reference, are the frames whose labels are worst near
# the top of review.json? The score's weights are chosen on seed 1 only (CHOOSE=1
# prints the weights a coordinate search finds on 1200 kinect-noise and 360
# gaussian-noise sequences of seed 1, which are then written into
# src/pipeline/review.cpp by hand) and reported on seeds 2 to 13, which they were
# not chosen on: seeds 2, 4, 6 (kinect) and 3, 5, 7 (gaussian), looked at while
# the rules were made; seeds 8, 9 (SEQUENCES each) and 10, 11 (FRESH_SEQUENCES
# each), looked at once with the rules fixed and then while the straddle rule was made; seeds 12 and 13
# (FRESH_SEQUENCES each), fresh, looked at once with the rules fixed (docs/quality.md says which corpus was
# seen how often).
#   bash scripts/review-quality.sh [WORK_DIR]   (default /tmp/gtbuild-review; GTBUILD=, THREADS=, SEQUENCES=,
#                                                FRESH_SEQUENCES=, CHOOSE=1, CHOOSE_SEQUENCES=,
#                                                CHOOSE_SEQUENCES_GAUSSIAN=, STABILITY=1 with CHOOSE=1)
# Corpora already generated in WORK_DIR are reused; builds are redone.
set -euo pipefail
cd "$(dirname "$0")/.."
W=${1:-/tmp/gtbuild-review}
BIN=${GTBUILD:-build/gtbuild}
T="--threads ${THREADS:-2}"
S=${SEQUENCES:-40}
F=${FRESH_SEQUENCES:-$((2 * S))}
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
# Fresh report corpora again (seeds 2 to 7 had been looked at while the weights were chosen again on 2026-12-24).
synth report8 --seed 8 --sequences "$S" --noise kinect
synth report9 --seed 9 --sequences "$S" --noise gaussian
synth report10 --seed 10 --sequences "$F" --noise kinect
synth report11 --seed 11 --sequences "$F" --noise gaussian
# Fresh report corpora again (seeds 2 to 11 had been looked at while the straddle rule was made, 2026-12-24).
synth report12 --seed 12 --sequences "$F" --noise kinect
synth report13 --seed 13 --sequences "$F" --noise gaussian
REPORTS="report2 report3 report4 report5 report6 report7 report8 report9 report10 report11 report12 report13"
for c in choose1 choose1g $REPORTS; do build_eval "$c"; done
if [ "${CHOOSE:-0}" = 1 ]; then
  # The choice reads seed 1 only, with more of its sequences than the table's corpora (CHOOSE_SEQUENCES,
  # default 1200 with kinect noise, CHOOSE_SEQUENCES_GAUSSIAN, default 360, with gaussian noise: the first
  # SEQUENCES of each are the table's seed-1 sequences), so that the weights are not fitted to the few
  # sequences where the bad frames of 120 lie.
  C=${CHOOSE_SEQUENCES:-1200}
  G=${CHOOSE_SEQUENCES_GAUSSIAN:-360}
  synth "choose1-$C" --seed 1 --sequences "$C" --noise kinect
  synth "choose1g-$G" --seed 1 --sequences "$G" --noise gaussian
  for c in "choose1-$C" "choose1g-$G"; do build_eval "$c"; done
  python3 scripts/review-quality.py choose "$W/choose1-$C/out" "$W/choose1g-$G/out"
  if [ "${STABILITY:-0}" = 1 ]; then
    # A signal tried and left (docs/quality.md): the same build at tau 7 and 14 mm (a sweep: the clustering
    # shared), each measured against the build; does a frame whose labels move with tau need a look?
    for c in "choose1-$C" "choose1g-$G"; do
      rm -rf "$W/$c/shadow"
      $BIN -q $T sweep "$W/$c/data" --out "$W/$c/shadow" --write labels --set Motion.Action=warn \
        --grid GT.DifferenceThreshold=0.007,0.014
      for t in 0.007 0.014; do
        $BIN -q $T eval --reference "$W/$c/out" --labels "$W/$c/shadow/tau=$t" --json "$W/$c/shadow/eval-$t.json" >/dev/null
      done
    done
    python3 scripts/review-quality.py stability "$W/choose1-$C/out" "$W/choose1g-$G/out"
  fi
fi
outs=()
for c in choose1 choose1g $REPORTS; do outs+=("$W/$c/out"); done
python3 scripts/review-quality.py report "${outs[@]}"
# The same corpora had the program this round's rules with the weights before it (commit c3d3719, chosen
# for the rules before the straddle): how much of the change is the rules, how much the weights.
BEFORE='{"no_object": 0.25, "missing_earlier": 4.0, "earlier_doubtful": 8.0, "split": 8.0, "border": 0.1,
  "disturbance": 4.0, "bump": 0.25, "camera_motion": 1.0, "dropped_max_dist": 0.25, "dropped_size": 0.25,
  "dropped_significance": 0.1, "vote": 0.25, "lost_pixels": 1.0, "stale_edit": 1.0, "unassigned": 2.0,
  "near_max_dist": 2.0, "earlier_shrunk": 2.0}'
python3 scripts/review-quality.py rescore "$BEFORE" "${outs[@]}"
# And both without the reference objects under n_cc = 30 px (a fragment the size filter must drop):
python3 scripts/review-quality.py report --min-ref-px 30 "${outs[@]}" | sed -n '1,/^$/p'
python3 scripts/review-quality.py rescore --min-ref-px 30 "$BEFORE" "${outs[@]}"
