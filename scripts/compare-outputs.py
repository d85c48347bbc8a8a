#!/usr/bin/env python3
"""Compare a sharded-and-merged gtbuild output with one build of the same data.

    scripts/compare-outputs.py ONE SHARDED SHARDS SEQUENCES [FAILED]
    scripts/compare-outputs.py --same A B        two outputs of the same data, by the same rule
                                                 (scripts/compiler-check.sh: g++ and clang)

Every output file must be byte-identical, except the run logs, the locks, the
shards' own state, dataset_stats.json's "run" section and report/run.html (the
facts of one run: times, counts of this run's work). Also checks that each of
the SEQUENCES sequences but the FAILED ones (default 0) is complete in exactly
one of the SHARDS shards.
Used by scripts/slurm-check.sh and scripts/k8s-check.sh. Exit 1 on a difference.
"""
import json
import os
import sys


def outputs(root):
    files = {}
    for d, _, names in os.walk(root):
        for n in names:
            path = os.path.join(d, n)
            rel = os.path.relpath(path, root)
            if rel.startswith(("logs/", "shards/", ".gtbuild")) or rel == "report/run.html":
                continue
            with open(path, "rb") as f:
                data = f.read()
            if rel == "dataset_stats.json":
                stats = json.loads(data)
                stats.pop("run")
                data = json.dumps(stats, sort_keys=True).encode()
            files[rel] = data
    return files


def same(a_root, b_root):
    a, b = outputs(a_root), outputs(b_root)
    problems = [f"only in {a_root}: {r}" for r in sorted(a.keys() - b.keys())]
    problems += [f"only in {b_root}: {r}" for r in sorted(b.keys() - a.keys())]
    problems += [f"differs: {r}" for r in sorted(a.keys() & b.keys()) if a[r] != b[r]]
    labels = sum(1 for r in a if "/labels/" in r)
    if labels == 0:
        problems.append(f"{a_root} has no label image")
    print(f"compare-outputs: {len(a)} files compared ({labels} label images)")
    if problems:
        print("compare-outputs: the outputs differ:\n  " + "\n  ".join(problems[:20]), file=sys.stderr)
        sys.exit(1)


def main():
    if len(sys.argv) == 4 and sys.argv[1] == "--same":
        same(sys.argv[2], sys.argv[3])
        return
    one, sharded, shards, sequences = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
    failed = int(sys.argv[5]) if len(sys.argv) > 5 else 0
    a, b = outputs(one), outputs(sharded)
    problems = [f"only in the single build: {r}" for r in sorted(a.keys() - b.keys())]
    problems += [f"only in the merged shards: {r}" for r in sorted(b.keys() - a.keys())]
    problems += [f"differs: {r}" for r in sorted(a.keys() & b.keys()) if a[r] != b[r]]
    labels = sum(1 for r in a if "/labels/" in r)
    stats = sum(1 for r in a if r.endswith("/stats.json"))
    if labels == 0 or stats != sequences or "dataset_stats.json" not in a:
        problems.append(f"the single build is incomplete: {labels} label images, {stats} of {sequences} sequence stats")
    owners = {}
    for i in range(shards):
        with open(os.path.join(sharded, "shards", f"{i}-of-{shards}", "manifest.json")) as f:
            manifest = json.load(f)
        # A failed sequence keeps its previous entry (and output) but is no complete one.
        failed_here = {f["sequence"] for f in manifest["failures"]}
        for seq in manifest["sequences"]:
            if seq not in failed_here:
                owners.setdefault(seq, []).append(i)
    problems += [f"{seq} built by shards {o}" for seq, o in sorted(owners.items()) if len(o) != 1]
    if len(owners) != sequences - failed:
        problems.append(f"the shards have {len(owners)} complete sequences, expected {sequences - failed}")
    with open(os.path.join(sharded, "dataset_stats.json")) as f:
        run = json.load(f)["run"]["sequences"]
    if run["built"] + run["skipped"] != sequences - failed or run["failed"] != failed:
        problems.append(f"the merged run section counts {run['built']} built + {run['skipped']} skipped + "
                        f"{run['failed']} failed, expected {sequences - failed} + {failed}")
    per_shard = [sum(1 for o in owners.values() if o[0] == i) for i in range(shards)]
    print(f"compare-outputs: {len(a)} files compared ({labels} label images, {stats} sequence stats); "
          f"sequences per shard: {per_shard}; merged run: {run['built']} built, {run['skipped']} skipped, "
          f"{run['failed']} failed")
    if problems:
        print("compare-outputs: merged shards differ from one build:\n  " + "\n  ".join(problems), file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()
