#!/usr/bin/env bash
# lugre fit --server against a lugred on a free loopback port: the job's result is the same
# as the embedded server's (the same JSON, LUGRE_SERVER as --server), a time limit above the
# daemon's is exit 1 naming --fit-max-seconds, and SIGINT (Ctrl-C) cancels the job: exit 1
# with "cancelled", the daemon still answering and exiting 0 at SIGTERM.
# usage: tests/tools/test_fit_server.sh LUGRE LUGRED
set -u
lugre=$1 lugred=$2
tmp=$(mktemp -d)
pid=
cleanup() { [ -n "$pid" ] && kill "$pid" 2>/dev/null; wait 2>/dev/null; rm -rf "$tmp"; }
trap cleanup EXIT
rc=0
fail() { echo "test_fit_server: $*" >&2; rc=1; }
"$lugred" --rpc 'tcp://127.0.0.1:*' --pub 'tcp://127.0.0.1:*' --log-level warn \
  >"$tmp/lugred.out" 2>"$tmp/lugred.err" &
pid=$!
for _ in $(seq 1 300); do grep -q '^rpc=' "$tmp/lugred.out" 2>/dev/null && break; sleep 0.1; done
ep=$(sed -n 's/^rpc=\([^ ]*\) .*/\1/p' "$tmp/lugred.out" | head -1)
[ -n "$ep" ] || { echo "test_fit_server: lugred did not start: $(cat "$tmp/lugred.err")" >&2; exit 1; }
"$lugre" simulate --preset paper-sigma2-0.2 --until 4 --rtol 1e-10 --atol 1e-12 --quiet \
  --csv "$tmp/sim.csv" >/dev/null || fail "lugre simulate failed"
cut -d, -f1,2,3,5 "$tmp/sim.csv" >"$tmp/xvl.csv"
args=("$tmp/xvl.csv" --preset paper-sigma2-0.2 --set sigma1=140 --free sigma1,Fc --starts 2 --json)
"$lugre" --server "$ep" fit "${args[@]}" >"$tmp/remote.json" 2>"$tmp/remote.err"; st=$?
[ $st -eq 0 ] || fail "--server: exit $st: $(cat "$tmp/remote.err")"
grep -q "stage 1/" "$tmp/remote.err" || fail "--server: no progress line: $(cat "$tmp/remote.err")"
grep -q "unused\|not used" "$tmp/remote.err" && fail "--server: still says it is not used"
"$lugre" fit "${args[@]}" --quiet >"$tmp/embedded.json" 2>"$tmp/embedded.err" ||
  fail "embedded: $(cat "$tmp/embedded.err")"
# the same result but for the seconds it took
python3 - "$tmp/remote.json" "$tmp/embedded.json" <<'PY' || fail "--server and embedded differ"
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
for d in (a, b):
    d.pop("seconds")
assert a == b, (a, b)
assert abs(a["parameters"]["sigma1"]["value"] / 107 - 1) < 1e-3, a
PY
LUGRE_SERVER=$ep "$lugre" fit "${args[@]}" --quiet >"$tmp/env.json" 2>&1 ||
  fail "LUGRE_SERVER: $(cat "$tmp/env.json")"
# a time limit above the daemon's: RESOURCE_EXHAUSTED in the CLI's words, exit 1
"$lugre" --server "$ep" fit "${args[@]}" --max-seconds 100000 >/dev/null 2>"$tmp/err"; st=$?
[ $st -eq 1 ] || fail "--max-seconds above the limit: exit $st, not 1"
grep -q -- "--fit-max-seconds" "$tmp/err" || fail "--max-seconds: $(cat "$tmp/err")"
# Ctrl-C cancels the job: a long fit, SIGINT once it is under way
"$lugre" --server "$ep" fit "$tmp/xvl.csv" --preset paper-sigma2-0.2 --set sigma1=140 \
  --free sigma0,sigma1,Fc,Fs,vs,m --starts 64 --stages 1 --max-iterations 100000 >/dev/null 2>"$tmp/long.err" &
cli=$!
for _ in $(seq 1 600); do grep -q "stage 1/" "$tmp/long.err" && break; kill -0 "$cli" 2>/dev/null || break; sleep 0.1; done
kill -INT "$cli"
wait "$cli"; st=$?
[ $st -eq 1 ] || fail "Ctrl-C: exit $st, not 1: $(cat "$tmp/long.err")"
grep -q "cancelling job" "$tmp/long.err" || fail "Ctrl-C: no cancel: $(cat "$tmp/long.err")"
grep -q "did not converge: cancelled" "$tmp/long.err" || fail "Ctrl-C: $(cat "$tmp/long.err")"
"$lugre" --server "$ep" stats >/dev/null 2>&1 || fail "the daemon stopped answering"
kill -TERM "$pid"; wait "$pid"; st=$?; pid=
[ $st -eq 0 ] || fail "lugred exit $st at SIGTERM: $(cat "$tmp/lugred.err")"
exit $rc
