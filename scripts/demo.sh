#!/usr/bin/env bash
# The main job of the README: installs dependencies, builds, starts lugred on free loopback
# ports, runs the dwell controller on the paper's scenario (paper-fig4) in real time while
# `lugre monitor --record` follows its session, then reruns the paper's studies through the
# same lugred (`lugre paper`). Leaves everything in out/ (or $1) and says where at the end.
# Runs to the end without a terminal: bash scripts/demo.sh < /dev/null > log 2>&1
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-out}"
t_start=$(date +%s)
B=build/default
L=$B/bin/lugre
DWELL=${LUGRE_DEMO_DWELL:-$B/bin/lugre-dwell} # (override: to try the fallback)
STATIONS="0.5:3,1.5:2,3:3,2:2" # position [m]:dwell time [s], visited in turn
LABEL=demo-dwell

say() { echo "== demo: $*"; }

bash scripts/deps.sh
say "configure and build (preset default)"
cmake --preset default >/dev/null
cmake --build --preset default -j "$(nproc 2>/dev/null || echo 2)"
mkdir -p "$out"
rm -f "$out"/controller-* "$out"/monitor* "$out"/dwell.png "$out"/lugred.* "$out"/bridge.*

# ---- lugred on free ports, stopped on every way out ---------------------------------------
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  for p in "${pids[@]}"; do wait "$p" 2>/dev/null || true; done
}
trap cleanup EXIT
trap 'exit 130' INT TERM
$B/bin/lugred --rpc 'tcp://127.0.0.1:*' --pub 'tcp://127.0.0.1:*' --log-level warn \
  >"$out/lugred.ready" 2>"$out/lugred.log" &
pids+=($!)
for _ in $(seq 100); do
  grep -q '^rpc=' "$out/lugred.ready" 2>/dev/null && break
  sleep 0.1
done
read -r rpc_kv pub_kv <"$out/lugred.ready" || true
RPC=${rpc_kv#rpc=}
[ -n "${RPC:-}" ] || { echo "demo: lugred did not start (see $out/lugred.log)" >&2; exit 1; }
say "lugred is up: requests $RPC, stream ${pub_kv#pub=}"

# ---- the viewers' bridge: Foxglove, the web page, PlotJuggler (docs/viewers.md) -------------
$L --server "$RPC" bridge --listen "127.0.0.1:${LUGRE_DEMO_BRIDGE_PORT:-0}" \
  --zmq-view "ipc://$(cd "$out" && pwd)/bridge.zmq" >"$out/bridge.ready" 2>"$out/bridge.log" &
bridge_pid=$!
pids+=("$bridge_pid")
for _ in $(seq 100); do
  grep -q 'the page at' "$out/bridge.ready" 2>/dev/null && break
  sleep 0.1
done
page=$(grep -o 'http://[^ ,]*' "$out/bridge.ready" || true)
ws_url=$(grep -o 'ws://[^ ,]*' "$out/bridge.ready" || true)
[ -n "$page" ] || { echo "demo: lugre bridge did not start (see $out/bridge.log)" >&2; exit 1; }
say "lugre bridge: open $page in a browser to watch live; Foxglove/Lichtblick: $ws_url"

# ---- the controller and the monitor on one session -----------------------------------------
tty_flag=()
[ -t 1 ] || tty_flag=(--no-tty) # no terminal: status lines instead of the live screen
if [ -x "$DWELL" ] && "$DWELL" --help >/dev/null 2>&1; then
  controller="lugre-dwell (real time, factor 1)"
  title="lugre-dwell on paper-fig4, stations $STATIONS (recorded by lugre monitor)"
  say "controller: $controller, stations $STATIONS on paper-fig4"
  "$DWELL" --server "$RPC" --preset paper-fig4 --stations "$STATIONS" --mode realtime \
    --rt-factor 1 --label "$LABEL" --keep --csv "$out/controller-trace.csv" \
    >"$out/controller-summary.txt" 2>"$out/controller.log" &
  ctl=$!
  pids+=("$ctl")
  sid=""
  for _ in $(seq 100); do # its session, as soon as it exists
    sid=$($L --server "$RPC" list | awk -v l="$LABEL" '$2 == l { print $1; exit }')
    [ -n "$sid" ] && break
    sleep 0.1
  done
  [ -n "$sid" ] || { echo "demo: the controller created no session (see $out/controller.log)" >&2; exit 1; }
else
  controller="a lockstep loop of lugre CLI commands (lugre-dwell is not built)"
  title="a CLI loop on paper-fig4: pull, hold, pull back, hold (recorded by lugre monitor)"
  say "controller: $controller"
  sid=$($L --server "$RPC" create --preset paper-fig4 --set vp=0 --stream --label "$LABEL")
  (
    set -e
    for move in "2 150" "0 300" "-2 150" "0 300"; do # pull, hold, pull back, hold
      read -r vp n <<<"$move"
      $L --server "$RPC" inputs "$sid" --vp "$vp" --u 0 >/dev/null
      for _ in $(seq $((n / 10))); do
        $L --server "$RPC" step "$sid" --count 10 >/dev/null
        sleep 0.1
      done
    done
    $L --server "$RPC" trace "$sid" >"$out/controller-trace.csv"
    $L --server "$RPC" get "$sid" >"$out/controller-summary.txt"
  ) 2>"$out/controller.log" &
  ctl=$!
  pids+=("$ctl")
fi
say "lugre monitor follows session $sid and records it"
mon_rc=0
$L --server "$RPC" monitor "$sid" "${tty_flag[@]}" --record "$out/monitor.csv" \
  --until-idle 3000 --duration 300 --summary "$out/monitor-summary.json" \
  2>"$out/monitor-summary.txt" || mon_rc=$?
ctl_rc=0
wait "$ctl" || ctl_rc=$?
cat "$out/monitor-summary.txt"
[ "$mon_rc" -eq 0 ] || { echo "demo: lugre monitor failed ($mon_rc)" >&2; exit 1; }
[ "$ctl_rc" -eq 0 ] || { echo "demo: the controller failed ($ctl_rc): $(cat "$out/controller.log")" >&2; exit 1; }
say "the controller's summary:"
cat "$out/controller-summary.txt"
if cmp -s "$out/monitor.csv" "$out/controller-trace.csv"; then
  same="identical to the controller's trace ($(($(wc -l <"$out/monitor.csv") - 1)) samples)"
  say "the monitor's recording is $same"
else
  echo "demo: the monitor's recording differs from the controller's trace" >&2
  exit 1
fi
$L plot "$out/monitor.csv" --panels x,v,F,l,vp --out "$out/dwell.png" --title "$title"

# ---- the paper's studies through the same daemon -------------------------------------------
say "the paper's studies (lugre paper)"
$L --server "$RPC" paper --out "$out/paper"

kill "$bridge_pid" 2>/dev/null || true # the bridge first, by its pid: its summary
wait "$bridge_pid" 2>/dev/null || true
cleanup
trap - EXIT
pids=()
cat <<EOF

main job done in $(($(date +%s) - t_start)) s. Controller: $controller.
  $out/controller-summary.txt   the controller's summary (stations reached, errors, time at rest)
  $out/controller-trace.csv     the trace the controller saw (t,x,v,z,l,F,vp,u)
  $out/monitor.csv              lugre monitor's recording of session $sid: $same
  $out/monitor-summary.txt      the monitor's summary (samples, gaps filled, lost; .json too)
  $out/dwell.png                the controlled run: x, v, F, l, vp over time
  $out/paper/report.md          each claim of the paper beside what the model gives, with verdicts
  $out/paper/*.png              the paper's figures (four panels, l-v portraits, Figures 7 and 8)
  $out/paper/*.csv              the traces of the eight studies
  $out/lugred.log               the daemon's log
  $out/bridge.log               lugre bridge's summary (it served $page while the job ran)

The programs are in $B/bin (lugred, lugre, lugre-dwell, lugre-position): run them from there,
or install them, \`cmake --install $B --prefix \$PREFIX\`, and put \$PREFIX/bin on PATH
(export PATH=\$PREFIX/bin:\$PATH).
EOF
