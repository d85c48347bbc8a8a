# gtbuild container: a build-and-test stage and a slim runtime stage.
#   docker build -t gtbuild .
#   docker run --rm -v /data:/data:ro -v /out:/out gtbuild build /data --out /out
FROM debian:bookworm AS build
WORKDIR /src
COPY scripts/install-deps.sh scripts/install-deps.sh
RUN bash scripts/install-deps.sh
COPY . .
ARG SOURCE_DATE_EPOCH
ARG GTBUILD_GIT_COMMIT=unknown
ARG GTBUILD_VERSION
ENV GTBUILD_GIT_COMMIT=${GTBUILD_GIT_COMMIT} SOURCE_DATE_EPOCH=${SOURCE_DATE_EPOCH}
RUN bash scripts/test.sh --no-install \
 && cmake --install build --prefix /opt/gtbuild --strip

FROM debian:bookworm AS runtime
COPY scripts/install-deps.sh /tmp/install-deps.sh
RUN bash /tmp/install-deps.sh --runtime && rm -rf /var/lib/apt/lists/* /tmp/install-deps.sh
COPY --from=build /opt/gtbuild /opt/gtbuild
ENV PATH=/opt/gtbuild/bin:$PATH
ENTRYPOINT ["gtbuild"]
CMD ["--help"]
