#!/usr/bin/env bash
# Runs every libFuzzer target of a -DZC_FUZZ=ON build (docs/testing.md) for a given time each,
# starting from the seed corpus in fuzz/corpus/<target>/, and prints per target the executions,
# their rate, the corpus it grew and what it found. Exits 1 if any target found a crash, a leak,
# a timeout, an out-of-memory or a sanitizer report (the input is kept in WORK/artifacts/).
#   bench/fuzz.sh [-j JOBS] [-r RUNS] [-w WORK] FUZZ_BUILD SECONDS [TARGET...]
# SECONDS per target; -r stops a target after RUNS executions if that comes first; -j runs
# JOBS targets at a time; -w keeps the grown corpora and artifacts in WORK (default: a
# temporary directory, removed at the end). TARGETs are names without fuzz_ (default: every one built in FUZZ_BUILD).
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
jobs=1 runs=0 work=""
while getopts "j:r:w:" opt; do
  case $opt in
    j) jobs=$OPTARG ;;
    r) runs=$OPTARG ;;
    w) work=$OPTARG ;;
    *) echo "usage: bench/fuzz.sh [-j JOBS] [-r RUNS] [-w WORK] FUZZ_BUILD SECONDS [TARGET...]" >&2
       exit 2 ;;
  esac
done
shift $((OPTIND - 1))
[ $# -ge 2 ] || { echo "usage: bench/fuzz.sh [-j JOBS] [-r RUNS] [-w WORK] FUZZ_BUILD SECONDS [TARGET...]" >&2; exit 2; }
build=$(cd "$1" && pwd)
seconds=$2
shift 2
[[ $seconds =~ ^[0-9]+$ && $seconds -gt 0 ]] || { echo "fuzz.sh: SECONDS must be a positive integer, got '$seconds'" >&2; exit 2; }
[[ $runs =~ ^[0-9]+$ ]] || { echo "fuzz.sh: -r RUNS must be a whole number, got '$runs'" >&2; exit 2; }
[[ $jobs =~ ^[0-9]+$ && $jobs -gt 0 ]] || { echo "fuzz.sh: -j JOBS must be a positive integer, got '$jobs'" >&2; exit 2; }
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then  # every target with a seed corpus that this build has
  for d in "$here"/fuzz/corpus/*/; do
    t=$(basename "$d")
    [ -x "$build/fuzz/fuzz_$t" ] && targets+=("$t")
  done
  [ ${#targets[@]} -gt 0 ] || { echo "fuzz.sh: no fuzz_* targets built in $build" >&2; exit 2; }
fi
for t in "${targets[@]}"; do
  [ -x "$build/fuzz/fuzz_$t" ] || { echo "fuzz.sh: no $build/fuzz/fuzz_$t (configure with -DZC_FUZZ=ON and build it)" >&2; exit 2; }
  [ -d "$here/fuzz/corpus/$t" ] || { echo "fuzz.sh: no seed corpus fuzz/corpus/$t" >&2; exit 2; }
done
if [ -z "$work" ]; then
  work=$(mktemp -d)
  trap 'rm -rf "$work"' EXIT
fi
mkdir -p "$work"

run_target() {  # TARGET: fuzzes it, leaves WORK/TARGET.log and WORK/TARGET.status
  local t=$1 corpus="$work/corpus/$1" artifacts="$work/artifacts/$1"
  mkdir -p "$corpus" "$artifacts"
  local status=0
  # Leaks are reported at exit of each input's run; UBSan aborts (no recovery) in this build.
  ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1} \
    "$build/fuzz/fuzz_$t" "$corpus" "$here/fuzz/corpus/$t" -max_total_time="$seconds" \
    -runs="$([ "$runs" -gt 0 ] && echo "$runs" || echo -1)" -timeout=10 -rss_limit_mb=2048 \
    -print_final_stats=1 -artifact_prefix="$artifacts/" >"$work/$t.log" 2>&1 || status=$?
  echo "$status" >"$work/$t.status"
}

pids=()
for t in "${targets[@]}"; do
  run_target "$t" &
  pids+=($!)
  while [ "$(jobs -rp | wc -l)" -ge "$jobs" ]; do wait -n || true; done
done
for p in "${pids[@]}"; do wait "$p" || true; done

failed=0
printf "%-18s %12s %10s %8s %8s  %s\n" target executions "exec/s" seconds corpus result
for t in "${targets[@]}"; do
  log="$work/$t.log"
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo "?")
  rate=$(grep -o 'stat::average_exec_per_sec: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo "?")
  took=$(grep -o 'Done [0-9]* runs in [0-9]* second' "$log" | grep -o 'in [0-9]*' | grep -o '[0-9]*' || echo "?")
  grown=$(find "$work/corpus/$t" -type f | wc -l)
  status=$(cat "$work/$t.status")
  found=$(find "$work/artifacts/$t" -type f | wc -l)
  if [ "$status" -eq 0 ] && [ "$found" -eq 0 ]; then
    result="ok"
  else
    result="FOUND (exit $status, $found artifact(s) in $work/artifacts/$t; log $log)"
    failed=1
    grep -m1 -E "ERROR: (AddressSanitizer|LeakSanitizer|libFuzzer)|runtime error:|==[0-9]+==ERROR" \
      "$log" >&2 || tail -n 5 "$log" >&2
  fi
  printf "%-18s %12s %10s %8s %8s  %s\n" "$t" "$execs" "$rate" "$took" "$grown" "$result"
done
exit "$failed"
