#!/usr/bin/env bash
# docs/data/startup_probe/run.sh SRC BUILD: three processes started together, as three identical
# workers on one host, six rounds alternating the old probe and the new one (each run first in
# its process). Prints each round's three speeds and the largest deviation from their mean.
set -euo pipefail
src=$(cd "$1" && pwd) build=$(cd "$2" && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
g++ -std=c++20 -O2 -march=x86-64-v2 -ffp-contract=off -I"$src" "$src/docs/data/startup_probe/probe_compare.cpp" \
  -I"$build/proto/gen" -o "$tmp/probe" "$build/worker/libzc_worker.a" "$build/proto/libzc_proto.a" \
  "$build/common/render/libzc_render.a" "$build/common/codec/libzc_codec.a" \
  "$build/common/volume/libzc_volume.a" "$build/common/util/libzc_util.a" \
  -lhwy -lspdlog -lfmt -lz -lcrypto -lgdcmMSFF -lgdcmDSED -lgdcmCommon -lnifti2 -lznz -lprotobuf -lpthread
for round in 1 2 3 4 5 6; do
  mode=new; [ $((round % 2)) = 1 ] && mode=old
  for i in 1 2 3; do
    if [ $mode = old ]; then "$tmp/probe" old > "$tmp/r$i"; else "$tmp/probe" > "$tmp/r$i"; fi &
  done
  wait
  python3 - "$mode" "$round" "$tmp" <<'PY'
import sys
mode, rnd, tmp = sys.argv[1], sys.argv[2], sys.argv[3]
vals = [list(map(float, open(f"{tmp}/r{i}").read().split())) for i in (1, 2, 3)]
first = [v[0] if mode == "old" else v[1] for v in vals]
m = sum(first) / 3
print(f"round {rnd} {mode} probe:", " ".join(f"{x:.1f} M" for x in first),
      f"max deviation from the mean {100 * max(abs(x - m) / m for x in first):.1f}%")
PY
done
