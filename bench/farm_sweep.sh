#!/usr/bin/env bash
# The real loopback farm over tile sizes or camera angles (issue 5 §3, Fig. 5/6 on the
# machine itself): a master and N 1-thread workers (keep N ≤ cores for time claims), one warm
# frame first, then per point the median of REPEATS frames at the master and each worker's
# thread time split into computing (rendering tiles), communicating (packing and handing
# over results) and idle (waiting for tiles, job set-up), from the render's --json.
#   bench/farm_sweep.sh BUILD VOLUME.zcv tiles  [--workers 2] [--tiles 2,4,8,16,32,64] [--csv F] [-- flags]
#   bench/farm_sweep.sh BUILD VOLUME.zcv angles [--workers 2] [--angles 18] [--csv F] [--png F] [-- flags]
# flags default to --size 512x1024 --tile 8x8; REPEATS=3.
set -euo pipefail
build=$(readlink -f "$1") volume=$(readlink -f "$2") experiment=$3
shift 3
workers=2 tiles=2,4,8,16,32,64 angles=18 csv= png= flags=(--size 512x1024 --tile 8x8)
repeats=${REPEATS:-3}
while [ $# -gt 0 ]; do
  case $1 in
    --workers) workers=$2; shift 2 ;;
    --tiles) tiles=$2; shift 2 ;;
    --angles) angles=$2; shift 2 ;;
    --csv) csv=$2; shift 2 ;;
    --png) png=$2; shift 2 ;;
    --) shift; flags=("$@"); break ;;
    *) echo "farm_sweep.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
case $experiment in tiles | angles) ;; *) echo "farm_sweep.sh: experiment is tiles or angles" >&2; exit 2 ;; esac
. "$(dirname "$(readlink -f "$0")")/loopback_farm.sh"
for i in $(seq "$workers"); do start_worker "$i"; done
wait_workers "$workers"
"$zc" render vol --master "$address" -o "$work/f.png" "${flags[@]}" > /dev/null  # warm
points=()
if [ "$experiment" = tiles ]; then
  for t in $(echo "$tiles" | tr , ' '); do points+=("--tile ${t}x${t}"); done
else
  for k in $(seq 0 $((angles - 1))); do points+=("--azimuth $(echo "360 * $k / $angles" | bc -l | cut -c1-6)"); done
fi
echo "frame: ${flags[*]}; $workers 1-thread workers; $(nproc) CPUs; median of $repeats frames per point"
echo "point frame_s tiles_to_workers computing communicating idle per_worker_tiles samples cells_decoded"
: > "$work/rows.txt"
for p in "${points[@]}"; do
  for r in $(seq "$repeats"); do
    # shellcheck disable=SC2086  # the point is two words on purpose
    "$zc" render vol --master "$address" -o "$work/f.png" --json "${flags[@]}" $p > "$work/r$r.json"
  done
  python3 - "$p" "$work"/r*.json <<'PY' | tee -a "$work/rows.txt"
import json, statistics, sys
point, runs = sys.argv[1], [json.load(open(f)) for f in sys.argv[2:]]
run = sorted(runs, key=lambda j: j["master_seconds"])[len(runs) // 2]  # the median frame
busy = sum(w["busy_seconds"] for w in run["workers"])
send = sum(w["send_seconds"] for w in run["workers"])
idle = sum(w["idle_seconds"] + w["setup_seconds"] for w in run["workers"])
total = busy + send + idle or 1
print(point.split()[1], "%.4f" % run["master_seconds"], run["tiles"] - run["background_tiles"],
      "%.1f%% %.1f%% %.1f%%" % (100 * busy / total, 100 * send / total, 100 * idle / total),
      "/".join(str(w["tiles"]) for w in sorted(run["workers"], key=lambda w: w["name"])),
      run["samples"], run["cells_decoded"])
PY
done
if [ -n "$csv" ]; then
  { echo "point,frame_seconds,tiles_to_workers,computing,communicating,idle,per_worker_tiles,samples,cells_decoded"
    tr -d '%' < "$work/rows.txt" | tr ' ' ,; } > "$csv"
fi
if [ -n "$png" ]; then
  command -v gnuplot > /dev/null || { echo "farm_sweep.sh: gnuplot not installed" >&2; exit 1; }
  gnuplot <<GP
set terminal pngcairo size 900,600 noenhanced
set output '$png'
set title 'ZeroCast farm: frame time over the camera azimuth ($workers workers, ${flags[*]})'
set xlabel 'azimuth (degrees)'
set ylabel 'frame time at the master (s)'
set yrange [0:*]
set grid
plot '$work/rows.txt' using 1:2 with linespoints title 'frame time'
GP
fi
