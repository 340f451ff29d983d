#!/usr/bin/env bash
# zerocast-bench master-load against a real zerocast-master on loopback serving the real
# Colin27 head (Debian's mricron-data, installed by deploy/setup.sh): 8 fake workers get every
# tile of 3 measured frames, and the master's CPU per frame, tile and message is reported;
# a wrong --master-pid is a clear error.
set -euo pipefail
. "$(dirname "$(readlink -f "$0")")/../support/head_volume.sh"
build=$1
work=$(mktemp -d)
master_pid=
cleanup() { [ -n "$master_pid" ] && kill "$master_pid" 2>/dev/null; wait 2>/dev/null || true; rm -rf "$work"; }
trap cleanup EXIT
mkdir "$work/vols"
compress_head "$build" "$work/vols/head.zcv"
"$build/master/zerocast-master" --listen 127.0.0.1:0 --volumes "$work/vols" > "$work/master.log" 2>&1 &
master_pid=$!
for _ in $(seq 100); do grep -q "Listening on zc://" "$work/master.log" && break; sleep 0.1; done
address=$(grep -o 'zc://[0-9.:]*' "$work/master.log" | head -1 | cut -c6-)
"$build/bench/zerocast-bench" master-load --master "$address" --master-pid "$master_pid" \
  --volume head --workers 8 --frames 3 --size 96x64 --tile 8 --json > "$work/load.json"
python3 - "$work/load.json" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
assert j["workers"] == 8 and j["frames"] == 3, j
# 12 x 8 tiles of 8x8; those that miss the head are filled by the master, the rest go out
# (some twice at the end of a frame)
assert 0 < j["tiles_per_frame"] <= 2 * 96, j
assert j["messages_per_frame"] >= 2, j
assert j["frame_seconds"] > 0 and j["master_cpu_seconds_per_frame"] >= 0, j
assert j["master_cpu_us_per_message"] >= 0 and j["master_cpu_us_per_tile"] >= 0, j
assert j["master_io_threads"] == 1 and j["master_serial_us_per_message"] > 0, j
PY
kill -0 "$master_pid"  # the master is still up after the fake workers left
if "$build/bench/zerocast-bench" master-load --master "$address" --master-pid 999999999 \
    --volume head --workers 1 --frames 1 > /dev/null 2> "$work/err.txt"; then
  echo "a wrong --master-pid was accepted" >&2
  exit 1
fi
grep -q "/proc/999999999/stat" "$work/err.txt"
echo "master-load: 8 fake workers, 3 frames measured; a wrong pid refused"
