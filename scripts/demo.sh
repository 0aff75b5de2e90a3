#!/usr/bin/env bash
# The main job of the README: installs dependencies, builds, and runs the paper's scenario
# and studies, leaving the Figure 4 trace and the claims table in out/ (or $1).
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-out}"
bash scripts/deps.sh
cmake --preset default >/dev/null
cmake --build --preset default -j "$(nproc 2>/dev/null || echo 2)"
build/default/examples/lugre-paper-demo --out "$out"
echo "main job done: results in $out/ (fig4.csv, claims.md)"
