#!/usr/bin/env bash
# Farm benchmarks on loopback (issue 4 §7), all in one run:
#   - speedup of two 1-thread workers over one, 512x1024 frame, 8x8 tiles;
#   - share of each worker's time not spent rendering tiles (communication + idle);
#   - worker peak RSS against the volume's uncompressed size;
#   - volume bytes a warm worker receives (0) vs a cold one.
#   bench/farm_bench.sh BUILD_DIR VOLUME.zcv [render flags...]
set -euo pipefail
build=$1 volume=$2
shift 2
flags=("$@")
[ ${#flags[@]} -gt 0 ] || flags=(--size 512x1024 --tile 8x8)
work=$(mktemp -d)
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; wait 2>/dev/null || true; rm -rf "$work"; }
trap cleanup EXIT
mkdir -p "$work/vols"
ln -s "$(readlink -f "$volume")" "$work/vols/vol.zcv"
"$build/master/zerocast-master" --listen 127.0.0.1:0 --volumes "$work/vols" > "$work/master.log" 2>&1 &
pids+=($!)
for _ in $(seq 100); do addr=$(sed -n 's/^Listening on zc:\/\///p' "$work/master.log"); [ -n "$addr" ] && break; sleep 0.1; done
zc="$build/client/zerocast"
start_worker() {  # name
  "$build/worker/zerocast-worker" --master "$addr" --cache "$work/cache-$1" --threads 1 --name "$1" > "$work/$1.log" 2>&1 &
  pids+=($!)
  echo $!
}
wait_workers() {  # count
  for _ in $(seq 200); do
    n=$("$zc" workers --json --master "$addr" | grep -c '"name"' || true)
    [ "$n" -ge "$1" ] && return 0
    sleep 0.05
  done
  return 1
}
repeats=${REPEATS:-5}
render_seconds() {  # prints the client's seconds; keeps the JSON in $work/last.json
  "$zc" render vol --master "$addr" -o "$work/frame.png" --json "${flags[@]}" > "$work/last.json"
  sed -n 's/.*"seconds": \([0-9.e-]*\).*/\1/p' "$work/last.json" | head -1
}
median_run() {  # $repeats warm frames; keeps the median one (by the master's span) as last.json
  for i in $(seq "$repeats"); do render_seconds > /dev/null; cp "$work/last.json" "$work/run_$i.json"; done
  python3 - "$work" "$repeats" <<'PY'
import json, shutil, sys
work, n = sys.argv[1], int(sys.argv[2])
runs = sorted((json.load(open(f"{work}/run_{i}.json"))["master_seconds"], i) for i in range(1, n + 1))
shutil.copy(f"{work}/run_{runs[n // 2][1]}.json", f"{work}/last.json")
print(" ".join(f"{s:.3f}" for s, _ in runs), file=sys.stderr)
PY
  python3 -c 'import json,sys; j=json.load(open(sys.argv[1])); print(j["master_seconds"], j["seconds"])' "$work/last.json"
}
breakdown() {  # where each worker's thread time went in the last job, as the workers measured it
  python3 - "$work/last.json" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
span = j["master_seconds"]
print(f"  job at the master: {span:.3f} s (client's total {j['seconds']:.3f} s)")
for w in j["workers"]:
    acc = w["busy_seconds"] + w["idle_seconds"] + w["send_seconds"]
    print(f"  {w['name']}: {w['tiles']} tiles; render {w['busy_seconds']:.3f} s, waiting for tiles "
          f"{w['idle_seconds']:.3f} s (of which job set-up {w['setup_seconds']:.3f} s), packing/handing "
          f"over results {w['send_seconds']:.3f} s; not accounted (end-of-frame tail) "
          f"{max(0.0, span - acc):.3f} s per thread")
PY
}
w1=$(start_worker one)
wait_workers 1
cold_start=$(date +%s.%N)
render_seconds > /dev/null                      # cold: fetches the volume
cold_seconds=$(echo "$(date +%s.%N) - $cold_start" | bc)
read -r m1 t1 < <(median_run 2> "$work/spans1")  # warm, one worker
breakdown1=$(breakdown)
bytes_cold=$("$zc" workers --json --master "$addr" | sed -n 's/.*"volume_bytes_sent": \([0-9]*\).*/\1/p' | head -1)
w2=$(start_worker two)
wait_workers 2
render_seconds > /dev/null                      # the second worker fetches now
before=$("$zc" workers --json --master "$addr")
read -r m2 t2 < <(median_run 2> "$work/spans2")  # warm, two workers
after=$("$zc" workers --json --master "$addr")
breakdown2=$(breakdown)
rss1=$(awk '/VmHWM/ {print $2}' /proc/$w1/status)
rss2=$(awk '/VmHWM/ {print $2}' /proc/$w2/status)
warm_bytes=$(echo "$after" | sed -n 's/.*"volume_bytes_sent": \([0-9]*\).*/\1/p' | paste -sd+ | bc)
before_bytes=$(echo "$before" | sed -n 's/.*"volume_bytes_sent": \([0-9]*\).*/\1/p' | paste -sd+ | bc)
busy=$(python3 -c 'import json,sys; print(sum(w["busy_seconds"] for w in json.load(open(sys.argv[1]))["workers"]))' "$work/last.json")
uncompressed=$("$zc" inspect "$volume" --json | sed -n 's/.*"uncompressed_bytes": \([0-9]*\).*/\1/p')
echo "frame: ${flags[*]}"
echo "median of $repeats warm frames each (job at the master / the client's total):"
echo "one 1-thread worker:  $m1 s / $t1 s   (spans: $(cat "$work/spans1"))"
echo "two 1-thread workers: $m2 s / $t2 s   (spans: $(cat "$work/spans2"))"
echo "speedup: $(echo "$m1 / $m2" | bc -l | cut -c1-5) at the master, $(echo "$t1 / $t2" | bc -l | cut -c1-5) at the client"
echo "two workers (median frame): rendering $busy s of 2 x $m2 s = $(echo "100 * $busy / (2 * $m2)" | bc -l | cut -c1-5)% (communication + idle: $(echo "100 - 100 * $busy / (2 * $m2)" | bc -l | cut -c1-5)%)"
echo "one worker, warm:"; echo "$breakdown1"
echo "two workers, warm:"; echo "$breakdown2"
echo "worker peak RSS: $rss1 KB and $rss2 KB; volume uncompressed $((uncompressed / 1024)) KB: $(echo "100 * $rss1 / ($uncompressed / 1024)" | bc -l | cut -c1-5)%"
echo "volume bytes: cold worker received $bytes_cold; the warm run added $((warm_bytes - before_bytes)) bytes"
echo "cold first frame (fetch + render): $cold_seconds s"
