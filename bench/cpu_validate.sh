#!/usr/bin/env bash
# The simulator against CPU-time-accounted real runs (issue 5 §4), for farms larger than this
# machine's cores: n 1-thread workers on loopback share the cores, so their wall time says
# little, but each worker process's CPU time for a frame (utime + stime from /proc) is what
# it would have needed on a core of its own. The CPU-accounted frame time is the largest
# worker CPU time of the frame (the pool balances by speed, and time-shared workers run at
# equal speed); it is compared with `zerocast-bench simulate`'s frame time for the same n.
#   bench/cpu_validate.sh BUILD VOLUME.zcv [--workers 1,2,3,4] [--repeats 3] [-- render flags]
set -euo pipefail
build=$(readlink -f "$1") volume=$(readlink -f "$2")
shift 2
worker_counts=1,2,3,4 repeats=3 flags=(--size 512x1024 --tile 8x8 --zoom 2.2)
while [ $# -gt 0 ]; do
  case $1 in
    --workers) worker_counts=$2; shift 2 ;;
    --repeats) repeats=$2; shift 2 ;;
    --) shift; flags=("$@"); break ;;
    *) echo "cpu_validate.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
. "$(dirname "$(readlink -f "$0")")/loopback_farm.sh"
ticks=$(getconf CLK_TCK)
cpu() {  # pid: utime + stime in clock ticks
  awk '{print $14 + $15}' "/proc/$1/stat"
}
workers=()
echo "frame: ${flags[*]}; $(nproc) CPUs; worker CPU from /proc/PID/stat (clock tick $ticks/s)"
results="$work/real.txt"
for n in $(echo "$worker_counts" | tr , ' '); do
  while [ "${#workers[@]}" -lt "$n" ]; do
    start_worker $(( ${#workers[@]} + 1 ))
    workers+=("$worker_pid")
  done
  wait_workers "$n"
  "$zc" render vol --master "$address" -o "$work/f.png" "${flags[@]}" > /dev/null  # warm
  for r in $(seq "$repeats"); do
    before=()
    for p in "${workers[@]}"; do before+=("$(cpu "$p")"); done
    span=$("$zc" render vol --master "$address" -o "$work/f.png" --json "${flags[@]}" |
      python3 -c 'import json,sys; print(json.load(sys.stdin)["master_seconds"])')
    used=()
    for k in "${!workers[@]}"; do used+=("$(( $(cpu "${workers[$k]}") - before[k] ))"); done
    echo "$n $span ${used[*]}" >> "$results"
  done
done
# The simulator sees the same frame: size, tile and zoom from the render flags.
size=512x512 tile=16 zoom=1
for ((k = 0; k + 1 < ${#flags[@]}; k++)); do
  case ${flags[k]} in
    --size) size=${flags[k + 1]} ;;
    --tile) tile=${flags[k + 1]%%x*} ;;
    --zoom) zoom=${flags[k + 1]} ;;
  esac
done
sim=$("$build/bench/zerocast-bench" simulate "$volume" --workers "$worker_counts" --tiles "$tile" \
  --size "$size" --zoom "$zoom" --latency-us 10 --master-syscall-us 12 --worker-io-us 12 \
  --measure-threads 1 --json)
echo "$sim" | sed -n '/^\[/,$p' > "$work/sim.json"
python3 - "$results" "$work/sim.json" "$ticks" <<'PY'
import json, statistics, sys
real, sim, ticks = sys.argv[1], json.load(open(sys.argv[2])), float(sys.argv[3])
rows = {}
for line in open(real):
    f = line.split()
    n, span, cpus = int(f[0]), float(f[1]), [int(x) / ticks for x in f[2:]]
    rows.setdefault(n, []).append((span, max(cpus), sum(cpus)))
# Three comparisons. "raw": the simulator as it stands. The tile costs it measures drift with
# this machine's speed between its measurement and the real runs, so "calibrated" scales it
# by the one-worker CPU time of the real runs (the first worker count). Time-shared workers
# also spend more CPU on the same tiles than one worker alone (caches, switches: the CPU sum
# grows with n), which the simulator cannot know; "cpu-scaled" scales by that growth too,
# leaving the error of the scheduling model itself.
first = min(rows)
acc1 = statistics.median(r[1] for r in rows[first])
sum1 = statistics.median(r[2] for r in rows[first])
sim1 = next(x["frame_seconds"] for x in sim if x["workers"] == first)
print("workers  wall_span_s  cpu_accounted_s  worker_cpu_sum_s  simulated_s  raw_error  calibrated_error  cpu_scaled_error")
for n in sorted(rows):
    span = statistics.median(r[0] for r in rows[n])
    acc = statistics.median(r[1] for r in rows[n])
    total = statistics.median(r[2] for r in rows[n])
    s = next(x["frame_seconds"] for x in sim if x["workers"] == n)
    cal = s * acc1 / sim1
    scaled = cal * total / sum1
    print("%7d  %11.3f  %15.3f  %16.3f  %11.3f  %+8.1f%%  %+15.1f%%  %+15.1f%%" % (
        n, span, acc, total, s, 100 * (s - acc) / acc, 100 * (cal - acc) / acc,
        100 * (scaled - acc) / acc))
PY
