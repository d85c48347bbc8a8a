#!/usr/bin/env bash
# Samples per function in perf recordings, side by side: one Markdown row per
# function, one column per recording (at perf record -F 999, a sample is about
# 1 ms of CPU). Functions are matched as perf report names them (a substring;
# the first symbol that contains it), e.g. "gtbuild::vote$" for an exact end.
#
#   bench/perf_samples.sh "FUNCTION1;FUNCTION2;..." PERF_DATA...
#
# The recordings of docs/performance.md (issue 23, fifth round):
#   perf record -F 999 -g -o P gtbuild sweep DATA --out OUT --write labels --threads 1 -q \
#     --grid GT.DifferenceThreshold=0.008,0.010,0.014 --grid GT.MaxDist=1.8,2.0,2.5
set -euo pipefail
IFS=';' read -r -a functions <<<"$1"
shift
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
header="| function |"
rule="|---|"
i=0
for data in "$@"; do
  perf report -i "$data" --no-children -n --sort symbol -g none 2>/dev/null | grep '%' | sed -E 's/ +- +- +$//' >"$work/$i"
  header="$header $(basename "$data") |"
  rule="$rule---:|"
  i=$((i + 1))
done
echo "$header"
echo "$rule"
for f in "${functions[@]}" "(all)"; do
  row="| \`${f%\$}\` |"
  [ "$f" = "(all)" ] && row="| all samples |"
  for ((j = 0; j < i; j++)); do
    if [ "$f" = "(all)" ]; then
      v=$(awk '{ s += $2 } END { print s }' "$work/$j")
    else
      v=$(grep -m1 -E -- "$f" "$work/$j" | awk '{ print $2 }' || true)
    fi
    row="$row ${v:--} |"
  done
  echo "$row"
done
