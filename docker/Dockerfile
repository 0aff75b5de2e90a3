# lugred image: a build stage with the -dev packages that builds the project's Debian packages
# (scripts/build-deb.sh: debhelper, packaging/debian/), and a runtime stage that installs two of
# them, lugred and lugre-tools, with apt-get (which brings the runtime libraries their Depends
# name), a non-root user and volumes for the state folder and for keys.
#
#   docker build -f docker/Dockerfile -t lugred .            (from the repository root)
#   podman build --format docker -f docker/Dockerfile --ignorefile docker/Dockerfile.dockerignore \
#                --build-arg BASE=localhost/lugred-base:bookworm-... -t lugred .
#
# BASE is any Debian 12 image: debian:bookworm-slim from a registry, or the debootstrap image
# that docker/base-image.sh imports where there is no registry (docker/ci.sh does that).
# podman needs --format docker to keep the HEALTHCHECK (the OCI image format has none).
ARG BASE=debian:bookworm-slim

FROM ${BASE} AS build
ARG DEBIAN_FRONTEND=noninteractive
# The build packages of scripts/deps.sh, less the test, benchmark and Python-client ones:
# protoc embeds the schema for lugre bridge and MCAP; libwebsockets and cJSON are the bridge's;
# npm builds its web page (npm ci from the committed package-lock.json); debhelper makes the
# packages (packaging/debian/control's Build-Depends lists the same).
RUN apt-get update \
 && apt-get install -y --no-install-recommends \
      build-essential cmake ninja-build pkg-config file debhelper \
      libsundials-dev libzmq3-dev libprotobuf-c-dev protobuf-c-compiler libsodium-dev libsystemd-dev \
      protobuf-compiler libwebsockets-dev libcjson-dev libcminpack-dev nodejs npm \
 && rm -rf /var/lib/apt/lists/*
WORKDIR /src
# The source tree, less what docker/Dockerfile.dockerignore leaves out (.git, build/, out/,
# docker/ but for the three scripts the runtime stage takes). The build goes to /build, so even a
# build/ that slipped in (a builder that reads no ignore file) changes nothing.
COPY . .
# Debian's build flags (-O2, hardening) with the project's -Werror; binaries stripped, their
# debug symbols in the -dbgsym packages (left in the build stage).
RUN LUGRE_DEB_BUILD=/build bash scripts/build-deb.sh /out && ls -l /out

FROM ${BASE}
ARG DEBIAN_FRONTEND=noninteractive
COPY --from=build /out/ /tmp/deb/
# The user first, with the uid the Kubernetes manifests name (10001): the package's sysusers.d
# entry then finds it there. The daemon and the CLI (the health check's) with the runtime
# libraries their Depends name (dpkg-shlibdeps): nothing else. No systemd runs here, so the
# package's unit is installed but unused; the entry point starts lugred.
RUN useradd --uid 10001 --user-group --no-create-home --no-log-init \
      --home-dir /var/lib/lugred --shell /usr/sbin/nologin lugred \
 && apt-get update \
 && apt-get install -y --no-install-recommends /tmp/deb/lugred_*.deb /tmp/deb/lugre-tools_*.deb \
 && rm -rf /tmp/deb /var/lib/apt/lists/* /var/cache/apt/archives/*.deb /var/log/apt /var/log/dpkg.log \
 && mkdir -p /var/lib/lugred /etc/lugred/keys /etc/lugre/keys /var/lib/lugre-monitor \
 && chown lugred:lugred /var/lib/lugred /etc/lugred/keys /etc/lugre/keys /var/lib/lugre-monitor \
 && chmod 0750 /var/lib/lugred && chmod 0700 /etc/lugred/keys /etc/lugre/keys
COPY docker/lugred-entrypoint docker/lugred-health docker/lugred-keys-init /usr/local/bin/
# Fails the build when the package's Depends missed a library the binaries need.
RUN chmod 0755 /usr/local/bin/lugred-entrypoint /usr/local/bin/lugred-health \
      /usr/local/bin/lugred-keys-init \
 && if ldd /usr/bin/lugred /usr/bin/lugre /usr/bin/lugre-dwell /usr/bin/lugre-position \
      | grep 'not found'; then exit 1; fi \
 && lugred --version && lugre --version

# Bound on all interfaces inside the container. With CURVE keys in /etc/lugred/keys (made by
# lugred-keys-init) the entry point turns CURVE on; without them a lugred that has CURVE refuses
# 0.0.0.0 unless LUGRED_INSECURE=1. Publish the ports on 127.0.0.1 or a private network.
ENV LUGRED_RPC=tcp://0.0.0.0:5555 \
    LUGRED_PUB=tcp://0.0.0.0:5556
EXPOSE 5555 5556
# /var/lib/lugred: the state folder (lugred's --state-dir, set by the entry point when lugred
# has it). /etc/lugred/keys: the daemon's CURVE keys and allowlist. (/etc/lugre/keys, for client
# containers' keys, and /var/lib/lugre-monitor, for compose's monitor, are owned by lugred so
# that volumes mounted there start writable.)
VOLUME ["/var/lib/lugred", "/etc/lugred/keys"]
WORKDIR /var/lib/lugred
USER lugred:lugred
# Asks the daemon itself: `lugre --server tcp://127.0.0.1:5555 --timeout 2000 --retries 0 stats`
# (with the health check's own monitor key when CURVE is on; see docker/lugred-health).
HEALTHCHECK --interval=30s --timeout=5s --start-period=5s --retries=3 CMD ["lugred-health"]
# lugred handles SIGTERM itself (clean stop, exit 0), so it can be PID 1: the entry point sets
# the state folder and the keys (above), then execs lugred with the arguments given.
STOPSIGNAL SIGTERM
ENTRYPOINT ["lugred-entrypoint"]
