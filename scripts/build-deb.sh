#!/usr/bin/env bash
# scripts/build-deb.sh: lugred's Debian packages, built with debhelper (dh, CMake, Ninja):
#   liblugre0      the shared libraries liblugre-{sim,client,server}.so.0
#   liblugre-dev   headers, static libraries, .so links, pkg-config files, CMake package, schema
#   lugred         the daemon, lugred.service, its system user, /etc/default/lugred
#   lugre-tools    the CLI lugre, the controllers, the bridge's page, completions, man pages
#   lugre-fmu      the FMUs              } only when the install lays them out; skipped
#   lugre-matlab   the Octave/MATLAB client } (with a line saying so) otherwise
# and a -dbgsym package of each package with binaries (the debug symbols; the binaries are
# stripped). Prints each package's path, one a line, on stdout; progress goes to stderr.
# Install on a server with: apt-get install ./lugred_*.deb ./lugre-tools_*.deb (docs/debian.md)
#
# usage: scripts/build-deb.sh [OUT_DIR]   (default out/deb)
# The build happens in a copy of the source tree, $LUGRE_DEB_BUILD/src (default build/deb/src),
# with packaging/debian/ as its debian/ and the templates there filled in: the version is the one
# of project() in CMakeLists.txt (the only place it is kept), the changelog is made from it.
# Environment (each with a default):
#   LUGRE_DEB_MAINTAINER  Maintainer field ("Name <address>"); else $DEBFULLNAME <$DEBEMAIL>
#                         when both are set; else the project's address (below)
#   LUGRE_DEB_HOMEPAGE    Homepage field and the copyright file's Source
#   LUGRE_DEB_BUILD       build folder (default build/deb); its src/obj-* is kept between runs
#   SOURCE_DATE_EPOCH     the changelog's date (default: the last commit's, else CMakeLists.txt's)
set -euo pipefail
cd "$(dirname "$0")/.."
case "${1:-}" in -h|--help) sed -n '2,22p' "$0"; exit 0 ;; esac
ROOT=$PWD
OUT=${1:-out/deb}
B=${LUGRE_DEB_BUILD:-build/deb}
say() { printf 'build-deb: %s\n' "$*" >&2; }
die() { printf 'build-deb: FAIL: %s\n' "$*" >&2; exit 1; }

DEFAULT_MAINTAINER="lugred maintainers <maintainers@users.noreply.lugred.example>"
DEFAULT_HOMEPAGE="https://lugred.example/lugred"
if [ -n "${LUGRE_DEB_MAINTAINER:-}" ]; then MAINTAINER=$LUGRE_DEB_MAINTAINER
elif [ -n "${DEBFULLNAME:-}" ] && [ -n "${DEBEMAIL:-}" ]; then MAINTAINER="$DEBFULLNAME <$DEBEMAIL>"
else MAINTAINER=$DEFAULT_MAINTAINER; fi
HOMEPAGE=${LUGRE_DEB_HOMEPAGE:-$DEFAULT_HOMEPAGE}
[[ "$MAINTAINER" =~ ^[^\<\>]+\ \<[^@\<\>\ ]+@[^@\<\>\ ]+\>$ ]] \
  || die "the maintainer '$MAINTAINER' is not 'Name <user@host>' (LUGRE_DEB_MAINTAINER)"
[[ "$HOMEPAGE" =~ ^https?://[^/[:space:]]+ ]] || die "the homepage '$HOMEPAGE' is not a URL (LUGRE_DEB_HOMEPAGE)"
case "$MAINTAINER $HOMEPAGE" in *localhost*) die "no localhost in the maintainer or homepage" ;; esac

VERSION=$(sed -n 's/^project(lugred VERSION \([0-9][0-9.]*\).*/\1/p' CMakeLists.txt)
[ -n "$VERSION" ] || die "no 'project(lugred VERSION x.y.z' in CMakeLists.txt"
if [ -z "${SOURCE_DATE_EPOCH:-}" ]; then
  SOURCE_DATE_EPOCH=$(git log -1 --format=%ct 2>/dev/null || stat -c %Y CMakeLists.txt)
fi
export SOURCE_DATE_EPOCH
COMMIT=$(git rev-parse --short=12 HEAD 2>/dev/null || true)

# --- the source copy: everything but VCS data and build output; obj-* (the CMake build) stays --
SRC=$B/src
mkdir -p "$SRC"
find "$SRC" -mindepth 1 -maxdepth 1 ! -name 'obj-*' -exec rm -rf {} +
excl=(--exclude=./.git --exclude=./build --exclude=./out --exclude=node_modules --exclude=./debian)
case "$(realpath -m "$B")/" in "$ROOT"/*) excl+=(--exclude="./$(realpath -m --relative-to="$ROOT" "$B")") ;; esac
tar -C "$ROOT" "${excl[@]}" -cf - . | tar -C "$SRC" -xf -
cp -a packaging/debian "$SRC/debian"
fill() { sed -e "s|@MAINTAINER@|$MAINTAINER|g" -e "s|@HOMEPAGE@|$HOMEPAGE|g" "$1"; }
for t in "$SRC"/debian/*.in; do fill "$t" > "${t%.in}"; rm "$t"; done
{
  echo "lugred ($VERSION) unstable; urgency=medium"
  echo
  echo "  * Release $VERSION${COMMIT:+ (commit $COMMIT)}: see the project's history and docs/."
  echo
  echo " -- $MAINTAINER  $(LC_ALL=C date -u -R -d "@$SOURCE_DATE_EPOCH")"
} > "$SRC/debian/changelog"

# --- dpkg-buildpackage: binary packages only, unsigned; -nc keeps the CMake build of last time
rm -f "$B"/*.deb "$B"/*.buildinfo "$B"/*.changes
say "lugred $VERSION: dpkg-buildpackage in $SRC (log: $B/build.log); maintainer $MAINTAINER"
t0=$SECONDS
if ! (cd "$SRC" && dpkg-buildpackage -b -uc -us -nc -J"$(nproc)") > "$B/build.log" 2>&1; then
  tail -40 "$B/build.log" >&2
  die "dpkg-buildpackage failed (log: $B/build.log)"
fi
grep '^build-deb: ' "$B/build.log" >&2 || true   # the packages rules skipped, and why
say "built in $((SECONDS - t0)) s"

mkdir -p "$OUT"
for p in liblugre0 liblugre-dev lugred lugre-tools lugre-fmu lugre-matlab; do
  rm -f "$OUT/${p}_"*.deb "$OUT/${p}-dbgsym_"*.deb
done
debs=$(ls "$B"/*.deb)
[ -n "$debs" ] || die "dpkg-buildpackage made no package"
for d in $debs; do
  cp "$d" "$OUT/"
  say "$(dpkg-deb -f "$d" Package Version Architecture | tr '\n' ' ')"
  echo "$OUT/$(basename "$d")"
done
