#!/usr/bin/env bash
# bench/sequence_bench.sh for real, small: a 3-frame orbit of a tiny phantom on a loopback farm
# of two workers, checked frame by frame against separate calls (the script exits 1 on a
# differing frame), and a summary line with both times and the ratio.
set -euo pipefail
root=$1 build=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
printf 'NRRD0004\ntype: uint8\ndimension: 3\nsizes: 24 20 16\nencoding: raw\n\n' > "$work/v.nrrd"
/usr/bin/python3 -c "
import sys
d = bytes((x * 7 + y * 13 + z * 29) % 251 for z in range(16) for y in range(20) for x in range(24))
sys.stdout.buffer.write(d)" >> "$work/v.nrrd"
"$build/client/zerocast" compress "$work/v.nrrd" -o "$work/v.zcv" > /dev/null 2>&1
out=$("$root/bench/sequence_bench.sh" "$build" "$work/v.zcv" 3 32x24 1 -- --tile 8x8)
echo "$out"
grep -q '^round 1: sequence [0-9.]* s, 3 separate calls [0-9.]* s, ratio [0-9.]*' <<< "$out"
grep -q '^median: sequence .* ratio [0-9.]* (target <= 0.8), workers not rendering [0-9.]*%' <<< "$out"
