#!/usr/bin/env bash
# Farm benchmarks on loopback (issue 4 §7), all in one run:
#   - speedup of two 1-thread workers over one, 512x1024 frame, 8x8 tiles;
#   - share of each worker's time not spent rendering tiles (communication + idle);
#   - worker peak RSS against the volume's uncompressed size;
#   - volume bytes a warm worker receives (0) vs a cold one.
# This machine's speed drifts by tens of percent over minutes, so the two farms run side by
# side: master A with one worker, master B with two, frames alternating A/B, medians and the
# median of the paired ratios.
#   bench/farm_bench.sh BUILD_DIR VOLUME.zcv [render flags...]     (REPEATS=5 rounds)
#   MASTER_FLAGS="--tail 0" bench/farm_bench.sh ...                  (flags for both masters)
set -euo pipefail
build=$1 volume=$2
shift 2
flags=("$@")
[ ${#flags[@]} -gt 0 ] || flags=(--size 512x1024 --tile 8x8)
repeats=${REPEATS:-5}
read -ra master_flags <<< "${MASTER_FLAGS:-}"
work=$(mktemp -d)
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; wait 2>/dev/null || true; rm -rf "$work"; }
trap cleanup EXIT
mkdir -p "$work/vols"
ln -s "$(readlink -f "$volume")" "$work/vols/vol.zcv"
zc="$build/client/zerocast"

start_master() {  # name; sets $address (not called in a $(...) subshell: its pid must reach
                  # $pids, or the cleanup leaves the master running)
  : > "$work/master-$1.log"  # exists before the loop reads it (the child opens it after forking)
  "$build/master/zerocast-master" --listen 127.0.0.1:0 --volumes "$work/vols" \
    ${master_flags[@]+"${master_flags[@]}"} > "$work/master-$1.log" 2>&1 &
  pids+=($!)
  for _ in $(seq 100); do
    address=$(sed -n 's/^Listening on zc:\/\///p' "$work/master-$1.log")
    [ -n "$address" ] && return 0
    sleep 0.1
  done
  echo "farm_bench.sh: master $1 did not start" >&2
  return 1
}
declare -A worker_pid
start_worker() {  # name address
  "$build/worker/zerocast-worker" --master "$2" --cache "$work/cache-$1" --threads 1 --name "$1" > "$work/$1.log" 2>&1 &
  pids+=($!)
  worker_pid[$1]=$!
}
wait_workers() {  # address count
  for _ in $(seq 200); do
    [ "$("$zc" workers --json --master "$1" | grep -c '"name"' || true)" -ge "$2" ] && return 0
    sleep 0.05
  done
  echo "farm_bench.sh: workers did not join $1" >&2
  return 1
}
render() {  # address output.json
  "$zc" render vol --master "$1" -o "$work/frame.png" --json "${flags[@]}" > "$2"
}
sent_bytes() {  # address: volume bytes the master has sent to its workers
  "$zc" workers --json --master "$1" | python3 -c 'import json,sys; print(sum(w["volume_bytes_sent"] for w in json.load(sys.stdin)["workers"]))'
}

start_master a
a=$address
start_master b
b=$address
start_worker solo "$a"
wait_workers "$a" 1
cold_start=$(date +%s.%N)
render "$a" "$work/cold.json"                  # cold: the worker fetches the volume first
cold_seconds=$(echo "$(date +%s.%N) - $cold_start" | bc)
bytes_cold=$(sent_bytes "$a")
start_worker one "$b"
start_worker two "$b"
wait_workers "$b" 2
render "$b" "$work/warmup.json"                # both fetch now
render "$a" "$work/warmup.json"
before_bytes=$(( $(sent_bytes "$a") + $(sent_bytes "$b") ))
for r in $(seq "$repeats"); do
  if [ $((r % 2)) = 1 ]; then render "$a" "$work/a_$r.json"; render "$b" "$work/b_$r.json"
  else render "$b" "$work/b_$r.json"; render "$a" "$work/a_$r.json"; fi
done
after_bytes=$(( $(sent_bytes "$a") + $(sent_bytes "$b") ))
uncompressed=$("$zc" inspect "$volume" --json | sed -n 's/.*"uncompressed_bytes": \([0-9]*\).*/\1/p')
rss() { awk '/VmHWM/ {print $2}' "/proc/${worker_pid[$1]}/status"; }

echo "frame: ${flags[*]}"
python3 - "$work" "$repeats" <<'PY'
import json, statistics, sys
work, n = sys.argv[1], int(sys.argv[2])
A = [json.load(open(f"{work}/a_{r}.json")) for r in range(1, n + 1)]
B = [json.load(open(f"{work}/b_{r}.json")) for r in range(1, n + 1)]
span = lambda j: j["master_seconds"]
def median_run(runs):
    return sorted(runs, key=span)[len(runs) // 2]
ma, mb = median_run(A), median_run(B)
ratios = [span(x) / span(y) for x, y in zip(A, B)]
print(f"{n} rounds, frames alternating between the two farms (job at the master / the client's total):")
print(f"one 1-thread worker:  median {span(ma):.3f} s / {ma['seconds']:.3f} s   (spans: {' '.join(f'{span(j):.3f}' for j in A)})")
print(f"two 1-thread workers: median {span(mb):.3f} s / {mb['seconds']:.3f} s   (spans: {' '.join(f'{span(j):.3f}' for j in B)})")
print(f"speedup: {statistics.median(ratios):.3f} (median of the paired rounds: {' '.join(f'{x:.2f}' for x in ratios)}); "
      f"client side {ma['seconds'] / mb['seconds']:.3f}")
print(f"tiles sent to workers: {ma['tiles'] - ma.get('background_tiles', 0)} of {ma['tiles']} (the rest miss the volume)")
for name, j, threads in (("one worker", ma, 1), ("two workers", mb, 2)):
    busy = sum(w["busy_seconds"] for w in j["workers"])
    share = 100 * (1 - busy / (threads * span(j)))
    print(f"{name} (median frame): rendering {busy:.3f} s of {threads} x {span(j):.3f} s; "
          f"communication + idle {share:.2f}%")
    for w in j["workers"]:
        acc = w["busy_seconds"] + w["idle_seconds"] + w["send_seconds"]
        print(f"  {w['name']}: {w['tiles']} tiles; render {w['busy_seconds']:.3f} s, waiting for tiles "
              f"{w['idle_seconds']:.3f} s (of which job set-up {w['setup_seconds']:.3f} s), packing/handing "
              f"over results {w['send_seconds']:.3f} s; not accounted (end-of-frame tail) "
              f"{max(0.0, span(j) - acc):.3f} s")
PY
echo "worker peak RSS: solo $(rss solo) KB, one $(rss one) KB, two $(rss two) KB; volume uncompressed $((uncompressed / 1024)) KB: $(echo "100 * $(rss solo) / ($uncompressed / 1024)" | bc -l | cut -c1-5)%"
echo "volume bytes: the cold worker received $bytes_cold; the $((2 * repeats)) warm frames added $((after_bytes - before_bytes))"
echo "cold first frame (fetch + render): $cold_seconds s"
