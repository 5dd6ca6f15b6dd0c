# syntax=docker/dockerfile:1
# The armplan-server image. Build it from the repository's root (the context is the whole tree,
# less what .dockerignore leaves out):
#
#   docker build -f docker/Dockerfile -t armplan .
#   docker run --rm -p 8080:8080 -e ARMPLAN_WORKERS=2 armplan
#
# Two stages on Debian 12 (bookworm). "build" installs the build packages and builds the release
# preset and installs its runtime component (armplan-server, armplan-worker, the armplan CLI and
# libhsl.so) for /usr/local into a staging directory. The runtime stage holds the shared libraries
# those need (read off them with readelf -d / ldd and dpkg -S), curl for the HEALTHCHECK, and the
# staged files; it runs as an unprivileged user with the server as PID 1.
#
# No Docker engine runs where armplan is developed: docker/check-image (CI runs it) builds this file
# with buildah (`buildah bud --isolation chroot --format docker`, Debian 12 base images made with
# debootstrap), runs the image's server in a container (health check, a plan, SIGTERM under load,
# nothing written to the root) and exports it as an archive `docker load` takes. tests/deploy lints
# this file, checks its build packages against scripts/setup's, and every library the built
# binaries need against the runtime stage's packages.

FROM debian:12 AS build
# The build packages of scripts/setup (tests and benchmarks are not built in the image, so neither
# GoogleTest nor Google Benchmark is needed; git and curl are not used by the build). liblapack-dev
# and libblas-dev: Debian's ipopt.pc links -llapack -lblas, whose .so links coinor-libipopt-dev does
# not bring (found building on a plain bookworm root). nodejs and npm: the viewer's
# npm packages (three.js, esbuild; server/web/package-lock.json), bundled into armplan-server.
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
      build-essential cmake pkg-config nodejs npm \
      coinor-libipopt-dev liblapack-dev libblas-dev liburdfdom-dev libtinyxml-dev \
      libeigen3-dev nlohmann-json3-dev libspdlog-dev libcpp-httplib-dev libcli11-dev libtcmalloc-minimal4 \
 && rm -rf /var/lib/apt/lists/*
WORKDIR /src
COPY . .
# A CA bundle for an npm registry reached through a TLS-inspecting proxy, as a path inside the build
# (mounted there by the builder: docker/check-image passes the host's with buildah bud --volume);
# empty, the default, adds none. Node.js reads the variable; npm's own CA list stays as it is.
ARG NODE_EXTRA_CA_CERTS=
RUN npm ci --prefix server/web --no-audit --no-fund --loglevel=error
# Parallel compile jobs; empty means every core of the builder.
ARG JOBS=
# The project's install rules (component "runtime") lay out bin/armplan-server, bin/armplan-worker,
# bin/armplan and lib/libhsl.so (armplan's LDL' behind Ipopt's MA27 interface, which Ipopt
# dlopen()s by that name). Staged under /staging with the prefix /usr/local, copied below.
RUN cmake --preset release -DARMPLAN_BUILD_TESTS=OFF -DARMPLAN_BUILD_BENCH=OFF \
 && cmake --build --preset release -j "${JOBS:-$(nproc)}" \
 && DESTDIR=/staging cmake --install build/release --component runtime --prefix /usr/local

FROM debian:12-slim
# Runtime libraries, by what the binaries link (NEEDED): armplan-server libcpp-httplib.so.0.11,
# libspdlog.so.1.10, libfmt.so.9; armplan-worker libipopt.so.1 (which brings MUMPS, BLAS, LAPACK);
# URDF arms liburdfdom_model.so.3.0, libconsole_bridge.so.1.0, libtinyxml.so.2.6.2;
# the planning executables libtcmalloc_minimal.so.4 (the top-level CMakeLists.txt says why);
# the CLI libssl.so.3 and libcrypto.so.3 (its client reads https itself);
# all libstdc++.so.6 (libc6 and libgcc-s1 are in every Debian root); libhsl.so needs only those.
# curl: the HEALTHCHECK below. The user has a fixed numeric id so that Kubernetes' runAsNonRoot can
# verify it (deploy/k8s uses the same 10001).
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
      coinor-libipopt1v5 libcpp-httplib0.11 libspdlog1.10 libfmt9 libstdc++6 libtcmalloc-minimal4 libssl3 \
      liburdfdom-model3.0 liburdfdom-world3.0 liburdfdom-sensor3.0 liburdfdom-model-state3.0 \
      libconsole-bridge1.0 libtinyxml2.6.2v5 curl \
 && rm -rf /var/lib/apt/lists/* \
 && groupadd --system --gid 10001 armplan \
 && useradd --system --uid 10001 --gid 10001 --no-create-home --home-dir /nonexistent \
      --shell /usr/sbin/nologin armplan
# armplan-server starts armplan-worker from its own directory (/proc/self/exe): both land in
# /usr/local/bin. libhsl.so lands in /usr/local/lib, a directory of Debian's library path
# (/etc/ld.so.conf.d/libc.conf): ldconfig puts it in the cache, where Ipopt's dlopen("libhsl.so")
# finds it whatever the executables' RPATH says.
COPY --from=build /staging/usr/local/ /usr/local/
RUN ldconfig
# The server's own variables (armplan-server --help). ARMPLAN_WORKERS is left to the deployment:
# the default is the number of cores the kernel reports, which in a container is the host's, not
# the container's CPU share -- set it to the CPUs the container may use (one worker = one core).
# ARMPLAN_WORKER_NICE=2: in the container the workers share the CPUs with the server's own threads
# alone, which then preempt planning as soon as a request or an answer wakes them (the edge's p90
# with every core planning: docs/performance.md).
ENV ARMPLAN_HOST=0.0.0.0 \
    ARMPLAN_PORT=8080 \
    ARMPLAN_WORKER_NICE=2
USER 10001:10001
EXPOSE 8080
# Liveness: /healthz answers 200 as long as the HTTP server runs (/readyz is readiness, see compose).
HEALTHCHECK --interval=10s --timeout=3s --start-period=5s --retries=3 \
  CMD curl -fsS --max-time 2 -o /dev/null "http://127.0.0.1:${ARMPLAN_PORT}/healthz" || exit 1
# Exec form: the server is PID 1 and receives SIGTERM itself; it then drains (503 on /readyz and new
# plans, admitted plans finish within ARMPLAN_DRAIN_TIMEOUT_MS) and exits 0. It reaps its workers.
STOPSIGNAL SIGTERM
ENTRYPOINT ["/usr/local/bin/armplan-server"]
