# pdr-server image: build on debian:bookworm, run on debian:bookworm-slim with only the runtime
# libraries (SQLite, and libpq for the PostgreSQL store). Build from the repository root:
#   podman build --format docker -t localhost/pdr-server -f deploy/Dockerfile .
# (--format docker keeps the HEALTHCHECK; Docker needs no flag.)

FROM debian:bookworm AS build
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
      build-essential cmake ninja-build pkg-config \
      libboost1.81-dev nlohmann-json3-dev libeigen3-dev libsqlite3-dev libpq-dev zlib1g-dev \
 && rm -rf /var/lib/apt/lists/*
WORKDIR /src
# Only what the three release targets need, so that edits to tests/docs keep the layer cache.
COPY CMakeLists.txt CMakePresets.json ./
COPY core core
COPY proto proto
COPY storage storage
COPY clients clients
COPY server server
# docs/openapi.json is compiled into the server (served at /v1/openapi.json).
COPY docs docs
# A fresh build tree each time the sources change (the layer cache covers unchanged sources).
# Not a persistent cache mount: ninja trusts mtimes, and a source edited while an earlier build
# was compiling it can be older than that build's object, which then silently stays stale.
RUN cmake --preset release -DPDR_BUILD_TESTS=OFF -DPDR_BUILD_BENCHMARKS=OFF \
 && cmake --build --preset release --target pdr-server pdr-replay pdr-track \
 && mkdir -p /out \
 && cp build/release/server/pdr-server build/release/clients/replay/pdr-replay \
       build/release/clients/track/pdr-track /out/ \
 && strip /out/*

FROM debian:bookworm-slim
# tini is PID 1: it forwards SIGTERM to pdr-server (graceful shutdown) and reaps zombies, so
# the image stops cleanly without `--init`.
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends libsqlite3-0 libpq5 tini \
 && rm -rf /var/lib/apt/lists/* \
 && groupadd --system --gid 10001 pdr \
 && useradd --system --uid 10001 --gid pdr --home-dir /var/lib/pdr --shell /usr/sbin/nologin pdr \
 && install -d -o pdr -g pdr -m 0750 /var/lib/pdr
COPY --from=build /out/ /usr/local/bin/
COPY deploy/image/pdr-entrypoint deploy/image/pdr-healthcheck /usr/local/bin/
# Fails the build if a runtime library is missing from this stage.
RUN ! ldd /usr/local/bin/pdr-server /usr/local/bin/pdr-replay /usr/local/bin/pdr-track | grep 'not found'

# Every server option is also an environment variable (see pdr-server --help). The grace
# period stays under the 10 s a container engine waits between SIGTERM and SIGKILL.
ENV PDR_LISTEN=0.0.0.0:8080 \
    PDR_DATA_DIR=/var/lib/pdr \
    PDR_SHUTDOWN_GRACE_S=8
VOLUME /var/lib/pdr
WORKDIR /var/lib/pdr
USER pdr:pdr
EXPOSE 8080
STOPSIGNAL SIGTERM
HEALTHCHECK --interval=30s --timeout=5s --start-period=10s --retries=3 CMD ["pdr-healthcheck"]
ENTRYPOINT ["/usr/bin/tini", "--", "pdr-entrypoint"]
CMD []
