#!/usr/bin/env bash
# Start-up time of gtbuild: `gtbuild --version` and a build of an empty
# dataset (no sequence: the build writes its empty statistics and exits 1),
# for one or more binaries side by side in one run: they alternate in rounds
# (each round runs each command RUNS times under hyperfine; the table gives
# each command's fastest round mean and its fastest run, which on a shared
# machine are the least disturbed figures), plus the number of shared
# libraries each binary loads (`ldd | wc -l`).
#
#   bench/startup.sh [GTBUILD...]        default: build/gtbuild
#
# Environment: GTBUILD_RUNS (runs per round, default 20), GTBUILD_ROUNDS
# (default 5). Needs hyperfine (Debian package hyperfine). Prints one Markdown
# table; docs/performance.md, "Start-up", has its figures.
set -euo pipefail
bins=("$@")
[ ${#bins[@]} -gt 0 ] || bins=(build/gtbuild)
runs=${GTBUILD_RUNS:-20}
rounds=${GTBUILD_ROUNDS:-5}
command -v hyperfine >/dev/null || { echo "startup.sh: needs hyperfine (apt-get install hyperfine)" >&2; exit 2; }
work=$(mktemp -d /tmp/gtbuild-startup-XXXXXX)
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/empty"

# measure KEY CMD: one hyperfine round of CMD; appends "mean min cpu" [ms] to KEY's runs
# (cpu: the mean of user + system time, which a loaded machine inflates less than wall time)
measure() {
  local key=$1 cmd=$2
  hyperfine -N -i --warmup 3 --runs "$runs" --export-json "$work/h.json" "$cmd" >/dev/null 2>&1
  python3 -c 'import json,sys; r=json.load(open(sys.argv[1]))["results"][0]; print("%.1f %.1f %.1f" % (r["mean"]*1e3, r["min"]*1e3, (r["user"]+r["system"])*1e3))' \
    "$work/h.json" >>"$work/$key.runs"
}

for ((r = 0; r < rounds; r++)); do
  for i in "${!bins[@]}"; do
    b=${bins[$i]}
    measure "v$i" "$b --version"
    rm -rf "$work/out"
    measure "e$i" "$b --quiet build $work/empty --out $work/out --force"
  done
done

best() {
  awk 'NR == 1 || $1 < m { m = $1 } NR == 1 || $2 < n { n = $2 } NR == 1 || $3 < c { c = $3 }
       END { printf "%.1f | %.1f | %.1f", m, n, c }' "$work/$1.runs"
}

echo "| binary | shared libraries (ldd) | --version: mean [ms] | min [ms] | CPU [ms] | empty build: mean [ms] | min [ms] | CPU [ms] |"
echo "|---|---:|---:|---:|---:|---:|---:|---:|"
for i in "${!bins[@]}"; do
  b=${bins[$i]}
  echo "| $b | $(ldd "$b" | wc -l) | $(best "v$i") | $(best "e$i") |"
done
echo
echo "($runs runs a round, fastest of $rounds rounds; $(nproc) cores; load average $(cut -d' ' -f1-3 /proc/loadavg))"
