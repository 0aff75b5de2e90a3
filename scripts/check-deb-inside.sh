#!/usr/bin/env bash
# scripts/check-deb-inside.sh: run by scripts/check-deb.sh as root in a fresh Debian 12 container
# with the packages in /debs. A server's life with them, from install to purge:
#   1. apt-get install of the packages (their dependencies from the mirror);
#   2. lugred --version; lugred started as lugred.service starts it: its User/Group, a clean
#      environment plus EnvironmentFile, StateDirectory (made as systemd makes it), UMask and the
#      ExecStart line, all read from the installed unit; with setpriv: no new privileges, no
#      capabilities; a Type=notify unit needs a lugred with sd_notify (linked to libsystemd);
#   3. a session created, stepped and read back with the installed CLI over loopback; SIGTERM
#      (exit 0) writes it to the state folder, owned by lugred; a second start brings it back;
#   4. with liblugre-dev: pkg-config finds lugre-client, and examples/outside-controller (in
#      /check/controller) builds against it, when a compiler is there, and drives lugred;
#   5. apt-get purge of the packages and autoremove of their dependencies; the file system must
#      be as before the install but for what purge leaves: the system user lugred (Debian leaves
#      system users) and apt's and dpkg's own records.
# Environment: CHECK_PACKAGES, the names of the packages to purge (all of /debs).
set -euo pipefail
say() { printf 'check-deb: [container] %s\n' "$*"; }
fail() { printf 'check-deb: FAIL: [container] %s\n' "$*" >&2; exit 1; }
export DEBIAN_FRONTEND=noninteractive
W=$(mktemp -d)
PID=""
cleanup() {
  local rc=$?
  if [ -n "$PID" ] && kill -0 "$PID" 2>/dev/null; then kill "$PID"; wait "$PID" 2>/dev/null || true; fi
  if [ "$rc" -ne 0 ] && [ -s "$W/lugred.err" ]; then sed 's/^/  | /' "$W/lugred.err" >&2; fi
  exit "$rc"
}
trap cleanup EXIT

# What is on the disk, less what changes by itself (caches, logs, apt's lists, dpkg's database).
snapshot() {
  find / -xdev \( -path /proc -o -path /sys -o -path /dev -o -path /run -o -path /tmp \
       -o -path /var/tmp -o -path /var/cache -o -path /var/log -o -path /var/lib/apt \
       -o -path /var/lib/dpkg -o -path /debs -o -path /check \) -prune -o -print | sort
}

timeout 300 apt-get update -qq > "$W/apt.log" 2>&1 || { tail -20 "$W/apt.log"; fail "apt-get update"; }
snapshot > "$W/before"
t0=$SECONDS
if ! (cd /debs && timeout 900 apt-get install -y -qq --no-install-recommends ./*.deb) > "$W/apt.log" 2>&1; then
  tail -30 "$W/apt.log"; fail "apt-get install /debs/*.deb"
fi
say "[ok] apt-get install: $(ls /debs | tr '\n' ' ')in $((SECONDS - t0)) s"

ver=$(lugred --version)
want=$(dpkg-query -W -f '${Version}' lugred)
case "$ver" in "lugred $want "*|"lugred $want") ;; *) fail "lugred --version says '$ver', the package is $want" ;; esac
say "[ok] $(command -v lugred) --version: $ver"

# --- lugred as its unit runs it --------------------------------------------------------------
UNIT=$(dpkg -L lugred | grep '/systemd/system/lugred.service$')
key() { sed -n "s/^$1=//p" "$UNIT" | tail -1; }
U=$(key User); G=$(key Group); EXEC=$(key ExecStart); ENVF=$(key EnvironmentFile)
SD=/var/lib/$(key StateDirectory); SDMODE=$(key StateDirectoryMode); UMASK=$(key UMask)
ENVF=${ENVF#-}
[ -n "$U" ] && [ -n "$EXEC" ] && [ -f "$ENVF" ] || fail "$UNIT lacks User=, ExecStart= or its EnvironmentFile $ENVF"
if [ "$(key Type)" = notify ]; then   # systemd would wait for READY=1 in vain without it
  ldd /usr/bin/lugred | grep -q 'libsystemd\.so' || fail "$UNIT is Type=notify, but lugred has no sd_notify (built without libsystemd)"
fi
pw=$(getent passwd "$U") || fail "no user $U after the install (sysusers.d)"
[ "$(echo "$pw" | cut -d: -f3)" -lt 1000 ] || fail "user $U is not a system user: $pw"
install -d -o "$U" -g "$G" -m "${SDMODE:-0755}" "$SD"   # what StateDirectory= does at start
HOME_DIR=$(echo "$pw" | cut -d: -f6)
start() {   # the unit's start: user, group, environment, umask, command line
  : > "$W/lugred.out"
  setpriv --reuid="$U" --regid="$G" --init-groups --no-new-privs --inh-caps=-all --bounding-set=-all \
    env -i PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin HOME="$HOME_DIR" \
        USER="$U" LOGNAME="$U" SHELL=/usr/sbin/nologin STATE_DIRECTORY="$SD" \
    bash -c 'set -a; . "$1"; set +a; umask "$2"; eval "exec $3"' unit "$ENVF" "${UMASK:-0022}" "$EXEC" \
    > "$W/lugred.out" 2> "$W/lugred.err" &
  PID=$!
  for _ in $(seq 1 150); do
    grep -q '^rpc=' "$W/lugred.out" && return 0
    kill -0 "$PID" 2>/dev/null || fail "lugred exited at start"
    sleep 0.2
  done
  fail "lugred printed no rpc= line in 30 s"
}
stop() {
  kill -TERM "$PID"
  local rc=0
  wait "$PID" || rc=$?
  PID=""
  [ "$rc" -eq 0 ] || fail "lugred exited with status $rc on SIGTERM"
}
start
read -r rpc_ep _ < "$W/lugred.out"
RPC=${rpc_ep#rpc=}
case "$RPC" in tcp://127.0.0.1:*) ;; *) fail "lugred bound $RPC, not loopback as /etc/default/lugred says" ;; esac
who="uid $(stat -c %U "/proc/$PID"), NoNewPrivs $(awk '/^NoNewPrivs/ { print $2 }' "/proc/$PID/status"), CapEff $(awk '/^CapEff/ { print $2 }' "/proc/$PID/status")"
say "[ok] lugred as the unit starts it: $EXEC (user $U, $ENVF, state $SD); pid $PID, $who; $(tr '\n' ' ' < "$W/lugred.out")"

L=(lugre --server "$RPC" --timeout 3000 --retries 2)
id=$(timeout 20 "${L[@]}" create --label check-deb) || fail "lugre create"
[[ "$id" =~ ^[0-9]+$ ]] || fail "lugre create printed '$id'"
timeout 20 "${L[@]}" step --count 250 "$id" > /dev/null || fail "lugre step"
at() { timeout 20 "${L[@]}" get --json "$id" | grep -o '"step_index":[0-9]*' | cut -d: -f2; }
n=$(at) || fail "lugre get"
[ "$n" = 250 ] || fail "session $id is at step '$n' after 250 steps"
say "[ok] session $id created, stepped 250 times and read back with $(command -v lugre)"

# liblugre-dev: an outside program finds the libraries through pkg-config and runs against lugred
if dpkg-query -W -f '${db:Status-Abbrev}' liblugre-dev 2>/dev/null | grep -q '^ii'; then
  mv=$(pkg-config --modversion lugre-client) || fail "pkg-config finds no lugre-client"
  [ "$mv" = "${want%%-*}" ] || fail "pkg-config says lugre-client $mv, the package is $want"
  CC=$(command -v cc || command -v gcc || ls /usr/bin/gcc-[0-9]* 2>/dev/null | head -1 || true)
  if [ -n "$CC" ] && [ -f /usr/include/stdio.h ] && [ -f /check/controller/controller.c ]; then
    # shellcheck disable=SC2046  # pkg-config's flags are words
    "$CC" -O2 -Wall -Wextra -Werror -o "$W/controller" /check/controller/controller.c \
      $(pkg-config --cflags --libs lugre-client) -lm || fail "examples/outside-controller does not build against liblugre-dev"
    timeout 60 "$W/controller" --server "$RPC" --target 1.0 > "$W/controller.out" 2>&1 \
      || { cat "$W/controller.out"; fail "the outside controller missed its target"; }
    say "[ok] liblugre-dev: pkg-config lugre-client $mv; examples/outside-controller built with $CC against it, linked to $(ldd "$W/controller" | grep -o 'liblugre-client.so.0 => [^ ]*'), drove lugred to its target"
  else
    say "[ok] liblugre-dev: pkg-config lugre-client $mv (no C compiler and libc headers here: the outside controller is built by scripts/check-install.sh)"
  fi
fi

stop
snap=$SD/sessions/$id.snap
[ -f "$snap" ] || fail "no $snap after SIGTERM: $(ls -lR "$SD")"
perm=$(stat -c '%U:%G %a' "$snap")
[ "$perm" = "$U:$G 600" ] || fail "$snap is $perm, not $U:$G 600 (UMask=$UMASK)"
start
n=$(at) || fail "session $id is gone after a restart"
[ "$n" = 250 ] || fail "session $id came back at step $n"
stop
say "[ok] SIGTERM: exit 0, $snap ($perm); restarted: session $id back at step $n"

# --- purge ------------------------------------------------------------------------------------
# shellcheck disable=SC2086  # a list of package names
dpkg -L $CHECK_PACKAGES | sort -u > "$W/owned"
t0=$SECONDS
timeout 300 apt-get purge -y -qq $CHECK_PACKAGES > "$W/apt.log" 2>&1 || { tail -20 "$W/apt.log"; fail "apt-get purge"; }
timeout 300 apt-get autoremove --purge -y -qq > "$W/apt.log" 2>&1 || { tail -20 "$W/apt.log"; fail "apt-get autoremove"; }
snapshot > "$W/after"
# What purge may leave: the user's entries (and the backups sysusers writes beside them), and
# ld.so's cache.
left=$(comm -13 "$W/before" "$W/after" | grep -v -x -e '/etc/passwd-' -e '/etc/group-' \
        -e '/etc/shadow-' -e '/etc/gshadow-' -e '/etc/ld.so.cache' || true)
gone=$(comm -23 "$W/before" "$W/after" | grep -v -x -e '/etc/ld.so.cache' || true)
# Ours: what the packages held and any path of lugre's. Others may be empty folders only (dpkg
# keeps a folder whose files the base image's path-exclude left out, e.g. a dependency's doc).
ours=$(grep -x -F -f "$W/owned" <<< "$left" || true; grep -i lugre <<< "$left" || true)
[ -z "$ours" ] || fail "left after purge: $(sort -u <<< "$ours" | tr '\n' ' ')"
others=""
while IFS= read -r f; do
  [ -n "$f" ] || continue
  if [ -d "$f" ] && [ -z "$(ls -A "$f")" ]; then others+="$f "; else fail "left after purge: $f"; fi
done <<< "$left"
[ -z "$gone" ] || fail "gone after purge that was there before: $(echo "$gone" | tr '\n' ' ')"
still=$(dpkg-query -W -f '${Package} ${db:Status-Abbrev}\n' $CHECK_PACKAGES 2>/dev/null | grep -v ' un *$' || true)
[ -z "$still" ] || fail "still known to dpkg after purge: $still"
say "[ok] purged and autoremoved in $((SECONDS - t0)) s: nothing of lugred's left but the system user $(getent passwd "$U" | cut -d: -f1,3,6) (kept, as Debian keeps system users)${others:+; empty folders of dependencies: $others}"
