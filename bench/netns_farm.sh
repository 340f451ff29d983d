#!/usr/bin/env bash
# An emulated cluster network on one machine (issue 5 §2): the master and each worker in its
# own network namespace, joined by veth pairs to a bridge in a hub namespace, every link
# rate-shaped with tc tbf in both directions. This kernel has no netem, so latency (and
# jitter) come from a delaying relay in user space (bench/net_tools.py relay) in the master's
# namespace, when --delay-ms is given. Needs root. Every namespace it creates is deleted on
# exit, also when interrupted; traffic stays on 10.77.0.0/24 inside those namespaces.
#
#   bench/netns_farm.sh BUILD VOLUME.zcv cold   [--rate 100mbit] [--delay-ms D]
#       volume transfer to a cold worker vs a plain socket copy of the same file
#   bench/netns_farm.sh BUILD VOLUME.zcv frames [--rate 1gbit] [--delay-ms D] [--workers 1,2]
#       [-- render flags]   frame time at the master for each worker count (1-thread workers)
#   bench/netns_farm.sh BUILD VOLUME.zcv cells  --full FULL.zcv [--rate R] [--workers 2,4,8]
#       [--set all|visible] [--tf PRESET] [--batch 256]   paper Fig. 3: each of n workers fetches the cells it
#       lacks from the n parts of FULL.zcv (zerocast-bench cells, the redistribute mode's cell
#       servers), all n at once; reconstruction = decoding the same set from VOLUME.zcv
#   --dry-run (any experiment): check the arguments and print the plan; touch nothing
set -euo pipefail
usage() { echo "usage: netns_farm.sh BUILD VOLUME.zcv cold|frames|cells [options] (see the script's header)" >&2; exit 2; }
[ $# -ge 3 ] || usage
build=$(readlink -f "$1") volume=$(readlink -f "$2") experiment=$3
shift 3
rate=100mbit delay_ms=0 worker_counts=1,2 flags=(--size 512x1024 --tile 8x8)
full= cell_set=all tf=auto batch=256 dry_run=0
while [ $# -gt 0 ]; do
  case $1 in
    --dry-run) dry_run=1; shift ;;
    --rate) rate=$2; shift 2 ;;
    --delay-ms) delay_ms=$2; shift 2 ;;
    --workers) worker_counts=$2; shift 2 ;;
    --full) full=$(readlink -f "$2"); shift 2 ;;
    --set) cell_set=$2; shift 2 ;;
    --tf) tf=$2; shift 2 ;;
    --batch) batch=$2; shift 2 ;;
    --) shift; flags=("$@"); break ;;
    *) echo "netns_farm.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
case $experiment in
  cold | frames) ;;
  cells) [ -n "$full" ] || { echo "netns_farm.sh: cells needs --full FULL.zcv (the volume the parts hold)" >&2; exit 2; } ;;
  *) echo "netns_farm.sh: experiment is cold, frames or cells" >&2; exit 2 ;;
esac
[[ $rate =~ ^[0-9]+[kmg]?bit$ ]] || { echo "netns_farm.sh: --rate $rate is not a tc rate such as 100mbit" >&2; exit 2; }
[[ $delay_ms =~ ^[0-9]+([.][0-9]+)?$ ]] || { echo "netns_farm.sh: --delay-ms $delay_ms is not a number" >&2; exit 2; }
[[ $worker_counts =~ ^[1-9][0-9]*(,[1-9][0-9]*)*$ ]] || { echo "netns_farm.sh: --workers $worker_counts is not a list of counts" >&2; exit 2; }
[[ $cell_set == all || $cell_set == visible ]] || { echo "netns_farm.sh: --set is all or visible" >&2; exit 2; }
[ -f "$volume" ] || { echo "netns_farm.sh: no volume $volume" >&2; exit 2; }
[ -z "$full" ] || [ -f "$full" ] || { echo "netns_farm.sh: no volume $full" >&2; exit 2; }
here=$(dirname "$(readlink -f "$0")")
tools="$here/net_tools.py"
max_workers=$(echo "$worker_counts" | tr , '\n' | sort -n | tail -1)
if [ "$dry_run" = 1 ]; then
  echo "netns_farm.sh: dry run: experiment $experiment on $volume${full:+ (parts from $full)}"
  echo "namespaces: zc-hub zc-m $(for i in $(seq "$max_workers"); do printf 'zc-w%d ' "$i"; done)"
  echo "links: $rate each way per node (tbf); one-way delay $delay_ms ms (user-space relay)"
  echo "master 10.77.0.1:7700; workers for counts $worker_counts; render flags: ${flags[*]}"
  [ "$experiment" = cells ] && echo "cells: set $cell_set, --tf $tf, $batch cells per request"
  exit 0
fi
[ "$(id -u)" = 0 ] || { echo "netns_farm.sh: needs root (network namespaces, tc)" >&2; exit 1; }
work=$(mktemp -d)
namespaces=(zc-hub zc-m)
for i in $(seq "$max_workers"); do namespaces+=("zc-w$i"); done

cleanup() {
  for ns in "${namespaces[@]}"; do
    for pid in $(ip netns pids "$ns" 2>/dev/null); do kill "$pid" 2>/dev/null || true; done
  done
  sleep 0.2
  for ns in "${namespaces[@]}"; do
    for pid in $(ip netns pids "$ns" 2>/dev/null); do kill -9 "$pid" 2>/dev/null || true; done
    ip netns del "$ns" 2>/dev/null || true
  done
  rm -rf "$work"
}
# Refuse to run beside another run (its namespaces are not ours to delete), then own ours.
for ns in "${namespaces[@]}"; do
  if ip netns list | grep -qw "$ns"; then
    echo "netns_farm.sh: namespace $ns exists already" >&2
    rmdir "$work"
    exit 1
  fi
done
trap cleanup EXIT
trap 'exit 130' INT TERM

# A shaped link both ways: tbf on the node's side (its uploads) and on the bridge port (its downloads).
shape() {  # namespace device
  ip netns exec "$1" tc qdisc add dev "$2" root tbf rate "$rate" burst 256kb latency 100ms
}
ip netns add zc-hub
ip -n zc-hub link add zcbr type bridge
ip -n zc-hub link set zcbr up
node() {  # name last-octet
  local ns="zc-$1"
  ip netns add "$ns"
  ip link add "$ns-a" type veth peer name "$ns-b"
  ip link set "$ns-a" netns "$ns"
  ip link set "$ns-b" netns zc-hub
  ip -n zc-hub link set "$ns-b" master zcbr
  ip -n zc-hub link set "$ns-b" up
  ip -n "$ns" addr add "10.77.0.$2/24" dev "$ns-a"
  ip -n "$ns" link set "$ns-a" up
  ip -n "$ns" link set lo up
  shape "$ns" "$ns-a"
  shape zc-hub "$ns-b"
}
node m 1
for i in $(seq "$max_workers"); do node "w$i" $((10 + i)); done

head -c 32 /dev/urandom | base64 > "$work/token"
mkdir -p "$work/volumes"
ln -s "$volume" "$work/volumes/vol.zcv"
ip netns exec zc-m "$build/master/zerocast-master" --listen 10.77.0.1:7700 --volumes "$work/volumes" \
  --token-file "$work/token" > "$work/master.log" 2>&1 &
for _ in $(seq 100); do grep -q "Listening on" "$work/master.log" && break; sleep 0.1; done
grep -q "Listening on" "$work/master.log" || { cat "$work/master.log" >&2; exit 1; }
port=7700
if [ "$delay_ms" != 0 ]; then  # workers reach the master through the delaying relay
  ip netns exec zc-m python3 "$tools" relay 10.77.0.1 7701 10.77.0.1 7700 "$delay_ms" &
  port=7701
  sleep 0.5
fi
zc() { ip netns exec zc-m "$build/client/zerocast" "$@" --master 10.77.0.1:7700 --token-file "$work/token"; }
start_worker() {  # index
  ip netns exec "zc-w$1" "$build/worker/zerocast-worker" --master "10.77.0.1:$port" \
    --cache "$work/cache-$1" --threads 1 --name "w$1" --token-file "$work/token" \
    --peers "10.77.0.$((10 + $1)):0" > "$work/w$1.log" 2>&1 &  # a cell server, for --redistribute
}
wait_workers() {  # count
  for _ in $(seq 300); do
    [ "$(zc workers --json | grep -c '"name"' || true)" -ge "$1" ] && return 0
    sleep 0.1
  done
  echo "netns_farm.sh: workers did not join" >&2; exit 1
}
echo "link: $rate each way per node (tbf), one-way delay ${delay_ms} ms (user-space relay)"

case $experiment in
  cold)
    # The plain copy: the same bytes from the master's namespace to a worker's, same links.
    ip netns exec zc-m python3 "$tools" send 10.77.0.1 7799 "$volume" &
    sleep 0.3
    read -r plain_bytes plain_s < <(ip netns exec zc-w1 python3 "$tools" recv 10.77.0.1 7799)
    plain=$(echo "8 * $plain_bytes / $plain_s / 1000000" | bc -l)
    start_worker 1
    wait_workers 1
    zc render vol -o "$work/frame.png" "${flags[@]}" > /dev/null
    line=$(grep "received .* bytes of volume" "$work/w1.log")
    zc_mbit=$(echo "$line" | sed -n 's/.*(\([0-9.]*\) Mbit\/s).*/\1/p')
    echo "plain socket copy: $plain_bytes bytes in $plain_s s = $(printf %.1f "$plain") Mbit/s"
    echo "zerocast cold worker: ${line#*: }"
    echo "ratio: $(echo "$zc_mbit / $plain" | bc -l | cut -c1-5) (target >= 0.9)"
    ;;
  frames)
    started=0
    for n in $(echo "$worker_counts" | tr , ' '); do
      while [ "$started" -lt "$n" ]; do started=$((started + 1)); start_worker "$started"; done
      wait_workers "$n"
      # The first frame warms every worker (volume fetched, parts decoded, caches filled).
      first=$(zc render vol -o "$work/frame.png" --json "${flags[@]}")
      summary='import json,sys; j=json.load(sys.stdin); print(", ".join("%s %s" % (k, j.get(k)) for k in ("master_seconds", "partitions", "cells_decoded", "cells_fetched", "fetch_bytes", "fetch_seconds")))'
      echo "workers $n: first frame: $(echo "$first" | python3 -c "$summary")"
      spans=() last=
      for r in 1 2 3; do
        last=$(zc render vol -o "$work/frame.png" --json "${flags[@]}")
        spans+=("$(echo "$last" | python3 -c 'import json,sys; print(json.load(sys.stdin)["master_seconds"])')")
      done
      median=$(printf '%s\n' "${spans[@]}" | sort -n | sed -n 2p)
      echo "workers $n: frame at the master ${median} s (runs: ${spans[*]}); last run: $(echo "$last" | python3 -c "$summary")"
    done
    ;;
  cells)
    bench="$build/bench/zerocast-bench"
    recon=$("$bench" cells decode "$volume" --set "$cell_set" --tf "$tf")
    recon_s=$(echo "$recon" | python3 -c 'import json,sys; print(json.load(sys.stdin)["decode_seconds"])')
    echo "reconstruction (one thread decodes the set from $(basename "$volume")): $recon"
    echo "cells per request: $batch (the farm's redistribute mode asks for 1)"
    echo "workers set cells_per_worker MB_per_worker redistribution_mean_s redistribution_max_s reconstruction_s ratio_max"
    for n in $(echo "$worker_counts" | tr , ' '); do
      peers= servers=()
      for i in $(seq "$n"); do
        peers+="${peers:+,}10.77.0.$((10 + i)):7800"
        ip netns exec "zc-w$i" "$bench" cells serve "$full" --part "$((i - 1))/$n" \
          --listen "10.77.0.$((10 + i)):7800" --token-file "$work/token" > "$work/serve$i.txt" 2>&1 &
        servers+=($!)
      done
      for i in $(seq "$n"); do
        for _ in $(seq 600); do grep -q serving "$work/serve$i.txt" && break; sleep 0.1; done
        grep -q serving "$work/serve$i.txt" || { cat "$work/serve$i.txt" >&2; exit 1; }
      done
      fetchers=()
      for i in $(seq "$n"); do
        ip netns exec "zc-w$i" "$bench" cells fetch "$full" --part "$((i - 1))/$n" --peers "$peers" \
          --set "$cell_set" --tf "$tf" --batch "$batch" --token-file "$work/token" > "$work/fetch$i.txt" &
        fetchers+=($!)
      done
      failed=0
      for p in "${fetchers[@]}"; do wait "$p" || failed=1; done
      if [ "$failed" = 1 ]; then  # say what the servers saw, then stop
        for i in $(seq "$n"); do echo "server $i:"; cat "$work/serve$i.txt"; done >&2
        exit 1
      fi
      kill "${servers[@]}" 2>/dev/null || true
      wait "${servers[@]}" 2>/dev/null || true
      cat "$work"/fetch*.txt | python3 -c '
import json, sys
rows = [json.loads(l) for l in sys.stdin if l.strip()]
n, recon = len(rows), float(sys.argv[1])
mean = sum(r["fetch_seconds"] for r in rows) / n
worst = max(r["fetch_seconds"] for r in rows)
print(n, rows[0]["set"], sum(r["cells"] for r in rows) // n,
      "%.2f" % (sum(r["bytes"] for r in rows) / n / 1e6), "%.3f" % mean, "%.3f" % worst,
      "%.4f" % recon, "%.1f" % (worst / recon))' "$recon_s"
      rm -f "$work"/fetch*.txt
    done
    ;;
  *) echo "netns_farm.sh: experiment is cold, frames or cells" >&2; exit 2 ;;
esac
