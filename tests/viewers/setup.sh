#!/usr/bin/env bash
# Installs the viewers' own packages for the tests in tests/viewers/ (@foxglove/ws-protocol,
# @mcap/core, protobufjs, puppeteer-core, ws) from the committed package-lock.json.
set -euo pipefail
cd "$(dirname "$0")"
if ! command -v npm >/dev/null; then
  echo "tests/viewers: npm not found (scripts/deps.sh installs nodejs and npm)" >&2
  exit 1
fi
npm ci --no-audit --no-fund
