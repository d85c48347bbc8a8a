#!/usr/bin/env bash
# Reproducible-build check: the gtbuild binary built again from the same
# sources, in other directories (other source path, other build path, other
# path lengths), is byte-identical; so are its modules (lib/gtbuild/*.so: VCCS, bag).
#
#   bash scripts/repro-check.sh                  build twice, compare the two
#   bash scripts/repro-check.sh --reference BIN  build once, compare with BIN, a
#                                                binary that scripts/test.sh built
#                                                from the same sources (CI and the
#                                                Dockerfile: saves one build)
#
# The sources: in a git checkout, fresh clones of the commit HEAD (so the
# version string comes from git, as in any checkout); --reference then needs a
# tree without uncommitted changes to tracked files, since BIN was built from
# the tree. Without .git (the container's build context), copies of this tree
# without its build directories; the version comes from GTBUILD_GIT_COMMIT /
# GTBUILD_GIT_DESCRIBE / GTBUILD_VERSION (cmake/Version.cmake).
# The builds use scripts/build.sh --program-only (the options of every release build).
# SOURCE_DATE_EPOCH is the commit time when not set (nothing of ours reads the
# clock; it is there for any tool that would).
set -euo pipefail
cd "$(dirname "$0")/.."
src_root=$PWD

reference=""
case "${1:-}" in
  "") ;;
  --reference) reference=$(readlink -f "${2:?--reference needs a binary}") ;;
  *) echo "repro-check.sh: unknown argument '$1' (use --reference BIN or nothing)" >&2; exit 2 ;;
esac
if [ -n "$reference" ] && [ ! -x "$reference" ]; then
  echo "repro-check.sh: reference binary $reference does not exist" >&2; exit 2
fi

use_git=0
if [ -e .git ] && command -v git >/dev/null && git rev-parse --verify -q HEAD >/dev/null; then use_git=1; fi
if [ $use_git = 1 ]; then
  commit=$(git rev-parse HEAD)
  : "${SOURCE_DATE_EPOCH:=$(git log -1 --format=%ct HEAD)}"
  if [ -n "$reference" ] && [ -n "$(git status --porcelain --untracked-files=no)" ]; then
    echo "repro-check.sh: tracked files differ from HEAD, but the fresh build is of HEAD;" >&2
    echo "  commit first, or run without --reference (two builds of HEAD)" >&2
    exit 2
  fi
  echo "repro-check: sources = commit $commit (fresh clones)"
else
  echo "repro-check: sources = this tree without build directories (no .git here;" \
    "commit ${GTBUILD_GIT_COMMIT:-unset} from the environment)"
fi
export SOURCE_DATE_EPOCH=${SOURCE_DATE_EPOCH:-0}

work=$(mktemp -d "${TMPDIR:-/tmp}/gtbuild-repro.XXXXXX")
trap 'rm -rf "$work"' EXIT

# Lay out the sources in DIR.
checkout() {
  local dir=$1
  if [ $use_git = 1 ]; then
    git clone --quiet --shared --no-checkout "$src_root" "$dir"
    git -C "$dir" checkout --quiet --detach "$commit"
  else
    mkdir -p "$dir"
    tar -C "$src_root" --exclude='./build*' --exclude=./out --exclude=./demo --exclude=./.git -c . | tar -C "$dir" -x
  fi
}

# Configure and build the gtbuild program with scripts/build.sh's options
# (--program-only: the same binary as a full build, as the container check shows).
build() {
  local src=$1 bld=$2 t0
  t0=$(date +%s)
  mkdir -p "$bld"
  BUILD_DIR=$bld bash "$src/scripts/build.sh" --program-only >"$bld/build.log" 2>&1 ||
    { tail -50 "$bld/build.log"; return 1; }
  echo "repro-check: built $bld/gtbuild in $(($(date +%s) - t0)) s"
}

# Name the ELF sections in which two binaries differ (diagnosis only).
explain() {
  local a=$1 b=$2 sec
  echo "repro-check: sha256 $(sha256sum <"$a" | cut -c1-16)… $a"
  echo "repro-check: sha256 $(sha256sum <"$b" | cut -c1-16)… $b"
  command -v objcopy >/dev/null || return 0
  for sec in $(readelf -SW "$a" | sed -n 's/^ *\[ *[0-9]*\] \(\.[^ ]*\) .*/\1/p'); do
    objcopy -O binary --only-section="$sec" "$a" "$work/sa" 2>/dev/null || continue
    objcopy -O binary --only-section="$sec" "$b" "$work/sb" 2>/dev/null || { echo "  section $sec: missing in $b"; continue; }
    cmp -s "$work/sa" "$work/sb" || echo "  section $sec differs"
  done
  strings -a "$a" | grep -E '^/(tmp|src|work|home|root)/' | sed -n 1,5p | sed 's/^/  absolute path in binary: /' || true
}

checkout "$work/a/src"
build "$work/a/src" "$work/a/build"
first=$work/a/build/gtbuild
if [ -n "$reference" ]; then
  second=$reference
else
  checkout "$work/second-tree/gtbuild-sources"
  build "$work/second-tree/gtbuild-sources" "$work/second-tree/out/b"
  second=$work/second-tree/out/b/gtbuild
fi

if cmp -s "$first" "$second"; then
  echo "repro-check: OK, byte-identical gtbuild ($(stat -c %s "$first") bytes," \
    "sha256 $(sha256sum <"$first" | cut -d' ' -f1)): $second and a rebuild in $work/a"
  "$first" --version | sed 's/^/repro-check:   /'
else
  echo "repro-check: FAIL, the rebuilt gtbuild differs from $second" >&2
  explain "$first" "$second" >&2
  exit 1
fi
# The modules (built with the gtbuild target, beside it in lib/gtbuild/): VCCS, and bag with GTBUILD_ROSBAG.
for first_module in "$(dirname "$first")"/lib/gtbuild/*.so; do
  second_module=$(dirname "$second")/lib/gtbuild/$(basename "$first_module")
  if cmp -s "$first_module" "$second_module"; then
    echo "repro-check: OK, byte-identical module $(basename "$first_module") ($(stat -c %s "$first_module") bytes," \
      "sha256 $(sha256sum <"$first_module" | cut -d' ' -f1)): $second_module"
  else
    echo "repro-check: FAIL, the rebuilt module differs from $second_module (or is missing)" >&2
    [ -f "$second_module" ] && explain "$first_module" "$second_module" >&2
    exit 1
  fi
done
