# Sourced by the loopback farm scripts (bench/cpu_validate.sh, bench/farm_sweep.sh): a master
# on an ephemeral loopback port serving one volume as "vol", and 1-thread workers, all
# stopped on exit. Needs $build and $volume set (and optionally the array master_flags); sets
# $work, $zc, $address.
work=$(mktemp -d)
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; wait 2>/dev/null || true; rm -rf "$work"; }
trap cleanup EXIT
mkdir -p "$work/vols"
ln -s "$volume" "$work/vols/vol.zcv"
zc="$build/client/zerocast"
: > "$work/master.log"  # exists before the loop reads it (the child opens it after forking)
"$build/master/zerocast-master" --listen 127.0.0.1:0 --volumes "$work/vols" ${master_flags[@]+"${master_flags[@]}"} \
  > "$work/master.log" 2>&1 &
pids+=($!)
address=
for _ in $(seq 100); do
  address=$(sed -n 's/^Listening on zc:\/\///p' "$work/master.log")
  [ -n "$address" ] && break
  sleep 0.1
done
[ -n "$address" ] || { cat "$work/master.log" >&2; echo "the master did not start" >&2; exit 1; }

start_worker() {  # index: a 1-thread worker named w<index>; its pid goes to $worker_pid
  "$build/worker/zerocast-worker" --master "$address" --cache "$work/cache-$1" --threads 1 \
    --name "w$1" > "$work/w$1.log" 2>&1 &
  worker_pid=$!
  pids+=("$worker_pid")
}

wait_workers() {  # count
  for _ in $(seq 200); do
    [ "$("$zc" workers --json --master "$address" | grep -c '"name"' || true)" -ge "$1" ] && return 0
    sleep 0.05
  done
  echo "workers did not join" >&2
  exit 1
}
