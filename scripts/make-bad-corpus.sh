#!/usr/bin/env bash
# Regenerate the committed bad-input corpus tests/data/bad (replaced as a whole)
# and the generated seeds of fuzz/corpus (written over; inputs added there by
# hand stay) with tools/make_bad_corpus. The test suite checks that both are
# what the generator writes (BadInputCorpus.*).
#   scripts/make-bad-corpus.sh [BUILD_DIR]     (default build/, built first)
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${1:-build}
cmake --build "$BUILD_DIR" -j"${JOBS:-2}" --target make_bad_corpus
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$BUILD_DIR/tools/make_bad_corpus" --bad "$tmp/bad"
"$BUILD_DIR/tools/make_bad_corpus" --seeds "$tmp/seeds"
rm -rf tests/data/bad
cp -a "$tmp/bad" tests/data/bad
cp -a "$tmp/seeds/." fuzz/corpus/
echo "tests/data/bad and fuzz/corpus regenerated: review with git status / git diff"
