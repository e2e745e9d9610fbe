# The hoidini-server image: the HTTP job service (docs/http-api.md) with its embedded model, on
# Debian 12. docs/deploy.md describes running it.
#
#   docker build -f docker/Dockerfile -t hoidini-server .        (from the repository's root)
#   podman build --format docker -f docker/Dockerfile -t hoidini-server .
#
# podman needs --format docker: the OCI format has no HEALTHCHECK. Build arguments:
#   BASE     the Debian 12 image both stages start from (default debian:12)
#   NATIVE   ON compiles for the build machine's CPU (-march=native; HOIDINI_NATIVE): faster, but
#            the image then runs only on CPUs with the same instructions. Default OFF.
#
# Stages:
#   runtime-base       the runtime libraries, the user, the entrypoint and the health check
#   runtime-from-host  runtime-base with a tree that `cmake --install` made on a Debian 12 host,
#                      given as the build context named `install` (`--build-context install=DIR`);
#                      tests/docker/test_container.py builds this target, to skip the compilation
#   build              the project's scripts/install-deps, then a build and `cmake --install`
#   runtime            (the default) runtime-base with the tree the build stage installed

ARG BASE=debian:12

FROM ${BASE} AS runtime-base
# The packages install only when missing, so a base that has them all needs no network.
COPY docker/runtime-packages.txt /tmp/runtime-packages.txt
RUN set -eu; \
    missing=""; \
    for p in $(sed 's/#.*//' /tmp/runtime-packages.txt); do \
      dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"; \
    done; \
    if [ -n "$missing" ]; then \
      apt-get update -qq; \
      DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $missing; \
      rm -rf /var/lib/apt/lists/*; \
    fi; \
    rm /tmp/runtime-packages.txt
RUN groupadd --gid 10001 hoidini \
 && useradd --uid 10001 --gid hoidini --home-dir /data --no-create-home --shell /usr/sbin/nologin hoidini \
 && install -d -o hoidini -g hoidini -m 0750 /data
COPY docker/entrypoint /usr/local/bin/hoidini-entrypoint
COPY docker/healthcheck /usr/local/bin/hoidini-healthcheck
ENV PATH=/opt/hoidini/bin:$PATH \
    HOIDINI_HOST=0.0.0.0 \
    HOIDINI_PORT=8080
VOLUME /data
WORKDIR /data
EXPOSE 8080
USER hoidini
# /healthz answers as soon as the port is bound (the model loads after); /readyz tells readiness.
HEALTHCHECK --interval=30s --timeout=5s --start-period=10s --retries=3 CMD ["hoidini-healthcheck"]
# SIGTERM drains: running jobs get $HOIDINI_SHUTDOWN_GRACE (25 s) to finish, so stop with a longer
# timeout than docker's 10 s (docker stop -t 35; compose's stop_grace_period).
STOPSIGNAL SIGTERM
ENTRYPOINT ["hoidini-entrypoint"]

FROM runtime-base AS runtime-from-host
COPY --from=install --chown=root:root . /opt/hoidini/

FROM ${BASE} AS build
WORKDIR /src
# The dependencies first, in a layer of their own that source changes leave cached. install-deps
# also runs `npm ci` for the test tools (tests/js, tests/openapi) and for the web page's pinned
# three.js (client/web), which need their lock files.
COPY scripts/install-deps scripts/
COPY tests/js/package.json tests/js/package-lock.json tests/js/
COPY tests/openapi/package.json tests/openapi/package-lock.json tests/openapi/
COPY client/web/package.json client/web/package-lock.json client/web/
RUN scripts/install-deps
# What the build reads: the sources, the model, the body and object assets, the installed scripts and
# the web page (its node_modules from the npm ci above stay: .dockerignore keeps the host's out).
COPY CMakeLists.txt ./
COPY core core
COPY api api
COPY tools tools
COPY server server
COPY models models
COPY assets assets
COPY scripts scripts
COPY client/web client/web
ARG NATIVE=OFF
RUN cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DHOIDINI_BUILD_TESTS=OFF -DHOIDINI_NATIVE=${NATIVE} \
 && cmake --build build \
 && cmake --install build --prefix /opt/hoidini

FROM runtime-base AS runtime
COPY --from=build /opt/hoidini /opt/hoidini
