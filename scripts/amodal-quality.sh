#!/usr/bin/env bash
# The tables of docs/quality.md, "Amodal masks" and "The figures of unseen-object
# segmentation papers": a fresh synthetic corpus (seed 11: no default was chosen
# on it), built with the default configuration (Motion.Action=warn, so that every
# sequence is built) and amodal masks, scored by gtbuild eval against the exact
# reference; beside it a baseline that takes each visible mask as the amodal one.
#
#   bash scripts/amodal-quality.sh [WORKDIR] [GTBUILD]     (defaults /tmp/gtbuild-amodal, build/gtbuild)
#
# Needs python3 with numpy and OpenCV (scripts/install-deps.sh) for the baseline
# masks and the tables. Prints the markdown tables on stdout.
set -euo pipefail
cd "$(dirname "$0")/.."
work=${1:-/tmp/gtbuild-amodal}
bin=${2:-build/gtbuild}
python=python3
[ -x /usr/bin/python3 ] && python=/usr/bin/python3
images=${IMAGES:-100}
seed=${SEED:-11}

rm -rf "$work"
mkdir -p "$work"
"$bin" --quiet synth --out "$work/data" --reference "$work/ref" --images "$images" --seed "$seed"
"$bin" --quiet build "$work/data" --out "$work/out" --set Output.AmodalMasks=true --set Motion.Action=warn \
  --set Output.Report=false --set Output.Overlay=false
"$bin" --quiet eval --reference "$work/ref" --labels "$work/out" --json "$work/eval.json" >"$work/eval.txt"
"$bin" --quiet eval --reference "$work/ref" --labels "$work/out" --boundary-map davis \
  --json "$work/eval-davis.json" >/dev/null

# Baseline: the same labels, each object's visible mask as its amodal mask.
"$python" - "$work/out" "$work/visible" <<'EOF'
import os, shutil, sys
import cv2
import numpy as np
out, vis = sys.argv[1], sys.argv[2]
for root, dirs, files in os.walk(out):
    dirs[:] = sorted(d for d in dirs if not d.startswith("."))
    if "stats.json" not in files:
        continue
    rel = os.path.relpath(root, out)
    shutil.copytree(os.path.join(root, "labels"), os.path.join(vis, rel, "labels"))
    for name in sorted(os.listdir(os.path.join(root, "labels"))):
        labels = cv2.imread(os.path.join(root, "labels", name), cv2.IMREAD_UNCHANGED)
        stem = os.path.splitext(name)[0]
        for l in np.unique(labels):
            if l >= 2:
                d = os.path.join(vis, rel, "amodal", stem)
                os.makedirs(d, exist_ok=True)
                cv2.imwrite(os.path.join(d, f"{l}.png"), ((labels == l) * 255).astype(np.uint8))
    dirs[:] = []
shutil.copy(os.path.join(out, "dataset_stats.json"), vis)
EOF
"$bin" --quiet eval --reference "$work/ref" --labels "$work/visible" --json "$work/eval-visible.json" >/dev/null

"$python" - "$work" "$images" "$seed" <<'EOF'
import json, sys
work, images, seed = sys.argv[1], sys.argv[2], sys.argv[3]
e = json.load(open(f"{work}/eval.json"))
v = json.load(open(f"{work}/eval-visible.json"))
d = json.load(open(f"{work}/eval-davis.json"))
def f(x, n=3):
    return "-" if x is None else f"{x:.{n}f}"
c = e["corpus"]["summary"]
print(f"Corpus: `gtbuild synth --images {images} --seed {seed}`: {e['sequences_evaluated']} sequences, "
      f"{c['frames']} frames, {c['instances']} object instances; mean (visible) IoU {f(c['mean_iou'], 4)}, "
      f"{c['missed']} instances missed.\n")
a, b = e["amodal"], v["amodal"]
print("| amodal masks | instances | mean amodal IoU | occluded instances | their mean amodal IoU | mean error of the occluded share |")
print("|---|---:|---:|---:|---:|---:|")
for name, x in (("gtbuild (visible ∪ extent ∩ later objects)", a), ("baseline: the visible mask", b)):
    print(f"| {name} | {x['instances']} | {f(x['mean_amodal_iou'])} | {x['occluded_instances']} | "
          f"{f(x['mean_amodal_iou_occluded'])} | {f(x['mean_occlusion_error'])} |")
print()
print("| true occluded share | instances | gtbuild: amodal IoU | baseline: amodal IoU | visible IoU |")
print("|---|---:|---:|---:|---:|")
for k in a["by_true_occlusion"]:
    x, y = a["by_true_occlusion"][k], b["by_true_occlusion"][k]
    print(f"| {k} | {x['instances']} | {f(x['mean_amodal_iou'])} | {f(y['mean_amodal_iou'])} | {f(x['mean_visible_iou'])} |")
print()
print("| age (frames since placed) | instances | gtbuild: amodal IoU | baseline: amodal IoU | visible IoU |")
print("|---|---:|---:|---:|---:|")
for k in a["by_age_frames"]:
    x, y = a["by_age_frames"][k], b["by_age_frames"][k]
    print(f"| {k} | {x['instances']} | {f(x['mean_amodal_iou'])} | {f(y['mean_amodal_iou'])} | {f(x['mean_visible_iou'])} |")
print()
print("| boundary map | frames | overlap P | overlap R | overlap F | boundary P | boundary R | boundary F | F > 0.75 (mean over frames) | detected / reference objects |")
print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
for name, x in (("contour (UOIS-Net)", e["segmentation"]), ("davis (UCN)", d["segmentation"])):
    print(f"| {name} | {x['frames']} | {f(x['overlap_precision'])} | {f(x['overlap_recall'])} | {f(x['overlap_f'])} | "
          f"{f(x['boundary_precision'])} | {f(x['boundary_recall'])} | {f(x['boundary_f'])} | {f(x['detected_share'])} | "
          f"{x['detected_objects']} / {x['reference_objects']} |")
EOF
