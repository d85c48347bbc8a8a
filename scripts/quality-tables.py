#!/usr/bin/env python3
"""The tables of docs/quality.md from the eval.json files scripts/quality.sh writes.

    python3 scripts/quality-tables.py WORK_DIR

WORK_DIR/<corpus>/out-<configuration>/eval.json (gtbuild eval --json) and
WORK_DIR/<corpus>/out-<configuration>/dataset_stats.json (gtbuild build).
Prints markdown: one table per corpus with every configuration built on it.
"""
import json
import os
import sys


def pct(x, d=1):
    return "-" if x is None else f"{100.0 * x:.{d}f}%"


def num(x, d=4):
    return "-" if x is None else f"{x:.{d}f}"


def row(name, e, stats):
    c = e["corpus"]
    s = c["summary"]
    age = c.get("by_age", {})
    size = c["by_size"]
    er = c.get("erosion", {})
    flagged = sum(1 for w in stats.get("warnings", []) if "camera or scene moved" in w) if stats else 0
    failed = len(stats.get("failures", [])) if stats else 0
    cells = [
        name,
        str(s["instances"]),
        num(s["mean_iou"]),
        num(age.get("placed", {}).get("mean_iou")),
        num(age.get("earlier", {}).get("mean_iou")),
        num(size["<300"]["mean_iou"], 3) + f" ({size['<300']['instances']})",
        num(size["300-1000"]["mean_iou"], 3),
        num(size[">=1000"]["mean_iou"], 3),
        f"{s['missed']} ({pct(s['missed_share'])})",
        pct(s["background_as_object_share"], 3),
        pct(er.get("pooled_lost_share"), 2),
        str(er.get("objects_losing_over_1pct", "-")),
        f"{flagged}/{failed}",
    ]
    return "| " + " | ".join(cells) + " |"


HEADER = ("| configuration | instances | mean IoU | placed | earlier | < 300 px (n) | 300–1000 px | ≥ 1000 px | "
          "missed | bg→obj | lost by the last frame | objects losing > 1% | motion flagged / failed |\n"
          "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    root = sys.argv[1]
    for corpus in sorted(os.listdir(root)):
        cdir = os.path.join(root, corpus)
        if not os.path.isdir(cdir):
            continue
        outs = sorted(d for d in os.listdir(cdir) if d.startswith("out-") and
                      os.path.exists(os.path.join(cdir, d, "eval.json")))
        if not outs:
            continue
        info = ""
        cj = os.path.join(cdir, "ref", "corpus.json")
        if os.path.exists(cj):
            c = json.load(open(cj))
            info = (f" (seed {c['seed']}, noise {c.get('noise', 'gaussian')}, {c['sequences']} sequences, "
                    f"{c['images_with_objects']} images with objects)")
        print(f"\n### {corpus}{info}\n")
        print(HEADER)
        for d in outs:
            e = json.load(open(os.path.join(cdir, d, "eval.json")))
            sp = os.path.join(cdir, d, "dataset_stats.json")
            stats = json.load(open(sp)) if os.path.exists(sp) else None
            print(row(d[len("out-"):], e, stats))


if __name__ == "__main__":
    main()
