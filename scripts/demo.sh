#!/usr/bin/env bash
# The main job on the embedded default, on a fresh Debian 12 machine:
# install the dependencies, build gtbuild, synthesize a small corpus with exact
# reference labels, label it, evaluate the labels, say where the pictures are.
#   bash scripts/demo.sh            (DEMO_DIR=demo, DEMO_IMAGES=100)
set -euo pipefail
cd "$(dirname "$0")/.."
DEMO_DIR=${DEMO_DIR:-demo}
DEMO_IMAGES=${DEMO_IMAGES:-100}

bash scripts/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake --build build -j"$(nproc)" --target gtbuild

start=$(date +%s)
echo "== synthesize $DEMO_IMAGES images with objects into $DEMO_DIR/data (reference: $DEMO_DIR/reference)"
# The realistic sensor noise (the default; docs/noise.md): heavy tails, disparity steps, edge effects.
build/gtbuild synth --out "$DEMO_DIR/data" --reference "$DEMO_DIR/reference" --images "$DEMO_IMAGES" --seed 7 --noise kinect
echo "== label them with configs/default.json into $DEMO_DIR/out"
status=0
build/gtbuild build "$DEMO_DIR/data" --out "$DEMO_DIR/out" --config configs/default.json || status=$?
echo "== evaluate against the reference"
build/gtbuild eval --reference "$DEMO_DIR/reference" --labels "$DEMO_DIR/out" --json "$DEMO_DIR/out/quality.json" --worst 5 \
  | sed -n '1,32p'
echo
echo "done in $(( $(date +%s) - start )) s (exit status of the build: $status)"
echo "labels:    $DEMO_DIR/out/<sequence>/labels/<stem>.png (16-bit: 0 none, 1 background, k the object placed before frame k)"
echo "pictures:  $DEMO_DIR/out/<sequence>/overlay/<stem>.png, e.g. $(ls "$DEMO_DIR"/out/*/*/overlay/*.png 2>/dev/null | sed -n 3p)"
[ -f "$DEMO_DIR/out/report/index.html" ] && echo "report:    $DEMO_DIR/out/report/index.html (open it in a browser)"
echo "quality:   $DEMO_DIR/out/quality.json; statistics: $DEMO_DIR/out/dataset_stats.json"
exit $status
