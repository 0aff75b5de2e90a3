#!/usr/bin/env bash
# scripts/check-deb.sh: lugred's Debian packages checked as a Debian maintainer and a server's
# administrator would check them (CI runs it):
#   1. builds them: scripts/build-deb.sh OUT;
#   2. lintian on each: fails on any error, and on any warning that packaging/debian/ does not
#      override (each override there says why it is kept); every installed binary stripped,
#      its debug symbols (by build id) in a -dbgsym package;
#   3. lugred.service from the package: `systemd-analyze verify`, and `systemd-analyze security
#      --offline`, whose exposure must not pass LUGRE_DEB_MAX_EXPOSURE (default 2.0: "OK");
#   4. in a fresh Debian 12 container (podman, the base image of docker/base-image.sh; the
#      mirror is reached for the dependencies, lugred and its clients talk on loopback only):
#      scripts/check-deb-inside.sh installs the packages with apt-get, runs lugred as its unit
#      does, drives a session with the installed CLI, and purges them again.
# Run as root (rootful podman, debootstrap). Exits non-zero with a FAIL line on any failure.
# usage: scripts/check-deb.sh [OUT_DIR]   (default out/deb)
# Environment: LUGRE_CI_CACHE (default /var/cache/lugred-ci): the base image's tar;
# LUGRE_CHECK_DEB_DEV=0 leaves liblugre-dev out of the container (its Depends pull in
# libsundials-dev, and with it MPI and PETSc); the maintainer/homepage variables of build-deb.sh.
set -euo pipefail
cd "$(dirname "$0")/.."
case "${1:-}" in -h|--help) sed -n '2,18p' "$0"; exit 0 ;; esac
ROOT=$PWD
OUT=$(realpath -m "${1:-out/deb}")
CACHE=${LUGRE_CI_CACHE:-/var/cache/lugred-ci}
MAX_EXPOSURE=${LUGRE_DEB_MAX_EXPOSURE:-2.0}
T0=$SECONDS
W=$(mktemp -d /tmp/lugre-check-deb.XXXXXX)
CN=lugre-check-deb-$$
say() { printf 'check-deb: %s\n' "$*"; }
fail() { printf 'check-deb: FAIL: %s\n' "$*" >&2; exit 1; }
cleanup() {
  local rc=$?
  command -v podman > /dev/null && timeout 60 podman rm -f "$CN" > /dev/null 2>&1 || true
  rm -rf "$W"
  exit "$rc"
}
trap cleanup EXIT
[ "$(id -u)" -eq 0 ] || fail "run as root (rootful podman and debootstrap need it)"

# --- tools: the packaging ones of scripts/deps.sh, and what docker/ci.sh installs for podman --
need=()
for p in debhelper lintian systemd podman debootstrap runc; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || need+=("$p")
done
if [ ${#need[@]} -gt 0 ]; then
  say "installing ${need[*]}"
  timeout 300 apt-get update -qq || fail "apt-get update failed"
  DEBIAN_FRONTEND=noninteractive timeout 600 apt-get install -y -qq --no-install-recommends \
    "${need[@]}" > "$W/apt.log" 2>&1 || { tail -20 "$W/apt.log"; fail "apt-get install ${need[*]} failed"; }
fi

# --- 1. the packages ----------------------------------------------------------------------------
t=$SECONDS
mapfile -t debs < <(bash scripts/build-deb.sh "$OUT") || fail "scripts/build-deb.sh failed"
[ ${#debs[@]} -ge 4 ] || fail "scripts/build-deb.sh made ${#debs[@]} packages: ${debs[*]}"
names=()
for d in "${debs[@]}"; do names+=("$(dpkg-deb -f "$d" Package)"); done
say "[ok] built in $((SECONDS - t)) s: ${names[*]}"

# --- 2. lintian -----------------------------------------------------------------------------
t=$SECONDS
# One run for all (lintian's start-up is most of its time). --fail-on would count the
# overridden tags that --show-overrides shows, so the tags decide instead.
lintian --fail-on none --show-overrides "${debs[@]}" > "$W/lintian.txt" 2>&1 \
  || { cat "$W/lintian.txt"; fail "lintian could not check the packages"; }
bad=0
for n in "${names[@]}"; do
  count() { grep -c "^$1: ${n}[: ]" "$W/lintian.txt" || true; }
  say "lintian $n: $(count E) errors, $(count W) warnings, $(count I) info, $(count O) overridden"
  grep "^[EWO]: ${n}[: ]" "$W/lintian.txt" | sed 's/^/  /' || true
  [ "$(count E)" -eq 0 ] && [ "$(count W)" -eq 0 ] || bad=$((bad + 1))
done
[ "$bad" -eq 0 ] || fail "lintian: $bad packages with errors or warnings not overridden"
say "[ok] lintian: no error, no warning not overridden, in ${#debs[@]} packages ($((SECONDS - t)) s)"

# --- 2b. stripped, with the debug symbols in the -dbgsym packages ------------------------------
A=$W/all
for d in "${debs[@]}"; do dpkg-deb -x "$d" "$A"; done
nelf=0
while IFS= read -r f; do
  case "$(file -b "$f")" in ELF*) ;; *) continue ;; esac
  case "$(file -b "$f")" in *"not stripped"*) fail "${f#"$A"} is not stripped" ;; esac
  id=$(readelf -n "$f" | sed -n 's/^ *Build ID: *//p')
  [ -n "$id" ] || fail "${f#"$A"} has no build id"
  [ -s "$A/usr/lib/debug/.build-id/${id:0:2}/${id:2}.debug" ] || fail "no -dbgsym package holds the debug symbols of ${f#"$A"} (build id $id)"
  nelf=$((nelf + 1))
done < <(find "$A" -path "$A/usr/lib/debug" -prune -o -type f -print)
[ "$nelf" -gt 0 ] || fail "no ELF file in the packages"
say "[ok] $nelf binaries and libraries stripped, each one's debug symbols (by build id) in a -dbgsym package"

# --- 3. the unit --------------------------------------------------------------------------------
# A root holding the lugred package and the targets the unit names, so that verify checks the
# unit's own executables and man page, not this machine's.
R=$W/root
mkdir -p "$R/lib/systemd/system" "$R/bin"
for d in "${debs[@]}"; do
  case "$(dpkg-deb -f "$d" Package)" in lugred) dpkg-deb -x "$d" "$R" ;; esac
done
unit=""
for u in lib/systemd/system/lugred.service usr/lib/systemd/system/lugred.service; do
  [ -f "$R/$u" ] && unit=$u
done
[ -n "$unit" ] || fail "the lugred package has no lugred.service"
cp -n /lib/systemd/system/*.target "$R/lib/systemd/system/"
cp /bin/dash "$R/bin/sh"
MANPATH=$R/usr/share/man timeout 60 systemd-analyze verify --root="$R" "/$unit" > "$W/verify.txt" 2>&1 \
  || { cat "$W/verify.txt"; fail "systemd-analyze verify /$unit"; }
say "[ok] systemd-analyze verify /$unit: no error"
timeout 60 systemd-analyze security --offline=yes --root="$R" lugred.service > "$W/security.txt" 2>&1 \
  || { cat "$W/security.txt"; fail "systemd-analyze security lugred.service"; }
overall=$(sed -n 's/.*Overall exposure level for lugred.service: *//p' "$W/security.txt")
score=${overall%% *}
[ -n "$score" ] || { cat "$W/security.txt"; fail "no exposure level in systemd-analyze security's output"; }
awk -v s="$score" -v m="$MAX_EXPOSURE" 'BEGIN { exit !(s <= m) }' \
  || { grep '✗' "$W/security.txt"; fail "lugred.service's exposure is $overall, above $MAX_EXPOSURE"; }
say "[ok] systemd-analyze security lugred.service: exposure $overall (at most $MAX_EXPOSURE)"

# --- 4. a clean Debian 12 -----------------------------------------------------------------------
export CONTAINERS_CONF=$PWD/docker/containers.conf # as docker/ci.sh: runc, ulimits, no systemd
t=$SECONDS
BASE=$(LUGRE_CI_CACHE=$CACHE bash docker/base-image.sh 2> "$W/base.log" | tail -1) \
  || { cat "$W/base.log"; fail "docker/base-image.sh failed"; }
say "[ok] base image $BASE ($((SECONDS - t)) s)"
mkdir -p "$W/debs"
inst=()
for i in "${!debs[@]}"; do
  if [ "${LUGRE_CHECK_DEB_DEV:-1}" = 0 ] && [ "${names[$i]}" = liblugre-dev ]; then
    say "liblugre-dev left out of the container (LUGRE_CHECK_DEB_DEV=0)"; continue
  fi
  cp "${debs[$i]}" "$W/debs/"; inst+=("${names[$i]}")
done
t=$SECONDS
timeout 1500 podman run --rm --name "$CN" -e CHECK_PACKAGES="${inst[*]}" \
  -v "$W/debs:/debs:ro" -v "$ROOT/scripts/check-deb-inside.sh:/check/inside.sh:ro" \
  -v "$ROOT/examples/outside-controller:/check/controller:ro" \
  "$BASE" bash /check/inside.sh || fail "the clean-system check failed"
say "[ok] clean Debian 12: installed, used and purged in $((SECONDS - t)) s"
say "all checks passed in $((SECONDS - T0)) s"
