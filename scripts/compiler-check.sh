#!/usr/bin/env bash
# The same bytes whatever the compiler (docs/ci.md): the synthetic corpus that
# `gtbuild synth` writes and the labels `gtbuild build` makes of it, from the
# g++ release build and from the clang tree (scripts/lib/clang-tree.sh). A
# corpus that depends on the compiler (say, two random draws in one call,
# whose order C++ leaves unspecified) changes every figure measured on it.
#
#   bash scripts/compiler-check.sh [GCC_BIN [CLANG_BIN]]   (defaults build/gtbuild, build-asan/gtbuild)
set -euo pipefail
cd "$(dirname "$0")/.."
gcc_bin=$(readlink -f "${1:-build/gtbuild}")
clang_bin=$(readlink -f "${2:-build-asan/gtbuild}")
for b in "$gcc_bin" "$clang_bin"; do
  [ -x "$b" ] || { echo "compiler-check.sh: no program $b (build it first)" >&2; exit 2; }
done
# The outputs name the program's version and commit: both programs must come
# from the same tree state, or every report differs for that reason alone.
gcc_version=$("$gcc_bin" --version | head -1)
clang_version=$(ASAN_OPTIONS=detect_leaks=0 "$clang_bin" --version | head -1)
if [ "$gcc_version" != "$clang_version" ]; then
  echo "compiler-check.sh: the two programs were built from different sources ($gcc_bin: $gcc_version;" \
    "$clang_bin: $clang_version): rebuild both" >&2
  exit 2
fi
work=$(mktemp -d "${TMPDIR:-/tmp}/gtbuild-compiler-check.XXXXXX")
trap 'rm -rf "$work"' EXIT
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1}
# Nine sequences of up to 6 objects, some as raw bursts, at a quarter of the
# pixels (the draws do not depend on the size; the clang tree runs under ASan).
synth_args=(--seed 23 --sequences 9 --objects 6 --raw-share 0.3 --width 320 --height 240)
for c in gcc clang; do
  bin=$gcc_bin
  [ $c = clang ] && bin=$clang_bin
  "$bin" --quiet synth --out "$work/$c/data" --reference "$work/$c/ref" "${synth_args[@]}"
  # Both label the same files (the outputs name the dataset's path).
  "$bin" --quiet build "$work/gcc/data" --out "$work/$c/out" --set Output.Clouds=true >/dev/null ||
    { echo "compiler-check.sh: the $c build failed" >&2; exit 1; }
done
# The corpus byte for byte; the outputs by the rule of the shard check (all but
# the run's times and logs).
if ! diff -rq "$work/gcc/data" "$work/clang/data" >"$work/diff.txt" || ! diff -rq "$work/gcc/ref" "$work/clang/ref" >>"$work/diff.txt"; then
  sed -n 1,20p "$work/diff.txt" >&2
  echo "compiler-check: FAIL: the synthetic corpus differs between g++ and clang" >&2
  exit 1
fi
python3 scripts/compare-outputs.py --same "$work/gcc/out" "$work/clang/out" ||
  { echo "compiler-check: FAIL: the labels of the same corpus differ between g++ and clang" >&2; exit 1; }
echo "compiler-check: OK, the corpus (synth ${synth_args[*]}, $(find "$work/gcc/data" -type f | wc -l) files) and its outputs are the same from g++ and clang"
