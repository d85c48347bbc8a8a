# gtbuild container image: a build-and-test stage and a slim runtime stage.
# CI builds and runs it for real (scripts/container-check.sh, buildah; see
# docs/container.md). The steps are the script calls CI runs on the host.
#
#   docker build -t gtbuild \
#     --build-arg GTBUILD_GIT_COMMIT=$(git rev-parse HEAD) \
#     --build-arg GTBUILD_GIT_DESCRIBE=$(git describe --tags --always --dirty) \
#     --build-arg SOURCE_DATE_EPOCH=$(git log -1 --format=%ct) .
#   docker run --rm --user $(id -u):$(id -g) -v /recordings:/data:ro -v /dataset:/out \
#     gtbuild build /data --out /out
#
# .git is not in the build context (.dockerignore): the build args carry the
# provenance that `gtbuild --version` and dataset_stats.json report.
ARG BASE_IMAGE=debian:bookworm

# ---------------------------------------------------------------- build + test
FROM ${BASE_IMAGE} AS build
WORKDIR /src
# 1 (the default): the build stage installs the test dependencies too and runs
# the whole test suite (scripts/test.sh). CI passes 0: it has run the same
# suite on the host with the same toolchain and compares the image's binary
# with the host's, byte for byte (docs/ci.md); then only the program is built.
ARG GTBUILD_IMAGE_TESTS=1
COPY scripts/install-deps.sh scripts/install-deps.sh
RUN if [ "$GTBUILD_IMAGE_TESTS" = 1 ]; then bash scripts/install-deps.sh; \
    else bash scripts/install-deps.sh --compile; fi
COPY . .
ARG SOURCE_DATE_EPOCH
ARG GTBUILD_GIT_COMMIT
ARG GTBUILD_GIT_DESCRIBE
ARG GTBUILD_VERSION
# 1: the binary is built a second time in other directories and must be
# byte-identical. scripts/container-check.sh (CI) passes 0: this build stage is
# itself the second build, in other directories than the host's, and the check
# compares its binary with the host's (docs/ci.md).
ARG GTBUILD_IMAGE_REPRO=1
# The build (with the test suite, or the program alone); then the
# reproducibility rebuild; then the stripped install, with the hash of the
# unstripped binary (and of each module) and the list of the packages (and versions) it was built with.
RUN if [ "$GTBUILD_IMAGE_TESTS" = 1 ]; then bash scripts/test.sh --no-install; \
    else bash scripts/build.sh --program-only; fi \
 && if [ "$GTBUILD_IMAGE_REPRO" = 1 ]; then bash scripts/repro-check.sh --reference build/gtbuild; \
    else echo "repro-check: skipped in the image (GTBUILD_IMAGE_REPRO=$GTBUILD_IMAGE_REPRO)"; fi \
 && cmake --install build --prefix /opt/gtbuild --strip \
 && sha256sum build/gtbuild | cut -d' ' -f1 > /opt/gtbuild/share/gtbuild/gtbuild-unstripped.sha256 \
 && for m in build/lib/gtbuild/*.so; do n=$(basename "$m" .so); \
      sha256sum "$m" | cut -d' ' -f1 > "/opt/gtbuild/share/gtbuild/$n-unstripped.sha256"; done \
 && dpkg-query -W -f '${Package} ${Version}\n' > /opt/gtbuild/share/gtbuild/build-packages.txt

# ---------------------------------------------------------------- runtime
FROM ${BASE_IMAGE} AS runtime
COPY scripts/install-deps.sh /tmp/install-deps.sh
RUN GTBUILD_IMAGE_BUILD=1 bash /tmp/install-deps.sh --runtime-image && rm /tmp/install-deps.sh
COPY --from=build /opt/gtbuild /opt/gtbuild
ARG GTBUILD_GIT_COMMIT
ARG GTBUILD_GIT_DESCRIBE
LABEL org.opencontainers.image.title="gtbuild" \
      org.opencontainers.image.description="ground-truth labels for RGB-D segmentation from recorded acquisition sequences" \
      org.opencontainers.image.revision="${GTBUILD_GIT_COMMIT}" \
      org.opencontainers.image.version="${GTBUILD_GIT_DESCRIBE}"
ENV PATH=/opt/gtbuild/bin:$PATH
WORKDIR /
ENTRYPOINT ["gtbuild"]
CMD ["--help"]
