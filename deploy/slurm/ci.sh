#!/usr/bin/env bash
# deploy/slurm/ci.sh: a real Slurm run of a sharded sweep on this one machine.
#
# Installs Slurm from Debian (slurmctld slurmd slurm-client munge, no recommends), starts a
# one-node cluster by hand in a run folder of its own (munged as the munge user on its own
# socket, slurmctld, slurmd -N localhost; the CPU layout slurmd -C prints; every address
# 127.0.0.1), then with deploy/slurm/submit.sh:
#   1. an array of 4 shards and the gather (--dependency=afterok), waited for by polling squeue
#      once a second; the gathered CSV must equal the unsharded sweep row for row;
#   2. the same with shard 2 failing on purpose (a folder where its file must go: the rename
#      fails), the gather refusing (naming shard 2), then only index 2 resubmitted
#      (INDEXES=2, LUGRE_SHARD_COUNT=4) with a gather of its own: equal again, and the other
#      shards' files untouched;
#   3. the same sweep as 1 shard and as 4, in LUGRE_SLURM_PAIRS (2) adjacent pairs, for the
#      4-shard / 1-shard wall-time ratio (the median of the pairs').
# Every daemon is stopped through its pid file after checking /proc/PID/comm (never by name),
# on any exit. Running it again clears what a previous run left (its daemons, pid files,
# sockets, state). Prints one labelled line per result, or "FAIL: ..." and exits 1.
#
#   bash deploy/slurm/ci.sh        # LUGRE_CLI=path/to/lugre, LUGRE_SLURM_RUN=folder (defaults:
#                                  # build/default/bin/lugre, /tmp/lugre-slurm-ci)
set -euo pipefail
cd "$(dirname "$0")/../.."
SRC=$PWD
RUN=${LUGRE_SLURM_RUN:-/tmp/lugre-slurm-ci}
T0=$(date +%s)
say() { printf 'slurm-ci: %s\n' "$*"; }
fail() {
  printf 'slurm-ci: FAIL: %s\n' "$*" >&2
  for f in "$RUN"/log/*.log; do [ -f "$f" ] && { echo "--- $f (last 15 lines)" >&2; tail -n 15 "$f" >&2; }; done
  exit 1
}

# ---- packages and the CLI -------------------------------------------------------------------
need=()
for c in slurmctld:slurmctld slurmd:slurmd sbatch:slurm-client munged:munge; do
  command -v "${c%%:*}" > /dev/null || need+=("${c#*:}")
done
if [ ${#need[@]} -gt 0 ]; then
  [ "$(id -u)" -eq 0 ] || fail "missing ${need[*]} (apt-get install --no-install-recommends ${need[*]})"
  say "installing ${need[*]}"
  timeout 300 apt-get update -qq > /dev/null && DEBIAN_FRONTEND=noninteractive timeout 600 \
    apt-get install -y -qq --no-install-recommends slurmctld slurmd slurm-client munge > /dev/null \
    || fail "apt-get install slurmctld slurmd slurm-client munge failed"
fi
[ "$(id -u)" -eq 0 ] || fail "runs as root (munged as the munge user, slurmd as root)"
CLI=${LUGRE_CLI:-$SRC/build/default/bin/lugre}
if [ -z "${LUGRE_CLI:-}" ]; then
  if [ ! -f build/default/build.ninja ]; then
    bash scripts/deps.sh > /dev/null && timeout 600 cmake --preset default > /dev/null || fail "cmake --preset default failed"
  fi
  timeout 900 cmake --build build/default --target lugre > /dev/null || fail "building the lugre CLI failed"
fi
[ -x "$CLI" ] || fail "no lugre CLI at $CLI"
CLI=$(cd "$(dirname "$CLI")" && pwd)/$(basename "$CLI")

# ---- daemons: stop by pid file, never by name -------------------------------------------------
# stop NAME PIDFILE: TERM the process of PIDFILE if /proc/PID/comm is NAME (else the file is
# stale), wait for it (10 s), then KILL; removes the pid file.
stop() {
  local name=$1 file=$2 pid comm i
  [ -f "$file" ] || return 0
  pid=$(tr -dc '0-9' < "$file" || true)
  if [ -n "$pid" ] && comm=$(cat "/proc/$pid/comm" 2> /dev/null) && [ "$comm" = "$name" ]; then
    kill -TERM "$pid" 2> /dev/null || true
    for i in $(seq 1 100); do [ -d "/proc/$pid" ] || break; sleep 0.1; done
    if [ -d "/proc/$pid" ] && [ "$(cat "/proc/$pid/comm" 2> /dev/null)" = "$name" ]; then
      kill -KILL "$pid" 2> /dev/null || true
    fi
  fi
  rm -f "$file"
}
stop_all() {
  # Jobs still queued or running (a run killed half-way): cancel them while slurmctld is up,
  # so that no task of ours outlives its cluster.
  local jobs i
  if [ -f "$RUN/slurm.conf" ] && [ -f "$RUN/run/slurmctld.pid" ]; then
    jobs=$(SLURM_CONF=$RUN/slurm.conf timeout 10 squeue -h -o %i 2> /dev/null || true)
    if [ -n "$jobs" ]; then
      SLURM_CONF=$RUN/slurm.conf timeout 10 scancel $jobs 2> /dev/null || true
      for i in $(seq 1 50); do
        [ -z "$(SLURM_CONF=$RUN/slurm.conf timeout 10 squeue -h -o %i 2> /dev/null)" ] && break
        sleep 0.2
      done
    fi
  fi
  stop slurmd "$RUN/run/slurmd.pid"
  stop slurmctld "$RUN/run/slurmctld.pid"
  stop munged "$RUN/munge/munged.pid"
}
on_exit() {
  local rc=$?
  set +e
  stop_all
  if [ $rc -eq 0 ]; then say "stopped munged, slurmctld, slurmd (by their pid files)"; fi
  exit $rc
}
trap on_exit EXIT
trap 'exit 130' INT TERM

# A previous run's daemons (their pid files are in our folder) and whatever it left.
stop_all
rm -rf "$RUN"
mkdir -p "$RUN"/{run,log,state,spool,out}
install -d -m 0755 -o munge -g munge "$RUN/munge"   # munged wants x for all on its socket folder
chmod 0755 "$RUN"

# A port nobody listens on, from a start value (slurmctld and slurmd bind 0.0.0.0).
free_port() {
  local p=$1
  while (exec 3<> "/dev/tcp/127.0.0.1/$p") 2> /dev/null; do p=$((p + 2)); done
  echo "$p"
}
CTLD_PORT=$(free_port "${LUGRE_SLURMCTLD_PORT:-6817}")
SLURMD_PORT=$(free_port "${LUGRE_SLURMD_PORT:-$((CTLD_PORT + 1))}")

# ---- munge ------------------------------------------------------------------------------------
MSOCK=$RUN/munge/munge.socket
runuser -u munge -- /usr/sbin/munged --socket="$MSOCK" --pid-file="$RUN/munge/munged.pid" \
  --log-file="$RUN/munge/munged.log" --seed-file="$RUN/munge/munged.seed" \
  || { cat "$RUN/munge/munged.log" >&2 2> /dev/null; fail "munged did not start"; }
for i in $(seq 1 50); do [ -S "$MSOCK" ] && break; sleep 0.1; done
[ -S "$MSOCK" ] || fail "munged made no socket at $MSOCK"
munge -s ok --socket="$MSOCK" | unmunge --socket="$MSOCK" > /dev/null || fail "munge/unmunge round trip failed"

# ---- slurm.conf -------------------------------------------------------------------------------
layout=$(slurmd -C | sed -nE '1s/^NodeName=[^ ]+ //p')
export SLURM_CONF=$RUN/slurm.conf
cat > "$SLURM_CONF" <<CONF
ClusterName=lugreci
SlurmctldHost=localhost(127.0.0.1)
SlurmctldPort=$CTLD_PORT
SlurmdPort=$SLURMD_PORT
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$MSOCK
SlurmUser=root
SlurmdUser=root
MailProg=/bin/true
StateSaveLocation=$RUN/state
SlurmdSpoolDir=$RUN/spool
SlurmctldPidFile=$RUN/run/slurmctld.pid
SlurmdPidFile=$RUN/run/slurmd.pid
SlurmctldLogFile=$RUN/log/slurmctld.log
SlurmdLogFile=$RUN/log/slurmd.log
SlurmctldDebug=${LUGRE_SLURM_DEBUG:-info}
SlurmdDebug=${LUGRE_SLURM_DEBUG:-info}
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/filetxt
JobCompLoc=$RUN/log/jobcomp.log
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
MinJobAge=600
DependencyParameters=kill_invalid_depend
NodeName=localhost NodeAddr=127.0.0.1 $layout State=UNKNOWN
PartitionName=ci Nodes=localhost Default=YES MaxTime=INFINITE State=UP
CONF

# ---- slurmctld, slurmd ------------------------------------------------------------------------
t_up=$(date +%s.%N)
slurmctld -f "$SLURM_CONF" || fail "slurmctld did not start"
# (no "| grep -q" or "| head" under pipefail: a reader quitting early can fail the writer
# with SIGPIPE, and so the pipeline)
for i in $(seq 1 100); do [[ "$(scontrol ping 2> /dev/null)" == *UP* ]] && break; sleep 0.1; done
[[ "$(scontrol ping 2>&1)" == *UP* ]] || fail "slurmctld does not answer scontrol ping"
slurmd -f "$SLURM_CONF" -N localhost || fail "slurmd did not start"
state=""
for i in $(seq 1 300); do
  state=$(sinfo -h -N -o %T 2> /dev/null | sed -n 1p || true)
  [ "$state" = idle ] && break
  sleep 0.1
done
[ "$state" = idle ] || fail "node localhost is '$state', not idle, after 30 s"
say "[cluster up] munged, slurmctld (port $CTLD_PORT), slurmd -N localhost (port $SLURMD_PORT) in $RUN; node localhost idle after $(awk "BEGIN{printf \"%.1f\", $(date +%s.%N) - $t_up}") s; $layout"

# ---- the sweep --------------------------------------------------------------------------------
ARGS=(--preset paper-fig4 --vary sigma2=0:1:40 --vary vp=0.1:2:50 --until 20)
t=$(date +%s.%N)
"$CLI" sweep "${ARGS[@]}" --quiet > "$RUN/out/whole.csv" || fail "the unsharded sweep failed"
t_serial=$(awk "BEGIN{printf \"%.2f\", $(date +%s.%N) - $t}")
points=$(($(wc -l < "$RUN/out/whole.csv") - 1))
say "[unsharded sweep] $points points (${ARGS[*]}) in $t_serial s, directly, no Slurm"

# wait_job TIMEOUT ID: polls squeue once a second until job ID (every task of an array) is
# neither pending nor running, or pends on a dependency that can never be satisfied. Gone is
# an empty answer, or "Invalid job id" once slurmctld has purged it; any other failure of
# squeue (slurmctld busy) is asked again.
wait_job() {
  local timeout=$1 id=$2 s=0 q
  while :; do
    if q=$(squeue -h -j "$id" -o %r 2> "$RUN/squeue.err"); then
      [ -n "$q" ] || return 0
      [ "$q" = DependencyNeverSatisfied ] && return 0
    elif grep -q "Invalid job id" "$RUN/squeue.err"; then
      return 0
    fi
    [ $s -lt "$timeout" ] || fail "job $id still queued after $timeout s: $(squeue -j "$id" 2>&1)"
    sleep 1
    s=$((s + 1))
  done
}
# task_states ID: "index:STATE:exit" for every task of job (array) ID, sorted by index.
task_states() {
  scontrol -o show job "$1" | sed -nE 's/.*ArrayTaskId=([0-9]+) .*JobState=([A-Z_]+) .*ExitCode=([0-9]+:[0-9]+).*/\1:\2:\3/p; t; s/.*JobState=([A-Z_]+) .*ExitCode=([0-9]+:[0-9]+).*/-:\1:\2/p' | sort -n
}
job_state() { scontrol -o show job "$1" | sed -nE 's/.*JobState=([A-Z_]+).*/\1/p' | sed -n 1p; }

# run_sweep N DIR OUT [INDEXES]: submits the array and the gather (submit.sh) and waits; sets
# A (the array's job id), G (the gather's) and T (seconds from submission until both are out
# of the queue, polled once a second).
run_sweep() {
  local n=$1 dir=$2 out=$3 idx=${4:-} ids t
  t=$(date +%s.%N)
  ids=$(cd "$RUN/out" && INDEXES=$idx LUGRE=$CLI bash "$SRC/deploy/slurm/submit.sh" "$n" "$dir" "$out" -- "${ARGS[@]}") \
    || fail "submit.sh $n failed: $ids"
  read -r A G <<< "$ids"
  wait_job 600 "$A"
  wait_job 600 "$G"
  T=$(awk "BEGIN{printf \"%.1f\", $(date +%s.%N) - $t}")
}
same_rows() { # FILE: equal to the unsharded sweep, byte for byte (so row for row)
  cmp -s "$1" "$RUN/out/whole.csv" && [ "$(wc -l < "$1")" -eq $((points + 1)) ]
}

# 1. four shards and the gather
run_sweep 4 "$RUN/out/four" "$RUN/out/four.csv"; a4=$A g4=$G t4=$T
st=$(task_states "$a4" | tr '\n' ' ')
[ "$(task_states "$a4" | grep -c ':COMPLETED:0:0$')" -eq 4 ] || fail "array $a4: $st"
[ "$(job_state "$g4")" = COMPLETED ] || fail "gather $g4: $(job_state "$g4")"
[ -f "$RUN/out/four.csv" ] || fail "no gathered file"
same_rows "$RUN/out/four.csv" || fail "the gathered CSV differs from the unsharded sweep: $(diff "$RUN/out/four.csv" "$RUN/out/whole.csv" | sed -n 1,5p)"
rows=$(for i in 0 1 2 3; do echo $(($(wc -l < "$RUN/out/four/shard-000$i-of-0004.csv") - 2)); done | paste -sd+)
say "[4 shards] array $a4 tasks $st; gather $g4 COMPLETED; wall $t4 s from sbatch to the gather's end"
say "[gathered == unsharded] $RUN/out/four.csv: $points rows ($rows), byte for byte the unsharded sweep; source lines: $(grep -ho 'from .*' "$RUN/out"/lugre-sweep-"$a4"_*.out 2> /dev/null | sed -n 1,2p | tr '\n' ';')"

# 2. shard 2 fails on purpose: a folder stands where its file must go
mkdir -p "$RUN/out/retry/shard-0002-of-0004.csv"
run_sweep 4 "$RUN/out/retry" "$RUN/out/retry.csv"; a2=$A g2=$G
st=$(task_states "$a2" | tr '\n' ' ')
[[ " $st" == *" 2:FAILED:1:0 "* ]] || fail "shard 2 did not fail: $st"
[ "$(task_states "$a2" | grep -c ':COMPLETED:0:0$')" -eq 3 ] || fail "array $a2: $st"
gs=$(job_state "$g2")
case $gs in CANCELLED | PENDING) ;; *) fail "gather $g2 after a failed shard: $gs (expected it never to run)";; esac
[ "$gs" = PENDING ] && scancel "$g2"
[ ! -f "$RUN/out/retry.csv" ] || fail "a gathered file appeared although shard 2 failed"
msg=$("$CLI" sweep-gather "$RUN/out/retry" 2>&1 > /dev/null) && fail "sweep-gather passed with shard 2 missing"
[[ "$msg" == *"1 of 4 shards missing: 2 (shard-0002-of-0004.csv)"* ]] || fail "sweep-gather said: $msg"
say "[shard 2 failed on purpose] array $a2 tasks $st; gather $g2 $gs (afterok never satisfied); sweep-gather: $msg"
sums_before=$(cd "$RUN/out/retry" && sha256sum shard-000[013]-of-0004.csv)
rmdir "$RUN/out/retry/shard-0002-of-0004.csv"
run_sweep 4 "$RUN/out/retry" "$RUN/out/retry.csv" 2; a2r=$A g2r=$G t2r=$T
st=$(task_states "$a2r" | tr '\n' ' ')
[ "$st" = "2:COMPLETED:0:0 " ] || fail "resubmitted index 2 (job $a2r): $st"
[ "$(job_state "$g2r")" = COMPLETED ] || fail "gather $g2r after the resubmission: $(job_state "$g2r")"
same_rows "$RUN/out/retry.csv" || fail "after the resubmission the gathered CSV differs from the unsharded sweep"
[ "$(cd "$RUN/out/retry" && sha256sum shard-000[013]-of-0004.csv)" = "$sums_before" ] || fail "the resubmission touched other shards' files"
cmp -s "$RUN/out/retry/shard-0002-of-0004.csv" "$RUN/out/four/shard-0002-of-0004.csv" || fail "resubmitted shard 2 differs from the first run's shard 2"
src=$(grep -ho 'shard 2/4, from [^)]*' "$RUN/out"/lugre-sweep-"$a2r"_2.out 2> /dev/null || true)
src="$src; the task saw $(grep -ho 'array min [^)]*' "$RUN/out"/lugre-sweep-"$a2r"_2.out 2> /dev/null || true)"
say "[index 2 resubmitted] sbatch --array=2 with LUGRE_SHARD_COUNT=4: job $a2r tasks $st ($src); gather $g2r COMPLETED in $t2r s; gathered == unsharded byte for byte; shards 0, 1, 3 untouched; shard 2 == the first run's"

# 3. 1 shard against 4, in adjacent pairs (the machine's load changes; a pair shares it)
pairs=${LUGRE_SLURM_PAIRS:-2}
t1s=() t4s=() prs=()
for r in $(seq 1 "$pairs"); do
  run_sweep 1 "$RUN/out/one-$r" "$RUN/out/one-$r.csv"; a1=$A t1=$T
  [ "$(task_states "$a1" | grep -c ':COMPLETED:0:0$')" -eq 1 ] || fail "1-shard array $a1: $(task_states "$a1")"
  same_rows "$RUN/out/one-$r.csv" || fail "the 1-shard gathered CSV differs from the unsharded sweep"
  run_sweep 4 "$RUN/out/four-$r" "$RUN/out/four-$r.csv"; a4r=$A t4r=$T
  [ "$(task_states "$a4r" | grep -c ':COMPLETED:0:0$')" -eq 4 ] || fail "4-shard array $a4r: $(task_states "$a4r")"
  same_rows "$RUN/out/four-$r.csv" || fail "the 4-shard gathered CSV differs from the unsharded sweep"
  t1s+=("$t1") t4s+=("$t4r") prs+=("$(awk "BEGIN{printf \"%.2f\", $t4r / $t1}")")
done
ratio=$(printf '%s\n' "${prs[@]}" | sort -n | awk '{v[NR]=$1} END{print (NR%2) ? v[(NR+1)/2] : sprintf("%.2f", (v[NR/2]+v[NR/2+1])/2)}')
say "[4 vs 1 shard] $points points, wall from sbatch to the gather's end (polled once a second) on $(nproc) CPUs (load average $(cut -d' ' -f1 /proc/loadavg)): 1 shard ${t1s[*]} s, 4 shards ${t4s[*]} s; pair ratios 4/1 ${prs[*]}, median $ratio; unsharded without Slurm $t_serial s"
say "passed in $(( $(date +%s) - T0 )) s"
