#!/usr/bin/env bash
# The test command of the README: installs dependencies, builds the default and the
# sanitizer (ASan + UBSan) presets with -Wall -Wextra -Werror, and runs every test in both.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/deps.sh
# the viewers' own code (Foxglove's client, @mcap/core, puppeteer-core) for tests/viewers:
# npm ci from the committed package-lock.json
bash tests/viewers/setup.sh
jobs=$(nproc 2>/dev/null || echo 2)
for preset in default sanitize; do
  echo "== preset $preset: configure and build"
  cmake --preset "$preset" >/dev/null
  cmake --build --preset "$preset" -j "$jobs"
  # a second configure and build must do nothing (no relink, no custom command run again)
  bash scripts/check-noop-build.sh --no-build "$preset"
  unlabelled=$(ctest --preset "$preset" -N -LE '^(unit|integration|slow)$' | sed -n 's/^Total Tests: //p')
  if [ "${unlabelled:-0}" != 0 ]; then
    echo "test.sh: $unlabelled test(s) without a unit, integration or slow label:" >&2
    ctest --preset "$preset" -N -LE '^(unit|integration|slow)$' >&2
    exit 1
  fi
  echo "== preset $preset: tests"
  ctest --preset "$preset"
done
