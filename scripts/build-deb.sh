#!/usr/bin/env bash
# scripts/build-deb.sh: the lugred Debian package. Configures a Release build installed under
# /usr (no tests, no benchmarks), builds it and runs `cpack -G DEB`; prints the .deb's path as
# the last line. Its Depends come from dpkg-shlibdeps. Install it with
#   apt-get install ./lugred_<version>_<arch>.deb
# usage: scripts/build-deb.sh [OUT_DIR]   (default out/deb; the build tree is build/deb)
set -euo pipefail
cd "$(dirname "$0")/.."
case "${1:-}" in -h|--help) sed -n '2,7p' "$0"; exit 0 ;; esac
OUT=${1:-out/deb}
B=${LUGRE_DEB_BUILD:-build/deb}
gen=(); command -v ninja >/dev/null && gen=(-G Ninja)
cmake -S . -B "$B" "${gen[@]}" -DCMAKE_BUILD_TYPE=Release -DCMAKE_INSTALL_PREFIX=/usr \
      -DLUGRE_BUILD_TESTS=OFF -DLUGRE_BUILD_BENCH=OFF -DLUGRE_PYTHON_CLIENT=OFF >/dev/null
cmake --build "$B" >/dev/null
mkdir -p "$OUT"
(cd "$B" && cpack -G DEB -B "$PWD/cpack" >/dev/null)
deb=$(ls -t "$B"/cpack/lugred_*.deb | head -n 1)
cp "$deb" "$OUT/"
echo "build-deb: $(dpkg-deb -f "$deb" Package Version Architecture Depends | tr '\n' ' ')" >&2
echo "$OUT/$(basename "$deb")"
