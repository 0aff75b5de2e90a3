#!/usr/bin/env bash
# scripts/check-format.sh: every C file in git is formatted as .clang-format says. Prints the
# files that differ and exits 1 when any does. With --fix, formats them in place instead.
set -euo pipefail
cd "$(dirname "$0")/.."
fix=0
case "${1:-}" in
  --fix) fix=1 ;;
  -h|--help) echo "usage: scripts/check-format.sh [--fix]"; exit 0 ;;
  "") ;;
  *) echo "check-format: unknown argument '$1'" >&2; exit 2 ;;
esac
command -v clang-format >/dev/null || { echo "check-format: clang-format is not installed (apt-get install clang-format)" >&2; exit 1; }
mapfile -t files < <(git ls-files '*.c' '*.h')
if [ "$fix" = 1 ]; then
  clang-format -i "${files[@]}"
  echo "check-format: formatted ${#files[@]} files"
  exit 0
fi
bad=()
for f in "${files[@]}"; do
  clang-format --dry-run -Werror "$f" >/dev/null 2>&1 || bad+=("$f")
done
if [ ${#bad[@]} -gt 0 ]; then
  printf 'check-format: %d of %d files differ from .clang-format (scripts/check-format.sh --fix):\n' "${#bad[@]}" "${#files[@]}"
  printf '  %s\n' "${bad[@]}"
  exit 1
fi
echo "check-format: ${#files[@]} files formatted as .clang-format says ($(clang-format --version | head -1))"
