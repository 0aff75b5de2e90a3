#!/usr/bin/env bash
# scripts/check-install.sh: lugred used from outside its tree, as a user would.
#   1. `cmake --install` of a build tree into a fresh temporary prefix;
#   2. examples/outside-controller copied out of the tree and built twice against that prefix:
#      with its Makefile (pkg-config --cflags --libs lugre-client) and with its CMakeLists.txt
#      (find_package(lugre), target lugre::client);
#   3. the installed lugred started on free loopback ports, both controllers run against it
#      (each must bring its capsule within 5 cm of the target), lugred stopped by its pid.
# usage: scripts/check-install.sh [BUILD_DIR]   (default build/default, built when missing)
set -euo pipefail
cd "$(dirname "$0")/.."
case "${1:-}" in -h|--help) sed -n '2,9p' "$0"; exit 0 ;; esac
B=${1:-build/default}
N=0
ok() { N=$((N + 1)); say "[ok] $*"; }
say() { printf 'check-install: %s\n' "$*"; }
fail() { printf 'check-install: FAIL: %s\n' "$*" >&2; exit 1; }
W=$(mktemp -d /tmp/lugre-install.XXXXXX)
PID=""
cleanup() {
  local rc=$?
  if [ -n "$PID" ] && kill -0 "$PID" 2>/dev/null; then kill "$PID"; wait "$PID" 2>/dev/null || true; fi
  [ "$rc" -ne 0 ] && [ -f "$W/lugred.log" ] && sed 's/^/  | /' "$W/lugred.log" >&2
  rm -rf "$W"
  exit "$rc"
}
trap cleanup EXIT

if [ ! -f "$B/build.ninja" ] && [ ! -f "$B/Makefile" ]; then
  cmake --preset default >/dev/null
fi
cmake --build "$B" >/dev/null
P=$W/prefix
cmake --install "$B" --prefix "$P" >/dev/null
for f in bin/lugred bin/lugre bin/lugre-dwell bin/lugre-position include/lugre/client.h \
         lib/liblugre-client.so.0 lib/liblugre-client.a lib/liblugre-sim.so.0 lib/liblugre-server.so.0 \
         lib/pkgconfig/lugre-client.pc lib/pkgconfig/lugre-sim.pc lib/pkgconfig/lugre-server.pc \
         lib/cmake/lugre/lugreConfig.cmake lib/cmake/lugre/lugreConfigVersion.cmake; do
  [ -e "$P/$f" ] || fail "cmake --install left no $f"
done
ok "cmake --install $B --prefix $P: programs, headers, libraries, pkg-config, CMake package"
soname=$(readelf -d "$P/lib/liblugre-client.so" | sed -n 's/.*SONAME.*\[\(.*\)\]/\1/p')
[ "$soname" = liblugre-client.so.0 ] || fail "liblugre-client's SONAME is '$soname'"
if nm -D --defined-only "$P/lib/liblugre-server.so" | awk '{print $3}' | grep -vq '^lugre_server_\|^LUGRE_'; then
  fail "liblugre-server.so exports more than include/lugre/server.h declares: $(nm -D --defined-only "$P/lib/liblugre-server.so" | awk '{print $3}' | grep -v '^lugre_server_' | head -3 | tr '\n' ' ')"
fi
ok "SONAME $soname; liblugre-server.so exports only lugre_server_* ($(nm -D --defined-only "$P/lib/liblugre-server.so" | grep -c ' T ') functions)"
# the FMUs (fmu/, docs/fmi.md), unless the build left them out (-DLUGRE_BUILD_FMU=OFF)
if grep -q '^LUGRE_BUILD_FMU:BOOL=ON' "$B/CMakeCache.txt"; then
  for f in share/lugre/fmu/lugre-capsule.fmu share/lugre/fmu/lugre-capsule-fmi2.fmu; do
    [ -s "$P/$f" ] || fail "cmake --install left no $f"
  done
  ok "the FMUs in share/lugre/fmu/"
fi

cp -r examples/outside-controller "$W/src"
export PKG_CONFIG_PATH=$P/lib/pkgconfig
say "pkg-config --libs lugre-client: $(pkg-config --libs lugre-client)"
# as a user runs it: the Makefile's own rpath, no LD_LIBRARY_PATH (the controller runs below)
make -s -C "$W/src" CFLAGS="-O2 -Wall -Wextra -Werror" controller
mv "$W/src/controller" "$W/controller-pkgconfig"
cmake -S "$W/src" -B "$W/cmake-build" -DCMAKE_PREFIX_PATH="$P" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$W/cmake-build" >/dev/null
ok "examples/outside-controller built outside the tree with pkg-config and with find_package(lugre)"

"$P/bin/lugred" --rpc 'tcp://127.0.0.1:*' --pub 'tcp://127.0.0.1:*' >"$W/ready" 2>"$W/lugred.log" &
PID=$!
for _ in $(seq 100); do grep -q '^rpc=' "$W/ready" 2>/dev/null && break; sleep 0.1; done
EP=$(sed -n 's/^rpc=\([^ ]*\).*/\1/p' "$W/ready")
[ -n "$EP" ] || fail "the installed lugred printed no readiness line"
"$W/controller-pkgconfig" --server "$EP" --target 1.0 || fail "the pkg-config controller missed its target"
LUGRE_SERVER=$EP "$W/cmake-build/controller" --target -0.5 --steps 500 || fail "the CMake controller missed its target"
ok "both outside controllers drove the installed lugred at $EP"
kill "$PID"; wait "$PID" || fail "lugred did not stop cleanly on SIGTERM"
PID=""
say "$N passed, 0 failed"
