#!/usr/bin/env bash
# Builds the libFuzzer targets of fuzz/ with clang under AddressSanitizer and
# UndefinedBehaviorSanitizer (every library instrumented: -fsanitize=fuzzer-no-link) and runs
# each from the committed seed corpus and past findings (fuzz/regressions/). Exits non-zero on
# a finding (a crash, a sanitizer report, a leak, a timeout); the input is left in
# build/fuzz/findings/.
#   scripts/fuzz.sh [--seconds S | --runs N[,N,N]] [--seed S] [--regen] [TARGET...]
#     --seconds S  exploratory: run time per target (default 60, or FUZZ_SECONDS)
#     --runs N     deterministic (CI): N mutations per target after replaying every input
#                  (one N, or one per target in order), with --seed: the same commit always
#                  gets the same verdict
#     --seed S     libFuzzer's seed (default 1 with --runs; random by time otherwise)
#     --regen      rewrite fuzz/corpus/ with gen_corpus before fuzzing
#     TARGET       fuzz_request, fuzz_snapshot, fuzz_session_file (default: all three)
# Installs clang-14 and libclang-rt-14-dev (Debian 12) when they are missing.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${FUZZ_SECONDS:-60}"
runs=""
seed=""
regen=0
targets=()
while [ $# -gt 0 ]; do
  case "$1" in
    --seconds) seconds="$2"; shift 2 ;;
    --runs) runs="$2"; shift 2 ;;
    --seed) seed="$2"; shift 2 ;;
    --regen) regen=1; shift ;;
    -h|--help) sed -n '2,16p' "$0"; exit 0 ;;
    fuzz_*) targets+=("$1"); shift ;;
    *) echo "fuzz.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
[ ${#targets[@]} -gt 0 ] || targets=(fuzz_request fuzz_snapshot fuzz_session_file)

bash scripts/deps.sh
sudo=""
if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
need=()
for p in clang-14 libclang-rt-14-dev; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || need+=("$p")
done
if [ ${#need[@]} -gt 0 ]; then
  echo "fuzz: installing ${need[*]}"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${need[@]}"
fi

build=build/fuzz
flags="-g -O1 -fno-omit-frame-pointer -fsanitize=fuzzer-no-link,address,undefined"
flags="$flags -fno-sanitize-recover=undefined"
cmake -S . -B "$build" -G Ninja -DCMAKE_C_COMPILER=clang-14 -DCMAKE_BUILD_TYPE=Debug \
  -DCMAKE_C_FLAGS="$flags" -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" \
  -DLUGRE_FUZZ=ON -DLUGRE_BUILD_TESTS=OFF -DLUGRE_BUILD_BENCH=OFF >/dev/null
cmake --build "$build" --target gen_corpus "${targets[@]}"
if [ "$regen" = 1 ]; then
  rm -rf fuzz/corpus
  "$build/fuzz/gen_corpus" fuzz/corpus
  echo "fuzz: corpus regenerated in fuzz/corpus"
fi

mkdir -p "$build/findings"
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:allocator_may_return_null=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
IFS=, read -r -a runs_list <<<"$runs"
[ -n "$runs" ] && [ -z "$seed" ] && seed=1
status=0
i=0
for t in "${targets[@]}"; do
  if [ -n "$runs" ]; then
    n="${runs_list[$i]:-${runs_list[$((${#runs_list[@]} - 1))]}}"
    budget=(-runs="$n" -seed="$seed")
    what="$n runs, seed $seed"
  else
    budget=(-max_total_time="$seconds")
    [ -n "$seed" ] && budget+=(-seed="$seed")
    what="${seconds} s"
  fi
  i=$((i + 1))
  work="$build/corpus/$t" # the run's own copy: new inputs never touch the committed seeds
  rm -rf "$work"
  mkdir -p "$work"
  cp fuzz/corpus/"$t"/* "$work"/
  log="$build/$t.log"
  echo "== $t: $what, from $(ls fuzz/corpus/"$t" | wc -l) seeds and" \
    "$(ls fuzz/regressions/"$t" 2>/dev/null | wc -l) regression inputs"
  rc=0
  # the regressions directory is read, never written: new inputs go to the first directory
  "$build/fuzz/$t" "${budget[@]}" -timeout=25 -rss_limit_mb=2048 \
    -max_len=8192 -print_final_stats=1 -artifact_prefix="$build/findings/$t-" \
    "$work" fuzz/regressions/"$t" >"$log" 2>&1 || rc=$?
  execs=$(grep -E '^stat::number_of_executed_units' "$log" | awk '{print $2}' || true)
  rate=$(grep -E '^stat::average_exec_per_sec' "$log" | awk '{print $2}' || true)
  cov=$(grep -E '#[0-9]+.*(DONE|pulse|NEW|REDUCE)' "$log" | tail -1 | grep -oE 'cov: [0-9]+' || true)
  echo "$t: ${execs:-?} executions, ${rate:-?} per second, ${cov:-cov: ?}, exit $rc"
  if [ "$rc" -ne 0 ]; then
    echo "fuzz: $t found a problem (log $log):"
    grep -E 'ERROR|SUMMARY|runtime error|Test unit written' "$log" | head -20 || true
    status=1
  fi
done
exit "$status"
