#!/usr/bin/env bash
# The measurements of docs/quality.md (issue 18): the defaults are chosen on
# one corpus (seed 1, scripts/quality-sweep.sh) and reported here on corpora
# they were not chosen on: seed 2 with the realistic kinect noise (84
# sequences; KINECT_SEQUENCES=), seed 3 with the gaussian noise of the
# generator before issue 18 (40; GAUSSIAN_SEQUENCES=), and the real fixtures.
# About 7 minutes on the 2-core VM (385 s at load 6-8, 2026-12-20; vccs is left
# out: 3x slower than the other methods, docs/quality.md). FULL=0: default,
# report's rule, pixel and no colour step only.
#   bash scripts/quality.sh [WORK_DIR]      (default /tmp/gtbuild-quality; GTBUILD=, THREADS=)
# Corpora already generated in WORK_DIR are reused; builds are redone.
set -euo pipefail
cd "$(dirname "$0")/.."
W=${1:-/tmp/gtbuild-quality}
BIN=${GTBUILD:-build/gtbuild}
T="--threads ${THREADS:-2}"
mkdir -p "$W"

synth() {  # NAME SYNTH-OPTIONS...
  local name=$1
  shift
  [ -f "$W/$name/ref/corpus.json" ] || $BIN -q $T synth --out "$W/$name/data" --reference "$W/$name/ref" "$@"
}
build_eval() {  # CORPUS NAME BUILD-OPTIONS...
  local corpus=$1 name=$2
  shift 2
  local out="$W/$corpus/out-$name"
  rm -rf "$out"
  # Motion.Action=warn: a sequence flagged as moved is still labelled and scored (the tables count the flags).
  $BIN -q $T build "$W/$corpus/data" --out "$out" --set Motion.Action=warn --set Output.Overlay=false \
    --set Output.Coco=false --set Output.Report=false "$@"
  $BIN -q $T eval --reference "$W/$corpus/ref" --labels "$out" --json "$out/eval.json" > /dev/null
}

synth fresh2 --seed 2 --sequences "${KINECT_SEQUENCES:-84}" --noise kinect
synth gauss3 --seed 3 --sequences "${GAUSSIAN_SEQUENCES:-40}" --noise gaussian
for c in fresh2 gauss3; do
  build_eval "$c" default  # multimodal clusters
  build_eval "$c" report-rule --set GT.LabelMemory=false
  build_eval "$c" method-pixel --set Cluster.Method=pixel
  build_eval "$c" no-refine --set Refine.Trim=false --set Refine.Extend=false
done
if [ "${FULL:-1}" = 1 ]; then
  build_eval fresh2 arp3d-tr4 --config configs/arp3d-tr4.json
  build_eval fresh2 method-planar --set Cluster.Method=planar
fi
python3 scripts/quality-tables.py "$W"

# The real fixtures.
echo
echo "### kinect-static-pairs, frame 0001 (defaults, Motion.Action=ignore)"
echo
rm -rf "$W/static-pairs"
$BIN -q $T build tests/data/kinect-static-pairs --out "$W/static-pairs" --set Motion.Action=ignore \
  --set Output.Overlay=false --set Output.Coco=false --set Output.Report=false
"${NOISE_STATS:-build/tools/noise_stats}" --labels "$W/static-pairs" tests/data/kinect-static-pairs/*/
echo
echo "### kinect-moved (defaults)"
rm -rf "$W/moved"
$BIN -q $T build tests/data/kinect-moved --out "$W/moved" 2>&1 | sed 's/^/    /' || true
