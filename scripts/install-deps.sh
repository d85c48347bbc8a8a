#!/usr/bin/env bash
# The one list of gtbuild's system dependencies (Debian 12 "bookworm").
# Used by the README, .ci/run and the Dockerfile. Non-interactive, idempotent.
#
#   scripts/install-deps.sh                    build + test dependencies
#   scripts/install-deps.sh --runtime          only the shared libraries the binary needs
#                                              (the Dockerfile's runtime stage)
#   scripts/install-deps.sh --container-tools  CI-only tools that build and run the
#                                              image without a Docker engine (buildah,
#                                              podman, debootstrap for the base image);
#                                              used by scripts/container-check.sh, never
#                                              by the program or its tests
set -euo pipefail

mode=${1:-build}

build_pkgs=(
  build-essential cmake pkg-config git ca-certificates
  libpcl-dev            # PCL: SupervoxelClustering, PCD I/O
  libeigen3-dev
  libopencv-core-dev libopencv-imgproc-dev libopencv-imgcodecs-dev
  libtbb-dev
  nlohmann-json3-dev
  libcli11-dev
  libgtest-dev libgmock-dev
  libbenchmark-dev
)

runtime_pkgs=(
  libpcl-io1.13 libpcl-segmentation1.13 libpcl-features1.13 libpcl-octree1.13 libpcl-common1.13
  libopencv-core406 libopencv-imgproc406 libopencv-imgcodecs406
  libtbb12
)

# Not a dependency of gtbuild: what CI needs to build the OCI image and run it
# in chroot isolation (buildah), import a debootstrapped base image (podman).
container_tool_pkgs=(
  buildah podman debootstrap
)

case "$mode" in
  build|--build) pkgs=("${build_pkgs[@]}") ;;
  --runtime) pkgs=("${runtime_pkgs[@]}") ;;
  --container-tools) pkgs=("${container_tool_pkgs[@]}") ;;
  *) echo "install-deps.sh: unknown mode '$mode' (use --runtime, --container-tools or nothing)" >&2; exit 2 ;;
esac

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi

missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps.sh: all ${#pkgs[@]} packages present"
  exit 0
fi
echo "install-deps.sh: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
$SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
