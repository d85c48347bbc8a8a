#!/usr/bin/env bash
# The one list of gtbuild's system dependencies (Debian 12 "bookworm").
# Used by the README, .ci/run and the Dockerfile. Non-interactive, idempotent.
#
#   scripts/install-deps.sh                    build + test dependencies
#   scripts/install-deps.sh --compile          only what building the gtbuild program needs
#                                              (scripts/build.sh --program-only)
#   scripts/install-deps.sh --python           only what the Python loader (python/gtbuild) needs
#   scripts/install-deps.sh --runtime          only the shared libraries the program links
#   scripts/install-deps.sh --runtime-image    the Dockerfile's runtime stage: --runtime,
#                                              then purge what Debian's package dependencies
#                                              drag in but the program never loads (see
#                                              runtime_unused_pkgs; leaves dpkg with unmet
#                                              dependencies, so it refuses to run outside an
#                                              image build: GTBUILD_IMAGE_BUILD=1)
#   scripts/install-deps.sh --container-tools  CI-only tools that build and run the
#                                              image without a Docker engine (buildah,
#                                              podman, debootstrap for the base image);
#                                              used by scripts/container-check.sh, never
#                                              by the program or its tests
#   scripts/install-deps.sh MODE --list        print the packages of MODE, one a line
#   scripts/install-deps.sh --slurm-tools      CI-only tools of scripts/slurm-check.sh and
#                                              scripts/k8s-check.sh (a single-node Slurm, PyYAML),
#                                              never needed by the program or its tests
set -euo pipefail

mode=${1:-build}

# What building the gtbuild program needs (the Dockerfile's build stage without
# its tests: --compile).
compile_pkgs=(
  build-essential cmake pkg-config git ca-certificates
  libpcl-dev            # PCL: SupervoxelClustering (the VCCS module); PCD I/O: the tests' reference
  libeigen3-dev
  libopencv-core-dev libopencv-imgproc-dev
  libopencv-imgcodecs-dev  # the tests' and tools' reference codecs (gtbuild uses libpng, libjpeg); the configure looks for it
  libtbb-dev
  libpng-dev            # PNG decoding and encoding
  libdeflate-dev        # plain PNGs' inflate and the overlays' deflate, 2-3x zlib's speed (src/io/image_io.cpp)
  libjpeg62-turbo-dev   # JPEG rgb input, the report's thumbnails
  liblzf-dev            # LZF of binary_compressed PCD (the cloud output and input)
  libtiff-dev           # float depth (32-bit TIFF in metres) read through libtiff directly
  librosbag-storage-dev libsensor-msgs-dev  # ROS 1 bag input (GTBUILD_ROSBAG, on in scripts/build.sh; docs/input.md)
  nlohmann-json3-dev
  libcli11-dev
  libxxhash-dev         # content hashes of the manifest (incremental builds) and of mask edits
  libminizip-dev        # gtbuild edits import reads CVAT's zip download (zlib only)
)
# What the Python loader of the corpus (python/gtbuild) needs: numpy and OpenCV
# only (never torch). Not the binary's: the runtime image does not have them.
python_pkgs=(
  python3-numpy python3-opencv
)
# What the tests, benchmarks and CI's checks of the code need besides.
test_pkgs=(
  python3-pytest        # the loader's tests (ctest python.pytest, python/tests)
  libgtest-dev libgmock-dev
  libbenchmark-dev
  hyperfine             # benchmarks only: bench/startup.sh
  libspng-dev           # benchmarks only: bench/bench_png measures it against libpng and OpenCV
  clang-14 libclang-rt-14-dev  # CI: the ASan/UBSan/libFuzzer tree (scripts/sanitize.sh, scripts/fuzz.sh)
  chromium              # tests only: the HTML report is opened in headless chromium
                        # (~290 MB installed with its libraries; without it that test is skipped)
)
build_pkgs=("${compile_pkgs[@]}" "${python_pkgs[@]}" "${test_pkgs[@]}")

# Exactly the packages of the libraries the program links (the ELF NEEDED
# entries of the binary and of its VCCS module, lib/gtbuild/gtbuild-vccs.so,
# which brings PCL; libc6, libstdc++6 and libgcc-s1 are in every Debian image),
# all else comes as their dependencies. scripts/container-check.sh checks this
# against `ldd` in the runtime image: nothing missing, nothing listed in vain.
runtime_pkgs=(
  libopencv-core406 libopencv-imgproc406
  libtbb12 libxxhash0 libpng16-16 libdeflate0 libjpeg62-turbo liblzf1 libtiff6 libminizip1
  libpcl-segmentation1.13 libpcl-common1.13   # the VCCS module
  librosbag-storage4d librostime1d libroscpp-serialization0d libcpp-common0d  # GTBUILD_ROSBAG (console_bridge comes with rosbag_storage: the binary does not link it)
)

# Pulled in by Depends of libglx0 (via libopencv-core406), but never loaded by
# gtbuild: no library in the program's ldd closure links them, and we use no
# OpenGL. About 160 MB of the runtime image (docs/container.md).
runtime_unused_pkgs=(
  libgl1-mesa-dri libglx-mesa0 libllvm15 libz3-4               # Mesa GL drivers and their LLVM
)

# Not a dependency of gtbuild: what CI needs to build the OCI image and run it
# in chroot isolation (buildah), import a debootstrapped base image (podman).
container_tool_pkgs=(
  buildah podman debootstrap
)

# Not a dependency of gtbuild: a single-node Slurm (slurmctld, slurmd, the client
# commands) with munge authentication for scripts/slurm-check.sh, and PyYAML for
# scripts/k8s-check.sh to read the Kubernetes manifest. The daemons are started
# by those scripts only (Debian's service units are not used).
slurm_tool_pkgs=(
  slurm-wlm munge python3-yaml
)

case "$mode" in
  build|--build) pkgs=("${build_pkgs[@]}") ;;
  --compile) pkgs=("${compile_pkgs[@]}") ;;
  --python) pkgs=("${python_pkgs[@]}") ;;
  --runtime|--runtime-image) pkgs=("${runtime_pkgs[@]}") ;;
  --container-tools) pkgs=("${container_tool_pkgs[@]}") ;;
  --slurm-tools) pkgs=("${slurm_tool_pkgs[@]}") ;;
  *) echo "install-deps.sh: unknown mode '$mode' (use --compile, --python, --runtime, --runtime-image, --container-tools, --slurm-tools or nothing)" >&2; exit 2 ;;
esac
if [ "${2:-}" = "--list" ]; then
  printf '%s\n' "${pkgs[@]}"
  exit 0
fi
if [ "$mode" = --runtime-image ] && [ "${GTBUILD_IMAGE_BUILD:-}" != 1 ]; then
  echo "install-deps.sh: --runtime-image purges packages with unmet dependencies; it is for the" >&2
  echo "  Dockerfile's runtime stage only (GTBUILD_IMAGE_BUILD=1). On a machine use --runtime." >&2
  exit 2
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi

missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
export DEBIAN_FRONTEND=noninteractive
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps.sh: all ${#pkgs[@]} packages present"
else
  echo "install-deps.sh: installing ${missing[*]}"
  $SUDO apt-get update -q
  $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
fi

if [ "$mode" = --runtime-image ]; then
  unused=()
  for p in "${runtime_unused_pkgs[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" && unused+=("$p")
  done
  if [ ${#unused[@]} -gt 0 ]; then
    echo "install-deps.sh: purging ${#unused[@]} packages that gtbuild never loads: ${unused[*]}"
    dpkg --purge --force-depends "${unused[@]}"
  fi
  apt-get clean
  rm -rf /var/lib/apt/lists/* /var/cache/apt/*.bin /var/log/apt /var/log/dpkg.log
fi
