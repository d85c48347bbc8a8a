#!/usr/bin/env bash
# Choosing the defaults of issue 18 (docs/quality.md, "How the defaults were
# chosen"): one corpus only (seed 1, kinect noise, 40 sequences), one item at a
# time around the defaults, ranked by mean IoU. The defaults are then reported
# by scripts/quality.sh on corpora they were not chosen on (other seeds, the
# other noise profile, the real fixtures). Never choose on those.
#   bash scripts/quality-sweep.sh [WORK_DIR]   (default /tmp/gtbuild-quality; GTBUILD=, THREADS=, SEQUENCES=)
# A configuration whose eval.json exists in WORK_DIR/choose/choose1 is not
# rebuilt (FORCE=1 rebuilds all); about 2.5 min per configuration on 2 cores.
set -euo pipefail
cd "$(dirname "$0")/.."
W=${1:-/tmp/gtbuild-quality}/choose
BIN=${GTBUILD:-build/gtbuild}
T="--threads ${THREADS:-2}"
C=$W/choose1
mkdir -p "$W"
[ -f "$C/ref/corpus.json" ] ||
  $BIN -q $T synth --out "$C/data" --reference "$C/ref" --seed 1 --sequences "${SEQUENCES:-40}" --noise kinect

variant() {  # NAME BUILD-OPTIONS...
  local name=$1 out="$C/out-$1"
  shift
  if [ "${FORCE:-0}" != 1 ] && [ -f "$out/eval.json" ]; then return; fi
  rm -rf "$out"
  # Motion.Action=warn: a flagged sequence is still labelled and scored.
  $BIN -q $T build "$C/data" --out "$out" --set Motion.Action=warn --set Output.Overlay=false \
    --set Output.Coco=false --set Output.Report=false "$@"
  $BIN -q $T eval --reference "$C/ref" --labels "$out" --json "$out/eval.json" > /dev/null
}

# The colour refinement of the outline (Refine.*): off, trim only, then each
# item one step either side of the chosen value.
variant base --set Refine.Trim=false --set Refine.Extend=false
variant trim --set Refine.Extend=false
variant default
variant r1 --set Refine.Radius=1
variant r3 --set Refine.Radius=3
variant c6 --set Refine.ColourThreshold=6
variant c8 --set Refine.ColourThreshold=8
variant c12 --set Refine.ColourThreshold=12
variant c20 --set Refine.ColourThreshold=20
variant h015 --set Refine.ChromaThreshold=0.015
variant h06 --set Refine.ChromaThreshold=0.06
variant method-pixel --set Cluster.Method=pixel  # cluster voting against per-pixel (issue 18 item 6)
python3 scripts/quality-tables.py "$W"
