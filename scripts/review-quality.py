#!/usr/bin/env python3
"""The review queue's measurement (issue 19, docs/quality.md, docs/review.md).

A build's review.json ranks frames to check; `gtbuild eval --json` gives each
frame's mean object IoU against the exact reference. The queue is good when
the frames whose labels are worst are near its top: of the frames with a mean
object IoU < 0.8 ("bad"), the share among the first N entries, N = 10% of the
corpus's frames.

  python3 scripts/review-quality.py report OUT [OUT...]   the program's own ranking, one table row per OUT
  python3 scripts/review-quality.py choose OUT [OUT...]   choose the weights on OUT (seed 1 only): a coordinate
                                                          search over the reasons' weights, by the bad frames
                                                          among the first N of each OUT

OUT is a build output with review.json and eval.json (scripts/review-quality.sh).
"""
import json
import math
import sys
from collections import Counter

BAD = 0.8
SHARE = 0.10


def load(out):
    with open(f"{out}/review.json") as f:
        review = json.load(f)
    with open(f"{out}/eval.json") as f:
        ev = json.load(f)
    iou = {}
    for s in ev["sequences"]:
        if s.get("status") != "evaluated":
            continue
        for fr in s["frame_results"]:
            m = fr["summary"].get("mean_iou")
            if m is not None:
                iou[(s["sequence"], fr["stem"])] = m
    return review, iou


def recall(order, bad, n):
    top = set(order[:n])
    return sum(1 for b in bad if b in top) / len(bad) if bad else float("nan")


def report(outs):
    print("| corpus | frames | N (10%) | queue entries | frames with mean object IoU < 0.8 | of them in the first N |"
          " of them in the queue | mean IoU of the first N | mean IoU of the other frames |")
    print("|---|---|---|---|---|---|---|---|---|")
    for out in outs:
        review, iou = load(out)
        frames = review["frames"]
        n = max(1, round(SHARE * frames))
        order = [(e["sequence"], e["frame"]) for e in review["queue"]]
        bad = [k for k, v in iou.items() if v < BAD]
        top = set(order[:n])
        inq = set(order)
        a = [iou[k] for k in top if k in iou]
        b = [v for k, v in iou.items() if k not in top]
        hit = sum(1 for k in bad if k in top)
        print(f"| {out} | {frames} | {n} | {len(order)} | {len(bad)} | {hit} ({100 * hit / max(1, len(bad)):.1f}%) |"
              f" {sum(1 for k in bad if k in inq)} | {sum(a) / max(1, len(a)):.3f} | {sum(b) / max(1, len(b)):.3f} |")
    # What the bad frames are flagged for, and the bad frames missed by the first N (for the record).
    for out in outs:
        review, iou = load(out)
        n = max(1, round(SHARE * review["frames"]))
        rank = {(e["sequence"], e["frame"]): i for i, e in enumerate(review["queue"])}
        reasons = {(e["sequence"], e["frame"]): [r["reason"] for r in e["reasons"]] for e in review["queue"]}
        missed = sorted((v, k) for k, v in iou.items() if v < BAD and rank.get(k, 10**9) >= n)
        print(f"\n{out}: bad frames outside the first {n}:")
        for v, k in missed:
            print(f"  {k[0]} {k[1]} IoU {v:.3f} rank {rank.get(k, '-')} reasons {reasons.get(k, [])}")
        c = Counter(r for k, v in iou.items() if v < BAD for r in reasons.get(k, []))
        print("  reasons of the bad frames:", dict(sorted(c.items())))


def choose(outs):
    data = []
    for out in outs:
        review, iou = load(out)
        n = max(1, round(SHARE * review["frames"]))
        entries = [((e["sequence"], e["frame"]), {r["reason"]: r["severity"] for r in e["reasons"]})
                   for e in review["queue"]]
        bad = [k for k, v in iou.items() if v < BAD]
        data.append((entries, iou, bad, n))
        codes = list(review["score"]["weights"].keys())
        w = dict(review["score"]["weights"])

    def score(weights):
        hits, worst = 0, 0.0
        for entries, iou, bad, n in data:
            ranked = sorted(entries, key=lambda e: (-sum(weights[c] * s for c, s in e[1].items()), e[0]))
            top = [k for k, _ in ranked[:n]]
            hits += sum(1 for b in bad if b in set(top))
            worst += sum(iou.get(k, 1.0) for k in top) / max(1, len(top))
        # The bad frames in the first N, then the mean IoU of the first N (lower is better) to break ties.
        return hits, -worst

    best = score(w)
    print(f"start: {best[0]} of {sum(len(d[2]) for d in data)} bad frames in the first N")
    grid = [0.1, 0.25, 0.5, 1.0, 2.0, 4.0]  # no reason the issue lists counts nothing
    for _ in range(3):
        for c in codes:
            for g in grid:
                t = dict(w)
                t[c] = g
                s = score(t)
                if s > best:
                    best, w = s, t
    print(f"chosen: {best[0]} of {sum(len(d[2]) for d in data)} bad frames in the first N")
    print("weights:", json.dumps(w))


if __name__ == "__main__":
    if len(sys.argv) < 3 or sys.argv[1] not in ("report", "choose"):
        sys.exit(__doc__)
    if sys.argv[1] == "report":
        report(sys.argv[2:])
    else:
        choose(sys.argv[2:])
