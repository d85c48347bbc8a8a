#!/usr/bin/env python3
"""Where the object just placed loses its pixels (docs/quality.md, issue 18).

    python3 scripts/outline-loss.py CORPUS OUT_NAME [MAX_DIST]

CORPUS/data, CORPUS/ref (gtbuild synth --out CORPUS/data --reference CORPUS/ref)
and CORPUS/out-OUT_NAME (a gtbuild build of it). For the object placed in each
frame: its false negatives and false positives by their distance to the
reference outline (1 = the outline pixel, up to 4 = farther) and by the
depth change at the pixel (decrease below one disparity step q, below tau =
10 mm, beyond, undefined); then, in a band of 2 px around the outline, the
colour change between frames k-1 and k (max over r, g, b) of the true and
false positives and negatives. Needs numpy and OpenCV (python3-numpy,
python3-opencv, scripts/install-deps.sh).
"""
import glob
import json
import os
import sys

import cv2
import numpy as np


def load_depth(seq_dir, stem):
    if os.path.isdir(f"{seq_dir}/filtered"):
        return cv2.imread(f"{seq_dir}/filtered/{stem}.png", cv2.IMREAD_UNCHANGED).astype(np.float32) / 1000
    files = sorted(glob.glob(f"{seq_dir}/raw/{stem}/*.png"))  # a burst: the mean of the defined samples
    a = np.stack([cv2.imread(f, cv2.IMREAD_UNCHANGED).astype(np.float32) / 1000 for f in files])
    n = (a > 0).sum(0)
    return np.where(n >= max(1, len(files) // 2), a.sum(0) / np.maximum(n, 1), 0).astype(np.float32)


def load_rgb(seq_dir, stem):
    for ext in ("png", "jpg"):
        f = f"{seq_dir}/rgb/{stem}.{ext}"
        if os.path.exists(f):
            return cv2.imread(f).astype(np.float32)
    return None


def main():
    if len(sys.argv) not in (3, 4):
        sys.exit(__doc__)
    root, name = sys.argv[1], sys.argv[2]
    max_dist = float(sys.argv[3]) if len(sys.argv) == 4 else 2.0
    ref, data, out = f"{root}/ref", f"{root}/data", f"{root}/out-{name}"
    fn, fp, colour = {}, {}, {}
    total = 0
    for oj in sorted(glob.glob(f"{ref}/*/*/objects.json")):
        seq = os.path.dirname(oj)[len(ref) + 1:]
        for o in json.load(open(oj))["objects"]:
            stem, label = o["placed_in"], o["label"]
            k = int(stem)
            r = cv2.imread(f"{ref}/{seq}/{stem}.png", cv2.IMREAD_UNCHANGED)
            s = cv2.imread(f"{out}/{seq}/labels/{stem}.png", cv2.IMREAD_UNCHANGED)
            if s is None:
                continue
            true_depth = cv2.imread(f"{ref}/{seq}/depth/{stem}.png", cv2.IMREAD_UNCHANGED)
            if true_depth is not None:  # the evaluation's d_max (docs/evaluation.md)
                r = np.where(true_depth.astype(np.float32) / 1000 > max_dist, 0, r)
            d1, d0 = load_depth(f"{data}/{seq}", stem), load_depth(f"{data}/{seq}", f"{k - 1:04d}")
            obj = (r == label).astype(np.uint8)
            total += int(obj.sum())
            inside = cv2.distanceTransform(obj, cv2.DIST_L1, 3)
            outside = cv2.distanceTransform(1 - obj, cv2.DIST_L1, 3)
            both = (d0 > 0) & (d1 > 0)
            z = np.where(d1 > 0, d1, d0)
            q = 2.85e-3 * z * z
            dec = d0 - d1
            cls = np.where(~both, "undefined", np.where(dec < q, "< q", np.where(dec < 0.010, "< tau", "> tau")))
            lab = s == label
            for mask, acc, dist in ((obj.astype(bool) & ~lab, fn, inside), (~obj.astype(bool) & lab & (r != 0), fp, outside)):
                ys, xs = np.nonzero(mask)
                for y, x in zip(ys, xs):
                    key = (int(min(dist[y, x], 4)), str(cls[y, x]))
                    acc[key] = acc.get(key, 0) + 1
            c0, c1 = load_rgb(f"{data}/{seq}", f"{k - 1:04d}"), load_rgb(f"{data}/{seq}", stem)
            if c0 is None or c1 is None:
                continue
            change = np.abs(c1 - c0).max(2)
            kernel = np.ones((5, 5), np.uint8)
            band = (cv2.dilate(obj, kernel) & (1 - cv2.erode(obj, kernel))).astype(bool) & (r != 0)
            o = obj.astype(bool)
            for key, m in (("true positive", band & o & lab), ("false negative", band & o & ~lab),
                           ("false positive", band & ~o & lab), ("true negative", band & ~o & ~lab)):
                colour.setdefault(key, []).append(change[m])
    print(f"object just placed: {total} reference pixels within d_max {max_dist} m")
    for title, acc in (("false negatives", fn), ("false positives", fp)):
        n = sum(acc.values())
        print(f"\n{title}: {n} ({100 * n / max(total, 1):.2f}% of the object's pixels); by ring (1 = outline) and depth change:")
        for key, cnt in sorted(acc.items(), key=lambda kv: -kv[1])[:10]:
            print(f"  ring {key[0]}, depth change {key[1]:9s} {cnt:8d}  {100 * cnt / max(total, 1):.2f}%")
    if colour:
        print("\ncolour change max|d rgb| in the 2 px band around the outline (levels):")
        for key, parts in colour.items():
            v = np.concatenate(parts)
            p = np.percentile(v, [10, 50, 90]) if len(v) else [0, 0, 0]
            print(f"  {key:15s} {len(v):8d} px  p10/p50/p90 {p[0]:.0f}/{p[1]:.0f}/{p[2]:.0f}  changed by > 12: {100 * float((v > 12).mean()) if len(v) else 0:.1f}%")


if __name__ == "__main__":
    main()
