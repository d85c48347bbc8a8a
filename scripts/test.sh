#!/usr/bin/env bash
# Install the dependencies, build gtbuild and run the whole test suite.
#   bash scripts/test.sh              (fresh machine)
#   bash scripts/test.sh --no-install (dependencies already there, e.g. in the Dockerfile)
# Every test program and label runs (unit, pipeline, integration, slow; docs/ci.md).
# With CI_TIMES=FILE it appends "step seconds" lines for .ci/run's table.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${BUILD_DIR:-build}
export BUILD_DIR
timed() {  # timed NAME COMMAND...: run, and note its seconds in CI_TIMES
  local name=$1 t0=$SECONDS
  shift
  "$@"
  if [ -n "${CI_TIMES:-}" ]; then echo "$name $((SECONDS - t0))" >>"$CI_TIMES"; fi
}
if [ "${1:-}" != "--no-install" ]; then timed install bash scripts/install-deps.sh; fi
timed build bash scripts/build.sh
timed tests ctest --test-dir "$BUILD_DIR" --output-on-failure -j"$(nproc)"
