#!/usr/bin/env bash
# docker/ci.sh: builds the lugred image and runs it for real, with podman, without any registry.
#
#   1. installs podman, debootstrap and runc (and Debian's python3-zmq) with apt-get if missing;
#   2. exports CONTAINERS_CONF=docker/containers.conf (runtime runc, ulimits within this
#      machine's limits, cgroupfs: the file the documented podman commands use too);
#   3. makes or reuses a Debian base image (docker/base-image.sh: debootstrap --variant=minbase
#      from the machine's apt mirror, cached as a tar under $LUGRE_CI_CACHE);
#   4. builds docker/Dockerfile with --build-arg BASE=<that image> (its build stage makes the
#      Debian packages, its runtime stage installs lugred and lugre-tools with apt-get) and
#      prints its size; checks both packages are installed and `lugred --help` runs from it;
#   5. when this lugred has CURVE: makes the keys with the image's lugred-keys-init into two
#      volumes (daemon, clients), as compose does; starts lugred with both ports published on
#      127.0.0.1 (ports picked by podman); checks that a client without keys gets no answer
#      and that a monitor key may not create;
#   6. from the host, with the lugre CLI over the published ports (a controller key): creates a
#      session, steps it, reads it back (get); receives its stream with a monitor key (lugre
#      watch, plus a raw ZeroMQ SUB with Debian's /usr/bin/python3 to show the TraceBatch
#      messages themselves cross the port);
#   7. checks the image's HEALTHCHECK reports healthy (podman healthcheck run, then inspect);
#      when this lugred has --state-dir, restarts the container and expects the session back;
#   8. stops lugred (SIGTERM, expects exit 0) and removes the container and its volumes.
# A lugred without CURVE or --state-dir (older trees) skips those checks and says so.
#
# Every wait is bounded; all traffic is on loopback. Exits non-zero with a FAIL line on any
# failure. Run as root from anywhere: bash docker/ci.sh
# Environment: LUGRE_CI_CACHE (default /var/cache/lugred-ci) keeps the base tar and the build
# log; LUGRE_CLI: the host's lugre binary (default: build it in build/default);
# LUGRE_CI_KEEP=1 keeps the container after the run.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
T0=$(date +%s)
CACHE=${LUGRE_CI_CACHE:-/var/cache/lugred-ci}
IMAGE=localhost/lugred:ci
CN=lugred-ci-$$
WORK=$(mktemp -d /tmp/lugred-ci.XXXXXX)
BG_PIDS=()

say()   { printf 'docker-ci: %s\n' "$*"; }
PASSED=0; SKIPPED=0
label() {   # the lines CI readers look for; each one a check passed (or skipped, and why)
  printf 'docker-ci: [%s] %s\n' "$1" "$2"
  case "$2" in SKIPPED*) SKIPPED=$((SKIPPED + 1)) ;; *) PASSED=$((PASSED + 1)) ;; esac
}
elapsed() { echo "$(( $(date +%s) - T0 )) s"; }

cleanup() {
  local rc=$?
  for p in "${BG_PIDS[@]}"; do kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
  if [ "$rc" -ne 0 ] && command -v podman >/dev/null && podman container exists "$CN" 2>/dev/null; then
    say "lugred's log (last 40 lines):"
    timeout 20 podman logs --tail 40 "$CN" 2>&1 | sed 's/^/  | /' || true
  fi
  if [ "${LUGRE_CI_KEEP:-0}" != 1 ] && command -v podman >/dev/null; then
    timeout 60 podman rm -f -v "$CN" >/dev/null 2>&1 || true
    timeout 60 podman volume rm -f "$CN-keys" "$CN-client-keys" >/dev/null 2>&1 || true
  fi
  rm -rf "$WORK"
  exit "$rc"
}
trap cleanup EXIT
fail() { printf 'docker-ci: FAIL: %s\n' "$*" >&2; exit 1; }
# out_has PATTERN CMD...: CMD's output (both streams) matches PATTERN. Not `CMD | grep -q`, which
# under pipefail fails at random when grep exits first and CMD dies of SIGPIPE.
out_has() { local pat=$1 out; shift; out=$("$@" 2>&1 || true); grep -q -e "$pat" <<< "$out"; }

[ "$(id -u)" -eq 0 ] || fail "run as root (rootful podman and debootstrap need it)"

# --- 1. packages --------------------------------------------------------------------------------
need=()
for p in podman debootstrap runc python3-zmq; do
  out_has "install ok installed" dpkg-query -W -f='${Status}' "$p" || need+=("$p")
done
if [ ${#need[@]} -gt 0 ]; then
  say "installing ${need[*]}"
  timeout 300 apt-get update -qq || fail "apt-get update failed"
  DEBIAN_FRONTEND=noninteractive timeout 600 apt-get install -y -qq --no-install-recommends \
    "${need[@]}" > "$WORK/apt.log" 2>&1 || { tail -20 "$WORK/apt.log"; fail "apt-get install ${need[*]} failed"; }
fi
say "podman $(podman --version | awk '{print $3}'), runc $(runc --version | awk 'NR==1{print $3}')"

# --- 2. containers.conf -------------------------------------------------------------------------
# docker/containers.conf says why: runc (crun refuses this machine's mixed cgroup v1/v2 layout),
# ulimits within what this machine allows, cgroupfs and a file event log (no systemd here).
mkdir -p "$CACHE"
export CONTAINERS_CONF=$ROOT/docker/containers.conf
timeout 60 podman info > "$WORK/podman-info.txt" 2>&1 || { cat "$WORK/podman-info.txt"; fail "podman info failed"; }

# --- the host's CLI -----------------------------------------------------------------------------
if [ -n "${LUGRE_CLI:-}" ]; then
  CLI=$LUGRE_CLI
else
  CLI=$ROOT/build/default/bin/lugre
  if [ ! -x "$CLI" ] || [ ! -f build/default/build.ninja ]; then
    say "building the host's lugre CLI (build/default)"
    bash scripts/deps.sh > "$WORK/deps.log" 2>&1 || { tail -20 "$WORK/deps.log"; fail "scripts/deps.sh failed"; }
    timeout 600 cmake --preset default > "$WORK/cmake.log" 2>&1 || { tail -30 "$WORK/cmake.log"; fail "cmake --preset default failed"; }
  fi
  timeout 900 cmake --build build/default --target lugre > "$WORK/cmake-build.log" 2>&1 \
    || { tail -30 "$WORK/cmake-build.log"; fail "building the lugre CLI failed"; }
fi
[ -x "$CLI" ] || fail "no lugre CLI at $CLI"

# --- 3. base image ------------------------------------------------------------------------------
t=$(date +%s)
BASE=$(LUGRE_CI_CACHE=$CACHE bash docker/base-image.sh | tail -1) || fail "docker/base-image.sh failed"
label "base image" "$BASE ($(( $(date +%s) - t )) s)"

# --- 4. the image -------------------------------------------------------------------------------
t=$(date +%s)
say "podman build -f docker/Dockerfile --build-arg BASE=$BASE (log: $CACHE/build.log)"
if ! timeout 1800 podman build --format docker --layers \
       -f docker/Dockerfile --ignorefile docker/Dockerfile.dockerignore \
       --build-arg BASE="$BASE" -t "$IMAGE" . > "$CACHE/build.log" 2>&1; then
  tail -40 "$CACHE/build.log"
  fail "podman build failed (log: $CACHE/build.log)"
fi
# Untagged images from builds older than three days go; newer ones keep the layer cache (the
# build stage's package layer) that makes the next build quick.
timeout 120 podman image prune -f --filter until=72h > /dev/null 2>&1 || true
bytes=$(podman image inspect --format '{{.Size}}' "$IMAGE")
base_bytes=$(podman image inspect --format '{{.Size}}' "$BASE")
size_mb=$(awk -v b="$bytes" 'BEGIN { printf "%.1f", b / 1e6 }')
base_mb=$(awk -v b="$base_bytes" 'BEGIN { printf "%.1f", b / 1e6 }')
hc=$(podman image inspect --format '{{json .Config.Healthcheck}}' "$IMAGE" 2>/dev/null || true)
case "$hc" in *lugred-health*|*stats*) ;; *) fail "the image has no HEALTHCHECK (built without --format docker?): $hc" ;; esac
user=$(podman image inspect --format '{{.Config.User}}' "$IMAGE")
case "$user" in ""|root|0|0:*|root:*) fail "the image runs as root ('$user')" ;; esac
label "image built" "$IMAGE from $BASE in $(( $(date +%s) - t )) s, user $user"
label "image size" "$size_mb MB ($bytes bytes; the base alone is $base_mb MB)"
# The runtime stage installed the project's packages with apt-get; they must be there, and
# lugred must run from them.
pkg=$(podman run --rm --entrypoint dpkg-query "$IMAGE" -W -f '${db:Status-Abbrev}${Package} ${Version}\n' lugred lugre-tools 2>"$WORK/dpkg.err") \
  || fail "the image lacks the lugred or lugre-tools package: $(head -3 "$WORK/dpkg.err")"
[ "$(grep -c '^ii ' <<< "$pkg")" = 2 ] || fail "lugred and lugre-tools are not both installed in the image: $pkg"
podman run --rm --entrypoint lugred "$IMAGE" --help > "$WORK/help.txt" 2>&1 \
  || fail "lugred --help failed in the image: $(head -3 "$WORK/help.txt")"
where=$(podman run --rm --entrypoint sh "$IMAGE" -c 'command -v lugred' 2>/dev/null)
label "installed from the packages" "$(sed 's/^ii //' <<< "$pkg" | paste -sd, -); $where --help ok"

# --- 5. lugred in a container -------------------------------------------------------------------
# With CURVE in this lugred (the security work), keys first: the image's own lugred-keys-init
# fills a daemon volume and a client volume, as compose's `keys` service does; lugred gets the
# daemon volume (the entry point turns CURVE on), the host's CLI the client keys.
KEYS_VOL=$CN-keys; CKEYS_VOL=$CN-client-keys
CURVE=""
if out_has '--secret-key ' podman run --rm --entrypoint lugred "$IMAGE" --help; then CURVE=1; fi
key_mounts=()
if [ -n "$CURVE" ]; then
  timeout 60 podman volume create "$KEYS_VOL" > /dev/null && timeout 60 podman volume create "$CKEYS_VOL" > /dev/null \
    || fail "podman volume create failed"
  timeout 60 podman run --rm --entrypoint lugred-keys-init \
    -v "$KEYS_VOL:/etc/lugred/keys" -v "$CKEYS_VOL:/etc/lugre/keys" "$IMAGE" > "$WORK/keys.log" 2>&1 \
    || { cat "$WORK/keys.log"; fail "lugred-keys-init failed"; }
  CK=$(podman volume inspect --format '{{.Mountpoint}}' "$CKEYS_VOL")
  for f in server controller controller_secret monitor monitor_secret; do
    [ -s "$CK/$f" ] || fail "lugred-keys-init made no $f: $(cat "$WORK/keys.log")"
  done
  key_mounts=(-v "$KEYS_VOL:/etc/lugred/keys:ro")
fi
# podman runs the image's HEALTHCHECK on a systemd timer; without systemd there is none, so the
# timer is left out and step 7 runs the check itself (the image's command, timeout and retries).
hc_opts=()
[ -d /run/systemd/system ] || hc_opts=(--health-interval disable)
timeout 60 podman run -d --name "$CN" "${hc_opts[@]}" "${key_mounts[@]}" \
  -p 127.0.0.1::5555 -p 127.0.0.1::5556 \
  "$IMAGE" --log-level info > "$WORK/cid" 2>"$WORK/run.err" \
  || { cat "$WORK/run.err"; fail "podman run failed"; }
ready=""
for _ in $(seq 1 150); do   # 30 s
  if out_has '^rpc=tcp://.* pub=tcp://' podman logs "$CN"; then ready=1; break; fi
  [ "$(podman inspect --format '{{.State.Running}}' "$CN")" = true ] || fail "lugred exited at start"
  sleep 0.2
done
[ -n "$ready" ] || fail "lugred printed no readiness line within 30 s"
hostport() { podman port "$CN" "$1/tcp" | sed -n '1s/.*://p'; }
RPC_PORT=$(hostport 5555); PUB_PORT=$(hostport 5556)
[ -n "$RPC_PORT" ] && [ -n "$PUB_PORT" ] || fail "podman published no ports"
RPC=tcp://127.0.0.1:$RPC_PORT
PUB=tcp://127.0.0.1:$PUB_PORT
clis() {   # L: the driving CLI (a controller key under CURVE); LM: the reader (a monitor key)
  L=("$CLI" --server "$RPC" --stream "$PUB" --timeout 3000 --retries 2)
  LM=("${L[@]}")
  if [ -n "$CURVE" ]; then
    L+=(--server-key "$CK/server" --key "$CK/controller")
    LM+=(--server-key "$CK/server" --key "$CK/monitor")
  fi
}
clis
in_container=$(podman logs "$CN" 2>/dev/null | grep -m1 '^rpc=' || true)
server=$(timeout 20 "${L[@]}" stats --json | /usr/bin/python3 -c 'import json,sys; print(json.load(sys.stdin)["server"])' 2>/dev/null) \
  || fail "lugre stats over $RPC failed"
label "lugred running" "$server in container $CN as user $(podman exec "$CN" id -un), inside: $in_container; host: $RPC, $PUB"
if [ -n "$CURVE" ]; then
  # Both ways in are closed to a client without an allowed key, and a monitor key only reads.
  if timeout 20 "$CLI" --server "$RPC" --timeout 1500 --retries 0 stats > "$WORK/nokey.txt" 2>&1; then
    fail "lugre stats without keys was answered: CURVE is not on"
  fi
  if timeout 20 "${LM[@]}" create > "$WORK/moncreate.txt" 2>&1; then
    fail "a monitor key could create a session"
  fi
  grep -qi 'monitor\|permission' "$WORK/moncreate.txt" || fail "a monitor's create failed for another reason: $(cat "$WORK/moncreate.txt")"
  label "CURVE on" "keys by lugred-keys-init; no key: no reply ($(tr '\n' ' ' < "$WORK/nokey.txt" | cut -c1-70)...); monitor key: create refused, reads allowed"
else
  label "CURVE on" "SKIPPED: this lugred has no --secret-key yet (security not in this build); lugred runs without CURVE"
fi

# --- 6. a session from outside ------------------------------------------------------------------
id=$(timeout 20 "${L[@]}" create --stream --batch 50 --label docker-ci) || fail "lugre create failed"
[[ "$id" =~ ^[0-9]+$ ]] || fail "lugre create printed '$id', not a session id"

# The stream: lugre watch (the CLI's SUB, gaps filled from the ring) and a raw SUB on the topic.
# The raw SUB has no ring to fill from, so it must be joined before the steps: it also follows
# a warm-up session, stepped one at a time until its first message arrives (no fixed sleep).
wid=$(timeout 20 "${L[@]}" create --stream --batch 1 --label docker-ci-warmup) || fail "lugre create (warm-up) failed"
NSTEPS=500
timeout 120 /usr/bin/python3 - "$PUB" "$id" "${CK:-}" "$CURVE" "$wid" > "$WORK/sub.txt" 2>&1 <<'EOF' &
import re, sys, time, zmq
ep, sid, ck, curve, wid = sys.argv[1:6]
ctx = zmq.Context()
s = ctx.socket(zmq.SUB)
if curve:   # czmq certificate files: public-key = "...", secret-key = "..."
    def key(path, what):
        return re.search(r'%s-key\s*=\s*"([^"]{40})"' % what, open(path).read()).group(1).encode()
    s.curve_serverkey = key(ck + "/server", "public")
    s.curve_publickey = key(ck + "/monitor", "public")
    s.curve_secretkey = key(ck + "/monitor_secret", "secret")
mine, warm = ("s/%s/" % sid).encode(), ("s/%s/" % wid).encode()
s.setsockopt(zmq.SUBSCRIBE, mine)
s.setsockopt(zmq.SUBSCRIBE, warm)
s.connect(ep)
print("subscribed", flush=True)
msgs = nbytes = 0
joined = False
deadline = time.time() + 90
while time.time() < deadline:
    if s.poll(2000 if msgs else 20000):
        frames = s.recv_multipart()
        if frames[0].startswith(warm):
            if not joined:
                print("joined", flush=True)
            joined = True
            continue
        msgs += 1
        nbytes += sum(len(f) for f in frames[1:])
        topic = frames[0].decode(errors="replace")
    elif msgs:
        break
print("messages %d bytes %d topic %s" % (msgs, nbytes, topic if msgs else "-"))
sys.exit(0 if msgs else 1)
EOF
BG_PIDS+=($!); SUB_PID=$!
# ZeroMQ's slow joiner: step the warm-up session until the raw SUB hears it (60 s of wall
# clock at most).
joined= w=0 until=$((SECONDS + 60))
while [ $SECONDS -lt $until ]; do
  grep -q joined "$WORK/sub.txt" 2>/dev/null && { joined=1; break; }
  timeout 20 "${L[@]}" step --count 1 --expect "$w" "$wid" > /dev/null || fail "lugre step (warm-up) failed"
  w=$((w + 1))
  sleep 0.2
done
[ -n "$joined" ] || fail "the raw SUB on $PUB heard nothing of the warm-up session in 60 s: $(cat "$WORK/sub.txt")"
# lugre watch after the warm-up (its --idle counts from its start), from seq 0: without
# --from it starts at the session's next sample when it asks, which the steps below may
# already have passed on a busy machine. What the stream brought before its SUB joined comes
# from the ring.
timeout 60 "${LM[@]}" watch --seq --from 0 --count "$NSTEPS" --idle 20000 "$id" > "$WORK/watch.csv" 2> "$WORK/watch.err" &
BG_PIDS+=($!); WATCH_PID=$!
for i in $(seq 1 10); do
  timeout 20 "${L[@]}" step --count $((NSTEPS / 10)) --expect $(( (i - 1) * NSTEPS / 10 )) "$id" > "$WORK/step.txt" \
    || fail "lugre step $i failed: $(cat "$WORK/step.txt")"
  sleep 0.1
done
timeout 20 "${L[@]}" get --json "$id" > "$WORK/get.json" || fail "lugre get failed"
read -r step_index t_now x_now < <(/usr/bin/python3 -c '
import json, sys
g = json.load(open(sys.argv[1]))
print(g["info"]["step_index"], g["info"]["t"], g["state"]["x"])' "$WORK/get.json") || fail "lugre get --json unreadable"
[ "$step_index" = "$NSTEPS" ] || fail "session $id is at step $step_index after $NSTEPS steps"
label "session created and stepped from outside" "id $id, $NSTEPS steps in 10 requests over $RPC; get: step $step_index, t $t_now s, x $x_now m"

wait "$WATCH_PID" || fail "lugre watch failed ($(tr '\n' ' ' < "$WORK/watch.err"))"
wait "$SUB_PID" || fail "the raw SUB on $PUB received nothing: $(cat "$WORK/sub.txt")"
BG_PIDS=()
rows=$(grep -c '^[0-9]' "$WORK/watch.csv" || true)
[ "$rows" = "$NSTEPS" ] || fail "lugre watch printed $rows samples, expected $NSTEPS"
/usr/bin/python3 - "$WORK/watch.csv" "$NSTEPS" <<'EOF' || fail "the watched samples are not the session's trace"
import csv, sys
rows = [r for r in csv.DictReader(open(sys.argv[1]))]
n = int(sys.argv[2])
seq = [int(r["seq"]) for r in rows]
t = [float(r["t"]) for r in rows]
assert seq == list(range(seq[0], seq[0] + n)), "sequence numbers not consecutive"
assert all(abs(t[i] - 0.01 * (seq[i] + 1)) < 1e-9 for i in range(n)), "t does not follow the steps"
EOF
gaps=$(grep -ci gap "$WORK/watch.err" || true)
first=$(grep -m1 '^[0-9]' "$WORK/watch.csv" | cut -d, -f1); last=$(grep '^[0-9]' "$WORK/watch.csv" | tail -1 | cut -d, -f1)
label "stream samples received" "$rows samples by lugre watch${CURVE:+ (monitor key)} over $PUB (seq $first..$last, t consecutive, $gaps gap reports); raw SUB: $(tail -1 "$WORK/sub.txt")"

# --- 7. health check ----------------------------------------------------------------------------
timeout 30 podman healthcheck run "$CN" > "$WORK/hc.txt" 2>&1 || fail "podman healthcheck run: $(cat "$WORK/hc.txt")"
status=""
for _ in $(seq 1 20); do
  status=$(podman inspect --format '{{.State.Health.Status}}' "$CN" 2>/dev/null || true)
  [ "$status" = healthy ] && break
  sleep 0.5
done
[ "$status" = healthy ] || fail "health status is '$status' after podman healthcheck run"
hc_log=$(podman inspect --format '{{range .State.Health.Log}}{{.ExitCode}} {{end}}' "$CN" 2>/dev/null || true)
label "health check healthy" "podman healthcheck run: exit 0; inspect: $status (exit codes: ${hc_log% })"

# --- 7b. a restart keeps the sessions, once lugred persists them --------------------------------
if out_has '--state-dir' podman exec "$CN" lugred --help; then
  timeout 60 podman restart -t 15 "$CN" > /dev/null 2> "$WORK/restart.err" || { cat "$WORK/restart.err"; fail "podman restart failed"; }
  ready=""
  for _ in $(seq 1 150); do
    [ "$(podman logs "$CN" 2>/dev/null | grep -c '^rpc=tcp://')" -ge 2 ] && { ready=1; break; }
    sleep 0.2
  done
  [ -n "$ready" ] || fail "lugred did not come back within 30 s of podman restart"
  RPC=tcp://127.0.0.1:$(hostport 5555); PUB=tcp://127.0.0.1:$(hostport 5556)
  clis
  timeout 20 "${L[@]}" get --json "$id" > "$WORK/get2.json" || fail "session $id is gone after a restart with --state-dir"
  again=$(/usr/bin/python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["info"]["step_index"])' "$WORK/get2.json")
  [ "$again" = "$NSTEPS" ] || fail "session $id came back at step $again, not $NSTEPS"
  label "restart keeps sessions" "podman restart: session $id back from the state volume at step $again"
else
  label "restart keeps sessions" "SKIPPED: this lugred has no --state-dir yet (persistence not landed); sessions live in memory only"
fi

# --- 8. stop and remove -------------------------------------------------------------------------
# (podman 4.3 tries to remove a systemd healthcheck timer here even when it made none and logs
# an error about /run/systemd/private; it is harmless, so stderr is shown only on failure.)
timeout 60 podman stop -t 15 "$CN" > /dev/null 2> "$WORK/stop.err" || { cat "$WORK/stop.err"; fail "podman stop failed"; }
code=$(podman inspect --format '{{.State.ExitCode}}' "$CN")
[ "$code" = 0 ] || fail "lugred exited with status $code on SIGTERM"
out_has 'stopping' podman logs "$CN" || fail "lugred's log has no clean stop"
timeout 60 podman rm -v "$CN" > /dev/null 2> "$WORK/rm.err" || { cat "$WORK/rm.err"; fail "podman rm failed"; }
if [ -n "$CURVE" ]; then
  timeout 60 podman volume rm "$KEYS_VOL" "$CKEYS_VOL" > /dev/null 2>&1 || fail "podman volume rm failed"
fi
label "stopped and removed" "lugred exited 0 on SIGTERM; container $CN and its volumes removed"
say "all checks passed in $(elapsed) (image $IMAGE, $size_mb MB)"
echo "docker-ci: $PASSED passed, 0 failed, $SKIPPED skipped"
