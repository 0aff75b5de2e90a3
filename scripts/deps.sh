#!/usr/bin/env bash
# Installs the Debian 12 packages lugred needs to build and test (and, with --bench, to run
# the benchmarks' scipy baseline). Safe to run again; uses sudo when not root.
set -euo pipefail
pkgs=(build-essential cmake ninja-build pkg-config git
      libsundials-dev libzmq3-dev libprotobuf-c-dev protobuf-c-compiler libsodium-dev
      libcmocka-dev python3-zmq python3-protobuf protobuf-compiler
      python3-venv python3-pip python3-setuptools python3-wheel # pip install ./client/python, offline
      gnuplot-nox # gnuplot draws the figures of lugre plot / lugre paper
      clang-format # scripts/check-format.sh (CI)
      groff-base openssl # check_docs renders the man pages; viewers_tls makes its certificate
      libwebsockets-dev libcjson-dev # lugre bridge: WebSocket + HTTP server, the clients' JSON
                                     # cJSON also reads the programs' JSON in tests/support
      chromium) # headless, for the viewer tests of the bridge's page (tests/viewers)
pkgs+=(nftables iproute2) # test_netfaults: nft rules on lugred's ports in a namespace of its own
pkgs+=(libxml2-utils) # test_fmu: xmllint --noout on the FMUs' modelDescription.xml
pkgs+=(libcminpack-dev) # lugre fit: MINPACK's Levenberg-Marquardt (lmder, user Jacobian), BSD-3
pkgs+=(debhelper lintian systemd) # scripts/build-deb.sh (dh), scripts/check-deb.sh (lintian,
                                 # systemd-analyze verify/security on lugred.service)
pkgs+=(libsystemd-dev) # sd_notify: lugred tells lugred.service (Type=notify) it is ready
pkgs+=(octave liboctave-dev) # the Octave/MATLAB client: mkoctfile builds its MEX, octave-cli tests it
pkgs+=(fonts-freefont-otf) # Octave's plot font (octave-common recommends it): docs/matlab.md's live plot
for arg in "$@"; do
  case "$arg" in
    --bench) pkgs+=(python3 python3-numpy python3-scipy) ;;
    -h|--help) echo "usage: scripts/deps.sh [--bench]"; exit 0 ;;
    *) echo "deps.sh: unknown argument '$arg'" >&2; exit 2 ;;
  esac
done
sudo=""
if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
# node and npm (the bridge's page is built with npm; tests/viewers runs on node): Debian's,
# unless a node with npm is there already (NodeSource's nodejs bundles npm and conflicts with
# Debian's npm package)
{ command -v node && command -v npm; } >/dev/null 2>&1 || missing+=(nodejs npm)
if [ ${#missing[@]} -eq 0 ]; then
  echo "deps: all ${#pkgs[@]} packages present"
  exit 0
fi
echo "deps: installing ${missing[*]}"
$sudo apt-get update -qq
DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
