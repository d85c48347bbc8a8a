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
                                                          among the first N of each OUT (each frame's score
                                                          recomputed as review.cpp does, earlier_doubtful too),
                                                          then the chosen weights on the first 120 sequences
                                                          and on the others separately; first, how much is fit:
                                                          a search on the first half of the sequences, counted
                                                          on the second half beside the program's weights

  python3 scripts/review-quality.py rescore WEIGHTS OUT...  the same measure had the program other weights
                                                          (WEIGHTS: a JSON object, reason -> weight; e.g. the
                                                          weights of an earlier commit, for a before/after table)

  python3 scripts/review-quality.py stability OUT [OUT...]
                                                          a signal tried and left: each frame's instability
                                                          (1 - its mean object IoU against the same build at
                                                          other tau, OUT/../shadow/eval-*.json, written by
                                                          review-quality.sh with STABILITY=1): its AUC for
                                                          the bad frames, and the bad frames among the first
                                                          N with the queue's score + weight x instability

  python3 scripts/review-quality.py report|rescore --min-ref-px P ...
                                                          the same, a frame's mean IoU over the reference
                                                          objects of at least P pixels only (P = n_cc, 30: a
                                                          reference fragment the size filter must drop does
                                                          not make a frame bad); not the issue's measure

OUT is a build output with review.json and eval.json (scripts/review-quality.sh).
"""
import json
import math
import sys
from collections import Counter

BAD = 0.8
SHARE = 0.10


MIN_REF_PX = 0  # --min-ref-px: the frame's mean IoU over the reference objects of at least this many pixels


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
            if MIN_REF_PX > 0:
                # A reference object of a few pixels (the near edge of an object beyond d_max, the last pixels
                # of a hidden one) counts as much as any in gtbuild eval's mean; here it does not count.
                kept = [i["iou"] for i in fr["instances"] if i["ref_pixels"] >= MIN_REF_PX]
                m = sum(kept) / len(kept) if kept else None
            else:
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


# The outline reasons of an object's own frame, carried into the later frames where it is visible
# (earlier_doubtful, src/pipeline/review.cpp): its doubt is their weighted sum / DOUBT_SCALE, at most 1.
OUTLINE = {"split", "border", "vote", "unassigned", "dropped_size", "dropped_significance", "lost_pixels",
           "near_max_dist", "dropped_max_dist"}
DOUBT_SCALE = 4.0
MIN_SEVERITY = 0.1


def frames_of(out, review):
    """Every frame of every complete sequence: (key, index, objects visible, {reason: severity} without
    earlier_doubtful), in frame order. earlier_doubtful is recomputed for each choice of the weights,
    since an object's doubt is weighted."""
    entries = {(e["sequence"], e["frame"]): {r["reason"]: r["severity"] for r in e["reasons"]}
               for e in review["queue"]}
    seqs = []
    for s in review["sequences"]:
        if s.get("status") != "complete":
            continue
        with open(f"{out}/{s['sequence']}/stats.json") as f:
            st = json.load(f)
        rows = []
        for fr in st["frame_stats"]:
            key = (s["sequence"], fr["stem"])
            visible = [int(l) for l, n in fr["pixels_per_label"].items() if int(l) >= 2 and n > 0]
            sev = {c: v for c, v in entries.get(key, {}).items() if c != "earlier_doubtful"}
            rows.append((key, fr["index"], visible, sev))
        seqs.append(rows)
    return seqs


def scores(seqs, weights):
    """The frames' scores as review.cpp computes them for `weights`."""
    out = []
    for rows in seqs:
        doubt = {k: min(1.0, sum(weights[c] * v for c, v in sev.items() if c in OUTLINE) / DOUBT_SCALE)
                 for _, k, _, sev in rows}
        for key, k, visible, sev in rows:
            s = sum(weights[c] * v for c, v in sev.items())
            if k >= 3 and visible:
                carried = sum(doubt.get(l, 0.0) for l in visible if l != k and doubt.get(l, 0.0) >= MIN_SEVERITY)
                e = min(1.0, carried / len(visible))
                if e >= MIN_SEVERITY:
                    s += weights["earlier_doubtful"] * e
            if s > 0:
                out.append((key, s))
    return out


def search(data, w, codes, part=lambda q: True, say=print):
    """The coordinate search over the weights (GRID per reason), by the bad frames among the first 5, 10, 15
    and 20% of each corpus's sequences that `part` takes, summed (over_shares), ties broken by the lowest
    mean IoU of their first 10%. Two starts (`w`, and every weight 1); the better end."""
    def score(weights):
        got, worst = over_shares(data, weights, part)
        return got, -worst

    chosen = None
    for start in (w, {c: 1.0 for c in codes}):
        t0 = dict(start)
        best = score(t0)
        say(f"start {json.dumps(t0)}: {best[0]} bad frames in the first 5+10+15+20%")
        for _ in range(4):
            moved = False
            for c in codes:
                for g in GRID:
                    t = dict(t0)
                    t[c] = g
                    s = score(t)
                    if s > best:
                        best, t0, moved = s, t, True
            if not moved:
                break
        say(f"  ends at {best[0]}")
        if chosen is None or best > chosen[0]:
            chosen = (best, t0)
    return chosen[1], chosen[0][0]


GRID = [0.1, 0.25, 0.5, 1.0, 2.0, 4.0, 8.0]  # no reason the issue lists counts nothing

# The search counts the bad frames among the first 5, 10, 15 and 20% of the queue, summed: a person reads the
# queue from its top, not to an exact N, and a count at one cut-off alone rewards weights that move a few
# frames across it (searched on half of seed 1's sequences, the other half's 10% figure: 42 of 61 with this
# sum, 36 with the 10% count alone; 2026-12-24).
SEARCH_SHARES = (0.05, 0.10, 0.15, 0.20)


def over_shares(data, weights, part=lambda q: True):
    """Ranked by `weights`: the bad frames among the first SEARCH_SHARES of the sequences that `part` takes,
    summed over the shares, and the sum over the corpora of the mean IoU of their first 10%."""
    got = 0
    worst = 0.0
    for seqs, iou, bad, _ in data:
        sub = [rows for rows in seqs if rows and part(seq_number(rows[0][0][0]))]
        frames = sum(len(rows) for rows in sub)
        ranked = [k for k, _ in sorted(scores(sub, weights), key=lambda e: (-e[1], e[0]))]
        b = [k for k in bad if part(seq_number(k[0]))]
        for share in SEARCH_SHARES:
            top = set(ranked[:max(1, round(share * frames))])
            got += sum(1 for k in b if k in top)
        top = ranked[:max(1, round(SHARE * frames))]
        worst += sum(iou.get(k, 1.0) for k in top) / max(1, len(top))
    return got, worst


def first_n(data, weights, part=lambda q: True):
    """Ranked by `weights`: the bad frames among the first N of the sequences that `part` takes (N = 10% of
    their frames), all their bad frames, and the sum over the corpora of the mean IoU of those N frames."""
    got = bads = 0
    worst = 0.0
    for seqs, iou, bad, _ in data:
        sub = [rows for rows in seqs if rows and part(seq_number(rows[0][0][0]))]
        n = max(1, round(SHARE * sum(len(rows) for rows in sub)))
        ranked = sorted(scores(sub, weights), key=lambda e: (-e[1], e[0]))
        top = set(k for k, _ in ranked[:n])
        b = [k for k in bad if part(seq_number(k[0]))]
        got += sum(1 for k in b if k in top)
        bads += len(b)
        worst += sum(iou.get(k, 1.0) for k in top) / max(1, len(top))
    return got, bads, worst


def hits_of(data, weights, part=lambda q: True):
    """The bad frames among the first N of the sequences that `part` takes, and all their bad frames."""
    got, bads, _ = first_n(data, weights, part)
    return got, bads


def choose(outs):
    data = []
    for out in outs:
        review, iou = load(out)
        n = max(1, round(SHARE * review["frames"]))
        bad = [k for k, v in iou.items() if v < BAD]
        data.append((frames_of(out, review), iou, bad, n))
        codes = list(review["score"]["weights"].keys())
        w = dict(review["score"]["weights"])
    total = sum(len(d[2]) for d in data)
    print(f"the program's weights: {hits_of(data, w)[0]} of {total} bad frames in the first N")
    # How much of a search's figure is fit: searched on the first half of the sequences, counted on the
    # second half, beside the program's weights there (each half with its own N).
    half = max(seq_number(rows[0][0][0]) for seqs, _, _, _ in data for rows in seqs if rows) // 2 + 1
    first, second = (lambda q: q < half), (lambda q: q >= half)
    wh, _ = search(data, w, codes, first, say=lambda _: None)
    got, bads = hits_of(data, wh, second)
    print(f"sequences >= {half}: weights searched on the sequences < {half} reach {got} of {bads} bad frames"
          f" in the first N; the program's weights {hits_of(data, w, second)[0]}")
    chosen, _ = search(data, w, codes)
    print(f"chosen: {hits_of(data, chosen)[0]} of {total} bad frames in the first N")
    print("weights:", json.dumps(chosen))
    # The same weights on the first SPLIT sequences of each corpus (the table's seed-1 corpora, where the
    # weights were first fitted) and on the others, each with its own N (10% of its frames).
    for name, part in ((f"sequences < {SPLIT}", lambda q: q < SPLIT), (f"sequences >= {SPLIT}", lambda q: q >= SPLIT)):
        got, bads = hits_of(data, chosen, part)
        print(f"  on {name}: {got} of {bads} bad frames in the first 10% of those sequences' frames")


SPLIT = 120  # the table's seed-1 corpora are the first 120 sequences of the choice corpora


def seq_number(sequence):
    """'floor/seq123' -> 123 (gtbuild synth's sequence ids)."""
    return int(sequence.rsplit("seq", 1)[1])


def rescore(weights_json, outs):
    """The bad frames among the first N of each OUT if the program had `weights_json`'s weights (a JSON
    object, reason -> weight; a reason it does not name weighs 0): each frame's score recomputed as
    review.cpp does from review.json's severities (with the program's own weights this gives its queue)."""
    weights = json.loads(weights_json)
    print("| corpus | frames | N (10%) | frames with mean object IoU < 0.8 | of them in the first N |")
    print("|---|---|---|---|---|")
    for out in outs:
        review, iou = load(out)
        n = max(1, round(SHARE * review["frames"]))
        bad = [k for k, v in iou.items() if v < BAD]
        w = {c: weights.get(c, 0.0) for c in review["score"]["weights"]}
        got, bads = hits_of([(frames_of(out, review), iou, bad, n)], w)
        print(f"| {out} | {review['frames']} | {n} | {bads} | {got} ({100 * got / max(1, bads):.1f}%) |")


def auc(pos, neg):
    """The probability that a positive's value exceeds a negative's (ties count half)."""
    import bisect
    neg = sorted(neg)
    t = 0.0
    for p in pos:
        lo, hi = bisect.bisect_left(neg, p), bisect.bisect_right(neg, p)
        t += lo + 0.5 * (hi - lo)
    return t / max(1, len(pos) * len(neg))


def first_by(score, u, iou, w, n):
    """The first n frames ranked by the queue's score + w x instability (ties by frame key)."""
    keys = set(iou) | set(score) | set(u)
    return set(sorted(keys, key=lambda k: (-(score.get(k, 0.0) + w * u.get(k, 0.0)), k))[:n])


def stability(outs):
    """Is a frame whose labels change when tau changes a frame to check? Per frame, its instability u =
    1 - the mean object IoU of a shadow build (the same build at another GT.DifferenceThreshold) against the
    build (gtbuild eval with the build as reference; 0 for a frame the build found no object in), the
    largest over the shadows; ranked by the queue's score + weight x u."""
    import glob
    data = []
    for out in outs:
        review, iou = load(out)
        score = {(e["sequence"], e["frame"]): e["score"] for e in review["queue"]}
        u = {}
        for path in sorted(glob.glob(f"{out}/../shadow/eval-*.json")):
            with open(path) as f:
                ev = json.load(f)
            for s in ev["sequences"]:
                if s.get("status") != "evaluated":
                    continue
                for fr in s["frame_results"]:
                    m = fr["summary"].get("mean_iou")
                    k = (s["sequence"], fr["stem"])
                    u[k] = max(u.get(k, 0.0), 0.0 if m is None else 1.0 - m)
        if not u:
            sys.exit(f"{out}/../shadow/eval-*.json: none (run review-quality.sh with STABILITY=1)")
        bad = [k for k, v in iou.items() if v < BAD]
        good = [k for k, v in iou.items() if v >= BAD]
        print(f"{out}: {len(bad)} bad frames; AUC of the instability {auc([u.get(k, 0.0) for k in bad], [u.get(k, 0.0) for k in good]):.3f},"
              f" of the queue's score {auc([score.get(k, 0.0) for k in bad], [score.get(k, 0.0) for k in good]):.3f}")
        n = max(1, round(SHARE * review["frames"]))
        top = first_by(score, u, iou, 0.0, n)
        missed = [u.get(k, 0.0) for k in bad if k not in top]
        if missed:
            print(f"  the {len(missed)} bad frames outside the queue's first {n}: instability {min(missed):.3f} to"
                  f" {max(missed):.3f}")
        moving = [k for k in iou if u.get(k, 0.0) > 0.05]
        print(f"  frames with an instability above 0.05: {len(moving)}, of them bad {sum(1 for k in moving if iou[k] < BAD)}")
        data.append((review["frames"], iou, score, u, bad))
    print("| weight of the instability | " + " | ".join(outs) + " | all |")
    print("|---|" + "---|" * (len(outs) + 1))
    for w in (0.0, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0):
        cells, got, bads = [], 0, 0
        for frames, iou, score, u, bad in data:
            top = first_by(score, u, iou, w, max(1, round(SHARE * frames)))
            h = sum(1 for k in bad if k in top)
            cells.append(f"{h} of {len(bad)}")
            got, bads = got + h, bads + len(bad)
        print(f"| {w:g} | " + " | ".join(cells) + f" | {got} of {bads} ({100 * got / max(1, bads):.1f}%) |")


if __name__ == "__main__":
    if len(sys.argv) > 3 and sys.argv[2] == "--min-ref-px":
        MIN_REF_PX = int(sys.argv[3])
        del sys.argv[2:4]
    if len(sys.argv) < 3 or sys.argv[1] not in ("report", "choose", "rescore", "stability"):
        sys.exit(__doc__)
    if sys.argv[1] == "report":
        report(sys.argv[2:])
    elif sys.argv[1] == "stability":
        stability(sys.argv[2:])
    elif sys.argv[1] == "rescore":
        rescore(sys.argv[2], sys.argv[3:])
    else:
        choose(sys.argv[2:])
