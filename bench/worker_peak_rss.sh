#!/usr/bin/env bash
# A worker's peak resident memory (VmHWM) over a few full-size frames of one volume, against
# the volume's uncompressed size (issue 21's RSS target):
#   bench/worker_peak_rss.sh BUILD FILE.zcv [THREADS] [-- render flags]
# A loopback master serves FILE as "vol"; one worker with THREADS render threads (default 2)
# renders four 512x512 frames (azimuths 0, 90, 180, 270) with the given flags, then prints
# its VmHWM and its share of the volume's uncompressed bytes (`zerocast inspect --json`).
set -euo pipefail
build=$(readlink -f "$1")
volume=$(readlink -f "$2")
threads=${3:-2}
shift $(($# >= 3 ? 3 : 2))
[ "${1:-}" = "--" ] && shift
flags=("$@")
here=$(cd "$(dirname "$0")" && pwd)
# shellcheck source=bench/loopback_farm.sh
source "$here/loopback_farm.sh"
"$build/worker/zerocast-worker" --master "$address" --cache "$work/cache" --threads "$threads" \
  --name w > "$work/w.log" 2>&1 &
worker_pid=$!
pids+=("$worker_pid")
wait_workers 1
for az in 0 90 180 270; do
  "$zc" render vol --master "$address" -o "$work/frame.png" --size 512x512 --azimuth "$az" \
    ${flags[@]+"${flags[@]}"} > /dev/null
done
hwm=$(awk '/VmHWM/ {print $2}' "/proc/$worker_pid/status")
"$zc" inspect --json "$volume" | python3 -c '
import json, sys
size, hwm = json.load(sys.stdin)["uncompressed_bytes"], int(sys.argv[1])
print(f"worker VmHWM {hwm} kB = {100 * hwm * 1024 / size:.1f}% of the {size // 1024} KiB volume")
' "$hwm"
