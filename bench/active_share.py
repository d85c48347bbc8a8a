#!/usr/bin/env python3
"""How sparse a label step's work is: per frame k >= 2 of a build, the share of the
defined pixels that changed, were disturbed or newly defined (stats.json's
frame_stats: changed + disturbed + newly_defined over defined), the pixels a
sparse recurrence would have to visit (docs/performance.md, "Issue 23: sweeps").

  python3 bench/active_share.py BUILD_OUT
"""
import glob
import json
import sys

if len(sys.argv) != 2:
    sys.exit(__doc__)
shares, active, defined = [], 0, 0
for path in sorted(glob.glob(f"{sys.argv[1]}/**/stats.json", recursive=True)):
    with open(path) as f:
        stats = json.load(f)
    for fr in stats.get("frame_stats", [])[1:]:
        a = fr["changed"] + fr["disturbed"] + fr["newly_defined"]
        shares.append(a / max(1, fr["defined"]))
        active += a
        defined += fr["defined"]
if not shares:
    sys.exit(f"active_share: no frame k >= 2 in the stats.json files under {sys.argv[1]}")
shares.sort()
print(f"{len(shares)} frames: active share pooled {active / defined:.3f}, median {shares[len(shares) // 2]:.3f}, "
      f"90th percentile {shares[int(0.9 * len(shares))]:.3f}, largest {shares[-1]:.3f}")
