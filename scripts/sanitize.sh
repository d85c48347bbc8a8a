#!/usr/bin/env bash
# The whole test suite under AddressSanitizer and UndefinedBehaviorSanitizer
# (docs/fuzzing.md, docs/ci.md), in the clang tree that also holds the libFuzzer
# harnesses (scripts/lib/clang-tree.sh: build-asan/, clang-14).
#
#   scripts/sanitize.sh               build the tree + run every test program, every label
#   scripts/sanitize.sh --build-only  build the tree (tests and harnesses), run nothing
#   scripts/sanitize.sh --test-only   run the suite in the tree built before
#   SANITIZE_COMPILER=gcc scripts/sanitize.sh
#                                     the same suite built by g++ with -DGTBUILD_SANITIZE=ON
#                                     (build-asan-gcc/; no harnesses: libFuzzer needs clang)
#   JOBS=2 ...                        parallel jobs for the build and ctest (default: 2)
#   SANITIZE_BUILD_DIR=dir ...        another build directory
#   CTEST_ARGS="-L unit" ...          a subset (CI runs the whole suite)
#
# Fails (exit 1) when a test fails or when any process — a test program or a
# gtbuild it runs — printed a sanitizer report: every report also goes to
# <tree>/sanitizer-logs/ (log_path), so that a report in a child process whose
# exit status a test does not look at is not lost. The first error stops the
# process (halt_on_error, -fno-sanitize-recover=undefined).
set -euo pipefail
cd "$(dirname "$0")/.."
JOBS=${JOBS:-2}
mode=all
case "${1:-}" in
  "") ;;
  --build-only) mode=build ;;
  --test-only) mode=test ;;
  *) echo "sanitize.sh: unknown argument '$1' (use --build-only, --test-only or nothing)" >&2; exit 2 ;;
esac

if [ "${SANITIZE_COMPILER:-clang}" = gcc ]; then
  BUILD_DIR=${SANITIZE_BUILD_DIR:-build-asan-gcc}
  configure() {
    # No -Werror: gcc 12 gives false -Wmaybe-uninitialized in libstdc++ (std::regex) under ASan.
    cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" \
      -DGTBUILD_SANITIZE=ON -DGTBUILD_BUILD_TESTS=ON -DGTBUILD_BUILD_BENCHMARKS=OFF -DGTBUILD_WERROR=OFF -DGTBUILD_TEST_TIMEOUT=1800 >/dev/null
  }
else
  # shellcheck source=lib/clang-tree.sh
  source scripts/lib/clang-tree.sh
  BUILD_DIR=$CLANG_TREE
  configure() { configure_clang_tree; }
fi

start=$(date +%s)
if [ $mode != test ]; then
  configure
  cmake --build "$BUILD_DIR" -j"$JOBS"
  echo "sanitize.sh: built $BUILD_DIR in $(($(date +%s) - start)) s"
fi
[ $mode = build ] && exit 0
[ -f "$BUILD_DIR/CTestTestfile.cmake" ] || { echo "sanitize.sh: no tree in $BUILD_DIR (run without --test-only)" >&2; exit 2; }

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
# shellcheck disable=SC2086
ctest --test-dir "$BUILD_DIR" --output-on-failure -j"$JOBS" ${CTEST_ARGS:-} || status=1
end=$(date +%s)

if compgen -G "$logs/*" >/dev/null; then
  status=1
  echo "sanitize.sh: sanitizer reports:"
  for f in "$logs"/*; do
    echo "--- $f"
    head -40 "$f"
  done
fi
echo "sanitize.sh: tests $((end - built)) s, $([ $status = 0 ] && echo clean || echo FAILED)"
exit $status
