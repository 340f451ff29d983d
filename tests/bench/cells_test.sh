#!/usr/bin/env bash
# zerocast-bench cells on loopback: two cell servers hold the two parts of the real Colin27 head
# (Debian's mricron-data, installed by deploy/setup.sh) at 100%; a fetcher gets every cell its
# part lacks, in batches and one at a time, and each cell equals a local decode; decode mode
# reconstructs the whole set.
set -euo pipefail
. "$(dirname "$(readlink -f "$0")")/../support/head_volume.sh"
build=$1
bench="$build/bench/zerocast-bench"
work=$(mktemp -d)
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; wait 2>/dev/null || true; rm -rf "$work"; }
trap cleanup EXIT
compress_head "$build" "$work/head.zcv" 100%
for i in 0 1; do
  "$bench" cells serve "$work/head.zcv" --part "$i/2" --listen 127.0.0.1:0 > "$work/serve$i.txt" 2>&1 &
  pids+=($!)
done
for i in 0 1; do
  for _ in $(seq 100); do grep -q serving "$work/serve$i.txt" && break; sleep 0.1; done
done
peers=$(cat "$work"/serve0.txt "$work"/serve1.txt |
  python3 -c 'import json,sys; print(",".join(json.loads(l)["serving"] for l in sys.stdin if l.startswith("{")))')
check() {  # json expected_cells: every cell fetched and equal to the local decode
  python3 - "$1" "$2" <<'PY'
import json, sys
j = json.loads(sys.argv[1])
assert j["cells"] == int(sys.argv[2]) and j["cells"] > 0, j
assert j["mismatched_cells"] == 0, j
assert j["bytes"] >= j["cells"] * (1 + 64 * 2), j
print("ok:", j["cells"], "cells,", j["bytes"], "bytes")
PY
}
all=$("$bench" cells fetch "$work/head.zcv" --part 0/2 --peers "$peers" --verify)
total=$(echo "$all" | python3 -c 'import json,sys; print(json.load(sys.stdin)["set_cells"])')
owned_by_1=$(echo "$all" | python3 -c 'import json,sys; print(json.load(sys.stdin)["cells"])')
[ "$owned_by_1" -ge $((total / 2 - 64)) ] && [ "$owned_by_1" -le $((total / 2 + 64)) ] ||
  { echo "part 1 should hold half the cells: $all" >&2; exit 1; }
check "$all" "$owned_by_1"
visible=$("$bench" cells fetch "$work/head.zcv" --part 1/2 --peers "$peers" --set visible --tf mri --batch 1 --verify)
check "$visible" "$(echo "$visible" | python3 -c 'import json,sys; print(json.load(sys.stdin)["cells"])')"
decoded=$("$bench" cells decode "$work/head.zcv" --set all)
echo "$decoded" | python3 -c "import json,sys; j=json.load(sys.stdin); assert j['cells'] == $total and j['decode_seconds'] > 0, j"
# An owner that is not there fails the fetch with a reason, exit 1.
if "$bench" cells fetch "$work/head.zcv" --part 0/2 --peers "${peers%%,*},127.0.0.1:1" > "$work/bad.txt" 2>&1; then
  echo "fetching from a missing server succeeded" >&2; exit 1
fi
grep -q "peer at 127.0.0.1" "$work/bad.txt" || { cat "$work/bad.txt" >&2; exit 1; }
