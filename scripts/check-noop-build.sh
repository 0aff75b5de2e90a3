#!/usr/bin/env bash
# scripts/check-noop-build.sh: a build of an up-to-date tree does nothing. After the tree is
# built, the check configures it again (as `cmake --preset P` before every build does) and asks
# ninja what a build would run (`-n -d explain`); then it asks again without the configure.
# Any command listed (a relink, a custom command without outputs, a file a configure rewrote
# with the same text) fails the check, with ninja's reason for each. Then a new scratch tree of
# the preset is configured twice: the second configure must give the first one's commands
# (`ninja -t commands`), or the first reconfigure of every new clone rebuilds it.
# usage: scripts/check-noop-build.sh [--no-build] [PRESET]   (default: default)
#   --no-build   the tree is built already: only configure again and ask ninja
# Fast on a built tree (three configures and two dry runs, seconds); deterministic: it compares
# no times.
set -euo pipefail
cd "$(dirname "$0")/.."
usage() { sed -n '2,9p' "$0" | sed 's/^# \{0,1\}//'; }
build=1 preset=default
while [ $# -gt 0 ]; do
  case "$1" in
    --no-build) build=0 ;;
    -h|--help) usage; exit 0 ;;
    -*) usage >&2; exit 2 ;;
    *) preset=$1 ;;
  esac
  shift
done
say() { printf 'check-noop-build: %s\n' "$*"; }
fail() { printf 'check-noop-build: FAIL: %s\n' "$*" >&2; exit 1; }
log=$(mktemp /tmp/lugre-noop.XXXXXX)
scratch=$(mktemp -d /tmp/lugre-noop-tree.XXXXXX)
trap 'rm -rf "$log" "$scratch"' EXIT

if [ "$build" = 1 ]; then
  cmake --preset "$preset" >"$log" 2>&1 || { cat "$log" >&2; fail "cmake --preset $preset failed"; }
  cmake --build --preset "$preset" -j "${JOBS:-2}" >"$log" 2>&1 ||
    { tail -30 "$log" >&2; fail "the first build failed"; }
fi

# dry_run WHAT: ninja's plan for the next build is empty, or the check fails listing it
dry_run() {
  cmake --build --preset "$preset" -- -n -d explain >"$log" 2>&1 ||
    { tail -30 "$log" >&2; fail "the dry run $1 failed"; }
  if ! grep -q '^ninja: no work to do\.$' "$log"; then
    say "the build $1 would run $(grep -c '^\[[0-9]*/[0-9]*\]' "$log") commands, first:" >&2
    grep '^\[[0-9]*/[0-9]*\]' "$log" | head -12 | sed 's/^/  /' >&2 || true
    say "because (ninja -d explain, first reasons):" >&2
    grep '^ninja explain: ' "$log" | grep -v ' is dirty$\|of phony edge with no inputs' |
      head -12 | sed 's/^/  /' >&2 || true
    fail "a no-op build of preset $preset is not a no-op ($1)"
  fi
}

cmake --preset "$preset" >"$log" 2>&1 || { cat "$log" >&2; fail "cmake --preset $preset failed"; }
dry_run "after configuring again"
dry_run "run once more"

# a new tree: its first configure and the next one give the same commands
for n in 1 2; do
  cmake --preset "$preset" -B "$scratch" >"$log" 2>&1 ||
    { cat "$log" >&2; fail "configuring a new tree of $preset failed"; }
  ninja -C "$scratch" -t commands >"$scratch.commands$n"
done
if ! cmp -s "$scratch.commands1" "$scratch.commands2"; then
  say "a new tree's second configure changed $(diff "$scratch.commands1" "$scratch.commands2" |
    grep -c '^<') commands; the first one:" >&2
  diff "$scratch.commands1" "$scratch.commands2" >"$log" || true
  { grep -m1 '^<' "$log"; grep -m1 '^>' "$log"; } >&2
  rm -f "$scratch".commands*
  fail "the first reconfigure of a new $preset tree rebuilds it"
fi
rm -f "$scratch".commands*
say "preset $preset: nothing to do after a configure, nor on a second build; a new tree's" \
  "second configure gives its first one's commands"
