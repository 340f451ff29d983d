#!/usr/bin/env bash
# A worker's resident memory over many frames (does it keep what ended jobs left behind?):
#   bench/worker_memory.sh BUILD FILE.zcv [FRAMES] [-- render flags]
# A loopback master serves FILE as "vol", one 1-thread worker renders FRAMES small frames,
# each at another azimuth (a job of its own); every 20 frames it prints the worker's VmRSS
# and the jobs it says it holds (`workers --json` → jobs_held).
set -euo pipefail
build=$(readlink -f "$1")
volume=$(readlink -f "$2")
frames=${3:-120}
shift $(($# >= 3 ? 3 : 2))
[ "${1:-}" = "--" ] && shift
flags=("$@")
[ ${#flags[@]} -gt 0 ] || flags=(--size 64x64)
here=$(cd "$(dirname "$0")" && pwd)
# shellcheck source=bench/loopback_farm.sh
source "$here/loopback_farm.sh"
start_worker 1
wait_workers 1
for i in $(seq "$frames"); do
  "$zc" render vol --master "$address" -o "$work/frame.png" --azimuth "$i" "${flags[@]}" > /dev/null
  if (( i % 20 == 0 )); then
    rss=$(awk '/VmRSS/ {print $2}' "/proc/$worker_pid/status")
    held=$("$zc" workers --json --master "$address" |
      python3 -c 'import json,sys; print(json.load(sys.stdin)["workers"][0]["jobs_held"])')
    echo "frame $i: worker RSS $rss kB, jobs held $held"
  fi
done
