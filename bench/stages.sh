#!/usr/bin/env bash
# Where a one-core build spends its CPU, per stage (decode, filter, changes,
# clustering, voting, bump, the other labelling steps, outputs, report,
# manifest): `perf record` with DWARF call stacks of
#   gtbuild --threads 1 build DATASET (default configuration, default outputs)
# and bench/stages.py, which gives each sample to the stage whose function is
# on its call stack. The CPU seconds are the shares of the run's user +
# system time (/usr/bin/time of the same run; perf's own overhead is in
# neither). perf samples the CPU only: the wall time the build waits for the
# disk (fsync) is the difference between the wall and CPU lines.
#
#   bench/stages.sh DATASET [GTBUILD] [EXTRA BUILD ARGUMENTS...]
#
# GTBUILD defaults to build/gtbuild; PERF_FREQ (default 250) samples per second.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
dataset=${1:?usage: $0 DATASET [GTBUILD] [BUILD ARGS...]}
gtbuild=${2:-build/gtbuild}
shift 2 || shift $#
freq=${PERF_FREQ:-250}
work=$(mktemp -d /tmp/gtbuild-stages-XXXXXX)
trap 'rm -rf "$work"' EXIT
/usr/bin/time -f "%e %U %S" -o "$work/time" \
  perf record -q -F "$freq" --call-graph dwarf,16384 -o "$work/perf.data" \
  "$gtbuild" --threads 1 -q build "$dataset" --out "$work/out" "$@" >/dev/null 2>"$work/build.log" || true
# The build's own times, without perf: run again under time only.
rm -rf "$work/out"
/usr/bin/time -f "%e %U %S" -o "$work/time-plain" "$gtbuild" --threads 1 -q build "$dataset" --out "$work/out" "$@" \
  >/dev/null 2>>"$work/build.log" || true
read -r wall user sys <"$work/time-plain"
cpu=$(awk -v u="$user" -v s="$sys" 'BEGIN { printf "%.2f", u + s }')
perf script -F period,ip,sym -i "$work/perf.data" 2>/dev/null | python3 "$here/stages.py" "$cpu"
echo
echo "build without perf: wall $wall s, CPU $cpu s (user $user, system $sys)"
