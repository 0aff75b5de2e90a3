#!/usr/bin/env bash
# lugre fit as a program: each bad input gets a clear error and exit 2 (usage), nothing
# crashes; a small fit of a simulated trace converges (exit 0) and prints the JSON keys of
# the issue. usage: tests/tools/test_fit_cli.sh LUGRE
set -u
lugre=$1
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
rc=0
fail() { echo "test_fit_cli: $*" >&2; rc=1; }
# expect_usage WANT ARGS...: exit 2 and WANT in stderr
expect_usage() {
  local want=$1; shift
  "$lugre" fit "$@" >"$tmp/out" 2>"$tmp/err"; local st=$?
  [ $st -eq 2 ] || fail "lugre fit $*: exit $st, not 2 ($(cat "$tmp/err"))"
  grep -qF -- "$want" "$tmp/err" || fail "lugre fit $*: stderr lacks '$want': $(cat "$tmp/err")"
}
printf 'x,v\n1,2\n3,4\n5,6\n' >"$tmp/no_t.csv"
printf 't,x\n0,1\n0.1,abc\n0.2,3\n' >"$tmp/text.csv"
printf 't,x\n0,1\n0.1,NaN\n0.2,3\n' >"$tmp/nan.csv"
printf 't,x\n0,1\n0.2,2\n0.1,3\n' >"$tmp/back.csv"
printf 't,x,v\n0,1,2\n0.1,2\n0.2,3,4\n' >"$tmp/short.csv"
expect_usage "no column t" "$tmp/no_t.csv" --free sigma0
expect_usage "is not a number" "$tmp/text.csv" --free sigma0
expect_usage "is not finite" "$tmp/nan.csv" --free sigma0
expect_usage "does not increase" "$tmp/back.csv" --free sigma0
expect_usage "the header has 3 columns" "$tmp/short.csv" --free sigma0
expect_usage "No such file" "$tmp/missing.csv" --free sigma0
"$lugre" simulate --preset paper-sigma2-0.2 --until 4 --rtol 1e-10 --atol 1e-12 --quiet \
  --csv "$tmp/sim.csv" >/dev/null || fail "lugre simulate failed"
expect_usage "--free sigmaX: unknown parameter" "$tmp/sim.csv" --free sigmaX
expect_usage "not a parameter that can be fitted" "$tmp/sim.csv" --free v_reg
expect_usage "exclude the start" "$tmp/sim.csv" --free sigma0 --bounds sigma0=3000:4000
expect_usage "is not among --free" "$tmp/sim.csv" --free sigma0 --bounds sigma1=1:2
expect_usage "--free NAME" "$tmp/sim.csv"
expect_usage "unknown column" "$tmp/sim.csv" --free sigma0 --weights q=1
expect_usage "must start above 0" "$tmp/sim.csv" --free sigma2
# a fit of x, v, l only (the simulated trace has every column; keep those three)
cut -d, -f1,2,3,5 "$tmp/sim.csv" >"$tmp/xvl.csv"
"$lugre" fit "$tmp/xvl.csv" --preset paper-sigma2-0.2 --set sigma1=140 --free sigma1,Fc \
  --starts 2 --json --quiet >"$tmp/fit.json" 2>"$tmp/err"; st=$?
[ $st -eq 0 ] || fail "the small fit: exit $st: $(cat "$tmp/err")"
for key in '"parameters"' '"sigma1"' '"value"' '"stderr"' '"start"' '"rms"' '"noise"' \
           '"cost"' '"converged":true' '"iterations"' '"evaluations"' '"seconds"' \
           '"correlation"'; do
  grep -qF "$key" "$tmp/fit.json" || fail "the JSON lacks $key: $(cat "$tmp/fit.json")"
done
python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); v=d["parameters"]["sigma1"]["value"]
assert abs(v/107-1) < 1e-3, v' "$tmp/fit.json" || fail "sigma1 not recovered: $(cat "$tmp/fit.json")"
# a fit that cannot converge in time says so: exit 1 with the reason
"$lugre" fit "$tmp/xvl.csv" --preset paper-sigma2-0.2 --set sigma1=140 --free sigma1,Fc \
  --max-iterations 1 --stages 1 --starts 1 --quiet >/dev/null 2>"$tmp/err"; st=$?
[ $st -eq 1 ] || fail "one iteration: exit $st, not 1"
grep -q "did not converge" "$tmp/err" || fail "one iteration: no reason: $(cat "$tmp/err")"
# the static fit alone: a Stribeck curve (Fc 2.94, Fs 5.88, vs 0.1, alpha 1, sigma2 0.2)
python3 -c '
import math
print("v,F")
for i in range(20):
    v = 0.005 * (3 / 0.005) ** (i / 19)
    for s in (1, -1):
        g = 2.94 + (5.88 - 2.94) * math.exp(-v / 0.1)
        print("%.9g,%.9g" % (s * v, s * (g + 0.2 * v) + 0.01 * math.sin(7 * i + s)))
' >"$tmp/curve.csv"
"$lugre" fit --stribeck "$tmp/curve.csv" --set sigma2=0.1 --json >"$tmp/st.json" 2>"$tmp/err"; st=$?
[ $st -eq 0 ] || fail "--stribeck: exit $st: $(cat "$tmp/err")"
python3 -c 'import json,sys; p=json.load(open(sys.argv[1]))["stribeck"]["parameters"]
assert abs(p["Fc"]["value"]/2.94-1) < 0.02 and abs(p["vs"]["value"]/0.1-1) < 0.1, p' \
  "$tmp/st.json" || fail "--stribeck: not recovered: $(cat "$tmp/st.json")"
printf 'v,F\n0.1,3\n0.2,3\n' >"$tmp/curve_short.csv"
expect_usage "at least 6 velocities" --stribeck "$tmp/curve_short.csv"
printf 'v,G\n0.1,3\n' >"$tmp/curve_bad.csv"
expect_usage "the columns must be v,F" --stribeck "$tmp/curve_bad.csv"
# --plot draws measured against fitted (gnuplot, from scripts/deps.sh)
if command -v gnuplot >/dev/null; then
  "$lugre" fit "$tmp/xvl.csv" --preset paper-sigma2-0.2 --set sigma1=140 --free sigma1 \
    --starts 1 --plot "$tmp/fit.png" >/dev/null 2>"$tmp/err" || fail "--plot: $(cat "$tmp/err")"
  [ -s "$tmp/fit.png" ] || fail "--plot wrote no image"
  grep -q "stage 1/" "$tmp/err" || fail "no progress line on stderr: $(cat "$tmp/err")"
fi
exit $rc
