#!/usr/bin/env bash
# Configure and build gtbuild with the release options that CI, the container
# image and the reproducibility check all use (one home for them).
#
#   bash scripts/build.sh                 everything: the program, the test programs, benchmarks
#   bash scripts/build.sh --program-only  only the gtbuild program (no test or benchmark
#                                         dependencies needed: install-deps.sh --compile)
#
# BUILD_DIR (default build) is the build directory, JOBS (default: the CPUs)
# the parallel jobs. The gtbuild binary is the same bytes either way
# (scripts/container-check.sh compares them).
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${BUILD_DIR:-build}
JOBS=${JOBS:-$(nproc)}
# GTBUILD_ROSBAG: ROS 1 bag input, off in CMakeLists.txt (an optional component,
# docs/input.md), on here: CI builds and tests it, the container image has it.
# GTBUILD_ROSBAG=OFF bash scripts/build.sh builds without it.
options=(-DCMAKE_BUILD_TYPE=Release -DGTBUILD_WERROR=ON "-DGTBUILD_ROSBAG=${GTBUILD_ROSBAG:-ON}")
target=()
case "${1:-}" in
  "") ;;
  --program-only)
    options+=(-DGTBUILD_BUILD_TESTS=OFF -DGTBUILD_BUILD_BENCHMARKS=OFF)
    target=(--target gtbuild)
    ;;
  *) echo "build.sh: unknown argument '$1' (use --program-only or nothing)" >&2; exit 2 ;;
esac
cmake -S . -B "$BUILD_DIR" "${options[@]}"
cmake --build "$BUILD_DIR" -j"$JOBS" "${target[@]}"
