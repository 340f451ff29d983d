#!/usr/bin/env bash
# The real zerocast-master's CPU per message, for the simulator's --master-syscall-us:
#   bench/master_load.sh BUILD FILE.zcv [--workers 96] [--tiles 4,8,16,64] [--frames 30]
#                        [--io-threads N] [-- FLAGS]
# A master on loopback serves FILE as "vol"; for each tile size `zerocast-bench master-load`
# drives it with fake workers that answer at once (FLAGS go to it, e.g. --zoom 2.2) and reads
# the master's CPU time from /proc. A least-squares line through (messages per frame, master
# CPU per frame) splits the CPU into a fixed part per frame and a part per message.
set -euo pipefail
build=$(readlink -f "$1")
volume=$(readlink -f "$2")
shift 2
workers=96 tiles=4,8,16,64 frames=30
master_flags=()
while [ $# -gt 0 ]; do
  case $1 in
    --workers) workers=$2; shift 2 ;;
    --tiles) tiles=$2; shift 2 ;;
    --frames) frames=$2; shift 2 ;;
    --io-threads) master_flags+=(--io-threads "$2"); shift 2 ;;
    --) shift; break ;;
    *) echo "master_load.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
here=$(dirname "$(readlink -f "$0")")
# shellcheck source=bench/loopback_farm.sh
. "$here/loopback_farm.sh"
master_pid=${pids[0]}
echo "machine: $(nproc) CPUs; master pid $master_pid at $address; $workers fake workers, $frames frames per point"
rows=()
for t in ${tiles//,/ }; do
  json=$("$build/bench/zerocast-bench" master-load --master "$address" --master-pid "$master_pid" \
    --volume vol --workers "$workers" --frames "$frames" --tile "$t" --json "$@")
  rows+=("$t $(python3 -c 'import json,sys; j=json.loads(sys.argv[1]); print(j["tiles_per_frame"], j["messages_per_frame"], j["frame_seconds"], j["master_cpu_seconds_per_frame"], j["master_serial_seconds_per_frame"])' "$json")")
done
printf '%s\n' "${rows[@]}" | python3 -c '
import sys
rows = [list(map(float, l.split())) for l in sys.stdin if l.strip()]
print("tile  tiles/frame  messages/frame  frame (ms)  master CPU/frame (ms)  us/message  serial us/message")
for t, tiles, msgs, frame, cpu, serial in rows:
    print(f"{int(t):4d}  {tiles:11.0f}  {msgs:14.0f}  {1e3*frame:10.1f}  {1e3*cpu:21.2f}  {1e6*cpu/msgs:10.2f}  {1e6*serial/msgs:17.2f}")
def fit(col, what):
    xs = [r[2] for r in rows]; ys = [r[col] for r in rows]
    n = len(xs); mx = sum(xs) / n; my = sum(ys) / n
    sxx = sum((x - mx) ** 2 for x in xs)
    slope = sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx if sxx else 0.0
    print(f"fit: {what} per frame = {1e3*(my - slope*mx):.2f} ms + {1e6*slope:.2f} us x messages")
if len(rows) >= 2:
    fit(4, "master CPU")
    fit(5, "master serial work (its scheduling strand)")
'
