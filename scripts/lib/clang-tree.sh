# Sourced by scripts/sanitize.sh and scripts/fuzz.sh: the one clang build tree
# (default build-asan/) that holds both the whole test suite and the libFuzzer
# harnesses, every library built with AddressSanitizer and UndefinedBehaviorSanitizer,
# the code the harnesses fuzz also with libFuzzer's coverage instrumentation
# (fuzz/flags.cmake; docs/ci.md).
# One build serves both checks: the harnesses link libFuzzer, the test programs
# do not (the coverage hooks are then the sanitizer runtime's no-ops).
CLANG_TREE=${SANITIZE_BUILD_DIR:-${FUZZ_BUILD_DIR:-build-asan}}

# Configure the tree (idempotent: the same options every time). -O1 -g1: line
# numbers in the reports at a third of the compile time of -O2 -g.
configure_clang_tree() {
  cmake -S . -B "$CLANG_TREE" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" \
    -DCMAKE_CXX_COMPILER="${CXX_FUZZ:-clang++-14}" -DGTBUILD_FUZZ=ON -DGTBUILD_BUILD_TESTS=ON \
    -DGTBUILD_BUILD_BENCHMARKS=OFF -DGTBUILD_WERROR=ON -DGTBUILD_TEST_TIMEOUT=1800 >/dev/null
}
