#!/usr/bin/env bash
# Build the libFuzzer harnesses (clang, ASan+UBSan, build-asan/) and run each
# for a bounded time on its committed seed corpus (docs/fuzzing.md).
#
#   scripts/fuzz.sh                 every target, 60 s each
#   scripts/fuzz.sh --ci            every target, 3000 inputs from a fixed seed (at most 5 s each): reproducible in CI
#   scripts/fuzz.sh --time 600 edits pcd   chosen targets, 10 min each
#
# New coverage goes to build-asan/corpus/<target>/ (the committed fuzz/corpus
# stays as it is; copy a worthwhile input there by hand). A crash, hang, leak
# or sanitizer report stops the script with exit 1 and leaves the input in
# build-asan/findings/<target>/: minimise it, fix the parser, and commit it to
# fuzz/regressions/<target>/ so that the test suite replays it.
set -euo pipefail
cd "$(dirname "$0")/.."

time_per_target=60
ci_runs=()
targets=()
while [ $# -gt 0 ]; do
  case "$1" in
    --ci) time_per_target=5; ci_runs=(-seed=1 -runs=3000) ;;  # CI: the same mutations on every run
    --time) time_per_target=$2; shift ;;
    -h|--help) sed -n '2,15p' "$0"; exit 0 ;;
    *) targets+=("$1") ;;
  esac
  shift
done
all=(edits config_json config_set camera_json image frame pcd stats_json manifest coco shard shard_stats eval sweep_grid masks annotator_coco)
[ ${#targets[@]} -gt 0 ] || targets=("${all[@]}")

# The harnesses live in the clang tree that holds the sanitizer test suite too
# (scripts/lib/clang-tree.sh): after scripts/sanitize.sh they are built already.
# shellcheck source=lib/clang-tree.sh
source scripts/lib/clang-tree.sh
BUILD_DIR=$CLANG_TREE
configure_clang_tree
cmake --build "$BUILD_DIR" -j"${JOBS:-2}" --target fuzz_all

export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:symbolize=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
status=0
for t in "${targets[@]}"; do
  exe="$BUILD_DIR/fuzz/fuzz_$t"
  [ -x "$exe" ] || { echo "fuzz.sh: no target '$t' (known: ${all[*]})" >&2; exit 2; }
  work="$BUILD_DIR/corpus/$t"
  findings="$BUILD_DIR/findings/$t"
  mkdir -p "$work" "$findings"
  seeds=()
  [ -d "fuzz/corpus/$t" ] && seeds+=("fuzz/corpus/$t")
  [ -d "fuzz/regressions/$t" ] && seeds+=("fuzz/regressions/$t")
  dict=()
  [ -f "fuzz/dict/$t.dict" ] && dict=(-dict="fuzz/dict/$t.dict")
  start=$(date +%s)
  # -timeout: an input that takes longer is a hang; -rss_limit_mb: a huge allocation is a finding too.
  if "$exe" "$work" "${seeds[@]}" "${dict[@]}" -max_total_time="$time_per_target" "${ci_runs[@]}" -timeout=10 \
      -rss_limit_mb=2048 -max_len=65536 -print_final_stats=1 -artifact_prefix="$findings/" \
      >"$BUILD_DIR/fuzz-$t.log" 2>&1; then
    execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$BUILD_DIR/fuzz-$t.log" | grep -o '[0-9]*$' || echo '?')
    cov=$(grep -o 'cov: [0-9]*' "$BUILD_DIR/fuzz-$t.log" | tail -1 | grep -o '[0-9]*' || echo '?')
    echo "fuzz $t: ok, $execs inputs in $(( $(date +%s) - start )) s, coverage $cov edges"
  else
    status=1
    echo "fuzz $t: FOUND A PROBLEM (log $BUILD_DIR/fuzz-$t.log, input in $findings/):"
    grep -E 'ERROR|SUMMARY|broken promise|escaping exception|runtime error|ParseDictionary' "$BUILD_DIR/fuzz-$t.log" \
      | head -5 || true
  fi
done
exit $status
