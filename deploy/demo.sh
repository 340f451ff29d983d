#!/usr/bin/env bash
# The main job: compress the real Colin27 head MRI (Debian's mricron-data), check the .zcv
# against the original, then render it through a loopback farm — one zerocast-master and two
# zerocast-worker processes — to out/ch2.png, and stop the daemons.
#   deploy/demo.sh [BUILD_DIR] [OUT_DIR]
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-build}
out=${2:-out}
head=/usr/share/mricron/templates/ch2.nii.gz
cd "$here"
mkdir -p "$out/volumes"
bin="$build"
"$bin/client/zerocast" compress "$head" -o "$out/volumes/ch2.zcv" --target 7%
"$bin/client/zerocast" inspect "$out/volumes/ch2.zcv" --against "$head"

pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; wait 2>/dev/null || true; }
trap cleanup EXIT
"$bin/master/zerocast-master" --listen 127.0.0.1:0 --volumes "$out/volumes" > "$out/master.log" 2>&1 &
pids+=($!)
address=
for _ in $(seq 100); do
  address=$(sed -n 's/^Listening on zc:\/\///p' "$out/master.log")
  [ -n "$address" ] && break
  sleep 0.1
done
[ -n "$address" ] || { cat "$out/master.log" >&2; echo "demo: the master did not start" >&2; exit 1; }
for w in 1 2; do
  "$bin/worker/zerocast-worker" --master "$address" --cache "$out/cache-$w" --threads 1 --name "worker-$w" \
    > "$out/worker-$w.log" 2>&1 &
  pids+=($!)
done
"$bin/client/zerocast" render ch2 --master "$address" -o "$out/ch2.png" --size 512x512 \
  --azimuth 200 --elevation 10 --shade --stats
"$bin/client/zerocast" workers --master "$address"
echo "demo: wrote $out/ch2.png (rendered by the farm at zc://$address)"
