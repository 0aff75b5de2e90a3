#!/usr/bin/env bash
# Records what the lugre CLI and the controllers print for a fixed set of invocations (stdout,
# stderr with the program path stripped, exit status), one file each, so that a refactoring can
# be checked byte for byte: run it before and after, then `diff -r BEFORE AFTER`.
# usage: tests/tools/cli_invocations.sh BIN_DIR OUT_DIR   (BIN_DIR holds lugre, lugre-dwell, lugre-position)
set -u
if [ $# -ne 2 ] || [ "$1" = "-h" ] || [ "$1" = "--help" ]; then
  echo "usage: $0 BIN_DIR OUT_DIR" >&2; exit 2
fi
bin=$(cd "$1" && pwd) out=$2
mkdir -p "$out"
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
n=0
run() { # run NAME PROGRAM ARGS...: one record
  local name=$1; shift
  n=$((n + 1))
  ( cd "$tmp" && "$@" ) >"$out/$name.out" 2>"$out/$name.err"
  echo "exit $?" >>"$out/$name.out"
  sed -i "s#$bin/##g; s#$tmp#TMP#g" "$out/$name.out" "$out/$name.err"
}
L=$bin/lugre
run help "$L" --help
run version "$L" --version
for c in simulate sweep linearize params create list get set inputs step run reset snapshot \
         restore destroy trace watch stats keygen monitor plot paper; do
  run "help-$c" "$L" "$c" --help
done
run params "$L" params
run simulate "$L" simulate --preset paper-fig4 --until 2 --csv -
run simulate-json "$L" simulate --preset paper-fig4 --until 20 --metrics --json
run simulate-set "$L" simulate --preset paper-fig4 --until 1 --set sigma2=0.5 --json
run simulate-bad "$L" simulate --preset paper-fig4 --until 1 --set sigm2=0.5
run sweep "$L" sweep --preset paper-fig4 --vary sigma2=0:1:3 --until 20
run sweep-shard "$L" sweep --preset paper-fig4 --vary sigma2=0:1:4 --until 10 --shard 1/2
run linearize "$L" linearize --preset paper-fig4
run create "$L" create
run destroy-missing "$L" destroy 999999
run unknown-cmd "$L" frobnicate
run unknown-flag "$L" list --frob
for c in lugre-dwell lugre-position; do
  run "help-$c" "$bin/$c" --help
  run "bad-$c" "$bin/$c" --frob
done
echo "cli_invocations: $n invocations recorded in $out"
