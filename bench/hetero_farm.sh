#!/usr/bin/env bash
# A heterogeneous farm on loopback (issue 5 §3): one 1-thread worker at full speed and one held
# to a CPU quota through a cgroup v1 cpu controller (root), so the dynamic tile pool has to
# balance workers of different speeds. Prints, per frame, who rendered how many tiles and the
# frame time, against the same frame on the fast worker alone.
#   bench/hetero_farm.sh BUILD VOLUME.zcv [--quota 50] [--dry-run] [-- render flags]
#   --dry-run: check the arguments and print the plan; touch nothing
set -euo pipefail
[ $# -ge 2 ] || { echo "usage: hetero_farm.sh BUILD VOLUME.zcv [--quota 50] [--dry-run] [-- render flags]" >&2; exit 2; }
build=$(readlink -f "$1") volume=$(readlink -f "$2")
shift 2
quota=50 flags=(--size 512x1024 --tile 8x8 --zoom 2.2) dry_run=0
while [ $# -gt 0 ]; do
  case $1 in
    --dry-run) dry_run=1; shift ;;
    --quota) quota=$2; shift 2 ;;
    --) shift; flags=("$@"); break ;;
    *) echo "hetero_farm.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
[[ $quota =~ ^[1-9][0-9]?$|^100$ ]] || { echo "hetero_farm.sh: --quota $quota is not a percentage of one CPU (1-100)" >&2; exit 2; }
[ -f "$volume" ] || { echo "hetero_farm.sh: no volume $volume" >&2; exit 2; }
if [ "$dry_run" = 1 ]; then
  echo "hetero_farm.sh: dry run: a fast worker, and a slow one held to $quota% of one CPU (cfs quota $((quota * 1000)) of 100000 us) in /sys/fs/cgroup/cpu/zerocast-slow-PID; render flags: ${flags[*]}"
  exit 0
fi
[ "$(id -u)" = 0 ] || { echo "hetero_farm.sh: needs root (cgroup cpu quota)" >&2; exit 1; }
cg=/sys/fs/cgroup/cpu/zerocast-slow-$$
[ -d /sys/fs/cgroup/cpu ] || { echo "hetero_farm.sh: no cgroup v1 cpu controller" >&2; exit 1; }
work=$(mktemp -d)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
  [ -d "$cg" ] && rmdir "$cg" 2>/dev/null || true
  rm -rf "$work"
}
trap cleanup EXIT
trap 'exit 130' INT TERM
mkdir -p "$work/vols"
ln -s "$volume" "$work/vols/vol.zcv"
zc="$build/client/zerocast"
: > "$work/master.log"  # exists before the loop reads it (the child opens it after forking)
"$build/master/zerocast-master" --listen 127.0.0.1:0 --volumes "$work/vols" > "$work/master.log" 2>&1 &
pids+=($!)
for _ in $(seq 100); do addr=$(sed -n 's/^Listening on zc:\/\///p' "$work/master.log"); [ -n "$addr" ] && break; sleep 0.1; done
start_worker() {  # name
  "$build/worker/zerocast-worker" --master "$addr" --cache "$work/cache-$1" --threads 1 --name "$1" > "$work/$1.log" 2>&1 &
  pids+=($!)
}
wait_workers() {
  for _ in $(seq 200); do
    [ "$("$zc" workers --json --master "$addr" | grep -c '"name"' || true)" -ge "$1" ] && return 0
    sleep 0.05
  done
  return 1
}
cat > "$work/summary.py" <<'PY'
import json, sys
j = json.load(sys.stdin)
who = ", ".join("%s %d tiles (%.2f s rendering)" % (w["name"], w["tiles"], w["busy_seconds"])
                for w in j["workers"])
print("%s: frame %.3f s at the master; %s" % (sys.argv[1], j["master_seconds"], who))
PY
frame() {  # label
  "$zc" render vol --master "$addr" -o "$work/frame.png" --json "${flags[@]}" | python3 "$work/summary.py" "$1"
}
echo "frame: ${flags[*]}; slow worker held to ${quota}% of one CPU"
start_worker fast
wait_workers 1
frame "fast alone (cold)" > /dev/null
for r in 1 2 3; do frame "fast alone"; done
mkdir "$cg"
echo 100000 > "$cg/cpu.cfs_period_us"
echo $((quota * 1000)) > "$cg/cpu.cfs_quota_us"
start_worker slow
echo "${pids[-1]}" > "$cg/cgroup.procs"  # only the slow worker's process, never this shell
wait_workers 2
frame "fast + slow (slow is cold)" > /dev/null
for r in 1 2 3; do frame "fast + slow"; done
