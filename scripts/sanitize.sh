#!/usr/bin/env bash
# Build gtbuild and its whole test suite with AddressSanitizer and
# UndefinedBehaviorSanitizer (-DGTBUILD_SANITIZE=ON, separate build directory
# build-asan/) and run every ctest test under them (docs/fuzzing.md).
#
#   scripts/sanitize.sh            build + the whole suite
#   JOBS=2 scripts/sanitize.sh     parallel jobs for the build and ctest (default: 2)
#   SANITIZE_BUILD_DIR=dir ...     another build directory
#
# Fails (exit 1) when a test fails or when any process — the test binary or a
# gtbuild it runs — printed a sanitizer report: every report also goes to
# build-asan/sanitizer-logs/ (log_path), so that a report in a child process
# whose exit status a test does not look at is not lost. The first error stops
# the process (halt_on_error, -fno-sanitize-recover=undefined).
set -euo pipefail
cd "$(dirname "$0")/.."

BUILD_DIR=${SANITIZE_BUILD_DIR:-build-asan}
JOBS=${JOBS:-2}
start=$(date +%s)
# -O1 -g1: line numbers in the reports, a third of the compile time of -O2 -g. No -Werror:
# gcc 12 gives false -Wmaybe-uninitialized in libstdc++ (std::regex) under ASan;
# the normal build (scripts/test.sh) is the one that keeps the code free of warnings.
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" \
  -DGTBUILD_SANITIZE=ON -DGTBUILD_BUILD_TESTS=ON -DGTBUILD_BUILD_BENCHMARKS=OFF -DGTBUILD_WERROR=OFF >/dev/null
cmake --build "$BUILD_DIR" -j"$JOBS"
built=$(date +%s)

logs="$PWD/$BUILD_DIR/sanitizer-logs"
rm -rf "$logs"
mkdir -p "$logs"
# detect_leaks: a leak is a finding too. Debian's PCL and TBB are not
# instrumented: their allocations are seen, their internals are not checked.
export ASAN_OPTIONS="halt_on_error=1:abort_on_error=0:detect_leaks=1:strict_string_checks=1:check_initialization_order=1:detect_stack_use_after_return=1:log_path=$logs/asan:log_exe_name=1"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1:log_path=$logs/ubsan:log_exe_name=1"
export LSAN_OPTIONS="suppressions=$PWD/scripts/lsan.supp:print_suppressions=0"
status=0
ctest --test-dir "$BUILD_DIR" --output-on-failure -j"$JOBS" || status=1
end=$(date +%s)

if compgen -G "$logs/*" >/dev/null; then
  status=1
  echo "sanitize.sh: sanitizer reports:"
  for f in "$logs"/*; do
    echo "--- $f"
    head -40 "$f"
  done
fi
echo "sanitize.sh: build $((built - start)) s, tests $((end - built)) s, $([ $status = 0 ] && echo clean || echo FAILED)"
exit $status
