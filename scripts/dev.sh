#!/usr/bin/env bash
# The developer's fast loop (docs/ci.md): rebuild only the unit test programs
# (tests/core, config, io, synth and the libraries they link) and run the tests
# labelled unit; about a minute after a one-file change on 2 cores.
#
#   bash scripts/dev.sh                  the unit tests
#   bash scripts/dev.sh -L pipeline      any ctest selection (labels: unit, pipeline,
#   bash scripts/dev.sh -R Labeler        integration, slow): builds everything first
#
# BUILD_DIR (default build): configured like scripts/build.sh when new.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${BUILD_DIR:-build}
JOBS=${JOBS:-$(nproc)}
if [ ! -f "$BUILD_DIR/CMakeCache.txt" ]; then
  cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release -DGTBUILD_WERROR=ON -DGTBUILD_ROSBAG=ON >/dev/null
fi
if [ $# -eq 0 ]; then
  cmake --build "$BUILD_DIR" -j"$JOBS" --target gtbuild_core_tests gtbuild_config_tests gtbuild_io_tests gtbuild_synth_tests
  exec ctest --test-dir "$BUILD_DIR" -L unit -j"$JOBS" --output-on-failure
fi
cmake --build "$BUILD_DIR" -j"$JOBS"
exec ctest --test-dir "$BUILD_DIR" -j"$JOBS" --output-on-failure "$@"
