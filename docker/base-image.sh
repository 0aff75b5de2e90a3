#!/usr/bin/env bash
# docker/base-image.sh: a Debian base image for podman without any registry.
#
# Makes a minimal Debian root file system with `debootstrap --variant=minbase` from the apt
# mirror this machine is configured with (read from its apt sources), trims it the way
# debian:*-slim is trimmed, caches it as a tar and imports it with `podman import`. Prints the
# image reference (localhost/lugred-base:<suite>-<key>) as the last line on stdout; everything
# else goes to stderr. Run as root. Used by docker/ci.sh; by hand:
#
#   BASE=$(bash docker/base-image.sh) && podman build --format docker --build-arg BASE=$BASE ...
#
# The cache key is a hash of the mirror, the suite, the architecture, the apt sources written
# into the image and the recipe version below, so a change of any of them builds a new base.
# Environment: LUGRE_CI_CACHE (default /var/cache/lugred-ci) holds base-<key>.tar;
# LUGRE_BASE_MIRROR / LUGRE_BASE_SUITE override what the apt sources say.
set -euo pipefail

RECIPE=1   # bump when the trimming below changes
CACHE=${LUGRE_CI_CACHE:-/var/cache/lugred-ci}
say() { printf 'base-image: %s\n' "$*" >&2; }
die() { printf 'base-image: FAIL: %s\n' "$*" >&2; exit 1; }

[ "$(id -u)" -eq 0 ] || die "run as root (debootstrap and rootful podman need it)"
command -v debootstrap >/dev/null || die "debootstrap is not installed (apt-get install debootstrap)"
command -v podman >/dev/null || die "podman is not installed (apt-get install podman)"

# --- the mirror and suite, from the machine's apt sources -------------------------------------
SUITE=${LUGRE_BASE_SUITE:-$( . /etc/os-release && echo "${VERSION_CODENAME:-}")}
[ -n "$SUITE" ] || die "no VERSION_CODENAME in /etc/os-release; set LUGRE_BASE_SUITE"
DEB822=/etc/apt/sources.list.d/debian.sources
MIRROR=${LUGRE_BASE_MIRROR:-}
if [ -z "$MIRROR" ] && [ -r "$DEB822" ]; then
  # The URIs of the first deb stanza whose Suites name $SUITE itself.
  MIRROR=$(awk -v suite="$SUITE" '
    function flush() { if (types ~ /(^| )deb( |$)/ && (" " suites " ") ~ (" " suite " ") && uris != "" && out == "") { split(uris, u, " "); out = u[1] } types = suites = uris = "" }
    /^[ \t]*$/ { flush(); next }
    /^[ \t]*#/ { next }
    tolower($1) == "types:"  { $1 = ""; types = $0 }
    tolower($1) == "suites:" { $1 = ""; suites = $0 }
    tolower($1) == "uris:"   { $1 = ""; uris = $0 }
    END { flush(); print out }' "$DEB822" | sed 's/^ *//')
fi
if [ -z "$MIRROR" ] && [ -r /etc/apt/sources.list ]; then
  MIRROR=$(awk -v suite="$SUITE" '$1 == "deb" { i = 2; if ($2 ~ /^\[/) { while ($i !~ /\]$/) i++; i++ } if ($(i+1) == suite) { print $i; exit } }' /etc/apt/sources.list)
fi
[ -n "$MIRROR" ] || die "no deb source for suite '$SUITE' in $DEB822 or /etc/apt/sources.list; set LUGRE_BASE_MIRROR"
ARCH=$(dpkg --print-architecture)

# The apt sources the image gets: the machine's deb822 stanzas signed by the Debian archive
# keyring (which minbase carries), so the build stage's apt-get reaches the same mirror,
# updates and security included; without a deb822 file, debootstrap's one-line sources.list.
SOURCES=""
if [ -r "$DEB822" ]; then
  SOURCES=$(awk '
    function flush() { if (n && keep) { for (i = 1; i <= n; i++) print l[i]; print "" } n = 0; keep = 1 }
    BEGIN { n = 0; keep = 1 }
    /^[ \t]*$/ { flush(); next }
    tolower($1) == "signed-by:" && $2 != "/usr/share/keyrings/debian-archive-keyring.gpg" { keep = 0 }
    tolower($1) == "types:" && $0 !~ /(^| )deb( |$)/ { keep = 0 }
    { l[++n] = $0 }
    END { flush() }' "$DEB822")
fi
# A mirror serving a dated snapshot has expired Release files: keep the machine's choice.
VALID_UNTIL=$(apt-config dump Acquire::Check-Valid-Until 2>/dev/null | sed -n 's/^Acquire::Check-Valid-Until "\(.*\)";$/\1/p')

KEY=$(printf '%s\n' "recipe=$RECIPE" "mirror=$MIRROR" "suite=$SUITE" "arch=$ARCH" \
        "valid-until=$VALID_UNTIL" "$SOURCES" | sha256sum | cut -c1-12)
IMAGE="localhost/lugred-base:$SUITE-$KEY"
TAR="$CACHE/base-$SUITE-$KEY.tar"
say "mirror $MIRROR, suite $SUITE, arch $ARCH, key $KEY"

if podman image exists "$IMAGE"; then
  say "reusing image $IMAGE (already imported)"
  echo "$IMAGE"
  exit 0
fi

if [ -s "$TAR" ]; then
  say "reusing cached root file system $TAR"
else
  mkdir -p "$CACHE"
  ROOT=$(mktemp -d "$CACHE/rootfs.XXXXXX")
  trap 'rm -rf "$ROOT" "$TAR.tmp"' EXIT
  say "debootstrap --variant=minbase $SUITE from $MIRROR (about a minute)"
  t0=$(date +%s)
  if ! timeout 900 debootstrap --variant=minbase --arch="$ARCH" "$SUITE" "$ROOT" "$MIRROR" \
        > "$CACHE/debootstrap.log" 2>&1; then
    tail -20 "$CACHE/debootstrap.log" >&2
    die "debootstrap failed (log: $CACHE/debootstrap.log)"
  fi
  say "debootstrap done in $(( $(date +%s) - t0 )) s"

  # Slim it as debian:*-slim is: no docs, man pages or locales from later installs either,
  # no apt caches or lists, no translations; compressed indexes.
  cat > "$ROOT/etc/dpkg/dpkg.cfg.d/lugred-slim" <<'EOF'
# lugred base image (docker/base-image.sh): no documentation or locales in the image.
path-exclude /usr/share/doc/*
path-include /usr/share/doc/*/copyright
path-exclude /usr/share/man/*
path-exclude /usr/share/groff/*
path-exclude /usr/share/info/*
path-exclude /usr/share/lintian/*
path-exclude /usr/share/linda/*
path-exclude /usr/share/locale/*
path-include /usr/share/locale/locale.alias
force-unsafe-io
EOF
  cat > "$ROOT/etc/apt/apt.conf.d/90lugred-slim" <<'EOF'
// lugred base image (docker/base-image.sh): keep no package caches, no translations.
Dir::Cache::pkgcache "";
Dir::Cache::srcpkgcache "";
Acquire::Languages "none";
Acquire::GzipIndexes "true";
APT::Install-Recommends "false";
APT::AutoRemove::SuggestsImportant "false";
DPkg::Post-Invoke { "rm -f /var/cache/apt/archives/*.deb /var/cache/apt/archives/partial/*.deb || true"; };
EOF
  if [ -n "$VALID_UNTIL" ]; then
    printf 'Acquire::Check-Valid-Until "%s";\n' "$VALID_UNTIL" > "$ROOT/etc/apt/apt.conf.d/90lugred-valid-until"
  fi
  if [ -n "$SOURCES" ]; then
    rm -f "$ROOT/etc/apt/sources.list"
    printf '%s\n' "$SOURCES" > "$ROOT/etc/apt/sources.list.d/debian.sources"
  fi
  find "$ROOT/usr/share/doc" -mindepth 1 -not -name copyright -not -type d -delete 2>/dev/null || true
  find "$ROOT/usr/share/doc" -mindepth 1 -type d -empty -delete 2>/dev/null || true
  rm -rf "$ROOT"/usr/share/man/* "$ROOT"/usr/share/info/* "$ROOT"/usr/share/groff/* \
         "$ROOT"/usr/share/lintian/* "$ROOT"/var/cache/apt/archives/*.deb \
         "$ROOT"/var/cache/apt/*.bin "$ROOT"/var/lib/apt/lists/* "$ROOT"/var/log/* \
         "$ROOT"/tmp/* "$ROOT"/var/tmp/*
  find "$ROOT/usr/share/locale" -mindepth 1 -maxdepth 1 -not -name locale.alias -exec rm -rf {} + 2>/dev/null || true
  : > "$ROOT/etc/machine-id" 2>/dev/null || true
  mkdir -p "$ROOT/var/lib/apt/lists/partial"

  tar --numeric-owner --xattrs -C "$ROOT" -cf "$TAR.tmp" .
  mv "$TAR.tmp" "$TAR"
  rm -rf "$ROOT"
  trap - EXIT
  say "cached $TAR ($(du -m "$TAR" | cut -f1) MB)"
fi

timeout 300 podman import \
  --change 'ENV PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin' \
  --change 'CMD ["/bin/bash"]' \
  --message "debootstrap --variant=minbase $SUITE $MIRROR (docker/base-image.sh)" \
  "$TAR" "$IMAGE" >&2 || die "podman import of $TAR failed"
say "imported $IMAGE"
echo "$IMAGE"
