#!/usr/bin/env bash
# Install the dependencies, build gtbuild and run the whole test suite.
#   bash scripts/test.sh              (fresh machine)
#   bash scripts/test.sh --no-install (dependencies already there, e.g. in the Dockerfile)
set -euo pipefail
cd "$(dirname "$0")/.."
if [ "${1:-}" != "--no-install" ]; then bash scripts/install-deps.sh; fi
BUILD_DIR=${BUILD_DIR:-build}
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release -DGTBUILD_WERROR=ON
cmake --build "$BUILD_DIR" -j"$(nproc)"
ctest --test-dir "$BUILD_DIR" --output-on-failure -j"$(nproc)"
