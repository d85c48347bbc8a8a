#!/usr/bin/env python3
"""Where a build's CPU time goes per stage, from `perf script -F period,ip,sym`
of a `perf record --call-graph dwarf` run (bench/stages.sh runs both).

Each sample goes to the first stage below whose pattern names a function
anywhere on its call stack (so the filter inside load_frame is "filter", the
rest of load_frame "decode"; the thumbnails of the report are "report").
Prints a Markdown table: stage, share of the samples, CPU seconds (the share
of TOTAL_CPU_SECONDS, the run's user + system time, when given).

    perf script -F period,ip,sym -i perf.data | bench/stages.py [TOTAL_CPU_SECONDS]
"""
import re
import sys

STAGES = [
    ("manifest", r"gtbuild::(describe_sequence|list_outputs|manifest_json|load_manifest)\b"),
    ("report", r"gtbuild::(stage_build_report|write_build_report|build_report_html|build_report_run_html|make_thumbnail)\b"),
    ("filter (burst)", r"gtbuild::filter_burst\b"),
    ("decode (read + PNG/JPEG)", r"gtbuild::(load_frame|decode_depth_png|decode_rgb)\b"),
    ("clustering", r"gtbuild::(cluster_frame|cluster_domain|restrict_clusters)\b"),
    ("changes", r"gtbuild::(detect_changes|classify_first|valid_mask)\b"),
    ("voting", r"gtbuild::vote\b"),
    ("bump", r"gtbuild::(find_bumped_objects|apply_bumps|update_background_depth|release_moved_pixels)\b"),
    ("labelling, other steps (components, memory, emission, colour, motion, edits)",
     r"gtbuild::(SequenceLabeler::push|label_step|SequenceWriter::label)\b"),
    ("outputs (encode, write, stats, COCO, commit)",
     r"gtbuild::(SequenceWriter::(write|encode|finish)|write_corpus_outputs|dataset_stats_json|corpus_coco_json|"
     r"write_file_atomic|StagingDir::commit)\b"),
]
COMPILED = [(name, re.compile(p)) for name, p in STAGES]
OTHER = "other (start-up, discovery, scheduling, kernel)"


def main():
    total_cpu = float(sys.argv[1]) if len(sys.argv) > 1 else None
    weight = {name: 0 for name, _ in STAGES}
    weight[OTHER] = 0
    period = 0
    stack = []

    def flush():
        nonlocal period, stack
        if period:
            text = "\n".join(stack)
            for name, rx in COMPILED:
                if rx.search(text):
                    weight[name] += period
                    break
            else:
                weight[OTHER] += period
        period, stack = 0, []

    for line in sys.stdin:
        s = line.strip()
        if not s:
            flush()
            continue
        if not line.startswith("\t"):  # the sample's header line: its period
            flush()
            try:
                period = int(s.split()[-1])
            except ValueError:
                period = 1
            continue
        parts = s.split(None, 1)
        stack.append(parts[1] if len(parts) > 1 else parts[0])
    flush()
    total = sum(weight.values()) or 1
    print("| stage | share of CPU | CPU [s] |")
    print("|---|---:|---:|")
    for name in [n for n, _ in STAGES] + [OTHER]:
        share = weight[name] / total
        cpu = f"{share * total_cpu:.2f}" if total_cpu is not None else ""
        print(f"| {name} | {100 * share:.1f}% | {cpu} |")
    if total_cpu is not None:
        print(f"| all | 100% | {total_cpu:.2f} |")


if __name__ == "__main__":
    main()
