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
set -euo pipefail
build=$(readlink -f "$1") volume=$(readlink -f "$2") experiment=$3
shift 3
rate=100mbit delay_ms=0 worker_counts=1,2 flags=(--size 512x1024 --tile 8x8)
while [ $# -gt 0 ]; do
  case $1 in
    --rate) rate=$2; shift 2 ;;
    --delay-ms) delay_ms=$2; shift 2 ;;
    --workers) worker_counts=$2; shift 2 ;;
    --) shift; flags=("$@"); break ;;
    *) echo "netns_farm.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
[ "$(id -u)" = 0 ] || { echo "netns_farm.sh: needs root (network namespaces, tc)" >&2; exit 1; }
here=$(dirname "$(readlink -f "$0")")
tools="$here/net_tools.py"
max_workers=$(echo "$worker_counts" | tr , '\n' | sort -n | tail -1)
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
trap cleanup EXIT
trap 'exit 130' INT TERM

for ns in "${namespaces[@]}"; do
  if ip netns list | grep -qw "$ns"; then echo "netns_farm.sh: namespace $ns exists already" >&2; exit 1; fi
done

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
    --cache "$work/cache-$1" --threads 1 --name "w$1" --token-file "$work/token" > "$work/w$1.log" 2>&1 &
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
      zc render vol -o "$work/frame.png" "${flags[@]}" > /dev/null  # every worker warm
      spans=()
      for r in 1 2 3; do
        spans+=("$(zc render vol -o "$work/frame.png" --json "${flags[@]}" |
          sed -n 's/.*"master_seconds": \([0-9.e-]*\).*/\1/p')")
      done
      median=$(printf '%s\n' "${spans[@]}" | sort -n | sed -n 2p)
      echo "workers $n: frame at the master ${median} s (runs: ${spans[*]})"
    done
    ;;
  *) echo "netns_farm.sh: experiment is cold or frames" >&2; exit 2 ;;
esac
