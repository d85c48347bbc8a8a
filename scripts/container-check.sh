#!/usr/bin/env bash
# Build the project's Dockerfile for real and check the image (CI runs this;
# docs/container.md). No Docker engine needed: buildah in chroot isolation.
#
#   bash scripts/container-check.sh             (after scripts/test.sh: uses build/gtbuild)
#   bash scripts/container-check.sh --no-build  check the existing image $GTBUILD_IMAGE as it
#                                               is (steps 4-5 only, after a build of this commit)
#
# 1. installs buildah/podman/debootstrap (scripts/install-deps.sh --container-tools);
# 2. makes the base image debian:bookworm with debootstrap when it is missing
#    (kept in the container storage: later runs reuse it);
# 3. builds the Dockerfile (build stage: the gtbuild program alone, or with
#    GTBUILD_IMAGE_TESTS=1 the whole test suite, and with GTBUILD_IMAGE_REPRO=1
#    a second, byte-compared build; runtime stage: binary, runtime libraries,
#    configs);
# 4. checks the runtime image: `gtbuild --version` names this commit; ldd
#    finds every library; the --runtime package list is exactly what the
#    binary and its VCCS module (lib/gtbuild/gtbuild-vccs.so) link; no
#    compiler, no -dev package, no PCL visualization; no chromium; the
#    image's binary and module are byte-identical to the host's, both
#    unstripped and stripped: two builds in other directories, the
#    reproducible-build check of CI (when not, it names the packages whose
#    files made the binary and whose versions differ; allowed only if the
#    image rebuilt and byte-compared its binary itself, GTBUILD_IMAGE_REPRO=1);
# 5. runs the image on a demo dataset (gtbuild synth, plus the recorded
#    tests/data/kinect-moved) with the recordings mounted read-only, and
#    compares its labels and every other output file with the host build's:
#    byte-identical (dataset_stats.json: all but its "run" timing section).
#
# Environment: GTBUILD_GIT_COMMIT / GTBUILD_GIT_DESCRIBE (default: from git),
# GTBUILD_IMAGE (default gtbuild), GTBUILD_IMAGE_REPRO (default 0: no second
# build in the image, the host comparison proves it; 1: the Dockerfile's
# in-image rebuild, and a toolchain that differs from the host's is allowed),
# GTBUILD_IMAGE_TESTS (default 0: the build stage builds the program only, the
# host ran the suite; 1: the Dockerfile's default, the suite in the image too),
# CI_TIMES (a file: "step seconds" lines appended for .ci/run), GTBUILD_BASE_IMAGE (default
# debian:bookworm), GTBUILD_DEBIAN_MIRROR (default: the Debian archive that
# this machine's apt sources name), GTBUILD_BIN (default build/gtbuild),
# CONTAINERS_CONF (default: a file without default ulimits, since this
# sandbox forbids setrlimit).
set -euo pipefail
export LC_ALL=C  # sort, comm and join agree on the order
cd "$(dirname "$0")/.."
image=${GTBUILD_IMAGE:-gtbuild}
base=${GTBUILD_BASE_IMAGE:-debian:bookworm}
host_bin=$(readlink -f "${GTBUILD_BIN:-build/gtbuild}")
# The loadable modules beside it (the build tree's layout, CMakeLists.txt):
# VCCS always, the bag module when built with GTBUILD_ROSBAG (scripts/build.sh).
host_modules=("$(dirname "$host_bin")/lib/gtbuild/gtbuild-vccs.so")
[ -f "$(dirname "$host_bin")/lib/gtbuild/gtbuild-bag.so" ] && host_modules+=("$(dirname "$host_bin")/lib/gtbuild/gtbuild-bag.so")
logdir=$(dirname "$host_bin")  # the image build's log stays there
t_start=$(date +%s)
no_build=0
image_repro=${GTBUILD_IMAGE_REPRO:-0}
case "$image_repro" in 0 | 1) ;; *) echo "container-check.sh: GTBUILD_IMAGE_REPRO must be 0 or 1" >&2; exit 2 ;; esac
image_tests=${GTBUILD_IMAGE_TESTS:-0}
case "$image_tests" in 0 | 1) ;; *) echo "container-check.sh: GTBUILD_IMAGE_TESTS must be 0 or 1" >&2; exit 2 ;; esac
case "${1:-}" in
  "") ;;
  --no-build) no_build=1 ;;
  *) echo "container-check.sh: unknown argument '$1' (use --no-build or nothing)" >&2; exit 2 ;;
esac
say() { echo "container-check: $*"; }
fail() { echo "container-check: FAIL: $*" >&2; exit 1; }

work=$(mktemp -d "${TMPDIR:-/tmp}/gtbuild-container.XXXXXX")
containers=()
cleanup() {
  local c
  for c in "${containers[@]}"; do buildah rm "$c" >/dev/null 2>&1 || true; done
  chmod -R u+w "$work" 2>/dev/null || true
  rm -rf "$work"
}
trap cleanup EXIT

if [ -z "${CONTAINERS_CONF:-}" ]; then
  printf '[containers]\n# this sandbox forbids setrlimit: no default ulimits\ndefault_ulimits = []\n' >"$work/containers.conf"
  export CONTAINERS_CONF=$work/containers.conf
fi

# ------------------------------------------------------------ 1. tools, host binary
bash scripts/install-deps.sh --container-tools
t_tools=$(($(date +%s) - t_start))
[ -x "$host_bin" ] || fail "no host build at $host_bin: run scripts/test.sh first (or set GTBUILD_BIN)"
[ -f "${host_modules[0]}" ] || fail "no VCCS module ${host_modules[0]} beside the host build"
if [ -f "$(dirname "$host_bin")/CMakeCache.txt" ]; then
  cmake --build "$(dirname "$host_bin")" --target gtbuild -j"$(nproc)" >"$work/host-build.log" 2>&1 ||
    { tail -30 "$work/host-build.log"; fail "host build"; }
fi
# What is built: from git, or from the environment as in cmake/Version.cmake
# (then the host build and the image both take it from there).
commit=${GTBUILD_GIT_COMMIT:-$(git rev-parse HEAD)}
describe=${GTBUILD_GIT_DESCRIBE:-$(git describe --tags --always --dirty)}
epoch=$(git log -1 --format=%ct HEAD)

# ------------------------------------------------------------ 2. base image
debian_mirror() {
  local m=""
  if [ -f /etc/apt/sources.list.d/debian.sources ]; then
    m=$(awk '/^URIs:/ {for (i = 2; i <= NF; i++) if ($i !~ /security/) {print $i; exit}}' /etc/apt/sources.list.d/debian.sources)
  fi
  if [ -z "$m" ] && [ -f /etc/apt/sources.list ]; then
    m=$(awk '$1 == "deb" && $0 ~ / bookworm / && $0 !~ /security/ {for (i = 2; i <= NF; i++) if ($i ~ /^[a-z]+:\/\//) {print $i; exit}}' /etc/apt/sources.list)
  fi
  echo "${m:-http://deb.debian.org/debian}"
}

t0=$(date +%s)
if [ $no_build = 1 ]; then
  podman image exists "$image" || fail "--no-build: no image $image"
  say "--no-build: checking the existing image $image"
elif podman image exists "$base"; then
  say "base image $base present (cached)"
else
  mirror=${GTBUILD_DEBIAN_MIRROR:-$(debian_mirror)}
  say "making base image $base: debootstrap --variant=minbase bookworm from $mirror"
  rootfs=$work/rootfs
  debootstrap --variant=minbase bookworm "$rootfs" "$mirror" >"$work/debootstrap.log" 2>&1 ||
    { tail -30 "$work/debootstrap.log"; fail "debootstrap"; }
  # The same archive suites as this machine (bookworm, -updates, -security),
  # so that apt-get in the image installs the host's package versions.
  if [ -f /etc/apt/sources.list.d/debian.sources ] && [ -z "${GTBUILD_DEBIAN_MIRROR:-}" ]; then
    cp /etc/apt/sources.list.d/debian.sources "$rootfs/etc/apt/sources.list.d/debian.sources"
    rm -f "$rootfs/etc/apt/sources.list"
  else
    printf 'deb %s bookworm main\ndeb %s bookworm-updates main\n' "$mirror" "$mirror" >"$rootfs/etc/apt/sources.list"
  fi
  rm -rf "$rootfs"/var/lib/apt/lists/* "$rootfs"/var/cache/apt/*.bin "$rootfs"/var/cache/apt/archives/*.deb \
    "$rootfs/etc/resolv.conf" "$rootfs/etc/hostname"
  tar --numeric-owner -C "$rootfs" -c . | podman import --change 'CMD ["/bin/bash"]' - "$base" >/dev/null
  rm -rf "$rootfs"
fi
t_base=$(($(date +%s) - t0))

# ------------------------------------------------------------ 3. image build
t_image=0
if [ $no_build = 0 ]; then
  old_id=$(buildah images -q --noheading "$image" 2>/dev/null | sed -n 1,1p || true)
  say "building $image from Dockerfile (commit $commit, $describe); log: $logdir/container-bud.log"
  t0=$(date +%s)
  if ! buildah bud --isolation chroot --pull=never -f Dockerfile -t "$image" \
    --build-arg BASE_IMAGE="$base" \
    --build-arg GTBUILD_GIT_COMMIT="$commit" --build-arg GTBUILD_GIT_DESCRIBE="$describe" \
    --build-arg SOURCE_DATE_EPOCH="$epoch" --build-arg GTBUILD_IMAGE_REPRO="$image_repro" \
    --build-arg GTBUILD_IMAGE_TESTS="$image_tests" . >"$logdir/container-bud.log" 2>&1; then
    tail -60 "$logdir/container-bud.log"
    fail "buildah bud"
  fi
  t_image=$(($(date +%s) - t0))
  grep -E '^(repro-check:|[0-9]+% tests passed|Total Test time)' "$logdir/container-bud.log" | sed 's/^/  [image build] /'
  if [ "$image_repro" = 1 ]; then
    grep -q '^repro-check: OK' "$logdir/container-bud.log" || fail "the build stage did not report a byte-identical rebuild"
  fi
  new_id=$(buildah images -q --noheading "$image" | sed -n 1,1p)
  if [ -n "$old_id" ] && [ "$old_id" != "$new_id" ]; then buildah rmi "$old_id" >/dev/null 2>&1 || true; fi
fi

# ------------------------------------------------------------ 4. runtime image
t0=$(date +%s)
ctr=$(buildah from --pull=never "$image")
containers+=("$ctr")
inside() { buildah run --isolation chroot "$ctr" -- "$@"; }

size=$(podman image inspect --format '{{.Size}}' "$image")
say "runtime image $image: $((size / 1000000)) MB ($size bytes)"

# Provenance: the commit the host built, the version string git gives here.
inside gtbuild --version >"$work/version-image.txt"
"$host_bin" --version >"$work/version-host.txt"
sed 's/^/  [image] /' "$work/version-image.txt"
grep -qx "commit $commit" "$work/version-image.txt" || fail "gtbuild --version in the image does not name commit $commit"
grep -qx "gtbuild 0*[0-9.]*+$describe" "$work/version-image.txt" || fail "image version is not '...+$describe'"
cmp -s "$work/version-host.txt" "$work/version-image.txt" ||
  { diff "$work/version-host.txt" "$work/version-image.txt" || true; fail "host and image print different versions"; }

# Runtime libraries: none missing; the --runtime list is what the binary and its modules link.
inside sh -c 'ldd /opt/gtbuild/bin/gtbuild' >"$work/ldd-bin.txt"
cp "$work/ldd-bin.txt" "$work/ldd.txt"
module_counts=""
for m in "${host_modules[@]}"; do
  name=$(basename "$m")
  inside sh -c "ldd /opt/gtbuild/lib/gtbuild/$name" >"$work/ldd-$name.txt" || fail "no module $name in the image"
  cat "$work/ldd-$name.txt" >>"$work/ldd.txt"
  module_counts="$module_counts, $name $(grep -c '=>' "$work/ldd-$name.txt")"
done
if grep -q 'not found' "$work/ldd.txt"; then grep 'not found' "$work/ldd.txt"; fail "libraries missing in the runtime image"; fi
say "ldd: the binary loads $(grep -c '=>' "$work/ldd-bin.txt") shared libraries; its modules (loaded only when" \
  "needed: VCCS for Cluster.Method vccs, bag for ROS bags)${module_counts}; none missing"
# NEEDED entries (no binutils in the runtime image: read them on the host, same files)
needed=$(readelf -d "$host_bin" "${host_modules[@]}" | sed -n 's/.*(NEEDED).*\[\(.*\)\]/\1/p' | sort -u)
owners=$(for lib in $needed; do
  path=$(awk -v l="$lib" '$1 == l {print $3; exit}' "$work/ldd.txt")
  [ -n "$path" ] || fail "NEEDED $lib not resolved in the image"
  echo "$path"
done | inside sh -c 'while read -r p; do r=$(readlink -f "$p"); dpkg -S "$r" 2>/dev/null || dpkg -S "${r#/usr}"; done' |
  cut -d: -f1 | sort -u)
listed=$(bash scripts/install-deps.sh --runtime --list | sort -u)
base_ctr=$(buildah from --pull=never "$base")
containers+=("$base_ctr")
base_pkgs=$(buildah run --isolation chroot "$base_ctr" -- dpkg-query -W -f '${Package}\n' | sort -u)
missing_list=$(comm -23 <(echo "$owners") <(echo "$base_pkgs") | comm -23 - <(echo "$listed"))
unneeded_list=$(comm -13 <(echo "$owners") <(echo "$listed"))
[ -z "$missing_list" ] || fail "the program links libraries of packages not in install-deps.sh --runtime: $missing_list"
[ -z "$unneeded_list" ] || fail "install-deps.sh --runtime lists packages the program does not link: $unneeded_list"
say "runtime list = the packages of the NEEDED libraries of the binary and its modules: $(echo $listed)"

# Slim: no compiler, no -dev package, no PCL visualization / Qt / GL drivers.
inside sh -c 'dpkg-query -W -f "\${Package} \${Installed-Size}\n"' >"$work/image-packages.txt"
bad=$(grep -E '^(gcc|g\+\+|cpp|clang|binutils|cmake|make)(-[0-9]+)? |-dev |^libpcl-visualization|^chromium|^libvtk9.1-qt|^libqt5|^libgl1-mesa-dri |^libllvm' "$work/image-packages.txt" || true)
[ -z "$bad" ] || fail "the runtime image has packages it must not have: $bad"
inside sh -c 'for c in cc c++ gcc g++ cc1plus ld; do command -v $c || :; done' >"$work/compilers.txt"
[ ! -s "$work/compilers.txt" ] || fail "compiler in the runtime image: $(cat "$work/compilers.txt")"
say "no compiler, no -dev package, no visualization stack, no chromium; largest packages (kB installed):"
sort -k2 -rn "$work/image-packages.txt" | sed -n 1,8p | sed 's/^/    /'

# Reproducibility across host and image: the same toolchain gives the same
# bytes. The toolchain = the packages whose files went into the host's binary:
# the headers its objects include (the compiler's depfiles of gtbuild and its
# libraries, not of the tests), the libraries on its link line (the -dev
# symlinks and the files they point to), the compiler driver, cc1plus,
# assembler, linker, start files and default libraries. Other packages of the
# build stage (chromium for the tests, perl, apt...) may differ: they do not
# make the binary.
host_build=$(dirname "$host_bin")
toolchain_files() {
  find "$host_build"/CMakeFiles -path "$host_build/CMakeFiles/gtbuild*.dir/*" -name '*.o.d' -exec cat {} + |
    tr -s ' \\' '\n\n' | grep -E '^/(usr|lib)' || true
  cat "$host_build/CMakeFiles/gtbuild.dir/link.txt" "$host_build"/CMakeFiles/gtbuild_{vccs,bag}.dir/link.txt 2>/dev/null |
    tr ' ' '\n' |
    grep -E '^/(usr|lib)' || true
  local cxx
  cxx=$(sed -n '1s/ .*//p' "$host_build/CMakeFiles/gtbuild.dir/link.txt")
  command -v "$cxx" || echo "$cxx"
  command -v cmake
  local f
  for f in cc1plus as ld collect2; do f=$("$cxx" -print-prog-name=$f); command -v "$f" || echo "$f"; done
  for f in crt1.o Scrt1.o crti.o crtn.o crtbeginS.o crtendS.o libstdc++.so libstdc++.so.6 libgcc_s.so libgcc_s.so.1 \
    libgcc.a libc.so libc.so.6 libc_nonshared.a libm.so libm.so.6; do
    "$cxx" -print-file-name=$f
  done
}
toolchain_files | grep '^/' | sort -u >"$work/toolchain-files.txt"
# The owning packages, from dpkg's file lists in one pass (dpkg -S per file is
# minutes); the paths as given and resolved, with and without /usr (merged /usr).
{ cat "$work/toolchain-files.txt"; xargs -r -d '\n' realpath -e -q <"$work/toolchain-files.txt" || true; } |
  awk '{print} sub(/^\/usr\//, "/") {print}' | sort -u >"$work/toolchain-paths.txt"
grep -Fx -f "$work/toolchain-paths.txt" /var/lib/dpkg/info/*.list | sed 's|^/var/lib/dpkg/info/||; s|\.list:.*||; s|:.*||' |
  sort -u >"$work/toolchain-packages.txt" || true
[ -s "$work/toolchain-packages.txt" ] || fail "no package found for the files that made the host's binary ($host_build)"
for p in g++-12 gcc-12 binutils-x86-64-linux-gnu libc6-dev libstdc++-12-dev libpcl-dev; do
  grep -qx "$p" "$work/toolchain-packages.txt" || fail "toolchain package $p not among those of the host build's files: the list is wrong"
done
inside cat /opt/gtbuild/share/gtbuild/build-packages.txt | sort >"$work/build-packages.txt"
dpkg-query -W -f '${Package} ${Version}\n' | sort >"$work/host-packages.txt"
toolchain_diff=$(join -a 1 -e '(none)' -o 0,1.2,2.2 <(join -o 0,2.2 "$work/toolchain-packages.txt" "$work/host-packages.txt") \
  "$work/build-packages.txt" | awk '$2 != $3 {print $1 " " $2 " (host) " $3 " (image)"}')
n_toolchain=$(wc -l <"$work/toolchain-packages.txt")
inside cat /opt/gtbuild/bin/gtbuild >"$work/gtbuild-image"
strip -o "$work/gtbuild-host-stripped" "$host_bin"
# The build stage built the program in /src/build from sources in /src; the
# host built it in $host_build from sources in $PWD: other paths and path
# lengths. The same bytes, unstripped, is the reproducible-build check that CI
# runs (docs/ci.md); the runtime image's binary is its strip. The same for the
# VCCS module (`cmake --install --strip` strips it too).
image_hash=$(inside cat /opt/gtbuild/share/gtbuild/gtbuild-unstripped.sha256)
host_hash=$(sha256sum <"$host_bin" | cut -d' ' -f1)
same=1
[ "$image_hash" = "$host_hash" ] && cmp -s "$work/gtbuild-image" "$work/gtbuild-host-stripped" || same=0
module_hashes=""
for m in "${host_modules[@]}"; do
  name=$(basename "$m")
  inside cat "/opt/gtbuild/lib/gtbuild/$name" >"$work/module-image-$name"
  strip -o "$work/module-host-stripped-$name" "$m"
  image_module_hash=$(inside cat "/opt/gtbuild/share/gtbuild/${name%.so}-unstripped.sha256")
  host_module_hash=$(sha256sum <"$m" | cut -d' ' -f1)
  [ "$image_module_hash" = "$host_module_hash" ] && cmp -s "$work/module-image-$name" "$work/module-host-stripped-$name" ||
    same=0
  module_hashes="$module_hashes, $name image $image_module_hash host $host_module_hash"
done
if [ $same = 1 ]; then
  say "reproducible: the image's build (sources /src, build /src/build) and the host's (sources $PWD," \
    "build $host_build) made the same gtbuild, unstripped ($(stat -c %s "$host_bin") bytes, sha256 $host_hash)" \
    "and stripped (sha256 $(sha256sum <"$work/gtbuild-image" | cut -d' ' -f1)), and the same modules" \
    "(unstripped sha256${module_hashes})"
  if [ -z "$toolchain_diff" ]; then
    say "  (the $n_toolchain packages whose files made the binary have the same versions in the image and on the host)"
  else
    say "  (of the $n_toolchain packages whose files made the binary, these differ, without changing its bytes:"
    echo "$toolchain_diff" | sed -n 1,20p | sed 's/^/    /'
    say "  )"
  fi
elif [ -z "$toolchain_diff" ]; then
  fail "same toolchain, yet the image's gtbuild (unstripped sha256 $image_hash) differs from the host's ($host_hash)" \
    "or one of its modules from the host's (${module_hashes#, }): not reproducible"
elif [ "$image_repro" = 1 ]; then
  say "the image's binary differs from the host's, whose toolchain differs (the image rebuilt its binary" \
    "byte-identically, repro-check above):"
  echo "$toolchain_diff" | sed -n 1,20p | sed 's/^/    /'
else
  echo "$toolchain_diff" | sed -n 1,20p | sed 's/^/    /' >&2
  fail "the image's binary differs from the host's, and of the $n_toolchain packages that make it these differ" \
    "between host and image; the image did not rebuild it (GTBUILD_IMAGE_REPRO=0). Bring the host up to date" \
    "(apt-get upgrade), or run with GTBUILD_IMAGE_REPRO=1 (the in-image rebuild instead)"
fi
t_checks=$(($(date +%s) - t0))

# ------------------------------------------------------------ 5. demo dataset, host vs image
t0=$(date +%s)
data=$work/data
mkdir -p "$data" "$work/out-host" "$work/out-image"
if "$host_bin" synth --help >/dev/null 2>&1; then
  "$host_bin" --quiet synth --out "$data/synth" --reference "$work/reference" --seed 11 --sequences 2 --objects 3 --raw-share 0.5 >/dev/null
else
  say "no 'gtbuild synth' in this build: demo dataset = the recorded sequence only"
fi
cp -r tests/data/kinect-moved "$data/kinect-moved"
chmod -R a-w "$data"
# kinect-moved is a real recording whose camera moved: warn instead of failing it.
demo_set=(--set Motion.Action=warn --set Output.Clouds=true --set Output.Meshes=true)
"$host_bin" --quiet build "$data" --out "$work/out-host" "${demo_set[@]}" ||
  fail "host build of the demo dataset (exit $?)"
# The image sees the recordings at the host's path: the outputs name camera.json
# by the dataset path given (stats.json "camera.source"), the rest is relative.
buildah run --isolation chroot -v "$data:$data:ro" -v "$work/out-image:/out" "$ctr" -- \
  gtbuild --quiet build "$data" --out /out "${demo_set[@]}" || fail "image build of the demo dataset (exit $?)"
n_labels=$(find "$work/out-host" -path '*/labels/*.png' | wc -l)
[ "$n_labels" -gt 0 ] || fail "the host build wrote no label image"
n_clouds=$(find "$work/out-host" -path '*/clouds/*.pcd' | wc -l)
n_meshes=$(find "$work/out-host" -path '*/meshes/*.ply' | wc -l)
[ "$n_clouds" = "$n_labels" ] && [ "$n_meshes" = "$n_labels" ] ||
  fail "the host build wrote $n_labels label images but $n_clouds clouds and $n_meshes meshes"
[ -f "$work/out-host/coco.json" ] && [ -f "$work/out-host/report/index.html" ] || fail "no coco.json or report/index.html"
# Every output file, byte for byte; dataset_stats.json without its timing section.
strip_run() { sed "/^ \"run\": {/,/^ }/d" "$1"; }  # dump(1): the run section (times, paths) at indent 1
diffs=0
while IFS= read -r f; do
  rel=${f#"$work/out-host/"}
  case "$rel" in
    dataset_stats.json) cmp -s <(strip_run "$f") <(strip_run "$work/out-image/$rel") || { echo "  differs: $rel"; diffs=$((diffs + 1)); } ;;
    logs/* | .gtbuild*.lock | report/run.html) ;;  # run log, this run's times (docs/outputs.md), lock: not outputs
    *) cmp -s "$f" "$work/out-image/$rel" || { echo "  differs: $rel"; diffs=$((diffs + 1)); } ;;
  esac
done < <(find "$work/out-host" -type f | sort)
n_host=$(find "$work/out-host" -type f -not -path '*/logs/*' -not -name '.gtbuild*.lock' -not -path '*/report/run.html' | wc -l)
n_image=$(find "$work/out-image" -type f -not -path '*/logs/*' -not -name '.gtbuild*.lock' -not -path '*/report/run.html' | wc -l)
[ "$n_host" = "$n_image" ] || fail "host wrote $n_host files, the image $n_image"
[ $diffs = 0 ] || fail "$diffs output files differ between host and image"
grep -q "\"git_commit\": \"$commit\"" "$work/out-image/dataset_stats.json" ||
  fail "dataset_stats.json written in the image does not name commit $commit"
say "demo dataset: $n_labels label images, as many clouds and meshes, COCO, report ($n_host files) byte-identical between host and image; provenance names $commit"
# The VCCS module loads in the image (PCL from the runtime list) and clusters as on the host.
mkdir -p "$work/out-host-vccs" "$work/out-image-vccs"
vccs_set=(--set Motion.Action=warn --set Cluster.Method=vccs --set Output.Overlay=false --set Output.Report=false)
"$host_bin" --quiet build "$data" --out "$work/out-host-vccs" "${vccs_set[@]}" || fail "host vccs build of the demo dataset (exit $?)"
buildah run --isolation chroot -v "$data:$data:ro" -v "$work/out-image-vccs:/out" "$ctr" -- \
  gtbuild --quiet build "$data" --out /out "${vccs_set[@]}" || fail "image vccs build of the demo dataset (exit $?)"
n_vccs=0
while IFS= read -r f; do
  cmp -s "$f" "$work/out-image-vccs/${f#"$work/out-host-vccs/"}" || fail "vccs labels differ between host and image: ${f#"$work/out-host-vccs/"}"
  n_vccs=$((n_vccs + 1))
done < <(find "$work/out-host-vccs" -path '*/labels/*.png' | sort)
[ $n_vccs -gt 0 ] || fail "the host vccs build wrote no label image"
say "VCCS module: $n_vccs label images of Cluster.Method vccs byte-identical between host and image"
# The exit status comes through the container: kinect-moved fails by default (camera motion).
mkdir -p "$work/out-image-fail"
rc=0
buildah run --isolation chroot -v "$data:/data:ro" -v "$work/out-image-fail:/out" "$ctr" -- \
  gtbuild --quiet build /data --out /out >"$work/fail-run.log" 2>&1 || rc=$?
[ $rc = 1 ] || { cat "$work/fail-run.log"; fail "expected exit status 1 (kinect-moved: camera motion) from the image, got $rc"; }
grep -q kinect-moved "$work/fail-run.log" || fail "the failed sequence is not named on stderr"
say "exit status through buildah run: 1 with the moved-camera recording failing, as on the host"
t_demo=$(($(date +%s) - t0))

say "OK: tools ${t_tools} s, base image ${t_base} s, image build ${t_image} s, image checks ${t_checks} s, demo ${t_demo} s, total $(($(date +%s) - t_start)) s"
if [ -n "${CI_TIMES:-}" ]; then
  printf 'container-tools %s\nbase-image %s\nimage-build %s\nimage-checks %s\nimage-demo %s\n' "$t_tools" "$t_base" "$t_image" "$t_checks" "$t_demo" >>"$CI_TIMES"
fi
